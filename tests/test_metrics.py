"""Metric definitions (case-studies.md section A) on hand-made signals, and divergence."""

from __future__ import annotations

import math

import numpy as np
import pytest

from metatune import config
from metatune.case import Case, Metrics, Targets
from metatune.objective import baseline_cost, fitness, success_score
from metatune.plant import Plant
from metatune.sim import evaluate, signal_metrics, simulate

DT = 0.01


def metrics(y, r, *, u=None, y_initial=None, dt=DT, u_scale=1.0) -> Metrics:  # type: ignore[no-untyped-def]
    y = np.asarray(y, dtype=float)
    u = np.zeros_like(y) if u is None else np.asarray(u, dtype=float)
    y_initial = float(y[0]) if y_initial is None else y_initial
    return signal_metrics(y, u, reference=r, y_initial=y_initial, dt=dt, u_scale=u_scale)


def test_step_up_with_overshoot() -> None:
    # e = y - r: -0.5, -0.015, +0.1, +0.04, -0.01, 0 ...
    y = [0.5, 0.985, 1.1, 1.04, 0.99] + [1.0] * 45
    m = metrics(y, 1.0)
    assert m.overshoot == pytest.approx(20.0)  # 100 * 0.1 / 0.5
    assert m.settling == pytest.approx(3 * DT)  # last |e| > 0.02 is k = 3
    expect_mse = (0.25 + 0.015**2 + 0.01 + 0.04**2 + 0.01**2) / 50
    assert m.mse == pytest.approx(expect_mse, rel=1e-12)


def test_step_down_overshoot_is_measured_below_the_reference() -> None:
    # from 5 down to r = 2, dipping to 1.7: overshoot 0.3 / 3 = 10 %
    y = [5.0, 3.5, 2.1, 1.7, 1.9, 2.01] + [2.0] * 44
    m = metrics(y, 2.0)
    assert m.overshoot == pytest.approx(10.0)
    assert m.settling == pytest.approx(4 * DT)  # band 0.04: 1.9 is the last outside
    # a plain downward approach has none (the paper's formula would report ~100 %)
    assert metrics([5.0, 3.0, 2.5, 2.1, 2.01] + [2.0] * 45, 2.0).overshoot == 0.0


def test_step_down_to_zero_uses_the_absolute_band() -> None:
    y = [1.0, 0.5, 0.03, -0.1, 0.015, 0.01] + [0.0] * 44
    m = metrics(y, 0.0)
    assert m.overshoot == pytest.approx(10.0)  # 100 * 0.1 / 1.0
    assert m.settling == pytest.approx(3 * DT)  # |0.015| <= 0.02: k = 3 is the last outside
    assert m.steady_state_error == 0.0
    # with a 2 % relative band at r = 0 nothing would ever settle; 0.02 absolute does
    assert metrics([0.5, 0.019, -0.019] * 20, 0.0).settling == 0.0 + 57 * DT


def test_opposite_sign_before_entering_the_10_percent_band_is_not_overshoot() -> None:
    # y crosses r at k = 1 while still far away (+0.3), enters 10 % at k = 2
    y = [0.0, 1.3, 1.01, 1.05, 1.0] + [1.0] * 15
    assert metrics(y, 1.0).overshoot == pytest.approx(5.0)  # max(0.01, 0.05) / 1.0


def test_no_overshoot_and_start_at_reference() -> None:
    y = 1.0 - np.exp(-np.arange(1, 201) * DT * 5)
    m = metrics(y, 1.0, y_initial=0.0)
    assert m.overshoot == 0.0
    assert 0.0 < m.settling < 2.0
    # e0 <= 1e-6: zero overshoot whatever follows
    assert metrics([1.0 + 1e-7, 0.5, 1.5, 1.0], 1.0).overshoot == 0.0
    # never entering the 10 % band: no k*, so no overshoot
    assert metrics([0.0, 0.5, 0.8, 2.0], 1.0).overshoot == 0.0


def test_never_settling_reports_the_last_sample() -> None:
    y = 1.0 + 0.5 * (-1.0) ** np.arange(100)
    m = metrics(y, 1.0)
    assert m.settling == pytest.approx(99 * DT)
    assert m.mse == pytest.approx(0.25)


def test_settled_from_the_start_is_zero() -> None:
    assert metrics([1.01, 0.99, 1.0, 1.0], 1.0).settling == 0.0


def test_effort_includes_the_trim_and_counts_magnitudes() -> None:
    y = np.ones(10)
    assert metrics(y, 1.0, u=np.full(10, 0.3), u_scale=0.5).effort == pytest.approx(0.6)
    u = np.array([-3.0, -1.0] * 5)  # e.g. cstr: trim -0.1 within [-3, 0]
    assert metrics(y, 1.0, u=u, u_scale=3.0).effort == pytest.approx(2.0 / 3.0)


def test_rise_time_and_steady_state_error() -> None:
    y = np.concatenate([np.linspace(0.01, 1.0, 100), np.full(100, 1.05)])
    m = metrics(y, 1.0, y_initial=0.0)
    k10 = int(np.flatnonzero(y >= 0.1)[0])
    k90 = int(np.flatnonzero(y >= 0.9)[0])
    assert m.rise_time == pytest.approx((k90 - k10) * DT)
    assert m.steady_state_error == pytest.approx(0.05)  # the last 0.2 s = 20 samples
    assert metrics(np.full(20, 0.5), 1.0, y_initial=0.0).rise_time == pytest.approx(20 * DT)
    assert metrics(np.full(20, 0.5), 0.5, y_initial=0.5).rise_time is None


# ------------------------------------------------------------ divergence


def unstable(t, x, u, p):  # type: ignore[no-untyped-def]
    return (p.a * x[0] + u[0],)


def sqrt_of_negative(t, x, u, p):  # type: ignore[no-untyped-def]
    return (-10.0 + 0.0 * u[0], np.sqrt(x[0]))


UNSTABLE = Plant(name="test_metrics_unstable", dynamics=unstable, states=("x",),
                 inputs=("u",), params={"a": 10.0})
NAN_PLANT = Plant(name="test_metrics_nan", dynamics=sqrt_of_negative, states=("a", "b"),
                  inputs=("u",))
TARGETS = Targets(mse=0.1, settling=1.0, overshoot=5.0, effort=0.5)
UNSTABLE_CASE = Case(name="unstable", plant=UNSTABLE.name, input=0, output=0, reference=0.0,
                     x0=(0.01,), trim=(0.0,), limits=(-1.0, 1.0), dt=0.01, horizon=5.0,
                     targets=TARGETS)
NAN_CASE = Case(name="nan", plant=NAN_PLANT.name, input=0, output=1, reference=0.0,
                x0=(1.0, 0.0), trim=(0.0,), limits=(-1.0, 1.0), dt=0.01, horizon=1.0,
                targets=TARGETS)
# Kp = 0: x grows by 1.1 per step and passes 1e6 within 5 s; Kp = 100 holds it at 0
MIXED = np.array([[0.0, 0.0, 0.0], [100.0, 0.0, 0.0], [0.0, 0.0, 1.0], [100.0, 1.0, 0.1]])


@pytest.mark.parametrize("backend", ["numba", "numpy"])
def test_diverged_candidates_get_inf_metrics_and_the_penalty(backend: str) -> None:
    pm = evaluate(UNSTABLE_CASE, MIXED, backend=backend, plant=UNSTABLE)  # type: ignore[arg-type]
    assert pm.diverged.tolist() == [True, False, True, False]
    assert np.isinf(pm.values[pm.diverged, :6]).all()
    assert np.isfinite(pm.values[~pm.diverged, :4]).all()
    j = fitness(pm.targeted, (1.0, 1.0, 1.0, 1.0))
    assert not np.isnan(j).any()
    assert (j[pm.diverged] == config.DIVERGENCE_PENALTY).all()
    assert (j[~pm.diverged] < config.DIVERGENCE_PENALTY).all()
    cost = baseline_cost(pm.targeted, TARGETS.as_tuple())
    assert (cost[pm.diverged] == config.COST_PENALTY).all() and not np.isnan(cost).any()
    assert success_score(pm.targeted, TARGETS.as_tuple())[0] == 0.0
    row = pm.row(0)
    assert row.diverged and row.mse is None and row.targeted() == (math.inf,) * 4
    assert not pm.row(1).diverged


@pytest.mark.parametrize("x0", [0.01, 9.5e5])  # diverging mid-run, and at the first step
def test_divergence_is_the_same_on_both_backends(x0: float) -> None:
    case = UNSTABLE_CASE.with_changes(x0=(x0,))
    a = evaluate(case, MIXED, backend="numba", plant=UNSTABLE).values
    b = evaluate(case, MIXED, backend="numpy", plant=UNSTABLE).values
    assert np.array_equal(a, b, equal_nan=True)
    assert a[:, 6].any() and not np.isnan(a[:, :4]).any()


@pytest.mark.parametrize("backend", ["numba", "numpy"])
def test_nan_states_count_as_diverged_and_never_leak(backend: str) -> None:
    pm = evaluate(NAN_CASE, MIXED, backend=backend, plant=NAN_PLANT)  # type: ignore[arg-type]
    assert pm.diverged.all()
    assert not np.isnan(pm.values[:, :4]).any()
    assert (fitness(pm.targeted, (1.0, 0.0, 0.0, 0.0)) == config.DIVERGENCE_PENALTY).all()


def test_simulate_cuts_a_diverged_run_at_the_step_that_diverged() -> None:
    tr = simulate(UNSTABLE_CASE, (0.0, 0.0, 0.0), plant=UNSTABLE)
    assert tr.metrics.diverged
    steps = len(tr.t)
    assert 0 < steps < UNSTABLE_CASE.n_steps
    assert np.isfinite(tr.y).all() and np.abs(tr.x).max() <= config.STATE_LIMIT
    # the next step (the one that was not kept) passes the limit
    assert abs(tr.y[-1] * (1 + UNSTABLE_CASE.dt * 10.0)) > config.STATE_LIMIT
