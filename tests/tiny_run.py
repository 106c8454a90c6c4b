"""Shared test helpers: small finished runs for the tests of figures, inspection and
export (a few NFE each), a result's JSON stripped of what differs between equal runs, and
a one-plant plugin for tests that need a plant of their own."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from metatune import plugins
from metatune.engine import Budget, TuneResult, tune
from metatune.plant import Plant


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


def one_case_plugin(plant: Plant, **case: Any) -> object:
    """A plugin registering `plant` and one case study named after it; `case` sets the
    task (input/output 0, trim 0, dt 0.01 and unit targets unless given)."""
    task = {"name": plant.name, "plant": plant.name, "input": 0, "output": 0,
            "trim": [0.0] * len(plant.inputs), "dt": 0.01,
            "targets": {"mse": 1, "settling": 1, "overshoot": 1, "effort": 1}, **case}

    class OneCase:
        @plugins.hookimpl
        def metatune_plants(self) -> list[Plant]:
            return [plant]

        @plugins.hookimpl
        def metatune_cases(self) -> list[dict[str, Any]]:
            return [task]

    return OneCase()
