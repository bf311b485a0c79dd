"""A small rclpy client of the planner and the simulated arm, for the demo, tests and benches.

It owns a node and a background executor thread, so calls block the caller only (never a
callback): ``plan(...)`` sends a PlanTrajectory request and waits for the response with a
timeout; ``wait_for_positions`` waits until /joint_states reach a target.

Every call first waits for its service to be discovered, within the call's timeout: a request
sent before that is dropped by DDS and the call would wait out its whole timeout
(:func:`call_service`, also used by the benches). A script that simply ends exits cleanly:
an atexit hook closes every client still open (stops its executor and joins its spin thread
before the interpreter tears rclpy down, which otherwise aborts with "terminate called
without an active exception") and shuts down the context if a client initialised it.
"""

from __future__ import annotations

import atexit
import contextlib
import threading
import time
import weakref
from collections.abc import Sequence
from typing import Any

import rclpy
from arm_traj_interfaces.srv import IdentifyPayload, PlanTrajectory, ResetArm
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import QoSProfile, QoSReliabilityPolicy
from sensor_msgs.msg import Imu, JointState

from .ros_conversions import positions_by_name

JOINT_NAMES = ("joint_x", "joint_y", "joint_z", "joint_q")
DISCOVERY_POLL_S = 0.01  # rclpy's wait_for_service polls every 0.25 s; a call needs less

_open_clients: weakref.WeakSet[PlannerClient] = weakref.WeakSet()
_context_initialised_here = False


def wait_for_server(client: Any, timeout: float) -> bool:
    """True once ``client``'s service has been discovered (False after ``timeout`` s)."""
    deadline = time.monotonic() + timeout
    while not client.service_is_ready():
        if time.monotonic() >= deadline or not client.context.ok():
            return client.service_is_ready()
        time.sleep(DISCOVERY_POLL_S)
    return True


def call_service(client: Any, request: Any, timeout: float) -> Any:
    """Call a service and wait for its response, ``timeout`` s in all (discovery included).

    The caller's node must be spun by another thread. Raises TimeoutError, saying whether
    the service was never found (nothing was sent) or did not answer."""
    deadline = time.monotonic() + timeout
    if not wait_for_server(client, timeout):
        raise TimeoutError(
            f"service {client.srv_name} not available within {timeout} s (nothing was sent)"
        )
    done = threading.Event()
    future = client.call_async(request)
    future.add_done_callback(lambda _future: done.set())
    if not done.wait(max(0.0, deadline - time.monotonic())):
        client.remove_pending_request(future)
        raise TimeoutError(f"no response from {client.srv_name} within {timeout} s")
    return future.result()


@atexit.register
def _close_open_clients() -> None:
    """At interpreter exit: close what the script left open, then the context we created."""
    for client in list(_open_clients):
        client.close()
    if _context_initialised_here:
        with contextlib.suppress(Exception):
            rclpy.try_shutdown()


class PlannerClient:
    """Client of ``plan_trajectory`` (and the sim's ``reset``), with its own spin thread."""

    def __init__(self, name: str = "planner_client", namespace: str = "") -> None:
        global _context_initialised_here
        if not rclpy.ok():
            rclpy.init()
            _context_initialised_here = True
        self._closed = False
        self.node = Node(name, namespace=namespace) if namespace else Node(name)
        self._client = self.node.create_client(PlanTrajectory, "plan_trajectory")
        self._reset = self.node.create_client(ResetArm, "reset")
        self._identify = self.node.create_client(IdentifyPayload, "identify_payload")
        self._lock = threading.Lock()
        self._positions: list[float] | None = None
        self._imu: Imu | None = None
        self.joint_state_count = 0
        qos = QoSProfile(depth=100, reliability=QoSReliabilityPolicy.RELIABLE)
        self.node.create_subscription(JointState, "joint_states", self._on_state, qos)
        self.node.create_subscription(Imu, "imu/data", self._on_imu, qos)
        self._executor = SingleThreadedExecutor()
        self._executor.add_node(self.node)
        # Daemon, so a script that forgets close() cannot hang at exit; the atexit hook
        # stops and joins it before rclpy's teardown.
        self._thread = threading.Thread(target=self._spin, name=f"spin-{name}", daemon=True)
        self._thread.start()
        _open_clients.add(self)

    def _spin(self) -> None:
        with contextlib.suppress(Exception):  # a context shut down under it ends the spin
            self._executor.spin()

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
        if not wait_for_server(self._client, timeout):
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

    def identify(self, timeout: float = 60.0, **fields: Any) -> Any:
        """Call identify_payload with the given request fields (IdentifyPayload.srv); returns
        the response. Raises TimeoutError if none arrives within ``timeout`` s."""
        request = IdentifyPayload.Request()
        for key, value in fields.items():
            setattr(request, key, value)
        return self._call(self._identify, request, timeout)

    def reset(self, positions: Sequence[float], timeout: float = 10.0) -> Any:
        request = ResetArm.Request()
        request.positions = [float(v) for v in positions]
        return self._call(self._reset, request, timeout)

    def _call(self, client: Any, request: Any, timeout: float) -> Any:
        return call_service(client, request, timeout)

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
        """Stop the spin thread and destroy the node; safe to call more than once."""
        if self._closed:
            return
        self._closed = True
        _open_clients.discard(self)
        with contextlib.suppress(Exception):
            self._executor.shutdown(timeout_sec=1.0)
        self._thread.join(timeout=2.0)
        with contextlib.suppress(Exception):
            self.node.destroy_node()

    def __enter__(self) -> PlannerClient:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
