"""Behavioural tests for arm_traj_planner.optimizers (numpy-only optimisers)."""

from __future__ import annotations

from typing import Any, Literal

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.typing import NDArray

from arm_traj_planner.optimizers import (
    GA,
    PSO,
    RTPPSO,
    IterationInfo,
    Optimizer,
    OptimizerError,
    minimize,
    rtppso_coefficients,
)

METHODS = ["rtppso", "rtppso_literal", "pso", "ga"]
Array = NDArray[np.float64]


def sphere(X: Array) -> Array:
    """Sum of squares, optimum 0 at the origin."""
    return np.sum(X**2, axis=1)


def rastrigin(X: Array) -> Array:
    """Rastrigin, optimum 0 at the origin, ~10^d local minima."""
    return 10.0 * X.shape[1] + np.sum(X**2 - 10.0 * np.cos(2.0 * np.pi * X), axis=1)


BOX8 = [(-5.0, 5.0)] * 8


# --------------------------------------------------------------------------- Eq. 16 / 18


def test_literal_coefficients_match_hand_computation() -> None:
    # f = [1, 2, 3, 6]: f_min = 1, f_avg = 3, r = (f - 1) / 2 = [0, 0.5, 1, 2.5]
    r = np.array([0.0, 0.5, 1.0, 2.5])
    w, c1, c2 = rtppso_coefficients([1.0, 2.0, 3.0, 6.0], reading="literal")
    np.testing.assert_allclose(w, 1.0 - r)  # w_max - (w_max - w_min) r, w in {1, .5, 0, -1.5}
    np.testing.assert_allclose(c1, 2.05 * r + 0.5)  # [0.5, 1.525, 2.55, 5.625]
    np.testing.assert_allclose(c2, 2.05 * (1 - r) + 0.5)  # [2.55, 1.525, 0.5, -2.575]
    np.testing.assert_allclose(w, [1.0, 0.5, 0.0, -1.5])
    np.testing.assert_allclose(c2, [2.55, 1.525, 0.5, -2.575])


def test_robust_coefficients_clip_r_to_unit_interval() -> None:
    # Same swarm; the worse-than-average particle (r = 2.5) is clipped to r = 1.
    w, c1, c2 = rtppso_coefficients([1.0, 2.0, 3.0, 6.0], reading="robust")
    np.testing.assert_allclose(w, [1.0, 0.5, 0.0, 0.0])
    np.testing.assert_allclose(c1, [0.5, 1.525, 2.55, 2.55])
    np.testing.assert_allclose(c2, [2.55, 1.525, 0.5, 0.5])


def test_coefficients_respect_custom_w_range_alpha_beta() -> None:
    # w_min 0.4, w_max 0.9, alpha 1, beta 0.2; f = [0, 1, 2] -> f_avg 1, r = [0, 1, 2]
    w, c1, c2 = rtppso_coefficients(
        [0.0, 1.0, 2.0], w_min=0.4, w_max=0.9, alpha=1.0, beta=0.2, reading="literal"
    )
    np.testing.assert_allclose(w, [0.9, 0.4, -0.1])
    np.testing.assert_allclose(c1, [0.2, 1.2, 2.2])
    np.testing.assert_allclose(c2, [1.2, 0.2, -0.8])


@pytest.mark.parametrize("reading", ["robust", "literal"])
def test_equal_fitness_guard_gives_r_zero(reading: Any) -> None:
    w, c1, c2 = rtppso_coefficients([4.0, 4.0, 4.0], reading=reading)
    np.testing.assert_array_equal(w, [1.0, 1.0, 1.0])
    np.testing.assert_array_equal(c1, [0.5, 0.5, 0.5])
    np.testing.assert_allclose(c2, [2.55, 2.55, 2.55])


def test_non_finite_fitness_in_coefficients() -> None:
    # finite part [1, 2, 3]: f_avg 2, r = [0, 1, 2]; inf and NaN are "worst"
    w, _, _ = rtppso_coefficients([1.0, 2.0, 3.0, np.inf, np.nan], reading="robust")
    np.testing.assert_allclose(w, [1.0, 0.0, 0.0, 0.0, 0.0])
    w, _, _ = rtppso_coefficients([1.0, 2.0, 3.0, np.inf, np.nan], reading="literal")
    np.testing.assert_allclose(w, [1.0, 0.0, -1.0, -1.0, -1.0])
    w, _, _ = rtppso_coefficients([np.inf, np.nan], reading="literal")
    assert np.all(np.isfinite(w))


def test_rtppso_uses_current_fitness_for_its_coefficients() -> None:
    opt = RTPPSO(BOX8, rng=np.random.default_rng(0), n_particles=4)
    X = opt.ask()
    fitness = np.array([1.0, 2.0, 3.0, 6.0])
    opt.tell(X, fitness)
    assert opt.last_coefficients is not None
    for got, want in zip(opt.last_coefficients, rtppso_coefficients(fitness), strict=True):
        np.testing.assert_allclose(got, want)


def test_robust_perturbation_scales_with_width_and_decays_linearly() -> None:
    opt = RTPPSO([(0.0, 1.0), (-10.0, 10.0)], rng=np.random.default_rng(0), max_iterations=5)
    np.testing.assert_allclose(opt.perturbation_scale(1), [0.1, 2.0])
    np.testing.assert_allclose(opt.perturbation_scale(3), [0.05, 1.0])
    np.testing.assert_allclose(opt.perturbation_scale(5), [0.0, 0.0])
    literal = RTPPSO([(0.0, 1.0)], rng=np.random.default_rng(0), reading="literal")
    np.testing.assert_allclose(literal.perturbation_scale(1), [2.05])
    np.testing.assert_allclose(literal.perturbation_scale(9), [2.05])


def test_zero_coefficients_freeze_the_swarm() -> None:
    # With every term of Eq. 13 / Eq. 19 switched off, nothing may move: a check that the
    # update is built from the coefficients and nothing else.
    frozen: list[Optimizer] = [
        PSO(BOX8, rng=np.random.default_rng(1), inertia=0.0, cognitive=0.0, social=0.0),
        RTPPSO(
            BOX8,
            rng=np.random.default_rng(1),
            w_min=0.0,
            w_max=0.0,
            alpha=0.0,
            beta=0.0,
            perturbation=0.0,
        ),
    ]
    for opt in frozen:
        X = opt.ask()
        opt.tell(X, sphere(X))
        np.testing.assert_array_equal(opt.ask(), X)


# --------------------------------------------------------------------------- determinism


@pytest.mark.parametrize("method", METHODS)
def test_same_seed_is_bit_identical_and_seeds_differ(method: str) -> None:
    runs = [
        minimize(rastrigin, BOX8, method=method, rng=np.random.default_rng(s), budget=(10, 20))
        for s in (42, 42, 43)
    ]
    a, b, c = runs
    np.testing.assert_array_equal(a.x, b.x)
    np.testing.assert_array_equal(a.history, b.history)
    assert a.fun == b.fun
    assert not np.array_equal(a.x, c.x)


def test_no_global_random_state_is_used() -> None:
    np.random.seed(0)
    before = np.random.get_state()[1].copy()  # type: ignore[index]
    minimize(sphere, BOX8, method="rtppso", rng=np.random.default_rng(0))
    np.testing.assert_array_equal(np.random.get_state()[1], before)  # type: ignore[index]


# --------------------------------------------------------------------------- convergence
# Budget 30 particles x 200 iterations (6000 evaluations) in [-5, 5]^8, seeds 0-4.
# Thresholds were measured over seeds 0-19 (worst seen in brackets) and carry >= 1.5x margin:
#   Sphere:    pso 1e-3 [5e-11], ga 1e-3 [9e-5], rtppso 0.05 [0.016]. Robust RTPPSO stops
#              at ~1e-2 because its perturbation (0.1 box width, linear decay) keeps shaking
#              the swarm until the last iterations; with perturbation=0 it reaches ~1e-7.
#   Rastrigin: pso 20 [12], ga 3 [1.2], rtppso 35 [22]; uniform random search with the same
#              6000 evaluations reaches 42-60, so each threshold still demands real progress.
CONVERGENCE = [
    ("pso", sphere, 1e-3),
    ("ga", sphere, 1e-3),
    ("rtppso", sphere, 0.05),
    ("pso", rastrigin, 20.0),
    ("ga", rastrigin, 3.0),
    ("rtppso", rastrigin, 35.0),
]


@pytest.mark.parametrize(("method", "fun", "threshold"), CONVERGENCE)
def test_converges_within_budget(method: str, fun: Any, threshold: float) -> None:
    for seed in range(5):
        result = minimize(
            fun, BOX8, method=method, rng=np.random.default_rng(seed), budget=(30, 200)
        )
        assert result.fun < threshold, (method, fun.__name__, seed, result.fun)


def test_literal_reading_stalls_on_sphere() -> None:
    # Documented finding, not a goal: the printed formulas (alpha = 2.05 absolute perturbation,
    # negative w and c2 for worse-than-average particles) do no better than random search
    # (median ~7 on this budget); measured 1.4-4.7 over 20 seeds. If a change makes the literal
    # reading converge, it no longer reads the paper literally - look before relaxing this.
    errors = [
        minimize(
            sphere, BOX8, method="rtppso_literal", rng=np.random.default_rng(s), budget=(30, 200)
        ).fun
        for s in range(5)
    ]
    assert min(errors) > 0.1
    assert max(errors) < 10.0  # ... but it still improves on its own initial population


# --------------------------------------------------------------------------- bookkeeping


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("budget", [(7, 9), (2, 1), (5, 13)])
def test_nfev_exact_and_history_monotone(method: str, budget: tuple[int, int]) -> None:
    evaluated = 0

    def counting(X: Array) -> Array:
        nonlocal evaluated
        evaluated += X.shape[0]
        return rastrigin(X)

    result = minimize(counting, BOX8, method=method, rng=np.random.default_rng(3), budget=budget)
    assert result.nfev == evaluated == budget[0] * budget[1]
    assert result.nit == budget[1] == result.history.shape[0]
    assert np.all(np.diff(result.history) <= 0.0)
    assert result.fun == result.history[-1] == rastrigin(result.x[None, :])[0]
    assert not result.stopped_by_callback


def test_default_budget_is_paper_7_by_9() -> None:
    result = minimize(sphere, BOX8, rng=np.random.default_rng(0))
    assert (result.nfev, result.nit) == (63, 9)


def _linear(X: Array) -> Array:
    # Minimum at the lower-left corner: drives particles into the walls.
    return np.sum(X, axis=1)


@settings(max_examples=25, deadline=None)
@given(
    lows=st.lists(st.floats(-1e3, 1e3), min_size=1, max_size=5),
    widths=st.lists(st.floats(1e-3, 1e3), min_size=5, max_size=5),
    seed=st.integers(0, 2**32 - 1),
    which=st.sampled_from(["rtppso", "rtppso_literal", "pso", "ga"]),
    objective=st.sampled_from([sphere, _linear, rastrigin]),
)
def test_asked_candidates_are_inside_bounds(
    lows: list[float], widths: list[float], seed: int, which: str, objective: Any
) -> None:
    bounds = [(lo, lo + wd) for lo, wd in zip(lows, widths, strict=False)]
    lower = np.array([b[0] for b in bounds])
    upper = np.array([b[1] for b in bounds])
    rng = np.random.default_rng(seed)
    opt: Optimizer
    if which == "ga":
        opt = GA(bounds, rng=rng, population=6)
    elif which == "pso":
        opt = PSO(bounds, rng=rng, n_particles=6)
    else:
        reading: Literal["robust", "literal"] = "literal" if which == "rtppso_literal" else "robust"
        opt = RTPPSO(bounds, rng=rng, n_particles=6, reading=reading, max_iterations=15)
    for _ in range(15):
        X = opt.ask()
        assert X.shape == (6, len(bounds))
        assert np.all(lower <= X)
        assert np.all(upper >= X)
        opt.tell(X, objective(X))


def test_callback_can_stop_the_run() -> None:
    seen: list[IterationInfo] = []

    def stop_after_three(info: IterationInfo) -> bool:
        seen.append(info)
        return info.iteration >= 3

    result = minimize(
        sphere, BOX8, rng=np.random.default_rng(0), budget=(7, 9), callback=stop_after_three
    )
    assert result.stopped_by_callback
    assert (result.nit, result.nfev) == (3, 21)
    assert [i.iteration for i in seen] == [1, 2, 3]
    assert [i.nfev for i in seen] == [7, 14, 21]
    assert seen[-1].best_fun == result.fun
    np.testing.assert_array_equal(seen[-1].best_x, result.x)


def test_callback_returning_none_does_not_stop() -> None:
    result = minimize(sphere, BOX8, rng=np.random.default_rng(0), callback=lambda info: None)
    assert not result.stopped_by_callback and result.nit == 9


@pytest.mark.parametrize("method", METHODS)
def test_x0_seed_is_never_beaten_by_the_result(method: str) -> None:
    rng = np.random.default_rng(5)
    x0 = rng.uniform(-0.5, 0.5, size=8)  # much better than a random point in [-5, 5]^8
    result = minimize(rastrigin, BOX8, method=method, rng=np.random.default_rng(0), x0=x0)
    assert result.fun <= rastrigin(x0[None, :])[0]
    exact = minimize(sphere, BOX8, method=method, rng=np.random.default_rng(0), x0=np.zeros(8))
    assert exact.fun == 0.0


def test_x0_rows_are_clipped_into_the_bounds() -> None:
    seeds = np.array([[100.0] * 8, [3.0] * 8])  # first row lies outside [-5, 5]^8
    opt = PSO(BOX8, rng=np.random.default_rng(0), n_particles=5, x0=seeds)
    X = opt.ask()
    np.testing.assert_array_equal(X[0], np.full(8, 5.0))
    np.testing.assert_array_equal(X[1], np.full(8, 3.0))


# --------------------------------------------------------------------------- errors


@pytest.mark.parametrize(
    "bounds",
    [
        [(1.0, 1.0)],
        [(0.0, 1.0), (2.0, -2.0)],
        [(0.0, np.inf)],
        [(np.nan, 1.0)],
        [],
        [(0.0, 1.0, 2.0)],
        [("a", "b")],
    ],
)
def test_bad_bounds_raise_naming_bounds(bounds: Any) -> None:
    with pytest.raises(OptimizerError, match="bounds"):
        minimize(sphere, bounds, rng=np.random.default_rng(0))


@pytest.mark.parametrize("budget", [(0, 9), (7, 0), (7.5, 9), (7,), "7x9", (True, 9), (-1, 3)])
def test_bad_budget_raises_naming_budget(budget: Any) -> None:
    with pytest.raises(OptimizerError, match="budget"):
        minimize(sphere, BOX8, rng=np.random.default_rng(0), budget=budget)


def test_other_bad_arguments_raise_naming_them() -> None:
    rng = np.random.default_rng(0)
    with pytest.raises(OptimizerError, match="method"):
        minimize(sphere, BOX8, rng=rng, method="cmaes")
    with pytest.raises(OptimizerError, match="'intertia'"):
        minimize(sphere, BOX8, rng=rng, method="pso", options={"intertia": 0.5})
    with pytest.raises(OptimizerError, match="reading"):
        minimize(sphere, BOX8, rng=rng, method="rtppso", options={"reading": "literal"})
    with pytest.raises(OptimizerError, match="x0"):
        minimize(sphere, BOX8, rng=rng, x0=np.zeros((8, 8)))  # 8 seeds, 7 particles
    with pytest.raises(OptimizerError, match="x0"):
        minimize(sphere, BOX8, rng=rng, x0=np.zeros(3))
    with pytest.raises(OptimizerError, match="fitness"):
        minimize(lambda X: np.zeros(X.shape[0] + 1), BOX8, rng=rng)
    with pytest.raises(OptimizerError, match="rng"):
        minimize(sphere, BOX8, rng=0)  # type: ignore[arg-type]
    assert issubclass(OptimizerError, ValueError)


# --------------------------------------------------------------------------- NaN / inf


@pytest.mark.parametrize("method", METHODS)
def test_nan_is_treated_as_inf_and_never_picked(method: str) -> None:
    def half_nan(X: Array) -> Array:
        f = sphere(X)
        return np.where(X[:, 0] > 0.0, np.nan, f)  # the whole x0 > 0 half is "invalid"

    result = minimize(half_nan, BOX8, method=method, rng=np.random.default_rng(2), budget=(7, 9))
    assert np.isfinite(result.fun)
    assert result.x[0] <= 0.0
    assert np.all(np.isfinite(result.history[np.isfinite(result.history)]))

    all_nan = minimize(
        lambda X: np.full(X.shape[0], np.nan), BOX8, method=method, rng=np.random.default_rng(2)
    )
    assert all_nan.fun == np.inf and not np.isnan(all_nan.fun)
    assert all_nan.nfev == 63


def test_optimizers_satisfy_the_protocol() -> None:
    rng = np.random.default_rng(0)
    for opt in (RTPPSO(BOX8, rng=rng), PSO(BOX8, rng=rng), GA(BOX8, rng=rng)):
        assert isinstance(opt, Optimizer)
        assert opt.best_fun == np.inf and opt.iteration == 0
        X = opt.ask()
        np.testing.assert_array_equal(X, opt.ask())  # repeated ask without tell is idempotent
        opt.tell(X, sphere(X))
        assert opt.iteration == 1
        assert opt.best_fun == sphere(X).min()
        np.testing.assert_array_equal(opt.best_x, X[np.argmin(sphere(X))])
