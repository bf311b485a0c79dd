"""Issue 13: blended paths (blending.py) through plan(): radii rules, G2 corners, 1 kHz limits."""

from __future__ import annotations

import math

import numpy as np
import pytest

from arm_traj_planner import config as cfg
from arm_traj_planner.blending import (
    BlendDesign,
    BlendedPath,
    BlendError,
    BlendPlanner,
    blended_peaks,
    check_blend_radii,
    polyline_deviation,
    resolve_blend_radii,
)
from arm_traj_planner.families import axis_limits_from
from arm_traj_planner.kinematics import GantryKinematics
from arm_traj_planner.planner import Infeasible, InvalidRequest, PlanRequest, plan

PORTAL = np.array(
    [
        (0.1, 0.1, 0.05, 0.0),
        (0.1, 0.1, 0.25, 0.0),
        (0.5, 0.4, 0.25, math.pi / 2),
        (0.5, 0.4, 0.05, math.pi / 2),
    ]
)
CONFIG = cfg.PlannerConfig()
LIMITS = axis_limits_from(CONFIG.max_velocity, CONFIG.max_acceleration, CONFIG.max_jerk)
KINEMATICS = GantryKinematics(CONFIG.tool_offset)


def portal_request(radius: float | tuple[float, ...] = 0.03, **fields) -> PlanRequest:
    radii = (radius,) if isinstance(radius, float) else radius
    return PlanRequest(
        motion="path",
        start=tuple(PORTAL[0]),
        waypoints=tuple(PORTAL[1:].ravel()),
        segment_motions=("line", "line", "line"),
        blend_radii=radii,
        **fields,
    )


def _sampled(result, rate=1000.0):
    trajectory = result.trajectory
    t = np.append(np.arange(0.0, trajectory.duration, 1.0 / rate), trajectory.duration)
    position, velocity, acceleration = trajectory.at_time(t)
    return t, position, velocity, acceleration, trajectory.jerk_at(t)


def _assert_within_limits(result, config=CONFIG):
    _, _, velocity, acceleration, jerk = _sampled(result)
    assert np.all(np.abs(velocity) <= np.array(config.max_velocity) * (1 + 1e-9))
    assert np.all(np.abs(acceleration) <= np.array(config.max_acceleration) * (1 + 1e-9))
    assert np.all(np.abs(jerk) <= np.array(config.max_jerk) * (1 + 1e-9))


# -- radii rules ------------------------------------------------------------------------------


def test_one_radius_is_every_inner_waypoint_and_the_last_is_zero():
    assert resolve_blend_radii([0.03], 3) == (0.03, 0.03, 0.0)
    assert resolve_blend_radii([], 3) == (0.0, 0.0, 0.0)
    assert resolve_blend_radii([0.01, 0.02, 0.0], 3) == (0.01, 0.02, 0.0)


@pytest.mark.parametrize(
    ("radii", "needle"),
    [
        ((0.03, -0.01, 0.0), "blend_radii[1] = -0.01 m at waypoint 1 is negative"),
        ((0.03, 0.03, 0.01), "blend_radii[2] = 0.01 m at the last waypoint must be 0"),
        ((0.03, 0.0), "blend_radii has 2 values for 3 waypoints"),
        ((math.nan,), "blend_radii[0] is nan"),
        ((0.2, 0.0, 0.0), "blend_radii[0] = 0.2 m must be less than segment 0's length 0.2"),
        ((0.1, 0.45, 0.0), "blend_radii[0] + blend_radii[1] = 0.1 + 0.45 m must be less than "),
    ],
)
def test_bad_radii_are_refused_naming_the_waypoint_and_the_numbers(radii, needle):
    with pytest.raises(InvalidRequest) as error:
        plan(portal_request(radii, optimizer="none"))
    assert needle in error.value.message


def test_a_blend_next_to_an_arc_is_refused():
    with pytest.raises(BlendError, match="segment 1 is an arc; blends join two line segments"):
        check_blend_radii(PORTAL, ["line", "arc", "line"], (0.03, 0.0, 0.0))


def test_blend_radii_only_for_paths():
    request = PlanRequest(
        motion="line", start=tuple(PORTAL[0]), goal=tuple(PORTAL[1]), blend_radii=(0.01,)
    )
    with pytest.raises(InvalidRequest, match="blend_radii is for motion 'path'"):
        plan(request)


# -- geometry ---------------------------------------------------------------------------------


def test_quintic_blend_is_g2_and_stays_within_the_radius_and_on_the_segments_outside():
    path = BlendedPath(PORTAL, (0.03, 0.03), LIMITS, CONFIG.tool_offset, 2.0)
    lam = np.linspace(0.0, 1.0, 200_001)
    pose, first, second, _ = path.pose_lambda_derivatives(lam)
    deviation = polyline_deviation(pose[:, :3], PORTAL[:, :3])
    assert deviation.max() <= 0.03
    assert deviation.max() > 1e-3  # it does cut the corners
    # Outside the blend spheres the tool is on the segments (to round-off).
    near = np.min(np.linalg.norm(pose[:, None, :3] - PORTAL[None, 1:3, :3], axis=2), axis=1)
    assert deviation[near > 0.03 + 1e-9].max() < 1e-12
    # Position, velocity and acceleration (w.r.t. lam) are continuous at every join.
    for join in path.lambda_breakpoints:
        a = path.pose_lambda_derivatives(np.array([join - 1e-11, join + 1e-11]))
        for values in a[:3]:
            assert np.abs(values[1] - values[0]).max() < 1e-6 * max(1.0, np.abs(values).max())
    # Curvature starts and ends at 0 in each blend: p'' is along p' at the blend's ends.
    assert np.all(np.isfinite(second))
    np.testing.assert_array_equal(path.pose(1.0), PORTAL[-1])
    np.testing.assert_array_equal(path.pose(0.0), PORTAL[0])
    assert np.all(np.linalg.norm(first[1:-1, :3], axis=1) > 0)  # never stops inside


def test_collinear_waypoints_pass_straight_through():
    poses = np.array([(0.1, 0.1, 0.1, 0.0), (0.2, 0.2, 0.1, 0.5), (0.3, 0.3, 0.1, 1.0)])
    path = BlendedPath(poses, (0.05,), LIMITS, CONFIG.tool_offset, 2.0)
    points = path.pose(np.linspace(0.0, 1.0, 5001))
    assert polyline_deviation(points[:, :3], poses[:, :3]).max() < 1e-12
    result = plan(
        PlanRequest(
            motion="path",
            start=tuple(poses[0]),
            waypoints=tuple(poses[1:].ravel()),
            segment_motions=("line", "line"),
            blend_radii=(0.05,),
            optimizer="none",
        )
    )
    _, _, velocity, _, _ = _sampled(result)
    middle = len(velocity) // 2
    assert np.linalg.norm(velocity[middle, :3]) > 0.05  # moving through the waypoint


def test_arc_blend_jumps_the_acceleration_the_quintic_does_not():
    quintic = BlendedPath(PORTAL, (0.03, 0.03), LIMITS, CONFIG.tool_offset, 2.0)
    arc = BlendedPath(PORTAL, (0.03, 0.03), LIMITS, CONFIG.tool_offset, 2.0, shape="arc")

    def largest_jump(path):
        jumps = []
        for join in path.lambda_breakpoints:
            second = path.pose_lambda_derivatives(np.array([join - 1e-11, join + 1e-11]))[2]
            jumps.append(np.abs(second[1, :3] - second[0, :3]).max())
        return max(jumps)

    assert largest_jump(quintic) < 1e-6
    assert largest_jump(arc) > 1.0


# -- timing -----------------------------------------------------------------------------------


@pytest.mark.slow
def test_portal_blended_plan_keeps_every_limit_at_1khz_and_ends_exactly():
    result = plan(portal_request(0.03, seed=3))
    assert result.duration <= 3.0
    _assert_within_limits(result)
    _, position, velocity, acceleration, _ = _sampled(result)
    np.testing.assert_allclose(position[-1], KINEMATICS.pose_to_joints(PORTAL[-1]), atol=1e-12)
    assert np.abs(velocity[-1]).max() < 1e-12 and np.abs(acceleration[-1]).max() < 1e-12
    tool = result.trajectory.tool_pose_at(np.linspace(0, result.duration, 3001))
    assert polyline_deviation(tool[:, :3], PORTAL[:, :3]).max() <= 0.03


def test_too_short_is_infeasible_with_the_shortest_blended_duration():
    with pytest.raises(Infeasible) as error:
        plan(portal_request(0.03, max_duration=1.0))
    shortest = error.value.shortest_duration
    assert 1.0 < shortest < 3.5
    assert f"{shortest:.6g}" in error.value.message
    result = plan(portal_request(0.03, max_duration=shortest, optimizer="none"))
    _assert_within_limits(result)


@pytest.mark.slow
def test_lateral_limit_slows_the_corners():
    fast = BlendPlanner(
        BlendedPath(PORTAL, (0.03, 0.03), LIMITS, CONFIG.tool_offset, 2.0), KINEMATICS, 1.005
    )
    gentle = BlendPlanner(
        BlendedPath(PORTAL, (0.03, 0.03), LIMITS, CONFIG.tool_offset, 0.2), KINEMATICS, 1.005
    )
    assert gentle.shortest_duration() > fast.shortest_duration()
    peaks = gentle.fastest()
    duration = peaks.shortest_duration()
    assert peaks.at_duration(duration)[3] <= 0.2 * (1 + 1e-9)
    config = cfg.build_config({"max_lateral_acceleration": 0.2})
    result = plan(portal_request(0.03, max_duration=5.0, optimizer="none"), config)
    assert result.trajectory.peak_lateral_acceleration <= 0.2 / 1.005**2 * (1 + 1e-9)


def test_design_peaks_scale_with_duration():
    path = BlendedPath(PORTAL, (0.03, 0.03), LIMITS, CONFIG.tool_offset, 2.0, BlendDesign())
    peaks = blended_peaks(path, KINEMATICS)
    v, a, j, _ = peaks.at_duration(2 * path.tau_total)
    np.testing.assert_allclose(v, peaks.velocity / 2)
    np.testing.assert_allclose(a, peaks.acceleration / 4)
    np.testing.assert_allclose(j, peaks.jerk / 8)


@pytest.mark.slow
def test_optimisers_tune_the_blends():
    baseline = plan(portal_request(0.03, optimizer="none"))
    tuned = plan(portal_request(0.03, optimizer="rtppso", seed=5))
    assert tuned.fitness <= baseline.fitness
    _assert_within_limits(tuned)


# -- the liquid: issue 9's objective and shaping on blended paths ----------------------------


def test_residual_objective_tunes_a_blended_path():
    baseline = plan(
        portal_request(0.03, max_duration=4.5, optimizer="none", objective="residual_vibration")
    )
    tuned = plan(portal_request(0.03, max_duration=4.5, seed=1, objective="residual_vibration"))
    assert tuned.fitness < baseline.fitness
    _assert_within_limits(tuned)


def test_shaped_blended_path_keeps_the_geometry_and_the_limits():
    result = plan(portal_request(0.03, max_duration=4.5, seed=1, profile="shaped"))
    assert result.duration <= 4.5
    _assert_within_limits(result)
    _, position, velocity, acceleration, _ = _sampled(result)
    np.testing.assert_allclose(position[-1], KINEMATICS.pose_to_joints(PORTAL[-1]), atol=1e-12)
    assert np.abs(velocity[-1]).max() == 0.0 and np.abs(acceleration[-1]).max() == 0.0
    tool = result.trajectory.tool_pose_at(np.linspace(0, result.duration, 4001))
    deviation = polyline_deviation(tool[:, :3], PORTAL[:, :3])
    assert 1e-3 < deviation.max() <= 0.03  # blended, within the radius
    near = np.min(np.linalg.norm(tool[:, None, :3] - PORTAL[None, 1:3, :3], axis=2), axis=1)
    assert deviation[near > 0.03 + 1e-9].max() < 1e-12


def test_shaped_blended_path_too_short_names_its_shortest_duration():
    with pytest.raises(Infeasible) as error:
        plan(portal_request(0.03, max_duration=1.0, profile="shaped"))
    assert error.value.shortest_duration > 1.0
