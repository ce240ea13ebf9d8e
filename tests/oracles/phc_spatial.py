"""PHCpack on the spatial equilibrium system (issue 12): the identical 6n quadrics our solver sees
(the forms of :func:`nbody_eq.equilibria.spatial.spatial_system`, written with 17 significant
digits), solved by ``phc -b``; real regular solutions classified here.  A test oracle and benchmark
reference, not production code."""

from __future__ import annotations

import re
import subprocess
from dataclasses import dataclass

import numpy as np

from nbody_eq.homotopy import QuadricSystem
from oracles.phc import phc_available, run_phc
from oracles.polish import newton_polish

__all__ = ["PhcSpatialResult", "phc_version", "quadric_system_text", "solve_spatial_phc", "variable_names"]


@dataclass(frozen=True, eq=False)
class PhcSpatialResult:
    finite: np.ndarray  # (N, nvar) complex: every finite solution phc listed
    rco: np.ndarray  # (N,) phc's inverse condition number estimates
    real: np.ndarray  # (k, nvar) float: real regular solutions, refined by Newton on the same forms
    singular: int  # finite solutions with rco below the threshold
    seconds: float
    version: str


def phc_version(exe: str = "phc") -> str:
    """The first line of ``phc --version`` (e.g. "PHCv2.4.86 released 2022-05-30")."""
    path = phc_available(exe)
    if path is None:
        return "phc not available"
    out = subprocess.run([path, "--version"], capture_output=True, text=True, stdin=subprocess.DEVNULL)
    return (out.stdout or out.stderr).strip().splitlines()[0]


def variable_names(nvar: int) -> list[str]:
    """u1a u1b u1c w1a w1b w1c u2a ... (no e, E, i, I: phc reserves them)."""
    return [f"{uw}{k // 6 + 1}{'abc'[k % 3]}" for k in range(nvar) for uw in ["uw"[(k % 6) // 3]]]


def quadric_system_text(system: QuadricSystem, *, zero_tol: float = 0.0) -> tuple[str, list[str]]:
    """PHCpack input for F_k(x) = Xᵀ Q_k X, X = (1, x): every monomial x_a x_b (a <= b) with
    coefficient Q_aa or 2 Q_ab, the linear terms 2 Q_0a x_a and the constant Q_00."""
    Q = system.forms
    if np.iscomplexobj(Q):
        raise ValueError("real systems only")
    nvar = system.nvar
    names = variable_names(nvar)
    lines = [f"{nvar} {nvar}"]
    for k in range(nvar):
        terms = []
        for a in range(nvar + 1):
            for b in range(a, nvar + 1):
                v = Q[k, a, a] if a == b else 2.0 * Q[k, a, b]
                if abs(v) <= zero_tol:
                    continue
                if a == 0:
                    mono = "" if b == 0 else names[b - 1]
                else:
                    mono = f"{names[a - 1]}^2" if a == b else f"{names[a - 1]}*{names[b - 1]}"
                terms.append(f" {v:+.17e}" + (f"*{mono}" if mono else ""))
        lines.append("".join(terms or [f" 0*{names[0]}"]) + ";")
    return "\n".join(lines) + "\n", names


def solve_spatial_phc(system: QuadricSystem, *, real_tol: float = 1e-8, rco_tol: float = 1e-8,
                      inf_norm: float = 1e8, exe: str = "phc", timeout: float | None = None) -> PhcSpatialResult:
    """``phc -b`` on the system; finite = not tagged "no solution" by phc and norm below ``inf_norm``;
    real regular = rco >= ``rco_tol``
    and |Im x| <= ``real_tol`` |x|, then polished by Newton (double precision) on the same forms."""
    text, names = quadric_system_text(system)
    sols, seconds, _ = run_phc(text, names, exe=exe, timeout=timeout)
    X = np.array([s["x"] for s in sols]) if sols else np.zeros((0, len(names)), complex)
    rco = np.array([s["rco"] for s in sols]) if sols else np.zeros(0)
    listed = np.array([s["tag"] != "no solution" for s in sols], dtype=bool)  # phc's diverged paths
    fin = listed & (np.linalg.norm(X, axis=1) < inf_norm) if len(X) else np.zeros(0, bool)
    X, rco = X[fin], rco[fin]
    regular = rco >= rco_tol
    isreal = np.linalg.norm(X.imag, axis=1) <= real_tol * np.linalg.norm(X, axis=1) if len(X) else regular
    real = X[regular & isreal].real.copy()
    if len(real):
        real = newton_polish(system.forms, real, iters=3)
    return PhcSpatialResult(X, rco, real, int(np.sum(~regular)), seconds, phc_version(exe))


def parse_version_date(version: str) -> str:
    m = re.search(r"PHCv[\d.]+", version)
    return m.group(0) if m else version
