"""``nbody-eq plot``: draw an equilibrium (or a gallery of the stable ones) in the orbit frame.

Needs the optional extra ``nbody-eq[plot]`` (matplotlib)."""

from __future__ import annotations

import sys

import click

from nbody_eq.cli.options import (
    FIGURE_HELP,
    Progress,
    check_ids,
    command,
    family_options,
    from_option,
    limit_option,
    note,
    output_path_option,
    quiet_option,
    seed_given,
    seed_option,
    stable_only_option,
)
from nbody_eq.errors import EXIT_INCOMPLETE, UsageError


@command("plot")
@click.argument("config", type=click.Path(dir_okay=False, allow_dash=True))
@click.option("-e", "--equilibrium", "equilibrium", metavar="ID",
              help="The equilibrium to draw, as listed by 'nbody-eq solve' (E0018; also e18 or 18).")
@stable_only_option("Draw a gallery of every stable, feasible equilibrium instead (one row of three "
                    "projections each, at most 24).")
@output_path_option("-o", "--output", metavar="FILE", required=True, help=FIGURE_HELP)
@seed_option
@family_options
@limit_option
@from_option
@quiet_option
def plot(config: str, equilibrium: str | None, stable_only: bool, output: str, seed: int,
         families: tuple[str, ...], spatial: bool | None, skip: tuple[str, ...],
         max_equilibria: int | None, saved: str | None, quiet: bool) -> None:
    """Draw an equilibrium of CONFIG in the orbit frame, in the projections x1x2, x1x3 and x2x3.

    Each body is drawn as its shape (box, cylinder or sphere from the configuration; for a body given
    by its inertia, dashed, the "equivalent box": the homogeneous box with the same mass and principal
    moments) with its CM (+), the joints (dots) and the hinge and universal axes (dash-dotted), in
    metres; x marks the system CM and a triad in each panel's corner shows the orbit axes.
    x1 is the flight direction, x2 the orbit normal, x3 the local vertical pointing away from the Earth.
    Ids are those of 'nbody-eq solve'; --from reuses its saved JSON instead of solving again.

    Exit codes: 0 written; 1 written, but the enumeration could not be certified complete (ids and the
    gallery may miss equilibria); 2 invalid input, unknown id, or matplotlib missing; 130 interrupted.

    \b
    Examples:
      nbody-eq plot configs/paper-3.6.yaml --equilibrium E0018 -o e18.png
      nbody-eq plot configs/paper-3.6.yaml --stable-only -o stable.svg
    """
    from nbody_eq.api import load_system
    from nbody_eq.cli.pipeline import SolveRequest, equilibria_for
    from nbody_eq.render import figures as draw
    from nbody_eq.stability import Verdict

    if (equilibrium is None) == (not stable_only):
        raise UsageError("give exactly one of --equilibrium ID or --stable-only")
    check_ids((equilibrium,) if equilibrium is not None else ())
    request = SolveRequest(seed=seed, families=families, spatial=spatial, skip=skip, saved=saved,
                           max_equilibria=max_equilibria)
    request.check(seed_given=seed_given())
    draw.output_format(output)
    draw.pyplot()  # fail before the solve when matplotlib is missing
    system = load_system(config)
    progress = Progress(quiet)
    try:
        result = equilibria_for(system, request, progress=progress)
    finally:
        progress.done()
    shapes = [b.shape for b in system.config.bodies]
    if stable_only:
        chosen = [e for e in result.equilibria if e.verdict is Verdict.STABLE and e.feasible]
        drawn = draw.draw_gallery(system, chosen, output, shapes)
        if len(chosen) > drawn:
            note(f"note: {len(chosen)} stable equilibria, the first {drawn} drawn")
        elif not chosen:
            note(f"note: {system.name} has no stable equilibrium; the figure says so")
    else:
        eq = result.find(equilibrium)
        if eq is None:
            have = result.equilibria
            span = ("this system has no equilibria" if not have else
                    f"this system has {have[0].id}..{have[-1].id}" if len(have) > 1 else
                    f"this system has only {have[0].id}")
            raise UsageError(f"unknown equilibrium '{equilibrium}'; {span} (see 'nbody-eq solve')")
        draw.draw_equilibrium(system, eq, output, shapes)
    for d in result.diagnostics:
        note(f"{config}: {d}")
    if not result.complete_searched:  # a drawing claims nothing about the families not searched
        sys.exit(EXIT_INCOMPLETE)
