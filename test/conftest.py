"""Shared fixtures and the test markers (registered in setup.cfg, --strict-markers).

- ``ros``: the test needs ROS 2 - it starts node processes and talks to them through DDS, or
  loads rclpy or a message package in the test process. Such tests need the environment of
  scripts/env.sh (make test provides it through scripts/run.sh); outside it they are skipped
  with a reason, under make test they always run. A test without the marker that loads rclpy
  or a message package fails (the autouse fixture below), so ``-m "not ros"`` stays ROS-free.
- ``slow``: seconds to minutes (the 1e4-case fuzz, 1 kHz batches). ``make test-fast`` runs
  ``-m "not slow and not ros"``, the core tests, for the edit-run loop; ``make test`` runs all.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Iterator

import pytest

IN_ROS_ENV = bool(os.environ.get("ARM_TRAJ_PLANNER_ROOT"))


def is_ros_module(name: str) -> bool:
    """rclpy, a ROS message/interface package or this project's interfaces (by module name)."""
    top = name.partition(".")[0]
    return top in ("rclpy", "arm_traj_interfaces") or top.endswith(("_msgs", "_interfaces"))


def loaded_ros_modules() -> set[str]:
    return {name.partition(".")[0] for name in list(sys.modules) if is_ros_module(name)}


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    for item in items:
        if "ros_system" in getattr(item, "fixturenames", ()) and "ros" not in item.keywords:
            raise pytest.UsageError(f"{item.nodeid} uses ros_system: mark it pytest.mark.ros")
    if IN_ROS_ENV:
        return
    skip = pytest.mark.skip(reason="needs the ROS environment: run through `make test`")
    for item in items:
        if "ros" in item.keywords:
            item.add_marker(skip)


def pytest_collection_finish(session: pytest.Session) -> None:
    # Import ROS inside the tests that need it, never at a test module's top: collecting a
    # deselected ros module must not load rclpy, or the check below could not tell.
    if "not ros" in (session.config.option.markexpr or "") and loaded_ros_modules():
        raise pytest.UsageError(
            f"collecting the tests loaded {sorted(loaded_ros_modules())}: import ROS inside "
            "the tests marked ros, not at a module's top"
        )


@pytest.fixture(autouse=True)
def _core_tests_stay_off_ros(request: pytest.FixtureRequest) -> Iterator[None]:
    """A test not marked ``ros`` must not load rclpy or a message package (only checkable
    while none is loaded yet, as in ``make test-fast``, where no ros test runs first)."""
    before = loaded_ros_modules()
    yield
    if "ros" in request.node.keywords or before:
        return
    loaded = loaded_ros_modules()
    if loaded:
        pytest.fail(
            f"{request.node.nodeid} loaded {sorted(loaded)}: mark it pytest.mark.ros, or keep "
            "ROS out of the code it tests",
            pytrace=False,
        )


@pytest.fixture(scope="module")
def ros_system(
    tmp_path_factory: pytest.TempPathFactory, request: pytest.FixtureRequest
) -> Iterator:
    """The planner and one simulated arm as separate processes, plus a connected client.

    A module may override node parameters with module-level PLANNER_OVERRIDES /
    SIM_OVERRIDES lists of "name:=value", and the number of sims with SIMS (default 1)."""
    assert os.environ.get("ROS_AUTOMATIC_DISCOVERY_RANGE") == "LOCALHOST"
    import rclpy

    from arm_traj_planner.bringup import launch
    from arm_traj_planner.client import PlannerClient

    log_dir = tmp_path_factory.mktemp("ros_logs")
    sims = getattr(request.module, "SIMS", 1)
    bringup = launch(
        sims=sims,
        planner_overrides=getattr(request.module, "PLANNER_OVERRIDES", ()),
        sim_overrides=getattr(request.module, "SIM_OVERRIDES", ()),
        log_dir=log_dir,
    )
    if not rclpy.ok():
        rclpy.init()
    client = PlannerClient(f"test_client_{os.getpid()}")
    try:
        if not client.wait_ready(timeout=60.0, need_sim=sims > 0):
            logs = "\n".join(p.read_text() for p in log_dir.glob("*.log"))
            pytest.fail(f"nodes did not come up: {bringup.failed()}\n{logs}")
        yield bringup, client, log_dir
    finally:
        client.close()
        bringup.stop()
