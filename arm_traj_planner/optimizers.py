"""Population-based black-box optimisers for the trajectory planner (numpy only).

Three optimisers share one ask/tell core (in the style of pycma) and one driver,
:func:`minimize`:

* :class:`RTPPSO` - the adaptive-weight, randomly perturbed PSO of Wu et al.,
  "Trajectory Planning of Robotic Arm Based on Particle Swarm Optimization
  Algorithm", Appl. Sci. 2024, 14, 8234, section 3.2 (Eq. 15-19), in two
  selectable readings of the printed formulas ("robust" and "literal").
* :class:`PSO` - the constant-coefficient global-best PSO of Eq. 13-14 with
  Clerc-Kennedy constriction coefficients; the baseline RTPPSO must beat.
* :class:`GA` - a real-coded genetic algorithm (tournament selection, SBX or
  BLX-alpha crossover, polynomial or Gaussian mutation, elitist survival).

Conventions shared by everything in this module:

* Minimisation. An objective is *vectorised*: it takes an ``(n, d)`` array of
  candidates and returns ``(n,)`` fitness values, lower is better.
* ``+inf`` marks an invalid candidate. ``NaN`` is treated as ``+inf`` (it can
  never become the best while any finite value exists). ``-inf`` is accepted
  as "better than everything".
* Bounds are a finite box ``lower < upper`` per dimension; every candidate an
  optimiser asks for lies inside it.
* Randomness comes only from the ``numpy.random.Generator`` the caller passes;
  nothing touches global random state, nothing writes files, and the same
  generator seed gives bit-identical results.
* Budget: one *iteration* evaluates one population. The initial population is
  iteration 1, so ``budget=(population, iterations)`` costs exactly
  ``population * iterations`` objective evaluations for every method.
"""

from __future__ import annotations

import inspect
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Literal, Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "GA",
    "METHODS",
    "PSO",
    "RTPPSO",
    "Bounds",
    "IterationInfo",
    "Objective",
    "OptimizeResult",
    "Optimizer",
    "OptimizerError",
    "minimize",
    "rtppso_coefficients",
]

FloatArray = NDArray[np.float64]
Objective = Callable[[FloatArray], ArrayLike]
"""Vectorised objective: ``(n, d)`` candidates -> ``(n,)`` fitness, lower is better."""
Bounds = Sequence[tuple[float, float]] | NDArray[Any]
"""Search box: ``d`` pairs ``(lower, upper)`` or a ``(d, 2)`` array, finite, lower < upper."""
Reading = Literal["robust", "literal"]
Boundary = Literal["absorb", "clip", "reflect"]

#: Paper settings, section 4.1: 7 particles, 9 iterations (63 evaluations).
PAPER_POPULATION = 7
PAPER_ITERATIONS = 9


class OptimizerError(ValueError):
    """Invalid argument or state given to an optimiser; the message names the culprit."""


@dataclass(frozen=True)
class IterationInfo:
    """Progress report handed to the :func:`minimize` callback after each iteration.

    Attributes:
        iteration: iterations completed so far (1 after the initial population).
        best_x: best candidate found so far, shape ``(d,)`` (a copy).
        best_fun: its fitness.
        nfev: objective evaluations (candidates) spent so far.
    """

    iteration: int
    best_x: FloatArray
    best_fun: float
    nfev: int


@dataclass(frozen=True)
class OptimizeResult:
    """Outcome of :func:`minimize`.

    Attributes:
        x: best candidate found, shape ``(d,)``.
        fun: its fitness (``inf`` if no candidate was valid).
        nit: iterations (generations) completed; the initial population is iteration 1.
        nfev: exact number of candidate evaluations, ``population * nit``.
        history: best-so-far fitness after each iteration, shape ``(nit,)``,
            monotone non-increasing.
        stopped_by_callback: True if the callback ended the run early.
        message: human-readable reason the run ended.
    """

    x: FloatArray
    fun: float
    nit: int
    nfev: int
    history: FloatArray
    stopped_by_callback: bool
    message: str


@runtime_checkable
class Optimizer(Protocol):
    """Ask/tell interface every optimiser here implements.

    Call :meth:`ask` for a population, evaluate it, and hand the values back
    with :meth:`tell`; one ask/tell pair is one iteration.
    """

    def ask(self) -> FloatArray:
        """Return the ``(n, d)`` candidates to evaluate next, all inside the bounds."""
        ...

    def tell(self, candidates: ArrayLike, fitness: ArrayLike) -> None:
        """Report the fitness ``(n,)`` of the ``(n, d)`` candidates from the last ask."""
        ...

    @property
    def best_x(self) -> FloatArray:
        """Best candidate seen so far, shape ``(d,)``."""
        ...

    @property
    def best_fun(self) -> float:
        """Fitness of :attr:`best_x` (``inf`` before the first tell)."""
        ...

    @property
    def iteration(self) -> int:
        """Number of completed ask/tell iterations."""
        ...


# --------------------------------------------------------------------------- helpers


def _as_bounds(bounds: Bounds) -> tuple[FloatArray, FloatArray]:
    """Validate ``bounds`` and return ``(lower, upper)`` arrays of shape ``(d,)``."""
    try:
        box = np.asarray(bounds, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise OptimizerError(f"bounds must be numeric (lower, upper) pairs: {exc}") from exc
    if box.ndim != 2 or box.shape[1] != 2 or box.shape[0] == 0:
        raise OptimizerError(f"bounds must have shape (d, 2) with d >= 1, got shape {box.shape}")
    if not np.all(np.isfinite(box)):
        bad = np.flatnonzero(~np.all(np.isfinite(box), axis=1)).tolist()
        raise OptimizerError(f"bounds must be finite; dimension(s) {bad} are not")
    if not np.all(box[:, 0] < box[:, 1]):
        bad = np.flatnonzero(~(box[:, 0] < box[:, 1])).tolist()
        raise OptimizerError(f"bounds need lower < upper; dimension(s) {bad} violate it")
    return box[:, 0].copy(), box[:, 1].copy()


def _sanitize_fitness(fitness: ArrayLike, n: int) -> FloatArray:
    """Return fitness as a float ``(n,)`` array with NaN replaced by ``+inf``."""
    try:
        values = np.asarray(fitness, dtype=np.float64).reshape(-1)
    except (TypeError, ValueError) as exc:
        raise OptimizerError(f"fitness must be real numbers: {exc}") from exc
    if values.shape[0] != n:
        raise OptimizerError(f"fitness must have {n} values (one per candidate), got {values.size}")
    # NaN would poison every comparison (NaN < x is always False, min() propagates it);
    # treating it as "invalid" (+inf) keeps it from ever being selected as best.
    return np.where(np.isnan(values), np.inf, values)


def _seed_rows(x0: ArrayLike | None, lower: FloatArray, upper: FloatArray, n: int) -> FloatArray:
    """Validate user seeds ``x0`` ((d,) or (k, d), k <= n) and clip them into the box."""
    d = lower.shape[0]
    if x0 is None:
        return np.empty((0, d))
    seeds = np.atleast_2d(np.asarray(x0, dtype=np.float64))
    if seeds.ndim != 2 or seeds.shape[1] != d:
        raise OptimizerError(f"x0 must have shape ({d},) or (k, {d}), got {np.shape(x0)}")
    if seeds.shape[0] > n:
        raise OptimizerError(f"x0 has {seeds.shape[0]} rows but the population is only {n}")
    if not np.all(np.isfinite(seeds)):
        raise OptimizerError("x0 must be finite")
    return np.clip(seeds, lower, upper)


def _check_positive_int(name: str, value: int, minimum: int = 1) -> int:
    """Return ``value`` if it is an int >= ``minimum``, else raise naming ``name``."""
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < minimum:
        raise OptimizerError(f"{name} must be an integer >= {minimum}, got {value!r}")
    return int(value)


def _check_candidates(candidates: ArrayLike, shape: tuple[int, int]) -> FloatArray:
    """Return ``candidates`` as a float array, requiring the shape of the last ask."""
    values = np.asarray(candidates, dtype=np.float64)
    if values.shape != shape:
        raise OptimizerError(f"candidates must have shape {shape} (as asked), got {values.shape}")
    return values


def rtppso_coefficients(
    fitness: ArrayLike,
    *,
    w_min: float = 0.0,
    w_max: float = 1.0,
    alpha: float = 2.05,
    beta: float = 0.5,
    reading: Reading = "robust",
    penalized_from: float = math.inf,
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Per-particle adaptive inertia and learning factors of RTPPSO (paper Eq. 16, 18).

    With ``r = (f - f_min) / (f_avg - f_min)`` over the swarm's *current* fitness::

        w  = w_max - (w_max - w_min) * r        (Eq. 16)
        c1 = alpha * r + beta                   (Eq. 18)
        c2 = alpha * (1 - r) + beta

    Args:
        fitness: current fitness of each particle, shape ``(n,)`` (NaN counts as +inf).
        w_min, w_max: inertia range (paper: 0 and 1).
        alpha, beta: learning-factor slope and offset (paper: 2.05 and 0.5).
        reading: ``"robust"`` clips ``r`` to ``[0, 1]``, so ``w`` stays in
            ``[w_min, w_max]`` and ``c1, c2`` in ``[beta, alpha + beta]``;
            ``"literal"`` uses ``r`` as printed (it exceeds 1 for
            worse-than-average particles, making ``w`` and ``c2`` negative).
        penalized_from: fitness values at or above it are penalties, not objective
            values (the planner passes objectives.INFEASIBLE_OFFSET: a limit-breaking
            candidate scores 1e9 + its excess); they are treated like ``+inf``.

    Gap closures (both readings):
        * ``f_avg == f_min`` (all unpenalised finite values equal, or a single one):
          ``r = 0`` for every such particle - the limit of ``f - f_min = 0``.
        * ``f_min`` and ``f_avg`` are taken over the unpenalised finite values only
          (finite and below ``penalized_from``). A penalty in the mean would put
          f_avg near 1e9 / n, give every feasible particle r of about 1e-9 and so
          switch the adaptation off (w = w_max, c1 = beta, c2 = alpha + beta for the
          whole swarm) in every iteration that mixes feasible and penalised
          particles. A penalised or ``+inf`` particle gets ``r = 1`` (robust: the
          clipped worst value) or the largest unpenalised particle's ``r`` (literal:
          worst seen, as printed); a ``-inf`` particle gets ``r = 0``. If no value
          is unpenalised and finite, ``r = 0``. On a swarm without penalties this
          is exactly Eq. 16 and 18.

    Returns:
        ``(w, c1, c2)``, each shape ``(n,)``.
    """
    f = np.asarray(fitness, dtype=np.float64).reshape(-1)
    f = np.where(np.isnan(f), np.inf, f)
    worst = (f == np.inf) | (f >= penalized_from)
    judged = np.isfinite(f) & ~worst
    r = np.zeros_like(f)
    if np.any(judged):
        f_judged = f[judged]
        f_min = float(np.min(f_judged))
        spread = float(np.mean(f_judged)) - f_min
        if spread > 0.0:
            r[judged] = (f_judged - f_min) / spread
        worst_r = float(np.max(r[judged]))
        if reading == "robust":
            r = np.clip(r, 0.0, 1.0)
            r[worst] = 1.0
        else:
            r[worst] = worst_r
        r[f == -np.inf] = 0.0
    w = w_max - (w_max - w_min) * r
    c1 = alpha * r + beta
    c2 = alpha * (1.0 - r) + beta
    return w, c1, c2


# --------------------------------------------------------------------------- swarm core


class _SwarmBase:
    """Shared state and bookkeeping of the two global-best particle swarms."""

    def __init__(
        self,
        bounds: Bounds,
        *,
        rng: np.random.Generator,
        n_particles: int,
        velocity_clamp: float | None,
        boundary: Boundary,
        x0: ArrayLike | None,
        initial_velocity: Literal["spso2011", "uniform"],
    ) -> None:
        if not isinstance(rng, np.random.Generator):
            raise OptimizerError("rng must be a numpy.random.Generator (np.random.default_rng)")
        self._lower, self._upper = _as_bounds(bounds)
        self._width = self._upper - self._lower
        self._rng = rng
        n = _check_positive_int("n_particles", n_particles)
        d = self._lower.shape[0]
        if velocity_clamp is not None and not (np.isfinite(velocity_clamp) and velocity_clamp > 0):
            raise OptimizerError(f"velocity_clamp must be > 0 or None, got {velocity_clamp!r}")
        if boundary not in ("absorb", "clip", "reflect"):
            raise OptimizerError(
                f"boundary must be 'absorb', 'clip' or 'reflect', got {boundary!r}"
            )
        self._boundary: Boundary = boundary
        # v_max per dimension in the caller's units; None means no clamp.
        self._v_max: FloatArray | None = (
            None if velocity_clamp is None else float(velocity_clamp) * self._width
        )
        positions = self._lower + rng.random((n, d)) * self._width
        seeds = _seed_rows(x0, self._lower, self._upper, n)
        positions[: seeds.shape[0]] = seeds
        if initial_velocity == "spso2011":
            # SPSO-2011 initialisation: v ~ U(lower - x, upper - x), so x + v starts inside
            # the box; no particle is thrown at a wall by its first step.
            velocities = (self._lower - positions) + rng.random((n, d)) * self._width
        elif initial_velocity == "uniform":
            v_scale = self._width if self._v_max is None else self._v_max
            velocities = (2.0 * rng.random((n, d)) - 1.0) * v_scale
        else:
            raise OptimizerError(
                f"initial_velocity must be 'spso2011' or 'uniform', got {initial_velocity!r}"
            )
        self._positions = positions
        self._velocities = self._clamp_velocity(velocities)
        self._pbest_x = positions.copy()
        self._pbest_f = np.full(n, np.inf)
        self._best_index = 0
        self._iteration = 0

    # -- public state ---------------------------------------------------------

    @property
    def best_x(self) -> FloatArray:
        """Best position found so far, shape ``(d,)`` (a copy)."""
        return self._pbest_x[self._best_index].copy()

    @property
    def best_fun(self) -> float:
        """Fitness of :attr:`best_x`; ``inf`` before the first tell."""
        return float(self._pbest_f[self._best_index])

    @property
    def iteration(self) -> int:
        """Number of completed ask/tell iterations."""
        return self._iteration

    @property
    def population_size(self) -> int:
        """Candidates per ask (number of particles)."""
        return int(self._positions.shape[0])

    def ask(self) -> FloatArray:
        """Return a copy of the current particle positions, shape ``(n, d)``, inside the box."""
        return self._positions.copy()

    def tell(self, candidates: ArrayLike, fitness: ArrayLike) -> None:
        """Record fitness of the asked positions, update bests, and move the swarm.

        ``candidates`` may differ from what was asked (e.g. repaired by the
        caller); they then become the particles' positions (clipped into the box).
        """
        X = np.clip(_check_candidates(candidates, self._positions.shape), self._lower, self._upper)
        f = _sanitize_fitness(fitness, X.shape[0])
        self._positions = X
        # Strict '<' keeps the earlier point on ties and never lets +inf (or NaN) replace
        # a finite personal best; the first tell always installs positions (pbest_f = inf).
        improved = (f < self._pbest_f) | (self._iteration == 0)
        self._pbest_x[improved] = X[improved]
        self._pbest_f[improved] = f[improved]
        self._best_index = int(np.argmin(self._pbest_f))
        self._iteration += 1
        self._velocities = self._clamp_velocity(self._next_velocity(f))
        self._positions, self._velocities = self._apply_boundary(
            self._positions + self._velocities, self._velocities
        )

    # -- shared mechanics -----------------------------------------------------

    def _next_velocity(self, fitness: FloatArray) -> FloatArray:
        """Velocity update rule; implemented by each swarm."""
        raise NotImplementedError

    def _clamp_velocity(self, velocities: FloatArray) -> FloatArray:
        """Clamp each velocity component to ``[-v_max, v_max]`` (no-op without a clamp)."""
        if self._v_max is None:
            return velocities
        return np.clip(velocities, -self._v_max, self._v_max)

    def _apply_boundary(
        self, positions: FloatArray, velocities: FloatArray
    ) -> tuple[FloatArray, FloatArray]:
        """Bring positions back into the box according to the boundary policy."""
        below = positions < self._lower
        above = positions > self._upper
        if self._boundary == "reflect":
            positions = np.where(below, 2.0 * self._lower - positions, positions)
            positions = np.where(above, 2.0 * self._upper - positions, positions)
            velocities = np.where(below | above, -velocities, velocities)
        elif self._boundary == "absorb":
            # Zeroing the offending component stops a particle from pushing against the
            # wall for many iterations, which wastes evaluations on the same boundary point.
            velocities = np.where(below | above, 0.0, velocities)
        # Final clip also catches reflections that overshoot the opposite wall.
        return np.clip(positions, self._lower, self._upper), velocities

    def _draw(self, n: int, d: int, per_dimension: bool) -> FloatArray:
        """U(0, 1) draws, shape ``(n, d)``; one per particle broadcast if not per_dimension."""
        if per_dimension:
            return self._rng.random((n, d))
        return np.repeat(self._rng.random((n, 1)), d, axis=1)


class PSO(_SwarmBase):
    """Constant-coefficient global-best PSO (paper Eq. 13-14).

    ``V <- w V + c1 r1 (pb - X) + c2 r2 (gb - X)``;  ``X <- X + V``, with
    ``r1, r2 ~ U(0, 1)`` drawn per particle and per dimension.

    Defaults are the Clerc-Kennedy constriction values (w = 0.7298,
    c1 = c2 = 1.49618), a velocity clamp of 0.2 box widths per dimension,
    SPSO-2011 initial velocities and absorbing walls (clip the position, zero
    the offending velocity component): a deliberately well-configured baseline.

    Args:
        bounds: search box, see :data:`Bounds`.
        rng: source of all randomness.
        n_particles: swarm size (candidates per iteration).
        inertia: inertia weight ``w`` (dimensionless).
        cognitive: ``c1``, pull towards the particle's own best.
        social: ``c2``, pull towards the swarm's best.
        velocity_clamp: ``|V_j| <= velocity_clamp * (upper_j - lower_j)``; None disables.
        boundary: ``"absorb"`` (clip + zero velocity), ``"clip"`` (clip only) or
            ``"reflect"`` (mirror position, negate velocity).
        x0: ``(d,)`` or ``(k, d)`` seeds replacing the first ``k`` random particles.
        initial_velocity: ``"spso2011"`` (U(lower - x, upper - x)) or ``"uniform"``
            (U(-v_max, v_max)).
    """

    def __init__(
        self,
        bounds: Bounds,
        *,
        rng: np.random.Generator,
        n_particles: int = PAPER_POPULATION,
        inertia: float = 0.7298,
        cognitive: float = 1.49618,
        social: float = 1.49618,
        velocity_clamp: float | None = 0.2,
        boundary: Boundary = "absorb",
        x0: ArrayLike | None = None,
        initial_velocity: Literal["spso2011", "uniform"] = "spso2011",
    ) -> None:
        super().__init__(
            bounds,
            rng=rng,
            n_particles=n_particles,
            velocity_clamp=velocity_clamp,
            boundary=boundary,
            x0=x0,
            initial_velocity=initial_velocity,
        )
        self.inertia = float(inertia)
        self.cognitive = float(cognitive)
        self.social = float(social)

    def _next_velocity(self, fitness: FloatArray) -> FloatArray:
        """Eq. 13 with constant coefficients."""
        n, d = self._positions.shape
        r1 = self._rng.random((n, d))
        r2 = self._rng.random((n, d))
        gbest = self._pbest_x[self._best_index]
        return (
            self.inertia * self._velocities
            + self.cognitive * r1 * (self._pbest_x - self._positions)
            + self.social * r2 * (gbest - self._positions)
        )


class RTPPSO(_SwarmBase):
    """Robot Trajectory Planning PSO of Wu et al. 2024 (paper Eq. 15-19).

    Velocity update (Eq. 19), per particle ``i``::

        V <- w_i V + c1_i r1 (pb - X) + c2_i r2 (gb - X) + p(t) D,   D ~ U(-1, 1)
        X <- X + V

    where ``w_i, c1_i, c2_i`` adapt to the particle's current fitness
    (:func:`rtppso_coefficients`, Eq. 16 and 18). Paper defaults (section 4.1):
    7 particles, 9 iterations, w_min = 0, w_max = 1, alpha = 2.05, beta = 0.5.

    The paper leaves gaps; this class closes each one explicitly.

    ``f`` in Eq. 16/18
        the fitness of the particle's *current* position from this iteration
        (the paper: "the fitness value of the current particle"); f_min and
        f_avg are over the current swarm's finite values below ``penalized_from``
        (penalties are not objective values: see :func:`rtppso_coefficients`).
    ``f_avg == f_min`` (division by zero)
        both readings set ``r = 0`` (the limit of a zero numerator): every
        particle gets ``w = w_max, c1 = beta, c2 = alpha + beta``.
    ``r > 1`` for worse-than-average particles
        robust: ``r`` is clipped to ``[0, 1]`` - the paper says the normalised
        values "vary between 0 and 1" - so ``w`` stays in ``[w_min, w_max]`` and
        both learning factors stay positive. Literal: ``r`` unclipped, so ``w``
        and ``c2`` go negative (the particle is pushed *away* from the global best).
    ``alpha`` used twice / perturbation coefficient
        the paper calls both the Eq. 18 slope and the Eq. 15 perturbation
        coefficient alpha and sets "alpha = 2.05" (also contradicting "alpha and
        beta ... constants ranging from 0 to 1"). Literal: perturbation
        ``p(t) = alpha`` in the caller's absolute units, constant. Robust: a
        separate parameter ``perturbation`` (default 0.1) *relative to the box
        width*, decayed linearly to zero over the run:
        ``p_j(t) = perturbation * width_j * (1 - (t - 1) / (T - 1))`` for the
        velocity computed after iteration ``t`` of ``T = max_iterations``
        (``T = 1`` gives ``p = perturbation * width``). The paper motivates the
        term as a way to escape "in the early stage", hence the decay; scaling
        by the width makes it unit-free (2.05 absolute is 2 box widths on a
        [0, 1] time box and nothing on a [-500, 500] box).
    Scalar or per-dimension ``r1, r2, D``
        both readings draw them per particle and per dimension (the usual PSO
        convention); ``per_dimension_random=False`` draws one value per particle.
    Velocity clamping
        the paper's step 1 says a maximum velocity is set but gives no value.
        Robust: ``|V_j| <= 0.2 * width_j`` (same default as :class:`PSO`). Literal:
        ``|V_j| <= width_j``, the loosest clamp that still keeps velocities finite
        (with negative or unit inertia they can otherwise grow without bound).
    Bounds handling
        robust: absorbing walls (clip position, zero that velocity component).
        Literal: clip the position only, keep the velocity.
    Initial velocities
        paper: "a random number is assigned". Robust: SPSO-2011 ``U(lower - x,
        upper - x)``, clamped. Literal: ``U(-v_max, v_max)``.
    Non-finite fitness
        see :func:`rtppso_coefficients` (+inf = worst, NaN treated as +inf).
    Penalised candidates
        a constrained problem's penalty (values >= ``penalized_from``) is not an
        objective value: it is left out of f_min and f_avg and the particle counts
        as worst. :func:`planner.plan` sets ``penalized_from`` to the penalty offset
        for ``rtppso``; ``rtppso_literal`` keeps Eq. 16 as printed, over every
        finite value of the swarm.

    Args:
        bounds: search box, see :data:`Bounds`.
        rng: source of all randomness.
        n_particles: swarm size.
        w_min, w_max: inertia range (dimensionless).
        alpha, beta: Eq. 18 learning-factor slope and offset.
        perturbation: perturbation coefficient; None picks the reading's default
            (robust: 0.1 box widths, decayed; literal: ``alpha`` absolute, constant).
        reading: ``"robust"`` or ``"literal"`` (see above).
        max_iterations: planned iterations ``T`` for the robust decay schedule
            (:func:`minimize` passes the budget's value).
        velocity_clamp: override of the clamp as a fraction of the box width
            (None keeps the reading's default: robust 0.2, literal 1.0).
        boundary: override of the wall policy (None keeps the reading's default).
        per_dimension_random: draw ``r1, r2, D`` per dimension (True) or per particle.
        x0: ``(d,)`` or ``(k, d)`` seeds replacing the first ``k`` random particles.
        penalized_from: fitness at or above it is a penalty, left out of f_min and
            f_avg (see :func:`rtppso_coefficients`); default: only ``inf``.
    """

    def __init__(
        self,
        bounds: Bounds,
        *,
        rng: np.random.Generator,
        n_particles: int = PAPER_POPULATION,
        w_min: float = 0.0,
        w_max: float = 1.0,
        alpha: float = 2.05,
        beta: float = 0.5,
        perturbation: float | None = None,
        reading: Reading = "robust",
        max_iterations: int = PAPER_ITERATIONS,
        velocity_clamp: float | None = None,
        boundary: Boundary | None = None,
        per_dimension_random: bool = True,
        x0: ArrayLike | None = None,
        penalized_from: float = math.inf,
    ) -> None:
        if reading not in ("robust", "literal"):
            raise OptimizerError(f"reading must be 'robust' or 'literal', got {reading!r}")
        literal = reading == "literal"
        if velocity_clamp is None:
            velocity_clamp = 1.0 if literal else 0.2
        if boundary is None:
            boundary = "clip" if literal else "absorb"
        super().__init__(
            bounds,
            rng=rng,
            n_particles=n_particles,
            velocity_clamp=velocity_clamp,
            boundary=boundary,
            x0=x0,
            initial_velocity="uniform" if literal else "spso2011",
        )
        if perturbation is None:
            perturbation = alpha if literal else 0.1
        if not (np.isfinite(perturbation) and perturbation >= 0.0):
            raise OptimizerError(f"perturbation must be finite and >= 0, got {perturbation!r}")
        if not w_min <= w_max:
            raise OptimizerError(f"w_min must be <= w_max, got {w_min} > {w_max}")
        self.reading: Reading = reading
        self.w_min = float(w_min)
        self.w_max = float(w_max)
        self.alpha = float(alpha)
        self.beta = float(beta)
        self.perturbation = float(perturbation)
        self.max_iterations = _check_positive_int("max_iterations", max_iterations)
        self.per_dimension_random = bool(per_dimension_random)
        if math.isnan(penalized_from):
            raise OptimizerError("penalized_from must be a number, got nan")
        self.penalized_from = float(penalized_from)
        #: (w, c1, c2) of the last velocity update, each (n,); for inspection and tests.
        self.last_coefficients: tuple[FloatArray, FloatArray, FloatArray] | None = None

    def perturbation_scale(self, iteration: int) -> FloatArray:
        """Per-dimension amplitude ``p(t)`` of the ``D ~ U(-1, 1)`` term after iteration ``t``.

        Units are those of the decision variables.
        """
        d = self._lower.shape[0]
        if self.reading == "literal":
            return np.full(d, self.perturbation)
        T = self.max_iterations
        decay = 1.0 if T <= 1 else max(0.0, 1.0 - (iteration - 1) / (T - 1))
        return self.perturbation * self._width * decay

    def _next_velocity(self, fitness: FloatArray) -> FloatArray:
        """Eq. 19 with the adaptive coefficients of Eq. 16 and 18."""
        n, d = self._positions.shape
        w, c1, c2 = rtppso_coefficients(
            fitness,
            w_min=self.w_min,
            w_max=self.w_max,
            alpha=self.alpha,
            beta=self.beta,
            reading=self.reading,
            penalized_from=self.penalized_from,
        )
        self.last_coefficients = (w, c1, c2)
        r1 = self._draw(n, d, self.per_dimension_random)
        r2 = self._draw(n, d, self.per_dimension_random)
        D = 2.0 * self._draw(n, d, self.per_dimension_random) - 1.0
        gbest = self._pbest_x[self._best_index]
        return (
            w[:, None] * self._velocities
            + c1[:, None] * r1 * (self._pbest_x - self._positions)
            + c2[:, None] * r2 * (gbest - self._positions)
            + self.perturbation_scale(self._iteration) * D
        )


# --------------------------------------------------------------------------- GA


class GA:
    """Real-coded genetic algorithm with elitist (mu + lambda) survival.

    Each generation: binary (or k-ary) tournament selection on the current
    population, crossover of consecutive parent pairs, per-gene mutation, then
    the best ``population`` of parents + offspring survive (so the best
    solution is never lost). Iteration 1 evaluates the random initial
    population; each later iteration evaluates ``population`` offspring.

    Args:
        bounds: search box, see :data:`Bounds`.
        rng: source of all randomness.
        population: individuals per generation (>= 2).
        tournament_size: contestants per tournament (>= 1; 2 = binary).
        crossover: ``"sbx"`` (simulated binary, Deb & Agrawal 1995) or ``"blx"``
            (BLX-alpha blend).
        crossover_prob: probability a parent pair is recombined.
        sbx_eta: SBX distribution index (larger = children closer to parents).
        blx_alpha: BLX-alpha extension of the parents' interval (fraction).
        mutation: ``"polynomial"`` (Deb's bounded) or ``"gaussian"``.
        mutation_prob: per-gene mutation probability; None means ``1 / d``.
        mutation_eta: polynomial mutation distribution index.
        mutation_sigma: Gaussian mutation standard deviation as a fraction of the box width.
        x0: ``(d,)`` or ``(k, d)`` seeds replacing the first ``k`` random individuals.
    """

    def __init__(
        self,
        bounds: Bounds,
        *,
        rng: np.random.Generator,
        population: int = PAPER_POPULATION,
        tournament_size: int = 2,
        crossover: Literal["sbx", "blx"] = "blx",
        crossover_prob: float = 0.9,
        sbx_eta: float = 15.0,
        blx_alpha: float = 0.5,
        mutation: Literal["polynomial", "gaussian"] = "polynomial",
        mutation_prob: float | None = None,
        mutation_eta: float = 20.0,
        mutation_sigma: float = 0.1,
        x0: ArrayLike | None = None,
    ) -> None:
        if not isinstance(rng, np.random.Generator):
            raise OptimizerError("rng must be a numpy.random.Generator (np.random.default_rng)")
        self._lower, self._upper = _as_bounds(bounds)
        self._width = self._upper - self._lower
        self._rng = rng
        n = _check_positive_int("population", population, minimum=2)
        d = self._lower.shape[0]
        self.tournament_size = _check_positive_int("tournament_size", tournament_size)
        if crossover not in ("sbx", "blx"):
            raise OptimizerError(f"crossover must be 'sbx' or 'blx', got {crossover!r}")
        if mutation not in ("polynomial", "gaussian"):
            raise OptimizerError(f"mutation must be 'polynomial' or 'gaussian', got {mutation!r}")
        if not 0.0 <= crossover_prob <= 1.0:
            raise OptimizerError(f"crossover_prob must be in [0, 1], got {crossover_prob}")
        if mutation_prob is None:
            mutation_prob = 1.0 / d
        if not 0.0 <= mutation_prob <= 1.0:
            raise OptimizerError(f"mutation_prob must be in [0, 1], got {mutation_prob}")
        self.crossover = crossover
        self.crossover_prob = float(crossover_prob)
        self.sbx_eta = float(sbx_eta)
        self.blx_alpha = float(blx_alpha)
        self.mutation = mutation
        self.mutation_prob = float(mutation_prob)
        self.mutation_eta = float(mutation_eta)
        self.mutation_sigma = float(mutation_sigma)
        initial = self._lower + rng.random((n, d)) * self._width
        seeds = _seed_rows(x0, self._lower, self._upper, n)
        initial[: seeds.shape[0]] = seeds
        self._n = n
        self._pending: FloatArray = initial
        self._pop_x: FloatArray = np.empty((0, d))
        self._pop_f: FloatArray = np.empty(0)
        self._iteration = 0
        self._asked = False

    @property
    def best_x(self) -> FloatArray:
        """Best individual found so far, shape ``(d,)`` (a copy)."""
        if self._pop_f.size == 0:
            return self._pending[0].copy()
        return self._pop_x[0].copy()  # population is kept sorted best-first

    @property
    def best_fun(self) -> float:
        """Fitness of :attr:`best_x`; ``inf`` before the first tell."""
        return float(self._pop_f[0]) if self._pop_f.size else float("inf")

    @property
    def iteration(self) -> int:
        """Number of completed ask/tell iterations (generations)."""
        return self._iteration

    @property
    def population_size(self) -> int:
        """Candidates per ask."""
        return self._n

    def ask(self) -> FloatArray:
        """Return the next ``(population, d)`` candidates: the initial population, then offspring.

        Repeated asks without a tell return the same candidates.
        """
        if not self._asked and self._iteration > 0:
            self._pending = self._make_offspring()
        self._asked = True
        return self._pending.copy()

    def tell(self, candidates: ArrayLike, fitness: ArrayLike) -> None:
        """Merge evaluated candidates into the population, keeping the best ``population``."""
        X = np.clip(_check_candidates(candidates, self._pending.shape), self._lower, self._upper)
        f = _sanitize_fitness(fitness, X.shape[0])
        all_x = np.vstack([self._pop_x, X])
        all_f = np.concatenate([self._pop_f, f])
        # Stable sort: on ties the older individual (listed first) survives.
        order = np.argsort(all_f, kind="stable")[: self._n]
        self._pop_x, self._pop_f = all_x[order], all_f[order]
        self._iteration += 1
        self._asked = False

    # -- variation operators --------------------------------------------------

    def _tournament(self, count: int) -> NDArray[np.intp]:
        """Indices of ``count`` tournament winners (population is sorted, so min index wins)."""
        contestants = self._rng.integers(0, self._n, size=(count, self.tournament_size))
        return np.asarray(contestants.min(axis=1), dtype=np.intp)

    def _make_offspring(self) -> FloatArray:
        """Selection, crossover and mutation producing ``population`` children in the box."""
        n, d = self._n, self._lower.shape[0]
        n_pairs = (n + 1) // 2
        parents = self._pop_x[self._tournament(2 * n_pairs)]
        p1, p2 = parents[0::2], parents[1::2]
        if self.crossover == "sbx":
            c1, c2 = self._sbx(p1, p2)
        else:
            c1, c2 = self._blx(p1, p2)
        crossed = self._rng.random((n_pairs, 1)) < self.crossover_prob
        c1 = np.where(crossed, c1, p1)
        c2 = np.where(crossed, c2, p2)
        children = np.vstack([c1, c2])[:n]
        children = np.clip(children, self._lower, self._upper)
        mutate = self._rng.random((n, d)) < self.mutation_prob
        if self.mutation == "polynomial":
            mutated = self._polynomial_mutation(children)
        else:
            mutated = (
                children + self._rng.normal(0.0, 1.0, (n, d)) * self.mutation_sigma * self._width
            )
        return np.clip(np.where(mutate, mutated, children), self._lower, self._upper)

    def _sbx(self, p1: FloatArray, p2: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Simulated binary crossover; each gene crossed with probability 0.5 (Deb's convention)."""
        u = self._rng.random(p1.shape)
        exponent = 1.0 / (self.sbx_eta + 1.0)
        spread = np.where(u <= 0.5, (2.0 * u) ** exponent, (1.0 / (2.0 * (1.0 - u))) ** exponent)
        swap_gene = self._rng.random(p1.shape) < 0.5
        spread = np.where(swap_gene, spread, 1.0)  # spread 1 copies the parents unchanged
        c1 = 0.5 * ((1.0 + spread) * p1 + (1.0 - spread) * p2)
        c2 = 0.5 * ((1.0 - spread) * p1 + (1.0 + spread) * p2)
        return c1, c2

    def _blx(self, p1: FloatArray, p2: FloatArray) -> tuple[FloatArray, FloatArray]:
        """BLX-alpha: children uniform in the parents' interval widened by alpha each side."""
        low, high = np.minimum(p1, p2), np.maximum(p1, p2)
        ext = self.blx_alpha * (high - low)
        c1 = low - ext + self._rng.random(p1.shape) * (high - low + 2.0 * ext)
        c2 = low - ext + self._rng.random(p1.shape) * (high - low + 2.0 * ext)
        return c1, c2

    def _polynomial_mutation(self, x: FloatArray) -> FloatArray:
        """Deb's bounded polynomial mutation applied to every gene (caller masks)."""
        delta1 = (x - self._lower) / self._width
        delta2 = (self._upper - x) / self._width
        u = self._rng.random(x.shape)
        power = 1.0 / (self.mutation_eta + 1.0)
        low_side = u < 0.5
        val_low = 2.0 * u + (1.0 - 2.0 * u) * (1.0 - delta1) ** (self.mutation_eta + 1.0)
        val_high = 2.0 * (1.0 - u) + 2.0 * (u - 0.5) * (1.0 - delta2) ** (self.mutation_eta + 1.0)
        delta_q = np.where(
            low_side,
            np.maximum(val_low, 0.0) ** power - 1.0,
            1.0 - np.maximum(val_high, 0.0) ** power,
        )
        return x + delta_q * self._width


# --------------------------------------------------------------------------- driver


def _make_rtppso_literal(bounds: Bounds, **kwargs: Any) -> RTPPSO:
    """RTPPSO with the literal reading of the printed formulas."""
    return RTPPSO(bounds, reading="literal", **kwargs)


#: method name -> (constructor, its population keyword, does it take max_iterations)
METHODS: dict[str, tuple[Callable[..., Optimizer], str, bool]] = {
    "rtppso": (RTPPSO, "n_particles", True),
    "rtppso_literal": (_make_rtppso_literal, "n_particles", True),
    "pso": (PSO, "n_particles", False),
    "ga": (GA, "population", False),
}


def _build_optimizer(
    method: str,
    bounds: Bounds,
    rng: np.random.Generator,
    population: int,
    iterations: int,
    x0: ArrayLike | None,
    options: Mapping[str, Any] | None,
) -> Optimizer:
    """Instantiate ``method`` with the budget wired in and ``options`` checked by name."""
    if method not in METHODS:
        raise OptimizerError(f"method must be one of {sorted(METHODS)}, got {method!r}")
    factory, population_key, takes_iterations = METHODS[method]
    kwargs: dict[str, Any] = dict(options or {})
    target = RTPPSO if method.startswith("rtppso") else factory
    allowed = set(inspect.signature(target).parameters) - {"bounds", "rng", "x0", population_key}
    reserved = {"max_iterations", "reading"} if method.startswith("rtppso") else set()
    for key in kwargs:
        if key in reserved or key not in allowed - reserved:
            raise OptimizerError(
                f"options key {key!r} is not accepted by method {method!r} "
                f"(budget, x0 and reading are set through minimize's own arguments); "
                f"accepted: {sorted(allowed - reserved)}"
            )
    kwargs[population_key] = population
    if takes_iterations:
        kwargs["max_iterations"] = iterations
    return factory(bounds, rng=rng, x0=x0, **kwargs)


def minimize(
    fun: Objective,
    bounds: Bounds,
    *,
    method: str = "rtppso",
    rng: np.random.Generator,
    budget: tuple[int, int] | None = None,
    callback: Callable[[IterationInfo], bool | None] | None = None,
    x0: ArrayLike | None = None,
    options: Mapping[str, Any] | None = None,
) -> OptimizeResult:
    """Minimise a vectorised objective inside a box.

    Args:
        fun: vectorised objective, ``(n, d)`` -> ``(n,)``; lower is better,
            ``inf`` marks an invalid candidate, NaN is treated as ``inf``. It gets
            a fresh copy of the candidates each call, so it may modify them.
        bounds: search box, ``d`` pairs ``(lower, upper)`` or a ``(d, 2)`` array.
        method: ``"rtppso"`` (robust reading), ``"rtppso_literal"``, ``"pso"`` or ``"ga"``.
        rng: a ``numpy.random.Generator``; the only randomness used. The same
            seed gives a bit-identical result.
        budget: ``(population, iterations)``; default the paper's ``(7, 9)``.
            The initial population is iteration 1, so a full run spends exactly
            ``population * iterations`` evaluations for every method.
        callback: called with an :class:`IterationInfo` after each iteration;
            returning True stops the run (``stopped_by_callback=True``).
        x0: ``(d,)`` or ``(k, d)`` starting points (k <= population), clipped into
            the box, evaluated in iteration 1 in place of random individuals,
            so the result is never worse than the best (clipped) seed.
        options: extra keyword arguments for the method's constructor (e.g.
            ``{"inertia": 0.6}`` for ``"pso"``); unknown keys raise.

    Returns:
        An :class:`OptimizeResult`.

    Raises:
        OptimizerError: invalid bounds, budget, method, options, x0 or objective output.
    """
    if budget is None:
        budget = (PAPER_POPULATION, PAPER_ITERATIONS)
    if not isinstance(budget, tuple | list) or len(budget) != 2:
        raise OptimizerError(f"budget must be a (population, iterations) pair, got {budget!r}")
    population = _check_positive_int(
        "budget population", budget[0], minimum=2 if method == "ga" else 1
    )
    iterations = _check_positive_int("budget iterations", budget[1])
    optimizer = _build_optimizer(method, bounds, rng, population, iterations, x0, options)

    history: list[float] = []
    nfev = 0
    stopped = False
    for _ in range(iterations):
        candidates = optimizer.ask()
        fitness = fun(candidates.copy())
        optimizer.tell(candidates, fitness)  # validates the fitness shape
        nfev += candidates.shape[0]
        history.append(optimizer.best_fun)
        if callback is not None and callback(
            IterationInfo(optimizer.iteration, optimizer.best_x, optimizer.best_fun, nfev)
        ):
            stopped = True
            break
    nit = optimizer.iteration
    message = (
        f"stopped by callback after {nit} of {iterations} iterations"
        if stopped
        else f"completed {nit} iterations ({nfev} evaluations)"
    )
    return OptimizeResult(
        x=optimizer.best_x,
        fun=optimizer.best_fun,
        nit=nit,
        nfev=nfev,
        history=np.asarray(history, dtype=np.float64),
        stopped_by_callback=stopped,
        message=message,
    )


def minimize_separable(
    block_fun: Callable[[FloatArray], FloatArray],
    combine: Callable[[FloatArray], float],
    bounds: Bounds,
    blocks: Sequence[slice],
    *,
    method: str = "rtppso",
    rng: np.random.Generator,
    budget: tuple[int, int] | None = None,
    callback: Callable[[IterationInfo], bool | None] | None = None,
    x0: ArrayLike | None = None,
    options: Mapping[str, Any] | None = None,
) -> OptimizeResult:
    """Minimise an objective that separates into independent blocks of variables.

    One optimiser per block (its own child of ``rng``) searches that block's box. Each
    iteration every optimiser asks for ``population`` candidates; they are assembled into
    ``population`` full candidates, evaluated once by ``block_fun`` ((n, d) -> (n, n_blocks):
    each block's own fitness) and each optimiser is told its column. So every full evaluation
    serves every block: with 4 axes, a 7 x 9 budget gives each axis the 63 evaluations a joint
    search would have to share among all of them. Use it only when the objective really is a
    monotone combination of independent per-block terms (e.g. a per-axis profile judged on
    its own peaks).

    ``combine`` maps the blocks' own values (n_blocks,) to the full objective's value; the
    result is the concatenation of the blocks' bests with ``combine`` of their best values,
    so no extra evaluation is spent: nfev is exactly ``population * iterations``.
    """
    if budget is None:
        budget = (PAPER_POPULATION, PAPER_ITERATIONS)
    if not isinstance(budget, tuple | list) or len(budget) != 2:
        raise OptimizerError(f"budget must be a (population, iterations) pair, got {budget!r}")
    population = _check_positive_int(
        "budget population", budget[0], minimum=2 if method == "ga" else 1
    )
    iterations = _check_positive_int("budget iterations", budget[1])
    lower, upper = _as_bounds(bounds)
    covered = np.zeros(lower.size, dtype=int)
    for block in blocks:
        covered[block] += 1
    if not np.all(covered == 1):
        raise OptimizerError("blocks must cover every variable exactly once")
    seeds = None if x0 is None else np.atleast_2d(np.asarray(x0, dtype=float))
    children = rng.spawn(len(blocks))
    optimizers = [
        _build_optimizer(
            method,
            np.column_stack([lower[block], upper[block]]),
            child,
            population,
            iterations,
            None if seeds is None else seeds[:, block],
            options,
        )
        for block, child in zip(blocks, children, strict=True)
    ]
    history: list[float] = []
    nfev = 0
    stopped = False
    best_x = np.empty(lower.size)
    best_fun = math.inf
    for _ in range(iterations):
        asked = [optimizer.ask() for optimizer in optimizers]
        candidates = np.empty((asked[0].shape[0], lower.size))
        for block, part in zip(blocks, asked, strict=True):
            candidates[:, block] = part
        values = np.asarray(block_fun(candidates.copy()), dtype=float)
        if values.shape != (candidates.shape[0], len(blocks)):
            raise OptimizerError(
                f"block_fun must return shape {(candidates.shape[0], len(blocks))}, "
                f"got {values.shape}"
            )
        for column, (optimizer, part) in enumerate(zip(optimizers, asked, strict=True)):
            optimizer.tell(part, values[:, column])
        nfev += candidates.shape[0]
        for block, optimizer in zip(blocks, optimizers, strict=True):
            best_x[block] = optimizer.best_x
        best_fun = float(combine(np.array([optimizer.best_fun for optimizer in optimizers])))
        history.append(best_fun)
        if callback is not None and callback(
            IterationInfo(optimizers[0].iteration, best_x.copy(), best_fun, nfev)
        ):
            stopped = True
            break
    nit = optimizers[0].iteration
    message = (
        f"stopped by callback after {nit} of {iterations} iterations"
        if stopped
        else f"completed {nit} iterations ({nfev} evaluations, {len(blocks)} blocks)"
    )
    return OptimizeResult(
        x=best_x.copy(),
        fun=best_fun,
        nit=nit,
        nfev=nfev,
        history=np.asarray(history, dtype=np.float64),
        stopped_by_callback=stopped,
        message=message,
    )
