"""What every family shares: typed parameters with randomized defaults, the road frame, and small shapes.

A family builds its world in a *road frame*: ``x`` runs along the road (the route is the line ``y = 0``,
driven towards ``+x``) and ``y`` points left. A standalone family scene uses the road frame as the world
frame; a circuit maps each section's road frame onto a straight line or a circular arc of the route
(:class:`RoadFrame`).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from slamfd.core.bounds import MAX_COORDINATE, MAX_SPEED
from slamfd.core.errors import SceneError, key_error

from ..model import Circle, LineTrajectory, Polyline, Scene, Volume

#: Scan period of the Lux sensors, seconds (12.5 Hz): a route is ``frames * speed * FRAME_DT`` long.
FRAME_DT = 0.08
#: Farthest a Lux return can be, metres (high remission); about 50 m at 10 % remission.
SENSOR_REACH = 200.0
#: How far a standalone family's geometry runs past both ends of the route, so that no end of a wall,
#: a hedge or a row of poles is ever in view.
MARGIN = SENSOR_REACH + 50.0
#: Least distance from the route to any static geometry, metres (half a car plus a margin).
CLEARANCE = 2.0
#: Extra route beyond the last frame, metres, so a trajectory never runs off its waypoints.
ROUTE_TAIL = 50.0

_NUMBER = (int, float, np.integer, np.floating)


# ------------------------------------------------------------------------------------------ parameters


@dataclass(frozen=True)
class Param:
    """One family parameter: its type, how it is drawn when not given, and its hard bounds.

    Parameters
    ----------
    name : keyword of the family function.
    help : one line for ``slamfd scenes``.
    type : ``float``, ``int``, ``bool``, ``str`` (one of ``choices``) or ``list`` (of numbers).
    default : the value when not given and not drawn; ``None`` means the family derives it ("auto").
    low, high : draw uniformly in [low, high] (log-uniformly if ``log``; integers inclusive).
    choices : draw uniformly from these (``str`` parameters), or validate against them.
    p : draw a ``bool`` that is True with probability ``p``.
    draw : custom draw ``draw(rng) -> value`` (for ``list`` parameters).
    gt, ge, le : hard bounds a given value must meet (numbers, or every element of a list).
    unit : unit for the listing.
    text : how a custom-drawn value is drawn, for the listing.
    """

    name: str
    help: str
    type: type = float
    default: object = None
    low: float | None = None
    high: float | None = None
    log: bool = False
    choices: tuple = ()
    p: float | None = None
    draw: Callable | None = None
    gt: float | None = None
    ge: float | None = None
    le: float | None = None
    unit: str = ""
    text: str = ""

    @property
    def random(self) -> bool:
        return (
            self.low is not None
            or self.p is not None
            or self.draw is not None
            or (self.type is str and self.default is None and bool(self.choices))
        )

    def sample(self, rng: np.random.Generator):
        """Draw a value (only for random parameters)."""
        if self.draw is not None:
            return self.draw(rng)
        if self.p is not None:
            return bool(rng.random() < self.p)
        if self.type is str:
            return str(self.choices[int(rng.integers(len(self.choices)))])
        if self.type is int:
            return int(rng.integers(int(self.low), int(self.high) + 1))
        if self.log:
            return float(math.exp(rng.uniform(math.log(self.low), math.log(self.high))))
        return float(rng.uniform(self.low, self.high))

    def describe(self) -> str:
        """Short text of the default or range, for listings: ``spacing=logU(1, 25) m``."""
        unit = f" {self.unit}" if self.unit else ""
        if self.draw is not None:
            text = f"{self.text or 'random'}{unit}"
        elif self.p is not None:
            text = f"random bool (p={self.p:g})"
        elif self.low is not None and self.type is int:
            text = f"{int(self.low)}..{int(self.high)}"
        elif self.low is not None:
            text = f"{'logU' if self.log else 'U'}({self.low:g}, {self.high:g}){unit}"
        elif self.type is str and self.default is None:
            text = "|".join(self.choices)
        elif self.default is None:
            text = "auto"
        else:
            text = f"{self.default}{unit}"
        return f"{self.name}={text}"

    def check(self, value, family: str):
        """Return ``value`` as this parameter's type, or raise :class:`SceneError` naming it."""
        path = f"params.{self.name}"
        if (
            (value is None or (isinstance(value, str) and value == "auto"))
            and self.default is None
            and not self.random
        ):
            return None  # "auto" (as ``slamfd scenes`` lists it) or None: the family derives it

        def fail(problem):
            return key_error(family, path, value, problem)

        if self.type is bool:
            if not isinstance(value, (bool, np.bool_)):
                raise fail("must be true or false")
            return bool(value)
        if self.type is str:
            if value not in self.choices:
                raise fail(f"must be one of {', '.join(self.choices)}")
            return str(value)
        if self.type is list:
            if not isinstance(value, (list, tuple, np.ndarray)) or not len(value):
                raise fail("must be a list of numbers")
            items = [self._number(v, fail) for v in value]
            return [float(v) for v in items]
        if self.type is int:
            if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
                raise fail("must be an integer")
            return int(self._number(value, fail))
        return float(self._number(value, fail))

    def _number(self, value, fail):
        if isinstance(value, (bool, np.bool_)) or not isinstance(value, _NUMBER):
            raise fail("must be a number")
        if not math.isfinite(value):
            raise fail("must be a finite number")
        if self.gt is not None and not value > self.gt:
            raise fail(f"must be > {self.gt:g}")
        if self.ge is not None and not value >= self.ge:
            raise fail(f"must be >= {self.ge:g}")
        if self.le is not None and not value <= self.le:
            raise fail(f"must be <= {self.le:g}")
        if abs(value) > MAX_COORDINATE:
            raise fail(f"must be within +-{MAX_COORDINATE:g} (slamfd's bound on lengths and coordinates)")
        return value


FRAMES = Param("frames", "frames to drive", int, default=100, ge=1)
SPEED = Param("speed", "vehicle speed", float, default=10.0, gt=0, le=MAX_SPEED, unit="m/s")


@dataclass(frozen=True)
class ParamSpec:
    """The parameters of one family, in draw order."""

    family: str
    params: tuple[Param, ...]

    def __post_init__(self):
        object.__setattr__(self, "_by_name", {p.name: p for p in self.params})

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(p.name for p in self.params)

    def resolve(self, rng: np.random.Generator, given: dict) -> dict:
        """The parameters to build with: ``given`` checked, every other random one drawn from ``rng``.

        Every random parameter is drawn, given or not, so fixing one parameter leaves the draws of the
        others unchanged.

        Raises
        ------
        SceneError
            For an unknown parameter (listing the valid ones) or a bad value (naming it).
        """
        for name in given:
            if name not in self._by_name:
                raise SceneError(
                    f"{self.family}: unknown parameter {name!r}; valid parameters: {', '.join(self.names)}"
                )
        out = {}
        for p in self.params:
            value = p.sample(rng) if p.random else p.default
            if p.name in given:
                value = p.check(given[p.name], self.family)
            out[p.name] = value
        return out


def route_length(p: dict) -> float:
    """Length of route the frames need, metres."""
    return p["frames"] * p["speed"] * FRAME_DT


# -------------------------------------------------------------------------------------------- parts


@dataclass
class Parts:
    """What a family layout puts on a stretch of road, in the road frame.

    ``traffic`` is a :class:`scenes.families.traffic.Traffic` (lanes and density) or None; the caller turns
    it into moving boxes, because how long a car lives depends on the whole route. ``mobile`` holds other
    mobile objects (pedestrians), for standalone scenes only.
    """

    static: list = field(default_factory=list)
    volumes: list = field(default_factory=list)
    traffic: object = None
    mobile: list = field(default_factory=list)


def straight_scene(
    family: str, spec: ParamSpec, layout: Callable, rng: np.random.Generator, params: dict
) -> Scene:
    """A standalone family scene: ``layout`` over the straight route from (0, 0) heading +x, plus margins."""
    from .traffic import standalone_boxes  # the traffic module builds on this one

    p = spec.resolve(rng, params)
    length = route_length(p)
    parts = layout(rng, p, -MARGIN, length + MARGIN)
    mobile = list(parts.mobile)
    if parts.traffic:
        mobile += standalone_boxes(rng, parts.traffic, p["speed"], p["frames"] * FRAME_DT)
    return Scene(
        name=family,
        static=tuple(parts.static),
        volumes=tuple(parts.volumes),
        mobile=tuple(mobile),
        trajectory=LineTrajectory(np.zeros(3), speed=p["speed"], frames=p["frames"]),
        family=family,
        params=p,
    )


# -------------------------------------------------------------------------------------------- shapes


def star_polygon(
    rng: np.random.Generator, center, radius: float, jitter: float = 0.3, n: tuple[int, int] = (7, 12)
) -> np.ndarray:
    """An irregular star-shaped (hence simple) polygon (M, 2) around ``center``, mean radius ``radius``."""
    m = int(rng.integers(n[0], n[1] + 1))
    ang = np.sort(rng.uniform(0.0, 2.0 * np.pi, m))
    # keep the vertices apart so that no edge is degenerate
    ang = np.linspace(0.0, 2.0 * np.pi, m, endpoint=False) * 0.5 + ang * 0.5
    r = radius * (1.0 + jitter * rng.uniform(-1.0, 1.0, m))
    return np.column_stack([center[0] + r * np.cos(ang), center[1] + r * np.sin(ang)])


def rectangle(cx: float, cy: float, length: float, width: float, yaw: float = 0.0) -> np.ndarray:
    """Corners (4, 2) of a rectangle centred at (cx, cy), ``length`` along ``yaw``, counter-clockwise."""
    hl, hw = length / 2.0, width / 2.0
    local = np.array([[hl, hw], [-hl, hw], [-hl, -hw], [hl, -hw]])
    c, s = math.cos(yaw), math.sin(yaw)
    return local @ np.array([[c, s], [-s, c]]) + (cx, cy)


def line(x0: float, x1: float, y: float) -> np.ndarray:
    """A straight road-frame polyline (2, 2) at lateral offset ``y`` from ``x0`` to ``x1``."""
    return np.array([[x0, y], [x1, y]], dtype=np.float64)


def regular_positions(
    rng: np.random.Generator, x0: float, x1: float, spacing: float, jitter: float = 0.0
) -> np.ndarray:
    """Positions every ``spacing`` in [x0, x1] from a random phase, each moved by up to ``jitter``."""
    xs = np.arange(x0 + rng.uniform(0.0, spacing), x1, spacing)
    if jitter:
        xs = xs + rng.uniform(-jitter, jitter, len(xs))
    return xs


# ------------------------------------------------------------------------------------------ road frame


@dataclass(frozen=True)
class RoadFrame:
    """The frame of one route section: a straight line or a circular arc of constant curvature.

    Road-frame point (s, d), with ``s`` in [0, length] along the section and ``d`` to the left, maps to the
    world point at arc length ``s`` along the centreline, offset ``d`` along its left normal.

    Parameters
    ----------
    start : (3,) world pose x, y, heading of the section's start.
    length : arc length, metres.
    curvature : 1/m, positive turning left; 0 for a straight section.
    """

    start: np.ndarray
    length: float
    curvature: float = 0.0

    def to_world(self, s, d) -> tuple[np.ndarray, np.ndarray]:
        """World points (..., 2) and centreline headings (...) of road-frame coordinates ``s``, ``d``."""
        s, d = np.broadcast_arrays(np.asarray(s, dtype=np.float64), np.asarray(d, dtype=np.float64))
        x0, y0, h0 = self.start
        k = self.curvature
        if abs(k) < 1e-12:
            c, sn = math.cos(h0), math.sin(h0)
            xy = np.stack([x0 + s * c - d * sn, y0 + s * sn + d * c], axis=-1)
            return xy, np.full(s.shape, h0)
        cx, cy = x0 - math.sin(h0) / k, y0 + math.cos(h0) / k
        theta = h0 - math.pi / 2.0 + k * s
        rho = 1.0 / k - d
        xy = np.stack([cx + rho * np.cos(theta), cy + rho * np.sin(theta)], axis=-1)
        return xy, h0 + k * s

    def map_points(self, pts: np.ndarray) -> np.ndarray:
        """Road-frame points (N, 2) to world points (N, 2)."""
        return self.to_world(pts[:, 0], pts[:, 1])[0]

    @property
    def end(self) -> np.ndarray:
        """World pose (3,) at the end of the section."""
        xy, h = self.to_world(self.length, 0.0)
        return np.array([xy[0], xy[1], float(h)])

    def step(self, tolerance: float = 0.01) -> float:
        """Road-frame spacing of mapped points so that straight chords stay within ``tolerance`` metres of
        the true curve (half the chord whose sagitta on the centreline is ``tolerance``; inf if straight)."""
        k = abs(self.curvature)
        return math.inf if k < 1e-12 else max(0.25, 0.5 * math.sqrt(8.0 * tolerance / k))


def densify(pts: np.ndarray, step: float, closed: bool = False) -> np.ndarray:
    """Insert points so that no edge of the chain (or ring, if ``closed``) is longer than ``step``."""
    if not math.isfinite(step):
        return pts
    chain = np.vstack([pts, pts[:1]]) if closed else pts
    out, _ = subdivide(np.hstack([chain[:-1], chain[1:]]), step)
    return out if closed else np.vstack([out, chain[-1:]])


def subdivide(seg: np.ndarray, step: float) -> tuple[np.ndarray, np.ndarray]:
    """Points (N, 2) at most ``step`` apart along segments (S, 4) x0, y0, x1, y1, each segment from its
    start up to but not including its end, and the index (N,) of the segment of each point."""
    n = np.maximum(1, np.ceil(np.hypot(seg[:, 2] - seg[:, 0], seg[:, 3] - seg[:, 1]) / step).astype(np.int64))
    i = np.repeat(np.arange(len(seg)), n)
    u = (np.arange(len(i)) - np.repeat(np.cumsum(n) - n, n)) / n[i]
    return seg[i, :2] + u[:, None] * (seg[i, 2:] - seg[i, :2]), i


def map_objects(objs, frame: RoadFrame) -> list:
    """Static objects and volumes (road frame) placed by ``frame`` into the world frame, in one batch.

    On an arc, outlines are first densified (:meth:`RoadFrame.step`) so that they bend with the road.
    """
    step = frame.step()
    outlines = []
    for o in objs:
        if isinstance(o, Circle):
            outlines.append(o.center[None, :])
        else:
            outlines.append(densify(o.points, step, closed=not isinstance(o, Polyline)))
    if not outlines:
        return []
    sizes = np.cumsum([len(p) for p in outlines])[:-1]
    mapped = np.split(frame.map_points(np.vstack(outlines)), sizes)
    out = []
    for o, pts in zip(objs, mapped, strict=True):
        if isinstance(o, Circle):
            out.append(Circle(pts[0], o.radius, o.reflectivity, o.kind))
        elif isinstance(o, Volume):
            out.append(Volume(o.type, pts, o.density, o.reflectivity))
        else:
            out.append(type(o)(pts, o.reflectivity, o.kind))
    return out
