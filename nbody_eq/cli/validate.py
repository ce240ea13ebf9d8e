"""``nbody-eq validate PATHS…``: schema, physics and plausibility checks; nothing is solved."""

from __future__ import annotations

import sys

import click

from nbody_eq.cli.options import command, emit, error, output_options, quiet_option, warn


@command("validate")
@click.argument("paths", nargs=-1, required=True, type=click.Path(allow_dash=True))
@click.option("--strict", is_flag=True, help="Treat plausibility warnings as errors.")
@output_options()
@quiet_option
def validate(paths: tuple[str, ...], strict: bool, fmt: str, output: str | None, quiet: bool) -> None:
    """Check configuration files (and the *.yaml / *.yml files in directories; - reads stdin): schema,
    physics (inertias, tree), plausibility (joint points inside their bodies' shapes, units). Fast, for
    pre-commit hooks: nothing is solved.

    Each file is 'ok' or 'invalid' (an error; with --strict, also a warning), the same word in the table,
    in JSON and in the exit code.

    Exit codes: 0 every file is ok; 2 any is invalid (or a usage error).

    \b
    Example:
      nbody-eq validate configs/ designs/new-sat.yaml
    """
    import numpy as np

    from nbody_eq.cli.batch import collect_files, load, read_stdin_once
    from nbody_eq.config import plausibility_warnings
    from nbody_eq.errors import ConfigError, NbodyEqError, error_text
    from nbody_eq.render import documents

    records = []
    entries, stdin = read_stdin_once(collect_files(paths))
    for entry in entries:
        path = entry if isinstance(entry, str) else entry.file
        record = {"file": path, "status": "ok", "error": None, "warnings": [], "bodies": None, "joints": None,
                  "total_mass": None}
        records.append(record)
        if not isinstance(entry, str):
            record.update(status="invalid", error=entry.error)
            continue
        try:
            system = load(path, stdin)
            if not (np.all(np.isfinite(system.A)) and np.all(np.isfinite(system.B))):
                raise ConfigError("derived quantities (B, A) are not finite", file=path)
            record.update(bodies=system.n, joints=len(system.joints), total_mass=system.total_mass,
                          warnings=plausibility_warnings(system.config))
            if strict and record["warnings"]:
                record.update(status="invalid", error=f"{path}: {len(record['warnings'])} warning(s), "
                                                      "refused with --strict")
        except NbodyEqError as exc:
            record.update(status="invalid", error=error_text(exc))
    for r in records:
        for w in r["warnings"]:
            warn(w)
        if r["error"]:
            error(r["error"])
    if fmt == "table":  # the files that were read (the others' errors went to stderr), with their status
        text = "".join(f"{r['status']:<8}{r['file']}: {r['bodies']} bodies, {r['joints']} joints, "
                       f"mass {r['total_mass']:.6g}"
                       + (f", {len(r['warnings'])} warning(s)" if r["warnings"] else "") + "\n"
                       for r in records if r["bodies"] is not None)
    elif fmt == "json":
        text = documents.dumps(documents.clean({"schema": documents.VALIDATE_SCHEMA, "files": records}))
    elif fmt == "jsonl":
        text = documents.lines(documents.clean({"record": "file", **r}) for r in records)
    else:
        text = documents.csv_text(["file", "status", "bodies", "joints", "total_mass", "error", "warnings"],
                                  [[r["file"], r["status"], r["bodies"], r["joints"], r["total_mass"],
                                    r["error"] or "", "; ".join(r["warnings"])] for r in records])
    emit(text, output)
    sys.exit(2 if any(r["status"] != "ok" for r in records) else 0)
