"""Issue 13: the portal move executed on the simulated arm, blended and stop-and-go.

Run it inside the project's environment (it starts sim node processes):

    ROS_DOMAIN_ID=17 bash scripts/run.sh python bench/blending_sim.py [--radius 0.03]

For stop-and-go and for the G2 blended portal move (plan() at a 3 s budget, seed 1), on a
sim node at 1 kHz with its payload (4 Hz, zeta 0.02 in config/sim.yaml):

- a trial through the sim's trial service (SimEvaluator, the same path as ``fitness: sim``):
  the measured residual vibration (the payload's free-decay amplitude after the move,
  measurement.residual_vibration), the RMS tracking error and the measured peak |a|;
- the move executed in real time (paced, /joint_states at 1 kHz): RMS and max joint error
  against the plan (bench/sim.py's real_time_tracking).

``--liquid`` (with ``--budget 4.5``: the shaper needs about 0.5 s per stop-and-go segment):
the shipped default planner (profile shaped, objective weighted) stopping at the corners,
blending them (blend_policy 'always') and choosing (blend_policy 'objective', the default).
"""

from __future__ import annotations

import argparse
import os
import sys
import threading
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import rclpy
from blending import PORTAL, path_request
from rclpy.executors import SingleThreadedExecutor
from sim import JOINTS, real_time_tracking, start_sim

from arm_traj_planner import config as cfg
from arm_traj_planner.planner import plan
from arm_traj_planner.sim_evaluator import SimEvaluator

SETTLE_S = 2.0


def trial(node, trajectory, name: str):
    sim = start_sim(name, ["physics_rate_hz:=1000.0"])
    evaluator = SimEvaluator(node, [name], JOINTS, 10.0, SETTLE_S, 100.0, 20.0)
    try:
        deadline = time.monotonic() + 60.0
        while not evaluator.channels[0].available():
            if time.monotonic() > deadline:
                raise RuntimeError("the sim did not come up")
            time.sleep(0.1)
        return evaluator([trajectory])[0]
    finally:
        evaluator.close()
        sim.stop()


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--radius", type=float, default=0.03)
    parser.add_argument("--budget", type=float, default=3.0)
    parser.add_argument(
        "--liquid",
        action="store_true",
        help="the shipped default planner (try --budget 4.5)",
    )
    arguments = parser.parse_args(argv)
    rclpy.init()
    node = rclpy.create_node("bench_blending_sim")
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    spin = threading.Thread(target=executor.spin, daemon=True)
    spin.start()
    print(f"machine: {os.cpu_count()} CPUs, ROS_DOMAIN_ID {os.environ.get('ROS_DOMAIN_ID')}")
    # Issue 3's S-curve planner, as bench/blending.py, blending wherever a radius is given;
    # --liquid: the shipped default (shaped, weighted; and with residual_vibration) at --budget,
    # stopping, blending (blend_policy 'always') and choosing ('objective', the default).
    paper = replace(cfg.paper_config(), blend_policy="always")
    shipped = cfg.PlannerConfig()
    rows: tuple[tuple[str, float, cfg.PlannerConfig, str], ...] = (
        ("stop-and-go", 0.0, paper, ""),
        ("G2 blended", arguments.radius, paper, ""),
    )
    if arguments.liquid:
        always = replace(shipped, blend_policy="always")
        rows = (
            ("dflt stop", 0.0, shipped, ""),
            ("dflt blend", arguments.radius, always, ""),
            ("dflt choice", arguments.radius, shipped, ""),
            ("resid. stop", 0.0, shipped, "residual_vibration"),
            ("resid. blend", arguments.radius, always, "residual_vibration"),
            ("resid. choice", arguments.radius, shipped, "residual_vibration"),
        )
    header = (
        f"{'row':<24}{'residual mm':>12}{'trial RMS err':>15}{'paced RMS err':>15}"
        f"{'paced max err':>15}  measured peak |a| x/y/z/q (planned)"
    )
    print(header)
    print("-" * len(header))
    try:
        for label, radius, config, objective in rows:
            request = path_request(PORTAL, radius, max_duration=arguments.budget, seed=1)
            if objective:
                request = replace(request, objective=objective)
            result = plan(request, config)
            if result.message.startswith("stopped"):
                label += ": stopped"
            trajectory = result.trajectory
            measurement = trial(node, trajectory, f"blend_trial_{int(radius * 1e3)}")
            rms, worst = real_time_tracking(node, trajectory)
            peaks = "/".join(f"{v:.3g}" for v in measurement.peak_acceleration)
            planned = "/".join(f"{v:.3g}" for v in np.asarray(trajectory.peak_acceleration))
            print(
                f"{label:<24}{1e3 * measurement.residual_vibration:>12.3g}"
                f"{1e3 * measurement.tracking_error:>15.4f}{1e3 * rms:>15.4f}"
                f"{1e3 * worst:>15.4f}  {peaks} ({planned})"
            )
        print(
            "errors in mm|mrad (joints); residual: the payload's free-decay amplitude after the "
            f"move ({SETTLE_S:g} s recorded); trial: the sim's trial service, paced: real time"
        )
    finally:
        executor.shutdown()
        spin.join(timeout=5.0)
        node.destroy_node()
        rclpy.shutdown()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
