"""A small rclpy client of the planner and the simulated arm, for the demo, tests and benches.

It owns a node and a background executor thread, so calls block the caller only (never a
callback): ``plan(...)`` sends a PlanTrajectory request and waits for the response with a
timeout; ``wait_for_positions`` waits until /joint_states reach a target.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Sequence
from typing import Any

import rclpy
from arm_traj_interfaces.srv import PlanTrajectory, ResetArm
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import QoSProfile, QoSReliabilityPolicy
from sensor_msgs.msg import Imu, JointState

from .ros_conversions import positions_by_name

JOINT_NAMES = ("joint_x", "joint_y", "joint_z", "joint_q")


class PlannerClient:
    """Client of ``plan_trajectory`` (and the sim's ``reset``), with its own spin thread."""

    def __init__(self, name: str = "planner_client", namespace: str = "") -> None:
        if not rclpy.ok():
            rclpy.init()
        self.node = Node(name, namespace=namespace) if namespace else Node(name)
        self._client = self.node.create_client(PlanTrajectory, "plan_trajectory")
        self._reset = self.node.create_client(ResetArm, "reset")
        self._lock = threading.Lock()
        self._positions: list[float] | None = None
        self._imu: Imu | None = None
        self.joint_state_count = 0
        qos = QoSProfile(depth=100, reliability=QoSReliabilityPolicy.RELIABLE)
        self.node.create_subscription(JointState, "joint_states", self._on_state, qos)
        self.node.create_subscription(Imu, "imu/data", self._on_imu, qos)
        self._executor = SingleThreadedExecutor()
        self._executor.add_node(self.node)
        self._thread = threading.Thread(target=self._executor.spin, daemon=True)
        self._thread.start()

    def _on_state(self, message: JointState) -> None:
        positions = positions_by_name(message, JOINT_NAMES)
        with self._lock:
            if positions is not None:
                self._positions = positions
            self.joint_state_count += 1

    def _on_imu(self, message: Imu) -> None:
        with self._lock:
            self._imu = message

    @property
    def positions(self) -> list[float] | None:
        with self._lock:
            return None if self._positions is None else list(self._positions)

    @property
    def imu(self) -> Imu | None:
        with self._lock:
            return self._imu

    def wait_ready(self, timeout: float = 30.0, need_sim: bool = True) -> bool:
        """True once the service is up (and, with need_sim, joint states arrive)."""
        deadline = time.monotonic() + timeout
        if not self._client.wait_for_service(timeout_sec=timeout):
            return False
        while need_sim and self.positions is None:
            if time.monotonic() > deadline:
                return False
            time.sleep(0.05)
        return True

    def plan(self, timeout: float = 60.0, **fields: Any) -> Any:
        """Call plan_trajectory with the given request fields; returns the response.

        Raises TimeoutError if no response arrives within ``timeout`` s."""
        request = PlanTrajectory.Request()
        for key, value in fields.items():
            setattr(request, key, value)
        return self._call(self._client, request, timeout)

    def reset(self, positions: Sequence[float], timeout: float = 10.0) -> Any:
        request = ResetArm.Request()
        request.positions = [float(v) for v in positions]
        return self._call(self._reset, request, timeout)

    def _call(self, client: Any, request: Any, timeout: float) -> Any:
        done = threading.Event()
        future = client.call_async(request)
        future.add_done_callback(lambda _future: done.set())
        if not done.wait(timeout):
            client.remove_pending_request(future)
            raise TimeoutError(f"no response from {client.srv_name} within {timeout} s")
        return future.result()

    def wait_for_positions(
        self, target: Sequence[float], tolerance: float, timeout: float
    ) -> list[float] | None:
        """Wait until every joint is within ``tolerance`` of ``target``; returns the positions
        reached, or None on timeout."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            positions = self.positions
            if positions is not None and all(
                abs(p - t) <= tolerance for p, t in zip(positions, target, strict=True)
            ):
                return positions
            time.sleep(0.02)
        return None

    def close(self) -> None:
        self._executor.shutdown(timeout_sec=1.0)
        self.node.destroy_node()

    def __enter__(self) -> PlannerClient:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
