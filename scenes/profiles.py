"""Named sensor profiles and platform motion priors for dataset specs: the one home of their values.

A sequence of a dataset spec (:mod:`simulator.spec`) may carry, for any scene family or scene file, one
of (the sequences of one dataset must share one rig, its ``/sensors``: a spec mixing rigs is refused)::

    - {scene: parallel-walls, frames: 50, sensor: sick-lms}                        # a profile
    - {scene: tunnel, frames: 50, sensor: {profile: hokuyo-utm, range_noise: 0.05}}  # profile + overrides
    - {scene: urban, frames: 50, sensor: {range_noise: 0.02}}                       # settings only
    - {scene: corridor, frames: 50, sensor: sick-lms, platform: indoor-robot}       # a motion prior
    - {scene: tunnel, frames: 50, platform: {max_speed: 20.0, odom_noise: 0.02}}

``sensor:`` takes the keys of a scene's ``sensor:`` block (:class:`scenes.sensor.LuxConfig` and
``mounts``, validated the same way) and optionally ``profile``. A profile sets the rig and every sensor
setting it lists; the other settings keep the Lux defaults. With a profile the scene file's own
``sensor:`` block is replaced; without one, the settings are merged over it (for a family, over the
defaults). ``platform:`` takes a platform name or ``{profile: NAME, ...}`` and the keys ``max_speed``
(m/s), ``odom_noise`` (translation error per metre) and ``odom_yaw_noise`` (rad per metre); it is merged
last. A declared ``max_speed`` makes the ``ambiguity`` label signal search the prior window
``max_speed / rate`` (one scan period); without it the window stays the car prior ``V_MAX * FRAME_DT``
(2.89 m) and the odometry noise the Lux defaults, so a sequence without ``sensor:`` or ``platform:``
gives exactly the arrays it gave before.

Sensor profiles (values not listed are the Lux defaults of :class:`~scenes.sensor.LuxConfig`):

=============  ===========================  =============================  ============================
setting        ``lux`` (default)            ``sick-lms``                   ``hokuyo-utm``
=============  ===========================  =============================  ============================
rig (mounts)   five Lux (:mod:`.rig`)       one, ``[0.2, 0, 0]``           one, ``[0.2, 0, 0]``
fov            +50 .. -60 deg (110)         +90 .. -90 deg (180)           +135 .. -135 deg (270)
resolution     0.25 deg (441 beams each)    1 deg (181 beams)              0.25 deg (1081 beams)
rate           12.5 Hz                      75 Hz                          40 Hz
sweep          period * fov / 360           period * fov / 360 (6.7 ms)    period * fov / 360 (18.8 ms)
min_range      0.3 m                        0.01 m                         0.1 m
max_range      200 m                        80 m                           30 m
range_at_10    50 m                         30 m                           10 m
range_noise    0.04 m                       0.01 m                         0.03 m
quantization   0.04 m                       0.01 m                         0.001 m
dropout        0.01                         0                              0
max_echoes     3                            1                              1
=============  ===========================  =============================  ============================

- ``sick-lms``: a SICK LMS 200/291-style scanner in its 180 degree, 1 degree, centimetre mode (the mode
  of the classic indoor logs, whose readings stop at about 80 m), 30 m on a 10 % target; its mirror turns
  at 75 Hz. Classic logs record fewer scans (about 5 Hz over a serial line): override ``rate: 5`` (the
  sweep stays ``1/rate * 180 / 360`` unless ``sweep`` is set; the motion distortion then grows with it).
- ``hokuyo-utm``: a Hokuyo UTM-30LX-style scanner: 270 degrees at 0.25 degree, 25 ms a scan, 0.1-30 m
  (30 m on white paper, about 90 % remission, hence 10 m on a 10 % target), about 0.03 m noise,
  millimetre output.
- ``sick-lms`` keeps its data-sheet noise; the range noise and dropouts fitted to real indoor logs
  (3.9-39 mm and 0-0.05 %, :data:`FITTED_INDOOR`) are what the random indoor world draws from.
- Both sit at the robot's front, 0.2 m ahead of the vehicle-frame origin (the wheel axle of a robot, the
  rear axle of the family scenes' car), looking forward; override ``mounts`` to move them. The vehicle
  body is not an occluder. Their grazing limit is the Lux one (85 degrees).

Platforms (motion priors):

================  ===================  ==============  ===================
platform          max_speed (m/s)      odom_noise      odom_yaw_noise
================  ===================  ==============  ===================
``car``           36.1 (130 km/h)      0.01 (1 %)      0.001 rad/m
``indoor-robot``  1.5                  0.05 (5 %)      0.02 rad/m
================  ===================  ==============  ===================

``car`` is the default prior declared explicitly (the window is then ``max_speed / rate``: the same
2.89 m at 12.5 Hz, but it follows the rate). ``indoor-robot`` is a differential-drive robot's (the
default ``max_speed`` of :mod:`realdata.labels`). A platform whose ``max_speed`` is below the scene's
speed gets a window that the truth lies outside; the truth is always a candidate of the ambiguity
search, so the signal then only says how unique the scan is within that window.
"""

from __future__ import annotations

import difflib

from slamfd.core.errors import SceneError, SpecError, short_repr

from .sensor import LuxConfig, check_keys

#: The named sensor profiles: a complete ``sensor:`` block each (the rig and the settings it changes).
PROFILES: dict[str, dict] = {
    "lux": {},
    "sick-lms": {
        "mounts": [[0.2, 0.0, 0.0]],
        "fov_left": 90.0,
        "fov_right": -90.0,
        "resolution": 1.0,
        "rate": 75.0,
        "min_range": 0.01,
        "max_range": 80.0,
        "range_at_10": 30.0,
        "range_noise": 0.01,
        "quantization": 0.01,
        "dropout": 0.0,
        "max_echoes": 1,
    },
    "hokuyo-utm": {
        "mounts": [[0.2, 0.0, 0.0]],
        "fov_left": 135.0,
        "fov_right": -135.0,
        "resolution": 0.25,
        "rate": 40.0,
        "min_range": 0.1,
        "max_range": 30.0,
        "range_at_10": 10.0,
        "range_noise": 0.03,
        "quantization": 0.001,
        "dropout": 0.0,
        "max_echoes": 1,
    },
}


def _fitted_indoor() -> dict:
    """The table ``scenes/data/fitted_noise.yaml``: range noise and dropouts fitted to real indoor scans
    (:mod:`realdata.noisefit`; ``slamfd fit-noise LOGS --out`` recomputes it)."""
    from importlib import resources

    import yaml

    text = resources.files("scenes").joinpath("data/fitted_noise.yaml").read_text()
    return yaml.safe_load(text)


#: Range noise (m) and dropout ranges fitted to the scans of real indoor logs (SICK LMS-style scanners):
#: ``{"range_noise": (low, high), "dropout": (low, high)}``, the span of the per-log fits in
#: ``scenes/data/fitted_noise.yaml`` (its ``logs`` hold each log's numbers). The ``random-world``
#: family's indoor variant draws its sensor noise and dropouts within them.
FITTED_INDOOR: dict[str, tuple[float, float]] = {
    key: (float(lo), float(hi)) for key, (lo, hi) in _fitted_indoor()["ranges"].items()
}

#: The keys of a ``platform:`` block (its motion prior).
PLATFORM_KEYS = (
    "max_speed",
    "odom_noise",
    "odom_yaw_noise",
    "odom_turn_noise",
    "odom_scale",
    "odom_slip",
    "odom_tail",
    "odom_tail_scale",
)

#: The named platforms: their motion priors.
PLATFORMS: dict[str, dict] = {
    "car": {"max_speed": 130.0 / 3.6, "odom_noise": 0.01, "odom_yaw_noise": 0.001},
    "indoor-robot": {"max_speed": 1.5, "odom_noise": 0.05, "odom_yaw_noise": 0.02, "odom_turn_noise": 0.05},
}


def _err(source: str, path: str, value, problem: str) -> SpecError:
    return SpecError(f"{source}: {path}: {problem}, but was {short_repr(value)}")


def _named(table: dict, name, source: str, path: str, what: str) -> dict:
    if not isinstance(name, str) or name not in table:
        close = difflib.get_close_matches(str(name), list(table), n=1)
        hint = f"did you mean {close[0]!r}? " if close else ""
        raise _err(source, path, name, f"unknown {what} ({hint}valid: {', '.join(table)})")
    return dict(table[name])


def _split(value, table: dict, source: str, path: str, what: str) -> tuple[dict | None, dict]:
    """``(profile block or None, overrides)`` of a ``NAME`` or ``{profile: NAME, ...}`` or mapping value."""
    if isinstance(value, str):
        return _named(table, value, source, path, what), {}
    if not isinstance(value, dict):
        raise _err(source, path, value, f"must be a {what} name ({', '.join(table)}) or a mapping")
    overrides = dict(value)
    if "profile" not in overrides:
        return None, overrides
    return _named(table, overrides.pop("profile"), source, f"{path}.profile", what), overrides


def _scene_error(fn, *args):
    """Call ``fn``; a SceneError (from the sensor's validation) becomes the spec's SpecError."""
    try:
        return fn(*args)
    except SceneError as err:
        raise SpecError(str(err)) from None


def sequence_sensor(sensor, platform, base: dict | None, source: str, path: str) -> dict:
    """The ``sensor:`` block a sequence is simulated with, validated.

    Parameters
    ----------
    sensor : the sequence's ``sensor:`` value (None, a profile name or a mapping, see the module doc).
    platform : the sequence's ``platform:`` value (None, a platform name or a mapping).
    base : the scene's own ``sensor:`` block (a scene file's; empty for a family).
    source : the spec file, for messages.
    path : the sequence's key path (``sequences[2]``).

    Returns
    -------
    dict : the block (``base`` itself when both values are None).

    Raises
    ------
    SpecError
        One line naming the spec file, the key path (``sequences[2].sensor.fov_left``) and the value; an
        unknown profile, platform or key suggests the nearest valid one.
    """
    base = dict(base or {})
    if sensor is None and platform is None:
        return base
    block = base
    if sensor is not None:
        spath = f"{path}.sensor"
        profile, overrides = _split(sensor, PROFILES, source, spath, "sensor profile")
        overrides = _scene_error(check_keys, overrides, source, spath)
        block = {**(base if profile is None else profile), **overrides}
    if platform is not None:
        ppath = f"{path}.platform"
        prior, overrides = _split(platform, PLATFORMS, source, ppath, "platform")
        overrides = _scene_error(check_keys, overrides, source, ppath, PLATFORM_KEYS)
        block = {**block, **(prior or {}), **overrides}
    _check_block(block, source, f"{path}.sensor")
    return block


def _check_block(block: dict, source: str, path: str) -> None:
    from .rig import Rig

    _scene_error(LuxConfig.from_dict, block, source, path)
    _scene_error(Rig.from_dict, block, source, path)
