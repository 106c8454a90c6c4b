"""Time the paper's grid: 8 case studies x {regular, cascade, rules} x 5 seeds.

    python benchmarks/bench_paper_grid.py                 # into a fresh temporary directory
    python benchmarks/bench_paper_grid.py --out DIR --json DIR/summary.json
    python benchmarks/bench_paper_grid.py --methods regular,cascade,rules,random,de,optuna

Runs `metatune.bench.run_bench` with its defaults (the paper's shared budget: 12 attempts,
1000 s, $0.05 per run; the cascade under its own cap of 50 outer evaluations) on a local
process pool, and prints wall time, total NFE and simulations per second, per method and
overall. Target: under 5 minutes on a 2-core machine. A bench directory that already
holds finished cells is resumed, so time a fresh one.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

from rich.console import Console
from rich.table import Table

from metatune.bench import LocalExecutor, parse_methods, run_bench, tables


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, help="bench directory (default: a temporary one)")
    parser.add_argument("--methods", default="regular,cascade,rules")
    parser.add_argument("--workers", type=int, default=None, help="default: one per CPU")
    parser.add_argument("--json", type=Path, help="also write the summary as JSON")
    args = parser.parse_args(argv)

    with tempfile.TemporaryDirectory(prefix="metatune-grid-") as tmp:
        out = args.out or Path(tmp)
        started = time.perf_counter()
        with LocalExecutor(args.workers) as pool:
            report = run_bench(methods=parse_methods(args.methods), out=out, executor=pool)
        wall = time.perf_counter() - started
        console = Console(width=200 if not sys.stdout.isatty() else None, highlight=False)
        for table in tables(report.summary):
            console.print(table)
        if args.json:
            report.summary.to_json(args.json)

        per = Table(title="Paper grid: cost per method", title_justify="left")
        for col in ("method", "cells", "total NFE", "mean NFE/run", "run seconds (sum)"):
            per.add_column(col, justify="left" if col == "method" else "right")
        for m in report.summary.methods:
            rows = [r for r in report.summary.rows if r["method"] == m.label]
            nfe = sum(r["nfe"] for r in rows)
            per.add_row(m.label, str(len(rows)), f"{nfe:,}", f"{nfe / max(1, len(rows)):,.0f}",
                        f"{sum(r['seconds'] for r in rows):.1f}")
        console.print(per)
        console.print(
            f"{report.cells} cells ({report.ran} run, {report.skipped} already done) on a "
            f"{pool.describe()}: wall time {wall:.1f} s, total NFE {report.nfe:,} "
            f"({report.nfe / wall:,.0f} simulations per second of wall time)"
        )
        if report.errors:
            console.print(f"[red]{len(report.errors)} cells failed[/red]")
            return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
