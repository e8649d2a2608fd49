"""Urban: a main street through city blocks, with building corners, junctions, car parks, trees and poles.

Everything here is salient: corners and short facades fix the pose in every direction. The street is
straight along ``x``; cross streets cut it every block, and ``rows`` rows of blocks stand on each side.
"""

from __future__ import annotations

import math

import numpy as np

from ..model import Circle, Disc, Polygon, Scene
from ._base import CLEARANCE, FRAMES, SPEED, Param, ParamSpec, Parts, rectangle, straight_scene

URBAN = ParamSpec(
    "urban",
    (
        FRAMES,
        SPEED,
        Param(
            "street_width",
            "facade to facade width of the main street",
            low=14.0,
            high=24.0,
            gt=2 * CLEARANCE,
            unit="m",
        ),
        Param("sidewalk", "sidewalk width", low=2.0, high=3.5, ge=0, unit="m"),
        Param(
            "block_length", "mean length of a block along the street", low=40.0, high=100.0, gt=5, unit="m"
        ),
        Param("block_depth", "mean depth of a block", low=25.0, high=60.0, gt=5, unit="m"),
        Param("cross_width", "mean width of the cross streets", low=10.0, high=18.0, gt=0, unit="m"),
        Param("rows", "rows of blocks on each side", int, low=1, high=3, ge=1, le=6),
        Param(
            "blocks",
            "blocks along the street, per side and row (auto: enough to fill the view)",
            int,
            default=None,
            ge=1,
        ),
        Param("carpark_fraction", "share of blocks that are car parks", low=0.0, high=0.35, ge=0, le=1),
        Param("parked_fraction", "share of kerb slots with a parked car", low=0.2, high=0.9, ge=0, le=1),
        Param("tree_spacing", "distance between street trees", low=8.0, high=20.0, gt=0, unit="m"),
        Param("pedestrians", "pedestrians walking on the sidewalks, per 100 m of street", default=0.0, ge=0),
    ),
)

_CAR = (4.5, 1.9)
_SLOT = 6.0  # kerb parking slot length


def _blocks(rng: np.random.Generator, p: dict, x0: float, x1: float) -> list[tuple[float, float]]:
    """[a, b] along x of every block of a row: cross streets between them."""
    if p["blocks"] is not None:
        n = p["blocks"]
        total = n * (p["block_length"] + p["cross_width"])
        x = 0.5 * (x0 + x1) - total / 2.0
    else:
        n, x = math.inf, x0 - rng.uniform(0.0, p["block_length"])
    out = []
    while len(out) < n and (p["blocks"] is not None or x < x1):
        length = p["block_length"] * rng.uniform(0.8, 1.2)
        out.append((x, x + length))
        x += length + p["cross_width"] * rng.uniform(0.8, 1.2)
    return out


def _building(rng: np.random.Generator, xa: float, xb: float, ya: float, yb: float) -> np.ndarray:
    """A footprint in [xa, xb] x [ya, yb] (ya nearer the street): a rectangle, an L, or a notched front."""
    shape = rng.random()
    w, h = xb - xa, yb - ya
    if shape < 0.45 or w < 8.0 or h < 8.0:
        return np.array([[xa, ya], [xb, ya], [xb, yb], [xa, yb]])
    if shape < 0.75:  # L: a corner cut away at the back
        cx, cy = xa + w * rng.uniform(0.3, 0.7), ya + h * rng.uniform(0.3, 0.7)
        if rng.random() < 0.5:
            return np.array([[xa, ya], [xb, ya], [xb, cy], [cx, cy], [cx, yb], [xa, yb]])
        return np.array([[xa, ya], [xb, ya], [xb, yb], [cx, yb], [cx, cy], [xa, cy]])
    # a recess in the front facade
    na, nb = sorted(rng.uniform(xa + 0.15 * w, xb - 0.15 * w, 2))
    if nb - na < 1.0:
        nb = na + 1.0
    depth = min(h * 0.4, rng.uniform(1.0, 4.0))
    return np.array(
        [[xa, ya], [na, ya], [na, ya + depth], [nb, ya + depth], [nb, ya], [xb, ya], [xb, yb], [xa, yb]]
    )


def _carpark(rng: np.random.Generator, xa: float, xb: float, ya: float, yb: float) -> list:
    """Rows of parked cars (nose to the aisle) and lamp posts, in [xa, xb] x [ya, yb]."""
    out = []
    y = ya + 1.0
    while y + _CAR[0] <= yb - 1.0:
        for x in np.arange(xa + 1.5, xb - 1.5 - _CAR[1], 2.6):
            if rng.random() < 0.75:
                cx = x + _CAR[1] / 2.0 + rng.uniform(-0.2, 0.2)
                cy = y + _CAR[0] / 2.0 + rng.uniform(-0.2, 0.2)
                yaw = math.pi / 2 + rng.uniform(-0.05, 0.05)
                corners = rectangle(cx, cy, _CAR[0], _CAR[1], yaw)
                out.append(Polygon(corners, rng.uniform(0.2, 0.9), "parked-car"))
        for x in np.arange(xa + 4.0, xb - 2.0, 18.0):
            out.append(Circle((x, y + _CAR[0] + 3.0), 0.12, 0.5, "pole"))
        y += _CAR[0] + 6.0  # a row, then an aisle
    return out


def urban_layout(rng: np.random.Generator, p: dict, x0: float, x1: float) -> Parts:
    """City blocks on both sides of a straight main street along [x0, x1]."""
    static = []
    half = p["street_width"] / 2.0
    kerb = half - p["sidewalk"]
    for side in (1.0, -1.0):
        for row in range(p["rows"]):
            near = half + row * (p["block_depth"] + p["cross_width"])
            for xa, xb in _blocks(rng, p, x0, x1):
                depth = p["block_depth"] * rng.uniform(0.8, 1.2)
                if rng.random() < p["carpark_fraction"]:
                    parts = _carpark(rng, xa, xb, near, near + depth)
                else:
                    parts = []
                    cuts = np.sort(rng.uniform(xa, xb, int(rng.integers(0, 4))))
                    for la, lb in zip(np.r_[xa, cuts], np.r_[cuts, xb], strict=True):
                        gap = rng.uniform(0.0, 4.0) if rng.random() < 0.6 else 0.0
                        a, b = la + gap / 2.0, lb - gap / 2.0
                        setback = rng.uniform(0.0, 3.0) if rng.random() < 0.5 else 0.0
                        back = near + depth * rng.uniform(0.5, 1.0)
                        if b - a > 3.0 and back - near - setback > 3.0:
                            parts.append(
                                Polygon(
                                    _building(rng, a, b, near + setback, back),
                                    rng.uniform(0.2, 0.9),
                                    "building",
                                )
                            )
                for obj in parts:  # mirror to the right side
                    if side < 0:
                        obj = _mirror(obj)
                    static.append(obj)
                if row == 0:
                    static += _kerbside(rng, p, xa, xb, kerb, side)
    return Parts(static, mobile=_pedestrians(rng, p, x0, x1))


def _kerbside(rng: np.random.Generator, p: dict, xa: float, xb: float, kerb: float, side: float) -> list:
    """Trees, lamp posts and parked cars along the kerb of one block of the main street."""
    out = []
    for x in np.arange(xa + rng.uniform(1.0, p["tree_spacing"]), xb - 1.0, p["tree_spacing"]):
        out.append(Circle((x, side * (kerb + 0.8)), rng.uniform(0.15, 0.4), rng.uniform(0.3, 0.6), "tree"))
    for x in np.arange(xa + rng.uniform(2.0, 10.0), xb - 1.0, 25.0):
        out.append(Circle((x, side * (kerb + 0.3)), 0.1, 0.6, "pole"))
    car_y = kerb - 0.3 - _CAR[1] / 2.0
    if car_y - _CAR[1] / 2.0 >= CLEARANCE:
        for x in np.arange(xa + _SLOT / 2.0, xb - _SLOT / 2.0, _SLOT):
            if rng.random() < p["parked_fraction"]:
                corners = rectangle(
                    x + rng.uniform(-0.5, 0.5), side * car_y, _CAR[0], _CAR[1], rng.uniform(-0.03, 0.03)
                )
                out.append(Polygon(corners, rng.uniform(0.2, 0.9), "parked-car"))
    return out


def _mirror(obj):
    if isinstance(obj, Circle):
        return Circle(obj.center * (1.0, -1.0), obj.radius, obj.reflectivity, obj.kind)
    return Polygon(obj.points[::-1] * (1.0, -1.0), obj.reflectivity, obj.kind)


def _pedestrians(rng: np.random.Generator, p: dict, x0: float, x1: float) -> list:
    """Pedestrians walking along the sidewalks of the main street."""
    half = p["street_width"] / 2.0
    kerb = half - p["sidewalk"]
    if p["sidewalk"] < 1.0 or not p["pedestrians"]:
        return []
    n = rng.poisson(p["pedestrians"] * (x1 - x0) / 100.0)
    side = rng.choice([-1.0, 1.0], n)
    y = side * rng.uniform(kerb + 0.4, half - 0.4, n)
    vx = rng.choice([-1.0, 1.0], n) * rng.uniform(0.8, 1.6, n)
    return [
        Disc(0.3, (x, yy), (v, 0.0), 0.4, "pedestrian")
        for x, yy, v in zip(rng.uniform(x0, x1, n), y, vx, strict=True)
    ]


def urban(rng: np.random.Generator, **params) -> Scene:
    """City blocks, junctions, car parks, street trees and parked cars: salient in every direction."""
    return straight_scene("urban", URBAN, urban_layout, rng, params)
