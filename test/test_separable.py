"""Per-axis (separable) optimisation: each axis its own swarm, every evaluation serving all."""

from __future__ import annotations

import numpy as np
import pytest

from arm_traj_planner.config import paper_config
from arm_traj_planner.families import JointMoveFamily, axis_limits_from
from arm_traj_planner.objectives import combine_axis_terms, penalized
from arm_traj_planner.optimizers import OptimizerError, minimize, minimize_separable
from arm_traj_planner.planner import PlanRequest, plan
from arm_traj_planner.profiles import cycloidal_least_peak_acceleration

START = (0.1, 0.1, 0.05, 0.0)
GOAL = (0.4, 0.3, 0.15, 1.5708)
BLOCKS = [slice(0, 2), slice(2, 4), slice(4, 6), slice(6, 8)]


def block_spheres(x: np.ndarray) -> np.ndarray:
    shifted = x - 0.3
    return np.column_stack([np.sum(shifted[:, b] ** 2, axis=1) for b in BLOCKS])


def test_separable_minimize_spends_exactly_the_budget_and_beats_the_joint_search():
    bounds = [(-1.0, 1.0)] * 8
    separable = minimize_separable(
        block_spheres,
        lambda terms: float(np.sum(terms)),
        bounds,
        BLOCKS,
        method="pso",
        rng=np.random.default_rng(3),
        budget=(10, 20),
    )
    assert separable.nfev == 200 and separable.nit == 20
    assert separable.fun == pytest.approx(float(np.sum(block_spheres(separable.x[None])[0])))
    assert np.all(np.diff(separable.history) <= 0)
    joint = minimize(
        lambda x: np.sum(block_spheres(x), axis=1),
        bounds,
        method="pso",
        rng=np.random.default_rng(3),
        budget=(10, 20),
    )
    assert separable.fun < joint.fun


def test_separable_minimize_is_deterministic_and_checks_its_blocks():
    kwargs = {"method": "rtppso", "budget": (7, 9)}
    first = minimize_separable(
        block_spheres, sum, [(-1, 1)] * 8, BLOCKS, rng=np.random.default_rng(9), **kwargs
    )
    again = minimize_separable(
        block_spheres, sum, [(-1, 1)] * 8, BLOCKS, rng=np.random.default_rng(9), **kwargs
    )
    np.testing.assert_array_equal(first.x, again.x)
    with pytest.raises(OptimizerError, match="exactly once"):
        minimize_separable(
            block_spheres, sum, [(-1, 1)] * 8, BLOCKS[:3], rng=np.random.default_rng(1), **kwargs
        )


def test_combined_axis_terms_equal_the_whole_candidates_fitness():
    config = paper_config({})
    family = JointMoveFamily(
        joint_names=config.joint_names,
        start=np.array(START),
        goal=np.array(GOAL),
        axis_limits=axis_limits_from(config.max_velocity, config.max_acceleration, config.max_jerk),
        profile="scurve",
        max_duration=3.0,
    )
    rng = np.random.default_rng(5)
    candidates = rng.uniform(family.bounds[:, 0], family.bounds[:, 1], (200, family.dimension))
    whole = family.fitness_function("peak_accel_normalized")(candidates)
    terms = family.axis_fitness_function("peak_accel_normalized")(candidates)
    combined = np.array([combine_axis_terms(row) for row in terms])
    feasible = whole < penalized(0.0)
    assert 0 < feasible.sum() < len(whole)  # both kinds are in the sample
    np.testing.assert_allclose(combined[feasible], whole[feasible], rtol=1e-12)
    assert np.all(combined[~feasible] >= penalized(0.0))


@pytest.mark.parametrize("optimizer", ["rtppso", "pso"])
def test_separable_cycloidal_reaches_8d_over_t2_on_every_axis(optimizer):
    config = paper_config(
        {
            "optimizer_particles": 30,
            "optimizer_iterations": 50,
            "optimizer_seed_closed_form": False,
            "optimizer_seed_baseline": False,
        }
    )
    bound = np.array(
        [
            cycloidal_least_peak_acceleration(abs(g - s), 3.0)
            for s, g in zip(START, GOAL, strict=True)
        ]
    )
    hits = 0
    for seed in range(1, 6):
        result = plan(
            PlanRequest(
                start=START, goal=GOAL, profile="cycloidal", optimizer=optimizer, seed=seed
            ),
            config,
        )
        assert result.evaluations == 1500
        hits += bool(np.all(result.peak_acceleration <= 1.005 * bound))
    # measured: 30 of 30 seeds for both (bench/paper_tables.py); allow one miss in five
    assert hits >= 4


def test_joint_search_is_still_available_as_in_the_paper():
    config = paper_config({"optimizer_separable": False})
    result = plan(PlanRequest(start=START, goal=GOAL, optimizer="rtppso", seed=1), config)
    assert result.evaluations == 63
