"""The sim's sensor-noise option (sim_bridge/sensor_noise.py), without ROS."""

from __future__ import annotations

import numpy as np
import pytest

from sim_bridge.sensor_noise import SensorNoise


def test_off_by_default_and_then_exact():
    noise = SensorNoise()
    values = np.array([0.1, -0.2, 9.81])
    assert not noise.enabled
    assert np.array_equal(noise.accelerometer(values), values)
    assert np.array_equal(noise.payload(values[:2]), values[:2])


def test_white_noise_of_the_given_std_per_sensor():
    noise = SensorNoise(accelerometer_std=0.02, gyro_std=0.0, payload_std=1e-4, seed=3)
    assert noise.enabled
    rest = np.zeros((20000, 3))
    accelerometer = noise.accelerometer(rest)
    assert np.std(accelerometer, axis=0) == pytest.approx([0.02] * 3, rel=0.03)
    assert np.abs(np.mean(accelerometer, axis=0)).max() < 0.02 * 0.05
    assert np.array_equal(noise.gyro(rest), rest)  # its own std: 0
    assert np.std(noise.payload(np.zeros((20000, 2)))) == pytest.approx(1e-4, rel=0.03)
    # Independent from sample to sample (white).
    series = accelerometer[:, 0]
    assert abs(np.corrcoef(series[:-1], series[1:])[0, 1]) < 0.03


def test_seeded_runs_repeat_and_other_seeds_differ():
    def draw(seed: int) -> np.ndarray:
        return SensorNoise(payload_std=1e-3, seed=seed).payload(np.zeros((5, 2)))

    assert np.array_equal(draw(7), draw(7))
    assert not np.array_equal(draw(7), draw(8))


@pytest.mark.parametrize(
    "kwargs", [{"accelerometer_std": -1.0}, {"payload_std": float("nan")}, {"seed": -2}]
)
def test_bad_settings_are_refused_by_name(kwargs):
    with pytest.raises(ValueError, match=next(iter(kwargs))):
        SensorNoise(**kwargs)


def test_a_trial_record_gets_the_same_noise_on_its_sensor_arrays():
    from sim_bridge.gantry_sim import GantrySim, SimConfig

    with GantrySim(SimConfig(physics_rate_hz=240.0)) as sim:
        sim.reset([0.1, 0.1, 0.05, 0.0])
        steps = 48
        positions = np.tile([0.1, 0.1, 0.05, 0.0], (steps, 1))
        zeros = np.zeros((steps, 4))
        samples = sim.run(positions, zeros, zeros, (1, 1, 1))
    noisy = SensorNoise(accelerometer_std=0.01, payload_std=1e-4, seed=1).trial_samples(samples)
    assert np.std(noisy.imu_linear_acceleration - samples.imu_linear_acceleration) > 0.005
    assert np.std(noisy.payload_displacement - samples.payload_displacement) > 5e-5
    assert np.array_equal(noisy.imu_angular_velocity, samples.imu_angular_velocity)
    assert np.array_equal(noisy.joint_positions, samples.joint_positions)
    assert SensorNoise().trial_samples(samples) is samples
