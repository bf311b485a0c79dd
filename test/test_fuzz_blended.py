"""Issue 13: 10^4 random blended paths through plan() (bench/fuzz.py --blended, smaller).

The generator and the checks are bench/fuzz.py's (its docstring lists them): every check of
the other moves (limits at 1 kHz, exact ends, acceleration continuity, duration <= budget,
refusals' claims) plus the tool's deviation (on the polyline, or within the corner's radius
of the corner), its lateral acceleration in the blends and the radii rules.

The bench runs as its own process with two workers: forking workers from this pytest process
is not safe once earlier tests have started threads (rclpy, executors), and a worker lost to
that would hang a multiprocessing pool. Every case is reproduced by
``python bench/fuzz.py --blended --seed 6 --case N``.
"""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest
from bench_loader import load_bench

pytestmark = pytest.mark.slow  # 10^4 blended cases: minutes (see the closing note)

SEED = 6
CASES = 10_000
WORKERS = 2
TIMEOUT_S = 3600.0
ROOT = Path(__file__).resolve().parents[1]

fuzz = load_bench("fuzz")


@pytest.fixture(scope="module")
def report() -> str:
    command = [
        sys.executable,
        str(ROOT / "bench" / "fuzz.py"),
        "--blended",
        "--seed",
        str(SEED),
        "--cases",
        str(CASES),
        "--workers",
        str(WORKERS),
        "--chunk",
        "250",
    ]
    done = subprocess.run(
        command, cwd=ROOT, capture_output=True, text=True, timeout=TIMEOUT_S, check=False
    )
    assert done.returncode in (0, 1), f"fuzz crashed ({done.returncode}):\n{done.stderr}"
    return done.stdout


def _outcomes(report: str) -> dict[str, int]:
    line = next(row for row in report.splitlines() if row.startswith("blended "))
    counts = [int(value) for value in line.split()[1:]]
    return dict(zip(fuzz.OUTCOMES, counts, strict=True))


def test_no_violation(report):
    total = re.search(r"total violations: (\d+)", report)
    assert total is not None, report
    assert int(total.group(1)) == 0, report


def test_the_run_is_not_vacuous(report):
    """All cases ran; plans, both kinds of refusal and refused radii all happen often."""
    assert f"cases run: {CASES} of {CASES} requested" in report, report
    outcomes = _outcomes(report)
    assert outcomes["planned"] >= CASES // 10  # 19.9 % of seed 6 cases 0-9999 plan
    assert outcomes["infeasible"] >= 100
    assert outcomes["out_of_limits"] >= 100
    assert outcomes["bad_radii"] >= 100
    assert outcomes["error"] == 0
