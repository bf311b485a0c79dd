"""Issue 3's measurements: the paper's Tables 1-2 and the fixed-time quality, on our planner.

Wu et al. 2024 (Appl. Sci. 14, 8234) section 4.2: Table 1 compares the joints' mean "impact"
(peak jerk, deg/s^3) before and after optimisation for GA, PSO and RTPPSO; Table 2 the move
time before (2.5 s) and after. "Before" is the hand-tuned trial-and-error profile; ours is the
one-third-rule baseline (JointMoveFamily.default_x), which is what plan() reports as
baseline_fitness. Every optimiser here runs through plan() (the product path), unseeded (no
closed-form or baseline particle: seeding with the closed form makes a comparison of
optimisers meaningless) unless a row says "seeded"; pyswarms runs on the very fitness function
plan() builds (bench/common.py: build_problem). Figures are medians and inter-quartile ranges
over ``--seeds`` seeds, at the paper's 7 x 9 budget and at 30 x 100.

Sections (all by default; pick with --sections):

* ``quality``: scurve, T = 3 s, objective peak_accel_normalized: peak |a| / a*(J) per axis
  (a*(J) = the least peak |a| of any move in T under the jerk limit), analytic, RTPPSO seeded
  and unseeded, and Ruckig with minimum_duration = T (its time-synchronised profile).
* ``cycloidal``: cycloidal profile, same objective, unseeded: fraction of seeds within 0.5 % of
  8D/T^2, (a) on every axis, (b) on the normalised max (max_i a_i/amax_i against
  max_i (8D_i/T^2)/amax_i, which is what the objective measures), at 30 x 50 and 7 x 9.
* ``table1``: impact = peak jerk, objective peak_jerk, scurve, T = 3 s.
* ``table1_accel``: the same jerk columns when the objective is the paper's (peak |a|).
* ``table2``: objective duration, T a decision variable in [T_min, 2.5 s], scurve.

Usage::

    .venv/bin/python bench/paper_tables.py [--seeds 30] [--sections quality cycloidal ...]
        [--plot DIR]   # Tables 1-2 as box plots over the seeds (PNG)
"""

from __future__ import annotations

import argparse
import contextlib
import itertools
import math
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

sys.path.insert(0, str(Path(__file__).resolve().parent))

from common import (
    DEFAULT_DURATION,
    LARGE_BUDGET,
    OUR_OPTIMIZERS,
    PAPER_BUDGET,
    bench_config,
    build_problem,
    default_request,
    fmt,
    least_acceleration_with_jerk,
    least_cycloidal_acceleration,
    least_jerk,
    median_iqr,
    print_table,
    pyswarms_minimize,
    ruckig_move,
    run_plan,
)
from optimizer_suite import mann_whitney_p

from arm_traj_planner.config import PlannerConfig
from arm_traj_planner.planner import PlanRequest

FloatArray = NDArray[np.float64]
SECTIONS = ("quality", "cycloidal", "table1", "table1_accel", "table2")
TABLE2_MAX_DURATION = 2.5  # s: the paper's "time before optimisation"
WITHIN = 0.005  # "within 0.5 %" of a closed form


@dataclass(frozen=True)
class Outcome:
    """One planned move: per-axis peaks (units/s, /s^2, /s^3), duration s, fitness."""

    peak_velocity: FloatArray
    peak_acceleration: FloatArray
    peak_jerk: FloatArray
    duration: float
    fitness: float
    fell_back: bool = False  # plan() found no feasible candidate and returned the baseline


def _outcome_of_plan(request: PlanRequest, config: PlannerConfig) -> Outcome:
    result = run_plan(request, config)
    return Outcome(
        result.peak_velocity,
        result.peak_acceleration,
        result.peak_jerk,
        result.duration,
        result.fitness,
        fell_back=bool(result.message),
    )


def baseline_outcome(request: PlanRequest, config: PlannerConfig) -> Outcome:
    """The one-third-rule baseline (optimizer 'none'): the paper's 'before'."""
    return _outcome_of_plan(replace(request, optimizer="none"), config)


def run_ours(
    method: str,
    budget: tuple[int, int],
    seeds: int,
    seeded: bool,
    separable: bool = False,
    **fields: object,
) -> list[Outcome]:
    """``seeds`` plans of the default move with one of our optimisers (seeds 1..n).

    separable=False is the paper's formulation (one swarm over every axis's variables);
    True is the product default where the objective allows it (one swarm per axis, every
    evaluation serving all four)."""
    config = bench_config(budget, seeded=seeded, optimizer_separable=separable)
    return [
        _outcome_of_plan(default_request(optimizer=method, seed=seed, **fields), config)
        for seed in range(1, seeds + 1)
    ]


def run_pyswarms(budget: tuple[int, int], seeds: int, **fields: object) -> list[Outcome] | None:
    """The same plans with pyswarms' GlobalBestPSO on plan()'s fitness, or None if absent."""
    try:
        import pyswarms  # noqa: F401
    except ImportError:
        return None
    problem = build_problem(default_request(**fields), bench_config(budget))
    outcomes = []
    for seed in range(1, seeds + 1):
        x, cost = pyswarms_minimize(problem.fitness, problem.bounds, budget, seed)
        trajectory = problem.family.decode(x)
        outcomes.append(
            Outcome(
                trajectory.peak_velocity,
                trajectory.peak_acceleration,
                trajectory.peak_jerk,
                trajectory.duration,
                cost,
            )
        )
    return outcomes


def _median_cell(values: Sequence[float], digits: int = 4) -> str:
    median, iqr = median_iqr(values)
    return f"{fmt(median, digits)} [{fmt(iqr, 2)}]"


def _fallbacks(outcomes: Sequence[Outcome]) -> str:
    """How many plans found no candidate within the limits and returned the baseline."""
    return f"{sum(o.fell_back for o in outcomes)}/{len(outcomes)}"


# --------------------------------------------------------------------------- quality


def section_quality(seeds: int) -> None:
    """Fixed-time quality: peak |a| / a*(J) per axis (target <= 1.01 for the default)."""
    config = bench_config()
    reference = least_acceleration_with_jerk(DEFAULT_DURATION, config)
    print("== Fixed-time quality: scurve, T = 3 s, objective peak_accel_normalized ==")
    print("peak |a_i| / a*(J)_i per axis, a*(J) = J/2 (T/2 - sqrt(T^2/4 - 8D/(J T)))")
    print(f"a*(J) = {np.array2string(reference, precision=5)} (m/s^2 x3, rad/s^2)")
    print(f"cells: median [IQR] over {seeds} seeds; 'max' = worst seed and axis; target <= 1.01")
    rows = []
    analytic = _outcome_of_plan(default_request(optimizer="analytic"), config)
    ratio = analytic.peak_acceleration / reference
    rows.append(["analytic (closed form)", *[fmt(r, 5) for r in ratio], fmt(ratio.max(), 5), "-"])
    for budget in (PAPER_BUDGET, LARGE_BUDGET):
        for seeded, separable in ((True, True), (False, False), (False, True)):
            outcomes = run_ours("rtppso", budget, seeds, seeded, separable)
            ratios = np.array([o.peak_acceleration / reference for o in outcomes])
            within = float(np.mean(np.all(ratios <= 1.01, axis=1)))
            kind = (
                "seeded (default)"
                if seeded
                else "unseeded, " + ("per-axis swarms" if separable else "one swarm")
            )
            label = f"rtppso {kind} {budget[0]}x{budget[1]}"
            rows.append(
                [
                    label,
                    *[_median_cell(ratios[:, axis], 5) for axis in range(ratios.shape[1])],
                    fmt(float(ratios.max()), 5),
                    f"{within:.0%}",
                ]
            )
    try:
        move = ruckig_move(config, DEFAULT_DURATION)
        ratio = move.peak_acceleration / reference
        rows.append(
            [
                f"ruckig min_duration=3 (T={move.duration:.3f})",
                *[fmt(r, 4) for r in ratio],
                fmt(ratio.max(), 4),
                "-",
            ]
        )
    except ImportError:
        rows.append(["ruckig not installed", "", "", "", "", "", ""])
    print_table(["method", "X", "Y", "Z", "Q", "max", "seeds all<=1.01"], rows)
    print()


# --------------------------------------------------------------------------- cycloidal


def section_cycloidal(seeds: int) -> None:
    """Fraction of seeds within 0.5 % of 8D/T^2 with the cycloidal profile, unseeded."""
    config = bench_config()
    reference = least_cycloidal_acceleration(DEFAULT_DURATION)
    a_max = np.array(config.max_acceleration)
    reference_max = float(np.max(reference / a_max))
    print("== Cycloidal, objective peak_accel_normalized (model fitness), unseeded ==")
    print(
        f"8D/T^2 = {np.array2string(reference, precision=5)}; normalised max = {reference_max:.5f}"
    )
    print("per-axis: every axis' peak |a_i| <= 1.005 * 8D_i/T^2;")
    print("norm-max: max_i a_i/amax_i <= 1.005 * max_i (8D_i/T^2)/amax_i (what the objective")
    print("          minimises; the other axes are only pulled by the 1e-3 mean tie-break)")
    print(f"ratio: max_i(a_i/amax_i) / normalised optimum, median [IQR] over {seeds} seeds")
    rows = []
    for separable, budget in itertools.product((False, True), ((30, 50), PAPER_BUDGET)):
        for method in OUR_OPTIMIZERS:
            outcomes = run_ours(method, budget, seeds, False, separable, profile="cycloidal")
            per_axis = np.array([o.peak_acceleration / reference for o in outcomes])
            normalised = np.array([np.max(o.peak_acceleration / a_max) for o in outcomes])
            normalised_ratio = normalised / reference_max
            rows.append(
                [
                    "per-axis swarms" if separable else "one swarm (paper)",
                    f"{budget[0]}x{budget[1]}",
                    method,
                    f"{np.mean(np.all(per_axis <= 1 + WITHIN, axis=1)):.0%}",
                    f"{np.mean(normalised_ratio <= 1 + WITHIN):.0%}",
                    _median_cell(normalised_ratio, 5),
                    _median_cell(np.max(per_axis, axis=1), 4),
                ]
            )
    print_table(
        [
            "search",
            "budget",
            "optimizer",
            "per-axis",
            "norm-max",
            "ratio (norm-max)",
            "worst axis ratio",
        ],
        rows,
    )
    print("target: >= 95 % at 30x50 (7x9 reported as it is)")
    print()


# --------------------------------------------------------------------------- tables 1 and 2


Metric = Callable[[Outcome], float]


def _compare_rtppso_pso(
    results: dict[str, list[Outcome]], metric: Metric, label: str, budget: tuple[int, int]
) -> list[str]:
    """Plain sentences on whether each RTPPSO reading beats plain PSO (lower is better)."""
    lines = []
    pso = np.array([metric(o) for o in results["pso"]])
    for reading in ("rtppso", "rtppso_literal"):
        ours = np.array([metric(o) for o in results[reading]])
        p_value = mann_whitney_p(ours, pso)
        median_ours, median_pso = float(np.median(ours)), float(np.median(pso))
        verdict = (
            "better than" if median_ours < median_pso and p_value < 0.05 else "NOT better than"
        )
        lines.append(
            f"  {budget[0]}x{budget[1]} {label}: {reading} is {verdict} plain PSO "
            f"(median {fmt(median_ours, 5)} vs {fmt(median_pso, 5)}, "
            f"Mann-Whitney p = {p_value:.2g})"
        )
    return lines


def impact_table(seeds: int, objective: str, plot_dir: Path | None = None) -> None:
    """Table 1 analogue: peak jerk before (baseline) and after, for every method."""
    config = bench_config()
    j_max = np.array(config.max_jerk)
    request = default_request(objective=objective)
    before = baseline_outcome(request, config)
    jerk_floor = least_jerk(DEFAULT_DURATION)

    def raw(outcome: Outcome) -> float:  # mean over axes, mixed m/s^3 and rad/s^3, as the paper
        return float(np.mean(outcome.peak_jerk))

    def normalised(outcome: Outcome) -> float:  # largest j_i/jmax_i: the peak_jerk objective
        return float(np.max(outcome.peak_jerk / j_max))

    print(f"== Table 1 analogue: impact (peak jerk), scurve, T = 3 s, objective {objective} ==")
    print("raw = mean over axes of peak |j| (m/s^3 for X, Y, Z and rad/s^3 for Q, mixed as the")
    print("paper mixes its axes in deg/s^3); norm = max_i |j_i|/jmax_i. Before = the one-third-")
    print("rule baseline. Cells: median [IQR] over seeds; reduction = 1 - median after / before.")
    print(
        f"closed-form floor 32D/T^3: raw {fmt(float(np.mean(jerk_floor)), 5)}, "
        f"norm {fmt(float(np.max(jerk_floor / j_max)), 5)}"
    )
    rows: list[list[str]] = []
    sentences: list[str] = []
    boxes: list[tuple[str, list[float]]] = []

    def add(label: str, outcomes: list[Outcome]) -> None:
        raw_after = [raw(o) for o in outcomes]
        norm_after = [normalised(o) for o in outcomes]
        boxes.append((label, norm_after))
        rows.append(
            [
                label,
                fmt(raw(before), 5),
                _median_cell(raw_after, 5),
                f"{1 - np.median(raw_after) / raw(before):.2%}",
                fmt(normalised(before), 5),
                _median_cell(norm_after, 5),
                f"{1 - np.median(norm_after) / normalised(before):.2%}",
                _fallbacks(outcomes),
            ]
        )

    add(
        "analytic (closed form)",
        [_outcome_of_plan(default_request(optimizer="analytic", objective=objective), config)],
    )
    for budget in (PAPER_BUDGET, LARGE_BUDGET):
        results = {
            method: run_ours(method, budget, seeds, False, objective=objective)
            for method in OUR_OPTIMIZERS
        }
        for method in OUR_OPTIMIZERS:
            add(f"{method} {budget[0]}x{budget[1]}", results[method])
        swarm = run_pyswarms(budget, seeds, objective=objective)
        if swarm is not None:
            add(f"pyswarms GlobalBestPSO {budget[0]}x{budget[1]}", swarm)
        add(
            f"rtppso seeded (default) {budget[0]}x{budget[1]}",
            run_ours("rtppso", budget, seeds, True, True, objective=objective),
        )
        sentences += _compare_rtppso_pso(results, normalised, "norm impact", budget)
    with contextlib.suppress(ImportError):
        add("ruckig min_duration=3", [_ruckig_outcome(config, DEFAULT_DURATION)])
    print_table(
        [
            "method",
            "raw before",
            "raw after",
            "reduction",
            "norm before",
            "norm after",
            "reduction",
            "fell back",
        ],
        rows,
    )
    if plot_dir is not None:
        from arm_traj_planner.plots import plot_boxes

        path = plot_boxes(
            plot_dir / f"table1_{objective}.png",
            boxes,
            "impact after: max_i peak |j_i| / j_max_i (lower is smoother)",
            f"Table 1 analogue over {seeds} seeds: impact (peak jerk), objective {objective}",
            [
                ("before (baseline)", normalised(before)),
                ("floor 32D/T^3", float(np.max(jerk_floor / j_max))),
            ],
        )
        print(f"plot: {path}")
    if objective != "peak_jerk":
        print(f"  jerk is not the objective here ({objective}): a LOWER jerk means the optimiser")
        print("  stopped FURTHER from the peak-|a| optimum, which runs at the jerk limit, so the")
        print("  comparisons below are about a side effect, not about optimisation quality.")
    print("\n".join(sentences))
    print()


def _ruckig_outcome(config: PlannerConfig, minimum_duration: float | None) -> Outcome:
    move = ruckig_move(config, minimum_duration)
    return Outcome(
        move.peak_velocity, move.peak_acceleration, move.peak_jerk, move.duration, math.nan
    )


def time_table(seeds: int, plot_dir: Path | None = None) -> None:
    """Table 2 analogue: duration before (baseline, 2.5 s) and after, objective duration."""
    config = bench_config()
    fields = {"objective": "duration", "max_duration": TABLE2_MAX_DURATION}
    request = default_request(**fields)
    before = baseline_outcome(request, config)
    problem = build_problem(request, config)
    print(
        f"== Table 2 analogue: move time, scurve, objective duration, T in "
        f"[T_min = {problem.family.shortest:.4f} s, {TABLE2_MAX_DURATION} s] =="
    )
    print("Before = the baseline (one-third rule at max_duration). Cells: median [IQR] s.")
    rows: list[list[str]] = []
    sentences: list[str] = []
    boxes: list[tuple[str, list[float]]] = []

    def add(label: str, outcomes: list[Outcome]) -> None:
        after = [o.duration for o in outcomes]
        boxes.append((label, after))
        rows.append(
            [
                label,
                fmt(before.duration, 5),
                _median_cell(after, 5),
                f"{1 - np.median(after) / before.duration:.2%}",
                _median_cell([d / problem.family.shortest for d in after], 5),
                _fallbacks(outcomes),
            ]
        )

    add(
        "analytic (closed form)",
        [_outcome_of_plan(default_request(optimizer="analytic", **fields), config)],
    )
    for budget in (PAPER_BUDGET, LARGE_BUDGET):
        results = {
            method: run_ours(method, budget, seeds, False, **fields) for method in OUR_OPTIMIZERS
        }
        for method in OUR_OPTIMIZERS:
            add(f"{method} {budget[0]}x{budget[1]}", results[method])
        swarm = run_pyswarms(budget, seeds, **fields)
        if swarm is not None:
            add(f"pyswarms GlobalBestPSO {budget[0]}x{budget[1]}", swarm)
        add(
            f"rtppso seeded (default) {budget[0]}x{budget[1]}",
            run_ours("rtppso", budget, seeds, True, True, **fields),
        )
        sentences += _compare_rtppso_pso(results, lambda o: o.duration, "duration", budget)
    try:
        add("ruckig time-optimal (no min duration)", [_ruckig_outcome(config, None)])
        add(
            f"ruckig min_duration={TABLE2_MAX_DURATION}",
            [_ruckig_outcome(config, TABLE2_MAX_DURATION)],
        )
    except ImportError:
        pass
    print_table(["method", "before s", "after s", "reduction", "after / T_min", "fell back"], rows)
    if plot_dir is not None:
        from arm_traj_planner.plots import plot_boxes

        path = plot_boxes(
            plot_dir / "table2_duration.png",
            boxes,
            "move time after (s)",
            f"Table 2 analogue over {seeds} seeds: move time, objective duration",
            [("before (baseline)", before.duration), ("T_min", problem.family.shortest)],
        )
        print(f"plot: {path}")
    print("\n".join(sentences))
    print()


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--seeds", type=int, default=30)
    parser.add_argument("--sections", nargs="+", choices=SECTIONS, default=list(SECTIONS))
    parser.add_argument(
        "--plot", type=Path, default=None, metavar="DIR", help="Tables 1-2 as box plots (PNG)"
    )
    arguments = parser.parse_args(argv)
    began = time.perf_counter()
    for section in arguments.sections:
        if section == "quality":
            section_quality(arguments.seeds)
        elif section == "cycloidal":
            section_cycloidal(arguments.seeds)
        elif section == "table1":
            impact_table(arguments.seeds, "peak_jerk", arguments.plot)
        elif section == "table1_accel":
            impact_table(arguments.seeds, "peak_accel_normalized", arguments.plot)
        elif section == "table2":
            time_table(arguments.seeds, arguments.plot)
    print(f"(bench wall time {time.perf_counter() - began:.1f} s)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
