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
    from slam.displacement import displacement_errors, relative_rows
    from slamfd.core.poses import wrap

    out = np.full((len(est), WIDTH), np.nan)
    out[:, :2] = displacement_errors(est, true)
    if len(est) > 2:
        e = relative_rows(relative_rows(true[:-2], true[2:]), relative_rows(est[:-2], est[2:]))
        out[2:, 2] = np.hypot(e[:, 0], e[:, 1])
        out[2:, 3] = np.abs(wrap(e[:, 2]))
    return out


class ShardAberrance:
    """The aberrance columns of frames ``start .. stop - 1`` of one simulated sequence, fed frame by frame.

    The shard's own frames are given in order with :meth:`add` as they are simulated; the frames its
    backend runs need before ``start`` (a block's pre-roll, or the block's frames before a shard that
    starts inside it) are simulated here first. Each frame is fed at once to every run that holds it (a
    block's run and, over its last :data:`PREROLL` frames, the next block's), each backend's
    preprocessing of it made once, so no frame waits in memory. :meth:`columns` gives the result, the
    same as :func:`sequence_aberrance`'s.

    Parameters
    ----------
    sim : the sequence's :class:`simulator.simulate.Simulator`, or a callable without arguments that
        makes it (called only when there are backends to run).
    seed : the simulation seed.
    start, stop : the frame range (a shard).
    backends : names of :data:`slam.BACKENDS` to run (none: :meth:`add` does nothing, :meth:`columns`
        is empty).
    profile : dict, optional; seconds are added to its keys ``backends`` and ``simulate``.
    """

    def __init__(self, sim, seed: int, start: int, stop: int, backends, profile=None):
        from slam import BACKENDS

        self.start, self.stop = int(start), int(stop)
        self.backends = tuple(backends)
        self.profile = profile
        n = max(self.stop - self.start, 0)
        self.out = {b: np.full((n, WIDTH), np.nan) for b in self.backends}
        self._runs: list = []  # [block, first frame, {name: backend}, est rows, true rows]
        self._next = self.start  # the next frame add() takes
        self._prev_odom = None
        if n == 0 or not self.backends:
            return
        # one backend object per name serves every run's preprocessing (it is stateless)
        self._prep = {b: BACKENDS[b](BACKENDS[b].config_type()) for b in self.backends}
        self._first_block = self.start // BLOCK
        self._last_block = (self.stop - 1) // BLOCK
        self._k = self._first_block * BLOCK - PREROLL  # the next frame fed to the runs
        if self._k < self.start:
            t0 = time.perf_counter()
            early = _frames(sim() if callable(sim) else sim, seed, self._k, self.start, {})
            self._add_time("simulate", time.perf_counter() - t0)
            for xy, odom, pose in early:
                self._feed(xy, odom, pose)

    def _add_time(self, key: str, seconds: float) -> None:
        if self.profile is not None:
            self.profile[key] = self.profile.get(key, 0.0) + seconds

    def add(self, k: int, xy, odom, pose) -> None:
        """Feed shard frame ``k`` (the frames come in order ``start, start + 1, ...``): its scan ``xy``
        (N, 2), odometry ``odom`` (3,) and true pose ``pose`` (3,)."""
        if not self.backends:
            return
        if k != self._next:
            from slamfd.core.errors import SlamfdError

            raise SlamfdError(f"aberrance: frame {k} given where frame {self._next} was expected")
        self._next += 1
        t0 = time.perf_counter()
        self._feed(xy, odom, pose)
        self._add_time("backends", time.perf_counter() - t0)

    def _feed(self, xy, odom, pose) -> None:
        from slam import BACKENDS
        from slamfd.core.poses import relative

        k = self._k
        self._k += 1
        odom = np.asarray(odom, dtype=np.float64)
        pose = np.asarray(pose, dtype=np.float64)
        if (k + PREROLL) % BLOCK == 0 and self._first_block <= (k + PREROLL) // BLOCK <= self._last_block:
            self._runs.append([(k + PREROLL) // BLOCK, k, None, [], []])
        prepared = {b: self._prep[b].prepare(xy) for b in self.backends}
        inc = relative(self._prev_odom, odom) if self._prev_odom is not None else None
        self._prev_odom = odom
        for run in self._runs:
            if run[2] is None:  # the run's first frame: each backend starts at the true pose
                run[2] = {b: BACKENDS[b](BACKENDS[b].config_type()) for b in self.backends}
                est = {}
                for b, backend in run[2].items():
                    backend.record_diagnostics = False
                    backend.start(pose, xy, prepared=prepared[b])
                    est[b] = pose
            else:
                est = {b: backend.step(xy, inc, prepared=prepared[b]) for b, backend in run[2].items()}
            run[3].append(est)
            run[4].append(pose)
        for run in [r for r in self._runs if k == min((r[0] + 1) * BLOCK, self.stop) - 1]:
            self._finish(run)
            self._runs.remove(run)

    def _finish(self, run) -> None:
        block, lo, _, est, true = run
        keep = slice(max(block * BLOCK, self.start) - lo, len(true))
        a = max(block * BLOCK, self.start) - self.start
        true = np.array(true, dtype=np.float64)
        for b in self.backends:
            rows = _errors(np.array([e[b] for e in est], dtype=np.float64), true)[keep]
            self.out[b][a : a + len(rows)] = rows

    def columns(self) -> dict:
        """dict backend name -> (stop - start, 4) float64 (see the module docstring), once every shard
        frame was added."""
        if self.backends and self._next != self.stop:
            from slamfd.core.errors import SlamfdError

            raise SlamfdError(f"aberrance: frames {self._next}..{self.stop - 1} were not given")
        return self.out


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
    runs = ShardAberrance(sim, seed, start, stop, backends, profile)
    if stop > start:
        t0 = time.perf_counter()
        shard = _frames(sim, seed, start, stop, frames)
        if profile is not None:
            profile["simulate"] = profile.get("simulate", 0.0) + (time.perf_counter() - t0)
        for k, (xy, odom, pose) in enumerate(shard, start):
            runs.add(k, xy, odom, pose)
    return runs.columns()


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
