"""The core entry point plan(): request validation, synchronisation, limits, sampling, CLI.

No rclpy here: these run in milliseconds.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from arm_traj_planner.config import paper_config
from arm_traj_planner.planner import (
    Infeasible,
    InvalidRequest,
    OutOfLimits,
    PlanRequest,
    ResultCode,
    plan,
)
from arm_traj_planner.profiles import least_peak_acceleration_with_jerk_limit

ROOT = Path(__file__).resolve().parent.parent
START = (0.1, 0.1, 0.05, 0.0)
GOAL = (0.4, 0.3, 0.15, 1.5708)
CONFIG = paper_config()  # issue 3's settings: scurve, least normalised peak |a|
V_MAX = np.array(CONFIG.max_velocity)
A_MAX = np.array(CONFIG.max_acceleration)
J_MAX = np.array(CONFIG.max_jerk)


def dense_check(result, jerk_limited: bool) -> None:
    """Sample the trajectory at 1 kHz (plus its end) and check everything a controller needs."""
    trajectory = result.trajectory
    t = np.append(np.arange(0.0, trajectory.duration, 1e-3), trajectory.duration)
    positions, velocities, accelerations = trajectory.at_time(t)
    assert np.all(np.abs(velocities) <= V_MAX * (1 + 1e-9))
    assert np.all(np.abs(accelerations) <= A_MAX * (1 + 1e-9))
    if jerk_limited:
        jerk = trajectory.jerk_at(t)
        assert np.all(np.abs(jerk) <= J_MAX * (1 + 1e-9))
        # Continuity of acceleration: no jump bigger than the jerk limit allows in one step.
        steps = np.abs(np.diff(accelerations, axis=0))
        assert np.all(steps <= J_MAX * np.diff(t)[:, None] * (1 + 1e-6) + 1e-12)
    assert np.all(positions >= np.array(CONFIG.position_min) - 1e-9)
    assert np.all(positions <= np.array(CONFIG.position_max) + 1e-9)


@pytest.mark.parametrize("profile", ["scurve", "trapezoid", "cycloidal"])
@pytest.mark.parametrize("optimizer", ["none", "analytic", "rtppso"])
def test_default_move_is_synchronised_exact_and_within_limits(profile, optimizer):
    result = plan(
        PlanRequest(start=START, goal=GOAL, profile=profile, optimizer=optimizer, seed=3),
        CONFIG,
    )
    assert result.duration == pytest.approx(3.0, abs=1e-12)
    samples = result.samples
    assert samples.time[0] == 0.0 and samples.time[-1] == result.duration
    assert np.all(np.diff(samples.time) > 0)
    np.testing.assert_array_equal(samples.positions[0], START)
    np.testing.assert_allclose(samples.positions[-1], GOAL, rtol=0, atol=1e-12)
    for row in (0, -1):
        np.testing.assert_array_equal(samples.velocities[row], 0.0)
        np.testing.assert_array_equal(samples.accelerations[row], 0.0)
    # Every axis ends together: each profile's own duration is the move's.
    assert all(p.duration == pytest.approx(3.0) for p in result.trajectory.profiles)
    dense_check(result, jerk_limited=profile != "trapezoid")
    assert result.fitness <= result.baseline_fitness + 1e-12


def test_sample_rate_is_configurable_and_the_end_point_exact():
    config = paper_config({"sample_rate_hz": 7.0})
    result = plan(PlanRequest(start=START, goal=GOAL, optimizer="none"), config)
    # 3 s at 7 Hz: 0, 1/7, ..., 20/7 (21 samples) and the exact end, 3 s.
    assert len(result.samples.time) == 22
    assert result.samples.time[-1] == 3.0


def test_analytic_scurve_reaches_the_jerk_limited_bound_on_every_axis():
    result = plan(PlanRequest(start=START, goal=GOAL, optimizer="analytic"), CONFIG)
    for axis in range(4):
        distance = abs(GOAL[axis] - START[axis])
        bound = least_peak_acceleration_with_jerk_limit(distance, 3.0, J_MAX[axis])
        assert result.peak_acceleration[axis] == pytest.approx(bound, rel=1e-9)


def test_baseline_is_the_one_third_rule_and_optimiser_beats_it():
    none = plan(PlanRequest(start=START, goal=GOAL, optimizer="none"), CONFIG)
    # One-third rule: peak v = D / (T - Ta) with Ta = T/3, i.e. 1.5 D / T.
    np.testing.assert_allclose(
        none.peak_velocity, 1.5 * np.abs(np.subtract(GOAL, START)) / 3.0, rtol=1e-12
    )
    optimised = plan(PlanRequest(start=START, goal=GOAL, optimizer="pso", seed=5), CONFIG)
    assert optimised.fitness < 0.7 * none.fitness
    assert optimised.baseline_fitness == pytest.approx(none.fitness)
    assert optimised.evaluations == 63
    assert len(optimised.fitness_history) == 9
    assert all(np.diff(optimised.fitness_history) <= 0)


def test_same_seed_same_plan_different_seed_may_differ():
    config = paper_config({"optimizer_seed_closed_form": False, "optimizer_seed_baseline": False})
    request = PlanRequest(start=START, goal=GOAL, optimizer="rtppso", seed=11)
    first, second = plan(request, config), plan(request, config)
    np.testing.assert_array_equal(first.parameters, second.parameters)
    other = plan(PlanRequest(start=START, goal=GOAL, optimizer="rtppso", seed=12), config)
    assert not np.array_equal(first.parameters, other.parameters)


def test_random_moves_keep_every_limit_and_end_exactly():
    rng = np.random.default_rng(20261213)
    low, high = np.array(CONFIG.position_min), np.array(CONFIG.position_max)
    for case in range(60):
        start = rng.uniform(low, high)
        goal = rng.uniform(low, high)
        if case % 7 == 0:  # an axis that does not move
            axis = rng.integers(4)
            goal[axis] = start[axis]
        profile = ("scurve", "trapezoid", "cycloidal")[case % 3]
        max_duration = float(rng.uniform(0.5, 5.0))
        request = PlanRequest(
            start=tuple(start),
            goal=tuple(goal),
            profile=profile,
            optimizer=("none", "analytic", "pso")[case % 3] if profile != "cycloidal" else "none",
            max_duration=max_duration,
            seed=case + 1,
        )
        try:
            result = plan(request, CONFIG)
        except Infeasible as error:
            assert error.shortest_duration > max_duration
            continue
        assert result.duration <= max_duration + 1e-12
        np.testing.assert_allclose(result.samples.positions[-1], goal, atol=1e-12, rtol=0)
        dense_check(result, jerk_limited=profile != "trapezoid")


def test_zero_length_move_is_valid():
    result = plan(PlanRequest(start=START, goal=START, optimizer="rtppso", seed=1), CONFIG)
    assert np.all(np.isfinite(result.samples.positions))
    np.testing.assert_array_equal(result.samples.positions[-1], START)
    assert np.all(result.peak_acceleration == 0)


@pytest.mark.parametrize(
    ("changes", "error", "words"),
    [
        ({"goal": (0.4, math.nan, 0.1, 0.0)}, InvalidRequest, "goal[1]"),
        ({"goal": (0.4, 0.3, 0.1)}, InvalidRequest, "goal needs 4"),
        ({"goal": ()}, InvalidRequest, "goal is empty"),
        ({"start": ()}, InvalidRequest, "start is empty"),
        ({"start": (0.1, 0.1, math.inf, 0.0)}, InvalidRequest, "start[2]"),
        ({"goal": (0.4, 0.3, 0.5, 0.0)}, OutOfLimits, "joint_z"),
        ({"start": (-0.1, 0.3, 0.1, 0.0)}, OutOfLimits, "joint_x"),
        ({"max_duration": -1.0}, InvalidRequest, "max_duration"),
        ({"max_duration": 1e6}, InvalidRequest, "max_duration"),
        ({"optimizer": "simplex"}, InvalidRequest, "optimizer"),
        ({"profile": "bezier"}, InvalidRequest, "profile"),
        ({"motion": "spline"}, InvalidRequest, "motion"),
        ({"fitness": "oracle"}, InvalidRequest, "fitness"),
        ({"objective": "beauty"}, InvalidRequest, "objective"),
        ({"via": (0.2, 0.2, 0.1)}, InvalidRequest, "via"),
        ({"seed": -1}, InvalidRequest, "seed"),
    ],
)
def test_bad_requests_are_refused_with_a_message_naming_the_field(changes, error, words):
    fields = {"start": START, "goal": GOAL, **changes}
    with pytest.raises(error) as raised:
        plan(PlanRequest(**fields), CONFIG)
    assert words in raised.value.message
    assert raised.value.code in (ResultCode.INVALID_REQUEST, ResultCode.OUT_OF_LIMITS)


def test_too_short_duration_is_infeasible_with_the_shortest_duration():
    with pytest.raises(Infeasible) as raised:
        plan(PlanRequest(start=START, goal=GOAL, max_duration=0.5), CONFIG)
    # X moves 0.3 m with v 0.5, a 2, j 20: Tj = 0.1, Ta = 0.35, cruise 0.25 -> 0.95 s.
    assert raised.value.shortest_duration == pytest.approx(0.95, rel=1e-9)
    assert "0.95 s" in raised.value.message
    assert raised.value.code == ResultCode.INFEASIBLE


def run_cli(*arguments: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "arm_traj_planner", "plan", *arguments],
        capture_output=True,
        text=True,
        cwd=ROOT,
        timeout=60,
        check=False,
    )


def test_cli_prints_one_json_object_with_the_sampled_trajectory():
    completed = run_cli(
        "--start",
        *map(str, START),
        "--goal",
        *map(str, GOAL),
        "--optimizer",
        "rtppso",
        "--seed",
        "4",
        "--json",
    )
    assert completed.returncode == 0, completed.stderr
    output = json.loads(completed.stdout)
    assert output["error_code"] == ResultCode.SUCCESS
    assert output["joint_names"] == ["joint_x", "joint_y", "joint_z", "joint_q"]
    assert len(output["time"]) == len(output["positions"]) == 301
    assert len(output["positions"][0]) == 4 and len(output["accelerations"][-1]) == 4
    assert output["positions"][-1] == pytest.approx(list(GOAL), abs=1e-12)
    assert output["evaluations"] == 63 and len(output["fitness_history"]) == 9


def test_cli_errors_exit_non_zero_with_error_code_and_message():
    completed = run_cli("--start", *map(str, START), "--goal", "0.4", "0.3", "0.15", "9", "--json")
    assert completed.returncode != 0
    output = json.loads(completed.stdout)
    assert output["error_code"] == int(ResultCode.OUT_OF_LIMITS)
    assert "joint_q" in output["message"]


def test_trapezoid_candidates_are_not_penalised_for_their_unlimited_jerk():
    result = plan(
        PlanRequest(start=START, goal=GOAL, profile="trapezoid", optimizer="none"), CONFIG
    )
    assert result.fitness < 1.0  # a feasible normalised peak, not the infeasible offset
    assert math.isinf(result.peak_jerk[0])


def test_should_stop_cancels_between_iterations():
    from arm_traj_planner.planner import Cancelled

    calls = []

    def stop_after_two() -> bool:
        calls.append(1)
        return len(calls) >= 2

    with pytest.raises(Cancelled):
        plan(
            PlanRequest(start=START, goal=GOAL, optimizer="pso", seed=1),
            CONFIG,
            should_stop=stop_after_two,
        )
    assert len(calls) == 2  # polled once per iteration, stopped at the second
