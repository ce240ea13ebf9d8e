"""``nbody-eq stability PATHS…``: the stability of each equilibrium explained (Wittenburg §4): γ
eigenvalues, natural frequencies, the inertia criterion, joint forces (2.2-1), joint mechanisms (§4.5)
and the smallest stabilising spring."""

from __future__ import annotations

import sys

import click
import numpy as np

from nbody_eq.cli.options import (
    Progress,
    check_ids,
    command,
    emit,
    error,
    family_options,
    from_option,
    limit_option,
    note,
    output_options,
    quiet_option,
    seed_given,
    seed_option,
)
from nbody_eq.errors import UsageError

SCHEMA = "nbody-eq/stability/2"
BATCH_SCHEMA = "nbody-eq/stability-batch/2"
JOINT_SPEC_HELP = ("NAME=TYPE[,axis=X:Y:Z | ,axes=X:Y:Z/X:Y:Z][,k=K[:K...]][,c=C[:C...]]; TYPE ball, hinge "
                   "or universal; hinge axis in the first body's axes, universal axes: first in the first "
                   "body, second in the second; k, c one value or one per free axis")


def parse_joint_spec(spec: str, system):
    """``NAME=hinge,axis=0:0:1,k=2,c=0.1`` -> (joint index, Mechanism)."""
    name, sep, rest = spec.partition("=")
    if not sep or not rest:
        raise UsageError(f"--joint {spec!r}: expected {JOINT_SPEC_HELP}")
    names = [j.name for j in system.joints]
    if name not in names:
        raise UsageError(f"--joint: unknown joint '{name}' (joints: {', '.join(names) or 'none'})")
    parts = rest.split(",")
    jtype = parts[0].strip()
    if jtype not in ("ball", "hinge", "universal"):
        raise UsageError(f"--joint {spec!r}: joint type must be ball, hinge or universal; found {jtype!r}")
    free = {"ball": 3, "hinge": 1, "universal": 2}[jtype]
    fields: dict[str, str] = {}
    for part in parts[1:]:
        key, eq, value = part.partition("=")
        key = key.strip()
        if not eq or key not in ("axis", "axes", "k", "c") or key in fields:
            raise UsageError(f"--joint {spec!r}: bad or repeated field {part!r}; expected {JOINT_SPEC_HELP}")
        fields[key] = value.strip()
    axes: list[np.ndarray] = []
    if jtype == "hinge":
        if "axis" not in fields or "axes" in fields:
            raise UsageError(f"--joint {spec!r}: a hinge needs axis=X:Y:Z")
        axes = [np.array(_numbers(fields["axis"], "axis", spec))]
    elif jtype == "universal":
        if "axes" not in fields or "axis" in fields:
            raise UsageError(f"--joint {spec!r}: a universal joint needs axes=X:Y:Z/X:Y:Z")
        axes = [np.array(_numbers(a, "axes", spec)) for a in fields["axes"].split("/")]
        if len(axes) != 2:
            raise UsageError(f"--joint {spec!r}: a universal joint needs two axes")
    elif "axis" in fields or "axes" in fields:
        raise UsageError(f"--joint {spec!r}: a ball joint has no axes")
    for axis in axes:
        if axis.shape != (3,) or np.linalg.norm(axis) == 0:
            raise UsageError(f"--joint {spec!r}: an axis needs three numbers, not all zero")
    per_axis = {}
    for key in ("k", "c"):
        values = _numbers(fields[key], key, spec) if key in fields else [0.0]
        if len(values) not in (1, free) or any(v < 0 for v in values):
            raise UsageError(f"--joint {spec!r}: {key} needs one value >= 0 or {free} (one per free axis)")
        per_axis[key] = tuple(values * free if len(values) == 1 else values)
    axes = [a / np.linalg.norm(a) for a in axes]
    if jtype == "universal" and np.linalg.norm(np.cross(*axes)) < 1e-9:
        raise UsageError(f"--joint {spec!r}: the two axes of a universal joint must not be parallel")
    from nbody_eq.stability import Mechanism

    return names.index(name), Mechanism(jtype, tuple(axes), per_axis["k"], per_axis["c"])




def _numbers(text: str, what: str, spec: str) -> list[float]:
    try:
        values = [float(x) for x in text.split(":")]
    except ValueError:
        raise UsageError(f"--joint {spec!r}: {what} must be numbers separated by ':'") from None
    if not all(np.isfinite(values)):
        raise UsageError(f"--joint {spec!r}: {what} must be finite")
    return values


def stability_document(path: str, request, ids: tuple[str, ...], *, modes: bool, joint_specs: tuple[str, ...],
                       min_joint: str | None, per_axis: bool, progress=None) -> dict:
    """The ``nbody-eq/stability/2`` document of one file."""
    from nbody_eq.api import analyse, load_system
    from nbody_eq.cli.pipeline import equilibria_for
    from nbody_eq.equilibria.enumerate import id_of
    from nbody_eq.render.documents import clean, system_dict
    from nbody_eq.stability import mechanisms_of

    system = load_system(path)
    # every option that names a part of the system is checked before the (possibly long) solve
    overrides: dict = {}
    for spec in joint_specs:
        index, mechanism = parse_joint_spec(spec, system)
        if index in overrides:
            raise UsageError(f"--joint: joint '{system.joints[index].name}' is given twice")
        overrides[index] = mechanism
    names = [j.name for j in system.joints]
    if min_joint is not None and min_joint not in names:
        raise UsageError(f"--min-stiffness: unknown joint '{min_joint}' "
                         f"(joints: {', '.join(names) or 'none'})")
    mechs = mechanisms_of(system, overrides) if overrides else None  # None: as configured
    result = equilibria_for(system, request, progress=progress)
    chosen = []
    for eid in dict.fromkeys(id_of(x) or x for x in ids):  # each once, however it is named (e18, E0018)
        e = result.find(eid)
        if e is None:
            have = [x.id for x in result.equilibria]
            raise UsageError(f"--equilibrium: unknown equilibrium '{eid}' for {path} ({len(have)} listed: "
                             f"{', '.join(have[:5])}{', ...' if len(have) > 5 else ''})")
        chosen.append(e)
    chosen = chosen or list(result.equilibria)
    equilibria, diagnostics = [], list(result.diagnostics)
    for eq in chosen:
        try:
            report = analyse(system, eq, modes=modes, mechanisms=mechs, min_stiffness=min_joint,
                             per_axis=per_axis)
        except ValueError as exc:  # e.g. a universal joint whose axes are parallel in this attitude
            diagnostics.append(f"{eq.id}: {exc}")
            continue
        equilibria.append({"id": eq.id, "families": list(eq.families), "branch": eq.branch,
                           "multiplicity": eq.multiplicity, "rotations": np.asarray(eq.rotations),
                           **report.as_dict()})
    return clean({"schema": SCHEMA, "system": system_dict(system), "mean_motion": system.mean_motion,
                  "units": {"gamma": "mass·length²", "frequencies": "omega0 (rad per radian of orbit)",
                            "stiffness": "N·m/rad" if system.mean_motion else "omega0²·mass·length²"},
                  "complete": bool(result.complete), "diagnostics": diagnostics, "equilibria": equilibria})


STABILITY_CSV = ["id", "families", "branch", "verdict", "negative_modes", "min_gamma_eigenvalue",
                 "inertia_criterion", "max_growth_rate", "frequencies"]


def _rows(doc: dict) -> list[list]:
    return [[e["id"], ";".join(e["families"]), e["branch"], e["stability"]["verdict"],
             e["stability"]["negative_modes"], e["stability"]["min_gamma_eigenvalue"],
             e["inertia"]["criterion"], max(e["pencil"]["growth_rates"], default=0.0),
             ";".join(f"{f:.6g}" for f in e["pencil"]["frequencies"])] for e in doc["equilibria"]]


@command("stability")
@click.argument("paths", nargs=-1, required=True, type=click.Path(allow_dash=True))
@click.option("-e", "--equilibrium", "ids", multiple=True, metavar="ID",
              help="Only these equilibria (repeatable; E0018, e18 and 18 all name E0018).")
@output_options()
@seed_option
@family_options
@limit_option
@from_option
@click.option("--modes", is_flag=True, help="Also print the mode shapes.")
@click.option("--joint", "joint_specs", multiple=True, metavar="SPEC",
              help="Build a joint as a hinge/universal/ball with springs and dampers: " + JOINT_SPEC_HELP)
@click.option("--min-stiffness", "min_joint", metavar="JOINT",
              help="Smallest spring at JOINT that makes the equilibrium stable with damping.")
@click.option("--per-axis", is_flag=True, help="With --min-stiffness: one free axis at a time.")
@quiet_option
def stability(paths, ids, fmt, output, seed, families, spatial, skip, max_equilibria, saved, modes,
              joint_specs, min_joint, per_axis, quiet):
    """Explain the stability of the equilibria of each CONFIG (files, directories, or - for stdin): γ
    eigenvalues, natural frequencies, the inertia criterion, joint forces, joint mechanisms and the
    smallest stabilising spring.

    Equilibrium ids are those of 'nbody-eq solve' (canonical: the same whatever the seed or filter);
    --from reuses a saved 'solve --format json' result instead of solving again.  Spring constants are
    in N·m/rad (dampers N·m·s/rad) when the config gives an orbit; without one they are read in units
    of ω0²·mass·length² (ω0·mass·length²).  Exit codes as for solve.

    \b
    Examples:
      nbody-eq stability configs/paper-3.6.yaml --equilibrium E0018
      nbody-eq stability configs/paper-3.6.yaml -e E0014 --min-stiffness j1
      nbody-eq stability configs/hinged-panels.yaml --joint hinge1=hinge,axis=0:0:1,k=0.5,c=0.1
      nbody-eq solve sat.yaml --format json -o sat.json && nbody-eq stability sat.yaml --from sat.json
    """
    import os

    from nbody_eq.cli.batch import collect_files
    from nbody_eq.cli.pipeline import SolveRequest
    from nbody_eq.errors import NbodyEqError
    from nbody_eq.render import documents, tables

    if per_axis and min_joint is None:
        raise UsageError("--per-axis needs --min-stiffness JOINT")
    check_ids(ids)
    request = SolveRequest(seed=seed, families=families, spatial=spatial, skip=skip, saved=saved,
                           stability=False, max_equilibria=max_equilibria)
    request.check(seed_given=seed_given())
    single = len(paths) == 1 and (paths[0] == "-" or not os.path.isdir(paths[0]))
    if saved and not single:
        raise UsageError("--from applies to one config file")
    files, invalid = collect_files(paths)
    results = [{"file": o.file, "exit_code": o.exit_code, "error": o.error, "result": None} for o in invalid]
    progress = Progress(quiet)
    for path in files:
        try:
            doc = stability_document(path, request, ids, modes=modes, joint_specs=joint_specs,
                                     min_joint=min_joint, per_axis=per_axis, progress=progress)
            results.append({"file": path, "exit_code": 0 if doc["complete"] else 1, "error": None,
                            "result": doc})
        except NbodyEqError as exc:
            if single:
                raise
            results.append({"file": path, "exit_code": exc.exit_code, "error": str(exc), "result": None})
        finally:
            progress.done()
    for r in results:
        if r["error"]:
            error(r["error"])
        for d in (r["result"] or {}).get("diagnostics", []):
            note(f"{r['file']}: {d}")
    code = max((r["exit_code"] for r in results), default=0)
    docs = [r["result"] for r in results if r["result"]]
    if fmt == "json":
        text = documents.dumps(docs[0] if single and docs else
                               {"schema": BATCH_SCHEMA, "exit_code": code, "results": results})
    elif fmt == "jsonl":
        text = documents.lines({"record": "equilibrium", "file": r["file"], **e}
                               for r in results if r["result"] for e in r["result"]["equilibria"])
    elif fmt == "csv":
        text = documents.csv_text(["file", *STABILITY_CSV], [[r["file"], *row] for r in results if r["result"]
                                                             for row in _rows(r["result"])])
    else:
        text = "".join(("" if single else f"== {r['file']}\n") + tables.stability_table(r["result"])
                       for r in results if r["result"])
    emit(text, output)
    sys.exit(code)
