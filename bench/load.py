"""Issue 6: many clients at once on one planner node, through DDS (loopback only).

    bash scripts/run.sh python bench/load.py [--clients 8] [--requests 100] [--sims 0]

Brings up the planner (``arm_traj_planner.bringup.launch``; no simulated arm by default, as
``fitness: model`` needs none), then runs ``--clients`` threads at once, each with its own
:class:`~arm_traj_planner.client.PlannerClient` (its own rclpy node and spin thread), each
sending ``--requests`` requests back to back: random valid default-like moves (joint motion,
every other field left at the planner's parameters: scurve, rtppso with the paper budget 7 x 9,
fitness model, 3 s), a distinct seed per request.

Counted per request: a *failure* is a response with error_code != SUCCESS or a trajectory that
does not start at the request's start and end at the request's own goal (a mixed-up response);
a *lost* response is one that has not arrived within ``--timeout`` s. Printed: those counts,
latency p50 / p95 / max (request sent -> response received, as the client sees it), the
planner's own planning_time p50, throughput, run time.

``test/test_load.py`` loads this file by path and runs :func:`run_load` smaller.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import threading
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from arm_traj_planner.planner import ResultCode

#: Tool-free joint positions well inside the limits (m, m, m, rad): every move between two of
#: them fits the default 3 s budget with the default limits.
LOW = np.array([0.02, 0.02, 0.02, -3.0])
HIGH = np.array([0.58, 0.58, 0.28, 3.0])
END_TOLERANCE = 1e-12  # the planner ends exactly at the goal (float64 in the message)
JOINT_NAMES = ("joint_x", "joint_y", "joint_z", "joint_q")


@dataclass
class LoadResult:
    """Everything a load run measured."""

    clients: int
    requests_per_client: int
    elapsed: float = 0.0
    latencies: list[float] = field(default_factory=list)  # s, answered requests only
    planning_times: list[float] = field(default_factory=list)  # s, the planner's own figure
    failures: list[str] = field(default_factory=list)
    lost: list[str] = field(default_factory=list)

    @property
    def sent(self) -> int:
        return self.clients * self.requests_per_client

    @property
    def answered(self) -> int:
        return len(self.latencies)

    def summary(self) -> str:
        lines = [
            f"{self.clients} clients x {self.requests_per_client} requests = {self.sent} sent, "
            f"{self.answered} answered, {len(self.failures)} failures, {len(self.lost)} lost",
        ]
        if self.latencies:
            latency = np.array(self.latencies) * 1e3
            planning = np.array(self.planning_times) * 1e3
            lines.append(
                f"latency (ms): p50 {np.percentile(latency, 50):.1f}, "
                f"p95 {np.percentile(latency, 95):.1f}, max {latency.max():.1f}; "
                f"planner's planning_time p50 {np.percentile(planning, 50):.1f} ms"
            )
        lines.append(
            f"run time {self.elapsed:.2f} s, throughput {self.answered / self.elapsed:.1f} "
            "responses/s"
        )
        lines += [f"  failure: {text}" for text in self.failures[:10]]
        lines += [f"  lost: {text}" for text in self.lost[:10]]
        return "\n".join(lines)


def random_move(rng: np.random.Generator) -> tuple[list[float], list[float]]:
    start = rng.uniform(LOW, HIGH)
    goal = rng.uniform(LOW, HIGH)
    return [float(v) for v in start], [float(v) for v in goal]


def _ends(response) -> tuple[np.ndarray, np.ndarray] | None:
    """(first, last) positions of the response's trajectory in JOINT_NAMES order."""
    trajectory = response.trajectory
    if not trajectory.points or sorted(trajectory.joint_names) != sorted(JOINT_NAMES):
        return None
    order = [list(trajectory.joint_names).index(name) for name in JOINT_NAMES]
    first = np.asarray(trajectory.points[0].positions, dtype=float)[order]
    last = np.asarray(trajectory.points[-1].positions, dtype=float)[order]
    return first, last


def _client_worker(
    client,
    index: int,
    requests: int,
    seed: int,
    timeout: float,
    result: LoadResult,
    lock: threading.Lock,
    go: threading.Event,
) -> None:
    rng = np.random.default_rng([seed, index])
    go.wait()
    for number in range(requests):
        start, goal = random_move(rng)
        label = f"client {index} request {number} (start {start}, goal {goal})"
        sent = time.perf_counter()
        try:
            response = client.plan(
                timeout=timeout, start=start, goal=goal, seed=1 + index * requests + number
            )
        except TimeoutError:
            with lock:
                result.lost.append(label)
            continue
        latency = time.perf_counter() - sent
        problem = None
        if response.error_code != ResultCode.SUCCESS:
            problem = f"error_code {response.error_code}: {response.message}"
        else:
            ends = _ends(response)
            if ends is None:
                problem = "trajectory without points or with other joint names"
            elif np.max(np.abs(ends[0] - start)) > END_TOLERANCE:
                problem = f"starts at {ends[0].tolist()}, not at its request's start"
            elif np.max(np.abs(ends[1] - goal)) > END_TOLERANCE:
                problem = f"ends at {ends[1].tolist()}, not at its request's goal"
        with lock:
            result.latencies.append(latency)
            result.planning_times.append(float(response.planning_time))
            if problem:
                result.failures.append(f"{label}: {problem}")


def run_load(
    clients: int, requests: int, seed: int = 6, timeout: float = 60.0, ready_timeout: float = 60
) -> LoadResult:
    """Run the load against a planner already up (same ROS domain); rclpy is initialised
    here if it is not yet. Every client gets its own node; they start together."""
    import rclpy

    from arm_traj_planner.client import PlannerClient

    if not rclpy.ok():
        rclpy.init()
    result = LoadResult(clients, requests)
    nodes = [PlannerClient(f"load_client_{os.getpid()}_{index}") for index in range(clients)]
    try:
        for client in nodes:
            if not client.wait_ready(timeout=ready_timeout, need_sim=False):
                raise RuntimeError("plan_trajectory did not come up")
        lock, go = threading.Lock(), threading.Event()
        threads = [
            threading.Thread(
                target=_client_worker,
                args=(client, index, requests, seed, timeout, result, lock, go),
                daemon=True,
            )
            for index, client in enumerate(nodes)
        ]
        for thread in threads:
            thread.start()
        began = time.perf_counter()
        go.set()
        for thread in threads:
            thread.join()
        result.elapsed = time.perf_counter() - began
    finally:
        for client in nodes:
            client.close()
    return result


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--clients", type=int, default=8)
    parser.add_argument("--requests", type=int, default=100, help="per client")
    parser.add_argument("--sims", type=int, default=0, help="simulated arms to bring up too")
    parser.add_argument("--seed", type=int, default=6)
    parser.add_argument("--timeout", type=float, default=60.0, help="s before 'lost'")
    arguments = parser.parse_args(argv)
    if os.environ.get("ROS_AUTOMATIC_DISCOVERY_RANGE") != "LOCALHOST":
        parser.error("run through scripts/run.sh (loopback-only DDS)")

    import rclpy

    from arm_traj_planner.bringup import launch

    log_dir = Path(tempfile.mkdtemp(prefix="load_logs_"))
    bringup = launch(sims=arguments.sims, log_dir=log_dir)
    rclpy.init()
    try:
        result = run_load(arguments.clients, arguments.requests, arguments.seed, arguments.timeout)
    finally:
        failed = bringup.failed()
        bringup.stop()
        rclpy.try_shutdown()
    print(f"load: planner + {arguments.sims} sim(s), logs in {log_dir}")
    print(result.summary())
    if failed:
        print(f"processes that exited during the run: {failed}")
    return 1 if result.failures or result.lost or failed else 0


if __name__ == "__main__":
    raise SystemExit(main())
