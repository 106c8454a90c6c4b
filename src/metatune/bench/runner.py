"""The benchmark matrix: every (case, method, seed) cell one run, on one executor.

    plan:    cells = cases x methods x seeds, each with its run directory
             runs/<case>/<method>/seed<k> under the bench directory
    skip:    cells already in bench.sqlite with the same configuration
    run:     the rest on the executor (a half-finished run resumes from its journal)
    record:  each finished cell's row, committed as it arrives
    report:  the summary of the requested cells, read back from the database

Every cell is a deterministic function of its spec and rows are read back in a fixed
order, so the table is the same whatever the executor, the worker count or how often
the bench was interrupted.
"""

from __future__ import annotations

import re
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from rich.console import Console
from rich.progress import (
    BarColumn,
    MofNCompleteColumn,
    Progress,
    TextColumn,
    TimeElapsedColumn,
    TimeRemainingColumn,
)

from metatune import config, plugins
from metatune.bench.cells import CellOutcome, CellSpec, run_cell
from metatune.bench.database import BenchDatabase
from metatune.bench.executors import Executor
from metatune.bench.methods import DEFAULT_METHODS, MethodSpec, parse_methods
from metatune.bench.summary import Summary


@dataclass(frozen=True)
class BenchBudget:
    """The shared budget of every run. `max_attempts` None: each method's default (K_max,
    the cascade its own cap); the other Nones mean unlimited."""

    max_attempts: int | None = None
    max_seconds: float | None = config.MAX_SECONDS
    max_cost_usd: float | None = config.MAX_COST_USD


@dataclass
class BenchReport:
    """What a bench did and found."""

    summary: Summary
    bench_dir: Path
    cells: int
    skipped: int
    ran: int
    resumed: int
    errors: list[CellOutcome]
    seconds: float

    @property
    def nfe(self) -> int:
        return int(sum(r["nfe"] for r in self.summary.rows))


def _slug(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.,=+-]+", "_", text).strip("_") or "_"


def plan(cases: Sequence[str], methods: Sequence[MethodSpec], seeds: Sequence[int],
         budget: BenchBudget, bench_dir: Path, replay: Path | None = None) -> list[CellSpec]:
    """The cells of the grid, case-major (the order the table reads). With `replay`, an
    earlier bench directory, each llm cell replays the transcript of the same cell there."""
    from metatune.engine import Budget

    slugs: dict[Path, str] = {}
    specs = []
    for case in cases:
        for m in methods:
            where = bench_dir / "runs" / _slug(case) / _slug(m.label)
            if slugs.setdefault(where, f"{case}/{m.label}") != f"{case}/{m.label}":
                raise ValueError(f"{case}/{m.label} and {slugs[where]} would share the run "
                                 f"directory {where}; rename one of them")
            run_budget = Budget(max_attempts=m.attempt_cap(budget.max_attempts),
                                max_seconds=budget.max_seconds,
                                max_cost_usd=budget.max_cost_usd)
            for seed in seeds:
                options = m.options
                if replay is not None and m.meta == "llm" and "replay" not in options:
                    recorded = replay / where.relative_to(bench_dir) / f"seed{seed}"
                    options = {**options, "replay": str(recorded)}
                specs.append(CellSpec(
                    case=case, label=m.label, meta=m.meta, options=options, inner=m.inner,
                    seed=seed, budget=run_budget, run_dir=str(where / f"seed{seed}"),
                ))
    return specs


def check(cells: Sequence[CellSpec]) -> None:
    """Fail before any cell runs: unknown cases or optimisers, or options a factory
    rejects (each method is built once, for its first cell)."""
    from metatune.casefile import load_case

    loaded = {case: load_case(case) for case in dict.fromkeys(c.case for c in cells)}
    first: dict[str, CellSpec] = {}
    for cell in cells:
        first.setdefault(cell.label, cell)
    for cell in first.values():
        plugins.get_inner_optimizer(cell.inner)
        factory = plugins.get_meta_optimizer(cell.meta)
        try:
            factory(loaded[cell.case], seed=cell.seed, run_dir=None, **cell.options)
        except Exception as exc:
            raise ValueError(f"method {cell.label!r}: {exc}") from exc


def run_bench(
    cases: Sequence[str] | None = None,
    methods: Sequence[str | MethodSpec] | str | None = None,
    seeds: Sequence[int] | None = None,
    *,
    out: str | Path,
    budget: BenchBudget | None = None,
    executor: Executor | str = "local",
    executor_options: dict[str, Any] | None = None,
    progress: bool = True,
    console: Console | None = None,
    replay: str | Path | None = None,
) -> BenchReport:
    """Run the bench grid into the bench directory `out` and return its summary.

    Defaults: the paper's eight case studies, the paper's methods (regular, cascade,
    rules), seeds 0..4, the paper's shared budget. Finished cells are skipped; a
    half-finished run resumes from its journal. `replay`: an earlier bench directory whose
    LLM transcripts answer the llm cells (no API).
    """
    started = time.perf_counter()
    cases = list(cases or config.PAPER_CASES)
    specs_m = _methods(methods)
    seeds = list(range(config.PAPER_SEEDS) if seeds is None else seeds)
    if not seeds:
        raise ValueError("no seeds to run")
    bench_dir = Path(out)
    cells = plan(cases, specs_m, seeds, budget or BenchBudget(), bench_dir,
                 Path(replay) if replay is not None else None)
    check(cells)
    db = BenchDatabase(bench_dir)
    console = console or Console(stderr=True)
    tally = _Tally()
    try:
        todo = [c for c in cells if db.finished(c) is None]
        if todo:
            pool = executor if isinstance(executor, Executor) else \
                _executor(executor, executor_options or {})
            try:
                _run(todo, pool, db, tally, console, progress, total=len(cells))
            finally:
                if pool is not executor:
                    pool.close()
        rows = [r for c in cells if (r := db.finished(c)) is not None]
    finally:
        db.close()
    return BenchReport(
        summary=Summary(cases, specs_m, seeds, rows), bench_dir=bench_dir, cells=len(cells),
        skipped=len(cells) - len(todo), ran=tally.ran, resumed=tally.resumed,
        errors=tally.errors, seconds=time.perf_counter() - started,
    )


def _executor(name: str, options: dict[str, Any]) -> Executor:
    factory = plugins.get_executor(name)
    try:
        return factory(**options)
    except TypeError as exc:
        given = ", ".join(f"--{k}" for k in options)
        raise ValueError(f"executor {name!r} does not take {given} ({exc})") from exc


@dataclass
class _Tally:
    ran: int = 0
    resumed: int = 0
    errors: list[CellOutcome] = field(default_factory=list)


def _methods(methods: Sequence[str | MethodSpec] | str | None) -> list[MethodSpec]:
    if methods is None:
        return parse_methods(",".join(DEFAULT_METHODS))
    if isinstance(methods, str):
        return parse_methods(methods)
    out = [spec for m in methods for spec in ([m] if isinstance(m, MethodSpec)
                                              else parse_methods(m))]
    labels = [m.label for m in out]
    if len(set(labels)) != len(labels):
        raise ValueError(f"methods {labels} name a column twice")
    return out


def _run(todo: list[CellSpec], pool: Executor, db: BenchDatabase, tally: _Tally,
         console: Console, progress: bool, total: int) -> None:
    by_key = {(c.case, c.label, c.seed): c for c in todo}
    columns = (TextColumn("[bold]bench[/bold] {task.description}"), BarColumn(),
               MofNCompleteColumn(), TextColumn("cells"), TimeElapsedColumn(),
               TextColumn("ETA"), TimeRemainingColumn())
    with Progress(*columns, console=console, disable=not progress, transient=False) as bar:
        task = bar.add_task(pool.describe(), total=total, completed=total - len(todo))
        for out in pool.imap_unordered(run_cell, todo):
            spec = by_key[out.case, out.label, out.seed]
            if out.error is not None:
                tally.errors.append(out)
                bar.console.print(f"[red]cell {out.case} / {out.label} / seed {out.seed} "
                                  f"failed:[/red] {out.error}")
            else:
                db.add(spec, out)
                tally.ran += 1
                tally.resumed += out.resumed
            bar.advance(task)
