"""The one description of the nodes a bring-up starts, for bringup.py and the launch file.

``python -m arm_traj_planner.bringup`` (the route tested here) and
``ros2 launch arm_traj_planner bringup.launch.py`` (a real ROS install) both build their
processes from :func:`bringup_nodes`, so they cannot drift apart: same node names, namespaces,
parameter files and parameter overrides (the planner's ``sim_namespaces`` with several arms).

No rclpy and no launch here: the description is plain data, tested without ROS
(test/test_bringup_nodes.py).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from .config import default_config_dir

PACKAGE = "arm_traj_planner"


@dataclass(frozen=True)
class NodeSpec:
    """One node process.

    label: the process's name in the bring-up (log file name); executable: the console
    script (``ros2 run`` / launch); module: the same entry point for ``python -m``;
    name, namespace: the node's ('' = root); params_file: its YAML;
    overrides: ``name:=value`` assignments applied after the file (value in YAML, as ``-p``).
    """

    label: str
    executable: str
    module: str
    name: str
    namespace: str
    params_file: str
    overrides: tuple[str, ...] = ()

    def override_values(self) -> dict[str, Any]:
        """The overrides as a {name: value} dict (values parsed as YAML, as rcl parses -p)."""
        return dict(parse_override(assignment) for assignment in self.overrides)


def parse_override(assignment: str) -> tuple[str, Any]:
    """'name:=value' -> (name, value parsed as YAML). Raises ValueError without ':='."""
    name, separator, text = assignment.partition(":=")
    if not separator or not name:
        raise ValueError(f"a parameter override is NAME:=VALUE, got {assignment!r}")
    return name, yaml.safe_load(text)


def sim_namespace(index: int) -> str:
    """The namespace of arm ``index``: the root for the first ('' ), sim_<index> after it."""
    return f"sim_{index}" if index else ""


def bringup_nodes(
    sims: int = 1,
    planner_params: str | Path | None = None,
    sim_params: str | Path | None = None,
    planner_overrides: Sequence[str] = (),
    sim_overrides: Sequence[str] = (),
    config_dir: str | Path | None = None,
) -> list[NodeSpec]:
    """The planner, then ``sims`` simulated arms (the first in the root namespace).

    With more than one arm the planner measures candidates on all of them
    (``sim_namespaces``), unless an override sets sim_namespaces itself."""
    if sims < 0:
        raise ValueError(f"sims must be >= 0, got {sims}")
    directory = Path(config_dir) if config_dir is not None else default_config_dir()
    planner_file = str(planner_params or directory / "planner.yaml")
    sim_file = str(sim_params or directory / "sim.yaml")
    planner_overrides = tuple(planner_overrides)
    for assignment in (*planner_overrides, *sim_overrides):
        parse_override(assignment)  # a malformed one fails here, for both routes alike
    if sims > 1 and not any(o.startswith("sim_namespaces:=") for o in planner_overrides):
        names = ", ".join(f"'{sim_namespace(i) or '/'}'" for i in range(sims))
        planner_overrides = (*planner_overrides, f"sim_namespaces:=[{names}]")
    nodes = [
        NodeSpec(
            label="planner",
            executable="planner_node",
            module="arm_traj_planner.planner_node",
            name="planner",
            namespace="",
            params_file=planner_file,
            overrides=planner_overrides,
        )
    ]
    for index in range(sims):
        nodes.append(
            NodeSpec(
                label=f"sim_{index}",
                executable="sim_node",
                module="sim_bridge.sim_node",
                name="sim",
                namespace=sim_namespace(index),
                params_file=sim_file,
                overrides=tuple(sim_overrides),
            )
        )
    return nodes


def ros_arguments(spec: NodeSpec) -> list[str]:
    """The ``--ros-args`` part of a node's command line for ``spec``."""
    arguments = ["--ros-args", "--params-file", spec.params_file]
    if spec.namespace:
        arguments += ["-r", f"__ns:=/{spec.namespace}"]
    for assignment in spec.overrides:
        arguments += ["-p", assignment]
    return arguments
