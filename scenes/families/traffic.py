"""Mobile objects (Fig. 1d): dense highway traffic, and the traffic model that circuits reuse.

Cars live in lanes at a lateral offset ``d`` from the route and move along the road at a constant rate
``v`` of arc length (negative on the oncoming carriageway); every car of a lane shares the lane's speed, so
no car ever runs into another. The vehicle's own lane carries cars at the vehicle's speed, a safe gap ahead
or behind.

On a standalone family scene the road is one straight line, so a car is a plain :class:`~scenes.model.Box`
that exists at all times. On a circuit the road is a chain of straight and circular sections: a car becomes
one box per section it drives through while it is within sensor reach of the vehicle, each box with the
section's yaw rate and an ``active`` window, so that it follows the road and vanishes where it must.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from slamfd.core.errors import key_error

from ..model import Box, Polyline, Scene
from ._base import FRAMES, SENSOR_REACH, SPEED, Param, ParamSpec, Parts, line, straight_scene

#: A car is kept while it is this close to the vehicle along the road (beyond that it cannot be seen).
REACH = SENSOR_REACH + 20.0
#: Least gap, bumper to bumper, between the vehicle and a car of its own lane, metres.
EGO_GAP = 12.0
#: Least gap between two cars of one lane, metres.
CAR_GAP = 4.0

_CAR = (4.6, 1.85)
_TRUCK = (13.0, 2.5)


@dataclass(frozen=True)
class Lanes:
    """A carriageway layout relative to the route (the centre line of the vehicle's lane, ``d = 0``).

    Parameters
    ----------
    same : lanes in the vehicle's direction, >= 1; lane 0 is the rightmost.
    ego : the vehicle's lane among them.
    oncoming : lanes of the other direction, on the left, beyond the median.
    width : lane width, metres.
    median : gap between the two carriageways, metres.
    """

    same: int
    ego: int
    oncoming: int
    width: float
    median: float

    def centres(self) -> tuple[np.ndarray, np.ndarray]:
        """Lateral offsets (n,) of every lane centre and their directions (n,) (+1 with the vehicle)."""
        w = self.width
        same = (np.arange(self.same) - self.ego) * w
        left_edge = same[-1] + w / 2.0 if self.same else w / 2.0
        onc = left_edge + self.median + w / 2.0 + np.arange(self.oncoming) * w
        return np.concatenate([same, onc]), np.concatenate([np.ones(self.same), -np.ones(self.oncoming)])

    @property
    def left_edge(self) -> float:
        """Offset of the left edge of the paved road (beyond the oncoming lanes), metres."""
        d, _ = self.centres()
        return float(d.max() + self.width / 2.0)

    @property
    def right_edge(self) -> float:
        """Offset (negative) of the right edge of the paved road, metres."""
        return float(-self.ego * self.width - self.width / 2.0)


@dataclass(frozen=True)
class Traffic:
    """Traffic on a road: its lanes, density (vehicles per km and lane) and share of trucks."""

    lanes: Lanes
    density: float
    truck_fraction: float = 0.15


@dataclass(frozen=True)
class Cars:
    """A population of cars, one entry each: road position ``s0`` at t = 0, rate ``v`` (m/s), offset ``d``."""

    s0: np.ndarray
    v: np.ndarray
    d: np.ndarray
    length: np.ndarray
    width: np.ndarray
    truck: np.ndarray
    reflectivity: np.ndarray

    def __len__(self) -> int:
        return len(self.s0)


def lane_speeds(rng: np.random.Generator, lanes: Lanes, speed: float) -> np.ndarray:
    """The rate (m/s, signed) of every lane: the vehicle's lane at ``speed``, others around it."""
    d, direction = lanes.centres()
    v = speed * rng.uniform(0.75, 1.35, len(d)) * direction
    v[lanes.ego] = speed
    return v


def populate(
    rng: np.random.Generator, traffic: Traffic, speed: float, t_span: tuple[float, float], s_ego0: float = 0.0
) -> Cars:
    """Draw every car that comes within :data:`REACH` of the vehicle during ``t_span`` (seconds).

    The vehicle is at road position ``s_ego0 + speed * t``. Cars are a Poisson stream along each lane (a
    least gap apart), over the stretch of lane from which a car meets the vehicle during ``t_span``.
    """
    lanes = traffic.lanes
    d, _ = lanes.centres()
    v = lane_speeds(rng, lanes, speed)
    mean_gap = 1000.0 / traffic.density
    out = {k: [] for k in ("s0", "v", "d", "length", "width", "truck", "reflectivity")}
    t0, t1 = t_span
    for lane in range(len(d)):
        rel = speed - v[lane]  # the vehicle gains this much on the lane's cars every second
        lo = s_ego0 + min(rel * t0, rel * t1) - REACH
        hi = s_ego0 + max(rel * t0, rel * t1) + REACH
        n_max = int((hi - lo) / (CAR_GAP + 0.9 * _CAR[0])) + 2  # enough to reach hi whatever the draws
        truck = rng.random(n_max) < traffic.truck_fraction
        length = np.where(truck, _TRUCK[0], _CAR[0]) * rng.uniform(0.9, 1.1, n_max)
        width = np.where(truck, _TRUCK[1], _CAR[1]) * rng.uniform(0.95, 1.05, n_max)
        gaps = CAR_GAP + rng.exponential(max(mean_gap - _CAR[0] - CAR_GAP, 1.0), n_max)
        # centres, bumper to bumper gaps between them
        s = lo + np.cumsum(gaps + length) - length / 2.0
        keep = s < hi
        if lane == lanes.ego:  # leave room for the vehicle itself
            keep &= np.abs(s - s_ego0) > EGO_GAP + length / 2.0 + 2.5
        n = int(keep.sum())
        out["s0"].append(s[keep])
        out["v"].append(np.full(n, v[lane]))
        out["d"].append(np.full(n, d[lane]))
        out["length"].append(length[keep])
        out["width"].append(width[keep])
        out["truck"].append(truck[keep])
        out["reflectivity"].append(rng.uniform(0.2, 0.9, n_max)[keep])
    return Cars(**{k: np.concatenate(v) if v else np.zeros(0) for k, v in out.items()})


def _box(length, width, pose, velocity, yaw_rate, refl, truck, active=None) -> Box:
    kw = {} if active is None else {"active": active}
    return Box((length, width), pose, velocity, yaw_rate, refl, "truck" if truck else "car", **kw)


def standalone_boxes(rng: np.random.Generator, traffic: Traffic, speed: float, duration: float) -> list[Box]:
    """Boxes of the traffic on the straight road of a standalone scene (road frame = world frame)."""
    cars = populate(rng, traffic, speed, (0.0, duration))
    boxes = []
    for i in range(len(cars)):
        forward = cars.v[i] >= 0
        boxes.append(
            _box(
                cars.length[i],
                cars.width[i],
                (cars.s0[i], cars.d[i], 0.0 if forward else math.pi),
                (cars.v[i], 0.0),
                0.0,
                cars.reflectivity[i],
                cars.truck[i],
            )
        )
    return boxes


def section_boxes(cars: Cars, sections, speed: float, t_max: float) -> list[Box]:
    """Boxes of ``cars`` on a chain of road sections of a circuit, each active while it can be seen.

    Parameters
    ----------
    cars : road positions in route arc length (the vehicle is at ``speed * t``).
    sections : sequence of ``(s_start, length, frame)``, contiguous along the route, with a
        :class:`~scenes.families._base.RoadFrame` each; a car is on a section while
        ``s_start <= s < s_start + length``.
    t_max : end of the circuit's time, seconds; nothing is kept past it.
    """
    boxes: list[Box] = []
    if not len(cars):
        return boxes
    s0, v = cars.s0, cars.v  # v != 0 for every car
    rel = v - speed
    moving = rel != 0
    # the car is near the vehicle while |s0 + rel t| <= REACH
    with np.errstate(divide="ignore", invalid="ignore"):
        ta, tb = (-REACH - s0) / rel, (REACH - s0) / rel
    always = np.abs(s0) <= REACH
    near_lo = np.maximum(np.where(moving, np.minimum(ta, tb), np.where(always, -np.inf, np.inf)), 0.0)
    near_hi = np.minimum(np.where(moving, np.maximum(ta, tb), np.where(always, np.inf, -np.inf)), t_max)
    for s_start, length, frame in sections:
        a, b = (s_start - s0) / v, (s_start + length - s0) / v
        lo = np.maximum(np.minimum(a, b), near_lo)
        hi = np.minimum(np.maximum(a, b), near_hi)
        i = np.flatnonzero(hi > lo)
        if len(i):
            boxes += _section_boxes(cars, i, frame, s_start, frame.length / length, lo[i], hi[i])
    return boxes


def _section_boxes(
    cars: Cars, i: np.ndarray, frame, s_start: float, scale: float, t_lo: np.ndarray, t_hi: np.ndarray
) -> list[Box]:
    """Boxes of cars ``i`` on ``frame`` during [t_lo, t_hi], their poses referred back to t = 0.

    ``scale`` turns route arc length (the chords of the waypoints) into the section's true arc length, so
    that a car leaves one section exactly where it enters the next.
    """
    v, d, k = cars.v[i] * scale, cars.d[i], frame.curvature
    xy, heading = frame.to_world((cars.s0[i] + cars.v[i] * t_lo - s_start) * scale, d)
    speed = v * (1.0 - k * d)  # along the car's own, offset path; signed
    w = k * v
    yaw = np.where(v >= 0, heading, heading + math.pi)
    vx, vy = speed * np.cos(heading), speed * np.sin(heading)
    # the motion is a circle (or a line): run it back by t_lo exactly, as Box.pose_at does forwards
    t = -t_lo
    turning = np.abs(w) > 1e-12
    ws = np.where(turning, w, 1.0)
    sn, cs = np.sin(w * t), np.cos(w * t)
    dx = np.where(turning, (vx * sn - vy * (1.0 - cs)) / ws, vx * t)
    dy = np.where(turning, (vy * sn + vx * (1.0 - cs)) / ws, vy * t)
    pose = np.column_stack([xy[:, 0] + dx, xy[:, 1] + dy, yaw + w * t])
    vel = np.column_stack([cs * vx - sn * vy, sn * vx + cs * vy])
    return [
        _box(
            cars.length[j],
            cars.width[j],
            pose[n],
            vel[n],
            float(w[n]),
            cars.reflectivity[j],
            cars.truck[j],
            (float(t_lo[n]), float(t_hi[n])),
        )
        for n, j in enumerate(i)
    ]


# ------------------------------------------------------------------------------------- mobile-objects

MOBILE = ParamSpec(
    "mobile-objects",
    (
        FRAMES,
        SPEED,
        Param("lanes", "lanes in the vehicle's direction", int, low=2, high=4, ge=1, le=8),
        Param("oncoming", "lanes of the oncoming carriageway", int, low=0, high=4, ge=0, le=8),
        Param("lane_width", "width of a lane", low=3.2, high=3.8, gt=2.5, unit="m"),
        Param("median", "gap between the carriageways", low=0.5, high=8.0, ge=0, unit="m"),
        Param("traffic", "traffic density", low=15.0, high=60.0, gt=0, le=200, unit="vehicles/km/lane"),
        Param("truck_fraction", "share of trucks", low=0.0, high=0.3, ge=0, le=1),
        Param(
            "static_in_range",
            "guardrails along the carriageways (else open land: nothing static)",
            bool,
            default=False,
        ),
        Param(
            "guardrail_offset",
            "guardrail distance beyond the outer lane edges",
            low=0.5,
            high=3.0,
            gt=0,
            unit="m",
        ),
        Param("ego_lane", "the vehicle's lane, 0 = rightmost", int, default=None, ge=0),
    ),
)


def _lanes(rng: np.random.Generator, p: dict) -> Lanes:
    if p["ego_lane"] is None:
        p["ego_lane"] = int(rng.integers(p["lanes"]))
    elif p["ego_lane"] >= p["lanes"]:
        raise key_error("mobile-objects", "params.ego_lane", p["ego_lane"], f"must be < lanes ({p['lanes']})")
    return Lanes(p["lanes"], p["ego_lane"], p["oncoming"], p["lane_width"], p["median"])


def mobile_layout(rng: np.random.Generator, p: dict, x0: float, x1: float) -> Parts:
    """A highway along [x0, x1] with its traffic; guardrails only with ``static_in_range``."""
    lanes = _lanes(rng, p)
    static = []
    if p["static_in_range"]:
        off = p["guardrail_offset"]
        static.append(Polyline(line(x0, x1, lanes.right_edge - off), 0.6, "guardrail"))
        static.append(Polyline(line(x0, x1, lanes.left_edge + off), 0.6, "guardrail"))
    return Parts(static, traffic=Traffic(lanes, p["traffic"], p["truck_fraction"]))


def mobile_objects(rng: np.random.Generator, **params) -> Scene:
    """Dense traffic on an open highway (Fig. 1d): most returns are from moving cars and trucks."""
    return straight_scene("mobile-objects", MOBILE, mobile_layout, rng, params)
