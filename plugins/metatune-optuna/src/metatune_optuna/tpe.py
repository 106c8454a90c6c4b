"""Optuna's TPE over theta, one trial per attempt through Optuna's ask/tell interface.

The trial's value is the attempt's baseline cost L (weight-free, so trials with different
weights compare; minimised). The sampler is seeded from the run seed's meta stream, and
Optuna's TPE is a deterministic function of its seed and the trials told so far, so the
engine's replay of a journal (ask, then tell the recorded attempt) rebuilds the study
exactly and a resumed run continues as the uninterrupted one would have.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import optuna

from metatune.attempt import Attempt, Proposal
from metatune.case import Case
from metatune.meta import Context, MetaOptimizer
from metatune.meta.random_search import SPACE, Param, config_from, describe

#: Random trials before TPE models the history (Optuna's default of 10 would leave a
#: 12-attempt budget almost entirely to random search).
N_STARTUP_TRIALS = 4


def _suggest(trial: optuna.Trial, p: Param) -> float:
    if p.integer:
        return float(trial.suggest_int(p.name, int(p.low), int(p.high), log=True))
    return trial.suggest_float(p.name, p.low, p.high, log=True)


class OptunaOptimizer(MetaOptimizer):
    """TPE (optuna.samplers.TPESampler) over metatune's random-search space."""

    name = "optuna"

    def __init__(
        self,
        case: Case,
        *,
        seed: int,
        run_dir: Path | None = None,
        n_startup_trials: int = N_STARTUP_TRIALS,
    ):
        if n_startup_trials < 0:
            raise ValueError(f"n_startup_trials must be >= 0 (got {n_startup_trials})")
        # Optuna logs every trial at INFO on stderr; metatune has its own progress display.
        optuna.logging.set_verbosity(optuna.logging.WARNING)
        sampler_seed = int(np.random.SeedSequence(seed, spawn_key=(0,)).generate_state(1)[0])
        sampler = optuna.samplers.TPESampler(seed=sampler_seed, n_startup_trials=n_startup_trials)
        self.case = case
        self.n_startup_trials = n_startup_trials
        self.study = optuna.create_study(direction="minimize", sampler=sampler)
        self.trial: optuna.Trial | None = None

    def ask(self, context: Context) -> Proposal:
        self.trial = self.study.ask()
        values: dict[str, Any] = {p.name: _suggest(self.trial, p) for p in SPACE}
        kind = "random" if self.trial.number < self.n_startup_trials else "TPE"
        return Proposal(
            config=config_from(self.case, values),
            reasoning=f"optuna trial {self.trial.number} ({kind}): {describe(values)}",
            source=self.name,
        )

    def tell(self, attempt: Attempt) -> None:
        if self.trial is None:
            raise RuntimeError("optuna: tell without a pending trial")
        self.study.tell(self.trial, attempt.result.best.cost)
        self.trial = None
