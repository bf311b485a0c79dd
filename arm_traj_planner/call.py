"""``python -m arm_traj_planner call ...``: ask the running planner node, from the command line.

The same request flags as ``plan`` (cli.add_request_arguments). It uses the
``optimize_trajectory`` action for ``--fitness sim`` or with ``--progress`` (a progress bar on
the feedback; Ctrl-C cancels the goal and prints the best plan so far) and the
``plan_trajectory`` service otherwise. It waits for the server before sending, prints the same
table as ``plan`` (or ``--json``), and with ``--execute`` waits until /joint_states reach the
plan's end. Exit status (CALL_EXIT): 0 success; 2 the planner refused (the error code's name on
stderr); 3 cancelled (Ctrl-C; the best plan so far is printed, never executed); 4 the node
did not answer, rejected the goal or the arm did not reach the goal.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import rclpy
from arm_traj_interfaces.action import OptimizeTrajectory
from arm_traj_interfaces.srv import PlanTrajectory
from rcl_interfaces.srv import GetParameters
from rclpy.action import ActionClient
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions

from . import config as cfg
from . import ros_conversions as conv
from .planner import PlanRequest, ResultCode
from .report import summary_table

CALL_EXIT = {"success": 0, "refused": 2, "cancelled": 3, "unreachable": 4}
GOAL_TOLERANCE = 1e-3  # m or rad: --execute waits until every joint is this close to the end
CANCEL_WAIT_S = 10.0  # s a cancelled goal may take to return its best plan so far
EXECUTE_MARGIN_S = 10.0  # s beyond the plan's duration that --execute waits for the arm


def _json_number(value: float) -> float | str:
    return (
        value if math.isfinite(value) else ("inf" if value > 0 else "-inf" if value < 0 else "nan")
    )


def response_to_dict(response: Any, cancelled: bool = False) -> dict[str, Any]:
    """A PlanTrajectory response (or OptimizeTrajectory result) as plan --json prints it."""
    names, times, positions, velocities, accelerations = conv.trajectory_from_msg(
        response.trajectory
    )
    return {
        "error_code": int(response.error_code),
        "message": response.message,
        "joint_names": names,
        "duration": response.duration,
        "peak_velocity": [_json_number(v) for v in response.peak_velocity],
        "peak_acceleration": [_json_number(v) for v in response.peak_acceleration],
        "peak_jerk": [_json_number(v) for v in response.peak_jerk],
        "fitness": _json_number(response.fitness),
        "baseline_fitness": _json_number(response.baseline_fitness),
        "fitness_history": [_json_number(v) for v in response.fitness_history],
        "evaluations": int(response.evaluations),
        "planning_time": response.planning_time,
        "cancelled": cancelled,
        "time": times,
        "positions": positions,
        "velocities": velocities,
        "accelerations": accelerations,
    }


def node_limits(
    node: Node, planner: str, timeout: float = 2.0
) -> tuple[Sequence[float], Sequence[float], Sequence[float]]:
    """The running planner's max_velocity, max_acceleration, max_jerk (its parameters), or the
    defaults of config.py if it does not answer in time."""
    names = ["max_velocity", "max_acceleration", "max_jerk"]
    defaults = tuple(cfg.PARAMETER_BY_NAME[name].default for name in names)
    client = node.create_client(GetParameters, f"{planner}/get_parameters")
    try:
        if not client.wait_for_service(timeout_sec=timeout):
            return defaults
        done = threading.Event()
        future = client.call_async(GetParameters.Request(names=names))
        future.add_done_callback(lambda _future: done.set())
        if not done.wait(timeout) or future.result() is None:
            return defaults
        values = [list(value.double_array_value) for value in future.result().values]
        if all(len(v) == cfg.JOINT_COUNT for v in values):
            return values[0], values[1], values[2]
        return defaults
    finally:
        node.destroy_client(client)


@dataclass
class ActionOutcome:
    """How an action call ended: the result (None if none came), whether it was cancelled,
    whether the goal was rejected, and every feedback received (for rates and plots)."""

    result: Any = None
    cancelled: bool = False
    rejected: bool = False
    feedback: list[tuple[float, Any]] = field(default_factory=list)
    cancel_latency: float | None = None


class OptimizeCaller:
    """Client of ``optimize_trajectory`` on a node spun by another thread (PlannerClient's):
    every wait here is on an event set by that thread, never inside a callback."""

    def __init__(self, node: Node, name: str = "optimize_trajectory") -> None:
        self.node = node
        self.client = ActionClient(node, OptimizeTrajectory, name)

    def wait_for_server(self, timeout: float) -> bool:
        return bool(self.client.wait_for_server(timeout_sec=timeout))

    def run(
        self,
        goal: Any,
        timeout: float,
        on_feedback: Callable[[Any], None] | None = None,
        cancel_when: threading.Event | None = None,
    ) -> ActionOutcome:
        """Send the goal and wait up to ``timeout`` s for its result. Ctrl-C (KeyboardInterrupt
        in this thread) or ``cancel_when`` being set cancels it and waits for the best plan so
        far (``cancel_latency``: s from sending the cancel to the result)."""
        outcome = ActionOutcome()

        def feedback(message: Any) -> None:
            outcome.feedback.append((time.monotonic(), message.feedback))
            if on_feedback is not None:
                on_feedback(message.feedback)

        accepted = threading.Event()
        finished = threading.Event()
        deadline = time.monotonic() + timeout
        goal_future = self.client.send_goal_async(goal, feedback_callback=feedback)
        goal_future.add_done_callback(lambda _future: accepted.set())
        handle: Any = None
        result_future: Any = None
        try:
            if not accepted.wait(timeout):
                raise TimeoutError(f"the planner did not answer the goal within {timeout} s")
            handle = goal_future.result()
            if handle is None or not handle.accepted:
                outcome.rejected = True
                return outcome
            result_future = handle.get_result_async()
            result_future.add_done_callback(lambda _future: finished.set())
            while not finished.wait(0.05):
                if cancel_when is not None and cancel_when.is_set():
                    raise KeyboardInterrupt  # a deliberate cancel: the same path as Ctrl-C
                if time.monotonic() > deadline:
                    raise TimeoutError(f"no result within {timeout} s")
        except KeyboardInterrupt:
            outcome.cancelled = True
            if handle is None:  # Ctrl-C before the goal was accepted: wait for it, briefly
                if accepted.wait(CANCEL_WAIT_S):
                    handle = goal_future.result()
                if handle is None or not handle.accepted:
                    return outcome
            if result_future is None:
                result_future = handle.get_result_async()
                result_future.add_done_callback(lambda _future: finished.set())
            sent = time.monotonic()
            handle.cancel_goal_async()
            if not finished.wait(CANCEL_WAIT_S):
                return outcome
            outcome.cancel_latency = time.monotonic() - sent
        wrapped = result_future.result()
        outcome.result = None if wrapped is None else wrapped.result
        if outcome.result is not None:
            outcome.cancelled = outcome.cancelled or bool(outcome.result.cancelled)
        return outcome


class ProgressBar:
    """A tqdm bar over the optimiser's iterations, fed by the action's feedback."""

    def __init__(self, enabled: bool) -> None:
        self._bar: Any = None
        self._enabled = enabled
        self._lock = threading.Lock()

    def __call__(self, feedback: Any) -> None:
        if not self._enabled:
            return
        from tqdm import tqdm

        with self._lock:
            if self._bar is None:
                self._bar = tqdm(
                    total=int(feedback.iterations),
                    unit="it",
                    file=sys.stderr,
                    desc="optimising",
                    dynamic_ncols=True,
                )
            self._bar.update(int(feedback.iteration) - self._bar.n)
            self._bar.set_postfix_str(
                f"best {feedback.best_fitness:.4g} (baseline {feedback.baseline_fitness:.4g}), "
                f"{feedback.evaluations} evals, ~{feedback.estimated_time_left:.0f} s left",
                refresh=True,
            )

    def close(self) -> None:
        with self._lock:
            if self._bar is not None:
                self._bar.close()
                self._bar = None


def _print_result(
    response: Any,
    limits: tuple[Sequence[float], Sequence[float], Sequence[float]],
    cancelled: bool,
    as_json: bool,
) -> None:
    if as_json:
        print(json.dumps(response_to_dict(response, cancelled)))
        return
    print(
        summary_table(
            list(response.trajectory.joint_names),
            response.duration,
            response.peak_velocity,
            response.peak_acceleration,
            response.peak_jerk,
            limits,
        )
    )
    print(
        f"fitness {response.fitness:.6g}, baseline {response.baseline_fitness:.6g}, "
        f"{response.evaluations} evaluations, {1000 * response.planning_time:.1f} ms"
        + (" (cancelled: the best plan so far, not executed)" if cancelled else "")
    )


def _fail(name: str, message: str, status: int, as_json: bool) -> int:
    if as_json:
        code = ResultCode[name] if name in ResultCode.__members__ else None
        print(
            json.dumps(
                {
                    "error_code": None if code is None else int(code),
                    "error": name,
                    "message": message,
                }
            )
        )
    print(f"{name}: {message}", file=sys.stderr)
    return status


def run_call(arguments: argparse.Namespace, request: PlanRequest) -> int:
    """The ``call`` subcommand; returns the exit status (CALL_EXIT)."""
    from .client import PlannerClient

    # No rclpy signal handler: Ctrl-C must reach this thread as KeyboardInterrupt (to cancel
    # the goal) while the context stays up to send that cancel.
    if not rclpy.ok():
        rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
    client = PlannerClient(f"call_{time.monotonic_ns() % 10**9}", namespace=arguments.namespace)
    bar = ProgressBar(enabled=not arguments.json or sys.stderr.isatty())
    try:
        return _call(arguments, request, client, bar)
    except KeyboardInterrupt:
        return _fail(
            "CANCELLED",
            "interrupted before the planner answered",
            CALL_EXIT["cancelled"],
            arguments.json,
        )
    finally:
        bar.close()
        client.close()  # stops and joins its spin thread: no abort at exit
        rclpy.try_shutdown()


def _call(
    arguments: argparse.Namespace, request: PlanRequest, client: Any, bar: ProgressBar
) -> int:
    as_json = arguments.json
    use_action = arguments.progress or request.fitness == "sim"
    deadline = time.monotonic() + arguments.timeout
    message: Any
    if use_action:
        caller = OptimizeCaller(client.node)
        if not caller.wait_for_server(arguments.timeout):
            return _fail(
                "UNREACHABLE",
                "no optimize_trajectory action server",
                CALL_EXIT["unreachable"],
                as_json,
            )
        goal = conv.request_to_msg(request, OptimizeTrajectory.Goal())
        goal.execute = bool(arguments.execute)
        try:
            outcome = caller.run(goal, max(0.1, deadline - time.monotonic()), on_feedback=bar)
        except TimeoutError as error:
            return _fail("TIMEOUT", str(error), CALL_EXIT["unreachable"], as_json)
        bar.close()
        if outcome.rejected:
            return _fail(
                "REJECTED",
                "the planner is running as many goals as its parameter action_max_goals "
                "allows; try again when one has finished",
                CALL_EXIT["unreachable"],
                as_json,
            )
        if outcome.result is None:
            return _fail(
                "CANCELLED",
                "cancelled before the planner returned a plan",
                CALL_EXIT["cancelled"],
                as_json,
            )
        message, cancelled = outcome.result, outcome.cancelled
    else:
        if not client.wait_ready(arguments.timeout, need_sim=False):
            return _fail(
                "UNREACHABLE", "no plan_trajectory service", CALL_EXIT["unreachable"], as_json
            )
        fields = conv.request_to_msg(request, PlanTrajectory.Request())
        fields.execute = bool(arguments.execute)
        try:
            message = client.plan(
                timeout=max(0.1, deadline - time.monotonic()),
                **{name: getattr(fields, name) for name in fields.get_fields_and_field_types()},
            )
        except TimeoutError as error:
            return _fail("TIMEOUT", str(error), CALL_EXIT["unreachable"], as_json)
        cancelled = False
    if message.error_code != int(ResultCode.SUCCESS):
        name = ResultCode(message.error_code).name
        return _fail(name, message.message, CALL_EXIT["refused"], as_json)
    planner = (arguments.namespace.rstrip("/") + "/planner") if arguments.namespace else "planner"
    limits = node_limits(client.node, planner)
    _print_result(message, limits, cancelled, as_json)
    if arguments.execute and not cancelled and message.trajectory.points:
        target = list(message.trajectory.points[-1].positions)
        reached = client.wait_for_positions(
            target, GOAL_TOLERANCE, timeout=message.duration + EXECUTE_MARGIN_S
        )
        if reached is None:
            return _fail(
                "NOT_REACHED",
                f"/joint_states did not reach the plan's end {target} within "
                f"{message.duration + EXECUTE_MARGIN_S:.1f} s (arm at {client.positions})",
                CALL_EXIT["unreachable"],
                as_json,
            )
        if not as_json:
            print(f"arm within {GOAL_TOLERANCE:g} of the plan's end")
    if cancelled:
        print("CANCELLED: the best plan so far (not executed)", file=sys.stderr)
        return CALL_EXIT["cancelled"]
    return CALL_EXIT["success"]
