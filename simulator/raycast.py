"""The ray caster: exact beam intersections with a scene, as a per-sensor angular depth buffer.

The compiled core is one numba function, :func:`cast_frame`, that renders a whole frame (every sensor of
the rig, the stochastic volumes, the mobile objects and the sensor noise) in one call. It reads as the
steps below: each is a named numba helper (``_static_candidates``, ``_sensor_fan``, ``_cast_segments``,
``_volume_crossings``, ``_volume_intervals``, ``_volume_echoes``, ``_report_echoes``, ...), inlined
(``inline="always"``) into ``_render_sensor``, which runs steps 2 to 5 for one sensor without reference
counting, so that the helpers are not real calls. What the split first cost (the static-geometry path
13-19 % slower than the single long function it replaced, commit 3b0bada) came from the records' arrays
arriving as separate arguments; ``_render_sensor`` says why and how its rows are written instead.
``benchmarks/raycast.py --before c691c0f`` compares the two kernels.

How it works, for each sensor:

1. Beam rays. Each beam has its own time ``t + tau_i`` in the sweep. The vehicle pose at that time is
   interpolated linearly (x, y and yaw) between the true poses at the start and at the end of the sweep
   (exact for a straight line, within a millimetre for any realistic curvature over 24 ms), and the beam
   starts at the sensor origin at that pose. So the beams of one sweep do not share an origin, and the
   points carry the motion distortion of a real scan.
2. Angular spans. Every candidate primitive (a segment, a circle, a volume edge, a mobile box or disc) is
   projected into the sensor's angular fan as seen from the sensor origin at mid-sweep, widened by
   ``asin(d / r)`` where ``d`` bounds how far the beam origins (and the object, for mobile ones) move
   during the sweep and ``r`` is the primitive's distance. That span is conservative, so a primitive
   visits only the beams that can hit it, and each of those beams is intersected exactly with its own ray
   (and, for a mobile object, with the object at the beam's time).
3. Depth buffer. The nearest solid hit of each beam is kept.
4. Volumes. Whether the sensor starts inside a volume comes from a point-in-polygon test (or, when
   the sensor crosses the boundary during the sweep, from the parity of each beam's crossings); the
   edges of the volume polygon record where they cross each beam, and sorted they give the beam's
   entry/exit intervals (overlapping volumes add their densities).
   Along them a Beer-Lambert process (rate = the volume density, per metre) draws the depths of the
   volume echoes; after an echo the pulse goes on (multi-echo) and the next echo must be at least
   ``echo_gap`` farther. The solid hit, if any, is the last echo. At most ``max_echoes`` echoes a beam.
5. Returns. An echo is reported if it lies within ``[min_range, r_max(reflectivity)]``, survives the
   random dropout, and (for solid surfaces) its incidence is below the grazing limit. Its range gets
   gaussian noise and quantization, and it is placed in the vehicle frame with the mount pose only.

A uniform grid over the static geometry, built once per scene (:func:`scene_index`, cached), gives the
candidates of a frame: only the static geometry within reach of the vehicle is considered. The
candidates are visited near to far, so a beam that already has a hit nearer than a primitive skips
it; edges of closed polygons that face away from the sensor, and primitives outside the sensor's
fan, are skipped before any trigonometry.

Randomness: the kernel draws from a splitmix64 stream (numba cannot call a numpy Generator as cheaply)
whose counter starts at its ``seed`` argument: Marsaglia's polar method for the gaussian noise,
inversion for the Beer-Lambert depths. :func:`frame_stream` gives the stream of frame ``k`` of a run,
a keyed hash of ``k`` (the key comes from the run's ``numpy.random.SeedSequence``), so frames are
independent and each depends on (seed, k) only.
"""

from __future__ import annotations

import math
import weakref
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numba import njit

from scenes.kinds import KIND_CODE
from scenes.model import Box, Circle, Disc, Polygon, Polyline, Scene
from slamfd.core.jitcache import cache_keyed_to  # noqa: F401 (re-exported: its home before slamfd.core)

EPS = 1e-9
# volume-edge crossings kept per beam, the nearest ones (8 hedges); past the farthest kept crossing a beam
# sees no more volume returns (only its solid hit, if any)
MAX_CROSSINGS = 16

TWO_PI = 2.0 * math.pi

#: What a beam did at a glass pane (``_Depth.glass``): nothing (no pane, or no glass in the scene), returned
#: from the pane, passed through it, was reflected by it.
GLASS_NONE, GLASS_PANE, GLASS_THROUGH, GLASS_MIRROR = 0, 1, 2, 3
#: The kind codes of the returns seen through a pane and in it (mirror phantoms).
KIND_GLASS_THROUGH = KIND_CODE["glass-through"]
KIND_GLASS_PHANTOM = KIND_CODE["glass-phantom"]


# ---------------------------------------------------------------------------------------- scene index


@dataclass(frozen=True, eq=False)
class SceneIndex:
    """The ray caster's flat view of a scene, with its uniform grid (built once per scene).

    Attributes
    ----------
    seg : (S, 4) float64 static segments x0, y0, x1, y1, world frame.
    seg_object : (S,) int32 object ids.
    seg_facing : (S, 4) float64: the outward unit normal of closed-polygon edges, (0, 0) for polyline
        segments (a sensor behind an edge's line sees that edge only after a nearer front face: it is
        skipped), then the left-hand unit normal of every segment.
    circle : (C, 3) float64 static circles cx, cy, r.
    circle_object : (C,) int32.
    grid : (5,) float64 x0, y0, cell size, nx, ny of the grid.
    cell_start : (nx * ny + 1,) int64 CSR offsets of the cells' item lists (row-major, y fastest).
    cell_items : (M,) int32 items: a segment index, or ``S + c`` for circle ``c``.
    vseg : (V, 4) volume edges, grouped by volume; vol_start : (K + 1,) int64 offsets of each volume's edges.
    vol_bbox : (K, 4) xmin, ymin, xmax, ymax; vol_density : (K,) 1/m; vol_object : (K,) int32.
    box : (Nb, 10) x, y, yaw, vx, vy, yaw_rate, half length, half width at t = 0, then the activity
        window start, end (s); box_object : (Nb,) int32.
    disc : (Nd, 7) x, y, vx, vy, r at t = 0, window start, end; disc_object : (Nd,) int32.
    object_kind : (O,) int16; object_reflectivity : (O,) float64.
    object_glass : (O,) int32, the row of each object's material in ``glass``, -1 for an opaque object.
    glass : (G, 3) float64, one row a glass pane: ``pane_return``, the exponent ``k`` of ``cos(theta) ** k``
        and ``reflectance`` (:class:`scenes.model.Glass`); (0, 3) in a scene without glass.
    """

    seg: np.ndarray
    seg_object: np.ndarray
    seg_facing: np.ndarray
    circle: np.ndarray
    circle_object: np.ndarray
    grid: np.ndarray
    cell_start: np.ndarray
    cell_items: np.ndarray
    vseg: np.ndarray
    vol_start: np.ndarray
    vol_bbox: np.ndarray
    vol_density: np.ndarray
    vol_object: np.ndarray
    box: np.ndarray
    box_object: np.ndarray
    disc: np.ndarray
    disc_object: np.ndarray
    object_kind: np.ndarray
    object_reflectivity: np.ndarray
    object_glass: np.ndarray
    glass: np.ndarray


_INDEX_CACHE: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def scene_index(scene: Scene) -> SceneIndex:
    """Build (once, then cached per scene object) the :class:`SceneIndex` of ``scene``."""
    cached = _INDEX_CACHE.get(scene)
    if cached is not None:
        return cached
    c = scene.compile()
    seg = np.ascontiguousarray(c.seg, dtype=np.float64).reshape(-1, 4)
    circ = np.ascontiguousarray(c.circle, dtype=np.float64).reshape(-1, 3)
    grid, cell_start, cell_items = _build_grid(seg, circ)
    vol_start = np.zeros(len(scene.volumes) + 1, dtype=np.int64)
    vol_start[1:] = np.cumsum([len(v.points) for v in scene.volumes])
    vol_bbox = np.array(
        [[*v.points.min(axis=0), *v.points.max(axis=0)] for v in scene.volumes], dtype=np.float64
    ).reshape(-1, 4)
    boxes, box_obj, discs, disc_obj = [], [], [], []
    for k, m in enumerate(scene.mobile):
        oid = scene.first_mobile_id + k
        if isinstance(m, Box):
            boxes.append([*m.pose, *m.velocity, m.yaw_rate, m.size[0] / 2.0, m.size[1] / 2.0, *_active(m)])
            box_obj.append(oid)
        elif isinstance(m, Disc):
            discs.append([*m.center, *m.velocity, m.radius, *_active(m)])
            disc_obj.append(oid)
        else:  # pragma: no cover - the model has only these two
            raise TypeError(f"unknown mobile object {type(m).__name__}")
    object_glass = np.full(len(c.object_kind), -1, dtype=np.int32)
    glass = []
    for oid, obj in enumerate(scene.static):
        if isinstance(obj, Polyline) and obj.glass is not None:
            object_glass[oid] = len(glass)
            glass.append([obj.glass.pane_return, obj.glass.exponent, obj.glass.reflectance])
    index = SceneIndex(
        seg=seg,
        seg_object=np.ascontiguousarray(c.seg_object, dtype=np.int32),
        seg_facing=_facing(scene, len(seg)),
        circle=circ,
        circle_object=np.ascontiguousarray(c.circle_object, dtype=np.int32),
        grid=grid,
        cell_start=cell_start,
        cell_items=cell_items,
        vseg=np.ascontiguousarray(c.vseg, dtype=np.float64).reshape(-1, 4),
        vol_start=vol_start,
        vol_bbox=vol_bbox,
        vol_density=np.ascontiguousarray(c.volume_density, dtype=np.float64),
        vol_object=np.ascontiguousarray(c.volume_object, dtype=np.int32),
        box=np.array(boxes, dtype=np.float64).reshape(-1, 10),
        box_object=np.array(box_obj, dtype=np.int32),
        disc=np.array(discs, dtype=np.float64).reshape(-1, 7),
        disc_object=np.array(disc_obj, dtype=np.int32),
        object_kind=np.ascontiguousarray(c.object_kind, dtype=np.int16),
        object_reflectivity=np.ascontiguousarray(c.object_reflectivity, dtype=np.float64),
        object_glass=object_glass,
        glass=np.array(glass, dtype=np.float64).reshape(-1, 3),
    )
    _INDEX_CACHE[scene] = index
    return index


def _active(m) -> tuple:
    """The (start, end) activity window of a mobile object, seconds (always, when it has none)."""
    w = getattr(m, "active", None)
    return (-np.inf, np.inf) if w is None else (float(w[0]), float(w[1]))


def _facing(scene: Scene, n: int) -> np.ndarray:
    """Segment normals (n, 4), in :meth:`Scene.compile` segment order: columns 0-1 the outward unit normal
    of a closed polygon's edge ((0, 0) for a polyline's), columns 2-3 the unit normal to the segment's left.

    Every segment's own normal is computed at once on the compiled segments (the very arrays of each
    object's ``segments()``, stacked); only the sign of each polygon's area is a loop (a city block has
    some 1,900 objects: 0.1 s a scene object-by-object, and the first scene's index is built before the
    generation's workers fork)."""
    seg = scene.compile().seg
    assert len(seg) == n
    ex, ey = seg[:, 2] - seg[:, 0], seg[:, 3] - seg[:, 1]
    ln = np.hypot(ex, ey)
    ln[ln == 0] = 1.0
    f = np.zeros((n, 4))
    f[:, 2] = -ey / ln
    f[:, 3] = ex / ln
    rows, signs = [], []
    at = 0  # the first compiled segment of the object
    for obj in scene.static:
        if isinstance(obj, Circle):
            continue
        m = len(obj.points) - (0 if isinstance(obj, Polygon) else 1)  # a polygon's closing edge
        if isinstance(obj, Polygon):  # counter-clockwise: outward is the right-hand normal
            x, y = obj.points[:, 0], obj.points[:, 1]
            area2 = float(np.sum(x * np.concatenate((y[1:], y[:1])) - np.concatenate((x[1:], x[:1])) * y))
            rows.append(np.arange(at, at + m))
            signs.append(np.full(m, 1.0 if area2 > 0 else -1.0))
        at += m
    assert at == n
    if rows:
        r, sgn = np.concatenate(rows), np.concatenate(signs)
        f[r, 0] = sgn * ey[r] / ln[r]
        f[r, 1] = -sgn * ex[r] / ln[r]
    return f


def _build_grid(seg: np.ndarray, circ: np.ndarray):
    """Uniform grid over the static geometry: the cells each segment's / circle's bounding box touches."""
    boxes = np.vstack(
        [
            np.column_stack(
                [
                    np.minimum(seg[:, 0], seg[:, 2]),
                    np.minimum(seg[:, 1], seg[:, 3]),
                    np.maximum(seg[:, 0], seg[:, 2]),
                    np.maximum(seg[:, 1], seg[:, 3]),
                ]
            ),
            np.column_stack(
                [
                    circ[:, 0] - circ[:, 2],
                    circ[:, 1] - circ[:, 2],
                    circ[:, 0] + circ[:, 2],
                    circ[:, 1] + circ[:, 2],
                ]
            ),
        ]
    ).reshape(-1, 4)
    if len(boxes) == 0:
        return np.array([0.0, 0.0, 1.0, 1.0, 1.0]), np.zeros(2, dtype=np.int64), np.zeros(0, dtype=np.int32)
    lo = boxes[:, :2].min(axis=0)
    hi = boxes[:, 2:].max(axis=0)
    extent = float(max(hi[0] - lo[0], hi[1] - lo[1], 1.0))
    cell = max(16.0, extent / 1024.0)
    nx = int((hi[0] - lo[0]) // cell) + 1
    ny = int((hi[1] - lo[1]) // cell) + 1
    grid = np.array([lo[0], lo[1], cell, nx, ny], dtype=np.float64)
    start, items = _fill_grid(boxes, grid)
    return grid, start, items


@njit(cache=True)
def _fill_grid(boxes, grid):
    x0, y0, cell = grid[0], grid[1], grid[2]
    nx, ny = int(grid[3]), int(grid[4])
    counts = np.zeros(nx * ny + 1, dtype=np.int64)
    for k in range(boxes.shape[0]):
        i0 = min(nx - 1, max(0, int((boxes[k, 0] - x0) // cell)))
        i1 = min(nx - 1, max(0, int((boxes[k, 2] - x0) // cell)))
        j0 = min(ny - 1, max(0, int((boxes[k, 1] - y0) // cell)))
        j1 = min(ny - 1, max(0, int((boxes[k, 3] - y0) // cell)))
        for i in range(i0, i1 + 1):
            for j in range(j0, j1 + 1):
                counts[i * ny + j + 1] += 1
    start = np.cumsum(counts)
    fill = start[:-1].copy()
    items = np.empty(start[-1], dtype=np.int32)
    for k in range(boxes.shape[0]):
        i0 = min(nx - 1, max(0, int((boxes[k, 0] - x0) // cell)))
        i1 = min(nx - 1, max(0, int((boxes[k, 2] - x0) // cell)))
        j0 = min(ny - 1, max(0, int((boxes[k, 1] - y0) // cell)))
        j1 = min(ny - 1, max(0, int((boxes[k, 3] - y0) // cell)))
        for i in range(i0, i1 + 1):
            for j in range(j0, j1 + 1):
                c = i * ny + j
                items[fill[c]] = k
                fill[c] += 1
    return start, items


# ------------------------------------------------------------------------------------------ beam rays


@njit(cache=True)
def beam_rays(pose0, pose1, mounts, vcos, vsin, frac):
    """World-frame rays of every beam of a frame.

    Parameters
    ----------
    pose0, pose1 : (3,) true vehicle poses at the start and at the end of the sweep.
    mounts : (S, 3) mount poses in the vehicle frame.
    vcos, vsin : (S, B) cos and sin of each beam's direction in the vehicle frame (mount yaw + beam angle).
    frac : (B,) fraction of the sweep elapsed at each beam, in [0, 1].

    Returns
    -------
    ox, oy, dx, dy : (S, B) beam origins (m) and unit directions, world frame.
    """
    S, B = vcos.shape
    dyaw = _wrap(pose1[2] - pose0[2])
    ox = np.empty((S, B))
    oy = np.empty((S, B))
    dx = np.empty((S, B))
    dy = np.empty((S, B))
    c0 = math.cos(pose0[2])
    s0 = math.sin(pose0[2])
    c = c0
    s = s0
    for i in range(B):
        f = frac[i]
        px = pose0[0] + f * (pose1[0] - pose0[0])
        py = pose0[1] + f * (pose1[1] - pose0[1])
        if dyaw != 0.0 or i == 0:
            # cos / sin of yaw0 + phi; phi is small within a sweep, where a 5th-order series is exact to
            # 1e-13 and much cheaper than two more trigonometric calls per beam
            phi = f * dyaw
            if abs(phi) < 0.02:
                p2 = phi * phi
                cphi = 1.0 - p2 * (0.5 - p2 * (1.0 / 24.0 - p2 / 720.0))
                sphi = phi * (1.0 - p2 * (1.0 / 6.0 - p2 * (1.0 / 120.0 - p2 / 5040.0)))
                c = c0 * cphi - s0 * sphi
                s = s0 * cphi + c0 * sphi
            else:
                c = math.cos(pose0[2] + phi)
                s = math.sin(pose0[2] + phi)
        for j in range(S):
            mx = mounts[j, 0]
            my = mounts[j, 1]
            ox[j, i] = px + c * mx - s * my
            oy[j, i] = py + s * mx + c * my
            dx[j, i] = c * vcos[j, i] - s * vsin[j, i]
            dy[j, i] = s * vcos[j, i] + c * vsin[j, i]
    return ox, oy, dx, dy


# ------------------------------------------------------------------------------------ small helpers


@njit(cache=True, inline="always")
def _wrap(a):
    while a > math.pi:
        a -= TWO_PI
    while a <= -math.pi:
        a += TWO_PI
    return a


@njit(cache=True)
def _spans(lo, hi, negpsi, out, step):
    """Beam index ranges whose relative angle lies in [lo, hi] (mod 2 pi); disjoint, increasing.

    ``negpsi`` (B,) is minus the beams' angles relative to the sensor's mid-sweep heading (increasing).
    ``step`` > 0 says the fan is uniform with that spacing: the indices are then computed directly (one
    beam wider on each side, the exact tests reject the extra ones) instead of by binary search.
    Writes up to 3 (i0, i1) inclusive ranges into ``out`` (3, 2) and returns how many.
    """
    B = negpsi.shape[0]
    n = 0
    prev = -1
    for kk in range(3):
        shift = (1 - kk) * TWO_PI
        a_lo = lo + shift
        a_hi = hi + shift
        if a_hi < -negpsi[B - 1] or a_lo > -negpsi[0]:
            continue
        if step > 0.0:
            i0 = max(0, int(math.ceil((-a_hi - negpsi[0]) / step)) - 1)
            i1 = min(B - 1, int(math.floor((-a_lo - negpsi[0]) / step)) + 1)
        else:
            i0 = np.searchsorted(negpsi, -a_hi)
            i1 = np.searchsorted(negpsi, -a_lo, side="right") - 1
        if i0 <= prev:
            i0 = prev + 1
        if i1 >= i0:
            out[n, 0] = i0
            out[n, 1] = i1
            n += 1
            prev = i1
    return n


@njit(cache=True)
def _point_segment_distance(x, y, px, py, qx, qy):
    """Distance from (x, y) to the segment p-q."""
    ex = qx - px
    ey = qy - py
    wx = x - px
    wy = y - py
    ll = ex * ex + ey * ey
    u = 0.0
    if ll > 0.0:
        u = min(1.0, max(0.0, (wx * ex + wy * ey) / ll))
    ddx = wx - u * ex
    ddy = wy - u * ey
    return math.sqrt(ddx * ddx + ddy * ddy)


@njit(cache=True)
def _segment_span(px, py, qx, qy, cx, cy, cref, sref, disp):
    """Relative angular interval (lo, hi) of segment p-q seen from (cx, cy), widened for ``disp``.

    Also returns the distance from (cx, cy) to the segment. The interval is relative to the heading
    (cref, sref); when the segment is within ``disp`` of the point the whole circle is returned.
    """
    dist = _point_segment_distance(cx, cy, px, py, qx, qy)
    if dist <= disp * 1.000001 + 1e-12:
        return -math.pi, math.pi, dist
    ax = px - cx
    ay = py - cy
    a_p = math.atan2(-sref * ax + cref * ay, cref * ax + sref * ay)
    ax = qx - cx
    ay = qy - cy
    a_q = math.atan2(-sref * ax + cref * ay, cref * ax + sref * ay)
    d = _wrap(a_q - a_p)
    pad = math.asin(min(1.0, disp / dist)) + 1e-9
    if d >= 0.0:
        return a_p - pad, a_p + d + pad, dist
    return a_q - pad, a_q - d + pad, dist


@njit(cache=True)
def _near_first(items, dist, n, dmax):
    """The first ``n`` items reordered by distance (counting sort into 64 distance bins)."""
    nb = 64
    scale = nb / max(dmax, 1e-9)
    counts = np.zeros(nb + 1, dtype=np.int64)
    for q in range(n):
        b = min(nb - 1, max(0, int(dist[q] * scale)))
        counts[b + 1] += 1
    for b in range(nb):
        counts[b + 1] += counts[b]
    out = np.empty(n, dtype=items.dtype)
    for q in range(n):
        b = min(nb - 1, max(0, int(dist[q] * scale)))
        out[counts[b]] = items[q]
        counts[b] += 1
    return out


@njit(cache=True, inline="always")
def _outside_wedge(ax, ay, bx, by, Lx, Ly, Rx, Ry, margin):
    """True if segment a-b (relative to the fan's apex) lies beyond one edge line of a fan narrower
    than pi by more than ``margin``: right of the rightmost beam or left of the leftmost one."""
    if Rx * ay - Ry * ax < -margin and Rx * by - Ry * bx < -margin:
        return True
    return ax * Ly - ay * Lx < -margin and bx * Ly - by * Lx < -margin


@njit(cache=True)
def _disc_span(x, y, r, cx, cy, cref, sref, disp):
    """Relative angular interval (lo, hi) of a disc (x, y, r) seen from (cx, cy), widened for ``disp``."""
    ax = x - cx
    ay = y - cy
    dc = math.sqrt(ax * ax + ay * ay)
    if dc <= (r + disp) * 1.000001 + 1e-12:
        return -math.pi, math.pi, max(0.0, dc - r)
    a = math.atan2(-sref * ax + cref * ay, cref * ax + sref * ay)
    half = math.asin(min(1.0, (r + disp) / dc)) + 1e-9
    return a - half, a + half, dc - r


@njit(cache=True, inline="always")
def _mix(z):
    """splitmix64 output function of the counter ``z`` (uint64)."""
    z = (z ^ (z >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
    z = (z ^ (z >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
    return z ^ (z >> np.uint64(31))


@njit(cache=True, inline="always")
def _to_unit(z):
    """A uint64 to a float in [0, 1) (its top 53 bits)."""
    return float(z >> np.uint64(11)) * (1.0 / 9007199254740992.0)


GOLDEN = np.uint64(0x9E3779B97F4A7C15)  # the splitmix64 counter increment
MASK32 = np.uint64(0xFFFFFFFF)


@njit(cache=True, inline="always")
def _gauss2(rs):
    """Two independent standard normals by Marsaglia's polar method, two 32-bit uniforms per splitmix64
    step; returns the advanced counter and the two normals."""
    while True:
        rs += GOLDEN
        zz = _mix(rs)
        u = float(zz >> np.uint64(32)) * (2.0 / 4294967296.0) - 1.0
        v = float(zz & MASK32) * (2.0 / 4294967296.0) - 1.0
        q = u * u + v * v
        if 0.0 < q < 1.0:
            break
    fq = math.sqrt(-2.0 * math.log(q) / q)
    return rs, u * fq, v * fq


@njit(cache=True)
def frame_stream(key0, key1, k):
    """The splitmix64 counter (uint64) that frame ``k`` of a run starts its random stream at.

    ``key0, key1`` (uint64) are the run's key, ``SeedSequence(seed).generate_state(2, numpy.uint64)``.
    The counter is a keyed bijective hash of ``k``, so different frames start at different, unrelated
    points of the 2**64 period (two streams of a few thousand draws overlap with negligible probability).
    """
    return _mix(key0 ^ _mix(key1 + np.uint64(k) * GOLDEN))


_PIO2_HI = 1.57079632679489655800e00
_PIO2_LO = 6.12323399573676603587e-17


@njit(cache=True, inline="always")
def _acos01(x):
    """arccos of ``x`` in [0, 1] (NaN stays NaN), within a few 1e-16 rad; both branches are computed and
    one is selected, so that a loop of it vectorizes (under ``error_model="numpy"``: no zero-division
    checks), as fast as numpy's ``arccos`` and several times faster than a scalar libm acos per return.

    The rational approximation of asin on [0, 1/4] of fdlibm (Sun Microsystems): acos x = pi/2 - asin x
    for x <= 1/2, and 2 asin(sqrt((1 - x) / 2)) above.
    """
    hi = x > 0.5
    z = (1.0 - x) * 0.5
    if not hi:
        z = x * x
    p = z * (
        1.66666666666666657415e-01
        + z
        * (
            -3.25565818622400915405e-01
            + z
            * (
                2.01212532134862925881e-01
                + z
                * (
                    -4.00555345006794114027e-02
                    + z * (7.91534994289814532176e-04 + z * 3.47933107596021167570e-05)
                )
            )
        )
    )
    q = 1.0 + z * (
        -2.40339491173441421878e00
        + z * (2.02094576023350569471e00 + z * (-6.88283971605453293030e-01 + z * 7.70381505559019352791e-02))
    )
    r = p / q
    s = math.sqrt(z)
    a = 2.0 * (s + s * r)
    b = _PIO2_HI - (x - (_PIO2_LO - x * r))
    return a if hi else b


@njit(cache=True, inline="always")
def _ray_segment(ox, oy, dx, dy, px, py, ex, ey):
    """Distance along the ray to segment p + u e, u in [0, 1], or inf."""
    den = dx * ey - dy * ex
    if den == 0.0:
        return np.inf
    wx = px - ox
    wy = py - oy
    t = (wx * ey - wy * ex) / den
    if t <= EPS:
        return np.inf
    u = (wx * dy - wy * dx) / den
    if u < 0.0 or u > 1.0:
        return np.inf
    return t


@njit(cache=True, inline="always")
def _ray_circle(ox, oy, dx, dy, cx, cy, r):
    """Distance along the ray to the first crossing of circle (c, r), or inf (tangent beams hit)."""
    wx = ox - cx
    wy = oy - cy
    b = wx * dx + wy * dy
    cc = wx * wx + wy * wy - r * r
    disc = b * b - cc
    if disc < 0.0:
        return np.inf
    sq = math.sqrt(disc)
    t = -b - sq
    if t <= EPS:
        t = -b + sq
        if t <= EPS:
            return np.inf
    return t


@njit(cache=True)
def _box_pose(b, t):
    """Centre x, y, cos(yaw), sin(yaw) of box row ``b`` (x, y, yaw, vx, vy, w, hl, hw) at time ``t``."""
    w = b[5]
    if abs(w) < 1e-12:
        return b[0] + b[3] * t, b[1] + b[4] * t, math.cos(b[2]), math.sin(b[2])
    s = math.sin(w * t)
    c = math.cos(w * t)
    x = b[0] + (b[3] * s - b[4] * (1.0 - c)) / w
    y = b[1] + (b[4] * s + b[3] * (1.0 - c)) / w
    yaw = b[2] + w * t
    return x, y, math.cos(yaw), math.sin(yaw)


@njit(cache=True)
def _ray_box(ox, oy, dx, dy, x, y, c, s, hl, hw):
    """Slab intersection of a ray with an oriented box; returns (t, nx, ny) with the world normal."""
    rx = ox - x
    ry = oy - y
    lx = c * rx + s * ry
    ly = -s * rx + c * ry
    ldx = c * dx + s * dy
    ldy = -s * dx + c * dy
    tnear = -np.inf
    tfar = np.inf
    axis = -1
    sign = 0.0
    for k in range(2):
        o = lx if k == 0 else ly
        d = ldx if k == 0 else ldy
        h = hl if k == 0 else hw
        if d == 0.0:
            if o < -h or o > h:
                return np.inf, 0.0, 0.0
            continue
        t1 = (-h - o) / d
        t2 = (h - o) / d
        sg = -1.0
        if t1 > t2:
            t1, t2 = t2, t1
            sg = 1.0
        if t1 > tnear:
            tnear = t1
            axis = k
            sign = sg
        if t2 < tfar:
            tfar = t2
    if tnear > tfar or tnear <= EPS or axis < 0:
        return np.inf, 0.0, 0.0
    # local normal of the face entered: along the axis, pointing back at the ray
    lnx = sign if axis == 0 else 0.0
    lny = sign if axis == 1 else 0.0
    return tnear, c * lnx - s * lny, s * lnx + c * lny


# ------------------------------------------------------------------------------ kernel parameters


class CastParams(NamedTuple):
    """The scalar settings of :func:`cast_frame`, the one home of their order in its ``params`` array.

    The packing side builds one by keyword and passes :meth:`array`; the kernel reads the array back
    through :func:`_read_params` (element ``k`` is field ``k``), so both follow this field list.

    Attributes
    ----------
    min_range : float, m; nearer echoes are not reported.
    range_noise : float, m, standard deviation of the gaussian range noise.
    quantization : float, m, range resolution (0: none).
    dropout : float, probability in [0, 1] that an echo is lost.
    cos_grazing_limit : float, cosine of the largest incidence a solid echo is reported at (-1: any).
    max_echoes : float, echoes a beam reports at most (a whole number).
    echo_gap : float, m, least distance between two echoes of one beam.
    reach : float, m, the largest reflectivity-limited range of any object of the scene.
    max_range : float, m, the sensor's range limit.
    uniform_fan : float, 1 if the beams are uniformly spaced in angle, else 0.
    """

    min_range: float
    range_noise: float
    quantization: float
    dropout: float
    cos_grazing_limit: float
    max_echoes: float
    echo_gap: float
    reach: float
    max_range: float
    uniform_fan: float

    def array(self) -> np.ndarray:
        """The settings as the kernel's ``params`` array, (10,) float64 in field order."""
        return np.array(self, dtype=np.float64)


@njit(cache=True, inline="always")
def _read_params(params):
    """The kernel's view of a ``params`` array packed by :meth:`CastParams.array`, as a CastParams."""
    return CastParams(
        params[0],
        params[1],
        params[2],
        params[3],
        params[4],
        params[5],
        params[6],
        params[7],
        params[8],
        params[9],
    )


class CastTables(NamedTuple):
    """The arrays :func:`cast_frame` takes between ``sweep`` and ``seed``, by name and in its order.

    Call the kernel as ``cast_frame(pose0, pose1, t0, sweep, *tables, seed)``; the kernel's parameters
    between ``sweep`` and ``seed`` are these fields, in this order (a test holds them equal).

    Attributes
    ----------
    mounts : (S, 3) mount poses x, y (m), yaw (rad) in the vehicle frame.
    vcos, vsin : (S, B) cos and sin of each beam's direction in the vehicle frame (mount yaw + beam angle).
    beam_angle : (B,) beam angles in the sensor frame (rad).
    frac : (B,) fraction of the sweep elapsed at each beam, in [0, 1].
    params : (10,) float64, :meth:`CastParams.array`.
    seg ... object_kind : the arrays of :class:`SceneIndex` of the same names.
    object_rmax : (O,) reflectivity-limited maximum range of each object (m).
    object_glass, glass : the glass materials, :class:`SceneIndex`'s arrays of the same names.
    """

    mounts: np.ndarray
    vcos: np.ndarray
    vsin: np.ndarray
    beam_angle: np.ndarray
    frac: np.ndarray
    params: np.ndarray
    seg: np.ndarray
    seg_object: np.ndarray
    seg_facing: np.ndarray
    circle: np.ndarray
    circle_object: np.ndarray
    grid: np.ndarray
    cell_start: np.ndarray
    cell_items: np.ndarray
    vseg: np.ndarray
    vol_start: np.ndarray
    vol_bbox: np.ndarray
    vol_density: np.ndarray
    vol_object: np.ndarray
    box: np.ndarray
    box_object: np.ndarray
    disc: np.ndarray
    disc_object: np.ndarray
    object_kind: np.ndarray
    object_rmax: np.ndarray
    object_glass: np.ndarray
    glass: np.ndarray


# ------------------------------------------------------------------------------ the kernel's records
#
# Small records of arrays and scalars the kernel's stages share (numba named tuples: built inside the
# kernel, read by field name, as cheap as the locals they replace).


class _Rays(NamedTuple):
    """World-frame beam origins (m) and unit directions of a frame, each (S, B) (:func:`beam_rays`)."""

    ox: np.ndarray
    oy: np.ndarray
    dx: np.ndarray
    dy: np.ndarray


class _Frame(NamedTuple):
    """The frame's times and start pose: ``t0``, ``sweep`` (s), ``yaw0`` the start yaw and ``dyaw`` the
    turn over the sweep (rad), ``vdisp`` the vehicle's displacement over the sweep (m), ``c_ref0``,
    ``s_ref0`` cos and sin of ``yaw0`` (the vehicle frame the returns are reported in)."""

    t0: float
    sweep: float
    yaw0: float
    dyaw: float
    vdisp: float
    c_ref0: float
    s_ref0: float


class _Candidates(NamedTuple):
    """The primitives within reach of a frame: indices into the scene's tables and how many of each
    (only the first ``n_*`` entries are valid); segments and circles ordered near to far."""

    seg: np.ndarray
    n_seg: int
    circle: np.ndarray
    n_circle: int
    vol: np.ndarray
    n_vol: int
    box: np.ndarray
    n_box: int
    disc: np.ndarray
    n_disc: int


class _Fan(NamedTuple):
    """One sensor's fan at mid-sweep, the frame every angular span is measured in.

    ``cx, cy`` the sensor origin at the middle beam (m), ``cref, sref`` cos and sin of its heading;
    ``negpsi`` (B,) minus each beam's angle relative to that heading (increasing), ``step`` its spacing
    when uniform (else 0); ``disp`` bounds how far the beam origins move from ``cx, cy`` (m); ``lim`` the
    farthest a hit can be (m); ``wedge`` says the fan is narrower than pi, with ``(Lx, Ly)``, ``(Rx, Ry)``
    the unit directions of its leftmost and rightmost beams.
    """

    cx: float
    cy: float
    cref: float
    sref: float
    negpsi: np.ndarray
    step: float
    disp: float
    lim: float
    wedge: bool
    Lx: float
    Ly: float
    Rx: float
    Ry: float


class _Depth(NamedTuple):
    """The depth buffer of one sensor, each (B,): the nearest solid hit of every beam.

    ``best`` its distance (m, inf: none), ``kind`` 1 segment, 2 circle, 3 box, 4 disc, ``idx`` its row
    in that table, ``nx, ny`` the world normal of a mobile hit. After a glass pane (:func:`_glass_beams`)
    ``best`` is the length of the beam's path, ``kind`` 5, ``idx`` the object id of the hit beyond the
    pane and ``nx, ny`` the normal it is reported with; ``glass`` (B,) says what the beam did at a pane
    (``GLASS_*``) and ``pane`` (B,) how far the pane is (m). In a scene without glass those two are
    (1,) and never read.
    """

    best: np.ndarray
    kind: np.ndarray
    idx: np.ndarray
    nx: np.ndarray
    ny: np.ndarray
    glass: np.ndarray
    pane: np.ndarray


class _Crossings(NamedTuple):
    """Volume-edge crossings of every beam of one sensor: ``n`` (B,) how many, ``t, v`` (B, MAX_CROSSINGS)
    their distances (m) and volumes, ``overflow`` (B,) whether farther ones were dropped. ``state`` (K,)
    per volume 0 outside, 1 inside (the sensor at mid-sweep), 2 decided per beam by crossing parity;
    ``inside`` lists the volumes of state 1."""

    n: np.ndarray
    t: np.ndarray
    v: np.ndarray
    overflow: np.ndarray
    state: np.ndarray
    inside: np.ndarray


class _Walk(NamedTuple):
    """Scratch of one beam's walk through its volumes: its crossings sorted (``lt``, ``lv``), the volumes
    it meets (``vlist``, ``vinside``), and the resulting intervals ``lo, hi`` (m) with their total
    density ``lam`` (1/m) and the object ``obj`` they are reported as."""

    lt: np.ndarray
    lv: np.ndarray
    vlist: np.ndarray
    vinside: np.ndarray
    lo: np.ndarray
    hi: np.ndarray
    lam: np.ndarray
    obj: np.ndarray


class _Echoes(NamedTuple):
    """One beam's echo candidates, near to far: range (m), object, and whether it is the solid hit."""

    r: np.ndarray
    obj: np.ndarray
    solid: np.ndarray


class _Work(NamedTuple):
    """The work arrays of one sensor, reused by the next: its depth buffer, crossings, one beam's walk
    and echoes, ``negpsi`` (B,) for its :class:`_Fan`, and ``ranges`` (3, 2) for :func:`_spans`."""

    depth: _Depth
    cross: _Crossings
    walk: _Walk
    echoes: _Echoes
    negpsi: np.ndarray
    ranges: np.ndarray


class _Returns(NamedTuple):
    """The frame's returns as they are reported (see :func:`cast_frame`'s Returns), ``cap`` rows each."""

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


# ------------------------------------------------------------------- stage 2: candidates within reach


@njit(cache=True, inline="always")
def _query_radius(pose0, pose1, mounts, reach):
    """How far from the start pose the frame's geometry can matter: (vehicle displacement over the
    sweep, query radius), m. The beam origins move by at most the displacement."""
    vdisp = math.hypot(pose1[0] - pose0[0], pose1[1] - pose0[1])
    mount_r = 0.0
    for j in range(mounts.shape[0]):
        mount_r = max(mount_r, math.hypot(mounts[j, 0], mounts[j, 1]))
    return vdisp, reach + vdisp + mount_r + 1.0


@njit(cache=True, inline="always")
def _static_candidates(vx0, vy0, qr, seg, circle, grid, cell_start, cell_items):
    """Static segments and circles within ``qr`` of (vx0, vy0), from the grid cells of the query square,
    each ordered near to far: (segments, how many, circles, how many)."""
    NS = seg.shape[0]
    gx0, gy0, cell = grid[0], grid[1], grid[2]
    gnx, gny = int(grid[3]), int(grid[4])
    i0 = max(0, int((vx0 - qr - gx0) // cell))
    i1 = min(gnx - 1, int((vx0 + qr - gx0) // cell))
    j0 = max(0, int((vy0 - qr - gy0) // cell))
    j1 = min(gny - 1, int((vy0 + qr - gy0) // cell))
    nitems = NS + circle.shape[0]
    seen = np.zeros(nitems, dtype=np.bool_)
    cand_seg = np.empty(nitems, dtype=np.int32)
    cand_circ = np.empty(nitems, dtype=np.int32)
    cand_seg_d = np.empty(nitems)
    cand_circ_d = np.empty(nitems)
    ncs = np.int64(0)  # not the literal 0, for which _near_first would be compiled too (see cast_frame)
    ncc = np.int64(0)
    for ci in range(i0, i1 + 1):
        for cj in range(j0, j1 + 1):
            c = ci * gny + cj
            for k in range(cell_start[c], cell_start[c + 1]):
                it = cell_items[k]
                if seen[it]:
                    continue
                seen[it] = True
                if it < NS:
                    d = _point_segment_distance(vx0, vy0, seg[it, 0], seg[it, 1], seg[it, 2], seg[it, 3])
                    if d <= qr:
                        cand_seg[ncs] = it
                        cand_seg_d[ncs] = d
                        ncs += 1
                else:
                    c2 = it - NS
                    d = math.hypot(circle[c2, 0] - vx0, circle[c2, 1] - vy0) - circle[c2, 2]
                    if d <= qr:
                        cand_circ[ncc] = c2
                        cand_circ_d[ncc] = d
                        ncc += 1
    # near to far, so that the depth buffer fills early and far, hidden primitives skip their beams
    return _near_first(cand_seg, cand_seg_d, ncs, qr), ncs, _near_first(cand_circ, cand_circ_d, ncc, qr), ncc


@njit(cache=True, inline="always")
def _volume_candidates(vx0, vy0, qr, vol_bbox):
    """Volumes whose bounding box comes within ``qr`` of (vx0, vy0): (indices, how many)."""
    cand_vol = np.empty(vol_bbox.shape[0], dtype=np.int32)
    ncv = 0
    for v in range(vol_bbox.shape[0]):
        inx = vol_bbox[v, 0] - qr <= vx0 and vx0 <= vol_bbox[v, 2] + qr
        iny = vol_bbox[v, 1] - qr <= vy0 and vy0 <= vol_bbox[v, 3] + qr
        if inx and iny:
            cand_vol[ncv] = v
            ncv += 1
    return cand_vol, ncv


@njit(cache=True, inline="always")
def _mobile_candidates(box, disc, t0, sweep, vx0, vy0, qr):
    """Mobile boxes and discs that exist during the sweep and can come within ``qr`` of (vx0, vy0):
    (boxes, how many, discs, how many)."""
    t_end = t0 + sweep
    tm = t0 + 0.5 * sweep
    cand_box = np.empty(box.shape[0], dtype=np.int32)
    ncb = 0
    for k in range(box.shape[0]):
        if box[k, 8] > t_end or box[k, 9] < t0:
            continue
        x, y, _, _ = _box_pose(box[k], tm)
        far = math.hypot(x - vx0, y - vy0) - math.hypot(box[k, 6], box[k, 7])
        if far - 0.5 * sweep * math.hypot(box[k, 3], box[k, 4]) <= qr:
            cand_box[ncb] = k
            ncb += 1
    cand_disc = np.empty(disc.shape[0], dtype=np.int32)
    ncd = 0
    for k in range(disc.shape[0]):
        if disc[k, 5] > t_end or disc[k, 6] < t0:
            continue
        far = math.hypot(disc[k, 0] + disc[k, 2] * tm - vx0, disc[k, 1] + disc[k, 3] * tm - vy0) - disc[k, 4]
        if far - 0.5 * sweep * math.hypot(disc[k, 2], disc[k, 3]) <= qr:
            cand_disc[ncd] = k
            ncd += 1
    return cand_box, ncb, cand_disc, ncd


# ---------------------------------------------------------------------- the kernel's buffers


@njit(cache=True, inline="always")
def _return_buffers(cap):
    """Room for ``cap`` returns (:class:`_Returns`)."""
    return _Returns(
        np.empty((cap, 2)),
        np.empty(cap),
        np.empty(cap),
        np.empty(cap, dtype=np.int8),
        np.empty(cap, dtype=np.int16),
        np.empty(cap, dtype=np.int8),
        np.empty(cap),
        np.empty(cap, dtype=np.int32),
        np.empty(cap, dtype=np.int16),
        np.empty((cap, 2)),
        np.empty(cap),
    )


@njit(cache=True, inline="always")
def _work_buffers(B, n_vol, max_echoes, n_glass):
    """The :class:`_Work` arrays for ``B`` beams, ``n_vol`` volumes, ``max_echoes`` echoes a beam and
    ``n_glass`` glass panes."""
    bg = B if n_glass > 0 else 1
    depth = _Depth(
        np.empty(B),
        np.empty(B, dtype=np.int8),
        np.empty(B, dtype=np.int32),
        np.empty(B),
        np.empty(B),
        np.zeros(bg, dtype=np.int8),
        np.empty(bg),
    )
    cross = _Crossings(
        np.empty(B, dtype=np.int32),
        np.empty((B, MAX_CROSSINGS)),
        np.empty((B, MAX_CROSSINGS), dtype=np.int32),
        np.zeros(B, dtype=np.bool_),
        np.zeros(max(1, n_vol), dtype=np.int8),
        np.empty(max(1, n_vol), dtype=np.int32),
    )
    walk = _Walk(
        np.empty(MAX_CROSSINGS),
        np.empty(MAX_CROSSINGS, dtype=np.int32),
        np.empty(MAX_CROSSINGS + n_vol, dtype=np.int32),
        np.empty(MAX_CROSSINGS + n_vol, dtype=np.bool_),
        np.empty(MAX_CROSSINGS + 1),
        np.empty(MAX_CROSSINGS + 1),
        np.empty(MAX_CROSSINGS + 1),
        np.empty(MAX_CROSSINGS + 1, dtype=np.int32),
    )
    echoes = _Echoes(
        np.empty(max_echoes), np.empty(max_echoes, dtype=np.int32), np.empty(max_echoes, dtype=np.bool_)
    )
    return _Work(depth, cross, walk, echoes, np.empty(B), np.empty((3, 2), dtype=np.int64))


# ---------------------------------------------------------- stage 2: one sensor's fan at mid-sweep


@njit(cache=True, inline="always")
def _sensor_fan(j, rays, frame, mounts, beam_angle, frac, negpsi, uniform, reach):
    """The :class:`_Fan` of sensor ``j`` (filling ``negpsi``).

    The reference is the sensor origin and heading at the middle beam. The beam directions are yaw(t_i)
    + mount yaw + a_i with yaw(t_i) linear in the sweep fraction, so relative to the reference heading a
    beam's angle is a_i + (frac_i - frac_mid) * dyaw: no trigonometry needed.
    """
    B = negpsi.shape[0]
    im = B // 2
    dyaw = frame.dyaw
    yref = frame.yaw0 + frac[im] * dyaw + mounts[j, 2]
    for i in range(B):
        negpsi[i] = -(beam_angle[i] + (frac[i] - frac[im]) * dyaw)
    step = (negpsi[B - 1] - negpsi[0]) / (B - 1) if uniform and B > 1 else 0.0
    # beam origins stay within the vehicle displacement plus the mount's turn of the reference
    disp = frame.vdisp + math.hypot(mounts[j, 0], mounts[j, 1]) * abs(dyaw)
    # the fan's extreme beam directions, for a cheap half-plane cull before any atan2
    wedge = (negpsi[B - 1] - negpsi[0]) < math.pi - 1e-3
    aL = yref - negpsi[0] + 1e-9
    aR = yref - negpsi[B - 1] - 1e-9
    disp += 1e-9
    return _Fan(
        rays.ox[j, im],
        rays.oy[j, im],
        math.cos(yref),
        math.sin(yref),
        negpsi,
        step,
        disp,
        reach + disp,
        wedge,
        math.cos(aL),
        math.sin(aL),
        math.cos(aR),
        math.sin(aR),
    )


@njit(cache=True, inline="always")
def _clear(depth, cross):
    """Empty the depth buffer and the crossing lists of every beam."""
    for i in range(depth.best.shape[0]):
        depth.best[i] = np.inf
        depth.kind[i] = 0
        cross.n[i] = 0
        cross.overflow[i] = False


# ------------------------------------------------------------ stage 3: the depth buffer, per primitive


@njit(cache=True, inline="always")
def _cast_boxes(j, rays, fan, ranges, t0, sweep, frac, box, cand, n, depth):
    """Mobile boxes into the depth buffer, each at its pose at the beam's time, if it exists then."""
    tm = t0 + 0.5 * sweep
    for q in range(n):
        k = cand[q]
        x, y, _, _ = _box_pose(box[k], tm)
        hl = box[k, 6]
        hw = box[k, 7]
        rad = math.hypot(hl, hw)
        speed = math.hypot(box[k, 3], box[k, 4])
        mdisp = fan.disp + 0.5 * sweep * (speed + rad * abs(box[k, 5])) + 1e-9
        lo, hi, dist = _disc_span(x, y, rad, fan.cx, fan.cy, fan.cref, fan.sref, mdisp)
        if dist > fan.lim + mdisp:
            continue
        nr = _spans(lo, hi, fan.negpsi, ranges, fan.step)
        turning = abs(box[k, 5]) >= 1e-12
        bc = math.cos(box[k, 2])
        bs = math.sin(box[k, 2])
        for rr in range(nr):
            for i in range(ranges[rr, 0], ranges[rr, 1] + 1):
                tb = t0 + frac[i] * sweep
                if tb < box[k, 8] or tb > box[k, 9]:
                    continue
                if turning:
                    bx, by, bc, bs = _box_pose(box[k], tb)
                else:
                    bx = box[k, 0] + box[k, 3] * tb
                    by = box[k, 1] + box[k, 4] * tb
                t, nx, ny = _ray_box(
                    rays.ox[j, i], rays.oy[j, i], rays.dx[j, i], rays.dy[j, i], bx, by, bc, bs, hl, hw
                )
                if t < depth.best[i]:
                    depth.best[i] = t
                    depth.kind[i] = 3
                    depth.idx[i] = k
                    depth.nx[i] = nx
                    depth.ny[i] = ny


@njit(cache=True, inline="always")
def _cast_discs(j, rays, fan, ranges, t0, sweep, frac, disc, cand, n, depth):
    """Mobile discs into the depth buffer, each at its place at the beam's time, if it exists then."""
    tm = t0 + 0.5 * sweep
    for q in range(n):
        k = cand[q]
        r = disc[k, 4]
        speed = math.hypot(disc[k, 2], disc[k, 3])
        mdisp = fan.disp + 0.5 * sweep * speed + 1e-9
        x = disc[k, 0] + disc[k, 2] * tm
        y = disc[k, 1] + disc[k, 3] * tm
        lo, hi, dist = _disc_span(x, y, r, fan.cx, fan.cy, fan.cref, fan.sref, mdisp)
        if dist > fan.lim + mdisp:
            continue
        nr = _spans(lo, hi, fan.negpsi, ranges, fan.step)
        for rr in range(nr):
            for i in range(ranges[rr, 0], ranges[rr, 1] + 1):
                tb = t0 + frac[i] * sweep
                if tb < disc[k, 5] or tb > disc[k, 6]:
                    continue
                x = disc[k, 0] + disc[k, 2] * tb
                y = disc[k, 1] + disc[k, 3] * tb
                t = _ray_circle(rays.ox[j, i], rays.oy[j, i], rays.dx[j, i], rays.dy[j, i], x, y, r)
                if t < depth.best[i]:
                    depth.best[i] = t
                    depth.kind[i] = 4
                    depth.idx[i] = k
                    hx = rays.ox[j, i] + t * rays.dx[j, i] - x
                    hy = rays.oy[j, i] + t * rays.dy[j, i] - y
                    depth.nx[i] = hx / r
                    depth.ny[i] = hy / r


@njit(cache=True, inline="always")
def _cast_segments(j, rays, fan, ranges, seg, seg_facing, cand, n, depth):
    """Static segments into the depth buffer, near to far; back faces and segments outside the fan are
    skipped before any trigonometry, and a beam with a nearer hit already skips the segment."""
    disp = fan.disp
    for q in range(n):
        k = cand[q]
        px = seg[k, 0]
        py = seg[k, 1]
        qx = seg[k, 2]
        qy = seg[k, 3]
        fx = seg_facing[k, 0]
        fy = seg_facing[k, 1]
        if (fan.cx - px) * fx + (fan.cy - py) * fy < -disp:
            continue  # back face of a closed polygon: a front face is always nearer
        if fan.wedge and _outside_wedge(
            px - fan.cx, py - fan.cy, qx - fan.cx, qy - fan.cy, fan.Lx, fan.Ly, fan.Rx, fan.Ry, disp
        ):
            continue
        lo, hi, dist = _segment_span(px, py, qx, qy, fan.cx, fan.cy, fan.cref, fan.sref, disp)
        if dist > fan.lim:
            continue
        dmin = dist - disp
        ex = qx - px
        ey = qy - py
        nr = _spans(lo, hi, fan.negpsi, ranges, fan.step)
        for rr in range(nr):
            for i in range(ranges[rr, 0], ranges[rr, 1] + 1):
                if depth.best[i] <= dmin:
                    continue  # a nearer hit already: this segment cannot win this beam
                t = _ray_segment(rays.ox[j, i], rays.oy[j, i], rays.dx[j, i], rays.dy[j, i], px, py, ex, ey)
                if t < depth.best[i]:
                    depth.best[i] = t
                    depth.kind[i] = 1
                    depth.idx[i] = k


@njit(cache=True, inline="always")
def _cast_circles(j, rays, fan, ranges, circle, cand, n, depth):
    """Static circles into the depth buffer, near to far, like :func:`_cast_segments`."""
    disp = fan.disp
    for q in range(n):
        k = cand[q]
        x = circle[k, 0]
        y = circle[k, 1]
        r = circle[k, 2]
        if fan.wedge and _outside_wedge(
            x - fan.cx, y - fan.cy, x - fan.cx, y - fan.cy, fan.Lx, fan.Ly, fan.Rx, fan.Ry, disp + r
        ):
            continue
        lo, hi, dist = _disc_span(x, y, r, fan.cx, fan.cy, fan.cref, fan.sref, disp)
        if dist > fan.lim:
            continue
        dmin = dist - disp
        nr = _spans(lo, hi, fan.negpsi, ranges, fan.step)
        for rr in range(nr):
            for i in range(ranges[rr, 0], ranges[rr, 1] + 1):
                if depth.best[i] <= dmin:
                    continue
                t = _ray_circle(rays.ox[j, i], rays.oy[j, i], rays.dx[j, i], rays.dy[j, i], x, y, r)
                if t < depth.best[i]:
                    depth.best[i] = t
                    depth.kind[i] = 2
                    depth.idx[i] = k


# ------------------------------------------------------------------- stage 3b: glass panes


@njit(cache=True, inline="always")
def _first_hit(ox, oy, dx, dy, skip, tb, cand, tbeam):
    """The nearest hit of the ray from (ox, oy) along (dx, dy) among the frame's candidates (the mobile
    ones at the beam's time ``tbeam``), segment ``skip`` left out: (distance in m or inf, object id, world
    unit normal of the surface hit, either side)."""
    best = np.inf
    obj = -1
    nx = 0.0
    ny = 0.0
    for q in range(cand.n_seg):
        k = cand.seg[q]
        if k == skip:
            continue
        px = tb.seg[k, 0]
        py = tb.seg[k, 1]
        t = _ray_segment(ox, oy, dx, dy, px, py, tb.seg[k, 2] - px, tb.seg[k, 3] - py)
        if t < best:
            best = t
            obj = tb.seg_object[k]
            nx = tb.seg_facing[k, 2]
            ny = tb.seg_facing[k, 3]
    for q in range(cand.n_circle):
        k = cand.circle[q]
        r = tb.circle[k, 2]
        t = _ray_circle(ox, oy, dx, dy, tb.circle[k, 0], tb.circle[k, 1], r)
        if t < best:
            best = t
            obj = tb.circle_object[k]
            nx = (ox + t * dx - tb.circle[k, 0]) / r
            ny = (oy + t * dy - tb.circle[k, 1]) / r
    for q in range(cand.n_box):
        k = cand.box[q]
        if tbeam < tb.box[k, 8] or tbeam > tb.box[k, 9]:
            continue
        bx, by, bc, bs = _box_pose(tb.box[k], tbeam)
        t, bnx, bny = _ray_box(ox, oy, dx, dy, bx, by, bc, bs, tb.box[k, 6], tb.box[k, 7])
        if t < best:
            best = t
            obj = tb.box_object[k]
            nx = bnx
            ny = bny
    for q in range(cand.n_disc):
        k = cand.disc[q]
        if tbeam < tb.disc[k, 5] or tbeam > tb.disc[k, 6]:
            continue
        x = tb.disc[k, 0] + tb.disc[k, 2] * tbeam
        y = tb.disc[k, 1] + tb.disc[k, 3] * tbeam
        r = tb.disc[k, 4]
        t = _ray_circle(ox, oy, dx, dy, x, y, r)
        if t < best:
            best = t
            obj = tb.disc_object[k]
            nx = (ox + t * dx - x) / r
            ny = (oy + t * dy - y) / r
    return best, obj, nx, ny


@njit(cache=True, inline="always")
def _glass_beams(j, rng, rays, frame, tb, cand, depth):
    """What each beam of sensor ``j`` whose nearest hit is a glass pane does there (one uniform a beam):
    it returns from the pane, passes through it, or is reflected (see :class:`scenes.model.Glass`).

    A beam that goes on is cast again from its point on the pane, straight on or along the mirrored
    direction, against every candidate but the pane's segment (a bounce limit of 1: the next surface
    returns it, glass or not). Its depth-buffer entry becomes the path's length (so a mirror phantom lies
    on the straight extension of the beam, behind the pane), the object hit and the normal it is reported
    with (a phantom's: the real one mirrored in the pane); a beam that then hits nothing has no solid hit.
    Fills ``depth.glass`` and ``depth.pane``; returns the advanced stream state ``rng``.
    """
    rs = rng[0]
    for i in range(depth.best.shape[0]):
        depth.glass[i] = GLASS_NONE
        if depth.kind[i] != 1:
            continue
        k = depth.idx[i]
        g = tb.object_glass[tb.seg_object[k]]
        if g < 0:
            continue
        t1 = depth.best[i]
        ox = rays.ox[j, i]
        oy = rays.oy[j, i]
        dx = rays.dx[j, i]
        dy = rays.dy[j, i]
        pnx = tb.seg_facing[k, 2]
        pny = tb.seg_facing[k, 3]
        dn = dx * pnx + dy * pny
        c = min(1.0, abs(dn))
        p_pane = tb.glass[g, 0] * c ** tb.glass[g, 1]
        refl = tb.glass[g, 2] + (1.0 - tb.glass[g, 2]) * (1.0 - c) ** 5
        rs += GOLDEN
        u = _to_unit(_mix(rs))
        depth.pane[i] = t1
        if u < p_pane:
            depth.glass[i] = GLASS_PANE
            continue
        hx = ox + t1 * dx
        hy = oy + t1 * dy
        tbeam = frame.t0 + tb.frac[i] * frame.sweep
        if u < p_pane + (1.0 - p_pane) * refl:
            rdx = dx - 2.0 * dn * pnx
            rdy = dy - 2.0 * dn * pny
            t2, obj, nx, ny = _first_hit(hx, hy, rdx, rdy, k, tb, cand, tbeam)
            if nx * rdx + ny * rdy > 0.0:  # toward the reflected ray, then mirrored in the pane
                nx = -nx
                ny = -ny
            nd = nx * pnx + ny * pny
            nx = nx - 2.0 * nd * pnx
            ny = ny - 2.0 * nd * pny
            depth.glass[i] = GLASS_MIRROR
        else:
            t2, obj, nx, ny = _first_hit(hx, hy, dx, dy, k, tb, cand, tbeam)
            depth.glass[i] = GLASS_THROUGH
        if t2 == np.inf:
            depth.best[i] = np.inf
            depth.kind[i] = 0
        else:
            depth.best[i] = t1 + t2
            depth.kind[i] = 5
            depth.idx[i] = obj
            depth.nx[i] = nx
            depth.ny[i] = ny
    return (rs, rng[1], rng[2])


# --------------------------------------------------------- stage 4: volumes, their edges' crossings


@njit(cache=True, inline="always")
def _volume_state(v, fan, vseg, vol_start):
    """Whether the sensor (at mid-sweep) is inside volume ``v``: 1 inside, 0 outside (point in polygon),
    2 undecided because the boundary passes within ``disp`` of it (the sensor may cross it during the
    sweep: each beam's crossing parity decides)."""
    near = np.inf
    odd = False
    for k in range(vol_start[v], vol_start[v + 1]):
        px = vseg[k, 0]
        py = vseg[k, 1]
        qx = vseg[k, 2]
        qy = vseg[k, 3]
        near = min(near, _point_segment_distance(fan.cx, fan.cy, px, py, qx, qy))
        if (py > fan.cy) != (qy > fan.cy) and fan.cx < px + (fan.cy - py) * (qx - px) / (qy - py):
            odd = not odd
    if near <= fan.disp * 1.000001 + 1e-9:
        return 2
    return 1 if odd else 0


@njit(cache=True, inline="always")
def _record_crossing(cross, i, t, v):
    """Add a crossing of volume ``v`` at ``t`` to beam ``i``; past MAX_CROSSINGS keep the nearest ones
    (the walk then stops at the farthest kept one)."""
    c = cross.n[i]
    if c < MAX_CROSSINGS:
        cross.t[i, c] = t
        cross.v[i, c] = v
        cross.n[i] = c + 1
    else:
        far = 0
        for a in range(1, MAX_CROSSINGS):
            if cross.t[i, a] > cross.t[i, far]:
                far = a
        if t < cross.t[i, far]:
            cross.t[i, far] = t
            cross.v[i, far] = v
        cross.overflow[i] = True


@njit(cache=True, inline="always")
def _volume_crossings(j, rays, fan, ranges, vseg, vol_start, vol_density, cand, n, max_range, best, cross):
    """The inside state of every candidate volume and where its edges cross each beam.

    Known volumes only need the crossings nearer than the beam's solid hit (and max range). Returns
    (how many volumes the sensor is inside, their total density in 1/m), listing them in
    ``cross.inside``.
    """
    n_inside = 0
    lam_inside = 0.0
    for q in range(n):
        v = cand[q]
        st = _volume_state(v, fan, vseg, vol_start)
        cross.state[v] = st
        if st == 1:
            cross.inside[n_inside] = v
            n_inside += 1
            lam_inside += vol_density[v]
        parity = st == 2
        for k in range(vol_start[v], vol_start[v + 1]):
            px = vseg[k, 0]
            py = vseg[k, 1]
            qx = vseg[k, 2]
            qy = vseg[k, 3]
            if fan.wedge and _outside_wedge(
                px - fan.cx, py - fan.cy, qx - fan.cx, qy - fan.cy, fan.Lx, fan.Ly, fan.Rx, fan.Ry, fan.disp
            ):
                continue
            lo, hi, dist = _segment_span(px, py, qx, qy, fan.cx, fan.cy, fan.cref, fan.sref, fan.disp)
            if not parity and dist - fan.disp > max_range:
                continue
            ex = qx - px
            ey = qy - py
            nr = _spans(lo, hi, fan.negpsi, ranges, fan.step)
            for rr in range(nr):
                for i in range(ranges[rr, 0], ranges[rr, 1] + 1):
                    t = _ray_segment(
                        rays.ox[j, i], rays.oy[j, i], rays.dx[j, i], rays.dy[j, i], px, py, ex, ey
                    )
                    if t == np.inf or (not parity and (t >= best[i] or t >= max_range)):
                        continue
                    _record_crossing(cross, i, t, v)
    return n_inside, lam_inside


@njit(cache=True, inline="always")
def _sort_crossings(i, cross, walk):
    """Beam ``i``'s crossings into ``walk.lt`` (distance) and ``walk.lv`` (volume), sorted near to far
    (insertion sort: a handful of crossings); returns how many."""
    n = cross.n[i]
    for a in range(n):
        walk.lt[a] = cross.t[i, a]
        walk.lv[a] = cross.v[i, a]
    for a in range(1, n):
        tv = walk.lt[a]
        vv = walk.lv[a]
        b = a - 1
        while b >= 0 and walk.lt[b] > tv:
            walk.lt[b + 1] = walk.lt[b]
            walk.lv[b + 1] = walk.lv[b]
            b -= 1
        walk.lt[b + 1] = tv
        walk.lv[b + 1] = vv
    return n


@njit(cache=True, inline="always")
def _beam_volumes(n, cross, n_inside, walk):
    """The volumes a beam meets into ``walk.vlist`` (those the sensor is inside first, then those its
    ``n`` sorted crossings name) with whether its origin is inside each, ``walk.vinside``: known for the
    volumes of state 0 or 1, else the parity of the beam's crossings. Returns how many volumes."""
    nv = 0
    for a in range(n_inside):
        walk.vlist[nv] = cross.inside[a]
        nv += 1
    for a in range(n):
        found = -1
        for b in range(nv):
            if walk.vlist[b] == walk.lv[a]:
                found = b
        if found < 0:
            walk.vlist[nv] = walk.lv[a]
            walk.vinside[nv] = False
            found = nv
            nv += 1
        walk.vinside[found] = not walk.vinside[found]  # parity: odd means the origin is inside
    for b in range(nv):
        st = cross.state[walk.vlist[b]]
        if st != 2:
            walk.vinside[b] = st == 1
    return nv


@njit(cache=True, inline="always")
def _walk_volumes(i, limit, cross, n_inside, tb, walk):
    """The general walk of beam ``i`` through its volumes up to ``limit``: its crossings sorted, each
    volume's inside state by parity (or known), and the intervals where the pulse is inside at least
    one (overlapping volumes add their densities). Returns how many intervals it wrote into ``walk``."""
    n = _sort_crossings(i, cross, walk)
    nv = _beam_volumes(n, cross, n_inside, walk)
    if cross.overflow[i] and n > 0:
        limit = min(limit, walk.lt[n - 1])
    niv = 0
    pos = 0.0
    for a in range(n + 1):
        end = walk.lt[a] if a < n else np.inf
        if end > limit:
            end = limit
        lam = 0.0
        vid = -1
        for b in range(nv):
            if walk.vinside[b]:
                lam += tb.vol_density[walk.vlist[b]]
                if vid < 0:
                    vid = walk.vlist[b]
        if lam > 0.0 and end > pos:
            walk.lo[niv] = pos
            walk.hi[niv] = end
            walk.lam[niv] = lam
            walk.obj[niv] = tb.vol_object[vid]
            niv += 1
        if a < n:
            for b in range(nv):
                if walk.vlist[b] == walk.lv[a]:
                    walk.vinside[b] = not walk.vinside[b]
            pos = walk.lt[a]
        if end >= limit:
            break
    return niv


@njit(cache=True, inline="always")
def _volume_intervals(i, solid, max_range, cross, n_inside, lam_inside, tb, walk):
    """Beam ``i``'s volume intervals (start, end, rate, object) near to far, in ``walk``; returns how many.

    Two fast paths (the sensor inside volumes that the beam does not leave; one crossing of a known
    volume) write the same intervals as the general walk (:func:`_walk_volumes`).
    """
    n = cross.n[i]
    if n == 0 and n_inside > 0:
        # fast path: the sensor is inside volumes and the beam leaves none before its limit
        walk.lo[0] = 0.0
        walk.hi[0] = min(solid, max_range)
        walk.lam[0] = lam_inside
        walk.obj[0] = tb.vol_object[cross.inside[0]]
        return 1
    if (
        n == 1
        and not cross.overflow[i]
        and cross.state[cross.v[i, 0]] != 2
        and (n_inside == 0 or (n_inside == 1 and cross.v[i, 0] == cross.inside[0]))
    ):
        # fast path: one crossing of a known volume, leaving the one the sensor is in or entering one
        v = cross.v[i, 0]
        walk.lo[0] = 0.0
        walk.hi[0] = min(solid, max_range)
        if n_inside == 1:
            walk.hi[0] = min(walk.hi[0], cross.t[i, 0])
        else:
            walk.lo[0] = cross.t[i, 0]
        walk.lam[0] = tb.vol_density[v]
        walk.obj[0] = tb.vol_object[v]
        return 1
    if n > 0 or n_inside > 0:
        return _walk_volumes(i, min(solid, max_range), cross, n_inside, tb, walk)
    return 0


@njit(cache=True, inline="always")
def _volume_echoes(rs, walk, niv, max_echoes, gap, echoes):
    """Beer-Lambert along the intervals: the distance to the next echo is exponential (inversion of one
    uniform); after an echo the pulse goes on and the next one is at least ``gap`` farther. (One loop for
    every path, so the fast paths make the same draws as the general walk.)

    Returns the advanced counter ``rs``, the number of echoes written and where the next may start (m).
    """
    ne = 0
    s_next = 0.0
    for a in range(niv):
        z = max(walk.lo[a], s_next)
        end = walk.hi[a]
        lam = walk.lam[a]
        while z < end and ne < max_echoes:
            rs += GOLDEN
            z += -math.log(1.0 - _to_unit(_mix(rs))) / lam
            if z >= end:
                break
            e = np.uint64(ne)  # unsigned: no negative-index wraparound (see _render_sensor)
            echoes.r[e] = z
            echoes.obj[e] = walk.obj[a]
            echoes.solid[e] = False
            ne += 1
            z += gap
            s_next = z
    return rs, ne, s_next


# ------------------------------------------------------------------- stage 5: the returns of a beam


@njit(cache=True, inline="always")
def _hit_object(kind, k, tb):
    """The object id of depth-buffer hit ``k`` of ``kind`` (1 segment, 2 circle, 3 box, 4 disc, 5 the
    object ``k`` itself, beyond a glass pane)."""
    if kind == 1:
        return tb.seg_object[k]
    if kind == 2:
        return tb.circle_object[k]
    if kind == 3:
        return tb.box_object[k]
    if kind == 4:
        return tb.disc_object[k]
    return k


@njit(cache=True, inline="always")
def _solid_normal(j, i, solid, rays, depth, tb):
    """World unit normal of beam ``i``'s solid hit at ``solid`` m, turned toward the sensor, and the
    cosine of its incidence: (nx, ny, cos)."""
    kind = depth.kind[i]
    k = depth.idx[i]
    if kind == 1:
        wnx = tb.seg_facing[k, 2]
        wny = tb.seg_facing[k, 3]
    elif kind == 2:
        wnx = (rays.ox[j, i] + solid * rays.dx[j, i] - tb.circle[k, 0]) / tb.circle[k, 2]
        wny = (rays.oy[j, i] + solid * rays.dy[j, i] - tb.circle[k, 1]) / tb.circle[k, 2]
    else:
        wnx = depth.nx[i]
        wny = depth.ny[i]
    dot = wnx * rays.dx[j, i] + wny * rays.dy[j, i]
    if dot > 0.0:
        wnx = -wnx
        wny = -wny
        dot = -dot
    return wnx, wny, min(1.0, -dot)


@njit(cache=True, inline="always")
def _beam_echoes(i, rs, tb, p, work, n_inside, lam_inside, has_glass):
    """Echo candidates of beam ``i``, near to far, into ``work.echoes``: the volume echoes, then the solid
    hit (the last echo, if the pulse gets that far; a beam reflected by a glass pane meets volumes only
    up to the pane). Returns (the advanced counter ``rs``, how many echoes, the solid hit's distance in m
    or inf)."""
    depth = work.depth
    echoes = work.echoes
    max_echoes = int(p.max_echoes)
    solid = depth.best[i]
    if solid > p.max_range:
        solid = np.inf
    vlimit = solid
    if has_glass and depth.glass[i] == GLASS_MIRROR:
        vlimit = min(solid, depth.pane[i])
    niv = _volume_intervals(i, vlimit, p.max_range, work.cross, n_inside, lam_inside, tb, work.walk)
    rs, ne, s_next = _volume_echoes(rs, work.walk, niv, max_echoes, p.echo_gap, echoes)
    if solid < np.inf and ne < max_echoes and solid >= s_next:
        e = np.uint64(ne)  # unsigned: no negative-index wraparound (see _render_sensor)
        echoes.r[e] = solid
        echoes.solid[e] = True
        echoes.obj[e] = _hit_object(depth.kind[i], depth.idx[i], tb)
        ne += 1
    return rs, ne, solid


@njit(cache=True, inline="always")
def _report_echoes(j, i, ne, solid, rng, frame, tb, p, rays, work, out, n_out):
    """Report the echoes of beam ``i`` of sensor ``j`` that the sensor sees into ``out`` from row ``n_out``.

    An echo is reported if it lies within ``[min_range, r_max(object)]``, survives the random dropout and
    (a solid one) its incidence is below the grazing limit; its range gets gaussian noise and quantization,
    and it is placed in the vehicle frame with the mount pose only (normals: in the vehicle frame at
    ``t0``). The solid echo of a beam that went through a glass pane, or was reflected by one, is of
    kind ``glass-through`` or ``glass-phantom``. ``rng`` is the stream's state (counter, whether a second
    normal is spare, that normal). Returns (the advanced ``rng``, the next free row).
    """
    rs, has_spare, spare_v = rng
    echoes = work.echoes
    has_glass = tb.glass.shape[0] > 0
    # solid normal (world), toward the sensor
    wnx = np.nan
    wny = np.nan
    cinc = 1.0
    if echoes.solid[ne - 1]:
        wnx, wny, cinc = _solid_normal(j, i, solid, rays, work.depth, tb)
    c_ref0 = frame.c_ref0
    s_ref0 = frame.s_ref0
    mcx = tb.mounts[j, 0]
    mcy = tb.mounts[j, 1]
    echo = 0
    for e in range(ne):
        r = echoes.r[e]
        o = echoes.obj[e]
        if r < p.min_range or r > tb.object_rmax[o]:
            continue
        if p.dropout > 0.0:
            rs += GOLDEN
            if _to_unit(_mix(rs)) < p.dropout:
                continue
        if echoes.solid[e] and cinc < p.cos_grazing_limit:
            continue
        if p.range_noise > 0.0:
            if has_spare:
                has_spare = False
                g = spare_v
            else:
                rs, g, spare_v = _gauss2(rs)
                has_spare = True
            r = r + p.range_noise * g
        if p.quantization > 0.0:
            r = math.floor(r / p.quantization + 0.5) * p.quantization
        row = np.uint64(n_out)  # unsigned: no negative-index wraparound per column (see _render_sensor)
        out.xy[row, 0] = mcx + r * tb.vcos[j, i]
        out.xy[row, 1] = mcy + r * tb.vsin[j, i]
        out.range[row] = r
        out.angle[row] = tb.beam_angle[i]
        out.sensor[row] = j
        out.beam[row] = i
        out.echo[row] = echo
        out.stamp[row] = frame.t0 + tb.frac[i] * frame.sweep
        out.object[row] = o
        out.kind[row] = tb.object_kind[o]
        if has_glass and echoes.solid[e]:
            mode = work.depth.glass[i]
            if mode == GLASS_THROUGH:
                out.kind[row] = KIND_GLASS_THROUGH
            elif mode == GLASS_MIRROR:
                out.kind[row] = KIND_GLASS_PHANTOM
        if echoes.solid[e]:
            out.normal[row, 0] = c_ref0 * wnx + s_ref0 * wny
            out.normal[row, 1] = -s_ref0 * wnx + c_ref0 * wny
            out.incidence[row] = cinc
        else:
            out.normal[row, 0] = np.nan
            out.normal[row, 1] = np.nan
            out.incidence[row] = np.nan
        n_out += 1
        echo += 1
    return (rs, has_spare, spare_v), n_out


# ---------------------------------------------------------------------------------------- the kernel


@njit(cache=True, error_model="numpy", _nrt=False)
def _render_sensor(j, rng, n_out, frame, tb, p, rays, cand, work, out):
    """Steps 2 to 5 for sensor ``j``: its returns into ``out`` from row ``n_out``.

    Its stages are inlined here, in a function without reference counting (``_nrt=False``: it allocates
    nothing), so that reading the records' arrays in the loops costs nothing. Returns (the advanced
    stream state ``rng``, the next free row).

    The records' arrays arrive as separate arguments, so the compiler does not know what it knew of the
    arrays the single long kernel allocated itself: that the eleven columns of ``out`` (and the three of
    ``work.echoes``) have one length. Numba wraps a negative signed index (a compare and a select against
    the array's length), and on every return that was eleven loads and selects where the long kernel had
    one: the static-geometry path ran 13-19 % slower. Rows of ``out`` and ``work.echoes`` are therefore
    written through an unsigned index (``np.uint64``), which numba does not wrap.
    """
    depth = work.depth
    cross = work.cross
    ranges = work.ranges
    # 2. the sensor's fan at mid-sweep, where the candidates' angular spans are measured
    fan = _sensor_fan(
        j, rays, frame, tb.mounts, tb.beam_angle, tb.frac, work.negpsi, p.uniform_fan > 0.0, p.reach
    )
    _clear(depth, cross)
    # 3. depth buffer: the nearest solid hit of each beam
    _cast_boxes(j, rays, fan, ranges, frame.t0, frame.sweep, tb.frac, tb.box, cand.box, cand.n_box, depth)
    _cast_discs(j, rays, fan, ranges, frame.t0, frame.sweep, tb.frac, tb.disc, cand.disc, cand.n_disc, depth)
    _cast_segments(j, rays, fan, ranges, tb.seg, tb.seg_facing, cand.seg, cand.n_seg, depth)
    _cast_circles(j, rays, fan, ranges, tb.circle, cand.circle, cand.n_circle, depth)
    has_glass = tb.glass.shape[0] > 0
    if has_glass:  # 3b. glass panes: a return from the pane, through it, or a mirror phantom
        rng = _glass_beams(j, rng, rays, frame, tb, cand, depth)
    # 4. volumes: the inside state and the edge crossings of each beam
    n_inside, lam_inside = _volume_crossings(
        j,
        rays,
        fan,
        ranges,
        tb.vseg,
        tb.vol_start,
        tb.vol_density,
        cand.vol,
        cand.n_vol,
        p.max_range,
        depth.best,
        cross,
    )
    # 4-5. echoes and returns of each beam
    for i in range(depth.best.shape[0]):
        rs, ne, solid = _beam_echoes(i, rng[0], tb, p, work, n_inside, lam_inside, has_glass)
        rng = (rs, rng[1], rng[2])
        if ne > 0:
            rng, n_out = _report_echoes(j, i, ne, solid, rng, frame, tb, p, rays, work, out, n_out)
    return rng, n_out


@njit(cache=True, inline="always")
def _trimmed(out, m):
    """The first ``m`` returns as the kernel's output tuple, the incidence cosines turned into angles."""
    inc = out.incidence
    for q in range(m):  # a separate pass, so that it vectorizes
        inc[q] = _acos01(inc[q])
    return (
        out.xy[:m].copy(),
        out.range[:m].copy(),
        out.angle[:m].copy(),
        out.sensor[:m].copy(),
        out.beam[:m].copy(),
        out.echo[:m].copy(),
        out.stamp[:m].copy(),
        out.object[:m].copy(),
        out.kind[:m].copy(),
        out.normal[:m].copy(),
        out.incidence[:m].copy(),
    )


# The arrays stay positional parameters: numba's dispatcher types a tuple argument (a CastTables) in
# Python, about 6 us a call (2 % of a frame); CastTables names them and a test holds the order.
@njit(cache=True, error_model="numpy")
def cast_frame(  # noqa: PLR0913, PLR0917
    pose0,
    pose1,
    t0,
    sweep,
    mounts,
    vcos,
    vsin,
    beam_angle,
    frac,
    params,
    seg,
    seg_object,
    seg_facing,
    circle,
    circle_object,
    grid,
    cell_start,
    cell_items,
    vseg,
    vol_start,
    vol_bbox,
    vol_density,
    vol_object,
    box,
    box_object,
    disc,
    disc_object,
    object_kind,
    object_rmax,
    object_glass,
    glass,
    seed,
):
    """Render one frame of the whole rig. See the module docstring for the model; the stages below are
    its numbered steps.

    Parameters
    ----------
    pose0, pose1 : (3,) true vehicle poses at the sweep start ``t0`` and end ``t0 + sweep`` (world frame).
    t0, sweep : float seconds, the frame's reference time and the sweep duration.
    mounts : (S, 3) mount poses; vcos, vsin : (S, B) beam directions in the vehicle frame.
    beam_angle : (B,) beam angles in the sensor frame (rad); frac : (B,) sweep fraction of each beam.
    params : (10,) float64, :meth:`CastParams.array` (min_range, range_noise, ... by name there).
    seg ... disc_object : the arrays of :class:`SceneIndex`.
    object_kind : (O,) int16; object_rmax : (O,) reflectivity-limited maximum range of each object (m).
    object_glass, glass : the glass materials (:class:`SceneIndex`).
    (``mounts`` ... ``glass`` are the fields of :class:`CastTables`, in its order.)
    seed : int64, the starting counter of the kernel's splitmix64 stream (its bits read as uint64), e.g.
        :func:`frame_stream` of the frame, advanced past the frame's odometry draws.

    Returns
    -------
    tuple of per-return arrays, ordered by sensor, beam, echo: xy (N, 2) vehicle frame at ``t0`` as the
    sensor reports it, range (N,), angle (N,), sensor (N,) int8, beam (N,) int16, echo (N,) int8,
    stamp (N,), object (N,) int32, kind (N,) int16 (``glass-through`` / ``glass-phantom`` for a return
    beyond a glass pane, whose object is the one hit there), normal (N, 2) vehicle frame at ``t0`` (NaN
    for volumes), incidence (N,) radians between the beam and the normal (NaN for volumes).
    """
    p = _read_params(params)
    tb = CastTables(
        mounts,
        vcos,
        vsin,
        beam_angle,
        frac,
        params,
        seg,
        seg_object,
        seg_facing,
        circle,
        circle_object,
        grid,
        cell_start,
        cell_items,
        vseg,
        vol_start,
        vol_bbox,
        vol_density,
        vol_object,
        box,
        box_object,
        disc,
        disc_object,
        object_kind,
        object_rmax,
        object_glass,
        glass,
    )
    S, B = vcos.shape
    # the splitmix64 counter and the polar method's spare normal (a tuple of locals: registers). Its flag
    # and n_out below start as typed values, not the literals False and 0: numba would first type
    # _render_sensor's call with Literal[bool](False) and Literal[int](0) and compile it for those too
    # (about 30 s of CPU, half the kernel's cold compile), then again for bool and int64, the one it runs
    rng = (np.uint64(seed), np.bool_(False), 0.0)

    # 1. beam rays
    ox, oy, dx, dy = beam_rays(pose0, pose1, mounts, vcos, vsin, frac)
    rays = _Rays(ox, oy, dx, dy)

    # 2. candidates: the static geometry from the grid, volumes and mobile objects within reach
    vdisp, qr = _query_radius(pose0, pose1, mounts, p.reach)
    cand_seg, ncs, cand_circ, ncc = _static_candidates(
        pose0[0], pose0[1], qr, seg, circle, grid, cell_start, cell_items
    )
    cand_vol, ncv = _volume_candidates(pose0[0], pose0[1], qr, vol_bbox)
    cand_box, ncb, cand_disc, ncd = _mobile_candidates(box, disc, t0, sweep, pose0[0], pose0[1], qr)
    cand = _Candidates(cand_seg, ncs, cand_circ, ncc, cand_vol, ncv, cand_box, ncb, cand_disc, ncd)
    frame = _Frame(
        t0, sweep, pose0[2], _wrap(pose1[2] - pose0[2]), vdisp, math.cos(pose0[2]), math.sin(pose0[2])
    )

    max_echoes = int(p.max_echoes)
    out = _return_buffers(S * B * max_echoes)
    work = _work_buffers(B, vol_density.shape[0], max_echoes, glass.shape[0])
    n_out = np.int64(0)
    for j in range(S):  # steps 2 to 5, sensor by sensor
        rng, n_out = _render_sensor(j, rng, n_out, frame, tb, p, rays, cand, work, out)
    return _trimmed(out, n_out)


# ------------------------------------------------------------------------------ the on-disk cache


# ------------------------------------------------------------------------------ reference (shapely)


def shapely_cast(
    ox, oy, dx, dy, scene: Scene, max_dist: float = 200.0, t: float | None = None, quad_segs: int = 4096
):
    """Reference caster: each beam as a shapely LineString intersected with the scene's solid geometry.

    Slow and simple (the approach of the ir-sim simulator); used by the tests and the benchmark. Volumes are
    ignored; mobile objects are placed at time ``t`` (all beams) when given, else left out. Circles are
    polygons of ``4 * quad_segs`` vertices inscribed in them (shapely has no exact circle), so near-tangent
    beams on circles differ from the exact caster.

    Parameters
    ----------
    ox, oy, dx, dy : (N,) beam origins and unit directions, world frame.
    scene : the scene.
    max_dist : beam length, metres.

    Returns
    -------
    (N,) distance to the nearest hit, inf where the beam hits nothing.
    """
    import shapely

    geoms = []
    for obj in scene.static:
        if isinstance(obj, Circle):
            geoms.append(shapely.Point(obj.center).buffer(obj.radius, quad_segs=quad_segs).exterior)
        elif isinstance(obj, Polygon):
            geoms.append(shapely.LinearRing(obj.points))
        else:
            geoms.append(shapely.LineString(obj.points))
    if t is not None:
        for m in scene.mobile:
            if isinstance(m, Box):
                geoms.append(shapely.LinearRing(m.corners_at(t)))
            else:
                geoms.append(shapely.Point(m.center_at(t)).buffer(m.radius, quad_segs=quad_segs).exterior)
    world = shapely.GeometryCollection(geoms) if geoms else shapely.GeometryCollection()
    ox, oy, dx, dy = (np.asarray(a, dtype=np.float64).ravel() for a in (ox, oy, dx, dy))
    starts = np.column_stack([ox, oy])
    ends = starts + max_dist * np.column_stack([dx, dy])
    lines = shapely.linestrings(np.stack([starts, ends], axis=1))
    hits = shapely.intersection(lines, world)
    out = np.full(len(ox), np.inf)
    for k, h in enumerate(hits):
        if h.is_empty:
            continue
        pts = shapely.get_coordinates(h)
        d = np.hypot(pts[:, 0] - ox[k], pts[:, 1] - oy[k])
        d = d[d > EPS]
        if len(d):
            out[k] = d.min()
    return out
