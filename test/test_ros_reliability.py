"""Reliability through ROS: the bad-input matrix, parameters refused at start-up and at runtime,
Ctrl-C on the bring-up, and the planner dying while the arm moves.

Every bad request must get its error code and a message naming the field, publish nothing,
and leave the node serving.
"""

from __future__ import annotations

import math
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from arm_traj_planner.planner import ResultCode

pytestmark = pytest.mark.ros

ROOT = Path(__file__).resolve().parent.parent
START = [0.1, 0.1, 0.05, 0.0]
GOAL = [0.4, 0.3, 0.15, 1.5708]
INVALID, OUT_OF_LIMITS, INFEASIBLE = (
    ResultCode.INVALID_REQUEST,
    ResultCode.OUT_OF_LIMITS,
    ResultCode.INFEASIBLE,
)

# (case, request fields, expected code, words the message must contain)
BAD_INPUT_MATRIX = [
    ("NaN in goal", {"goal": [0.4, math.nan, 0.1, 0.0]}, INVALID, "goal[1]"),
    ("inf in start", {"start": [0.1, 0.1, math.inf, 0.0]}, INVALID, "start[2]"),
    ("NaN in via", {"motion": "arc", "via": [0.2, math.nan, 0.1]}, INVALID, "via[1]"),
    ("NaN max_duration", {"max_duration": math.nan}, INVALID, "max_duration"),
    ("goal too short", {"goal": [0.4, 0.3, 0.1]}, INVALID, "goal needs 4"),
    ("start too long", {"start": [0.1] * 5}, INVALID, "start needs 4"),
    ("empty goal", {"goal": []}, INVALID, "goal is empty"),
    ("goal outside limits", {"goal": [0.4, 0.3, 0.5, 0.0]}, OUT_OF_LIMITS, "joint_z"),
    ("start outside limits", {"start": [0.7, 0.1, 0.05, 0.0]}, OUT_OF_LIMITS, "joint_x"),
    ("Q beyond pi", {"goal": [0.4, 0.3, 0.15, 4.0]}, OUT_OF_LIMITS, "joint_q"),
    (
        "collinear arc",
        {"motion": "arc", "via": [0.25, 0.2, 0.1], "goal": [0.4, 0.3, 0.15, 0.0]},
        INVALID,
        "collinear",
    ),
    ("coincident arc", {"motion": "arc", "via": START[:3]}, INVALID, "coincides"),
    (
        "nearly collinear arc",
        {"motion": "arc", "via": [0.25, 0.2 + 1e-12, 0.1], "goal": [0.4, 0.3, 0.15, 0.0]},
        INVALID,
        "collinear",
    ),
    ("via missing for arc", {"motion": "arc"}, INVALID, "needs via"),
    ("via given for line", {"motion": "line", "via": [0.2, 0.2, 0.1]}, INVALID, "via"),
    ("negative max_duration", {"max_duration": -1.0}, INVALID, "max_duration"),
    ("too short", {"max_duration": 0.2}, INFEASIBLE, "shortest feasible duration"),
    ("absurdly long", {"max_duration": 1e9}, INVALID, "max_duration"),
    ("unknown motion", {"motion": "spline"}, INVALID, "motion"),
    ("unknown profile", {"profile": "bezier"}, INVALID, "profile"),
    ("unknown optimizer", {"optimizer": "simplex"}, INVALID, "optimizer"),
    ("unknown fitness", {"fitness": "oracle"}, INVALID, "fitness"),
    ("unknown objective", {"objective": "beauty"}, INVALID, "objective"),
    (
        "arc outside workspace",
        {"motion": "arc", "via": [0.05, 0.5, 0.1], "goal": [0.4, 0.1, 0.05, 0.0]},
        OUT_OF_LIMITS,
        "leaves",
    ),
]


@pytest.fixture(scope="module")
def trajectory_counter(ros_system):
    """Counts every message on the JTC topic, so a test can check nothing was published."""
    from rclpy.qos import QoSProfile, QoSReliabilityPolicy
    from trajectory_msgs.msg import JointTrajectory

    _, client, _ = ros_system
    counter = {"count": 0}
    lock = threading.Lock()

    def on_message(_message: JointTrajectory) -> None:
        with lock:
            counter["count"] += 1

    client.node.create_subscription(
        JointTrajectory,
        "joint_trajectory_controller/joint_trajectory",
        on_message,
        QoSProfile(depth=10, reliability=QoSReliabilityPolicy.RELIABLE),
    )
    time.sleep(0.5)  # discovery
    return counter


@pytest.mark.parametrize(
    ("case", "fields", "code", "words"), BAD_INPUT_MATRIX, ids=[row[0] for row in BAD_INPUT_MATRIX]
)
def test_bad_input_matrix(ros_system, trajectory_counter, case, fields, code, words):
    _, client, _ = ros_system
    before = trajectory_counter["count"]
    response = client.plan(**{"start": START, "goal": GOAL, "execute": True, **fields})
    assert response.error_code == code, response.message
    assert words in response.message
    assert len(response.trajectory.points) == 0
    time.sleep(0.1)
    assert trajectory_counter["count"] == before, "a refused request published a trajectory"
    assert client.plan(start=START, goal=GOAL, optimizer="none").error_code == ResultCode.SUCCESS


def test_zero_length_move_and_default_duration_and_extreme_seeds(ros_system):
    _, client, _ = ros_system
    still = client.plan(start=START, goal=START, max_duration=0.0, seed=2**32 - 1)
    assert still.error_code == ResultCode.SUCCESS, still.message
    assert still.duration == pytest.approx(3.0)  # max_duration 0 = the parameter (3 s)
    assert all(math.isfinite(v) for p in still.trajectory.points for v in p.positions)
    for seed in (0, 1, 2**32 - 1):
        assert client.plan(start=START, goal=GOAL, seed=seed).error_code == ResultCode.SUCCESS


def run_planner_with(*parameters: str) -> subprocess.CompletedProcess[str]:
    command = [sys.executable, "-m", "arm_traj_planner.planner_node", "--ros-args"]
    for parameter in parameters:
        command += ["-p", parameter]
    return subprocess.run(command, capture_output=True, text=True, timeout=30, check=False)


@pytest.mark.parametrize(
    ("parameter", "words"),
    [
        ("max_duration:=-1.0", "max_duration"),
        ("optimizer_particles:=0", "optimizer_particles"),
        ("position_min:=[0.0, 0.0, 0.5, -3.0]", "position_min[2]"),
        ("rtppso_w_min:=1.5", "rtppso_w_min"),
        ("optimizer:=simplex", "optimizer"),
        ("max_velocity:=[0.5, 0.5]", "max_velocity"),
    ],
)
def test_bad_parameters_are_refused_at_start_up(parameter, words):
    completed = run_planner_with(parameter)
    assert completed.returncode == 2, completed.stderr
    assert "invalid parameters" in completed.stderr and words in completed.stderr


def test_bad_parameters_are_refused_at_runtime_and_the_old_value_stays(ros_system):
    from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
    from rcl_interfaces.srv import GetParameters, SetParameters

    _, client, _ = ros_system
    setter = client.node.create_client(SetParameters, "/planner/set_parameters")
    getter = client.node.create_client(GetParameters, "/planner/get_parameters")
    assert setter.wait_for_service(timeout_sec=10) and getter.wait_for_service(timeout_sec=10)

    def set_double(name: str, value: float):
        request = SetParameters.Request()
        request.parameters = [
            Parameter(
                name=name,
                value=ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=value),
            )
        ]
        return client._call(setter, request, 10.0).results[0]

    for name, value in (("max_duration", -5.0), ("rtppso_w_min", 1.9), ("sim_timeout", 0.0)):
        result = set_double(name, value)
        assert not result.successful and result.reason
    request = GetParameters.Request()
    request.names = ["max_duration", "rtppso_w_min"]
    values = client._call(getter, request, 10.0).values
    assert values[0].double_value == 3.0 and values[1].double_value == 0.0
    assert client.plan(start=START, goal=GOAL).duration == pytest.approx(3.0)
    # A valid change is taken and used by the next request.
    assert set_double("max_duration", 2.0).successful
    assert client.plan(start=START, goal=GOAL).duration == pytest.approx(2.0)
    assert set_double("max_duration", 3.0).successful


def _children(pid: int) -> set[int]:
    found: set[int] = set()
    for task in Path(f"/proc/{pid}/task").glob("*"):
        children = (task / "children").read_text().split()
        for child in map(int, children):
            found |= {child} | _children(child)
    return found


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    status = Path(f"/proc/{pid}/status")
    return status.exists() and "zombie" not in status.read_text()


def test_ctrl_c_on_the_bringup_stops_every_process():
    bringup = subprocess.Popen(
        [sys.executable, "-m", "arm_traj_planner.bringup"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    try:
        deadline = time.monotonic() + 20
        children: set[int] = set()
        while time.monotonic() < deadline and len(children) < 2:
            time.sleep(0.5)
            children = _children(bringup.pid)
        assert len(children) >= 2, "planner and sim did not start"
        time.sleep(2.0)  # let the nodes get into spin
        bringup.send_signal(signal.SIGINT)
        assert bringup.wait(timeout=20) == 0
        deadline = time.monotonic() + 5
        while time.monotonic() < deadline and any(_alive(pid) for pid in children):
            time.sleep(0.1)
        assert not [pid for pid in children if _alive(pid)], "orphans after Ctrl-C"
    finally:
        if bringup.poll() is None:
            bringup.kill()


def test_arm_finishes_its_move_when_the_planner_dies_and_a_new_planner_serves(ros_system):
    bringup, client, _ = ros_system
    assert client.reset(START).success
    assert client.wait_for_positions(START, 1e-3, timeout=5.0) is not None
    response = client.plan(start=START, goal=GOAL, optimizer="analytic", execute=True)
    assert response.error_code == ResultCode.SUCCESS
    planner = dict(bringup.processes)["planner"]
    time.sleep(0.8)
    planner.kill()  # SIGKILL mid-move: no goodbye
    planner.wait(timeout=5)
    moving = client.positions
    reached = client.wait_for_positions(GOAL, 1e-3, timeout=response.duration + 5.0)
    assert reached is not None, f"arm stopped at {client.positions} (was at {moving})"
    from arm_traj_planner.bringup import node_commands

    command = dict(node_commands())["planner"]
    bringup.start("planner_restarted", command)
    assert client.wait_ready(timeout=30.0)
    # The killed planner's service may still be discovered for a while (it never said
    # goodbye), so a first request can go out before the new server has matched the client:
    # retry as a real client would, and require an answer within a bounded time.
    # It also needs its first /joint_states before it can plan from the arm's state.
    deadline = time.monotonic() + 30.0
    response = None
    while (
        response is None or response.error_code != ResultCode.SUCCESS
    ) and time.monotonic() < deadline:
        try:
            response = client.plan(timeout=3.0, start=[], goal=START)
        except TimeoutError:
            continue
        if response.error_code != ResultCode.SUCCESS:
            assert "no joint state" in response.message, response.message
            time.sleep(0.2)
    assert response is not None and response.error_code == ResultCode.SUCCESS
    assert list(response.trajectory.points[0].positions) == pytest.approx(GOAL, abs=1e-3)
