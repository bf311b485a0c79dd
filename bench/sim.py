"""The simulated arm through ROS: real-time factor, evaluations/s, a 7x9 plan, tracking.

Run it inside the project's environment (it starts node processes):

    bash scripts/run.sh python bench/sim.py

Prints, each from this run:
* the sim node's real-time factor in a trial (reset -> trajectory -> settled, through DDS, with
  the payload and the trial sensor rates) at 240 Hz and 1 kHz, with the bare GantrySim core's
  (same 4 s of physics, no ROS) in the same run as the reference, and their ratio;
* candidate evaluations per second of ``fitness: sim`` through ROS (the planner node measures
  a 7x9 RTPPSO plan of the default 3 s move on 1 and then 2 sim nodes), the plan's time and
  the 2-node gain;
* tracking of the default move executed in real time (1 kHz arm, paced): RMS and max joint
  error against the plan, from /joint_states;
* the measured peak accelerations (trial, 240 Hz and 1 kHz) against the planned ones.
"""

from __future__ import annotations

import os
import sys
import tempfile
import threading
import time
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

import rclpy
from arm_traj_interfaces.srv import PlanTrajectory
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
LOGS = Path(tempfile.mkdtemp(prefix="bench_sim_"))


def default_trajectory() -> Any:
    return plan(
        PlanRequest(start=START, goal=GOAL, optimizer="none"), cfg.PlannerConfig()
    ).trajectory


def bare_core_rtf(rate_hz: float, trajectory: Any, repeats: int = 3) -> float:
    """RTF of GantrySim alone (payload on) over the move + settle time, best of ``repeats``."""
    steps = round((trajectory.duration + SETTLE_S) * rate_hz)
    times = np.arange(steps) / rate_hz
    p, v, a = trajectory.at_time(np.minimum(times, trajectory.duration))
    best = np.inf
    with GantrySim(SimConfig(physics_rate_hz=rate_hz)) as sim:
        for _ in range(repeats):
            sim.reset(START)
            began = time.perf_counter()
            for k in range(steps):
                sim.set_reference(p[k].tolist(), v[k].tolist(), a[k].tolist())
                sim.step()
            best = min(best, time.perf_counter() - began)
    return steps / rate_hz / best


def start_sim(name: str, overrides: list[str]) -> Bringup:
    bringup = Bringup()
    _, command = node_commands(sims=1, sim_overrides=overrides)[1]
    bringup.start(name, [*command, "-r", f"__ns:=/{name}"], log_dir=LOGS)
    return bringup


def node_trial_figures(node: Any, rate_hz: float, trajectory: Any) -> tuple[float, Any]:
    """(median trial RTF through ROS, measurement) on a sim node at ``rate_hz``."""
    name = f"bench_{int(rate_hz)}hz"
    sim = start_sim(name, [f"physics_rate_hz:={rate_hz}"])
    evaluator = SimEvaluator(node, [name], JOINTS, 5.0, SETTLE_S, 100.0, 20.0)
    try:
        while not evaluator.channels[0].available():
            time.sleep(0.1)
        measurement = evaluator([trajectory])[0]
        walls = []
        prepared = evaluator._prepare(trajectory)
        channel = evaluator.channels[0]
        for _ in range(TRIALS):
            began = time.perf_counter()
            channel.run(prepared.message, prepared.start, prepared.duration, SETTLE_S, 5.0)
            walls.append(time.perf_counter() - began)
        return (trajectory.duration + SETTLE_S) / float(np.median(walls)), measurement
    finally:
        evaluator.close()
        sim.stop()


def call(client: Any, timeout: float = 300.0, **fields: Any) -> Any:
    """One request, sent once the service is discovered (else DDS may drop it)."""
    return call_service(client, PlanTrajectory.Request(start=START, goal=GOAL, **fields), timeout)


def evaluations_per_second(node: Any, sims: int) -> tuple[float, float, int]:
    """(evaluations/s, plan time s, evaluations) of a 7x9 RTPPSO fitness-sim plan."""
    overrides = ["optimizer_particles:=7", "optimizer_iterations:=9"]
    with launch(
        sims,
        planner_overrides=overrides,
        sim_overrides=["physics_rate_hz:=240.0"],
        log_dir=LOGS / f"sims{sims}",
    ):
        client = node.create_client(PlanTrajectory, "plan_trajectory")
        client.wait_for_service(timeout_sec=60.0)
        deadline = time.monotonic() + 60.0
        while call(client, fitness="sim", optimizer="none").error_code != ResultCode.SUCCESS:
            assert time.monotonic() < deadline, "the sims did not come up"
            time.sleep(0.5)
        began = time.perf_counter()
        response = call(client, fitness="sim", seed=1)
        elapsed = time.perf_counter() - began
        assert response.error_code == ResultCode.SUCCESS, response.message
        node.destroy_client(client)
        evaluations = response.evaluations + 1  # + the baseline
        return evaluations / elapsed, elapsed, evaluations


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
    print(f"machine: {os.cpu_count()} CPUs; logs in {LOGS}")
    print("\n# Real-time factor: one trial of the default move (3 s + 1 s settle), payload on")
    measured_peaks = {}
    for rate in (240.0, 1000.0):
        bare = bare_core_rtf(rate, trajectory)
        node_rtf, measurement = node_trial_figures(node, rate, trajectory)
        measured_peaks[rate] = measurement
        print(
            f"{rate:6.0f} Hz: node through ROS {node_rtf:6.1f}x   bare GantrySim {bare:6.1f}x   "
            f"node/bare {node_rtf / bare:.2f}"
        )
    print("\n# fitness sim through ROS: 7x9 RTPPSO plan of the default move, 240 Hz arms")
    rates = {}
    for sims in (1, 2):
        rate, elapsed, evaluations = evaluations_per_second(node, sims)
        rates[sims] = rate
        print(f"{sims} sim node(s): {rate:5.2f} evaluations/s ({evaluations} in {elapsed:.2f} s)")
    print(f"gain of 2 sim nodes over 1: {rates[2] / rates[1]:.2f}x")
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
