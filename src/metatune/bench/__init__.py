"""The benchmark matrix (cases x methods x seeds) on a local pool or a Dask cluster.

    >>> from metatune.bench import run_bench
    >>> report = run_bench(["auv"], "regular,rules", seeds=[0, 1], out="bench-auv")
    >>> report.summary.cells["auv", "rules"].success_mean

`metatune bench` is the command-line face of `run_bench`; results go to
`bench.sqlite` in the bench directory, one row per (case, method, seed). Names are
imported on first use, so that building the `metatune` parser does not load the engine.
"""

from __future__ import annotations

from importlib import import_module
from typing import Any

_EXPORTS: dict[str, str] = {
    "CellOutcome": "cells",
    "CellSpec": "cells",
    "run_cell": "cells",
    "DaskExecutor": "executors",
    "Executor": "executors",
    "LocalExecutor": "executors",
    "write_figures": "figures",
    "MethodSpec": "methods",
    "expand_sweeps": "methods",
    "parse_method": "methods",
    "parse_methods": "methods",
    "parse_seeds": "methods",
    "parse_sweep": "methods",
    "BenchBudget": "runner",
    "BenchReport": "runner",
    "plan": "runner",
    "run_bench": "runner",
    "Summary": "summary",
    "paper_results": "summary",
    "tables": "render",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str) -> Any:
    if name not in _EXPORTS:
        raise AttributeError(f"module 'metatune.bench' has no attribute {name!r}")
    value = getattr(import_module(f"metatune.bench.{_EXPORTS[name]}"), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return __all__
