"""From sensor recordings of one run to a :class:`~arm_traj_planner.objectives.Measurement`.

This is the arithmetic of ``fitness: sim`` (paper section 3.3, step 4: "the fitness value is
calculated using sensor information"), kept free of ROS so it is tested on synthetic signals.
The ROS side (sim_evaluator.py) records /joint_states, imu/data and payload/displacement
and hands the arrays here.

Per axis (Eq. 27): X, Y, Z are the tool's linear acceleration along the world axes, from the
IMU's specific force rotated into the world frame with gravity removed; Q is the angular
acceleration about the vertical axis, the time derivative of the gyro's yaw rate. Impact
(jerk) is the derivative of that acceleration after a zero-phase low-pass filter, because
differentiating raw sampled acceleration amplifies sample noise into meaningless spikes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from .decay_fit import MIN_SAMPLES, FitError, fit_damped_sinusoid
from .objectives import Measurement

FloatArray = NDArray[np.float64]
STANDARD_GRAVITY = 9.81  # m/s^2, what the simulated arm uses
RESIDUAL_FIT_MIN_R_SQUARED = 0.9  # below: the free decay is not a clean mode; take the samples
FREE_DECAY_DELAY_S = 0.1  # s after a move's end: the 20 Hz servo has settled, the liquid is free


def _butterworth_biquad(cutoff_hz: float, rate_hz: float) -> tuple[FloatArray, FloatArray]:
    """2nd-order low-pass Butterworth (b, a) by the bilinear transform with pre-warping."""
    if not 0.0 < cutoff_hz < rate_hz / 2.0:
        raise ValueError(f"cutoff {cutoff_hz} Hz must be in (0, {rate_hz / 2.0}) Hz (Nyquist)")
    warped = math.tan(math.pi * cutoff_hz / rate_hz)
    norm = 1.0 + math.sqrt(2.0) * warped + warped * warped
    b0 = warped * warped / norm
    b = np.array([b0, 2.0 * b0, b0])
    a = np.array(
        [
            1.0,
            2.0 * (warped * warped - 1.0) / norm,
            (1.0 - math.sqrt(2.0) * warped + warped * warped) / norm,
        ]
    )
    return b, a


def _lfilter(b: FloatArray, a: FloatArray, signal: FloatArray) -> FloatArray:
    """Direct form II transposed biquad, started at the steady state of the first sample."""
    # Plain floats: numpy scalar arithmetic would make this loop ~5x slower.
    b0, b1, b2 = (float(v) for v in b)
    a1, a2 = float(a[1]), float(a[2])
    values = signal.tolist()
    output = [0.0] * len(values)
    # Steady-state initial conditions for a constant input equal to the first sample, so a
    # signal that starts at rest (or at +g) does not ring at the start.
    first = values[0]  # unit DC gain: at steady state the output equals the input
    z1 = first * (1.0 - b0)
    z2 = first * (b2 - a2)
    for index, value in enumerate(values):
        result = b0 * value + z1
        z1 = b1 * value - a1 * result + z2
        z2 = b2 * value - a2 * result
        output[index] = result
    return np.asarray(output)


def zero_phase_lowpass(signal: FloatArray, cutoff_hz: float, rate_hz: float) -> FloatArray:
    """Forward-backward 2nd-order Butterworth (effective 4th order, no phase lag), per column.

    The ends are padded by odd reflection (as scipy's filtfilt does) so the filter's start-up
    does not show up as a transient at either end of the recording.
    """
    data = np.asarray(signal, dtype=float)
    if data.shape[0] < 4:
        return data.copy()
    b, a = _butterworth_biquad(cutoff_hz, rate_hz)
    pad = min(data.shape[0] - 1, 3 * int(rate_hz / cutoff_hz) + 6)
    columns = data.reshape(data.shape[0], -1)
    result = np.empty_like(columns)
    for column in range(columns.shape[1]):
        x = columns[:, column]
        padded = np.concatenate([2 * x[0] - x[pad:0:-1], x, 2 * x[-1] - x[-2 : -pad - 2 : -1]])
        forward = _lfilter(b, a, padded)
        backward = _lfilter(b, a, forward[::-1])[::-1]
        result[:, column] = backward[pad : pad + x.size]
    return result.reshape(data.shape)


def _derivative(times: FloatArray, values: FloatArray) -> FloatArray:
    return np.gradient(values, times, axis=0)


def rotate_to_world(orientation_xyzw: FloatArray, vectors: FloatArray) -> FloatArray:
    """Rotate (N, 3) vectors from the body frame into the world by (N, 4) unit quaternions."""
    x, y, z, w = (orientation_xyzw[:, i] for i in range(4))
    q_vec = np.stack([x, y, z], axis=1)
    t = 2.0 * np.cross(q_vec, vectors)
    return vectors + w[:, None] * t + np.cross(q_vec, t)


def horizontal_imu_acceleration(
    orientation_xyzw: FloatArray, specific_force: FloatArray
) -> FloatArray:
    """The tool's horizontal (world x, y) acceleration (N, 2) in m/s^2 from the IMU's specific
    force (N, 3, IMU frame, REP 145) and orientation (N, 4): rotated into the world; gravity is
    vertical, so it drops out of these two components."""
    world = rotate_to_world(np.asarray(orientation_xyzw), np.asarray(specific_force))
    return world[:, :2]


def residual_vibration(
    times: FloatArray, displacement: FloatArray, end: float, free_after: float = FREE_DECAY_DELAY_S
) -> float:
    """The payload's residual vibration (m) after a move that ends at ``end`` (s): the
    amplitude of its free oscillation, the largest norm over its axes at t >= end.

    After the servo has settled (``free_after`` s past the end) the liquid rings freely, so a
    damped sinusoid fitted to those samples (decay_fit.fit_damped_sinusoid) is the
    continuous oscillation, and its largest norm from ``end`` on is exact whatever the sample
    rate. The largest sample instead reads low by up to 1 - cos(pi f / rate) at each peak:
    at the trials' ~60 Hz the 4 Hz residual came out 3-6 % low (issue 9, bench/sim.py). Where
    the fit does not hold (too few samples, no clean decay: R^2 < RESIDUAL_FIT_MIN_R_SQUARED,
    or no damping) the largest sample after ``end`` is returned; 0.0 when there is none."""
    times = np.asarray(times, dtype=float)
    displacement = np.asarray(displacement, dtype=float)
    after = times > end
    if not np.any(after):
        return 0.0
    largest = float(np.max(np.linalg.norm(displacement[after], axis=1)))
    free = times >= end + free_after
    if largest == 0.0 or np.count_nonzero(free) < MIN_SAMPLES:
        return largest
    samples = displacement[free]
    spread = np.ptp(samples, axis=0)
    moving = spread > 1e-6 * float(np.max(spread))
    try:
        fit = fit_damped_sinusoid(times[free], samples[:, moving])
    except FitError:
        return largest
    if fit.r_squared < RESIDUAL_FIT_MIN_R_SQUARED or fit.damping_ratio <= 0.0:
        return largest
    return fit.largest_norm_after(end)


@dataclass(frozen=True)
class Recording:
    """What the sensors reported during one run, times in s from the trajectory's start.

    joint_times (N,), joint_positions (N, 4): /joint_states; imu_times (M,),
    imu_linear_acceleration (M, 3) specific force in the IMU frame (m/s^2, REP 145),
    imu_angular_velocity (M, 3) rad/s in the IMU frame, imu_orientation_xyzw (M, 4);
    payload_times (K,), payload_displacement (K, 2 or 3) m relative to the tool.
    """

    joint_times: FloatArray
    joint_positions: FloatArray
    imu_times: FloatArray
    imu_linear_acceleration: FloatArray
    imu_angular_velocity: FloatArray
    imu_orientation_xyzw: FloatArray
    payload_times: FloatArray
    payload_displacement: FloatArray


def measure(
    recording: Recording,
    planned_positions_at: object,
    duration: float,
    filter_cutoff_hz: float = 20.0,
    gravity: float = STANDARD_GRAVITY,
) -> Measurement:
    """The Measurement of one run.

    planned_positions_at: the planned trajectory's ``at_time`` (for the tracking error);
    duration: the planned duration (s); the payload's residual vibration is its largest
    displacement after ``duration`` (:func:`residual_vibration`: from a fit of the free decay).
    """
    if recording.imu_times.size < 8 or recording.joint_times.size < 2:
        raise ValueError("too few sensor samples to measure the run")
    imu_rate = (recording.imu_times.size - 1) / float(
        recording.imu_times[-1] - recording.imu_times[0]
    )
    cutoff = min(filter_cutoff_hz, 0.45 * imu_rate)
    world_specific_force = rotate_to_world(
        recording.imu_orientation_xyzw, recording.imu_linear_acceleration
    )
    linear_acceleration = world_specific_force - np.array([0.0, 0.0, gravity])
    world_rate = rotate_to_world(recording.imu_orientation_xyzw, recording.imu_angular_velocity)
    filtered_linear = zero_phase_lowpass(linear_acceleration, cutoff, imu_rate)
    filtered_yaw_rate = zero_phase_lowpass(world_rate[:, 2], cutoff, imu_rate)
    yaw_acceleration = _derivative(recording.imu_times, filtered_yaw_rate)
    axis_acceleration = np.column_stack([filtered_linear, yaw_acceleration])
    axis_jerk = _derivative(recording.imu_times, axis_acceleration)

    planned = planned_positions_at(recording.joint_times)  # type: ignore[operator]
    planned_positions = planned[0] if isinstance(planned, tuple) else planned
    tracking = recording.joint_positions - planned_positions
    residual = residual_vibration(
        recording.payload_times, recording.payload_displacement, float(duration)
    )
    return Measurement(
        peak_acceleration=np.max(np.abs(axis_acceleration), axis=0),
        peak_jerk=np.max(np.abs(axis_jerk), axis=0),
        duration=float(duration),
        tracking_error=float(np.sqrt(np.mean(tracking**2))),
        residual_vibration=residual,
    )
