"""`metatune bench`: its arguments and what it does with them (cli.py registers it).

This module imports only argparse at load time: `metatune --help` builds every
command's parser, and should not pay for the engine, rich or matplotlib.
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path
from typing import TYPE_CHECKING

from metatune import config

if TYPE_CHECKING:
    from metatune.bench.methods import MethodSpec
    from metatune.bench.runner import BenchReport

DESCRIPTION = f"""\
Run every (case, method, seed) cell of a grid as one tuning run under a shared budget,
store one row per cell in DIR/bench.sqlite, and print the paper's tables (success score
with mean NFE; baseline cost L) with the paper's numbers beside each cell.

Methods are meta-optimisers with options: rules[buffer=5], fixed[preset=regular],
llm[model=deepseek/deepseek-chat,buffer=2,prompt=xml,context=aware,init=llm], or any
plugin's name (optuna). Aliases: regular = fixed[preset=regular], the paper's Regular GA;
de = one run of scipy's differential evolution on the gains (no meta level; population
{config.DE_BASELINE_POPULATION}, equal weights, the Regular GA's bounds and simulation budget).
Two options shape the run rather than the method: inner=NAME (the inner optimiser) and
max_attempts=N (this column's attempt cap).

Attempt caps: {config.MAX_ATTEMPTS} (the paper's K_max) for every method except cascade, which
the paper ran to the end of its outer GA (pop 5 x gen 10, up to 45 evaluations; capped here
at {config.CASCADE_MAX_EVALUATIONS}); --max-attempts sets one cap for all.

An interrupted bench resumes: run the same command again. Finished cells are skipped,
half-finished runs continue from their journals.

Examples:
  metatune bench                                  # the paper's grid: 8 cases x 3 methods x 5 seeds
  metatune bench --cases auv,cstr --methods regular,rules,optuna --seeds 0-2
  metatune bench --methods rules --sweep buffer=1,2,3,5,7
  metatune bench --executor dask --scheduler tcp://10.0.0.5:8786
"""


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.description = DESCRIPTION
    grid = p.add_argument_group("grid")
    grid.add_argument("--cases", metavar="CASES",
                      help="comma-separated case studies or TOML files (default: the paper's "
                           f"eight: {','.join(config.PAPER_CASES)})")
    grid.add_argument("--methods", metavar="METHODS",
                      help="comma-separated method specs (default: regular,cascade,rules; "
                           "plus llm when --model or --replay is given)")
    grid.add_argument("--seeds", metavar="SEEDS", default=f"0-{config.PAPER_SEEDS - 1}",
                      help="seeds as N-M and/or N,M,... (default: %(default)s)")
    grid.add_argument("--sweep", metavar="KEY=V1,V2", action="append", default=[],
                      help="expand every method into one column per value of option KEY "
                           "(repeatable: the columns are the product)")
    budget = p.add_argument_group("shared budget (per run)")
    budget.add_argument("--max-attempts", type=int, metavar="N",
                        help=f"attempt cap for every method (default: {config.MAX_ATTEMPTS}; "
                             f"cascade {config.CASCADE_MAX_EVALUATIONS})")
    budget.add_argument("--time-budget", type=float, metavar="S", default=config.MAX_SECONDS,
                        help="wall-clock seconds per run (default: %(default)g)")
    budget.add_argument("--cost-budget", type=float, metavar="USD", default=config.MAX_COST_USD,
                        help="LLM dollars per run (default: %(default)g)")
    llm = p.add_argument_group("LLM column")
    llm.add_argument("--model", help="the llm method's model (adds an llm column)")
    llm.add_argument("--api-base", metavar="URL", help="the llm method's API base URL")
    llm.add_argument("--replay", metavar="BENCH_DIR", type=Path,
                     help="answer the llm method from the transcripts of an earlier bench "
                          "directory (no API; adds an llm column)")
    run = p.add_argument_group("where it runs")
    run.add_argument("--out", metavar="DIR", type=Path, default=Path("bench-out"),
                     help="bench directory: database, run directories, figures "
                          "(default: %(default)s)")
    run.add_argument("--executor", default="local", metavar="NAME",
                     help="local (a process pool, default) or dask, or a plugin's executor")
    run.add_argument("--workers", type=int, metavar="N",
                     help="worker processes (default: one per CPU)")
    run.add_argument("--scheduler", metavar="ADDRESS",
                     help="Dask scheduler address (default: start a LocalCluster)")
    run.add_argument("--no-progress", action="store_true", help="no progress display")
    outputs = p.add_argument_group("outputs")
    outputs.add_argument("--csv", metavar="FILE", type=Path,
                         help="write the summary (one row per case and method) as CSV")
    outputs.add_argument("--json", metavar="FILE", type=Path,
                         help="write the summary and every cell as JSON")
    outputs.add_argument("--figures", metavar="DIR", type=Path,
                         help="where to write the PNG figures (default: DIR/figures)")
    outputs.add_argument("--no-figures", action="store_true", help="write no figures")


def run(args: argparse.Namespace) -> int:
    """Run the bench the arguments describe; exit status 1 if any cell failed."""
    from metatune.bench.methods import (
        DEFAULT_METHODS,
        expand_sweeps,
        parse_methods,
        parse_seeds,
        parse_sweep,
    )
    from metatune.bench.runner import BenchBudget, run_bench

    cases = [c.strip() for c in args.cases.split(",") if c.strip()] if args.cases else None
    if args.cases is not None and not cases:
        raise ValueError("--cases is empty; name at least one case study")
    llm_wanted = args.model is not None or args.replay is not None
    text = args.methods or ",".join(DEFAULT_METHODS + (("llm",) if llm_wanted else ()))
    methods = expand_sweeps(parse_methods(text), [parse_sweep(s) for s in args.sweep])
    if args.max_attempts is not None and args.max_attempts < 1:
        raise ValueError(f"--max-attempts must be at least 1 (got {args.max_attempts})")
    if args.time_budget <= 0:
        raise ValueError(f"--time-budget must be positive seconds (got {args.time_budget:g})")
    if args.cost_budget < 0:
        raise ValueError(f"--cost-budget must be at least 0 dollars (got {args.cost_budget:g})")
    if llm_wanted:
        methods = [_with_llm(m, args) for m in methods]
    executor_options = {k: v for k, v in (("workers", args.workers),
                                          ("scheduler", args.scheduler)) if v is not None}
    report = run_bench(
        cases, methods, parse_seeds(args.seeds), out=args.out,
        budget=BenchBudget(max_attempts=args.max_attempts, max_seconds=args.time_budget,
                           max_cost_usd=args.cost_budget),
        executor=args.executor, executor_options=executor_options,
        progress=not args.no_progress,
        replay=args.replay,
    )
    _print(report, args)
    return 1 if report.errors else 0


def _with_llm(method: MethodSpec, args: argparse.Namespace) -> MethodSpec:
    """The llm columns get --model and --api-base unless their spec sets them."""
    if method.meta != "llm":
        return method
    extra = {k: v for k, v in (("model", args.model), ("api_base", args.api_base))
             if v is not None and k not in method.options}
    return method.model_copy(update={"options": {**method.options, **extra}})


def _print(report: BenchReport, args: argparse.Namespace) -> None:
    from rich.console import Console

    from metatune.bench.figures import write_figures
    from metatune.bench.render import tables

    width = None  # a terminal's own width; piped output gets room for every column
    if not sys.stdout.isatty() and "COLUMNS" not in os.environ:
        width = max(120, 20 + 24 * len(report.summary.methods))
    console = Console(highlight=False, width=width)
    for table in tables(report.summary):
        console.print(table)
    err = Console(stderr=True, highlight=False, soft_wrap=True)
    err.print(
        f"{report.cells} cells: {report.ran} run ({report.resumed} resumed), "
        f"{report.skipped} already done, {len(report.errors)} failed; "
        f"total NFE {report.nfe:,}; {report.seconds:.1f} s; results in "
        f"{report.bench_dir / 'bench.sqlite'}"
    )
    if args.csv:
        report.summary.to_csv(args.csv)
        err.print(f"summary CSV: {args.csv}")
    if args.json:
        report.summary.to_json(args.json)
        err.print(f"summary JSON: {args.json}")
    if not args.no_figures and report.summary.rows:
        paths = write_figures(report.summary, args.figures or report.bench_dir / "figures")
        err.print("figures: " + ", ".join(str(p) for p in paths))
    for e in report.errors:
        err.print(f"[red]failed:[/red] {e.case} / {e.label} / seed {e.seed}: {e.error} "
                  f"(run directory {e.run_dir})")
