"""The three ways a candidate is scored: fitness J, baseline cost L, success score.

J is what the inner GA minimises and depends on the weights a meta-optimiser chose;
L and the success score are weight-free, so attempts with different weights compare.
All three take the (N, 4) targeted metrics and handle diverged candidates (+inf rows).
"""

from __future__ import annotations

import numpy as np

from metatune import config


def fitness(targeted: np.ndarray, weights: tuple[float, ...]) -> np.ndarray:
    """J = sum_i w_i * achieved_i^2; the divergence penalty for diverged rows."""
    targeted = np.atleast_2d(targeted)
    ok = np.isfinite(targeted).all(axis=1)
    safe = np.where(ok[:, None], targeted, 0.0)
    j = (safe * safe) @ np.asarray(weights, dtype=np.float64)
    return np.where(ok, j, config.DIVERGENCE_PENALTY)


def baseline_cost(targeted: np.ndarray, targets: tuple[float, ...]) -> np.ndarray:
    """L = sum_i (achieved_i - target_i) / target_i; the cost penalty for diverged rows."""
    targeted = np.atleast_2d(targeted)
    t = np.asarray(targets, dtype=np.float64)
    ok = np.isfinite(targeted).all(axis=1)
    safe = np.where(ok[:, None], targeted, 0.0)
    cost = ((safe - t) / t).sum(axis=1)
    return np.where(ok, cost, config.COST_PENALTY)


def success_score(targeted: np.ndarray, targets: tuple[float, ...]) -> np.ndarray:
    """25 points per metric at or below its target (0..100)."""
    targeted = np.atleast_2d(targeted)
    return 25.0 * (targeted <= np.asarray(targets, dtype=np.float64)).sum(axis=1)
