"""The optimize_trajectory action on the simulated arm: feedback rate and cancel latency.

Brings up the planner (with ``--particles`` x ``--iterations``, default the issue's 30 x 100)
and one simulated arm, sends a ``fitness: sim`` goal for the default move, lets it run
``--cancel-after`` iterations, cancels it, and prints:

* the feedback rate (messages per second; one per optimiser iteration) and the time per
  iteration, i.e. per ``particles`` trials;
* the cancel latency: s from sending the cancel to the result (the best plan so far);
* that the result is cancelled, limit-checked (peaks within the limits) and was not executed.

The same run's per-trial time is the reference: the latency is also given in trials (a cancel
waits at most for the trial in flight). The machine is shared: say so when quoting figures.

    PYTHONPATH=. .venv/bin/python bench/action.py [--particles 30 --iterations 100 --repeat 3]
"""

from __future__ import annotations

import argparse
import statistics
import sys
import threading
import time
from collections.abc import Sequence

import numpy as np


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--particles", type=int, default=30)
    parser.add_argument("--iterations", type=int, default=100)
    parser.add_argument("--cancel-after", type=int, default=3, help="iterations before cancel")
    parser.add_argument("--repeat", type=int, default=3, help="goals sent and cancelled")
    arguments = parser.parse_args(argv)

    import rclpy
    from arm_traj_interfaces.action import OptimizeTrajectory
    from rclpy.signals import SignalHandlerOptions

    from arm_traj_planner.bringup import launch
    from arm_traj_planner.call import OptimizeCaller
    from arm_traj_planner.client import PlannerClient
    from arm_traj_planner.config import PARAMETER_BY_NAME

    a_max = np.array(PARAMETER_BY_NAME["max_acceleration"].default)
    overrides = [
        f"optimizer_particles:={arguments.particles}",
        f"optimizer_iterations:={arguments.iterations}",
    ]
    with launch(planner_overrides=overrides) as bringup:
        rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
        client = PlannerClient("bench_action")
        try:
            caller = OptimizeCaller(client.node)
            if not client.wait_ready(60.0) or not caller.wait_for_server(30.0):
                print(f"nodes not ready: {bringup.failed()}")
                return 1
            latencies, rates, per_iteration = [], [], []
            for attempt in range(arguments.repeat):
                client.reset([0.1, 0.1, 0.05, 0.0])
                cancel_now = threading.Event()

                def on_feedback(feedback: object, cancel_now: threading.Event = cancel_now) -> None:
                    if feedback.iteration >= arguments.cancel_after:  # type: ignore[attr-defined]
                        cancel_now.set()

                goal = OptimizeTrajectory.Goal()
                goal.start = [0.1, 0.1, 0.05, 0.0]
                goal.goal = [0.4, 0.3, 0.15, 1.5708]
                goal.fitness = "sim"
                goal.objective = "residual_vibration"
                goal.seed = attempt + 1
                goal.execute = True
                began = time.monotonic()
                outcome = caller.run(goal, 3600.0, on_feedback=on_feedback, cancel_when=cancel_now)
                result = outcome.result
                if result is None or outcome.cancel_latency is None:
                    print(f"attempt {attempt}: no result after the cancel")
                    return 1
                stamps = [stamp for stamp, _ in outcome.feedback]
                gaps = np.diff(stamps) if len(stamps) > 1 else np.array([math_nan()])
                latencies.append(outcome.cancel_latency)
                rates.append(1.0 / float(np.mean(gaps)))
                per_iteration.append(float(np.mean(gaps)))
                within = bool(np.all(np.array(result.peak_acceleration) <= a_max * (1 + 1e-9)))
                print(
                    f"attempt {attempt + 1}: {len(stamps)} feedback messages in "
                    f"{stamps[-1] - began:.2f} s since the goal, one per "
                    f"{np.mean(gaps):.3f} s ({arguments.particles} trials, "
                    f"{np.mean(gaps) / arguments.particles * 1e3:.1f} ms per trial); cancel -> "
                    f"result {outcome.cancel_latency:.3f} s; cancelled {result.cancelled}, "
                    f"{result.evaluations} evaluations, fitness {result.fitness:.4g} "
                    f"(baseline {result.baseline_fitness:.4g}), peaks within limits {within}, "
                    f"{len(result.trajectory.points)} points; message: {result.message}"
                )
            trial = statistics.median(per_iteration) / arguments.particles
            print(
                f"\n{arguments.particles}x{arguments.iterations} fitness: sim, "
                f"{arguments.repeat} cancels: cancel -> best-so-far result median "
                f"{statistics.median(latencies):.3f} s (max {max(latencies):.3f} s) = "
                f"{statistics.median(latencies) / trial:.1f} trials of this run; feedback "
                f"{statistics.median(rates):.2f} Hz (one per iteration of "
                f"{arguments.particles} trials)"
            )
            return 0
        finally:
            client.close()
            rclpy.try_shutdown()


def math_nan() -> float:
    return float("nan")


if __name__ == "__main__":
    sys.exit(main())
