"""Circuits: long routes that chain family sections, like the paper's Plaisir, Amsterdam and KITTI-01 runs.

A circuit is one :class:`~scenes.model.WaypointTrajectory` through a chain of *sections*. A road section
lays out a family (roadside, tunnel, urban, ...) in its road frame and maps it onto a straight line or a
circular arc of the route (:class:`~scenes.families._base.RoadFrame`); a roundabout section is a
``concentric-arcs`` island and ring that the route enters, drives around and leaves tangentially. Each
section keeps its family name and Figure 1 label: ``scene.params["sections"]`` lists them with their
arc-length interval ``[start, end)`` of the route (see :func:`scenes.registry.section_at`).

Traffic runs along consecutive sections that share a lane layout (:mod:`scenes.families.traffic`): every car
is one box per section it drives through while it is within reach of the vehicle, each with an ``active``
window. Where sections meet at an angle, or the route passes near an earlier section, any geometry that
would stand on the road is cut away (:func:`_clear_route`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import shapely
from scipy.spatial import cKDTree

from .families import _base as base
from .families import arcs, poles, roads, traffic
from .families._base import CLEARANCE, FRAME_DT, ROUTE_TAIL, Param, ParamSpec, RoadFrame
from .families.urban import URBAN, urban_layout
from .families.vegetation import VEGETATION, vegetation_layout
from .model import Circle, Polyline, Scene, Volume, WaypointTrajectory, wrap_angle

#: The route heads within this many degrees of the circuit's overall direction, so it never turns back
#: over itself.
HEADING_BAND = math.radians(75.0)

#: Layout function and parameter spec of each family that can be a road section.
_LAYOUTS = {
    "roadside": (roads.roadside_layout, roads.ROADSIDE),
    "converging-roadsides": (roads.converging_layout, roads.CONVERGING),
    "parallel-walls": (roads.parallel_layout, roads.PARALLEL),
    "tunnel": (roads.tunnel_layout, roads.TUNNEL),
    "repetitive-poles": (poles.poles_layout, poles.POLES),
    "vegetation": (vegetation_layout, VEGETATION),
    "mobile-objects": (traffic.mobile_layout, traffic.MOBILE),
    "urban": (urban_layout, URBAN),
}


@dataclass(frozen=True)
class Plan:
    """How a circuit is drawn.

    Attributes
    ----------
    start : the first section's family and parameter overrides (or None).
    weights : family -> weight of the next section's draw (``concentric-arcs`` is a roundabout).
    lengths : family -> (low, high) section length, metres.
    bend : probability that a road section is an arc; ``radius`` its (low, high) radius range, log-uniform.
    traffic_families : families whose sections carry the circuit's traffic.
    dense : ``mobile-objects`` sections carry denser traffic than the rest (else the same, so that cars
        drive on from one section to the next).
    overrides : family -> callable ``(rng) -> dict`` of parameter overrides for the section.
    """

    start: tuple | None
    weights: dict
    lengths: dict
    bend: float
    radius: tuple[float, float]
    traffic_families: frozenset
    dense: bool = False
    overrides: dict = field(default_factory=dict)


# -------------------------------------------------------------------------------------------- builder


class _Builder:
    """Chains sections from the origin heading +x, keeping the route and every section's geometry."""

    def __init__(self, rng: np.random.Generator, speed: float):
        self.rng, self.speed = rng, speed
        self.pose = np.zeros(3)
        self.points = [np.zeros((1, 2))]
        self.s = 0.0
        self.sections: list[dict] = []
        self.objects: list = []  # (object, section index)
        self.discs: list = []  # (centre, radius, section index): roundabouts keep other geometry out
        self.road: list = []  # (s_start, length, frame, traffic or None) of every road section

    def _append_route(self, pts: np.ndarray) -> float:
        """Append route points (not repeating the current end); return the polyline length added."""
        chain = np.vstack([self.points[-1][-1:], pts])
        length = float(np.hypot(*np.diff(chain, axis=0).T).sum())
        self.points.append(pts)
        return length

    def _record(self, family: str, length: float, params: dict, **extra) -> int:
        from .registry import FAMILIES  # the registry imports this module

        self.sections.append({
            "family": family, "start": self.s, "end": self.s + length,
            "label": int(FAMILIES[family].label(params)), **extra, "params": params,
        })
        self.s += length
        return len(self.sections) - 1

    def road_section(self, family: str, length: float, curvature: float, overrides: dict,
                     traffic_spec: traffic.Traffic | None) -> None:
        layout, spec = _LAYOUTS[family]
        p = spec.resolve(self.rng, {**overrides, "speed": self.speed})  # the labels may depend on it
        frame = RoadFrame(self.pose.copy(), length, curvature)
        parts = layout(self.rng, p, 0.0, length)
        n = max(1, math.ceil(length / min(2.0, frame.step()))) if curvature else 1  # a line needs its end
        route, _ = frame.to_world(np.linspace(0.0, length, n + 1)[1:], 0.0)
        s_start = self.s
        poly_len = self._append_route(route)
        del p["frames"]  # the circuit's
        index = self._record(family, poly_len, p, curvature=curvature,
                             traffic=traffic_spec.density if traffic_spec else 0.0)
        self.objects += [(o, index) for o in base.map_objects([*parts.static, *parts.volumes], frame)]
        self.road.append((s_start, poly_len, frame, traffic_spec))
        self.pose = frame.end

    def roundabout(self, road_half_width: float) -> None:
        """Drive into a roundabout, counter-clockwise around it, and out along a road in the heading band.

        The roads meet the roundabout radially: the route runs straight at the centre, turns right onto
        the ring on an arc of radius ``rho`` tangent to both, drives around, and leaves the same way.
        """
        rng = self.rng
        x, y, h = self.pose
        inner = rng.uniform(6.0, 20.0)
        outer = inner + rng.uniform(7.0, 10.0)
        drive = inner + (outer - inner) * rng.uniform(0.4, 0.6)
        rho = rng.uniform(6.0, 12.0)
        a = math.sqrt(drive**2 + 2.0 * drive * rho)  # centre to where the turn onto the ring starts
        beta = math.atan2(rho, a)
        lead = max(1.0, outer + 3.0 - a)  # the sections either side end outside the ring
        u = np.array([math.cos(h), math.sin(h)])
        center = np.array([x, y]) + (lead + a) * u
        h_out = _exit_heading(rng, h, beta)
        sweep = (h_out - 2.0 * beta - h - math.pi) % (2.0 * math.pi)
        u_out = np.array([math.cos(h_out), math.sin(h_out)])

        def right(v):
            return np.array([v[1], -v[0]])

        q_in = center - a * u + rho * right(u)
        q_out = center + a * u_out + rho * right(u_out)
        a_in = h + math.pi / 2.0  # angle of the entry arc's start seen from its centre
        a_ring = h + math.pi + beta
        a_exit = h_out - beta + math.pi
        parts = [
            (center - a * u)[None, :],
            arcs.ring(q_in, rho, a_in, a_in - math.atan2(a, rho))[1:],
            arcs.ring(center, drive, a_ring, a_ring + sweep)[1:],
            arcs.ring(q_out, rho, a_exit, a_exit - math.atan2(a, rho))[1:],
            (center + (a + lead) * u_out)[None, :],
        ]
        route = np.vstack(parts)
        poly_len = self._append_route(route)
        # the ring, with openings where the roads come in and go out
        rim = arcs.ring(center, outer)[:-1]
        access = np.vstack([[x, y], parts[1], parts[3], route[-1:]])
        near = cKDTree(base.densify(access, 0.5)).query(rim)[0]
        refl = float(rng.uniform(0.2, 0.8))
        params = {"radii": [float(inner), float(outer)], "drive_radius": float(drive),
                  "turn": float(math.degrees(sweep)), "reflectivity": refl}
        index = self._record("concentric-arcs", poly_len, params, curvature=1.0 / drive, traffic=0.0)
        self.objects.append((Circle(center, inner, refl, "curb"), index))
        for piece in _runs(rim, near > road_half_width + 1.0):
            self.objects.append((Polyline(piece, refl, "curb"), index))
        self.discs.append((center, outer + 1.0, index))
        self.pose = np.array([route[-1, 0], route[-1, 1], float(wrap_angle(h_out))])


def _exit_heading(rng: np.random.Generator, heading: float, beta: float) -> float:
    """An exit heading within the band whose way around the ring is between 40 and 320 degrees."""
    for _ in range(100):
        target = rng.uniform(-HEADING_BAND, HEADING_BAND)
        sweep = (target - 2.0 * beta - heading - math.pi) % (2.0 * math.pi)
        if math.radians(40.0) <= sweep <= math.radians(320.0):
            return float(target)
    return float(heading)


def _runs(ring_pts: np.ndarray, keep: np.ndarray) -> list[np.ndarray]:
    """The kept stretches of a closed ring of points, as open chains of at least 2 points."""
    if keep.all():
        return [np.vstack([ring_pts, ring_pts[:1]])]
    shift = int(np.flatnonzero(~keep)[0])  # start just after a removed point so no run wraps around
    pts, kp = np.roll(ring_pts, -shift, axis=0), np.roll(keep, -shift)
    out, cur = [], []
    for p, k in zip(pts, kp, strict=True):
        if k:
            cur.append(p)
        elif cur:
            out.append(np.array(cur))
            cur = []
    if cur:
        out.append(np.array(cur))
    return [r for r in out if len(r) >= 2]


# ------------------------------------------------------------------------------------------- clean-up


def _outline_points(objs: list, step: float = 1.5) -> tuple[np.ndarray, np.ndarray]:
    """Points (N, 2) along the outlines of ``objs`` (polylines, polygons, volumes) at most ``step`` apart,
    and the index (N,) into ``objs`` of the object of each point."""
    if not objs:
        return np.zeros((0, 2)), np.zeros(0, dtype=np.int64)
    segs = [o.segments() for o in objs]
    owner = np.repeat(np.arange(len(objs)), [len(s) for s in segs])
    seg = np.vstack(segs)
    pts, i = base.subdivide(seg, step)
    return np.vstack([pts, seg[:, 2:]]), np.concatenate([owner[i], owner])


def _clear_route(objects: list, route: np.ndarray, discs: list, clearance: float) -> list:
    """Cut away the geometry that stands on the route or inside another section's roundabout.

    ``objects`` are ``(object, section index)`` pairs, ``discs`` ``(centre, radius, section index)``.
    Every object is probed by points along its outline (a circle by its centre and radius): polylines in
    the way are cut, polygons, circles and vegetation in the way are dropped; dust may cover the road, but
    not another section's roundabout.
    """
    objs = [o for o, _ in objects]
    section = np.array([sec for _, sec in objects], dtype=np.int64)
    circle = np.array([isinstance(o, Circle) for o in objs], dtype=bool)
    dust = np.array([isinstance(o, Volume) and o.type == "dust" for o in objs], dtype=bool)
    shaped, round_ = np.flatnonzero(~circle), np.flatnonzero(circle)
    pts, which = _outline_points([objs[k] for k in shaped])
    pts = np.vstack([pts, np.array([objs[k].center for k in round_]).reshape(-1, 2)])
    owner = np.concatenate([shaped[which], round_])
    reach = np.concatenate([np.zeros(len(which)), [objs[k].radius for k in round_]])
    samples = base.densify(route, 1.0)
    dist, near = cKDTree(samples).query(pts, distance_upper_bound=clearance + reach.max(initial=0.0))
    on_road = (dist < clearance + reach) & ~dust[owner]
    in_disc = np.zeros(len(pts), dtype=bool)
    if discs:
        tree = cKDTree(pts)
        for centre, radius, sec in discs:
            i = np.array(tree.query_ball_point(centre, radius + reach.max(initial=0.0)), dtype=np.int64)
            hit = i[(np.hypot(*(pts[i] - centre).T) < radius + reach[i]) & (section[owner[i]] != sec)]
            in_disc[hit] = True
    blocked = set(np.unique(owner[on_road | in_disc]).tolist())
    out = []
    for k, (obj, sec) in enumerate(objects):
        if k not in blocked:
            out.append((obj, sec))
        elif isinstance(obj, Polyline):  # cut out the parts in the way; drop anything else
            out += [(piece, sec) for piece in _cut(obj, k, owner, on_road, near, samples, discs, section,
                                                   clearance)]
    return out


def _cut(line: Polyline, k: int, owner, on_road, near, samples, discs, section, clearance) -> list:
    """The pieces of ``line`` (object ``k``) outside the route corridor and the other sections' discs."""
    zones = [shapely.Point(c).buffer(r, quad_segs=16) for c, r, sec in discs if sec != section[k]]
    j = near[(owner == k) & on_road]
    if len(j):
        idx = np.unique(np.clip((j[:, None] + np.arange(-4, 5)).ravel(), 0, len(samples) - 1))
        zones.append(shapely.MultiPoint(samples[idx]).buffer(clearance + 0.5, quad_segs=8))
    rest = shapely.LineString(line.points).difference(shapely.union_all(zones))
    pieces = []
    for piece in getattr(rest, "geoms", [rest]):
        coords = np.asarray(piece.coords)
        if len(coords) >= 2 and piece.length > 0.5:
            pieces.append(Polyline(coords, line.reflectivity, line.kind))
    return pieces


# -------------------------------------------------------------------------------------------- circuits


def _fit_to_road(family: str, lanes: traffic.Lanes, rng: np.random.Generator) -> dict:
    """Parameter overrides that keep a section's geometry off a road of ``lanes``."""
    left, right = lanes.left_edge, -lanes.right_edge

    def shoulder(lo=1.0, hi=4.0):
        return float(rng.uniform(lo, hi))

    side = "left" if rng.random() < 0.5 else "right"
    edge = left if side == "left" else right
    other = right if side == "left" else left
    if family == "roadside":
        return {"side": side, "offset": edge + shoulder(), "boulder_offset": other + shoulder()}
    if family == "converging-roadsides":
        return {"straight_side": side, "near_offset": edge + shoulder(), "min_gap": other + shoulder()}
    if family in ("parallel-walls", "tunnel"):
        lo, hi = (0.8, 1.5) if family == "tunnel" else (1.0, 6.0)
        return {"left": left + shoulder(lo, hi), "right": right + shoulder(lo, hi)}
    if family == "repetitive-poles":
        return {"side": side, "offset": edge + shoulder(), "offset2": other + shoulder(),
                "roadside_offset": other + shoulder(2.0, 8.0)}
    if family == "vegetation":
        return {"hedge_offset": max(left, right) + shoulder(1.0, 3.0)}
    if family == "mobile-objects":
        return {"lanes": lanes.same, "oncoming": lanes.oncoming, "lane_width": lanes.width,
                "median": lanes.median, "ego_lane": lanes.ego}
    return {}


def _curvature(rng: np.random.Generator, plan: Plan, heading: float, length: float) -> float:
    if rng.random() >= plan.bend:
        return 0.0
    k = 1.0 / math.exp(rng.uniform(*np.log(plan.radius)))
    k = k if rng.random() < 0.5 else -k
    for cand in (k, -k):
        if abs(heading + cand * length) <= HEADING_BAND:
            return float(cand)
    return 0.0


def build_circuit(name: str, rng: np.random.Generator, plan: Plan, p: dict, lanes: traffic.Lanes,
                  density: float, truck_fraction: float = 0.15) -> Scene:
    """Chain sections of ``plan`` until the route is long enough for ``p["frames"]`` at ``p["speed"]``."""
    speed, frames = p["speed"], p["frames"]
    need = frames * speed * FRAME_DT + ROUTE_TAIL
    b = _Builder(rng, speed)
    road_traffic = traffic.Traffic(lanes, density, truck_fraction)
    dense = (traffic.Traffic(lanes, min(4.0 * density + 20.0, 80.0), truck_fraction) if plan.dense
             else road_traffic)
    families = list(plan.weights)
    weights = np.array([plan.weights[f] for f in families], dtype=np.float64)
    weights /= weights.sum()
    previous = None
    first = plan.start
    while b.s < need:
        if first is not None:
            family, extra = first
            first = None
        else:
            family = families[int(rng.choice(len(families), p=weights))]
            while family == previous == "concentric-arcs":
                family = families[int(rng.choice(len(families), p=weights))]
            extra = plan.overrides.get(family, lambda r: {})(rng)
        previous = family
        if family == "concentric-arcs":
            b.roundabout(max(lanes.left_edge, -lanes.right_edge))
            continue
        length = float(rng.uniform(*plan.lengths[family]))
        curvature = 0.0 if family == "urban" else _curvature(rng, plan, float(b.pose[2]), length)
        carries = family in plan.traffic_families
        spec = (dense if family == "mobile-objects" else road_traffic) if carries else None
        overrides = {**(_fit_to_road(family, lanes, rng) if carries else {}), **extra}
        b.road_section(family, length, curvature, overrides, spec)

    route = np.vstack(b.points)
    objects = _clear_route(b.objects, route, b.discs, CLEARANCE - 0.25)
    static = tuple(o for o, _ in objects if not isinstance(o, Volume))
    volumes = tuple(o for o, _ in objects if isinstance(o, Volume))
    mobile = _traffic_boxes(rng, b.road, speed, frames * FRAME_DT)
    params = {**p, "lanes": _lanes_dict(lanes), "sections": b.sections}
    return Scene(name=name, static=static, volumes=volumes, mobile=tuple(mobile),
                 trajectory=WaypointTrajectory(route, speed=speed, frames=frames), family=name, params=params)


def _lanes_dict(lanes: traffic.Lanes) -> dict:
    return {"same": lanes.same, "ego": lanes.ego, "oncoming": lanes.oncoming, "width": lanes.width,
            "median": lanes.median}


def _traffic_boxes(rng: np.random.Generator, road: list, speed: float, duration: float) -> list:
    """Boxes of the traffic of every run of consecutive road sections that share a traffic spec."""
    boxes, run, spec = [], [], None
    for s_start, length, frame, t in [*road, (None, None, None, None)]:
        if run and (t is not spec or s_start is None or abs(run[-1][0] + run[-1][1] - s_start) > 1e-6):
            a, z = run[0][0], run[-1][0] + run[-1][1]
            span = (max(0.0, (a - traffic.REACH) / speed), min(duration, (z + traffic.REACH) / speed))
            if span[1] > span[0]:
                cars = traffic.populate(rng, spec, speed, span)
                boxes += traffic.section_boxes(cars, run, speed, duration)
            run = []
        if t is not None:
            run.append((s_start, length, frame))
        spec = t
    return boxes


# ------------------------------------------------------------------------------------------- the three


def _circuit_params(frames: int, speed: float, density: tuple, extra=()) -> tuple:
    return (
        Param("frames", "frames to drive", int, default=frames, ge=1),
        Param("speed", "vehicle speed", float, default=speed, gt=0, unit="m/s"),
        Param("traffic", "traffic density on the roads that carry traffic", low=density[0], high=density[1],
              ge=0, unit="vehicles/km/lane"),
        *extra,
    )


_LANES = Param("lanes", "highway lanes in each direction", int, low=2, high=3, ge=1, le=6)

PLAISIR = ParamSpec("plaisir-like", _circuit_params(20501, 8.5, (2.0, 8.0)))
AMSTERDAM = ParamSpec("amsterdam-like", _circuit_params(15911, 22.0, (8.0, 30.0), (_LANES,)))
KITTI01 = ParamSpec("kitti01-like", _circuit_params(1101, 22.0, (8.0, 25.0), (_LANES,)))

_RURAL = frozenset({"roadside", "converging-roadsides", "parallel-walls", "repetitive-poles", "vegetation",
                    "mobile-objects"})
_HIGHWAY = frozenset({"roadside", "converging-roadsides", "parallel-walls", "tunnel", "repetitive-poles",
                      "mobile-objects"})

_PLAISIR_PLAN = Plan(
    start=("urban", {"carpark_fraction": 0.8, "rows": 1}),
    weights={"roadside": 0.28, "vegetation": 0.18, "concentric-arcs": 0.15, "urban": 0.10,
             "parallel-walls": 0.08, "converging-roadsides": 0.08, "repetitive-poles": 0.07,
             "mobile-objects": 0.06},
    lengths={"roadside": (300, 1200), "vegetation": (200, 800), "urban": (250, 700),
             "parallel-walls": (200, 600), "converging-roadsides": (150, 400), "repetitive-poles": (150, 400),
             "mobile-objects": (200, 600)},
    bend=0.5, radius=(150.0, 1200.0), traffic_families=_RURAL, dense=True,
    overrides={"roadside": lambda r: {"boulder": bool(r.random() < 0.3)},
               "vegetation": lambda r: {"dust": bool(r.random() < 0.6)},
               "mobile-objects": lambda r: {"static_in_range": bool(r.random() < 0.5)}},
)

_AMSTERDAM_PLAN = Plan(
    start=None,
    weights={"mobile-objects": 0.35, "parallel-walls": 0.2, "roadside": 0.2, "converging-roadsides": 0.15,
             "tunnel": 0.05, "repetitive-poles": 0.05},
    lengths={"mobile-objects": (600, 3000), "parallel-walls": (400, 1500), "roadside": (400, 1500),
             "converging-roadsides": (200, 500), "tunnel": (300, 1200), "repetitive-poles": (200, 600)},
    bend=0.5, radius=(500.0, 3000.0), traffic_families=_HIGHWAY,
    overrides={"mobile-objects": lambda r: {"static_in_range": bool(r.random() < 0.5)},
               "roadside": lambda r: {"kind": "guardrail"},
               "parallel-walls": lambda r: {"kind": "guardrail"}},
)

_KITTI_PLAN = Plan(
    start=None,
    weights={"mobile-objects": 0.45, "converging-roadsides": 0.3, "roadside": 0.15, "parallel-walls": 0.1},
    lengths={"mobile-objects": (200, 600), "converging-roadsides": (150, 350), "roadside": (150, 400),
             "parallel-walls": (150, 400)},
    bend=0.4, radius=(400.0, 2000.0), traffic_families=_HIGHWAY,
    overrides={"mobile-objects": lambda r: {"static_in_range": bool(r.random() < 0.4)}},
)


def _highway_lanes(rng: np.random.Generator, n: int) -> traffic.Lanes:
    ego, width, median = int(rng.integers(n)), float(rng.uniform(3.4, 3.7)), float(rng.uniform(2.0, 8.0))
    return traffic.Lanes(n, ego, n, width, median)


def plaisir_like(rng: np.random.Generator, **params) -> Scene:
    """About 14 km from a car park through roundabouts, dusty roads and rural roads with one roadside."""
    p = PLAISIR.resolve(rng, params)
    lanes = traffic.Lanes(1, 0, 1, float(rng.uniform(3.0, 3.5)), 0.0)
    return build_circuit("plaisir-like", rng, _PLAISIR_PLAN, p, lanes, p["traffic"], truck_fraction=0.05)


def amsterdam_like(rng: np.random.Generator, **params) -> Scene:
    """Highways with traffic, guardrails, exits and the odd tunnel."""
    p = AMSTERDAM.resolve(rng, params)
    return build_circuit("amsterdam-like", rng, _AMSTERDAM_PLAN, p, _highway_lanes(rng, p["lanes"]),
                         p["traffic"])


def kitti01_like(rng: np.random.Generator, **params) -> Scene:
    """A highway with exits and traffic, about 1100 frames like KITTI odometry sequence 01."""
    p = KITTI01.resolve(rng, params)
    return build_circuit("kitti01-like", rng, _KITTI_PLAN, p, _highway_lanes(rng, p["lanes"]), p["traffic"])


__all__ = ["AMSTERDAM", "KITTI01", "PLAISIR", "amsterdam_like", "build_circuit", "kitti01_like",
           "plaisir_like"]
