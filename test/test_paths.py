"""Geometry (paths.py) and gantry kinematics (kinematics.py) tests; independent of profiles."""

from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.typing import NDArray

from arm_traj_planner.kinematics import (
    GantryKinematics,
    JointLimitError,
    JointLimits,
)
from arm_traj_planner.paths import ArcPath, LinePath, Path, PathError

FloatArray = NDArray[np.float64]
LAM_1KHZ = np.linspace(0.0, 1.0, 1001)


def distance_from_line(points: FloatArray, start: FloatArray, end: FloatArray) -> FloatArray:
    """Distance (m) of each point (N, 3) from the infinite line through start and end."""
    direction = (end - start) / np.linalg.norm(end - start)
    offsets = points - start
    return np.linalg.norm(offsets - np.outer(offsets @ direction, direction), axis=1)


def independent_circle(
    p1: FloatArray, p2: FloatArray, p3: FloatArray
) -> tuple[FloatArray, float, FloatArray]:
    """Centre, radius and unit normal of the circle through three points, by a 3x3 solve.

    Deliberately a different method from ArcPath's closed form: the centre is equidistant
    from the three points and lies in their plane.
    """
    normal = np.cross(p2 - p1, p3 - p1)
    matrix = np.array([2.0 * (p2 - p1), 2.0 * (p3 - p1), normal])
    rhs = np.array([p2 @ p2 - p1 @ p1, p3 @ p3 - p1 @ p1, normal @ p1])
    centre = np.linalg.solve(matrix, rhs)
    return centre, float(np.linalg.norm(p1 - centre)), normal / np.linalg.norm(normal)


def assert_on_circle(arc: ArcPath, p1: FloatArray, p2: FloatArray, p3: FloatArray) -> None:
    """All 1 kHz samples of the arc are within 1 um of the circle and of its plane."""
    centre, radius, normal = independent_circle(p1, p2, p3)
    points = arc.point(LAM_1KHZ)
    plane_distance = np.abs((points - centre) @ normal)
    circle_distance = np.abs(np.linalg.norm(points - centre, axis=1) - radius)
    assert plane_distance.max() <= 1e-6
    assert circle_distance.max() <= 1e-6


# --------------------------------------------------------------------------------------- line


def test_line_points_and_length() -> None:
    start = np.array([0.1, 0.2, 0.3])
    end = np.array([0.4, -0.2, 0.3])
    line = LinePath(start, end)
    assert isinstance(line, Path)
    assert line.length == pytest.approx(0.5, abs=1e-15)
    points = line.point(LAM_1KHZ)
    assert points.shape == (1001, 3)
    assert distance_from_line(points, start, end).max() <= 1e-12
    np.testing.assert_array_equal(line.point(0.0), start)
    np.testing.assert_allclose(line.point(1.0), end, atol=1e-15, rtol=0)
    assert line.point(0.5).shape == (3,)


def test_line_derivatives_shapes_and_values() -> None:
    line = LinePath(np.zeros(3), np.array([1.0, 2.0, 3.0]))
    p, dp, ddp, dddp = line.derivatives(np.array([0.0, 0.5]))
    assert p.shape == dp.shape == ddp.shape == dddp.shape == (2, 3)
    np.testing.assert_allclose(dp, [[1.0, 2.0, 3.0]] * 2)
    assert not ddp.any() and not dddp.any()


def test_line_rejects_bad_points() -> None:
    with pytest.raises(PathError, match="line start"):
        LinePath(np.array([0.0, 0.0]), np.zeros(3))
    with pytest.raises(PathError, match="finite"):
        LinePath(np.zeros(3), np.array([0.0, np.nan, 0.0]))


# ---------------------------------------------------------------------------------------- arc


def test_quarter_arc_radius_0p1() -> None:
    centre = np.array([0.3, 0.3, 0.2])
    r = 0.1
    p1 = centre + np.array([r, 0.0, 0.0])
    p2 = centre + r * np.array([math.cos(math.pi / 4), math.sin(math.pi / 4), 0.0])
    p3 = centre + np.array([0.0, r, 0.0])
    arc = ArcPath.through(p1, p2, p3)
    assert isinstance(arc, Path)
    np.testing.assert_allclose(arc.centre, centre, atol=1e-15)
    assert arc.radius == pytest.approx(r, abs=1e-15)
    assert arc.theta == pytest.approx(math.pi / 2, abs=1e-14)
    assert arc.length == pytest.approx(r * math.pi / 2, abs=1e-14)
    np.testing.assert_allclose(arc.a, [0.0, 0.0, 1.0], atol=1e-15)
    assert arc.via_parameter == pytest.approx(0.5, abs=1e-12)
    np.testing.assert_allclose(arc.point(0.0), p1, atol=1e-12, rtol=0)
    np.testing.assert_allclose(arc.point(1.0), p3, atol=1e-12, rtol=0)
    np.testing.assert_allclose(arc.point(arc.via_parameter), p2, atol=1e-9, rtol=0)
    assert_on_circle(arc, p1, p2, p3)


def test_arc_frame_and_transform_match_paper() -> None:
    """T (Eq. 5) is a proper rigid transform and maps the relative P1, P3 as Eq. (6)-(7) say."""
    rng = np.random.default_rng(3)
    p1, p2, p3 = rng.uniform(-0.5, 0.5, size=(3, 3))
    arc = ArcPath.through(p1, p2, p3)
    rotation = arc.transform[:3, :3]
    np.testing.assert_allclose(rotation.T @ rotation, np.eye(3), atol=1e-14)
    assert np.linalg.det(rotation) == pytest.approx(1.0, abs=1e-14)
    np.testing.assert_array_equal(arc.transform[3], [0.0, 0.0, 0.0, 1.0])
    relative = arc.to_relative(np.array([p1, p2, p3]))
    np.testing.assert_allclose(relative[0], [arc.radius, 0.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(relative[:, 2], 0.0, atol=1e-12)  # all three in the x'y' plane
    angle_end = math.atan2(relative[2, 1], relative[2, 0]) % (2.0 * math.pi)
    assert angle_end == pytest.approx(arc.theta, abs=1e-12)
    # z axis is along P1P2 x P2P3 (Eq. 4)
    expected_normal = np.cross(p2 - p1, p3 - p2)
    np.testing.assert_allclose(arc.a, expected_normal / np.linalg.norm(expected_normal), atol=1e-13)


@pytest.mark.parametrize("end_angle", [math.pi * 1.25, math.pi * 1.9, math.pi * 1.999])
def test_arc_greater_than_pi_uses_2pi_branch(end_angle: float) -> None:
    centre = np.array([0.2, -0.1, 0.4])
    r = 0.15
    # Tilted plane so that every coordinate changes.
    u = np.array([1.0, 0.0, 1.0]) / math.sqrt(2.0)
    v = np.array([0.0, 1.0, 0.0])

    def on_circle(angle: float) -> FloatArray:
        return centre + r * (math.cos(angle) * u + math.sin(angle) * v)

    p1, p2, p3 = on_circle(0.0), on_circle(0.6 * end_angle), on_circle(end_angle)
    arc = ArcPath.through(p1, p2, p3)
    assert arc.theta == pytest.approx(end_angle, abs=1e-12)
    assert arc.theta > math.pi
    assert arc.via_parameter == pytest.approx(0.6, abs=1e-12)
    np.testing.assert_allclose(arc.point(arc.via_parameter), p2, atol=1e-9, rtol=0)
    np.testing.assert_allclose(arc.point(1.0), p3, atol=1e-12, rtol=0)
    assert_on_circle(arc, p1, p2, p3)


def test_arc_direction_follows_point_order() -> None:
    """Reversing the order of the points runs the same circle the other way, still via P2."""
    p1 = np.array([0.1, 0.0, 0.0])
    p2 = np.array([0.0, 0.1, 0.0])
    p3 = np.array([-0.1, 0.0, 0.0])
    forward = ArcPath.through(p1, p2, p3)
    backward = ArcPath.through(p3, p2, p1)
    assert forward.theta == pytest.approx(math.pi, abs=1e-14)
    assert backward.theta == pytest.approx(math.pi, abs=1e-14)
    np.testing.assert_allclose(forward.a, -backward.a, atol=1e-15)
    np.testing.assert_allclose(forward.point(0.5), p2, atol=1e-15)
    np.testing.assert_allclose(backward.point(0.5), p2, atol=1e-15)


def test_random_arcs_pass_through_via() -> None:
    rng = np.random.default_rng(12345)
    for _ in range(200):
        p1, p2, p3 = rng.uniform(-1.0, 1.0, size=(3, 3))
        arc = ArcPath.through(p1, p2, p3)
        assert 0.0 < arc.via_parameter < 1.0
        np.testing.assert_allclose(arc.point(arc.via_parameter), p2, atol=1e-9, rtol=0)
        np.testing.assert_allclose(arc.point(0.0), p1, atol=1e-12, rtol=0)
        np.testing.assert_allclose(arc.point(1.0), p3, atol=1e-12, rtol=0)
        _, radius, _ = independent_circle(p1, p2, p3)
        if radius < 100.0:  # the independent solve is ill-conditioned for flatter triangles
            assert_on_circle(arc, p1, p2, p3)


def test_near_collinear_valid_arc_is_correct() -> None:
    """Via 1 um off the chord of a 0.4 m move: radius ~ 2e4 m, still exact at the points."""
    p1 = np.array([0.1, 0.1, 0.1])
    p3 = np.array([0.5, 0.1, 0.1])
    height = 1e-6
    p2 = np.array([0.3, 0.1 + height, 0.1])
    arc = ArcPath.through(p1, p2, p3)
    half_chord = 0.2
    expected_radius = (half_chord**2 + height**2) / (2.0 * height)
    assert arc.radius == pytest.approx(expected_radius, rel=1e-6)
    np.testing.assert_allclose(arc.point(0.0), p1, atol=1e-12, rtol=0)
    np.testing.assert_allclose(arc.point(1.0), p3, atol=1e-12, rtol=0)
    np.testing.assert_allclose(arc.point(arc.via_parameter), p2, atol=1e-9, rtol=0)
    assert arc.via_parameter == pytest.approx(0.5, abs=1e-6)
    # Sagitta of the arc is the via's height: the arc stays within [0.1, 0.1 + height] in y.
    y = arc.point(LAM_1KHZ)[:, 1]
    assert y.min() >= 0.1 - 1e-12
    assert y.max() <= 0.1 + height + 1e-12
    # Distance of every sample from the (analytically known) circle.
    centre = np.array([0.3, 0.1 + height - expected_radius, 0.1])
    deviation = np.abs(np.linalg.norm(arc.point(LAM_1KHZ) - centre, axis=1) - expected_radius)
    assert deviation.max() <= 1e-6


def test_near_collinear_via_beyond_end_gives_nearly_full_circle() -> None:
    """Via past P3 and 1 um off the line: the arc is the long way round a 25 km radius."""
    p1 = np.zeros(3)
    via = np.array([0.5, 1e-6, 0.0])
    p3 = np.array([0.4, 0.0, 0.0])
    arc = ArcPath.through(p1, via, p3)
    assert arc.radius == pytest.approx(25000.0, rel=1e-6)
    assert arc.theta == pytest.approx(2.0 * math.pi, rel=1e-5)
    accuracy = arc.radius * arc.theta * 1e-15  # documented rounding, here ~8e-11 m
    np.testing.assert_allclose(arc.point(1.0), p3, atol=accuracy, rtol=0)
    np.testing.assert_allclose(arc.point(arc.via_parameter), via, atol=accuracy, rtol=0)


def test_collinear_points_rejected() -> None:
    with pytest.raises(PathError, match=r"collinear \(P1, via, P3\)"):
        ArcPath.through([0.0, 0.0, 0.0], [0.1, 0.1, 0.1], [0.3, 0.3, 0.3])
    # Below the 1e-9 m height threshold: also collinear.
    with pytest.raises(PathError, match="collinear"):
        ArcPath.through([0.0, 0.0, 0.0], [0.2, 1e-10, 0.0], [0.4, 0.0, 0.0])
    # Via outside the segment, on the line: collinear too.
    with pytest.raises(PathError, match="collinear"):
        ArcPath.through([0.0, 0.0, 0.0], [0.5, 0.0, 0.0], [0.4, 0.0, 0.0])


@pytest.mark.parametrize(
    ("p1", "p2", "p3", "message"),
    [
        ([0.1, 0.2, 0.3], [0.1, 0.2, 0.3], [0.5, 0.0, 0.0], "via coincides with start"),
        ([0.1, 0.2, 0.3], [0.5, 0.0, 0.0], [0.5, 0.0, 5e-10], "via coincides with end"),
        ([0.1, 0.2, 0.3], [0.5, 0.0, 0.0], [0.1, 0.2, 0.3], "start coincides with end"),
    ],
)
def test_coincident_points_rejected(
    p1: list[float], p2: list[float], p3: list[float], message: str
) -> None:
    with pytest.raises(PathError, match=message):
        ArcPath.through(p1, p2, p3)


def test_arc_derivatives_match_finite_differences() -> None:
    arc = ArcPath.through([0.3, 0.0, 0.1], [0.0, 0.25, 0.3], [-0.2, -0.1, 0.2])
    lam = np.linspace(0.05, 0.95, 19)
    step = 1e-4
    _, dp, ddp, dddp = arc.derivatives(lam)
    _, dp_plus, ddp_plus, _ = arc.derivatives(lam + step)
    _, dp_minus, ddp_minus, _ = arc.derivatives(lam - step)
    p_plus = arc.point(lam + step)
    p_minus = arc.point(lam - step)
    scale = arc.length
    np.testing.assert_allclose((p_plus - p_minus) / (2 * step), dp, atol=1e-6 * scale)
    np.testing.assert_allclose((dp_plus - dp_minus) / (2 * step), ddp, atol=1e-6 * scale * 10)
    np.testing.assert_allclose((ddp_plus - ddp_minus) / (2 * step), dddp, atol=1e-6 * scale * 100)
    # Tangent magnitude is the arc length (constant speed in lam).
    np.testing.assert_allclose(np.linalg.norm(dp, axis=1), arc.length, rtol=1e-13)


# --------------------------------------------------------------------------------- kinematics


@pytest.mark.parametrize("offset", [0.0, 0.05, 0.3])
def test_kinematics_round_trip(offset: float) -> None:
    kinematics = GantryKinematics(tool_offset=offset)
    rng = np.random.default_rng(7)
    joints = rng.uniform(-3.0, 3.0, size=(500, 4))
    pose = kinematics.joints_to_pose(joints)
    np.testing.assert_allclose(kinematics.pose_to_joints(pose), joints, atol=1e-15, rtol=0)
    np.testing.assert_allclose(
        kinematics.joints_to_pose(kinematics.pose_to_joints(pose)), pose, atol=1e-15, rtol=0
    )
    # Batched and single evaluation agree; shape is preserved.
    assert kinematics.joints_to_pose(joints[0]).shape == (4,)
    np.testing.assert_array_equal(kinematics.joints_to_pose(joints[3]), pose[3])
    assert kinematics.joints_to_pose(joints.reshape(50, 10, 4)).shape == (50, 10, 4)


def test_offset_sign_convention() -> None:
    kinematics = GantryKinematics(tool_offset=0.05)
    np.testing.assert_allclose(
        kinematics.joints_to_pose([0.2, 0.3, 0.1, 0.0]), [0.25, 0.3, 0.1, 0.0]
    )
    np.testing.assert_allclose(
        kinematics.joints_to_pose([0.2, 0.3, 0.1, math.pi / 2]), [0.2, 0.35, 0.1, math.pi / 2]
    )


def test_pure_q_turn_moves_tool_on_circle() -> None:
    offset = 0.05
    kinematics = GantryKinematics(tool_offset=offset)
    q = np.linspace(-1.0, 2.5, 400)
    joints = np.column_stack([np.full_like(q, 0.3), np.full_like(q, 0.2), np.full_like(q, 0.1), q])
    pose = kinematics.joints_to_pose(joints)
    radius = np.hypot(pose[:, 0] - 0.3, pose[:, 1] - 0.2)
    np.testing.assert_allclose(radius, offset, atol=1e-15)
    np.testing.assert_array_equal(pose[:, 2], 0.1)
    # The tool point's heading from the axis is q itself.
    np.testing.assert_allclose(np.arctan2(pose[:, 1] - 0.2, pose[:, 0] - 0.3), q, atol=1e-13)


def test_kinematics_rejects_negative_offset_and_bad_shapes() -> None:
    with pytest.raises(ValueError, match="tool_offset"):
        GantryKinematics(tool_offset=-0.01)
    with pytest.raises(ValueError, match="trailing axis"):
        GantryKinematics().pose_to_joints(np.zeros((5, 3)))


def test_joint_derivatives_chain_rule_matches_finite_differences() -> None:
    """Pose moving as a known smooth function of s -> joint derivatives by FD of the IK."""
    kinematics = GantryKinematics(tool_offset=0.07)

    def pose_of(s: FloatArray) -> FloatArray:
        return np.column_stack([0.1 * np.sin(s), 0.2 * s**2, 0.05 * s, 1.3 * s + 0.4 * s**3])

    def pose_derivs(s: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        d1 = np.column_stack([0.1 * np.cos(s), 0.4 * s, 0.05 + 0 * s, 1.3 + 1.2 * s**2])
        d2 = np.column_stack([-0.1 * np.sin(s), 0.4 + 0 * s, 0 * s, 2.4 * s])
        d3 = np.column_stack([-0.1 * np.cos(s), 0 * s, 0 * s, 2.4 + 0 * s])
        return d1, d2, d3

    s = np.linspace(-1.0, 1.0, 21)
    h = 1e-3
    joints, j1, j2, j3 = kinematics.joint_derivatives(pose_of(s), *pose_derivs(s))

    def ik(values: FloatArray) -> FloatArray:
        return kinematics.pose_to_joints(pose_of(values))

    fd1 = (ik(s + h) - ik(s - h)) / (2 * h)
    fd2 = (ik(s + h) - 2 * ik(s) + ik(s - h)) / h**2
    fd3 = (ik(s + 2 * h) - 2 * ik(s + h) + 2 * ik(s - h) - ik(s - 2 * h)) / (2 * h**3)
    np.testing.assert_allclose(joints, ik(s), atol=1e-15)
    np.testing.assert_allclose(j1, fd1, atol=1e-6)
    np.testing.assert_allclose(j2, fd2, atol=1e-5)
    np.testing.assert_allclose(j3, fd3, atol=1e-4)


# ----------------------------------------------------------------------------- joint limits


def test_joint_limits_check_path_reports_first_violation() -> None:
    limits = JointLimits(lower=np.zeros(4), upper=np.array([0.6, 0.6, 0.6, 3.0]))
    positions = np.full((5, 4), 0.3)
    assert limits.check_path(positions) is None
    positions[3, 2] = 0.61
    positions[4, 0] = -0.1
    violation = limits.check_path(positions)
    assert violation is not None
    assert violation.as_tuple() == (3, "z", 0.61)
    assert violation.joint_index == 2
    positions[2, 1] = np.nan
    violation = limits.check_path(positions)
    assert violation is not None and (violation.index, violation.joint) == (2, "y")
    with pytest.raises(JointLimitError, match="joint y"):
        limits.require_within(positions)


def test_arc_bulging_outside_limits_is_caught() -> None:
    """End points and via inside 0..0.6 m, but the arc between them bulges past y = 0.6."""
    limits = JointLimits(
        lower=np.array([0.0, 0.0, 0.0, -4.0]), upper=np.array([0.6, 0.6, 0.6, 4.0])
    )
    kinematics = GantryKinematics(tool_offset=0.0)
    centre = np.array([0.3, 0.45, 0.2])
    p1 = np.array([0.1, 0.55, 0.2])
    p3 = np.array([0.5, 0.55, 0.2])
    radius = float(np.linalg.norm(p1 - centre))  # 0.2236 m: the circle's top is y = 0.674
    via = centre + radius * np.array([math.cos(math.radians(35)), math.sin(math.radians(35)), 0])
    for point in (p1, via, p3):
        assert np.all(point >= 0.0) and np.all(point <= 0.6)
    arc = ArcPath.through(p1, via, p3)  # clockwise over the top from p1 (153 deg) to p3 (27 deg)
    lam = np.linspace(0.0, 1.0, 2001)
    poses = np.column_stack([arc.point(lam), np.zeros_like(lam)])
    violation = limits.check_path(kinematics.pose_to_joints(poses))
    assert violation is not None
    assert violation.joint == "y" and violation.joint_index == 1
    assert violation.value > 0.6
    # The first sample past y = 0.6, found independently.
    assert violation.index == int(np.flatnonzero(poses[:, 1] > 0.6)[0])
    assert 0 < violation.index < lam.size - 1
    # The short way (via on top of the chord, at its apex) stays inside.
    flat = ArcPath.through(p1, [0.3, 0.59, 0.2], p3)
    poses = np.column_stack([flat.point(lam), np.zeros_like(lam)])
    assert limits.check_path(kinematics.pose_to_joints(poses)) is None
