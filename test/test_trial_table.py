"""A trial as one reference table: TrajectoryFollower.reference_table against reference()."""

from __future__ import annotations

import numpy as np
import pytest

from sim_bridge.trajectory_follower import TrajectoryFollower, validate

JOINTS = ["joint_x", "joint_y", "joint_z", "joint_q"]


@pytest.mark.parametrize(
    ("velocities", "accelerations", "first_time"),
    [(True, True, 0.0), (True, True, 0.05), (True, False, 0.0), (False, False, 0.02)],
)
def test_reference_table_is_reference_bit_for_bit(
    velocities: bool, accelerations: bool, first_time: float
) -> None:
    times = np.linspace(0.0, 3.0, 301) + first_time
    positions = np.column_stack([0.2 + 0.1 * np.sin(times + joint) for joint in range(4)])
    speed = np.gradient(positions, times, axis=0)
    speed[-1] = 0.0
    empty = [[] for _ in times]
    points = validate(
        JOINTS,
        JOINTS,
        times,
        positions,
        speed if velocities else empty,
        np.gradient(speed, times, axis=0) if accelerations else empty,
    )
    initial = (positions[0] * 0.9, np.full(4, 0.01), np.zeros(4))
    follower = TrajectoryFollower(points, 0.0, initial, initial_time=0.0)
    elapsed = np.arange(900) / 240.0 - 0.01  # before, during and after the points
    table = follower.reference_table(elapsed)
    for column, values in enumerate(table):
        one_by_one = np.array([follower.reference(t)[column] for t in elapsed])
        assert np.array_equal(values, one_by_one)
