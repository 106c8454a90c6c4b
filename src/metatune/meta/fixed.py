"""`fixed`: one GA config, proposed for a set number of attempts; the paper's baselines.

With the preset `regular` (the default) it is the paper's Regular GA: the manual
initialisation run for 500 generations, once. The preset `manual` is the manual
initialisation itself (10 generations). Repeating a config over several attempts gives
independent restarts, each with its own derived seed.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Field, model_validator

from metatune import config as defaults
from metatune.attempt import Proposal
from metatune.case import GAIN_LABELS, GAIN_NAMES, Case, GAConfig
from metatune.meta._base import Context, MetaOptimizer

Preset = Literal["regular", "manual"]

PRESETS: dict[Preset, tuple[GAConfig, str]] = {
    "regular": (
        GAConfig.manual_init(generations=defaults.REGULAR_GENERATIONS),
        "the paper's Regular GA",
    ),
    "manual": (GAConfig.manual_init(), "the paper's manual initialisation"),
}


class FixedOptions(BaseModel):
    """What `fixed` accepts: a preset or a full GA config, and how many attempts."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    preset: Preset | None = None
    config: GAConfig | None = None
    attempts: Annotated[int, Field(ge=1)] = 1

    @model_validator(mode="after")
    def _one_source(self) -> FixedOptions:
        if self.preset is not None and self.config is not None:
            raise ValueError("give a preset or a config, not both")
        return self


class FixedOptimizer(MetaOptimizer):
    """Proposes the same GA config for `attempts` attempts, then nothing."""

    name = "fixed"

    def __init__(
        self,
        case: Case,
        *,
        seed: int,
        run_dir: Path | None,
        preset: str | None = None,
        config: GAConfig | dict[str, Any] | None = None,
        attempts: int = 1,
    ) -> None:
        options = FixedOptions(preset=preset, config=config, attempts=attempts)  # type: ignore[arg-type]
        if options.config is not None:
            self.config, source = options.config, "a given GA config"
        else:
            self.config, source = PRESETS[options.preset or "regular"]
        self.attempts = options.attempts
        c = self.config
        bounds = ", ".join(
            f"{GAIN_LABELS[g]} [{b.low:g}, {b.high:g}]"
            for g, b in zip(GAIN_NAMES, (c.bounds.kp, c.bounds.ki, c.bounds.kd), strict=True)
        )
        weights = "/".join(f"{w:g}" for w in c.weights.as_tuple())
        self._description = (
            f"fixed: {source}, pop {c.population} x gen {c.generations}, "
            f"weights {weights}, {bounds}"
        )

    def ask(self, context: Context) -> Proposal | None:
        if context.attempt > self.attempts:
            return None
        of = f" (attempt {context.attempt} of {self.attempts})" if self.attempts > 1 else ""
        return Proposal(config=self.config, reasoning=self._description + of, source=self.name)
