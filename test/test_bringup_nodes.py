"""bringup.py and launch/bringup.launch.py start the same nodes (issue 10, launch parity).

launch and launch_ros are not installable here, so the launch file is loaded with stand-ins
for them in sys.modules that record every Node(...) call; its nodes are then compared with
bringup's command lines, node by node: entry point, name, namespace, parameter file, overrides.
"""

from __future__ import annotations

import ast
import importlib.util
import sys
import types
from pathlib import Path
from typing import Any

import pytest

from arm_traj_planner.bringup import node_commands
from arm_traj_planner.bringup_nodes import bringup_nodes, parse_override
from arm_traj_planner.config import build_config, default_config_dir

ROOT = Path(__file__).resolve().parent.parent


def console_scripts() -> dict[str, str]:
    """executable -> module, from setup.py's entry points (what `ros2 run` / launch runs)."""
    tree = ast.parse((ROOT / "setup.py").read_text())
    scripts: dict[str, str] = {}
    for node in ast.walk(tree):
        if isinstance(node, ast.Constant) and isinstance(node.value, str) and "=" in node.value:
            name, _, target = node.value.partition("=")
            if ":" in target:
                scripts[name.strip()] = target.strip().split(":")[0]
    return scripts


def launch_nodes(monkeypatch: pytest.MonkeyPatch, arguments: dict[str, str]) -> list[dict]:
    """Load launch/bringup.launch.py with stand-in launch modules; the Node(...) kwargs."""
    captured: list[dict[str, Any]] = []

    class LaunchConfiguration:
        def __init__(self, name: str) -> None:
            self.name = name

        def perform(self, context: dict[str, str]) -> str:
            return context[self.name]

    class DeclareLaunchArgument:
        def __init__(self, name: str, default_value: str = "", description: str = "") -> None:
            self.name, self.default_value = name, default_value

    class OpaqueFunction:
        def __init__(self, function: Any) -> None:
            self.function = function

    def node(**kwargs: Any) -> dict[str, Any]:
        captured.append(kwargs)
        return kwargs

    share = str(default_config_dir().parent)  # the directory bringup takes its YAML from
    modules = {
        "launch": types.ModuleType("launch"),
        "launch.actions": types.ModuleType("launch.actions"),
        "launch.substitutions": types.ModuleType("launch.substitutions"),
        "launch_ros": types.ModuleType("launch_ros"),
        "launch_ros.actions": types.ModuleType("launch_ros.actions"),
        "ament_index_python": types.ModuleType("ament_index_python"),
        "ament_index_python.packages": types.ModuleType("ament_index_python.packages"),
    }
    modules["launch"].LaunchDescription = list  # type: ignore[attr-defined]
    modules["launch.actions"].DeclareLaunchArgument = DeclareLaunchArgument  # type: ignore[attr-defined]
    modules["launch.actions"].OpaqueFunction = OpaqueFunction  # type: ignore[attr-defined]
    modules["launch.substitutions"].LaunchConfiguration = LaunchConfiguration  # type: ignore[attr-defined]
    modules["launch_ros.actions"].Node = node  # type: ignore[attr-defined]
    modules["ament_index_python.packages"].get_package_share_directory = (  # type: ignore[attr-defined]
        lambda package: share if package == "arm_traj_planner" else pytest.fail(package)
    )
    for name, module in modules.items():
        monkeypatch.setitem(sys.modules, name, module)
    spec = importlib.util.spec_from_file_location(
        "bringup_launch", ROOT / "launch/bringup.launch.py"
    )
    assert spec is not None and spec.loader is not None
    launch_file = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(launch_file)
    description = launch_file.generate_launch_description()
    context = {a.name: a.default_value for a in description if isinstance(a, DeclareLaunchArgument)}
    context.update(arguments)
    for action in description:
        if isinstance(action, OpaqueFunction):
            action.function(context)
    return captured


def from_launch(kwargs: dict[str, Any]) -> tuple:
    assert kwargs["package"] == "arm_traj_planner"
    parameters = kwargs["parameters"]
    assert all(isinstance(p, str) for p in parameters[:1]) and len(parameters) <= 2
    overrides = parameters[1] if len(parameters) == 2 else {}
    namespace = kwargs.get("namespace", "").strip("/")
    return console_scripts()[kwargs["executable"]], namespace, parameters[0], overrides


def from_command(argv: list[str]) -> tuple:
    assert argv[0] == sys.executable and argv[1] == "-m"
    module, rest = argv[2], argv[3:]
    assert rest[:2] == ["--ros-args", "--params-file"]
    params_file, namespace, overrides = rest[2], "", {}
    options = rest[3:]
    for flag, value in zip(options[::2], options[1::2], strict=True):
        if flag == "-r" and value.startswith("__ns:="):
            namespace = value.removeprefix("__ns:=").strip("/")
        elif flag == "-p":
            name, parsed = parse_override(value)
            overrides[name] = parsed
        else:
            pytest.fail(f"unexpected argument {flag} {value}")
    return module, namespace, params_file, overrides


@pytest.mark.parametrize("sims", [0, 1, 3])
def test_launch_file_starts_the_nodes_bringup_starts(monkeypatch, sims):
    launched = launch_nodes(monkeypatch, {"sims": str(sims)})
    commands = node_commands(sims=sims)
    assert [from_launch(k) for k in launched] == [from_command(c) for _, c in commands]
    assert [k["name"] for k in launched] == ["planner"] + ["sim"] * sims


def test_launch_file_passes_the_yaml_files_it_is_given(monkeypatch, tmp_path):
    planner, sim = tmp_path / "p.yaml", tmp_path / "s.yaml"
    launched = launch_nodes(
        monkeypatch, {"sims": "2", "planner_params": str(planner), "sim_params": str(sim)}
    )
    commands = node_commands(sims=2, planner_params=planner, sim_params=sim)
    assert [from_launch(k) for k in launched] == [from_command(c) for _, c in commands]
    assert [k["parameters"][0] for k in launched] == [str(planner), str(sim), str(sim)]


def test_several_arms_are_all_measured_and_namespaced():
    planner, *sims = bringup_nodes(sims=3)
    assert [s.namespace for s in sims] == ["", "sim_1", "sim_2"]
    namespaces = planner.override_values()["sim_namespaces"]
    assert namespaces == ["/", "sim_1", "sim_2"]
    assert build_config({"sim_namespaces": tuple(namespaces)}).sim_namespaces == tuple(namespaces)
    # One arm: the YAML's sim_namespaces stands; an explicit override is never replaced.
    assert bringup_nodes(sims=1)[0].overrides == ()
    mine = bringup_nodes(sims=3, planner_overrides=["sim_namespaces:=['sim_2']"])[0]
    assert mine.override_values() == {"sim_namespaces": ["sim_2"]}


def test_overrides_are_typed_like_ros_args_and_malformed_ones_refused():
    spec = bringup_nodes(sims=1, sim_overrides=["physics_rate_hz:=240.0", "publish_clock:=true"])[1]
    assert spec.override_values() == {"physics_rate_hz": 240.0, "publish_clock": True}
    with pytest.raises(ValueError, match="NAME:=VALUE"):
        bringup_nodes(sims=1, sim_overrides=["physics_rate_hz=240"])
    with pytest.raises(ValueError, match="sims"):
        bringup_nodes(sims=-1)


def test_bringup_refuses_a_malformed_override_before_starting_anything(capsys):
    from arm_traj_planner.bringup import main

    with pytest.raises(SystemExit) as exit_info:
        main(["--sims", "0", "--planner-param", "max_duration=2.0"])
    assert exit_info.value.code == 2 and "NAME:=VALUE" in capsys.readouterr().err
