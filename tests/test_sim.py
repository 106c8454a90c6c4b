"""Closed-loop simulation: the step conventions of case-studies.md section A, `simulate`
against `signal_metrics`, input normalisation, population independence and fallback."""

from __future__ import annotations

import logging

import numpy as np
import pytest

import metatune
from metatune.case import Case, Targets
from metatune.plant import Plant, PlantError
from metatune.plugins import registry
from metatune.sim import _numba, evaluate, signal_metrics, simulate

BUILTIN = sorted(n for n, (_, src) in registry().cases.items() if src.plugin == "builtin_plants")

#: A gain vector per case that neither diverges nor sits on a limit all the time.
GAINS = {
    "aircraft_pitch": (190.0, 0.006, 50.0),
    "auv": (9.6, 0.02, 2.8),
    "ball_beam": (25.1, 0.0, 7.30),
    "cstr": (2661.0, 4.1, 179.0),
    "dc_motor": (3.70, 2.15, 0.011),
    "inverted_pendulum": (10.8, 0.0, 0.70),
}


def test_builtin_cases_are_all_here() -> None:
    assert len(BUILTIN) == 11


@pytest.mark.parametrize("name", BUILTIN)
def test_simulate_metrics_equal_signal_metrics_of_its_own_signals(name: str) -> None:
    case = metatune.get_case(name)
    tr = simulate(case, GAINS.get(name, (20.0, 2.0, 3.0)))
    assert not tr.metrics.diverged
    assert tr.t.shape == tr.y.shape == tr.u.shape == (case.n_steps,)
    assert tr.x.shape == (case.n_steps, len(case.x0))
    again = signal_metrics(
        tr.y, tr.u, reference=case.reference, y_initial=case.x0[case.output], dt=case.dt,
        u_scale=max(abs(case.limits[0]), abs(case.limits[1])),
    )
    for field in ("mse", "settling", "overshoot", "effort", "rise_time", "steady_state_error"):
        got, want = getattr(tr.metrics, field), getattr(again, field)
        # the backends keep running sums, signal_metrics uses numpy's pairwise sums; the
        # steady-state error |mean(y) - r| is a difference of numbers of size |r|
        tol = 1e-12 * max(1.0, abs(case.reference)) if field == "steady_state_error" else 0.0
        if want is None:
            assert got is None, field
        else:
            assert got == pytest.approx(want, rel=1e-12, abs=tol), field
    # the recorded y is the output state, post-step; u stays within the limits
    assert np.array_equal(tr.y, tr.x[:, case.output])
    assert tr.u.min() >= case.limits[0] and tr.u.max() <= case.limits[1]
    np.testing.assert_allclose(tr.t, np.arange(case.n_steps) * case.dt, rtol=1e-15)
    # and the same numbers as the batch evaluation of that one candidate
    batch = evaluate(case, GAINS.get(name, (20.0, 2.0, 3.0)), backend="numpy").row(0)
    assert batch == tr.metrics


def test_one_step_follows_section_a() -> None:
    """e, then I += e dt, D = (e - e_prev)/dt with e_prev = e_0, trim before the clip, then
    x1 = x0 + dt f(t0, x0, u_vec), y_0 = x1[out]."""
    # trim -0.1, limits [-3, 0], output x2; three steps are enough
    case = metatune.get_case("cstr").with_changes(horizon=0.003)
    plant = metatune.get_plant("cstr")
    kp, ki, kd = 0.5, 20.0, 0.01
    tr = simulate(case, (kp, ki, kd))
    e0 = case.reference - case.x0[case.output]
    u0 = min(max(kp * e0 + ki * e0 * case.dt + 0.0 + case.trim[0], case.limits[0]),
             case.limits[1])
    assert tr.u[0] == u0  # derivative 0 at the first step, integral already updated
    x0 = np.array(case.x0)
    x1 = x0 + case.dt * np.array(plant.dynamics(0.0, x0, np.array([u0]), plant.parameters()))
    np.testing.assert_allclose(tr.x[0], x1, rtol=1e-15)
    e1 = case.reference - tr.y[0]
    u1 = kp * e1 + ki * (e0 + e1) * case.dt + kd * (e1 - e0) / case.dt + case.trim[0]
    assert tr.u[1] == pytest.approx(min(max(u1, -3.0), 0.0), rel=1e-12)


def test_the_clip_acts_on_the_whole_input_including_trim() -> None:
    case = metatune.get_case("cstr").with_changes(horizon=0.5)
    assert (simulate(case, (0.0, 0.0, 0.0)).u == -0.1).all()  # the trim alone
    assert simulate(case, (1e4, 0.0, 0.0)).u[0] == 0.0  # upper limit is 0, not 0 + trim
    tr = simulate(metatune.get_case("dc_motor"), (1e3, 0.0, 0.0))
    assert tr.u[0] == 24.0


def test_gains_are_normalised_at_the_boundary() -> None:
    case = metatune.get_case("dc_motor")
    g = np.array([[3.0, 2.0, 0.01], [1.0, 0.0, 0.0], [5.0, 1.0, 0.1]])
    ref = evaluate(case, g).values
    assert np.array_equal(evaluate(case, g.tolist()).values, ref)
    assert np.array_equal(evaluate(case, np.asfortranarray(g)).values, ref)
    strided = np.zeros((3, 6))
    strided[:, ::2] = g
    assert np.array_equal(evaluate(case, strided[:, ::2]).values, ref)
    assert np.array_equal(evaluate(case, g[1]).values, ref[1:2])
    assert np.array_equal(evaluate(case, np.array([[1, 0, 0]])).values, ref[1:2])  # ints
    with pytest.raises(ValueError, match=r"\(N, 3\)"):
        evaluate(case, np.zeros((2, 2)))
    with pytest.raises(ValueError, match="finite"):
        evaluate(case, [1.0, np.nan, 0.0])
    with pytest.raises(ValueError, match="one gain vector"):
        simulate(case, g)


@pytest.mark.parametrize("backend", ["numba", "numpy"])
def test_a_candidate_does_not_depend_on_its_population(backend: str) -> None:
    case = metatune.get_case("inverted_pendulum")
    rng = np.random.default_rng(3)
    g = np.column_stack([rng.uniform(0, 200, 9), rng.uniform(0, 50, 9), rng.uniform(0, 50, 9)])
    whole = evaluate(case, g, backend=backend).values  # type: ignore[arg-type]
    for i in (0, 8):
        alone = evaluate(case, g[i], backend=backend).values  # type: ignore[arg-type]
        assert np.array_equal(alone[0], whole[i], equal_nan=True)
    assert np.array_equal(evaluate(case, g[::-1], backend=backend).values,  # type: ignore[arg-type]
                          whole[::-1], equal_nan=True)


def test_auto_is_numba_for_the_builtin_plants() -> None:
    case = metatune.get_case("two_link_theta2")
    g = np.array([[20.0, 2.0, 3.0], [150.0, 40.0, 10.0]])
    assert np.array_equal(evaluate(case, g).values, evaluate(case, g, backend="numba").values)
    assert not set(_numba.FALLBACK_REASONS) & {c.plant for c, _ in registry().cases.values()}


class _Gain:
    value = 2.0


def not_numba(t, x, u, p):  # type: ignore[no-untyped-def]
    return (-_Gain.value * x[0] + u[0],)  # a Python class: numba cannot type it


def test_a_plant_numba_cannot_compile_falls_back_to_numpy(caplog) -> None:  # type: ignore[no-untyped-def]
    plant = Plant(name="test_sim_not_numba", dynamics=not_numba, states=("x",), inputs=("u",))
    case = Case(name="slow", plant=plant.name, input=0, output=0, reference=1.0, x0=(0.0,),
                trim=(0.0,), limits=(-5.0, 5.0), dt=0.01, horizon=2.0,
                targets=Targets(mse=1.0, settling=1.0, overshoot=1.0, effort=1.0))
    g = np.array([[2.0, 1.0, 0.0]])
    with caplog.at_level(logging.WARNING, logger="metatune.sim"):
        auto = evaluate(case, g, plant=plant).values
        evaluate(case, g, plant=plant)
    assert sum("does not compile with numba" in r.message for r in caplog.records) == 1
    assert plant.name in _numba.FALLBACK_REASONS
    assert np.array_equal(auto, evaluate(case, g, backend="numpy", plant=plant).values)
    with pytest.raises(RuntimeError, match="numba cannot compile"):
        evaluate(case, g, backend="numba", plant=plant)


# ------------------------------------------------------------------ the dynamics contract


def _too_few(t, x, u, p):  # type: ignore[no-untyped-def]
    return (x[1],)


def _branching(t, x, u, p):  # type: ignore[no-untyped-def]
    if x[0] > 1.0:  # a Python `if` on the state: the contract forbids it
        return (x[1], -x[0])
    return (x[1], u[0] - x[0])


def _misspelt(t, x, u, p):  # type: ignore[no-untyped-def]
    return (x[1], -p.stifness * x[0] + u[0])


def _not_a_tuple(t, x, u, p):  # type: ignore[no-untyped-def]
    return np.stack([x[1], u[0] - x[0]])


@pytest.mark.parametrize(("dynamics", "words"), [
    (_too_few, ["returned 1 derivatives", "2 states (pos, vel)"]),
    (_branching, ["Python `if`", "metatune.where"]),
    (_misspelt, ["AttributeError", "stifness"]),
    (_not_a_tuple, ["must return a tuple of 2 derivatives", "ndarray"]),
])
@pytest.mark.parametrize("backend", ["auto", "numba", "numpy"])
def test_a_plant_breaking_the_contract_is_named_before_any_backend_runs(
    dynamics, words, backend  # type: ignore[no-untyped-def]
) -> None:
    plant = Plant(name=f"broken_{dynamics.__name__.strip('_')}", dynamics=dynamics,
                  states=("pos", "vel"), inputs=("force",), params={"stiffness": 1.0})
    case = Case(name="broken", plant=plant.name, input=0, output=0, reference=1.0,
                x0=(0.0, 0.0), trim=(0.0,), limits=(-1.0, 1.0), dt=0.01, horizon=1.0,
                targets={"mse": 1, "settling": 1, "overshoot": 1, "effort": 1})
    with pytest.raises(PlantError) as info:
        evaluate(case, [[1.0, 0.0, 0.0]], plant=plant, backend=backend)
    message = str(info.value)
    assert f"plant {plant.name!r}" in message
    for w in words:
        assert w in message, (w, message)
    assert plant.name not in _numba.FALLBACK_REASONS  # numba never got to blame itself
