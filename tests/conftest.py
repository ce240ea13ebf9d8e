import os
import sys
from pathlib import Path

# The suite runs in two worker processes on two cores: one BLAS thread each (idle OpenBLAS threads spin
# and bill the other worker's core). Set before numpy is first imported.
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

sys.path.insert(0, str(Path(__file__).parent))
