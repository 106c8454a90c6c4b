"""AUV depth control (Vahid & Javanmard 2016), linearised pitch-depth dynamics.

State x = [q pitch rate, theta pitch, z depth]; input u = [delta_s stern plane].
(I_y - M_qdot) qdot = -(M_q q + M_theta theta + M_ds delta_s); thetadot = q; zdot = mu1 theta.
Parameters from the GA-Agent authors' case-study file (case-studies.md, B.1).
"""

from __future__ import annotations

import numpy as np  # noqa: F401  (part of the plant contract; unused by this linear plant)

from metatune.case import Case, Targets
from metatune.plant import Plant


def dynamics(t, x, u, p):  # type: ignore[no-untyped-def]
    q, theta = x[0], x[1]
    qdot = -(p.M_q * q + p.M_theta * theta + p.M_ds * u[0]) / (p.I_y - p.M_qdot)
    return (qdot, q, p.mu1 * theta)


PLANT = Plant(
    name="auv",
    dynamics=dynamics,
    states=("q", "theta", "z"),
    inputs=("delta_s",),
    params={"I_y": 469.0, "M_qdot": -458.0, "M_q": 9826.2, "M_theta": 13719.6,
            "M_ds": -1575.9, "mu1": 20.0},
    description="Autonomous underwater vehicle, depth through the stern plane.",
)

CASES = [
    Case(
        name="auv",
        plant="auv",
        input=0,
        output=2,
        reference=1.0,
        x0=(0.0, 0.0, 0.0),
        trim=(0.0,),
        limits=(-0.5, 0.5),
        dt=0.01,
        horizon=20.0,
        targets=Targets(mse=0.1, settling=2.0, overshoot=5.0, effort=0.1),
        description="AUV depth step of 1 m through the stern plane (Vahid & Javanmard 2016). "
        "As in the paper.",
        objective="Reach 1 m depth quickly with little overshoot and small stern-plane effort.",
    )
]
