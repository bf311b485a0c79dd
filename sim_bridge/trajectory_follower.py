"""Follow a JointTrajectory the way ros2_control's joint_trajectory_controller does, without ROS.

:func:`validate` applies JTC's acceptance rules to a trajectory given as plain arrays (the ROS
node converts the message); :class:`TrajectoryFollower` turns an accepted one into a reference
(position, velocity, acceleration) at any time.

The rules are those of ros2_controllers' Jazzy branch (4.42.1-1-ged360c97d, read for issue 10)
with its default parameters (src/joint_trajectory_controller_parameters.yaml):
`JointTrajectoryController::validate_trajectory_msg` in
joint_trajectory_controller/src/joint_trajectory_controller.cpp (lines 1671-1816 of that
commit), the choice of start state in `update()` (lines 297-314) and src/trajectory.cpp
(`set_point_before_trajectory_msg` lines 50-74, `Trajectory::sample` 109-254,
`interpolate_between_points` 256-401), checked against test/test_trajectory_controller.cpp
(`invalid_message`, `expect_invalid_when_message_with_nonzero_end_velocity_and_when_param_false`).
Line numbers are cited at each rule below as "jtc.cpp:N" and "trajectory.cpp:N".

| message | JTC | here |
|---|---|---|
| joint_names not exactly the arm's joints (partial, unknown) | rejects | rejects, as JTC |
| no points; positions missing or of the wrong size | rejects | rejects, as JTC |
| velocities / accelerations of the wrong size | rejects | rejects, as JTC |
| effort values present | rejects (no effort command interface) | rejects, as JTC |
| final velocity above float epsilon (1.19e-7) | rejects | rejects, as JTC |
| time_from_start not strictly increasing; stamped, ending in the past | rejects | rejects, as JTC |
| velocities on some points only | accepts | accepts, as JTC |
| accelerations on a point without velocities | accepts, commands position 0 | rejects (stricter) |
| negative first time_from_start | accepts | rejects (stricter) |
| duplicate joint names, NaN/inf values, positions past the limits | accepts | rejects (stricter) |

Between two points (JTC's `interpolate_between_points`): linear unless both have velocities;
cubic with velocities at both; quintic with velocities and accelerations at both. Before the
first point it interpolates from the state the arm had when the trajectory arrived, which is
the measured state (positions, velocities; acceleration 0 when the first point has one) with
JTC's default ``interpolate_from_desired_state: false``, else the reference it was following
(:func:`start_state`). After the last point it holds the last position at rest.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]
# jtc.cpp:1715-1730: `fabs(velocity) > std::numeric_limits<float>::epsilon()` rejects the last
# point (allow_nonzero_velocity_at_trajectory_end: false by default).
FINAL_VELOCITY_TOLERANCE = float(np.finfo(np.float32).eps)  # m/s or rad/s


class TrajectoryRejected(ValueError):
    """The trajectory breaks one of JTC's rules (or a stricter one here); the message says
    which."""


@dataclass(frozen=True)
class TrajectoryPoints:
    """A trajectory in the arm's joint order. times: (N,) s from the start; positions (N, J);
    velocities and accelerations (N, J), zero where a point left them empty, or None when no
    point gave any; velocity_given / acceleration_given (N,): which points gave them."""

    times: FloatArray
    positions: FloatArray
    velocities: FloatArray | None
    accelerations: FloatArray | None
    velocity_given: BoolArray
    acceleration_given: BoolArray


def validate(
    known_joints: Sequence[str],
    joint_names: Sequence[str],
    times: Sequence[float],
    positions: Sequence[Sequence[float]],
    velocities: Sequence[Sequence[float]],
    accelerations: Sequence[Sequence[float]],
    position_min: Sequence[float] | None = None,
    position_max: Sequence[float] | None = None,
    efforts: Sequence[Sequence[float]] = (),
) -> TrajectoryPoints:
    """Check a trajectory like JTC (see the module's table) and reorder it into
    ``known_joints`` order. Raises TrajectoryRejected naming the rule."""
    names = list(joint_names)
    if len(set(names)) != len(names):  # stricter: JTC only compares the count
        raise TrajectoryRejected(f"joint_names has duplicates: {names}")
    unknown = [name for name in names if name not in known_joints]
    if unknown:
        raise TrajectoryRejected(f"unknown joint(s) {unknown}; this arm has {list(known_joints)}")
    missing = [name for name in known_joints if name not in names]
    if missing:  # jtc.cpp:1676: allow_partial_joints_goal is false by default
        raise TrajectoryRejected(f"joint(s) {missing} missing: partial goals are not accepted")
    if len(times) == 0:
        raise TrajectoryRejected("the trajectory has no points")
    # jtc.cpp:1805-1813: `!has_effort_command_interface_ && !points[i].effort.empty()`
    # -> reject; this arm takes position/velocity/acceleration references only.
    with_effort = [index for index, row in enumerate(efforts) if len(row)]
    if with_effort:
        raise TrajectoryRejected(
            f"point {with_effort[0]} has effort values: this arm has no effort command "
            "interface (joint_trajectory_controller rejects them too)"
        )
    time_array = np.asarray(times, dtype=float)
    # Stricter than JTC, which accepts a negative first time_from_start (jtc.cpp:1755 checks
    # i > 0 only; trajectory.cpp:147 then samples it from a first point in the past: it starts
    # partway into the trajectory): a planner that sends one has a bug worth hearing about.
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
        """(N, J) in the arm's order, zeros where a row is empty (allowed unless required:
        JTC's validate_trajectory_point_field with allow_empty, jtc.cpp:1794-1799 and
        1652-1668); None if every row is."""
        if (
            isinstance(rows, np.ndarray)
            and rows.ndim == 2
            and rows.shape == (len(times), len(names))
        ):
            # A full table (RunTrial's arrays): every row given, the loop below in one step.
            array = rows[:, order].astype(float)
            if not np.all(np.isfinite(array)):
                raise TrajectoryRejected(f"{label} must be finite")
            return array
        sizes = [len(row) for row in rows]
        if not required and not sizes:  # an empty list: no point gives any
            return None
        if len(sizes) != len(times):
            raise TrajectoryRejected(f"{label}: {len(sizes)} rows for {len(times)} points")
        wrong = [i for i, size in enumerate(sizes) if size != len(names) and (required or size)]
        if wrong:
            bad = wrong[0]
            raise TrajectoryRejected(
                f"point {bad} has {sizes[bad]} {label}, expected {len(names)} (one per joint)"
            )
        if not any(sizes):
            return None
        array = np.zeros((len(rows), len(names)))
        for i, row in enumerate(rows):
            if len(row):
                array[i] = np.asarray(row, dtype=float)[order]
        if not np.all(np.isfinite(array)):  # stricter: JTC does not look
            raise TrajectoryRejected(f"{label} must be finite")
        return array

    position_table = table("positions", positions, required=True)
    assert position_table is not None
    velocity_table = table("velocities", velocities, required=False)
    acceleration_table = table("accelerations", accelerations, required=False)

    def given(rows: Sequence[Sequence[float]]) -> BoolArray:
        if not len(rows):
            return np.zeros(len(times), dtype=bool)
        return np.array([len(row) > 0 for row in rows], dtype=bool)

    velocity_given, acceleration_given = given(velocities), given(accelerations)
    lone = np.flatnonzero(acceleration_given & ~velocity_given)
    if lone.size:  # trajectory.cpp:315-401 has no branch for it (position 0): stricter here
        raise TrajectoryRejected(
            f"point {int(lone[0])} has accelerations but no velocities: give both or neither"
        )
    if (
        velocity_table is not None
        and velocity_given[-1]
        and np.any(np.abs(velocity_table[-1]) > FINAL_VELOCITY_TOLERANCE)
    ):
        raise TrajectoryRejected(
            f"final velocity must be 0 (|v| <= {FINAL_VELOCITY_TOLERANCE:.3g}, float epsilon as "
            f"in JTC), got {velocity_table[-1].tolist()}: the arm must stop"
        )
    if position_min is not None and position_max is not None:  # stricter: JTC does not look
        low, high = np.asarray(position_min), np.asarray(position_max)
        outside = np.argwhere((position_table < low - 1e-9) | (position_table > high + 1e-9))
        if outside.size:
            point, joint = (int(v) for v in outside[0])
            raise TrajectoryRejected(
                f"point {point}: {known_joints[joint]} = {position_table[point, joint]:.6g} is "
                f"outside [{low[joint]:.6g}, {high[joint]:.6g}]"
            )
    return TrajectoryPoints(
        time_array,
        position_table,
        velocity_table,
        acceleration_table,
        velocity_given,
        acceleration_given,
    )


def start_state(
    measured: tuple[Sequence[float] | FloatArray, Sequence[float] | FloatArray],
    desired: tuple[FloatArray, FloatArray, FloatArray],
    interpolate_from_desired_state: bool = False,
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """The state a new trajectory is interpolated from, as JTC's update() picks it
    (jtc.cpp:297-314).

    measured: (positions, velocities) of the arm; desired: the reference it was following.
    JTC's default (interpolate_from_desired_state: false) takes the measured state, without
    acceleration (its state interfaces are position and velocity; a zero acceleration is used
    when the first point has one, `set_point_before_trajectory_msg`); true takes the last
    commanded (p, v, a), so consecutive messages join without a jump."""
    if interpolate_from_desired_state:
        return (desired[0].copy(), desired[1].copy(), desired[2].copy())
    position = np.asarray(measured[0], dtype=float).copy()
    return position, np.asarray(measured[1], dtype=float).copy(), np.zeros_like(position)


LINEAR, CUBIC, QUINTIC = 1, 3, 5


def _segment_coefficients(
    durations: FloatArray,
    start: tuple[FloatArray, FloatArray, FloatArray],
    end: tuple[FloatArray, FloatArray, FloatArray],
    degrees: NDArray[np.int_],
) -> FloatArray:
    """(segments, 6, joints) coefficients c0..c5 of each segment's polynomial in s = time
    since the segment's start: JTC's `interpolate_between_points` (trajectory.cpp) with
    degree 1 (positions only: v = slope, a = 0), 3 (cubic Hermite on p, v) or 5 (quintic
    Hermite on p, v, a), matching the given values at both ends of a segment lasting T (s).
    Zero-length segments get zeros (they are never sampled)."""
    p0, v0, a0 = start
    p1, v1, a1 = end
    T = np.where(durations > 0.0, durations, 1.0)[:, None]
    zeros = np.zeros_like(p0)
    # quintic (trajectory.cpp:365-400, has_velocity && has_accel)
    q3 = (20 * (p1 - p0) - (8 * v1 + 12 * v0) * T - (3 * a0 - a1) * T**2) / (2 * T**3)
    q4 = (30 * (p0 - p1) + (14 * v1 + 16 * v0) * T + (3 * a0 - 2 * a1) * T**2) / (2 * T**4)
    q5 = (12 * (p1 - p0) - 6 * (v1 + v0) * T - (a0 - a1) * T**2) / (2 * T**5)
    # cubic (trajectory.cpp:334-364, has_velocity && !has_accel); linear: 315-333
    k2 = (3 * (p1 - p0) - (2 * v0 + v1) * T) / T**2
    k3 = (2 * (p0 - p1) + (v0 + v1) * T) / T**3
    quintic = np.stack([p0, v0, a0 / 2.0, q3, q4, q5], axis=1)
    cubic = np.stack([p0, v0, k2, k3, zeros, zeros], axis=1)
    linear = np.stack([p0, (p1 - p0) / T, zeros, zeros, zeros, zeros], axis=1)
    choice = degrees[:, None, None]
    coefficients = np.where(choice == QUINTIC, quintic, np.where(choice == CUBIC, cubic, linear))
    coefficients[durations <= 0.0] = 0.0
    return coefficients


class TrajectoryFollower:
    """Reference generator for one accepted trajectory, started at ``start_time`` (s, sim
    clock), interpolated from ``initial`` = (position, velocity, acceleration), the arm's
    state at ``initial_time`` (default: start_time), see :func:`start_state`.

    A stamped trajectory may start later than it arrived (initial_time < start_time: the
    first segment then runs from arrival to the first point, as in JTC), or earlier (a first
    point already in the past is joined directly, skipping the initial state)."""

    def __init__(
        self,
        points: TrajectoryPoints,
        start_time: float,
        initial: tuple[FloatArray, FloatArray, FloatArray],
        initial_time: float | None = None,
    ) -> None:
        self.points = points
        self.start_time = start_time
        joints = points.positions.shape[1]
        zeros = np.zeros((len(points.times), joints))
        initial_offset = 0.0 if initial_time is None else initial_time - start_time
        velocities = points.velocities if points.velocities is not None else zeros
        accelerations = points.accelerations if points.accelerations is not None else zeros
        has_velocity = points.velocity_given
        has_acceleration = points.acceleration_given
        if initial_offset < points.times[0]:
            # JTC's point before the message (trajectory.cpp:50-74): velocities always
            # (measured or commanded), accelerations when the first point has them (zero if
            # measured); interpolated up to the first point (trajectory.cpp:147-168).
            self._knot_times = np.concatenate([[initial_offset], points.times])
            self._knot_positions = np.vstack([initial[0], points.positions])
            self._knot_velocities = np.vstack([initial[1], velocities])
            self._knot_accelerations = np.vstack([initial[2], accelerations])
            has_velocity = np.concatenate([[True], has_velocity])
            has_acceleration = np.concatenate([[bool(has_acceleration[0])], has_acceleration])
        else:
            self._knot_times = points.times.copy()
            self._knot_positions = points.positions
            self._knot_velocities = velocities
            self._knot_accelerations = accelerations
        # Each segment's degree from what both of its ends give (trajectory.cpp:279-280:
        # has_velocity and has_accel need both ends).
        both_v = has_velocity[:-1] & has_velocity[1:]
        both_a = has_acceleration[:-1] & has_acceleration[1:]
        self.degrees = np.where(both_v & both_a, QUINTIC, np.where(both_v, CUBIC, LINEAR))
        # Every segment's polynomial, computed once: the physics loop asks for a reference
        # every step (1 kHz), and rebuilding the coefficients each time cost a third of it.
        self._coefficients = _segment_coefficients(
            np.diff(self._knot_times),
            (self._knot_positions[:-1], self._knot_velocities[:-1], self._knot_accelerations[:-1]),
            (self._knot_positions[1:], self._knot_velocities[1:], self._knot_accelerations[1:]),
            self.degrees,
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
        if elapsed <= times[0]:
            return (
                self._knot_positions[0].copy(),
                self._knot_velocities[0].copy(),
                self._knot_accelerations[0].copy(),
            )
        if elapsed >= times[-1]:
            last = self._knot_positions[-1]
            return last.copy(), np.zeros_like(last), np.zeros_like(last)
        segment = int(np.searchsorted(times, elapsed, side="right")) - 1
        s = elapsed - times[segment]
        c0, c1, c2, c3, c4, c5 = self._coefficients[segment]
        position = c0 + s * (c1 + s * (c2 + s * (c3 + s * (c4 + s * c5))))
        velocity = c1 + s * (2 * c2 + s * (3 * c3 + s * (4 * c4 + s * 5 * c5)))
        acceleration = 2 * c2 + s * (6 * c3 + s * (12 * c4 + s * 20 * c5))
        return position, velocity, acceleration

    def reference_table(self, elapsed: npt.ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray]:
        """:meth:`reference` at many times at once, for a trial run as one table.

        ``elapsed``: (N,) s since ``start_time``. Returns (N, J) positions, velocities and
        accelerations, each row the same values (bit for bit: the same operations on the same
        numbers) as ``reference(start_time + elapsed[i])`` would give if that sum were exact.
        """
        elapsed = np.asarray(elapsed, dtype=float)
        times = self._knot_times
        joints = self._knot_positions.shape[1]
        positions = np.empty((elapsed.size, joints))
        velocities = np.empty((elapsed.size, joints))
        accelerations = np.empty((elapsed.size, joints))
        before = elapsed <= times[0]
        after = ~before & (elapsed >= times[-1])
        inside = ~(before | after)
        positions[before] = self._knot_positions[0]
        velocities[before] = self._knot_velocities[0]
        accelerations[before] = self._knot_accelerations[0]
        positions[after] = self._knot_positions[-1]
        velocities[after] = 0.0
        accelerations[after] = 0.0
        within = elapsed[inside]
        segment = np.searchsorted(times, within, side="right") - 1
        s = (within - times[segment])[:, None]
        c0, c1, c2, c3, c4, c5 = np.moveaxis(self._coefficients[segment], 1, 0)
        positions[inside] = c0 + s * (c1 + s * (c2 + s * (c3 + s * (c4 + s * c5))))
        velocities[inside] = c1 + s * (2 * c2 + s * (3 * c3 + s * (4 * c4 + s * 5 * c5)))
        accelerations[inside] = 2 * c2 + s * (6 * c3 + s * (12 * c4 + s * 20 * c5))
        return positions, velocities, accelerations
