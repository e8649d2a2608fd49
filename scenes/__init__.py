"""What the world is: geometry primitives, the scene families and YAML scene files."""

from .errors import SceneError, SlamfdError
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

__all__ = [
    "Box", "Circle", "Disc", "LineTrajectory", "Polygon", "Polyline", "Scene", "SceneError",
    "SlamfdError", "Volume", "WaypointTrajectory",
]
