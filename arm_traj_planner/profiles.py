"""One-dimensional rest-to-rest motion profiles for a single gantry axis.

Units are those of the axis: metres for the prismatic X/Y/Z axes, radians for the revolute Q
axis; time is always in seconds.  "D" below is the signed move ``q1 - q0`` and ``h = |D|``.

Two families are implemented, both following Wu et al. (2024), "Robotic trajectory planning
particle swarm optimization" (sections 2.3 and 3.3):

* :class:`DoubleS` - the 7-segment jerk-limited "S-curve" of Eq. 12-14 in the general asymmetric
  form of Biagiotti & Melchiorri, *Trajectory Planning for Automatic Machines and Robots*,
  sec. 3.4.  A zero jerk time degenerates it into the trapezoid of Eq. 11.
* :class:`Cycloidal` - the paper's "model" profile of Eq. 20-26: cycloidal acceleration and
  deceleration ramps around a constant-velocity cruise.

Every profile is evaluated fully vectorised over a numpy array of sample times.  The decel part
of every profile is evaluated relative to the *end* point (``q1 - remaining distance``) so that
the final position is reproduced exactly instead of accumulating round-off from ``q0``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property
from typing import Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "AxisLimits",
    "Cycloidal",
    "DoubleS",
    "InfeasibleError",
    "Profile1D",
    "ProfileError",
    "cycloidal_least_peak_acceleration",
    "cycloidal_least_peak_ramp",
    "least_peak_acceleration",
    "least_peak_acceleration_with_jerk_limit",
    "least_peak_jerk",
    "shortest_duration",
]

FloatArray = NDArray[np.float64]

# Relative slack accepted when a requested duration is a hair shorter than the shortest feasible
# one (e.g. a duration computed by the caller from shortest_duration() and then round-tripped).
DURATION_SLACK = 1e-9
# Relative slack for geometric constraints between segment times that can be violated by
# round-off alone (e.g. Tj = Ta/2 computed as 0.5 * Ta versus Ta - Tj).
_ROUNDOFF_SLACK = 1e-12

PROFILE_KINDS = ("scurve", "trapezoid", "cycloidal")


class ProfileError(ValueError):
    """An argument to a profile constructor or helper is invalid; the message names it."""


class InfeasibleError(ProfileError):
    """The requested duration is too short for the axis limits.

    Attributes:
        shortest_duration: the shortest feasible duration for the same move and limits, s.
    """

    def __init__(self, message: str, shortest_duration: float) -> None:
        super().__init__(message)
        self.shortest_duration = float(shortest_duration)


# ---------------------------------------------------------------------------------------------
# argument checking
# ---------------------------------------------------------------------------------------------


def _finite(name: str, value: float) -> float:
    """Return ``value`` as a float, raising ProfileError naming ``name`` if it is not finite."""
    try:
        number = float(value)
    except (TypeError, ValueError) as error:
        raise ProfileError(f"{name} must be a real number, got {value!r}") from error
    if not math.isfinite(number):
        raise ProfileError(f"{name} must be finite, got {number!r}")
    return number


def _positive(name: str, value: float) -> float:
    """Return ``value`` as a float, raising ProfileError naming ``name`` unless finite and > 0."""
    number = _finite(name, value)
    if number <= 0.0:
        raise ProfileError(f"{name} must be > 0, got {number!r}")
    return number


def _non_negative(name: str, value: float) -> float:
    """Return ``value`` as a float, raising ProfileError naming ``name`` unless finite and >= 0."""
    number = _finite(name, value)
    if number < 0.0:
        raise ProfileError(f"{name} must be >= 0, got {number!r}")
    return number


def _move_duration(q0: float, q1: float, duration: float) -> float:
    """Validate a requested move duration (s): > 0, or >= 0 for a zero move (q0 == q1)."""
    number = _finite("duration", duration)
    if number < 0.0 or (number == 0.0 and q1 != q0):
        raise ProfileError(f"duration must be > 0 for a non-zero move, got {number!r}")
    return number


# ---------------------------------------------------------------------------------------------
# limits and the profile protocol
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class AxisLimits:
    """Kinematic limits of one axis (absolute values, symmetric for both directions).

    Attributes:
        v_max: velocity limit, units/s; finite and > 0.
        a_max: acceleration limit, units/s^2; finite and > 0.
        j_max: jerk limit, units/s^3; > 0, may be ``math.inf`` meaning "no jerk limit"
            (profiles then degenerate to trapezoids).
    """

    v_max: float
    a_max: float
    j_max: float = math.inf

    def __post_init__(self) -> None:
        _positive("v_max", self.v_max)
        _positive("a_max", self.a_max)
        if not isinstance(self.j_max, (int, float)) or math.isnan(self.j_max):
            raise ProfileError(f"j_max must be a real number > 0 or inf, got {self.j_max!r}")
        if self.j_max <= 0.0:
            raise ProfileError(f"j_max must be > 0, got {self.j_max!r}")

    def without_jerk_limit(self) -> AxisLimits:
        """The same velocity and acceleration limits with ``j_max = inf`` (trapezoid)."""
        return AxisLimits(self.v_max, self.a_max, math.inf)


@runtime_checkable
class Profile1D(Protocol):
    """A rest-to-rest motion of one axis from ``q0`` at t = 0 to ``q1`` at t = ``duration``.

    Outside ``[0, duration]`` the axis is at rest: at ``q0`` before, at ``q1`` after.
    """

    @property
    def q0(self) -> float:
        """Start position, units."""
        ...

    @property
    def q1(self) -> float:
        """End position, units."""
        ...

    @property
    def duration(self) -> float:
        """Time from start to end of the move, s."""
        ...

    def at_time(self, t: ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray]:
        """(position units, velocity units/s, acceleration units/s^2), each shaped like ``t``."""
        ...

    def jerk_at(self, t: ArrayLike) -> FloatArray:
        """Jerk in units/s^3, shaped like ``t``."""
        ...

    @property
    def peak_velocity(self) -> float:
        """Exact maximum of |velocity|, units/s."""
        ...

    @property
    def peak_acceleration(self) -> float:
        """Exact maximum of |acceleration|, units/s^2."""
        ...

    @property
    def peak_jerk(self) -> float:
        """Exact maximum of |jerk|, units/s^3 (``inf`` for acceleration steps)."""
        ...


def _ratios(profile: Profile1D, limits: AxisLimits) -> tuple[float, float, float]:
    """(peak_v / v_max, peak_a / a_max, peak_j / j_max); an infinite j_max gives ratio 0."""
    jerk_ratio = 0.0 if math.isinf(limits.j_max) else profile.peak_jerk / limits.j_max
    return (
        profile.peak_velocity / limits.v_max,
        profile.peak_acceleration / limits.a_max,
        jerk_ratio,
    )


# ---------------------------------------------------------------------------------------------
# double-S (S-curve) profile
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class DoubleS:
    """General asymmetric 7-segment rest-to-rest double-S profile (Biagiotti sec. 3.4).

    The acceleration phase (``accel_time`` Ta) has two jerk ramps of ``accel_jerk_time`` Tj1
    around a constant-acceleration segment; then a cruise of ``cruise_time`` Tv at the peak
    velocity; then the deceleration phase (``decel_time`` Td, jerk ramps ``decel_jerk_time``
    Tj2).  The peak velocity, acceleration and jerk levels follow from the distance and the
    times: ``v = |D| / (Ta/2 + Tv + Td/2)``, accel level ``v / (Ta - Tj1)``, jerk
    ``accel / Tj1``.

    Special forms: Tj = Ta/2 is the 5-segment profile (no constant-accel segment), Tv = 0 has
    no cruise, both together is the 4-segment profile, and Tj = 0 is the trapezoid (Eq. 11) whose
    jerk is an impulse: :meth:`jerk_at` then reports 0 between the steps while
    :attr:`peak_jerk` is ``inf``.

    Negative moves (q1 < q0) are the mirror image.  ``q0 == q1`` is a valid zero move of any
    duration (including 0) that stays at rest; then Ta and Td may be 0 too.

    Attributes (all times in s, positions in axis units):
        q0, q1: start and end positions.
        accel_time: Ta >= 0 (> 0 for a non-zero move).
        accel_jerk_time: Tj1, 0 <= Tj1 <= Ta/2.
        cruise_time: Tv >= 0.
        decel_time: Td >= 0 (> 0 for a non-zero move).
        decel_jerk_time: Tj2, 0 <= Tj2 <= Td/2.
    """

    q0: float
    q1: float
    accel_time: float
    accel_jerk_time: float
    cruise_time: float
    decel_time: float
    decel_jerk_time: float

    def __post_init__(self) -> None:
        # Normalise to plain floats so numpy scalars do not leak into the arithmetic.
        for name in ("q0", "q1"):
            object.__setattr__(self, name, _finite(name, getattr(self, name)))
        for name in (
            "accel_time",
            "accel_jerk_time",
            "cruise_time",
            "decel_time",
            "decel_jerk_time",
        ):
            object.__setattr__(self, name, _non_negative(name, getattr(self, name)))
        for phase, jerk_name in (
            ("accel_time", "accel_jerk_time"),
            ("decel_time", "decel_jerk_time"),
        ):
            phase_time = getattr(self, phase)
            jerk_time = getattr(self, jerk_name)
            if jerk_time > 0.5 * phase_time * (1.0 + _ROUNDOFF_SLACK):
                raise ProfileError(
                    f"{jerk_name} must be <= {phase}/2 = {0.5 * phase_time!r}, got {jerk_time!r}"
                )
            # Clamp round-off so that Ta - 2 Tj is never a tiny negative segment length.
            object.__setattr__(self, jerk_name, min(jerk_time, 0.5 * phase_time))
            if self.q1 != self.q0 and phase_time <= 0.0:
                raise ProfileError(f"{phase} must be > 0 for a non-zero move, got {phase_time!r}")

    # -- derived quantities -------------------------------------------------------------------

    @property
    def distance(self) -> float:
        """Signed move q1 - q0, units."""
        return self.q1 - self.q0

    @property
    def duration(self) -> float:
        """Total time Ta + Tv + Td, s."""
        return self.accel_time + self.cruise_time + self.decel_time

    @property
    def peak_velocity(self) -> float:
        """Cruise speed |D| / (Ta/2 + Tv + Td/2), units/s (0 for a zero move)."""
        if self.q1 == self.q0:
            return 0.0
        return abs(self.distance) / (
            0.5 * self.accel_time + self.cruise_time + 0.5 * self.decel_time
        )

    @property
    def accel_level(self) -> float:
        """Magnitude of the acceleration plateau of the accel phase, units/s^2."""
        if self.q1 == self.q0:
            return 0.0
        return self.peak_velocity / (self.accel_time - self.accel_jerk_time)

    @property
    def decel_level(self) -> float:
        """Magnitude of the deceleration plateau of the decel phase, units/s^2."""
        if self.q1 == self.q0:
            return 0.0
        return self.peak_velocity / (self.decel_time - self.decel_jerk_time)

    @property
    def accel_jerk(self) -> float:
        """Jerk magnitude of the accel phase, units/s^3 (inf for an acceleration step)."""
        if self.q1 == self.q0:
            return 0.0
        if self.accel_jerk_time == 0.0:
            return math.inf
        return self.accel_level / self.accel_jerk_time

    @property
    def decel_jerk(self) -> float:
        """Jerk magnitude of the decel phase, units/s^3 (inf for an acceleration step)."""
        if self.q1 == self.q0:
            return 0.0
        if self.decel_jerk_time == 0.0:
            return math.inf
        return self.decel_level / self.decel_jerk_time

    @property
    def peak_acceleration(self) -> float:
        """Exact maximum |acceleration| over both phases, units/s^2."""
        return max(self.accel_level, self.decel_level)

    @property
    def peak_jerk(self) -> float:
        """Exact maximum |jerk|, units/s^3; inf if either phase has an acceleration step."""
        return max(self.accel_jerk, self.decel_jerk)

    @property
    def breakpoints(self) -> tuple[float, ...]:
        """Segment boundary times (8 values from 0 to duration, possibly repeated), s."""
        accel_end = self.accel_time
        decel_start = self.accel_time + self.cruise_time
        end = self.duration
        return (
            0.0,
            self.accel_jerk_time,
            accel_end - self.accel_jerk_time,
            accel_end,
            decel_start,
            decel_start + self.decel_jerk_time,
            end - self.decel_jerk_time,
            end,
        )

    def limit_ratios(self, limits: AxisLimits) -> tuple[float, float, float]:
        """(peak_v / v_max, peak_a / a_max, peak_j / j_max); all <= 1 means within limits.

        With ``limits.j_max = inf`` the jerk ratio is 0 (nothing to violate).
        """
        return _ratios(self, limits)

    # -- evaluation ---------------------------------------------------------------------------

    @cached_property
    def _segments(self) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Piecewise-cubic table: (segment start times, anchor times, anchor states).

        Row k of the states is (position, velocity, acceleration, jerk) of segment k at its
        anchor time; rows are rest-before, the 7 segments, rest-after.  Accel segments are
        anchored from q0, decel segments at their *end* from q1 (so the last segment is
        ``q1 + jerk/6 (t - T)^3`` and reproduces q1 exactly), using closed-form states at the
        anchors instead of propagating one segment into the next.
        """
        q0, q1 = self.q0, self.q1
        ta, tj1, tv, td, tj2 = (
            self.accel_time,
            self.accel_jerk_time,
            self.cruise_time,
            self.decel_time,
            self.decel_jerk_time,
        )
        end = self.duration
        decel_start = ta + tv
        starts = np.array([0.0, tj1, ta - tj1, ta, decel_start, decel_start + tj2, end - tj2, end])
        anchors = np.array([0.0, 0.0, tj1, ta, ta, decel_start, end - tj2, end, end])
        states = np.zeros((9, 4))
        states[0, 0] = q0
        states[8, 0] = q1
        if q1 == q0:
            states[1:8, 0] = q0
            return starts, anchors, states
        sign = 1.0 if q1 > q0 else -1.0
        speed = self.peak_velocity
        accel, decel = self.accel_level, self.decel_level
        # A zero jerk time means that jerk segment is empty (never selected); its infinite
        # jerk is stored as 0 so no inf * 0 can appear in the table.
        accel_jerk = accel / tj1 if tj1 > 0.0 else 0.0
        decel_jerk = decel / tj2 if tj2 > 0.0 else 0.0
        accel_end_position = q0 + sign * speed * 0.5 * ta
        states[1] = (q0, 0.0, 0.0, sign * accel_jerk)
        states[2] = (q0 + sign * accel * tj1**2 / 6.0, sign * accel * 0.5 * tj1, sign * accel, 0.0)
        states[3] = (accel_end_position, sign * speed, 0.0, -sign * accel_jerk)
        states[4] = (accel_end_position, sign * speed, 0.0, 0.0)
        states[5] = (q1 - sign * speed * 0.5 * td, sign * speed, 0.0, -sign * decel_jerk)
        states[6] = (
            q1 - sign * decel * tj2**2 / 6.0,
            sign * decel * 0.5 * tj2,
            -sign * decel,
            0.0,
        )
        states[7] = (q1, 0.0, 0.0, sign * decel_jerk)
        return starts, anchors, states

    def _evaluate(self, t: ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        """Position, velocity, acceleration and jerk at times ``t`` (s), shaped like ``t``."""
        times = np.asarray(t, dtype=np.float64)
        starts, anchors, states = self._segments
        # side="right" skips empty (zero-length) segments: the last start <= t wins.  t = 0
        # itself counts as rest so that a trapezoid's acceleration step starts just after it.
        row = np.where(times <= 0.0, 0, np.searchsorted(starts, times, side="right"))
        dt = times - anchors[row]
        gathered = states[row]
        position0, velocity0, accel0, jerk = (gathered[..., k] for k in range(4))
        position = position0 + dt * (velocity0 + dt * (0.5 * accel0 + dt * jerk / 6.0))
        velocity = velocity0 + dt * (accel0 + 0.5 * dt * jerk)
        acceleration = accel0 + dt * jerk
        return position, velocity, acceleration, np.array(jerk, dtype=np.float64)

    def at_time(self, t: ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray]:
        """(position units, velocity units/s, acceleration units/s^2) at times ``t`` (s).

        Each output has the shape of ``t``; before t = 0 the axis rests at q0, from
        t = duration on it rests exactly at q1 with zero velocity and acceleration.
        """
        position, velocity, acceleration, _ = self._evaluate(t)
        return position, velocity, acceleration

    def jerk_at(self, t: ArrayLike) -> FloatArray:
        """Jerk at times ``t`` (s), units/s^3, shaped like ``t`` (impulses are not represented)."""
        return self._evaluate(t)[3]

    # -- constructors -------------------------------------------------------------------------

    @classmethod
    def fixed_time(
        cls,
        q0: float,
        q1: float,
        duration: float,
        accel_fraction: float,
        decel_fraction: float,
        accel_jerk_share: float,
        decel_jerk_share: float,
    ) -> DoubleS:
        """A profile of the given duration shaped by fractions - always geometrically valid.

        This is the parametrisation the optimisers search over.  No kinematic limit is checked.

        Args:
            q0, q1: start and end positions, units.
            duration: total time T > 0, s.
            accel_fraction: Ta / T in (0, 1].
            decel_fraction: Td / T in (0, 1]; accel_fraction + decel_fraction <= 1 (the rest of
                the time is the cruise).
            accel_jerk_share: Tj1 / (Ta/2) in [0, 1]; 0 gives an acceleration step (trapezoid),
                1 gives the 5-segment ramp without constant-acceleration segment.
            decel_jerk_share: Tj2 / (Td/2) in [0, 1].

        Raises:
            ProfileError: naming the offending argument.
        """
        q0 = _finite("q0", q0)
        q1 = _finite("q1", q1)
        duration = _positive("duration", duration)
        accel_fraction = _finite("accel_fraction", accel_fraction)
        decel_fraction = _finite("decel_fraction", decel_fraction)
        for name, fraction in (
            ("accel_fraction", accel_fraction),
            ("decel_fraction", decel_fraction),
        ):
            if not 0.0 < fraction <= 1.0:
                raise ProfileError(f"{name} must be in (0, 1], got {fraction!r}")
        if accel_fraction + decel_fraction > 1.0 + _ROUNDOFF_SLACK:
            raise ProfileError(
                "accel_fraction + decel_fraction must be <= 1, got "
                f"{accel_fraction!r} + {decel_fraction!r}"
            )
        for name, share in (
            ("accel_jerk_share", accel_jerk_share),
            ("decel_jerk_share", decel_jerk_share),
        ):
            share = _finite(name, share)
            if not 0.0 <= share <= 1.0:
                raise ProfileError(f"{name} must be in [0, 1], got {share!r}")
        accel_time = accel_fraction * duration
        decel_time = _fit_decel_time(duration, accel_time, decel_fraction * duration)
        # The cruise takes whatever is left so the durations add up to T to round-off.
        cruise_time = _cruise_time(duration, accel_time, decel_time)
        return cls(
            q0,
            q1,
            accel_time,
            float(accel_jerk_share) * 0.5 * accel_time,
            cruise_time,
            decel_time,
            float(decel_jerk_share) * 0.5 * decel_time,
        )

    @classmethod
    def _symmetric(
        cls, q0: float, q1: float, ramp_time: float, jerk_time: float, cruise_time: float
    ) -> DoubleS:
        """A symmetric profile (decel phase = accel phase) from its three times, s."""
        return cls(q0, q1, ramp_time, jerk_time, cruise_time, ramp_time, jerk_time)

    @classmethod
    def time_optimal(cls, q0: float, q1: float, limits: AxisLimits) -> DoubleS:
        """Shortest rest-to-rest double-S within v_max, a_max, j_max (Biagiotti sec. 3.4.1).

        With zero boundary velocities the optimum is symmetric.  Cases (h = |D|, J = j_max):

        1. assume v_max is reached: if v_max J >= a_max^2 the plateau a_max is reached too
           (Tj = a_max/J, Ta = Tj + v_max/a_max), otherwise it is not (Tj = sqrt(v_max/J),
           Ta = 2 Tj).  If the cruise Tv = h/v_max - Ta is >= 0 this is the answer.
        2. otherwise there is no cruise; assume a_max is reached: Tj = a_max/J,
           Ta = (a_max^2/J + sqrt(a_max^4/J^2 + 4 h a_max)) / (2 a_max).
        3. if that Ta < 2 Tj, a_max is not reached either: the 4-segment profile
           Tj = (h / (2J))^(1/3), Ta = 2 Tj.

        ``j_max = inf`` gives Tj = 0, i.e. the time-optimal trapezoid / triangle.
        """
        q0 = _finite("q0", q0)
        q1 = _finite("q1", q1)
        if q1 == q0:
            return cls(q0, q1, 0.0, 0.0, 0.0, 0.0, 0.0)
        ramp_time, jerk_time, cruise_time = _time_optimal_times(abs(q1 - q0), limits)
        return cls._symmetric(q0, q1, ramp_time, jerk_time, cruise_time)

    @classmethod
    def synchronized(cls, q0: float, q1: float, limits: AxisLimits, duration: float) -> DoubleS:
        """Symmetric profile within ``limits`` that ends at ``duration`` (s, to an ulp).

        It is the time-optimal profile for a lowered velocity limit v' <= v_max, chosen in
        closed form so that the duration matches (h = |D|, a = a_max, J = j_max):

        * if v' >= a^2/J (acceleration plateau reached): ``T = h/v' + v'/a + a/J`` whose smaller
          root ``v' = 2h / (B + sqrt(B^2 - 4h/a))`` with ``B = T - a/J`` is the one with a
          non-negative cruise;
        * otherwise (no plateau, Ta = 2 Tj, v' = J Tj^2): ``2 Tj^3 - T Tj^2 + h/J = 0``, whose
          smallest positive root is found by bisection to machine precision.

        A zero move returns a rest profile of the requested duration (which may then be 0).

        Raises:
            ProfileError: if ``duration`` is not finite, negative, or 0 for a non-zero move.
            InfeasibleError: if ``duration`` is shorter than the time-optimal duration by more
                than the relative slack 1e-9 (within the slack, the time-optimal profile is
                uniformly time-scaled to ``duration``, exceeding the limits by < ~3e-9).
        """
        q0 = _finite("q0", q0)
        q1 = _finite("q1", q1)
        duration = _move_duration(q0, q1, duration)
        if q1 == q0:
            return cls(q0, q1, 0.0, 0.0, duration, 0.0, 0.0)
        distance = abs(q1 - q0)
        fastest = cls.time_optimal(q0, q1, limits)
        shortest = fastest.duration
        if duration < shortest * (1.0 - DURATION_SLACK):
            raise InfeasibleError(
                f"duration {duration!r} s is shorter than the shortest feasible "
                f"{shortest!r} s for a move of {distance!r} within {limits}",
                shortest,
            )
        if duration <= shortest:
            scale = duration / shortest
            return cls._symmetric(
                q0,
                q1,
                fastest.accel_time * scale,
                fastest.accel_jerk_time * scale,
                fastest.cruise_time * scale,
            )

        a_max, j_max = limits.a_max, limits.j_max
        plateau_speed = a_max**2 / j_max  # smallest cruise speed whose ramp reaches a_max
        # Duration if the cruise speed were exactly plateau_speed (both formulas agree there).
        plateau_duration = (
            distance / plateau_speed + 2.0 * a_max / j_max if plateau_speed > 0.0 else math.inf
        )
        if fastest.peak_velocity >= plateau_speed and duration <= plateau_duration:
            offset = duration - a_max / j_max
            discriminant = max(0.0, offset**2 - 4.0 * distance / a_max)
            cruise_speed = 2.0 * distance / (offset + math.sqrt(discriminant))
            jerk_time = a_max / j_max
            ramp_time = jerk_time + cruise_speed / a_max
        else:
            jerk_time = _smallest_cubic_root(duration, distance / j_max)
            ramp_time = 2.0 * jerk_time
        cruise_time = _cruise_time(duration, ramp_time, ramp_time)
        return cls._symmetric(q0, q1, ramp_time, jerk_time, cruise_time)

    @classmethod
    def min_peak_acceleration(
        cls, q0: float, q1: float, limits: AxisLimits, duration: float
    ) -> DoubleS:
        """The profile of duration T with the least peak |acceleration| under ``limits``.

        Derivation: a profile with peak |a| <= A, |j| <= J, |v| <= v_max and duration T exists
        iff the time-optimal duration for limits (v_max, A, J) is <= T, which decreases in A.
        The least A is therefore the one whose time-optimal profile lasts exactly T.  That
        profile is symmetric with cruise speed ``v = min(2h/T, v_max)`` (2h/T is the peak speed
        of any symmetric no-cruise profile; if it exceeds v_max the optimum must cruise at
        v_max) and ramp time ``Ta = T - h/v`` (= T/2 without cruise).  The ramp reaches the
        plateau A with jerk J in ``Ta = A/J + v/A``, whose smaller root is::

            Tj = (Ta - sqrt(Ta^2 - 4 v / J)) / 2,   A = J Tj = v / (Ta - Tj)

        For no cruise this is the brief's ``a*(J) = J/2 (T/2 - sqrt(T^2/4 - 8D/(J T)))``;
        ``J = inf`` gives the trapezoid with ``A = v / Ta`` (4D/T^2 without cruise).  The
        square root is real exactly when T is at least the time-optimal duration.

        A zero move returns a rest profile of the requested duration (which may then be 0).

        Raises:
            ProfileError: if ``duration`` is not finite, negative, or 0 for a non-zero move.
            InfeasibleError: if T is shorter than the time-optimal duration (1e-9 relative
                slack), i.e. v_max, a_max or j_max cannot be met; carries that duration.
        """
        q0 = _finite("q0", q0)
        q1 = _finite("q1", q1)
        duration = _move_duration(q0, q1, duration)
        if q1 == q0:
            return cls(q0, q1, 0.0, 0.0, duration, 0.0, 0.0)
        distance = abs(q1 - q0)
        shortest = cls.time_optimal(q0, q1, limits).duration
        if duration < shortest * (1.0 - DURATION_SLACK):
            raise InfeasibleError(
                f"duration {duration!r} s is shorter than the shortest feasible "
                f"{shortest!r} s for a move of {distance!r} within {limits}",
                shortest,
            )
        if 2.0 * distance / duration <= limits.v_max:
            cruise_speed, ramp_time = 2.0 * distance / duration, 0.5 * duration
        else:
            cruise_speed = limits.v_max
            ramp_time = duration - distance / cruise_speed
        jerk_time = _least_jerk_time(ramp_time, cruise_speed, limits.j_max)
        cruise_time = _cruise_time(duration, ramp_time, ramp_time)
        return cls._symmetric(q0, q1, ramp_time, jerk_time, cruise_time)


ULP_NUDGES = 4  # a rounded sum is at most a few ulps off; never loop further


def _fit_decel_time(duration: float, accel_time: float, decel_time: float) -> float:
    """Td lowered by ulps where Ta + Td rounds above ``duration`` (fractions summing to 1)."""
    for _ in range(ULP_NUDGES):
        excess = accel_time + decel_time - duration
        if excess <= 0.0 or decel_time <= 0.0:
            break
        # The excess is a few ulps of the sum, far more than one ulp of a short phase.
        decel_time = max(0.0, math.nextafter(decel_time - excess, 0.0))
    return decel_time


def _cruise_time(duration: float, accel_time: float, decel_time: float) -> float:
    """Cruise time Tv = duration - Ta - Td >= 0, s, lowered by ulps where needed so that the
    floating-point sum Ta + Tv + Td (DoubleS.duration) never exceeds ``duration``: a move
    must end within its time budget exactly, not to round-off."""
    cruise_time = max(0.0, duration - accel_time - decel_time)
    for _ in range(ULP_NUDGES):
        excess = accel_time + cruise_time + decel_time - duration
        if excess <= 0.0 or cruise_time <= 0.0:
            break
        cruise_time = max(0.0, math.nextafter(cruise_time - excess, 0.0))
    return cruise_time


def _least_jerk_time(ramp_time: float, cruise_speed: float, j_max: float) -> float:
    """Jerk time Tj of the least-peak-acceleration ramp to ``cruise_speed`` in ``ramp_time``.

    Smaller root of ``J Tj^2 - J Ta Tj + v = 0`` written without cancellation as
    ``2 v / (J (Ta + sqrt(Ta^2 - 4 v/J)))``; the discriminant is clamped at 0 because callers
    accept durations a round-off below the feasibility boundary.
    """
    if math.isinf(j_max):
        return 0.0
    discriminant = max(0.0, ramp_time**2 - 4.0 * cruise_speed / j_max)
    return min(
        0.5 * ramp_time, 2.0 * cruise_speed / (j_max * (ramp_time + math.sqrt(discriminant)))
    )


def _smallest_cubic_root(duration: float, distance_over_jerk: float) -> float:
    """Smallest positive root Tj of ``2 Tj^3 - T Tj^2 + h/J = 0`` with Tj in (0, T/4].

    The cubic is decreasing on (0, T/3) and positive at 0; callers guarantee it is <= 0 at
    T/4 (the move fits in T with the 4-segment profile), so bisection on [0, T/4] converges.
    """
    low, high = 0.0, 0.25 * duration
    for _ in range(200):
        middle = 0.5 * (low + high)
        if middle in (low, high):  # interval no longer representable: machine precision
            break
        if 2.0 * middle**3 - duration * middle**2 + distance_over_jerk > 0.0:
            low = middle
        else:
            high = middle
    return high


def _time_optimal_times(distance: float, limits: AxisLimits) -> tuple[float, float, float]:
    """(Ta, Tj, Tv) of the symmetric time-optimal profile for ``distance`` > 0, s."""
    v_max, a_max, j_max = limits.v_max, limits.a_max, limits.j_max
    # Case 1: v_max reached.
    if v_max * j_max >= a_max**2:
        jerk_time = a_max / j_max
        ramp_time = jerk_time + v_max / a_max
    else:
        jerk_time = math.sqrt(v_max / j_max)
        ramp_time = 2.0 * jerk_time
    cruise_time = distance / v_max - ramp_time
    if cruise_time >= 0.0:
        return ramp_time, jerk_time, cruise_time
    # Case 2: no cruise, a_max reached.
    jerk_time = a_max / j_max
    discriminant = a_max**4 / j_max**2 + 4.0 * distance * a_max
    ramp_time = (a_max**2 / j_max + math.sqrt(discriminant)) / (2.0 * a_max)
    if ramp_time >= 2.0 * jerk_time:
        return ramp_time, jerk_time, 0.0
    # Case 3: neither v_max nor a_max reached, 4-segment profile.
    jerk_time = (distance / (2.0 * j_max)) ** (1.0 / 3.0)
    return 2.0 * jerk_time, jerk_time, 0.0


# ---------------------------------------------------------------------------------------------
# cycloidal "model" profile (Wu et al. Eq. 20-26)
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Cycloidal:
    """The paper's model profile: cycloidal ramps around a cruise (Wu et al. Eq. 20-26).

    In normalised time tau = t/T in [0, 1] with t1 = ``accel_end``, t2 = ``cruise_end``::

        theta1 = 2 pi tau / t1,         v = v_peak/(2 pi) (theta1 - sin theta1),  0 <= tau <= t1
                                        v = v_peak,                               t1 < tau <= t2
        theta2 = 2 pi (1 - tau)/(1 - t2), v = v_peak/(2 pi) (theta2 - sin theta2),  t2 < tau <= 1

    Eq. 21 as printed is ambiguous about the decel angle; we read it as
    theta2 = 2 pi (1 - tau) / (1 - t2), the only reading that is continuous (v = v_peak at
    tau = t2, v = 0 at tau = 1) and whose integral is Eq. 24-25: D = v_peak (1 + t2 - t1)/2,
    hence Eq. 26: ``v_peak = 2 D / (1 + t2 - t1)`` per unit normalised time (divide by T for
    units/s).  Acceleration ``v_peak/t1 (1 - cos theta1)`` is zero at the phase ends and
    peaks at theta = pi, so the profile is jerk-continuous; jerk ``2 pi v_peak/t1^2 sin
    theta1`` is zero at both ends of the move too.

    Peaks (real time): velocity ``|v_peak|/T``; acceleration
    ``2 |v_peak| / (min(t1, 1 - t2) T^2)``; jerk ``2 pi |v_peak| / (min(t1, 1 - t2)^2 T^3)``.
    With t1 = t2 = 0.5 the peak acceleration is 8 D / T^2.

    Attributes:
        q0, q1: start and end positions, units.
        duration: T > 0, s.
        accel_end: t1 as a fraction of T, 0 < t1 <= t2.
        cruise_end: t2 as a fraction of T, t2 < 1.
    """

    q0: float
    q1: float
    duration: float
    accel_end: float
    cruise_end: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "q0", _finite("q0", self.q0))
        object.__setattr__(self, "q1", _finite("q1", self.q1))
        object.__setattr__(self, "duration", _positive("duration", self.duration))
        accel_end = _finite("accel_end", self.accel_end)
        cruise_end = _finite("cruise_end", self.cruise_end)
        if not 0.0 < accel_end < 1.0:
            raise ProfileError(f"accel_end must be in (0, 1), got {accel_end!r}")
        if not accel_end <= cruise_end < 1.0:
            raise ProfileError(
                f"cruise_end must be in [accel_end, 1) = [{accel_end!r}, 1), got {cruise_end!r}"
            )
        object.__setattr__(self, "accel_end", accel_end)
        object.__setattr__(self, "cruise_end", cruise_end)

    @property
    def distance(self) -> float:
        """Signed move q1 - q0, units."""
        return self.q1 - self.q0

    @property
    def _normalised_peak(self) -> float:
        """Signed peak velocity per unit normalised time, Eq. 26: 2 D / (1 + t2 - t1), units."""
        return 2.0 * self.distance / (1.0 + self.cruise_end - self.accel_end)

    @property
    def _shortest_ramp(self) -> float:
        """Shorter of the accel and decel phases as a fraction of T."""
        return min(self.accel_end, 1.0 - self.cruise_end)

    @property
    def peak_velocity(self) -> float:
        """Cruise speed |v_peak| / T, units/s."""
        return abs(self._normalised_peak) / self.duration

    @property
    def peak_acceleration(self) -> float:
        """Exact max |acceleration| = 2 |v_peak| / (min(t1, 1 - t2) T^2), units/s^2."""
        return 2.0 * abs(self._normalised_peak) / (self._shortest_ramp * self.duration**2)

    @property
    def peak_jerk(self) -> float:
        """Exact max |jerk| = 2 pi |v_peak| / (min(t1, 1 - t2)^2 T^3), units/s^3."""
        return (
            2.0 * math.pi * abs(self._normalised_peak) / (self._shortest_ramp**2 * self.duration**3)
        )

    @property
    def breakpoints(self) -> tuple[float, ...]:
        """Phase boundaries plus the times of peak |acceleration| and |jerk| in each ramp, s."""
        accel_time = self.accel_end * self.duration
        cruise_end = self.cruise_end * self.duration
        decel_time = self.duration - cruise_end
        quarters = (0.0, 0.25, 0.5, 0.75, 1.0)
        return tuple(q * accel_time for q in quarters) + tuple(
            cruise_end + q * decel_time for q in quarters
        )

    def limit_ratios(self, limits: AxisLimits) -> tuple[float, float, float]:
        """(peak_v / v_max, peak_a / a_max, peak_j / j_max); all <= 1 means within limits."""
        return _ratios(self, limits)

    @cached_property
    def _phases(self) -> tuple[FloatArray, FloatArray]:
        """Phase table: (phase start times s, per-phase parameters).

        Rows: rest-before, accel ramp, cruise, decel ramp, rest-after.  Columns: origin
        position, anchor time, linear speed (cruise only), ramp mirror (+1 accel ramp measured
        forward from t = 0, -1 decel ramp measured backward from t = T, 0 no ramp) and ramp
        length (s; 1 as a harmless placeholder for rows without a ramp).
        """
        period = self.duration
        accel_time = self.accel_end * period
        cruise_end = self.cruise_end * period
        decel_time = period - cruise_end
        speed = self._normalised_peak / period  # signed cruise velocity, units/s
        starts = np.array([0.0, accel_time, cruise_end, period])
        table = np.array(
            [
                [self.q0, 0.0, 0.0, 0.0, 1.0],
                [self.q0, 0.0, 0.0, 1.0, accel_time],
                [self.q0 + 0.5 * speed * accel_time, accel_time, speed, 0.0, 1.0],
                [self.q1, period, 0.0, -1.0, decel_time],
                [self.q1, period, 0.0, 0.0, 1.0],
            ]
        )
        return starts, table

    def _evaluate(self, t: ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        """Position, velocity, acceleration and jerk at times ``t`` (s), shaped like ``t``."""
        times = np.asarray(t, dtype=np.float64)
        starts, table = self._phases
        row = np.searchsorted(starts, times, side="right")
        origin, anchor, linear_speed, mirror, ramp_length = (table[row, k] for k in range(5))
        # One cycloidal ramp formula serves both phases: the decel ramp is the accel ramp in
        # the time left to the end (mirror = -1), which flips position offset and acceleration
        # but not velocity or jerk.  Rows without a ramp have mirror = 0, hence u = 0.
        local = np.clip(mirror * (times - anchor), 0.0, ramp_length)
        peak = self._normalised_peak / self.duration
        two_pi = 2.0 * math.pi
        theta = two_pi * local / ramp_length
        one_minus_cos = 1.0 - np.cos(theta)
        sine = np.sin(theta)
        ramp_distance = peak * (
            0.5 * local**2 / ramp_length - ramp_length / two_pi**2 * one_minus_cos
        )
        position = origin + linear_speed * (times - anchor) + mirror * ramp_distance
        velocity = linear_speed + peak / two_pi * (theta - sine)
        # "+ 0.0" turns the -0.0 of negative moves at rest into a plain 0.0.
        acceleration = mirror * peak / ramp_length * one_minus_cos + 0.0
        jerk = two_pi * peak / ramp_length**2 * sine * np.abs(mirror) + 0.0
        return position, velocity, acceleration, jerk

    def at_time(self, t: ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray]:
        """(position units, velocity units/s, acceleration units/s^2) at times ``t`` (s).

        Each output has the shape of ``t``; at rest at q0 for t <= 0 and exactly at q1 for
        t >= duration.
        """
        position, velocity, acceleration, _ = self._evaluate(t)
        return position, velocity, acceleration

    def jerk_at(self, t: ArrayLike) -> FloatArray:
        """Jerk at times ``t`` (s), units/s^3, shaped like ``t``."""
        return self._evaluate(t)[3]

    @classmethod
    def time_optimal(cls, q0: float, q1: float, limits: AxisLimits) -> Cycloidal:
        """Shortest cycloidal profile whose peak v, a (and j if finite) are within ``limits``.

        See :func:`shortest_duration` for the derivation: the optimum is symmetric,
        t1 = 1 - t2 = c.  A zero move gets the unit-free choice T = 1 s, c = 0.5 (it cannot be
        shortened to 0 because Cycloidal needs T > 0).
        """
        q0 = _finite("q0", q0)
        q1 = _finite("q1", q1)
        if q1 == q0:
            return cls(q0, q1, 1.0, 0.5, 0.5)
        duration, ramp_fraction = _cycloidal_shortest(abs(q1 - q0), limits)
        return cls(q0, q1, duration, ramp_fraction, 1.0 - ramp_fraction)


def _cycloidal_shortest(distance: float, limits: AxisLimits) -> tuple[float, float]:
    """(shortest T in s, ramp fraction c) of a symmetric cycloidal profile within ``limits``.

    For fixed total ramp time t1 + (1 - t2) = 2c the peak speed 2D/(1 + t2 - t1) = D/(1 - c)
    is fixed and max(1/t1, 1/(1 - t2)) is least when t1 = 1 - t2, so the optimum is symmetric.
    The limits then require T >= each of::

        T_v(c) = D / ((1 - c) v_max)                       (increasing in c)
        T_a(c) = sqrt(2 D / ((1 - c) c a_max))             (decreasing on (0, 1/2])
        T_j(c) = (2 pi D / ((1 - c) c^2 j_max))^(1/3)      (decreasing on (0, 1/2])

    The max of an increasing and a decreasing function is least where they cross, or at
    c = 1/2 if the decreasing part still dominates there; bisection finds the crossing.
    """
    v_max, a_max, j_max = limits.v_max, limits.a_max, limits.j_max

    def velocity_bound(c: float) -> float:
        return distance / ((1.0 - c) * v_max)

    def ramp_bound(c: float) -> float:
        bound = math.sqrt(2.0 * distance / ((1.0 - c) * c * a_max))
        if math.isfinite(j_max):
            bound = max(bound, (2.0 * math.pi * distance / ((1.0 - c) * c**2 * j_max)) ** (1 / 3))
        return bound

    if velocity_bound(0.5) <= ramp_bound(0.5):
        return ramp_bound(0.5), 0.5
    low, high = 0.0, 0.5  # ramp_bound dominates near 0 (it diverges), velocity_bound at 0.5
    for _ in range(200):
        middle = 0.5 * (low + high)
        if middle in (low, high):
            break
        if ramp_bound(middle) > velocity_bound(middle):
            low = middle
        else:
            high = middle
    # At ``high`` the velocity bound dominates, so max(...) = velocity_bound(high) and both
    # bounds are satisfied; the gap to the exact crossing is one ulp of c.
    return max(velocity_bound(high), ramp_bound(high)), high


# ---------------------------------------------------------------------------------------------
# shortest durations and closed-form references
# ---------------------------------------------------------------------------------------------


def shortest_duration(q0: float, q1: float, limits: AxisLimits, kind: str) -> float:
    """Shortest rest-to-rest duration (s) of a profile family within ``limits``.

    Args:
        q0, q1: start and end positions, units.
        limits: axis limits.
        kind: ``"scurve"`` (time-optimal double-S), ``"trapezoid"`` (time-optimal double-S
            with the jerk limit ignored) or ``"cycloidal"`` (symmetric :class:`Cycloidal`
            within v, a and, if finite, j).

    Returns:
        The duration; 0 for a zero move.
    """
    if kind not in PROFILE_KINDS:
        raise ProfileError(f"kind must be one of {PROFILE_KINDS}, got {kind!r}")
    q0 = _finite("q0", q0)
    q1 = _finite("q1", q1)
    if q1 == q0:
        return 0.0
    if kind == "scurve":
        return DoubleS.time_optimal(q0, q1, limits).duration
    if kind == "trapezoid":
        return DoubleS.time_optimal(q0, q1, limits.without_jerk_limit()).duration
    return _cycloidal_shortest(abs(q1 - q0), limits)[0]


def least_peak_acceleration(distance: float, duration: float) -> float:
    """4 |D| / T^2: no rest-to-rest move of ``distance`` in ``duration`` has lower peak |a|.

    (Accelerate at A for T/2, decelerate at A for T/2: D = A T^2 / 4.)  units/s^2.
    """
    distance = abs(_finite("distance", distance))
    duration = _positive("duration", duration)
    return 4.0 * distance / duration**2


def least_peak_jerk(distance: float, duration: float) -> float:
    """32 |D| / T^3: least peak |jerk| of a rest-to-rest move with zero end accelerations.

    Achieved by the symmetric 4-segment profile with Tj = T/4 (D = 2 J Tj^3).  units/s^3.
    """
    distance = abs(_finite("distance", distance))
    duration = _positive("duration", duration)
    return 32.0 * distance / duration**3


def least_peak_acceleration_with_jerk_limit(
    distance: float, duration: float, j_max: float
) -> float:
    """Least peak |a| of a move in ``duration`` with |jerk| <= ``j_max`` (no velocity cap).

    ``a*(J) = J/2 (T/2 - sqrt(T^2/4 - 8D/(J T)))``, computed without cancellation as
    ``4D / (T (T/2 + sqrt(T^2/4 - 8D/(J T))))``; tends to 4D/T^2 as J -> inf.  units/s^2.

    Raises:
        ProfileError: if j_max is not > 0, or j_max < 32 D / T^3 (no such move exists).
    """
    distance = abs(_finite("distance", distance))
    duration = _positive("duration", duration)
    if isinstance(j_max, (int, float)) and math.isinf(j_max) and j_max > 0:
        return least_peak_acceleration(distance, duration)
    j_max = _positive("j_max", j_max)
    least_jerk = least_peak_jerk(distance, duration)
    if j_max < least_jerk * (1.0 - _ROUNDOFF_SLACK):
        raise ProfileError(
            f"j_max {j_max!r} is below 32 D / T^3 = {least_jerk!r}; no move of {distance!r} "
            f"in {duration!r} s exists"
        )
    discriminant = max(0.0, duration**2 / 4.0 - 8.0 * distance / (j_max * duration))
    return 4.0 * distance / (duration * (0.5 * duration + math.sqrt(discriminant)))


def cycloidal_least_peak_ramp(
    distance: float, duration: float, max_velocity: float = math.inf
) -> float:
    """Ramp fraction c of the :class:`Cycloidal` move of least peak |a| (and |j|) in T.

    The move is symmetric, t1 = 1 - t2 = c, with ``c = min(1/2, 1 - |D| / (v_max T))``: the
    no-cruise shape t1 = t2 = 1/2 when it keeps the velocity limit, else the cruise at exactly
    v_max. Derivation (Eq. 22-26, normalised time): with ramps r1 = t1 and r2 = 1 - t2 (their
    sum s <= 1 since t1 <= t2) the peak speed is 2D / ((2 - s) T), which depends on s alone, so
    the velocity limit reads s <= 2 (1 - D / (v_max T)); the peak |a| is
    4D / ((2 - s) min(r1, r2) T^2) and the peak |j| is 2 pi 2D / ((2 - s) min(r1, r2)^2 T^3).
    Both fall as s grows and as min(r1, r2) grows, and min(r1, r2) <= s/2 with equality when
    r1 = r2: so the largest symmetric s allowed is optimal for peak |a| and peak |j| at once.
    Hence if this shape breaks the acceleration or jerk limit, no cycloidal move of duration T
    keeps them.

    Raises:
        ProfileError: if ``|D| >= v_max T`` (c <= 0: no cycloidal move is that fast).
    """
    distance = abs(_finite("distance", distance))
    duration = _positive("duration", duration)
    if not (isinstance(max_velocity, (int, float)) and max_velocity == math.inf):
        max_velocity = _positive("max_velocity", max_velocity)
    ramp = min(0.5, 1.0 - distance / (max_velocity * duration))
    if not ramp > 0.0:
        raise ProfileError(
            f"a cycloidal move of {distance!r} in {duration!r} s needs a peak speed above "
            f"max_velocity {max_velocity!r}"
        )
    return ramp


def cycloidal_least_peak_acceleration(
    distance: float, duration: float, max_velocity: float = math.inf
) -> float:
    """Least peak |a| of a :class:`Cycloidal` move within ``max_velocity``, units/s^2.

    ``2 |D| / ((1 - c) c T^2)`` with c = :func:`cycloidal_least_peak_ramp`; without a velocity
    limit (or when it does not bind) c = 1/2 and this is 8 |D| / T^2 (t1 = t2 = 0.5).
    """
    distance = abs(_finite("distance", distance))
    duration = _positive("duration", duration)
    ramp = cycloidal_least_peak_ramp(distance, duration, max_velocity)
    if ramp == 0.5:
        return 8.0 * distance / duration**2
    return 2.0 * distance / ((1.0 - ramp) * ramp * duration**2)
