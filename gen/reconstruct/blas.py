"""One BLAS thread for a block of linear algebra, whatever process it runs in (numpy only).

OpenBLAS splits large products and factorisations over its threads, and the split changes the
order of the floating-point sums: the fit of 49 coefficients to 8000 points differed in the
12th digit between 2 threads (this process, by default) and 1 (a dask worker, which dask
starts with ``OPENBLAS_NUM_THREADS=1``). A study's rows must not depend on where they were
computed, so :func:`one_thread` sets every OpenBLAS loaded in the process (numpy's and
scipy's each bring one) to one thread for the block and restores the count after it.

The libraries are found in ``/proc/self/maps`` and driven through their own
``*openblas_set_num_threads*`` entry points (ctypes); where there is no such file or entry
point (not Linux, another BLAS) nothing is changed — a BLAS without threads, or one fixed by
its environment variable, needs nothing.
"""

from __future__ import annotations

import contextlib
import ctypes

_SUFFIXES = ("", "64_", "_64")
_PREFIXES = ("openblas", "scipy_openblas")


def _openblas_libraries() -> list[tuple]:
    """``[(get, set)]`` ctypes functions of each distinct OpenBLAS mapped into this process."""
    try:
        with open("/proc/self/maps", encoding="utf-8") as fh:
            paths = sorted({line.split()[-1] for line in fh
                            if "openblas" in line.split()[-1].lower() and ".so" in line.split()[-1]})
    except OSError:
        return []
    found, seen = [], set()
    for path in paths:
        try:
            lib = ctypes.CDLL(path)
        except OSError:
            continue
        for prefix in _PREFIXES:
            for suffix in _SUFFIXES:
                get = getattr(lib, f"{prefix}_get_num_threads{suffix}", None)
                put = getattr(lib, f"{prefix}_set_num_threads{suffix}", None)
                if get is not None and put is not None:
                    key = ctypes.cast(get, ctypes.c_void_p).value  # one library, however many paths map it
                    if key not in seen:
                        seen.add(key)
                        get.restype, put.argtypes = ctypes.c_int, [ctypes.c_int]
                        found.append((get, put))
    return found


@contextlib.contextmanager
def one_thread():
    """Run the block with every loaded OpenBLAS on one thread; the thread counts are restored."""
    libraries = _openblas_libraries()
    before = [get() for get, _ in libraries]
    try:
        for _, put in libraries:
            put(1)
        yield
    finally:
        for (_, put), count in zip(libraries, before):
            put(count)
