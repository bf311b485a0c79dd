"""Shared helpers of the issue-3 benches (paper_tables.py, speed.py) and their tests.

Everything here drives the product the way a caller does: :func:`arm_traj_planner.planner.plan`
for our optimisers, and for the outside references (pyswarms, Ruckig) the same decision space
and fitness function that plan() builds (:func:`build_problem` repeats plan()'s few lines that
build a JointMoveFamily and its objective). Units: m, rad, s throughout.

Bench-only extras (requirements/bench.txt): ruckig, pyswarms. Each helper that needs one
returns None or raises ImportError with a message when it is missing; the package itself never
imports them.
"""

from __future__ import annotations

import logging
import math
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from arm_traj_planner.config import PlannerConfig, paper_config
from arm_traj_planner.families import FitnessFunction, JointMoveFamily, axis_limits_from
from arm_traj_planner.objectives import Weights
from arm_traj_planner.optimizers import PSO
from arm_traj_planner.planner import PlanRequest, PlanResult, plan, resolve_request
from arm_traj_planner.profiles import (
    cycloidal_least_peak_acceleration,
    least_peak_acceleration_with_jerk_limit,
    least_peak_jerk,
)

FloatArray = NDArray[np.float64]

# The default move of the brief (and of test_planner.py): m, m, m, rad; 3 s budget.
DEFAULT_START = (0.1, 0.1, 0.05, 0.0)
DEFAULT_GOAL = (0.4, 0.3, 0.15, 1.5708)
DEFAULT_DURATION = 3.0
PAPER_BUDGET = (7, 9)  # particles x iterations (Wu et al. section 4.1)
LARGE_BUDGET = (30, 100)
OUR_OPTIMIZERS = ("rtppso", "rtppso_literal", "pso", "ga")


def bench_config(
    budget: tuple[int, int] = PAPER_BUDGET, *, seeded: bool = True, **overrides: Any
) -> PlannerConfig:
    """Issue 3's PlannerConfig (config.PAPER_SETTINGS: the paper's S-curve, least normalised
    peak |a|) with a budget; ``seeded=False`` turns off both swarm seeds (closed form and
    baseline), so an optimiser starts from random candidates only."""
    values: dict[str, Any] = {
        "optimizer_particles": budget[0],
        "optimizer_iterations": budget[1],
        "optimizer_seed_closed_form": seeded,
        "optimizer_seed_baseline": seeded,
    }
    values.update(overrides)
    return paper_config(values)


def default_request(**fields: Any) -> PlanRequest:
    """The default move; ``fields`` override PlanRequest fields (profile, optimizer, ...)."""
    values: dict[str, Any] = {"start": DEFAULT_START, "goal": DEFAULT_GOAL}
    values.update(fields)
    return PlanRequest(**values)


@dataclass(frozen=True)
class Problem:
    """One request's decision space and fitness, as plan() builds them (fitness: model).

    fitness: the batch path plan() can use (JointMoveFamily.fitness_function);
    reference_fitness: the object path (decode every candidate), for checks.
    """

    family: JointMoveFamily
    objective: str
    fitness: FitnessFunction
    reference_fitness: FitnessFunction

    @property
    def bounds(self) -> FloatArray:
        """(dimension, 2) decision box."""
        return self.family.bounds


def build_problem(request: PlanRequest, config: PlannerConfig) -> Problem:
    """plan()'s family and objective for ``request`` (joint motion, fitness model)."""
    resolved = resolve_request(request, config)
    variable_duration = resolved.objective == "duration" or (
        resolved.objective == "weighted" and config.weight_duration > 0.0
    )
    family = JointMoveFamily(
        joint_names=tuple(config.joint_names),
        start=resolved.start,
        goal=resolved.goal,
        axis_limits=axis_limits_from(config.max_velocity, config.max_acceleration, config.max_jerk),
        profile=resolved.profile,
        max_duration=resolved.max_duration,
        variable_duration=variable_duration,
    )
    weights = Weights(config.weight_acceleration, config.weight_jerk, config.weight_duration)
    return Problem(
        family=family,
        objective=resolved.objective,
        fitness=family.fitness_function(resolved.objective, weights),
        reference_fitness=family.reference_fitness_function(resolved.objective, weights),
    )


def run_plan(request: PlanRequest, config: PlannerConfig) -> PlanResult:
    """plan(), named so a bench reads as what it does."""
    return plan(request, config)


# --------------------------------------------------------------------------- references


def distances(
    start: Sequence[float] = DEFAULT_START, goal: Sequence[float] = DEFAULT_GOAL
) -> FloatArray:
    """|goal - start| per axis (m, rad)."""
    return np.abs(np.asarray(goal, dtype=float) - np.asarray(start, dtype=float))


def least_acceleration_with_jerk(
    duration: float,
    config: PlannerConfig,
    start: Sequence[float] = DEFAULT_START,
    goal: Sequence[float] = DEFAULT_GOAL,
) -> FloatArray:
    """a*(J) per axis: the least peak |a| of a move in ``duration`` s under the jerk limit."""
    return np.array(
        [
            least_peak_acceleration_with_jerk_limit(float(d), duration, float(j))
            for d, j in zip(distances(start, goal), config.max_jerk, strict=True)
        ]
    )


def least_cycloidal_acceleration(
    duration: float, start: Sequence[float] = DEFAULT_START, goal: Sequence[float] = DEFAULT_GOAL
) -> FloatArray:
    """8 D / T^2 per axis: the least peak |a| of a cycloidal move (units/s^2)."""
    return np.array(
        [cycloidal_least_peak_acceleration(float(d), duration) for d in distances(start, goal)]
    )


def least_jerk(
    duration: float, start: Sequence[float] = DEFAULT_START, goal: Sequence[float] = DEFAULT_GOAL
) -> FloatArray:
    """32 D / T^3 per axis: the least peak |jerk| of a rest-to-rest move (units/s^3)."""
    return np.array([least_peak_jerk(float(d), duration) for d in distances(start, goal)])


@dataclass(frozen=True)
class RuckigMove:
    """Ruckig's trajectory for one move: exact per-axis peaks from its segment tables.

    peak_velocity, peak_acceleration, peak_jerk: (n_joints,) units/s, /s^2, /s^3;
    duration: s; calculate_time: s of wall time of one Ruckig.calculate() call.
    """

    peak_velocity: FloatArray
    peak_acceleration: FloatArray
    peak_jerk: FloatArray
    duration: float
    calculate_time: float


def ruckig_input(
    config: PlannerConfig,
    minimum_duration: float | None,
    start: Sequence[float] = DEFAULT_START,
    goal: Sequence[float] = DEFAULT_GOAL,
) -> Any:
    """A ruckig.InputParameter for a rest-to-rest move under the config's limits, with the
    default (time) synchronisation of every axis; raises ImportError without ruckig."""
    import ruckig

    joints = len(start)
    parameters = ruckig.InputParameter(joints)
    parameters.current_position = [float(v) for v in start]
    parameters.target_position = [float(v) for v in goal]
    parameters.current_velocity = [0.0] * joints
    parameters.current_acceleration = [0.0] * joints
    parameters.target_velocity = [0.0] * joints
    parameters.target_acceleration = [0.0] * joints
    parameters.max_velocity = list(config.max_velocity)
    parameters.max_acceleration = list(config.max_acceleration)
    parameters.max_jerk = list(config.max_jerk)
    if minimum_duration is not None:
        parameters.minimum_duration = float(minimum_duration)
    return parameters


def ruckig_move(
    config: PlannerConfig,
    minimum_duration: float | None,
    start: Sequence[float] = DEFAULT_START,
    goal: Sequence[float] = DEFAULT_GOAL,
) -> RuckigMove:
    """Plan the move with Ruckig (offline calculate()) and read its exact peaks."""
    import ruckig

    parameters = ruckig_input(config, minimum_duration, start, goal)
    joints = len(start)
    generator = ruckig.Ruckig(joints)
    trajectory = ruckig.Trajectory(joints)
    began = time.perf_counter()
    result = generator.calculate(parameters, trajectory)
    elapsed = time.perf_counter() - began
    if result != ruckig.Result.Working:
        raise RuntimeError(f"ruckig.calculate returned {result}")
    profiles = trajectory.profiles[0]  # one section (no intermediate waypoints)
    velocity, acceleration, jerk = [], [], []
    for profile in profiles:
        durations = np.asarray(profile.t)
        # Acceleration is piecewise linear and velocity piecewise quadratic with its extremes
        # where a = 0, i.e. at segment boundaries of a rest-to-rest profile: boundary values
        # are the exact peaks. Jerk is constant per segment; empty segments do not count.
        velocity.append(float(np.max(np.abs(profile.v))))
        acceleration.append(float(np.max(np.abs(profile.a))))
        jerk.append(float(np.max(np.abs(np.asarray(profile.j)[durations > 0.0]), initial=0.0)))
    return RuckigMove(
        np.array(velocity),
        np.array(acceleration),
        np.array(jerk),
        float(trajectory.duration),
        elapsed,
    )


def time_ruckig_calculate(
    config: PlannerConfig, minimum_duration: float | None, repeats: int
) -> float:
    """Median wall time (s) of one Ruckig.calculate() of the default move over ``repeats``."""
    import ruckig

    parameters = ruckig_input(config, minimum_duration)
    generator = ruckig.Ruckig(4)
    trajectory = ruckig.Trajectory(4)
    times = []
    for _ in range(repeats):
        began = time.perf_counter()
        generator.calculate(parameters, trajectory)
        times.append(time.perf_counter() - began)
    return float(np.median(times))


def pyswarms_minimize(
    fitness: FitnessFunction, bounds: FloatArray, budget: tuple[int, int], seed: int
) -> tuple[FloatArray, float]:
    """pyswarms' GlobalBestPSO configured like our PSO, on ``fitness``: (best x, best fitness).

    Same coefficients (w, c1, c2), velocity clamp (0.2 box widths, per dimension), clip to the
    box ("nearest"), swarm size and iterations; pyswarms evaluates its initial swarm in its
    first iteration, so it spends particles x iterations evaluations like ours. It draws from
    numpy's global random state, which this seeds. Raises ImportError without pyswarms.
    """
    from pyswarms.single import GlobalBestPSO

    logging.getLogger("pyswarms").setLevel(logging.ERROR)
    defaults = PSO.__init__.__kwdefaults__ or {}
    clamp = float(defaults["velocity_clamp"]) * (bounds[:, 1] - bounds[:, 0])
    np.random.seed(seed)
    optimizer = GlobalBestPSO(
        n_particles=budget[0],
        dimensions=bounds.shape[0],
        options={
            "w": float(defaults["inertia"]),
            "c1": float(defaults["cognitive"]),
            "c2": float(defaults["social"]),
        },
        bounds=(bounds[:, 0].copy(), bounds[:, 1].copy()),
        bh_strategy="nearest",
        velocity_clamp=(-clamp, clamp),
        vh_strategy="unmodified",
    )
    cost, position = optimizer.optimize(fitness, iters=budget[1], verbose=False)
    return np.asarray(position, dtype=float), float(cost)


# --------------------------------------------------------------------------- statistics


def median_iqr(values: Sequence[float] | FloatArray) -> tuple[float, float]:
    """(median, inter-quartile range) of a sample."""
    q1, median, q3 = np.percentile(np.asarray(values, dtype=float), [25, 50, 75])
    return float(median), float(q3 - q1)


def fmt(value: float, digits: int = 4) -> str:
    """A compact number for the tables ('inf' and 'nan' spelled out)."""
    if not math.isfinite(value):
        return str(value)
    return f"{value:.{digits}g}"


def print_table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> None:
    """Print a plain, aligned text table."""
    widths = [max(len(str(cell)) for cell in column) for column in zip(header, *rows, strict=True)]
    line = "  ".join(str(cell).ljust(width) for cell, width in zip(header, widths, strict=True))
    print(line)
    print("  ".join("-" * width for width in widths))
    for row in rows:
        print("  ".join(str(cell).ljust(width) for cell, width in zip(row, widths, strict=True)))
