"""The simulated arm through ROS: real-time factor, evaluations/s, fan-out, tracking.

Run it inside the project's environment (it starts node processes; the fan-out part needs
root for network namespaces and is skipped, saying why, without):

    bash scripts/run.sh python bench/sim.py

Prints, each from this run (the machine may be shared: every ratio is against a reference
measured in the same run, and CPU seconds per process are printed beside wall times):
* one trial's real-time factor (reset -> trajectory -> settled, the default move, payload on)
  at 240 Hz and 1 kHz: bare GantrySim (set_reference + step per step, and the whole trial as
  one table through GantrySim.run), the sim node through ROS with the recording in one reply
  (trial_transport record, the default) and with the streamed topics (stream); node / bare;
* candidate evaluations per second of ``fitness: sim`` through ROS: a 7x9 RTPPSO plan at the
  shipped defaults (config/*.yaml) on 1 arm, on 2 arms, and on 1 arm at 1 kHz; evaluations/s
  per arm and per core, CPU seconds per evaluation of each process, the 2-arm gain;
* the fan-out over DDS between two network namespaces (bench/fanout.py): gain and equality;
* tracking of the default move executed in real time (1 kHz arm, paced) from /joint_states;
* the measured peak accelerations (trial, 240 Hz and 1 kHz) against the planned ones.
"""

from __future__ import annotations

import os
import sys
import tempfile
import threading
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))  # bench/fanout.py

import rclpy
from arm_traj_interfaces.srv import PlanTrajectory
from fanout import cpu_seconds, fanout_unavailable, print_fanout, run_fanout
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import QoSProfile, QoSReliabilityPolicy
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory

from arm_traj_planner import config as cfg
from arm_traj_planner import ros_conversions as conv
from arm_traj_planner.bringup import Bringup, launch, node_commands
from arm_traj_planner.client import call_service
from arm_traj_planner.planner import PlanRequest, ResultCode, plan
from arm_traj_planner.sim_evaluator import DrainedSubscriptions, SimEvaluator
from arm_traj_planner.trajectory import sample
from sim_bridge.gantry_sim import GantrySim, SimConfig

START = [0.1, 0.1, 0.05, 0.0]
GOAL = [0.4, 0.3, 0.15, 1.5708]
JOINTS = ["joint_x", "joint_y", "joint_z", "joint_q"]
SETTLE_S = 1.0
TRIALS = 20
REPEATS = 2  # plans per configuration; the best wall time is kept
LOGS = Path(tempfile.mkdtemp(prefix="bench_sim_"))


def default_trajectory() -> Any:
    return plan(
        PlanRequest(start=START, goal=GOAL, optimizer="none"), cfg.paper_config()
    ).trajectory


def bare_core_rtf(rate_hz: float, trajectory: Any, repeats: int = 5) -> tuple[float, float, float]:
    """RTFs of GantrySim alone (payload on) over the move + settle time, best of ``repeats``:
    (set_reference + step every step, as before issue 12; the trial as one table, run();
    the step loop's CPU-time RTF, sim seconds per CPU second)."""
    steps = round((trajectory.duration + SETTLE_S) * rate_hz)
    times = np.arange(steps) / rate_hz
    p, v, a = trajectory.at_time(np.minimum(times, trajectory.duration))
    every = tuple(max(1, round(rate_hz / r)) for r in (50.0, 120.0, 60.0))  # trial rates
    best_steps = best_table = best_cpu = np.inf
    with GantrySim(SimConfig(physics_rate_hz=rate_hz)) as sim:
        for _ in range(repeats):
            sim.reset(START)
            began, cpu = time.perf_counter(), time.process_time()
            for k in range(steps):
                sim.set_reference(p[k].tolist(), v[k].tolist(), a[k].tolist())
                sim.step()
            best_steps = min(best_steps, time.perf_counter() - began)
            best_cpu = min(best_cpu, time.process_time() - cpu)
            sim.reset(START)
            began = time.perf_counter()
            sim.run(p, v, a, every)  # type: ignore[arg-type]
            best_table = min(best_table, time.perf_counter() - began)
    return steps / rate_hz / best_steps, steps / rate_hz / best_table, steps / rate_hz / best_cpu


def start_sim(name: str, overrides: list[str]) -> Bringup:
    bringup = Bringup()
    _, command = node_commands(sims=1, sim_overrides=overrides)[1]
    bringup.start(name, [*command, "-r", f"__ns:=/{name}"], log_dir=LOGS)
    return bringup


def node_trial_figures(
    node: Any, rate_hz: float, trajectory: Any
) -> tuple[dict[str, float], dict[str, float], Any]:
    """({transport: median trial RTF through ROS}, {transport: the sim process's CPU-time RTF},
    measurement) on a sim node at ``rate_hz``, the two transports' trials interleaved so that
    both see the same machine load."""
    name = f"bench_{int(rate_hz)}hz"
    sim = start_sim(name, [f"physics_rate_hz:={rate_hz}"])
    # A node each: an evaluator's channel nodes are named after their parent.
    parents = {t: rclpy.create_node(f"bench_sim_{t}") for t in ("record", "stream")}
    evaluators = {
        transport: SimEvaluator(
            parent, [name], JOINTS, 5.0, SETTLE_S, 100.0, 20.0, transport=transport
        )
        for transport, parent in parents.items()
    }
    try:
        while not all(e.channels[0].available() for e in evaluators.values()):
            time.sleep(0.1)
        measurement = evaluators["record"]([trajectory])[0]
        evaluators["stream"]([trajectory])  # warm both paths up
        walls: dict[str, list[float]] = {transport: [] for transport in evaluators}
        cpu: dict[str, float] = dict.fromkeys(evaluators, 0.0)
        pid = sim.processes[0][1].pid
        for _ in range(TRIALS):
            for transport, evaluator in evaluators.items():
                channel = evaluator.channels[0]
                prepared = evaluator._prepare(trajectory, channel)
                began, cpu_began = time.perf_counter(), cpu_seconds(pid)
                channel.run(prepared.message, prepared.start, prepared.duration, SETTLE_S, 5.0)
                walls[transport].append(time.perf_counter() - began)
                cpu[transport] += cpu_seconds(pid) - cpu_began
        trial_s = trajectory.duration + SETTLE_S
        return (
            {transport: trial_s / float(np.median(times)) for transport, times in walls.items()},
            {transport: trial_s * TRIALS / seconds for transport, seconds in cpu.items()},
            measurement,
        )
    finally:
        for evaluator in evaluators.values():
            evaluator.close()
        for parent in parents.values():
            parent.destroy_node()
        sim.stop()


def call(client: Any, timeout: float = 300.0, **fields: Any) -> Any:
    """One request, sent once the service is discovered (else DDS may drop it)."""
    return call_service(client, PlanTrajectory.Request(start=START, goal=GOAL, **fields), timeout)


@dataclass
class PlanFigures:
    """A fitness-sim plan at the defaults: best wall time of REPEATS, and per plan the
    evaluations (+ the baseline) and the CPU seconds of each process."""

    wall_s: float
    evaluations: int
    cpu_s: dict[str, float]

    @property
    def rate(self) -> float:
        return self.evaluations / self.wall_s


def plan_figures(node: Any, sims: int, sim_overrides: Sequence[str] = ()) -> PlanFigures:
    """A 7x9 RTPPSO fitness-sim plan of the default move (seed 1) at the shipped defaults
    (config/planner.yaml and sim.yaml; ``sim_overrides`` aside) on ``sims`` arms."""
    with launch(sims, sim_overrides=sim_overrides, log_dir=LOGS / f"sims{sims}") as bringup:
        client = node.create_client(PlanTrajectory, "plan_trajectory")
        deadline = time.monotonic() + 60.0
        while call(client, fitness="sim", optimizer="none").error_code != ResultCode.SUCCESS:
            assert time.monotonic() < deadline, "the sims did not come up"
            time.sleep(0.5)
        time.sleep(1.0)  # every arm matched, not only the first to answer
        processes = {name: process.pid for name, process in bringup.processes}
        cpu_before = {name: cpu_seconds(pid) for name, pid in processes.items()}
        walls = []
        for _ in range(REPEATS):
            began = time.perf_counter()
            response = call(client, fitness="sim", seed=1)
            walls.append(time.perf_counter() - began)
            assert response.error_code == ResultCode.SUCCESS, response.message
        cpu = {
            name: (cpu_seconds(pid) - cpu_before[name]) / REPEATS for name, pid in processes.items()
        }
        node.destroy_client(client)
        return PlanFigures(min(walls), response.evaluations + 1, cpu)


def real_time_tracking(node: Any, trajectory: Any) -> tuple[float, float]:
    """(RMS, max) joint error (m/rad mixed) of the move executed paced at 1 kHz."""
    name = "bench_tracking"
    sim = start_sim(name, ["physics_rate_hz:=1000.0", "real_time_factor:=1.0"])
    states: list[tuple[float, list[float]]] = []
    lock = threading.Lock()

    def on_state(message: JointState) -> None:
        with lock:
            states.append(
                (conv.time_seconds(message.header.stamp), conv.positions_by_name(message, JOINTS))
            )

    qos = QoSProfile(depth=2000, reliability=QoSReliabilityPolicy.RELIABLE)
    drain = DrainedSubscriptions(
        node, "bench_states", [(JointState, f"{name}/joint_states", qos, on_state)]
    )
    publisher = node.create_publisher(
        JointTrajectory, f"{name}/joint_trajectory_controller/joint_trajectory", qos
    )
    try:
        while not states or publisher.get_subscription_count() == 0:
            time.sleep(0.1)
        time.sleep(0.5)
        message = conv.trajectory_to_msg(JOINTS, sample(trajectory, 100.0))
        with lock:
            begin = states[-1][0] + 0.5  # start half a second from now, on the sim's clock
        message.header.stamp = conv.time_msg(begin)
        publisher.publish(message)
        time.sleep(trajectory.duration + 1.5)
        with lock:
            window = [(t, p) for t, p in states if begin <= t <= begin + trajectory.duration + 0.5]
        times = np.array([t for t, _ in window]) - begin
        measured = np.array([p for _, p in window])
        planned = trajectory.at_time(np.minimum(times, trajectory.duration))[0]
        error = measured - planned
        return float(np.sqrt(np.mean(error**2))), float(np.max(np.abs(error)))
    finally:
        drain.close()
        node.destroy_publisher(publisher)
        sim.stop()


def main() -> int:
    rclpy.init()
    node = rclpy.create_node("bench_sim")
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    spin = threading.Thread(target=executor.spin, daemon=True)
    spin.start()
    trajectory = default_trajectory()
    cores = os.cpu_count() or 1
    print(f"machine: {cores} CPUs, load {os.getloadavg()[0]:.1f} (1 min); logs in {LOGS}")
    print(
        "\n# Real-time factor of one trial of the default move (3 s + 1 s settle), payload on;"
        "\n# node: median of 20 trials through ROS, incl. the reset and its 0.25 s settle"
    )
    print(
        f"{'rate':>7} {'bare steps':>11} {'bare run()':>11} {'node record':>12} "
        f"{'node stream':>12} {'record/bare':>12} {'stream/bare':>12}"
    )
    measured_peaks, cpu_rows = {}, []
    for rate in (240.0, 1000.0):
        bare_steps, bare_table, bare_cpu = bare_core_rtf(rate, trajectory)
        node_rtf, node_cpu, measurement = node_trial_figures(node, rate, trajectory)
        measured_peaks[rate] = measurement
        print(
            f"{rate:5.0f}Hz {bare_steps:10.1f}x {bare_table:10.1f}x {node_rtf['record']:11.1f}x "
            f"{node_rtf['stream']:11.1f}x {node_rtf['record'] / bare_steps:12.2f} "
            f"{node_rtf['stream'] / bare_steps:12.2f}"
        )
        cpu_rows.append(
            f"{rate:5.0f}Hz {bare_cpu:10.1f}x {'':>11} {node_cpu['record']:11.1f}x "
            f"{node_cpu['stream']:11.1f}x {node_cpu['record'] / bare_cpu:12.2f} "
            f"{node_cpu['stream'] / bare_cpu:12.2f}"
        )
    print("the same in CPU time (sim seconds per CPU second of the bench / the sim process):")
    print("\n".join(cpu_rows))
    print(
        "\n# fitness sim through ROS: 7x9 RTPPSO plan of the default move at the shipped "
        f"defaults (best of {REPEATS}; CPU s per plan by process)"
    )
    runs = {
        "1 arm, 240 Hz (shipped)": (1, plan_figures(node, 1)),
        "2 arms, 240 Hz": (2, plan_figures(node, 2)),
        "1 arm, 1 kHz": (1, plan_figures(node, 1, ["physics_rate_hz:=1000.0"])),
    }
    for label, (arms, figures) in runs.items():
        cpu = ", ".join(f"{name} {seconds:.2f}" for name, seconds in figures.cpu_s.items())
        total_cpu = sum(figures.cpu_s.values())
        print(
            f"{label:24s}: {figures.wall_s:5.2f} s, {figures.rate:5.1f} evaluations/s "
            f"({figures.rate / arms:5.1f} per arm, {figures.rate / cores:5.1f} per core, "
            f"{figures.evaluations / total_cpu:5.1f} per CPU s); CPU s: {cpu}"
        )
    one, two = runs["1 arm, 240 Hz (shipped)"][1], runs["2 arms, 240 Hz"][1]
    print(f"gain of 2 arms over 1 on this machine ({cores} cores): {one.wall_s / two.wall_s:.2f}x")
    print("\n# Fan-out over DDS to an arm on another host (two network namespaces)")
    reason = fanout_unavailable()
    if reason is None:
        print_fanout(run_fanout(log_dir=LOGS / "fanout"), 7, 9)
    else:
        print(f"skipped: {reason}")
    print("\n# Tracking: the default move executed in real time (1 kHz, paced)")
    rms, worst = real_time_tracking(node, trajectory)
    print(f"RMS joint error {rms * 1e3:.3f} mm|mrad, max {worst * 1e3:.3f} mm|mrad")
    print("\n# Peak accelerations X, Y, Z (m/s^2), Q (rad/s^2): measured in a trial vs planned")
    planned = np.asarray(trajectory.peak_acceleration)
    print(f"planned         {np.array2string(planned, precision=4)}")
    for rate, measurement in measured_peaks.items():
        ratio = measurement.peak_acceleration / planned
        print(
            f"measured {rate:4.0f} Hz {np.array2string(measurement.peak_acceleration, precision=4)}"
            f"  ratio {np.array2string(ratio, precision=3)}"
        )
    # Stop and join the spin thread before rclpy goes away: a thread still spinning at
    # interpreter exit aborts the process ("terminate called without an active exception").
    executor.shutdown()
    spin.join(timeout=5.0)
    node.destroy_node()
    rclpy.shutdown()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
