"""fitness: sim fanned out to arms on other hosts, with DDS as the distributed engine.

Two Linux network namespaces joined by a veth pair stand in for two hosts: ``host A``
(10.200.15.1/24) runs the planner and arm ``arm_a``, ``host B`` (10.200.15.2/24) runs arm
``arm_b``. The namespaces have nothing but their loopback and the veth, so no packet can
reach the machine's own network. Every process uses ``config/fastdds_fanout.xml``: UDP on the
veth addresses only (no shared memory, so A and B really talk over the link), discovery by
unicast to both addresses, ``ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET``. No transport of our
own: the planner's SimEvaluator reaches ``arm_b/run_trial`` as it reaches any arm.

The same 7x9 ``fitness: sim`` plan (seed 1) runs twice, on ``[arm_a]`` and on
``[arm_a, arm_b]``; printed: wall time, evaluations/s, the gain, the trials each arm ran
(from the planner's log) and the CPU seconds each arm process used, and whether both plans
gave the same result (same fitness, same trajectory, bit for bit).

Needs root and ``ip netns`` (``fanout_unavailable()`` says why not); the namespaces are
removed on exit, whatever happens (finally, atexit, SIGTERM). Run it inside the project's
environment:

    bash scripts/run.sh python bench/fanout.py [--particles 7] [--iterations 9]
"""

from __future__ import annotations

import argparse
import atexit
import contextlib
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

PROFILE = ROOT / "config" / "fastdds_fanout.xml"
ADDRESSES = ("10.200.15.1", "10.200.15.2")  # must match PROFILE
START = [0.1, 0.1, 0.05, 0.0]
GOAL = [0.4, 0.3, 0.15, 1.5708]
STEP_TIMEOUT_S = 120.0  # bound on each wait (discovery, one plan)
REPEATS = 2  # plans per configuration; the best wall time is kept (the machine is shared)


def _ip(*arguments: str, check: bool = True) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        ["ip", *arguments], capture_output=True, text=True, check=check, timeout=10.0
    )


def fanout_unavailable() -> str | None:
    """Why this machine cannot run the bench (None if it can)."""
    if shutil.which("ip") is None:
        return "no 'ip' command (iproute2)"
    if os.geteuid() != 0:
        return "network namespaces need root (ip netns add)"
    probe = f"atp_probe_{os.getpid()}"
    try:
        made = _ip("netns", "add", probe, check=False)
    except (OSError, subprocess.SubprocessError) as error:
        return f"ip netns add failed: {error}"
    if made.returncode != 0:
        return f"ip netns add is not permitted here: {made.stderr.strip()}"
    _ip("netns", "del", probe, check=False)
    return None


class Hosts:
    """Two network namespaces and a veth pair between them; removed by close()."""

    def __init__(self) -> None:
        tag = os.getpid() % 100000
        self.names = (f"atp_a_{tag}", f"atp_b_{tag}")
        self._veth = (f"atpa{tag}", f"atpb{tag}")  # interface names: at most 15 characters
        self._made: list[str] = []
        atexit.register(self.close)
        try:
            for name in self.names:
                _ip("netns", "add", name)
                self._made.append(name)
            # The pair is created inside A, then B's end is moved into B: neither end is ever
            # an interface of the machine's own namespace.
            _ip("-n", self.names[0], "link", "add", self._veth[0], "type", "veth", "peer", "name",
                self._veth[1])  # fmt: skip
            _ip("-n", self.names[0], "link", "set", self._veth[1], "netns", self.names[1])
            for name, veth, address in zip(self.names, self._veth, ADDRESSES, strict=True):
                _ip("-n", name, "addr", "add", f"{address}/24", "dev", veth)
                _ip("-n", name, "link", "set", veth, "up")
                _ip("-n", name, "link", "set", "lo", "up")
        except BaseException:
            self.close()
            raise

    def command(self, host: int, argv: Sequence[str]) -> list[str]:
        """argv run in host 0 (A) or 1 (B); ip netns exec keeps the environment."""
        return ["ip", "netns", "exec", self.names[host], *argv]

    def close(self) -> None:
        while self._made:
            _ip("netns", "del", self._made.pop(), check=False)  # takes the veth pair with it


def _environment() -> dict[str, str]:
    env = dict(os.environ)
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "SUBNET"
    env["FASTDDS_DEFAULT_PROFILES_FILE"] = str(PROFILE)
    env.pop("ROS_STATIC_PEERS", None)
    return env


def cpu_seconds(pid: int) -> float:
    """CPU time of a live process, all its threads, s (schedstat: ns, where /proc/<pid>/stat
    counts 10 ms ticks, too coarse for one trial)."""
    total = 0
    for task in Path(f"/proc/{pid}/task").iterdir():
        try:
            total += int((task / "schedstat").read_text().split()[0])
        except (OSError, ValueError, IndexError):  # a thread that just ended
            continue
    return total * 1e-9


@contextlib.contextmanager
def _processes(log_dir: Path) -> Iterator[list[tuple[str, subprocess.Popen[bytes]]]]:
    started: list[tuple[str, subprocess.Popen[bytes]]] = []
    try:
        yield started
    finally:
        from arm_traj_planner.bringup import Bringup

        Bringup(processes=started).stop()


def _start(
    started: list[tuple[str, subprocess.Popen[bytes]]],
    hosts: Hosts,
    host: int,
    name: str,
    argv: Sequence[str],
    log_dir: Path,
) -> subprocess.Popen[bytes]:
    with open(log_dir / f"{name}.log", "ab") as log:
        process = subprocess.Popen(
            hosts.command(host, argv), stdout=log, stderr=subprocess.STDOUT, env=_environment()
        )
    started.append((name, process))
    return process


def _call(
    hosts: Hosts, particles: int, iterations: int, seed: int, pids: dict[str, int]
) -> dict[str, Any]:
    """The plan through the planner on host A, by a client process on host A; ``pids``: the
    processes whose CPU time it reports (the pid namespace is the machine's, so /proc has
    them)."""
    argv = [sys.executable, str(Path(__file__).resolve()), "--client", "--seed", str(seed)]
    argv += ["--particles", str(particles), "--iterations", str(iterations)]
    argv += ["--pids", ",".join(f"{name}={pid}" for name, pid in pids.items())]
    argv += ["--arms", ",".join(name for name in pids if name.startswith("arm_"))]
    done = subprocess.run(
        hosts.command(0, argv),
        capture_output=True,
        text=True,
        env=_environment(),
        timeout=STEP_TIMEOUT_S * 2,
    )
    lines = [line for line in done.stdout.splitlines() if line.startswith("{")]
    if done.returncode != 0 or not lines:
        raise RuntimeError(f"client failed ({done.returncode}): {done.stdout}{done.stderr}")
    return json.loads(lines[-1])  # type: ignore[no-any-return]


def run_fanout(
    particles: int = 7,
    iterations: int = 9,
    seed: int = 1,
    log_dir: Path | None = None,
    rounds: int = 2,
) -> dict[str, Any]:
    """The plan on arm_a alone and on arm_a + arm_b, alternating for ``rounds`` rounds (the
    machine's load changes by the second); per configuration the best wall time, the mean
    CPU seconds per plan, and whether every plan gave the same result."""
    from arm_traj_planner.bringup import node_commands

    logs = log_dir or Path(tempfile.mkdtemp(prefix="bench_fanout_"))
    logs.mkdir(parents=True, exist_ok=True)
    hosts = Hosts()
    try:
        with _processes(logs) as started:
            _, sim = node_commands(sims=1)[1]
            arms = {
                "arm_a": _start(started, hosts, 0, "arm_a", [*sim, "-r", "__ns:=/arm_a"], logs),
                "arm_b": _start(started, hosts, 1, "arm_b", [*sim, "-r", "__ns:=/arm_b"], logs),
            }
            results: dict[str, list[dict[str, Any]]] = {"one arm": [], "two arms": []}
            configurations = [("one arm", ["arm_a"]), ("two arms", ["arm_a", "arm_b"])]
            for label, namespaces in configurations * rounds:
                listed = ", ".join(f"'{namespace}'" for namespace in namespaces)
                overrides = [
                    f"sim_namespaces:=[{listed}]",
                    f"optimizer_particles:={particles}",
                    f"optimizer_iterations:={iterations}",
                ]
                _, planner = node_commands(sims=0, planner_overrides=overrides)[0]
                log_name = f"planner_{len(namespaces)}"
                process = _start(started, hosts, 0, log_name, planner, logs)
                pids = {name: p.pid for name, p in arms.items()} | {"planner": process.pid}
                result = _call(hosts, particles, iterations, seed, pids)
                process.send_signal(signal.SIGINT)
                with contextlib.suppress(subprocess.TimeoutExpired):
                    process.wait(timeout=10.0)
                spread = re.findall(
                    r"trials per arm: ([^\n]*)", (logs / f"{log_name}.log").read_text()
                )
                result["trials_per_arm"] = spread[-1] if spread else "(not logged)"
                results[label].append(result)
    finally:
        hosts.close()
    runs = {}
    for label, outcomes in results.items():
        best = min(outcomes, key=lambda outcome: outcome["wall_s"])
        runs[label] = best | {
            "walls_s": [wall for outcome in outcomes for wall in outcome["walls_s"]],
            "cpu_s": {
                name: sum(outcome["cpu_s"][name] for outcome in outcomes) / len(outcomes)
                for name in best["cpu_s"]
            },
        }
    everything = results["one arm"] + results["two arms"]
    first = everything[0]
    return {
        "runs": runs,
        "gain": runs["one arm"]["wall_s"] / runs["two arms"]["wall_s"],
        "same_result": all(
            outcome["repeatable"]
            and outcome["fitness"] == first["fitness"]
            and outcome["positions"] == first["positions"]
            for outcome in everything
        ),
        "logs": str(logs),
    }


def client_main(
    particles: int, iterations: int, seed: int, pids: dict[str, int], arms: Sequence[str]
) -> int:
    """--client: wait for the planner and the arms' discovery, then plan REPEATS times with
    the same seed; print JSON: the best wall time, the result, and the CPU seconds per plan
    of each process in ``pids``."""
    from arm_traj_planner.client import PlannerClient
    from arm_traj_planner.planner import ResultCode

    with PlannerClient(f"fanout_client_{os.getpid()}") as client:
        if not client.wait_ready(timeout=STEP_TIMEOUT_S, need_sim=False):
            print("planner not found over the veth link", file=sys.stderr)
            return 1
        # Every arm discovered over the link (else the planner gives a batch to the arms it
        # has found so far, and the plan runs on fewer arms than it lists).
        from arm_traj_interfaces.srv import RunTrial

        for arm in arms:
            if not client.node.create_client(RunTrial, f"/{arm}/run_trial").wait_for_service(
                timeout_sec=STEP_TIMEOUT_S
            ):
                print(f"arm {arm} not found over the veth link", file=sys.stderr)
                return 1
        fields = {"start": START, "goal": GOAL, "fitness": "sim"}
        deadline = time.monotonic() + STEP_TIMEOUT_S
        ready = ResultCode.SUCCESS
        while client.plan(timeout=STEP_TIMEOUT_S, optimizer="none", **fields).error_code != ready:
            if time.monotonic() > deadline:  # the arms are discovered one by one
                print("the arms did not answer the planner", file=sys.stderr)
                return 1
            time.sleep(0.5)
        time.sleep(2.0)  # the planner discovers them about when this client did
        walls, results = [], []
        cpu_before = {name: cpu_seconds(pid) for name, pid in pids.items()}
        for _ in range(REPEATS):
            began = time.perf_counter()
            response = client.plan(timeout=STEP_TIMEOUT_S, seed=seed, **fields)
            walls.append(time.perf_counter() - began)
            if response.error_code != ResultCode.SUCCESS:
                print(f"plan failed: {response.message}", file=sys.stderr)
                return 1
            positions = [list(point.positions) for point in response.trajectory.points]
            results.append((response.fitness, positions))
        cpu = {name: (cpu_seconds(pid) - cpu_before[name]) / REPEATS for name, pid in pids.items()}
        print(
            json.dumps(
                {
                    "wall_s": min(walls),
                    "walls_s": walls,
                    "repeatable": all(result == results[0] for result in results),
                    "evaluations": response.evaluations,
                    "fitness": results[0][0],
                    "positions": results[0][1],
                    "cpu_s": cpu,
                }
            )
        )
    return 0


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    parser.add_argument("--particles", type=int, default=7)
    parser.add_argument("--iterations", type=int, default=9)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--client", action="store_true", help=argparse.SUPPRESS)
    parser.add_argument("--pids", default="", help=argparse.SUPPRESS)
    parser.add_argument("--arms", default="", help=argparse.SUPPRESS)
    arguments = parser.parse_args()
    if arguments.client:
        pids = dict(item.split("=") for item in arguments.pids.split(",") if item)
        return client_main(
            arguments.particles,
            arguments.iterations,
            arguments.seed,
            {name: int(pid) for name, pid in pids.items()},
            [arm for arm in arguments.arms.split(",") if arm],
        )
    reason = fanout_unavailable()
    if reason is not None:
        print(f"fan-out bench skipped: {reason}")
        return 0
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(143))  # so finally/atexit clean up
    print(f"machine: {os.cpu_count()} CPUs, load {os.getloadavg()[0]:.1f} (1 min)")
    outcome = run_fanout(arguments.particles, arguments.iterations, arguments.seed)
    print_fanout(outcome, arguments.particles, arguments.iterations)
    return 0 if outcome["same_result"] else 1


def print_fanout(outcome: dict[str, Any], particles: int, iterations: int) -> None:
    print(
        f"# {particles}x{iterations} fitness-sim plan, seed 1, over DDS between two network "
        f"namespaces ({ADDRESSES[0]} planner + arm_a, {ADDRESSES[1]} arm_b)"
    )
    for label, run in outcome["runs"].items():
        evaluations = run["evaluations"] + 1
        cpu = ", ".join(f"{name} {seconds:.2f}" for name, seconds in run["cpu_s"].items())
        print(
            f"{label:9s}: {run['wall_s']:6.2f} s (best of {len(run['walls_s'])}), "
            f"{evaluations / run['wall_s']:5.2f} evaluations/s; trials per arm: "
            f"{run['trials_per_arm']}; CPU s per plan: {cpu}"
        )
    print(f"gain of two arms over one: {outcome['gain']:.2f}x (2 cores shared by everything)")
    print(
        "same result as one arm, and every repeat the same (fitness and trajectory, bit for "
        f"bit): {outcome['same_result']}"
    )


if __name__ == "__main__":
    raise SystemExit(main())
