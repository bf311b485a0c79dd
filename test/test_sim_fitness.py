"""fitness 'sim' end to end: candidates run on simulated arms through ROS (issue 5).

The planner and one 240 Hz arm come from the ``ros_system`` fixture; tests that need arms with
other parameters start their own sim processes in namespaces of their own and measure on them
with a SimEvaluator in this process (the same class the planner node uses), through DDS.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Iterator
from dataclasses import replace

import numpy as np
import pytest

from arm_traj_planner.planner import ResultCode

pytestmark = pytest.mark.ros

PLANNER_OVERRIDES = [
    "optimizer_particles:=3",
    "optimizer_iterations:=3",
    "sim_timeout:=1.0",
]
SIM_OVERRIDES = ["physics_rate_hz:=240.0"]
START = [0.1, 0.1, 0.05, 0.0]
GOAL = [0.4, 0.3, 0.15, 1.5708]
SIM_TIMEOUT_S = 1.0
SIM_VARIANTS = {
    # namespace: sim parameter overrides
    "slosh_2hz": ["physics_rate_hz:=240.0", "payload_frequency_hz:=2.0"],
    "slosh_6hz": ["physics_rate_hz:=240.0", "payload_frequency_hz:=6.0"],
    "clocked_1khz": [
        "physics_rate_hz:=1000.0",
        "publish_clock:=true",
        "real_time_factor:=0.0",
    ],
}


def sim_command(namespace: str, overrides: list[str]) -> list[str]:
    from arm_traj_planner.bringup import node_commands

    _, command = node_commands(sims=1, sim_overrides=overrides)[1]
    return [*command, "-r", f"__ns:=/{namespace}"]


@pytest.fixture(scope="module")
def variant_sims(ros_system) -> Iterator[dict[str, object]]:
    """Sim processes with other parameters, and a SimEvaluator over them (this process)."""
    from arm_traj_planner.bringup import Bringup
    from arm_traj_planner.sim_evaluator import SimEvaluator

    _, client, log_dir = ros_system
    extra = Bringup()
    for namespace, overrides in SIM_VARIANTS.items():
        extra.start(namespace, sim_command(namespace, overrides), log_dir=log_dir)
    evaluators = {
        namespace: SimEvaluator(
            client.node,
            [namespace],
            ["joint_x", "joint_y", "joint_z", "joint_q"],
            timeout=5.0,
            settle_time=1.0,
            sample_rate_hz=100.0,
            filter_cutoff_hz=20.0,
        )
        for namespace in SIM_VARIANTS
    }
    try:
        deadline = time.monotonic() + 60.0
        while not all(e.channels[0].available() for e in evaluators.values()):
            assert time.monotonic() < deadline, f"variant sims did not come up: {extra.failed()}"
            time.sleep(0.1)
        yield evaluators
    finally:
        for evaluator in evaluators.values():
            evaluator.close()
        extra.stop()


def default_trajectory():
    """The default move's baseline candidate (3 s S-curve), as the planner decodes it."""
    from arm_traj_planner import config as cfg
    from arm_traj_planner.planner import PlanRequest, plan

    result = plan(PlanRequest(start=START, goal=GOAL, optimizer="none"), cfg.PlannerConfig())
    return result.trajectory


def test_sim_plan_completes_and_its_fitness_is_measured(ros_system):
    _, client, _ = ros_system
    sim = client.plan(start=START, goal=GOAL, fitness="sim", seed=3)
    assert sim.error_code == ResultCode.SUCCESS, sim.message
    assert sim.evaluations > 0 and len(sim.fitness_history) == 3
    model = client.plan(start=START, goal=GOAL, fitness="model", optimizer="none")
    baseline_sim = client.plan(start=START, goal=GOAL, fitness="sim", optimizer="none")
    assert baseline_sim.error_code == ResultCode.SUCCESS, baseline_sim.message
    # Same baseline trajectory, but its fitness comes from the arm's sensors, not the model.
    assert baseline_sim.fitness != pytest.approx(model.fitness, rel=1e-6)
    assert baseline_sim.fitness == pytest.approx(model.fitness, rel=0.3)


def test_measured_peaks_match_the_planned_ones(variant_sims):
    trajectory = default_trajectory()
    measured = variant_sims["slosh_2hz"]([trajectory])[0]
    planned = np.asarray(trajectory.peak_acceleration)
    # Honest sensors: close to the plan on X, Z and Q (servo tracking, payload reaction, 120 Hz
    # IMU). The IMU is on the tool, 5 cm off the Q axis: turning adds tangential and centripetal
    # acceleration, which shows on Y (the smallest move), so Y may only exceed the plan.
    assert measured.peak_acceleration[[0, 3]] == pytest.approx(planned[[0, 3]], rel=0.1)
    assert measured.peak_acceleration[2] == pytest.approx(planned[2], abs=0.05)
    assert planned[1] * 0.9 < measured.peak_acceleration[1] < planned[1] + 0.1
    # ... but measured, not copied from the model.
    assert np.max(np.abs(measured.peak_acceleration - planned)) > 1e-4
    assert measured.tracking_error is not None and measured.tracking_error < 2e-3


def test_payload_frequency_changes_the_fitness(variant_sims):
    from arm_traj_planner import config as cfg
    from arm_traj_planner.planner import PlanRequest, plan

    config = replace(cfg.PlannerConfig(), fitness="sim")
    request = PlanRequest(
        start=START, goal=GOAL, optimizer="none", fitness="sim", objective="residual_vibration"
    )
    slow = plan(request, config, evaluator=variant_sims["slosh_2hz"]).fitness
    fast = plan(request, config, evaluator=variant_sims["slosh_6hz"]).fitness
    assert slow > 0 and fast > 0
    assert slow != pytest.approx(fast, rel=0.05)


def test_1khz_arm_runs_trials_and_publishes_its_clock(variant_sims):
    import rclpy
    from rclpy.parameter import Parameter
    from rosgraph_msgs.msg import Clock

    evaluator = variant_sims["clocked_1khz"]
    measured = evaluator([default_trajectory()])[0]
    assert measured.tracking_error is not None and measured.tracking_error < 2e-3
    evaluator.restore(START)  # a trial leaves the arm frozen (and its clock stopped)
    # /clock advances, and a use_sim_time node's clock follows it (unpaced: faster than wall).
    stamps: list[float] = []
    node = rclpy.create_node(
        "clock_reader", parameter_overrides=[Parameter("use_sim_time", value=True)]
    )
    node.create_subscription(
        Clock, "/clock", lambda m: stamps.append(m.clock.sec + m.clock.nanosec * 1e-9), 10
    )
    began = time.monotonic()
    while len(stamps) < 50 and time.monotonic() - began < 10.0:
        rclpy.spin_once(node, timeout_sec=0.1)
    wall = time.monotonic() - began
    first = stamps[0]
    while time.monotonic() - began < wall + 0.5:
        rclpy.spin_once(node, timeout_sec=0.05)
    assert len(stamps) >= 50 and stamps[-1] > first
    assert stamps[-1] - first > 1.0 * (time.monotonic() - began - wall)
    assert node.get_clock().now().nanoseconds * 1e-9 == pytest.approx(stamps[-1], abs=1.0)
    node.destroy_node()


def test_imu_reads_plus_g_at_rest(ros_system):
    _, client, _ = ros_system
    assert client.reset(START).success
    assert client.wait_for_positions(START, 1e-4, timeout=5.0) is not None
    time.sleep(0.3)
    imu = client.imu
    assert imu is not None
    acceleration = imu.linear_acceleration
    assert [acceleration.x, acceleration.y, acceleration.z] == pytest.approx(
        [0.0, 0.0, 9.81], abs=0.05
    )


def test_execute_after_a_sim_plan_ends_at_the_goal(ros_system):
    _, client, _ = ros_system
    response = client.plan(start=START, goal=GOAL, fitness="sim", seed=4, execute=True)
    assert response.error_code == ResultCode.SUCCESS, response.message
    reached = client.wait_for_positions(GOAL, 1e-3, timeout=response.duration + 5.0)
    assert reached is not None, f"arm at {client.positions}"


def test_killed_sim_gives_simulator_unavailable_and_the_planner_recovers(ros_system):
    from arm_traj_planner.bringup import node_commands

    bringup, client, log_dir = ros_system
    sim = next(process for name, process in bringup.processes if name == "sim_0")
    # Early: a 3x3 plan's trials take ~0.3 s in all now (one reply each), so a later kill
    # could come after the plan; killed before the first trial is answered is still mid-plan.
    killer = threading.Timer(0.05, sim.kill)
    killer.start()
    began = time.monotonic()
    response = client.plan(start=START, goal=GOAL, fitness="sim", seed=5, timeout=30.0)
    elapsed = time.monotonic() - began
    killer.join()
    assert response.error_code == ResultCode.SIMULATOR_UNAVAILABLE, response.message
    # Within the timeout: one reset (sim_timeout) or one trial (timeout + move + settle).
    assert elapsed < SIM_TIMEOUT_S + 3.0 + 1.0 + 2.0
    assert (
        client.plan(start=START, goal=GOAL, optimizer="none").error_code == ResultCode.SUCCESS
    )  # still serving
    _, command = node_commands(sims=1, sim_overrides=SIM_OVERRIDES)[1]
    bringup.start("sim_0_again", command, log_dir=log_dir)
    deadline = time.monotonic() + 60.0
    while True:
        again = client.plan(start=START, goal=GOAL, fitness="sim", optimizer="none")
        if again.error_code == ResultCode.SUCCESS or time.monotonic() > deadline:
            break
        time.sleep(0.5)
    assert again.error_code == ResultCode.SUCCESS, again.message
