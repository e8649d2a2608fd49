"""The Figure 1 cases built directly from :mod:`scenes.model`, with the geometry each case needs.

Every scene is driven for :data:`FRAMES` frames at 10 m/s (20 m of road) with the default sensor and
odometry noise. Each builder returns (scene, expected label). These are the reference geometries that
the default label rule is calibrated on; the scene families of :mod:`scenes` are checked against the same
expectations in ``test_figure1.py`` when they are available.
"""

from __future__ import annotations

import numpy as np

from scenes.model import Box, Circle, LineTrajectory, Polygon, Polyline, Scene, Volume, WaypointTrajectory

FRAMES = 25
SPEED = 10.0


def _line(frames=FRAMES):
    return LineTrajectory(np.array([0.0, 0.0, 0.0]), SPEED, frames)


def roadside():
    """Fig. 1a without the boulder: one straight roadside 5 m to the left."""
    return Scene("roadside", static=(Polyline([[-150, 5], [250, 5]], kind="curb"),), trajectory=_line()), -1


def roadside_boulder():
    """Fig. 1a: the same roadside with a salient boulder (an octagon of radius 1.2 m) 5.5 m to the right,
    beside the stretch driven."""
    a = np.arange(8) * np.pi / 4 + 0.2
    boulder = Polygon(np.c_[10.0 + 1.2 * np.cos(a), -5.5 + 1.2 * np.sin(a)], kind="boulder")
    return Scene("roadside-boulder", static=(Polyline([[-150, 5], [250, 5]], kind="curb"), boulder),
                 trajectory=_line()), 1


def converging():
    """Fig. 1b: two roadsides that close in at 15 degrees."""
    slope = np.tan(np.deg2rad(15.0))
    right = [[-60, -3 - slope * 120], [60, -3]]
    return Scene("converging", static=(Polyline([[-150, 5], [250, 5]], kind="curb"),
                                       Polyline(right, kind="curb")), trajectory=_line()), 1


def parallel_walls():
    """Fig. 1c: two parallel roadsides."""
    return Scene("parallel-walls", static=(Polyline([[-150, 5], [250, 5]], kind="wall"),
                                           Polyline([[-150, -4], [250, -4]], kind="wall")),
                 trajectory=_line()), -1


def tunnel():
    """A straight tunnel: close smooth walls on both sides, beyond the sensor range both ways."""
    return Scene("tunnel", static=(Polyline([[-300, 3.5], [300, 3.5]], kind="wall"),
                                   Polyline([[-300, -3.5], [300, -3.5]], kind="wall")),
                 trajectory=_line()), -1


def _arc(center, radius, a0, a1, n):
    a = np.linspace(a0, a1, n)
    return np.c_[center[0] + radius * np.cos(a), center[1] + radius * np.sin(a)]


def concentric_arcs():
    """A roundabout driven around: the island (radius 15) and the outer edge (radius 23), the vehicle
    on the circle of radius 19 between them, counter-clockwise."""
    c = (0.0, 0.0)
    island = Polyline(_arc(c, 15.0, 0, 2 * np.pi, 721), kind="curb")
    outer = Polyline(_arc(c, 23.0, 0, 2 * np.pi, 721), kind="wall")
    route = _arc(c, 19.0, -np.pi / 2, 1.5 * np.pi, 361)
    traj = WaypointTrajectory(route, SPEED, FRAMES)
    return Scene("concentric-arcs", static=(island, outer), trajectory=traj), -1


def _pole_rows(spacing, y=4.0, x0=-60.0, x1=120.0):
    xs = np.arange(x0, x1, spacing)
    return tuple(Circle(np.array([x, s]), 0.15, kind="pole") for x in xs for s in (-y, y))


def poles(spacing: float):
    """Identical poles every ``spacing`` metres on both sides (Fig. 1e with a chosen spacing)."""
    return Scene(f"poles-{spacing:g}", static=_pole_rows(spacing), trajectory=_line())


def poles_close():
    """Fig. 1e: identical poles every 2 m on both sides, closer than the 2.9 m prior window."""
    return Scene("poles-close", static=_pole_rows(2.0), trajectory=_line()), -1


def poles_wide():
    """Fig. 1e, favorable: the same poles every 12 m, far wider than the window."""
    return Scene("poles-wide", static=_pole_rows(12.0), trajectory=_line()), 1


def vegetation():
    """Fig. 1f: hedges on both sides and nothing solid."""
    vols = (Volume("vegetation", np.array([[-80, 4], [120, 4], [120, 7], [-80, 7]]), density=2.0),
            Volume("vegetation", np.array([[-80, -7], [120, -7], [120, -4], [-80, -4]]), density=2.0))
    return Scene("vegetation", volumes=vols, trajectory=_line()), -1


def dense_traffic():
    """Fig. 1d: a dense column of cars and trucks around the vehicle, nothing static in range."""
    rng = np.random.default_rng(7)
    mobile = []
    for lane, y in enumerate((-7.0, -3.5, 3.5, 7.0)):
        for x in np.arange(-40.0, 80.0, 9.0):
            truck = rng.uniform() < 0.3
            size = (12.0, 2.5) if truck else (4.5, 1.8)
            v = SPEED + rng.uniform(-3, 3) if lane < 2 else -SPEED
            mobile.append(Box(np.array(size), np.array([x + rng.uniform(-1, 1), y, 0.0 if v > 0 else np.pi]),
                              np.array([v, 0.0]), kind="truck" if truck else "car"))
    return Scene("dense-traffic", mobile=tuple(mobile), trajectory=_line()), -1


def urban():
    """Building corners along a street: salient."""
    blocks = []
    for x in (-30.0, -8.0, 14.0, 36.0):
        blocks.append(Polygon([[x, 6], [x + 15, 6], [x + 15, 20], [x, 20]], kind="building"))
        blocks.append(Polygon([[x + 5, -20], [x + 19, -20], [x + 19, -7], [x + 5, -7]], kind="building"))
    return Scene("urban", static=tuple(blocks), trajectory=_line()), 1


CASES = {
    "roadside": roadside,
    "roadside-boulder": roadside_boulder,
    "converging-roadsides": converging,
    "parallel-walls": parallel_walls,
    "tunnel": tunnel,
    "concentric-arcs": concentric_arcs,
    "poles-close": poles_close,
    "poles-wide": poles_wide,
    "vegetation": vegetation,
    "dense-traffic": dense_traffic,
    "urban": urban,
}
