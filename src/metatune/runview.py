"""How a run looks on a terminal: the live progress display and the per-attempt table.

Used by `metatune tune`, `metatune resume` and `metatune show`; kept out of the engine,
which knows nothing of terminals, and out of cli.py, which only wires commands.
"""

from __future__ import annotations

from collections.abc import Sequence
from types import TracebackType
from typing import Any

from rich import box
from rich.console import Console
from rich.markup import escape
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn
from rich.table import Table

from metatune.attempt import Attempt, Generation, Proposal, best_attempt
from metatune.case import GAIN_LABELS, GAIN_NAMES, METRIC_NAMES, Case, Gains
from metatune.engine import STOP_REASONS, Observer, TuneResult
from metatune.inspection import number

_METRIC_LABELS = {"mse": "MSE", "settling": "t_s (s)", "overshoot": "M_p (%)", "effort": "u"}
#: Below this console width the reasoning is printed under the table, not in a column.
_WIDE = 110


class ProgressDisplay(Observer):
    """A transient progress line per attempt: generation, the attempt's best L so far, the
    run's best success score, the run's NFE.

    Disabled, it shows no progress (not a TTY, or --json), so callers need no branches.
    `header` is printed once, when the first attempt starts (the run has begun).
    """

    def __init__(
        self, console: Console, max_attempts: int | None, *, enabled: bool, header: str = ""
    ) -> None:
        self.console = console
        self.header = header
        self.max_attempts = max_attempts
        self.enabled = enabled
        self.nfe = 0
        self.score: float | None = None
        self._task: Any = None
        self._progress = Progress(
            TextColumn("{task.description}"),
            BarColumn(),
            TextColumn("gen"),
            MofNCompleteColumn(),
            TextColumn("best L {task.fields[cost]}  run's best score {task.fields[score]}  "
                       "NFE {task.fields[nfe]}"),
            TimeElapsedColumn(),
            console=console,
            transient=True,
            disable=not enabled,
        )

    def __enter__(self) -> ProgressDisplay:
        self._progress.start()
        return self

    def __exit__(self, *exc: type[BaseException] | BaseException | TracebackType | None) -> None:
        self._progress.stop()

    def attempt_started(self, index: int, proposal: Proposal) -> None:
        if self.header:
            self.console.print(self.header, markup=False, highlight=False)
            self.header = ""
        of = f" of {self.max_attempts}" if self.max_attempts else ""
        if self._task is not None:
            self._progress.remove_task(self._task)
        self._task = self._progress.add_task(
            f"attempt {index}{of}", total=proposal.config.generations,
            cost="-", score=number(self.score, 3), nfe=self.nfe,
        )

    def generation_done(self, index: int, generation: Generation) -> None:
        self._progress.update(self._task, completed=generation.generation,
                              cost=number(generation.best_cost), nfe=self.nfe + generation.nfe)

    def attempt_finished(self, attempt: Attempt) -> None:
        self.nfe += attempt.result.nfe
        self.score = max(self.score or 0.0, attempt.best.score)

    def run_finished(self, result: TuneResult) -> None:
        """Nothing: the caller prints the summary once the display is gone."""


def _theta(attempt: Attempt) -> str:
    c = attempt.proposal.config
    weights = "/".join(number(w, 3) for w in c.weights.as_tuple())
    lows, highs = c.bounds.as_arrays()
    bounds = "\n".join(
        f"{GAIN_LABELS[g]} [{number(lo)}, {number(hi)}]"
        for g, lo, hi in zip(GAIN_NAMES, lows, highs, strict=True)
    )
    return f"w {weights}\n{c.population} x {c.generations}\n{bounds}"


def _reasoning(attempt: Attempt) -> str:
    text = escape(attempt.proposal.reasoning or "-")
    if attempt.proposal.note:
        text += f"\n[yellow]{escape(attempt.proposal.note)}[/yellow]"
    return text


def attempts_table(
    case: Case, attempts: Sequence[Attempt], best: int | None, *, reasoning: bool = True
) -> Table:
    """One row per attempt: theta, NFE, its best's metrics against the targets, L, score,
    and (with `reasoning`) the reasoning behind it; attempt number `best` is starred."""
    table = Table(title=f"{escape(case.name)}: {len(attempts)} attempt(s)", box=box.SIMPLE_HEAD,
                  title_justify="left", show_lines=True, pad_edge=False, collapse_padding=True)
    table.add_column("#", justify="right", no_wrap=True)
    table.add_column("theta", no_wrap=True)
    table.add_column("NFE", justify="right")
    targets = case.targets
    for name in METRIC_NAMES:
        table.add_column(f"{_METRIC_LABELS[name]}\n<= {number(getattr(targets, name))}",
                         justify="right")
    table.add_column("L", justify="right")
    table.add_column("score", justify="right")
    if reasoning:
        table.add_column("reasoning", min_width=20, overflow="fold")
    for attempt in attempts:
        candidate = attempt.best
        if candidate.metrics.diverged:
            cells = ["[red]diverged[/red]"] * len(METRIC_NAMES)
        else:
            passes = candidate.metrics.passes(targets)
            cells = []
            for name in METRIC_NAMES:
                colour = "green" if passes[name] else "red"
                cells.append(f"[{colour}]{number(getattr(candidate.metrics, name))}[/{colour}]")
        table.add_row(
            f"{attempt.index}{' *' if attempt.index == best else ''}",
            _theta(attempt), str(attempt.result.nfe), *cells, number(candidate.cost),
            f"{candidate.score:.0f}", *([_reasoning(attempt)] if reasoning else []),
        )
    return table


def print_attempts(
    console: Console, case: Case, attempts: Sequence[Attempt], best: int | None
) -> None:
    """The attempts table (attempt number `best` starred); on a narrow console the
    reasoning follows it, one per attempt."""
    wide = console.width >= _WIDE
    console.print(attempts_table(case, attempts, best, reasoning=wide))
    if not wide:
        for attempt in attempts:
            console.print(f"{attempt.index}: {_reasoning(attempt)}")
        console.print()


def _gains(g: Gains) -> str:
    return f"Kp = {g.kp:.6g}, Ki = {g.ki:.6g}, Kd = {g.kd:.6g}"


def print_result(console: Console, result: TuneResult) -> None:
    """The attempts table, how the run ended, and the tuned gains."""
    print_attempts(console, result.case, result.attempts, result.best_attempt)
    spent = f"{result.total_nfe} NFE, {result.total_seconds:.1f} s"
    if result.cost.calls or result.cost.usd:
        unpriced = ("; some unpriced: give --option input_price=... --option output_price=... "
                    "($ per 1M tokens)") if result.cost.unpriced else ""
        spent += f", ${result.cost.usd:.4f} ({result.cost.calls} LLM calls{unpriced})"
    console.print(f"{result.method} (seed {result.seed}): stopped after "
                  f"{len(result.attempts)} attempt(s), {STOP_REASONS[result.stop_reason]}; "
                  f"{spent}")
    console.print(f"best: attempt {result.best_attempt}, success score "
                  f"[bold]{result.best.score:.0f}[/bold]/100, L = {result.best.cost:.4g}")
    console.print(f"tuned gains: [bold]{_gains(result.gains)}[/bold]")
    if result.run_dir is not None:
        console.print(f"run directory: {result.run_dir}")


def print_unfinished(console: Console, case: Case, attempts: Sequence[Attempt],
                     run_dir: str) -> None:
    """The table of a run that has no result yet (running, or killed)."""
    if not attempts:
        console.print(f"{run_dir}: no attempt finished yet")
    else:
        best = best_attempt(attempts)
        print_attempts(console, case, attempts, best.index)
        console.print(f"best so far: attempt {best.index}, success score "
                      f"{best.best.score:.0f}/100; gains {_gains(best.best.gains)}")
    console.print(f"unfinished: continue it with 'metatune resume {run_dir}'")
