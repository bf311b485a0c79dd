"""Tests of the 1-D rest-to-rest profiles in arm_traj_planner.profiles.

Property tests use a seeded numpy generator (deterministic, fast) over realistic gantry moves:
|D| in 1e-4..1 units, v_max 0.05..3, a_max 0.1..20, j_max 1..200 (log-uniform).
"""

from __future__ import annotations

import math
from collections.abc import Iterator

import numpy as np
import pytest

from arm_traj_planner.profiles import (
    AxisLimits,
    Cycloidal,
    DoubleS,
    InfeasibleError,
    Profile1D,
    ProfileError,
    cycloidal_least_peak_acceleration,
    least_peak_acceleration,
    least_peak_acceleration_with_jerk_limit,
    least_peak_jerk,
    shortest_duration,
)

RELATIVE_SLACK = 1e-9  # allowed relative excess of a limit / analytic peak
SAMPLE_PERIOD = 1e-3  # s, the 1 kHz grid of the property tests
N_MOVES = 500


# ---------------------------------------------------------------------------------------------
# helpers
# ---------------------------------------------------------------------------------------------


def log_uniform(rng: np.random.Generator, low: float, high: float) -> float:
    return float(np.exp(rng.uniform(math.log(low), math.log(high))))


def random_moves(seed: int, count: int = N_MOVES) -> Iterator[tuple[float, float, AxisLimits]]:
    """(q0, q1, limits) triples; ~10% of them without jerk limit."""
    rng = np.random.default_rng(seed)
    for _ in range(count):
        q0 = float(rng.uniform(-1.0, 1.0))
        distance = log_uniform(rng, 1e-4, 1.0) * (1.0 if rng.random() < 0.5 else -1.0)
        j_max = math.inf if rng.random() < 0.1 else log_uniform(rng, 1.0, 200.0)
        limits = AxisLimits(log_uniform(rng, 0.05, 3.0), log_uniform(rng, 0.1, 20.0), j_max)
        yield q0, q0 + distance, limits


def grid_1khz(profile: Profile1D) -> np.ndarray:
    """1 kHz times over the move plus every segment boundary / peak time and the end."""
    extra = np.asarray(getattr(profile, "breakpoints", ()), dtype=np.float64)
    uniform = np.arange(0.0, profile.duration, SAMPLE_PERIOD)
    return np.unique(np.concatenate([uniform, extra, [profile.duration]]))


def fine_grid(profile: Profile1D, points: int = 1001) -> np.ndarray:
    """``points`` uniform times plus all breakpoints, so no interval straddles a breakpoint."""
    extra = np.asarray(getattr(profile, "breakpoints", ()), dtype=np.float64)
    return np.unique(np.concatenate([np.linspace(0.0, profile.duration, points), extra]))


def check_profile(profile: Profile1D, limits: AxisLimits | None = None) -> None:
    """Endpoint exactness, analytic peaks vs samples, derivative consistency, limits.

    With ``limits`` also check that the profile (analytically and sampled) stays within them.
    """
    q0, q1, duration = profile.q0, profile.q1, profile.duration
    distance = abs(q1 - q0)
    position_scale = max(abs(q0), abs(q1), distance, 1e-300)

    # --- end points: exact rest at both ends and beyond them.
    outside = np.array([-1.0, 0.0, duration, duration + 1.0])
    position, velocity, acceleration = profile.at_time(outside)
    assert position[0] == q0 and position[1] == q0
    assert position[2] == q1 and position[3] == q1
    assert np.all(velocity == 0.0) and np.all(acceleration == 0.0)
    assert np.all(profile.jerk_at(outside[[0, 3]]) == 0.0)
    # Just before the end the decel part is evaluated relative to q1: no accumulated error.
    near_end = profile.at_time(duration * (1.0 - 1e-15))[0]
    assert abs(near_end - q1) <= 1e-12 * position_scale

    # --- sampled peaks agree with the analytic ones (peaks sit on breakpoints or plateaus).
    times = grid_1khz(profile)
    position, velocity, acceleration = profile.at_time(times)
    jerk = profile.jerk_at(times)
    assert position.shape == velocity.shape == acceleration.shape == jerk.shape == times.shape
    assert np.all(np.isfinite(position)) and np.all(np.isfinite(velocity))
    peak_v, peak_a, peak_j = profile.peak_velocity, profile.peak_acceleration, profile.peak_jerk
    assert abs(np.max(np.abs(velocity)) - peak_v) <= RELATIVE_SLACK * peak_v
    assert abs(np.max(np.abs(acceleration)) - peak_a) <= RELATIVE_SLACK * peak_a
    if math.isfinite(peak_j):
        assert abs(np.max(np.abs(jerk)) - peak_j) <= RELATIVE_SLACK * peak_j
        # Acceleration is continuous: it cannot change faster than the peak jerk between
        # consecutive samples.
        jumps = np.abs(np.diff(acceleration))
        assert np.all(jumps <= peak_j * np.diff(times) * (1.0 + 1e-6) + 1e-12 * peak_a)
    # Monotone motion towards the goal (rest-to-rest profiles here never reverse).
    direction = np.sign(q1 - q0)
    assert np.all(direction * velocity >= 0.0)

    # --- universal lower bounds for rest-to-rest moves.
    if distance > 0.0:
        assert peak_a >= least_peak_acceleration(distance, duration) * (1.0 - RELATIVE_SLACK)
        if math.isfinite(peak_j):
            assert peak_j >= least_peak_jerk(distance, duration) * (1.0 - RELATIVE_SLACK)
        assert peak_v >= distance / duration * (1.0 - RELATIVE_SLACK)

    # --- limits.
    if limits is not None:
        ratios = profile.limit_ratios(limits)  # type: ignore[attr-defined]
        assert max(ratios) <= 1.0 + 3 * RELATIVE_SLACK, ratios
        bound = 1.0 + 3 * RELATIVE_SLACK
        assert np.max(np.abs(velocity)) <= limits.v_max * bound
        assert np.max(np.abs(acceleration)) <= limits.a_max * bound
        assert np.max(np.abs(jerk)) <= limits.j_max * bound

    check_derivatives(profile)


def assert_close(actual: np.ndarray, desired: np.ndarray, tolerance: float) -> None:
    """|actual - desired| <= tolerance everywhere (cheaper than np.testing in hot loops)."""
    error = np.abs(actual - desired)
    worst = int(np.argmax(error))
    assert error[worst] <= tolerance, (worst, actual[worst], desired[worst], tolerance)


def check_derivatives(profile: Profile1D) -> None:
    """Velocity is d(position)/dt, acceleration d(velocity)/dt, jerk d(acceleration)/dt.

    On intervals that do not straddle a breakpoint the double-S is a cubic, so Simpson's rule
    (position from velocity) and the midpoint rule (velocity from acceleration, acceleration
    from jerk) are exact up to round-off.  The cycloidal profile gets its quadrature error
    bound added: |v''''| <= peak_a w^3, |a''| <= peak_a w^2, |j''| <= peak_j w^2, with w the
    angular rate 2 pi / (shortest ramp time).
    """
    times = fine_grid(profile)
    mids = 0.5 * (times[:-1] + times[1:])
    steps = np.diff(times)
    position, velocity, acceleration = profile.at_time(times)
    _, mid_velocity, mid_acceleration = profile.at_time(mids)
    mid_jerk = profile.jerk_at(mids)
    position_scale = max(abs(profile.q0), abs(profile.q1), abs(profile.q1 - profile.q0))
    peak_v, peak_a, peak_j = profile.peak_velocity, profile.peak_acceleration, profile.peak_jerk
    # Times near T carry an absolute round-off of ~ulp(T); a derivative of size X times it is
    # the unavoidable error of a quantity whose derivative is X.
    time_roundoff = 8.0 * np.finfo(float).eps * profile.duration

    if isinstance(profile, Cycloidal):
        ramp = min(profile.accel_end, 1.0 - profile.cruise_end) * profile.duration
        rate = 2.0 * math.pi / ramp
        step = float(np.max(steps))
        simpson_error = step**5 / 2880.0 * peak_a * rate**3
        midpoint_v_error = step**3 / 24.0 * peak_a * rate**2
        midpoint_a_error = step**3 / 24.0 * peak_j * rate**2
    else:
        simpson_error = midpoint_v_error = midpoint_a_error = 0.0

    simpson = steps / 6.0 * (velocity[:-1] + 4.0 * mid_velocity + velocity[1:])
    assert_close(
        np.diff(position),
        simpson,
        1e-13 * position_scale + peak_v * time_roundoff + 1.01 * simpson_error,
    )
    assert_close(
        np.diff(velocity),
        steps * mid_acceleration,
        1e-12 * peak_v + peak_a * time_roundoff + 1.01 * midpoint_v_error,
    )
    if math.isfinite(peak_j):
        assert_close(
            np.diff(acceleration),
            steps * mid_jerk,
            1e-12 * peak_a + peak_j * time_roundoff + 1.01 * midpoint_a_error,
        )


# ---------------------------------------------------------------------------------------------
# time_optimal: hand-computed cases (numbers worked out by hand from Biagiotti sec. 3.4.1)
# ---------------------------------------------------------------------------------------------


LIMITS = AxisLimits(v_max=5.0, a_max=10.0, j_max=30.0)


def test_time_optimal_reaches_v_and_a() -> None:
    # v J = 150 >= a^2 = 100: Tj = a/J = 1/3, Ta = Tj + v/a = 5/6; Tv = 10/5 - 5/6 = 7/6.
    profile = DoubleS.time_optimal(0.0, 10.0, LIMITS)
    assert profile.accel_jerk_time == pytest.approx(1 / 3, rel=1e-15)
    assert profile.accel_time == pytest.approx(5 / 6, rel=1e-15)
    assert profile.cruise_time == pytest.approx(7 / 6, rel=1e-15)
    assert profile.decel_time == profile.accel_time
    assert profile.duration == pytest.approx(17 / 6, rel=1e-15)
    assert profile.peak_velocity == pytest.approx(5.0, rel=1e-14)
    assert profile.peak_acceleration == pytest.approx(10.0, rel=1e-14)
    assert profile.peak_jerk == pytest.approx(30.0, rel=1e-14)
    check_profile(profile, LIMITS)


def test_time_optimal_v_not_reached() -> None:
    # D = 3 < v Ta = 25/6: no cruise.  a reached: Ta = (a^2/J + sqrt(a^4/J^2 + 4 D a)) / (2a)
    # = (10/3 + sqrt(100/9 + 120)) / 20 = 0.7391854679..., >= 2 Tj = 2/3.
    profile = DoubleS.time_optimal(0.0, 3.0, LIMITS)
    expected_ramp = (10 / 3 + math.sqrt(100 / 9 + 120)) / 20
    assert expected_ramp == pytest.approx(0.739185467910589, rel=1e-12)
    assert profile.cruise_time == 0.0
    assert profile.accel_time == pytest.approx(expected_ramp, rel=1e-14)
    assert profile.accel_jerk_time == pytest.approx(1 / 3, rel=1e-15)
    assert profile.peak_velocity == pytest.approx(3.0 / expected_ramp, rel=1e-14)  # 4.0585 < 5
    assert profile.peak_velocity < LIMITS.v_max
    assert profile.peak_acceleration == pytest.approx(10.0, rel=1e-12)
    check_profile(profile, LIMITS)


def test_time_optimal_a_not_reached() -> None:
    # v J = 30 < a^2 = 100: the ramp to v = 1 cannot reach a; Tj = sqrt(v/J), Ta = 2 Tj,
    # peak a = sqrt(v J) = sqrt(30); Tv = D/v - Ta = 2 - 2 sqrt(1/30).
    limits = AxisLimits(v_max=1.0, a_max=10.0, j_max=30.0)
    profile = DoubleS.time_optimal(0.0, 2.0, limits)
    assert profile.accel_jerk_time == pytest.approx(math.sqrt(1 / 30), rel=1e-15)
    assert profile.accel_time == pytest.approx(2 * math.sqrt(1 / 30), rel=1e-15)
    assert profile.cruise_time == pytest.approx(2 - 2 * math.sqrt(1 / 30), rel=1e-15)
    assert profile.peak_velocity == pytest.approx(1.0, rel=1e-14)
    assert profile.peak_acceleration == pytest.approx(math.sqrt(30), rel=1e-14)
    check_profile(profile, limits)


def test_time_optimal_neither_v_nor_a() -> None:
    # D = 0.01: case 2 gives Ta = (10/3 + sqrt(100/9 + 0.4))/20 = 0.336 < 2/3, so neither a nor
    # v is reached: 4-segment profile Tj = (D / (2J))^(1/3) = (1/6000)^(1/3), T = 4 Tj.
    profile = DoubleS.time_optimal(0.0, 0.01, LIMITS)
    jerk_time = (1 / 6000) ** (1 / 3)
    assert profile.accel_jerk_time == pytest.approx(jerk_time, rel=1e-14)
    assert profile.accel_time == pytest.approx(2 * jerk_time, rel=1e-14)
    assert profile.cruise_time == 0.0
    assert profile.duration == pytest.approx(0.2201284832596418, rel=1e-12)
    assert profile.peak_jerk == pytest.approx(30.0, rel=1e-12)
    assert profile.peak_acceleration == pytest.approx(30.0 * jerk_time, rel=1e-12)  # 1.65 < 10
    assert profile.peak_velocity == pytest.approx(30.0 * jerk_time**2, rel=1e-12)  # 0.091 < 5
    check_profile(profile, LIMITS)


def test_time_optimal_trapezoid_and_triangle() -> None:
    limits = AxisLimits(5.0, 10.0, math.inf)
    # Trapezoid: Ta = v/a = 0.5, Tv = 10/5 - 0.5 = 1.5 (Eq. 11 with T = 2.5).
    trapezoid = DoubleS.time_optimal(0.0, 10.0, limits)
    assert (trapezoid.accel_time, trapezoid.accel_jerk_time) == (0.5, 0.0)
    assert trapezoid.cruise_time == pytest.approx(1.5, rel=1e-15)
    assert trapezoid.peak_jerk == math.inf
    check_profile(trapezoid, limits)
    # Eq. 11 evaluated directly, one sample per segment:
    # s = a t^2 / 2;  v t - v^2 / (2a);  (2 a v T - 2 v^2 - a^2 (t - T)^2) / (2a)
    t = np.array([0.3, 1.0, 2.2])
    period, v, a = 2.5, 5.0, 10.0
    eq11 = np.array(
        [
            0.5 * a * t[0] ** 2,
            v * t[1] - v**2 / (2 * a),
            (2 * a * v * period - 2 * v**2 - a**2 * (t[2] - period) ** 2) / (2 * a),
        ]
    )
    np.testing.assert_allclose(trapezoid.at_time(t)[0], eq11, rtol=1e-14)
    # Triangle: D = 1 < v^2/a = 2.5, Ta = sqrt(D/a), peak v = sqrt(D a).
    triangle = DoubleS.time_optimal(0.0, 1.0, limits)
    assert triangle.accel_time == pytest.approx(math.sqrt(0.1), rel=1e-15)
    assert triangle.cruise_time == 0.0
    assert triangle.peak_velocity == pytest.approx(math.sqrt(10.0), rel=1e-14)
    check_profile(triangle, limits)


def test_time_optimal_biagiotti_style_example() -> None:
    # Biagiotti & Melchiorri's examples use v_max = 5, a_max = 10, j_max = 30 on q1 - q0 = 10
    # (ex. 3.9 with v0 = 1); from rest the same limits give Ta = Td = 0.8333, Tj = 0.3333,
    # Tv = 1.1667, T = 2.8333 (the numbers the book's algorithm produces for v0 = v1 = 0).
    profile = DoubleS.time_optimal(0.0, 10.0, LIMITS)
    assert round(profile.accel_time, 4) == 0.8333
    assert round(profile.accel_jerk_time, 4) == 0.3333
    assert round(profile.cruise_time, 4) == 1.1667
    assert round(profile.duration, 4) == 2.8333


def test_time_optimal_negative_move_mirrors() -> None:
    forward = DoubleS.time_optimal(1.0, 4.0, LIMITS)
    backward = DoubleS.time_optimal(4.0, 1.0, LIMITS)
    assert backward.duration == forward.duration
    t = np.linspace(0.0, forward.duration, 101)
    pf, vf, af = forward.at_time(t)
    pb, vb, ab = backward.at_time(t)
    np.testing.assert_allclose(pb, 5.0 - pf, rtol=0, atol=1e-14)
    np.testing.assert_allclose(vb, -vf, rtol=0, atol=1e-14)
    np.testing.assert_allclose(ab, -af, rtol=0, atol=1e-13)
    np.testing.assert_allclose(backward.jerk_at(t), -forward.jerk_at(t), rtol=0, atol=1e-12)
    check_profile(backward, LIMITS)


def test_zero_moves_are_rest() -> None:
    profiles: list[Profile1D] = [
        DoubleS.time_optimal(0.3, 0.3, LIMITS),
        DoubleS.synchronized(0.3, 0.3, LIMITS, 2.0),
        DoubleS.min_peak_acceleration(0.3, 0.3, LIMITS, 2.0),
        DoubleS.fixed_time(0.3, 0.3, 2.0, 0.3, 0.3, 0.5, 1.0),
        DoubleS.fixed_time(0.3, 0.3, 2.0, 0.3, 0.3, 0.0, 0.0),
        Cycloidal(0.3, 0.3, 2.0, 0.2, 0.7),
    ]
    assert profiles[0].duration == 0.0
    assert profiles[1].duration == 2.0 and profiles[2].duration == 2.0
    t = np.linspace(-1.0, 3.0, 41)
    for profile in profiles:
        position, velocity, acceleration = profile.at_time(t)
        assert np.all(position == 0.3)
        assert np.all(velocity == 0.0) and np.all(acceleration == 0.0)
        assert np.all(profile.jerk_at(t) == 0.0)
        assert (profile.peak_velocity, profile.peak_acceleration, profile.peak_jerk) == (0, 0, 0)
    assert shortest_duration(0.3, 0.3, LIMITS, "cycloidal") == 0.0


def test_scalar_and_shaped_time() -> None:
    profile = DoubleS.time_optimal(0.0, 1.0, LIMITS)
    position, velocity, acceleration = profile.at_time(0.1)
    assert np.shape(position) == np.shape(velocity) == np.shape(acceleration) == ()
    grid = np.linspace(0.0, profile.duration, 12).reshape(3, 4)
    assert all(value.shape == (3, 4) for value in profile.at_time(grid))
    assert profile.jerk_at(grid).shape == (3, 4)
    assert float(profile.at_time(0.1)[0]) == profile.at_time(np.array([0.1]))[0][0]


# ---------------------------------------------------------------------------------------------
# property tests over random moves
# ---------------------------------------------------------------------------------------------


def test_time_optimal_random_moves() -> None:
    for q0, q1, limits in random_moves(seed=1):
        profile = DoubleS.time_optimal(q0, q1, limits)
        check_profile(profile, limits)
        # Time-optimal: some limit is active (otherwise the profile could be faster).  v and a
        # need not be, but the jerk limit (or, for trapezoids, a_max) always is.
        ratios = profile.limit_ratios(limits)
        if math.isinf(limits.j_max):
            assert ratios[1] == pytest.approx(1.0, rel=1e-12)
        else:
            assert ratios[2] == pytest.approx(1.0, rel=1e-12)
        assert shortest_duration(q0, q1, limits, "scurve") == profile.duration
        trapezoid = shortest_duration(q0, q1, limits, "trapezoid")
        assert trapezoid <= profile.duration


def test_synchronized_random_moves() -> None:
    rng = np.random.default_rng(2)
    for q0, q1, limits in random_moves(seed=2):
        shortest = DoubleS.time_optimal(q0, q1, limits).duration
        duration = shortest * float(rng.uniform(1.0, 5.0))
        profile = DoubleS.synchronized(q0, q1, limits, duration)
        assert profile.duration == pytest.approx(duration, rel=1e-12)
        assert profile.accel_time == profile.decel_time
        check_profile(profile, limits)


def test_synchronized_at_exactly_shortest_duration() -> None:
    for q0, q1, limits in random_moves(seed=3, count=50):
        fastest = DoubleS.time_optimal(q0, q1, limits)
        for factor in (1.0, 1.0 - 0.5e-9, 1.0 + 1e-12, 1.0 + 1e-6):
            profile = DoubleS.synchronized(q0, q1, limits, fastest.duration * factor)
            assert profile.duration == pytest.approx(fastest.duration * factor, rel=1e-12)
            assert max(profile.limit_ratios(limits)) <= 1.0 + 4e-9


def test_min_peak_acceleration_random_moves() -> None:
    rng = np.random.default_rng(4)
    for q0, q1, limits in random_moves(seed=4):
        distance = abs(q1 - q0)
        shortest = DoubleS.time_optimal(q0, q1, limits).duration
        duration = shortest * float(rng.uniform(1.0, 5.0))
        profile = DoubleS.min_peak_acceleration(q0, q1, limits, duration)
        assert profile.duration == pytest.approx(duration, rel=1e-12)
        check_profile(profile, limits)
        # Never worse than the synchronized profile for the same duration and limits.
        synchronized = DoubleS.synchronized(q0, q1, limits, duration)
        assert profile.peak_acceleration <= synchronized.peak_acceleration * (1 + 1e-9)
        if 2.0 * distance / duration <= limits.v_max:
            # Uncapped: the closed form a*(J) of the brief.
            expected = least_peak_acceleration_with_jerk_limit(distance, duration, limits.j_max)
            assert profile.peak_acceleration == pytest.approx(expected, rel=1e-9)
            assert profile.cruise_time == 0.0
        else:
            # Velocity capped: cruise exactly at v_max.
            assert profile.peak_velocity == pytest.approx(limits.v_max, rel=1e-12)
            assert profile.cruise_time > 0.0


@pytest.mark.slow
def test_fixed_time_random_parameters() -> None:
    rng = np.random.default_rng(5)
    for _ in range(N_MOVES):
        q0 = float(rng.uniform(-1, 1))
        q1 = q0 + log_uniform(rng, 1e-4, 1.0) * float(rng.choice([-1.0, 1.0]))
        duration = log_uniform(rng, 0.05, 5.0)
        accel_fraction = float(rng.uniform(1e-3, 1.0))
        decel_fraction = float(rng.uniform(1e-3, 1.0)) * (1.0 - accel_fraction)
        shares = rng.uniform(0.0, 1.0, size=2)
        shares[rng.random(2) < 0.1] = 0.0  # some trapezoid-style steps
        shares[rng.random(2) < 0.1] = 1.0  # and some 5-segment ramps
        profile = DoubleS.fixed_time(
            q0, q1, duration, accel_fraction, decel_fraction, float(shares[0]), float(shares[1])
        )
        assert profile.duration == pytest.approx(duration, rel=1e-14)
        check_profile(profile)


def test_fixed_time_full_fraction_has_no_cruise() -> None:
    profile = DoubleS.fixed_time(0.0, 1.0, 2.0, 0.5, 0.5, 1.0, 1.0)
    assert profile.cruise_time == 0.0
    # 4-segment symmetric with Tj = T/4: the least-jerk profile 32 D / T^3.
    assert profile.peak_jerk == pytest.approx(least_peak_jerk(1.0, 2.0), rel=1e-14)
    assert profile.peak_acceleration == pytest.approx(8.0 * 1.0 / 2.0**2, rel=1e-14)
    trapezoid = DoubleS.fixed_time(0.0, 1.0, 2.0, 0.5, 0.5, 0.0, 0.0)
    assert trapezoid.peak_acceleration == pytest.approx(least_peak_acceleration(1.0, 2.0))
    assert trapezoid.peak_jerk == math.inf


@pytest.mark.slow
def test_cycloidal_random_parameters() -> None:
    rng = np.random.default_rng(6)
    for _ in range(N_MOVES):
        q0 = float(rng.uniform(-1, 1))
        q1 = q0 + log_uniform(rng, 1e-4, 1.0) * float(rng.choice([-1.0, 1.0]))
        duration = log_uniform(rng, 0.05, 5.0)
        accel_end = float(rng.uniform(0.02, 0.98))
        cruise_end = accel_end + float(rng.uniform(0.0, 0.98)) * (0.98 - accel_end)
        if rng.random() < 0.1:
            cruise_end = accel_end  # no cruise
        profile = Cycloidal(q0, q1, duration, accel_end, cruise_end)
        check_profile(profile)
        distance = abs(q1 - q0)
        assert profile.peak_acceleration >= cycloidal_least_peak_acceleration(
            distance, duration
        ) * (1.0 - 1e-12)


@pytest.mark.slow
def test_cycloidal_time_optimal_random_moves() -> None:
    for q0, q1, limits in random_moves(seed=7):
        profile = Cycloidal.time_optimal(q0, q1, limits)
        check_profile(profile, limits)
        assert profile.duration == shortest_duration(q0, q1, limits, "cycloidal")
        assert profile.accel_end == pytest.approx(1.0 - profile.cruise_end, rel=1e-12)
        # Shortest: some limit is active.
        assert max(profile.limit_ratios(limits)) == pytest.approx(1.0, rel=1e-9)


# ---------------------------------------------------------------------------------------------
# closed forms versus brute force
# ---------------------------------------------------------------------------------------------


def test_cycloidal_closed_forms() -> None:
    # Eq. 26 and the peak acceleration with t1 = t2 = 0.5: 8 D / T^2.
    profile = Cycloidal(0.0, 0.6, 2.0, 0.5, 0.5)
    assert profile.peak_velocity == pytest.approx(2 * 0.6 / (1 + 0.5 - 0.5) / 2.0, rel=1e-15)
    assert profile.peak_acceleration == pytest.approx(8 * 0.6 / 4.0, rel=1e-15)
    assert profile.peak_acceleration == cycloidal_least_peak_acceleration(0.6, 2.0)
    # Eq. 24: D = v (t1/2 + (t2 - t1) + (1 - t2)/2); also from the sampled velocity integral.
    asymmetric = Cycloidal(0.0, 0.6, 2.0, 0.2, 0.7)
    v_normalised = asymmetric.peak_velocity * 2.0
    assert v_normalised * (0.1 + 0.5 + 0.15) == pytest.approx(0.6, rel=1e-15)
    t = np.linspace(0.0, 2.0, 20001)
    velocity = asymmetric.at_time(t)[1]
    integral = float(np.sum(0.5 * (velocity[1:] + velocity[:-1]) * np.diff(t)))
    assert integral == pytest.approx(0.6, rel=1e-7)
    # Velocity follows Eq. 22 with theta1 = 2 pi t/t1 (normalised time).
    tau = np.array([0.05, 0.1, 0.15])
    theta = 2 * math.pi * tau / 0.2
    expected = v_normalised / (2 * math.pi) * (theta - np.sin(theta)) / 2.0
    np.testing.assert_allclose(asymmetric.at_time(tau * 2.0)[1], expected, rtol=1e-13)
    # Decel branch with theta2 = 2 pi (1 - tau)/(1 - t2).
    tau = np.array([0.75, 0.85, 0.95])
    theta = 2 * math.pi * (1 - tau) / 0.3
    expected = v_normalised / (2 * math.pi) * (theta - np.sin(theta)) / 2.0
    np.testing.assert_allclose(asymmetric.at_time(tau * 2.0)[1], expected, rtol=1e-13)


def test_cycloidal_grid_never_beats_eight_d_over_t_squared() -> None:
    distance, duration = 0.37, 1.3
    bound = cycloidal_least_peak_acceleration(distance, duration)
    best = math.inf
    for accel_end in np.linspace(0.01, 0.99, 60):
        for cruise_end in np.linspace(accel_end, 0.99, 30):
            peak = Cycloidal(0.0, distance, duration, accel_end, cruise_end).peak_acceleration
            assert peak >= bound * (1.0 - 1e-12)
            best = min(best, peak)
    assert best <= bound * 1.01


def test_least_peak_acceleration_with_jerk_matches_brute_force() -> None:
    distance, duration = 0.5, 2.0
    rng = np.random.default_rng(10)
    # Symmetric shapes on a fine grid (the optimum is symmetric) ...
    symmetric = [
        (fraction, fraction, share, share)
        for fraction in np.linspace(0.02, 0.5, 49)
        for share in np.linspace(0.0, 1.0, 101)
    ]
    # ... and random asymmetric ones, which must never beat the closed form either.
    accel = rng.uniform(0.01, 0.99, 3000)
    asymmetric = [
        (a, d, s1, s2)
        for a, d, s1, s2 in zip(
            accel,
            rng.uniform(0.01, 1.0, 3000) * (1.0 - accel),
            rng.uniform(0.0, 1.0, 3000),
            rng.uniform(0.0, 1.0, 3000),
            strict=True,
        )
    ]
    shapes = [DoubleS.fixed_time(0.0, distance, duration, *p) for p in symmetric + asymmetric]
    peak_a = np.array([shape.peak_acceleration for shape in shapes])
    peak_j = np.array([shape.peak_jerk for shape in shapes])
    for j_max in (2.0, 4.0, 5.0, 10.0, 50.0, 1000.0):  # 32 D / T^3 = 2
        closed_form = least_peak_acceleration_with_jerk_limit(distance, duration, j_max)
        within = peak_j <= j_max
        assert np.all(peak_a[within] >= closed_form * (1.0 - 1e-12))
        if j_max > 2.0:  # at J = 32 D / T^3 exactly only one shape is feasible
            assert peak_a[within].min() <= closed_form * 1.03, j_max
        # and the constructor attains the closed form exactly within the jerk limit
        limits = AxisLimits(10.0, 100.0, j_max)
        optimum = DoubleS.min_peak_acceleration(0.0, distance, limits, duration)
        assert optimum.peak_acceleration == pytest.approx(closed_form, rel=1e-12)
        assert optimum.peak_jerk == pytest.approx(j_max, rel=1e-12)
        check_profile(optimum, limits)


def test_min_peak_acceleration_velocity_capped_matches_brute_force() -> None:
    # 2 D / T = 1 > v_max = 0.7: the optimum cruises at v_max.
    distance, duration = 1.0, 2.0
    limits = AxisLimits(v_max=0.7, a_max=100.0, j_max=20.0)
    optimum = DoubleS.min_peak_acceleration(0.0, distance, limits, duration)
    assert optimum.peak_velocity == pytest.approx(0.7, rel=1e-12)
    # hand check: Ta = T - D/v = 2 - 1/0.7; Tj = (Ta - sqrt(Ta^2 - 4 v/J))/2; A = J Tj
    ramp = 2.0 - 1.0 / 0.7
    jerk_time = (ramp - math.sqrt(ramp**2 - 4 * 0.7 / 20.0)) / 2
    assert optimum.peak_acceleration == pytest.approx(20.0 * jerk_time, rel=1e-12)
    best = math.inf
    for fraction in np.linspace(0.01, 0.5, 200):
        for share in np.linspace(0.0, 1.0, 101):
            profile = DoubleS.fixed_time(0.0, distance, duration, fraction, fraction, share, share)
            if max(profile.limit_ratios(limits)) <= 1.0:
                assert profile.peak_acceleration >= optimum.peak_acceleration * (1 - 1e-12)
                best = min(best, profile.peak_acceleration)
    assert best <= optimum.peak_acceleration * 1.03


def test_time_optimal_beats_brute_force_shapes() -> None:
    """No fixed_time shape, scaled to its own shortest duration within the limits, is faster.

    Peaks of a fixed_time shape scale as v ~ 1/T, a ~ 1/T^2, j ~ 1/T^3, so each shape's least
    feasible duration is closed-form; the time-optimal profile is in the family, so the grid
    minimum should also come close to it.
    """
    shapes = [
        DoubleS.fixed_time(0.0, 1.0, 1.0, accel, decel, accel_share, decel_share)
        for accel in np.linspace(0.02, 1.0, 50)
        for decel in (accel, *(np.linspace(0.02, 1.0 - accel, 4) if accel < 0.98 else ()))
        if accel + decel <= 1.0
        for accel_share in np.linspace(0.0, 1.0, 21)
        for decel_share in (accel_share, 1.0)
    ]
    peaks = np.array([[s.peak_velocity, s.peak_acceleration, s.peak_jerk] for s in shapes])
    for q0, q1, limits in random_moves(seed=8, count=40):
        distance = abs(q1 - q0)
        with np.errstate(invalid="ignore"):
            shape_durations = np.max(
                [
                    distance * peaks[:, 0] / limits.v_max,
                    np.sqrt(distance * peaks[:, 1] / limits.a_max),
                    np.cbrt(distance * peaks[:, 2] / limits.j_max),
                ],
                axis=0,
            )
        optimum = DoubleS.time_optimal(q0, q1, limits).duration
        assert np.nanmin(shape_durations) >= optimum * (1.0 - 1e-9)
        assert np.nanmin(shape_durations) <= optimum * 1.05


def test_cycloidal_shortest_beats_brute_force() -> None:
    accel_ends = np.linspace(0.01, 0.99, 99)
    shapes = [
        Cycloidal(0.0, 1.0, 1.0, t1, t2) for t1 in accel_ends for t2 in accel_ends if t2 >= t1
    ]
    peaks = np.array([[s.peak_velocity, s.peak_acceleration, s.peak_jerk] for s in shapes])
    for q0, q1, limits in random_moves(seed=9, count=40):
        distance = abs(q1 - q0)
        shape_durations = np.max(
            [
                distance * peaks[:, 0] / limits.v_max,
                np.sqrt(distance * peaks[:, 1] / limits.a_max),
                np.cbrt(distance * peaks[:, 2] / limits.j_max),
            ],
            axis=0,
        )
        optimum = shortest_duration(q0, q1, limits, "cycloidal")
        assert shape_durations.min() >= optimum * (1.0 - 1e-9)
        assert shape_durations.min() <= optimum * 1.02


def test_least_peak_closed_forms() -> None:
    assert least_peak_acceleration(2.0, 2.0) == 2.0
    assert least_peak_acceleration(-2.0, 2.0) == 2.0
    assert least_peak_jerk(2.0, 2.0) == 8.0
    assert cycloidal_least_peak_acceleration(2.0, 2.0) == 4.0
    # At the jerk boundary J = 32 D / T^3 the closed form is the 4-segment profile, a = 8D/T^2.
    assert least_peak_acceleration_with_jerk_limit(2.0, 2.0, 8.0) == pytest.approx(4.0)
    # Large J tends to the trapezoid bound 4 D / T^2; J = inf is exactly it.
    assert least_peak_acceleration_with_jerk_limit(2.0, 2.0, 1e12) == pytest.approx(2.0, rel=1e-9)
    assert least_peak_acceleration_with_jerk_limit(2.0, 2.0, math.inf) == 2.0
    with pytest.raises(ProfileError, match="j_max"):
        least_peak_acceleration_with_jerk_limit(2.0, 2.0, 7.9)


# ---------------------------------------------------------------------------------------------
# bad input
# ---------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("field", "kwargs"),
    [
        ("v_max", {"v_max": math.nan, "a_max": 1.0, "j_max": 1.0}),
        ("v_max", {"v_max": math.inf, "a_max": 1.0, "j_max": 1.0}),
        ("v_max", {"v_max": -1.0, "a_max": 1.0, "j_max": 1.0}),
        ("v_max", {"v_max": 0.0, "a_max": 1.0, "j_max": 1.0}),
        ("a_max", {"v_max": 1.0, "a_max": math.nan, "j_max": 1.0}),
        ("a_max", {"v_max": 1.0, "a_max": math.inf, "j_max": 1.0}),
        ("a_max", {"v_max": 1.0, "a_max": -2.0, "j_max": 1.0}),
        ("j_max", {"v_max": 1.0, "a_max": 1.0, "j_max": math.nan}),
        ("j_max", {"v_max": 1.0, "a_max": 1.0, "j_max": -math.inf}),
        ("j_max", {"v_max": 1.0, "a_max": 1.0, "j_max": 0.0}),
    ],
)
def test_bad_limits(field: str, kwargs: dict[str, float]) -> None:
    with pytest.raises(ProfileError, match=field):
        AxisLimits(**kwargs)


@pytest.mark.parametrize(
    ("name", "args"),
    [
        ("duration", (0.0, 0.5, 0.5, 0.5, 0.5)),
        ("duration", (-1.0, 0.5, 0.5, 0.5, 0.5)),
        ("duration", (math.nan, 0.5, 0.5, 0.5, 0.5)),
        ("accel_fraction", (1.0, 0.0, 0.5, 0.5, 0.5)),
        ("accel_fraction", (1.0, 1.1, 0.5, 0.5, 0.5)),
        ("accel_fraction", (1.0, math.nan, 0.5, 0.5, 0.5)),
        ("decel_fraction", (1.0, 0.5, -0.1, 0.5, 0.5)),
        ("accel_fraction \\+ decel_fraction", (1.0, 0.6, 0.5, 0.5, 0.5)),
        ("accel_jerk_share", (1.0, 0.5, 0.5, 1.5, 0.5)),
        ("accel_jerk_share", (1.0, 0.5, 0.5, math.nan, 0.5)),
        ("decel_jerk_share", (1.0, 0.5, 0.5, 0.5, -0.01)),
    ],
)
def test_bad_fixed_time(name: str, args: tuple[float, ...]) -> None:
    with pytest.raises(ProfileError, match=name):
        DoubleS.fixed_time(0.0, 1.0, *args)


def test_bad_direct_construction() -> None:
    with pytest.raises(ProfileError, match="q1"):
        DoubleS(0.0, math.nan, 1.0, 0.1, 0.0, 1.0, 0.1)
    with pytest.raises(ProfileError, match="accel_jerk_time"):
        DoubleS(0.0, 1.0, 1.0, 0.6, 0.0, 1.0, 0.1)
    with pytest.raises(ProfileError, match="cruise_time"):
        DoubleS(0.0, 1.0, 1.0, 0.1, -1.0, 1.0, 0.1)
    with pytest.raises(ProfileError, match="decel_time"):
        DoubleS(0.0, 1.0, 1.0, 0.1, 0.0, 0.0, 0.0)
    with pytest.raises(ProfileError, match="accel_end"):
        Cycloidal(0.0, 1.0, 1.0, 0.0, 0.5)
    with pytest.raises(ProfileError, match="cruise_end"):
        Cycloidal(0.0, 1.0, 1.0, 0.5, 0.4)
    with pytest.raises(ProfileError, match="cruise_end"):
        Cycloidal(0.0, 1.0, 1.0, 0.5, 1.0)
    with pytest.raises(ProfileError, match="duration"):
        Cycloidal(0.0, 1.0, 0.0, 0.5, 0.5)
    with pytest.raises(ProfileError, match="q0"):
        Cycloidal(math.inf, 1.0, 1.0, 0.5, 0.5)
    with pytest.raises(ProfileError, match="kind"):
        shortest_duration(0.0, 1.0, LIMITS, "quintic")
    with pytest.raises(ProfileError, match="duration"):
        DoubleS.synchronized(0.0, 1.0, LIMITS, 0.0)
    with pytest.raises(ProfileError, match="duration"):
        DoubleS.min_peak_acceleration(0.0, 1.0, LIMITS, -1.0)
    with pytest.raises(ProfileError, match="duration"):
        least_peak_acceleration(1.0, 0.0)


def test_too_short_duration_is_infeasible() -> None:
    shortest = DoubleS.time_optimal(0.0, 3.0, LIMITS).duration
    with pytest.raises(InfeasibleError) as caught:
        DoubleS.synchronized(0.0, 3.0, LIMITS, 0.99 * shortest)
    assert caught.value.shortest_duration == shortest
    assert isinstance(caught.value, ProfileError)
    with pytest.raises(InfeasibleError) as caught:
        DoubleS.min_peak_acceleration(0.0, 3.0, LIMITS, 0.99 * shortest)
    assert caught.value.shortest_duration == shortest
    # Just outside the 1e-9 slack is still infeasible; inside it is accepted.
    with pytest.raises(InfeasibleError):
        DoubleS.synchronized(0.0, 3.0, LIMITS, shortest * (1 - 2e-9))
    DoubleS.synchronized(0.0, 3.0, LIMITS, shortest * (1 - 0.5e-9))
    # The a_max-limited case of min_peak_acceleration: v is fine but a_max is too low.
    tight = AxisLimits(v_max=10.0, a_max=0.5, j_max=100.0)
    needed = DoubleS.time_optimal(0.0, 1.0, tight).duration
    with pytest.raises(InfeasibleError) as caught:
        DoubleS.min_peak_acceleration(0.0, 1.0, tight, needed * 0.9)
    assert caught.value.shortest_duration == needed
