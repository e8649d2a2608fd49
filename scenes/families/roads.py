"""Roads bounded by lines: one roadside (Fig. 1a), converging roadsides (1b), parallel walls (1c), tunnel.

Every line runs past both ends of the route by :data:`~scenes.families._base.MARGIN`, so its end is never in
view and the scene is exactly as (non-)salient as its figure says.
"""

from __future__ import annotations

import math

import numpy as np

from ..model import Polygon, Polyline, Scene
from ._base import (
    FRAMES,
    SPEED,
    Param,
    ParamSpec,
    Parts,
    line,
    regular_positions,
    star_polygon,
    straight_scene,
)

_SIDE = Param("side", "side of the road the line is on", str, choices=("left", "right"))


def _sign(side: str) -> float:
    return 1.0 if side == "left" else -1.0


# --------------------------------------------------------------------------------------------- roadside

ROADSIDE = ParamSpec(
    "roadside",
    (
        FRAMES,
        SPEED,
        _SIDE,
        Param("offset", "distance from the route to the roadside", low=3.0, high=12.0, gt=0, unit="m"),
        Param("reflectivity", "remission of the roadside", low=0.1, high=0.9, gt=0, le=1),
        Param("kind", "what the roadside is", str, choices=("wall", "guardrail", "curb")),
        Param("boulder", "add salient boulders on the other side (Fig. 1a)", bool, default=False),
        Param(
            "boulder_spacing", "distance between boulders along the road", low=30.0, high=80.0, gt=0, unit="m"
        ),
        Param(
            "boulder_offset", "distance from the route to the boulders", low=3.0, high=10.0, gt=0, unit="m"
        ),
        Param("boulder_size", "boulder radius", low=0.6, high=2.0, gt=0, unit="m"),
    ),
)


def roadside_layout(rng: np.random.Generator, p: dict, x0: float, x1: float) -> Parts:
    """One straight roadside along [x0, x1]; with ``boulder``, boulders every ``boulder_spacing`` opposite."""
    side = _sign(p["side"])
    static = [Polyline(line(x0, x1, side * p["offset"]), p["reflectivity"], p["kind"])]
    if p["boulder"]:
        size = p["boulder_size"]
        for x in regular_positions(rng, x0, x1, p["boulder_spacing"], jitter=0.2 * p["boulder_spacing"]):
            r = size * rng.uniform(0.7, 1.0)
            y = -side * (p["boulder_offset"] + r)
            outline = star_polygon(rng, (x, y), r, jitter=0.25)
            static.append(Polygon(outline, rng.uniform(0.3, 0.8), "boulder"))
    return Parts(static)


def roadside(rng: np.random.Generator, **params) -> Scene:
    """One roadside, the other side open (Fig. 1a); ``boulder=True`` adds salient boulders opposite it."""
    return straight_scene("roadside", ROADSIDE, roadside_layout, rng, params)


# --------------------------------------------------------------------------------- converging roadsides

CONVERGING = ParamSpec(
    "converging-roadsides",
    (
        FRAMES,
        SPEED,
        Param("straight_side", "side of the straight roadside", str, choices=("left", "right")),
        Param(
            "near_offset",
            "distance from the route to the straight roadside",
            low=3.0,
            high=8.0,
            gt=0,
            unit="m",
        ),
        Param("angle", "angle between the two roadsides", low=4.0, high=20.0, gt=0, le=60, unit="deg"),
        Param(
            "min_gap",
            "least distance from the route to the slanted roadside",
            low=4.0,
            high=10.0,
            gt=0,
            unit="m",
        ),
        Param(
            "gap_range",
            "how far the slanted roadside moves away before it turns back",
            low=15.0,
            high=35.0,
            gt=0,
            unit="m",
        ),
        Param("phase", "where along its zig-zag the slanted roadside starts", low=0.0, high=1.0, ge=0, le=1),
        Param("reflectivity", "remission of the roadsides", low=0.1, high=0.9, gt=0, le=1),
        Param("kind", "what the roadsides are", str, choices=("wall", "guardrail", "curb")),
    ),
)


def converging_layout(rng: np.random.Generator, p: dict, x0: float, x1: float) -> Parts:
    """A straight roadside and a slanted one at ``angle`` to it (Fig. 1b).

    A slanted line cannot run for ever without crossing the road, so the slanted side zig-zags: it moves
    from ``min_gap`` to ``min_gap + gap_range`` and back, at ``angle`` to the road all along.
    """
    near = _sign(p["straight_side"])
    slope = math.tan(math.radians(p["angle"]))
    half = p["gap_range"] / slope  # length of one leg of the zig-zag
    start = x0 - p["phase"] * 2.0 * half
    xs = np.arange(start, x1 + 2.0 * half, half)
    gaps = np.where(np.arange(len(xs)) % 2 == 0, p["min_gap"], p["min_gap"] + p["gap_range"])
    # clip the zig-zag to [x0, x1] by interpolation
    keep = (xs > x0) & (xs < x1)
    xk = np.concatenate([[x0], xs[keep], [x1]])
    gk = np.interp(xk, xs, gaps)
    slanted = np.column_stack([xk, -near * gk])
    return Parts(
        [
            Polyline(line(x0, x1, near * p["near_offset"]), p["reflectivity"], p["kind"]),
            Polyline(slanted, p["reflectivity"], p["kind"]),
        ]
    )


def converging_roadsides(rng: np.random.Generator, **params) -> Scene:
    """Two roadsides that are not parallel (Fig. 1b): together they fix the position along the road."""
    return straight_scene("converging-roadsides", CONVERGING, converging_layout, rng, params)


# --------------------------------------------------------------------------------------- parallel walls

PARALLEL = ParamSpec(
    "parallel-walls",
    (
        FRAMES,
        SPEED,
        Param("left", "distance from the route to the left wall", low=3.0, high=15.0, gt=0, unit="m"),
        Param("right", "distance from the route to the right wall", low=3.0, high=15.0, gt=0, unit="m"),
        Param("left_reflectivity", "remission of the left wall", low=0.1, high=0.9, gt=0, le=1),
        Param("right_reflectivity", "remission of the right wall", low=0.1, high=0.9, gt=0, le=1),
        Param("kind", "what the walls are", str, choices=("wall", "guardrail", "curb")),
    ),
)


def parallel_layout(rng: np.random.Generator, p: dict, x0: float, x1: float) -> Parts:
    """Two straight parallel walls along [x0, x1]."""
    return Parts(
        [
            Polyline(line(x0, x1, p["left"]), p["left_reflectivity"], p["kind"]),
            Polyline(line(x0, x1, -p["right"]), p["right_reflectivity"], p["kind"]),
        ]
    )


def parallel_walls(rng: np.random.Generator, **params) -> Scene:
    """Two parallel roadsides (Fig. 1c): the second adds nothing along the road."""
    return straight_scene("parallel-walls", PARALLEL, parallel_layout, rng, params)


# ---------------------------------------------------------------------------------------------- tunnel

TUNNEL = ParamSpec(
    "tunnel",
    (
        FRAMES,
        SPEED,
        Param("left", "distance from the route to the left wall", low=2.5, high=5.0, gt=0, unit="m"),
        Param("right", "distance from the route to the right wall", low=2.5, high=5.0, gt=0, unit="m"),
        Param("reflectivity", "remission of the walls", low=0.3, high=0.9, gt=0, le=1),
    ),
)


def tunnel_layout(rng: np.random.Generator, p: dict, x0: float, x1: float) -> Parts:
    """Two close concrete walls along [x0, x1], without openings."""
    return Parts(
        [
            Polyline(line(x0, x1, p["left"]), p["reflectivity"], "wall"),
            Polyline(line(x0, x1, -p["right"]), p["reflectivity"], "wall"),
        ]
    )


def tunnel(rng: np.random.Generator, **params) -> Scene:
    """A long tunnel: two close walls with no openings in view."""
    return straight_scene("tunnel", TUNNEL, tunnel_layout, rng, params)
