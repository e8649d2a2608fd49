"""The nine scene families of the paper's Figure 1 and four indoor ones (:mod:`.indoor`), each a generator
``family(rng, **params) -> Scene``.

Every parameter not given is drawn from ``rng``; the values used are stored in ``scene.params``. The
registry (:mod:`scenes.registry`) names them and adds their semantic labels.
"""

from ._base import CLEARANCE, FRAME_DT, MARGIN, SENSOR_REACH, Param, ParamSpec
from .arcs import ARCS, concentric_arcs
from .indoor import (
    CORRIDOR,
    HALL,
    OFFICE,
    ROBOT_CLEARANCE,
    ROBOT_SCANNER_RANGE,
    ROBOT_SPEED,
    WAREHOUSE,
    corridor,
    hall,
    office,
    warehouse_aisles,
)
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
    "ARCS",
    "CLEARANCE",
    "CONVERGING",
    "CORRIDOR",
    "FRAME_DT",
    "HALL",
    "MARGIN",
    "MOBILE",
    "OFFICE",
    "PARALLEL",
    "POLES",
    "ROADSIDE",
    "ROBOT_CLEARANCE",
    "ROBOT_SCANNER_RANGE",
    "ROBOT_SPEED",
    "SENSOR_REACH",
    "TUNNEL",
    "URBAN",
    "VEGETATION",
    "WAREHOUSE",
    "Param",
    "ParamSpec",
    "concentric_arcs",
    "converging_roadsides",
    "corridor",
    "hall",
    "mobile_objects",
    "office",
    "parallel_walls",
    "repetitive_poles",
    "roadside",
    "tunnel",
    "urban",
    "vegetation",
    "warehouse_aisles",
]
