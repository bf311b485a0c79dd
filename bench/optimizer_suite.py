"""Benchmark RTPPSO (both readings) against PSO, GA and optionally pyswarms.

Runs every method on 14 standard box-constrained test functions at two budgets
(the paper's 7 particles x 9 iterations = 63 evaluations, and 30 x 100 = 3000),
``--seeds`` seeds each, and prints the median and inter-quartile range of the
error ``f(best) - f_opt`` per method and problem, then a win/tie/loss count of
each RTPPSO reading against PSO by median error (tie: within 5 % relative, or
both below 1e-8).

Usage::

    .venv/bin/python bench/optimizer_suite.py [--seeds 30] [--no-pyswarms] [--ablation]

pyswarms (a bench-only extra, never imported by the package) is used if it is
installed: ``GlobalBestPSO`` with the same constriction coefficients, velocity
clamp, swarm size and iteration count as our PSO and clip-to-bounds. pyswarms
draws from numpy's *global* random state, so this script seeds it per run;
the package itself never does.
"""

from __future__ import annotations

import argparse
import logging
import math
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from arm_traj_planner.optimizers import PSO, minimize

Array = NDArray[np.float64]


# --------------------------------------------------------------------------- problems
# Each takes (n, d) and returns (n,); formulas and boxes as in the Virtual Library of
# Simulation Experiments (Surjanovic & Bingham) unless noted.


def sphere(X: Array) -> Array:
    """Sum of squares; unimodal, separable."""
    return np.sum(X**2, axis=1)


def rosenbrock(X: Array) -> Array:
    """Banana valley; unimodal but ill-conditioned."""
    return np.sum(100.0 * (X[:, 1:] - X[:, :-1] ** 2) ** 2 + (1.0 - X[:, :-1]) ** 2, axis=1)


def rastrigin(X: Array) -> Array:
    """Cosine-modulated sphere; ~10^d regular local minima."""
    return 10.0 * X.shape[1] + np.sum(X**2 - 10.0 * np.cos(2.0 * np.pi * X), axis=1)


def ackley(X: Array) -> Array:
    """Nearly flat outer region with a deep central funnel."""
    d = X.shape[1]
    a = -20.0 * np.exp(-0.2 * np.sqrt(np.sum(X**2, axis=1) / d))
    b = -np.exp(np.sum(np.cos(2.0 * np.pi * X), axis=1) / d)
    return a + b + 20.0 + math.e


def griewank(X: Array) -> Array:
    """Sphere with a product-of-cosines ripple; wide box."""
    i = np.arange(1, X.shape[1] + 1)
    return 1.0 + np.sum(X**2, axis=1) / 4000.0 - np.prod(np.cos(X / np.sqrt(i)), axis=1)


def schwefel(X: Array) -> Array:
    """Deceptive: the best local minima are far apart, optimum near a corner."""
    return 418.9828872724338 * X.shape[1] - np.sum(X * np.sin(np.sqrt(np.abs(X))), axis=1)


def levy(X: Array) -> Array:
    """Levy function; many local minima."""
    w = 1.0 + (X - 1.0) / 4.0
    head = np.sin(np.pi * w[:, 0]) ** 2
    mid = np.sum(
        (w[:, :-1] - 1.0) ** 2 * (1.0 + 10.0 * np.sin(np.pi * w[:, :-1] + 1.0) ** 2), axis=1
    )
    tail = (w[:, -1] - 1.0) ** 2 * (1.0 + np.sin(2.0 * np.pi * w[:, -1]) ** 2)
    return head + mid + tail


def zakharov(X: Array) -> Array:
    """Plate-shaped, unimodal, non-separable."""
    s = np.sum(0.5 * np.arange(1, X.shape[1] + 1) * X, axis=1)
    return np.sum(X**2, axis=1) + s**2 + s**4


def styblinski_tang(X: Array) -> Array:
    """Separable, 2^d local minima; f_opt = -39.16616570377142 d."""
    return 0.5 * np.sum(X**4 - 16.0 * X**2 + 5.0 * X, axis=1)


def dixon_price(X: Array) -> Array:
    """Valley-shaped, optimum off-centre."""
    i = np.arange(2, X.shape[1] + 1)
    return (X[:, 0] - 1.0) ** 2 + np.sum(i * (2.0 * X[:, 1:] ** 2 - X[:, :-1]) ** 2, axis=1)


def michalewicz(X: Array) -> Array:
    """Steep ridges and valleys (m = 10); optimum off-centre."""
    i = np.arange(1, X.shape[1] + 1)
    return -np.sum(np.sin(X) * np.sin(i * X**2 / np.pi) ** 20, axis=1)


def alpine(X: Array) -> Array:
    """Alpine N.1 (Rahnamayan et al.); non-differentiable, multimodal."""
    return np.sum(np.abs(X * np.sin(X) + 0.1 * X), axis=1)


def sum_squares(X: Array) -> Array:
    """Weighted sphere (axis-parallel hyper-ellipsoid)."""
    return np.sum(np.arange(1, X.shape[1] + 1) * X**2, axis=1)


def bohachevsky(X: Array) -> Array:
    """Bohachevsky N.1 (2-D), bowl with cosine ripples."""
    x, y = X[:, 0], X[:, 1]
    return x**2 + 2 * y**2 - 0.3 * np.cos(3 * np.pi * x) - 0.4 * np.cos(4 * np.pi * y) + 0.7


@dataclass(frozen=True)
class Problem:
    """A benchmark problem: objective, cubic box, dimension and known optimum value."""

    name: str
    fun: Callable[[Array], Array]
    dim: int
    low: float
    high: float
    f_opt: float

    @property
    def bounds(self) -> list[tuple[float, float]]:
        """The box as (lower, upper) pairs."""
        return [(self.low, self.high)] * self.dim


PROBLEMS: list[Problem] = [
    Problem("sphere", sphere, 8, -5.12, 5.12, 0.0),
    Problem("rosenbrock", rosenbrock, 4, -5.0, 10.0, 0.0),
    Problem("rastrigin", rastrigin, 8, -5.12, 5.12, 0.0),
    Problem("ackley", ackley, 8, -32.768, 32.768, 0.0),
    Problem("griewank", griewank, 8, -600.0, 600.0, 0.0),
    Problem("schwefel", schwefel, 4, -500.0, 500.0, 0.0),
    Problem("levy", levy, 4, -10.0, 10.0, 0.0),
    Problem("zakharov", zakharov, 4, -5.0, 10.0, 0.0),
    Problem("styblinski_tang", styblinski_tang, 4, -5.0, 5.0, -39.16616570377142 * 4),
    Problem("dixon_price", dixon_price, 4, -10.0, 10.0, 0.0),
    Problem("michalewicz", michalewicz, 2, 0.0, math.pi, -1.8013034100985537),
    Problem("alpine", alpine, 8, -10.0, 10.0, 0.0),
    Problem("sum_squares", sum_squares, 8, -10.0, 10.0, 0.0),
    Problem("bohachevsky", bohachevsky, 2, -100.0, 100.0, 0.0),
]


# --------------------------------------------------------------------------- methods

Runner = Callable[[Problem, int, tuple[int, int]], float]


def ours(method: str, options: dict[str, object] | None = None) -> Runner:
    """Runner for one of this package's methods: returns the best fitness found."""

    def run(problem: Problem, seed: int, budget: tuple[int, int]) -> float:
        result = minimize(
            problem.fun,
            problem.bounds,
            method=method,
            rng=np.random.default_rng(seed),
            budget=budget,
            options=options,
        )
        assert result.nfev == budget[0] * budget[1]
        return result.fun

    return run


def pyswarms_runner() -> Runner | None:
    """Runner for pyswarms' GlobalBestPSO configured like our PSO, or None if absent."""
    try:
        from pyswarms.single import GlobalBestPSO
    except ImportError:
        return None
    logging.getLogger("pyswarms").setLevel(logging.ERROR)
    defaults = PSO.__init__.__kwdefaults__ or {}
    clamp_fraction = float(defaults["velocity_clamp"])

    def run(problem: Problem, seed: int, budget: tuple[int, int]) -> float:
        n, iters = budget
        width = problem.high - problem.low
        np.random.seed(seed)  # pyswarms only reads numpy's global generator
        optimizer = GlobalBestPSO(
            n_particles=n,
            dimensions=problem.dim,
            options={
                "w": float(defaults["inertia"]),
                "c1": float(defaults["cognitive"]),
                "c2": float(defaults["social"]),
            },
            bounds=(np.full(problem.dim, problem.low), np.full(problem.dim, problem.high)),
            bh_strategy="nearest",  # clip to the box, like ours
            velocity_clamp=(-clamp_fraction * width, clamp_fraction * width),
            vh_strategy="unmodified",
        )
        # pyswarms evaluates the initial swarm in its first iteration too: n * iters evaluations.
        cost, _ = optimizer.optimize(problem.fun, iters=iters, verbose=False)
        return float(cost)

    return run


# --------------------------------------------------------------------------- reporting


def summarize(errors: Array) -> tuple[float, float]:
    """Median and inter-quartile range of an error sample."""
    q1, med, q3 = np.percentile(errors, [25, 50, 75])
    return float(med), float(q3 - q1)


def mann_whitney_p(a: Array, b: Array) -> float:
    """Two-sided Mann-Whitney U p-value (normal approximation with tie correction).

    Plain numpy so the bench needs no scipy; adequate for 30 vs 30 samples.
    """
    pooled = np.concatenate([a, b])
    n1, n2 = a.size, b.size
    order = np.argsort(pooled, kind="stable")
    ranks = np.empty(pooled.size)
    ranks[order] = np.arange(1, pooled.size + 1)
    _, inverse, counts = np.unique(pooled, return_inverse=True, return_counts=True)
    # average ranks over ties
    rank_sums = np.bincount(inverse, weights=ranks)
    ranks = (rank_sums / counts)[inverse]
    u = ranks[:n1].sum() - n1 * (n1 + 1) / 2.0
    n = n1 + n2
    tie_term = np.sum(counts**3 - counts) / (n * (n - 1))
    sigma = math.sqrt(n1 * n2 / 12.0 * ((n + 1) - tie_term))
    if sigma == 0.0:
        return 1.0
    z = (abs(u - n1 * n2 / 2.0) - 0.5) / sigma
    return math.erfc(max(z, 0.0) / math.sqrt(2.0))


def compare(ours_median: float, baseline_median: float) -> str:
    """'win', 'tie' or 'loss' of a median error against the baseline's (lower is better)."""
    if (ours_median < 1e-8 and baseline_median < 1e-8) or abs(
        ours_median - baseline_median
    ) <= 0.05 * max(abs(ours_median), abs(baseline_median)):
        return "tie"
    return "win" if ours_median < baseline_median else "loss"


def main() -> None:
    """Run the suite and print the tables."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=30)
    parser.add_argument("--no-pyswarms", action="store_true")
    parser.add_argument(
        "--ablation",
        action="store_true",
        help="also run robust RTPPSO without the perturbation term (adaptive w/c1/c2 only)",
    )
    args = parser.parse_args()

    methods: dict[str, Runner] = {
        "rtppso": ours("rtppso"),
        "rtppso_literal": ours("rtppso_literal"),
        "pso": ours("pso"),
        "ga": ours("ga"),
    }
    if args.ablation:
        methods["rtppso_p0"] = ours("rtppso", {"perturbation": 0.0})
    swarms = None if args.no_pyswarms else pyswarms_runner()
    if swarms is not None:
        methods["pyswarms"] = swarms
    elif not args.no_pyswarms:
        print("pyswarms not installed: skipping it (pip install pyswarms to include it)")

    budgets = [(7, 9), (30, 100)]
    seeds = range(args.seeds)
    started = time.perf_counter()
    for budget in budgets:
        n, iters = budget
        print(f"\n=== budget {n} x {iters} = {n * iters} evaluations, {args.seeds} seeds ===")
        print("error = f(best) - f_opt; cells are median [IQR]")
        header = f"{'problem':<16}" + "".join(f"{m:>22}" for m in methods)
        print(header)
        samples: dict[str, dict[str, Array]] = {m: {} for m in methods}
        for problem in PROBLEMS:
            row = f"{problem.name + f' {problem.dim}D':<16}"
            for name, runner in methods.items():
                errors = np.array([runner(problem, s, budget) - problem.f_opt for s in seeds])
                errors = np.maximum(errors, 0.0)  # round-off below f_opt counts as exact
                med, iqr = summarize(errors)
                samples[name][problem.name] = errors
                row += f"{med:>12.3g} [{iqr:>7.2g}]"
            print(row)
        print(
            f"\nwin/tie/loss by median error, {n * iters} evaluations "
            "(tie: within 5 % or both < 1e-8); in brackets the wins/losses whose "
            "Mann-Whitney U test gives p < 0.05"
        )
        challengers = [m for m in methods if m.startswith("rtppso")]
        baselines = [m for m in methods if not m.startswith("rtppso")]
        for challenger in challengers:
            for baseline in baselines:
                tally = {"win": 0, "tie": 0, "loss": 0}
                significant = {"win": 0, "tie": 0, "loss": 0}
                for problem in PROBLEMS:
                    ours_errors = samples[challenger][problem.name]
                    base_errors = samples[baseline][problem.name]
                    verdict = compare(float(np.median(ours_errors)), float(np.median(base_errors)))
                    tally[verdict] += 1
                    if mann_whitney_p(ours_errors, base_errors) < 0.05:
                        significant[verdict] += 1
                print(
                    f"  {challenger:<15} vs {baseline:<9}: "
                    f"{tally['win']:>2} win ({significant['win']:>2}) / {tally['tie']:>2} tie / "
                    f"{tally['loss']:>2} loss ({significant['loss']:>2})"
                )
    print(f"\ntotal time {time.perf_counter() - started:.1f} s")


if __name__ == "__main__":
    main()
