"""Suite-wide test settings (the shared helpers are in :mod:`tests.common`)."""

from __future__ import annotations

import os

import pytest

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
