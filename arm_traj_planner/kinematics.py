"""Kinematics of the 4-axis gantry arm: X, Y, Z prismatic (m) and Q revolute about world z (rad).

The tool point sits ``tool_offset`` metres from the Q axis along the tool's local x axis, which
is the world x axis rotated by ``q`` about world z. So, with joints ``(jx, jy, jz, jq)``, the
tool pose ``(x, y, z, q)`` is::

    x = jx + offset cos(jq),   y = jy + offset sin(jq),   z = jz,   q = jq

and the inverse is exact in closed form. Poses and joints are arrays with a trailing axis of 4
(``[x, y, z, q]`` in m, m, m, rad); all functions are vectorised over leading axes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "JOINT_NAMES",
    "NUM_JOINTS",
    "GantryKinematics",
    "JointLimitError",
    "JointLimits",
    "LimitViolation",
]

FloatArray = NDArray[np.float64]

#: Joint order used throughout the package.
JOINT_NAMES: tuple[str, ...] = ("x", "y", "z", "q")
NUM_JOINTS = 4


def _as_quad(values: ArrayLike, name: str) -> FloatArray:
    """``values`` as a float array with trailing axis 4."""
    array = np.asarray(values, dtype=np.float64)
    if array.ndim == 0 or array.shape[-1] != NUM_JOINTS:
        raise ValueError(f"{name} must have a trailing axis of {NUM_JOINTS}, got {array.shape}")
    return array


@dataclass(frozen=True)
class GantryKinematics:
    """Forward/inverse kinematics; the tool point sits ``tool_offset`` (m) off the Q axis."""

    tool_offset: float = 0.0

    def __post_init__(self) -> None:
        if not (math.isfinite(self.tool_offset) and self.tool_offset >= 0.0):
            raise ValueError(f"tool_offset must be finite and >= 0 m, got {self.tool_offset}")

    def joints_to_pose(self, joints: ArrayLike) -> FloatArray:
        """Tool pose ``[x, y, z, q]`` (m, m, m, rad) from joints (..., 4)."""
        joint_array = _as_quad(joints, "joints")
        pose = joint_array.copy()
        q = joint_array[..., 3]
        pose[..., 0] += self.tool_offset * np.cos(q)
        pose[..., 1] += self.tool_offset * np.sin(q)
        return pose

    def pose_to_joints(self, pose: ArrayLike) -> FloatArray:
        """Joints ``[jx, jy, jz, jq]`` (m, m, m, rad) from tool pose (..., 4)."""
        pose_array = _as_quad(pose, "pose")
        joints = pose_array.copy()
        q = pose_array[..., 3]
        joints[..., 0] -= self.tool_offset * np.cos(q)
        joints[..., 1] -= self.tool_offset * np.sin(q)
        return joints

    def joint_derivatives(
        self,
        pose: ArrayLike,
        pose_d1: ArrayLike,
        pose_d2: ArrayLike,
        pose_d3: ArrayLike,
    ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        """Joints and their first three derivatives from the tool pose and its derivatives.

        The derivatives may be with respect to any scalar parameter (``lam`` or time ``t``):
        the inverse kinematics is a pointwise map, so the chain rule has the same form. With
        ``c = cos q``, ``s = sin q``, ``d = tool_offset`` and primes for the parameter::

            jx'   = x'   + d s q'
            jx''  = x''  + d (c q'^2 + s q'')
            jx''' = x''' + d (-s q'^3 + 3 c q' q'' + s q''')
            jy'   = y'   - d c q'
            jy''  = y''  + d (s q'^2 - c q'')
            jy''' = y''' + d (c q'^3 + 3 s q' q'' - c q''')

        and ``jz = z``, ``jq = q`` with their derivatives unchanged. All inputs are (..., 4).
        """
        pose_array = _as_quad(pose, "pose")
        first = _as_quad(pose_d1, "pose_d1").copy()
        second = _as_quad(pose_d2, "pose_d2").copy()
        third = _as_quad(pose_d3, "pose_d3").copy()
        joints = self.pose_to_joints(pose_array)
        d = self.tool_offset
        if d == 0.0:
            return joints, first, second, third
        q = pose_array[..., 3]
        q1 = first[..., 3]
        q2 = second[..., 3]
        q3 = third[..., 3]
        c = np.cos(q)
        s = np.sin(q)
        first[..., 0] += d * s * q1
        first[..., 1] -= d * c * q1
        second[..., 0] += d * (c * q1**2 + s * q2)
        second[..., 1] += d * (s * q1**2 - c * q2)
        third[..., 0] += d * (-s * q1**3 + 3.0 * c * q1 * q2 + s * q3)
        third[..., 1] += d * (c * q1**3 + 3.0 * s * q1 * q2 - c * q3)
        return joints, first, second, third


POSITION_TOLERANCE = 1e-9  # m or rad, as the planner's own check of start and goal


@dataclass(frozen=True)
class LimitViolation:
    """First sample outside the joint position limits."""

    index: int
    """Row of the offending sample in the checked array."""
    joint: str
    """Name of the offending joint (one of :data:`JOINT_NAMES`)."""
    value: float
    """The offending joint position (m or rad)."""

    @property
    def joint_index(self) -> int:
        """Column of the offending joint (0..3)."""
        return JOINT_NAMES.index(self.joint)

    def as_tuple(self) -> tuple[int, str, float]:
        """``(index, joint, value)``."""
        return (self.index, self.joint, self.value)


class JointLimitError(ValueError):
    """A path leaves the joint position limits; ``violation`` says where."""

    def __init__(
        self, violation: LimitViolation, lower: float, upper: float, where: str = ""
    ) -> None:
        self.violation = violation
        super().__init__(
            f"{where}joint {violation.joint} = {violation.value:.6g} is outside "
            f"[{lower:.6g}, {upper:.6g}] at sample {violation.index}"
        )


@dataclass(frozen=True, init=False, eq=False)
class JointLimits:
    """Joint position limits ``lower <= joint <= upper`` (m, m, m, rad), each shape (4,)."""

    lower: FloatArray
    upper: FloatArray

    def __init__(self, lower: ArrayLike, upper: ArrayLike) -> None:
        lower_array = np.array(lower, dtype=np.float64)
        upper_array = np.array(upper, dtype=np.float64)
        if lower_array.shape != (NUM_JOINTS,) or upper_array.shape != (NUM_JOINTS,):
            raise ValueError(
                "lower and upper must have shape (4,), got "
                f"{lower_array.shape}, {upper_array.shape}"
            )
        if np.any(np.isnan(lower_array) | np.isnan(upper_array) | (lower_array > upper_array)):
            raise ValueError(
                f"need lower <= upper, got {lower_array.tolist()} and {upper_array.tolist()}"
            )
        lower_array.setflags(write=False)
        upper_array.setflags(write=False)
        # Frozen: assign through object.__setattr__ after validating and copying.
        object.__setattr__(self, "lower", lower_array)
        object.__setattr__(self, "upper", upper_array)

    def check_path(
        self, joint_positions: ArrayLike, tolerance: float = POSITION_TOLERANCE
    ) -> LimitViolation | None:
        """First sample (in row order) of ``joint_positions`` (N, 4) outside the limits, or None.

        Within a row the lowest joint column is reported first. Non-finite values count as
        violations. ``tolerance`` (m or rad) absorbs round-off: an arc ending exactly on a
        limit evaluates a few 1e-17 beyond it.
        """
        positions = _as_quad(joint_positions, "joint_positions").reshape(-1, NUM_JOINTS)
        outside = ~((positions >= self.lower - tolerance) & (positions <= self.upper + tolerance))
        rows = np.flatnonzero(outside.any(axis=1))
        if rows.size == 0:
            return None
        row = int(rows[0])
        column = int(np.flatnonzero(outside[row])[0])
        return LimitViolation(
            index=row, joint=JOINT_NAMES[column], value=float(positions[row, column])
        )

    def require_within(self, joint_positions: ArrayLike, where: str = "") -> None:
        """Raise :class:`JointLimitError` on the first sample outside the limits.

        ``where`` prefixes the error message (e.g. ``"segment 2: "``).
        """
        violation = self.check_path(joint_positions)
        if violation is not None:
            column = violation.joint_index
            raise JointLimitError(
                violation, float(self.lower[column]), float(self.upper[column]), where
            )
