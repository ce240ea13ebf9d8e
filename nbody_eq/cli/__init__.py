"""Command-line interface: ``nbody-eq describe | solve | stability | shell``.

Exit codes (README, "Exit codes"): 0 complete and every gate passed; 1 numerical failure or incomplete
enumeration; 2 invalid input or usage; 3 a gate failed.  Results go to stdout (or ``-o``); progress and
diagnostics to stderr.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import click

from nbody_eq import __version__
from nbody_eq.errors import NbodyEqError

FORMATS = ("table", "json", "jsonl", "csv")


def _error(exc: NbodyEqError) -> None:
    click.echo(f"nbody-eq: error: {exc}", err=True)
    sys.exit(exc.exit_code)


def _load_system(path: str):
    from nbody_eq.config import load_config
    from nbody_eq.model import System

    return System.from_config(load_config(path))


def _emit(text: str, output: str | None) -> None:
    if output:
        try:
            Path(output).write_text(text, encoding="utf-8")
        except OSError as exc:
            raise click.UsageError(f"cannot write output file {output}: {exc.strerror}") from None
    else:
        click.echo(text, nl=False)


class LazyGroup(click.Group):
    """A group whose subcommands in other modules are imported only when used (light start-up)."""

    lazy = {"stability": "nbody_eq.cli.stability:stability", "shell": "nbody_eq.cli.shell:shell",
            "plot": "nbody_eq.cli.plot:plot"}

    def list_commands(self, ctx: click.Context) -> list[str]:
        return sorted([*super().list_commands(ctx), *(k for k in self.lazy if self._available(k))])

    def get_command(self, ctx: click.Context, name: str) -> click.Command | None:
        if name in self.lazy and self._available(name):
            import importlib

            module, attr = self.lazy[name].split(":")
            return getattr(importlib.import_module(module), attr)
        return super().get_command(ctx, name)

    def invoke(self, ctx: click.Context):
        """Usage errors of any subcommand leave as one line on stderr, exit code 2."""
        try:
            return super().invoke(ctx)
        except click.UsageError as exc:
            click.echo(f"nbody-eq: error: {' '.join(exc.format_message().split())}", err=True)
            ctx.exit(2)

    def _available(self, name: str) -> bool:
        import importlib.util

        return importlib.util.find_spec(self.lazy[name].split(":")[0]) is not None


@click.group(cls=LazyGroup, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="nbody-eq")
def main() -> None:
    """Equilibrium attitudes of multibody satellites in circular orbit (gravity gradient), their
    stability, and speeds of a ball in a rotating shell.

    \b
    Examples:
      nbody-eq describe configs/paper-3.3.yaml
      nbody-eq solve configs/paper-3.3.yaml
      nbody-eq solve configs/paper-3.3-all-branches.yaml --format json -o eq.json
      nbody-eq shell --surface paraboloid --focal-length 0.25 --r 0.1
    """


@main.command()
@click.argument("config", type=click.Path(dir_okay=False))
@click.option("--format", "fmt", type=click.Choice(["table", "json"]), default="table", show_default=True)
@click.option("-o", "--output", type=click.Path(dir_okay=False, writable=True), help="Write to FILE.")
def describe(config: str, fmt: str, output: str | None) -> None:
    """Show the derived quantities of CONFIG: barycentres, B_ik, augmented inertias K(i), matrix A.

    \b
    Example:
      nbody-eq describe configs/paper-3.3.yaml --format json
    """
    from nbody_eq.render import documents as report

    try:
        system = _load_system(config)
    except NbodyEqError as exc:
        _error(exc)
    text = report.dumps(report.describe_dict(system)) if fmt == "json" else report.describe_table(system)
    _emit(text, output)


@main.command()
@click.argument("paths", nargs=-1, required=True, type=click.Path())
@click.option("--strict", is_flag=True, help="Treat plausibility warnings as errors.")
def validate(paths: tuple[str, ...], strict: bool) -> None:
    """Check configuration files (and the *.yaml / *.yml files in directories): schema, physics
    (inertias, tree), plausibility (joint points inside their bodies' shapes, units). Fast, for
    pre-commit hooks: nothing is solved.

    Exit code 0 when every file is valid, 2 when any is not (or, with --strict, has a warning).

    \b
    Example:
      nbody-eq validate configs/ designs/new-sat.yaml
    """
    import numpy as np

    from nbody_eq.cli.batch import collect_files
    from nbody_eq.config import load_config, plausibility_warnings
    from nbody_eq.errors import ConfigError
    from nbody_eq.model import System

    files, missing = collect_files(paths)
    bad = len(missing)
    for o in missing:
        click.echo(f"nbody-eq: error: {o.error}", err=True)
    for path in files:
        try:
            cfg = load_config(path)
            system = System.from_config(cfg)
            if not (np.all(np.isfinite(system.A)) and np.all(np.isfinite(system.B))):
                raise ConfigError("derived quantities (B, A) are not finite", file=path)
        except NbodyEqError as exc:
            click.echo(f"nbody-eq: error: {exc}", err=True)
            bad += 1
            continue
        warnings = plausibility_warnings(cfg)
        for w in warnings:
            click.echo(f"nbody-eq: warning: {w}", err=True)
        bad += bool(strict and warnings)
        click.echo(f"ok  {path}: {system.n} bodies, {len(system.joints)} joints, mass {system.total_mass:.6g}"
                   + (f", {len(warnings)} warning(s)" if warnings else ""))
    sys.exit(2 if bad else 0)


FAMILY_CHOICE = click.Choice(["single-body", "planar-x1x2", "planar-x1x3", "planar-x2x3", "collinear"])


def _gates(values: tuple[str, ...]):
    from nbody_eq.cli.batch import Gate

    try:
        return tuple(Gate.parse(v) for v in values)
    except ValueError as exc:
        raise click.BadParameter(str(exc), param_hint="--require") from None


def _run_files(paths: tuple[str, ...], jobs: int, work, label: str):
    """Outcomes of ``work(path)`` for every file, in input order, in parallel when ``jobs`` > 1; a
    progress line on stderr when stderr is a terminal."""
    from nbody_eq.cli.batch import collect_files

    files, missing = collect_files(paths)
    progress = sys.stderr.isatty() and len(files) > 1
    outcomes = []
    if jobs > 1 and len(files) > 1:
        from concurrent.futures import ProcessPoolExecutor

        with ProcessPoolExecutor(max_workers=jobs) as pool:
            for k, outcome in enumerate(pool.map(work, files)):
                outcomes.append(outcome)
                if progress:
                    click.echo(f"\r{label}: {k + 1}/{len(files)} files", err=True, nl=False)
    else:
        for k, path in enumerate(files):
            outcomes.append(work(path))
            if progress:
                click.echo(f"\r{label}: {k + 1}/{len(files)} files", err=True, nl=False)
    if progress:
        click.echo("", err=True)
    return missing + outcomes


@main.command()
@click.argument("paths", nargs=-1, required=True, type=click.Path())
@click.option("--format", "fmt", type=click.Choice(FORMATS), default="table", show_default=True)
@click.option("-o", "--output", type=click.Path(dir_okay=False, writable=True), help="Write to FILE.")
@click.option("--seed", type=click.IntRange(0, 2**32 - 1), default=0, show_default=True,
              help="Seed of the homotopy solver.")
@click.option("--family", "families", multiple=True, type=FAMILY_CHOICE,
              help="Enumerate only this family (repeatable); 'complete' then speaks of these.")
@click.option("--branch", "branch", default=None, help="Only equilibria whose branch label contains TEXT.")
@click.option("--stable-only", is_flag=True, help="Only equilibria with verdict 'stable'.")
@click.option("--all", "show_all", is_flag=True, help="List every equilibrium in the table.")
@click.option("--require", "require", multiple=True, metavar="GATE",
              help="Gate per file: 'stable', 'complete' or 'count:FAMILY>=N' (also <=, ==, >, <; FAMILY may "
                   "be 'any'). A failed gate makes the exit code 3.")
@click.option("--jobs", "-j", type=click.IntRange(1, 64), default=1, show_default=True,
              help="Files solved in parallel.")
def solve(paths: tuple[str, ...], fmt: str, output: str | None, seed: int, families: tuple[str, ...],
          branch: str | None, stable_only: bool, show_all: bool, require: tuple[str, ...], jobs: int) -> None:
    """Find every planar, collinear (or single-body) equilibrium, with stability verdicts.

    PATHS are configuration files or directories (their *.yaml and *.yml files, sorted). One file gives
    one solve document; several give a batch document with one result per file, and one broken file
    never hides the others.

    Exit codes: 0 complete and every gate passed; 1 some enumeration could not be certified complete
    (the output says which and why); 2 invalid input; 3 a --require gate failed; the highest applies.

    \b
    Examples:
      nbody-eq solve configs/paper-3.3.yaml
      nbody-eq solve configs/paper-3.6-all-branches.yaml --format json -o eq.json
      nbody-eq solve sat.yaml --family planar-x1x3 --stable-only
      nbody-eq solve designs/ --require stable --format json -o results.json --jobs 2
    """
    from functools import partial

    from nbody_eq.cli.batch import BATCH_SCHEMA, overall_exit_code, solve_file
    from nbody_eq.render import documents as report

    gates = _gates(require)
    single = len(paths) == 1 and not Path(paths[0]).is_dir()
    work = partial(solve_file, seed=seed, families=families, gates=gates)
    outcomes = _run_files(paths, jobs, work, "solve")
    view = partial(report.filter_document, branch=branch, stable_only=stable_only)
    for o in outcomes:
        if o.error:
            click.echo(f"nbody-eq: error: {o.error}", err=True)
        for d in (o.document or {}).get("diagnostics", []):
            click.echo(f"nbody-eq: {o.file}: {d}", err=True)
        for g in o.gate_failures:
            click.echo(f"nbody-eq: {o.file}: gate failed: {g}", err=True)
    code = overall_exit_code(outcomes)
    if single:
        doc = outcomes[0].document
        if doc is None:
            sys.exit(code)
        shown = view(doc)
        if fmt == "json":
            text = report.dumps(shown)
        elif fmt == "jsonl":
            text = report.lines(report.solve_jsonl(shown))
        elif fmt == "csv":
            text = report.csv_text(*report.solve_csv_rows(shown))
        else:
            text = report.solve_table(shown, show_all=show_all, total=len(doc["equilibria"]))
    else:
        text = _batch_text(outcomes, fmt, view, show_all, code, BATCH_SCHEMA)
    _emit(text, output)
    sys.exit(code)


def _batch_text(outcomes, fmt: str, view, show_all: bool, code: int, schema: str) -> str:
    from tabulate import tabulate

    from nbody_eq.render import documents as report

    def record(o):
        return {"file": o.file, "status": o.status, "exit_code": o.exit_code, "error": o.error,
                "gate_failures": o.gate_failures, "result": view(o.document) if o.document else None}

    if fmt == "json":
        return report.dumps({"schema": schema, "exit_code": code, "results": [record(o) for o in outcomes]})
    if fmt == "jsonl":
        out = []
        for o in outcomes:
            out.append(json.dumps({"schema": schema, "record": "file", "file": o.file, "status": o.status,
                                   "exit_code": o.exit_code, "error": o.error,
                                   "gate_failures": o.gate_failures}))
            if o.document:
                out += list(report.solve_jsonl(view(o.document), file=o.file))
        return report.lines(out)
    if fmt == "csv":
        header, rows = None, []
        for o in outcomes:
            if o.document:
                h, r = report.solve_csv_rows(view(o.document))
                header = header or ["file", *h[:len(report.CSV_FIELDS)]]
                rows += [[o.file, *row[:len(report.CSV_FIELDS)]] for row in r]
        return report.csv_text(header or ["file", *report.CSV_FIELDS], rows)
    rows = []
    for o in outcomes:
        doc = o.document or {}
        eqs = doc.get("equilibria", [])
        verdicts = [(e.get("stability") or {}).get("verdict") for e in eqs]
        rows.append([o.file, o.status, len(eqs) if o.document else "-",
                     sum(v == "stable" for v in verdicts) if o.document else "-",
                     "yes" if doc.get("complete") else ("NO" if o.document else "-"),
                     o.error or "; ".join(o.gate_failures)])
    return tabulate(rows, headers=["file", "status", "equilibria", "stable", "complete", "error / gate"]) + \
        f"\nexit code {code}\n"
