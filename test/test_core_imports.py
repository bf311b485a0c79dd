"""The no-rclpy rule, enforced (issue 10): the core never loads rclpy or a message package.

The ROS layer is declared, module by module, in ARCHITECTURE.md's module table (the rows whose
"ROS?" column says yes): that table is the declaration, so it stays true. Every other module of
arm_traj_planner/ and sim_bridge/ is core: imported together in a fresh interpreter, none may
load rclpy, a ``*_msgs`` / ``*_interfaces`` package or arm_traj_interfaces. A new module that
imports rclpy fails this test until its row in ARCHITECTURE.md says "yes": the layer is a
decision, not an accident.
"""

from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PACKAGES = ("arm_traj_planner", "sim_bridge")
ARCHITECTURE = ROOT / "ARCHITECTURE.md"
# The node layer the project started with; the table must keep declaring at least these.
KNOWN_NODE_MODULES = {
    "arm_traj_planner.ros_conversions",
    "arm_traj_planner.planner_node",
    "arm_traj_planner.sim_evaluator",
    "arm_traj_planner.client",
    "arm_traj_planner.bringup",
    "arm_traj_planner.demo",
    "sim_bridge.sim_node",
}


def architecture_table() -> dict[str, bool]:
    """Module -> is it ROS, from ARCHITECTURE.md's rows `| `a.py`, `b.py` | ... | yes/no |`."""
    table: dict[str, bool] = {}
    for line in ARCHITECTURE.read_text(encoding="utf-8").splitlines():
        cells = [cell.strip() for cell in line.strip().strip("|").split("|")]
        if len(cells) < 3 or cells[-1] not in ("yes", "no"):
            continue
        for name in re.findall(r"`([\w/]+)\.py`", cells[0]):
            module = name.replace("/", ".")
            if "." not in module:
                module = f"arm_traj_planner.{module}"
            table[module] = cells[-1] == "yes"
    return table


#: The ROS layer: nodes, conversions, clients, bring-up. Only these may import rclpy/messages.
NODE_MODULES = frozenset(module for module, ros in architecture_table().items() if ros)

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
    assert KNOWN_NODE_MODULES <= NODE_MODULES, "ARCHITECTURE.md's table lost node modules"
    missing = set(architecture_table()) - all_modules()
    assert not missing, f"ARCHITECTURE.md's module table names missing modules: {sorted(missing)}"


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
        f"{report}. Declare a real node module in ARCHITECTURE.md's module table, with "
        "a row saying yes, or move the ROS code out of the core."
    )
