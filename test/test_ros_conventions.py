"""ROS conventions through real processes (issue 10): YAML reaching namespaced arms, read-only
sim parameters, a client that calls at once, and scripts that exit cleanly.

One bring-up for the module: the planner and two arms (root and sim_1) started with copies
of config/planner.yaml and config/sim.yaml in which one value each is not the default.
"""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
import yaml

from arm_traj_planner.planner import ResultCode

pytestmark = pytest.mark.ros

ROOT = Path(__file__).resolve().parent.parent
START = [0.1, 0.1, 0.05, 0.0]
GOAL = [0.4, 0.3, 0.15, 1.5708]
PAYLOAD_FREQUENCY_HZ = 3.25  # the YAML's non-default value (default 4.0)
MAX_DURATION_S = 2.5  # the planner's (default 3.0)


def yaml_copy(source: Path, target: Path, name: str, value: Any) -> Path:
    """``source`` with ``name`` set to ``value`` in its (single) node block, keys unchanged."""
    document = yaml.safe_load(source.read_text())
    (block,) = document.values()
    assert name in block["ros__parameters"]
    block["ros__parameters"][name] = value
    target.write_text(yaml.safe_dump(document))
    return target


@pytest.fixture(scope="module")
def arms(tmp_path_factory: pytest.TempPathFactory) -> Iterator[tuple[Any, Any, Path]]:
    import rclpy

    from arm_traj_planner.bringup import launch
    from arm_traj_planner.client import PlannerClient
    from arm_traj_planner.config import default_config_dir

    directory = tmp_path_factory.mktemp("conventions")
    config = default_config_dir()
    sim_yaml = yaml_copy(
        config / "sim.yaml", directory / "sim.yaml", "payload_frequency_hz", PAYLOAD_FREQUENCY_HZ
    )
    planner_yaml = yaml_copy(
        config / "planner.yaml", directory / "planner.yaml", "max_duration", MAX_DURATION_S
    )
    log_dir = directory / "logs"
    bringup = launch(sims=2, planner_params=planner_yaml, sim_params=sim_yaml, log_dir=log_dir)
    if not rclpy.ok():
        rclpy.init()
    client = PlannerClient(f"conventions_client_{os.getpid()}")
    try:
        if not client.wait_ready(timeout=60.0):
            logs = "\n".join(p.read_text() for p in log_dir.glob("*.log"))
            pytest.fail(f"nodes did not come up: {bringup.failed()}\n{logs}")
        yield bringup, client, log_dir
    finally:
        client.close()
        bringup.stop()


def get_parameters(client: Any, node: str, names: list[str]) -> list[Any]:
    from rcl_interfaces.srv import GetParameters
    from rclpy.parameter import parameter_value_to_python

    service = client.node.create_client(GetParameters, f"{node}/get_parameters")
    try:
        response = client._call(service, GetParameters.Request(names=names), 20.0)
        return [parameter_value_to_python(value) for value in response.values]
    finally:
        client.node.destroy_client(service)


def set_double(client: Any, node: str, name: str, value: float) -> Any:
    from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
    from rcl_interfaces.srv import SetParameters

    service = client.node.create_client(SetParameters, f"{node}/set_parameters")
    parameter = Parameter(
        name=name, value=ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=value)
    )
    try:
        return client._call(service, SetParameters.Request(parameters=[parameter]), 20.0).results[0]
    finally:
        client.node.destroy_client(service)


def test_yaml_reaches_the_root_arm_and_the_namespaced_one(arms):
    _, client, _ = arms
    for node in ("/sim", "/sim_1/sim"):
        (frequency,) = get_parameters(client, node, ["payload_frequency_hz"])
        assert frequency == PAYLOAD_FREQUENCY_HZ, f"{node} did not read the YAML"
    max_duration, namespaces = get_parameters(
        client, "/planner", ["max_duration", "sim_namespaces"]
    )
    assert max_duration == MAX_DURATION_S
    assert namespaces == ["/", "sim_1"]  # the bring-up description: candidates on both arms


def test_sim_parameters_are_refused_at_runtime_not_silently_ignored(arms):
    _, client, _ = arms
    for node in ("/sim", "/sim_1/sim"):
        result = set_double(client, node, "payload_frequency_hz", 5.0)
        assert not result.successful and "read-only" in result.reason, result.reason
        assert get_parameters(client, node, ["payload_frequency_hz"]) == [PAYLOAD_FREQUENCY_HZ]
    (interpolate,) = get_parameters(client, "/sim", ["interpolate_from_desired_state"])
    assert interpolate is False  # JTC's default


def test_every_sim_parameter_is_read_only(arms):
    """Whatever parameter the sim node gains, it is read once: declared read_only (rclpy's own
    use_sim_time is applied at runtime by rclpy)."""
    from rcl_interfaces.srv import DescribeParameters, ListParameters

    _, client, _ = arms
    lister = client.node.create_client(ListParameters, "/sim/list_parameters")
    describer = client.node.create_client(DescribeParameters, "/sim/describe_parameters")
    try:
        names = list(client._call(lister, ListParameters.Request(), 20.0).result.names)
        assert "payload_frequency_hz" in names and "interpolate_from_desired_state" in names
        request = DescribeParameters.Request(names=names)
        descriptors = client._call(describer, request, 20.0).descriptors
        writable = [d.name for d in descriptors if not d.read_only and d.name != "use_sim_time"]
        assert not writable, f"sim parameters not read_only (set would do nothing): {writable}"
    finally:
        client.node.destroy_client(lister)
        client.node.destroy_client(describer)


def test_a_client_created_and_called_at_once_gets_its_answer(arms):
    from arm_traj_planner.client import PlannerClient

    for attempt in range(3):  # each a fresh client whose first act is the call
        with PlannerClient(f"fresh_client_{os.getpid()}_{attempt}") as fresh:
            response = fresh.plan(timeout=30.0, start=START, goal=GOAL, optimizer="none")
            assert response.error_code == ResultCode.SUCCESS, response.message
            assert response.duration == pytest.approx(MAX_DURATION_S)


SCRIPTS = {
    "creates a client and ends": """
        from arm_traj_planner.client import PlannerClient
        client = PlannerClient("exit_probe_plain")
    """,
    "its node busy when the script ends": """
        import time
        from arm_traj_planner.client import PlannerClient
        client = PlannerClient("exit_probe_busy")
        client.node.create_timer(0.001, lambda: None)
        time.sleep(0.3)
    """,
    "plans, then ends": """
        from arm_traj_planner.client import PlannerClient
        from arm_traj_planner.planner import ResultCode
        client = PlannerClient("exit_probe_plan")
        response = client.plan(timeout=30.0, start=[0.1, 0.1, 0.05, 0.0],
                               goal=[0.4, 0.3, 0.15, 1.5708], optimizer="none")
        assert response.error_code == ResultCode.SUCCESS, response.message
    """,
    "closes, then ends": """
        import rclpy
        from arm_traj_planner.client import PlannerClient
        with PlannerClient("exit_probe_closed") as client:
            pass
        rclpy.shutdown()
    """,
}


@pytest.mark.parametrize("case", list(SCRIPTS))
def test_a_client_script_that_just_ends_exits_0(arms, case):
    for _ in range(2):  # the abort this guards against was timing-dependent
        completed = subprocess.run(
            [sys.executable, "-c", textwrap.dedent(SCRIPTS[case])],
            capture_output=True,
            text=True,
            timeout=60,
            check=False,
            cwd=ROOT,
        )
        assert completed.returncode == 0, completed.stderr
        assert "terminate called" not in completed.stderr


def test_the_nodes_exit_0_on_ctrl_c(tmp_path):
    """SIGINT (Ctrl-C, and the bring-up's first signal) ends each node with 0, no abort."""
    import signal
    import time

    from arm_traj_planner.bringup import Bringup, node_commands

    processes = Bringup()
    ready = {"planner": "serving", "sim_0": "simulated arm at"}
    try:
        for name, command in node_commands(sims=1):
            processes.start(name, [*command, "-r", "__ns:=/exit_check"], log_dir=tmp_path)
        deadline = time.monotonic() + 60.0
        while not all(
            words in (tmp_path / f"{name}.log").read_text() for name, words in ready.items()
        ):
            assert time.monotonic() < deadline and not processes.failed(), processes.failed()
            time.sleep(0.2)
        time.sleep(2.5)  # past the start-up graph check: spinning, timers and all
        for _, process in processes.processes:
            process.send_signal(signal.SIGINT)
        for name, process in processes.processes:
            code = process.wait(timeout=30)
            log = (tmp_path / f"{name}.log").read_text()
            assert code == 0, f"{name} exited with {code}:\n{log}"
            assert "terminate called" not in log
    finally:
        processes.stop()
