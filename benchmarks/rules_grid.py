"""The offline agent's grid: `rules` and the Regular GA on the paper's eight cases x seeds.

    python benchmarks/rules_grid.py                      # 8 cases x seeds 0..4, both methods
    python benchmarks/rules_grid.py --seeds 5-9 --methods rules
    python benchmarks/rules_grid.py --cases auv,dc_motor --out DIR

The grid is a `metatune bench` grid (`metatune.bench.run_bench`: a local process pool, the
default budget of 12 attempts and 1000 s per run, into a temporary bench directory unless
--out is given); this script only renders its `Summary` as the markdown table of
docs/results.md: one row per (case, method) with success, mean total NFE, L and mean
attempts, each mean ± sample std over the seeds as in the bench's own tables, beside the
paper's numbers. The paper has no `rules` column: its GA-Agent, the LLM in the place `rules`
takes, stands beside it.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
from pathlib import Path

from metatune import config
from metatune.bench import MethodSpec, Summary, parse_method, parse_methods, parse_seeds, run_bench
from metatune.bench.summary import Paper

#: The paper's column beside a method that has none of its own: `rules` stands where the
#: paper's GA-Agent (the `llm` method) stood.
PAPER_COLUMN: dict[str, MethodSpec] = {"rules": parse_method("llm")}


def _pm(mean: float, std: float | None, digits: int = 2) -> str:
    """'mean +- std', with '-' for a std that one value leaves undefined."""
    return f"{mean:.{digits}f} +- " + ("-" if std is None else f"{std:.{digits}f}")


def _paper(success: Paper | None, cost: Paper | None) -> str:
    """The paper's success, NFE and L cells, '-' where it published none."""
    return " | ".join((
        _pm(success.mean, success.std, 1) if success else "-",
        f"{success.nfe:.0f}" if success and success.nfe is not None else "-",
        _pm(cost.mean, cost.std) if cost else "-",
    ))


def table(summary: Summary) -> str:
    """The markdown table: measured columns, then the paper's for the same method."""
    head = ("| case | method | success | NFE | L | attempts | paper success | paper NFE "
            "| paper L |")
    lines = [head, "|---" * (head.count("|") - 1) + "|"]
    for m in summary.methods:
        paper_of = PAPER_COLUMN.get(m.label, m)
        for case in summary.cases:
            cell = summary.cells.get((case, m.label))
            if cell is None:
                continue
            attempts = statistics.fmean(r["attempts"] for r in summary.rows_of(case, m.label))
            paper = _paper(summary.paper("success", case, paper_of),
                           summary.paper("cost", case, paper_of))
            lines.append(f"| {case} | {m.label} | {_pm(cell.success_mean, cell.success_std)} | "
                         f"{cell.nfe_mean:.0f} | {_pm(cell.cost_mean, cell.cost_std)} | "
                         f"{attempts:.1f} | {paper} |")
        success, cost = summary.average("success", m), summary.average("cost", m)
        if success is not None and cost is not None:
            attempts = statistics.fmean(r["attempts"] for r in summary.rows
                                        if r["method"] == m.label)
            lines.append(f"| average | {m.label} | {_pm(*success[:2])} | {success[2]:.0f} | "
                         f"{_pm(*cost[:2])} | {attempts:.1f} | "
                         f"{_paper(summary.paper_average(paper_of), None)} |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", default=",".join(config.PAPER_CASES))
    ap.add_argument("--seeds", default=f"0-{config.PAPER_SEEDS - 1}")
    ap.add_argument("--methods", default="rules,regular", help="bench method specs")
    ap.add_argument("--out", type=Path, help="bench directory (default: a temporary one)")
    args = ap.parse_args(argv)
    try:
        cases = [c.strip() for c in args.cases.split(",") if c.strip()]
        methods, seeds = parse_methods(args.methods), parse_seeds(args.seeds)
    except ValueError as exc:
        ap.error(str(exc))
    with tempfile.TemporaryDirectory(prefix="metatune-rules-grid-") as tmp:
        report = run_bench(cases, methods, seeds, out=args.out or Path(tmp))
    summary = report.summary
    print(table(summary))
    for m in summary.methods:
        rows = [r for r in summary.rows if r["method"] == m.label]
        ok = sum(r["success"] == 100 for r in rows)
        print(f"\n{m.label}: success 100 in {ok}/{len(rows)} runs, mean total NFE "
              f"{statistics.fmean(r['nfe'] for r in rows):.0f}")
    for e in report.errors:
        print(f"failed: {e.case} / {e.label} / seed {e.seed}: {e.error}", file=sys.stderr)
    return 1 if report.errors else 0


if __name__ == "__main__":
    sys.exit(main())
