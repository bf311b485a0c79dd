"""Issue 6: several clients at once on one planner node (bench/load.py, smaller).

4 clients, each with its own rclpy node, send 10 requests each at the same time: every request
is answered (none lost), every answer is SUCCESS, and every trajectory starts at its own
request's start and ends at its own request's goal (answers are not mixed up between clients
or requests). Timing is printed by the bench, never asserted here.
"""

from __future__ import annotations

import os

import pytest
from bench_loader import load_bench

pytestmark = pytest.mark.ros

CLIENTS = 4
REQUESTS = 10


@pytest.fixture(scope="module")
def planner_only(tmp_path_factory):
    """The planner node alone (fitness: model needs no simulated arm)."""
    assert os.environ.get("ROS_AUTOMATIC_DISCOVERY_RANGE") == "LOCALHOST"
    import rclpy

    from arm_traj_planner.bringup import launch

    log_dir = tmp_path_factory.mktemp("load_logs")
    bringup = launch(sims=0, log_dir=log_dir)
    if not rclpy.ok():
        rclpy.init()
    try:
        yield bringup, log_dir
    finally:
        bringup.stop()


def test_parallel_clients_get_their_own_answers_and_none_is_lost(planner_only):
    bringup, log_dir = planner_only
    load = load_bench("load")
    result = load.run_load(CLIENTS, REQUESTS, seed=11, timeout=60.0, ready_timeout=60.0)
    print(result.summary())
    assert not bringup.failed(), "\n".join(p.read_text() for p in log_dir.glob("*.log"))
    assert result.lost == []
    assert result.failures == []
    assert result.answered == CLIENTS * REQUESTS
