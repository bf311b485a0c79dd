"""Input shapers, shaped profiles and the shaped family through plan()."""

from __future__ import annotations

import math

import numpy as np
import pytest

from arm_traj_planner import config as cfg
from arm_traj_planner.kinematics import GantryKinematics
from arm_traj_planner.payload import PayloadMode, PayloadModel
from arm_traj_planner.planner import PlanRequest, plan
from arm_traj_planner.profiles import DoubleS
from arm_traj_planner.shaped_family import band_design
from arm_traj_planner.shapers import (
    ShapedProfile,
    Shaper,
    binomial,
    ei,
    named_shaper,
    zv_product,
)

START = (0.1, 0.1, 0.05, 0.0)
GOAL = (0.4, 0.3, 0.15, math.pi / 2)
F, ZETA = 4.0, 0.02


@pytest.mark.parametrize("name", ["zv", "zvd", "zvdd", "ei", "ei2", "ei3"])
def test_named_shapers_are_positive_unit_trains_that_quiet_their_mode(name: str) -> None:
    shaper = named_shaper(name, F, ZETA)
    assert min(shaper.amplitudes) > 0 and math.fsum(shaper.amplitudes) == pytest.approx(1.0)
    # Zero vibration at f for the ZV family; the EI family keeps <= its 5 % tolerance (+ fit).
    limit = 1e-12 if name.startswith("zv") else 0.0505
    assert shaper.ratio([F], ZETA)[0] <= limit


def test_damped_zv_family_formulas() -> None:
    k = math.exp(-ZETA * math.pi / math.sqrt(1 - ZETA**2))
    half = 0.5 / (F * math.sqrt(1 - ZETA**2))
    zvd = named_shaper("zvd", F, ZETA)
    np.testing.assert_allclose(zvd.amplitudes, np.array([1, 2 * k, k * k]) / (1 + k) ** 2)
    np.testing.assert_allclose(zvd.times, [0, half, 2 * half])
    product = binomial(F, ZETA, 1).convolve(binomial(F, ZETA, 1))
    np.testing.assert_allclose(product.amplitudes, zvd.amplitudes)
    # ZV^n's ratio is ZV's to the n-th power.
    grid = np.linspace(3.0, 5.0, 11)
    np.testing.assert_allclose(
        binomial(F, ZETA, 5).ratio(grid, ZETA),
        binomial(F, ZETA, 1).ratio(grid, ZETA) ** 5,
        rtol=1e-9,
        atol=1e-15,
    )


def test_ei_matches_klippers_published_undamped_form() -> None:
    """At zeta = 0 Klipper's fit gives about [1+V, 2(1-V), 1+V] / 4 at [0, T/2, T]."""
    shaper = ei(F, 0.0)
    v = 0.05
    np.testing.assert_allclose(
        shaper.amplitudes, np.array([1 + v, 2 * (1 - v), 1 + v]) / 4, atol=2e-3
    )
    np.testing.assert_allclose(shaper.times, [0.0, 0.5 / F, 1.0 / F], rtol=1e-3)


def test_band_design_holds_the_band() -> None:
    mode = PayloadMode(F, ZETA, 0.1)
    ratios = band_design(mode)
    shaper = zv_product([F * r for r in ratios], ZETA)
    low, high = mode.band_edges_hz
    assert float(np.max(shaper.ratio(np.linspace(low, high, 101), ZETA))) <= 2e-4
    assert all(low <= F * r <= high for r in ratios)


def _random_base(rng: np.random.Generator) -> DoubleS:
    accel = rng.uniform(0.05, 0.6)
    decel = rng.uniform(0.05, 1.0 - accel)
    return DoubleS.fixed_time(
        rng.uniform(-1, 1),
        rng.uniform(-1, 1),
        rng.uniform(0.5, 4.0),
        accel,
        decel,
        rng.uniform(0.05, 1.0),
        rng.uniform(0.05, 1.0),
    )


def _random_shaper(rng: np.random.Generator) -> Shaper:
    count = int(rng.integers(1, 7))
    times = np.concatenate([[0.0], np.sort(rng.uniform(0.0, 0.8, count))])
    amplitudes = rng.uniform(0.05, 1.0, count + 1)
    return Shaper(tuple(times), tuple(amplitudes / amplitudes.sum()))


def test_shaping_never_raises_the_peaks_and_the_closed_form_peaks_are_exact() -> None:
    """60 random jerk-limited double-S profiles, each shaped by a random positive unit train:
    the shaped |v|, |a|, |j| (closed form, and sampled at 10 kHz) never exceed the base's, the
    move ends where the base does, and the closed-form peaks match the sampled ones."""
    rng = np.random.default_rng(9)
    for _ in range(60):
        base, shaper = _random_base(rng), _random_shaper(rng)
        shaped = ShapedProfile(base, shaper)
        t = np.linspace(0.0, shaped.duration, int(shaped.duration * 10000) + 1)
        _, v, a = shaped.at_time(t)
        j = shaped.jerk_at(t)
        for exact, sampled, original in (
            (shaped.peak_velocity, np.abs(v).max(), base.peak_velocity),
            (shaped.peak_acceleration, np.abs(a).max(), base.peak_acceleration),
            (shaped.peak_jerk, np.abs(j).max(), base.peak_jerk),
        ):
            assert exact <= original * (1 + 1e-12)
            assert sampled <= exact * (1 + 1e-9)
            assert sampled >= exact * (1 - 5e-3)  # 10 kHz sampling misses little of a peak
        end = shaped.at_time(np.array([shaped.duration]))
        assert end[0][0] == base.q1 and end[1][0] == 0.0 and end[2][0] == 0.0


# -- through plan() ----------------------------------------------------------------------------

CONFIG = cfg.build_config({"weight_vibration": 0.02})
MODEL = PayloadModel(PayloadMode(F, ZETA, 0.1), 0.05)


def _within_limits(result, config: cfg.PlannerConfig = CONFIG) -> None:
    t = np.append(np.arange(0.0, result.duration, 1e-3), result.duration)
    _, v, a = result.trajectory.at_time(t)
    j = result.trajectory.jerk_at(t)
    assert np.all(np.abs(v) <= np.array(config.max_velocity))
    assert np.all(np.abs(a) <= np.array(config.max_acceleration))
    assert np.all(np.abs(j) <= np.array(config.max_jerk))
    assert result.duration <= 3.0


@pytest.mark.parametrize("shaper", ["zv", "zvd", "zvdd", "ei", "ei2", "ei3", "auto", "optimized"])
def test_every_shaper_plans_within_budget_and_limits(shaper: str) -> None:
    result = plan(
        PlanRequest(
            start=START, goal=GOAL, profile="shaped", shaper=shaper, objective="weighted", seed=4
        ),
        CONFIG,
    )
    _within_limits(result)
    np.testing.assert_array_equal(result.samples.positions[-1], GOAL)


def test_residual_falls_when_the_optimiser_runs() -> None:
    """objective residual_vibration, fitness model: RTPPSO's result has a smaller worst
    residual over the band than where it started - on the shaped family (7 variables) from the
    closed-form band design at the paper's 7 x 9 budget, and on the plain S-curve family
    (12 variables) from the one-third baseline at 20 x 30 (at 7 x 9 the 12-D swarm finds
    nothing better than the baseline: a budget limit, not a model one)."""
    cases = (
        ("shaped", "analytic", CONFIG),
        (
            "scurve",
            "none",
            cfg.build_config({"optimizer_particles": 20, "optimizer_iterations": 30}),
        ),
    )
    for profile, start_optimizer, config in cases:
        request = dict(
            start=START, goal=GOAL, profile=profile, objective="residual_vibration", seed=3
        )
        seed = plan(PlanRequest(optimizer=start_optimizer, **request), config)
        optimised = plan(PlanRequest(optimizer="rtppso", **request), config)
        assert MODEL.residual(optimised.trajectory) < MODEL.residual(seed.trajectory)
        assert optimised.fitness < seed.fitness
        assert list(optimised.fitness_history) == sorted(optimised.fitness_history, reverse=True)


def test_band_plan_beats_the_single_frequency_plan_at_the_band_edges() -> None:
    """What is tested: the plan made for the band 4 Hz +-10 % (vibration_band 0.1) has, at
    each band edge (3.6 and 4.4 Hz), a residual no larger than the plan made for 4 Hz alone
    (vibration_band < 0, i.e. b = 0), same objective, optimiser and seed; and its worst case
    over the band bounds its residual at the edges and at the centre."""
    request = dict(start=START, goal=GOAL, profile="shaped", objective="weighted", seed=5)
    band = plan(PlanRequest(vibration_band=0.1, **request), CONFIG)
    single = plan(PlanRequest(vibration_band=-1.0, **request), CONFIG)
    edges = [3.6, 4.4]
    band_edges = MODEL.spectrum(band.trajectory, edges)
    single_edges = MODEL.spectrum(single.trajectory, edges)
    assert np.all(band_edges <= single_edges)
    worst = MODEL.residual(band.trajectory)
    assert np.all(MODEL.spectrum(band.trajectory, [3.6, 4.0, 4.4]) <= worst)


def test_default_move_meets_the_issue_targets_in_the_model() -> None:
    """4 Hz +-10 %, zeta 0.02: worst residual <= 1/50 of the cycloidal optimum (22 um) and
    <= 1/1000 of Ruckig's minimum_duration plan (4.9 mm); peak |a| <= 2 x 4D/T^2 per axis."""
    result = plan(
        PlanRequest(start=START, goal=GOAL, profile="shaped", objective="weighted", seed=1), CONFIG
    )
    cycloidal = plan(
        PlanRequest(
            start=START, goal=GOAL, profile="cycloidal", objective="peak_accel_normalized", seed=1
        ),
        CONFIG,
    )
    worst, _ = MODEL.worst_in_band(result.trajectory)
    assert worst <= MODEL.worst_in_band(cycloidal.trajectory)[0] / 50
    assert worst <= 4.9e-3 / 1000
    reference = 4 * np.abs(np.subtract(GOAL, START)) / 9.0
    assert np.all(result.peak_acceleration <= 2.0 * reference)


@pytest.mark.parametrize("motion", ["line", "arc"])
def test_shaped_cartesian_moves_stay_on_the_path_and_beat_the_paper_objective(motion: str) -> None:
    centre = np.array([0.3, 0.3, 0.1])
    if motion == "line":
        fields = dict(motion="line", start=START, goal=(0.4, 0.3, 0.15, 1.5708))
    else:
        via = tuple(centre + 0.1 * np.array([np.cos(np.pi / 4), np.sin(np.pi / 4), 0.0]))
        fields = dict(motion="arc", start=(0.4, 0.3, 0.1, 0.0), goal=(0.3, 0.4, 0.1, 0.5), via=via)
    shaped = plan(PlanRequest(profile="shaped", objective="weighted", seed=2, **fields), CONFIG)
    paper = plan(PlanRequest(profile="scurve", objective="peak_accel", seed=2, **fields), CONFIG)
    assert MODEL.residual(shaped.trajectory) <= MODEL.residual(paper.trajectory) / 50
    _within_limits(shaped)
    t = np.append(np.arange(0.0, shaped.duration, 1e-3), shaped.duration)
    tool = GantryKinematics(CONFIG.tool_offset).joints_to_pose(shaped.trajectory.at_time(t)[0])
    start, goal = np.array(fields["start"][:3]), np.array(fields["goal"][:3])
    if motion == "line":
        direction = (goal - start) / np.linalg.norm(goal - start)
        offsets = tool[:, :3] - start
        off_path = np.linalg.norm(offsets - np.outer(offsets @ direction, direction), axis=1)
    else:
        off_path = np.abs(np.linalg.norm(tool[:, :3] - centre, axis=1) - 0.1)
        off_path = np.maximum(off_path, np.abs(tool[:, 2] - 0.1))
    assert off_path.max() <= 1e-6
    np.testing.assert_allclose(tool[-1], fields["goal"], rtol=0, atol=1e-12)


@pytest.mark.parametrize(("kind", "band"), [("optimized", 0.1), ("zvd", 0.1), ("optimized", 0.0)])
def test_batch_path_equals_the_object_path(kind: str, band: float) -> None:
    """The swarm's batch fitness (segment tables, every impulse at once) gives the values of
    decoding each candidate and measuring it (ShapedProfile peaks + PayloadModel.residual)."""
    from arm_traj_planner.families import axis_limits_from
    from arm_traj_planner.objectives import Weights, model_evaluator
    from arm_traj_planner.shaped_family import ShapedJointFamily, ShaperDesign

    config = cfg.PlannerConfig()
    limits = axis_limits_from(config.max_velocity, config.max_acceleration, config.max_jerk)
    mode = PayloadMode(F, ZETA, band)
    family = ShapedJointFamily(
        tuple(config.joint_names),
        np.array(START),
        np.array(GOAL),
        limits,
        3.0,
        ShaperDesign(kind, mode),
    )
    evaluator = model_evaluator(PayloadModel(mode, 0.05))
    rng = np.random.default_rng(1)
    candidates = rng.uniform(family.bounds[:, 0], family.bounds[:, 1], (40, family.dimension))
    candidates[0] = family.analytic_x("weighted")
    candidates[1, 2] = 0.0  # no jerk ramps: an acceleration step, infinite jerk
    for objective in ("weighted", "residual_vibration"):
        weights = Weights(vibration=0.02)
        batch = family.fitness_function(objective, weights, evaluator)(candidates)
        reference = family.reference_fitness_function(objective, weights, evaluator)(candidates)
        np.testing.assert_allclose(batch, reference, rtol=1e-8)
        assert np.any(batch < 1e9) and np.any(batch >= 1e9)


def test_default_shaped_falls_back_to_the_s_curve_where_the_shaper_does_not_fit() -> None:
    """1.2 s holds the S-curve of the default move but not it plus the band shaper: with the
    profile left to the default the plan is the plain S-curve and says why; naming 'shaped'
    is INFEASIBLE with the shaped move's shortest duration."""
    from arm_traj_planner.planner import Infeasible

    result = plan(PlanRequest(start=START, goal=GOAL, max_duration=1.2, seed=1), CONFIG)
    assert result.profile == "scurve" and "did not fit" in result.message
    with pytest.raises(Infeasible) as error:
        plan(PlanRequest(start=START, goal=GOAL, max_duration=1.2, profile="shaped"), CONFIG)
    assert error.value.shortest_duration > 1.2


def test_random_default_moves_keep_every_limit_and_end_exactly() -> None:
    """The shipped default (shaped, optimized, weighted) on 16 random joint moves and 4 lines
    in random budgets: every limit at 1 kHz, the budget, the goal exactly (or INFEASIBLE)."""
    from arm_traj_planner.planner import Infeasible

    config = cfg.PlannerConfig()
    rng = np.random.default_rng(11)
    low, high = np.array(config.position_min), np.array(config.position_max)
    planned = 0
    for index in range(20):
        start = rng.uniform(low + 0.06, high - 0.06)
        goal = rng.uniform(low + 0.06, high - 0.06)
        motion = "line" if index >= 16 else "joint"
        request = PlanRequest(
            start=tuple(start),
            goal=tuple(goal),
            motion=motion,
            max_duration=float(rng.uniform(0.8, 5.0)),
            seed=index + 1,
        )
        try:
            result = plan(request, config)
        except Infeasible:
            continue
        planned += 1
        t = np.append(np.arange(0.0, result.duration, 1e-3), result.duration)
        _, v, a = result.trajectory.at_time(t)
        j = result.trajectory.jerk_at(t)
        assert np.all(np.abs(v) <= np.array(config.max_velocity) * (1 + 1e-9))
        assert np.all(np.abs(a) <= np.array(config.max_acceleration) * (1 + 1e-9))
        assert np.all(np.abs(j) <= np.array(config.max_jerk) * (1 + 1e-9))
        assert result.duration <= request.max_duration
        if motion == "joint":
            np.testing.assert_array_equal(result.samples.positions[-1], goal)
    assert planned >= 12
