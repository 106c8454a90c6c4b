"""Closed-loop evaluation: (case, gains[N, 3]) -> metrics[N].

`evaluate` is what the inner optimisers call, one batch per generation; `simulate` gives
the full response of one gain vector for plots and users. Backends: "numba" (compiled,
the default where the plant compiles), "numpy" (reference semantics, always available)
and "auto" (numba, else numpy with one log line).
"""

from __future__ import annotations

import logging
from dataclasses import dataclass
from typing import Literal

import numpy as np

from metatune.case import Case, Metrics
from metatune.plant import Plant, check_dynamics
from metatune.sim import _numpy
from metatune.sim._setup import Setup, as_population
from metatune.sim.metrics import COLUMNS, PopulationMetrics, signal_metrics

__all__ = [
    "COLUMNS",
    "Backend",
    "PopulationMetrics",
    "Trajectory",
    "backend_for",
    "evaluate",
    "signal_metrics",
    "simulate",
]

Backend = Literal["auto", "numba", "numpy"]
log = logging.getLogger("metatune.sim")
_WARNED: set[str] = set()


_CHECKED: set[tuple[str, int]] = set()


def _setup(case: Case, plant: Plant | None) -> Setup:
    """The numbers both backends run on; the plant's dynamics are checked against the
    contract on first use in this process (metatune.plant.check_dynamics)."""
    if plant is None:
        from metatune.plugins import get_plant

        plant = get_plant(case.plant)
    setup = Setup.of(case, plant)
    key = (plant.name, id(plant.dynamics))
    if key not in _CHECKED:
        check_dynamics(plant, setup.x0, setup.trim, setup.params)
        _CHECKED.add(key)
    return setup


def evaluate(
    case: Case, gains: object, *, backend: Backend = "auto", plant: Plant | None = None
) -> PopulationMetrics:
    """Metrics of every candidate in `gains` ((N, 3) or a single (3,) vector)."""
    setup = _setup(case, plant)
    pop = as_population(gains)
    if backend != "numpy":
        from metatune.sim import _numba

        values = _numba.run(setup, pop)
        if values is not None:
            return PopulationMetrics(values)
        reason = _numba.FALLBACK_REASONS.get(setup.plant.name, "unknown reason")
        if backend == "numba":
            raise RuntimeError(f"numba cannot compile plant {setup.plant.name!r}: {reason}")
        if setup.plant.name not in _WARNED:
            _WARNED.add(setup.plant.name)
            log.warning(
                "plant %r does not compile with numba (%s); using the numpy backend",
                setup.plant.name, reason.splitlines()[0],
            )
    values, _ = _numpy.run(setup, pop)
    return PopulationMetrics(values)


def backend_for(plant: Plant) -> Literal["numba", "numpy"]:
    """The backend `evaluate(backend="auto")` runs `plant` on: numba, unless numba has
    failed on it. A failure shows only when the kernel is built or first called, so ask
    after an evaluation of the plant."""
    from metatune.sim import _numba

    return "numpy" if plant.name in _numba.FALLBACK_REASONS else "numba"


@dataclass(frozen=True)
class Trajectory:
    """The closed-loop response of one gain vector: grid times, output, input, states.

    `y[k]` and `x[k]` are the post-step values of step k; `u[k]` is the clipped input
    applied over [t_k, t_k+1). A diverged run is cut at the step that diverged.
    """

    t: np.ndarray
    y: np.ndarray
    u: np.ndarray
    x: np.ndarray
    metrics: Metrics


def simulate(case: Case, gains: object, *, plant: Plant | None = None) -> Trajectory:
    """Full response of a single gain vector (numpy backend, recorded)."""
    pop = as_population(gains)
    if pop.shape[0] != 1:
        raise ValueError("simulate takes one gain vector; use evaluate for a population")
    setup = _setup(case, plant)
    values, sig = _numpy.run(setup, pop, record=True)
    assert sig is not None
    metrics = PopulationMetrics(values).row(0)
    keep = int(sig["steps"][0])
    return Trajectory(
        t=sig["t"][:keep], y=sig["y"][:keep, 0], u=sig["u"][:keep, 0], x=sig["x"][:keep, :, 0],
        metrics=metrics,
    )
