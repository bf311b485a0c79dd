"""Every objective's tie-break is relative to the objective's own scale (issue 9).

A residual vibration in metres is a few micrometres: an added 1e-3 x peak-acceleration ratio
would be 97 % of the value and the optimiser would minimise acceleration instead."""

from __future__ import annotations

import numpy as np
import pytest

from arm_traj_planner.objectives import (
    Limits,
    Measurement,
    objective_value,
    objective_values,
)

LIMITS = Limits(
    max_velocity=np.array([0.5, 0.5, 0.5, 3.0]),
    max_acceleration=np.array([2.0, 2.0, 2.0, 10.0]),
    max_jerk=np.array([20.0, 20.0, 20.0, 100.0]),
    max_duration=3.0,
)
# Peaks of the default move's baseline: the largest a_i / a_max_i is about 0.105.
PEAK_ACCELERATION = np.array([0.21, 0.14, 0.07, 1.05])
PEAK_JERK = np.array([0.9, 0.6, 0.3, 4.5])


def measurement(residual: float) -> Measurement:
    return Measurement(PEAK_ACCELERATION, PEAK_JERK, 3.0, residual_vibration=residual)


@pytest.mark.parametrize("residual", [3.20e-6, 1.2e-7, 4.4e-5, 1e-3])
def test_residual_fitness_stays_within_a_thousandth_of_the_measured_residual(residual):
    value = objective_value("residual_vibration", measurement(residual), LIMITS)
    assert value == pytest.approx(residual, rel=1e-3)
    assert value > residual  # the tie-break is still there: smoother wins a tie


def test_the_tie_break_still_prefers_the_smoother_of_two_equal_residuals():
    smooth = objective_value("residual_vibration", measurement(3.2e-6), LIMITS)
    rough = objective_value(
        "residual_vibration",
        Measurement(2.0 * PEAK_ACCELERATION, PEAK_JERK, 3.0, residual_vibration=3.2e-6),
        LIMITS,
    )
    assert smooth < rough
    # ... but never outweighs a real difference in the residual of 0.1 %.
    better = objective_value(
        "residual_vibration",
        Measurement(4.0 * PEAK_ACCELERATION, PEAK_JERK, 3.0, residual_vibration=3.19e-6),
        LIMITS,
    )
    assert better < smooth


@pytest.mark.parametrize(
    ("name", "primary"),
    [
        ("peak_accel_normalized", float(np.max(PEAK_ACCELERATION / LIMITS.max_acceleration))),
        ("peak_accel", float(np.max(PEAK_ACCELERATION))),
        ("peak_jerk", float(np.max(PEAK_JERK / LIMITS.max_jerk))),
        ("duration", 3.0),
    ],
)
def test_every_tie_break_is_within_a_thousandth_of_its_objective(name, primary):
    value = objective_value(name, measurement(1e-6), LIMITS)
    assert primary < value <= primary * (1 + 1e-3)
    batch = objective_values(
        name, PEAK_ACCELERATION[None], PEAK_JERK[None], np.array([3.0]), LIMITS
    )
    assert batch[0] == pytest.approx(value, rel=1e-12)
