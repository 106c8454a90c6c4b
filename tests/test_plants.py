"""The built-in plants and case studies: transcription, numba compilation, backend
agreement, the known-passing gains of case-studies.md, and Case validation."""

from __future__ import annotations

import math
import os
import subprocess
import sys
from importlib import import_module

import numpy as np
import pytest
from pydantic import ValidationError

import metatune
from metatune.case import Case
from metatune.objective import success_score
from metatune.plants import MODULES
from metatune.plugins import registry
from metatune.sim import _numba, evaluate

ALL_CASES = (
    "aircraft_pitch", "auv", "ball_beam", "cstr", "cstr_r5", "dc_motor", "helicopter_pitch",
    "helicopter_yaw", "inverted_pendulum", "two_link_theta1", "two_link_theta2",
)

# case-studies.md section B: (plant, in, out, r, x0, trim, limits, dt, T, targets)
SPEC = {
    "auv": ("auv", 0, 2, 1.0, (0, 0, 0), (0,), (-0.5, 0.5), 0.01, 20, (0.1, 2.0, 5, 0.1)),
    "aircraft_pitch": ("aircraft", 1, 2, 0.0948, (500, 0.0948, 0.0, 0, 30000), (0.204, 4.1),
                       (-25, 25), 0.01, 20, (0.001, 7.0, 10, 0.25)),
    "ball_beam": ("ball_beam", 0, 0, 0.0, (1.0, 0.0), (0,), (-0.5, 0.5), 0.01, 20,
                  (0.05, 1.0, 1, 0.1)),
    "cstr": ("cstr", 0, 1, 7.0, (0.0813, 6.7674, 4.8256), (-0.1,), (-3, 0), 0.001, 10,
             (0.01, 1.0, 1, 0.1)),
    "cstr_r5": ("cstr", 0, 1, 5.0, (0.2028, 4.5, 0.2083), (-0.9782,), (-3, 0), 0.001, 10,
                (0.02, 0.75, 10, 0.4)),
    "dc_motor": ("dc_motor", 0, 0, 1.0, (0, 0), (0,), (-24, 24), 0.01, 20, (0.05, 2.0, 5, 0.1)),
    "inverted_pendulum": ("inverted_pendulum", 0, 0, math.pi, (0, 0), (0,), (-1, 1), 0.01, 20,
                          (0.2, 1.0, 5, 0.1)),
    "helicopter_yaw": ("helicopter", 1, 1, 0.1, (0, 0, 0, 0), (0, 0), (-24, 24), 0.01, 10,
                       (0.001, 1.0, 1, 0.1)),
    "helicopter_pitch": ("helicopter", 0, 0, 0.1, (0, 0, 0, 0), (0, 0), (-24, 24), 0.01, 10,
                         (0.001, 1.0, 1, 0.1)),
    "two_link_theta1": ("two_link", 0, 0, 0.0, (0.1, 0, 0, 0), (0, 0), (-1, 1), 0.01, 20,
                        (0.01, 1.0, 1, 0.5)),
    "two_link_theta2": ("two_link", 1, 1, 0.0, (0, 0.1, 0, 0), (0, 0), (-1, 1), 0.01, 20,
                        (0.01, 1.0, 1, 0.5)),
}

#: Gains case-studies.md states pass all four targets.
KNOWN_PASSING = [
    ("aircraft_pitch", (2520.0, 0.022, 524.0)),
    ("ball_beam", (25.1, 0.0, 7.30)),
    ("cstr", (2661.0, 4.1, 179.0)),
    ("dc_motor", (3.70, 2.15, 0.011)),
    ("inverted_pendulum", (10.8, 0.0, 0.70)),
    ("auv", (9.6, 0.02, 2.8)),
]

#: Plants that call np.exp or np.power. numpy's own float64 exp and pow loops (AVX-512 on
#: this kind of CPU) and libm's, which numba calls, differ in the last bit for a few percent
#: of arguments; where they do, these two plants are held to 1e-12 relative instead of bit
#: equality (docs/performance.md). Every other plant must be bit-exact.
TRANSCENDENTAL = {"cstr", "aircraft"}


def _numpy_exp_pow_are_libm() -> bool:
    x = np.random.default_rng(0).uniform(0.5, 10.0, 4096).tolist()
    exp, power = np.exp(x).tolist(), np.power(x, 4.14).tolist()
    return all(exp[i] == math.exp(v) and power[i] == v**4.14 for i, v in enumerate(x))


NOT_BIT_EXACT = set() if _numpy_exp_pow_are_libm() else TRANSCENDENTAL


def random_gains(n: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return np.column_stack(
        [rng.uniform(0, 200, n), rng.uniform(0, 50, n), rng.uniform(0, 50, n)]
    )


def test_every_spec_case_is_registered() -> None:
    assert set(ALL_CASES) <= set(registry().cases)
    assert len(MODULES) == len(set(MODULES)) == 8


@pytest.mark.parametrize("name", ALL_CASES)
def test_case_matches_spec(name: str) -> None:
    plant, inp, out, r, x0, trim, limits, dt, horizon, targets = SPEC[name]
    case = metatune.get_case(name)
    assert case.plant == plant
    assert (case.input, case.output) == (inp, out)
    assert case.reference == pytest.approx(r, rel=1e-12, abs=0)
    assert case.x0 == pytest.approx(x0) and case.trim == pytest.approx(trim)
    assert case.limits == pytest.approx(limits)
    assert (case.dt, case.horizon) == (dt, horizon)
    assert case.targets.as_tuple() == pytest.approx(targets)
    assert case.n_steps == len(np.arange(0, horizon, dt))
    assert case.description and case.objective
    assert case.params == {}


def test_deviations_from_the_paper_are_stated() -> None:
    assert "r = 1" in metatune.get_case("dc_motor").description
    assert "r = 10" in metatune.get_case("dc_motor").description
    assert "x0 = [0.0813, 6.7674, 4.8256]" in metatune.get_case("cstr").description
    assert "T = 20" in metatune.get_case("aircraft_pitch").description


def test_n_steps_follow_the_arange_convention() -> None:
    assert metatune.get_case("auv").n_steps == 2000
    assert metatune.get_case("helicopter_yaw").n_steps == 1000
    assert metatune.get_case("cstr").n_steps == 10000


@pytest.mark.parametrize("name", sorted({s[0] for s in SPEC.values()}))
def test_dynamics_take_scalars_and_populations(name: str) -> None:
    plant = metatune.get_plant(name)
    doc = import_module(plant.dynamics.__module__).__doc__ or ""
    assert "case-studies.md" in doc  # parameters and their source are in the docstring
    assert all(k in doc for k in plant.params), [k for k in plant.params if k not in doc]
    case = next(c for c in registry().cases.values() if c[0].plant == name)[0]
    p = plant.parameters()
    x0, trim = np.array(case.x0), np.array(case.trim)
    scalar = plant.dynamics(0.0, x0, trim, p)
    assert isinstance(scalar, tuple) and len(scalar) == len(plant.states)
    assert all(isinstance(v, float) and math.isfinite(v) for v in scalar)
    n = 5
    xs = np.repeat(x0[:, None], n, axis=1) * np.linspace(0.9, 1.1, n)
    us = np.repeat(trim[:, None], n, axis=1)
    batch = plant.dynamics(0.0, xs, us, p)
    assert len(batch) == len(plant.states)
    for i, column in enumerate(xs.T):
        expect = plant.dynamics(0.0, column, trim, p)
        got = [np.broadcast_to(v, (n,))[i] for v in batch]
        assert got == pytest.approx(expect, rel=1e-14, abs=1e-300)


def test_cstr_starts_at_its_steady_state() -> None:
    case = metatune.get_case("cstr")
    plant = metatune.get_plant("cstr")
    dx = plant.dynamics(0.0, np.array(case.x0), np.array(case.trim), plant.parameters())
    assert max(abs(v) for v in dx) < 5e-3  # x0 is the steady state to 4 decimals
    # and with qc = -u, raising the coolant flow cools the reactor
    cooler = plant.dynamics(0.0, np.array(case.x0), np.array([-0.5]), plant.parameters())
    assert cooler[2] < dx[2]


def test_signs_make_positive_gains_act_the_right_way() -> None:
    """Nudging the input in the direction of the initial error moves the output towards
    the reference (a few Euler steps later): positive PID gains have the right sign."""
    for name in ALL_CASES:
        case = metatune.get_case(name)
        trim = np.array(case.trim, dtype=float)
        e = case.reference - case.x0[case.output]
        nudged = trim.copy()
        nudged[case.input] += 0.01 * np.sign(e)
        plant = metatune.get_plant(case.plant)
        y0, y1 = _euler_output(case, plant, trim), _euler_output(case, plant, nudged)
        assert np.sign(y1 - y0) == np.sign(e) != 0, name


def _euler_output(case: Case, plant: metatune.Plant, u: np.ndarray) -> float:
    x, p = np.array(case.x0, dtype=float), plant.parameters()
    for k in range(30):
        x = x + case.dt * np.array(plant.dynamics(k * case.dt, x, u, p))
    return float(x[case.output])


@pytest.mark.parametrize("name", sorted(registry().cases))
def test_backends_agree(name: str) -> None:
    case = metatune.get_case(name)
    n = 24 if case.n_steps > 5000 else 200
    gains = random_gains(n, seed=sum(map(ord, name)))
    fast = evaluate(case, gains, backend="numba").values
    ref = evaluate(case, gains, backend="numpy").values
    assert case.plant not in _numba.FALLBACK_REASONS
    assert fast.shape == ref.shape == (n, 7)
    assert not np.isnan(fast[:, :4]).any()
    assert np.array_equal(fast[:, 6], ref[:, 6])  # diverged flags
    assert np.array_equal(fast[:, 1], ref[:, 1])  # settling: a grid time, must be identical
    if case.plant not in NOT_BIT_EXACT:
        assert np.array_equal(fast, ref, equal_nan=True)
        return
    assert np.array_equal(fast[:, 4], ref[:, 4], equal_nan=True)  # rise time: grid times
    ok = fast[:, 6] == 0
    assert ok.any()
    for col in (0, 2, 3):
        np.testing.assert_allclose(fast[ok, col], ref[ok, col], rtol=1e-12, atol=0)
    # steady-state error = |mean(y) - r|: the rounding of y is relative to |r|, not to it
    np.testing.assert_allclose(fast[ok, 5], ref[ok, 5], rtol=0,
                               atol=1e-12 * max(1.0, abs(case.reference)))
    assert np.array_equal(fast[~ok], ref[~ok])


@pytest.mark.parametrize(("name", "gains"), KNOWN_PASSING)
@pytest.mark.parametrize("backend", ["numba", "numpy"])
def test_known_passing_gains_pass(name: str, gains: tuple, backend: str) -> None:
    case = metatune.get_case(name)
    values = evaluate(case, np.array([gains]), backend=backend).values  # type: ignore[arg-type]
    assert values[0, 6] == 0
    assert success_score(values[:, :4], case.targets.as_tuple())[0] == 100.0


def test_auv_reproduces_the_paper() -> None:
    m = evaluate(metatune.get_case("auv"), (9.6, 0.02, 2.8)).row(0)
    assert m.mse == pytest.approx(0.0384, abs=5e-5)
    assert m.settling == pytest.approx(1.61, abs=1e-9)
    assert m.overshoot == pytest.approx(0.33, abs=0.01)
    assert m.effort == pytest.approx(0.0926, abs=5e-5)


def test_aircraft_is_only_just_feasible_inside_the_paper_box() -> None:
    """(190, 0.006, 50) sits on the settling target: 7.01 s against 7.0, one grid sample
    (case-studies.md says "settling 7.0 s"); the other three targets are met."""
    case = metatune.get_case("aircraft_pitch")
    values = evaluate(case, (190.0, 0.006, 50.0)).values
    assert values[0, 1] == pytest.approx(7.0, abs=0.015)
    assert (values[0, [0, 2, 3]] <= np.array(case.targets.as_tuple())[[0, 2, 3]]).all()


# ---------------------------------------------------------------- Case validation


def _auv_data(**changes: object) -> dict:
    return {**metatune.get_case("auv").model_dump(), **changes}


def _error(data: dict) -> str:
    with pytest.raises(ValidationError) as info:
        Case.model_validate(data, context={"plant": metatune.get_plant("auv")})
    return str(info.value)


def test_a_valid_case_validates_against_its_plant() -> None:
    case = Case.model_validate(_auv_data(), context={"plant": metatune.get_plant("auv")})
    assert case == metatune.get_case("auv")


@pytest.mark.parametrize(
    ("changes", "words"),
    [
        ({"x0": (0.0, 0.0)}, ["x0", "3 states"]),
        ({"trim": (0.0, 1.0)}, ["trim", "1 inputs"]),
        ({"limits": (0.5, -0.5)}, ["limits", "below"]),
        ({"limits": (0.5, 0.5)}, ["limits"]),
        ({"dt": 0.0}, ["dt", "greater than 0"]),
        ({"dt": -0.01}, ["dt"]),
        ({"horizon": 0.01}, ["horizon", "dt"]),
        ({"input": 1}, ["input = 1", "out of range"]),
        ({"output": 3}, ["output = 3", "out of range"]),
        ({"input": -1}, ["input"]),
        ({"targets": {"mse": 0.0, "settling": 2.0, "overshoot": 5.0, "effort": 0.1}},
         ["targets.mse", "greater than 0"]),
        ({"targets": {"mse": 0.1, "settling": -2.0, "overshoot": 5.0, "effort": 0.1}},
         ["targets.settling"]),
        ({"reference": math.nan}, ["reference", "finite"]),
        ({"x0": (0.0, math.inf, 0.0)}, ["x0.1", "finite"]),
        ({"dt": math.inf}, ["dt"]),
        ({"limits": (-math.inf, 0.5)}, ["limits.0", "finite"]),
        ({"params": {"mu1": math.nan}}, ["params.mu1", "finite"]),
        ({"params": {"nope": 1.0}}, ["params", "nope"]),
    ],
)
def test_case_validation_names_the_field(changes: dict, words: list[str]) -> None:
    message = _error(_auv_data(**changes))
    for word in words:
        assert word in message, (word, message)


def _avx512_features() -> list[str]:
    found = np.__config__.CONFIG.get("SIMD Extensions", {}).get("found", [])
    return [f for f in found if f.startswith(("X86_V4", "AVX512"))]


def test_exact_mode_makes_every_plant_bit_exact() -> None:
    """With numpy's AVX-512 loops switched off (NPY_DISABLE_CPU_FEATURES), numpy's exp and
    pow are libm's, and the backends agree to the last bit on every plant."""
    script = (
        "import numpy as np, metatune\n"
        "from metatune.sim import evaluate\n"
        "for name in ('cstr', 'aircraft_pitch'):\n"
        "    case = metatune.get_case(name)\n"
        "    g = np.random.default_rng(5).uniform([0, 0, 0], [200, 50, 50], size=(16, 3))\n"
        "    a = evaluate(case, g, backend='numba').values\n"
        "    b = evaluate(case, g, backend='numpy').values\n"
        "    print(name, np.array_equal(a, b, equal_nan=True))\n"
    )
    env = {**os.environ, "NPY_DISABLE_CPU_FEATURES": " ".join(_avx512_features())}
    out = subprocess.run([sys.executable, "-c", script], env=env, capture_output=True,
                         text=True, check=True).stdout.split()
    assert out == ["cstr", "True", "aircraft_pitch", "True"]
