"""The numba on-disk cache of a kernel that inlines another module's njit helpers goes stale with them."""

import hashlib
import importlib
import os
import subprocess
import sys
import textwrap
from pathlib import Path

from simulator import raycast

ROOT = Path(__file__).resolve().parents[2]

HELPER = """
from numba import njit


@njit(cache=True, inline="always")
def step(x):
    return x + {inc}
"""

KERNEL = """
import os

from numba import njit

import helper
from simulator.raycast import cache_keyed_to


def kernel(x):
    return helper.step(x) * 10


kernel = njit(cache=True)(kernel)
if os.environ.get("KEYED") == "1":
    kernel = cache_keyed_to(helper)(kernel)
"""


def _run(folder: Path, keyed: bool) -> int:
    env = dict(os.environ, KEYED="1" if keyed else "0", PYTHONPATH=os.pathsep.join([str(folder), str(ROOT)]))
    env.pop("NUMBA_CACHE_DIR", None)  # the cache beside the sources, in the test's folder
    out = subprocess.run(
        [sys.executable, "-c", "import kernel; print(kernel.kernel(1))"],
        cwd=folder,
        env=env,
        capture_output=True,
        text=True,
        check=True,
    )
    return int(out.stdout.split()[-1])


def _after_an_edit(folder: Path, keyed: bool) -> tuple[int, int]:
    folder.mkdir()
    (folder / "kernel.py").write_text(KERNEL)
    (folder / "helper.py").write_text(textwrap.dedent(HELPER.format(inc=1)))
    before = _run(folder, keyed)  # compiles and caches
    (folder / "helper.py").write_text(textwrap.dedent(HELPER.format(inc=2)))
    return before, _run(folder, keyed)


def test_a_function_without_a_disk_cache_is_left_alone():
    from numba import njit

    def double(x):
        return 2 * x

    plain = njit(cache=False)(double)
    assert raycast.cache_keyed_to(raycast)(plain) is plain
    assert plain(3) == 6


def test_a_keyed_kernel_recompiles_when_an_inlined_helper_of_another_module_changes(tmp_path):
    assert _after_an_edit(tmp_path / "keyed", keyed=True) == (20, 30)


def test_without_the_key_numba_runs_the_stale_kernel(tmp_path):
    # the bug the key fixes: numba's cache index only follows the kernel's own file
    assert _after_an_edit(tmp_path / "plain", keyed=False) == (20, 20)


def test_the_odometry_kernel_is_keyed_to_the_raycast_helpers_it_inlines():
    simulate = importlib.import_module("simulator.simulate")  # the package's ``simulate`` is a function
    cache = simulate.odometry_streams._cache
    own = cache._impl.locator.get_source_stamp()  # numba's stamp of simulate.py: its form varies by version
    want = hashlib.sha256(repr(own).encode() + Path(raycast.__file__).read_bytes()).digest()
    assert cache._cache_file._source_stamp == want
