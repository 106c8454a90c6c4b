"""The numba kernel's source: one candidate at a time, time inside, metrics as running sums.

This module is not imported for its functions: `_numba.py` pastes its text into a
generated module next to the plant's `plant_f` and `advance`, and compiles it there, so
the compiled kernel is cached under a key made of the plant's source. It is the numpy
backend (`_numpy.py`) for one candidate; keep the arithmetic in the same order.
Candidates are the outer loop so that a candidate's state stays in registers and a
diverged candidate stops at once.
"""

import numpy as np

from metatune.config import OVERSHOOT_ENTRY, OVERSHOOT_MIN_E0, STATE_LIMIT


def kernel(gains, x0, trim, inp, out, r, u_min, u_max, dt, n_steps, n_last, band, u_scale, p):
    n = gains.shape[0]
    ns = x0.shape[0]
    res = np.empty((n, 7))
    x = np.empty(ns)
    xn = np.empty(ns)
    u = np.empty(trim.shape[0])
    y_init = x0[out]
    span = r - y_init
    tail_from = n_steps - n_last
    trim_in = trim[inp]
    for c in range(n):
        x[:] = x0
        u[:] = trim
        kp = gains[c, 0]
        ki = gains[c, 1]
        kd = gains[c, 2]
        integral = 0.0
        e_prev = r - x[out]
        sse = 0.0
        effort = 0.0
        last_out = -1
        e0 = 0.0
        s0 = 0.0
        entered = False
        peak = 0.0
        k10 = -1
        k90 = -1
        tail_sum = 0.0
        diverged = False
        for k in range(n_steps):
            e = r - x[out]
            integral = integral + e * dt
            d = (e - e_prev) / dt
            v = kp * e + ki * integral + kd * d + trim_in
            v = min(max(v, u_min), u_max)
            u[inp] = v
            advance(x, plant_f(k * dt, x, u, p), dt, xn)  # noqa: F821 (defined by _numba.py)
            for i in range(ns):
                if not abs(xn[i]) <= STATE_LIMIT:
                    diverged = True
            if diverged:
                break
            x[:] = xn
            y = x[out]
            err = y - r
            if k == 0:
                e0 = abs(err)
                s0 = np.sign(err)
            sse = sse + err * err
            effort = effort + abs(v)
            if abs(err) > band:
                last_out = k
            if not entered and abs(err) < OVERSHOOT_ENTRY * e0:
                entered = True
            if entered and np.sign(err) == -s0:
                peak = max(peak, abs(err))
            if span != 0:
                progress = (y - y_init) / span
                if k10 < 0 and progress >= 0.1:
                    k10 = k
                if k90 < 0 and progress >= 0.9:
                    k90 = k
            if k >= tail_from:
                tail_sum = tail_sum + y
            e_prev = e
        if diverged:
            res[c, :6] = np.inf
            res[c, 6] = 1.0
            continue
        res[c, 0] = sse / n_steps
        res[c, 1] = last_out * dt if last_out >= 0 else 0.0
        res[c, 2] = 100.0 * peak / e0 if e0 > OVERSHOOT_MIN_E0 else 0.0
        res[c, 3] = effort / (u_scale * n_steps)
        if span != 0:
            res[c, 4] = (k90 - k10) * dt if (k10 >= 0 and k90 >= 0) else n_steps * dt
        else:
            res[c, 4] = np.nan
        res[c, 5] = abs(tail_sum / n_last - r)
        res[c, 6] = 0.0
    return res
