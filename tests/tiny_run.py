"""Shared test helpers: small finished runs for the tests of figures, inspection and
export (a few NFE each), and a result's JSON stripped of what differs between equal runs."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from metatune.engine import Budget, TuneResult, tune


def make_run(out: Path, *, case: str = "auv", seed: int = 0, attempts: int = 2) -> TuneResult:
    """A finished `rules` run of at most `attempts` attempts, journaled in `out`."""
    return tune(case, "rules", seed=seed, budget=Budget(max_attempts=attempts), out=out)


def strip_durations(data: Any) -> Any:
    """A result's JSON with wall-clock fields and the run directory removed."""
    if isinstance(data, dict):
        return {k: strip_durations(v) for k, v in data.items()
                if k not in ("seconds", "total_seconds", "run_dir")}
    if isinstance(data, list):
        return [strip_durations(v) for v in data]
    return data
