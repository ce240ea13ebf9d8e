"""The compiled path tracker: the predictor–corrector of :func:`nbody_eq.homotopy.tracker.track_paths`
as one numba-compiled loop per path over a batch, with the quadric homotopy evaluated from its sparse
coefficient arrays and a small complex LU (partial pivoting) written out by hand.

The numpy tracker spends its time in call overhead on small (m ≤ 19) complex systems, not in
arithmetic; compiled per path, the same steps cost what their flops cost.  The algorithm is the numpy
tracker's, step for step (RK4 predictor, Newton corrector with contraction required, the same step
control, endgame history, power-law test for paths to infinity, chart re-choice), with one difference
that does not change which steps are accepted: the corrector stops at the first iteration whose update
is below ``newton_tol`` (the numpy path always does ``max_newton`` iterations; further updates are
round-off) and every corrector solve also gives the tangent at its point.  It is compiled with
fastmath's reassociation and contraction (not its no-nan/no-inf assumptions: the finiteness checks
stay), so endpoints agree with the numpy tracker's to the corrector's tolerance, not bit for bit.

Compiling takes 7–13 s (2 shared cores), once per install; loading it from the disk cache 0.4–0.8 CPU
s (import numba, which imports scipy.linalg, and the cached code), which is why ``kernel="auto"``
tracks small solves with numpy (``SolveOptions.kernel_min_work``).

Numba is imported on first use only (:func:`load`), never by ``import nbody_eq``; the compiled code is
cached on disk (``cache=True``): in the package's ``__pycache__`` when the package directory is
writable, else under the user's cache directory (``NUMBA_CACHE_DIR``, see :func:`_cache_dir`).
``NBODY_EQ_KERNEL=numpy`` (or ``SolveOptions(kernel="numpy")``) selects the numpy tracker.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from nbody_eq.homotopy.options import SolveOptions

__all__ = [
    "KERNEL_ENV", "KernelInfo", "SparseHomotopy", "available", "choose", "flops", "load", "prepare",
    "sparse_homotopy",
]

KERNEL_ENV = "NBODY_EQ_KERNEL"
"""Environment variable: ``numpy`` forces the numpy tracker, ``numba`` requires the compiled one."""

LINEAR, POLYNOMIAL = 0, 1  # the homotopy's kind: φ = ((1 − t) γ, t) or φ_j = t^j

_ACTIVE = -1  # still being tracked; the final codes are tracker.PathStatus's


@dataclass(frozen=True)
class KernelInfo:
    """How the compiled kernel was obtained in this process."""

    seconds: float  # import numba + compile or load from the disk cache
    cached: bool  # loaded from the disk cache (no compilation)
    cache_dir: str  # where numba keeps the compiled code

    def describe(self) -> str:
        how = "loaded from its disk cache" if self.cached else "compiled (cached on disk for later runs)"
        return f"homotopy kernel: numba, {how} in {self.seconds:.1f} s ({self.cache_dir})"


_STATE: dict = {}


def _cache_dir() -> str:
    """Where numba caches: ``NUMBA_CACHE_DIR`` if set; the package's ``__pycache__`` if the package
    directory is writable; else ``$XDG_CACHE_HOME/nbody-eq/numba`` (``~/.cache/nbody-eq/numba``)."""
    if os.environ.get("NUMBA_CACHE_DIR"):
        return os.environ["NUMBA_CACHE_DIR"]
    here = Path(__file__).resolve().parent
    if os.access(here, os.W_OK):
        return str(here / "__pycache__")
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    path = os.path.join(base, "nbody-eq", "numba")
    os.makedirs(path, exist_ok=True)
    os.environ["NUMBA_CACHE_DIR"] = path  # read by numba when it is first imported
    return path


def available() -> bool:
    """Whether numba imports (without importing it when it is not installed)."""
    if "available" not in _STATE:
        import importlib.util

        _STATE["available"] = importlib.util.find_spec("numba") is not None
    return _STATE["available"]


def choose(requested: str = "auto", work: int | None = None, min_work: int = 0) -> str:
    """The tracker to use, ``"numba"`` or ``"numpy"``.  The environment variable :data:`KERNEL_ENV`
    overrides ``requested``; ``"auto"`` is numba when it imports and either the kernel is already
    loaded in this process or the ``work`` (paths × m²; None: any) is at least ``min_work``."""
    want = os.environ.get(KERNEL_ENV, "").strip().lower() or requested
    if want not in ("auto", "numba", "numpy"):
        raise ValueError(f"{KERNEL_ENV}: expected auto, numba or numpy, got {want!r}")
    if want == "auto":
        worth = "kernel" in _STATE or work is None or work >= min_work
        return "numba" if worth and available() else "numpy"
    if want == "numba" and not available():
        raise ValueError(f"{KERNEL_ENV}=numba but numba is not installed")
    return want


@dataclass(frozen=True, eq=False)
class SparseHomotopy:
    """The homotopy's forms as coefficient arrays: entry e of equation ``row[e]`` is the monomial
    X_a X_b (a = ``col_a[e]`` ≤ b = ``col_b[e]``) with coefficient Σ_j φ_j(t) ``vals[j, e]`` (the
    off-diagonal entries of the symmetric forms counted twice)."""

    kind: int
    gamma: complex
    row: np.ndarray  # (nnz,) int64
    col_a: np.ndarray  # (nnz,) int64
    col_b: np.ndarray  # (nnz,) int64
    vals: np.ndarray  # (J, nnz) complex128


def sparse_homotopy(forms: np.ndarray, kind: str, gamma: complex) -> SparseHomotopy:
    """The coefficient arrays of the symmetric ``forms`` (J, neq, m, m) of a QuadricHomotopy."""
    J, neq, m, _ = forms.shape
    iu, ju = np.triu_indices(m)
    upper = forms[:, :, iu, ju] * np.where(iu == ju, 1.0, 2.0)[None, None, :]  # (J, neq, m(m+1)/2)
    k, e = np.nonzero(np.any(upper != 0, axis=0))
    return SparseHomotopy(LINEAR if kind == "linear" else POLYNOMIAL, complex(gamma),
                          k.astype(np.int64), iu[e].astype(np.int64), ju[e].astype(np.int64),
                          np.ascontiguousarray(upper[:, k, e], dtype=np.complex128))


def flops(sp: SparseHomotopy, m: int, evaluations: int, factorisations: int) -> float:
    """Floating-point operations the kernel spent (a complex multiply-add counted as 8): per evaluation
    the coefficients (2 per term and entry) and the four products per entry; per factorisation the
    LU (m³/3) and its two triangular solves for two right-hand sides (2 m²)."""
    nterms, nnz = sp.vals.shape
    per_eval = 8.0 * nnz * (2 * nterms + 4)
    per_lu = 8.0 * (m**3 / 3.0 + 2.0 * m**2)
    return evaluations * per_eval + factorisations * per_lu


def load() -> tuple[object, KernelInfo]:
    """The compiled batch tracker and how it was obtained (compiled, or loaded from the disk cache, on the
    first call in a process)."""
    if "kernel" not in _STATE:
        t0 = time.perf_counter()
        cache_dir = _cache_dir()
        from nbody_eq.homotopy import compiled

        fn = compiled.track
        _warm(fn)
        cached = bool(fn.stats.cache_hits) and not fn.stats.cache_misses
        _STATE["kernel"] = (fn, KernelInfo(time.perf_counter() - t0, cached, cache_dir))
    return _STATE["kernel"]


def prepare(paths: int, m: int, options: SolveOptions, progress: Callable[[str], None] | None = None) -> str:
    """Choose the tracker for a solve of ``paths`` paths of size ``m`` (:func:`choose`) and, for numba,
    compile or load the kernel now, telling ``progress`` once per process what that cost (the compile,
    once per install, takes seconds).  Returns the choice."""
    kind = choose(options.kernel, paths * m * m, options.kernel_min_work)
    if kind == "numba":
        fresh = "kernel" not in _STATE
        _, info = load()
        if progress and fresh:
            progress(info.describe())
    return kind


def _warm(fn) -> None:
    """Run the kernel on a one-path problem: compiles (or loads) the one specialisation every call uses."""
    forms = np.array([[[[-1.0, 0.0], [0.0, 1.0]]], [[[-1.0, 0.0], [0.0, 2.0]]]])  # x² = 1 to 2x² = 1
    X = np.full((1, 2), 0.5 + 0j)
    opts = SolveOptions()
    run(fn, sparse_homotopy(forms, "linear", 1.0), X, 2 * X, np.zeros(1), np.full(1, opts.h0), opts)


_SCALARS = ("h_max", "h_min", "newton_tol", "max_newton", "contraction", "max_steps", "endgame_start",
            "history_ratio", "inf_tol_rate", "stop_at_infinity", "power_min", "power_spread", "power_points",
            "power_span", "chart_drift", "stall_zone", "endgame_stop", "settled_tol", "finite_x0")
_TYPES = {"max_newton": int, "max_steps": int, "power_points": int, "stop_at_infinity": bool}


def run(fn, sp: SparseHomotopy, X: np.ndarray, chart: np.ndarray, t: np.ndarray, h: np.ndarray,
        opts: SolveOptions) -> tuple[np.ndarray, ...]:
    """Track every path of X (N, m) from t with steps h (all updated in place, as is ``chart``) by the
    compiled ``fn`` with the step control and thresholds of ``opts``.  Returns status, steps, the
    endgame ring buffers (hist_X, hist_t, nhist) and the work per path (evaluations, factorisations)."""
    N, m = X.shape
    status = np.full(N, _ACTIVE, dtype=np.int64)
    steps = np.zeros(N, dtype=np.int64)
    hist_X = np.full((N, opts.history, m), np.nan + 0j)
    hist_t = np.full((N, opts.history), np.nan)
    nhist = np.zeros(N, dtype=np.int64)
    work = np.zeros((N, 2), dtype=np.int64)
    # one specialisation for every call: each field converted to its type in the compiled signature
    scalars = [_TYPES.get(f, float)(getattr(opts, f)) for f in _SCALARS]
    fn(sp.kind, sp.gamma, sp.row, sp.col_a, sp.col_b, sp.vals, X, chart, t, h, status, steps, hist_X,
       hist_t, nhist, work, *scalars)
    return status, steps, hist_X, hist_t, nhist, work
