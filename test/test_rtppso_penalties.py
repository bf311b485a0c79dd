"""RTPPSO's adaptive weights when a swarm mixes feasible and penalised particles (issue 10).

A limit-breaking candidate scores INFEASIBLE_OFFSET + excess (finite). Counted in f_min and
f_avg, such a value puts f_avg near 1e9 / n, every feasible particle gets r ~ 1e-9 and so
w = w_max, c1 = beta, c2 = alpha + beta: Eq. 16 and 18 switched off for the iteration.
"""

from __future__ import annotations

import numpy as np
import pytest

from arm_traj_planner import optimizers
from arm_traj_planner.config import PlannerConfig
from arm_traj_planner.objectives import INFEASIBLE_OFFSET, penalized
from arm_traj_planner.optimizers import RTPPSO, rtppso_coefficients
from arm_traj_planner.planner import PlanRequest, plan

START = [0.1, 0.1, 0.05, 0.0]
GOAL = [0.4, 0.3, 0.15, 1.5708]  # the README's example move


def test_penalties_stay_out_of_f_min_and_f_avg() -> None:
    feasible = [0.25, 0.5, 0.75]  # f_min 0.25, f_avg 0.5: r = [0, 1, 2] -> robust [0, 1, 1]
    mixed = [*feasible, penalized(0.5), penalized(3.0)]
    w, c1, c2 = rtppso_coefficients(mixed, penalized_from=INFEASIBLE_OFFSET)
    np.testing.assert_allclose(w, [1.0, 0.0, 0.0, 0.0, 0.0])
    np.testing.assert_allclose(c1, [0.5, 2.55, 2.55, 2.55, 2.55])
    np.testing.assert_allclose(c2, [2.55, 0.5, 0.5, 0.5, 0.5])
    # The feasible particles get what they would get in a swarm of their own.
    alone = rtppso_coefficients(feasible)
    for got, want in zip((w, c1, c2), alone, strict=True):
        np.testing.assert_array_equal(got[:3], want)
    # Literal reading: the penalised ones take the worst unpenalised r (as +inf does).
    w, _, _ = rtppso_coefficients(mixed, penalized_from=INFEASIBLE_OFFSET, reading="literal")
    np.testing.assert_allclose(w, [1.0, 0.0, -1.0, -1.0, -1.0])
    # Without the threshold (the default), the penalties swamp the mean: w ~ 1 for all.
    w, _, _ = rtppso_coefficients(mixed)
    assert np.ptp(w[:3]) < 1e-8


def test_all_penalised_swarm_gets_r_zero() -> None:
    w, _, _ = rtppso_coefficients([penalized(1.0), penalized(2.0)], penalized_from=1e9)
    np.testing.assert_array_equal(w, [1.0, 1.0])


def _record_coefficients(monkeypatch: pytest.MonkeyPatch) -> list[tuple[np.ndarray, np.ndarray]]:
    """Every RTPPSO velocity update's (fitness, w), whatever swarm plan() builds."""
    seen: list[tuple[np.ndarray, np.ndarray]] = []
    original = RTPPSO._next_velocity

    def recording(self: RTPPSO, fitness: np.ndarray) -> np.ndarray:
        velocity = original(self, fitness)
        assert self.last_coefficients is not None
        seen.append((fitness.copy(), self.last_coefficients[0].copy()))
        return velocity

    monkeypatch.setattr(optimizers.RTPPSO, "_next_velocity", recording)
    return seen


@pytest.mark.parametrize("profile", ["scurve", "cycloidal"])
@pytest.mark.parametrize("separable", [True, False])
def test_w_varies_within_mixed_swarms_of_the_planner(
    monkeypatch: pytest.MonkeyPatch, profile: str, separable: bool
) -> None:
    seen = _record_coefficients(monkeypatch)
    config = PlannerConfig(optimizer_separable=separable)
    for seed in range(1, 6):
        plan(PlanRequest(start=START, goal=GOAL, profile=profile, seed=seed), config)
    mixed = 0
    for fitness, w in seen:
        feasible = fitness < INFEASIBLE_OFFSET
        if feasible.all() or not feasible.any() or np.ptp(fitness[feasible]) == 0.0:
            continue
        mixed += 1
        # The best feasible particle keeps w_max, the worse-than-average ones get less.
        assert np.ptp(w[feasible]) > 0.1, (fitness, w)
        assert w[np.argmin(fitness)] == 1.0
        assert np.all(w[~feasible] == 0.0)
    assert mixed >= 5  # the case is common on this move, not a corner
