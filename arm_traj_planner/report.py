"""Human-readable summaries of a planned move, shared by the CLI and the demo."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

Values = Sequence[float] | NDArray[np.float64]


def summary_table(
    joint_names: Sequence[str],
    duration: float,
    peak_velocity: Values,
    peak_acceleration: Values,
    peak_jerk: Values,
    limits: tuple[Values, Values, Values] | None = None,
) -> str:
    """A fixed-width table: one row per joint with its peak |v|, |a|, |j| (and % of limit)."""
    header = f"{'joint':<10}{'peak |v|':>12}{'peak |a|':>12}{'peak |j|':>12}"
    if limits is not None:
        header += f"{'v %lim':>9}{'a %lim':>9}{'j %lim':>9}"
    lines = [f"duration: {duration:.4f} s", header, "-" * len(header)]
    for axis, name in enumerate(joint_names):
        row = (
            f"{name:<10}{peak_velocity[axis]:>12.4g}{peak_acceleration[axis]:>12.4g}"
            f"{peak_jerk[axis]:>12.4g}"
        )
        if limits is not None:
            v_lim, a_lim, j_lim = (limit[axis] for limit in limits)
            row += (
                f"{100 * peak_velocity[axis] / v_lim:>8.1f}%"
                f"{100 * peak_acceleration[axis] / a_lim:>8.1f}%"
                f"{100 * peak_jerk[axis] / j_lim:>8.1f}%"
            )
        lines.append(row)
    lines.append("units: m/s, m/s^2, m/s^3 (X, Y, Z); rad/s, rad/s^2, rad/s^3 (Q)")
    return "\n".join(lines)
