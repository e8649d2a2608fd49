"""What the world is: geometry primitives, the scene families and YAML scene files.

The public names are imported on first use (:mod:`slamfd.core.lazy`): ``import scenes.commands`` (the
``slamfd`` command line) loads neither numpy nor shapely, and ``from scenes import make_scene`` works as
before.
"""

from slamfd.core.errors import SceneError, SlamfdError
from slamfd.core.lazy import lazy_exports

__all__ = [
    "FAMILIES",
    "Box",
    "Circle",
    "Disc",
    "LineTrajectory",
    "Polygon",
    "Polyline",
    "Scene",
    "SceneError",
    "SlamfdError",
    "Volume",
    "WaypointTrajectory",
    "dump_scene",
    "load_scene",
    "make_scene",
    "scene_from_dict",
    "scene_to_dict",
    "section_at",
    "semantic_label",
]

lazy_exports(
    __name__,
    {
        **dict.fromkeys(
            ("Box", "Circle", "Disc", "LineTrajectory", "Polygon", "Polyline", "Scene", "Volume"), ".model"
        ),
        "WaypointTrajectory": ".model",
        **dict.fromkeys(("FAMILIES", "make_scene", "section_at", "semantic_label"), ".registry"),
        **dict.fromkeys(("dump_scene", "load_scene", "scene_from_dict", "scene_to_dict"), ".yamlio"),
    },
)
