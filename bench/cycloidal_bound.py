"""Cycloidal plans against their family's closed-form optimum (issue 10).

For random joint moves in the workspace (T = max_duration = 3 s) the planner's cycloidal peak
|a| of every axis is compared with the closed form c = min(1/2, 1 - D/(v_max T)),
a = 2D / ((1 - c) c T^2) (profiles.cycloidal_least_peak_acceleration). Prints, per limit set
and optimizer: feasible cases, infeasible ones, the cases where some axis ends more than 1 %
above the closed form (should be 0) and the worst ratio. Limits are the defaults, or each of
v, a, j scaled by its own factor drawn from 0.2-2x per move.

    PYTHONPATH=. .venv/bin/python bench/cycloidal_bound.py --moves 600 --scaled-moves 270
"""

from __future__ import annotations

import argparse

import numpy as np

from arm_traj_planner import config as cfg
from arm_traj_planner.planner import Infeasible, PlanRequest, plan
from arm_traj_planner.profiles import ProfileError, cycloidal_least_peak_acceleration

OVER = 1.01


def run(moves: int, scaled: bool, optimizer: str, seed: int) -> tuple[int, int, int, float]:
    rng = np.random.default_rng(seed)
    base = cfg.PlannerConfig()
    feasible = infeasible = over = 0
    worst = 1.0
    for index in range(moves):
        scales = rng.uniform(0.2, 2.0, 3) if scaled else np.ones(3)
        config = cfg.build_config(
            {
                **base.values(),
                "max_velocity": tuple(np.array(base.max_velocity) * scales[0]),
                "max_acceleration": tuple(np.array(base.max_acceleration) * scales[1]),
                "max_jerk": tuple(np.array(base.max_jerk) * scales[2]),
                "profile": "cycloidal",
                "optimizer": optimizer,
            }
        )
        low, high = np.array(config.position_min), np.array(config.position_max)
        start, goal = rng.uniform(low, high), rng.uniform(low, high)
        try:
            result = plan(PlanRequest(start=list(start), goal=list(goal), seed=index + 1), config)
        except Infeasible:
            infeasible += 1
            continue
        feasible += 1
        ratios = []
        for axis in range(4):
            distance = abs(goal[axis] - start[axis])
            try:
                bound = cycloidal_least_peak_acceleration(
                    distance, result.duration, config.max_velocity[axis]
                )
            except ProfileError:
                bound = np.inf
            if bound > 0.0:
                ratios.append(result.peak_acceleration[axis] / bound)
        ratio = max(ratios)
        worst = max(worst, ratio)
        over += ratio > OVER
    return feasible, infeasible, over, worst


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--moves", type=int, default=600, help="moves with the default limits")
    parser.add_argument("--scaled-moves", type=int, default=270, help="moves, scaled limits")
    parser.add_argument("--seed", type=int, default=0)
    arguments = parser.parse_args()
    print(
        f"{'limits':>8} {'optimizer':>9} {'feasible':>8} {'infeasible':>10} "
        f"{'over 1%':>7} {'worst':>6}"
    )
    for scaled, moves in ((False, arguments.moves), (True, arguments.scaled_moves)):
        for optimizer in ("rtppso", "none"):
            feasible, infeasible, over, worst = run(moves, scaled, optimizer, arguments.seed)
            name = "0.2-2x" if scaled else "default"
            print(
                f"{name:>8} {optimizer:>9} {feasible:>8} {infeasible:>10} {over:>7} {worst:>6.3f}"
            )
    print("optimizer none = the un-optimised baseline (one-third rule), for scale.")


if __name__ == "__main__":
    main()
