"""Multi-axis trajectories and their uniform sampling.

A :class:`Trajectory` maps time (s) to joint positions, velocities and accelerations for a
fixed tuple of joints.  :class:`JointSpaceTrajectory` is the joint-space implementation: one
independent :class:`~arm_traj_planner.profiles.Profile1D` per joint, all starting at t = 0 (a
joint whose profile is shorter than the trajectory rests at its goal afterwards).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from arm_traj_planner.profiles import Profile1D, ProfileError

__all__ = ["JointSpaceTrajectory", "Samples", "Trajectory", "sample"]

FloatArray = NDArray[np.float64]

# A uniform sample closer than this to the end point would be a near-duplicate of it (and give
# a near-zero time step to whoever differentiates the samples), so it is dropped.
END_SAMPLE_GAP = 1e-9  # s


@runtime_checkable
class Trajectory(Protocol):
    """A multi-joint rest-to-rest trajectory starting at t = 0 and ending at ``duration``."""

    @property
    def joint_names(self) -> tuple[str, ...]:
        """Names of the joints, in the column order of every returned array."""
        ...

    @property
    def duration(self) -> float:
        """Time from start to end, s."""
        ...

    def at_time(self, t: ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray]:
        """(positions, velocities, accelerations) at ``t`` (s).

        Scalar t gives three (n_joints,) arrays; t of shape (N,) gives three (N, n_joints).
        """
        ...

    def jerk_at(self, t: ArrayLike) -> FloatArray:
        """Joint jerks at ``t`` (s), shaped like the arrays of :meth:`at_time`."""
        ...


@dataclass(frozen=True)
class JointSpaceTrajectory:
    """One 1-D profile per joint, all starting together at t = 0.

    Attributes:
        joint_names: unique joint names, e.g. ("x", "y", "z", "q").
        profiles: one profile per joint, same order as ``joint_names``.
    """

    joint_names: tuple[str, ...]
    profiles: tuple[Profile1D, ...]

    def __post_init__(self) -> None:
        names = tuple(self.joint_names)
        profiles = tuple(self.profiles)
        if not names:
            raise ProfileError("joint_names must not be empty")
        if len(set(names)) != len(names):
            raise ProfileError(f"joint_names must be unique, got {names!r}")
        if len(profiles) != len(names):
            raise ProfileError(
                f"profiles must have one entry per joint name ({len(names)}), got {len(profiles)}"
            )
        # Accept lists from callers but store tuples so the dataclass stays hashable/immutable.
        object.__setattr__(self, "joint_names", names)
        object.__setattr__(self, "profiles", profiles)

    @property
    def duration(self) -> float:
        """Longest profile duration, s."""
        return max(profile.duration for profile in self.profiles)

    @property
    def start(self) -> FloatArray:
        """Start positions per joint (profile q0), joint units."""
        return np.array([profile.q0 for profile in self.profiles], dtype=np.float64)

    @property
    def goal(self) -> FloatArray:
        """Goal positions per joint (profile q1), joint units."""
        return np.array([profile.q1 for profile in self.profiles], dtype=np.float64)

    @property
    def peak_velocity(self) -> FloatArray:
        """Analytic peak |velocity| per joint, joint units/s."""
        return np.array([profile.peak_velocity for profile in self.profiles], dtype=np.float64)

    @property
    def peak_acceleration(self) -> FloatArray:
        """Analytic peak |acceleration| per joint, joint units/s^2."""
        return np.array([profile.peak_acceleration for profile in self.profiles], dtype=np.float64)

    @property
    def peak_jerk(self) -> FloatArray:
        """Analytic peak |jerk| per joint, joint units/s^3 (inf for trapezoid joints)."""
        return np.array([profile.peak_jerk for profile in self.profiles], dtype=np.float64)

    def at_time(self, t: ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray]:
        """(positions, velocities, accelerations) at ``t`` (s); joints along the last axis."""
        times = np.asarray(t, dtype=np.float64)
        per_joint = [profile.at_time(times) for profile in self.profiles]
        positions = np.stack([values[0] for values in per_joint], axis=-1)
        velocities = np.stack([values[1] for values in per_joint], axis=-1)
        accelerations = np.stack([values[2] for values in per_joint], axis=-1)
        return positions, velocities, accelerations

    def jerk_at(self, t: ArrayLike) -> FloatArray:
        """Joint jerks at ``t`` (s); joints along the last axis."""
        times = np.asarray(t, dtype=np.float64)
        return np.stack([profile.jerk_at(times) for profile in self.profiles], axis=-1)


@dataclass(frozen=True)
class Samples:
    """A trajectory sampled in time.

    Attributes:
        time: (N,) strictly increasing sample times, s; time[0] = 0, time[-1] = duration.
        positions: (N, n_joints) joint positions, joint units.
        velocities: (N, n_joints) joint velocities, joint units/s.
        accelerations: (N, n_joints) joint accelerations, joint units/s^2.
    """

    time: FloatArray
    positions: FloatArray
    velocities: FloatArray
    accelerations: FloatArray


def sample_times(duration: float, rate_hz: float = 100.0) -> FloatArray:
    """Uniform times k / rate_hz from 0 plus the exact end point ``duration``, s.

    A uniform time within 1e-9 s of the end is dropped in favour of the end point itself
    (so a duration that is a multiple of the period gives no duplicate).  t = 0 is always
    kept; a zero duration gives the single time 0.
    """
    rate = float(rate_hz)
    if not math.isfinite(rate) or rate <= 0.0:
        raise ProfileError(f"rate_hz must be finite and > 0, got {rate_hz!r}")
    end = float(duration)
    if not math.isfinite(end) or end < 0.0:
        raise ProfileError(f"duration must be finite and >= 0, got {duration!r}")
    if end == 0.0:
        return np.zeros(1)
    # k / rate (not k * period) keeps each time correctly rounded, e.g. 37 / 100 = 0.37.
    count = math.ceil(end * rate) + 1
    uniform = np.arange(count, dtype=np.float64) / rate
    keep = uniform < end - END_SAMPLE_GAP
    keep[0] = True  # t = 0 is a required sample even for a sub-nanosecond trajectory
    return np.append(uniform[keep], end)


def sample(trajectory: Trajectory, rate_hz: float = 100.0) -> Samples:
    """Sample ``trajectory`` uniformly at ``rate_hz`` (Hz) from 0, plus its exact end point.

    Raises:
        ProfileError: if rate_hz is not finite and > 0.
    """
    times = sample_times(trajectory.duration, rate_hz)
    positions, velocities, accelerations = trajectory.at_time(times)
    return Samples(times, positions, velocities, accelerations)
