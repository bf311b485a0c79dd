"""identify_payload and ``python -m arm_traj_planner identify`` through ROS (issue 9).

One simulated arm with the (2.5 Hz, 0.05) mode and its sensor noise switched on; the planner
runs the excitation move on the trajectory topic and fits the free decay."""

from __future__ import annotations

import os
import subprocess
import sys
import time

import pytest

from arm_traj_planner.planner import ResultCode

pytestmark = pytest.mark.ros

FREQUENCY_HZ, DAMPING = 2.5, 0.05
SIM_OVERRIDES = [
    "physics_rate_hz:=240.0",
    f"payload_frequency_hz:={FREQUENCY_HZ}",
    f"payload_damping_ratio:={DAMPING}",
    "payload_noise_std:=0.0002",  # m: 4 % of the excitation's ~5 mm
    "imu_noise_std:=0.000005",  # m/s^2: the liquid's reaction on the tool is ~1e-4 at 2.5 Hz
    "noise_seed:=5",
]
DECAY_S = 4.0


def planner_parameters(client, names):
    from rcl_interfaces.srv import GetParameters

    from arm_traj_planner.client import call_service

    getter = client.node.create_client(GetParameters, "planner/get_parameters")
    try:
        response = call_service(getter, GetParameters.Request(names=names), 10.0)
        return [value.double_value for value in response.values]
    finally:
        client.node.destroy_client(getter)


def test_identify_finds_the_noisy_mode_from_the_payload_and_applies_it(ros_system):
    _, client, _ = ros_system
    began = time.monotonic()
    response = client.identify(timeout=60.0, duration=DECAY_S, apply=True)
    elapsed = time.monotonic() - began
    assert response.error_code == ResultCode.SUCCESS, response.message
    assert response.source_topic == "payload/displacement"
    assert response.frequency_hz == pytest.approx(FREQUENCY_HZ, rel=0.01)
    assert response.damping_ratio == pytest.approx(DAMPING, rel=0.25)
    assert 0.9 < response.r_squared < 1.0  # the noise is there, and the fit leaves it
    assert response.residual_rms == pytest.approx(2e-4, rel=0.3)
    assert response.snr > 5.0 and response.samples > 100
    assert response.decay_duration == pytest.approx(DECAY_S, abs=0.05)
    assert response.applied
    assert planner_parameters(client, ["payload_frequency_hz", "payload_damping_ratio"]) == [
        pytest.approx(response.frequency_hz),
        pytest.approx(response.damping_ratio),
    ]
    assert elapsed < DECAY_S + 10.0  # real time: the move, the decay, and little else
    # The arm is sent back to where it started.
    assert client.wait_for_positions([0.1, 0.1, 0.05, 0.0], 1e-3, timeout=10.0) is not None


def test_the_imu_fallback_finds_the_same_mode(ros_system):
    _, client, _ = ros_system
    response = client.identify(timeout=60.0, duration=DECAY_S, source="imu")
    assert response.error_code == ResultCode.SUCCESS, response.message
    assert response.source_topic == "imu/data"
    assert response.frequency_hz == pytest.approx(FREQUENCY_HZ, rel=0.01)
    assert response.damping_ratio == pytest.approx(DAMPING, rel=0.25)
    assert not response.applied


@pytest.mark.parametrize(
    ("fields", "code", "words"),
    [
        ({"axis": "z"}, ResultCode.INVALID_REQUEST, "axis is 'z'"),
        ({"source": "camera"}, ResultCode.INVALID_REQUEST, "source is 'camera'"),
        ({"amplitude": -0.01}, ResultCode.INVALID_REQUEST, "amplitude = -0.01"),
        ({"amplitude": 0.55, "axis": "y"}, ResultCode.OUT_OF_LIMITS, "amplitude: 0.55 m along y"),
    ],
)
def test_bad_requests_are_refused_by_field(ros_system, fields, code, words):
    _, client, _ = ros_system
    response = client.identify(timeout=30.0, **fields)
    assert response.error_code == code, response.message
    assert words in response.message


def test_cli_prints_the_error_codes_name_and_exits_non_zero(ros_system):
    command = [sys.executable, "-m", "arm_traj_planner", "identify", "--axis", "z"]
    run = subprocess.run(command, capture_output=True, text=True, timeout=60, env=os.environ)
    assert run.returncode == 2, run.stderr
    assert "INVALID_REQUEST" in run.stderr and "axis" in run.stderr


def test_cli_without_a_planner_says_so_within_its_timeout():
    env = dict(
        os.environ, ROS_DOMAIN_ID=str((int(os.environ.get("ROS_DOMAIN_ID", "0")) + 50) % 100)
    )
    command = [sys.executable, "-m", "arm_traj_planner", "identify", "--timeout", "2"]
    began = time.monotonic()
    run = subprocess.run(command, capture_output=True, text=True, timeout=60, env=env)
    assert run.returncode == 4
    assert "UNREACHABLE" in run.stderr and "not available" in run.stderr
    assert time.monotonic() - began < 30.0


def test_identify_after_a_sim_plan_wakes_the_arm_the_trials_left_frozen(ros_system):
    _, client, _ = ros_system
    trials = client.plan(
        start=[0.1, 0.1, 0.05, 0.0],
        goal=[0.4, 0.3, 0.15, 1.5708],
        fitness="sim",
        objective="residual_vibration",
        optimizer="none",
    )
    assert trials.error_code == ResultCode.SUCCESS, trials.message
    response = client.identify(timeout=60.0, duration=2.0)
    assert response.error_code == ResultCode.SUCCESS, response.message
    assert response.frequency_hz == pytest.approx(FREQUENCY_HZ, rel=0.01)


def test_identify_and_a_sim_plan_take_turns_on_the_arm(ros_system):
    import threading

    _, client, _ = ros_system
    planned = {}

    def sim_plan() -> None:
        planned["response"] = client.plan(
            start=[0.1, 0.1, 0.05, 0.0],
            goal=[0.4, 0.3, 0.15, 1.5708],
            fitness="sim",
            seed=2,
            timeout=300.0,
        )

    planner = threading.Thread(target=sim_plan)
    planner.start()
    time.sleep(0.5)  # the plan's first batches are running
    response = client.identify(timeout=120.0, duration=2.0)
    planner.join(timeout=300.0)
    assert response.error_code == ResultCode.SUCCESS, response.message
    assert response.frequency_hz == pytest.approx(FREQUENCY_HZ, rel=0.01)
    assert planned["response"].error_code == ResultCode.SUCCESS, planned["response"].message
