"""The nine scene families of the paper's Figure 1, each a generator ``family(rng, **params) -> Scene``.

Every parameter not given is drawn from ``rng``; the values used are stored in ``scene.params``. The
registry (:mod:`scenes.registry`) names them and adds their semantic labels.
"""

from ._base import CLEARANCE, FRAME_DT, MARGIN, SENSOR_REACH, Param, ParamSpec
from .arcs import ARCS, concentric_arcs
from .poles import POLES, repetitive_poles
from .roads import (
    CONVERGING,
    PARALLEL,
    ROADSIDE,
    TUNNEL,
    converging_roadsides,
    parallel_walls,
    roadside,
    tunnel,
)
from .traffic import MOBILE, mobile_objects
from .urban import URBAN, urban
from .vegetation import VEGETATION, vegetation

__all__ = [
    "ARCS", "CLEARANCE", "CONVERGING", "FRAME_DT", "MARGIN", "MOBILE", "PARALLEL", "POLES", "ROADSIDE",
    "SENSOR_REACH", "TUNNEL", "URBAN", "VEGETATION", "Param", "ParamSpec", "concentric_arcs",
    "converging_roadsides", "mobile_objects", "parallel_walls", "repetitive_poles", "roadside", "tunnel",
    "urban", "vegetation",
]
