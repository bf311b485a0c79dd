"""How often RTPPSO's adaptive weights are active in the planner's swarms (issue 10).

Plans the README's joint move with ``rtppso`` for many seeds and records every velocity update:
the share of iterations whose swarm mixes feasible and penalised particles, and among those the
share where w is frozen (the same w for every feasible particle, to 1e-6) - what happened when
penalties entered f_min and f_avg. ``--penalties-in-mean`` restores that for comparison.

    PYTHONPATH=. .venv/bin/python bench/rtppso_weights.py --seeds 50
"""

from __future__ import annotations

import argparse

import numpy as np

from arm_traj_planner import optimizers
from arm_traj_planner.config import PlannerConfig
from arm_traj_planner.objectives import INFEASIBLE_OFFSET
from arm_traj_planner.planner import PlanRequest, plan

START = [0.1, 0.1, 0.05, 0.0]
GOAL = [0.4, 0.3, 0.15, 1.5708]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--seeds", type=int, default=50)
    parser.add_argument("--penalties-in-mean", action="store_true")
    arguments = parser.parse_args()
    seen: list[tuple[np.ndarray, np.ndarray]] = []
    original = optimizers.RTPPSO._next_velocity

    def recording(self: optimizers.RTPPSO, fitness: np.ndarray) -> np.ndarray:
        if arguments.penalties_in_mean:
            self.penalized_from = float("inf")
        velocity = original(self, fitness)
        assert self.last_coefficients is not None
        seen.append((fitness.copy(), self.last_coefficients[0].copy()))
        return velocity

    optimizers.RTPPSO._next_velocity = recording  # type: ignore[method-assign]
    for profile in ("scurve", "cycloidal"):
        for separable in (True, False):
            seen.clear()
            config = PlannerConfig(optimizer_separable=separable)
            for seed in range(1, arguments.seeds + 1):
                plan(PlanRequest(start=START, goal=GOAL, profile=profile, seed=seed), config)
            mixed = frozen = 0
            for fitness, w in seen:
                feasible = fitness < INFEASIBLE_OFFSET
                if feasible.all() or not feasible.any():
                    continue
                mixed += 1
                frozen += bool(np.ptp(w[feasible]) < 1e-6)
            print(
                f"{profile:>9} separable={separable!s:5} updates {len(seen):5}  mixed "
                f"{mixed / len(seen):6.1%}  of which w frozen {frozen / max(mixed, 1):6.1%}"
            )


if __name__ == "__main__":
    main()
