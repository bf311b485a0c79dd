"""Every conversion between ROS messages and the core's types, in one place.

Both nodes import from here; nothing else in the package builds or reads messages field by
field. Conventions followed: joint_trajectory_controller's (header stamp 0 = start now,
strictly increasing time_from_start, positions, velocities and accelerations filled, final
velocity 0) and REP 145 for sensor_msgs/Imu.
"""

from __future__ import annotations

import array
from collections.abc import Sequence
from typing import Any

import numpy as np
from arm_traj_interfaces.action import OptimizeTrajectory
from arm_traj_interfaces.msg import TrialRecord
from arm_traj_interfaces.srv import RunTrial
from builtin_interfaces.msg import Duration, Time
from sensor_msgs.msg import Imu, JointState
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from .identification import SOURCE_TOPICS, Identification, IdentifyOptions, resolve_options
from .measurement import Recording
from .planner import PlanRequest, PlanResult, Progress, ResultCode
from .trajectory import Samples

NANOSECONDS = 1_000_000_000


def duration_msg(seconds: float) -> Duration:
    """builtin_interfaces/Duration of ``seconds`` (>= 0), rounded to the nanosecond."""
    total = round(seconds * NANOSECONDS)
    return Duration(sec=total // NANOSECONDS, nanosec=total % NANOSECONDS)


def duration_seconds(duration: Duration) -> float:
    return duration.sec + duration.nanosec / NANOSECONDS


def time_seconds(stamp: Time) -> float:
    return stamp.sec + stamp.nanosec / NANOSECONDS


def time_msg(seconds: float) -> Time:
    total = round(seconds * NANOSECONDS)
    return Time(sec=total // NANOSECONDS, nanosec=total % NANOSECONDS)


def time_msg_ns(nanoseconds: int) -> Time:
    """A stamp of an integer count of ns (no float rounding on the way)."""
    return Time(sec=nanoseconds // NANOSECONDS, nanosec=nanoseconds % NANOSECONDS)


def stamp_ns(stamp: Time) -> int:
    """A stamp as an integer count of ns."""
    return int(stamp.sec) * NANOSECONDS + int(stamp.nanosec)


def _doubles(values: Any) -> array.array:
    # array.array is what the generated setters take without checking element by element.
    return array.array("d", np.ascontiguousarray(values, dtype=np.float64).tobytes())


def _int64s(values: Any) -> array.array:
    return array.array("q", np.ascontiguousarray(values, dtype=np.int64).tobytes())


def trial_record_msg(
    samples: Any,
    stamps_ns: tuple[Any, Any, Any],
    start_ns: int,
    physics_rate_hz: float,
    joint_names: Sequence[str],
) -> TrialRecord:
    """A TrialRecord of a trial's samples (a sim_bridge.gantry_sim.TrialSamples) whose
    joint, IMU and payload samples carry the stamps ``stamps_ns`` (int ns arrays)."""
    record = TrialRecord()
    record.start = time_msg_ns(start_ns)
    record.physics_rate_hz = float(physics_rate_hz)
    record.joint_names = list(joint_names)
    record.joint_stamps = _int64s(stamps_ns[0])
    record.joint_positions = _doubles(samples.joint_positions)
    record.joint_velocities = _doubles(samples.joint_velocities)
    record.joint_efforts = _doubles(samples.joint_efforts)
    record.imu_stamps = _int64s(stamps_ns[1])
    record.imu_orientation = _doubles(samples.imu_orientation_xyzw)
    record.imu_angular_velocity = _doubles(samples.imu_angular_velocity)
    record.imu_linear_acceleration = _doubles(samples.imu_linear_acceleration)
    record.payload_stamps = _int64s(stamps_ns[2])
    record.payload_displacement = _doubles(samples.payload_displacement)
    return record


def _point_times(times: Any) -> tuple[Any, Any]:
    """(kept indices, time_from_start s) of sample times as trajectory_to_msg sends them:
    rounded to the ns, points closer than a ns to the previous dropped (the exact end point
    kept), and read back as a Duration is (sec + nanosec / 1e9), so a trial gets the same
    point times whether the points travel as a message or as arrays."""
    nanoseconds = np.round(np.asarray(times, dtype=np.float64) * NANOSECONDS).astype(np.int64)
    keep = np.ones(nanoseconds.size, dtype=bool)
    keep[1:] = np.diff(np.maximum.accumulate(nanoseconds)) > 0
    if nanoseconds.size > 1 and not keep[-1]:
        previous = int(np.flatnonzero(keep[:-1])[-1])
        keep[previous], keep[-1] = False, True  # the exact end point, not its near twin
    kept = nanoseconds[keep]
    return np.flatnonzero(keep), kept // NANOSECONDS + (kept % NANOSECONDS) / NANOSECONDS


def trial_request(
    joint_names: Sequence[str],
    samples: Samples,
    start: Sequence[float],
    settle_time: float,
    stream: bool = False,
) -> RunTrial.Request:
    """A RunTrial request for the sampled trajectory (the arrays that a JointTrajectory of
    the same samples would carry, see trajectory_to_msg)."""
    kept, times = _point_times(samples.time)
    request = RunTrial.Request()
    request.positions = [float(v) for v in start]
    request.joint_names = list(joint_names)
    request.times = _doubles(times)
    request.point_positions = _doubles(np.asarray(samples.positions)[kept])
    request.point_velocities = _doubles(np.asarray(samples.velocities)[kept])
    request.point_accelerations = _doubles(np.asarray(samples.accelerations)[kept])
    request.settle_time = float(settle_time)
    request.stream = bool(stream)
    return request


def trial_points(request: Any) -> tuple[list[str], Any, Any, Any, Any]:
    """(joint_names, times (n,), positions (n, j), velocities and accelerations (n, j) or
    () when not given) of a RunTrial request. Raises ValueError naming a field whose size
    does not fit n x j."""
    names = list(request.joint_names)
    times = np.frombuffer(request.times, dtype=np.float64) if len(request.times) else np.zeros(0)
    shape = (times.size, len(names))

    def table(values: Any, label: str, required: bool) -> Any:
        if not len(values) and not required:
            return ()
        data = np.frombuffer(values, dtype=np.float64) if len(values) else np.zeros(0)
        if data.size != shape[0] * shape[1]:
            raise ValueError(
                f"{label} has {data.size} values, not {shape[0]} points x {shape[1]} joints"
            )
        return data.reshape(shape)

    return (
        names,
        times,
        table(request.point_positions, "point_positions", required=True),
        table(request.point_velocities, "point_velocities", required=False),
        table(request.point_accelerations, "point_accelerations", required=False),
    )


def seconds_since(stamps_ns: Any, start_ns: int) -> Any:
    """Stamps (ns) as s since ``start_ns``: one formula for the streams and the records, so a
    sample has the same time whichever way it travelled."""
    return (np.asarray(stamps_ns, dtype=np.int64) - start_ns) * 1e-9


def recording_from_trial_record(record: TrialRecord, joint_names: Sequence[str]) -> Recording:
    """The Recording of a TrialRecord, times from its start, joints in ``joint_names`` order.

    Raises ValueError if the record lacks a joint or its arrays do not fit together."""
    names = list(record.joint_names)
    missing = [name for name in joint_names if name not in names]
    if missing:
        raise ValueError(f"trial record has no joint(s) {missing} (it has {names})")
    order = [names.index(name) for name in joint_names]
    start_ns = stamp_ns(record.start)

    def table(values: Any, rows: int, width: int, label: str) -> Any:
        data = np.frombuffer(values, dtype=np.float64) if len(values) else np.zeros(0)
        if data.size != rows * width:
            raise ValueError(f"trial record: {label} has {data.size} values, not {rows} x {width}")
        return data.reshape(rows, width)

    joints, imu, payload = (
        len(record.joint_stamps),
        len(record.imu_stamps),
        len(record.payload_stamps),
    )
    return Recording(
        joint_times=seconds_since(record.joint_stamps, start_ns),
        joint_positions=table(record.joint_positions, joints, len(names), "joint_positions")[
            :, order
        ],
        imu_times=seconds_since(record.imu_stamps, start_ns),
        imu_linear_acceleration=table(
            record.imu_linear_acceleration, imu, 3, "imu_linear_acceleration"
        ),
        imu_angular_velocity=table(record.imu_angular_velocity, imu, 3, "imu_angular_velocity"),
        imu_orientation_xyzw=table(record.imu_orientation, imu, 4, "imu_orientation"),
        payload_times=seconds_since(record.payload_stamps, start_ns),
        payload_displacement=table(record.payload_displacement, payload, 2, "payload_displacement"),
    )


def trajectory_to_msg(joint_names: Sequence[str], samples: Samples) -> JointTrajectory:
    """A JointTrajectory of the samples, stamp 0 (= start on receipt), in JTC's convention.

    Points closer than a nanosecond to the previous one would have equal time_from_start once
    rounded; such a point is dropped (the exact end point is always kept)."""
    message = JointTrajectory()
    message.joint_names = list(joint_names)
    last_nanoseconds = -1
    points: list[JointTrajectoryPoint] = []
    count = len(samples.time)
    for index in range(count):
        nanoseconds = round(float(samples.time[index]) * NANOSECONDS)
        if nanoseconds <= last_nanoseconds:
            if index != count - 1:
                continue
            points.pop()  # keep the exact end point rather than its near twin
        point = JointTrajectoryPoint()
        point.positions = samples.positions[index].tolist()
        point.velocities = samples.velocities[index].tolist()
        point.accelerations = samples.accelerations[index].tolist()
        point.time_from_start = duration_msg(nanoseconds / NANOSECONDS)
        points.append(point)
        last_nanoseconds = nanoseconds
    message.points = points
    return message


def trajectory_from_msg(
    message: JointTrajectory,
) -> tuple[list[str], list[float], list[list[float]], list[list[float]], list[list[float]]]:
    """(joint_names, times, positions, velocities, accelerations) as plain lists."""
    return (
        list(message.joint_names),
        [duration_seconds(point.time_from_start) for point in message.points],
        [list(point.positions) for point in message.points],
        [list(point.velocities) for point in message.points],
        [list(point.accelerations) for point in message.points],
    )


def trajectory_efforts_from_msg(message: JointTrajectory) -> list[list[float]]:
    """Each point's effort values (JTC rejects them without an effort command interface)."""
    return [list(point.effort) for point in message.points]


def request_from_msg(request: Any, latest_positions: Sequence[float] | None) -> PlanRequest:
    """A core PlanRequest from a PlanTrajectory request; empty start = the arm's latest state."""
    start = list(request.start)
    start_is_joints = False
    if not start and latest_positions is not None:
        start, start_is_joints = list(latest_positions), True
    return PlanRequest(
        motion=request.motion,
        start=start,
        via=list(request.via),
        goal=list(request.goal),
        max_duration=request.max_duration,
        profile=request.profile,
        optimizer=request.optimizer,
        fitness=request.fitness,
        objective=request.objective,
        seed=int(request.seed),
        waypoints=list(request.waypoints),
        segment_motions=list(request.segment_motions),
        blend_radii=list(request.blend_radii),
        shaper=request.shaper,
        vibration_frequency=request.vibration_frequency,
        vibration_damping=request.vibration_damping,
        vibration_band=request.vibration_band,
        start_is_joints=start_is_joints,
    )


def fill_response(response: Any, result: PlanResult) -> Any:
    """Fill a PlanTrajectory response from a successful PlanResult."""
    response.error_code = int(ResultCode.SUCCESS)
    response.message = result.message or "ok"
    response.trajectory = trajectory_to_msg(result.trajectory.joint_names, result.samples)
    response.duration = float(result.duration)
    response.peak_velocity = [float(v) for v in result.peak_velocity]
    response.peak_acceleration = [float(v) for v in result.peak_acceleration]
    response.peak_jerk = [float(v) for v in result.peak_jerk]
    response.fitness = float(result.fitness)
    response.baseline_fitness = float(result.baseline_fitness)
    response.fitness_history = [float(v) for v in result.fitness_history]
    response.evaluations = int(result.evaluations)
    response.planning_time = float(result.planning_time)
    return response


def request_to_msg(request: PlanRequest, message: Any) -> Any:
    """Fill a PlanTrajectory request or an OptimizeTrajectory goal (the same fields) from a
    core PlanRequest: the inverse of :func:`request_from_msg` (empty start stays empty)."""
    for name in message.get_fields_and_field_types():
        if name == "execute":
            continue
        value = getattr(request, name)
        if isinstance(value, str | bool):
            setattr(message, name, value)
        elif isinstance(value, int) and name == "seed":
            setattr(message, name, int(value))
        elif isinstance(value, float | int):
            setattr(message, name, float(value))
        else:
            kind = message.get_fields_and_field_types()[name]
            items = list(value)
            setattr(
                message,
                name,
                [str(v) for v in items] if "string" in kind else [float(v) for v in items],
            )
    return message


def feedback_msg(progress: Progress) -> Any:
    """The OptimizeTrajectory feedback of one optimiser iteration."""
    message = OptimizeTrajectory.Feedback()
    message.iteration = int(progress.iteration)
    message.iterations = int(progress.iterations)
    message.evaluations = int(progress.evaluations)
    message.best_fitness = float(progress.best_fitness)
    message.baseline_fitness = float(progress.baseline_fitness)
    message.elapsed = float(progress.elapsed)
    message.estimated_time_left = float(progress.time_left)
    return message


def fill_error(response: Any, code: ResultCode, message: str, planning_time: float = 0.0) -> Any:
    """Fill a PlanTrajectory response for a failed request (nothing else is set)."""
    response.error_code = int(code)
    response.message = message
    response.planning_time = float(planning_time)
    return response


def joint_state_msg(
    stamp: Time,
    joint_names: Sequence[str],
    positions: Sequence[float],
    velocities: Sequence[float],
    efforts: Sequence[float] | None = None,
) -> JointState:
    message = JointState()
    message.header.stamp = stamp
    message.name = list(joint_names)
    message.position = [float(v) for v in positions]
    message.velocity = [float(v) for v in velocities]
    message.effort = [float(v) for v in efforts] if efforts is not None else []
    return message


def positions_by_name(message: JointState, joint_names: Sequence[str]) -> list[float] | None:
    """The message's positions in ``joint_names`` order, or None if a joint is missing."""
    index = {name: i for i, name in enumerate(message.name)}
    if any(name not in index for name in joint_names) or len(message.position) != len(message.name):
        return None
    return [float(message.position[index[name]]) for name in joint_names]


def imu_msg(
    stamp: Time,
    frame_id: str,
    orientation_xyzw: Sequence[float],
    angular_velocity: Sequence[float],
    linear_acceleration: Sequence[float],
    acceleration_variance: float = 0.0,
) -> Imu:
    """sensor_msgs/Imu per REP 145: linear acceleration is the specific force (includes
    gravity: +g up at rest), in ``frame_id``; covariance diagonals are the sensor's variances
    (0 = known exactly, as a simulation is)."""
    message = Imu()
    message.header.stamp = stamp
    message.header.frame_id = frame_id
    x, y, z, w = (float(v) for v in orientation_xyzw)
    message.orientation.x, message.orientation.y = x, y
    message.orientation.z, message.orientation.w = z, w
    message.angular_velocity.x, message.angular_velocity.y, message.angular_velocity.z = (
        float(v) for v in angular_velocity
    )
    message.linear_acceleration.x, message.linear_acceleration.y = (
        float(linear_acceleration[0]),
        float(linear_acceleration[1]),
    )
    message.linear_acceleration.z = float(linear_acceleration[2])
    variance = float(acceleration_variance)
    message.orientation_covariance = [variance, 0.0, 0.0, 0.0, variance, 0.0, 0.0, 0.0, variance]
    message.angular_velocity_covariance = list(message.orientation_covariance)
    message.linear_acceleration_covariance = list(message.orientation_covariance)
    return message


# -- IdentifyPayload.srv --------------------------------------------------------------------


def identify_options_from_msg(request: Any, config: Any) -> IdentifyOptions:
    """IdentifyPayload request -> identification.IdentifyOptions (0 / '' = parameters)."""
    return resolve_options(
        config,
        axis=str(request.axis),
        amplitude=float(request.amplitude),
        duration=float(request.duration),
        source=str(request.source),
        apply=bool(request.apply),
    )


def fill_identify_response(
    response: Any, identification: Identification, applied: bool, note: str
) -> Any:
    """Fill an IdentifyPayload response from an identification.Identification."""
    fit = identification.fit
    response.error_code = int(ResultCode.SUCCESS)
    response.message = note
    response.frequency_hz = float(fit.frequency_hz)
    response.damping_ratio = float(fit.damping_ratio)
    response.amplitude = max(float(value) for value in fit.amplitude)
    response.r_squared = float(fit.r_squared)
    response.residual_rms = float(fit.residual_rms)
    response.snr = float(min(fit.snr, 1e300))
    response.source_topic = SOURCE_TOPICS[identification.source]
    response.samples = int(fit.samples)
    response.decay_duration = float(identification.decay_end - identification.decay_start)
    response.applied = bool(applied)
    return response


def fill_identify_error(response: Any, code: ResultCode, message: str) -> Any:
    """Fill an IdentifyPayload response for a failed identification."""
    response.error_code = int(code)
    response.message = message
    return response
