"""How five IBEO Lux sensors see a scene, and how labeled datasets are made.

``from simulator import simulate``: see :func:`simulator.simulate.simulate` and :class:`Frame`. The public
names are imported on first use (:mod:`slamfd.core.lazy`): ``import simulator.commands`` or the pytest
plugin load no numba.
"""

from slamfd.core.lazy import lazy_exports

__all__ = ["Frame", "LuxConfig", "Rig", "Simulator", "frame_rng", "simulate"]

lazy_exports(
    __name__,
    {
        "Rig": "scenes.rig",
        "LuxConfig": "scenes.sensor",
        **dict.fromkeys(("Frame", "Simulator", "frame_rng", "simulate"), ".simulate"),
    },
)
