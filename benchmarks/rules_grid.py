"""The issue-3 grid: `rules` and the Regular GA on the paper's eight cases x seeds.

    python benchmarks/rules_grid.py                      # 8 cases x seeds 0..4, both methods
    python benchmarks/rules_grid.py --seeds 5-9 --methods rules
    python benchmarks/rules_grid.py --cases auv,dc_motor --markdown

Prints one row per (case, method): success score mean +- std, total NFE mean and final
best L mean +- std over the seeds, beside the paper's GA-Agent and Regular GA numbers
(`paper-results.json`: success_score and baseline_cost). Runs serially in this process
(no run directories are written), each run with the default budget (12 attempts, 1000 s).
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
from pathlib import Path

from metatune import config
from metatune.engine import tune

PAPER_RESULTS = Path(__file__).resolve().parents[2] / "shared" / "paper-results.json"
METHODS = {
    "rules": ("rules", {}),
    "regular": ("fixed", {"preset": "regular"}),
}
#: The paper's column for each method: success_score and baseline_cost keys.
PAPER_KEYS = {"rules": ("ga_agent", "ga_agent"), "regular": ("regular_ga", "regular_ga_text")}


def seeds_arg(text: str) -> list[int]:
    """'0-4' or '0,2,7' -> list of seeds."""
    if "-" in text:
        lo, hi = text.split("-")
        return list(range(int(lo), int(hi) + 1))
    return [int(s) for s in text.split(",")]


def run_grid(cases: list[str], seeds: list[int], methods: list[str]) -> list[dict]:
    rows = []
    for method in methods:
        meta, options = METHODS[method]
        for case in cases:
            for seed in seeds:
                start = time.perf_counter()
                r = tune(case, meta, meta_options=options, seed=seed)
                rows.append({
                    "method": method, "case": case, "seed": seed, "score": r.best.score,
                    "L": r.best.cost, "nfe": r.total_nfe, "attempts": len(r.attempts),
                    "seconds": time.perf_counter() - start,
                })
                print(json.dumps(rows[-1]), flush=True)
    return rows


def _mean_std(values: list[float]) -> str:
    std = statistics.pstdev(values) if len(values) > 1 else 0.0
    return f"{statistics.fmean(values):.2f} +- {std:.2f}"


def _paper(paper: dict, method: str, case: str) -> tuple[str, str, str]:
    """(success, NFE, L) of the paper's column for this method, '-' where unpublished."""
    score_key, cost_key = PAPER_KEYS[method]
    s = paper["success_score"].get(score_key, {}).get(case)
    c = paper["baseline_cost"].get(cost_key, {}).get(case)
    return (
        f"{s[0]:.1f} +- {s[1]:.1f}" if s else "-",
        f"{s[2]}" if s else "-",
        f"{c[0]:.2f} +- {c[1]:.2f}" if c else "-",
    )


def table(rows: list[dict], cases: list[str], methods: list[str], paper: dict) -> str:
    """A markdown table: measured columns, then the paper's for the same method (its
    average only when the rows are the paper's eight cases)."""
    head = ("| case | method | success | NFE | L | attempts | paper success | paper NFE "
            "| paper L |")
    lines = [head, "|---" * (head.count("|") - 1) + "|"]
    for method in methods:
        for case in [*cases, "average"]:
            cell = [r for r in rows if r["method"] == method
                    and (case == "average" or r["case"] == case)]
            if not cell:
                continue
            scores = [r["score"] for r in cell]
            nfe = statistics.fmean(r["nfe"] for r in cell)
            cost = [r["L"] for r in cell]
            attempts = statistics.fmean(r["attempts"] for r in cell)
            paper_row = case != "average" or set(cases) == set(config.PAPER_CASES)
            ps, pn, pl = _paper(paper, method, case) if paper_row else ("-", "-", "-")
            lines.append(f"| {case} | {method} | {_mean_std(scores)} | {nfe:.0f} | "
                         f"{_mean_std(cost)} | {attempts:.1f} | {ps} | {pn} | {pl} |")
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", default=",".join(config.PAPER_CASES))
    ap.add_argument("--seeds", default="0-4", type=seeds_arg)
    ap.add_argument("--methods", default="rules,regular")
    ap.add_argument("--paper", default=str(PAPER_RESULTS), help="paper-results.json")
    args = ap.parse_args()
    cases, methods = args.cases.split(","), args.methods.split(",")
    unknown = sorted(set(methods) - set(METHODS))
    if unknown:
        ap.error(f"unknown method(s) {unknown}; choose from {sorted(METHODS)}")
    paper = json.loads(Path(args.paper).read_text())
    rows = run_grid(cases, args.seeds, methods)
    print()
    print(table(rows, cases, methods, paper))
    for method in methods:
        cell = [r for r in rows if r["method"] == method]
        ok = sum(r["score"] == 100 for r in cell)
        print(f"\n{method}: success 100 in {ok}/{len(cell)} runs, mean total NFE "
              f"{statistics.fmean(r['nfe'] for r in cell):.0f} "
              f"(paper GA-Agent average: {paper['success_score']['ga_agent']['average'][2]})")


if __name__ == "__main__":
    main()
