"""Issue 9: the payload's residual slosh of every plan, in the model (and on the simulated arm).

    PYTHONPATH=. .venv/bin/python bench/vibration.py [--png bench/vibration.png]
    bash scripts/run.sh python bench/vibration.py --sim      # + real-time runs on the sim

Prints, for the default joint move (0.1, 0.1, 0.05, 0) -> (0.4, 0.3, 0.15, pi/2) in T = 3 s,
one table per mode band (4 Hz +-10 %, +-20 %, 7 Hz +-30 %, zeta 0.02) with, for every plan:
the worst residual over the band (payload.PayloadModel: the tool point's horizontal
acceleration drives the damped mode, the residual is the free oscillation's amplitude after
the end), the residual at the band's centre, the largest displacement during the move (spill
risk, at the centre frequency), peak |a| as a multiple of 4D/T^2 (worst axis), peak |j| as a
fraction of the jerk limit (worst axis), and the duration. Then the ratios the issue asks for,
a line and an arc move against the same move planned with the paper's objective (with the
tool's distance from the path), the batch-path evaluation rate, and a PNG of the residual
against frequency (0.5-10 Hz, log scale) for the 4 Hz +-10 % plans.

``--sim``: the default shaped plan, the cycloidal optimum and the default S-curve executed on
the simulated arm in real time (1 kHz physics, paced, through ROS on ROS_DOMAIN_ID), the
payload's measured residual (largest displacement after the end, payload/displacement at
1 kHz) against the model's, and how far the servo leaves the tool from the goal after the end.

Plans (the shaped ones are replanned for each band; the fixed ones do not depend on it):
- ``shaped optimized`` (the liquid-aware default), ``shaped auto`` (its closed-form seed),
  ``shaped zv|zvd|zvdd|ei|ei2|ei3`` (fixed shapers at the centre frequency, least-peak-a
  base), and the issue's hand check: each axis's least-peak-a S-curve in T - 0.625 s with a
  six-impulse binomial ZV (ZV^5) at 4 Hz;
- the paper's fixed profiles at their closed-form optimum of least peak |a| (the default
  S-curve, a*(J); trapezoid; cycloidal), the minimum-jerk quintic, the one-third baseline;
- Ruckig with minimum_duration = T, and Ruckig with each axis's a_max tuned to its a*(J)
  (ruckig from requirements/bench.txt).
Timings are wall-clock on a loaded machine (7 helpers on 2 cores): the ratio to a reference
measured in the same run is printed with them.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time
from dataclasses import dataclass
from typing import Any

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from arm_traj_planner import config as cfg
from arm_traj_planner.kinematics import GantryKinematics
from arm_traj_planner.payload import PayloadMode, PayloadModel
from arm_traj_planner.planner import PlanRequest, plan
from arm_traj_planner.profiles import AxisLimits, DoubleS
from arm_traj_planner.shapers import ShapedProfile, binomial
from arm_traj_planner.trajectory import JointSpaceTrajectory

START = (0.1, 0.1, 0.05, 0.0)
GOAL = (0.4, 0.3, 0.15, math.pi / 2)
DURATION = 3.0
ZETA = 0.02
BANDS = ((4.0, 0.1), (4.0, 0.2), (7.0, 0.3))
JOINTS = ("joint_x", "joint_y", "joint_z", "joint_q")
SHAPED_KINDS = ("optimized", "auto", "zv", "zvd", "zvdd", "ei", "ei2", "ei3")
FIXED_PROFILES = ("default S-curve", "trapezoid", "cycloidal", "min-jerk quintic")


def liquid_config() -> cfg.PlannerConfig:
    """config/planner.yaml: the shipped defaults (the liquid-aware planner)."""
    return cfg.build_config(cfg.load_yaml_parameters(cfg.default_config_dir() / "planner.yaml"))


class MinimumJerk:
    """The minimum-jerk quintic 10 s^3 - 15 s^4 + 6 s^5 on every axis (a Trajectory)."""

    def __init__(self, start: Any, goal: Any, duration: float) -> None:
        self.joint_names = JOINTS
        self.start = np.asarray(start, float)
        self.distance = np.asarray(goal, float) - self.start
        self.duration = duration
        d, t3 = np.abs(self.distance), duration
        self.peak_velocity = 1.875 * d / t3
        self.peak_acceleration = 10.0 / math.sqrt(3.0) * d / t3**2
        self.peak_jerk = 60.0 * d / t3**3

    def at_time(self, t: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        s = np.clip(np.asarray(t, float) / self.duration, 0.0, 1.0)[..., None]
        T = self.duration
        p = self.start + self.distance * (10 * s**3 - 15 * s**4 + 6 * s**5)
        v = self.distance * (30 * s**2 - 60 * s**3 + 30 * s**4) / T
        a = self.distance * (60 * s - 180 * s**2 + 120 * s**3) / T**2
        return p, v, a


class RuckigPlan:
    """A ruckig.Trajectory as a Trajectory (at_time sampled point by point), with its exact
    peaks (bench/common.py's reading of its segment tables)."""

    def __init__(self, config: cfg.PlannerConfig, max_acceleration: Any | None = None) -> None:
        import ruckig

        sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
        from common import ruckig_input

        parameters = ruckig_input(config, DURATION, START, GOAL)
        if max_acceleration is not None:
            parameters.max_acceleration = [float(a) for a in max_acceleration]
        generator = ruckig.Ruckig(4)
        self.trajectory = ruckig.Trajectory(4)
        result = generator.calculate(parameters, self.trajectory)
        if result != ruckig.Result.Working:
            raise RuntimeError(f"ruckig.calculate returned {result}")
        self.joint_names = JOINTS
        self.duration = float(self.trajectory.duration)
        profiles = self.trajectory.profiles[0]
        self.peak_velocity = np.array([np.max(np.abs(p.v)) for p in profiles])
        self.peak_acceleration = np.array([np.max(np.abs(p.a)) for p in profiles])
        self.peak_jerk = np.array(
            [np.max(np.abs(np.asarray(p.j)[np.asarray(p.t) > 0]), initial=0.0) for p in profiles]
        )

    def at_time(self, t: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        times = np.atleast_1d(np.asarray(t, float))
        states = [self.trajectory.at_time(float(min(time_, self.duration))) for time_ in times]
        p = np.array([s[0] for s in states])
        v = np.array([s[1] for s in states])
        a = np.array([s[2] for s in states])
        return p, v, a


def hand_check(config: cfg.PlannerConfig) -> JointSpaceTrajectory:
    """The issue's hand check: least-peak-a S-curve per axis in T - 0.625 s, ZV^5 at 4 Hz."""
    shaper = binomial(4.0, ZETA, 5)
    profiles = []
    for q0, q1, v, a, j in zip(
        START, GOAL, config.max_velocity, config.max_acceleration, config.max_jerk, strict=True
    ):
        base = DoubleS.min_peak_acceleration(q0, q1, AxisLimits(v, a, j), DURATION - shaper.length)
        profiles.append(ShapedProfile(base, shaper))
    return JointSpaceTrajectory(JOINTS, tuple(profiles))


def fixed_plans(config: cfg.PlannerConfig) -> dict[str, Any]:
    """The plans that do not depend on the payload band."""

    def planned(**fields: Any) -> Any:
        request = PlanRequest(start=START, goal=GOAL, max_duration=DURATION, seed=1, **fields)
        return plan(request, config).trajectory

    least_a = {"objective": "peak_accel_normalized", "optimizer": "analytic"}
    plans: dict[str, Any] = {
        "default S-curve": planned(profile="scurve", **least_a),
        "trapezoid": planned(profile="trapezoid", **least_a),
        "cycloidal": planned(profile="cycloidal", **least_a),
        "min-jerk quintic": MinimumJerk(START, GOAL, DURATION),
        "one-third baseline": planned(
            profile="scurve", optimizer="none", objective="peak_accel_normalized"
        ),
        "hand check ZV^5 4 Hz": hand_check(config),
    }
    try:
        from arm_traj_planner.profiles import least_peak_acceleration_with_jerk_limit

        plans["Ruckig min_duration"] = RuckigPlan(config)
        tuned = [
            least_peak_acceleration_with_jerk_limit(abs(q1 - q0), DURATION, j) * (1 + 1e-9)
            for q0, q1, j in zip(START, GOAL, config.max_jerk, strict=True)
        ]
        plans["Ruckig a*(J) limits"] = RuckigPlan(config, tuned)
    except ImportError:
        print("(ruckig not installed: its rows are left out; see requirements/bench.txt)")
    return plans


def shaped_plans(config: cfg.PlannerConfig, frequency: float, band: float) -> dict[str, Any]:
    plans = {}
    for kind in SHAPED_KINDS:
        optimizer = "rtppso" if kind == "optimized" else "analytic"
        request = PlanRequest(
            start=START,
            goal=GOAL,
            max_duration=DURATION,
            profile="shaped",
            shaper=kind,
            optimizer=optimizer,
            objective="weighted",
            seed=1,
            vibration_frequency=frequency,
            vibration_damping=ZETA,
            vibration_band=band,
        )
        plans[f"shaped {kind}"] = plan(request, config).trajectory
    return plans


@dataclass(frozen=True)
class Row:
    name: str
    worst: float
    centre: float
    during: float
    accel: float
    jerk: float
    duration: float


def measure(name: str, trajectory: Any, model: PayloadModel, config: cfg.PlannerConfig) -> Row:
    reference = 4.0 * np.abs(np.subtract(GOAL, START)) / DURATION**2
    worst, _ = model.worst_in_band(trajectory)
    centre = float(model.spectrum(trajectory, [model.mode.frequency_hz])[0])
    during = model.displacement_during(trajectory)
    accel = float(np.max(np.asarray(trajectory.peak_acceleration) / reference))
    jerk = float(np.max(np.asarray(trajectory.peak_jerk) / np.array(config.max_jerk)))
    return Row(name, worst, centre, during, accel, jerk, float(trajectory.duration))


def print_table(title: str, rows: list[Row]) -> None:
    print(f"\n## {title}")
    print(
        "| plan | worst residual over band (um) | residual at f (um) | largest displacement "
        "during the move (um) | peak a (x 4D/T^2) | peak j (x j_max) | duration (s) |"
    )
    print("|---|---|---|---|---|---|---|")
    for row in rows:
        jerk = "inf" if not math.isfinite(row.jerk) else f"{row.jerk:.3f}"
        print(
            f"| {row.name} | {row.worst * 1e6:.4g} | {row.centre * 1e6:.4g} | "
            f"{row.during * 1e6:.4g} | {row.accel:.3f} | {jerk} | {row.duration:.4f} |"
        )


def band_table(
    config: cfg.PlannerConfig, fixed: dict[str, Any], frequency: float, band: float
) -> tuple[list[Row], dict[str, Any]]:
    model = PayloadModel(PayloadMode(frequency, ZETA, band), config.tool_offset)
    shaped = shaped_plans(config, frequency, band)
    plans = {**shaped, **fixed}
    rows = [measure(name, trajectory, model, config) for name, trajectory in plans.items()]
    print_table(
        f"default joint move, T = 3 s, mode {frequency:g} Hz +-{band:.0%}, zeta {ZETA}", rows
    )
    by_name = {row.name: row for row in rows}
    best_fixed = min(FIXED_PROFILES, key=lambda name: by_name[name].worst)
    default = by_name["shaped optimized"]
    print(f"\nbest fixed profile: {best_fixed} ({by_name[best_fixed].worst * 1e6:.4g} um)")
    print(
        f"shaped optimized: {default.worst * 1e6:.4g} um = 1/"
        f"{by_name[best_fixed].worst / default.worst:.0f} of the best fixed profile"
    )
    if "Ruckig min_duration" in by_name:
        ruckig = by_name["Ruckig min_duration"].worst
        print(f"                  = 1/{ruckig / default.worst:.0f} of Ruckig minimum_duration")
    within = np.all(
        np.asarray(plans["shaped optimized"].peak_acceleration)
        <= 2.0 * (4.0 * np.abs(np.subtract(GOAL, START)) / DURATION**2)
    )
    print(f"                  peak |a| <= 2.0 x 4D/T^2 on every axis: {bool(within)}")
    return rows, plans


def path_moves(config: cfg.PlannerConfig) -> None:
    """Line and arc: the shaped default against the paper's objective, tool on the path."""
    model = PayloadModel(PayloadMode(4.0, ZETA, 0.1), config.tool_offset)
    kinematics = GantryKinematics(config.tool_offset)
    centre = np.array([0.3, 0.3, 0.1])
    via = tuple(centre + 0.1 * np.array([math.cos(math.pi / 4), math.sin(math.pi / 4), 0.0]))
    moves = {
        "line": dict(motion="line", start=START, goal=(0.4, 0.3, 0.15, 1.5708)),
        "arc": dict(motion="arc", start=(0.4, 0.3, 0.1, 0.0), goal=(0.3, 0.4, 0.1, 0.5), via=via),
    }
    print("\n## Cartesian moves, T = 3 s, mode 4 Hz +-10 %, zeta 0.02")
    print(
        "| move | plan | worst residual (um) | largest displacement during (um) | "
        "peak a (m/s^2, worst axis) | tool off the path (um) | duration (s) |"
    )
    print("|---|---|---|---|---|---|---|")
    for name, fields in moves.items():
        results = {}
        for label, request_fields in (
            (
                "paper objective (scurve, peak_accel, rtppso)",
                dict(profile="scurve", objective="peak_accel"),
            ),
            ("shaped optimized (default)", dict(profile="shaped", objective="weighted")),
        ):
            result = plan(
                PlanRequest(seed=1, optimizer="rtppso", **request_fields, **fields), config
            )
            t = np.append(np.arange(0.0, result.duration, 1e-3), result.duration)
            tool = kinematics.joints_to_pose(result.trajectory.at_time(t)[0])[:, :3]
            start, goal = np.array(fields["start"][:3]), np.array(fields["goal"][:3])
            if name == "line":
                direction = (goal - start) / np.linalg.norm(goal - start)
                offsets = tool - start
                off = np.linalg.norm(offsets - np.outer(offsets @ direction, direction), axis=1)
            else:
                off = np.hypot(np.linalg.norm(tool - centre, axis=1) - 0.1, tool[:, 2] - 0.1)
            worst = model.residual(result.trajectory)
            results[label] = worst
            print(
                f"| {name} | {label} | {worst * 1e6:.4g} | "
                f"{model.displacement_during(result.trajectory) * 1e6:.4g} | "
                f"{np.max(result.peak_acceleration[:3]):.3f} | {off.max() * 1e6:.2g} | "
                f"{result.duration:.4f} |"
            )
        paper, shaped = results.values()
        print(f"| {name} | ratio shaped / paper | 1/{paper / shaped:.0f} | | | | |")


def batch_rate(config: cfg.PlannerConfig) -> None:
    """Candidate evaluations per second of the default plan's fitness (batch path), with the
    time of one closed-form S-curve batch of the same size as the same-run reference."""
    from arm_traj_planner.families import axis_limits_from
    from arm_traj_planner.objectives import Weights, model_evaluator
    from arm_traj_planner.payload import PayloadModel as Model
    from arm_traj_planner.shaped_family import ShapedJointFamily, ShaperDesign

    mode = PayloadMode(4.0, ZETA, 0.1)
    limits = axis_limits_from(config.max_velocity, config.max_acceleration, config.max_jerk)
    family = ShapedJointFamily(
        JOINTS, np.array(START), np.array(GOAL), limits, DURATION, ShaperDesign("optimized", mode)
    )
    weights = Weights(
        config.weight_acceleration,
        config.weight_jerk,
        config.weight_duration,
        config.weight_vibration or 0.02,
        config.payload_residual_tolerance,
    )
    fitness = family.fitness_function(
        "weighted", weights, model_evaluator(Model(mode, config.tool_offset))
    )
    rng = np.random.default_rng(0)
    bounds = family.bounds
    candidates = rng.uniform(bounds[:, 0], bounds[:, 1], size=(700, bounds.shape[0]))
    fitness(candidates[:10])
    began = time.perf_counter()
    fitness(candidates)
    elapsed = time.perf_counter() - began
    reference_fitness = family.reference_fitness_function(
        "weighted", weights, model_evaluator(Model(mode, config.tool_offset))
    )
    began = time.perf_counter()
    reference_fitness(candidates[:200])
    reference = (time.perf_counter() - began) / 200 * 700
    print(
        f"\n## Fitness evaluations (wall time; a shared machine halves it): "
        f"shaped optimized, 4 Hz +-10 %, 3 s move, "
        f"batch path: {700 / elapsed:.0f} candidates/s ({elapsed * 1e3:.0f} ms for 700); "
        f"same-run reference, the object path (decode + model per candidate): "
        f"{700 / reference:.0f} candidates/s; batch / object {reference / elapsed:.2f}x"
    )


def spectrum_png(path: str, plans: dict[str, Any], config: cfg.PlannerConfig) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    model = PayloadModel(PayloadMode(4.0, ZETA, 0.1), config.tool_offset)
    frequencies = np.linspace(0.5, 10.0, 951)
    figure, axes = plt.subplots(figsize=(13, 6.5))
    styles = ["-", "--", "-.", ":"]
    colours = plt.get_cmap("tab20")(np.linspace(0.0, 1.0, 20))
    for index, (name, trajectory) in enumerate(plans.items()):
        values = np.maximum(model.spectrum(trajectory, frequencies, 400.0), 1e-13)
        default = name == "shaped optimized"
        axes.semilogy(
            frequencies,
            values * 1e6,
            "-" if default else styles[index % 4],
            color="black" if default else colours[index % 20],
            linewidth=3.0 if default else 1.2,
            label=name + (" (the default)" if default else ""),
            zorder=3 if default else 2,
        )
    axes.axvspan(3.6, 4.4, color="0.85", zorder=0, label="the band, 4 Hz +-10 %")
    axes.set_xlabel("payload mode frequency (Hz), zeta 0.02")
    axes.set_ylabel("residual amplitude after the move (um)")
    axes.set_title(
        "Default joint move, T = 3 s: residual slosh vs mode frequency (plans for 4 Hz +-10 %)"
    )
    axes.set_ylim(1e-3, 3e4)
    axes.set_xlim(0.5, 10.0)
    axes.grid(True, which="both", alpha=0.3)
    axes.legend(fontsize=8, loc="center left", bbox_to_anchor=(1.01, 0.5))
    figure.tight_layout()
    figure.savefig(path, dpi=85)
    print(f"\nPNG: {path}")


def shaper_ratios() -> None:
    """The shapers alone (no base profile): worst residual ratio over the band for a zeta 0.02
    mode, designed for the liquid's 0.02 and for Klipper's DEFAULT_DAMPING_RATIO 0.1."""
    from arm_traj_planner.shaped_family import band_design
    from arm_traj_planner.shapers import named_shaper, zv_product

    print(
        "\n## Shapers alone: worst residual ratio (shaped / unshaped) over the band, mode zeta 0.02"
    )
    print(
        "| shaper | impulses | length at 4 Hz (s) | 4 Hz +-10 %, designed zeta 0.02 | "
        "designed zeta 0.1 (Klipper's default) | 4 Hz +-20 % | 7 Hz +-30 % |"
    )
    print("|---|---|---|---|---|---|---|")
    for name in ("zv", "zvd", "zvdd", "ei", "ei2", "ei3", "auto"):
        row = []
        for frequency, band, design_zeta in (
            (4.0, 0.1, ZETA),
            (4.0, 0.1, 0.1),
            (4.0, 0.2, ZETA),
            (7.0, 0.3, ZETA),
        ):
            mode = PayloadMode(frequency, design_zeta, band)
            if name == "auto":
                shaper = zv_product([frequency * r for r in band_design(mode)], design_zeta)
            else:
                shaper = named_shaper(name, frequency, design_zeta)
            grid = np.linspace(frequency * (1 - band), frequency * (1 + band), 201)
            row.append((shaper, float(np.max(shaper.ratio(grid, ZETA)))))
        first = row[0][0]
        print(
            f"| {name} | {len(first.times)} | {first.length:.3f} | "
            + " | ".join(f"{ratio:.3g}" for _, ratio in row)
            + " |"
        )


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--png", default="bench/vibration.png")
    parser.add_argument("--sim", action="store_true", help="also run on the simulated arm")
    parser.add_argument("--skip-model", action="store_true", help="only the --sim part")
    arguments = parser.parse_args(argv)
    config = liquid_config()
    print(f"machine: {os.cpu_count()} CPUs; timings are wall time: quiet the machine first")
    if not arguments.skip_model:
        fixed = fixed_plans(config)
        first_plans: dict[str, Any] = {}
        for frequency, band in BANDS:
            _, plans = band_table(config, fixed, frequency, band)
            if not first_plans:
                first_plans = plans
        path_moves(config)
        shaper_ratios()
        batch_rate(config)
        spectrum_png(arguments.png, first_plans, config)
    if arguments.sim:
        from vibration_sim import run_on_sim

        run_on_sim(config)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
