"""Tests of the joint-space trajectory and its sampling (arm_traj_planner.trajectory)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from arm_traj_planner.profiles import (
    AxisLimits,
    Cycloidal,
    DoubleS,
    Profile1D,
    ProfileError,
    shortest_duration,
)
from arm_traj_planner.trajectory import (
    JointSpaceTrajectory,
    Samples,
    Trajectory,
    sample,
    sample_times,
)

NAMES = ("x", "y", "z", "q")
LIMITS = (
    AxisLimits(v_max=1.0, a_max=2.0, j_max=20.0),
    AxisLimits(v_max=1.0, a_max=2.0, j_max=20.0),
    AxisLimits(v_max=0.5, a_max=1.0, j_max=10.0),
    AxisLimits(v_max=3.0, a_max=6.0, j_max=60.0),
)


def synchronized_trajectory(
    start: np.ndarray, goal: np.ndarray, duration: float | None = None
) -> JointSpaceTrajectory:
    """All four axes synchronised on the slowest axis (or on ``duration``)."""
    if duration is None:
        duration = max(
            shortest_duration(float(a), float(b), limits, "scurve")
            for a, b, limits in zip(start, goal, LIMITS, strict=True)
        )
    profiles = tuple(
        DoubleS.synchronized(float(a), float(b), limits, duration)
        for a, b, limits in zip(start, goal, LIMITS, strict=True)
    )
    return JointSpaceTrajectory(NAMES, profiles)


def mixed_trajectory() -> JointSpaceTrajectory:
    """Different profile kinds and durations, including a zero move."""
    profiles: tuple[Profile1D, ...] = (
        DoubleS.time_optimal(0.1, 0.6, LIMITS[0]),  # shorter than the others
        Cycloidal(-0.2, -0.5, 2.0, 0.3, 0.6),
        DoubleS.synchronized(0.3, 0.3, LIMITS[2], 2.0),  # zero move
        DoubleS.fixed_time(1.0, -1.0, 1.7, 0.4, 0.3, 0.0, 0.0),  # trapezoid
    )
    return JointSpaceTrajectory(NAMES, profiles)


def test_protocols_are_satisfied() -> None:
    trajectory = mixed_trajectory()
    assert isinstance(trajectory, Trajectory)
    for profile in trajectory.profiles:
        assert isinstance(profile, Profile1D)


def test_duration_and_peaks_per_joint() -> None:
    trajectory = mixed_trajectory()
    assert trajectory.duration == 2.0
    np.testing.assert_array_equal(
        trajectory.peak_velocity, [p.peak_velocity for p in trajectory.profiles]
    )
    np.testing.assert_array_equal(
        trajectory.peak_acceleration, [p.peak_acceleration for p in trajectory.profiles]
    )
    peak_jerk = trajectory.peak_jerk
    assert peak_jerk.shape == (4,)
    assert peak_jerk[2] == 0.0 and peak_jerk[3] == math.inf
    np.testing.assert_array_equal(trajectory.start, [0.1, -0.2, 0.3, 1.0])
    np.testing.assert_array_equal(trajectory.goal, [0.6, -0.5, 0.3, -1.0])


def test_at_time_shapes_and_values() -> None:
    trajectory = mixed_trajectory()
    positions, velocities, accelerations = trajectory.at_time(0.7)
    assert positions.shape == velocities.shape == accelerations.shape == (4,)
    assert trajectory.jerk_at(0.7).shape == (4,)
    times = np.linspace(-0.5, 2.5, 301)
    positions, velocities, accelerations = trajectory.at_time(times)
    assert positions.shape == velocities.shape == accelerations.shape == (301, 4)
    jerks = trajectory.jerk_at(times)
    assert jerks.shape == (301, 4)
    for column, profile in enumerate(trajectory.profiles):
        expected = profile.at_time(times)
        np.testing.assert_array_equal(positions[:, column], expected[0])
        np.testing.assert_array_equal(velocities[:, column], expected[1])
        np.testing.assert_array_equal(accelerations[:, column], expected[2])
        np.testing.assert_array_equal(jerks[:, column], profile.jerk_at(times))
    # The short joint rests at its goal once its own profile has ended.
    late = times > trajectory.profiles[0].duration
    assert np.all(positions[late, 0] == 0.6) and np.all(velocities[late, 0] == 0.0)


def test_sample_grid_rules() -> None:
    # Not a multiple of the period: 124 uniform samples (0 .. 1.23) plus the end.
    times = sample_times(1.2345, 100.0)
    assert len(times) == 125
    assert times[0] == 0.0 and times[-1] == 1.2345 and times[-2] == 1.23
    np.testing.assert_allclose(np.diff(times[:-1]), 0.01, rtol=1e-9)
    # An exact multiple: no duplicate end sample.
    times = sample_times(2.5, 100.0)
    assert len(times) == 251 and times[-1] == 2.5 and times[-2] == 2.49
    # A uniform sample closer than 1e-9 s to the end is dropped, one 2e-9 s away is kept.
    times = sample_times(1.23 + 5e-10, 100.0)
    assert times[-2] == 1.22 and times[-1] == 1.23 + 5e-10
    times = sample_times(1.23 + 2e-9, 100.0)
    assert times[-2] == 1.23
    # Zero duration: one sample; tiny duration: start and end.
    np.testing.assert_array_equal(sample_times(0.0, 100.0), [0.0])
    np.testing.assert_array_equal(sample_times(1e-10, 100.0), [0.0, 1e-10])
    # Uniform times are k / rate_hz, correctly rounded (not an accumulated k * period).
    times = sample_times(3.0, 7.0)
    assert [float(value) for value in times[:-1]] == [k / 7.0 for k in range(21)]
    assert times[-1] == 3.0
    for duration, rate in ((1.2345, 100.0), (2.5, 100.0), (0.37, 7.0), (3.0, 1000.0)):
        times = sample_times(duration, rate)
        assert np.all(np.diff(times) > 0.0)
        assert np.all(np.diff(times) <= 1.0 / rate * (1 + 1e-12))


def test_sample_end_points_are_exact() -> None:
    trajectory = mixed_trajectory()
    samples = sample(trajectory, rate_hz=100.0)
    assert isinstance(samples, Samples)
    assert samples.time[0] == 0.0 and samples.time[-1] == trajectory.duration
    assert samples.positions.shape == (len(samples.time), 4)
    assert samples.velocities.shape == samples.accelerations.shape == samples.positions.shape
    np.testing.assert_array_equal(samples.positions[0], trajectory.start)
    np.testing.assert_array_equal(samples.positions[-1], trajectory.goal)
    for values in (samples.velocities, samples.accelerations):
        assert np.all(values[0] == 0.0) and np.all(values[-1] == 0.0)


def test_sample_random_synchronized_moves() -> None:
    rng = np.random.default_rng(11)
    for _ in range(100):
        start = rng.uniform(-1.0, 1.0, 4)
        goal = start + rng.uniform(-1.0, 1.0, 4) * (rng.random(4) < 0.9)  # some zero moves
        trajectory = synchronized_trajectory(start, goal)
        samples = sample(trajectory, rate_hz=float(rng.choice([50.0, 100.0, 250.0, 1000.0])))
        assert samples.time[-1] == trajectory.duration
        assert np.all(np.diff(samples.time) > 0.0)
        np.testing.assert_array_equal(samples.positions[0], start)
        np.testing.assert_array_equal(samples.positions[-1], goal)
        assert np.all(samples.velocities[[0, -1]] == 0.0)
        assert np.all(samples.accelerations[[0, -1]] == 0.0)
        # Every synchronised axis takes the full duration, within its own limits.
        for profile, limits in zip(trajectory.profiles, LIMITS, strict=True):
            if profile.q1 != profile.q0:
                assert profile.duration == pytest.approx(trajectory.duration, rel=1e-12)
                assert isinstance(profile, DoubleS)
                assert max(profile.limit_ratios(limits)) <= 1.0 + 1e-9
        v_max = np.array([limits.v_max for limits in LIMITS])
        a_max = np.array([limits.a_max for limits in LIMITS])
        assert np.all(np.abs(samples.velocities) <= v_max * (1 + 1e-9))
        assert np.all(np.abs(samples.accelerations) <= a_max * (1 + 1e-9))
        # Positions integrate the velocities (trapezoid rule error bounded by jerk * dt^3).
        steps = np.diff(samples.time)[:, None]
        integrated = 0.5 * (samples.velocities[1:] + samples.velocities[:-1]) * steps
        tolerance = np.array([limits.j_max for limits in LIMITS]) * steps**3 / 4 + 1e-12
        assert np.all(np.abs(np.diff(samples.positions, axis=0) - integrated) <= tolerance)


def test_zero_duration_trajectory_gives_one_sample() -> None:
    trajectory = synchronized_trajectory(np.zeros(4) + 0.25, np.zeros(4) + 0.25)
    assert trajectory.duration == 0.0
    samples = sample(trajectory)
    np.testing.assert_array_equal(samples.time, [0.0])
    assert samples.positions.shape == (1, 4)
    np.testing.assert_array_equal(samples.positions[0], np.full(4, 0.25))
    assert np.all(samples.velocities == 0.0) and np.all(samples.accelerations == 0.0)


@pytest.mark.parametrize("rate_hz", [0.0, -10.0, math.nan, math.inf])
def test_bad_rate(rate_hz: float) -> None:
    with pytest.raises(ProfileError, match="rate_hz"):
        sample(mixed_trajectory(), rate_hz=rate_hz)


def test_bad_construction() -> None:
    profile = DoubleS.time_optimal(0.0, 1.0, LIMITS[0])
    with pytest.raises(ProfileError, match="joint_names"):
        JointSpaceTrajectory(("x", "x"), (profile, profile))
    with pytest.raises(ProfileError, match="joint_names"):
        JointSpaceTrajectory((), ())
    with pytest.raises(ProfileError, match="profiles"):
        JointSpaceTrajectory(("x", "y"), (profile,))
