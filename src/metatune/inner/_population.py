"""An evaluated population and the InnerResult summary built from it.

Shared by every inner optimiser (the GA, differential evolution), so that they report
the same statistics the same way, computed from evaluations already made: nothing is
simulated twice for bookkeeping.
"""

from __future__ import annotations

import math

import numpy as np

from metatune import config as defaults
from metatune.attempt import Candidate, GainStats, Generation, InnerResult, Stats, StopReason
from metatune.case import GAIN_NAMES, METRIC_NAMES, Case, Gains
from metatune.objective import baseline_cost, fitness, success_score
from metatune.sim import PopulationMetrics


class Batch:
    """An evaluated set of candidates: gains, metrics and the three scores."""

    def __init__(self, gains: np.ndarray, metrics: PopulationMetrics, case: Case, w: tuple):
        self.gains = gains
        self.metrics = metrics
        targets = case.targets.as_tuple()
        self.fitness = fitness(metrics.targeted, w)
        self.cost = baseline_cost(metrics.targeted, targets)
        self.score = success_score(metrics.targeted, targets)

    @staticmethod
    def join(a: Batch, ia: np.ndarray, b: Batch) -> Batch:
        """Rows `ia` of `a` followed by all of `b`."""
        out = object.__new__(Batch)
        out.gains = np.concatenate([a.gains[ia], b.gains])
        out.metrics = PopulationMetrics(np.concatenate([a.metrics.values[ia], b.metrics.values]))
        for name in ("fitness", "cost", "score"):
            setattr(out, name, np.concatenate([getattr(a, name)[ia], getattr(b, name)]))
        return out

    def take(self, idx: np.ndarray) -> Batch:
        """The rows `idx`, in that order."""
        out = object.__new__(Batch)
        out.gains = self.gains[idx]
        out.metrics = PopulationMetrics(self.metrics.values[idx])
        for name in ("fitness", "cost", "score"):
            setattr(out, name, getattr(self, name)[idx])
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


def record(generation: int, nfe: int, pop: Batch) -> Generation:
    """One point of the per-generation curve."""
    ok = ~pop.metrics.diverged
    return Generation(
        generation=generation,
        nfe=nfe,
        best_fitness=float(pop.fitness.min()),
        best_cost=float(pop.cost.min()),
        mean_cost=float(pop.cost[ok].mean()) if ok.any() else defaults.COST_PENALTY,
    )


def summarise(
    pop: Batch,
    best: Candidate,
    *,
    low: np.ndarray,
    high: np.ndarray,
    nfe: int,
    seconds: float,
    generations: int,
    curve: list[Generation],
    stop: StopReason,
) -> InnerResult:
    """The InnerResult of a run whose final population is `pop`."""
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
    top_ranges = None
    if ok.any():
        n_top = max(2, math.ceil(defaults.TOP_FRACTION * int(ok.sum())))
        top = pop.gains[np.flatnonzero(ok)[np.argsort(pop.fitness[ok], kind="stable")[:n_top]]]
        top_ranges = {name: (float(top[:, g].min()), float(top[:, g].max()))
                      for g, name in enumerate(GAIN_NAMES)}
    return InnerResult(
        best_fitness=pop.candidate(j_best),
        best=best,
        nfe=nfe,
        seconds=seconds,
        generations=generations,
        gain_stats=gain_stats,
        metric_stats=metric_stats,
        diverged_fraction=float((~ok).mean()),
        curve=curve,
        stop_reason=stop,
        top_ranges=top_ranges,
    )
