"""The ``random-world`` family: procedural worlds made of every family's primitives (domain randomization).

A random world is drawn whole from its seed, so that no family identity can be learnt: what stands along the
route, how far, how regular, how dense, and the factors that flip a label (the odometry, the scan rate and
log subsampling, the sensor noise and dropouts, the local-map length) all vary from one sequence to the next.
Its frames carry the objective labels only (the Figure 1 label is 0, "none"); ``scene.params["primitives"]``
lists the families whose primitives it used, so a leave-one-family-out split can hold out, with a family,
every random world built from its primitives.

Two variants (``variant``):

- ``road``: a car on a chain of straight and curved stretches (random length and curvature, the heading kept
  within 75 degrees of +x so the road never crosses itself). Each side of each stretch is one primitive:
  open land, a wall / guardrail / curb with random gaps (``roadside``; on both sides ``parallel-walls``,
  close on both sides ``tunnel``; on a curve ``concentric-arcs``), a slanted roadside
  (``converging-roadsides``), a row of poles at a random pitch with jitter (``repetitive-poles``), hedges or a
  dusty road (``vegetation``), facades with cross-street gaps and parked cars (``urban``), boulders
  (``roadside``). Traffic at a random density drives the lanes (``mobile-objects``). The sensor is the
  five-Lux rig.
- ``indoor``: a robot on a route planned through a building's free space (:mod:`scenes.routes`), turning at
  its corners within the platform's turn-rate limit. The building is a chain of corridor legs of random
  width, length and turn (some curved, some wide halls with pillar grids or rack rows with uprights), side
  rooms behind a wall with doorways whose doors are open, closed or missing, clutter (chairs and tables by
  their legs, boxes, cables), walking people (pairs of legs, kind ``person``) and glass panes in a share
  ``glass`` of the wall segments (:mod:`scenes.glass`, drawn last). The sensor is one SICK LMS-style
  scanner (180 degrees at 1 degree).

The per-sequence factors are parameters like any other (so they are recorded, and can be fixed); those
marked ``auto`` depend on the variant and are drawn from the seed unless given.
"""

from __future__ import annotations

import math

import numpy as np
import shapely
from shapely.ops import substring

from slamfd.core.errors import SceneError

from .families import _base as base
from .families._base import CLEARANCE, Param, ParamSpec, RoadFrame, line, rectangle, star_polygon
from .families.indoor import ROBOT_CLEARANCE
from .families.traffic import Lanes, Traffic
from .glass import glaze
from .model import Circle, Disc, Polygon, Polyline, Scene, Volume, WaypointTrajectory
from .profiles import FITTED_INDOOR, PROFILES
from .routes import ROUTE_STEP, plan_route, sample_inside

VARIANTS = ("road", "indoor")
#: Straight road before the route's start on the road variant, metres (the pre-roll drives back on it).
ROAD_LEAD = 150.0
#: Road beyond the route's end, metres.
ROAD_TAIL = 150.0
#: The road variant keeps its heading within this many radians of +x.
HEADING_BAND = math.radians(75.0)


def _auto(name: str, help: str, unit: str = "", type_=float, ge=None, gt=None, le=None) -> Param:
    return Param(name, help, type_, default=None, ge=ge, gt=gt, le=le, unit=unit)


RANDOM_WORLD = ParamSpec(
    "random-world",
    (
        base.FRAMES,
        _auto("speed", "platform speed (auto: road U(4, 25), indoor U(0.3, 1.2))", "m/s", gt=0),
        Param(
            "variant",
            "road (a car, five Lux) or indoor (a robot, one SICK LMS-style scanner)",
            str,
            choices=VARIANTS,
        ),
        _auto(
            "turn_rate",
            "the platform's turn-rate limit on a planned route (auto: indoor U(0.8, 2))",
            "rad/s",
            gt=0,
        ),
        _auto(
            "rate",
            "scan rate of the sensor before subsampling (auto: road U(8, 15), indoor U(5, 15))",
            "Hz",
            gt=0,
        ),
        Param(
            "subsample",
            "keep one scan in this many (the log's subsampling; the sweep stays)",
            int,
            low=1,
            high=3,
            ge=1,
            le=10,
        ),
        Param(
            "range_noise",
            "standard deviation of the range noise (indoor: mapped log-uniformly into the range fitted to "
            "real logs, scenes.profiles.FITTED_INDOOR)",
            low=0.005,
            high=0.06,
            log=True,
            ge=0,
            unit="m",
        ),
        Param(
            "dropout",
            "probability that a return is lost at random (indoor: mapped into the range fitted to real logs)",
            low=0.0,
            high=0.08,
            ge=0,
            le=0.9,
        ),
        Param(
            "odom_noise",
            "odometry translation error per metre travelled",
            low=0.005,
            high=0.10,
            log=True,
            ge=0,
        ),
        Param(
            "odom_yaw_noise",
            "odometry yaw error per metre travelled",
            low=0.0005,
            high=0.02,
            log=True,
            ge=0,
            unit="rad/m",
        ),
        Param(
            "odom_turn_noise", "odometry yaw error per radian turned", low=0.0, high=0.1, ge=0, unit="rad/rad"
        ),
        Param("odom_scale", "odometry scale bias", low=-0.05, high=0.05, gt=-1),
        Param(
            "odom_slip",
            "slip while turning (share of the turn lost, and sideways skid)",
            low=0.0,
            high=0.08,
            ge=0,
        ),
        Param(
            "odom_tail",
            "share of heavy-tailed odometry increments (8 times wider)",
            low=0.0,
            high=0.08,
            ge=0,
            le=0.9,
        ),
        Param(
            "prior_factor",
            "the motion prior's max_speed as a multiple of the speed",
            low=1.3,
            high=3.0,
            ge=1.0,
        ),
        Param("map_frames", "frames of the labels' local map", int, low=2, high=8, ge=1, le=20),
        Param("map_spacing", "travel between the local map's frames", low=0.3, high=1.6, ge=0, unit="m"),
        Param(
            "traffic",
            "road: traffic density (0 on 40 % of the worlds)",
            draw=lambda r: 0.0 if r.random() < 0.4 else float(r.uniform(5.0, 50.0)),
            ge=0,
            unit="vehicles/km/lane",
            text="0 (p=0.4) or U(5, 50)",
        ),
        Param("bend", "road: share of curved stretches", low=0.0, high=0.6, ge=0, le=1),
        Param("gaps", "share of a wall's length cut into gaps", low=0.0, high=0.4, ge=0, le=0.9),
        Param(
            "clutter",
            "indoor: clutter items (chairs, tables, boxes, cables) per 100 m2 of floor",
            low=0.0,
            high=6.0,
            ge=0,
        ),
        Param("people", "indoor: walking people per 100 m2 of floor", low=0.0, high=1.0, ge=0),
        Param(
            "glass",
            "indoor: fraction of the wall segments that hold a glass pane of 1-4 m (scenes.glass; drawn "
            "after the route, so the rest of the world stays that of the seed)",
            default=0.3,
            ge=0,
            le=1,
        ),
    ),
)

#: What the primitives of each side choice are, by family (for leave-one-family-out).
_SIDE_FAMILY = {
    "wall": "roadside",
    "slanted": "converging-roadsides",
    "poles": "repetitive-poles",
    "hedge": "vegetation",
    "buildings": "urban",
    "boulders": "roadside",
}
#: Walls on both sides of a stretch, each at most this far from the route (m), are a tunnel's primitive
#: (the ``tunnel`` family draws its walls 2.5 to 5 m from the route).
TUNNEL_REACH = 5.0
_SIDES = ("open", "wall", "slanted", "poles", "hedge", "buildings", "boulders")
_SIDE_WEIGHTS = np.array([0.12, 0.26, 0.08, 0.16, 0.12, 0.16, 0.10])


def random_world(rng: np.random.Generator, **params) -> Scene:
    """A procedural world of the ``road`` or ``indoor`` variant (see the module docstring)."""
    p = RANDOM_WORLD.resolve(rng, params)
    variant = p["variant"]
    # the variant's auto parameters: always drawn, so that giving one leaves the others' draws alone
    drawn = {
        "speed": rng.uniform(4.0, 25.0) if variant == "road" else rng.uniform(0.3, 1.2),
        "turn_rate": rng.uniform(0.8, 2.0),
        "rate": rng.uniform(8.0, 15.0) if variant == "road" else rng.uniform(5.0, 15.0),
    }
    for key, value in drawn.items():
        if p[key] is None:
            p[key] = float(value)
    if variant == "indoor":
        p.update(_fitted_noise(p, params))
    period = p["subsample"] / p["rate"]
    route_length = (p["frames"] + 2) * p["speed"] * period + 5.0
    if variant == "road":
        static, volumes, mobile, route, record = _road_world(rng, p, route_length, period)
        smoothing = 2.0
    else:
        for attempt in range(INDOOR_ATTEMPTS):  # a building without room for the route: draw another
            try:
                static, volumes, mobile, route, record = _indoor_world(rng, p, route_length, period)
                break
            except SceneError as err:
                if attempt == INDOOR_ATTEMPTS - 1:
                    raise SceneError(
                        f"random-world: no building of {INDOOR_ATTEMPTS} drawn had room for a route of "
                        f"{route_length:.0f} m ({err})"
                    ) from None
        record["building_attempts"] = attempt + 1
        smoothing = ROUTE_STEP
    return Scene(
        name="random-world",
        static=tuple(static),
        volumes=tuple(volumes),
        mobile=tuple(mobile),
        trajectory=WaypointTrajectory(route, speed=p["speed"], frames=p["frames"], smoothing=smoothing),
        sensor=_sensor(p),
        family="random-world",
        params={**p, **record},
    )


def _sensor(p: dict) -> dict:
    """The sequence's ``sensor:`` block: the variant's sensor with the drawn rate, noise and odometry."""
    indoor = p["variant"] == "indoor"
    block = dict(PROFILES["sick-lms"]) if indoor else {}
    fov = 180.0 if indoor else 110.0
    block.update(
        rate=p["rate"] / p["subsample"],
        sweep=fov / 360.0 / p["rate"],
        range_noise=p["range_noise"],
        dropout=p["dropout"],
        odom_noise=p["odom_noise"],
        odom_yaw_noise=p["odom_yaw_noise"],
        odom_turn_noise=p["odom_turn_noise"],
        odom_scale=p["odom_scale"],
        odom_slip=p["odom_slip"],
        odom_tail=p["odom_tail"],
        max_speed=p["prior_factor"] * p["speed"],
    )
    return block


def _fitted_noise(p: dict, given: dict) -> dict:
    """The indoor variant's range noise and dropout: each drawn value moved to the same quantile of the
    range fitted to real indoor scans (:data:`scenes.profiles.FITTED_INDOOR`, log-uniform for the noise),
    so the draws stay those of the seed; a value the caller gave is kept."""
    out = {}
    for key in ("range_noise", "dropout"):
        if key in given:
            continue
        par = RANDOM_WORLD._by_name[key]
        lo, hi = FITTED_INDOOR[key]
        if par.log and lo > 0:
            u = math.log(p[key] / par.low) / math.log(par.high / par.low)
            out[key] = float(lo * (hi / lo) ** u)
        else:
            out[key] = float(lo + (p[key] - par.low) / (par.high - par.low) * (hi - lo))
    return out


# ------------------------------------------------------------------------------------------------ road


def _pieces(rng: np.random.Generator, x0: float, x1: float, gaps: float):
    """[a, b] pieces of a wall along [x0, x1] with about a share ``gaps`` of its length cut out."""
    if gaps <= 0:
        yield x0, x1
        return
    mean_gap = rng.uniform(2.0, 15.0)
    mean_piece = mean_gap * (1.0 - gaps) / gaps
    x = x0
    while x < x1:
        b = min(x1, x + rng.exponential(mean_piece) + 0.5)
        yield x, b
        x = b + rng.exponential(mean_gap)


def _side_wall(rng, side, edge, off, refl, length, p, static, volumes) -> None:
    """A wall, guardrail or curb parallel to the road at ``off``, with gaps."""
    what = ("wall", "guardrail", "curb")[int(rng.integers(3))]
    for a, b in _pieces(rng, 0.0, length, p["gaps"]):
        static.append(Polyline(line(a, b, side * off), refl, what))


def _side_slanted(rng, side, edge, off, refl, length, p, static, volumes) -> None:
    """One wall from ``off`` to 3 to 25 m farther (or back), across the stretch."""
    far = off + rng.uniform(3.0, 25.0)
    ends = (off, far) if rng.random() < 0.5 else (far, off)
    static.append(Polyline(np.array([[0.0, side * ends[0]], [length, side * ends[1]]]), refl, "wall"))


def _side_poles(rng, side, edge, off, refl, length, p, static, volumes) -> None:
    """A row of poles at a pitch of 1 to 25 m (log-uniform), jittered."""
    pitch = math.exp(rng.uniform(math.log(1.0), math.log(25.0)))
    jitter = rng.uniform(0.0, 0.3) * pitch
    radius = float(rng.uniform(0.05, 0.3))
    for x in base.regular_positions(rng, 0.0, length, pitch, jitter):
        y = side * (off + radius + rng.uniform(0.0, 0.3))
        static.append(Circle((x, y), radius, refl, "pole"))


def _side_hedge(rng, side, edge, off, refl, length, p, static, volumes) -> None:
    """Vegetation volumes 1 to 3 m deep, with gaps."""
    depth, density = rng.uniform(1.0, 3.0), rng.uniform(1.5, 6.0)
    for a, b in _pieces(rng, 0.0, length, max(p["gaps"], 0.1)):
        if b - a > 1.0:
            ring = np.array([[a, off], [b, off], [b, off + depth], [a, off + depth]]) * [1.0, side]
            volumes.append(Volume("vegetation", ring if side > 0 else ring[::-1], density, refl * 0.5))


def _side_buildings(rng, side, edge, off, refl, length, p, static, volumes) -> None:
    """Buildings 15 to 60 m long set back from ``off``, and cars parked at the road's ``edge``."""
    x = rng.uniform(-10.0, 10.0)
    while x < length:
        w = rng.uniform(15.0, 60.0)
        a, b = max(x, 0.0), min(x + w, length)
        if b - a > 3.0:
            back = off + rng.uniform(0.0, 3.0)
            depth = rng.uniform(8.0, 30.0)
            static.append(
                Polygon(
                    rectangle((a + b) / 2, side * (back + depth / 2), b - a, depth),
                    float(rng.uniform(0.2, 0.9)),
                    "building",
                )
            )
        x += w + rng.uniform(5.0, 18.0)
    for x in np.arange(rng.uniform(0.0, 6.0), length - 3.0, 6.0):
        if rng.random() < 0.5 and off - edge > 2.6:
            static.append(
                Polygon(
                    rectangle(x, side * (edge + 1.2), 4.5, 1.9),
                    float(rng.uniform(0.2, 0.9)),
                    "parked-car",
                )
            )


def _side_boulders(rng, side, edge, off, refl, length, p, static, volumes) -> None:
    """Boulders every 20 to 80 m, behind a curb half of the time."""
    if rng.random() < 0.5:
        static.append(Polyline(line(0.0, length, side * (off + 4.0)), refl, "curb"))
    for x in base.regular_positions(rng, 0.0, length, rng.uniform(20.0, 80.0), 5.0):
        r = rng.uniform(0.6, 2.0)
        static.append(Polygon(star_polygon(rng, (x, side * (off + r)), r), refl, "boulder"))


#: What one side of a stretch holds, by kind (any other kind: nothing).
_SIDE_BUILDERS = {
    "wall": _side_wall,
    "slanted": _side_slanted,
    "poles": _side_poles,
    "hedge": _side_hedge,
    "buildings": _side_buildings,
    "boulders": _side_boulders,
}


def _side(rng, kind: str, side: float, edge: float, length: float, p: dict) -> tuple[list, list, float]:
    """Static objects and volumes of one side of a stretch, road frame (x along [0, length]), and the
    side's distance from the route (m)."""
    static, volumes = [], []
    off = edge + rng.uniform(0.5, 6.0)
    refl = float(rng.uniform(0.1, 0.9))
    build = _SIDE_BUILDERS.get(kind)
    if build is not None:
        build(rng, side, edge, off, refl, length, p, static, volumes)
    return static, volumes, float(off)


def _road_world(rng: np.random.Generator, p: dict, route_length: float, period: float):
    from .circuits import _clear_route, _traffic_boxes  # the circuits module imports the families

    lanes = Lanes(
        same=int(rng.integers(1, 4)),
        ego=0,
        oncoming=int(rng.integers(0, 3)),
        width=float(rng.uniform(3.0, 3.7)),
        median=float(rng.uniform(0.5, 4.0)),
    )
    lanes = Lanes(lanes.same, int(rng.integers(0, lanes.same)), lanes.oncoming, lanes.width, lanes.median)
    edges = {1.0: lanes.left_edge, -1.0: -lanes.right_edge}
    pose = np.array([-ROAD_LEAD, 0.0, 0.0])
    total, need = 0.0, ROAD_LEAD + route_length + ROAD_TAIL
    objects, road, route, stretches, primitives = [], [], [], [], set()
    density = p["traffic"]
    spec = Traffic(lanes, density, float(rng.uniform(0.0, 0.3))) if density > 0 else None
    if spec is not None:
        primitives.add("mobile-objects")
    first = True
    while total < need:
        length = float(rng.uniform(30.0, 150.0)) if not first else ROAD_LEAD + float(rng.uniform(5.0, 80.0))
        curvature = 0.0
        if not first and rng.random() < p["bend"]:
            k = 1.0 / math.exp(rng.uniform(math.log(30.0), math.log(500.0)))
            k = k if rng.random() < 0.5 else -k
            curvature = next((c for c in (k, -k) if abs(pose[2] + c * length) <= HEADING_BAND), 0.0)
        frame = RoadFrame(pose.copy(), length, curvature)
        kinds = [str(_SIDES[int(rng.choice(len(_SIDES), p=_SIDE_WEIGHTS))]) for _ in range(2)]
        local_static, local_volumes, offsets = [], [], []
        for kind, side in zip(kinds, (1.0, -1.0), strict=True):
            s, v, off = _side(rng, kind, side, edges[side], length, p)
            local_static += s
            local_volumes += v
            offsets.append(off)
            if kind in _SIDE_FAMILY:
                primitives.add(_SIDE_FAMILY[kind])
        lines = [k for k in kinds if k in ("wall", "slanted")]
        if kinds.count("wall") == 2:
            primitives.add("parallel-walls")
            if max(offsets) <= TUNNEL_REACH:
                primitives.add("tunnel")
        if curvature and lines:
            primitives.add("concentric-arcs")
        if rng.random() < 0.1:  # a dusty stretch: a dust cloud over the road
            a = rng.uniform(0.0, length * 0.5)
            ring = np.array(
                [
                    [a, -edges[-1.0]],
                    [a + rng.uniform(10.0, 50.0), -edges[-1.0]],
                    [a + 50.0, edges[1.0]],
                    [a, edges[1.0]],
                ]
            )
            local_volumes.append(Volume("dust", ring, float(rng.uniform(0.05, 0.4)), 0.3))
            primitives.add("vegetation")
        index = len(stretches)
        objects += [(o, index) for o in base.map_objects([*local_static, *local_volumes], frame)]
        n = max(1, math.ceil(length / min(2.0, frame.step()))) if curvature else 1
        pts, _ = frame.to_world(np.linspace(0.0, length, n + 1)[int(not first) :], 0.0)
        route.append(pts)
        road.append((total - ROAD_LEAD, length, frame, spec))
        stretches.append(
            {
                "start": total - ROAD_LEAD,
                "length": length,
                "curvature": curvature,
                "left": kinds[0],
                "right": kinds[1],
            }
        )
        total += length
        pose = frame.end
        first = False
    chain = np.vstack(route)
    objects = _clear_route(objects, chain, [], CLEARANCE)
    static = [o for o, _ in objects if not isinstance(o, Volume)]
    volumes = [o for o, _ in objects if isinstance(o, Volume)]
    duration = p["frames"] * period
    mobile = _traffic_boxes(rng, road, p["speed"], duration) if spec is not None else []
    # the route starts at the origin, on the first (straight) stretch
    route_pts = np.vstack([[0.0, 0.0], chain[1:]])  # the heading band keeps x increasing after the start
    record = {
        "primitives": sorted(primitives),
        "stretches": stretches,
        "lanes": {
            "same": lanes.same,
            "ego": lanes.ego,
            "oncoming": lanes.oncoming,
            "width": lanes.width,
            "median": lanes.median,
        },
    }
    return static, volumes, mobile, route_pts, record


# ---------------------------------------------------------------------------------------------- indoor

#: People walk from this many seconds before frame 0 (the labeler's pre-roll frames see them).
PEOPLE_PREROLL = 30.0
#: Buildings drawn at most for one indoor world (a building without room for the route is redrawn).
INDOOR_ATTEMPTS = 20
#: Wall thickness between a room and its corridor, metres.
WALL = 0.15


def _indoor_world(rng: np.random.Generator, p: dict, route_length: float, period: float):
    primitives, features = {"corridor"}, set()
    free_parts, rooms, extra_static = [], [], []
    pose = np.array([0.0, 0.0, rng.uniform(-math.pi, math.pi)])
    legs = int(rng.integers(2, 6))
    for _ in range(legs):
        hall = rng.random() < 0.2
        width = float(rng.uniform(8.0, 25.0) if hall else rng.uniform(1.4, 4.0))
        length = float(rng.uniform(10.0, 40.0) if hall else rng.uniform(6.0, 35.0))
        curved = not hall and rng.random() < 0.2
        if curved:
            k = 1.0 / rng.uniform(max(4.0, width), 20.0) * (1 if rng.random() < 0.5 else -1)
            primitives.add("concentric-arcs")
        else:
            k = 0.0
        frame = RoadFrame(pose.copy(), length, k)
        s = np.linspace(0.0, length, max(2, int(length / 0.5)) + 1)
        centre, _ = frame.to_world(s, 0.0)
        leg = shapely.LineString(centre).buffer(width / 2.0, cap_style="square", join_style="mitre")
        free_parts.append(leg)
        if hall:
            primitives.add("hall")
            extra_static += _hall_inside(rng, frame, width, length, primitives)
        else:
            rooms += _side_rooms(rng, frame, width, length)
        turn = math.pi / 2 if rng.random() < 0.6 else rng.uniform(math.radians(30), math.radians(135))
        pose = frame.end
        pose[2] += turn if rng.random() < 0.5 else -turn
    corridors = shapely.union_all(free_parts)
    near = corridors.buffer(WALL * 0.5)
    doors, rooms_free, rooms_drive = [], [], []
    for room, doorway, hinge, leaf, state in rooms:
        if room.intersects(near) or any(room.intersects(r) for r in rooms_free[::2]):
            continue  # it would overlap a corridor or another room: leave it out
        bridge = shapely.LineString(doorway).buffer(WALL, cap_style="flat")
        refl = float(rng.uniform(0.2, 0.8))
        a, b = np.asarray(doorway)
        heading, width = math.atan2(*(b - a)[::-1]), float(np.hypot(*(b - a)))
        if state == "closed":
            doors.append(door_leaf(a, width, heading, 0.0, refl))
        else:
            if state == "open":
                doors.append(door_leaf(hinge, width, math.atan2(leaf[1], leaf[0]), 0.0, refl))
            rooms_drive += [room, bridge]
        rooms_free += [room, bridge]
        primitives.add("office")
        if state != "none":
            features.add("doors")
    free = shapely.union_all([corridors, *rooms_free]).buffer(0)
    static = _walls(rng, free, p["gaps"]) + doors + extra_static
    drive = shapely.union_all([corridors, *rooms_drive]).buffer(0)
    clutter, legs_people = _furnish(rng, free, p, features, period)
    static += clutter
    # the labeler's pre-roll drives back from the start for the local map's length (and two frames)
    lead = (p["map_frames"] - 1) * p["map_spacing"] + 2.0 * p["speed"] * period + 0.5
    route = plan_route(
        rng,
        drive,
        static,
        route_length + lead,
        p["speed"],
        p["turn_rate"],
        ROBOT_CLEARANCE * 0.7,
        lead=lead,
        leg=(2.0, 12.0),
        attempts=8,
    )
    # the first `lead` metres stay behind the start: the pre-roll drives back over them
    seg = np.hypot(*np.diff(route, axis=0).T)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    route = route[s >= lead - 1e-9]
    static = glaze(rng, static, p["glass"])  # last: the panes lie on the walls the route was planned past
    if any(o.kind == "glass" for o in static):
        features.add("glass")
    record = {
        "primitives": sorted(primitives),
        "features": sorted(features),
        "floor_area": float(free.area),
        "route_clearance": ROBOT_CLEARANCE * 0.7,
    }
    return static, [], legs_people, route, record


def door_leaf(
    hinge, width: float, heading: float, opening: float = 0.0, reflectivity: float = 0.5
) -> Polyline:
    """A door leaf (kind ``door``): the segment of ``width`` metres from ``hinge`` (2,) along ``heading +
    opening`` radians, world frame. ``heading`` is the doorway's direction from the hinge to the other jamb,
    so ``opening`` 0 is a closed door across the doorway and about +-pi/2 a door swung open."""
    h = heading + opening
    hinge = np.asarray(hinge, dtype=np.float64)
    return Polyline(
        np.array([hinge, hinge + width * np.array([math.cos(h), math.sin(h)])]), reflectivity, "door"
    )


def _side_rooms(rng, frame: RoadFrame, width: float, length: float) -> list:
    """Rooms along both sides of a straight corridor leg: (room polygon, doorway (2, 2), hinge (2,), door
    leaf vector (2,), door state) each, world frame."""
    out = []
    if frame.curvature:
        return out
    half = width / 2.0
    for side in (1.0, -1.0):
        x = rng.uniform(0.0, 3.0)
        while x < length - 2.5:
            w = rng.uniform(2.5, 7.0)
            if x + w > length:
                break
            if rng.random() < 0.7:
                d = rng.uniform(2.5, 7.0)
                near = half + WALL
                corners = np.array([[x, near], [x + w, near], [x + w, near + d], [x, near + d]]) * [1.0, side]
                room = shapely.Polygon(frame.map_points(corners)).buffer(0)
                dw = min(rng.uniform(0.8, 1.2), w - 0.4)
                da = x + rng.uniform(0.2, w - dw - 0.2)
                doorway = frame.map_points(
                    np.array([[da, side * (half + WALL / 2)], [da + dw, side * (half + WALL / 2)]])
                )
                hinge = frame.map_points(np.array([[da, side * (half + WALL)]]))[0]
                ang = frame.start[2] + side * rng.uniform(math.radians(60), math.radians(100))
                leaf = dw * np.array([math.cos(ang), math.sin(ang)])
                state = ("open", "closed", "none")[int(rng.choice(3, p=[0.45, 0.25, 0.30]))]
                out.append((room, [tuple(doorway[0]), tuple(doorway[1])], hinge, leaf, state))
            x += w + rng.uniform(0.2, 2.0)
    return out


def _hall_inside(rng, frame: RoadFrame, width: float, length: float, primitives: set) -> list:
    """Pillars on a grid, or rack rows with uprights, inside a hall leg (world frame)."""
    out = []
    half = width / 2.0
    if rng.random() < 0.5:
        primitives.add("hall")
        pitch = rng.uniform(5.0, 12.0)
        size = rng.uniform(0.3, 0.8)
        jitter = rng.uniform(0.0, 0.15) * pitch
        for x in np.arange(pitch / 2, length - size, pitch):
            for y in np.arange(-half + pitch / 2, half - size, pitch):
                cx, cy = x + rng.uniform(-jitter, jitter) * 0.3, y + rng.uniform(-jitter, jitter) * 0.3
                out.append(Polygon(frame.map_points(rectangle(cx, cy, size, size)), 0.5, "wall"))
    else:
        primitives.add("warehouse-aisles")
        aisle, depth = rng.uniform(1.8, 3.5), rng.uniform(0.8, 1.2)
        pitch, jitter = rng.uniform(1.2, 3.6), rng.uniform(0.0, 0.1)
        y = -half + aisle
        while y + depth < half - aisle:
            out.append(
                Polygon(
                    frame.map_points(rectangle(length / 2, y + depth / 2, length - 4.0, depth - 0.2)),
                    float(rng.uniform(0.2, 0.8)),
                    "wall",
                )
            )
            for face in (y, y + depth):
                for x in np.arange(2.0 + rng.uniform(0, pitch), length - 2.0, pitch):
                    xx = x + rng.uniform(-jitter, jitter) * pitch
                    out.append(Polygon(frame.map_points(rectangle(xx, face, 0.1, 0.1)), 0.6, "pole"))
            y += depth + aisle
    return out


def _walls(rng, free: shapely.Geometry, gaps: float) -> list:
    """The boundary of the free space as wall polylines of random remission, with random gaps."""
    rings = []
    for poly in getattr(free, "geoms", [free]):
        rings.append(np.asarray(poly.exterior.coords))
        rings += [np.asarray(r.coords) for r in poly.interiors]
    out = []
    for ring in rings:
        refl = float(rng.uniform(0.3, 0.9))
        length = shapely.LineString(ring).length
        if gaps <= 0 or length < 10.0:
            out.append(Polyline(ring, refl, "wall"))
            continue
        ls = shapely.LineString(ring)
        for a, b in _pieces(rng, 0.0, length, gaps * 0.3):
            piece = substring(ls, a, b)
            coords = np.asarray(piece.coords)
            if len(coords) >= 2 and piece.length > 0.2:
                out.append(Polyline(coords, refl, "wall"))
    return out


def _furnish(rng, free: shapely.Geometry, p: dict, features: set, period: float):
    """Clutter (static) and walking people (pairs of legs, mobile) in the free space."""
    area = free.area
    inner = free.buffer(-0.6)
    if inner.is_empty:
        return [], []
    shapely.prepare(inner)
    static = []
    n_clutter = rng.poisson(p["clutter"] * area / 100.0)
    x0, y0, x1, y1 = inner.bounds

    def point():
        return sample_inside(rng, inner, (x0, y0, x1, y1), 50)

    for _ in range(n_clutter):
        q = point()
        if q is None:
            break
        features.add("clutter")
        what = rng.choice(4, p=[0.35, 0.2, 0.3, 0.15])
        yaw = rng.uniform(0, 2 * math.pi)
        c, s = math.cos(yaw), math.sin(yaw)
        rot = np.array([[c, s], [-s, c]])
        refl = float(rng.uniform(0.2, 0.8))
        if what in (0, 1):  # chair (0.45 m square) or table legs
            hl, hw = (0.22, 0.22) if what == 0 else (rng.uniform(0.5, 0.9), rng.uniform(0.35, 0.5))
            r = rng.uniform(0.012, 0.03)
            for corner in np.array([[hl, hw], [-hl, hw], [-hl, -hw], [hl, -hw]]) @ rot + q:
                static.append(Circle(corner, r, refl, "clutter"))
        elif what == 2:  # a box
            static.append(
                Polygon(
                    rectangle(q[0], q[1], rng.uniform(0.3, 1.0), rng.uniform(0.3, 0.8), yaw), refl, "clutter"
                )
            )
        else:  # a cable hanging or lying across: a thin wiggly line
            n = int(rng.integers(4, 9))
            steps = rng.normal(0.0, 0.15, (n, 2)) + [0.25, 0.0]
            pts = np.cumsum(steps, axis=0) @ rot + q
            static.append(Polyline(pts, refl, "clutter"))
    people = []
    n_people = rng.poisson(p["people"] * area / 100.0)
    duration = p["frames"] * period
    for _ in range(n_people):
        legs = _walker(rng, inner, point, duration)
        if legs:
            features.add("people")
            people += legs
    return static, people


def walking_legs(
    path: np.ndarray,
    speed: float,
    t0: float,
    step: float,
    radius: float,
    spread: float,
    reflectivity: float = 0.4,
    window: tuple[float, float] = (-math.inf, math.inf),
) -> list[Disc]:
    """The two legs of a person walking the polyline ``path`` (M, 2) at ``speed`` m/s from time ``t0``.

    Each leg alternates a stance (still on the floor, ``spread`` metres beside the path, for one step time
    ``step / speed``) and a swing (moving at twice the walking speed to its next footfall ``2 step`` metres
    on); the legs are a step apart, so one of them is always still. Each phase is one :class:`Disc` of kind
    ``person`` with its ``active`` window (seconds); only the phases that overlap ``window`` are made.
    """
    seg = np.diff(path, axis=0)
    lens = np.hypot(seg[:, 0], seg[:, 1])
    cum = np.concatenate([[0.0], np.cumsum(lens)])
    total = float(cum[-1])
    unit = seg / np.where(lens > 0, lens, 1.0)[:, None]

    def at(s):
        s = np.clip(s, 0.0, total)
        i = np.clip(np.searchsorted(cum, s, side="right") - 1, 0, len(seg) - 1)
        pos = path[i] + (s - cum[i])[:, None] * unit[i]
        return pos, np.column_stack([-unit[i, 1], unit[i, 0]])

    half = step / speed  # one step time: half a gait cycle
    out = []
    for leg, sign in ((0, 1.0), (1, -1.0)):
        s = np.arange(-step if leg else 0.0, total, 2.0 * step)  # this leg's footfalls
        t = t0 + (s + step * leg) / speed - half * leg  # when each stance starts
        pos, normal = at(s)
        foot = pos + sign * spread * normal
        pos2, normal2 = at(s + 2.0 * step)
        nxt = pos2 + sign * spread * normal2
        v = (nxt - foot) / half
        ts = t + half  # when each swing starts
        j = np.flatnonzero((t + 2.0 * half >= window[0]) & (t <= window[1]))
        # swing: the disc's centre at t = 0 extrapolated back from the footfall it leaves at ts
        swing = foot[j] - v[j] * ts[j, None]
        stance_window = zip(t[j].tolist(), ts[j].tolist(), strict=True)
        swing_window = zip(ts[j].tolist(), (ts[j] + half).tolist(), strict=True)
        for f, c, w, a, b in zip(foot[j], swing, v[j], stance_window, swing_window, strict=True):
            out.append(Disc(radius, f, (0.0, 0.0), reflectivity, "person", a))
            out.append(Disc(radius, c, w, reflectivity, "person", b))
    return out


def _walker(rng, inner, point, duration: float) -> list:
    """The legs of one person walking a random path of straight legs inside ``inner``."""
    a = point()
    if a is None:
        return []
    pts = [a]
    for _ in range(int(rng.integers(2, 6))):
        for _try in range(20):
            b = point()
            if b is not None and shapely.contains(inner, shapely.linestrings(np.array((pts[-1], b)))):
                pts.append(b)
                break
    if len(pts) < 2:
        return []
    speed = float(rng.uniform(0.6, 1.5))
    t0 = float(rng.uniform(-5.0, max(0.0, duration * 0.8)))
    return walking_legs(
        np.array(pts),
        speed,
        t0,
        float(rng.uniform(0.3, 0.4)),
        float(rng.uniform(0.05, 0.08)),
        float(rng.uniform(0.08, 0.12)),
        float(rng.uniform(0.2, 0.6)),
        window=(-PEOPLE_PREROLL, duration + 1.0),
    )
