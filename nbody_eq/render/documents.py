"""Output: JSON (schema ``nbody-eq/solve/1``, ``nbody-eq/describe/1``), JSON lines, CSV and tables.

The JSON contracts are documented in ``docs/schema.md``; keys may be added, never change meaning."""

from __future__ import annotations

import csv
import io
import json
import math
from collections.abc import Iterable, Iterator

import numpy as np

from nbody_eq.equilibria.enumerate import Equilibrium, SolveResult
from nbody_eq.model import System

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
        "stability": None if eq.stability is None else eq.stability.as_dict(),
    })


def solve_dict(result: SolveResult) -> dict:
    """The ``nbody-eq/solve/1`` document: the one source every output format is rendered from."""
    system = result.system
    return _clean({
        "schema": SOLVE_SCHEMA,
        "system": {"name": system.name, "bodies": [b.name for b in system.bodies]},
        "equilibria": [equilibrium_dict(e) for e in result.equilibria],
        "continua": result.continua,
        "summary": result.summary,
        "complete": result.complete,
        "diagnostics": result.diagnostics,
        "notes": result.notes,
    })


def filter_document(doc: dict, *, families: tuple[str, ...] = (), branch: str | None = None,
                    stable_only: bool = False) -> dict:
    """A copy of a solve document holding only the equilibria the filters let through."""
    def keep(e: dict) -> bool:
        return ((not families or bool(set(families) & set(e["families"])))
                and (branch is None or branch in e["branch"])
                and (not stable_only or (e.get("stability") or {}).get("verdict") == "stable"))

    if not (families or branch or stable_only):
        return doc
    return {**doc, "equilibria": [e for e in doc["equilibria"] if keep(e)]}


def solve_jsonl(doc: dict, file: str | None = None) -> Iterator[str]:
    """One JSON object per line: the system, each equilibrium, each continuum, and an end record."""
    where = {"file": file} if file else {}
    yield json.dumps({"schema": SOLVE_SCHEMA, "record": "system", **where, **doc["system"]})
    for eq in doc["equilibria"]:
        yield json.dumps({"record": "equilibrium", **where, **eq})
    for c in doc["continua"]:
        yield json.dumps({"record": "continuum", **where, **c})
    yield json.dumps({"record": "end", **where, "complete": doc["complete"],
                      "diagnostics": doc["diagnostics"], "count": len(doc["equilibria"])})


CSV_FIELDS = ["id", "families", "branch", "multiplicity", "residual", "verdict"]


def solve_csv_rows(doc: dict) -> tuple[list[str], list[list]]:
    """Header and rows: one row per equilibrium, the rotations flattened row-major (R_<body>_<row><col>)."""
    names = doc["system"]["bodies"]
    header = CSV_FIELDS + [f"R_{name}_{r}{c}" for name in names for r in (1, 2, 3) for c in (1, 2, 3)]
    rows = [[e["id"], ";".join(e["families"]), e["branch"], e["multiplicity"], e["residual"],
             (e.get("stability") or {}).get("verdict", "")] + list(np.ravel(e["rotations"]))
            for e in doc["equilibria"]]
    return header, rows


def csv_text(header: list[str], rows: list[list]) -> str:
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(header)
    writer.writerows(rows)
    return buf.getvalue()


def attitude_text(R: np.ndarray) -> str:
    """Compact attitude: where each body axis points, when it is along an orbit axis; else the
    orbit components of e1, e2, e3."""
    R = np.asarray(R)
    parts = []
    for k in range(3):
        col = R[:, k]
        j = int(np.argmax(np.abs(col)))
        if abs(abs(col[j]) - 1.0) < 1e-9:
            parts.append(f"e{k + 1}{'-' if col[j] < 0 else '+'}x{j + 1}")
        else:
            parts.append(f"e{k + 1}=({col[0]:+.4f},{col[1]:+.4f},{col[2]:+.4f})")
    return " ".join(parts)


def solve_table(doc: dict, *, show_all: bool = False, total: int | None = None) -> str:
    """A summary per family and branch, then the equilibria (at most TABLE_ROW_LIMIT unless ``show_all``;
    above the limit only the stable ones), continua and diagnostics."""
    from tabulate import tabulate

    eqs = doc["equilibria"]
    names = doc["system"]["bodies"]
    count = len(eqs) if total is None else total
    out = [f"System '{doc['system']['name']}': {len(names)} bodies; {count} equilibrium classes"
           f"{'' if doc['complete'] else ' (INCOMPLETE, see diagnostics)'}", ""]
    if doc["summary"]:
        out.append(tabulate([[s.get("family"), s.get("branch"), s.get("tuples"), s.get("method"),
                              "yes" if s.get("complete") else "NO"] for s in doc["summary"]],
                            headers=["family", "branch", "solutions", "method", "complete"]))
        out.append("")
    shown, note = eqs, ""
    if len(eqs) > TABLE_ROW_LIMIT and not show_all:
        stable = [e for e in eqs if (e.get("stability") or {}).get("verdict") == "stable"]
        shown = stable[:TABLE_ROW_LIMIT]
        note = (f"{len(eqs)} equilibria: showing {len(shown)} stable ones; --all lists every one, "
                "--format json holds everything")
    rows = [[e["id"], ",".join(e["families"]), e["branch"], e["multiplicity"],
             (e.get("stability") or {}).get("verdict", "-"), f"{e['residual']:.1e}",
             "\n".join(f"{names[i]}: {attitude_text(R)}" for i, R in enumerate(e["rotations"]))]
            for e in shown]
    if rows:
        out.append(tabulate(rows, headers=["id", "families", "branch", "mult", "stability", "residual",
                                           "attitude (body axes in orbit axes)"]))
    if note:
        out += ["", note]
    out += [f"continuum: {c.get('description', c)}" for c in doc["continua"]]
    out += [f"note: {m}" for m in doc.get("notes", [])]
    out += [f"diagnostic: {d}" for d in doc["diagnostics"]]
    return "\n".join(out) + "\n"


def dumps(doc: dict) -> str:
    return json.dumps(doc, indent=2, allow_nan=False) + "\n"


def lines(items: Iterable[str]) -> str:
    return "".join(f"{s}\n" for s in items)
