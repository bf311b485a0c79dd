"""`make demo`: the paper's scenario end to end on the simulated arm.

1. Bring up the planner and the simulated arm (two processes, as bringup.py starts them).
2. A joint move, a line and an arc, each planned as the baseline (the hand-tuned one-third
   rule), on the paper's objective (RTPPSO, least peak acceleration, Eq. 27) and on the
   planner's default objective (PLAN_VARIANTS).
3. The joint move once more by RTPPSO on ``fitness: sim`` (every candidate measured on the
   arm, objective residual_vibration), through the optimize_trajectory action with a
   progress bar.
4. Every plan executed on the arm from its start, its sensors recorded.
5. One before/after table: per plan its duration, the tool's peak |a| and |j| and the
   payload's residual slosh, planned and measured (measured exactly as ``fitness: sim``
   measures: measurement.measure()).
6. The plots (profiles with the measured signals, IMU against plan, convergence, tool paths,
   residual slosh) written to a folder whose path is printed at the end.

Exits non-zero if anything failed. Needs no display (matplotlib's Agg canvas).
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from collections.abc import Sequence
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
import rclpy
from arm_traj_interfaces.action import OptimizeTrajectory
from rclpy.signals import SignalHandlerOptions

from . import plots
from . import ros_conversions as conv
from .bringup import launch
from .call import OptimizeCaller, ProgressBar, RunRecorder, node_parameters
from .client import PlannerClient
from .kinematics import GantryKinematics
from .measurement import Recording, measure
from .payload import PayloadMode, PayloadModel
from .planner import PlanRequest

GOAL_TOLERANCE = 1e-3  # m / rad: what the servo must reach at rest
STARTUP_TIMEOUT_S = 60.0
SETTLE_S = 1.0  # s recorded after each move's planned end: the payload's residual slosh
PLAN_TIMEOUT_S = 120.0
DEFAULT_OUTPUT = Path("build") / "demo"
SHIFT = "start shift"  # s the recording was moved to best match the plan (align_to_plan)


@dataclass(frozen=True)
class Move:
    """One move of the scenario (start and goal: axes for 'joint', tool pose otherwise)."""

    name: str
    request: PlanRequest


MOVES = (
    Move(
        "joint",
        PlanRequest(
            motion="joint", start=(0.1, 0.1, 0.05, 0.0), goal=(0.4, 0.3, 0.15, math.pi / 2)
        ),
    ),
    Move(
        "line",
        PlanRequest(motion="line", start=(0.1, 0.1, 0.05, 0.0), goal=(0.4, 0.3, 0.15, 0.0)),
    ),
    Move(
        "arc",
        PlanRequest(
            motion="arc",
            start=(0.4, 0.3, 0.1, 0.0),
            via=(0.3707, 0.3707, 0.1),
            goal=(0.3, 0.4, 0.1, 0.5),
        ),
    ),
)

# (folder, label, request fields over the move's): the baseline first: it is "before".
# "default" is whatever the node's YAML says (issue 9 makes it liquid-aware); "liquid" asks
# for the liquid-aware planning explicitly: the shaped profile on the payload model.
PLAN_VARIANTS: tuple[tuple[str, str, dict[str, Any]], ...] = (
    # The paper's S-curve named: the shipped default profile is 'shaped' (issue 9).
    ("baseline", "baseline", {"optimizer": "none", "profile": "scurve"}),
    (
        "paper",
        "paper: RTPPSO, min peak |a| (Eq. 27)",
        {"optimizer": "rtppso", "objective": "peak_accel", "profile": "scurve"},
    ),
    ("default", "node default, RTPPSO", {"optimizer": "rtppso"}),
    (
        "liquid",
        "liquid: shaped, residual (model)",
        {"optimizer": "rtppso", "profile": "shaped", "objective": "residual_vibration"},
    ),
)
SIM_VARIANT = (
    "sim",
    "RTPPSO on fitness: sim, residual",
    {"optimizer": "rtppso", "fitness": "sim", "objective": "residual_vibration"},
)


@dataclass
class Row:
    """One executed plan and what was planned and measured (units in the table's header)."""

    move: str
    label: str
    duration: float
    planned_acceleration: float
    planned_jerk: float
    planned_residual: float | None
    measured_acceleration: float | None = None
    measured_jerk: float | None = None
    measured_residual: float | None = None
    evaluations: int = 0
    planning_time: float = 0.0
    phases: dict[str, float] = field(default_factory=dict)  # wall s of reset, plan, run, plot


def _planned_tool_peaks(response: Any, tool_offset: float) -> tuple[float, float]:
    """Peak |a| (m/s²) and |j| (m/s³) of the tool point over X, Y, Z, from the points sent
    (jerk: finite difference at the sample rate)."""
    _, times, positions, velocities, accelerations = conv.trajectory_from_msg(response.trajectory)
    signals = plots.signals_from_samples(times, positions, velocities, accelerations)
    tool = plots.planned_tool_acceleration(signals, tool_offset)[:, :3]
    jerk = np.gradient(tool, signals.time, axis=0)
    return float(np.max(np.linalg.norm(tool, axis=1))), float(np.max(np.linalg.norm(jerk, axis=1)))


class SentTrajectory:
    """The trajectory the arm follows: the points sent, interpolated by JTC's rules (quintic
    where positions, velocities and accelerations are given: sim_bridge's follower), with the
    ``duration`` and ``at_time`` the payload model takes."""

    def __init__(self, response: Any) -> None:
        from sim_bridge.trajectory_follower import TrajectoryFollower, TrajectoryPoints

        _, times, positions, velocities, accelerations = conv.trajectory_from_msg(
            response.trajectory
        )
        count = len(times)
        points = TrajectoryPoints(
            np.asarray(times),
            np.asarray(positions),
            np.asarray(velocities),
            np.asarray(accelerations),
            np.ones(count, dtype=bool),
            np.ones(count, dtype=bool),
        )
        initial = (points.positions[0], np.zeros(4), np.zeros(4))
        self._follower = TrajectoryFollower(points, 0.0, initial)
        self.duration = float(times[-1])

    def at_time(self, t: Any) -> tuple[Any, Any, Any]:
        return self._follower.reference_table(np.asarray(t, dtype=float))


def _planned_positions_at(response: Any) -> Any:
    """t -> planned joint positions (N, 4), linear between the points sent."""
    _, times, positions, _, _ = conv.trajectory_from_msg(response.trajectory)
    t, p = np.asarray(times), np.asarray(positions)

    def at(query: Any) -> Any:
        q = np.clip(np.asarray(query, dtype=float), t[0], t[-1])
        return np.column_stack([np.interp(q, t, p[:, axis]) for axis in range(p.shape[1])])

    return at


def _start_joints(request: PlanRequest, kinematics: GantryKinematics) -> list[float]:
    if request.motion == "joint":
        return list(request.start)
    return [float(v) for v in kinematics.pose_to_joints(np.asarray(request.start))]


def align_to_plan(
    recording: Recording, planned_positions_at: Any, search: float = 0.25, step: float = 0.002
) -> tuple[Recording, float]:
    """The recording shifted in time so its joint positions best match the plan's (least
    squares over shifts of -search..+search s, in ``step`` s), and that shift (s). The start
    stamp of an executed plan is only known to a few tens of ms (the first joint state after
    the reply); this puts the move's end, where the residual starts, where it belongs."""
    times = recording.joint_times
    measured = recording.joint_positions
    best_shift, best_error = 0.0, math.inf
    for shift in np.arange(-search, search + 0.5 * step, step):
        planned = np.asarray(planned_positions_at(times - shift))
        error = float(np.mean((measured - planned) ** 2))
        if error < best_error:
            best_shift, best_error = float(shift), error
    return (
        replace(
            recording,
            joint_times=recording.joint_times - best_shift,
            imu_times=recording.imu_times - best_shift,
            payload_times=recording.payload_times - best_shift,
        ),
        best_shift,
    )


class Demo:
    def __init__(self, client: PlannerClient, output: Path, seed: int) -> None:
        self.client = client
        self.output = output
        self.seed = seed
        self.caller = OptimizeCaller(client.node)
        self.recorder = RunRecorder(client.node, ("joint_x", "joint_y", "joint_z", "joint_q"))
        payload = node_parameters(
            client.node,
            "planner",
            ["payload_frequency_hz", "payload_damping_ratio", "payload_frequency_band"],
        )
        self.payload = PayloadModel(
            PayloadMode(
                float(payload["payload_frequency_hz"]),
                float(payload["payload_damping_ratio"]),
                float(payload["payload_frequency_band"]),
            ),
            float(node_parameters(client.node, "planner", ["tool_offset"])["tool_offset"]),
        )
        self.spectra: dict[tuple[str, str], Any] = {}
        defaults = node_parameters(client.node, "planner", ["profile", "objective"])
        self.default_label = f"default: {defaults['profile']}, {defaults['objective']}"
        parameters = node_parameters(
            client.node,
            "planner",
            ["tool_offset", "max_velocity", "max_acceleration", "max_jerk", "sim_filter_cutoff_hz"],
        )
        self.tool_offset = float(parameters["tool_offset"])
        self.cutoff = float(parameters["sim_filter_cutoff_hz"])
        self.limits = (
            parameters["max_velocity"],
            parameters["max_acceleration"],
            parameters["max_jerk"],
        )
        self.kinematics = GantryKinematics(self.tool_offset)
        self.rows: list[Row] = []
        self.recordings: dict[tuple[str, str], Recording] = {}
        self.failures: list[str] = []
        self._painter = ThreadPoolExecutor(max_workers=1, thread_name_prefix="plots")
        self._pending: list[Future[list[Path]]] = []

    def finish_plots(self) -> list[Path]:
        """Wait for the plots drawn in the background; returns every file written."""
        files = [path for future in self._pending for path in future.result()]
        self._painter.shutdown()
        return files

    def run_plan(
        self, move: Move, folder: str, label: str, fields: dict[str, Any], use_action: bool
    ) -> Row | None:
        """Reset the arm to the move's start, plan with execute, record, measure, plot."""
        clock = time.monotonic()
        phases: dict[str, float] = {}

        def lap(name: str) -> None:
            nonlocal clock
            now = time.monotonic()
            phases[name] = now - clock
            clock = now

        start = _start_joints(move.request, self.kinematics)
        reset = self.client.reset(start)
        if not reset.success or self.client.wait_for_positions(start, GOAL_TOLERANCE, 5.0) is None:
            self.failures.append(f"{move.name}/{label}: reset to {start} failed: {reset.message}")
            return None
        self.recorder.wait_first(5.0)
        lap("reset")
        request = PlanRequest(**{**move.request.__dict__, "seed": self.seed, **fields})
        if use_action:
            goal = conv.request_to_msg(request, OptimizeTrajectory.Goal())
            goal.execute = True
            bar = ProgressBar(enabled=True)
            outcome = self.caller.run(goal, PLAN_TIMEOUT_S, on_feedback=bar)
            bar.close()
            response = outcome.result
            if response is None or outcome.cancelled:
                self.failures.append(f"{move.name}/{label}: no result from the action")
                return None
        else:
            message = conv.request_to_msg(request, self._service_request())
            values = {name: getattr(message, name) for name in message.get_fields_and_field_types()}
            values["execute"] = True
            response = self.client.plan(timeout=PLAN_TIMEOUT_S, **values)
        started = self.recorder.stamp_after(time.monotonic())
        lap("plan")
        if response.error_code != 0:
            self.failures.append(f"{move.name}/{label}: planning failed: {response.message}")
            return None
        end = list(response.trajectory.points[-1].positions)
        if self.client.wait_for_positions(end, GOAL_TOLERANCE, response.duration + 10.0) is None:
            self.failures.append(f"{move.name}/{label}: the arm did not reach {end}")
            return None
        time.sleep(SETTLE_S)
        lap("run")
        recording = (
            None
            if started is None
            else self.recorder.recording(started, started + response.duration + SETTLE_S)
        )
        acceleration, jerk = _planned_tool_peaks(response, self.tool_offset)
        sent = SentTrajectory(response)
        mode = self.payload.mode
        # What the payload sensor would read after the end at the nominal mode, as measured.
        planned_residual = self.payload.largest_after(sent, mode.frequency_hz, SETTLE_S)
        self.spectra[(move.name, label)] = self.payload.spectrum(sent, self.spectrum_grid())
        row = Row(
            move.name,
            label,
            response.duration,
            acceleration,
            jerk,
            planned_residual,
            evaluations=int(response.evaluations),
            planning_time=float(response.planning_time),
        )
        if recording is None:
            self.failures.append(f"{move.name}/{label}: too few sensor samples recorded")
        else:
            recording, shift = align_to_plan(recording, _planned_positions_at(response))
            phases[SHIFT] = shift
            measured = measure(
                recording, _planned_positions_at(response), response.duration, self.cutoff
            )
            row.measured_acceleration = float(np.max(measured.peak_acceleration[:3]))
            row.measured_jerk = float(np.max(measured.peak_jerk[:3]))
            row.measured_residual = measured.residual_vibration
            self.recordings[(move.name, label)] = recording
        lap("measure")
        # Drawn while the arm runs the next plan (the figures are independent objects).
        self._pending.append(
            self._painter.submit(self._plot, move, folder, label, request, response, recording)
        )
        row.phases = phases
        self.rows.append(row)
        return row

    @staticmethod
    def _service_request() -> Any:
        from arm_traj_interfaces.srv import PlanTrajectory

        return PlanTrajectory.Request()

    def _plot(
        self,
        move: Move,
        name: str,
        label: str,
        request: PlanRequest,
        response: Any,
        recording: Recording | None,
    ) -> list[Path]:
        folder = self.output / move.name / name
        _, times, positions, velocities, accelerations = conv.trajectory_from_msg(
            response.trajectory
        )
        signals = plots.signals_from_samples(times, positions, velocities, accelerations)
        title = f"{move.name} move, {label}"
        written = [
            plots.plot_profiles(
                signals,
                list(response.trajectory.joint_names),
                self.limits,
                folder / "profiles.png",
                title,
                recording,
            )
        ]
        if recording is not None:
            written.append(
                plots.plot_imu(
                    signals, recording, self.tool_offset, folder / "imu.png", title, self.cutoff
                )
            )
        if len(response.fitness_history):
            written.append(
                plots.plot_convergence(
                    [(label, list(response.fitness_history))],
                    folder / "convergence.png",
                    baseline=response.baseline_fitness,
                    objective=request.objective or "fitness (node default objective)",
                    title=f"convergence: {title}",
                )
            )
        if move.request.motion != "joint":
            written.append(
                plots.plot_tool_path(
                    signals,
                    self.tool_offset,
                    folder / "tool_path.png",
                    via=move.request.via,
                    title=f"tool path: {title}",
                )
            )
        return written

    def spectrum_grid(self) -> Any:
        """Slosh frequencies (Hz) the planned residual is drawn against: 0.5 f .. 2 f."""
        f = self.payload.mode.frequency_hz
        return np.linspace(0.5 * f, 2.0 * f, 151)

    def plot_residuals(self) -> list[Path]:
        """Per move: the payload's displacement of every executed plan against time."""
        written = []
        for move in MOVES:
            series = []
            duration = 0.0
            for row in self.rows:
                recording = self.recordings.get((move.name, row.label))
                if row.move != move.name or recording is None or recording.payload_times.size < 2:
                    continue
                magnitude = np.linalg.norm(recording.payload_displacement, axis=1)
                series.append((row.label, recording.payload_times, magnitude))
                duration = max(duration, row.duration)
            if not series:
                continue
            spectra = [
                (row.label, self.spectra[(move.name, row.label)])
                for row in self.rows
                if row.move == move.name and (move.name, row.label) in self.spectra
            ]
            written.append(
                plots.plot_residual(
                    self.output / move.name / "residual.png",
                    series,
                    duration,
                    frequencies=self.spectrum_grid(),
                    residuals=spectra,
                    band=self.payload.mode.band_edges_hz,
                    title=f"{move.name} move: the payload's displacement, measured on the "
                    "simulated arm (left), and the residual the payload model predicts (right)",
                )
            )
        return written


def _value(value: float | None, scale: float = 1.0, digits: int = 3) -> str:
    return "-" if value is None or not math.isfinite(value) else f"{scale * value:.{digits}g}"


def table(rows: Sequence[Row]) -> str:
    """The before/after table: each plan against its move's baseline."""
    header = (
        f"{'move':<6}{'plan':<38}{'T (s)':>6}{'|a| plan':>10}{'|a| meas':>10}"
        f"{'|j| plan':>10}{'|j| meas':>10}{'slosh plan':>12}{'slosh meas':>12}{'evals':>7}"
    )
    lines = [header, "-" * len(header)]
    baselines = {row.move: row for row in rows if row.label == "baseline"}
    for row in rows:
        base = baselines.get(row.move)
        ratio = ""
        if (
            base is not None
            and row is not base
            and row.measured_residual
            and base.measured_residual
        ):
            ratio = f"  slosh x{row.measured_residual / base.measured_residual:.3g}"
        lines.append(
            f"{row.move:<6}{row.label[:37]:<38}{row.duration:>6.2f}"
            f"{_value(row.planned_acceleration):>10}{_value(row.measured_acceleration):>10}"
            f"{_value(row.planned_jerk):>10}{_value(row.measured_jerk):>10}"
            f"{_value(row.planned_residual, 1e3):>12}{_value(row.measured_residual, 1e3):>12}"
            f"{row.evaluations:>7}{ratio}"
        )
    lines.append(
        "units: |a| m/s², |j| m/s³: the tool point's peak over X, Y, Z (planned: from the points "
        "sent, jerk by finite difference; measured: IMU, gravity removed, "
        "zero-phase low-pass, as fitness: sim measures); slosh: the payload's largest "
        "displacement after the move ends, mm (planned: the payload model at its nominal "
        "frequency, on the points sent as JTC interpolates them); '-' = not available"
    )
    return "\n".join(lines)


def run(output: Path = DEFAULT_OUTPUT, seed: int = 1, sim: bool = True) -> int:
    began = time.monotonic()
    output = output.resolve()
    with launch(log_dir=output / "logs") as bringup:
        # No rclpy signal handler: Ctrl-C ends the demo through KeyboardInterrupt.
        rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
        client = PlannerClient("demo_client")
        demo: Demo | None = None
        try:
            if not client.wait_ready(STARTUP_TIMEOUT_S) or not OptimizeCaller(
                client.node
            ).wait_for_server(10.0):
                print(f"demo: nodes not ready after {STARTUP_TIMEOUT_S} s: {bringup.failed()}")
                return 1
            print(
                f"demo: planner and simulated arm up after {time.monotonic() - began:.1f} s "
                f"(their logs: {output / 'logs'})"
            )
            demo = Demo(client, output, seed)
            for move in MOVES:
                for folder, label, fields in PLAN_VARIANTS:
                    label = demo.default_label if folder == "default" else label
                    row = demo.run_plan(move, folder, label, fields, use_action=False)
                    _report(row, move, label)
            if sim:
                folder, label, fields = SIM_VARIANT
                print(f"demo: {MOVES[0].name} move by {label} (every candidate a trial on the arm)")
                row = demo.run_plan(MOVES[0], folder, label, fields, use_action=True)
                _report(row, MOVES[0], label)
            files = sorted(set(demo.finish_plots()) | set(demo.plot_residuals()))
            print()
            print(table(demo.rows))
            print(f"\n{len(files)} plots in {output}")
            for failure in demo.failures:
                print(f"demo: FAILED: {failure}")
            verdict = "OK" if not demo.failures else "FAILED"
            print(f"demo: {verdict} in {time.monotonic() - began:.1f} s (wall time)")
            return 1 if demo.failures else 0
        finally:
            if demo is not None:
                demo.recorder.close()
            client.close()
            rclpy.try_shutdown()


def _report(row: Row | None, move: Move, label: str) -> None:
    if row is None:
        print(f"demo: {move.name} / {label}: FAILED")
    else:
        print(
            f"demo: {move.name} / {label}: {row.duration:.2f} s, {row.evaluations} evaluations in "
            f"{row.planning_time:.2f} s, executed; slosh {_value(row.measured_residual, 1e3)} mm "
            f"(wall s: {', '.join(f'{k} {v:.1f}' for k, v in row.phases.items() if k != SHIFT)}"
            f"; recording shifted {1e3 * row.phases.get(SHIFT, 0.0):+.0f} ms onto the plan)"
        )


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--output", type=Path, default=DEFAULT_OUTPUT, help="folder for the plots")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--no-sim", action="store_true", help="skip the fitness: sim plan")
    arguments = parser.parse_args(argv)
    return run(arguments.output, arguments.seed, sim=not arguments.no_sim)


if __name__ == "__main__":
    sys.exit(main())
