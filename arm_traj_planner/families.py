"""Move families: the decision space an optimiser searches for one move.

A family maps a decision vector ``x`` in a box (``bounds``) to a trajectory, by construction
always well-formed: phase ordering such as t1 <= t2 is encoded, not rejected. Per axis, in
normalised time (fractions of the duration T):

- ``scurve`` (7-segment double-S, Eq. 12-14): ``(u_accel, u_cruise, jerk_share)``:
  accel_fraction = u_accel, decel_fraction = (1 - u_accel)(1 - u_cruise), so the acceleration
  phase ends at t1 = u_accel T and the cruise ends at t2 = t1 + u_cruise (T - t1) <= T; the
  jerk ramps take ``jerk_share`` of each phase (1 = no constant-acceleration segment, the 5- and
  4-segment forms).
- ``trapezoid`` (Eq. 11): ``(u_accel, u_cruise)``, no jerk ramps.
- ``cycloidal`` (Eq. 20-26): ``(u_accel, u_cruise)`` -> the paper's (t1, t2).

With ``variable_duration`` one more variable u_T picks T = T_min + u_T (max_duration - T_min),
for objectives that reward time (Table 2).

Every axis shares T, so all axes start and end together (synchronised).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from .objectives import (
    BATCH_OBJECTIVES,
    LIMIT_TOLERANCE,
    Evaluator,
    FitnessFunction,
    Limits,
    Weights,
    limit_excesses,
    objective_value,
    objective_values,
    penalized_rows,
    ratio_to_limit,
    trajectory_fitness_function,
)
from .profiles import (
    ULP_NUDGES,
    AxisLimits,
    Cycloidal,
    DoubleS,
    InfeasibleError,
    Profile1D,
    ProfileError,
    cycloidal_least_peak_ramp,
    shortest_duration,
)
from .trajectory import JointSpaceTrajectory

DEFAULT_WEIGHTS = Weights()

# The hand-tuned "trial-and-error" profile the paper starts from, and our baseline: the
# classic one-third rule (accelerate, cruise, decelerate for a third of the time each), with
# jerk ramps taking half of each acceleration phase for the S-curve.
BASELINE_ACCEL_FRACTION = 1.0 / 3.0
BASELINE_CRUISE_SHARE = 0.5  # of what is left after the acceleration phase: t2 = 2T/3
BASELINE_JERK_SHARE = 0.5

# Box of each normalised variable. The margins keep every phase a little longer than zero, so
# a decoded profile is never degenerate by accident.
U_ACCEL_BOUNDS = (1e-3, 1.0 - 1e-3)
U_CRUISE_BOUNDS = (0.0, 1.0 - 1e-3)
JERK_SHARE_BOUNDS = (0.0, 1.0)

PARAMETERS_PER_AXIS = {"scurve": 3, "trapezoid": 2, "cycloidal": 2}
# s: the shortest move planned, whatever its size and budget. A trajectory needs a duration
# > 0 to be sampled and sent; a move that does not move, or one so small (under about 6e-10 m
# with the default jerk limits) that its limits would allow less, takes 1 ms. One rule for the
# time-optimal answer and for INFEASIBLE: the shortest duration reported is the one planned.
MIN_DURATION = 1e-3


def planned_shortest(limits_shortest: float) -> float:
    """The shortest duration the planner plans for a move (s): what its limits allow, but at
    least MIN_DURATION."""
    return max(limits_shortest, MIN_DURATION)


def too_short_message(max_duration: float, shortest: float, what: str) -> str:
    """INFEASIBLE's message: the budget, the shortest duration and why it is that long."""
    why = (
        f" (the planner's minimum duration, {MIN_DURATION * 1e3:g} ms; the limits alone "
        "would allow less)"
        if shortest <= MIN_DURATION
        else ""
    )
    return (
        f"max_duration {max_duration:.6g} s is too short for the limits: the shortest feasible "
        f"duration of this {what} is {shortest:.6g} s{why}"
    )


# Objectives that are a monotone combination (max plus a small mean) of per-axis terms, each
# depending only on that axis's own variables at a fixed duration.
SEPARABLE_OBJECTIVES = ("peak_accel_normalized", "peak_accel", "peak_jerk")

# Objectives with a closed-form optimum per profile (analytic_x); see analytic_x.
ANALYTIC_OBJECTIVES = {
    "scurve": ("peak_accel_normalized", "peak_accel", "peak_jerk", "duration"),
    "trapezoid": ("peak_accel_normalized", "peak_accel", "duration"),
    "cycloidal": ("peak_accel_normalized", "peak_accel", "peak_jerk", "duration"),
}


def _limit_ratio(profile: Profile1D, limits: AxisLimits, with_jerk: bool) -> float:
    ratios = [
        profile.peak_velocity / limits.v_max,
        profile.peak_acceleration / limits.a_max,
    ]
    if with_jerk and math.isfinite(limits.j_max):
        ratios.append(profile.peak_jerk / limits.j_max)
    return max(ratios)


def duration_from_unit(unit: float, shortest: float, max_duration: float) -> float:
    """The move's duration (s) for a decision variable ``unit`` in [0, 1] (clipped):
    ``shortest`` at 0, ``max_duration`` at 1."""
    u_duration = float(np.clip(unit, 0.0, 1.0))
    # min(): shortest + 1 * (max - shortest) can round an ulp above max_duration.
    return min(shortest + u_duration * (max_duration - shortest), max_duration)


@dataclass(frozen=True)
class CandidatePeaks:
    """Analytic peaks of n decoded candidates, one row per candidate, joints along axis 1.

    velocity: (n, n_joints) units/s; acceleration: (n, n_joints) units/s^2; jerk:
    (n, n_joints) units/s^3 (inf where a phase has an acceleration step); duration: (n,) s.
    Row i equals the peaks of ``family.decode(candidates[i])``.
    """

    velocity: NDArray[np.float64]
    acceleration: NDArray[np.float64]
    jerk: NDArray[np.float64]
    duration: NDArray[np.float64]


def _fit_decel_times(
    duration: NDArray[np.float64], accel_time: NDArray[np.float64], decel_time: NDArray[np.float64]
) -> NDArray[np.float64]:
    """profiles._fit_decel_time elementwise (the same ulp nudges, so values stay identical)."""
    for _ in range(ULP_NUDGES):
        excess = accel_time + decel_time - duration
        over = (excess > 0.0) & (decel_time > 0.0)
        if not over.any():
            break
        lowered = np.maximum(0.0, np.nextafter(decel_time - excess, 0.0))
        decel_time = np.where(over, lowered, decel_time)
    return decel_time


def _cruise_times(
    duration: NDArray[np.float64], accel_time: NDArray[np.float64], decel_time: NDArray[np.float64]
) -> NDArray[np.float64]:
    """profiles._cruise_time elementwise: Tv = max(0, T - Ta - Td) with the same ulp nudges."""
    cruise_time = np.maximum(0.0, duration - accel_time - decel_time)
    for _ in range(ULP_NUDGES):
        excess = accel_time + cruise_time + decel_time - duration
        over = (excess > 0.0) & (cruise_time > 0.0)
        if not over.any():
            break
        lowered = np.maximum(0.0, np.nextafter(cruise_time - excess, 0.0))
        cruise_time = np.where(over, lowered, cruise_time)
    return cruise_time


@dataclass(frozen=True)
class JointMoveFamily:
    """All synchronised joint-space moves from ``start`` to ``goal`` of one profile kind.

    start, goal: joint positions (m, rad), shape (n_joints,); limits: one AxisLimits per joint;
    max_duration: s. Raises InfeasibleError (with the shortest duration) at construction when no
    move of this kind can end within max_duration.
    """

    joint_names: tuple[str, ...]
    start: NDArray[np.float64]
    goal: NDArray[np.float64]
    axis_limits: tuple[AxisLimits, ...]
    profile: str
    max_duration: float
    variable_duration: bool = False
    shortest: float = field(init=False)

    def __post_init__(self) -> None:
        if self.profile not in PARAMETERS_PER_AXIS:
            raise ValueError(f"unknown profile '{self.profile}'")
        shortest = max(
            shortest_duration(float(q0), float(q1), limits, self.profile)
            for q0, q1, limits in zip(self.start, self.goal, self.axis_limits, strict=True)
        )
        # Not min(MIN_DURATION, max_duration): the shortest duration must not depend on the
        # budget, or a tiny move takes 1 ms with a 3 s budget while INFEASIBLE reports less.
        shortest = planned_shortest(shortest)
        object.__setattr__(self, "shortest", shortest)
        if shortest > self.max_duration * (1.0 + 1e-9):
            raise InfeasibleError(
                too_short_message(self.max_duration, shortest, f"{self.profile} move"), shortest
            )

    # -- the decision space -------------------------------------------------------------------
    @property
    def per_axis(self) -> int:
        return PARAMETERS_PER_AXIS[self.profile]

    @property
    def dimension(self) -> int:
        return self.per_axis * len(self.joint_names) + int(self.variable_duration)

    @property
    def bounds(self) -> NDArray[np.float64]:
        """(dimension, 2) box of the decision vector."""
        axis_box = [U_ACCEL_BOUNDS, U_CRUISE_BOUNDS, JERK_SHARE_BOUNDS][: self.per_axis]
        rows = axis_box * len(self.joint_names)
        if self.variable_duration:
            rows.append((0.0, 1.0))
        return np.array(rows, dtype=float)

    @property
    def limits(self) -> Limits:
        """The limits every candidate is checked on (no jerk limit for the trapezoid)."""
        jerk = [math.inf if self.profile == "trapezoid" else lim.j_max for lim in self.axis_limits]
        return Limits(
            max_velocity=np.array([lim.v_max for lim in self.axis_limits]),
            max_acceleration=np.array([lim.a_max for lim in self.axis_limits]),
            max_jerk=np.array(jerk),
            max_duration=self.max_duration,
        )

    def duration_of(self, x: NDArray[np.float64]) -> float:
        if not self.variable_duration:
            return self.max_duration
        return duration_from_unit(x[-1], self.shortest, self.max_duration)

    def decode(self, x: NDArray[np.float64]) -> JointSpaceTrajectory:
        """The trajectory of decision vector ``x`` (clipped into the box)."""
        x = np.clip(np.asarray(x, dtype=float), self.bounds[:, 0], self.bounds[:, 1])
        duration = self.duration_of(x)
        profiles: list[Profile1D] = []
        for axis, (q0, q1) in enumerate(zip(self.start, self.goal, strict=True)):
            u = x[axis * self.per_axis : (axis + 1) * self.per_axis]
            profiles.append(self._axis_profile(float(q0), float(q1), duration, u))
        return JointSpaceTrajectory(self.joint_names, tuple(profiles))

    # -- batch evaluation (the optimisers' hot path) -------------------------------------------
    def peaks(self, candidates: NDArray[np.float64]) -> CandidatePeaks:
        """Peaks of every candidate in closed form, without building profile objects.

        candidates: (n, dimension) or (dimension,) decision vectors (clipped into the box like
        :meth:`decode`). The arithmetic is DoubleS.fixed_time's and Cycloidal's, operation for
        operation, so each row equals the peaks of ``decode(candidates[i])``.
        """
        X = np.atleast_2d(np.asarray(candidates, dtype=float))
        bounds = self.bounds
        X = np.clip(X, bounds[:, 0], bounds[:, 1])
        n = X.shape[0]
        if self.variable_duration:
            duration = np.minimum(
                self.shortest + np.clip(X[:, -1], 0.0, 1.0) * (self.max_duration - self.shortest),
                self.max_duration,
            )
        else:
            duration = np.full(n, float(self.max_duration))
        joints = len(self.joint_names)
        blocks = X[:, : self.per_axis * joints].reshape(n, joints, self.per_axis)
        distance = np.abs(
            np.array([float(q1) - float(q0) for q0, q1 in zip(self.start, self.goal, strict=True)])
        )
        moving = distance != 0.0
        T = duration[:, None]
        u_accel = blocks[:, :, 0]
        if self.profile == "cycloidal":
            cruise_end = u_accel + blocks[:, :, 1] * (1.0 - u_accel)
            normalised_peak = 2.0 * distance / (1.0 + cruise_end - u_accel)
            ramp = np.minimum(u_accel, 1.0 - cruise_end)
            velocity = normalised_peak / T
            # float_power is libm's pow, as Python's ** in Cycloidal; numpy's ** is not (x**2 is
            # x*x, x**3 two products), which differs in the last bit now and then.
            acceleration = 2.0 * normalised_peak / (ramp * np.float_power(T, 2))
            jerk = (
                2.0 * math.pi * normalised_peak / (np.float_power(ramp, 2) * np.float_power(T, 3))
            )
            return CandidatePeaks(velocity, acceleration, jerk, duration.copy())
        decel_fraction = (1.0 - u_accel) * (1.0 - blocks[:, :, 1])
        jerk_share = blocks[:, :, 2] if self.profile == "scurve" else np.zeros_like(u_accel)
        accel_time = u_accel * T
        full_duration = np.broadcast_to(T, u_accel.shape)
        decel_time = _fit_decel_times(full_duration, accel_time, decel_fraction * T)
        cruise_time = _cruise_times(full_duration, accel_time, decel_time)
        accel_jerk_time = jerk_share * 0.5 * accel_time
        decel_jerk_time = jerk_share * 0.5 * decel_time
        with np.errstate(divide="ignore", invalid="ignore"):
            speed = distance / (0.5 * accel_time + cruise_time + 0.5 * decel_time)
            accel_level = speed / (accel_time - accel_jerk_time)
            decel_level = speed / (decel_time - decel_jerk_time)
            accel_jerk = np.where(accel_jerk_time == 0.0, math.inf, accel_level / accel_jerk_time)
            decel_jerk = np.where(decel_jerk_time == 0.0, math.inf, decel_level / decel_jerk_time)
        velocity = np.where(moving, speed, 0.0)
        acceleration = np.where(moving, np.maximum(accel_level, decel_level), 0.0)
        jerk = np.where(moving, np.maximum(accel_jerk, decel_jerk), 0.0)
        total = np.max(accel_time + cruise_time + decel_time, axis=1)
        return CandidatePeaks(velocity, acceleration, jerk, total)

    def separable(self, objective: str) -> bool:
        """Whether ``objective`` (with model fitness) splits into independent per-axis terms:
        at a fixed duration each axis's variables change only that axis's peaks, and the
        max-over-axes objectives are minimised by minimising every axis."""
        return not self.variable_duration and objective in SEPARABLE_OBJECTIVES

    @property
    def axis_blocks(self) -> list[slice]:
        """The decision variables of each axis."""
        return [
            slice(axis * self.per_axis, (axis + 1) * self.per_axis)
            for axis in range(len(self.joint_names))
        ]

    def axis_fitness_function(self, objective: str) -> FitnessFunction:
        """(n, dimension) candidates -> (n, n_axes): each axis's own term of ``objective``
        (its peak |a| / a_max, peak |a| or peak |j| / j_max), or ``penalized(excess)`` when
        that axis breaks one of its limits. For optimizers.minimize_separable."""
        if not self.separable(objective):
            raise ValueError(f"objective '{objective}' does not separate by axis here")
        limits = self.limits

        def axis_fitness(candidates: NDArray[np.float64]) -> NDArray[np.float64]:
            peaks = self.peaks(np.atleast_2d(np.asarray(candidates, dtype=float)))
            ratios = np.stack(
                [
                    ratio_to_limit(peaks.velocity, limits.max_velocity),
                    ratio_to_limit(peaks.acceleration, limits.max_acceleration),
                    ratio_to_limit(peaks.jerk, limits.max_jerk),
                ]
            )
            excess = np.sum(np.maximum(ratios - (1.0 + LIMIT_TOLERANCE), 0.0), axis=0)
            excess = np.where(np.all(np.isfinite(ratios), axis=0), excess, math.inf)
            if objective == "peak_accel":
                terms = peaks.acceleration
            elif objective == "peak_accel_normalized":
                terms = ratios[1]
            else:
                terms = ratios[2]
            return np.where(excess > 0.0, penalized_rows(excess), terms)

        return axis_fitness

    def fitness_function(
        self,
        objective: str,
        weights: Weights = DEFAULT_WEIGHTS,
        evaluator: Evaluator | None = None,
    ) -> FitnessFunction:
        """The optimisers' objective: (n, dimension) candidates -> (n,) fitness.

        Limits are checked on the planned peaks (:meth:`peaks`, batch): a limit-breaking
        candidate gets ``penalized(excess)``. The others get ``objective`` - for the model
        (``evaluator`` None) from the same peaks in one batch, otherwise from what
        ``evaluator`` measures on their decoded trajectories (only feasible ones are decoded
        and run). Values equal, candidate by candidate, those of decoding every candidate and
        calling limit_excess / objective_value / penalized on it.
        """
        limits = self.limits
        if evaluator is None and objective not in BATCH_OBJECTIVES:
            raise ValueError(f"objective '{objective}' needs a measuring evaluator (fitness sim)")

        def fitness_of(candidates: NDArray[np.float64]) -> NDArray[np.float64]:
            X = np.atleast_2d(np.asarray(candidates, dtype=float))
            peaks = self.peaks(X)
            excess = limit_excesses(
                peaks.velocity, peaks.acceleration, peaks.jerk, peaks.duration, limits
            )
            feasible = excess <= 0.0
            values = penalized_rows(excess)
            if evaluator is None:
                quality = objective_values(
                    objective, peaks.acceleration, peaks.jerk, peaks.duration, limits, weights
                )
                return np.where(feasible, quality, values)
            indices = np.flatnonzero(feasible)
            if indices.size:
                measurements = evaluator([self.decode(X[index]) for index in indices])
                for index, measurement in zip(indices, measurements, strict=True):
                    values[index] = objective_value(objective, measurement, limits, weights)
            return values

        return fitness_of

    def reference_fitness_function(
        self,
        objective: str,
        weights: Weights = DEFAULT_WEIGHTS,
        evaluator: Evaluator | None = None,
    ) -> FitnessFunction:
        """The object path of :meth:`fitness_function`: decode every candidate into profile
        objects and judge it with the scalar limit_excess / objective_value / penalized (what
        planner.plan did before the batch path). Slow; kept as the reference it is tested
        against."""
        return trajectory_fitness_function(self.decode, self.limits, objective, weights, evaluator)

    def _axis_profile(
        self, q0: float, q1: float, duration: float, u: NDArray[np.float64]
    ) -> Profile1D:
        accel_fraction = float(u[0])
        if self.profile == "cycloidal":
            cruise_end = accel_fraction + float(u[1]) * (1.0 - accel_fraction)
            return Cycloidal(q0, q1, duration, accel_fraction, cruise_end)
        decel_fraction = (1.0 - accel_fraction) * (1.0 - float(u[1]))
        jerk_share = float(u[2]) if self.profile == "scurve" else 0.0
        return DoubleS.fixed_time(
            q0, q1, duration, accel_fraction, decel_fraction, jerk_share, jerk_share
        )

    def encode_axis(self, profile: DoubleS) -> NDArray[np.float64]:
        """Decision variables of one axis that reproduce a double-S ``profile`` of duration T."""
        duration = profile.duration
        u_accel = profile.accel_time / duration
        decel_fraction = profile.decel_time / duration
        u_cruise = 1.0 - decel_fraction / (1.0 - u_accel) if u_accel < 1.0 else 0.0
        jerk_share = 2.0 * profile.accel_jerk_time / profile.accel_time if profile.accel_time else 0
        return np.array([u_accel, u_cruise, jerk_share][: self.per_axis], dtype=float)

    # -- distinguished points -----------------------------------------------------------------
    def default_x(self) -> NDArray[np.float64]:
        """The baseline: the hand-tuned one-third-rule profile on every axis, at max_duration.

        An axis whose hand-tuned profile would break a limit (a long move near the shortest
        duration) gets instead the always-feasible synchronised profile (its time-optimal
        profile with the peak velocity lowered until it takes T), or for the cycloidal profile
        the feasible (t1, t2) with the lowest limit ratio, so the baseline is always feasible.
        """
        hand_tuned = [BASELINE_ACCEL_FRACTION, BASELINE_CRUISE_SHARE, BASELINE_JERK_SHARE]
        x = np.array(hand_tuned[: self.per_axis] * len(self.joint_names), dtype=float)
        if self.variable_duration:
            x = np.append(x, 1.0)
        duration = self.duration_of(x)
        with_jerk = self.profile != "trapezoid"
        for axis, (q0, q1, limits) in enumerate(
            zip(self.start, self.goal, self.axis_limits, strict=True)
        ):
            block = slice(axis * self.per_axis, (axis + 1) * self.per_axis)
            profile = self._axis_profile(float(q0), float(q1), duration, x[block])
            if _limit_ratio(profile, limits, with_jerk) <= 1.0 + 1e-9:
                continue
            x[block] = self._feasible_axis(float(q0), float(q1), limits, duration)
        return x

    def _feasible_axis(
        self, q0: float, q1: float, limits: AxisLimits, duration: float
    ) -> NDArray[np.float64]:
        if self.profile != "cycloidal":
            axis_limits = limits if self.profile == "scurve" else _without_jerk(limits)
            return self.encode_axis(DoubleS.synchronized(q0, q1, axis_limits, duration))
        # The shortest cycloidal shape stretched to T: its peaks scale by (T_min/T)^k <= 1.
        fastest = Cycloidal.time_optimal(q0, q1, limits)
        accel_end, cruise_end = fastest.accel_end, fastest.cruise_end
        return np.array([accel_end, (cruise_end - accel_end) / (1.0 - accel_end)])

    def analytic_x(self, objective: str) -> NDArray[np.float64] | None:
        """The closed-form optimum of ``objective`` for this profile, or None where there is none.

        - peak_accel, peak_accel_normalized: per axis the least peak |a| in T = max_duration
          (scurve: a*(J) = J/2 (T/2 - sqrt(T^2/4 - 8D/(J T))); trapezoid: 4D/T^2; cycloidal:
          2D / ((1 - c) c T^2) at t1 = 1 - t2 = c = min(1/2, 1 - D/(v_max T)), i.e. 8D/T^2 at
          t1 = t2 = 1/2 unless the move must cruise at v_max). Minimising every axis minimises
          the largest one too.
        - peak_jerk: scurve 32D/T^3 per axis, the symmetric 4-segment profile; cycloidal the
          same shape as for peak |a|, which is also its family's least peak |j|.
        - duration: every axis synchronised at the shortest feasible duration (cycloidal: each
          axis's least-peak shape above at that duration).
        Returns None when the closed-form profile of some axis breaks another limit.
        """
        if objective not in ANALYTIC_OBJECTIVES[self.profile]:
            return None
        duration = self.shortest if objective == "duration" else self.max_duration
        blocks = []
        for q0, q1, limits in zip(self.start, self.goal, self.axis_limits, strict=True):
            block = self._analytic_axis(objective, float(q0), float(q1), limits, duration)
            if block is None:
                return None
            blocks.append(block)
        x = np.concatenate(blocks)
        if self.variable_duration:
            x = np.append(x, 0.0 if objective == "duration" else 1.0)
        return x

    def _analytic_axis(
        self, objective: str, q0: float, q1: float, limits: AxisLimits, duration: float
    ) -> NDArray[np.float64] | None:
        if q0 == q1:  # a still axis: every profile is the zero move
            return np.array([0.5, 0.0, 1.0][: self.per_axis])
        with_jerk = self.profile != "trapezoid"
        axis_limits = limits if with_jerk else _without_jerk(limits)
        try:
            if self.profile == "cycloidal":
                ramp = cycloidal_least_peak_ramp(q1 - q0, duration, limits.v_max)
                u = self._cycloidal_axis_x(ramp)
                if u is None:
                    return None
                profile: Profile1D = self._axis_profile(q0, q1, duration, u)
            elif objective == "duration":
                profile = DoubleS.synchronized(q0, q1, axis_limits, duration)
            elif objective == "peak_jerk":
                quarter = 0.5  # Ta = T/2 with jerk ramps filling it: the 4-segment form
                profile = DoubleS.fixed_time(q0, q1, duration, quarter, quarter, 1.0, 1.0)
            else:
                profile = DoubleS.min_peak_acceleration(q0, q1, axis_limits, duration)
        except ProfileError:  # InfeasibleError included
            return None
        if _limit_ratio(profile, limits, with_jerk) > 1.0 + 1e-9:
            # The closed form is also the least peak |j| of its family (see
            # cycloidal_least_peak_ramp): if it breaks a limit, every member does.
            return None
        if isinstance(profile, DoubleS):
            return self.encode_axis(profile)
        return u

    @staticmethod
    def _cycloidal_axis_x(ramp: float) -> NDArray[np.float64] | None:
        """Decision variables of the symmetric cycloidal shape t1 = 1 - t2 = ``ramp``, or None
        when the box (whose margins keep every phase longer than 1e-3 T) cannot hold it."""
        u_accel = ramp
        u_cruise = (1.0 - 2.0 * ramp) / (1.0 - ramp)
        if not (
            U_ACCEL_BOUNDS[0] <= u_accel <= U_ACCEL_BOUNDS[1]
            and U_CRUISE_BOUNDS[0] <= u_cruise <= U_CRUISE_BOUNDS[1]
        ):
            return None
        return np.array([u_accel, u_cruise])


def _without_jerk(limits: AxisLimits) -> AxisLimits:
    return AxisLimits(limits.v_max, limits.a_max, math.inf)


def axis_limits_from(
    max_velocity: Sequence[float], max_acceleration: Sequence[float], max_jerk: Sequence[float]
) -> tuple[AxisLimits, ...]:
    return tuple(
        AxisLimits(v, a, j)
        for v, a, j in zip(max_velocity, max_acceleration, max_jerk, strict=True)
    )
