"""Reader of real 2D laser logs in the CARMEN format: plain text, gzip, or a zip archive holding one log.

One line a message. The laser records read, each one scan, in log order::

    FLASER n r_1 ... r_n x y theta odom_x odom_y odom_theta timestamp host logger_timestamp
    RLASER (the same, rear laser)
    ROBOTLASER1 laser_type start_angle field_of_view angular_resolution maximum_range accuracy remission_mode
                n r_1 ... r_n k rem_1 ... rem_k laser_pose_x laser_pose_y laser_pose_theta
                robot_pose_x robot_pose_y robot_pose_theta laser_tv laser_rv forward_safety_dist
                side_safety_dist turn_axis timestamp host logger_timestamp
    ROBOTLASER2 (the same, rear laser)
    RAWLASER1 ... RAWLASER4 laser_type start_angle field_of_view angular_resolution maximum_range accuracy
                remission_mode n r_1 ... r_n k rem_1 ... rem_k timestamp host logger_timestamp

and besides them ``ODOM x y theta tv rv accel timestamp host logger_timestamp`` (the odometry) and the
``PARAM`` lines ``robot_frontlaser_offset``, ``robot_frontlaser_side_offset``,
``robot_frontlaser_angular_offset`` and their ``robot_rearlaser_`` twins (the laser mounts). Every other line
(comments, ``NEFF``, ``TRUEPOS``, ``SYNC``, the ``VERTEX_SE2`` / ``EDGE_SE2`` lines of a g2o file, ...) is
skipped. The field lists are those of CARMEN's ``logger`` (``carmen_logwrite_*``) and ``readlog``. A trailing
``timestamp`` may be missing (then the scan's time is NaN); every other field must be there.

Poses and mounts (the frames are CARMEN's: the robot frame has x forward, y left; angles counter-clockwise):

- ``FLASER`` / ``RLASER``: ``x y theta`` is the pose of the *laser* in the world (the log's corrected pose
  in a corrected log), ``odom_*`` the robot's odometry pose. The mount of the laser on the robot comes from
  the ``PARAM`` offsets (forward, side, angular; 0 where the log has none), and the robot's pose is the
  laser's pose composed with the inverse mount.
- ``ROBOTLASER1/2``: ``robot_pose`` is the robot's (corrected) pose, and the mount is
  ``robot_pose^-1 * laser_pose`` (per record). The record has no separate odometry: ``odom`` is
  ``robot_pose``.
- ``RAWLASER1..4``: no pose at all; pose and odometry are the ``ODOM`` records interpolated at the scan's
  time (the nearest one beyond the first or last). The mount comes from the ``PARAM`` offsets
  (front for ``RAWLASER1``, rear for ``RAWLASER2``, none for 3 and 4).

Beam geometry:

- old records (``FLASER`` / ``RLASER``) carry none: the ``n`` beams cover ``fov`` (default 180 degrees)
  starting on the right, beam ``i`` at ``-fov / 2 + i * fov / n`` in the sensor frame. That is one degree
  apart from -90 degrees for the classic 180-beam SICK logs (Intel Research Lab, ACES); give
  ``fov = 181`` degrees for a 181-beam scan that spans 180 degrees inclusive.
- new records carry it: beam ``i`` at ``start_angle + i * angular_resolution``.

A reading at or above the maximum range, or at or below zero, is "no return" and is dropped. The maximum
range is ``max_range`` when given, else the record's ``maximum_range`` (new records), else the largest
reading among the old records read (the sensor's no-return code in these logs: 81.83 m in the Intel log,
50 m in ACES).

Which laser: a log may hold several lasers; one log becomes one sequence of one laser. With ``record=None``
the front laser is taken: its ``FLASER`` and ``ROBOTLASER1`` records (both, in log order, when a log mixes
the old and the new format), or its ``RAWLASER1`` records where it has neither (a new-format log writes a
``RAWLASER1`` and a ``ROBOTLASER1`` line for the same scan, so they are never mixed). A log without a front
laser gives its rear laser (``RLASER`` / ``ROBOTLASER2``, else ``RAWLASER2``), then ``RAWLASER3``, then
``RAWLASER4``. ``record="TYPE"`` takes exactly the records of that type.
"""

from __future__ import annotations

import gzip
import math
import zipfile
import zlib
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import NamedTuple

import numpy as np

from slamfd.core.bounds import MAX_COORDINATE, MAX_TIME
from slamfd.core.errors import DatasetError, InputError
from slamfd.core.poses import compose, inverse, relative, wrap

from .names import (
    ODOMETRY_MODES,
    ODOMETRY_READINGS,  # noqa: F401 (re-exported: realdata.carmen.ODOMETRY_READINGS)
    OLD_TYPES,
    RAW_TYPES,
    RECORD_TYPES,
    ROBOT_TYPES,
)

#: The laser each record type describes.
LASER_OF = {
    "FLASER": "front",
    "ROBOTLASER1": "front",
    "RAWLASER1": "front",
    "RLASER": "rear",
    "ROBOTLASER2": "rear",
    "RAWLASER2": "rear",
    "RAWLASER3": "laser3",
    "RAWLASER4": "laser4",
}
#: Lasers in the order ``record=None`` looks for them.
LASERS = ("front", "rear", "laser3", "laser4")
_MOUNT_PARAMS = {"front": "robot_frontlaser", "rear": "robot_rearlaser"}
_MOUNT_KEYS = ("offset", "side_offset", "angular_offset")
_BYTES_TYPES = {t.encode(): t for t in RECORD_TYPES}
#: An odometry reading agrees with the corrected poses when its median step (translation between two
#: consecutive scans) is within these factors of theirs.
STEP_AGREEMENT = (0.7, 1.4)
#: Metres: where the corrected poses' median step is below this (a robot that mostly stands), a reading
#: agrees when its own median step is below it too.
STILL_STEP = 0.01


def _zeros3() -> np.ndarray:
    return np.zeros(3)


@dataclass(frozen=True, eq=False)
class CarmenScan:
    """One laser record of a CARMEN log.

    Attributes
    ----------
    xy : ndarray of shape (N, 2), float64
        The returns in the robot frame (x forward, y left), metres: the sensor-frame points moved by
        ``mount``.
    range, angle : ndarray of shape (N,), float64
        Range (m) and bearing (rad, counter-clockwise from the sensor's x axis, in the sensor frame) of each
        return.
    pose : ndarray of shape (3,)
        The robot's logged (corrected) pose x, y, yaw in the world frame.
    odom : ndarray of shape (3,)
        The odometry pose the record gives (``odom_*`` of old records, ``robot_pose`` of ``ROBOTLASER``,
        the interpolated ``ODOM`` of ``RAWLASER``).
    t : float
        The record's timestamp, seconds (as logged: 0 where the log wrote 0, NaN where the field is absent).
    line : int
        Line number of the record in the log, 1-based.
    record : str
        Its record type (``FLASER``, ``ROBOTLASER1``, ...).
    laser_pose : ndarray of shape (3,)
        The laser's pose in the world frame (``pose`` composed with ``mount``).
    mount : ndarray of shape (3,)
        The laser's pose x, y, yaw in the robot frame.
    start_angle, resolution, fov : float
        Bearing of the first beam, angle between beams and field of view, radians.
    max_range : float
        Readings at or above it were dropped as "no return".
    readings : int
        Number of readings of the record (returns and dropped ones).
    """

    xy: np.ndarray
    range: np.ndarray
    angle: np.ndarray
    pose: np.ndarray
    odom: np.ndarray
    t: float
    line: int
    record: str = "FLASER"
    laser_pose: np.ndarray = field(default_factory=_zeros3)
    mount: np.ndarray = field(default_factory=_zeros3)
    start_angle: float = -math.pi / 2
    resolution: float = math.pi / 180
    fov: float = math.pi
    max_range: float = math.inf
    readings: int = 0


@dataclass(frozen=True, eq=False)
class CarmenLog:
    """A CARMEN log as read by :func:`read_log`.

    Attributes
    ----------
    path : the log file.
    scans : the scans of the laser taken, in log order.
    record : the record type(s) taken, ``"FLASER"`` or ``"FLASER+ROBOTLASER1"``.
    laser : ``front``, ``rear``, ``laser3`` or ``laser4``.
    counts : number of records of every laser record type in the log (taken or not).
    odom_t, odom_pose : (M,) and (M, 3): the ``ODOM`` records that have a timestamp (> 0), sorted by time
        (stable, so equal times keep log order).
    odom_records : number of ``ODOM`` lines (with or without a timestamp).
    params : the laser mount ``PARAM`` values found (name -> float).
    fov : the field of view of old records, radians.
    max_range : the ``max_range`` asked for, or None.
    old_max_range : the maximum range used for old records (``max_range``, else their largest reading), or
        None when no old record was taken.
    odom_restarts : True when the ``ODOM`` records restart from every scan's pose: the ``ODOM`` line right
        after at least 90 % of the scans holds that scan's pose, as in the corrected Radish logs (Intel,
        ACES), whose ``ODOM`` stream is the odometry since the previous corrected pose, not one trajectory.
    odom_preceding : the pose (3,) of the last ``ODOM`` line before each laser record taken, by the
        record's line number (absent where no ``ODOM`` line comes before it).
    skipped_lines : the line numbers of the malformed lines skipped (``read_log(skip_bad_lines=True)``).
    """

    path: Path
    scans: list[CarmenScan]
    record: str
    laser: str
    counts: dict
    odom_t: np.ndarray
    odom_pose: np.ndarray
    odom_records: int
    params: dict
    fov: float
    max_range: float | None
    old_max_range: float | None
    odom_restarts: bool = False
    odom_preceding: dict = field(default_factory=dict)
    skipped_lines: tuple = ()

    def __len__(self) -> int:
        return len(self.scans)

    def odom_at(self, t, clamp: bool = False) -> np.ndarray:
        """The ``ODOM`` pose at each time of ``t``, linearly interpolated (yaw along the shorter arc).

        A time equal to a record's gives that record exactly. Rows are NaN for a time that is not finite
        or not > 0, and, unless ``clamp``, for a time outside the span of the ``ODOM`` records (``clamp``
        gives the first or last record there). All NaN when the log has no timed ``ODOM`` record.
        """
        t = np.atleast_1d(np.asarray(t, dtype=np.float64))
        out = np.full((len(t), 3), np.nan)
        ts, P = self.odom_t, self.odom_pose
        if len(ts) == 0:
            return out
        ok = np.isfinite(t) & (t > 0)
        if not clamp:
            ok &= (t >= ts[0]) & (t <= ts[-1])
        tt = np.clip(t[ok], ts[0], ts[-1])
        a = np.clip(np.searchsorted(ts, tt, side="right") - 1, 0, len(ts) - 1)
        b = np.minimum(a + 1, len(ts) - 1)
        span = ts[b] - ts[a]
        w = np.zeros(len(tt))
        moving = (span > 0) & (tt > ts[a])
        w[moving] = (tt[moving] - ts[a][moving]) / span[moving]
        xy = P[a, :2] + w[:, None] * (P[b, :2] - P[a, :2])
        yaw = P[a, 2] + w * wrap(P[b, 2] - P[a, 2])
        out[ok] = np.column_stack([xy, yaw])
        return out

    def readings(self) -> dict[str, tuple[np.ndarray, str]]:
        """Every odometry reading this log has, in :data:`ODOMETRY_READINGS` order: name -> (odometry
        (F, 3), a sentence saying where it comes from).

        - ``chained`` (when the ``ODOM`` stream restarts at every scan's pose, :attr:`odom_restarts`): the
          interpolated motion since the previous scan, ``pose[k-1]^-1 * odom_at(t[k])``, chained from the
          odometry of the first scan into one odometry trajectory;
        - ``interpolate`` (when the log has timed ``ODOM`` records): the ``ODOM`` records interpolated at
          the scan times (:meth:`odom_at`), the record's odometry for a scan they do not cover;
        - ``preceding-chained`` and ``preceding`` (when ``ODOM`` lines come before the scans): the last
          ``ODOM`` line before each scan in log order, chained as ``chained`` (where the stream restarts)
          or as it is. It needs no timestamp, so it reads logs whose timestamps are too coarse to
          interpolate;
        - ``record``: the odometry each record gives (:attr:`CarmenScan.odom`).
        """
        rec = np.array([s.odom for s in self.scans], dtype=np.float64).reshape(-1, 3)
        out: dict[str, tuple[np.ndarray, str]] = {}
        if len(self.odom_t):
            interp = self.odom_at([s.t for s in self.scans])
            miss = np.isnan(interp[:, 0])
            interp[miss] = rec[miss]
            gaps = (
                f"; {int(miss.sum())} scans outside them take their record's odometry" if miss.any() else ""
            )
            if self.odom_restarts:
                out["chained"] = (
                    self._chained(interp),
                    f"the ODOM records restart at every scan's pose in this log: their motion since the "
                    f"previous scan, interpolated at the scan times, chained into one odometry "
                    f"trajectory{gaps}",
                )
            out["interpolate"] = (
                interp,
                f"the {len(self.odom_t)} timed ODOM records interpolated at the scan times{gaps}",
            )
        if self.odom_preceding:
            before = np.array(
                [self.odom_preceding.get(s.line, s.odom) for s in self.scans], dtype=np.float64
            ).reshape(-1, 3)
            none = sum(s.line not in self.odom_preceding for s in self.scans)
            gaps = f"; {none} scans before the first ODOM line take their record's odometry" if none else ""
            if self.odom_restarts:
                out["preceding-chained"] = (
                    self._chained(before),
                    f"the ODOM records restart at every scan's pose in this log: the last ODOM line "
                    f"before each scan, as motion since the previous scan, chained into one odometry "
                    f"trajectory{gaps}",
                )
            out["preceding"] = (before, f"the last ODOM line before each scan, in log order{gaps}")
        out["record"] = (rec, f"the odometry fields of the {self.record} records")
        return out

    def _chained(self, odom) -> np.ndarray:
        """``odom[k]`` taken as the motion since ``pose[k-1]``, chained from ``odom[0]``."""
        poses = np.array([s.pose for s in self.scans], dtype=np.float64).reshape(-1, 3)
        out = np.empty_like(odom)
        if len(out):
            out[0] = odom[0]
        for k in range(1, len(out)):
            out[k] = compose(out[k - 1], relative(poses[k - 1], odom[k]))
            out[k, 2] = float(wrap(out[k, 2]))
        return out

    def odometry(self, mode: str = "auto") -> tuple[np.ndarray, str]:
        """The odometry pose of every scan, (F, 3), and a sentence saying where it came from:
        :meth:`choose_odometry` (see there) as ``(odom, note)``."""
        choice = self.choose_odometry(mode)
        return choice.odom, choice.note

    def choose_odometry(self, mode: str = "auto") -> OdometryChoice:
        """The odometry reading ``mode`` asks for, checked against the corrected poses.

        Parameters
        ----------
        mode : ``auto`` or one of :data:`ODOMETRY_READINGS` (see :meth:`readings`)
            ``auto`` (default): the first reading, in :data:`ODOMETRY_READINGS` order, whose median step
            agrees with the corrected poses' (within :data:`STEP_AGREEMENT`, :func:`steps_agree`). A
            named reading is taken as it is (its note then says when its steps disagree).

        Returns
        -------
        :class:`OdometryChoice`

        Raises
        ------
        DatasetError
            ``auto`` on a log where no reading agrees: one line naming the corrected poses' median step
            and each reading's.
        InputError
            An unknown mode, or a reading the log does not have.
        """
        if mode not in ODOMETRY_MODES:
            raise InputError(f"odometry mode must be one of {', '.join(ODOMETRY_MODES)}, but was {mode!r}")
        readings = self.readings()
        poses = np.array([s.pose for s in self.scans], dtype=np.float64).reshape(-1, 3)
        pose_step = median_step(poses)
        if mode != "auto":
            if mode not in readings:
                raise InputError(
                    f"{self.path}: this log has no {mode!r} odometry reading (it has: {', '.join(readings)})"
                )
            names = [mode]
        else:
            names = list(readings)
        refused: dict[str, float] = {}
        for name in names:
            odom, why = readings[name]
            step = median_step(odom)
            agrees = steps_agree(step, pose_step)
            if agrees or mode != "auto":
                note = f"{why} (median step {_m(step)} against the corrected poses' {_m(pose_step)}"
                note += ")" if agrees else ", which disagrees)"
                if refused:
                    note += "; not " + ", ".join(f"{n} (median step {_m(v)})" for n, v in refused.items())
                same = _same_increments(odom, poses)
                if same:
                    note += "; it is the corrected pose itself: no odometry error of its own"
                return OdometryChoice(odom, note, name, step, pose_step, agrees, refused, same)
            refused[name] = step
        steps = ", ".join(f"{n} {_m(v)}" for n, v in refused.items())
        raise DatasetError(
            f"{self.path}: no odometry reading agrees with the corrected poses (median step "
            f"{_m(pose_step)}; the odometry's: {steps}); pass --odometry with one of them to take it anyway"
        )


class OdometryChoice(NamedTuple):
    """The odometry reading :meth:`CarmenLog.choose_odometry` took.

    Attributes
    ----------
    odom : (F, 3) the odometry pose of every scan (x, y m; yaw rad), odometry frame.
    note : a sentence saying where it came from and how its steps compare.
    reading : its name (one of :data:`ODOMETRY_READINGS`).
    step, pose_step : its median step and the corrected poses', metres (:func:`median_step`).
    agrees : whether they agree (:func:`steps_agree`).
    refused : the readings ``auto`` tried before it and refused, name -> median step (m).
    is_pose : whether its increments are the corrected poses' (an odometry without error of its own).
    """

    odom: np.ndarray
    note: str
    reading: str
    step: float
    pose_step: float
    agrees: bool
    refused: dict
    is_pose: bool


def median_step(poses) -> float:
    """The median translation (m) between consecutive poses of (F, 3) ``poses`` (NaN with fewer than 2)."""
    poses = np.asarray(poses, dtype=np.float64).reshape(-1, 3)
    if len(poses) < 2:
        return math.nan
    d = np.array([relative(poses[k - 1], poses[k])[:2] for k in range(1, len(poses))])
    return float(np.nanmedian(np.hypot(d[:, 0], d[:, 1])))


def steps_agree(step: float, pose_step: float) -> bool:
    """Whether an odometry's median ``step`` agrees with the corrected poses' ``pose_step`` (metres):
    within :data:`STEP_AGREEMENT` of it, or both below :data:`STILL_STEP`; True when either is NaN (a
    log of fewer than two scans has nothing to compare)."""
    if not (math.isfinite(step) and math.isfinite(pose_step)):
        return True
    if pose_step < STILL_STEP:
        return step < STILL_STEP
    low, high = STEP_AGREEMENT
    return low * pose_step <= step <= high * pose_step


def _m(x: float) -> str:
    return f"{x:.3g} m"


def _same_increments(odom, poses, tol: float = 1e-6) -> bool:
    """Whether every increment of ``odom`` equals the corrected poses' (to ``tol``)."""
    if len(poses) < 2:
        return False
    a = np.array([relative(odom[k - 1], odom[k]) for k in range(1, len(odom))])
    b = np.array([relative(poses[k - 1], poses[k]) for k in range(1, len(poses))])
    return bool(np.all(np.abs(a - b) <= tol))


# ------------------------------------------------------------------------------------------------ poses


# ------------------------------------------------------------------------------------------------ input


def _lines(path: Path) -> Iterator[tuple[int, bytes]]:
    """``(line number, line)`` of a plain, gzipped or one-file zipped log."""
    with open(path, "rb") as fh:
        magic = fh.read(4)
    if magic[:2] == b"\x1f\x8b":
        with gzip.open(path, "rb") as fh:
            yield from enumerate(fh, start=1)
    elif magic == b"PK\x03\x04":
        with zipfile.ZipFile(path) as zf:
            members = [i for i in zf.infolist() if not i.is_dir() and not i.filename.startswith("__MACOSX/")]
            if len(members) != 1:
                names = ", ".join(i.filename for i in members) or "nothing"
                raise DatasetError(f"{path}: a zip archive must hold one CARMEN log, but holds {names}")
            with zf.open(members[0]) as fh:
                yield from enumerate(fh, start=1)
    else:
        with open(path, "rb") as fh:
            yield from enumerate(fh, start=1)


def _count(token: bytes, what: str) -> int:
    n = int(token)
    if n < 0:
        raise ValueError(f"negative {what} {n}")
    return n


def _need(fields: list, need: int, what: str) -> None:
    if len(fields) < need:
        raise ValueError(f"{len(fields)} fields, {need} needed for {what}")


def _floats(fields: list) -> np.ndarray:
    values = np.array(fields, dtype=np.float64)
    if not np.all(np.isfinite(values)):
        raise ValueError("a number is not finite")
    return values


def _tail_time(fields: list, at: int) -> float:
    """The optional timestamp at field ``at`` (NaN when the line ends before it), within +-MAX_TIME."""
    if len(fields) <= at:
        return math.nan
    t = float(_floats(fields[at : at + 1])[0])
    if abs(t) > MAX_TIME:
        raise ValueError(f"the timestamp {t:g} s is beyond slamfd's bound of +-{MAX_TIME:g} s")
    return t


def _poses(values: np.ndarray) -> np.ndarray:
    """Poses ``(x, y, theta)`` (one or several in a row), their x and y within +-MAX_COORDINATE."""
    xy = values.reshape(-1, 3)[:, :2]
    if np.any(np.abs(xy) > MAX_COORDINATE):
        bad = float(xy.flat[np.argmax(np.abs(xy))])
        raise ValueError(f"the coordinate {bad:g} m is beyond slamfd's bound of +-{MAX_COORDINATE:g} m")
    return values


@dataclass(frozen=True)
class _Record:
    rtype: str
    line: int
    ranges: np.ndarray
    geom: tuple | None  # (start_angle, fov, resolution, maximum_range) of new records
    laser_pose: np.ndarray | None
    robot_pose: np.ndarray | None
    t: float


def _parse_old(rtype: str, fields: list, line: int) -> _Record:
    _need(fields, 2, "the reading count")
    n = _count(fields[1], "reading count")
    need = 2 + n + 6
    _need(fields, need, f"{n} readings")
    values = _floats(fields[2:need])
    ranges, tail = values[:n], values[n:]
    _poses(tail[0:6])
    return _Record(rtype, line, ranges, None, tail[0:3].copy(), tail[3:6].copy(), _tail_time(fields, need))


def _parse_new(rtype: str, fields: list, line: int) -> _Record:
    _need(fields, 9, "the laser configuration and the reading count")
    int(fields[1])  # laser_type
    geom = _floats(fields[2:7])  # start_angle field_of_view angular_resolution maximum_range accuracy
    int(fields[7])  # remission_mode
    n = _count(fields[8], "reading count")
    _need(fields, 9 + n + 1, f"{n} readings and the remission count")
    ranges = _floats(fields[9 : 9 + n])
    k = _count(fields[9 + n], "remission count")
    at = 10 + n + k
    _need(fields, at, f"{n} readings and {k} remissions")
    _floats(fields[10 + n : at])
    start, fov, res, max_range = (float(v) for v in geom[:4])
    if not max_range > 0:
        raise ValueError(f"maximum_range must be > 0, but was {max_range}")
    if n > 1 and res == 0:
        raise ValueError("angular_resolution is 0")
    laser = robot = None
    if rtype in ROBOT_TYPES:
        _need(
            fields,
            at + 11,
            f"{n} readings, {k} remissions, the laser and robot poses and the 5 motion fields",
        )
        poses = _floats(fields[at : at + 11])
        _poses(poses[0:6])
        laser, robot = poses[0:3].copy(), poses[3:6].copy()
        at += 11
    return _Record(rtype, line, ranges, (start, fov, res, max_range), laser, robot, _tail_time(fields, at))


def _parse_odom(fields: list) -> tuple[float, np.ndarray]:
    _need(fields, 4, "x y theta")
    pose = _poses(_floats(fields[1:4]))
    return _tail_time(fields, 7), pose


def _mount_of(laser: str, params: dict) -> np.ndarray:
    prefix = _MOUNT_PARAMS.get(laser)
    if prefix is None:
        return np.zeros(3)
    return np.array([params.get(f"{prefix}_{k}", 0.0) for k in _MOUNT_KEYS], dtype=np.float64)


def _present(counts: dict) -> str:
    found = [f"{c} {t}" for t, c in counts.items() if c]
    return "laser records in it: " + ", ".join(found) if found else "it has no laser record at all"


def _choose(counts: dict) -> tuple[str, ...]:
    for laser in LASERS:
        posed = tuple(t for t in OLD_TYPES + ROBOT_TYPES if LASER_OF[t] == laser and counts[t])
        if posed:
            return posed
        raw = tuple(t for t in RAW_TYPES if LASER_OF[t] == laser and counts[t])
        if raw:
            return raw
    return ()


def _check_arguments(path, record: str | None, fov: float, max_range: float | None) -> tuple[Path, float]:
    """The log's path and ``fov`` as a float, after refusing a bad ``record``, ``fov``, ``max_range`` or a
    missing file."""
    path = Path(path)
    if record is not None and record not in RECORD_TYPES:
        raise InputError(f"unknown CARMEN record type {record!r}; types: {', '.join(RECORD_TYPES)}")
    fov = float(fov)
    if not (math.isfinite(fov) and 0 < fov <= 2 * math.pi):
        raise InputError(f"fov must be in (0, 2 pi] radians, but was {fov}")
    if max_range is not None and not (math.isfinite(max_range) and max_range > 0):
        raise InputError(f"max_range must be a finite number > 0, but was {max_range}")
    if not path.is_file():
        raise DatasetError(f"{path}: no such CARMEN log")
    return path, fov


_MOUNT_NAMES = {f"{p}_{k}".encode() for p in _MOUNT_PARAMS.values() for k in _MOUNT_KEYS}


@dataclass
class _Lines:
    """What :func:`_read_lines` collects from a log's lines, in log order."""

    wanted: set
    counts: dict = field(default_factory=lambda: dict.fromkeys(RECORD_TYPES, 0))
    records: list = field(default_factory=list)  # _Record of the wanted types
    odom: list = field(default_factory=list)  # (t, pose (3,)) of every ODOM line
    params: dict = field(default_factory=dict)  # the laser mount PARAM values
    follow: dict = field(default_factory=dict)  # line of a laser record -> pose of the ODOM line after it
    preceding: dict = field(default_factory=dict)  # line of a laser record -> pose of the last ODOM before it
    skipped: list = field(default_factory=list)  # line numbers of the malformed lines skipped
    pending: int | None = None  # the last laser record not yet followed by an ODOM line

    def take(self, lineno: int, fields: list) -> None:
        """Read one non-empty line; IndexError or ValueError when it is malformed (nothing is kept)."""
        key = fields[0]
        rtype = _BYTES_TYPES.get(key)
        if rtype is not None:
            if rtype in self.wanted:
                parse = _parse_old if rtype in OLD_TYPES else _parse_new
                self.records.append(parse(rtype, fields, lineno))
                self.pending = lineno
                if self.odom:
                    self.preceding[lineno] = self.odom[-1][1]
            self.counts[rtype] += 1
        elif key == b"ODOM":
            self.odom.append(_parse_odom(fields))
            if self.pending is not None:
                self.follow[self.pending] = self.odom[-1][1]
                self.pending = None
        elif key == b"PARAM" and len(fields) > 2 and fields[1] in _MOUNT_NAMES:
            self.params[fields[1].decode()] = float(_floats(fields[2:3])[0])


def _read_lines(path: Path, wanted: set, skip_bad_lines: bool) -> _Lines:
    """Every line of the log at ``path`` read into a :class:`_Lines`: a malformed line is a DatasetError
    naming it, or, with ``skip_bad_lines``, skipped and counted; an unreadable file is a DatasetError."""
    lines = _Lines(wanted)
    try:
        for lineno, raw in _lines(path):
            fields = raw.split()
            if not fields:
                continue
            try:
                lines.take(lineno, fields)
            except (IndexError, ValueError) as err:
                if skip_bad_lines:
                    lines.skipped.append(lineno)
                    continue
                what = fields[0].decode("utf-8", "replace")[:20]
                raise DatasetError(
                    f"{path}:{lineno}: malformed {what} line ({err}); --skip-bad-lines skips such lines"
                ) from None
    except EOFError:
        raise DatasetError(f"{path}: truncated gzip file (it ends before its end-of-stream marker)") from None
    except (zlib.error, gzip.BadGzipFile) as err:
        raise DatasetError(f"{path}: corrupt gzip file ({err})") from None
    except zipfile.BadZipFile as err:
        raise DatasetError(f"{path}: not a readable zip archive ({err})") from None
    except OSError as err:
        raise DatasetError(f"{path}: not a readable CARMEN log ({err.strerror or err})") from None
    return lines


def _chosen_types(path: Path, record: str | None, counts: dict) -> tuple[str, ...]:
    """The record types taken: ``record``, or the front laser's (:func:`_choose`); an error for none."""
    if record:
        if not counts[record]:
            raise DatasetError(f"{path}: no {record} record in this CARMEN log ({_present(counts)})")
        return (record,)
    chosen = _choose(counts)
    if not chosen:
        raise DatasetError(
            f"{path}: no laser record in this CARMEN log (looked for {', '.join(RECORD_TYPES)})"
        )
    return chosen


def _timed_odometry(odom: list) -> tuple[np.ndarray, np.ndarray]:
    """The ``ODOM`` records with a timestamp (> 0), sorted by time (stable): times (M,), poses (M, 3)."""
    timed = [(t, p) for t, p in odom if math.isfinite(t) and t > 0]
    order = sorted(range(len(timed)), key=lambda i: timed[i][0])
    odom_t = np.array([timed[i][0] for i in order], dtype=np.float64)
    odom_pose = np.array([timed[i][1] for i in order], dtype=np.float64).reshape(-1, 3)
    return odom_t, odom_pose


class _Beams(NamedTuple):
    """A record's beam geometry: first bearing, field of view, resolution (rad), maximum range (m) and the
    bearing of every reading (N,)."""

    start: float
    span: float
    resolution: float
    max_range: float
    bearing: np.ndarray


def _beams(rec: _Record, fov: float, old_max: float, max_range: float | None) -> _Beams:
    """The beam geometry of ``rec``: an old record's from ``fov`` and ``old_max``, a new one's from its
    own fields (its maximum range replaced by ``max_range`` when given)."""
    n = rec.ranges.size
    if rec.geom is None:
        return _Beams(-fov / 2, fov, fov / max(n, 1), old_max, -fov / 2 + fov * np.arange(n) / max(n, 1))
    start, span, res, rmax = rec.geom
    rmax = max_range if max_range is not None else rmax
    return _Beams(start, span, res, rmax, start + res * np.arange(n))


class _Poses(NamedTuple):
    """A record's laser mount on the robot, robot pose, odometry and laser pose, each (3,)."""

    mount: np.ndarray
    pose: np.ndarray
    odom: np.ndarray
    laser_pose: np.ndarray


def _poses_of(path: Path, rec: _Record, clog: CarmenLog, param_mount: np.ndarray) -> _Poses:
    """The poses of ``rec`` (see the module docstring): a ``ROBOTLASER``'s own, an old record's from the
    laser pose and the ``PARAM`` mount, a ``RAWLASER``'s from the ``ODOM`` records at its time."""
    if rec.rtype in ROBOT_TYPES:
        mount = relative(rec.robot_pose, rec.laser_pose)
        return _Poses(mount, rec.robot_pose, rec.robot_pose.copy(), rec.laser_pose)
    if rec.rtype in OLD_TYPES:
        return _Poses(
            param_mount, compose(rec.laser_pose, inverse(param_mount)), rec.robot_pose, rec.laser_pose
        )
    if len(clog.odom_t) == 0:
        raise DatasetError(
            f"{path}:{rec.line}: {rec.rtype} records carry no pose and this log has "
            f"no timed ODOM record to take it from"
        )
    if not (math.isfinite(rec.t) and rec.t > 0):
        raise DatasetError(
            f"{path}:{rec.line}: this {rec.rtype} record has no timestamp, so no pose "
            f"can be interpolated from the ODOM records"
        )
    pose = clog.odom_at(rec.t, clamp=True)[0]
    return _Poses(param_mount, pose, pose.copy(), compose(pose, param_mount))


def _scan_of(rec: _Record, beams: _Beams, poses: _Poses) -> CarmenScan:
    """The :class:`CarmenScan` of ``rec``: its returns (readings in (0, max range)) in the robot frame."""
    keep = (rec.ranges > 0.0) & (rec.ranges < beams.max_range)
    r, a = rec.ranges[keep], beams.bearing[keep]
    mount = poses.mount
    px, py = r * np.cos(a), r * np.sin(a)
    c, s = math.cos(mount[2]), math.sin(mount[2])
    xy = np.column_stack([mount[0] + c * px - s * py, mount[1] + s * px + c * py])
    return CarmenScan(
        xy=xy,
        range=r,
        angle=a,
        pose=np.asarray(poses.pose, dtype=np.float64),
        odom=np.asarray(poses.odom, dtype=np.float64),
        t=float(rec.t),
        line=rec.line,
        record=rec.rtype,
        laser_pose=np.asarray(poses.laser_pose, dtype=np.float64),
        mount=np.asarray(mount, dtype=np.float64),
        start_angle=float(beams.start),
        resolution=float(beams.resolution),
        fov=float(beams.span),
        max_range=float(beams.max_range),
        readings=int(rec.ranges.size),
    )


def read_log(
    path,
    record: str | None = None,
    fov: float = np.pi,
    max_range: float | None = None,
    skip_bad_lines: bool = False,
) -> CarmenLog:
    """Read the scans of one laser of a CARMEN log (plain text, ``.gz`` or a one-file ``.zip``).

    Parameters
    ----------
    path : str or Path
        The log file.
    record : str, optional
        The record type to take (one of :data:`RECORD_TYPES`); default: the front laser (see the module
        docstring).
    fov : float, default pi
        Field of view of old records (``FLASER`` / ``RLASER``), radians; their first beam is at ``-fov / 2``.
    max_range : float, optional
        Readings at or above it are "no return". Default: the record's ``maximum_range`` for new records,
        the largest reading among the old records read for old ones.
    skip_bad_lines : bool, default False
        Skip a malformed line (a garbage line, a cut last line) instead of refusing the log; the skipped
        lines' numbers are :attr:`CarmenLog.skipped_lines`.

    Raises
    ------
    DatasetError
        One line: the file is missing or unreadable (a truncated or corrupt gzip, a zip of several files), a
        line is malformed (names the file and the line number; not with ``skip_bad_lines``), or the log has
        no record of the laser.
    InputError
        For a bad ``record``, ``fov`` or ``max_range``.
    """
    path, fov = _check_arguments(path, record, fov, max_range)
    lines = _read_lines(path, {record} if record else set(RECORD_TYPES), skip_bad_lines)
    chosen = _chosen_types(path, record, lines.counts)
    records = [r for r in lines.records if r.rtype in chosen]
    laser = LASER_OF[chosen[0]]
    odom_t, odom_pose = _timed_odometry(lines.odom)
    clog = CarmenLog(
        path=path,
        scans=[],
        record="+".join(chosen),
        laser=laser,
        counts=lines.counts,
        odom_t=odom_t,
        odom_pose=odom_pose,
        odom_records=len(lines.odom),
        params=lines.params,
        fov=fov,
        max_range=max_range,
        old_max_range=None,
        odom_preceding=lines.preceding,
        skipped_lines=tuple(lines.skipped),
    )
    old = [r.ranges.max() for r in records if r.geom is None and r.ranges.size]
    old_max = max_range if max_range is not None else (float(max(old)) if old else math.inf)
    param_mount = _mount_of(laser, lines.params)
    for rec in records:
        clog.scans.append(
            _scan_of(rec, _beams(rec, fov, old_max, max_range), _poses_of(path, rec, clog, param_mount))
        )
    if any(r.geom is None for r in records):
        object.__setattr__(clog, "old_max_range", float(old_max))
    follow = lines.follow
    same = sum(1 for sc in clog.scans if sc.line in follow and _same_pose(follow[sc.line], sc.pose))
    object.__setattr__(clog, "odom_restarts", len(clog.scans) >= 2 and same >= 0.9 * len(clog.scans))
    return clog


def _same_pose(a, b, tol: float = 1e-6) -> bool:
    return bool(
        np.all(np.abs(np.asarray(a)[:2] - np.asarray(b)[:2]) <= tol)
        and abs(float(wrap(float(a[2]) - float(b[2])))) <= tol
    )


def read_carmen(
    path, fov: float = np.pi, max_range: float | None = None, record: str | None = None
) -> list[CarmenScan]:
    """The scans of a CARMEN log: ``read_log(path, record, fov, max_range).scans`` (see :func:`read_log`).

    Parameters
    ----------
    path : str or Path
        The log file (plain text, ``.gz`` or a one-file ``.zip``).
    fov : float, default pi
        Angular span of the ``n`` beams of old records, radians; the first beam is at ``-fov / 2``.
    max_range : float, optional
        Readings at or above it are "no return" (default: see :func:`read_log`).
    record : str, optional
        The record type to take (default: the front laser's).

    Returns
    -------
    list of CarmenScan

    Raises
    ------
    DatasetError
        When the file is missing or unreadable or a line is malformed (names the file and the line).
    """
    return read_log(path, record=record, fov=fov, max_range=max_range).scans
