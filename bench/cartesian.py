"""Cartesian moves against Ruckig and TOPP-RA: path deviation, duration, peak |a| and |j|.

Paths (tool poses [x, y, z, q], m and rad; tool_offset = the config's 0.05 m everywhere):

* ``line``: (0.1, 0.1, 0.05, 0) -> (0.4, 0.3, 0.15, 0): 0.3 / 0.2 / 0.1 m, Q fixed;
* ``arc``: 0.1 m-radius quarter arc about (0.3, 0.3, 0.1), from (0.4, 0.3, 0.1) to
  (0.3, 0.4, 0.1) through the point at 45 deg, Q fixed;
* ``line_q``: the line with Q turning 0 -> 1.5708 rad, so the 0.05 m tool offset couples Q
  into X and Y.

Rows (one table per path):

* ``ours``: plan() with the default config (optimizer rtppso, objective
  peak_accel_normalized), max_duration = (a) our shortest feasible duration, read from the
  Infeasible error of a 0.1 s request, and (b) 3 s.
* ``ruckig``: multi-axis, rest-to-rest, on the path's end JOINTS, same per-axis limits,
  Synchronization.Time (the brief's comparator) and, for context, Synchronization.Phase (every
  axis a scaled copy of one profile: a straight line in joint space), each time-optimal and
  with minimum_duration = 3 s. For the arc Ruckig has no arcs: it runs 1-D on the arc length s
  with the limits a user would derive conservatively, the minimum over the axes
  (v 0.5 m/s, a 2 m/s^2, j 20 m/s^3), and s is mapped onto the arc exactly (the package's own
  chain rule: cartesian.PathTrajectory), so the per-axis joint peaks include the centripetal
  terms that 1-D limits do not see.
* ``toppra``: TOPP-RA (time-optimal path parametrisation) on the exact geometric path (a
  toppra path object evaluating the package's analytic joint(lam) and its lam-derivatives),
  joint velocity and acceleration constraints (per-axis limits), ParametrizeConstAccel. It
  has no jerk limit: its acceleration steps at every grid point, so its "jerk" is the largest
  |a_{k+1} - a_k| / 1 ms between 1 kHz samples and grows with the sampling rate (and it starts
  and ends with a step from rest, which the findings print separately). A second row runs it
  on toppra.SplineInterpolator through ``--spline-points`` joint waypoints of the exact path,
  as a user without the analytic path would; its deviation is the spline's.

When a Phase row's figures are identical to its Time row's (Ruckig did not phase-synchronise,
e.g. with minimum_duration), the findings say so: checked in the run, not assumed.

Measured per row, all from samples at ``--rate`` (1 kHz) on [0, T] plus T itself: max
deviation of the tool point (forward kinematics of the joints) from the straight segment /
from the circle (its plane and radius), duration, peak |v| / v_max, per-axis peak |a| and |j|
and their ratios to the limits (ratio > 1 = limit broken; the excess is printed in %).
Jerk: ours and Ruckig are evaluated exactly at the sample times (ours: trajectory.jerk_at;
Ruckig: its piecewise-constant jerk from the profile tables, chain rule for the arc); TOPP-RA
by finite differences (above). A check line prints the finite-difference jerk of ours and
Ruckig too: it cannot exceed the exact one. ``compute`` is the planner's wall time for that
row (plan(), Ruckig.calculate(), TOPP-RA compute_trajectory()).

Bench-only extras (requirements/bench.txt): ruckig, toppra; a comparator that is not
installed is skipped with a note.

Usage::

    .venv/bin/python bench/cartesian.py [--seed 1] [--rate 1000] [--toppra-grid 1000]
        [--spline-points 11]
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, cast

import numpy as np
from numpy.typing import ArrayLike, NDArray

sys.path.insert(0, str(Path(__file__).resolve().parent))

from common import fmt, print_table

from arm_traj_planner.cartesian import CartesianSegment, PathTrajectory
from arm_traj_planner.config import PlannerConfig, paper_config
from arm_traj_planner.kinematics import JOINT_NAMES, GantryKinematics
from arm_traj_planner.paths import ArcPath, LinePath
from arm_traj_planner.planner import Infeasible, PlanRequest, plan

FloatArray = NDArray[np.float64]

LONG_DURATION = 3.0  # s: the default budget; Ruckig's minimum_duration
TOO_SHORT = 0.1  # s: asked for to read our shortest duration off the Infeasible error
ARC_CENTRE = np.array([0.3, 0.3, 0.1])
ARC_RADIUS = 0.1


@dataclass(frozen=True)
class Case:
    """One path: tool poses, optional arc via point, and its reference geometry."""

    name: str
    title: str
    start: tuple[float, float, float, float]
    goal: tuple[float, float, float, float]
    via: tuple[float, float, float] | None = None

    @property
    def motion(self) -> str:
        return "line" if self.via is None else "arc"

    def segment(self) -> CartesianSegment:
        start, goal = np.array(self.start[:3]), np.array(self.goal[:3])
        path: LinePath | ArcPath
        path = LinePath(start, goal) if self.via is None else ArcPath.through(start, self.via, goal)
        return CartesianSegment(path, self.start[3], self.goal[3])

    def deviation(self, tool_points: FloatArray) -> float:
        """Max distance (m) of tool points (N, 3) from the straight segment or the circle."""
        start, goal = np.array(self.start[:3]), np.array(self.goal[:3])
        if self.via is None:
            chord = goal - start
            along = np.clip((tool_points - start) @ chord / (chord @ chord), 0.0, 1.0)
            nearest = start + along[:, None] * chord
            return float(np.max(np.linalg.norm(tool_points - nearest, axis=1)))
        normal = np.cross(start - ARC_CENTRE, goal - ARC_CENTRE)
        normal /= np.linalg.norm(normal)
        offsets = tool_points - ARC_CENTRE
        height = offsets @ normal
        in_plane = np.linalg.norm(offsets - np.outer(height, normal), axis=1)
        return float(np.max(np.hypot(height, in_plane - ARC_RADIUS)))


_DIAGONAL = ARC_RADIUS / math.sqrt(2.0)
CASES = (
    Case("line", "line 0.3/0.2/0.1 m, Q fixed", (0.1, 0.1, 0.05, 0.0), (0.4, 0.3, 0.15, 0.0)),
    Case(
        "arc",
        "quarter arc r = 0.1 m about (0.3, 0.3, 0.1), Q fixed",
        (0.4, 0.3, 0.1, 0.0),
        (0.3, 0.4, 0.1, 0.0),
        (0.3 + _DIAGONAL, 0.3 + _DIAGONAL, 0.1),
    ),
    Case(
        "line_q",
        "line 0.3/0.2/0.1 m, Q turning 1.5708 rad, tool offset 0.05 m",
        (0.1, 0.1, 0.05, 0.0),
        (0.4, 0.3, 0.15, 1.5708),
    ),
)


@dataclass(frozen=True)
class Row:
    """One planner's measured figures on one path."""

    planner: str
    duration: float
    deviation: float
    velocity: FloatArray  # per-axis peak |v|
    acceleration: FloatArray  # per-axis peak |a|
    jerk: FloatArray  # per-axis peak |j|
    compute: float  # s of wall time
    jerk_method: str
    fd_jerk: FloatArray  # per-axis peak |a_{k+1} - a_k| / dt
    start_acceleration: FloatArray  # a at t = 0


@dataclass(frozen=True)
class Limits:
    velocity: FloatArray
    acceleration: FloatArray
    jerk: FloatArray

    @classmethod
    def of(cls, config: PlannerConfig) -> Limits:
        return cls(
            np.array(config.max_velocity, dtype=float),
            np.array(config.max_acceleration, dtype=float),
            np.array(config.max_jerk, dtype=float),
        )


def sample_times(duration: float, rate: float) -> FloatArray:
    """[0, T) at ``rate`` plus T itself (as the tests sample)."""
    return np.append(np.arange(0.0, duration, 1.0 / rate), duration)


def finite_difference_jerk(t: FloatArray, acceleration: FloatArray) -> FloatArray:
    """Per-axis max |a_{k+1} - a_k| / (t_{k+1} - t_k); intervals below 1e-9 s skipped."""
    dt = np.diff(t)
    keep = dt > 1e-9
    return np.max(np.abs(np.diff(acceleration, axis=0)[keep] / dt[keep, None]), axis=0)


def measure(
    planner: str,
    case: Case,
    kinematics: GantryKinematics,
    duration: float,
    t: FloatArray,
    states: tuple[FloatArray, FloatArray, FloatArray, FloatArray | None],
    compute: float,
) -> Row:
    """A row from joint samples (p, v, a, j) at times t; j None = finite differences."""
    position, velocity, acceleration, jerk = states
    fd_jerk = finite_difference_jerk(t, acceleration)
    tool = kinematics.joints_to_pose(position)[:, :3]
    return Row(
        planner=planner,
        duration=duration,
        deviation=case.deviation(tool),
        velocity=np.max(np.abs(velocity), axis=0),
        acceleration=np.max(np.abs(acceleration), axis=0),
        jerk=fd_jerk if jerk is None else np.max(np.abs(jerk), axis=0),
        compute=compute,
        jerk_method="finite diff." if jerk is None else "exact",
        fd_jerk=fd_jerk,
        start_acceleration=acceleration[0],
    )


# --------------------------------------------------------------------------- ours


def shortest_duration(case: Case, config: PlannerConfig, seed: int) -> tuple[float, float]:
    """(our shortest feasible duration from the Infeasible error at 0.1 s, wall time s)."""
    began = time.perf_counter()
    try:
        plan(_request(case, TOO_SHORT, seed), config)
    except Infeasible as error:
        return float(error.shortest_duration), time.perf_counter() - began
    raise RuntimeError(f"{case.name}: {TOO_SHORT} s was feasible; pick a shorter probe")


def _request(case: Case, duration: float, seed: int) -> PlanRequest:
    return PlanRequest(
        motion=case.motion,
        start=case.start,
        goal=case.goal,
        via=case.via or (),
        max_duration=duration,
        seed=seed,
    )


def ours(
    case: Case,
    config: PlannerConfig,
    kinematics: GantryKinematics,
    duration: float,
    label: str,
    seed: int,
    rate: float,
) -> Row:
    began = time.perf_counter()
    result = plan(_request(case, duration, seed), config)
    elapsed = time.perf_counter() - began
    t = sample_times(result.duration, rate)
    position, velocity, acceleration = result.trajectory.at_time(t)
    jerk = result.trajectory.jerk_at(t)
    # The tool pose the trajectory reports is the forward kinematics measure() uses.
    if not np.allclose(
        cast(Any, result.trajectory).tool_pose_at(t), kinematics.joints_to_pose(position)
    ):
        raise RuntimeError("tool_pose_at disagrees with the forward kinematics of the joints")
    return measure(
        label,
        case,
        kinematics,
        result.duration,
        t,
        (position, velocity, acceleration, jerk),
        elapsed,
    )


# --------------------------------------------------------------------------- Ruckig


def ruckig_available() -> bool:
    try:
        import ruckig  # noqa: F401
    except ImportError:
        return False
    return True


class RuckigTrajectory:
    """Ruckig's offline trajectory with exact (p, v, a) from at_time and exact piecewise
    constant jerk from its profile tables (rest to rest: no brake pre-profiles)."""

    def __init__(
        self,
        start: ArrayLike,
        goal: ArrayLike,
        limits: Limits,
        synchronization: str,
        minimum_duration: float | None,
    ) -> None:
        import ruckig

        start_array, goal_array = np.atleast_1d(start), np.atleast_1d(goal)
        dofs = start_array.size
        parameters = ruckig.InputParameter(dofs)
        parameters.current_position = [float(v) for v in start_array]
        parameters.target_position = [float(v) for v in goal_array]
        for name in ("current_velocity", "current_acceleration"):
            setattr(parameters, name, [0.0] * dofs)
        for name in ("target_velocity", "target_acceleration"):
            setattr(parameters, name, [0.0] * dofs)
        parameters.max_velocity = [float(v) for v in limits.velocity]
        parameters.max_acceleration = [float(v) for v in limits.acceleration]
        parameters.max_jerk = [float(v) for v in limits.jerk]
        parameters.synchronization = getattr(ruckig.Synchronization, synchronization)
        if minimum_duration is not None:
            parameters.minimum_duration = float(minimum_duration)
        self.trajectory = ruckig.Trajectory(dofs)
        generator = ruckig.Ruckig(dofs)
        began = time.perf_counter()
        result = generator.calculate(parameters, self.trajectory)
        self.compute = time.perf_counter() - began
        if result != ruckig.Result.Working:
            raise RuntimeError(f"ruckig.calculate returned {result}")
        self.duration = float(self.trajectory.duration)
        self._boundaries, self._jerks = [], []
        for profile in self.trajectory.profiles[0]:
            if any(abs(float(t)) > 0.0 for t in profile.brake.t):
                raise RuntimeError("unexpected brake profile on a rest-to-rest move")
            boundaries = np.cumsum(profile.t)
            if not math.isclose(boundaries[-1], self.duration, rel_tol=1e-9, abs_tol=1e-12):
                raise RuntimeError("profile does not span the whole duration")
            self._boundaries.append(boundaries)
            self._jerks.append(np.append(np.asarray(profile.j, dtype=float), 0.0))

    def states(self, t: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        """(p, v, a, j), each (N, dofs), at times t."""
        rows = [self.trajectory.at_time(float(time_)) for time_ in t]
        position = np.array([row[0] for row in rows], dtype=float)
        velocity = np.array([row[1] for row in rows], dtype=float)
        acceleration = np.array([row[2] for row in rows], dtype=float)
        jerk = np.empty_like(position)
        for axis, (boundaries, jerks) in enumerate(zip(self._boundaries, self._jerks, strict=True)):
            index = np.searchsorted(boundaries, t, side="right")
            jerk[:, axis] = jerks[np.minimum(index, len(jerks) - 1)]
        return position, velocity, acceleration, jerk


class RuckigLambda:
    """A 1-D Ruckig profile of arc length s (m) as the lam = s / L profile PathTrajectory
    needs (cartesian.LambdaProfile)."""

    def __init__(self, ruckig_1d: RuckigTrajectory, length: float) -> None:
        self.ruckig = ruckig_1d
        self.length = length
        self.duration = ruckig_1d.duration

    def at_time(self, t: ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray]:
        s, sd, sdd, _ = self.ruckig.states(np.atleast_1d(np.asarray(t, dtype=float)))
        return s[:, 0] / self.length, sd[:, 0] / self.length, sdd[:, 0] / self.length

    def jerk_at(self, t: ArrayLike) -> FloatArray:
        return self.ruckig.states(np.atleast_1d(np.asarray(t, dtype=float)))[3][:, 0] / self.length


def ruckig_rows(
    case: Case,
    kinematics: GantryKinematics,
    limits: Limits,
    rate: float,
) -> list[Row]:
    rows = []
    budgets: tuple[tuple[str, float | None], ...] = (
        ("time-optimal", None),
        (f"min {LONG_DURATION:g} s", LONG_DURATION),
    )
    if case.via is None:
        start = kinematics.pose_to_joints(np.array(case.start))
        goal = kinematics.pose_to_joints(np.array(case.goal))
        for synchronization in ("Time", "Phase"):
            for label, minimum in budgets:
                move = RuckigTrajectory(start, goal, limits, synchronization, minimum)
                t = sample_times(move.duration, rate)
                rows.append(
                    measure(
                        f"ruckig joints {synchronization}, {label}",
                        case,
                        kinematics,
                        move.duration,
                        t,
                        move.states(t),
                        move.compute,
                    )
                )
        return rows
    segment = case.segment()
    length = segment.path.length
    # A user's 1-D limits for the path speed: the most restrictive axis.
    limits_1d = Limits(
        np.array([limits.velocity.min()]),
        np.array([limits.acceleration.min()]),
        np.array([limits.jerk.min()]),
    )
    for label, minimum in budgets:
        move = RuckigTrajectory([0.0], [length], limits_1d, "Time", minimum)
        trajectory = PathTrajectory(segment, kinematics, RuckigLambda(move, length))
        t = sample_times(move.duration, rate)
        rows.append(
            measure(
                f"ruckig 1-D on s, {label}",
                case,
                kinematics,
                move.duration,
                t,
                trajectory.state_at(t),
                move.compute,
            )
        )
    return rows


# --------------------------------------------------------------------------- TOPP-RA


def toppra_available() -> bool:
    try:
        import toppra  # noqa: F401
    except ImportError:
        return False
    return True


def exact_toppra_path(segment: CartesianSegment, kinematics: GantryKinematics) -> Any:
    """A toppra geometric path on lam in [0, 1] evaluating the exact joint(lam) and its
    first two lam-derivatives (cartesian.CartesianSegment.joint_lambda_derivatives)."""
    from toppra.interpolator import AbstractGeometricPath

    class ExactPath(AbstractGeometricPath):
        def __call__(self, path_positions: ArrayLike, order: int = 0) -> FloatArray:
            lam = np.clip(np.asarray(path_positions, dtype=float), 0.0, 1.0)
            return segment.joint_lambda_derivatives(kinematics, lam)[order]

        @property
        def dof(self) -> int:
            return len(JOINT_NAMES)

        @property
        def path_interval(self) -> FloatArray:
            return np.array([0.0, 1.0])

    return ExactPath()


def toppra_row(
    case: Case,
    kinematics: GantryKinematics,
    limits: Limits,
    rate: float,
    grid: int,
    spline_points: int | None = None,
) -> Row:
    """TOPP-RA on the exact path, or (spline_points) on toppra.SplineInterpolator through
    that many joint waypoints of the exact path at uniform lam (its default bc, not-a-knot)."""
    import logging

    import toppra
    import toppra.algorithm
    import toppra.constraint

    logging.getLogger("toppra").setLevel(logging.WARNING)
    segment = case.segment()
    if spline_points is None:
        path = exact_toppra_path(segment, kinematics)
        label = f"toppra exact path, {grid} grid"
    else:
        lam = np.linspace(0.0, 1.0, spline_points)
        path = toppra.SplineInterpolator(lam, segment.joint_lambda_derivatives(kinematics, lam)[0])
        label = f"toppra spline {spline_points} pts, {grid} grid"
    velocity = toppra.constraint.JointVelocityConstraint(
        np.column_stack([-limits.velocity, limits.velocity])
    )
    acceleration = toppra.constraint.JointAccelerationConstraint(
        np.column_stack([-limits.acceleration, limits.acceleration])
    )
    began = time.perf_counter()
    algorithm = toppra.algorithm.TOPPRA(
        [velocity, acceleration],
        path,
        gridpoints=np.linspace(0.0, 1.0, grid + 1),
        parametrizer="ParametrizeConstAccel",
    )
    trajectory = algorithm.compute_trajectory(0.0, 0.0)
    elapsed = time.perf_counter() - began
    if trajectory is None:
        raise RuntimeError("TOPP-RA found no parametrisation")
    duration = float(trajectory.duration)
    t = sample_times(duration, rate)
    states = (trajectory(t, 0), trajectory(t, 1), trajectory(t, 2), None)
    return measure(label, case, kinematics, duration, t, states, elapsed)


# --------------------------------------------------------------------------- report


def axes(values: FloatArray, digits: int = 3) -> str:
    return "/".join(fmt(float(v), digits) for v in values)


def excess(ratio: float) -> str:
    """'+x%' over a limit ('' within it): 1 decimal, or 2 significant digits below 0.1 %."""
    percent = 100.0 * (ratio - 1.0)
    if percent <= 1e-7:
        return ""
    return f"+{percent:.1f}%" if percent >= 0.1 else f"+{percent:.2g}%"


def worst(ratios: FloatArray) -> str:
    axis = int(np.argmax(ratios))
    ratio = float(ratios[axis])
    over = excess(ratio)
    return f"{ratio:.3f} {JOINT_NAMES[axis]}" + (f" {over}" if over else "")


def print_case(case: Case, rows: list[Row], limits: Limits, reference: float) -> None:
    print(f"\n== {case.title}")
    print(
        f"   start {case.start} -> goal {case.goal}"
        + (f" via {tuple(round(v, 6) for v in case.via)}" if case.via else "")
    )
    header = (
        "planner",
        "T s",
        "T/ours_min",
        "dev m",
        "v/vmax",
        "|a| x/y/z/q",
        "a/amax x/y/z/q",
        "a/amax worst",
        "|j| x/y/z/q",
        "j/jmax x/y/z/q",
        "j/jmax worst",
        "jerk",
        "compute ms",
    )
    table = []
    for row in rows:
        a_ratio = row.acceleration / limits.acceleration
        j_ratio = row.jerk / limits.jerk
        table.append(
            (
                row.planner,
                f"{row.duration:.4f}",
                f"{row.duration / reference:.3f}",
                f"{row.deviation:.2e}",
                worst(row.velocity / limits.velocity),
                axes(row.acceleration),
                axes(a_ratio, 3),
                worst(a_ratio),
                axes(row.jerk),
                axes(j_ratio, 3),
                worst(j_ratio),
                row.jerk_method,
                f"{1e3 * row.compute:.2f}",
            )
        )
    print_table(header, table)
    exact = [row for row in rows if row.jerk_method == "exact"]
    if exact:
        worst_ratio = max(
            float(np.max(row.fd_jerk[row.jerk > 1e-9] / row.jerk[row.jerk > 1e-9], initial=0.0))
            for row in exact
        )
        print(
            "   check: finite-difference jerk / exact jerk, worst over the exact rows and axes "
            f"with motion: {worst_ratio:.4f} (<= 1 expected)"
        )


def _same_figures(first: Row, second: Row) -> bool:
    return (
        math.isclose(first.duration, second.duration, rel_tol=1e-12)
        and math.isclose(first.deviation, second.deviation, rel_tol=1e-9, abs_tol=1e-15)
        and np.allclose(first.acceleration, second.acceleration, rtol=1e-12, atol=0)
        and np.allclose(first.jerk, second.jerk, rtol=1e-12, atol=0)
    )


def findings(case: Case, rows: list[Row], limits: Limits, rate: float) -> list[str]:
    """Sentences computed from the rows: each comparator against ours at the same budget
    (time-optimal rows against our shortest T, 3 s rows against ours at 3 s)."""
    by_name = {row.planner: row for row in rows}
    fast = next(row for row in rows if row.planner.startswith("ours, shortest"))
    slow = next(row for row in rows if row.planner.startswith("ours, T ="))
    lines = []
    for row in rows:
        if row.planner.startswith("ours"):
            continue
        a_ratio = float(np.max(row.acceleration / limits.acceleration))
        j_ratio = float(np.max(row.jerk / limits.jerk))
        v_ratio = float(np.max(row.velocity / limits.velocity))
        broken = [
            f"{kind} {excess(ratio)}"
            for kind, ratio in (("v", v_ratio), ("a", a_ratio), ("j", j_ratio))
            if excess(ratio)
        ]
        ours = slow if "min" in row.planner else fast
        ours_a = float(np.max(ours.acceleration / limits.acceleration))
        ours_j = float(np.max(ours.jerk / limits.jerk))
        parts = [f"T {row.duration:.4f} s vs ours {ours.duration:.4f} s"]
        if row.duration < ours.duration * (1 - 1e-9):
            parts[0] += f" (ours {100 * (ours.duration / row.duration - 1):.1f}% LONGER)"
        parts.append(
            f"deviation {1e3 * row.deviation:.3g} mm vs ours {1e3 * ours.deviation:.2g} mm"
        )
        parts.append(
            f"worst a/amax {a_ratio:.3f} vs ours {ours_a:.3f}, "
            f"worst j/jmax {j_ratio:.3f} vs ours {ours_j:.3f}"
        )
        twin = by_name.get(row.planner.replace("Phase", "Time"))
        if "Phase" in row.planner and twin is not None and _same_figures(row, twin):
            parts.append("identical to the Time row: Phase synchronisation was not applied")
        if row.jerk_method != "exact":
            parts.append(
                f"starts with |a| {axes(np.abs(row.start_acceleration))} at t = 0 (a step from "
                "rest, not in the finite-difference jerk)"
            )
            parts.append(
                f"a steps by up to {axes(row.fd_jerk / rate)} m/s^2 (q: rad/s^2) between samples"
            )
        parts.append(
            f"exceeds our limits: {', '.join(broken)}" if broken else "within v, a, j limits"
        )
        lines.append(f"{case.name}: {row.planner}: " + "; ".join(parts))
    return lines


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    parser.add_argument("--seed", type=int, default=1, help="plan() seed (0 = random)")
    parser.add_argument("--rate", type=float, default=1000.0, help="sampling rate, Hz")
    parser.add_argument("--toppra-grid", type=int, default=1000, help="TOPP-RA grid intervals")
    parser.add_argument(
        "--spline-points", type=int, default=11, help="waypoints of the TOPP-RA spline row"
    )
    args = parser.parse_args(argv)

    began = time.perf_counter()
    config = paper_config()  # issue 4's settings: the scurve lambda(t), least peak |a|
    kinematics = GantryKinematics(config.tool_offset)
    limits = Limits.of(config)
    print(
        f"limits per axis {'/'.join(JOINT_NAMES)}: v {axes(limits.velocity)}, "
        f"a {axes(limits.acceleration)}, j {axes(limits.jerk)}; tool offset "
        f"{config.tool_offset} m; ours: optimizer {config.optimizer}, objective "
        f"{config.objective}, {config.optimizer_particles} x {config.optimizer_iterations}, "
        f"seed {args.seed}; samples at {args.rate:g} Hz"
    )
    have_ruckig, have_toppra = ruckig_available(), toppra_available()
    if not have_ruckig:
        print("NOTE: ruckig is not installed: its rows are skipped (requirements/bench.txt)")
    if not have_toppra:
        print("NOTE: toppra is not installed: its rows are skipped (requirements/bench.txt)")

    summary = []
    for case in CASES:
        shortest, probe_time = shortest_duration(case, config, args.seed)
        rows = [
            ours(case, config, kinematics, shortest, "ours, shortest T", args.seed, args.rate),
            ours(case, config, kinematics, LONG_DURATION, "ours, T = 3 s", args.seed, args.rate),
        ]
        if have_ruckig:
            rows += ruckig_rows(case, kinematics, limits, args.rate)
        if have_toppra:
            rows.append(toppra_row(case, kinematics, limits, args.rate, args.toppra_grid))
            rows.append(
                toppra_row(
                    case, kinematics, limits, args.rate, args.toppra_grid, args.spline_points
                )
            )
        print_case(case, rows, limits, shortest)
        print(
            f"   our shortest T {shortest:.6g} s from Infeasible at {TOO_SHORT} s "
            f"(that call: {1e3 * probe_time:.1f} ms)"
        )
        summary += findings(case, rows, limits, args.rate)

    print("\nFindings (computed from the rows above):")
    for line in summary:
        print(f"- {line}")
    print(f"\ntotal wall time {time.perf_counter() - began:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
