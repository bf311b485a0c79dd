"""Issue 13: 10^4 random blended paths through plan() (bench/fuzz.py --blended, smaller).

The generator and the checks are bench/fuzz.py's (its docstring lists them): every check of
the other moves (limits at 1 kHz, exact ends, acceleration continuity, duration <= budget,
refusals' claims) plus the tool's deviation (on the polyline, or within the corner's radius
of the corner), its lateral acceleration in the blends and the radii rules. The cases run in
two processes (each case depends on its seed and index only). Every case is reproduced by
``python bench/fuzz.py --blended --seed 6 --case N``.
"""

from __future__ import annotations

import multiprocessing

import pytest
from bench_loader import load_bench

pytestmark = pytest.mark.slow  # 10^4 blended cases: minutes (see the closing note)

SEED = 6
CASES = 10_000
WORKERS = 2

fuzz = load_bench("fuzz")


def _chunk(bounds: tuple[int, int]):
    return fuzz.run_cases(SEED, range(*bounds), fuzz.BLEND_MIX)


@pytest.fixture(scope="module")
def tally():
    size = 500
    chunks = [(first, min(CASES, first + size)) for first in range(0, CASES, size)]
    total = fuzz.Tally()
    # spawn, not fork: earlier ROS tests leave DDS threads in this process, and a child forked
    # while one of them holds a lock deadlocks (seen: make test hung in this fixture).
    with multiprocessing.get_context("spawn").Pool(WORKERS) as pool:
        for part in pool.imap_unordered(_chunk, chunks):
            total.merge(part)
    return total


@pytest.mark.parametrize("check", fuzz.CHECKS)
def test_no_violation(tally, check):
    counts = {kind: n for (kind, name), n in tally.violations.items() if name == check and n}
    assert not counts, f"{check} broken in {sum(counts.values())} of {tally.cases} cases: " + str(
        {key: value for key, value in tally.examples.items() if key.startswith(check)}
    )


def test_the_run_is_not_vacuous(tally):
    """Plans, both kinds of refusal and refused radii all happen often."""
    assert tally.cases == CASES
    outcomes = {outcome: n for (kind, outcome), n in tally.outcomes.items() if kind == "blended"}
    assert outcomes.get("planned", 0) >= CASES // 5
    assert outcomes.get("infeasible", 0) >= 100
    assert outcomes.get("out_of_limits", 0) >= 100
    assert outcomes.get("bad_radii", 0) >= 100
