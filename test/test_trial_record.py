"""A trial's recording in one message (RunTrial / TrialRecord) against the streamed topics.

One 240 Hz arm process in a namespace of its own; a SimEvaluator in this process measures on
it through DDS, the way the planner node does.
"""

from __future__ import annotations

import time
from collections.abc import Iterator
from dataclasses import asdict

import numpy as np
import pytest

pytestmark = pytest.mark.ros

JOINTS = ["joint_x", "joint_y", "joint_z", "joint_q"]
START = [0.1, 0.1, 0.05, 0.0]
GOAL = [0.4, 0.3, 0.15, 1.5708]
NAMESPACE = "record_arm"


@pytest.fixture(scope="module")
def arm(tmp_path_factory: pytest.TempPathFactory) -> Iterator[tuple[object, object]]:
    """(record evaluator, stream evaluator) over one sim process, and the planned move."""
    import rclpy

    from arm_traj_planner.bringup import Bringup, node_commands
    from arm_traj_planner.client import PlannerClient
    from arm_traj_planner.sim_evaluator import SimEvaluator

    log_dir = tmp_path_factory.mktemp("record_logs")
    _, command = node_commands(sims=1, sim_overrides=["physics_rate_hz:=240.0"])[1]
    sim = Bringup()
    sim.start(NAMESPACE, [*command, "-r", f"__ns:=/{NAMESPACE}"], log_dir=log_dir)
    if not rclpy.ok():
        rclpy.init()
    client = PlannerClient("record_test_client")
    stream_parent = rclpy.create_node("record_test_streams")  # channel nodes take its name
    evaluators = [
        SimEvaluator(parent, [NAMESPACE], JOINTS, 5.0, 1.0, 100.0, 20.0, transport=transport)
        for parent, transport in ((client.node, "record"), (stream_parent, "stream"))
    ]
    try:
        deadline = time.monotonic() + 60.0
        while not all(e.channels[0].available() for e in evaluators):
            assert time.monotonic() < deadline, f"the sim did not come up: {sim.failed()}"
            time.sleep(0.1)
        yield evaluators[0], evaluators[1]
    finally:
        for evaluator in evaluators:
            evaluator.close()
        stream_parent.destroy_node()
        client.close()
        sim.stop()


def default_move() -> object:
    from arm_traj_planner import config as cfg
    from arm_traj_planner.planner import PlanRequest, plan

    return plan(
        PlanRequest(start=START, goal=GOAL, optimizer="none"), cfg.PlannerConfig()
    ).trajectory


def test_record_and_streams_of_one_trial_give_the_same_measurement(arm) -> None:
    """RunTrial with stream = true: the reply's record and the topics carry the same trial;
    the Recordings are equal array for array and so are the Measurements."""
    record, _ = arm
    channel = record.channels[0]
    channel.stream_records = True
    try:
        measurement = record([default_move()])[0]
    finally:
        channel.stream_records = False
    prepared = record._prepare(default_move(), channel)
    channel.stream_records = True
    try:
        recorded = channel.run(prepared.message, prepared.start, prepared.duration, 1.0, 5.0)
    finally:
        channel.stream_records = False
    streamed = channel.last_streamed
    for name, value in asdict(recorded).items():
        assert np.array_equal(value, getattr(streamed, name)), name
    assert recorded.imu_times.size >= 400 and recorded.payload_times.size >= 200
    from arm_traj_planner.measurement import measure

    from_record = measure(recorded, prepared.trajectory.at_time, prepared.duration, 20.0)
    from_streams = measure(streamed, prepared.trajectory.at_time, prepared.duration, 20.0)
    for name, value in asdict(from_record).items():
        assert np.array_equal(value, getattr(from_streams, name)), name
        assert np.array_equal(value, getattr(measurement, name)), name  # trials repeat exactly


def test_record_trial_is_the_streamed_trial(arm) -> None:
    """The same candidate through run_trial and through reset + trajectory topic + streams:
    the same physics, up to the last bits of the reference times (k dt in a record trial,
    sim clock minus start in a streamed one)."""
    record, stream = arm
    move = default_move()
    by_record = record([move])[0]
    by_streams = stream([move])[0]
    np.testing.assert_allclose(by_record.peak_acceleration, by_streams.peak_acceleration, rtol=1e-6)
    np.testing.assert_allclose(by_record.peak_jerk, by_streams.peak_jerk, rtol=1e-6)
    assert by_record.tracking_error == pytest.approx(by_streams.tracking_error, rel=1e-6)
    # The residual comes from an iterative fit of the free decay (decay_fit: it stops when f
    # and zeta move by < 1e-9 relative), so last-bit differences may end it an iteration
    # apart: compare it to the fit's own precision, not to the physics'.
    assert by_record.residual_vibration == pytest.approx(
        by_streams.residual_vibration, rel=1e-4, abs=1e-12
    )


def test_bad_trial_is_refused_with_the_reason(arm) -> None:
    from arm_traj_interfaces.srv import RunTrial

    record, _ = arm
    channel = record.channels[0]
    request = RunTrial.Request()
    request.positions = [0.1, 0.1]
    request.settle_time = 1.0
    future = channel._run_trial.call_async(request)
    deadline = time.monotonic() + 10.0
    while not future.done():
        assert time.monotonic() < deadline
        time.sleep(0.01)
    assert not future.result().success
    assert "positions needs 4 values" in future.result().message
    request.positions = START
    request.joint_names = JOINTS
    request.times = [0.0, 0.5, 1.0]
    request.point_positions = [0.1] * 5
    reply = channel._run_trial.call_async(request)
    deadline = time.monotonic() + 10.0
    while not reply.done():
        assert time.monotonic() < deadline
        time.sleep(0.01)
    assert not reply.result().success
    assert "point_positions has 5 values, not 3 points x 4 joints" in reply.result().message


def test_trial_arrays_carry_what_the_trajectory_message_carries() -> None:
    """conv.trial_request against conv.trajectory_to_msg for the same samples: the same
    points, the same time_from_start as the arm reads it, near-duplicate end dropped alike."""
    from arm_traj_planner import ros_conversions as conv
    from arm_traj_planner.trajectory import Samples

    times = np.array([0.0, 0.01, 0.02, 0.03, 0.03 + 2e-10])  # the end within a ns
    positions = np.column_stack([times * (joint + 1) for joint in range(4)])
    samples = Samples(times, positions, positions * 2.0, positions * 3.0)
    message = conv.trajectory_to_msg(JOINTS, samples)
    names, point_times, p, v, a = conv.trial_points(conv.trial_request(JOINTS, samples, START, 1.0))
    assert names == JOINTS
    expected = [conv.duration_seconds(point.time_from_start) for point in message.points]
    assert point_times.tolist() == expected and len(expected) == 4
    assert np.array_equal(p, [list(point.positions) for point in message.points])
    assert np.array_equal(v, [list(point.velocities) for point in message.points])
    assert np.array_equal(a, [list(point.accelerations) for point in message.points])
