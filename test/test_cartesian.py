"""Path-parameter trajectories (cartesian.py): geometry kept in time, exact derivatives, limits."""

from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.typing import NDArray

from arm_traj_planner.cartesian import (
    DURATION_MARGIN,
    CartesianSegment,
    MultiSegmentTrajectory,
    PathTrajectory,
    SegmentPlanner,
    check_segment_position_limits,
    plan_path,
    plan_segment_lambda,
    shortest_segment_duration,
)
from arm_traj_planner.kinematics import GantryKinematics, JointLimitError, JointLimits
from arm_traj_planner.paths import ArcPath, LinePath, PathError
from arm_traj_planner.profiles import AxisLimits, Cycloidal, DoubleS, InfeasibleError
from arm_traj_planner.trajectory import Trajectory, sample

FloatArray = NDArray[np.float64]

LIMITS = (
    AxisLimits(0.5, 2.0, 20.0),
    AxisLimits(0.5, 2.0, 20.0),
    AxisLimits(0.5, 2.0, 20.0),
    AxisLimits(3.0, 10.0, 100.0),
)
V_MAX = np.array([limit.v_max for limit in LIMITS])
A_MAX = np.array([limit.a_max for limit in LIMITS])
J_MAX = np.array([limit.j_max for limit in LIMITS])
RATE_HZ = 1000.0


def times_1khz(duration: float) -> FloatArray:
    """Uniform 1 kHz samples from 0 plus the exact end time, s."""
    return np.append(np.arange(0.0, duration, 1.0 / RATE_HZ), duration)


def limit_ratios(trajectory: PathTrajectory | MultiSegmentTrajectory) -> FloatArray:
    """Largest |v|/v_max, |a|/a_max, |j|/j_max over joints at 1 kHz (3,)."""
    _, velocity, acceleration, jerk = trajectory.state_at(times_1khz(trajectory.duration))
    return np.array(
        [
            (np.abs(velocity) / V_MAX).max(),
            (np.abs(acceleration) / A_MAX).max(),
            (np.abs(jerk) / J_MAX).max(),
        ]
    )


def distance_from_line(points: FloatArray, start: FloatArray, end: FloatArray) -> FloatArray:
    direction = (end - start) / np.linalg.norm(end - start)
    offsets = points - start
    return np.linalg.norm(offsets - np.outer(offsets @ direction, direction), axis=1)


# ------------------------------------------------------------------------------ line in time


@pytest.mark.parametrize("offset", [0.0, 0.05])
def test_line_with_q_turn_stays_on_line(offset: float) -> None:
    kinematics = GantryKinematics(tool_offset=offset)
    start = np.array([0.1, 0.1, 0.3])
    end = np.array([0.5, 0.4, 0.2])
    segment = CartesianSegment(LinePath(start, end), q_start=-0.5, q_end=1.0)  # Q turns 1.5 rad
    shortest = shortest_segment_duration(segment, kinematics, LIMITS)
    trajectory = plan_path([segment], kinematics, LIMITS, shortest * 1.2)
    assert isinstance(trajectory, PathTrajectory)
    assert isinstance(trajectory, Trajectory)
    t = times_1khz(trajectory.duration)
    pose = trajectory.tool_pose_at(t)
    deviation = distance_from_line(pose[:, :3], start, end)
    assert deviation.max() <= 1e-6
    # Tool progresses monotonically along the line; Q is linear in the same lam.
    along = (pose[:, :3] - start) @ (end - start) / np.sum((end - start) ** 2)
    assert np.all(np.diff(along) >= -1e-12)
    np.testing.assert_allclose(pose[:, 3], -0.5 + 1.5 * along, atol=1e-12)
    # End pose exact, rest at both ends.
    final_pose = trajectory.tool_pose_at(trajectory.duration)
    np.testing.assert_allclose(final_pose, [*end, 1.0], atol=1e-12, rtol=0)
    np.testing.assert_allclose(trajectory.tool_pose_at(0.0), [*start, -0.5], atol=1e-12, rtol=0)
    for time in (0.0, trajectory.duration):
        _, velocity, acceleration = trajectory.at_time(time)
        np.testing.assert_allclose(velocity, 0.0, atol=1e-12)
        np.testing.assert_allclose(acceleration, 0.0, atol=1e-12)
    assert np.all(limit_ratios(trajectory) <= 1.0)


def test_offset_couples_q_turn_into_joint_x_y() -> None:
    """With an offset, joints x/y differ from the tool path by offset*(cos q, sin q)."""
    kinematics = GantryKinematics(tool_offset=0.05)
    segment = CartesianSegment(LinePath([0.2, 0.2, 0.2], [0.3, 0.2, 0.2]), 0.0, 1.5)
    trajectory = plan_path([segment], kinematics, LIMITS, 2.0)
    t = np.linspace(0.0, 2.0, 101)
    joints = trajectory.at_time(t)[0]
    pose = trajectory.tool_pose_at(t)
    np.testing.assert_allclose(joints[:, 0], pose[:, 0] - 0.05 * np.cos(pose[:, 3]), atol=1e-15)
    np.testing.assert_allclose(joints[:, 1], pose[:, 1] - 0.05 * np.sin(pose[:, 3]), atol=1e-15)
    assert np.ptp(joints[:, 1]) > 0.04  # joint y moves although the tool line is along x


def test_time_shapes_and_rest_outside() -> None:
    segment = CartesianSegment(LinePath([0.0, 0.0, 0.0], [0.2, 0.1, 0.0]), 0.0, 0.3)
    trajectory = plan_path([segment], GantryKinematics(0.05), LIMITS, 1.5)
    position, velocity, acceleration = trajectory.at_time(0.4)
    assert position.shape == velocity.shape == acceleration.shape == (4,)
    assert trajectory.jerk_at(0.4).shape == (4,)
    position, velocity, acceleration = trajectory.at_time(np.array([0.1, 0.2, 0.3]))
    assert position.shape == velocity.shape == acceleration.shape == (3, 4)
    assert trajectory.jerk_at(np.array([0.1, 0.2])).shape == (2, 4)
    before, after = trajectory.at_time(np.array([-1.0, 10.0]))[0]
    np.testing.assert_array_equal(before, trajectory.at_time(0.0)[0])
    np.testing.assert_array_equal(after, trajectory.at_time(1.5)[0])
    assert not trajectory.at_time(10.0)[1].any()
    assert trajectory.joint_names == ("x", "y", "z", "q")


# ------------------------------------------------------------------------------- arc in time


def circle_through(p1: FloatArray, p2: FloatArray, p3: FloatArray) -> tuple[FloatArray, float]:
    normal = np.cross(p2 - p1, p3 - p1)
    matrix = np.array([2.0 * (p2 - p1), 2.0 * (p3 - p1), normal])
    rhs = np.array([p2 @ p2 - p1 @ p1, p3 @ p3 - p1 @ p1, normal @ p1])
    centre = np.linalg.solve(matrix, rhs)
    return centre, float(np.linalg.norm(p1 - centre))


@pytest.mark.parametrize(
    ("p1", "via", "p3"),
    [
        # quarter arc, radius 0.1 m, horizontal
        (
            [0.4, 0.3, 0.2],
            [0.3 + 0.1 / math.sqrt(2), 0.3 + 0.1 / math.sqrt(2), 0.2],
            [0.3, 0.4, 0.2],
        ),
        # tilted arc of about 1.52 pi (via on the far side of the chord)
        ([0.35, 0.3, 0.3], [0.25, 0.3, 0.25], [0.3, 0.35, 0.35]),
    ],
)
@pytest.mark.parametrize("offset", [0.0, 0.05])
def test_arc_in_time_stays_on_circle(
    p1: list[float], via: list[float], p3: list[float], offset: float
) -> None:
    start, middle, end = np.array(p1), np.array(via), np.array(p3)
    arc = ArcPath.through(start, middle, end)
    kinematics = GantryKinematics(offset)
    segment = CartesianSegment(arc, 0.2, -0.6)
    shortest = shortest_segment_duration(segment, kinematics, LIMITS)
    trajectory = plan_path([segment], kinematics, LIMITS, shortest * 1.1)
    pose = trajectory.tool_pose_at(times_1khz(trajectory.duration))[:, :3]
    centre, radius = circle_through(start, middle, end)
    normal = np.cross(middle - start, end - start)
    normal /= np.linalg.norm(normal)
    assert np.abs(np.linalg.norm(pose - centre, axis=1) - radius).max() <= 1e-6
    assert np.abs((pose - centre) @ normal).max() <= 1e-6
    # Passes through via: the closest 1 kHz sample is within one sample's travel of it.
    step_travel = arc.length / trajectory.duration / RATE_HZ * 3.0
    assert np.linalg.norm(pose - middle, axis=1).min() <= step_travel
    np.testing.assert_allclose(pose[0], start, atol=1e-12, rtol=0)
    np.testing.assert_allclose(pose[-1], end, atol=1e-12, rtol=0)
    assert np.all(limit_ratios(trajectory) <= 1.0)


# ------------------------------------------------------------------- exact derivatives vs FD


@pytest.mark.parametrize("profile_kind", ["double_s", "cycloidal"])
def test_joint_derivatives_match_finite_differences(profile_kind: str) -> None:
    arc = ArcPath.through([0.35, 0.3, 0.3], [0.25, 0.3, 0.25], [0.3, 0.35, 0.35])
    segment = CartesianSegment(arc, 0.3, -1.2)
    kinematics = GantryKinematics(0.07)
    duration = 2.0
    profile: DoubleS | Cycloidal
    if profile_kind == "double_s":
        profile = DoubleS.fixed_time(0.0, 1.0, duration, 0.3, 0.3, 0.6, 0.6)
        breakpoints = np.array(profile.breakpoints)
    else:
        profile = Cycloidal(0.0, 1.0, duration, 0.3, 0.7)
        breakpoints = np.array([0.0, 0.3 * duration, 0.7 * duration, duration])
    trajectory = PathTrajectory(segment, kinematics, profile)
    h = 1e-4
    t = np.linspace(0.01, duration - 0.01, 397)
    # Jerk jumps at the double-S breakpoints: keep the FD stencils away from them.
    t = t[np.min(np.abs(t[:, None] - breakpoints[None, :]), axis=1) > 3 * h]
    position, velocity, acceleration, jerk = trajectory.state_at(t)

    def joints(times: FloatArray) -> FloatArray:
        return trajectory.at_time(times)[0]

    def velocities(times: FloatArray) -> FloatArray:
        return trajectory.at_time(times)[1]

    def accelerations(times: FloatArray) -> FloatArray:
        return trajectory.at_time(times)[2]

    fd_velocity = (joints(t + h) - joints(t - h)) / (2 * h)
    fd_acceleration = (velocities(t + h) - velocities(t - h)) / (2 * h)
    fd_acceleration_2 = (joints(t + h) - 2 * position + joints(t - h)) / h**2
    fd_jerk = (accelerations(t + h) - accelerations(t - h)) / (2 * h)
    scale_v = np.abs(velocity).max()
    scale_a = np.abs(acceleration).max()
    scale_j = np.abs(jerk).max()
    assert scale_v > 0.05 and scale_a > 0.05 and scale_j > 0.1  # the check is not vacuous
    np.testing.assert_allclose(fd_velocity, velocity, atol=1e-6 * scale_v)
    np.testing.assert_allclose(fd_acceleration, acceleration, atol=1e-6 * scale_a)
    np.testing.assert_allclose(fd_acceleration_2, acceleration, atol=1e-3 * scale_a)
    np.testing.assert_allclose(fd_jerk, jerk, atol=1e-5 * scale_j)


def test_joint_lambda_derivatives_include_centripetal_and_offset_terms() -> None:
    """Hand-written g1..g3 for an arc in the xy plane with an offset tool and a Q turn."""
    r, theta, d, q0, dq = 0.1, math.pi / 2, 0.05, 0.2, 1.5
    arc = ArcPath.through([r, 0.0, 0.0], [r / math.sqrt(2), r / math.sqrt(2), 0.0], [0.0, r, 0.0])
    segment = CartesianSegment(arc, q0, q0 + dq)
    lam = np.array([0.0, 0.3, 0.8])
    _, g1, g2, g3 = segment.joint_lambda_derivatives(GantryKinematics(d), lam)
    phi, q = lam * theta, q0 + lam * dq
    expected_g1_x = -r * theta * np.sin(phi) + d * np.sin(q) * dq
    expected_g2_x = -r * theta**2 * np.cos(phi) + d * np.cos(q) * dq**2
    expected_g3_y = -r * theta**3 * np.cos(phi) + d * np.cos(q) * dq**3
    np.testing.assert_allclose(g1[:, 0], expected_g1_x, atol=1e-15)
    np.testing.assert_allclose(g2[:, 0], expected_g2_x, atol=1e-15)
    np.testing.assert_allclose(g3[:, 1], expected_g3_y, atol=1e-15)
    np.testing.assert_allclose(g1[:, 3], dq)
    np.testing.assert_allclose(g2[:, 3], 0.0)


# ------------------------------------------------------------------------ limits and timing


def test_shortest_line_duration_matches_time_optimal_double_s() -> None:
    """Offset 0, no Q turn: joint x IS lam scaled, so the analytic optimum is known."""
    kinematics = GantryKinematics(0.0)
    for distance in (0.002, 0.05, 0.3, 1.0):
        segment = CartesianSegment(LinePath([0.0, 0.1, 0.1], [distance, 0.1, 0.1]))
        optimal = DoubleS.time_optimal(0.0, distance, LIMITS[0]).duration
        shortest = shortest_segment_duration(segment, kinematics, LIMITS)
        assert shortest == pytest.approx(optimal * DURATION_MARGIN, rel=1e-3)
        assert shortest >= optimal


def test_smoothest_shape_matches_least_peak_acceleration() -> None:
    """For a plain line the least peak acceleration at duration T is known in closed form."""
    kinematics = GantryKinematics(0.0)
    distance = 0.3
    segment = CartesianSegment(LinePath([0.0, 0.1, 0.1], [distance, 0.1, 0.1]))
    for duration in (1.0, 1.5, 3.0):
        profile = plan_segment_lambda(segment, kinematics, LIMITS, duration)
        # The planner meets the limits exactly at duration / margin, so its optimum is the
        # closed-form one at that duration, stretched to the duration (accel / margin^2).
        best = DoubleS.min_peak_acceleration(0.0, distance, LIMITS[0], duration / DURATION_MARGIN)
        best_at_duration = best.peak_acceleration / DURATION_MARGIN**2
        ours = profile.peak_acceleration * distance
        assert ours <= best_at_duration * 1.03
        assert ours >= best_at_duration * (1.0 - 1e-6)  # cannot beat the optimum


def test_infeasible_duration_reports_shortest() -> None:
    kinematics = GantryKinematics(0.05)
    segment = CartesianSegment(
        ArcPath.through([0.1, 0.1, 0.1], [0.3, 0.25, 0.2], [0.5, 0.1, 0.2]), 0.0, 1.5
    )
    shortest = shortest_segment_duration(segment, kinematics, LIMITS)
    with pytest.raises(InfeasibleError) as caught:
        plan_segment_lambda(segment, kinematics, LIMITS, 0.9 * shortest)
    assert caught.value.shortest_duration == pytest.approx(shortest, rel=1e-12)
    with pytest.raises(InfeasibleError) as caught_path:
        plan_path([segment], kinematics, LIMITS, 0.99 * shortest)
    assert caught_path.value.shortest_duration == pytest.approx(shortest, rel=1e-12)
    # Exactly the reported shortest works and stays within limits.
    trajectory = plan_path([segment], kinematics, LIMITS, caught_path.value.shortest_duration)
    ratios = limit_ratios(trajectory)
    assert np.all(ratios <= 1.0)
    assert ratios.max() > 0.95  # and it is genuinely near the limits


def test_given_shape_is_checked() -> None:
    kinematics = GantryKinematics(0.0)
    segment = CartesianSegment(LinePath([0.0, 0.0, 0.0], [0.3, 0.0, 0.0]))
    shape = (0.3, 0.3, 0.5, 0.5)
    profile = plan_segment_lambda(segment, kinematics, LIMITS, 3.0, shape=shape)
    assert profile.duration == pytest.approx(3.0)
    assert profile.accel_time == pytest.approx(0.9)
    with pytest.raises(InfeasibleError) as caught:
        plan_segment_lambda(segment, kinematics, LIMITS, 0.2, shape=shape)
    plan_segment_lambda(segment, kinematics, LIMITS, caught.value.shortest_duration, shape=shape)


def random_segment(rng: np.random.Generator) -> CartesianSegment:
    """A random line or arc inside a 0.6 m box with a random Q turn."""
    q_start = float(rng.uniform(-2.0, 2.0))
    q_end = q_start + float(rng.uniform(-2.0, 2.0))
    if rng.random() < 0.5:
        start, end = rng.uniform(0.0, 0.6, size=(2, 3))
        return CartesianSegment(LinePath(start, end), q_start, q_end)
    centre = rng.uniform(0.2, 0.4, size=3)
    radius = float(rng.uniform(0.01, 0.2))
    u, v = np.linalg.qr(rng.normal(size=(3, 2)))[0].T
    angles = np.sort(rng.uniform(0.1, 2.0 * math.pi - 0.1, size=2))
    p1 = centre + radius * u
    via = centre + radius * (math.cos(angles[0]) * u + math.sin(angles[0]) * v)
    p3 = centre + radius * (math.cos(angles[1]) * u + math.sin(angles[1]) * v)
    return CartesianSegment(ArcPath.through(p1, via, p3), q_start, q_end)


@pytest.mark.slow
def test_random_batch_has_no_limit_violation_at_1khz() -> None:
    rng = np.random.default_rng(20240912)
    worst = np.zeros(3)
    violations = 0
    infeasible_checked = 0
    for case in range(200):
        segment = random_segment(rng)
        kinematics = GantryKinematics(float(rng.choice([0.0, 0.05, 0.1])))
        planner = SegmentPlanner(segment, kinematics, LIMITS)
        shortest = planner.shortest_duration()
        # A quarter of the cases at exactly the shortest duration, the rest with slack.
        stretch = 1.0 if case % 4 == 0 else float(rng.uniform(1.0, 2.5))
        duration = shortest * stretch
        trajectory = PathTrajectory(
            segment,
            kinematics,
            DoubleS.fixed_time(0.0, 1.0, duration, *planner.smoothest(duration).shape),
        )
        ratios = limit_ratios(trajectory)
        worst = np.maximum(worst, ratios)
        violations += int(np.any(ratios > 1.0))
        np.testing.assert_allclose(
            trajectory.tool_pose_at(duration), segment.end_pose, atol=1e-12, rtol=0
        )
        if case % 20 == 0:
            with pytest.raises(InfeasibleError):
                planner.smoothest(shortest * 0.98)
            infeasible_checked += 1
    assert violations == 0, f"{violations} cases violate a limit; worst ratios {worst}"
    assert worst.max() > 0.98  # the plans at the shortest duration do reach a limit
    assert infeasible_checked == 10


# ---------------------------------------------------------------------------- multi-segment


def test_multi_segment_path_rest_to_rest() -> None:
    kinematics = GantryKinematics(0.05)
    first = CartesianSegment(LinePath([0.1, 0.1, 0.2], [0.3, 0.1, 0.2]), 0.0, 0.5)
    arc = ArcPath.through([0.3, 0.1, 0.2], [0.4, 0.2, 0.2], [0.3, 0.3, 0.2])
    second = CartesianSegment(arc, 0.5, 1.0)
    third = CartesianSegment(LinePath([0.3, 0.3, 0.2], [0.3, 0.3, 0.4]), 1.0, 1.0)
    segments = [first, second, third]
    shortest = [shortest_segment_duration(s, kinematics, LIMITS) for s in segments]
    total = 1.5 * sum(shortest)
    trajectory = plan_path(segments, kinematics, LIMITS, total)
    assert isinstance(trajectory, MultiSegmentTrajectory)
    assert isinstance(trajectory, Trajectory)
    assert trajectory.duration == pytest.approx(total, rel=1e-12)
    durations = [piece.duration for piece in trajectory.pieces]
    np.testing.assert_allclose(durations, 1.5 * np.array(shortest), rtol=1e-12)
    # Rest at every junction; positions continuous across it.
    for junction in trajectory.start_times[1:]:
        before = trajectory.state_at(junction - 1e-9)
        after = trajectory.state_at(junction)
        np.testing.assert_allclose(after[1], 0.0, atol=1e-6)
        np.testing.assert_allclose(after[2], 0.0, atol=1e-6)
        np.testing.assert_allclose(before[0], after[0], atol=1e-9)
    np.testing.assert_allclose(
        kinematics.joints_to_pose(trajectory.at_time(total)[0]), third.end_pose, atol=1e-12
    )
    assert np.all(limit_ratios(trajectory) <= 1.0)
    with pytest.raises(InfeasibleError) as caught:
        plan_path(segments, kinematics, LIMITS, 0.9 * sum(shortest))
    assert caught.value.shortest_duration == pytest.approx(sum(shortest), rel=1e-12)


def test_multi_segment_scalar_and_vector_time() -> None:
    kinematics = GantryKinematics(0.0)
    first = CartesianSegment(LinePath([0.1, 0.1, 0.2], [0.3, 0.1, 0.2]))
    second = CartesianSegment(LinePath([0.3, 0.1, 0.2], [0.3, 0.3, 0.2]))
    trajectory = plan_path([first, second], kinematics, LIMITS, 3.0)
    assert trajectory.at_time(1.0)[0].shape == (4,)
    assert trajectory.jerk_at(np.array([0.5, 2.5])).shape == (2, 4)
    np.testing.assert_allclose(trajectory.at_time(-1.0)[0], [0.1, 0.1, 0.2, 0.0])
    np.testing.assert_allclose(trajectory.at_time(5.0)[0], [0.3, 0.3, 0.2, 0.0], atol=1e-12)


def test_segments_must_join() -> None:
    first = CartesianSegment(LinePath([0.1, 0.1, 0.2], [0.3, 0.1, 0.2]))
    second = CartesianSegment(LinePath([0.3, 0.1, 0.25], [0.3, 0.3, 0.2]))
    with pytest.raises(PathError, match="segment 1 does not start where segment 0 ends"):
        plan_path([first, second], GantryKinematics(), LIMITS, 3.0)
    turned = CartesianSegment(LinePath([0.3, 0.1, 0.2], [0.3, 0.3, 0.2]), 0.1, 0.1)
    with pytest.raises(PathError, match="does not start"):
        plan_path([first, turned], GantryKinematics(), LIMITS, 3.0)


def test_pure_q_turn_and_motionless_segments() -> None:
    kinematics = GantryKinematics(0.05)
    point = [0.3, 0.3, 0.3]
    turn = CartesianSegment(LinePath(point, point), 0.0, 2.0)
    trajectory = plan_path([turn], kinematics, LIMITS, 3.0)
    joints = trajectory.at_time(times_1khz(3.0))[0]
    # The tool point stays put; the gantry circles around it to turn Q.
    np.testing.assert_allclose(np.hypot(joints[:, 0] - 0.3, joints[:, 1] - 0.3), 0.05, atol=1e-15)
    assert np.all(limit_ratios(trajectory) <= 1.0)
    still = CartesianSegment(LinePath(point, point), 1.0, 1.0)
    resting = plan_path([still], kinematics, LIMITS, 1.0)
    assert not resting.at_time(np.linspace(0, 1, 11))[1].any()
    assert shortest_segment_duration(still, kinematics, LIMITS) == 0.0


def test_works_with_trajectory_sample() -> None:
    kinematics = GantryKinematics(0.05)
    first = CartesianSegment(LinePath([0.1, 0.1, 0.2], [0.3, 0.1, 0.2]), 0.0, 0.5)
    second = CartesianSegment(
        ArcPath.through([0.3, 0.1, 0.2], [0.4, 0.2, 0.2], [0.3, 0.3, 0.2]), 0.5, 0.5
    )
    for trajectory in (
        plan_path([first], kinematics, LIMITS, 2.0),
        plan_path([first, second], kinematics, LIMITS, 4.0),
    ):
        samples = sample(trajectory, rate_hz=100.0)
        assert samples.positions.shape == (samples.time.size, 4)
        assert samples.time[-1] == trajectory.duration
        np.testing.assert_allclose(samples.velocities[[0, -1]], 0.0, atol=1e-12)


def test_position_limits_checked_on_whole_path() -> None:
    """Arc ends and via inside 0..0.6 m but its top bulges to y = 0.674: caught with index."""
    kinematics = GantryKinematics(0.0)
    limits = JointLimits(lower=[0.0, 0.0, 0.0, -4.0], upper=[0.6, 0.6, 0.6, 4.0])
    centre = np.array([0.3, 0.45, 0.2])
    radius = math.hypot(0.2, 0.1)
    via = centre + radius * np.array([math.cos(math.radians(35)), math.sin(math.radians(35)), 0])
    segment = CartesianSegment(ArcPath.through([0.1, 0.55, 0.2], via, [0.5, 0.55, 0.2]))
    violation = check_segment_position_limits(segment, kinematics, limits)
    assert violation is not None
    assert violation.joint == "y" and violation.value > 0.6
    lam = violation.index / 2000
    assert segment.pose(lam)[1] > 0.6 >= segment.pose((violation.index - 1) / 2000)[1]
    with pytest.raises(JointLimitError, match=r"segment 0 .*joint y") as caught:
        plan_path([segment], kinematics, LIMITS, 5.0, position_limits=limits)
    assert caught.value.violation.index == violation.index
    # Without the bulge (short way over the top) the same call plans.
    flat = CartesianSegment(ArcPath.through([0.1, 0.55, 0.2], [0.3, 0.59, 0.2], [0.5, 0.55, 0.2]))
    plan_path([flat], kinematics, LIMITS, 5.0, position_limits=limits)
