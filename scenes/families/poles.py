"""Repetitive poles (Fig. 1e): identical poles at a regular spacing, and nothing else salient in range."""

from __future__ import annotations

import numpy as np

from ..model import Circle, Polyline, Scene
from ._base import FRAMES, SPEED, Param, ParamSpec, Parts, line, straight_scene

POLES = ParamSpec(
    "repetitive-poles",
    (
        FRAMES,
        SPEED,
        Param("spacing", "distance between consecutive poles", low=1.0, high=25.0, log=True, gt=0, unit="m"),
        Param("pole_radius", "radius of every pole", low=0.05, high=0.25, gt=0, unit="m"),
        Param("offset", "distance from the route to the row of poles", low=2.5, high=8.0, gt=0, unit="m"),
        Param("side", "side of the road of the row", str, choices=("left", "right")),
        Param(
            "rows", "1: one row; 2: a second, identical row on the other side", int, low=1, high=2, ge=1, le=2
        ),
        Param("offset2", "distance from the route to the second row", low=2.5, high=8.0, gt=0, unit="m"),
        Param("reflectivity", "remission of every pole", low=0.3, high=0.9, gt=0, le=1),
        Param("roadside", "a featureless straight roadside opposite a single row", bool, p=0.5),
        Param(
            "roadside_offset", "distance from the route to that roadside", low=4.0, high=15.0, gt=0, unit="m"
        ),
        Param(
            "phase", "position of the first pole, as a fraction of the spacing", low=0.0, high=1.0, ge=0, le=1
        ),
    ),
)


def poles_layout(rng: np.random.Generator, p: dict, x0: float, x1: float) -> Parts:
    """Poles every ``spacing`` along [x0, x1] in one or two rows, plus an optional plain roadside."""
    side = 1.0 if p["side"] == "left" else -1.0
    xs = np.arange(x0 + p["phase"] * p["spacing"], x1, p["spacing"])
    rows = [side * (p["offset"] + p["pole_radius"])]
    if p["rows"] == 2:
        rows.append(-side * (p["offset2"] + p["pole_radius"]))
    static = [Circle((x, y), p["pole_radius"], p["reflectivity"], "pole") for y in rows for x in xs]
    if p["rows"] == 1 and p["roadside"]:
        static.append(Polyline(line(x0, x1, -side * p["roadside_offset"]), 0.3, "curb"))
    return Parts(static)


def repetitive_poles(rng: np.random.Generator, **params) -> Scene:
    """Identical, regularly spaced poles (Fig. 1e): ambiguous when the spacing is within the motion window."""
    return straight_scene("repetitive-poles", POLES, poles_layout, rng, params)
