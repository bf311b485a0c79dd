"""plan()'s callback and should_stop: progress after every iteration, a stop at the next
candidate (inside an evaluator's batch too), the best plan so far with on_stop='best'.
No rclpy: a fake evaluator stands in for the simulated arm."""

from __future__ import annotations

import itertools
import math
from dataclasses import replace

import numpy as np
import pytest

from arm_traj_planner.config import paper_config
from arm_traj_planner.objectives import model_measurement
from arm_traj_planner.planner import Cancelled, PlanRequest, Progress, plan

START = (0.1, 0.1, 0.05, 0.0)
GOAL = (0.4, 0.3, 0.15, 1.5708)
# The whole box (no search around the best seed), so every measured candidate is the swarm's.
CONFIG = replace(
    paper_config(), optimizer_particles=5, optimizer_iterations=6, sim_search_radius=1.0
)


class CountingEvaluator:
    """Measures candidates from their planned peaks, one at a time, polling should_stop
    before each (as the SimEvaluator does); stop_after: candidates before a stop is asked."""

    def __init__(self, stop_after: int | None = None) -> None:
        self.measured = 0
        self.received = 0
        self.stop_after = stop_after
        self.stop_requested = False

    def should_stop(self) -> bool:
        return self.stop_requested

    def __call__(self, trajectories, should_stop=None):
        from arm_traj_planner.objectives import unmeasured

        out = []
        self.received += len(trajectories)
        for trajectory in trajectories:
            if should_stop is not None and should_stop():
                out.append(unmeasured(4))
                continue
            out.append(model_measurement(trajectory))
            self.measured += 1
            if self.stop_after is not None and self.measured >= self.stop_after:
                self.stop_requested = True
        return out


def test_callback_reports_every_iteration_with_an_estimate_of_the_time_left():
    reports: list[Progress] = []
    result = plan(
        PlanRequest(start=START, goal=GOAL, optimizer="rtppso", seed=3),
        CONFIG,
        callback=reports.append,
    )
    assert [p.iteration for p in reports] == list(range(1, 7))
    assert all(p.iterations == 6 for p in reports)
    assert [p.evaluations for p in reports] == [5 * k for k in range(1, 7)]
    assert [p.best_fitness for p in reports] == list(result.fitness_history)
    assert all(p.baseline_fitness == result.baseline_fitness for p in reports)
    assert all(b.elapsed >= a.elapsed for a, b in itertools.pairwise(reports))
    assert reports[-1].time_left == 0.0 and all(p.time_left >= 0.0 for p in reports)
    assert not result.cancelled


def test_stop_inside_a_batch_returns_the_best_so_far_checked_and_flagged():
    evaluator = CountingEvaluator(stop_after=7)  # mid-way through iteration 2 of 5 candidates
    request = PlanRequest(start=START, goal=GOAL, optimizer="pso", fitness="sim", seed=1)
    result = plan(
        request, CONFIG, evaluator=evaluator, should_stop=evaluator.should_stop, on_stop="best"
    )
    assert result.cancelled and "cancelled after 2 of 6 iterations" in result.message
    # The baseline and 6 candidates were run; the rest of the batch was skipped, not run, and
    # does not count (limit-breaking candidates are judged without a run, and do count).
    skipped = evaluator.received - evaluator.measured
    assert evaluator.measured == 7 and skipped > 0
    assert result.evaluations == 2 * 5 - skipped
    assert len(result.fitness_history) == 2
    assert math.isfinite(result.fitness) and result.fitness <= result.baseline_fitness
    # The same limits as any plan: the returned trajectory keeps every one.
    assert np.all(result.peak_acceleration <= np.array(CONFIG.max_acceleration) * (1 + 1e-9))
    assert result.duration <= CONFIG.max_duration


def test_stop_with_on_stop_raise_still_raises_cancelled():
    evaluator = CountingEvaluator(stop_after=3)
    with pytest.raises(Cancelled):
        plan(
            PlanRequest(start=START, goal=GOAL, optimizer="pso", fitness="sim", seed=1),
            CONFIG,
            evaluator=evaluator,
            should_stop=evaluator.should_stop,
        )


def test_evaluator_without_a_should_stop_keyword_is_stopped_between_candidates():
    calls: list[int] = []

    def plain(trajectories):
        calls.append(len(trajectories))
        return [model_measurement(t) for t in trajectories]

    stop = {"after": 4}

    def should_stop() -> bool:
        return sum(calls) - 1 >= stop["after"]  # the baseline's call does not count

    result = plan(
        PlanRequest(start=START, goal=GOAL, optimizer="pso", fitness="sim", seed=1),
        CONFIG,
        evaluator=plain,
        should_stop=should_stop,
        on_stop="best",
    )
    # One call per candidate once a stop can come; nothing after the 4th run candidate.
    assert result.cancelled and sum(calls) - 1 == 4 and set(calls) == {1}
    assert result.evaluations <= 2 * 5 and len(result.fitness_history) <= 2


def test_a_stop_before_any_candidate_returns_the_baseline():
    result = plan(
        PlanRequest(start=START, goal=GOAL, optimizer="pso", fitness="sim", seed=1),
        CONFIG,
        evaluator=CountingEvaluator(),
        should_stop=lambda: True,
        on_stop="best",
    )
    assert result.cancelled and "before any candidate was measured" in result.message
    assert result.fitness == result.baseline_fitness
