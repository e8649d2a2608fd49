"""The simulator API: drive the scene's trajectory and render every frame of the five-Lux rig.

``simulate(scene, seed=0, frames=None, start=0)`` yields :class:`Frame` objects.

Randomness: the run's key is ``numpy.random.SeedSequence(seed).generate_state(2, numpy.uint64)``, and
frame ``k`` draws only from its own splitmix64 stream, which starts at
:func:`simulator.raycast.frame_stream` ``(key, k)`` (a keyed hash of ``k``): first the three odometry
noise normals of the increment from frame ``k - 1`` to ``k`` (two polar-method pairs, the fourth normal
unused), then the compiled ray caster goes on along the same stream for the sensor noise and the volume
draws. So a frame depends on ``(seed, k)`` alone, and ``simulate(scene, seed, start=k, frames=m)`` gives
exactly the same frames as the same part of a full run (the odometry at ``start`` is rebuilt by composing
the earlier increments, each from its own frame's stream, in a compiled loop). A counter-based stream
per frame costs nothing to set up; a numpy Generator per frame cost ~8 us, 3 % of a frame.

The true poses of a block of frames are computed together (:func:`trajectory_poses`, vectorized), and so
are their odometry poses and stream counters (:func:`odometry_streams`).

Odometry: ``odom[0]`` is the true pose at ``t = 0``; then each increment (the true motion from frame
``k - 1`` to ``k`` in the vehicle frame of ``k - 1``) gets a gaussian error of standard deviation
``odom_noise * d`` along x and y and ``odom_yaw_noise * d + odom_turn_noise * |dyaw|`` on the yaw, where
``d`` is the distance travelled and ``dyaw`` the yaw turned (the yaw-per-radian term takes the fourth
normal of the two pairs, so it costs no draw), and is composed onto the previous odometry pose. The
systematic terms (:class:`scenes.sensor.LuxConfig`): the translation is scaled by ``1 + odom_scale``;
slip while turning shortens the yaw by ``odom_slip * dyaw`` and skids the increment sideways by
``odom_slip * d * dyaw``; with ``odom_tail`` > 0 (then only) one more pair is drawn per increment, and
where the normal cdf of its first is below ``odom_tail``, the increment's errors are ``odom_tail_scale``
times wider (heavy tails).
"""

from __future__ import annotations

import math
import os
import weakref
from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np
from numba import njit

from scenes.model import LineTrajectory, Scene, WaypointTrajectory, wrap_angle
from scenes.rig import Rig
from scenes.sensor import LuxConfig, check_returns_per_frame
from slamfd.core.errors import InputError, SceneError
from slamfd.core.jitcache import cache_keyed_to

from . import raycast
from .raycast import (
    CastParams,
    CastTables,
    _gauss2,
    beam_rays,
    cast_frame,
    frame_stream,
    scene_index,
)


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
    kind : (N,) int16 kind code (see :mod:`scenes.kinds`); ground truth. A return from a glass pane is of
        kind ``glass``; one from beyond a pane of kind ``glass-through`` (seen through it) or
        ``glass-phantom`` (a mirror phantom, on the beam's extension behind the pane), its ``object`` the
        one hit there (docs/scene-file.md#glass).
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


#: scene -> {(seed, rate, odometry noises): (k, odometry pose (3,) of frame k)}, see Simulator.odometry_before
_ODOM_MEMO: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()

#: frames planned together (poses, odometry, stream counters); small, so that a consumer that stops early
#: pays for little, large enough that the per-block numpy calls are amortized
BLOCK = 64


def frame_rng(seed: int, k: int) -> np.random.Generator:
    """A numpy Generator that depends on (seed, k) only, for :meth:`Simulator.render` (tests, experiments).

    :func:`simulate` itself does not use it: see the module docstring.
    """
    return np.random.Generator(np.random.PCG64(np.random.SeedSequence([int(seed), int(k)])))


def run_key(seed: int) -> np.ndarray:
    """The key (2,) uint64 of a run with ``seed``, from which every frame's random stream derives."""
    return np.random.SeedSequence(int(seed)).generate_state(2, np.uint64)


def trajectory_poses(trajectory, t) -> np.ndarray:
    """True vehicle poses (n, 3) at the times ``t`` (n,) seconds, world frame.

    Vectorized for :class:`LineTrajectory` and :class:`WaypointTrajectory`, with the same operations as
    their ``pose_at`` (so the same values, bit for bit: tested); any other trajectory goes through its
    ``pose_at`` one time at a time.
    """
    t = np.asarray(t, dtype=np.float64).reshape(-1)
    if type(trajectory) is LineTrajectory:
        x, y, yaw = trajectory.start
        d = trajectory.speed * t
        out = np.empty((len(t), 3))
        out[:, 0] = x + d * np.cos(yaw)
        out[:, 1] = y + d * np.sin(yaw)
        out[:, 2] = float(wrap_angle(yaw))
        return out
    if type(trajectory) is WaypointTrajectory:
        s = trajectory.speed * t
        p = trajectory.point_at_distance(s)
        a = trajectory.point_at_distance(s - trajectory.smoothing)
        b = trajectory.point_at_distance(s + trajectory.smoothing)
        out = np.empty((len(t), 3))
        out[:, :2] = p
        out[:, 2] = wrap_angle(np.arctan2(b[:, 1] - a[:, 1], b[:, 0] - a[:, 0]))
        return out
    return np.array([trajectory.pose_at(float(x)) for x in t], dtype=np.float64).reshape(-1, 3)


@cache_keyed_to(raycast)  # it inlines raycast's stream helpers (_gauss2, frame_stream)
@njit(cache=True)
def odometry_streams(key, k0, poses, odom, odom_noise, odom_yaw_noise, model=None):
    """Odometry poses and kernel stream counters of frames ``k0 .. k0 + n - 1``.

    Parameters
    ----------
    key : (2,) uint64, the run's key (:func:`run_key`).
    k0 : int, first frame.
    poses : (n + 1, 3) true poses (world frame) of frames ``k0 - 1 .. k0 + n - 1``; row 0 is unused
        when ``k0 == 0``.
    odom : (3,) odometry pose of frame ``k0 - 1`` (unused when ``k0 == 0``).
    odom_noise, odom_yaw_noise : the gaussian error per metre travelled of an increment along x and y
        (ratio) and on the yaw (rad/m).
    model : (5,) float64 or None: ``odom_turn_noise`` (rad/rad), ``odom_scale``, ``odom_slip``,
        ``odom_tail`` and ``odom_tail_scale`` (see the module docstring); None: all off.

    Returns
    -------
    odometry : (n, 3) odometry poses, world frame; frame 0's is its true pose, and each next one composes
        the true increment (vehicle frame of the previous frame) plus its noise onto the previous one.
    streams : (n,) int64, each frame's stream counter (uint64 bits) after its three odometry draws: the
        ``seed`` of :func:`cast_frame`.
    """
    n = poses.shape[0] - 1
    out = np.empty((n, 3))
    streams = np.empty(n, dtype=np.int64)
    turn_noise, scale, slip, tail, tail_scale = 0.0, 0.0, 0.0, 0.0, 1.0
    if model is not None:
        turn_noise, scale, slip, tail, tail_scale = model[0], model[1], model[2], model[3], model[4]
    x, y, yaw = odom[0], odom[1], odom[2]
    for i in range(n):
        k = k0 + i
        rs = frame_stream(key[0], key[1], k)
        rs, z0, z1 = _gauss2(rs)
        rs, z2, z3 = _gauss2(rs)
        wide = 1.0
        if tail > 0.0:  # one more pair; the normal cdf of its first is a uniform in (0, 1)
            rs, z4, _ = _gauss2(rs)
            if 0.5 * math.erfc(-z4 / math.sqrt(2.0)) < tail:
                wide = tail_scale
        streams[i] = np.int64(rs)
        b = poses[i + 1]
        if k == 0:
            x, y, yaw = b[0], b[1], b[2]
        else:
            a = poses[i]
            c = math.cos(a[2])
            s = math.sin(a[2])
            ex = b[0] - a[0]
            ey = b[1] - a[1]
            dyaw = b[2] - a[2]
            rx = c * ex + s * ey
            ry = -s * ex + c * ey
            ryaw = math.atan2(math.sin(dyaw), math.cos(dyaw))
            d = math.hypot(rx, ry)
            ix = rx * (1.0 + scale) + wide * odom_noise * d * z0
            iy = ry * (1.0 + scale) - slip * d * ryaw + wide * odom_noise * d * z1
            iyaw = ryaw * (1.0 - slip) + wide * (odom_yaw_noise * d * z2 + turn_noise * abs(ryaw) * z3)
            c = math.cos(yaw)
            s = math.sin(yaw)
            x, y = x + c * ix - s * iy, y + s * ix + c * iy
            yaw = yaw + iyaw
            yaw = math.atan2(math.sin(yaw), math.cos(yaw))
        out[i, 0] = x
        out[i, 1] = y
        out[i, 2] = yaw
    return out, streams


def odometry_model(config) -> np.ndarray | None:
    """The ``model`` argument of :func:`odometry_streams` for a :class:`scenes.sensor.LuxConfig`: (5,)
    float64 ``odom_turn_noise, odom_scale, odom_slip, odom_tail, odom_tail_scale``, or None when all of the
    first four are 0 (the plain model, the same draws and arrays as before they existed)."""
    model = np.array(
        [
            getattr(config, "odom_turn_noise", 0.0),
            getattr(config, "odom_scale", 0.0),
            getattr(config, "odom_slip", 0.0),
            getattr(config, "odom_tail", 0.0),
            getattr(config, "odom_tail_scale", 1.0),
        ],
        dtype=np.float64,
    )
    return None if not model[:4].any() else model


def _kernel_model(config) -> np.ndarray:
    """:func:`odometry_model` as :func:`odometry_streams` gets it: the plain model as the array of every
    term off (the same draws and arrays as None), so that the kernel has one signature, one compile (a
    fresh writable array: a read-only one is another numba type)."""
    model = odometry_model(config)
    return np.array([0.0, 0.0, 0.0, 0.0, 1.0]) if model is None else model


def _make_frame(k, t, pose, odom, out) -> Frame:
    """A :class:`Frame` from the kernel's output tuple, without the frozen dataclass's per-field
    ``object.__setattr__`` (a fifth of the Python time of a frame)."""
    f = object.__new__(Frame)
    d = f.__dict__
    d["index"] = k
    d["t"] = t
    d["pose"] = pose
    d["odom"] = odom
    (
        d["xy"],
        d["range"],
        d["angle"],
        d["sensor"],
        d["beam"],
        d["echo"],
        d["stamp"],
        d["object"],
        d["kind"],
        d["normal"],
        d["incidence"],
    ) = out
    return f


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
        source = scene.source or scene.name or "scene"
        self.scene = scene
        self.config = config if config is not None else LuxConfig.from_dict(scene.sensor, source)
        self.rig = rig if rig is not None else Rig.from_dict(scene.sensor, source)
        check_returns_per_frame(self.config, self.rig.n, source)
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
        self.params = CastParams(
            min_range=cfg.min_range,
            range_noise=cfg.range_noise,
            quantization=cfg.quantization,
            dropout=cfg.dropout,
            cos_grazing_limit=math.cos(math.radians(cfg.grazing_limit)) if cfg.grazing_limit < 90.0 else -1.0,
            max_echoes=cfg.max_echoes,
            echo_gap=cfg.echo_gap,
            reach=reach,
            max_range=cfg.max_range,
            uniform_fan=0.0 if cfg.focused else 1.0,
        ).array()
        # cast_frame's arrays by name (it takes them positionally: ``*self._tables``, in CastTables' order)
        self._tables = CastTables(
            mounts=m,
            vcos=self.vcos,
            vsin=self.vsin,
            beam_angle=self.angles,
            frac=self.frac,
            params=self.params,
            seg=index.seg,
            seg_object=index.seg_object,
            seg_facing=index.seg_facing,
            circle=index.circle,
            circle_object=index.circle_object,
            grid=index.grid,
            cell_start=index.cell_start,
            cell_items=index.cell_items,
            vseg=index.vseg,
            vol_start=index.vol_start,
            vol_bbox=index.vol_bbox,
            vol_density=index.vol_density,
            vol_object=index.vol_object,
            box=index.box,
            box_object=index.box_object,
            disc=index.disc,
            disc_object=index.disc_object,
            object_kind=index.object_kind,
            object_rmax=self.object_rmax,
            object_glass=index.object_glass,
            glass=index.glass,
        )
        self._keys: dict[int, np.ndarray] = {}

    @property
    def period(self) -> float:
        """Scan period (s)."""
        return self.config.period

    def pose(self, t: float) -> np.ndarray:
        """True vehicle pose (3,) at time ``t``."""
        return np.asarray(self.scene.trajectory.pose_at(t), dtype=np.float64)

    def poses(self, t) -> np.ndarray:
        """True vehicle poses (n, 3) at the times ``t`` (n,); see :func:`trajectory_poses`."""
        return trajectory_poses(self.scene.trajectory, t)

    def rays(self, k: int):
        """World-frame rays of frame ``k``: origins and unit directions ``ox, oy, dx, dy`` (S, B) and the
        beam times (B,) in seconds."""
        t0 = k * self.period
        p0, p1 = self.pose(t0), self.pose(t0 + self.sweep)
        ox, oy, dx, dy = beam_rays(p0, p1, self.rig.mounts, self.vcos, self.vsin, self.frac)
        return ox, oy, dx, dy, t0 + self.frac * self.sweep

    def _key(self, seed: int) -> np.ndarray:
        key = self._keys.get(seed)
        if key is None:
            key = self._keys[seed] = run_key(seed)
        return key

    def plan(self, seed: int, k0: int, k1: int, odom=None):
        """True poses, odometry poses and kernel stream counters of frames ``k0 .. k1 - 1``.

        ``odom`` is the odometry pose (3,) of frame ``k0 - 1`` (default: :meth:`odometry_before`).
        Returns ``pose`` (n, 3) at ``k / rate``, ``odometry`` (n, 3) and ``streams`` (n,) int64 (see
        :func:`odometry_streams`).
        """
        if odom is None:
            odom = self.odometry_before(seed, k0)
        t = np.arange(max(k0 - 1, 0), k1) * self.period
        poses = self.poses(t)
        if k0 == 0:  # row 0 stands for frame -1: unused
            poses = np.vstack([poses[:1], poses])
        cfg = self.config
        odometry, streams = odometry_streams(
            self._key(seed),
            k0,
            poses,
            np.asarray(odom, dtype=np.float64),
            cfg.odom_noise,
            cfg.odom_yaw_noise,
            _kernel_model(cfg),
        )
        return poses[1:], odometry, streams

    def _odom_key(self, seed: int) -> tuple:
        cfg = self.config
        model = odometry_model(cfg)
        return (
            int(seed),
            cfg.rate,
            cfg.odom_noise,
            cfg.odom_yaw_noise,
            None if model is None else tuple(model),
        )

    def odometry_before(self, seed: int, start: int) -> tuple:
        """The odometry pose (x, y, yaw) of frame ``start - 1`` (the true start pose for ``start == 0``).

        It composes the increments of frames 1 .. start - 1, each drawn from its own frame's stream. The
        last odometry pose computed for this scene and seed is remembered (per scene object), so shards
        of one sequence rendered one after the other in a process do not start from frame 0 again.
        """
        odom = tuple(self.pose(0.0))
        first = 0
        memo = _ODOM_MEMO.get(self.scene, {}).get(self._odom_key(seed))
        if memo is not None and memo[0] <= start - 1:
            first, odom = memo[0] + 1, memo[1]
        for a in range(first, start, BLOCK):
            b = min(start, a + BLOCK)
            odom = tuple(self.plan(seed, a, b, odom)[1][-1])
            self._remember(seed, b - 1, odom)
        return odom

    def _remember(self, seed: int, k: int, odom) -> None:
        try:
            _ODOM_MEMO.setdefault(self.scene, {})[self._odom_key(seed)] = (k, odom)
        except TypeError:  # pragma: no cover - a scene that cannot be weakly referenced
            pass

    def render(self, k: int, rng: np.random.Generator, odom, pose=None) -> Frame:
        """Render frame ``k`` with one integer drawn from ``rng`` as the kernel's stream counter.

        ``odom`` is stored as the frame's odometry pose; ``pose`` optionally gives the true pose at
        ``k / rate`` (to save recomputing it). :meth:`frames` renders a run's frames.
        """
        t0 = k * self.period
        p0 = self.pose(t0) if pose is None else pose
        p1 = self.pose(t0 + self.sweep) if self.sweep > 0 else p0
        out = cast_frame(p0, p1, t0, self.sweep, *self._tables, int(rng.integers(0, 2**63 - 1)))
        return _make_frame(k, t0, p0, np.array(odom, dtype=np.float64), out)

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
        self.check_route(start, stop)
        return self._frames(seed, start, stop)

    @property
    def route_frames(self) -> int | None:
        """How many frames lie on the trajectory at this sensor's rate (a waypoint route ends at its last
        waypoint), or None for a line, which has no end."""
        return self.scene.trajectory.route_frames(self.period)

    def check_route(self, start: int, stop: int) -> None:
        """Refuse frames ``start .. stop - 1`` when some lie past the end of a waypoint route.

        Raises
        ------
        SceneError
            naming the scene, the frames asked for and how many the route holds.
        """
        have = self.route_frames
        if have is not None and stop > have:
            traj = self.scene.trajectory
            where = self.scene.source or self.scene.name
            raise SceneError(
                f"{where}: frame {stop - 1} is past the end of the waypoint route"
                f" ({traj.length:.1f} m at {traj.speed:g} m/s, one frame every "
                f"{self.period:g} s: frames 0 to {have - 1})"
            )

    def _frames(self, seed: int, start: int, stop: int) -> Iterator[Frame]:
        if start >= stop:
            return
        odom = self.odometry_before(seed, start)
        per, sweep, tables = self.period, self.sweep, self._tables
        for a in range(start, stop, BLOCK):
            b = min(stop, a + BLOCK)
            pose0, odometry, streams = self.plan(seed, a, b, odom)
            odom = tuple(odometry[-1])  # a copy: the frames' arrays are the caller's to modify
            self._remember(seed, b - 1, odom)
            pose1 = self.poses(np.arange(a, b) * per + sweep) if sweep > 0 else pose0
            for i in range(b - a):
                k = a + i
                t0 = k * per
                p0 = pose0[i]
                out = cast_frame(p0, pose1[i], t0, sweep, *tables, streams[i])
                yield _make_frame(k, t0, p0, odometry[i], out)

    def preroll(self, seed: int, n: int) -> Iterator[Frame]:
        """Frames ``-n .. -1``: the route as driven before frame 0, at times ``k / rate < 0``.

        A labeler needs them to give frame 0 a local map (what a SLAM that had been running would hold).
        Each draws from its own stream (the keyed hash of its negative frame number), so frames ``0, 1,
        ...`` are exactly those of :meth:`frames`; their odometry is their true pose. The trajectory is
        extended backwards along its first segment.
        """
        seed, n = _check_int("seed", seed), _check_int("n", n)
        if n == 0:
            return
        key = self._key(seed)
        per, sweep, tables = self.period, self.sweep, self._tables
        ks = np.arange(-n, 0)
        pose0 = self.poses(ks * per)
        pose1 = self.poses(ks * per + sweep) if sweep > 0 else pose0
        for i, k in enumerate(ks):
            stream = np.array([frame_stream(key[0], key[1], np.int64(k))], dtype=np.uint64).view(np.int64)[0]
            out = cast_frame(pose0[i], pose1[i], k * per, sweep, *tables, stream)
            yield _make_frame(int(k), k * per, pose0[i], pose0[i].copy(), out)


def _check_int(name: str, value) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 0:
        raise InputError(f"{name} must be an integer >= 0, but was {value!r}")
    return int(value)


def simulate(
    scene: Scene | str | os.PathLike, seed: int = 0, frames: int | None = None, start: int = 0
) -> Iterator[Frame]:
    """Render the scene's trajectory through the five-Lux rig, one :class:`Frame` at a time.

    Parameters
    ----------
    scene : the scene (its ``sensor`` block sets the sensor, rig and odometry settings); or a family or
        circuit name (``"tunnel"``: ``make_scene(name, seed=seed)``), or the path of a scene YAML file.
    seed : int >= 0; frame ``k`` depends on (seed, k) only.
    frames : number of frames to yield; default the trajectory's ``frames`` minus ``start``.
    start : first frame index.

    Yields
    ------
    Frame
        frames ``start``, ``start + 1``, ... at times ``k / rate``.
    """
    if isinstance(scene, (str, os.PathLike)):
        from scenes import make_scene

        scene = make_scene(os.fspath(scene), seed=_check_int("seed", seed))
    elif not isinstance(scene, Scene):
        raise TypeError(
            f"simulate() takes a Scene, a family name or a scene file path, not {type(scene).__name__}"
        )
    return Simulator(scene).frames(seed=seed, frames=frames, start=start)
