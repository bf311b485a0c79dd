"""Issue 6: random-move property checks of :func:`arm_traj_planner.planner.plan`.

    python bench/fuzz.py --cases 1000000 [--workers 2] [--seed 6] [--time-limit S]
    python bench/fuzz.py --seed 6 --case 1234        # replay one case, print its request
    python bench/fuzz.py --blended ...               # blended paths only (issue 13)
    python bench/fuzz.py --shaped ...                # every case with profile 'shaped'

One generator (:func:`make_case`) and one checker (:func:`run_case`) serve both this bench and
``test/test_fuzz.py``, which loads this file by path (``bench/`` is not a package). Case ``i``
of seed ``s`` depends on ``(s, i)`` only (``np.random.default_rng([s, i])``), so any violation
is reproduced by its two numbers, whatever the worker count or the order of the run.

Moves: joint moves with every profile (scurve, trapezoid, cycloidal), Cartesian lines and arcs
and multi-segment paths (scurve only, as the planner requires); optimisers none, analytic (joint
moves, objectives with a closed form), pso, rtppso, rtppso_literal and ga with small budgets,
seeded from the closed form and baseline or not; a few objectives besides the default.

Checks on every planned result (trajectory evaluated at 1 kHz plus its exact end):

- ``start_exact``/``end_exact``: joint positions (joint moves) or the tool pose through
  ``GantryKinematics(tool_offset).joints_to_pose`` (Cartesian) equal the request's start/goal
  to 1e-12;
- ``velocity``/``acceleration``/``jerk``: |v|, |a|, |j| <= limit * (1 + 1e-9) (no jerk
  check for the trapezoid, which has no jerk limit);
- ``accel_continuity`` (every jerk-limited profile: S-curves and cycloidal, all Cartesian
  moves): |a(t_k+1) - a(t_k)| <= j_max (t_k+1 - t_k) (1 + 1e-6);
- ``duration``: duration <= max_duration (exactly); ``duration_overrun`` counts the subset
  that exceeds it by more than round-off (relative 1e-12), to tell a real overrun apart;
- ``rest_at_ends``: velocity and acceleration exactly 0 at t = 0 and t = duration (trajectory
  and the published samples);
- ``positions``: every 1 kHz sample within the position limits (+- 1e-9, the planner's own
  tolerance);
- ``samples``: published sample times strictly increasing from 0 to the duration.

Blended paths (issue 13; kind ``blended``: 2-4 line segments, sometimes collinear or with an
arc stopped at both ends, a blend radius per inner waypoint drawn up to what its segments
allow, sometimes one value for all, sometimes a radius that breaks a rule; default or a
tight ``max_lateral_acceleration``; every fifth with profile ``shaped``; every fourth with
``blend_policy: objective``, the others ``always``) get the checks above plus:

- ``blend_deviation``: every 1 kHz tool point (forward kinematics of the joints) is on the
  polyline (1e-9 m) or within its corner's radius of the corner (the blend sphere);
- ``lateral``: the tool point's lateral acceleration (exact, from the joint states) <=
  ``max_lateral_acceleration`` * (1 + 1e-6);
- ``bad_radii_accepted``/``false_bad_radii``: a request whose radii break a rule (the
  generator knows: r_(k-1) + r_k < segment length, radii next to an arc 0, last 0, >= 0)
  is refused with INVALID_REQUEST naming blend_radii, and only such a request.

Checks on refusals:

- ``infeasible_claim``: Infeasible only with shortest_duration > max_duration; the same
  request re-planned with max_duration = shortest_duration (1 + 1e-6) must then succeed
  (``infeasible_not_reachable`` otherwise) and that near-limit result passes every check above;
- ``false_out_of_limits``/``missed_out_of_limits``: OutOfLimits only when the path leaves the
  box; the oracle is independent of the planner's geometry code (own line and circle-through-
  three-points formulas, 4001 points per segment) and says "clearly in" or "clearly out" only
  with a 1e-6 margin; between, either answer is accepted;
- ``unexpected_error``: any other exception (InvalidRequest on a request the generator made
  valid, internal errors). ``analytic`` without a closed form on a particular move (the
  closed-form profile of some axis breaks another limit) is counted, not a violation.
"""

from __future__ import annotations

import argparse
import math
import multiprocessing
import sys
import time
import traceback
from collections import Counter
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from arm_traj_planner.config import PlannerConfig, build_config, paper_config
from arm_traj_planner.families import ANALYTIC_OBJECTIVES
from arm_traj_planner.kinematics import GantryKinematics
from arm_traj_planner.planner import (
    Infeasible,
    InvalidRequest,
    OutOfLimits,
    PlanRequest,
    PlanResult,
    plan,
)

FloatArray = NDArray[np.float64]

DEFAULT_SEED = 6
CHECK_RATE_HZ = 1000.0
LIMIT_RTOL = 1e-9
CONTINUITY_RTOL = 1e-6
END_ATOL = 1e-12
POSITION_TOL = 1e-9  # planner.POSITION_TOLERANCE: round-off at a limit is not a violation
ORACLE_MARGIN = 1e-6  # the box oracle's undecided band, m or rad
ORACLE_SAMPLES = 4001
INFEASIBLE_RETRY_FACTOR = 1.0 + 1e-6
DURATION_ROUND_OFF = 1e-12  # duration_overrun: beyond round-off (duration itself is exact)

#: The default mix (fractions of cases) of bench and test: joint moves are ~10x cheaper to
#: plan than Cartesian ones (pattern search over the lambda shape), so they dominate.
DEFAULT_MIX: dict[str, float] = {
    "joint": 0.85,
    "line": 0.065,
    "arc": 0.065,
    "path": 0.02,
}
PROFILES = ("scurve", "trapezoid", "cycloidal")
SWARMS = ("pso", "rtppso", "rtppso_literal", "ga")
#: Small optimiser budgets (particles, iterations) and whether the swarm is seeded with the
#: closed form / baseline (unseeded swarms exercise the "no feasible candidate" fallback).
BUDGETS: tuple[tuple[int, int, bool], ...] = ((4, 3, True), (3, 2, False), (5, 4, True))

CHECKS = (
    "start_exact",
    "end_exact",
    "velocity",
    "acceleration",
    "jerk",
    "accel_continuity",
    "duration",
    "duration_overrun",
    "rest_at_ends",
    "positions",
    "samples",
    "infeasible_claim",
    "infeasible_not_reachable",
    "false_out_of_limits",
    "missed_out_of_limits",
    "unexpected_error",
    "blend_deviation",
    "lateral",
    "bad_radii_accepted",
    "false_bad_radii",
)
OUTCOMES = (
    "planned",
    "infeasible",
    "out_of_limits",
    "analytic_unavailable",
    "bad_radii",
    "reversal",
    "error",
)


@dataclass(frozen=True)
class Case:
    """One generated request and what the oracle knows about it."""

    seed: int
    index: int
    kind: str  # joint/<profile>, line, arc, path
    request: PlanRequest
    budget: tuple[int, int, bool]
    box: str  # "in", "out" or "edge" (oracle undecided)
    radii_valid: bool = True  # blended: do the radii keep every rule?
    lateral_limit: float = 0.0  # blended: max_lateral_acceleration (0 = the config's)
    blend_policy: str = "always"  # blended: the config's blend_policy


@dataclass
class Outcome:
    """What happened to one case: its outcome and the checks it broke (with details)."""

    case: Case
    outcome: str
    violations: dict[str, str] = field(default_factory=dict)


# ---------------------------------------------------------------------------------- generator


def _configs() -> dict[tuple[int, int, bool], PlannerConfig]:
    # Issue 3's settings (config.PAPER_SETTINGS): the fuzz's mix of profiles and objectives is
    # drawn over the paper's families; the liquid default 'shaped' is tested in test_shapers.py.
    return {
        budget: paper_config(
            {
                "optimizer_particles": budget[0],
                "optimizer_iterations": budget[1],
                "optimizer_seed_closed_form": budget[2],
                "optimizer_seed_baseline": budget[2],
            }
        )
        for budget in BUDGETS
    }


CONFIGS = _configs()
#: Blended cases also run with a tight lateral limit (m/s^2), the liquid's.
LATERAL_LIMITS = (0.0, 0.3)
LATERAL_CONFIGS = {
    (budget, lateral): build_config(
        {**CONFIGS[budget].values(), "max_lateral_acceleration": lateral}
    )
    for budget in BUDGETS
    for lateral in LATERAL_LIMITS
    if lateral > 0.0
}
BLEND_MIX: dict[str, float] = {"blended": 1.0}
BASE = paper_config()
LOW = np.array(BASE.position_min)
HIGH = np.array(BASE.position_max)
KINEMATICS = GantryKinematics(BASE.tool_offset)


def _kind_of(u: float, mix: dict[str, float]) -> str:
    total = sum(mix.values())
    edge = 0.0
    for kind, weight in mix.items():
        edge += weight / total
        if u < edge:
            return kind
    return next(reversed(mix))


def _point_in_box(rng: np.random.Generator, low: FloatArray, high: FloatArray) -> FloatArray:
    """Uniform in the box, with some coordinates on a limit or just outside it."""
    point = rng.uniform(low, high)
    roll = rng.random()
    if roll < 0.05:  # one coordinate exactly on a limit
        axis = int(rng.integers(low.size))
        point[axis] = (low if rng.random() < 0.5 else high)[axis]
    elif roll < 0.08:  # one coordinate outside, by up to 1 cm (or 0.05 rad)
        axis = int(rng.integers(low.size))
        excess = rng.uniform(1e-5, 1e-2 if axis < 3 else 5e-2)
        point[axis] = low[axis] - excess if rng.random() < 0.5 else high[axis] + excess
    return point


def _optimizer_and_objective(
    rng: np.random.Generator, joint: bool, profile: str
) -> tuple[str, str]:
    roll = rng.random()
    if roll < 0.25:
        optimizer = "none"
    elif roll < 0.4 and joint:
        optimizer = "analytic"
    else:
        optimizer = SWARMS[int(rng.integers(len(SWARMS)))]
    objective = "peak_accel_normalized"
    if rng.random() < 0.25:
        choices = ["peak_accel", "peak_jerk", "duration", "weighted"]
        if optimizer == "analytic":
            choices = [c for c in ANALYTIC_OBJECTIVES[profile] if c != objective]
        elif profile == "trapezoid":
            choices.remove("peak_jerk")
        objective = choices[int(rng.integers(len(choices)))]
    return optimizer, objective


def _arc_via(rng: np.random.Generator, p0: FloatArray, p1: FloatArray) -> FloatArray:
    """A via point off the chord p0-p1 (never collinear): the midpoint pushed sideways."""
    chord = p1 - p0
    length = float(np.linalg.norm(chord))
    if length < 1e-3:
        # Start and end (nearly) coincide: not an arc the planner can define. Make the end
        # differ; the caller re-reads p1.
        raise ValueError("chord too short")
    direction = chord / length
    side = rng.normal(size=3)
    side -= side.dot(direction) * direction
    side /= np.linalg.norm(side)
    bulge = rng.uniform(0.1, 1.0) * length / 2
    along = rng.uniform(-0.3, 0.3) * length / 2
    return (p0 + p1) / 2 + along * direction + bulge * side


def _tool_pose(rng: np.random.Generator) -> FloatArray:
    """A tool pose whose joints are mostly, not always, inside the box."""
    return _point_in_box(rng, LOW, HIGH)


def make_case(
    seed: int, index: int, mix: dict[str, float] | None = None, profile: str = ""
) -> Case:
    """Case ``index`` of run ``seed``: depends on these two numbers (and the mix) only.
    ``profile`` (``--shaped``: 'shaped', the shipped liquid default) replaces the profile of
    every joint, line, arc and path case; everything else about the case is unchanged."""
    case = _make_case(seed, index, mix)
    if not profile or case.kind == "blended":
        return case
    kind = f"joint/{profile}" if case.kind.startswith("joint/") else case.kind
    return replace(case, kind=kind, request=replace(case.request, profile=profile))


def _make_case(seed: int, index: int, mix: dict[str, float] | None) -> Case:
    rng = np.random.default_rng([seed, index])
    kind = _kind_of(float(rng.random()), mix or DEFAULT_MIX)
    budget = BUDGETS[int(rng.integers(len(BUDGETS)))]
    planner_seed = int(rng.integers(1, 2**31))
    max_duration = float(rng.uniform(0.2, 5.0))
    if kind == "joint":
        profile = PROFILES[int(rng.integers(len(PROFILES)))]
        start = _point_in_box(rng, LOW, HIGH)
        goal = _point_in_box(rng, LOW, HIGH)
        roll = rng.random()
        if roll < 0.1:  # some axes do not move
            still = rng.random(4) < 0.5
            goal[still] = start[still]
        elif roll < 0.12:  # nothing moves
            goal = start.copy()
        elif roll < 0.2:  # a tiny move
            goal = np.clip(start + rng.normal(0, 1e-4, 4), LOW, HIGH)
        optimizer, objective = _optimizer_and_objective(rng, True, profile)
        request = PlanRequest(
            start=_floats(start),
            goal=_floats(goal),
            motion="joint",
            max_duration=max_duration,
            profile=profile,
            optimizer=optimizer,
            objective=objective,
            seed=planner_seed,
        )
        return Case(seed, index, f"joint/{profile}", request, budget, _joint_box(start, goal))

    optimizer, objective = _optimizer_and_objective(rng, False, "scurve")
    start = _tool_pose(rng)
    if kind == "blended":
        return _blended_case(rng, seed, index, start, budget, planner_seed, optimizer, objective)
    if kind == "path":
        count = int(rng.integers(2, 4))
        kinds, ends, vias = [], [], []
        previous = start
        for _ in range(count):
            end = _tool_pose(rng)
            if rng.random() < 0.5:
                while np.linalg.norm(end[:3] - previous[:3]) < 1e-2:
                    end = _tool_pose(rng)
                kinds.append("arc")
                vias.append(_arc_via(rng, previous[:3], end[:3]))
            else:
                kinds.append("line")
            ends.append(end)
            previous = end
        max_duration = float(rng.uniform(0.5, 10.0))
        request = PlanRequest(
            start=_floats(start),
            motion="path",
            segment_motions=tuple(kinds),
            waypoints=_floats(np.concatenate(ends)),
            via=_floats(np.concatenate(vias)) if vias else (),
            max_duration=max_duration,
            optimizer=optimizer,
            objective=objective,
            seed=planner_seed,
        )
        segments = [
            (k, s, e, v)
            for k, s, e, v in zip(
                kinds, [start, *ends[:-1]], ends, _vias_in_order(kinds, vias), strict=True
            )
        ]
        return Case(seed, index, "path", request, budget, _cartesian_box(segments))

    goal = _tool_pose(rng)
    via: FloatArray | None = None
    if kind == "arc":
        while np.linalg.norm(goal[:3] - start[:3]) < 1e-2:
            goal = _tool_pose(rng)
        via = _arc_via(rng, start[:3], goal[:3])
    elif rng.random() < 0.05:  # a pure rotation of the tool about its own point
        goal[:3] = start[:3]
    request = PlanRequest(
        start=_floats(start),
        goal=_floats(goal),
        motion=kind,
        via=_floats(via) if via is not None else (),
        max_duration=max_duration,
        optimizer=optimizer,
        objective=objective,
        seed=planner_seed,
    )
    return Case(seed, index, kind, request, budget, _cartesian_box([(kind, start, goal, via)]))


def _blended_case(
    rng: np.random.Generator,
    seed: int,
    index: int,
    start: FloatArray,
    budget: tuple[int, int, bool],
    planner_seed: int,
    optimizer: str,
    objective: str,
) -> Case:
    """A path of line segments (sometimes one arc) with random blend radii."""
    count = int(rng.integers(2, 5))
    ends, kinds, vias = [], [], []
    previous = start
    for _ in range(count):
        end = _tool_pose(rng)
        roll = rng.random()
        if roll < 0.1 and ends:  # collinear with the previous segment (same direction)
            direction = previous[:3] - (ends[-2][:3] if len(ends) > 1 else start[:3])
            end[:3] = previous[:3] + rng.uniform(0.2, 1.0) * direction
        elif roll < 0.15:  # short segment
            end[:3] = previous[:3] + rng.normal(0.0, 0.01, 3)
        while np.linalg.norm(end[:3] - previous[:3]) < 1e-3:
            end = _tool_pose(rng)
        if rng.random() < 0.08:
            kinds.append("arc")
            vias.append(_arc_via(rng, previous[:3], end[:3]))
        else:
            kinds.append("line")
        ends.append(end)
        previous = end
    points = np.array([start, *ends])
    lengths = np.linalg.norm(np.diff(points[:, :3], axis=0), axis=1)
    radii = np.zeros(count)
    for k in range(count - 1):
        if kinds[k] == "arc" or kinds[k + 1] == "arc":
            continue
        room = min(lengths[k] - (radii[k - 1] if k else 0.0), lengths[k + 1]) * 0.999
        if rng.random() < 0.85 and room > 0.0:
            radii[k] = rng.uniform(0.0, min(room, 0.1)) if rng.random() < 0.8 else room
    valid = True
    roll = rng.random()
    if roll < 0.04:  # one radius too large for its segments
        k = int(rng.integers(count - 1))
        radii[k] = lengths[k] + lengths[k + 1]
        valid = False
    elif roll < 0.06:  # a negative radius
        radii[int(rng.integers(count - 1))] = -0.01
        valid = False
    elif roll < 0.07:  # the last radius not 0
        radii[-1] = 0.01
        valid = False
    elif roll < 0.09 and "arc" in kinds:  # a blend next to an arc
        k = kinds.index("arc")
        radii[max(0, k - 1) if k == count - 1 else k] = 1e-3
        valid = False
    blend_radii: tuple[float, ...] = _floats(radii)
    if valid and rng.random() < 0.2 and count > 1:
        # One value for every inner waypoint, if the smallest room allows it.
        one = float(np.min(radii[:-1])) if np.all(radii[:-1] > 0) else 0.0
        blend_radii = (one,)
        radii = np.array([one] * (count - 1) + [0.0])
    max_duration = float(rng.uniform(0.5, 8.0))
    lateral = LATERAL_LIMITS[int(rng.integers(len(LATERAL_LIMITS)))]
    request = PlanRequest(
        start=_floats(start),
        motion="path",
        segment_motions=tuple(kinds),
        waypoints=_floats(np.concatenate(ends)),
        via=_floats(np.concatenate(vias)) if vias else (),
        blend_radii=blend_radii,
        max_duration=max_duration,
        optimizer=optimizer,
        objective=objective,
        seed=planner_seed,
        # Every fifth case the shipped liquid profile (its lambda(t)-timed blends), drawn
        # from the index so that the other cases' random streams stay as they were.
        profile="shaped" if index % 5 == 4 else "",
    )
    box = _blended_box(kinds, points, np.asarray(radii), _vias_in_order(kinds, vias))
    # Every fourth case the shipped blend_policy 'objective' (blended or stop-and-go,
    # whichever the objective prefers or fits); the rest blend wherever a radius is given,
    # so that the blended plans themselves are checked.
    policy = "objective" if index % 4 == 3 else "always"
    return Case(seed, index, "blended", request, budget, box, valid, lateral, policy)


def _blended_box(
    kinds: Sequence[str], points: FloatArray, radii: FloatArray, vias: Sequence[Any]
) -> str:
    """The polyline's verdict, undecided within what a blend can change: it cuts a corner by
    at most its radius, and q there differs from the polyline's by at most the corner's q
    change over 2 r (the tool offset turns that into joint x, y)."""
    segments = [
        (kind, points[k], points[k + 1], via)
        for k, (kind, via) in enumerate(zip(kinds, vias, strict=True))
    ]
    verdict = _cartesian_box(segments)
    if not np.any(radii > 0):
        return verdict
    lengths = np.linalg.norm(np.diff(points[:, :3], axis=0), axis=1)
    q_rates = np.abs(np.diff(points[:, 3])) / np.maximum(lengths, 1e-300)
    slack = float(np.max(radii)) * (1.0 + BASE.tool_offset * 2.0 * float(np.max(q_rates)))
    lam = np.linspace(0.0, 1.0, ORACLE_SAMPLES)
    worst = -math.inf
    for kind, a, b, _ in segments:
        if kind != "line":
            continue
        pose = a + lam[:, None] * (b - a)
        joints = KINEMATICS.pose_to_joints(pose)
        worst = max(worst, float(np.max(np.maximum(LOW - joints, joints - HIGH))))
    if verdict == "out" and worst > slack + ORACLE_MARGIN:
        return "out"
    if verdict == "in" and worst < -(slack + ORACLE_MARGIN):
        return "in"
    return "edge" if verdict != "out" or worst <= slack + ORACLE_MARGIN else "out"


def _point_segment_distance(points: FloatArray, a: FloatArray, b: FloatArray) -> FloatArray:
    ab = b - a
    denominator = float(ab.dot(ab))
    t = (
        np.zeros(len(points))
        if denominator == 0
        else np.clip((points - a) @ ab / denominator, 0, 1)
    )
    return np.linalg.norm(points - (a + t[:, None] * ab), axis=1)


def _on_circle(points: FloatArray, p0: FloatArray, via: FloatArray, p1: FloatArray) -> FloatArray:
    """Which points lie on the circle through p0, via, p1 (1e-7 m), the oracle's formulas."""
    a, b = p0 - p1, via - p1
    cross = np.cross(a, b)
    centre = p1 + np.cross(a.dot(a) * b - b.dot(b) * a, cross) / (2.0 * cross.dot(cross))
    radius = float(np.linalg.norm(p0 - centre))
    normal = cross / np.linalg.norm(cross)
    relative = points - centre
    height = relative @ normal
    in_plane = np.linalg.norm(relative - height[:, None] * normal, axis=1)
    return (np.abs(height) < 1e-7) & (np.abs(in_plane - radius) < 1e-7)


def check_blended(
    result: PlanResult, request: PlanRequest, config: PlannerConfig
) -> dict[str, str]:
    """Deviation and lateral acceleration of a blended path (only its line legs: an arc's
    own deviation is the arc tests' business)."""
    broken: dict[str, str] = {}
    t, joints, joint_v, joint_a, _ = _states(result.trajectory)
    d = config.tool_offset
    q, qd, qdd = joints[:, 3], joint_v[:, 3], joint_a[:, 3]
    tool = KINEMATICS.joints_to_pose(joints)[:, :3]
    velocity = joint_v[:, :3].copy()
    velocity[:, 0] -= d * np.sin(q) * qd
    velocity[:, 1] += d * np.cos(q) * qd
    accel = joint_a[:, :3].copy()
    accel[:, 0] -= d * (np.cos(q) * qd**2 + np.sin(q) * qdd)
    accel[:, 1] -= d * (np.sin(q) * qd**2 - np.cos(q) * qdd)
    speed2 = np.einsum("ij,ij->i", velocity, velocity)
    moving = speed2 > 1e-16
    along = np.einsum("ij,ij->i", velocity, accel)
    lateral = np.zeros(len(t))
    lateral[moving] = np.linalg.norm(
        accel[moving] - (along[moving] / speed2[moving])[:, None] * velocity[moving], axis=1
    )
    points = np.array([request.start, *np.asarray(request.waypoints).reshape(-1, 4)])[:, :3]
    radii = list(request.blend_radii)
    if len(radii) == 1:
        radii = radii * (len(points) - 2) + [0.0]
    radii = radii or [0.0] * (len(points) - 1)
    kinds = list(request.segment_motions)
    on_line = np.full(len(t), np.inf)
    # Samples on an arc's circle are the arc's (not a blend's) business: not judged here.
    arc_rows = np.zeros(len(t), dtype=bool)
    vias = iter(np.asarray(request.via, dtype=float).reshape(-1, 3))
    for k, kind in enumerate(kinds):
        if kind == "line":
            on_line = np.minimum(on_line, _point_segment_distance(tool, points[k], points[k + 1]))
        else:
            arc_rows |= _on_circle(tool, points[k], next(vias), points[k + 1])
    inside = np.zeros(len(t), dtype=bool)
    for k, radius in enumerate(radii[:-1]):
        if radius > 0:
            inside |= np.linalg.norm(tool - points[k + 1], axis=1) <= radius * (1 + 1e-9)
    # The lateral limit is the blends' (an arc's corner speed is the arc planner's).
    limit = config.max_lateral_acceleration
    judged = inside & ~arc_rows
    if np.any(judged) and not float(lateral[judged].max()) <= limit * (1.0 + 1e-6):
        worst = float(lateral[judged].max())
        broken["lateral"] = f"lateral acceleration {worst:.6g} > {limit:.6g}"
    bad = (on_line > 1e-9) & ~inside & ~arc_rows
    if np.any(bad):
        row = int(np.flatnonzero(bad)[0])
        broken["blend_deviation"] = (
            f"tool {tool[row].round(6).tolist()} at t = {t[row]:.3f} s is {on_line[row]:.3g} m "
            "off the polyline and outside every blend sphere"
        )
    return broken


def _floats(values: Iterable[float]) -> tuple[float, ...]:
    """Plain floats (a readable, copy-pasteable repr of the request)."""
    return tuple(float(v) for v in values)


def _vias_in_order(kinds: Sequence[str], vias: Sequence[FloatArray]) -> list[FloatArray | None]:
    remaining = iter(vias)
    return [next(remaining) if kind == "arc" else None for kind in kinds]


# ------------------------------------------------------------------------------ box oracle


def _box_verdict(joints: FloatArray) -> str:
    """'in' if every point is inside by >= margin, 'out' if one is outside by > margin."""
    below = LOW - joints  # > 0 means outside
    above = joints - HIGH
    worst = float(np.max(np.maximum(below, above)))
    if worst > ORACLE_MARGIN:
        return "out"
    if worst < -ORACLE_MARGIN or (worst <= 0.0 and _only_exact_limits(joints)):
        return "in"
    return "edge"


def _only_exact_limits(joints: FloatArray) -> bool:
    # Points exactly on a limit (the generator puts coordinates there) are inside.
    return bool(np.all((joints >= LOW) & (joints <= HIGH)))


def _joint_box(start: FloatArray, goal: FloatArray) -> str:
    # Every joint profile is monotonic between its ends: the path stays in their hull.
    return _box_verdict(np.array([start, goal]))


def _circle_points(p0: FloatArray, via: FloatArray, p1: FloatArray, lam: FloatArray) -> FloatArray:
    """Points of the arc from p0 through via to p1 at arc-length fractions ``lam``."""
    a, b = p0 - p1, via - p1
    cross = np.cross(a, b)
    centre = p1 + np.cross(a.dot(a) * b - b.dot(b) * a, cross) / (2.0 * cross.dot(cross))
    radius = float(np.linalg.norm(p0 - centre))
    e1 = (p0 - centre) / radius
    normal = cross / np.linalg.norm(cross)
    e2 = np.cross(normal, e1)

    def angle(point: FloatArray, e2_: FloatArray) -> float:
        rel = point - centre
        return math.atan2(rel.dot(e2_), rel.dot(e1)) % (2 * math.pi)

    if angle(via, e2) > angle(p1, e2):
        e2 = -e2
    sweep = angle(p1, e2)
    theta = lam * sweep
    return centre + radius * (np.cos(theta)[:, None] * e1 + np.sin(theta)[:, None] * e2)


def _cartesian_box(segments: Sequence[tuple[str, FloatArray, FloatArray, Any]]) -> str:
    lam = np.linspace(0.0, 1.0, ORACLE_SAMPLES)
    verdicts = []
    offset = BASE.tool_offset
    for kind, start, end, via in segments:
        if kind == "line":
            points = start[:3] + lam[:, None] * (end[:3] - start[:3])
        else:
            points = _circle_points(start[:3], np.asarray(via), end[:3], lam)
        q = start[3] + lam * (end[3] - start[3])
        joints = np.column_stack(
            [points[:, 0] - offset * np.cos(q), points[:, 1] - offset * np.sin(q), points[:, 2], q]
        )
        verdicts.append(_box_verdict(joints))
    if "out" in verdicts:
        return "out"
    return "in" if all(v == "in" for v in verdicts) else "edge"


# -------------------------------------------------------------------------------- checker


def _goal_of(request: PlanRequest) -> FloatArray:
    if request.motion == "path":
        return np.asarray(request.waypoints, dtype=float)[-4:]
    return np.asarray(request.goal, dtype=float)


_LAST_STATES: list[Any] = [None, None]


def _states(trajectory: Any) -> tuple[FloatArray, ...]:
    """(t, positions, velocities, accelerations, jerks) at 1 kHz plus the exact end; the
    last trajectory's are kept (check_result and check_blended read the same samples)."""
    if _LAST_STATES[0] is trajectory:
        return _LAST_STATES[1]
    duration = float(trajectory.duration)
    t = np.append(np.arange(0.0, duration, 1.0 / CHECK_RATE_HZ), duration)
    if hasattr(trajectory, "state_at"):
        states = trajectory.state_at(t)
    else:
        states = (*trajectory.at_time(t), trajectory.jerk_at(t))
    _LAST_STATES[:] = [trajectory, (t, *states)]
    return _LAST_STATES[1]


def check_result(result: PlanResult, request: PlanRequest, config: PlannerConfig) -> dict[str, str]:
    """Every check on one planned result; returns {check: detail} of those it breaks."""
    broken: dict[str, str] = {}
    trajectory = result.trajectory
    duration = float(trajectory.duration)
    t, positions, velocities, accelerations, jerk = _states(trajectory)
    v_max = np.array(config.max_velocity)
    a_max = np.array(config.max_acceleration)
    j_max = np.array(config.max_jerk)
    joint = request.motion == "joint"
    profile = request.profile or config.profile

    start = np.asarray(request.start, dtype=float)
    goal = _goal_of(request)
    ends = positions[[0, -1]]
    reached = ends if joint else KINEMATICS.joints_to_pose(ends)
    for name, got, want in (("start_exact", reached[0], start), ("end_exact", reached[1], goal)):
        error = float(np.max(np.abs(got - want)))
        if not error <= END_ATOL:
            broken[name] = f"max |error| {error:.3g}"
    samples = result.samples
    for name, got, want in (
        ("start_exact", samples.positions[0], ends[0]),
        ("end_exact", samples.positions[-1], ends[1]),
    ):
        if name not in broken and not np.array_equal(got, want):
            broken[name] = "published sample differs from the trajectory's end point"

    for name, values, limit in (
        ("velocity", velocities, v_max),
        ("acceleration", accelerations, a_max),
    ):
        ratio = float(np.max(np.abs(values) / limit))
        if not ratio <= 1.0 + LIMIT_RTOL:
            broken[name] = f"peak |{name}|/limit = {ratio:.12g}"
    jerk_limited = not (joint and profile == "trapezoid")
    if jerk_limited:
        ratio = float(np.max(np.abs(jerk) / j_max))
        if not ratio <= 1.0 + LIMIT_RTOL:
            broken["jerk"] = f"peak |jerk|/limit = {ratio:.12g}"
        steps = np.abs(np.diff(accelerations, axis=0))
        allowed = j_max * np.diff(t)[:, None] * (1.0 + CONTINUITY_RTOL)
        if not np.all(steps <= allowed):
            row, axis = np.unravel_index(int(np.argmax(steps - allowed)), steps.shape)
            broken["accel_continuity"] = (
                f"|da| = {steps[row, axis]:.6g} > {allowed[row, axis]:.6g} on axis {axis} "
                f"at t = {t[row]:.6f} s (dt {t[row + 1] - t[row]:.3g} s)"
            )
    if not duration <= request.max_duration:
        ulps = (duration - request.max_duration) / math.ulp(request.max_duration)
        broken["duration"] = (
            f"{duration!r} > max_duration {request.max_duration!r} ({ulps:.0f} ulp)"
        )
        if not duration <= request.max_duration * (1.0 + DURATION_ROUND_OFF):
            broken["duration_overrun"] = broken["duration"]
    rest = np.concatenate(
        [
            velocities[[0, -1]],
            accelerations[[0, -1]],
            samples.velocities[[0, -1]],
            samples.accelerations[[0, -1]],
        ]
    )
    if np.any(rest != 0.0):
        broken["rest_at_ends"] = f"max |v or a| at an end {float(np.max(np.abs(rest))):.3g}"
    low, high = np.array(config.position_min), np.array(config.position_max)
    outside = float(np.max(np.maximum(low - positions, positions - high)))
    if outside > POSITION_TOL:
        broken["positions"] = f"a joint leaves its limits by {outside:.3g}"
    times = samples.time
    if not (times[0] == 0.0 and times[-1] == duration and np.all(np.diff(times) > 0)):
        broken["samples"] = "sample times not strictly increasing from 0 to the duration"
    return broken


def run_case(case: Case) -> Outcome:
    """Plan one case and check the result or the refusal against the oracle."""
    config = CONFIGS[case.budget]
    if case.lateral_limit > 0.0:
        config = LATERAL_CONFIGS[(case.budget, case.lateral_limit)]
    if case.kind == "blended":
        config = replace(config, blend_policy=case.blend_policy)
    request = case.request
    try:
        result = plan(request, config)
    except Infeasible as error:
        outcome = Outcome(case, "infeasible")
        if not case.radii_valid:
            outcome.violations["bad_radii_accepted"] = f"radii {request.blend_radii}: Infeasible"
            return outcome
        shortest = error.shortest_duration
        if not shortest > request.max_duration:
            outcome.violations["infeasible_claim"] = (
                f"shortest_duration {shortest!r} <= max_duration {request.max_duration!r}"
            )
            return outcome
        if case.box == "out":
            outcome.violations["missed_out_of_limits"] = "Infeasible, but the path leaves the box"
            return outcome
        retry = replace(request, max_duration=shortest * INFEASIBLE_RETRY_FACTOR)
        if retry.max_duration > 3600.0:
            return outcome
        try:
            result = plan(retry, config)
        except InvalidRequest as retry_error:
            if retry.optimizer == "analytic" and "no closed form" in retry_error.message:
                return outcome  # the closed form breaks a limit at the shortest duration
            outcome.violations["infeasible_not_reachable"] = (
                f"re-planned at {retry.max_duration!r} s: InvalidRequest: {retry_error}"
            )
            return outcome
        except Exception as retry_error:
            outcome.violations["infeasible_not_reachable"] = (
                f"re-planned at {retry.max_duration!r} s: {type(retry_error).__name__}: "
                f"{retry_error}"
            )
            return outcome
        checks = check_result(result, retry, config)
        if case.kind == "blended":
            checks.update(check_blended(result, retry, config))
        outcome.violations.update(
            {f"{k}": f"(re-planned at shortest duration) {v}" for k, v in checks.items()}
        )
        return outcome
    except OutOfLimits as error:
        outcome = Outcome(case, "out_of_limits")
        if not case.radii_valid:
            outcome.violations["bad_radii_accepted"] = f"radii {request.blend_radii}: OutOfLimits"
            return outcome
        if case.box == "in":
            outcome.violations["false_out_of_limits"] = str(error)
        return outcome
    except InvalidRequest as error:
        if request.optimizer == "analytic" and "no closed form" in error.message:
            return Outcome(case, "analytic_unavailable")
        if not case.radii_valid and "blend_radii" in error.message:
            return Outcome(case, "bad_radii")
        if case.radii_valid and "blend_radii" in error.message:
            return Outcome(case, "error", {"false_bad_radii": str(error)})
        if case.kind == "blended" and "turns back by" in error.message:
            return Outcome(case, "reversal")  # a blend reversing on itself: refused by rule
        return Outcome(case, "error", {"unexpected_error": f"InvalidRequest: {error}"})
    except Exception as error:  # anything else is a bug of the planner
        detail = "".join(traceback.format_exception_only(type(error), error)).strip()
        return Outcome(case, "error", {"unexpected_error": detail})
    outcome = Outcome(case, "planned", check_result(result, request, config))
    if case.kind == "blended":
        outcome.violations.update(check_blended(result, request, config))
        if not case.radii_valid:
            outcome.violations["bad_radii_accepted"] = f"radii {request.blend_radii} planned"
    if case.box == "out":
        outcome.violations["missed_out_of_limits"] = "planned, but the path leaves the box"
    return outcome


# ------------------------------------------------------------------------------- the bench


@dataclass
class Tally:
    """Counts of a run, mergeable across workers."""

    cases: int = 0
    outcomes: Counter[tuple[str, str]] = field(default_factory=Counter)  # (kind, outcome)
    violations: Counter[tuple[str, str]] = field(default_factory=Counter)  # (kind, check)
    #: "check [kind]" -> the first few (seed, case index, detail)
    examples: dict[str, list[tuple[int, int, str]]] = field(default_factory=dict)

    def add(self, outcome: Outcome, keep: int = 3) -> None:
        kind = outcome.case.kind
        self.cases += 1
        self.outcomes[(kind, outcome.outcome)] += 1
        for check, detail in outcome.violations.items():
            self.violations[(kind, check)] += 1
            examples = self.examples.setdefault(f"{check} [{kind}]", [])
            if len(examples) < keep:
                examples.append((outcome.case.seed, outcome.case.index, detail))

    def merge(self, other: Tally, keep: int = 3) -> None:
        self.cases += other.cases
        self.outcomes.update(other.outcomes)
        self.violations.update(other.violations)
        for check, examples in other.examples.items():
            mine = self.examples.setdefault(check, [])
            mine.extend(examples[: max(0, keep - len(mine))])


def run_cases(
    seed: int, indices: Iterable[int], mix: dict[str, float] | None = None, profile: str = ""
) -> Tally:
    tally = Tally()
    for index in indices:
        tally.add(run_case(make_case(seed, index, mix, profile)))
    return tally


#: The mix and profile override the workers of this run use (set by main before it forks).
_RUN_MIX: dict[str, float] = DEFAULT_MIX
_RUN_PROFILE = ""


def _chunk_worker(arguments: tuple[int, int, int]) -> Tally:
    seed, first, stop = arguments
    return run_cases(seed, range(first, stop), _RUN_MIX, _RUN_PROFILE)


def _chunks(seed: int, cases: int, size: int, start: int = 0) -> Iterator[tuple[int, int, int]]:
    """Chunks of the case indices start .. start + cases - 1."""
    stop = start + cases
    for first in range(start, stop, size):
        yield seed, first, min(stop, first + size)


def report(tally: Tally, elapsed: float, requested: int, workers: int) -> str:
    kinds = sorted({kind for kind, _ in tally.outcomes})
    lines = [
        f"cases run: {tally.cases} of {requested} requested, {workers} worker(s), "
        f"{elapsed:.1f} s, {tally.cases / elapsed:.1f} cases/s",
    ]
    if tally.cases < requested:
        projected = requested / (tally.cases / elapsed)
        lines.append(
            f"projected time for {requested} cases at this rate: {projected:.0f} s "
            f"({projected / 60:.1f} min)"
        )
    lines.append("")
    header = f"{'kind':<16}" + "".join(f"{name:>21}" for name in OUTCOMES)
    lines += ["outcomes per move kind", header]
    for kind in kinds:
        row = "".join(f"{tally.outcomes[(kind, name)]:>21}" for name in OUTCOMES)
        lines.append(f"{kind:<16}{row}")
    lines += ["", "violations per check and move kind (0 everywhere = no bug found)"]
    lines.append(f"{'check':<26}{'total':>8}" + "".join(f"{kind:>16}" for kind in kinds))
    for check in CHECKS:
        counts = [tally.violations[(kind, check)] for kind in kinds]
        row = "".join(f"{count:>16}" for count in counts)
        lines.append(f"{check:<26}{sum(counts):>8}{row}")
    total = sum(tally.violations.values())
    lines += ["", f"total violations: {total}"]
    for check, examples in tally.examples.items():
        for seed, index, detail in examples:
            lines.append(f"  {check}: seed {seed} case {index}: {detail}")
            flags = (" --blended" if "[blended]" in check else "") + (
                " --shaped" if _RUN_PROFILE == "shaped" else ""
            )
            lines.append(f"    replay: python bench/fuzz.py --seed {seed} --case {index}{flags}")
    return "\n".join(lines)


def replay(seed: int, index: int, mix: dict[str, float] | None = None, profile: str = "") -> int:
    case = make_case(seed, index, mix, profile)
    print(f"kind {case.kind}, budget {case.budget}, box oracle: {case.box}")
    print(
        f"config: build_config({{'optimizer_particles': {case.budget[0]}, "
        f"'optimizer_iterations': {case.budget[1]}, 'optimizer_seed_closed_form': "
        f"{case.budget[2]}, 'optimizer_seed_baseline': {case.budget[2]}}})"
    )
    if case.kind == "blended":
        print(
            f"radii valid: {case.radii_valid}, max_lateral_acceleration: {case.lateral_limit}, "
            f"blend_policy: {case.blend_policy}"
        )
    print(f"request: {case.request!r}")
    outcome = run_case(case)
    print(f"outcome: {outcome.outcome}")
    for check, detail in outcome.violations.items():
        print(f"VIOLATION {check}: {detail}")
    return 1 if outcome.violations else 0


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--cases", type=int, default=100_000)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--seed", type=int, default=DEFAULT_SEED)
    parser.add_argument("--chunk", type=int, default=500, help="cases per worker task")
    parser.add_argument(
        "--time-limit", type=float, default=0.0, help="s; stop after this (0 = run all)"
    )
    parser.add_argument("--case", type=int, default=None, help="replay one case")
    parser.add_argument(
        "--blended", action="store_true", help="blended paths only (issue 13's mix)"
    )
    parser.add_argument(
        "--start",
        type=int,
        default=0,
        help="first case index (split one long run over several processes or machines)",
    )
    parser.add_argument(
        "--shaped",
        action="store_true",
        help="profile 'shaped' (the shipped default) on every joint, line, arc and path case",
    )
    arguments = parser.parse_args(argv)
    global _RUN_MIX, _RUN_PROFILE
    _RUN_MIX = BLEND_MIX if arguments.blended else DEFAULT_MIX
    _RUN_PROFILE = "shaped" if arguments.shaped else ""
    if arguments.case is not None:
        return replay(arguments.seed, arguments.case, _RUN_MIX, _RUN_PROFILE)

    print(
        f"fuzz: seed {arguments.seed}, cases {arguments.start} .. "
        f"{arguments.start + arguments.cases - 1}, mix {_RUN_MIX}, budgets {BUDGETS}"
        + (f", every profile '{_RUN_PROFILE}'" if _RUN_PROFILE else ""),
        flush=True,
    )
    began = time.perf_counter()
    tally = Tally()
    chunks = _chunks(arguments.seed, arguments.cases, arguments.chunk, arguments.start)
    last_print = began
    with multiprocessing.get_context("fork").Pool(arguments.workers) as pool:
        for part in pool.imap_unordered(_chunk_worker, chunks):
            tally.merge(part)
            now = time.perf_counter()
            if now - last_print > 60.0:
                last_print = now
                print(
                    f"  {tally.cases} cases, {now - began:.0f} s, "
                    f"{sum(tally.violations.values())} violations",
                    flush=True,
                )
            if arguments.time_limit and now - began > arguments.time_limit:
                pool.terminate()
                break
    elapsed = time.perf_counter() - began
    print(report(tally, elapsed, arguments.cases, arguments.workers))
    return 1 if tally.violations else 0


if __name__ == "__main__":
    raise SystemExit(main())
