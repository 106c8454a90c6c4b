"""The inner GA: the paper's steady-state GA over (Kp, Ki, Kd), one batch per generation.

    population = uniform in bounds;  evaluate
    repeat for `generations`:
        stop if any evaluated candidate meets all four targets, or at the deadline
        parents  = the k = max(2, pop // 5) lowest-J individuals
        elites   = the 2 best, kept without re-evaluation
        children = single-point crossover of parent pairs, one gene reset at random
        evaluate children;  population = elites + children

Statistics come from the evaluations already made: nothing is simulated twice.
"""

from __future__ import annotations

import time

import numpy as np

from metatune import config as defaults
from metatune.attempt import Candidate, GainStats, Generation, InnerResult, Stats
from metatune.case import GAIN_NAMES, METRIC_NAMES, Case, GAConfig, Gains
from metatune.inner._base import GenerationCallback, InnerOptimizer
from metatune.inner.operators import crossover, mutate, select_parents
from metatune.objective import baseline_cost, fitness, success_score
from metatune.sim import Backend, PopulationMetrics, evaluate


class _Batch:
    """An evaluated set of candidates: gains, metrics and the three scores."""

    def __init__(self, gains: np.ndarray, metrics: PopulationMetrics, case: Case, w: tuple):
        self.gains = gains
        self.metrics = metrics
        targets = case.targets.as_tuple()
        self.fitness = fitness(metrics.targeted, w)
        self.cost = baseline_cost(metrics.targeted, targets)
        self.score = success_score(metrics.targeted, targets)

    @staticmethod
    def join(a: _Batch, ia: np.ndarray, b: _Batch) -> _Batch:
        out = object.__new__(_Batch)
        out.gains = np.concatenate([a.gains[ia], b.gains])
        out.metrics = PopulationMetrics(np.concatenate([a.metrics.values[ia], b.metrics.values]))
        for name in ("fitness", "cost", "score"):
            setattr(out, name, np.concatenate([getattr(a, name)[ia], getattr(b, name)]))
        return out

    def candidate(self, i: int) -> Candidate:
        return Candidate(
            gains=Gains(kp=self.gains[i, 0], ki=self.gains[i, 1], kd=self.gains[i, 2]),
            metrics=self.metrics.row(i),
            fitness=float(self.fitness[i]),
            cost=float(self.cost[i]),
            score=float(self.score[i]),
        )

    def ranked_best(self) -> int:
        """Index of the best by score, then L (Candidate.rank_key)."""
        return int(np.lexsort((self.cost, -self.score))[0])


def _stats(values: np.ndarray) -> Stats:
    if values.size == 0:
        return Stats(mean=float("nan"), std=float("nan"), min=float("nan"), max=float("nan"))
    return Stats(mean=float(values.mean()), std=float(values.std()),
                 min=float(values.min()), max=float(values.max()))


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
        n_parents = max(2, size // 5)
        n_elites = min(defaults.ELITES, n_parents)

        def run_batch(gains: np.ndarray) -> _Batch:
            return _Batch(gains, evaluate(case, gains, backend=backend), case, weights)

        pop = run_batch(rng.uniform(low, high, size=(size, 3)))
        nfe = size
        best = pop.candidate(pop.ranked_best())
        curve = [self._record(0, nfe, pop)]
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
            pop = _Batch.join(pop, parents[:n_elites], offspring)
            top = offspring.candidate(offspring.ranked_best())
            if top.rank_key() < best.rank_key():
                best = top
            curve.append(self._record(done, nfe, pop))
            if on_generation:
                on_generation(curve[-1])

        j_best = int(np.argmin(pop.fitness))
        ok = ~pop.metrics.diverged
        gain_stats = {}
        for g, name in enumerate(GAIN_NAMES):
            value = pop.gains[j_best, g]
            margin = defaults.BOUNDARY_FRACTION * (high[g] - low[g])
            gain_stats[name] = GainStats(
                **_stats(pop.gains[:, g]).model_dump(),
                low=float(low[g]), high=float(high[g]), best=float(value),
                at_lower=bool(value <= low[g] + margin), at_upper=bool(value >= high[g] - margin),
            )
        metric_stats = {
            name: _stats(pop.metrics.targeted[ok, i]) for i, name in enumerate(METRIC_NAMES)
        }
        return InnerResult(
            best_fitness=pop.candidate(j_best),
            best=best,
            nfe=nfe,
            seconds=time.perf_counter() - start,
            generations=done,
            gain_stats=gain_stats,
            metric_stats=metric_stats,
            diverged_fraction=float((~ok).mean()),
            curve=curve,
            stop_reason=stop,  # type: ignore[arg-type]
        )

    @staticmethod
    def _record(generation: int, nfe: int, pop: _Batch) -> Generation:
        ok = ~pop.metrics.diverged
        return Generation(
            generation=generation,
            nfe=nfe,
            best_fitness=float(pop.fitness.min()),
            best_cost=float(pop.cost.min()),
            mean_cost=float(pop.cost[ok].mean()) if ok.any() else defaults.COST_PENALTY,
        )
