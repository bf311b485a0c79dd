"""The one core entry point: :func:`plan` turns a :class:`PlanRequest` into a :class:`PlanResult`.

request -> limits and path -> per-axis (or path-parameter) profile family -> optimiser over the
family's parameters -> sampled trajectory. The CLI, the ROS node and the benches all call
:func:`plan`; the node only converts messages (ros_conversions.py) and supplies, for
``fitness: sim``, an evaluator that runs candidates on the simulated arm.

Errors are exceptions (:class:`PlanningError` subclasses carrying a :class:`ResultCode`); the ROS
boundary turns them into the service's error_code and message. No rclpy here.
"""

from __future__ import annotations

import inspect
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, fields, replace
from enum import IntEnum
from typing import Any

import numpy as np
from numpy.typing import NDArray

from . import config as cfg
from .blending import (
    BlendedPath,
    BlendError,
    check_blend_radii,
    resolve_blend_radii,
)
from .cartesian import (
    POSITION_CHECK_SAMPLES,
    CartesianSegment,
    check_segment_position_limits,
)
from .families import ANALYTIC_OBJECTIVES, JointMoveFamily, axis_limits_from
from .kinematics import GantryKinematics, JointLimits
from .objectives import (
    INFEASIBLE_OFFSET,
    Evaluator,
    Weights,
    combine_axis_terms,
    is_unmeasured,
    model_evaluator,
    penalized,
    trajectory_excess,
    unmeasured,
)
from .optimizers import IterationInfo, minimize, minimize_separable
from .path_family import PathMoveFamily
from .paths import ArcPath, LinePath, PathError
from .payload import PayloadMode, PayloadModel
from .profiles import InfeasibleError, ProfileError
from .shaped_family import ShapedJointFamily, ShapedPathFamily, ShaperDesign
from .trajectory import Samples, Trajectory, sample

MAX_REQUEST_DURATION = 3600.0  # s: longer than any sensible single move; refuse beyond it
POSITION_TOLERANCE = 1e-9  # m or rad: round-off at a limit is not a violation


class ResultCode(IntEnum):
    """The service's error codes (PlanTrajectory.srv)."""

    SUCCESS = 0
    INVALID_REQUEST = 1
    OUT_OF_LIMITS = 2
    INFEASIBLE = 3
    SIMULATOR_UNAVAILABLE = 4
    INTERNAL_ERROR = 5


class PlanningError(Exception):
    """A request that cannot be planned; ``code`` says why, the message says what to change."""

    code = ResultCode.INTERNAL_ERROR

    def __init__(self, message: str) -> None:
        super().__init__(message)
        self.message = message


class InvalidRequest(PlanningError):
    code = ResultCode.INVALID_REQUEST


class OutOfLimits(PlanningError):
    code = ResultCode.OUT_OF_LIMITS


class Infeasible(PlanningError):
    code = ResultCode.INFEASIBLE

    def __init__(self, message: str, shortest_duration: float) -> None:
        super().__init__(message)
        self.shortest_duration = shortest_duration


class SimulatorUnavailable(PlanningError):
    code = ResultCode.SIMULATOR_UNAVAILABLE


class Cancelled(PlanningError):
    """The caller's should_stop said stop (shutdown, timeout) and on_stop was 'raise'."""

    code = ResultCode.INTERNAL_ERROR


@dataclass(frozen=True)
class Progress:
    """What :func:`plan` reports to its callback after every optimiser iteration (the
    OptimizeTrajectory action's feedback).

    iteration: iterations done (1 after the initial population) of ``iterations``;
    evaluations: candidates measured so far; best_fitness, baseline_fitness: objective values
    (lower is better); elapsed: s since plan() began; time_left: s the remaining iterations
    will take at the mean pace of those done so far (0 after the last).
    """

    iteration: int
    iterations: int
    evaluations: int
    best_fitness: float
    baseline_fitness: float
    elapsed: float
    time_left: float


@dataclass(frozen=True)
class PlanRequest:
    """One planning request. Empty strings and 0 take the config's defaults (as in the srv).

    start, goal: [x, y, z, q] (m, m, m, rad); via: [x, y, z] for arcs; max_duration: s;
    seed: 0 = nondeterministic.
    """

    goal: Sequence[float] = ()
    start: Sequence[float] = ()
    motion: str = ""
    via: Sequence[float] = ()
    max_duration: float = 0.0
    profile: str = ""
    optimizer: str = ""
    fitness: str = ""
    objective: str = ""
    seed: int = 0
    waypoints: Sequence[float] = ()
    segment_motions: Sequence[str] = ()
    blend_radii: Sequence[float] = ()
    shaper: str = ""
    vibration_frequency: float = 0.0
    vibration_damping: float = 0.0
    vibration_band: float = 0.0
    start_is_joints: bool = False


# The request fields that take one of a list of names: those with a parameter of the same name
# whose spec lists choices (config.py is the one source of the lists; '' = the parameter's
# value). The CLI's flags and help come from it; test_contracts.py checks the srv comments and
# the README against it.
REQUEST_CHOICES: dict[str, tuple[str, ...]] = {
    request_field.name: spec.choices
    for request_field in fields(PlanRequest)
    if (spec := cfg.PARAMETER_BY_NAME.get(request_field.name)) is not None
    and spec.choices is not None
}

MAX_SEGMENTS = 64


@dataclass(frozen=True)
class SegmentSpec:
    """One Cartesian segment of a request: 'line' or 'arc' to ``end`` [x, y, z, q]."""

    kind: str
    end: NDArray[np.float64]
    via: NDArray[np.float64] | None = None


@dataclass(frozen=True)
class PlanResult:
    """A planned move. Arrays are per joint in ``trajectory.joint_names`` order."""

    trajectory: Trajectory
    samples: Samples
    duration: float
    peak_velocity: NDArray[np.float64]
    peak_acceleration: NDArray[np.float64]
    peak_jerk: NDArray[np.float64]
    fitness: float
    baseline_fitness: float
    fitness_history: tuple[float, ...]
    evaluations: int
    planning_time: float
    motion: str
    profile: str
    optimizer: str
    objective: str
    fitness_source: str
    parameters: NDArray[np.float64] = field(repr=False)
    message: str = ""
    cancelled: bool = False  # should_stop ended the optimiser early (on_stop 'best')


@dataclass(frozen=True)
class _Resolved:
    motion: str
    start: NDArray[np.float64]
    goal: NDArray[np.float64]
    via: NDArray[np.float64] | None
    max_duration: float
    profile: str
    optimizer: str
    fitness: str
    objective: str
    seed: int
    segments: tuple[SegmentSpec, ...] = ()
    start_is_joints: bool = False
    payload: PayloadMode = field(default_factory=PayloadMode)
    blend_radii: tuple[float, ...] = ()
    """motion 'path': one radius per waypoint (m), resolved (last 0); empty otherwise."""
    shaper: str = "optimized"


def _vector(name: str, values: Sequence[float], length: int) -> NDArray[np.float64]:
    try:
        array = np.asarray(values, dtype=float)
    except (TypeError, ValueError) as error:
        raise InvalidRequest(f"{name} must be a list of numbers ({error})") from None
    if array.ndim != 1 or array.size != length:
        raise InvalidRequest(f"{name} needs {length} values, got {array.size}")
    bad = np.flatnonzero(~np.isfinite(array))
    if bad.size:
        raise InvalidRequest(f"{name}[{bad[0]}] is {array[bad[0]]}: every value must be finite")
    return array


def _choice(name: str, value: str, default: str, choices: Sequence[str]) -> str:
    chosen = value or default
    if chosen not in choices:
        raise InvalidRequest(f"unknown {name} '{chosen}'; expected one of {', '.join(choices)}")
    return chosen


def _number(name: str, value: float) -> float:
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise InvalidRequest(f"{name} must be a number, got {value!r}") from None
    if not math.isfinite(number):
        raise InvalidRequest(f"{name} is {number}: it must be finite")
    return number


def _ranged(name: str, value: float, parameter: str) -> float:
    spec = cfg.PARAMETER_BY_NAME[parameter]
    assert spec.low is not None and spec.high is not None
    if not spec.low <= value <= spec.high:
        raise InvalidRequest(
            f"{name} = {value:g} is outside [{spec.low:g}, {spec.high:g}] "
            f"(the range of parameter '{parameter}')"
        )
    return value


def resolve_payload(request: PlanRequest, config: cfg.PlannerConfig) -> PayloadMode:
    """The request's slosh mode: 0 = the parameter (as every number of the srv). Because 0
    cannot also mean "none", a NEGATIVE vibration_band asks for b = 0 (the one frequency) and
    a negative vibration_damping for zeta = 0 (undamped); a negative frequency is an error."""
    frequency = _number("vibration_frequency", request.vibration_frequency)
    damping = _number("vibration_damping", request.vibration_damping)
    band = _number("vibration_band", request.vibration_band)
    if frequency < 0.0:
        raise InvalidRequest(f"vibration_frequency must be > 0 Hz (0 = parameter), got {frequency}")
    frequency = (
        config.payload_frequency_hz
        if frequency == 0.0
        else _ranged("vibration_frequency", frequency, "payload_frequency_hz")
    )
    if damping == 0.0:
        damping = config.payload_damping_ratio
    elif damping < 0.0:
        damping = 0.0
    else:
        damping = _ranged("vibration_damping", damping, "payload_damping_ratio")
    if band == 0.0:
        band = config.payload_frequency_band
    elif band < 0.0:
        band = 0.0
    else:
        band = _ranged("vibration_band", band, "payload_frequency_band")
    return PayloadMode(frequency, damping, band)


def resolve_request(request: PlanRequest, config: cfg.PlannerConfig) -> _Resolved:
    """Fill defaults and validate every field; raises InvalidRequest or OutOfLimits."""
    motion = _choice("motion", request.motion, config.motion, cfg.MOTIONS)
    profile = _choice("profile", request.profile, config.profile, cfg.PROFILES)
    optimizer = _choice("optimizer", request.optimizer, config.optimizer, cfg.OPTIMIZERS)
    fitness = _choice("fitness", request.fitness, config.fitness, cfg.FITNESSES)
    objective = _choice("objective", request.objective, config.objective, cfg.OBJECTIVES)
    shaper = _choice("shaper", request.shaper, config.shaper, cfg.SHAPERS)
    if objective == "duration" and profile == "shaped" and not request.profile:
        # The shortest move is the default's only where the shaper adds nothing: a
        # time-optimal request left to the default profile is the plain S-curve.
        profile = "scurve"
    if profile == "trapezoid" and objective == "peak_jerk":
        raise InvalidRequest("objective 'peak_jerk' needs a jerk-limited profile, not 'trapezoid'")
    if not isinstance(request.seed, int) or not 0 <= request.seed < 2**32:
        raise InvalidRequest(f"seed must be an integer in [0, 2^32), got {request.seed!r}")

    max_duration = float(request.max_duration)
    if math.isnan(max_duration) or max_duration < 0.0:
        raise InvalidRequest(f"max_duration must be >= 0 s (0 = default), got {max_duration}")
    if max_duration == 0.0:
        max_duration = config.max_duration
    if not max_duration <= MAX_REQUEST_DURATION:
        raise InvalidRequest(
            f"max_duration {max_duration} s is beyond the {MAX_REQUEST_DURATION:.0f} s "
            "a move may take"
        )

    joints = len(config.joint_names)
    if len(request.start) == 0:
        raise InvalidRequest("start is empty and no joint state of the arm is known yet")
    start = _vector("start", request.start, joints)
    if motion != "path" and (request.waypoints or request.segment_motions):
        raise InvalidRequest(f"waypoints and segment_motions are for motion 'path', not '{motion}'")
    if motion == "path":
        segments = _path_segments(request)
        if len(request.goal) != 0 and not np.allclose(
            _vector("goal", request.goal, joints), segments[-1].end, rtol=0, atol=1e-12
        ):
            raise InvalidRequest("goal must be empty or equal the last waypoint for motion 'path'")
        goal = segments[-1].end
        via = None
    else:
        if len(request.goal) == 0:
            raise InvalidRequest("goal is empty: give [x, y, z, q]")
        goal = _vector("goal", request.goal, joints)
        via = None
        if motion == "arc":
            if len(request.via) == 0:
                raise InvalidRequest("motion 'arc' needs via: [x, y, z] of a point on the arc")
            via = _vector("via", request.via, 3)
        elif len(request.via) != 0:
            raise InvalidRequest(f"via is only for motion 'arc', not '{motion}'")
        segments = (SegmentSpec(motion, goal, via),) if motion in ("line", "arc") else ()
    if segments and profile not in ("scurve", "shaped"):
        raise InvalidRequest(
            "Cartesian motions are timed by the jerk-limited 'scurve' or 'shaped' profile, "
            f"not '{profile}'"
        )
    blend_radii = _blend_radii(request, motion, len(segments))
    return _Resolved(
        motion,
        start,
        goal,
        via,
        max_duration,
        profile,
        optimizer,
        fitness,
        objective,
        request.seed,
        segments,
        request.start_is_joints,
        resolve_payload(request, config),
        blend_radii=blend_radii,
        shaper=shaper,
    )


def _blend_radii(request: PlanRequest, motion: str, waypoints: int) -> tuple[float, ...]:
    """One blend radius per waypoint of motion 'path' (blending.resolve_blend_radii)."""
    if motion != "path":
        if len(request.blend_radii) != 0:
            raise InvalidRequest(f"blend_radii is for motion 'path', not '{motion}'")
        return ()
    try:
        return resolve_blend_radii(request.blend_radii, waypoints)
    except BlendError as error:
        raise InvalidRequest(str(error)) from None


def _path_segments(request: PlanRequest) -> tuple[SegmentSpec, ...]:
    """The segments of motion 'path': segment_motions[k] to waypoints[4k:4k+4]; every arc
    takes the next three values of via."""
    kinds = list(request.segment_motions)
    if not 1 <= len(kinds) <= MAX_SEGMENTS:
        raise InvalidRequest(
            f"motion 'path' needs 1 to {MAX_SEGMENTS} segment_motions, got {len(kinds)}"
        )
    for index, kind in enumerate(kinds):
        if kind not in ("line", "arc"):
            raise InvalidRequest(f"segment_motions[{index}] is '{kind}'; expected line or arc")
    ends = _vector("waypoints", request.waypoints, 4 * len(kinds)).reshape(-1, 4)
    arcs = kinds.count("arc")
    vias = _vector("via", request.via, 3 * arcs).reshape(-1, 3) if arcs else np.empty((0, 3))
    if not arcs and len(request.via) != 0:
        raise InvalidRequest("via is given but no segment of the path is an arc")
    segments, next_via = [], 0
    for kind, end in zip(kinds, ends, strict=True):
        via = None
        if kind == "arc":
            via, next_via = vias[next_via], next_via + 1
        segments.append(SegmentSpec(kind, end, via))
    return tuple(segments)


def check_positions(name: str, positions: NDArray[np.float64], config: cfg.PlannerConfig) -> None:
    """Raise OutOfLimits naming the joint if ``positions`` is outside the position limits."""
    for axis, value in enumerate(positions):
        low, high = config.position_min[axis], config.position_max[axis]
        if not low - POSITION_TOLERANCE <= value <= high + POSITION_TOLERANCE:
            raise OutOfLimits(
                f"{name} {config.joint_names[axis]} = {value:.6g} is outside its limits "
                f"[{low:.6g}, {high:.6g}]"
            )


def _cartesian_segments(
    resolved: _Resolved, config: cfg.PlannerConfig
) -> tuple[CartesianSegment | BlendedPath, ...]:
    """The request's segments as tool-point paths, checked against the workspace: the start
    pose (from joints if the start came from /joint_states), every segment's path on a dense
    grid (not only its ends). Raises InvalidRequest (bad geometry) or OutOfLimits (where)."""
    kinematics = GantryKinematics(config.tool_offset)
    position_limits = JointLimits(config.position_min, config.position_max)
    start = resolved.start
    if resolved.start_is_joints:
        check_positions("start", start, config)
        start = kinematics.joints_to_pose(start)
    if any(radius > 0.0 for radius in resolved.blend_radii):
        # Radii are part of the request's validity: judged before the workspace.
        poses = np.array([start, *(spec.end for spec in resolved.segments)])
        try:
            check_blend_radii(
                poses, [spec.kind for spec in resolved.segments], resolved.blend_radii
            )
        except BlendError as error:
            raise InvalidRequest(str(error)) from None
    segments = []
    for index, spec in enumerate(resolved.segments):
        where = f"segment {index} ({spec.kind})" if len(resolved.segments) > 1 else spec.kind
        try:
            if spec.kind == "line":
                path: LinePath | ArcPath = LinePath(start[:3], spec.end[:3])
            else:
                assert spec.via is not None
                path = ArcPath.through(start[:3], spec.via, spec.end[:3])
            segment = CartesianSegment(path, float(start[3]), float(spec.end[3]))
        except PathError as error:
            raise InvalidRequest(f"{where}: {error}") from None
        violation = check_segment_position_limits(segment, kinematics, position_limits)
        if violation is not None:
            lam = violation.index / (POSITION_CHECK_SAMPLES - 1)
            pose = segment.pose(lam)
            axis = violation.joint_index
            raise OutOfLimits(
                f"the {where} path leaves the workspace at {100 * lam:.1f}% of its length "
                f"(tool at x={pose[0]:.4g}, y={pose[1]:.4g}, z={pose[2]:.4g} m, "
                f"q={pose[3]:.4g} rad): {config.joint_names[axis]} = {violation.value:.6g} "
                f"is outside [{config.position_min[axis]:.6g}, {config.position_max[axis]:.6g}]"
            )
        segments.append(segment)
        start = spec.end
    if any(radius > 0.0 for radius in resolved.blend_radii):
        return _blended_segments(tuple(segments), resolved, config)
    return tuple(segments)


def _blended_segments(
    segments: tuple[CartesianSegment, ...], resolved: _Resolved, config: cfg.PlannerConfig
) -> tuple[CartesianSegment | BlendedPath, ...]:
    """Runs of line segments joined at waypoints with a blend radius > 0 become one
    BlendedPath each (the others stay as they are: the arm stops at radius-0 waypoints).
    The radii were checked (blending.check_blend_radii) by the caller. Raises
    InvalidRequest for a blend reversing on itself and OutOfLimits if a blend leaves the
    workspace."""
    poses = np.array([segments[0].start_pose] + [segment.end_pose for segment in segments])
    radii = resolved.blend_radii
    kinematics = GantryKinematics(config.tool_offset)
    position_limits = JointLimits(config.position_min, config.position_max)
    limits = axis_limits_from(config.max_velocity, config.max_acceleration, config.max_jerk)
    result: list[CartesianSegment | BlendedPath] = []
    first = 0
    for last in range(len(segments)):
        if radii[last] > 0.0:
            continue  # the run goes on through waypoint `last`
        if last == first:
            result.append(segments[first])
        else:
            try:
                chain = BlendedPath(
                    poses[first : last + 2],
                    radii[first:last],
                    limits,
                    config.tool_offset,
                    config.max_lateral_acceleration,
                )
            except BlendError as error:
                raise InvalidRequest(str(error)) from None
            violation = position_limits.check_path(chain.joint_positions(kinematics))
            if violation is not None:
                axis = violation.joint_index
                raise OutOfLimits(
                    f"the blended path through waypoints {first} to {last} leaves the "
                    f"workspace: {config.joint_names[axis]} = {violation.value:.6g} is outside "
                    f"[{config.position_min[axis]:.6g}, {config.position_max[axis]:.6g}]"
                )
            result.append(chain)
        first = last + 1
    return tuple(result)


class LimitBreach(PlanningError):
    """The planner produced a trajectory that breaks a limit: a bug, never sent to the arm."""

    code = ResultCode.INTERNAL_ERROR


Family = JointMoveFamily | PathMoveFamily | ShapedJointFamily | ShapedPathFamily


def needs_payload_model(objective: str, config: cfg.PlannerConfig) -> bool:
    """Whether ``objective`` (with fitness model) needs the payload mode's residual."""
    return objective == "residual_vibration" or (
        objective == "weighted" and config.weight_vibration > 0.0
    )


def _refuse_limit_breaking(trajectory: Any, family: Family) -> None:
    """The last line of defence: whatever path led here (baseline, closed form, optimiser,
    fallback), a trajectory whose planned peaks or duration break a limit is not returned."""
    limits = family.limits
    excess = trajectory_excess(trajectory, limits)
    if excess > 0.0 or trajectory.duration > limits.max_duration:
        raise LimitBreach(
            "internal error: the planned trajectory breaks a limit (total relative excess "
            f"{excess:.3g}, duration {trajectory.duration!r} s for {limits.max_duration!r} s); "
            "it was not sent. Please report this request."
        )


def _build_family(
    resolved: _Resolved,
    config: cfg.PlannerConfig,
    axis_limits: tuple[Any, ...],
    variable_duration: bool,
) -> Family:
    """The decision space of the resolved request; raises InfeasibleError (too short)."""
    family: Family
    design = ShaperDesign(resolved.shaper, resolved.payload)
    if resolved.motion == "joint":
        check_positions("start", resolved.start, config)
        check_positions("goal", resolved.goal, config)
    if resolved.motion == "joint" and resolved.profile == "shaped":
        family = ShapedJointFamily(
            joint_names=tuple(config.joint_names),
            start=resolved.start,
            goal=resolved.goal,
            axis_limits=axis_limits,
            max_duration=resolved.max_duration,
            design=design,
            variable_duration=variable_duration,
        )
    elif resolved.motion == "joint":
        family = JointMoveFamily(
            joint_names=tuple(config.joint_names),
            start=resolved.start,
            goal=resolved.goal,
            axis_limits=axis_limits,
            profile=resolved.profile,
            max_duration=resolved.max_duration,
            variable_duration=variable_duration,
        )
    elif resolved.profile == "shaped":
        # Blended runs are timed by their design (_plan_resolved plans them as 'scurve').
        plain = tuple(
            segment
            for segment in _cartesian_segments(resolved, config)
            if isinstance(segment, CartesianSegment)
        )
        family = ShapedPathFamily(
            joint_names=tuple(config.joint_names),
            segments=plain,
            kinematics=GantryKinematics(config.tool_offset),
            axis_limits=axis_limits,
            max_duration=resolved.max_duration,
            design=design,
            variable_duration=variable_duration,
        )
    else:
        family = PathMoveFamily(
            joint_names=tuple(config.joint_names),
            segments=_cartesian_segments(resolved, config),
            kinematics=GantryKinematics(config.tool_offset),
            axis_limits=axis_limits,
            max_duration=resolved.max_duration,
            variable_duration=variable_duration,
            max_lateral_acceleration=config.max_lateral_acceleration,
        )
    return family


def plan(
    request: PlanRequest,
    config: cfg.PlannerConfig | None = None,
    *,
    evaluator: Evaluator | None = None,
    should_stop: Callable[[], bool] | None = None,
    callback: Callable[[Progress], None] | None = None,
    on_stop: str = "raise",
) -> PlanResult:
    """Plan one move. See the module docstring; raises PlanningError subclasses.

    evaluator: measures candidates for ``fitness: sim`` (required then; ignored for model).
    should_stop: polled after every optimiser iteration and, with an evaluator, before each
    candidate it runs (an evaluator taking a ``should_stop`` keyword polls it itself, inside
    its batch; the candidates it skips count as unmeasured and never win).
    callback: called with a :class:`Progress` after every optimiser iteration.
    on_stop: what a True from should_stop does: 'raise' (Cancelled, nothing returned) or
    'best' (the best plan so far, limit-checked like any other, with ``cancelled`` set).
    """
    if on_stop not in ("raise", "best"):
        raise ValueError(f"on_stop must be 'raise' or 'best', got {on_stop!r}")
    config = config or cfg.PlannerConfig()
    resolved = resolve_request(request, config)
    if resolved.fitness == "sim" and evaluator is None:
        raise SimulatorUnavailable("fitness 'sim' needs a simulated arm; none is connected")
    if (
        config.blend_policy == "objective"
        and resolved.fitness == "model"
        and any(radius > 0.0 for radius in resolved.blend_radii)
    ):
        return _blended_or_stopped(request, resolved, config, should_stop, callback, on_stop)
    return _plan_resolved(request, resolved, config, evaluator, should_stop, callback, on_stop)


def _shaped_path_shortest(
    resolved: _Resolved, config: cfg.PlannerConfig, axis_limits: tuple[Any, ...]
) -> float:
    """The shortest duration (s) at which a shaped path's baseline keeps every limit:
    max_duration if it does there, else grown by 10 % steps until it does, then bisected
    (to 1e-4 relative)."""

    def fits(duration: float) -> bool:
        try:
            family = _build_family(
                replace(resolved, max_duration=duration), config, axis_limits, False
            )
        except InfeasibleError:
            return False
        return trajectory_excess(family.decode(family.default_x()), family.limits) <= 0.0

    if fits(resolved.max_duration):
        return resolved.max_duration
    low, high = resolved.max_duration, resolved.max_duration * 1.1
    while not fits(high):
        if high > MAX_REQUEST_DURATION:
            return high
        low, high = high, high * 1.1
    while high - low > 1e-4 * high:
        middle = 0.5 * (low + high)
        if fits(middle):
            high = middle
        else:
            low = middle
    return high


def _blended_or_stopped(
    request: PlanRequest,
    resolved: _Resolved,
    config: cfg.PlannerConfig,
    should_stop: Callable[[], bool] | None,
    callback: Callable[[Progress], None] | None,
    on_stop: str,
) -> PlanResult:
    """A blend radius is an allowance (the sphere the tool may leave the polyline in, as
    Pilz's blend sphere; Pilz itself always blends), not an order: the tool may also stay
    on the polyline, stopping at the waypoints. Both are planned and the lower fitness of
    the request's objective wins, so a blend is taken where it helps the objective and
    stop-and-go where it does not. For the liquid, stop-and-go with shaping wins on our
    measurements (blends are not shaped; by our estimate cancelling the slosh in a corner
    needs a corner about v L long, L the shaper's length), and it can be shorter at small
    radii. Also, when the blended path cannot fit
    in max_duration but stop-and-go can, stop-and-go is planned; INFEASIBLE carries the
    shorter of the two shortest durations. Only for ``fitness: model``: with ``sim``,
    planning twice would double the trials on the arm."""
    began = time.perf_counter()
    stopped_request = replace(resolved, blend_radii=(0.0,) * len(resolved.blend_radii))
    try:
        blended = _plan_resolved(request, resolved, config, None, should_stop, callback, on_stop)
    except Infeasible as blended_error:
        try:
            stopped = _plan_resolved(
                request, stopped_request, config, None, should_stop, None, on_stop
            )
        except Infeasible as stopped_error:
            shortest = min(blended_error.shortest_duration, stopped_error.shortest_duration)
            raise Infeasible(
                f"{blended_error} (stopping at every waypoint instead: shortest "
                f"{stopped_error.shortest_duration:.6g} s)",
                shortest,
            ) from None
        note = (
            f"stopped at every waypoint: the blended path does not fit ({blended_error}); "
            "stop-and-go does"
        )
        return _with_note(stopped, note, began)
    if blended.cancelled:
        return blended
    try:
        stopped = _plan_resolved(request, stopped_request, config, None, should_stop, None, on_stop)
    except Infeasible:
        return replace(blended, planning_time=time.perf_counter() - began)
    if stopped.cancelled or not stopped.fitness < blended.fitness:
        return replace(blended, planning_time=time.perf_counter() - began)
    note = (
        f"stopped at every waypoint: fitness {stopped.fitness:.6g} ({stopped.objective}) "
        f"against {blended.fitness:.6g} blended"
    )
    return _with_note(stopped, note, began)


def _with_note(result: PlanResult, note: str, began: float) -> PlanResult:
    """``result`` with ``note`` before its message and the planning time since ``began``
    (perf_counter, s): a plan that stands in for the one requested says why."""
    return replace(
        result,
        message="; ".join(text for text in (note, result.message) if text),
        planning_time=time.perf_counter() - began,
    )


def _plan_resolved(
    request: PlanRequest,
    resolved: _Resolved,
    config: cfg.PlannerConfig,
    evaluator: Evaluator | None,
    should_stop: Callable[[], bool] | None,
    callback: Callable[[Progress], None] | None,
    on_stop: str,
) -> PlanResult:
    """plan() after the request is resolved: one family, one optimisation."""
    began = time.perf_counter()
    shaping_note = ""
    if resolved.profile == "shaped" and any(radius > 0.0 for radius in resolved.blend_radii):
        # Shaping lam(t) does not cancel the slosh on a curved path (the tool's acceleration
        # is not linear in lam's), and on the portal move a shaped blend left more residual
        # than the blend design tuned for the objective (0.61 against 0.23 mm at 4.5 s):
        # a blended path is timed by its own design, for the request's objective.
        resolved = replace(resolved, profile="scurve")
        shaping_note = (
            "the blended path is timed by its blend design (profile 'shaped' does not apply "
            "to blends: shaping lambda on a curve does not cancel the slosh)"
        )
    variable_duration = resolved.objective == "duration" or (
        resolved.objective == "weighted" and config.weight_duration > 0.0
    )
    axis_limits = axis_limits_from(config.max_velocity, config.max_acceleration, config.max_jerk)
    fallback_note = ""
    try:
        family = _build_family(resolved, config, axis_limits, variable_duration)
    except InfeasibleError as error:
        if not (resolved.profile == "shaped" and not request.profile):
            shortest = error.shortest_duration
            if resolved.profile == "shaped" and resolved.motion != "joint":
                # Its estimate (the plain path's + L per segment) may be short: check it.
                shortest = _shaped_path_shortest(
                    replace(resolved, max_duration=shortest), config, axis_limits
                )
            checked = (
                ""
                if shortest == error.shortest_duration
                else (f" (checked: the shaped baseline keeps the limits from {shortest:.6g} s)")
            )
            raise Infeasible(f"{error}{checked}", shortest) from None
        # The shipped default 'shaped' where it fits: a move whose budget cannot hold the
        # shaper as well is planned as the plain S-curve (as before the liquid default),
        # and the result says so; naming profile 'shaped' keeps the INFEASIBLE answer.
        resolved = replace(resolved, profile="scurve")
        try:
            family = _build_family(resolved, config, axis_limits, variable_duration)
        except InfeasibleError as plain_error:
            raise Infeasible(str(plain_error), plain_error.shortest_duration) from None
        fallback_note = (
            f"planned as profile 'scurve': {error} (the default profile 'shaped' did not fit)"
        )

    weights = Weights(
        config.weight_acceleration,
        config.weight_jerk,
        config.weight_duration,
        config.weight_vibration,
        config.payload_residual_tolerance,
    )
    if resolved.fitness == "model":
        evaluator = (
            model_evaluator(PayloadModel(resolved.payload, config.tool_offset))
            if needs_payload_model(resolved.objective, config)
            else None
        )
    fitness_of = family.fitness_function(resolved.objective, weights, evaluator)

    baseline_x = family.default_x()
    baseline_fitness = float(fitness_of(baseline_x)[0])
    history: tuple[float, ...] = ()
    evaluations = 0
    message = ""
    cancelled = False
    if resolved.optimizer == "none":
        best_x, best_fitness = baseline_x, baseline_fitness
    elif resolved.optimizer == "analytic":
        analytic = family.analytic_x(resolved.objective)
        if analytic is None:
            if resolved.profile == "shaped":
                raise InvalidRequest(
                    f"optimizer 'analytic' has no closed form for objective "
                    f"'{resolved.objective}' with profile 'shaped' on this move"
                )
            if resolved.motion != "joint":
                raise InvalidRequest(
                    "optimizer 'analytic' has no closed form for Cartesian paths (their joint "
                    "peaks depend on the path's curvature and the tool offset); use rtppso, "
                    "pso, ga or none"
                )
            kinds = ", ".join(ANALYTIC_OBJECTIVES[resolved.profile])
            raise InvalidRequest(
                f"optimizer 'analytic' has no closed form for objective '{resolved.objective}' "
                f"with profile '{resolved.profile}' on this move (closed forms: {kinds})"
            )
        best_x = analytic
        best_fitness = float(fitness_of(best_x)[0])
    else:
        # The baseline above is measured whole; the optimiser's candidates may be cut short.
        optimizer_fitness = fitness_of
        stopper = _StopCheck(should_stop)
        if resolved.fitness == "sim" and evaluator is not None and should_stop is not None:
            optimizer_fitness = family.fitness_function(
                resolved.objective, weights, stopper.wrap(evaluator)
            )
        run = _optimize(
            resolved,
            config,
            family,
            optimizer_fitness,
            baseline_x,
            baseline_fitness,
            stopper,
            _progress_reporter(callback, began, baseline_fitness, config.optimizer_iterations),
        )
        best_x, best_fitness, history, evaluations, message, cancelled = run
        if cancelled and on_stop == "raise":
            raise Cancelled("planning was cancelled before the optimiser finished")

    trajectory = family.decode(best_x)
    if isinstance(family, ShapedPathFamily) and trajectory_excess(trajectory, family.limits) > 0:
        # The shaped path family's shortest duration (the plain path's plus L per segment)
        # is an estimate: with Q turning, the tool offset's coupling can lift a shaped
        # segment's joint peaks above the plain one's, and no candidate kept the limits.
        if not request.profile:
            plain = _plan_resolved(
                request,
                replace(resolved, profile="scurve"),
                config,
                evaluator,
                should_stop,
                callback,
                on_stop,
            )
            note = (
                "planned as profile 'scurve': no shaped plan of this path kept the limits "
                f"in {resolved.max_duration:.6g} s (the default profile 'shaped' did not fit)"
            )
            return _with_note(plain, note, began)
        shortest = _shaped_path_shortest(resolved, config, axis_limits)
        raise Infeasible(
            f"max_duration {resolved.max_duration:.6g} s is too short for this shaped path: no "
            "shaped plan kept the limits; the shortest duration whose shaped baseline keeps "
            f"them is {shortest:.6g} s",
            shortest,
        )
    _refuse_limit_breaking(trajectory, family)
    samples = sample(trajectory, config.sample_rate_hz)
    return PlanResult(
        trajectory=trajectory,
        samples=samples,
        duration=float(trajectory.duration),
        peak_velocity=np.asarray(trajectory.peak_velocity, dtype=float),
        peak_acceleration=np.asarray(trajectory.peak_acceleration, dtype=float),
        peak_jerk=np.asarray(trajectory.peak_jerk, dtype=float),
        fitness=best_fitness,
        baseline_fitness=baseline_fitness,
        fitness_history=history,
        evaluations=evaluations,
        planning_time=time.perf_counter() - began,
        motion=resolved.motion,
        profile=resolved.profile,
        optimizer=resolved.optimizer,
        objective=resolved.objective,
        fitness_source=resolved.fitness,
        parameters=best_x,
        message="; ".join(text for text in (shaping_note, fallback_note, message) if text),
        cancelled=cancelled,
    )


class _StopCheck:
    """should_stop, polled per iteration and per candidate; counts the candidates skipped."""

    def __init__(self, should_stop: Callable[[], bool] | None) -> None:
        self.should_stop = should_stop
        self.skipped = 0

    def __call__(self) -> bool:
        return bool(self.should_stop is not None and self.should_stop())

    def wrap(self, evaluator: Evaluator) -> Evaluator:
        """The evaluator, stopping at its next candidate once should_stop says so."""
        try:
            polls_itself = "should_stop" in inspect.signature(evaluator).parameters
        except (TypeError, ValueError):
            polls_itself = False

        def run(trajectories: Sequence[Any]) -> Sequence[Any]:
            if polls_itself:
                measurements = list(evaluator(trajectories, should_stop=self))  # type: ignore[call-arg]
            else:
                measurements = []
                for trajectory in trajectories:
                    stop = self()
                    measurements.extend(
                        [unmeasured(len(trajectory.peak_acceleration))]
                        if stop
                        else evaluator([trajectory])
                    )
            self.skipped += sum(1 for measurement in measurements if is_unmeasured(measurement))
            return measurements

        return run


def _progress_reporter(
    callback: Callable[[Progress], None] | None,
    began: float,
    baseline_fitness: float,
    iterations: int,
) -> Callable[[IterationInfo, int], None]:
    """IterationInfo (+ evaluations measured) -> Progress for the caller's callback."""
    optimizer_began = time.perf_counter()

    def report(info: IterationInfo, evaluations: int) -> None:
        if callback is None:
            return
        now = time.perf_counter()
        per_iteration = (now - optimizer_began) / max(info.iteration, 1)
        callback(
            Progress(
                iteration=info.iteration,
                iterations=iterations,
                evaluations=evaluations,
                best_fitness=float(info.best_fun),
                baseline_fitness=baseline_fitness,
                elapsed=now - began,
                time_left=per_iteration * max(iterations - info.iteration, 0),
            )
        )

    return report


def _optimize(
    resolved: _Resolved,
    config: cfg.PlannerConfig,
    family: Family,
    fitness_of: Callable[[NDArray[np.float64]], NDArray[np.float64]],
    baseline_x: NDArray[np.float64],
    baseline_fitness: float,
    should_stop: _StopCheck,
    report: Callable[[IterationInfo, int], None],
) -> tuple[NDArray[np.float64], float, tuple[float, ...], int, str, bool]:
    rng = np.random.default_rng(resolved.seed if resolved.seed else None)
    seeds = []
    if config.optimizer_seed_closed_form:
        # Paths have no closed form; their deterministic pattern-search optimum seeds instead.
        start_point = (
            family.analytic_x(resolved.objective)
            if isinstance(family, JointMoveFamily)
            else family.seed_x(resolved.objective)
        )
        if start_point is not None:
            seeds.append(start_point)
    if config.optimizer_seed_baseline:
        seeds.append(baseline_x)
    options: dict[str, Any] = {}
    if resolved.optimizer.startswith("rtppso"):
        options = {
            "w_min": config.rtppso_w_min,
            "w_max": config.rtppso_w_max,
            "alpha": config.rtppso_alpha,
            "beta": config.rtppso_beta,
        }
        if resolved.optimizer == "rtppso":
            # Penalised candidates stay out of f_min / f_avg (Eq. 16, 18), or they switch the
            # adaptive weights off whenever a swarm mixes feasible and infeasible ones. The
            # literal reading keeps Eq. 16 as printed: every finite value of the swarm.
            options["penalized_from"] = INFEASIBLE_OFFSET
    cancelled = False

    def on_iteration(info: IterationInfo) -> bool:
        nonlocal cancelled
        report(info, info.nfev + extra_evaluations - should_stop.skipped)
        cancelled = should_stop()
        return cancelled

    budget = (config.optimizer_particles, config.optimizer_iterations)
    bounds = family.bounds
    extra_evaluations = 0
    if resolved.fitness == "sim" and config.sim_search_radius < 1.0 and seeds:
        bounds, seeds, extra_evaluations = _around_best_seed(
            fitness_of, bounds, seeds, baseline_x, baseline_fitness, config.sim_search_radius
        )
    x0 = np.array(seeds) if seeds else None
    if (
        config.optimizer_separable
        and resolved.fitness == "model"
        and isinstance(family, JointMoveFamily)
        and family.separable(resolved.objective)
    ):
        result = minimize_separable(
            family.axis_fitness_function(resolved.objective),
            combine_axis_terms,
            family.bounds,
            family.axis_blocks,
            method=resolved.optimizer,
            rng=rng,
            budget=budget,
            callback=on_iteration,
            x0=x0,
            options=options,
        )
    else:
        result = minimize(
            fitness_of,
            bounds,
            method=resolved.optimizer,
            rng=rng,
            budget=budget,
            callback=on_iteration,
            x0=x0,
            options=options,
        )
    best_x, best_fitness = np.asarray(result.x, dtype=float), float(result.fun)
    evaluations = result.nfev + extra_evaluations - should_stop.skipped
    message = (
        f"cancelled after {result.nit} of {budget[1]} iterations ({evaluations} evaluations): "
        "the best plan so far"
        if cancelled
        else ""
    )
    if not best_fitness < penalized(0.0):
        # Reachable without the baseline seed, or cancelled before any candidate was
        # measured: never emit a limit-breaking (or unmeasured) trajectory.
        best_x, best_fitness = baseline_x, baseline_fitness
        message = (
            f"{message}; cancelled before any candidate was measured: returned the baseline"
            if cancelled
            else "the optimiser found no candidate within the limits; returned the baseline"
        )
    history = tuple(float(v) for v in result.history)
    return best_x, best_fitness, history, evaluations, message, cancelled


def _around_best_seed(
    fitness_of: Callable[[NDArray[np.float64]], NDArray[np.float64]],
    bounds: NDArray[np.float64],
    seeds: list[NDArray[np.float64]],
    baseline_x: NDArray[np.float64],
    baseline_fitness: float,
    radius: float,
) -> tuple[NDArray[np.float64], list[NDArray[np.float64]], int]:
    """``fitness: sim``'s search box: ``radius`` x each variable's range either side of the
    best seed (the baseline's fitness is known; the others are measured here), clipped to
    ``bounds``; that seed is the swarm's only seed. Returns (box, [seed], trials run).

    Why: on the default move, 60 random candidates of the whole box measured at best 13x the
    baseline's residual, while RTPPSO 7x9 in a +-5 % box around it improved on it for each of
    4 seeds tried (README; test_sim_residual.py)."""
    others = [seed for seed in seeds if not np.array_equal(seed, baseline_x)]
    values = [float(v) for v in fitness_of(np.array(others))] if others else []
    candidates = [*zip(values, others, strict=True)]
    if any(np.array_equal(seed, baseline_x) for seed in seeds):
        candidates.append((baseline_fitness, baseline_x))
    _, centre = min(candidates, key=lambda pair: pair[0])
    half_width = radius * (bounds[:, 1] - bounds[:, 0])
    box = np.column_stack(
        [
            np.maximum(bounds[:, 0], centre - half_width),
            np.minimum(bounds[:, 1], centre + half_width),
        ]
    )
    return box, [centre], len(others)


__all__ = [
    "REQUEST_CHOICES",
    "Cancelled",
    "Infeasible",
    "InvalidRequest",
    "OutOfLimits",
    "PlanRequest",
    "PlanResult",
    "PlanningError",
    "ProfileError",
    "Progress",
    "ResultCode",
    "SimulatorUnavailable",
    "plan",
]
