"""``fitness: sim, objective: residual_vibration`` through ROS (issue 9): the fitness is the
payload's residual (not the tie-break), and RTPPSO at the paper's 7 x 9 improves on its seed."""

from __future__ import annotations

import pytest

from arm_traj_planner.planner import ResultCode

pytestmark = pytest.mark.ros

PLANNER_OVERRIDES = ["optimizer_particles:=7", "optimizer_iterations:=9"]
SIM_OVERRIDES = ["physics_rate_hz:=240.0"]
START = [0.1, 0.1, 0.05, 0.0]
GOAL = [0.4, 0.3, 0.15, 1.5708]


def test_sim_residual_fitness_improves_on_its_seed(ros_system):
    _, client, _ = ros_system
    # The S-curve family, whatever config/planner.yaml ships as the default profile.
    baseline = client.plan(
        start=START,
        goal=GOAL,
        profile="scurve",
        fitness="sim",
        objective="residual_vibration",
        optimizer="none",
    )
    assert baseline.error_code == ResultCode.SUCCESS, baseline.message
    # The payload's residual of the baseline is about 3.2 um on the sim: the fitness is that
    # residual in metres, no longer 1e-4 of tie-break.
    assert 1e-6 < baseline.fitness < 1e-5
    optimised = client.plan(
        start=START,
        goal=GOAL,
        profile="scurve",
        fitness="sim",
        objective="residual_vibration",
        seed=1,
        timeout=300.0,
    )
    assert optimised.error_code == ResultCode.SUCCESS, optimised.message
    assert optimised.baseline_fitness == pytest.approx(baseline.fitness, rel=1e-3)
    assert optimised.fitness < 0.98 * optimised.baseline_fitness
    assert optimised.evaluations >= 63
