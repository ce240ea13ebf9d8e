"""The versioned JSON documents (``docs/schema.md``) every output format is rendered from, and the way
back: a saved solve document read as a :class:`~nbody_eq.equilibria.enumerate.SolveResult`
(:mod:`nbody_eq.render.saved`).

Within a schema version keys may be added, never change meaning.  Numbers are rounded to
``DIGITS`` significant digits (residuals to 3), below ``UNDERFLOW`` in magnitude written 0; non-finite
numbers are written as ``null``."""

from __future__ import annotations

import hashlib
import json
import math
from collections.abc import Iterable

import numpy as np

from nbody_eq import __version__
from nbody_eq.equilibria.enumerate import (
    BranchSummary,
    Continuum,
    Equilibrium,
    SolveResult,
)
from nbody_eq.model import System
from nbody_eq.tolerances import OUTPUT_UNDERFLOW as UNDERFLOW

SOLVE_SCHEMA = "nbody-eq/solve/5"
# solve/4 is solve/5 with the equilibria as a list of objects (the form solve/5 unpacks to: `unpack`);
# solve/3 is solve/4 without the certificates; solve/2's `complete` is solve/3's `complete_searched`
SAVED_SCHEMAS = (SOLVE_SCHEMA, "nbody-eq/solve/4", "nbody-eq/solve/3", "nbody-eq/solve/2")
DESCRIBE_SCHEMA = "nbody-eq/describe/1"
BATCH_SCHEMA = "nbody-eq/batch/5"  # batch/4: its results were solve/4 documents
VALIDATE_SCHEMA = "nbody-eq/validate/1"
DIGITS = 12
CERTIFICATE_DIGITS = 3  # the certificate's bounds: rounded up (they stay bounds), round-off-level values
JSON_WIDTH = 100  # a JSON object or list that fits in this many columns is written on one line
RECORD_WIDTH = 140  # an object of scalars only (a certificate) that fits in this many is written on one line
ONE_PER_LINE = ("rows", "reasons")  # a table's (:func:`pack`) members: each on one line, however long


def number(x: float, digits: int = DIGITS) -> float | None:
    """A float for JSON.

    Parameters
    ----------
    x : float
        Any float.
    digits : int
        Significant digits kept (default DIGITS).

    Returns
    -------
    float or None
        ``x`` rounded (0 below UNDERFLOW in magnitude), None for a non-finite value.
    """
    x = float(x)
    if not math.isfinite(x):
        return None
    if abs(x) < UNDERFLOW:
        return 0.0
    return float(f"{x:.{digits}g}")


def upper(x: float | None, digits: int = CERTIFICATE_DIGITS) -> float | None:
    """An upper bound for JSON: ``x`` (≥ 0) rounded *up* to ``digits`` significant digits, so that the
    number written stays a bound (None for None and non-finite values).

    >>> upper(1.2301e-14), upper(0.0), upper(None)
    (1.24e-14, 0.0, None)
    """
    if x is None or not math.isfinite(x):
        return None
    y = float(f"{x:.{digits - 1}e}")
    if y < x:
        mantissa, exponent = f"{x:.{digits - 1}e}".split("e")
        y = float(f"{float(mantissa) + 10.0 ** (1 - digits):.{digits - 1}f}e{exponent}")
    return y


def certificate_dict(cert: dict | None) -> dict | None:
    """The ``certificate`` of an equilibrium for JSON: its bounds rounded up to CERTIFICATE_DIGITS."""
    if cert is None:
        return None
    return {k: (upper(v) if k in ("alpha", "beta", "gamma", "radius") else v) for k, v in cert.items()}


def clean(obj):
    """Make numpy scalars and arrays, tuples, enums and non-finite floats JSON-safe, recursively.

    Parameters
    ----------
    obj : object
        A document or any part of one.

    Returns
    -------
    object
        The same structure of dicts, lists, str, int, float (rounded by :func:`number`), bool and None.
    """
    if isinstance(obj, dict):
        return {str(k): clean(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [clean(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return clean(obj.tolist())
    if isinstance(obj, (np.bool_, bool)):
        return bool(obj)
    if isinstance(obj, (np.integer, int)):
        return int(obj)
    if isinstance(obj, (np.floating, float)):
        return number(obj)
    if hasattr(obj, "value") and isinstance(obj.value, str):  # str Enums
        return obj.value
    return obj


def _scalar(x) -> bool:
    return x is None or isinstance(x, (bool, int, float, str))


def _flat(obj) -> bool:
    """A vector (a list of scalars) or a matrix (a list of vectors): written on one line."""
    return isinstance(obj, (list, tuple)) and all(
        _scalar(v) or (isinstance(v, (list, tuple)) and all(map(_scalar, v))) for v in obj)


def _encode(obj, indent: str, key: int = 0, rows: bool = False) -> str:
    """``obj`` at ``indent``, after a key of ``key`` characters: on one line when it is a vector or matrix
    or fits in JSON_WIDTH columns (an object of scalars only: RECORD_WIDTH), else one member per line; the
    members of a table's ``rows`` or ``reasons`` (``rows`` true) each on one line, however long."""
    line = json.dumps(obj, allow_nan=False, ensure_ascii=False)
    if (not isinstance(obj, (dict, list, tuple)) or (_flat(obj) and not rows)
            or len(indent) + key + len(line) <= JSON_WIDTH
            or (isinstance(obj, dict) and all(map(_scalar, obj.values()))
                and len(indent) + key + len(line) <= RECORD_WIDTH)):
        return line
    inner = indent + "  "
    if isinstance(obj, dict):
        table = "columns" in obj and "rows" in obj
        items = [(name := json.dumps(str(k), ensure_ascii=False) + ": ")
                 + _encode(v, inner, len(name), rows=table and k in ONE_PER_LINE and isinstance(v, list))
                 for k, v in obj.items()]
        return "{\n" + ",\n".join(inner + i for i in items) + "\n" + indent + "}"
    if rows:
        members = [json.dumps(v, allow_nan=False, ensure_ascii=False) for v in obj]
    else:
        members = [_encode(v, inner) for v in obj]
    return "[\n" + ",\n".join(inner + m for m in members) + "\n" + indent + "]"


def dumps(doc: dict) -> str:
    """A JSON document for people and programs: two-space indentation, but every vector and matrix on one
    line (``[[1.0, 0.0], [0.0, 1.0]]``), any object or list that fits in JSON_WIDTH columns, and each row
    of a table (:func:`pack`) — the same JSON as ``json.dumps(doc, indent=2)``, about 40 % smaller.

    Parameters
    ----------
    doc : dict
        A JSON-safe document (:func:`clean`).

    Returns
    -------
    str
        The text, ending in a newline.
    """
    return _encode(doc, "") + "\n"


# ------------------------------------------------------------------------------------------ tables
class TableError(ValueError):
    """A packed ``equilibria`` table that does not have the documented form (:func:`unpack`)."""


_POOLED = "reason"  # the key whose strings a packed table writes once, in its `reasons`, and cites by index


def pack(doc: dict) -> dict:
    """The file form of a solve document (``nbody-eq/solve/5``) or of a batch of them: each
    ``equilibria`` list written as a table (:func:`equilibria_table`), integral numbers without a
    fraction (``0``, not ``0.0``). :func:`unpack` restores ``doc``; nothing is rounded or dropped.

    Parameters
    ----------
    doc : dict
        A solve document (:func:`solve_dict`) or a batch document (``results[].result`` solve documents).

    Returns
    -------
    dict
        The document to write.
    """
    if "results" in doc:
        return {**doc, "results": [{**r, "result": None if r.get("result") is None else pack(r["result"])}
                                   for r in doc["results"]]}
    return _integral({**doc, "equilibria": equilibria_table(doc["equilibria"])})


def _integral(obj):
    """``obj`` with every integral float (within a double's exact integers) written as an int."""
    if isinstance(obj, dict):
        return {k: _integral(v) for k, v in obj.items()}
    if isinstance(obj, list):
        return [_integral(v) for v in obj]
    if isinstance(obj, float) and obj.is_integer() and abs(obj) < 2.0 ** 53:
        return int(obj)
    return obj


def _spec(values: list) -> str | list | None:
    """The sub-columns of a column whose values are all None or objects with the same keys in the same
    order (at least one object): its keys, each with its own sub-columns where they have them; else None."""
    objects = [v for v in values if v is not None]
    if not objects or not all(isinstance(v, dict) and list(v) == list(objects[0]) for v in objects):
        return None
    return [_column(k, [v[k] for v in objects]) for k in objects[0]]


def _column(key: str, values: list) -> str | dict:
    """A column's entry in ``columns``: its key, or ``{key: sub-columns}`` for a group of objects."""
    sub = _spec(values)
    return key if sub is None else {key: sub}


def _cells(columns: list, record: dict, reasons: dict[str, int]) -> list:
    """One record as a row of cells in the order of ``columns``; a group's cell a list (or None)."""
    row = []
    for c in columns:
        key, sub = (c, None) if isinstance(c, str) else next(iter(c.items()))
        v = record[key]
        if sub is not None and v is not None:
            v = _cells(sub, v, reasons)
        elif key == _POOLED and isinstance(v, str):
            v = reasons.setdefault(v, len(reasons))
        row.append(v)
    return row


def equilibria_table(records: list[dict]) -> dict | list[dict]:
    """The equilibria as a table: ``columns`` (each a key, or for an object of the same keys in every
    equilibrium — ``stability``, ``certificate`` — ``{key: [its keys]}``, recursively), ``reasons`` (every
    distinct ``reason`` string once) and ``rows`` (one list of cells per equilibrium, in column order; a
    group's cell the list of its values, or null; a ``reason`` cell the index of its string in ``reasons``).

    Parameters
    ----------
    records : list of dict
        The equilibria (:func:`equilibrium_dict`).

    Returns
    -------
    dict or list
        The table; ``records`` itself when they do not all have the same keys (then no table is shorter).
    """
    if records and any(list(r) != list(records[0]) for r in records):
        return records
    columns = [_column(k, [r[k] for r in records]) for k in (records[0] if records else ())]
    reasons: dict[str, int] = {}
    rows = [_cells(columns, r, reasons) for r in records]
    return {"columns": columns, "reasons": list(reasons), "rows": rows}


def unpack(doc: dict) -> dict:
    """The in-memory form of a saved solve or batch document: a packed ``equilibria`` table
    (:func:`pack`) back as the list of objects :func:`solve_dict` made; any other document unchanged.

    Parameters
    ----------
    doc : dict
        A parsed document.

    Returns
    -------
    dict
        The same document with its equilibria as objects.

    Raises
    ------
    TableError
        When a table is not of the documented form (naming the part).
    """
    if not isinstance(doc, dict):
        return doc
    if isinstance(doc.get("results"), list):
        return {**doc, "results": [{**r, "result": unpack(r["result"])}
                                   if isinstance(r, dict) and isinstance(r.get("result"), dict) else r
                                   for r in doc["results"]]}
    table = doc.get("equilibria")
    if not isinstance(table, dict):
        return doc
    return {**doc, "equilibria": equilibria_records(table)}


def equilibria_records(table: dict) -> list[dict]:
    """The equilibria of a table (:func:`equilibria_table`) as objects.

    Raises
    ------
    TableError
        When ``columns``, ``reasons`` or a row is not of the documented form.
    """
    columns, reasons, rows = table.get("columns"), table.get("reasons", []), table.get("rows")
    _check_columns(columns, "equilibria.columns")
    if not isinstance(reasons, list) or not all(isinstance(r, str) for r in reasons):
        raise TableError("equilibria.reasons: expected a list of strings")
    if not isinstance(rows, list):
        raise TableError("equilibria.rows: expected a list of rows")
    return [_record(columns, row, reasons, f"equilibria.rows[{k}]") for k, row in enumerate(rows)]


def _check_columns(columns, where: str) -> None:
    if not isinstance(columns, list):
        raise TableError(f"{where}: expected a list of column names")
    seen: set[str] = set()
    for c in columns:
        if isinstance(c, dict) and len(c) == 1:
            (key, sub), = c.items()
            _check_columns(sub, f"{where}.{key}")
        elif isinstance(c, str):
            key = c
        else:
            raise TableError(f"{where}: expected a column name or {{name: [columns]}}; found {str(c)[:40]}")
        if key in seen:
            raise TableError(f"{where}: column {key[:40]!r} listed twice")
        seen.add(key)


def _record(columns: list, row, reasons: list[str], where: str) -> dict:
    if not isinstance(row, list) or len(row) != len(columns):
        raise TableError(f"{where}: expected a list of {len(columns)} cells; found {str(row)[:60]}")
    out = {}
    for c, v in zip(columns, row, strict=True):
        key, sub = (c, None) if isinstance(c, str) else next(iter(c.items()))
        if sub is not None and v is not None:
            v = _record(sub, v, reasons, f"{where}.{key}")
        elif key == _POOLED and v is not None:
            if isinstance(v, bool) or not isinstance(v, int) or not 0 <= v < len(reasons):
                raise TableError(f"{where}.{key}: expected an index into equilibria.reasons "
                                 f"(0 to {len(reasons) - 1}); found {str(v)[:40]}")
            v = reasons[v]
        out[key] = v
    return out


def loads(text: str) -> dict:
    """A solve or batch document's text (``--format json``) parsed and unpacked (:func:`unpack`)."""
    return unpack(json.loads(text))


def lines(records: Iterable[dict]) -> str:
    """JSON lines: one compact record per line.

    Parameters
    ----------
    records : iterable of dict
        JSON-safe records.

    Returns
    -------
    str
        The text, each record ending in a newline.
    """
    return "".join(json.dumps(r, allow_nan=False, ensure_ascii=False) + "\n" for r in records)


# ------------------------------------------------------------------------------------------ system
def fingerprint(system: System) -> str:
    """A digest of everything the equilibria depend on (masses, inertias, joints and their points, normals):
    a saved result is reused only for the system it was computed for.

    Parameters
    ----------
    system : System
        The system.

    Returns
    -------
    str
        A hexadecimal digest.
    """
    h = hashlib.sha256()
    for b in system.bodies:
        h.update(b.name.encode())
        h.update(np.asarray([b.mass], float).tobytes())
        h.update(np.asarray(b.inertia, float).tobytes())
        h.update(b"-" if b.normal is None else np.asarray(b.normal, float).tobytes())
    for j in system.joints:
        h.update(j.name.encode())
        h.update(np.asarray(j.bodies, np.int64).tobytes())
        for p in j.points:
            h.update(np.asarray(p, float).tobytes())
        h.update(j.type.encode())
        for a in j.axes:
            h.update(np.asarray(a, float).tobytes())
        h.update(np.asarray(j.stiffness, float).tobytes() + np.asarray(j.damping, float).tobytes())
        if j.built is not None:  # as built (a file without `built` keeps its old fingerprint)
            h.update(b"built" + np.asarray(j.built, float).tobytes() + np.asarray(j.rest, float).tobytes())
    h.update(np.asarray([system.mean_motion or 0.0], float).tobytes())
    return h.hexdigest()[:16]


def system_dict(system: System) -> dict:
    """The ``system`` entry of every document: name, body names, source file and fingerprint.

    Parameters
    ----------
    system : System
        The system.

    Returns
    -------
    dict
        JSON-safe.
    """
    return {"name": system.name, "bodies": [b.name for b in system.bodies],
            "source": None if system.config is None else system.config.source,
            "fingerprint": fingerprint(system)}


# ------------------------------------------------------------------------------------------ describe
def describe_dict(system: System) -> dict:
    """The derived quantities of docs/physics.md §2, as the ``describe --format json`` document.

    Parameters
    ----------
    system : System
        The system.

    Returns
    -------
    dict
        The ``nbody-eq/describe/1`` document.
    """
    return clean({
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


# ------------------------------------------------------------------------------------------ solve
def equilibrium_dict(eq: Equilibrium) -> dict:
    """One equilibrium as the solve document lists it (docs/schema.md).

    Parameters
    ----------
    eq : Equilibrium
        A listed equilibrium.

    Returns
    -------
    dict
        JSON-safe: id, families, rotations, multiplicity, residuals, branch, verdict and the rest.
    """
    return clean({
        "id": eq.id, "families": list(eq.families), "rotations": eq.rotations,
        "multiplicity": eq.multiplicity, "residual": number(eq.residual, 3),
        "inertia_off_diagonality": number(eq.off_diagonality, 3), "branch": eq.branch,
        "verdict": None if eq.stability is None else eq.stability.verdict.value,
        "stability": None if eq.stability is None else eq.stability.as_dict(),
        "interference": None if eq.interference is None else [list(p) for p in eq.interference],
        **({"joints": list(eq.joints)} if eq.joints is not None else {}),
        "certificate": certificate_dict(eq.certificate),
    })


def summary_dict(s: BranchSummary) -> dict:
    """One branch summary as the solve document lists it.

    Parameters
    ----------
    s : BranchSummary
        A family branch's summary.

    Returns
    -------
    dict
        JSON-safe; ``certificate`` only when the branch has one.
    """
    return clean({"family": s.family, "branch": s.branch, "tuples": s.solutions, "method": s.method,
                  "complete": s.complete, "continua": s.continua, "certified_distinct": s.certified_distinct,
                  "proof": s.proof,
                  **({"certificate": dict(s.certificate)} if s.certificate is not None else {})})


def continuum_dict(c: Continuum) -> dict:
    """One continuum (a one-parameter family of equilibria) as the solve document lists it.

    Parameters
    ----------
    c : Continuum
        The continuum.

    Returns
    -------
    dict
        JSON-safe: family, branch, kind, description and its details.
    """
    return clean({"family": c.family, "branch": c.branch, "kind": c.kind, "description": c.description,
                  **dict(c.details)})


def solve_dict(result: SolveResult) -> dict:
    """The ``nbody-eq/solve/4`` document: the one source every output format is rendered from.

    Parameters
    ----------
    result : SolveResult
        A solve's result.

    Returns
    -------
    dict
        The document (docs/schema.md).
    """
    return {
        "schema": SOLVE_SCHEMA,
        "version": __version__,
        "system": system_dict(result.system),
        "scope": [{"family": s.family, "searched": s.searched, "reason": s.reason, "proof": s.proof,
                   "certified_distinct": s.certified_distinct} for s in result.scope],
        "seed": result.seed,
        "total": len(result.equilibria) if result.total is None else result.total,
        "equilibria": [equilibrium_dict(e) for e in result.equilibria],
        "continua": [continuum_dict(c) for c in result.continua],
        "summary": [summary_dict(s) for s in result.summary],
        "complete": bool(result.complete),
        "complete_searched": bool(result.complete_searched),
        "proven": bool(result.proven),
        "incompleteness": result.incompleteness,
        "diagnostics": list(result.diagnostics),
        "notes": list(result.notes),
        **({"warnings": warnings} if (warnings := config_warnings(result.system)) else {}),
    }


def config_warnings(system) -> list[str]:
    """The plausibility warnings of the system's configuration (a joint point outside its body, units
    that look wrong, a universal joint in gimbal lock: :func:`nbody_eq.config.plausibility_warnings`)."""
    from nbody_eq.config import plausibility_warnings

    config = getattr(system, "config", None)
    return plausibility_warnings(config) if config is not None else []


# ------------------------------------------------------------------------------------------ rows
CERTIFICATE_FIELDS = ["method", "alpha", "beta", "gamma", "radius", "real"]  # as certificate_<field> in CSV
CSV_FIELDS = ["id", "families", "branch", "multiplicity", "residual", "verdict", "interference",
              *(f"certificate_{f}" for f in CERTIFICATE_FIELDS)]


def solve_records(doc: dict, file: str | None = None) -> Iterable[dict]:
    """JSON-lines records: the system, each equilibrium, each continuum, and an end record.

    Parameters
    ----------
    doc : dict
        A solve document (:func:`solve_dict`).
    file : str, optional
        The file, added to every record (batches).

    Yields
    ------
    dict
        The records in that order.
    """
    where = {"file": file} if file else {}
    yield {"schema": SOLVE_SCHEMA, "record": "system", **where, **doc["system"], "scope": doc["scope"]}
    for eq in doc["equilibria"]:
        yield {"record": "equilibrium", **where, **eq}
    for c in doc["continua"]:
        yield {"record": "continuum", **where, **c}
    yield {"record": "end", **where, "complete": doc["complete"],
           "complete_searched": doc["complete_searched"], "proven": doc["proven"],
           "incompleteness": doc["incompleteness"],
           "diagnostics": doc["diagnostics"],
           "count": len(doc["equilibria"]), "total": doc["total"]}


def solve_rows(doc: dict, *, rotations: bool = True) -> tuple[list[str], list[list]]:
    """CSV header and rows: one row per equilibrium.

    Parameters
    ----------
    doc : dict
        A solve document (:func:`solve_dict`).
    rotations : bool
        Whether the rotations are included, flattened row-major (R_<body>_<row><col>).

    Returns
    -------
    tuple
        (header, rows).
    """
    names = doc["system"]["bodies"]
    header = list(CSV_FIELDS)
    if rotations:
        header += [f"R_{name}_{r}{c}" for name in names for r in (1, 2, 3) for c in (1, 2, 3)]
    rows = []
    for e in doc["equilibria"]:
        inter = "" if e["interference"] is None else ";".join("+".join(p) for p in e["interference"])
        cert = e.get("certificate") or {}
        row = [e["id"], ";".join(e["families"]), e["branch"], e["multiplicity"], e["residual"],
               e["verdict"] or "", inter]
        row += ["" if cert.get(f) is None else cert[f] for f in CERTIFICATE_FIELDS]
        rows.append(row + (list(np.ravel(e["rotations"])) if rotations else []))
    return header, rows


def csv_text(header: list[str], rows: Iterable[list]) -> str:
    """CSV text (comma-separated, one line per row, quoted where needed).

    Parameters
    ----------
    header : list of str
        The column names.
    rows : iterable of list
        The rows.

    Returns
    -------
    str
        The text.
    """
    import csv
    import io

    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(header)
    writer.writerows(rows)
    return buf.getvalue()
