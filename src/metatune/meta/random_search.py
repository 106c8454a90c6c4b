"""Random search over theta: the sanity baseline every hyperparameter-optimisation study needs.

Each attempt draws a fresh GA config, independently of what came before:

- weights w_i = f_i / target_i^2 with f_i log-uniform in `RANDOM_WEIGHT_FACTOR`: scale-aware,
  like `rules`, so a draw does not ignore the MSE (target 0.001) because settling time is
  counted in seconds; plain uniform weights would make most draws single-metric fits;
- population and generations log-uniform integers (`RANDOM_POPULATION`, `RANDOM_GENERATIONS`),
  so small, cheap runs are as likely per decade as large ones;
- gain upper bounds log-uniform over `RANDOM_UPPER_BOUNDS` (four or five decades, wide enough
  for aircraft_pitch and cstr, which need Kp in the thousands), lower bounds 0.

`SPACE` and `config_from` are the search space in one place: the optuna plugin samples the
same space with TPE instead of independently.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from metatune import config as defaults
from metatune.attempt import Proposal
from metatune.case import GAIN_NAMES, METRIC_NAMES, Bounds, Case, GAConfig, GainBounds, Weights
from metatune.meta._base import Context, MetaOptimizer


@dataclass(frozen=True)
class Param:
    """One log-uniform dimension of theta."""

    name: str
    low: float
    high: float
    integer: bool = False

    def draw(self, rng: np.random.Generator) -> float:
        if self.integer:
            # log-uniform over [low, high + 1), floored: every integer in range reachable
            value = math.exp(rng.uniform(math.log(self.low), math.log(self.high + 1)))
            return float(min(int(value), int(self.high)))
        return float(math.exp(rng.uniform(math.log(self.low), math.log(self.high))))


SPACE: tuple[Param, ...] = (
    *(Param(f"w_{m}", *defaults.RANDOM_WEIGHT_FACTOR) for m in METRIC_NAMES),
    Param("population", *defaults.RANDOM_POPULATION, integer=True),
    Param("generations", *defaults.RANDOM_GENERATIONS, integer=True),
    *(Param(f"{g}_high", *defaults.RANDOM_UPPER_BOUNDS[g]) for g in GAIN_NAMES),
)


def config_from(case: Case, values: Mapping[str, float]) -> GAConfig:
    """The GA config of one point of `SPACE` (weight factors scaled by 1/target^2)."""
    targets = dict(zip(METRIC_NAMES, case.targets.as_tuple(), strict=True))
    return GAConfig(
        weights=Weights(**{m: values[f"w_{m}"] / targets[m] ** 2 for m in METRIC_NAMES}),
        population=int(values["population"]),
        generations=int(values["generations"]),
        bounds=GainBounds(**{g: Bounds(low=0.0, high=values[f"{g}_high"]) for g in GAIN_NAMES}),
    )


def describe(values: Mapping[str, float]) -> str:
    """A one-line summary of a point of `SPACE` for the proposal's reasoning."""
    factors = ", ".join(f"{m} x{values[f'w_{m}']:.3g}" for m in METRIC_NAMES)
    highs = ", ".join(f"{g}<={values[f'{g}_high']:.4g}" for g in GAIN_NAMES)
    return (f"weights/target^2: {factors}; pop {int(values['population'])}, "
            f"gen {int(values['generations'])}; {highs}")


class RandomSearch(MetaOptimizer):
    """Independent draws from `SPACE`, one per attempt, until the router stops the run."""

    name = "random"

    def __init__(self, case: Case, *, seed: int, run_dir: Path | None = None):
        self.case = case
        self.rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(0,)))

    def ask(self, context: Context) -> Proposal:
        values = {p.name: p.draw(self.rng) for p in SPACE}
        return Proposal(
            config=config_from(self.case, values),
            reasoning=f"random draw {context.attempt}: {describe(values)}",
            source=self.name,
        )
