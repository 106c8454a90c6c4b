"""The records of a tuning run: candidates, inner-run results, proposals and attempts.

These are pydantic models because they cross boundaries: every finished attempt is one
line of the run journal (`attempts.jsonl`), and the LLM agent renders them into prompts.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Annotated, Literal

from pydantic import BaseModel, ConfigDict, Field

from metatune.case import GAConfig, Gains, Metrics


class _Record(BaseModel):
    # NaN (the statistics of an all-diverged population) is written as "NaN", so that a
    # journal line reads back; JSON's null would not validate as a float.
    model_config = ConfigDict(extra="forbid", frozen=True, ser_json_inf_nan="strings")


class Candidate(_Record):
    """One evaluated gain vector with its three scores."""

    gains: Gains
    metrics: Metrics
    fitness: float = Field(description="J under the attempt's weights")
    cost: float = Field(description="baseline cost L (weight-free)")
    score: float = Field(description="success score, 0..100")

    def rank_key(self) -> tuple[float, float]:
        """Sort key of 'better': higher success score first, then lower L.

        L alone can prefer a candidate that misses one target by a little while beating
        the others by a lot; a user who asked for four targets wants them met first.
        """
        return (-self.score, self.cost)


class Stats(_Record):
    """Population statistics of one quantity."""

    mean: float
    std: float
    min: float
    max: float


class GainStats(Stats):
    """Final-population statistics of one gain, and where the best sits in its bounds."""

    low: float = Field(description="search bound used")
    high: float = Field(description="search bound used")
    best: float = Field(description="the J-best's value of this gain")
    at_lower: bool = Field(description="best within 5% of the range from the lower bound")
    at_upper: bool = Field(description="best within 5% of the range from the upper bound")


class Generation(_Record):
    """One generation of the inner run: the per-generation curve."""

    generation: int
    nfe: int = Field(description="cumulative simulations of this inner run")
    best_fitness: float
    best_cost: float
    mean_cost: float = Field(description="mean L over non-diverged candidates evaluated")


#: Why an inner run stopped (a run's own stop reasons are engine.StopReason).
StopReason = Literal["generations", "targets_met", "deadline"]


class InnerResult(_Record):
    """What one inner optimiser run returns."""

    best_fitness: Candidate = Field(description="the lowest-J candidate (what the GA optimised)")
    best: Candidate = Field(description="the best seen by score then L (Candidate.rank_key)")
    nfe: int = Field(description="closed-loop simulations actually run")
    seconds: float
    generations: int = Field(description="generations completed")
    gain_stats: dict[str, GainStats]
    metric_stats: dict[str, Stats] = Field(description="final population, non-diverged only")
    diverged_fraction: float = Field(description="share of the final population that diverged")
    curve: list[Generation]
    stop_reason: StopReason
    top_ranges: dict[str, tuple[float, float]] | None = Field(
        None, description="per gain, (min, max) over the final population's lowest-J 10% "
        "(non-diverged; at least 2); None when nothing converged"
    )


class Cost(_Record):
    """What a meta-optimiser's proposal cost (LLM tokens and dollars, and its wall time)."""

    calls: int = 0
    input_tokens: int = 0
    output_tokens: int = 0
    usd: float = 0.0
    unpriced: bool = Field(False, description="a call whose price litellm did not know")
    seconds: float = Field(0.0, description="wall time spent proposing (not in the GA)")

    def __add__(self, other: Cost) -> Cost:
        return Cost(
            calls=self.calls + other.calls,
            input_tokens=self.input_tokens + other.input_tokens,
            output_tokens=self.output_tokens + other.output_tokens,
            usd=self.usd + other.usd,
            unpriced=self.unpriced or other.unpriced,
            seconds=self.seconds + other.seconds,
        )


class Proposal(_Record):
    """A meta-optimiser's answer to `ask`: the next GA config and why."""

    config: GAConfig
    reasoning: str = ""
    cost: Cost = Cost()
    source: str = Field("", description="who proposed it: 'rules', 'llm', 'rules (fallback)'")
    note: str = Field("", description="anything the user should know, e.g. why a fallback engaged")
    seed: Annotated[int, Field(ge=0)] | None = Field(
        None, description="inner-run seed to use instead of the run's derived one (cascade)"
    )


class Attempt(_Record):
    """One theta, one complete inner run, its result and its cost."""

    index: int = Field(description="1-based attempt number within the run")
    seed: int = Field(description="the inner run's seed")
    proposal: Proposal
    result: InnerResult
    seconds: float = Field(description="wall time of the whole attempt (proposal + inner run)")

    @property
    def best(self) -> Candidate:
        """The inner run's best candidate by score, then L (what attempts are ranked by)."""
        return self.result.best


def best_attempt(attempts: Sequence[Attempt]) -> Attempt:
    """The attempt whose best ranks highest (Candidate.rank_key), the earliest on a tie:
    a run's result, and its best so far while it runs."""
    if not attempts:
        raise ValueError("no attempts to choose the best from")
    return min(attempts, key=lambda a: a.best.rank_key())
