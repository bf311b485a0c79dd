"""The no-rclpy rule, enforced (issue 10): the core never loads rclpy or a message package.

The ROS layer is declared here, module by module (NODE_MODULES). Every other module of
arm_traj_planner/ and sim_bridge/ is core: imported together in a fresh interpreter, none may
load rclpy, a ``*_msgs`` / ``*_interfaces`` package or arm_traj_interfaces. So a new module
that imports rclpy fails this test until it is declared a node module below (and in
ARCHITECTURE.md's table): the layer is a decision, not an accident.
"""

from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PACKAGES = ("arm_traj_planner", "sim_bridge")

#: The ROS layer: nodes, conversions, clients, bring-up. Only these may import rclpy/messages.
NODE_MODULES = frozenset(
    {
        "arm_traj_planner.ros_conversions",
        "arm_traj_planner.planner_node",
        "arm_traj_planner.sim_evaluator",
        "arm_traj_planner.drained_subscriptions",
        "arm_traj_planner.client",
        "arm_traj_planner.call",
        "arm_traj_planner.ros_graph",
        "arm_traj_planner.bringup",
        "arm_traj_planner.demo",
        "sim_bridge.sim_node",
    }
)

# Run in a fresh interpreter: import each core module in turn and note what it newly loaded
# that is ROS (or the ROS module it failed to import). Prints one JSON object.
PROBE = r"""
import importlib, json, sys

def is_ros(name):
    top = name.partition(".")[0]
    return top in ("rclpy", "arm_traj_interfaces") or top.endswith(("_msgs", "_interfaces"))

report = {}
for module in json.loads(sys.argv[1]):
    before = set(sys.modules)
    try:
        importlib.import_module(module)
    except ImportError as error:
        if error.name and is_ros(error.name):
            report[module] = ["import " + error.name]
            continue
        raise
    loaded = sorted({n.partition(".")[0] for n in set(sys.modules) - before if is_ros(n)})
    if loaded:
        report[module] = loaded
print(json.dumps(report))
"""


def all_modules() -> set[str]:
    modules = set()
    for package in PACKAGES:
        for path in (ROOT / package).rglob("*.py"):
            parts = path.relative_to(ROOT).with_suffix("").parts
            if parts[-1] == "__main__":  # runs the CLI when imported; cli.py is its code
                continue
            if parts[-1] == "__init__":
                parts = parts[:-1]
            modules.add(".".join(parts))
    return modules


def core_modules() -> list[str]:
    return sorted(all_modules() - NODE_MODULES)


def test_the_declared_node_modules_exist() -> None:
    missing = NODE_MODULES - all_modules()
    assert not missing, f"NODE_MODULES names modules that do not exist: {sorted(missing)}"


def probe(modules: list[str]) -> dict[str, list[str]]:
    """{module: the ROS modules importing it loaded} for ``modules`` imported in order in a
    fresh interpreter (empty when none loads any)."""
    run = subprocess.run(
        [sys.executable, "-c", PROBE, json.dumps(modules)],
        capture_output=True,
        text=True,
        cwd=ROOT,
        timeout=120,
        check=False,
    )
    assert run.returncode == 0, run.stderr
    report: dict[str, list[str]] = json.loads(run.stdout.strip().splitlines()[-1])
    return report


def test_core_modules_load_no_ros_in_a_fresh_interpreter() -> None:
    modules = core_modules()
    assert "arm_traj_planner.planner" in modules and "sim_bridge.gantry_sim" in modules
    if not probe(modules):  # one interpreter for all: the usual, passing case
        return
    # Name every culprit: each module alone, in an interpreter of its own.
    report = {module: loaded for module in modules if (loaded := probe([module]).get(module))}
    assert not report, (
        "core modules that load ROS when imported (itself or through a module it imports): "
        f"{report}. Declare a real node module in NODE_MODULES (test_core_imports.py) and "
        "ARCHITECTURE.md, or move the ROS code out of the core."
    )


def test_architecture_table_agrees_with_the_declaration() -> None:
    """ARCHITECTURE.md's module table says, per module, whether it is ROS: keep it true."""
    rows = 0
    for line in (ROOT / "ARCHITECTURE.md").read_text(encoding="utf-8").splitlines():
        cells = [cell.strip() for cell in line.strip().strip("|").split("|")]
        if len(cells) < 3 or cells[-1] not in ("yes", "no"):
            continue
        for name in re.findall(r"`([\w/]+)\.py`", cells[0]):
            module = name.replace("/", ".")
            if "." not in module:
                module = f"arm_traj_planner.{module}"
            rows += 1
            assert (cells[-1] == "yes") == (module in NODE_MODULES), (
                f"ARCHITECTURE.md says {module} is{'' if cells[-1] == 'yes' else ' not'} ROS; "
                "NODE_MODULES in test_core_imports.py disagrees"
            )
    assert rows >= 10
