"""package.xml declares exactly the ROS packages the code imports (issue 10, packaging).

Every import in arm_traj_planner/, sim_bridge/ and launch/ (at any depth, so imports inside
functions count) is either the standard library, this package, a Python dependency under its
rosdep key (python3-*), or a ROS package that package.xml lists as <depend> or <exec_depend>;
and every such entry is imported somewhere. A new import (an action brings action_msgs) fails
here until package.xml says so.
"""

from __future__ import annotations

import ast
import sys
import xml.etree.ElementTree as ElementTree
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
SCANNED = ("arm_traj_planner", "sim_bridge", "launch")
OWN = {"arm_traj_planner", "sim_bridge"}
# Python modules that are not ROS packages: their rosdep keys.
ROSDEP_KEYS = {
    "numpy": "python3-numpy",
    "yaml": "python3-yaml",
    "pybullet": "python3-pybullet",
    "tqdm": "python3-tqdm",
    "matplotlib": "python3-matplotlib",
}


def imported_modules() -> dict[str, set[str]]:
    """Top-level module -> files importing it (absolute imports only)."""
    found: dict[str, set[str]] = {}
    for directory in SCANNED:
        for path in sorted((ROOT / directory).rglob("*.py")):
            for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
                if isinstance(node, ast.Import):
                    names = [alias.name for alias in node.names]
                elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                    names = [node.module]
                else:
                    continue
                for name in names:
                    found.setdefault(name.split(".")[0], set()).add(str(path.relative_to(ROOT)))
    return found


def declared_run_dependencies() -> set[str]:
    root = ElementTree.parse(ROOT / "package.xml").getroot()
    return {e.text.strip() for tag in ("depend", "exec_depend") for e in root.iter(tag) if e.text}


def required_dependencies() -> dict[str, set[str]]:
    """rosdep key -> files, for every import that is not the standard library or ours."""
    required: dict[str, set[str]] = {}
    for module, files in imported_modules().items():
        if module in sys.stdlib_module_names or module in OWN:
            continue
        required.setdefault(ROSDEP_KEYS.get(module, module), set()).update(files)
    return required


def test_every_imported_package_is_declared():
    declared = declared_run_dependencies()
    missing = {key: sorted(files) for key, files in required_dependencies().items()}
    missing = {key: files for key, files in missing.items() if key not in declared}
    assert not missing, f"imported but not in package.xml (<depend>/<exec_depend>): {missing}"


def test_every_declared_package_is_imported():
    unused = declared_run_dependencies() - set(required_dependencies())
    assert not unused, f"in package.xml but imported nowhere: {sorted(unused)}"


def test_the_scan_sees_imports_inside_functions_and_the_launch_file():
    modules = imported_modules()
    assert "launch/bringup.launch.py" in modules["launch_ros"]
    assert "arm_traj_planner/config.py" in modules["ament_index_python"]  # a local import
