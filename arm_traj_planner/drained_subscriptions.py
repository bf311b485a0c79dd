"""Subscriptions drained by a thread of their own: the one place that uses rclpy's private API.

rclpy's executors spend 130-300 us of Python per callback; a trial of ``fitness: sim``
delivers ~900 messages in ~50 ms, so its sensor topics are taken by one thread that waits on
an rcl wait set and takes every queued message per wake-up (~15 us each). rclpy has no public
wait set or take: this uses ``rclpy.impl.implementation_singleton.rclpy_implementation``
(``WaitSet``, ``add_subscription``, ``wait``) and the entities' ``handle`` (``take_message``),
the same calls ``rclpy.wait_for_message`` makes. Those are not a stable interface, so:

* this module is the only user (test/test_drained_subscriptions.py checks that no other
  module imports ``rclpy.impl`` or touches ``.handle``);
* it was checked on rclpy CHECKED_RCLPY_VERSION (Jazzy); that test fails on any other version,
  naming both, and a node warns once at run time, so a new rclpy gets looked at.
"""

from __future__ import annotations

import contextlib
import os
import threading
import xml.etree.ElementTree as ElementTree
from collections.abc import Callable, Sequence
from importlib import metadata
from pathlib import Path
from typing import Any

from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.node import Node
from rclpy.qos import QoSProfile

CHECKED_RCLPY_VERSION = "7.1.6"  # ROS 2 Jazzy's, from the ros-jazzy-rclpy wheel
DRAIN_WAKE_NS = 100_000_000  # the drain thread re-checks for close() at least this often
_warned = False


def rclpy_version() -> str | None:
    """The installed rclpy's version: the wheel's metadata, else share/rclpy/package.xml on
    AMENT_PREFIX_PATH (an apt install); None if neither is found."""
    for distribution in ("ros-jazzy-rclpy", "rclpy"):
        with contextlib.suppress(metadata.PackageNotFoundError):
            return metadata.version(distribution)
    for prefix in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep):
        manifest = Path(prefix) / "share" / "rclpy" / "package.xml"
        if prefix and manifest.is_file():
            version = ElementTree.parse(manifest).getroot().findtext("version")
            if version:
                return version.strip()
    return None


def _warn_if_unchecked(node: Node) -> None:
    global _warned
    version = rclpy_version()
    if _warned or version == CHECKED_RCLPY_VERSION:
        return
    _warned = True
    node.get_logger().warning(
        f"DrainedSubscriptions uses rclpy's private wait-set API, checked on rclpy "
        f"{CHECKED_RCLPY_VERSION}; this is rclpy {version or 'of unknown version'}: "
        "if sensor topics stay silent, run test/test_drained_subscriptions.py"
    )


class DrainedSubscriptions:
    """Subscriptions on a node of their own, served by one thread that drains them.

    The node is in no executor: the thread waits on the subscriptions (and a guard condition
    for close) with one rcl wait set, the pattern of rclpy.wait_for_message, and calls each
    handler for every queued message per wake-up. ~15 us per message where rclpy's executors
    spend 130-300 us of Python per callback. Handlers run in that thread and must be quick.

    ``parent`` gives the context and the namespace; ``topics`` is (type, name, qos, handler).
    On an rclpy other than CHECKED_RCLPY_VERSION it warns once through the parent's logger.
    """

    def __init__(
        self,
        parent: Node,
        name: str,
        topics: Sequence[tuple[Any, str, QoSProfile, Callable[[Any], None]]],
    ) -> None:
        self.node = Node(
            name,
            namespace=parent.get_namespace(),
            context=parent.context,
            use_global_arguments=False,  # the parent's -r/-p arguments are not for this node
            start_parameter_services=False,
        )
        _warn_if_unchecked(parent)
        noop: Callable[[Any], None] = lambda _message: None  # noqa: E731 (taken by the drain)
        self._subscriptions = [
            (self.node.create_subscription(message_type, topic, noop, qos), handler)
            for message_type, topic, qos, handler in topics
        ]
        self._wake = self.node.create_guard_condition(lambda: None)
        self._closing = False
        self._thread = threading.Thread(target=self._drain, name=f"drain-{name}", daemon=True)
        self._thread.start()

    def _drain(self) -> None:
        context = self.node.context
        subscriptions = self._subscriptions
        try:
            with contextlib.ExitStack() as held:
                for subscription, _ in subscriptions:
                    held.enter_context(subscription.handle)
                held.enter_context(self._wake.handle)
                held.enter_context(context.handle)  # type: ignore[arg-type]
                wait_set = _rclpy.WaitSet(len(subscriptions), 1, 0, 0, 0, 0, context.handle)
                while not self._closing and context.ok():
                    wait_set.clear_entities()
                    for subscription, _ in subscriptions:
                        wait_set.add_subscription(subscription.handle)
                    wait_set.add_guard_condition(self._wake.handle)
                    wait_set.wait(DRAIN_WAKE_NS)
                    for subscription, handle_message in subscriptions:
                        take = subscription.handle.take_message
                        message_type = subscription.msg_type
                        while (taken := take(message_type, False)) is not None:
                            handle_message(taken[0])
        except Exception:  # the context or the node went away while closing
            if not self._closing:
                raise

    def close(self) -> None:
        self._closing = True
        with contextlib.suppress(Exception):
            self._wake.trigger()
        self._thread.join(timeout=1.0)
        with contextlib.suppress(Exception):
            self.node.destroy_node()
