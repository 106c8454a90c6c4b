"""metatune's own optimisers and executors, registered through its entry point.

Factories import their module on first use, so `metatune cases` does not pay for
scipy, litellm or dask.
"""

from __future__ import annotations

from collections.abc import Callable
from importlib import import_module
from typing import Any

from metatune.plugins import hookimpl


def _lazy(target: str) -> Callable[..., Any]:
    """A factory that imports `module:attr` when called and forwards its arguments."""
    module, attr = target.split(":")

    def factory(*args: Any, **kwargs: Any) -> Any:
        return getattr(import_module(module), attr)(*args, **kwargs)

    factory.__qualname__ = factory.__name__ = attr
    factory.__doc__ = f"Builds {target}."
    factory.target = target  # type: ignore[attr-defined]
    return factory


@hookimpl
def metatune_inner_optimizers() -> dict[str, Callable[..., Any]]:
    return {
        "ga": _lazy("metatune.inner.ga:GeneticAlgorithm"),
        "de": _lazy("metatune.inner.de:DifferentialEvolution"),
    }


@hookimpl
def metatune_meta_optimizers() -> dict[str, Callable[..., Any]]:
    return {
        "fixed": _lazy("metatune.meta.fixed:FixedOptimizer"),
        "rules": _lazy("metatune.meta.rules:RulesOptimizer"),
        "random": _lazy("metatune.meta.random_search:RandomSearch"),
        "cascade": _lazy("metatune.meta.cascade:CascadeOptimizer"),
        "llm": _lazy("metatune.meta.llm.agent:LLMAgent"),
    }


@hookimpl
def metatune_executors() -> dict[str, Callable[..., Any]]:
    return {
        "local": _lazy("metatune.bench:LocalExecutor"),
        "dask": _lazy("metatune.bench:DaskExecutor"),
    }
