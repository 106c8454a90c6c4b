"""metatune: tune feedback controllers by optimising the optimiser."""

from __future__ import annotations

from metatune.case import Case, GAConfig, Gains, Metrics, Targets
from metatune.plant import Plant, clip, where
from metatune.plugins import get_case, get_plant, register

__version__ = "0.1.0"

__all__ = [
    "Case",
    "GAConfig",
    "Gains",
    "Metrics",
    "Plant",
    "Targets",
    "__version__",
    "clip",
    "get_case",
    "get_plant",
    "register",
    "where",
]
