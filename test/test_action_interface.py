"""The OptimizeTrajectory action and the PlanTrajectory service describe one request: the goal
has exactly the request's fields, the result the response's plus `cancelled`. A field added to
the srv and not to the action (or the other way round) fails here, so the two cannot drift."""

from __future__ import annotations

import pytest

pytestmark = pytest.mark.ros  # needs the built interfaces (scripts/env.sh)


def test_goal_fields_are_the_service_request_fields():
    from arm_traj_interfaces.action import OptimizeTrajectory
    from arm_traj_interfaces.srv import PlanTrajectory

    assert (
        OptimizeTrajectory.Goal.get_fields_and_field_types()
        == PlanTrajectory.Request.get_fields_and_field_types()
    )


def test_result_fields_are_the_service_response_fields_plus_cancelled():
    from arm_traj_interfaces.action import OptimizeTrajectory
    from arm_traj_interfaces.srv import PlanTrajectory

    result = dict(OptimizeTrajectory.Result.get_fields_and_field_types())
    assert result.pop("cancelled") == "boolean"
    assert result == PlanTrajectory.Response.get_fields_and_field_types()
    for name in ("SUCCESS", "INVALID_REQUEST", "INFEASIBLE", "INTERNAL_ERROR"):
        assert getattr(OptimizeTrajectory.Result, name) == getattr(PlanTrajectory.Response, name)


def test_feedback_says_how_far_the_optimiser_is():
    from arm_traj_interfaces.action import OptimizeTrajectory

    assert set(OptimizeTrajectory.Feedback.get_fields_and_field_types()) == {
        "iteration",
        "iterations",
        "evaluations",
        "best_fitness",
        "baseline_fitness",
        "elapsed",
        "estimated_time_left",
    }


def test_goal_lines_are_the_request_lines_comments_and_all():
    """The source files too, so a field's documented meaning cannot drift either."""
    from pathlib import Path

    root = Path(__file__).resolve().parent.parent / "msg_defs"

    def fields(text: str) -> list[str]:
        return [line for line in text.splitlines() if line and not line.startswith("#")]

    request = (root / "srv" / "PlanTrajectory.srv").read_text().split("---\n")[0]
    goal = (root / "action" / "OptimizeTrajectory.action").read_text().split("---\n")[0]
    assert fields(goal) == fields(request), "run: python scripts/sync_action.py (then make setup)"
