"""End to end through DDS: the planner and the simulated arm run as separate processes.

Every request below goes through `plan_trajectory`; every trajectory through the JTC topic.
"""

from __future__ import annotations

import itertools
import math
import time

import numpy as np
import pytest

from arm_traj_planner.planner import ResultCode

pytestmark = pytest.mark.ros

START = [0.1, 0.1, 0.05, 0.0]
GOAL = [0.4, 0.3, 0.15, 1.5708]


def seconds(duration) -> float:
    return duration.sec + duration.nanosec * 1e-9


def test_plan_returns_a_jtc_ready_trajectory(ros_system):
    _, client, _ = ros_system
    response = client.plan(start=START, goal=GOAL, seed=2)
    assert response.error_code == ResultCode.SUCCESS, response.message
    trajectory = response.trajectory
    assert list(trajectory.joint_names) == ["joint_x", "joint_y", "joint_z", "joint_q"]
    assert trajectory.header.stamp.sec == 0 and trajectory.header.stamp.nanosec == 0
    times = [seconds(p.time_from_start) for p in trajectory.points]
    assert all(b > a for a, b in itertools.pairwise(times))
    assert times[-1] == pytest.approx(response.duration, abs=1e-9) and response.duration <= 3.0
    last = trajectory.points[-1]
    assert list(last.positions) == pytest.approx(GOAL, abs=1e-12)
    assert list(last.velocities) == [0.0] * 4 and list(last.accelerations) == [0.0] * 4
    assert all(
        len(p.positions) == len(p.velocities) == len(p.accelerations) == 4
        for p in trajectory.points
    )
    assert response.evaluations == 63 and len(response.fitness_history) == 9
    assert response.fitness <= response.baseline_fitness
    assert len(response.peak_jerk) == 4 and response.planning_time > 0


def test_execute_moves_the_simulated_arm_to_the_goal(ros_system):
    _, client, _ = ros_system
    assert client.reset(START).success
    assert client.wait_for_positions(START, 1e-3, timeout=5.0) is not None
    response = client.plan(start=START, goal=GOAL, optimizer="analytic", execute=True)
    assert response.error_code == ResultCode.SUCCESS, response.message
    time.sleep(0.5 * response.duration)
    halfway = client.positions
    assert halfway is not None and abs(halfway[0] - START[0]) > 0.05  # it is moving
    reached = client.wait_for_positions(GOAL, 1e-3, timeout=response.duration + 5.0)
    assert reached is not None, f"arm at {client.positions}"


def test_empty_start_uses_the_arms_joint_states(ros_system):
    _, client, _ = ros_system
    assert client.reset([0.2, 0.2, 0.1, 0.5]).success
    assert client.wait_for_positions([0.2, 0.2, 0.1, 0.5], 1e-3, timeout=5.0) is not None
    # The planner has its own subscription: give it the same states before asking.
    time.sleep(0.3)
    response = client.plan(start=[], goal=GOAL, optimizer="none")
    assert response.error_code == ResultCode.SUCCESS, response.message
    first = response.trajectory.points[0].positions
    assert list(first) == pytest.approx([0.2, 0.2, 0.1, 0.5], abs=2e-3)


@pytest.mark.parametrize(
    ("fields", "code", "words"),
    [
        ({"goal": [0.4, math.nan, 0.1, 0.0]}, ResultCode.INVALID_REQUEST, "goal[1]"),
        ({"goal": [0.4, 0.3]}, ResultCode.INVALID_REQUEST, "goal needs 4"),
        ({"goal": [0.4, 0.3, 0.9, 0.0]}, ResultCode.OUT_OF_LIMITS, "joint_z"),
        ({"optimizer": "simplex"}, ResultCode.INVALID_REQUEST, "optimizer"),
        ({"max_duration": 0.2}, ResultCode.INFEASIBLE, "shortest feasible duration"),
    ],
)
def test_bad_requests_get_their_code_and_the_node_keeps_serving(ros_system, fields, code, words):
    _, client, _ = ros_system
    request = {"start": START, "goal": GOAL, **fields}
    response = client.plan(**request)
    assert response.error_code == code
    assert words in response.message
    assert len(response.trajectory.points) == 0
    again = client.plan(start=START, goal=GOAL, optimizer="none")
    assert again.error_code == ResultCode.SUCCESS


def test_infeasible_message_gives_the_shortest_duration(ros_system):
    _, client, _ = ros_system
    response = client.plan(start=START, goal=GOAL, max_duration=0.5)
    assert response.error_code == ResultCode.INFEASIBLE
    assert "0.95 s" in response.message


def test_invalid_trajectory_is_rejected_and_the_arm_holds(ros_system):
    from rclpy.qos import QoSProfile, QoSReliabilityPolicy
    from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

    from arm_traj_planner.ros_conversions import duration_msg

    _, client, log_dir = ros_system
    assert client.reset(START).success
    assert client.wait_for_positions(START, 1e-3, timeout=5.0) is not None
    publisher = client.node.create_publisher(
        JointTrajectory,
        "joint_trajectory_controller/joint_trajectory",
        QoSProfile(depth=10, reliability=QoSReliabilityPolicy.RELIABLE),
    )
    deadline = time.monotonic() + 5.0
    while publisher.get_subscription_count() == 0 and time.monotonic() < deadline:
        time.sleep(0.05)
    bad = JointTrajectory()
    bad.joint_names = ["joint_x", "joint_y", "joint_z", "joint_q"]
    for t in (0.5, 0.5):  # time_from_start not strictly increasing
        point = JointTrajectoryPoint()
        point.positions = [0.5, 0.5, 0.2, 1.0]
        point.time_from_start = duration_msg(t)
        bad.points.append(point)
    publisher.publish(bad)
    time.sleep(1.0)
    positions = client.positions
    assert positions is not None
    assert np.max(np.abs(np.subtract(positions, START))) < 1e-3
    log = (log_dir / "sim_0.log").read_text()
    assert "trajectory rejected" in log and "increase strictly" in log
    client.node.destroy_publisher(publisher)
