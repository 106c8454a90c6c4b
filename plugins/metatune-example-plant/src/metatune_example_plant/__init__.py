"""metatune-example-plant: a two-tank level system, packaged as a third party would.

This distribution is a template for your own plant package. It adds one plant
(`two_tank`) and one case study (`two_tank_level`) to metatune through the `metatune`
entry-point group (see this directory's pyproject.toml); nothing in metatune names it.

The plant: two tanks stacked in a column. A pump fills the upper tank, which drains
through an orifice into the lower tank, which drains through its own orifice.
Torricelli's law makes both outflows proportional to the square root of the level:

    A1 h1' = k_pump V - a1 sqrt(2 g h1)
    A2 h2' = a1 sqrt(2 g h1) - a2 sqrt(2 g h2)

States x = [h1, h2] (cm), input u = [V] (pump volts, 0..22 V: a pump only pushes).
Parameters are those of a laboratory coupled-tank rig (cm, s).
"""

from __future__ import annotations

import numpy as np

from metatune import Case, Plant, Targets, clip
from metatune.plugins import hookimpl

__version__ = "0.1.0"


def dynamics(t, x, u, p):  # type: ignore[no-untyped-def]
    # Levels cannot go below the orifice; clip keeps sqrt real when a forward-Euler
    # step overshoots an empty tank (clip compiles under numba as a scalar branch).
    h1 = clip(x[0], 0.0, p.height)
    h2 = clip(x[1], 0.0, p.height)
    q12 = p.a1 * np.sqrt(2.0 * p.g * h1)
    q2 = p.a2 * np.sqrt(2.0 * p.g * h2)
    return ((p.k_pump * u[0] - q12) / p.A1, (q12 - q2) / p.A2)


PARAMS = {
    "A1": 15.518,  # tank cross-sections, cm^2
    "A2": 15.518,
    "a1": 0.178,  # orifice areas, cm^2
    "a2": 0.178,
    "k_pump": 3.3,  # pump flow per volt, cm^3/s/V
    "g": 981.0,  # cm/s^2
    "height": 30.0,  # tank height, cm
}

PLANT = Plant(
    name="two_tank",
    dynamics=dynamics,
    states=("h1", "h2"),
    inputs=("pump_voltage",),
    params=PARAMS,
    description="Two cascaded tanks with square-root (Torricelli) outflows and a one-way pump.",
)


def equilibrium(level: float, p: dict[str, float] = PARAMS) -> tuple[tuple[float, float], float]:
    """States and pump voltage that hold the lower tank at `level` cm."""
    q = p["a2"] * np.sqrt(2.0 * p["g"] * level)
    h1 = (q / p["a1"]) ** 2 / (2.0 * p["g"])
    return (float(h1), float(level)), float(q / p["k_pump"])


_X0, _TRIM = equilibrium(10.0)

CASES = [
    Case(
        name="two_tank_level",
        plant="two_tank",
        input=0,
        output=1,
        reference=15.0,
        x0=_X0,
        trim=(_TRIM,),
        limits=(0.0, 22.0),
        dt=0.05,
        horizon=100.0,
        targets=Targets(mse=1.2, settling=15.0, overshoot=2.0, effort=0.45),
        description="Raise the lower tank from 10 cm to 15 cm with the pump; the pump "
        "cannot run backwards, so overshoot can only drain away through the orifices.",
        objective="Reach the new level quickly without overshoot, with little pump effort.",
    )
]


@hookimpl
def metatune_plants() -> list[Plant]:
    return [PLANT]


@hookimpl
def metatune_cases() -> list[Case]:
    return list(CASES)
