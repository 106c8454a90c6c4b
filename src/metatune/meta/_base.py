"""The meta-optimiser interface: ask for a GA config, tell it how the attempt went.

Call order, per run (the engine is the only caller):

1. the engine builds the meta-optimiser once from its factory `f(case, **options)`;
2. for attempt k = 1, 2, ...: `ask(context)` returns a `Proposal`, or None when the
   meta-optimiser has nothing more to propose (the router then ends the run);
3. the engine runs the inner optimiser on `proposal.config` and records the attempt;
4. `tell(attempt)` hands the finished attempt back, before the next `ask`.

On resume the engine repeats 2 and 4 for each journaled attempt, answering `ask` with
the recorded attempt instead of running the inner optimiser, so a meta-optimiser that
is a deterministic function of its seed and of what it was told resumes exactly.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass

from metatune.attempt import Attempt, Proposal, best_attempt
from metatune.case import Case


@dataclass(frozen=True)
class BudgetStatus:
    """How much of each budget is used; `None` maxima are unlimited."""

    attempts_used: int
    max_attempts: int | None
    seconds_used: float
    max_seconds: float | None
    usd_used: float
    max_usd: float | None

    def remaining_fraction(self) -> float:
        """The scarcest remaining share of attempts, seconds and dollars (0..1)."""
        shares = [1.0]
        for used, cap in (
            (self.attempts_used, self.max_attempts),
            (self.seconds_used, self.max_seconds),
            (self.usd_used, self.max_usd),
        ):
            if cap:
                shares.append(max(0.0, 1.0 - used / cap))
        return min(shares)


@dataclass(frozen=True)
class Context:
    """What a meta-optimiser sees before attempt `attempt` (1-based).

    `memory` is the engine's Memory(B), the last B attempts (what an LLM prompt spells
    out); `history` is every attempt of the run; `seed` is the run seed.
    """

    case: Case
    attempt: int
    memory: tuple[Attempt, ...]
    history: tuple[Attempt, ...]
    budget: BudgetStatus
    seed: int

    @property
    def best(self) -> Attempt | None:
        """The best attempt so far (Candidate.rank_key of its best), if any."""
        return best_attempt(self.history) if self.history else None


class MetaOptimizer(ABC):
    """Chooses the inner optimiser's GA config between attempts."""

    name: str = ""

    @abstractmethod
    def ask(self, context: Context) -> Proposal | None:
        """The next proposal, or None when there is nothing more to propose."""

    def tell(self, attempt: Attempt) -> None:  # noqa: B027 (optional hook)
        """Learn from a finished attempt (default: nothing to learn)."""
