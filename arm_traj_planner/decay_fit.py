"""A damped sinusoid fitted by least squares: the free decay of a mode, on any channels.

Used by the measured residual vibration (measurement.py: the exact amplitude of the payload's
free oscillation, whatever the sample rate) and by the slosh-mode identification
(identification.py). No ROS.

The model: one shared decay rate sigma and damped angular frequency w_d, per channel a cosine
and sine amplitude and an offset::

    y_c(t) = exp(-sigma tau) (A_c cos(w_d tau) + B_c sin(w_d tau)) + m_c,   tau = t - t_0

started from the spectral peak (zero-padded, Hann-windowed FFT, parabolic refinement) and the
logarithmic decrement of the per-period peaks, then refined by Levenberg-Marquardt with the
analytic Jacobian. The mode is f = sqrt(w_d^2 + sigma^2) / 2 pi, zeta = sigma / (2 pi f).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]

MIN_SAMPLES = 12
MIN_CYCLES = 1.5  # a decay window must hold this many periods for a frequency to mean much


class FitError(ValueError):
    """The samples cannot give a damped sinusoid: too few, too short, constant, non-finite."""


@dataclass(frozen=True)
class DampedSinusoidFit:
    """A least-squares damped sinusoid, shared by every channel of a recording.

    frequency_hz: undamped natural frequency f (Hz); damping_ratio: zeta; t0: s, the time the
    amplitudes refer to; cosine, sine, offset: (channels,) in the signal's unit;
    r_squared: 1 - SS_res / SS_tot over all channels (SS_tot about each channel's mean);
    residual_rms: RMS of the residual (signal unit); snr: RMS of the fitted oscillation over
    residual_rms; samples: samples per channel used; iterations: Levenberg-Marquardt steps.
    """

    frequency_hz: float
    damping_ratio: float
    t0: float
    cosine: FloatArray
    sine: FloatArray
    offset: FloatArray
    r_squared: float
    residual_rms: float
    snr: float
    samples: int
    iterations: int

    @property
    def decay_rate(self) -> float:
        """sigma = zeta 2 pi f (1/s)."""
        return self.damping_ratio * 2.0 * math.pi * self.frequency_hz

    @property
    def damped_angular_frequency(self) -> float:
        """w_d = 2 pi f sqrt(1 - zeta^2) (rad/s)."""
        omega = 2.0 * math.pi * self.frequency_hz
        return omega * math.sqrt(max(0.0, 1.0 - self.damping_ratio**2))

    @property
    def amplitude(self) -> FloatArray:
        """Per channel, the oscillation's amplitude at t0 (signal unit)."""
        return np.hypot(self.cosine, self.sine)

    def oscillation(self, times: FloatArray) -> FloatArray:
        """The fitted oscillation without its offsets at ``times`` (s): (N, channels)."""
        tau = np.asarray(times, dtype=float)[:, None] - self.t0
        phase = self.damped_angular_frequency * tau
        envelope = np.exp(-self.decay_rate * tau)
        return envelope * (self.cosine * np.cos(phase) + self.sine * np.sin(phase))

    def __call__(self, times: FloatArray) -> FloatArray:
        """The fitted signal (with offsets) at ``times`` (s): (N, channels)."""
        return self.oscillation(times) + self.offset

    def largest_norm_after(self, start: float, points_per_period: int = 400) -> float:
        """The largest Euclidean norm over the channels of the fitted oscillation at t >= start:
        the exact peak, not the largest of whichever samples the sensor happened to take.

        With sigma > 0 the envelope only shrinks, so the peak lies within the first period
        after ``start`` (an elliptical 2-D motion peaks once per half period)."""
        period = 1.0 / max(self.frequency_hz, 1e-9)
        times = start + np.linspace(0.0, period, points_per_period + 1)
        return float(np.max(np.linalg.norm(self.oscillation(times), axis=1)))


def spectral_peak(times: FloatArray, signals: FloatArray, low_hz: float, high_hz: float) -> float:
    """The frequency (Hz) of the largest peak of the summed power spectra in [low_hz, high_hz]:
    uniform samples assumed, Hann window, 16x zero padding, parabolic refinement."""
    data = np.asarray(signals, dtype=float).reshape(len(times), -1)
    rate = (len(times) - 1) / float(times[-1] - times[0])
    window = np.hanning(len(times))[:, None]
    padded = 16 * int(2 ** math.ceil(math.log2(len(times))))
    spectrum = np.abs(np.fft.rfft((data - data.mean(axis=0)) * window, n=padded, axis=0)) ** 2
    power = spectrum.sum(axis=1)
    frequencies = np.fft.rfftfreq(padded, d=1.0 / rate)
    inside = np.flatnonzero((frequencies >= low_hz) & (frequencies <= high_hz))
    if inside.size < 3:
        raise FitError(
            f"no spectral bins in [{low_hz:.3g}, {high_hz:.3g}] Hz at {rate:.3g} Hz sampling"
        )
    best = int(inside[np.argmax(power[inside])])
    if 0 < best < len(power) - 1:
        left, centre, right = np.log(power[best - 1 : best + 2] + 1e-300)
        curvature = left - 2.0 * centre + right
        if curvature < 0.0:
            shift = 0.5 * (left - right) / curvature
            return float(frequencies[best] + shift * (frequencies[1] - frequencies[0]))
    return float(frequencies[best])


def log_decrement_rate(times: FloatArray, signal: FloatArray, frequency_hz: float) -> float:
    """The decay rate sigma (1/s) from the logarithmic decrement of the per-period peaks of
    |signal - mean| (one peak per period, so noise does not add false peaks); a line fitted to
    log(peak) against time. Peaks below a fifth of the first are left out (the noise floor)."""
    centred = np.abs(np.asarray(signal, dtype=float) - float(np.mean(signal)))
    period = 1.0 / frequency_hz
    edges = np.arange(times[0], times[-1] + 1e-12, period)
    peak_times, peaks = [], []
    for begin, end in itertools.pairwise(edges):
        inside = np.flatnonzero((times >= begin) & (times < end))
        if inside.size:
            index = inside[np.argmax(centred[inside])]
            peak_times.append(times[index])
            peaks.append(centred[index])
    keep = [i for i, peak in enumerate(peaks) if peaks and peak > 0.2 * peaks[0]]
    if len(keep) < 2:
        return 0.0
    slope = np.polyfit(np.asarray(peak_times)[keep], np.log(np.asarray(peaks)[keep]), 1)[0]
    return float(max(-slope, 0.0))


def _basis(tau: FloatArray, sigma: float, omega_d: float) -> tuple[FloatArray, FloatArray]:
    envelope = np.exp(-sigma * tau)
    return envelope * np.cos(omega_d * tau), envelope * np.sin(omega_d * tau)


def _linear_fit(
    tau: FloatArray, data: FloatArray, sigma: float, omega_d: float
) -> tuple[FloatArray, float]:
    """Best (A, B, m) per channel for fixed (sigma, w_d): (3, channels), and the cost."""
    cosine, sine = _basis(tau, sigma, omega_d)
    design = np.column_stack([cosine, sine, np.ones_like(tau)])
    coefficients, *_ = np.linalg.lstsq(design, data, rcond=None)
    residual = data - design @ coefficients
    return np.asarray(coefficients, dtype=float), float(np.sum(residual**2))


def fit_damped_sinusoid(
    times: Sequence[float] | FloatArray,
    signals: Sequence[float] | FloatArray,
    low_hz: float = 0.2,
    high_hz: float | None = None,
    max_iterations: int = 100,
) -> DampedSinusoidFit:
    """Least-squares damped sinusoid through (N,) or (N, channels) ``signals`` at ``times`` (s).

    The search looks for the mode in [low_hz, high_hz] Hz (default high: 0.45 x the sample
    rate). Raises FitError for fewer than MIN_SAMPLES samples, a window shorter than
    MIN_CYCLES periods of the peak, or a fit that does not converge to a decaying oscillation.
    """
    t = np.asarray(times, dtype=float)
    data = np.asarray(signals, dtype=float).reshape(t.size, -1)
    if t.size < MIN_SAMPLES:
        raise FitError(f"{t.size} samples; a fit needs at least {MIN_SAMPLES}")
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(data))):
        raise FitError("the recording has non-finite samples")
    if np.any(np.diff(t) <= 0.0):
        raise FitError("sample times must increase strictly")
    span = float(t[-1] - t[0])
    rate = (t.size - 1) / span
    high = 0.45 * rate if high_hz is None else min(high_hz, 0.45 * rate)
    if np.all(np.ptp(data, axis=0) == 0.0):
        raise FitError("the signal is constant: nothing oscillates")
    frequency0 = spectral_peak(t, data, max(low_hz, MIN_CYCLES / span), high)
    dominant = int(np.argmax(np.var(data, axis=0)))
    sigma0 = log_decrement_rate(t, data[:, dominant], frequency0)
    tau = t - t[0]
    omega0 = 2.0 * math.pi * frequency0
    # The FFT's peak is good to about a bin; start from the best of a few points around it.
    bin_width = 2.0 * math.pi / span
    candidates = [
        (_linear_fit(tau, data, sigma, omega)[1], sigma, omega)
        for omega in omega0 + bin_width * np.array([-0.5, -0.25, 0.0, 0.25, 0.5])
        if omega > 0.0
        for sigma in (sigma0, 2.0 * sigma0 + 1e-3)
    ]
    _, sigma, omega = min(candidates)
    coefficients, cost = _linear_fit(tau, data, sigma, omega)
    channels = data.shape[1]
    params = np.concatenate([[sigma, omega], coefficients.reshape(-1)])

    def residual_and_jacobian(p: FloatArray) -> tuple[FloatArray, FloatArray]:
        s, w = p[0], p[1]
        c = p[2:].reshape(3, channels)
        cosine, sine = _basis(tau, s, w)
        oscillation = cosine[:, None] * c[0] + sine[:, None] * c[1]
        residual = (data - oscillation - c[2]).reshape(-1, order="F")
        jacobian = np.zeros((t.size * channels, p.size))
        d_sigma = -tau[:, None] * oscillation
        d_omega = tau[:, None] * (-sine[:, None] * c[0] + cosine[:, None] * c[1])
        for k in range(channels):
            rows = slice(k * t.size, (k + 1) * t.size)
            jacobian[rows, 0] = d_sigma[:, k]
            jacobian[rows, 1] = d_omega[:, k]
            jacobian[rows, 2 + k] = cosine
            jacobian[rows, 2 + channels + k] = sine
            jacobian[rows, 2 + 2 * channels + k] = 1.0
        return residual, jacobian

    damping = 1e-3
    iterations = 0
    total = float(np.sum((data - data.mean(axis=0)) ** 2))
    residual, jacobian = residual_and_jacobian(params)
    for iterations in range(1, max_iterations + 1):  # noqa: B007 (reported)
        normal = jacobian.T @ jacobian
        gradient = jacobian.T @ residual
        step = np.linalg.solve(normal + damping * np.diag(np.diag(normal) + 1e-30), gradient)
        trial = params + step
        trial_residual, trial_jacobian = residual_and_jacobian(trial)
        trial_cost = float(trial_residual @ trial_residual)
        if trial_cost < cost:
            improvement = (cost - trial_cost) / max(cost, 1e-300)
            params, residual, jacobian, cost = trial, trial_residual, trial_jacobian, trial_cost
            damping = max(damping / 3.0, 1e-9)
            # Converged: f and zeta move by less than 1e-9 of the frequency, the cost stalls,
            # or the fit is exact to round-off (noise-free data: the cost keeps halving).
            settled = max(abs(step[0]), abs(step[1])) <= 1e-9 * abs(params[1])
            if settled or improvement < 1e-10 or cost <= 1e-24 * total:
                break
        else:
            damping *= 4.0
            if damping > 1e9:
                break
    sigma, omega = float(params[0]), abs(float(params[1]))
    if omega <= 0.0 or not math.isfinite(sigma):
        raise FitError("the fit found no oscillation")
    coefficients = params[2:].reshape(3, channels)
    natural = math.hypot(omega, sigma)
    cosine, sine = _basis(tau, sigma, omega)
    fitted = cosine[:, None] * coefficients[0] + sine[:, None] * coefficients[1]
    residual_matrix = data - fitted - coefficients[2]
    residual_rms = float(np.sqrt(np.mean(residual_matrix**2)))
    signal_rms = float(np.sqrt(np.mean(fitted**2)))
    return DampedSinusoidFit(
        frequency_hz=natural / (2.0 * math.pi),
        damping_ratio=sigma / natural,
        t0=float(t[0]),
        cosine=coefficients[0].copy(),
        sine=coefficients[1].copy(),
        offset=coefficients[2].copy(),
        r_squared=1.0 - float(np.sum(residual_matrix**2)) / total if total > 0 else 0.0,
        residual_rms=residual_rms,
        snr=signal_rms / residual_rms if residual_rms > 0 else math.inf,
        samples=int(t.size),
        iterations=iterations,
    )
