"""Circuits: long routes that chain family sections, like the paper's Plaisir, Amsterdam and KITTI-01 runs.

A circuit is one :class:`~scenes.model.WaypointTrajectory` through a chain of *sections*. A road section
lays out a family (roadside, tunnel, urban, ...) in its road frame and maps it onto a straight line or a
circular arc of the route (:class:`~scenes.families._base.RoadFrame`); a roundabout section is a
``concentric-arcs`` island and ring that the route enters, drives around and leaves tangentially. Each
section keeps its family name and Figure 1 label: ``scene.params["sections"]`` lists them with their
arc-length interval ``[start, end)`` of the route (see :func:`scenes.registry.section_at`).

A circuit is built in two steps. The *plan* (:func:`_draw_plan`) is drawn from its own random stream: the
family of each section in turn, its full-size length and bend, its parameter overrides and the seed of its
own stream (its road fit, family parameters and layout), and each roundabout's radii and exit heading; it
holds the sections a drive of ``frames / scale`` frames goes through, from the first up to the one the
last frames are in. The *layout* then builds the route through every planned section, in order.

Scale: the ``scale`` parameter, in (0, 1], makes the circuit the full-size circuit of
``round(frames / scale)`` frames shrunk to ``frames``: the same sections, in the same order, with the same
parameters, each road section shortened by one factor (:func:`_shrink`) so that the plan fits the route of
``frames`` frames, the last section starting where the same fraction of the drive is done. Curvatures stay
(road sections turn less) and roundabouts keep their size (a smaller one would hardly be a roundabout), so
road sections shrink a little more than ``scale`` where there are roundabouts.
Every section keeps at least :data:`MIN_SECTION_FRAMES` frames of the drive; a scale too small for that is
a :class:`~slamfd.core.errors.SceneError` that names the least frame count. ``DatasetSpec.scaled`` (``slamfd
generate PRESET --scale F``) sets it for circuit sequences. At scale 1 the layout follows the plan as is.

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

from slamfd.core.bounds import MAX_SPEED
from slamfd.core.errors import key_error

from .families import _base as base
from .families import arcs, poles, roads, traffic
from .families._base import CLEARANCE, FRAME_DT, ROUTE_TAIL, Param, ParamSpec, RoadFrame
from .families.urban import URBAN, urban_layout
from .families.vegetation import VEGETATION, vegetation_layout
from .model import Circle, Polyline, Scene, Volume, WaypointTrajectory, wrap_angle

#: The route heads within this many degrees of the circuit's overall direction, so it never turns back
#: over itself.
HEADING_BAND = math.radians(75.0)
#: A roundabout takes the route this far around its ring at least, and at most ``360 -`` this, degrees.
MIN_SWEEP = math.radians(40.0)
#: Every section of a circuit, however shrunk (``scale``), lasts at least this many frames of the drive.
MIN_SECTION_FRAMES = 2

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


@dataclass(frozen=True)
class _Ring:
    """A planned roundabout: island and ring radii, the radius driven around, the radius of the turns onto
    and off the ring, the curb reflectivity and the exit heading it aims at (in the heading band)."""

    inner: float
    outer: float
    drive: float
    rho: float
    reflectivity: float
    exit: float

    @property
    def a(self) -> float:
        """Distance from the centre to where the turn onto the ring starts."""
        return math.sqrt(self.drive**2 + 2.0 * self.drive * self.rho)

    @property
    def beta(self) -> float:
        return math.atan2(self.rho, self.a)

    @property
    def lead(self) -> float:
        """The straight either side of the turns, so that the sections either side end outside the ring."""
        return max(1.0, self.outer + 3.0 - self.a)

    def sweep(self, heading: float) -> float:
        """How far around the ring (radians) the route entering at ``heading`` goes: to the planned exit
        heading, but within [MIN_SWEEP, 2 pi - MIN_SWEEP]. Entered at another heading than planned (the
        roads of a shrunk circuit turn less), the route goes another way around to the same exit heading,
        or as near it as those bounds allow (still in the heading band)."""
        sweep = (self.exit - 2.0 * self.beta - heading - math.pi) % (2.0 * math.pi)
        return min(max(sweep, MIN_SWEEP), 2.0 * math.pi - MIN_SWEEP)

    def exit_heading(self, heading: float, sweep: float) -> float:
        return float(wrap_angle(heading + math.pi + 2.0 * self.beta + sweep))

    def length(self, sweep: float) -> float:
        """Route length through the roundabout: lead, turn onto the ring, around it, turn off, lead."""
        return 2.0 * self.lead + 2.0 * self.rho * math.atan2(self.a, self.rho) + self.drive * sweep


def _draw_ring(rng: np.random.Generator, heading: float) -> _Ring:
    inner = rng.uniform(6.0, 20.0)
    outer = inner + rng.uniform(7.0, 10.0)
    drive = inner + (outer - inner) * rng.uniform(0.4, 0.6)
    rho = rng.uniform(6.0, 12.0)
    beta = math.atan2(rho, math.sqrt(drive**2 + 2.0 * drive * rho))
    exit_heading = _exit_heading(rng, heading, beta)
    return _Ring(
        float(inner), float(outer), float(drive), float(rho), float(rng.uniform(0.2, 0.8)), exit_heading
    )


class _Builder:
    """Chains sections from the origin heading +x, keeping the route and every section's geometry."""

    def __init__(self, speed: float):
        self.speed = speed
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

        self.sections.append(
            {
                "family": family,
                "start": self.s,
                "end": self.s + length,
                "label": int(FAMILIES[family].label(params)),
                **extra,
                "params": params,
            }
        )
        self.s += length
        return len(self.sections) - 1

    def road_section(
        self,
        family: str,
        length: float,
        curvature: float,
        overrides: dict,
        traffic_spec: traffic.Traffic | None,
        rng: np.random.Generator,
    ) -> None:
        """Lay out ``family`` (its parameters and geometry drawn from the section's own ``rng``)."""
        layout, spec = _LAYOUTS[family]
        p = spec.resolve(rng, {**overrides, "speed": self.speed})  # the labels may depend on it
        frame = RoadFrame(self.pose.copy(), length, curvature)
        parts = layout(rng, p, 0.0, length)
        n = max(1, math.ceil(length / min(2.0, frame.step()))) if curvature else 1  # a line needs its end
        route, _ = frame.to_world(np.linspace(0.0, length, n + 1)[1:], 0.0)
        s_start = self.s
        poly_len = self._append_route(route)
        del p["frames"]  # the circuit's
        index = self._record(
            family, poly_len, p, curvature=curvature, traffic=traffic_spec.density if traffic_spec else 0.0
        )
        self.objects += [(o, index) for o in base.map_objects([*parts.static, *parts.volumes], frame)]
        self.road.append((s_start, poly_len, frame, traffic_spec))
        self.pose = frame.end

    def roundabout(self, ring: _Ring, sweep: float, road_half_width: float, reach: float = 0.0) -> None:
        """Drive into ``ring``, counter-clockwise ``sweep`` radians around it, and out along a road.

        The roads meet the roundabout radially: the route runs straight at the centre, turns right onto
        the ring on an arc of radius ``rho`` tangent to both, drives around, and leaves the same way. The
        road out runs on until the route is ``reach`` long, if that is farther.
        """
        x, y, h = self.pose
        inner, outer, drive, rho = ring.inner, ring.outer, ring.drive, ring.rho
        a, beta, lead = ring.a, ring.beta, ring.lead
        lead_out = lead + max(0.0, reach - self.s - ring.length(sweep) + 1.0) if reach else lead
        u = np.array([math.cos(h), math.sin(h)])
        center = np.array([x, y]) + (lead + a) * u
        h_out = h + math.pi + 2.0 * beta + sweep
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
            (center + (a + lead_out) * u_out)[None, :],
        ]
        route = np.vstack(parts)
        poly_len = self._append_route(route)
        # the ring, with openings where the roads come in and go out
        rim = arcs.ring(center, outer)[:-1]
        access = np.vstack([[x, y], parts[1], parts[3], route[-1:]])
        from scipy.spatial import cKDTree  # here: a spec without circuits never loads scipy

        near = cKDTree(base.densify(access, 0.5)).query(rim)[0]
        refl = ring.reflectivity
        params = {
            "radii": [float(inner), float(outer)],
            "drive_radius": float(drive),
            "turn": float(math.degrees(sweep)),
            "reflectivity": refl,
        }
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
        if MIN_SWEEP <= sweep <= 2.0 * math.pi - MIN_SWEEP:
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
    from scipy.spatial import cKDTree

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
            out += [
                (piece, sec)
                for piece in _cut(obj, k, owner, on_road, near, samples, discs, section, clearance)
            ]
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
        return {
            "side": side,
            "offset": edge + shoulder(),
            "offset2": other + shoulder(),
            "roadside_offset": other + shoulder(2.0, 8.0),
        }
    if family == "vegetation":
        return {"hedge_offset": max(left, right) + shoulder(1.0, 3.0)}
    if family == "mobile-objects":
        return {
            "lanes": lanes.same,
            "oncoming": lanes.oncoming,
            "lane_width": lanes.width,
            "median": lanes.median,
            "ego_lane": lanes.ego,
        }
    return {}


def _bend(heading: float, curvature: float, length: float) -> float:
    """``curvature``, or its opposite, or 0: the first that keeps the heading at the end of ``length`` in
    the heading band."""
    for cand in (curvature, -curvature):
        if abs(heading + cand * length) <= HEADING_BAND:
            return float(cand)
    return 0.0


def _curvature(rng: np.random.Generator, plan: Plan, heading: float, length: float) -> float:
    if rng.random() >= plan.bend:
        return 0.0
    k = 1.0 / math.exp(rng.uniform(*np.log(plan.radius)))
    return _bend(heading, k if rng.random() < 0.5 else -k, length)


@dataclass(frozen=True)
class _Step:
    """One planned section: its family, and for a road section its full-size length (m) and curvature
    (1/m), its parameter overrides and the seed of its own stream; for a roundabout its ring."""

    family: str
    length: float = 0.0
    curvature: float = 0.0
    extra: dict = field(default_factory=dict)
    seed: int = 0
    ring: _Ring | None = None


def _draw_plan(rng: np.random.Generator, plan: Plan, drive: float, least: float) -> list[_Step]:
    """The sections of a full-size circuit that drives ``drive`` metres: drawn until the next one would
    start less than ``least`` metres before the end of the drive."""
    families = list(plan.weights)
    weights = np.array([plan.weights[f] for f in families], dtype=np.float64)
    weights /= weights.sum()
    steps: list[_Step] = []
    s = heading = 0.0
    previous, first = None, plan.start
    while not steps or s < drive - least:
        if first is not None:
            family, extra = first
            first = None
        else:
            family = families[int(rng.choice(len(families), p=weights))]
            while family == previous == "concentric-arcs":
                family = families[int(rng.choice(len(families), p=weights))]
            extra = plan.overrides.get(family, lambda r: {})(rng)
        previous = family
        seed = int(rng.integers(2**63))
        if family == "concentric-arcs":
            ring = _draw_ring(rng, heading)
            sweep = ring.sweep(heading)
            s += ring.length(sweep)
            heading = ring.exit_heading(heading, sweep)
            steps.append(_Step(family, seed=seed, ring=ring))
            continue
        length = float(rng.uniform(*plan.lengths[family]))
        curvature = 0.0 if family == "urban" else _curvature(rng, plan, heading, length)
        steps.append(_Step(family, length, curvature, dict(extra), seed))
        s += length
        heading += curvature * length
    return steps


def _course(steps: list[_Step], factor: float) -> list[tuple[float, float, float]]:
    """Each section's (length, turn, start heading) with road sections ``factor`` times their full-size
    length; the turn is a road section's curvature, a roundabout's sweep (radians)."""
    out = []
    heading = 0.0
    for st in steps:
        if st.ring is not None:
            sweep = st.ring.sweep(heading)
            out.append((st.ring.length(sweep), sweep, heading))
            heading = st.ring.exit_heading(heading, sweep)
        else:
            length = st.length * factor if factor != 1.0 else st.length
            k = _bend(heading, st.curvature, length)
            out.append((length, k, heading))
            heading += k * length
    return out


def _shrink(steps: list[_Step], frames: int, full: int, step: float) -> list | None:
    """The :func:`_course` of the plan of a ``full``-frame circuit shrunk to ``frames`` frames of ``step``
    metres, or None when its sections do not fit.

    Road sections shrink by one factor, found by fixed-point iteration (a roundabout's length depends a
    little on the heading it is entered at), so that the last section starts at the same fraction of the
    drive as in the full-size circuit, and at least :data:`MIN_SECTION_FRAMES` frames before its end; it
    fits when every section but the last is at least that many frames long.
    """
    if frames == full:
        return _course(steps, 1.0)
    least, drive = MIN_SECTION_FRAMES * step, frames * step
    body = steps[:-1]
    start = sum(length for length, _, _ in _course(steps, 1.0)[:-1])
    target = min(start * frames / full, drive - least)
    roads = sum(st.length for st in body if st.ring is None)
    factor = frames / full
    if roads > 0.0:
        for _ in range(100):
            course = _course(steps, factor)
            rings = sum(c[0] for c, st in zip(course[:-1], body, strict=True) if st.ring is not None)
            new = (target - rings) / roads
            if new <= 0.0:
                return None
            done = abs(new - factor) <= 1e-12 * factor
            factor = new
            if done:
                break
    course = _course(steps, factor)
    lengths = [c[0] for c in course[:-1]]
    if any(length < least for length in lengths) or sum(lengths) > drive - least + 1e-6:
        return None
    return course


def _least_frames(steps: list[_Step], full: int, step: float) -> int:
    """The fewest frames the plan of a ``full``-frame circuit shrinks to (:func:`_shrink`)."""
    lo, hi = 1, full
    while lo < hi:
        mid = (lo + hi) // 2
        if _shrink(steps, mid, full, step) is None:
            lo = mid + 1
        else:
            hi = mid
    return lo


def build_circuit(
    name: str,
    rng: np.random.Generator,
    plan: Plan,
    p: dict,
    lanes: traffic.Lanes,
    density: float,
    truck_fraction: float = 0.15,
) -> Scene:
    """Lay out the sections of ``plan`` that a full-size circuit of ``round(frames / scale)`` frames drives
    through, shrunk to ``p["frames"]`` frames at ``p["speed"]`` (``p["scale"]``, default 1).

    The plan comes from a stream spawned from ``rng`` (each section's parameters and layout from its own
    seed in it), so it is the same at every scale; the traffic comes from ``rng``.

    Raises
    ------
    SceneError
        When the scale is too small for the sections to fit, naming the fewest frames they fit in.
    """
    speed, frames, scale = p["speed"], p["frames"], float(p.get("scale", 1.0))
    step = speed * FRAME_DT
    full = max(frames, round(frames / scale))
    steps = _draw_plan(rng.spawn(1)[0], plan, full * step, MIN_SECTION_FRAMES * step)
    course = _shrink(steps, frames, full, step)
    if course is None:
        least = _least_frames(steps, full, step)
        raise key_error(
            name,
            "params.scale",
            float(f"{scale:.3g}"),  # a spec's --scale, times its rounding to whole frames
            f"the {len(steps)} sections of the full-size circuit ({full} frames) do not fit in "
            f"{frames} frame{'s' if frames != 1 else ''} with {MIN_SECTION_FRAMES} frames or more each; "
            f"they need at least {least} frames (scale >= {least / full:.3g})",
        )
    need = frames * step + ROUTE_TAIL
    b = _Builder(speed)
    road_traffic = traffic.Traffic(lanes, density, truck_fraction)
    dense = (
        traffic.Traffic(lanes, min(4.0 * density + 20.0, 80.0), truck_fraction)
        if plan.dense
        else road_traffic
    )
    half_width = max(lanes.left_edge, -lanes.right_edge)
    for i, (st, (length, turn, heading)) in enumerate(zip(steps, course, strict=True)):
        reach = need if i == len(steps) - 1 else 0.0  # the last section runs on to the end of the route
        if st.ring is not None:
            b.roundabout(st.ring, turn, half_width, reach)
            continue
        if reach:
            length = max(length, reach - b.s + 1.0)
            turn = _bend(heading, st.curvature, length)
        section_rng = np.random.default_rng(st.seed)
        carries = st.family in plan.traffic_families
        spec = (dense if st.family == "mobile-objects" else road_traffic) if carries else None
        overrides = {**(_fit_to_road(st.family, lanes, section_rng) if carries else {}), **st.extra}
        b.road_section(st.family, length, turn, overrides, spec, section_rng)

    route = np.vstack(b.points)
    objects = _clear_route(b.objects, route, b.discs, CLEARANCE - 0.25)
    static = tuple(o for o, _ in objects if not isinstance(o, Volume))
    volumes = tuple(o for o, _ in objects if isinstance(o, Volume))
    mobile = _traffic_boxes(rng, b.road, speed, frames * FRAME_DT)
    params = {**p, "lanes": _lanes_dict(lanes), "sections": b.sections}
    return Scene(
        name=name,
        static=static,
        volumes=volumes,
        mobile=tuple(mobile),
        trajectory=WaypointTrajectory(route, speed=speed, frames=frames),
        family=name,
        params=params,
    )


def _lanes_dict(lanes: traffic.Lanes) -> dict:
    return {
        "same": lanes.same,
        "ego": lanes.ego,
        "oncoming": lanes.oncoming,
        "width": lanes.width,
        "median": lanes.median,
    }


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
        Param("speed", "vehicle speed", float, default=speed, gt=0, le=MAX_SPEED, unit="m/s"),
        Param(
            "traffic",
            "traffic density on the roads that carry traffic",
            low=density[0],
            high=density[1],
            ge=0,
            unit="vehicles/km/lane",
        ),
        Param(
            "scale",
            "shrink factor: the full-size circuit of round(frames / scale) frames, every section shortened",
            float,
            default=1.0,
            gt=0,
            le=1,
        ),
        *extra,
    )


_LANES = Param("lanes", "highway lanes in each direction", int, low=2, high=3, ge=1, le=6)

PLAISIR = ParamSpec("plaisir-like", _circuit_params(20501, 8.5, (2.0, 8.0)))
AMSTERDAM = ParamSpec("amsterdam-like", _circuit_params(15911, 22.0, (8.0, 30.0), (_LANES,)))
KITTI01 = ParamSpec("kitti01-like", _circuit_params(1101, 22.0, (8.0, 25.0), (_LANES,)))

_RURAL = frozenset(
    {"roadside", "converging-roadsides", "parallel-walls", "repetitive-poles", "vegetation", "mobile-objects"}
)
_HIGHWAY = frozenset(
    {"roadside", "converging-roadsides", "parallel-walls", "tunnel", "repetitive-poles", "mobile-objects"}
)

_PLAISIR_PLAN = Plan(
    start=("urban", {"carpark_fraction": 0.8, "rows": 1}),
    weights={
        "roadside": 0.28,
        "vegetation": 0.18,
        "concentric-arcs": 0.15,
        "urban": 0.10,
        "parallel-walls": 0.08,
        "converging-roadsides": 0.08,
        "repetitive-poles": 0.07,
        "mobile-objects": 0.06,
    },
    lengths={
        "roadside": (300, 1200),
        "vegetation": (200, 800),
        "urban": (250, 700),
        "parallel-walls": (200, 600),
        "converging-roadsides": (150, 400),
        "repetitive-poles": (150, 400),
        "mobile-objects": (200, 600),
    },
    bend=0.5,
    radius=(150.0, 1200.0),
    traffic_families=_RURAL,
    dense=True,
    overrides={
        "roadside": lambda r: {"boulder": bool(r.random() < 0.3)},
        "vegetation": lambda r: {"dust": bool(r.random() < 0.6)},
        "mobile-objects": lambda r: {"static_in_range": bool(r.random() < 0.5)},
    },
)

_AMSTERDAM_PLAN = Plan(
    start=None,
    weights={
        "mobile-objects": 0.35,
        "parallel-walls": 0.2,
        "roadside": 0.2,
        "converging-roadsides": 0.15,
        "tunnel": 0.05,
        "repetitive-poles": 0.05,
    },
    lengths={
        "mobile-objects": (600, 3000),
        "parallel-walls": (400, 1500),
        "roadside": (400, 1500),
        "converging-roadsides": (200, 500),
        "tunnel": (300, 1200),
        "repetitive-poles": (200, 600),
    },
    bend=0.5,
    radius=(500.0, 3000.0),
    traffic_families=_HIGHWAY,
    overrides={
        "mobile-objects": lambda r: {"static_in_range": bool(r.random() < 0.5)},
        "roadside": lambda r: {"kind": "guardrail"},
        "parallel-walls": lambda r: {"kind": "guardrail"},
    },
)

_KITTI_PLAN = Plan(
    start=None,
    weights={"mobile-objects": 0.45, "converging-roadsides": 0.3, "roadside": 0.15, "parallel-walls": 0.1},
    lengths={
        "mobile-objects": (200, 600),
        "converging-roadsides": (150, 350),
        "roadside": (150, 400),
        "parallel-walls": (150, 400),
    },
    bend=0.4,
    radius=(400.0, 2000.0),
    traffic_families=_HIGHWAY,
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
    return build_circuit(
        "amsterdam-like", rng, _AMSTERDAM_PLAN, p, _highway_lanes(rng, p["lanes"]), p["traffic"]
    )


def kitti01_like(rng: np.random.Generator, **params) -> Scene:
    """A highway with exits and traffic, about 1100 frames like KITTI odometry sequence 01."""
    p = KITTI01.resolve(rng, params)
    return build_circuit("kitti01-like", rng, _KITTI_PLAN, p, _highway_lanes(rng, p["lanes"]), p["traffic"])


__all__ = [
    "AMSTERDAM",
    "KITTI01",
    "PLAISIR",
    "amsterdam_like",
    "build_circuit",
    "kitti01_like",
    "plaisir_like",
]
