"""The payload's slosh mode: a damped second-order mode driven by the tool point's horizontal
acceleration. No rclpy here.

:class:`PayloadMode` is the resolved (f, zeta, b) of a request; the model that computes the
residual vibration of a trajectory lives below it.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray


@dataclass(frozen=True)
class PayloadMode:
    """One slosh mode and the band it is guarded over.

    frequency_hz: natural frequency f (Hz); damping_ratio: zeta (0 <= zeta < 1);
    band: relative half-width b: the residual is the worst case over f (1 - b) .. f (1 + b),
    b = 0 is the one frequency f.
    """

    frequency_hz: float = 4.0
    damping_ratio: float = 0.02
    band: float = 0.1

    def __post_init__(self) -> None:
        if not (math.isfinite(self.frequency_hz) and self.frequency_hz > 0.0):
            raise ValueError(f"payload frequency must be > 0 Hz, got {self.frequency_hz}")
        if not (math.isfinite(self.damping_ratio) and 0.0 <= self.damping_ratio < 1.0):
            raise ValueError(f"payload damping ratio must be in [0, 1), got {self.damping_ratio}")
        if not (math.isfinite(self.band) and 0.0 <= self.band < 1.0):
            raise ValueError(f"payload frequency band must be in [0, 1), got {self.band}")

    @property
    def band_edges_hz(self) -> tuple[float, float]:
        """The lowest and highest frequency of the band (Hz)."""
        return self.frequency_hz * (1.0 - self.band), self.frequency_hz * (1.0 + self.band)


# -- the mode's response ------------------------------------------------------------------------
#
# The payload is the sim's base-excited spring-damper (sim_bridge/gantry_sim.py), one per
# horizontal axis: x'' + 2 zeta w x' + w^2 x = -a(t), a = the TOOL POINT's world x (or y)
# acceleration, x = the payload's displacement relative to the tool. With the pole
# s = -zeta w + i wd (wd = w sqrt(1 - zeta^2)) and the impulse response
# g(t) = Im(e^{s t}) / wd, the state after the move (t = T + u, u >= 0) is
#
#     x(T + u) = -Im(e^{s u} Y) / wd,   Y = integral_0^T a(tau) e^{s (T - tau)} dtau,
#
# a free damped oscillation whose envelope at the end is |Y| / wd: the residual amplitude in
# closed form from the state at the end (|Y| / wd = sqrt(x^2 + ((v + zeta w x) / wd)^2)).
# Both axes ring at the same frequency, so the tool-relative displacement traces an ellipse;
# the residual is its semi-major axis, sqrt((|Yx|^2 + |Yy|^2 + |Yx^2 + Yy^2|) / 2) / wd.
#
# Exact discretisation. The trajectory is sampled (position, velocity, acceleration of the
# tool point at each sample) and each interval is the quintic that matches both ends - the
# same interpolation a joint_trajectory_controller makes of the published points - so the
# acceleration is a cubic per interval and its integral against e^{s (T - tau)} is evaluated
# exactly (Gauss-Legendre with 16 nodes on a cubic times an exponential of at most
# MAX_PHASE_PER_INTERVAL radians: error below 1e-14). The interpolant matches velocity and
# position at both ends of every interval, so a kink or step of the acceleration between two
# samples changes no velocity or position: the residual agrees across sampling rates (100 Hz,
# 240 Hz and 1 kHz within well under 1 %, test_payload.py), where a zero-order hold of
# sampled accelerations would be off by h^2 x (jerk jump) per kink.
#
# Y is linear in the samples: Y = P @ Wp + V @ Wv + A @ Wa with complex weights per
# (sample time, frequency), computed once per time grid and band, so a swarm of candidates
# costs one matrix product (:meth:`PayloadModel.residuals_from_samples`).


FloatArray = NDArray[np.float64]
ComplexArray = NDArray[np.complex128]

GAUSS_NODES = 16
MAX_PHASE_PER_INTERVAL = 12.0  # rad of |s| h: beyond it 16 nodes are no longer exact
BAND_POINTS_PER_PERIOD = 12  # frequency grid spacing 1 / (12 T): see band_frequencies
MIN_BAND_POINTS = 5
MAX_BAND_POINTS = 256


def band_frequencies(mode: PayloadMode, duration: float) -> FloatArray:
    """The frequencies (Hz) the worst case over the band is taken on.

    The residual is the modulus of a transform of the move over its duration T, so it varies
    with frequency on the scale 1/T (its lobes are about 1/T apart). A grid spacing of
    1/(12 T) misses a lobe's top by at most 1 - cos(pi/24) = 0.9 % (half a spacing off a
    cosine-shaped lobe); the edges are always on the grid. b = 0 gives the one frequency.
    """
    low, high = mode.band_edges_hz
    if high <= low:
        return np.array([mode.frequency_hz])
    count = math.ceil((high - low) * BAND_POINTS_PER_PERIOD * max(duration, 1e-3)) + 1
    return np.linspace(low, high, int(min(max(count, MIN_BAND_POINTS), MAX_BAND_POINTS)))


def _poles(frequencies_hz: FloatArray, damping_ratio: float) -> tuple[ComplexArray, FloatArray]:
    omega = 2.0 * math.pi * np.asarray(frequencies_hz, dtype=float)
    damped = omega * math.sqrt(1.0 - damping_ratio**2)
    return -damping_ratio * omega + 1j * damped, damped


# Second derivatives (in normalised time u in [0, 1]) of the quintic Hermite basis that
# matches (p0, h v0, h^2 a0, p1, h v1, h^2 a1); polynomial coefficients, lowest power first.
_HERMITE_SECOND = np.array(
    [
        [0.0, -60.0, 180.0, -120.0],  # p0:  1 - 10u^3 + 15u^4 - 6u^5
        [0.0, -36.0, 96.0, -60.0],  # v0:  u - 6u^3 + 8u^4 - 3u^5
        [1.0, -9.0, 18.0, -10.0],  # a0:  u^2/2 - 3u^3/2 + 3u^4/2 - u^5/2
        [0.0, 60.0, -180.0, 120.0],  # p1:  10u^3 - 15u^4 + 6u^5
        [0.0, -24.0, 84.0, -60.0],  # v1:  -4u^3 + 7u^4 - 3u^5
        [0.0, 3.0, -12.0, 10.0],  # a1:  u^3/2 - u^4 + u^5/2
    ]
)


def _interval_integrals(steps: FloatArray, poles: ComplexArray) -> ComplexArray:
    """(6, K, F): integral over interval k of basis i's acceleration times e^{s (h - sigma)},
    per unit sample value, for every pole s (the Hermite scalings h, h^2 included)."""
    nodes, weights = np.polynomial.legendre.leggauss(GAUSS_NODES)
    u = 0.5 * (nodes + 1.0)
    w = 0.5 * weights
    powers = u[None, :] ** np.arange(4)[:, None]  # (4, G)
    second = _HERMITE_SECOND @ powers  # (6, G): d^2 H_i / du^2 at the nodes
    h = steps[:, None, None]  # (K, 1, 1)
    phase = np.exp(poles[None, None, :] * h * (1.0 - u)[None, :, None])  # (K, G, F)
    # a(sigma) = sum_i c_i H_i''(u) / h^2 with c = (p0, h v0, h^2 a0, p1, h v1, h^2 a1);
    # d sigma = h du.
    basis = np.einsum("ig,g,kgf->ikf", second, w, phase) / steps[None, :, None]
    scale = np.stack([np.ones_like(steps), steps, steps**2] * 2)  # (6, K)
    return basis * scale[:, :, None]


@dataclass(frozen=True)
class SampleWeights:
    """Y = P @ position + V @ velocity + A @ acceleration for one time grid and set of poles."""

    times: FloatArray
    frequencies_hz: FloatArray
    damped_omega: FloatArray
    position: ComplexArray  # (M, F)
    velocity: ComplexArray
    acceleration: ComplexArray

    @functools.cached_property
    def stacked(self) -> FloatArray:
        """(3M, 2F): the three weight sets one above the other, real and imaginary parts side
        by side, so a batch of samples costs one real matrix product."""
        weights = np.concatenate([self.position, self.velocity, self.acceleration], axis=0)
        return np.ascontiguousarray(np.concatenate([weights.real, weights.imag], axis=1))


def sample_weights(
    times: FloatArray, frequencies_hz: FloatArray, damping_ratio: float
) -> SampleWeights:
    """The complex weights of every sample for every frequency (see the section comment).

    times: (M,) strictly increasing sample times (s), the move from times[0] to times[-1].
    Raises ValueError when the sampling is too coarse for the highest frequency.
    """
    times = np.asarray(times, dtype=float)
    frequencies = np.atleast_1d(np.asarray(frequencies_hz, dtype=float))
    poles, damped = _poles(frequencies, damping_ratio)
    steps = np.diff(times)
    if steps.size == 0 or np.any(steps <= 0.0):
        raise ValueError("sample times must be strictly increasing, at least two")
    if float(np.max(steps)) * float(np.max(np.abs(poles))) > MAX_PHASE_PER_INTERVAL:
        raise ValueError(
            f"sampling every {np.max(steps):.4g} s is too coarse for a {np.max(frequencies):g} Hz "
            "mode; sample faster"
        )
    end = times[-1]
    integrals = _interval_integrals(steps, poles)  # (6, K, F)
    # Interval k ends at times[k + 1]; carry its integral to the move's end.
    carry = np.exp(poles[None, :] * (end - times[1:])[:, None])  # (K, F)
    integrals = integrals * carry[None]
    m = times.size
    weights = np.zeros((3, m, frequencies.size), dtype=complex)
    for quantity in range(3):
        weights[quantity, :-1] += integrals[quantity]
        weights[quantity, 1:] += integrals[quantity + 3]
    return SampleWeights(times, frequencies, damped, weights[0], weights[1], weights[2])


@functools.lru_cache(maxsize=64)
def _cached_weights(
    duration: float, rate_hz: float, frequencies: tuple[float, ...], damping_ratio: float
) -> SampleWeights:
    from .trajectory import sample_times

    return sample_weights(sample_times(duration, rate_hz), np.array(frequencies), damping_ratio)


def uniform_sample_weights(
    duration: float, rate_hz: float, frequencies_hz: FloatArray, damping_ratio: float
) -> SampleWeights:
    """sample_weights of trajectory.sample_times(duration, rate_hz), cached (every candidate of
    a fixed-duration family shares one grid)."""
    return _cached_weights(
        float(duration),
        float(rate_hz),
        tuple(float(f) for f in np.atleast_1d(frequencies_hz)),
        float(damping_ratio),
    )


def tool_horizontal_state(
    positions: FloatArray,
    velocities: FloatArray,
    accelerations: FloatArray,
    tool_offset: float,
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """The tool point's world x/y position, velocity, acceleration from joint samples.

    Joints (..., 4) in order X, Y, Z, Q (m, rad); the tool sits tool_offset (m) along the Q
    rotor's x axis (kinematics.GantryKinematics, the sim's tool link):
    x = jx + d cos q, y = jy + d sin q, so the rotation adds
    ax = -d (sin q q'' + cos q q'^2), ay = d (cos q q'' - sin q q'^2). Returns three (..., 2).
    """
    q, qd, qdd = positions[..., 3], velocities[..., 3], accelerations[..., 3]
    c, s = np.cos(q), np.sin(q)
    d = tool_offset
    position = np.stack([positions[..., 0] + d * c, positions[..., 1] + d * s], axis=-1)
    velocity = np.stack([velocities[..., 0] - d * s * qd, velocities[..., 1] + d * c * qd], axis=-1)
    acceleration = np.stack(
        [
            accelerations[..., 0] - d * (s * qdd + c * qd * qd),
            accelerations[..., 1] + d * (c * qdd - s * qd * qd),
        ],
        axis=-1,
    )
    return position, velocity, acceleration


def end_phasors(
    weights: SampleWeights,
    position: FloatArray,
    velocity: FloatArray,
    acceleration: FloatArray,
) -> ComplexArray:
    """Y (..., F, 2) of tool samples (..., M, 2): the mode's state at the move's end."""
    # Position relative to the start: the weights of a constant sum to ~0, not exactly.
    relative = position - position[..., :1, :]
    samples = np.concatenate([relative, velocity, acceleration], axis=-2)  # (..., 3M, 2)
    stacked = weights.stacked  # (3M, 2F) real: [Re W | Im W]
    product = np.swapaxes(samples, -1, -2) @ stacked  # (..., 2, 2F), real BLAS
    f = weights.frequencies_hz.size
    phasors = product[..., :f] + 1j * product[..., f:]
    return np.swapaxes(phasors, -1, -2)


def residual_amplitudes(phasors: ComplexArray, damped_omega: FloatArray) -> FloatArray:
    """Residual amplitude (m), (..., F): the semi-major axis of the free oscillation's
    ellipse at the end, from the end phasors (..., F, 2)."""
    norm = np.sum(np.abs(phasors) ** 2, axis=-1)
    square = np.abs(np.sum(phasors * phasors, axis=-1))
    return np.sqrt(0.5 * (norm + square)) / damped_omega


DEFAULT_MODEL_RATE_HZ = 100.0


def model_rate_hz(highest_frequency_hz: float) -> float:
    """The sampling rate the model uses: at least DEFAULT_MODEL_RATE_HZ and 10 samples per
    period of the highest frequency. Any rate that fine gives the same residual (100 Hz,
    240 Hz and 1 kHz agree within 1 %, test_payload.py): the interpolation is exact for the
    planner's piecewise polynomials up to the kinks, which move no velocity or position."""
    return max(DEFAULT_MODEL_RATE_HZ, 10.0 * highest_frequency_hz)


@dataclass(frozen=True)
class PayloadModel:
    """The payload mode's residual vibration of planned trajectories.

    mode: (f, zeta, b); tool_offset: m (the tool point the payload sits on).
    """

    mode: PayloadMode
    tool_offset: float = 0.05

    def frequencies(self, duration: float) -> FloatArray:
        return band_frequencies(self.mode, duration)

    def spectrum(
        self,
        trajectory: object,
        frequencies_hz: FloatArray,
        rate_hz: float | None = None,
    ) -> FloatArray:
        """Residual amplitude (m) at each frequency of ``frequencies_hz`` (Hz), for anything
        with ``duration`` and ``at_time`` (joint space, X Y Z Q)."""
        frequencies = np.atleast_1d(np.asarray(frequencies_hz, dtype=float))
        rate = rate_hz or model_rate_hz(float(np.max(frequencies)))
        duration = float(trajectory.duration)  # type: ignore[attr-defined]
        if duration <= 0.0:
            return np.zeros(frequencies.size)
        weights = uniform_sample_weights(duration, rate, frequencies, self.mode.damping_ratio)
        states = trajectory.at_time(weights.times)  # type: ignore[attr-defined]
        tool = tool_horizontal_state(states[0], states[1], states[2], self.tool_offset)
        return residual_amplitudes(end_phasors(weights, *tool), weights.damped_omega)

    def residual(self, trajectory: object, rate_hz: float | None = None) -> float:
        """Worst residual amplitude (m) over the band (the grid of :func:`band_frequencies`)."""
        duration = float(trajectory.duration)  # type: ignore[attr-defined]
        return float(np.max(self.spectrum(trajectory, self.frequencies(duration), rate_hz)))

    def worst_in_band(self, trajectory: object, refine: int = 8) -> tuple[float, float]:
        """(worst residual m, at frequency Hz) over the band, refined around the grid's top
        three points on a grid ``refine`` times finer (for reports)."""
        duration = float(trajectory.duration)  # type: ignore[attr-defined]
        grid = self.frequencies(duration)
        values = self.spectrum(trajectory, grid)
        if grid.size == 1:
            return float(values[0]), float(grid[0])
        step = grid[1] - grid[0]
        candidates = [grid]
        for index in np.argsort(values)[-3:]:
            center = grid[index]
            candidates.append(np.linspace(center - step, center + step, 2 * refine + 1))
        fine = np.unique(np.clip(np.concatenate(candidates), grid[0], grid[-1]))
        fine_values = self.spectrum(trajectory, fine)
        best = int(np.argmax(fine_values))
        return float(fine_values[best]), float(fine[best])

    def largest_after(
        self, trajectory: object, frequency_hz: float, window: float, rate_hz: float = 1000.0
    ) -> float:
        """Largest displacement (m) of the free oscillation within ``window`` s after the end
        at ``frequency_hz``: what a sensor that takes the largest sample after the end reads
        (slightly below the envelope :meth:`spectrum` gives: the decay within the first
        half period)."""
        poles, damped = _poles(np.array([frequency_hz]), self.mode.damping_ratio)
        duration = float(trajectory.duration)  # type: ignore[attr-defined]
        rate = max(rate_hz, model_rate_hz(frequency_hz))
        weights = uniform_sample_weights(
            duration, rate, np.array([frequency_hz]), self.mode.damping_ratio
        )
        states = trajectory.at_time(weights.times)  # type: ignore[attr-defined]
        tool = tool_horizontal_state(states[0], states[1], states[2], self.tool_offset)
        phasor = end_phasors(weights, *tool)[0]  # (2,)
        after = np.arange(0.0, window, 1e-3)
        rotation = np.exp(poles[0] * after)[:, None] * phasor[None, :]
        return float(np.max(np.linalg.norm(rotation.imag, axis=1)) / damped[0])

    def displacement_during(
        self, trajectory: object, frequency_hz: float | None = None, rate_hz: float = 1000.0
    ) -> float:
        """Largest payload displacement (m) during the move at ``frequency_hz`` (default f):
        the spill risk. Exact per interval as the residual, state propagated sample by
        sample."""
        from .trajectory import sample_times

        frequency = self.mode.frequency_hz if frequency_hz is None else frequency_hz
        duration = float(trajectory.duration)  # type: ignore[attr-defined]
        times = sample_times(duration, rate_hz)
        states = trajectory.at_time(times)  # type: ignore[attr-defined]
        position, velocity, acceleration = tool_horizontal_state(
            states[0], states[1], states[2], self.tool_offset
        )
        poles, damped = _poles(np.array([frequency]), self.mode.damping_ratio)
        steps = np.diff(times)
        integrals = _interval_integrals(steps, poles)[:, :, 0]  # (6, K)
        relative = position - position[:1]
        per_interval = (
            integrals[0][:, None] * relative[:-1]
            + integrals[1][:, None] * velocity[:-1]
            + integrals[2][:, None] * acceleration[:-1]
            + integrals[3][:, None] * relative[1:]
            + integrals[4][:, None] * velocity[1:]
            + integrals[5][:, None] * acceleration[1:]
        )  # (K, 2)
        decay = np.exp(poles[0] * steps)
        state = np.zeros(2, dtype=complex)
        largest = 0.0
        for k in range(steps.size):
            state = decay[k] * state + per_interval[k]
            # x = -Im(Y) / wd at the sample itself.
            largest = max(largest, float(np.hypot(*state.imag)) / float(damped[0]))
        return largest
