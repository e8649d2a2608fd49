"""Suite-wide test settings (the shared helpers are in :mod:`tests.common`)."""

from __future__ import annotations

import hashlib
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

if os.environ.get("PYTEST_XDIST_WORKER"):
    # An xdist worker (``-n 2``) runs its native code (OpenMP: scikit-learn's HistGradientBoosting and
    # forests; OpenBLAS) on one thread, as simulator.factory's workers and the ablation and leave-one-out fits
    # already do: two workers on two cores are the parallelism. Left at one thread a core, each worker's
    # OpenMP threads spin waiting for the other worker's: one slamdetect test that fits three
    # HistGradientBoosting models took 42.3 s of CPU (405 s wall) on the shared 2 cores, and 5.1 s (56 s)
    # with one thread. A value the user set is kept. (numpy, scipy, scikit-learn and numba are not yet
    # imported when this file is: their pools start with these values; checked with threadpoolctl.)
    for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ.setdefault(_var, "1")


def _cache_rewritten_test_modules() -> None:
    """Let pytest keep its assertion rewrite of the test modules when bytecode writing is off.

    pytest rewrites the asserts of every test module it imports and caches the result in the module's
    ``__pycache__`` (``*-pytest-*.pyc``), except when ``PYTHONDONTWRITEBYTECODE`` is set: then every pytest
    process rewrites all of them again, 7 of the 12.7 CPU-s of a collection of this suite (measured with
    ``--collect-only``, against ``--assert=plain``), and each xdist worker pays it. With this, a rewritten
    test module is written to that cache (pytest reads it even when bytecode writing is off), and only
    it: the library's own modules and the packages are still not compiled to disk.
    ``SLAMFD_TEST_REWRITE_CACHE=0`` turns it off. It wraps pytest's private ``_rewrite_test`` (pytest 7.4
    to 9); if those names or their signatures change, nothing is cached, as before.
    """
    if not sys.dont_write_bytecode or os.environ.get("SLAMFD_TEST_REWRITE_CACHE") == "0":
        return
    try:
        from _pytest.assertion import rewrite

        original = rewrite._rewrite_test
        names = (rewrite.get_cache_dir, rewrite.try_makedirs, rewrite._write_pyc, rewrite.assertstate_key)
        get_cache_dir, try_makedirs, write_pyc, state_key = names
        tail = rewrite.PYC_TAIL
    except (ImportError, AttributeError):  # pragma: no cover - another pytest
        return

    def rewrite_and_cache(fn, config):
        source_stat, co = original(fn, config)
        try:
            cache_dir = get_cache_dir(fn)
            if try_makedirs(cache_dir):
                write_pyc(config.stash[state_key], co, source_stat, cache_dir / (fn.name[:-3] + tail))
        except Exception:  # noqa: BLE001 - private names whose signatures changed: no cache, never no test
            pass
        return source_stat, co

    rewrite._rewrite_test = rewrite_and_cache


_cache_rewritten_test_modules()


@pytest.hookimpl(tryfirst=True)
def pytest_sessionstart(session) -> None:
    """In the xdist controller of a whole-suite run, fill numba's on-disk cache before the workers start
    (xdist starts them in its own ``pytest_sessionstart``, which runs last).

    In a cold cache (a clean clone, an edited kernel) every worker compiled each kernel it met before
    another worker had saved it: the ray caster (about 30 s of CPU) and the detector's kernels twice with
    ``-n 2``. The groups of :mod:`tests.jitwarm` run here instead, one process each, in parallel, and the
    workers (and the processes the tests start) load the kernels. It runs when pytest is given no paths
    (the ini file's ``testpaths``, with or without ``-m``) and ``-n`` is set; ``SLAMFD_JIT_WARM=1`` runs it
    for any ``-n`` run, ``0`` never. A warm cache costs nothing: the pytest cache remembers the sources and
    numba the warm-up last ran for (``-p no:cacheprovider`` forgets it: the warm-up then loads the kernels
    in its processes, a few seconds). A group that fails is reported in one line and the run goes on; its
    kernels compile in the workers, as without the warm-up. A run without ``-n`` compiles what its tests
    need, as before.
    """
    config = session.config
    if os.environ.get("PYTEST_XDIST_WORKER") or not config.getoption("numprocesses", None):
        return
    if config.getoption("collectonly", False):
        return
    wanted = os.environ.get("SLAMFD_JIT_WARM", "")
    if wanted == "0" or (wanted != "1" and config.args_source != pytest.Config.ArgsSource.TESTPATHS):
        return
    key = _jit_sources_key()
    cache = getattr(config, "cache", None)
    if cache is not None and cache.get("slamfd/jitwarm", None) == key:
        return
    from tests.jitwarm import GROUPS

    env = dict(os.environ)
    for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        env.setdefault(var, "1")
    t0 = time.perf_counter()
    procs = {
        name: subprocess.Popen(
            [sys.executable, "-m", "tests.jitwarm", name],
            cwd=ROOT,
            env=env,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.PIPE,
            text=True,
        )
        for name in GROUPS
    }
    failed = []
    for name, proc in procs.items():
        try:
            _, err = proc.communicate(timeout=900)
        except subprocess.TimeoutExpired:
            proc.kill()
            _, err = proc.communicate()
        if proc.returncode != 0:
            last = (err or "").strip().splitlines()[-1:] or [f"exit status {proc.returncode}"]
            failed.append(f"{name} ({last[0]})")
    writer = config.get_terminal_writer()
    if failed:
        writer.line(f"numba cache warm-up failed, the workers compile those kernels: {', '.join(failed)}")
        return
    writer.line(f"numba cache warmed in {time.perf_counter() - t0:.0f} s ({', '.join(GROUPS)})")
    if cache is not None:
        cache.set("slamfd/jitwarm", key)


def _jit_sources_key() -> str:
    """A digest of what numba's cache of the project depends on: every source file's path, size and
    modification time, the numba and Python versions and ``NUMBA_CACHE_DIR``."""
    from importlib.metadata import version

    h = hashlib.sha256(f"{sys.version}|{version('numba')}|{os.environ.get('NUMBA_CACHE_DIR', '')}".encode())
    for pkg in ("slamfd", "scenes", "slam", "simulator", "realdata", "detector"):
        for path in sorted((ROOT / pkg).rglob("*.py")):
            st = path.stat()
            h.update(f"{path.relative_to(ROOT)}|{st.st_size}|{st.st_mtime_ns}".encode())
    return h.hexdigest()


@pytest.hookimpl(trylast=True)
def pytest_collection_modifyitems(config, items) -> None:
    """Give an expected failure (``xfail``) a native traceback instead of pytest's long one.

    pytest formats the traceback of every exception a test raises, an expected one included, though an
    xfailed test reports only its reason. The long style re-parses the whole source file of each frame
    (scikit-learn's ``estimator_checks.py``, 5,000 lines, for the estimator checks that cannot apply):
    RuleClassifier's 54 checks, 32 of them xfail, took 15.3 s of CPU, and 7.0 s with the native style. The
    native style reads the same frames' lines. Tests without an xfail mark, and every test under
    ``--runxfail``, keep the long style.
    """
    if config.getoption("runxfail", False):
        return
    for item in items:
        if isinstance(item, pytest.Function) and item.get_closest_marker("xfail") is not None:
            item.repr_failure = _native_repr_failure(item)


def _native_repr_failure(item: pytest.Function):
    def repr_failure(excinfo):
        return item._repr_failure_py(excinfo, style="native")

    return repr_failure
