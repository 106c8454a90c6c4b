"""DC motor speed control (Ogata, "Modern Control Engineering"), armature-voltage input.

State x = [omega shaft speed rad/s, i armature current A]; input u = [V armature voltage].
J omegadot = Kt i - b omega;  L idot = -R i - Ke omega + V.
J = 0.01 kg m^2, b = 0.001 N m s, Kt = 0.1 N m/A, Ke = 0.1 V s, R = 1 ohm, L = 0.01 H.
Parameters from the GA-Agent authors' case-study file (case-studies.md, B.5).
"""

from __future__ import annotations

import numpy as np  # noqa: F401  (part of the plant contract; unused by this linear plant)

from metatune.case import Case, Targets
from metatune.plant import Plant


def dynamics(t, x, u, p):  # type: ignore[no-untyped-def]
    omega, i = x[0], x[1]
    omegadot = (p.Kt * i - p.b * omega) / p.J
    idot = (-p.R * i - p.Ke * omega + u[0]) / p.L
    return (omegadot, idot)


PLANT = Plant(
    name="dc_motor",
    dynamics=dynamics,
    states=("omega", "i"),
    inputs=("V",),
    params={"J": 0.01, "b": 0.001, "Kt": 0.1, "Ke": 0.1, "R": 1.0, "L": 0.01},
    description="DC motor, shaft speed through the armature voltage (Ogata).",
)

CASES = [
    Case(
        name="dc_motor",
        plant="dc_motor",
        input=0,
        output=0,
        reference=1.0,
        x0=(0.0, 0.0),
        trim=(0.0,),
        limits=(-24.0, 24.0),
        dt=0.01,
        horizon=20.0,
        targets=Targets(mse=0.05, settling=2.0, overshoot=5.0, effort=0.1),
        description="DC motor speed step through the armature voltage (Ogata). "
        "Deviation from the paper: reference r = 1 rad/s (the authors' file) instead of the "
        "paper's r = 10, at which MSE cannot go below 0.0964 and the 0.05 target is "
        "infeasible. Targets as in the paper.",
        objective="Bring the shaft speed to 1 rad/s within 2 s, overshoot under 5%, "
        "with little voltage; large Kd makes the voltage chatter.",
    )
]
