"""Input shapers and shaped 1-D profiles. No rclpy here.

A shaper is a train of positive impulses (times t_i >= 0, amplitudes A_i > 0, sum A_i = 1).
Convolving a rest-to-rest profile with it, ``q_s(t) = sum_i A_i q(t - t_i)``, lengthens the
move by the shaper's length ``t_n`` and multiplies the residual vibration of a mode with pole
``s`` by ``|sum_i A_i e^{-s t_i}|`` (the mode is linear and time-invariant). Because the
A_i are positive and sum to 1, the shaped velocity, acceleration and jerk are convex
combinations of the original's at shifted times: shaping never raises |v|, |a| or |j|.

Shapers for a mode of frequency f and damping zeta (Singer & Seering 1990; the damped forms
as in Klipper's klippy/extras/shaper_defs.py), K = exp(-zeta pi / sqrt(1 - zeta^2)), damped
half period t_d / 2 = 1 / (2 f sqrt(1 - zeta^2)):

- ``zv``:   A = [1, K] / (1 + K) at [0, t_d/2]: zero residual at f, a notch of +-~5 % at 5 %;
- ``zvd``:  ZV * ZV = [1, 2K, K^2] / (1 + K)^2 at [0, t_d/2, t_d];
- ``zvdd``: ZV^3; ``binomial(n)``: ZV^n, n + 1 impulses, length n t_d / 2 - a flat notch
  whose width grows with n (the residual ratio near f is about |cos(pi f' / 2 f)|^n);
- ``ei``:   extra-insensitive, 5 % vibration tolerance (Klipper's polynomial fit in zeta);
- ``ei2``, ``ei3``: Klipper's two- and three-hump EI;
- a product of ZV shapers at several frequencies (:func:`zv_product`): the band design the
  optimiser tunes (one zero per design frequency inside the band).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .profiles import Profile1D, ProfileError

FloatArray = NDArray[np.float64]

# The ``shaper`` parameter's names are config.SHAPERS: the fixed ones below, plus ``auto`` and
# ``optimized`` (the ZV-product band designs of shaped_family.py).

EI_VIBRATION_TOLERANCE = 0.05  # Klipper's SHAPER_VIBRATION_REDUCTION = 20
MAX_BINOMIAL_ORDER = 12


@dataclass(frozen=True)
class Shaper:
    """Impulse times (s, first 0, non-decreasing) and positive amplitudes summing to 1."""

    times: tuple[float, ...]
    amplitudes: tuple[float, ...]
    name: str = ""

    def __post_init__(self) -> None:
        times = tuple(float(t) for t in self.times)
        amplitudes = tuple(float(a) for a in self.amplitudes)
        if not times or len(times) != len(amplitudes):
            raise ValueError("a shaper needs as many impulse times as amplitudes, at least one")
        if times[0] != 0.0 or any(b < a for a, b in itertools.pairwise(times)):
            raise ValueError(f"impulse times must start at 0 and not decrease, got {times}")
        if any(not (a > 0.0 and math.isfinite(a)) for a in amplitudes):
            raise ValueError(f"impulse amplitudes must be positive, got {amplitudes}")
        total = math.fsum(amplitudes)
        if abs(total - 1.0) > 1e-9:
            raise ValueError(f"impulse amplitudes must sum to 1, got {total}")
        object.__setattr__(self, "times", times)
        object.__setattr__(self, "amplitudes", tuple(a / total for a in amplitudes))

    @property
    def length(self) -> float:
        """Time the shaper adds to a move (s): its last impulse time."""
        return self.times[-1]

    def ratio(self, frequencies_hz: ArrayLike, damping_ratio: float) -> FloatArray:
        """Residual vibration ratio |sum A_i e^{-s t_i}| (shaped / unshaped) at each frequency
        for a mode of damping ``damping_ratio`` (dimensionless, damping envelope at the last
        impulse included as in Singer & Seering's V)."""
        omega = 2.0 * math.pi * np.atleast_1d(np.asarray(frequencies_hz, dtype=float))
        pole = -damping_ratio * omega + 1j * omega * math.sqrt(1.0 - damping_ratio**2)
        times = np.asarray(self.times)
        amplitudes = np.asarray(self.amplitudes)
        # Response to the train at the last impulse time, relative to a unit impulse there.
        terms = amplitudes[None, :] * np.exp(pole[:, None] * (times[-1] - times[None, :]))
        return np.abs(np.sum(terms, axis=1))

    def convolve(self, other: Shaper) -> Shaper:
        """The shaper of applying both (impulse trains convolved), equal times merged."""
        times = np.add.outer(self.times, other.times).ravel()
        amplitudes = np.multiply.outer(self.amplitudes, other.amplitudes).ravel()
        order = np.argsort(times, kind="stable")
        merged_t: list[float] = []
        merged_a: list[float] = []
        for t, a in zip(times[order], amplitudes[order], strict=True):
            if merged_t and abs(t - merged_t[-1]) <= 1e-12:
                merged_a[-1] += float(a)
            else:
                merged_t.append(float(t))
                merged_a.append(float(a))
        return Shaper(tuple(merged_t), tuple(merged_a), f"{self.name}*{other.name}")


def _damped(frequency_hz: float, damping_ratio: float) -> tuple[float, float]:
    if not (frequency_hz > 0.0 and math.isfinite(frequency_hz)):
        raise ValueError(f"shaper frequency must be > 0 Hz, got {frequency_hz}")
    if not 0.0 <= damping_ratio < 1.0:
        raise ValueError(f"shaper damping ratio must be in [0, 1), got {damping_ratio}")
    root = math.sqrt(1.0 - damping_ratio**2)
    return math.exp(-damping_ratio * math.pi / root), 1.0 / (frequency_hz * root)


def binomial(frequency_hz: float, damping_ratio: float, order: int) -> Shaper:
    """ZV^order: amplitudes C(n, k) K^k / (1 + K)^n at k t_d / 2 (order 1 = ZV, 2 = ZVD, ...)."""
    if not 1 <= order <= MAX_BINOMIAL_ORDER:
        raise ValueError(f"binomial shaper order must be 1..{MAX_BINOMIAL_ORDER}, got {order}")
    k_factor, period = _damped(frequency_hz, damping_ratio)
    amplitudes = [math.comb(order, k) * k_factor**k for k in range(order + 1)]
    total = math.fsum(amplitudes)
    times = [0.5 * period * k for k in range(order + 1)]
    return Shaper(tuple(times), tuple(a / total for a in amplitudes), f"zv^{order}")


def zv_product(frequencies_hz: Sequence[float], damping_ratio: float) -> Shaper:
    """One ZV shaper per design frequency, convolved: a zero at each of them."""
    shaper = binomial(frequencies_hz[0], damping_ratio, 1)
    for frequency in frequencies_hz[1:]:
        shaper = shaper.convolve(binomial(frequency, damping_ratio, 1))
    return Shaper(shaper.times, shaper.amplitudes, "zv-product")


def ei(
    frequency_hz: float, damping_ratio: float, tolerance: float = EI_VIBRATION_TOLERANCE
) -> Shaper:
    """Extra-insensitive shaper (3 impulses), Klipper's fit in zeta and the tolerance."""
    _, period = _damped(frequency_hz, damping_ratio)
    v, dr = tolerance, damping_ratio
    a1 = (0.24968 + 0.24961 * v) + ((0.80008 + 1.23328 * v) + (0.49599 + 3.17316 * v) * dr) * dr
    a3 = (0.25149 + 0.21474 * v) + ((-0.83249 + 1.41498 * v) + (0.85181 - 4.90094 * v) * dr) * dr
    a2 = 1.0 - a1 - a3
    t2 = (
        0.4999
        + (
            ((0.46159 + 8.57843 * v) * v)
            + (((4.26169 - 108.644 * v) * v) + ((1.75601 + 336.989 * v) * v) * dr) * dr
        )
        * dr
    )
    return Shaper((0.0, t2 * period, period), (a1, a2, a3), "ei")


# Klipper's 2- and 3-hump EI: per impulse, time (in periods 1/f) and amplitude as cubics in zeta.
_EI2_TIMES = (
    (0.0, 0.0, 0.0, 0.0),
    (0.49890, 0.16270, -0.54262, 6.16180),
    (0.99748, 0.18382, -1.58270, 8.17120),
    (1.49920, -0.09297, -0.28338, 1.85710),
)
_EI2_AMPLITUDES = (
    (0.16054, 0.76699, 2.26560, -1.22750),
    (0.33911, 0.45081, -2.58080, 1.73650),
    (0.34089, -0.61533, -0.68765, 0.42261),
    (0.15997, -0.60246, 1.00280, -0.93145),
)
_EI3_TIMES = (
    (0.0, 0.0, 0.0, 0.0),
    (0.49974, 0.23834, 0.44559, 12.4720),
    (0.99849, 0.29808, -2.36460, 23.3990),
    (1.49870, 0.10306, -2.01390, 17.0320),
    (1.99960, -0.28231, 0.61536, 5.40450),
)
_EI3_AMPLITUDES = (
    (0.11275, 0.76632, 3.29160, -1.44380),
    (0.23698, 0.61164, -2.57850, 4.85220),
    (0.30008, -0.19062, -2.14560, 0.13744),
    (0.23775, -0.73297, 0.46885, -2.08650),
    (0.11244, -0.45439, 0.96382, -1.46000),
)


def _expansion(
    frequency_hz: float,
    damping_ratio: float,
    times: tuple[tuple[float, ...], ...],
    amplitudes: tuple[tuple[float, ...], ...],
    name: str,
) -> Shaper:
    _damped(frequency_hz, damping_ratio)

    def cubic(c: tuple[float, ...]) -> float:
        return c[0] + damping_ratio * (c[1] + damping_ratio * (c[2] + damping_ratio * c[3]))

    t = [cubic(c) / frequency_hz for c in times]
    a = [cubic(c) for c in amplitudes]
    total = math.fsum(a)
    return Shaper(tuple(t), tuple(x / total for x in a), name)


def ei2(frequency_hz: float, damping_ratio: float) -> Shaper:
    """Two-hump EI (4 impulses), Klipper's fit."""
    return _expansion(frequency_hz, damping_ratio, _EI2_TIMES, _EI2_AMPLITUDES, "ei2")


def ei3(frequency_hz: float, damping_ratio: float) -> Shaper:
    """Three-hump EI (5 impulses), Klipper's fit."""
    return _expansion(frequency_hz, damping_ratio, _EI3_TIMES, _EI3_AMPLITUDES, "ei3")


def named_shaper(name: str, frequency_hz: float, damping_ratio: float) -> Shaper:
    """The fixed shaper ``name`` (zv, zvd, zvdd, ei, ei2, ei3) designed for (f, zeta)."""
    if name == "zv":
        return binomial(frequency_hz, damping_ratio, 1)
    if name == "zvd":
        return binomial(frequency_hz, damping_ratio, 2)
    if name == "zvdd":
        return binomial(frequency_hz, damping_ratio, 3)
    if name == "ei":
        return ei(frequency_hz, damping_ratio)
    if name == "ei2":
        return ei2(frequency_hz, damping_ratio)
    if name == "ei3":
        return ei3(frequency_hz, damping_ratio)
    raise ValueError(f"unknown shaper '{name}'; expected one of zv, zvd, zvdd, ei, ei2, ei3")


@dataclass(frozen=True)
class ShapedProfile:
    """``base`` (a rest-to-rest Profile1D) convolved with ``shaper``; itself a Profile1D.

    Duration = base duration + shaper length. Peaks are exact: the shaped acceleration is
    piecewise linear (jerk piecewise constant) between the shifted breakpoints of the base
    when the base is a double-S, so |a| peaks at a breakpoint, |j| on a piece, and |v| at a
    breakpoint or where a crosses zero inside a piece.
    """

    base: Profile1D
    shaper: Shaper

    @property
    def q0(self) -> float:
        return self.base.q0

    @property
    def q1(self) -> float:
        return self.base.q1

    @property
    def duration(self) -> float:
        return self.base.duration + self.shaper.length

    def _evaluate(self, t: ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        times = np.asarray(t, dtype=float)
        delays = np.asarray(self.shaper.times)
        amplitudes = np.asarray(self.shaper.amplitudes)
        # Every impulse's delayed copy in one call: (..., n_impulses) times.
        shifted = times[..., None] - delays
        evaluate = getattr(self.base, "_evaluate", None)
        if evaluate is not None:
            p, v, a, j = evaluate(shifted)
        else:
            p, v, a = self.base.at_time(shifted)
            j = self.base.jerk_at(shifted)
        position = np.asarray(p) @ amplitudes
        velocity = np.asarray(v) @ amplitudes
        acceleration = np.asarray(a) @ amplitudes
        jerk = np.asarray(j) @ amplitudes
        # At and after the end: exactly the goal at rest (the amplitudes sum to 1 only to
        # round-off).
        done = times >= self.duration
        position = np.where(done, self.q1, position)
        velocity = np.where(done, 0.0, velocity)
        acceleration = np.where(done, 0.0, acceleration)
        jerk = np.where(done, 0.0, jerk)
        return position, velocity, acceleration, jerk

    def at_time(self, t: ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray]:
        position, velocity, acceleration, _ = self._evaluate(t)
        return position, velocity, acceleration

    def jerk_at(self, t: ArrayLike) -> FloatArray:
        return self._evaluate(t)[3]

    @cached_property
    def breakpoints(self) -> tuple[float, ...]:
        """Every base breakpoint shifted by every impulse time, sorted (s)."""
        base_points = np.asarray(getattr(self.base, "breakpoints", (0.0, self.base.duration)))
        points = np.unique(np.add.outer(np.asarray(self.shaper.times), base_points).ravel())
        return tuple(float(p) for p in points)

    @cached_property
    def _peaks(self) -> tuple[float, float, float]:
        if self.q0 == self.q1:
            return 0.0, 0.0, 0.0
        if not math.isfinite(self.base.peak_jerk):
            return self.base.peak_velocity, self.base.peak_acceleration, math.inf
        points = np.asarray(self.breakpoints)
        mids = 0.5 * (points[:-1] + points[1:])
        _, v_pts, a_pts, _ = self._evaluate(points)
        _, _, a_mid, j_mid = self._evaluate(mids)
        peak_v = float(np.max(np.abs(v_pts)))
        # Where a crosses zero inside a piece (a linear there) v has an extremum.
        crossing = (a_pts[:-1] * a_pts[1:]) < 0.0
        if np.any(crossing):
            left, right = points[:-1][crossing], points[1:][crossing]
            a_left, a_right = a_pts[:-1][crossing], a_pts[1:][crossing]
            roots = left + (right - left) * a_left / (a_left - a_right)
            peak_v = max(peak_v, float(np.max(np.abs(self._evaluate(roots)[1]))))
        peak_a = float(max(np.max(np.abs(a_pts)), np.max(np.abs(a_mid))))
        peak_j = float(np.max(np.abs(j_mid)))
        return peak_v, peak_a, peak_j

    @property
    def peak_velocity(self) -> float:
        return self._peaks[0]

    @property
    def peak_acceleration(self) -> float:
        return self._peaks[1]

    @property
    def peak_jerk(self) -> float:
        return self._peaks[2]


def shaped(base: Profile1D, shaper: Shaper) -> ShapedProfile:
    """``base`` convolved with ``shaper`` (raises ProfileError for a base that is not
    rest-to-rest at t = 0)."""
    if base.duration < 0.0:
        raise ProfileError("base profile duration must be >= 0")
    return ShapedProfile(base, shaper)
