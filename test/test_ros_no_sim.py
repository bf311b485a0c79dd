"""The planner alone, before any arm exists: what needs the arm fails clearly and at once."""

from __future__ import annotations

import time

import pytest

from arm_traj_planner.planner import ResultCode

pytestmark = pytest.mark.ros

SIMS = 0
PLANNER_OVERRIDES = ["sim_timeout:=1.0"]
GOAL = [0.4, 0.3, 0.15, 1.5708]


def test_empty_start_before_any_joint_state_is_refused(ros_system):
    _, client, _ = ros_system
    response = client.plan(start=[], goal=GOAL)
    assert response.error_code == ResultCode.INVALID_REQUEST
    assert "start is empty" in response.message and "joint state" in response.message


def test_sim_fitness_without_a_sim_fails_within_the_timeout(ros_system):
    _, client, _ = ros_system
    began = time.monotonic()
    response = client.plan(start=[0.1, 0.1, 0.05, 0.0], goal=GOAL, fitness="sim", timeout=30)
    assert response.error_code == ResultCode.SIMULATOR_UNAVAILABLE, response.message
    assert "not available" in response.message
    assert time.monotonic() - began < 10.0
    # and model fitness still works
    assert client.plan(start=[0.1, 0.1, 0.05, 0.0], goal=GOAL).error_code == ResultCode.SUCCESS
