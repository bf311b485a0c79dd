"""Issue 6: random-move property tests of plan(), 10^4 seeded cases (bench/fuzz.py, smaller).

The generator and the checks live once, in ``bench/fuzz.py`` (its docstring lists every
check); this module loads that file by path, because ``bench/`` is a folder of scripts, not a
package, and the checks must not exist in two copies that can drift apart.

Mix (bench/fuzz.py DEFAULT_MIX): 85 % joint moves (scurve, trapezoid, cycloidal alike), 6.5 %
lines, 6.5 % arcs, 2 % multi-segment paths: a Cartesian case costs ~10x a joint one (the
lambda-shape pattern search), so 10^4 cases of this mix run in about two minutes on one core.
Every case is reproduced by ``python bench/fuzz.py --seed 6 --case N``. Every check must
hold in every case: the planner bugs this run first found (cycloidal baselines over v/a near
the shortest duration, synchronised profiles clipped by the decision box, zero-length moves
with a variable duration, arcs ending exactly on a limit, durations an ulp over the budget,
multi-segment ends a round-off from rest) are fixed, not excused.
"""

from __future__ import annotations

import pytest
from bench_loader import load_bench

pytestmark = pytest.mark.slow  # 10^4 cases: about two minutes

SEED = 6
CASES = 10_000


fuzz = load_bench("fuzz")


@pytest.fixture(scope="module")
def tally():
    return fuzz.run_cases(SEED, range(CASES))


def _examples(tally, check: str, kinds) -> str:
    lines = []
    for kind in kinds:
        for seed, index, detail in tally.examples.get(f"{check} [{kind}]", []):
            lines.append(f"{kind}: seed {seed} case {index}: {detail}")
    return "\n".join(lines)


@pytest.mark.parametrize("check", fuzz.CHECKS)
def test_no_violation(tally, check):
    counts = {kind: n for (kind, name), n in tally.violations.items() if name == check and n}
    broken = sorted(counts)
    assert not broken, (
        f"{check} broken in {sum(counts.values())} of {tally.cases} cases:\n"
        + _examples(tally, check, broken)
    )


def test_the_run_is_not_vacuous(tally):
    """Every move kind is planned often, and refusals of both kinds are exercised."""
    assert tally.cases == CASES
    kinds = {kind for kind, _ in tally.outcomes}
    assert kinds == {"joint/scurve", "joint/trapezoid", "joint/cycloidal", "line", "arc", "path"}
    for kind in kinds:
        assert tally.outcomes[(kind, "planned")] >= 50, kind
        assert tally.outcomes[(kind, "out_of_limits")] >= 5, kind
        if kind != "path":
            assert tally.outcomes[(kind, "infeasible")] >= 5, kind
    planned = sum(n for (_, outcome), n in tally.outcomes.items() if outcome == "planned")
    assert planned >= CASES // 2


def test_a_case_depends_on_its_seed_and_index_only():
    assert fuzz.make_case(SEED, 1234) == fuzz.make_case(SEED, 1234)
    assert fuzz.make_case(SEED, 1234).request != fuzz.make_case(SEED, 1235).request
