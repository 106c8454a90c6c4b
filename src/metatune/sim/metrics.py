"""Metric definitions on recorded signals (the reference semantics), and their batch form.

`signal_metrics` computes the metrics of case-studies.md section A from a full recorded
response. The backends never record responses: they keep running sums per candidate and
must agree with this function, which the tests hold them to.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from metatune import config
from metatune.case import Metrics

#: Column order of the backends' result array.
COLUMNS: tuple[str, ...] = (
    "mse", "settling", "overshoot", "effort", "rise_time", "steady_state_error", "diverged",
)


def settling_band(reference: float) -> float:
    """Half-width of the settling band: 2% of |r|, or 0.02 absolute when r = 0."""
    return config.SETTLING_BAND * abs(reference) if reference != 0 else config.SETTLING_BAND


def steady_state_samples(dt: float, n_steps: int) -> int:
    """How many final samples the steady-state error averages over."""
    return max(1, min(n_steps, round(config.STEADY_STATE_WINDOW / dt)))


def signal_metrics(
    y: np.ndarray,
    u: np.ndarray,
    *,
    reference: float,
    y_initial: float,
    dt: float,
    u_scale: float,
) -> Metrics:
    """Metrics of one recorded response `y` (post-step outputs) and input `u`.

    `y_initial` is the output before the first step (x0[out]), which the rise time is
    measured from; `u_scale` is max(|u_min|, |u_max|).
    """
    y = np.asarray(y, dtype=np.float64)
    u = np.asarray(u, dtype=np.float64)
    n = y.shape[0]
    err = y - reference
    mse = float(np.sum(err * err) / n)

    outside = np.flatnonzero(np.abs(err) > settling_band(reference))
    settling = float(outside[-1] * dt) if outside.size else 0.0

    e0 = abs(err[0])
    overshoot = 0.0
    if e0 > config.OVERSHOOT_MIN_E0:
        entered = np.flatnonzero(np.abs(err) < config.OVERSHOOT_ENTRY * e0)
        if entered.size:
            tail = err[entered[0]:]
            opposite = tail[np.sign(tail) == -np.sign(err[0])]
            if opposite.size:
                overshoot = float(100.0 * np.max(np.abs(opposite)) / e0)

    effort = float(np.sum(np.abs(u)) / (u_scale * n))

    span = reference - y_initial
    rise: float | None = None
    if span != 0:
        progress = (y - y_initial) / span
        k10 = np.flatnonzero(progress >= 0.1)
        k90 = np.flatnonzero(progress >= 0.9)
        rise = float((k90[0] - k10[0]) * dt) if k10.size and k90.size else float(n * dt)

    n_last = steady_state_samples(dt, n)
    sse = float(abs(np.sum(y[n - n_last:]) / n_last - reference))
    return Metrics(
        mse=mse, settling=settling, overshoot=overshoot, effort=effort,
        rise_time=rise, steady_state_error=sse,
    )


@dataclass(frozen=True)
class PopulationMetrics:
    """Metrics of a population, one row per candidate, columns as `COLUMNS`.

    Diverged candidates hold +inf in every metric column and 1 in `diverged`.
    """

    values: np.ndarray

    def __len__(self) -> int:
        return self.values.shape[0]

    @property
    def targeted(self) -> np.ndarray:
        """(N, 4): MSE, settling, overshoot, effort."""
        return self.values[:, :4]

    @property
    def diverged(self) -> np.ndarray:
        return self.values[:, 6] != 0

    def row(self, i: int) -> Metrics:
        """Candidate `i` as a `Metrics` model."""
        v = self.values[i]
        if v[6]:
            return Metrics(mse=None, settling=None, overshoot=None, effort=None, diverged=True)
        rise = None if np.isnan(v[4]) else float(v[4])
        return Metrics(
            mse=float(v[0]), settling=float(v[1]), overshoot=float(v[2]), effort=float(v[3]),
            rise_time=rise, steady_state_error=float(v[5]),
        )
