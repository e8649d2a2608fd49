"""Concentric arcs: a roundabout or a curved tunnel, driven around at a constant radius.

Every return lies on a circle about one centre, so a rotation about that centre leaves the scan unchanged:
the pose is unobservable in that direction. The innermost ring is a solid island (a
:class:`~scenes.model.Circle` seen from outside); the outer rings are closed polylines seen from inside.
"""

from __future__ import annotations

import math

import numpy as np

from slamfd.core.errors import key_error

from ..model import Circle, Polyline, Scene, WaypointTrajectory
from ._base import CLEARANCE, FRAMES, ROUTE_TAIL, SPEED, Param, ParamSpec, route_length

#: Chord sagitta of the ring polylines and of the route's waypoints, metres.
ARC_TOLERANCE = 0.002


def _draw_radii(rng: np.random.Generator) -> list[float]:
    inner = math.exp(rng.uniform(math.log(6.0), math.log(120.0)))
    return [float(inner), float(inner + rng.uniform(6.0, 12.0))]


ARCS = ParamSpec(
    "concentric-arcs",
    (
        FRAMES,
        SPEED,
        Param(
            "radii",
            "increasing ring radii: the island, then the outer wall(s)",
            list,
            draw=_draw_radii,
            gt=0,
            unit="m",
            text="[logU(6, 120), +U(6, 12)]",
        ),
        Param(
            "drive",
            "where the vehicle drives between the first two rings, 0 = island, 1 = outer wall",
            low=0.35,
            high=0.65,
            gt=0,
            le=1,
        ),
        Param("clockwise", "drive clockwise (else counter-clockwise)", bool, p=0.3),
        Param("reflectivity", "remission of the rings", low=0.2, high=0.9, gt=0, le=1),
        Param("kind", "what the rings are", str, choices=("curb", "wall")),
    ),
)


def arc_step(radius: float, tolerance: float = ARC_TOLERANCE) -> float:
    """Longest chord on a circle of ``radius`` whose sagitta is at most ``tolerance`` (capped at 2 m)."""
    return min(2.0, math.sqrt(8.0 * tolerance * radius))


def ring(center, radius: float, a0: float = 0.0, a1: float = 2.0 * math.pi) -> np.ndarray:
    """Points (M, 2) on the circle from angle ``a0`` to ``a1``; for a full turn the last repeats the first."""
    n = max(16, math.ceil(abs(a1 - a0) * radius / arc_step(radius)))
    ang = np.linspace(a0, a1, n + 1)
    return np.column_stack([center[0] + radius * np.cos(ang), center[1] + radius * np.sin(ang)])


def _check_radii(p: dict) -> tuple[list[float], float]:
    radii = p["radii"]
    if len(radii) < 2 or any(b <= a for a, b in zip(radii, radii[1:], strict=False)):
        raise key_error("concentric-arcs", "params.radii", radii, "must be at least 2 increasing radii")
    drive = radii[0] + p["drive"] * (radii[1] - radii[0])
    if drive - radii[0] < CLEARANCE or radii[1] - drive < CLEARANCE:
        rings = f"radii {radii[0]:g}, {radii[1]:g}"
        raise key_error(
            "concentric-arcs",
            "params.drive",
            p["drive"],
            f"must keep the vehicle {CLEARANCE:g} m from both rings ({rings})",
        )
    return radii, drive


def concentric_arcs(rng: np.random.Generator, **params) -> Scene:
    """Drive around concentric rings (a roundabout, or a curved tunnel when the radii are large)."""
    p = ARCS.resolve(rng, params)
    radii, drive = _check_radii(p)
    p["drive_radius"] = drive
    turn = -1.0 if p["clockwise"] else 1.0
    # the vehicle starts at the origin heading +x, the centre on its inner side
    center = np.array([0.0, turn * drive])
    start = math.atan2(-center[1], -center[0])
    sweep = (route_length(p) + ROUTE_TAIL) / drive
    points = ring(center, drive, start, start + turn * sweep)
    static = [Circle(center, radii[0], p["reflectivity"], p["kind"])]
    static += [Polyline(ring(center, r), p["reflectivity"], p["kind"]) for r in radii[1:]]
    return Scene(
        name="concentric-arcs",
        static=tuple(static),
        trajectory=WaypointTrajectory(points, speed=p["speed"], frames=p["frames"]),
        family="concentric-arcs",
        params=p,
    )
