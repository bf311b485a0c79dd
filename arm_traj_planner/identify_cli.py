"""``python -m arm_traj_planner identify``: identify the payload's slosh mode on the running arm.

Calls the planner node's ``identify_payload`` service (IdentifyPayload.srv): the node runs an
excitation move on its arm and fits the free decay. The client waits for the service within
``--timeout`` before sending, prints the fit (or ``--json``), and with ``--apply`` the node
also sets its payload_frequency_hz and payload_damping_ratio. Exit status: 0 success; 2 the
node answered with an error (its error code's name on stderr); 4 no answer within the timeout.
rclpy is imported only when the command runs, so ``plan`` keeps working without ROS.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
from typing import Any

from . import config as cfg
from .planner import ResultCode

IDENTIFY_EXIT = {"success": 0, "refused": 2, "unreachable": 4}


def add_identify_parser(commands: Any) -> argparse.ArgumentParser:
    """The ``identify`` subcommand's parser (its flags are the srv's request fields)."""
    parser = commands.add_parser(
        "identify",
        help="identify the payload's slosh mode (f, zeta) on the running arm",
        description=__doc__.split("\n")[0],
    )
    parser.add_argument(
        "--axis",
        default="",
        help=f"{', '.join(cfg.IDENTIFY_AXES)}: the axis the excitation moves "
        f"(default: parameter identify_axis, shipped '{cfg.PlannerConfig().identify_axis}')",
    )
    parser.add_argument(
        "--amplitude", type=float, default=0.0, help="m of the excitation move; 0 = parameter"
    )
    parser.add_argument(
        "--duration", type=float, default=0.0, help="s of free decay recorded; 0 = parameter"
    )
    parser.add_argument(
        "--source",
        default="",
        help=f"{', '.join(cfg.IDENTIFY_SOURCES)} (default: parameter identify_source)",
    )
    parser.add_argument(
        "--apply",
        action="store_true",
        help="set the planner's payload_frequency_hz and payload_damping_ratio to the fit",
    )
    parser.add_argument(
        "--timeout",
        type=float,
        default=60.0,
        help="s to wait for the service and its answer, in all (the run itself takes about "
        "the excitation plus --duration)",
    )
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    return parser


def response_to_dict(response: Any) -> dict[str, Any]:
    def number(value: float) -> float | str:
        return value if math.isfinite(value) else str(value)

    return {
        "error_code": int(response.error_code),
        "error": ResultCode(int(response.error_code)).name,
        "message": response.message,
        "frequency_hz": number(response.frequency_hz),
        "damping_ratio": number(response.damping_ratio),
        "amplitude": number(response.amplitude),
        "r_squared": number(response.r_squared),
        "residual_rms": number(response.residual_rms),
        "snr": number(response.snr),
        "source_topic": response.source_topic,
        "samples": int(response.samples),
        "decay_duration": number(response.decay_duration),
        "applied": bool(response.applied),
    }


def run_identify(arguments: argparse.Namespace) -> int:
    from .client import PlannerClient  # rclpy: only for this command

    client = PlannerClient(f"identify_cli_{os.getpid()}")
    try:
        try:
            response = client.identify(
                timeout=arguments.timeout,
                axis=arguments.axis,
                amplitude=float(arguments.amplitude),
                duration=float(arguments.duration),
                source=arguments.source,
                apply=bool(arguments.apply),
            )
        except TimeoutError as error:
            if arguments.json:
                print(json.dumps({"error": "UNREACHABLE", "message": str(error)}))
            else:
                print(f"error UNREACHABLE: {error}", file=sys.stderr)
            return IDENTIFY_EXIT["unreachable"]
    finally:
        client.close()
    result = response_to_dict(response)
    if response.error_code != ResultCode.SUCCESS:
        if arguments.json:
            print(json.dumps(result))
        else:
            print(f"error {result['error']}: {response.message}", file=sys.stderr)
        return IDENTIFY_EXIT["refused"]
    if arguments.json:
        print(json.dumps(result))
    else:
        print(
            f"payload mode from {response.source_topic}: f = {response.frequency_hz:.4f} Hz, "
            f"zeta = {response.damping_ratio:.4f}\n"
            f"fit: R^2 {response.r_squared:.5f}, residual RMS {response.residual_rms:.3g}, "
            f"SNR {response.snr:.3g}, {response.samples} samples over "
            f"{response.decay_duration:.2f} s"
            + (f"\n{response.message}" if response.message else "")
        )
    return IDENTIFY_EXIT["success"]
