"""One source stamp for the numba caches of a kernel module that calls another file's stages.

numba checks an on-disk cache only against the source file of the function it compiled. A
kernel module that inlines or calls the stages of another kernel file (the follower's kernels
call ``kernels.solve_step``; the map kernels call the position IK's stages of
``ik_kernels.py``) would keep machine code built from an older version of that file after an
upgrade. :func:`stamp_caches` stamps the module's caches with all the files it depends on,
so an edit of any of them recompiles it.
"""

from __future__ import annotations

import hashlib
from collections.abc import Iterable, Mapping


def source_stamp(files: Iterable[str]) -> bytes:
    """SHA-256 of the files' bytes, in the given order."""
    digest = hashlib.sha256()
    for name in files:
        with open(name, "rb") as source:
            digest.update(source.read())
    return digest.digest()


def stamp_caches(namespace: Mapping[str, object], module: str, files: Iterable[str]) -> bytes:
    """Stamp the on-disk caches of the numba functions defined in ``module`` (found in its
    ``namespace``, i.e. ``globals()``) with :func:`source_stamp` of ``files``; returns the
    stamp. Functions imported from other modules keep their own stamp; where numba keeps its
    stamp elsewhere (another numba version) nothing is changed."""
    stamp = source_stamp(files)
    for dispatcher in list(namespace.values()):
        if getattr(getattr(dispatcher, "py_func", None), "__module__", None) != module:
            continue
        cache = getattr(getattr(dispatcher, "_cache", None), "_cache_file", None)
        if cache is not None and hasattr(cache, "_source_stamp"):
            cache._source_stamp = stamp
    return stamp
