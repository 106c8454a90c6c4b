"""The tuning engine: the loop of DESIGN.md and its policies (memory, budget, router).

    >>> from metatune.engine import tune, Budget
    >>> result = tune("auv", "rules", seed=0, budget=Budget(max_attempts=5))
    >>> result.gains, result.best.score
"""

from metatune.engine.budget import Budget, Spending
from metatune.engine.loop import Observer, ResumeError, attempt_seed, resume, tune
from metatune.engine.memory import Memory
from metatune.engine.router import STOP_REASONS, Router, StopReason
from metatune.engine.run import Run, RunConfig, TuneResult

__all__ = [
    "STOP_REASONS",
    "Budget",
    "Memory",
    "Observer",
    "ResumeError",
    "Router",
    "Run",
    "RunConfig",
    "Spending",
    "StopReason",
    "TuneResult",
    "attempt_seed",
    "resume",
    "tune",
]
