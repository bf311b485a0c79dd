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
