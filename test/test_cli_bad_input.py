"""The bad-input matrix through the command line: exit non-zero, one JSON object naming the
field, never a traceback. (The same cases through ROS: test_ros_reliability.py.)"""

from __future__ import annotations

import json

import pytest

from arm_traj_planner.cli import main
from arm_traj_planner.planner import ResultCode

START = ["--start", "0.1", "0.1", "0.05", "0"]
GOAL = ["--goal", "0.4", "0.3", "0.15", "1.5708"]

CASES = [
    (
        "NaN in goal",
        [*START, "--goal", "0.4", "nan", "0.1", "0"],
        ResultCode.INVALID_REQUEST,
        "goal[1]",
    ),
    (
        "inf in start",
        ["--start", "0.1", "0.1", "inf", "0", *GOAL],
        ResultCode.INVALID_REQUEST,
        "start[2]",
    ),
    (
        "NaN in via",
        [*START, *GOAL, "--motion", "arc", "--via", "0.2", "nan", "0.1"],
        ResultCode.INVALID_REQUEST,
        "via[1]",
    ),
    ("empty goal", [*START], ResultCode.INVALID_REQUEST, "goal is empty"),
    (
        "goal outside limits",
        [*START, "--goal", "0.4", "0.3", "0.5", "0"],
        ResultCode.OUT_OF_LIMITS,
        "joint_z",
    ),
    (
        "start outside limits",
        ["--start", "0.7", "0.1", "0.05", "0", *GOAL],
        ResultCode.OUT_OF_LIMITS,
        "joint_x",
    ),
    (
        "via of wrong length",
        [*START, *GOAL, "--motion", "arc", "--via", "0.2", "0.2"],
        ResultCode.INVALID_REQUEST,
        "via",
    ),
    (
        "collinear arc",
        [
            *START,
            "--goal",
            "0.4",
            "0.3",
            "0.15",
            "0",
            "--motion",
            "arc",
            "--via",
            "0.25",
            "0.2",
            "0.1",
        ],
        1,
        "collinear",
    ),
    (
        "coincident arc",
        [*START, *GOAL, "--motion", "arc", "--via", "0.1", "0.1", "0.05"],
        1,
        "coincides",
    ),
    (
        "via missing for arc",
        [*START, *GOAL, "--motion", "arc"],
        ResultCode.INVALID_REQUEST,
        "needs via",
    ),
    (
        "via given for line",
        [*START, *GOAL, "--motion", "line", "--via", "0.2", "0.2", "0.1"],
        1,
        "via",
    ),
    (
        "negative max_duration",
        [*START, *GOAL, "--max-duration", "-1"],
        ResultCode.INVALID_REQUEST,
        "max_duration",
    ),
    (
        "too short",
        [*START, *GOAL, "--max-duration", "0.2"],
        ResultCode.INFEASIBLE,
        "shortest feasible duration",
    ),
    (
        "absurdly long",
        [*START, *GOAL, "--max-duration", "1e9"],
        ResultCode.INVALID_REQUEST,
        "max_duration",
    ),
    ("unknown motion", [*START, *GOAL, "--motion", "spline"], ResultCode.INVALID_REQUEST, "motion"),
    (
        "unknown profile",
        [*START, *GOAL, "--profile", "bezier"],
        ResultCode.INVALID_REQUEST,
        "profile",
    ),
    (
        "unknown optimizer",
        [*START, *GOAL, "--optimizer", "simplex"],
        ResultCode.INVALID_REQUEST,
        "optimizer",
    ),
    (
        "unknown objective",
        [*START, *GOAL, "--objective", "beauty"],
        ResultCode.INVALID_REQUEST,
        "objective",
    ),
    ("seed too large", [*START, *GOAL, "--seed", str(2**32)], ResultCode.INVALID_REQUEST, "seed"),
    ("negative seed", [*START, *GOAL, "--seed", "-1"], ResultCode.INVALID_REQUEST, "seed"),
    (
        "negative frequency",
        [*START, *GOAL, "--vibration-frequency", "-4"],
        ResultCode.INVALID_REQUEST,
        "vibration_freq",
    ),
    (
        "frequency too high",
        [*START, *GOAL, "--vibration-frequency", "1e4"],
        ResultCode.INVALID_REQUEST,
        "vibration_freq",
    ),
    (
        "band too wide",
        [*START, *GOAL, "--vibration-band", "0.95"],
        ResultCode.INVALID_REQUEST,
        "vibration_band",
    ),
    (
        "damping over 0.9",
        [*START, *GOAL, "--vibration-damping", "2"],
        ResultCode.INVALID_REQUEST,
        "vibration_damping",
    ),
    (
        "NaN band",
        [*START, *GOAL, "--vibration-band", "nan"],
        ResultCode.INVALID_REQUEST,
        "vibration_band",
    ),
    (
        "path without waypoints",
        [*START, "--motion", "path", "--segments", "line"],
        ResultCode.INVALID_REQUEST,
        "waypoints",
    ),
]


@pytest.mark.parametrize(("case", "argv", "code", "words"), CASES, ids=[c[0] for c in CASES])
def test_cli_refuses_bad_input_with_code_and_message(capsys, case, argv, code, words):
    exit_code = main(["plan", *argv, "--json"])
    output = json.loads(capsys.readouterr().out)
    assert exit_code != 0
    assert output["error_code"] == code, output
    assert words in output["message"]


def test_cli_plans_a_zero_length_move_and_extreme_seeds(capsys):
    for seed in ("0", "1", str(2**32 - 1)):
        assert (
            main(["plan", *START, "--goal", "0.1", "0.1", "0.05", "0", "--seed", seed, "--json"])
            == 0
        )
        output = json.loads(capsys.readouterr().out)
        assert output["error_code"] == ResultCode.SUCCESS and output["positions"][-1] == [
            0.1,
            0.1,
            0.05,
            0.0,
        ]
