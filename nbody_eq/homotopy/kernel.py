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

The same module compiles the endpoint work: the endgame's Newton at t = 1 with the conditioning bounds
(:func:`newton_at`, :func:`rcond_bounds`), and Newton refinement and residuals of the affine system in
compensated double-double arithmetic (:func:`refine`, :func:`residuals`); the Cauchy loops about t = 1
are tracked by the same ``track`` (``radius``).  Compiling all of it takes 10–30 s (2 shared cores,
depending on their load), once per install; loading it from the disk cache 0.4–1.0 CPU s (import
numba, which imports scipy.linalg, and the cached code), which is why ``kernel="auto"`` tracks small
solves with numpy (``SolveOptions.kernel_min_work``).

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

from nbody_eq.homotopy import threads
from nbody_eq.homotopy.options import SolveOptions

__all__ = [
    "KERNEL_ENV", "KernelInfo", "SparseHomotopy", "available", "choose", "flops", "load", "newton_at",
    "prepare", "rcond_bounds", "refine", "residuals", "sparse_homotopy",
]

KERNEL_ENV = "NBODY_EQ_KERNEL"
"""Environment variable: ``numpy`` forces the numpy tracker, ``numba`` requires the compiled one."""

LINEAR, POLYNOMIAL = 0, 1  # the homotopy's kind: φ = ((1 − t) γ, t) or φ_j = t^j

_ACTIVE = -1  # still being tracked; the final codes are tracker.PathStatus's
ROWS = 512  # rows per chunk of the endpoint work on tracker threads (homotopy.threads; not a threshold)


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


def flops(sp: SparseHomotopy, m: int, evaluations: int, factorisations: int, coefficients: int) -> float:
    """Floating-point operations the kernel spent (a complex multiply-add counted as 8): per evaluation
    of the coefficients at a new t 2 per term and entry; per evaluation of H the four products per
    entry; per factorisation the LU (m³/3) and its two triangular solves (2 m²)."""
    nterms, nnz = sp.vals.shape
    per_lu = 8.0 * (m**3 / 3.0 + 2.0 * m**2)
    return 8.0 * nnz * (2 * nterms * coefficients + 4 * evaluations) + factorisations * per_lu


def load() -> tuple[object, KernelInfo]:
    """The compiled batch tracker and how it was obtained (compiled, or loaded from the disk cache, on the
    first call in a process)."""
    if "kernel" not in _STATE:
        t0 = time.perf_counter()
        cache_dir = _cache_dir()
        from nbody_eq.homotopy import compiled

        fn = compiled.track
        _warm(fn)
        _STATE["compiled"] = compiled
        _warm_endpoints()
        used = [fn, compiled.newton_at, compiled.refine_affine, compiled.residuals_dd]
        cached = all(bool(f.stats.cache_hits) and not f.stats.cache_misses for f in used)
        _STATE["kernel"] = (fn, KernelInfo(time.perf_counter() - t0, cached, cache_dir))
    return _STATE["kernel"]


def _compiled():
    """The module of compiled functions (loading the kernel first)."""
    if "compiled" not in _STATE:
        load()
    return _STATE["compiled"]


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


def _warm_endpoints() -> None:
    """Run the endpoint functions once on a one-point problem in both specialisations every call uses."""
    forms = np.array([[[-1.0, 0.0], [0.0, 1.0]]])  # x² = 1
    sp = sparse_homotopy(forms[None], "polynomial", 1.0)
    for x in (np.full((1, 1), 1.1), np.full((1, 1), 1.1 + 0.1j)):
        refine(sp, x, 2)
        residuals(sp, x)
    X = np.array([[1.0, 1.1 + 0j]])
    newton_at(sp, X, np.ones(1), np.array([[1.0, 0j]]), 1)


_SCALARS = ("h_max", "h_min", "newton_tol", "max_newton", "contraction", "max_steps", "endgame_start",
            "history_ratio", "inf_tol_rate", "stop_at_infinity", "power_min", "power_spread", "power_points",
            "power_span", "chart_drift", "stall_zone", "endgame_stop", "settled_tol", "finite_x0")
_TYPES = {"max_newton": int, "max_steps": int, "power_points": int, "stop_at_infinity": bool}


def run(fn, sp: SparseHomotopy, X: np.ndarray, chart: np.ndarray, t: np.ndarray, h: np.ndarray,
        opts: SolveOptions, radius: np.ndarray | None = None) -> tuple[np.ndarray, ...]:
    """Track every path of X (N, m) from t with steps h (all updated in place, as is ``chart``) by the
    compiled ``fn`` with the step control and thresholds of ``opts``; paths with ``radius`` > 0 (default
    none) run around the loop t = 1 − r e^{2πis} instead, s from t to 1.  Returns status, steps, the
    endgame ring buffers (hist_X, hist_t, nhist) and the work per path (evaluations, factorisations,
    coefficient evaluations)."""
    N, m = X.shape
    status = np.full(N, _ACTIVE, dtype=np.int64)
    steps = np.zeros(N, dtype=np.int64)
    hist_X = np.full((N, opts.history, m), np.nan + 0j)
    hist_t = np.full((N, opts.history), np.nan)
    nhist = np.zeros(N, dtype=np.int64)
    work = np.zeros((N, 3), dtype=np.int64)
    # one specialisation for every call: each field converted to its type in the compiled signature
    scalars = [_TYPES.get(f, float)(getattr(opts, f)) for f in _SCALARS]
    radius = np.zeros(N) if radius is None else np.ascontiguousarray(radius, dtype=float)
    fn(sp.kind, sp.gamma, sp.row, sp.col_a, sp.col_b, sp.vals, radius, X, chart, t, h, status, steps, hist_X,
       hist_t, nhist, work, *scalars)
    return status, steps, hist_X, hist_t, nhist, work


def newton_at(sp: SparseHomotopy, X: np.ndarray, t: np.ndarray, chart: np.ndarray,
              iters: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``iters`` Newton steps on H(·, t) = 0 from every row of X (N, m) on its chart, compiled.  Returns the
    points, the last update relative to |X|, whether every step's system was regular, and ‖R⁻¹‖_F of the
    row-scaled Jacobian R at the final point (−1 where R is singular): the bounds of :func:`rcond_bounds`."""
    c = _compiled()
    X = np.array(X, dtype=np.complex128, order="C")
    N = len(X)
    nd, ok, inv = np.zeros(N), np.zeros(N, dtype=np.bool_), np.zeros(N)
    t = np.ascontiguousarray(t, dtype=float)
    chart = np.ascontiguousarray(chart, dtype=np.complex128)

    def rows(lo: int, hi: int) -> None:  # each row alone, in place: any chunks, any threads
        c.newton_at(sp.kind, sp.gamma, sp.row, sp.col_a, sp.col_b, sp.vals, X[lo:hi], t[lo:hi], chart[lo:hi],
                    int(iters), nd[lo:hi], ok[lo:hi], inv[lo:hi])

    threads.run_chunks(rows, N, ROWS)
    return X, nd, ok, inv


def rcond_bounds(inverse_frobenius: np.ndarray, m: int) -> tuple[np.ndarray, np.ndarray]:
    """Bounds lo <= rcond <= hi of the reciprocal 2-norm condition number σ_min / σ_max of an m × m
    matrix R with unit rows, from e = 1 / (‖R‖_F ‖R⁻¹‖_F) (‖R‖_F = √m): σ_max <= ‖R‖_F <= √m σ_max and
    ‖R⁻¹‖_2 <= ‖R⁻¹‖_F <= √m ‖R⁻¹‖_2 give e <= rcond <= m e.  A singular R (−1) has both bounds 0."""
    inv = np.asarray(inverse_frobenius, dtype=float)
    e = np.where(inv > 0, 1.0 / (np.sqrt(m) * np.where(inv > 0, inv, 1.0)), 0.0)
    return e, m * e


def _affine_arrays(sp: SparseHomotopy, x: np.ndarray) -> tuple[np.ndarray, bool, type]:
    """The point array the compiled refine works on (complex, C order), whether the arithmetic is complex,
    and the result dtype."""
    out = np.result_type(x, sp.vals.real if not np.any(sp.vals.imag) else sp.vals)
    cplx = bool(np.iscomplexobj(x) and np.any(x.imag)) or bool(np.any(sp.vals.imag))
    return np.array(x, dtype=np.complex128, order="C"), cplx, out


def refine(sp: SparseHomotopy, x: np.ndarray, iters: int) -> tuple[np.ndarray, np.ndarray]:
    """Newton on the affine system with forms ``sp`` (one term) from every row of x (N, nvar), compiled:
    :func:`nbody_eq.homotopy.endgame.refine`'s steps, with the residuals of the last two in compensated
    double-double arithmetic instead of np.longdouble (as accurate or better: about eps² of the terms).
    Returns the points (dtype of x, complex when the forms are) and the last update relative to |x|."""
    c = _compiled()
    X, cplx, out = _affine_arrays(sp, x)
    last = np.zeros(len(X))
    v = np.ascontiguousarray(sp.vals[0])

    def rows(lo: int, hi: int) -> None:  # each row alone, in place: any chunks, any threads
        c.refine_affine(sp.row, sp.col_a, sp.col_b, v, X[lo:hi], int(iters), int(iters) - 2, cplx,
                        last[lo:hi])

    threads.run_chunks(rows, len(X), ROWS)
    return (X if np.issubdtype(out, np.complexfloating) else X.real.copy()), last


def residuals(sp: SparseHomotopy, x: np.ndarray) -> np.ndarray:
    """|F_k(x)| (N, neq) of the affine system with forms ``sp`` (one term), in compensated arithmetic."""
    c = _compiled()
    X, cplx, _ = _affine_arrays(sp, x)
    out = np.zeros(X.shape)
    v = sp.vals[0]
    c.residuals_dd(sp.row, sp.col_a, sp.col_b, np.ascontiguousarray(v.real), np.ascontiguousarray(v.imag),
                   np.ascontiguousarray(X.real), np.ascontiguousarray(X.imag), cplx, out)
    return out
