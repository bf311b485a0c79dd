"""The decision space of a Cartesian move: the shape of each segment's path-parameter profile.

A Cartesian move is one or more segments (line or arc, Q turning along the same lambda),
each timed by a double-S ``lambda(t)`` from 0 to 1. The total duration is split among the
segments in proportion to their shortest feasible durations (every segment gets the same
slack), and an optimiser tunes each segment's lambda shape with the same always-feasible
encoding as joint moves (families.py): ``(u_accel, u_cruise, jerk_share)`` per segment.

Unlike a joint move, a path has no closed-form peaks: joint velocity, acceleration and jerk
come from the chain rule through the path's curvature and the tool offset, and are measured
on a dense grid (cartesian.SegmentPlanner). There is no closed-form optimum either, so
``analytic_x`` is None; the deterministic pattern search of SegmentPlanner.smoothest gives
``seed_x``, a good starting point for the swarm.
"""

from __future__ import annotations

import math
import threading
from collections import OrderedDict
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .blending import (
    DESIGN_BOUNDS,
    BlendDesign,
    BlendedPath,
    BlendPlanner,
    LinearLambda,
)
from .cartesian import (
    DURATION_MARGIN,
    CartesianSegment,
    MultiSegmentTrajectory,
    PathTrajectory,
    SegmentPlanner,
)
from .families import (
    BASELINE_ACCEL_FRACTION,
    BASELINE_CRUISE_SHARE,
    BASELINE_JERK_SHARE,
    DEFAULT_WEIGHTS,
    duration_from_unit,
    planned_shortest,
    too_short_message,
)
from .kinematics import GantryKinematics
from .objectives import Evaluator, FitnessFunction, Limits, Weights, trajectory_fitness_function
from .profiles import AxisLimits, DoubleS, InfeasibleError

FloatArray = NDArray[np.float64]

U_ACCEL_BOUNDS = (0.01, 0.99)
U_CRUISE_BOUNDS = (0.0, 0.98)
# A path's lambda profile must be jerk-limited: a zero jerk share is an acceleration step,
# i.e. infinite joint jerk, which the sampled peaks would not see.
PATH_JERK_SHARE_BOUNDS = (0.02, 1.0)
PER_SEGMENT = 3
#: A blended path's block: its BlendDesign (cruise, corner, accel, jerk scales; step).
PER_BLENDED = 5


@dataclass(frozen=True)
class PathCandidate:
    """A timed Cartesian move with its joint peaks; a Trajectory (joint space).

    peak_velocity / peak_acceleration / peak_jerk: per joint, measured on the segments'
    dense grids (m/s, m/s^2, m/s^3; rad/s... for Q)."""

    trajectory: PathTrajectory | MultiSegmentTrajectory
    peak_velocity: FloatArray
    peak_acceleration: FloatArray
    peak_jerk: FloatArray
    peak_lateral_acceleration: float = 0.0
    """Largest lateral acceleration of the tool in blended corners (m/s^2; 0 without)."""
    extra_limit_excess: float = 0.0
    """Relative excess over max_lateral_acceleration (objectives.trajectory_excess adds it)."""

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

    def state_at(self, t: ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        """Joint (position, velocity, acceleration, jerk) at times ``t`` in one evaluation."""
        return self.trajectory.state_at(t)

    def tool_pose_at(self, t: ArrayLike) -> FloatArray:
        return self.trajectory.tool_pose_at(t)


#: Blend planners of recent paths, so that plans of the same geometry (the shortest duration,
#: then a plan at it; a re-plan) share their design searches and peaks.
_BLEND_PLANNERS: OrderedDict[tuple[Any, ...], BlendPlanner] = OrderedDict()
_BLEND_PLANNERS_KEPT = 16
_BLEND_PLANNERS_LOCK = threading.Lock()


def _blend_planner(path: BlendedPath, kinematics: GantryKinematics) -> BlendPlanner:
    key = (path.key, kinematics.tool_offset)
    with _BLEND_PLANNERS_LOCK:
        planner = _BLEND_PLANNERS.get(key)
        if planner is not None:
            _BLEND_PLANNERS.move_to_end(key)
            return planner
    planner = BlendPlanner(path, kinematics, DURATION_MARGIN)
    with _BLEND_PLANNERS_LOCK:
        _BLEND_PLANNERS[key] = planner
        while len(_BLEND_PLANNERS) > _BLEND_PLANNERS_KEPT:
            _BLEND_PLANNERS.popitem(last=False)
    return planner


def _shape(u: FloatArray) -> tuple[float, float, float, float]:
    accel_fraction = float(u[0])
    decel_fraction = (1.0 - accel_fraction) * (1.0 - float(u[1]))
    jerk_share = float(u[2])
    return (accel_fraction, decel_fraction, jerk_share, jerk_share)


def _encode(shape: Sequence[float]) -> FloatArray:
    accel_fraction, decel_fraction, jerk_share = shape[0], shape[1], shape[2]
    u_cruise = 1.0 - decel_fraction / (1.0 - accel_fraction)
    return np.array([accel_fraction, u_cruise, jerk_share], dtype=float)


@dataclass(frozen=True)
class PathMoveFamily:
    """All timings of a chain of Cartesian segments within ``max_duration`` (s).

    Raises InfeasibleError (with the shortest duration, margin included) at construction
    when the chain cannot be done in max_duration within the limits.
    """

    joint_names: tuple[str, ...]
    segments: tuple[CartesianSegment | BlendedPath, ...]
    kinematics: GantryKinematics
    axis_limits: tuple[AxisLimits, ...]
    max_duration: float
    variable_duration: bool = False
    max_lateral_acceleration: float = float("inf")
    planners: tuple[SegmentPlanner | BlendPlanner, ...] = field(init=False)
    shortest: float = field(init=False)
    _shares: FloatArray = field(init=False)
    _offsets: NDArray[np.int_] = field(init=False)

    def __post_init__(self) -> None:
        moving = tuple(s for s in self.segments if not s.is_motionless)
        object.__setattr__(self, "segments", moving or self.segments[:1])
        planners = tuple(
            _blend_planner(segment, self.kinematics)
            if isinstance(segment, BlendedPath)
            else SegmentPlanner(segment, self.kinematics, self.axis_limits)
            for segment in self.segments
        )
        sizes = [PER_BLENDED if isinstance(p, BlendPlanner) else PER_SEGMENT for p in planners]
        object.__setattr__(self, "_offsets", np.concatenate([[0], np.cumsum(sizes)]).astype(int))

        # A blended path's default design is close to its fastest (0.3 % on the portal
        # move): the design search runs only when it is needed, to plan the shortest move or
        # to tell whether a too-short budget is feasible at all.
        def shortest_of(planner: SegmentPlanner | BlendPlanner, search: bool) -> float:
            if isinstance(planner, BlendPlanner) and not search:
                return planner.default_shortest_duration()
            return planner.shortest_duration()

        search = self.variable_duration
        shortest_each = np.array([shortest_of(planner, search) for planner in planners])
        total = float(shortest_each.sum())
        if total > self.max_duration * (1.0 + 1e-9) and not search:
            shortest_each = np.array([shortest_of(planner, True) for planner in planners])
            total = float(shortest_each.sum())
        shortest = planned_shortest(total)  # at least MIN_DURATION, as joint moves
        object.__setattr__(self, "planners", planners)
        object.__setattr__(self, "shortest", shortest)
        shares = shortest_each / total if total > 0 else np.full(len(planners), 1 / len(planners))
        object.__setattr__(self, "_shares", shares)
        if shortest > self.max_duration * (1.0 + 1e-9):
            raise InfeasibleError(too_short_message(self.max_duration, shortest, "path"), shortest)

    @property
    def dimension(self) -> int:
        return int(self._offsets[-1]) + int(self.variable_duration)

    def _block(self, x: FloatArray, index: int) -> FloatArray:
        return x[self._offsets[index] : self._offsets[index + 1]]

    @property
    def bounds(self) -> FloatArray:
        rows: list[tuple[float, float]] = []
        for planner in self.planners:
            if isinstance(planner, BlendPlanner):
                rows.extend(tuple(row) for row in DESIGN_BOUNDS)
            else:
                rows.extend([U_ACCEL_BOUNDS, U_CRUISE_BOUNDS, PATH_JERK_SHARE_BOUNDS])
        if self.variable_duration:
            rows.append((0.0, 1.0))
        return np.array(rows, dtype=float)

    @property
    def limits(self) -> Limits:
        """Limits tightened by the sampling margin: a shape whose sampled peaks meet these
        meets the true limits at 1 kHz (see cartesian.DURATION_MARGIN)."""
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

    def segment_durations(self, duration: float) -> FloatArray:
        """Each segment's share of ``duration`` (s); their sum never exceeds it (the last
        share is lowered by ulps where the rounded products add up to more)."""
        durations = duration * self._shares
        # Lower the last share by ulps of the total (not of itself: a short last segment's
        # ulp can be far below the total's rounding step, fuzz: seed 6 case 361 --blended).
        step = math.ulp(duration)
        for _ in range(16):
            if float(np.sum(durations)) <= duration:
                break
            durations[-1] = max(durations[-1] - step, 0.0)
        return durations

    def decode(self, x: FloatArray) -> PathCandidate:
        x = np.clip(np.asarray(x, dtype=float), self.bounds[:, 0], self.bounds[:, 1])
        durations = self.segment_durations(self.duration_of(x))
        pieces = []
        peaks = np.zeros((3, len(self.joint_names)))
        lateral = 0.0
        for index, (segment, planner, duration) in enumerate(
            zip(self.segments, self.planners, durations, strict=True)
        ):
            if isinstance(planner, BlendPlanner):
                design_peaks = planner.peaks(BlendDesign.from_array(self._block(x, index)))
                pieces.append(
                    PathTrajectory(
                        design_peaks.path,
                        self.kinematics,
                        LinearLambda(float(duration)),
                        self.joint_names,
                    )
                )
                v, a, j, lat = design_peaks.at_duration(float(duration))
                peaks = np.maximum(peaks, np.array([v, a, j]))
                lateral = max(lateral, lat)
                continue
            shape = _shape(self._block(x, index))
            profile = DoubleS.fixed_time(0.0, 1.0, float(duration), *shape)
            pieces.append(PathTrajectory(segment, self.kinematics, profile, self.joint_names))
            if segment.is_motionless or duration <= 0.0:
                continue
            measured = planner.peaks(shape)
            scaled = np.array(
                [
                    measured.velocity / duration,
                    measured.acceleration / duration**2,
                    measured.jerk / duration**3,
                ]
            )
            peaks = np.maximum(peaks, scaled)
        trajectory = pieces[0] if len(pieces) == 1 else MultiSegmentTrajectory(pieces)
        excess = 0.0
        if lateral > 0.0:
            # The same margin as the axis limits (acceleration: margin squared).
            ratio = lateral * DURATION_MARGIN**2 / self.max_lateral_acceleration
            excess = max(0.0, ratio - (1.0 + 1e-9))
        return PathCandidate(trajectory, peaks[0], peaks[1], peaks[2], lateral, excess)

    def fitness_function(
        self, objective: str, weights: Weights = DEFAULT_WEIGHTS, evaluator: Evaluator | None = None
    ) -> FitnessFunction:
        """The optimisers' objective over this family (object path: paths have no batch
        closed form for their peaks)."""
        return trajectory_fitness_function(self.decode, self.limits, objective, weights, evaluator)

    def _x_from_shapes(self, shapes: Sequence[Any], u_duration: float) -> FloatArray:
        """Shapes (lam shapes, or BlendDesigns for blended paths) -> decision vector."""
        x = np.concatenate(
            [
                shape.as_array() if isinstance(shape, BlendDesign) else _encode(shape)
                for shape in shapes
            ]
        )
        x = np.clip(x, self.bounds[: len(x), 0], self.bounds[: len(x), 1])
        return np.append(x, u_duration) if self.variable_duration else x

    def default_x(self) -> FloatArray:
        """The baseline: the one-third-rule lambda profile on every segment at max_duration,
        or, for a segment where that breaks a limit, its fastest shape (always feasible)."""
        hand_tuned = np.array([BASELINE_ACCEL_FRACTION, BASELINE_CRUISE_SHARE, BASELINE_JERK_SHARE])
        durations = self.segment_durations(self.max_duration)
        shapes: list[Any] = []
        for planner, duration in zip(self.planners, durations, strict=True):
            if isinstance(planner, BlendPlanner):
                design = BlendDesign()
                if not planner.fits(planner.peaks(design), float(duration)):
                    design = planner.fastest().path.design
                shapes.append(design)
                continue
            shape = _shape(hand_tuned)
            if not planner.segment.is_motionless:
                peaks = planner.peaks(shape)
                if peaks.shortest_duration * DURATION_MARGIN > duration * (1 + 1e-12):
                    shape = planner.fastest().shape
            shapes.append(shape)
        return self._x_from_shapes(shapes, 1.0)

    def analytic_x(self, objective: str) -> FloatArray | None:
        """None: a path's joint peaks have no closed form (see seed_x)."""
        return None

    def seed_x(self, objective: str) -> FloatArray | None:
        """The pattern-search optimum of SegmentPlanner for acceleration objectives, the
        fastest shapes for 'duration'; None for the others."""
        if objective == "duration":
            shapes = [
                planner.fastest().path.design
                if isinstance(planner, BlendPlanner)
                else planner.fastest().shape
                for planner in self.planners
            ]
            return self._x_from_shapes(shapes, 0.0)
        if objective not in ("peak_accel_normalized", "peak_accel"):
            return None
        durations = self.segment_durations(self.max_duration)
        try:
            smoothest = [
                planner.smoothest(float(duration)).path.design
                if isinstance(planner, BlendPlanner)
                else planner.smoothest(float(duration)).shape
                for planner, duration in zip(self.planners, durations, strict=True)
            ]
        except InfeasibleError:
            return None
        return self._x_from_shapes(smoothest, 1.0)
