"""Output: JSON (schema ``nbody-eq/solve/1``, ``nbody-eq/describe/1``), JSON lines, CSV and tables.

The JSON contracts are documented in ``docs/schema.md``; keys may be added, never change meaning."""

from __future__ import annotations

import csv
import io
import json
import math
from collections.abc import Iterable, Iterator

import numpy as np

from nbody_eq.model import System
from nbody_eq.solve import Equilibrium, SolveResult

SOLVE_SCHEMA = "nbody-eq/solve/1"
DESCRIBE_SCHEMA = "nbody-eq/describe/1"
TABLE_ROW_LIMIT = 200


def _num(x: float, digits: int = 12) -> float | None:
    """A float for JSON: rounded to ``digits`` significant digits, None for non-finite values."""
    x = float(x)
    if not math.isfinite(x):
        return None
    return float(f"{x:.{digits}g}")


def _matrix(a: np.ndarray, digits: int = 12) -> list:
    return [[_num(v, digits) for v in row] for row in np.asarray(a)]


def _clean(obj):
    """Make numpy scalars/arrays and non-finite floats JSON-safe, recursively."""
    if isinstance(obj, dict):
        return {k: _clean(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_clean(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _clean(obj.tolist())
    if isinstance(obj, (np.bool_, bool)):
        return bool(obj)
    if isinstance(obj, (np.integer, int)):
        return int(obj)
    if isinstance(obj, (np.floating, float)):
        return _num(obj)
    return obj


# ------------------------------------------------------------------------------------------- describe
def describe_dict(system: System) -> dict:
    """The derived quantities of SPEC §2, as the ``describe --format json`` document."""
    return _clean({
        "schema": DESCRIBE_SCHEMA,
        "system": {"name": system.name, "total_mass": system.total_mass},
        "bodies": [{"name": b.name, "mass": b.mass, "inertia": b.inertia,
                    "barycentre": system.barycentres[i], "augmented_inertia": system.augmented_inertia[i]}
                   for i, b in enumerate(system.bodies)],
        "joints": [{"name": j.name, "bodies": [system.bodies[k].name for k in j.bodies],
                    "points": list(j.points), "type": j.type} for j in system.joints],
        "incidence": system.incidence, "path_matrix": system.path_matrix,
        "B": system.B, "A": system.A,
    })


def describe_table(system: System) -> str:
    from tabulate import tabulate

    names = [b.name for b in system.bodies]
    out = [f"System '{system.name}': {system.n} bodies, {len(system.joints)} joints, "
           f"total mass {system.total_mass:.6g}", ""]
    rows = []
    for i, b in enumerate(system.bodies):
        K = system.augmented_inertia[i]
        rows.append([b.name, f"{b.mass:.6g}", _vec(np.diag(b.inertia)), _vec(system.barycentres[i]),
                     _vec(np.diag(K)), _vec([-K[0, 1], -K[0, 2], -K[1, 2]])])
    out.append(tabulate(rows, headers=["body", "mass", "I11 I22 I33", "barycentre b_i",
                                       "K11 K22 K33", "K12 K13 K23 (products)"]))
    out += ["", "B_ik: barycentre of i -> CM of i (k = i) or joint point towards k, body-i axes"]
    out.append(tabulate([[names[i]] + [_vec(system.B[i, k]) for k in range(system.n)]
                         for i in range(system.n)], headers=["i \\ k", *names]))
    out += ["", "A (2.1-4): A_ii = K(i), A_ij = M B_ij B_jiᵀ  (rows/columns: body.axis)"]
    labels = [f"{names[i]}.{x}" for i in range(system.n) for x in (1, 2, 3)]
    out.append(tabulate([[labels[r]] + [f"{v:.6g}" for v in system.A[r]] for r in range(3 * system.n)],
                        headers=["", *labels]))
    return "\n".join(out) + "\n"


def _vec(v) -> str:
    return "(" + ", ".join(f"{x:.6g}" for x in v) + ")"


# ------------------------------------------------------------------------------------------- solve
def equilibrium_dict(eq: Equilibrium) -> dict:
    return _clean({
        "id": eq.id, "families": eq.families, "rotations": [_matrix(R) for R in eq.rotations],
        "multiplicity": eq.multiplicity, "residual": _num(eq.residual, 3),
        "inertia_off_diagonality": _num(eq.off_diagonality, 3), "branch": eq.branch,
        "stability": eq.stability,
    })


def solve_dict(result: SolveResult, equilibria: list[Equilibrium] | None = None) -> dict:
    system = result.system
    eqs = result.equilibria if equilibria is None else equilibria
    return _clean({
        "schema": SOLVE_SCHEMA,
        "system": {"name": system.name, "bodies": [b.name for b in system.bodies]},
        "equilibria": [equilibrium_dict(e) for e in eqs],
        "continua": result.continua,
        "summary": result.summary,
        "complete": result.complete,
        "diagnostics": result.diagnostics,
    })


def solve_jsonl(result: SolveResult, equilibria: list[Equilibrium]) -> Iterator[str]:
    """One JSON object per line: a header, each equilibrium, each continuum, and a trailer."""
    system = result.system
    yield json.dumps({"schema": SOLVE_SCHEMA, "record": "system", "name": system.name,
                      "bodies": [b.name for b in system.bodies]})
    for eq in equilibria:
        yield json.dumps({"record": "equilibrium", **equilibrium_dict(eq)})
    for c in result.continua:
        yield json.dumps({"record": "continuum", **_clean(c)})
    yield json.dumps({"record": "end", "complete": result.complete, "diagnostics": result.diagnostics,
                      "count": len(equilibria)})


CSV_FIELDS = ["id", "families", "branch", "multiplicity", "residual", "verdict"]


def solve_csv(result: SolveResult, equilibria: list[Equilibrium]) -> str:
    n = result.system.n
    names = [b.name for b in result.system.bodies]
    rot_fields = [f"R_{names[i]}_{r}{c}" for i in range(n) for r in (1, 2, 3) for c in (1, 2, 3)]
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(CSV_FIELDS + rot_fields)
    for eq in equilibria:
        verdict = (eq.stability or {}).get("verdict", "")
        writer.writerow([eq.id, ";".join(eq.families), eq.branch, eq.multiplicity, f"{eq.residual:.3e}",
                         verdict] + [repr(_num(v)) for v in eq.rotations.reshape(-1)])
    return buf.getvalue()


def attitude_text(R: np.ndarray) -> str:
    """Compact attitude: where each body axis points, when it is along an orbit axis; else the
    orbit components of e1, e2, e3."""
    parts = []
    for k in range(3):
        col = R[:, k]
        j = int(np.argmax(np.abs(col)))
        if abs(abs(col[j]) - 1.0) < 1e-9:
            parts.append(f"e{k + 1}{'-' if col[j] < 0 else '+'}x{j + 1}")
        else:
            parts.append(f"e{k + 1}=({col[0]:+.4f},{col[1]:+.4f},{col[2]:+.4f})")
    return " ".join(parts)


def solve_table(result: SolveResult, equilibria: list[Equilibrium], *, show_all: bool = False) -> str:
    from tabulate import tabulate

    system = result.system
    out = [f"System '{system.name}': {system.n} bodies; {len(result.equilibria)} equilibrium classes"
           f"{'' if result.complete else ' (INCOMPLETE, see diagnostics)'}", ""]
    if result.summary:
        out.append(tabulate([[s.get("family"), s.get("branch"), s.get("tuples"), s.get("method"),
                              "yes" if s.get("complete") else "NO"] for s in result.summary],
                            headers=["family", "branch", "solutions", "method", "complete"]))
        out.append("")
    shown = equilibria
    note = ""
    if len(equilibria) > TABLE_ROW_LIMIT and not show_all:
        stable = [e for e in equilibria if (e.stability or {}).get("verdict") == "stable"]
        shown = stable[:TABLE_ROW_LIMIT]
        note = (f"{len(equilibria)} equilibria: showing the {len(shown)} stable ones; "
                "--all lists every one, --format json holds everything")
    names = [b.name for b in system.bodies]
    rows = []
    for eq in shown:
        verdict = (eq.stability or {}).get("verdict", "-")
        rows.append([eq.id, ",".join(eq.families), eq.branch, eq.multiplicity, verdict, f"{eq.residual:.1e}",
                     "\n".join(f"{names[i]}: {attitude_text(R)}" for i, R in enumerate(eq.rotations))])
    if rows:
        out.append(tabulate(rows, headers=["id", "families", "branch", "mult", "stability", "residual",
                                           "attitude (body axes in orbit axes)"]))
    if note:
        out += ["", note]
    for c in result.continua:
        out.append(f"continuum: {c.get('description', c)}")
    for d in result.diagnostics:
        out.append(f"diagnostic: {d}")
    return "\n".join(out) + "\n"


def dumps(doc: dict) -> str:
    return json.dumps(doc, indent=2, allow_nan=False) + "\n"


def lines(items: Iterable[str]) -> str:
    return "".join(f"{s}\n" for s in items)
