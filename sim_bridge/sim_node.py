"""The simulated arm node: a PyBullet gantry that follows JointTrajectory messages.

Subscribes ``joint_trajectory_controller/joint_trajectory`` (reliable) and validates each
message like joint_trajectory_controller (sim_bridge/trajectory_follower.py); publishes
``joint_states`` (positions, velocities, efforts), ``imu/data`` (sensor_msgs/Imu of the tool,
REP 145: linear acceleration includes gravity) and ``payload/displacement`` (the vial's
liquid relative to the tool, geometry_msgs/Vector3Stamped, m); serves ``reset``
(arm_traj_interfaces/ResetArm). Message stamps are the simulated clock (the wall time at start
plus the simulated time), so they stay consistent however fast the simulation runs; with
``publish_clock`` that clock is also published on ``/clock`` for use_sim_time nodes.

Trials (the planner's ``fitness: sim``), two ways to the same physics. ``run_trial``
(arm_traj_interfaces/RunTrial, the planner's default): reset, settle, and the whole trajectory
as one reference table through GantrySim.run, in the service callback; the reply carries the
recording (TrialRecord) at the trial sensor rates, so a trial costs two messages; the topics
carry nothing of it unless asked (``stream``). Or a reset with ``trial``: the arm is frozen
until the next trajectory arrives, runs it unpaced (as fast as the machine allows) until
``settle_time`` after its end, streaming its sensors, then freezes again until the next reset
or trajectory. Stamps are summed in integer ns (``_stamp_ns``), so a trial's stamps relative
to its start depend on its step count only: trials repeat bit for bit on any arm.

Physics runs in a thread of its own at ``physics_rate_hz``, paced to ``real_time_factor``;
the ROS callbacks (one SingleThreadedExecutor: they are few) only swap the trajectory being
followed, under a lock. A frozen arm waits on an Event, so a trial's trajectory starts being
simulated as soon as its callback has run, with no polling delay.

Sensor rates are per simulated second: ``*_publish_rate_hz`` when paced, ``trial_*_rate_hz``
during a trial. Trials run many times faster than real time (50-200x at 240 Hz on a shared
2-core machine, bench/sim.py), so the trial rates are the ones that decide how much the
planner has to receive; they are kept as low as the measurement allows
(IMU >= 100 Hz so the 20 Hz filtered acceleration peaks are right). The sensor messages are
preallocated and only their changing fields are written; the joint state goes out last in a
step, so a subscriber that has the step's joint state has also been sent its IMU sample.
"""

from __future__ import annotations

import math
import sys
import threading
import time
from typing import Any

import numpy as np
import rclpy
from arm_traj_interfaces.srv import ResetArm, RunTrial
from geometry_msgs.msg import Vector3Stamped
from rcl_interfaces.msg import FloatingPointRange, ParameterDescriptor
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup
from rclpy.exceptions import ParameterException
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import QoSProfile, QoSReliabilityPolicy
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Imu, JointState
from trajectory_msgs.msg import JointTrajectory

from arm_traj_planner import ros_conversions as conv
from arm_traj_planner import ros_graph

from .gantry_sim import GantrySim, SimConfig
from .sensor_noise import SensorNoise
from .trajectory_follower import TrajectoryFollower, TrajectoryRejected, start_state, validate

TRAJECTORY_TOPIC = "joint_trajectory_controller/joint_trajectory"
RELIABLE = QoSProfile(depth=10, reliability=QoSReliabilityPolicy.RELIABLE)
# Deep enough for a whole trial (4 s at 120 Hz IMU is 480 samples): a trial runs far faster
# than real time, and a subscriber that falls behind for a moment must not lose samples to
# KEEP_LAST.
SENSOR_QOS = QoSProfile(depth=2000, reliability=QoSReliabilityPolicy.RELIABLE)
MAX_LAG_S = 0.1  # wall time the physics may fall behind before it stops trying to catch up

SCALAR_PARAMETERS: dict[str, tuple[float, float, float, str]] = {
    # name: (default, low, high, description)
    # 240 Hz by default: a 7x9 fitness-sim plan in ~2 s on one arm, ranking candidates as
    # 1 kHz does (bench/sim_rates.py); 1 kHz is for validating a winner.
    "physics_rate_hz": (240.0, 100.0, 10000.0, "Physics and servo rate (Hz)."),
    "real_time_factor": (1.0, 0.0, 1000.0, "Sim seconds per wall second; 0 = unpaced."),
    "state_publish_rate_hz": (100.0, 1.0, 1000.0, "Rate of /joint_states (Hz)."),
    "imu_publish_rate_hz": (250.0, 1.0, 1000.0, "Rate of imu/data and payload/displacement."),
    "trial_state_rate_hz": (50.0, 1.0, 1000.0, "Rate of /joint_states in trials (Hz sim time)."),
    "trial_imu_rate_hz": (120.0, 1.0, 1000.0, "Rate of imu/data in trials (Hz sim time)."),
    "trial_payload_rate_hz": (
        60.0,
        1.0,
        1000.0,
        "Rate of payload/displacement in trials (Hz sim time).",
    ),
    "tool_offset": (0.05, 0.0, 0.3, "Tool point distance from the Q axis (m)."),
    "payload_mass": (0.05, 0.0, 5.0, "Mass of the sloshing payload (kg); 0 = none."),
    "payload_frequency_hz": (4.0, 0.1, 100.0, "Natural frequency of the payload (Hz)."),
    "payload_damping_ratio": (0.02, 0.0, 2.0, "Damping ratio of the payload."),
    "model_error": (0.1, -0.5, 1.0, "Relative mass error of the servo's model."),
    "reset_settle_time": (
        0.25,
        0.0,
        5.0,
        "Sim seconds a reset holds the arm before answering, so the servo has taken up the "
        "payload's weight (else every trial starts with a ~0.4 m/s^2 Z sag transient).",
    ),
    # Sensor noise (sim_bridge/sensor_noise.py): white, per published sample; 0 = exact.
    "imu_noise_std": (0.0, 0.0, 10.0, "Accelerometer noise, std per axis (m/s^2)."),
    "gyro_noise_std": (0.0, 0.0, 1.0, "Gyro noise, std per axis (rad/s)."),
    "payload_noise_std": (0.0, 0.0, 0.01, "payload/displacement noise, std per axis (m)."),
}

OTHER_PARAMETERS: list[tuple[str, Any, str]] = [
    # name, default, description
    ("joint_names", ["joint_x", "joint_y", "joint_z", "joint_q"], "Joint names X, Y, Z, Q."),
    ("position_min", [0.0, 0.0, 0.0, -np.pi], "Lower position limits (m, m, m, rad)."),
    ("position_max", [0.6, 0.6, 0.3, np.pi], "Upper position limits (m, m, m, rad)."),
    ("initial_positions", [0.1, 0.1, 0.05, 0.0], "Joint positions at start-up (m, rad)."),
    ("publish_clock", False, "Publish /clock (sim time) for use_sim_time nodes."),
    ("imu_frame_id", "tool_imu", "frame_id of imu/data."),
    ("noise_seed", 0, "Seed (>= 0) of the sensor noise, so a noisy run can be repeated."),
    (
        "interpolate_from_desired_state",
        False,
        "JTC's parameter, with its default: a new trajectory starts from the measured state "
        "(false) or from the reference being followed (true).",
    ),
]


class SimNode(Node):
    """ROS 2 adapter around :class:`sim_bridge.gantry_sim.GantrySim`."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__("sim", **kwargs)
        # Every parameter is read once, here: read_only, so `ros2 param set` is refused
        # ("parameter is read-only") instead of reporting a success that changes nothing.
        for name, default, text in OTHER_PARAMETERS:
            self.declare_parameter(
                name, default, ParameterDescriptor(description=text, read_only=True)
            )
        for name, (default, low, high, text) in SCALAR_PARAMETERS.items():
            self.declare_parameter(
                name,
                default,
                ParameterDescriptor(
                    description=text,
                    read_only=True,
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
        self.interpolate_from_desired_state = bool(value("interpolate_from_desired_state"))
        self.real_time_factor = float(value("real_time_factor"))
        self.reset_settle_time = float(value("reset_settle_time"))
        self.noise = SensorNoise(
            accelerometer_std=float(value("imu_noise_std")),
            gyro_std=float(value("gyro_noise_std")),
            payload_std=float(value("payload_noise_std")),
            seed=int(value("noise_seed")),
        )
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
        self._trial_state_every = max(1, round(rate / float(value("trial_state_rate_hz"))))
        self._trial_imu_every = max(1, round(rate / float(value("trial_imu_rate_hz"))))
        self._trial_payload_every = max(1, round(rate / float(value("trial_payload_rate_hz"))))

        self.sim = GantrySim(self.sim_config)
        initial = [float(v) for v in value("initial_positions")]
        self.sim.reset(initial)
        self._lock = threading.Lock()
        self._follower: TrajectoryFollower | None = None
        self._hold = (np.array(initial), np.zeros(4), np.zeros(4))
        self._time_base = 0.0  # sim time of the last reset, so stamps never go backwards
        self._time_base_ns = 0  # the same in integer ns, for the stamps
        self._epoch_ns = time.time_ns()  # wall time at sim time 0: stamps read like ROS time
        self._epoch = self._epoch_ns * 1e-9
        self._steps = 0
        self._trial_steps = 0  # steps since the running trial started (its sample phase)
        self._frozen = False  # a trial reset waits for its trajectory without stepping
        self._unfrozen = threading.Event()  # set whenever the physics may step
        self._unfrozen.set()
        self._trial_settle = 0.0
        self._trial_end: float | None = None  # sim time at which a running trial freezes

        self._state_message = JointState()
        self._state_message.name = list(self.joint_names)
        self._imu_message = conv.imu_msg(
            conv.time_msg(0.0), self.imu_frame_id, (0.0, 0.0, 0.0, 1.0), (0.0,) * 3, (0.0,) * 3
        )
        self._payload_message = Vector3Stamped()
        self._payload_message.header.frame_id = "world"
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
        self.create_service(RunTrial, "run_trial", self._on_run_trial, callback_group=group)

        # Another arm publishing this arm's topics (a second bring-up in this ROS domain)
        # spoils every trial: say so while starting up, when discovery has had a moment.
        self._graph_checks = 0
        self._graph_reported: set[str] = set()
        self._graph_timer = self.create_timer(2.0, self._check_graph)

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

    def _stamp_ns(self) -> int:
        """The sim clock now as a stamp, ns. Summed in integers, so the stamps of a trial
        relative to its start depend on its step count only, not on how long the node ran."""
        return self._epoch_ns + self._time_base_ns + round(self.sim.state.time * 1e9)

    def _stamp(self) -> Any:
        return conv.time_msg_ns(self._stamp_ns())

    def _current_reference(self, now: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        if self._follower is None:
            return self._hold
        return self._follower.reference(now)

    def _check_graph(self) -> None:
        self._graph_checks += 1
        if self._graph_checks >= 5:
            self._graph_timer.cancel()
        for problem in ros_graph.conflicts(self, [""], planner=False):
            if problem not in self._graph_reported:
                self._graph_reported.add(problem)
                self.get_logger().warning(problem)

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
                efforts=conv.trajectory_efforts_from_msg(message),
            )
            with self._lock:
                now = self.sim_time()
                stamp = conv.time_seconds(message.header.stamp)
                start = now
                if stamp != 0.0:
                    start = stamp - self._epoch
                    if start + points.times[-1] < now:
                        raise TrajectoryRejected("the trajectory ends in the past (header.stamp)")
                trial = self._frozen
                measured = self.sim.state
                initial = start_state(
                    (measured.positions, measured.velocities),
                    self._current_reference(now),
                    self.interpolate_from_desired_state,
                )
                self._follower = TrajectoryFollower(points, start, initial, initial_time=now)
                if self._frozen:  # a trial: run it unpaced, then freeze once it has settled
                    self._trial_end = self._follower.end_time + self._trial_settle
                    self._trial_steps = 0
                    self._frozen = False
                    self._unfrozen.set()
            if not trial:  # rclpy's logger costs ~1 ms a call: not once per candidate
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
                self._advance_time_base()
                self.sim.reset(positions)
                self._settle_at(positions)
                self._follower = None
                self._hold = (np.array(positions), np.zeros(4), np.zeros(4))
                self._frozen = bool(request.trial)
                if self._frozen:
                    self._unfrozen.clear()
                else:
                    self._unfrozen.set()
                self._trial_settle = settle_time
                self._trial_end = None
                response.sim_time = self._stamp()
            response.success, response.message = True, "reset"
        except Exception as error:
            response.success, response.message = False, str(error)
        return response

    def _advance_time_base(self) -> None:
        """Before a reset: the sim clock carries on from here (stamps never go backwards)."""
        self._time_base += self.sim.state.time
        self._time_base_ns += round(self.sim.state.time * 1e9)

    def _on_run_trial(self, request: Any, response: Any) -> Any:
        """A whole trial in this callback: reset, settle, the trajectory as one reference table
        through GantrySim.run, and the recording in the reply (RunTrial.srv). The physics
        thread is frozen throughout, as in a trial started by a reset."""
        try:
            positions = [float(v) for v in request.positions]
            if len(positions) != 4:
                raise ValueError(f"positions needs 4 values, got {len(positions)}")
            settle_time = float(request.settle_time)
            if not 0.0 <= settle_time <= 60.0:
                raise ValueError(f"settle_time must be in [0, 60] s, got {settle_time}")
            names, times, points_p, points_v, points_a = conv.trial_points(request)
            points = validate(
                self.joint_names,
                names,
                times,
                points_p,
                points_v,
                points_a,
                self.position_min,
                self.position_max,
            )
            with self._lock:
                self._advance_time_base()
                self.sim.reset(positions)
                self._settle_at(positions)
                self._frozen = True
                self._unfrozen.clear()
                self._trial_end = None
                measured = self.sim.state  # as a streamed trial: JTC's start state
                initial = start_state(
                    (measured.positions, measured.velocities),
                    (np.array(positions), np.zeros(4), np.zeros(4)),
                    self.interpolate_from_desired_state,
                )
                follower = TrajectoryFollower(points, 0.0, initial, initial_time=0.0)
                dt = self.sim.time_step_s
                # As a streamed trial: steps until the sim time is settle_time past the end.
                steps = max(1, math.ceil((follower.end_time + settle_time - 1e-9) / dt))
                table = follower.reference_table(np.arange(steps) * dt)
                first = self.sim.steps
                start_ns = self._stamp_ns()
                streaming = bool(request.stream)

                def publish(step: int, last: bool) -> None:
                    self._trial_steps = step
                    self._publish(self.sim.state, self._stamp_ns(), True, last_of_trial=last)

                samples = self.sim.run(
                    *table,
                    (self._trial_state_every, self._trial_imu_every, self._trial_payload_every),
                    publish if streaming else None,
                )
                samples = self.noise.trial_samples(samples)  # sensor noise, if any (exact: 0)
                self._steps += steps
                self._follower = None
                self._hold = (table[0][-1].copy(), np.zeros(4), np.zeros(4))
                base_ns = self._epoch_ns + self._time_base_ns

                def stamps(step_numbers: np.ndarray) -> np.ndarray:
                    # _stamp_ns of those steps, the same arithmetic on arrays
                    return base_ns + np.round((first + step_numbers) * dt * 1e9).astype(np.int64)

                response.record = conv.trial_record_msg(
                    samples,
                    (
                        stamps(samples.joint_steps),
                        stamps(samples.imu_steps),
                        stamps(samples.payload_steps),
                    ),
                    start_ns,
                    self.sim_config.physics_rate_hz,
                    self.joint_names,
                )
            response.success, response.message = True, f"{steps} steps"
        except TrajectoryRejected as error:
            response.success, response.message = False, f"trajectory rejected: {error}"
        except Exception as error:
            response.success, response.message = False, str(error)
        return response

    def _settle_at(self, positions: list[float]) -> None:
        """Hold ``positions`` for reset_settle_time without publishing (part of the reset)."""
        zeros = [0.0] * 4
        for _ in range(round(self.reset_settle_time * self.sim_config.physics_rate_hz)):
            self.sim.set_reference(positions, zeros, zeros)
            self.sim.step()

    # -- physics ------------------------------------------------------------------------------
    def _physics_loop(self) -> None:
        step_wall = (
            self.sim_config.time_step_s / self.real_time_factor if self.real_time_factor else 0.0
        )
        next_wall = time.monotonic()
        while self._running:
            if self._frozen:
                # Woken by the trajectory callback (or stop()); the timeout only re-checks.
                self._unfrozen.wait(0.5)
                next_wall = time.monotonic()
                continue
            with self._lock:
                if self._frozen:  # a trial reset froze the arm while this thread waited here:
                    continue  # one more step would start the trial a step late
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
                in_trial = self._trial_end is not None
                if in_trial:
                    self._trial_steps += 1
                sim_now = self.sim_time()
                stamp_ns = self._stamp_ns()
                trial_over = self._trial_end is not None and sim_now >= self._trial_end - 1e-9
                if trial_over:
                    self._trial_end = None
                    self._frozen = True
                    self._unfrozen.clear()
            try:
                self._publish(state, stamp_ns, in_trial, last_of_trial=trial_over)
            except Exception as error:
                # After Ctrl-C rclpy shuts the context down before main() stops this thread:
                # that is the end of the run, not an error worth a line.
                if self._running and self.context.ok():
                    self.get_logger().error(f"publishing failed: {error!r}")
                return
            if step_wall and not in_trial:
                next_wall += step_wall
                delay = next_wall - time.monotonic()
                if delay > 0:
                    time.sleep(delay)
                elif delay < -MAX_LAG_S:
                    next_wall = time.monotonic()  # fell behind: do not try to catch up

    def _publish(
        self, state: Any, stamp_ns: int, in_trial: bool, last_of_trial: bool = False
    ) -> None:
        """Publish what is due at this step (rates per simulated second, see the module doc).

        stamp_ns: the step's sim clock (``_stamp_ns``); last_of_trial sends every sensor now,
        so a trial's end is always reported."""
        seconds, nanoseconds = divmod(stamp_ns, 1_000_000_000)
        if self._clock_publisher is not None:
            self._clock_publisher.publish(Clock(clock=conv.time_msg_ns(stamp_ns)))
        if in_trial:
            count = self._trial_steps
            state_due = last_of_trial or count % self._trial_state_every == 0
            imu_due = last_of_trial or count % self._trial_imu_every == 0
            payload_due = last_of_trial or count % self._trial_payload_every == 0
        else:
            state_due = self._steps % self._state_every == 0
            imu_due = payload_due = self._steps % self._imu_every == 0
        if imu_due:
            imu = self._imu_message
            imu.header.stamp.sec, imu.header.stamp.nanosec = seconds, nanoseconds
            q, w, a = (
                state.imu_orientation_xyzw,
                state.imu_angular_velocity,
                state.imu_linear_acceleration,
            )
            if self.noise.enabled:
                w, a = self.noise.gyro(w), self.noise.accelerometer(a)
            o = imu.orientation
            o.x, o.y, o.z, o.w = float(q[0]), float(q[1]), float(q[2]), float(q[3])
            r = imu.angular_velocity
            r.x, r.y, r.z = float(w[0]), float(w[1]), float(w[2])
            f = imu.linear_acceleration
            f.x, f.y, f.z = float(a[0]), float(a[1]), float(a[2])
            self._imu_publisher.publish(imu)
        if payload_due:
            payload = self._payload_message
            payload.header.stamp.sec, payload.header.stamp.nanosec = seconds, nanoseconds
            displacement = state.payload_displacement
            if self.noise.enabled:
                displacement = self.noise.payload(displacement)
            payload.vector.x = float(displacement[0])
            payload.vector.y = float(displacement[1])
            self._payload_publisher.publish(payload)
        if state_due:  # last: whoever has this step's joint state was also sent its IMU sample
            joint_state = self._state_message
            joint_state.header.stamp.sec, joint_state.header.stamp.nanosec = seconds, nanoseconds
            joint_state.position = state.positions.tolist()
            joint_state.velocity = state.velocities.tolist()
            joint_state.effort = state.efforts.tolist()
            self._state_publisher.publish(joint_state)

    def stop(self) -> None:
        self._running = False
        self._unfrozen.set()
        if self._physics.is_alive():
            self._physics.join(timeout=2.0)
        self.sim.close()


def main(args: list[str] | None = None) -> int:
    rclpy.init(args=args)
    node: SimNode | None = None
    try:
        node = SimNode()
        executor = SingleThreadedExecutor()
        executor.add_node(node)
        executor.spin()
    except (ValueError, ParameterException) as error:
        # A YAML or -p value out of its declared range, of the wrong type or inconsistent.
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
