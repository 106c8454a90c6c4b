"""A run's records: its resolved configuration (run.json), the run in progress (what
observer hooks see) and its result (result.json), and how a run directory is read back
into them."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any, TypeVar

from pydantic import BaseModel, Field, ValidationError

from metatune import config, plugins
from metatune.attempt import Attempt, Candidate, Cost, _Record
from metatune.case import Case, Gains, format_validation_error
from metatune.engine.budget import Budget
from metatune.engine.router import StopReason
from metatune.sim import Backend
from metatune.store import RESULT_FILE, RUN_FILE, RunStore, RunStoreError


class RunConfig(_Record):
    """Everything needed to start (or resume) the same run again."""

    case: Case
    method: str = Field(description="the meta-optimiser's registered name")
    meta_options: dict[str, Any] = Field(default_factory=dict)
    seed: Annotated[int, Field(ge=0)]
    budget: Budget
    memory: Annotated[int, Field(ge=0)] = config.MEMORY_SIZE
    inner: str = "ga"
    backend: Backend = "auto"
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


# --------------------------------------------------------------------------- reading back

_Model = TypeVar("_Model", bound=BaseModel)


def load_config(store: RunStore) -> RunConfig:
    """The run's configuration (run.json), its case checked against its registered plant."""
    return _validate(RunConfig, store.config, store, RUN_FILE, "restore it, or start the run "
                     "again with 'metatune tune'")


def load_result(store: RunStore) -> TuneResult | None:
    """The run's result (result.json), or None while the run is unfinished."""
    raw = store.read_result()
    if raw is None:
        return None
    return _validate(TuneResult, raw, store, RESULT_FILE, f"delete it and 'metatune resume "
                     f"{store.path}' to rebuild it from the journal")


def _validate(
    model: type[_Model], data: Any, store: RunStore, name: str, fix: str
) -> _Model:
    """`data`, read from the run's file `name`, as `model`, its case checked against the
    plant that run.json names; a file that does not validate is an error naming it."""
    try:
        return model.model_validate(data, context=_plant_context(store.config))
    except ValidationError as exc:
        raise RunStoreError(
            f"{store.path / name} does not hold a valid run record "
            f"({format_validation_error(exc)}); {fix}"
        ) from exc


def _plant_context(stored: dict[str, Any]) -> dict[str, Any]:
    """Validation context that checks a stored case against its (registered) plant, so that
    a run is never read back against a plant whose states or inputs no longer fit it."""
    case = stored.get("case")
    name = case.get("plant") if isinstance(case, dict) else None
    if not isinstance(name, str):
        return {}  # validating the case will say what is missing
    try:
        return {"plant": plugins.get_plant(name)}
    except plugins.UnknownNameError as exc:
        raise plugins.UnknownNameError(
            f"the run's case uses plant {name!r}, which is not registered here ({exc}); "
            f"install the plugin that provides it"
        ) from None
