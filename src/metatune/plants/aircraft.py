"""Transport aircraft, longitudinal dynamics (Stevens, Lewis & Johnson, "Aircraft Control
and Simulation", model "transp"), pitch attitude through the elevator.

State x = [V_T true airspeed ft/s, alpha angle of attack rad, theta pitch rad,
Q pitch rate rad/s, H altitude ft]; input u = [throttle 0..1, u2], where the physical
elevator deflection in degrees is delta_e = -u2 (the sign flip makes positive PID gains
act the right way).

Air data: TFAC = 1 - 0.703e-5 H; rho = 2.377e-3 TFAC^4.14 slug/ft^3; qbar = 0.5 rho V_T^2.
(The model's air temperature T_air = 519 TFAC, or 390 above 35,000 ft, only feeds the Mach
number, which these equations do not use, so it is not computed.)
THR = (TSTAT + V_T DTDV) max(throttle, 0); alpha_deg = 57.29578 alpha; gamma = theta - alpha
CL = CLO + CLA alpha_deg
CM = DCMG + CMO + CMA alpha_deg + CMDE delta_e + CL (XCG - 0.25)
CD = DCDG + CDO + CDCLS CL^2
V_Tdot   = (THR cos alpha - qbar S CD)/m - g sin gamma
alphadot = (-THR sin alpha - qbar S CL + m (V_T Q + g cos gamma)) / (m V_T + qbar S CLADOT)
thetadot = Q
Qdot     = (qbar S cbar (CM + 0.5 cbar (CMQ Q + CMADOT alphadot)/V_T) + THR ZE) / I_yy
Hdot     = V_T sin gamma
S = 2170 ft^2, cbar = 17.5 ft, m = 5.0e3 slug, I_yy = 4.1e6 slug ft^2, TSTAT = 6.0e4 lbf,
DTDV = -38.0 lbf s/ft, ZE = 2.0 ft, CDCLS = 0.042, CLA = 0.085 /deg, CMA = -0.022 /deg,
CMDE = -0.016 /deg, CMQ = -16.0, CMADOT = -6.0, CLADOT = 0, CLO = 0.20, CDO = 0.016,
CMO = 0.05, DCDG = DCMG = 0, XCG = 0.25, g = 32.17 ft/s^2.
Parameters from the GA-Agent authors' case-study file (case-studies.md, B.2).
"""

from __future__ import annotations

import numpy as np

from metatune.case import Case, Targets
from metatune.plant import Plant


def dynamics(t, x, u, p):  # type: ignore[no-untyped-def]
    vt, alpha, theta, q, h = x[0], x[1], x[2], x[3], x[4]
    delta_e = -u[1]
    tfac = 1.0 - 0.703e-5 * h
    rho = 2.377e-3 * tfac**4.14
    qbar = 0.5 * rho * vt * vt
    qs = qbar * p.S
    thr = (p.TSTAT + vt * p.DTDV) * np.maximum(u[0], 0.0)
    alpha_deg = 57.29578 * alpha
    gamma = theta - alpha
    cl = p.CLO + p.CLA * alpha_deg
    cm = p.DCMG + p.CMO + p.CMA * alpha_deg + p.CMDE * delta_e + cl * (p.XCG - 0.25)
    cd = p.DCDG + p.CDO + p.CDCLS * cl * cl
    salp, calp = np.sin(alpha), np.cos(alpha)
    sgam, cgam = np.sin(gamma), np.cos(gamma)
    vtdot = (thr * calp - qs * cd) / p.m - p.g * sgam
    alphadot = (-thr * salp - qs * cl + p.m * (vt * q + p.g * cgam)) / (p.m * vt + qs * p.CLADOT)
    qdot = (qs * p.cbar * (cm + 0.5 * p.cbar * (p.CMQ * q + p.CMADOT * alphadot) / vt)
            + thr * p.ZE) / p.I_yy
    hdot = vt * sgam
    return (vtdot, alphadot, q, qdot, hdot)


PLANT = Plant(
    name="aircraft",
    dynamics=dynamics,
    states=("V_T", "alpha", "theta", "Q", "H"),
    inputs=("throttle", "u2"),
    params={"S": 2170.0, "cbar": 17.5, "m": 5.0e3, "I_yy": 4.1e6, "TSTAT": 6.0e4,
            "DTDV": -38.0, "ZE": 2.0, "CDCLS": 0.042, "CLA": 0.085, "CMA": -0.022,
            "CMDE": -0.016, "CMQ": -16.0, "CMADOT": -6.0, "CLADOT": 0.0, "CLO": 0.20,
            "CDO": 0.016, "CMO": 0.05, "DCDG": 0.0, "DCMG": 0.0, "XCG": 0.25, "g": 32.17},
    description="Transport aircraft, longitudinal, elevator in degrees with delta_e = -u2 "
    "(Stevens, Lewis & Johnson, 'transp').",
)

CASES = [
    Case(
        name="aircraft_pitch",
        plant="aircraft",
        input=1,
        output=2,
        reference=0.0948,
        x0=(500.0, 0.0948, 0.0, 0.0, 30000.0),
        trim=(0.204, 4.1),
        limits=(-25.0, 25.0),
        dt=0.01,
        horizon=20.0,
        targets=Targets(mse=0.001, settling=7.0, overshoot=10.0, effort=0.25),
        description="Transport aircraft at 500 ft/s and 30,000 ft: bring the pitch attitude "
        "from 0 to 0.0948 rad (the trim angle of attack, so level flight) through the "
        "elevator, throttle held at 0.204 (Stevens, Lewis & Johnson). Deviation: horizon "
        "T = 20 s (the paper's table) instead of the 50 s of the authors' file. Needs high "
        "gains: inside Kp <= 200, Kd <= 50 it is only just feasible.",
        objective="Pitch up to 0.0948 rad within 7 s with under 10% overshoot and moderate "
        "elevator use.",
    )
]
