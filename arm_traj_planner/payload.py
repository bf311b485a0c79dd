"""The payload's slosh mode: a damped second-order mode driven by the tool point's horizontal
acceleration. No rclpy here.

:class:`PayloadMode` is the resolved (f, zeta, b) of a request; the model that computes the
residual vibration of a trajectory lives below it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class PayloadMode:
    """One slosh mode and the band it is guarded over.

    frequency_hz: natural frequency f (Hz); damping_ratio: zeta (0 <= zeta < 1);
    band: relative half-width b: the residual is the worst case over f (1 - b) .. f (1 + b),
    b = 0 is the one frequency f.
    """

    frequency_hz: float = 4.0
    damping_ratio: float = 0.02
    band: float = 0.1

    def __post_init__(self) -> None:
        if not (math.isfinite(self.frequency_hz) and self.frequency_hz > 0.0):
            raise ValueError(f"payload frequency must be > 0 Hz, got {self.frequency_hz}")
        if not (math.isfinite(self.damping_ratio) and 0.0 <= self.damping_ratio < 1.0):
            raise ValueError(f"payload damping ratio must be in [0, 1), got {self.damping_ratio}")
        if not (math.isfinite(self.band) and 0.0 <= self.band < 1.0):
            raise ValueError(f"payload frequency band must be in [0, 1), got {self.band}")

    @property
    def band_edges_hz(self) -> tuple[float, float]:
        """The lowest and highest frequency of the band (Hz)."""
        return self.frequency_hz * (1.0 - self.band), self.frequency_hz * (1.0 + self.band)
