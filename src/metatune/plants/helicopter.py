"""Quanser 2-DoF helicopter (Luo, Wu & Huang 2017), pitch and yaw from two rotors.

State x = [theta pitch rad, psi yaw rad, thetadot, psidot]; input u = [front V, rear V].
J_Tp thetaddot = K_pp u1 + K_py u2 - B_p thetadot - m g l_cm sin(theta)
J_Ty psiddot   = K_yp u1 + K_yy u2 - B_y psidot
J_Tp = J_p + m l_cm^2,  J_Ty = J_y + m l_cm^2.
m = 1.3872 kg, g = 9.81, B_p = 0.8, B_y = 0.318, K_pp = 0.2040, K_yy = 0.0720,
K_py = 0.0068, K_yp = 0.0219, J_p = 0.0178, J_y = 0.0084, l_cm = 0.186 m.
Parameters from the GA-Agent authors' case-study file (case-studies.md, B.7 and B.9).
"""

from __future__ import annotations

import numpy as np

from metatune.case import Case, Targets
from metatune.plant import Plant


def dynamics(t, x, u, p):  # type: ignore[no-untyped-def]
    theta, thetadot, psidot = x[0], x[2], x[3]
    j_tp = p.J_p + p.m * p.l_cm * p.l_cm
    j_ty = p.J_y + p.m * p.l_cm * p.l_cm
    thetaddot = (p.K_pp * u[0] + p.K_py * u[1] - p.B_p * thetadot
                 - p.m * p.g * p.l_cm * np.sin(theta)) / j_tp
    psiddot = (p.K_yp * u[0] + p.K_yy * u[1] - p.B_y * psidot) / j_ty
    return (thetadot, psidot, thetaddot, psiddot)


PLANT = Plant(
    name="helicopter",
    dynamics=dynamics,
    states=("theta", "psi", "thetadot", "psidot"),
    inputs=("front", "rear"),
    params={"m": 1.3872, "g": 9.81, "B_p": 0.8, "B_y": 0.318, "K_pp": 0.2040,
            "K_yy": 0.0720, "K_py": 0.0068, "K_yp": 0.0219, "J_p": 0.0178, "J_y": 0.0084,
            "l_cm": 0.186},
    description="Quanser 2-DoF helicopter, pitch and yaw driven by front and rear rotor "
    "voltages (Luo, Wu & Huang 2017).",
)

_COMMON = dict(
    plant="helicopter",
    reference=0.1,
    x0=(0.0, 0.0, 0.0, 0.0),
    trim=(0.0, 0.0),
    limits=(-24.0, 24.0),
    dt=0.01,
    horizon=10.0,
    targets=Targets(mse=0.001, settling=1.0, overshoot=1.0, effort=0.1),
)

CASES = [
    Case(
        name="helicopter_yaw",
        input=1,
        output=1,
        description="2-DoF helicopter: yaw step of 0.1 rad through the rear rotor voltage, "
        "front rotor at 0 V (Luo, Wu & Huang 2017). As in the paper.",
        objective="Turn to 0.1 rad yaw within 1 s with under 1% overshoot and little rear "
        "rotor voltage.",
        **_COMMON,  # type: ignore[arg-type]
    ),
    Case(
        name="helicopter_pitch",
        input=0,
        output=0,
        description="2-DoF helicopter: pitch step of 0.1 rad through the front rotor voltage, "
        "rear rotor at 0 V (the paper's tenth case study). As in the paper.",
        objective="Pitch up to 0.1 rad within 1 s with under 1% overshoot and little front "
        "rotor voltage, against gravity.",
        **_COMMON,  # type: ignore[arg-type]
    ),
]
