"""`make demo`: bring up the planner and the simulated arm, plan and execute the paper-style
move (0.1, 0.1, 0.05, 0) -> (0.4, 0.3, 0.15, pi/2) within 3 s, wait until /joint_states reach
the goal, print a table and stop everything. Exits non-zero when anything failed."""

from __future__ import annotations

import math
import sys
import time
from collections.abc import Sequence

import rclpy

from .bringup import launch
from .client import PlannerClient
from .config import PARAMETER_BY_NAME
from .report import summary_table

START = (0.1, 0.1, 0.05, 0.0)
GOAL = (0.4, 0.3, 0.15, math.pi / 2)
GOAL_TOLERANCE = 1e-3  # m / rad: what the servo must reach at rest
STARTUP_TIMEOUT_S = 60.0
SETTLE_S = 0.5  # s after the planned end before the final error is read


def run(optimizer: str = "rtppso", seed: int = 1) -> int:
    with launch() as bringup:
        rclpy.init()
        client = PlannerClient("demo_client")
        try:
            if not client.wait_ready(STARTUP_TIMEOUT_S):
                print(f"demo: nodes not ready after {STARTUP_TIMEOUT_S} s: {bringup.failed()}")
                return 1
            reset = client.reset(START)
            if not reset.success:
                print(f"demo: reset failed: {reset.message}")
                return 1
            began = time.monotonic()
            response = client.plan(
                start=list(START), goal=list(GOAL), optimizer=optimizer, seed=seed, execute=True
            )
            if response.error_code != 0:
                print(f"demo: planning failed ({response.error_code}): {response.message}")
                return 1
            reached = client.wait_for_positions(
                GOAL, GOAL_TOLERANCE, timeout=response.duration + 10.0
            )
            elapsed = time.monotonic() - began
            # Judge the final error once the move is over and the servo has settled.
            time.sleep(max(0.0, response.duration + SETTLE_S - (time.monotonic() - began)))
            if reached is not None:
                reached = client.positions or reached
            print()
            print(
                f"move {START} -> {tuple(round(v, 4) for v in GOAL)} with {optimizer}, seed {seed}"
            )
            print(
                summary_table(
                    list(response.trajectory.joint_names),
                    response.duration,
                    response.peak_velocity,
                    response.peak_acceleration,
                    response.peak_jerk,
                    (
                        PARAMETER_BY_NAME["max_velocity"].default,
                        PARAMETER_BY_NAME["max_acceleration"].default,
                        PARAMETER_BY_NAME["max_jerk"].default,
                    ),
                )
            )
            print(
                f"fitness {response.fitness:.5g} vs baseline {response.baseline_fitness:.5g} "
                f"(peak |a|/a_max + tie-break), {response.evaluations} evaluations, "
                f"planned in {1000 * response.planning_time:.1f} ms, "
                f"{len(response.trajectory.points)} trajectory points"
            )
            if reached is None:
                print(f"demo: FAILED: /joint_states did not reach the goal: {client.positions}")
                return 1
            error = max(abs(p - g) for p, g in zip(reached, GOAL, strict=True))
            if error > GOAL_TOLERANCE:
                print(f"demo: FAILED: the arm drifted from the goal after reaching it: {error:.2e}")
                return 1
            print(
                f"arm within {GOAL_TOLERANCE:g} of the goal {elapsed:.2f} s after the request; "
                f"{SETTLE_S:g} s after the planned end the largest joint error is {error:.2e} "
                "(m or rad); demo OK"
            )
            return 0
        finally:
            client.close()
            rclpy.shutdown()


def main(argv: Sequence[str] | None = None) -> int:
    return run()


if __name__ == "__main__":
    sys.exit(main())
