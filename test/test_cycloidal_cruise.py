"""The cycloidal profile's closed form when a move must cruise at v_max (issue 10).

c = min(1/2, 1 - D/(v_max T)), peak |a| = 2D / ((1 - c) c T^2): the least peak |a| and the
least peak |j| of the family at once (profiles.cycloidal_least_peak_ramp derives it). Before it,
``families._analytic_axis`` knew only t1 = t2 = T/2, returned None whenever 2D/T > v_max, and
the swarm then stayed near the baseline (up to 1.8x the optimum with scaled limits).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from arm_traj_planner import config as cfg
from arm_traj_planner.families import JointMoveFamily, axis_limits_from
from arm_traj_planner.planner import Infeasible, PlanRequest, plan
from arm_traj_planner.profiles import (
    AxisLimits,
    Cycloidal,
    ProfileError,
    cycloidal_least_peak_acceleration,
    cycloidal_least_peak_ramp,
)

BOUND_SLACK = 0.01  # the criterion: within 1 % of the closed form
BASE = cfg.paper_config()


def closed_form(distance: float, duration: float, limits: AxisLimits) -> tuple[float, float]:
    """(least peak |a|, its peak |j|) of a cycloidal move, from the formula alone; inf, inf
    when no cycloidal move of that duration keeps the velocity limit."""
    if distance == 0.0:
        return 0.0, 0.0
    ramp = min(0.5, 1.0 - distance / (limits.v_max * duration))
    if ramp <= 0.0:
        return math.inf, math.inf
    accel = 2.0 * distance / ((1.0 - ramp) * ramp * duration**2)
    jerk = 2.0 * math.pi * distance / ((1.0 - ramp) * ramp**2 * duration**3)
    return accel, jerk


def test_ramp_formula_and_its_no_cruise_case() -> None:
    # No cruise needed: 2D/T = 0.4 <= v_max -> c = 1/2, 8D/T^2.
    assert cycloidal_least_peak_ramp(0.6, 3.0, 0.5) == 0.5
    assert cycloidal_least_peak_acceleration(0.6, 3.0, 0.5) == 8 * 0.6 / 9.0
    assert cycloidal_least_peak_acceleration(0.6, 3.0) == 8 * 0.6 / 9.0
    # Cruise: D/(v T) = 0.8 -> c = 0.2, a = 2D / (0.8 * 0.2 * T^2).
    assert cycloidal_least_peak_ramp(1.2, 3.0, 0.5) == pytest.approx(0.2, rel=1e-14)
    assert cycloidal_least_peak_acceleration(1.2, 3.0, 0.5) == pytest.approx(
        2 * 1.2 / (0.8 * 0.2 * 9.0), rel=1e-14
    )
    with pytest.raises(ProfileError, match="max_velocity"):
        cycloidal_least_peak_ramp(1.5, 3.0, 0.5)  # D = v_max T: no time left for ramps


@pytest.mark.parametrize("distance, v_max", [(0.6, 0.5), (1.2, 0.5), (2.9, 1.0), (0.3, 0.11)])
def test_closed_form_is_the_family_optimum_for_accel_and_jerk(
    distance: float, v_max: float
) -> None:
    """Brute force over (t1, t2): no shape within v_max has a lower peak |a| or peak |j| than
    the closed form, and the grid comes within 1 % of it."""
    duration = 3.0
    ramp = cycloidal_least_peak_ramp(distance, duration, v_max)
    best = Cycloidal(0.0, distance, duration, ramp, 1.0 - ramp)
    assert best.peak_velocity <= v_max * (1 + 1e-12)
    assert best.peak_acceleration == pytest.approx(
        cycloidal_least_peak_acceleration(distance, duration, v_max), rel=1e-12
    )
    # Ramps r1 = t1, r2 = 1 - t2 with r1 + r2 up to the velocity limit's largest sum, on a
    # grid that reaches that boundary (where the optimum lies) and a little beyond it.
    largest_sum = min(1.0, 2.0 * (1.0 - distance / (v_max * duration)))
    grid_best = math.inf
    for f1 in np.linspace(0.0, 1.0, 101)[1:]:
        r1 = f1 * largest_sum
        for f2 in np.linspace(0.0, 1.05, 106)[1:]:
            r2 = min(f2 * (largest_sum - r1), 1.0 - r1)
            if r2 <= 0.0 or r1 >= 1.0:
                continue
            t1, t2 = float(r1), max(float(r1), float(1.0 - r2))  # t1 <= t2 despite round-off
            shape = Cycloidal(0.0, distance, duration, t1, t2)
            if shape.peak_velocity > v_max:
                continue
            assert shape.peak_acceleration >= best.peak_acceleration * (1 - 1e-12)
            assert shape.peak_jerk >= best.peak_jerk * (1 - 1e-12)
            grid_best = min(grid_best, shape.peak_acceleration)
    assert grid_best <= best.peak_acceleration * (1 + BOUND_SLACK)


def test_analytic_optimizer_answers_a_move_that_must_cruise() -> None:
    # A large Q turn: 2D/T = 2 * 6 / 3 = 4 rad/s > v_max 3 rad/s, so t1 = t2 = T/2 is too fast.
    start, goal = [0.1, 0.1, 0.05, -3.0], [0.4, 0.3, 0.15, 3.0]
    request = PlanRequest(start=start, goal=goal, profile="cycloidal", optimizer="analytic")
    result = plan(request, BASE)
    limits = axis_limits_from(BASE.max_velocity, BASE.max_acceleration, BASE.max_jerk)
    expected = [
        closed_form(abs(g - s), 3.0, lim)[0] for s, g, lim in zip(start, goal, limits, strict=True)
    ]
    np.testing.assert_allclose(result.peak_acceleration, expected, rtol=1e-9)
    assert result.peak_velocity[3] == pytest.approx(BASE.max_velocity[3], rel=1e-9)
    # The swarm, seeded with it, keeps it (the baseline is 0.530 a_max on Q here).
    swarm = plan(PlanRequest(start=start, goal=goal, profile="cycloidal", seed=3), BASE)
    np.testing.assert_allclose(swarm.peak_acceleration, expected, rtol=1e-9)


def _scaled_config(scales: list[float], separable: bool, objective: str) -> cfg.PlannerConfig:
    return cfg.paper_config(
        {
            **BASE.values(),
            "max_velocity": tuple(v * scales[0] for v in BASE.max_velocity),
            "max_acceleration": tuple(a * scales[1] for a in BASE.max_acceleration),
            "max_jerk": tuple(j * scales[2] for j in BASE.max_jerk),
            "profile": "cycloidal",
            "optimizer_separable": separable,
            "objective": objective,
        }
    )


unit = st.floats(0.0, 1.0)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    start=st.lists(unit, min_size=4, max_size=4),
    goal=st.lists(unit, min_size=4, max_size=4),
    scales=st.lists(st.floats(0.2, 2.0), min_size=3, max_size=3),
    separable=st.booleans(),
    objective=st.sampled_from(["peak_accel_normalized", "peak_accel"]),
    seed=st.integers(1, 2**31),
)
def test_planned_cycloidal_peak_accel_is_the_closed_form_or_infeasible(
    start: list[float],
    goal: list[float],
    scales: list[float],
    separable: bool,
    objective: str,
    seed: int,
) -> None:
    """Random moves in the workspace, limits scaled 0.2-2x: the planned (default rtppso)
    cycloidal peak |a| of every axis is within 1 % of the closed form, or the move is
    INFEASIBLE and then the closed form breaks a limit on some axis too."""
    config = _scaled_config(scales, separable, objective)
    low, high = np.array(config.position_min), np.array(config.position_max)
    q0 = low + np.array(start) * (high - low)
    q1 = low + np.array(goal) * (high - low)
    limits = axis_limits_from(config.max_velocity, config.max_acceleration, config.max_jerk)
    duration = config.max_duration
    bounds = [
        closed_form(abs(b - a), duration, lim) for a, b, lim in zip(q0, q1, limits, strict=True)
    ]
    closed_form_feasible = all(
        accel <= lim.a_max * (1 + 1e-9) and jerk <= lim.j_max * (1 + 1e-9)
        for (accel, jerk), lim in zip(bounds, limits, strict=True)
    )
    try:
        result = plan(PlanRequest(start=list(q0), goal=list(q1), seed=seed), config)
    except Infeasible:
        assert not closed_form_feasible
        return
    assert closed_form_feasible
    for axis, (accel, _) in enumerate(bounds):
        assert result.peak_acceleration[axis] <= accel * (1 + BOUND_SLACK) + 1e-12, axis


def test_family_refuses_the_closed_form_only_when_nothing_is_feasible() -> None:
    """Where the jerk limit binds at the closed form, no member of the family keeps it: the
    family is infeasible at that duration (not an analytic answer that breaks the limit)."""
    limits = AxisLimits(1.0, 50.0, 1e6)  # D/(v_max T) = 0.6: cruise, c = 0.4
    distance = 0.6
    _, jerk = closed_form(distance, 1.0, limits)
    tight = AxisLimits(1.0, 50.0, jerk * 0.99)
    with pytest.raises(Exception, match="too short"):
        JointMoveFamily(("a",), np.array([0.0]), np.array([distance]), (tight,), "cycloidal", 1.0)
    ok = AxisLimits(1.0, 50.0, jerk * 1.01)
    family = JointMoveFamily(("a",), np.array([0.0]), np.array([distance]), (ok,), "cycloidal", 1.0)
    x = family.analytic_x("peak_jerk")
    assert x is not None
    assert family.decode(x).peak_jerk[0] == pytest.approx(jerk, rel=1e-12)
