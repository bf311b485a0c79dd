"""Cartesian moves through the one entry point plan(): line, arc and multi-segment paths.

Geometry is checked on the tool point (tool_offset 0.05 m from the Q axis, Q turning), limits
on every joint at 1 kHz, and every optimiser's result, not only the default's.
"""

from __future__ import annotations

import numpy as np
import pytest

from arm_traj_planner.config import paper_config
from arm_traj_planner.kinematics import GantryKinematics
from arm_traj_planner.planner import (
    Infeasible,
    InvalidRequest,
    OutOfLimits,
    PlanRequest,
    plan,
)

CONFIG = paper_config()  # issue 4's settings: scurve lambda(t), least peak |a|
KINEMATICS = GantryKinematics(CONFIG.tool_offset)
V_MAX = np.array(CONFIG.max_velocity)
A_MAX = np.array(CONFIG.max_acceleration)
J_MAX = np.array(CONFIG.max_jerk)
START = (0.1, 0.1, 0.05, 0.0)
GOAL = (0.4, 0.3, 0.15, 1.5708)


def tool_points(result) -> tuple[np.ndarray, np.ndarray]:
    t = np.append(np.arange(0.0, result.duration, 1e-3), result.duration)
    joints = result.trajectory.at_time(t)[0]
    return t, KINEMATICS.joints_to_pose(joints)


def assert_within_limits_at_1khz(result) -> None:
    t = np.append(np.arange(0.0, result.duration, 1e-3), result.duration)
    _, velocity, acceleration = result.trajectory.at_time(t)
    jerk = result.trajectory.jerk_at(t)
    assert np.all(np.abs(velocity) <= V_MAX), np.max(np.abs(velocity) / V_MAX)
    assert np.all(np.abs(acceleration) <= A_MAX), np.max(np.abs(acceleration) / A_MAX)
    assert np.all(np.abs(jerk) <= J_MAX), np.max(np.abs(jerk) / J_MAX)


@pytest.mark.parametrize("optimizer", ["none", "rtppso", "pso", "ga"])
def test_line_is_straight_to_the_micrometre_and_within_limits(optimizer):
    result = plan(
        PlanRequest(motion="line", start=START, goal=GOAL, optimizer=optimizer, seed=7), CONFIG
    )
    _, poses = tool_points(result)
    start, end = np.array(START[:3]), np.array(GOAL[:3])
    direction = (end - start) / np.linalg.norm(end - start)
    offsets = poses[:, :3] - start
    deviation = np.linalg.norm(offsets - np.outer(offsets @ direction, direction), axis=1)
    assert deviation.max() <= 1e-6
    np.testing.assert_allclose(poses[-1], GOAL, rtol=0, atol=1e-12)
    np.testing.assert_allclose(poses[0], START, rtol=0, atol=1e-12)
    assert result.duration == pytest.approx(3.0)
    np.testing.assert_array_equal(result.samples.velocities[-1], 0.0)
    assert_within_limits_at_1khz(result)
    assert result.fitness <= result.baseline_fitness + 1e-12


def test_quarter_arc_stays_on_its_circle_and_plane_and_passes_via():
    centre = np.array([0.3, 0.3, 0.1])
    start = (0.4, 0.3, 0.1, 0.0)
    goal = (0.3, 0.4, 0.1, 0.5)
    via = tuple(centre + 0.1 * np.array([np.cos(np.pi / 4), np.sin(np.pi / 4), 0.0]))
    result = plan(PlanRequest(motion="arc", start=start, goal=goal, via=via, seed=3), CONFIG)
    _, poses = tool_points(result)
    radius_error = np.abs(np.linalg.norm(poses[:, :3] - centre, axis=1) - 0.1)
    assert radius_error.max() <= 1e-6
    assert np.abs(poses[:, 2] - 0.1).max() <= 1e-6  # the arc's plane is z = 0.1
    assert np.min(np.linalg.norm(poses[:, :3] - np.array(via), axis=1)) < 2e-4  # 1 kHz spacing
    np.testing.assert_allclose(poses[-1], goal, rtol=0, atol=1e-12)
    assert_within_limits_at_1khz(result)


@pytest.mark.slow
def test_random_lines_and_arcs_never_break_a_limit():
    rng = np.random.default_rng(4)
    checked = 0
    for case in range(24):
        start = np.append(rng.uniform([0.1, 0.1, 0.05], [0.5, 0.5, 0.25]), rng.uniform(-2, 2))
        goal = np.append(rng.uniform([0.1, 0.1, 0.05], [0.5, 0.5, 0.25]), rng.uniform(-2, 2))
        fields = {"motion": "line"}
        if case % 2:
            middle = (start[:3] + goal[:3]) / 2 + rng.normal(0, 0.05, 3)
            fields = {"motion": "arc", "via": tuple(middle)}
        request = PlanRequest(
            start=tuple(start),
            goal=tuple(goal),
            max_duration=float(rng.uniform(0.8, 4.0)),
            optimizer=("none", "pso", "rtppso")[case % 3],
            seed=case + 1,
            **fields,
        )
        try:
            result = plan(request, CONFIG)
        except (Infeasible, OutOfLimits):
            continue
        checked += 1
        np.testing.assert_allclose(tool_points(result)[1][-1], goal, rtol=0, atol=1e-12)
        assert_within_limits_at_1khz(result)
    assert checked >= 12  # most random cases are plannable: the check is not vacuous


def test_multi_segment_path_rests_between_segments_and_ends_exactly():
    request = PlanRequest(
        motion="path",
        start=START,
        segment_motions=("line", "arc", "line"),
        waypoints=(0.3, 0.1, 0.05, 0.0, 0.3, 0.3, 0.05, 0.5, 0.1, 0.3, 0.1, 0.5),
        via=(0.4, 0.2, 0.05),
        max_duration=5.0,
        seed=2,
    )
    result = plan(request, CONFIG)
    assert result.duration == pytest.approx(5.0)
    pieces = result.trajectory.trajectory.pieces
    assert len(pieces) == 3
    junctions = np.cumsum([piece.duration for piece in pieces])[:-1]
    _, velocity, _ = result.trajectory.at_time(junctions)
    np.testing.assert_allclose(velocity, 0.0, atol=1e-12)
    np.testing.assert_allclose(tool_points(result)[1][-1], (0.1, 0.3, 0.1, 0.5), atol=1e-12)
    assert_within_limits_at_1khz(result)


def test_start_from_joint_states_is_converted_to_the_tool_pose():
    joints = KINEMATICS.pose_to_joints(np.array(START))
    result = plan(
        PlanRequest(motion="line", start=tuple(joints), goal=GOAL, start_is_joints=True), CONFIG
    )
    np.testing.assert_allclose(result.samples.positions[0], joints, atol=1e-12)


@pytest.mark.parametrize(
    ("fields", "error", "words"),
    [
        (
            {"motion": "arc", "via": (0.25, 0.2, 0.1), "goal": (0.4, 0.3, 0.15, 0.0)},
            InvalidRequest,
            "collinear",
        ),
        ({"motion": "arc", "via": START[:3]}, InvalidRequest, "coincides"),
        ({"motion": "arc"}, InvalidRequest, "needs via"),
        ({"motion": "line", "via": (0.2, 0.2, 0.1)}, InvalidRequest, "only for motion 'arc'"),
        (
            {"motion": "arc", "via": (0.05, 0.5, 0.1), "goal": (0.4, 0.1, 0.05, 0.0)},
            OutOfLimits,
            "leaves the workspace",
        ),
        ({"motion": "line", "profile": "cycloidal"}, InvalidRequest, "scurve"),
        ({"motion": "line", "optimizer": "analytic"}, InvalidRequest, "no closed form"),
        (
            {"motion": "path", "segment_motions": ("line",), "waypoints": (0.2,)},
            InvalidRequest,
            "waypoints needs 4",
        ),
        (
            {"motion": "path", "segment_motions": ("spline",), "waypoints": GOAL},
            InvalidRequest,
            "segment_motions[0]",
        ),
        ({"motion": "line", "waypoints": GOAL}, InvalidRequest, "for motion 'path'"),
    ],
)
def test_bad_cartesian_requests_name_the_problem(fields, error, words):
    request = {"start": START, "goal": GOAL, **fields}
    with pytest.raises(error) as raised:
        plan(PlanRequest(**request), CONFIG)
    assert words in raised.value.message


def test_too_short_for_a_line_reports_the_shortest_duration():
    with pytest.raises(Infeasible) as raised:
        plan(PlanRequest(motion="line", start=START, goal=GOAL, max_duration=0.3), CONFIG)
    assert raised.value.shortest_duration > 0.3
    longer = plan(
        PlanRequest(
            motion="line",
            start=START,
            goal=GOAL,
            max_duration=raised.value.shortest_duration,
            optimizer="none",
        ),
        CONFIG,
    )
    assert_within_limits_at_1khz(longer)
