"""``nbody-eq stability PATHS…``: the stability of each equilibrium explained (Wittenburg §4): γ
eigenvalues, natural frequencies, the inertia criterion, joint forces (2.2-1), joint mechanisms (§4.5)
and the smallest stabilising spring."""

from __future__ import annotations

import sys

import click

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
from nbody_eq.config import JOINT_SPEC
from nbody_eq.errors import UsageError
from nbody_eq.render.stability_document import BATCH_SCHEMA, STABILITY_CSV, stability_rows
from nbody_eq.render.stability_document import stability_document as document
from nbody_eq.stability.requests import chosen_equilibria, joint_overrides


def stability_document(path: str, request, ids: tuple[str, ...], *, modes: bool, joint_specs: tuple[str, ...],
                       min_joint: str | None, per_axis: bool, progress=None) -> dict:
    """The ``nbody-eq/stability/3`` document of one file (:mod:`nbody_eq.render.stability_document`)."""
    from nbody_eq.cli.batch import load
    from nbody_eq.cli.pipeline import equilibria_for
    from nbody_eq.stability import mechanisms_of

    system = load(path, request.stdin)
    # every option that names a part of the system is checked before the (possibly long) solve
    if system.as_built:  # the mechanism as built: its own report (matrices, joint reactions)
        from nbody_eq.api import check_as_built_options

        check_as_built_options(bool(joint_specs), min_joint is not None)
    overrides = joint_overrides(system, joint_specs, min_joint)
    mechs = mechanisms_of(system, overrides) if overrides else None  # None: as configured
    result = equilibria_for(system, request, progress=progress)
    return document(system, result, chosen_equilibria(result, ids, path), modes=modes, mechanisms=mechs,
                    min_stiffness=min_joint, per_axis=per_axis)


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
              help="Build a joint as a hinge/universal/ball with springs and dampers: " + JOINT_SPEC)
@click.option("--min-stiffness", "min_joint", metavar="JOINT",
              help="Smallest spring at JOINT that makes the equilibrium stable with damping.")
@click.option("--per-axis", is_flag=True, help="With --min-stiffness: one free axis at a time.")
@quiet_option
def stability(paths, ids, fmt, output, seed, families, spatial, skip, max_equilibria, saved, modes,
              joint_specs, min_joint, per_axis, quiet):
    """Explain the stability of the equilibria of each CONFIG (files, directories, or - for stdin): γ
    eigenvalues, natural frequencies, the inertia criterion, joint forces, joint mechanisms and the
    smallest stabilising spring.

    For a file with a joint 'built' (the mechanism as built) the report is in the mechanism's own
    coordinates: the Hessian of V, the gyroscopic matrix, springs, dampers, the roots without and with
    the dampers and each joint's reactions (spring torque, constraint torque across its axes, force),
    in N·m and N with an orbit; --joint and --min-stiffness do not apply there (--from does: each saved
    equilibrium is verified, proven and judged again).

    Equilibrium ids are those of 'nbody-eq solve' (canonical: the same whatever the seed or filter);
    --from reuses a saved 'solve --format json' result instead of solving again.  Spring constants are
    in N·m/rad (dampers N·m·s/rad) when the config gives an orbit; without one they are read in units
    of ω0²·mass·length² (ω0·mass·length²).  Exit codes: 0 complete; 1 incomplete (a family not
    searched or not certified); 2 invalid input; 130 interrupted.

    \b
    Examples:
      nbody-eq stability configs/paper-3.6.yaml --equilibrium E0018
      nbody-eq stability configs/paper-3.6.yaml -e E0014 --min-stiffness j1
      nbody-eq stability configs/hinged-panels.yaml --joint hinge1=hinge,axis=0:0:1,k=0.5,c=0.1
      nbody-eq stability configs/bus-two-arrays.yaml -e E0013
      nbody-eq solve sat.yaml --format json -o sat.json && nbody-eq stability sat.yaml --from sat.json
    """
    import os

    from nbody_eq.cli.batch import collect_files, read_stdin_once
    from nbody_eq.cli.pipeline import SolveRequest
    from nbody_eq.errors import NbodyEqError
    from nbody_eq.render import documents, tables

    if per_axis and min_joint is None:
        raise UsageError("--per-axis needs --min-stiffness JOINT")
    check_ids(ids)
    single = len(paths) == 1 and (paths[0] == "-" or not os.path.isdir(paths[0]))
    if saved and not single:
        raise UsageError("--from applies to one config file")
    entries, stdin = read_stdin_once(collect_files(paths))
    request = SolveRequest(seed=seed, families=families, spatial=spatial, skip=skip, saved=saved,
                           stability=False, max_equilibria=max_equilibria, stdin=stdin)
    request.check(seed_given=seed_given())
    results = []
    progress = Progress(quiet)
    for path in entries:
        if not isinstance(path, str):  # the outcome of a path that cannot be read as a config, in place
            results.append({"file": path.file, "exit_code": path.exit_code, "error": path.error,
                            "result": None})
            continue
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
                                                             for row in stability_rows(r["result"])])
    else:
        text = "".join(("" if single else f"== {r['file']}\n") + tables.stability_table(r["result"])
                       for r in results if r["result"])
    emit(text, output)
    sys.exit(code)
