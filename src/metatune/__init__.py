"""metatune: tune feedback controllers by optimising the optimiser."""

from __future__ import annotations

from typing import TYPE_CHECKING

from metatune.case import Case, GAConfig, Gains, Metrics, Targets
from metatune.plant import Plant, clip, where
from metatune.plugins import get_case, get_plant, register

if TYPE_CHECKING:
    from metatune.engine import Budget, TuneResult, resume, tune

__version__ = "0.1.0"

#: Imported on first use, so that `import metatune` stays light.
_ENGINE_NAMES = ("Budget", "TuneResult", "resume", "tune")


def __getattr__(name: str) -> object:
    if name in _ENGINE_NAMES:
        from metatune import engine

        return getattr(engine, name)
    raise AttributeError(f"module 'metatune' has no attribute {name!r}")


__all__ = [
    "Budget",
    "Case",
    "GAConfig",
    "Gains",
    "Metrics",
    "Plant",
    "Targets",
    "TuneResult",
    "__version__",
    "clip",
    "get_case",
    "get_plant",
    "register",
    "resume",
    "tune",
    "where",
]
