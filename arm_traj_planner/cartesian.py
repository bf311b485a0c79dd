"""Path-parameter trajectories: a Cartesian path timed by a 1-D profile of ``lam`` in [0, 1].

A :class:`CartesianSegment` is a tool-point path (``paths.py``) plus a Q turn that is linear in
the same ``lam``. A :class:`PathTrajectory` times it with a rest-to-rest profile ``lam(t)``
(``DoubleS`` or ``Cycloidal`` from 0 to 1) and reports JOINT positions, velocities,
accelerations and jerks, exactly, by the chain rule (Faa di Bruno)::

    q'  = g1 lam_dot
    q'' = g2 lam_dot^2 + g1 lam_ddot
    q'''= g3 lam_dot^3 + 3 g2 lam_dot lam_ddot + g1 lam_dddot

where ``g1, g2, g3`` are the analytic derivatives of the joints w.r.t. ``lam`` (path curvature
terms of the arc and the tool-offset coupling of the Q turn included).

Timing (:func:`plan_segment_lambda`). For a fixed normalised shape of the ``lam`` profile,
stretching it to duration ``T`` scales every joint's velocity, acceleration and jerk by
``1/T``, ``1/T^2`` and ``1/T^3``. One evaluation of the shape at ``T_ref = 1 s`` therefore gives
its shortest feasible duration::

    T_min(shape) = max over joints of max(v1 / v_max, sqrt(a1 / a_max), cbrt(j1 / j_max))

with ``v1, a1, j1`` the peak magnitudes at ``T_ref``, found on a dense time grid refined around
each maximum. The planner searches symmetric shapes (equal accel/decel fractions and jerk
shares): the minimum of ``T_min`` is the shortest feasible duration, and at a requested duration
it picks the feasible shape with the smallest largest normalised peak acceleration.

Units: m, rad, s throughout.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

from arm_traj_planner.kinematics import (
    JOINT_NAMES,
    NUM_JOINTS,
    GantryKinematics,
    JointLimits,
    LimitViolation,
)
from arm_traj_planner.paths import Path, PathError
from arm_traj_planner.profiles import AxisLimits, DoubleS, InfeasibleError

__all__ = [
    "DURATION_MARGIN",
    "CartesianSegment",
    "LambdaProfile",
    "MultiSegmentTrajectory",
    "PathTrajectory",
    "SegmentPlanner",
    "Shape",
    "ShapePeaks",
    "check_segment_position_limits",
    "plan_path",
    "plan_segment_lambda",
    "shortest_segment_duration",
]

FloatArray = NDArray[np.float64]

#: Planned durations are the sampled shortest duration times this factor. The peaks are
#: sampled on a uniform grid plus both sides of every profile breakpoint (where the jerk
#: jumps) and refined 32x around every maximum. Measured on 200 random lines/arcs: with no
#: margin the 1 kHz samples exceed a limit by at most 3e-7 relative (the lam-table
#: interpolation error); without breakpoints and refinement by up to 1.7e-3. 0.5 % on the
#: duration (0.5 % on velocity, 1 % on acceleration, 1.5 % on jerk) is far beyond both.
DURATION_MARGIN = 1.005

#: Relative slack when comparing a requested duration with the shortest one, so that a
#: duration split ``T * T_i / sum(T_i)`` that rounds one ulp below ``T_i`` is still accepted.
DURATION_COMPARE_RTOL = 1e-12

#: Time samples of the reference (T = 1 s) profile when measuring a shape's peaks.
REFERENCE_SAMPLES = 257
_UNIFORM_GRID = np.linspace(0.0, 1.0, REFERENCE_SAMPLES)
_UNIFORM_GRID.setflags(write=False)
#: Extra samples spread across the two grid intervals around each sampled maximum.
REFINE_SAMPLES = 32
#: Joint lam-derivatives g1..g3 are tabulated at this many uniform lam values per segment and
#: interpolated linearly while measuring shapes (the trajectory itself is exact). The
#: interpolation error is ~ w^2 / (8 * 4096^2) relative for a path turning at w rad per unit
#: lam: 3e-7 for a full circle, 1e-5 for w = 50 rad.
LAMBDA_TABLE_SIZE = 4097
#: The one-sided limit at a breakpoint is sampled this far (s, at T_ref = 1 s) before it.
_BREAKPOINT_OFFSET = 1e-10

#: Search box for the symmetric shape: accel (= decel) fraction ``Ta / T`` and jerk share
#: ``Tj / (Ta / 2)`` (DoubleS.fixed_time's parameters). Lower bounds keep the peaks finite.
FRACTION_BOUNDS = (0.02, 0.5)
JERK_SHARE_BOUNDS = (0.04, 1.0)
#: Coarse grid searched besides the closed-form seed, as a guard against a poor seed.
_FRACTION_GRID = (0.15, 0.3, 0.5)
_JERK_SHARE_GRID = (0.3, 0.6, 1.0)
#: Compass search: first steps (fraction, share), and it stops when the fraction step is
#: below the tolerance or after the evaluation budget.
_SEARCH_FIRST_STEPS = (0.04, 0.08)
#: The fastest shape is searched finer (it sets the reported shortest duration) than the
#: smoothest one (a 0.4 % change in the fraction moves the peak acceleration by ~1 %).
_FASTEST_TOLERANCE = 1e-3
_SMOOTHEST_TOLERANCE = 4e-3
_SEARCH_MAX_EVALUATIONS = 48
#: While searching on unrefined peaks, shapes must fit with this much more margin, so that the
#: refined check of the winner (which sits on the constraint boundary) passes.
_SEARCH_EXTRA_MARGIN = 1e-3

#: Uniform lam samples per segment for position-limit checks. Between samples an arc of radius
#: r turning theta can bulge by at most r (1 - cos(theta / 2 / 2000)) < 1e-7 r.
POSITION_CHECK_SAMPLES = 2001

#: Segments are chained when one ends within this distance (m, rad) of where the next starts.
CONTINUITY_TOLERANCE = 1e-9

Shape = tuple[float, float, float, float]
"""``(accel_fraction, decel_fraction, accel_jerk_share, decel_jerk_share)`` of ``DoubleS``."""


class LambdaProfile(Protocol):
    """What :class:`PathTrajectory` needs of a 1-D profile of ``lam`` from 0 to 1."""

    @property
    def duration(self) -> float:
        """Duration in s."""
        ...

    def at_time(self, t: ArrayLike) -> tuple[ArrayLike, ArrayLike, ArrayLike]:
        """``(lam, lam_dot, lam_ddot)`` at times ``t`` (s)."""
        ...

    def jerk_at(self, t: ArrayLike) -> ArrayLike:
        """``lam_dddot`` at times ``t`` (s)."""
        ...


class TimedPath(Protocol):
    """What PathTrajectory needs of a path: joints and their lam-derivatives (a
    CartesianSegment, or a blending.BlendedPath)."""

    def joint_lambda_derivatives(
        self, kinematics: GantryKinematics, lam: ArrayLike
    ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]: ...


class PlannedPath(TimedPath, Protocol):
    """What SegmentPlanner needs of a path: a TimedPath that can tell it does not move."""

    @property
    def is_motionless(self) -> bool: ...


@dataclass(frozen=True)
class CartesianSegment:
    """A tool-point path with Q turning linearly in ``lam`` from ``q_start`` to ``q_end`` (rad)."""

    path: Path
    q_start: float = 0.0
    q_end: float = 0.0

    def __post_init__(self) -> None:
        if not (math.isfinite(self.q_start) and math.isfinite(self.q_end)):
            raise PathError(f"q_start and q_end must be finite, got {self.q_start}, {self.q_end}")

    @property
    def start_pose(self) -> FloatArray:
        """Tool pose ``[x, y, z, q]`` at ``lam = 0``."""
        return np.append(self.path.start_point, self.q_start)

    @property
    def end_pose(self) -> FloatArray:
        """Tool pose ``[x, y, z, q]`` at ``lam = 1``."""
        return np.append(self.path.end_point, self.q_end)

    @property
    def is_motionless(self) -> bool:
        """True when neither the tool point nor Q moves."""
        return self.path.length == 0.0 and self.q_start == self.q_end

    def pose(self, lam: ArrayLike) -> FloatArray:
        """Tool pose (N, 4) or (4,) at ``lam``."""
        lam_array = np.asarray(lam, dtype=np.float64)
        q = self.q_start + lam_array * (self.q_end - self.q_start)
        return np.concatenate([self.path.point(lam_array), q[..., None]], axis=-1)

    def joint_lambda_derivatives(
        self, kinematics: GantryKinematics, lam: ArrayLike
    ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        """Joints ``g`` and ``g1, g2, g3`` = d^k g / dlam^k at ``lam``; each (N, 4) or (4,)."""
        lam_array = np.asarray(lam, dtype=np.float64)
        p, dp, ddp, dddp = self.path.derivatives(lam_array)
        q_turn = self.q_end - self.q_start
        q = self.q_start + lam_array * q_turn
        shape = lam_array.shape
        pose = np.concatenate([p, q[..., None]], axis=-1)
        d1 = np.concatenate([dp, np.full((*shape, 1), q_turn)], axis=-1)
        d2 = np.concatenate([ddp, np.zeros((*shape, 1))], axis=-1)
        d3 = np.concatenate([dddp, np.zeros((*shape, 1))], axis=-1)
        return kinematics.joint_derivatives(pose, d1, d2, d3)

    def joint_positions(
        self, kinematics: GantryKinematics, samples: int = POSITION_CHECK_SAMPLES
    ) -> FloatArray:
        """Joint positions (samples, 4) on a uniform ``lam`` grid, for position-limit checks."""
        return kinematics.pose_to_joints(self.pose(np.linspace(0.0, 1.0, samples)))


def _joint_time_derivatives(
    segment: TimedPath,
    kinematics: GantryKinematics,
    lam: FloatArray,
    lam_dot: FloatArray,
    lam_ddot: FloatArray,
    lam_dddot: FloatArray,
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """Joint position, velocity, acceleration and jerk (each (..., 4)) from ``lam(t)``."""
    joints, g1, g2, g3 = segment.joint_lambda_derivatives(kinematics, lam)
    ld = lam_dot[..., None]
    ldd = lam_ddot[..., None]
    lddd = lam_dddot[..., None]
    velocity = g1 * ld
    acceleration = g2 * ld**2 + g1 * ldd
    jerk = g3 * ld**3 + 3.0 * g2 * ld * ldd + g1 * lddd
    return joints, velocity, acceleration, jerk


class PathTrajectory:
    """One Cartesian segment timed by a ``lam`` profile; a ``Trajectory`` in joint space.

    ``at_time(t)`` returns joint ``(position, velocity, acceleration)``: (4,) arrays for scalar
    ``t``, (N, 4) for (N,) ``t``. Before 0 and after ``duration`` the arm rests at the start or
    end pose, and at and after ``duration`` the end pose is exactly the segment's (``lam = 1``).
    """

    def __init__(
        self,
        segment: TimedPath,
        kinematics: GantryKinematics,
        lambda_profile: LambdaProfile,
        joint_names: Sequence[str] = JOINT_NAMES,
    ) -> None:
        if len(joint_names) != NUM_JOINTS:
            raise ValueError(f"need {NUM_JOINTS} joint names, got {list(joint_names)}")
        self.segment = segment
        self.kinematics = kinematics
        self.lambda_profile = lambda_profile
        self.joint_names: tuple[str, ...] = tuple(joint_names)
        self.duration: float = float(lambda_profile.duration)

    def state_at(self, t: ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        """Joint ``(position, velocity, acceleration, jerk)`` at times ``t`` (s)."""
        t_array = np.asarray(t, dtype=np.float64)
        if t_array.ndim > 1:
            raise ValueError(f"t must be a scalar or 1-D, got shape {t_array.shape}")
        clipped = np.clip(t_array, 0.0, self.duration)
        lam, lam_dot, lam_ddot = (
            np.asarray(value, dtype=np.float64) * np.ones_like(clipped)
            for value in self.lambda_profile.at_time(clipped)
        )
        lam_dddot = np.asarray(self.lambda_profile.jerk_at(clipped), dtype=np.float64)
        lam_dddot = lam_dddot * np.ones_like(clipped)
        # Rest exactly at the ends: pin lam to 0 / 1 and zero its derivatives outside (0, T).
        at_rest_start = t_array <= 0.0
        at_rest_end = t_array >= self.duration
        resting = at_rest_start | at_rest_end
        lam = np.where(at_rest_start, 0.0, np.where(at_rest_end, 1.0, lam))
        lam_dot = np.where(resting, 0.0, lam_dot)
        lam_ddot = np.where(resting, 0.0, lam_ddot)
        lam_dddot = np.where(resting, 0.0, lam_dddot)
        return _joint_time_derivatives(
            self.segment, self.kinematics, lam, lam_dot, lam_ddot, lam_dddot
        )

    def at_time(self, t: ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Joint ``(position, velocity, acceleration)`` at times ``t`` (s)."""
        position, velocity, acceleration, _ = self.state_at(t)
        return position, velocity, acceleration

    def jerk_at(self, t: ArrayLike) -> FloatArray:
        """Joint jerk (m/s^3, rad/s^3) at times ``t`` (s)."""
        return self.state_at(t)[3]

    def tool_pose_at(self, t: ArrayLike) -> FloatArray:
        """Tool pose ``[x, y, z, q]`` at times ``t`` (s)."""
        return self.kinematics.joints_to_pose(self.state_at(t)[0])


class MultiSegmentTrajectory:
    """Trajectories played one after the other (each rest-to-rest); itself a ``Trajectory``."""

    def __init__(self, pieces: Sequence[PathTrajectory]) -> None:
        if not pieces:
            raise ValueError("need at least one piece")
        names = pieces[0].joint_names
        if any(piece.joint_names != names for piece in pieces):
            raise ValueError("all pieces must have the same joint names")
        if any(piece.kinematics != pieces[0].kinematics for piece in pieces):
            raise ValueError("all pieces must have the same kinematics")
        self.kinematics = pieces[0].kinematics
        self.pieces: tuple[PathTrajectory, ...] = tuple(pieces)
        self.joint_names: tuple[str, ...] = names
        durations = np.array([piece.duration for piece in pieces])
        #: Start time (s) of each piece.
        self.start_times: FloatArray = np.concatenate([[0.0], np.cumsum(durations)[:-1]])
        self.duration: float = float(durations.sum())

    def state_at(self, t: ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        """Joint ``(position, velocity, acceleration, jerk)`` at times ``t`` (s)."""
        t_array = np.asarray(t, dtype=np.float64)
        if t_array.ndim > 1:
            raise ValueError(f"t must be a scalar or 1-D, got shape {t_array.shape}")
        flat = np.atleast_1d(t_array)
        # Piece k covers [start_k, start_{k+1}); the last one also owns everything after it.
        piece_index = np.clip(
            np.searchsorted(self.start_times, flat, side="right") - 1, 0, len(self.pieces) - 1
        )
        outputs = [np.empty((flat.size, NUM_JOINTS)) for _ in range(4)]
        last = len(self.pieces) - 1
        for k in np.unique(piece_index):
            mask = piece_index == k
            local = flat[mask] - self.start_times[k]
            if k == last:
                # At and after the end, exactly the last piece's end (at rest), not a
                # round-off short of it (start_times + duration need not sum exactly).
                local = np.where(flat[mask] >= self.duration, self.pieces[k].duration, local)
            piece_state = self.pieces[k].state_at(local)
            for output, value in zip(outputs, piece_state, strict=True):
                output[mask] = value
        if t_array.ndim == 0:
            return outputs[0][0], outputs[1][0], outputs[2][0], outputs[3][0]
        return outputs[0], outputs[1], outputs[2], outputs[3]

    def at_time(self, t: ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Joint ``(position, velocity, acceleration)`` at times ``t`` (s)."""
        position, velocity, acceleration, _ = self.state_at(t)
        return position, velocity, acceleration

    def jerk_at(self, t: ArrayLike) -> FloatArray:
        """Joint jerk at times ``t`` (s)."""
        return self.state_at(t)[3]

    def tool_pose_at(self, t: ArrayLike) -> FloatArray:
        """Tool pose ``[x, y, z, q]`` at times ``t`` (s)."""
        return self.kinematics.joints_to_pose(self.state_at(t)[0])


# ------------------------------------------------------------------------------------ planning


def _symmetric_shape(fraction: float, jerk_share: float) -> Shape:
    return (fraction, fraction, jerk_share, jerk_share)


def _limit_arrays(limits: Sequence[AxisLimits]) -> tuple[FloatArray, FloatArray, FloatArray]:
    """``(v_max, a_max, j_max)`` as (4,) arrays, validated."""
    if len(limits) != NUM_JOINTS:
        raise ValueError(f"need limits for {NUM_JOINTS} joints (x, y, z, q), got {len(limits)}")
    v_max = np.array([limit.v_max for limit in limits], dtype=np.float64)
    a_max = np.array([limit.a_max for limit in limits], dtype=np.float64)
    j_max = np.array([limit.j_max for limit in limits], dtype=np.float64)
    for name, values in (("v_max", v_max), ("a_max", a_max), ("j_max", j_max)):
        if np.any(np.isnan(values)) or np.any(values <= 0.0):
            raise ValueError(f"{name} must be > 0 for every joint, got {values.tolist()}")
    return v_max, a_max, j_max


@dataclass(frozen=True)
class ShapePeaks:
    """Peak joint magnitudes of one ``lam`` shape stretched to ``T_ref = 1 s``.

    At duration ``T`` the peaks are ``velocity / T``, ``acceleration / T^2``, ``jerk / T^3``.
    """

    shape: Shape
    velocity: FloatArray
    acceleration: FloatArray
    jerk: FloatArray
    shortest_duration: float
    """Shortest duration (s) at which this shape meets every limit, without the margin."""
    peak_acceleration_ratio: float
    """Largest over joints of ``acceleration / a_max`` (at ``T_ref``; scales as 1/T^2)."""


def _shape_of(profile: DoubleS) -> Shape:
    """The ``fixed_time`` shape parameters of a (non-zero) ``DoubleS``."""
    duration = profile.duration
    return (
        profile.accel_time / duration,
        profile.decel_time / duration,
        profile.accel_jerk_time / (0.5 * profile.accel_time),
        profile.decel_jerk_time / (0.5 * profile.decel_time),
    )


def _clamped(fraction: float, share: float) -> tuple[float, float]:
    return (
        float(np.clip(fraction, *FRACTION_BOUNDS)),
        float(np.clip(share, *JERK_SHARE_BOUNDS)),
    )


@dataclass
class SegmentPlanner:
    """Measures ``lam`` shapes for one segment and finds short or smooth ones (cached).

    Only symmetric shapes are searched (equal accel/decel fractions and jerk shares): the
    segment starts and ends at rest and the joint limits are symmetric.
    """

    segment: PlannedPath
    kinematics: GantryKinematics
    limits: Sequence[AxisLimits]
    _v_max: FloatArray = field(init=False, repr=False)
    _a_max: FloatArray = field(init=False, repr=False)
    _j_max: FloatArray = field(init=False, repr=False)
    _cache: dict[tuple[float, float, float, float, bool], ShapePeaks] = field(
        init=False, repr=False, default_factory=dict
    )
    _fastest: ShapePeaks | None = field(init=False, repr=False, default=None)
    _lambda_limits: AxisLimits | None = field(init=False, repr=False, default=None)
    _table_with_steps: FloatArray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        self._v_max, self._a_max, self._j_max = _limit_arrays(self.limits)
        _, g1, g2, g3 = self.segment.joint_lambda_derivatives(
            self.kinematics, np.linspace(0.0, 1.0, LAMBDA_TABLE_SIZE)
        )
        table = np.concatenate([g1, g2, g3], axis=1)
        steps = np.diff(table, axis=0)
        self._table_with_steps = np.concatenate([table[:-1], steps], axis=1)
        # Seed limits for lam itself: joint k moves |g1_k| per unit lam, so lam_dot <=
        # v_max_k / max|g1_k| (likewise for a and j, ignoring the curvature terms g2, g3 --
        # it is only a starting point for the exact search).
        if not self.segment.is_motionless:
            speed_per_lam = np.abs(g1).max(axis=0)
            moving = speed_per_lam > 0.0
            self._lambda_limits = AxisLimits(
                v_max=float((self._v_max[moving] / speed_per_lam[moving]).min()),
                a_max=float((self._a_max[moving] / speed_per_lam[moving]).min()),
                j_max=float((self._j_max[moving] / speed_per_lam[moving]).min()),
            )

    # -- measuring ----------------------------------------------------------------------------

    def peaks(self, shape: Shape, refined: bool = True) -> ShapePeaks:
        """Peak joint velocity/acceleration/jerk of ``shape`` at ``T_ref = 1 s``.

        The peaks are sampled on a uniform grid plus both one-sided limits at every breakpoint
        of the ``lam`` profile (the joint jerk jumps there). ``refined`` adds a dense pass
        around every sampled maximum; the unrefined peaks (cheaper, within ~1e-4 relative)
        only steer the search, every decision on feasibility uses refined ones.
        """
        # Rounded so that a shape reached twice by the search (via different float paths) hits.
        key = (
            round(shape[0], 12),
            round(shape[1], 12),
            round(shape[2], 12),
            round(shape[3], 12),
            refined,
        )
        cached = self._cache.get(key)
        if cached is not None:
            return cached
        profile = DoubleS.fixed_time(0.0, 1.0, 1.0, *shape)
        breakpoints = np.asarray(profile.breakpoints)
        grid = np.concatenate(
            [
                _UNIFORM_GRID,
                breakpoints,
                np.clip(breakpoints - _BREAKPOINT_OFFSET, 0.0, 1.0),
            ]
        )
        magnitudes = self._magnitudes(profile, grid)
        if refined:
            # One more dense pass over the two grid intervals next to each sampled maximum
            # (per joint and quantity) catches peaks that fall between samples.
            step = 1.0 / (REFERENCE_SAMPLES - 1)
            centres = grid[np.unique(np.argmax(magnitudes, axis=0))]
            offsets = np.linspace(-step, step, REFINE_SAMPLES + 1)
            extra = np.clip((centres[:, None] + offsets[None, :]).ravel(), 0.0, 1.0)
            magnitudes = np.concatenate([magnitudes, self._magnitudes(profile, extra)])
        velocity, acceleration, jerk = magnitudes.max(axis=0).reshape(3, NUM_JOINTS)
        duration_ratios = np.concatenate(
            [
                velocity / self._v_max,
                np.sqrt(acceleration / self._a_max),
                np.cbrt(jerk / self._j_max),  # j_max = inf gives 0: nothing to violate
            ]
        )
        result = ShapePeaks(
            shape=shape,
            velocity=velocity,
            acceleration=acceleration,
            jerk=jerk,
            shortest_duration=float(duration_ratios.max()),
            peak_acceleration_ratio=float((acceleration / self._a_max).max()),
        )
        self._cache[key] = result
        return result

    def _magnitudes(self, profile: DoubleS, t: FloatArray) -> FloatArray:
        """|joint v|, |a|, |j| at times ``t``: (N, 12), columns v0..v3, a0..a3, j0..j3."""
        lam, lam_dot, lam_ddot = profile.at_time(t)
        lam_dddot = profile.jerk_at(t)
        position = np.clip(lam, 0.0, 1.0) * (LAMBDA_TABLE_SIZE - 1)
        row = np.minimum(position.astype(np.intp), LAMBDA_TABLE_SIZE - 2)
        weight = position - row
        # One gather of [g1 g2 g3 | their steps to the next row], then linear interpolation.
        gathered = self._table_with_steps[row]
        g = gathered[:, :12] + weight[:, None] * gathered[:, 12:]
        g1, g2, g3 = g[:, :4], g[:, 4:8], g[:, 8:]
        # Same chain rule as _joint_time_derivatives, on the interpolated g1..g3.
        ld = lam_dot[:, None]
        ldd = lam_ddot[:, None]
        velocity = g1 * ld
        acceleration = g2 * ld**2 + g1 * ldd
        jerk = (g3 * ld**2 + 3.0 * g2 * ldd) * ld + g1 * lam_dddot[:, None]
        return np.abs(np.concatenate([velocity, acceleration, jerk], axis=1))

    # -- searching ----------------------------------------------------------------------------

    def _pattern_search(
        self, start: tuple[float, float], cost: Callable[[Shape], float], tolerance: float
    ) -> tuple[float, float]:
        """Minimise ``cost`` over symmetric shapes by compass search from ``start``.

        Eight directions (axes and diagonals): the costs are maxima of several smooth
        functions, and at their kinks only a diagonal move may improve.
        """
        point = _clamped(*start)
        best = cost(_symmetric_shape(*point))
        step_fraction, step_share = _SEARCH_FIRST_STEPS
        evaluations = 1
        directions = [(1, 0), (-1, 0), (0, 1), (0, -1), (1, 1), (-1, -1), (1, -1), (-1, 1)]
        while step_fraction > tolerance and evaluations < _SEARCH_MAX_EVALUATIONS:
            improved = False
            for sign_fraction, sign_share in directions:
                candidate = _clamped(
                    point[0] + sign_fraction * step_fraction, point[1] + sign_share * step_share
                )
                if candidate == point:
                    continue
                value = cost(_symmetric_shape(*candidate))
                evaluations += 1
                if value < best:
                    best, point, improved = value, candidate, True
                    break
            if not improved:
                step_fraction *= 0.5
                step_share *= 0.5
        return point

    def _grid(self) -> list[ShapePeaks]:
        return [
            self.peaks(_symmetric_shape(fraction, share), refined=False)
            for fraction in _FRACTION_GRID
            for share in _JERK_SHARE_GRID
        ]

    def _seed(self, profile: DoubleS) -> ShapePeaks:
        fraction, _, share, _ = _shape_of(profile)
        return self.peaks(_symmetric_shape(*_clamped(fraction, share)), refined=False)

    def fastest(self) -> ShapePeaks:
        """The symmetric shape with the smallest shortest duration (seed + grid, then search).

        The seed is the time-optimal double-S of ``lam`` under the seed ``lam`` limits. The
        result carries refined peaks.
        """
        if self._fastest is None:
            candidates = self._grid()
            if self._lambda_limits is not None:
                candidates.append(self._seed(DoubleS.time_optimal(0.0, 1.0, self._lambda_limits)))
            best = min(candidates, key=lambda peaks: peaks.shortest_duration)
            point = self._pattern_search(
                (best.shape[0], best.shape[2]),
                lambda s: self.peaks(s, refined=False).shortest_duration,
                _FASTEST_TOLERANCE,
            )
            self._fastest = self.peaks(_symmetric_shape(*point))
        return self._fastest

    def shortest_duration(self) -> float:
        """Shortest plannable duration (s) of the segment, safety margin included."""
        if self.segment.is_motionless:
            return 0.0
        return self.fastest().shortest_duration * DURATION_MARGIN

    @staticmethod
    def _fits(peaks: ShapePeaks, duration: float, margin: float = DURATION_MARGIN) -> bool:
        """Whether ``peaks`` meets the limits at ``duration`` with the safety ``margin``."""
        return peaks.shortest_duration * margin <= duration * (1.0 + DURATION_COMPARE_RTOL)

    def smoothest(self, duration: float) -> ShapePeaks:
        """Feasible symmetric shape minimising the largest normalised peak acceleration.

        Candidates are the coarse grid and the least-peak-acceleration double-S of ``lam``
        under the seed ``lam`` limits; the best feasible one is improved by compass search
        (infeasible shapes cost ``inf``). The search judges feasibility on unrefined peaks
        with :data:`_SEARCH_EXTRA_MARGIN` on top of the margin; the winner is then re-checked
        on refined peaks, and should that ever fail the fastest shape is used instead.

        Raises ``InfeasibleError`` (with ``shortest_duration``) if ``duration`` is too short.
        """
        if not (math.isfinite(duration) and duration > 0.0):
            raise ValueError(f"duration must be finite and > 0 s, got {duration}")
        if self.segment.is_motionless:
            return self.peaks(_symmetric_shape(0.5, 1.0))
        search_margin = DURATION_MARGIN * (1.0 + _SEARCH_EXTRA_MARGIN)
        candidates = self._grid()
        if self._lambda_limits is not None:
            try:
                seed = DoubleS.min_peak_acceleration(
                    0.0, 1.0, self._lambda_limits, duration / search_margin
                )
            except InfeasibleError:
                seed = None
            if seed is not None:
                candidates.append(self._seed(seed))
        feasible = [peaks for peaks in candidates if self._fits(peaks, duration, search_margin)]
        if feasible:

            def cost(shape: Shape) -> float:
                peaks = self.peaks(shape, refined=False)
                if not self._fits(peaks, duration, search_margin):
                    return math.inf
                return peaks.peak_acceleration_ratio

            best = min(feasible, key=lambda peaks: peaks.peak_acceleration_ratio)
            point = self._pattern_search((best.shape[0], best.shape[2]), cost, _SMOOTHEST_TOLERANCE)
            chosen = self.peaks(_symmetric_shape(*point))
            if self._fits(chosen, duration):
                return chosen
        fastest = self.fastest()
        if not self._fits(fastest, duration):
            shortest = self.shortest_duration()
            raise InfeasibleError(
                f"segment needs at least {shortest:.6g} s with these limits, "
                f"{duration:.6g} s requested",
                shortest_duration=shortest,
            )
        return fastest

    def check_shape(self, shape: Shape, duration: float) -> None:
        """Raise ``InfeasibleError`` if the given ``shape`` breaks a limit at ``duration``."""
        peaks = self.peaks(shape)
        if not self._fits(peaks, duration):
            shortest = peaks.shortest_duration * DURATION_MARGIN
            raise InfeasibleError(
                f"shape {shape} needs at least {shortest:.6g} s, {duration:.6g} s requested",
                shortest_duration=shortest,
            )


def plan_segment_lambda(
    segment: CartesianSegment,
    kinematics: GantryKinematics,
    limits: Sequence[AxisLimits],
    duration: float,
    shape: Shape | None = None,
) -> DoubleS:
    """``lam`` profile (a ``DoubleS`` from 0 to 1 lasting ``duration`` s) that meets ``limits``.

    ``limits`` are per joint (x, y, z, q). With ``shape=None`` the smoothest feasible symmetric
    shape is chosen (smallest largest normalised peak joint acceleration); a given ``shape``
    ``(accel_fraction, decel_fraction, accel_jerk_share, decel_jerk_share)`` is only checked.
    Raises ``InfeasibleError`` whose ``shortest_duration`` is the shortest duration that works
    (for the given shape, or over all symmetric shapes).
    """
    planner = SegmentPlanner(segment, kinematics, limits)
    return _plan_with(planner, duration, shape)


def _plan_with(planner: SegmentPlanner, duration: float, shape: Shape | None) -> DoubleS:
    if shape is None:
        shape = planner.smoothest(duration).shape
    else:
        planner.check_shape(shape, duration)
    return DoubleS.fixed_time(0.0, 1.0, duration, *shape)


def shortest_segment_duration(
    segment: CartesianSegment, kinematics: GantryKinematics, limits: Sequence[AxisLimits]
) -> float:
    """Shortest duration (s, margin included) over symmetric ``lam`` shapes."""
    return SegmentPlanner(segment, kinematics, limits).shortest_duration()


def check_segment_position_limits(
    segment: CartesianSegment,
    kinematics: GantryKinematics,
    position_limits: JointLimits,
    samples: int = POSITION_CHECK_SAMPLES,
) -> LimitViolation | None:
    """First ``lam`` sample (of ``samples`` uniform ones) whose joints leave the limits."""
    return position_limits.check_path(segment.joint_positions(kinematics, samples))


def plan_path(
    segments: Sequence[CartesianSegment],
    kinematics: GantryKinematics,
    limits: Sequence[AxisLimits],
    duration: float,
    position_limits: JointLimits | None = None,
    joint_names: Sequence[str] = JOINT_NAMES,
) -> PathTrajectory | MultiSegmentTrajectory:
    """Time a chain of segments, rest-to-rest between them, to last ``duration`` s in total.

    The duration is split among the moving segments in proportion to their shortest feasible
    durations, so every segment gets the same slack factor; segments that do not move are
    dropped. Consecutive segments must join (within :data:`CONTINUITY_TOLERANCE`). With
    ``position_limits`` every segment is checked on a dense ``lam`` grid first
    (``JointLimitError``). Raises ``InfeasibleError`` with the chain's shortest duration.
    """
    if not segments:
        raise ValueError("need at least one segment")
    if not (math.isfinite(duration) and duration > 0.0):
        raise ValueError(f"duration must be finite and > 0 s, got {duration}")
    for index, (before, after) in enumerate(itertools.pairwise(segments)):
        gap = np.abs(after.start_pose - before.end_pose)
        if np.any(gap > CONTINUITY_TOLERANCE):
            raise PathError(
                f"segment {index + 1} does not start where segment {index} ends: "
                f"gap {gap.tolist()} (m, m, m, rad)"
            )
    if position_limits is not None:
        for index, segment in enumerate(segments):
            samples = POSITION_CHECK_SAMPLES
            position_limits.require_within(
                segment.joint_positions(kinematics, samples),
                where=f"segment {index} (lam = sample / {samples - 1}): ",
            )

    moving = [segment for segment in segments if not segment.is_motionless]
    if not moving:
        planner = SegmentPlanner(segments[0], kinematics, limits)
        return PathTrajectory(
            segments[0], kinematics, _plan_with(planner, duration, None), joint_names
        )
    planners = [SegmentPlanner(segment, kinematics, limits) for segment in moving]
    shortest = [planner.shortest_duration() for planner in planners]
    total_shortest = float(sum(shortest))
    if duration < total_shortest * (1.0 - DURATION_COMPARE_RTOL):
        raise InfeasibleError(
            f"path needs at least {total_shortest:.6g} s with these limits, "
            f"{duration:.6g} s requested",
            shortest_duration=total_shortest,
        )
    pieces = [
        PathTrajectory(
            planner.segment,
            kinematics,
            _plan_with(planner, duration * segment_shortest / total_shortest, None),
            joint_names,
        )
        for planner, segment_shortest in zip(planners, shortest, strict=True)
    ]
    return pieces[0] if len(pieces) == 1 else MultiSegmentTrajectory(pieces)
