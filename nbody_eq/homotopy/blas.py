"""BLAS threading: the tracker does many tiny BLAS calls; OpenBLAS worker threads spinning between
them compete with numpy's own work (and with other processes), so the solver runs single-threaded."""

from __future__ import annotations

import contextlib
import ctypes


def _openblas_handles():
    found = []
    try:
        with open("/proc/self/maps") as fh:
            libs = sorted({ln.split()[-1] for ln in fh if "openblas" in ln.lower() and ".so" in ln})
    except OSError:
        return found
    for lib in libs:
        try:
            h = ctypes.CDLL(lib)
        except OSError:
            continue
        for get, set_ in (
            ("scipy_openblas_get_num_threads64_", "scipy_openblas_set_num_threads64_"),
            ("openblas_get_num_threads64_", "openblas_set_num_threads64_"),
            ("openblas_get_num_threads", "openblas_set_num_threads"),
        ):
            if hasattr(h, get) and hasattr(h, set_):
                found.append((getattr(h, get), getattr(h, set_)))
                break
    return found


@contextlib.contextmanager
def single_threaded_blas():
    """Limit OpenBLAS (if it is the loaded BLAS) to one thread inside the block; no-op otherwise."""
    handles = _openblas_handles()
    old = []
    for get, set_ in handles:
        try:
            old.append((set_, int(get())))
            set_(1)
        except Exception:  # pragma: no cover - exotic builds
            pass
    try:
        yield
    finally:
        for set_, k in old:
            set_(k)

