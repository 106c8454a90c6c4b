"""One bench cell, (case, method, seed): one run through the engine, in its own directory.

`run_cell` is what executors ship to a worker (a process of the local pool or a Dask
worker): it takes and returns plain pydantic records, so it pickles anywhere, and it is
a deterministic function of its spec, so the bench gives the same table whatever runs it.
A cell whose run directory already holds a run (a bench killed mid-run) is resumed from
its journal rather than started again.
"""

from __future__ import annotations

import traceback
from pathlib import Path
from typing import Any

from pydantic import BaseModel, ConfigDict

from metatune.engine import Budget, TuneResult, resume, tune
from metatune.store import RUN_FILE, RunStore


class CellSpec(BaseModel):
    """Everything a worker needs to run one cell."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    case: str
    label: str
    meta: str
    options: dict[str, Any]
    inner: str
    seed: int
    budget: Budget
    run_dir: str

    def identity(self) -> str:
        """What must match for a finished cell to count as this one (all but where)."""
        return self.model_dump_json(exclude={"run_dir"})


class CellOutcome(BaseModel):
    """A finished cell's summary row, or the error that stopped it."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    case: str
    label: str
    seed: int
    success: float | None = None
    cost: float | None = None
    nfe: int | None = None
    attempts: int | None = None
    seconds: float | None = None
    usd: float | None = None
    gains: tuple[float, float, float] | None = None
    stop_reason: str | None = None
    run_dir: str
    resumed: bool = False
    error: str | None = None


def run_cell(spec: CellSpec) -> CellOutcome:
    """Run (or resume) one cell; an error is returned, not raised, so the bench goes on."""
    run_dir = Path(spec.run_dir)
    resumed = (run_dir / RUN_FILE).is_file()
    try:
        if resumed:
            _check_same_run(spec, run_dir)
            result = resume(run_dir)
        else:
            result = tune(spec.case, spec.meta, meta_options=spec.options, seed=spec.seed,
                          budget=spec.budget, inner=spec.inner, out=run_dir)
    except Exception as exc:
        detail = "".join(traceback.format_exception_only(type(exc), exc)).strip()
        return CellOutcome(case=spec.case, label=spec.label, seed=spec.seed,
                           run_dir=str(run_dir), resumed=resumed, error=detail)
    return _outcome(spec, result, resumed=resumed)


def _outcome(spec: CellSpec, result: TuneResult, *, resumed: bool = False) -> CellOutcome:
    return CellOutcome(
        case=spec.case, label=spec.label, seed=spec.seed,
        success=result.best.score, cost=result.best.cost, nfe=result.total_nfe,
        attempts=len(result.attempts), seconds=result.total_seconds, usd=result.cost.usd,
        gains=result.best.gains.as_tuple(), stop_reason=result.stop_reason,
        run_dir=str(result.run_dir or spec.run_dir), resumed=resumed,
    )


def _check_same_run(spec: CellSpec, run_dir: Path) -> None:
    """A run directory left by an earlier bench must hold this cell's run, not another's."""
    stored = RunStore.open(run_dir).config
    want = {"method": spec.meta, "meta_options": spec.options, "seed": spec.seed,
            "budget": spec.budget.model_dump(), "inner": spec.inner}
    have = {k: stored.get(k) for k in want}
    if stored.get("case", {}).get("name") != spec.case or have != want:
        raise ValueError(
            f"{run_dir} holds a run of a different configuration than cell "
            f"({spec.case}, {spec.label}, seed {spec.seed}) asks for; remove that directory "
            f"or bench into another --out"
        )
