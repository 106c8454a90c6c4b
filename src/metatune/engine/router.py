"""The router: whether the run stops before the next attempt, and why."""

from __future__ import annotations

from typing import Literal

from metatune.attempt import Candidate
from metatune.meta._base import BudgetStatus

StopReason = Literal["max_attempts", "time_budget", "cost_budget", "targets_met", "meta_done"]

#: What each stop reason means, for people.
STOP_REASONS: dict[StopReason, str] = {
    "max_attempts": "attempts exhausted",
    "time_budget": "time budget spent",
    "cost_budget": "cost budget spent",
    "targets_met": "all targets met",
    "meta_done": "the meta-optimiser had nothing more to propose",
}


class Router:
    """Stops the run when all targets are met, or on the first of: attempts exhausted,
    time budget spent, cost budget spent, the meta-optimiser has nothing more to propose.

    Met targets come first: a run whose last allowed attempt meets them ended because it
    succeeded, and says so. A zero cost budget allows free proposals only: the first paid
    one ends the run.
    """

    def stop_reason(
        self, status: BudgetStatus, best: Candidate | None, *, meta_done: bool = False
    ) -> StopReason | None:
        """Why the run stops before its next attempt, given the budget used, the best
        candidate so far and whether the meta-optimiser declined to propose; None: go on."""
        if best is not None and best.score >= 100.0:
            return "targets_met"
        if status.max_attempts is not None and status.attempts_used >= status.max_attempts:
            return "max_attempts"
        if status.max_seconds is not None and status.seconds_used >= status.max_seconds:
            return "time_budget"
        if status.max_usd is not None and status.usd_used > 0 and status.usd_used >= status.max_usd:
            return "cost_budget"
        if meta_done:
            return "meta_done"
        return None
