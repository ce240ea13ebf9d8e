"""The ``nbody-eq plot`` command: draw an equilibrium (or a gallery of the stable ones) in the orbit frame.

Needs the optional extra ``nbody-eq[plot]`` (matplotlib).  Errors leave with one line
``nbody-eq: error: ...`` on stderr and the exit codes of ``solve``: 2 invalid input or usage (also a
missing matplotlib or an unknown equilibrium id), 1 an enumeration that could not be certified complete
(the figure is still written).
"""

from __future__ import annotations

import re
import sys

import click

from nbody_eq.errors import EXIT_INCOMPLETE, EXIT_INVALID, NbodyEqError


def _fail(message: str, code: int = EXIT_INVALID) -> None:
    click.echo(f"nbody-eq: error: {message}", err=True)
    sys.exit(code)


def _find(equilibria, wanted: str):
    """The equilibrium whose id is ``wanted`` ('E0018', 'e18' and '18' all name E0018), or None."""
    m = re.fullmatch(r"[Ee]?0*(\d+)", wanted.strip())
    if m is None:
        return None
    key = f"E{int(m.group(1)):04d}"
    return next((e for e in equilibria if e.id == key), None)


def _id_range(equilibria) -> str:
    if not equilibria:
        return "this system has no equilibria"
    return f"this system has {equilibria[0].id}..{equilibria[-1].id}" if len(equilibria) > 1 \
        else f"this system has only {equilibria[0].id}"


@click.command("plot", context_settings={"help_option_names": ["-h", "--help"]})
@click.argument("config", type=click.Path(dir_okay=False))
@click.option("-e", "--equilibrium", "equilibrium", metavar="ID",
              help="The equilibrium to draw, as listed by 'nbody-eq solve' (E0018; also e18 or 18).")
@click.option("--stable", is_flag=True, help="Draw a gallery of every stable equilibrium instead "
              "(one row of three projections each, at most 24).")
@click.option("-o", "--output", required=True, type=click.Path(dir_okay=False, writable=True),
              help="Figure file; the format follows the extension: .png, .svg or .pdf.")
@click.option("--seed", type=click.IntRange(0, 2**32 - 1), default=0, show_default=True,
              help="Seed of the homotopy solver.")
def _plot(config: str, equilibrium: str | None, stable: bool, output: str, seed: int) -> None:
    """Draw an equilibrium of CONFIG in the orbit frame, in the projections x1x2, x1x3 and x2x3.

    Each body is drawn as its shape (box, cylinder or sphere from the configuration; for a body given
    by its inertia, the homogeneous box with the same mass and principal moments) with its CM (+) and
    the joints (dots); x marks the system CM and a triad in each panel's corner shows the orbit axes.
    x1 is the flight direction, x2 the orbit normal, x3 the local vertical pointing away from the Earth.

    Exit codes: 0 written; 1 written, but the enumeration could not be certified complete (ids and the
    gallery may miss equilibria); 2 invalid input, unknown id, or matplotlib missing.

    \b
    Examples:
      nbody-eq plot configs/paper-3.6.yaml --equilibrium E0018 -o e18.png
      nbody-eq plot configs/paper-3.6.yaml --stable -o stable.svg
    """
    from nbody_eq.render import figures as draw

    if (equilibrium is None) == (not stable):
        _fail("give exactly one of --equilibrium ID or --stable")
    try:
        draw.output_format(output)
        draw.pyplot()  # fail before the solve when matplotlib is missing
        from nbody_eq.config import load_config
        from nbody_eq.equilibria.enumerate import solve_system
        from nbody_eq.model import System
        from nbody_eq.stability import Verdict

        cfg = load_config(config)
        system = System.from_config(cfg)
        result = solve_system(system, seed=seed)
        shapes = [b.shape for b in cfg.bodies]
        if stable:
            chosen = [e for e in result.equilibria
                      if e.stability is not None and e.stability.verdict is Verdict.STABLE]
            drawn = draw.draw_gallery(system, chosen, output, shapes)
            if len(chosen) > drawn:
                click.echo(f"nbody-eq: note: {len(chosen)} stable equilibria, the first {drawn} drawn",
                           err=True)
            elif not chosen:
                click.echo(f"nbody-eq: note: {system.name} has no stable equilibrium; the figure says so",
                           err=True)
        else:
            eq = _find(result.equilibria, equilibrium)
            if eq is None:
                _fail(f"unknown equilibrium '{equilibrium}'; {_id_range(result.equilibria)} "
                      "(see 'nbody-eq solve')")
            draw.draw_equilibrium(system, eq, output, shapes)
    except NbodyEqError as exc:
        _fail(str(exc), exc.exit_code)
    for d in result.diagnostics:
        click.echo(f"nbody-eq: {config}: {d}", err=True)
    if not result.complete:
        sys.exit(EXIT_INCOMPLETE)


plot = _plot
