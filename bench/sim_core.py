"""Real-time factor of the gantry physics core (sim_bridge.gantry_sim), no ROS.

For each physics rate (240 Hz, 1 kHz) it times a 3 s quintic move on all four axes with the
sloshing payload, stepping exactly as the ROS node will: ``set_reference`` + ``step`` (servo,
payload, stepSimulation, full state readout incl. IMU) every physics step. For scale it also
times bare ``pybullet.stepSimulation`` of the same body, ``step()`` without the payload, and
the move as one reference table through ``GantrySim.run`` (how the sim node runs a trial,
recording at the trial sensor rates).

Real-time factor (RTF) = simulated seconds / wall-clock seconds; best of ``--repeats`` runs
(the minimum is the least disturbed by other processes on the machine).

``--against REV`` also loads ``sim_bridge/gantry_sim.py`` as it was at git revision REV and
times its step loop interleaved with today's (same process, same moments of machine load), so
the speed-up is measured in one run even on a shared machine, and compares every state field
at every step of the move between the two (same physics: the largest difference printed).

Usage: ``.venv/bin/python bench/sim_core.py [--repeats 5] [--json out.json] [--against REV]``
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import math
import os
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable

import numpy as np
import pybullet

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from sim_bridge.gantry_sim import GantrySim, SimConfig

MOVE_S = 3.0
START = (0.05, 0.05, 0.05, -1.0)
GOAL = (0.55, 0.5, 0.25, 1.5)

Reference = tuple[list[float], list[float], list[float]]
STATE_FIELDS = (
    "positions",
    "velocities",
    "efforts",
    "tool_position_world",
    "tool_linear_velocity_world",
    "tool_linear_acceleration_world",
    "imu_linear_acceleration",
    "imu_angular_velocity",
    "imu_orientation_xyzw",
    "payload_displacement",
    "payload_velocity",
    "payload_acceleration",
)


def quintic_references(rate_hz: float) -> list[Reference]:
    """Setpoints (position m/rad, velocity, acceleration) at every physics step of the move."""
    deltas = [g - s for s, g in zip(START, GOAL, strict=True)]
    references = []
    for step in range(round(MOVE_S * rate_hz)):
        tau = step / rate_hz / MOVE_S
        s = tau**3 * (10.0 - 15.0 * tau + 6.0 * tau**2)
        ds = 30.0 * tau**2 * (1.0 - tau) ** 2 / MOVE_S
        dds = 60.0 * tau * (1.0 - 3.0 * tau + 2.0 * tau**2) / MOVE_S**2
        references.append(
            (
                [p + d * s for p, d in zip(START, deltas, strict=True)],
                [d * ds for d in deltas],
                [d * dds for d in deltas],
            )
        )
    return references


def best_wall_time(run: Callable[[], None], repeats: int) -> float:
    """Minimum wall-clock time of ``run()`` over ``repeats`` calls, s."""
    best = math.inf
    for _ in range(repeats):
        start = time.perf_counter()
        run()
        best = min(best, time.perf_counter() - start)
    return best


def bench_rate(rate_hz: float, repeats: int) -> dict[str, float]:
    """RTFs at one physics rate; also checks the move actually reached its goal."""
    references = quintic_references(rate_hz)
    results: dict[str, float] = {"rate_hz": rate_hz, "steps": float(len(references))}
    final_error = math.nan
    for label, payload_mass in (("full_with_payload", 0.05), ("full_no_payload", 0.0)):
        with GantrySim(SimConfig(physics_rate_hz=rate_hz, payload_mass_kg=payload_mass)) as sim:

            def move(sim: GantrySim = sim) -> None:
                sim.reset(START)
                for position, velocity, acceleration in references:
                    sim.set_reference(position, velocity, acceleration)
                    sim.step()

            wall = best_wall_time(move, repeats)
            results[f"rtf_{label}"] = MOVE_S / wall
            results[f"us_per_step_{label}"] = wall / len(references) * 1e6
            if payload_mass > 0.0:
                final_error = max(
                    abs(g - q) for g, q in zip(GOAL, sim.state.positions, strict=True)
                )
                results["payload_displacement_at_move_end_mm"] = 1e3 * max(
                    abs(v) for v in sim.state.payload_displacement
                )
    results["final_error_at_move_end"] = final_error

    # The same move as one table through GantrySim.run, recording at the trial rates of the sim
    # node (joint states 50 Hz, IMU 120 Hz, payload 60 Hz): how a trial is run.
    table = [[list(reference[i]) for reference in references] for i in range(3)]
    every = tuple(max(1, round(rate_hz / r)) for r in (50.0, 120.0, 60.0))
    with GantrySim(SimConfig(physics_rate_hz=rate_hz)) as sim:

        def run_table(sim: GantrySim = sim) -> None:
            sim.reset(START)
            sim.run(table[0], table[1], table[2], every)  # type: ignore[arg-type]

        wall = best_wall_time(run_table, repeats)
        results["rtf_run_table_with_payload"] = MOVE_S / wall
        results["us_per_step_run_table_with_payload"] = wall / len(references) * 1e6

    with GantrySim(SimConfig(physics_rate_hz=rate_hz)) as sim:
        client, steps = sim.physics_client_id, len(references)

        def bare() -> None:
            for _ in range(steps):
                pybullet.stepSimulation(physicsClientId=client)

        wall = best_wall_time(bare, repeats)
        results["rtf_bare_stepSimulation"] = MOVE_S / wall
        results["us_per_step_bare_stepSimulation"] = wall / steps * 1e6
    return results


def load_gantry_sim_at(revision: str) -> object:
    """sim_bridge/gantry_sim.py as it was at git ``revision``, as a module of its own."""
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    source = subprocess.run(
        ["git", "-C", root, "show", f"{revision}:sim_bridge/gantry_sim.py"],
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    path = os.path.join(tempfile.mkdtemp(prefix="gantry_sim_at_"), "gantry_sim_before.py")
    with open(path, "w", encoding="utf-8") as out:
        out.write(source)
    spec = importlib.util.spec_from_file_location("gantry_sim_before", path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # dataclasses look their module up by name
    spec.loader.exec_module(module)
    return module


def against(revision: str, repeats: int) -> None:
    """Steps/s of the set_reference + step loop, REV's GantrySim against today's, interleaved."""
    before = load_gantry_sim_at(revision)
    print(f"\nset_reference + step, payload on: GantrySim at {revision} against now, interleaved")
    for rate_hz in (240.0, 1000.0):
        references = quintic_references(rate_hz)
        sims = {
            "before": before.GantrySim(before.SimConfig(physics_rate_hz=rate_hz)),  # type: ignore[attr-defined]
            "now": GantrySim(SimConfig(physics_rate_hz=rate_hz)),
        }
        best = dict.fromkeys(sims, math.inf)
        for _ in range(repeats):
            for name, sim in sims.items():
                sim.reset(START)
                began = time.perf_counter()
                for position, velocity, acceleration in references:
                    sim.set_reference(position, velocity, acceleration)
                    sim.step()
                best[name] = min(best[name], time.perf_counter() - began)
        # Same physics: every state field at every step of the move, before against now.
        recorded = {}
        for name, sim in sims.items():
            sim.reset(START)
            rows = []
            for position, velocity, acceleration in references:
                sim.set_reference(position, velocity, acceleration)
                state = sim.step()
                rows.append(np.concatenate([getattr(state, field) for field in STATE_FIELDS]))
            recorded[name] = np.array(rows)
            sim.close()
        difference = float(np.max(np.abs(recorded["before"] - recorded["now"])))
        steps = len(references)
        print(
            f"{rate_hz:5.0f}Hz: before {steps / best['before']:8.0f} steps/s, now "
            f"{steps / best['now']:8.0f} steps/s: {best['before'] / best['now']:.2f}x; "
            f"largest difference of any state field at any step: {difference:.3g}"
        )


def main() -> None:
    """Run the benchmark and print a table (optionally also JSON)."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    parser.add_argument("--repeats", type=int, default=5, help="runs per case (best is kept)")
    parser.add_argument("--json", help="also write the results to this JSON file")
    parser.add_argument("--against", metavar="REV", help="also time GantrySim at git REV")
    args = parser.parse_args()

    all_results = [bench_rate(rate, args.repeats) for rate in (240.0, 1000.0)]
    print(f"gantry sim core, {MOVE_S:.0f} s quintic move on 4 axes, best of {args.repeats}")
    header = f"{'rate':>7} {'case':<24} {'RTF':>8} {'us/step':>8}"
    print(header)
    print("-" * len(header))
    for results in all_results:
        for case in (
            "full_with_payload",
            "run_table_with_payload",
            "full_no_payload",
            "bare_stepSimulation",
        ):
            print(
                f"{results['rate_hz']:>5.0f}Hz {case:<24} {results['rtf_' + case]:>7.1f}x "
                f"{results['us_per_step_' + case]:>8.1f}"
            )
        end_error_mm = results["final_error_at_move_end"] * 1e3
        payload_mm = results["payload_displacement_at_move_end_mm"]
        print(
            f"{'':>7} (move end: max |error| {end_error_mm:.3f} mm|mrad, "
            f"payload displacement {payload_mm:.3f} mm)"
        )
    if args.against:
        against(args.against, args.repeats)
    if args.json:
        with open(args.json, "w", encoding="utf-8") as out:
            json.dump(all_results, out, indent=2)


if __name__ == "__main__":
    main()
