"""Who else is in this ROS domain: a second planner, or two arms on one arm's topics.

Two bring-ups on one machine with the same ROS_DOMAIN_ID give two ``plan_trajectory`` servers
(both answer, and both run trials on the same arms) and two publishers of every arm topic
(the trials see each other's samples: every sim plan fails with "IMU samples lost"). These
checks read the ROS graph (rclpy's graph API: node names, services by node, publishers by
topic) and say what they found in words a user can act on. The planner node runs them at
start-up and when a sim plan fails; the sim node at start-up.
"""

from __future__ import annotations

import contextlib
import os
from collections import Counter
from collections.abc import Sequence
from typing import Any

PLAN_SERVICE = "plan_trajectory"
ARM_TOPICS = ("joint_states", "imu/data", "payload/displacement")


def _full_name(namespace: str, name: str) -> str:
    return f"{namespace.rstrip('/')}/{name}"


def _relative(namespace: str, name: str) -> str:
    namespace = namespace.strip("/")
    return f"{namespace}/{name}" if namespace else name


def service_servers(node: Any, service: str) -> list[str]:
    """Fully qualified names of the nodes serving ``service`` (a resolved name); two nodes
    sharing one name (two bring-ups) appear twice."""
    servers: list[str] = []
    for (name, namespace), count in Counter(node.get_node_names_and_namespaces()).items():
        services: list[tuple[str, list[str]]] = []
        with contextlib.suppress(Exception):  # the node left between the two queries
            services = node.get_service_names_and_types_by_node(name, namespace)
        if any(found == service for found, _ in services):
            servers += [_full_name(namespace, name)] * count
    # The per-name query cannot tell two same-named servers from one: the count can.
    with contextlib.suppress(Exception):
        total = int(node.count_services(service))
        if total > len(servers) and servers:
            servers += [servers[-1]] * (total - len(servers))
    return servers


def topic_publishers(node: Any, topic: str) -> list[str]:
    """Fully qualified names of the nodes publishing ``topic`` (a resolved name)."""
    return [
        _full_name(info.node_namespace, info.node_name)
        for info in node.get_publishers_info_by_topic(topic)
    ]


def _domain(node: Any) -> str:
    with contextlib.suppress(Exception):
        return str(node.context.get_domain_id())
    return os.environ.get("ROS_DOMAIN_ID", "0")


def duplicate_planners(node: Any) -> list[str]:
    """A sentence if more than one node serves the planner's plan_trajectory, else []."""
    service = node.resolve_service_name(PLAN_SERVICE)
    servers = service_servers(node, service)
    if len(servers) <= 1:
        return []
    return [
        f"{len(servers)} servers of {service} in ROS_DOMAIN_ID {_domain(node)} "
        f"({', '.join(servers)}): another planner answers requests and runs trials on the "
        "same arms; stop it, or give each bring-up its own ROS_DOMAIN_ID"
    ]


def duplicate_arms(node: Any, namespaces: Sequence[str]) -> list[str]:
    """A sentence per arm namespace whose sensor topics have more than one publisher."""
    problems = []
    for namespace in namespaces:
        for topic in ARM_TOPICS:
            resolved = node.resolve_topic_name(_relative(namespace, topic))
            publishers = topic_publishers(node, resolved)
            if len(publishers) > 1:
                problems.append(
                    f"{resolved} has {len(publishers)} publishers ({', '.join(publishers)}): "
                    f"two arms share the namespace '{namespace or '/'}' in ROS_DOMAIN_ID "
                    f"{_domain(node)}; stop one, or give each bring-up its own ROS_DOMAIN_ID"
                )
                break  # one sentence per arm
    return problems


def conflicts(node: Any, arm_namespaces: Sequence[str], planner: bool = True) -> list[str]:
    """Everything found: a second planner (if ``planner``) and doubled arms. Never raises."""
    found: list[str] = []
    with contextlib.suppress(Exception):  # a diagnosis must not turn into a failure
        if planner:
            found += duplicate_planners(node)
        found += duplicate_arms(node, arm_namespaces)
    return found
