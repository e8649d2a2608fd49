"""A real CARMEN log as a dataset of the simulated schema (:mod:`slamfd.core.dataset`), so that every dataset
command (``info``, ``describe``, ``predict``, ``evaluate``, ``relabel``, ...) works on real scans.

The dataset has one sequence, named after the log (family ``real``, split ``test`` by default), one frame a
laser record of the laser taken (:func:`realdata.carmen.read_log`), in log order:

- ``t``: the record's timestamp. A record without one (0, or no field) gets a time by its index: linearly
  between the nearest timed records, or ``period`` seconds a frame beyond them (``period``: the median
  interval of the timed records, else 1 s); all of them ``index * period`` when no record has a timestamp.
  The stored spec says how many were filled.
- ``pose``: the log's (corrected) pose of the robot; ``odom``: its odometry (see
  :meth:`realdata.carmen.CarmenLog.choose_odometry`: the first reading of the log, ``ODOM`` records
  interpolated at the scan times, in log order, or the record's own fields, whose steps agree with the
  corrected poses').
- ``label`` and the label signals: the signals are NaN (and every label +1, as a NaN signal never fails
  the rule) unless a ``labeler`` computes them; then the labels are the default label rule's
  (:func:`slamfd.core.labelrule.default_rule`).
- ``family``: the log's name; ``semantic``: 0 (no Figure 1 label).

``/beams`` holds the returns: ``xy`` in the robot frame (the laser mount applied, as simulated returns are
in the vehicle frame), ``range``, ``angle`` (bearing in the sensor frame), ``sensor`` 0 and ``echo`` 0,
``stamp`` the frame's time, and no ground truth: ``object`` -1, ``kind`` 0 (``none``), ``normal`` and
``incidence`` NaN. ``/sensors`` holds the laser's mount (``mount_poses`` (1, 3), robot frame), its name and
its geometry (YAML ``settings``). The root ``spec`` is a YAML description of the import.
"""

from __future__ import annotations

import inspect
import math
from collections.abc import Callable, Mapping
from pathlib import Path

import numpy as np

from slamfd.core.dataset import BEAM_COLUMNS, DEFAULT_COMPRESSION, SIGNALS, DatasetWriter, dumps_yaml
from slamfd.core.errors import DatasetError, InputError, SlamfdError

from .carmen import ODOMETRY_MODES, CarmenLog, read_log

SPLITS = ("train", "test", "")
#: The sequence family of imported logs.
FAMILY = "real"
DEFAULT_PERIOD = 1.0
_LOG_SUFFIXES = (".log", ".clf", ".g2o", ".txt", ".carmen")

#: ``labeler(scans_xy, poses, odom, t) -> {crb_sigma_xy, crb_sigma_yaw, ambiguity, match_error}``
Labeler = Callable[..., Mapping[str, np.ndarray]]


def log_name(path) -> str:
    """The name of a log: its file name without ``.gz`` / ``.zip`` and a ``.log``-like suffix."""
    name = Path(path).name
    for suffix in (".gz", ".zip"):
        if name.lower().endswith(suffix):
            name = name[: -len(suffix)]
    for suffix in _LOG_SUFFIXES:
        if name.lower().endswith(suffix) and len(name) > len(suffix):
            name = name[: -len(suffix)]
            break
    return name or Path(path).name


def fill_times(t, period: float | None = None) -> tuple[np.ndarray, int, float]:
    """Frame times from the records' timestamps, filling those that are 0 or missing.

    Returns ``(times, filled, period)``: ``filled`` frames got a time by their index (linearly between the
    nearest timed frames, ``period`` apart beyond them, ``index * period`` when none is timed); ``period``
    is the one used: the argument, else the median interval of the timed frames, else 1 s.
    """
    t = np.asarray(t, dtype=np.float64).reshape(-1)
    valid = np.isfinite(t) & (t > 0)
    k = np.arange(len(t), dtype=np.float64)
    if period is None:
        kv, tv = k[valid], t[valid]
        rates = np.diff(tv) / np.diff(kv) if len(kv) > 1 else np.zeros(0)
        rates = rates[rates > 0]
        period = float(np.median(rates)) if len(rates) else DEFAULT_PERIOD
    if valid.all():
        return t.copy(), 0, float(period)
    if not valid.any():
        return k * period, len(t), float(period)
    kv, tv = k[valid], t[valid]
    out = np.interp(k, kv, tv)
    before, after = k < kv[0], k > kv[-1]
    out[before] = tv[0] - (kv[0] - k[before]) * period
    out[after] = tv[-1] + (k[after] - kv[-1]) * period
    out[valid] = t[valid]
    return out, int((~valid).sum()), float(period)


def _accepts(fn: Callable, name: str) -> bool:
    try:
        return name in inspect.signature(fn).parameters
    except (TypeError, ValueError):
        return False


def _label_signals(labeler: Labeler, clog: CarmenLog, poses, odom, t, mount) -> dict[str, np.ndarray]:
    """Run ``labeler`` and check its output: the four signals, (F,) and ``match_error`` (F, 2)."""
    F = len(clog.scans)
    scans = [s.xy for s in clog.scans]
    extra = {"origin": np.asarray(mount[:2], dtype=np.float64)} if _accepts(labeler, "origin") else {}
    out = labeler(scans, poses.copy(), odom.copy(), t.copy(), **extra)
    return check_signals(out, F, getattr(labeler, "__qualname__", type(labeler).__name__))


def check_signals(out, F: int, who: str) -> dict[str, np.ndarray]:
    """A labeler's output ``out`` checked: the four signals, (F,) and ``match_error`` (F, 2), float64."""
    if not isinstance(out, Mapping):
        raise SlamfdError(f"labeler {who} gave a {type(out).__name__}, not a dict of label signals")
    signals = {}
    for key in SIGNALS:
        if key not in out:
            raise SlamfdError(f"labeler {who} gave no {key!r} (it must give {', '.join(SIGNALS)})")
        shape = (F, 2) if key == "match_error" else (F,)
        value = np.asarray(out[key], dtype=np.float64)
        if value.shape != shape:
            raise SlamfdError(f"labeler {who}: {key} has shape {value.shape}, but {F} frames need {shape}")
        signals[key] = value
    return signals


def _geometry(clog: CarmenLog) -> dict:
    """Beam geometry of every record type taken (from its first scan), degrees and metres."""
    geo = {}
    for s in clog.scans:
        if s.record in geo:
            continue
        old = s.record in ("FLASER", "RLASER")
        if clog.max_range is not None:
            source = "the max_range option"
        elif old:
            source = "the largest reading of the log's old laser records"
        else:
            source = "the records' maximum_range"
        geo[s.record] = {
            "readings": s.readings,
            "start_angle_deg": math.degrees(s.start_angle),
            "resolution_deg": math.degrees(s.resolution),
            "fov_deg": math.degrees(s.fov),
            "geometry_from": "the fov option" if old else "the record",
            "max_range": s.max_range,
            "max_range_from": source,
        }
    return geo


def _check_some_returns(log, scans, max_range) -> None:
    """Refuse a log whose every scan has 0 returns within a given ``max_range`` (each frame would be labeled
    a failure for nothing), naming it as the cause; warn of one without ``max_range``."""
    if not scans or any(len(s.xy) for s in scans):
        return
    if max_range is not None:
        raise InputError(
            f"{log}: every one of the {len(scans)} scans has 0 returns within max_range {max_range:g} m "
            f"(--max-range); give the scanner's maximum range, or leave it out to take the log's"
        )
    import warnings

    from slamfd.core.errors import SlamfdWarning

    warnings.warn(f"{log}: every one of the {len(scans)} scans has 0 returns", SlamfdWarning, stacklevel=3)


def import_carmen(
    log,
    out,
    *,
    record: str | None = None,
    fov: float = math.pi,
    max_range: float | None = None,
    split: str = "test",
    name: str | None = None,
    odometry: str = "auto",
    period: float | None = None,
    labeler: Labeler | None = None,
    force: bool = False,
    compression: str | None = DEFAULT_COMPRESSION,
    say: Callable[[str], None] | None = None,
    skip_bad_lines: bool = False,
) -> Path:
    """Write the scans of a CARMEN log as a dataset file (see the module docstring); return its path.

    Parameters
    ----------
    log : str or Path
        The CARMEN log (plain text, ``.gz`` or a one-file ``.zip``).
    out : str or Path
        The dataset file to write (HDF5; written atomically).
    record, fov, max_range :
        Which laser records to take and their geometry (:func:`realdata.carmen.read_log`; ``fov`` in
        radians, for ``FLASER`` / ``RLASER`` records).
    split : ``test`` (default), ``train`` or ``""``
        The sequence's split.
    name : str, optional
        The sequence's name and the frames' family (default: the log's name, :func:`log_name`).
    odometry : ``auto`` or a reading of :data:`realdata.carmen.ODOMETRY_READINGS`
        Where ``odom`` comes from (:meth:`realdata.carmen.CarmenLog.choose_odometry`): ``auto`` takes the
        first reading whose median step agrees with the corrected poses' (0.7 to 1.4 times), and refuses
        the log (:class:`DatasetError`, one line naming both median steps) when none does.
    period : float, optional
        Nominal seconds between frames, for records without a timestamp (:func:`fill_times`).
    labeler : callable, optional
        ``labeler(scans_xy, poses, odom, t)`` with ``scans_xy`` the F scans ((N, 2) float64, robot frame),
        ``poses`` and ``odom`` (F, 3) and ``t`` (F,), giving a dict of the label signals
        ``crb_sigma_xy``, ``crb_sigma_yaw``, ``ambiguity`` (F,) and ``match_error`` (F, 2); a labeler that
        takes an ``origin`` keyword also gets the laser's position in the robot frame. Its signals are
        stored and labeled with the default rule. Without one the signals are NaN and the labels +1.
    force : bool
        Replace an existing ``out``.
    compression : ``lzf`` (default), ``gzip`` or None.
    say : callable, optional
        Told a sentence about every choice the import made for the user (filled times, a varying mount).
    skip_bad_lines : bool
        Skip the log's malformed lines (a garbage line, a cut last line) instead of refusing the log; how
        many were skipped is told to ``say`` and stored in the dataset's spec (``skipped_lines``).

    Raises
    ------
    DatasetError
        For an unreadable or malformed log (naming the file and the line), or an ``out`` that exists
        (without ``force``) or cannot be written.
    InputError
        For a bad option value.
    """
    from simulator.labels import default_rule

    log, out = Path(log), Path(out)
    if split not in SPLITS:
        raise InputError(f"split must be 'train', 'test' or '', but was {split!r}")
    if odometry not in ODOMETRY_MODES:
        raise InputError(f"odometry must be one of {', '.join(ODOMETRY_MODES)}, but was {odometry!r}")
    if period is not None and not (math.isfinite(period) and period > 0):
        raise InputError(f"period must be a finite number of seconds > 0, but was {period}")
    if out.is_dir():
        raise DatasetError(f"{out}: is a directory; import-carmen writes one dataset file")
    if out.exists() and not force:
        raise DatasetError(f"{out}: exists; --force replaces it")
    if log.exists() and out.exists() and out.resolve() == log.resolve():
        raise DatasetError(f"{out}: is the log itself")
    if not out.parent.is_dir():
        raise DatasetError(f"{out}: no such directory {out.parent}")
    say = say or (lambda _msg: None)

    clog = read_log(log, record=record, fov=fov, max_range=max_range, skip_bad_lines=skip_bad_lines)
    if clog.skipped_lines and say is not None:
        n, first = len(clog.skipped_lines), clog.skipped_lines[0]
        say(f"skipped {n} malformed line{'s' if n != 1 else ''} of {log.name} (the first: line {first})")
    scans = clog.scans
    F = len(scans)
    _check_some_returns(log, scans, max_range)
    name = str(name or log_name(log))
    raw_t = np.array([s.t for s in scans], dtype=np.float64)
    t, filled, used_period = fill_times(raw_t, period)
    if filled:
        time_note = (
            f"{filled} of {F} records have no timestamp (0 or missing): their times follow their "
            f"index, {used_period:g} s a frame"
        )
        say(time_note)
    else:
        time_note = "the records' timestamps"
    poses = np.array([s.pose for s in scans], dtype=np.float64).reshape(F, 3)
    choice = clog.choose_odometry(odometry)
    odom, odom_note = choice.odom, choice.note
    if choice.refused or not choice.agrees or choice.is_pose:
        say(f"odometry: {odom_note}")
    mounts = np.array([s.mount for s in scans], dtype=np.float64).reshape(F, 3)
    mount = mounts[0]
    spread = float(np.max(np.abs(mounts - mount))) if F else 0.0
    if spread > 1e-3:
        say(
            f"the laser mount varies along the log by up to {spread:.3g} (m or rad); /sensors holds the "
            f"first record's, each scan's returns use their own"
        )

    if labeler is not None:
        signals = _label_signals(labeler, clog, poses, odom, t, mount)
        labels_note = f"{getattr(labeler, '__module__', '')}.{getattr(labeler, '__qualname__', labeler)}"
        labels_note = labels_note.lstrip(".")
    else:
        signals = {k: np.full((F, 2) if k == "match_error" else F, np.nan) for k in SIGNALS}
        labels_note = "none: the label signals are NaN and every label +1"
    rule = default_rule()
    labels = np.asarray(rule.apply(signals), dtype=np.int8).reshape(F)

    counts = np.array([s.range.size for s in scans], dtype=np.int64)
    B = int(counts.sum())
    frames = {
        "t": t,
        "sequence": np.zeros(F, np.int32),
        "index": np.arange(F, dtype=np.int32),
        "pose": poses,
        "odom": odom,
        "label": labels,
        **signals,
        "family": np.full(F, name.encode()[:32], dtype="S32"),
        "semantic": np.zeros(F, np.int8),
    }

    def cat(arrs, width=None):
        return np.concatenate(arrs) if arrs else np.zeros((0, width) if width else 0)

    beams = {
        "xy": cat([s.xy for s in scans], 2),
        "range": cat([s.range for s in scans]),
        "angle": cat([s.angle for s in scans]),
        "sensor": np.zeros(B, np.int8),
        "echo": np.zeros(B, np.int8),
        "stamp": np.repeat(t, counts),
        "object": np.full(B, -1, np.int32),
        "kind": np.zeros(B, np.int16),
        "normal": np.full((B, 2), np.nan, np.float32),
        "incidence": np.full(B, np.nan, np.float32),
    }
    assert set(beams) == set(BEAM_COLUMNS)

    geometry = _geometry(clog)
    mount_row = [float(mount[0]), float(mount[1]), math.degrees(float(mount[2]))]
    sensor_block = {"record": clog.record, "laser": clog.laser, "mount": mount_row, "geometry": geometry}
    options = {
        "record": record,
        "fov_deg": math.degrees(fov),
        "max_range": max_range,
        "odometry": odometry,
        "period": period,
        "split": split,
        "skip_bad_lines": skip_bad_lines,
    }
    spec = {
        "name": name,
        "source": "carmen",
        "log": log.name,
        "path": str(log.resolve()),
        "record": clog.record,
        "laser": clog.laser,
        "records": {k: v for k, v in clog.counts.items() if v},
        "odom_records": clog.odom_records,
        "skipped_lines": len(clog.skipped_lines),
        "frames": F,
        "returns": B,
        "fov_deg": math.degrees(fov),
        "max_range": clog.max_range if clog.max_range is not None else clog.old_max_range,
        "geometry": geometry,
        "mount": mount_row,
        "time": time_note,
        "odometry": odom_note,
        "labels": labels_note,
        "split": split,
    }
    row = {
        "name": name,
        "family": FAMILY,
        "split": split,
        "scene": log.name,
        "seed": 0,
        "frames": F,
        "params": dumps_yaml(options),
        "sensor": dumps_yaml(sensor_block),
        "scene_yaml": "",
    }
    sensors = {
        "mount_poses": mount.reshape(1, 3),
        "names": [clog.laser],
        "settings": dumps_yaml(sensor_block),
    }
    attrs = {"seed": 0, "spec": dumps_yaml(spec), "label_rule": rule.to_yaml()}
    try:
        with DatasetWriter(out, attrs, [row], sensors, compression=compression, size_hint=(F, B)) as w:
            w.append(frames, beams, counts)
    except OSError as err:
        raise DatasetError(f"{out}: cannot write the dataset ({err.strerror or err})") from None
    return out
