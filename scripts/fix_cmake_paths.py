"""Rewrite the wheel builder's include paths in the venv's exported CMake files.

The ros-jazzy-* wheels were built in a manylinux image; their exported CMake files name
/opt/python/cp311-cp311/... include directories that do not exist here, and CMake's generate
step fails on them ("includes non-existent path") as soon as an interface depends on another
message package (see ../shared/ROS_ENV.md). Idempotent: run as often as you like.
"""

from __future__ import annotations

import sys
import sysconfig
from pathlib import Path

import numpy

BUILDER_PYTHON_INCLUDE = "/opt/python/cp311-cp311/include/python3.11"
BUILDER_NUMPY_INCLUDE = "/opt/python/cp311-cp311/lib/python3.11/site-packages/numpy/_core/include"


def main() -> int:
    venv = Path(sys.prefix)
    replacements = {
        BUILDER_NUMPY_INCLUDE: numpy.get_include(),
        BUILDER_PYTHON_INCLUDE: sysconfig.get_paths()["include"],
    }
    changed = 0
    for cmake_file in (venv / "share").rglob("*.cmake"):
        text = cmake_file.read_text(encoding="utf-8", errors="surrogateescape")
        new_text = text
        for old, new in replacements.items():
            new_text = new_text.replace(old, new)
        if new_text != text:
            cmake_file.write_text(new_text, encoding="utf-8", errors="surrogateescape")
            changed += 1
    print(f"fix_cmake_paths: {changed} CMake file(s) rewritten under {venv / 'share'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
