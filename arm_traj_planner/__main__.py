"""``python -m arm_traj_planner``: the command line (see cli.py)."""

from .cli import main

raise SystemExit(main())
