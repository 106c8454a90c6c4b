"""A plugin whose metatune_plants() returns a dict instead of a metatune.Plant."""

from metatune.plugins import hookimpl


def dynamics(t, x, u, p):
    return (u[0],)


@hookimpl
def metatune_plants():
    return [{"name": "broken_plant", "dynamics": dynamics, "states": ("x",)}]
