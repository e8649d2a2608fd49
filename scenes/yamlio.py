"""Scene YAML files: read and validate them into a :class:`~scenes.model.Scene`, and write a scene back.

The format (docs/scene-file.md describes every key)::

    name: my-corridor
    static:
      - {type: polyline, points: [[-100, 4], [300, 4]], reflectivity: 0.5, kind: wall}
      - {type: circle, center: [40, -3], radius: 0.15, kind: pole}
      - {type: polygon, points: [[20, -6], [24, -6], [24, -9], [20, -9]], kind: building}
    volumes:
      - {type: vegetation, points: [[0, 6], [50, 6], [50, 9], [0, 9]], density: 3.0}
    mobile:
      - {type: box, size: [4.5, 1.8], pose: [30, 1.5, 0.0], velocity: [12.0, 0.0]}
    trajectory: {type: line, start: [0, 0, 0], speed: 10.0, frames: 50}
    sensor: {range_noise: 0.04, dropout: 0.01}

Extensions beyond the contract: ``mobile[i].active: [t0, t1]`` (the object's activity window, seconds),
``trajectory.smoothing`` (waypoints only), and ``family`` / ``params`` (written by :func:`dump_scene` for a
generated scene, so that a dumped family scene keeps its provenance and semantic label).

Every validation error is one :class:`~slamfd.core.errors.SceneError` line naming the file, the key path and
the
bad value, for example ``my.yaml: static[1].radius: must be > 0, but was -0.5``.
"""

from __future__ import annotations

import dataclasses
import difflib
import math
import warnings
from pathlib import Path

import numpy as np
import shapely
import yaml
from shapely.validation import explain_validity

from slamfd.core import yamlload
from slamfd.core.bounds import MAX_COORDINATE, MAX_SPEED
from slamfd.core.errors import SceneError, SlamfdWarning, key_error
from slamfd.core.poses import wrap

from .kinds import MOBILE_KINDS, STATIC_KINDS, VOLUME_KINDS
from .model import (
    ALWAYS,
    Box,
    Circle,
    Disc,
    Glass,
    LineTrajectory,
    Polygon,
    Polyline,
    Scene,
    Volume,
    WaypointTrajectory,
)

__all__ = ["dump_scene", "load_scene", "scene_from_dict", "scene_to_dict"]

TOP_KEYS = ("name", "static", "volumes", "mobile", "trajectory", "sensor", "family", "params")

#: For each ``type`` of each list: the class, the allowed keys and the required ones.
_STATIC = {
    "polyline": (Polyline, ("type", "points", "reflectivity", "kind", "glass"), ("points",)),
    "polygon": (Polygon, ("type", "points", "reflectivity", "kind"), ("points",)),
    "circle": (Circle, ("type", "center", "radius", "reflectivity", "kind"), ("center", "radius")),
}
#: The keys of a pane's ``glass:`` mapping: (low, high, whether both bounds are open).
_GLASS_KEYS = {
    "pane_return": (0.0, 1.0, False),
    "pane_angle_deg": (0.0, 90.0, True),
    "reflectance": (0.0, 1.0, False),
}
_VOLUME_KEYS = ("type", "points", "density", "reflectivity")
_MOBILE = {
    "box": (
        Box,
        ("type", "size", "pose", "velocity", "yaw_rate", "reflectivity", "kind", "active"),
        ("size", "pose"),
    ),
    "disc": (
        Disc,
        ("type", "radius", "center", "velocity", "reflectivity", "kind", "active"),
        ("radius", "center"),
    ),
}
_TRAJECTORY = {
    "line": (LineTrajectory, ("type", "start", "speed", "frames"), ("start",)),
    "waypoints": (WaypointTrajectory, ("type", "points", "speed", "frames", "smoothing"), ("points",)),
}


# ------------------------------------------------------------------------------------------- reading


def load_scene(path) -> Scene:
    """Read and validate the scene YAML file at ``path``.

    Raises
    ------
    SceneError
        One line naming the file, the key path and the bad value; for malformed YAML, the file, line and
        column; for a missing file, the file.
    """
    source = str(path)
    try:
        text = Path(path).read_text(encoding="utf-8")
    except FileNotFoundError:
        raise SceneError(f"{source}: no such scene file") from None
    except (OSError, UnicodeDecodeError) as err:
        raise SceneError(f"{source}: cannot read the scene file: {err}") from None
    try:
        data = yamlload.load(text, strict=True)  # 1e-3 is a float; duplicate keys and alias bombs refused
    except yaml.MarkedYAMLError as err:
        mark = err.problem_mark or err.context_mark
        where = f"line {mark.line + 1}, column {mark.column + 1}: " if mark else ""
        what = " ".join(p for p in (err.context, err.problem) if p)
        raise SceneError(f"{source}: {where}malformed YAML: {' '.join(what.split())}") from None
    except yaml.YAMLError as err:
        raise SceneError(f"{source}: malformed YAML: {' '.join(str(err).split())}") from None
    return scene_from_dict(data, source)


class _Reader:
    """Validating accessors that know the source file, so every error names it."""

    def __init__(self, source: str):
        self.source = source

    def error(self, path: str, value, problem: str) -> SceneError:
        return key_error(self.source, path or "(top level)", value, problem)

    def mapping(self, value, path: str, valid, required=()) -> dict:
        if not isinstance(value, dict):
            raise self.error(path, value, "must be a mapping")
        for key in value:
            if key not in valid:
                close = difflib.get_close_matches(str(key), valid, n=1)
                hint = f"did you mean {close[0]!r}? " if close else ""
                raise self.error(path, key, f"unknown key ({hint}valid keys: {', '.join(sorted(valid))})")
        for key in required:
            if key not in value:
                raise self.error(_join(path, key), None, "is required")
        return value

    def items(self, value, path: str) -> list:
        if value is None:
            return []
        if not isinstance(value, list):
            raise self.error(path, value, "must be a list")
        return value

    def number(self, value, path: str, *, gt=None, ge=None, le=None) -> float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise self.error(path, value, "must be a number")
        if not math.isfinite(value):
            raise self.error(path, value, "must be a finite number")
        if gt is not None and not value > gt:
            raise self.error(path, value, f"must be > {gt}")
        if ge is not None and not value >= ge:
            raise self.error(path, value, f"must be >= {ge}")
        if le is not None and not value <= le:
            raise self.error(path, value, f"must be <= {le}")
        return float(value)

    def integer(self, value, path: str, *, ge=None) -> int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise self.error(path, value, "must be an integer")
        if ge is not None and value < ge:
            raise self.error(path, value, f"must be >= {ge}")
        return int(value)

    def vector(self, value, path: str, n: int, bound: float | None = MAX_COORDINATE) -> list[float]:
        """``n`` numbers, each within +-``bound`` (default MAX_COORDINATE: coordinates, sizes and times)."""
        if not isinstance(value, list) or len(value) != n:
            raise self.error(path, value, f"must be a list of {n} numbers")
        out = [self.number(v, f"{path}[{i}]") for i, v in enumerate(value)]
        for i, v in enumerate(out):
            if bound is not None and abs(v) > bound:
                raise self.error(f"{path}[{i}]", v, f"must be within +-{MAX_COORDINATE:g} (slamfd's bound)")
        return out

    def velocity(self, value, path: str) -> list[float]:
        """A velocity ``[vx, vy]``, m/s, of at most MAX_SPEED."""
        v = self.vector(value, path, 2, bound=None)
        if math.hypot(*v) > MAX_SPEED:
            raise self.error(path, value, f"must be a speed of at most {MAX_SPEED:g} m/s")
        return v

    def points(self, value, path: str, min_points: int) -> np.ndarray:
        if not isinstance(value, list):
            raise self.error(path, value, "must be a list of [x, y] points")
        pts = np.array([self.vector(p, f"{path}[{i}]", 2) for i, p in enumerate(value)]).reshape(-1, 2)
        if len(pts) < min_points:
            raise self.error(path, value, f"must have at least {min_points} points")
        return pts

    def choice(self, value, path: str, valid) -> str:
        if not isinstance(value, str) or value not in valid:
            raise self.error(path, value, f"must be one of {', '.join(sorted(valid))}")
        return value

    def reflectivity(self, d: dict, path: str, out: dict) -> None:
        if "reflectivity" in d:
            out["reflectivity"] = self.number(d["reflectivity"], _join(path, "reflectivity"), gt=0, le=1)

    def no_zero_edges(self, pts: np.ndarray, path: str, value, closed: bool) -> None:
        edges = np.diff(np.vstack([pts, pts[:1]]) if closed else pts, axis=0)
        zero = np.flatnonzero(np.hypot(edges[:, 0], edges[:, 1]) == 0.0)
        if len(zero):
            i = int(zero[0])
            j = (i + 1) % len(pts)
            hint = "; a polygon closes itself, do not repeat its first point" if closed and j == 0 else ""
            raise self.error(path, value, f"has a zero-length edge (points {i} and {j} coincide{hint})")

    def simple_polygon(self, pts: np.ndarray, path: str, value) -> None:
        self.no_zero_edges(pts, path, value, closed=True)
        poly = shapely.Polygon(pts)
        if not (poly.is_valid and poly.exterior.is_simple) or poly.area <= 0.0:
            why = explain_validity(poly) if not poly.is_valid else "zero area"
            raise self.error(path, value, f"must be a simple polygon ({why})")


def _join(path: str, key) -> str:
    return f"{path}.{key}" if path else str(key)


def _typed(r: _Reader, d, path: str, table: dict) -> tuple[str, dict]:
    """Check that ``d`` is a mapping with a known ``type`` and only that type's keys."""
    if not isinstance(d, dict):
        raise r.error(path, d, "must be a mapping")
    if "type" not in d:
        raise r.error(_join(path, "type"), None, f"is required (one of {', '.join(sorted(table))})")
    kind = r.choice(d["type"], _join(path, "type"), table)
    _, keys, required = table[kind]
    r.mapping(d, path, keys, required)
    return kind, d


def _static(r: _Reader, d, path: str):
    typ, d = _typed(r, d, path, _STATIC)
    cls = _STATIC[typ][0]
    kw: dict = {}
    if typ == "circle":
        kw["center"] = r.vector(d["center"], _join(path, "center"), 2)
        kw["radius"] = r.number(d["radius"], _join(path, "radius"), gt=0, le=MAX_COORDINATE)
    else:
        ppath = _join(path, "points")
        pts = r.points(d["points"], ppath, 3 if typ == "polygon" else 2)
        if typ == "polygon":
            r.simple_polygon(pts, ppath, d["points"])
        else:
            r.no_zero_edges(pts, ppath, d["points"], closed=False)
        _warn_if_jagged(r, pts, ppath, closed=typ == "polygon")
        kw["points"] = pts
    r.reflectivity(d, path, kw)
    if "kind" in d:
        kw["kind"] = r.choice(d["kind"], _join(path, "kind"), STATIC_KINDS)
        if kw["kind"] == "glass" and typ != "polyline":
            raise r.error(_join(path, "kind"), "glass", "glass is a material of polylines only")
    if "glass" in d:
        if kw.get("kind") != "glass":
            raise r.error(_join(path, "glass"), d["glass"], "is the material of a pane: needs kind: glass")
        kw["glass"] = _glass(r, d["glass"], _join(path, "glass"))
    return cls(**kw)


#: A finely sampled curve zigzags when the direction change from one facet to the next varies by at least
#: this much (degrees, the median over its gently turning vertices) and by more than the turn itself.
JAGGED_DEGREES = 1.0


def _turns(points, closed: bool) -> tuple[np.ndarray, np.ndarray]:
    """The turning angle (radians) at each inner vertex of the line ``points`` (M, 2), and the lengths of
    its segments (zero-length ones left out); a closed line turns at every vertex."""
    p = np.asarray(points, dtype=np.float64)
    if closed:
        p = np.vstack([p, p[:2]])
    seg = np.diff(p, axis=0)
    length = np.hypot(seg[:, 0], seg[:, 1])
    seg, length = seg[length > 0], length[length > 0]
    return wrap(np.diff(np.arctan2(seg[:, 1], seg[:, 0]))), length


def zigzag(points, closed: bool = False) -> float | None:
    """How much a finely sampled line zigzags: the median change (degrees) of the turning angle from one
    vertex to the next, over the vertices that turn by less than 10 degrees between segments shorter than
    2 m; None when fewer than 8 such pairs (a line of few or long segments, or with corners only).

    A smooth curve sampled evenly turns by the same angle at every vertex (0 here); its points rounded to
    1 cm give degrees (docs/scene-file.md, "Curves").

    Examples
    --------
    >>> a = np.linspace(0.0, 2.0 * np.pi, 720)
    >>> ring = np.c_[21.0 * np.cos(a), 21.0 * np.sin(a)]
    >>> round(zigzag(ring), 6), round(zigzag(np.round(ring, 2)), 1)
    (0.0, 2.8)
    """
    turn, length = _turns(points, closed)
    gentle = (np.abs(turn) < math.radians(10.0)) & (length[:-1] < 2.0) & (length[1:] < 2.0)
    pairs = gentle[:-1] & gentle[1:]
    if pairs.sum() < 8:
        return None
    return math.degrees(float(np.median(np.abs(np.diff(turn)[pairs]))))


def _warn_if_jagged(r: _Reader, pts: np.ndarray, path: str, closed: bool) -> None:
    """Warn of a finely sampled line whose facets zigzag (:func:`zigzag`) by at least
    :data:`JAGGED_DEGREES` and by more than its median turn, as rounded coordinates make it: the labels read
    each facet's normal as drawn, so a degenerate curve can read as observable."""
    zig = zigzag(pts, closed)
    if zig is None or zig < JAGGED_DEGREES:
        return
    turn = math.degrees(float(np.median(np.abs(_turns(pts, closed)[0]))))
    if zig <= turn:
        return
    warnings.warn(
        f"{r.source}: {path}: its {len(pts)} points zigzag (the turn changes by a median {zig:.1f} degrees "
        f"from one vertex to the next, against a median turn of {turn:.1f}): rounded coordinates? The labels "
        "read each facet's normal as drawn, so a degenerate curve can read as observable; write the points "
        "at full precision (docs/scene-file.md, Curves)",
        SlamfdWarning,
        stacklevel=2,
    )


def _glass(r: _Reader, d, path: str) -> Glass:
    """A polyline's ``glass:`` mapping (every key optional, the :class:`Glass` defaults)."""
    if d is None:
        return Glass()
    r.mapping(d, path, _GLASS_KEYS)
    kw = {}
    for key, (lo, hi, open_) in _GLASS_KEYS.items():
        if key in d:
            kpath = _join(path, key)
            v = r.number(d[key], kpath, **({"gt": lo} if open_ else {"ge": lo}))
            if (open_ and not v < hi) or v > hi:
                raise r.error(kpath, d[key], f"must be {'<' if open_ else '<='} {hi:g}")
            kw[key] = v
    return Glass(**kw)


def _volume(r: _Reader, d, path: str) -> Volume:
    if not isinstance(d, dict):
        raise r.error(path, d, "must be a mapping")
    r.mapping(d, path, _VOLUME_KEYS, ("type", "points"))
    kw = {"type": r.choice(d["type"], _join(path, "type"), VOLUME_KINDS)}
    ppath = _join(path, "points")
    kw["points"] = r.points(d["points"], ppath, 3)
    r.simple_polygon(kw["points"], ppath, d["points"])
    if "density" in d:
        kw["density"] = r.number(d["density"], _join(path, "density"), gt=0)
    r.reflectivity(d, path, kw)
    return Volume(**kw)


def _mobile(r: _Reader, d, path: str):
    typ, d = _typed(r, d, path, _MOBILE)
    cls = _MOBILE[typ][0]
    kw: dict = {}
    if typ == "box":
        size = r.vector(d["size"], _join(path, "size"), 2)
        for i, v in enumerate(size):
            r.number(v, f"{_join(path, 'size')}[{i}]", gt=0)
        kw["size"] = size
        kw["pose"] = r.vector(d["pose"], _join(path, "pose"), 3)
        _check_yaw(r, kw["pose"], _join(path, "pose"), d["pose"])
        if "yaw_rate" in d:
            kw["yaw_rate"] = r.number(d["yaw_rate"], _join(path, "yaw_rate"))
    else:
        kw["radius"] = r.number(d["radius"], _join(path, "radius"), gt=0, le=MAX_COORDINATE)
        kw["center"] = r.vector(d["center"], _join(path, "center"), 2)
    if "velocity" in d:
        kw["velocity"] = r.velocity(d["velocity"], _join(path, "velocity"))
    if "active" in d:
        apath = _join(path, "active")
        t0, t1 = r.vector(d["active"], apath, 2)
        if t1 < t0:
            raise r.error(apath, d["active"], "must be [start, end] with start <= end")
        kw["active"] = (t0, t1)
    r.reflectivity(d, path, kw)
    if "kind" in d:
        kw["kind"] = r.choice(d["kind"], _join(path, "kind"), MOBILE_KINDS)
    return cls(**kw)


def _trajectory(r: _Reader, d, path: str):
    typ, d = _typed(r, d, path, _TRAJECTORY)
    cls = _TRAJECTORY[typ][0]
    kw: dict = {}
    if typ == "line":
        kw["start"] = r.vector(d["start"], _join(path, "start"), 3)
        _check_yaw(r, kw["start"], _join(path, "start"), d["start"])
    else:
        ppath = _join(path, "points")
        kw["points"] = r.points(d["points"], ppath, 2)
        r.no_zero_edges(kw["points"], ppath, d["points"], closed=False)
        if "smoothing" in d:
            kw["smoothing"] = r.number(d["smoothing"], _join(path, "smoothing"), gt=0)
    if "speed" in d:
        kw["speed"] = r.number(d["speed"], _join(path, "speed"), ge=0, le=MAX_SPEED)
    if "frames" in d:
        kw["frames"] = r.integer(d["frames"], _join(path, "frames"), ge=1)
    return cls(**kw)


def _check_yaw(r: _Reader, vec, path: str, value) -> None:
    """A pose's yaw is in radians: refuse one beyond a full turn, most likely degrees."""
    yaw = float(vec[2])
    if abs(yaw) > 2 * math.pi + 1e-9:
        # the likely mistake: degrees; a yaw just past a turn (below two) may be radians unwrapped
        turn = (
            f"; radians past a turn? within one it is {math.remainder(yaw, 2 * math.pi):.6g} rad"
            if abs(yaw) < 4 * math.pi
            else ""
        )
        raise r.error(
            path,
            value,
            f"yaw is in radians and must be within [-2 pi, 2 pi] (degrees? "
            f"{yaw:g} degrees is {math.radians(yaw):.6g} rad{turn})",
        )


def _check_sensor(r: _Reader, scene: Scene) -> None:
    """Validate the ``sensor:`` block now (its keys: :mod:`scenes.sensor`), and that a
    waypoint route is long enough for the trajectory's ``frames`` at the sensor's rate."""
    from .rig import Rig
    from .sensor import LuxConfig

    config = LuxConfig.from_dict(dict(scene.sensor) or None, r.source)
    Rig.from_dict(dict(scene.sensor) or None, r.source)
    traj = scene.trajectory
    have = traj.route_frames(config.period)
    if have is not None and traj.frames > have:
        raise r.error(
            "trajectory.frames",
            traj.frames,
            f"the route ({traj.length:.1f} m at {traj.speed:g} m/s, one frame every "
            f"{config.period:g} s) holds only {have} frames: shorten frames, slow down or lengthen "
            f"the route",
        )


def scene_from_dict(d, source: str = "<scene>") -> Scene:
    """Validate the parsed YAML mapping ``d`` and build its :class:`Scene`.

    Parameters
    ----------
    d : the mapping (as ``yaml.safe_load`` gives it).
    source : the name errors start with, usually the file path.

    Raises
    ------
    SceneError
        One line naming ``source``, the key path and the bad value.
    """
    r = _Reader(source)
    r.mapping(d, "", TOP_KEYS)
    name = d.get("name", Path(source).stem or "scene")
    if not isinstance(name, str) or not name:
        raise r.error("name", name, "must be a non-empty string")
    static, volumes, mobile = (
        tuple(read(r, o, f"{key}[{i}]") for i, o in enumerate(r.items(d.get(key), key)))
        for key, read in (("static", _static), ("volumes", _volume), ("mobile", _mobile))
    )
    kw: dict = {}
    if d.get("trajectory") is not None:
        kw["trajectory"] = _trajectory(r, d["trajectory"], "trajectory")

    for key in ("sensor", "params"):
        value = d.get(key)
        if value is not None and not isinstance(value, dict):
            raise r.error(key, value, "must be a mapping")
        kw[key] = dict(value or {})
    family = d.get("family")
    if family is not None:
        _check_family(r, family, kw.get("params", {}), static or volumes or mobile)
    scene = Scene(
        name=name, static=static, volumes=volumes, mobile=mobile, family=family, source=source, **kw
    )
    _check_sensor(r, scene)
    _warn_if_inside_a_polygon(r, scene)
    if d.get("trajectory") is None:  # valid otherwise: say it, once the scene is known to load
        warnings.warn(
            f"{source}: no trajectory: the vehicle drives the default "
            f"{{type: line, start: [0, 0, 0], speed: 10.0, frames: 50}}",
            SlamfdWarning,
            stacklevel=2,
        )
    return scene


def _warn_if_inside_a_polygon(r: _Reader, scene: Scene) -> None:
    """Warn when the vehicle starts inside a static polygon: a polygon is a solid whose edges face outward
    (a building, a box), so a sensor inside it sees none of them; a room is a closed polyline."""
    import shapely

    start = np.asarray(scene.trajectory.pose_at(0.0), dtype=np.float64)
    for i, obj in enumerate(scene.static):
        if isinstance(obj, Polygon) and shapely.contains_xy(shapely.polygons(obj.points), start[0], start[1]):
            warnings.warn(
                f"{r.source}: static[{i}]: the vehicle starts inside this polygon (kind {obj.kind}), and a "
                "polygon is a solid whose edges face outward, so no sensor inside it sees them; draw walls "
                "around the vehicle as a polyline closed by repeating its first point",
                SlamfdWarning,
                stacklevel=3,
            )


def _check_family(r: _Reader, family, params: dict, has_geometry) -> None:
    """A ``family:`` tag is provenance (its semantic label reads ``params``): it must name a real family,
    carry only that family's parameters, and come with the geometry the family made."""
    from .registry import FAMILIES  # the registry imports this module

    if not isinstance(family, str):
        raise r.error("family", family, "must be a string")
    entry = FAMILIES.get(family)
    if entry is None:
        raise r.error("family", family, f"must be one of {', '.join(FAMILIES)}")
    for key in params:
        if key not in entry.param_keys:
            raise r.error(
                f"params.{key}",
                params[key],
                f"is not a parameter of {family} (valid: {', '.join(sorted(entry.param_keys))})",
            )
    if not has_geometry:
        raise r.error(
            "family",
            family,
            "tags a scene with no static, volume or mobile geometry; "
            "build the family with make_scene or give the geometry",
        )


# ------------------------------------------------------------------------------------------- writing


def _plain(value):
    """``value`` with numpy arrays and scalars, and tuples, turned into plain YAML-able Python."""
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    return value


def _in_turn(pose) -> list:
    """``pose`` (x, y, yaw) as a list, a yaw beyond a full turn brought within it (``math.remainder``), as
    the loader requires of a yaw in radians: a family's road can turn past 2 pi (a random road world's
    traffic reached -7.5 rad), and a yaw already within a turn is written as it is."""
    x, y, yaw = (float(v) for v in pose)
    return [x, y, yaw if abs(yaw) <= 2 * math.pi else math.remainder(yaw, 2 * math.pi)]


def _object_dict(obj, typ: str) -> dict:
    out = {"type": typ}
    for f in dataclasses.fields(obj):
        if f.name == "type":
            continue
        value = getattr(obj, f.name)
        if f.name == "active" and tuple(value) == ALWAYS:
            continue
        if f.name == "glass":
            if value is not None:
                out["glass"] = dataclasses.asdict(value)
            continue
        out[f.name] = _in_turn(value) if f.name == "pose" else _plain(value)
    return out


_TYPE_OF = {Polyline: "polyline", Polygon: "polygon", Circle: "circle", Box: "box", Disc: "disc"}


def scene_to_dict(scene: Scene) -> dict:
    """The YAML mapping of ``scene`` (every field written out, defaults included)."""
    traj = scene.trajectory
    if isinstance(traj, LineTrajectory):
        tdict = {"type": "line", "start": _in_turn(traj.start)}
    else:
        tdict = {"type": "waypoints", "points": traj.points.tolist(), "smoothing": float(traj.smoothing)}
    tdict.update(speed=float(traj.speed), frames=int(traj.frames))
    out = {
        "name": scene.name,
        "static": [_object_dict(o, _TYPE_OF[type(o)]) for o in scene.static],
        "volumes": [_object_dict(v, v.type) for v in scene.volumes],
        "mobile": [_object_dict(m, _TYPE_OF[type(m)]) for m in scene.mobile],
        "trajectory": tdict,
        "sensor": _plain(dict(scene.sensor)),
    }
    if scene.family is not None:
        out["family"] = scene.family
    if scene.params:
        out["params"] = _plain(dict(scene.params))
    return out


def _flat(value, depth: int) -> bool:
    """True if ``value`` is a scalar, or a list nested at most ``depth`` deep with scalars at the bottom."""
    if isinstance(value, dict):
        return False
    if isinstance(value, list):
        return depth > 0 and all(_flat(v, depth - 1) for v in value)
    return True


class _FlowObjects:
    """Writes each object as one flow mapping (``- {type: circle, center: [..], ...}``), in key order."""

    def represent_sequence(self, tag, sequence, flow_style=None):
        return super().represent_sequence(tag, sequence, flow_style=bool(sequence) and _flat(sequence, 2))

    def represent_mapping(self, tag, mapping, flow_style=None):
        flow = bool(mapping) and all(_flat(v, 2) for v in mapping.values())
        return super().represent_mapping(tag, mapping, flow_style=flow)


class _PyDumper(_FlowObjects, yaml.SafeDumper):
    """The scene dumper on PyYAML's Python emitter."""


# libyaml's emitter (PyYAML's C extension) when PyYAML has it: the same text (the representer stays
# PyYAML's Python one; tests/scenes/test_yamlio.py compares the two), three times faster
_Dumper = type("_Dumper", (_FlowObjects, yaml.CSafeDumper), {}) if hasattr(yaml, "CSafeDumper") else _PyDumper


def dump_scene(scene: Scene, path) -> None:
    """Write ``scene`` to the YAML file ``path``; :func:`load_scene` reads it back to equal arrays."""
    text = yaml.dump(scene_to_dict(scene), Dumper=_Dumper, sort_keys=False, width=110, allow_unicode=True)
    Path(path).write_text(text, encoding="utf-8")
