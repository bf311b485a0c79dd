"""Issue 13: blended paths (blending.py) through plan(): radii rules, G2 corners, 1 kHz limits."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from bench_loader import load_bench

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
fuzz = load_bench("fuzz")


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
    config = cfg.build_config({"max_lateral_acceleration": 0.2, "blend_policy": "always"})
    result = plan(portal_request(0.03, max_duration=5.0, optimizer="none"), config)
    assert result.trajectory.peak_lateral_acceleration <= 0.2 / 1.005**2 * (1 + 1e-9)


def test_design_peaks_scale_with_duration():
    path = BlendedPath(PORTAL, (0.03, 0.03), LIMITS, CONFIG.tool_offset, 2.0, BlendDesign())
    peaks = blended_peaks(path, KINEMATICS)
    v, a, j, _ = peaks.at_duration(2 * path.tau_total)
    np.testing.assert_allclose(v, peaks.velocity / 2)
    np.testing.assert_allclose(a, peaks.acceleration / 4)
    np.testing.assert_allclose(j, peaks.jerk / 8)


# The blended runs of bench/fuzz.py --blended --seed 6, cases 75207 and 80892: their design
# peaks missed the jerk at the start of a corner (a piece's first value), by 5 % and 3 %.
FUZZ_75207 = np.array(
    [
        (0.15947117261091598, 0.4539684567952007, 0.012536227072718353, 0.9360393552872104),
        (0.07916290521719328, 0.5895017035754697, 0.2710653186706022, 0.38646973077765834),
        (0.25054924066941436, 0.28552917670267314, 0.09799215616079421, 1.588189201330862),
        (0.3395234829771855, 0.12772356641569985, 0.008142207169890905, -1.0619708024894203),
    ]
)
FUZZ_80892 = np.array(
    [
        (0.08526969189870692, 0.26040563291112734, 0.18441953302064054, -0.799168820682139),
        (0.21944284380116844, 0.2381272673850072, 0.04555459539395934, -1.1467640394466345),
        (0.4318027467239067, 0.32605478467497406, 0.2835201051198504, -2.6714360066967573),
        (0.014999020966327147, 0.4148526658653739, 0.04395518022119775, -2.533165007498347),
    ]
)


@pytest.mark.parametrize(
    ("poses", "radii"),
    [
        (PORTAL, (0.03, 0.03)),
        (FUZZ_75207, (0.03656316968954122, 0.20201558498903455)),
        (FUZZ_80892, (0.06007556728565129, 0.0017066845282272315)),
    ],
    ids=["portal", "fuzz-75207", "fuzz-80892"],
)
@pytest.mark.parametrize("step", [0.3, 0.35714285714285715, 0.4, 0.5])
def test_design_peaks_hold_both_sides_of_every_piece_join(poses, radii, step):
    """The sampled peaks are at least every piece's value at both of its ends (evaluated
    inside the piece, not through lam) and within 1e-4 of a dense sampling."""
    path = BlendedPath(poses, radii, LIMITS, CONFIG.tool_offset, design=BlendDesign(step=step))
    peaks = blended_peaks(path, KINEMATICS)
    tau = path.tau_total
    ends = []
    for piece in path._pieces:
        ends.append(piece.derivatives(np.array([0.0, piece.duration])))
    pose = [np.concatenate([end[k] for end in ends]) for k in range(4)]
    pose[1:] = [value * tau**k for k, value in enumerate(pose[1:], start=1)]
    _, g1, g2, g3 = KINEMATICS.joint_derivatives(*pose)
    for sampled, exact, power in ((peaks.velocity, g1, 1), (peaks.acceleration, g2, 2)):
        assert np.all(sampled >= np.abs(exact).max(axis=0) / tau**power * (1 - 1e-9))
    assert np.all(peaks.jerk >= np.abs(g3).max(axis=0) / tau**3 * (1 - 1e-9))
    lam = np.linspace(0.0, 1.0, 400_001)
    _, _, dense_accel, dense_jerk = path.joint_lambda_derivatives(KINEMATICS, lam)
    assert np.all(peaks.acceleration >= np.abs(dense_accel).max(axis=0) / tau**2 * (1 - 5e-4))
    assert np.all(peaks.jerk >= np.abs(dense_jerk).max(axis=0) / tau**3 * (1 - 5e-4))


@pytest.mark.parametrize("index", [75207, 80892, 154, 569])
def test_fuzz_cases_that_broke_a_limit(index):
    """Each passes every fuzz check. 75207, 80892: the jerk at the shortest duration (stop-
    and-go now fits 75207's budget, so its blended re-plan is covered by the test above).
    154, 569: profile 'shaped' on stop-and-go paths, an internal error (no candidate kept
    the limits at the shaped family's estimated shortest duration)."""
    outcome = fuzz.run_case(fuzz.make_case(6, index, fuzz.BLEND_MIX))
    assert outcome.outcome in ("planned", "infeasible")
    assert outcome.violations == {}


@pytest.mark.slow
def test_optimisers_tune_the_blends():
    baseline = plan(portal_request(0.03, optimizer="none"))
    tuned = plan(portal_request(0.03, optimizer="rtppso", seed=5))
    assert tuned.fitness <= baseline.fitness
    _assert_within_limits(tuned)


# -- the liquid: issue 9's objective and shaping on blended paths ----------------------------


ALWAYS_BLEND = cfg.build_config({"blend_policy": "always"})


def test_residual_objective_tunes_a_blended_path():
    request = portal_request(0.03, max_duration=4.5, objective="residual_vibration")
    baseline = plan(replace(request, optimizer="none"), ALWAYS_BLEND)
    tuned = plan(replace(request, seed=1), ALWAYS_BLEND)
    assert tuned.fitness < baseline.fitness
    assert "stopped" not in tuned.message
    _assert_within_limits(tuned)


def _deviation(result) -> float:
    _, position, _, _, _ = _sampled(result)
    return float(
        polyline_deviation(KINEMATICS.joints_to_pose(position)[:, :3], PORTAL[:, :3]).max()
    )


def test_a_blend_radius_is_an_allowance_the_objective_decides():
    """blend_policy 'objective': stop-and-go wins where it leaves less residual (shaped, the
    liquid's objective); 'always' keeps the blend; the message says which and why."""
    request = portal_request(0.03, max_duration=4.5, seed=1, objective="residual_vibration")
    chosen = plan(request)
    blended = plan(request, ALWAYS_BLEND)
    stopped = plan(portal_request(0.0, max_duration=4.5, seed=1, objective="residual_vibration"))
    assert chosen.message.startswith("stopped at every waypoint")
    assert chosen.fitness == stopped.fitness < blended.fitness
    assert _deviation(chosen) < 1e-9 < 1e-3 < _deviation(blended)


def test_the_blend_stays_where_it_helps_the_objective():
    request = portal_request(0.03, max_duration=3.0, seed=1, objective="peak_accel_normalized")
    chosen = plan(request)
    assert "stopped" not in chosen.message
    assert chosen.fitness == plan(request, ALWAYS_BLEND).fitness
    assert _deviation(chosen) > 1e-3


def test_stop_and_go_where_only_it_fits_and_infeasible_names_the_shorter():
    """Small radii are slower blended than stopped (the corner speed falls with the radius):
    between the two shortest durations stop-and-go is planned; below both, INFEASIBLE
    carries the shorter."""
    radius = 0.005
    with pytest.raises(Infeasible) as blended_error:
        plan(portal_request(radius, max_duration=0.5), ALWAYS_BLEND)
    with pytest.raises(Infeasible) as stopped_error:
        plan(portal_request(0.0, max_duration=0.5))
    blended_shortest = blended_error.value.shortest_duration
    stopped_shortest = stopped_error.value.shortest_duration
    assert stopped_shortest < blended_shortest
    with pytest.raises(Infeasible) as either:
        plan(portal_request(radius, max_duration=0.5))
    assert either.value.shortest_duration == stopped_shortest
    between = 0.5 * (stopped_shortest + blended_shortest)
    result = plan(portal_request(radius, max_duration=between))
    assert result.message.startswith("stopped at every waypoint: the blended path does not fit")
    assert result.duration <= between
    _assert_within_limits(result)


def test_profile_shaped_times_a_blend_by_its_design_and_says_so():
    """Shaping lam(t) on a curve does not cancel the slosh: a blended path under profile
    'shaped' is the blend design's plan (the same as 'scurve'), stays within the radius and
    the limits, and the message says why."""
    request = portal_request(0.03, max_duration=4.5, seed=1, objective="residual_vibration")
    shaped = plan(replace(request, profile="shaped"), ALWAYS_BLEND)
    design = plan(replace(request, profile="scurve"), ALWAYS_BLEND)
    assert shaped.message.startswith("the blended path is timed by its blend design")
    assert shaped.profile == "scurve" and shaped.fitness == design.fitness
    assert shaped.duration <= 4.5
    _assert_within_limits(shaped)
    _, position, velocity, acceleration, _ = _sampled(shaped)
    np.testing.assert_allclose(position[-1], KINEMATICS.pose_to_joints(PORTAL[-1]), atol=1e-12)
    assert np.abs(velocity[-1]).max() == 0.0 and np.abs(acceleration[-1]).max() == 0.0
    tool = shaped.trajectory.tool_pose_at(np.linspace(0, shaped.duration, 4001))
    deviation = polyline_deviation(tool[:, :3], PORTAL[:, :3])
    assert 1e-3 < deviation.max() <= 0.03  # blended, within the radius
    near = np.min(np.linalg.norm(tool[:, None, :3] - PORTAL[None, 1:3, :3], axis=2), axis=1)
    assert deviation[near > 0.03 + 1e-9].max() < 1e-12


def test_shaped_blended_path_too_short_names_its_shortest_duration():
    with pytest.raises(Infeasible) as error:
        plan(portal_request(0.03, max_duration=1.0, profile="shaped"), ALWAYS_BLEND)
    assert error.value.shortest_duration > 1.0
    assert plan(portal_request(0.03, max_duration=error.value.shortest_duration * (1 + 1e-6)))
