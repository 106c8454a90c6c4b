"""A case study turned into the plain numbers both backends run on."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from metatune.case import Case
from metatune.plant import Plant
from metatune.sim.metrics import settling_band, steady_state_samples


@dataclass(frozen=True)
class Setup:
    """Contiguous float64 inputs of one closed-loop simulation, shared by the backends."""

    plant: Plant
    params: tuple
    x0: np.ndarray
    trim: np.ndarray
    input: int
    output: int
    reference: float
    u_min: float
    u_max: float
    dt: float
    n_steps: int
    n_last: int
    band: float
    u_scale: float

    @classmethod
    def of(cls, case: Case, plant: Plant) -> Setup:
        return cls(
            plant=plant,
            params=plant.parameters(case.params),
            x0=np.ascontiguousarray(case.x0, dtype=np.float64),
            trim=np.ascontiguousarray(case.trim, dtype=np.float64),
            input=case.input,
            output=case.output,
            reference=float(case.reference),
            u_min=float(case.limits[0]),
            u_max=float(case.limits[1]),
            dt=float(case.dt),
            n_steps=case.n_steps,
            n_last=steady_state_samples(case.dt, case.n_steps),
            band=settling_band(case.reference),
            u_scale=max(abs(case.limits[0]), abs(case.limits[1])),
        )


def as_population(gains: object) -> np.ndarray:
    """Gains as a contiguous (N, 3) float64 array; a single (3,) vector becomes (1, 3)."""
    arr = np.ascontiguousarray(np.atleast_2d(np.asarray(gains, dtype=np.float64)))
    if arr.ndim != 2 or arr.shape[1] != 3:
        raise ValueError(f"gains must have shape (N, 3) for (Kp, Ki, Kd), got {arr.shape}")
    if not np.isfinite(arr).all():
        raise ValueError("gains must be finite numbers")
    return arr
