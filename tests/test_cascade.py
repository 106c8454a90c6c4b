"""The cascade GA: ask/tell order, memo, the paper's seed rule, caps, and a run through the
engine."""

from __future__ import annotations

import hashlib
from types import SimpleNamespace

import numpy as np
import pytest

from metatune import config
from metatune.engine import Budget, tune
from metatune.meta import BudgetStatus, Context
from metatune.meta.cascade import CascadeOptimizer, inner_seed, memo_key
from metatune.plugins import get_case

CASE = get_case("helicopter_yaw")


def _context(k: int) -> Context:
    status = BudgetStatus(k - 1, None, 0.0, None, 0.0, None)
    return Context(case=CASE, attempt=k, memory=(), history=(), budget=status, seed=0)


def _told(cost: float) -> SimpleNamespace:
    """What `tell` reads of an attempt: its result's best L."""
    return SimpleNamespace(result=SimpleNamespace(best=SimpleNamespace(cost=cost)))


def _key_of(proposal) -> tuple[float, ...]:
    c = proposal.config
    return (*c.weights.as_tuple(), c.bounds.kp.high, c.bounds.ki.high, c.bounds.kd.high)


def _drive(opt: CascadeOptimizer, cost, limit: int = 1000) -> list:
    """ask/tell until the cascade ends, with L = cost(key)."""
    proposals = []
    for k in range(1, limit):
        p = opt.ask(_context(k))
        if p is None:
            return proposals
        proposals.append(p)
        opt.tell(_told(cost(_key_of(p))))
    raise AssertionError("the cascade never ended")


def test_seed_rule_and_gene_ranges():
    opt = CascadeOptimizer(CASE, seed=3)
    p = opt.ask(_context(1))
    key = _key_of(p)
    expected = int(hashlib.md5(str(key).encode()).hexdigest()[:8], 16) % 2**31
    assert p.seed == expected == inner_seed(key)
    assert all(round(v, 6) == v for v in key)
    lo = [0, 0, 0, 0, 20, 0.5, 0.5]
    hi = [10, 10, 10, 10, 200, 50, 50]
    assert all(a <= v <= b for a, v, b in zip(lo, key, hi, strict=True))
    c = p.config
    assert (c.population, c.generations) == (10, 10)
    assert (c.bounds.kp.low, c.bounds.ki.low, c.bounds.kd.low) == (0, 0, 0)


def test_memo_key_is_plain_floats_rounded():
    key = memo_key(np.array([1.23456789, 2.0, 0.1 + 0.2, 4, 150.0000004, 1, 2]))
    assert key[0] == 1.234568 and key[2] == 0.3 and key[4] == 150.0
    assert str(key).startswith("(1.234568, 2.0, 0.3,")  # no np.float64(...) in the hash input


def test_ask_twice_without_tell_is_an_error():
    opt = CascadeOptimizer(CASE, seed=0)
    opt.ask(_context(1))
    with pytest.raises(RuntimeError, match="before the last proposal was told"):
        opt.ask(_context(2))


def test_generation_advances_only_when_all_told_and_elite_is_kept():
    opt = CascadeOptimizer(CASE, seed=1)
    first = [opt.ask(_context(1))]
    opt.tell(_told(5.0))
    assert opt.generation == 0
    for k in range(2, 6):
        first.append(opt.ask(_context(k)))
        opt.tell(_told(float(k)))  # chromosome k has L = k; the first has L = 5
    assert opt.generation == 0
    best = _key_of(first[1])  # L = 2, the lowest
    opt.ask(_context(6))
    assert opt.generation == 1
    assert memo_key(opt.genes[0]) == best  # the elite survives without re-evaluation


def test_memo_hits_cost_no_attempt_and_the_cascade_ends_after_its_generations():
    opt = CascadeOptimizer(CASE, seed=0)
    proposals = _drive(opt, cost=lambda key: sum(key[4:]) / 100)  # smaller bounds are better
    keys = [_key_of(p) for p in proposals]
    assert len(set(keys)) == len(keys)  # a chromosome is never run twice
    assert opt.generation == config.CASCADE_GENERATIONS
    full = config.CASCADE_POPULATION + config.CASCADE_GENERATIONS * (
        config.CASCADE_POPULATION - config.CASCADE_ELITES)
    assert len(proposals) < full  # converged chromosomes repeat; their repeats were memo hits


def test_max_evaluations_caps_the_asks():
    opt = CascadeOptimizer(CASE, seed=0, max_evaluations=7)
    assert len(_drive(opt, cost=lambda key: 1.0)) == 7


def test_failed_inner_run_gets_the_penalty():
    opt = CascadeOptimizer(CASE, seed=0)
    p = opt.ask(_context(1))
    opt.tell(_told(float("inf")))
    assert opt.memo[_key_of(p)] == -config.COST_PENALTY


def test_all_zero_weights_get_the_penalty_without_an_attempt():
    opt = CascadeOptimizer(CASE, seed=0)
    opt.genes[0, :4] = 0.0
    zero = memo_key(opt.genes[0])
    p = opt.ask(_context(1))
    assert _key_of(p) != zero
    assert opt.memo[zero] == -config.COST_PENALTY


def test_same_seed_and_tells_same_proposals():
    def cost(key):
        return float(np.sin(sum(key)))

    a = [p.model_dump() for p in _drive(CascadeOptimizer(CASE, seed=5), cost)]
    b = [p.model_dump() for p in _drive(CascadeOptimizer(CASE, seed=5), cost)]
    c = [p.model_dump() for p in _drive(CascadeOptimizer(CASE, seed=6), cost)]
    assert a == b
    assert a != c


def test_through_the_engine_each_evaluation_is_one_attempt():
    result = tune("auv", "cascade", seed=0, budget=Budget(max_attempts=4, max_seconds=None))
    assert len(result.attempts) == 4 and result.stop_reason == "max_attempts"
    for attempt in result.attempts:
        assert attempt.seed == inner_seed(_key_of(attempt.proposal))
        assert attempt.proposal.source == "cascade"
    assert result.total_nfe == sum(a.result.nfe for a in result.attempts)


def test_engine_stops_the_cascade_when_targets_are_met():
    result = tune(CASE, "cascade", seed=0, budget=Budget(max_attempts=50, max_seconds=None))
    assert result.stop_reason == "targets_met"
    assert result.best.score == 100.0
    assert result.attempts[-1].best.score == 100.0


def test_resumes_exactly_from_a_cut_journal(tmp_path):
    from metatune.engine import resume

    budget = Budget(max_attempts=6, max_seconds=None)
    full = tune("auv", "cascade", seed=2, budget=budget, out=tmp_path / "full")
    cut = tmp_path / "cut"
    cut.mkdir()
    (cut / "run.json").write_text((tmp_path / "full" / "run.json").read_text())
    lines = (tmp_path / "full" / "attempts.jsonl").read_text().splitlines(keepends=True)
    (cut / "attempts.jsonl").write_text("".join(lines[:3]))
    resumed = resume(cut)
    assert [a.proposal.config for a in resumed.attempts] == \
        [a.proposal.config for a in full.attempts]
    assert [a.seed for a in resumed.attempts] == [a.seed for a in full.attempts]
    assert resumed.best == full.best
