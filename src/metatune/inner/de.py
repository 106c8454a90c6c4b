"""Differential evolution on the gains: the direct baseline, with no meta level.

scipy's `differential_evolution` searches (Kp, Ki, Kd) within the config's bounds for
`config.generations` generations, each generation one vectorised batch through
`metatune.sim.evaluate`. What a user of scipy would pick instead of a meta-optimised GA.

Fitness is scale-aware: J = sum_i w_i * (achieved_i / target_i)^2, the config's weights
applied to metrics divided by their targets, so that no metric dominates by its units
(an MSE target of 0.001 and an effort target of 0.25 weigh the same at equal weights).
The GA's J (sum w_i achieved_i^2) would leave DE chasing whichever metric has the largest
raw values; a meta-optimiser that already scales its weights (rules) is unaffected in
ranking, only in magnitude.

Same ledger and stop rule as the GA: NFE counts every simulated candidate, the run stops
as soon as any evaluated candidate meets all four targets or at the deadline. scipy
evaluates its initial population with no callback in between, so the stop check sits at
the entry of the objective: the batch after a stop condition is never simulated.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
from scipy.optimize import OptimizeResult, differential_evolution

from metatune import config as defaults
from metatune.attempt import Candidate, Generation, InnerResult, StopReason
from metatune.case import Case, GAConfig
from metatune.inner._base import GenerationCallback, InnerOptimizer
from metatune.inner._population import Batch, record, summarise
from metatune.sim import Backend, evaluate


@dataclass
class _Progress:
    """What one run has seen so far, shared by the objective and scipy's callback."""

    nfe: int = 0
    generations: int = 0  # completed after the initial population
    best: Candidate | None = None  # lowest rank key over every simulated candidate
    pop: Batch | None = None  # scipy's current population
    trials: Batch | None = None  # the last batch simulated


class _Stop(Exception):
    """Raised inside the objective to end scipy's loop without another batch."""

    def __init__(self, reason: StopReason):
        self.reason = reason


class DifferentialEvolution(InnerOptimizer):
    """scipy's differential evolution over the gains, one batch per generation."""

    name = "de"

    def __init__(
        self,
        strategy: str = defaults.DE_STRATEGY,
        mutation: float | tuple[float, float] = defaults.DE_MUTATION,
        recombination: float = defaults.DE_RECOMBINATION,
    ):
        self.strategy = strategy
        self.mutation = mutation
        self.recombination = recombination

    def run(
        self,
        case: Case,
        config: GAConfig,
        *,
        seed: int,
        deadline: float | None = None,
        backend: Backend = "auto",
        on_generation: GenerationCallback | None = None,
    ) -> InnerResult:
        start = time.perf_counter()
        low, high = (np.asarray(a, dtype=np.float64) for a in config.bounds.as_arrays())
        targets = np.asarray(case.targets.as_tuple())
        weights = tuple(np.asarray(config.weights.as_tuple()) / targets**2)
        size = max(defaults.DE_MIN_POPULATION, config.population)
        # The same initial population as the GA's for this seed, so the comparison starts
        # level; scipy's own draws come from a sibling stream, not the same numbers again.
        init = np.random.default_rng(seed).uniform(low, high, size=(size, 3))

        run = _Progress()
        curve: list[Generation] = []

        def population(gains: np.ndarray) -> Batch:
            """scipy's population after a generation: rows of the previous population and
            of the last trial batch, looked up by their gains (never re-simulated)."""
            assert run.pop is not None and run.trials is not None
            pool = Batch.join(run.pop, np.arange(len(run.pop.gains)), run.trials)
            where = {g.tobytes(): i for i, g in enumerate(pool.gains)}
            return pool.take(np.array([where[g.tobytes()] for g in np.ascontiguousarray(gains)]))

        def objective(x: np.ndarray) -> np.ndarray:
            if run.best is not None:
                if run.best.score >= 100.0:
                    raise _Stop("targets_met")
                if deadline is not None and time.monotonic() >= deadline:
                    raise _Stop("deadline")
            gains = np.ascontiguousarray(np.atleast_2d(x).T, dtype=np.float64)
            batch = Batch(gains, evaluate(case, gains, backend=backend), case, weights)
            run.nfe += len(gains)
            run.trials = batch
            top = batch.candidate(batch.ranked_best())
            if run.best is None or top.rank_key() < run.best.rank_key():
                run.best = top
            if run.pop is None:  # the initial population, before any callback
                advance(batch)
            return batch.fitness

        def advance(pop: Batch) -> None:
            """`pop` is the current population: record its point of the curve."""
            run.pop = pop
            curve.append(record(run.generations, run.nfe, pop))
            if on_generation:
                on_generation(curve[-1])

        # scipy hands the callback its OptimizeResult only under this parameter name
        def callback(intermediate_result: OptimizeResult) -> None:
            run.generations += 1
            advance(population(intermediate_result.population))

        stop: StopReason = "generations"
        try:
            differential_evolution(
                objective,
                list(zip(low, high, strict=True)),
                strategy=self.strategy,
                maxiter=config.generations,
                tol=0.0,
                atol=0.0,
                mutation=self.mutation,
                recombination=self.recombination,
                rng=np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(1,))),
                callback=callback,
                polish=False,
                init=init,
                updating="deferred",
                vectorized=True,
            )
        except _Stop as exc:
            stop = exc.reason
        assert run.pop is not None and run.best is not None  # the initial batch always runs
        if run.best.score >= 100.0:
            stop = "targets_met"
        return summarise(
            run.pop, run.best, low=low, high=high, nfe=run.nfe,
            seconds=time.perf_counter() - start, generations=run.generations, curve=curve,
            stop=stop,
        )
