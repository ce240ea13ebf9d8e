"""``nbody-eq solve PATHS…``: every equilibrium of each file, with its stability verdict; batches,
gates and the exit-code contract."""

from __future__ import annotations

import os
import sys
from functools import partial

import click

from nbody_eq.cli.batch import FileOutcome
from nbody_eq.cli.options import (
    Progress,
    command,
    emit,
    error,
    family_options,
    from_option,
    limit_option,
    note,
    output_options,
    proof_budget_option,
    quiet_option,
    seed_given,
    seed_option,
    stable_only_option,
    warn,
)
from nbody_eq.cli.pipeline import SolveRequest


def solve_file(path: str, request: SolveRequest, gates: tuple = (), quiet: bool = True) -> FileOutcome:
    """Solve one file into an outcome (never raises: see :func:`~nbody_eq.cli.batch.guarded`)."""
    from nbody_eq.cli.batch import guarded
    from nbody_eq.cli.pipeline import equilibria_of
    from nbody_eq.errors import EXIT_GATE, EXIT_INCOMPLETE, EXIT_OK

    def work(p: str) -> FileOutcome:
        progress = Progress(quiet)
        try:
            _, result = equilibria_of(p, request, progress=progress)
        finally:
            progress.done()
        code = EXIT_OK if result.complete else EXIT_INCOMPLETE
        failures = [f"{g.text}: {why}" for g in gates if (why := g.check(result))]
        if failures:
            code = max(code, EXIT_GATE)
        return FileOutcome(p, code, None, result, failures)

    return guarded(work, path)


def _gates(values: tuple[str, ...]):
    from nbody_eq.gates import Gate

    try:
        return tuple(Gate.parse(v) for v in values)
    except ValueError as exc:
        raise click.BadParameter(str(exc), param_hint="--require") from None


@command("solve")
@click.argument("paths", nargs=-1, required=True, type=click.Path(allow_dash=True))
@output_options()
@seed_option
@family_options
@limit_option
@click.option("--branch", "branch", default=None, help="Only equilibria whose branch label contains TEXT.")
@stable_only_option("Only equilibria with verdict 'stable'.")
@click.option("--feasible-only", is_flag=True,
              help="Only equilibria in which no two bodies with shapes pass through each other.")
@click.option("--all", "show_all", is_flag=True, help="List every equilibrium in the table.")
@click.option("--wide", is_flag=True,
              help="Tables in full, one line per body, however wide (default: fitted to the terminal, or "
                   "to $COLUMNS, or 110 columns into a pipe or file, by wrapping cells).")
@click.option("--require", "require", multiple=True, metavar="GATE",
              help="Gate per file: 'stable' (a feasible stable equilibrium), 'complete' (every family "
                   "searched and certified), 'complete:searched' (every searched family certified), "
                   "'certified' (every family proven: each solution α- or closed-form certified, pairwise "
                   "distinct; docs/physics.md) or 'count:FAMILY>=N' (also <=, ==, >, <; FAMILY may be "
                   "'any'). A failed gate makes the exit code 3.")
@click.option("--jobs", "-j", type=click.IntRange(1, 64), default=1, show_default=True,
              help="Files solved in parallel; for one file, threads that track its homotopy paths (the "
                   "same answer, sooner) and, with a joint 'built', worker processes for its search and "
                   "proofs.")
@click.option("--dask-scheduler", "dask_scheduler", default=None, metavar="ADDRESS",
              help="Run the search and proofs of a file with a joint 'built' (the mechanism as built) on an "
                   "existing Dask cluster (tcp://host:8786), with the same answer; needs pip install "
                   "'nbody-eq[cluster]'.")
@proof_budget_option
@from_option
@quiet_option
def solve(paths: tuple[str, ...], fmt: str, output: str | None, seed: int, families: tuple[str, ...],
          spatial: bool | None, skip: tuple[str, ...], max_equilibria: int | None, branch: str | None,
          stable_only: bool, feasible_only: bool, show_all: bool, wide: bool, require: tuple[str, ...],
          jobs: int, dask_scheduler: str | None, proof_budget: int | None, saved: str | None,
          quiet: bool) -> None:
    """Find every equilibrium — single-body, planar, collinear and spatial (2 bodies; 3 with --spatial) —
    with stability verdicts for the system as configured (its joint types, springs and dampers).

    PATHS are configuration files, directories (their *.yaml and *.yml files, sorted) or - for stdin.
    One file gives one solve document; several give a batch document with one result per file, and one
    broken file (or a worker that dies) never hides the others.

    Exit codes: 0 complete (every family searched and certified) and every gate passed; 1 incomplete:
    a family was not searched (by default for 3 or more bodies, --skip, a limit) or could not be
    certified complete (the output says which and why); 2 invalid input; 3 a --require gate failed;
    the highest applies; 130 interrupted.

    \b
    Examples:
      nbody-eq solve configs/paper-3.3.yaml
      nbody-eq solve configs/paper-3.6-all-branches.yaml --format json -o eq.json
      nbody-eq solve sat.yaml --family planar-x1x3 --stable-only
      nbody-eq solve designs/ --require stable --no-spatial --format json -o results.json --jobs 2
      nbody-eq solve sat.yaml --from eq.json --format csv --stable-only

    --from re-reads a saved 'solve --format json' result of one file (every equilibrium verified against
    the config, verdicts recomputed) instead of solving again: to filter it or render it another way.
    """
    from contextlib import closing

    from nbody_eq.cli.batch import collect_files, overall_exit_code, read_stdin_once, run_entries
    from nbody_eq.errors import UsageError
    from nbody_eq.render import documents, tables

    gates = _gates(require)
    single = len(paths) == 1 and (paths[0] == "-" or not os.path.isdir(paths[0]))
    if saved and not single:
        raise UsageError("--from applies to one config file")
    if dask_scheduler is not None and not dask_scheduler.strip():
        raise UsageError("--dask-scheduler: expected the address of a Dask scheduler (tcp://host:8786); "
                         "found an empty string (leave the option out to run locally)")
    if dask_scheduler and jobs > 1:
        raise UsageError("give either --jobs or --dask-scheduler, not both")
    entries, stdin = read_stdin_once(collect_files(paths))
    request = SolveRequest(seed=seed, families=families, spatial=spatial, skip=skip, saved=saved,
                           max_equilibria=max_equilibria, stdin=stdin, workers=jobs if single else 1,
                           dask_scheduler=dask_scheduler, proof_budget=proof_budget)
    request.check(seed_given=seed_given())
    stream = not single and fmt == "jsonl" and not output  # batch records go out as each file finishes
    work = partial(solve_file, request=request, gates=gates,
                   quiet=quiet or sum(isinstance(e, str) for e in entries) > 1)
    batch_progress = Progress(quiet or single)
    view = partial(_view, branch=branch, stable_only=stable_only, feasible_only=feasible_only)
    outcomes: list[FileOutcome] = []
    try:
        with closing(run_entries(entries, work, jobs, progress=batch_progress, label="solve")) as run:
            for o in run:
                _report(o)
                outcomes.append(o)
                if stream:
                    emit(_batch_lines([o], view), None)
    except KeyboardInterrupt:
        batch_progress.done()
        error("interrupted")
        sys.exit(130)
    batch_progress.done()
    code = overall_exit_code(outcomes)
    if stream:
        sys.exit(code)
    if single:
        o = outcomes[0]
        if o.result is None:
            sys.exit(code)
        doc = documents.solve_dict(view(o.result))
        text = _single_text(doc, fmt, show_all, None if wide else tables.output_width(output))
    else:
        text = _batch_text(outcomes, fmt, view, show_all, code)
    emit(text, output)
    sys.exit(code)


def _view(result, *, branch, stable_only, feasible_only):
    return result.filtered(branch=branch, stable_only=stable_only, feasible_only=feasible_only)


def _report(o: FileOutcome) -> None:
    from nbody_eq.render.documents import config_warnings

    if o.error:
        error(o.error)
    for w in (config_warnings(o.result.system) if o.result is not None else ()):
        warn(w)
    for d in (o.result.diagnostics if o.result is not None else ()):
        note(f"{o.file}: {d}")
    if o.result is not None and not o.result.complete and not any(g.startswith("complete: ")
                                                                   for g in o.gate_failures):
        note(f"{o.file}: {o.result.incompleteness}")
    for g in o.gate_failures:
        note(f"{o.file}: gate failed: {g}")


def _single_text(doc: dict, fmt: str, show_all: bool, width: int | None = None) -> str:
    from nbody_eq.render import documents, tables

    if fmt == "json":
        return documents.dumps(documents.pack(doc))
    if fmt == "jsonl":
        return documents.lines(documents.solve_records(doc))
    if fmt == "csv":
        return documents.csv_text(*documents.solve_rows(doc))
    return tables.solve_table(doc, show_all=show_all, width=width)


def batch_record(o: FileOutcome, view) -> dict:
    """The batch document's entry for one file."""
    from nbody_eq.render import documents

    return {"file": o.file, "status": o.status, "exit_code": o.exit_code, "error": o.error,
            "gate_failures": o.gate_failures,
            "result": documents.solve_dict(view(o.result)) if o.result is not None else None}


def _batch_lines(outcomes: list[FileOutcome], view) -> str:
    """JSON lines of a batch: per file a ``file`` record, then that file's solve records."""
    from nbody_eq.render import documents

    out = []
    for o in outcomes:
        r = batch_record(o, view)
        out.append({"schema": documents.BATCH_SCHEMA, "record": "file",
                    **{k: v for k, v in r.items() if k != "result"}})
        if r["result"]:
            out += list(documents.solve_records(r["result"], file=r["file"]))
    return documents.lines(out)


def _batch_text(outcomes: list[FileOutcome], fmt: str, view, show_all: bool, code: int) -> str:
    from nbody_eq.render import documents, tables

    records = [batch_record(o, view) for o in outcomes]
    if fmt == "json":
        return documents.dumps(documents.pack({"schema": documents.BATCH_SCHEMA, "exit_code": code,
                                                "results": records}))
    if fmt == "jsonl":
        return _batch_lines(outcomes, view)
    if fmt == "csv":
        header, rows = ["file", *documents.CSV_FIELDS], []
        for r in records:
            if r["result"]:
                rows += [[r["file"], *row] for row in documents.solve_rows(r["result"], rotations=False)[1]]
        return documents.csv_text(header, rows)
    return tables.batch_table(records, code)
