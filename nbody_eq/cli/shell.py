"""The ``nbody-eq shell`` command: a thin click layer over :mod:`nbody_eq.shell`.

It maps options to library objects (:func:`~nbody_eq.shell.make_surface`, :class:`~nbody_eq.shell.Setup`,
:class:`~nbody_eq.shell.Position`), calls :func:`~nbody_eq.shell.solve` and renders the document.  Every
error -- a bad option value, a radius off the surface, an inversion without a solution, an unreadable
profile table -- leaves as one line ``nbody-eq: error: ...`` on stderr with exit code 2.
"""

from __future__ import annotations

from typing import Any

import click

from nbody_eq import shell as lib
from nbody_eq.cli.options import (
    FLOAT,
    POSITIVE,
    command,
    emit,
    note,
    output_options,
    output_path_option,
    quiet_option,
)
from nbody_eq.shell import report
from nbody_eq.shell.constants import EVERY_RTOL
from nbody_eq.shell.surfaces import option_flag
from nbody_eq.shell.tables import parse_number

SURFACES = ("sphere", "cone", "ellipsoid", "paraboloid", "hyperboloid", "profile")


def build_surface(opts: dict[str, Any]) -> lib.Surface:
    """The surface from the shape options (refusing options of other surfaces)."""
    kind = opts["surface"]
    if kind != "profile":
        if opts["profile_poly"] is not None or opts["profile_table"] is not None:
            raise lib.ShellError(f"--profile-poly/--profile-table do not apply to --surface {kind}")
        return lib.make_surface(kind, opts["shell_radius"], opts["half_angle"], opts["a"], opts["b"],
                                opts["focal_length"])
    foreign = [option_flag(k) for k in ("shell_radius", "half_angle", "a", "b", "focal_length")
               if opts[k] is not None]
    if foreign:
        raise lib.ShellError(f"{', '.join(foreign)} does not apply to --surface profile")
    if (opts["profile_poly"] is None) == (opts["profile_table"] is None):
        raise lib.ShellError("--surface profile needs exactly one of --profile-poly or --profile-table")
    if opts["profile_table"] == "-":
        from nbody_eq.api import STDIN_NAME, read_stdin

        return lib.parse_profile_table(read_stdin(), name=STDIN_NAME)
    if opts["profile_table"] is not None:
        return lib.read_profile_table(opts["profile_table"])
    return lib.polynomial_profile([parse_number(c.strip(), "--profile-poly")
                                   for c in opts["profile_poly"].split(",")])


def build_position(opts: dict[str, Any]) -> lib.Position:
    """Exactly one of --r, --r-range, --elevation, --speed, --omega, --rpm."""
    chosen = [k for k in lib.POSITIONS if opts.get(k) is not None]
    if len(chosen) != 1:
        flags = ", ".join("--" + k.replace("_", "-") for k in lib.POSITIONS)
        got = f" (got {', '.join('--' + k.replace('_', '-') for k in chosen)})" if chosen else ""
        raise lib.ShellError(f"give exactly one position: {flags}{got}")
    kind = chosen[0]
    if kind != "r_range":
        return lib.Position(kind, opts[kind])
    parts = opts["r_range"].split(":")
    if len(parts) != 3:
        raise lib.ShellError(f"--r-range wants START:STOP:COUNT, got {opts['r_range']!r}")
    start, stop = (parse_number(p, "--r-range") for p in parts[:2])
    try:
        count = int(parts[2])
    except ValueError:
        raise lib.ShellError(f"--r-range COUNT must be an integer, got {parts[2]!r}") from None
    lib.range_radii(start, stop, count)  # validates START, STOP and COUNT
    return lib.Position("r_range", (start, stop, count))


def build_setup(ctx: click.Context, opts: dict[str, Any]) -> tuple[lib.Setup, list[lib.Friction] | None]:
    """The :class:`Setup` and the friction regimes from the options."""
    surface = build_surface(opts)
    g_given = ctx.get_parameter_source("g") is not click.core.ParameterSource.DEFAULT
    field = lib.make_field(opts["g"], opts["planet"], opts["planet_radius"], opts["planet_mass"], g_given)
    theory, motion = opts["model"], opts["motion"]
    if theory == "schroeer" and opts["fluid"] is not None:
        raise lib.ShellError("--fluid applies to --model physics; the document's fluid model is "
                             "g (1 - rho_fluid/rho_ball)")
    fluid = lib.make_fluid(opts["fluid_density"], opts["ball_density"], opts["fluid"],
                           default_kind="still" if motion == "rolling" else "co-rotating")
    inertia = lib.INERTIA_SOLID if opts["inertia_ratio"] is None else opts["inertia_ratio"]
    if opts["inertia_ratio"] is not None and motion != "rolling" and theory != "schroeer":
        raise lib.ShellError("--inertia-ratio applies to --motion rolling (or --model schroeer's δ)")
    friction_keys = ("mu_static", "mu_sliding", "rolling_resistance", "mu")
    friction_given = any(opts[k] is not None for k in friction_keys) or opts["rolling"] is not None
    frictions, contact = None, lib.RollingContact()
    args = (opts["mu_static"], opts["mu_sliding"], opts["rolling_resistance"], opts["ball_radius"],
            opts["mu"], opts["rolling"])
    if motion == "rolling":
        contact = lib.rolling_contact(*args)
    elif friction_given:
        frictions = lib.decide_friction(*args, theory=theory, inertia_ratio=inertia)
    setup = lib.Setup(surface, field, opts["ball_radius"], fluid, theory, motion, inertia, contact)
    return setup, frictions


@command("shell")
@click.option("--surface", type=click.Choice(SURFACES), required=True,
              help="Shape of the shell of revolution.")
@click.option("--shell-radius", type=POSITIVE, help="Sphere: inner radius R_K (m).")
@click.option("--half-angle", type=FLOAT, help="Cone: half-angle from the axis (degrees).")
@click.option("--semi-axis-a", "--a", "a", type=POSITIVE,
              help="Ellipsoid: radial semi-axis a; hyperboloid: h = (a/b) sqrt(b²+r²) (m).")
@click.option("--semi-axis-b", "--b", "b", type=POSITIVE,
              help="Ellipsoid: axial semi-axis b; hyperboloid: see --semi-axis-a (m).")
@click.option("--focal-length", type=POSITIVE, help="Paraboloid: focal length f, h = r²/(4f) (m).")
@click.option("--profile-poly", metavar="C0,C1,...",
              help="Profile: h = Σ c_k r^k (SI units; fractions p/q allowed).")
@click.option("--profile-table", type=click.Path(exists=True, dir_okay=False, allow_dash=True),
              metavar="FILE.csv",
              help="Profile: CSV with columns r,h (a regular file of at most 1 MB, UTF-8, BOM allowed; - "
                   "reads stdin); interpolated by a cubic spline.")
@click.option("--contact-radius", "--r", "r", type=POSITIVE,
              help="Distance r of the contact point from the axis (m).")
@click.option("--r-range", metavar="START:STOP:COUNT",
              help="Evenly spaced contact radii, both ends included; a radius without an orbit is "
                   "reported in its row.")
@click.option("--elevation", type=FLOAT,
              help="Sphere: elevation angle γ of the contact point (degrees), r = R_K sin γ.")
@click.option("--speed", type=POSITIVE, help="Inversion: where the ball's centre moves at V (m/s).")
@click.option("--omega", type=POSITIVE, help="Inversion: where the ball turns about the axis at W (rad/s).")
@click.option("--rpm", type=POSITIVE, help="Inversion: where the ball turns about the axis at N (1/min).")
@click.option("--model", type=click.Choice(lib.THEORIES), default="physics", show_default=True,
              help="physics: Newton-Euler for a finite ball, friction and fluid; schroeer: the "
                   "document's formulas as written.")
@click.option("--motion", type=click.Choice(lib.MOTIONS), default="carried", show_default=True,
              help="carried: the ball is at rest in the rotating shell (friction gives a band); "
                   "rolling: it rolls without slipping around a resting shell (physics only).")
@click.option("--gravity", "--g", "g", type=POSITIVE, default=lib.G_STANDARD, show_default=True,
              help="Gravity g (m/s²).")
@click.option("--ball-radius", type=POSITIVE,
              help="Radius a of the ball (m): its centre circles at r_m = r - a s/sqrt(1+s²).")
@click.option("--inertia-ratio", type=POSITIVE,
              help="J/(m a²) of the ball: 0.4 solid (default), 0.6667 thin-walled (ping-pong).")
@click.option("--mu-static", type=FLOAT, help="Static friction coefficient μ_H.")
@click.option("--mu-sliding", type=FLOAT,
              help="Sliding friction coefficient μ_G (physics: used only without --mu-static).")
@click.option("--rolling-resistance", type=FLOAT, help="Rolling resistance μ' (a length, m); μ = μ'/a.")
@click.option("--mu", "mu", type=FLOAT, help="Friction coefficient in use, with --rolling or --sliding.")
@click.option("--rolling/--sliding", "rolling", default=None,
              help="With --mu: the coefficient is a rolling resistance μ'/a, or a sliding friction.")
@click.option("--fluid", type=click.Choice(lib.FLUID_KINDS),
              help="How the fluid moves: co-rotating with the shell (default with --motion carried) or "
                   "still (default with --motion rolling).")
@click.option("--fluid-density", type=FLOAT, help="Density of the fluid filling the shell (kg/m³).")
@click.option("--ball-density", type=FLOAT, help="Density of the ball (kg/m³).")
@click.option("--planet", type=click.Choice(sorted(lib.PLANETS)), help="Macro shell standing on this planet.")
@click.option("--planet-radius", type=POSITIVE, help="Macro shell: planet radius R_p (m).")
@click.option("--planet-mass", type=POSITIVE, help="Macro shell: planet mass m_p (kg).")
@click.option("--rtol", type=POSITIVE, default=EVERY_RTOL, show_default=True,
              help="Relative tolerance for 'every radius works' (e.g. the paraboloid's rate).")
@output_options(report.FORMATS, schemas="docs/shell.md")
@output_path_option("--plot", "plot_file", metavar="FILE",
                    help="Also draw v(r) (densely sampled), friction band shaded, limits and target marked, "
                         "to FILE (.png, .svg or .pdf; needs nbody-eq[plot]).")
@click.option("--plot-omega", is_flag=True, help="With --plot: draw omega(r) instead of v(r).")
@quiet_option
@click.pass_context
def shell(ctx: click.Context, **opts: Any) -> None:
    """Speeds of a ball circling inside a rotating shell of revolution.

    At contact radius r on a profile h(r) with slope s = h'(r) the ball (radius a, centre at
    r_m = r - a s/sqrt(1+s²)) turns about the axis at omega with omega² r_m = g s; its centre moves
    at v = omega r_m.  With friction (--mu-static, --rolling-resistance, --mu ...) every rate in
    [omega_min, omega_max] holds it at that height; --motion rolling gives the one speed of a ball
    rolling around a resting shell and the friction it needs.  --model schroeer reproduces the
    document.  Inversions (--speed, --omega, --rpm) list every radius with that rate; with friction
    the allowed radius intervals and their ends (column 'edge').

    Output: table, or json/jsonl/csv with schema nbody-eq/shell/2 (docs/shell.md), floats rounded
    to 12 significant digits.  Nothing is slow: --quiet is accepted for symmetry (there is no progress).

    Exit codes: 0 success (also when every radius works); 2 bad input or a question without an answer,
    with one line 'nbody-eq: error: ...' on stderr.

    \b
    Example:
      nbody-eq shell --surface paraboloid --focal-length 0.25 --r 0.1
      nbody-eq shell --surface sphere --shell-radius 0.5 --rpm 60 --ball-radius 0.05
      nbody-eq shell --surface sphere --shell-radius 0.5 --elevation 45 --ball-radius 0.02 --motion rolling
      nbody-eq shell --surface hyperboloid --a 0.2 --b 0.1 --omega 8 --mu 0.1 --rolling
      nbody-eq shell --surface paraboloid --focal-length 0.25 --r 0.1 --fluid-density 1000 \\
          --ball-density 7800 --format json
    """
    if opts["plot_omega"] and not opts["plot_file"]:
        raise lib.ShellError("--plot-omega needs --plot FILE")
    if opts["plot_file"]:
        _plot_ready(opts["plot_file"])
    setup, frictions = build_setup(ctx, opts)
    position = build_position(opts)
    solution = lib.solve(setup, frictions, position, rtol=opts["rtol"])
    doc = report.document(setup, frictions, position, solution)
    text = report.render(doc, opts["fmt"], solution.intervals)
    emit(text, opts["output"])
    if opts["fmt"] != "table" and doc["message"]:
        note(doc["message"])
    if opts["plot_file"]:
        _plot(setup, frictions, position, solution, opts)


def _plot_ready(path: str) -> None:
    """Refuse a --plot file name without a known extension, or a missing matplotlib, before any work."""
    from nbody_eq.render import figures

    figures.output_format(path)
    figures.pyplot()


def _plot(setup: lib.Setup, frictions, position: lib.Position, solution: lib.Solution,
          opts: dict[str, Any]) -> None:
    from nbody_eq.render import figures

    data = report.plot_data(setup, frictions, position, solution)
    if not data["curve"]:
        note("--plot: nothing to draw; nothing written")
        return
    figures.draw_shell(data, opts["plot_file"], quantity="omega" if opts["plot_omega"] else "v",
                       title=report.plot_title(setup))
