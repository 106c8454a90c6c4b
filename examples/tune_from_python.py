"""Tune a built-in case study from Python, inspect the result, and plot it.

    python examples/tune_from_python.py                 # the AUV, default budget
    python examples/tune_from_python.py --case dc_motor --attempts 4 --out runs/dc

Everything the `metatune` command does is a library call: `metatune.tune` runs the loop
and returns a `TuneResult`; with `out=` the run is journaled to a directory that
`metatune show`, `metatune plot` and `metatune export` (or the functions below) read.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import metatune
from metatune.export import to_python
from metatune.report import plot_run, response_figure, save


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--case", default="auv", help="a registered case study")
    parser.add_argument("--attempts", type=int, default=12, help="attempt budget")
    parser.add_argument("--out", type=Path, default=None, help="run directory")
    args = parser.parse_args()
    out = args.out or Path("runs") / f"{args.case}-from-python-{time.strftime('%Y%m%d-%H%M%S')}"

    # 1. Tune: the offline rules agent, a fixed seed (same seed, same result), a budget.
    case = metatune.get_case(args.case)
    result = metatune.tune(case, "rules", seed=0,
                           budget=metatune.Budget(max_attempts=args.attempts), out=out)

    # 2. Inspect: every attempt's GA configuration, cost and the reasoning behind it.
    for attempt in result.attempts:
        theta = attempt.proposal.config
        print(f"attempt {attempt.index}: pop {theta.population} x gen {theta.generations}, "
              f"{attempt.result.nfe} NFE, L = {attempt.best.cost:.3f}, "
              f"score {attempt.best.score:.0f}")
        print(f"    {attempt.proposal.reasoning}")
    best = result.best
    print(f"stopped: {result.stop_reason}; best attempt {result.best_attempt}; "
          f"score {best.score:.0f}/100; {result.total_nfe} NFE in all")
    print(f"tuned gains: {result.gains}")
    for name, ok in best.metrics.passes(case.targets).items():
        print(f"    {name:9s} {getattr(best.metrics, name):.4g} "
              f"(target {getattr(case.targets, name):g}) {'pass' if ok else 'FAIL'}")

    # 3. Plot: the run's figures, and the tuned gains on a changed task (twice the step).
    for path in plot_run(out):
        print(f"wrote {path}")
    bigger = case.with_changes(name=f"{case.name}_double_step", reference=2 * case.reference)
    print(f"wrote {save(response_figure(bigger, result.gains), out / 'double_step.png')}")

    # 4. Export: the controller as a standalone Python PID, for use outside metatune.
    (out / "pid.py").write_text(to_python(result), encoding="utf-8")
    print(f"wrote {out / 'pid.py'}")


if __name__ == "__main__":
    main()
