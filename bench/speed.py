"""How fast is planning? Core plan() time, candidate evaluation, and the ROS service round trip.

Every figure is also given as a ratio to Ruckig's calculate() of the same move (same limits,
minimum_duration = 3 s), timed in the same run, so the numbers carry over between machines.

* core: wall time of plan() (RTPPSO, scurve, default move) at 7 x 9 and at 30 x 100; beside
  it the optimiser loop alone (minimize()) on the fitness plan() builds, once with the batch
  path (JointMoveFamily.fitness_function) and once with the object path (decode every
  candidate: reference_fitness_function), so one sees what each costs.
* candidate evaluation: the fitness function alone, per candidate, in batches of 7 and 30.
* service: p50 / p95 round trip of a 7 x 9 plan through the planner node
  (arm_traj_planner.bringup.launch + client.PlannerClient); needs the ROS environment:

      bash scripts/run.sh python bench/speed.py

  Outside it (rclpy or the interfaces not importable) that part is skipped with a note.

Targets (issue 3): service p50 <= 20 ms at 7 x 9, 30 x 100 core <= 50 ms, candidate
evaluation <= 50 us.

Usage::

    .venv/bin/python bench/speed.py [--repeats 30] [--service-calls 100] [--no-service]
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from common import (
    DEFAULT_DURATION,
    DEFAULT_GOAL,
    DEFAULT_START,
    LARGE_BUDGET,
    PAPER_BUDGET,
    FitnessFunction,
    Problem,
    bench_config,
    build_problem,
    default_request,
    print_table,
    run_plan,
    time_ruckig_calculate,
)

from arm_traj_planner.config import PlannerConfig
from arm_traj_planner.optimizers import minimize
from arm_traj_planner.planner import ResultCode

TARGET_SERVICE_P50 = 0.020  # s
TARGET_LARGE_CORE = 0.050  # s
TARGET_CANDIDATE = 50e-6  # s


def median_time(action: Callable[[int], object], repeats: int) -> float:
    """Median wall time (s) of ``action(i)`` over ``repeats`` calls (after one warm-up)."""
    action(0)
    times = []
    for index in range(repeats):
        began = time.perf_counter()
        action(index + 1)
        times.append(time.perf_counter() - began)
    return float(np.median(times))


def optimiser_loop(
    problem: Problem, fitness: FitnessFunction, config: PlannerConfig, seed: int
) -> None:
    """minimize() as plan() calls it for RTPPSO with both seeds (closed form, baseline)."""
    family = problem.family
    seeds = [x for x in (family.analytic_x(problem.objective), family.default_x()) if x is not None]
    minimize(
        fitness,
        family.bounds,
        method="rtppso",
        rng=np.random.default_rng(seed),
        budget=(config.optimizer_particles, config.optimizer_iterations),
        x0=np.array(seeds),
        options={
            "w_min": config.rtppso_w_min,
            "w_max": config.rtppso_w_max,
            "alpha": config.rtppso_alpha,
            "beta": config.rtppso_beta,
        },
    )


def ms(seconds: float) -> str:
    return f"{seconds * 1e3:.3f} ms"


def us(seconds: float) -> str:
    return f"{seconds * 1e6:.2f} us"


def verdict(value: float, target: float) -> str:
    return "meets" if value <= target else "MISSES"


def core_and_candidates(repeats: int, ruckig_time: float | None) -> None:
    """Core plan() times and per-candidate evaluation times, printed as a table."""

    def ratio(seconds: float) -> str:
        return f"{seconds / ruckig_time:.0f}x" if ruckig_time else "-"

    rows = []
    for budget in (PAPER_BUDGET, LARGE_BUDGET):
        config = bench_config(budget)
        label = f"{budget[0]}x{budget[1]}"
        plan_time = median_time(
            lambda seed, config=config: run_plan(default_request(seed=seed + 1), config), repeats
        )
        problem = build_problem(default_request(), config)
        batch_loop = median_time(
            lambda seed, p=problem, c=config: optimiser_loop(p, p.fitness, c, seed + 1), repeats
        )
        object_loop = median_time(
            lambda seed, p=problem, c=config: optimiser_loop(p, p.reference_fitness, c, seed + 1),
            max(3, repeats // 5),
        )
        target = (
            f"target 50 ms: {verdict(plan_time, TARGET_LARGE_CORE)}"
            if budget == LARGE_BUDGET
            else ""
        )
        rows.append([f"plan() rtppso {label}", ms(plan_time), ratio(plan_time), target])
        rows.append(
            [f"  minimize() loop, batch fitness {label}", ms(batch_loop), ratio(batch_loop), ""]
        )
        rows.append(
            [f"  minimize() loop, object fitness {label}", ms(object_loop), ratio(object_loop), ""]
        )
    problem = build_problem(default_request(), bench_config())
    rng = np.random.default_rng(7)
    bounds = problem.bounds
    for batch in (7, 30):
        candidates = bounds[:, 0] + rng.random((batch, bounds.shape[0])) * (
            bounds[:, 1] - bounds[:, 0]
        )
        fast = median_time(lambda _i, c=candidates: problem.fitness(c), 20 * repeats) / batch
        slow = median_time(lambda _i, c=candidates: problem.reference_fitness(c), repeats) / batch
        same = np.array_equal(problem.fitness(candidates), problem.reference_fitness(candidates))
        rows.append(
            [
                f"candidate eval, batch path, batches of {batch}",
                us(fast),
                ratio(fast),
                f"target 50 us: {verdict(fast, TARGET_CANDIDATE)}",
            ]
        )
        rows.append(
            [
                f"candidate eval, object path, batches of {batch}",
                us(slow),
                ratio(slow),
                f"values identical to batch path: {same}",
            ]
        )
    print_table(["what", "median", "/ ruckig calculate()", "note"], rows)


def service_round_trip(calls: int, ruckig_time: float | None) -> None:
    """p50/p95 of a 7 x 9 plan through the planner node, or a note why it is skipped."""
    try:
        import rclpy

        from arm_traj_planner.bringup import launch
        from arm_traj_planner.client import PlannerClient
    except ImportError as error:
        print(f"service round trip: skipped, ROS is not importable here ({error}); run")
        print("  bash scripts/run.sh python bench/speed.py")
        return
    with tempfile.TemporaryDirectory(prefix="speed_bench_") as log_dir:
        bringup = launch(log_dir=Path(log_dir))
        try:
            with PlannerClient("speed_bench_client") as client:
                if not client.wait_ready(timeout=60.0, need_sim=False):
                    print(f"service round trip: the planner did not come up (logs: {log_dir})")
                    return
                fields = {
                    "start": list(DEFAULT_START),
                    "goal": list(DEFAULT_GOAL),
                    "max_duration": DEFAULT_DURATION,
                    "optimizer": "rtppso",
                }
                for seed in range(1, 6):  # warm-up: first calls pay for imports and discovery
                    client.plan(seed=seed, **fields)
                round_trips, server_times = [], []
                for seed in range(calls):
                    began = time.perf_counter()
                    response = client.plan(seed=seed + 10, **fields)
                    round_trips.append(time.perf_counter() - began)
                    if response.error_code != ResultCode.SUCCESS:
                        print(f"service call failed: {response.error_code} {response.message}")
                        return
                    server_times.append(response.planning_time)
        finally:
            bringup.stop()
            if rclpy.ok():
                rclpy.shutdown()
    p50, p95 = np.percentile(round_trips, [50, 95])
    server = float(np.median(server_times))

    def ratio(seconds: float) -> str:
        return f"{seconds / ruckig_time:.0f}x" if ruckig_time else "-"

    print_table(
        ["service plan_trajectory, rtppso 7x9", "time", "/ ruckig calculate()", "note"],
        [
            [
                "round trip p50",
                ms(p50),
                ratio(p50),
                f"target 20 ms: {verdict(p50, TARGET_SERVICE_P50)}",
            ],
            ["round trip p95", ms(p95), ratio(p95), ""],
            ["planning_time in the node (median)", ms(server), ratio(server), f"{calls} calls"],
        ],
    )


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--repeats", type=int, default=30, help="timed calls per figure")
    parser.add_argument("--service-calls", type=int, default=100)
    parser.add_argument("--no-service", action="store_true", help="skip the ROS round trip")
    arguments = parser.parse_args(argv)
    try:
        ruckig_time: float | None = time_ruckig_calculate(bench_config(), DEFAULT_DURATION, 2000)
        print(
            "reference: ruckig calculate() of the default move (min_duration 3 s): "
            f"{us(ruckig_time)}"
        )
    except ImportError:
        ruckig_time = None
        print("ruckig not installed (requirements/bench.txt): no ratios")
    core_and_candidates(arguments.repeats, ruckig_time)
    print()
    if arguments.no_service:
        print("service round trip: skipped (--no-service)")
    else:
        service_round_trip(arguments.service_calls, ruckig_time)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
