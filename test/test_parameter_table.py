"""README.md's parameter table is config.py's, regenerated: a parameter added, renamed or
re-ranged in config.py without `python scripts/parameter_table.py` fails here."""

from __future__ import annotations

import runpy
from pathlib import Path

from arm_traj_planner import config as cfg

ROOT = Path(__file__).resolve().parent.parent
SCRIPT = runpy.run_path(str(ROOT / "scripts" / "parameter_table.py"))


def test_every_parameter_has_a_unit():
    missing = {spec.name for spec in cfg.PARAMETERS} - set(cfg.UNITS)
    assert not missing, f"add the unit of {sorted(missing)} to config.UNITS ('-' if none)"
    assert set(cfg.UNITS) <= {spec.name for spec in cfg.PARAMETERS}


def test_readme_table_is_the_generated_one():
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    assert SCRIPT["updated"](text) == text, "run: python scripts/parameter_table.py"


def test_the_table_has_a_row_per_parameter_with_its_range():
    table = SCRIPT["render"]()
    rows = table.splitlines()[2:]
    assert len(rows) == len(cfg.PARAMETERS)
    assert "| `action_max_goals` | - | `2` | 1 .. 16 |" in table
    assert "| `max_duration` | s | `3` | 0.001 .. 3600 |" in table
