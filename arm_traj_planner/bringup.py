"""Start the planner node and N simulated arm nodes as separate processes, with the YAML files.

    python -m arm_traj_planner.bringup [--sims N] [--planner-params FILE] [--sim-params FILE]

One sim runs in the root namespace (it is "the arm": /joint_states,
/joint_trajectory_controller/joint_trajectory); with --sims N > 1 the others run in namespaces
sim_1 ... sim_{N-1} for fan-out evaluation. Ctrl-C (or SIGTERM) stops every process: SIGINT
first, then SIGTERM, then SIGKILL for whatever is still alive after a grace period, so no
process outlives the bring-up. The equivalent for a real ROS install is
launch/bringup.launch.py; both start the nodes that bringup_nodes.py describes.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import signal
import subprocess
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

from .bringup_nodes import bringup_nodes, parse_override, ros_arguments

GRACE_PERIOD_S = 5.0


def _check_environment() -> None:
    # DDS stays on this machine unless the user deliberately opened it (README).
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")


@dataclass
class Bringup:
    """The running processes; use as a context manager or call stop()."""

    processes: list[tuple[str, subprocess.Popen[bytes]]] = field(default_factory=list)

    def start(self, name: str, command: Sequence[str], log_dir: Path | None = None) -> None:
        """Start one process; its output goes to log_dir/<name>.log if given, else here."""
        if log_dir is None:
            process = subprocess.Popen(list(command))
        else:
            log_dir.mkdir(parents=True, exist_ok=True)
            with open(log_dir / f"{name}.log", "ab") as log:
                process = subprocess.Popen(list(command), stdout=log, stderr=subprocess.STDOUT)
        self.processes.append((name, process))

    def failed(self) -> list[tuple[str, int]]:
        """(name, exit code) of processes that have already exited."""
        return [(name, code) for name, p in self.processes if (code := p.poll()) is not None]

    def stop(self) -> None:
        alive = [p for _, p in self.processes if p.poll() is None]
        for sig, wait in ((signal.SIGINT, GRACE_PERIOD_S), (signal.SIGTERM, 2.0)):
            for process in alive:
                if process.poll() is None:
                    process.send_signal(sig)
            deadline = time.monotonic() + wait
            for process in alive:
                remaining = max(0.0, deadline - time.monotonic())
                with contextlib.suppress(subprocess.TimeoutExpired):
                    process.wait(timeout=remaining)
            alive = [p for p in alive if p.poll() is None]
            if not alive:
                return
        for process in alive:
            process.kill()
            process.wait()

    def __enter__(self) -> Bringup:
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop()


def node_commands(
    sims: int = 1,
    planner_params: str | Path | None = None,
    sim_params: str | Path | None = None,
    planner_overrides: Sequence[str] = (),
    sim_overrides: Sequence[str] = (),
) -> list[tuple[str, list[str]]]:
    """(name, argv) of every node process: the planner, then the sims, from the description
    the launch file also uses (bringup_nodes.py)."""
    return [
        (spec.label, [sys.executable, "-m", spec.module, *ros_arguments(spec)])
        for spec in bringup_nodes(
            sims, planner_params, sim_params, planner_overrides, sim_overrides
        )
    ]


def launch(
    sims: int = 1,
    planner_params: str | Path | None = None,
    sim_params: str | Path | None = None,
    planner_overrides: Sequence[str] = (),
    sim_overrides: Sequence[str] = (),
    log_dir: Path | None = None,
) -> Bringup:
    """Start the nodes and return the handle (the caller stops it)."""
    _check_environment()
    bringup = Bringup()
    try:
        for name, command in node_commands(
            sims, planner_params, sim_params, planner_overrides, sim_overrides
        ):
            bringup.start(name, command, log_dir=log_dir)
    except BaseException:
        bringup.stop()
        raise
    return bringup


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--sims", type=int, default=1, help="number of simulated arms (>= 0)")
    parser.add_argument("--planner-params", default=None, help="planner YAML")
    parser.add_argument("--sim-params", default=None, help="sim YAML")
    parser.add_argument("--planner-param", action="append", default=[], metavar="NAME:=VALUE")
    parser.add_argument("--sim-param", action="append", default=[], metavar="NAME:=VALUE")
    arguments = parser.parse_args(argv)
    if arguments.sims < 0:
        parser.error("--sims must be >= 0")
    for assignment in (*arguments.planner_param, *arguments.sim_param):
        try:
            parse_override(assignment)
        except ValueError as error:
            parser.error(str(error))

    stopping = False

    def on_signal(signum: int, _frame: object) -> None:
        nonlocal stopping
        stopping = True

    signal.signal(signal.SIGINT, on_signal)
    signal.signal(signal.SIGTERM, on_signal)
    bringup = launch(
        arguments.sims,
        arguments.planner_params,
        arguments.sim_params,
        arguments.planner_param,
        arguments.sim_param,
    )
    code = 0
    try:
        while not stopping:
            failed = bringup.failed()
            if failed:
                for name, exit_code in failed:
                    print(f"bringup: {name} exited with code {exit_code}", file=sys.stderr)
                code = 1
                break
            time.sleep(0.2)
    finally:
        bringup.stop()
    return code


if __name__ == "__main__":
    raise SystemExit(main())
