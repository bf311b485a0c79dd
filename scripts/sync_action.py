"""Copy PlanTrajectory.srv's request lines into OptimizeTrajectory.action's goal.

    python scripts/sync_action.py          # rewrite the action's goal section
    python scripts/sync_action.py --check  # exit 1 if it differs

The action's goal is the service's request, comments and all; test_action_interface.py fails
when they differ, and this script is the fix. The action's own header comment, result and
feedback sections are kept.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
SRV = ROOT / "msg_defs" / "srv" / "PlanTrajectory.srv"
ACTION = ROOT / "msg_defs" / "action" / "OptimizeTrajectory.action"


def fields(text: str) -> list[str]:
    """The non-comment, non-empty lines of one section."""
    return [line for line in text.splitlines() if line and not line.startswith("#")]


def synced() -> str:
    """The action file's text with its goal section replaced by the srv's request lines."""
    request = SRV.read_text(encoding="utf-8").split("---\n")[0]
    action = ACTION.read_text(encoding="utf-8")
    goal, rest = action.split("---\n", 1)
    header = [line for line in goal.splitlines() if line.startswith("#")]
    return "\n".join(header + fields(request)) + "\n---\n" + rest


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--check", action="store_true")
    arguments = parser.parse_args(argv)
    text = synced()
    if arguments.check:
        return 0 if text == ACTION.read_text(encoding="utf-8") else 1
    ACTION.write_text(text, encoding="utf-8")
    return 0


if __name__ == "__main__":
    sys.exit(main())
