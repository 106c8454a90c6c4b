"""A plant of your own, in your own module, registered at run time and tuned.

    python examples/custom_plant.py [--attempts 12]

The plant is a mass on a hardening (Duffing) spring, pushed by a force:

    m x'' = F - c x' - k x - k3 x^3

`dynamics` follows the plant contract (metatune.plant): it indexes `x` and `u`, reads
parameters from `p`, uses only `np.` functions and returns a tuple, so the same source runs
on the numpy backend (a whole population per step) and compiles with numba. No package,
no entry point: `metatune.register` adds this module's hook implementations to the
registry of the running process, which is all a notebook or a script needs.
"""

from __future__ import annotations

import argparse
import sys

import numpy as np

import metatune
from metatune import Case, Plant, Targets
from metatune.plugins import hookimpl


def dynamics(t, x, u, p):  # type: ignore[no-untyped-def]
    position, velocity = x[0], x[1]
    spring = p.k * position + p.k3 * position * position * position
    return (velocity, (u[0] - p.c * velocity - spring) / p.m)


PLANT = Plant(
    name="duffing_mass",
    dynamics=dynamics,
    states=("position", "velocity"),
    inputs=("force",),
    params={"m": 1.0, "c": 0.4, "k": 2.0, "k3": 5.0},
    description="A 1 kg mass on a hardening spring (k x + k3 x^3), pushed by a force.",
)

CASE = Case(
    name="duffing_step",
    plant="duffing_mass",
    input=0,
    output=0,
    reference=0.5,
    x0=(0.0, 0.0),
    trim=(0.0,),
    limits=(-10.0, 10.0),
    dt=0.01,
    horizon=10.0,
    targets=Targets(mse=0.02, settling=2.0, overshoot=5.0, effort=0.3),
    description="Move the mass 0.5 m against the hardening spring.",
)


@hookimpl
def metatune_plants() -> list[Plant]:
    return [PLANT]


@hookimpl
def metatune_cases() -> list[Case]:
    return [CASE]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--attempts", type=int, default=12, help="attempt budget")
    args = parser.parse_args()

    # This module is the plugin: register its hooks, then the plant and case have names.
    metatune.register(sys.modules[__name__], name="duffing_example")
    case = metatune.get_case("duffing_step")

    # Check the plant before tuning: one response, and the numba backend against numpy.
    from metatune import sim

    gains = np.array([[20.0, 5.0, 5.0]])
    fast, reference = sim.evaluate(case, gains), sim.evaluate(case, gains, backend="numpy")
    assert np.allclose(fast.values, reference.values, rtol=1e-12), "backends disagree"
    print(f"probe gains {gains[0].tolist()}: {fast.row(0)}")

    budget = metatune.Budget(max_attempts=args.attempts)
    result = metatune.tune(case, "rules", seed=0, budget=budget)
    print(f"{result.stop_reason} after {len(result.attempts)} attempt(s), {result.total_nfe} NFE: "
          f"score {result.best.score:.0f}/100, gains {result.gains}")


if __name__ == "__main__":
    main()
