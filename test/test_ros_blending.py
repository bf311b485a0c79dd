"""Issue 13 through DDS: a blended portal move served by plan_trajectory and executed."""

from __future__ import annotations

import math

import numpy as np
import pytest

from arm_traj_planner.kinematics import GantryKinematics
from arm_traj_planner.planner import ResultCode

pytestmark = pytest.mark.ros

START = [0.1, 0.1, 0.05, 0.0]
WAYPOINTS = [0.1, 0.1, 0.25, 0.0, 0.5, 0.4, 0.25, math.pi / 2, 0.5, 0.4, 0.05, math.pi / 2]


def test_blended_portal_move_is_planned_and_executed(ros_system):
    _, client, _ = ros_system
    kinematics = GantryKinematics(0.05)
    start_joints = kinematics.pose_to_joints(np.array(START)).tolist()
    goal_joints = kinematics.pose_to_joints(np.array(WAYPOINTS[-4:])).tolist()
    assert client.reset(start_joints).success
    assert client.wait_for_positions(start_joints, 1e-3, timeout=5.0) is not None
    response = client.plan(
        motion="path",
        start=START,
        waypoints=WAYPOINTS,
        segment_motions=["line", "line", "line"],
        blend_radii=[0.03],
        seed=1,
        execute=True,
    )
    assert response.error_code == ResultCode.SUCCESS, response.message
    assert response.duration <= 3.0
    last = response.trajectory.points[-1]
    assert list(last.positions) == pytest.approx(goal_joints, abs=1e-12)
    reached = client.wait_for_positions(goal_joints, 1e-3, timeout=response.duration + 5.0)
    assert reached is not None, f"arm at {client.positions}"


def test_a_radius_too_large_is_refused_by_name(ros_system):
    _, client, _ = ros_system
    response = client.plan(
        motion="path",
        start=START,
        waypoints=WAYPOINTS,
        segment_motions=["line", "line", "line"],
        blend_radii=[0.15, 0.4, 0.0],
    )
    assert response.error_code == ResultCode.INVALID_REQUEST
    assert "blend_radii[0] + blend_radii[1] = 0.15 + 0.4 m" in response.message
    assert response.trajectory.points == []
