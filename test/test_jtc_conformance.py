"""The simulated arm against joint_trajectory_controller's rules (issue 10, JTC conformance).

Each test is a row of the table in sim_bridge/trajectory_follower.py's docstring: what
ros2_controllers' Jazzy JTC does with its default parameters (validate_trajectory_msg and
trajectory.cpp's interpolate_between_points), and whether the sim does the same or is stricter.
"""

from __future__ import annotations

import numpy as np
import pytest

from sim_bridge.trajectory_follower import (
    CUBIC,
    FINAL_VELOCITY_TOLERANCE,
    LINEAR,
    QUINTIC,
    TrajectoryFollower,
    TrajectoryRejected,
    start_state,
    validate,
)

JOINTS = ["joint_x", "joint_y", "joint_z", "joint_q"]
LOW, HIGH = [0.0, 0.0, 0.0, -3.2], [0.6, 0.6, 0.3, 3.2]
REST = (np.zeros(4), np.zeros(4), np.zeros(4))


def check(times, positions, velocities=(), accelerations=(), names=JOINTS, efforts=()):
    return validate(
        JOINTS, names, times, positions, velocities, accelerations, LOW, HIGH, efforts=efforts
    )


# -- acceptance, as JTC ---------------------------------------------------------------------
def test_effort_values_are_rejected_as_jtc():
    with pytest.raises(TrajectoryRejected, match="effort"):
        check([1.0], [[0.1] * 4], [[0.0] * 4], efforts=[[1.0] * 4])
    assert check([1.0], [[0.1] * 4], [[0.0] * 4], efforts=[[]]).positions.shape == (1, 4)


def test_final_velocity_threshold_is_float_epsilon_as_jtc():
    assert pytest.approx(1.1920929e-07) == FINAL_VELOCITY_TOLERANCE
    with pytest.raises(TrajectoryRejected, match="final velocity"):
        check([1.0], [[0.1] * 4], [[5e-7, 0.0, 0.0, 0.0]])
    check([1.0], [[0.1] * 4], [[1e-7, 0.0, 0.0, -1e-7]])  # at or under epsilon: accepted


def test_velocities_on_some_points_only_are_accepted_as_jtc():
    points = check([1.0, 2.0, 3.0], [[0.1] * 4, [0.2] * 4, [0.3] * 4], [[0.1] * 4, [], [0.0] * 4])
    assert points.velocity_given.tolist() == [True, False, True]
    assert points.velocities is not None and points.velocities[1].tolist() == [0.0] * 4


@pytest.mark.parametrize(
    ("kwargs", "words"),
    [
        ({"times": [1.0], "positions": [[0.1] * 4], "velocities": [[0.0] * 3]}, "velocities"),
        ({"times": [1.0], "positions": [[0.1] * 4], "accelerations": [[0.0] * 2]}, "accel"),
        ({"times": [1.0], "positions": [[]]}, "positions"),
        ({"times": [1.0, 0.5], "positions": [[0.1] * 4] * 2}, "increase strictly"),
        ({"times": [1.0], "positions": [[0.1] * 3], "names": JOINTS[:3]}, "missing"),
    ],
)
def test_what_jtc_rejects_is_rejected(kwargs, words):
    with pytest.raises(TrajectoryRejected, match=words):
        check(**kwargs)


# -- stricter than JTC, on purpose ----------------------------------------------------------
@pytest.mark.parametrize(
    ("kwargs", "words"),
    [
        ({"times": [-0.1, 1.0], "positions": [[0.1] * 4] * 2}, "non-negative"),
        ({"times": [1.0], "positions": [[0.1] * 4], "names": [*JOINTS[:3], "joint_x"]}, "dup"),
        ({"times": [1.0], "positions": [[0.1, np.nan, 0.1, 0.0]]}, "finite"),
        ({"times": [1.0], "positions": [[0.1, 0.1, 0.9, 0.0]]}, "outside"),
        (
            {"times": [1.0, 2.0], "positions": [[0.1] * 4] * 2, "accelerations": [[0.0] * 4] * 2},
            "no velocities",
        ),
    ],
)
def test_stricter_than_jtc(kwargs, words):
    with pytest.raises(TrajectoryRejected, match=words):
        check(**kwargs)


# -- interpolation, as JTC's interpolate_between_points -------------------------------------
def hermite_cubic(t, T, p0, v0, p1, v1):
    """The cubic Hermite through (p0, v0) at 0 and (p1, v1) at T, from its basis functions."""
    s = t / T
    h00, h10 = 2 * s**3 - 3 * s**2 + 1, s**3 - 2 * s**2 + s
    h01, h11 = -2 * s**3 + 3 * s**2, s**3 - s**2
    return h00 * p0 + h10 * T * v0 + h01 * p1 + h11 * T * v1


def test_positions_and_velocities_without_accelerations_are_a_cubic_as_jtc():
    times, p, v = [1.0, 2.5], [[0.1] * 4, [0.25] * 4], [[0.3] * 4, [0.0] * 4]
    follower = TrajectoryFollower(check(times, p, v), 0.0, REST)
    assert follower.degrees.tolist() == [CUBIC, CUBIC]
    for t in np.linspace(1.0, 2.5, 7):
        expected = hermite_cubic(t - 1.0, 1.5, 0.1, 0.3, 0.25, 0.0)
        assert follower.reference(t)[0] == pytest.approx([expected] * 4, abs=1e-12)
    # A cubic has a linear acceleration in each segment (a quintic with a = 0 at the knots
    # would not): equal steps in acceleration between equally spaced samples.
    accelerations = [follower.reference(t)[2][0] for t in (1.2, 1.5, 1.8)]
    assert accelerations[1] - accelerations[0] == pytest.approx(accelerations[2] - accelerations[1])


def test_quintic_when_accelerations_are_given_and_linear_for_positions_only():
    times, p = [1.0, 2.0], [[0.1] * 4, [0.2] * 4]
    quintic = TrajectoryFollower(check(times, p, [[0.1] * 4, [0.0] * 4], [[0.5] * 4] * 2), 0, REST)
    assert quintic.degrees.tolist() == [QUINTIC, QUINTIC]
    assert quintic.reference(1.0 + 1e-12)[2] == pytest.approx([0.5] * 4, abs=1e-6)
    linear = TrajectoryFollower(check(times, p), 0.0, REST)
    assert linear.degrees.tolist() == [LINEAR, LINEAR]
    position, velocity, acceleration = linear.reference(1.25)
    assert position == pytest.approx([0.125] * 4) and velocity == pytest.approx([0.1] * 4)
    assert not acceleration.any()


def test_a_segment_is_linear_when_either_end_lacks_velocities_as_jtc():
    times = [1.0, 2.0, 3.0]
    p = [[0.1] * 4, [0.2] * 4, [0.3] * 4]
    follower = TrajectoryFollower(check(times, p, [[0.1] * 4, [], [0.0] * 4]), 0.0, REST)
    # initial -> p0: both have velocities (cubic); p0 -> p1, p1 -> p2: p1 has none (linear).
    assert follower.degrees.tolist() == [CUBIC, LINEAR, LINEAR]
    assert follower.reference(1.5)[0] == pytest.approx([0.15] * 4)


# -- a new trajectory while one runs: interpolate_from_desired_state ------------------------
def test_new_trajectory_starts_from_the_measured_state_by_default_as_jtc():
    measured = ([0.11, 0.1, 0.05, 0.0], [0.02, 0.0, 0.0, 0.0])
    desired = (np.array([0.12, 0.1, 0.05, 0.0]), np.array([0.03, 0, 0, 0.0]), np.ones(4))
    initial = start_state(measured, desired)
    assert initial[0].tolist() == measured[0] and initial[1].tolist() == measured[1]
    assert not initial[2].any()  # JTC clears accelerations without an acceleration interface
    from_desired = start_state(measured, desired, interpolate_from_desired_state=True)
    assert [a.tolist() for a in from_desired] == [a.tolist() for a in desired]
    # The follower leaves from that state at the time the trajectory arrived.
    points = check([0.5, 1.0], [[0.2] * 4, [0.3] * 4], [[0.1] * 4, [0.0] * 4])
    follower = TrajectoryFollower(points, 10.0, initial, initial_time=10.0)
    assert follower.reference(10.0)[0].tolist() == measured[0]


@pytest.mark.ros
def test_sim_node_declares_jtc_parameter_with_its_default():
    from pathlib import Path

    import yaml

    pytest.importorskip("rclpy", reason="the sim node needs the ROS environment")
    from sim_bridge.sim_node import OTHER_PARAMETERS

    defaults = {name: default for name, default, _ in OTHER_PARAMETERS}
    assert defaults["interpolate_from_desired_state"] is False
    config = Path(__file__).resolve().parent.parent / "config" / "sim.yaml"
    (block,) = yaml.safe_load(config.read_text()).values()
    assert block["ros__parameters"]["interpolate_from_desired_state"] is False


def test_a_stamped_trajectory_runs_from_arrival_to_its_first_point():
    points = check([0.0, 1.0], [[0.2] * 4, [0.3] * 4], [[0.0] * 4] * 2)
    initial = (np.full(4, 0.1), np.zeros(4), np.zeros(4))
    follower = TrajectoryFollower(points, 5.0, initial, initial_time=4.0)  # starts 1 s later
    assert follower.reference(4.0)[0] == pytest.approx([0.1] * 4)
    assert follower.reference(4.5)[0] == pytest.approx([0.15] * 4)  # cubic, v = 0 both ends
    assert follower.reference(5.0)[0] == pytest.approx([0.2] * 4)
    late = TrajectoryFollower(points, 5.0, initial, initial_time=5.5)  # arrives 0.5 s late
    assert late.reference(5.5)[0] == pytest.approx([0.25] * 4)  # joined mid-trajectory
