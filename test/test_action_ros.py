"""The optimize_trajectory action and the `call` client, through DDS against real processes.

Feedback after every iteration, a cancel that returns the best plan so far (limit-checked,
never executed), goals beyond action_max_goals rejected at once, and the call client's exit
statuses for success, bad input and Ctrl-C. No wall-clock assertions: only orderings and
counts (the cancel's latency is measured and printed, not asserted)."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

from arm_traj_planner.planner import ResultCode

pytestmark = pytest.mark.ros

# One goal at a time, so a second one is rejected; the default 7 x 9 budget.
PLANNER_OVERRIDES = ["action_max_goals:=1"]
START = [0.1, 0.1, 0.05, 0.0]
GOAL = [0.4, 0.3, 0.15, 1.5708]
LIMITS_A = np.array([2.0, 2.0, 2.0, 10.0])


def goal_message(**fields):
    from arm_traj_interfaces.action import OptimizeTrajectory

    goal = OptimizeTrajectory.Goal()
    for key, value in {"start": START, "goal": GOAL, **fields}.items():
        setattr(goal, key, value)
    return goal


@pytest.fixture(scope="module")
def caller(ros_system):
    from arm_traj_planner.call import OptimizeCaller

    _, client, _ = ros_system
    optimize = OptimizeCaller(client.node)
    assert optimize.wait_for_server(30.0)
    return optimize


def test_feedback_after_every_iteration_and_the_result_as_the_service_gives(caller):
    outcome = caller.run(goal_message(optimizer="rtppso", seed=4), timeout=60.0)
    result = outcome.result
    assert result is not None and result.error_code == ResultCode.SUCCESS, result
    assert not outcome.cancelled and not result.cancelled
    iterations = [feedback.iteration for _, feedback in outcome.feedback]
    assert iterations == list(range(1, 10))
    last = outcome.feedback[-1][1]
    assert last.iterations == 9 and last.evaluations == result.evaluations == 63
    assert last.best_fitness == result.fitness and last.baseline_fitness == result.baseline_fitness
    assert [f.best_fitness for _, f in outcome.feedback] == list(result.fitness_history)
    assert last.estimated_time_left == 0.0 and last.elapsed > 0.0
    assert len(result.trajectory.points) > 2 and result.duration <= 3.0


def test_cancel_returns_the_best_so_far_not_executed_and_a_second_goal_is_rejected(
    ros_system, caller
):
    _, client, _ = ros_system
    assert client.reset(START).success
    assert client.wait_for_positions(START, 1e-3, timeout=5.0) is not None
    from rclpy.qos import QoSProfile, QoSReliabilityPolicy
    from trajectory_msgs.msg import JointTrajectory

    sent_trajectories: list[float] = []
    watcher = client.node.create_subscription(
        JointTrajectory,
        "joint_trajectory_controller/joint_trajectory",
        lambda _message: sent_trajectories.append(time.monotonic()),
        QoSProfile(depth=100, reliability=QoSReliabilityPolicy.RELIABLE),
    )
    first_feedback = threading.Event()
    cancel_now = threading.Event()

    def on_feedback(feedback) -> None:
        if feedback.iteration >= 2:
            first_feedback.set()

    outcome_box = {}
    # The cancel: Ctrl-C in the caller's thread takes the same path as cancel_when, set below
    # once two iterations are in and a second goal has been turned away.
    runner = threading.Thread(
        target=lambda: outcome_box.setdefault(
            "outcome",
            caller.run(
                goal_message(fitness="sim", optimizer="rtppso", seed=5, execute=True),
                timeout=120.0,
                on_feedback=on_feedback,
                cancel_when=cancel_now,
            ),
        )
    )
    runner.start()
    assert first_feedback.wait(120.0), "no feedback from the sim goal"
    # A second goal while the first plans: rejected at once, not queued.
    second = caller.run(goal_message(optimizer="none"), timeout=30.0)
    assert second.rejected and second.result is None
    cancel_now.set()
    runner.join(60.0)
    outcome = outcome_box["outcome"]
    result = outcome.result
    assert outcome.cancelled and result is not None and result.cancelled
    assert result.error_code == ResultCode.SUCCESS and "cancelled after" in result.message
    assert 0 < result.evaluations < 63 and 2 <= len(result.fitness_history) < 9
    assert result.fitness <= result.baseline_fitness
    assert np.all(np.array(result.peak_acceleration) <= LIMITS_A * (1 + 1e-9))
    assert len(result.trajectory.points) > 2
    print(f"\ncancel to result: {outcome.cancel_latency:.3f} s")
    # Never executed: nothing is sent to the arm's controller once the result is back (the
    # trials' candidates all end at the goal too, so the arm's position cannot tell).
    received_after = len(sent_trajectories)
    time.sleep(1.5)
    assert len(sent_trajectories) == received_after
    # And the limit is free again; an executed goal is seen by the same watcher.
    after = caller.run(goal_message(optimizer="none", execute=True), timeout=30.0)
    assert after.result is not None and after.result.error_code == ResultCode.SUCCESS
    deadline = time.monotonic() + 5.0
    while len(sent_trajectories) == received_after and time.monotonic() < deadline:
        time.sleep(0.05)
    assert len(sent_trajectories) > received_after
    client.node.destroy_subscription(watcher)


def call_command(*arguments: str) -> list[str]:
    return [sys.executable, "-m", "arm_traj_planner", "call", *arguments]


def test_call_exit_statuses(ros_system, tmp_path):
    from arm_traj_planner.call import CALL_EXIT

    _, client, _ = ros_system
    assert client.reset(START).success
    assert client.wait_for_positions(START, 1e-3, timeout=5.0) is not None
    common = ["--start", *map(str, START), "--timeout", "60"]
    ok = subprocess.run(
        call_command(
            *common, "--goal", *map(str, GOAL), "--seed", "1", "--execute", "--plot", str(tmp_path)
        ),
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert ok.returncode == CALL_EXIT["success"] == 0, ok.stderr
    assert "peak |a|" in ok.stdout and "Aborted" not in ok.stderr
    assert "arm within" in ok.stdout  # --execute waited for /joint_states at the goal
    # Executed and recorded: the IMU beside the plan too.
    assert {p.name for p in tmp_path.iterdir()} == {"profiles.png", "imu.png", "convergence.png"}

    bad = subprocess.run(
        call_command(*common, "--goal", "0.4", "0.3", "0.9", "0"),
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert bad.returncode == CALL_EXIT["refused"] != 0
    assert "OUT_OF_LIMITS" in bad.stderr and "joint_z" in bad.stderr

    invalid = subprocess.run(
        call_command(*common, "--goal", *map(str, GOAL), "--optimizer", "simplex", "--json"),
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert invalid.returncode == CALL_EXIT["refused"]
    assert '"error": "INVALID_REQUEST"' in invalid.stdout and "INVALID_REQUEST" in invalid.stderr

    # Ctrl-C while a sim plan runs: the goal is cancelled, the best so far printed.
    process = subprocess.Popen(
        call_command(*common, "--goal", *map(str, GOAL), "--fitness", "sim", "--progress"),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    assert process.stderr is not None
    seen = ""
    while "2/" not in seen:  # the bar has shown two iterations
        chunk = process.stderr.read(1)
        assert chunk, f"call ended early: {seen}"
        seen += chunk
    process.send_signal(signal.SIGINT)
    out, err = process.communicate(timeout=60)
    assert process.returncode == CALL_EXIT["cancelled"], err
    assert "CANCELLED" in err and "Aborted" not in err
    assert "peak |a|" in out and "best plan so far" in out
    assert os.environ.get("ROS_AUTOMATIC_DISCOVERY_RANGE") == "LOCALHOST"
