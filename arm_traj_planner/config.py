"""The planner's parameters: one table, used by the ROS node (declared with descriptors and
ranges), the CLI (read from the same YAML file) and the benches.

No rclpy here. Each parameter is a :class:`ParameterSpec`; :func:`build_config` turns a mapping
of parameter values into a validated, immutable :class:`PlannerConfig`, or raises
:class:`ConfigError` naming the parameter. The node calls it at start-up and from its
parameter callback, so an out-of-range or inconsistent value is refused and the old one stays.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

JOINT_COUNT = 4

MOTIONS = ("joint", "line", "arc", "path")
PROFILES = ("scurve", "trapezoid", "cycloidal", "shaped")
SHAPERS = ("zv", "zvd", "zvdd", "ei", "ei2", "ei3", "auto", "optimized")
OPTIMIZERS = ("rtppso", "rtppso_literal", "pso", "ga", "analytic", "none")
FITNESSES = ("model", "sim")
TRIAL_RESETS = ("reset", "return_move")
TRIAL_TRANSPORTS = ("record", "stream")
IDENTIFY_AXES = ("x", "y")
IDENTIFY_SOURCES = ("auto", "payload", "imu")
BLEND_POLICIES = ("objective", "always")
OBJECTIVES = (
    "peak_accel_normalized",
    "peak_accel",
    "peak_jerk",
    "duration",
    "weighted",
    "residual_vibration",
)


class ConfigError(ValueError):
    """A parameter value is out of range, of the wrong type or inconsistent with another."""


@dataclass(frozen=True)
class ParameterSpec:
    """One declared parameter: its name, default, meaning and allowed values.

    ``low``/``high`` bound numbers (and every element of a number list); ``choices`` bound
    strings; ``length`` fixes a list's length.
    """

    name: str
    default: Any
    description: str
    low: float | None = None
    high: float | None = None
    choices: tuple[str, ...] | None = None
    length: int | None = None

    def check(self, value: Any) -> Any:
        """Return ``value`` converted to the parameter's type, or raise ConfigError."""
        default = self.default
        if isinstance(default, bool):
            if not isinstance(value, bool):
                raise ConfigError(f"parameter '{self.name}' must be a bool, got {value!r}")
            return value
        if isinstance(default, int):
            if isinstance(value, bool) or not isinstance(value, int):
                raise ConfigError(f"parameter '{self.name}' must be an integer, got {value!r}")
            self._check_range(float(value))
            return value
        if isinstance(default, float):
            if isinstance(value, bool) or not isinstance(value, int | float):
                raise ConfigError(f"parameter '{self.name}' must be a number, got {value!r}")
            self._check_range(float(value))
            return float(value)
        if isinstance(default, str):
            if not isinstance(value, str):
                raise ConfigError(f"parameter '{self.name}' must be a string, got {value!r}")
            if self.choices is not None and value not in self.choices:
                raise ConfigError(
                    f"parameter '{self.name}' is '{value}'; "
                    f"expected one of {', '.join(self.choices)}"
                )
            return value
        if isinstance(default, tuple):
            if isinstance(value, str | bytes) or not isinstance(value, Sequence):
                raise ConfigError(f"parameter '{self.name}' must be a list, got {value!r}")
            if self.length is not None and len(value) != self.length:
                raise ConfigError(
                    f"parameter '{self.name}' needs {self.length} values, got {len(value)}"
                )
            if default and isinstance(default[0], str):
                if not all(isinstance(item, str) and item for item in value):
                    raise ConfigError(f"parameter '{self.name}' must list non-empty strings")
                return tuple(value)
            items = []
            for item in value:
                if isinstance(item, bool) or not isinstance(item, int | float):
                    raise ConfigError(f"parameter '{self.name}' must list numbers, got {item!r}")
                self._check_range(float(item))
                items.append(float(item))
            return tuple(items)
        raise ConfigError(f"parameter '{self.name}' has an unsupported type")  # pragma: no cover

    def _check_range(self, number: float) -> None:
        if not math.isfinite(number):
            raise ConfigError(f"parameter '{self.name}' must be finite, got {number}")
        if self.low is not None and number < self.low:
            raise ConfigError(f"parameter '{self.name}' = {number} is below its minimum {self.low}")
        if self.high is not None and number > self.high:
            raise ConfigError(
                f"parameter '{self.name}' = {number} is above its maximum {self.high}"
            )


PI = math.pi

PARAMETERS: tuple[ParameterSpec, ...] = (
    ParameterSpec(
        "joint_names",
        ("joint_x", "joint_y", "joint_z", "joint_q"),
        "Joint names of the X, Y, Z (prismatic) and Q (revolute) axes, in that order.",
        length=JOINT_COUNT,
    ),
    ParameterSpec(
        "position_min",
        (0.0, 0.0, 0.0, -PI),
        "Lower position limits (m, m, m, rad).",
        low=-100.0,
        high=100.0,
        length=JOINT_COUNT,
    ),
    ParameterSpec(
        "position_max",
        (0.6, 0.6, 0.3, PI),
        "Upper position limits (m, m, m, rad).",
        low=-100.0,
        high=100.0,
        length=JOINT_COUNT,
    ),
    ParameterSpec(
        "max_velocity",
        (0.5, 0.5, 0.5, 3.0),
        "Velocity limits (m/s, rad/s).",
        low=1e-6,
        high=1e3,
        length=JOINT_COUNT,
    ),
    ParameterSpec(
        "max_acceleration",
        (2.0, 2.0, 2.0, 10.0),
        "Acceleration limits (m/s^2, rad/s^2).",
        low=1e-6,
        high=1e5,
        length=JOINT_COUNT,
    ),
    ParameterSpec(
        "max_jerk",
        (20.0, 20.0, 20.0, 100.0),
        "Jerk limits (m/s^3, rad/s^3).",
        low=1e-6,
        high=1e7,
        length=JOINT_COUNT,
    ),
    ParameterSpec(
        "max_duration",
        3.0,
        "Time budget of a move (s) when a request gives 0; every move ends within it.",
        low=1e-3,
        high=3600.0,
    ),
    ParameterSpec("motion", "joint", "Default motion.", choices=MOTIONS),
    ParameterSpec(
        "profile",
        "shaped",
        "Default velocity profile ('shaped': a double-S convolved with an input shaper that "
        "cancels the payload's slosh band, see 'shaper').",
        choices=PROFILES,
    ),
    ParameterSpec(
        "shaper",
        "optimized",
        "Input shaper of profile 'shaped', designed for the payload mode: zv, zvd, zvdd "
        "(ZV^1..3), ei, ei2, ei3 (Klipper's extra-insensitive forms), auto (ZV factors at "
        "Chebyshev nodes of the band: the closed form), optimized (the optimiser tunes the "
        "base profile and the factors' design frequencies together, seeded by auto).",
        choices=SHAPERS,
    ),
    ParameterSpec(
        "optimizer", "rtppso", "Default optimiser of the profile parameters.", choices=OPTIMIZERS
    ),
    ParameterSpec("fitness", "model", "Default fitness source.", choices=FITNESSES),
    ParameterSpec(
        "objective",
        "weighted",
        "Default objective (the shipped default 'weighted' with weight_vibration > 0: least "
        "peak |a| and jerk with the payload's residual over its band held below "
        "payload_residual_tolerance; the paper's is 'peak_accel', Eq. 27).",
        choices=OBJECTIVES,
    ),
    ParameterSpec(
        "sample_rate_hz",
        100.0,
        "Rate of the published trajectory points (Hz).",
        low=1.0,
        high=10000.0,
    ),
    ParameterSpec(
        "tool_offset",
        0.05,
        "Distance of the tool point from the Q axis (m), for Cartesian moves.",
        low=0.0,
        high=1.0,
    ),
    ParameterSpec(
        "max_lateral_acceleration",
        2.0,
        "Largest lateral (centripetal) acceleration of the tool point in a blended path's "
        "corners (m/s^2); it also bounds the liquid's surface tilt there (about a/g).",
        low=1e-3,
        high=1e3,
    ),
    ParameterSpec(
        "blend_policy",
        "objective",
        "What a blend radius > 0 means (fitness model): 'objective' (an allowance, the sphere "
        "the tool may leave the polyline in: the path is planned blended and stopping at "
        "every waypoint, and the objective's lower fitness wins; stop-and-go also when only "
        "it fits max_duration) or 'always' (blend wherever a radius is given).",
        choices=BLEND_POLICIES,
    ),
    ParameterSpec(
        "optimizer_particles", 7, "Swarm or population size (paper: 7).", low=2, high=1000
    ),
    ParameterSpec(
        "optimizer_iterations", 9, "Iterations or generations (paper: 9).", low=1, high=10000
    ),
    ParameterSpec(
        "rtppso_w_min", 0.0, "RTPPSO least inertia weight (paper: 0).", low=0.0, high=2.0
    ),
    ParameterSpec(
        "rtppso_w_max", 1.0, "RTPPSO largest inertia weight (paper: 1).", low=0.0, high=2.0
    ),
    ParameterSpec(
        "rtppso_alpha",
        2.05,
        "RTPPSO adaptive-coefficient gain a (paper: 2.05).",
        low=0.0,
        high=10.0,
    ),
    ParameterSpec(
        "rtppso_beta", 0.5, "RTPPSO adaptive-coefficient offset b (paper: 0.5).", low=0.0, high=10.0
    ),
    ParameterSpec(
        "optimizer_seed_closed_form",
        True,
        "Start the swarm from the closed-form optimum where one exists.",
    ),
    ParameterSpec(
        "optimizer_seed_baseline",
        True,
        "Start the swarm from the baseline too (so the result is never worse).",
    ),
    ParameterSpec(
        "optimizer_separable",
        True,
        "With model fitness and a per-axis objective at a fixed duration, give each axis its "
        "own swarm (every evaluation serves all axes); false = one swarm over all variables, "
        "as in the paper.",
    ),
    ParameterSpec(
        "sim_namespaces",
        ("/",),
        "Namespaces of the arms that measure candidates for fitness 'sim' ('/' = the root "
        "namespace); candidates are spread over them in parallel.",
    ),
    ParameterSpec(
        "trial_reset",
        "reset",
        "How an arm is put at a candidate's start for fitness 'sim': 'reset' (the simulated "
        "arm's reset service, trials run faster than real time) or 'return_move' (a planned "
        "move back, in real time: for an arm without a reset, such as a real one).",
        choices=TRIAL_RESETS,
    ),
    ParameterSpec(
        "trial_transport",
        "record",
        "How a trial's measurements travel with trial_reset 'reset': 'record' (one run_trial "
        "call per candidate, the whole recording in its reply: a few messages per trial) or "
        "'stream' (the sensor topics, ~880 messages per trial). return_move always streams.",
        choices=TRIAL_TRANSPORTS,
    ),
    ParameterSpec(
        "sim_timeout",
        5.0,
        "s an arm may take to answer before a request fails SIMULATOR_UNAVAILABLE.",
        low=0.1,
        high=600.0,
    ),
    ParameterSpec(
        "sim_settle_time",
        1.0,
        "s recorded after each candidate ends, for the residual vibration.",
        low=0.0,
        high=30.0,
    ),
    ParameterSpec(
        "sim_filter_cutoff_hz",
        20.0,
        "Cut-off of the zero-phase low-pass applied to measured accelerations (Hz).",
        low=0.5,
        high=500.0,
    ),
    ParameterSpec(
        "sim_search_radius",
        0.05,
        "fitness 'sim' searches a box of this half-width (a fraction of each decision "
        "variable's range) around its best seed; 1 = the whole box. Measured trials are few, "
        "and the residual's minima are narrow valleys a swarm over the whole box misses.",
        low=0.001,
        high=1.0,
    ),
    ParameterSpec(
        "payload_frequency_hz",
        4.0,
        "Natural frequency of the payload's slosh mode (Hz) for objective "
        "'residual_vibration' with fitness 'model' and for shaped profiles.",
        low=0.05,
        high=100.0,
    ),
    ParameterSpec(
        "payload_damping_ratio",
        0.02,
        "Damping ratio zeta of the payload's slosh mode (liquids: about 0.01-0.03).",
        low=0.0,
        high=0.9,
    ),
    ParameterSpec(
        "payload_frequency_band",
        0.1,
        "Relative half-width b of the frequency band the residual is guarded over: worst case "
        "over payload_frequency_hz * (1 - b) .. (1 + b); 0 = that one frequency.",
        low=0.0,
        high=0.9,
    ),
    # identify_payload (IdentifyPayload.srv): a request's 0 / '' takes these.
    ParameterSpec(
        "identify_axis",
        "x",
        "Horizontal axis the identification's excitation move runs on.",
        choices=IDENTIFY_AXES,
    ),
    ParameterSpec(
        "identify_amplitude",
        0.03,
        "Length of the excitation move (m); it runs time-optimally, then back.",
        low=0.001,
        high=1.0,
    ),
    ParameterSpec(
        "identify_duration",
        5.0,
        "s of the payload's free decay recorded after the excitation move.",
        low=0.5,
        high=120.0,
    ),
    ParameterSpec(
        "identify_source",
        "auto",
        "Sensor the mode is fitted on: 'payload' (payload/displacement), 'imu' (imu/data, the "
        "tool's horizontal acceleration), or 'auto' (payload, else imu, whichever first shows "
        "the mode above the noise).",
        choices=IDENTIFY_SOURCES,
    ),
    ParameterSpec(
        "identify_min_snr",
        3.0,
        "A fit counts only if its oscillation's RMS is this many times the residual's RMS.",
        low=1.0,
        high=1e6,
    ),
    ParameterSpec(
        "action_max_goals",
        2,
        "Goals of the optimize_trajectory action planned at once; one more is rejected (the "
        "node logs why). Fixed at start-up: the executor gets a thread per goal.",
        low=1,
        high=16,
    ),
    ParameterSpec(
        "weight_vibration",
        0.02,
        "Weight of the payload's residual in 'weighted': w_v log10(1 + residual / "
        "payload_residual_tolerance), the worst residual over the band (fitness model).",
        low=0.0,
        high=1e6,
    ),
    ParameterSpec(
        "payload_residual_tolerance",
        1e-8,
        "m: the residual below which 'weighted' stops trading acceleration for stillness.",
        low=1e-12,
        high=1.0,
    ),
    ParameterSpec(
        "weight_acceleration",
        1.0,
        "Weight of normalised peak |a| in 'weighted'.",
        low=0.0,
        high=1e6,
    ),
    ParameterSpec(
        "weight_jerk", 0.1, "Weight of normalised peak |j| in 'weighted'.", low=0.0, high=1e6
    ),
    ParameterSpec(
        "weight_duration",
        0.0,
        "Weight of duration / max_duration in 'weighted'.",
        low=0.0,
        high=1e6,
    ),
)

PARAMETER_BY_NAME: dict[str, ParameterSpec] = {spec.name: spec for spec in PARAMETERS}

#: Every parameter's unit, for the README's parameter table (scripts/parameter_table.py
#: regenerates it; test_parameter_table.py fails if a parameter has no entry here or the
#: README's table differs). "-" = dimensionless or a name.
UNITS: dict[str, str] = {
    "joint_names": "-",
    "position_min": "m, m, m, rad",
    "position_max": "m, m, m, rad",
    "max_velocity": "m/s, rad/s",
    "max_acceleration": "m/s², rad/s²",
    "max_jerk": "m/s³, rad/s³",
    "max_duration": "s",
    "motion": "-",
    "profile": "-",
    "shaper": "-",
    "optimizer": "-",
    "fitness": "-",
    "objective": "-",
    "sample_rate_hz": "Hz",
    "tool_offset": "m",
    "max_lateral_acceleration": "m/s²",
    "blend_policy": "-",
    "optimizer_particles": "-",
    "optimizer_iterations": "-",
    "rtppso_w_min": "-",
    "rtppso_w_max": "-",
    "rtppso_alpha": "-",
    "rtppso_beta": "-",
    "optimizer_seed_closed_form": "-",
    "optimizer_seed_baseline": "-",
    "optimizer_separable": "-",
    "sim_namespaces": "-",
    "trial_reset": "-",
    "trial_transport": "-",
    "sim_timeout": "s",
    "sim_settle_time": "s",
    "sim_filter_cutoff_hz": "Hz",
    "sim_search_radius": "fraction of range",
    "payload_frequency_hz": "Hz",
    "payload_damping_ratio": "-",
    "payload_frequency_band": "fraction of f",
    "identify_axis": "-",
    "identify_amplitude": "m",
    "identify_duration": "s",
    "identify_source": "-",
    "identify_min_snr": "-",
    "action_max_goals": "-",
    "weight_vibration": "per decade of residual",
    "payload_residual_tolerance": "m",
    "weight_acceleration": "-",
    "weight_jerk": "-",
    "weight_duration": "-",
}


@dataclass(frozen=True)
class PlannerConfig:
    """Validated planner settings. Units: m, rad, s. Arrays are in joint order X, Y, Z, Q."""

    joint_names: tuple[str, ...] = PARAMETER_BY_NAME["joint_names"].default
    position_min: tuple[float, ...] = PARAMETER_BY_NAME["position_min"].default
    position_max: tuple[float, ...] = PARAMETER_BY_NAME["position_max"].default
    max_velocity: tuple[float, ...] = PARAMETER_BY_NAME["max_velocity"].default
    max_acceleration: tuple[float, ...] = PARAMETER_BY_NAME["max_acceleration"].default
    max_jerk: tuple[float, ...] = PARAMETER_BY_NAME["max_jerk"].default
    max_duration: float = 3.0
    motion: str = "joint"
    profile: str = "shaped"
    optimizer: str = "rtppso"
    fitness: str = "model"
    objective: str = "weighted"
    sample_rate_hz: float = 100.0
    tool_offset: float = 0.05
    max_lateral_acceleration: float = 2.0
    blend_policy: str = "objective"
    optimizer_particles: int = 7
    optimizer_iterations: int = 9
    rtppso_w_min: float = 0.0
    rtppso_w_max: float = 1.0
    rtppso_alpha: float = 2.05
    rtppso_beta: float = 0.5
    weight_acceleration: float = 1.0
    weight_jerk: float = 0.1
    weight_duration: float = 0.0
    optimizer_seed_closed_form: bool = True
    optimizer_seed_baseline: bool = True
    optimizer_separable: bool = True
    sim_namespaces: tuple[str, ...] = ("/",)
    trial_reset: str = "reset"
    trial_transport: str = "record"
    sim_timeout: float = 5.0
    sim_settle_time: float = 1.0
    sim_filter_cutoff_hz: float = 20.0
    sim_search_radius: float = 0.05
    payload_frequency_hz: float = 4.0
    payload_damping_ratio: float = 0.02
    payload_frequency_band: float = 0.1
    action_max_goals: int = 2
    identify_axis: str = "x"
    identify_amplitude: float = 0.03
    identify_duration: float = 5.0
    identify_source: str = "auto"
    identify_min_snr: float = 3.0
    shaper: str = "optimized"
    weight_vibration: float = 0.02
    payload_residual_tolerance: float = 1e-8

    def values(self) -> dict[str, Any]:
        """The parameter values as a plain mapping (the inverse of :func:`build_config`)."""
        return {spec.name: getattr(self, spec.name) for spec in PARAMETERS}


PAPER_SETTINGS: dict[str, Any] = {
    "profile": "scurve",
    "objective": "peak_accel_normalized",
    "weight_vibration": 0.0,
}
"""The planner as issue 3 shipped it (the paper's jerk-limited S-curve searched for the least
normalised peak |a|, no payload term); the paper's tables and their tests ask for these
explicitly. objective 'peak_accel' is Eq. 27 as printed."""


def paper_config(values: Mapping[str, Any] | None = None) -> PlannerConfig:
    """build_config with PAPER_SETTINGS under ``values``."""
    return build_config({**PAPER_SETTINGS, **dict(values or {})})


def build_config(values: Mapping[str, Any] | None = None) -> PlannerConfig:
    """Validate ``values`` (parameter name -> value; missing ones take their defaults).

    Raises ConfigError naming the first bad parameter: unknown names, wrong types, values
    out of range, and inconsistent sets (position_min >= position_max, w_min > w_max).
    """
    values = dict(values or {})
    unknown = sorted(set(values) - set(PARAMETER_BY_NAME))
    if unknown:
        raise ConfigError(f"unknown parameter(s): {', '.join(unknown)}")
    checked = {
        spec.name: spec.check(values[spec.name]) if spec.name in values else spec.default
        for spec in PARAMETERS
    }
    for axis, (low, high) in enumerate(
        zip(checked["position_min"], checked["position_max"], strict=True)
    ):
        if not low < high:
            raise ConfigError(
                f"position_min[{axis}] = {low} must be below position_max[{axis}] = {high}"
            )
    if len(set(checked["joint_names"])) != JOINT_COUNT:
        raise ConfigError("parameter 'joint_names' must name four different joints")
    if checked["rtppso_w_min"] > checked["rtppso_w_max"]:
        raise ConfigError(
            f"rtppso_w_min = {checked['rtppso_w_min']} must not exceed "
            f"rtppso_w_max = {checked['rtppso_w_max']}"
        )
    if len(set(checked["sim_namespaces"])) != len(checked["sim_namespaces"]):
        raise ConfigError("parameter 'sim_namespaces' lists a namespace twice")
    return PlannerConfig(**checked)


def load_yaml_parameters(path: str | Path, node_name: str = "planner") -> dict[str, Any]:
    """Read the ``<node_name>: ros__parameters:`` block of a ROS 2 YAML parameter file (the key
    may be the plain name, /name, the /**/name wildcard of config/*.yaml, or /**)."""
    import yaml  # local: only the CLI and benches read YAML; the node gets parameters from rcl

    with open(path, encoding="utf-8") as stream:
        document = yaml.safe_load(stream) or {}
    for key in (node_name, "/" + node_name, "/**/" + node_name, "/**"):
        block = document.get(key)
        if isinstance(block, Mapping) and isinstance(block.get("ros__parameters"), Mapping):
            return dict(block["ros__parameters"])
    raise ConfigError(f"{path}: no '{node_name}: ros__parameters:' block")


def default_config_dir() -> Path:
    """The installed share/arm_traj_planner/config if there is one, else the source tree's."""
    try:
        from ament_index_python.packages import get_package_share_directory

        installed = Path(get_package_share_directory("arm_traj_planner")) / "config"
        if installed.is_dir():
            return installed
    except Exception:
        pass
    return Path(__file__).resolve().parent.parent / "config"
