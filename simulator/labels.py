"""Objective frame labels from ground truth (docs/labels.md): label signals, the label rule, the labeler.

Three signals are computed for every frame t; the frame is a SLAM failure (-1) when ANY of them exceeds its
threshold in the :class:`LabelRule`, and favorable (+1) otherwise.

1. ``crb`` (:func:`crb_sigmas`): local observability. The Fisher information of the frame's static returns
   about the vehicle pose, from the true surface normals (Censi 2007). Stored as the worst translational
   standard deviation ``crb_sigma_xy`` (metres) and the yaw standard deviation ``crb_sigma_yaw`` (radians) of
   its inverse, the Cramer-Rao bound.
2. ``ambiguity`` (:func:`ambiguity`): global uniqueness within the motion prior. The scan is scored against a
   likelihood field of the local map M_{t-1} at every displacement within the prior window; the signal is
   ``exp(-E / 10)`` where E, the evidence, is how many scan cells (0.3 m) the truth explains better than
   the best displacement FAR from it. About 1 means that some wrong displacement explains the scan as well
   as the truth. Returns seen at grazing incidence (beyond :data:`AMBIGUITY_MAX_INCIDENCE`) are not scored.
3. ``match`` (:func:`slam.match.register_clouds`): the error of small-gicp (VGICP on a Gaussian voxel
   map of M_{t-1}, at each voxel size of :data:`MATCH_VOXELS`, the better estimate) started from the
   odometry prior, as (translation m, rotation rad).

None of the three should move with the platform's speed for the same scene (docs/labels.md, "Speed"):
the map covers a distance, the grazing returns whose visibility hangs on the exact viewpoint are left out
of the ambiguity, and the matcher works at two voxel sizes (:data:`MATCH_VOXELS`). The kinematic window does
grow the reach of the ambiguity search with the speed (``window + v * DT``), by design.

The local map M_{t-1} (:class:`simulator.localmap.LocalMap`) holds ``MAP_FRAMES`` previous frames' returns
placed at their true poses, spread over ``MAP_SPACING`` m of travel each: a distance, so that the same
geometry inside the same prior window gets the same verdict at a robot's speed as at a car's.

The first frames of a sequence get their map from the route driven before frame 0 (the simulator's
pre-roll, :meth:`simulator.simulate.Simulator.preroll`), as a SLAM that had been running would have it.
A signal that cannot be measured (an empty map or scan) is NaN: "not available", it never fails the rule.
"""

from __future__ import annotations

import itertools
import math
import time
from collections.abc import Iterator
from functools import lru_cache

import numpy as np
from numba import njit

from scenes.families import FRAME_DT
from scenes.kinds import KIND_CODE, KINDS, STATIC_KINDS
from scenes.registry import V_MAX as _V_MAX
from slam.match import match_error, pose_error, prepare, register_clouds_at, relative
from slamfd.core.errors import InputError
from slamfd.core.labelrule import LabelRule, default_rule
from slamfd.core.observability import (
    SIGMA_CAP,
    bound_of,
    crb_covariance,
    crb_sigmas,
    fisher_information,
    sigmas_of,
)

from .localmap import MAP_FRAMES, MAP_SPACING, LocalMap, map_buffer

__all__ = [
    "AMBIGUITY_FAR",
    "AMBIGUITY_MAX_INCIDENCE",
    "AMBIGUITY_REFINE",
    "DT",
    "EVIDENCE_SCALE",
    "MAP_FRAMES",
    "MAP_SPACING",
    "MATCH_VOXELS",
    "PRIOR_WINDOW",
    "SIGMA_CAP",
    "V_MAX",
    "LabelRule",
    "ambiguity",
    "bound_of",
    "sigmas_of",
    "crb_covariance",
    "crb_sigmas",
    "fisher_information",
    "default_rule",
    "labeled_frames",
    "match_error",
    "prior_window",
    "static_mask",
]

# ------------------------------------------------------------------------------------------------- crb

_STATIC_CODE = np.zeros(len(KINDS), dtype=bool)
_STATIC_CODE[[KIND_CODE[k] for k in STATIC_KINDS]] = True


def static_mask(kind) -> np.ndarray:
    """Boolean mask (N,) of the returns whose ground-truth ``kind`` code is static geometry.

    Static means walls, buildings, poles, boulders, parked cars, guardrails, curbs and trees: not the
    stochastic volumes (vegetation, dust), not mobile objects, not "none".
    """
    kind = np.asarray(kind, dtype=np.int64)
    ok = (kind >= 0) & (kind < len(_STATIC_CODE))
    out = np.zeros(kind.shape, dtype=bool)
    out[ok] = _STATIC_CODE[kind[ok]]
    return out


# ------------------------------------------------------------------------------------------- ambiguity

#: Maximum vehicle speed of the motion prior, m/s (130 km/h), and the scan period, s (12.5 Hz). Their one
#: home is ``scenes``, whose Figure 1 semantic labels use the same prior window.
V_MAX = _V_MAX
DT = FRAME_DT
#: Radius of the motion-prior window, metres: how far the vehicle can move between two scans.
PRIOR_WINDOW = V_MAX * DT
#: A candidate displacement is "far from the truth" beyond this translation, metres: more than three
#: times the 15 cm match tolerance and wider than the likelihood field's basin (3 sigma).
AMBIGUITY_FAR = 0.5
#: Evidence (scan cells that contradict the best far displacement) at which ``ambiguity`` is 1/e.
EVIDENCE_SCALE = 10.0
#: Scan returns seen at an incidence beyond this (degrees, from the true normals) are left out of the
#: geometry reading's ``ambiguity``: whether a grazing return behind a row of occluders (rack uprights,
#: poles before a wall) shows up depends on the exact viewpoint, so the map explains it at the truth only
#: when one of its frames was taken from nearly the same place, that is at a short step (a slow
#: platform), and one pitch off when a map frame lies one pitch behind. Without the cut a rack aisle
#: read unique at 1 m/s and ambiguous at 12 m/s (docs/labels.md, "Speed").
AMBIGUITY_MAX_INCIDENCE = 75.0
#: Levels of the refinement of the best far candidate, each on a grid four times finer (3: down to
#: step / 64, 4 mm for the 0.25 m step), so that a shift by a repetition's exact pitch scores as well as
#: the truth, which is itself a candidate (one level, 6 cm, left the truth a few cells ahead).
AMBIGUITY_REFINE = 3
#: Voxel sizes (m) of the matcher behind the ``match`` label signal: small-gicp's Gaussian voxel map
#: (:func:`slam.match.register_clouds`) at each, the signal the better of the estimates (the smaller
#: error in Table IV tolerances). 2 m voxels mix an aisle's rack uprights with the back panels behind
#: them; a scan taken one long step away sees other parts of each voxel, and the matcher's minimum itself
#: moves by 10-20 cm (a warehouse aisle with 4.5 m between uprights: 0 % of frames over 15 cm at 1 m/s,
#: 31-42 % at 12 m/s; with 1 m voxels 4 % and 4 %). 1 m voxels alone hold too few points of sparse car
#: scenes (poles every 5.2 m: 13 % of frames over 15 cm, 0 % with 2 m): a scene is matchable when the
#: matcher registers it at either scale.
MATCH_VOXELS = (2.0, 1.0)
#: The tolerances (m, rad) that rank the estimates of the voxel sizes (the paper's Table IV).
_MATCH_SCALE = np.array([0.15, math.radians(1.0)])


@njit(cache=True)
def _likelihood_field(px, py, x0, y0, res, nx, ny, kernel, kr):
    """Max-of-gaussians field (uint8, 255 = 1) of map points on an (nx, ny) grid; each occupied cell is
    stamped once (only a kernel's centre is 255, so a cell already at 255 is occupied)."""
    grid = np.zeros((nx, ny), dtype=np.uint8)
    for k in range(px.shape[0]):
        i = int(math.floor((px[k] - x0) / res))
        j = int(math.floor((py[k] - y0) / res))
        if i < 0 or i >= nx or j < 0 or j >= ny or grid[i, j] == 255:
            continue
        j0, j1 = max(j - kr, 0), min(j + kr + 1, ny)
        for ii in range(max(i - kr, 0), min(i + kr + 1, nx)):
            di = ii - i + kr
            for jj in range(j0, j1):
                grid[ii, jj] = max(grid[ii, jj], kernel[di, jj - j + kr])
    return grid


@njit(cache=True)
def _likelihood_field_separable(px, py, x0, y0, res, nx, ny, lut, kr):
    """:func:`_likelihood_field` in two passes, for a kernel that is a non-increasing function ``lut`` of
    the squared cell distance ``di^2 + dj^2``: the field is ``lut`` of the smallest squared distance to an
    occupied cell in the (2 kr + 1)^2 square. Pass 1 stamps each occupied cell along x (``h``: the
    smallest ``di^2`` to an occupied cell of the same column), pass 2 stamps each cell that pass 1
    reached along y. A line of map cells along x (a roadside in the vehicle frame) costs about
    2 (2 kr + 1) per cell instead of (2 kr + 1)^2."""
    big = np.int16(32767)
    h = np.full((nx, ny), big, dtype=np.int16)
    reached = np.empty((px.shape[0] * (2 * kr + 1), 2), dtype=np.int64)
    m = 0
    for k in range(px.shape[0]):
        i = int(math.floor((px[k] - x0) / res))
        j = int(math.floor((py[k] - y0) / res))
        if i < 0 or i >= nx or j < 0 or j >= ny or h[i, j] == 0:
            continue
        for ii in range(max(i - kr, 0), min(i + kr + 1, nx)):
            d2 = (ii - i) * (ii - i)
            if h[ii, j] == big:
                reached[m, 0] = ii
                reached[m, 1] = j
                m += 1
            if d2 < h[ii, j]:
                h[ii, j] = d2
    grid = np.zeros((nx, ny), dtype=np.uint8)
    for r in range(m):
        ii, j = reached[r, 0], reached[r, 1]
        hv = h[ii, j]
        for jj in range(max(j - kr, 0), min(j + kr + 1, ny)):
            v = lut[hv + (jj - j) * (jj - j)]
            if v > grid[ii, jj]:
                grid[ii, jj] = v
    return grid


@lru_cache(maxsize=16)
def _distance_lut(kernel_bytes: bytes, kr: int):
    """The kernel (2 kr + 1, 2 kr + 1) uint8 as a table of the squared cell distance, or None when it is
    not a non-increasing function of it (then only stamping the whole kernel is exact)."""
    kv = np.frombuffer(kernel_bytes, dtype=np.uint8)
    di = np.arange(-kr, kr + 1)
    d2 = (di[:, None] ** 2 + di[None, :] ** 2).ravel()
    lut = np.zeros(2 * kr * kr + 1, dtype=np.uint8)
    lut[d2] = kv
    order = np.argsort(d2, kind="stable")
    monotone = bool(np.all(np.diff(kv[order].astype(np.int64)) <= 0))
    return lut if monotone and np.array_equal(lut[d2], kv) and 2 * kr * kr < 32767 else None


def _field(map_xy, x0, y0, res, nx, ny, kernel, kr):
    """The likelihood field of ``map_xy`` (see :func:`_likelihood_field`), by the two-pass
    :func:`_likelihood_field_separable` when the kernel allows it (it does for the default sigma and
    resolution), else by stamping the whole kernel. Both give the same field."""
    lut = _distance_lut(np.ascontiguousarray(kernel, dtype=np.uint8).tobytes(), int(kr))
    px, py = np.ascontiguousarray(map_xy[:, 0]), np.ascontiguousarray(map_xy[:, 1])
    if lut is not None:
        return _likelihood_field_separable(px, py, x0, y0, res, nx, ny, lut, kr)
    return _likelihood_field(px, py, x0, y0, res, nx, ny, kernel, kr)


@njit(cache=True)
def _scores_sorted(grid, x0, y0, res, sx, sy, cx, cy, cand):
    """Mean field value of the scan (sx, sy) at each candidate (dx, dy, dyaw) of ``cand`` (C, 3), sorted by
    dyaw: rotated by dyaw about (cx, cy), then shifted by (dx, dy). The scan is rotated once per yaw."""
    nx, ny = grid.shape
    n = sx.shape[0]
    out = np.zeros(cand.shape[0])
    gx = np.empty(n)
    gy = np.empty(n)
    last = np.inf
    for o in range(cand.shape[0]):
        if cand[o, 2] != last:
            last = cand[o, 2]
            c = math.cos(last)
            s = math.sin(last)
            for k in range(n):
                dx = sx[k] - cx
                dy = sy[k] - cy
                gx[k] = (cx + c * dx - s * dy - x0) / res
                gy[k] = (cy + s * dx + c * dy - y0) / res
        ox = cand[o, 0] / res
        oy = cand[o, 1] / res
        acc = 0.0
        for k in range(n):
            i = int(math.floor(gx[k] + ox))
            j = int(math.floor(gy[k] + oy))
            if i >= 0 and i < nx and j >= 0 and j < ny:
                acc += grid[i, j]
        out[o] = acc / (255.0 * n)
    return out


#: Candidate yaws are rounded to this (radians, 0.05 deg: 3.5 cm at 40 m) so that the scan is rotated
#: once per distinct yaw.
_YAW_QUANTUM = np.deg2rad(0.05)


def _scores(grid, x0, y0, res, sx, sy, cx, cy, cand):
    """:func:`_scores_sorted` for candidates in any order (yaws rounded to ``_YAW_QUANTUM``)."""
    cand = np.array(cand, dtype=np.float64)
    cand[:, 2] = np.round(cand[:, 2] / _YAW_QUANTUM) * _YAW_QUANTUM
    # contiguous: ambiguity's every-other-point views would compile _scores_sorted a second time (layout A)
    sx, sy = np.ascontiguousarray(sx), np.ascontiguousarray(sy)
    order = np.argsort(cand[:, 2], kind="stable")
    out = np.empty(len(cand))
    out[order] = _scores_sorted(grid, x0, y0, res, sx, sy, cx, cy, cand[order])
    return out


def _disc_offsets(radius: float, step: float) -> np.ndarray:
    m = int(math.floor(radius / step))
    g = np.arange(-m, m + 1) * step
    ox, oy = np.meshgrid(g, g, indexing="ij")
    off = np.c_[ox.ravel(), oy.ravel()]
    return off[np.hypot(off[:, 0], off[:, 1]) <= radius + 1e-9]


@njit(cache=True)
def _first_per_cell(kx, ky):
    """Indices (increasing) of the first point of each occupied cell (integer cell keys kx, ky (N,))."""
    n = kx.shape[0]
    x0, y0 = kx.min(), ky.min()
    nx, ny = kx.max() - x0 + 1, ky.max() - y0 + 1
    seen = np.zeros((nx, ny), dtype=np.uint8)
    out = np.empty(n, dtype=np.int64)
    m = 0
    for k in range(n):
        i, j = kx[k] - x0, ky[k] - y0
        if not seen[i, j]:
            seen[i, j] = 1
            out[m] = k
            m += 1
    return out[:m]


def _thin(xy: np.ndarray, voxel: float, max_points: int):
    """One point per ``voxel`` cell (the first in scan order), then every k-th to at most ``max_points``.

    Returns the thinned points and the number of occupied cells before the every-k-th step.
    """
    if voxel > 0 and len(xy):
        keys = np.floor(xy / voxel).astype(np.int64)
        span = keys.max(axis=0) - keys.min(axis=0) + 1
        if span[0] * span[1] <= 4_000_000:  # a dense occupancy grid (the scan's range is bounded)
            xy = xy[_first_per_cell(keys[:, 0].copy(), keys[:, 1].copy())]
        else:
            _, first = np.unique(keys[:, 0] * 2_000_003 + keys[:, 1], return_index=True)
            xy = xy[np.sort(first)]
    cells = len(xy)
    if len(xy) > max_points:
        xy = xy[:: int(math.ceil(len(xy) / max_points))]
    return xy, cells


@njit(cache=True)
def _best_far_peak(cube, far):
    """Flat index into ``cube`` (A, X, Y) of the best candidate among those where ``far`` (X, Y) is True
    that is a local maximum (>= its neighbours in the 3 x 3 x 3 cube around it; outside counts as
    -inf): the first such index in C order when several tie; -1 when there is none with a finite score."""
    A, X, Y = cube.shape
    best = -np.inf
    idx = -1
    for a in range(A):
        for i in range(X):
            for j in range(Y):
                v = cube[a, i, j]
                if not far[i, j] or not v > best:
                    continue
                ok = True
                for da in range(max(a - 1, 0), min(a + 2, A)):
                    for di in range(max(i - 1, 0), min(i + 2, X)):
                        for dj in range(max(j - 1, 0), min(j + 2, Y)):
                            if cube[da, di, dj] > v:
                                ok = False
                                break
                        if not ok:
                            break
                    if not ok:
                        break
                if ok:
                    best = v
                    idx = (a * X + i) * Y + j
    return idx


@lru_cache(maxsize=16)
def _disc_offsets_cached(radius: float, step: float) -> np.ndarray:
    out = _disc_offsets(radius, step)
    out.setflags(write=False)
    return out


@lru_cache(maxsize=16)
def _kernel(sigma: float, resolution: float):
    """The field's kernel (2 kr + 1, 2 kr + 1) uint8 (read-only) and its half-width kr, cells."""
    kr = int(math.ceil(2.5 * sigma / resolution))  # the field is cut at 2.5 sigma (4 %)
    k = np.arange(-kr, kr + 1) * resolution
    # the field is stored as uint8 (value * 255): a quarter of the memory of float32, so that the
    # lookups of the candidate search stay in cache
    kernel = np.rint(255.0 * np.exp(-(k[:, None] ** 2 + k[None, :] ** 2) / (2.0 * sigma**2))).astype(np.uint8)
    # only the centre is 255 (a no-op unless resolution << sigma): _likelihood_field tells an occupied
    # cell by it
    kernel = np.minimum(kernel, 254)
    kernel[kr, kr] = 255
    kernel.setflags(write=False)
    return kernel, kr


@lru_cache(maxsize=64)
def _lattice(m: int, step: float):
    """The candidate lattice ((2 m + 1)^2, 2) of ``step`` in x-major order and its norms (read-only)."""
    g = np.arange(-m, m + 1) * step
    ox, oy = np.meshgrid(g, g, indexing="ij")
    offsets = np.c_[ox.ravel(), oy.ravel()]
    dist = np.hypot(offsets[:, 0], offsets[:, 1])
    offsets.setflags(write=False)
    dist.setflags(write=False)
    return offsets, dist


def ambiguity(
    scan_xy,
    map_xy,
    true_pose_delta,
    window: float = PRIOR_WINDOW,
    *,
    far: float = AMBIGUITY_FAR,
    step: float = 0.25,
    yaws_deg=(-1.5, 0.0, 1.5),
    sigma: float = 0.15,
    resolution: float = 0.1,
    max_range: float = 40.0,
    voxel: float = 0.3,
    max_points: int = 300,
    evidence_scale: float = EVIDENCE_SCALE,
    center=None,
    incidence=None,
) -> float:
    """The ``ambiguity`` label signal: does a displacement far from the truth score as well as the truth?

    The map is turned into a likelihood field ``exp(-d^2 / (2 sigma^2))``, cut at 2.5 sigma (d: distance to
    the nearest map point, on a grid of ``resolution``). The scan, thinned to one point per ``voxel`` cell
    (so a long wall counts by its length, not by its number of beams) and placed at the true pose, is scored
    (mean field value over its points) at every candidate pose: translations on a grid of ``step`` through
    the truth, inside the motion-prior window (the disc of radius ``window`` around the previous pose: where
    the vehicle can be one scan period later, knowing nothing of its speed), times the rotations
    ``yaws_deg`` about the vehicle. A candidate's rotation also follows the current curvature of the motion
    (the true yaw change per metre of the last period), so that sliding along a curved road, around
    concentric arcs, is one of the candidates. The competitors are the far candidates (translation > ``far``
    from the truth) that are local maxima of the score over their neighbours in x, y and yaw: other modes,
    not the flank of the truth's own peak. The best one is refined :data:`AMBIGUITY_REFINE` times, each
    on a grid four times finer, so that a shift by a repetition's exact pitch is found as well as the
    truth itself. With ``incidence`` given, the returns seen beyond :data:`AMBIGUITY_MAX_INCIDENCE` are
    left out first: whether a grazing return shows between occluders depends on the exact viewpoint, and
    so on the step between the scan and the newest map frame rather than on the scene.

    The evidence for the truth is ``E = (best near score - best far score) * C``, C the number of occupied
    thinning cells, with scores the mean field value over the scored points: about how many scan cells
    contradict the best wrong displacement. A long wall with a few poles far apart has few such
    points but some, a corridor or a row of poles closer than the window has none. The signal is
    ``exp(-E / evidence_scale)``.

    Parameters
    ----------
    scan_xy : array of shape (N, 2), metres, frame t. All returns (a matcher sees them all).
    map_xy : array of shape (M, 2), metres, frame t-1: the local map M_{t-1}.
    true_pose_delta : array of shape (3,), the true pose of frame t in frame t-1.
    window : float, metres, radius of the motion-prior window around the previous pose (default
        :data:`PRIOR_WINDOW`, ``V_MAX * DT`` = 130 km/h at 12.5 Hz = 2.89 m). At speed v, a row of
        identical poles is ambiguous up to a spacing of ``window + v * DT`` (3.7 m at 10 m/s).
    far : float, metres, a candidate farther than this from the truth is "far" (default 0.5 m).
    step : float, metres, translation grid step.
    yaws_deg : sequence of float, the rotations tried, degrees.
    sigma : float, metres, width of the likelihood field.
    resolution : float, metres, grid cell of the likelihood field.
    max_range : float, metres, scan points farther from the vehicle are not scored.
    voxel : float, metres, thinning cell of the scan (0: no spatial thinning).
    max_points : int, at most this many thinned points are scored (every k-th), for speed.
    evidence_scale : float, scan cells, the evidence at which the signal is ``1/e``.
    center : array of shape (2,), metres, frame t-1, optional: the centre of the window (default the
        previous pose, the origin); the prior reading (:mod:`simulator.prior`) centres it on the
        odometry's prediction.
    incidence : array of shape (N,), radians, optional: each return's angle between beam and surface
        normal (NaN: unknown, kept). Returns beyond :data:`AMBIGUITY_MAX_INCIDENCE` (75 degrees) are
        not scored; None scores every return.

    Returns
    -------
    float > 0: ``exp(-E / evidence_scale)``: about 1 (or above, when a wrong displacement scores better
    than the truth) means ambiguous, near 0 means unique. NaN when the map or the usable scan is empty
    (nothing to compare).
    """
    scan_xy = np.asarray(scan_xy, dtype=np.float64).reshape(-1, 2)
    map_xy = np.asarray(map_xy, dtype=np.float64).reshape(-1, 2)
    d = np.asarray(true_pose_delta, dtype=np.float64)
    keep = np.hypot(scan_xy[:, 0], scan_xy[:, 1]) <= max_range
    if incidence is not None:
        beta = np.abs(np.asarray(incidence, dtype=np.float64).reshape(-1))
        if beta.shape != keep.shape:
            raise InputError(
                f"ambiguity: incidence must have one angle per return ({len(keep)}), but had {beta.size}"
            )
        keep &= ~(beta > math.radians(AMBIGUITY_MAX_INCIDENCE))  # NaN (unknown) is kept
    scan_xy = scan_xy[keep]
    if len(scan_xy) == 0 or len(map_xy) == 0:
        return float("nan")
    scan_xy, cells = _thin(scan_xy, voxel, max_points)
    cx0, cy0 = (0.0, 0.0) if center is None else (float(center[0]), float(center[1]))
    c, s = math.cos(d[2]), math.sin(d[2])
    sx = d[0] + c * scan_xy[:, 0] - s * scan_xy[:, 1]
    sy = d[1] + s * scan_xy[:, 0] + c * scan_xy[:, 1]
    yaws = np.deg2rad(np.asarray(yaws_deg, dtype=np.float64))
    # only the part of the map that a candidate can reach matters: the scan's bounding box, grown by the
    # window, the rotation sweep and the field's reach
    travel = math.hypot(d[0], d[1])
    kappa = d[2] / travel if travel > 1e-3 else 0.0
    max_yaw = np.abs(yaws).max(initial=0.0) + abs(kappa) * (window + travel)
    reach = np.hypot(sx - d[0], sy - d[1]).max() * min(max_yaw, math.pi)
    margin = window + math.hypot(d[0] - cx0, d[1] - cy0) + reach + 2.5 * sigma + resolution
    x0, y0 = sx.min() - margin, sy.min() - margin
    nx = int(math.ceil((sx.max() + margin - x0) / resolution))
    ny = int(math.ceil((sy.max() + margin - y0) / resolution))
    kernel, kr = _kernel(float(sigma), float(resolution))
    # a map point stands for the centre of its cell, and so does a scan point in _scores
    grid = _field(map_xy, x0, y0, resolution, nx, ny, kernel, kr)
    # candidates: a lattice through the truth, inside the window around the previous pose (the origin
    # of frame t-1); the truth itself is always a candidate, even beyond the window
    m = int(math.ceil((window + math.hypot(d[0] - cx0, d[1] - cy0)) / step))
    offsets, dist = _lattice(m, float(step))
    inside = (np.hypot(offsets[:, 0] + d[0] - cx0, offsets[:, 1] + d[1] - cy0) <= window + 1e-9) | (
        dist < 1e-9
    )
    # the yaw of a candidate follows the current curvature of the motion, so that sliding along a curved
    # road (around concentric arcs) is a candidate too; yaws_deg are tried about that
    hx, hy = math.cos(d[2]), math.sin(d[2])

    def candidates(off, yaw):
        out = np.empty((len(off), 3))
        out[:, :2] = off
        out[:, 2] = yaw + kappa * (off[:, 0] * hx + off[:, 1] * hy)
        return out

    # the search runs on every other scan point; the two scores that make the evidence are then taken
    # again with all of them. All yaws are scored in one pass (a score depends on its candidate only).
    cx_, cy_ = sx[::2], sy[::2]
    off_in = offsets[inside]
    along = kappa * (off_in[:, 0] * hx + off_in[:, 1] * hy)
    cand = np.empty((len(yaws), len(off_in), 3))
    cand[:, :, :2] = off_in
    cand[:, :, 2] = yaws[:, None] + along[None, :]
    scores = np.full((len(yaws), len(offsets)), -np.inf)
    scores[:, inside] = _scores(grid, x0, y0, resolution, cx_, cy_, d[0], d[1], cand.reshape(-1, 3)).reshape(
        len(yaws), -1
    )
    is_far = inside & (dist > far)
    near = np.where((inside & ~is_far)[None, :], scores, -np.inf)
    an, on = np.unravel_index(int(np.argmax(near)), near.shape)
    near_cand = np.vstack([candidates(offsets[on : on + 1], yaws[an]), np.zeros((1, 3))])
    near_best = float(_scores(grid, x0, y0, resolution, sx, sy, d[0], d[1], near_cand).max())
    # a competitor is a far candidate that is a local maximum over its neighbours in x, y and yaw: a
    # second mode, not a point on the flank of the truth's own peak (a weak gradient, as along two
    # roadsides that converge at a small angle, is not an ambiguity)
    cube = scores.reshape(len(yaws), 2 * m + 1, 2 * m + 1)
    best = _best_far_peak(cube, is_far.reshape(2 * m + 1, 2 * m + 1))
    if best < 0:
        return math.exp(-cells * near_best / evidence_scale)
    a, o = divmod(best, len(offsets))
    fine = _disc_offsets_cached(0.5 * step, 0.25 * step) + offsets[o]
    r = np.hypot(fine[:, 0], fine[:, 1])
    fine = fine[(r > far) & (np.hypot(fine[:, 0] + d[0] - cx0, fine[:, 1] + d[1] - cy0) <= window + 1e-9)]
    fine = np.vstack([offsets[o : o + 1], fine])
    fs = _scores(grid, x0, y0, resolution, sx, sy, d[0], d[1], candidates(fine, yaws[a]))
    far_best = float(fs.max())
    h = 0.25 * step
    for _ in range(AMBIGUITY_REFINE - 1):  # each level around the best so far, four times finer
        c0 = fine[int(np.argmax(fs))]
        fine = _disc_offsets_cached(0.5 * h, 0.25 * h) + c0
        r = np.hypot(fine[:, 0], fine[:, 1])
        fine = fine[(r > far) & (np.hypot(fine[:, 0] + d[0] - cx0, fine[:, 1] + d[1] - cy0) <= window + 1e-9)]
        fine = np.vstack([c0[None], fine])
        fs = _scores(grid, x0, y0, resolution, sx, sy, d[0], d[1], candidates(fine, yaws[a]))
        far_best = max(far_best, float(fs.max()))
        h *= 0.25
    # the scores are means over the scored points: scale to all occupied cells, so that thinning to
    # max_points does not change the evidence
    evidence = cells * (near_best - far_best)
    return math.exp(-evidence / evidence_scale)


# ---------------------------------------------------------------------------------------------- rule


# ------------------------------------------------------------------------------------------- labeler


def _add(profile, key, seconds) -> None:
    if profile is not None:
        profile[key] = profile.get(key, 0.0) + seconds


def prior_window(config) -> float:
    """The motion-prior window (m) of a sequence simulated with sensor settings ``config``
    (:class:`scenes.sensor.LuxConfig`): ``max_speed * period`` when its platform declares a maximum
    speed, else the car prior :data:`PRIOR_WINDOW` (``V_MAX * DT``)."""
    max_speed = getattr(config, "max_speed", None)
    return PRIOR_WINDOW if max_speed is None else float(max_speed) * config.period


def trajectory_step(sim) -> float:
    """Metres the simulated vehicle travels between two frames (at the start of its trajectory)."""
    per = sim.period
    speed = getattr(sim.scene.trajectory, "speed", None)
    if speed is not None:
        return float(speed) * per
    xy = sim.poses(np.array([0.0, per]))[:, :2]
    return float(np.hypot(*(xy[1] - xy[0])))


def frame_signals(
    frame,
    local_map: LocalMap,
    prev_odom,
    profile: dict | None = None,
    cloud=None,
    window: float = PRIOR_WINDOW,
    prior_config=None,
) -> dict:
    """Label signals of one frame against the map of the frames before it (no ``label`` key).

    ``frame`` needs ``xy``, ``normal``, ``incidence``, ``kind``, ``pose`` and ``odom``; ``prev_odom`` is the
    odometry pose (3,) of the newest frame in ``local_map`` (ignored when the map is empty). ``cloud`` is
    the frame's matcher cloud (:func:`slam.match.prepare`), made here when not given; the map's
    frames must carry theirs (``LocalMap.add(..., cloud=...)``). If ``profile`` is a dict, the seconds
    of each stage are added to its keys ``crb+map``, ``ambiguity``, ``match`` and ``prior``. ``window`` is
    the motion-prior window of the ambiguity signal (:func:`prior_window`). With ``prior_config`` (the
    sequence's :class:`scenes.sensor.LuxConfig`) the odometry-prior signals
    (:func:`simulator.prior.prior_signals`) are added too, from the same Fisher information, increments
    and map points as the geometry ones (computed once).
    """
    from .prior import prior_signals

    clock = time.perf_counter
    t0 = clock()
    static = static_mask(frame.kind)
    info = fisher_information(frame.xy[static], frame.normal[static], frame.incidence[static])
    sxy, syaw = sigmas_of(bound_of(info))  # crb_sigmas of the static returns
    if len(local_map) == 0:
        _add(profile, "crb+map", clock() - t0)
        out = {
            "crb_sigma_xy": sxy,
            "crb_sigma_yaw": syaw,
            "ambiguity": float("nan"),
            "match_error": np.full(2, np.nan),
        }
        if prior_config is not None:
            t1 = clock()
            zero = np.zeros(3)
            out.update(prior_signals(frame, static, None, zero, zero, prior_config, ambiguity, info=info))
            _add(profile, "prior", clock() - t1)
        return out
    true_delta = relative(local_map.last_pose, frame.pose)
    prior = relative(prev_odom, frame.odom)
    map_xy = local_map.points()
    t1 = clock()
    amb = ambiguity(frame.xy, map_xy, true_delta, window, incidence=frame.incidence)
    t2 = clock()
    if cloud is None:
        cloud = prepare(frame.xy)
    estimates = register_clouds_at(cloud, local_map.clouds(), prior, MATCH_VOXELS)
    errors = [pose_error(true_delta, e) for e in estimates]
    merr = min(errors, key=lambda e: float(np.max(e / _MATCH_SCALE)))
    t3 = clock()
    _add(profile, "crb+map", t1 - t0)
    _add(profile, "ambiguity", t2 - t1)
    _add(profile, "match", t3 - t2)
    out = {"crb_sigma_xy": sxy, "crb_sigma_yaw": syaw, "ambiguity": amb, "match_error": merr}
    if prior_config is not None:
        out.update(
            prior_signals(
                frame, static, map_xy, true_delta, prior, prior_config, ambiguity, AMBIGUITY_FAR, info=info
            )
        )
        _add(profile, "prior", clock() - t3)
    return out


def local_map_length(scene) -> tuple[int, float]:
    """The local map's frame count and spacing (m of travel) for ``scene``: :data:`MAP_FRAMES` and
    :data:`MAP_SPACING`, unless its parameters draw them (``map_frames``, ``map_spacing``: the
    ``random-world`` family randomizes the local-map length per sequence)."""
    params = getattr(scene, "params", None) or {}
    frames = params.get("map_frames")
    spacing = params.get("map_spacing")
    return (
        MAP_FRAMES if frames is None else int(frames),
        MAP_SPACING if spacing is None else float(spacing),
    )


#: The newest (scene, simulator) pairs of :func:`simulator_of`, newest last.
_SIMULATORS: list = []


def simulator_of(scene):
    """The :class:`simulator.simulate.Simulator` of ``scene`` (its own sensor settings and rig), made
    once for a scene object: the labeler and the backends' runs of a shard (and the shards of one
    sequence in a process) share it. Only its own beam tables are saved so (the scene index is already
    cached per scene by :func:`simulator.raycast.scene_index`): a small saving. A simulator's frames
    depend on the seed and the frame index alone, so sharing it changes no frame."""
    from .simulate import Simulator

    for entry in _SIMULATORS:
        if entry[0] is scene:
            return entry[1]
    sim = Simulator(scene)
    _SIMULATORS.append((scene, sim))
    if len(_SIMULATORS) > 2:
        del _SIMULATORS[0]
    return sim


def labeled_frames(
    scene,
    seed: int,
    start: int,
    stop: int,
    rule: LabelRule | None = None,
    warmup: int | None = None,
    *,
    profile: dict | None = None,
    prior: bool = False,
) -> Iterator[tuple]:
    """Simulate frames ``start .. stop-1`` of ``scene`` and yield each with its label signals.

    Parameters
    ----------
    scene : :class:`scenes.model.Scene`.
    seed : int, the simulation seed (frame k depends only on seed and k).
    start, stop : int, 0 <= start <= stop, the frame range to label.
    rule : :class:`LabelRule`, default :func:`default_rule`.
    warmup : int >= 0, frames simulated before ``start`` only to build the local map. The default (the
        map's buffer at the trajectory's step, :func:`simulator.localmap.map_buffer`: 5 frames for a car
        at 10 m/s, 42 for a robot at 1 m/s) makes a frame's signals independent of where its shard
        begins; fewer warm-up frames give the first frames of the shard a shorter map.
    profile : dict, optional; if given, seconds spent are added to its keys ``simulate``, ``crb+map``,
        ``ambiguity``, ``match`` and ``frames`` counts the labeled frames.
    prior : bool, also give the odometry-prior signals (:mod:`simulator.prior`): ``crb_prior_sigma_xy``,
        ``crb_prior_sigma_yaw`` and ``ambiguity_prior`` (the label stays the rule's).

    The ambiguity window is :func:`prior_window` of the scene's sensor settings: the car prior unless its
    ``sensor:`` block declares the platform's ``max_speed``. The local map's length is
    :func:`local_map_length` of the scene.

    Yields
    ------
    (frame, signals) : ``signals`` is a dict with exactly the keys ``crb_sigma_xy`` (float, m),
        ``crb_sigma_yaw`` (float, rad), ``ambiguity`` (float), ``match_error`` (float64 (2,): m, rad) and
        ``label`` (int8, +1 / -1). Frames before 0 (the route driven before the sequence starts, see
        :meth:`simulator.simulate.Simulator.preroll`) fill the map of the first frames, so frame 0 is
        labeled from all three signals like any other.
    """
    start, stop = int(start), int(stop)
    if start < 0 or stop < start:
        raise InputError(f"frame range must satisfy 0 <= start <= stop, but was start={start}, stop={stop}")
    if warmup is not None and int(warmup) < 0:
        raise InputError(f"warmup must be >= 0, but was {warmup}")
    if stop == start:
        return
    rule = default_rule() if rule is None else rule
    clock = time.perf_counter
    sim = simulator_of(scene)
    window = prior_window(sim.config)
    map_frames, map_spacing = local_map_length(scene)
    buffer = map_buffer(trajectory_step(sim), map_frames, map_spacing)
    warmup = buffer if warmup is None else int(warmup)
    first = start - warmup
    local_map = LocalMap(map_frames, map_spacing, buffer)
    prev_odom = None
    head = max(first, 0)
    frames = itertools.chain(
        sim.preroll(seed, head - first), sim.frames(seed, frames=stop - head, start=head)
    )
    for _ in range(stop - first):
        t0 = clock()
        try:
            frame = next(frames)
        except StopIteration:
            return
        _add(profile, "simulate", clock() - t0)
        t1 = clock()
        cloud = prepare(frame.xy)
        _add(profile, "match", clock() - t1)
        if frame.index >= start:
            signals = frame_signals(
                frame, local_map, prev_odom, profile, cloud, window, sim.config if prior else None
            )
            signals["label"] = rule.apply(signals)[()]
            if profile is not None:
                profile["frames"] = profile.get("frames", 0) + 1
            yield frame, signals
        t2 = clock()
        local_map.add(frame.pose, frame.xy, cloud)
        prev_odom = frame.odom
        _add(profile, "crb+map", clock() - t2)
