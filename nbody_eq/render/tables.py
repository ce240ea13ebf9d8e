"""Tables for people (tabulate), rendered from the JSON documents of :mod:`documents`."""

from __future__ import annotations

import textwrap

import numpy as np

from nbody_eq.model import System
from nbody_eq.tolerances import AXIS_LABEL_TOL

TABLE_ROW_LIMIT = 200  # equilibria listed in a table before it shows only the stable ones


def _fmt(x: float | None) -> str:
    return "-" if x is None else f"{x:.6g}"


def _vec(v) -> str:
    return "(" + ", ".join(_fmt(x) for x in v) + ")"


def _list(v) -> str:
    return ", ".join(_fmt(x) for x in v)


def _tabulate(rows, headers, **kw) -> str:
    from tabulate import tabulate

    return tabulate(rows, headers=headers, **kw)


# ------------------------------------------------------------------------------------------ describe
def describe_table(system: System) -> str:
    """``nbody-eq describe`` for people: the bodies with their derived quantities (docs/physics.md §2) and
    the joints.

    Parameters
    ----------
    system : System
        The system.

    Returns
    -------
    str
        The text.
    """
    names = [b.name for b in system.bodies]
    out = [f"System '{system.name}': {system.n} bodies, {len(system.joints)} joints, "
           f"total mass {system.total_mass:.6g}", ""]
    rows = []
    for i, b in enumerate(system.bodies):
        K = system.augmented_inertia[i]
        rows.append([b.name, f"{b.mass:.6g}", _vec(np.diag(b.inertia)), _vec(system.barycentres[i]),
                     _vec(np.diag(K)), _vec([-K[0, 1], -K[0, 2], -K[1, 2]])])
    out.append(_tabulate(rows, ["body", "mass", "I11 I22 I33", "barycentre b_i", "K11 K22 K33",
                                "K12 K13 K23 (products)"]))
    out += ["", "B_ik: barycentre of i -> CM of i (k = i) or joint point towards k, body-i axes"]
    out.append(_tabulate([[names[i]] + [_vec(system.B[i, k]) for k in range(system.n)]
                          for i in range(system.n)], ["i \\ k", *names]))
    out += ["", "A (2.1-4): A_ii = K(i), A_ij = M B_ij B_jiᵀ  (rows/columns: body.axis)"]
    labels = [f"{names[i]}.{x}" for i in range(system.n) for x in (1, 2, 3)]
    out.append(_tabulate([[labels[r]] + [f"{v:.6g}" for v in system.A[r]] for r in range(3 * system.n)],
                         ["", *labels]))
    return "\n".join(out) + "\n"


# ------------------------------------------------------------------------------------------ width
PIPE_WIDTH = 110  # columns of a table written to a pipe or a file (no terminal to measure), COLUMNS unset


def output_width(output: str | None = None) -> int:
    """The columns a table may use: ``COLUMNS`` when set, else the terminal's width when the table goes to
    the terminal, else PIPE_WIDTH.

    Parameters
    ----------
    output : str, optional
        The output file (None or ``-``: standard output).

    Returns
    -------
    int
        Columns.
    """
    import os
    import shutil

    if os.environ.get("COLUMNS", "").strip().isdigit():
        return max(int(os.environ["COLUMNS"]), 40)
    if output and output != "-":
        return PIPE_WIDTH
    return shutil.get_terminal_size((PIPE_WIDTH, 24)).columns


def _widest(text: str) -> int:
    return max((len(line) for line in text.splitlines()), default=0)


# ------------------------------------------------------------------------------------------ solve
def attitude_text(R, *, digits: int = 4, sep: str = " ", name: str | None = None) -> str:
    """Compact attitude: where each body axis points, when it is along an orbit axis; else the orbit
    components of e1, e2, e3.

    Parameters
    ----------
    R : array_like
        One body's attitude (3, 3), body axes to orbit axes.
    digits : int
        Decimals of the components.
    sep : str
        Between the axes (a newline: one axis per line).
    name : str, optional
        The body: 'name: …' on one line, or, when ``sep`` is a newline, 'name:' and the axes on lines of
        their own.

    Returns
    -------
    str
        The text.
    """
    R = np.asarray(R)
    parts = []
    for k in range(3):
        col = R[:, k]
        j = int(np.argmax(np.abs(col)))
        if abs(abs(col[j]) - 1.0) < AXIS_LABEL_TOL:
            parts.append(f"e{k + 1}{'-' if col[j] < 0 else '+'}x{j + 1}")
        else:
            parts.append(f"e{k + 1}=(" + ",".join(f"{c:+.{digits}f}" for c in col) + ")")
    aligned = all("=" not in p for p in parts)
    if name is None:
        return (" " if aligned else sep).join(parts)
    if aligned or sep == " ":
        return f"{name}: " + " ".join(parts)
    return sep.join([f"{name}:", *parts])


BRANCH_WRAP = 12  # columns of a wrapped branch label ('box1:+e3 box2:+e3' on two lines)
# How the equilibrium rows are narrowed, in turn, until the table fits: the first is the wide layout.
_LAYOUTS = ({"wrap": False, "attitude": {}},
            {"wrap": True, "attitude": {}},
            {"wrap": True, "attitude": {"sep": "\n"}},
            {"wrap": True, "attitude": {"sep": "\n", "digits": 3}},
            {"wrap": True, "attitude": {"sep": "\n", "digits": 2}})


def _why_not(scope: dict) -> str:
    """Why a family was not searched, as a phrase starting with 'not'."""
    return scope["reason"] if scope["reason"].startswith("not ") else f"not searched: {scope['reason']}"


def scope_text(doc: dict) -> str:
    """Which families were searched, and why the others were not.

    Parameters
    ----------
    doc : dict
        A solve document.

    Returns
    -------
    str
        One line.
    """
    searched = [s["family"] for s in doc["scope"] if s["searched"]]
    skipped = [f"{s['family']} {_why_not(s)}" for s in doc["scope"] if not s["searched"]]
    text = "searched: " + (", ".join(searched) or "nothing") + ("; " + "; ".join(skipped) if skipped else "")
    if any("--skip" in (s["reason"] or "") for s in doc["scope"]):
        text += " (ids numbered over the searched families)"
    return text


def completeness_text(doc: dict) -> str:
    """What a solve document's ``complete`` means, in words.

    Parameters
    ----------
    doc : dict
        A solve document.

    Returns
    -------
    str
        'complete', or 'INCOMPLETE: the 3-D equilibria were not searched (n = 4 > 3 bodies)' and the like.
    """
    from nbody_eq.equilibria.enumerate import FamilyScope, incompleteness

    if doc["complete"]:
        return "complete: every family searched and certified" + (
            ", every solution proven" if doc.get("proven") else "")
    scope = [FamilyScope(s["family"], s["searched"], s["reason"]) for s in doc["scope"]]
    why = incompleteness(scope, doc["complete_searched"]) or "incomplete"
    return "INCOMPLETE" + why.removeprefix("incomplete")


def headline(doc: dict) -> str:
    """The first line of a solve table: the system, how many classes, completeness and scope.

    Parameters
    ----------
    doc : dict
        A solve document.

    Returns
    -------
    str
        One line.
    """
    names = doc["system"]["bodies"]
    shown = len(doc["equilibria"])
    total = doc["total"]
    listed = "" if shown == total else f" ({shown} listed)"
    return (f"System '{doc['system']['name']}': {len(names)} bodies; {total} equilibrium classes{listed}"
            f" — {completeness_text(doc)} — {scope_text(doc)}")


JOINTS_HEADER = "joints as built: angle, spring torque, torque across the axes"


def _equilibria_table(eqs: list[dict], names: list[str], width: int | None) -> str:
    """The equilibria, one row each, in the widest of the _LAYOUTS that fits ``width`` columns (the
    narrowest when none does; the wide one when ``width`` is None)."""
    judged = any(e["interference"] is not None for e in eqs)
    built = any(e.get("joints") for e in eqs)  # the mechanism as built: its joints' angles and loads
    for layout in _LAYOUTS:
        wrap, attitude = layout["wrap"], layout["attitude"]
        words = "\n" if wrap else " "  # between the words of a cell
        headers = (["id", "families", "branch", "mult", "stability"] + (["interference"] if judged else [])
                   + (["residual\ncertified"] if wrap else ["residual", "certified"])
                   + ["attitude (body\naxes in orbit axes)" if wrap
                      else "attitude (body axes in orbit axes)"]
                   + ([JOINTS_HEADER.replace(", ", ",\n") if wrap else JOINTS_HEADER] if built else []))
        rows = []
        for e in eqs:
            verdict = e["verdict"] or "-"
            if (ball := (e.get("stability") or {}).get("ball_joint")) is not None:
                joints = f"ball joints:{words}{ball['verdict']}"
                verdict += f"\n{joints}" if wrap else f" ({joints})"
            branch = textwrap.fill(e["branch"], BRANCH_WRAP, break_long_words=False) if wrap else e["branch"]
            row = [e["id"], ("\n" if wrap else ",").join(e["families"]), branch, e["multiplicity"], verdict]
            if judged:
                pairs = ("\n" if wrap else ", ").join("+".join(p) for p in e["interference"] or ())
                row.append("n/a" if e["interference"] is None else
                           f"OVERLAP{words}{pairs}" if pairs else "none")
            # wrapped: whether it is certified below the residual (one column less)
            row += ([f"{e['residual']:.1e}\n{_certified_cell(e)}"] if wrap
                    else [f"{e['residual']:.1e}", _certified_cell(e)])
            row += ["\n".join(attitude_text(R, name=name, **attitude)
                              for name, R in zip(names, e["rotations"], strict=True))]
            if built:  # wrapped: each joint's angle, spring and bearing torques on lines of their own
                loads = joint_loads_text(e.get("joints") or ())
                row.append(loads.replace("; ", "\n  ") if wrap else loads)
            rows.append(row)
        text = _tabulate(rows, headers)
        if width is None or _widest(text) <= width:
            break
    return text


def _proof_cell(s: dict) -> str:
    """A summary row's proof, with the distinct solutions the certificates prove (real and complex
    ones for a homotopy branch) where known: ``proven (960)``."""
    proof = s.get("proof") or "-"
    return proof if s.get("certified_distinct") is None else f"{proof} ({s['certified_distinct']})"


def _certified_cell(e: dict) -> str:
    """yes (a certificate proves a unique solution at the listed attitude), no, or - (none computed)."""
    cert = e.get("certificate")
    return "-" if cert is None else ("no" if cert.get("method", "none") == "none" else "yes")


def solve_table(doc: dict, *, show_all: bool = False, width: int | None = None) -> str:
    """A summary per family and branch, then the equilibria (at most TABLE_ROW_LIMIT unless ``show_all``;
    above the limit only the stable ones), continua, notes and diagnostics.

    Parameters
    ----------
    doc : dict
        A solve document.
    show_all : bool
        Every equilibrium, however many.
    width : int, optional
        Narrow the tables to this many columns where they can be (lists one item per line, the attitude
        one axis per line, fewer decimals); None is the wide layout.

    Returns
    -------
    str
        The text.
    """
    eqs = doc["equilibria"]
    names = doc["system"]["bodies"]
    out = [headline(doc), ""]
    unsearched = [s for s in doc.get("scope", ()) if not s["searched"]]
    if doc["summary"] or unsearched:
        rows = [[s["family"], s["branch"], s["tuples"], s["method"], "yes" if s["complete"] else "NO",
                 _proof_cell(s)] for s in doc["summary"]]
        rows += [[s["family"], "-", "-", _why_not(s), "-", "-"] for s in unsearched]
        headers = ["family", "branch", "solutions", "method", "complete", "proof"]
        text = _tabulate(rows, headers)
        if width is not None and _widest(text) > width:  # wrap the branches, the methods to what is left
            rows = [[f, textwrap.fill(b, BRANCH_WRAP, break_long_words=False), *rest] for f, b, *rest in rows]
            excess = _widest(_tabulate(rows, headers)) - width
            method = max(24, max(len(r[3]) for r in rows) - excess)
            rows = [[*r[:3], textwrap.fill(r[3], method), *r[4:]] for r in rows]
            text = _tabulate(rows, headers)
        out.append(text)
        out.append("")
    shown, note = eqs, ""
    if len(eqs) > TABLE_ROW_LIMIT and not show_all:
        stable = [e for e in eqs if e["verdict"] == "stable"]
        shown = stable[:TABLE_ROW_LIMIT]
        note = (f"{len(eqs)} equilibria: showing {len(shown)} stable ones; --all lists every one, "
                "--format json holds everything")
    if shown:
        out.append(_equilibria_table(shown, names, width))
    if note:
        out += ["", note]
    out += [f"continuum: {c['description']}" for c in doc["continua"]]
    out += [f"note: {m}" for m in doc["notes"]]
    out += [f"diagnostic: {d}" for d in doc["diagnostics"]]
    return "\n".join(out) + "\n"


def joint_loads_text(joints) -> str:
    """One line per built joint of an as-built equilibrium: its angles, spring torque and the torque its
    bearings carry across the free axes (docs/physics.md "The mechanism as built").

    Parameters
    ----------
    joints : list of dict
        The equilibrium's ``joints`` entries.

    Returns
    -------
    str
        The lines.
    """
    lines = []
    for j in joints:
        if not j["built"]:
            continue
        angles = j["angles_deg"] if j["angles_deg"] is not None else j["rotation_deg"]
        lines.append(f"{j['joint']}: {', '.join(f'{a:+.2f}°' for a in angles)}; spring "
                     f"{', '.join(f'{t:+.3g}' for t in j['spring_torque'])}; across "
                     f"{j['constraint_torque_norm']:.3g}")
    return "\n".join(lines)


def batch_table(outcomes: list[dict], code: int) -> str:
    """One row per file of a batch (the records of the batch document).

    Parameters
    ----------
    outcomes : list of dict
        The batch document's results.
    code : int
        The batch's exit code.

    Returns
    -------
    str
        The text.
    """
    rows = []
    for o in outcomes:
        doc = o["result"]
        eqs = doc["equilibria"] if doc else []
        rows.append([o["file"], o["status"], doc["total"] if doc else "-",
                     sum(e["verdict"] == "stable" for e in eqs) if doc else "-",
                     ("yes" if doc["complete"] else "NO") if doc else "-",
                     o["error"] or "; ".join(o["gate_failures"])])
    return _tabulate(rows, ["file", "status", "equilibria", "stable", "complete", "error / gate"]) + \
        f"\nexit code {code}\n"


# ------------------------------------------------------------------------------------------ stability
def _matrix(rows, names: list[str], indent: str = "    ") -> list[str]:
    """A square matrix with its coordinates' names on both sides; entries at MATRIX_SHOW_RTOL of its
    largest printed as 0."""
    from nbody_eq.tolerances import MATRIX_SHOW_RTOL

    M = np.asarray(rows, float)
    floor = MATRIX_SHOW_RTOL * float(np.abs(M).max(initial=0.0))
    cells = [[name, *(f"{x:.4g}" if abs(x) > floor else "0" for x in row)] for name, row in zip(names, M,
                                                                                                strict=True)]
    return [indent + line for line in _tabulate(cells, ["", *names], tablefmt="plain",
                                                disable_numparse=True, stralign="right").splitlines()]


def _signed(v, floor: float = 0.0) -> str:
    """A vector, components at most ``floor`` in size printed as 0."""
    return "(" + ", ".join(f"{x:+.4g}" if abs(x) > floor else "0" for x in v) + ")"


def _roots(lams) -> str:
    """Roots [re, im] of a real problem, one entry per conjugate pair (``a ± bi``, ``±bi``) or real root;
    parts at MATRIX_SHOW_RTOL of the largest |λ| printed as 0; by decreasing real part."""
    from nbody_eq.tolerances import MATRIX_SHOW_RTOL

    floor = MATRIX_SHOW_RTOL * max((abs(complex(*z)) for z in lams), default=0.0)
    shown = [(re if abs(re) > floor else 0.0, im if abs(im) > floor else 0.0) for re, im in lams]
    parts = sorted((z for z in shown if z[1] >= 0.0), key=lambda z: (-z[0], z[1]))  # one of each pair
    text = [f"{re:.4g} ± {im:.4g}i" if re and im else f"±{im:.4g}i" if im else f"{re:.4g}"
            for re, im in parts]
    return ", ".join(text) or "none"


def as_built_lines(eq: dict) -> list[str]:
    """The mechanism-as-built part of an equilibrium of the ``stability`` report: its coordinates, γ_r
    (the Hessian of V), β_r, springs and dampers, the roots without and with the dampers, and every
    joint's reactions (SI units with an orbit)."""
    ab = eq["as_built"]
    names, units = ab["coordinates"], ab["units"]
    key = "_si" if "hessian_si" in ab else ""
    sprung = [(n, k, c) for n, k, c in zip(names, ab["springs" + key], ab["dampers" + key], strict=True)
              if k or c]
    out = [f"  mechanism as built: {len(names)} coordinates ({', '.join(names)}); residual of grad V "
           f"{ab['residual']:.1e}",
           f"  Hessian of V, springs included [{units['hessian' + key]}]:",
           *_matrix(ab["hessian" + key], names),
           f"  gyroscopic matrix [{units['gyroscopic' + key]}]:", *_matrix(ab["gyroscopic" + key], names)]
    if sprung:
        out.append(f"  springs [{units['springs' + key]}] and dampers [{units['dampers' + key]}]: "
                   + "; ".join(f"{n} k = {_fmt(k)}, c = {_fmt(c)}" for n, k, c in sprung))
    asym = "asymptotically stable" if ab["asymptotically_stable"] else "not asymptotically stable"
    out.append(f"  roots of the linearisation [ω0]: {_roots(eq['pencil']['eigenvalues'])}")
    out.append(f"  with the dampers: {_roots(ab['damped_eigenvalues'])} ({asym})")
    # loads at MATRIX_SHOW_RTOL of the system's natural scales (ω0²·M·L², ω0²·M·L) print as 0
    from nbody_eq.tolerances import MATRIX_SHOW_RTOL

    torque, force = (MATRIX_SHOW_RTOL * ab["scales"][k] for k in ("torque", "force"))
    rows = []
    for j in ab["joints"]:
        angles = j["angles_deg"] if j["angles_deg"] is not None else j["rotation_deg"]
        rows.append([j["joint"], j["type"] + ("" if j["built"] else " (not built)"),
                     ", ".join(f"{a:+.3f}" for a in angles),
                     ", ".join(f"{a:+.3f}" for a in j["rest_deg"]) if j["rest_deg"] is not None else "-",
                     _signed(j["spring_torque"], torque)[1:-1], _signed(j["constraint_torque"], torque),
                     f"{j['constraint_torque_norm']:.4g}" if j["constraint_torque_norm"] > torque else "0",
                     _signed(j["force"], force),
                     f"{j['force_norm']:.4g}" if j["force_norm"] > force else "0"])
    out.append(f"  joint reactions on the bodies beyond each joint, orbit axes (torques [{units['torque']}], "
               f"forces [{units['force']}]):")
    out.extend("    " + line for line in _tabulate(
        rows, ["joint", "type", "angle [°]", "rest [°]", "spring torque", "constraint torque (across axes)",
               "|across|", "force", "|force|"], tablefmt="simple", disable_numparse=True).splitlines())
    return out


def stability_table(doc: dict) -> str:
    """The ``nbody-eq stability`` report of one file, for people.

    Parameters
    ----------
    doc : dict
        A stability document.

    Returns
    -------
    str
        The text.
    """
    count = len(doc["equilibria"])
    out = [f"system {doc['system']['name']}: {count} equilibri{'um' if count == 1 else 'a'}"
           + ("" if doc["mean_motion"] is None else f", ω0 = {_fmt(doc['mean_motion'])} rad/s")]
    if doc.get("incompleteness"):
        out.append(doc["incompleteness"])
    for eq in doc["equilibria"]:
        st = eq["stability"]
        out.append("")
        out.append(f"{eq['id']}  [{', '.join(eq['families']) or '-'}]  verdict: {st['verdict']}"
                   + (f"  (with frictionless ball joints: {st['ball_joint']['verdict']})"
                      if st.get("ball_joint") else ""))
        if st["reason"]:
            out.append(f"  {st['reason']}")
        coords = eq.get("coordinates", {})
        if coords.get("removed_spins"):
            out.append(f"  free spins removed (cyclic coordinates): {', '.join(coords['removed_spins'])}")
        inertia = eq["inertia"]
        out.append(f"  inertia criterion I22 > I11 > I33: {'yes' if inertia['criterion'] else 'no'}; "
                   f"system moments about x1, x2, x3: {_list(inertia['moments'])}")
        out.append(f"  gamma eigenvalues ({st['negative_modes']} negative): "
                   + (_list(eq["gamma_eigenvalues"]) or "none"))
        pencil = eq["pencil"]
        if pencil["frequencies"]:
            si = "frequencies_hz" in pencil
            rows = [[k + 1, _fmt(f)] + ([_fmt(pencil["frequencies_hz"][k]), _fmt(pencil["periods_s"][k])]
                                        if si else [])
                    for k, f in enumerate(pencil["frequencies"])]
            out.append(_tabulate(rows, ["mode", "frequency [ω0]"] + (["frequency [Hz]", "period [s]"] if si
                                                                      else []), tablefmt="simple"))
        if pencil["growth_rates"]:
            out.append("  growth rates [ω0]: " + _list(pencil["growth_rates"]))
        if pencil.get("zero_roots"):
            out.append(f"  {pencil['zero_roots']} numerically zero root(s), not listed as modes")
        forces = eq["joint_forces"]
        if "as_built" in eq:  # the mechanism's own matrices and its joints' reactions (forces included)
            out.extend(as_built_lines(eq))
        elif forces["joints"]:
            si = "force_n" in forces["joints"][0]
            key, unit = ("force_n", "N") if si else ("force", forces["units"])
            rows = [[j["joint"], j["on"], *map(_fmt, j[key])] for j in forces["joints"]]
            out.append(f"  joint forces on the group beyond each joint, orbit axes [{unit}]:")
            out.append(_tabulate(rows, ["joint", "on", "F1", "F2", "F3"], tablefmt="simple"))
        if "mechanisms" in eq:
            m = eq["mechanisms"]
            desc = "; ".join(f"{j['joint']}: {j['type']}"
                             + (f", k = {_list(j['stiffness'])}" if any(j["stiffness"]) else "")
                             + (f", c = {_list(j['damping'])}" if any(j["damping"]) else "")
                             for j in m["joints"])
            out.append(f"  joint mechanisms ({desc}):")
            asym = "asymptotically stable" if m["asymptotically_stable"] else "not asymptotically stable"
            out.append(f"    complete damping: {m['verdict_complete_damping']}; "
                       f"undamped: {m['verdict_undamped']}; "
                       f"given dampers only: max Re λ = {_fmt(m['max_real_part'])} ω0 ({asym})")
        if "min_stiffness" in eq:
            ms = eq["min_stiffness"]
            entries = ms["axes"] if ms["per_axis"] else [ms]
            for e in entries:
                label = f"axis {e['axes'][0] + 1}" if ms["per_axis"] else "all free axes"
                head = f"  min stiffness at {ms['joint']} ({ms['type']}, {label}):"
                if e["exists"]:
                    si = f" = {_fmt(e['stiffness_si'])} N·m/rad" if "stiffness_si" in e else ""
                    out.append(f"{head} {e['stiffness']:.10g} ω0²·mass·length²{si}"
                               + (f" — {e['reason']}" if e["reason"] else ""))
                else:
                    out.append(f"{head} none exists — {e['reason']}")
        if "modes" in eq:
            out.append("  mode shapes (φ per body about x1, x2, x3; complex amplitudes, largest = 1):")
            for mode in eq["modes"]:
                lam = mode["lambda"]
                shape = "; ".join(f"{b}: " + ", ".join(f"{re:+.3f}{im:+.3f}i" for re, im in v)
                                  for b, v in mode["shape"].items())
                out.append(f"    λ = {lam[0]:+.6g}{lam[1]:+.6g}i: {shape}")
    if doc["diagnostics"]:
        out.append("")
        out.extend(f"diagnostic: {d}" for d in doc["diagnostics"])
    return "\n".join(out) + "\n"
