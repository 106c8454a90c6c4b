"""Export a tuned controller: as JSON for machines, as a standalone Python PID for use elsewhere.

The snippet is the simulator's controller (case-studies.md section A) written out with
plain floats: integral updated before u is formed, a backward-difference derivative with
e_prev = e_0 on the first call (so the first derivative is 0), the trim added before the
clip, and the clip on the whole input. The same operations in the same order give the same
control sequence as `metatune.sim.simulate`, to the last bit; a test holds them to it.
"""

from __future__ import annotations

import datetime as _dt
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field

from metatune.case import Case, Gains, Metrics

ExportFormat = Literal["json", "python"]
FORMATS: tuple[str, ...] = ("json", "python")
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


def controller_record(result: Any) -> ExportedController:
    """The export record of a `TuneResult` (its best candidate and its run's provenance)."""
    from metatune import __version__

    best = result.best
    run_dir = getattr(result, "run_dir", None)
    return ExportedController(
        gains=best.gains,
        metrics=best.metrics,
        score=best.score,
        baseline_cost=best.cost,
        case=result.case,
        provenance=Provenance(
            metatune_version=__version__,
            method=str(result.method),
            seed=int(result.seed),
            run_dir=None if run_dir is None else str(run_dir),
            best_attempt=int(result.best_attempt),
            attempts=len(result.attempts),
            total_nfe=int(result.total_nfe),
            stop_reason=str(result.stop_reason),
            exported_at=_dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
        ),
    )


def to_json(result: Any) -> str:
    """The tuned controller of `result` as indented JSON."""
    return controller_record(result).model_dump_json(indent=2, by_alias=True) + "\n"


def to_python(result: Any) -> str:
    """The tuned controller of `result` as a standalone Python module."""
    from metatune import __version__

    run_dir = getattr(result, "run_dir", None)
    origin = (
        f"tuned by metatune {__version__} ({result.method}, seed {result.seed}"
        + (f", run {run_dir}" if run_dir else "")
        + ")"
    )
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


def export(result: Any, fmt: ExportFormat = "json") -> str:
    """The tuned controller of `result` in `fmt` ("json" or "python")."""
    if fmt == "json":
        return to_json(result)
    if fmt == "python":
        return to_python(result)
    raise ValueError(f"unknown export format {fmt!r}; choose one of: {', '.join(FORMATS)}")
