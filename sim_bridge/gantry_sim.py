"""PyBullet-backed physics core of the simulated 4-axis gantry arm (no ROS dependency).

The arm is a serial X-Y-Z-Q chain: three prismatic carriages and a revolute tool axis Q about the
vertical. World frame: +x along the gantry's X rail, +y along the bridge, +z up; gravity points
along -z. **Joint Z is positive up**: ``joint_z = 0`` is the lowest tool height (closest to the
deck), ``joint_z = 0.3`` m the highest, so the Z servo holds the Z/Q/tool weight with a positive
force.

Every ``GantrySim`` owns its own PyBullet DIRECT physics client, so several can coexist in one
process (every PyBullet call passes ``physicsClientId``). Each ``step()``:

1. computes servo efforts with a computed-torque law (PD + feed-forward) on a deliberately wrong
   model of the arm: all masses and inertias scaled by ``1 + model_error``, payload unmodelled;
2. applies the sloshing payload's reaction force on the tool link (world frame);
3. advances PyBullet one fixed step;
4. reads the joint and tool-link state back, differentiates the tool velocity to get its
   kinematic acceleration, and advances the payload (a base-excited spring-damper) with it.

Units: SI throughout (m, rad, s, kg, N, N·m). Arrays are ``float64`` numpy arrays.
"""

from __future__ import annotations

import math
import os
import tempfile
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from types import TracebackType
from typing import Any

import numpy as np
import numpy.typing as npt
import pybullet

FloatArray = npt.NDArray[np.float64]
#: Anything giving 4 floats: list, tuple or numpy array.
JointValues = Sequence[float] | npt.NDArray[np.floating]

JOINT_NAMES: tuple[str, str, str, str] = ("joint_x", "joint_y", "joint_z", "joint_q")
#: Joint position limits, m for X/Y/Z and rad for Q.
JOINT_LOWER_LIMITS: tuple[float, float, float, float] = (0.0, 0.0, 0.0, -math.pi)
JOINT_UPPER_LIMITS: tuple[float, float, float, float] = (0.6, 0.6, 0.3, math.pi)
#: Nominal velocity limits written into the URDF for ROS tooling (m/s, rad/s); not enforced here.
JOINT_VELOCITY_LIMITS: tuple[float, float, float, float] = (1.0, 1.0, 0.5, 2.0 * math.pi)
TOOL_LINK_NAME = "tool_link"
NUM_JOINTS = 4

#: Tolerance on limit checks so a reference sitting exactly on a limit after float round-off passes.
_LIMIT_TOLERANCE = 1e-9


def pd_gains_for_bandwidth(
    bandwidth_hz: float, damping_ratio: float = 1.0
) -> tuple[tuple[float, float, float, float], tuple[float, float, float, float]]:
    """Acceleration-level PD gains giving a second-order error response of the given bandwidth.

    With computed torque the error obeys ``e'' + kd e' + kp e = 0`` (for a perfect model), so
    ``kp = w^2`` (1/s^2) and ``kd = 2 zeta w`` (1/s) with ``w = 2 pi bandwidth_hz``.

    Returns:
        ``(kp, kd)``, each a 4-tuple (same value on every joint: the gains act on acceleration,
        the model's mass matrix converts them to efforts, so one value suits all axes).
    """
    omega = 2.0 * math.pi * bandwidth_hz
    kp = omega * omega
    kd = 2.0 * damping_ratio * omega
    return (kp, kp, kp, kp), (kd, kd, kd, kd)


# 20 Hz, critically damped: stiff enough to track a 2 s move to well under a millimetre, still
# stable at 240 Hz (kd * dt = 1.05 < 2, see SimConfig._check_gain_stability).
_DEFAULT_KP, _DEFAULT_KD = pd_gains_for_bandwidth(20.0, 1.0)


def _is_finite(value: float) -> bool:
    return isinstance(value, int | float) and math.isfinite(value)


@dataclass(frozen=True)
class SimConfig:
    """Parameters of the simulated arm, its servo loop and its payload.

    Attributes:
        physics_rate_hz: physics (and servo) rate, Hz. 240 and 1000 are both supported.
        tool_offset_m: horizontal distance of the tool/IMU point from the Q axis, m.
        carriage_x_mass_kg: mass of the X bridge carriage, kg.
        carriage_y_mass_kg: mass of the Y carriage, kg.
        carriage_z_mass_kg: mass of the Z column, kg.
        rotor_q_mass_kg: mass of the Q rotor (centred on the Q axis), kg.
        tool_mass_kg: mass of the tool (vial holder + IMU) at the tool point, kg.
        payload_mass_kg: mass of the sloshing vial contents, kg; 0 disables the payload.
        payload_frequency_hz: natural frequency of the payload spring-damper, Hz.
        payload_damping_ratio: damping ratio of the payload spring-damper, dimensionless.
        model_error: relative error of the controller's model: it believes every mass and
            inertia is ``(1 + model_error)`` times the true one (and knows nothing of the
            payload). Dimensionless, > -1.
        kp: per-joint proportional gains, 1/s^2 (acceleration-level, see
            ``pd_gains_for_bandwidth``). Default: 20 Hz bandwidth.
        kd: per-joint derivative gains, 1/s. Default: 20 Hz, critically damped.
        effort_limits: per-joint effort saturation, N for X/Y/Z and N·m for Q.
        gravity: gravitational acceleration magnitude, m/s^2, along world -z.
    """

    physics_rate_hz: float = 1000.0
    tool_offset_m: float = 0.05
    carriage_x_mass_kg: float = 8.0
    carriage_y_mass_kg: float = 5.0
    carriage_z_mass_kg: float = 2.0
    rotor_q_mass_kg: float = 0.3
    tool_mass_kg: float = 0.2
    payload_mass_kg: float = 0.05
    payload_frequency_hz: float = 4.0
    payload_damping_ratio: float = 0.02
    model_error: float = 0.1
    kp: tuple[float, float, float, float] = _DEFAULT_KP
    kd: tuple[float, float, float, float] = _DEFAULT_KD
    # X moves 15.5 kg: 200 N allows ~12 m/s^2. Z must also hold ~25 N of weight. Q: the rotor and
    # tool have ~1e-3 kg m^2, so 5 N·m is far more than any planned move needs.
    effort_limits: tuple[float, float, float, float] = (200.0, 150.0, 100.0, 5.0)
    gravity: float = 9.81

    def __post_init__(self) -> None:
        """Validate every field; raise ``ValueError`` naming the offending field."""
        scalar_fields = (
            "physics_rate_hz",
            "tool_offset_m",
            "carriage_x_mass_kg",
            "carriage_y_mass_kg",
            "carriage_z_mass_kg",
            "rotor_q_mass_kg",
            "tool_mass_kg",
            "payload_mass_kg",
            "payload_frequency_hz",
            "payload_damping_ratio",
            "model_error",
            "gravity",
        )
        for name in scalar_fields:
            value = getattr(self, name)
            if isinstance(value, bool) or not _is_finite(value):
                raise ValueError(f"SimConfig.{name} must be a finite number, got {value!r}")
        for name in ("kp", "kd", "effort_limits"):
            # Accept any 4-sequence (lists from YAML/ROS parameters) but store a tuple so the
            # config stays hashable and immutable.
            raw = getattr(self, name)
            try:
                values = tuple(float(v) for v in raw)
            except (TypeError, ValueError) as error:
                raise ValueError(f"SimConfig.{name} must be 4 numbers, got {raw!r}") from error
            if len(values) != NUM_JOINTS or not all(math.isfinite(v) for v in values):
                raise ValueError(f"SimConfig.{name} must be 4 finite numbers, got {raw!r}")
            object.__setattr__(self, name, values)

        if not 10.0 <= self.physics_rate_hz <= 100_000.0:
            raise ValueError(
                f"SimConfig.physics_rate_hz must be in [10, 100000] Hz, got {self.physics_rate_hz}"
            )
        if not 0.0 <= self.tool_offset_m <= 0.3:
            raise ValueError(
                f"SimConfig.tool_offset_m must be in [0, 0.3] m, got {self.tool_offset_m}"
            )
        for name in (
            "carriage_x_mass_kg",
            "carriage_y_mass_kg",
            "carriage_z_mass_kg",
            "rotor_q_mass_kg",
            "tool_mass_kg",
        ):
            if getattr(self, name) <= 0.0:
                raise ValueError(f"SimConfig.{name} must be > 0 kg, got {getattr(self, name)}")
        if self.payload_mass_kg < 0.0:
            raise ValueError(
                f"SimConfig.payload_mass_kg must be >= 0 kg, got {self.payload_mass_kg}"
            )
        # The payload update is exact for any frequency, but its reaction force is applied
        # explicitly (one step old); keep the payload well below Nyquist so that stays accurate.
        max_payload_hz = self.physics_rate_hz / 10.0
        if not 0.0 < self.payload_frequency_hz <= max_payload_hz:
            raise ValueError(
                "SimConfig.payload_frequency_hz must be in (0, physics_rate_hz / 10 = "
                f"{max_payload_hz}] Hz, got {self.payload_frequency_hz}"
            )
        if self.payload_damping_ratio < 0.0:
            raise ValueError(
                f"SimConfig.payload_damping_ratio must be >= 0, got {self.payload_damping_ratio}"
            )
        if self.model_error <= -1.0:
            raise ValueError(f"SimConfig.model_error must be > -1, got {self.model_error}")
        if self.gravity < 0.0:
            raise ValueError(f"SimConfig.gravity must be >= 0 m/s^2, got {self.gravity}")
        if any(v < 0.0 for v in self.kp):
            raise ValueError(f"SimConfig.kp must be >= 0, got {self.kp}")
        if any(v < 0.0 for v in self.kd):
            raise ValueError(f"SimConfig.kd must be >= 0, got {self.kd}")
        if any(v <= 0.0 for v in self.effort_limits):
            raise ValueError(f"SimConfig.effort_limits must be > 0, got {self.effort_limits}")
        self._check_gain_stability()

    def _check_gain_stability(self) -> None:
        """Reject gains that make the sampled servo loop unstable at this physics rate.

        PyBullet integrates semi-implicitly (v += a dt; x += v dt) and the servo acts on the
        state at the start of the step, so the nominal error dynamics are
        ``[x, v]' = [[1 - kp dt^2, dt (1 - kd dt)], [-kp dt, 1 - kd dt]] [x, v]``. Jury's test
        for that matrix gives ``kd dt < 2`` and ``kp dt^2 + 2 kd dt < 4``. We demand a 20 %
        margin because the model error scales the effective gains by ``1 + model_error``.
        """
        dt = self.time_step_s
        gain_scale = (1.0 + max(self.model_error, 0.0)) * 1.2
        for joint, (kp, kd) in enumerate(zip(self.kp, self.kd, strict=True)):
            if kd * dt * gain_scale >= 2.0:
                raise ValueError(
                    f"SimConfig.kd[{joint}]={kd} is unstable at {self.physics_rate_hz} Hz "
                    f"(need kd * dt * (1 + model_error) * 1.2 < 2)"
                )
            if (kp * dt * dt + 2.0 * kd * dt) * gain_scale >= 4.0:
                raise ValueError(
                    f"SimConfig.kp[{joint}]={kp} is unstable at {self.physics_rate_hz} Hz with "
                    f"kd={kd} (need (kp dt^2 + 2 kd dt) * (1 + model_error) * 1.2 < 4)"
                )

    @property
    def time_step_s(self) -> float:
        """Physics (and servo) period, s."""
        return 1.0 / self.physics_rate_hz


Vec3 = tuple[float, float, float]
#: One step's raw values, as SimState keeps them: (time, positions, velocities, efforts,
#: reference positions, tool position, tool orientation xyzw, tool velocity, tool angular
#: velocity, tool acceleration, payload displacement, payload velocity), all tuples but time.
_RawState = tuple[Any, ...]


def _specific_force(tool_acceleration: Sequence[float], gravity: float) -> Vec3:
    """Accelerometers measure specific force a - g_vec (REP 145): +g up when at rest."""
    return (tool_acceleration[0], tool_acceleration[1], tool_acceleration[2] + gravity)


class SimState:
    """Snapshot of the arm after a physics step (fresh arrays; mutating them is harmless).

    Built from the step's raw values without copying them; every attribute below is computed
    when it is read and returns a fresh array, so a state costs the physics loop almost nothing
    whether or not anyone looks at it. Read-only.

    Attributes:
        time: simulated time since the last ``reset``, s.
        positions: joint positions (4,), m for X/Y/Z, rad for Q.
        velocities: joint velocities (4,), m/s and rad/s.
        efforts: efforts applied during the step that led here (4,), N and N·m (after
            saturation).
        reference_positions: the servo setpoint in force during that step (4,), m and rad.
        tool_position_world: tool/IMU point in the world frame (3,), m.
        tool_linear_velocity_world: its world-frame velocity (3,), m/s.
        tool_linear_acceleration_world: its kinematic acceleration (3,), m/s^2, world frame,
            WITHOUT gravity (finite difference of the simulated velocity over the step).
        imu_linear_acceleration: accelerometer reading (3,), m/s^2, tool frame: specific force
            (REP 145), i.e. including gravity: at rest it reads +g on the tool's up axis (+z).
        imu_angular_velocity: gyro reading (3,), rad/s, tool frame.
        imu_orientation_xyzw: tool frame orientation in the world frame, unit quaternion
            (x, y, z, w) with w >= 0.
        payload_displacement: payload position relative to the tool (2,), m, world x/y.
        payload_velocity: payload velocity relative to the tool (2,), m/s, world x/y.
        payload_acceleration: payload acceleration relative to the tool (2,), m/s^2, world x/y.
    """

    __slots__ = ("_constants", "_raw")

    def __init__(self, raw: _RawState, constants: tuple[float, float, float]) -> None:
        """``raw``: the step's values (see ``GantrySim._raw_state``); ``constants``: (gravity
        m/s^2, payload stiffness per kg 1/s^2, payload damping per kg 1/s)."""
        self._raw = raw
        self._constants = constants

    @property
    def time(self) -> float:
        return self._raw[0]

    @property
    def positions(self) -> FloatArray:
        return np.array(self._raw[1])

    @property
    def velocities(self) -> FloatArray:
        return np.array(self._raw[2])

    @property
    def efforts(self) -> FloatArray:
        return np.array(self._raw[3])

    @property
    def reference_positions(self) -> FloatArray:
        return np.array(self._raw[4])

    @property
    def tool_position_world(self) -> FloatArray:
        return np.array(self._raw[5])

    @property
    def imu_orientation_xyzw(self) -> FloatArray:
        return np.array(self._raw[6])

    @property
    def tool_linear_velocity_world(self) -> FloatArray:
        return np.array(self._raw[7])

    @property
    def imu_angular_velocity(self) -> FloatArray:
        return np.array(_rotate_into_frame(self._raw[6], self._raw[8]))

    @property
    def tool_linear_acceleration_world(self) -> FloatArray:
        return np.array(self._raw[9])

    @property
    def imu_linear_acceleration(self) -> FloatArray:
        specific_force = _specific_force(self._raw[9], self._constants[0])
        return np.array(_rotate_into_frame(self._raw[6], specific_force))

    @property
    def payload_displacement(self) -> FloatArray:
        return np.array(self._raw[10])

    @property
    def payload_velocity(self) -> FloatArray:
        return np.array(self._raw[11])

    @property
    def payload_acceleration(self) -> FloatArray:
        _, stiffness, damping = self._constants
        displacement, velocity, base = self._raw[10], self._raw[11], self._raw[9]
        return np.array(
            [
                -stiffness * displacement[axis] - damping * velocity[axis] - base[axis]
                for axis in (0, 1)
            ]
        )

    def __repr__(self) -> str:
        return f"SimState(time={self.time!r}, positions={self.positions!r})"


# --------------------------------------------------------------------------------------------
# URDF generation
# --------------------------------------------------------------------------------------------


def _box_inertia(mass: float, size_x: float, size_y: float, size_z: float) -> tuple[float, ...]:
    """Principal inertias (ixx, iyy, izz) of a solid box about its centre, kg m^2."""
    return (
        mass * (size_y**2 + size_z**2) / 12.0,
        mass * (size_x**2 + size_z**2) / 12.0,
        mass * (size_x**2 + size_y**2) / 12.0,
    )


def _cylinder_inertia(mass: float, radius: float, length: float) -> tuple[float, ...]:
    """Principal inertias (ixx, iyy, izz) of a solid cylinder along z about its centre, kg m^2."""
    radial = mass * (3.0 * radius**2 + length**2) / 12.0
    return (radial, radial, mass * radius**2 / 2.0)


def _link_xml(
    name: str,
    mass: float,
    inertia: tuple[float, ...],
    com_xyz: tuple[float, float, float],
    geometry_xml: str,
    material: str,
) -> str:
    com = " ".join(f"{v:.6g}" for v in com_xyz)
    ixx, iyy, izz = inertia
    return f"""  <link name="{name}">
    <inertial>
      <origin xyz="{com}" rpy="0 0 0"/>
      <mass value="{mass:.6g}"/>
      <inertia ixx="{ixx:.6g}" ixy="0" ixz="0" iyy="{iyy:.6g}" iyz="0" izz="{izz:.6g}"/>
    </inertial>
    <visual>
      <origin xyz="{com}" rpy="0 0 0"/>
      <geometry>{geometry_xml}</geometry>
      <material name="{material}"/>
    </visual>
  </link>
"""


def _joint_xml(
    name: str,
    joint_type: str,
    parent: str,
    child: str,
    origin_xyz: tuple[float, float, float],
    axis: str = "",
    index: int | None = None,
    effort: float = 0.0,
) -> str:
    origin = " ".join(f"{v:.6g}" for v in origin_xyz)
    body = f"""    <parent link="{parent}"/>
    <child link="{child}"/>
    <origin xyz="{origin}" rpy="0 0 0"/>
"""
    if index is not None:
        body += f"""    <axis xyz="{axis}"/>
    <limit lower="{JOINT_LOWER_LIMITS[index]:.9g}" upper="{JOINT_UPPER_LIMITS[index]:.9g}" \
effort="{effort:.6g}" velocity="{JOINT_VELOCITY_LIMITS[index]:.6g}"/>
    <dynamics damping="0" friction="0"/>
"""
    return f'  <joint name="{name}" type="{joint_type}">\n{body}  </joint>\n'


#: Geometry of the rig, m. Only the carriages' masses matter to prismatic dynamics; the sizes give
#: plausible inertias and a readable model in RViz.
_BEAM_HEIGHT_M = 0.6  # height of the X bridge above the deck (base_link origin)
_Y_CARRIAGE_DROP_M = 0.06  # Y carriage hangs below the bridge
_Z_COLUMN_DROP_M = 0.45  # Q axis sits this far below the Y carriage at joint_z = 0
_ROTOR_LENGTH_M = 0.04
_ROTOR_RADIUS_M = 0.03
_TOOL_SIZE_M = 0.03


def generate_urdf(config: SimConfig | None = None) -> str:
    """Render the gantry URDF for the given masses and tool offset.

    Kinematic chain: ``base_link`` (fixed to the world, origin on the deck) -> ``joint_x``
    (prismatic +x) -> ``carriage_x`` -> ``joint_y`` (prismatic +y) -> ``carriage_y`` ->
    ``joint_z`` (prismatic +z, i.e. positive UP) -> ``carriage_z`` -> ``joint_q`` (revolute
    about +z) -> ``rotor_q`` -> ``tool_joint`` (fixed, ``tool_offset_m`` along the rotor's +x)
    -> ``tool_link`` (carries the IMU; its inertial origin coincides with its frame so PyBullet's
    link velocity is the IMU point's velocity).
    """
    cfg = config if config is not None else SimConfig()
    beam = (0.08, 0.8, 0.08)
    y_carriage = (0.12, 0.12, 0.08)
    column = (0.05, 0.05, 0.4)
    parts = [
        '<?xml version="1.0"?>\n',
        "<!-- Generated by sim_bridge.gantry_sim.generate_urdf(); edit the generator, not this"
        " file. joint_z is positive UP; gravity is along world -z. -->\n",
        '<robot name="gantry_arm">\n',
        '  <material name="grey"><color rgba="0.6 0.6 0.6 1"/></material>\n',
        '  <material name="blue"><color rgba="0.2 0.3 0.8 1"/></material>\n',
        '  <material name="orange"><color rgba="0.9 0.5 0.1 1"/></material>\n',
        # The base is fixed to the world; its mass only needs to be positive for PyBullet.
        _link_xml(
            "base_link",
            50.0,
            _box_inertia(50.0, 0.8, 0.8, 0.02),
            (0.3, 0.3, -0.01),
            '<box size="0.8 0.8 0.02"/>',
            "grey",
        ),
        _joint_xml(
            "joint_x",
            "prismatic",
            "base_link",
            "carriage_x",
            (0.0, 0.0, _BEAM_HEIGHT_M),
            "1 0 0",
            0,
            cfg.effort_limits[0],
        ),
        _link_xml(
            "carriage_x",
            cfg.carriage_x_mass_kg,
            _box_inertia(cfg.carriage_x_mass_kg, *beam),
            (0.0, 0.3, 0.0),
            f'<box size="{beam[0]} {beam[1]} {beam[2]}"/>',
            "grey",
        ),
        _joint_xml(
            "joint_y",
            "prismatic",
            "carriage_x",
            "carriage_y",
            (0.0, 0.0, -_Y_CARRIAGE_DROP_M),
            "0 1 0",
            1,
            cfg.effort_limits[1],
        ),
        _link_xml(
            "carriage_y",
            cfg.carriage_y_mass_kg,
            _box_inertia(cfg.carriage_y_mass_kg, *y_carriage),
            (0.0, 0.0, 0.0),
            f'<box size="{y_carriage[0]} {y_carriage[1]} {y_carriage[2]}"/>',
            "blue",
        ),
        _joint_xml(
            "joint_z",
            "prismatic",
            "carriage_y",
            "carriage_z",
            (0.0, 0.0, -_Z_COLUMN_DROP_M),
            "0 0 1",
            2,
            cfg.effort_limits[2],
        ),
        _link_xml(
            "carriage_z",
            cfg.carriage_z_mass_kg,
            _box_inertia(cfg.carriage_z_mass_kg, *column),
            (0.0, 0.0, column[2] / 2.0),
            f'<box size="{column[0]} {column[1]} {column[2]}"/>',
            "blue",
        ),
        _joint_xml(
            "joint_q",
            "revolute",
            "carriage_z",
            "rotor_q",
            (0.0, 0.0, 0.0),
            "0 0 1",
            3,
            cfg.effort_limits[3],
        ),
        _link_xml(
            "rotor_q",
            cfg.rotor_q_mass_kg,
            _cylinder_inertia(cfg.rotor_q_mass_kg, _ROTOR_RADIUS_M, _ROTOR_LENGTH_M),
            (0.0, 0.0, -_ROTOR_LENGTH_M / 2.0),
            f'<cylinder radius="{_ROTOR_RADIUS_M}" length="{_ROTOR_LENGTH_M}"/>',
            "orange",
        ),
        _joint_xml(
            "tool_joint",
            "fixed",
            "rotor_q",
            TOOL_LINK_NAME,
            (cfg.tool_offset_m, 0.0, -_ROTOR_LENGTH_M),
        ),
        _link_xml(
            TOOL_LINK_NAME,
            cfg.tool_mass_kg,
            _box_inertia(cfg.tool_mass_kg, _TOOL_SIZE_M, _TOOL_SIZE_M, _TOOL_SIZE_M),
            (0.0, 0.0, 0.0),
            f'<box size="{_TOOL_SIZE_M} {_TOOL_SIZE_M} {_TOOL_SIZE_M}"/>',
            "orange",
        ),
        "</robot>\n",
    ]
    return "".join(parts)


def default_urdf_path() -> str:
    """Path of the checked-in default rendering ``sim_bridge/urdf/gantry.urdf``."""
    return os.path.join(os.path.dirname(os.path.abspath(__file__)), "urdf", "gantry.urdf")


# --------------------------------------------------------------------------------------------
# Payload (vial slosh) model
# --------------------------------------------------------------------------------------------


def _expm(matrix: FloatArray) -> FloatArray:
    """Matrix exponential by scaling and squaring a Taylor series (small matrices only).

    numpy has no expm and scipy is not a dependency; for the 3x3 matrices used here a
    20-term Taylor series on a matrix scaled to norm <= 0.5 is accurate to machine precision.
    """
    norm = float(np.linalg.norm(matrix, ord=np.inf))
    squarings = max(0, math.ceil(math.log2(norm / 0.5))) if norm > 0.5 else 0
    scaled = matrix / (2.0**squarings)
    result = np.eye(matrix.shape[0])
    term = np.eye(matrix.shape[0])
    for order in range(1, 21):
        term = term @ scaled / order
        result = result + term
    for _ in range(squarings):
        result = result @ result
    return result


def payload_discretization(
    frequency_hz: float, damping_ratio: float, time_step_s: float
) -> tuple[FloatArray, FloatArray]:
    """Exact zero-order-hold discretization of ``x'' + 2 zeta w x' + w^2 x = -a``.

    Returns:
        ``(transition, input_gain)``: ``[x, v]_{k+1} = transition @ [x, v]_k + input_gain * a``,
        exact when the base acceleration ``a`` (m/s^2) is constant over the step, which is what
        the finite-differenced tool acceleration represents.
    """
    omega = 2.0 * math.pi * frequency_hz
    augmented = np.zeros((3, 3))
    augmented[0, 1] = 1.0
    augmented[1, 0] = -omega * omega
    augmented[1, 1] = -2.0 * damping_ratio * omega
    augmented[1, 2] = -1.0  # base excitation enters with a minus sign
    exponential = _expm(augmented * time_step_s)
    return exponential[:2, :2].copy(), exponential[:2, 2].copy()


# --------------------------------------------------------------------------------------------
# Simulator
# --------------------------------------------------------------------------------------------


def _rotate_into_frame(quaternion_xyzw: Sequence[float], vector: Sequence[float]) -> Vec3:
    """Express a world-frame vector in the frame of orientation ``quaternion_xyzw``: ``R^T v``.

    Plain floats: this runs twice per physics step and numpy's per-call overhead on 3-vectors
    costs more than the arithmetic.
    """
    x, y, z, w = quaternion_xyzw
    vx, vy, vz = vector
    # Rotating by the conjugate quaternion; t = 2 (q_vec x v) with q_vec negated.
    tx = 2.0 * (-y * vz + z * vy)
    ty = 2.0 * (-z * vx + x * vz)
    tz = 2.0 * (-x * vy + y * vx)
    return (
        vx + w * tx + (-y * tz + z * ty),
        vy + w * ty + (-z * tx + x * tz),
        vz + w * tz + (-x * ty + y * tx),
    )


def _as_joint_tuple(values: JointValues, name: str) -> tuple[float, ...]:
    """Convert to 4 finite floats or raise ValueError naming the argument."""
    try:
        converted = tuple(float(v) for v in values)
    except (TypeError, ValueError) as error:
        raise ValueError(f"{name} must be {NUM_JOINTS} numbers, got {values!r}") from error
    if len(converted) != NUM_JOINTS:
        raise ValueError(f"{name} must have {NUM_JOINTS} elements, got {len(converted)}")
    if not all(math.isfinite(v) for v in converted):
        raise ValueError(f"{name} must be finite, got {list(converted)}")
    return converted


def _check_within_limits(positions: Sequence[float], name: str) -> None:
    for joint in range(NUM_JOINTS):
        lower, upper = JOINT_LOWER_LIMITS[joint], JOINT_UPPER_LIMITS[joint]
        if not lower - _LIMIT_TOLERANCE <= positions[joint] <= upper + _LIMIT_TOLERANCE:
            raise ValueError(
                f"{name}[{joint}] ({JOINT_NAMES[joint]}) = {positions[joint]} is outside the "
                f"joint limits [{lower}, {upper}]"
            )


IntArray = npt.NDArray[np.int64]


@dataclass(frozen=True)
class TrialSamples:
    """What :meth:`GantrySim.run` recorded. ``*_steps`` are 1-based step numbers from the run's
    start: sample i of a stream was taken after step ``steps[i]``, at ``steps[i] * dt`` s.

    Attributes:
        joint_steps (N,); joint_positions, joint_velocities, joint_efforts (N, 4): as in
            ``SimState`` (m, rad, m/s, rad/s, N, N·m).
        imu_steps (M,); imu_orientation_xyzw (M, 4); imu_angular_velocity (M, 3) rad/s and
            imu_linear_acceleration (M, 3) m/s^2 (specific force), both in the tool frame.
        payload_steps (K,); payload_displacement (K, 2) m, world x/y.
    """

    joint_steps: IntArray
    joint_positions: FloatArray
    joint_velocities: FloatArray
    joint_efforts: FloatArray
    imu_steps: IntArray
    imu_orientation_xyzw: FloatArray
    imu_angular_velocity: FloatArray
    imu_linear_acceleration: FloatArray
    payload_steps: IntArray
    payload_displacement: FloatArray


def rotate_into_frame_rows(quaternions_xyzw: FloatArray, vectors: FloatArray) -> FloatArray:
    """``_rotate_into_frame`` on (M, 4) quaternions and (M, 3) vectors, row by row.

    The same operations in the same order as the scalar version, so every row is bit-identical
    to it (elementwise IEEE arithmetic does not depend on vectorisation).
    """
    x, y, z, w = (quaternions_xyzw[:, i] for i in range(4))
    vx, vy, vz = (vectors[:, i] for i in range(3))
    tx = 2.0 * (-y * vz + z * vy)
    ty = 2.0 * (-z * vx + x * vz)
    tz = 2.0 * (-x * vy + y * vx)
    return np.stack(
        [
            vx + w * tx + (-y * tz + z * ty),
            vy + w * ty + (-z * tx + x * tz),
            vz + w * tz + (-x * ty + y * tx),
        ],
        axis=1,
    )


def _checked_table(values: npt.ArrayLike, name: str) -> FloatArray:
    """(S, 4) finite float64 array of ``values``, S >= 1, or ValueError naming ``name``."""
    try:
        array = np.asarray(values, dtype=np.float64)
    except (TypeError, ValueError) as error:
        raise ValueError(f"{name} must be an (S, {NUM_JOINTS}) table of numbers") from error
    if array.ndim != 2 or array.shape[1] != NUM_JOINTS or array.shape[0] < 1:
        raise ValueError(f"{name} must be an (S, {NUM_JOINTS}) table, S >= 1, got {array.shape}")
    if not np.all(np.isfinite(array)):
        row = int(np.flatnonzero(~np.all(np.isfinite(array), axis=1))[0])
        raise ValueError(f"{name} must be finite, row {row} is {array[row].tolist()}")
    return array


def _samples(
    joints: list[tuple[int, Any, Any, Any]],
    imu: list[tuple[int, Any, Any, Any]],
    payload: list[tuple[int, Any]],
    gravity: float,
) -> TrialSamples:
    """The raw per-sample tuples of a run as arrays (the IMU rotated into the tool frame)."""

    def column(rows: list[Any], index: int, width: int) -> FloatArray:
        return np.array([row[index] for row in rows], dtype=np.float64).reshape(-1, width)

    def steps(rows: list[Any]) -> IntArray:
        return np.array([row[0] for row in rows], dtype=np.int64)

    orientation = column(imu, 1, 4)
    acceleration = column(imu, 3, 3)
    specific_force = np.column_stack(
        [acceleration[:, 0], acceleration[:, 1], acceleration[:, 2] + gravity]
    )
    return TrialSamples(
        joint_steps=steps(joints),
        joint_positions=column(joints, 1, NUM_JOINTS),
        joint_velocities=column(joints, 2, NUM_JOINTS),
        joint_efforts=column(joints, 3, NUM_JOINTS),
        imu_steps=steps(imu),
        imu_orientation_xyzw=orientation,
        imu_angular_velocity=rotate_into_frame_rows(orientation, column(imu, 2, 3)),
        imu_linear_acceleration=rotate_into_frame_rows(orientation, specific_force),
        payload_steps=steps(payload),
        payload_displacement=column(payload, 1, 2),
    )


_JOINT_INDICES = list(range(NUM_JOINTS))


class GantrySim:
    """One simulated gantry arm in its own PyBullet DIRECT client.

    Usage::

        with GantrySim(SimConfig(physics_rate_hz=1000.0)) as sim:
            state = sim.reset([0.1, 0.1, 0.2, 0.0])
            while ...:
                # setpoint for the current time state.time, then advance to state.time + dt
                sim.set_reference(position, velocity, acceleration)
                state = sim.step()

    Internally the per-step state is kept as plain float tuples (numpy's per-call overhead on
    4-vectors would dominate PyBullet's own ~5 µs step); ``SimState`` gets fresh numpy arrays, so
    callers may modify them without affecting the simulation.
    """

    def __init__(self, config: SimConfig | None = None) -> None:
        """Connect a DIRECT client, load the arm and put it at rest at X=Y=Z=0, Q=0."""
        self._config = config if config is not None else SimConfig()
        cfg = self._config
        self._dt = cfg.time_step_s
        self._client_id: int | None = None
        self._kp = cfg.kp
        self._kd = cfg.kd
        self._effort_limits = cfg.effort_limits
        self._model_scale = 1.0 + cfg.model_error
        self._payload_mass = cfg.payload_mass_kg
        omega = 2.0 * math.pi * cfg.payload_frequency_hz
        self._payload_stiffness_per_kg = omega * omega  # k / m, 1/s^2
        self._payload_damping_per_kg = 2.0 * cfg.payload_damping_ratio * omega  # c / m, 1/s
        transition, input_gain = payload_discretization(
            cfg.payload_frequency_hz, cfg.payload_damping_ratio, self._dt
        )
        self._payload_transition = tuple(float(v) for v in transition.reshape(-1))
        self._payload_input_gain = (float(input_gain[0]), float(input_gain[1]))
        # Half-step map, used to evaluate the reaction force at mid-step (see
        # _apply_payload_reaction).
        half_transition, half_input_gain = payload_discretization(
            cfg.payload_frequency_hz, cfg.payload_damping_ratio, 0.5 * self._dt
        )
        self._payload_half_transition = tuple(float(v) for v in half_transition.reshape(-1))
        self._payload_half_input_gain = (float(half_input_gain[0]), float(half_input_gain[1]))
        # PyBullet only loads URDFs from files: render ours into a private directory that lives
        # as long as this instance (reset() reloads it after resetSimulation).
        self._urdf_dir = tempfile.TemporaryDirectory(prefix="gantry_sim_")
        self._urdf_path = os.path.join(self._urdf_dir.name, "gantry.urdf")
        with open(self._urdf_path, "w", encoding="utf-8") as urdf_file:
            urdf_file.write(generate_urdf(cfg))
        client_id = pybullet.connect(pybullet.DIRECT)
        if client_id < 0:
            self._urdf_dir.cleanup()
            raise RuntimeError("pybullet.connect(DIRECT) failed")
        self._client_id = client_id
        self._body_id = -1
        self._tool_link_index = -1
        self._rate = cfg.physics_rate_hz
        self._position_low = tuple(low - _LIMIT_TOLERANCE for low in JOINT_LOWER_LIMITS)
        self._position_high = tuple(high + _LIMIT_TOLERANCE for high in JOINT_UPPER_LIMITS)
        self._state_constants = (
            cfg.gravity,
            self._payload_stiffness_per_kg,
            self._payload_damping_per_kg,
        )
        # Per-step state, all set by reset(); declared here for readers and type checkers.
        self._cached_state: SimState | None = None
        self._q: tuple[float, ...]
        self._qd: tuple[float, ...]
        self._tool_position: Vec3
        self._orientation: tuple[float, float, float, float]
        self._tool_velocity: Vec3
        self._tool_angular_velocity: Vec3
        self.reset((JOINT_LOWER_LIMITS[0], JOINT_LOWER_LIMITS[1], JOINT_LOWER_LIMITS[2], 0.0))

    # ---------------------------------------------------------------- properties

    @property
    def config(self) -> SimConfig:
        """The configuration this simulator was built with."""
        return self._config

    @property
    def state(self) -> SimState:
        """State after the last ``step()`` (or ``reset()``)."""
        state = self._cached_state
        if state is None:
            state = self._cached_state = SimState(self._raw_state(), self._state_constants)
        return state

    @property
    def time_step_s(self) -> float:
        """Physics (and servo) period, s."""
        return self._dt

    @property
    def steps(self) -> int:
        """Physics steps since the last reset (``state.time`` is ``steps * time_step_s``)."""
        return self._step_count

    @property
    def physics_client_id(self) -> int:
        """This instance's PyBullet client id (for inspection; do not reset it externally)."""
        return self._require_client()

    @property
    def body_id(self) -> int:
        """PyBullet body id of the arm within this instance's client."""
        return self._body_id

    @property
    def tool_link_index(self) -> int:
        """PyBullet link index of ``tool_link``."""
        return self._tool_link_index

    @property
    def is_open(self) -> bool:
        """False once ``close()`` has been called."""
        return self._client_id is not None

    # ---------------------------------------------------------------- lifecycle

    def _require_client(self) -> int:
        if self._client_id is None:
            raise RuntimeError("GantrySim is closed")
        return self._client_id

    def _build_world(self) -> None:
        """(Re)create the world: resetSimulation wipes gravity and solver settings, so set all."""
        client = self._require_client()
        pybullet.resetSimulation(physicsClientId=client)
        pybullet.setGravity(0.0, 0.0, -self._config.gravity, physicsClientId=client)
        pybullet.setPhysicsEngineParameter(
            fixedTimeStep=self._dt,
            numSubSteps=0,
            # Deterministic pair ordering keeps repeated runs bit-identical.
            deterministicOverlappingPairs=1,
            physicsClientId=client,
        )
        self._body_id = pybullet.loadURDF(
            self._urdf_path,
            basePosition=(0.0, 0.0, 0.0),
            useFixedBase=True,
            # Without this flag PyBullet ignores the URDF inertias and derives them from the
            # collision shapes; this URDF has none, so they would come out ~1e-6 kg m^2.
            flags=pybullet.URDF_USE_INERTIA_FROM_FILE,
            physicsClientId=client,
        )
        if self._body_id < 0:
            raise RuntimeError(f"pybullet could not load {self._urdf_path}")
        num_joints = pybullet.getNumJoints(self._body_id, physicsClientId=client)
        infos = [
            pybullet.getJointInfo(self._body_id, j, physicsClientId=client)
            for j in range(num_joints)
        ]
        joint_names = tuple(info[1].decode() for info in infos)
        if joint_names[:NUM_JOINTS] != JOINT_NAMES:
            raise RuntimeError(f"unexpected joint order in URDF: {joint_names}")
        # A link's index equals the index of the joint that has it as child (info[12]).
        link_names = [info[12].decode() for info in infos]
        self._tool_link_index = link_names.index(TOOL_LINK_NAME)
        for link in range(-1, num_joints):
            # PyBullet's default 0.04 linear/angular damping would act as hidden friction.
            pybullet.changeDynamics(
                self._body_id,
                link,
                linearDamping=0.0,
                angularDamping=0.0,
                jointDamping=0.0,
                physicsClientId=client,
            )
        # The default velocity motors hold every joint still; they must be off for torque control.
        pybullet.setJointMotorControlArray(
            self._body_id,
            _JOINT_INDICES,
            pybullet.VELOCITY_CONTROL,
            forces=[0.0] * NUM_JOINTS,
            physicsClientId=client,
        )

    def reset(self, positions: JointValues) -> SimState:
        """Put the arm at rest at ``positions`` (4,), m/rad; payload at rest; time 0.

        A reset run is bit-identical to a fresh instance's (tested, also after runs that pushed
        the joints into their limits): the arm's whole dynamic state is its joint positions and
        velocities (no contacts, external forces and torques last one step), so resetting
        those is enough; rebuilding the world (resetSimulation, URDF) as the first reset does
        cost 1.6 ms, a tenth of a 240 Hz trial. The reference becomes ``positions`` with zero
        velocity and acceleration.

        Raises:
            ValueError: ``positions`` is not 4 finite numbers within the joint limits.
            RuntimeError: the simulator is closed.
        """
        target = _as_joint_tuple(positions, "positions")
        _check_within_limits(target, "positions")
        client = self._require_client()
        if self._body_id < 0:
            self._build_world()
        for joint in range(NUM_JOINTS):
            pybullet.resetJointState(
                self._body_id, joint, target[joint], 0.0, physicsClientId=client
            )
        self._step_count = 0
        # Tuples from set_reference, lists (rows of a table) from run(); never mutated.
        self._reference_position: Sequence[float] = target
        self._reference_velocity: Sequence[float] = (0.0,) * NUM_JOINTS
        self._reference_acceleration: Sequence[float] = (0.0,) * NUM_JOINTS
        self._efforts: tuple[float, ...] = (0.0,) * NUM_JOINTS
        # Payload relative displacement (m) and velocity (m/s), world x then y.
        self._payload_x: tuple[float, float] = (0.0, 0.0)
        self._payload_v: tuple[float, float] = (0.0, 0.0)
        self._tool_acceleration: Vec3 = (0.0, 0.0, 0.0)
        self._read_back(first=True)
        return self.state

    def close(self) -> None:
        """Disconnect the physics client and delete the temporary URDF. Idempotent."""
        client = self._client_id
        if client is not None:
            self._client_id = None
            try:
                pybullet.disconnect(physicsClientId=client)
            finally:
                self._urdf_dir.cleanup()

    def __enter__(self) -> GantrySim:
        """Context manager entry: returns self."""
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc_value: BaseException | None,
        traceback: TracebackType | None,
    ) -> None:
        """Context manager exit: closes the simulator."""
        self.close()

    def __del__(self) -> None:
        """Best-effort disconnect if the owner forgot ``close()`` (never raises)."""
        try:
            if getattr(self, "_client_id", None) is not None:
                self.close()
        except Exception:  # interpreter shutdown may already have torn pybullet down
            pass

    # ---------------------------------------------------------------- control

    def set_reference(
        self,
        position: JointValues,
        velocity: JointValues,
        acceleration: JointValues,
    ) -> None:
        """Set the servo setpoint, tracked from the next ``step()`` on.

        The servo compares it with the state at the start of that step (``state.time``), like a
        real drive sampling its encoder, so pass the trajectory sampled at ``state.time``.

        Args:
            position: joint positions (4,), m and rad; must be within the joint limits.
            velocity: joint velocities (4,), m/s and rad/s (feed-forward and D term).
            acceleration: joint accelerations (4,), m/s^2 and rad/s^2 (feed-forward).

        Raises:
            ValueError: wrong length, non-finite values, or position outside the limits.
        """
        # Called every physics step: a fast check first; anything it doubts goes through the
        # careful one, which names the problem.
        ref_position: tuple[float, ...]
        ref_velocity: tuple[float, ...]
        ref_acceleration: tuple[float, ...]
        try:
            p0, p1, p2, p3 = position
            v0, v1, v2, v3 = velocity
            a0, a1, a2, a3 = acceleration
            ref_position = (float(p0), float(p1), float(p2), float(p3))
            ref_velocity = (float(v0), float(v1), float(v2), float(v3))
            ref_acceleration = (float(a0), float(a1), float(a2), float(a3))
        except (TypeError, ValueError):
            ref_position, ref_velocity, ref_acceleration = self._checked_reference(
                position, velocity, acceleration
            )
        low, high = self._position_low, self._position_high
        # x - x is 0.0 exactly for every finite x and NaN for inf and NaN.
        if not (
            low[0] <= ref_position[0] <= high[0]
            and low[1] <= ref_position[1] <= high[1]
            and low[2] <= ref_position[2] <= high[2]
            and low[3] <= ref_position[3] <= high[3]
            and (v0 := ref_velocity[0]) - v0 + (v1 := ref_velocity[1]) - v1 == 0.0
            and (v2 := ref_velocity[2]) - v2 + (v3 := ref_velocity[3]) - v3 == 0.0
            and (a0 := ref_acceleration[0]) - a0 + (a1 := ref_acceleration[1]) - a1 == 0.0
            and (a2 := ref_acceleration[2]) - a2 + (a3 := ref_acceleration[3]) - a3 == 0.0
        ):
            ref_position, ref_velocity, ref_acceleration = self._checked_reference(
                position, velocity, acceleration
            )
        self._reference_position = ref_position
        self._reference_velocity = ref_velocity
        self._reference_acceleration = ref_acceleration

    @staticmethod
    def _checked_reference(
        position: JointValues, velocity: JointValues, acceleration: JointValues
    ) -> tuple[tuple[float, ...], tuple[float, ...], tuple[float, ...]]:
        """The careful check of ``set_reference``: raises ValueError naming the problem."""
        ref_position = _as_joint_tuple(position, "position")
        _check_within_limits(ref_position, "position")
        return (
            ref_position,
            _as_joint_tuple(velocity, "velocity"),
            _as_joint_tuple(acceleration, "acceleration"),
        )

    def step(self) -> SimState:
        """Advance one physics step (``1 / physics_rate_hz`` s) and return the new state.

        One step is six PyBullet calls: inverse dynamics, the motor torques, the payload's
        reaction force, stepSimulation, the joint states and the tool link's state. The servo
        law and the payload run on plain floats (numpy's per-call overhead on 2- to 4-vectors
        costs more than the arithmetic).

        Raises:
            RuntimeError: the simulator is closed.
        """
        self._advance()
        return self.state

    def _advance(self) -> None:
        """``step()`` without building the state that it returns."""
        client = self._client_id
        if client is None:
            raise RuntimeError("GantrySim is closed")
        body = self._body_id
        q, qd = self._q, self._qd
        kp, kd = self._kp, self._kd
        p_ref, v_ref, a_ref = (
            self._reference_position,
            self._reference_velocity,
            self._reference_acceleration,
        )
        # Computed torque on the (wrong) model: effort = (1 + model_error) * ID(q, qd, a_cmd),
        # a_cmd = a_ref + kp e + kd e'. PyBullet's inverse dynamics of the true arm is linear in
        # its masses and inertias, so scaling it is exactly a model whose every mass and
        # inertia is off by model_error. The payload is not in the model at all (a real
        # controller would not know the vial's contents either).
        commanded_acceleration = [
            a_ref[0] + kp[0] * (p_ref[0] - q[0]) + kd[0] * (v_ref[0] - qd[0]),
            a_ref[1] + kp[1] * (p_ref[1] - q[1]) + kd[1] * (v_ref[1] - qd[1]),
            a_ref[2] + kp[2] * (p_ref[2] - q[2]) + kd[2] * (v_ref[2] - qd[2]),
            a_ref[3] + kp[3] * (p_ref[3] - q[3]) + kd[3] * (v_ref[3] - qd[3]),
        ]
        e0, e1, e2, e3 = pybullet.calculateInverseDynamics(
            body, q, qd, commanded_acceleration, physicsClientId=client
        )
        scale = self._model_scale
        e0, e1, e2, e3 = scale * e0, scale * e1, scale * e2, scale * e3
        l0, l1, l2, l3 = self._effort_limits
        # Saturation, as min(max(e, -l), l) but without four builtin calls per joint.
        efforts = (
            e0 if -l0 <= e0 <= l0 else (l0 if e0 > l0 else -l0),
            e1 if -l1 <= e1 <= l1 else (l1 if e1 > l1 else -l1),
            e2 if -l2 <= e2 <= l2 else (l2 if e2 > l2 else -l2),
            e3 if -l3 <= e3 <= l3 else (l3 if e3 > l3 else -l3),
        )
        # Torques in TORQUE_CONTROL mode are consumed by one stepSimulation: re-apply each step.
        pybullet.setJointMotorControlArray(
            body, _JOINT_INDICES, pybullet.TORQUE_CONTROL, forces=efforts, physicsClientId=client
        )
        if self._payload_mass > 0.0:
            self._apply_payload_reaction()
        pybullet.stepSimulation(physicsClientId=client)
        self._step_count += 1
        self._efforts = efforts
        self._read_back(first=False)

    def run(
        self,
        positions: npt.ArrayLike,
        velocities: npt.ArrayLike,
        accelerations: npt.ArrayLike,
        every: tuple[int, int, int],
        on_step: Callable[[int, bool], None] | None = None,
    ) -> TrialSamples:
        """Follow a whole reference table and record the sensors at their rates: one trial.

        Row k of the (S, 4) references is the setpoint for the step from ``k dt`` to
        ``(k + 1) dt`` after the current state (as ``set_reference`` before the k-th
        ``step``); the run takes S steps. Joint states are recorded after every ``every[0]``-th
        step, the IMU after every ``every[1]``-th, the payload after every ``every[2]``-th, and
        all three after the last step. ``on_step(step, last)``, if given, is called after each
        step (1-based), with ``self.state`` current, e.g. to stream the samples as well.

        The same physics as ``set_reference`` + ``step`` (bit for bit, tested), with the
        references checked once for the whole table and the samples kept as the raw floats
        they are until the end, where they become arrays.

        Raises:
            ValueError: the tables are not (S, 4) finite numbers, a position is outside the
                joint limits, or a rate divisor is below 1.
            RuntimeError: the simulator is closed.
        """
        table = [
            _checked_table(values, name)
            for values, name in (
                (positions, "positions"),
                (velocities, "velocities"),
                (accelerations, "accelerations"),
            )
        ]
        if not table[0].shape == table[1].shape == table[2].shape:
            raise ValueError(
                "positions, velocities and accelerations must have the same shape, got "
                f"{table[0].shape}, {table[1].shape} and {table[2].shape}"
            )
        outside = np.argwhere(
            (table[0] < np.asarray(self._position_low))
            | (table[0] > np.asarray(self._position_high))
        )
        if outside.size:
            row = int(outside[0][0])
            _check_within_limits(table[0][row], f"positions row {row}: position")
        joint_every, imu_every, payload_every = (int(v) for v in every)
        if min(joint_every, imu_every, payload_every) < 1:
            raise ValueError(f"every must be 3 integers >= 1, got {every}")
        self._require_client()
        rows = zip(*(values.tolist() for values in table), strict=True)
        steps = table[0].shape[0]
        joints: list[tuple[int, Any, Any, Any]] = []
        imu: list[tuple[int, Any, Any, Any]] = []
        payload: list[tuple[int, Any]] = []
        for step, (position, velocity, acceleration) in enumerate(rows, start=1):
            self._reference_position = position
            self._reference_velocity = velocity
            self._reference_acceleration = acceleration
            self._advance()
            last = step == steps
            if last or step % joint_every == 0:
                joints.append((step, self._q, self._qd, self._efforts))
            if last or step % imu_every == 0:
                imu.append(
                    (step, self._orientation, self._tool_angular_velocity, self._tool_acceleration)
                )
            if last or step % payload_every == 0:
                payload.append((step, self._payload_x))
            if on_step is not None:
                on_step(step, last)
        return _samples(joints, imu, payload, self._config.gravity)

    def _apply_payload_reaction(self) -> None:
        """Push the payload's reaction onto the tool link for the coming step.

        Horizontal: the spring-damper pulls the tool toward the payload with
        ``m (w^2 x + 2 zeta w x')``. PyBullet holds an external force constant over the step, so
        it is evaluated at the payload state predicted half a step ahead (with the last measured
        tool acceleration): the impulse then matches the payload's momentum change to second
        order, where the start-of-step state would leak ~w dt of it (10 % at 240 Hz).
        Vertical: the vial rides rigidly, so the tool carries its weight plus its inertia,
        ``-m (g + a_z)`` with the last measured vertical acceleration (one step old; the payload
        is ~2 % of the Z-axis mass so the lag is harmless).
        External forces last one step in PyBullet, hence re-applied every step.
        """
        mass = self._payload_mass
        stiffness, damping = self._payload_stiffness_per_kg, self._payload_damping_per_kg
        phi00, phi01, phi10, phi11 = self._payload_half_transition
        gamma0, gamma1 = self._payload_half_input_gain
        x0, x1 = self._payload_x
        v0, v1 = self._payload_v
        base0, base1, base2 = self._tool_acceleration
        mid_x0 = phi00 * x0 + phi01 * v0 + gamma0 * base0
        mid_v0 = phi10 * x0 + phi11 * v0 + gamma1 * base0
        mid_x1 = phi00 * x1 + phi01 * v1 + gamma0 * base1
        mid_v1 = phi10 * x1 + phi11 * v1 + gamma1 * base1
        force = (
            mass * (stiffness * mid_x0 + damping * mid_v0),
            mass * (stiffness * mid_x1 + damping * mid_v1),
            -mass * (self._config.gravity + base2),
        )
        pybullet.applyExternalForce(
            self._body_id,
            self._tool_link_index,
            forceObj=force,
            posObj=self._tool_position,
            flags=pybullet.WORLD_FRAME,
            physicsClientId=self._client_id,
        )

    # ---------------------------------------------------------------- readout

    def _read_back(self, first: bool) -> None:
        """Read joints and tool link and advance the payload.

        Args:
            first: True right after a reset: the arm is at rest, so the acceleration is zero and
                the payload is not advanced.
        """
        client = self._client_id
        s0, s1, s2, s3 = pybullet.getJointStates(
            self._body_id, _JOINT_INDICES, physicsClientId=client
        )
        self._q = (s0[0], s1[0], s2[0], s3[0])
        self._qd = (s0[1], s1[1], s2[1], s3[1])
        # Without computeForwardKinematics/computeLinkVelocity PyBullet returns stale values.
        link_state = pybullet.getLinkState(
            self._body_id,
            self._tool_link_index,
            computeLinkVelocity=1,
            computeForwardKinematics=1,
            physicsClientId=client,
        )
        # [4]/[5]: URDF link frame pose; [6]/[7]: velocities of the inertial frame, which the
        # URDF puts at the tool link origin, so they are the IMU point's velocities.
        orientation = link_state[5]
        if orientation[3] < 0.0:
            # q and -q are the same rotation; report the w >= 0 one so consumers see no flips.
            orientation = (-orientation[0], -orientation[1], -orientation[2], -orientation[3])
        tool_velocity: Vec3 = link_state[6]
        if first:
            tool_acceleration: Vec3 = (0.0, 0.0, 0.0)
        else:
            # Bullet integrates semi-implicitly (v += a dt), so this difference is exactly the
            # acceleration the tool underwent during the step (honest: no reference involved).
            rate = self._rate
            previous = self._tool_velocity
            tool_acceleration = (
                (tool_velocity[0] - previous[0]) * rate,
                (tool_velocity[1] - previous[1]) * rate,
                (tool_velocity[2] - previous[2]) * rate,
            )
            # Exact ZOH update of the payload over the step, driven by that acceleration.
            phi00, phi01, phi10, phi11 = self._payload_transition
            gamma0, gamma1 = self._payload_input_gain
            x0, x1 = self._payload_x
            v0, v1 = self._payload_v
            base0, base1 = tool_acceleration[0], tool_acceleration[1]
            self._payload_x = (
                phi00 * x0 + phi01 * v0 + gamma0 * base0,
                phi00 * x1 + phi01 * v1 + gamma0 * base1,
            )
            self._payload_v = (
                phi10 * x0 + phi11 * v0 + gamma1 * base0,
                phi10 * x1 + phi11 * v1 + gamma1 * base1,
            )
        self._tool_position = link_state[4]
        self._orientation = orientation
        self._tool_velocity = tool_velocity
        self._tool_angular_velocity = link_state[7]
        self._tool_acceleration = tool_acceleration
        self._cached_state = None

    def _raw_state(self) -> _RawState:
        return (
            self._step_count * self._dt,
            self._q,
            self._qd,
            self._efforts,
            self._reference_position,
            self._tool_position,
            self._orientation,
            self._tool_velocity,
            self._tool_angular_velocity,
            self._tool_acceleration,
            self._payload_x,
            self._payload_v,
        )


def write_default_urdf(path: str | None = None) -> str:
    """Write ``generate_urdf(SimConfig())`` to ``path`` (default: the package's gantry.urdf).

    Returns:
        The path written.
    """
    target = path if path is not None else default_urdf_path()
    os.makedirs(os.path.dirname(target), exist_ok=True)
    with open(target, "w", encoding="utf-8") as urdf_file:
        urdf_file.write(generate_urdf(SimConfig()))
    return target


if __name__ == "__main__":
    print(write_default_urdf())
