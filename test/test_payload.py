"""The payload's slosh mode: request resolution (0 = parameter, negative = exactly 0)."""

from __future__ import annotations

import pytest

from arm_traj_planner import config as cfg
from arm_traj_planner.payload import PayloadMode
from arm_traj_planner.planner import InvalidRequest, PlanRequest, resolve_request

START = (0.1, 0.1, 0.05, 0.0)
GOAL = (0.4, 0.3, 0.15, 1.5707963267948966)


def _payload(config: cfg.PlannerConfig | None = None, **fields: float) -> PayloadMode:
    request = PlanRequest(start=START, goal=GOAL, **fields)  # type: ignore[arg-type]
    return resolve_request(request, config or cfg.PlannerConfig()).payload


def test_zero_fields_take_the_parameters() -> None:
    config = cfg.build_config(
        {"payload_frequency_hz": 7.0, "payload_damping_ratio": 0.03, "payload_frequency_band": 0.3}
    )
    assert _payload(config) == PayloadMode(7.0, 0.03, 0.3)
    assert _payload() == PayloadMode(4.0, 0.02, 0.1)


def test_request_fields_override_and_negative_means_exactly_zero() -> None:
    assert _payload(vibration_frequency=2.5, vibration_damping=0.05, vibration_band=0.2) == (
        PayloadMode(2.5, 0.05, 0.2)
    )
    single = _payload(vibration_band=-1.0, vibration_damping=-1.0)
    assert single.band == 0.0 and single.damping_ratio == 0.0
    assert single.band_edges_hz == (4.0, 4.0)


@pytest.mark.parametrize(
    ("fields", "words"),
    [
        ({"vibration_frequency": -1.0}, "vibration_frequency"),
        ({"vibration_frequency": 1e3}, "vibration_frequency = 1000"),
        ({"vibration_damping": 0.95}, "vibration_damping"),
        ({"vibration_band": 0.95}, "vibration_band"),
        ({"vibration_band": float("inf")}, "vibration_band"),
    ],
)
def test_bad_vibration_fields_are_refused_by_name(fields: dict[str, float], words: str) -> None:
    with pytest.raises(InvalidRequest, match=words):
        _payload(**fields)


def test_parameters_are_declared_with_ranges() -> None:
    for name in ("payload_frequency_hz", "payload_damping_ratio", "payload_frequency_band"):
        spec = cfg.PARAMETER_BY_NAME[name]
        assert spec.low is not None and spec.high is not None and spec.description
    with pytest.raises(cfg.ConfigError, match="payload_frequency_band"):
        cfg.build_config({"payload_frequency_band": 1.5})


# -- the mode model against closed forms --------------------------------------------------------

import math  # noqa: E402

import numpy as np  # noqa: E402

from arm_traj_planner.payload import (  # noqa: E402
    PayloadModel,
    band_frequencies,
)
from arm_traj_planner.planner import plan  # noqa: E402

F, ZETA = 4.0, 0.02
OMEGA = 2 * math.pi * F
OMEGA_D = OMEGA * math.sqrt(1 - ZETA**2)


class XMotion:
    """A joint trajectory moving X only by a given (p, v, a)(t); Q fixed at q_fixed."""

    def __init__(self, duration, pva, q_fixed=0.0):
        self.duration = duration
        self.pva = pva
        self.q_fixed = q_fixed

    def at_time(self, t):
        t = np.asarray(t, dtype=float)
        p, v, a = self.pva(t)
        zero = np.zeros_like(t)
        q = np.full_like(t, self.q_fixed)
        return (
            np.stack([p, zero, zero, q], -1),
            np.stack([v, zero, zero, zero], -1),
            np.stack([a, zero, zero, zero], -1),
        )


def _envelope(x: float, v: float) -> float:
    """Amplitude of the free damped oscillation from its state (closed form)."""
    return math.hypot(x, (v + ZETA * OMEGA * x) / OMEGA_D)


def _step_state(amplitude: float, t: float) -> tuple[float, float]:
    """x'' + 2 zeta w x' + w^2 x = -A from rest: the closed-form step response."""
    decay = math.exp(-ZETA * OMEGA * t)
    x = -(amplitude / OMEGA**2) * (
        1 - decay * (math.cos(OMEGA_D * t) + ZETA * OMEGA / OMEGA_D * math.sin(OMEGA_D * t))
    )
    v = -(amplitude / OMEGA**2) * decay * (OMEGA**2 / OMEGA_D) * math.sin(OMEGA_D * t)
    return x, v


def _ramp_state(jerk: float, t: float) -> tuple[float, float]:
    """x'' + 2 zeta w x' + w^2 x = -J t from rest: particular -J/w^2 (t - 2 zeta / w) plus the
    homogeneous solution that starts the sum at rest."""
    c1 = -2 * ZETA * jerk / OMEGA**3
    c2 = (ZETA * OMEGA * c1 + jerk / OMEGA**2) / OMEGA_D
    decay = math.exp(-ZETA * OMEGA * t)
    cos, sin = math.cos(OMEGA_D * t), math.sin(OMEGA_D * t)
    x = -(jerk / OMEGA**2) * (t - 2 * ZETA / OMEGA) + decay * (c1 * cos + c2 * sin)
    v = -(jerk / OMEGA**2) + decay * (
        (-ZETA * OMEGA * c1 + OMEGA_D * c2) * cos + (-ZETA * OMEGA * c2 - OMEGA_D * c1) * sin
    )
    return x, v


def test_step_and_ramp_responses_match_their_closed_forms() -> None:
    model = PayloadModel(PayloadMode(F, ZETA, 0.0), tool_offset=0.0)
    amplitude, jerk, duration = 0.3, 2.0, 1.37
    step = XMotion(duration, lambda t: (amplitude * t**2 / 2, amplitude * t, amplitude + 0 * t))
    ramp = XMotion(duration, lambda t: (jerk * t**3 / 6, jerk * t**2 / 2, jerk * t))
    for trajectory, state in (
        (step, _step_state(amplitude, duration)),
        (ramp, _ramp_state(jerk, duration)),
    ):
        expected = _envelope(*state)
        for rate in (100.0, 240.0, 1000.0):
            assert model.spectrum(trajectory, [F], rate)[0] == pytest.approx(expected, rel=1e-9)


def test_displacement_during_the_move_follows_the_step_response() -> None:
    model = PayloadModel(PayloadMode(F, ZETA, 0.0), tool_offset=0.0)
    amplitude, duration = 0.3, 2.0
    step = XMotion(duration, lambda t: (amplitude * t**2 / 2, amplitude * t, amplitude + 0 * t))
    grid = np.arange(0.0, duration + 1e-9, 1e-3)
    largest = max(abs(_step_state(amplitude, t)[0]) for t in grid)
    assert model.displacement_during(step, rate_hz=1000.0) == pytest.approx(largest, rel=1e-6)


def _integrate(trajectory, tool_offset: float, frequency: float, step: float = 1e-4):
    """An independent check: RK4 on the mode driven by the tool point's exact acceleration,
    both axes, then the ellipse's semi-major axis of the free oscillation from the end state."""
    omega = 2 * math.pi * frequency
    omega_d = omega * math.sqrt(1 - ZETA**2)
    steps = round(trajectory.duration / step)
    h = trajectory.duration / steps
    times = np.linspace(0.0, trajectory.duration, 2 * steps + 1)  # RK4 stages: t, t + h/2
    p, v, a = (np.asarray(x, dtype=float) for x in trajectory.at_time(times))
    q, qd, qdd = p[:, 3], v[:, 3], a[:, 3]
    d = tool_offset
    ax = (a[:, 0] - d * (np.sin(q) * qdd + np.cos(q) * qd * qd)).tolist()
    ay = (a[:, 1] + d * (np.cos(q) * qdd - np.sin(q) * qd * qd)).tolist()
    c, k = 2 * ZETA * omega, omega**2

    def f(x, y, vx, vy, i):
        return vx, vy, -c * vx - k * x - ax[i], -c * vy - k * y - ay[i]

    x = y = vx = vy = 0.0
    for n in range(steps):
        i = 2 * n
        k1 = f(x, y, vx, vy, i)
        k2 = f(x + h / 2 * k1[0], y + h / 2 * k1[1], vx + h / 2 * k1[2], vy + h / 2 * k1[3], i + 1)
        k3 = f(x + h / 2 * k2[0], y + h / 2 * k2[1], vx + h / 2 * k2[2], vy + h / 2 * k2[3], i + 1)
        k4 = f(x + h * k3[0], y + h * k3[1], vx + h * k3[2], vy + h * k3[3], i + 2)
        x += h / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0])
        y += h / 6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])
        vx += h / 6 * (k1[2] + 2 * k2[2] + 2 * k3[2] + k4[2])
        vy += h / 6 * (k1[3] + 2 * k2[3] + 2 * k3[3] + k4[3])
    p_vec = np.array([x, y])
    q_vec = (np.array([vx, vy]) + ZETA * omega * p_vec) / omega_d
    a2, b2, ab = p_vec @ p_vec, q_vec @ q_vec, p_vec @ q_vec
    return math.sqrt(0.5 * (a2 + b2) + math.sqrt(0.25 * (a2 - b2) ** 2 + ab**2))


@pytest.mark.parametrize("profile", ["scurve", "shaped"])
def test_tool_point_model_matches_an_independent_integration_and_every_rate(profile: str) -> None:
    """The default joint move with Q turning pi/2 (the tool offset's rotation terms count):
    the closed form at 100 Hz, 240 Hz and 1 kHz within 1 % of each other and of RK4 at 10 kHz
    on the exact tool acceleration, at 4 Hz and at the band's edge."""
    request = PlanRequest(
        start=START,
        goal=GOAL,
        profile=profile,
        optimizer="analytic",
        shaper="auto",
        objective="peak_accel_normalized",
    )
    result = plan(request, cfg.PlannerConfig())
    model = PayloadModel(PayloadMode(F, ZETA, 0.1), tool_offset=0.05)
    for frequency in (3.6, 4.0):
        values = [model.spectrum(result.trajectory, [frequency], r)[0] for r in (100, 240, 1000)]
        reference = _integrate(result.trajectory, 0.05, frequency)
        assert max(values) <= 1.01 * min(values)
        assert values[-1] == pytest.approx(reference, rel=0.01)


def test_band_grid_holds_the_edges_and_is_dense_enough() -> None:
    grid = band_frequencies(PayloadMode(4.0, 0.02, 0.1), 3.0)
    assert grid[0] == pytest.approx(3.6) and grid[-1] == pytest.approx(4.4)
    assert np.max(np.diff(grid)) <= 1.0 / (12 * 3.0) + 1e-12
    assert band_frequencies(PayloadMode(4.0, 0.02, 0.0), 3.0).tolist() == [4.0]
