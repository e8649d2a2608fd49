"""Vegetation (Fig. 1f): hedges and bushes along the road, optionally a dusty road; nothing solid in range.

Hedges, bushes and dust are stochastic volumes: a beam entering one stops at a random depth drawn anew every
frame (Beer-Lambert), so their returns never repeat from one frame to the next.
"""

from __future__ import annotations

import numpy as np

from ..model import Scene, Volume
from ._base import FRAMES, SPEED, Param, ParamSpec, Parts, star_polygon, straight_scene

VEGETATION = ParamSpec(
    "vegetation",
    (
        FRAMES,
        SPEED,
        Param("hedge_offset", "distance from the route to the hedges", low=2.5, high=6.0, gt=0, unit="m"),
        Param("hedge_depth", "thickness of a hedge", low=1.0, high=3.0, gt=0, unit="m"),
        Param("hedge_length", "mean length of a hedge", low=20.0, high=80.0, gt=0, unit="m"),
        Param("hedge_gap", "mean gap between hedges", low=0.0, high=8.0, ge=0, unit="m"),
        Param("density", "extinction rate of hedges and bushes", low=1.5, high=6.0, gt=0, unit="1/m"),
        Param("bushes", "bushes behind the hedges, per 100 m of road and side", low=0.0, high=6.0, ge=0),
        Param("bush_radius", "mean radius of a bush", low=0.5, high=2.5, gt=0, unit="m"),
        Param("reflectivity", "remission of the leaves", low=0.15, high=0.5, gt=0, le=1),
        Param("dust", "dust clouds over the road (a dusty road)", bool, p=0.5),
        Param("dust_density", "extinction rate of the dust", low=0.05, high=0.4, gt=0, unit="1/m"),
        Param("dust_length", "mean length of a dust cloud", low=15.0, high=60.0, gt=0, unit="m"),
    ),
)


def _strip(
    rng: np.random.Generator, xa: float, xb: float, y_in: float, depth: float, side: float, wiggle: float
) -> np.ndarray:
    """A hedge-like band from xa to xb, inner edge near ``y_in`` (> 0), ``depth`` thick, mirrored by side."""
    n = max(2, int((xb - xa) / 4.0) + 1)
    xs = np.linspace(xa, xb, n)
    inner = y_in + rng.uniform(0.0, wiggle, n)
    outer = y_in + depth + rng.uniform(-wiggle, wiggle, n)
    ring = np.vstack([np.column_stack([xs, inner]), np.column_stack([xs[::-1], outer[::-1]])])
    ring[:, 1] *= side
    return ring


def _intervals(rng: np.random.Generator, x0: float, x1: float, length: float, gap: float):
    """Random [a, b] pieces of about ``length`` with gaps of about ``gap`` covering [x0, x1]."""
    x = x0 - rng.uniform(0.0, length)
    while x < x1:
        a = x
        b = a + length * rng.uniform(0.6, 1.4)
        yield max(a, x0), min(b, x1)
        x = b + gap * rng.uniform(0.0, 2.0)


def vegetation_layout(rng: np.random.Generator, p: dict, x0: float, x1: float) -> Parts:
    """Hedges on both sides along [x0, x1], bushes behind them, dust clouds on the road if ``dust``."""
    volumes = []
    wiggle = min(0.3, p["hedge_depth"] / 4.0)
    for side in (1.0, -1.0):
        for a, b in _intervals(rng, x0, x1, p["hedge_length"], p["hedge_gap"]):
            if b - a > 1.0:
                ring = _strip(rng, a, b, p["hedge_offset"], p["hedge_depth"], side, wiggle)
                density = p["density"] * rng.uniform(0.8, 1.2)
                volumes.append(Volume("vegetation", ring, density, p["reflectivity"]))
        count = rng.poisson(p["bushes"] * (x1 - x0) / 100.0)
        behind = p["hedge_offset"] + p["hedge_depth"]
        for x, far in zip(rng.uniform(x0, x1, count), rng.uniform(1.0, 25.0, count), strict=True):
            r = p["bush_radius"] * rng.uniform(0.6, 1.4)
            ring = star_polygon(rng, (x, side * (behind + far + r)), r, jitter=0.3)
            density = p["density"] * rng.uniform(0.6, 1.2)
            volumes.append(Volume("vegetation", ring, density, p["reflectivity"]))
    if p["dust"]:
        half = p["hedge_offset"] - 0.5
        for a, b in _intervals(rng, x0, x1, p["dust_length"], 2.0 * p["dust_length"]):
            if b - a > 2.0:
                ring = _strip(rng, a, b, 0.0, 2.0 * half, 1.0, 0.0)
                ring[:, 1] -= half
                volumes.append(Volume("dust", ring, p["dust_density"] * rng.uniform(0.5, 1.5), 0.2))
    return Parts(volumes=volumes)


def vegetation(rng: np.random.Generator, **params) -> Scene:
    """Hedges, bushes and optionally a dusty road (Fig. 1f): vague, ever-changing returns, nothing solid."""
    return straight_scene("vegetation", VEGETATION, vegetation_layout, rng, params)
