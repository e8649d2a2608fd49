"""The scene as plain data: static geometry, stochastic volumes, mobile objects and the trajectory.

Everything here is in the world frame, SI units (metres, seconds, radians). A scene is immutable; the
simulator reads it through :meth:`Scene.compile`, which flattens it into the arrays its ray caster needs.

Object ids are positions in :meth:`Scene.objects`: the static primitives in order, then the volumes, then
the mobile objects. Every return of the simulator carries the id of the object it hit.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from slamfd.core.errors import SceneError

from .kinds import KIND_CODE, MOBILE_KINDS, STATIC_KINDS, VOLUME_KINDS


def _points(value, name: str) -> np.ndarray:
    pts = np.asarray(value, dtype=np.float64)
    if pts.ndim != 2 or pts.shape[1] != 2:
        raise SceneError(f"{name} must have shape (M, 2), but had shape {pts.shape}")
    return pts


def _vec(value, n: int, name: str) -> np.ndarray:
    if type(value) is np.ndarray and value.dtype == np.float64 and value.shape == (n,):
        return value  # the common case, made by the scene builders (a random world has ~600 discs)
    arr = np.asarray(value, dtype=np.float64).reshape(-1)
    if arr.shape != (n,):
        raise SceneError(f"{name} must have {n} numbers, but was {value!r}")
    return arr


#: The activity window of a mobile object that is always there.
ALWAYS = (-np.inf, np.inf)


def _window(value, name: str) -> tuple[float, float]:
    if type(value) is tuple and len(value) == 2 and type(value[0]) is float and type(value[1]) is float:
        t0, t1 = value  # already Python floats
    else:
        t0, t1 = _vec(value, 2, name).tolist()  # Python floats
    if not t0 <= t1:
        raise SceneError(f"{name} must be (start, end) with start <= end, but was {value!r}")
    return t0, t1


# --------------------------------------------------------------------------------------------- static


@dataclass(frozen=True)
class Glass:
    """The glass material of a pane (a polyline of kind ``glass``): what a beam that hits it does.

    A beam that meets the pane at incidence ``theta`` (between the beam and the pane's normal) returns from
    the pane with probability ``p_pane = pane_return * cos(theta) ** k``, where ``k = ln 2 / -ln
    cos(pane_angle_deg)`` (so ``p_pane`` is half of ``pane_return`` at ``pane_angle_deg``); otherwise it is
    reflected specularly with the Schlick reflectance ``R = reflectance + (1 - reflectance) * (1 -
    cos(theta)) ** 5`` or passes through the pane: ``p_mirror = (1 - p_pane) R``, ``p_through = (1 -
    p_pane) (1 - R)``. One glass interaction a beam (a bounce limit of 1): after it, the next surface the
    beam meets returns it, glass or not.

    Parameters
    ----------
    pane_return : float in [0, 1], probability of a return from the pane at normal incidence.
    pane_angle_deg : float in (0, 90), degrees, the incidence at which that probability has halved.
    reflectance : float in [0, 1], the specular reflectance at normal incidence (Schlick's R0; 0.04 for
        plain float glass, more for a coated pane).
    """

    pane_return: float = 0.9
    pane_angle_deg: float = 15.0
    reflectance: float = 0.1

    def __post_init__(self):
        for name, lo, hi, open_ in (
            ("pane_return", 0.0, 1.0, False),
            ("pane_angle_deg", 0.0, 90.0, True),
            ("reflectance", 0.0, 1.0, False),
        ):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float, np.floating, np.integer)):
                raise SceneError(f"glass.{name} must be a number, but was {v!r}")
            v = float(v)
            bad = not (lo < v < hi) if open_ else not (lo <= v <= hi)
            if bad:
                span = f"in ({lo:g}, {hi:g})" if open_ else f"in [{lo:g}, {hi:g}]"
                raise SceneError(f"glass.{name} must be {span}, but was {v!r}")
            object.__setattr__(self, name, v)

    @property
    def exponent(self) -> float:
        """The exponent ``k`` of ``cos(theta) ** k`` in the pane-return probability."""
        return math.log(2.0) / -math.log(math.cos(math.radians(self.pane_angle_deg)))

    def probabilities(self, theta) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The probabilities (pane, mirror, through) at the incidence ``theta`` (radians, array-like)."""
        c = np.abs(np.cos(np.asarray(theta, dtype=np.float64)))
        pane = self.pane_return * c**self.exponent
        r = self.reflectance + (1.0 - self.reflectance) * (1.0 - c) ** 5
        return pane, (1.0 - pane) * r, (1.0 - pane) * (1.0 - r)


@dataclass(frozen=True, eq=False)
class Polyline:
    """An open chain of segments (roadside, wall, guardrail, curb, glass pane).

    Parameters
    ----------
    points : array of shape (M, 2), M >= 2, metres, world frame.
    reflectivity : float in (0, 1], remission of the surface.
    kind : one of :data:`scenes.kinds.STATIC_KINDS`.
    glass : the :class:`Glass` material of a pane: set (the defaults) when ``kind`` is ``glass``, and only
        then; None for an opaque polyline.
    """

    points: np.ndarray
    reflectivity: float = 0.5
    kind: str = "wall"
    glass: Glass | None = None

    def __post_init__(self):
        object.__setattr__(self, "points", _points(self.points, "polyline points"))
        if self.kind == "glass" and self.glass is None:
            object.__setattr__(self, "glass", Glass())
        if self.glass is not None and self.kind != "glass":
            raise SceneError(f"a polyline with a glass material must have kind glass, but had {self.kind!r}")

    def segments(self) -> np.ndarray:
        """Segments as an array of shape (M-1, 4): x0, y0, x1, y1."""
        p = self.points
        return np.hstack([p[:-1], p[1:]])


@dataclass(frozen=True, eq=False)
class Polygon:
    """A closed simple polygon (building, boulder, parked car); the last vertex joins the first.

    Parameters
    ----------
    points : array of shape (M, 2), M >= 3, metres, world frame, not repeated at the end.
    reflectivity : float in (0, 1].
    kind : one of :data:`scenes.kinds.STATIC_KINDS`.
    """

    points: np.ndarray
    reflectivity: float = 0.5
    kind: str = "building"

    def __post_init__(self):
        object.__setattr__(self, "points", _points(self.points, "polygon points"))
        if self.kind == "glass":
            raise SceneError("glass is a material of polylines only, not of a polygon")

    def segments(self) -> np.ndarray:
        """Edges as an array of shape (M, 4): x0, y0, x1, y1 (closing edge included)."""
        p = self.points
        return np.hstack([p, np.roll(p, -1, axis=0)])


@dataclass(frozen=True, eq=False)
class Circle:
    """A solid disc seen by its rim (pole, tree trunk).

    Parameters
    ----------
    center : (2,) metres, world frame.
    radius : float > 0, metres.
    reflectivity : float in (0, 1].
    kind : one of :data:`scenes.kinds.STATIC_KINDS`.
    """

    center: np.ndarray
    radius: float
    reflectivity: float = 0.5
    kind: str = "pole"

    def __post_init__(self):
        object.__setattr__(self, "center", _vec(self.center, 2, "circle center"))
        if self.kind == "glass":
            raise SceneError("glass is a material of polylines only, not of a circle")


Static = Polyline | Polygon | Circle

# -------------------------------------------------------------------------------------------- volumes


@dataclass(frozen=True, eq=False)
class Volume:
    """A stochastic volume (vegetation or dust) bounded by a simple polygon.

    A beam inside the volume is stopped with rate ``density`` per metre (Beer-Lambert): the depth of a
    return is drawn anew for every beam of every frame, and a beam may pass through.

    Parameters
    ----------
    type : "vegetation" or "dust" (also the kind of its returns).
    points : array of shape (M, 2), M >= 3, the boundary polygon, world frame.
    density : float > 0, extinction coefficient in 1/m.
    reflectivity : float in (0, 1], remission of the leaves or particles.
    """

    type: str
    points: np.ndarray
    density: float = 1.0
    reflectivity: float = 0.3

    def __post_init__(self):
        object.__setattr__(self, "points", _points(self.points, "volume points"))

    @property
    def kind(self) -> str:
        """The object's kind (its ``type``)."""
        return self.type

    def segments(self) -> np.ndarray:
        """Boundary edges as an array of shape (M, 4)."""
        p = self.points
        return np.hstack([p, np.roll(p, -1, axis=0)])


# --------------------------------------------------------------------------------------------- mobile


@dataclass(frozen=True, eq=False)
class Box:
    """A rectangular mobile object (car, truck) moving at constant speed and turn rate.

    Parameters
    ----------
    size : (2,) length along its heading and width, metres.
    pose : (3,) x, y, yaw of its centre at t = 0, world frame.
    velocity : (2,) world-frame velocity at t = 0, m/s.
    yaw_rate : float, rad/s; the velocity turns with the heading.
    reflectivity : float in (0, 1].
    kind : one of :data:`scenes.kinds.MOBILE_KINDS`.
    active : (start, end) seconds, the time window in which the object exists; outside it the object is
        not in the scene and must not be seen. Default :data:`ALWAYS`. Long circuits use it to hand a car
        on from one road section to the next, and to keep cars that are far from the vehicle out of a frame.
    """

    size: np.ndarray
    pose: np.ndarray
    velocity: np.ndarray = field(default_factory=lambda: np.zeros(2))
    yaw_rate: float = 0.0
    reflectivity: float = 0.6
    kind: str = "car"
    active: tuple = ALWAYS

    def __post_init__(self):
        object.__setattr__(self, "size", _vec(self.size, 2, "box size"))
        object.__setattr__(self, "pose", _vec(self.pose, 3, "box pose"))
        object.__setattr__(self, "velocity", _vec(self.velocity, 2, "box velocity"))
        object.__setattr__(self, "active", _window(self.active, "box active"))

    def active_at(self, t):
        """True where the object exists at time(s) ``t`` seconds (see ``active``)."""
        return (self.active[0] <= np.asarray(t)) & (np.asarray(t) <= self.active[1])

    def pose_at(self, t: float) -> np.ndarray:
        """Pose (3,) of the centre at time ``t`` seconds."""
        x, y, yaw = self.pose
        vx, vy = self.velocity
        w = self.yaw_rate
        if abs(w) < 1e-12:
            return np.array([x + vx * t, y + vy * t, yaw])
        # the velocity vector rotates at the yaw rate: integrate exactly
        s, c = np.sin(w * t), np.cos(w * t)
        dx = (vx * s - vy * (1.0 - c)) / w
        dy = (vy * s + vx * (1.0 - c)) / w
        return np.array([x + dx, y + dy, yaw + w * t])

    def corners_at(self, t: float) -> np.ndarray:
        """The four corners (4, 2) at time ``t``, counter-clockwise."""
        x, y, yaw = self.pose_at(t)
        hl, hw = self.size / 2.0
        local = np.array([[hl, hw], [-hl, hw], [-hl, -hw], [hl, -hw]])
        c, s = np.cos(yaw), np.sin(yaw)
        return local @ np.array([[c, s], [-s, c]]) + (x, y)


@dataclass(frozen=True, eq=False)
class Disc:
    """A small round mobile object (pedestrian, cyclist) moving at constant velocity.

    Parameters
    ----------
    radius : float > 0, metres.
    center : (2,) position at t = 0, world frame.
    velocity : (2,) m/s, world frame.
    reflectivity : float in (0, 1].
    kind : one of :data:`scenes.kinds.MOBILE_KINDS`.
    active : (start, end) seconds, the time window in which the object exists (see :class:`Box`).
    """

    radius: float
    center: np.ndarray
    velocity: np.ndarray = field(default_factory=lambda: np.zeros(2))
    reflectivity: float = 0.4
    kind: str = "pedestrian"
    active: tuple = ALWAYS

    def __post_init__(self):
        object.__setattr__(self, "center", _vec(self.center, 2, "disc center"))
        object.__setattr__(self, "velocity", _vec(self.velocity, 2, "disc velocity"))
        object.__setattr__(self, "active", _window(self.active, "disc active"))

    def active_at(self, t):
        """True where the object exists at time(s) ``t`` seconds (see ``active``)."""
        return (self.active[0] <= np.asarray(t)) & (np.asarray(t) <= self.active[1])

    def center_at(self, t: float) -> np.ndarray:
        """Centre (2,) at time ``t`` seconds."""
        return self.center + self.velocity * t


Mobile = Box | Disc

# ----------------------------------------------------------------------------------------- trajectory


def wrap_angle(a):
    """Wrap angles (radians) to (-pi, pi]."""
    a = np.asarray(a, dtype=np.float64)
    w = np.mod(a + np.pi, 2.0 * np.pi) - np.pi
    return np.where(w == -np.pi, np.pi, w)


@dataclass(frozen=True, eq=False)
class LineTrajectory:
    """Drive straight from ``start`` (x, y, yaw) along its heading at ``speed`` m/s for ``frames`` frames."""

    start: np.ndarray
    speed: float = 10.0
    frames: int = 50

    def __post_init__(self):
        object.__setattr__(self, "start", _vec(self.start, 3, "trajectory start"))

    def route_frames(self, period: float) -> None:
        """A line has no end: every frame lies on it (None; see :meth:`WaypointTrajectory.route_frames`)."""
        return None

    def pose_at(self, t: float) -> np.ndarray:
        """True vehicle pose (3,) at time ``t`` seconds."""
        x, y, yaw = self.start
        d = self.speed * t
        return np.array([x + d * np.cos(yaw), y + d * np.sin(yaw), float(wrap_angle(yaw))])


@dataclass(frozen=True, eq=False)
class WaypointTrajectory:
    """Follow the polyline through ``points`` at ``speed`` m/s, heading along it.

    The heading is the direction of the chord between the points ``smoothing`` metres behind and ahead,
    so it turns smoothly through corners instead of jumping. The route ends at the last waypoint: the
    simulator refuses frames past it (:meth:`route_frames`); only the pose arithmetic extrapolates along
    the first and last segments (the labeler's pre-roll drives backwards from the first).
    """

    points: np.ndarray
    speed: float = 10.0
    frames: int = 50
    smoothing: float = 2.0

    def __post_init__(self):
        pts = _points(self.points, "trajectory points")
        object.__setattr__(self, "points", pts)
        seg = np.diff(pts, axis=0)
        length = np.hypot(seg[:, 0], seg[:, 1])
        object.__setattr__(self, "_cum", np.concatenate([[0.0], np.cumsum(length)]))

    @property
    def length(self) -> float:
        """Total arc length of the route, metres."""
        return float(self._cum[-1])

    def point_at_distance(self, s) -> np.ndarray:
        """Positions (..., 2) at arc lengths ``s`` (metres), extrapolated linearly beyond both ends."""
        s = np.asarray(s, dtype=np.float64)
        cum, pts = self._cum, self.points
        i = np.clip(np.searchsorted(cum, s, side="right") - 1, 0, len(pts) - 2)
        seg_len = cum[i + 1] - cum[i]
        u = (s - cum[i]) / np.where(seg_len > 0, seg_len, 1.0)
        return pts[i] + u[..., None] * (pts[i + 1] - pts[i])

    def route_frames(self, period: float) -> int:
        """How many frames (at times ``k * period``, seconds) lie on the route: the frames ``k`` whose
        distance ``speed * k * period`` is at most :attr:`length` (a vehicle at rest stays on it)."""
        if self.speed <= 0:
            return 2**62
        return int(np.floor(self.length / (self.speed * period) + 1e-9)) + 1

    def pose_at(self, t: float) -> np.ndarray:
        """True vehicle pose (3,) at time ``t`` seconds."""
        s = self.speed * t
        p = self.point_at_distance(s)
        a = self.point_at_distance(s - self.smoothing)
        b = self.point_at_distance(s + self.smoothing)
        yaw = np.arctan2(b[1] - a[1], b[0] - a[0])
        return np.array([p[0], p[1], float(wrap_angle(yaw))])


Trajectory = LineTrajectory | WaypointTrajectory

# ---------------------------------------------------------------------------------------------- scene


@dataclass(frozen=True)
class CompiledScene:
    """Flat world-frame arrays of a scene's static part, as the ray caster reads them.

    Attributes
    ----------
    seg : (S, 4) float64, static segments x0, y0, x1, y1.
    seg_object : (S,) int32, object id of each segment.
    circle : (C, 3) float64, static circles cx, cy, r.
    circle_object : (C,) int32.
    vseg : (V, 4) float64, boundary edges of the volumes.
    vseg_volume : (V,) int32, index of the volume of each edge (into ``volume_*``).
    volume_object : (K,) int32, object id of each volume.
    volume_density : (K,) float64, 1/m.
    object_kind : (O,) int16, kind code of every object id.
    object_reflectivity : (O,) float64.
    """

    seg: np.ndarray
    seg_object: np.ndarray
    circle: np.ndarray
    circle_object: np.ndarray
    vseg: np.ndarray
    vseg_volume: np.ndarray
    volume_object: np.ndarray
    volume_density: np.ndarray
    object_kind: np.ndarray
    object_reflectivity: np.ndarray


@dataclass(frozen=True, eq=False)
class Scene:
    """A complete scene: what the world is and how the vehicle drives through it.

    Parameters
    ----------
    name : the scene's name (a family name, or the YAML ``name``).
    static : tuple of :class:`Polyline`, :class:`Polygon`, :class:`Circle`.
    volumes : tuple of :class:`Volume`.
    mobile : tuple of :class:`Box`, :class:`Disc`.
    trajectory : :class:`LineTrajectory` or :class:`WaypointTrajectory`.
    sensor : dict of sensor settings from the YAML ``sensor:`` block (validated by the simulator).
    family : the family that generated it, or None for a hand-written scene.
    params : the family parameters actually used (after randomization), for provenance.
    source : the file it was loaded from, if any (error messages name it).
    """

    name: str
    static: tuple = ()
    volumes: tuple = ()
    mobile: tuple = ()
    trajectory: Trajectory = field(default_factory=lambda: LineTrajectory(np.zeros(3)))
    sensor: dict = field(default_factory=dict)
    family: str | None = None
    params: dict = field(default_factory=dict)
    source: str | None = None

    def objects(self) -> list:
        """Every object, indexed by object id: static, then volumes, then mobile."""
        return [*self.static, *self.volumes, *self.mobile]

    @property
    def first_volume_id(self) -> int:
        """Object id of the first volume: volumes follow the static objects."""
        return len(self.static)

    @property
    def first_mobile_id(self) -> int:
        """Object id of the first mobile object: mobiles follow the volumes."""
        return len(self.static) + len(self.volumes)

    def mobile_windows(self) -> np.ndarray:
        """Activity windows of the mobile objects, (M, 2) float64 start, end seconds (cached)."""
        cached = self.__dict__.get("_mobile_windows")
        if cached is None:
            cached = np.array([m.active for m in self.mobile], dtype=np.float64).reshape(-1, 2)
            object.__setattr__(self, "_mobile_windows", cached)
        return cached

    def mobile_active(self, t0: float, t1: float | None = None) -> np.ndarray:
        """Indices into ``mobile`` of the objects that exist at some time in ``[t0, t1]`` (``t1`` default t0).

        A frame's sweep spans ``[t, t + sweep]``: pass both ends to get every object it may see.
        """
        w = self.mobile_windows()
        t1 = t0 if t1 is None else t1
        return np.flatnonzero((w[:, 0] <= t1) & (w[:, 1] >= t0))

    def compile(self) -> CompiledScene:
        """Flatten the static part and the volumes into :class:`CompiledScene` arrays (cached)."""
        cached = self.__dict__.get("_compiled")
        if cached is not None:
            return cached
        segs, seg_obj, circ, circ_obj = [], [], [], []
        for oid, obj in enumerate(self.static):
            if isinstance(obj, Circle):
                circ.append((obj.center[0], obj.center[1], obj.radius))
                circ_obj.append(oid)
            else:
                s = obj.segments()
                segs.append(s)
                seg_obj.append(np.full(len(s), oid))
        vsegs, vseg_vol = [], []
        for k, vol in enumerate(self.volumes):
            s = vol.segments()
            vsegs.append(s)
            vseg_vol.append(np.full(len(s), k))
        objs = self.objects()
        compiled = CompiledScene(
            seg=np.vstack(segs) if segs else np.zeros((0, 4)),
            seg_object=(np.concatenate(seg_obj) if seg_obj else np.zeros(0)).astype(np.int32),
            circle=np.array(circ, dtype=np.float64).reshape(-1, 3),
            circle_object=np.array(circ_obj, dtype=np.int32),
            vseg=np.vstack(vsegs) if vsegs else np.zeros((0, 4)),
            vseg_volume=(np.concatenate(vseg_vol) if vseg_vol else np.zeros(0)).astype(np.int32),
            volume_object=np.arange(len(self.volumes), dtype=np.int32) + self.first_volume_id,
            volume_density=np.array([v.density for v in self.volumes], dtype=np.float64),
            object_kind=np.array([KIND_CODE[o.kind] for o in objs], dtype=np.int16),
            object_reflectivity=np.array([o.reflectivity for o in objs], dtype=np.float64),
        )
        object.__setattr__(self, "_compiled", compiled)
        return compiled

    def validate_kinds(self) -> None:
        """Raise ``ValueError`` if an object's kind does not fit its role (static, volume, mobile)."""
        for role, objs, allowed in (
            ("static", self.static, STATIC_KINDS),
            ("volumes", self.volumes, VOLUME_KINDS),
            ("mobile", self.mobile, MOBILE_KINDS),
        ):
            for i, o in enumerate(objs):
                if o.kind == "glass" and not isinstance(o, Polyline):
                    raise SceneError(f"{role}[{i}].kind: glass is a material of polylines only")
                if o.kind not in allowed:
                    raise SceneError(
                        f"{role}[{i}].kind: must be one of {', '.join(sorted(allowed))}, but was {o.kind!r}"
                    )
