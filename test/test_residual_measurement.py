"""The measured residual vibration is the free oscillation's exact amplitude, whatever the
sensor's rate (issue 9: at the trials' ~60 Hz the largest sample read a 4 Hz residual 3-6 %
low)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from arm_traj_planner.measurement import residual_vibration

END_S = 3.0


def free_decay(times: np.ndarray, frequency: float, zeta: float, phase: float) -> np.ndarray:
    """(N, 2) displacement: zero during the move, an elliptical free decay after END_S."""
    omega = 2 * math.pi * frequency
    tau = np.clip(times - END_S, 0.0, None)
    envelope = np.exp(-zeta * omega * tau)
    damped = omega * math.sqrt(1 - zeta**2)
    x = 40e-6 * envelope * np.cos(damped * tau + phase)
    y = 15e-6 * envelope * np.sin(damped * tau + phase)
    return np.where((times > END_S)[:, None], np.column_stack([x, y]), 0.0)


@pytest.mark.parametrize("phase", [0.0, 0.7, 1.9, 2.6])
@pytest.mark.parametrize("rate_hz", [1000.0 / 17.0, 60.0, 120.0])
def test_the_fit_gives_the_exact_peak_at_any_rate(rate_hz, phase):
    times = np.arange(0.0, END_S + 1.0, 1.0 / rate_hz) + 0.3 / rate_hz
    dense = np.linspace(END_S, END_S + 1.0, 200_001)
    exact = float(np.max(np.linalg.norm(free_decay(dense, 4.0, 0.02, phase), axis=1)))
    measured = residual_vibration(times, free_decay(times, 4.0, 0.02, phase), END_S)
    assert measured == pytest.approx(exact, rel=1e-4)


def test_the_largest_sample_reads_low_where_the_fit_does_not():
    rate_hz = 1000.0 / 17.0  # the 1 kHz sim's trial payload rate
    errors = []
    for phase in np.linspace(0.0, math.pi, 13):
        times = np.arange(0.0, END_S + 1.0, 1.0 / rate_hz)
        dense = np.linspace(END_S, END_S + 1.0, 200_001)
        exact = float(np.max(np.linalg.norm(free_decay(dense, 4.0, 0.02, phase), axis=1)))
        signal = free_decay(times, 4.0, 0.02, phase)
        largest = float(np.max(np.linalg.norm(signal[times > END_S], axis=1)))
        errors.append(
            (largest / exact - 1.0, residual_vibration(times, signal, END_S) / exact - 1.0)
        )
    sample_errors, fit_errors = np.array(errors).T
    assert np.min(sample_errors) < -0.02  # the old reading: percent low at some phases
    assert np.max(np.abs(fit_errors)) < 1e-4


def test_noise_on_the_sensor_does_not_inflate_the_fitted_residual():
    rng = np.random.default_rng(7)
    times = np.arange(0.0, END_S + 1.0, 1.0 / 60.0)
    clean = free_decay(times, 4.0, 0.02, 0.4)
    exact = residual_vibration(times, clean, END_S)
    for _ in range(5):
        noisy = clean + rng.normal(0.0, 2e-6, clean.shape)  # 5 % of the larger amplitude
        assert residual_vibration(times, noisy, END_S) == pytest.approx(exact, rel=0.05)


def test_without_a_clean_decay_it_is_the_largest_sample():
    times = np.arange(0.0, END_S + 1.0, 1.0 / 60.0)
    rng = np.random.default_rng(3)
    noise = np.where((times > END_S)[:, None], rng.normal(0.0, 1e-6, (times.size, 2)), 0.0)
    largest = float(np.max(np.linalg.norm(noise[times > END_S], axis=1)))
    assert residual_vibration(times, noise, END_S) == largest
    assert residual_vibration(times, np.zeros((times.size, 2)), END_S) == 0.0
    assert residual_vibration(times[times <= END_S], noise[times <= END_S], END_S) == 0.0


def test_on_the_simulated_arm_the_trial_rate_no_longer_matters():
    """The default move's least-peak-acceleration plan on the 240 Hz sim: its payload recorded
    at every step and at the trial's 60 Hz gives the same residual (the largest sample did
    not)."""
    from arm_traj_planner import config as cfg
    from arm_traj_planner.planner import PlanRequest, plan
    from sim_bridge.gantry_sim import GantrySim, SimConfig

    start, goal = (0.1, 0.1, 0.05, 0.0), (0.4, 0.3, 0.15, 1.5708)
    result = plan(PlanRequest(start=start, goal=goal, optimizer="analytic"), cfg.paper_config())
    rate = 240.0
    sim = GantrySim(SimConfig(physics_rate_hz=rate))
    sim.reset(start)
    for _ in range(round(0.25 * rate)):  # as the sim node's reset: the servo takes the weight
        sim.set_reference(list(start), [0.0] * 4, [0.0] * 4)
        sim.step()
    times = np.arange(1, round((result.duration + 1.0) * rate) + 1) / rate
    positions, velocities, accelerations = result.trajectory.at_time(times)
    moving = times < result.duration
    displacement = []
    for k in range(times.size):
        if moving[k]:
            sim.set_reference(
                positions[k].tolist(), velocities[k].tolist(), accelerations[k].tolist()
            )
        else:
            sim.set_reference(list(goal), [0.0] * 4, [0.0] * 4)
        displacement.append(sim.step().payload_displacement.copy())
    sim.close()
    displacement = np.asarray(displacement)
    every_step = residual_vibration(times, displacement, result.duration)
    trial_rate = residual_vibration(times[3::4], displacement[3::4], result.duration)
    assert trial_rate == pytest.approx(every_step, rel=1e-3)
    after = times[3::4] > result.duration
    largest = float(np.max(np.linalg.norm(displacement[3::4][after], axis=1)))
    assert largest < 0.99 * every_step  # the samples at 60 Hz missed the peak
