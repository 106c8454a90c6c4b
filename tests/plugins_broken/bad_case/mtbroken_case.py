"""A plugin whose case study does not fit its plant (x0 has the wrong length)."""

from metatune.plant import Plant
from metatune.plugins import hookimpl


def dynamics(t, x, u, p):
    return (x[1], u[0] - p.c * x[1])


@hookimpl
def metatune_plants():
    return [Plant(name="broken_cart", dynamics=dynamics, states=("x", "v"), inputs=("f",),
                  params={"c": 0.5})]


@hookimpl
def metatune_cases():
    return [{"name": "broken_cart", "plant": "broken_cart", "input": 0, "output": 0,
             "reference": 1.0, "x0": [0.0], "trim": [0.0], "limits": [-1.0, 1.0],
             "dt": 0.01, "horizon": 5.0,
             "targets": {"mse": 0.1, "settling": 1.0, "overshoot": 5.0, "effort": 0.5}}]
