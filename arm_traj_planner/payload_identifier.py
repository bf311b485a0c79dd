"""``identify_payload`` on the arm: the ROS side of identification.py.

The planner node owns one :class:`PayloadIdentifier`. A run:

1. subscribes the arm's ``joint_states``, ``payload/displacement`` and ``imu/data`` in a
   :class:`~arm_traj_planner.sim_evaluator.DrainedSubscriptions` of its own (created for the
   run and closed after it, so an idle planner pays nothing for those topics);
2. waits for a joint state: where the arm is, and its clock (the state's stamp);
3. plans the excitation move with the core planner (identification.excitation_request) and
   publishes it on the trajectory topic stamped a moment ahead of the arm's clock, so the
   move's end, and the free decay after it, are known on that clock (a real JTC arm honours
   header.stamp the same way);
4. records until a joint state stamped past the decay's end arrives, sends the arm back to
   where it was, and fits (identification.identify_recording).

All waiting is on events set by the drain thread, never on a callback of the planner's
executor, so the service callback that runs this cannot wait on itself. One run at a time.
"""

from __future__ import annotations

import threading
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from builtin_interfaces.msg import Time
from geometry_msgs.msg import Vector3Stamped
from rclpy.node import Node
from rclpy.qos import QoSProfile, QoSReliabilityPolicy
from sensor_msgs.msg import Imu, JointState
from trajectory_msgs.msg import JointTrajectory

from . import config as cfg
from . import ros_conversions as conv
from .identification import (
    Identification,
    IdentifyOptions,
    SensorRecording,
    excitation_request,
    identify_recording,
    return_request,
)
from .measurement import FREE_DECAY_DELAY_S
from .planner import InvalidRequest, SimulatorUnavailable, plan
from .sim_evaluator import DrainedSubscriptions

SENSOR_QOS = QoSProfile(depth=2000, reliability=QoSReliabilityPolicy.RELIABLE)
START_LEAD_S = 0.2  # s between the arm's latest state stamp and the excitation's start stamp
FIRST_STATE_WAIT_S = 1.0  # s for a first joint state before a frozen sim arm is woken


PublishTrajectory = Callable[[JointTrajectory], None]
WakeArm = Callable[[Sequence[float]], None]
"""Puts a frozen simulated arm back to paced running at the given positions (the planner's
SimEvaluator.restore); None on a real arm."""


@dataclass
class _Record:
    """Samples since the run's window opened; stamps in ns."""

    payload_times: list[int] = field(default_factory=list)
    payload: list[tuple[float, float]] = field(default_factory=list)
    imu_times: list[int] = field(default_factory=list)
    imu_orientation: list[tuple[float, float, float, float]] = field(default_factory=list)
    imu_acceleration: list[tuple[float, float, float]] = field(default_factory=list)


@dataclass(frozen=True)
class IdentifyOutcome:
    """A run's fit, and what it took: the decay window (s), the excitation's duration (s)."""

    identification: Identification
    excitation_duration: float
    start: tuple[float, ...]


def _stamp_ns(stamp: Any) -> int:
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


def _stamp(nanoseconds: int) -> Time:
    return Time(sec=nanoseconds // 1_000_000_000, nanosec=nanoseconds % 1_000_000_000)


class PayloadIdentifier:
    """Runs identifications on the arm of ``node``'s namespace (see the module docstring)."""

    def __init__(
        self,
        node: Node,
        publish: PublishTrajectory,
        wake_arm: WakeArm | None = None,
        last_known_positions: Callable[[], list[float] | None] | None = None,
    ) -> None:
        self._node = node
        self._publish = publish
        self._wake_arm = wake_arm
        self._last_known_positions = last_known_positions
        self._busy = threading.Lock()
        self._lock = threading.Lock()
        self._joint_names: list[str] = []
        self._latest: tuple[int, list[float]] | None = None
        self._have_state = threading.Event()
        self._window_start_ns: int | None = None
        self._window_end_ns = 0
        self._done = threading.Event()
        self._record = _Record()

    # -- drain thread -------------------------------------------------------------------------
    def _on_state(self, message: JointState) -> None:
        positions = conv.positions_by_name(message, self._joint_names)
        if positions is None:
            return
        stamp = _stamp_ns(message.header.stamp)
        with self._lock:
            self._latest = (stamp, positions)
            if self._window_start_ns is not None and stamp >= self._window_end_ns:
                self._done.set()
        self._have_state.set()

    def _on_payload(self, message: Vector3Stamped) -> None:
        stamp = _stamp_ns(message.header.stamp)
        with self._lock:
            if self._window_start_ns is None or stamp < self._window_start_ns:
                return
            self._record.payload_times.append(stamp)
            self._record.payload.append((message.vector.x, message.vector.y))

    def _on_imu(self, message: Imu) -> None:
        stamp = _stamp_ns(message.header.stamp)
        with self._lock:
            if self._window_start_ns is None or stamp < self._window_start_ns:
                return
            q, a = message.orientation, message.linear_acceleration
            self._record.imu_times.append(stamp)
            self._record.imu_orientation.append((q.x, q.y, q.z, q.w))
            self._record.imu_acceleration.append((a.x, a.y, a.z))

    # -- a run (service thread) -----------------------------------------------------------------
    def run(
        self, options: IdentifyOptions, config: cfg.PlannerConfig, timeout: float
    ) -> IdentifyOutcome:
        """One identification; raises a PlanningError (its code goes into the response)."""
        if not self._busy.acquire(blocking=False):
            raise InvalidRequest("an identification is already running on this arm; retry later")
        try:
            self._joint_names = list(config.joint_names)
            with self._lock:
                self._latest, self._window_start_ns = None, None
                self._record = _Record()
            self._have_state.clear()
            self._done.clear()
            sensors = DrainedSubscriptions(
                self._node,
                f"{self._node.get_name()}_identify",
                [
                    (JointState, "joint_states", SENSOR_QOS, self._on_state),
                    (Vector3Stamped, "payload/displacement", SENSOR_QOS, self._on_payload),
                    (Imu, "imu/data", SENSOR_QOS, self._on_imu),
                ],
            )
            try:
                return self._run(options, config, timeout)
            finally:
                sensors.close()
                with self._lock:
                    self._window_start_ns = None
        finally:
            self._busy.release()

    def _latest_state(self, timeout: float) -> tuple[int, list[float]]:
        if not self._have_state.wait(min(timeout, FIRST_STATE_WAIT_S)):
            # A simulated arm left frozen by a fitness: sim plan sends nothing: wake it.
            known = self._last_known_positions() if self._last_known_positions else None
            if self._wake_arm is not None and known is not None:
                self._wake_arm(known)
            if not self._have_state.wait(timeout):
                raise SimulatorUnavailable(
                    f"the arm sent no joint state on "
                    f"{self._node.resolve_topic_name('joint_states')} within {timeout} s"
                )
        with self._lock:
            assert self._latest is not None
            return self._latest

    def _run(
        self, options: IdentifyOptions, config: cfg.PlannerConfig, timeout: float
    ) -> IdentifyOutcome:
        stamp_ns, here = self._latest_state(timeout)
        excitation = plan(excitation_request(here, options, config), config)
        move = conv.trajectory_to_msg(excitation.trajectory.joint_names, excitation.samples)
        start_ns = stamp_ns + round(START_LEAD_S * 1e9)
        move_end_ns = start_ns + round(excitation.duration * 1e9)
        decay_start_ns = move_end_ns + round(FREE_DECAY_DELAY_S * 1e9)
        decay_end_ns = decay_start_ns + round(options.duration * 1e9)
        with self._lock:
            self._record = _Record()
            self._window_start_ns = start_ns
            self._window_end_ns = decay_end_ns
        move.header.stamp = _stamp(start_ns)
        self._publish(move)
        # The arm's clock runs at about wall speed (paced sim or a real arm).
        wait = START_LEAD_S + excitation.duration + FREE_DECAY_DELAY_S + options.duration
        if not self._done.wait(wait + timeout):
            raise SimulatorUnavailable(
                f"the arm's joint states did not reach the end of the recording within "
                f"{wait + timeout:.3g} s"
            )
        with self._lock:
            record, self._window_start_ns = self._record, None
        back = plan(return_request(excitation.samples.positions[-1], here), config)
        message = conv.trajectory_to_msg(back.trajectory.joint_names, back.samples)
        message.header.stamp = _stamp(0)
        self._publish(message)

        def seconds(stamps: list[int]) -> np.ndarray:
            return (np.asarray(stamps, dtype=np.int64) - start_ns) * 1e-9

        recording = SensorRecording(
            payload_times=seconds(record.payload_times),
            payload_displacement=np.asarray(record.payload, dtype=float).reshape(-1, 2),
            imu_times=seconds(record.imu_times),
            imu_orientation_xyzw=np.asarray(record.imu_orientation, dtype=float).reshape(-1, 4),
            imu_linear_acceleration=np.asarray(record.imu_acceleration, dtype=float).reshape(-1, 3),
        )
        identification = identify_recording(
            recording,
            (decay_start_ns - start_ns) * 1e-9,
            (decay_end_ns - start_ns) * 1e-9,
            options.source,
            options.min_snr,
        )
        return IdentifyOutcome(identification, float(excitation.duration), tuple(here))
