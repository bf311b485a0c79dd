"""Tests of the PyBullet gantry physics core (sim_bridge.gantry_sim); no ROS needed.

Every test runs real physics; the references are generated here (quintic and trapezoid-velocity
moves) rather than taken from the planner, so the tests exercise the simulator alone.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Iterator
from dataclasses import dataclass

import numpy as np
import pybullet
import pytest

from sim_bridge.gantry_sim import (
    JOINT_LOWER_LIMITS,
    JOINT_UPPER_LIMITS,
    GantrySim,
    SimConfig,
    SimState,
    default_urdf_path,
    generate_urdf,
    payload_discretization,
)

START = (0.1, 0.1, 0.1, 0.0)
GOAL = (0.5, 0.4, 0.25, 1.5)
MOVE_DURATION_S = 2.0
GRAVITY = 9.81

# (position, velocity, acceleration) of the normalized path s(t) in [0, 1], per unit distance.
PathSample = tuple[float, float, float]
Path = Callable[[float], PathSample]


def quintic_path(duration: float) -> Path:
    """Rest-to-rest minimum-jerk path: zero velocity and acceleration at both ends."""

    def sample(t: float) -> PathSample:
        if t >= duration:
            return 1.0, 0.0, 0.0
        tau = max(t, 0.0) / duration
        s = tau**3 * (10.0 - 15.0 * tau + 6.0 * tau**2)
        ds = 30.0 * tau**2 * (1.0 - tau) ** 2 / duration
        dds = 60.0 * tau * (1.0 - 3.0 * tau + 2.0 * tau**2) / duration**2
        return s, ds, dds

    return sample


def trapezoid_path(duration: float, accel_time: float) -> Path:
    """Trapezoidal velocity: acceleration steps +A, 0, -A (harsh, infinite jerk)."""
    accel = 1.0 / (accel_time * (duration - accel_time))
    peak_velocity = accel * accel_time

    def sample(t: float) -> PathSample:
        if t <= 0.0:
            return 0.0, 0.0, 0.0
        if t >= duration:
            return 1.0, 0.0, 0.0
        if t < accel_time:
            return 0.5 * accel * t**2, accel * t, accel
        if t < duration - accel_time:
            return (
                0.5 * accel * accel_time**2 + peak_velocity * (t - accel_time),
                peak_velocity,
                0.0,
            )
        remaining = duration - t
        return 1.0 - 0.5 * accel * remaining**2, accel * remaining, -accel

    return sample


@dataclass
class MoveRecord:
    """Per-step samples of a move followed by a hold at the goal."""

    times: np.ndarray  # (n,) s
    tracking_errors: np.ndarray  # (n, 4) reference - measured, at the same instant
    payload_displacements: np.ndarray  # (n, 2) m
    states: list[SimState]
    final: SimState


def run_move(
    sim: GantrySim,
    path: Path,
    start: tuple[float, ...] = START,
    goal: tuple[float, ...] = GOAL,
    hold_s: float = 1.0,
    duration: float = MOVE_DURATION_S,
) -> MoveRecord:
    """Reset at ``start``, follow ``path`` to ``goal`` then hold for ``hold_s``.

    The reference handed to set_reference is sampled at ``state.time`` (the start of the step),
    and the tracking error is reference minus measurement at that same instant.
    """
    state = sim.reset(start)
    deltas = [g - s for s, g in zip(start, goal, strict=True)]
    times, errors, payload, states = [], [], [], []
    total = duration + hold_s
    while state.time < total - 1e-9:
        s, ds, dds = path(state.time)
        position = [p0 + d * s for p0, d in zip(start, deltas, strict=True)]
        times.append(state.time)
        errors.append([p - q for p, q in zip(position, state.positions, strict=True)])
        payload.append(state.payload_displacement)
        states.append(state)
        sim.set_reference(position, [d * ds for d in deltas], [d * dds for d in deltas])
        state = sim.step()
    return MoveRecord(np.array(times), np.array(errors), np.array(payload), states, state)


def residual_window(record: MoveRecord, after_s: float = MOVE_DURATION_S + 0.1) -> np.ndarray:
    """Payload displacement samples (n, 2) after the move has ended (m)."""
    return record.payload_displacements[record.times >= after_s]


def dominant_frequency_hz(signal: np.ndarray, rate_hz: float) -> float:
    """Frequency from the mean spacing of upward zero crossings (signal roughly zero-mean)."""
    centred = signal - signal.mean()
    crossings = np.nonzero((centred[:-1] < 0.0) & (centred[1:] >= 0.0))[0]
    assert len(crossings) >= 3, "too few oscillations to measure a frequency"
    return rate_hz / float(np.mean(np.diff(crossings)))


@pytest.fixture
def sim() -> Iterator[GantrySim]:
    with GantrySim(SimConfig(physics_rate_hz=1000.0)) as instance:
        yield instance


# ------------------------------------------------------------------------------ at rest


@pytest.mark.parametrize("q_angle", [0.0, 1.0, -2.5])
def test_imu_reads_plus_g_up_at_rest(sim: GantrySim, q_angle: float) -> None:
    sim.reset((0.3, 0.2, 0.15, q_angle))
    state = sim.state
    for _ in range(500):  # let the initial model-error transient die out (20 Hz servo)
        state = sim.step()
    assert state.imu_linear_acceleration[2] == pytest.approx(GRAVITY, abs=0.05)
    assert np.all(np.abs(state.imu_linear_acceleration[:2]) < 0.05)
    assert np.all(np.abs(state.tool_linear_acceleration_world) < 0.05)
    assert np.all(np.abs(state.imu_angular_velocity) < 1e-3)
    assert np.all(np.abs(state.payload_displacement) < 1e-6)
    assert np.all(np.abs(state.payload_acceleration) < 1e-3)
    # Tool frame = rotor frame: a pure rotation by Q about the vertical.
    expected = (0.0, 0.0, math.sin(q_angle / 2.0), math.cos(q_angle / 2.0))
    assert np.allclose(state.imu_orientation_xyzw, expected, atol=1e-6)


def test_rest_with_model_error_settles_with_small_static_offset(sim: GantrySim) -> None:
    """Gravity feed-forward is off by model_error, so Z sags/lifts a few tens of µm."""
    start = (0.3, 0.3, 0.15, 0.0)
    sim.reset(start)
    state = sim.state
    for _ in range(1000):
        state = sim.step()
    z_error = start[2] - state.positions[2]
    assert 1e-6 < abs(z_error) < 2e-4
    # Z carries carriage Z + rotor + tool + payload against gravity.
    cfg = sim.config
    hanging = cfg.carriage_z_mass_kg + cfg.rotor_q_mass_kg + cfg.tool_mass_kg + cfg.payload_mass_kg
    # In equilibrium the effort is the TRUE weight (model error only shifts the position).
    assert state.efforts[2] == pytest.approx(hanging * GRAVITY, rel=1e-3)


def test_joint_z_positive_moves_tool_up_and_tool_offset_follows_q() -> None:
    offset = 0.1
    with GantrySim(SimConfig(tool_offset_m=offset)) as arm:
        low = arm.reset((0.2, 0.3, 0.0, 0.0))
        high = arm.reset((0.2, 0.3, 0.3, 0.0))
        assert high.tool_position_world[2] - low.tool_position_world[2] == pytest.approx(0.3)
        # At Q = 0 the tool sits +offset along world x from the Q axis; at Q = pi/2 along +y.
        assert low.tool_position_world[0] == pytest.approx(0.2 + offset)
        assert low.tool_position_world[1] == pytest.approx(0.3)
        turned = arm.reset((0.2, 0.3, 0.0, math.pi / 2.0))
        # abs=1e-6: PyBullet's link frames carry float32 round-off (~3e-9 m).
        assert turned.tool_position_world[0] == pytest.approx(0.2, abs=1e-6)
        assert turned.tool_position_world[1] == pytest.approx(0.3 + offset, abs=1e-6)


def test_imu_frame_rotates_with_q(sim: GantrySim) -> None:
    """At Q = pi/2 the tool's +x is world +y, so a world +x acceleration reads on IMU -y."""
    record = run_move(
        sim,
        quintic_path(0.5),
        start=(0.1, 0.3, 0.15, math.pi / 2.0),
        goal=(0.3, 0.3, 0.15, math.pi / 2.0),
        hold_s=0.0,
        duration=0.5,
    )
    peak = max(record.states, key=lambda s: abs(s.tool_linear_acceleration_world[0]))
    world_ax = peak.tool_linear_acceleration_world[0]
    assert abs(world_ax) > 1.0  # the quintic peaks at 5.77 * 0.2 / 0.25 = 4.6 m/s^2
    assert peak.imu_linear_acceleration[1] == pytest.approx(-world_ax, rel=1e-4)
    # Q lags its setpoint by ~1 mrad while X accelerates (coupling through the tool offset), so
    # a little of world x leaks into IMU x.
    assert peak.imu_linear_acceleration[0] == pytest.approx(
        peak.tool_linear_acceleration_world[1], abs=0.01 * abs(world_ax)
    )
    assert peak.imu_linear_acceleration[2] == pytest.approx(
        peak.tool_linear_acceleration_world[2] + GRAVITY, abs=1e-6
    )


def test_tool_acceleration_is_measured_not_copied_from_reference(sim: GantrySim) -> None:
    """The tool acceleration must integrate back to the measured velocity."""
    record = run_move(sim, quintic_path(1.0), duration=1.0, hold_s=0.0)
    dt = sim.time_step_s
    velocities = np.array([s.tool_linear_velocity_world for s in record.states])
    accelerations = np.array([s.tool_linear_acceleration_world for s in record.states])
    assert np.allclose(velocities[1:] - velocities[:-1], accelerations[1:] * dt, atol=1e-12)
    # The Q rotation adds a centripetal component the joint-space reference knows nothing of.
    assert np.max(np.abs(accelerations)) > 0.5


# ------------------------------------------------------------------------------ tracking


@pytest.mark.parametrize("rate_hz", [240.0, 1000.0])
def test_smooth_move_tracks_reference_and_reaches_goal(rate_hz: float) -> None:
    with GantrySim(SimConfig(physics_rate_hz=rate_hz)) as arm:
        record = run_move(arm, quintic_path(MOVE_DURATION_S), hold_s=0.5)
    final_error = np.array(GOAL) - record.final.positions
    # Measured ~4e-5 m on Z (gravity feed-forward 10 % off) and ~1e-4 rad on Q (payload).
    assert np.all(np.abs(final_error[:3]) < 0.5e-3)
    assert abs(final_error[3]) < 5e-3
    assert np.all(np.abs(record.final.velocities) < 1e-2)
    moving = record.times < MOVE_DURATION_S
    rms = np.sqrt(np.mean(record.tracking_errors[moving] ** 2, axis=0))
    # Measured RMS at 1 kHz ~5e-6..5e-5 m, 240 Hz ~1e-5..5e-5 m; Q ~1e-4 rad.
    assert np.all(rms > 1e-7), f"tracking is suspiciously perfect: {rms}"
    assert np.all(rms[:3] < 2e-4), f"linear RMS tracking error too large: {rms}"
    assert rms[3] < 1e-3, f"Q RMS tracking error too large: {rms}"


def test_model_error_degrades_tracking() -> None:
    rms = {}
    for model_error in (0.0, 0.3):
        cfg = SimConfig(model_error=model_error, payload_mass_kg=0.0)
        with GantrySim(cfg) as arm:
            record = run_move(arm, quintic_path(MOVE_DURATION_S), hold_s=0.0)
        rms[model_error] = np.sqrt(np.mean(record.tracking_errors**2, axis=0))
    assert np.all(rms[0.3][:3] > 1.5 * rms[0.0][:3]), rms


def test_efforts_saturate_at_limits(sim: GantrySim) -> None:
    sim.reset(START)
    sim.set_reference((0.6, 0.6, 0.3, math.pi), (0.0,) * 4, (0.0,) * 4)  # huge step
    state = sim.step()
    assert np.allclose(np.abs(state.efforts), sim.config.effort_limits)


# ------------------------------------------------------------------------------ payload


def test_payload_discretization_matches_free_response() -> None:
    frequency, damping, dt = 4.0, 0.02, 1e-3
    transition, _ = payload_discretization(frequency, damping, dt)
    omega = 2.0 * math.pi * frequency
    omega_d = omega * math.sqrt(1.0 - damping**2)
    x = np.array([1.0, 0.0])
    steps = 1234
    x = np.linalg.matrix_power(transition, steps) @ x
    t = steps * dt
    envelope = math.exp(-damping * omega * t)
    expected = envelope * (
        math.cos(omega_d * t) + damping * omega / omega_d * math.sin(omega_d * t)
    )
    assert x[0] == pytest.approx(expected, abs=1e-9)


def test_payload_frequency_sets_residual_oscillation() -> None:
    harsh = trapezoid_path(MOVE_DURATION_S, accel_time=0.3)
    amplitudes = {}
    for frequency in (2.0, 8.0):
        with GantrySim(SimConfig(payload_frequency_hz=frequency)) as arm:
            record = run_move(arm, harsh, hold_s=1.5)
        residual = residual_window(record)
        measured = dominant_frequency_hz(residual[:, 0], arm.config.physics_rate_hz)
        assert measured == pytest.approx(frequency, rel=0.05)
        amplitudes[frequency] = float(np.max(np.linalg.norm(residual, axis=1)))
    # Same excitation, stiffer spring: the 8 Hz residual is far smaller (~1/w^2 scaling).
    assert amplitudes[2.0] > 4.0 * amplitudes[8.0], amplitudes


def test_harsh_move_leaves_more_payload_vibration_than_gentle(sim: GantrySim) -> None:
    gentle = residual_window(run_move(sim, quintic_path(MOVE_DURATION_S)))
    harsh = residual_window(run_move(sim, trapezoid_path(MOVE_DURATION_S, accel_time=0.3)))
    gentle_amplitude = float(np.max(np.linalg.norm(gentle, axis=1)))
    harsh_amplitude = float(np.max(np.linalg.norm(harsh, axis=1)))
    assert harsh_amplitude > 3.0 * gentle_amplitude, (harsh_amplitude, gentle_amplitude)
    assert gentle_amplitude > 1e-6  # even a smooth move excites the vial a little


def test_payload_reaction_feeds_back_on_the_arm() -> None:
    """With a payload the servo sees its oscillating reaction after the move; without, nothing."""
    harsh = trapezoid_path(MOVE_DURATION_S, accel_time=0.3)
    residual_error = {}
    for mass in (0.0, 0.2):
        with GantrySim(SimConfig(payload_mass_kg=mass)) as arm:
            record = run_move(arm, harsh, hold_s=1.0)
        settled = record.times > MOVE_DURATION_S + 0.3  # servo transient gone (20 Hz)
        errors = record.tracking_errors[settled]
        residual_error[mass] = float(np.std(errors[:, 3]))  # Q: payload force x tool offset
    assert residual_error[0.2] > 10.0 * residual_error[0.0] + 1e-9, residual_error


# Non-default frequencies so a reaction force using the wrong stiffness shows up.
@pytest.mark.parametrize(("rate_hz", "payload_hz"), [(240.0, 3.0), (1000.0, 6.0)])
def test_free_coast_conserves_momentum_with_sloshing_payload(
    rate_hz: float, payload_hz: float
) -> None:
    """Servo gains zero, perfect model: after a push the X axis coasts with the vial sloshing.

    Arm + payload horizontal momentum must then be constant. That only holds if the reaction
    force has the right sign and stiffness, no hidden link damping or velocity motor acts, and
    the model's inertias are the URDF's (the push is computed-torque feed-forward).
    """
    cfg = SimConfig(
        physics_rate_hz=rate_hz,
        kp=(0.0,) * 4,
        kd=(0.0,) * 4,
        model_error=0.0,
        tool_offset_m=0.0,  # payload force through the Q axis: no torque on Q
        payload_mass_kg=0.2,
        payload_frequency_hz=payload_hz,
    )
    carried_by_x = (
        cfg.carriage_x_mass_kg
        + cfg.carriage_y_mass_kg
        + cfg.carriage_z_mass_kg
        + cfg.rotor_q_mass_kg
        + cfg.tool_mass_kg
    )
    push_acceleration, push_s, coast_s = 3.0, 0.1, 0.5
    momenta, payload_momenta = [], []
    with GantrySim(cfg) as arm:
        state = arm.reset((0.1, 0.3, 0.15, 0.0))
        hold = state.positions.copy()
        while state.time < push_s + coast_s - 1e-9:
            acceleration = push_acceleration if state.time < push_s else 0.0
            arm.set_reference(hold, (0.0,) * 4, (acceleration, 0.0, 0.0, 0.0))
            state = arm.step()
            if state.time > push_s + 1e-9:
                payload_velocity = state.tool_linear_velocity_world[0] + state.payload_velocity[0]
                momenta.append(
                    carried_by_x * state.velocities[0] + cfg.payload_mass_kg * payload_velocity
                )
                payload_momenta.append(cfg.payload_mass_kg * state.payload_velocity[0])
    momenta_array = np.array(momenta)
    swing = float(np.max(np.abs(payload_momenta)))
    assert swing > 0.01  # the vial really sloshes (~0.04 kg m/s)
    # The push gave the arm M * a * t of momentum (payload unmodelled, so slightly less speed).
    assert momenta_array.mean() == pytest.approx(
        carried_by_x * push_acceleration * push_s, rel=0.01
    )
    # Measured drift: 2e-6 kg m/s at 1 kHz, 4e-5 at 240 Hz; a wrong-sign reaction gives ~2 swing.
    assert np.ptp(momenta_array) < 0.01 * swing


def test_payload_acceleration_is_derivative_of_its_velocity() -> None:
    with GantrySim(SimConfig(payload_frequency_hz=3.0)) as sim:
        record = run_move(sim, trapezoid_path(1.0, accel_time=0.3), duration=1.0, hold_s=0.5)
    velocities = np.array([s.payload_velocity for s in record.states])
    accelerations = np.array([s.payload_acceleration for s in record.states])
    finite_difference = np.diff(velocities, axis=0) * sim.config.physics_rate_hz
    # End-of-step acceleration vs step-average: differ by O(w dt) of the swing, plus the jumps
    # at the trapezoid's acceleration steps.
    smooth = np.all(np.abs(np.diff(accelerations, axis=0)) < 0.5, axis=1)
    mismatch = np.abs(finite_difference - accelerations[1:])[smooth]
    assert np.max(mismatch) < 0.05 * np.max(np.abs(accelerations))


def test_loaded_inertias_are_the_urdf_ones(sim: GantrySim) -> None:
    """PyBullet ignores URDF inertias unless URDF_USE_INERTIA_FROM_FILE is passed."""
    cfg = sim.config
    # rotor_q: solid cylinder r = 0.03 m, length 0.04 m, spinning about z.
    expected_rotor_izz = cfg.rotor_q_mass_kg * 0.03**2 / 2.0
    masses = []
    for link in range(5):
        info = pybullet.getDynamicsInfo(sim.body_id, link, physicsClientId=sim.physics_client_id)
        masses.append(info[0])
        if link == 3:
            assert info[2][2] == pytest.approx(expected_rotor_izz, rel=1e-6)
        if link == 0:  # the X bridge: 0.8 m long beam along y
            assert info[2][0] == pytest.approx(cfg.carriage_x_mass_kg * (0.8**2 + 0.08**2) / 12)
    assert masses == pytest.approx(
        [
            cfg.carriage_x_mass_kg,
            cfg.carriage_y_mass_kg,
            cfg.carriage_z_mass_kg,
            cfg.rotor_q_mass_kg,
            cfg.tool_mass_kg,
        ]
    )


# ------------------------------------------------------------------------------ infrastructure


def test_both_rates_hold_and_step_time() -> None:
    for rate in (240.0, 1000.0):
        with GantrySim(SimConfig(physics_rate_hz=rate)) as arm:
            arm.reset(START)
            for _ in range(int(rate)):
                state = arm.step()
            assert state.time == pytest.approx(1.0)
            assert np.allclose(state.positions, START, atol=1e-4)


def test_two_instances_do_not_interfere() -> None:
    path = quintic_path(1.0)
    with GantrySim(SimConfig()) as alone:
        reference = run_move(alone, path, duration=1.0, hold_s=0.2)
    with GantrySim(SimConfig()) as first, GantrySim(SimConfig(physics_rate_hz=240.0)) as second:
        assert first.physics_client_id != second.physics_client_id
        first.reset(START)
        second.reset((0.5, 0.5, 0.2, -1.0))
        second.set_reference((0.3, 0.1, 0.0, 1.0), (0.0,) * 4, (0.0,) * 4)
        deltas = [g - s for s, g in zip(START, GOAL, strict=True)]
        state = first.state
        while state.time < 1.2 - 1e-9:
            s, ds, dds = path(state.time)
            first.set_reference(
                [p + d * s for p, d in zip(START, deltas, strict=True)],
                [d * ds for d in deltas],
                [d * dds for d in deltas],
            )
            second.step()  # interleaved: must not perturb `first`
            state = first.step()
    assert np.array_equal(state.positions, reference.final.positions)
    assert np.array_equal(state.payload_displacement, reference.final.payload_displacement)


def test_reset_is_repeatable_and_clears_state(sim: GantrySim) -> None:
    path = trapezoid_path(1.0, accel_time=0.3)
    first = run_move(sim, path, duration=1.0, hold_s=0.2)
    second = run_move(sim, path, duration=1.0, hold_s=0.2)
    assert np.array_equal(first.final.positions, second.final.positions)
    assert np.array_equal(first.final.payload_displacement, second.final.payload_displacement)
    assert np.any(first.final.payload_displacement != 0.0)
    for target in ((0.0, 0.0, 0.0, 0.0), (0.6, 0.6, 0.3, math.pi), (0.2, 0.4, 0.1, -1.0)):
        state = sim.reset(target)
        assert state.time == 0.0
        assert np.allclose(state.positions, target)
        assert np.all(state.velocities == 0.0)
        assert np.all(state.payload_displacement == 0.0)
        assert np.all(state.payload_velocity == 0.0)
        assert np.allclose(state.imu_linear_acceleration, (0.0, 0.0, GRAVITY))
        # Gravity and solver settings survive resetSimulation: one step at rest barely moves.
        state = sim.step()
        assert np.allclose(state.positions, target, atol=1e-5)
        assert state.time == pytest.approx(sim.time_step_s)


@pytest.mark.parametrize(
    ("field_name", "value"),
    [
        ("physics_rate_hz", 0.0),
        ("physics_rate_hz", float("nan")),
        ("tool_offset_m", -0.01),
        ("carriage_x_mass_kg", 0.0),
        ("carriage_z_mass_kg", -2.0),
        ("tool_mass_kg", float("inf")),
        ("payload_mass_kg", -0.05),
        ("payload_frequency_hz", 0.0),
        ("payload_frequency_hz", 500.0),
        ("payload_damping_ratio", -0.1),
        ("model_error", -1.0),
        ("gravity", -9.81),
        ("kp", (1.0, 2.0, 3.0)),
        ("kp", (-1.0, 1.0, 1.0, 1.0)),
        ("kd", (0.0, 0.0, float("nan"), 0.0)),
        ("effort_limits", (100.0, 100.0, 0.0, 1.0)),
    ],
)
def test_bad_config_raises_naming_field(field_name: str, value: object) -> None:
    with pytest.raises(ValueError, match=field_name):
        SimConfig(**{field_name: value})  # type: ignore[arg-type]


def test_gains_unstable_at_low_rate_are_rejected() -> None:
    stiff_kd = (600.0,) * 4  # kd * dt = 2.5 at 240 Hz
    SimConfig(physics_rate_hz=1000.0, kd=stiff_kd)  # fine at 1 kHz
    with pytest.raises(ValueError, match="kd"):
        SimConfig(physics_rate_hz=240.0, kd=stiff_kd)
    with pytest.raises(ValueError, match="kp"):
        SimConfig(physics_rate_hz=240.0, kp=(2.0e5,) * 4)


def test_config_accepts_lists_and_stays_hashable() -> None:
    cfg = SimConfig(kp=[100.0, 100.0, 100.0, 100.0])  # type: ignore[arg-type]
    assert cfg.kp == (100.0, 100.0, 100.0, 100.0)
    hash(cfg)


@pytest.mark.parametrize(
    ("positions", "pattern"),
    [
        ((0.1, 0.1, 0.4, 0.0), r"positions\[2\].*joint_z"),
        ((-0.01, 0.1, 0.1, 0.0), r"positions\[0\].*joint_x"),
        ((0.1, 0.1, 0.1, 3.5), r"positions\[3\].*joint_q"),
        ((0.1, 0.1, 0.1), "positions"),
        ((0.1, float("nan"), 0.1, 0.0), "positions"),
    ],
)
def test_bad_reset_positions_raise(sim: GantrySim, positions: tuple, pattern: str) -> None:
    with pytest.raises(ValueError, match=pattern):
        sim.reset(positions)


def test_bad_reference_raises(sim: GantrySim) -> None:
    zeros = (0.0,) * 4
    with pytest.raises(ValueError, match=r"position\[1\]"):
        sim.set_reference((0.1, 0.7, 0.1, 0.0), zeros, zeros)
    with pytest.raises(ValueError, match="velocity"):
        sim.set_reference(START, (0.0, 0.0, float("inf"), 0.0), zeros)
    with pytest.raises(ValueError, match="acceleration"):
        sim.set_reference(START, zeros, (0.0, 0.0))


def test_closed_sim_refuses_to_step() -> None:
    arm = GantrySim(SimConfig(physics_rate_hz=240.0))
    arm.close()
    arm.close()  # idempotent
    with pytest.raises(RuntimeError, match="closed"):
        arm.step()


def test_limits_constants_match_urdf() -> None:
    urdf = generate_urdf()
    for name, lower, upper in zip(
        ("joint_x", "joint_y", "joint_z", "joint_q"),
        JOINT_LOWER_LIMITS,
        JOINT_UPPER_LIMITS,
        strict=True,
    ):
        assert f'<joint name="{name}"' in urdf
        assert f'lower="{lower:.9g}" upper="{upper:.9g}"' in urdf


def test_checked_in_urdf_is_the_default_rendering() -> None:
    path = default_urdf_path()
    assert os.path.isfile(path), "run `python -m sim_bridge.gantry_sim` to write it"
    with open(path, encoding="utf-8") as urdf_file:
        assert urdf_file.read() == generate_urdf(SimConfig())


# ------------------------------------------------------------------------------ speed paths


def quintic_table(rate_hz: float, duration: float, hold_s: float) -> tuple[np.ndarray, ...]:
    """(S, 4) position, velocity, acceleration references of START -> GOAL, then a hold."""
    path = quintic_path(duration)
    deltas = np.subtract(GOAL, START)
    samples = np.array([path(k / rate_hz) for k in range(round((duration + hold_s) * rate_hz))])
    return (
        np.add(START, samples[:, :1] * deltas),
        samples[:, 1:2] * deltas,
        samples[:, 2:3] * deltas,
    )


@pytest.mark.parametrize("rate", [240.0, 1000.0])
def test_run_is_stepping_bit_for_bit(rate: float) -> None:
    """GantrySim.run (a whole trial) against set_reference + step and the SimState fields."""
    positions, velocities, accelerations = quintic_table(rate, 1.0, 0.5)
    every = (5, 2, 4)
    with GantrySim(SimConfig(physics_rate_hz=rate)) as arm:
        arm.reset(START)
        stepped: dict[str, list[np.ndarray]] = {"joint": [], "imu": [], "payload": []}
        for k in range(positions.shape[0]):
            arm.set_reference(positions[k], velocities[k], accelerations[k])
            state = arm.step()
            last = k + 1 == positions.shape[0]
            if last or (k + 1) % every[0] == 0:
                stepped["joint"].append(
                    np.concatenate([[k + 1], state.positions, state.velocities, state.efforts])
                )
            if last or (k + 1) % every[1] == 0:
                stepped["imu"].append(
                    np.concatenate(
                        [
                            [k + 1],
                            state.imu_orientation_xyzw,
                            state.imu_angular_velocity,
                            state.imu_linear_acceleration,
                        ]
                    )
                )
            if last or (k + 1) % every[2] == 0:
                stepped["payload"].append(np.concatenate([[k + 1], state.payload_displacement]))
        end = arm.state
        arm.reset(START)
        calls: list[tuple[int, bool]] = []
        run = arm.run(
            positions, velocities, accelerations, every, lambda s, last: calls.append((s, last))
        )
        assert np.array_equal(arm.state.positions, end.positions)
    assert calls[-1] == (positions.shape[0], True) and len(calls) == positions.shape[0]
    joint = np.column_stack(
        [run.joint_steps, run.joint_positions, run.joint_velocities, run.joint_efforts]
    )
    imu = np.column_stack(
        [
            run.imu_steps,
            run.imu_orientation_xyzw,
            run.imu_angular_velocity,
            run.imu_linear_acceleration,
        ]
    )
    payload = np.column_stack([run.payload_steps, run.payload_displacement])
    assert np.array_equal(joint, np.array(stepped["joint"]))
    assert np.array_equal(imu, np.array(stepped["imu"]))
    assert np.array_equal(payload, np.array(stepped["payload"]))
    assert np.any(run.payload_displacement != 0.0)


def test_run_refuses_bad_tables(sim: GantrySim) -> None:
    positions, velocities, accelerations = quintic_table(240.0, 0.2, 0.0)
    outside = positions.copy()
    outside[7, 2] = 0.35
    with pytest.raises(ValueError, match=r"row 7.*joint_z"):
        sim.run(outside, velocities, accelerations, (1, 1, 1))
    broken = velocities.copy()
    broken[3, 1] = np.nan
    with pytest.raises(ValueError, match="velocities must be finite, row 3"):
        sim.run(positions, broken, accelerations, (1, 1, 1))
    with pytest.raises(ValueError, match="same shape"):
        sim.run(positions, velocities[:-1], accelerations, (1, 1, 1))
    with pytest.raises(ValueError, match=r"\(S, 4\)"):
        sim.run(positions[:, :3], velocities, accelerations, (1, 1, 1))
    with pytest.raises(ValueError, match="every"):
        sim.run(positions, velocities, accelerations, (1, 0, 1))


def test_reset_after_the_limits_is_a_fresh_instance() -> None:
    """reset() restores the joint state only (no world rebuild): a run after a reset that
    follows a run driven hard into the joint limits is bit-identical to a fresh instance's."""
    positions, velocities, accelerations = quintic_table(240.0, 1.0, 0.3)
    with GantrySim(SimConfig(physics_rate_hz=240.0)) as fresh:
        fresh.reset(START)
        expected = fresh.run(positions, velocities, accelerations, (1, 1, 1))
    with GantrySim(SimConfig(physics_rate_hz=240.0)) as used:
        corner = (0.0, 0.0, 0.0, -math.pi)
        used.reset(corner)
        for _ in range(300):  # drive into the lower limits with saturated efforts
            used.set_reference(corner, (-5.0,) * 4, (-50.0,) * 4)
            used.step()
        used.reset(START)
        again = used.run(positions, velocities, accelerations, (1, 1, 1))
    for name in ("joint_positions", "joint_velocities", "imu_linear_acceleration"):
        assert np.array_equal(getattr(expected, name), getattr(again, name)), name


def test_reference_fast_path_takes_arrays_and_refuses_nan(sim: GantrySim) -> None:
    zeros = np.zeros(4)
    sim.set_reference(np.array(START), zeros, zeros)  # numpy rows, as the node passes them
    with pytest.raises(ValueError, match="acceleration"):
        sim.set_reference(START, zeros, (0.0, float("nan"), 0.0, 0.0))
    with pytest.raises(ValueError, match="position"):
        sim.set_reference((0.1, float("nan"), 0.1, 0.0), zeros, zeros)
    with pytest.raises(ValueError, match="velocity"):
        sim.set_reference(START, "abcd", zeros)
