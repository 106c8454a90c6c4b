"""The inner GA: the paper's steady-state GA over (Kp, Ki, Kd), one batch per generation.

    population = uniform in bounds;  evaluate
    repeat for `generations`:
        stop if any evaluated candidate meets all four targets, or at the deadline
        parents  = the k = max(2, pop // 5) lowest-J individuals
        elites   = the 2 best, kept without re-evaluation
        children = single-point crossover of parent pairs, one gene reset at random
        evaluate children;  population = elites + children

A run to its generation budget therefore costs `simulations(population, generations)`
closed-loop simulations (the `rules` agent sizes its runs to the time left with it).
Statistics come from the evaluations already made (inner/_population.py).
"""

from __future__ import annotations

import time

import numpy as np

from metatune import config as defaults
from metatune.attempt import InnerResult
from metatune.case import Case, GAConfig
from metatune.inner._base import GenerationCallback, InnerOptimizer
from metatune.inner._population import Batch, record, summarise
from metatune.inner.operators import crossover, mutate, select_parents
from metatune.sim import Backend, evaluate


class GeneticAlgorithm(InnerOptimizer):
    """The paper's inner GA (PyGAD settings of the GA-Agent appendix)."""

    name = "ga"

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
        rng = np.random.default_rng(seed)
        low, high = (np.asarray(a, dtype=np.float64) for a in config.bounds.as_arrays())
        weights = config.weights.as_tuple()
        size = config.population
        n_parents, n_elites = _parents(size), _elites(size)

        def run_batch(gains: np.ndarray) -> Batch:
            return Batch(gains, evaluate(case, gains, backend=backend), case, weights)

        pop = run_batch(rng.uniform(low, high, size=(size, 3)))
        nfe = size
        best = pop.candidate(pop.ranked_best())
        curve = [record(0, nfe, pop)]
        if on_generation:
            on_generation(curve[-1])
        done = 0
        while True:
            if best.score >= 100.0:
                stop = "targets_met"
                break
            if done == config.generations:
                stop = "generations"
                break
            if deadline is not None and time.monotonic() >= deadline:
                stop = "deadline"
                break
            parents = select_parents(pop.fitness, n_parents)
            children = crossover(pop.gains[parents], size - n_elites, rng)
            children = mutate(children, low, high, rng)
            offspring = run_batch(children)
            nfe += len(children)
            done += 1
            pop = Batch.join(pop, parents[:n_elites], offspring)
            top = offspring.candidate(offspring.ranked_best())
            if top.rank_key() < best.rank_key():
                best = top
            curve.append(record(done, nfe, pop))
            if on_generation:
                on_generation(curve[-1])

        return summarise(
            pop, best, low=low, high=high, nfe=nfe, seconds=time.perf_counter() - start,
            generations=done, curve=curve, stop=stop,  # type: ignore[arg-type]
        )


def simulations(population: int, generations: int) -> int:
    """Closed-loop simulations of a run to its generation budget: the first population,
    then each generation's children (the elites are not re-evaluated)."""
    return population + generations * (population - _elites(population))


def _parents(size: int) -> int:
    return max(2, size // 5)


def _elites(size: int) -> int:
    return min(defaults.ELITES, _parents(size), size - 1)  # at least one child
