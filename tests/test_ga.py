"""The inner GA: the paper's operators, its stop rules, its NFE ledger, its statistics."""

from __future__ import annotations

import itertools
import time

import numpy as np
import pytest
from tiny_run import one_case_plugin

import metatune
from metatune import config
from metatune.case import GAConfig, Targets
from metatune.inner import GeneticAlgorithm
from metatune.inner.operators import crossover, mutate, select_parents
from metatune.objective import baseline_cost
from metatune.sim import evaluate


@pytest.fixture(scope="module")
def auv() -> metatune.Case:
    return metatune.get_case("auv")


def _config(pop: int = 10, gen: int = 10) -> GAConfig:
    return GAConfig.manual_init(generations=gen).model_copy(update={"population": pop})


def test_select_parents_is_top_k_best_first_and_stable() -> None:
    fit = np.array([3.0, 1.0, 2.0, 1.0, 5.0])
    assert select_parents(fit, 3).tolist() == [1, 3, 2]


def test_crossover_is_single_point_between_neighbouring_parents() -> None:
    parents = np.array([[0.0, 0.0, 0.0], [1.0, 1.0, 1.0], [2.0, 2.0, 2.0]])
    children = crossover(parents, 6, np.random.default_rng(0))
    for i, child in enumerate(children):
        first, second = parents[i % 3], parents[(i + 1) % 3]
        cut = int(np.argmax(child != first[0])) if (child != first[0]).any() else 3
        assert 1 <= cut <= 2, "the cut lies strictly inside the chromosome"
        assert np.array_equal(child[:cut], first[:cut])
        assert np.array_equal(child[cut:], second[cut:])


def test_mutation_resets_exactly_one_gene_within_its_bounds() -> None:
    children = np.full((50, 3), -1.0)
    low, high = np.array([0.0, 10.0, 100.0]), np.array([1.0, 20.0, 200.0])
    out = mutate(children, low, high, np.random.default_rng(1))
    changed = out != children
    assert (changed.sum(axis=1) == 1).all()
    assert ((out >= low) | ~changed).all() and ((out <= high) | ~changed).all()


def test_same_seed_same_result_bit_for_bit(auv: metatune.Case) -> None:
    a = GeneticAlgorithm().run(auv, _config(), seed=11)
    b = GeneticAlgorithm().run(auv, _config(), seed=11)
    c = GeneticAlgorithm().run(auv, _config(), seed=12)
    strip = {"seconds"}
    assert a.model_dump(exclude=strip) == b.model_dump(exclude=strip)
    assert a.model_dump(exclude=strip) != c.model_dump(exclude=strip)


def test_nfe_counts_initial_population_and_children_only(auv: metatune.Case) -> None:
    unreachable = auv.with_changes(targets=Targets(mse=1e-9, settling=1e-9, overshoot=1e-9,
                                                   effort=1e-9).model_dump())
    r = GeneticAlgorithm().run(unreachable, _config(pop=10, gen=7), seed=0)
    assert r.stop_reason == "generations"
    assert r.generations == 7
    assert r.nfe == 10 + 7 * (10 - config.ELITES)  # elites are not re-evaluated
    assert [g.nfe for g in r.curve] == [10 + k * 8 for k in range(8)]
    best_j = [g.best_fitness for g in r.curve]
    assert all(b <= a for a, b in itertools.pairwise(best_j)), "elitism keeps best J monotone"


def test_stops_when_all_targets_are_met(auv: metatune.Case) -> None:
    easy = auv.with_changes(targets=Targets(mse=10, settling=20, overshoot=100,
                                            effort=1).model_dump())
    r = GeneticAlgorithm().run(easy, _config(gen=50), seed=0)
    assert r.stop_reason == "targets_met"
    assert r.best.score == 100
    assert r.nfe == 10 and r.generations == 0


def test_stops_at_the_deadline(auv: metatune.Case) -> None:
    r = GeneticAlgorithm().run(auv, _config(gen=500), seed=0, deadline=time.monotonic())
    assert r.stop_reason == "deadline"
    assert r.generations == 0 and r.nfe == 10


def test_smallest_population_still_breeds(auv: metatune.Case) -> None:
    r = GeneticAlgorithm().run(auv, _config(pop=2, gen=3), seed=0)
    assert r.nfe == 2 + 3 * 1


def test_statistics_come_from_the_final_population(auv: metatune.Case) -> None:
    r = GeneticAlgorithm().run(auv, _config(), seed=4)
    assert r.best_fitness.fitness == min(g.best_fitness for g in r.curve)
    # the reported best is really what the simulator says about its gains
    m = evaluate(auv, [r.best.gains.as_tuple()])
    assert baseline_cost(m.targeted, auv.targets.as_tuple())[0] == r.best.cost
    assert r.best.rank_key() <= r.best_fitness.rank_key()
    for name, s in r.gain_stats.items():
        assert s.low <= s.min <= s.mean <= s.max <= s.high, name
        assert s.best == getattr(r.best_fitness.gains, name)
        margin = config.BOUNDARY_FRACTION * (s.high - s.low)
        assert s.at_upper == (s.best >= s.high - margin)
        assert s.at_lower == (s.best <= s.low + margin)
    assert set(r.metric_stats) == {"mse", "settling", "overshoot", "effort"}


def _runaway(t, x, u, p):  # type: ignore[no-untyped-def]
    return (p.a * x[0] + u[0],)


def test_all_diverged_population_is_penalised_not_nan(clean_registry) -> None:
    plant = metatune.Plant(name="runaway", dynamics=_runaway, states=("x",), inputs=("u",),
                           params={"a": 2.0})

    clean_registry(one_case_plugin(plant, reference=0.0, x0=[1.0], limits=[-1.0, 1.0],
                                   horizon=20.0), name="runaway")
    # xdot = 2x + u >= 1 from x0 = 1 whatever |u| <= 1 does: x passes 1e6 within 20 s
    r = GeneticAlgorithm().run(metatune.get_case("runaway"), _config(gen=2), seed=0)
    assert r.diverged_fraction == 1.0
    assert r.best_fitness.fitness == config.DIVERGENCE_PENALTY
    assert r.best.cost == config.COST_PENALTY and r.best.metrics.diverged
    assert all(np.isfinite(g.best_fitness) for g in r.curve)
