"""metatune-optuna: Optuna's TPE as a metatune meta-optimiser, registered as `optuna`.

Optuna is imported when the meta-optimiser is built, not when metatune loads its
plugins, so `metatune cases` does not pay for it.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from metatune.plugins import hookimpl

__version__ = "0.1.0"


def _optuna_optimizer(*args: Any, **kwargs: Any) -> Any:
    """Builds metatune_optuna.tpe:OptunaOptimizer (imports optuna on first use)."""
    from metatune_optuna.tpe import OptunaOptimizer

    return OptunaOptimizer(*args, **kwargs)


@hookimpl
def metatune_meta_optimizers() -> dict[str, Callable[..., Any]]:
    return {"optuna": _optuna_optimizer}
