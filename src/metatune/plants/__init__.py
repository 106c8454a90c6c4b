"""The built-in plants and case studies of the GA-Agent paper, one module per plant.

Each module defines `PLANT` and `CASES`; this package is itself a metatune plugin,
registered through metatune's own entry point like any third-party plant package.
"""

from __future__ import annotations

from importlib import import_module
from types import ModuleType

from metatune.case import Case
from metatune.plant import Plant
from metatune.plugins import hookimpl

MODULES: tuple[str, ...] = (
    "auv",
    "aircraft",
    "ball_beam",
    "cstr",
    "dc_motor",
    "inverted_pendulum",
    "helicopter",
    "two_link",
)


def _modules() -> list[ModuleType]:
    return [import_module(f"{__name__}.{m}") for m in MODULES]


@hookimpl
def metatune_plants() -> list[Plant]:
    return [m.PLANT for m in _modules()]


@hookimpl
def metatune_cases() -> list[Case]:
    return [case for m in _modules() for case in m.CASES]
