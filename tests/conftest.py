import os
import sys
from pathlib import Path

# The suite runs in two worker processes on two cores: one BLAS thread each (idle OpenBLAS threads spin
# and bill the other worker's core). Set before numpy is first imported.
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

sys.path.insert(0, str(Path(__file__).parent))


import pytest  # noqa: E402  (after the BLAS settings above)


@pytest.fixture
def need_phc():
    """Skip a test that needs PHCpack's ``phc`` when it is not installed — except in CI, where its
    absence is a failure (``.ci/run`` installs it)."""
    from oracles.phc import phc_available

    if phc_available() is None:
        if os.environ.get("CI"):
            pytest.fail("phc (PHCpack) is required in CI but not on PATH")
        pytest.skip("phc (PHCpack) not on PATH")
