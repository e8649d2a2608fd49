"""ROS bags out and in: a dataset as a ROS 2 bag that plays into slam_toolbox or Cartographer, and a ROS 1
or ROS 2 bag's laser scans and odometry as a dataset, with the ``rosbags`` package (the ``ros`` extra).

Export (:func:`export_bag`, ``slamfd export-bag``), one ROS 2 bag (``mcap`` or ``sqlite3`` storage, CDR):

1. ``/tf_static`` (``tf2_msgs/msg/TFMessage``, transient local, once): ``base_link -> laser_<name>``, the
   mount pose of every sensor of the rig (``/sensors``).
2. For every frame, every sensor: ``/scan/<name>`` (``sensor_msgs/msg/LaserScan``) in the ROS order
   (angles increasing counter-clockwise, ``angle_min`` the sensor's rightmost beam). The nearest echo of a
   beam is its range; a beam without a return is ``+inf`` (REP 117). Timing: ``header.stamp`` is the time of
   the message's first beam, ``time_increment`` the time from one beam of the message to the next (negative
   for a sensor that sweeps clockwise, as the Lux does: its rightmost beam is its last), ``scan_time`` the
   period between scans. A dataset with multi-echo returns also gets ``/echoes/<name>``
   (``sensor_msgs/msg/MultiEchoLaserScan``, every echo of every beam, nearest first; Cartographer reads it).
   A rig of several sensors also gets ``/scan``: the nearest return of every bearing seen from
   ``base_link``, one 360-degree LaserScan at the finest beam step (:func:`merged_ranges`), for SLAM
   systems that take one scan (slam_toolbox).
3. ``/odom`` (``nav_msgs/msg/Odometry``, ``odom -> base_link``, the twist from consecutive odometry poses)
   and the same transform on ``/tf``; ``/ground_truth`` (``nav_msgs/msg/Odometry``, ``map -> base_link``,
   the true pose, never on ``/tf``, so that a SLAM system owns ``map -> odom``).
4. ``/slamfd/label`` (``std_msgs/msg/Float64MultiArray``): :data:`LABEL_FIELDS`, the label (+1 / -1) and
   its signals.
5. ``/slamfd/frame`` (``std_msgs/msg/String``, JSON) the frame's exact row (``t``, ``sequence``, ``index``,
   ``pose``, ``odom``, ``family``), and ``/slamfd/dataset`` (``std_msgs/msg/String``, JSON, once) the root
   attributes, the sequence table, the rig and every scan topic's beam table (the exact float32 angle and
   float64 time offset of every slot). These carry what ROS messages round (a yaw through a quaternion,
   float64 seconds through integer nanoseconds, a beam angle through ``angle_min + i * angle_increment``),
   so that a slamfd bag reads back exactly; ROS tools ignore them.

Every message of a frame is logged at the frame's bag time (:func:`bag_times`: its time, the sequences one
after the other on one clock; integer nanoseconds, :func:`to_ns`).

Import (:func:`import_bag`, ``slamfd import-bag``), any ROS 1 (``.bag``) or ROS 2 bag (directory):

1. The first ``--scan`` topic makes the frames, one per message; every other scan topic gives each frame
   its message nearest in time (header stamps, within half the first topic's median period), else nothing;
   in a slamfd bag, the message logged with the frame.
2. Each scan is placed in the robot frame with its mount from ``/tf_static`` (the chain from the base frame,
   ``base_link`` or the odometry's ``child_frame_id``, to the scan's ``header.frame_id``, in 3D, so an
   upside-down laser is mirrored correctly); a single scan topic without a mount is taken at the robot
   origin, with a note. A return is a finite range within ``[range_min, range_max]``; its angle is
   ``angle_min + i * angle_increment``, its stamp ``header.stamp + i * time_increment``; the returns of a
   frame are ordered by sensor (``--scan`` order), then acquisition time, then echo, as simulated ones.
3. ``odom`` from ``--odom`` (``nav_msgs/msg/Odometry``) and ``pose`` from ``--pose`` (``Odometry``,
   ``PoseStamped`` or ``PoseWithCovarianceStamped``), interpolated at the frame times (yaw unwrapped).
   Without ``--pose`` the pose is the odometry (with a note), without ``--odom`` the odometry is the pose.
4. A bag written by :func:`export_bag` is recognized by ``/slamfd/dataset``: its frame rows, labels, beam
   tables, sequences and rig come back exactly (``xy`` is recomputed from range, angle and mount, within
   float32 rounding; the ground-truth beam columns ``object``, ``kind``, ``normal``, ``incidence`` are not in
   a bag and come back as -1, 0, NaN, NaN).
"""

from __future__ import annotations

import json
import math
import re
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import NamedTuple

import numpy as np
import yaml

from slamfd.core import yamlload
from slamfd.core.dataset import DEFAULT_COMPRESSION, SIGNALS, DatasetWriter, dumps_yaml, open_dataset
from slamfd.core.errors import DatasetError, InputError, SlamfdError

from .importer import check_signals

# ------------------------------------------------------------------------------------------ names (one home)

#: Frame names.
BASE_FRAME = "base_link"
ODOM_FRAME = "odom"
MAP_FRAME = "map"
LASER_FRAME_PREFIX = "laser_"
#: Topic names.
TF_STATIC = "/tf_static"
TF = "/tf"
ODOM_TOPIC = "/odom"
GROUND_TRUTH_TOPIC = "/ground_truth"
SCAN_PREFIX = "/scan/"
ECHO_PREFIX = "/echoes/"
MERGED_TOPIC = "/scan"
LABEL_TOPIC = "/slamfd/label"
FRAME_TOPIC = "/slamfd/frame"
DATASET_TOPIC = "/slamfd/dataset"
#: Message types (ROS 2 names; a ROS 1 bag's types read under the same names).
LASER_SCAN = "sensor_msgs/msg/LaserScan"
MULTI_ECHO = "sensor_msgs/msg/MultiEchoLaserScan"
ODOMETRY = "nav_msgs/msg/Odometry"
POSE_STAMPED = "geometry_msgs/msg/PoseStamped"
POSE_COV_STAMPED = "geometry_msgs/msg/PoseWithCovarianceStamped"
TF_MESSAGE = "tf2_msgs/msg/TFMessage"
FLOAT64_ARRAY = "std_msgs/msg/Float64MultiArray"
STRING = "std_msgs/msg/String"
#: The fields of ``/slamfd/label``, in order.
LABEL_FIELDS = (
    "label",
    "semantic",
    "crb_sigma_xy",
    "crb_sigma_yaw",
    "ambiguity",
    "match_translation",
    "match_rotation",
)
#: ``schema`` of the ``/slamfd/dataset`` record.
BAG_SCHEMA = "slamfd-bag/1"
STORAGES = ("mcap", "sqlite3")
#: rosbag2 format version of exported bags: the oldest the rosbags writer makes (8 or 9), so that the most
#: ROS 2 releases read them.
BAG_VERSION = 8
SCAN_TYPES = (LASER_SCAN, MULTI_ECHO)
POSE_TYPES = (ODOMETRY, POSE_STAMPED, POSE_COV_STAMPED)
#: Seconds a frame's bag time is held after the previous frame's when its own time does not increase.
MIN_STEP = 1e-6
#: The sequence family of imported bags.
FAMILY = "real"


def _rosbags():
    try:
        import rosbags  # noqa: F401
    except ImportError:
        raise SlamfdError("ROS bags need the rosbags package: pip install 'slamfd[ros]'") from None
    from rosbags.typesys import Stores, get_typestore

    return get_typestore(Stores.ROS2_HUMBLE)


def ros_name(name: str) -> str:
    """A sensor name as a ROS name token: lower case, anything but ``[a-z0-9_]`` becomes ``_``."""
    token = re.sub(r"[^a-z0-9_]", "_", str(name).lower()).strip("_") or "laser"
    return token if not token[0].isdigit() else f"s{token}"


def to_ns(t) -> int:
    """Seconds (float) as integer nanoseconds, rounded to the nearest."""
    return int(round(float(t) * 1e9))


def _time(ts, ns: int):
    sec, nsec = divmod(int(ns), 1_000_000_000)
    return ts.types["builtin_interfaces/msg/Time"](sec=sec, nanosec=nsec)


def _seconds(stamp) -> float:
    return float(stamp.sec) + float(stamp.nanosec) * 1e-9


def _quat_yaw(yaw: float) -> tuple[float, float, float, float]:
    return 0.0, 0.0, math.sin(yaw / 2.0), math.cos(yaw / 2.0)


def _rotation(q) -> np.ndarray:
    """3x3 rotation matrix of a quaternion (x, y, z, w), normalized."""
    x, y, z, w = (float(v) for v in q)
    n = math.sqrt(x * x + y * y + z * z + w * w) or 1.0
    x, y, z, w = x / n, y / n, z / n, w / n
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def _yaw_of(q) -> float:
    x, y, z, w = (float(v) for v in q)
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


# ------------------------------------------------------------------------------------------ beam tables


@dataclass(frozen=True)
class BeamTable:
    """The beam grid of one sensor as a LaserScan carries it.

    Attributes
    ----------
    angle_min, angle_increment : float, radians; slot ``i`` of a message is at ``angle_min + i * inc``.
    slot_angle : (n,) float32, the exact angle (sensor frame, rad) of each slot, NaN for a slot no beam has.
    slot_offset : (n,) float64, seconds from the frame time to the beam's time, NaN for an empty slot.
    """

    angle_min: float
    angle_increment: float
    slot_angle: np.ndarray
    slot_offset: np.ndarray

    @property
    def n(self) -> int:
        """Number of beam slots of the table."""
        return len(self.slot_angle)

    def to_dict(self) -> dict:
        """The table as a plain dict for JSON (NaN as None)."""

        def floats(a):
            return [None if not np.isfinite(v) else float(v) for v in a]

        return {
            "angle_min": float(self.angle_min),
            "angle_increment": float(self.angle_increment),
            "slot_angle": floats(self.slot_angle),
            "slot_offset": floats(self.slot_offset),
        }

    @classmethod
    def from_dict(cls, d: Mapping) -> BeamTable:
        """The table stored by :meth:`to_dict` (None as NaN)."""

        def arr(v, dtype):
            return np.array([np.nan if x is None else x for x in v], dtype=dtype)

        return cls(
            float(d["angle_min"]),
            float(d["angle_increment"]),
            arr(d["slot_angle"], np.float32),
            arr(d["slot_offset"], np.float64),
        )


def _grid(angles: np.ndarray, offsets: np.ndarray) -> BeamTable:
    """A regular slot grid through the distinct beam ``angles`` (float32), at the finest step between them."""
    order = np.argsort(angles, kind="stable")
    a = angles[order].astype(np.float32)
    off = np.asarray(offsets, dtype=np.float64)[order]
    if len(a) == 1:
        return BeamTable(float(a[0]), 0.0, a, off)
    steps = np.diff(a.astype(np.float64))
    inc = float(np.min(steps[steps > 0]))
    slots = np.rint((a.astype(np.float64) - float(a[0])) / inc).astype(np.int64)
    if len(np.unique(slots)) != len(slots):  # pragma: no cover - steps below the finest cannot collide
        raise DatasetError("beam angles do not fit a regular grid")
    n = int(slots[-1]) + 1
    inc = (float(a[-1]) - float(a[0])) / (n - 1)  # the span over the slots: no rounding piles up
    sa, so = np.full(n, np.nan, np.float32), np.full(n, np.nan)
    sa[slots], so[slots] = a, off
    return BeamTable(float(a[0]), inc, sa, so)


def _lux_tables(settings: str, n_sensors: int) -> list[BeamTable] | None:
    """The beam tables of a simulated rig (its ``/sensors`` settings), or None when they are not a
    simulated sensor's settings."""
    from scenes.sensor import LuxConfig

    try:
        d = yamlload.load(settings or "") or {}
        cfg = LuxConfig.from_dict({k: v for k, v in d.items() if k != "mounts"}).effective
    except (SlamfdError, TypeError, ValueError, AttributeError, yaml.YAMLError):
        return None
    sweep = float(cfg.sweep_duration)
    times = cfg.beam_times()
    frac = times / sweep if sweep > 0 else np.zeros_like(times)
    # the simulator stamps a beam t0 + frac * sweep: the same product here, so t + offset is its stamp
    table = _grid(cfg.beam_angles().astype(np.float32), frac * sweep)
    return [table] * n_sensors


def _fits(ds, tables: list[BeamTable], frames: int = 16) -> bool:
    """Whether the returns of the first ``frames`` frames all lie on beams of their sensor's table."""
    for _, batch in ds.iter_scans(frames, "angle"):
        _, sensors = next(ds.iter_scans(frames, "sensor"))
        for a, s in zip(batch, sensors, strict=True):
            if len(s) and (s.min() < 0 or s.max() >= len(tables)):
                return False
            if any(_slots_of(tab, a[s == i]) is None for i, tab in enumerate(tables)):
                return False
        return True
    return True


def _observed_tables(ds, n_sensors: int) -> list[BeamTable]:
    """Beam tables from the returns themselves: every distinct angle of a sensor is a beam."""
    t = ds.frames["t"]
    seen: list[dict] = [{} for _ in range(n_sensors)]
    iters = zip(
        ds.iter_scans(1024, "angle"), ds.iter_scans(1024, "sensor"), ds.iter_scans(1024, "stamp"), strict=True
    )
    for (start, angles), (_, sensors), (_, stamps) in iters:
        for j, (a, s, st) in enumerate(zip(angles, sensors, stamps, strict=True)):
            for si in range(n_sensors):
                m = s == si
                if not m.any():
                    continue
                u, first = np.unique(a[m], return_index=True)
                d = seen[si]
                for ang, off in zip(u.tolist(), (st[m][first] - t[start + j]).tolist(), strict=True):
                    d.setdefault(ang, off)
    tables = []
    for d in seen:
        if not d:
            tables.append(BeamTable(0.0, 0.0, np.zeros(0, np.float32), np.zeros(0)))
            continue
        ang = np.array(list(d), dtype=np.float32)
        tables.append(_grid(ang, np.array(list(d.values()))))
    return tables


# ------------------------------------------------------------------------------------------ export


def _qos(transient: bool):
    from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime

    zero = QosTime(0, 0)
    return [
        Qos(
            QosHistory.KEEP_LAST,
            1 if transient else 10,
            QosReliability.RELIABLE,
            QosDurability.TRANSIENT_LOCAL if transient else QosDurability.VOLATILE,
            zero,
            zero,
            QosLiveliness.AUTOMATIC,
            zero,
            False,
        )
    ]


def _header(ts, ns: int, frame_id: str):
    return ts.types["std_msgs/msg/Header"](stamp=_time(ts, ns), frame_id=frame_id)


def _transform(ts, ns: int, parent: str, child: str, x: float, y: float, yaw: float):
    T = ts.types
    qx, qy, qz, qw = _quat_yaw(yaw)
    tf = T["geometry_msgs/msg/Transform"](
        translation=T["geometry_msgs/msg/Vector3"](x=x, y=y, z=0.0),
        rotation=T["geometry_msgs/msg/Quaternion"](x=qx, y=qy, z=qz, w=qw),
    )
    return T["geometry_msgs/msg/TransformStamped"](
        header=_header(ts, ns, parent), child_frame_id=child, transform=tf
    )


def _odometry(ts, ns: int, parent: str, child: str, pose, twist=(0.0, 0.0, 0.0)):
    T = ts.types
    qx, qy, qz, qw = _quat_yaw(float(pose[2]))
    p = T["geometry_msgs/msg/Pose"](
        position=T["geometry_msgs/msg/Point"](x=float(pose[0]), y=float(pose[1]), z=0.0),
        orientation=T["geometry_msgs/msg/Quaternion"](x=qx, y=qy, z=qz, w=qw),
    )
    v3 = T["geometry_msgs/msg/Vector3"]
    tw = T["geometry_msgs/msg/Twist"](
        linear=v3(x=float(twist[0]), y=float(twist[1]), z=0.0), angular=v3(x=0.0, y=0.0, z=float(twist[2]))
    )
    return T["nav_msgs/msg/Odometry"](
        header=_header(ts, ns, parent),
        child_frame_id=child,
        pose=T["geometry_msgs/msg/PoseWithCovariance"](pose=p, covariance=np.zeros(36)),
        twist=T["geometry_msgs/msg/TwistWithCovariance"](twist=tw, covariance=np.zeros(36)),
    )


def _body_twist(odom: np.ndarray, t: np.ndarray) -> np.ndarray:
    """(F, 3) body-frame velocity (vx, vy, wz) from each odometry pose to the next (the last repeats)."""
    F = len(odom)
    out = np.zeros((F, 3))
    if F < 2:
        return out
    d = np.diff(odom, axis=0)
    dt = np.diff(t)
    dt[dt <= 0] = np.nan
    c, s = np.cos(odom[:-1, 2]), np.sin(odom[:-1, 2])
    dyaw = np.angle(np.exp(1j * d[:, 2]))
    v = np.c_[c * d[:, 0] + s * d[:, 1], -s * d[:, 0] + c * d[:, 1], dyaw] / dt[:, None]
    out[:-1] = np.nan_to_num(v)
    out[-1] = out[-2]
    return out


def bag_times(t: np.ndarray, sequence: np.ndarray) -> np.ndarray:
    """Bag times (s) of frames: each sequence's own times, shifted so that the sequences follow each other
    one frame period apart (every sequence of a dataset starts at t = 0; a bag's clock runs once), and
    held :data:`MIN_STEP` after the previous frame where a log's times do not increase (a bag plays in time
    order; the frame records keep the true times); all shifted to start at 0 when the first is negative."""
    t = np.asarray(t, dtype=np.float64)
    out = t.copy()
    if len(t) < 2:
        return out - min(float(out[0]), 0.0) if len(out) else out
    steps = np.diff(t)[np.diff(sequence) == 0]
    period = float(np.median(steps)) if len(steps) else 1.0
    starts = np.flatnonzero(np.r_[True, np.diff(sequence) != 0])
    ends = np.r_[starts[1:], len(t)]
    shift = 0.0
    for i, (a, b) in enumerate(zip(starts, ends, strict=True)):
        if i:
            shift = out[a - 1] + period - t[a]
        out[a:b] = t[a:b] + shift
    ramp = MIN_STEP * np.arange(len(out))
    out = np.maximum.accumulate(out - ramp) + ramp
    return out - min(float(out[0]), 0.0)  # a bag's clock starts at 0 at the earliest


def export_bag(
    dataset,
    out,
    *,
    storage: str = "mcap",
    sequence: int | None = None,
    merged: bool = True,
    say: Callable[[str], None] | None = None,
) -> dict:
    """Write dataset ``dataset`` as a ROS 2 bag directory ``out`` (see the module docstring).

    Parameters
    ----------
    dataset : str or Path, a dataset file or shard directory.
    out : str or Path, the bag directory to create (it must not exist).
    storage : ``"mcap"`` (default) or ``"sqlite3"``.
    sequence : int, optional, write only this sequence (index into the sequence table); by default every
        sequence, one after the other on the bag's clock (:func:`bag_times`).
    merged : bool, also write ``/scan``, every sensor's nearest echoes as one 360-degree LaserScan in
        ``base_link`` (:func:`merged_ranges`), for SLAM systems that take one scan (slam_toolbox); only for a
        rig of several sensors.
    say : optional callable told a sentence about choices made (frames whose stamps are carried one by one).

    Returns
    -------
    dict with ``path``, ``frames``, ``messages``, ``bytes`` (size on disk), ``seconds`` (writing) and
    ``topics`` (the scan topics).

    Raises
    ------
    InputError for a bad storage; DatasetError for an unreadable dataset or an ``out`` that exists.
    """
    ts = _rosbags()
    from rosbags.rosbag2 import StoragePlugin, Writer

    out = _check_export_target(storage, out)
    say = say or (lambda _msg: None)
    t0 = time.perf_counter()
    with open_dataset(dataset) as ds:
        plan = _plan_export(ds, dataset, sequence, merged)
        if plan.held:
            say(
                f"{plan.held} frames have a time not after the previous frame's: their bag time is held "
                f"{MIN_STEP:g} s after it (their frame records keep the dataset's times)"
            )
        writer = Writer(
            out,
            version=BAG_VERSION,
            storage_plugin=StoragePlugin.MCAP if storage == "mcap" else StoragePlugin.SQLITE3,
        )
        try:
            writer.open()
            bag = _BagWriter(writer, ts, plan, str(dataset))
            bag.write_header(_dataset_record(ds, plan))
            cols = ("xy", "range", "angle", "sensor", "echo", "stamp")
            for k, returns in _frame_returns(ds, plan.keep, cols):
                bag.write_frame(k, *returns)
            writer.close()
        except BaseException:
            writer.close() if writer.storage is not None else None
            import shutil

            shutil.rmtree(out, ignore_errors=True)
            raise
    if bag.carried:
        say(
            f"{bag.carried} of {len(plan.keep)} frames have beam stamps their sensor's beam table does not "
            f"give: the frame records carry them one by one"
        )
    seconds = time.perf_counter() - t0
    size = sum(p.stat().st_size for p in out.rglob("*") if p.is_file())
    return {
        "path": out,
        "frames": int(plan.keep.sum()),
        "messages": bag.messages,
        "bytes": size,
        "seconds": seconds,
        "topics": [SCAN_PREFIX + tok for tok in plan.rig.tokens],
        "storage": storage,
        "merged": plan.merged,
    }


def _check_export_target(storage: str, out) -> Path:
    """The bag directory to create; raises InputError for a bad storage, DatasetError for a bad ``out``."""
    if storage not in STORAGES:
        raise InputError(f"storage must be one of {', '.join(STORAGES)}, but was {storage!r}")
    out = Path(out)
    if out.exists():
        raise DatasetError(f"{out}: exists; a bag is written into a new directory")
    if not out.parent.is_dir():
        raise DatasetError(f"{out}: no such directory {out.parent}")
    return out


@dataclass(frozen=True)
class _Rig:
    """The dataset's sensors as the bag names them."""

    names: list[str]  # the dataset's sensor names
    tokens: list[str]  # their ROS names, unique: topic and frame suffixes
    mounts: np.ndarray  # (S, 3) mount poses (x, y in m, yaw in rad) in base_link
    tables: list[BeamTable]  # every sensor's beam table
    min_range: float  # m, from the sensor settings (0 when unknown)
    max_range: float

    @classmethod
    def of(cls, ds) -> _Rig:
        sensors = ds.sensors
        names = [str(n) for n in sensors.get("names", [])] or ["laser"]
        mounts = np.asarray(sensors.get("mount_poses", np.zeros((len(names), 3))), dtype=np.float64)
        S = len(names)
        tokens = [ros_name(n) for n in names]
        if len(set(tokens)) != S:
            tokens = [f"{tok}_{i}" for i, tok in enumerate(tokens)]
        tables = _lux_tables(sensors.get("settings", ""), S)
        if tables is None or not _fits(ds, tables):
            tables = _observed_tables(ds, S)
        settings = yamlload.load(sensors.get("settings", "") or "") or {}
        min_range = float(settings.get("min_range", 0.0)) if isinstance(settings, dict) else 0.0
        max_range = float(settings.get("max_range", 0.0)) if isinstance(settings, dict) else 0.0
        return cls(names, tokens, mounts, tables, min_range, max_range)


@dataclass(frozen=True)
class _ExportPlan:
    """What :func:`export_bag` writes, decided before the first message."""

    rig: _Rig
    frames: dict[str, np.ndarray]  # the frame columns the bag carries, every frame of the dataset
    bag_t: np.ndarray  # (F,) s, every frame's bag time (:func:`bag_times`)
    period: float  # s, the median step of the bag times (0 for one frame): ``scan_time``
    keep: np.ndarray  # (F,) bool, the frames written
    multi: bool  # whether a kept frame has a second echo: write ``/echoes/<name>``
    merged: bool  # whether to write ``/scan``
    merged_inc: float  # rad, its beam step: the finest of the sensors'
    twist: np.ndarray  # (F, 3) body-frame odometry velocity
    held: int  # kept frames whose time does not increase (their bag time is held MIN_STEP after)


def _plan_export(ds, dataset, sequence: int | None, merged: bool) -> _ExportPlan:
    """The plan of a dataset's bag: its rig, frames, clock and optional topics; raises InputError for a
    ``sequence`` the dataset does not have."""
    rig = _Rig.of(ds)
    fr = {
        k: ds.frames[k]
        for k in ("t", "sequence", "index", "pose", "odom", "label", "semantic", "family", *SIGNALS)
    }
    F = len(ds)
    bag_t = bag_times(fr["t"], fr["sequence"])
    keep = np.ones(F, bool) if sequence is None else fr["sequence"] == sequence
    if sequence is not None and not keep.any():
        raise InputError(
            f"{dataset}: no sequence {sequence} (the dataset has {len(ds.sequences)}: "
            f"0 to {len(ds.sequences) - 1})"
        )
    multi = any(int(e.max(initial=0)) > 0 for _, (e,) in _frame_returns(ds, keep, ("echo",)))
    merged_inc = min((tab.angle_increment for tab in rig.tables if tab.angle_increment > 0), default=0.0)
    steps_back = np.r_[False, (np.diff(fr["t"]) <= 0) & (np.diff(fr["sequence"]) == 0)]
    return _ExportPlan(
        rig=rig,
        frames=fr,
        bag_t=bag_t,
        period=float(np.median(np.diff(bag_t))) if F > 1 else 0.0,
        keep=keep,
        multi=multi,
        merged=merged and len(rig.names) > 1 and merged_inc > 0,
        merged_inc=merged_inc,
        twist=_body_twist(fr["odom"], fr["t"]),
        held=int(np.sum(steps_back & keep)),
    )


def _dataset_record(ds, plan: _ExportPlan) -> dict:
    """The ``/slamfd/dataset`` record: root attributes, sequences, rig and every scan topic's beam table."""
    rig = plan.rig
    return {
        "schema": BAG_SCHEMA,
        "frames": int(plan.keep.sum()),
        "attrs": {k: (v.item() if isinstance(v, np.generic) else v) for k, v in ds.attrs.items()},
        "sequences": ds.sequences,
        "sensors": {
            "names": rig.names,
            "mount_poses": rig.mounts.tolist(),
            "settings": ds.sensors.get("settings", ""),
        },
        "scans": [
            {
                "topic": SCAN_PREFIX + tok,
                "echo_topic": ECHO_PREFIX + tok if plan.multi else "",
                "frame_id": LASER_FRAME_PREFIX + tok,
                "sensor": i,
                "name": rig.names[i],
                "table": rig.tables[i].to_dict(),
            }
            for i, tok in enumerate(rig.tokens)
        ],
    }


class _BagWriter:
    """Writes an :class:`_ExportPlan`'s messages into an open rosbags ``writer``, counting them."""

    def __init__(self, writer, ts, plan: _ExportPlan, dataset: str):
        self.writer, self.ts, self.plan, self.dataset = writer, ts, plan, dataset
        self.messages = 0  # written so far
        self.carried = 0  # frames whose beam stamps their frame record carries one by one
        tokens = plan.rig.tokens

        def conn(topic, msgtype, transient=False):
            return writer.add_connection(topic, msgtype, typestore=ts, offered_qos_profiles=_qos(transient))

        # in this order, which the bag's connection ids follow
        self.c_static = conn(TF_STATIC, TF_MESSAGE, True)
        self.c_dataset = conn(DATASET_TOPIC, STRING, True)
        self.c_scan = [conn(SCAN_PREFIX + tok, LASER_SCAN) for tok in tokens]
        self.c_echo = [conn(ECHO_PREFIX + tok, MULTI_ECHO) for tok in tokens] if plan.multi else []
        self.c_merged = conn(MERGED_TOPIC, LASER_SCAN) if plan.merged else None
        self.c_odom, self.c_tf = conn(ODOM_TOPIC, ODOMETRY), conn(TF, TF_MESSAGE)
        self.c_gt = conn(GROUND_TRUTH_TOPIC, ODOMETRY)
        self.c_label, self.c_frame = conn(LABEL_TOPIC, FLOAT64_ARRAY), conn(FRAME_TOPIC, STRING)
        T = ts.types
        self.layout = T["std_msgs/msg/MultiArrayLayout"](
            dim=[
                T["std_msgs/msg/MultiArrayDimension"](
                    label=",".join(LABEL_FIELDS), size=len(LABEL_FIELDS), stride=len(LABEL_FIELDS)
                )
            ],
            data_offset=0,
        )

    def _write(self, connection, ns: int, msg, msgtype: str) -> None:
        self.writer.write(connection, ns, self.ts.serialize_cdr(msg, msgtype))
        self.messages += 1

    def write_header(self, record: dict) -> None:
        """``/tf_static`` (every sensor's mount) and ``/slamfd/dataset``, at the first kept frame's time."""
        plan, ts, T = self.plan, self.ts, self.ts.types
        ns0 = to_ns(plan.bag_t[plan.keep][0]) if plan.keep.any() else 0
        statics = [
            _transform(ts, ns0, BASE_FRAME, LASER_FRAME_PREFIX + tok, *plan.rig.mounts[i])
            for i, tok in enumerate(plan.rig.tokens)
        ]
        self._write(self.c_static, ns0, T[TF_MESSAGE](transforms=statics), TF_MESSAGE)
        self._write(self.c_dataset, ns0, T[STRING](data=json.dumps(record)), STRING)

    def write_frame(self, k: int, xy, r, a, s, e, st) -> None:
        """Every message of frame ``k``, from its returns (``xy`` (N, 2), m, vehicle frame; ``r`` range, m;
        ``a`` angle, rad; ``s`` sensor; ``e`` echo; ``st`` stamp, s; all (N,))."""
        fr = self.plan.frames
        ns = to_ns(self.plan.bag_t[k])
        exact = self._write_scans(k, ns, r, a, s, e, st)
        if self.plan.merged:
            p = self.plan
            msg = _merged_scan(self.ts, ns, xy, e, p.merged_inc, p.period, p.rig.max_range)
            self._write(self.c_merged, ns, msg, LASER_SCAN)
        self._write_poses(k, ns)
        self._write_label(k, ns)
        row = {
            "frame": k,
            "t": float(fr["t"][k]),
            "sequence": int(fr["sequence"][k]),
            "index": int(fr["index"][k]),
            "pose": [float(v) for v in fr["pose"][k]],
            "odom": [float(v) for v in fr["odom"][k]],
            "family": _text(fr["family"][k]),
        }
        if not exact:  # stamps the beam table does not give: carried one by one
            row["stamps"] = st.tolist()
            self.carried += 1
        self._write(self.c_frame, ns, self.ts.types[STRING](data=json.dumps(row)), STRING)

    def _write_scans(self, k: int, ns: int, r, a, s, e, st) -> bool:
        """Every sensor's ``/scan/<name>`` (and ``/echoes/<name>``); whether the beam tables give every
        return's stamp exactly."""
        plan, rig = self.plan, self.plan.rig
        # t: the frame's own time (beam stamps); shift: where its sequence lies in the bag
        t = float(plan.frames["t"][k])
        shift = float(plan.bag_t[k] - plan.frames["t"][k])
        exact = True
        for i, tab in enumerate(rig.tables):
            m = s == i
            slot = _slots_of(tab, a[m])
            if slot is None:
                raise DatasetError(
                    f"{self.dataset}: frame {k}: a return of sensor {rig.names[i]} has an angle off its "
                    f"beam table"
                )
            exact &= bool(np.array_equal(t + tab.slot_offset[slot], st[m]))
            frame_id = LASER_FRAME_PREFIX + rig.tokens[i]
            laser = _Laser(tab, slot, r[m], e[m], frame_id, plan.period, rig.min_range, rig.max_range)
            msg = laser.scan(self.ts, to_ns(shift + (t + laser.first_offset)))
            self._write(self.c_scan[i], ns, msg, LASER_SCAN)
            if plan.multi:
                self._write(self.c_echo[i], ns, laser.echoes(self.ts, msg), MULTI_ECHO)
        return exact

    def _write_poses(self, k: int, ns: int) -> None:
        """``/odom`` with its twist, the same transform on ``/tf``, and ``/ground_truth``."""
        ts, fr = self.ts, self.plan.frames
        odom, pose = fr["odom"][k], fr["pose"][k]
        self._write(
            self.c_odom, ns, _odometry(ts, ns, ODOM_FRAME, BASE_FRAME, odom, self.plan.twist[k]), ODOMETRY
        )
        tfm = ts.types[TF_MESSAGE](transforms=[_transform(ts, ns, ODOM_FRAME, BASE_FRAME, *odom)])
        self._write(self.c_tf, ns, tfm, TF_MESSAGE)
        self._write(self.c_gt, ns, _odometry(ts, ns, MAP_FRAME, BASE_FRAME, pose), ODOMETRY)

    def _write_label(self, k: int, ns: int) -> None:
        """``/slamfd/label``: :data:`LABEL_FIELDS` of frame ``k``."""
        fr = self.plan.frames
        me = fr["match_error"][k]
        values = [
            fr["label"][k],
            fr["semantic"][k],
            fr["crb_sigma_xy"][k],
            fr["crb_sigma_yaw"][k],
            fr["ambiguity"][k],
            me[0],
            me[1],
        ]
        msg = self.ts.types[FLOAT64_ARRAY](layout=self.layout, data=np.array(values, np.float64))
        self._write(self.c_label, ns, msg, FLOAT64_ARRAY)


def _text(v) -> str:
    return v.decode() if isinstance(v, bytes) else str(v)


@dataclass(frozen=True)
class _Laser:
    """One sensor's returns of one frame, on its beam table, as ROS messages."""

    table: BeamTable
    slot: np.ndarray
    range: np.ndarray
    echo: np.ndarray
    frame_id: str
    period: float
    min_range: float
    max_range: float

    @property
    def first_offset(self) -> float:
        """Seconds from the frame time to the time of slot 0 (0 when slot 0 is no beam)."""
        off = self.table.slot_offset
        return float(off[0]) if self.table.n and np.isfinite(off[0]) else 0.0

    def _fields(self, ts, ns: int) -> dict:
        tab = self.table
        # the limits hold every stored range, so that a reader's range test keeps them all
        return {
            "header": _header(ts, ns, self.frame_id),
            "angle_min": tab.angle_min,
            "angle_max": tab.angle_min + (tab.n - 1) * tab.angle_increment,
            "angle_increment": tab.angle_increment,
            "time_increment": _time_increment(tab),
            "scan_time": self.period,
            "range_min": float(min(self.min_range, self.range.min(initial=np.inf))),
            "range_max": float(max(self.max_range, self.range.max(initial=0.0))),
        }

    def scan(self, ts, ns: int):
        """The LaserScan: each beam's nearest echo, +inf for no return; header stamp ``ns``."""
        ranges = np.full(self.table.n, np.inf, np.float32)
        first = self.echo == 0
        ranges[self.slot[first]] = self.range[first]
        return ts.types[LASER_SCAN](
            **self._fields(ts, ns), ranges=ranges, intensities=np.zeros(0, np.float32)
        )

    def echoes(self, ts, scan):
        """The MultiEchoLaserScan with the header and grid of ``scan``: every echo of every beam."""
        order = np.argsort(self.slot, kind="stable")  # a beam's echoes stay nearest first
        counts = np.bincount(self.slot, minlength=self.table.n)
        per_slot = np.split(self.range[order].astype(np.float32), np.cumsum(counts)[:-1])
        le = ts.types["sensor_msgs/msg/LaserEcho"]
        fields = {
            f: getattr(scan, f)
            for f in (
                "header",
                "angle_min",
                "angle_max",
                "angle_increment",
                "time_increment",
                "scan_time",
                "range_min",
                "range_max",
            )
        }
        return ts.types[MULTI_ECHO](**fields, ranges=[le(echoes=x) for x in per_slot], intensities=[])


def merged_ranges(xy: np.ndarray, echo: np.ndarray, increment: float) -> tuple[np.ndarray, float, float]:
    """A 360-degree scan of the nearest echoes of a frame, seen from the vehicle origin.

    Parameters
    ----------
    xy : (N, 2) returns, vehicle frame, metres; echo : (N,) their echo index (only echo 0 is taken).
    increment : radians, the wanted bin width; rounded so that a whole number of bins covers 360 degrees.

    Returns
    -------
    ranges (n,) float32 (+inf for an empty bin; the nearest return of a bin otherwise), angle_min (-pi)
    and the increment used: bin i is centred on ``angle_min + i * increment``.
    """
    n = max(1, int(round(2 * math.pi / increment)))
    inc = 2 * math.pi / n
    p = np.asarray(xy, dtype=np.float64)[np.asarray(echo) == 0]
    r = np.hypot(p[:, 0], p[:, 1]).astype(np.float32)
    idx = np.floor((np.arctan2(p[:, 1], p[:, 0]) + math.pi) / inc + 0.5).astype(np.int64) % n
    ranges = np.full(n, np.inf, np.float32)
    np.minimum.at(ranges, idx, r)
    return ranges, -math.pi, inc


def _merged_scan(ts, ns: int, xy, echo, increment: float, period: float, max_range: float):
    ranges, amin, inc = merged_ranges(xy, echo, increment)
    finite = ranges[np.isfinite(ranges)]
    # time_increment 0: a bin holds returns of several sensors (their own topics give the beam times)
    return ts.types[LASER_SCAN](
        header=_header(ts, ns, BASE_FRAME),
        angle_min=amin,
        angle_max=amin + (len(ranges) - 1) * inc,
        angle_increment=inc,
        time_increment=0.0,
        scan_time=period,
        range_min=0.0,
        range_max=float(max(max_range, finite.max(initial=0.0))),
        ranges=ranges,
        intensities=np.zeros(0, np.float32),
    )


def _frame_returns(ds, keep: np.ndarray, columns: Sequence[str]):
    """Yield ``(k, [column arrays])`` of the frames ``k`` where ``keep`` is set: in batches over the whole
    dataset when most frames are kept, frame by frame otherwise (one sequence of a large dataset)."""
    if keep.mean() > 0.5:
        iters = [ds.iter_scans(256, c) for c in columns]
        for batches in zip(*iters, strict=True):
            start = batches[0][0]
            for j in range(len(batches[0][1])):
                if keep[start + j]:
                    yield start + j, [b[1][j] for b in batches]
    else:
        for k in np.flatnonzero(keep):
            f = ds.frame(int(k), columns)
            yield int(k), [f[c] for c in columns]


def _slots_of(tab: BeamTable, angles: np.ndarray) -> np.ndarray | None:
    """The slot of every return angle (float32) in the table, or None if one is not a beam of it."""
    if len(angles) == 0:
        return np.zeros(0, np.int64)
    valid = np.flatnonzero(np.isfinite(tab.slot_angle))
    keys = tab.slot_angle[valid]
    idx = np.searchsorted(keys, angles)
    idx = np.minimum(idx, len(keys) - 1)
    if not np.array_equal(keys[idx], angles):
        return None
    return valid[idx]


def _time_increment(tab: BeamTable) -> float:
    """Seconds from one slot to the next (the mean over the table: negative for a clockwise sweep)."""
    valid = np.flatnonzero(np.isfinite(tab.slot_offset))
    if len(valid) < 2:
        return 0.0
    return float((tab.slot_offset[valid[-1]] - tab.slot_offset[valid[0]]) / (valid[-1] - valid[0]))


# ------------------------------------------------------------------------------------------ reading bags


def _open_reader(bag: Path):
    ts = _rosbags()
    from rosbags.highlevel import AnyReader, AnyReaderError

    if not bag.exists():
        raise DatasetError(f"{bag}: no such bag")
    try:
        reader = AnyReader([bag], default_typestore=ts)
        reader.open()
    except (AnyReaderError, OSError, ValueError, KeyError) as err:
        raise DatasetError(f"{bag}: not a readable ROS bag ({_one_line(err)})") from None
    return reader


def _one_line(err: BaseException, limit: int = 200) -> str:
    """An exception's message on one line (rosbags quotes PyYAML's multi-line marks), at most ``limit``
    characters."""
    text = " ".join(str(err).split())
    return text if len(text) <= limit else text[: limit - 3] + "..."


def bag_topics(reader) -> dict[str, tuple[str, int]]:
    """Topic -> (message type, message count) of an open reader."""
    return {topic: (info.msgtype or "?", int(info.msgcount)) for topic, info in sorted(reader.topics.items())}


def _topic_list(reader) -> str:
    return "; ".join(f"{t} ({typ}, {n})" for t, (typ, n) in bag_topics(reader).items()) or "none"


def _messages(reader, topic: str):
    conns = [c for c in reader.connections if c.topic == topic]
    for conn, logtime, raw in reader.messages(connections=conns):
        yield logtime, reader.deserialize(raw, conn.msgtype)


def _check_topic(reader, bag: Path, option: str, topic: str, types: Sequence[str]) -> str:
    topics = bag_topics(reader)
    if topic not in topics:
        raise InputError(f"{bag}: {option} {topic}: no such topic; the bag has: {_topic_list(reader)}")
    msgtype = topics[topic][0]
    if msgtype not in types:
        raise InputError(
            f"{bag}: {option} {topic} holds {msgtype}, not {' or '.join(types)}; the bag has: "
            f"{_topic_list(reader)}"
        )
    if topics[topic][1] == 0:
        raise InputError(f"{bag}: {option} {topic} has no messages; the bag has: {_topic_list(reader)}")
    return msgtype


def _static_tree(reader) -> dict[str, tuple[str, np.ndarray]]:
    """child frame -> (parent frame, 4x4 transform parent <- child) from every ``/tf_static`` message."""
    tree = {}
    if TF_STATIC not in reader.topics:
        return tree
    for _, msg in _messages(reader, TF_STATIC):
        for tf in msg.transforms:
            tr, q = tf.transform.translation, tf.transform.rotation
            m = np.eye(4)
            m[:3, :3] = _rotation((q.x, q.y, q.z, q.w))
            m[:3, 3] = (tr.x, tr.y, tr.z)
            tree[tf.child_frame_id.lstrip("/")] = (tf.header.frame_id.lstrip("/"), m)
    return tree


def _chain(tree, frame: str) -> list[tuple[str, np.ndarray]]:
    """(ancestor, transform ancestor <- frame) for every ancestor of ``frame``, itself first."""
    out, m, seen = [(frame, np.eye(4))], np.eye(4), {frame}
    while frame in tree:
        parent, step = tree[frame]
        if parent in seen:
            break
        m = step @ m
        out.append((parent, m))
        seen.add(parent)
        frame = parent
    return out


def mount_of(tree, base: str, frame: str) -> np.ndarray | None:
    """4x4 transform ``base <- frame`` from the static tree, or None when they are not connected."""
    a, b = dict(_chain(tree, frame)), dict(_chain(tree, base))
    for anc, m in _chain(tree, frame):
        if anc in b:
            return np.linalg.inv(b[anc]) @ m
    return None if base not in a else np.linalg.inv(a[base])


@dataclass
class _Scan:
    stamp: float
    logtime: int
    frame_id: str
    angle_min: float
    angle_increment: float
    time_increment: float
    range_min: float
    range_max: float
    echoes: list  # per slot: float32 array of ranges, nearest first


def _read_scans(reader, topic: str, msgtype: str) -> list[_Scan]:
    out = []
    for logtime, msg in _messages(reader, topic):
        if msgtype == LASER_SCAN:
            r = np.asarray(msg.ranges, dtype=np.float32)
            echoes = r
        else:
            echoes = [np.asarray(e.echoes, dtype=np.float32) for e in msg.ranges]
        out.append(
            _Scan(
                _seconds(msg.header.stamp),
                int(logtime),
                msg.header.frame_id.lstrip("/"),
                float(msg.angle_min),
                float(msg.angle_increment),
                float(msg.time_increment),
                float(msg.range_min),
                float(msg.range_max),
                echoes,
            )
        )
    return out


def _returns(scan: _Scan, table: BeamTable | None, t_frame: float | None, exact: bool):
    """(range, angle, stamp, echo) of a scan's returns, ordered by acquisition time, slot, echo."""
    if isinstance(scan.echoes, np.ndarray):
        slot = np.arange(len(scan.echoes))
        rng, echo = scan.echoes, np.zeros(len(scan.echoes), np.int8)
    else:
        counts = np.array([len(e) for e in scan.echoes], dtype=np.int64)
        slot = np.repeat(np.arange(len(counts)), counts)
        rng = np.concatenate(scan.echoes).astype(np.float32) if counts.sum() else np.zeros(0, np.float32)
        echo = (np.arange(len(rng)) - np.repeat(np.cumsum(counts) - counts, counts)).astype(np.int8)
    ok = np.isfinite(rng)
    if not exact:
        ok &= (rng >= np.float32(scan.range_min)) & (rng <= np.float32(scan.range_max))
    slot, rng, echo = slot[ok], rng[ok], echo[ok]
    if table is not None:
        slot = slot[slot < table.n]
        angle = table.slot_angle[slot]
        offset = table.slot_offset[slot]
        stamp = t_frame + offset
    else:
        angle = (scan.angle_min + slot * scan.angle_increment).astype(np.float32)
        offset = slot * scan.time_increment
        stamp = scan.stamp + offset
    order = np.lexsort((echo, slot, offset))
    return rng[order], angle[order], stamp[order], echo[order]


def _poses_at(reader, topic: str, msgtype: str, t: np.ndarray) -> tuple[np.ndarray, int]:
    """(F, 3) poses of a pose topic interpolated at ``t`` (yaw unwrapped), and how many times lay outside."""
    st, xyyaw = [], []
    for _, msg in _messages(reader, topic):
        pose = msg.pose.pose if msgtype in (ODOMETRY, POSE_COV_STAMPED) else msg.pose
        q = pose.orientation
        st.append(_seconds(msg.header.stamp))
        xyyaw.append((pose.position.x, pose.position.y, _yaw_of((q.x, q.y, q.z, q.w))))
    st, p = np.array(st), np.array(xyyaw, dtype=np.float64)
    order = np.argsort(st, kind="stable")
    st, p = st[order], p[order]
    yaw = np.unwrap(p[:, 2])
    out = np.c_[np.interp(t, st, p[:, 0]), np.interp(t, st, p[:, 1]), np.interp(t, st, yaw)]
    out[:, 2] = np.angle(np.exp(1j * out[:, 2]))
    outside = int(np.sum((t < st[0]) | (t > st[-1])))
    return out, outside


def import_bag(
    bag,
    out,
    *,
    scans: Sequence[str],
    odom: str | None = None,
    pose: str | None = None,
    base_frame: str | None = None,
    split: str = "test",
    name: str | None = None,
    labeler=None,
    force: bool = False,
    compression: str | None = DEFAULT_COMPRESSION,
    say: Callable[[str], None] | None = None,
) -> Path:
    """Write the laser scans (and odometry) of a ROS 1 or ROS 2 bag as a dataset file; return its path.

    Parameters
    ----------
    bag : str or Path, a ROS 1 ``.bag`` file or a ROS 2 bag directory.
    out : str or Path, the dataset file to write.
    scans : the scan topics (``LaserScan`` or ``MultiEchoLaserScan``), merged per frame in this order; the
        first makes the frames.
    odom, pose : optional topics for the odometry and the reference pose (see the module docstring).
    base_frame : the robot frame the mounts are taken in (default: the odometry's ``child_frame_id``, else
        ``base_link``).
    split, name : the sequence's split (``test`` by default) and name (default: the bag's name).
    labeler : optional ``labeler(scans_xy, poses, odom, t, origin=...)`` giving the label signals (as for
        :func:`realdata.importer.import_carmen`); a slamfd bag's own labels are kept.
    force : replace an existing ``out``.
    say : optional callable told a sentence about every choice made for the user.

    Raises
    ------
    InputError
        For a missing topic or a topic of the wrong type, naming the topics the bag has.
    DatasetError
        For an unreadable bag or an ``out`` that exists (without ``force``).
    """
    from simulator.labels import default_rule

    bag, out = Path(bag), Path(out)
    say = say or (lambda _msg: None)
    if not scans:
        raise InputError("import-bag needs at least one --scan topic")
    if len(set(scans)) != len(scans):
        raise InputError(f"a --scan topic is given twice: {', '.join(scans)}")
    if split not in ("train", "test", ""):
        raise InputError(f"split must be 'train', 'test' or '', but was {split!r}")
    if out.is_dir():
        raise DatasetError(f"{out}: is a directory; import-bag writes one dataset file")
    if out.exists() and not force:
        raise DatasetError(f"{out}: exists; --force replaces it")
    if not out.parent.is_dir():
        raise DatasetError(f"{out}: no such directory {out.parent}")
    reader = _open_reader(bag)
    try:
        req = _ImportRequest(bag, out, scans, odom, pose, base_frame, split, name, labeler, compression, say)
        return _import(reader, req, default_rule())
    finally:
        reader.close()


def _slamfd_record(reader, bag: Path) -> dict | None:
    """The ``/slamfd/dataset`` record of a bag written by :func:`export_bag`, or None."""
    record = None
    if DATASET_TOPIC in reader.topics:
        for _, msg in _messages(reader, DATASET_TOPIC):
            record = json.loads(msg.data)
        if record is not None and record.get("schema") != BAG_SCHEMA:
            raise DatasetError(
                f"{bag}: {DATASET_TOPIC} has schema {record.get('schema')!r}, expected {BAG_SCHEMA!r}"
            )
    return record


def _slamfd_rows(reader, bag: Path, topic: str, ref: list[_Scan]) -> tuple[list[dict], np.ndarray]:
    """The ``/slamfd/frame`` rows and ``/slamfd/label`` values (F, 7) of the frames ``ref`` (logged at the
    same times)."""
    rows = {int(lt): json.loads(m.data) for lt, m in _messages(reader, FRAME_TOPIC)}
    labels = {int(lt): np.asarray(m.data, np.float64) for lt, m in _messages(reader, LABEL_TOPIC)}
    try:
        return (
            [rows[s.logtime] for s in ref],
            np.array([labels[s.logtime] for s in ref]).reshape(len(ref), len(LABEL_FIELDS)),
        )
    except KeyError:
        raise DatasetError(
            f"{bag}: a message of {topic} has no {FRAME_TOPIC} and {LABEL_TOPIC} record at its time"
        ) from None


def _mounts(reader, bag: Path, scan_topics, read, base: str, say) -> list[np.ndarray]:
    """The 4x4 mount (``base <- scan frame``) of every scan topic, from ``/tf_static``."""
    tree = _static_tree(reader)
    mounts = []
    for topic, scans in zip(scan_topics, read, strict=True):
        frame_id = next((s.frame_id for s in scans), "")
        m = mount_of(tree, base, frame_id) if frame_id != base else np.eye(4)
        if m is None:
            if len(scan_topics) > 1:
                frames = sorted(set(tree) | {p for p, _ in tree.values()})
                raise InputError(
                    f"{bag}: no {TF_STATIC} chain from {base} to {frame_id!r} (the frame of "
                    f"{topic}); {TF_STATIC} has the frames: {', '.join(frames) or 'none'}; give "
                    f"--base-frame"
                )
            say(
                f"{topic}: no {TF_STATIC} mount from {base} to {frame_id!r}: the scan is taken at the robot "
                f"origin"
            )
            m = np.eye(4)
        mounts.append(m)
    return mounts


def nearest_within(ref: np.ndarray, stamps: np.ndarray, tolerance: float) -> np.ndarray:
    """For every time of ``ref``, the index of the nearest time of ``stamps`` (sorted or not), or -1 when
    none lies within ``tolerance`` seconds."""
    ref = np.asarray(ref, dtype=np.float64)
    stamps = np.asarray(stamps, dtype=np.float64)
    if len(stamps) == 0:
        return np.full(len(ref), -1, np.int64)
    order = np.argsort(stamps, kind="stable")
    st = stamps[order]
    hi = np.clip(np.searchsorted(st, ref), 0, len(st) - 1)
    lo = np.clip(hi - 1, 0, len(st) - 1)
    pick = np.where(np.abs(st[lo] - ref) <= np.abs(st[hi] - ref), lo, hi)
    out = order[pick]
    out[np.abs(st[pick] - ref) > tolerance] = -1
    return out


def _place(r, a, mount: np.ndarray) -> np.ndarray:
    """(N, 2) robot-frame points of ranges ``r`` at angles ``a`` of a sensor with the 4x4 ``mount``."""
    a64 = a.astype(np.float64)
    local = np.c_[r * np.cos(a64), r * np.sin(a64), np.zeros(len(r))]
    return (local @ mount[:3, :3].T + mount[:3, 3])[:, :2]


def _merge(scan_topics, read, matched, mounts, t, tables, rows):
    """Every frame's returns, merged over the scan topics: (counts (F,), beams dict, scans_xy list)."""
    F = len(t)
    counts = np.zeros(F, np.int64)
    cols = {c: [] for c in ("xy", "range", "angle", "sensor", "echo", "stamp")}
    scans_xy = []
    for k in range(F):
        parts = []
        for si, scans in enumerate(read):
            j = matched[si][k]
            if j < 0:
                continue
            r, a, st, e = _returns(scans[j], tables[si], t[k], exact=tables[si] is not None)
            parts.append((_place(r, a, mounts[si]), r, a, np.full(len(r), si, np.int8), e, st))
        if parts:
            xy, r, a, s, e, st = (np.concatenate(p) for p in zip(*parts, strict=True))
        else:
            xy, r, a, s, e, st = (
                np.zeros((0, 2)),
                np.zeros(0, np.float32),
                np.zeros(0, np.float32),
                np.zeros(0, np.int8),
                np.zeros(0, np.int8),
                np.zeros(0),
            )
        if rows is not None and "stamps" in rows[k] and len(rows[k]["stamps"]) == len(st):
            st = np.asarray(rows[k]["stamps"], dtype=np.float64)  # stamps the beam tables do not give
        counts[k] = len(r)
        scans_xy.append(xy)
        for c, v in zip(cols, (xy, r, a, s, e, st), strict=True):
            cols[c].append(v)
    B = int(counts.sum())
    beams = {c: (np.concatenate(v) if v else np.zeros((0, 2) if c == "xy" else 0)) for c, v in cols.items()}
    beams.update(
        {
            "object": np.full(B, -1, np.int32),
            "kind": np.zeros(B, np.int16),
            "normal": np.full((B, 2), np.nan, np.float32),
            "incidence": np.full(B, np.nan, np.float32),
        }
    )
    return counts, beams, scans_xy


class _ImportRequest(NamedTuple):
    """The arguments of :func:`import_bag`, checked (see there)."""

    bag: Path
    out: Path
    scan_topics: Sequence[str]
    odom_topic: str | None
    pose_topic: str | None
    base_frame: str | None
    split: str
    name: str | None
    labeler: Callable | None
    compression: str | None
    say: Callable[[str], None]


def _import(reader, req: _ImportRequest, rule) -> Path:
    """Read the bag ``reader`` as :func:`import_bag` is asked to by ``req`` and write the dataset; ``rule``
    labels a recording's frames from their signals."""
    bag, out, scan_topics, odom_topic, pose_topic, base_frame, _split, _name, _labeler, compression, say = req
    types = [_check_topic(reader, bag, "--scan", t, SCAN_TYPES) for t in scan_topics]
    odom_type = _check_topic(reader, bag, "--odom", odom_topic, POSE_TYPES) if odom_topic else None
    pose_type = _check_topic(reader, bag, "--pose", pose_topic, POSE_TYPES) if pose_topic else None
    record = _slamfd_record(reader, bag)
    # a slamfd bag's scan topics (and their echo topics) have exact beam tables
    known = {}
    for entry in (record or {}).get("scans", []):
        known[entry["topic"]] = entry
        if entry.get("echo_topic"):
            known[entry["echo_topic"]] = entry
    read = [_read_scans(reader, t, typ) for t, typ in zip(scan_topics, types, strict=True)]
    ref = read[0]
    F = len(ref)
    rows = label_rows = None
    if scan_topics[0] in known:
        rows, label_rows = _slamfd_rows(reader, bag, scan_topics[0], ref)
        t = np.array([r["t"] for r in rows], dtype=np.float64)
    else:
        t = np.array([s.stamp for s in ref], dtype=np.float64)
    tables = [
        BeamTable.from_dict(known[tp]["table"]) if rows is not None and tp in known else None
        for tp in scan_topics
    ]

    if base_frame is None and odom_type == ODOMETRY:
        base_frame = next((m.child_frame_id.lstrip("/") for _, m in _messages(reader, odom_topic)), None)
        base_frame = base_frame or None
    base = base_frame or BASE_FRAME
    mounts = _mounts(reader, bag, scan_topics, read, base, say)

    # the other topics' messages of each frame: in a slamfd bag those logged with it, else the nearest by
    # their header stamps (sensors of a rig stamp their sweeps apart)
    ref_st = np.array([s.stamp for s in ref])
    period = float(np.median(np.diff(ref_st))) if F > 1 else math.inf
    matched = [np.arange(F)]
    for topic, scans in zip(scan_topics[1:], read[1:], strict=True):
        if rows is not None:
            at = {sc.logtime: j for j, sc in enumerate(scans)}
            pick = np.array([at.get(sc.logtime, -1) for sc in ref], np.int64)
        else:
            pick = nearest_within(ref_st, np.array([s.stamp for s in scans]), period / 2)
        if (pick < 0).any():
            say(
                f"{topic}: {int((pick < 0).sum())} of {F} frames have no message within half a period "
                f"({period / 2:g} s)"
            )
        matched.append(pick)
    counts, beams, scans_xy = _merge(scan_topics, read, matched, mounts, t, tables, rows)
    B = int(counts.sum())

    names = [
        known[tp]["name"] if tp in known else (scans[0].frame_id if scans else tp)
        for tp, scans in zip(scan_topics, read, strict=True)
    ]
    mount_poses = np.array([[m[0, 3], m[1, 3], math.atan2(m[1, 0], m[0, 0])] for m in mounts])
    if rows is not None and pose_topic is None and odom_topic is None:
        # a slamfd bag as it was written: its frame rows, labels, sequences and rig
        frames = {
            "t": t,
            "sequence": np.array([r["sequence"] for r in rows], np.int32),
            "index": np.array([r["index"] for r in rows], np.int32),
            "pose": np.array([r["pose"] for r in rows], dtype=np.float64).reshape(F, 3),
            "odom": np.array([r["odom"] for r in rows], dtype=np.float64).reshape(F, 3),
            "label": label_rows[:, 0].astype(np.int8),
            "semantic": label_rows[:, 1].astype(np.int8),
            "crb_sigma_xy": label_rows[:, 2],
            "crb_sigma_yaw": label_rows[:, 3],
            "ambiguity": label_rows[:, 4],
            "match_error": label_rows[:, 5:7],
            "family": np.array([r["family"].encode()[:32] for r in rows], dtype="S32"),
        }
        attrs = {k: record["attrs"][k] for k in ("seed", "spec", "label_rule") if k in record["attrs"]}
        sequences, settings = record["sequences"], record["sensors"].get("settings", "")
    else:
        frames, attrs, sequences, settings = _recording_tables(
            reader, req, rule, (odom_type, pose_type), base, t, read, (scans_xy, mount_poses, B)
        )
    sensors = {"mount_poses": mount_poses, "names": names, "settings": settings}
    try:
        with DatasetWriter(out, attrs, sequences, sensors, compression=compression, size_hint=(F, B)) as w:
            w.append(frames, beams, counts)
    except OSError as err:
        raise DatasetError(f"{out}: cannot write the dataset ({err.strerror or err})") from None
    return out


def _warn(message: str) -> None:
    """One warning line (the CLI shows ``slamfd: warning: ...``)."""
    import warnings

    from slamfd.core.errors import SlamfdWarning

    warnings.warn(message, SlamfdWarning, stacklevel=3)


def _recording_tables(reader, req: _ImportRequest, rule, types, base: str, t, read, returns):
    """The frame columns, root attributes, sequence table and rig settings of a user's recording.

    ``types`` are the message types of the odometry and pose topics (None for a topic not given), ``base``
    the robot frame, ``t`` (F,) the frame times, s, ``read`` every scan topic's scans, and ``returns``
    ``(scans_xy, mount_poses, B)``: every frame's (N, 2) returns in the robot frame, m, the (S, 3) mounts
    and the number of returns.
    """
    bag, _out, scan_topics, odom_topic, pose_topic, _base, split, name, labeler, _comp, say = req
    odom_type, pose_type = types
    scans_xy, mount_poses, B = returns
    F = len(t)
    odometry = poses = None
    for topic, typ, which in ((odom_topic, odom_type, "odom"), (pose_topic, pose_type, "pose")):
        if topic:
            values, outside = _poses_at(reader, topic, typ, t)
            if outside:
                say(f"{topic}: {outside} of {F} frames lie outside its time span: held at its ends")
            odometry, poses = (values, poses) if which == "odom" else (odometry, values)
    if odometry is not None and F > 1 and np.ptp(odometry, axis=0).max() == 0.0:
        raise InputError(
            f"{odom_topic}: the odometry never moves over the {F} frames (every pose "
            f"{odometry[0].tolist()}): give the topic that carries the robot's motion"
        )
    if poses is None and odometry is None:
        _warn(
            "no --pose and no --odom: every pose is the origin, so the labels measure the matcher against "
            "no motion at all; give --pose (a SLAM's or the ground-truth poses) for labels that hold"
        )
        poses = odometry = np.zeros((F, 3))
    elif poses is None:
        _warn(
            f"no --pose: the reference poses are the odometry ({odom_topic}), so the labels count the "
            "odometry's own drift as scan-matching failure; give --pose (a SLAM's or the ground-truth "
            "poses) for labels against an independent reference"
        )
        poses = odometry.copy()
    elif odometry is None:
        say("no --odom: the odometry is the reference pose")
        odometry = poses.copy()
    if labeler is not None:
        who = f"{getattr(labeler, '__module__', '')}.{getattr(labeler, '__qualname__', '')}".lstrip(".")
        out = labeler(
            [x.astype(np.float64) for x in scans_xy],
            poses.copy(),
            odometry.copy(),
            t.copy(),
            origin=mount_poses[0, :2],
        )
        signals, labels_note = check_signals(out, F, who), who
    else:
        signals = {k: np.full((F, 2) if k == "match_error" else F, np.nan) for k in SIGNALS}
        labels_note = "none: the label signals are NaN and every label +1"
    seq_name = str(name or (bag.stem if bag.is_file() else bag.name))
    frames = {
        "t": t,
        "sequence": np.zeros(F, np.int32),
        "index": np.arange(F, dtype=np.int32),
        "pose": poses,
        "odom": odometry,
        "label": np.asarray(rule.apply(signals), dtype=np.int8).reshape(F),
        **signals,
        "family": np.full(F, seq_name.encode()[:32], dtype="S32"),
        "semantic": np.zeros(F, np.int8),
    }
    settings = dumps_yaml(
        {
            "source": "rosbag",
            "scans": [
                {
                    "topic": tp,
                    "frame_id": sc[0].frame_id if sc else "",
                    "angle_min": sc[0].angle_min if sc else 0.0,
                    "angle_increment": sc[0].angle_increment if sc else 0.0,
                }
                for tp, sc in zip(scan_topics, read, strict=True)
            ],
        }
    )
    spec = {
        "name": seq_name,
        "source": "rosbag",
        "bag": bag.name,
        "path": str(bag.resolve()),
        "scans": list(scan_topics),
        "odom": odom_topic,
        "pose": pose_topic,
        "base_frame": base,
        "frames": F,
        "returns": B,
        "labels": labels_note,
        "split": split,
    }
    attrs = {"seed": 0, "spec": dumps_yaml(spec), "label_rule": rule.to_yaml()}
    params = dumps_yaml({"scans": list(scan_topics), "odom": odom_topic, "pose": pose_topic})
    sequences = [
        {
            "name": seq_name,
            "family": FAMILY,
            "split": split,
            "scene": bag.name,
            "seed": 0,
            "frames": F,
            "params": params,
            "sensor": settings,
            "scene_yaml": "",
        }
    ]
    return frames, attrs, sequences, settings


# ------------------------------------------------------------------------------------------ bag info


def bag_info(bag) -> dict:
    """What ``ros2 bag info`` shows of a bag: storage, files, size, duration, messages and the topics.

    Returns a dict with ``path``, ``storage`` (``mcap``, ``sqlite3`` or ``rosbag1``), ``files``, ``bytes``,
    ``duration`` (s), ``start`` and ``end`` (ns), ``messages`` and ``topics`` (topic -> (type, count,
    serialization format)).
    """
    bag = Path(bag)
    reader = _open_reader(bag)
    try:
        files = sorted(p for p in ([bag] if bag.is_file() else bag.iterdir()) if p.is_file())
        if bag.is_file():
            storage = {".bag": "rosbag1", ".mcap": "mcap", ".db3": "sqlite3"}.get(bag.suffix, bag.suffix)
        else:
            storage = "mcap" if any(p.suffix == ".mcap" for p in files) else "sqlite3"
        topics = {}
        for topic, info in sorted(reader.topics.items()):
            fmt = (
                "ros1"
                if storage == "rosbag1"
                else getattr(info.connections[0].ext, "serialization_format", "cdr")
            )
            topics[topic] = (info.msgtype or "?", int(info.msgcount), fmt)
        return {
            "path": str(bag),
            "storage": storage,
            "files": [p.name for p in files],
            "bytes": int(sum(p.stat().st_size for p in files)),
            "duration": reader.duration / 1e9,
            "start": int(reader.start_time),
            "end": int(reader.end_time),
            "messages": int(reader.message_count),
            "topics": topics,
        }
    finally:
        reader.close()


def format_bag_info(info: dict) -> str:
    """The text of :func:`bag_info`, laid out as ``ros2 bag info`` prints it."""
    size = info["bytes"]
    unit = "KiB" if size < 1 << 20 else "MiB"
    value = size / (1 << 10) if unit == "KiB" else size / (1 << 20)
    lines = [
        f"Files:             {', '.join(info['files'])}",
        f"Bag size:          {value:.1f} {unit}",
        f"Storage id:        {info['storage']}",
        f"Duration:          {info['duration']:.9f}s",
        f"Start:             {info['start'] / 1e9:.9f}",
        f"End:               {info['end'] / 1e9:.9f}",
        f"Messages:          {info['messages']}",
    ]
    first = True
    for topic, (typ, count, fmt) in info["topics"].items():
        head = "Topic information: " if first else " " * 19
        lines.append(f"{head}Topic: {topic} | Type: {typ} | Count: {count} | Serialization Format: {fmt}")
        first = False
    return "\n".join(lines)
