"""Cartesian tool-point paths parameterised by a normalised factor ``lam`` in [0, 1].

Implements the two interpolation primitives of Wu et al. 2024, section 2.2:

* :class:`LinePath` -- straight line, Eq. (1)-(2): ``p(lam) = P1 + lam (P2 - P1)``.
* :class:`ArcPath` -- circular arc through three points, Eq. (3)-(8): plane, centre ``P0`` and
  radius ``r``, a relative frame with x along ``P0 -> P1`` and z along ``P1P2 x P2P3``, the end
  angle ``theta`` with the ``2 pi`` branch of Eq. (7), and points by Eq. (8).

Both paths give exact analytic derivatives with respect to ``lam`` up to third order, which the
path-parameter trajectory (``cartesian.py``) turns into joint velocities, accelerations and
jerks by the chain rule. Positions are in metres; derivatives w.r.t. ``lam`` are in m (per unit
``lam``, per unit ``lam`` squared, ...).

Shapes: every method takes ``lam`` as a scalar or an array of shape ``(N,)`` and returns
arrays of shape ``(3,)`` or ``(N, 3)`` respectively.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "COINCIDENT_TOLERANCE_M",
    "COLLINEAR_HEIGHT_M",
    "COLLINEAR_RELATIVE",
    "ArcPath",
    "LinePath",
    "Path",
    "PathError",
]

FloatArray = NDArray[np.float64]

#: Two points closer than this (m) are treated as the same point by :meth:`ArcPath.through`.
COINCIDENT_TOLERANCE_M = 1e-9

#: Three points are collinear when the triangle's smallest height (the height onto its longest
#: side, m) is below ``max(COLLINEAR_HEIGHT_M, COLLINEAR_RELATIVE * longest_side)``. The
#: absolute part is a nanometre -- far below any machine resolution -- and the relative part
#: (the sine of the flattest angle, roughly) keeps the test meaningful for large coordinates,
#: where 1 nm would be below the floating-point resolution of the inputs themselves.
COLLINEAR_HEIGHT_M = 1e-9
COLLINEAR_RELATIVE = 1e-9


class PathError(ValueError):
    """A path cannot be built from the given points; the message says what is wrong."""


@runtime_checkable
class Path(Protocol):
    """A tool-point path ``p(lam)`` in metres for ``lam`` in [0, 1]."""

    @property
    def length(self) -> float:
        """Path length in metres."""
        ...

    @property
    def start_point(self) -> FloatArray:
        """``p(0)``, shape (3,), m."""
        ...

    @property
    def end_point(self) -> FloatArray:
        """``p(1)``, shape (3,), m."""
        ...

    def point(self, lam: ArrayLike) -> FloatArray:
        """Tool point at ``lam``: shape (3,) for scalar ``lam``, (N, 3) for (N,) ``lam``; m."""
        ...

    def derivatives(self, lam: ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        """``(p, dp/dlam, d2p/dlam2, d3p/dlam3)``, each shaped like :meth:`point`; m."""
        ...


def _as_point(value: ArrayLike, name: str) -> FloatArray:
    """Validate and copy a 3-D point (m)."""
    point = np.array(value, dtype=np.float64)
    if point.shape != (3,):
        raise PathError(f"{name} must have shape (3,), got {point.shape}")
    if not np.all(np.isfinite(point)):
        raise PathError(f"{name} must be finite, got {point.tolist()}")
    point.setflags(write=False)
    return point


def _as_lambda(lam: ArrayLike) -> FloatArray:
    """``lam`` as a float array of shape () or (N,)."""
    lam_array = np.asarray(lam, dtype=np.float64)
    if lam_array.ndim > 1:
        raise ValueError(f"lam must be a scalar or a 1-D array, got shape {lam_array.shape}")
    return lam_array


@dataclass(frozen=True, init=False, eq=False)
class LinePath:
    """Straight line from ``start`` to ``end`` (m), Eq. (1)-(2) of Wu et al. 2024.

    A zero-length line (``start == end``) is allowed on purpose: combined with a Q turn in a
    ``CartesianSegment`` it describes a pure rotation of the tool about the Q axis.
    """

    start: FloatArray
    end: FloatArray

    def __init__(self, start: ArrayLike, end: ArrayLike) -> None:
        # Frozen: assign through object.__setattr__ after validating and copying.
        object.__setattr__(self, "start", _as_point(start, "line start"))
        object.__setattr__(self, "end", _as_point(end, "line end"))

    @property
    def length(self) -> float:
        """Straight-line distance ``s`` of Eq. (1), m."""
        return float(np.linalg.norm(self.end - self.start))

    @property
    def start_point(self) -> FloatArray:
        """``p(0)``, m."""
        return self.start

    @property
    def end_point(self) -> FloatArray:
        """``p(1)``, m."""
        return self.end

    def point(self, lam: ArrayLike) -> FloatArray:
        """Eq. (2): ``start + lam (end - start)``; (3,) or (N, 3), m."""
        lam_array = _as_lambda(lam)
        return self.start + lam_array[..., None] * (self.end - self.start)

    def derivatives(self, lam: ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        """``(p, dp, ddp, dddp)`` w.r.t. ``lam``; the line is affine so ``ddp = dddp = 0``."""
        lam_array = _as_lambda(lam)
        shape = (*lam_array.shape, 3)
        position = self.point(lam_array)
        first = np.broadcast_to(self.end - self.start, shape).copy()
        zeros = np.zeros(shape)
        return position, first, zeros, zeros.copy()


@dataclass(frozen=True, eq=False)
class ArcPath:
    """Circular arc of Wu et al. 2024, Eq. (3)-(8); build it with :meth:`ArcPath.through`.

    The relative frame has its origin at the centre ``centre`` (``P0``), x axis ``n`` pointing
    to the start point, z axis ``a`` = unit(``P1P2 x P2P3``) and y axis ``o = a x n``. The arc
    turns by ``theta`` (rad, in (0, 2 pi)) positively about ``a``:
    ``p(lam) = P0 + r (cos(lam theta) n + sin(lam theta) o)`` (Eq. 8).
    """

    centre: FloatArray
    radius: float
    n: FloatArray
    o: FloatArray
    a: FloatArray
    theta: float
    start: FloatArray
    via: FloatArray
    end: FloatArray
    via_parameter: float
    _transform: FloatArray = field(repr=False, compare=False)

    @classmethod
    def through(cls, p1: ArrayLike, via: ArrayLike, p3: ArrayLike) -> ArcPath:
        """Arc from ``p1`` through ``via`` to ``p3`` (m), by the paper's construction.

        Raises :class:`PathError` when two points coincide (closer than
        :data:`COINCIDENT_TOLERANCE_M`) or the three are collinear (see
        :data:`COLLINEAR_HEIGHT_M`). Near-collinear points above that threshold give a correct
        (huge-radius) arc: rounding in its points is about ``r * theta * eps``, e.g. 1e-22 m
        for via 1 um off the middle of a 0.4 m chord (r = 2e4 m, theta = 2e-5 rad). If via lies
        on the far side of P3, the arc is nearly the whole huge circle (theta close to 2 pi,
        kilometres long for the same 1 um) and its points are only good to ~1e-11 m; such a
        path is geometrically right but leaves any workspace, which the joint position limits
        catch.

        The arc passes through ``via``: the z axis ``a`` is the normal of the triangle
        ``P1, P2, P3`` oriented so that the triangle is anticlockwise about ``a``, and three
        points of a circle in anticlockwise order meet the circle in that order going
        anticlockwise from ``P1``. Taking ``theta`` on the ``[0, 2 pi)`` branch of Eq. (7)
        therefore puts ``via`` at an angle strictly between 0 and ``theta``. This is checked
        numerically here and exposed as :attr:`via_parameter` (the ``lam`` at which the arc
        passes through ``via``).
        """
        start = _as_point(p1, "arc start P1")
        mid = _as_point(via, "arc via P2")
        end = _as_point(p3, "arc end P3")

        for first, second, message in (
            (start, mid, "via coincides with start"),
            (mid, end, "via coincides with end"),
            (start, end, "start coincides with end (a full circle needs two arcs)"),
        ):
            if np.linalg.norm(second - first) < COINCIDENT_TOLERANCE_M:
                raise PathError(f"{message}: {first.tolist()} vs {second.tolist()}")

        to_via = mid - start
        to_end = end - start
        normal = np.cross(to_via, to_end)
        twice_area = float(np.linalg.norm(normal))
        longest_side = max(
            float(np.linalg.norm(to_via)),
            float(np.linalg.norm(to_end)),
            float(np.linalg.norm(end - mid)),
        )
        # The smallest height of the triangle is the one onto its longest side.
        smallest_height = twice_area / longest_side
        if smallest_height < max(COLLINEAR_HEIGHT_M, COLLINEAR_RELATIVE * longest_side):
            raise PathError(
                "arc points are collinear (P1, via, P3): the triangle's height is "
                f"{smallest_height:.3e} m for a longest side of {longest_side:.3e} m"
            )

        # Step 1 (Eq. 3): the plane A x + B y + C z + D = 0 has normal (A, B, C) = normal, and
        # the centre is the triangle's circumcentre in that plane. The closed form below solves
        # the paper's three linear equations (equidistance from P1, P2, P3 plus the plane).
        centre_offset = np.cross(
            float(np.dot(to_via, to_via)) * to_end - float(np.dot(to_end, to_end)) * to_via,
            normal,
        ) / (2.0 * twice_area**2)
        centre = start + centre_offset
        radius = float(np.linalg.norm(centre_offset))

        # Step 2 (Eq. 4-5): relative frame. P1P2 x P2P3 equals (P2 - P1) x (P3 - P1) = normal.
        x_axis = -centre_offset / radius
        z_axis = normal / twice_area
        y_axis = np.cross(z_axis, x_axis)
        transform = np.eye(4)
        transform[:3, 0] = x_axis
        transform[:3, 1] = y_axis
        transform[:3, 2] = z_axis
        transform[:3, 3] = centre

        # Step 3 (Eq. 6-7): end angle in the relative frame, on the [0, 2 pi) branch.
        theta = _relative_angle(end, centre, x_axis, y_axis)
        via_angle = _relative_angle(mid, centre, x_axis, y_axis)
        if not 0.0 < via_angle < theta:
            raise PathError(
                f"arc construction failed: via angle {via_angle:.6g} rad is not inside "
                f"(0, {theta:.6g}) rad (points too close to degenerate)"
            )

        for vector in (x_axis, y_axis, z_axis, transform):
            vector.setflags(write=False)
        return cls(
            centre=centre,
            radius=radius,
            n=x_axis,
            o=y_axis,
            a=z_axis,
            theta=theta,
            start=start,
            via=mid,
            end=end,
            via_parameter=via_angle / theta,
            _transform=transform,
        )

    @property
    def transform(self) -> FloatArray:
        """Homogeneous transform ``T = [n o a p; 0 0 0 1]`` (Eq. 5), relative -> absolute."""
        return self._transform

    def to_relative(self, points: ArrayLike) -> FloatArray:
        """Eq. (6): absolute points (..., 3) in m expressed in the arc's relative frame."""
        points_array = np.asarray(points, dtype=np.float64)
        rotation = self._transform[:3, :3]
        return (points_array - self.centre) @ rotation

    @property
    def length(self) -> float:
        """Arc length ``r theta``, m."""
        return self.radius * self.theta

    @property
    def start_point(self) -> FloatArray:
        """``p(0)``, m."""
        return self.start

    @property
    def end_point(self) -> FloatArray:
        """``p(1)``, m."""
        return self.end

    def point(self, lam: ArrayLike) -> FloatArray:
        """Eq. (8): ``P0 + r (cos(lam theta) n + sin(lam theta) o)``; (3,) or (N, 3), m."""
        return self.derivatives(lam)[0]

    def derivatives(self, lam: ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        """``(p, dp, ddp, dddp)`` w.r.t. ``lam``: ``p`` by Eq. (8), then analytically.

        ``dp = r theta (-sin n + cos o)`` (tangent), ``ddp = -r theta^2 (cos n + sin o)``
        (centripetal) and ``dddp = r theta^3 (sin n - cos o)``.

        The position is evaluated as ``P1 + r ((cos - 1) n + sin o)`` with
        ``cos - 1 = -2 sin^2(phi / 2)``, which equals Eq. (8) because ``P0 + r n = P1`` but
        does not cancel ``P0`` against ``r n``: for a huge near-collinear arc (say r = 1e5 m)
        Eq. (8) taken literally would lose ``r * eps`` ~ 1e-11 m or more to rounding.
        """
        lam_array = _as_lambda(lam)
        angle = lam_array[..., None] * self.theta
        cos_angle = np.cos(angle)
        sin_angle = np.sin(angle)
        cos_minus_one = -2.0 * np.sin(0.5 * angle) ** 2
        r = self.radius
        theta = self.theta
        position = self.start + r * (cos_minus_one * self.n + sin_angle * self.o)
        first = r * theta * (-sin_angle * self.n + cos_angle * self.o)
        second = -r * theta**2 * (cos_angle * self.n + sin_angle * self.o)
        third = r * theta**3 * (sin_angle * self.n - cos_angle * self.o)
        return position, first, second, third


def _relative_angle(
    point: FloatArray, centre: FloatArray, x_axis: FloatArray, y_axis: FloatArray
) -> float:
    """Eq. (7): angle (rad) of ``point`` in the relative frame, on the [0, 2 pi) branch."""
    relative = point - centre
    x_rel = float(np.dot(relative, x_axis))
    y_rel = float(np.dot(relative, y_axis))
    angle = math.atan2(y_rel, x_rel)
    if y_rel < 0.0:
        angle += 2.0 * math.pi
    return angle
