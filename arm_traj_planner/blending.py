"""Blended paths: line segments through waypoints without stopping, one path parameter.

A run of line segments whose inner waypoints have a blend radius ``r > 0`` becomes one
:class:`BlendedPath`: the tool follows each segment exactly up to the point ``r`` metres before
the waypoint (the blend sphere's entry), turns on a curvature-continuous (G2) corner blend to
the point ``r`` metres after it on the next segment, and goes on along that segment. Q blends
with the position (it is the fourth coordinate of the blend), so the rotation does not stop at
a corner either.

**Corner blend** (``shape='quintic'``): the quintic Bezier curve (in x, y, z, q) with control
points ``E, (E + C)/2, C, C, (C + X)/2, X``, where ``C`` is the waypoint and ``E``, ``X`` the
entry and exit points. Its first three control points are collinear and equally spaced, so at
``E`` the curve's tangent is the incoming segment's and its second derivative is zero:
curvature starts at 0 (likewise at ``X``). Curvature is continuous and its rate is finite, so
the centripetal acceleration ramps in and the jerk stays finite at any speed. Every control
point lies within ``r`` of ``C``, so the whole blend (inside their convex hull) does too:
the tool never leaves the blend sphere, i.e. its distance from the polyline is at most
``r``. ``shape='arc'`` (G1, for comparison benches only) is the circular arc tangent to both
segments at the same entry and exit points: its curvature jumps from 0 to ``1/R``.

**One parameter, designed for time.** The path is parameterised by a "geometric time" ``tau``
in which the tool cruises along the lines at 1 m per unit ``tau``, slows on a cubic-smoothstep
speed ramp to ``rho_k`` (the corner speed ratio, in (0, 1]) before blend ``k``, passes the
blend at that speed at its ends (slower in its middle, where the curvature peaks) and ramps
back up after it. Then ``lam = tau / tau_total``. A rest-to-rest double-S ``lam(t)``
(cartesian.py) therefore cruises fast on the lines and slow in the corners, and every joint
velocity, acceleration and jerk follows exactly from the chain rule, as for a single line
or arc. The pieces join with continuous position, first and second derivatives (the jerk
may step at a join, finitely). ``BlendDesign`` holds ``rho_k`` and the ramp length (a
fraction of each line): the optimisers tune these together with the ``lam`` shape.

Units: m, rad; derivatives with respect to ``lam``. Arcs are not blended: a blend joins two
line segments (see :func:`check_blend_radii`).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .kinematics import GantryKinematics

__all__ = [
    "BLEND_SHAPES",
    "BlendDesign",
    "BlendError",
    "BlendedPath",
    "check_blend_radii",
    "polyline_deviation",
    "resolve_blend_radii",
]

FloatArray = NDArray[np.float64]

BLEND_SHAPES = ("quintic", "arc")
#: A corner turning by more than this (rad) is a reversal: refused, the path must stop there.
MAX_TURN = math.radians(175.0)
#: Corner speeds stay at least this share of the slower neighbouring cruise speed.
MIN_CORNER_SHARE = 1e-3
#: A design's peaks are sampled at this many uniform lam values plus
#: :data:`PIECE_SAMPLES` in every piece (line transition, cruise, blend), however short.
UNIFORM_SAMPLES = 513
PIECE_SAMPLES = 65
#: Extra samples across the two grid intervals around each sampled maximum.
REFINE_SAMPLES = 32
#: Two directions closer than this (rad) are collinear: the blend is a straight piece.
COLLINEAR_ANGLE = 1e-9


# Quintic Bernstein basis -> monomial coefficients: B(t) = sum_i t^i (M @ Q)_i.
_BINOMIAL5 = np.array([1.0, 5.0, 10.0, 10.0, 5.0, 1.0])
_BERNSTEIN_TO_MONOMIAL = np.zeros((6, 6))
for _j in range(6):  # control point j contributes C(5, j) t^j (1 - t)^(5 - j)
    for _k in range(6 - _j):
        _BERNSTEIN_TO_MONOMIAL[_j + _k, _j] = _BINOMIAL5[_j] * math.comb(5 - _j, _k) * (-1.0) ** _k


class BlendError(ValueError):
    """Blend radii that break a rule; the message names the waypoint and the numbers."""


def resolve_blend_radii(radii: Sequence[float], waypoints: int) -> tuple[float, ...]:
    """One radius per waypoint (m) from a request's ``blend_radii``.

    Empty: all 0 (stop at every waypoint, as without blending). One value with more than one
    waypoint: that radius at every inner waypoint and 0 at the last. Otherwise exactly one per
    waypoint, the last 0 (Pilz: checkLastBlendRadiusZero). Values must be finite and >= 0
    (checkForNegativeRadii). Raises :class:`BlendError`.
    """
    values = [float(r) for r in radii]
    for index, value in enumerate(values):
        if not math.isfinite(value):
            raise BlendError(f"blend_radii[{index}] is {value}: every radius must be finite")
        if value < 0.0:
            raise BlendError(
                f"blend_radii[{index}] = {value} m at waypoint {index} is negative: radii "
                "must be >= 0 (0 = stop there)"
            )
    if not values:
        return (0.0,) * waypoints
    if len(values) == 1 and waypoints > 1:
        return (values[0],) * (waypoints - 1) + (0.0,)
    if len(values) != waypoints:
        raise BlendError(
            f"blend_radii has {len(values)} values for {waypoints} waypoints: give one value "
            "(for every inner waypoint) or one per waypoint"
        )
    if values[-1] != 0.0:
        raise BlendError(
            f"blend_radii[{waypoints - 1}] = {values[-1]} m at the last waypoint must be 0: "
            "the path ends at rest there"
        )
    return tuple(values)


def check_blend_radii(points: ArrayLike, kinds: Sequence[str], radii: Sequence[float]) -> None:
    """Refuse radii that do not fit the path (Pilz's checkForOverlappingRadii and more).

    points: (n + 1, 4) poses, the start then the n waypoints; kinds: the n segments' motions;
    radii: n values from :func:`resolve_blend_radii` (radius k at waypoint k, the end of
    segment k). A radius > 0 needs line segments on both sides, and on every segment the
    radii at its two ends must sum to less than its length (x, y, z; the start has radius 0),
    else the blend spheres overlap or reach past the segment's other end.
    """
    poses = np.asarray(points, dtype=np.float64)
    lengths = np.linalg.norm(np.diff(poses[:, :3], axis=0), axis=1)
    n = len(kinds)
    for index, radius in enumerate(radii):
        if radius == 0.0:
            continue
        for segment in (index, index + 1):
            if kinds[segment] != "line":
                raise BlendError(
                    f"blend_radii[{index}] = {radius} m at waypoint {index}: segment {segment} "
                    f"is an {kinds[segment]}; blends join two line segments (give 0 there to "
                    "stop, or split the arc into lines)"
                )
    for segment in range(n):
        before = radii[segment - 1] if segment > 0 else 0.0
        after = radii[segment]
        if before + after == 0.0:
            continue
        if not before + after < lengths[segment]:
            ends = (
                f"blend_radii[{segment - 1}] + blend_radii[{segment}] = {before:g} + {after:g}"
                if segment > 0
                else f"blend_radii[{segment}] = {after:g}"
            )
            raise BlendError(
                f"{ends} m must be less than segment {segment}'s length {lengths[segment]:.6g} m "
                f"(waypoint {segment - 1 if segment > 0 else 'start'} to waypoint {segment}): "
                "the blends would overlap or pass the segment's end"
            )


@dataclass(frozen=True)
class BlendDesign:
    """Timing knobs of a blended path (dimensionless scales of the limit-derived design).

    cruise: the lines' cruise speeds; corner: the corner speeds; accel, jerk: the tangential
    acceleration and jerk of the speed changes on the lines (and their share in the
    corners); step: the blend curve's shape. The scales at 1 are the design derived from the
    limits (see :class:`BlendedPath`); each value is kept in :data:`DESIGN_BOUNDS`.
    """

    cruise: float = 1.0
    corner: float = 1.0
    accel: float = 1.0
    jerk: float = 1.0
    step: float = 0.4
    """Spacing of the blend's control points along each segment, a fraction of the radius
    (1/2 puts the middle two on the waypoint: the widest curve). Measured on right-angle
    corners of 20-100 mm radius, 0.4 gives the shortest durations (7-13 % shorter than
    1/2 or 0.34)."""

    def as_array(self) -> FloatArray:
        return np.array([self.cruise, self.corner, self.accel, self.jerk, self.step])

    @classmethod
    def from_array(cls, values: ArrayLike) -> BlendDesign:
        clipped = np.clip(np.asarray(values, dtype=float), DESIGN_BOUNDS[:, 0], DESIGN_BOUNDS[:, 1])
        return cls(*(float(v) for v in clipped))


#: Bounds of (cruise, corner, accel, jerk, step) in BlendDesign.
DESIGN_BOUNDS = np.array([(0.05, 1.0), (0.05, 2.0), (0.05, 1.5), (0.05, 1.5), (0.3, 0.5)])
DESIGN_BOUNDS.setflags(write=False)


def _transition_time(delta_v: float, accel: float, jerk: float) -> tuple[float, float]:
    """Duration (s) and jerk share of the time-optimal speed change by ``delta_v`` (m/s)
    under tangential ``accel`` and ``jerk``: a trapezoidal (or triangular) acceleration."""
    delta_v = abs(delta_v)
    if delta_v == 0.0:
        return 0.0, 1.0
    if delta_v * jerk >= accel * accel:
        duration = delta_v / accel + accel / jerk
        return duration, min(1.0, 2.0 * (accel / jerk) / duration)
    return 2.0 * math.sqrt(delta_v / jerk), 1.0


def _transition_distance(v0: float, v1: float, accel: float, jerk: float) -> float:
    return 0.5 * (v0 + v1) * _transition_time(v1 - v0, accel, jerk)[0]


@dataclass(frozen=True)
class _Transition:
    """Along a line: the speed goes from v0 to v1 in ``duration`` (trapezoidal acceleration
    whose rising and falling ramps take ``share`` of the time in all)."""

    origin: FloatArray
    direction: FloatArray
    v0: float
    v1: float
    duration: float
    share: float

    def derivatives(self, tau: FloatArray) -> tuple[FloatArray, ...]:
        w, b = self.duration, 0.5 * self.share
        x = np.clip(tau / w, 0.0, 1.0)
        peak = 1.0 / (1.0 - b)
        rise, fall = x < b, x > 1.0 - b
        flat = ~(rise | fall)
        speed = np.empty_like(x)
        position = np.empty_like(x)
        accel = np.full_like(x, peak)
        jerk = np.zeros_like(x)
        xr, xf, xm = x[rise], 1.0 - x[fall], x[flat] - b
        position[rise] = peak * xr**3 / (6.0 * b)
        speed[rise] = peak * xr**2 / (2.0 * b)
        accel[rise] = peak * xr / b
        jerk[rise] = peak / b
        position[flat] = peak * (b * b / 6.0 + 0.5 * b * xm + 0.5 * xm**2)
        speed[flat] = peak * (0.5 * b + xm)
        position[fall] = 0.5 - xf + peak * xf**3 / (6.0 * b)
        speed[fall] = 1.0 - peak * xf**2 / (2.0 * b)
        accel[fall] = peak * xf / b
        jerk[fall] = -peak / b
        dv = self.v1 - self.v0
        s = self.v0 * x * w + dv * w * position
        s1 = self.v0 + dv * speed
        s2 = dv * accel / w
        s3 = dv * jerk / w**2
        d = self.direction
        return self.origin + s[:, None] * d, s1[:, None] * d, s2[:, None] * d, s3[:, None] * d


@dataclass(frozen=True)
class _Cruise:
    origin: FloatArray
    direction: FloatArray
    speed: float
    duration: float

    def derivatives(self, tau: FloatArray) -> tuple[FloatArray, ...]:
        s = self.speed * np.clip(tau, 0.0, self.duration)
        d = self.direction
        zeros = np.zeros((tau.size, d.size))
        return self.origin + s[:, None] * d, np.tile(self.speed * d, (tau.size, 1)), zeros, zeros


@dataclass(frozen=True)
class _BezierPiece:
    """Quintic Bezier blend in 4-D over ``duration`` tau units (monomial coefficients)."""

    coefficients: FloatArray  # (6, 4): B(t) = sum_i coefficients[i] t^i
    duration: float

    def derivatives(self, tau: FloatArray) -> tuple[FloatArray, ...]:
        t = np.clip(tau / self.duration, 0.0, 1.0)[:, None]
        c = self.coefficients
        position = ((((c[5] * t + c[4]) * t + c[3]) * t + c[2]) * t + c[1]) * t + c[0]
        first = (((5 * c[5] * t + 4 * c[4]) * t + 3 * c[3]) * t + 2 * c[2]) * t + c[1]
        second = ((20 * c[5] * t + 12 * c[4]) * t + 6 * c[3]) * t + 2 * c[2]
        third = (60 * c[5] * t + 24 * c[4]) * t + 6 * c[3]
        scale = 1.0 / self.duration
        return position, first * scale, second * scale**2, third * scale**3


@dataclass(frozen=True)
class _ArcPiece:
    """Circular (G1) blend: xyz on the tangent arc at constant speed ``rho``, q by a cubic
    Hermite matching q and its rate at both ends. Comparison only."""

    entry: FloatArray  # (4,)
    tangent: FloatArray  # (3,) unit, incoming direction
    normal: FloatArray  # (3,) unit, towards the centre
    radius: float  # m (inf: straight)
    rho: float
    duration: float
    q_coefficients: FloatArray  # (4,): q(tau) = sum_i c_i tau^i

    def derivatives(self, tau: FloatArray) -> tuple[FloatArray, ...]:
        tau = np.clip(tau, 0.0, self.duration)
        n = tau.size
        out = [np.zeros((n, 4)) for _ in range(4)]
        v, big_r = self.rho, self.radius
        if math.isinf(big_r):
            out[0][:, :3] = self.entry[:3] + v * tau[:, None] * self.tangent
            out[1][:, :3] = v * self.tangent
        else:
            psi = (v * tau / big_r)[:, None]
            w = v / big_r
            t_, n_ = self.tangent, self.normal
            out[0][:, :3] = self.entry[:3] + big_r * (np.sin(psi) * t_ + (1 - np.cos(psi)) * n_)
            out[1][:, :3] = v * (np.cos(psi) * t_ + np.sin(psi) * n_)
            out[2][:, :3] = v * w * (-np.sin(psi) * t_ + np.cos(psi) * n_)
            out[3][:, :3] = -v * w * w * (np.cos(psi) * t_ + np.sin(psi) * n_)
        c = self.q_coefficients
        out[0][:, 3] = self.entry[3] + ((c[3] * tau + c[2]) * tau + c[1]) * tau
        out[1][:, 3] = (3 * c[3] * tau + 2 * c[2]) * tau + c[1]
        out[2][:, 3] = 6 * c[3] * tau + 2 * c[2]
        out[3][:, 3] = 6 * c[3]
        return tuple(out)


class BlendedPath:
    """Line segments through ``poses`` blended at the inner waypoints; one parameter ``lam``.

    poses: (n + 1, 4) tool poses [x, y, z, q], the start, the inner waypoints and the end;
    radii: the n - 1 inner waypoints' blend radii (m), each > 0 and fitting its segments
    (:func:`check_blend_radii`); limits: per joint (x, y, z, q); tool_offset: m (only to
    estimate the joints' rates along a line); max_lateral_acceleration: m/s^2 of the tool
    point in the corners; design: scales of the limit-derived timing.

    **Timing design.** ``tau`` is the design's own time (s). On line ``k`` with joint rates
    ``g_i`` per metre (x, y, z from the direction, q and the tool offset's coupling added
    conservatively) the cruise speed is ``min_i v_i / g_i`` and the tangential acceleration
    and jerk ``min_i a_i / g_i``, ``min_i j_i / g_i``. A corner's speed is the largest at
    which the blend's curvature ``k`` and its rate ``dk/ds`` keep ``v^2 k`` within the lateral
    limit (and the x, y, z acceleration limits) and ``v^3 sqrt((dk/ds)^2 + k^4)`` within
    the jerk limits. A forward and a backward pass lower corner speeds that a line is too
    short to reach; every line then changes speed by time-optimal trapezoidal-acceleration
    transitions (rest at both ends of the path), cruising in between. The design scales
    (:class:`BlendDesign`) multiply these speeds, accelerations and jerks.

    ``lam = tau / tau_total``; timed by ``lam(t) = t / T`` (:class:`LinearLambda`) the
    trajectory is this design stretched to ``T``, and its joint v, a, j scale as
    ``(tau_total / T)^k``. The derivatives are exact (chain rule); the pieces join with
    continuous position, velocity and acceleration.
    """

    def __init__(
        self,
        poses: ArrayLike,
        radii: Sequence[float],
        limits: Sequence[Any],
        tool_offset: float = 0.0,
        max_lateral_acceleration: float = math.inf,
        design: BlendDesign | None = None,
        shape: str = "quintic",
        _geometry_cache: dict[Any, Any] | None = None,
    ) -> None:
        corners = np.array(poses, dtype=np.float64)
        if corners.ndim != 2 or corners.shape[1] != 4 or len(corners) < 3:
            raise BlendError(f"a blended path needs >= 3 poses of 4 values, got {corners.shape}")
        if len(radii) != len(corners) - 2:
            raise BlendError(f"need {len(corners) - 2} inner radii, got {len(radii)}")
        if shape not in BLEND_SHAPES:
            raise BlendError(f"unknown blend shape '{shape}'; expected one of {BLEND_SHAPES}")
        design = BlendDesign.from_array((design or BlendDesign()).as_array())
        self.poses = corners
        self.radii = tuple(float(r) for r in radii)
        self.limits = tuple(limits)
        self.tool_offset = float(tool_offset)
        self.max_lateral_acceleration = float(max_lateral_acceleration)
        self.design = design
        self.shape = shape
        v_max = np.array([lim.v_max for lim in limits], dtype=float)
        a_max = np.array([lim.a_max for lim in limits], dtype=float)
        j_max = np.array([lim.j_max for lim in limits], dtype=float)
        deltas = np.diff(corners, axis=0)
        lengths = np.linalg.norm(deltas[:, :3], axis=1)
        if np.any(lengths <= 0.0):
            raise BlendError("every segment of a blended path must move the tool point")
        directions = deltas / lengths[:, None]  # 4-D, per metre of x, y, z travel
        # Joint rates per metre along each line, bounding the tool offset's coupling.
        rates = np.abs(directions)
        rates[:, :2] += self.tool_offset * rates[:, 3:4]
        with np.errstate(divide="ignore"):
            cruise = np.min(v_max / rates, axis=1) * design.cruise
            accel = np.min(a_max / rates, axis=1) * design.accel
            jerk = np.min(j_max / rates, axis=1) * design.jerk
        self._a_max, self._j_max = a_max, j_max
        # The corners' curves depend on the design's step only: shared by with_design().
        self._geometry_cache = {} if _geometry_cache is None else _geometry_cache
        key = round(design.step, 12)
        blends = self._geometry_cache.get(key)
        if blends is None:
            blends = [
                self._blend_geometry(
                    index, corners[index + 1], directions[index], directions[index + 1], radius
                )
                for index, radius in enumerate(self.radii)
            ]
            if len(self._geometry_cache) > 64:
                self._geometry_cache.clear()
            self._geometry_cache[key] = blends
        if shape == "quintic":  # the factors are relative to the limits already
            corner_accel, corner_jerk = design.accel, design.jerk
        else:
            corner_accel = min(float(a_max[:3].min()), self.max_lateral_acceleration)
            corner_accel *= design.accel
            corner_jerk = float(j_max[:3].min()) * design.jerk
        # At rest at both ends.
        speeds = [0.0]
        for index, (_, curvature, curvature_rate) in enumerate(blends):
            limit = min(cruise[index], cruise[index + 1])
            if curvature > 0.0:
                limit = min(limit, math.sqrt(corner_accel / curvature))
            if curvature_rate > 0.0:
                limit = min(limit, (corner_jerk / curvature_rate) ** (1.0 / 3.0))
            floor = MIN_CORNER_SHARE * min(cruise[index], cruise[index + 1])
            speeds.append(max(min(limit * design.corner, cruise[index], cruise[index + 1]), floor))
        speeds.append(0.0)
        # Lines between corners: each must reach its end speed from its start speed.
        line_lengths = lengths - np.array([0.0, *self.radii]) - np.array([*self.radii, 0.0])
        # One forward and one backward pass suffice: the backward pass only lowers a start
        # speed to the highest one that can still slow down to the (lower) end speed.
        for leg in range(len(line_lengths)):
            speeds[leg + 1] = min(
                speeds[leg + 1],
                _reachable(speeds[leg], line_lengths[leg], accel[leg], jerk[leg]),
            )
        for leg in reversed(range(len(line_lengths))):
            speeds[leg] = min(
                speeds[leg],
                _reachable(speeds[leg + 1], line_lengths[leg], accel[leg], jerk[leg]),
            )
        self.corner_speeds = tuple(speeds[1:-1])
        self.cruise_speeds = tuple(float(v) for v in cruise)
        pieces: list[Any] = []
        for leg, line_length in enumerate(line_lengths):
            origin = corners[leg] + (self.radii[leg - 1] if leg else 0.0) * directions[leg]
            pieces.extend(
                _line_pieces(
                    origin,
                    directions[leg],
                    float(line_length),
                    speeds[leg],
                    speeds[leg + 1],
                    cruise[leg],
                    accel[leg],
                    jerk[leg],
                )
            )
            if leg < len(blends):
                pieces.append(self._blend_piece(blends[leg][0], speeds[leg + 1]))
        self._pieces = tuple(piece for piece in pieces if piece.duration > 0.0)
        durations = np.array([piece.duration for piece in self._pieces])
        self._starts = np.concatenate([[0.0], np.cumsum(durations)[:-1]])
        #: The design's duration (s): the path at the design's speeds.
        self.tau_total = float(durations.sum())
        #: lam at every join of two pieces (interior), where the jerk may step.
        self.lambda_breakpoints: FloatArray = self._starts[1:] / self.tau_total
        self.lambda_breakpoints.setflags(write=False)

    def _blend_geometry(
        self, index: int, corner: FloatArray, d_in: FloatArray, d_out: FloatArray, radius: float
    ) -> tuple[Any, float, float]:
        """The blend's curve (for _blend_piece) and its largest curvature (1/m) and curvature
        rate (1/m^2, combined with curvature^2 as in the jerk of a constant-speed turn)."""
        t_in = d_in[:3] / np.linalg.norm(d_in[:3])
        t_out = d_out[:3] / np.linalg.norm(d_out[:3])
        turn = math.acos(float(np.clip(np.dot(t_in, t_out), -1.0, 1.0)))
        if turn > MAX_TURN:
            raise BlendError(
                f"the path turns back by {math.degrees(turn):.1f} deg at waypoint {index}: "
                f"a blend there would reverse on itself; give blend radius 0 (stop) there"
            )
        entry = corner - radius * d_in
        exit_ = corner + radius * d_out
        if self.shape == "arc":
            if turn < COLLINEAR_ANGLE:
                return (entry, exit_, d_in, d_out, math.inf, turn), 0.0, 0.0
            big_r = radius / math.tan(0.5 * turn)
            # A curvature step: the jerk is unbounded, whatever the speed.
            return (entry, exit_, d_in, d_out, big_r, turn), 1.0 / big_r, 0.0
        step = self.design.step * radius
        control = np.array(
            [
                entry,
                entry + step * d_in,
                entry + 2.0 * step * d_in,
                exit_ - 2.0 * step * d_out,
                exit_ - step * d_out,
                exit_,
            ]
        )
        coefficients = _BERNSTEIN_TO_MONOMIAL @ control
        # Played at entry speed v the curve's parameter rate is v / (5 step): its pose
        # derivatives are B^(k) (v / 5 step)^k. The returned "curvature" and "rate" are
        # the factors c2, c3 with accel = c2 v^2 and jerk = c3 v^3 at their worst over the
        # axes, each relative to the axis limit (so the corner limit takes A = J = 1).
        t = np.linspace(0.0, 1.0, 401)
        _, b1, b2, b3 = _BezierPiece(coefficients, 1.0).derivatives(t)
        scale = 5.0 * step
        accel_factor = np.max(np.abs(b2) / scale**2 / self._a_max, axis=0).max()
        jerk_factor = np.max(np.abs(b3) / scale**3 / self._j_max, axis=0).max()
        p1, p2 = b1[:, :3], b2[:, :3]
        speed2 = np.einsum("ij,ij->i", p1, p1)
        perp = p2 - (np.einsum("ij,ij->i", p1, p2) / speed2)[:, None] * p1
        lateral = float(np.linalg.norm(perp, axis=1).max()) / scale**2
        accel_factor = max(accel_factor, lateral / self.max_lateral_acceleration)
        return (coefficients, step), float(accel_factor), float(jerk_factor)

    def _blend_piece(self, geometry: Any, speed: float) -> Any:
        if self.shape == "quintic":
            coefficients, step = geometry
            # B'(0) = 5 step d_in per unit t: this span makes it `speed` m/s.
            return _BezierPiece(coefficients, 5.0 * step / speed)
        entry, exit_, d_in, d_out, big_r, turn = geometry
        tangent = d_in[:3] / np.linalg.norm(d_in[:3])
        if math.isinf(big_r):
            normal, length = np.zeros(3), float(np.linalg.norm(exit_[:3] - entry[:3]))
        else:
            out = d_out[:3] / np.linalg.norm(d_out[:3])
            normal = out - np.dot(out, tangent) * tangent
            normal /= np.linalg.norm(normal)
            length = big_r * turn
        duration = length / speed
        # Cubic Hermite for q: q(0) = 0 (relative), q'(0) = v dq_in, q(D) = dq, q'(D).
        rate_in, rate_out = speed * d_in[3], speed * d_out[3]
        dq = float(exit_[3] - entry[3])
        c2 = (3 * dq / duration - 2 * rate_in - rate_out) / duration
        c3 = (rate_in + rate_out - 2 * dq / duration) / duration**2
        return _ArcPiece(
            entry, tangent, normal, big_r, speed, duration, np.array([0.0, rate_in, c2, c3])
        )

    @property
    def key(self) -> tuple[Any, ...]:
        """Everything that defines this path and its designs (not the design itself)."""
        return (
            self.poses.tobytes(),
            self.radii,
            tuple((lim.v_max, lim.a_max, lim.j_max) for lim in self.limits),
            self.tool_offset,
            self.max_lateral_acceleration,
            self.shape,
        )

    # -- what SegmentPlanner / PathTrajectory use ---------------------------------------------

    @property
    def start_pose(self) -> FloatArray:
        """Tool pose at ``lam = 0``."""
        return self.poses[0].copy()

    @property
    def end_pose(self) -> FloatArray:
        """Tool pose at ``lam = 1`` (exactly the last waypoint)."""
        return self.poses[-1].copy()

    @property
    def is_motionless(self) -> bool:
        return False

    def with_design(self, design: BlendDesign) -> BlendedPath:
        """The same geometry timed by another design."""
        return BlendedPath(
            self.poses,
            self.radii,
            self.limits,
            self.tool_offset,
            self.max_lateral_acceleration,
            design,
            self.shape,
            self._geometry_cache,
        )

    def pose_lambda_derivatives(
        self, lam: ArrayLike
    ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        """Tool pose and its first three lam-derivatives; (N, 4) each, or (4,) for scalar."""
        lam_array = np.asarray(lam, dtype=np.float64)
        flat = np.clip(np.atleast_1d(lam_array), 0.0, 1.0)
        tau = flat * self.tau_total
        index = np.clip(
            np.searchsorted(self._starts, tau, side="right") - 1, 0, len(self._pieces) - 1
        )
        outputs = [np.empty((flat.size, 4)) for _ in range(4)]
        order = None
        if flat.size > 1 and np.any(np.diff(index) < 0):
            order = np.argsort(index, kind="stable")
            index, tau = index[order], tau[order]
        # Sorted by piece: each piece is one contiguous slice.
        bounds = np.searchsorted(index, np.arange(len(self._pieces) + 1))
        for k in range(len(self._pieces)):
            lo, hi = int(bounds[k]), int(bounds[k + 1])
            if lo == hi:
                continue
            values = self._pieces[k].derivatives(tau[lo:hi] - self._starts[k])
            for output, value in zip(outputs, values, strict=True):
                output[lo:hi] = value
        if order is not None:
            for output in outputs:
                output[order] = output.copy()
        # The end is exactly the last waypoint (not a round-off from it).
        outputs[0][flat >= 1.0] = self.poses[-1]
        scale = self.tau_total
        outputs[1] *= scale
        outputs[2] *= scale**2
        outputs[3] *= scale**3
        if lam_array.ndim == 0:
            return outputs[0][0], outputs[1][0], outputs[2][0], outputs[3][0]
        return outputs[0], outputs[1], outputs[2], outputs[3]

    def pose(self, lam: ArrayLike) -> FloatArray:
        """Tool pose [x, y, z, q] at ``lam``."""
        return self.pose_lambda_derivatives(lam)[0]

    def joint_lambda_derivatives(
        self, kinematics: GantryKinematics, lam: ArrayLike
    ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        """Joints and their first three lam-derivatives (chain rule through the kinematics)."""
        return kinematics.joint_derivatives(*self.pose_lambda_derivatives(lam))

    def joint_positions(self, kinematics: GantryKinematics, samples: int = 2001) -> FloatArray:
        """Joint positions on a uniform lam grid (position-limit checks)."""
        return kinematics.pose_to_joints(self.pose(np.linspace(0.0, 1.0, samples)))

    def lateral_acceleration_per_lam_rate(self, lam: ArrayLike) -> FloatArray:
        """``|p''_perp|`` of the tool point (x, y, z): its lateral acceleration is this times
        ``lam_dot^2`` (the tangential part of p'' and the lam_ddot term lie along the path)."""
        _, first, second, _ = self.pose_lambda_derivatives(np.atleast_1d(lam))
        return lateral_per_rate(first, second)

    def corner_deviations(self, points: ArrayLike) -> FloatArray:
        """Distance (m) of tool points (N, 3) from the polyline through the poses."""
        return polyline_deviation(points, self.poses[:, :3])


def lateral_per_rate(first: FloatArray, second: FloatArray) -> FloatArray:
    """``|p''_perp|`` (x, y, z) from pose lam-derivatives (N, 4): the tool point's lateral
    acceleration per ``lam_dot^2``."""
    d1, d2 = first[:, :3], second[:, :3]
    speed2 = np.einsum("ij,ij->i", d1, d1)
    along = np.einsum("ij,ij->i", d1, d2)
    with np.errstate(invalid="ignore", divide="ignore"):
        perp = d2 - (along / speed2)[:, None] * d1
    lateral = np.linalg.norm(perp, axis=1)
    return np.where(speed2 > 1e-24, lateral, 0.0)


#: Bisection steps for speeds (m/s): 2^-30 of the bracket, far below anything measurable.
_BISECTIONS = 30


def _reachable(v0: float, length: float, accel: float, jerk: float) -> float:
    """The highest speed (m/s) reachable from ``v0`` within ``length`` m (by symmetry also
    the highest from which ``v0`` can be reached): the root of ``transition distance =
    length``, in closed form. Triangular acceleration (``dv <= A^2 / J``): with
    ``u = sqrt(dv)``, ``u^3 + 2 v0 u = length sqrt(J)`` (Cardano, one real root);
    trapezoidal: ``J dv^2 + (2 v0 J + A^2) dv + 2 v0 A^2 - 2 length A J = 0``."""
    if length <= 0.0:
        return v0
    q = length * math.sqrt(jerk)
    p = 2.0 * v0
    root = math.sqrt(0.25 * q * q + p**3 / 27.0)
    u = _cbrt(0.5 * q + root) + _cbrt(0.5 * q - root)
    delta = u * u
    if delta * jerk > accel * accel:
        b = p * jerk + accel * accel
        c = p * accel * accel - 2.0 * length * accel * jerk
        delta = (-b + math.sqrt(b * b - 4.0 * jerk * c)) / (2.0 * jerk)
    # Never report more than fits (round-off in the roots): back off until it does.
    delta = max(delta, 0.0)
    for _ in range(40):
        if _transition_distance(v0, v0 + delta, accel, jerk) <= length:
            return v0 + delta
        delta *= 1.0 - 1e-9 * 4.0**_  # round-off: a few 1e-16 relative, first tries
    return v0


def _cbrt(x: float) -> float:
    return math.copysign(abs(x) ** (1.0 / 3.0), x)


def _line_pieces(
    origin: FloatArray,
    direction: FloatArray,
    length: float,
    v_start: float,
    v_end: float,
    cruise: float,
    accel: float,
    jerk: float,
) -> list[Any]:
    """Speed changes v_start -> peak -> v_end along a line of ``length`` m, cruising at the
    peak in between; the peak is ``cruise`` if that fits, else the highest that does."""

    def distances(peak: float) -> float:
        return _transition_distance(v_start, peak, accel, jerk) + _transition_distance(
            peak, v_end, accel, jerk
        )

    peak = max(cruise, v_start, v_end)
    if distances(peak) > length:
        low, high = max(v_start, v_end), peak
        for _ in range(_BISECTIONS):
            middle = 0.5 * (low + high)
            if distances(middle) <= length:
                low = middle
            else:
                high = middle
        peak = low
    pieces: list[Any] = []
    travelled = 0.0
    up_time, up_share = _transition_time(peak - v_start, accel, jerk)
    down_time, down_share = _transition_time(v_end - peak, accel, jerk)
    up_distance = 0.5 * (v_start + peak) * up_time
    down_distance = 0.5 * (peak + v_end) * down_time
    if up_time > 0.0:
        pieces.append(_Transition(origin, direction, v_start, peak, up_time, up_share))
        travelled = up_distance
    cruise_distance = length - up_distance - down_distance
    if cruise_distance > 0.0 and peak > 0.0:
        pieces.append(
            _Cruise(origin + travelled * direction, direction, peak, cruise_distance / peak)
        )
        travelled += cruise_distance
    if down_time > 0.0:
        # Ends exactly at the line's end: the last transition starts down_distance before it.
        pieces.append(
            _Transition(
                origin + (length - down_distance) * direction,
                direction,
                peak,
                v_end,
                down_time,
                down_share,
            )
        )
    return pieces


def polyline_deviation(points: ArrayLike, vertices: ArrayLike) -> FloatArray:
    """Distance (m) of each point (N, 3) from the polyline through ``vertices`` (M, 3)."""
    p = np.atleast_2d(np.asarray(points, dtype=np.float64))
    v = np.asarray(vertices, dtype=np.float64)
    best = np.full(len(p), np.inf)
    for a, b in itertools.pairwise(v):
        ab = b - a
        denominator = float(np.dot(ab, ab))
        t = np.zeros(len(p)) if denominator == 0.0 else np.clip((p - a) @ ab / denominator, 0, 1)
        best = np.minimum(best, np.linalg.norm(p - (a + t[:, None] * ab), axis=1))
    return best


class LinearLambda:
    """``lam(t) = t / duration``: a blended path's own design carries the speed changes and
    the rest at both ends, so its parameter runs at a constant rate (a LambdaProfile)."""

    def __init__(self, duration: float) -> None:
        if not (math.isfinite(duration) and duration > 0.0):
            raise ValueError(f"duration must be finite and > 0 s, got {duration}")
        self.duration = float(duration)
        self.breakpoints: tuple[float, ...] = (0.0, self.duration)

    def at_time(self, t: ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray]:
        """``(lam, lam_dot, lam_ddot)`` at times ``t`` (s), clipped to [0, duration]."""
        t_array = np.clip(np.asarray(t, dtype=np.float64), 0.0, self.duration)
        rate = np.full_like(t_array, 1.0 / self.duration)
        return t_array / self.duration, rate, np.zeros_like(t_array)

    def jerk_at(self, t: ArrayLike) -> FloatArray:
        """``lam_dddot`` = 0."""
        return np.zeros_like(np.asarray(t, dtype=np.float64))


@dataclass(frozen=True)
class BlendedPeaks:
    """Peak joint |v|, |a|, |j| (4,) and the tool's lateral acceleration of one design played
    at its own duration ``tau_total`` (s); at duration T they scale by (tau_total / T)^k."""

    path: BlendedPath
    velocity: FloatArray
    acceleration: FloatArray
    jerk: FloatArray
    lateral: float

    def at_duration(self, duration: float) -> tuple[FloatArray, FloatArray, FloatArray, float]:
        """(v, a, j, lateral) peaks when the design is stretched to ``duration`` s."""
        ratio = self.path.tau_total / duration
        return (
            self.velocity * ratio,
            self.acceleration * ratio**2,
            self.jerk * ratio**3,
            self.lateral * ratio**2,
        )

    def shortest_duration(self) -> float:
        """Shortest duration (s, no margin) at which this design keeps every limit."""
        limits = self.path.limits
        v_max = np.array([lim.v_max for lim in limits])
        a_max = np.array([lim.a_max for lim in limits])
        j_max = np.array([lim.j_max for lim in limits])
        ratios = [
            float(np.max(self.velocity / v_max)),
            float(np.sqrt(np.max(self.acceleration / a_max))),
            float(np.cbrt(np.max(self.jerk / j_max))),
        ]
        if math.isfinite(self.path.max_lateral_acceleration):
            ratios.append(math.sqrt(self.lateral / self.path.max_lateral_acceleration))
        return self.path.tau_total * max(ratios)


#: lam samples on either side of each piece join (the jerk may step there).
_JOIN_OFFSET = 1e-12


def blended_peaks(path: BlendedPath, kinematics: GantryKinematics) -> BlendedPeaks:
    """Peaks of ``path`` at its design duration, sampled on :data:`UNIFORM_SAMPLES` uniform
    lam values, :data:`PIECE_SAMPLES` in every piece and both sides of every piece join
    (each side by :data:`_JOIN_OFFSET`, since the join's own lam may fall either side), then
    refined: :data:`REFINE_SAMPLES` more across the two grid intervals around every sampled
    maximum (per joint and quantity, and the lateral acceleration).

    Within a piece the joint derivatives are smooth (polynomials, and sines of the tool
    offset's Q turn). Without the refinement the sampled maxima read up to 0.8 % low on
    jerk and 0.55 % on acceleration (test_blending's dense check on fuzz geometries); with
    it they are within 3e-4 of a 2,000,001-sample lam grid. The planner's 0.5 % duration
    margin (1 % on acceleration, 1.5 % on jerk) covers the rest, and the fuzz checks every
    plan at 1 kHz."""
    joins = path.lambda_breakpoints
    edges = np.concatenate([[0.0], joins, [1.0]])
    within = np.linspace(0.0, 1.0, PIECE_SAMPLES)
    lam = np.unique(
        np.concatenate(
            [
                np.linspace(0.0, 1.0, UNIFORM_SAMPLES),
                (edges[:-1, None] + within[None, :] * np.diff(edges)[:, None]).ravel(),
                # Both sides of every join, explicitly: lam = join itself maps to tau just
                # below the piece's start by round-off, i.e. into the earlier piece, so the
                # later piece's first value (where a corner's jerk peaks) needs its own sample.
                np.clip(joins - _JOIN_OFFSET, 0.0, 1.0),
                np.clip(joins + _JOIN_OFFSET, 0.0, 1.0),
            ]
        )
    )
    magnitudes = _peak_magnitudes(path, kinematics, lam)
    # Refine across the two grid intervals next to each sampled maximum: exact values, so
    # an interval that spans a join just samples both pieces.
    centres = np.unique(np.argmax(magnitudes, axis=0))
    low = lam[np.maximum(centres - 1, 0)]
    high = lam[np.minimum(centres + 1, len(lam) - 1)]
    fractions = np.linspace(0.0, 1.0, REFINE_SAMPLES + 1)
    extra = (low[:, None] + fractions[None, :] * (high - low)[:, None]).ravel()
    peak = np.maximum(magnitudes.max(axis=0), _peak_magnitudes(path, kinematics, extra).max(axis=0))
    tau = path.tau_total
    return BlendedPeaks(
        path=path,
        velocity=peak[0:4] / tau,
        acceleration=peak[4:8] / tau**2,
        jerk=peak[8:12] / tau**3,
        lateral=float(peak[12]) / tau**2,
    )


def _peak_magnitudes(
    path: BlendedPath, kinematics: GantryKinematics, lam: FloatArray
) -> FloatArray:
    """(N, 13): |g1|, |g2|, |g3| per joint (per lam^k) and the lateral per lam_dot^2."""
    pose = path.pose_lambda_derivatives(lam)
    _, g1, g2, g3 = kinematics.joint_derivatives(*pose)
    lateral = lateral_per_rate(pose[1], pose[2])
    return np.concatenate([np.abs(g1), np.abs(g2), np.abs(g3), lateral[:, None]], axis=1)


#: Compass search over the design: first step and last step (factors on each scale), and
#: the evaluation budget.
_DESIGN_FIRST_STEP = 1.4
_DESIGN_LAST_STEP = 1.02
_DESIGN_MAX_EVALUATIONS = 16


class BlendPlanner:
    """Designs of one blended path: their peaks (cached), the fastest and the smoothest.

    ``margin`` is the planner's duration margin (cartesian.DURATION_MARGIN): a design is
    feasible at ``T`` when its sampled shortest duration times the margin is at most ``T``.
    """

    def __init__(self, path: BlendedPath, kinematics: GantryKinematics, margin: float) -> None:
        self.path = path
        self.kinematics = kinematics
        self.margin = margin
        self._cache: dict[tuple[float, ...], BlendedPeaks] = {}
        self._fastest: BlendedPeaks | None = None
        self._a_max = np.array([lim.a_max for lim in path.limits])

    def peaks(self, design: BlendDesign) -> BlendedPeaks:
        key = tuple(round(float(v), 12) for v in design.as_array())
        cached = self._cache.get(key)
        if cached is None:
            cached = blended_peaks(self.path.with_design(design), self.kinematics)
            if len(self._cache) > 512:
                self._cache.clear()
            self._cache[key] = cached
        return cached

    def _search(self, start: FloatArray, cost: Any) -> FloatArray:
        point = np.clip(start, DESIGN_BOUNDS[:, 0], DESIGN_BOUNDS[:, 1])
        best = cost(point)
        step = _DESIGN_FIRST_STEP
        evaluations = 1
        while step > _DESIGN_LAST_STEP and evaluations < _DESIGN_MAX_EVALUATIONS:
            improved = False
            for axis in range(len(point)):
                for factor in (step, 1.0 / step):
                    candidate = point.copy()
                    candidate[axis] = np.clip(candidate[axis] * factor, *DESIGN_BOUNDS[axis])
                    if candidate[axis] == point[axis]:
                        continue
                    value = cost(candidate)
                    evaluations += 1
                    if value < best:
                        best, point, improved = value, candidate, True
                        break
                if improved:
                    break
            if not improved:
                step = math.sqrt(step)
        return point

    def fastest(self) -> BlendedPeaks:
        """The design with the shortest duration (compass search from the default)."""
        if self._fastest is None:
            point = self._search(
                BlendDesign().as_array(),
                lambda x: self.peaks(BlendDesign.from_array(x)).shortest_duration(),
            )
            self._fastest = self.peaks(BlendDesign.from_array(point))
        return self._fastest

    def shortest_duration(self) -> float:
        """Shortest plannable duration (s), margin included."""
        return self.fastest().shortest_duration() * self.margin

    def default_shortest_duration(self) -> float:
        """Shortest duration (s, margin included) of the default design (no search)."""
        return self.peaks(BlendDesign()).shortest_duration() * self.margin

    def fits(self, peaks: BlendedPeaks, duration: float) -> bool:
        return peaks.shortest_duration() * self.margin <= duration * (1.0 + 1e-12)

    def peak_acceleration_ratio(self, peaks: BlendedPeaks, duration: float) -> float:
        return float(np.max(peaks.at_duration(duration)[1] / self._a_max))

    def smoothest(self, duration: float) -> BlendedPeaks:
        """The feasible design with the least largest normalised peak |a| at ``duration``
        (compass search from the default design, or from the fastest if that is too slow)."""
        start = self.peaks(BlendDesign())
        if not self.fits(start, duration):
            start = self.fastest()

        def cost(x: FloatArray) -> float:
            peaks = self.peaks(BlendDesign.from_array(x))
            if not self.fits(peaks, duration):
                return math.inf
            return self.peak_acceleration_ratio(peaks, duration)

        point = self._search(start.path.design.as_array(), cost)
        chosen = self.peaks(BlendDesign.from_array(point))
        return chosen if self.fits(chosen, duration) else self.fastest()
