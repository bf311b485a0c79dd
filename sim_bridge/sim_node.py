"""The simulated arm node: a PyBullet gantry that follows JointTrajectory messages.

Subscribes ``joint_trajectory_controller/joint_trajectory`` (reliable) and validates each
message like joint_trajectory_controller (sim_bridge/trajectory_follower.py); publishes
``joint_states`` (positions, velocities, efforts), ``imu/data`` (sensor_msgs/Imu of the tool,
REP 145: linear acceleration includes gravity) and ``payload/displacement`` (the vial's
liquid relative to the tool, geometry_msgs/Vector3Stamped, m); serves ``reset``
(arm_traj_interfaces/ResetArm). Message stamps are the simulated clock (the wall time at start
plus the simulated time), so they stay consistent however fast the simulation runs; with
``publish_clock`` that clock is also published on ``/clock`` for use_sim_time nodes.

Trials (the planner's ``fitness: sim``): a reset with ``trial`` freezes the arm until the next
trajectory arrives, runs that trajectory unpaced (as fast as the machine allows) until
``settle_time`` after its end, then freezes again until the next reset or trajectory.

Physics runs in a thread of its own at ``physics_rate_hz``, paced to ``real_time_factor``;
the ROS callbacks only swap the trajectory being followed, under a lock.
"""

from __future__ import annotations

import sys
import threading
import time
from typing import Any

import numpy as np
import rclpy
from arm_traj_interfaces.srv import ResetArm
from geometry_msgs.msg import Vector3Stamped
from rcl_interfaces.msg import FloatingPointRange, ParameterDescriptor
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup
from rclpy.executors import ExternalShutdownException, MultiThreadedExecutor
from rclpy.node import Node
from rclpy.qos import QoSProfile, QoSReliabilityPolicy
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Imu, JointState
from trajectory_msgs.msg import JointTrajectory

from arm_traj_planner import ros_conversions as conv

from .gantry_sim import GantrySim, SimConfig
from .trajectory_follower import TrajectoryFollower, TrajectoryRejected, validate

TRAJECTORY_TOPIC = "joint_trajectory_controller/joint_trajectory"
RELIABLE = QoSProfile(depth=10, reliability=QoSReliabilityPolicy.RELIABLE)
SENSOR_QOS = QoSProfile(depth=100, reliability=QoSReliabilityPolicy.RELIABLE)
MAX_LAG_S = 0.1  # wall time the physics may fall behind before it stops trying to catch up

SCALAR_PARAMETERS: dict[str, tuple[float, float, float, str]] = {
    # name: (default, low, high, description)
    "physics_rate_hz": (1000.0, 100.0, 10000.0, "Physics and servo rate (Hz)."),
    "real_time_factor": (1.0, 0.0, 1000.0, "Sim seconds per wall second; 0 = unpaced."),
    "state_publish_rate_hz": (100.0, 1.0, 1000.0, "Rate of /joint_states (Hz)."),
    "imu_publish_rate_hz": (250.0, 1.0, 1000.0, "Rate of imu/data and payload/displacement."),
    "tool_offset": (0.05, 0.0, 0.3, "Tool point distance from the Q axis (m)."),
    "payload_mass": (0.05, 0.0, 5.0, "Mass of the sloshing payload (kg); 0 = none."),
    "payload_frequency_hz": (4.0, 0.1, 100.0, "Natural frequency of the payload (Hz)."),
    "payload_damping_ratio": (0.02, 0.0, 2.0, "Damping ratio of the payload."),
    "model_error": (0.1, -0.5, 1.0, "Relative mass error of the servo's model."),
}


class SimNode(Node):
    """ROS 2 adapter around :class:`sim_bridge.gantry_sim.GantrySim`."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__("sim", **kwargs)
        self.declare_parameter(
            "joint_names",
            ["joint_x", "joint_y", "joint_z", "joint_q"],
            ParameterDescriptor(description="Joint names X, Y, Z, Q."),
        )
        self.declare_parameter("position_min", [0.0, 0.0, 0.0, -np.pi])
        self.declare_parameter("position_max", [0.6, 0.6, 0.3, np.pi])
        self.declare_parameter("initial_positions", [0.1, 0.1, 0.05, 0.0])
        self.declare_parameter("publish_clock", False)
        self.declare_parameter("imu_frame_id", "tool_imu")
        for name, (default, low, high, text) in SCALAR_PARAMETERS.items():
            self.declare_parameter(
                name,
                default,
                ParameterDescriptor(
                    description=text,
                    floating_point_range=[
                        FloatingPointRange(from_value=low, to_value=high, step=0.0)
                    ],
                ),
            )
        value = lambda name: self.get_parameter(name).value  # noqa: E731
        self.joint_names: list[str] = list(value("joint_names"))
        self.position_min = list(value("position_min"))
        self.position_max = list(value("position_max"))
        if len(self.joint_names) != 4 or len(self.position_min) != 4 or len(self.position_max) != 4:
            raise ValueError("joint_names, position_min and position_max need 4 values each")
        self.publish_clock = bool(value("publish_clock"))
        self.imu_frame_id = str(value("imu_frame_id"))
        self.real_time_factor = float(value("real_time_factor"))
        self.sim_config = SimConfig(
            physics_rate_hz=float(value("physics_rate_hz")),
            tool_offset_m=float(value("tool_offset")),
            payload_mass_kg=float(value("payload_mass")),
            payload_frequency_hz=float(value("payload_frequency_hz")),
            payload_damping_ratio=float(value("payload_damping_ratio")),
            model_error=float(value("model_error")),
        )
        rate = self.sim_config.physics_rate_hz
        self._state_every = max(1, round(rate / float(value("state_publish_rate_hz"))))
        self._imu_every = max(1, round(rate / float(value("imu_publish_rate_hz"))))

        self.sim = GantrySim(self.sim_config)
        initial = [float(v) for v in value("initial_positions")]
        self.sim.reset(initial)
        self._lock = threading.Lock()
        self._follower: TrajectoryFollower | None = None
        self._hold = (np.array(initial), np.zeros(4), np.zeros(4))
        self._time_base = 0.0  # sim time of the last reset, so stamps never go backwards
        self._epoch = time.time()  # wall time at sim time 0: stamps read like ROS time
        self._steps = 0
        self._frozen = False  # a trial reset waits for its trajectory without stepping
        self._trial_settle = 0.0
        self._trial_end: float | None = None  # sim time at which a running trial freezes

        group = MutuallyExclusiveCallbackGroup()
        self._state_publisher = self.create_publisher(JointState, "joint_states", SENSOR_QOS)
        self._imu_publisher = self.create_publisher(Imu, "imu/data", SENSOR_QOS)
        self._payload_publisher = self.create_publisher(
            Vector3Stamped, "payload/displacement", SENSOR_QOS
        )
        self._clock_publisher = (
            self.create_publisher(Clock, "/clock", 10) if self.publish_clock else None
        )
        self.create_subscription(
            JointTrajectory,
            TRAJECTORY_TOPIC,
            self._on_trajectory,
            RELIABLE,
            callback_group=group,
        )
        self.create_service(ResetArm, "reset", self._on_reset, callback_group=group)

        self._running = True
        self._physics = threading.Thread(target=self._physics_loop, name="physics", daemon=True)
        self._physics.start()
        self.get_logger().info(
            f"simulated arm at {rate:g} Hz, real-time factor {self.real_time_factor:g}, "
            f"payload {self.sim_config.payload_frequency_hz:g} Hz; following "
            f"{self.resolve_topic_name(TRAJECTORY_TOPIC)}"
        )

    # -- time ---------------------------------------------------------------------------------
    def sim_time(self) -> float:
        """Simulated seconds since the node started (monotonic across resets)."""
        return self._time_base + self.sim.state.time

    def _stamp(self, sim_time: float | None = None) -> Any:
        return conv.time_msg(self._epoch + (self.sim_time() if sim_time is None else sim_time))

    def _current_reference(self, now: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        if self._follower is None:
            return self._hold
        return self._follower.reference(now)

    # -- callbacks ----------------------------------------------------------------------------
    def _on_trajectory(self, message: JointTrajectory) -> None:
        try:
            names, times, positions, velocities, accelerations = conv.trajectory_from_msg(message)
            points = validate(
                self.joint_names,
                names,
                times,
                positions,
                velocities,
                accelerations,
                self.position_min,
                self.position_max,
            )
            with self._lock:
                now = self.sim_time()
                stamp = conv.time_seconds(message.header.stamp)
                start = now
                if stamp != 0.0:
                    start = stamp - self._epoch
                    if start + points.times[-1] < now:
                        raise TrajectoryRejected("the trajectory ends in the past (header.stamp)")
                initial = self._current_reference(now)
                self._follower = TrajectoryFollower(points, start, initial)
                if self._frozen:  # a trial: run it unpaced, then freeze once it has settled
                    self._trial_end = self._follower.end_time + self._trial_settle
                    self._frozen = False
            self.get_logger().info(
                f"following a trajectory of {len(times)} points, {points.times[-1]:.3f} s"
            )
        except TrajectoryRejected as error:
            self.get_logger().error(f"trajectory rejected: {error}")
        except Exception as error:
            self.get_logger().error(f"trajectory rejected (internal error): {error!r}")

    def _on_reset(self, request: Any, response: Any) -> Any:
        try:
            positions = [float(v) for v in request.positions]
            if len(positions) != 4:
                raise ValueError(f"positions needs 4 values, got {len(positions)}")
            settle_time = float(request.settle_time)
            if not 0.0 <= settle_time <= 60.0:
                raise ValueError(f"settle_time must be in [0, 60] s, got {settle_time}")
            with self._lock:
                self._time_base += self.sim.state.time
                self.sim.reset(positions)
                self._follower = None
                self._hold = (np.array(positions), np.zeros(4), np.zeros(4))
                self._frozen = bool(request.trial)
                self._trial_settle = settle_time
                self._trial_end = None
                response.sim_time = self._stamp()
            response.success, response.message = True, "reset"
        except Exception as error:
            response.success, response.message = False, str(error)
        return response

    # -- physics ------------------------------------------------------------------------------
    def _physics_loop(self) -> None:
        step_wall = (
            self.sim_config.time_step_s / self.real_time_factor if self.real_time_factor else 0.0
        )
        next_wall = time.monotonic()
        while self._running:
            if self._frozen:
                time.sleep(0.0005)
                next_wall = time.monotonic()
                continue
            with self._lock:
                now = self.sim_time()
                # The servo compares the reference with the state at the start of the step.
                reference = self._current_reference(now)
                if self._follower is not None and self._follower.finished(now):
                    self._hold = (reference[0], np.zeros(4), np.zeros(4))
                    self._follower = None
                position, velocity, acceleration = reference
                self.sim.set_reference(position.tolist(), velocity.tolist(), acceleration.tolist())
                state = self.sim.step()
                self._steps += 1
                sim_now = self.sim_time()
                in_trial = self._trial_end is not None
                if in_trial and self._trial_end is not None and sim_now >= self._trial_end:
                    self._trial_end = None
                    self._frozen = True
            try:
                self._publish(state, sim_now, force_state=self._frozen)
            except Exception as error:
                if self._running:
                    self.get_logger().error(f"publishing failed: {error!r}")
                return
            if step_wall and not in_trial:
                next_wall += step_wall
                delay = next_wall - time.monotonic()
                if delay > 0:
                    time.sleep(delay)
                elif delay < -MAX_LAG_S:
                    next_wall = time.monotonic()  # fell behind: do not try to catch up

    def _publish(self, state: Any, sim_now: float, force_state: bool = False) -> None:
        """Publish what is due at this step; force_state also sends the joint state now (the
        last step of a trial, so its end is always reported)."""
        stamp = self._stamp(sim_now)
        if self._clock_publisher is not None:
            self._clock_publisher.publish(Clock(clock=stamp))
        if force_state or self._steps % self._state_every == 0:
            self._state_publisher.publish(
                conv.joint_state_msg(
                    stamp, self.joint_names, state.positions, state.velocities, state.efforts
                )
            )
        if force_state or self._steps % self._imu_every == 0:
            self._imu_publisher.publish(
                conv.imu_msg(
                    stamp,
                    self.imu_frame_id,
                    state.imu_orientation_xyzw,
                    state.imu_angular_velocity,
                    state.imu_linear_acceleration,
                )
            )
            payload = Vector3Stamped()
            payload.header.stamp = stamp
            payload.header.frame_id = "world"
            payload.vector.x = float(state.payload_displacement[0])
            payload.vector.y = float(state.payload_displacement[1])
            self._payload_publisher.publish(payload)

    def stop(self) -> None:
        self._running = False
        if self._physics.is_alive():
            self._physics.join(timeout=2.0)
        self.sim.close()


def main(args: list[str] | None = None) -> int:
    rclpy.init(args=args)
    node: SimNode | None = None
    try:
        node = SimNode()
        executor = MultiThreadedExecutor(num_threads=2)
        executor.add_node(node)
        executor.spin()
    except ValueError as error:
        print(f"sim: invalid parameters: {error}", file=sys.stderr)
        return 2
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if node is not None:
            node.stop()
            node.destroy_node()
        if rclpy.ok():
            rclpy.shutdown()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
