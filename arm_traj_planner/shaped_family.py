"""``profile: shaped``: a double-S (or a path's lambda(t)) convolved with an input shaper that
cancels the payload's slosh band. No rclpy here.

Decision vector: per axis (joint moves) or per segment (paths) the base double-S's
``(u_accel, u_cruise, jerk_share)`` exactly as families.py / path_family.py encode them, then
for ``shaper: optimized`` one design-frequency ratio r_k per ZV factor (the shaper is
``zv_product(f r_k)``: a zero at each f r_k). The base profile gets ``T - L`` (L = the
shaper's length), so the move still ends within the budget; every axis gets the same shaper,
so all axes still start and end together.

Guarantees kept by construction and by the checks:

- duration: T_base + L <= T (T_base nudged down by ulps where the sum rounds up);
- limits: every candidate is judged on the exact peaks of the SHAPED profile (joint moves:
  shapers.ShapedProfile's closed-form peaks; paths: joints sampled densely, limits tightened
  by cartesian.DURATION_MARGIN as path_family does); positive impulses summing to 1 never
  raise the base's |v|, |a|, |j|;
- paths: shaping re-times lambda(t) only, so the tool stays on the line/arc exactly.

Seeds: ``analytic_x`` is the closed-form design: the least-peak-acceleration double-S per
axis in T - L (families.JointMoveFamily.analytic_x on the shortened budget) with the named
shaper, or for ``auto`` / ``optimized`` the ZV factors at Chebyshev nodes of the band, as
many as it takes to hold the band's residual ratio below BAND_TOLERANCE.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .cartesian import (
    DURATION_MARGIN,
    CartesianSegment,
    MultiSegmentTrajectory,
    PathTrajectory,
    SegmentPlanner,
)
from .families import DEFAULT_WEIGHTS, JointMoveFamily, duration_from_unit
from .kinematics import GantryKinematics
from .objectives import (
    Evaluator,
    FitnessFunction,
    Limits,
    Measurement,
    ModelEvaluator,
    Weights,
    limit_excesses,
    objective_value,
    penalized_rows,
    trajectory_fitness_function,
)
from .path_family import PATH_JERK_SHARE_BOUNDS, U_ACCEL_BOUNDS, U_CRUISE_BOUNDS, PathMoveFamily
from .payload import (
    PayloadMode,
    end_phasors,
    model_rate_hz,
    residual_amplitudes,
    tool_horizontal_state,
    uniform_sample_weights,
)
from .profiles import AxisLimits, DoubleS, InfeasibleError
from .shapers import ShapedProfile, Shaper, named_shaper, zv_product

FloatArray = NDArray[np.float64]

BAND_TOLERANCE = 2e-4
"""Worst residual ratio over the band the closed-form ``auto`` design holds (shaped /
unshaped): the ZV factors are added until the band is below it."""
MAX_FACTORS = 10
RATIO_MARGIN = 0.1  # design ratios may go this far beyond the band's edges
MIN_BASE_DURATION = 1e-3
MAX_BATCH_IMPULSES = 32  # beyond, the object path's per-candidate arrays are faster
BATCH_CHUNK = 8  # candidates per block of the batch path (cache-sized)


def chebyshev_ratios(band: float, factors: int) -> tuple[float, ...]:
    """Design-frequency ratios f_k / f at the Chebyshev nodes of [1 - b, 1 + b]."""
    if band == 0.0 or factors == 1:
        return (1.0,) * factors
    k = np.arange(factors)
    nodes = np.cos((2 * k + 1) * math.pi / (2 * factors))
    return tuple(float(1.0 + band * node) for node in sorted(nodes))


def band_design(mode: PayloadMode, tolerance: float = BAND_TOLERANCE) -> tuple[float, ...]:
    """The closed-form band shaper: the fewest ZV factors at Chebyshev nodes of the band whose
    worst residual ratio over the band (grid of 1 % of the band) is below ``tolerance``."""
    low, high = mode.band_edges_hz
    grid = np.linspace(low, high, 101)
    ratios: tuple[float, ...] = (1.0,)
    for factors in range(1, MAX_FACTORS + 1):
        ratios = chebyshev_ratios(mode.band, factors)
        shaper = zv_product([mode.frequency_hz * r for r in ratios], mode.damping_ratio)
        if float(np.max(shaper.ratio(grid, mode.damping_ratio))) <= tolerance:
            break
    return ratios


def _base_duration(duration: float, length: float) -> float:
    """T - L, nudged down until T_base + L <= T in floating point."""
    base = duration - length
    for _ in range(8):
        if base + length <= duration:
            break
        base = float(np.nextafter(base, 0.0))
    return max(base, MIN_BASE_DURATION)


@dataclass(frozen=True)
class ShaperDesign:
    """How a family's shaper is made: a fixed named one, or ZV factors (auto / optimized)."""

    kind: str
    mode: PayloadMode
    factors: int = field(init=False)

    def __post_init__(self) -> None:
        factors = len(band_design(self.mode)) if self.kind in ("auto", "optimized") else 0
        object.__setattr__(self, "factors", factors)

    @property
    def variables(self) -> int:
        """Decision variables of the shaper (only ``optimized`` has any)."""
        return self.factors if self.kind == "optimized" else 0

    @property
    def bounds(self) -> list[tuple[float, float]]:
        b = self.mode.band
        low = max(0.3, 1.0 - b - RATIO_MARGIN)
        return [(low, 1.0 + b + RATIO_MARGIN)] * self.variables

    def seed(self) -> FloatArray:
        return np.array(band_design(self.mode)[: self.variables], dtype=float)

    def shaper(self, x: FloatArray) -> Shaper:
        f, zeta = self.mode.frequency_hz, self.mode.damping_ratio
        if self.kind == "optimized":
            return zv_product([f * float(r) for r in x], zeta)
        if self.kind == "auto":
            return zv_product([f * r for r in band_design(self.mode)], zeta)
        return named_shaper(self.kind, f, zeta)

    @cached_property
    def seed_length(self) -> float:
        return self.shaper(self.seed()).length


@dataclass(frozen=True)
class _UnitTables:
    """DoubleS._segments of n unit profiles (0 -> 1): starts (n, 8), anchors (n, 9),
    states (n, 9, 4) = (position, velocity, acceleration, jerk) at each anchor."""

    starts: FloatArray
    anchors: FloatArray
    states: FloatArray


def _unit_tables(
    u_accel: FloatArray, u_cruise: FloatArray, jerk_share: FloatArray, duration: FloatArray
) -> _UnitTables:
    """The segment tables of DoubleS.fixed_time(0, 1, T, a, (1 - a)(1 - c), s, s), batched
    (the same arithmetic, including families' ulp nudges)."""
    from .families import _cruise_times, _fit_decel_times

    ta = u_accel * duration
    td = _fit_decel_times(duration, ta, (1.0 - u_accel) * (1.0 - u_cruise) * duration)
    tv = _cruise_times(duration, ta, td)
    tj1 = np.minimum(jerk_share * 0.5 * ta, 0.5 * ta)
    tj2 = np.minimum(jerk_share * 0.5 * td, 0.5 * td)
    end = ta + tv + td
    decel_start = ta + tv
    starts = np.stack(
        [np.zeros_like(ta), tj1, ta - tj1, ta, decel_start, decel_start + tj2, end - tj2, end],
        axis=1,
    )
    anchors = np.stack(
        [np.zeros_like(ta), np.zeros_like(ta), tj1, ta, ta, decel_start, end - tj2, end, end],
        axis=1,
    )
    speed = 1.0 / (0.5 * ta + tv + 0.5 * td)
    accel = speed / (ta - tj1)
    decel = speed / (td - tj2)
    with np.errstate(divide="ignore", invalid="ignore"):
        accel_jerk = np.where(tj1 > 0.0, accel / tj1, 0.0)
        decel_jerk = np.where(tj2 > 0.0, decel / tj2, 0.0)
    zero = np.zeros_like(ta)
    accel_end_position = speed * 0.5 * ta
    states = np.stack(
        [
            np.stack([zero, zero, zero, zero], axis=1),
            np.stack([zero, zero, zero, accel_jerk], axis=1),
            np.stack([accel * tj1**2 / 6.0, accel * 0.5 * tj1, accel, zero], axis=1),
            np.stack([accel_end_position, speed, zero, -accel_jerk], axis=1),
            np.stack([accel_end_position, speed, zero, zero], axis=1),
            np.stack([1.0 - speed * 0.5 * td, speed, zero, -decel_jerk], axis=1),
            np.stack([1.0 - decel * tj2**2 / 6.0, decel * 0.5 * tj2, -decel, zero], axis=1),
            np.stack([zero + 1.0, zero, zero, decel_jerk], axis=1),
            np.stack([zero + 1.0, zero, zero, zero], axis=1),
        ],
        axis=1,
    )
    return _UnitTables(starts, anchors, states)


_ROW_LIFT = 2.0**14  # s: above any time a row holds (moves <= 3600 s plus a shaper); a power
# of two, so adding it to a time of a few seconds loses no more than a few ulps of 2^14 s.


def _evaluate_tables(
    table: _UnitTables, times: FloatArray
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """DoubleS._evaluate of each candidate's unit table at times (n, ...)."""
    n = times.shape[0]
    flat = times.reshape(n, -1)
    # searchsorted(starts, t, side="right") per row, and t <= 0 is the rest before the start:
    # one search over all rows, each row's starts lifted by rank (they stay sorted).
    lift = (np.arange(n, dtype=float) * _ROW_LIFT)[:, None]
    concatenated = (table.starts + lift).ravel()
    found = np.searchsorted(concatenated, (flat + lift).ravel(), side="right").reshape(n, -1)
    row = found - 8 * np.arange(n)[:, None]
    row = np.where(flat <= 0.0, 0, np.clip(row, 0, 8))
    flat_row = row + 9 * np.arange(n)[:, None]
    dt = flat - np.take(table.anchors.ravel(), flat_row)
    columns = table.states.reshape(n * 9, 4).T  # (4, n * 9): one gather per state
    p0, v0, a0, jerk = (np.take(column, flat_row) for column in columns)
    position = p0 + dt * (v0 + dt * (0.5 * a0 + dt * jerk / 6.0))
    velocity = v0 + dt * (a0 + 0.5 * dt * jerk)
    acceleration = a0 + dt * jerk
    shape = times.shape
    return (
        position.reshape(shape),
        velocity.reshape(shape),
        acceleration.reshape(shape),
        jerk.reshape(shape),
    )


class SharedShapeTrajectory:
    """Every joint moves by one normalised profile ``unit`` (0 -> 1): q_i(t) = q0_i + D_i
    unit(t). A Trajectory; the unit is evaluated once per call for all joints, and each
    joint's peaks are |D_i| times the unit's (exact: ShapedProfile's closed-form peaks)."""

    def __init__(
        self,
        joint_names: Sequence[str],
        start: ArrayLike,
        goal: ArrayLike,
        unit: ShapedProfile,
    ) -> None:
        self.joint_names: tuple[str, ...] = tuple(joint_names)
        self.start = np.asarray(start, dtype=float).copy()
        self.goal = np.asarray(goal, dtype=float).copy()
        self.distance = self.goal - self.start
        self.unit = unit
        self.duration: float = float(unit.duration)

    @property
    def shaper(self) -> Shaper:
        return self.unit.shaper

    @property
    def peak_velocity(self) -> FloatArray:
        return np.abs(self.distance) * self.unit.peak_velocity

    @property
    def peak_acceleration(self) -> FloatArray:
        return np.abs(self.distance) * self.unit.peak_acceleration

    @property
    def peak_jerk(self) -> FloatArray:
        # An axis that does not move has no jerk, even where the unit profile's is infinite.
        peak = np.zeros_like(self.distance)
        moving = self.distance != 0.0
        peak[moving] = np.abs(self.distance[moving]) * self.unit.peak_jerk
        return peak

    def at_time(self, t: ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray]:
        lam, lam_dot, lam_ddot = self.unit.at_time(t)
        lam = np.asarray(lam)[..., None]
        at_end = np.asarray(t) >= self.duration
        position = np.where(at_end[..., None], self.goal, self.start + self.distance * lam)
        return (
            position,
            self.distance * np.asarray(lam_dot)[..., None],
            self.distance * np.asarray(lam_ddot)[..., None],
        )

    def jerk_at(self, t: ArrayLike) -> FloatArray:
        return self.distance * np.asarray(self.unit.jerk_at(t))[..., None]


@dataclass(frozen=True)
class ShapedJointFamily:
    """Joint moves: one normalised double-S shape for every axis in T - L, convolved with one
    shaper.

    Every axis shares the base shape ``(u_accel, u_cruise, jerk_share)``: the move is a
    straight line in joint space, each axis's peaks are its distance times the same shape
    factors, so every axis sits at the same multiple of its 4D/T^2, and the search has 3 + n
    variables instead of 3 per axis + n (it fits the paper's 7 x 9 evaluation budget).
    """

    joint_names: tuple[str, ...]
    start: FloatArray
    goal: FloatArray
    axis_limits: tuple[AxisLimits, ...]
    max_duration: float
    design: ShaperDesign
    variable_duration: bool = False
    shortest: float = field(init=False)

    def __post_init__(self) -> None:
        base = self._base_family(self.max_duration - self.design.seed_length, check=False)
        shortest = base.shortest + self.design.seed_length
        object.__setattr__(self, "shortest", shortest)
        if shortest > self.max_duration * (1.0 + 1e-9):
            raise InfeasibleError(
                f"max_duration {self.max_duration:.6g} s is too short for the limits and the "
                f"{self.design.seed_length:.3g} s the {self.design.kind} shaper adds: the shortest "
                f"feasible duration of this shaped move is {shortest:.6g} s",
                shortest,
            )

    def _base_family(self, budget: float, check: bool = True) -> JointMoveFamily:
        budget = max(budget, MIN_BASE_DURATION)
        if not check:
            # Only its shortest duration is wanted: give it a budget that never refuses.
            budget = max(budget, 1e6)
        return JointMoveFamily(
            joint_names=self.joint_names,
            start=self.start,
            goal=self.goal,
            axis_limits=self.axis_limits,
            profile="scurve",
            max_duration=budget,
        )

    @property
    def dimension(self) -> int:
        return 3 + self.design.variables + int(self.variable_duration)

    @property
    def bounds(self) -> FloatArray:
        from .families import JERK_SHARE_BOUNDS
        from .families import U_ACCEL_BOUNDS as JOINT_ACCEL
        from .families import U_CRUISE_BOUNDS as JOINT_CRUISE

        rows = [JOINT_ACCEL, JOINT_CRUISE, JERK_SHARE_BOUNDS, *self.design.bounds]
        if self.variable_duration:
            rows.append((0.0, 1.0))
        return np.array(rows, dtype=float)

    @property
    def limits(self) -> Limits:
        return Limits(
            max_velocity=np.array([lim.v_max for lim in self.axis_limits]),
            max_acceleration=np.array([lim.a_max for lim in self.axis_limits]),
            max_jerk=np.array([lim.j_max for lim in self.axis_limits]),
            max_duration=self.max_duration,
        )

    def duration_of(self, x: FloatArray) -> float:
        if not self.variable_duration:
            return self.max_duration
        return duration_from_unit(x[-1], self.shortest, self.max_duration)

    def _split(self, x: FloatArray) -> tuple[FloatArray, FloatArray]:
        return x[:3], x[3 : 3 + self.design.variables]

    def decode(self, x: FloatArray) -> SharedShapeTrajectory:
        x = np.clip(np.asarray(x, dtype=float), self.bounds[:, 0], self.bounds[:, 1])
        axis_x, shaper_x = self._split(x)
        shaper = self.design.shaper(shaper_x)
        base_duration = _base_duration(self.duration_of(x), shaper.length)
        accel_fraction = float(axis_x[0])
        decel_fraction = (1.0 - accel_fraction) * (1.0 - float(axis_x[1]))
        jerk_share = float(axis_x[2])
        unit = DoubleS.fixed_time(
            0.0, 1.0, base_duration, accel_fraction, decel_fraction, jerk_share, jerk_share
        )
        return SharedShapeTrajectory(
            self.joint_names, self.start, self.goal, ShapedProfile(unit, shaper)
        )

    def fitness_function(
        self, objective: str, weights: Weights = DEFAULT_WEIGHTS, evaluator: Evaluator | None = None
    ) -> FitnessFunction:
        """The optimisers' objective. With the payload model (objectives.ModelEvaluator) at a
        fixed duration: the batch path (:meth:`batch_measure`, the whole swarm in array
        operations); otherwise decode each candidate (the object path, the reference)."""
        impulses = 2**self.design.variables if self.design.kind == "optimized" else 0
        if (
            isinstance(evaluator, ModelEvaluator)
            and not self.variable_duration
            and impulses <= MAX_BATCH_IMPULSES
        ):
            return self._batch_fitness(objective, weights, evaluator.model)
        return trajectory_fitness_function(self.decode, self.limits, objective, weights, evaluator)

    def reference_fitness_function(
        self, objective: str, weights: Weights = DEFAULT_WEIGHTS, evaluator: Evaluator | None = None
    ) -> FitnessFunction:
        """The object path of :meth:`fitness_function` (what the batch path is tested against)."""
        return trajectory_fitness_function(self.decode, self.limits, objective, weights, evaluator)

    def _batch_fitness(self, objective: str, weights: Weights, model: Any) -> FitnessFunction:
        limits = self.limits

        def fitness_of(candidates: FloatArray) -> FloatArray:
            X = np.atleast_2d(np.asarray(candidates, dtype=float))
            peaks_v, peaks_a, peaks_j, residual = self.batch_measure(X, model)
            excess = limit_excesses(
                peaks_v, peaks_a, peaks_j, np.full(X.shape[0], self.max_duration), limits
            )
            values = penalized_rows(excess)
            for row in np.flatnonzero(excess <= 0.0):
                measurement = Measurement(
                    peak_acceleration=peaks_a[row],
                    peak_jerk=peaks_j[row],
                    duration=self.max_duration,
                    residual_vibration=float(residual[row]),
                )
                values[row] = objective_value(objective, measurement, limits, weights)
            return values

        return fitness_of

    def _batch_shapers(self, shaper_x: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Impulse times (n, I) and amplitudes (I,) of every candidate's shaper."""
        if self.design.kind != "optimized":
            shaper = self.design.shaper(shaper_x[0])
            times = np.broadcast_to(
                np.asarray(shaper.times), (shaper_x.shape[0], len(shaper.times))
            )
            return np.asarray(times), np.asarray(shaper.amplitudes)
        zeta = self.design.mode.damping_ratio
        root = math.sqrt(1.0 - zeta**2)
        k_factor = math.exp(-zeta * math.pi / root)
        half_periods = 0.5 / (self.design.mode.frequency_hz * shaper_x * root)  # (n, factors)
        factors = shaper_x.shape[1]
        masks = (np.arange(2**factors)[:, None] >> np.arange(factors)[None, :]) & 1  # (I, k)
        times = half_periods @ masks.T.astype(float)  # (n, I)
        amplitudes = (
            np.prod(np.where(masks == 1, k_factor, 1.0), axis=1) / (1 + k_factor) ** factors
        )
        return times, amplitudes

    def batch_measure(
        self, candidates: FloatArray, model: Any
    ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        """(peak |v|, peak |a|, peak |j|) per joint, (n, joints) each, and the worst residual
        over the band (n,) of every candidate, in array operations over the swarm.

        The same arithmetic as decode() + ShapedProfile's peaks + PayloadModel.residual, only
        batched: the unit double-S's segment table per candidate (DoubleS._segments with
        q0 = 0, q1 = 1), every impulse's delayed copy evaluated at once. Fixed duration only.
        """
        X = np.clip(np.atleast_2d(candidates), self.bounds[:, 0], self.bounds[:, 1])
        if X.shape[0] > BATCH_CHUNK:
            # Blocks that stay in cache: one (n x samples x impulses) array for a whole swarm
            # is memory-bound and slower than the object path.
            parts = [
                self.batch_measure(X[i : i + BATCH_CHUNK], model)
                for i in range(0, X.shape[0], BATCH_CHUNK)
            ]
            v, a, j, r = zip(*parts, strict=True)
            return np.concatenate(v), np.concatenate(a), np.concatenate(j), np.concatenate(r)
        n = X.shape[0]
        duration = self.max_duration
        delays, amplitudes = self._batch_shapers(X[:, 3 : 3 + self.design.variables])
        length = delays[:, -1] if self.design.kind != "optimized" else np.max(delays, axis=1)
        base = duration - length
        for _ in range(8):
            over = base + length > duration
            if not over.any():
                break
            base = np.where(over, np.nextafter(base, 0.0), base)
        base = np.maximum(base, MIN_BASE_DURATION)
        table = _unit_tables(X[:, 0], X[:, 1], X[:, 2], base)
        end = base + length  # (n,)

        def unit(times: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
            """Shaped unit p, v, a, j at times (n, m)."""
            p, v, a, j = _evaluate_tables(table, times[:, :, None] - delays[:, None, :])
            done = times >= end[:, None]
            return (
                np.where(done, 1.0, p @ amplitudes),
                np.where(done, 0.0, v @ amplitudes),
                np.where(done, 0.0, a @ amplitudes),
                np.where(done, 0.0, j @ amplitudes),
            )

        # Peaks: a piecewise linear between the shifted breakpoints, j constant on pieces,
        # v extreme at breakpoints or where a crosses zero (ShapedProfile._peaks).
        points = np.sort((table.starts[:, None, :] + delays[:, :, None]).reshape(n, -1), axis=1)
        points = np.concatenate([np.zeros((n, 1)), points], axis=1)
        mids = 0.5 * (points[:, :-1] + points[:, 1:])
        _, v_pts, a_pts, _ = unit(points)
        _, _, _, j_mid = unit(mids)
        left, right = points[:, :-1], points[:, 1:]
        a_left, a_right = a_pts[:, :-1], a_pts[:, 1:]
        crossing = (a_left * a_right) < 0.0
        unit_v = np.max(np.abs(v_pts), axis=1)
        rows, pieces = np.nonzero(crossing)
        if rows.size:
            # Only the few pieces where a crosses zero: v's extremum inside them.
            t_left, t_right = left[rows, pieces], right[rows, pieces]
            al, ar = a_left[rows, pieces], a_right[rows, pieces]
            roots = (t_left + (t_right - t_left) * al / (al - ar))[:, None]
            root_table = _UnitTables(table.starts[rows], table.anchors[rows], table.states[rows])
            root_velocity = _evaluate_tables(root_table, roots - delays[rows][:, None, :])[1]
            v_roots = np.where(roots[:, 0] >= end[rows], 0.0, root_velocity[:, 0, :] @ amplitudes)
            np.maximum.at(unit_v, rows, np.abs(v_roots))
        # a is linear on every piece: its extremes are at the breakpoints.
        unit_a = np.max(np.abs(a_pts), axis=1)
        unit_j = np.max(np.abs(j_mid), axis=1)
        # An empty jerk ramp is an acceleration step: infinite jerk (DoubleS.peak_jerk).
        step = (table.starts[:, 1] == 0.0) | (table.starts[:, 5] == table.starts[:, 4])
        unit_j = np.where(step, math.inf, unit_j)
        distance = np.abs(self.goal - self.start)
        moving = distance != 0.0
        peaks_v = unit_v[:, None] * distance
        peaks_a = unit_a[:, None] * distance
        peaks_j = np.where(moving, unit_j[:, None] * distance, 0.0)
        # The residual: sample the joints on the model's grid, the tool point's state, the
        # end phasors for every band frequency in one product.
        frequencies = model.frequencies(duration)
        rate = model_rate_hz(float(np.max(frequencies)))
        weights = uniform_sample_weights(duration, rate, frequencies, model.mode.damping_ratio)
        times = np.broadcast_to(weights.times, (n, weights.times.size))
        lam, lam_v, lam_a, _ = unit(np.ascontiguousarray(times))
        distance_signed = self.goal - self.start
        positions = self.start + lam[..., None] * distance_signed
        velocities = lam_v[..., None] * distance_signed
        accelerations = lam_a[..., None] * distance_signed
        tool = tool_horizontal_state(positions, velocities, accelerations, model.tool_offset)
        residual = np.max(
            residual_amplitudes(end_phasors(weights, *tool), weights.damped_omega), axis=1
        )
        return peaks_v, peaks_a, peaks_j, residual

    def separable(self, objective: str) -> bool:
        return False

    def _with_shaper(self, axis_x: FloatArray, shaper_x: FloatArray, u_t: float) -> FloatArray:
        x = np.concatenate([axis_x, shaper_x])
        return np.append(x, u_t) if self.variable_duration else x

    def _best_shared(self, per_axis: FloatArray, u_t: float) -> FloatArray | None:
        """Of the axes' own shapes, the one that, given to every axis, keeps every limit with
        the smallest largest peak |a| / a_max (None if none does)."""
        from .objectives import limit_excess, ratio_to_limit

        shaper_x = self.design.seed()
        best, best_value = None, math.inf
        limits = self.limits
        for axis in range(len(self.joint_names)):
            x = self._with_shaper(per_axis[3 * axis : 3 * axis + 3], shaper_x, u_t)
            trajectory = self.decode(x)
            if limit_excess(
                trajectory.peak_velocity,
                trajectory.peak_acceleration,
                trajectory.peak_jerk,
                trajectory.duration,
                limits,
            ):
                continue
            value = float(
                np.max(ratio_to_limit(trajectory.peak_acceleration, limits.max_acceleration))
            )
            if value < best_value:
                best, best_value = x, value
        return best

    def default_x(self) -> FloatArray:
        """The one-third rule in T - L with the seed shaper; where that breaks a limit, the
        best of the axes' always-feasible synchronised shapes."""
        shaper_x = self.design.seed()
        x = self._with_shaper(np.array([1.0 / 3.0, 0.5, 0.5]), shaper_x, 1.0)
        trajectory = self.decode(x)
        from .objectives import trajectory_excess

        if trajectory_excess(trajectory, self.limits) <= 0.0:
            return x
        budget = _base_duration(self.max_duration, self.design.shaper(shaper_x).length)
        fallback = self._best_shared(self._base_family(budget).default_x(), 1.0)
        return x if fallback is None else fallback

    def analytic_x(self, objective: str) -> FloatArray | None:
        """The closed-form design: the seed shaper, and the base shape of least peak |a| in
        T - L (each axis's closed form a*(J) tried on all axes; for 'duration' the fastest)."""
        shaper_x = self.design.seed()
        budget = _base_duration(self.max_duration, self.design.shaper(shaper_x).length)
        base = self._base_family(budget)
        kind = "duration" if objective == "duration" else "peak_accel_normalized"
        per_axis = base.analytic_x(kind)
        if per_axis is None:
            return None
        return self._best_shared(per_axis, 0.0 if objective == "duration" else 1.0)

    def seed_x(self, objective: str) -> FloatArray | None:
        return self.analytic_x(objective)


# -- paths --------------------------------------------------------------------------------------

PATH_PEAK_SAMPLES = 2000  # per segment: the shaped lambda has no scaled-shape table


@dataclass(frozen=True)
class ShapedPathCandidate:
    """A shaped Cartesian move with its sampled joint peaks; a Trajectory (joint space)."""

    trajectory: PathTrajectory | MultiSegmentTrajectory
    peak_velocity: FloatArray
    peak_acceleration: FloatArray
    peak_jerk: FloatArray

    @property
    def joint_names(self) -> tuple[str, ...]:
        return self.trajectory.joint_names

    @property
    def duration(self) -> float:
        return self.trajectory.duration

    def at_time(self, t: ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray]:
        return self.trajectory.at_time(t)

    def jerk_at(self, t: ArrayLike) -> FloatArray:
        return self.trajectory.jerk_at(t)

    def tool_pose_at(self, t: ArrayLike) -> FloatArray:
        return self.trajectory.tool_pose_at(t)


def _sampled_peaks(piece: PathTrajectory, profile: ShapedProfile) -> FloatArray:
    """(3, 4) peak |v|, |a|, |j| of one shaped segment: uniform grid plus both sides of every
    breakpoint of the shaped lambda (the joint jerk jumps there)."""
    duration = piece.duration
    points = np.asarray(profile.breakpoints)
    points = points[(points > 0.0) & (points < duration)]
    eps = 1e-9 * max(duration, 1.0)
    times = np.concatenate(
        [np.linspace(0.0, duration, PATH_PEAK_SAMPLES), points - eps, points + eps]
    )
    times = np.clip(times, 0.0, duration)
    _, velocity, acceleration, jerk = piece.state_at(np.sort(times))
    return np.array(
        [
            np.max(np.abs(velocity), axis=0),
            np.max(np.abs(acceleration), axis=0),
            np.max(np.abs(jerk), axis=0),
        ]
    )


@dataclass(frozen=True)
class ShapedPathFamily:
    """Cartesian moves: each segment's lambda(t) a double-S in its share of T - L, shaped."""

    joint_names: tuple[str, ...]
    segments: tuple[CartesianSegment, ...]
    kinematics: GantryKinematics
    axis_limits: tuple[AxisLimits, ...]
    max_duration: float
    design: ShaperDesign
    variable_duration: bool = False
    path: PathMoveFamily = field(init=False)
    shortest: float = field(init=False)

    def __post_init__(self) -> None:
        path = PathMoveFamily(
            joint_names=self.joint_names,
            segments=self.segments,
            kinematics=self.kinematics,
            axis_limits=self.axis_limits,
            max_duration=1e6,
        )
        object.__setattr__(self, "path", path)
        count = len(path.segments)
        shortest = path.shortest + count * self.design.seed_length
        object.__setattr__(self, "shortest", shortest)
        if shortest > self.max_duration * (1.0 + 1e-9):
            raise InfeasibleError(
                f"max_duration {self.max_duration:.6g} s is too short for the limits and the "
                f"shaper ({self.design.seed_length:.3g} s per segment): the shortest feasible "
                f"duration of this shaped path is {shortest:.6g} s",
                shortest,
            )

    @property
    def dimension(self) -> int:
        return 3 * len(self.path.segments) + self.design.variables + int(self.variable_duration)

    @property
    def bounds(self) -> FloatArray:
        rows = [U_ACCEL_BOUNDS, U_CRUISE_BOUNDS, PATH_JERK_SHARE_BOUNDS] * len(self.path.segments)
        rows += self.design.bounds
        if self.variable_duration:
            rows.append((0.0, 1.0))
        return np.array(rows, dtype=float)

    @property
    def limits(self) -> Limits:
        margin = DURATION_MARGIN
        return Limits(
            max_velocity=np.array([lim.v_max for lim in self.axis_limits]) / margin,
            max_acceleration=np.array([lim.a_max for lim in self.axis_limits]) / margin**2,
            max_jerk=np.array([lim.j_max for lim in self.axis_limits]) / margin**3,
            max_duration=self.max_duration,
        )

    def duration_of(self, x: FloatArray) -> float:
        if not self.variable_duration:
            return self.max_duration
        return duration_from_unit(x[-1], self.shortest, self.max_duration)

    def decode(self, x: FloatArray) -> ShapedPathCandidate:
        x = np.clip(np.asarray(x, dtype=float), self.bounds[:, 0], self.bounds[:, 1])
        count = len(self.path.segments)
        shaper = self.design.shaper(x[3 * count : 3 * count + self.design.variables])
        durations = self.path.segment_durations(self.duration_of(x))
        pieces = []
        peaks = np.zeros((3, len(self.joint_names)))
        for index, (segment, duration) in enumerate(
            zip(self.path.segments, durations, strict=True)
        ):
            u = x[3 * index : 3 * index + 3]
            accel_fraction = float(u[0])
            decel_fraction = (1.0 - accel_fraction) * (1.0 - float(u[1]))
            base = DoubleS.fixed_time(
                0.0,
                1.0,
                _base_duration(float(duration), shaper.length),
                accel_fraction,
                decel_fraction,
                float(u[2]),
                float(u[2]),
            )
            profile = ShapedProfile(base, shaper)
            piece = PathTrajectory(segment, self.kinematics, profile, self.joint_names)
            pieces.append(piece)
            if not segment.is_motionless:
                peaks = np.maximum(peaks, _sampled_peaks(piece, profile))
        trajectory = pieces[0] if len(pieces) == 1 else MultiSegmentTrajectory(pieces)
        return ShapedPathCandidate(trajectory, peaks[0], peaks[1], peaks[2])

    def fitness_function(
        self, objective: str, weights: Weights = DEFAULT_WEIGHTS, evaluator: Evaluator | None = None
    ) -> FitnessFunction:
        return trajectory_fitness_function(self.decode, self.limits, objective, weights, evaluator)

    def separable(self, objective: str) -> bool:
        return False

    def _assemble(self, shapes: Sequence[FloatArray], u_t: float) -> FloatArray:
        x = np.concatenate([*shapes, self.design.seed()])
        return np.append(x, u_t) if self.variable_duration else x

    def default_x(self) -> FloatArray:
        """The one-third-rule lambda on every segment (its fastest shape where that breaks a
        limit), seed shaper."""
        hand = np.array([1.0 / 3.0, 0.5, 0.5])
        x = self._assemble([hand] * len(self.path.segments), 1.0)
        if self.fitness_function("peak_accel_normalized")(x[None])[0] < 1e9:
            return x
        shapes = [np.array(_encode_shape(p.fastest().shape)) for p in self._planners()]
        return self._assemble(shapes, 1.0)

    def _planners(self) -> tuple[SegmentPlanner, ...]:
        planners = tuple(p for p in self.path.planners if isinstance(p, SegmentPlanner))
        assert len(planners) == len(self.path.planners), "shaped paths have no blends"
        return planners

    def analytic_x(self, objective: str) -> FloatArray | None:
        """The seed: a path's base has no closed form, its shaper has."""
        return self.seed_x(objective)

    def seed_x(self, objective: str) -> FloatArray | None:
        """The smoothest lambda shapes of each segment in its share of T - L (the path
        family's pattern search), seed shaper."""
        durations = self.path.segment_durations(self.max_duration)
        length = self.design.seed_length
        try:
            shapes = [
                np.array(_encode_shape(planner.smoothest(_base_duration(float(d), length)).shape))
                for planner, d in zip(self._planners(), durations, strict=True)
            ]
        except InfeasibleError:
            return None
        x = self._assemble(shapes, 1.0)
        return np.clip(x, self.bounds[:, 0], self.bounds[:, 1])


def _encode_shape(shape: Sequence[float]) -> tuple[float, float, float]:
    accel_fraction, decel_fraction, jerk_share = shape[0], shape[1], shape[2]
    return (accel_fraction, 1.0 - decel_fraction / (1.0 - accel_fraction), jerk_share)
