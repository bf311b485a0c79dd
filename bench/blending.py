"""Issue 13: blended paths against stop-and-go, TOPP-RA and G1 arc blends (the portal move).

    .venv/bin/python bench/blending.py [--radius 0.03] [--budget 3.0] [--seed 1]
        [--png bench/blending.png] [--toppra-grid 2000]

The portal move (0.1, 0.1, 0.05, 0) -> (0.1, 0.1, 0.25, 0) -> (0.5, 0.4, 0.25, pi/2) ->
(0.5, 0.4, 0.05, pi/2), rows:

- ``stop-and-go``: plan(), motion path, blend radius 0 (at rest at both corners);
- ``G2 blended``: plan(), blend radius ``--radius`` at both corners (quintic blends);
- ``G1 arc blends``: the same timing machinery (blending.BlendedPath, shape 'arc') with
  circular blends tangent at the same entry/exit points; its acceleration steps where the
  curvature does, so its jerk is a spike, shown by finite differences at 1 kHz;
- ``TOPP-RA``: time-optimal path parameterisation (toppra 0.6, joint v and a limits, no jerk
  limit) on the G2 blended geometry (toppra.SplineInterpolator through joint waypoints at
  uniform arc length). It is time-optimal and so sets the lower bound on the duration.

Columns: the shortest duration (plan()'s INFEASIBLE answer; G1: the design's; TOPP-RA: its
own); at the budget (``--budget``, default 3 s): per-axis peak |a| and |j| (ours exact at
1 kHz; G1 and TOPP-RA by finite differences of 1 kHz accelerations, stretched to the budget);
the worst residual slosh over the band (4 Hz +- 10 %, 7 Hz +- 30 %, zeta 0.02); the largest
slosh displacement during the move; the largest deviation of the tool from the polyline.

Slosh model: ``slosh`` below, a damped second-order mode driven by the tool point's horizontal
acceleration, integrated exactly for piecewise-linear acceleration between 1 kHz samples; the
residual is the free-vibration amplitude after the move, the worst over 41 frequencies in the
band. (Issue 9's payload model, when on main, is the planner's; this one is the bench's.)

Also printed: shortest durations over radii for the portal move and for three 50 mm and three
100 mm legs (the issue's 37 % / 25 % "up to" figures), and ``--png``: the tool path in 3-D
(the polyline dashed) and the per-axis v, a, j of stop-and-go and blended at the budget.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from arm_traj_planner.blending import (
    BlendedPath,
    BlendPlanner,
    LinearLambda,
    polyline_deviation,
)
from arm_traj_planner.cartesian import DURATION_MARGIN, PathTrajectory
from arm_traj_planner.config import PlannerConfig, paper_config
from arm_traj_planner.families import axis_limits_from
from arm_traj_planner.kinematics import GantryKinematics
from arm_traj_planner.planner import Infeasible, PlanRequest, plan

FloatArray = NDArray[np.float64]

PORTAL = np.array(
    [
        (0.1, 0.1, 0.05, 0.0),
        (0.1, 0.1, 0.25, 0.0),
        (0.5, 0.4, 0.25, math.pi / 2),
        (0.5, 0.4, 0.05, math.pi / 2),
    ]
)
BANDS = ((4.0, 0.1), (7.0, 0.3))  # (Hz, relative half-width)
DAMPING = 0.02
BAND_POINTS = 41
RATE = 1000.0
AXES = ("x", "y", "z", "q")


def path_request(poses: FloatArray, radius: float, **fields: Any) -> PlanRequest:
    legs = len(poses) - 1
    return PlanRequest(
        motion="path",
        start=tuple(float(v) for v in poses[0]),
        waypoints=tuple(float(v) for v in poses[1:].ravel()),
        segment_motions=("line",) * legs,
        blend_radii=(radius,) if radius > 0 else (),
        **fields,
    )


def shortest_planned(
    poses: FloatArray, radius: float, config: PlannerConfig, **fields: Any
) -> float:
    """plan()'s shortest duration (its INFEASIBLE answer to a 1 ms budget)."""
    fields = {key: value for key, value in fields.items() if key != "objective"}
    try:
        plan(path_request(poses, radius, max_duration=1e-3, optimizer="none", **fields), config)
    except Infeasible as error:
        return float(error.shortest_duration)
    raise AssertionError("a 1 ms budget was feasible")


# ------------------------------------------------------------------------------ measures


@dataclass
class Row:
    label: str
    shortest: float
    t: FloatArray  # 1 kHz samples at the budget
    joints: FloatArray
    velocity: FloatArray
    acceleration: FloatArray
    jerk: FloatArray  # exact (ours) or finite differences
    jerk_exact: bool
    tool: FloatArray  # tool pose (N, 4)
    tool_acceleration: FloatArray  # (N, 3)
    trajectory: Any = None  # duration + at_time (joint space), for issue 9's payload model


def sample_times(duration: float, rate: float = RATE) -> FloatArray:
    return np.append(np.arange(0.0, duration, 1.0 / rate), duration)


def tool_acceleration(
    joints: FloatArray, velocity: FloatArray, acceleration: FloatArray, offset: float
) -> FloatArray:
    """Tool point acceleration (N, 3) from joint states (exact kinematics)."""
    q, qd, qdd = joints[:, 3], velocity[:, 3], acceleration[:, 3]
    accel = acceleration[:, :3].copy()
    accel[:, 0] -= offset * (np.cos(q) * qd**2 + np.sin(q) * qdd)
    accel[:, 1] -= offset * (np.sin(q) * qd**2 - np.cos(q) * qdd)
    return accel


def row_from_trajectory(
    label: str, shortest: float, trajectory: Any, kinematics: GantryKinematics
) -> Row:
    t = sample_times(float(trajectory.duration))
    joints, velocity, acceleration = trajectory.at_time(t)
    jerk = trajectory.jerk_at(t)
    return Row(
        label,
        shortest,
        t,
        joints,
        velocity,
        acceleration,
        jerk,
        True,
        kinematics.joints_to_pose(joints),
        tool_acceleration(joints, velocity, acceleration, kinematics.tool_offset),
        trajectory,
    )


class Stretched:
    """A TOPP-RA trajectory played uniformly slower to last ``duration`` s (joint space)."""

    def __init__(self, trajectory: Any, duration: float) -> None:
        self.inner = trajectory
        self.duration = float(duration)
        self.rate = float(trajectory.duration) / self.duration

    def at_time(self, t: Any) -> tuple[FloatArray, FloatArray, FloatArray]:
        inner_t = np.clip(np.asarray(t, dtype=float), 0.0, self.duration) * self.rate
        inner_t = np.minimum(inner_t, float(self.inner.duration))
        return (
            self.inner(inner_t, 0),
            self.inner(inner_t, 1) * self.rate,
            self.inner(inner_t, 2) * self.rate**2,
        )


def finite_difference_jerk(t: FloatArray, acceleration: FloatArray) -> FloatArray:
    jerk = np.zeros_like(acceleration)
    jerk[1:] = np.diff(acceleration, axis=0) / np.diff(t)[:, None]
    return jerk


def slosh(
    t: FloatArray, acceleration: FloatArray, frequency: float, damping: float
) -> tuple[float, float]:
    """(residual amplitude after the move, largest displacement during it) in m of the mode
    x'' + 2 zeta w x' + w^2 x = -a(t), per horizontal axis, combined as a vector; exact for
    acceleration linear between samples (state-transition matrices of the 2-state system)."""
    from scipy.linalg import expm

    w = 2.0 * math.pi * frequency
    system = np.array([[0.0, 1.0], [-(w**2), -2.0 * damping * w]])
    dt = float(np.median(np.diff(t)))
    # Augmented exponential: state, input u and its slope over one step (first-order hold).
    big = np.zeros((4, 4))
    big[:2, :2] = system * dt
    big[1, 2] = -dt  # input -a
    big[2, 3] = 1.0
    phi = expm(big)
    a_state, b0, b1 = phi[:2, :2], phi[:2, 2], phi[:2, 3]
    states = np.zeros((2, 2))  # [axis][x, v]
    largest = 0.0
    for k in range(len(t) - 1):
        step = t[k + 1] - t[k]
        for axis in range(2):
            a0 = acceleration[k, axis]
            slope = (acceleration[k + 1, axis] - a0) / step * dt if step > 0 else 0.0
            states[axis] = a_state @ states[axis] + b0 * a0 + b1 * slope
        largest = max(largest, float(math.hypot(states[0, 0], states[1, 0])))
    wd = w * math.sqrt(1.0 - damping**2)
    amplitudes = [math.hypot(x, (v + damping * w * x) / wd) for x, v in (states[0], states[1])]
    return float(math.hypot(*amplitudes)), largest


def band_slosh(row: Row, frequency: float, band: float) -> tuple[float, float]:
    """Worst residual and worst in-move displacement over the band (m)."""
    worst_residual = worst_during = 0.0
    for f in np.linspace(frequency * (1 - band), frequency * (1 + band), BAND_POINTS):
        residual, during = slosh(row.t, row.tool_acceleration, float(f), DAMPING)
        worst_residual = max(worst_residual, residual)
        worst_during = max(worst_during, during)
    return worst_residual, worst_during


# ----------------------------------------------------------------------------- the rows


def planned_row(
    label: str,
    poses: FloatArray,
    radius: float,
    budget: float,
    seed: int,
    config: PlannerConfig,
    **fields: Any,
) -> tuple[Row, Any]:
    shortest = shortest_planned(poses, radius, config, **fields)
    result = plan(path_request(poses, radius, max_duration=budget, seed=seed, **fields), config)
    kinematics = GantryKinematics(config.tool_offset)
    return row_from_trajectory(label, shortest, result.trajectory, kinematics), result


def arc_row(poses: FloatArray, radius: float, budget: float, config: PlannerConfig) -> Row:
    kinematics = GantryKinematics(config.tool_offset)
    limits = axis_limits_from(config.max_velocity, config.max_acceleration, config.max_jerk)
    path = BlendedPath(
        poses,
        (radius,) * (len(poses) - 2),
        limits,
        config.tool_offset,
        config.max_lateral_acceleration,
        shape="arc",
    )
    planner = BlendPlanner(path, kinematics, DURATION_MARGIN)
    fastest = planner.fastest()
    shortest = planner.shortest_duration()
    trajectory = PathTrajectory(fastest.path, kinematics, LinearLambda(budget))
    row = row_from_trajectory("G1 arc blends", shortest, trajectory, kinematics)
    row.jerk = finite_difference_jerk(row.t, row.acceleration)
    row.jerk_exact = False
    return row


def toppra_row(
    poses: FloatArray, radius: float, budget: float, config: PlannerConfig, grid: int
) -> Row | None:
    try:
        import logging

        import toppra
        import toppra.algorithm
        import toppra.constraint
    except ImportError:
        print("NOTE: toppra is not installed (requirements/bench.txt): its row is skipped")
        return None
    logging.getLogger("toppra").setLevel(logging.WARNING)
    kinematics = GantryKinematics(config.tool_offset)
    limits = axis_limits_from(config.max_velocity, config.max_acceleration, config.max_jerk)
    path = BlendedPath(
        poses,
        (radius,) * (len(poses) - 2),
        limits,
        config.tool_offset,
        config.max_lateral_acceleration,
    )
    # Joint waypoints at uniform arc length of the blended geometry (x, y, z; q follows).
    lam = np.linspace(0.0, 1.0, 20001)
    pose = path.pose(lam)
    arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(pose[:, :3], axis=0), axis=1))])
    s = np.linspace(0.0, arc[-1], 401)
    waypoints = kinematics.pose_to_joints(
        np.column_stack([np.interp(s, arc, pose[:, k]) for k in range(4)])
    )
    spline = toppra.SplineInterpolator(s / arc[-1], waypoints)
    v_max, a_max = np.array(config.max_velocity), np.array(config.max_acceleration)
    algorithm = toppra.algorithm.TOPPRA(
        [
            toppra.constraint.JointVelocityConstraint(np.column_stack([-v_max, v_max])),
            toppra.constraint.JointAccelerationConstraint(np.column_stack([-a_max, a_max])),
        ],
        spline,
        gridpoints=np.linspace(0.0, 1.0, grid + 1),
        parametrizer="ParametrizeConstAccel",
    )
    trajectory = algorithm.compute_trajectory(0.0, 0.0)
    if trajectory is None:
        print("NOTE: TOPP-RA found no parameterisation")
        return None
    optimal = float(trajectory.duration)
    stretched = Stretched(trajectory, budget)  # played slower, uniformly, to last the budget
    t = sample_times(budget)
    joints, velocity, acceleration = stretched.at_time(t)
    return Row(
        "TOPP-RA (no jerk limit)",
        optimal,
        t,
        joints,
        velocity,
        acceleration,
        finite_difference_jerk(t, acceleration),
        False,
        kinematics.joints_to_pose(joints),
        tool_acceleration(joints, velocity, acceleration, config.tool_offset),
        stretched,
    )


# ------------------------------------------------------------------------------- report


def fmt_axes(values: FloatArray, digits: int = 3) -> str:
    return "/".join(f"{float(v):.{digits}g}" for v in values)


def issue9_residuals(row: Row) -> list[float] | None:
    """Worst residual (m) over each band by issue 9's payload model (the planner's own), or
    None when it is not on this tree."""
    try:
        from arm_traj_planner.payload import PayloadMode, PayloadModel  # type: ignore[attr-defined]
    except ImportError:
        return None
    values = []
    for frequency, band in BANDS:
        model = PayloadModel(PayloadMode(frequency, DAMPING, band), PlannerConfig().tool_offset)
        values.append(model.worst_in_band(row.trajectory)[0])
    return values


def report(rows: list[Row], poses: FloatArray, budget: float) -> None:
    print(f"\nportal move at a {budget:g} s budget (x/y/z/q: m/s^2, rad/s^2; m/s^3, rad/s^3)")
    header = (
        f"{'row':<26}{'shortest s':>11}  {'peak |a| x/y/z/q':<28}{'peak |j| x/y/z/q':<30}"
        f"{'res 4Hz mm':>11}{'res 7Hz mm':>11}{'disp mm':>9}{'dev mm':>8}"
    )
    print(header)
    print("-" * len(header))
    for row in rows:
        peaks_a = np.abs(row.acceleration).max(axis=0)
        peaks_j = np.abs(row.jerk).max(axis=0)
        residuals, during = [], 0.0
        for frequency, band in BANDS:
            residual, displacement = band_slosh(row, frequency, band)
            residuals.append(residual)
            during = max(during, displacement)
        deviation = float(polyline_deviation(row.tool[:, :3], poses[:, :3]).max())
        jerk_note = "" if row.jerk_exact else " fd"
        print(
            f"{row.label:<26}{row.shortest:>11.4f}  {fmt_axes(peaks_a):<28}"
            f"{fmt_axes(peaks_j) + jerk_note:<30}{1e3 * residuals[0]:>11.4f}"
            f"{1e3 * residuals[1]:>11.4f}{1e3 * during:>9.3f}{1e3 * deviation:>8.3f}"
        )
    cross = [(row.label, issue9_residuals(row)) for row in rows if row.trajectory is not None]
    if cross and cross[0][1] is not None:
        print("cross-check, issue 9's payload model (payload.PayloadModel.worst_in_band), mm:")
        for label, values in cross:
            assert values is not None
            print(f"  {label:<26} 4 Hz {1e3 * values[0]:.4f}   7 Hz {1e3 * values[1]:.4f}")
    print(
        "res: worst residual slosh amplitude over the band (4 Hz +-10 %, 7 Hz +-30 %, zeta "
        f"{DAMPING}); disp: largest slosh displacement during the move, both bands; dev: "
        "largest tool distance from the polyline; fd: jerk by finite differences of 1 kHz "
        "accelerations (an acceleration step of da reads da / 1 ms)"
    )


def radius_sweep(config: PlannerConfig) -> None:
    print("\nshortest duration (s): blended vs stop-and-go, plan()'s INFEASIBLE answers")
    cases = {
        "portal": (PORTAL, (0.01, 0.03, 0.06, 0.1)),
        "three 50 mm legs": (
            np.array(
                [(0.1, 0.1, 0.05, 0), (0.1, 0.1, 0.1, 0), (0.15, 0.1, 0.1, 0), (0.15, 0.1, 0.05, 0)]
            ),
            (0.01, 0.02, 0.0249),
        ),
        "three 100 mm legs": (
            np.array(
                [(0.1, 0.1, 0.05, 0), (0.1, 0.1, 0.15, 0), (0.2, 0.1, 0.15, 0), (0.2, 0.1, 0.05, 0)]
            ),
            (0.02, 0.04, 0.0499),
        ),
    }
    for name, (poses, radii) in cases.items():
        stop = shortest_planned(poses, 0.0, config)
        cells = []
        for radius in radii:
            blended = shortest_planned(poses, radius, config)
            change = 100 * (blended / stop - 1)
            cells.append(f"r {1e3 * radius:g} mm: {blended:.4f} ({change:+.1f} %)")
        print(f"  {name:<18} stop-and-go {stop:.4f}; " + "; ".join(cells))


def plot(rows: list[Row], poses: FloatArray, png: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figure = plt.figure(figsize=(15, 13))
    grid = figure.add_gridspec(5, 3, height_ratios=[2.2, 1, 1, 1, 1])
    ax3d = figure.add_subplot(grid[0, :2], projection="3d")
    ax3d.plot(*poses[:, :3].T, "k--", lw=1, label="polyline (stop-and-go path)")
    colours = {
        "stop-and-go": "tab:blue",
        "G2 blended": "tab:red",
        "G1 arc blends": "tab:green",
        "TOPP-RA (no jerk limit)": "tab:purple",
    }
    for row in rows:
        if row.label == "G2 blended":
            ax3d.plot(*row.tool[:, :3].T, color=colours["G2 blended"], lw=2, label=row.label)
    ax3d.scatter(*poses[:, :3].T, color="k", s=12)
    ax3d.set_xlabel("x (m)")
    ax3d.set_ylabel("y (m)")
    ax3d.set_zlabel("z (m)")
    ax3d.set_title("portal move: tool path")
    ax3d.legend(loc="upper left")
    # A top view of the corners makes the blends visible at this scale.
    zoom = figure.add_subplot(grid[0, 2])
    for row in rows:
        if row.label in ("G2 blended", "G1 arc blends"):
            corner = poses[2, :3]
            near = np.linalg.norm(row.tool[:, :3] - corner, axis=1) < 0.06
            zoom.plot(
                np.linalg.norm(row.tool[near, :2] - corner[:2], axis=1)
                * np.sign(row.tool[near, 0] - corner[0] + 1e-12),
                row.tool[near, 2],
                color=colours[row.label],
                label=row.label,
            )
    zoom.plot([-0.06, 0.0, 0.0], [0.25, 0.25, 0.19], "k--", lw=1)
    zoom.set_aspect("equal")
    zoom.set_title("second corner, in its vertical plane (m)")
    zoom.legend(fontsize=8)
    labels = ("velocity", "acceleration", "jerk")
    for axis in range(4):
        for column, quantity in enumerate(labels):
            ax = figure.add_subplot(grid[axis + 1, column])
            for row in rows:
                if row.label not in ("stop-and-go", "G2 blended"):
                    continue
                values = (row.velocity, row.acceleration, row.jerk)[column][:, axis]
                ax.plot(row.t, values, color=colours[row.label], lw=1, label=row.label)
            units = ("m/s", "m/s^2", "m/s^3") if axis < 3 else ("rad/s", "rad/s^2", "rad/s^3")
            unit = units[column]
            ax.set_ylabel(f"{AXES[axis]} {quantity}\n({unit})", fontsize=8)
            if axis == 3:
                ax.set_xlabel("t (s)")
            if axis == 0 and column == 0:
                ax.legend(fontsize=8)
    figure.tight_layout()
    figure.savefig(png, dpi=80)
    print(f"\nwrote {png}")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--radius", type=float, default=0.03)
    parser.add_argument("--budget", type=float, default=3.0)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--toppra-grid", type=int, default=2000)
    parser.add_argument("--png", type=Path, default=None)
    parser.add_argument("--no-sweep", action="store_true")
    parser.add_argument(
        "--liquid",
        action="store_true",
        help="add issue 9's objective residual_vibration and profile shaped rows",
    )
    parser.add_argument("--shaped-budget", type=float, default=4.5)
    arguments = parser.parse_args(argv)
    # Issue 3's planner (S-curve, least normalised peak |a|) for every row that does not name
    # its profile or objective: the shipped default is issue 9's shaped/weighted one.
    # Blend wherever a radius is given (blend_policy 'always'): these rows compare the
    # blends themselves. The shipped 'objective' policy's choice has rows of its own below.
    config = replace(paper_config(), blend_policy="always")
    began = time.perf_counter()
    stop, _ = planned_row("stop-and-go", PORTAL, 0.0, arguments.budget, arguments.seed, config)
    blended, result = planned_row(
        "G2 blended", PORTAL, arguments.radius, arguments.budget, arguments.seed, config
    )
    rows = [stop, blended, arc_row(PORTAL, arguments.radius, arguments.budget, config)]
    topp = toppra_row(PORTAL, arguments.radius, arguments.budget, config, arguments.toppra_grid)
    if topp is not None:
        rows.append(topp)
    if arguments.liquid:
        rows.append(
            planned_row(
                "G2 blended, residual obj.",
                PORTAL,
                arguments.radius,
                arguments.budget,
                arguments.seed,
                config,
                objective="residual_vibration",
            )[0]
        )
    report(rows, PORTAL, arguments.budget)
    if arguments.liquid:
        shaped_budget = arguments.shaped_budget
        shaped_rows = [
            planned_row(label, PORTAL, radius, shaped_budget, arguments.seed, config, **fields)[0]
            for label, radius, fields in (
                ("stop-and-go", 0.0, {}),
                ("stop-and-go, shaped", 0.0, {"profile": "shaped"}),
                ("G2 blended", arguments.radius, {}),
                (
                    "G2 blended, residual obj.",
                    arguments.radius,
                    {"objective": "residual_vibration"},
                ),
            )
        ]
        default = PlannerConfig()
        for label, fields in (
            ("dflt weighted", {}),
            ("dflt residual", {"objective": "residual_vibration"}),
        ):
            chosen = plan(
                path_request(
                    PORTAL, arguments.radius, max_duration=shaped_budget, seed=1, **fields
                ),
                default,
            )
            choice = "stop-and-go" if chosen.message.startswith("stopped") else "blended"
            kinematics = GantryKinematics(default.tool_offset)
            shortest = shortest_planned(PORTAL, arguments.radius, default, **fields)
            shaped_rows.append(
                row_from_trajectory(f"{label}: {choice}", shortest, chosen.trajectory, kinematics)
            )
        print(f"\nwith issue 9's liquid-aware planning, at {shaped_budget:g} s (shaped needs more")
        print("than 3 s here: its shaper adds about 0.5 s per stop-and-go segment; blends are not")
        print("shaped). dflt: the shipped default planner, its blend_policy 'objective' choosing")
        report(shaped_rows, PORTAL, shaped_budget)
    print(
        f"G2 blended plan at {arguments.budget:g} s: fitness {result.fitness:.4g} "
        f"({result.objective}), baseline {result.baseline_fitness:.4g}, "
        f"{result.evaluations} evaluations, {1e3 * result.planning_time:.0f} ms"
    )
    if not arguments.no_sweep:
        radius_sweep(config)
    if arguments.png:
        plot(rows, PORTAL, arguments.png)
    print(f"\nbench time {time.perf_counter() - began:.1f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
