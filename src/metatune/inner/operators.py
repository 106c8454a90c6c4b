"""The paper's GA operators on plain arrays, drawing from one numpy Generator.

Shared by the inner GA (3 genes: the gains) and the cascade GA's outer loop (7 genes).
DEAP's operators draw from Python's process-global `random` module, so two runs in one
process (or a plugin) could not be seeded independently; these take the run's own
`numpy.random.Generator` instead and keep the paper's semantics (PyGAD names):
steady-state selection, single-point crossover, random-reset mutation.
"""

from __future__ import annotations

import numpy as np


def select_parents(fitness: np.ndarray, k: int) -> np.ndarray:
    """Indices of the k lowest-fitness individuals, best first (steady-state selection).

    A stable sort, so ties keep population order and runs stay reproducible.
    """
    return np.argsort(fitness, kind="stable")[:k]


def crossover(parents: np.ndarray, n_children: int, rng: np.random.Generator) -> np.ndarray:
    """Single-point crossover: child i takes parents i and i+1 (cyclically), cut at random."""
    k, n_genes = parents.shape
    first = parents[np.arange(n_children) % k]
    second = parents[(np.arange(n_children) + 1) % k]
    cut = rng.integers(1, n_genes, size=n_children) if n_genes > 1 else np.ones(n_children, int)
    take_second = np.arange(n_genes)[None, :] >= cut[:, None]
    return np.where(take_second, second, first)


def mutate(
    children: np.ndarray,
    low: np.ndarray,
    high: np.ndarray,
    rng: np.random.Generator,
    n_genes: int = 1,
    probability: float = 1.0,
) -> np.ndarray:
    """Random-reset mutation: per child, `n_genes` genes (each with `probability`) redrawn
    uniformly within their bounds."""
    out = children.copy()
    n, width = out.shape
    for i in range(n):
        genes = rng.choice(width, size=n_genes, replace=False)
        hit = rng.random(n_genes) < probability
        for g in genes[hit]:
            out[i, g] = rng.uniform(low[g], high[g])
    return out
