"""The plant contract: dynamics written once, run by the numpy and the numba backend.

A plant's dynamics are one function `f(t, x, u, p) -> tuple` of state derivatives:

- index the state as `x[0], x[1], ...` and the input as `u[0], ...`;
- read parameters as attributes of `p` (`p.mass`), a named tuple of floats;
- use only `np.` functions, plus `where` and `clip` below where a branch is needed
  (no Python `if` on state values: in the numpy backend `x[0]` is a whole population);
- return a tuple with one derivative per state.

The numpy backend calls `f` with `x` shaped `(n_states, N)`; the numba backend compiles it
and calls it with `x` shaped `(n_states,)`. The same source gives the same numbers.
"""

from __future__ import annotations

import inspect
from collections import namedtuple
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

Dynamics = Callable[[float, Any, Any, Any], tuple]


def where(condition: Any, a: Any, b: Any) -> Any:
    """`a` where `condition` holds, else `b`; the branch a plant may take on its state."""
    return np.where(condition, a, b)


def clip(value: Any, low: Any, high: Any) -> Any:
    """`value` limited to [low, high], elementwise."""
    return np.minimum(np.maximum(value, low), high)


class PlantError(ValueError):
    """A plant whose dynamics break the contract above."""


@dataclass(frozen=True)
class Plant:
    """Dynamics plus the names of states, inputs and default parameters."""

    name: str
    dynamics: Dynamics
    states: tuple[str, ...]
    inputs: tuple[str, ...]
    params: Mapping[str, float] = field(default_factory=dict)
    description: str = ""

    def __post_init__(self) -> None:
        problems = self.problems()
        if problems:
            raise ValueError(f"plant {self.name!r}: " + "; ".join(problems))
        object.__setattr__(self, "params", dict(self.params))

    def problems(self) -> list[str]:
        """What is wrong with this plant's declaration (empty when it is well formed)."""
        out: list[str] = []
        if not isinstance(self.name, str) or not self.name.isidentifier():
            out.append(f"name {self.name!r} must be a Python identifier (used as a CLI name)")
        if not callable(self.dynamics):
            out.append("dynamics must be callable as f(t, x, u, p)")
        else:
            try:
                n_args = len(inspect.signature(self.dynamics).parameters)
            except (TypeError, ValueError):
                n_args = 4
            if n_args != 4:
                out.append(f"dynamics must take (t, x, u, p), it takes {n_args} arguments")
        if not self.states or not all(isinstance(s, str) for s in self.states):
            out.append("states must be a non-empty tuple of names")
        if not self.inputs or not all(isinstance(s, str) for s in self.inputs):
            out.append("inputs must be a non-empty tuple of names")
        for key, value in dict(self.params).items():
            if not str(key).isidentifier():
                out.append(f"parameter name {key!r} is not an identifier")
            if not isinstance(value, (int, float)) or not np.isfinite(value):
                out.append(f"parameter {key} = {value!r} is not a finite number")
        return out

    def param_type(self) -> type:
        """The named-tuple type `p` has inside `f`, one per plant."""
        return _param_type(self.name, tuple(self.params))

    def parameters(self, overrides: Mapping[str, float] | None = None) -> tuple:
        """`p` for `f`: the defaults with `overrides` applied, as floats."""
        values = {**self.params, **(overrides or {})}
        return self.param_type()(*(float(values[k]) for k in self.params))


_PARAM_TYPES: dict[tuple[str, tuple[str, ...]], type] = {}


def _param_type(name: str, fields: tuple[str, ...]) -> type:
    key = (name, fields)
    if key not in _PARAM_TYPES:
        _PARAM_TYPES[key] = namedtuple(f"{name}_params", fields)  # type: ignore[misc]
    return _PARAM_TYPES[key]


def check_dynamics(plant: Plant, x0: Any, u0: Any, params: tuple) -> None:
    """Call `f` once the way the numpy backend does, on a population of two copies of
    (x0, u0), and raise `PlantError` naming the plant when it breaks the contract.

    Run before either backend, so that a plant's own bug is reported as such, not as a
    numba compile failure or an IndexError deep in the simulator.
    """
    n_states = len(plant.states)
    x = np.repeat(np.asarray(x0, dtype=np.float64)[:, None], 2, axis=1)
    u = np.repeat(np.asarray(u0, dtype=np.float64)[:, None], 2, axis=1)
    where_ = f"plant {plant.name!r}: dynamics(t, x, u, p)"
    try:
        with np.errstate(all="ignore"):
            dx = plant.dynamics(0.0, x, u, params)
    except ValueError as exc:
        if "truth value of an array" in str(exc):
            raise PlantError(
                f"{where_} branches on a state or input value with a Python `if` (or `and`, "
                f"`or`, `min`, `max`): in the numpy backend x[i] holds a whole population. "
                f"Write the branch with metatune.where(condition, a, b) or metatune.clip"
            ) from exc
        raise PlantError(f"{where_} raised ValueError: {exc}") from exc
    except Exception as exc:
        raise PlantError(f"{where_} raised {type(exc).__name__}: {exc}") from exc
    if not isinstance(dx, (tuple, list)):
        raise PlantError(f"{where_} must return a tuple of {n_states} derivatives, "
                         f"got {type(dx).__name__}")
    if len(dx) != n_states:
        raise PlantError(f"{where_} returned {len(dx)} derivatives, but the plant has "
                         f"{n_states} states ({', '.join(plant.states)})")
    for name, d in zip(plant.states, dx, strict=True):
        if np.shape(d) not in ((), (2,)):
            raise PlantError(f"{where_}: the derivative of {name} has shape {np.shape(d)}; "
                             f"expected a number or one value per candidate")
