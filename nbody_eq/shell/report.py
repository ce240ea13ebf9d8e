"""The output of ``nbody-eq shell``: one document (schema ``nbody-eq/shell/2``) and its four renderings.

* ``json``: the document, floats rounded to :data:`~nbody_eq.shell.constants.JSON_DIGITS` significant
  digits (stated in the document as ``digits``), ``null`` for unbounded / absent values;
* ``jsonl``: a ``query`` record, one ``row`` record per row, one ``interval`` record per interval, an
  ``end`` record with the message and notes;
* ``csv``: the rows, one header line (the union of the row keys), empty cells for null; rows that end an
  allowed interval carry ``interval``, ``interval_r_lo``, ``interval_r_hi``;
* ``table``: for people -- units in every column header, 6 significant digits, intervals and notes
  below.

The contract is documented in docs/shell.md; keys may be added, their meaning changes only with a new
schema version.  Also here: the dense samples a plot draws (:func:`plot_data`).
"""

from __future__ import annotations

import csv
import io
import json
import math
from typing import Any

import numpy as np

from nbody_eq.shell.constants import JSON_DIGITS, PLOT_SAMPLES, SCHEMA, TABLE_DIGITS
from nbody_eq.shell.errors import NO_VALUE, RAISE, ShellError
from nbody_eq.shell.friction import Friction
from nbody_eq.shell.inversions import Position, Solution
from nbody_eq.shell.physics import Setup, limit_radii, orbit

FORMATS = ("table", "json", "jsonl", "csv")

#: the unit of every row key ("1": dimensionless, shown as "-" in tables; "": not a number)
UNITS = {"r": "m", "elevation": "deg", "h": "m", "slope": "1", "s_r": "1", "r_m": "m", "omega": "rad/s",
         "rpm": "1/min", "period": "s", "v": "m/s", "v_contact": "m/s", "g_eff": "m/s^2", "turned_over": "",
         "mode": "", "mu": "1", "delta": "1", "omega_min": "rad/s", "omega_max": "rad/s", "v_min": "m/s",
         "v_max": "m/s", "s_min": "1", "s_max": "1", "r_min": "m", "r_max": "m", "alpha_min": "deg",
         "alpha_max": "deg", "elevation_min": "deg", "elevation_max": "deg", "mu_needed": "1", "slips": "",
         "decel": "m/s^2", "edge": "", "error": "", "interval": "", "interval_r_lo": "m",
         "interval_r_hi": "m"}


def rounded(x: Any, digits: int = JSON_DIGITS) -> Any:
    """Floats rounded to ``digits`` significant digits (None for non-finite), recursively.

    Parameters
    ----------
    x : object
        A document or any part of one.
    digits : int
        Significant digits (default JSON_DIGITS).

    Returns
    -------
    object
        The same structure, rounded.
    """
    if isinstance(x, dict):
        return {k: rounded(v, digits) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [rounded(v, digits) for v in x]
    if isinstance(x, (bool, np.bool_)):
        return bool(x)
    if isinstance(x, (float, np.floating)):
        x = float(x)
        return float(f"{x:.{digits}g}") if math.isfinite(x) else None
    return x


def describe_setup(setup: Setup, frictions: list[Friction] | None) -> dict[str, Any]:
    """The model part of the document: what was computed, with which assumptions.

    Parameters
    ----------
    setup : Setup
        The shell, the ball, the field and the model.
    frictions : list of Friction or None
        The friction regimes (None: frictionless).

    Returns
    -------
    dict
        The surface, ball, field, model and friction entries.
    """
    model: dict[str, Any] = {"theory": setup.theory, "motion": setup.motion}
    if setup.motion == "rolling" or setup.theory == "schroeer":
        model["inertia_ratio"] = setup.inertia_ratio
    out = {"model": model, "surface": {"kind": setup.surface.name, **setup.surface.params()},
           "field": setup.field.describe(), "ball_radius": setup.ball_radius,
           "fluid": None if setup.fluid is None else setup.fluid.describe()}
    if frictions and setup.motion == "carried":
        out["friction"] = [{"mode": f.mode, "mu": f.mu, "delta": f.delta} for f in frictions]
    if setup.motion == "rolling":
        out["contact"] = {"mu_static": setup.contact.mu_static, "mu_roll": setup.contact.mu_roll}
    return out


def notes_for(setup: Setup, frictions: list[Friction] | None, solution: Solution) -> list[str]:
    """Plain-language remarks that belong with the numbers.

    Parameters
    ----------
    setup : Setup
        The shell, the ball, the field and the model.
    frictions : list of Friction or None
        The friction regimes (None: frictionless).
    solution : Solution
        The rows and intervals.

    Returns
    -------
    list of str
        The notes.
    """
    notes = list(solution.notes)
    if setup.ball_radius is not None:
        which = ("the seed's: omega = sqrt(g s/r) at the contact radius, v = r_m omega"
                 if setup.theory == "schroeer" else "both turn at omega about the axis")
        notes.append(f"v is the speed of the ball's centre (radius r_m), v_contact that of its contact "
                     f"point (radius r); {which}")
    if setup.theory == "schroeer":
        notes.append("model schroeer: the document's formulas as written (docs/shell.md lists what they "
                     "get wrong)")
    if setup.turned_over:
        notes.append("the ball is lighter than the fluid: the shell is turned over (opening downwards), "
                     "g_eff = |g_eff|")
    if setup.fluid is not None and setup.fluid.kind == "still" and setup.theory == "physics":
        notes.append("still fluid: added mass 1/2 rho_f V is included; drag slows the ball, which keeps "
                     "this speed only if driven")
    if setup.motion == "rolling":
        notes.append("rolling without slipping around a resting shell, no spin about the contact normal; "
                     "mu_needed = static friction the contact must offer")
        rows = [r for r in solution.rows if "error" not in r]
        if any(r.get("slips") for r in rows):
            notes.append("slips = yes: mu_static is below mu_needed there, the ball slides instead of "
                         "rolling")
        if setup.contact.mu_roll:
            notes.append("rolling resistance does not hold the height of a rolling ball; it slows it by "
                         "decel: the ball keeps its speed only if driven")
    if frictions and frictions[0].mode == "undecided":
        notes.append("mu'/R = mu_static: rolling or sliding stays undecided; both regimes are listed")
    bad = sum(1 for r in solution.rows if "error" in r)
    if bad:
        notes.append(f"{bad} of {len(solution.rows)} rows have no orbit (column error)")
    return notes


def document(setup: Setup, frictions: list[Friction] | None, position: Position,
             solution: Solution) -> dict[str, Any]:
    """The ``nbody-eq/shell/2`` document: the one source every format is rendered from (not rounded).

    Parameters
    ----------
    setup : Setup
        The shell, the ball, the field and the model.
    frictions : list of Friction or None
        The friction regimes (None: frictionless).
    position : Position
        What was asked (a radius, a range, an elevation, or a rate or speed to invert).
    solution : Solution
        The rows and intervals (:func:`nbody_eq.shell.inversions.solve`).

    Returns
    -------
    dict
        The document (docs/shell.md).
    """
    query: dict[str, Any] = {"position": position.kind, "value": list(position.value)
                             if position.kind == "r_range" else position.value}
    if position.is_inversion:
        query["target"] = {position.target_kind: position.target}
    return {"schema": SCHEMA, "digits": JSON_DIGITS, **describe_setup(setup, frictions), "query": query,
            "rows": solution.rows, "intervals": [iv.as_dict() for iv in solution.intervals],
            "message": solution.message, "notes": notes_for(setup, frictions, solution)}


# --------------------------------------------------------------------------------------------
# Renderings
# --------------------------------------------------------------------------------------------


def _keys(rows: list[dict[str, Any]]) -> list[str]:
    keys: list[str] = []
    for row in rows:
        keys += [k for k in row if k not in keys]
    if any("error" in row for row in rows):  # the error column last
        keys = [k for k in keys if k != "error"] + ["error"]
    return keys


def _cell(x: Any) -> Any:
    if x is None:
        return "—"
    if isinstance(x, bool):
        return "yes" if x else "no"
    if isinstance(x, float):
        return f"{x:.{TABLE_DIGITS}g}"
    return x


def _unit(key: str) -> str:
    """The unit as tables show it."""
    unit = UNITS.get(key, "")
    return "-" if unit == "1" else unit


def _header(key: str) -> str:
    return f"{key} ({_unit(key)})" if _unit(key) else key


def _suffix(key: str, value: Any) -> str:
    unit = UNITS.get(key, "")
    return f" {unit}" if unit not in ("", "1") and value is not None else ""


def _interval_lines(doc: dict[str, Any], intervals) -> list[str]:
    by_regime: dict[tuple, list[str]] = {}
    for iv in intervals:
        by_regime.setdefault((iv.mode, iv.mu), []).append(iv.text())
    target = doc["query"].get("target", {})
    what = ", ".join(f"{k} = {v:.6g} {UNITS[k]}" for k, v in target.items())
    return [f"allowed r ({mode}, mu = {mu:g}) for {what}: {' ∪ '.join(parts)} m"
            for (mode, mu), parts in by_regime.items()]


def render_table(doc: dict[str, Any], intervals=()) -> str:
    """Rows as a table (vertical for a single row), intervals, message and notes below.

    Parameters
    ----------
    doc : dict
        The ``nbody-eq/shell/2`` document (:func:`document`).
    intervals : sequence of Interval
        The allowed intervals, for their text.

    Returns
    -------
    str
        The text.
    """
    from tabulate import tabulate

    rows = doc["rows"]
    parts = []
    if len(rows) == 1:
        parts.append(tabulate([(k, _cell(v), _unit(k)) for k, v in rows[0].items()],
                              headers=("quantity", "value", "unit"), disable_numparse=True))
    elif rows:
        keys = _keys(rows)
        # columns with one value in every row move below the table, to keep it narrow
        same = [k for k in keys if k not in ("r", "error") and all(k in row for row in rows)
                and len({repr(_cell(row[k])) for row in rows}) == 1]
        keys = [k for k in keys if k not in same]
        parts.append(tabulate([[_cell(row.get(k)) for k in keys] for row in rows],
                              headers=[_header(k) for k in keys], disable_numparse=True))
        if same:
            parts.append("in every row: " + ", ".join(
                f"{k} = {_cell(rows[0][k])}{_suffix(k, rows[0][k])}" for k in same))
    parts += _interval_lines(doc, intervals)
    if doc["message"]:
        parts.append(doc["message"])
    parts += [f"note: {n}" for n in doc["notes"]]
    return "\n".join(parts).strip("\n") + "\n"


def render_json(doc: dict[str, Any]) -> str:
    """The document as JSON, rounded (:func:`rounded`).

    Parameters
    ----------
    doc : dict
        The ``nbody-eq/shell/2`` document (:func:`document`).

    Returns
    -------
    str
        The text.
    """
    from nbody_eq.render.documents import dumps

    return dumps(rounded(doc))


def render_jsonl(doc: dict[str, Any]) -> str:
    """The document as JSON lines: a query record, one record per row and per interval, an end record.

    Parameters
    ----------
    doc : dict
        The ``nbody-eq/shell/2`` document (:func:`document`).

    Returns
    -------
    str
        The text.
    """
    doc = rounded(doc)
    head = {k: v for k, v in doc.items() if k not in ("rows", "intervals", "message", "notes")}
    lines = [json.dumps({"record": "query", **head}, ensure_ascii=False)]
    lines += [json.dumps({"record": "row", **row}, ensure_ascii=False) for row in doc["rows"]]
    lines += [json.dumps({"record": "interval", **iv}, ensure_ascii=False) for iv in doc["intervals"]]
    lines.append(json.dumps({"record": "end", "rows": len(doc["rows"]), "message": doc["message"],
                             "notes": doc["notes"]}, ensure_ascii=False))
    return "\n".join(lines) + "\n"


def render_csv(doc: dict[str, Any]) -> str:
    """The rows as CSV, each interval end marked with its interval.

    Parameters
    ----------
    doc : dict
        The ``nbody-eq/shell/2`` document (:func:`document`).

    Returns
    -------
    str
        The text.
    """
    rows = [dict(row) for row in doc["rows"]]
    for i, iv in enumerate(doc["intervals"], start=1):
        for row in rows:
            if row.get("edge") and row.get("mode") == iv["mode"] and row["r"] in (iv["r_lo"], iv["r_hi"]):
                row.update(interval=i, interval_r_lo=iv["r_lo"], interval_r_hi=iv["r_hi"])
    rows = rounded(rows)
    keys = _keys(rows) or ["r", "h", "slope", "omega", "rpm", "period", "v", "g_eff"]
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=keys, lineterminator="\n")
    writer.writeheader()
    for row in rows:
        writer.writerow({k: ("" if row.get(k) is None else str(row[k]).lower() if isinstance(row[k], bool)
                             else row[k]) for k in keys})
    return buf.getvalue()


def render(doc: dict[str, Any], fmt: str, intervals=()) -> str:
    """The document in one format.

    Parameters
    ----------
    doc : dict
        The ``nbody-eq/shell/2`` document (:func:`document`).
    fmt : str
        One of :data:`FORMATS`.
    intervals : sequence of Interval
        For the table.

    Returns
    -------
    str
        The text.
    """
    if fmt == "json":
        return render_json(doc)
    if fmt == "jsonl":
        return render_jsonl(doc)
    if fmt == "csv":
        return render_csv(doc)
    if fmt == "table":
        return render_table(doc, intervals)
    raise ShellError(f"--format must be one of {', '.join(FORMATS)}, got {fmt!r}")


# --------------------------------------------------------------------------------------------
# What a plot draws
# --------------------------------------------------------------------------------------------


def _plot_span(setup: Setup, solution: Solution) -> tuple[float, float]:
    surface = setup.surface
    rs = [row["r"] for row in solution.rows if "error" not in row]
    rs += [x for iv in solution.intervals for x in (iv.lo, iv.hi) if math.isfinite(x) and x > 0]
    hi_surface = surface.r_hi if math.isfinite(surface.r_hi) else None
    lo, hi = (min(rs), max(rs)) if rs else (0.0, 0.0)
    if hi <= lo or solution.intervals or len(rs) <= 2:  # a point or an inversion: the whole surface
        lo = surface.r_lo
        hi = hi_surface if hi_surface is not None else 1.5 * max(hi, surface.scale)
    return lo, hi


def plot_data(setup: Setup, frictions: list[Friction] | None, position: Position,
              solution: Solution, samples: int = PLOT_SAMPLES) -> dict[str, Any]:
    """Dense curves (rows over ``samples`` radii spanning the answer), the table's rows as markers, the
    limit radii, the inversion's target and the allowed intervals -- what ``draw_shell`` needs.  A radius
    where a value leaves the floating-point range is left out of the curve.

    Parameters
    ----------
    setup : Setup
        The shell, the ball, the field and the model.
    frictions : list of Friction or None
        The friction regimes (None: frictionless).
    position : Position
        What was asked.
    solution : Solution
        The answer.
    samples : int
        Points of a curve (default PLOT_SAMPLES).

    Returns
    -------
    dict
        The figure's data.
    """
    with np.errstate(**RAISE):
        return _plot_data(setup, frictions, position, solution, samples)


def _plot_data(setup: Setup, frictions: list[Friction] | None, position: Position,
               solution: Solution, samples: int) -> dict[str, Any]:
    lo, hi = _plot_span(setup, solution)
    regimes = list(frictions) if (frictions and setup.motion == "carried") else [None]
    limits = []
    for fr in regimes:
        if fr is not None and fr.mu > 0 and setup.motion == "carried" and setup.surface.name != "cone":
            limits += [(name, x) for name, x in zip(("r_min", "r_max"), limit_radii(setup, fr), strict=True)
                       if x is not None]
    if position.kind != "r_range" and math.isfinite(setup.surface.r_hi) and limits:  # show them too
        lo, hi = min(lo, *(x for _, x in limits)), max(hi, *(x for _, x in limits))
    closed = setup.surface.closed
    radii = np.linspace(lo, hi, samples) if closed else np.linspace(lo, hi, samples + 2)[1:-1]
    curve = []
    for fr in regimes:
        for r in radii:
            try:
                curve.append(orbit(setup, float(r), fr))
            except NO_VALUE:
                continue
    target = None
    if position.is_inversion:
        target = (position.target_kind, position.target)
    return {"curve": curve, "points": [r for r in solution.rows if "error" not in r], "limits": limits,
            "target": target, "intervals": [(iv.lo, iv.hi) for iv in solution.intervals],
            "motion": setup.motion, "finite_ball": setup.ball_radius is not None}


def plot_title(setup: Setup) -> str:
    """The surface, ball, gravity and model, with units, for a figure title.

    Parameters
    ----------
    setup : Setup
        The shell, the ball, the field and the model.

    Returns
    -------
    str
        The title.
    """
    surface = setup.surface
    units = {"half_angle": "°"}
    shape = ", ".join(f"{k} = {v:g}{units.get(k, ' m')}" for k, v in surface.params().items()
                      if isinstance(v, (int, float)))
    ball = f", ball a = {setup.ball_radius:g} m" if setup.ball_radius is not None else ", point ball"
    field = setup.field
    if field.is_planet:
        grav = f"on {field.planet}" if field.planet else f"planet R_p = {field.planet_radius:g} m"
    else:
        grav = f"g = {field.g:g} m/s²"
    extra = [setup.theory, setup.motion]
    if setup.fluid is not None:
        extra.append(f"{setup.fluid.kind} fluid {setup.fluid.density:g} kg/m³")
    return f"{surface.name} ({shape}){ball}; {grav}; {', '.join(extra)}"
