"""Slosh-mode identification on synthetic free decays (no ROS): the core of identify_payload."""

from __future__ import annotations

import math

import numpy as np
import pytest

from arm_traj_planner.decay_fit import (
    FitError,
    fit_damped_sinusoid,
    log_decrement_rate,
    spectral_peak,
)
from arm_traj_planner.identification import IdentificationError, identify_mode


def decay(times, frequency, zeta, amplitudes=(5e-3, 1e-3), phase=0.4, offset=(2e-4, -1e-4)):
    omega = 2 * math.pi * frequency
    sigma, damped = zeta * omega, omega * math.sqrt(1 - zeta**2)
    envelope = np.exp(-sigma * (times - times[0]))[:, None]
    phases = damped * (times - times[0])[:, None] + phase + np.array([0.0, 1.2])
    return envelope * np.asarray(amplitudes) * np.cos(phases) + np.asarray(offset)


@pytest.mark.parametrize(("frequency", "zeta"), [(4.0, 0.02), (2.5, 0.05), (7.0, 0.01)])
@pytest.mark.parametrize("seed", [1, 2, 3])
def test_noisy_decay_gives_the_mode(frequency, zeta, seed):
    rng = np.random.default_rng(seed)
    times = np.arange(0.0, 5.0, 1.0 / 60.0) + 12.3
    clean = decay(times, frequency, zeta)
    noisy = clean + rng.normal(0.0, 2e-4, clean.shape)  # 4 % of the start amplitude
    fit = fit_damped_sinusoid(times, noisy)
    assert fit.frequency_hz == pytest.approx(frequency, rel=0.005)
    assert fit.damping_ratio == pytest.approx(zeta, rel=0.15)
    assert fit.amplitude[0] == pytest.approx(5e-3, rel=0.05)
    assert fit.offset == pytest.approx([2e-4, -1e-4], abs=5e-5)
    assert fit.residual_rms == pytest.approx(2e-4, rel=0.15)  # what is left is the noise
    assert 0.8 < fit.r_squared < 1.0 and fit.snr > 3.0
    assert fit.samples == times.size


def test_a_clean_decay_is_fitted_exactly():
    times = np.arange(0.0, 3.0, 1.0 / 120.0)
    fit = fit_damped_sinusoid(times, decay(times, 3.3, 0.03))
    assert fit.frequency_hz == pytest.approx(3.3, rel=1e-8)
    assert fit.damping_ratio == pytest.approx(0.03, rel=1e-6)
    assert fit.r_squared == pytest.approx(1.0, abs=1e-12)
    dense = np.linspace(0.0, 3.0, 5001)
    np.testing.assert_allclose(fit(dense), decay(dense, 3.3, 0.03), atol=1e-10)


def test_the_initial_guesses_are_close_before_the_least_squares():
    rng = np.random.default_rng(5)
    times = np.arange(0.0, 5.0, 1.0 / 60.0)
    noisy = decay(times, 4.0, 0.02) + rng.normal(0.0, 2e-4, (times.size, 2))
    frequency = spectral_peak(times, noisy, 0.5, 25.0)
    assert frequency == pytest.approx(4.0, abs=0.1)
    sigma = log_decrement_rate(times, noisy[:, 0], frequency)
    assert sigma == pytest.approx(0.02 * 2 * math.pi * 4.0, rel=0.3)


def test_noise_alone_is_refused_as_below_the_noise():
    rng = np.random.default_rng(9)
    times = np.arange(0.0, 5.0, 1.0 / 120.0)
    with pytest.raises(IdentificationError, match="below the noise"):
        identify_mode(times, rng.normal(0.0, 1e-3, (times.size, 2)), 0.0, "imu")


def test_identify_uses_only_the_free_decay_and_names_its_source():
    rng = np.random.default_rng(11)
    times = np.arange(0.0, 6.0, 1.0 / 100.0)
    signal = np.where(
        (times >= 1.0)[:, None],
        decay(np.clip(times, 1.0, None), 2.5, 0.05, amplitudes=(1e-3, 0.0), offset=(0.0, 0.0)),
        0.02 * np.sin(9.0 * times)[:, None],  # the excitation move: not the mode
    )
    signal = signal + rng.normal(0.0, 2e-5, signal.shape)
    found = identify_mode(times, signal, decay_start=1.0, source="payload")
    assert found.source == "payload" and found.decay_start == pytest.approx(1.0)
    assert found.fit.frequency_hz == pytest.approx(2.5, rel=0.005)
    assert found.fit.damping_ratio == pytest.approx(0.05, rel=0.1)


@pytest.mark.parametrize(
    ("times", "signal", "words"),
    [
        (np.arange(5.0), np.ones(5), "samples"),
        (np.arange(50.0), np.ones(50), "constant"),
        (np.r_[0.0, np.arange(49.0)], np.sin(np.arange(50.0)), "increase"),
        (np.arange(50.0), np.r_[np.nan, np.sin(np.arange(49.0))], "non-finite"),
    ],
)
def test_bad_recordings_get_a_clear_error(times, signal, words):
    with pytest.raises(FitError, match=words):
        fit_damped_sinusoid(times, signal)


# -- the procedure: options, excitation, the source fallback ----------------------------------


def _recording(payload=None, imu=None, times=None):
    from arm_traj_planner.identification import SensorRecording

    times = np.arange(0.0, 6.0, 1.0 / 100.0) if times is None else times
    n = times.size
    level = np.tile([0.0, 0.0, 0.0, 1.0], (n, 1))  # IMU frame = world
    force = np.tile([0.0, 0.0, 9.81], (n, 1))
    if imu is not None:
        force[:, :2] += imu
    return SensorRecording(
        payload_times=times if payload is not None else np.zeros(0),
        payload_displacement=payload if payload is not None else np.zeros((0, 2)),
        imu_times=times,
        imu_orientation_xyzw=level,
        imu_linear_acceleration=force,
    )


def test_auto_takes_the_payload_sensor_when_it_shows_the_mode():
    from arm_traj_planner.identification import identify_recording

    times = np.arange(0.0, 6.0, 1.0 / 100.0)
    rng = np.random.default_rng(2)
    payload = decay(times, 4.0, 0.02) + rng.normal(0.0, 1e-4, (times.size, 2))
    imu = 1e-3 * rng.normal(size=(times.size, 2))  # noise only
    found = identify_recording(_recording(payload, imu, times), 1.0, 6.0, "auto")
    assert found.source == "payload"
    assert found.fit.frequency_hz == pytest.approx(4.0, rel=0.01)


def test_auto_falls_back_to_the_imu_when_the_payload_is_flat_or_missing():
    from arm_traj_planner.identification import identify_recording

    times = np.arange(0.0, 6.0, 1.0 / 100.0)
    rng = np.random.default_rng(4)
    imu = decay(times, 2.5, 0.05, amplitudes=(1e-4, 2e-5), offset=(0.0, 0.0))
    imu = imu + rng.normal(0.0, 5e-7, imu.shape)
    flat = np.zeros((times.size, 2))
    for payload in (flat, None):
        found = identify_recording(_recording(payload, imu, times), 1.0, 6.0, "auto")
        assert found.source == "imu"
        assert found.fit.frequency_hz == pytest.approx(2.5, rel=0.01)
        assert found.fit.damping_ratio == pytest.approx(0.05, rel=0.25)


def test_no_source_above_the_noise_is_infeasible_naming_each():
    from arm_traj_planner.identification import NoModeFound, identify_recording
    from arm_traj_planner.planner import ResultCode

    times = np.arange(0.0, 6.0, 1.0 / 100.0)
    rng = np.random.default_rng(6)
    noise = _recording(rng.normal(0.0, 1e-4, (times.size, 2)), rng.normal(size=(times.size, 2)))
    with pytest.raises(NoModeFound) as raised:
        identify_recording(noise, 1.0, 6.0, "auto")
    assert raised.value.code == ResultCode.INFEASIBLE
    assert "payload/displacement" in raised.value.message and "imu/data" in raised.value.message
    with pytest.raises(NoModeFound, match="no samples on payload/displacement"):
        identify_recording(_recording(None, None), 1.0, 6.0, "payload")


def test_options_take_the_parameters_and_refuse_bad_fields_by_name():
    from arm_traj_planner import config as cfg
    from arm_traj_planner.identification import resolve_options
    from arm_traj_planner.planner import InvalidRequest

    config = cfg.PlannerConfig()
    options = resolve_options(config)
    assert (options.axis, options.amplitude, options.duration, options.source) == (
        "x",
        0.03,
        5.0,
        "auto",
    )
    assert resolve_options(config, axis="y", amplitude=0.01, source="imu").axis == "y"
    for fields, words in (
        ({"axis": "q"}, "axis is 'q'"),
        ({"duration": -1.0}, "duration = -1.0 is below"),
        ({"source": "x"}, "source is 'x'; expected one of auto, payload, imu"),
    ):
        with pytest.raises(InvalidRequest, match=words):
            resolve_options(config, **fields)


def test_the_excitation_is_the_shortest_move_along_the_axis_with_room():
    from arm_traj_planner import config as cfg
    from arm_traj_planner.identification import excitation_request, resolve_options
    from arm_traj_planner.planner import OutOfLimits, plan

    config = cfg.PlannerConfig()
    options = resolve_options(config, axis="y", amplitude=0.05)
    request = excitation_request([0.1, 0.58, 0.05, 0.0], options, config)
    assert request.goal == pytest.approx((0.1, 0.53, 0.05, 0.0))  # no room up: down
    result = plan(request, config)
    assert result.duration < 0.6  # time-optimal: a sharp pulse
    assert result.peak_jerk[1] == pytest.approx(config.max_jerk[1], rel=1e-6)
    with pytest.raises(OutOfLimits, match="amplitude"):
        excitation_request([0.3, 0.3, 0.05, 0.0], resolve_options(config, amplitude=0.4), config)
