"""A run's records: its resolved configuration (run.json), the run in progress (what
observer hooks see) and its result (result.json)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Field

from metatune import config
from metatune.attempt import Attempt, Candidate, Cost
from metatune.case import Case, Gains
from metatune.engine.budget import Budget
from metatune.engine.router import StopReason


class _Record(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, ser_json_inf_nan="strings")


class RunConfig(_Record):
    """Everything needed to start (or resume) the same run again."""

    case: Case
    method: str = Field(description="the meta-optimiser's registered name")
    meta_options: dict[str, Any] = Field(default_factory=dict)
    seed: Annotated[int, Field(ge=0)]
    budget: Budget
    memory: Annotated[int, Field(ge=0)] = config.MEMORY_SIZE
    inner: str = "ga"
    backend: Literal["auto", "numba", "numpy"] = "auto"
    metatune_version: str


@dataclass(frozen=True)
class Run:
    """A run as observer hooks see it: its configuration, directory and attempts so far."""

    config: RunConfig
    dir: Path | None
    attempts: tuple[Attempt, ...]


class TuneResult(_Record):
    """The outcome of a run: every attempt and the best one."""

    case: Case
    method: str
    seed: int
    attempts: list[Attempt]
    best_attempt: int = Field(description="1-based index of the attempt with the best candidate")
    best: Candidate = Field(description="that attempt's best (Candidate.rank_key)")
    stop_reason: StopReason
    total_nfe: int
    total_seconds: float
    cost: Cost
    run_dir: Path | None = None

    @property
    def gains(self) -> Gains:
        """The tuned gains."""
        return self.best.gains
