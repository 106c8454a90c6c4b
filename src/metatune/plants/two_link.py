"""Two-link planar manipulator (Spong, Hutchinson & Vidyasagar), joint torques as inputs.

State x = [th1, th2, th1dot, th2dot] (angles from the downward vertical, rad);
input u = [tau1, tau2] (N m).
M(q) qddot + C(q, qdot) qdot + G(q) + B qdot = tau, solved for qddot in closed form:
M11 = m1 Lc1^2 + m2 (L1^2 + Lc2^2 + 2 L1 Lc2 cos th2) + I1 + I2
M12 = M21 = m2 (Lc2^2 + L1 Lc2 cos th2) + I2;  M22 = m2 Lc2^2 + I2
h = -m2 L1 Lc2 sin th2;  C = [[h th2dot, h (th1dot + th2dot)], [-h th1dot, 0]]
G1 = (m1 Lc1 + m2 L1) g sin th1 + m2 g Lc2 sin(th1 + th2);  G2 = m2 g Lc2 sin(th1 + th2)
B = diag(b1, b2).
m1 = 1.0 kg, m2 = 0.8 kg, L1 = 0.5 m, Lc1 = 0.25 m, Lc2 = 0.2 m, I1 = 0.02 kg m^2,
I2 = 0.01 kg m^2, g = 9.81 m/s^2, b1 = b2 = 0.1 N m s.
Parameters from the GA-Agent authors' case-study file (case-studies.md, B.8 and B.10).
"""

from __future__ import annotations

import numpy as np

from metatune.case import Case, Targets
from metatune.plant import Plant


def dynamics(t, x, u, p):  # type: ignore[no-untyped-def]
    th1, th2, w1, w2 = x[0], x[1], x[2], x[3]
    c2 = np.cos(th2)
    s2 = np.sin(th2)
    m11 = (p.m1 * p.Lc1 * p.Lc1 + p.m2 * (p.L1 * p.L1 + p.Lc2 * p.Lc2 + 2.0 * p.L1 * p.Lc2 * c2)
           + p.I1 + p.I2)
    m12 = p.m2 * (p.Lc2 * p.Lc2 + p.L1 * p.Lc2 * c2) + p.I2
    m22 = p.m2 * p.Lc2 * p.Lc2 + p.I2
    h = -p.m2 * p.L1 * p.Lc2 * s2
    s12 = np.sin(th1 + th2)
    g2 = p.m2 * p.g * p.Lc2 * s12
    g1 = (p.m1 * p.Lc1 + p.m2 * p.L1) * p.g * np.sin(th1) + g2
    # right-hand side tau - C qdot - G - B qdot
    rhs1 = u[0] - (h * w2 * w1 + h * (w1 + w2) * w2) - g1 - p.b1 * w1
    rhs2 = u[1] - (-h * w1 * w1) - g2 - p.b2 * w2
    # M is symmetric positive definite: qddot = M^-1 rhs by Cramer's rule
    det = m11 * m22 - m12 * m12
    a1 = (m22 * rhs1 - m12 * rhs2) / det
    a2 = (m11 * rhs2 - m12 * rhs1) / det
    return (w1, w2, a1, a2)


PLANT = Plant(
    name="two_link",
    dynamics=dynamics,
    states=("th1", "th2", "th1dot", "th2dot"),
    inputs=("tau1", "tau2"),
    params={"m1": 1.0, "m2": 0.8, "L1": 0.5, "Lc1": 0.25, "Lc2": 0.2, "I1": 0.02,
            "I2": 0.01, "g": 9.81, "b1": 0.1, "b2": 0.1},
    description="Two-link planar manipulator hanging under gravity, joint torques as inputs "
    "(Spong, Hutchinson & Vidyasagar).",
)

_COMMON = dict(
    plant="two_link",
    reference=0.0,
    trim=(0.0, 0.0),
    limits=(-1.0, 1.0),
    dt=0.01,
    horizon=20.0,
    targets=Targets(mse=0.01, settling=1.0, overshoot=1.0, effort=0.5),
)

CASES = [
    Case(
        name="two_link_theta1",
        input=0,
        output=0,
        x0=(0.1, 0.0, 0.0, 0.0),
        description="Two-link manipulator: regulate joint 1 from 0.1 rad back to 0 with "
        "tau1 (limited to +-1 N m), tau2 held at 0 (Spong et al.). As in the paper.",
        objective="Bring joint 1 to 0 within 1 s; overshoot under 1% is the binding target.",
        **_COMMON,  # type: ignore[arg-type]
    ),
    Case(
        name="two_link_theta2",
        input=1,
        output=1,
        x0=(0.0, 0.1, 0.0, 0.0),
        description="Two-link manipulator: regulate joint 2 from 0.1 rad back to 0 with "
        "tau2 (limited to +-1 N m), tau1 held at 0 (Spong et al.). As in the paper.",
        objective="Bring joint 2 to 0 within 1 s with under 1% overshoot, while joint 1 "
        "swings freely.",
        **_COMMON,  # type: ignore[arg-type]
    ),
]
