"""Numba's on-disk cache keyed to more than a kernel's own file.

Numba checks a ``cache=True`` function's cache against its own source file only, so a kernel that inlines
or calls njit functions of another module keeps running its stale compiled code after those change.
:func:`cache_keyed_to` closes that gap for the kernels that cross module boundaries.
"""

from __future__ import annotations

import hashlib
from pathlib import Path


def cache_keyed_to(*modules):
    """Decorator: key the on-disk cache of a ``cache=True`` njit function to the source of ``modules`` too.

    Numba keys a function's cache to its own file only, so a function that inlines or calls njit helpers
    of another module (the odometry draws of :mod:`simulator.simulate` inline :func:`_gauss2`) keeps
    running its stale compiled code after those helpers change. Applied to the dispatcher (above its
    ``@njit``), this mixes the text of ``modules`` into the file stamp its cache index is checked against:
    an edit of any of them makes the index stale, and the function compiles again. A function without an
    on-disk cache is returned unchanged. It sets numba's private ``_source_stamp`` of the dispatcher's
    cache index (numba 0.59 to 0.68); tests/simulator/test_jit_cache.py holds the behaviour end to end.
    """

    def key(dispatcher):
        index = getattr(getattr(dispatcher, "_cache", None), "_cache_file", None)
        if index is None:  # cache=False: nothing on disk to go stale
            return dispatcher
        # numba's stamp is any picklable object: the file's (mtime, size) up to 0.6x, bytes in 0.68
        stamp = hashlib.sha256(repr(index._source_stamp).encode())
        for module in modules:
            stamp.update(Path(module.__file__).read_bytes())
        index._source_stamp = stamp.digest()
        return dispatcher

    return key
