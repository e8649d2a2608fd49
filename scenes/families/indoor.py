"""Indoor families, for robots rather than cars: a corridor, an office, a hall and warehouse aisles.

Each one is a standalone straight scene like the road families
(:func:`~scenes.families._base.straight_scene`): the robot drives along ``y = 0`` towards ``+x`` for
``frames`` frames at ``speed`` (default :data:`ROBOT_SPEED`, 1 m/s), and every wall, rack row or room row
runs past both ends of the route by :data:`~scenes.families._base.MARGIN` (the hall is the exception: it is
a closed room). A robot is smaller than a car, so the least distance from the route to any static geometry
is :data:`ROBOT_CLEARANCE` instead of :data:`~scenes.families._base.CLEARANCE`.

Figure 1 readings (``scenes.registry``):

- ``corridor``: two parallel walls, optionally with doors at a regular pitch. Doors flush with the wall
  (``door_depth`` 0, the default) differ from it only in remission, which neither the Cramer-Rao bound
  nor a geometric matcher uses: nothing fixes the position along the corridor, -1. Recessed doors
  (``door_depth`` > 0, even 2 cm) show jambs across the corridor axis that bound the position along it
  (crb): +1 when the door pitch is beyond the motion-prior reach, -1 within it, where a shift by one pitch
  fits the scan as well as the truth (the repetitive-poles logic; the default pitch of 2.2-2.8 m is within
  the car prior's 2.97 m at 1 m/s, a robot platform's prior is far shorter).
- ``office``: a corridor with side rooms whose doorways and furniture show corners: +1. Its corridor
  walls hold glass panes (``glass``, the share of wall pieces with one; :mod:`scenes.glass`): a beam on a
  pane returns from it near normal incidence, and otherwise passes into the room or shows a mirror phantom.
- ``hall``: a large open room; -1 when nothing static is within :data:`ROBOT_SCANNER_RANGE` (30 m) of the
  route (no pillars and every wall farther), +1 otherwise.
- ``warehouse-aisles``: rack uprights at a regular pitch in front of the racks' back panels: -1 when the
  pitch is within the motion-prior reach, +1 otherwise (the repetitive-poles logic at a robot's speed).
"""

from __future__ import annotations

import numpy as np

from slamfd.core.bounds import MAX_SPEED
from slamfd.core.errors import key_error

from ..glass import glaze, random_glass
from ..model import Polygon, Polyline, Scene
from ._base import FRAMES, Param, ParamSpec, Parts, line, rectangle, route_length, straight_scene

#: Default speed of an indoor robot, m/s.
ROBOT_SPEED = 1.0
#: Least distance from the route to any static geometry indoors, metres (half a robot plus a margin).
ROBOT_CLEARANCE = 0.5
#: Reach of a typical indoor robot scanner, metres: what the ``hall`` reading calls "in range".
ROBOT_SCANNER_RANGE = 30.0

SPEED = Param("speed", "robot speed", float, default=ROBOT_SPEED, gt=0, le=MAX_SPEED, unit="m/s")
#: A planned route is long enough for ``frames`` frames at one frame every this many seconds or less (the
#: 1.5 Hz of a classic logged robot run); the simulator refuses frames past its end.
PLANNED_PERIOD = 0.7
#: Straight first leg of a planned route before frame 0, metres: the labeler's pre-roll drives back along
#: it to build the first frames' local map ((MAP_FRAMES - 1) x MAP_SPACING = 3.2 m, and two frames).
PLANNED_LEAD = 5.0
ROUTE = Param(
    "route",
    "straight: the line y = 0; planned: a route through the free space that turns (scenes.routes)",
    str,
    default="straight",
    choices=("straight", "planned"),
)
TURN_RATE = Param(
    "turn_rate", "the robot's turn-rate limit on a planned route", default=1.0, gt=0, unit="rad/s"
)
PEOPLE = Param(
    "people",
    "people walking along the corridor or aisle (pairs of legs, kind person), per 100 m",
    default=0.0,
    ge=0,
    unit="1/100 m",
)


def _mirror(pts: np.ndarray, side: float) -> np.ndarray:
    """Road-frame points with ``y`` flipped for the right side (``side`` = -1)."""
    return pts * np.array([1.0, side])


def indoor_scene(family: str, spec: ParamSpec, layout, rng: np.random.Generator, params: dict) -> Scene:
    """A standalone indoor scene (:func:`~scenes.families._base.straight_scene`); with ``route: planned``
    its trajectory is a route planned through the free space instead of the line ``y = 0``.

    The planned route (:func:`scenes.routes.plan_route`) starts at the origin heading +x after a straight
    lead of :data:`PLANNED_LEAD` m, keeps :data:`ROBOT_CLEARANCE` from every wall, door, upright and
    furniture box, stays within 8 m of the line ``y = 0`` (so it may enter the office's rooms through
    their doorways) and turns no faster than ``turn_rate`` at ``speed``. It is long enough for ``frames``
    frames at one every :data:`PLANNED_PERIOD` s or less. ``people`` > 0 adds people walking along the
    corridor or aisle (:func:`_people`), drawn after the layout (the geometry stays that of the seed).
    """
    import shapely

    from ..model import WaypointTrajectory
    from ..routes import ROUTE_STEP, plan_route

    scene = straight_scene(family, spec, layout, rng, params)
    p = scene.params
    if p["people"] > 0:
        scene = Scene(
            name=scene.name,
            static=scene.static,
            volumes=scene.volumes,
            mobile=scene.mobile + tuple(_people(rng, family, p)),
            trajectory=scene.trajectory,
            family=scene.family,
            params=p,
        )
    if p["route"] != "planned":
        return scene
    length = p["frames"] * p["speed"] * PLANNED_PERIOD + 5.0
    region = shapely.box(-PLANNED_LEAD - 1.0, -8.0, length + 10.0, 8.0)
    route = plan_route(
        rng,
        region,
        scene.static,
        length + PLANNED_LEAD,
        p["speed"],
        p["turn_rate"],
        ROBOT_CLEARANCE,
        start=(-PLANNED_LEAD, 0.0),
        heading=0.0,
        lead=PLANNED_LEAD,
    )
    s = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(route, axis=0).T))])
    route = np.vstack([[0.0, 0.0], route[s > PLANNED_LEAD + 1e-9]])  # the lead's end is the origin
    trajectory = WaypointTrajectory(route, speed=p["speed"], frames=p["frames"], smoothing=ROUTE_STEP)
    return Scene(
        name=scene.name,
        static=scene.static,
        volumes=scene.volumes,
        mobile=scene.mobile,
        trajectory=trajectory,
        family=scene.family,
        params=p,
    )


def _people(rng: np.random.Generator, family: str, p: dict) -> list:
    """Walking people (:func:`scenes.randomworld.walking_legs`) on straight lines along the corridor or
    aisle, within its free band (30 cm from the walls or uprights), either way, 0.6-1.5 m/s; ``people``
    per 100 m of a stretch 30 m beyond both ends of the route."""
    from ..randomworld import walking_legs  # the random world builds on the families

    if family == "corridor":
        band = p["width"] / 2.0 - abs(p["offset"]) - 0.3
    elif family == "office":
        band = p["width"] / 2.0 - 0.3
    else:
        band = p["aisle"] / 2.0 - 0.3
    length = p["frames"] * p["speed"] * PLANNED_PERIOD
    duration = p["frames"] * PLANNED_PERIOD
    out = []
    for _ in range(int(rng.poisson(p["people"] * (length + 60.0) / 100.0))):
        y = rng.uniform(-band, band) if band > 0 else 0.0
        x0, way = rng.uniform(-30.0, length + 30.0), (1.0 if rng.random() < 0.5 else -1.0)
        speed = float(rng.uniform(0.6, 1.5))
        path = np.array([[x0, y], [x0 + way * speed * (duration + 40.0), y]])
        out += walking_legs(
            path,
            speed,
            -30.0,
            float(rng.uniform(0.3, 0.4)),
            float(rng.uniform(0.05, 0.08)),
            float(rng.uniform(0.08, 0.12)),
            float(rng.uniform(0.2, 0.6)),
            window=(-30.0, duration + 1.0),
        )
    return out


# --------------------------------------------------------------------------------------------- corridor

CORRIDOR = ParamSpec(
    "corridor",
    (
        FRAMES,
        SPEED,
        Param(
            "width", "wall-to-wall width of the corridor", low=1.5, high=4.0, gt=2 * ROBOT_CLEARANCE, unit="m"
        ),
        Param(
            "offset",
            "lateral offset of the route from the corridor's centre line (+ left)",
            low=-0.2,
            high=0.2,
            unit="m",
        ),
        Param("reflectivity", "remission of the walls", low=0.3, high=0.9, gt=0, le=1),
        Param("doors", "recessed doors in both walls at a regular pitch", bool, p=0.5),
        Param(
            "door_spacing",
            "pitch of the doors along each wall (two 1.1-1.4 m planning modules)",
            low=2.2,
            high=2.8,
            gt=0,
            unit="m",
        ),
        Param("door_width", "width of a door", low=0.85, high=1.0, gt=0, unit="m"),
        Param("door_reflectivity", "remission of the door leaves", low=0.1, high=0.9, gt=0, le=1),
        Param(
            "door_depth",
            "how far the door leaves are recessed into the wall (0: flush doors)",
            default=0.0,
            ge=0,
            unit="m",
        ),
        Param(
            "phase_left",
            "position of the first left door, as a fraction of the pitch",
            low=0.0,
            high=1.0,
            ge=0,
            le=1,
        ),
        Param(
            "phase_right",
            "position of the first right door, as a fraction of the pitch",
            low=0.0,
            high=1.0,
            ge=0,
            le=1,
        ),
        ROUTE,
        TURN_RATE,
        PEOPLE,
    ),
)


def _check_clear(family: str, p: dict, half_left: float, half_right: float) -> None:
    for name, half in (("width", half_left), ("width", half_right)):
        if half < ROBOT_CLEARANCE - 1e-9:
            raise key_error(
                family,
                f"params.{name}",
                p[name],
                f"must keep the robot {ROBOT_CLEARANCE:g} m from the walls (offset "
                f"{p.get('offset', 0.0):g} m)",
            )


def corridor_walls(p: dict, x0: float, x1: float) -> list[Polyline]:
    """The walls of a corridor layout: two straight lines, or with ``doors`` each line cut into wall pieces
    and door leaves (flush with the wall, or recessed by ``door_depth`` with their jambs)."""
    left = p["width"] / 2.0 - p["offset"]
    right = p["width"] / 2.0 + p["offset"]
    _check_clear("corridor", p, left, right)
    walls = []
    for side, half, phase in ((1.0, left, p["phase_left"]), (-1.0, right, p["phase_right"])):
        if not p["doors"]:
            walls.append(Polyline(line(x0, x1, side * half), p["reflectivity"], "wall"))
            continue
        if p["door_width"] >= p["door_spacing"]:
            raise key_error(
                "corridor",
                "params.door_width",
                p["door_width"],
                f"must be less than door_spacing ({p['door_spacing']:g} m)",
            )
        xs = np.arange(x0 + phase * p["door_spacing"], x1 - p["door_width"], p["door_spacing"])
        xs = xs[xs > x0]
        depth = half + p["door_depth"]
        start = x0
        for a in xs:
            b = a + p["door_width"]
            walls.append(Polyline(_mirror(line(start, a, half), side), p["reflectivity"], "wall"))
            leaf = (
                line(a, b, half)
                if p["door_depth"] == 0
                else np.array([[a, half], [a, depth], [b, depth], [b, half]])
            )
            walls.append(Polyline(_mirror(leaf, side), p["door_reflectivity"], "wall"))
            start = b
        walls.append(Polyline(_mirror(line(start, x1, half), side), p["reflectivity"], "wall"))
    return walls


def corridor_layout(rng: np.random.Generator, p: dict, x0: float, x1: float) -> Parts:
    """Two straight parallel walls ``width`` apart, optionally with doors at a regular pitch."""
    return Parts(corridor_walls(p, x0, x1))


def corridor(rng: np.random.Generator, **params) -> Scene:
    """A long office corridor: two parallel walls; flush doors (the default) differ only in remission."""
    return indoor_scene("corridor", CORRIDOR, corridor_layout, rng, params)


# ----------------------------------------------------------------------------------------------- office

OFFICE = ParamSpec(
    "office",
    (
        FRAMES,
        SPEED,
        Param(
            "width", "wall-to-wall width of the corridor", low=1.8, high=3.0, gt=2 * ROBOT_CLEARANCE, unit="m"
        ),
        Param("reflectivity", "remission of the walls", low=0.3, high=0.9, gt=0, le=1),
        Param(
            "room_width",
            "mean width of a side room along the corridor (each room varies by +-30 %)",
            low=3.0,
            high=6.0,
            gt=1.5,
            unit="m",
        ),
        Param(
            "room_depth",
            "mean depth of a side room (each room varies by +-25 %)",
            low=3.0,
            high=6.0,
            gt=2.0,
            unit="m",
        ),
        Param("door_width", "width of a doorway", low=0.8, high=1.2, gt=0, unit="m"),
        Param(
            "wall_gap",
            "mean plain corridor wall between two rooms (each gap drawn in [0.2, 2] x this)",
            low=0.5,
            high=2.5,
            gt=0,
            unit="m",
        ),
        Param("furniture", "most furniture boxes (desks, cabinets) per room", int, low=1, high=3, ge=0, le=6),
        Param(
            "glass",
            "fraction of the corridor wall pieces that hold a glass pane of 1-4 m (0: no glass)",
            default=0.4,
            ge=0,
            le=1,
        ),
        ROUTE,
        TURN_RATE,
        PEOPLE,
    ),
)


def _rooms(rng: np.random.Generator, p: dict, x0: float, x1: float, half: float, side: float):
    """Rooms of one side: (room U polylines, corridor wall pieces, furniture polygons)."""
    rooms, pieces, boxes = [], [], []
    x = x0 + rng.uniform(0.0, p["room_width"])
    wall_from = x0
    while True:
        w = p["room_width"] * rng.uniform(0.7, 1.3)
        d = p["room_depth"] * rng.uniform(0.75, 1.25)
        if x + w >= x1:
            break
        dw = min(p["door_width"], w - 0.6)
        da = x + rng.uniform(0.3, w - dw - 0.3)
        db = da + dw
        rooms.append(
            Polyline(
                _mirror(np.array([[x, half], [x, half + d], [x + w, half + d], [x + w, half]]), side),
                p["reflectivity"],
                "wall",
            )
        )
        pieces.append(Polyline(_mirror(line(wall_from, da, half), side), p["reflectivity"], "wall"))
        wall_from = db
        placed = []
        for _ in range(int(rng.integers(0, p["furniture"] + 1))):
            for _try in range(8):
                bl, bw = rng.uniform(0.6, min(2.0, w - 0.4)), rng.uniform(0.5, min(1.0, d - 0.6))
                cx = rng.uniform(x + 0.15 + bl / 2, x + w - 0.15 - bl / 2)
                cy = rng.uniform(half + 0.5 + bw / 2, half + d - 0.15 - bw / 2)
                box = (cx - bl / 2 - 0.1, cx + bl / 2 + 0.1, cy - bw / 2 - 0.1, cy + bw / 2 + 0.1)
                if all(box[1] < o[0] or o[1] < box[0] or box[3] < o[2] or o[3] < box[2] for o in placed):
                    placed.append(box)
                    corners = _mirror(rectangle(cx, cy, bl, bw), side)
                    if side < 0:
                        corners = corners[::-1]  # keep counter-clockwise
                    boxes.append(Polygon(corners, float(rng.uniform(0.2, 0.8)), "building"))
                    break
        x += w + p["wall_gap"] * rng.uniform(0.2, 2.0)
    pieces.append(Polyline(_mirror(line(wall_from, x1, half), side), p["reflectivity"], "wall"))
    return rooms, pieces, boxes


def office_layout(rng: np.random.Generator, p: dict, x0: float, x1: float) -> Parts:
    """A corridor ``width`` wide lined on both sides with rooms of irregular widths and depths; each room
    opens onto the corridor by a doorway (whose jambs and the room's far corners are in view) and holds a
    few furniture boxes. With ``glass`` > 0 the corridor wall pieces of both sides are glazed after the
    rooms are laid out (:func:`scenes.glass.glaze`, one glass material for the floor)."""
    half = p["width"] / 2.0
    sides = [_rooms(rng, p, x0, x1, half, side) for side in (1.0, -1.0)]
    glass = None
    static = []
    for rooms, pieces, boxes in sides:
        if p["glass"] > 0:
            glass = glass or random_glass(rng)
            pieces = glaze(rng, pieces, p["glass"], glass)
        static += pieces + rooms + boxes
    return Parts(static)


def office(rng: np.random.Generator, **params) -> Scene:
    """An office floor: a corridor with side rooms, doorways, corners and furniture: salient."""
    return indoor_scene("office", OFFICE, office_layout, rng, params)


# ------------------------------------------------------------------------------------------------- hall

HALL = ParamSpec(
    "hall",
    (
        FRAMES,
        SPEED,
        Param(
            "width",
            "wall-to-wall width of the hall, across the route (the route runs on its centre line)",
            low=40.0,
            high=120.0,
            gt=2 * ROBOT_CLEARANCE,
            unit="m",
        ),
        Param(
            "length",
            "wall-to-wall length of the hall along the route (at least the route plus the width)",
            low=40.0,
            high=120.0,
            gt=0,
            unit="m",
        ),
        Param("reflectivity", "remission of the walls", low=0.3, high=0.9, gt=0, le=1),
        Param("pillars", "a square grid of pillars, the route between two rows", bool, p=0.3),
        Param(
            "pillar_spacing",
            "pitch of the pillar grid",
            low=8.0,
            high=16.0,
            gt=2 * ROBOT_CLEARANCE + 1.0,
            unit="m",
        ),
        Param("pillar_size", "side of a square pillar", low=0.4, high=0.8, gt=0, le=1.0, unit="m"),
    ),
)


def hall_extent(p: dict) -> tuple[float, float, float]:
    """The hall's walls: x of the near and far end walls and the half width (side walls at +-y)."""
    route = route_length(p)
    length = max(p["length"], route + p["width"])
    x0 = route / 2.0 - length / 2.0
    return x0, x0 + length, p["width"] / 2.0


def hall_reach(p: dict) -> float:
    """Distance from the route to the nearest static geometry of a hall built with ``p``, metres."""
    x0, x1, half = hall_extent(p)
    walls = min(half, -x0, x1 - route_length(p))
    if p.get("pillars"):
        return min(walls, p["pillar_spacing"] / 2.0 - p["pillar_size"] / 2.0)
    return walls


def hall_layout(rng: np.random.Generator, p: dict, x0: float, x1: float) -> Parts:
    """A closed rectangular hall around the route, optionally with a square grid of pillars."""
    a, b, half = hall_extent(p)
    static = [
        Polyline(
            np.array([[a, -half], [b, -half], [b, half], [a, half], [a, -half]]), p["reflectivity"], "wall"
        )
    ]
    if p["pillars"]:
        s, size = p["pillar_spacing"], p["pillar_size"]
        ys = np.arange(s / 2.0, half - size, s)
        ys = np.concatenate([-ys[::-1], ys])
        xs = np.arange(a + s / 2.0, b - size, s)
        static += [Polygon(rectangle(x, y, size, size), 0.5, "wall") for x in xs for y in ys]
    return Parts(static)


def hall(rng: np.random.Generator, **params) -> Scene:
    """A large open hall: most beams of a robot scanner see nothing; pillars (if any) are salient."""
    return straight_scene("hall", HALL, hall_layout, rng, params)


# ------------------------------------------------------------------------------------- warehouse aisles

WAREHOUSE = ParamSpec(
    "warehouse-aisles",
    (
        FRAMES,
        SPEED,
        Param(
            "aisle",
            "width of the aisle, upright face to upright face",
            low=1.6,
            high=3.5,
            gt=2 * ROBOT_CLEARANCE,
            unit="m",
        ),
        Param(
            "spacing",
            "pitch of the rack uprights along the aisle (the bay width)",
            low=1.2,
            high=3.6,
            gt=0.3,
            unit="m",
        ),
        Param(
            "upright_size",
            "side of a square rack upright profile",
            low=0.08,
            high=0.12,
            gt=0,
            le=0.3,
            unit="m",
        ),
        Param(
            "rack_depth", "depth of a rack, upright face to back panel", low=0.8, high=1.2, gt=0.3, unit="m"
        ),
        Param(
            "phase",
            "offset of the right row's uprights from the left row's, as a fraction of the pitch",
            low=0.0,
            high=1.0,
            ge=0,
            le=1,
        ),
        Param("reflectivity", "remission of the uprights (painted steel)", low=0.3, high=0.9, gt=0, le=1),
        Param("panel_reflectivity", "remission of the back panels", low=0.2, high=0.8, gt=0, le=1),
        ROUTE,
        TURN_RATE,
        PEOPLE,
    ),
)


def warehouse_layout(rng: np.random.Generator, p: dict, x0: float, x1: float) -> Parts:
    """An aisle between two rack rows: square uprights every ``spacing`` on both faces of the aisle, and
    each rack's continuous back panel ``rack_depth`` behind them."""
    half, s, size = p["aisle"] / 2.0, p["spacing"], p["upright_size"]
    start = x0 + rng.uniform(0.0, s)
    static = []
    for side, shift in ((1.0, 0.0), (-1.0, p["phase"] * s)):
        xs = np.arange(start + shift, x1, s)
        y = side * (half + size / 2.0)
        static += [Polygon(rectangle(x, y, size, size), p["reflectivity"], "pole") for x in xs]
        panel = line(x0, x1, side * (half + p["rack_depth"]))
        static.append(Polyline(panel, p["panel_reflectivity"], "wall"))
    return Parts(static)


def warehouse_aisles(rng: np.random.Generator, **params) -> Scene:
    """An aisle between rack rows: uprights at a regular pitch, ambiguous when within the motion window."""
    return indoor_scene("warehouse-aisles", WAREHOUSE, warehouse_layout, rng, params)
