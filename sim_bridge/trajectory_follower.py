"""Follow a JointTrajectory the way ros2_control's joint_trajectory_controller does, without ROS.

:func:`validate` applies JTC's acceptance rules to a trajectory given as plain arrays (the ROS
node converts the message); :class:`TrajectoryFollower` turns an accepted one into a reference
(position, velocity, acceleration) at any time. Between points it interpolates with a quintic
Hermite spline when positions, velocities and accelerations are all given (JTC's spline),
cubic with positions and velocities, linear with positions only. Before the first point it
interpolates from the state the arm had when the trajectory arrived; after the last one it
holds the last position at rest. A new trajectory replaces the running one from the arm's
current reference, so the switch is continuous (JTC's behaviour).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]
FINAL_VELOCITY_TOLERANCE = 1e-6  # m/s or rad/s


class TrajectoryRejected(ValueError):
    """The trajectory breaks one of JTC's rules; the message says which."""


@dataclass(frozen=True)
class TrajectoryPoints:
    """A trajectory in the arm's joint order. times: (N,) s from the start; positions (N, J);
    velocities and accelerations (N, J) or None when the message left them empty."""

    times: FloatArray
    positions: FloatArray
    velocities: FloatArray | None
    accelerations: FloatArray | None


def validate(
    known_joints: Sequence[str],
    joint_names: Sequence[str],
    times: Sequence[float],
    positions: Sequence[Sequence[float]],
    velocities: Sequence[Sequence[float]],
    accelerations: Sequence[Sequence[float]],
    position_min: Sequence[float] | None = None,
    position_max: Sequence[float] | None = None,
) -> TrajectoryPoints:
    """Check a trajectory like JTC and reorder it into ``known_joints`` order.

    Rules: every known joint named once and nothing else; at least one point; strictly
    increasing non-negative times; every positions array the size of joint_names, velocities
    and accelerations empty or that size; all values finite; final velocity 0 when given;
    positions within the limits when given. Raises TrajectoryRejected naming the rule.
    """
    names = list(joint_names)
    if len(set(names)) != len(names):
        raise TrajectoryRejected(f"joint_names has duplicates: {names}")
    unknown = [name for name in names if name not in known_joints]
    if unknown:
        raise TrajectoryRejected(f"unknown joint(s) {unknown}; this arm has {list(known_joints)}")
    missing = [name for name in known_joints if name not in names]
    if missing:
        raise TrajectoryRejected(f"joint(s) {missing} missing: partial goals are not accepted")
    if len(times) == 0:
        raise TrajectoryRejected("the trajectory has no points")
    time_array = np.asarray(times, dtype=float)
    if not np.all(np.isfinite(time_array)) or time_array[0] < 0.0:
        raise TrajectoryRejected("time_from_start must be finite and non-negative")
    if np.any(np.diff(time_array) <= 0.0):
        index = int(np.flatnonzero(np.diff(time_array) <= 0.0)[0]) + 1
        raise TrajectoryRejected(
            f"time_from_start must increase strictly: point {index} is at {time_array[index]} s, "
            f"not after {time_array[index - 1]} s"
        )
    order = [names.index(name) for name in known_joints]

    def table(label: str, rows: Sequence[Sequence[float]], required: bool) -> FloatArray | None:
        sizes = {len(row) for row in rows}
        if not required and sizes <= {0}:
            return None
        if sizes != {len(names)}:
            bad = next(i for i, row in enumerate(rows) if len(row) != len(names))
            raise TrajectoryRejected(
                f"point {bad} has {len(rows[bad])} {label}, expected {len(names)} (one per joint)"
            )
        array = np.asarray(rows, dtype=float)[:, order]
        if not np.all(np.isfinite(array)):
            raise TrajectoryRejected(f"{label} must be finite")
        return array

    position_table = table("positions", positions, required=True)
    assert position_table is not None
    velocity_table = table("velocities", velocities, required=False)
    acceleration_table = table("accelerations", accelerations, required=False)
    if velocity_table is not None and np.any(np.abs(velocity_table[-1]) > FINAL_VELOCITY_TOLERANCE):
        raise TrajectoryRejected(
            f"final velocity must be 0, got {velocity_table[-1].tolist()}: the arm must stop"
        )
    if position_min is not None and position_max is not None:
        low, high = np.asarray(position_min), np.asarray(position_max)
        outside = np.argwhere((position_table < low - 1e-9) | (position_table > high + 1e-9))
        if outside.size:
            point, joint = (int(v) for v in outside[0])
            raise TrajectoryRejected(
                f"point {point}: {known_joints[joint]} = {position_table[point, joint]:.6g} is "
                f"outside [{low[joint]:.6g}, {high[joint]:.6g}]"
            )
    return TrajectoryPoints(time_array, position_table, velocity_table, acceleration_table)


def _quintic_coefficients(
    durations: FloatArray,
    start: tuple[FloatArray, FloatArray, FloatArray],
    end: tuple[FloatArray, FloatArray, FloatArray],
) -> FloatArray:
    """(segments, 6, joints) coefficients c0..c5 of each segment's quintic Hermite: position
    c0 + c1 s + ... + c5 s^5 matching p, v, a at both ends of a segment lasting T (s);
    zero-length segments get zeros (they are never used)."""
    p0, v0, a0 = start
    p1, v1, a1 = end
    T = np.where(durations > 0.0, durations, 1.0)[:, None]
    c0, c1, c2 = p0, v0, a0 / 2.0
    c3 = (20 * (p1 - p0) - (8 * v1 + 12 * v0) * T - (3 * a0 - a1) * T**2) / (2 * T**3)
    c4 = (30 * (p0 - p1) + (14 * v1 + 16 * v0) * T + (3 * a0 - 2 * a1) * T**2) / (2 * T**4)
    c5 = (12 * (p1 - p0) - 6 * (v1 + v0) * T - (a0 - a1) * T**2) / (2 * T**5)
    coefficients = np.stack([c0, c1, c2, c3, c4, c5], axis=1)
    coefficients[durations <= 0.0] = 0.0
    return coefficients


class TrajectoryFollower:
    """Reference generator for one accepted trajectory, started at ``start_time`` (s, sim clock)
    from the arm's reference ``initial`` = (position, velocity, acceleration) at that time."""

    def __init__(
        self,
        points: TrajectoryPoints,
        start_time: float,
        initial: tuple[FloatArray, FloatArray, FloatArray],
    ) -> None:
        self.points = points
        self.start_time = start_time
        joints = points.positions.shape[1]
        zeros = np.zeros((len(points.times), joints))
        self._velocities = points.velocities if points.velocities is not None else None
        self._accelerations = points.accelerations if points.accelerations is not None else None
        self._knot_times = np.concatenate([[0.0], points.times])
        self._knot_positions = np.vstack([initial[0], points.positions])
        self._knot_velocities = np.vstack(
            [initial[1], points.velocities if points.velocities is not None else zeros]
        )
        self._knot_accelerations = np.vstack(
            [initial[2], points.accelerations if points.accelerations is not None else zeros]
        )
        # Points given without velocities: JTC interpolates linearly; do so, with zero v/a.
        self._linear = points.velocities is None
        # The quintic of every segment, computed once: the physics loop asks for a reference
        # every step (1 kHz), and rebuilding the coefficients each time cost a third of it.
        self._coefficients = _quintic_coefficients(
            np.diff(self._knot_times),
            (self._knot_positions[:-1], self._knot_velocities[:-1], self._knot_accelerations[:-1]),
            (self._knot_positions[1:], self._knot_velocities[1:], self._knot_accelerations[1:]),
        )

    @property
    def end_time(self) -> float:
        """Sim time (s) at which the last point is reached."""
        return self.start_time + float(self.points.times[-1])

    def finished(self, now: float) -> bool:
        return now >= self.end_time

    def reference(self, now: float) -> tuple[FloatArray, FloatArray, FloatArray]:
        """(position, velocity, acceleration) the arm should have at sim time ``now`` (s)."""
        elapsed = now - self.start_time
        times = self._knot_times
        if elapsed <= 0.0:
            return (
                self._knot_positions[0].copy(),
                self._knot_velocities[0].copy(),
                self._knot_accelerations[0].copy(),
            )
        if elapsed >= times[-1]:
            last = self._knot_positions[-1]
            return last.copy(), np.zeros_like(last), np.zeros_like(last)
        segment = int(np.searchsorted(times, elapsed, side="right")) - 1
        t0, t1 = times[segment], times[segment + 1]
        if t1 - t0 <= 0.0:  # a first point at time 0: jump to it (JTC does the same)
            segment += 1
            t0, t1 = times[segment], times[segment + 1]
        if self._linear:
            fraction = (elapsed - t0) / (t1 - t0)
            p0, p1 = self._knot_positions[segment], self._knot_positions[segment + 1]
            return p0 + fraction * (p1 - p0), (p1 - p0) / (t1 - t0), np.zeros_like(p0)
        c0, c1, c2, c3, c4, c5 = self._coefficients[segment]
        s = elapsed - t0
        position = c0 + s * (c1 + s * (c2 + s * (c3 + s * (c4 + s * c5))))
        velocity = c1 + s * (2 * c2 + s * (3 * c3 + s * (4 * c4 + s * 5 * c5)))
        acceleration = 2 * c2 + s * (6 * c3 + s * (12 * c4 + s * 20 * c5))
        return position, velocity, acceleration
