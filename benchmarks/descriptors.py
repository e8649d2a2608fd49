"""Frames per second of the whole descriptor extraction (cluster, characterize, 20 descriptors), 1 thread.

Same frames, same run: :func:`detector.describe` against a straightforward reference a user would write
(scipy ``cKDTree`` ball query per point + union-find, numpy per cluster for the line and the circle,
``scipy.interpolate.make_smoothing_spline`` per cluster, numpy descriptors). The reference follows the same
definitions, so the run also reports how often both give the same element class and descriptor vector.

The last column, ``phys cpu``, is the CPU ms per frame of the three physics descriptors
(:func:`detector.physics.physics_vector`: estimated normals, debiased Cramér-Rao bound, degeneracy) of the
same frames, seen from the vehicle origin.

Usage::

    python benchmarks/descriptors.py [--frames 200] [--reference-frames 40] [--scenes urban kitti01-like]
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402

# run as a script, this folder is first on sys.path, and its slam.py would shadow the slam package (which
# the physics descriptors import)
sys.path = [p for p in sys.path if os.path.abspath(p or ".") != os.path.dirname(os.path.abspath(__file__))]

import numpy as np  # noqa: E402
from scipy.interpolate import make_smoothing_spline  # noqa: E402
from scipy.spatial import cKDTree  # noqa: E402

from detector import DetectorConfig, describe, extract  # noqa: E402
from detector.fit import smoothing_spline, spline_polyline  # noqa: E402
from detector.physics import physics_vector  # noqa: E402


# ------------------------------------------------------------------------------------------- reference
def _find(parent, i):
    while parent[i] != i:
        parent[i] = parent[parent[i]]
        i = parent[i]
    return i


def _deltas(dist, sigma):
    return float(dist.mean()), float((dist < sigma).mean())


def _taubin(p):
    m = p.mean(axis=0)
    x, y = (p - m).T
    z = x * x + y * y
    mxx, myy, mxy = (x * x).mean(), (y * y).mean(), (x * y).mean()
    mxz, myz, mzz = (x * z).mean(), (y * z).mean(), (z * z).mean()
    mz = mxx + myy
    cov, var = mxx * myy - mxy * mxy, mzz - mz * mz
    a3, a2 = 4 * mz, -3 * mz * mz - mzz
    a1 = var * mz + 4 * cov * mz - mxz**2 - myz**2
    a0 = mxz * (mxz * myy - myz * mxy) + myz * (myz * mxx - mxz * mxy) - var * cov
    xr, yr = 0.0, a0
    for _ in range(99):
        dy = a1 + xr * (2 * a2 + 3 * a3 * xr)
        if dy == 0:
            break
        xn = xr - yr / dy
        yn = a0 + xn * (a1 + xn * (a2 + xn * a3))
        if xn == xr or abs(yn) >= abs(yr):
            break
        xr, yr = xn, yn
    det = xr * xr - xr * mz + cov
    if det == 0 or mz <= 0:
        return None
    ux = (mxz * (myy - xr) - myz * mxy) / det / 2
    uy = (myz * (mxx - xr) - mxz * mxy) / det / 2
    return ux + m[0], uy + m[1], np.sqrt(ux * ux + uy * uy + mz)


def _polyline_distance(p, poly):
    """Distance of every point to the polyline (all segments, numpy broadcasting)."""
    a, e = poly[:-1], np.diff(poly, axis=0)
    ll = np.maximum((e * e).sum(1), 1e-300)
    u = np.clip((((p[:, None, :] - a[None]) * e[None]).sum(-1)) / ll, 0.0, 1.0)
    near = a[None] + u[..., None] * e[None]
    return np.sqrt(((near - p[:, None, :]) ** 2).sum(-1)).min(axis=1)


def reference_extract(xy, cfg: DetectorConfig):
    """The straightforward pipeline: returns (element classes, (20,) descriptors)."""
    n = len(xy)
    w = cfg.c * np.sqrt(np.maximum(np.hypot(xy[:, 0], xy[:, 1]), cfg.min_range))
    parent = list(range(n))
    tree = cKDTree(xy) if n else None
    for i in range(n):
        for j in tree.query_ball_point(xy[i], w[i]):
            a, b = _find(parent, i), _find(parent, j)
            if a != b:
                parent[max(a, b)] = min(a, b)
    roots = np.array([_find(parent, i) for i in range(n)], dtype=np.int64)
    clusters = []
    if n:
        _, inv, cnt = np.unique(roots, return_inverse=True, return_counts=True)
        order = np.argsort(inv, kind="stable")
        starts = np.r_[0, np.cumsum(cnt)]
        first = {}
        for k in range(len(cnt)):
            if cnt[k] > cfg.max_isolated:
                idx = order[starts[k] : starts[k + 1]]
                first[k] = idx
        clusters = [first[k] for k in sorted(first, key=lambda k: first[k][0])]
    classes, thetas, circles, sizes = [], [], [], []
    for idx in clusters:
        p = xy[idx]
        c = p.mean(axis=0)
        _, _, vt = np.linalg.svd(p - c, full_matrices=False)
        u = vt[0]
        th = np.arctan2(u[1], u[0]) % np.pi
        dist = np.abs((p - c) @ np.array([-np.sin(th), np.cos(th)]))
        d1, d2 = _deltas(dist, cfg.sigma)
        s = (p - c) @ u
        sizes.append(len(idx))
        thetas.append(th)
        circles.append((np.nan, np.nan, np.nan))
        if d1 <= cfg.tau1 and d2 >= cfg.tau2 and s.max() - s.min() >= cfg.min_line_length:
            classes.append(1)
            continue
        circ = _taubin(p)
        if circ is not None and np.isfinite(circ[2]) and circ[2] <= cfg.circle_max_radius:
            dist = np.abs(np.hypot(p[:, 0] - circ[0], p[:, 1] - circ[1]) - circ[2])
            d1, d2 = _deltas(dist, cfg.sigma)
            circles[-1] = circ
            if d1 <= cfg.tau1 and d2 >= cfg.tau2:
                classes.append(2)
                continue
        uc = c / (np.hypot(*c) or 1.0)
        bear = np.arctan2(uc[0] * p[:, 1] - uc[1] * p[:, 0], uc[0] * p[:, 0] + uc[1] * p[:, 1])
        ps = p[np.argsort(bear)]
        steps = np.maximum(np.hypot(*np.diff(ps, axis=0).T), 1e-3)
        t = np.r_[0.0, np.cumsum(steps)]
        h = max(cfg.spline_bandwidth, cfg.spline_min_neighbours * np.median(steps))
        lam = h**4 * len(p) / t[-1]
        frac = np.arange(cfg.spline_samples) / cfg.spline_samples
        tt = np.r_[(t[:-1, None] + np.diff(t)[:, None] * frac[None, :]).ravel(), t[-1]]
        if len(p) >= 5:
            sx = make_smoothing_spline(t, ps[:, 0], lam=lam)
            sy = make_smoothing_spline(t, ps[:, 1], lam=lam)
            curve = np.c_[sx(tt), sy(tt)]
        else:  # scipy needs 5 points: the compiled spline, sampled the same way
            g, gam = smoothing_spline(t, ps, lam)
            curve = spline_polyline(t, g, gam, cfg.spline_samples)
        dist = _polyline_distance(ps, curve)
        d1, d2 = _deltas(dist, cfg.sigma)
        if d1 <= cfg.smooth_tau1 and d2 >= cfg.smooth_tau2:
            classes.append(3)
        elif d1 <= cfg.noisy_tau1 and d2 >= cfg.noisy_tau2:
            classes.append(4)
        else:
            classes.append(5)
    cls, size = np.array(classes, dtype=int), np.array(sizes)
    d = np.zeros(20)
    d[2], d[3] = n, n - size.sum()
    d[4], d[5] = len(cls), size.sum()
    for k in range(1, 6):
        d[6 + 2 * (k - 1)], d[7 + 2 * (k - 1)] = (cls == k).sum(), size[cls == k].sum()
    th = np.array(thetas)[cls == 1] if len(cls) else np.zeros(0)
    if len(th) >= 2:
        srt = np.sort(th)
        d[0] = np.pi - max(np.diff(srt).max(), srt[0] + np.pi - srt[-1])
        diff = np.abs(th[:, None] - th[None, :]) % np.pi
        diff = np.minimum(diff, np.pi - diff) + np.eye(len(th)) * 10
        par = (diff <= cfg.parallel_tolerance).any(axis=1)
        d[16], d[17] = par.sum(), size[cls == 1][par].sum()
    circ = np.array(circles).reshape(-1, 3)
    big = (cls == 2) & (circ[:, 2] >= cfg.large_radius) if len(cls) else np.zeros(0, bool)
    if big.sum() >= 2:
        cc = circ[big]
        dd = np.hypot(cc[:, None, 0] - cc[None, :, 0], cc[:, None, 1] - cc[None, :, 1])
        d[1] = dd.max()
        rmin = np.minimum(cc[:, None, 2], cc[None, :, 2])
        conc = ((dd <= cfg.concentric_tolerance * rmin) & ~np.eye(len(cc), dtype=bool)).any(axis=1)
        d[18], d[19] = conc.sum(), size[big][conc].sum()
    return cls, d


# ------------------------------------------------------------------------------------------- frames
def load_frames(name: str, count: int, seed: int = 0):
    """``count`` five-sensor frames of scene family ``name`` (vehicle-frame points, float64)."""
    from scenes import make_scene
    from simulator import simulate

    scene = make_scene(name, seed=seed)
    return [np.asarray(f.xy, dtype=np.float64) for f in simulate(scene, seed=seed, frames=count)]


def _timed(fn, items, repeat=1):
    """Best per-item (wall, CPU) seconds of ``fn`` over ``items``, over ``repeat`` passes."""
    wall = cpu = np.inf
    out = None
    for _ in range(repeat):
        w0, c0 = time.perf_counter(), time.process_time()
        out = [fn(x) for x in items]
        wall = min(wall, (time.perf_counter() - w0) / len(items))
        cpu = min(cpu, (time.process_time() - c0) / len(items))
    return wall, cpu, out


def bench(frames, cfg, reference_frames, repeat=3):
    describe(frames[0], config=cfg)  # compile / load the numba cache outside the timing
    fast, fast_cpu, _ = _timed(lambda xy: describe(xy, config=cfg), frames, repeat)
    sub = frames[:reference_frames]
    slow, slow_cpu, ref = _timed(lambda xy: reference_extract(xy, cfg), sub)
    physics_vector(frames[0])  # the physics descriptors (detector.physics) of the same frames
    _, phys_cpu, _ = _timed(physics_vector, frames)
    same_cls = same_d = n_el = 0
    for xy, (cls, d) in zip(sub, ref, strict=True):
        a = extract(xy, config=cfg)
        if len(cls) == len(a.elements):
            same_cls += int((cls == a.elements.cls).sum())
        n_el += len(cls)
        same_d += int(np.allclose(d, a.descriptors, atol=1e-6))
    return {
        "points": float(np.mean([len(f) for f in frames])),
        "fast_ms": fast * 1e3,
        "fast_cpu_ms": fast_cpu * 1e3,
        "fast_fps": 1.0 / fast,
        "ref_ms": slow * 1e3,
        "ref_cpu_ms": slow_cpu * 1e3,
        "ref_fps": 1.0 / slow,
        "speedup": slow / fast,
        "class_agreement": same_cls / max(n_el, 1),
        "descriptor_agreement": same_d / len(sub),
        "physics_cpu_ms": phys_cpu * 1e3,
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=200, help="frames per scene for the fast pipeline")
    ap.add_argument("--reference-frames", type=int, default=40, help="of those, frames for the reference")
    ap.add_argument("--scenes", nargs="+", default=["urban", "kitti01-like"])
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    cfg = DetectorConfig()
    print("wall-clock ms per frame (best pass) and CPU ms (process time), one thread")
    print(f"{'scene':14s} {'pts/frame':>9s} {'ms/frame':>9s} {'cpu ms':>7s} {'frames/s':>9s} {'ref ms':>9s} "
          f"{'ref cpu':>8s} {'ref f/s':>8s} {'speedup':>8s} {'same cls':>8s} {'same D':>7s} "
          f"{'phys cpu':>8s}")  # fmt: skip
    for name in args.scenes:
        frames = load_frames(name, args.frames, args.seed)
        r = bench(frames, cfg, min(args.reference_frames, len(frames)))
        print(
            f"{name:14s} {r['points']:9.0f} {r['fast_ms']:9.3f} {r['fast_cpu_ms']:7.3f} {r['fast_fps']:9.0f} "
            f"{r['ref_ms']:9.2f} {r['ref_cpu_ms']:8.2f} {r['ref_fps']:8.1f} {r['speedup']:8.1f} "
            f"{r['class_agreement']:8.3f} "
            f"{r['descriptor_agreement']:7.3f} {r['physics_cpu_ms']:8.2f}"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
