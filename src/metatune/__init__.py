"""metatune: tune feedback controllers by optimising the optimiser.

Every public name is imported on first use (PEP 562), so that `import metatune` -- and
with it `metatune --help` -- costs almost nothing: numpy, pydantic, pluggy and the engine
load only when a name that needs them is touched.
"""

from __future__ import annotations

import importlib
import importlib.util

TYPE_CHECKING = False  # not typing's: importing typing alone costs ~10 ms
if TYPE_CHECKING:
    from metatune.case import Case, GAConfig, Gains, Metrics, Targets
    from metatune.engine import Budget, TuneResult, resume, tune
    from metatune.plant import Plant, PlantError, clip, where
    from metatune.plugins import get_case, get_plant, register

__version__ = "0.1.0"

#: Public name -> the module that defines it.
_LAZY: dict[str, str] = {
    **dict.fromkeys(("Case", "GAConfig", "Gains", "Metrics", "Targets"), "metatune.case"),
    **dict.fromkeys(("Plant", "PlantError", "clip", "where"), "metatune.plant"),
    **dict.fromkeys(("get_case", "get_plant", "register"), "metatune.plugins"),
    **dict.fromkeys(("Budget", "TuneResult", "resume", "tune"), "metatune.engine"),
}


def __getattr__(name: str) -> object:
    if name in _LAZY:
        value = getattr(importlib.import_module(_LAZY[name]), name)
        globals()[name] = value  # later lookups skip this function
        return value
    if importlib.util.find_spec(f"metatune.{name}") is not None:
        # a submodule, e.g. `metatune.plugins` right after `import metatune`
        return importlib.import_module(f"metatune.{name}")
    raise AttributeError(f"module 'metatune' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted({*globals(), *_LAZY})


__all__ = [  # the names of _LAZY
    "Budget",
    "Case",
    "GAConfig",
    "Gains",
    "Metrics",
    "Plant",
    "PlantError",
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
