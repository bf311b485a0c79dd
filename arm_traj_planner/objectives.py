"""Objectives: what "better" means for a candidate trajectory, lower is better.

A candidate is judged in two steps:

1. **Limits**, always on the *planned* trajectory (what is commanded to the arm): its analytic
   per-axis peak velocity, acceleration and jerk against the axis limits, and its duration
   against max_duration. A candidate that breaks any of them gets
   ``INFEASIBLE_OFFSET + total excess``, so it never beats one that keeps them all (every
   feasible value is far below the offset), while the excess still guides a search back.
2. **Quality**, from a :class:`Measurement`: the planned peaks for ``fitness: model``, or what
   the arm's sensors reported for ``fitness: sim``. The measurement comes from an
   :data:`Evaluator`, so the sim-measured fitness is one more evaluator behind the same
   optimiser interface, not a second planner.

Objectives (selected by name in YAML or per request):

- ``peak_accel``: the paper's Eq. 27 in its min-max reading: Eq. 27 is printed as
  f = min{|A_X,max|, |A_Y,max|, |A_Z,max|, |A_Q,max|}, a min over the axes, which an optimiser
  could satisfy by keeping one axis smooth; the sensible reading, minimised here, is the
  largest peak |a| over the axes (plus the tie-break below), each in its own unit (m/s^2 or
  rad/s^2; Q's rad/s^2 tends to dominate).
- ``peak_accel_normalized`` (default): the largest peak |a_i| / a_max_i.
- ``peak_jerk``: the "impact" of Table 1, here the largest peak jerk over its limit,
  max_i peak |j_i| / j_max_i (dimensionless). The paper's Table 1 reports instead an average
  impact over the joints in deg/s^3 (2.23e6 before, 4.58e5 after RTPPSO), so its figures are
  not comparable with this objective's values.
- ``duration``: the move's duration in s (Table 2).
- ``residual_vibration``: payload displacement after the move (m): measured (``fitness: sim``)
  or the payload mode's worst residual over its band (``fitness: model``, payload.py).
- ``weighted``: w_a * normalised peak |a| + w_j * normalised peak |j| + w_t * T / max_duration
  + w_v * log10(1 + residual / tolerance) (see :func:`vibration_term`).

Every objective carries a tie-break of relative size ``TIE_BREAK``, in its own scale, so the
reported fitness stays within 0.1 % of the quantity it names whatever its unit:

- the max-over-axes objectives add ``TIE_BREAK`` times the mean over the axes (the same values,
  never larger than the max): without it only the worst axis counts and the others may keep any
  (rougher) profile at no cost; with it every axis is driven to its own smoothest profile;
- ``duration`` and ``residual_vibration`` are multiplied by ``1 + TIE_BREAK * max(a_i / a_max_i)``
  (the ratio is at most 1 for a feasible candidate): among equal values prefer the smoother one.
  An added constant would not do: a residual of a few micrometres is smaller than 1e-3 x 0.1,
  and the tie-break would become the objective (issue 9).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

INFEASIBLE_OFFSET = 1e9
TIE_BREAK = 1e-3
LIMIT_TOLERANCE = 1e-9  # relative: round-off in the analytic peaks is not a violation

OBJECTIVE_NAMES = (
    "peak_accel_normalized",
    "peak_accel",
    "peak_jerk",
    "duration",
    "residual_vibration",
    "weighted",
)


@dataclass(frozen=True)
class Measurement:
    """What one run of a candidate showed. Per-axis arrays are in joint order (X, Y, Z, Q).

    peak_acceleration: m/s^2 (rad/s^2 for Q); peak_jerk: m/s^3 (rad/s^3); duration: s;
    tracking_error: RMS joint error over the run (m, rad mixed; None for the model);
    residual_vibration: largest payload displacement after the move ends (m; None for the
    model, which has no payload).
    """

    peak_acceleration: NDArray[np.float64]
    peak_jerk: NDArray[np.float64]
    duration: float
    tracking_error: float | None = None
    residual_vibration: float | None = None


@dataclass(frozen=True)
class Limits:
    """Per-axis kinematic limits (v, a, j) and the time budget (s) a candidate is checked on."""

    max_velocity: NDArray[np.float64]
    max_acceleration: NDArray[np.float64]
    max_jerk: NDArray[np.float64]
    max_duration: float


@dataclass(frozen=True)
class Weights:
    """Weights of the 'weighted' objective (dimensionless)."""

    acceleration: float = 1.0
    jerk: float = 0.1
    duration: float = 0.0
    vibration: float = 0.0
    vibration_tolerance: float = 1e-8  # m: the residual below which stillness is not traded


def vibration_term(residual: float, tolerance: float) -> float:
    """The residual's term in 'weighted': log10(1 + residual / tolerance). One decade of
    residual above the tolerance costs as much as the weight; below the tolerance it costs
    next to nothing, so the optimiser stops trading acceleration for a stiller payload there
    (a linear term would drive the residual to nanometres at any acceleration)."""
    return math.log10(1.0 + residual / tolerance)


def ratio_to_limit(peaks: NDArray[np.float64], limits: NDArray[np.float64]) -> NDArray[np.float64]:
    """peaks / limits, with an infinite limit (no limit: the trapezoid's jerk) giving 0."""
    with np.errstate(invalid="ignore", divide="ignore"):
        ratios = np.asarray(peaks, dtype=float) / limits
    return np.where(np.isinf(limits), 0.0, ratios)


def limit_excess(
    peak_velocity: NDArray[np.float64],
    peak_acceleration: NDArray[np.float64],
    peak_jerk: NDArray[np.float64],
    duration: float,
    limits: Limits,
) -> float:
    """Total relative excess over the limits (0.0 when the candidate keeps all of them)."""
    ratios = np.concatenate(
        [
            ratio_to_limit(peak_velocity, limits.max_velocity),
            ratio_to_limit(peak_acceleration, limits.max_acceleration),
            ratio_to_limit(peak_jerk, limits.max_jerk),
            [duration / limits.max_duration],
        ]
    )
    if not np.all(np.isfinite(ratios)):
        return math.inf
    excess = np.maximum(ratios - (1.0 + LIMIT_TOLERANCE), 0.0)
    return float(np.sum(excess))


def trajectory_excess(trajectory: Any, limits: Limits) -> float:
    """limit_excess of anything with peak_velocity / peak_acceleration / peak_jerk / duration,
    plus its ``extra_limit_excess`` if it has one (a blended path's lateral acceleration)."""
    return limit_excess(
        trajectory.peak_velocity,
        trajectory.peak_acceleration,
        trajectory.peak_jerk,
        trajectory.duration,
        limits,
    ) + float(getattr(trajectory, "extra_limit_excess", 0.0))


def _max_with_tie_break(values: NDArray[np.float64]) -> float:
    return float(np.max(values) + TIE_BREAK * np.mean(values))


def _scaled_tie_break(primary: Any, acceleration_ratio_max: Any) -> Any:
    """primary (any unit) x (1 + TIE_BREAK x the largest a_i / a_max_i): a tie-break relative
    to the primary's own scale (scalars or arrays alike)."""
    return primary * (1.0 + TIE_BREAK * acceleration_ratio_max)


def objective_value(
    name: str, measurement: Measurement, limits: Limits, weights: Weights = Weights()
) -> float:
    """The named objective of a measurement (lower is better). Raises ValueError for an
    unknown name, or for 'residual_vibration' on a measurement that has none."""
    acceleration_ratio = ratio_to_limit(measurement.peak_acceleration, limits.max_acceleration)
    jerk_ratio = ratio_to_limit(measurement.peak_jerk, limits.max_jerk)
    if name == "peak_accel":
        return _max_with_tie_break(measurement.peak_acceleration)
    if name == "peak_accel_normalized":
        return _max_with_tie_break(acceleration_ratio)
    if name == "peak_jerk":
        return _max_with_tie_break(jerk_ratio)
    if name == "duration":
        # Among equally fast candidates prefer the smoother one.
        return float(_scaled_tie_break(measurement.duration, float(np.max(acceleration_ratio))))
    if name == "residual_vibration":
        if measurement.residual_vibration is None:
            raise ValueError("objective 'residual_vibration' needs fitness 'sim' (a payload)")
        return float(
            _scaled_tie_break(measurement.residual_vibration, float(np.max(acceleration_ratio)))
        )
    if name == "weighted":
        value = (
            weights.acceleration * float(np.max(acceleration_ratio))
            + weights.jerk * float(np.max(jerk_ratio))
            + weights.duration * measurement.duration / limits.max_duration
        )
        if weights.vibration > 0.0:
            if measurement.residual_vibration is None:
                raise ValueError("'weighted' with weight_vibration > 0 needs a payload model")
            value += weights.vibration * vibration_term(
                measurement.residual_vibration, weights.vibration_tolerance
            )
        return value
    raise ValueError(f"unknown objective '{name}'; expected one of {', '.join(OBJECTIVE_NAMES)}")


def penalized(excess: float) -> float:
    """Fitness of a limit-breaking candidate: worse than any feasible one, graded by excess."""
    return INFEASIBLE_OFFSET + min(excess, 1e6)


# -- batch forms ---------------------------------------------------------------------------
# The same arithmetic as limit_excess / objective_value / penalized, one row per candidate, so
# the optimisers' thousands of candidates are judged without a Python loop. Each function
# gives, row by row, the same value as its scalar counterpart (test_paper_objectives.py).

BATCH_OBJECTIVES = ("peak_accel_normalized", "peak_accel", "peak_jerk", "duration", "weighted")
"""Objectives that :func:`objective_values` computes from planned peaks (not residual_vibration,
which needs a simulated payload)."""


def limit_excesses(
    peak_velocity: NDArray[np.float64],
    peak_acceleration: NDArray[np.float64],
    peak_jerk: NDArray[np.float64],
    duration: NDArray[np.float64],
    limits: Limits,
) -> NDArray[np.float64]:
    """:func:`limit_excess` of n candidates at once.

    peak_*: (n, n_joints) in joint units (m/s, m/s^2, m/s^3; rad for Q); duration: (n,) s.
    Returns (n,) total relative excess, 0.0 where a candidate keeps every limit, inf where a
    ratio is not finite (e.g. an acceleration step under a finite jerk limit).
    """
    ratios = np.concatenate(
        [
            ratio_to_limit(peak_velocity, limits.max_velocity),
            ratio_to_limit(peak_acceleration, limits.max_acceleration),
            ratio_to_limit(peak_jerk, limits.max_jerk),
            (np.asarray(duration, dtype=float) / limits.max_duration)[:, None],
        ],
        axis=1,
    )
    excess = np.sum(np.maximum(ratios - (1.0 + LIMIT_TOLERANCE), 0.0), axis=1)
    return np.where(np.all(np.isfinite(ratios), axis=1), excess, math.inf)


def _max_with_tie_break_rows(values: NDArray[np.float64]) -> NDArray[np.float64]:
    return np.max(values, axis=1) + TIE_BREAK * np.mean(values, axis=1)


def objective_values(
    name: str,
    peak_acceleration: NDArray[np.float64],
    peak_jerk: NDArray[np.float64],
    duration: NDArray[np.float64],
    limits: Limits,
    weights: Weights = Weights(),
) -> NDArray[np.float64]:
    """:func:`objective_value` of n model measurements at once (lower is better).

    peak_acceleration, peak_jerk: (n, n_joints) joint units; duration: (n,) s. Raises
    ValueError for a name not in :data:`BATCH_OBJECTIVES`.
    """
    acceleration_ratio = ratio_to_limit(peak_acceleration, limits.max_acceleration)
    jerk_ratio = ratio_to_limit(peak_jerk, limits.max_jerk)
    duration = np.asarray(duration, dtype=float)
    if name == "peak_accel":
        return _max_with_tie_break_rows(np.asarray(peak_acceleration, dtype=float))
    if name == "peak_accel_normalized":
        return _max_with_tie_break_rows(acceleration_ratio)
    if name == "peak_jerk":
        return _max_with_tie_break_rows(jerk_ratio)
    if name == "duration":
        return _scaled_tie_break(duration, np.max(acceleration_ratio, axis=1))
    if name == "weighted":
        return (
            weights.acceleration * np.max(acceleration_ratio, axis=1)
            + weights.jerk * np.max(jerk_ratio, axis=1)
            + weights.duration * duration / limits.max_duration
        )
    raise ValueError(
        f"objective '{name}' has no batch form; expected one of {', '.join(BATCH_OBJECTIVES)}"
    )


def combine_axis_terms(terms: NDArray[np.float64]) -> float:
    """The max-over-axes objective of one candidate from its per-axis terms (n_axes,), each
    either an axis's own value or ``penalized(its excess)``: the same value objective_value
    and penalized give the whole candidate (a candidate is infeasible when any axis is, and
    its excess is the sum of the axes')."""
    terms = np.asarray(terms, dtype=float)
    infeasible = terms >= INFEASIBLE_OFFSET
    if np.any(infeasible):
        return penalized(float(np.sum(terms[infeasible] - INFEASIBLE_OFFSET)))
    return float(np.max(terms) + TIE_BREAK * np.mean(terms))


def penalized_rows(excess: NDArray[np.float64]) -> NDArray[np.float64]:
    """:func:`penalized` of each excess in an (n,) array."""
    return INFEASIBLE_OFFSET + np.minimum(excess, 1e6)


Evaluator = Callable[[Sequence[Any]], Sequence[Measurement]]
"""Runs a batch of candidate trajectories and returns one Measurement each, in order.

The model evaluator reads the planned trajectories' analytic peaks; the sim evaluator
(planner node) runs each on a simulated arm and measures. Raising an exception aborts the plan
(the node maps its own SimulatorUnavailable to the service's error code)."""


def unmeasured(joints: int) -> Measurement:
    """The Measurement of a candidate an evaluator skipped (a cancel stopped its batch):
    infinite everywhere, so every objective judges it +inf (or NaN, which the optimisers treat
    as +inf) and it never becomes the best."""
    infinite = np.full(joints, math.inf)
    return Measurement(infinite, infinite.copy(), math.inf, math.inf, math.inf)


def is_unmeasured(measurement: Measurement) -> bool:
    """True for what :func:`unmeasured` returns."""
    return math.isinf(measurement.duration)


FitnessFunction = Callable[[NDArray[np.float64]], NDArray[np.float64]]
"""The optimisers' objective: (n, d) candidates in, (n,) fitness out (lower is better)."""


@dataclass(frozen=True)
class ModelEvaluator:
    """``fitness: model`` with a payload model: the planned peaks plus ``model.residual(t)``
    (payload.PayloadModel: the worst residual over the band, m). A family with a batch path
    for the residual (shaped_family.ShapedJointFamily) reads ``model`` itself."""

    model: Any

    def __call__(self, trajectories: Sequence[Any]) -> list[Measurement]:
        return [
            Measurement(
                peak_acceleration=np.asarray(t.peak_acceleration, dtype=float),
                peak_jerk=np.asarray(t.peak_jerk, dtype=float),
                duration=float(t.duration),
                residual_vibration=float(self.model.residual(t)),
            )
            for t in trajectories
        ]


def model_evaluator(model: Any) -> ModelEvaluator:
    """The Evaluator of ``fitness: model`` with the payload model ``model``."""
    return ModelEvaluator(model)


def model_measurement(trajectory: Any) -> Measurement:
    """``fitness: model``: the planned trajectory's own peaks (its peak_* attributes)."""
    return Measurement(
        peak_acceleration=np.asarray(trajectory.peak_acceleration, dtype=float),
        peak_jerk=np.asarray(trajectory.peak_jerk, dtype=float),
        duration=float(trajectory.duration),
    )


def trajectory_fitness_function(
    decode: Callable[[NDArray[np.float64]], Any],
    limits: Limits,
    objective: str,
    weights: Weights = Weights(),
    evaluator: Evaluator | None = None,
) -> FitnessFunction:
    """The object path: decode every candidate into a trajectory with peak_* attributes,
    penalise the limit-breaking ones and measure the others (with ``evaluator``, or from
    their own peaks). Any family with a decode() can use it; joint moves also have a faster
    batch path (families.JointMoveFamily.fitness_function) that gives the same values."""

    def fitness_of(candidates: NDArray[np.float64]) -> NDArray[np.float64]:
        trajectories = [decode(x) for x in np.atleast_2d(candidates)]
        values = np.empty(len(trajectories))
        feasible: list[int] = []
        for index, trajectory in enumerate(trajectories):
            excess = trajectory_excess(trajectory, limits)
            if excess > 0.0:
                values[index] = penalized(excess)
            else:
                feasible.append(index)
        if feasible:
            chosen = [trajectories[index] for index in feasible]
            measurements = (
                evaluator(chosen) if evaluator else [model_measurement(t) for t in chosen]
            )
            for index, measurement in zip(feasible, measurements, strict=True):
                values[index] = objective_value(objective, measurement, limits, weights)
        return values

    return fitness_of
