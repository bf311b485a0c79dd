"""Slosh-mode identification on the simulated arm, through ROS: the full table of issue 9.

    bash scripts/run.sh python bench/identify.py [--duration 5] [--quick] [--residual-only]

First, the measured residual at the trials' ~60 Hz payload rate: the largest sample against
the fitted free decay (measurement.residual_vibration), both against the same GantrySim run
sampled at every physics step, for the default move's baseline and least-peak-acceleration
plans at 240 Hz and 1 kHz physics (no ROS).

For each sim setting (4 Hz, zeta 0.02) and (2.5 Hz, zeta 0.05), with the sensors exact and with
noise switched on (payload 0.2 mm, IMU 5e-6 m/s^2 white per sample), it starts a planner and a
sim (240 Hz physics, paced in real time), calls identify_payload with source payload and imu,
and prints the fitted f and zeta against the sim's own, with the fit's quality and the wall
time (the machine's load only stretches the wall time: the arm's clock paces the run). Targets:
f within 1 %, zeta within 25 %. Then, once with a realistic MEMS accelerometer noise
(1e-3 m/s^2), the IMU route must answer INFEASIBLE (below the noise), not a wrong mode.

Last, the planning check: for each setting, the default move planned for the identified mode
and for the true one (objective residual_vibration, fitness model, one frequency, with the
shipped config/planner.yaml's profile and with ``shaped``), both run on a GantrySim with the
true mode (this process, 240 Hz, the trial's 60 Hz payload sampling) and their residuals
compared (target: within 20 %, or both under the sim's 0.2 um floor). That needs ``fitness:
model`` residual_vibration; without it the section says so.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from arm_traj_planner import config as cfg
from arm_traj_planner.bringup import launch
from arm_traj_planner.client import PlannerClient
from arm_traj_planner.measurement import residual_vibration
from arm_traj_planner.planner import PlanningError, PlanRequest, ResultCode, plan
from sim_bridge.gantry_sim import GantrySim, SimConfig

START = (0.1, 0.1, 0.05, 0.0)
GOAL = (0.4, 0.3, 0.15, 1.5708)
MODES = ((4.0, 0.02), (2.5, 0.05))
NOISE = {
    "off": [],
    "on": ["payload_noise_std:=0.0002", "imu_noise_std:=0.000005", "noise_seed:=11"],
}
MEMS_NOISE = ["imu_noise_std:=0.001", "noise_seed:=12"]
RATE_HZ = 240.0
LOGS = Path(tempfile.mkdtemp(prefix="bench_identify_"))
SIM_FLOOR_M = 0.2e-6


def sim_overrides(frequency: float, damping: float, noise: list[str]) -> list[str]:
    return [
        f"physics_rate_hz:={RATE_HZ}",
        f"payload_frequency_hz:={frequency}",
        f"payload_damping_ratio:={damping}",
        *noise,
    ]


def identify_on(overrides: list[str], sources: tuple[str, ...], duration: float) -> list[Any]:
    """Start a planner and a sim with ``overrides``, identify with each source; responses and
    wall times."""
    bringup = launch(sims=1, sim_overrides=overrides, log_dir=LOGS)
    client = PlannerClient(f"bench_identify_{os.getpid()}")
    try:
        if not client.wait_ready(timeout=60.0):
            raise RuntimeError(f"nodes did not come up: {bringup.failed()} (logs in {LOGS})")
        results = []
        for source in sources:
            began = time.monotonic()
            response = client.identify(timeout=120.0, source=source, duration=duration)
            results.append((source, response, time.monotonic() - began))
            # The arm is sent back after each run; let that move and its slosh pass.
            client.wait_for_positions(list(START), 1e-3, timeout=10.0)
            time.sleep(1.0)
        return results
    finally:
        client.close()
        bringup.stop()


def residual_on_sim(trajectory: Any, frequency: float, damping: float) -> float:
    """The residual (m) of ``trajectory`` run on a GantrySim with the given (true) mode, its
    payload sampled at the trial's 60 Hz and measured as fitness: sim measures it."""
    with GantrySim(
        SimConfig(
            physics_rate_hz=RATE_HZ, payload_frequency_hz=frequency, payload_damping_ratio=damping
        )
    ) as sim:
        start = [float(v) for v in trajectory.at_time(np.array([0.0]))[0][0]]
        sim.reset(start)
        for _ in range(round(0.25 * RATE_HZ)):
            sim.set_reference(start, [0.0] * 4, [0.0] * 4)
            sim.step()
        end = float(trajectory.duration)
        times = np.arange(1, round((end + 1.0) * RATE_HZ) + 1) / RATE_HZ
        positions, velocities, accelerations = trajectory.at_time(np.minimum(times, end))
        displacement = []
        for k, t in enumerate(times):
            if t < end:
                sim.set_reference(
                    positions[k].tolist(), velocities[k].tolist(), accelerations[k].tolist()
                )
            else:
                sim.set_reference(positions[-1].tolist(), [0.0] * 4, [0.0] * 4)
            displacement.append(sim.step().payload_displacement.copy())
    every = round(RATE_HZ / 60.0)
    return residual_vibration(
        times[every - 1 :: every], np.asarray(displacement)[every - 1 :: every], end
    )


def payload_run(trajectory: Any, rate_hz: float) -> tuple[np.ndarray, np.ndarray]:
    """Times (s from the start) and payload displacement (N, 2) at every physics step of
    ``trajectory`` on the default GantrySim at ``rate_hz``, then 1 s of rest."""
    with GantrySim(SimConfig(physics_rate_hz=rate_hz)) as sim:
        start = [float(v) for v in trajectory.at_time(np.array([0.0]))[0][0]]
        sim.reset(start)
        for _ in range(round(0.25 * rate_hz)):
            sim.set_reference(start, [0.0] * 4, [0.0] * 4)
            sim.step()
        end = float(trajectory.duration)
        times = np.arange(1, round((end + 1.0) * rate_hz) + 1) / rate_hz
        positions, velocities, accelerations = trajectory.at_time(np.minimum(times, end))
        displacement = []
        for k, t in enumerate(times):
            if t < end:
                sim.set_reference(
                    positions[k].tolist(), velocities[k].tolist(), accelerations[k].tolist()
                )
            else:
                sim.set_reference(positions[-1].tolist(), [0.0] * 4, [0.0] * 4)
            displacement.append(sim.step().payload_displacement.copy())
    return times, np.asarray(displacement)


def residual_rate_table() -> None:
    """The measured residual at the trial's payload rate: the largest sample against the
    fitted free decay, both against the same run sampled at every physics step."""
    print(
        "residual of the default move measured at the trial payload rate (GantrySim, 4 Hz, "
        "zeta 0.02): largest sample vs fitted free decay, against every physics step"
    )
    header = (
        f"{'plan':>9} {'physics':>8} {'rate':>6} | {'every step':>10} {'largest':>8} "
        f"{'error':>7} {'fit':>8} {'error':>7} {'fit@step':>8}"
    )
    print(header)
    print("-" * len(header))
    for optimizer in ("none", "analytic"):
        # The paper's S-curve: its baseline and its least peak |a| plan (issue 9's rows).
        request = PlanRequest(start=START, goal=GOAL, optimizer=optimizer)
        result = plan(request, cfg.paper_config())
        end = result.duration
        for rate_hz in (240.0, 1000.0):
            times, displacement = payload_run(result.trajectory, rate_hz)
            after = times > end
            every_step = float(np.max(np.linalg.norm(displacement[after], axis=1)))
            fitted_every_step = residual_vibration(times, displacement, end)
            every = round(rate_hz / 60.0)  # sim_node: round(rate / trial_payload_rate_hz)
            sub_t, sub_d = times[every - 1 :: every], displacement[every - 1 :: every]
            largest = float(np.max(np.linalg.norm(sub_d[sub_t > end], axis=1)))
            fitted = residual_vibration(sub_t, sub_d, end)
            print(
                f"{optimizer:>9} {rate_hz:6.0f}Hz {rate_hz / every:5.1f}Hz | "
                f"{1e6 * every_step:8.3f}um {1e6 * largest:6.3f}um "
                f"{100 * (largest / every_step - 1):+6.2f}% {1e6 * fitted:6.3f}um "
                f"{100 * (fitted / every_step - 1):+6.2f}% {1e6 * fitted_every_step:6.3f}um"
            )


def shipped_config() -> cfg.PlannerConfig:
    """config/planner.yaml, as the node runs it, with model fitness."""
    values = cfg.load_yaml_parameters(cfg.default_config_dir() / "planner.yaml")
    return replace(cfg.build_config(values), fitness="model")


def mode_plan(frequency: float, damping: float, profile: str, seed: int = 1) -> Any:
    request = PlanRequest(
        start=START,
        goal=GOAL,
        objective="residual_vibration",
        fitness="model",
        profile=profile,
        vibration_frequency=frequency,
        vibration_damping=damping,
        vibration_band=-1.0,  # one frequency: the identified (or true) one
        seed=seed,
    )
    return plan(request, shipped_config())


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--duration", type=float, default=5.0, help="s of free decay recorded")
    parser.add_argument("--quick", action="store_true", help="noise on only, payload source")
    parser.add_argument(
        "--residual-only", action="store_true", help="only the residual-at-trial-rate table"
    )
    arguments = parser.parse_args()
    residual_rate_table()
    if arguments.residual_only:
        return 0
    print()
    noises = ("on",) if arguments.quick else ("off", "on")
    sources = ("payload",) if arguments.quick else ("payload", "imu")

    rows, identified = [], {}
    for frequency, damping in MODES:
        for noise in noises:
            overrides = sim_overrides(frequency, damping, NOISE[noise])
            for source, response, wall in identify_on(overrides, sources, arguments.duration):
                ok = response.error_code == ResultCode.SUCCESS
                f_error = response.frequency_hz / frequency - 1.0 if ok else float("nan")
                z_error = response.damping_ratio / damping - 1.0 if ok else float("nan")
                meets = ok and abs(f_error) <= 0.01 and abs(z_error) <= 0.25
                rows.append(
                    (frequency, damping, noise, source, response, f_error, z_error, wall, meets)
                )
                if ok and noise == "on":
                    identified[(frequency, damping, source)] = (
                        response.frequency_hz,
                        response.damping_ratio,
                    )
    print(
        f"identify_payload on the sim ({RATE_HZ:.0f} Hz physics, paced; {arguments.duration:g} s "
        "of free decay); noise on = payload 0.2 mm, IMU 5e-6 m/s^2 per sample"
    )
    header = (
        f"{'true f':>6} {'zeta':>5} {'noise':>5} {'source':>7} | {'f fit':>7} {'f err':>7} "
        f"{'zeta fit':>8} {'z err':>6} {'R^2':>7} {'SNR':>7} {'n':>5} {'wall s':>6} target"
    )
    print(header)
    print("-" * len(header))
    for frequency, damping, noise, source, response, f_error, z_error, wall, meets in rows:
        if response.error_code != ResultCode.SUCCESS:
            name = ResultCode(int(response.error_code)).name
            print(
                f"{frequency:6.2f} {damping:5.3f} {noise:>5} {source:>7} | {name}: "
                f"{response.message}"
            )
            continue
        print(
            f"{frequency:6.2f} {damping:5.3f} {noise:>5} {source:>7} | "
            f"{response.frequency_hz:7.4f} {100 * f_error:+6.2f}% {response.damping_ratio:8.4f} "
            f"{100 * z_error:+5.1f}% {response.r_squared:7.4f} {response.snr:7.3g} "
            f"{response.samples:5d} {wall:6.1f} {'met' if meets else 'MISSED'}"
        )

    if not arguments.quick:
        frequency, damping = MODES[0]
        mems = identify_on(
            sim_overrides(frequency, damping, MEMS_NOISE), ("imu",), arguments.duration
        )
        _, response, _ = mems[0]
        answer = response.message or f"{response.frequency_hz:.4f} Hz"
        print(
            f"\nIMU with a MEMS accelerometer's noise (1e-3 m/s^2) at ({frequency} Hz, {damping}): "
            f"{ResultCode(int(response.error_code)).name}: {answer}"
        )

    print(
        "\nplanned for the identified mode (noise on) vs the true one: default move, "
        "residual_vibration, model fitness at one frequency, config/planner.yaml; the residual "
        "measured on a GantrySim with the true mode"
    )
    profiles = [shipped_config().profile]
    if "shaped" in cfg.PROFILES and "shaped" not in profiles:
        profiles.append("shaped")
    try:
        mode_plan(*MODES[0], profiles[0])
    except PlanningError as error:
        print(f"  skipped: {error.code.name}: {error.message}")
        return 0
    for profile in profiles:
        for (frequency, damping, source), (f_fit, z_fit) in identified.items():
            true_plan = mode_plan(frequency, damping, profile)
            fit_plan = mode_plan(f_fit, z_fit, profile)
            true_residual = residual_on_sim(true_plan.trajectory, frequency, damping)
            fit_residual = residual_on_sim(fit_plan.trajectory, frequency, damping)
            ratio = fit_residual / true_residual
            meets = abs(ratio - 1.0) <= 0.2 or max(fit_residual, true_residual) < SIM_FLOOR_M
            print(
                f"  {profile:>8} ({frequency} Hz, {damping}) from {source:>7} ({f_fit:.4f} Hz, "
                f"{z_fit:.4f}): {1e6 * fit_residual:.3f} um vs the true mode's "
                f"{1e6 * true_residual:.3f} um, ratio {ratio:.3f} (each at its own mode, model: "
                f"{1e6 * fit_plan.fitness:.3f} vs {1e6 * true_plan.fitness:.3f} um) "
                f"{'met' if meets else 'MISSED'}"
            )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
