"""Torque-driven simple pendulum (Tedrake, "Underactuated Robotics"), swing-up and hold.

State x = [theta rad (0 = hanging down), thetadot rad/s]; input u = [torque N m].
m l^2 thetaddot = u - m g l sin(theta) - b thetadot.
m = 0.1 kg, l = 0.5 m, b = 0.1 N m s, g = 9.81 m/s^2.
Parameters from the GA-Agent authors' case-study file (case-studies.md, B.6).
"""

from __future__ import annotations

import numpy as np

from metatune.case import Case, Targets
from metatune.plant import Plant


def dynamics(t, x, u, p):  # type: ignore[no-untyped-def]
    theta, omega = x[0], x[1]
    alpha = (u[0] - p.m * p.g * p.l * np.sin(theta) - p.b * omega) / (p.m * p.l * p.l)
    return (omega, alpha)


PLANT = Plant(
    name="inverted_pendulum",
    dynamics=dynamics,
    states=("theta", "thetadot"),
    inputs=("torque",),
    params={"m": 0.1, "l": 0.5, "b": 0.1, "g": 9.81},
    description="Torque-driven pendulum, angle from hanging down (Tedrake).",
)

CASES = [
    Case(
        name="inverted_pendulum",
        plant="inverted_pendulum",
        input=0,
        output=0,
        reference=float(np.pi),
        x0=(0.0, 0.0),
        trim=(0.0,),
        limits=(-1.0, 1.0),
        dt=0.01,
        horizon=20.0,
        targets=Targets(mse=0.2, settling=1.0, overshoot=5.0, effort=0.1),
        description="Pendulum swing-up from hanging (theta = 0) to upright (theta = pi) and "
        "hold, torque limited to +-1 N m (Tedrake). As in the paper.",
        objective="Swing up to pi within 1 s, overshoot under 5%, and hold it upright with "
        "little torque.",
    )
]
