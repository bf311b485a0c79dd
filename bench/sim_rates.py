"""Does 240 Hz physics rank candidates as 1 kHz does? (Why the shipped default is 240 Hz.)

Two sim nodes, at 240 Hz and at 1 kHz, in namespaces of their own. For each objective and
seed, a 7x9 ``fitness: sim`` plan of the default move runs in this process on the 240 Hz arm
(the shipped default), and every candidate it measured is measured again on the 1 kHz arm.
Printed per objective: the candidates' relative fitness difference 240 Hz vs 1 kHz (median,
90th percentile), the Spearman rank correlation, and the winner chosen at 240 Hz validated
at 1 kHz: its 1 kHz rank among the candidates and its 1 kHz fitness against the best 1 kHz
fitness among them (how much choosing at 240 Hz costs, judged at 1 kHz).

    bash scripts/run.sh python bench/sim_rates.py [--seeds 3]
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import threading
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

import rclpy
from rclpy.executors import SingleThreadedExecutor

from arm_traj_planner import config as cfg
from arm_traj_planner.bringup import Bringup, node_commands
from arm_traj_planner.objectives import Limits, Measurement, objective_value
from arm_traj_planner.planner import PlanRequest, plan
from arm_traj_planner.sim_evaluator import SimEvaluator

START = [0.1, 0.1, 0.05, 0.0]
GOAL = [0.4, 0.3, 0.15, 1.5708]
JOINTS = ["joint_x", "joint_y", "joint_z", "joint_q"]
RATES = {"rate_240": 240.0, "rate_1000": 1000.0}
OBJECTIVES = ("peak_accel_normalized", "residual_vibration")
LOGS = Path(tempfile.mkdtemp(prefix="bench_sim_rates_"))


class Capturing:
    """An Evaluator that forwards to another and keeps every trajectory and measurement."""

    def __init__(self, evaluator: SimEvaluator) -> None:
        self.evaluator = evaluator
        self.trajectories: list[Any] = []
        self.measurements: list[Measurement] = []

    def __call__(self, trajectories: Sequence[Any]) -> list[Measurement]:
        measured = self.evaluator(trajectories)
        self.trajectories += list(trajectories)
        self.measurements += measured
        return measured


def spearman(a: np.ndarray, b: np.ndarray) -> float:
    """Rank correlation (ties broken by order; the fitness values here are continuous)."""
    rank_a, rank_b = np.argsort(np.argsort(a)), np.argsort(np.argsort(b))
    return float(np.corrcoef(rank_a, rank_b)[0, 1])


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    parser.add_argument("--seeds", type=int, default=3)
    arguments = parser.parse_args()
    rclpy.init()
    node = rclpy.create_node("bench_sim_rates")
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    spin = threading.Thread(target=executor.spin, daemon=True)
    spin.start()
    sims = Bringup()
    for namespace, rate in RATES.items():
        _, command = node_commands(sims=1, sim_overrides=[f"physics_rate_hz:={rate}"])[1]
        sims.start(namespace, [*command, "-r", f"__ns:=/{namespace}"], log_dir=LOGS)
    # A parent node each: an evaluator's channel nodes are named after their parent.
    parents = {namespace: rclpy.create_node(f"bench_{namespace}") for namespace in RATES}
    evaluators = {
        namespace: SimEvaluator(parent, [namespace], JOINTS, 5.0, 1.0, 100.0, 20.0)
        for namespace, parent in parents.items()
    }
    config = cfg.PlannerConfig()
    limits = Limits(
        np.asarray(config.max_velocity),
        np.asarray(config.max_acceleration),
        np.asarray(config.max_jerk),
        config.max_duration,
    )
    try:
        deadline = time.monotonic() + 60.0
        while not all(e.channels[0].available() for e in evaluators.values()):
            assert time.monotonic() < deadline, f"the sims did not come up: {sims.failed()}"
            time.sleep(0.1)
        print(
            f"# 7x9 fitness-sim plans at 240 Hz, seeds 1..{arguments.seeds}; "
            "their candidates again at 1 kHz"
        )
        for objective in OBJECTIVES:
            differences, correlations, ranks, costs, count = [], [], [], [], 0
            for seed in range(1, arguments.seeds + 1):
                capture = Capturing(evaluators["rate_240"])
                request = PlanRequest(
                    start=START, goal=GOAL, fitness="sim", objective=objective, seed=seed
                )
                plan(request, config, evaluator=capture)
                at_1k = evaluators["rate_1000"](capture.trajectories)
                f240 = np.array(
                    [objective_value(objective, m, limits) for m in capture.measurements]
                )
                f1k = np.array([objective_value(objective, m, limits) for m in at_1k])
                count += f240.size
                differences += list(np.abs(f240 - f1k) / np.abs(f1k))
                correlations.append(spearman(f240, f1k))
                winner = int(np.argmin(f240))
                ranks.append(int(np.sum(f1k < f1k[winner])) + 1)
                costs.append(f1k[winner] / np.min(f1k) - 1.0)
            print(
                f"{objective:22s}: {count} candidates; |f240 - f1k| / f1k median "
                f"{100 * np.median(differences):.1f} %, 90th pct "
                f"{100 * np.percentile(differences, 90):.1f} %; Spearman "
                f"{', '.join(f'{c:.3f}' for c in correlations)}; 240 Hz winner at 1 kHz: rank "
                f"{', '.join(map(str, ranks))}, {', '.join(f'+{100 * c:.2f} %' for c in costs)} "
                "over the 1 kHz best"
            )
    finally:
        for evaluator in evaluators.values():
            evaluator.close()
        for parent in parents.values():
            parent.destroy_node()
        sims.stop()
        executor.shutdown()
        spin.join(timeout=5.0)
        node.destroy_node()
        rclpy.shutdown()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
