# Two commands do everything: `make demo` (the main job) and `make test` (lint, types, tests).
# Both run the idempotent set-up first; `make setup` runs it alone.
SHELL := /bin/bash
RUN := bash scripts/run.sh

.PHONY: setup demo test test-fast lint typecheck pytest bench format clean

setup:
	bash scripts/setup.sh

demo: setup
	$(RUN) python -m arm_traj_planner.demo

test: setup lint typecheck pytest

lint:
	$(RUN) ruff check .
	$(RUN) ruff format --check .

typecheck:
	$(RUN) mypy arm_traj_planner sim_bridge

# pytest exits 5 when it collected no test: that is a failure here, as any non-zero exit is.
pytest:
	$(RUN) python -m pytest test -q -p no:cacheprovider

# The edit-run loop: core tests only (no ROS processes, rclpy or messages; no slow ones), in
# seconds. `make test` stays the whole suite, as CI runs it.
test-fast: setup
	$(RUN) python -m pytest test -q -p no:cacheprovider -m "not slow and not ros"

bench: setup
	$(RUN) python bench/paper_tables.py

format: setup
	$(RUN) ruff format .
	$(RUN) ruff check --fix .

clean:
	rm -rf build install log .venv
