"""The JTC rules of the simulated arm (sim_bridge/trajectory_follower.py), without ROS."""

from __future__ import annotations

import numpy as np
import pytest

from sim_bridge.trajectory_follower import TrajectoryFollower, TrajectoryRejected, validate

JOINTS = ["joint_x", "joint_y", "joint_z", "joint_q"]
REST = (np.zeros(4), np.zeros(4), np.zeros(4))


def quintic_points(start: float, goal: float, duration: float, count: int):
    """Knots of a rest-to-rest quintic on all joints: times, p, v, a (per joint the same)."""
    times = np.linspace(duration / count, duration, count)
    tau = times / duration
    s = tau**3 * (10 - 15 * tau + 6 * tau**2)
    ds = 30 * tau**2 * (1 - tau) ** 2 / duration
    dds = 60 * tau * (1 - 3 * tau + 2 * tau**2) / duration**2
    delta = goal - start
    return (
        times.tolist(),
        [[start + delta * v] * 4 for v in s],
        [[delta * v] * 4 for v in ds],
        [[delta * v] * 4 for v in dds],
    )


def follower(start_time: float = 0.0, initial=REST, goal: float = 0.2, duration: float = 2.0):
    times, p, v, a = quintic_points(float(initial[0][0]), goal, duration, 20)
    return TrajectoryFollower(validate(JOINTS, JOINTS, times, p, v, a), start_time, initial)


def test_quintic_interpolation_is_exact_at_the_knots():
    times, p, v, a = quintic_points(0.0, 0.2, 2.0, 20)
    f = follower(start_time=10.0)
    for t, position, velocity, acceleration in zip(times, p, v, a, strict=True):
        reference = f.reference(10.0 + t - 1e-12)
        assert reference[0] == pytest.approx(position, abs=1e-9)
        assert reference[1] == pytest.approx(velocity, abs=1e-6)
        assert reference[2] == pytest.approx(acceleration, abs=1e-3)


def test_hold_after_the_end_at_rest():
    f = follower()
    position, velocity, acceleration = f.reference(5.0)
    assert position == pytest.approx([0.2] * 4) and not velocity.any() and not acceleration.any()
    assert f.finished(2.0) and not f.finished(1.999)


def test_replacement_starts_from_the_running_reference():
    first = follower()
    switch = 0.77  # mid-segment, moving
    initial = first.reference(switch)
    second = follower(start_time=switch, initial=initial, goal=0.05)
    for derivative in range(3):
        assert second.reference(switch)[derivative] == pytest.approx(initial[derivative])
    # And the reference stays continuous just after the switch (no jump in position).
    step = 1e-4
    before, after = first.reference(switch - step)[0], second.reference(switch + step)[0]
    assert np.max(np.abs(after - before)) < 10 * step * np.max(np.abs(initial[1])) + 1e-9


@pytest.mark.parametrize(
    ("names", "times", "positions", "velocities", "words"),
    [
        (JOINTS[:3], [1.0], [[0.1] * 3], [], "missing"),
        ([*JOINTS, "joint_w"], [1.0], [[0.1] * 5], [], "unknown"),
        (JOINTS, [1.0, 1.0], [[0.1] * 4] * 2, [], "increase strictly"),
        (JOINTS, [1.0], [[0.1] * 3], [], "positions"),
        (JOINTS, [1.0], [[0.1] * 4], [[0.5] * 4], "final velocity"),
        (JOINTS, [1.0], [[0.1, 0.1, 0.9, 0.0]], [], "outside"),
        (JOINTS, [], [], [], "no points"),
    ],
)
def test_validate_rejects_what_jtc_rejects(names, times, positions, velocities, words):
    with pytest.raises(TrajectoryRejected, match=words):
        validate(
            JOINTS,
            names,
            times,
            positions,
            velocities,
            [],
            [0.0, 0.0, 0.0, -3.2],
            [0.6, 0.6, 0.3, 3.2],
        )


def test_validate_reorders_joints_into_the_arms_order():
    points = validate(JOINTS, JOINTS[::-1], [1.0], [[4.0, 3.0, 2.0, 1.0]], [], [])
    assert points.positions[0].tolist() == [1.0, 2.0, 3.0, 4.0]
    assert points.velocities is None
