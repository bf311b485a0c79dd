"""plots.py draws PNGs with matplotlib's Agg canvas (no display): each figure is a real image
of the size asked for, `plan --plot DIR` writes the profiles, the convergence and, for a
Cartesian move, the tool path; measured signals and limits show up where they should."""

from __future__ import annotations

import matplotlib.image
import numpy as np
import pytest

from arm_traj_planner import plots
from arm_traj_planner.cli import main
from arm_traj_planner.config import paper_config
from arm_traj_planner.measurement import Recording
from arm_traj_planner.planner import PlanRequest, plan

START = (0.1, 0.1, 0.05, 0.0)
GOAL = (0.4, 0.3, 0.15, 1.5708)
CONFIG = paper_config()  # the paper's S-curve (the shipped default is 'shaped')


def image(path, min_height: int = 400):
    data = matplotlib.image.imread(path)
    assert data.ndim == 3 and data.shape[0] >= min_height and data.shape[1] >= 600
    assert float(np.std(data[..., :3])) > 0.01  # something was drawn, not a blank canvas
    return data


def synthetic_recording(result, tool_offset: float) -> Recording:
    """What a perfect arm would report: the plan at 250 Hz, the IMU at rest orientation
    about Q (yaw q), specific force = planned tool acceleration + g."""
    signals = plots.signals_from_trajectory(result.trajectory, rate_hz=250.0)
    tool = plots.planned_tool_acceleration(signals, tool_offset)
    q = signals.positions[:, 3]
    orientation = np.column_stack(
        [np.zeros_like(q), np.zeros_like(q), np.sin(q / 2), np.cos(q / 2)]
    )
    world = tool[:, :3] + np.array([0.0, 0.0, 9.81])
    # Into the tool frame: rotate by -q about z.
    c, s = np.cos(q), np.sin(q)
    body = np.column_stack(
        [c * world[:, 0] + s * world[:, 1], -s * world[:, 0] + c * world[:, 1], world[:, 2]]
    )
    gyro = np.column_stack([np.zeros_like(q), np.zeros_like(q), signals.velocities[:, 3]])
    return Recording(
        joint_times=signals.time,
        joint_positions=signals.positions,
        imu_times=signals.time,
        imu_linear_acceleration=body,
        imu_angular_velocity=gyro,
        imu_orientation_xyzw=orientation,
        payload_times=signals.time,
        payload_displacement=np.zeros((signals.time.size, 3)),
    )


def _least_peak_scurve():
    """The default move as the paper's closed form: S-curve at least normalised peak |a|."""
    request = PlanRequest(
        start=START,
        goal=GOAL,
        optimizer="analytic",
        profile="scurve",
        objective="peak_accel_normalized",
    )
    return plan(request, CONFIG)


@pytest.mark.slow  # renders figures: seconds each
def test_profiles_with_a_measured_run_and_the_imu_against_the_plan(tmp_path):
    result = _least_peak_scurve()
    signals = plots.signals_from_trajectory(result.trajectory)
    limits = (CONFIG.max_velocity, CONFIG.max_acceleration, CONFIG.max_jerk)
    recording = synthetic_recording(result, CONFIG.tool_offset)
    image(
        plots.plot_profiles(
            signals, CONFIG.joint_names, limits, tmp_path / "p.png", measured=recording
        )
    )
    image(plots.plot_imu(signals, recording, CONFIG.tool_offset, tmp_path / "imu.png"))
    # The IMU arithmetic recovers the planned tool acceleration from a perfect arm's readings
    # (away from the ends, where the zero-phase filter meets the jerk steps).
    times, measured = plots.measured_tool_acceleration(recording, cutoff_hz=20.0)
    planned = plots.planned_tool_acceleration(
        plots.signals_from_trajectory(result.trajectory, 250.0), CONFIG.tool_offset
    )
    middle = (times > 0.3) & (times < 1.2)
    assert np.max(np.abs(measured[middle, :3] - planned[middle, :3])) < 0.02 * np.max(
        np.abs(planned[:, :3])
    )


def test_tool_acceleration_off_the_q_axis_is_the_second_derivative_of_the_tool_path():
    result = _least_peak_scurve()
    signals = plots.signals_from_trajectory(result.trajectory, rate_hz=2000.0)
    from arm_traj_planner.kinematics import GantryKinematics

    pose = GantryKinematics(0.05).joints_to_pose(signals.positions)
    numeric = np.gradient(np.gradient(pose[:, :3], signals.time, axis=0), signals.time, axis=0)
    analytic = plots.planned_tool_acceleration(signals, 0.05)[:, :3]
    inner = slice(50, -50)
    assert np.max(np.abs(numeric[inner] - analytic[inner])) < 0.02


def test_signals_from_samples_differentiate_the_accelerations():
    t = np.linspace(0.0, 1.0, 101)
    a = np.column_stack([3.0 * t] * 4)
    signals = plots.signals_from_samples(t, np.zeros((101, 4)), np.zeros((101, 4)), a)
    assert np.allclose(signals.jerks, 3.0)


@pytest.mark.slow  # renders figures: seconds each
def test_convergence_tool_path_and_residual(tmp_path):
    image(
        plots.plot_convergence(
            [("a", [3, 2, 1]), ("b", [3, 3, 2])], tmp_path / "c.png", baseline=3.5, closed_form=0.9
        )
    )
    result = plan(
        PlanRequest(
            motion="arc",
            start=(0.4, 0.3, 0.1, 0.0),
            via=(0.3707, 0.3707, 0.1),
            goal=(0.3, 0.4, 0.1, 0.5),
        ),
        CONFIG,
    )
    signals = plots.signals_from_trajectory(result.trajectory)
    image(
        plots.plot_tool_path(
            signals, CONFIG.tool_offset, tmp_path / "t.png", via=(0.3707, 0.3707, 0.1)
        )
    )
    t = np.linspace(0, 4, 400)
    image(
        plots.plot_residual(
            tmp_path / "r.png",
            [("a", t, 1e-3 * np.sin(8 * t)), ("b", t, 2e-3 * np.sin(8 * t))],
            3.0,
            np.linspace(2, 6, 50),
            [("a", np.ones(50) * 1e-3)],
            band=(3.6, 4.4),
        )
    )
    image(plots.plot_residual(tmp_path / "r1.png", [("a", t, 1e-3 * np.sin(8 * t))], 3.0))


@pytest.mark.slow  # renders figures: seconds each
@pytest.mark.parametrize(
    ("arguments", "files"),
    [
        (
            ["--start", *map(str, START), "--goal", *map(str, GOAL)],
            {"profiles.png", "convergence.png"},
        ),
        (
            [
                "--motion",
                "line",
                "--start",
                *map(str, START),
                "--goal",
                "0.4",
                "0.3",
                "0.15",
                "0.5",
            ],
            {"profiles.png", "convergence.png", "tool_path.png"},
        ),
    ],
)
def test_plan_plot_writes_the_figures(tmp_path, capsys, arguments, files):
    assert main(["plan", *arguments, "--seed", "1", "--plot", str(tmp_path)]) == 0
    assert {path.name for path in tmp_path.iterdir()} == files
    for name in files:
        image(tmp_path / name)
    assert "plot:" in capsys.readouterr().err


def test_box_plot_of_seeds(tmp_path):
    groups = [("a 7x9", [1.0, 1.2, 0.9, 1.1]), ("closed form", [0.8])]
    # Two boxes: a short figure (its height grows with the boxes).
    image(plots.plot_boxes(tmp_path / "b.png", groups, "x (s)", "t", [("before", 2.0)]), 300)
