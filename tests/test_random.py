"""Random search: seeded draws from the documented space, scale-aware weights, the engine."""

from __future__ import annotations

import numpy as np

from metatune import config
from metatune.case import METRIC_NAMES
from metatune.engine import Budget, tune
from metatune.meta import BudgetStatus, Context
from metatune.meta.random_search import SPACE, Param, RandomSearch
from metatune.plugins import get_case

CASE = get_case("aircraft_pitch")


def _context(k: int) -> Context:
    status = BudgetStatus(k - 1, None, 0.0, None, 0.0, None)
    return Context(case=CASE, attempt=k, memory=(), history=(), budget=status, seed=0)


def _draws(seed: int, n: int) -> list:
    opt = RandomSearch(CASE, seed=seed)
    return [opt.ask(_context(k)).config for k in range(1, n + 1)]


def test_seeded():
    assert _draws(4, 5) == _draws(4, 5)
    assert _draws(4, 5) != _draws(5, 5)


def test_draws_stay_in_the_space_and_weights_are_scale_aware():
    configs = _draws(0, 300)
    targets = CASE.targets.as_tuple()
    lo_f, hi_f = config.RANDOM_WEIGHT_FACTOR
    for c in configs:
        factors = np.array(c.weights.as_tuple()) * np.array(targets) ** 2
        assert np.all((factors >= lo_f * (1 - 1e-12)) & (factors <= hi_f * (1 + 1e-12)))
        assert config.RANDOM_POPULATION[0] <= c.population <= config.RANDOM_POPULATION[1]
        assert config.RANDOM_GENERATIONS[0] <= c.generations <= config.RANDOM_GENERATIONS[1]
        for g in ("kp", "ki", "kd"):
            b = getattr(c.bounds, g)
            lo, hi = config.RANDOM_UPPER_BOUNDS[g]
            assert b.low == 0.0 and lo <= b.high <= hi
    # the weights are relative to 1/target^2: on this case (MSE target 0.001, settling 7 s)
    # the MSE weight is typically (7 / 0.001)^2 times settling's, so no metric is ignored
    # because of its units (the factors' ratio has median 1)
    ratio = np.median([c.weights.mse / c.weights.settling for c in configs])
    expected = (CASE.targets.settling / CASE.targets.mse) ** 2
    assert expected / 2 < ratio < expected * 2


def test_log_uniform_and_integer_ends_reachable():
    rng = np.random.default_rng(0)
    p = Param("x", 1.0, 1e4)
    values = np.array([p.draw(rng) for _ in range(4000)])
    assert abs(np.mean(values < 100.0) - 0.5) < 0.04  # the geometric midpoint halves it
    q = Param("n", 5, 50, integer=True)
    ints = {q.draw(rng) for _ in range(4000)}
    assert min(ints) == 5 and max(ints) == 50 and all(float(i).is_integer() for i in ints)


def test_space_names_every_theta_dimension():
    names = {p.name for p in SPACE}
    assert names == {*(f"w_{m}" for m in METRIC_NAMES), "population", "generations",
                     "kp_high", "ki_high", "kd_high"}


def test_through_the_engine():
    result = tune("helicopter_yaw", "random", seed=1,
                  budget=Budget(max_attempts=3, max_seconds=None))
    assert 1 <= len(result.attempts) <= 3
    assert all(a.proposal.source == "random" for a in result.attempts)
    assert result.stop_reason in ("targets_met", "max_attempts")
    again = tune("helicopter_yaw", "random", seed=1,
                 budget=Budget(max_attempts=3, max_seconds=None))
    assert [a.result.best for a in again.attempts] == [a.result.best for a in result.attempts]
