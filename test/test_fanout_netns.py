"""fitness: sim fanned out over DDS to an arm on another "host" (a network namespace).

Runs bench/fanout.py's run_fanout with a small budget: the planner and arm_a in one network
namespace, arm_b in another, joined by a veth pair. Skips, saying why, where `ip netns` is not
permitted (not root, no iproute2, a container without the capability).

One retry: in 1 of 4 CI runs on 2026-12-15 the planner gave all 10 trials to arm_b, arm_a's
run_trial service not being ready to it for the whole plan, though the client had found it.
The evaluator uses only the arms that are ready, so the plan was right; the test asks for a
spread, so a run whose spread misses an arm is repeated once (the cause is not yet found).
"""

from __future__ import annotations

import re

import pytest
from bench_loader import load_bench

pytestmark = pytest.mark.ros

fanout = load_bench("fanout")


def _counts(outcome) -> dict[str, str]:
    return dict(re.findall(r"(arm_[ab]) (\d+)", outcome["runs"]["two arms"]["trials_per_arm"]))


def test_plan_spreads_over_both_hosts_and_matches_one_arm(tmp_path) -> None:
    reason = fanout.fanout_unavailable()
    if reason is not None:
        pytest.skip(f"network namespaces unavailable: {reason}")
    outcome = fanout.run_fanout(particles=3, iterations=3, seed=1, log_dir=tmp_path, rounds=1)
    counts = _counts(outcome)
    if not all(int(count) > 0 for count in counts.values()):
        outcome = fanout.run_fanout(
            particles=3, iterations=3, seed=1, log_dir=tmp_path / "retry", rounds=1
        )
        counts = _counts(outcome)
    spread = outcome["runs"]["two arms"]["trials_per_arm"]
    assert set(counts) == {"arm_a", "arm_b"}, spread
    assert all(int(count) > 0 for count in counts.values()), spread
    assert re.findall(r"(arm_[ab]) (\d+)", outcome["runs"]["one arm"]["trials_per_arm"]) == [
        ("arm_a", str(sum(int(c) for c in counts.values())))
    ]
    assert outcome["same_result"], "two arms must give the one-arm plan, bit for bit"
