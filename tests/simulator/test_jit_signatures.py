"""Each of the library's costliest kernels compiles for one signature only.

A kernel called with a literal (``0`` where an ``int64`` array element goes, ``False`` for a computed bool)
compiles again for the literal's type: ``cast_frame`` compiled ``_render_sensor`` twice that way, about
30 s of CPU in a cold numba cache, and ``odometry_streams``, ``_scores_sorted`` and ``windows`` had two
signatures each. Nothing else shows it: the values are the same, only the cold compile grows. The test
runs the warm-up groups of :mod:`tests.jitwarm` (the library's own entry points on tiny inputs) in a fresh
process and counts the signatures each kernel holds.
"""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from tests.common import ROOT

KERNELS = {
    "simulator.raycast": ("cast_frame", "_render_sensor"),
    "simulator.simulate": ("odometry_streams",),
    "simulator.labels": ("_scores_sorted", "_first_per_cell", "_likelihood_field_separable"),
    "slamfd.core.clustering": ("windows", "cluster_points", "nearest_in_cells"),
    "detector.characterize": ("characterize_elements",),
}

# The signatures a kernel holds in this process and those its on-disk cache index lists (numba's private
# FunctionCache API: a kernel compiled inside another's compile, as _render_sensor inside cast_frame, is not
# loaded by itself from a warm cache, but its index lists what it was compiled for). The index holds an
# entry per CPU model that used the cache, hence the set of argument types.
SCRIPT = """
import importlib, json, sys
from tests.jitwarm import GROUPS
for group in GROUPS.values():
    group()

def types(kernel):
    index = kernel._cache._cache_file._load_index()
    return {str(sig) for sig in kernel.signatures} | {str(key[0]) for key in index}

kernels = json.loads(sys.argv[1])
print(json.dumps({f"{m}.{k}": sorted(types(getattr(importlib.import_module(m), k)))
                  for m, names in kernels.items() for k in names}))
"""


@pytest.mark.slow
def test_every_costly_kernel_compiles_for_one_signature():
    done = subprocess.run(
        [sys.executable, "-c", SCRIPT, json.dumps(KERNELS)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=600,
        check=False,
    )
    assert done.returncode == 0, done.stderr[-2000:]
    counts = json.loads(done.stdout.strip().splitlines()[-1])
    assert len(counts) == sum(len(v) for v in KERNELS.values())
    assert {k: t for k, t in counts.items() if len(t) != 1} == {}
