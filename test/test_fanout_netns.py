"""fitness: sim fanned out over DDS to an arm on another "host" (a network namespace).

Runs bench/fanout.py's run_fanout with a small budget: the planner and arm_a in one network
namespace, arm_b in another, joined by a veth pair. Skips, saying why, where `ip netns` is not
permitted (not root, no iproute2, a container without the capability).
"""

from __future__ import annotations

import re

import pytest
from bench_loader import load_bench

pytestmark = pytest.mark.ros

fanout = load_bench("fanout")


def test_plan_spreads_over_both_hosts_and_matches_one_arm(tmp_path) -> None:
    reason = fanout.fanout_unavailable()
    if reason is not None:
        pytest.skip(f"network namespaces unavailable: {reason}")
    outcome = fanout.run_fanout(particles=3, iterations=3, seed=1, log_dir=tmp_path, rounds=1)
    spread = outcome["runs"]["two arms"]["trials_per_arm"]
    counts = dict(re.findall(r"(arm_[ab]) (\d+)", spread))
    assert set(counts) == {"arm_a", "arm_b"}, spread
    assert all(int(count) > 0 for count in counts.values()), spread
    assert re.findall(r"(arm_[ab]) (\d+)", outcome["runs"]["one arm"]["trials_per_arm"]) == [
        ("arm_a", str(sum(int(c) for c in counts.values())))
    ]
    assert outcome["same_result"], "two arms must give the one-arm plan, bit for bit"
