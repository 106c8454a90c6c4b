"""The run's budget (attempts, seconds, dollars) and how much of it is used.

Seconds are the run's wall clock, counted as the sum of the finished attempts' seconds
(each attempt's clock runs from the end of the previous one, so nothing between attempts
goes uncounted). That sum is in the journal, so a resumed run restores it exactly and
its meta-optimiser sees the same budget status on replay as the original run did.
"""

from __future__ import annotations

from typing import Annotated

from pydantic import BaseModel, ConfigDict, Field

from metatune import config
from metatune.attempt import Attempt
from metatune.meta._base import BudgetStatus


class Budget(BaseModel):
    """Caps on one run; None means unlimited."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    max_attempts: Annotated[int, Field(ge=1)] | None = config.MAX_ATTEMPTS
    max_seconds: Annotated[float, Field(gt=0, allow_inf_nan=False)] | None = config.MAX_SECONDS
    max_cost_usd: Annotated[float, Field(ge=0, allow_inf_nan=False)] | None = config.MAX_COST_USD


class Spending:
    """What a run has used of its budget so far."""

    def __init__(self, budget: Budget) -> None:
        self.budget = budget
        self.attempts = 0
        self.seconds = 0.0
        self.usd = 0.0

    def record(self, attempt: Attempt) -> None:
        """Count a finished (or replayed) attempt."""
        self.attempts += 1
        self.seconds += attempt.seconds
        self.usd += attempt.proposal.cost.usd

    def status(self) -> BudgetStatus:
        """Used against caps: what the router and the meta-optimiser's context see."""
        b = self.budget
        return BudgetStatus(
            attempts_used=self.attempts, max_attempts=b.max_attempts,
            seconds_used=self.seconds, max_seconds=b.max_seconds,
            usd_used=self.usd, max_usd=b.max_cost_usd,
        )

    def deadline(self, attempt_start: float) -> float | None:
        """The `time.monotonic()` value at which the running attempt exhausts the time
        budget, given when its clock started; None when time is unlimited."""
        if self.budget.max_seconds is None:
            return None
        return attempt_start + self.budget.max_seconds - self.seconds
