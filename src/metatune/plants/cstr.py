"""Exothermic continuous stirred-tank reactor, dimensionless (Esfandyari, Fanaei & Zohreie
2013), coolant flow as the input.

State x = [x1 concentration, x2 reactor temperature, x3 jacket temperature] (dimensionless);
input u = [u] with coolant flow qc = -u (so positive PID gains act with the right sign).
k = exp(x2 / (1 + x2/gamma))
x1dot = q (x1f - x1) - phi x1 k
x2dot = q (x2f - x2) - delta (x2 - x3) + beta phi x1 k
x3dot = delta1 (qc (x3f - x3) + delta delta2 (x2 - x3))
phi = 0.072, beta = 8.0, delta = 0.3, gamma = 20.0, q = 1.0, delta1 = 10.0, delta2 = 1.0,
x1f = 1.0, x2f = 0.0, x3f = -1.0.
Parameters from the GA-Agent authors' case-study file (case-studies.md, B.4).
"""

from __future__ import annotations

import numpy as np

from metatune.case import Case, Targets
from metatune.plant import Plant


def dynamics(t, x, u, p):  # type: ignore[no-untyped-def]
    x1, x2, x3 = x[0], x[1], x[2]
    qc = -u[0]
    k = np.exp(x2 / (1.0 + x2 / p.gamma))
    reaction = p.phi * x1 * k
    x1dot = p.q * (p.x1f - x1) - reaction
    x2dot = p.q * (p.x2f - x2) - p.delta * (x2 - x3) + p.beta * reaction
    x3dot = p.delta1 * (qc * (p.x3f - x3) + p.delta * p.delta2 * (x2 - x3))
    return (x1dot, x2dot, x3dot)


PLANT = Plant(
    name="cstr",
    dynamics=dynamics,
    states=("x1", "x2", "x3"),
    inputs=("u",),
    params={"phi": 0.072, "beta": 8.0, "delta": 0.3, "gamma": 20.0, "q": 1.0,
            "delta1": 10.0, "delta2": 1.0, "x1f": 1.0, "x2f": 0.0, "x3f": -1.0},
    description="Exothermic CSTR with cooling jacket, dimensionless; coolant flow qc = -u "
    "(Esfandyari, Fanaei & Zohreie 2013).",
)

CASES = [
    Case(
        name="cstr",
        plant="cstr",
        input=0,
        output=1,
        reference=7.0,
        x0=(0.0813, 6.7674, 4.8256),
        trim=(-0.1,),
        limits=(-3.0, 0.0),
        dt=0.001,
        horizon=10.0,
        targets=Targets(mse=0.01, settling=1.0, overshoot=1.0, effort=0.1),
        description="CSTR reactor temperature step to x2 = 7.0 through the coolant flow "
        "qc = -u in [0, 3] (Esfandyari, Fanaei & Zohreie 2013). Deviation from the paper: "
        "the paper gives r = 7.0 and the targets but no initial state, and from the authors' "
        "start x2 = 4.5 the targets are unreachable, so the run starts at the "
        "high-temperature steady state for qc = 0.1, x0 = [0.0813, 6.7674, 4.8256], "
        "trim u = -0.1.",
        objective="Raise the reactor temperature from 6.77 to 7.0 within 1 s with under 1% "
        "overshoot and little coolant flow.",
    ),
    Case(
        name="cstr_r5",
        plant="cstr",
        input=0,
        output=1,
        reference=5.0,
        x0=(0.2028, 4.5, 0.2083),
        trim=(-0.9782,),
        limits=(-3.0, 0.0),
        dt=0.001,
        horizon=10.0,
        targets=Targets(mse=0.02, settling=0.75, overshoot=10.0, effort=0.4),
        description="CSTR, the GA-Agent authors' own variant: reactor temperature from "
        "x2 = 4.5 to 5.0 through the coolant flow qc = -u in [0, 3], starting at "
        "x0 = [0.2028, 4.5, 0.2083] with trim u = -0.9782, with the authors' targets. "
        "Not one of the paper's ten case studies.",
        objective="Raise the reactor temperature from 4.5 to 5.0 within 0.75 s with under 10% "
        "overshoot.",
    ),
]
