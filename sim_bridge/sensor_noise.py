"""Sensor noise of the simulated arm: white Gaussian noise on what its sensors report.

Off by default (every standard deviation 0): the simulated sensors are then exact, as the
tests of the physics expect. With noise on, identification and ``fitness: sim`` see what a
real accelerometer and a real level sensor give: each published sample gets independent
zero-mean noise. Seeded, so a run with the same seed and the same samples is repeatable.
No ROS here; the sim node calls it for every sample it publishes.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
from numpy.typing import NDArray


@dataclass
class SensorNoise:
    """White noise per sensor sample.

    accelerometer_std: m/s^2 on each axis of the IMU's linear acceleration; gyro_std: rad/s on
    each axis of its angular velocity; payload_std: m on each axis of payload/displacement;
    seed: of the generator (>= 0). Raises ValueError for a negative or non-finite value.
    """

    accelerometer_std: float = 0.0
    gyro_std: float = 0.0
    payload_std: float = 0.0
    seed: int = 0
    _rng: np.random.Generator = field(init=False, repr=False)

    def __post_init__(self) -> None:
        for name in ("accelerometer_std", "gyro_std", "payload_std"):
            value = float(getattr(self, name))
            if not (np.isfinite(value) and value >= 0.0):
                raise ValueError(f"SensorNoise.{name} must be finite and >= 0, got {value}")
        if self.seed < 0:
            raise ValueError(f"SensorNoise.seed must be >= 0, got {self.seed}")
        self._rng = np.random.default_rng(self.seed)

    @property
    def enabled(self) -> bool:
        return self.accelerometer_std > 0.0 or self.gyro_std > 0.0 or self.payload_std > 0.0

    def _add(self, values: NDArray[np.float64], std: float) -> NDArray[np.float64]:
        values = np.asarray(values, dtype=float)
        if std == 0.0:
            return values
        return values + self._rng.normal(0.0, std, values.shape)

    def accelerometer(self, values: NDArray[np.float64]) -> NDArray[np.float64]:
        """IMU linear acceleration (3,) or (N, 3), m/s^2, with noise."""
        return self._add(values, self.accelerometer_std)

    def gyro(self, values: NDArray[np.float64]) -> NDArray[np.float64]:
        """IMU angular velocity (3,) or (N, 3), rad/s, with noise."""
        return self._add(values, self.gyro_std)

    def payload(self, values: NDArray[np.float64]) -> NDArray[np.float64]:
        """Payload displacement (2,) or (N, 2), m, with noise."""
        return self._add(values, self.payload_std)

    def trial_samples(self, samples: Any) -> Any:
        """A GantrySim.run TrialSamples with noise on its IMU and payload arrays (for a trial
        answered as one record, whose samples never pass through the per-sample path)."""
        if not self.enabled:
            return samples
        return replace(
            samples,
            imu_angular_velocity=self.gyro(samples.imu_angular_velocity),
            imu_linear_acceleration=self.accelerometer(samples.imu_linear_acceleration),
            payload_displacement=self.payload(samples.payload_displacement),
        )
