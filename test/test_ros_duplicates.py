"""Two planners or two arms in one ROS domain are named, at start-up and when a sim plan fails
(issue 10).

Two planners serve /plan_trajectory here, both measuring on the arm 'ghost', whose
joint_states two nodes of this process publish (and no arm answers the reset, so every sim
plan fails): whichever planner answers must name the other server and the doubled topic. Two
sim nodes in one namespace each say at start-up that another node publishes their topics.
"""

from __future__ import annotations

import os
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

from arm_traj_planner.planner import ResultCode

pytestmark = pytest.mark.ros

GHOST_OVERRIDES = ["sim_namespaces:=['ghost']", "sim_timeout:=1.0"]
START = [0.1, 0.1, 0.05, 0.0]
GOAL = [0.4, 0.3, 0.15, 1.5708]


def wait_for_log(path: Path, words: str, timeout: float = 30.0) -> str:
    deadline = time.monotonic() + timeout
    text = ""
    while time.monotonic() < deadline:
        text = path.read_text() if path.exists() else ""
        if words in text:
            return text
        time.sleep(0.2)
    pytest.fail(f"'{words}' not in {path.name} within {timeout} s:\n{text}")


@pytest.fixture(scope="module")
def doubled(tmp_path_factory: pytest.TempPathFactory) -> Iterator[tuple[Any, Path]]:
    import rclpy
    from sensor_msgs.msg import JointState

    from arm_traj_planner.bringup import Bringup, node_commands
    from arm_traj_planner.client import PlannerClient

    log_dir = tmp_path_factory.mktemp("duplicates")
    processes = Bringup()
    planner = dict(node_commands(sims=0, planner_overrides=GHOST_OVERRIDES))["planner"]
    _, sim = node_commands(sims=1)[1]
    if not rclpy.ok():
        rclpy.init()
    fakes = [rclpy.create_node(f"fake_arm_{side}") for side in ("a", "b")]
    for fake in fakes:
        fake.create_publisher(JointState, "ghost/joint_states", 10)
    client = PlannerClient(f"duplicates_client_{os.getpid()}")
    try:
        processes.start("planner_a", planner, log_dir=log_dir)
        processes.start("planner_b", planner, log_dir=log_dir)
        for twin in ("twin_a", "twin_b"):
            processes.start(twin, [*sim, "-r", "__ns:=/twin"], log_dir=log_dir)
        assert client.wait_ready(timeout=60.0, need_sim=False), processes.failed()
        yield client, log_dir
    finally:
        client.close()
        for fake in fakes:
            fake.destroy_node()
        processes.stop()


def test_each_planner_names_the_other_and_the_doubled_arm_at_start_up(doubled):
    _, log_dir = doubled
    for name in ("planner_a", "planner_b"):
        log = wait_for_log(log_dir / f"{name}.log", "2 servers of /plan_trajectory")
        assert "(/planner, /planner)" in log and "own ROS_DOMAIN_ID" in log
        wait_for_log(log_dir / f"{name}.log", "/ghost/joint_states has 2 publishers")


def test_two_arms_in_one_namespace_each_say_so_at_start_up(doubled):
    _, log_dir = doubled
    for name in ("twin_a", "twin_b"):
        log = wait_for_log(log_dir / f"{name}.log", "/twin/joint_states has 2 publishers")
        assert "(/twin/sim, /twin/sim)" in log


def test_a_failed_sim_plan_names_the_second_planner_and_the_doubled_arm(doubled):
    client, _ = doubled
    response = client.plan(timeout=60.0, start=START, goal=GOAL, fitness="sim", optimizer="none")
    assert response.error_code == ResultCode.SIMULATOR_UNAVAILABLE, response.message
    assert "'ghost'" in response.message  # the failure itself
    message = response.message
    assert "2 servers of /plan_trajectory" in message and "(/planner, /planner)" in message
    assert "/ghost/joint_states has 2 publishers" in message
    assert "/fake_arm_a" in message and "/fake_arm_b" in message
