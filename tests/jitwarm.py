"""Fill numba's on-disk cache before the xdist workers start (``python -m tests.jitwarm GROUP``).

Each ``cache=True`` kernel compiles once per signature in a cold cache (a clean clone, or after an edit of
its file), and every process that needs it before it is on disk compiles it again: the two workers of
``pytest -n 2`` both compiled the ray caster (about 30 s of CPU each) and the detector's kernels. The
suite's ``conftest.py`` runs the groups below once in the xdist controller, in parallel, one process a
group, before the workers start, so that the workers (and the processes the tests start) load the
kernels from the cache. Each group calls the library's own entry points on tiny inputs, so the kernels
get the signatures the library gives them; a kernel a group misses still compiles in the worker that
needs it, as before.

The groups are balanced for two processes: ``simulator`` (the ray caster, the odometry draws and the
labels' ambiguity kernels, through a two-frame generation) and ``detector`` (eq. 1 clustering, the
element fits and descriptors, the estimated normals, the scan-shape ambiguity's grid, the correlative
reference's search).
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

#: Two two-frame sequences, one of each split.
SPEC = {
    "name": "jitwarm",
    "seed": 1,
    "sequences": [
        {"scene": "urban", "frames": 2, "seed": 3},
        {"scene": "parallel-walls", "frames": 2, "split": "test"},
    ],
}


def warm_simulator() -> None:
    """The ray caster, the odometry draws and the label signals: a :func:`simulator.factory.generate`."""
    from simulator.factory import generate

    with tempfile.TemporaryDirectory(prefix="slamfd-jitwarm-") as tmp:
        generate(SPEC, Path(tmp) / "warm.h5", progress=False)


def _scan():
    """A 10 m x 6 m room seen from inside, with a pole: (N, 2) float64 points, vehicle frame."""
    import numpy as np

    t = np.linspace(0.0, 1.0, 120, endpoint=False)
    walls = [
        np.column_stack([-4.0 + 10.0 * t, np.full_like(t, -3.0)]),
        np.column_stack([np.full_like(t, 6.0), -3.0 + 6.0 * t]),
        np.column_stack([6.0 - 10.0 * t, np.full_like(t, 3.0)]),
        np.column_stack([np.full_like(t, -4.0), 3.0 - 6.0 * t]),
    ]
    a = np.linspace(-2.5, 0.5, 30)
    pole = np.column_stack([2.0 + 0.3 * np.cos(a), 1.0 + 0.3 * np.sin(a)])
    return np.ascontiguousarray(np.vstack([*walls, pole]))


def warm_detector() -> None:
    """The detector's kernels: eq. 1 windows and clustering, the element fits and the descriptors (one
    scanner and two), the estimated normals, and the correlative reference's likelihood field and search."""
    import numpy as np

    from detector.descriptors import extract
    from detector.scanshape import self_ambiguity
    from realdata.reference import CorrelativeConfig, likelihood_field, match
    from simulator.labels import ambiguity
    from slamfd.core.observability import estimate_normals

    xy = _scan()
    # first the label signals' ambiguity kernels, which the simulator group reaches only after its ray
    # caster's compile (about 30 s): it then loads them from the cache, and the two groups take about as
    # long
    ambiguity(xy, xy, np.zeros(3))
    self_ambiguity(xy)
    extract(xy)
    extract(xy, np.arange(len(xy)) % 2, np.array([[0.2, 0.0], [-0.2, 0.0]]))
    estimate_normals(xy)
    field = likelihood_field(xy, 0.05, 0.1)
    match(field, xy, np.zeros(3), np.array([0.2, 0.2, 0.05]), CorrelativeConfig())


GROUPS = {"simulator": warm_simulator, "detector": warm_detector}


def main(argv: list[str]) -> int:
    """Run the groups named in ``argv`` (all of them when none is)."""
    for name in argv or list(GROUPS):
        GROUPS[name]()
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
