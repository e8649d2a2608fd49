"""The simulator API: drive the scene's trajectory and render every frame of the five-Lux rig.

``simulate(scene, seed=0, frames=None, start=0)`` yields :class:`Frame` objects.

Randomness: frame ``k`` draws only from its own generator,
``numpy.random.Generator(PCG64(SeedSequence([seed, k])))``: first the three odometry noise draws of the
increment from frame ``k - 1`` to ``k``, then one integer that seeds the compiled ray caster's stream for
the sensor noise and the volume draws (see :mod:`simulator.raycast`). So a frame depends on
``(seed, k)`` alone, and ``simulate(scene, seed, start=k, frames=m)`` gives exactly the same frames as the
same part of a full run (the odometry at ``start`` is rebuilt by summing the earlier increments, each from
its own frame's generator, which is cheap).

Odometry: ``odom[0]`` is the true pose at ``t = 0``; then each increment (the true motion from frame
``k - 1`` to ``k`` in the vehicle frame of ``k - 1``) gets a gaussian error of standard deviation
``odom_noise * d`` along x and y and ``odom_yaw_noise * d`` on the yaw, where ``d`` is the distance
travelled, and is composed onto the previous odometry pose.
"""

from __future__ import annotations

import math
import weakref
from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np

from scenes.model import Scene

from .raycast import beam_rays, cast_frame, scene_index
from .rig import Rig
from .sensor import LuxConfig


@dataclass(frozen=True, eq=False)
class Frame:
    """One frame of the rig: every return of every sensor for one sweep.

    Per-return arrays (N,) are ordered by sensor, then beam, then echo.

    Attributes
    ----------
    index : int, frame number ``k``.
    t : float, reference time ``k / rate`` (s); every sensor's sweep starts then.
    pose : (3,) true vehicle pose (x, y, yaw) at ``t``, world frame.
    odom : (3,) odometry pose at ``t``, world frame.
    xy : (N, 2) float64, metres, vehicle frame at ``t``, as the sensor reports it: each range is placed with
        the mount pose only, so the vehicle motion during the sweep shows as distortion.
    range : (N,) metres as measured (with noise and quantization).
    angle : (N,) beam angle in its sensor's frame, radians.
    sensor : (N,) int8 index into the rig.
    beam : (N,) int16 beam index within the sensor's sweep.
    echo : (N,) int8, 0 = first (nearest) echo of the beam.
    stamp : (N,) float64 absolute time of the beam, seconds.
    object : (N,) int32 object id (see :mod:`scenes.model`); ground truth.
    kind : (N,) int16 kind code (see :mod:`scenes.kinds`); ground truth.
    normal : (N, 2) true unit surface normal, vehicle frame at ``t``, toward the sensor; NaN for volumes.
    incidence : (N,) radians between the beam and the normal; NaN for volumes.
    """

    index: int
    t: float
    pose: np.ndarray
    odom: np.ndarray
    xy: np.ndarray
    range: np.ndarray
    angle: np.ndarray
    sensor: np.ndarray
    beam: np.ndarray
    echo: np.ndarray
    stamp: np.ndarray
    object: np.ndarray
    kind: np.ndarray
    normal: np.ndarray
    incidence: np.ndarray

    @property
    def n(self) -> int:
        """Number of returns."""
        return len(self.range)


#: scene -> {(seed, rate, odometry noises): (k, odometry pose of frame k)}, see Simulator.odometry_before
_ODOM_MEMO: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def frame_rng(seed: int, k: int) -> np.random.Generator:
    """The generator of frame ``k`` of a run with ``seed``: depends on (seed, k) only."""
    return np.random.Generator(np.random.PCG64(np.random.SeedSequence([int(seed), int(k)])))


def _compose(a, b):
    """Pose composition a (+) b of two (x, y, yaw) tuples of floats."""
    c, s = math.cos(a[2]), math.sin(a[2])
    yaw = a[2] + b[2]
    yaw = math.atan2(math.sin(yaw), math.cos(yaw))
    return (a[0] + c * b[0] - s * b[1], a[1] + s * b[0] + c * b[1], yaw)


def _relative(a, b):
    """The pose of b in the frame of a: a^-1 (+) b."""
    c, s = math.cos(a[2]), math.sin(a[2])
    ex, ey = b[0] - a[0], b[1] - a[1]
    dyaw = b[2] - a[2]
    return (c * ex + s * ey, -s * ex + c * ey, math.atan2(math.sin(dyaw), math.cos(dyaw)))


class Simulator:
    """A scene with its sensor settings, rig and ray-caster tables, ready to render frames.

    Parameters
    ----------
    scene : the scene.
    config : sensor settings; default ``LuxConfig.from_dict(scene.sensor)``.
    rig : the rig; default ``Rig.from_dict(scene.sensor)`` (the five-sensor rig unless ``mounts`` is set).

    Raises
    ------
    SceneError
        if the scene's ``sensor`` block is not valid.
    """

    def __init__(self, scene: Scene, config: LuxConfig | None = None, rig: Rig | None = None):
        source = scene.name or "scene"
        self.scene = scene
        self.config = config if config is not None else LuxConfig.from_dict(scene.sensor, source)
        self.rig = rig if rig is not None else Rig.from_dict(scene.sensor, source)
        cfg = self.config.effective
        self.sweep = float(cfg.sweep_duration)
        self.angles = cfg.beam_angles()
        times = cfg.beam_times()
        self.frac = times / self.sweep if self.sweep > 0 else np.zeros_like(times)
        m = self.rig.mounts
        a = m[:, 2:3] + self.angles[None, :]
        self.vcos = np.ascontiguousarray(np.cos(a))
        self.vsin = np.ascontiguousarray(np.sin(a))
        index = scene_index(scene)
        self.index = index
        rmax = cfg.max_range_for(index.object_reflectivity) if len(index.object_reflectivity) else np.zeros(1)
        self.object_rmax = np.ascontiguousarray(rmax, dtype=np.float64).reshape(-1)
        reach = float(self.object_rmax.max()) if len(self.object_rmax) else 0.0
        self.params = np.array(
            [
                cfg.min_range, cfg.range_noise, cfg.quantization, cfg.dropout,
                math.cos(math.radians(cfg.grazing_limit)) if cfg.grazing_limit < 90.0 else -1.0,
                cfg.max_echoes, cfg.echo_gap, reach, cfg.max_range, 0.0 if cfg.focused else 1.0,
            ],
            dtype=np.float64,
        )
        self._tables = (
            m, self.vcos, self.vsin, self.angles, self.frac, self.params,
            index.seg, index.seg_object, index.seg_facing, index.circle, index.circle_object,
            index.grid, index.cell_start, index.cell_items,
            index.vseg, index.vol_start, index.vol_bbox, index.vol_density, index.vol_object,
            index.box, index.box_object, index.disc, index.disc_object,
            index.object_kind, self.object_rmax,
        )

    @property
    def period(self) -> float:
        return self.config.period

    def pose(self, t: float) -> np.ndarray:
        """True vehicle pose (3,) at time ``t``."""
        return np.asarray(self.scene.trajectory.pose_at(t), dtype=np.float64)

    def rays(self, k: int):
        """World-frame rays of frame ``k``: origins and unit directions ``ox, oy, dx, dy`` (S, B) and the
        beam times (B,) in seconds."""
        t0 = k * self.period
        p0, p1 = self.pose(t0), self.pose(t0 + self.sweep)
        ox, oy, dx, dy = beam_rays(p0, p1, self.rig.mounts, self.vcos, self.vsin, self.frac)
        return ox, oy, dx, dy, t0 + self.frac * self.sweep

    def odometry_increment(self, k: int, rng: np.random.Generator, poses=None) -> tuple:
        """Noisy odometry increment from frame ``k - 1`` to ``k``; draws 3 normals from ``rng``.

        ``poses`` optionally gives the true poses of frames ``k - 1`` and ``k`` (to save recomputing them).
        """
        z = rng.standard_normal(3)
        if k == 0:
            return (0.0, 0.0, 0.0)
        per = self.period
        a, b = poses if poses is not None else (self.pose((k - 1) * per), self.pose(k * per))
        rel = _relative(a, b)
        d = math.hypot(rel[0], rel[1])
        cfg = self.config
        return (
            rel[0] + cfg.odom_noise * d * z[0],
            rel[1] + cfg.odom_noise * d * z[1],
            rel[2] + cfg.odom_yaw_noise * d * z[2],
        )

    def _odom_key(self, seed: int) -> tuple:
        cfg = self.config
        return (int(seed), cfg.rate, cfg.odom_noise, cfg.odom_yaw_noise)

    def odometry_before(self, seed: int, start: int) -> tuple:
        """The odometry pose of frame ``start - 1`` (the true start pose for ``start == 0``).

        It sums the increments of frames 1 .. start - 1, each drawn from its own frame's generator. The
        last odometry pose computed for this scene and seed is remembered (per scene object), so shards
        of one sequence rendered one after the other in a process do not sum from frame 1 again.
        """
        odom = tuple(self.pose(0.0))
        first = 1
        memo = _ODOM_MEMO.get(self.scene, {}).get(self._odom_key(seed))
        if memo is not None and memo[0] <= start - 1:
            first, odom = memo[0] + 1, memo[1]
        per = self.period
        prev = self.pose((first - 1) * per)
        for k in range(first, start):
            pose = self.pose(k * per)
            odom = _compose(odom, self.odometry_increment(k, frame_rng(seed, k), (prev, pose)))
            prev = pose
        return odom

    def _remember(self, seed: int, k: int, odom: tuple) -> None:
        try:
            _ODOM_MEMO.setdefault(self.scene, {})[self._odom_key(seed)] = (k, odom)
        except TypeError:  # pragma: no cover - a scene that cannot be weakly referenced
            pass

    def render(self, k: int, rng: np.random.Generator, odom, pose=None) -> Frame:
        """Render frame ``k`` with its generator ``rng`` (odometry draws already taken).

        ``pose`` optionally gives the true pose at ``k / rate`` (to save recomputing it).
        """
        t0 = k * self.period
        p0 = self.pose(t0) if pose is None else pose
        p1 = self.pose(t0 + self.sweep) if self.sweep > 0 else p0
        out = cast_frame(p0, p1, t0, self.sweep, *self._tables, int(rng.integers(0, 2**63 - 1)))
        xy, rng_, ang, sen, beam, echo, stamp, obj, kind, normal, inc = out
        np.arccos(inc, out=inc)
        return Frame(
            index=k, t=t0, pose=p0, odom=np.array(odom, dtype=np.float64), xy=xy, range=rng_, angle=ang,
            sensor=sen, beam=beam, echo=echo, stamp=stamp, object=obj, kind=kind, normal=normal,
            incidence=inc,
        )

    def frames(self, seed: int = 0, frames: int | None = None, start: int = 0) -> Iterator[Frame]:
        """Frames ``start .. start + frames - 1`` (default: to the trajectory's frame count), as an iterator.

        Raises
        ------
        ValueError
            (at the call) if ``seed``, ``frames`` or ``start`` is not an integer >= 0.
        """
        seed = _check_int("seed", seed)
        start = _check_int("start", start)
        stop = self.scene.trajectory.frames if frames is None else start + _check_int("frames", frames)
        return self._frames(seed, start, stop)

    def _frames(self, seed: int, start: int, stop: int) -> Iterator[Frame]:
        if start >= stop:
            return
        odom = self.odometry_before(seed, start)
        per = self.period
        prev = self.pose((start - 1) * per) if start > 0 else None
        for k in range(start, stop):
            rng = frame_rng(seed, k)
            pose = self.pose(k * per)
            odom = _compose(odom, self.odometry_increment(k, rng, (prev, pose)))
            self._remember(seed, k, odom)
            yield self.render(k, rng, odom, pose)
            prev = pose


def _check_int(name: str, value) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 0:
        raise ValueError(f"{name} must be an integer >= 0, but was {value!r}")
    return int(value)


def simulate(scene: Scene, seed: int = 0, frames: int | None = None, start: int = 0) -> Iterator[Frame]:
    """Render the scene's trajectory through the five-Lux rig, one :class:`Frame` at a time.

    Parameters
    ----------
    scene : the scene (its ``sensor`` block sets the sensor, rig and odometry settings).
    seed : int >= 0; frame ``k`` depends on (seed, k) only.
    frames : number of frames to yield; default the trajectory's ``frames`` minus ``start``.
    start : first frame index.

    Yields
    ------
    Frame
        frames ``start``, ``start + 1``, ... at times ``k / rate``.
    """
    return Simulator(scene).frames(seed=seed, frames=frames, start=start)
