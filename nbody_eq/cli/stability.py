"""``nbody-eq stability CONFIG``: the stability of each equilibrium explained (SPEC §4, issue 5).

The command object is :data:`stability`; the main CLI group registers it.
"""

from __future__ import annotations

import json

import click
import numpy as np

from nbody_eq.errors import NbodyEqError
from nbody_eq.stability import Mechanism, analyse, mechanisms_of

SCHEMA = "nbody-eq/stability/1"
JOINT_SPEC_HELP = ("NAME=TYPE[,axis=X:Y:Z | ,axes=X:Y:Z/X:Y:Z][,k=K[:K...]][,c=C[:C...]]; TYPE ball, hinge "
                   "or universal; hinge axis in the first body's axes, universal axes: first in the first "
                   "body, second in the second; k, c one value or one per free axis")


def _numbers(text: str, what: str, spec: str) -> list[float]:
    try:
        values = [float(x) for x in text.split(":")]
    except ValueError:
        raise click.BadParameter(f"{spec!r}: {what} must be numbers separated by ':'",
                                 param_hint="--joint") from None
    if not all(np.isfinite(values)):
        raise click.BadParameter(f"{spec!r}: {what} must be finite", param_hint="--joint")
    return values


def parse_joint_spec(spec: str, system) -> tuple[int, Mechanism]:
    """``NAME=hinge,axis=0:0:1,k=2,c=0.1`` -> (joint index, Mechanism)."""
    name, sep, rest = spec.partition("=")
    if not sep or not rest:
        raise click.BadParameter(f"{spec!r}: expected {JOINT_SPEC_HELP}", param_hint="--joint")
    names = [j.name for j in system.joints]
    if name not in names:
        raise click.BadParameter(f"unknown joint '{name}' (joints: {', '.join(names) or 'none'})",
                                 param_hint="--joint")
    parts = rest.split(",")
    jtype = parts[0].strip()
    if jtype not in ("ball", "hinge", "universal"):
        raise click.BadParameter(f"{spec!r}: joint type must be ball, hinge or universal; found {jtype!r}",
                                 param_hint="--joint")
    free = {"ball": 3, "hinge": 1, "universal": 2}[jtype]
    fields: dict[str, str] = {}
    for part in parts[1:]:
        key, eq, value = part.partition("=")
        key = key.strip()
        if not eq or key not in ("axis", "axes", "k", "c") or key in fields:
            raise click.BadParameter(f"{spec!r}: bad or repeated field {part!r}; expected {JOINT_SPEC_HELP}",
                                     param_hint="--joint")
        fields[key] = value.strip()
    axes: list[np.ndarray] = []
    if jtype == "hinge":
        if "axis" not in fields or "axes" in fields:
            raise click.BadParameter(f"{spec!r}: a hinge needs axis=X:Y:Z", param_hint="--joint")
        axes = [np.array(_numbers(fields["axis"], "axis", spec))]
    elif jtype == "universal":
        if "axes" not in fields or "axis" in fields:
            raise click.BadParameter(f"{spec!r}: a universal joint needs axes=X:Y:Z/X:Y:Z",
                                     param_hint="--joint")
        axes = [np.array(_numbers(a, "axes", spec)) for a in fields["axes"].split("/")]
        if len(axes) != 2:
            raise click.BadParameter(f"{spec!r}: a universal joint needs two axes", param_hint="--joint")
    elif "axis" in fields or "axes" in fields:
        raise click.BadParameter(f"{spec!r}: a ball joint has no axes", param_hint="--joint")
    for axis in axes:
        if axis.shape != (3,) or np.linalg.norm(axis) == 0:
            raise click.BadParameter(f"{spec!r}: an axis needs three numbers, not all zero",
                                     param_hint="--joint")
    per_axis = {}
    for key in ("k", "c"):
        values = _numbers(fields[key], key, spec) if key in fields else [0.0]
        if len(values) not in (1, free) or any(v < 0 for v in values):
            raise click.BadParameter(f"{spec!r}: {key} needs one value >= 0 or {free} (one per free axis)",
                                     param_hint="--joint")
        per_axis[key] = tuple(values * free if len(values) == 1 else values)
    axes = [a / np.linalg.norm(a) for a in axes]
    if jtype == "universal" and np.linalg.norm(np.cross(*axes)) < 1e-9:
        raise click.BadParameter(f"{spec!r}: the two axes of a universal joint must not be parallel",
                                 param_hint="--joint")
    return names.index(name), Mechanism(jtype, tuple(axes), per_axis["k"], per_axis["c"])


def _fmt(x: float) -> str:
    return f"{x:.6g}"


def _list(v) -> str:
    return ", ".join(_fmt(x) for x in v)


def render_table(doc: dict) -> str:
    from tabulate import tabulate

    count = len(doc["equilibria"])
    out = [f"system {doc['system']}: {count} equilibri{'um' if count == 1 else 'a'}"
           + ("" if doc["mean_motion"] is None else f", ω0 = {_fmt(doc['mean_motion'])} rad/s")]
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
                   + (", ".join(_fmt(x) for x in eq["gamma_eigenvalues"]) or "none"))
        pencil = eq["pencil"]
        if pencil["frequencies"]:
            si = "frequencies_hz" in pencil
            rows = [[k + 1, _fmt(f)] + ([_fmt(pencil["frequencies_hz"][k]), _fmt(pencil["periods_s"][k])]
                                        if si else [])
                    for k, f in enumerate(pencil["frequencies"])]
            headers = ["mode", "frequency [ω0]"] + (["frequency [Hz]", "period [s]"] if si else [])
            out.append(tabulate(rows, headers=headers, tablefmt="simple"))
        if pencil["growth_rates"]:
            out.append("  growth rates [ω0]: " + ", ".join(_fmt(g) for g in pencil["growth_rates"]))
        if pencil.get("zero_roots"):
            out.append(f"  {pencil['zero_roots']} numerically zero root(s), not listed as modes")
        forces = eq["joint_forces"]
        if forces["joints"]:
            si = "force_n" in forces["joints"][0]
            key, unit = ("force_n", "N") if si else ("force", forces["units"])
            rows = [[j["joint"], j["on"], *map(_fmt, j[key])] for j in forces["joints"]]
            out.append(f"  joint forces on the group beyond each joint, orbit axes [{unit}]:")
            out.append(tabulate(rows, headers=["joint", "on", "F1", "F2", "F3"], tablefmt="simple"))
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
                    out.append(f"{head} {_fmt(e['stiffness'])} ω0²·mass·length²{si}"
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
        out.extend(f"note: {d}" for d in doc["diagnostics"])
    return "\n".join(out)


def stability_document(path: str, ids: tuple[str, ...], modes: bool, joint_specs: tuple[str, ...],
                       min_joint: str | None, per_axis: bool) -> dict:
    """The ``nbody-eq/stability/1`` document of one file (raises NbodyEqError or click errors)."""
    from nbody_eq.config import load_config
    from nbody_eq.equilibria.enumerate import solve_system
    from nbody_eq.model import System

    system = System.from_config(load_config(path))
    overrides = dict(parse_joint_spec(spec, system) for spec in joint_specs)
    names = [j.name for j in system.joints]
    min_index = None
    if min_joint is not None:
        if min_joint not in names:
            raise click.BadParameter(f"unknown joint '{min_joint}' (joints: {', '.join(names) or 'none'})",
                                     param_hint="--min-stiffness")
        min_index = names.index(min_joint)
    result = solve_system(system, stability=False)
    known = {e.id: e for e in result.equilibria}
    for eid in ids:
        if eid not in known:
            raise click.BadParameter(f"unknown equilibrium '{eid}' ({len(known)} found: "
                                     f"{', '.join(list(known)[:5])}{', ...' if len(known) > 5 else ''})",
                                     param_hint="--equilibrium")
    chosen = [known[i] for i in dict.fromkeys(ids)] if ids else list(result.equilibria)
    mechs = mechanisms_of(system, overrides)
    equilibria = []
    for eq in chosen:
        try:
            detail = analyse(system, eq.rotations, modes=modes, mechanisms=mechs if overrides else None,
                             min_stiffness_joint=min_index, per_axis=per_axis)
        except ValueError as exc:
            raise click.UsageError(str(exc)) from None
        equilibria.append({"id": eq.id, "families": list(eq.families), "branch": eq.branch,
                           "multiplicity": eq.multiplicity,
                           "rotations": np.asarray(eq.rotations).tolist(), **detail})
    return {"schema": SCHEMA, "system": system.name, "mean_motion": system.mean_motion,
            "units": {"gamma": "mass·length²", "frequencies": "omega0 (rad per radian of orbit)",
                      "stiffness": "N·m/rad" if system.mean_motion else "omega0²·mass·length²"},
            "complete": bool(result.complete), "diagnostics": list(result.diagnostics),
            "equilibria": equilibria}


@click.command("stability")
@click.argument("paths", nargs=-1, required=True, type=click.Path())
@click.option("--equilibrium", "ids", multiple=True, metavar="ID", help="Only these equilibria (repeatable).")
@click.option("--format", "fmt", type=click.Choice(["table", "json"]), default="table", show_default=True)
@click.option("--modes", is_flag=True, help="Also print the mode shapes.")
@click.option("--joint", "joint_specs", multiple=True, metavar="SPEC",
              help="Build a joint as a hinge/universal/ball with springs and dampers: " + JOINT_SPEC_HELP)
@click.option("--min-stiffness", "min_joint", metavar="JOINT",
              help="Smallest spring at JOINT that makes the equilibrium stable with damping.")
@click.option("--per-axis", is_flag=True, help="With --min-stiffness: one free axis at a time.")
def stability(paths, ids, fmt, modes, joint_specs, min_joint, per_axis):
    """Explain the stability of the equilibria of each CONFIG (files or directories): γ eigenvalues,
    natural frequencies, the inertia criterion, joint forces, joint mechanisms and the smallest
    stabilising spring.

    Spring constants are in N·m/rad (dampers N·m·s/rad) when the config gives an orbit; without one
    they are read in units of ω0²·mass·length² (ω0·mass·length²).  Exit codes as for solve.

    \b
    Examples:
      nbody-eq stability configs/paper-3.6.yaml --equilibrium E0018
      nbody-eq stability configs/paper-3.6.yaml --equilibrium E0014 --min-stiffness j1
      nbody-eq stability configs/hinged-panels.yaml --joint hinge1=hinge,axis=0:0:1,k=0.5,c=0.1
    """
    from pathlib import Path

    from nbody_eq.cli.batch import collect_files

    if per_axis and min_joint is None:
        raise click.UsageError("--per-axis needs --min-stiffness JOINT")
    files, missing = collect_files(paths)
    single = len(paths) == 1 and not Path(paths[0]).is_dir()
    results = [{"file": o.file, "exit_code": o.exit_code, "error": o.error, "result": None} for o in missing]
    for path in files:
        try:
            doc = stability_document(path, ids, modes, joint_specs, min_joint, per_axis)
            results.append({"file": path, "exit_code": 0 if doc["complete"] else 1, "error": None,
                            "result": doc})
        except NbodyEqError as exc:
            results.append({"file": path, "exit_code": exc.exit_code, "error": str(exc), "result": None})
        except click.ClickException as exc:
            if single:
                raise
            results.append({"file": path, "exit_code": 2, "error": f"{path}: {exc.format_message()}",
                            "result": None})
    for r in results:
        if r["error"]:
            click.echo(f"nbody-eq: error: {r['error']}", err=True)
    code = max((r["exit_code"] for r in results), default=0)
    docs = [r["result"] for r in results if r["result"]]
    if fmt == "json":
        out = docs[0] if single and docs else {"schema": "nbody-eq/stability-batch/1", "exit_code": code,
                                               "results": results}
        if not (single and not docs):
            click.echo(json.dumps(out, indent=2, ensure_ascii=False))
    else:
        for r in results:
            if r["result"]:
                if not single:
                    click.echo(f"== {r['file']}")
                click.echo(render_table(r["result"]))
    raise SystemExit(code)
