"""The planner node: serves ``plan_trajectory`` (service, quick calls) and
``optimize_trajectory`` (action: feedback after every optimiser iteration, cancel returns the
best plan so far) and, with execute, publishes the result.

A thin adapter: parameters and messages in, one :func:`arm_traj_planner.planner.plan` call,
messages out. Every exception is caught in the callback and returned as an error code
(an exception escaping an rclpy callback kills the node and leaves the client hanging).

Both run one code path (:meth:`PlannerNode._serve`: plan() with its callback and should_stop).
Threads: the service and the action run in a reentrant callback group, the /joint_states
subscription in its own group, on a MultiThreadedExecutor with a thread per allowed goal
(action_max_goals) plus some for service calls, goal and cancel requests, so several requests
are served at once, a cancel is taken while its goal plans, and a request never waits on a
callback that cannot run. A goal beyond action_max_goals is rejected at once, not queued.
The arms of ``fitness: sim`` are not on this executor: each SimChannel has nodes and threads
of its own (sim_evaluator.py).
"""

from __future__ import annotations

import contextlib
import sys
import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import replace
from typing import Any

import rclpy
from arm_traj_interfaces.action import OptimizeTrajectory
from arm_traj_interfaces.srv import IdentifyPayload, PlanTrajectory
from rcl_interfaces.msg import (
    FloatingPointRange,
    IntegerRange,
    ParameterDescriptor,
    SetParametersResult,
)
from rclpy.action import ActionServer, CancelResponse, GoalResponse
from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.exceptions import ParameterException
from rclpy.executors import ExternalShutdownException, MultiThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import QoSDurabilityPolicy, QoSProfile, QoSReliabilityPolicy
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory

from . import config as cfg
from . import ros_conversions as conv
from . import ros_graph
from .payload_identifier import PayloadIdentifier
from .planner import (
    Infeasible,
    PlanningError,
    PlanRequest,
    Progress,
    ResultCode,
    SimulatorUnavailable,
    plan,
)
from .sim_evaluator import DrainedSubscriptions, SimEvaluator

TRAJECTORY_TOPIC = "joint_trajectory_controller/joint_trajectory"
JOINT_STATES_TOPIC = "joint_states"
# Executor threads beyond one per allowed goal: service calls, goal/cancel/result requests.
SPARE_THREADS = 4

# Only the latest joint state matters here (an empty start), so depth 1: during a trial the
# root arm publishes thousands of states per second and this executor takes just the newest.
# All clients of a service share one reply topic: with the default keep-last 10, a burst of
# replies to many clients can push one out of the writer's history before its client has
# acknowledged it (a lost response, seen once in 1600 under 8 x 100 load). Keep more.
SERVICE_QOS = QoSProfile(depth=1000, reliability=QoSReliabilityPolicy.RELIABLE)
LATEST_STATE_QOS = QoSProfile(depth=1, reliability=QoSReliabilityPolicy.RELIABLE)
RELIABLE = QoSProfile(
    depth=10,
    reliability=QoSReliabilityPolicy.RELIABLE,
    durability=QoSDurabilityPolicy.VOLATILE,
)
# The graph is checked for a second planner or doubled arms this often during start-up
# (discovery takes a moment), then only when a sim plan fails.
GRAPH_CHECK_PERIOD_S = 2.0
GRAPH_CHECKS_AT_START = 5


def descriptor(spec: cfg.ParameterSpec) -> ParameterDescriptor:
    """A ParameterDescriptor with the spec's description and, for scalars, its range."""
    text = spec.description
    if spec.choices:
        text += f" One of: {', '.join(spec.choices)}."
    result = ParameterDescriptor(description=text)
    if isinstance(spec.default, bool) or spec.low is None or spec.high is None:
        return result
    if isinstance(spec.default, int):
        result.integer_range = [
            IntegerRange(from_value=int(spec.low), to_value=int(spec.high), step=1)
        ]
    elif isinstance(spec.default, float):
        result.floating_point_range = [
            FloatingPointRange(from_value=float(spec.low), to_value=float(spec.high), step=0.0)
        ]
    return result


def _ros_value(value: Any) -> Any:
    return list(value) if isinstance(value, tuple) else value


class PlannerNode(Node):
    """ROS 2 adapter around the planner core."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__("planner", **kwargs)
        for spec in cfg.PARAMETERS:
            self.declare_parameter(spec.name, _ros_value(spec.default), descriptor(spec))
        # Raises ConfigError for a bad YAML: main() reports it and exits non-zero.
        self._config = cfg.build_config(
            {spec.name: self.get_parameter(spec.name).value for spec in cfg.PARAMETERS}
        )
        self.add_on_set_parameters_callback(self._on_set_parameters)

        self._state_lock = threading.Lock()
        self._latest_positions: list[float] | None = None
        self._service_group = ReentrantCallbackGroup()
        # Not on this node's executor: during trials the root arm publishes thousands of joint
        # states per second, and each would cost the executor ~250 us of Python.
        self._state_subscription = DrainedSubscriptions(
            self,
            f"{self.get_name()}_joint_states",
            [(JointState, JOINT_STATES_TOPIC, LATEST_STATE_QOS, self._on_joint_state)],
        )
        self._trajectory_publisher = self.create_publisher(
            JointTrajectory, TRAJECTORY_TOPIC, RELIABLE
        )
        # Arms that measure candidates for fitness 'sim' (namespaces are fixed at start-up).
        self.sim_evaluator = SimEvaluator(
            self,
            [namespace.strip("/") for namespace in self._config.sim_namespaces],
            self._config.joint_names,
            timeout=self._config.sim_timeout,
            settle_time=self._config.sim_settle_time,
            sample_rate_hz=self._config.sample_rate_hz,
            filter_cutoff_hz=self._config.sim_filter_cutoff_hz,
            return_move=self._return_move if self._config.trial_reset == "return_move" else None,
            transport=self._config.trial_transport,
        )
        self.create_service(
            PlanTrajectory,
            "plan_trajectory",
            self._on_plan,
            qos_profile=SERVICE_QOS,
            callback_group=self._service_group,
        )
        # identify_payload: an excitation move on this node's arm, then a fit of the free decay.
        # It and the trials of fitness: sim take turns on the arm (_arm_lock).
        self._arm_lock = threading.Lock()
        self._identifier = PayloadIdentifier(
            self,
            self._trajectory_publisher.publish,
            wake_arm=self.sim_evaluator.restore if self._config.trial_reset == "reset" else None,
            last_known_positions=self._last_known_positions,
        )
        self.create_service(
            IdentifyPayload,
            "identify_payload",
            self._on_identify,
            qos_profile=SERVICE_QOS,
            callback_group=self._service_group,
        )
        self._graph_reported: set[str] = set()
        self._graph_checks = 0
        self._graph_timer = self.create_timer(GRAPH_CHECK_PERIOD_S, self._check_graph)
        # Fixed at start-up: main() sizes the executor from it.
        self.max_goals = self._config.action_max_goals
        self._goal_lock = threading.Lock()
        self._active_goals = 0
        self._action_server = ActionServer(
            self,
            OptimizeTrajectory,
            "optimize_trajectory",
            execute_callback=self._on_optimize,
            goal_callback=self._on_goal,
            cancel_callback=lambda _goal_handle: CancelResponse.ACCEPT,
            callback_group=self._service_group,
        )
        self.get_logger().info(
            f"serving {self.resolve_service_name('plan_trajectory')} and the action "
            f"optimize_trajectory (at most {self.max_goals} goals at once); default optimizer "
            f"'{self._config.optimizer}', profile '{self._config.profile}', "
            f"max_duration {self._config.max_duration} s"
        )

    def _return_move(
        self, current: Sequence[float], start: Sequence[float]
    ) -> tuple[JointTrajectory, float]:
        """A real arm's way back to a candidate's start (trial_reset: return_move): the
        closed-form smoothest S-curve within max_duration, or the shortest if that is too
        short for the distance."""
        config = self._config
        request = PlanRequest(
            start=tuple(current),
            goal=tuple(start),
            optimizer="analytic",
            profile="scurve",
            objective="peak_accel_normalized",
        )
        try:
            result = plan(request, config)
        except Infeasible as error:
            result = plan(replace(request, max_duration=error.shortest_duration), config)
        return conv.trajectory_to_msg(
            result.trajectory.joint_names, result.samples
        ), result.duration

    # -- parameters ---------------------------------------------------------------------------
    def _on_set_parameters(self, parameters: Sequence[Parameter]) -> SetParametersResult:
        values = self._config.values()
        for parameter in parameters:
            value = parameter.value
            values[parameter.name] = tuple(value) if isinstance(value, list | tuple) else value
        try:
            new_config = cfg.build_config(values)
        except cfg.ConfigError as error:
            return SetParametersResult(successful=False, reason=str(error))
        for fixed in ("sim_namespaces", "trial_reset", "trial_transport", "action_max_goals"):
            if getattr(new_config, fixed) != getattr(self._config, fixed):
                return SetParametersResult(
                    successful=False, reason=f"{fixed} is fixed at start-up; restart the node"
                )
        self.sim_evaluator.configure(
            new_config.sim_timeout, new_config.sim_settle_time, new_config.sample_rate_hz
        )
        self._config = new_config
        return SetParametersResult(successful=True)

    # -- the ROS graph: a second planner, doubled arms ------------------------------------------
    def _graph_conflicts(self) -> list[str]:
        return ros_graph.conflicts(self, self._config.sim_namespaces)

    def _check_graph(self) -> None:
        """Start-up check (timer): log each conflict once."""
        self._graph_checks += 1
        if self._graph_checks >= GRAPH_CHECKS_AT_START:
            self._graph_timer.cancel()
        for problem in self._graph_conflicts():
            if problem not in self._graph_reported:
                self._graph_reported.add(problem)
                self.get_logger().warning(problem)

    # -- callbacks ----------------------------------------------------------------------------
    def _on_joint_state(self, message: JointState) -> None:
        positions = conv.positions_by_name(message, self._config.joint_names)
        if positions is not None:
            with self._state_lock:
                self._latest_positions = positions

    def _on_plan(self, request: Any, response: Any) -> Any:
        # A node shutting down stops a long (sim) plan at its next candidate.
        self._serve(request, response, should_stop=lambda: not self.context.ok())
        return response

    def _on_goal(self, goal_request: Any) -> GoalResponse:
        """Admit a goal if fewer than action_max_goals are planning; else reject it now (a
        queued goal would hold a client for the length of the others' plans)."""
        with self._goal_lock:
            if self._active_goals >= self.max_goals:
                self.get_logger().warning(
                    f"optimize_trajectory goal rejected: {self._active_goals} goals are "
                    f"planning, the limit (parameter action_max_goals) is {self.max_goals}"
                )
                return GoalResponse.REJECT
            self._active_goals += 1  # released when its execute callback ends
        return GoalResponse.ACCEPT

    def _on_optimize(self, goal_handle: Any) -> Any:
        result = OptimizeTrajectory.Result()
        try:

            def feedback(progress: Progress) -> None:
                try:
                    goal_handle.publish_feedback(conv.feedback_msg(progress))
                except Exception as error:  # a lost feedback must not lose the plan
                    self.get_logger().warning(f"feedback not sent: {error!r}")

            stopped = self._serve(
                goal_handle.request,
                result,
                should_stop=lambda: goal_handle.is_cancel_requested or not self.context.ok(),
                callback=feedback,
                on_stop="best",
                may_execute=lambda: not goal_handle.is_cancel_requested,
            )
            result.cancelled = stopped or goal_handle.is_cancel_requested
            if goal_handle.is_cancel_requested:
                goal_handle.canceled()
            elif result.error_code == int(ResultCode.SUCCESS) and not stopped:
                goal_handle.succeed()
            else:
                goal_handle.abort()
        except Exception as error:  # nothing escapes into the executor
            conv.fill_error(result, ResultCode.INTERNAL_ERROR, f"{type(error).__name__}: {error}")
            self.get_logger().error(f"internal error in optimize_trajectory: {error!r}")
            with contextlib.suppress(Exception):
                goal_handle.abort()
        finally:
            with self._goal_lock:
                self._active_goals -= 1
        return result

    def _trials_spread(self, before: dict[str, int]) -> str:
        """', trials per arm: a 32, b 32' since ``before`` (how fitness sim was spread)."""
        after = self.sim_evaluator.trial_counts()
        return ", trials per arm: " + ", ".join(
            f"{label} {after[label] - before.get(label, 0)}" for label in after
        )

    def _serve(
        self,
        request: Any,
        response: Any,
        *,
        should_stop: Callable[[], bool],
        callback: Callable[[Progress], None] | None = None,
        on_stop: str = "raise",
        may_execute: Callable[[], bool] = lambda: True,
    ) -> bool:
        """The one code path of the service and the action: request message in, plan(),
        response (or result) message filled, the trajectory published if asked and allowed.
        Returns True if should_stop ended the plan early (on_stop 'best': the best so far,
        never executed)."""
        began = time.perf_counter()
        config = self._config  # one consistent snapshot for the whole request
        try:
            with self._state_lock:
                latest = None if self._latest_positions is None else list(self._latest_positions)
            trials_before = self.sim_evaluator.trial_counts()
            result = plan(
                conv.request_from_msg(request, latest),
                config,
                evaluator=self._arm_evaluator,
                should_stop=should_stop,
                callback=callback,
                on_stop=on_stop,
            )
            conv.fill_response(response, result)
            execute = request.execute and not result.cancelled and may_execute()
            if execute:
                if result.fitness_source == "sim":
                    # The trials left the arms frozen at some candidate's end: put them back
                    # at the start, at rest and paced, before the real move.
                    self.sim_evaluator.restore(result.samples.positions[0].tolist())
                self._trajectory_publisher.publish(response.trajectory)
            self.get_logger().info(
                f"planned {result.motion}/{result.profile}/{result.optimizer}: "
                f"{result.duration:.3f} s, fitness {result.fitness:.4g} "
                f"(baseline {result.baseline_fitness:.4g}), {result.evaluations} evaluations, "
                f"{1000 * result.planning_time:.1f} ms"
                + (", cancelled: best so far, not executed" if result.cancelled else "")
                + (", executing" if execute else "")
                + (self._trials_spread(trials_before) if result.fitness_source == "sim" else "")
            )
            return result.cancelled
        except PlanningError as error:
            message = error.message
            if error.code == ResultCode.SIMULATOR_UNAVAILABLE:
                # Often not the arm's fault: name whoever else is in this domain.
                message = "; ".join([message, *self._graph_conflicts()])
            conv.fill_error(response, error.code, message, time.perf_counter() - began)
            self.get_logger().warning(f"request refused ({error.code.name}): {message}")
        except Exception as error:
            conv.fill_error(
                response,
                ResultCode.INTERNAL_ERROR,
                f"{type(error).__name__}: {error}",
                time.perf_counter() - began,
            )
            self.get_logger().error(f"internal error while planning: {error!r}")
        return False

    # -- identify_payload -----------------------------------------------------------------------
    def _last_known_positions(self) -> list[float] | None:
        with self._state_lock:
            return None if self._latest_positions is None else list(self._latest_positions)

    def _arm_evaluator(
        self, trajectories: Sequence[Any], should_stop: Callable[[], bool] | None = None
    ) -> list[Any]:
        """The sim evaluator, one batch at a time with identify_payload on the arms."""
        with self._arm_lock:
            return self.sim_evaluator(trajectories, should_stop=should_stop)

    def _on_identify(self, request: Any, response: Any) -> Any:
        config = self._config
        try:
            options = conv.identify_options_from_msg(request, config)
            # A sim plan's batch in flight finishes first (a batch is seconds at most).
            if not self._arm_lock.acquire(timeout=config.sim_timeout):
                raise SimulatorUnavailable(
                    f"the arm stayed busy with a sim plan's trials for {config.sim_timeout} s"
                )
            try:
                outcome = self._identifier.run(options, config, timeout=config.sim_timeout)
            finally:
                self._arm_lock.release()
            fit = outcome.identification.fit
            applied, note = False, ""
            if options.apply:
                results = self.set_parameters(
                    [
                        Parameter("payload_frequency_hz", value=float(fit.frequency_hz)),
                        Parameter("payload_damping_ratio", value=float(fit.damping_ratio)),
                    ]
                )
                refused = [r.reason for r in results if not r.successful]
                applied = not refused
                note = "applied" if applied else "not applied: " + "; ".join(refused)
            conv.fill_identify_response(response, outcome.identification, applied, note)
            self.get_logger().info(
                f"identified the payload on {response.source_topic}: {fit.frequency_hz:.4g} Hz, "
                f"zeta {fit.damping_ratio:.3g} (R^2 {fit.r_squared:.4f}, SNR {fit.snr:.3g})"
                f"{', applied' if applied else ''}"
            )
        except PlanningError as error:
            conv.fill_identify_error(response, error.code, error.message)
            self.get_logger().warning(f"identification failed ({error.code.name}): {error.message}")
        except Exception as error:
            conv.fill_identify_error(
                response, ResultCode.INTERNAL_ERROR, f"{type(error).__name__}: {error}"
            )
            self.get_logger().error(f"internal error while identifying: {error!r}")
        return response


def main(args: list[str] | None = None) -> int:
    rclpy.init(args=args)
    node: PlannerNode | None = None
    try:
        node = PlannerNode()
        # Service requests and goals (reentrant); the arms and the joint states have threads
        # of their own. A thread per allowed goal, so admitted goals never queue.
        executor = MultiThreadedExecutor(num_threads=node.max_goals + SPARE_THREADS)
        executor.add_node(node)
        executor.spin()
    except (cfg.ConfigError, ParameterException) as error:
        # A YAML or -p value out of its declared range, of the wrong type or inconsistent.
        print(f"planner: invalid parameters: {error}", file=sys.stderr)
        return 2
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if node is not None:
            node.sim_evaluator.close()
            node._state_subscription.close()
            node.destroy_node()
        if rclpy.ok():
            rclpy.shutdown()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
