"""Ball and beam (Ahmad 2023), beam angle as the input, ball rolling without slipping.

State x = [r ball position m, rdot ball velocity m/s]; input u = [alpha beam angle rad].
rdot = v;  vdot = (5/7) g sin(alpha), g = 9.8 m/s^2 (solid ball, rotational inertia 2/5 m R^2).
Parameters from the GA-Agent authors' case-study file (case-studies.md, B.3).
"""

from __future__ import annotations

import numpy as np

from metatune.case import Case, Targets
from metatune.plant import Plant


def dynamics(t, x, u, p):  # type: ignore[no-untyped-def]
    return (x[1], (5.0 / 7.0) * p.g * np.sin(u[0]))


PLANT = Plant(
    name="ball_beam",
    dynamics=dynamics,
    states=("r", "rdot"),
    inputs=("alpha",),
    params={"g": 9.8},
    description="Ball and beam, ball position through the beam angle (Ahmad 2023).",
)

CASES = [
    Case(
        name="ball_beam",
        plant="ball_beam",
        input=0,
        output=0,
        reference=0.0,
        x0=(1.0, 0.0),
        trim=(0.0,),
        limits=(-0.5, 0.5),
        dt=0.01,
        horizon=20.0,
        targets=Targets(mse=0.05, settling=1.0, overshoot=1.0, effort=0.1),
        description="Ball and beam: bring the ball from 1 m back to the centre with the beam "
        "angle limited to +-0.5 rad (Ahmad 2023). As in the paper. Tight: the physical "
        "minimum settling time is about 0.95 s.",
        objective="Return the ball to r = 0 within 1 s with under 1% overshoot and small "
        "beam angles.",
    )
]
