"""Reader of real 2D laser logs in the CARMEN format, so the detector can run on scans nobody simulated.

Only ``FLASER`` lines are read::

    FLASER n r_1 ... r_n x y theta odom_x odom_y odom_theta timestamp host logger_timestamp

The ``n`` beams are taken to cover 180 degrees in front of the robot, one degree apart, starting on the right
(bearing -90 degrees), as in the classic Radish logs (Intel Research Lab, ACES). A reading at the log's
"no return" value (the sensor's maximum, 81.83 m in the Intel log for instance) or at or below zero is not a
return and is dropped.
"""

from __future__ import annotations

import gzip
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from scenes.errors import DatasetError


@dataclass(frozen=True, eq=False)
class CarmenScan:
    """One ``FLASER`` scan.

    Attributes
    ----------
    xy : ndarray of shape (N, 2), float64
        The returns in the robot frame (x forward, y left), metres.
    range, angle : ndarray of shape (N,), float64
        Range (m) and bearing (rad, counter-clockwise from x) of each return.
    pose : ndarray of shape (3,)
        The logged (SLAM-corrected) pose x, y, yaw in the world frame.
    odom : ndarray of shape (3,)
        The logged odometry pose.
    t : float
        Timestamp, seconds (0 where the log has none).
    line : int
        Line number of the scan in the log, 1-based.
    """

    xy: np.ndarray
    range: np.ndarray
    angle: np.ndarray
    pose: np.ndarray
    odom: np.ndarray
    t: float
    line: int


def read_carmen(path, fov: float = np.pi, max_range: float | None = None) -> list[CarmenScan]:
    """Read every ``FLASER`` scan of a CARMEN log (plain text or ``.gz``).

    Parameters
    ----------
    path : str or Path
        The log file.
    fov : float, default pi
        Angular span of the ``n`` beams, radians; the first beam is at ``-fov / 2``.
    max_range : float, optional
        Readings at or above it are "no return". Default: the largest reading in the log, which is the
        sensor's no-return code in these logs.

    Returns
    -------
    list of CarmenScan

    Raises
    ------
    DatasetError
        When the file is missing or a ``FLASER`` line is malformed (names the file and the line).
    """
    path = Path(path)
    if not path.is_file():
        raise DatasetError(f"{path}: no such CARMEN log")
    opener = gzip.open if path.suffix == ".gz" else open
    rows = []
    try:
        with opener(path, "rt") as fh:
            for lineno, text in enumerate(fh, start=1):
                if text.startswith("FLASER"):
                    rows.append((lineno, _parse_flaser(text, path, lineno)))
    except (OSError, EOFError, UnicodeDecodeError) as err:
        raise DatasetError(f"{path}: not a readable CARMEN log ({err})") from None
    if not rows:
        raise DatasetError(f"{path}: no FLASER scan in this CARMEN log")
    if max_range is None:
        max_range = max(float(r[0].max()) for _, r in rows if r[0].size)
    scans = []
    for lineno, (ranges, pose, odom, t) in rows:
        n = ranges.size
        bearing = -fov / 2 + fov * np.arange(n) / max(n, 1)
        keep = (ranges > 0.0) & (ranges < max_range)
        r, a = ranges[keep], bearing[keep]
        xy = np.column_stack([r * np.cos(a), r * np.sin(a)])
        scans.append(CarmenScan(xy=xy, range=r, angle=a, pose=pose, odom=odom, t=t, line=lineno))
    return scans


def _parse_flaser(text: str, path: Path, lineno: int):
    fields = text.split()
    try:
        n = int(fields[1])
        if n < 0 or len(fields) < 2 + n + 7:
            raise ValueError(f"{len(fields)} fields for {n} beams")
        values = np.array(fields[2 : 2 + n + 7], dtype=np.float64)
    except (IndexError, ValueError) as err:
        raise DatasetError(f"{path}:{lineno}: malformed FLASER line ({err})") from None
    if not np.all(np.isfinite(values)):
        raise DatasetError(f"{path}:{lineno}: FLASER line holds a non-finite number")
    ranges, tail = values[:n], values[n:]
    return ranges, tail[0:3].copy(), tail[3:6].copy(), float(tail[6])
