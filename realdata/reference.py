"""A reference of scan-matching failure of another kind: a correlative (grid-search) scan-to-map matcher.

The real-log label (:mod:`realdata.labels`) and the registration descriptors
(:mod:`detector.registration`) both run small-gicp. A detector that reads the descriptors is then judged
by a label made with the same matcher, and can agree with it for that reason alone. This module is a
second reference that shares no matcher and no code path with either: a *likelihood-field* matcher in
the manner of Olson's correlative scan matching, an exhaustive search over a lattice of poses (x, y, yaw)
scored against a Gaussian-blurred distance field of the local map, in numpy and scipy only.

For every frame k > 0 of a log (:func:`correlative_reference`):

1. **Map.** The previous scans placed at their corrected poses, in the frame of pose k-1, back over
   ``map_distance`` metres of travel (at most ``map_frames`` scans), the way :mod:`realdata.labels`
   builds it. Its **likelihood field** (:func:`likelihood_field`): on a grid of ``resolution`` cells, the
   distance d from each cell to the nearest map point (``scipy.ndimage.distance_transform_edt``), and
   ``exp(-d^2 / (2 sigma_hit^2))``.
2. **Search.** The score of a pose is the mean field value under the scan's points placed at it. On a
   lattice whose translation step is the grid cell, the translations of one yaw are integer shifts of one
   set of cell indices, so a whole (x, y) plane of scores is one gather (:func:`score_volume`). A search
   box's best lattice pose is refined by a parabola through its neighbours on each axis.
3. **The odometry's uncertainty.** One standard deviation per axis for the step: ``a * travel + b``
   metres in x and y, ``c + d * |turn|`` radians in yaw (:attr:`CorrelativeConfig.odom_sigma`); the
   search box of a start reaches ``window`` of them either way.
4. **The solution and the starts.** The *solution* is the best pose of the box centred on the corrected
   relative pose. ``starts`` further boxes are centred on draws from the odometry's uncertainty about the
   corrected pose (each axis within ``start_sigmas`` standard deviations, so the solution lies inside
   every box). A start *returns* when its box's best pose lies within the tolerance of the solution.
5. **Verdict.** A frame is a failure when fewer than ``min_returned`` of the starts return (the scan does
   not pin the pose down within the odometry's uncertainty: a corridor, a repeated structure, too little
   overlap), or when the solution disagrees with the corrected pose beyond the tolerance (the corrected
   pose and the scan do not agree). The tolerance is above the reference's noise: per axis, the larger of
   a floor (``tolerance``) and ``noise_factor`` times the log's robust spread (1.4826 times the median
   absolute deviation) of the solution's offset from the corrected pose.

What it shares with the real label: the corrected poses, as the reference and to place the map. What it
does not: small-gicp, voxel maps, normals, the odometry prior of the log (the starts are seeded draws, so
the verdict does not depend on how the log recorded its odometry), and every line of code.

Deterministic: the starts come from ``numpy.random.default_rng(seed)``, drawn for every frame in order.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np
from numba import njit

from slamfd.core.errors import InputError
from slamfd.core.poses import relative, transform, wrap


@dataclass(frozen=True)
class CorrelativeConfig:
    """Settings of the correlative reference. Lengths in metres, angles in radians.

    Parameters
    ----------
    resolution : float, default 0.05
        Grid cell of the likelihood field, and the translation step of the search lattice.
    yaw_step : float, default 1 degree
        Yaw step of the search lattice.
    sigma_hit : float, default 0.1
        Standard deviation of the likelihood field's Gaussian about the map points.
    max_points : int, default 240
        At most this many scan points score a pose (every n-th return, in scan order).
    odom_sigma : tuple (a, b, c, d), default (0.1, 0.05, 0.04, 0.08)
        The odometry's standard deviation for a step: ``a * travel + b`` m in x and y,
        ``c + d * |turn|`` rad in yaw. Intel's odometry errs by a median 5 cm and 2.6 degrees a step, at a
        median 0.67 m and 21.8 degrees a step: about one standard deviation of this model.
    window : float, default 3.0
        A search box reaches this many standard deviations either way of its centre.
    start_sigmas : float, default 2.0
        The starts lie within this many standard deviations of the corrected pose, per axis.
    starts : int, default 6
        Starts drawn per frame.
    min_returned : float, default 0.75
        A frame fails when fewer than this share of its starts return to the solution.
    tolerance : tuple (m, rad), default (0.15, 1.5 degrees)
        The floor of the tolerance of a return and of the agreement with the corrected pose.
    noise_factor : float, default 3.0
        The tolerance is at least this many times the log's robust spread of the solution's offset.
    map_distance, map_frames : float, int, default 3.0, 10
        The local map: the previous scans back over this much travel, at most this many.
    seed : int, default 0
        Seed of the starts.
    """

    resolution: float = 0.05
    yaw_step: float = math.radians(1.0)
    sigma_hit: float = 0.1
    max_points: int = 240
    odom_sigma: tuple = (0.1, 0.05, 0.04, 0.08)
    window: float = 3.0
    start_sigmas: float = 2.0
    starts: int = 6
    min_returned: float = 0.75
    tolerance: tuple = (0.15, math.radians(1.5))
    noise_factor: float = 3.0
    map_distance: float = 3.0
    map_frames: int = 10
    seed: int = 0

    def __post_init__(self):
        for name in ("resolution", "yaw_step", "sigma_hit", "window", "noise_factor", "map_distance"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise InputError(f"correlative reference: {name} must be a number > 0, but was {v!r}")
        if not 0 < self.start_sigmas <= self.window:
            raise InputError(
                f"correlative reference: start_sigmas must be in (0, window={self.window}], "
                f"but was {self.start_sigmas!r}"
            )
        if int(self.starts) < 1 or int(self.max_points) < 3 or int(self.map_frames) < 1:
            raise InputError("correlative reference: starts >= 1, max_points >= 3 and map_frames >= 1")
        if len(self.odom_sigma) != 4 or min(self.odom_sigma) < 0:
            raise InputError(
                f"correlative reference: odom_sigma must be 4 numbers >= 0, but was {self.odom_sigma!r}"
            )

    def sigma(self, delta) -> np.ndarray:
        """The odometry's standard deviation (3,) (m, m, rad) for the step ``delta`` (x, y, yaw)."""
        a, b, c, d = self.odom_sigma
        s_xy = a * math.hypot(delta[0], delta[1]) + b
        return np.array([s_xy, s_xy, c + d * abs(float(wrap(delta[2])))])

    def to_dict(self) -> dict:
        """The settings as a plain dict (tuples as lists), for YAML."""
        d = asdict(self)
        d["odom_sigma"], d["tolerance"] = list(self.odom_sigma), list(self.tolerance)
        return d


@dataclass(frozen=True)
class Field:
    """A likelihood field: ``values`` (W, H) float64 on cells of ``resolution`` metres, cell (i, j) centred
    at ``origin + (i + 0.5, j + 0.5) * resolution``; the border cells are 0 (outside the map)."""

    values: np.ndarray
    origin: np.ndarray
    resolution: float


@njit(cache=True)
def _splat(values, pts, origin, res, sigma, reach):
    """values[i, j] = max over the points within ``reach`` of exp(-d^2 / (2 sigma^2)), d the distance from
    the cell centre to the point (the likelihood of the nearest point, cut at ``reach``)."""
    W, H = values.shape
    r = int(np.ceil(reach / res))
    inv = 0.5 / (sigma * sigma)
    for n in range(pts.shape[0]):
        px, py = pts[n, 0], pts[n, 1]
        ci = int(np.floor((px - origin[0]) / res))
        cj = int(np.floor((py - origin[1]) / res))
        for i in range(max(ci - r, 1), min(ci + r + 1, W - 1)):
            dx = origin[0] + (i + 0.5) * res - px
            for j in range(max(cj - r, 1), min(cj + r + 1, H - 1)):
                dy = origin[1] + (j + 0.5) * res - py
                d2 = dx * dx + dy * dy
                if d2 <= reach * reach:
                    v = np.exp(-d2 * inv)
                    if v > values[i, j]:
                        values[i, j] = v


def likelihood_field(map_xy, resolution: float, sigma_hit: float, reach: float | None = None) -> Field:
    """The likelihood field of the map points ``map_xy`` (N, 2), metres: at every cell centre,
    ``exp(-d^2 / (2 sigma_hit^2))`` with d the distance to the nearest map point, 0 beyond ``reach``
    (default 4 sigma_hit), over the points' bounding box grown by ``reach`` and a border cell."""
    pts = np.asarray(map_xy, dtype=np.float64).reshape(-1, 2)
    pts = np.ascontiguousarray(pts[np.isfinite(pts).all(axis=1)])
    if len(pts) == 0:
        raise InputError("likelihood field: the map has no points")
    reach = 4.0 * sigma_hit if reach is None else float(reach)
    lo = pts.min(axis=0) - reach - 2 * resolution
    size = np.ceil((pts.max(axis=0) + reach + 2 * resolution - lo) / resolution).astype(int) + 1
    values = np.zeros((int(size[0]), int(size[1])))
    _splat(values, pts, lo, float(resolution), float(sigma_hit), reach)
    return Field(values, lo, float(resolution))


@njit(cache=True)
def _volume(values, q, cx, cy, yaws, hx, hy, origin, res, out):
    W, H = values.shape
    N = q.shape[0]
    bx = np.empty(N, np.int64)
    by = np.empty(N, np.int64)
    for k in range(yaws.shape[0]):
        c, s = np.cos(yaws[k]), np.sin(yaws[k])
        for n in range(N):
            px = c * q[n, 0] - s * q[n, 1] + cx
            py = s * q[n, 0] + c * q[n, 1] + cy
            bx[n] = int(np.floor((px - origin[0]) / res))
            by[n] = int(np.floor((py - origin[1]) / res))
        for i in range(-hx, hx + 1):
            for j in range(-hy, hy + 1):
                acc = 0.0
                for n in range(N):
                    gi = min(max(bx[n] + i, 0), W - 1)
                    gj = min(max(by[n] + j, 0), H - 1)
                    acc += values[gi, gj]
                out[k, i + hx, j + hy] = acc / N


def score_volume(field: Field, scan_xy, center, half_cells: tuple, yaws) -> np.ndarray:
    """Scores (Y, 2 hx + 1, 2 hy + 1) of the poses ``center + (i, j) * resolution`` in x and y (i in
    -hx..hx, j in -hy..hy) at each yaw of ``yaws`` (absolute, radians): the mean field value under the scan
    points ``scan_xy`` (N, 2), robot frame, placed at the pose. A point off the grid scores 0.

    On a lattice whose step is the grid cell, the translations of one yaw shift the points' cells by whole
    cells, so each point's cell is computed once per yaw."""
    q = np.ascontiguousarray(np.asarray(scan_xy, dtype=np.float64).reshape(-1, 2))
    hx, hy = int(half_cells[0]), int(half_cells[1])
    yaws = np.ascontiguousarray(np.asarray(yaws, dtype=np.float64).reshape(-1))
    out = np.zeros((len(yaws), 2 * hx + 1, 2 * hy + 1))
    if len(q):
        c = np.asarray(center, dtype=np.float64)
        _volume(field.values, q, float(c[0]), float(c[1]), yaws, hx, hy, field.origin, field.resolution, out)
    return out


def _parabola(lo: float, mid: float, hi: float) -> float:
    """Offset in (-0.5, 0.5) steps of the vertex of the parabola through three equally spaced values."""
    den = lo - 2.0 * mid + hi
    if den >= 0 or not np.isfinite(den):
        return 0.0
    return float(np.clip(0.5 * (lo - hi) / den, -0.5, 0.5))


@dataclass(frozen=True)
class Volume:
    """Scores of a lattice of poses about ``center`` (3,): ``scores[k, i, j]`` is the pose
    ``center + ((i - hx) * res, (j - hy) * res, (k - hyaw) * yaw_step)``."""

    scores: np.ndarray
    center: np.ndarray
    res: float
    yaw_step: float

    @property
    def half(self) -> np.ndarray:
        """Half sizes in lattice steps (yaw, x, y)."""
        return (np.array(self.scores.shape) - 1) // 2

    def best(self, center, half) -> tuple[np.ndarray, float]:
        """The best pose (3,) of the box ``center +- half`` (3,) (m, m, rad), clipped to the lattice,
        refined by a parabola on each axis, and its score."""
        steps = np.array([self.yaw_step, self.res, self.res])
        off = np.asarray(center, dtype=np.float64)[[2, 0, 1]] - self.center[[2, 0, 1]]
        off[0] = float(wrap(off[0]))
        h = self.half
        mid = np.rint(off / steps).astype(int) + h
        span = np.ceil(np.asarray(half, dtype=np.float64)[[2, 0, 1]] / steps).astype(int)
        lo = np.clip(mid - span, 0, np.array(self.scores.shape) - 1)
        hi = np.clip(mid + span + 1, 1, np.array(self.scores.shape))
        sub = self.scores[lo[0] : hi[0], lo[1] : hi[1], lo[2] : hi[2]]
        idx = np.array(np.unravel_index(int(np.argmax(sub)), sub.shape)) + lo
        score = float(self.scores[tuple(idx)])
        frac = np.zeros(3)
        for axis in range(3):
            if lo[axis] < idx[axis] < hi[axis] - 1:
                vals = []
                for s in (-1, 0, 1):
                    j = idx.copy()
                    j[axis] += s
                    vals.append(self.scores[tuple(j)])
                frac[axis] = _parabola(*vals)
        d = (idx - h + frac) * steps
        pose = np.array([self.center[0] + d[1], self.center[1] + d[2], float(wrap(self.center[2] + d[0]))])
        return pose, score


def search(field: Field, scan_xy, center, half, yaw_step: float) -> Volume:
    """The scores of every lattice pose within ``center +- half`` (3,) (m, m, rad)."""
    res = field.resolution
    hc = (int(math.ceil(half[0] / res)), int(math.ceil(half[1] / res)))
    ny = int(math.ceil(half[2] / yaw_step))
    yaws = center[2] + yaw_step * np.arange(-ny, ny + 1)
    vol = score_volume(field, scan_xy, center, hc, yaws)
    return Volume(vol, np.asarray(center, dtype=np.float64).copy(), res, float(yaw_step))


def match(field: Field, scan_xy, center, half, config: CorrelativeConfig) -> tuple[np.ndarray, float]:
    """The best pose (3,) within ``center +- half`` (3,) (m, m, rad) and its score, by exhaustive search."""
    vol = search(field, scan_xy, center, half, config.yaw_step)
    return vol.best(center, half)


def _subsample(xy: np.ndarray, n: int) -> np.ndarray:
    xy = xy[np.isfinite(xy).all(axis=1)]
    if len(xy) <= n:
        return xy
    return xy[np.linspace(0, len(xy) - 1, n).round().astype(int)]


@dataclass(frozen=True)
class Reference:
    """The correlative reference of a log, every array (F,) float64 except ``failure`` (F,) bool.

    Attributes
    ----------
    returned : share of the starts whose best pose lies within the tolerance of the solution (NaN: frame 0,
        or a scan or map of fewer than 3 points).
    offset_xy, offset_yaw : the solution's offset from the corrected relative pose (m, rad, absolute).
    score : the solution's score (mean field value of the scan's points, in [0, 1]).
    failure : the verdict (module docstring, step 5); False where ``returned`` is NaN.
    tolerance : (2,) the tolerance used (m, rad): the floor, or above the log's noise.
    """

    returned: np.ndarray
    offset_xy: np.ndarray
    offset_yaw: np.ndarray
    score: np.ndarray
    failure: np.ndarray
    tolerance: np.ndarray


def robust_spread(v) -> float:
    """1.4826 times the median absolute deviation of the finite values of ``v`` (0 when there are none)."""
    v = np.asarray(v, dtype=np.float64)
    v = v[np.isfinite(v)]
    if len(v) == 0:
        return 0.0
    return float(1.4826 * np.median(np.abs(v - np.median(v))))


def correlative_reference(scans, poses, config: CorrelativeConfig | None = None, progress=None) -> Reference:
    """The correlative reference of scan-matching failure of every frame of a log (module docstring).

    Parameters
    ----------
    scans : list of F arrays (N_k, 2), metres, each scan in its robot frame.
    poses : array (F, 3), the corrected poses (world frame).
    config : :class:`CorrelativeConfig`.
    progress : optional callable ``(k)`` told after each frame.
    """
    cfg = config or CorrelativeConfig()
    poses = np.asarray(poses, dtype=np.float64).reshape(-1, 3)
    F = len(scans)
    if len(poses) != F:
        raise InputError(f"{F} scans need {F} corrected poses, but there were {len(poses)}")
    rng = np.random.default_rng(cfg.seed)
    returned = np.full(F, np.nan)
    sol = np.full((F, 3), np.nan)
    deltas = np.full((F, 3), np.nan)
    ends = np.full((F, int(cfg.starts), 3), np.nan)
    score = np.full(F, np.nan)
    steps = np.r_[0.0, np.hypot(*np.diff(poses[:, :2], axis=0).T)]
    path = np.cumsum(steps)
    pts = [_subsample(np.asarray(s, dtype=np.float64).reshape(-1, 2), int(cfg.max_points)) for s in scans]
    for k in range(1, F):
        delta = relative(poses[k - 1], poses[k])
        sigma = cfg.sigma(delta)
        draws = rng.uniform(-cfg.start_sigmas, cfg.start_sigmas, (int(cfg.starts), 3)) * sigma
        first = k - 1
        while first > 0 and k - first < cfg.map_frames and path[k - 1] - path[first - 1] <= cfg.map_distance:
            first -= 1
        map_xy = np.concatenate(
            [transform(relative(poses[k - 1], poses[j]), pts[j]) for j in range(first, k) if len(pts[j])]
            or [np.zeros((0, 2))]
        )
        if len(pts[k]) < 3 or len(map_xy) < 3:
            if progress:
                progress(k)
            continue
        half = cfg.window * sigma
        field = likelihood_field(map_xy, cfg.resolution, cfg.sigma_hit)
        deltas[k] = delta
        # one lattice covers the solution's box and every start's
        vol = search(field, pts[k], delta, half + cfg.start_sigmas * sigma, cfg.yaw_step)
        sol[k], score[k] = vol.best(delta, half)
        for s in range(int(cfg.starts)):
            ends[k, s] = vol.best(delta + draws[s], half)[0]
        if progress:
            progress(k)
    off = sol - deltas
    off_xy, off_yaw = np.hypot(off[:, 0], off[:, 1]), np.abs(wrap(off[:, 2]))
    tol = np.array(
        [
            max(cfg.tolerance[0], cfg.noise_factor * robust_spread(off_xy)),
            max(cfg.tolerance[1], cfg.noise_factor * robust_spread(off_yaw)),
        ]
    )
    d = ends - sol[:, None, :]
    back = (np.hypot(d[..., 0], d[..., 1]) <= tol[0]) & (np.abs(wrap(d[..., 2])) <= tol[1])
    ok = np.isfinite(sol).all(axis=1)
    returned[ok] = back[ok].mean(axis=1)
    failure = ok & ((returned < cfg.min_returned) | (off_xy > tol[0]) | (off_yaw > tol[1]))
    return Reference(returned, off_xy, off_yaw, score, failure, tol)
