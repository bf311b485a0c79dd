"""Command line: plan a move with the core alone, no ROS (``plan``), or ask the running
planner node (``call``, call.py) with the same request flags.

    python -m arm_traj_planner plan --start 0.1 0.1 0.05 0 --goal 0.4 0.3 0.15 1.5708 --json
    python -m arm_traj_planner call --goal 0.4 0.3 0.15 1.5708 --fitness sim --execute

Prints one JSON object (the service response's fields plus joint_names, time and the sampled
positions, velocities and accelerations, one row per sample), or a readable table without
--json. Errors exit non-zero with a JSON object holding error_code and message.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Sequence
from typing import Any

from . import config as cfg
from .identify_cli import add_identify_parser, run_identify
from .planner import REQUEST_CHOICES, PlanningError, PlanRequest, PlanResult, ResultCode, plan
from .report import summary_table


def _json_number(value: float) -> float | str:
    # JSON has no inf/NaN; a trapezoid's peak jerk is infinite, so spell it out.
    return (
        value if math.isfinite(value) else ("inf" if value > 0 else "-inf" if value < 0 else "nan")
    )


def result_to_dict(result: PlanResult) -> dict[str, Any]:
    """The response's fields plus the sampled trajectory, as JSON-ready values."""
    samples = result.samples
    return {
        "error_code": int(ResultCode.SUCCESS),
        "message": result.message,
        "joint_names": list(result.trajectory.joint_names),
        "duration": result.duration,
        "peak_velocity": [_json_number(v) for v in result.peak_velocity],
        "peak_acceleration": [_json_number(v) for v in result.peak_acceleration],
        "peak_jerk": [_json_number(v) for v in result.peak_jerk],
        "fitness": _json_number(result.fitness),
        "baseline_fitness": _json_number(result.baseline_fitness),
        "fitness_history": [_json_number(v) for v in result.fitness_history],
        "evaluations": result.evaluations,
        "planning_time": result.planning_time,
        "motion": result.motion,
        "profile": result.profile,
        "optimizer": result.optimizer,
        "objective": result.objective,
        "fitness_source": result.fitness_source,
        "time": samples.time.tolist(),
        "positions": samples.positions.tolist(),
        "velocities": samples.velocities.tolist(),
        "accelerations": samples.accelerations.tolist(),
    }


def add_request_arguments(parser: argparse.ArgumentParser, *, start_required: bool) -> None:
    """The flags of one planning request, shared by ``plan`` (the core here) and ``call`` (the
    running node): add a request flag here, and to :func:`request_from_arguments`, once."""
    parser.add_argument(
        "--start",
        nargs=4,
        type=float,
        required=start_required,
        default=(),
        metavar=("X", "Y", "Z", "Q"),
        help="m, m, m, rad" + ("" if start_required else "; omitted = the arm's /joint_states"),
    )
    parser.add_argument("--goal", nargs=4, type=float, default=(), metavar=("X", "Y", "Z", "Q"))
    parser.add_argument(
        "--via",
        nargs="+",
        type=float,
        default=(),
        metavar="V",
        help="arc: X Y Z of a point on the arc; path: 3 values per arc segment",
    )
    parser.add_argument(
        "--waypoints",
        nargs="+",
        type=float,
        default=(),
        metavar="W",
        help="path: X Y Z Q of each segment's end",
    )
    parser.add_argument(
        "--segments",
        nargs="+",
        default=(),
        choices=("line", "arc"),
        help="path: the motion of each segment",
    )
    parser.add_argument(
        "--blend-radius",
        nargs="+",
        type=float,
        default=(),
        metavar="R",
        help="path: blend radius (m) at the waypoints, one for every inner waypoint or one "
        "per waypoint (the last 0); 0 = stop there",
    )
    parser.add_argument("--max-duration", type=float, default=0.0, help="s; 0 = config")
    parser.add_argument(
        "--vibration-frequency",
        type=float,
        default=0.0,
        help="Hz of the payload's slosh mode; 0 = parameter payload_frequency_hz",
    )
    parser.add_argument(
        "--vibration-damping",
        type=float,
        default=0.0,
        help="damping ratio of the slosh mode; 0 = parameter, negative = undamped (0)",
    )
    parser.add_argument(
        "--vibration-band",
        type=float,
        default=0.0,
        help="relative band half-width b (worst case over f(1-b)..f(1+b)); 0 = parameter, "
        "negative = the one frequency (b = 0)",
    )
    parser.add_argument("--seed", type=int, default=0, help="0 = nondeterministic")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument(
        "--plot", default=None, metavar="DIR", help="also write PNG plots of the plan into DIR"
    )
    add_choice_arguments(parser)


def request_from_arguments(arguments: argparse.Namespace) -> PlanRequest:
    """The PlanRequest the shared request flags describe."""
    return PlanRequest(
        **{name: getattr(arguments, name) for name in REQUEST_CHOICES},
        start=tuple(arguments.start),
        goal=tuple(arguments.goal),
        via=tuple(arguments.via),
        waypoints=tuple(arguments.waypoints),
        segment_motions=tuple(arguments.segments),
        blend_radii=tuple(arguments.blend_radius),
        max_duration=arguments.max_duration,
        seed=arguments.seed,
        vibration_frequency=arguments.vibration_frequency,
        vibration_damping=arguments.vibration_damping,
        vibration_band=arguments.vibration_band,
    )


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="python -m arm_traj_planner", description=__doc__.split("\n")[0]
    )
    commands = parser.add_subparsers(dest="command", required=True)
    plan_parser = commands.add_parser("plan", help="plan one move with the core and print it")
    plan_parser.add_argument(
        "--config", default=None, help="planner YAML (default: config/planner.yaml)"
    )
    add_request_arguments(plan_parser, start_required=True)
    call_parser = commands.add_parser(
        "call",
        help="ask the running planner node (the action with a progress bar for sim fitness or "
        "--progress, else the service) and print the result",
    )
    add_request_arguments(call_parser, start_required=False)
    call_parser.add_argument(
        "--execute",
        action="store_true",
        help="run the plan on the arm and wait until /joint_states reach its end",
    )
    call_parser.add_argument(
        "--progress",
        action="store_true",
        help="use the action and show a progress bar (always so for --fitness sim)",
    )
    call_parser.add_argument(
        "--timeout", type=float, default=600.0, help="s to wait for the node and the plan"
    )
    call_parser.add_argument("--namespace", default="", help="namespace of the planner node")
    add_identify_parser(commands)
    return parser


def choice_help(name: str) -> str:
    """Help of the flag of request field ``name``: its choices from config.py, the one list."""
    spec = cfg.PARAMETER_BY_NAME[name]
    assert spec.choices is not None
    return f"{', '.join(spec.choices)} (default: config, shipped '{spec.default}')"


def add_choice_arguments(parser: argparse.ArgumentParser) -> None:
    """A ``--<field>`` flag for every request field that takes a parameter's choices
    (planner.REQUEST_CHOICES), unless the parser already has one; '' = the config's value."""
    for name in REQUEST_CHOICES:
        flag = "--" + name.replace("_", "-")
        if flag in parser._option_string_actions:  # a flag with help of its own already
            continue
        parser.add_argument(flag, default="", help=choice_help(name))


def _fail(code: ResultCode, message: str, as_json: bool) -> int:
    if as_json:
        print(json.dumps({"error_code": int(code), "error": code.name, "message": message}))
    else:
        print(f"error {code.name}: {message}", file=sys.stderr)
    return 2


def main(argv: Sequence[str] | None = None) -> int:
    arguments = build_parser().parse_args(argv)
    if arguments.command == "call":
        from .call import run_call  # rclpy only here: `plan` works without ROS

        return run_call(arguments, request_from_arguments(arguments))
    if arguments.command == "identify":
        return run_identify(arguments)
    try:
        config_path = arguments.config or cfg.default_config_dir() / "planner.yaml"
        config = cfg.build_config(cfg.load_yaml_parameters(config_path))
    except (OSError, cfg.ConfigError) as error:
        return _fail(ResultCode.INVALID_REQUEST, f"configuration: {error}", arguments.json)
    request = request_from_arguments(arguments)
    try:
        result = plan(request, config)
    except PlanningError as error:
        return _fail(error.code, error.message, arguments.json)
    except Exception as error:
        return _fail(ResultCode.INTERNAL_ERROR, f"{type(error).__name__}: {error}", arguments.json)
    if arguments.json:
        print(json.dumps(result_to_dict(result)))
    else:
        print(
            summary_table(
                result.trajectory.joint_names,
                result.duration,
                result.peak_velocity,
                result.peak_acceleration,
                result.peak_jerk,
                (config.max_velocity, config.max_acceleration, config.max_jerk),
            )
        )
        print(
            f"fitness {result.fitness:.6g} ({result.objective}), "
            f"baseline {result.baseline_fitness:.6g}, "
            f"{result.evaluations} evaluations, {1000 * result.planning_time:.1f} ms"
        )
    if arguments.plot:
        from .plots import plot_plan_result  # matplotlib only when asked for

        for path in plot_plan_result(result, request, config, arguments.plot):
            print(f"plot: {path}", file=sys.stderr)
    return 0
