"""Issue 3, behaviour only: the paper's objectives on our planner (no wall-clock checks).

- the batch fitness path equals the object path (decode every candidate) value for value;
- the closed forms are the true optima of their families (never beaten, nearly reached by
  brute-force sampling of the decision box);
- no optimiser, unseeded, ever returns a limit-breaking trajectory;
- the seeded default reaches a*(J) within 1 %; the 'duration' objective stays in its range;
- on the cycloidal default move the optimisers reach 8D/T^2 as measured by
  bench/paper_tables.py (section cycloidal), with margin.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from arm_traj_planner.config import PlannerConfig, paper_config
from arm_traj_planner.families import JointMoveFamily, axis_limits_from
from arm_traj_planner.objectives import Weights
from arm_traj_planner.planner import PlanRequest, plan
from arm_traj_planner.profiles import (
    InfeasibleError,
    cycloidal_least_peak_acceleration,
    least_peak_acceleration_with_jerk_limit,
    least_peak_jerk,
)

START = np.array([0.1, 0.1, 0.05, 0.0])
GOAL = np.array([0.4, 0.3, 0.15, 1.5708])
DURATION = 3.0
CONFIG = paper_config()  # issue 3's settings: scurve, least normalised peak |a|
A_MAX = np.array(CONFIG.max_acceleration)
LIMITS = axis_limits_from(CONFIG.max_velocity, CONFIG.max_acceleration, CONFIG.max_jerk)
OPTIMIZERS = ("rtppso", "rtppso_literal", "pso", "ga")
RELATIVE_SLACK = 1e-9  # the planner's own round-off tolerance on limits


def unseeded(particles: int, iterations: int) -> PlannerConfig:
    return paper_config(
        {
            "optimizer_particles": particles,
            "optimizer_iterations": iterations,
            "optimizer_seed_closed_form": False,
            "optimizer_seed_baseline": False,
        }
    )


def family(profile: str, variable_duration: bool = False, **kwargs: object) -> JointMoveFamily:
    values: dict[str, object] = {
        "joint_names": tuple(CONFIG.joint_names),
        "start": START,
        "goal": GOAL,
        "axis_limits": LIMITS,
        "profile": profile,
        "max_duration": DURATION,
        "variable_duration": variable_duration,
    }
    values.update(kwargs)
    return JointMoveFamily(**values)  # type: ignore[arg-type]


def random_candidates(move: JointMoveFamily, count: int, rng: np.random.Generator) -> np.ndarray:
    low, high = move.bounds[:, 0], move.bounds[:, 1]
    candidates = low + rng.random((count, move.dimension)) * (high - low)
    corners = rng.choice(move.bounds.ravel(), size=(count // 10, move.dimension))
    return np.vstack([candidates, corners, move.default_x()[None]])


# --------------------------------------------------------------------------- batch path


@pytest.mark.slow
@pytest.mark.parametrize("profile", ["scurve", "trapezoid", "cycloidal"])
def test_batch_fitness_equals_the_object_path_on_random_candidates_and_moves(profile):
    rng = np.random.default_rng(20240)
    low, high = np.array(CONFIG.position_min), np.array(CONFIG.position_max)
    objectives = ["peak_accel_normalized", "peak_accel", "duration", "weighted"]
    if profile != "trapezoid":
        objectives.append("peak_jerk")
    checked = 0
    for trial in range(12):
        start = low + rng.random(4) * (high - low)
        goal = low + rng.random(4) * (high - low)
        if trial % 4 == 0:
            goal[trial % 3] = start[trial % 3]  # a still axis
        try:
            move = family(
                profile,
                variable_duration=trial % 2 == 0,
                start=start,
                goal=goal,
                max_duration=float(rng.uniform(0.8, 5.0)),
            )
        except InfeasibleError:
            continue
        candidates = random_candidates(move, 60, rng)
        peaks = move.peaks(candidates)
        for index, x in enumerate(candidates):
            trajectory = move.decode(x)
            np.testing.assert_array_equal(peaks.velocity[index], trajectory.peak_velocity)
            np.testing.assert_array_equal(peaks.acceleration[index], trajectory.peak_acceleration)
            np.testing.assert_array_equal(peaks.jerk[index], trajectory.peak_jerk)
            assert peaks.duration[index] == trajectory.duration
        weights = Weights(1.0, 0.1, 0.5)
        for objective in objectives:
            fast = move.fitness_function(objective, weights)(candidates)
            slow = move.reference_fitness_function(objective, weights)(candidates)
            np.testing.assert_array_equal(fast, slow)
        checked += 1
    assert checked >= 6


def test_batch_fitness_rejects_an_objective_that_needs_the_simulator():
    with pytest.raises(ValueError, match="evaluator"):
        family("scurve").fitness_function("residual_vibration")


# --------------------------------------------------------------------------- closed forms


def brute_force_axis_peaks(move: JointMoveFamily, samples: int) -> tuple[np.ndarray, ...]:
    """Peaks of ``samples`` random candidates plus a grid, per axis (batch path)."""
    rng = np.random.default_rng(11)
    candidates = random_candidates(move, samples, rng)
    peaks = move.peaks(candidates)
    return peaks.velocity, peaks.acceleration, peaks.jerk


def within_limits(velocity, acceleration, jerk) -> np.ndarray:
    return (
        (velocity <= np.array(CONFIG.max_velocity) * (1 + RELATIVE_SLACK))
        & (acceleration <= A_MAX * (1 + RELATIVE_SLACK))
        & (jerk <= np.array(CONFIG.max_jerk) * (1 + RELATIVE_SLACK))
    )


def test_least_jerk_limited_acceleration_is_never_beaten_and_nearly_reached():
    velocity, acceleration, jerk = brute_force_axis_peaks(family("scurve"), 40000)
    distance = np.abs(GOAL - START)
    for axis in range(4):
        a_star = least_peak_acceleration_with_jerk_limit(
            distance[axis], DURATION, CONFIG.max_jerk[axis]
        )
        ok = within_limits(velocity, acceleration, jerk)[:, axis]
        best = acceleration[ok, axis].min()
        assert best >= a_star * (1 - 1e-9)
        assert best <= a_star * 1.05


def test_least_jerk_and_cycloidal_least_acceleration_are_never_beaten_and_nearly_reached():
    distance = np.abs(GOAL - START)
    _, _, jerk = brute_force_axis_peaks(family("scurve"), 40000)
    _, cycloidal_acceleration, _ = brute_force_axis_peaks(family("cycloidal"), 40000)
    for axis in range(4):
        jerk_floor = least_peak_jerk(distance[axis], DURATION)
        assert jerk[:, axis].min() >= jerk_floor * (1 - 1e-9)
        assert jerk[:, axis].min() <= jerk_floor * 1.05
        acceleration_floor = cycloidal_least_peak_acceleration(distance[axis], DURATION)
        assert cycloidal_acceleration[:, axis].min() >= acceleration_floor * (1 - 1e-9)
        assert cycloidal_acceleration[:, axis].min() <= acceleration_floor * 1.02


def test_the_analytic_optimizer_returns_the_closed_forms():
    distance = np.abs(GOAL - START)
    request = PlanRequest(start=START, goal=GOAL, optimizer="analytic")
    scurve = plan(request, CONFIG)
    cycloidal = plan(replace(request, profile="cycloidal"), CONFIG)
    jerk = plan(replace(request, objective="peak_jerk"), CONFIG)
    for axis in range(4):
        a_star = least_peak_acceleration_with_jerk_limit(
            distance[axis], DURATION, CONFIG.max_jerk[axis]
        )
        assert scurve.peak_acceleration[axis] == pytest.approx(a_star, rel=1e-9)
        assert cycloidal.peak_acceleration[axis] == pytest.approx(
            cycloidal_least_peak_acceleration(distance[axis], DURATION), rel=1e-9
        )
        assert jerk.peak_jerk[axis] == pytest.approx(
            least_peak_jerk(distance[axis], DURATION), rel=1e-9
        )


# --------------------------------------------------------------------------- optimisers


@pytest.mark.parametrize("optimizer", OPTIMIZERS)
def test_no_optimizer_ever_returns_a_limit_breaking_trajectory(optimizer):
    rng = np.random.default_rng(5)
    low, high = np.array(CONFIG.position_min), np.array(CONFIG.position_max)
    config = unseeded(7, 9)
    for trial in range(6):
        start = low + rng.random(4) * (high - low)
        goal = low + rng.random(4) * (high - low)
        profile = ("scurve", "trapezoid", "cycloidal")[trial % 3]
        objective = ("peak_accel_normalized", "duration", "weighted")[trial % 3]
        shortest = family(profile, start=start, goal=goal, max_duration=100.0).shortest
        # From just above the shortest duration (hard) to a generous budget.
        max_duration = shortest * float(rng.uniform(1.001, 3.0))
        result = plan(
            PlanRequest(
                start=start,
                goal=goal,
                profile=profile,
                objective=objective,
                optimizer=optimizer,
                max_duration=max_duration,
                seed=trial + 1,
            ),
            config,
        )
        assert result.duration <= max_duration * (1 + RELATIVE_SLACK)
        assert np.all(result.peak_velocity <= np.array(CONFIG.max_velocity) * (1 + RELATIVE_SLACK))
        assert np.all(result.peak_acceleration <= A_MAX * (1 + RELATIVE_SLACK))
        if profile != "trapezoid":
            assert np.all(result.peak_jerk <= np.array(CONFIG.max_jerk) * (1 + RELATIVE_SLACK))


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_seeded_default_reaches_the_least_jerk_limited_acceleration_on_every_axis(seed):
    result = plan(PlanRequest(start=START, goal=GOAL, seed=seed), CONFIG)
    distance = np.abs(GOAL - START)
    for axis in range(4):
        a_star = least_peak_acceleration_with_jerk_limit(
            distance[axis], DURATION, CONFIG.max_jerk[axis]
        )
        assert result.peak_acceleration[axis] <= 1.01 * a_star


@pytest.mark.parametrize("optimizer", [*OPTIMIZERS, "analytic"])
def test_duration_objective_stays_between_the_shortest_and_the_budget(optimizer):
    max_duration = 2.5
    config = unseeded(7, 9)
    result = plan(
        PlanRequest(
            start=START,
            goal=GOAL,
            objective="duration",
            optimizer=optimizer,
            max_duration=max_duration,
            seed=4,
        ),
        config,
    )
    baseline = plan(
        PlanRequest(
            start=START, goal=GOAL, objective="duration", optimizer="none", max_duration=2.5
        ),
        config,
    )
    shortest = family("scurve", max_duration=max_duration).shortest
    assert shortest * (1 - RELATIVE_SLACK) <= result.duration <= max_duration
    assert result.duration <= baseline.duration


# Measured by bench/paper_tables.py (section cycloidal, 30 seeds, 30 x 50, unseeded): the
# fraction of seeds whose normalised max peak |a| is within 0.5 % of the optimum
# max_i (8D_i/T^2)/a_max_i, and the median ratio to it. The thresholds below keep a margin:
# a check that a seed reaches within 0.5 % where the bench measured that most seeds do, and a
# looser ratio bound where it measured that they do not (GA, literal RTPPSO: see the bench).
CYCLOIDAL_SEEDS = (1, 2, 3, 4, 5)
CYCLOIDAL_BOUND = {"rtppso": 1.005, "pso": 1.005, "ga": 1.25, "rtppso_literal": 3.0}
CYCLOIDAL_MIN_HITS = {"rtppso": 3, "pso": 3, "ga": 4, "rtppso_literal": 4}


@pytest.mark.parametrize("optimizer", OPTIMIZERS)
def test_cycloidal_default_move_reaches_8d_over_t_squared(optimizer):
    config = unseeded(30, 50)
    optimum = max(
        cycloidal_least_peak_acceleration(d, DURATION) / a
        for d, a in zip(np.abs(GOAL - START), A_MAX, strict=True)
    )
    hits = 0
    for seed in CYCLOIDAL_SEEDS:
        result = plan(
            PlanRequest(
                start=START, goal=GOAL, profile="cycloidal", optimizer=optimizer, seed=seed
            ),
            config,
        )
        ratio = float(np.max(result.peak_acceleration / A_MAX)) / optimum
        assert ratio >= 1 - 1e-9  # never below the closed form
        hits += ratio <= CYCLOIDAL_BOUND[optimizer]
    assert hits >= CYCLOIDAL_MIN_HITS[optimizer]
