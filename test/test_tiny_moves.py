"""One rule for the shortest duration of tiny moves (issue 10).

Every move takes at least families.MIN_DURATION (1 ms): a move that does not move, or one so
small that its limits would allow less (under about 6e-10 m with the default limits). The
shortest duration is a property of the move, not of the budget: the time-optimal plan takes it,
and INFEASIBLE reports it for any shorter budget. Before, the floor was min(1 ms, budget): a
3e-10 m move took 1 ms with a 3 s budget, 0.99 ms with a 0.99 ms budget, and INFEASIBLE said
0.78 ms for 0.5 ms; a motionless line with objective duration crashed on T = 0.
"""

from __future__ import annotations

import pytest

from arm_traj_planner.families import MIN_DURATION
from arm_traj_planner.planner import Infeasible, PlanRequest, plan

START = [0.1, 0.1, 0.05, 0.0]
DISTANCES = (0.0, 3e-10, 1e-6)  # no motion, under the 1 ms floor, above it
MOTIONS = ("joint-scurve", "joint-trapezoid", "joint-cycloidal", "line", "path")


def request(motion: str, distance: float, max_duration: float, objective: str) -> PlanRequest:
    goal = [START[0] + distance, *START[1:]]
    common = {"start": START, "max_duration": max_duration, "objective": objective, "seed": 1}
    if motion.startswith("joint"):
        return PlanRequest(goal=goal, profile=motion.split("-")[1], **common)
    if motion == "line":
        return PlanRequest(goal=goal, motion="line", **common)
    return PlanRequest(motion="path", waypoints=goal, segment_motions=["line"], **common)


@pytest.mark.parametrize("motion", MOTIONS)
@pytest.mark.parametrize("distance", DISTANCES)
def test_shortest_duration_does_not_depend_on_the_budget(motion: str, distance: float) -> None:
    shortest = plan(request(motion, distance, 3.0, "duration")).duration
    assert shortest >= MIN_DURATION * (1 - 1e-12)
    for budget in (0.5 * shortest, 0.99 * shortest, 1e-5):
        with pytest.raises(Infeasible) as raised:
            plan(request(motion, distance, budget, "peak_accel_normalized"))
        assert raised.value.shortest_duration == pytest.approx(shortest, rel=1e-9)
        assert f"{raised.value.shortest_duration:.6g} s" in raised.value.message
        if shortest <= MIN_DURATION * (1 + 1e-9):
            assert "minimum duration" in raised.value.message
    for budget in (shortest, 1.5 * shortest):
        result = plan(request(motion, distance, budget, "peak_accel_normalized"))
        assert shortest * (1 - 1e-9) <= result.duration <= budget * (1 + 1e-12)
