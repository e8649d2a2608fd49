"""The numba on-disk cache of a kernel that inlines another module's njit helpers goes stale with them."""

import hashlib
import importlib
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from simulator import raycast

ROOT = Path(__file__).resolve().parents[2]

HELPER = """
from numba import njit


@njit(cache=True, inline="always")
def step(x):
    return x + {inc}
"""

KERNEL = """
from numba import njit

import helper
from simulator.raycast import cache_keyed_to


def kernel(x):
    return helper.step(x) * 10


kernel = njit(cache=True)(kernel)
if {keyed}:
    kernel = cache_keyed_to(helper)(kernel)
"""


def _run(folder: Path) -> tuple[int, int]:
    """The keyed and the plain kernel's value of 1, in one fresh process: (keyed, plain)."""
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(folder), str(ROOT)]))
    env.pop("NUMBA_CACHE_DIR", None)  # the cache beside the sources, in the test's folder
    out = subprocess.run(
        [sys.executable, "-c", "import keyed, plain; print(keyed.kernel(1), plain.kernel(1))"],
        cwd=folder,
        env=env,
        capture_output=True,
        text=True,
        check=True,
    )
    keyed, plain = out.stdout.split()[-2:]
    return int(keyed), int(plain)


@pytest.fixture(scope="module")
def after_an_edit(tmp_path_factory) -> dict[str, tuple[int, int]]:
    """Each kernel's value of 1 before and after an edit of the helper, each run in a new process.

    Both kernels inline the one helper (``keyed`` is keyed to its module, ``plain`` is not); each has its
    own cache index, so running them in one process (two processes in all, not four) changes neither.
    """
    folder = tmp_path_factory.mktemp("jit")
    (folder / "keyed.py").write_text(KERNEL.format(keyed=True))
    (folder / "plain.py").write_text(KERNEL.format(keyed=False))
    (folder / "helper.py").write_text(textwrap.dedent(HELPER.format(inc=1)))
    before = _run(folder)  # compiles and caches
    (folder / "helper.py").write_text(textwrap.dedent(HELPER.format(inc=2)))
    after = _run(folder)
    return {"keyed": (before[0], after[0]), "plain": (before[1], after[1])}


def test_a_function_without_a_disk_cache_is_left_alone():
    from numba import njit

    def double(x):
        return 2 * x

    plain = njit(cache=False)(double)
    assert raycast.cache_keyed_to(raycast)(plain) is plain
    assert plain(3) == 6


def test_a_keyed_kernel_recompiles_when_an_inlined_helper_of_another_module_changes(after_an_edit):
    assert after_an_edit["keyed"] == (20, 30)


def test_without_the_key_numba_runs_the_stale_kernel(after_an_edit):
    # the bug the key fixes: numba's cache index only follows the kernel's own file
    assert after_an_edit["plain"] == (20, 20)


def test_the_odometry_kernel_is_keyed_to_the_raycast_helpers_it_inlines():
    simulate = importlib.import_module("simulator.simulate")  # the package's ``simulate`` is a function
    cache = simulate.odometry_streams._cache
    own = cache._impl.locator.get_source_stamp()  # numba's stamp of simulate.py: its form varies by version
    want = hashlib.sha256(repr(own).encode() + Path(raycast.__file__).read_bytes()).digest()
    assert cache._cache_file._source_stamp == want
