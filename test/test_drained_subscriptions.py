"""rclpy's private API stays in arm_traj_planner/drained_subscriptions.py, on the rclpy it was
checked on (issue 10).

DrainedSubscriptions waits on an rcl wait set and takes messages through the entities'
handles, which rclpy does not promise to keep. If this fails after an rclpy upgrade: re-read
rclpy's wait_for_message (it uses the same calls), run the drain test below and the sim
tests (test_sim_fitness.py), then update CHECKED_RCLPY_VERSION.
"""

from __future__ import annotations

import re
import threading
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
PRIVATE = re.compile(r"rclpy\.impl|\b_rclpy\b|\.handle\b")


def test_no_other_module_uses_rclpy_private_api():
    offenders = [
        f"{path.relative_to(ROOT)}:{number}: {line.strip()}"
        for folder in ("arm_traj_planner", "sim_bridge", "bench", "launch")
        for path in sorted((ROOT / folder).rglob("*.py"))
        if path.name != "drained_subscriptions.py"
        for number, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1)
        if PRIVATE.search(line)
    ]
    assert not offenders, "rclpy's private API outside drained_subscriptions.py:\n" + "\n".join(
        offenders
    )


@pytest.mark.ros
def test_rclpy_is_the_version_the_private_api_was_checked_on():
    pytest.importorskip("rclpy", reason="needs the ROS environment")
    from arm_traj_planner.drained_subscriptions import CHECKED_RCLPY_VERSION, rclpy_version

    installed = rclpy_version()
    assert installed == CHECKED_RCLPY_VERSION, (
        f"DrainedSubscriptions uses rclpy's private wait-set API (rclpy.impl ... WaitSet, "
        f".handle.take_message), checked on rclpy {CHECKED_RCLPY_VERSION}; this is rclpy "
        f"{installed}. Re-check it (see this file's docstring), then update "
        "CHECKED_RCLPY_VERSION in arm_traj_planner/drained_subscriptions.py."
    )


@pytest.mark.ros
def test_every_message_is_drained_in_order_and_close_ends_the_thread():
    import rclpy
    from rclpy.qos import QoSProfile, QoSReliabilityPolicy
    from std_msgs.msg import Header

    from arm_traj_planner.drained_subscriptions import DrainedSubscriptions

    context = rclpy.Context()
    rclpy.init(context=context)
    try:
        node = rclpy.create_node("drain_probe", context=context)
        qos = QoSProfile(depth=1000, reliability=QoSReliabilityPolicy.RELIABLE)
        received: list[int] = []
        done = threading.Event()

        def on_message(message: Header) -> None:
            received.append(int(message.frame_id))
            if len(received) == 500:
                done.set()

        drain = DrainedSubscriptions(
            node, "drain_probe_sub", [(Header, "drain_probe", qos, on_message)]
        )
        publisher = node.create_publisher(Header, "drain_probe", qos)
        deadline = time.monotonic() + 10.0
        while publisher.get_subscription_count() == 0 and time.monotonic() < deadline:
            time.sleep(0.01)
        for index in range(500):
            publisher.publish(Header(frame_id=str(index)))
        assert done.wait(20.0), f"{len(received)} of 500 messages drained"
        assert received == list(range(500))
        drain.close()
        assert not drain._thread.is_alive()
        node.destroy_node()
    finally:
        rclpy.shutdown(context=context)
