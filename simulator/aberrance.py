"""Backend aberrance (docs/labels.md): each registered SLAM backend's own displacement error, per frame.

The factory runs every backend of :data:`slam.BACKENDS` (KISS-ICP, small-gicp) over each sequence, fed the
simulated scans and the platform's odometry (the noisy ``odom`` of the frames), and stores per frame the
error of the backend's displacement against the true one (:func:`slam.displacement_errors`, the quantity of
the paper's Table IV): column ``aberrance_<backend>`` of ``/frames``, (F, 4) float64:

- ``[:, 0]``, ``[:, 1]``: translation (m) and rotation (rad) error of the frame's displacement
  ``P_{k-1}^-1 P_k`` against ``Q_{k-1}^-1 Q_k``;
- ``[:, 2]``, ``[:, 3]``: the same for the displacement from two frames before, ``P_{k-2}^-1 P_k``. A
  *snap-back* frame, whose estimate undoes the previous frame's aberrant one, has a large own error and a
  small two-frame one; the aberrance rule labels it favorable (the failure belongs to the frame that went
  wrong; see :meth:`slamfd.core.labelrule.LabelRule.failures`).

Reproducibility. A backend's state depends on every frame before, so a run over the whole sequence would
tie each shard to all the shards before it. Instead a backend restarts at fixed points of the sequence:
every :data:`BLOCK` frames (frames ``b * BLOCK`` .. ``(b + 1) * BLOCK - 1`` make block b), each run starting
:data:`PREROLL` frames before its block (frames before 0 are the simulator's pre-roll, the route driven
before the sequence) at the true pose, and only the block's own frames are stored. A frame's aberrance thus
depends on the seed and its index alone, never on where its shard starts, the worker count or a
``--resume``; a shard that starts inside a block simulates the block's frames before it again.
"""

from __future__ import annotations

import time

import numpy as np

#: Frames a backend run stores: backends restart at every multiple of it.
BLOCK = 100
#: Frames a backend runs before its block to build its map (their errors are not stored).
PREROLL = 20
#: Width of an aberrance column.
WIDTH = 4


def backend_names() -> tuple[str, ...]:
    """The registered backends (:data:`slam.BACKENDS`), in registry order."""
    from slam import BACKENDS

    return tuple(BACKENDS)


def _errors(est: np.ndarray, true: np.ndarray) -> np.ndarray:
    """(F, 4) errors of one run (see the module docstring): the one-frame and the two-frame displacement
    errors, NaN where the run has no frame (or two) before."""
    from slam import displacement_errors
    from slamfd.core.poses import relative, wrap

    out = np.full((len(est), WIDTH), np.nan)
    out[:, :2] = displacement_errors(est, true)
    for k in range(2, len(est)):
        e = relative(relative(true[k - 2], true[k]), relative(est[k - 2], est[k]))
        out[k, 2:] = (np.hypot(e[0], e[1]), abs(float(wrap(e[2]))))
    return out


def sequence_aberrance(sim, seed: int, start: int, stop: int, frames: dict, backends, profile=None) -> dict:
    """The aberrance columns of frames ``start .. stop - 1`` of one simulated sequence.

    Parameters
    ----------
    sim : the sequence's :class:`simulator.simulate.Simulator`.
    seed : the simulation seed.
    start, stop : the frame range (a shard).
    frames : index -> (xy (N, 2), odom (3,), pose (3,)) of frames already simulated (the shard's own);
        the others a run needs are simulated here.
    backends : names of :data:`slam.BACKENDS` to run.
    profile : dict, optional; seconds are added to its keys ``backends`` and ``simulate``.

    Returns
    -------
    dict backend name -> (stop - start, 4) float64 (see the module docstring).
    """
    from slam import BACKENDS, run_odometry

    n = stop - start
    out = {b: np.full((n, WIDTH), np.nan) for b in backends}
    if n <= 0 or not backends:
        return out
    clock = time.perf_counter
    for block in range(start // BLOCK, (stop - 1) // BLOCK + 1):
        lo, hi = block * BLOCK - PREROLL, min((block + 1) * BLOCK, stop)
        t0 = clock()
        run = _frames(sim, seed, lo, hi, frames)
        t1 = clock()
        scans = [r[0] for r in run]
        odom = np.array([r[1] for r in run], dtype=np.float64)
        pose = np.array([r[2] for r in run], dtype=np.float64)
        keep = slice(max(block * BLOCK, start) - lo, hi - lo)
        for name in backends:
            cls = BACKENDS[name]
            tr = run_odometry(cls(cls.config_type()), scans, odom, pose[0])
            rows = _errors(tr.poses, pose)[keep]
            a = max(block * BLOCK, start) - start
            out[name][a : a + len(rows)] = rows
        if profile is not None:
            profile["simulate"] = profile.get("simulate", 0.0) + (t1 - t0)
            profile["backends"] = profile.get("backends", 0.0) + (clock() - t1)
    return out


def _frames(sim, seed: int, lo: int, hi: int, have: dict) -> list:
    """(xy, odom, pose) of frames ``lo .. hi - 1`` (``lo`` may be negative: the pre-roll), from ``have``
    where it holds them, else simulated. A pre-roll frame's odometry is its true pose."""
    out = {}
    missing = [k for k in range(lo, hi) if k not in have]
    neg = [k for k in missing if k < 0]
    if neg:
        for f in sim.preroll(seed, -min(neg)):
            if f.index in neg:
                out[f.index] = (f.xy, f.odom, f.pose)
    pos = [k for k in missing if k >= 0]
    if pos:
        a, b = min(pos), max(pos) + 1
        for f in sim.frames(seed, frames=b - a, start=a):
            if f.index in pos:
                out[f.index] = (f.xy, f.odom, f.pose)
    return [have[k] if k in have else out[k] for k in range(lo, hi)]
