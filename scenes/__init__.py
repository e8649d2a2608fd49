"""What the world is: geometry primitives, the scene families and YAML scene files."""

from slamfd.core.errors import SceneError, SlamfdError

from .model import (
    Box,
    Circle,
    Disc,
    LineTrajectory,
    Polygon,
    Polyline,
    Scene,
    Volume,
    WaypointTrajectory,
)
from .registry import FAMILIES, make_scene, section_at, semantic_label
from .yamlio import dump_scene, load_scene, scene_from_dict, scene_to_dict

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
