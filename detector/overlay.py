"""Overlay of the detector's output on a rendered frame (``slamfd render --detector``)."""

from __future__ import annotations

import numpy as np

from .characterize import CIRCLE, CLASS_NAMES, LINE
from .config import DetectorConfig
from .descriptors import extract

#: Matplotlib colour of every class code (isolated points first): none of them near a kind colour of
#: ``simulator.render.KIND_COLORS`` (the returns under the overlay), so every legend entry differs.
CLASS_COLORS = ("black", "mediumblue", "gold", "lime", "aqua", "lightcoral")
#: The class points' marker: squares, where the returns coloured by kind are dots.
CLASS_MARKER = "s"


def draw(ax, frame, to_world=None, config: DetectorConfig | None = None):
    """Draw clusters, fits and classes of ``frame`` on the matplotlib axes ``ax``.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
    frame : object with ``xy`` (N, 2), vehicle frame, m
        A simulated frame (only its points are used: the detector never sees ground truth).
    to_world : callable, optional
        Maps an (M, 2) vehicle-frame array to the axes' frame (e.g. world); identity when None.
    config : DetectorConfig, optional

    Returns
    -------
    SceneAnalysis
        What was drawn.
    """
    tw = to_world or (lambda p: p)
    analysis = extract(np.asarray(frame.xy, dtype=np.float64), config=config)
    el = analysis.elements
    iso = analysis.labels < 0
    if iso.any():
        w = tw(analysis.xy[iso])
        ax.scatter(w[:, 0], w[:, 1], s=2, c=CLASS_COLORS[0], marker=CLASS_MARKER, label="isolated", zorder=3)
    seen = set()
    for j in range(len(el)):
        code = int(el.cls[j])
        pts = analysis.xy[el.index[el.offsets[j] : el.offsets[j + 1]]]
        w = tw(pts)
        label = None if code in seen else CLASS_NAMES[code]
        seen.add(code)
        color = CLASS_COLORS[code]
        ax.scatter(w[:, 0], w[:, 1], s=4, color=color, marker=CLASS_MARKER, label=label, zorder=3)
        if code == LINE:
            cx, cy, th = el.line[j]
            u = np.array([np.cos(th), np.sin(th)])
            s = (pts - (cx, cy)) @ u
            seg = np.array([cx, cy]) + np.outer([s.min(), s.max()], u)
            g = tw(seg)
            ax.plot(g[:, 0], g[:, 1], "-", color=color, lw=2, zorder=4)
        elif code == CIRCLE:
            xc, yc, r = el.circle[j]
            a = np.arctan2(pts[:, 1] - yc, pts[:, 0] - xc)
            a0 = np.angle(np.mean(np.exp(1j * a)))
            rel = np.angle(np.exp(1j * (a - a0)))
            t = np.linspace(a0 + rel.min(), a0 + rel.max(), 50)
            g = tw(np.c_[xc + r * np.cos(t), yc + r * np.sin(t)])
            ax.plot(g[:, 0], g[:, 1], "-", color=color, lw=2, zorder=4)
        else:
            g = tw(el.curve[el.offsets[j] : el.offsets[j + 1]])
            ax.plot(g[:, 0], g[:, 1], "-", color=color, lw=1.5, zorder=4)
    return analysis
