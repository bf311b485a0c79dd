"""bench/vibration.py --sim: plans executed on the simulated arm in real time, payload measured.

    bash scripts/run.sh python bench/vibration.py --sim [--skip-model]

One sim node (1 kHz physics, paced at real time, payload 4 Hz / zeta 0.02 as config/sim.yaml,
payload/displacement and joint_states published at 1 kHz) in a namespace of its own, on the
caller's ROS_DOMAIN_ID. Each plan is sampled at the planner's sample_rate_hz (what the planner
node publishes), sent on the trajectory topic with a start stamp on the sim's clock, and
recorded until SETTLE_S after its end. Reported per plan:

- measured residual: the payload's largest displacement (norm of x, y) after the planned end -
  what measurement.measure and the issue's tables call the residual;
- the model's prediction of that same quantity: the largest |x(T + u)| of the free oscillation
  for 0 <= u <= SETTLE_S (payload.PayloadModel.largest_after), at the sim's (f, zeta);
- the servo's leftover: the tool point's largest distance from the goal after the end, and
  after end + 0.5 s (the payload feels the tool's residual motion, the model does not).

Repeats each plan REPEATS times and prints the median and the spread.
"""

from __future__ import annotations

import os
import tempfile
import threading
import time
from pathlib import Path
from typing import Any

import numpy as np

GOAL = (0.4, 0.3, 0.15, 1.5708)
START = (0.1, 0.1, 0.05, 0.0)
SETTLE_S = 2.0
REPEATS = 3
SIM_FREQUENCY_HZ = 4.0
SIM_DAMPING = 0.02
JOINTS = ["joint_x", "joint_y", "joint_z", "joint_q"]


def run_on_sim(config: Any) -> None:
    import rclpy
    from arm_traj_interfaces.srv import ResetArm
    from geometry_msgs.msg import Vector3Stamped
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.qos import QoSProfile, QoSReliabilityPolicy
    from sensor_msgs.msg import JointState
    from trajectory_msgs.msg import JointTrajectory

    from arm_traj_planner import ros_conversions as conv
    from arm_traj_planner.bringup import Bringup, node_commands
    from arm_traj_planner.client import call_service
    from arm_traj_planner.drained_subscriptions import DrainedSubscriptions
    from arm_traj_planner.kinematics import GantryKinematics
    from arm_traj_planner.payload import PayloadMode, PayloadModel
    from arm_traj_planner.planner import PlanRequest, plan

    logs = Path(tempfile.mkdtemp(prefix="bench_vibration_"))
    print(
        f"\n## On the simulated arm, real time (ROS_DOMAIN_ID={os.environ.get('ROS_DOMAIN_ID')}, "
        f"1 kHz physics paced, payload {SIM_FREQUENCY_HZ:g} Hz zeta {SIM_DAMPING}; logs {logs})"
    )
    plans = {
        "shaped optimized (default)": dict(),
        "cycloidal optimum": dict(
            profile="cycloidal", optimizer="analytic", objective="peak_accel_normalized"
        ),
        "default S-curve (least peak a)": dict(
            profile="scurve", optimizer="analytic", objective="peak_accel_normalized"
        ),
        "one-third baseline": dict(
            profile="scurve", optimizer="none", objective="peak_accel_normalized"
        ),
    }
    results = {
        name: plan(PlanRequest(start=START, goal=GOAL, seed=1, **fields), config)
        for name, fields in plans.items()
    }
    model = PayloadModel(PayloadMode(SIM_FREQUENCY_HZ, SIM_DAMPING, 0.0), config.tool_offset)
    kinematics = GantryKinematics(config.tool_offset)
    goal_tool = kinematics.joints_to_pose(np.array(GOAL))[:2]

    rclpy.init()
    node = rclpy.create_node("bench_vibration")
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    spin = threading.Thread(target=executor.spin, daemon=True)
    spin.start()
    name = "bench_vibration_sim"
    bringup = Bringup()
    _, command = node_commands(
        sims=1,
        sim_overrides=[
            "physics_rate_hz:=1000.0",
            "real_time_factor:=1.0",
            "imu_publish_rate_hz:=1000.0",
            "state_publish_rate_hz:=1000.0",
            f"payload_frequency_hz:={SIM_FREQUENCY_HZ}",
            f"payload_damping_ratio:={SIM_DAMPING}",
        ],
    )[1]
    bringup.start(name, [*command, "-r", f"__ns:=/{name}"], log_dir=logs)
    states: list[tuple[float, list[float]]] = []
    payload: list[tuple[float, float, float]] = []
    lock = threading.Lock()

    def on_state(message: JointState) -> None:
        positions = conv.positions_by_name(message, JOINTS)
        if positions is not None:
            with lock:
                states.append((conv.time_seconds(message.header.stamp), positions))

    def on_payload(message: Vector3Stamped) -> None:
        with lock:
            payload.append(
                (conv.time_seconds(message.header.stamp), message.vector.x, message.vector.y)
            )

    qos = QoSProfile(depth=5000, reliability=QoSReliabilityPolicy.RELIABLE)
    drain = DrainedSubscriptions(
        node,
        "bench_vibration_sensors",
        [
            (JointState, f"{name}/joint_states", qos, on_state),
            (Vector3Stamped, f"{name}/payload/displacement", qos, on_payload),
        ],
    )
    publisher = node.create_publisher(
        JointTrajectory, f"{name}/joint_trajectory_controller/joint_trajectory", qos
    )
    reset = node.create_client(ResetArm, f"{name}/reset")
    print(
        "| plan | measured residual (um, median of 3) | spread (um) | model (um) | "
        "measured / model | tool from goal after end (um) | after end + 0.5 s (um) |"
    )
    print("|---|---|---|---|---|---|---|")
    try:
        deadline = time.monotonic() + 60.0
        while not (states and payload and publisher.get_subscription_count()):
            if time.monotonic() > deadline or bringup.failed():
                raise RuntimeError(f"the sim node did not come up; see {logs}")
            time.sleep(0.1)
        time.sleep(1.0)
        for label, result in results.items():
            measured, leftovers, late = [], [], []
            for _ in range(REPEATS):
                # At rest at the start, payload still (a reset, not a trial: paced physics).
                reply = call_service(
                    reset, ResetArm.Request(positions=list(START), trial=False), 10.0
                )
                if not reply.success:
                    raise RuntimeError(f"reset failed: {reply.message}")
                time.sleep(1.0)
                message = conv.trajectory_to_msg(JOINTS, result.samples)
                begin = _send(publisher, conv, states, lock, message, 0.5)
                time.sleep(0.5 + result.duration + SETTLE_S + 0.3)
                end = begin + result.duration
                with lock:
                    after = np.array([(x, y) for t, x, y in payload if end < t <= end + SETTLE_S])
                    joint_after = [(t, p) for t, p in states if end < t <= end + SETTLE_S]
                if after.size == 0 or not joint_after:
                    raise RuntimeError("no payload or joint samples after the end")
                measured.append(float(np.max(np.linalg.norm(after, axis=1))))
                tool = np.array(
                    [kinematics.joints_to_pose(np.array(p))[:2] for _, p in joint_after]
                )
                times = np.array([t for t, _ in joint_after])
                distance = np.linalg.norm(tool - goal_tool, axis=1)
                leftovers.append(float(np.max(distance)))
                late.append(float(np.max(distance[times > end + 0.5], initial=0.0)))
            predicted = model.largest_after(result.trajectory, SIM_FREQUENCY_HZ, SETTLE_S)
            median = float(np.median(measured))
            print(
                f"| {label} | {median * 1e6:.4g} | {np.ptp(measured) * 1e6:.2g} | "
                f"{predicted * 1e6:.4g} | {median / predicted:.3g} | "
                f"{np.median(leftovers) * 1e6:.3g} | {np.median(late) * 1e6:.3g} |"
            )
    finally:
        drain.close()
        node.destroy_publisher(publisher)
        node.destroy_client(reset)
        bringup.stop()
        executor.shutdown()
        spin.join(timeout=5.0)
        node.destroy_node()
        rclpy.shutdown()


def _send(publisher: Any, conv: Any, states: list, lock: Any, message: Any, lead: float) -> float:
    """Publish ``message`` to start ``lead`` s from now on the sim's clock; its start stamp."""
    with lock:
        begin = states[-1][0] + lead
    message.header.stamp = conv.time_msg(begin)
    publisher.publish(message)
    return begin
