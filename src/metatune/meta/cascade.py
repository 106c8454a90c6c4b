"""The paper's Cascade GA: an outer GA over theta, one outer evaluation per attempt.

The outer chromosome has seven genes: the four fitness weights (each in [0, 10]) and the
upper bounds of Kp, Ki, Kd (in [20, 200], [0.5, 50], [0.5, 50]; lower bounds are 0). Each
chromosome is one inner GA run of fixed size (pop 10, gen 10) and its outer fitness is -L
of that run's best (`InnerResult.best`, the candidate the attempt reports), -1e6 when the
inner run found nothing that did not diverge.

    population = 5 chromosomes uniform in the gene ranges;  evaluate
    repeat for 10 generations:
        parents  = the 2 highest-fitness chromosomes (steady-state selection)
        elite    = the best one, kept without re-evaluation
        children = single-point crossover of the parents, then random-reset mutation:
                   each gene redrawn uniformly in its range with probability 0.3
        evaluate children

Mutation follows what the paper's code did rather than its table's wording: the table lists
"25% of genes (~2)" and "probability 0.3", and PyGAD, given a mutation probability, ignores
the percentage and mutates every gene independently with that probability (2.1 genes per
child on average). The literal reading (2 genes, each with probability 0.3: 0.6 genes) makes
the 5-chromosome outer GA collapse onto its parents within a few generations (measured on
the paper's grid: 93.8% success at 992 NFE, against 96.9% at 1,072 NFE with PyGAD's rule and
the paper's 96.3%); `mutation_genes=2` selects it.

The operators are `metatune.inner.operators`, drawing from the meta-optimiser's own numpy
Generator, so the outer GA is a deterministic function of its seed and of what it is told:
replaying the journal's tells on resume rebuilds it exactly.

Ask/tell turns the generational loop inside out: `ask` hands out the next chromosome of
the current generation that is not memoised; `tell` records its fitness; once every
chromosome of a generation is known, the next `ask` breeds the next generation. Genes are
memoised rounded to 6 decimals (the proposal uses the rounded genes, so a key fully
determines its inner run); a memo hit costs no attempt. The inner seed of a chromosome is
`int(md5(str(key)).hexdigest()[:8], 16) % 2**31`, the paper's rule, so equal chromosomes
get equal inner runs. A chromosome whose four weights round to zero defines no fitness
(J = 0 everywhere); it gets the failure penalty without an attempt.

The outer GA ends after its generations (5 + 10 x 4 = 45 evaluations at most, fewer with
memo hits) or at `max_evaluations`, whichever is first: `ask` then returns None. The
engine's router stops it earlier on all targets met, its attempt cap or the time budget.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

import numpy as np

from metatune import config as defaults
from metatune.attempt import Attempt, Proposal
from metatune.case import GAIN_NAMES, METRIC_NAMES, Bounds, Case, GAConfig, GainBounds, Weights
from metatune.inner.operators import crossover, mutate, select_parents
from metatune.meta._base import Context, MetaOptimizer

Key = tuple[float, ...]


def memo_key(genes: np.ndarray) -> Key:
    """The chromosome rounded to `CASCADE_MEMO_DECIMALS`, as plain Python floats."""
    return tuple(round(float(g), defaults.CASCADE_MEMO_DECIMALS) for g in genes)


def inner_seed(key: Key) -> int:
    """The paper's inner seed of a chromosome: the MD5 of its key, mod 2^31."""
    return int(hashlib.md5(str(key).encode()).hexdigest()[:8], 16) % 2**31


class CascadeOptimizer(MetaOptimizer):
    """The outer GA of the paper's cascade, run through ask/tell."""

    name = "cascade"

    def __init__(
        self,
        case: Case,
        *,
        seed: int,
        run_dir: Path | None = None,
        population: int = defaults.CASCADE_POPULATION,
        generations: int = defaults.CASCADE_GENERATIONS,
        max_evaluations: int = defaults.CASCADE_MAX_EVALUATIONS,
        inner_population: int = defaults.CASCADE_INNER_POPULATION,
        inner_generations: int = defaults.CASCADE_INNER_GENERATIONS,
        mutation_genes: int | None = defaults.CASCADE_MUTATION_GENES,
    ):
        if population < defaults.CASCADE_PARENTS:
            raise ValueError(f"cascade population must be at least {defaults.CASCADE_PARENTS} "
                             f"(got {population})")
        self.rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(0,)))
        ranges = [defaults.CASCADE_WEIGHT_RANGE] * len(METRIC_NAMES) + [
            defaults.CASCADE_UPPER_BOUNDS[g] for g in GAIN_NAMES
        ]
        self.low = np.array([r[0] for r in ranges])
        self.high = np.array([r[1] for r in ranges])
        self.generations = generations
        self.max_evaluations = max_evaluations
        self.inner_population = inner_population
        self.inner_generations = inner_generations
        if mutation_genes is not None and not 1 <= mutation_genes <= len(ranges):
            raise ValueError(f"cascade mutation_genes must be 1..{len(ranges)} or None "
                             f"(got {mutation_genes})")
        self.mutation_genes = mutation_genes or len(ranges)
        self.memo: dict[Key, float] = {}
        self.evaluations = 0
        self.generation = 0
        self.genes = self.rng.uniform(self.low, self.high, size=(population, len(ranges)))
        self.fitness = np.full(population, np.nan)
        self.pending: Key | None = None

    def ask(self, context: Context) -> Proposal | None:
        if self.pending is not None:
            raise RuntimeError("cascade: ask called again before the last proposal was told")
        if self.evaluations >= self.max_evaluations:
            return None
        while True:
            self._resolve_memo_hits()
            unknown = np.flatnonzero(np.isnan(self.fitness))
            if unknown.size:
                break
            if self.generation == self.generations:
                return None
            self._breed()
        i = int(unknown[0])
        key = memo_key(self.genes[i])
        self.pending = key
        return Proposal(
            config=self._config(key),
            reasoning=(f"outer generation {self.generation}, chromosome {i + 1} of "
                       f"{len(self.genes)}: {self._describe(key)}"),
            source=self.name,
            seed=inner_seed(key),
        )

    def tell(self, attempt: Attempt) -> None:
        if self.pending is None:
            raise RuntimeError("cascade: tell without a pending proposal")
        cost = attempt.result.best.cost
        self.memo[self.pending] = -cost if np.isfinite(cost) else -defaults.COST_PENALTY
        self.pending = None
        self.evaluations += 1

    def _resolve_memo_hits(self) -> None:
        for i in np.flatnonzero(np.isnan(self.fitness)):
            key = memo_key(self.genes[i])
            if not any(key[: len(METRIC_NAMES)]):
                self.memo.setdefault(key, -defaults.COST_PENALTY)
            if key in self.memo:
                self.fitness[i] = self.memo[key]

    def _breed(self) -> None:
        """The next generation: the elite kept with its fitness, the children unknown."""
        parents = select_parents(-self.fitness, defaults.CASCADE_PARENTS)
        elites = parents[: defaults.CASCADE_ELITES]
        n_children = len(self.genes) - len(elites)
        children = crossover(self.genes[parents], n_children, self.rng)
        children = mutate(children, self.low, self.high, self.rng, n_genes=self.mutation_genes,
                          probability=defaults.CASCADE_MUTATION_PROBABILITY)
        self.genes = np.concatenate([self.genes[elites], children])
        self.fitness = np.concatenate([self.fitness[elites], np.full(n_children, np.nan)])
        self.generation += 1

    def _config(self, key: Key) -> GAConfig:
        w = dict(zip(METRIC_NAMES, key[: len(METRIC_NAMES)], strict=True))
        highs = dict(zip(GAIN_NAMES, key[len(METRIC_NAMES):], strict=True))
        return GAConfig(
            weights=Weights(**w),
            population=self.inner_population,
            generations=self.inner_generations,
            bounds=GainBounds(**{g: Bounds(low=0.0, high=h) for g, h in highs.items()}),
        )

    @staticmethod
    def _describe(key: Key) -> str:
        n = len(METRIC_NAMES)
        w = ", ".join(f"{m} {v:.3g}" for m, v in zip(METRIC_NAMES, key[:n], strict=True))
        h = ", ".join(f"{g}<={v:.4g}" for g, v in zip(GAIN_NAMES, key[n:], strict=True))
        return f"weights {w}; {h}"
