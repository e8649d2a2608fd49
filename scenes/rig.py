"""The sensor rig: where the Lux sensors sit on the vehicle.

Vehicle frame: origin at the rear-axle centre, x forward, y left. The default rig is five Lux sensors on a
car 4.6 m long and 1.8 m wide whose front bumper is 3.7 m ahead of the rear axle and whose rear bumper is
0.9 m behind it:

============  =======  =======  =========  =========================================
sensor        x (m)    y (m)    yaw (deg)  covers (vehicle frame, deg; FOV +50/-60)
============  =======  =======  =========  =========================================
front         3.70      0.00       0       -60 .. 50
front-left    3.50      0.85      75        15 .. 125
rear-left    -0.90      0.85     150        90 .. 200
rear-right   -0.90     -0.85    -145      -205 .. -95
front-right   3.50     -0.85     -70      -130 .. -20
============  =======  =======  =========  =========================================

Together they see all 360 degrees (with overlaps). The vehicle body is not an occluder.
A YAML ``sensor:`` block may replace the rig with ``mounts: [[x, y, yaw_deg], ...]``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from slamfd.core.errors import InputError, key_error

DEFAULT_NAMES = ("front", "front-left", "rear-left", "rear-right", "front-right")
DEFAULT_MOUNTS_DEG = (
    (3.70, 0.00, 0.0),
    (3.50, 0.85, 75.0),
    (-0.90, 0.85, 150.0),
    (-0.90, -0.85, -145.0),
    (3.50, -0.85, -70.0),
)


def _mounts(rows) -> np.ndarray:
    m = np.array(rows, dtype=np.float64).reshape(-1, 3)
    m[:, 2] = np.deg2rad(m[:, 2])
    return m


@dataclass(frozen=True, eq=False)
class Rig:
    """Mount poses of the sensors in the vehicle frame.

    Parameters
    ----------
    mounts : array of shape (S, 3), x (m), y (m), yaw (rad) of each sensor in the vehicle frame.
    names : S names, in the same order; a return's ``sensor`` field indexes this order.
    """

    mounts: np.ndarray = field(default_factory=lambda: _mounts(DEFAULT_MOUNTS_DEG))
    names: tuple = DEFAULT_NAMES

    def __post_init__(self):
        m = np.asarray(self.mounts, dtype=np.float64)
        if m.ndim != 2 or m.shape[1] != 3 or len(m) == 0:
            raise InputError(f"rig mounts must have shape (S, 3), S >= 1, but had shape {m.shape}")
        if len(self.names) != len(m):
            raise InputError(f"rig has {len(m)} mounts but {len(self.names)} names")
        object.__setattr__(self, "mounts", m)

    @property
    def n(self) -> int:
        """Number of sensors."""
        return len(self.mounts)

    @classmethod
    def from_dict(cls, d: dict | None, source: str = "sensor", path: str = "sensor") -> Rig:
        """The rig of a YAML ``sensor:`` block: its ``mounts`` list, or the default five-sensor rig.

        Raises
        ------
        SceneError
            if ``mounts`` is not a non-empty list of ``[x, y, yaw_deg]`` finite numbers.
        """
        if not d or "mounts" not in d:
            return cls()
        rows = d["mounts"]
        if not isinstance(rows, (list, tuple)) or not rows or len(rows) > 127:
            raise key_error(source, f"{path}.mounts", rows, "must be a list of 1 to 127 [x, y, yaw_deg]")
        for i, row in enumerate(rows):
            ok = (
                isinstance(row, (list, tuple))
                and len(row) == 3
                and all(
                    isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in row
                )
            )
            if not ok:
                raise key_error(source, f"{path}.mounts[{i}]", row, "must be [x, y, yaw_deg] (3 numbers)")
        names = tuple(f"sensor-{i}" for i in range(len(rows)))
        return cls(mounts=_mounts(rows), names=names)


#: The sensor settings that shape a scan (with the mounts, a rig): every sequence of a dataset shares them,
#: and a model records them of the data it was trained on.
SCAN_PATTERN = ("fov_left", "fov_right", "resolution", "max_range")


def describe_rig(rig: dict) -> str:
    """A rig in words, ``5 sensors, 110 deg at 0.25 deg, 200 m``: its ``sensors`` count and the
    :data:`SCAN_PATTERN` keys it has (a missing or None one is left out)."""
    rig = {k: v for k, v in rig.items() if v is not None}
    if not rig:
        return "an unknown rig"
    words = [f"{rig.get('sensors', '?')} sensor{'s' if rig.get('sensors') != 1 else ''}"]
    if "fov_left" in rig and "fov_right" in rig:
        fov = f"{float(rig['fov_left']) - float(rig['fov_right']):g} deg"
        words.append(f"{fov} at {float(rig['resolution']):g} deg" if "resolution" in rig else fov)
    if "max_range" in rig:
        words.append(f"{float(rig['max_range']):g} m")
    return ", ".join(words)
