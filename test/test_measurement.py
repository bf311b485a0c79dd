"""measure() and its filter on synthetic recordings (no ROS): the arithmetic of fitness 'sim'."""

from __future__ import annotations

import math

import numpy as np
import pytest

from arm_traj_planner.measurement import (
    STANDARD_GRAVITY,
    Recording,
    measure,
    rotate_to_world,
    zero_phase_lowpass,
)

RATE_HZ = 120.0  # the sim's trial IMU rate
DURATION_S = 3.0
SETTLE_S = 1.0


def yaw_quaternions(yaw: np.ndarray) -> np.ndarray:
    """(N, 4) xyzw quaternions of rotations by ``yaw`` (rad) about the world z axis."""
    return np.column_stack(
        [np.zeros_like(yaw), np.zeros_like(yaw), np.sin(yaw / 2), np.cos(yaw / 2)]
    )


def recording(
    world_acceleration: np.ndarray,
    yaw: np.ndarray | None = None,
    yaw_rate: np.ndarray | None = None,
    payload: np.ndarray | None = None,
    positions: np.ndarray | None = None,
) -> Recording:
    """A Recording an ideal IMU (at RATE_HZ over the move and the settle time) would give for a
    tool with world acceleration (N, 3) and heading ``yaw`` (N,)."""
    times = np.arange(world_acceleration.shape[0]) / RATE_HZ
    yaw = np.zeros_like(times) if yaw is None else yaw
    yaw_rate = np.zeros_like(times) if yaw_rate is None else yaw_rate
    orientation = yaw_quaternions(yaw)
    inverse = orientation * np.array([-1.0, -1.0, -1.0, 1.0])
    specific_force_world = world_acceleration + np.array([0.0, 0.0, STANDARD_GRAVITY])
    body_force = rotate_to_world(inverse, specific_force_world)  # world -> body
    body_rate = rotate_to_world(inverse, np.column_stack([0 * times, 0 * times, yaw_rate]))
    return Recording(
        joint_times=times,
        joint_positions=np.zeros((times.size, 4)) if positions is None else positions,
        imu_times=times,
        imu_linear_acceleration=body_force,
        imu_angular_velocity=body_rate,
        imu_orientation_xyzw=orientation,
        payload_times=times,
        payload_displacement=np.zeros((times.size, 2)) if payload is None else payload,
    )


def at_rest(times: np.ndarray) -> np.ndarray:
    return np.zeros((np.size(times), 4))


def sine_burst(times: np.ndarray, amplitude: float, period: float) -> np.ndarray:
    """One full period of A sin(2 pi t / T) starting at 0.5 s, zero elsewhere (m/s^2)."""
    phase = (times - 0.5) / period
    return np.where((phase >= 0) & (phase <= 1), amplitude * np.sin(2 * math.pi * phase), 0.0)


TIMES = np.arange(round((DURATION_S + SETTLE_S) * RATE_HZ) + 1) / RATE_HZ


def test_at_rest_gravity_is_removed():
    measurement = measure(recording(np.zeros((TIMES.size, 3))), at_rest, DURATION_S)
    assert measurement.peak_acceleration == pytest.approx([0, 0, 0, 0], abs=1e-9)
    assert measurement.peak_jerk == pytest.approx([0, 0, 0, 0], abs=1e-9)
    assert measurement.tracking_error == 0.0 and measurement.residual_vibration == 0.0


def test_known_acceleration_profile_gives_its_peaks_per_axis():
    # A 1 s sine burst is far below the 20 Hz cutoff: its peak passes the filter unchanged.
    acceleration = np.column_stack(
        [
            sine_burst(TIMES, 1.5, 1.0),
            sine_burst(TIMES, -0.8, 1.0),
            sine_burst(TIMES, 0.3, 1.0),
        ]
    )
    measurement = measure(recording(acceleration), at_rest, DURATION_S)
    assert measurement.peak_acceleration[:3] == pytest.approx([1.5, 0.8, 0.3], rel=0.01)
    # Jerk of A sin(2 pi t) peaks at 2 pi A (smoothed only at the burst's kinks).
    assert measurement.peak_jerk[0] == pytest.approx(2 * math.pi * 1.5, rel=0.1)


def test_rotation_of_the_imu_frame_is_undone():
    # The tool turns through 90 degrees while accelerating along world X: the body-frame
    # reading swings from x to y, the world-frame measurement must not.
    yaw = np.clip(TIMES / DURATION_S, 0, 1) * math.pi / 2
    acceleration = np.column_stack([sine_burst(TIMES, 1.0, 1.0), 0 * TIMES, 0 * TIMES])
    measurement = measure(recording(acceleration, yaw=yaw), at_rest, DURATION_S)
    assert measurement.peak_acceleration[0] == pytest.approx(1.0, rel=0.01)
    assert measurement.peak_acceleration[1] == pytest.approx(0.0, abs=1e-6)


def test_yaw_acceleration_is_the_derivative_of_the_gyro_rate():
    # Yaw rate w(t) = A (1 - cos(2 pi t / T)) / 2 over 1 s: angular acceleration peaks at pi A / T.
    phase = np.clip((TIMES - 0.5) / 1.0, 0, 1)
    rate = 2.0 * (1 - np.cos(2 * math.pi * phase)) / 2
    yaw = np.cumsum(rate) / RATE_HZ
    measurement = measure(
        recording(np.zeros((TIMES.size, 3)), yaw=yaw, yaw_rate=rate), at_rest, DURATION_S
    )
    assert measurement.peak_acceleration[3] == pytest.approx(math.pi * 2.0, rel=0.02)


def test_residual_vibration_is_the_largest_displacement_after_the_end():
    payload = np.zeros((TIMES.size, 2))
    payload[TIMES < DURATION_S, 0] = 0.05  # during the move: not residual
    after = TIMES > DURATION_S
    payload[after, 0] = 0.003 * np.cos(2 * math.pi * 4 * (TIMES[after] - DURATION_S))
    payload[after, 1] = 0.004 * np.cos(2 * math.pi * 4 * (TIMES[after] - DURATION_S))
    measurement = measure(recording(np.zeros((TIMES.size, 3)), payload=payload), at_rest, 3.0)
    assert measurement.residual_vibration == pytest.approx(0.005, rel=1e-6)


def test_tracking_error_is_the_rms_against_the_plan():
    positions = np.zeros((TIMES.size, 4))
    positions[:, 0] = 0.002
    measurement = measure(
        recording(np.zeros((TIMES.size, 3)), positions=positions), at_rest, DURATION_S
    )
    assert measurement.tracking_error == pytest.approx(0.002 / 2, rel=1e-9)  # 1 of 4 joints


def test_filter_has_no_phase_lag_and_passes_the_band():
    signal = np.sin(2 * math.pi * 2.0 * TIMES)  # 2 Hz, well inside a 20 Hz cutoff
    filtered = zero_phase_lowpass(signal, 20.0, RATE_HZ)
    middle = slice(60, -60)
    assert np.max(np.abs(filtered[middle] - signal[middle])) < 2e-3
    lags = np.arange(-5, 6)
    correlation = [np.dot(np.roll(filtered, lag)[middle], signal[middle]) for lag in lags]
    assert lags[int(np.argmax(correlation))] == 0


def test_filter_removes_noise_above_the_cutoff():
    noise = np.sin(2 * math.pi * 50.0 * TIMES)  # 50 Hz, far above 20 Hz
    assert np.max(np.abs(zero_phase_lowpass(noise, 20.0, RATE_HZ)[20:-20])) < 0.05


def test_too_few_samples_is_an_error():
    short = recording(np.zeros((5, 3)))
    with pytest.raises(ValueError, match="too few"):
        measure(short, at_rest, DURATION_S)
