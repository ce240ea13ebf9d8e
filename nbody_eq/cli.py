"""Command-line interface: ``nbody-eq describe | solve | stability | shell``.

Exit codes (README, "Exit codes"): 0 complete and every gate passed; 1 numerical failure or incomplete
enumeration; 2 invalid input or usage; 3 a gate failed.  Results go to stdout (or ``-o``); progress and
diagnostics to stderr.
"""

from __future__ import annotations

import sys
from pathlib import Path

import click

from nbody_eq import __version__
from nbody_eq.errors import EXIT_INCOMPLETE, EXIT_OK, NbodyEqError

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


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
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
    from nbody_eq import report

    try:
        system = _load_system(config)
    except NbodyEqError as exc:
        _error(exc)
    text = report.dumps(report.describe_dict(system)) if fmt == "json" else report.describe_table(system)
    _emit(text, output)


@main.command()
@click.argument("config", type=click.Path(dir_okay=False))
@click.option("--format", "fmt", type=click.Choice(FORMATS), default="table", show_default=True)
@click.option("-o", "--output", type=click.Path(dir_okay=False, writable=True), help="Write to FILE.")
@click.option("--seed", type=int, default=0, show_default=True, help="Seed of the homotopy solver.")
@click.option("--family", "families", multiple=True,
              type=click.Choice(["single-body", "planar-x1x2", "planar-x1x3", "planar-x2x3", "collinear"]),
              help="Only equilibria of this family (repeatable).")
@click.option("--branch", "branch", default=None, help="Only equilibria whose branch label contains TEXT.")
@click.option("--stable-only", is_flag=True, help="Only equilibria with verdict 'stable'.")
@click.option("--all", "show_all", is_flag=True, help="List every equilibrium in the table.")
def solve(config: str, fmt: str, output: str | None, seed: int, families: tuple[str, ...],
          branch: str | None, stable_only: bool, show_all: bool) -> None:
    """Find every planar, collinear (or single-body) equilibrium of CONFIG, with stability verdicts.

    Exit code 0 when the enumeration is complete, 1 when some family could not be certified complete
    (the output says which and why), 2 for invalid input.

    \b
    Examples:
      nbody-eq solve configs/paper-3.3.yaml
      nbody-eq solve configs/paper-3.6-all-branches.yaml --format json -o eq.json
      nbody-eq solve sat.yaml --family planar-x1x3 --stable-only
    """
    from nbody_eq import report
    from nbody_eq.solve import solve_system

    try:
        system = _load_system(config)
        result = solve_system(system, seed=seed)
    except NbodyEqError as exc:
        _error(exc)
    shown = [e for e in result.equilibria
             if (not families or set(families) & set(e.families))
             and (branch is None or branch in e.branch)
             and (not stable_only or (e.stability or {}).get("verdict") == "stable")]
    if fmt == "json":
        text = report.dumps(report.solve_dict(result, shown))
    elif fmt == "jsonl":
        text = report.lines(report.solve_jsonl(result, shown))
    elif fmt == "csv":
        text = report.solve_csv(result, shown)
    else:
        text = report.solve_table(result, shown, show_all=show_all)
    _emit(text, output)
    for d in result.diagnostics:
        click.echo(f"nbody-eq: {config}: {d}", err=True)
    sys.exit(EXIT_OK if result.complete else EXIT_INCOMPLETE)


def _register_optional() -> None:
    """Subcommands that live in their own modules."""
    for module, name in (("nbody_eq.stability_cli", "stability"), ("nbody_eq.shell_cli", "shell")):
        try:
            mod = __import__(module, fromlist=[name])
        except ImportError:
            continue
        main.add_command(getattr(mod, name))


_register_optional()
