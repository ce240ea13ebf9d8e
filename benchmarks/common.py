"""What the benchmarks share: the checkout and the test oracles on ``sys.path``, the peak RSS, and
"the same solution set" for comparing our real solutions with PHCpack's."""

from __future__ import annotations

import os
import resource
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
for path in (os.path.join(HERE, ".."), os.path.join(HERE, "..", "tests")):  # run from a checkout
    if path not in sys.path:
        sys.path.insert(0, path)


def peak_mb() -> float:
    """Peak resident set size of this process in MB (Linux reports kB)."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def same_solutions(a: np.ndarray, b: np.ndarray, tol: float = 1e-6) -> bool:
    """Equal counts, and every row of ``a`` within ``tol`` (max norm) of a row of ``b``."""
    if len(a) != len(b):
        return False
    return len(a) == 0 or float(np.abs(a[:, None] - b[None]).max(axis=2).min(axis=1).max()) < tol
