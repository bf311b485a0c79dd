"""Load a script from bench/ as a module, so a test runs the bench's own code (bench/ is a
folder of scripts, not a package, and its checks must not be copied into the tests)."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path
from types import ModuleType

BENCH_DIR = Path(__file__).resolve().parents[1] / "bench"


def load_bench(name: str) -> ModuleType:
    """bench/<name>.py as a module named arm_traj_planner_bench_<name>."""
    spec = importlib.util.spec_from_file_location(
        f"arm_traj_planner_bench_{name}", BENCH_DIR / f"{name}.py"
    )
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # dataclasses look their module up by name
    spec.loader.exec_module(module)
    return module
