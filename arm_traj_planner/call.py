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
import bisect
import contextlib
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
from geometry_msgs.msg import Vector3Stamped
from rcl_interfaces.msg import ParameterType
from rcl_interfaces.srv import GetParameters
from rclpy.action import ActionClient
from rclpy.node import Node
from rclpy.qos import QoSProfile, QoSReliabilityPolicy
from rclpy.signals import SignalHandlerOptions
from sensor_msgs.msg import Imu, JointState

from . import config as cfg
from . import ros_conversions as conv
from .measurement import Recording
from .planner import PlanRequest, ResultCode
from .report import summary_table

CALL_EXIT = {"success": 0, "refused": 2, "cancelled": 3, "unreachable": 4}
GOAL_TOLERANCE = 1e-3  # m or rad: --execute waits until every joint is this close to the end
CANCEL_WAIT_S = 10.0  # s a cancelled goal may take to return its best plan so far
EXECUTE_MARGIN_S = 10.0  # s beyond the plan's duration that --execute waits for the arm
RESIDUAL_WATCH_S = 1.0  # s recorded after an executed move ends, for the payload's residual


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


def node_parameters(
    node: Node, planner: str, names: Sequence[str], timeout: float = 2.0
) -> dict[str, Any]:
    """The running planner's values of ``names`` (its get_parameters service); a parameter it
    does not answer for keeps config.py's default."""
    values = {name: cfg.PARAMETER_BY_NAME[name].default for name in names}
    client = node.create_client(GetParameters, f"{planner}/get_parameters")
    try:
        if not client.wait_for_service(timeout_sec=timeout):
            return values
        done = threading.Event()
        future = client.call_async(GetParameters.Request(names=list(names)))
        future.add_done_callback(lambda _future: done.set())
        if not done.wait(timeout) or future.result() is None:
            return values
        for name, value in zip(names, future.result().values, strict=False):
            default = values[name]
            if isinstance(default, tuple) and len(value.double_array_value):
                values[name] = tuple(value.double_array_value)
            elif isinstance(default, float) and value.type == ParameterType.PARAMETER_DOUBLE:
                values[name] = value.double_value
            elif isinstance(default, str) and value.type == ParameterType.PARAMETER_STRING:
                values[name] = value.string_value
            elif (
                isinstance(default, int)
                and not isinstance(default, bool)
                and value.type == ParameterType.PARAMETER_INTEGER
            ):
                values[name] = value.integer_value
        return values
    finally:
        node.destroy_client(client)


def node_limits(
    node: Node, planner: str, timeout: float = 2.0
) -> tuple[Sequence[float], Sequence[float], Sequence[float]]:
    """The running planner's max_velocity, max_acceleration, max_jerk, or config.py's
    defaults if it does not answer in time."""
    values = node_parameters(
        node, planner, ["max_velocity", "max_acceleration", "max_jerk"], timeout
    )
    return values["max_velocity"], values["max_acceleration"], values["max_jerk"]


class RunRecorder:
    """Records /joint_states, imu/data and payload/displacement on a spun node (for plots of
    an executed plan: measured beside planned). Times are the messages' stamps in s; call
    :meth:`recording` with the stamp the plan started at."""

    def __init__(self, node: Node, joint_names: Sequence[str]) -> None:
        self._node = node
        self._joint_names = list(joint_names)
        self._lock = threading.Lock()
        self._states: list[tuple[float, list[float]]] = []
        self._arrivals: list[float] = []  # time.monotonic() each joint state arrived
        self._imu: list[tuple[float, list[float], list[float], list[float]]] = []
        self._payload: list[tuple[float, list[float]]] = []
        qos = QoSProfile(depth=500, reliability=QoSReliabilityPolicy.RELIABLE)
        self._subscriptions = [
            node.create_subscription(JointState, "joint_states", self._on_state, qos),
            node.create_subscription(Imu, "imu/data", self._on_imu, qos),
            node.create_subscription(Vector3Stamped, "payload/displacement", self._on_payload, qos),
        ]

    def _on_state(self, message: JointState) -> None:
        positions = conv.positions_by_name(message, self._joint_names)
        if positions is not None:
            with self._lock:
                self._states.append((conv.time_seconds(message.header.stamp), positions))
                self._arrivals.append(time.monotonic())

    def _on_imu(self, message: Imu) -> None:
        a, w, o = message.linear_acceleration, message.angular_velocity, message.orientation
        with self._lock:
            self._imu.append(
                (
                    conv.time_seconds(message.header.stamp),
                    [a.x, a.y, a.z],
                    [w.x, w.y, w.z],
                    [o.x, o.y, o.z, o.w],
                )
            )

    def _on_payload(self, message: Vector3Stamped) -> None:
        v = message.vector
        with self._lock:
            self._payload.append((conv.time_seconds(message.header.stamp), [v.x, v.y, v.z]))

    def wait_first(self, timeout: float) -> bool:
        """True once a joint state has arrived (so the plan's start can be stamped)."""
        deadline = time.monotonic() + timeout
        while self.latest_stamp() is None:
            if time.monotonic() > deadline:
                return False
            time.sleep(0.02)
        return True

    def latest_stamp(self) -> float | None:
        """Stamp (s) of the newest joint state: the sim's clock now, near enough."""
        with self._lock:
            return self._states[-1][0] if self._states else None

    def stamp_after(self, received: float, timeout: float = 2.0) -> float | None:
        """Stamp (s) of the first joint state received after ``received`` (time.monotonic()):
        the arm's clock when the plan was sent. Not the newest stamp before it: trials run
        the sim's clock ahead without publishing, so that one can be seconds behind."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            with self._lock:
                index = bisect.bisect_left(self._arrivals, received)
                if index < len(self._states):
                    return self._states[index][0]
            time.sleep(0.005)
        return None

    def recording(self, start: float, end: float) -> Recording | None:
        """What arrived with stamps in [start, end], times relative to start; None if the
        sensors sent too little."""
        import numpy as np

        with self._lock:
            states = [item for item in self._states if start <= item[0] <= end]
            imu = [item for item in self._imu if start <= item[0] <= end]
            payload = [item for item in self._payload if start <= item[0] <= end]
        if len(states) < 4 or len(imu) < 8:
            return None
        return Recording(
            joint_times=np.array([t for t, _ in states]) - start,
            joint_positions=np.array([p for _, p in states]),
            imu_times=np.array([item[0] for item in imu]) - start,
            imu_linear_acceleration=np.array([item[1] for item in imu]),
            imu_angular_velocity=np.array([item[2] for item in imu]),
            imu_orientation_xyzw=np.array([item[3] for item in imu]),
            payload_times=np.array([t for t, _ in payload]) - start,
            payload_displacement=np.array([d for _, d in payload]).reshape(-1, 3),
        )

    def close(self) -> None:
        for subscription in self._subscriptions:
            self._node.destroy_subscription(subscription)


def plot_response(
    response: Any,
    limits: tuple[Sequence[float], Sequence[float], Sequence[float]],
    directory: str,
    request: PlanRequest,
    tool_offset: float,
    recording: Recording | None = None,
    closed_form: float | None = None,
    label: str = "",
) -> list[Any]:
    """The plots of a response (and of the run, if recorded): profiles, IMU vs planned,
    convergence, tool path for Cartesian moves. Returns the files written."""
    from pathlib import Path

    from . import plots

    out = Path(directory)
    _, times, positions, velocities, accelerations = conv.trajectory_from_msg(response.trajectory)
    signals = plots.signals_from_samples(times, positions, velocities, accelerations)
    names = list(response.trajectory.joint_names)
    written = [
        plots.plot_profiles(
            signals, names, limits, out / "profiles.png", title=label, measured=recording
        )
    ]
    if recording is not None:
        written.append(plots.plot_imu(signals, recording, tool_offset, out / "imu.png", label))
    if len(response.fitness_history):
        written.append(
            plots.plot_convergence(
                [(label or "this plan", list(response.fitness_history))],
                out / "convergence.png",
                baseline=response.baseline_fitness,
                closed_form=closed_form,
                title=f"convergence: {label}" if label else "",
            )
        )
    if request.motion not in ("", "joint"):
        written.append(
            plots.plot_tool_path(
                signals,
                tool_offset,
                out / "tool_path.png",
                via=request.via,
                waypoints=request.waypoints,
                title=f"tool path: {label}" if label else "",
            )
        )
    return written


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
    use_action = arguments.progress or request.fitness == "sim"
    deadline = time.monotonic() + arguments.timeout
    recorder = (
        RunRecorder(client.node, cfg.PARAMETER_BY_NAME["joint_names"].default)
        if arguments.plot and arguments.execute
        else None
    )
    if recorder is not None:
        recorder.wait_first(min(5.0, arguments.timeout))
    try:
        return _call_and_report(arguments, request, client, bar, use_action, deadline, recorder)
    finally:
        if recorder is not None:
            recorder.close()


def _call_and_report(
    arguments: argparse.Namespace,
    request: PlanRequest,
    client: Any,
    bar: ProgressBar,
    use_action: bool,
    deadline: float,
    recorder: RunRecorder | None,
) -> int:
    as_json = arguments.json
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
    started = recorder.stamp_after(time.monotonic()) if recorder is not None else None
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
    if arguments.plot:
        recording = None
        if recorder is not None and started is not None:
            time.sleep(RESIDUAL_WATCH_S)  # the payload's residual after the move
            recording = recorder.recording(started, started + message.duration + RESIDUAL_WATCH_S)
        closed_form = None
        if not use_action and request.fitness != "sim":
            with contextlib.suppress(Exception):
                analytic = conv.request_to_msg(request, PlanTrajectory.Request())
                fields = {n: getattr(analytic, n) for n in analytic.get_fields_and_field_types()}
                fields.update(optimizer="analytic", execute=False)
                reply = client.plan(timeout=10.0, **fields)
                if reply.error_code == int(ResultCode.SUCCESS):
                    closed_form = reply.fitness
        tool_offset = float(node_parameters(client.node, planner, ["tool_offset"])["tool_offset"])
        for path in plot_response(
            message,
            limits,
            arguments.plot,
            request,
            tool_offset,
            recording=recording,
            closed_form=closed_form,
            label=f"{request.motion or 'joint'} move"
            + (", cancelled" if cancelled else "")
            + " (jerk: finite difference of the points sent)",
        ):
            print(f"plot: {path}", file=sys.stderr)
    if cancelled:
        print("CANCELLED: the best plan so far (not executed)", file=sys.stderr)
        return CALL_EXIT["cancelled"]
    return CALL_EXIT["success"]
