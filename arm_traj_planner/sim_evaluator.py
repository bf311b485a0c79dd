"""``fitness: sim``: run candidate trajectories on simulated arms through ROS and measure them.

The planner node owns one :class:`SimEvaluator`; :func:`arm_traj_planner.planner.plan` calls it
as its Evaluator (a batch of trajectories in, one Measurement each out), so the measured fitness
is one more evaluator behind the optimiser, not a second planner. Only topics and services a
real arm also has are used: the JTC trajectory topic, /joint_states, imu/data (and, in the
simulation, payload/displacement), plus the sim's reset service to put the arm at the start
(on a real arm a return move does that: ``trial_reset: return_move``).

Each arm is a :class:`SimChannel` in its own namespace; a batch is spread over the channels
in parallel, one worker thread each. All waiting happens in those workers or in the service
callback's thread, on events set by subscription callbacks running in the channels' own
callback groups of the MultiThreadedExecutor, so nothing waits on a callback that cannot run.
A channel that does not answer within the timeout raises SimulatorUnavailable.
"""

from __future__ import annotations

import threading
from collections.abc import Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from arm_traj_interfaces.srv import ResetArm
from geometry_msgs.msg import Vector3Stamped
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup
from rclpy.node import Node
from rclpy.qos import QoSProfile, QoSReliabilityPolicy
from sensor_msgs.msg import Imu, JointState
from trajectory_msgs.msg import JointTrajectory

from . import ros_conversions as conv
from .measurement import Recording, measure
from .objectives import Measurement
from .planner import SimulatorUnavailable
from .trajectory import sample

SENSOR_QOS = QoSProfile(depth=1000, reliability=QoSReliabilityPolicy.RELIABLE)
RELIABLE = QoSProfile(depth=10, reliability=QoSReliabilityPolicy.RELIABLE)
TRAJECTORY_TOPIC = "joint_trajectory_controller/joint_trajectory"


def _name(namespace: str, name: str) -> str:
    namespace = namespace.strip("/")
    return f"{namespace}/{name}" if namespace else name


@dataclass
class _Buffers:
    joint_times: list[float] = field(default_factory=list)
    joint_positions: list[list[float]] = field(default_factory=list)
    imu_times: list[float] = field(default_factory=list)
    imu_acceleration: list[tuple[float, float, float]] = field(default_factory=list)
    imu_rate: list[tuple[float, float, float]] = field(default_factory=list)
    imu_orientation: list[tuple[float, float, float, float]] = field(default_factory=list)
    payload_times: list[float] = field(default_factory=list)
    payload: list[tuple[float, float]] = field(default_factory=list)


class SimChannel:
    """One simulated (or real) arm the evaluator runs candidates on."""

    def __init__(self, node: Node, namespace: str, joint_names: Sequence[str]) -> None:
        self.namespace = namespace
        self.joint_names = list(joint_names)
        self._group = MutuallyExclusiveCallbackGroup()
        self._lock = threading.Lock()
        self._buffers: _Buffers | None = None
        self._window = (0.0, 0.0)
        self._done = threading.Event()
        self._reset = node.create_client(
            ResetArm, _name(namespace, "reset"), callback_group=self._group
        )
        self._publisher = node.create_publisher(
            JointTrajectory, _name(namespace, TRAJECTORY_TOPIC), RELIABLE
        )
        node.create_subscription(
            JointState,
            _name(namespace, "joint_states"),
            self._on_state,
            SENSOR_QOS,
            callback_group=self._group,
        )
        node.create_subscription(
            Imu,
            _name(namespace, "imu/data"),
            self._on_imu,
            SENSOR_QOS,
            callback_group=self._group,
        )
        node.create_subscription(
            Vector3Stamped,
            _name(namespace, "payload/displacement"),
            self._on_payload,
            SENSOR_QOS,
            callback_group=self._group,
        )

    @property
    def label(self) -> str:
        return self.namespace or "/"

    # -- subscription callbacks (channel's own group) -----------------------------------------
    def _in_window(self, stamp: Any) -> float | None:
        seconds = conv.time_seconds(stamp)
        start, end = self._window
        return seconds - start if start - 1e-9 <= seconds <= end + 1e-6 else None

    def _on_state(self, message: JointState) -> None:
        with self._lock:
            if self._buffers is None:
                return
            elapsed = self._in_window(message.header.stamp)
            if elapsed is None:
                return
            positions = conv.positions_by_name(message, self.joint_names)
            if positions is not None:
                self._buffers.joint_times.append(elapsed)
                self._buffers.joint_positions.append(positions)
            if conv.time_seconds(message.header.stamp) >= self._window[1] - 1e-9:
                self._done.set()

    def _on_imu(self, message: Imu) -> None:
        with self._lock:
            if self._buffers is None:
                return
            elapsed = self._in_window(message.header.stamp)
            if elapsed is None:
                return
            a, w, q = message.linear_acceleration, message.angular_velocity, message.orientation
            self._buffers.imu_times.append(elapsed)
            self._buffers.imu_acceleration.append((a.x, a.y, a.z))
            self._buffers.imu_rate.append((w.x, w.y, w.z))
            self._buffers.imu_orientation.append((q.x, q.y, q.z, q.w))

    def _on_payload(self, message: Vector3Stamped) -> None:
        with self._lock:
            if self._buffers is None:
                return
            elapsed = self._in_window(message.header.stamp)
            if elapsed is not None:
                self._buffers.payload_times.append(elapsed)
                self._buffers.payload.append((message.vector.x, message.vector.y))

    # -- one run (worker thread) --------------------------------------------------------------
    def available(self) -> bool:
        return self._reset.service_is_ready()

    def reset(
        self, positions: Sequence[float], trial: bool, settle_time: float, timeout: float
    ) -> Any:
        """Call the arm's reset service; raises SimulatorUnavailable if it does not answer."""
        if not self._reset.wait_for_service(timeout_sec=min(timeout, 1.0)):
            raise SimulatorUnavailable(f"simulated arm '{self.label}' is not available")
        request = ResetArm.Request()
        request.positions = [float(v) for v in positions]
        request.trial = trial
        request.settle_time = float(settle_time)
        answered = threading.Event()
        future = self._reset.call_async(request)
        future.add_done_callback(lambda _future: answered.set())
        if not answered.wait(timeout):
            self._reset.remove_pending_request(future)
            raise SimulatorUnavailable(
                f"simulated arm '{self.label}' did not answer its reset within {timeout} s"
            )
        response = future.result()
        if response is None or not response.success:
            reason = "no response" if response is None else response.message
            raise SimulatorUnavailable(f"simulated arm '{self.label}' refused a reset: {reason}")
        return response

    def run(
        self,
        message: JointTrajectory,
        start: Sequence[float],
        duration: float,
        settle_time: float,
        timeout: float,
    ) -> Recording:
        """Put the arm at ``start``, run ``message`` and record until it has settled."""
        response = self.reset(start, trial=True, settle_time=settle_time, timeout=timeout)
        start_time = conv.time_seconds(response.sim_time)
        with self._lock:
            self._buffers = _Buffers()
            self._window = (start_time, start_time + duration + settle_time)
            self._done.clear()
        message.header.stamp = conv.time_msg(0.0)  # start on receipt: the trial's start
        self._publisher.publish(message)
        finished = self._done.wait(timeout + duration + settle_time)
        with self._lock:
            buffers, self._buffers = self._buffers, None
        if not finished or buffers is None:
            raise SimulatorUnavailable(
                f"simulated arm '{self.label}' stopped answering during a trial "
                f"(no joint state past the move within {timeout} s)"
            )
        return Recording(
            joint_times=np.asarray(buffers.joint_times),
            joint_positions=np.asarray(buffers.joint_positions).reshape(-1, 4),
            imu_times=np.asarray(buffers.imu_times),
            imu_linear_acceleration=np.asarray(buffers.imu_acceleration).reshape(-1, 3),
            imu_angular_velocity=np.asarray(buffers.imu_rate).reshape(-1, 3),
            imu_orientation_xyzw=np.asarray(buffers.imu_orientation).reshape(-1, 4),
            payload_times=np.asarray(buffers.payload_times),
            payload_displacement=np.asarray(buffers.payload).reshape(-1, 2),
        )


class SimEvaluator:
    """Evaluator of the planner core that measures candidates on one or more arms."""

    def __init__(
        self,
        node: Node,
        namespaces: Sequence[str],
        joint_names: Sequence[str],
        timeout: float,
        settle_time: float,
        sample_rate_hz: float,
        filter_cutoff_hz: float,
    ) -> None:
        self.channels = [SimChannel(node, namespace, joint_names) for namespace in namespaces]
        self.joint_names = list(joint_names)
        self.timeout = timeout
        self.settle_time = settle_time
        self.sample_rate_hz = sample_rate_hz
        self.filter_cutoff_hz = filter_cutoff_hz
        # One worker per channel; a channel runs one trial at a time.
        self._channel_locks = [threading.Lock() for _ in self.channels]
        self._pool = ThreadPoolExecutor(max_workers=len(self.channels), thread_name_prefix="sim")
        self.runs = 0

    def configure(self, timeout: float, settle_time: float, sample_rate_hz: float) -> None:
        self.timeout, self.settle_time, self.sample_rate_hz = timeout, settle_time, sample_rate_hz

    def __call__(self, trajectories: Sequence[Any]) -> list[Measurement]:
        if not trajectories:
            return []
        jobs: list[list[int]] = [[] for _ in self.channels]
        for index in range(len(trajectories)):
            jobs[index % len(self.channels)].append(index)
        results: list[Measurement | None] = [None] * len(trajectories)

        def work(channel_index: int) -> None:
            channel = self.channels[channel_index]
            with self._channel_locks[channel_index]:
                for index in jobs[channel_index]:
                    results[index] = self._run_one(channel, trajectories[index])

        futures = [self._pool.submit(work, i) for i, job in enumerate(jobs) if job]
        for future in futures:
            future.result()  # re-raises SimulatorUnavailable from a worker
        return [result for result in results if result is not None]

    def _run_one(self, channel: SimChannel, trajectory: Any) -> Measurement:
        samples = sample(trajectory, self.sample_rate_hz)
        message = conv.trajectory_to_msg(self.joint_names, samples)
        recording = channel.run(
            message,
            samples.positions[0].tolist(),
            float(trajectory.duration),
            self.settle_time,
            self.timeout,
        )
        self.runs += 1
        try:
            return measure(
                recording, trajectory.at_time, float(trajectory.duration), self.filter_cutoff_hz
            )
        except ValueError as error:
            raise SimulatorUnavailable(
                f"simulated arm '{channel.label}' sent too little data: {error}"
            ) from None

    def restore(self, positions: Sequence[float]) -> None:
        """Reset every arm to ``positions``, at rest and paced (not a trial)."""
        for channel, lock in zip(self.channels, self._channel_locks, strict=True):
            with lock:
                channel.reset(positions, trial=False, settle_time=0.0, timeout=self.timeout)

    def close(self) -> None:
        self._pool.shutdown(wait=False, cancel_futures=True)
