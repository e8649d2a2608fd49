"""Hand-built scans for the detector tests: analytic point sets and a tiny 360 deg ray caster."""

from __future__ import annotations

import numpy as np


def noisy_line(rng, angle, length=8.0, n=80, noise=0.02, center=(5.0, 3.0)):
    """``n`` points along a segment at incline ``angle`` (rad) through ``center``, Gaussian noise (m)."""
    s = np.linspace(-length / 2, length / 2, n)
    u = np.array([np.cos(angle), np.sin(angle)])
    return np.asarray(center) + np.outer(s, u) + rng.normal(0.0, noise, (n, 2))


def noisy_arc(rng, center=(12.0, -4.0), radius=6.0, a0=2.0, a1=3.5, n=80, noise=0.02):
    """``n`` points on the arc of ``radius`` around ``center`` from angle ``a0`` to ``a1`` (rad)."""
    a = np.linspace(a0, a1, n)
    return np.c_[center[0] + radius * np.cos(a), center[1] + radius * np.sin(a)] + rng.normal(
        0, noise, (n, 2)
    )


def l_corner(rng, n=60, noise=0.02):
    """A building corner seen from the origin: two 3 m legs at right angles meeting at (8, 3)."""
    a = np.c_[np.linspace(5.0, 8.0, n), np.full(n, 3.0)]
    b = np.c_[np.full(n, 8.0), np.linspace(3.0, 0.0, n)]
    return np.r_[a, b[1:]] + rng.normal(0, noise, (2 * n - 1, 2))


def raycast(segments=(), circles=(), origin=(0.0, 0.0), step_deg=0.25, max_range=80.0, noise=0.0, rng=None):
    """Returns of a 360 deg sensor at ``origin`` against segments ((x0, y0, x1, y1), ...) and circles
    ((xc, yc, r), ...); nearest hit per beam, Gaussian range noise ``noise`` (m). (N, 2) points."""
    ang = np.radians(np.arange(-180.0, 180.0, step_deg))
    d = np.c_[np.cos(ang), np.sin(ang)]
    o = np.asarray(origin, dtype=float)
    best = np.full(ang.size, np.inf)
    for x0, y0, x1, y1 in segments:
        e = np.array([x1 - x0, y1 - y0])
        w = np.array([x0, y0]) - o
        den = d[:, 0] * e[1] - d[:, 1] * e[0]
        with np.errstate(divide="ignore", invalid="ignore"):
            t = (w[0] * e[1] - w[1] * e[0]) / den
            u = (w[0] * d[:, 1] - w[1] * d[:, 0]) / den
        ok = (den != 0) & (t > 0) & (u >= 0) & (u <= 1)
        best = np.where(ok & (t < best), t, best)
    for xc, yc, r in circles:
        w = o - np.array([xc, yc])
        b = d @ w
        disc = b * b - (w @ w - r * r)
        sq = np.sqrt(np.maximum(disc, 0.0))
        for t in (-b - sq, -b + sq):
            ok = (disc >= 0) & (t > 1e-9)
            best = np.where(ok & (t < best), t, best)
    hit = best <= max_range
    rr = best[hit]
    if noise and rng is not None:
        rr = rr + rng.normal(0.0, noise, rr.size)
    return o + d[hit] * rr[:, None]
