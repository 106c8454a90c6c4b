"""A fixed, hand-built GA-Agent situation (no simulation), for the prompt golden files."""

from __future__ import annotations

from metatune.attempt import (
    Attempt,
    Candidate,
    Cost,
    GainStats,
    Generation,
    InnerResult,
    Proposal,
    Stats,
)
from metatune.case import Bounds, Case, GAConfig, GainBounds, Gains, Metrics, Targets, Weights
from metatune.meta._base import BudgetStatus
from metatune.meta.llm.prompts import Situation

CASE = Case(
    name="auv", plant="auv", input=0, output=2, reference=1.0, x0=(0.0, 0.0, 0.0), trim=(0.0,),
    limits=(-0.5, 0.5), dt=0.01, horizon=20.0,
    targets=Targets(mse=0.1, settling=2.0, overshoot=5.0, effort=0.1),
    description="AUV depth step of 1 m through the stern plane.",
    objective="Reach 1 m depth quickly with little overshoot and small stern-plane effort.",
)


def _candidate(kp: float, ki: float, kd: float, mse: float, ts: float, mp: float, u: float,
               score: float) -> Candidate:
    metrics = Metrics(mse=mse, settling=ts, overshoot=mp, effort=u, rise_time=0.8,
                      steady_state_error=0.004)
    fitness = mse**2 + ts**2 + mp**2 + u**2
    cost = (mse - 0.1) / 0.1 + (ts - 2) / 2 + (mp - 5) / 5 + (u - 0.1) / 0.1
    return Candidate(gains=Gains(kp=kp, ki=ki, kd=kd), metrics=metrics, fitness=fitness,
                     cost=cost, score=score)


def _gain(best: float, low: float, high: float, upper: bool = False) -> GainStats:
    return GainStats(mean=0.6 * high, std=0.2 * high, min=low, max=high, low=low, high=high,
                     best=best, at_lower=False, at_upper=upper)


def _attempt(index: int, cfg: GAConfig, best: Candidate, reasoning: str, source: str,
             cost: Cost, seconds: float, kp_upper: bool) -> Attempt:
    hi = cfg.bounds
    result = InnerResult(
        best_fitness=best, best=best, nfe=cfg.population * (cfg.generations + 1),
        seconds=seconds, generations=cfg.generations,
        gain_stats={"kp": _gain(best.gains.kp, hi.kp.low, hi.kp.high, kp_upper),
                    "ki": _gain(best.gains.ki, hi.ki.low, hi.ki.high),
                    "kd": _gain(best.gains.kd, hi.kd.low, hi.kd.high)},
        metric_stats={m: Stats(mean=2 * v, std=v, min=v, max=5 * v)
                      for m, v in zip(("mse", "settling", "overshoot", "effort"),
                                      best.metrics.targeted(), strict=True)},
        diverged_fraction=0.1,
        curve=[Generation(generation=g, nfe=cfg.population * (g + 1), best_fitness=10.0 - g,
                          best_cost=best.cost + (cfg.generations - g) * 0.5,
                          mean_cost=best.cost + 5.0) for g in range(cfg.generations + 1)],
        stop_reason="generations",
        top_ranges={"kp": (0.9 * best.gains.kp, best.gains.kp), "ki": (0.0, 1.5),
                    "kd": (best.gains.kd, 1.1 * best.gains.kd)},
    )
    return Attempt(index=index, seed=1000 + index,
                   proposal=Proposal(config=cfg, reasoning=reasoning, cost=cost, source=source),
                   result=result, seconds=seconds + cost.seconds)


def situation(initial: bool = False) -> Situation:
    """Attempt 3 after a manual attempt 1 and an LLM attempt 2 (or attempt 1 if initial)."""
    if initial:
        budget = BudgetStatus(attempts_used=0, max_attempts=12, seconds_used=0.0,
                              max_seconds=1000.0, usd_used=0.0, max_usd=0.05)
        return Situation(case=CASE, attempt=1, budget=budget)
    manual = GAConfig.manual_init()
    second = GAConfig(
        weights=Weights(mse=2.0, settling=1.0, overshoot=4.0, effort=0.5), population=12,
        generations=15,
        bounds=GainBounds(kp=Bounds(low=0.0, high=350.0), ki=Bounds(low=0.0, high=10.0),
                          kd=Bounds(low=0.0, high=40.0)),
    )
    a1 = _attempt(1, manual, _candidate(198.4, 3.2, 21.7, 0.12, 2.6, 7.5, 0.09, 25.0),
                  "The paper's manual initialisation.", "manual", Cost(), 1.25, True)
    a2 = _attempt(2, second, _candidate(241.0, 1.1, 30.2, 0.08, 1.9, 6.1, 0.11, 50.0),
                  "Kp sat on its ceiling while L improved: b_expand.\nOvershoot misses: "
                  "w_raise.", "llm",
                  Cost(calls=1, input_tokens=2400, output_tokens=310, usd=0.00081, seconds=3.5),
                  2.0, False)
    budget = BudgetStatus(attempts_used=2, max_attempts=12, seconds_used=8.0, max_seconds=1000.0,
                          usd_used=0.00081, max_usd=0.05)
    return Situation(case=CASE, attempt=3, budget=budget, memory=(a1, a2), history=(a1, a2),
                     current=second)
