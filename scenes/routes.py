"""Routes planned through a scene's free space: robots that turn.

:func:`plan_route` draws a route through a free-space region (a shapely polygon, world frame, metres): a
chain of waypoints, each straight leg checked to keep at least ``clearance`` from every obstacle, whose
corners are then rounded by circular fillets of radius ``speed / turn_rate`` (so a platform driving it at
``speed`` turns no faster than ``turn_rate``); the rounded path is checked again. The planner walks
forward: each next waypoint is drawn at a random turn and leg length from the current one, and a leg that
would leave the clear region is redrawn; after a few failures a wider turn (up to a U-turn through the
widest open direction) is allowed.

Used by the indoor families (``route: planned``) and the ``random-world`` family. The result is a dense
polyline for :class:`~scenes.model.WaypointTrajectory` (its heading smoothing set to the point spacing,
so its heading follows the fillets).
"""

from __future__ import annotations

import math

import numpy as np
import shapely

from slamfd.core.errors import SceneError

from .model import Circle, Polygon, Polyline, WaypointTrajectory

#: Spacing of the points along a planned route, metres (also the trajectory's heading smoothing).
ROUTE_STEP = 0.05
#: Largest corner the planner draws, radians (a U-turn takes two).
MAX_CORNER = math.radians(90.0)


def obstacles(static, bounds=None) -> shapely.Geometry:
    """The union (shapely) of static objects: polylines as lines, polygons as areas, circles as discs;
    only those whose bounding box meets ``bounds`` (x0, y0, x1, y1) if given."""
    circles = [o for o in static if isinstance(o, Circle)]
    polys = [o.points for o in static if isinstance(o, Polygon) and _meets(o.points, bounds)]
    lines = [o.points for o in static if isinstance(o, Polyline) and _meets(o.points, bounds)]
    geoms = [shapely.polygons(p) for p in polys] + [shapely.linestrings(p) for p in lines]
    if circles:  # every disc in one vectorized call (the bounds test too)
        centres = np.array([o.center for o in circles]).reshape(-1, 2)
        radii = np.array([o.radius for o in circles], dtype=np.float64)
        if bounds is not None:
            lo, hi = centres - radii[:, None], centres + radii[:, None]
            keep = ~(
                (lo[:, 0] > bounds[2])
                | (hi[:, 0] < bounds[0])
                | (lo[:, 1] > bounds[3])
                | (hi[:, 1] < bounds[1])
            )
            centres, radii = centres[keep], radii[keep]
        if len(radii):
            geoms += list(shapely.buffer(shapely.points(centres), radii, quad_segs=8))
    return shapely.union_all(geoms) if geoms else shapely.GeometryCollection()


def _meets(points: np.ndarray, bounds) -> bool:
    """Whether the bounding box of ``points`` (M, 2) meets ``bounds`` (x0, y0, x1, y1) (True if None)."""
    if bounds is None:
        return True
    lo, hi = points.min(axis=0), points.max(axis=0)
    return not (lo[0] > bounds[2] or hi[0] < bounds[0] or lo[1] > bounds[3] or hi[1] < bounds[1])


def clearance_of(points: np.ndarray, static) -> float:
    """Least distance (m) from the polyline ``points`` (M, 2) to the static objects (inf if there are none).

    A polygon counts by its area (a route inside it has distance 0)."""
    obs = obstacles(static)
    if obs.is_empty:
        return math.inf
    return float(shapely.distance(shapely.LineString(points), obs))


def fillet(points: np.ndarray, radius: float, step: float = ROUTE_STEP) -> np.ndarray:
    """The polyline ``points`` (M, 2) with every corner replaced by a circular arc of ``radius`` metres
    tangent to both legs, sampled every ``step`` metres (M', 2).

    Raises
    ------
    SceneError
        if two fillets would overlap on a leg (the leg is shorter than their two tangent lengths).
    """
    pts = np.asarray(points, dtype=np.float64)
    if len(pts) < 3 or radius <= 0:
        return _densify(pts, step)
    legs = np.diff(pts, axis=0)
    lengths = np.hypot(legs[:, 0], legs[:, 1])
    units = legs / lengths[:, None]
    turn = np.arctan2(
        units[:-1, 0] * units[1:, 1] - units[:-1, 1] * units[1:, 0],
        (units[:-1] * units[1:]).sum(axis=1),
    )
    tangent = radius * np.tan(np.abs(turn) / 2.0)
    used = np.concatenate([[0.0], tangent]) + np.concatenate([tangent, [0.0]])
    if np.any(used > lengths + 1e-9):
        raise SceneError(f"route: a leg is too short for fillets of radius {radius:g} m")
    out = [pts[:1]]
    for i in range(1, len(pts) - 1):
        u0, t = units[i - 1], tangent[i - 1]
        a = pts[i] - u0 * t
        out.append(_densify(np.vstack([out[-1][-1], a]), step)[1:])
        if abs(turn[i - 1]) < 1e-9:
            continue
        sign = 1.0 if turn[i - 1] > 0 else -1.0
        normal = np.array([-u0[1], u0[0]]) * sign
        centre = a + normal * radius
        start = math.atan2(a[1] - centre[1], a[0] - centre[0])
        n = max(2, int(math.ceil(radius * abs(turn[i - 1]) / step)))
        ang = start + sign * np.linspace(0.0, abs(turn[i - 1]), n + 1)[1:]
        out.append(np.column_stack([centre[0] + radius * np.cos(ang), centre[1] + radius * np.sin(ang)]))
    out.append(_densify(np.vstack([out[-1][-1], pts[-1]]), step)[1:])
    return np.vstack(out)


def _densify(pts: np.ndarray, step: float) -> np.ndarray:
    out = [pts[:1]]
    for a, b in zip(pts[:-1], pts[1:], strict=True):
        n = max(1, int(math.ceil(math.hypot(*(b - a)) / step)))
        out.append(a + (b - a) * np.linspace(0.0, 1.0, n + 1)[1:, None])
    return np.vstack(out)


def plan_route(
    rng: np.random.Generator,
    free: shapely.Geometry,
    static,
    length: float,
    speed: float,
    turn_rate: float,
    clearance: float,
    *,
    start=None,
    heading: float | None = None,
    lead: float = 0.0,
    leg: tuple[float, float] = (2.0, 10.0),
    max_turn: float = math.radians(100.0),
    attempts: int = 40,
) -> np.ndarray:
    """A planned route (M, 2) of at least ``length`` metres through ``free``, clear of ``static``.

    Parameters
    ----------
    rng : the random stream of the draws.
    free : shapely polygon (or multipolygon) of the drivable area, world frame.
    static : the static objects (:func:`obstacles`) the route keeps ``clearance`` metres from.
    length : route length needed, metres (the route is a little longer).
    speed : m/s and turn_rate : rad/s, the platform's limits: corners are rounded with radius
        ``1.05 speed / turn_rate``, so the yaw rate along the route is at most ``turn_rate``.
    clearance : least distance from the route to any static object (and to the edge of ``free``), metres.
    start : (2,) the first point, or None to draw it in the clear region.
    heading : the first leg's heading (radians), or None to draw it.
    lead : the first leg is straight for at least this long, before its fillet (the simulator's pre-roll
        drives back along it).
    leg : (low, high) length of a straight leg, metres.
    max_turn : largest heading change at a waypoint in the normal draws, radians.
    attempts : routes tried before giving up.

    Raises
    ------
    SceneError
        when no route of ``length`` fits (the free space is too small or too cluttered).
    """
    radius = 1.05 * speed / turn_rate  # 5 % margin for the heading's chord smoothing
    x0, y0, x1, y1 = free.bounds
    obs = obstacles(
        static, (x0 - clearance - 1.0, y0 - clearance - 1.0, x1 + clearance + 1.0, y1 + clearance + 1.0)
    )
    clear = free.buffer(-clearance)
    # most of a random indoor world's planning time: GEOS's buffer of this union fails at full precision
    # on about two worlds in three and is computed again on a 1e-10 grid; the routes depend on that
    # geometry (a buffer of the obstacles as a collection, without the union, moves 16 of random-indoor's
    # 40 routes), so a cheaper clear region changes the datasets
    if not obs.is_empty:
        clear = clear.difference(obs.buffer(clearance, quad_segs=8))
    # a little more margin for the straight legs, so the fillets (which cut inside a corner) stay clear
    legs_ok = clear.buffer(-0.02)
    if legs_ok.is_empty:
        raise SceneError("route: no free space clear of the geometry")
    shapely.prepare(legs_ok)
    shapely.prepare(clear)
    for _ in range(attempts):
        pts = _walk(rng, legs_ok, length + radius * 2.0, radius, start, heading, lead, leg, max_turn)
        if pts is None:
            continue
        try:
            route = fillet(pts, radius)
        except SceneError:
            continue
        if shapely.contains(clear, shapely.LineString(route)):
            return route
    raise SceneError(f"route: no route of {length:.1f} m found clear of the geometry in {attempts} attempts")


def _sample_point(rng: np.random.Generator, region: shapely.Geometry) -> np.ndarray | None:
    return sample_inside(rng, region, region.bounds, 200)


#: Candidates :func:`sample_inside` draws and tests at once.
_SAMPLE_BATCH = 16


def sample_inside(
    rng: np.random.Generator, region: shapely.Geometry, bounds, tries: int
) -> np.ndarray | None:
    """The first of up to ``tries`` points (2,) drawn uniformly in ``bounds`` (x0, y0, x1, y1) that lies
    inside ``region`` (world frame, metres), or None; ``rng`` is left exactly as drawing the points one at
    a time until the first inside would leave it (so the streams of a seed stay as they were).

    The candidates are drawn and tested in batches (one vectorized ``contains_xy``), and the stream is then
    rewound to just after the accepted one. A candidate is ``lo + (hi - lo) * u`` with ``u`` from
    ``rng.random``: the same doubles as ``rng.uniform(lo, hi)`` (numpy computes ``low + range * u``), without
    its per-call conversion and broadcasting of the bounds (30 of the 40 us a batch took)."""
    lo = np.array((bounds[0], bounds[1]), dtype=np.float64)
    span = np.array((bounds[2], bounds[3]), dtype=np.float64) - lo
    left = tries
    while left > 0:
        n = min(_SAMPLE_BATCH, left)
        state = rng.bit_generator.state
        q = lo + span * rng.random((n, 2))
        inside = np.flatnonzero(shapely.contains_xy(region, q[:, 0], q[:, 1]))
        if len(inside):
            k = int(inside[0])
            if k + 1 < n:  # rewind: draw again only the candidates tried
                rng.bit_generator.state = state
                rng.random(2 * (k + 1))
            return q[k]
        left -= n
    return None


def _walk(rng, region, length, radius, start, heading, lead, leg, max_turn):
    """Waypoints (M, 2) of a forward random walk inside ``region`` (prepared), or None.

    Every other draw of a leg's turn is a gentle one (15 % of ``max_turn``), so that a narrow corridor,
    where only small turns fit, is walked as well as an open hall."""
    p = np.asarray(start, dtype=np.float64) if start is not None else _sample_point(rng, region)
    if p is None or not shapely.contains_xy(region, p[0], p[1]):
        return None
    pts = [p]
    fixed = heading is not None
    heading = float(heading) if fixed else rng.uniform(-math.pi, math.pi)
    total = 0.0
    first = True
    # the fillet at each end of a leg takes up to radius * tan(MAX_CORNER / 2)
    shortest = 2.0 * radius * math.tan(MAX_CORNER / 2.0) + 0.1
    while total < length:
        lo = max(leg[0], lead + shortest / 2.0, shortest) if first else max(leg[0], shortest)
        found = _next_leg(rng, region, p, heading, first, fixed, lo, max(lo, leg[1]), max_turn)
        if found is None:
            return None
        q, h, d = found
        pts.append(q)
        total += d
        p, heading, first = q, h, False
    return np.array(pts)


#: The tries of a leg :func:`_next_leg` draws and tests at once: growing batches, 60 tries in all.
_LEG_BATCHES = (4, 8, 16, 32)


def _next_leg(rng, region, p, heading, first, fixed, lo, hi, max_turn):
    """The first of up to 60 tries of the walk's next leg from ``p`` that ``region`` (prepared) contains:
    (its end (2,), heading (rad), length (m)), or None; ``rng`` is left as drawing the tries one at a
    time until that one leaves it.

    A try turns by ``dh`` (none on a first leg with a fixed heading; a draw in +-pi on another first leg;
    else in +-``max_turn``, every other one gentle at 15 %, and in +-``MAX_CORNER`` from the 41st on) and
    runs a length in [``lo``, ``hi``]. The tries are drawn and tested in batches (one vectorized
    ``contains``), each draw ``low + (high - low) * u`` with ``u`` from ``rng.random``: the doubles
    ``rng.uniform(low, high)`` gives; the stream is then rewound to just after the accepted try."""
    per = 1 if first and fixed else 2  # doubles a try draws
    p0, p1 = float(p[0]), float(p[1])
    done = 0
    for n in _LEG_BATCHES:
        state = rng.bit_generator.state
        u = rng.random(per * n).tolist()
        ends = np.empty((n, 2))
        turns, lengths = [], []
        for i in range(n):
            tries = done + i
            if first:
                dh = 0.0 if fixed else -math.pi + (math.pi - -math.pi) * u[per * i]
            else:
                wide = tries >= 40  # stuck: any turn the corner allows (a U-turn takes two)
                m = MAX_CORNER if wide else max_turn
                dh = -m + (m - -m) * u[per * i]
                if tries % 2 and not wide:
                    dh *= 0.15
                dh = max(-MAX_CORNER, min(MAX_CORNER, dh))
            h = heading + dh
            d = lo + (hi - lo) * u[per * i + per - 1]
            ends[i] = (p0 + d * math.cos(h), p1 + d * math.sin(h))
            turns.append(h)
            lengths.append(d)
        segments = np.empty((n, 2, 2))
        segments[:, 0] = p
        segments[:, 1] = ends
        ok = np.flatnonzero(shapely.contains(region, shapely.linestrings(segments)))
        if len(ok):
            k = int(ok[0])
            if k + 1 < n:  # rewind: draw again only the tries made
                rng.bit_generator.state = state
                rng.random(per * (k + 1))
            return ends[k].copy(), turns[k], lengths[k]
        done += n
    return None


def turn_rates(trajectory: WaypointTrajectory, period: float, frames: int) -> np.ndarray:
    """Absolute yaw rates (frames - 1,) rad/s between consecutive frames ``k * period`` of ``trajectory``."""
    from .model import wrap_angle

    yaw = np.array([trajectory.pose_at(k * period)[2] for k in range(frames)])
    return np.abs(wrap_angle(np.diff(yaw))) / period
