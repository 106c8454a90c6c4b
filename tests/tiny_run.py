"""Small finished runs for the tests of figures, inspection and export (a few NFE each)."""

from __future__ import annotations

from pathlib import Path

from metatune.engine import Budget, TuneResult, tune


def make_run(out: Path, *, case: str = "auv", seed: int = 0, attempts: int = 2) -> TuneResult:
    """A finished `rules` run of at most `attempts` attempts, journaled in `out`."""
    return tune(case, "rules", seed=seed, budget=Budget(max_attempts=attempts), out=out)
