"""`rules`: each decision rule fires in a constructed situation, deterministically.

The situations are hand-built Attempts (no simulation); one end-to-end run on the AUV
checks that the rules reach all four targets with the real inner GA.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from metatune import config
from metatune.attempt import Attempt, Candidate, GainStats, Generation, InnerResult, Proposal, Stats
from metatune.case import GAIN_NAMES, Bounds, GAConfig, GainBounds, Gains, Metrics
from metatune.meta import BudgetStatus, Context
from metatune.meta.rules import RulesOptimizer, relative_factors, scale_aware_weights
from metatune.objective import baseline_cost, success_score
from metatune.plugins import get_case, get_meta_optimizer

CASE = get_case("auv")  # targets (mse 0.1, settling 2.0, overshoot 5, effort 0.1)
TARGETS = CASE.targets.as_tuple()
PASSING = (0.05, 1.5, 1.0, 0.05)


def make_attempt(
    index: int,
    *,
    metrics: tuple[float, float, float, float] = PASSING,
    highs: dict[str, float] | None = None,
    best: dict[str, float] | None = None,
    upper: tuple[str, ...] = (),
    lower: tuple[str, ...] = (),
    weights: tuple[float, float, float, float] = (1.0, 1.0, 1.0, 1.0),
    population: int = 10,
    generations: int = 10,
    diverged: bool = False,
) -> Attempt:
    """An attempt whose config has upper bounds `highs` (lows 0) and whose J-best sits at
    `best` (flagged on the upper/lower bound for the gains named)."""
    highs = {"kp": 200.0, "ki": 50.0, "kd": 50.0, **(highs or {})}
    values = {g: 0.4 * highs[g] for g in GAIN_NAMES}
    values.update(best or {})
    for g in upper:
        values[g] = 0.99 * highs[g]
    for g in lower:
        values[g] = 0.01 * highs[g]
    cfg = GAConfig(
        weights=scale_aware_weights(weights, TARGETS), population=population,
        generations=generations,
        bounds=GainBounds(**{g: Bounds(low=0.0, high=highs[g]) for g in GAIN_NAMES}),
    )
    m = (Metrics(mse=None, settling=None, overshoot=None, effort=None, diverged=True)
         if diverged else Metrics(mse=metrics[0], settling=metrics[1], overshoot=metrics[2],
                                  effort=metrics[3]))
    targeted = np.array([m.targeted()])
    cand = Candidate(gains=Gains(**values), metrics=m, fitness=1.0,
                     cost=float(baseline_cost(targeted, TARGETS)[0]),
                     score=float(success_score(targeted, TARGETS)[0]))
    stats = {g: GainStats(mean=values[g], std=0.0, min=0.0, max=highs[g], low=0.0,
                          high=highs[g], best=values[g], at_lower=g in lower,
                          at_upper=g in upper) for g in GAIN_NAMES}
    result = InnerResult(
        best_fitness=cand, best=cand, nfe=90, seconds=0.1, generations=generations,
        gain_stats=stats, metric_stats={k: Stats(mean=1, std=0, min=1, max=1)
                                        for k in ("mse", "settling", "overshoot", "effort")},
        diverged_fraction=1.0 if diverged else 0.0,
        curve=[Generation(generation=0, nfe=10, best_fitness=1.0, best_cost=cand.cost,
                          mean_cost=cand.cost)],
        stop_reason="generations",
    )
    return Attempt(index=index, seed=index, result=result, seconds=0.1,
                   proposal=Proposal(config=cfg, reasoning="", source="rules"))


def context(*history: Attempt, max_attempts: int | None = 12, seconds_used: float = 0.0,
            max_seconds: float | None = 1000.0, memory: int = 3) -> Context:
    return Context(
        case=CASE, attempt=len(history) + 1, memory=tuple(history[-memory:]) if memory else (),
        history=tuple(history),
        budget=BudgetStatus(attempts_used=len(history), max_attempts=max_attempts,
                            seconds_used=seconds_used, max_seconds=max_seconds, usd_used=0.0,
                            max_usd=0.05),
        seed=0,
    )


def ask(*history: Attempt, **kw) -> Proposal:
    return RulesOptimizer(CASE, seed=0, run_dir=None).ask(context(*history, **kw))


def high(p: Proposal, gain: str) -> float:
    return getattr(p.config.bounds, gain).high


def factors(p: Proposal) -> np.ndarray:
    return relative_factors(p.config.weights, TARGETS)


# -- start and determinism ------------------------------------------------------------------


def test_first_attempt_is_the_manual_initialisation_with_scale_aware_weights() -> None:
    p = ask()
    manual = GAConfig.manual_init()
    assert (p.config.population, p.config.generations) == (10, 10)
    assert p.config.bounds == manual.bounds
    w = np.array(p.config.weights.as_tuple())
    assert np.allclose(w * np.square(TARGETS), 1.0)  # equal after scaling by target^2
    assert "manual initialisation" in p.reasoning
    assert p.source == "rules"


def test_same_context_same_proposal_whatever_the_seed() -> None:
    history = (make_attempt(1, metrics=(0.05, 3.0, 1.0, 0.5), upper=("kd",)),
               make_attempt(2, metrics=(0.05, 2.5, 1.0, 0.4), lower=("ki",)))
    a = RulesOptimizer(CASE, seed=0, run_dir=None).ask(context(*history))
    b = RulesOptimizer(CASE, seed=123, run_dir=None).ask(context(*history))
    assert a == b
    assert a.reasoning and a.config != history[-1].proposal.config


# -- weights ------------------------------------------------------------------------------


def test_failing_metric_gets_its_weight_raised_by_how_much_it_fails() -> None:
    p = ask(make_attempt(1, metrics=(0.05, 1.5, 1.0, 0.5)))  # effort 5x its target
    f = factors(p)
    assert f[3] == pytest.approx(5.0 * f[0])
    assert f[0] == pytest.approx(f[1]) == pytest.approx(f[2])
    assert "effort" in p.reasoning and "[raise]" in p.reasoning
    worse = factors(ask(make_attempt(1, metrics=(0.05, 1.5, 1.0, 0.9))))
    assert worse[3] > f[3]


def test_all_targets_met_keeps_the_weights() -> None:
    p = ask(make_attempt(1, weights=(1.0, 2.0, 1.0, 3.0)))
    assert np.allclose(factors(p), [1.0, 2.0, 1.0, 3.0])
    assert "all targets met" in p.reasoning


# -- boundary saturation --------------------------------------------------------------------


def test_at_upper_bound_and_improving_expands() -> None:
    history = (make_attempt(1, metrics=(0.05, 4.0, 1.0, 0.05)),
               make_attempt(2, metrics=(0.05, 3.0, 1.0, 0.05), upper=("kp",)))
    p = ask(*history)
    assert high(p, "kp") == pytest.approx(200.0 * config.RULES_EXPAND_FACTOR)
    assert "kp" in p.reasoning and "[expand]" in p.reasoning


def test_at_upper_bound_and_stagnating_restricts() -> None:
    history = (make_attempt(1, metrics=(0.05, 3.0, 1.0, 0.05)),
               make_attempt(2, metrics=(0.05, 3.0, 1.0, 0.05), upper=("kd",)))
    p = ask(*history)
    assert high(p, "kd") == pytest.approx(50.0 * config.RULES_RESTRICT_FACTOR)
    assert "[restrict]" in p.reasoning


def test_two_restrictions_in_a_row_still_at_the_ceiling_expand_anyway() -> None:
    r = config.RULES_RESTRICT_FACTOR
    stuck = (0.05, 3.0, 1.0, 0.05)
    history = (make_attempt(1, metrics=stuck, upper=("kp",)),
               make_attempt(2, metrics=stuck, upper=("kp",), highs={"kp": 200 * r}),
               make_attempt(3, metrics=stuck, upper=("kp",), highs={"kp": 200 * r * r}))
    p = ask(*history)
    assert high(p, "kp") == pytest.approx(200 * r * r * config.RULES_CEILING_FACTOR)
    assert "[ceiling-chasing]" in p.reasoning
    one_restriction = ask(*history[1:])  # only one restriction in memory: restrict again
    assert high(one_restriction, "kp") == pytest.approx(200 * r * r * r)


def test_best_pinned_to_its_floor_zooms_in() -> None:
    p = ask(make_attempt(1, lower=("ki",)))
    assert high(p, "ki") == pytest.approx(50.0 * config.RULES_ZOOM_FACTOR)
    assert "[zoom]" in p.reasoning


def test_best_well_inside_tightens_around_it() -> None:
    p = ask(make_attempt(1, best={"kp": 30.0}))
    assert high(p, "kp") == pytest.approx(config.RULES_TIGHTEN_MARGIN * 30.0)
    assert "[tighten]" in p.reasoning
    assert high(ask(make_attempt(1, best={"kp": 150.0})), "kp") == 200.0  # past the middle


def test_every_candidate_diverged_restricts_every_gain() -> None:
    p = ask(make_attempt(1, diverged=True))
    for gain, h in (("kp", 200.0), ("ki", 50.0), ("kd", 50.0)):
        assert high(p, gain) == pytest.approx(h * config.RULES_RESTRICT_FACTOR)
    assert "diverged" in p.reasoning


# -- local-minimum escape -------------------------------------------------------------------


def test_persistent_effort_failure_restricts_the_gains_driving_the_input() -> None:
    heavy = (0.05, 1.5, 1.0, 0.5)
    p = ask(make_attempt(1, metrics=heavy), make_attempt(2, metrics=heavy))
    assert high(p, "kp") == pytest.approx(200.0 * config.RULES_RESTRICT_FACTOR)
    assert high(p, "kd") == pytest.approx(50.0 * config.RULES_RESTRICT_FACTOR)
    assert "[escape]" in p.reasoning


def test_persistent_slowness_with_actuator_headroom_expands() -> None:
    slow = (0.05, 3.0, 1.0, 0.05)
    p = ask(make_attempt(1, metrics=slow), make_attempt(2, metrics=slow))
    assert high(p, "kp") == pytest.approx(200.0 * config.RULES_EXPAND_FACTOR)
    assert high(p, "kd") == pytest.approx(50.0 * config.RULES_EXPAND_FACTOR)
    improving = ask(make_attempt(1, metrics=(0.05, 4.0, 1.0, 0.05)),
                    make_attempt(2, metrics=slow))
    assert "[escape]" not in improving.reasoning


# -- size and memory ------------------------------------------------------------------------


def test_size_grows_with_the_budget_used_and_the_last_attempt_is_larger() -> None:
    sizes = []
    history: list[Attempt] = []
    for k in range(1, 12):
        history.append(make_attempt(k))
        p = ask(*history)
        sizes.append((p.config.population, p.config.generations))
    assert sizes[0] < sizes[4] < sizes[9]
    assert sizes[-1][0] >= config.RULES_FINAL_POPULATION  # attempt 12 of 12
    assert "last attempt" in ask(*history).reasoning


def test_size_is_cut_to_fit_the_time_left() -> None:
    roomy = ask(make_attempt(1), make_attempt(2), seconds_used=0.2)
    tight = ask(make_attempt(1), make_attempt(2), seconds_used=999.9)
    assert tight.config.population * tight.config.generations < \
        roomy.config.population * roomy.config.generations
    assert "time left" in tight.reasoning
    unlimited = ask(make_attempt(1), make_attempt(2), max_seconds=None, max_attempts=None)
    assert (unlimited.config.population, unlimited.config.generations) == \
        (roomy.config.population, roomy.config.generations)


def test_buffer_limits_what_the_rules_look_back_over() -> None:
    history = (make_attempt(1, metrics=(0.05, 3.0, 1.0, 0.05)),
               make_attempt(2, metrics=(0.05, 3.0, 1.0, 0.05), upper=("kp",)))
    full = RulesOptimizer(CASE, seed=0, run_dir=None, buffer=2).ask(context(*history))
    one = RulesOptimizer(CASE, seed=0, run_dir=None, buffer=1).ask(context(*history))
    assert high(full, "kp") < 200.0 < high(one, "kp")  # no trend in a memory of one


def test_bad_options_are_named() -> None:
    with pytest.raises(TypeError, match="buffr"):
        RulesOptimizer(CASE, seed=0, run_dir=None, buffr=3)
    with pytest.raises(ValueError, match="buffer"):
        RulesOptimizer(CASE, seed=0, run_dir=None, buffer=0)


# -- end to end -----------------------------------------------------------------------------


def test_rules_tune_the_auv_to_all_four_targets() -> None:
    from metatune.engine import tune

    result = tune("auv", "rules", seed=0)
    assert result.best.score == 100.0
    assert result.stop_reason == "targets_met"
    assert all(a.proposal.source == "rules" and a.proposal.reasoning for a in result.attempts)
    assert math.isfinite(result.best.cost)
    assert get_meta_optimizer("rules")(CASE, seed=0, run_dir=None).name == "rules"
