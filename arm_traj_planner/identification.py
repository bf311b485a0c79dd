"""Identify the payload's slosh mode (f, zeta) from a sensor recording of its free decay.

Klipper's idea (measure the resonance, fit it, design for it) on this arm: an excitation move
sets the liquid sloshing, the sensors record it ringing down once the arm stands still, and a
damped sinusoid fitted to that free decay (decay_fit.py) gives the mode the liquid-aware
planner needs (``payload_frequency_hz``, ``payload_damping_ratio``). No ROS here: the planner
node's ``identify_payload`` service (payload_identifier.py) sends the move this module plans,
records, and calls :func:`identify_recording`; tests and benches call the same functions on
synthetic or simulated data.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from . import config as cfg
from .decay_fit import MIN_SAMPLES, DampedSinusoidFit, FitError, fit_damped_sinusoid
from .measurement import horizontal_imu_acceleration
from .planner import InvalidRequest, OutOfLimits, PlanningError, PlanRequest, ResultCode

FloatArray = NDArray[np.float64]

# Fitted oscillation RMS / residual RMS below this: the signal is noise. Fits to pure white
# noise give at most 0.3 (200 draws each of 300 and 1200 samples), so 3 keeps a 10x margin.
DEFAULT_MIN_SNR = 3.0
SOURCE_TOPICS = {"payload": "payload/displacement", "imu": "imu/data"}
"""Where the identification reads the liquid: ``payload`` (payload/displacement, the sim's
sensor of the liquid itself), ``imu`` (imu/data: the tool's horizontal acceleration, which the
liquid's reaction makes ring at the same mode; what a real arm has); ``auto`` tries them in
this order (config.IDENTIFY_SOURCES)."""


class IdentificationError(FitError):
    """The recording cannot give a mode: too short, too few samples, or below the noise."""


@dataclass(frozen=True)
class Identification:
    """What :func:`identify_mode` found: the fit and which recording gave it."""

    fit: DampedSinusoidFit
    source: str  # 'payload' or 'imu'
    decay_start: float  # s: where the free decay window began
    decay_end: float


def identify_mode(
    times: FloatArray,
    signals: FloatArray,
    decay_start: float,
    source: str,
    decay_end: float | None = None,
    min_snr: float = DEFAULT_MIN_SNR,
    low_hz: float = 0.2,
    high_hz: float | None = None,
) -> Identification:
    """Fit the free decay (samples at t >= decay_start, and <= decay_end if given) of one
    recording (N, channels); only channels that move are fitted. Raises IdentificationError if
    the window is too short or the fitted oscillation is below ``min_snr`` times the residual
    (the sensor sees noise, not the liquid)."""
    t = np.asarray(times, dtype=float)
    data = np.asarray(signals, dtype=float).reshape(t.size, -1)
    window = t >= decay_start
    if decay_end is not None:
        window &= t <= decay_end
    if np.count_nonzero(window) < MIN_SAMPLES:
        raise IdentificationError(
            f"{np.count_nonzero(window)} {source} samples in the free decay after "
            f"{decay_start:.3f} s; a fit needs at least {MIN_SAMPLES}"
        )
    window_data = data[window]
    spread = np.ptp(window_data, axis=0)
    moving = spread > 1e-3 * float(np.max(spread)) if np.max(spread) > 0 else spread > 0
    if not np.any(moving):
        raise IdentificationError(f"the {source} signal is constant over the free decay")
    fit = fit_damped_sinusoid(t[window], window_data[:, moving], low_hz, high_hz)
    if not fit.snr >= min_snr:
        raise IdentificationError(
            f"the {source} signal is below the noise: fitted oscillation {fit.snr:.3g}x the "
            f"residual RMS ({fit.residual_rms:.3g}), at least {min_snr:g}x needed"
        )
    return Identification(
        fit=fit,
        source=source,
        decay_start=float(t[window][0]),
        decay_end=float(t[window][-1]),
    )


# -- the procedure: options, the excitation move, the recording -------------------------------


class NoModeFound(PlanningError):
    """The recording shows no mode above the sensor's noise (or too little of it)."""

    code = ResultCode.INFEASIBLE


@dataclass(frozen=True)
class IdentifyOptions:
    """A resolved identify_payload request: axis 'x' or 'y'; amplitude m; duration s of free
    decay; source 'auto', 'payload' or 'imu'; min_snr; apply."""

    axis: str
    amplitude: float
    duration: float
    source: str
    min_snr: float
    apply: bool = False


def resolve_options(
    config: cfg.PlannerConfig,
    axis: str = "",
    amplitude: float = 0.0,
    duration: float = 0.0,
    source: str = "",
    apply: bool = False,
) -> IdentifyOptions:
    """A request's fields, 0 / '' taking the config's identify_* parameters. Raises
    InvalidRequest naming the field and the value allowed."""
    values: dict[str, Any] = {
        "identify_axis": axis or config.identify_axis,
        "identify_amplitude": amplitude if amplitude != 0.0 else config.identify_amplitude,
        "identify_duration": duration if duration != 0.0 else config.identify_duration,
        "identify_source": source or config.identify_source,
    }
    for name, value in values.items():
        try:
            cfg.PARAMETER_BY_NAME[name].check(value)
        except cfg.ConfigError as error:
            # "parameter 'identify_amplitude' = -1 is below ..." -> "amplitude = -1 is below ..."
            field_name = name.removeprefix("identify_")
            raise InvalidRequest(str(error).replace(f"parameter '{name}'", field_name)) from None
    return IdentifyOptions(
        axis=str(values["identify_axis"]),
        amplitude=float(values["identify_amplitude"]),
        duration=float(values["identify_duration"]),
        source=str(values["identify_source"]),
        min_snr=config.identify_min_snr,
        apply=bool(apply),
    )


def excitation_request(
    start: Sequence[float], options: IdentifyOptions, config: cfg.PlannerConfig
) -> PlanRequest:
    """The excitation move: ``amplitude`` along the axis from ``start`` (joint positions), in
    the positive direction if the axis has room, else the negative, planned as the shortest
    S-curve the limits allow (a short, sharp pulse rings every mode below a few Hz). Raises
    OutOfLimits if the axis has no room either way."""
    index = cfg.IDENTIFY_AXES.index(options.axis)
    goal = [float(v) for v in start]
    low, high = config.position_min[index], config.position_max[index]
    if goal[index] + options.amplitude <= high:
        goal[index] += options.amplitude
    elif goal[index] - options.amplitude >= low:
        goal[index] -= options.amplitude
    else:
        raise OutOfLimits(
            f"amplitude: {options.amplitude} m along {options.axis} from {goal[index]:.4g} m "
            f"leaves [{low}, {high}] m either way; move the arm or give a smaller amplitude"
        )
    return PlanRequest(
        start=tuple(float(v) for v in start),
        goal=tuple(goal),
        motion="joint",
        profile="scurve",
        optimizer="analytic",
        objective="duration",
        fitness="model",
    )


def return_request(here: Sequence[float], start: Sequence[float]) -> PlanRequest:
    """The way back after the recording: the smoothest S-curve in the time budget."""
    return PlanRequest(
        start=tuple(float(v) for v in here),
        goal=tuple(float(v) for v in start),
        motion="joint",
        profile="scurve",
        optimizer="analytic",
        objective="peak_accel_normalized",
        fitness="model",
    )


@dataclass(frozen=True)
class SensorRecording:
    """What the arm's sensors sent around an excitation, times in s on the arm's clock.

    payload_times (K,), payload_displacement (K, 2) m; imu_times (M,), imu_orientation_xyzw
    (M, 4), imu_linear_acceleration (M, 3) m/s^2 in the IMU frame (REP 145)."""

    payload_times: FloatArray
    payload_displacement: FloatArray
    imu_times: FloatArray
    imu_orientation_xyzw: FloatArray
    imu_linear_acceleration: FloatArray


def identify_recording(
    recording: SensorRecording,
    decay_start: float,
    decay_end: float,
    source: str,
    min_snr: float = DEFAULT_MIN_SNR,
) -> Identification:
    """The mode from the free decay [decay_start, decay_end] of ``source`` ('payload', 'imu',
    or 'auto': the payload sensor, else the IMU, whichever first shows the mode above the
    noise). Raises NoModeFound (INFEASIBLE) naming every source tried and why it failed (no
    samples, too few, below the noise)."""
    order = ("payload", "imu") if source == "auto" else (source,)
    reasons = []
    for name in order:
        if name == "payload":
            times, signal = recording.payload_times, recording.payload_displacement
        else:
            times = recording.imu_times
            signal = (
                horizontal_imu_acceleration(
                    recording.imu_orientation_xyzw, recording.imu_linear_acceleration
                )
                if times.size
                else np.zeros((0, 2))
            )
        if times.size == 0:
            reasons.append(f"no samples on {SOURCE_TOPICS[name]}")
            continue
        try:
            return identify_mode(
                times, signal, decay_start, name, decay_end=decay_end, min_snr=min_snr
            )
        except FitError as error:
            reasons.append(f"{SOURCE_TOPICS[name]}: {error}")
    raise NoModeFound("no slosh mode found: " + "; ".join(reasons))
