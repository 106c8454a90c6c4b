"""`rules`, the offline agent: GA-Agent's decision rules, written as code.

The LLM agent reads its memory of past attempts and follows the rules of its system
prompt. `rules` applies the same rules deterministically, with no network:

- goal translation, made scale-aware: weights are kept as relative factors f_i with
  w_i = f_i / target_i^2, so J = sum_i f_i (achieved_i / target_i)^2 and no metric
  dominates by its units;
- [raise] a failing metric's factor grows by how far it misses its target;
- boundary saturation (the best within 5% of a bound): [expand] the upper bound when L
  improved, [restrict] it when L stagnated, and [ceiling-chasing]: after two restrictions
  in a row that the gain still hits, expand anyway; [zoom] a best pinned to its floor;
- [tighten] a best well inside its range: the range shrinks to twice the best;
- [escape] a metric that keeps failing while L stagnates moves the range of the gain
  physically responsible for it (the paper's local-minimum escape);
- [size] population and generations grow as attempts are used, within the time left
  (counted in the inner GA's simulations), with one larger run at the last attempt.

Every range keeps its lower bound at the gain's floor (0 in the manual initialisation:
a negative gain flips the loop's sign) and moves only its upper bound, so one number per
gain carries the scale of the search and small gains are never cut off.

Each proposal is a pure function of the context (the attempts in memory and the budget
status): the engine's resume, which replays ask/tell, reproduces it exactly.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from metatune import config
from metatune.attempt import Attempt, Proposal
from metatune.case import GAIN_NAMES, METRIC_NAMES, Bounds, Case, GAConfig, GainBounds, Weights
from metatune.inner.ga import simulations
from metatune.meta._base import BudgetStatus, Context, MetaOptimizer

# -- weights ------------------------------------------------------------------------------


def scale_aware_weights(factors: Sequence[float], targets: Sequence[float]) -> Weights:
    """w_i = f_i / target_i^2, with the factors normalised so that the smallest is 1."""
    f = np.asarray(factors, dtype=np.float64)
    w = (f / f.min()) / np.square(np.asarray(targets, dtype=np.float64))
    return Weights(**{name: float(v) for name, v in zip(METRIC_NAMES, w, strict=True)})


def relative_factors(weights: Weights, targets: Sequence[float]) -> np.ndarray:
    """The factors f_i = w_i * target_i^2 behind a set of weights (zeros lifted to the
    smallest positive one, so every metric stays in J)."""
    f = np.asarray(weights.as_tuple()) * np.square(np.asarray(targets, dtype=np.float64))
    return np.maximum(f, f[f > 0].min())


def raise_failing(
    factors: np.ndarray, achieved: Sequence[float], targets: Sequence[float]
) -> tuple[np.ndarray, list[str]]:
    """[raise] Multiply each failing metric's factor by achieved/target (clipped), keeping
    the spread between factors capped."""
    out = factors.copy()
    notes = []
    for i, (name, a, t) in enumerate(zip(METRIC_NAMES, achieved, targets, strict=True)):
        if a > t:
            step = float(np.clip(a / t, config.RULES_RAISE_MIN, config.RULES_RAISE_MAX))
            out[i] *= step
            notes.append(f"{name} {a:.3g} > {t:.3g}: weight x{step:.2g}")
    out = np.minimum(out / out.min(), config.RULES_MAX_WEIGHT_RATIO)
    return out, notes


# -- trends over the memory ---------------------------------------------------------------


def improved(window: Sequence[Attempt]) -> bool:
    """Did the last attempt's best L improve on the one before? A first result counts as
    an improvement: there is no evidence yet against the direction it points in."""
    if len(window) < 2:
        return True
    before, now = window[-2].result.best.cost, window[-1].result.best.cost
    return now < before - config.RULES_IMPROVEMENT_TOL * max(1.0, abs(before))


def persistent_failures(window: Sequence[Attempt], targets: Sequence[float]) -> set[str]:
    """Metrics the best missed in each of the last RULES_PERSISTENT attempts."""
    recent = window[-config.RULES_PERSISTENT:]
    if len(recent) < config.RULES_PERSISTENT:
        return set()
    failing = set(METRIC_NAMES)
    for a in recent:
        achieved = a.result.best.metrics.targeted()
        failing &= {m for m, v, t in zip(METRIC_NAMES, achieved, targets, strict=True) if v > t}
    return failing


def restriction_streak(gain: str, window: Sequence[Attempt]) -> int:
    """How many proposals in a row, up to the last, lowered `gain`'s upper bound while
    the gain sat on it (that is, applied [restrict])."""
    streak = 0
    for before, after in zip(reversed(window[:-1]), reversed(window[1:]), strict=True):
        lowered = _bounds(after, gain).high < _bounds(before, gain).high
        if not (before.result.gain_stats[gain].at_upper and lowered):
            break
        streak += 1
    return streak


def _bounds(attempt: Attempt, gain: str) -> Bounds:
    return getattr(attempt.proposal.config.bounds, gain)


# -- bounds -------------------------------------------------------------------------------


def scaled(b: Bounds, factor: float) -> Bounds:
    """The range with its width multiplied by `factor`, its lower bound kept."""
    width = min(config.MAX_GAIN - b.low, max(config.RULES_MIN_WIDTH, b.width * factor))
    return Bounds(low=b.low, high=b.low + width)


def escape_moves(failing: set[str], effort_ok: bool) -> dict[str, str]:
    """[escape] Which gains to move, and which way, for metrics that keep failing.

    Too much control effort: restrict the gains that drive the input (Kp, Kd). Too slow
    or inaccurate while the actuator has headroom: give those gains more room. Too much
    overshoot: restrict the integral gain (wind-up)."""
    moves: dict[str, str] = {}
    if "overshoot" in failing:
        moves["ki"] = "restrict"
    if "effort" in failing:
        moves.update(kp="restrict", kd="restrict")
    elif effort_ok and failing & {"mse", "settling"}:
        moves.update(kp="expand", kd="expand")
    return moves


def next_bounds(
    gain: str, window: Sequence[Attempt], l_improved: bool, escape: str | None
) -> tuple[Bounds, str]:
    """One gain's next search range, and a note naming the rule that chose it."""
    last = window[-1]
    b = _bounds(last, gain)
    stats = last.result.gain_stats[gain]
    where = f"{gain} {stats.best:.3g} in [{b.low:.3g}, {b.high:.3g}]"
    if stats.at_upper:
        streak = restriction_streak(gain, window)
        if streak >= config.RULES_CEILING_STREAK:
            new = scaled(b, config.RULES_CEILING_FACTOR)
            return new, (f"{where} still at the ceiling after {streak} restrictions: "
                         f"[ceiling-chasing] expand to {new.high:.3g}")
        if l_improved:
            new = scaled(b, config.RULES_EXPAND_FACTOR)
            return new, f"{where} at upper, L improved: [expand] to {new.high:.3g}"
        new = scaled(b, config.RULES_RESTRICT_FACTOR)
        return new, f"{where} at upper, L stagnated: [restrict] to {new.high:.3g}"
    if stats.at_lower:
        new = scaled(b, config.RULES_ZOOM_FACTOR)
        return new, f"{where} at its floor: [zoom] to {new.high:.3g}"
    if escape is not None:
        factor = config.RULES_EXPAND_FACTOR if escape == "expand" else config.RULES_RESTRICT_FACTOR
        new = scaled(b, factor)
        return new, f"{where}: [escape] {escape} to {new.high:.3g}"
    high = b.low + config.RULES_TIGHTEN_MARGIN * (stats.best - b.low)
    if high < b.high:
        new = Bounds(low=b.low, high=high)
        return new, f"{where} well inside: [tighten] to {new.high:.3g}"
    return b, f"{where} inside: kept"


# -- size ---------------------------------------------------------------------------------


def next_size(window: Sequence[Attempt], budget: BudgetStatus) -> tuple[int, int, str]:
    """[size] Population and generations for the next attempt, and a note.

    Small runs while exploring, growing by a step per attempt used; the last attempt
    gets one larger run. Whatever the plan, it must fit the time left: the seconds per
    remaining attempt are converted to simulations at the rate past attempts ran, and
    the size shrinks to fit (the paper's 'small GA configs when time runs low'). The
    simulations of a size are counted as the inner GA spends them: the sizing assumes
    the `ga` inner optimiser (under another one it is an estimate)."""
    used = budget.attempts_used
    pop = min(config.RULES_MAX_POPULATION,
              config.MANUAL_INIT_POPULATION + config.RULES_POPULATION_STEP * used)
    gen = min(config.RULES_MAX_GENERATIONS,
              config.MANUAL_INIT_GENERATIONS + config.RULES_GENERATION_STEP * used)
    note = f"grown by {used} attempt(s) used"
    if budget.max_attempts is not None and budget.max_attempts - used == 1:
        pop = max(pop, config.RULES_FINAL_POPULATION)
        gen = max(gen, config.RULES_FINAL_GENERATIONS)
        note = "last attempt: one larger run"
    allowance = _nfe_allowance(window, budget)
    if allowance is not None and simulations(pop, gen) > allowance:
        shrink = math.sqrt(allowance / simulations(pop, gen))
        pop = max(config.RULES_MIN_POPULATION, int(pop * shrink))
        gen = max(1, int(gen * shrink))
        note = f"cut to fit the time left (~{int(allowance)} simulations per attempt)"
    return pop, gen, f"[size] pop {pop}, gen {gen}: {note}"


def _nfe_allowance(window: Sequence[Attempt], budget: BudgetStatus) -> float | None:
    """Simulations per remaining attempt that the time budget still pays for."""
    nfe = sum(a.result.nfe for a in window)
    seconds = sum(a.result.seconds for a in window)
    if budget.max_seconds is None or nfe == 0 or seconds <= 0:
        return None
    left = max(0.0, budget.max_seconds - budget.seconds_used)
    attempts_left = 1
    if budget.max_attempts is not None:
        attempts_left = max(1, budget.max_attempts - budget.attempts_used)
    return left / attempts_left * nfe / seconds


# -- the optimiser ------------------------------------------------------------------------


class RulesOptimizer(MetaOptimizer):
    """The paper's decision rules as a deterministic, offline meta-optimiser.

    `buffer`: how many past attempts the rules look back over; None uses the engine's
    memory (B). The trend rules need two attempts, ceiling-chasing three.
    """

    name = "rules"

    def __init__(
        self,
        case: Case,
        *,
        seed: int = 0,
        run_dir: Path | None = None,
        buffer: int | None = None,
        **options: Any,
    ) -> None:
        if options:
            raise TypeError(f"unknown option(s) {', '.join(sorted(options))}; rules takes "
                            "only 'buffer' (how many past attempts to look back over)")
        if buffer is not None and (isinstance(buffer, bool) or not isinstance(buffer, int)
                                   or buffer < 1):
            raise ValueError(f"buffer must be a whole number of attempts >= 1, got {buffer!r}")
        self.buffer = buffer  # the case comes with every context; nothing else to keep

    def window(self, context: Context) -> tuple[Attempt, ...]:
        """The attempts the rules look at: the engine's memory, or the last `buffer`."""
        if self.buffer is None:
            return context.memory
        return context.history[-self.buffer:]

    def ask(self, context: Context) -> Proposal:
        """The manual initialisation first; then the rules applied to the last attempt in
        the window, each rule that fired named in the reasoning."""
        window = self.window(context)
        targets = context.case.targets.as_tuple()
        if not window:
            return self._first(targets)
        last = window[-1]
        best = last.result.best
        l_improved = improved(window)
        lines = [_trend_note(window, l_improved)]
        factors = relative_factors(last.proposal.config.weights, targets)
        if best.metrics.diverged:
            lines.append("every candidate diverged: weights kept, [restrict] every gain")
            bounds = {g: scaled(_bounds(last, g), config.RULES_RESTRICT_FACTOR)
                      for g in GAIN_NAMES}
        else:
            factors, raised = raise_failing(factors, best.metrics.targeted(), targets)
            lines.append("[raise] " + "; ".join(raised) if raised else "all targets met")
            failing = set() if l_improved else persistent_failures(window, targets)
            effort_ok = best.metrics.passes(context.case.targets)["effort"]
            moves = escape_moves(failing, effort_ok)
            if moves:
                lines.append(f"{', '.join(sorted(failing))} failed again with L stagnating: "
                             "local-minimum escape")
            bounds = {}
            for gain in GAIN_NAMES:
                bounds[gain], note = next_bounds(gain, window, l_improved, moves.get(gain))
                lines.append(note)
        pop, gen, note = next_size(window, context.budget)
        lines.append(note)
        proposal = GAConfig(weights=scale_aware_weights(factors, targets), population=pop,
                            generations=gen, bounds=GainBounds(**bounds))
        return Proposal(config=proposal, reasoning="; ".join(lines), source=self.name)

    def _first(self, targets: Sequence[float]) -> Proposal:
        """The paper's manual initialisation, its equal weights made scale-aware."""
        start = GAConfig.manual_init()
        proposal = start.model_copy(update={"weights": scale_aware_weights([1.0] * 4, targets)})
        return Proposal(config=proposal, source=self.name, reasoning=(
            f"manual initialisation (pop {start.population}, gen {start.generations}, "
            "wide bounds), equal scale-aware weights w_i = 1/target_i^2"))


def _trend_note(window: Sequence[Attempt], l_improved: bool) -> str:
    best = window[-1].result.best
    if len(window) == 1:
        return f"L {best.cost:.3g}, score {best.score:.0f} (first result)"
    before = window[-2].result.best.cost
    trend = "improved" if l_improved else "stagnated"
    return f"L {before:.3g} -> {best.cost:.3g} ({trend}), score {best.score:.0f}"
