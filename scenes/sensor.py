"""The IBEO Lux sensor model (2D, single scan plane) and the validation of the YAML ``sensor:`` block.

Defaults follow the IBEO Lux data sheet: a 110 degree field of view from +50 degrees (left) to -60 degrees
(right), 12.5 Hz, 0.25 degree constant angular resolution (or the "focused" pattern: 0.125 degree in the
centre, 0.25 degree between 10 and 30 degrees off centre, 0.5 degree at the edges), 0.3 m to 200 m range,
about 50 m on a 10 % remission target.

Reflectivity-limited range (lidar equation): the received power of a return from a Lambertian target of
remission ``rho`` at range ``r`` goes as ``rho / r**2``, so the largest range at which it stays above the
detection threshold is ``r_max(rho) = min(max_range, range_at_10 * sqrt(rho / 0.1))``.

Sweep timing: the Lux mirror turns once per period (1 / rate = 80 ms) and the 110 degree field of view is
scanned during ``110 / 360`` of a turn, so by default a sweep lasts ``sweep = period * fov / 360`` (24.4 ms).
The sweep starts at the frame's reference time ``t`` and goes from the left edge (+50 degrees) to the right
edge (-60 degrees), at constant angular speed, so a beam at angle ``a`` has the timestamp
``t + sweep * (fov_left - a) / (fov_left - fov_right)``. ``sweep: 0`` removes the motion distortion.

Odometry settings live in the same block (the scene has a single settings block): the odometry
increments have a gaussian error of ``odom_noise`` times the distance travelled (along and across) and a
yaw error of ``odom_yaw_noise`` radians per metre travelled plus ``odom_turn_noise`` radians per radian
turned; ``odom_scale``, ``odom_slip`` and ``odom_tail`` add a scale bias, slip while turning and heavy
tails (all 0 by default). ``exact: true`` switches off every *sensor*
noise source (range noise, quantization, random and grazing dropouts); it leaves the odometry alone, set
both odometry noises to 0 for exact odometry.

Platform motion prior: ``max_speed`` (m/s) declares the platform's maximum speed; the ``ambiguity`` label
signal then searches the prior window ``max_speed / rate`` (how far the platform can move in one scan
period). Undeclared (None, the default), the window is the car prior ``V_MAX * FRAME_DT`` (130 km/h at
12.5 Hz, :data:`simulator.labels.PRIOR_WINDOW`) whatever the rate, as before. Named sensor profiles and
platforms for dataset specs are in :mod:`scenes.profiles`.
"""

from __future__ import annotations

import difflib
import math
from dataclasses import dataclass, fields, replace

import numpy as np

from slamfd.core.bounds import MAX_COORDINATE, MAX_SPEED
from slamfd.core.errors import key_error

#: keys of the sensor block that the rig reads (see :mod:`scenes.rig`), not the sensor model.
RIG_KEYS = ("mounts",)
#: The most beams a sensor's sweep may have (0.018 degree over 360 degrees); the default Lux has 441.
MAX_BEAMS_PER_SENSOR = 20_000
#: The most returns a frame may have: beams x sensors x ``max_echoes`` (the default rig: 6615).
MAX_RETURNS_PER_FRAME = 1_000_000


@dataclass(frozen=True)
class LuxConfig:
    """Settings of one IBEO Lux (every sensor of the rig shares them).

    Parameters
    ----------
    rate : float, scan frequency in Hz (12.5). Frame ``k`` has the reference time ``k / rate``.
    fov_left, fov_right : float, degrees, the first and last beam angle in the sensor frame (+50, -60).
    resolution : float, degrees between beams (0.25); with ``focused`` it is ignored.
    focused : bool, the Lux focused pattern (0.125 / 0.25 / 0.5 degree, finest in the centre).
    min_range, max_range : float, metres (0.3, 200).
    range_at_10 : float, metres, maximum range on a 10 % remission target (50).
    range_noise : float, metres, standard deviation of the gaussian range noise (0.04).
    quantization : float, metres, range quantization step (0.04); 0 disables it.
    dropout : float in [0, 1), probability that a return is lost at random (0.01).
    grazing_limit : float, degrees; returns with an incidence angle beyond it are lost (85); 90 disables it.
    max_echoes : int in 1..3, returns per beam at most (3).
    echo_gap : float, metres, minimum separation of two echoes of a beam (0.5): closer ones merge.
    sweep : float or None, seconds a sweep lasts; None means ``fov / 360 / rate`` (24.4 ms).
    odom_noise : float, odometry translation error per metre travelled (0.01, i.e. 1 %).
    odom_yaw_noise : float, odometry yaw error in radians per metre travelled (0.001).
    odom_turn_noise : float, odometry yaw error in radians per radian turned (0): the error of a logged
        robot's odometry that grows with rotation as well as distance.
    odom_scale : float > -1, odometry scale bias (0): every increment's translation times ``1 + odom_scale``.
    odom_slip : float >= 0, slip while turning (0): an increment's yaw comes out short by ``odom_slip``
        times the yaw turned, and it skids sideways by ``odom_slip`` times the distance times the yaw.
    odom_tail : float in [0, 1), probability of a heavy-tailed increment (0): its errors are drawn
        ``odom_tail_scale`` times wider (a gaussian scale mixture).
    odom_tail_scale : float >= 1, how much wider a heavy-tailed increment's errors are (8).
    max_speed : float or None, m/s, the platform's maximum speed (its motion prior); None: the car prior.
    exact : bool, switch off range noise, quantization and all dropouts.
    """

    rate: float = 12.5
    fov_left: float = 50.0
    fov_right: float = -60.0
    resolution: float = 0.25
    focused: bool = False
    min_range: float = 0.3
    max_range: float = 200.0
    range_at_10: float = 50.0
    range_noise: float = 0.04
    quantization: float = 0.04
    dropout: float = 0.01
    grazing_limit: float = 85.0
    max_echoes: int = 3
    echo_gap: float = 0.5
    sweep: float | None = None
    odom_noise: float = 0.01
    odom_yaw_noise: float = 0.001
    odom_turn_noise: float = 0.0
    odom_scale: float = 0.0
    odom_slip: float = 0.0
    odom_tail: float = 0.0
    odom_tail_scale: float = 8.0
    max_speed: float | None = None
    exact: bool = False

    # ------------------------------------------------------------------------------------ derived

    @property
    def period(self) -> float:
        """Seconds between frames."""
        return 1.0 / self.rate

    @property
    def sweep_duration(self) -> float:
        """Seconds from the first to the last beam of a sweep."""
        if self.sweep is not None:
            return float(self.sweep)
        return self.period * (self.fov_left - self.fov_right) / 360.0

    @property
    def effective(self) -> LuxConfig:
        """The settings actually used: with ``exact`` every sensor noise source is off."""
        if not self.exact:
            return self
        return replace(self, range_noise=0.0, quantization=0.0, dropout=0.0, grazing_limit=90.0)

    def max_range_for(self, reflectivity):
        """Reflectivity-limited maximum range (metres) for remission ``reflectivity`` (scalar or array)."""
        r = self.range_at_10 * np.sqrt(np.asarray(reflectivity, dtype=np.float64) / 0.1)
        return np.minimum(self.max_range, r)

    def beam_count(self) -> float:
        """Beams of one sweep, B (a float: ``inf`` for a resolution too fine to count)."""
        if self.focused:
            return float(len(self.beam_angles()))
        return math.floor((self.fov_left - self.fov_right) / self.resolution + 0.5) + 1.0

    def beam_angles(self) -> np.ndarray:
        """Beam angles (B,) in radians in the sensor frame, in scan order (left edge to right edge)."""
        left, right = self.fov_left, self.fov_right
        if not self.focused:
            n = int(round((left - right) / self.resolution))
            deg = left - self.resolution * np.arange(n + 1)
        else:
            # the Lux focused pattern; edges of the zones in degrees off the centre line
            zones = [(-10.0, 10.0, 0.125), (10.0, 30.0, 0.25), (-30.0, -10.0, 0.25)]
            deg_list = [left]
            a = left
            while a > right + 1e-9:
                step = 0.5
                for lo, hi, s in zones:
                    if lo < a - 1e-9 and a <= hi + 1e-9:
                        step = s
                a = max(right, a - step)
                deg_list.append(a)
            deg = np.array(deg_list)
        return np.deg2rad(deg)

    def beam_times(self) -> np.ndarray:
        """Beam time offsets (B,) in seconds from the frame's reference time, same order as the angles."""
        deg = np.rad2deg(self.beam_angles())
        span = self.fov_left - self.fov_right
        return self.sweep_duration * (self.fov_left - deg) / span

    # --------------------------------------------------------------------------------- validation

    @classmethod
    def from_dict(cls, d: dict | None, source: str = "sensor", path: str = "sensor") -> LuxConfig:
        """Validate a YAML ``sensor:`` block and build the config.

        Parameters
        ----------
        d : mapping of setting name to value (the ``sensor:`` block), or None for the defaults.
            Rig keys (``mounts``) are accepted and left to :func:`scenes.rig.Rig.from_dict`.
        source : the file name to put in error messages.
        path : the key path of the block in that file (``sensor``; ``sequences[0].sensor`` in a spec).

        Raises
        ------
        SceneError
            naming the file, the key ``sensor.<key>`` and the bad value; an unknown key lists the valid ones.
        """
        if d is None:
            return cls()
        if not isinstance(d, dict):
            raise key_error(source, path, d, "must be a mapping")
        kwargs = {key: value for key, value in check_keys(d, source, path).items() if key not in RIG_KEYS}
        cfg = cls(**kwargs)
        if not cfg.fov_left > cfg.fov_right:
            problem = f"must be > fov_right ({cfg.fov_right})"
            raise key_error(source, f"{path}.fov_left", cfg.fov_left, problem)
        if cfg.fov_left - cfg.fov_right > 360.0:
            raise key_error(source, f"{path}.fov_left", cfg.fov_left, "field of view must be <= 360 degrees")
        if not cfg.max_range > cfg.min_range:
            problem = f"must be > min_range ({cfg.min_range})"
            raise key_error(source, f"{path}.max_range", cfg.max_range, problem)
        if cfg.sweep is not None and cfg.sweep > cfg.period:
            problem = f"must be <= the period 1/rate ({cfg.period})"
            raise key_error(source, f"{path}.sweep", cfg.sweep, problem)
        if cfg.beam_count() > MAX_BEAMS_PER_SENSOR:
            problem = (
                f"gives {cfg.beam_count():.3g} beams a sweep over {cfg.fov_left - cfg.fov_right:g} degrees; "
                f"at most {MAX_BEAMS_PER_SENSOR} beams a sensor (a resolution >= "
                f"{(cfg.fov_left - cfg.fov_right) / (MAX_BEAMS_PER_SENSOR - 1):.3g} degrees)"
            )
            raise key_error(source, f"{path}.resolution", cfg.resolution, problem)
        return cfg


def check_returns_per_frame(cfg: LuxConfig, sensors: int, source: str, path: str = "sensor") -> None:
    """Refuse a rig of ``sensors`` sensors of ``cfg`` whose frame could hold more than
    :data:`MAX_RETURNS_PER_FRAME` returns (beams x sensors x ``max_echoes``), before anything is allocated.

    Raises
    ------
    SceneError
        Naming the file, the sensor block, the count and the bound.
    """
    n = cfg.beam_count() * sensors * cfg.max_echoes
    if n > MAX_RETURNS_PER_FRAME:
        problem = (
            f"{cfg.beam_count():.0f} beams x {sensors} sensors x {cfg.max_echoes} echoes give up to {n:.0f} "
            f"returns a frame; at most {MAX_RETURNS_PER_FRAME} returns a frame"
        )
        raise key_error(source, path, f"{sensors} sensors", problem)


def sensor_keys() -> tuple[str, ...]:
    """Every key a ``sensor:`` block may hold: the settings of :class:`LuxConfig` and the rig keys."""
    return tuple(sorted([*(f.name for f in fields(LuxConfig)), *RIG_KEYS]))


def check_keys(d: dict, source: str, path: str = "sensor", valid=None) -> dict:
    """Check the keys and values of a (partial) ``sensor:`` block one by one (no cross-key checks).

    ``valid`` restricts the keys allowed (default :func:`sensor_keys`). Returns the block with numbers as
    floats; rig keys (``mounts``) are passed through unchecked. An unknown key's error suggests the
    nearest valid one.
    """
    valid = tuple(valid) if valid is not None else sensor_keys()
    out = {}
    for key, value in d.items():
        if key not in valid:
            close = difflib.get_close_matches(str(key), valid, n=1)
            hint = f"did you mean {close[0]!r}? " if close else ""
            problem = f"unknown key ({hint}valid keys: {', '.join(valid)})"
            raise key_error(source, f"{path}.{key}", key, problem)
        out[key] = value if key in RIG_KEYS else _check(source, f"{path}.{key}", key, value)
    return out


_BOOL = ("focused", "exact")
_POSITIVE = ("rate", "resolution", "max_range", "range_at_10", "max_speed")
_NON_NEGATIVE = (
    "min_range",
    "range_noise",
    "quantization",
    "echo_gap",
    "odom_noise",
    "odom_yaw_noise",
    "odom_turn_noise",
    "odom_slip",
)


def _check(source: str, path: str, key: str, value):
    if key in _BOOL:
        if not isinstance(value, bool):
            raise key_error(source, path, value, "must be true or false")
        return value
    if key == "max_echoes":
        if isinstance(value, bool) or not isinstance(value, int) or not 1 <= value <= 3:
            raise key_error(source, path, value, "must be an integer from 1 to 3")
        return value
    if key in ("sweep", "max_speed") and value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise key_error(source, path, value, "must be a finite number")
    value = float(value)
    if key in _POSITIVE and not value > 0:
        raise key_error(source, path, value, "must be > 0")
    if key in _NON_NEGATIVE and value < 0:
        raise key_error(source, path, value, "must be >= 0")
    if key == "odom_scale" and not value > -1.0:
        raise key_error(source, path, value, "must be > -1")
    if key == "odom_tail_scale" and not value >= 1.0:
        raise key_error(source, path, value, "must be >= 1")
    if key in ("dropout", "odom_tail") and not 0.0 <= value < 1.0:
        raise key_error(source, path, value, "must be in [0, 1)")
    if key == "grazing_limit" and not 0.0 < value <= 90.0:
        raise key_error(source, path, value, "must be in (0, 90] degrees")
    if key == "sweep" and value < 0:
        raise key_error(source, path, value, "must be >= 0")
    if key in ("fov_left", "fov_right") and not -180.0 <= value <= 180.0:
        raise key_error(source, path, value, "must be in [-180, 180] degrees")
    return _check_bound(source, path, key, value)


def _check_bound(source: str, path: str, key: str, value: float) -> float:
    """Refuse a speed or range beyond slamfd's physical bounds (:mod:`slamfd.core.bounds`)."""
    if key == "max_speed" and value > MAX_SPEED:
        raise key_error(source, path, value, f"must be <= {MAX_SPEED:g} m/s (slamfd's bound on speed)")
    if key in ("max_range", "min_range", "range_at_10") and value > MAX_COORDINATE:
        raise key_error(source, path, value, f"must be <= {MAX_COORDINATE:g} m (slamfd's bound on lengths)")
    return value
