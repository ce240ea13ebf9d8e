"""Comparing documents produced by different code paths: floats to a relative tolerance (two paths that
agree in exact arithmetic may differ in the last bits, and a new numpy may reorder a sum), everything
else exactly."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

import numpy as np


def assert_same_document(a, b, *, rtol: float = 1e-12, atol: float = 1e-14, where: str = "") -> None:
    """Assert that two JSON-like values (dicts, lists, numbers, strings) agree: same keys, same
    lengths, equal strings/bools/ints/None, floats to ``rtol`` relative (``atol`` absolute near 0)."""
    if isinstance(a, Mapping) and isinstance(b, Mapping):
        assert a.keys() == b.keys(), f"{where or '.'}: keys {sorted(a)} != {sorted(b)}"
        for k in a:
            assert_same_document(a[k], b[k], rtol=rtol, atol=atol, where=f"{where}.{k}")
    elif isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        assert np.allclose(np.asarray(a, float), np.asarray(b, float), rtol=rtol, atol=atol), where
    elif isinstance(a, Sequence) and isinstance(b, Sequence) and not isinstance(a, str | bytes):
        assert not isinstance(b, str | bytes) and len(a) == len(b), f"{where}: {a!r} != {b!r}"
        for k, (x, y) in enumerate(zip(a, b, strict=True)):
            assert_same_document(x, y, rtol=rtol, atol=atol, where=f"{where}[{k}]")
    elif isinstance(a, float) or isinstance(b, float):
        assert not isinstance(a, bool) and not isinstance(b, bool), f"{where}: {a!r} != {b!r}"
        assert isinstance(a, int | float) and isinstance(b, int | float), f"{where}: {a!r} != {b!r}"
        assert math.isclose(a, b, rel_tol=rtol, abs_tol=atol) or (math.isnan(a) and math.isnan(b)), \
            f"{where}: {a!r} != {b!r}"
    else:
        assert a == b, f"{where}: {a!r} != {b!r}"
