"""PNG plots of planned (and measured) moves: matplotlib's Agg canvas, no display, no rclpy.

One function per figure, each taking plain arrays and writing one PNG:

- :func:`plot_profiles`: per-axis position, velocity, acceleration and jerk against time with
  the limits drawn (the paper's Fig. 6-8), the arm's measured joint positions and velocities
  beside the plan when a run was recorded;
- :func:`plot_imu`: the tool's acceleration the IMU measured (gravity removed, zero-phase
  filtered, as ``fitness: sim`` measures it) against the planned one;
- :func:`plot_convergence`: best fitness per iteration of each optimiser run, with the
  baseline and the closed form where one exists (Fig. 9);
- :func:`plot_tool_path`: the tool point's path in 3-D with start, goal, via points and
  waypoints;
- :func:`plot_residual`: the payload's displacement against time (the residual after the move
  ends) and its residual amplitude against the slosh frequency, when a model or a recording
  gives them.

:func:`plot_plan_result` draws what ``python -m arm_traj_planner plan --plot DIR`` shows; the
ROS side (call.py, demo.py) converts its messages to these arrays first. Figures are built on
``matplotlib.figure.Figure`` (not pyplot), so nothing global is touched and any thread may draw.
"""

from __future__ import annotations

import contextlib
import math
from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .kinematics import GantryKinematics
from .measurement import STANDARD_GRAVITY, Recording, rotate_to_world, zero_phase_lowpass

FloatArray = NDArray[np.float64]
AXIS_LABELS = ("X", "Y", "Z", "Q")
LINEAR_UNITS = ("m", "m/s", "m/s²", "m/s³")
ANGULAR_UNITS = ("rad", "rad/s", "rad/s²", "rad/s³")
QUANTITIES = ("position", "velocity", "acceleration", "jerk")
PLANNED_STYLE: dict[str, Any] = {"color": "tab:blue", "linewidth": 1.6}
MEASURED_STYLE: dict[str, Any] = {"color": "tab:orange", "linewidth": 1.1, "alpha": 0.9}
LIMIT_STYLE: dict[str, Any] = {"color": "tab:red", "linestyle": "--", "linewidth": 1.0}
DPI = 100
# Units of the objectives whose values carry one (the others are ratios to the limits).
OBJECTIVE_UNITS = {"residual_vibration": "m", "duration": "s", "peak_accel": "m/s², rad/s² mixed"}
LIMIT_ON_SCALE = 4.0  # a limit is drawn to scale when within this factor of the signal's peak
# Least y range per row of plot_profiles (m or rad, /s, /s², /s³): below it a signal is flat.
MIN_SPAN = (2e-3, 2e-3, 2e-2, 2e-1)
DENSE_RATE_HZ = 1000.0  # plotted signals of a planned trajectory: fine enough for jerk steps


@dataclass(frozen=True)
class Signals:
    """Per-joint signals against time: time (N,) s; positions, velocities, accelerations,
    jerks (N, 4) in joint units (m, m/s, m/s², m/s³; rad... for Q)."""

    time: FloatArray
    positions: FloatArray
    velocities: FloatArray
    accelerations: FloatArray
    jerks: FloatArray


def signals_from_trajectory(trajectory: Any, rate_hz: float = DENSE_RATE_HZ) -> Signals:
    """Signals of anything with ``duration``, ``at_time`` and ``jerk_at`` (the core's
    Trajectory), sampled at ``rate_hz`` plus its end point."""
    count = max(2, math.ceil(float(trajectory.duration) * rate_hz) + 1)
    times = np.linspace(0.0, float(trajectory.duration), count)
    positions, velocities, accelerations = trajectory.at_time(times)
    jerks = np.asarray(trajectory.jerk_at(times), dtype=float)
    return Signals(times, positions, velocities, accelerations, jerks)


def signals_from_samples(
    time: Sequence[float],
    positions: Sequence[Sequence[float]],
    velocities: Sequence[Sequence[float]],
    accelerations: Sequence[Sequence[float]],
) -> Signals:
    """Signals of sampled points (a JointTrajectory's); jerk is the accelerations' finite
    difference, so it is an average over each sample interval."""
    t = np.asarray(time, dtype=float)
    a = np.asarray(accelerations, dtype=float)
    jerks = np.gradient(a, t, axis=0) if t.size > 1 else np.zeros_like(a)
    return Signals(
        t, np.asarray(positions, dtype=float), np.asarray(velocities, dtype=float), a, jerks
    )


def _figure(width: float, height: float) -> Any:
    import matplotlib

    matplotlib.use("Agg", force=False)  # no display needed; harmless if pyplot chose already
    from matplotlib.figure import Figure

    return Figure(figsize=(width, height), dpi=DPI, layout="constrained")


def _save(figure: Any, path: Path) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(path, dpi=DPI)
    return path


def _unit(axis: int, order: int) -> str:
    return (ANGULAR_UNITS if axis == 3 else LINEAR_UNITS)[order]


def _joint_label(joint_names: Sequence[str], axis: int) -> str:
    return f"{AXIS_LABELS[axis]} ({joint_names[axis]})" if axis < len(AXIS_LABELS) else ""


def plot_profiles(
    signals: Signals,
    joint_names: Sequence[str],
    limits: tuple[Sequence[float], Sequence[float], Sequence[float]],
    path: str | Path,
    title: str = "",
    measured: Recording | None = None,
) -> Path:
    """Fig. 6-8: a 4 x 4 grid, rows position / velocity / acceleration / jerk, one column per
    axis, the velocity, acceleration and jerk limits as dashed lines (an infinite limit, the
    trapezoid's jerk, is not drawn). With ``measured``: the arm's joint positions and their
    (filtered) velocities beside the plan."""
    figure = _figure(16, 11)
    grid = figure.subplots(4, len(joint_names), sharex=True)
    planned = (signals.positions, signals.velocities, signals.accelerations, signals.jerks)
    measured_rows: dict[int, tuple[FloatArray, FloatArray]] = {}
    if measured is not None and measured.joint_times.size > 3:
        times = measured.joint_times
        rate = (times.size - 1) / max(float(times[-1] - times[0]), 1e-9)
        measured_rows[0] = (times, measured.joint_positions)
        smooth = zero_phase_lowpass(measured.joint_positions, min(20.0, 0.45 * rate), rate)
        measured_rows[1] = (times, np.gradient(smooth, times, axis=0))
    for order in range(4):
        for axis in range(len(joint_names)):
            ax = grid[order][axis]
            ax.plot(signals.time, planned[order][:, axis], label="planned", **PLANNED_STYLE)
            if order in measured_rows:
                times, values = measured_rows[order]
                ax.plot(times, values[:, axis], label="measured (sim)", **MEASURED_STYLE)
            if order >= 1:
                limit = float(limits[order - 1][axis])
                peak = float(np.max(np.abs(planned[order][:, axis]), initial=0.0))
                if math.isfinite(limit) and limit <= LIMIT_ON_SCALE * max(peak, 1e-12):
                    ax.axhline(limit, **LIMIT_STYLE)
                    ax.axhline(-limit, **LIMIT_STYLE)
                elif math.isfinite(limit):
                    # Drawn to scale, a limit far above the signal would flatten it to a line.
                    ax.text(
                        0.98,
                        0.95,
                        f"limit ±{limit:g} (off scale)",
                        transform=ax.transAxes,
                        ha="right",
                        va="top",
                        color=LIMIT_STYLE["color"],
                        fontsize=9,
                    )
            ax.set_ylabel(f"{QUANTITIES[order]} ({_unit(axis, order)})")
            ax.grid(True, alpha=0.3)
            _readable_span(ax, MIN_SPAN[order])
            if order == 0:
                ax.set_title(_joint_label(joint_names, axis))
            if order == 3:
                ax.set_xlabel("time (s)")
    from matplotlib.lines import Line2D

    handles = [Line2D([], [], **PLANNED_STYLE)]
    labels = ["planned"]
    if measured_rows:
        handles.append(Line2D([], [], **MEASURED_STYLE))
        labels.append("measured on the simulated arm (velocity: filtered derivative)")
    handles.append(Line2D([], [], **LIMIT_STYLE))
    labels.append("limit")
    figure.legend(handles, labels, loc="outside lower center", ncols=len(labels))
    figure.suptitle(title or "planned motion per axis")
    return _save(figure, Path(path))


def _readable_span(ax: Any, min_span: float) -> None:
    """No offset notation, and at least ``min_span`` of y range: an axis that barely moves
    (Z on a level arc) would otherwise blow micrometres of servo sag up to full height."""
    ax.ticklabel_format(axis="y", useOffset=False)
    low, high = ax.get_ylim()
    if high - low < min_span:
        middle = 0.5 * (low + high)
        ax.set_ylim(middle - 0.5 * min_span, middle + 0.5 * min_span)


def planned_tool_acceleration(signals: Signals, tool_offset: float) -> FloatArray:
    """(N, 4): the tool point's planned linear acceleration in the world (m/s², X Y Z) and
    Q's angular acceleration (rad/s²), from the joints (the IMU sits at the tool point, off
    the Q axis: x = jx + d cos q, y = jy + d sin q)."""
    q = signals.positions[:, 3]
    q1 = signals.velocities[:, 3]
    q2 = signals.accelerations[:, 3]
    result = signals.accelerations.copy()
    result[:, 0] -= tool_offset * (np.cos(q) * q1**2 + np.sin(q) * q2)
    result[:, 1] -= tool_offset * (np.sin(q) * q1**2 - np.cos(q) * q2)
    return result


def measured_tool_acceleration(
    recording: Recording, cutoff_hz: float = 20.0, gravity: float = STANDARD_GRAVITY
) -> tuple[FloatArray, FloatArray]:
    """(times (M,), (M, 4)): the IMU's specific force rotated into the world, gravity removed
    and zero-phase filtered (X, Y, Z, m/s²), and the derivative of the filtered yaw rate (Q,
    rad/s²): what measurement.measure() takes the peaks of."""
    times = recording.imu_times
    rate = (times.size - 1) / max(float(times[-1] - times[0]), 1e-9)
    cutoff = min(cutoff_hz, 0.45 * rate)
    world = rotate_to_world(recording.imu_orientation_xyzw, recording.imu_linear_acceleration)
    linear = zero_phase_lowpass(world - np.array([0.0, 0.0, gravity]), cutoff, rate)
    yaw_rate = rotate_to_world(recording.imu_orientation_xyzw, recording.imu_angular_velocity)
    yaw = zero_phase_lowpass(yaw_rate[:, 2], cutoff, rate)
    return times, np.column_stack([linear, np.gradient(yaw, times)])


def plot_imu(
    signals: Signals,
    recording: Recording,
    tool_offset: float,
    path: str | Path,
    title: str = "",
    cutoff_hz: float = 20.0,
) -> Path:
    """The tool's measured acceleration (IMU) against the planned, per axis."""
    figure = _figure(14, 8)
    grid = figure.subplots(2, 2, sharex=True)
    planned = planned_tool_acceleration(signals, tool_offset)
    times, measured = measured_tool_acceleration(recording, cutoff_hz)
    for axis in range(4):
        ax = grid[axis // 2][axis % 2]
        ax.plot(signals.time, planned[:, axis], label="planned (tool point)", **PLANNED_STYLE)
        ax.plot(times, measured[:, axis], label=f"IMU, {cutoff_hz:g} Hz low-pass", **MEASURED_STYLE)
        kind = "angular acceleration" if axis == 3 else "acceleration"
        ax.set_title(f"{AXIS_LABELS[axis]}: tool {kind}")
        ax.set_ylabel(f"{kind} ({_unit(axis, 2)})")
        ax.grid(True, alpha=0.3)
        _readable_span(ax, MIN_SPAN[2])
        if axis >= 2:
            ax.set_xlabel("time (s)")
    handles, labels = grid[0][0].get_legend_handles_labels()
    figure.legend(handles, labels, loc="outside lower center", ncols=len(labels))
    figure.suptitle(title or "tool acceleration: measured on the simulated arm vs planned")
    return _save(figure, Path(path))


def plot_convergence(
    runs: Sequence[tuple[str, Sequence[float]]],
    path: str | Path,
    baseline: float | None = None,
    closed_form: float | None = None,
    objective: str = "fitness",
    title: str = "",
) -> Path:
    """Fig. 9: the best fitness after each iteration, one line per optimiser run, with the
    baseline's and the closed form's values as horizontal lines."""
    figure = _figure(10, 6)
    ax = figure.subplots()
    markers = "osd^v<>"
    for index, (label, history) in enumerate(runs):
        iterations = np.arange(1, len(history) + 1)
        ax.plot(iterations, history, marker=markers[index % len(markers)], label=label)
    if baseline is not None and math.isfinite(baseline):
        ax.axhline(baseline, color="tab:gray", linestyle="--", label=f"baseline {baseline:.4g}")
    if closed_form is not None and math.isfinite(closed_form):
        ax.axhline(
            closed_form, color="tab:green", linestyle=":", label=f"closed form {closed_form:.4g}"
        )
    ax.set_xlabel("iteration")
    unit = OBJECTIVE_UNITS.get(objective, "")
    ax.set_ylabel(f"best {objective}{f' ({unit})' if unit else ''} so far (lower is better)")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best")
    ax.set_title(title or "convergence of the best fitness")
    return _save(figure, Path(path))


def plot_tool_path(
    signals: Signals,
    tool_offset: float,
    path: str | Path,
    via: Sequence[float] = (),
    waypoints: Sequence[float] = (),
    title: str = "",
) -> Path:
    """The tool point's path in 3-D (m), from the joints, with start, goal, via points (3
    values each, flat) and waypoints (4 each, flat) marked, and its shadow on the floor."""
    pose = GantryKinematics(tool_offset).joints_to_pose(signals.positions)
    figure = _figure(10, 8)
    ax = figure.add_subplot(projection="3d")
    x, y, z = pose[:, 0], pose[:, 1], pose[:, 2]
    floor = float(np.min(z)) - 0.01
    ax.plot(x, y, np.full_like(z, floor), color="tab:gray", linewidth=0.8, label="floor shadow")
    ax.plot(x, y, z, label="tool path", **PLANNED_STYLE)
    ax.scatter(*pose[0, :3], color="tab:green", s=60, label="start", depthshade=False)
    ax.scatter(*pose[-1, :3], color="tab:red", s=60, label="goal", depthshade=False)
    if len(via):
        points = np.asarray(via, dtype=float).reshape(-1, 3)
        ax.scatter(*points.T, color="tab:orange", marker="x", s=80, label="via", depthshade=False)
    if len(waypoints):
        points = np.asarray(waypoints, dtype=float).reshape(-1, 4)[:, :3]
        ax.scatter(
            *points.T, color="tab:purple", marker="s", s=40, label="waypoints", depthshade=False
        )
    spans = [max(float(np.ptp(v)), 0.02) for v in (x, y, np.append(z, floor))]
    ax.set_box_aspect(spans)
    from matplotlib.ticker import MaxNLocator

    for axis in (ax.xaxis, ax.yaxis, ax.zaxis):
        axis.set_major_locator(MaxNLocator(4))
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_zlabel("z (m)")
    ax.legend(loc="upper left")
    ax.set_title(title or "tool point path")
    return _save(figure, Path(path))


def plot_residual(
    path: str | Path,
    series: Sequence[tuple[str, Any, Any]],
    move_end: float,
    frequencies: Any = (),
    residuals: Sequence[tuple[str, Any]] = (),
    band: tuple[float, float] | None = None,
    title: str = "",
) -> Path:
    """The payload's displacement (m, drawn in mm) against time, one line per
    (label, time s, displacement m) in ``series``, the move's end marked: what follows it is
    the residual slosh. With ``frequencies`` (Hz) and ``residuals`` ((label, residual m at each
    frequency), ...): a second panel, residual against the slosh mode's frequency, the guarded
    ``band`` (Hz) shaded. Arrays are (N,) sequences or numpy arrays."""
    with_spectrum = len(frequencies) > 0 and len(residuals) > 0
    figure = _figure(14 if with_spectrum else 10, 6)
    axes = figure.subplots(1, 2 if with_spectrum else 1)
    left = axes[0] if with_spectrum else axes
    # One colour per plan in both panels, whichever panel has it.
    names = list(dict.fromkeys([label for label, _, _ in series] + [r[0] for r in residuals]))
    color = {name: f"C{index % 10}" for index, name in enumerate(names)}
    for label, t, values in series:
        left.plot(
            t, 1e3 * np.asarray(values, dtype=float), label=label, linewidth=1.3, color=color[label]
        )
    left.axvline(move_end, color="tab:gray", linestyle="--", label="move ends")
    left.set_xlabel("time (s)")
    left.set_ylabel("payload displacement (mm)")
    left.grid(True, alpha=0.3)
    left.set_title("payload displacement against time")
    if with_spectrum:
        right = axes[1]
        floor = 1e-9  # mm: a log axis needs a floor; a residual below it reads as this
        for label, values in residuals:
            right.plot(
                frequencies,
                np.maximum(1e3 * np.asarray(values, dtype=float), floor),
                linewidth=1.3,
                color=color[label],
                label=None if label in {name for name, _, _ in series} else label,
            )
        if band is not None:
            right.axvspan(*band, color="tab:green", alpha=0.15, label="guarded band")
        right.set_yscale("log")
        right.set_xlabel("slosh mode frequency (Hz)")
        right.set_ylabel("residual amplitude (mm, log scale)")
        right.grid(True, which="both", alpha=0.3)
        right.set_title("residual against the mode's frequency")
    handles, labels = left.get_legend_handles_labels()
    if with_spectrum and band is not None:
        more_handles, more_labels = axes[1].get_legend_handles_labels()
        handles, labels = handles + more_handles, labels + more_labels
    figure.legend(handles, labels, loc="outside lower center", ncols=min(len(labels), 4))
    figure.suptitle(title or "residual slosh")
    return _save(figure, Path(path))


def plot_boxes(
    path: str | Path,
    groups: Sequence[tuple[str, Sequence[float]]],
    xlabel: str,
    title: str,
    references: Sequence[tuple[str, float]] = (),
) -> Path:
    """One horizontal box per (label, values over seeds) (median, quartiles, whiskers at 1.5
    IQR, every seed as a dot), with vertical reference lines (label, value), e.g. the
    baseline ('before') and a closed-form floor. For the paper's Tables 1-2 over seeds."""
    figure = _figure(11, 0.55 * len(groups) + 2.2)
    ax = figure.subplots()
    values = [np.asarray(v, dtype=float) for _, v in groups]
    positions = np.arange(len(groups), 0, -1)
    ax.boxplot(values, positions=positions, orientation="horizontal", widths=0.6, showfliers=False)
    for position, data in zip(positions, values, strict=True):
        jitter = np.linspace(-0.15, 0.15, data.size) if data.size > 1 else np.zeros(1)
        ax.scatter(data, position + jitter, s=10, color="tab:blue", alpha=0.6, zorder=3)
    styles = ("--", ":", "-.")
    colors = ("tab:gray", "tab:green", "tab:red")
    for index, (label, value) in enumerate(references):
        if math.isfinite(value):
            ax.axvline(
                value,
                linestyle=styles[index % 3],
                color=colors[index % 3],
                label=f"{label} {value:.4g}",
            )
    ax.set_yticks(positions, [label for label, _ in groups])
    ax.set_xlabel(xlabel)
    ax.grid(True, axis="x", alpha=0.3)
    if references:
        ax.legend(loc="best")
    ax.set_title(title)
    return _save(figure, Path(path))


def plot_plan_result(result: Any, request: Any, config: Any, directory: str | Path) -> list[Path]:
    """What ``plan --plot DIR`` writes: the profiles, the convergence (this run, and RTPPSO,
    PSO and GA at the same seed and budget for comparison, with the baseline and the closed
    form where one exists) and, for Cartesian moves, the tool path."""
    from .planner import PlanningError, plan

    out = Path(directory)
    signals = signals_from_trajectory(result.trajectory)
    limits = (config.max_velocity, config.max_acceleration, config.max_jerk)
    label = f"{result.motion} move, {result.profile}, {result.optimizer}, {result.objective}"
    written = [
        plot_profiles(
            signals, result.trajectory.joint_names, limits, out / "profiles.png", title=label
        )
    ]
    if result.fitness_source == "model":
        runs = []
        if result.fitness_history:
            runs.append((f"{result.optimizer} (this plan)", result.fitness_history))
        # The paper's Fig. 9: the three optimisers from random swarms (no closed-form or
        # baseline seed), same seed and budget.
        unseeded = replace(config, optimizer_seed_closed_form=False, optimizer_seed_baseline=False)
        for method in ("rtppso", "pso", "ga"):
            try:
                other = plan(replace(request, optimizer=method), unseeded)
            except PlanningError:
                continue
            runs.append((f"{method}, unseeded", other.fitness_history))
        closed_form = None
        with contextlib.suppress(PlanningError):  # no closed form for this move and objective
            closed_form = plan(replace(request, optimizer="analytic"), config).fitness
        written.append(
            plot_convergence(
                runs,
                out / "convergence.png",
                baseline=result.baseline_fitness,
                closed_form=closed_form,
                objective=result.objective,
                title=f"convergence: {label}",
            )
        )
    if result.motion != "joint":
        waypoints = getattr(request, "waypoints", ())
        written.append(
            plot_tool_path(
                signals,
                config.tool_offset,
                out / "tool_path.png",
                via=request.via,
                waypoints=waypoints,
                title=f"tool path: {label}",
            )
        )
    return written
