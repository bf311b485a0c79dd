"""The shipped liquid profile 'shaped' under the fuzz: 2,000 seeded cases of bench/fuzz.py's
default mix with profile 'shaped' on every joint, line, arc and path case (``--shaped``).

Every check of test_fuzz.py must hold. This run first found shaped stop-and-go paths
planned past a limit (LimitBreach, an internal error) at the shaped family's estimated
shortest duration. Every case is reproduced by
``python bench/fuzz.py --seed 6 --case N --shaped``; the bench runs 10^5 (closing note of
issue 13).
"""

from __future__ import annotations

import pytest
from bench_loader import load_bench

pytestmark = pytest.mark.slow  # 2,000 shaped cases: under a minute

SEED = 6
CASES = 2_000

fuzz = load_bench("fuzz")


@pytest.fixture(scope="module")
def tally():
    return fuzz.run_cases(SEED, range(CASES), profile="shaped")


@pytest.mark.parametrize("check", fuzz.CHECKS)
def test_no_violation(tally, check):
    broken = {kind: n for (kind, name), n in tally.violations.items() if name == check and n}
    examples = [
        f"{kind}: seed {seed} case {index}: {detail}"
        for kind in sorted(broken)
        for seed, index, detail in tally.examples.get(f"{check} [{kind}]", [])
    ]
    assert not broken, f"{check} broken in {sum(broken.values())} cases:\n" + "\n".join(examples)


def test_the_run_is_shaped_and_not_vacuous(tally):
    assert tally.cases == CASES
    kinds = {kind for kind, _ in tally.outcomes}
    assert kinds == {"joint/shaped", "line", "arc", "path"}
    for kind in ("joint/shaped", "line", "arc"):
        assert tally.outcomes[(kind, "planned")] >= 20, kind
        assert tally.outcomes[(kind, "infeasible")] >= 5, kind
    planned = sum(n for (_, outcome), n in tally.outcomes.items() if outcome == "planned")
    assert planned >= CASES // 3


def test_the_override_changes_only_the_profile():
    plain, shaped = fuzz.make_case(SEED, 17), fuzz.make_case(SEED, 17, profile="shaped")
    assert shaped.request.profile == "shaped"
    assert shaped.request.start == plain.request.start
    assert shaped.request.max_duration == plain.request.max_duration
