"""Shared fixtures. ROS tests start real node processes and talk to them through DDS.

They need the environment of scripts/env.sh (make test provides it through scripts/run.sh).
Outside it they are skipped with a reason; under make test they always run.
"""

from __future__ import annotations

import os
from collections.abc import Iterator

import pytest

IN_ROS_ENV = bool(os.environ.get("ARM_TRAJ_PLANNER_ROOT"))


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    if IN_ROS_ENV:
        return
    skip = pytest.mark.skip(reason="needs the ROS environment: run through `make test`")
    for item in items:
        if "ros" in item.keywords:
            item.add_marker(skip)


def pytest_configure(config: pytest.Config) -> None:
    config.addinivalue_line("markers", "ros: starts ROS 2 node processes (needs scripts/env.sh)")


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
