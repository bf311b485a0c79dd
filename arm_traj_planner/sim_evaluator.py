"""``fitness: sim``: run candidate trajectories on simulated arms through ROS and measure them.

The planner node owns one :class:`SimEvaluator`; :func:`arm_traj_planner.planner.plan` calls it
as its Evaluator (a batch of trajectories in, one Measurement each out), so the measured fitness
is one more evaluator behind the optimiser, not a second planner. Only topics and services a
real arm also has are used: the JTC trajectory topic, /joint_states, imu/data (and, in the
simulation, payload/displacement), plus, to put the arm at the start of each candidate, either
the sim's reset service (``trial_reset: reset``: frozen until the candidate arrives, then run
as fast as the machine allows) or, as a real arm driven by joint_trajectory_controller needs,
a return move planned by the planner itself and run in real time (``trial_reset:
return_move``); the candidate then starts at a stamped time just after the arm has settled.

Each arm is a :class:`SimChannel` in its own namespace, with its own threads, so arms never
queue behind each other or behind the planner node's executor:

* an I/O node (reset client, trajectory publisher) spun by a SingleThreadedExecutor thread;
* its sensor subscriptions in a :class:`DrainedSubscriptions` (a node in no executor, one
  thread taking every queued message per wake-up). A trial delivers ~900 messages in ~50 ms;
  rclpy's executors spend 130-300 us of Python per callback, the drain ~15 us per message.

A batch is spread over the channels, one worker thread each. A worker pipelines: it publishes
candidate k, then measures candidate k-1 and prepares the message of k+1 while the sim runs k.
All waiting is on events set by those threads, so nothing waits on a callback that cannot run.
A channel that does not answer within the timeout raises SimulatorUnavailable.
"""

from __future__ import annotations

import contextlib
import threading
import time
from collections.abc import Callable, Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from arm_traj_interfaces.srv import ResetArm, RunTrial
from builtin_interfaces.msg import Time
from geometry_msgs.msg import Vector3Stamped
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import QoSProfile, QoSReliabilityPolicy
from sensor_msgs.msg import Imu, JointState
from trajectory_msgs.msg import JointTrajectory

from . import ros_conversions as conv
from .drained_subscriptions import DrainedSubscriptions
from .measurement import Recording, measure
from .objectives import Measurement, unmeasured
from .planner import SimulatorUnavailable
from .trajectory import sample

SENSOR_QOS = QoSProfile(depth=2000, reliability=QoSReliabilityPolicy.RELIABLE)
RELIABLE = QoSProfile(depth=10, reliability=QoSReliabilityPolicy.RELIABLE)
TRAJECTORY_TOPIC = "joint_trajectory_controller/joint_trajectory"
STAMP_TOLERANCE_S = 1e-6  # stamps are rounded to the ns; this is the trial end's slack
MAX_SAMPLE_GAP = 1.6  # an IMU gap this many nominal intervals long means samples were lost
TRIAL_ATTEMPTS = 2  # a trial that lost samples is run once more before giving up


ReturnMove = Callable[[Sequence[float], Sequence[float]], tuple[JointTrajectory, float]]
"""(current joint positions, start) -> (a trajectory from current to start, its duration s)."""
RETURN_TOLERANCE = 2e-3  # m or rad: close enough to the start to begin a candidate
RETURN_SETTLE_S = 0.3  # s of rest after the return move, before the candidate starts
START_LEAD_S = 0.1  # s between the arm's latest state stamp and the candidate's start stamp


def _name(namespace: str, name: str) -> str:
    namespace = namespace.strip("/")
    return f"{namespace}/{name}" if namespace else name


@dataclass
class _Buffers:
    """One trial's samples as they arrive; times are stamps in ns."""

    joint_times: list[int] = field(default_factory=list)
    joint_positions: list[list[float]] = field(default_factory=list)
    imu_times: list[int] = field(default_factory=list)
    imu_acceleration: list[tuple[float, float, float]] = field(default_factory=list)
    imu_rate: list[tuple[float, float, float]] = field(default_factory=list)
    imu_orientation: list[tuple[float, float, float, float]] = field(default_factory=list)
    payload_times: list[int] = field(default_factory=list)
    payload: list[tuple[float, float]] = field(default_factory=list)


def _drop_before(buffers: _Buffers, start_ns: int) -> None:
    """Drop the samples stamped before ``start_ns`` (they belong to what ran before)."""
    for times, *values in (
        (buffers.joint_times, buffers.joint_positions),
        (buffers.imu_times, buffers.imu_acceleration, buffers.imu_rate, buffers.imu_orientation),
        (buffers.payload_times, buffers.payload),
    ):
        keep = [i for i, stamp in enumerate(times) if stamp >= start_ns]
        if len(keep) != len(times):
            for column in (times, *values):
                column[:] = [column[i] for i in keep]


class SamplesLost(Exception):
    """A trial's recording has gaps (the transport dropped messages)."""


def _stamp_ns(stamp: Any) -> int:
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


class SimChannel:
    """One simulated (or real) arm the evaluator runs candidates on, with its own threads.

    ``node`` is the planner node: the channel's nodes share its context and namespace."""

    def __init__(
        self,
        node: Node,
        namespace: str,
        joint_names: Sequence[str],
        index: int,
        return_move: ReturnMove | None = None,
        transport: str = "stream",
    ) -> None:
        self.namespace = namespace
        self.return_move = return_move
        # 'record': a trial is one run_trial call answered with its whole recording;
        # 'stream': a trial reset, the trajectory, and the sensor topics. An arm without a
        # reset (return_move) has only the streams.
        if transport not in ("record", "stream"):
            raise ValueError(f"transport must be 'record' or 'stream', got {transport!r}")
        self.transport = "stream" if return_move is not None else transport
        # Also collect the streams of a record trial (RunTrial.stream), into last_streamed:
        # for checking that both ways give the same Recording.
        self.stream_records = False
        self.last_streamed: Recording | None = None
        self._trial: tuple[Any, threading.Event] | None = None  # (future, answered)
        self.trials = 0  # trials measured on this arm (how a batch was spread)
        self._latest: tuple[int, list[float]] | None = None  # (stamp ns, positions)
        self._latest_event = threading.Event()
        self.joint_names = list(joint_names)
        self._joint_index: dict[str, int] | None = None
        self._lock = threading.Lock()
        self._buffers: _Buffers | None = None
        self._window_ns = (0, 0)  # [trial start, trial end] in stamp ns
        self._done = threading.Event()
        context = node.context
        options: dict[str, Any] = {
            "namespace": node.get_namespace(),
            "context": context,
            "use_global_arguments": False,  # the planner's -r/-p arguments are not for these
            "start_parameter_services": False,
        }
        self.io_node = Node(f"{node.get_name()}_arm_{index}_io", **options)
        self._reset = self.io_node.create_client(ResetArm, _name(namespace, "reset"))
        self._run_trial = self.io_node.create_client(RunTrial, _name(namespace, "run_trial"))
        self._publisher = self.io_node.create_publisher(
            JointTrajectory, _name(namespace, TRAJECTORY_TOPIC), RELIABLE
        )
        self.sensors = DrainedSubscriptions(
            node,
            f"{node.get_name()}_arm_{index}_sensors",
            [
                (JointState, _name(namespace, "joint_states"), SENSOR_QOS, self._on_state),
                (Imu, _name(namespace, "imu/data"), SENSOR_QOS, self._on_imu),
                (
                    Vector3Stamped,
                    _name(namespace, "payload/displacement"),
                    SENSOR_QOS,
                    self._on_payload,
                ),
            ],
        )
        self._executor = SingleThreadedExecutor(context=context)
        self._executor.add_node(self.io_node)
        self._io_thread = threading.Thread(
            target=self._spin_io, name=f"arm-io-{self.label}", daemon=True
        )
        self._io_thread.start()

    @property
    def label(self) -> str:
        return self.namespace or "/"

    # -- threads ------------------------------------------------------------------------------
    def _spin_io(self) -> None:
        with contextlib.suppress(Exception):  # shutdown of the context ends the spin
            self._executor.spin()

    # -- per-message handlers (drain thread) --------------------------------------------------
    def _on_state(self, message: JointState) -> None:
        stamp = _stamp_ns(message.header.stamp)
        with self._lock:
            buffers = self._buffers
            if self.return_move is None and (buffers is None or stamp < self._window_ns[0]):
                return
            if self._joint_index is None or len(message.name) != len(self._joint_index):
                index = {name: i for i, name in enumerate(message.name)}
                if any(name not in index for name in self.joint_names):
                    return
                self._joint_index = index
            position = message.position
            order = self._joint_index
            positions = [position[order[name]] for name in self.joint_names]
            if self.return_move is not None:
                self._latest = (stamp, positions)
                self._latest_event.set()
            if buffers is None or stamp < self._window_ns[0]:
                return
            buffers.joint_times.append(stamp)
            buffers.joint_positions.append(positions)
            if stamp >= self._window_ns[1] - STAMP_TOLERANCE_S * 1e9:
                self._done.set()

    def _on_imu(self, message: Imu) -> None:
        stamp = _stamp_ns(message.header.stamp)
        with self._lock:
            buffers = self._buffers
            if buffers is None or stamp < self._window_ns[0]:
                return
            a, w, q = message.linear_acceleration, message.angular_velocity, message.orientation
            buffers.imu_times.append(stamp)
            buffers.imu_acceleration.append((a.x, a.y, a.z))
            buffers.imu_rate.append((w.x, w.y, w.z))
            buffers.imu_orientation.append((q.x, q.y, q.z, q.w))

    def _on_payload(self, message: Vector3Stamped) -> None:
        stamp = _stamp_ns(message.header.stamp)
        with self._lock:
            buffers = self._buffers
            if buffers is None or stamp < self._window_ns[0]:
                return
            buffers.payload_times.append(stamp)
            buffers.payload.append((message.vector.x, message.vector.y))

    # -- one run (worker thread) --------------------------------------------------------------
    def available(self) -> bool:
        if self.transport == "record":
            return self._run_trial.service_is_ready()
        return self._reset.service_is_ready()

    def reset(
        self, positions: Sequence[float], trial: bool, settle_time: float, timeout: float
    ) -> Any:
        """Call the arm's reset service; raises SimulatorUnavailable if it does not answer."""
        if not self._reset.service_is_ready() and not self._reset.wait_for_service(
            timeout_sec=min(timeout, 1.0)
        ):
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

    def start(
        self,
        message: JointTrajectory,
        start: Sequence[float],
        duration: float,
        settle_time: float,
        timeout: float,
    ) -> None:
        """Put the arm at ``start`` (a trial reset, or a return move) and send it ``message``;
        returns once the candidate is on its way."""
        if self.return_move is not None:
            self._start_after_return_move(message, start, duration, settle_time, timeout)
            return
        if self.transport == "record":
            if not isinstance(message, RunTrial.Request):
                raise TypeError("a 'record' arm runs RunTrial requests (conv.trial_request)")
            message.positions = [float(v) for v in start]
            message.settle_time = float(settle_time)
            message.stream = self.stream_records
            self._start_record(message, timeout)
            return
        response = self.reset(start, trial=True, settle_time=settle_time, timeout=timeout)
        # Stamp 0 = start on receipt, which for a frozen trial arm is its reset time.
        self._send(message, _stamp_ns(response.sim_time), duration + settle_time, stamp_ns=0)

    def _send(
        self, message: JointTrajectory, start_ns: int, window_s: float, stamp_ns: int
    ) -> None:
        """Open the recording window [start_ns, start_ns + window_s] and publish ``message``
        with header stamp ``stamp_ns`` (0 = start on receipt)."""
        with self._lock:
            self._buffers = _Buffers()
            self._window_ns = (start_ns, start_ns + round(window_s * 1e9))
            self._done.clear()
        message.header.stamp = Time(sec=stamp_ns // 1_000_000_000, nanosec=stamp_ns % 1_000_000_000)
        self._publisher.publish(message)

    def latest_state(self, timeout: float) -> tuple[int, list[float]]:
        """(stamp ns, positions) of the arm's latest joint state; waits up to ``timeout``."""
        if not self._latest_event.wait(timeout):
            raise SimulatorUnavailable(f"arm '{self.label}' sent no joint state in {timeout} s")
        with self._lock:
            assert self._latest is not None
            return self._latest

    def _start_after_return_move(
        self,
        message: JointTrajectory,
        start: Sequence[float],
        duration: float,
        settle_time: float,
        timeout: float,
    ) -> None:
        """Bring the arm back to ``start`` with a planned move, let it settle, then schedule the
        candidate at a stamp just ahead of the arm's clock and open the recording window."""
        assert self.return_move is not None
        _, here = self.latest_state(timeout)
        if max(abs(a - b) for a, b in zip(here, start, strict=True)) > RETURN_TOLERANCE:
            back, back_duration = self.return_move(here, start)
            back.header.stamp = conv.time_msg(0.0)
            self._publisher.publish(back)
            deadline = time.monotonic() + back_duration + timeout
            while True:
                _, here = self.latest_state(timeout)
                if max(abs(a - b) for a, b in zip(here, start, strict=True)) <= RETURN_TOLERANCE:
                    break
                if time.monotonic() > deadline:
                    raise SimulatorUnavailable(
                        f"arm '{self.label}' did not get back to the start within "
                        f"{back_duration + timeout:.3g} s (at {here})"
                    )
                time.sleep(0.01)
        time.sleep(RETURN_SETTLE_S)  # let what the return move excited die out first
        stamp_ns, _ = self.latest_state(timeout)
        start_ns = stamp_ns + round(START_LEAD_S * 1e9)
        self._send(message, start_ns, duration + settle_time, stamp_ns=start_ns)

    def _start_record(self, request: Any, timeout: float) -> None:
        """Send the trial as one run_trial request; finish() waits for its reply."""
        if not self._run_trial.service_is_ready() and not self._run_trial.wait_for_service(
            timeout_sec=min(timeout, 1.0)
        ):
            raise SimulatorUnavailable(
                f"simulated arm '{self.label}' is not available: no run_trial service found "
                "(trial_transport 'record'; an arm that has only a reset needs 'stream')"
            )
        if self.stream_records:  # collect the streams too, from whatever comes next
            with self._lock:
                self._buffers = _Buffers()
                self._window_ns = (0, 2**62)
                self._done.clear()
        answered = threading.Event()
        future = self._run_trial.call_async(request)
        future.add_done_callback(lambda _future: answered.set())
        self._trial = (future, answered)

    def _finish_record(self, wait: float) -> Recording:
        assert self._trial is not None
        (future, answered), self._trial = self._trial, None
        if not answered.wait(wait):
            self._run_trial.remove_pending_request(future)
            raise SimulatorUnavailable(
                f"simulated arm '{self.label}' did not answer a trial within {wait:.3g} s"
            )
        response = future.result()
        if response is None or not response.success:
            reason = "no response" if response is None else response.message
            raise SimulatorUnavailable(f"simulated arm '{self.label}' refused a trial: {reason}")
        record = response.record
        try:
            recording = conv.recording_from_trial_record(record, self.joint_names)
        except ValueError as error:
            raise SimulatorUnavailable(f"simulated arm '{self.label}': {error}") from None
        if self.stream_records:
            start_ns, end_ns = conv.stamp_ns(record.start), int(record.joint_stamps[-1])
            with self._lock:
                self._window_ns = (start_ns, end_ns)
                if self._buffers is not None and any(
                    stamp >= end_ns for stamp in self._buffers.joint_times
                ):
                    self._done.set()
            self.last_streamed = self._finish_streams(wait)
        return recording

    def finish(self, wait: float) -> Recording:
        """Wait up to ``wait`` s for the running trial to end; its Recording.

        Raises SimulatorUnavailable if it does not end, SamplesLost if the IMU stream has
        gaps."""
        if self._trial is not None:
            return self._finish_record(wait)
        return self._finish_streams(wait)

    def _finish_streams(self, wait: float) -> Recording:
        finished = self._done.wait(wait)
        with self._lock:
            buffers, self._buffers = self._buffers, None
            start_ns = self._window_ns[0]
        if not finished or buffers is None:
            raise SimulatorUnavailable(
                f"simulated arm '{self.label}' stopped answering during a trial "
                f"(no joint state past the move within {wait:.3g} s)"
            )
        _drop_before(buffers, start_ns)

        def seconds(stamps: list[int]) -> np.ndarray:
            return conv.seconds_since(stamps, start_ns)

        imu_times = seconds(buffers.imu_times)
        if imu_times.size >= 3:
            gaps = np.diff(imu_times)
            if np.max(gaps) > MAX_SAMPLE_GAP * np.median(gaps):
                raise SamplesLost(
                    f"simulated arm '{self.label}': IMU samples lost "
                    f"(gap {np.max(gaps) * 1e3:.1f} ms, nominal {np.median(gaps) * 1e3:.1f} ms)"
                )
        return Recording(
            joint_times=seconds(buffers.joint_times),
            joint_positions=np.asarray(buffers.joint_positions, dtype=float).reshape(-1, 4),
            imu_times=imu_times,
            imu_linear_acceleration=np.asarray(buffers.imu_acceleration).reshape(-1, 3),
            imu_angular_velocity=np.asarray(buffers.imu_rate).reshape(-1, 3),
            imu_orientation_xyzw=np.asarray(buffers.imu_orientation).reshape(-1, 4),
            payload_times=seconds(buffers.payload_times),
            payload_displacement=np.asarray(buffers.payload).reshape(-1, 2),
        )

    def run(
        self,
        message: JointTrajectory,
        start: Sequence[float],
        duration: float,
        settle_time: float,
        timeout: float,
    ) -> Recording:
        """Put the arm at ``start``, run ``message`` and record until it has settled."""
        self.start(message, start, duration, settle_time, timeout)
        return self.finish(timeout + duration + settle_time)

    def close(self) -> None:
        self.sensors.close()
        self._executor.shutdown(timeout_sec=1.0)
        self._io_thread.join(timeout=1.0)
        with contextlib.suppress(Exception):
            self.io_node.destroy_node()


@dataclass
class _Prepared:
    """A candidate ready to send: its message and what the run needs to know."""

    trajectory: Any
    message: Any  # a JointTrajectory, or for a 'record' arm a RunTrial request
    start: list[float]
    duration: float


class SimEvaluator:
    """Evaluator of the planner core that measures candidates on one or more arms.

    return_move: None to put each arm at a candidate's start with the sim's trial reset; a
    ReturnMove (current, start) -> (JointTrajectory, duration s) for arms without a reset.
    transport: with a trial reset, 'record' (one run_trial call per candidate, the recording
    in its reply) or 'stream' (a reset, the trajectory topic and the sensor topics)."""

    def __init__(
        self,
        node: Node,
        namespaces: Sequence[str],
        joint_names: Sequence[str],
        timeout: float,
        settle_time: float,
        sample_rate_hz: float,
        filter_cutoff_hz: float,
        return_move: ReturnMove | None = None,
        transport: str = "record",
    ) -> None:
        self.channels = [
            SimChannel(node, namespace, joint_names, index, return_move, transport)
            for index, namespace in enumerate(namespaces)
        ]
        self.joint_names = list(joint_names)
        self.timeout = timeout
        self.settle_time = settle_time
        self.sample_rate_hz = sample_rate_hz
        self.filter_cutoff_hz = filter_cutoff_hz
        # One worker per channel; a channel runs one trial at a time.
        self._channel_locks = [threading.Lock() for _ in self.channels]
        self._pool = ThreadPoolExecutor(
            max_workers=max(1, len(self.channels)), thread_name_prefix="sim"
        )
        self.runs = 0
        self.retries = 0

    def configure(self, timeout: float, settle_time: float, sample_rate_hz: float) -> None:
        self.timeout, self.settle_time, self.sample_rate_hz = timeout, settle_time, sample_rate_hz

    def __call__(
        self, trajectories: Sequence[Any], should_stop: Callable[[], bool] | None = None
    ) -> list[Measurement]:
        """One Measurement per trajectory, in order. should_stop is polled before each
        candidate starts (a cancel waits for at most the trial in flight per arm); the
        candidates it skips get objectives.unmeasured()."""
        if not trajectories:
            return []
        if not self.channels:
            raise SimulatorUnavailable("fitness 'sim' needs a simulated arm; none is configured")
        # Prefer arms that are up; a batch fails only if none is.
        ready = [i for i, channel in enumerate(self.channels) if channel.available()]
        order = ready or list(range(len(self.channels)))
        jobs: dict[int, list[int]] = {i: [] for i in order}
        for index in range(len(trajectories)):
            jobs[order[index % len(order)]].append(index)
        results: list[Measurement | None] = [None] * len(trajectories)
        timeout, settle_time = self.timeout, self.settle_time  # one snapshot per batch

        def work(channel_index: int) -> None:
            channel = self.channels[channel_index]
            indices = jobs[channel_index]
            with self._channel_locks[channel_index]:
                upcoming = self._prepare(trajectories[indices[0]], channel)
                pending: tuple[int, _Prepared, Recording] | None = None
                for position, index in enumerate(indices):
                    if should_stop is not None and should_stop():
                        break
                    current = upcoming
                    channel.start(
                        current.message, current.start, current.duration, settle_time, timeout
                    )
                    # While the arm runs this candidate: measure the last, prepare the next.
                    if pending is not None:
                        results[pending[0]] = self._measure(channel, *pending[1:])
                    if position + 1 < len(indices):
                        upcoming = self._prepare(trajectories[indices[position + 1]], channel)
                    recording = self._finish(channel, current, settle_time, timeout)
                    pending = (index, current, recording)
                if pending is not None:
                    results[pending[0]] = self._measure(channel, *pending[1:])

        futures = [self._pool.submit(work, i) for i, job in jobs.items() if job]
        for future in futures:
            future.result()  # re-raises SimulatorUnavailable from a worker
        joints = len(self.joint_names)
        return [unmeasured(joints) if result is None else result for result in results]

    def _prepare(self, trajectory: Any, channel: SimChannel) -> _Prepared:
        """The candidate as ``channel`` takes it: a RunTrial request's arrays for a 'record'
        arm (start and settle time are filled in when it is sent), else a JointTrajectory."""
        samples = sample(trajectory, self.sample_rate_hz)
        start = samples.positions[0].tolist()
        if channel.transport == "record":
            message: Any = conv.trial_request(self.joint_names, samples, start, 0.0)
        else:
            message = conv.trajectory_to_msg(self.joint_names, samples)
        return _Prepared(
            trajectory=trajectory,
            message=message,
            start=start,
            duration=float(trajectory.duration),
        )

    def _finish(
        self, channel: SimChannel, prepared: _Prepared, settle_time: float, timeout: float
    ) -> Recording:
        wait = timeout + prepared.duration + settle_time
        for attempt in range(TRIAL_ATTEMPTS):
            try:
                if attempt:
                    self.retries += 1
                    channel.start(
                        prepared.message, prepared.start, prepared.duration, settle_time, timeout
                    )
                recording = channel.finish(wait)
                self.runs += 1
                channel.trials += 1
                return recording
            except SamplesLost as error:
                lost = error
        raise SimulatorUnavailable(f"{lost} in {TRIAL_ATTEMPTS} attempts") from None

    def _measure(
        self, channel: SimChannel, prepared: _Prepared, recording: Recording
    ) -> Measurement:
        try:
            return measure(
                recording, prepared.trajectory.at_time, prepared.duration, self.filter_cutoff_hz
            )
        except ValueError as error:
            raise SimulatorUnavailable(
                f"simulated arm '{channel.label}' sent too little data: {error}"
            ) from None

    def trial_counts(self) -> dict[str, int]:
        """Trials measured so far on each arm, by its label."""
        return {channel.label: channel.trials for channel in self.channels}

    def restore(self, positions: Sequence[float]) -> None:
        """Reset every arm to ``positions``, at rest and paced (not a trial)."""
        for channel, lock in zip(self.channels, self._channel_locks, strict=True):
            with lock:
                channel.reset(positions, trial=False, settle_time=0.0, timeout=self.timeout)

    def close(self) -> None:
        self._pool.shutdown(wait=False, cancel_futures=True)
        for channel in self.channels:
            channel.close()
