"""Inspecting runs: a run directory read back as one record, one attempt in full detail,
and two runs side by side (`metatune show --attempt K`, `metatune compare`).

A run that has not finished (still running, or killed) is read from its journal, so every
view works on it too: its "best" is the best attempt so far.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from rich import box
from rich.console import Group
from rich.table import Table
from rich.text import Text

from metatune.attempt import Attempt, Candidate, Stats, best_attempt
from metatune.case import GAIN_LABELS, GAIN_NAMES, METRIC_NAMES, Case

if TYPE_CHECKING:
    from metatune.engine.run import RunConfig, TuneResult

METRIC_LABELS = {"mse": "MSE", "settling": "settling time (s)", "overshoot": "overshoot (%)",
                 "effort": "control effort"}


@dataclass(frozen=True)
class RunRecord:
    """A run directory as one object: configuration, attempts and (when finished) result.

    It has the attributes of a `TuneResult` that the views and the exporter read (case,
    method, seed, attempts, best_attempt, best, total_nfe, run_dir, stop_reason), derived
    from the attempts the same way the engine derives them, so a run reads the same
    whether it finished or not.
    """

    path: Path
    config: RunConfig
    attempts: list[Attempt]
    result: TuneResult | None

    @property
    def finished(self) -> bool:
        return self.result is not None

    @property
    def case(self) -> Case:
        return self.config.case

    @property
    def method(self) -> str:
        return self.config.method

    @property
    def seed(self) -> int:
        return self.config.seed

    @property
    def run_dir(self) -> Path:
        return self.path

    @property
    def budget(self) -> dict[str, Any]:
        """The caps as run.json holds them (None: unlimited)."""
        return self.config.budget.model_dump()

    @property
    def best_attempt(self) -> int:
        """1-based index of the best attempt (so far)."""
        return best_attempt(self.attempts).index

    @property
    def best(self) -> Candidate:
        return best_attempt(self.attempts).best

    @property
    def total_nfe(self) -> int:
        return sum(a.result.nfe for a in self.attempts)

    @property
    def total_seconds(self) -> float:
        return sum(a.seconds for a in self.attempts)

    @property
    def usd(self) -> float:
        return sum(a.proposal.cost.usd for a in self.attempts)

    @property
    def stop_reason(self) -> str:
        return self.result.stop_reason if self.result is not None else "unfinished"

    def attempt(self, k: int) -> Attempt:
        """Attempt `k` (1-based), or a ValueError saying which attempts exist."""
        if not 1 <= k <= len(self.attempts):
            raise ValueError(f"{self.path} has attempts 1..{len(self.attempts)}; there is no "
                             f"attempt {k}")
        return self.attempts[k - 1]


def load_run(path: str | Path) -> RunRecord:
    """Read a run directory: result.json when the run finished, else its journal."""
    from metatune.engine.run import load_config, load_result
    from metatune.store import RunStore

    store = RunStore.open(path)
    config = load_config(store)
    result = load_result(store)
    attempts = list(result.attempts) if result is not None else store.attempts()
    if not attempts:
        raise ValueError(f"{store.path}: no attempt has finished yet, so there is nothing to "
                         "show; wait for the first attempt or resume the run")
    return RunRecord(store.path, config, attempts, result)


def number(value: float | None, digits: int = 4) -> str:
    """`value` to `digits` significant digits for a table cell; '-' when there is none
    (a diverged candidate's metric, the statistics of an all-diverged population)."""
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "-"
    return f"{value:.{digits}g}"


def _stats_cells(s: Stats) -> tuple[str, str, str, str]:
    return number(s.mean), number(s.std), number(s.min), number(s.max)


def _verdict(ok: bool) -> str:
    return "[green]pass[/green]" if ok else "[red]fail[/red]"


# --------------------------------------------------------------------------- one attempt


def attempt_detail(run: RunRecord, k: int) -> Group:
    """Everything about attempt `k`: theta, reasoning, the inner run's statistics, where the
    best sits in its bounds, and its best's metrics against the targets."""
    a = run.attempt(k)
    c, r, p = a.proposal.config, a.result, a.proposal
    star = " (the run's best)" if k == run.best_attempt else ""
    # Text, not markup: reasoning holds brackets ("[raise]") that rich would eat as tags.
    head = Text(f"{run.case.name}, attempt {k} of {len(run.attempts)}{star}\n", style="bold")
    head.append(
        f"proposed by {p.source or run.method}; inner seed {a.seed}; "
        f"{r.nfe} NFE in {r.generations} generation(s), stopped by {r.stop_reason}; "
        f"{a.seconds:.2f} s"
        + (f"; LLM {p.cost.calls} call(s), {p.cost.input_tokens}+{p.cost.output_tokens} "
           f"tokens, ${p.cost.usd:.4f}" if p.cost.calls else "")
    )
    reasoning = Text("reasoning\n", style="bold")
    reasoning.append(p.reasoning or "-")
    if p.note:
        reasoning.append(f"\nnote: {p.note}", style="yellow")

    theta = Table(title="GA configuration (theta)", box=box.SIMPLE_HEAD, title_justify="left")
    for col in ("", "MSE", "settling", "overshoot", "effort"):
        theta.add_column(col, justify="right")
    theta.add_row("weight", *(number(w) for w in c.weights.as_tuple()))
    theta.add_row("population", str(c.population), "", "", "")
    theta.add_row("generations", str(c.generations), "", "", "")

    gains = Table(title="gains: search bounds and the best", box=box.SIMPLE_HEAD,
                  title_justify="left")
    for col in ("gain", "low", "high", "best (J)", "best (score, L)", "boundary"):
        gains.add_column(col, justify="right", no_wrap=True)
    for g in GAIN_NAMES:
        s = r.gain_stats[g]
        flag = ("[yellow]at lower[/yellow]" if s.at_lower else
                "[yellow]at upper[/yellow]" if s.at_upper else "inside")
        gains.add_row(GAIN_LABELS[g], number(s.low), number(s.high), number(s.best, 6),
                      number(getattr(a.best.gains, g), 6), flag)

    metrics = Table(title="metrics against targets", box=box.SIMPLE_HEAD, title_justify="left")
    for col in ("metric", "target", "best (score, L)", "", "best (J)"):
        metrics.add_column(col, justify="right", no_wrap=True)
    targets = run.case.targets
    ranked, lowest_j = a.best, r.best_fitness
    for name in METRIC_NAMES:
        value = getattr(ranked.metrics, name)
        metrics.add_row(
            METRIC_LABELS[name], number(getattr(targets, name)), number(value),
            _verdict(value is not None and value <= getattr(targets, name)),
            number(getattr(lowest_j.metrics, name)),
        )
    metrics.add_row("rise time (s)", "", number(ranked.metrics.rise_time), "",
                    number(lowest_j.metrics.rise_time))
    metrics.add_row("steady-state error", "", number(ranked.metrics.steady_state_error), "",
                    number(lowest_j.metrics.steady_state_error))

    population = Table(title="final population (diverged candidates left out)",
                       box=box.SIMPLE_HEAD, title_justify="left")
    for col in ("", "mean", "std", "min", "max"):
        population.add_column(col, justify="right", no_wrap=True)
    for g in GAIN_NAMES:
        s = r.gain_stats[g]
        population.add_row(GAIN_LABELS[g], *_stats_cells(s))
    for name in METRIC_NAMES:
        m = r.metric_stats.get(name)
        population.add_row(METRIC_LABELS[name], *(_stats_cells(m) if m else ("-",) * 4))
    scores = Text(
        f"best: success score {ranked.score:.0f}/100, L = {ranked.cost:.4g}, J = "
        f"{ranked.fitness:.4g}"
        + ("" if lowest_j == ranked else
           f"; lowest-J candidate: score {lowest_j.score:.0f}, L = {lowest_j.cost:.4g}, "
           f"J = {lowest_j.fitness:.4g}")
        + f"; {100 * r.diverged_fraction:.0f} % of the final population diverged"
    )
    return Group(head, Text(""), reasoning, theta, gains, metrics, population, scores)


# --------------------------------------------------------------------------- two runs


def compare_table(runs: Sequence[RunRecord]) -> Table:
    """The runs side by side: method, seed, attempts, NFE, best L, score, gains, metrics."""
    table = Table(title="runs compared", box=box.SIMPLE_HEAD, title_justify="left")
    table.add_column("")
    for run in runs:
        table.add_column(str(run.path), justify="right", overflow="fold")
    cases = {run.case.name for run in runs}

    def row(label: str, cells: Sequence[str]) -> None:
        table.add_row(label, *cells)

    row("case", [run.case.name for run in runs])
    row("method", [run.method for run in runs])
    row("seed", [str(run.seed) for run in runs])
    row("status", [run.stop_reason for run in runs])
    row("attempts", [f"{len(run.attempts)} (best: {run.best_attempt})" for run in runs])
    row("NFE", [str(run.total_nfe) for run in runs])
    row("seconds", [f"{run.total_seconds:.1f}" for run in runs])
    row("LLM $", [f"{run.usd:.4f}" for run in runs])
    row("best L", _best_marked([run.best.cost for run in runs], lower=True))
    row("success score", _best_marked([run.best.score for run in runs], lower=False, digits=3))
    for g in GAIN_NAMES:
        row(GAIN_LABELS[g], [number(getattr(run.best.gains, g), 6) for run in runs])
    for name in METRIC_NAMES:
        cells = []
        for run in runs:
            value = getattr(run.best.metrics, name)
            target = getattr(run.case.targets, name)
            ok = value is not None and value <= target
            cells.append(f"{number(value)} {_verdict(ok)}"
                         + (f" (<= {number(target)})" if len(cases) > 1 else ""))
        label = METRIC_LABELS[name]
        if len(cases) == 1:
            label += f" <= {number(getattr(runs[0].case.targets, name))}"
        row(label, cells)
    if len(cases) > 1:
        table.caption = "the runs are on different case studies: compare with care"
    return table


def _best_marked(values: Sequence[float], *, lower: bool, digits: int = 4) -> list[str]:
    """Cells with the best value bold (ties all bold)."""
    best = min(values) if lower else max(values)
    return [f"[bold]{number(v, digits)}[/bold]" if v == best and len(values) > 1
            else number(v, digits) for v in values]
