"""PHCpack interface: write a polynomial system in PHCpack's input format, run ``phc -b`` on it in a
temporary directory, parse every solution and classify the real ones.

Used only for cross-checks and benchmarks; the production solver is :mod:`nbody_eq.homotopy`.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import tempfile
import time
from dataclasses import dataclass

import numpy as np

from oracles.polish import newton_polish, quadric_forms_planar

__all__ = [
    "PhcResult",
    "phc_available",
    "planar_system_text",
    "parse_solutions",
    "run_phc",
    "solve_planar_phc",
    "rotation_matrix",
]

_FLOAT = r"[-+]?\d+(?:\.\d*)?(?:[eE][-+]?\d+)?"


def phc_available(exe: str = "phc") -> str | None:
    """Path of the ``phc`` executable, or None."""
    return shutil.which(exe)


@dataclass
class PhcResult:
    solutions: np.ndarray  # (N, nvar) complex, every solution phc listed (finite ones)
    err: np.ndarray  # (N,) forward error estimate
    rco: np.ndarray  # (N,) inverse condition number estimate
    res: np.ndarray  # (N,) residual
    multiplicity: np.ndarray  # (N,) m
    tags: list  # phc's own label after '==' (may be empty)
    real: np.ndarray  # (k, nvar) float: real regular solutions (our classification)
    singular: np.ndarray  # (N,) bool: rco below the singularity threshold
    at_infinity: int  # solutions phc listed with huge coordinates (dropped from ``solutions``)
    seconds: float
    variables: list
    output: str  # full text of phc's output file


def _term(coef: float, monomial: str) -> str:
    return f" {coef:+.17e}" + (f"*{monomial}" if monomial else "")


def planar_system_text(P: np.ndarray, *, zero_tol: float = 0.0) -> tuple[str, list]:
    """PHCpack input text for x^T P_i x = 0 (i = 1..n), c_i^2 + s_i^2 - 1 = 0; returns (text, vars).

    Variables are named c1, s1, ..., cn, sn (avoiding e, E, i, I, which phc reserves).
    Coefficients are written with 17 significant digits, so the system is the identical one.
    """
    P = np.asarray(P, dtype=float)
    P = 0.5 * (P + P.transpose(0, 2, 1))
    n = P.shape[0]
    names = [f"{ch}{k + 1}" for k in range(n) for ch in ("c", "s")]
    lines = [f"{2 * n} {2 * n}"]
    for i in range(n):
        terms = []
        for a in range(2 * n):
            for b in range(a, 2 * n):
                v = P[i, a, a] if a == b else 2.0 * P[i, a, b]
                if abs(v) > zero_tol:
                    mono = f"{names[a]}^2" if a == b else f"{names[a]}*{names[b]}"
                    terms.append(_term(v, mono))
        if not terms:
            terms = [" 0*" + names[0]]  # identically zero equation: phc still needs a polynomial
        lines.append("".join(terms) + ";")
    for i in range(n):
        c, s = names[2 * i], names[2 * i + 1]
        lines.append(f" {c}^2 + {s}^2 - 1;")
    return "\n".join(lines) + "\n", names


def parse_solutions(text: str, variables: list) -> list[dict]:
    """Parse the last ``THE SOLUTIONS`` list in a phc output text (or a solution file)."""
    k = text.rfind("THE SOLUTIONS")
    if k < 0:
        raise ValueError("no 'THE SOLUTIONS' section in phc output")
    body = text[k:]
    blocks = re.split(r"\bsolution\s+\d+\s*:", body)[1:]
    sols = []
    for blk in blocks:
        vals = {}
        for name, re_, im_ in re.findall(rf"^\s*(\w+)\s*:\s*({_FLOAT})\s+({_FLOAT})\s*$", blk, flags=re.M):
            if name in variables and name not in vals:
                vals[name] = complex(float(re_), float(im_))
        if len(vals) != len(variables):
            continue
        m = re.search(r"^m\s*:\s*(\d+)", blk, flags=re.M)
        diag = re.search(
            rf"==\s*err\s*:\s*({_FLOAT})\s*=\s*rco\s*:\s*({_FLOAT})\s*=\s*res\s*:\s*({_FLOAT})"
            r"\s*=*\s*([^=\n]*)",
            blk,
        )
        sols.append(
            dict(
                x=np.array([vals[v] for v in variables]),
                m=int(m.group(1)) if m else 1,
                err=float(diag.group(1)) if diag else np.nan,
                rco=float(diag.group(2)) if diag else np.nan,
                res=float(diag.group(3)) if diag else np.nan,
                tag=diag.group(4).strip() if diag else "",
            )
        )
    return sols


PHC_ATTEMPTS = 5


def run_phc(system_text: str, variables: list, *, exe: str = "phc", timeout: float | None = None,
            extra_args: tuple = ()) -> tuple[list[dict], float, str]:
    """Run ``phc -b in out`` in a temporary directory; returns (solutions, wall seconds, output text)."""
    path = phc_available(exe)
    if path is None:
        raise FileNotFoundError("phc (PHCpack) not found on PATH")
    with tempfile.TemporaryDirectory(prefix="phc_") as d:
        fin, fout = os.path.join(d, "in"), os.path.join(d, "out")
        with open(fin, "w") as fh:
            fh.write(system_text)
        t0 = time.perf_counter()
        # phc -b draws a new random seed each run, and on systems whose solutions have coordinates that
        # are exactly zero (the special class) some seeds abort with CONSTRAINT_ERROR in its condition
        # tables: rerun it (same system, new seed) a few times before giving up
        for attempt in range(PHC_ATTEMPTS):
            try:
                subprocess.run([path, "-b", *extra_args, fin, fout], cwd=d, check=True, timeout=timeout,
                               stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
                break
            except subprocess.CalledProcessError:
                if attempt == PHC_ATTEMPTS - 1:
                    raise
        dt = time.perf_counter() - t0
        with open(fout) as fh:
            out = fh.read()
    return parse_solutions(out, variables), dt, out


def rotation_matrix(n: int) -> np.ndarray:
    """T (2n x 2n): block-diagonal rotations by θ_i = 0.1 + 0.3 i, (c, s) = T y."""
    T = np.eye(2 * n)
    for i in range(n):
        a = 0.1 + 0.3 * i
        T[2 * i:2 * i + 2, 2 * i:2 * i + 2] = [[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]]
    return T


def solve_planar_phc(P: np.ndarray, *, real_tol: float = 1e-8, rco_tol: float = 1e-8, inf_norm: float = 1e8,
                     refine: bool = True, exe: str = "phc", timeout: float | None = None) -> PhcResult:
    """Solve the planar system with ``phc -b``; classify real solutions ourselves.

    A solution is kept as finite when its norm is below ``inf_norm``; it is singular when phc's
    rco < ``rco_tol``; real when |Im x| <= real_tol |x| (after an optional real Newton polish in
    double precision, so that the comparison with our solver is at the same accuracy).
    """
    # Always solve the equivalent system in rotated coordinates y, (c_i, s_i) = Rot(θ_i) (y_2i, y_2i+1),
    # θ_i = 0.1 + 0.3 i: a real orthogonal change of variables per body that keeps the circle equations
    # and maps real solutions to real ones.  Solutions with exactly-zero coordinates (the special class:
    # cos φ_i = 0) are where phc's own tables fail (it aborts, or undercounts them); a cross-check must
    # not share the blind spots of the thing it checks, so no coordinate of a solution is special here.
    T = rotation_matrix(P.shape[1] // 2)
    text, names = planar_system_text(np.einsum("ab,ibc,cd->iad", T.T, P, T))
    sols, dt, out = run_phc(text, names, exe=exe, timeout=timeout)
    X = np.array([s["x"] for s in sols]) if sols else np.zeros((0, len(names)), complex)
    X = X @ T.T  # back to (c, s)
    norms = np.linalg.norm(X, axis=1) if len(X) else np.zeros(0)
    fin = norms < inf_norm
    keep = [s for s, f in zip(sols, fin, strict=True) if f]
    X = X[fin]
    rco = np.array([s["rco"] for s in keep])
    sing = rco < rco_tol
    if refine and len(X):  # phc's own accuracy can leave a real root with |Im x| ~ 1e-7: polish first
        X = np.where(sing[:, None], X, newton_polish(quadric_forms_planar(P), X.astype(complex), iters=3))
    isreal = (np.linalg.norm(X.imag, axis=1) <= real_tol * np.linalg.norm(X, axis=1)) if len(X) else fin[:0]
    real = X[isreal & ~sing].real.copy()
    if refine and len(real):
        real = newton_polish(quadric_forms_planar(P), real, iters=3)
    return PhcResult(
        solutions=X,
        err=np.array([s["err"] for s in keep]),
        rco=rco,
        res=np.array([s["res"] for s in keep]),
        multiplicity=np.array([s["m"] for s in keep]),
        tags=[s["tag"] for s in keep],
        real=real,
        singular=sing,
        at_infinity=int(np.sum(~fin)),
        seconds=dt,
        variables=names,
        output=out,
    )
