"""How five IBEO Lux sensors see a scene, and how labeled datasets are made.

``from simulator import simulate``: see :func:`simulator.simulate.simulate` and :class:`Frame`.
"""

from scenes.rig import Rig
from scenes.sensor import LuxConfig

from .simulate import Frame, Simulator, frame_rng, simulate

__all__ = ["Frame", "LuxConfig", "Rig", "Simulator", "frame_rng", "simulate"]
