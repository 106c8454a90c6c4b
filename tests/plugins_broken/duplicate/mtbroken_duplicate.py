"""A plugin that registers a plant under a name metatune already uses ("auv")."""

from metatune.plant import Plant
from metatune.plants import auv
from metatune.plugins import hookimpl


@hookimpl
def metatune_plants():
    return [Plant(name="auv", dynamics=auv.dynamics, states=("q", "theta", "z"),
                  inputs=("delta_s",), params=auv.PLANT.params)]
