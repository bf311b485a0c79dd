"""trial_reset: return_move: candidates measured the way a real arm would allow, without a
reset service: the planner drives the arm back to each candidate's start, lets it settle and
schedules the candidate at a stamped time, all in real time through the JTC topic."""

from __future__ import annotations

import time

import pytest

from arm_traj_planner.planner import ResultCode

pytestmark = pytest.mark.ros

PLANNER_OVERRIDES = [
    "trial_reset:=return_move",
    "optimizer_particles:=2",
    "optimizer_iterations:=1",
    "sim_settle_time:=0.3",
    "sim_timeout:=3.0",
]
SIM_OVERRIDES = ["physics_rate_hz:=240.0"]
START = [0.1, 0.1, 0.05, 0.0]
GOAL = [0.25, 0.2, 0.1, 0.5]


def test_sim_fitness_with_return_moves_measures_each_candidate_from_the_start(ros_system):
    _, client, log_dir = ros_system
    # Put the arm somewhere else: the first trial must begin with a move back to START.
    assert client.reset([0.3, 0.3, 0.1, 0.0]).success
    assert client.wait_for_positions([0.3, 0.3, 0.1, 0.0], 2e-3, timeout=5.0) is not None
    began = time.monotonic()
    response = client.plan(
        start=START, goal=GOAL, fitness="sim", max_duration=1.2, seed=3, timeout=120.0
    )
    elapsed = time.monotonic() - began
    assert response.error_code == ResultCode.SUCCESS, response.message
    # baseline + 2 candidates, each at least its own 1.2 s plus settling, in real time
    assert elapsed > 3 * 1.2
    model = client.plan(start=START, goal=GOAL, fitness="model", optimizer="none", max_duration=1.2)
    assert response.baseline_fitness != pytest.approx(model.fitness, rel=1e-6)  # measured
    assert 0.5 * model.fitness < response.baseline_fitness < 2.0 * model.fitness
    log = (log_dir / "sim_0.log").read_text()
    assert "trajectory rejected" not in log
