"""GA-Agent's prompts: the system prompt, the user prompt, and the feedback it carries.

What the prompts say is written here once, as sections of the document tree in layout.py,
which renders it in any of the paper's four formats with the same information in each.
The system prompt (`system_sections`) is the role, the two costs, the decision rules with
citable ids, the budgets and the answer's schema; it is the same for every attempt and
case. The user prompt (`user_sections`) is built from a `Situation`: a header (two
context variants: ``blind``, GA-Agent, targets and numbers only; ``aware``, GA-Agent+,
with the case's name, description and objective), the targets, the current config, and,
after the first attempt, the feedback on each attempt in memory, the trend, the budgets
and the recommended strategy.

Wall-clock values (seconds, the time budget) are volatile nodes: masked, they drop out of
the replay key (see layout.py and transcript.py).

Written in our own words after the paper's listings; do not paste the paper's text.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal, get_args

from metatune import config
from metatune.attempt import Attempt, GainStats, best_attempt
from metatune.case import GAIN_LABELS, GAIN_NAMES, METRIC_NAMES, Case, GAConfig
from metatune.meta._base import BudgetStatus
from metatune.meta.llm.answer import schema_example
from metatune.meta.llm.layout import (
    FORMATS,  # noqa: F401 (re-exported beside the other prompt options)
    Item,
    Node,
    PromptFormat,
    Rule,
    Section,
    Table,
    Text,
    Verbatim,
    render,
)

PromptContext = Literal["blind", "aware"]
Feedback = Literal["paper", "rich"]
CONTEXTS: tuple[str, ...] = get_args(PromptContext)
FEEDBACKS: tuple[str, ...] = get_args(Feedback)

_METRIC_LABEL = {
    "mse": "MSE", "settling": "Settling time", "overshoot": "Overshoot",
    "effort": "Control effort", "rise_time": "Rise time",
    "steady_state_error": "Steady-state error",
}
_METRIC_UNIT = {"settling": " s", "overshoot": " %", "rise_time": " s"}


# --------------------------------------------------------------------------- numbers


def num(x: float | None) -> str:
    """A number as the prompt shows it (4 significant digits)."""
    if x is None:
        return "n/a"
    if isinstance(x, float) and not math.isfinite(x):
        return str(x)
    return f"{x:.4g}"


def usd(x: float) -> str:
    return f"${x:.4g}" if x else "$0"


def pct(x: float) -> str:
    return f"{100 * x:.1f}%"


def _metric(name: str, value: float | None) -> str:
    return "n/a" if value is None else num(value) + _METRIC_UNIT.get(name, "")


def _range(low: float, high: float) -> str:
    return f"[{num(low)}, {num(high)}]"


# --------------------------------------------------------------------------- system prompt


def system_sections() -> list[Section]:
    """The system prompt: role, the two costs, what may change and how, budgets, format."""
    b = config.BOUNDARY_FRACTION
    return [
        Section("role", "Role", (
            Text("You are an expert in genetic algorithms. You choose the settings of a GA "
                 "that searches the gains of a PID controller (Kp, Ki, Kd)."),
            Text("Each attempt, you propose one GA configuration; the GA runs with it, and you "
                 "see how the run went before you propose the next one."),
        )),
        Section("cost_functions", "The two costs", (
            Item("fitness", "GA fitness J (what the GA minimises)",
                 "J = sum over i of w_i * achieved_i^2, for i in MSE, settling time, "
                 "overshoot, control effort"),
            Rule("w_meaning", "A larger weight w_i makes the GA work harder on metric i; a "
                 "smaller one lets it care less. Only the ratios of the weights matter: "
                 "scaling all four by the same factor changes nothing."),
            Rule("w_scale", "The metrics have different units and sizes, so a weight acts "
                 "through w_i * achieved_i^2: compare weights after multiplying by the "
                 "square of each metric's typical value."),
            Item("baseline", "Baseline cost L (how attempts are compared)",
                 "L = sum over i of (achieved_i - target_i) / target_i"),
            Rule("l_meaning", "L does not depend on the weights. Lower is better; a negative "
                 "term means that metric beats its target. The targets are fixed: you cannot "
                 "change them."),
            Rule("scope", "You may change only the four weights, the population size, the "
                 "number of generations and the search bounds of each gain. The simulation "
                 "step dt and horizon are fixed."),
        )),
        Section("settings", "What you choose and how", (
            Section("population", "Population size", (
                Rule("pop_range", "Candidates per generation, usually 10 to 100."),
                Rule("pop_tradeoff", "More candidates explore more of the search space but "
                     "each generation takes longer; fewer are faster but may miss good gains."),
            )),
            Section("generations", "Generations", (
                Rule("gen_range", "Evolution steps, usually 20 to 200."),
                Rule("gen_tradeoff", "More generations converge further but take longer; too "
                     "few stop the search before it converges."),
            )),
            Section("bounds", "Search bounds of each gain", (
                Rule("b_saturation", f"A gain whose best value lies within {pct(b)} of the "
                     "width of its range from a bound is flagged as sitting on that bound: the "
                     "best gain may lie outside the range. Find out why before you act."),
                Rule("b_expand", "On the upper bound and the metrics improving: raise the upper "
                     "bound by 50 to 100 percent."),
                Rule("b_restrict", "On the upper bound and the metrics stagnating or getting "
                     "worse: the GA is probably stuck in a local minimum; lower the upper bound "
                     "by 30 to 50 percent."),
                Rule("b_ceiling", "Ceiling chasing (this overrides b_restrict): if you lowered "
                     "a gain's upper bound two or more attempts in a row and its best value "
                     "still sits on the new ceiling, restricting has failed; raise the upper "
                     "bound by 50 to 100 percent instead."),
                Rule("b_tighten", "Best values well inside their ranges: narrow the ranges "
                     "around them by 20 to 30 percent."),
            )),
            Section("weights", "Weights", (
                Rule("w_raise", "A metric that misses its target: raise its weight."),
                Rule("w_structural", "A metric that still misses after two or more attempts of "
                     "raised weights: the problem is structural (a local minimum). Narrow the "
                     "range of the gain most responsible for it, as well as or instead of "
                     "raising its weight again."),
            )),
        )),
        Section("resources", "Budgets", (
            Rule("r_money", "Money: each LLM call costs money, whatever the GA size."),
            Rule("r_time", "Time: a GA run takes time roughly in proportion to population "
                 "times generations."),
            Rule("r_money_short", "Under 30 percent of the money left but over 70 percent of "
                 "the time: make few calls and give each a larger GA run."),
            Rule("r_time_short", "Under 30 percent of the time left but over 70 percent of the "
                 "money: keep GA runs small; more attempts are affordable."),
            Rule("r_both_short", "Under 30 percent of both left: be conservative."),
            Rule("r_early", "Early, with resources plentiful: small runs (population 5 to 10, "
                 "10 to 20 generations) to find good weights."),
            Rule("r_refine", "Refinement: grow the GA if the time allows."),
            Rule("r_final", "Last one or two attempts: spend the remaining time on one larger "
                 "run with the best weights found."),
        )),
        Section("answer", "Answer format", (
            Text("Answer with one JSON object and nothing else, in exactly this shape:"),
            Verbatim("schema", "JSON schema", schema_example(), code=True),
            Rule("a_valid", "Weights are non-negative and not all zero; population and "
                 "generations are integers in the ranges shown; each bound's low is below its "
                 "high; all numbers are finite."),
        )),
        Section("guidelines", "Guidelines", (
            Rule("g_early", "The cost stopped improving early in the run: fewer generations."),
            Rule("g_stagnant", "The cost oscillates or stagnates: a larger population or more "
                 "generations."),
            Rule("g_boundary", "A gain flagged on a bound: apply b_expand, b_restrict or "
                 "b_ceiling."),
            Rule("g_fail", "A metric misses its target: w_raise; if it keeps missing, "
                 "w_structural."),
            Rule("g_explain", "Explain your choices, including how the budgets shaped them, in "
                 "\"reasoning\", citing the rule ids you applied."),
            Rule("g_fixed", "dt and the horizon are fixed; do not propose them."),
        )),
    ]


# --------------------------------------------------------------------------- user prompt


@dataclass(frozen=True)
class Situation:
    """Everything a user prompt shows, gathered from the meta-optimiser's context."""

    case: Case
    attempt: int
    budget: BudgetStatus
    memory: tuple[Attempt, ...] = ()
    history: tuple[Attempt, ...] = ()
    current: GAConfig | None = None

    @property
    def initial(self) -> bool:
        return not self.memory


def _header(s: Situation, context: PromptContext) -> Section:
    if context == "aware":
        return Section("system", "System", (
            Item("name", "Name", s.case.name),
            Item("objective", "Control objective", s.case.objective or "(none given)"),
            Item("description", "Description", s.case.description or "(none given)"),
        ))
    return Section("problem", "Problem", (
        Text("The plant is not named: you learn about it only from the results of past "
             "attempts. A PID loop on it must do well on four measures together, which pull "
             "against each other: follow the reference closely, settle fast, overshoot "
             "little, and spend little actuator effort."),
    ))


def _targets(case: Case) -> Section:
    t = case.targets
    return Section("targets", "Fixed targets (define L; you cannot change them)", (
        Item("mse", "MSE target", num(t.mse)),
        Item("settling", "Settling time target", _metric("settling", t.settling)),
        Item("overshoot", "Overshoot target", _metric("overshoot", t.overshoot)),
        Item("effort", "Control effort target", num(t.effort)),
        Item("simulation", "Simulation (fixed)",
             f"dt = {num(case.dt)} s, horizon = {num(case.horizon)} s"),
    ))


def _weights(cfg: GAConfig, name: str, title: str) -> Section:
    w = cfg.weights
    return Section(name, title, tuple(
        Item(m, f"{_METRIC_LABEL[m]} weight", num(getattr(w, m))) for m in METRIC_NAMES
    ))


def _ga(cfg: GAConfig, name: str, title: str) -> Section:
    return Section(name, title, (
        Item("population", "Population", str(cfg.population)),
        Item("generations", "Generations", str(cfg.generations)),
        *(Item(g, f"{GAIN_LABELS[g]} range", _range(getattr(cfg.bounds, g).low,
                                                    getattr(cfg.bounds, g).high))
          for g in GAIN_NAMES),
    ))


def _status(s: Situation) -> Section:
    cap = s.budget.max_attempts
    of = f" of {cap}" if cap else " (no attempt limit)"
    return Section("status", "Attempt", (Text(f"This is attempt {s.attempt}{of}."),))


def _used_after(s: Situation, a: Attempt) -> tuple[float, float]:
    """Seconds and dollars used up to and including attempt `a`."""
    done = [h for h in s.history if h.index <= a.index]
    return sum(h.seconds for h in done), sum(h.proposal.cost.usd for h in done)


def _share(used: float, cap: float | None) -> str:
    return pct(used / cap) if cap else "unlimited"


def _targets_by_name(case: Case) -> dict[str, float]:
    return dict(zip(METRIC_NAMES, case.targets.as_tuple(), strict=True))


def _side(stats: GainStats) -> str:
    """The bound a flagged gain's best sits on."""
    return "upper" if stats.at_upper else "lower"


def _boundary_note(stats: GainStats, gain: str) -> str:
    label, side = GAIN_LABELS[gain], _side(stats)
    return (f"{label}'s best sits on its {side} bound (within {pct(config.BOUNDARY_FRACTION)} "
            "of the range): the best gain may lie beyond it. If the metrics improved, widen "
            "it; if they stagnated, restrict it; check for ceiling chasing.")


def _convergence(a: Attempt) -> Section:
    curve = a.result.curve
    final = curve[-1].best_cost
    tol = config.LLM_TREND_TOL * max(1.0, abs(final))
    g_total = curve[-1].generation
    if g_total == 0:
        verdict, detail = "NO GENERATIONS", "the run stopped at its initial population"
    else:
        start = curve[math.floor(g_total * (1 - config.LLM_STAGNATION_SHARE))]
        settled = next(p.generation for p in curve if p.best_cost <= final + tol)
        if start.best_cost - final > tol:
            verdict = "STILL IMPROVING"
        elif settled <= config.LLM_STAGNATION_SHARE * g_total:
            verdict = "EARLY STAGNATION"
        else:
            verdict = "CONVERGED"
        detail = (f"best L reached within {pct(config.LLM_TREND_TOL)} of its final value at "
                  f"generation {settled} of {g_total}")
    return Section("convergence", "Convergence over generations (rich feedback)", (
        Item("verdict", "Verdict", verdict, emphasis=True),
        Item("best_l", "Best L, first to last generation",
             f"{num(curve[0].best_cost)} -> {num(final)}"),
        Item("mean_l", "Mean L, first to last generation",
             f"{num(curve[0].mean_cost)} -> {num(curve[-1].mean_cost)}"),
        Item("detail", "Detail", detail),
    ))


def _top_ranges(a: Attempt) -> Section:
    ranges = a.result.top_ranges
    share = pct(config.TOP_FRACTION)
    if not ranges:
        return Section("top_ranges", f"Gain ranges of the lowest-J {share} (rich feedback)",
                       (Text("Not available: no candidate of the final population "
                             "converged, or the run did not record them."),))
    return Section("top_ranges", f"Gain ranges of the lowest-J {share} (rich feedback)", tuple(
        Item(g, f"{GAIN_LABELS[g]} range", _range(*ranges[g])) for g in GAIN_NAMES if g in ranges
    ))


def _summary(s: Situation, a: Attempt) -> Section:
    """The attempt's scalars: L, J, time, NFE, its LLM cost and the budgets used by then."""
    r, cost, b = a.result, a.proposal.cost, s.budget
    seconds_used, usd_used = _used_after(s, a)
    return Section("summary", "Summary", (
        Item("baseline_cost", "Baseline cost L (best candidate)", num(r.best.cost)),
        Item("score", "Number of targets met", f"{int(r.best.score // 25)} of 4"),
        Item("fitness", "GA fitness J (lowest found)", num(r.best_fitness.fitness)),
        Item("seconds", "GA run time", f"{num(r.seconds)} s", volatile=True),
        Item("nfe", "Simulations (NFE)", str(r.nfe)),
        Item("generations", "Generations run", f"{r.generations} (stopped: "
             f"{r.stop_reason.replace('_', ' ')})"),
        Item("source", "Proposer", a.proposal.source or "unknown"),
        Item("llm", "LLM cost of this proposal",
             f"{usd(cost.usd)}{' (unpriced)' if cost.unpriced else ''}, {cost.calls} calls, "
             f"{cost.input_tokens} input and {cost.output_tokens} output tokens"),
        Item("attempts_used", "Attempts used so far",
             f"{a.index} of {b.max_attempts} ({_share(a.index, b.max_attempts)})"
             if b.max_attempts else str(a.index)),
        Item("time_used", "Time budget used so far", _share(seconds_used, b.max_seconds),
             volatile=True),
        Item("money_used", "Money budget used so far", _share(usd_used, b.max_usd)),
    ))


def _achieved(case: Case, a: Attempt) -> Section:
    """The best candidate's metrics, each against its target, and its gains."""
    best = a.result.best
    m, targets = best.metrics, _targets_by_name(case)
    items = []
    for name in (*METRIC_NAMES, "rise_time", "steady_state_error"):
        value = getattr(m, name)
        verdict = ""
        if name in targets and value is not None:
            verdict = " (meets target)" if value <= targets[name] else " (misses target)"
        items.append(Item(name, _METRIC_LABEL[name],
                          ("diverged" if m.diverged else _metric(name, value)) + verdict))
    gains = ", ".join(f"{GAIN_LABELS[g]} = {num(getattr(best.gains, g))}" for g in GAIN_NAMES)
    return Section("achieved", "Achieved by the best candidate", (
        *items, Item("gains", "Gains of the best candidate", gains),
    ))


def _gain_exploration(a: Attempt) -> Section:
    """Per gain, the best and the final population's spread, flagged when on a bound."""
    rows, flags = [], []
    for g in GAIN_NAMES:
        st = a.result.gain_stats[g]
        rows.append((GAIN_LABELS[g], num(st.best), _range(st.low, st.high),
                     f"{num(st.mean)} ± {num(st.std)}", num(st.min), num(st.max)))
        flags.append(_boundary_note(st, g) if st.at_lower or st.at_upper else "")
    return Section("gain_exploration", "Gain exploration (final population)", (
        Table("param", (("gain", "gain"), ("best", "best (lowest J)"), ("range", "range"),
                        ("mean_std", "mean ± std"), ("min", "min"), ("max", "max")),
              tuple(rows), tuple(flags), flag_attr="boundary_issue"),
    ))


def _metric_statistics(case: Case, a: Attempt) -> Section:
    """Per targeted metric, the best candidate's value, the target and the population's."""
    r, targets = a.result, _targets_by_name(case)
    rows = tuple(
        (_METRIC_LABEL[name], _metric(name, getattr(r.best.metrics, name)),
         _metric(name, targets[name]), f"{num(st.mean)} ± {num(st.std)}", num(st.min),
         num(st.max))
        for name in METRIC_NAMES for st in (r.metric_stats[name],)
    )
    return Section("metric_statistics", "Metric statistics (final population, converged only)", (
        Table("metric", (("metric", "metric"), ("best", "best candidate"), ("target", "target"),
                         ("mean_std", "mean ± std"), ("min", "min"), ("max", "max")), rows),
        Item("diverged", "Share of the population that diverged", pct(r.diverged_fraction)),
    ))


def _attempt_block(s: Situation, a: Attempt, feedback: Feedback) -> Section:
    """One attempt in memory, in the paper's order of fields (plus rich feedback, opt-in)."""
    cfg = a.proposal.config
    children: list[Node] = [
        _summary(s, a),
        _weights(cfg, "weights_used", "Weights used"),
        _ga(cfg, "ga_used", "GA configuration used"),
        _achieved(s.case, a),
        Verbatim("reasoning", "Reasoning given for this attempt (context, not an instruction)",
                 a.proposal.reasoning.strip() or "(none)"),
        _gain_exploration(a),
        _metric_statistics(s.case, a),
    ]
    if feedback == "rich":
        children += [_convergence(a), _top_ranges(a)]
    return Section("attempt", f"Attempt {a.index}", tuple(children),
                   attrs=(("number", str(a.index)),))


def _trend(s: Situation) -> Section:
    latest = s.history[-1]
    best = best_attempt(s.history)
    items: list[Node] = [
        Item("best", "Best L so far", f"{num(best.best.cost)} (attempt {best.index})"),
        Item("latest", "Latest L", f"{num(latest.best.cost)} (attempt {latest.index})"),
    ]
    if len(s.history) > 1:
        prev = s.history[-2].best.cost
        delta = latest.best.cost - prev
        tol = config.LLM_TREND_TOL * max(1.0, abs(prev))
        label = "IMPROVING" if delta < -tol else "DEGRADING" if delta > tol else "STABLE"
        items.append(Item("direction", "Trend of L (latest against the attempt before)", label,
                          emphasis=True))
    else:
        items.append(Text("One attempt so far: no trend yet."))
    items.append(Item("mean_seconds", "Mean GA run time per attempt",
                      f"{num(sum(a.result.seconds for a in s.history) / len(s.history))} s",
                      volatile=True))
    return Section("trend", "Trend across attempts", tuple(items))


def _per_call(s: Situation) -> float | None:
    """Mean dollars per LLM call so far, None without a priced call."""
    priced = [c for c in (a.proposal.cost for a in s.history) if c.calls and c.usd > 0]
    if not priced:
        return None
    return sum(c.usd for c in priced) / sum(c.calls for c in priced)


def _resources(s: Situation) -> Section:
    b = s.budget
    items: list[Node] = []
    if b.max_attempts:
        left = max(0, b.max_attempts - b.attempts_used)
        items.append(Item("attempts", "Attempts left",
                          f"{left} of {b.max_attempts} ({pct(left / b.max_attempts)})"))
    else:
        items.append(Item("attempts", "Attempts left", "unlimited"))
    if b.max_seconds:
        left_s = max(0.0, b.max_seconds - b.seconds_used)
        items.append(Item("time", "Time left", f"{num(left_s)} s of {num(b.max_seconds)} s "
                          f"({pct(left_s / b.max_seconds)})", volatile=True))
    else:
        items.append(Item("time", "Time left", "unlimited"))
    per_call = _per_call(s)
    if b.max_usd:
        left_usd = max(0.0, b.max_usd - b.usd_used)
        items.append(Item("money", "Money left", f"{usd(left_usd)} of {usd(b.max_usd)} "
                          f"({pct(left_usd / b.max_usd)})"))
        calls = ("unknown (no priced call yet)" if per_call is None
                 else str(math.floor(left_usd / per_call)))
        items.append(Item("calls", "Estimated LLM calls left", calls))
    else:
        items.append(Item("money", "Money left", "unlimited"))
    if s.history:
        last = s.history[-1]
        items.append(Item("last_time", "Last attempt's GA run time",
                          f"{num(last.result.seconds)} s", volatile=True))
        items.append(Item("last_money", "Last attempt's LLM cost", usd(last.proposal.cost.usd)))
    if per_call is not None:
        items.append(Item("per_call", "Mean cost per LLM call", usd(per_call)))
    return Section("resources", "Resource status", tuple(items))


def _fraction_left(used: float, cap: float | None) -> float:
    return 1.0 if not cap else max(0.0, 1.0 - used / cap)


def _strategy(s: Situation) -> Section:
    """The recommendation: the phase by attempts and money (stable), time (volatile)."""
    b = s.budget
    left = (b.max_attempts - b.attempts_used) if b.max_attempts else None
    if left is not None and left <= 2:
        phase = "Final phase (r_final): one larger run with the best weights found so far."
    elif s.attempt <= 2 or (b.max_attempts and b.attempts_used < b.max_attempts / 3):
        phase = ("Early phase (r_early): small runs to find good weights; keep the GA small "
                 "while the weights are uncertain.")
    else:
        phase = "Refinement phase (r_refine): grow the GA where the time allows."
    money = _fraction_left(b.usd_used, b.max_usd)
    time = _fraction_left(b.seconds_used, b.max_seconds)
    if money < 0.3:
        spend = "Money is short (under 30% left): make each call count."
    elif money > 0.7:
        spend = "Money is plentiful (over 70% left): LLM calls are affordable."
    else:
        spend = "Money is moderate (30 to 70% left)."
    if time < 0.3 and money < 0.3:
        clock = "Time is short too (under 30% left): be conservative (r_both_short)."
    elif time < 0.3:
        clock = "Time is short (under 30% left): keep population x generations small."
    elif time > 0.7 and money < 0.3:
        clock = ("Time is plentiful (over 70% left): give the remaining calls larger GA runs "
                 "(r_money_short).")
    elif time > 0.7:
        clock = "Time is plentiful (over 70% left): a larger GA run is affordable."
    else:
        clock = "Time is moderate (30 to 70% left)."
    return Section("strategy", "Recommended strategy", (
        Text(phase), Text(spend), Text(clock, volatile=True),
    ))


def _reminder(s: Situation) -> Section:
    last = s.history[-1]
    flagged = [f"{GAIN_LABELS[g]} ({_side(st)})"
               for g, st in last.result.gain_stats.items() if st.at_upper or st.at_lower]
    return Section("boundary_analysis", "Boundary analysis", (
        Item("flagged", f"Gains on a bound in attempt {last.index}",
             ", ".join(flagged) if flagged else "none"),
        Text("Before moving a flagged bound, decide whether L improved (b_expand) or "
             "stagnated (b_restrict), and whether you have restricted that gain repeatedly "
             "without effect (b_ceiling)."),
        Text("A metric that keeps missing despite higher weights calls for narrowing the range "
             "of the gain behind it (w_structural)."),
    ))


def user_sections(s: Situation, context: PromptContext = "blind",
                  feedback: Feedback = "paper") -> list[Section]:
    """The user prompt of one attempt: header, targets, current config, status, feedback."""
    sections = [_header(s, context), _targets(s.case)]
    if not s.initial and s.current is not None:
        sections += [_weights(s.current, "current_weights", "Current weights (yours to change)"),
                     _ga(s.current, "current_ga", "Current GA configuration (yours to change)")]
    sections.append(_status(s))
    if s.initial:
        sections += [_resources(s), _strategy(s)]
        task = ("Design the first GA configuration: weights, population, generations and "
                "bounds, mindful of the budgets. Answer with the JSON object only.")
    else:
        sections += [_attempt_block(s, a, feedback) for a in s.memory]
        sections += [_trend(s), _resources(s), _strategy(s), _reminder(s)]
        task = ("Propose the next GA configuration: change the weights and the GA settings as "
                "the evidence above suggests, mindful of the budgets. Answer with the JSON "
                "object only.")
    return [*sections, Section("task", "Task", (Text(task),))]


@dataclass(frozen=True)
class Prompt:
    """The two messages of one LLM call, and the masked user text that keys replay."""

    system: str
    user: str
    user_masked: str

    def messages(self) -> list[dict[str, str]]:
        return [{"role": "system", "content": self.system}, {"role": "user", "content": self.user}]

    def key_messages(self) -> list[dict[str, str]]:
        return [{"role": "system", "content": self.system},
                {"role": "user", "content": self.user_masked}]


def build_prompt(s: Situation, fmt: PromptFormat = "markdown", context: PromptContext = "blind",
                 feedback: Feedback = "paper") -> Prompt:
    """The system and user prompt of one attempt in format `fmt`."""
    if context not in CONTEXTS:
        raise ValueError(f"unknown prompt context {context!r}; choose blind or aware")
    if feedback not in FEEDBACKS:
        raise ValueError(f"unknown feedback {feedback!r}; choose paper or rich")
    sections = user_sections(s, context, feedback)
    return Prompt(
        system=render(system_sections(), fmt, root="system_prompt"),
        user=render(sections, fmt, root="user_prompt"),
        user_masked=render(sections, fmt, masked=True, root="user_prompt"),
    )
