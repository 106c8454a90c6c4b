"""The numpy backend: the whole population advances one time step per Python iteration.

This is the reference semantics (case-studies.md section A, steps 1-8) and always works.
The numba kernel in `_kernel.py` is the same algorithm for one candidate at a time; keep
the arithmetic of the two in the same order, so they agree to the last bit.
"""

from __future__ import annotations

import numpy as np

from metatune import config
from metatune.sim._setup import Setup


def run(s: Setup, gains: np.ndarray, record: bool = False) -> tuple[np.ndarray, dict | None]:
    """Metrics (N, 7) of `gains` (N, 3); with `record`, also the signals.

    The signals are t (steps,), y and u (steps, N), x (steps, n_states, N), and per
    candidate the number of steps it ran before diverging (`steps`).
    """
    n = gains.shape[0]
    ns, steps, dt, r = s.x0.shape[0], s.n_steps, s.dt, s.reference
    kp, ki, kd = gains[:, 0].copy(), gains[:, 1].copy(), gains[:, 2].copy()
    x = np.repeat(s.x0[:, None], n, axis=1)
    u_vec = np.repeat(s.trim[:, None], n, axis=1)
    trim_in = s.trim[s.input]
    f, p = s.plant.dynamics, s.params
    x_next = np.empty_like(x)

    integral = np.zeros(n)
    e_prev = r - x[s.output]
    alive = np.ones(n, dtype=bool)
    died = np.full(n, steps, dtype=np.int64)
    sse = np.zeros(n)
    effort = np.zeros(n)
    last_out = np.full(n, -1, dtype=np.int64)
    e0 = np.zeros(n)
    s0 = np.zeros(n)
    entered = np.zeros(n, dtype=bool)
    peak = np.zeros(n)
    y_init = s.x0[s.output]
    span = r - y_init
    k10 = np.full(n, -1, dtype=np.int64)
    k90 = np.full(n, -1, dtype=np.int64)
    tail_sum = np.zeros(n)
    tail_from = steps - s.n_last
    if record:
        ys, us, xs = np.empty((steps, n)), np.empty((steps, n)), np.empty((steps, ns, n))

    live: np.ndarray | None = None  # the alive mask, once some candidate has diverged
    entry = neg_s0 = e0
    with np.errstate(all="ignore"):
        for k in range(steps):
            e = r - x[s.output]
            integral = integral + e * dt
            d = (e - e_prev) / dt
            v = kp * e + ki * integral + kd * d + trim_in
            v = np.minimum(np.maximum(v, s.u_min), s.u_max)
            u_vec[s.input] = v
            dx = f(k * dt, x, u_vec, p)
            for i in range(ns):
                x_next[i] = x[i] + dt * dx[i]
            if live is None and np.abs(x_next).max() <= config.STATE_LIMIT:  # NaN fails too
                x, x_next = x_next, x  # nobody diverged: no masks needed (the common case)
            else:
                bad = ~(np.abs(x_next) <= config.STATE_LIMIT).all(axis=0)
                died = np.where(alive & bad, k, died)
                alive &= ~bad
                live = alive
                x = np.where(alive, x_next, x)
            y = x[s.output]
            err = y - r
            abs_err = np.abs(err)
            if k == 0:
                e0 = abs_err
                s0 = np.sign(err)
                entry = config.OVERSHOOT_ENTRY * e0
                neg_s0 = -s0
            sse = _keep(sse + err * err, sse, live)
            effort = _keep(effort + np.abs(v), effort, live)
            last_out = np.where(_only(abs_err > s.band, live), k, last_out)
            entered |= _only(abs_err < entry, live)
            opposite = entered & (np.sign(err) == neg_s0)
            peak = np.where(_only(opposite, live), np.maximum(peak, abs_err), peak)
            if span != 0 and k90.min() < 0:  # k90 reached implies k10 reached
                progress = (y - y_init) / span
                k10 = np.where(_only((k10 < 0) & (progress >= 0.1), live), k, k10)
                k90 = np.where(_only((k90 < 0) & (progress >= 0.9), live), k, k90)
            if k >= tail_from:
                tail_sum = _keep(tail_sum + y, tail_sum, live)
            if record:
                ys[k], us[k], xs[k] = y, v, x
            e_prev = e

    out = np.empty((n, 7))
    out[:, 0] = sse / steps
    out[:, 1] = np.where(last_out >= 0, last_out * dt, 0.0)
    out[:, 2] = np.where(e0 > config.OVERSHOOT_MIN_E0, 100.0 * peak / np.where(e0 > 0, e0, 1.0),
                         0.0)
    out[:, 3] = effort / (s.u_scale * steps)
    if span != 0:
        reached = (k10 >= 0) & (k90 >= 0)
        out[:, 4] = np.where(reached, (k90 - k10) * dt, steps * dt)
    else:
        out[:, 4] = np.nan
    out[:, 5] = np.abs(tail_sum / s.n_last - r)
    out[:, 6] = ~alive
    out[~alive, :6] = np.inf
    signals = None
    if record:
        signals = {"t": np.arange(steps) * dt, "y": ys, "u": us, "x": xs, "steps": died}
    return out, signals


def _keep(new: np.ndarray, old: np.ndarray, live: np.ndarray | None) -> np.ndarray:
    """`new` for the candidates still alive (all of them when `live` is None), else `old`."""
    return new if live is None else np.where(live, new, old)


def _only(condition: np.ndarray, live: np.ndarray | None) -> np.ndarray:
    """`condition`, and false for diverged candidates."""
    return condition if live is None else condition & live
