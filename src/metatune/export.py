"""Export a tuned controller: as JSON for machines, as a standalone Python PID for use elsewhere.

The snippet is the simulator's controller (case-studies.md section A) written out with
plain floats: integral updated before u is formed, a backward-difference derivative with
e_prev = e_0 on the first call (so the first derivative is 0), the trim added before the
clip, and the clip on the whole input. The same operations in the same order give the same
control sequence as `metatune.sim.simulate`, to the last bit; a test holds them to it.
"""

from __future__ import annotations

import datetime as _dt
from collections.abc import Sequence
from pathlib import Path
from typing import Literal, Protocol, get_args

from pydantic import BaseModel, ConfigDict, Field

from metatune import __version__
from metatune.attempt import Candidate
from metatune.case import Case, Gains, Metrics

ExportFormat = Literal["json", "python"]
FORMATS: tuple[str, ...] = get_args(ExportFormat)
#: Version tag of the JSON layout, bumped when its shape changes.
SCHEMA = "metatune.controller/1"


class Provenance(BaseModel):
    """Where the gains came from, so an exported controller can be traced back to its run."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    metatune_version: str
    method: str
    seed: int
    run_dir: str | None
    best_attempt: int
    attempts: int
    total_nfe: int
    stop_reason: str = Field(description="why the run ended ('unfinished' while it runs)")
    exported_at: str = Field(description="UTC time of the export, ISO 8601")


class ExportedController(BaseModel):
    """The JSON export: gains, the task they were tuned for, what they achieve, and provenance."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    schema_: str = Field(SCHEMA, alias="schema")
    controller: Literal["pid"] = "pid"
    discretisation: str = Field(
        "forward Euler, zero-order hold at dt; e = r - y; I += e*dt before u; "
        "D = (e - e_prev)/dt with e_prev = e_0 at the first step; "
        "u = clip(Kp*e + Ki*I + Kd*D + trim, u_min, u_max)"
    )
    gains: Gains
    metrics: Metrics
    score: float
    baseline_cost: float
    case: Case
    provenance: Provenance


class TunedRun(Protocol):
    """What an export reads from a run: a `TuneResult`, or a run directory read back by
    `metatune.inspection.load_run` (which may be unfinished)."""

    @property
    def case(self) -> Case: ...
    @property
    def method(self) -> str: ...
    @property
    def seed(self) -> int: ...
    @property
    def attempts(self) -> Sequence[object]: ...
    @property
    def best_attempt(self) -> int: ...
    @property
    def best(self) -> Candidate: ...
    @property
    def total_nfe(self) -> int: ...
    @property
    def stop_reason(self) -> str: ...
    @property
    def run_dir(self) -> Path | None: ...


def controller_record(result: TunedRun) -> ExportedController:
    """The export record of a run: its best candidate and its provenance."""
    best = result.best
    return ExportedController(
        gains=best.gains,
        metrics=best.metrics,
        score=best.score,
        baseline_cost=best.cost,
        case=result.case,
        provenance=Provenance(
            metatune_version=__version__,
            method=result.method,
            seed=result.seed,
            run_dir=None if result.run_dir is None else str(result.run_dir),
            best_attempt=result.best_attempt,
            attempts=len(result.attempts),
            total_nfe=result.total_nfe,
            stop_reason=result.stop_reason,
            exported_at=_dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
        ),
    )


def to_json(result: TunedRun) -> str:
    """The tuned controller of `result` as indented JSON."""
    return controller_record(result).model_dump_json(indent=2, by_alias=True) + "\n"


def to_python(result: TunedRun) -> str:
    """The tuned controller of `result` as a standalone Python module."""
    run = f", run {result.run_dir}" if result.run_dir else ""
    origin = f"tuned by metatune {__version__} ({result.method}, seed {result.seed}{run})"
    return pid_snippet(result.case, result.best.gains, origin=origin)


def pid_snippet(case: Case, gains: Gains, *, origin: str = "") -> str:
    """A standalone discrete PID (no imports) with the simulator's discretisation.

    Floats are written with `repr`, which reads back to the identical double.
    """
    kp, ki, kd = gains.as_tuple()
    trim = case.trim[case.input]
    lo, hi = case.limits
    about = f"for case study {case.name!r} (plant {case.plant!r})"
    if origin:
        about += f", {origin}"
    return f'''"""Discrete PID controller {about}.

Call `step(y)` once per sample period DT with the measured output y; it returns the input
to hold until the next call. This is exactly metatune's simulated controller: the integral
is updated before u is formed, the derivative is a backward difference that is 0 on the
first call, TRIM is added before the clip, and the clip limits the whole input.
No derivative filter and no anti-windup (as in the simulation the gains were tuned on).
"""

KP = {kp!r}
KI = {ki!r}
KD = {kd!r}
DT = {float(case.dt)!r}
TRIM = {float(trim)!r}
U_MIN = {float(lo)!r}
U_MAX = {float(hi)!r}
REFERENCE = {float(case.reference)!r}


class PID:
    """The tuned controller; `reference` defaults to the case study's."""

    def __init__(self, reference=REFERENCE):
        self.reference = reference
        self.reset()

    def reset(self):
        self.integral = 0.0
        self.e_prev = None

    def step(self, y):
        e = self.reference - y
        if self.e_prev is None:
            self.e_prev = e
        self.integral = self.integral + e * DT
        d = (e - self.e_prev) / DT
        self.e_prev = e
        u = KP * e + KI * self.integral + KD * d + TRIM
        return min(max(u, U_MIN), U_MAX)
'''


def export(result: TunedRun, fmt: ExportFormat = "json") -> str:
    """The tuned controller of `result` in `fmt` ("json" or "python")."""
    if fmt == "json":
        return to_json(result)
    if fmt == "python":
        return to_python(result)
    raise ValueError(f"unknown export format {fmt!r}; choose one of: {', '.join(FORMATS)}")
