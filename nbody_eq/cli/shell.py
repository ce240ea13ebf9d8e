"""The ``nbody-eq shell`` command: a thin click layer over :mod:`nbody_eq.shell`.

Errors of any kind (bad option values, a radius off the surface, an inversion without a solution)
leave with exit code 2 and exactly one line ``Error: ...`` on stderr.
"""

from __future__ import annotations

import csv
import io
import json
import math
from typing import Any

import click

from nbody_eq import shell as phys

SURFACES = ("sphere", "cone", "ellipsoid", "paraboloid", "hyperboloid", "profile")
SHAPE_OPTIONS = {
    "sphere": ("shell_radius",),
    "cone": ("half_angle",),
    "ellipsoid": ("a", "b"),
    "paraboloid": ("focal_length",),
    "hyperboloid": ("a", "b"),
    "profile": ("profile_poly", "profile_table"),
}
POSITIONS = ("r", "r_range", "elevation", "speed", "omega", "rpm")
MAX_RANGE_COUNT = 100_000


def _flag(name: str) -> str:
    return "--" + name.replace("_", "-")


class _Fail(click.ClickException):
    """A one-line error with the usage exit code 2 (click's UsageError would print the usage too)."""

    exit_code = 2


class _OneLineCommand(click.Command):
    """Turn click usage errors and physics errors into one line on stderr, exit code 2."""

    def parse_args(self, ctx: click.Context, args: list[str]) -> list[str]:
        try:
            return super().parse_args(ctx, args)
        except click.UsageError as exc:
            raise _Fail(" ".join(exc.format_message().split())) from None

    def invoke(self, ctx: click.Context) -> Any:
        try:
            return super().invoke(ctx)
        except click.UsageError as exc:
            raise _Fail(" ".join(exc.format_message().split())) from None
        except (phys.ShellError, OSError) as exc:
            raise _Fail(" ".join(str(exc).split())) from None
        except (ArithmeticError, ValueError) as exc:  # numerics out of range: still one line, exit 2
            raise _Fail(f"cannot evaluate: {type(exc).__name__}: {' '.join(str(exc).split())}") from None


class _Number(click.ParamType):
    """A finite float, optionally required to be positive."""

    name = "float"

    def __init__(self, positive: bool = False) -> None:
        self.positive = positive

    def convert(self, value: Any, param: click.Parameter | None, ctx: click.Context | None) -> float:
        if isinstance(value, float):
            x = value
        else:
            try:
                x = float(value)
            except (TypeError, ValueError):
                self.fail(f"{value!r} is not a number", param, ctx)
        if not math.isfinite(x):
            self.fail(f"{value!r} is not finite", param, ctx)
        if self.positive and x <= 0:
            self.fail(f"must be > 0, got {x:g}", param, ctx)
        return x


FLOAT, POSITIVE = _Number(), _Number(positive=True)


def _parse_number(text: str, what: str) -> float:
    """A float, or a fraction p/q (handy for polynomial coefficients such as 1/4)."""
    try:
        if "/" in text:
            p, q = text.split("/")
            x = float(p) / float(q)
        else:
            x = float(text)
    except (ValueError, ZeroDivisionError):
        raise phys.ShellError(f"{what}: {text!r} is not a number") from None
    if not math.isfinite(x):
        raise phys.ShellError(f"{what}: {text!r} is not finite")
    return x


def _read_table(path: str) -> phys.Profile:
    with open(path, newline="", encoding="utf-8") as fh:
        reader = csv.DictReader(fh)
        fields = [f.strip().lower() for f in (reader.fieldnames or [])]
        if "r" not in fields or "h" not in fields:
            raise phys.ShellError(f"{path}: the profile table needs columns 'r' and 'h'")
        rs, hs = [], []
        for row in reader:
            row = {k.strip().lower(): v for k, v in row.items() if k is not None}
            rs.append(_parse_number(row["r"] or "", f"{path} column r"))
            hs.append(_parse_number(row["h"] or "", f"{path} column h"))
    return phys.table_profile(rs, hs)


def build_surface(surface: str, opts: dict[str, Any]) -> phys.Surface:
    """The surface object from the shape options; refuses options that belong to other surfaces."""
    given = {k for ks in SHAPE_OPTIONS.values() for k in ks if opts.get(k) is not None}
    foreign = given - set(SHAPE_OPTIONS[surface])
    if foreign:
        flags = ", ".join(sorted(_flag(k) for k in foreign))
        raise phys.ShellError(f"{flags} does not apply to --surface {surface}")
    if surface == "profile":
        if (opts["profile_poly"] is None) == (opts["profile_table"] is None):
            raise phys.ShellError("--surface profile needs exactly one of --profile-poly or --profile-table")
        if opts["profile_table"] is not None:
            return _read_table(opts["profile_table"])
        coeffs = [_parse_number(c.strip(), "--profile-poly") for c in opts["profile_poly"].split(",")]
        return phys.polynomial_profile(coeffs)
    missing = [k for k in SHAPE_OPTIONS[surface] if opts.get(k) is None]
    if missing:
        raise phys.ShellError(f"--surface {surface} needs {' and '.join(_flag(k) for k in missing)}")
    if surface == "sphere":
        return phys.Sphere(opts["shell_radius"])
    if surface == "cone":
        if not 0 < opts["half_angle"] < 90:
            raise phys.ShellError(f"--half-angle must lie strictly between 0 and 90 degrees, "
                                  f"got {opts['half_angle']:g}")
        return phys.Cone(math.radians(opts["half_angle"]))
    if surface == "ellipsoid":
        return phys.Ellipsoid(opts["a"], opts["b"])
    if surface == "paraboloid":
        return phys.Paraboloid(opts["focal_length"])
    return phys.Hyperboloid(opts["a"], opts["b"])


def build_field(ctx: click.Context, opts: dict[str, Any]) -> phys.Field:
    factor = phys.buoyancy_factor(opts["fluid_density"], opts["ball_density"])
    custom = opts["planet_radius"] is not None or opts["planet_mass"] is not None
    if opts["planet"] is None and not custom:
        return phys.Field(g=opts["g"], factor=factor)
    if ctx.get_parameter_source("g") is not click.core.ParameterSource.DEFAULT:
        raise phys.ShellError("--g does not apply on a planet: gravity follows from its radius and mass")
    if opts["planet"] is not None and custom:
        raise phys.ShellError("give --planet or --planet-radius with --planet-mass, not both")
    if custom:
        if opts["planet_radius"] is None or opts["planet_mass"] is None:
            raise phys.ShellError("a custom planet needs both --planet-radius and --planet-mass")
        radius, mass = opts["planet_radius"], opts["planet_mass"]
    else:
        radius, mass = phys.PLANETS[opts["planet"]]
    return phys.Field(planet_radius=radius, planet_mass=mass, factor=factor)


def _parse_range(text: str) -> list[float]:
    parts = text.split(":")
    if len(parts) != 3:
        raise phys.ShellError(f"--r-range wants START:STOP:COUNT, got {text!r}")
    start, stop = (_parse_number(p, "--r-range") for p in parts[:2])
    try:
        count = int(parts[2])
    except ValueError:
        raise phys.ShellError(f"--r-range COUNT must be an integer, got {parts[2]!r}") from None
    if count < 1:
        raise phys.ShellError(f"--r-range COUNT must be >= 1, got {count}")
    if count > MAX_RANGE_COUNT:
        raise phys.ShellError(f"--r-range COUNT {count} is more than the limit of {MAX_RANGE_COUNT}")
    if count == 1:
        return [start]
    step = (stop - start) / (count - 1)
    return [start + i * step for i in range(count - 1)] + [stop]


def _every_message(surface: phys.Surface, kind: str, target: float, unit: str) -> str:
    if isinstance(surface, phys.Paraboloid):
        return (f"every radius works: on a paraboloid (f = {surface.f:g} m) the orbit rate is "
                f"sqrt(g/2f) = {target:.6g} {unit} at every r; use --r or --r-range to tabulate")
    return f"every radius works: {target:.6g} {unit} all over this surface; use --r-range to tabulate"


def _no_radius_message(surface: phys.Surface, field: phys.Field, kind: str, shown: str) -> str:
    msg = f"no radius on the {surface.name} gives {shown}"
    if isinstance(surface, phys.Paraboloid) and kind == "omega" and not field.is_planet:
        w0 = surface.omega0(field.g * abs(field.factor))
        msg += (f": on a paraboloid (f = {surface.f:g} m) the orbit rate is {w0:.6g} rad/s "
                f"({w0 * 30 / math.pi:.6g} rpm) at every radius")
    return msg


Point = tuple[float, "phys.Friction | None", "str | None"]


def radii_and_edges(surface: phys.Surface, field: phys.Field, frictions: list[phys.Friction] | None,
                    opts: dict[str, Any]) -> tuple[list[Point], str | None]:
    """[(r, friction, edge)] to tabulate, and a message when every radius works (then the list is empty)."""
    regimes: list[phys.Friction | None] = list(frictions) if frictions else [None]
    chosen = [k for k in POSITIONS if opts.get(k) is not None]
    if len(chosen) != 1:
        flags = ", ".join(_flag(k) for k in POSITIONS)
        got = f" (got {', '.join(_flag(k) for k in chosen)})" if chosen else ""
        raise phys.ShellError(f"give exactly one position: {flags}{got}")
    what = chosen[0]
    if what in ("r", "r_range", "elevation"):
        if what == "r":
            radii = [opts["r"]]
        elif what == "r_range":
            radii = _parse_range(opts["r_range"])
        else:
            if not isinstance(surface, phys.Sphere):
                raise phys.ShellError("--elevation applies to --surface sphere only")
            if not 0 < opts["elevation"] < 90:
                raise phys.ShellError(f"--elevation must lie strictly between 0 and 90 degrees, "
                                      f"got {opts['elevation']:g}")
            radii = [surface.radius * math.sin(math.radians(opts["elevation"]))]
        return [(r, f, None) for r in radii for f in regimes], None

    kind = "v" if what == "speed" else "omega"
    given, unit = opts[what], {"speed": "m/s", "omega": "rad/s", "rpm": "rpm"}[what]
    target = given * math.pi / 30 if what == "rpm" else given
    shown = f"{given:g} {unit}"
    out: list[Point] = []
    for fr in regimes:
        if fr is None or fr.mu == 0:
            roots = phys.invert(surface, kind, target, field, rtol=opts["rtol"])
            if roots is phys.EVERY:
                return [], _every_message(surface, kind, given, unit)
            out += [(r, fr, None) for r in roots]
            continue
        edges = [(r, fr, e) for e in ("v_max", "v_min")
                 for r in phys.invert(surface, kind, target, field, fr, e, rtol=opts["rtol"])]
        if not edges:  # the band never crosses the target: inside it everywhere, or nowhere
            probe = float(phys._grid(surface)[1000])
            row = phys.orbit(surface, probe, field, fr)
            q_lo, q_hi = (row["v_min"], row["v_max"]) if kind == "v" else (row["omega_min"], row["omega_max"])
            if q_lo <= target and (q_hi is None or target <= q_hi):
                return [], f"every radius works: {shown} is inside the friction band everywhere"
        out += edges
    if not out:
        raise phys.ShellError(_no_radius_message(surface, field, kind, shown))
    out.sort(key=lambda item: item[0])
    return out, None


UNITS = {"r": "m", "h": "m", "slope": "", "elevation": "deg", "v": "m/s", "omega": "rad/s", "period": "s",
         "rpm": "1/min", "g_eff": "m/s^2", "s_r": "", "r_m": "m", "v_m": "m/s", "omega_m": "rad/s",
         "v_contact": "m/s", "v_min": "m/s", "v_max": "m/s", "omega_min": "rad/s", "omega_max": "rad/s",
         "r_min": "m", "r_max": "m", "alpha_min": "deg", "alpha_max": "deg", "elevation_min": "deg",
         "elevation_max": "deg", "v_m_min": "m/s", "v_m_max": "m/s"}


def _cell(x: Any) -> Any:
    if x is None:
        return "—"
    if isinstance(x, bool):
        return "yes" if x else "no"
    if isinstance(x, float):
        return f"{x:.6g}"
    return x


def render(rows: list[dict[str, Any]], fmt: str, notes: list[str]) -> str:
    """Rows as a table (vertical for a single row), JSON (a list of rows) or CSV (one header line)."""
    if fmt == "json":
        return json.dumps(rows, indent=2, allow_nan=False) + "\n"
    if fmt == "csv":
        buf = io.StringIO()
        keys = list(rows[0]) if rows else ["r", "h", "slope", "v", "omega", "period", "rpm", "g_eff"]
        writer = csv.DictWriter(buf, fieldnames=keys, lineterminator="\n")
        writer.writeheader()
        for row in rows:
            writer.writerow({k: ("" if v is None else str(v).lower() if isinstance(v, bool) else repr(v)
                                 if isinstance(v, float) else v) for k, v in row.items()})
        return buf.getvalue()
    from tabulate import tabulate

    if len(rows) == 1:
        body = tabulate([(k, _cell(v), UNITS.get(k, "")) for k, v in rows[0].items()],
                        headers=("quantity", "value", "unit"), disable_numparse=True)
    elif rows:
        body = tabulate([[_cell(v) for v in row.values()] for row in rows], headers=list(rows[0]))
    else:
        body = ""
    return "\n".join([body, *notes]).strip("\n") + "\n"


@click.command("shell", cls=_OneLineCommand)
@click.option("--surface", type=click.Choice(SURFACES), required=True,
              help="Shape of the shell of revolution.")
@click.option("--shell-radius", type=POSITIVE, help="Sphere: inner radius R_K (m).")
@click.option("--half-angle", type=FLOAT, help="Cone: half-angle from the axis (degrees).")
@click.option("--a", "a", type=POSITIVE,
              help="Ellipsoid: radial semi-axis; hyperboloid: h = (a/b) sqrt(b²+r²) (m).")
@click.option("--b", "b", type=POSITIVE, help="Ellipsoid: axial semi-axis; hyperboloid: see --a (m).")
@click.option("--focal-length", type=POSITIVE, help="Paraboloid: focal length f, h = r²/(4f) (m).")
@click.option("--profile-poly", metavar="C0,C1,...",
              help="Profile: h = Σ c_k r^k (SI units; fractions p/q allowed).")
@click.option("--profile-table", type=click.Path(exists=True, dir_okay=False), metavar="FILE.csv",
              help="Profile: CSV with columns r,h; interpolated by a cubic spline.")
@click.option("--r", "r", type=POSITIVE, help="Distance of the contact point from the axis (m).")
@click.option("--r-range", metavar="START:STOP:COUNT", help="Evenly spaced radii, both ends included.")
@click.option("--elevation", type=FLOAT,
              help="Sphere: elevation angle γ of the contact point (degrees), r = R_K sin γ.")
@click.option("--speed", type=POSITIVE, help="Inversion: the radii where the orbit speed is V (m/s).")
@click.option("--omega", type=POSITIVE, help="Inversion: the radii where the angular velocity is W (rad/s).")
@click.option("--rpm", type=POSITIVE, help="Inversion: the radii where the revolution rate is N (1/min).")
@click.option("--g", "g", type=POSITIVE, default=phys.G_STANDARD, show_default=True, help="Gravity (m/s²).")
@click.option("--ball-radius", type=POSITIVE, help="Radius of the ball (m): centre-of-mass correction.")
@click.option("--mu-static", type=FLOAT, help="Static friction coefficient μ_H (decides rolling vs sliding).")
@click.option("--mu-sliding", type=FLOAT, help="Sliding friction coefficient μ_G.")
@click.option("--rolling-resistance", type=FLOAT, help="Rolling resistance μ' (a length, m); μ = μ'/R.")
@click.option("--mu", "mu", type=FLOAT, help="Friction coefficient in use, with --rolling or --sliding.")
@click.option("--rolling/--sliding", "rolling", default=None,
              help="With --mu: rolling (δ = 5/7) or sliding (δ = 1).")
@click.option("--fluid-density", type=FLOAT, help="Density of the surrounding fluid (kg/m³).")
@click.option("--ball-density", type=FLOAT, help="Density of the ball (kg/m³).")
@click.option("--planet", type=click.Choice(sorted(phys.PLANETS)),
              help="Macro shell standing on this planet.")
@click.option("--planet-radius", type=POSITIVE, help="Macro shell: planet radius R_p (m).")
@click.option("--planet-mass", type=POSITIVE, help="Macro shell: planet mass m_p (kg).")
@click.option("--rtol", type=POSITIVE, default=1e-6, show_default=True,
              help="Relative tolerance for 'every radius works' (e.g. the paraboloid's rate).")
@click.option("--format", "fmt", type=click.Choice(["table", "json", "csv"]), default="table",
              show_default=True)
@click.option("-o", "--output", type=click.Path(dir_okay=False, writable=True),
              help="Write here instead of stdout.")
@click.option("--plot", "plot_file", type=click.Path(dir_okay=False, writable=True), metavar="FILE",
              help="Also draw v(r) over the rows, friction band shaded, to FILE (.png, .svg or .pdf; "
                   "needs nbody-eq[plot]). Most useful with --r-range.")
@click.option("--plot-omega", is_flag=True, help="With --plot: draw omega(r) instead of v(r).")
@click.pass_context
def shell(ctx: click.Context, **opts: Any) -> None:
    """Speeds of a ball circling inside a rotating shell of revolution.

    At radius r (distance from the axis) on a profile h(r) with slope s = h'(r) the frictionless
    orbit has v = sqrt(g r s), omega = v/r; with friction (rolling: delta = 5/7, mu = mu'/R;
    sliding: delta = 1, mu = mu_G) every speed in [v_min, v_max] holds the ball at that height.
    Inversions (--speed, --omega, --rpm) list every radius that gives the value; with friction
    they list the radii where the value is an edge of the band (column 'edge').

    JSON output is a list of rows (schema nbody-eq/shell/1, see docs/shell.md); null means
    unbounded or no limit, shown as '—' in the table.  Exit status: 0 on success, also when every
    radius works (message on stdout for tables, on stderr with an empty list for json/csv);
    2 for bad input or an inversion without a solution.

    \b
    Example:
      nbody-eq shell --surface paraboloid --focal-length 0.25 --r 0.1
      nbody-eq shell --surface sphere --shell-radius 0.5 --elevation 60 --ball-radius 0.01 \\
          --mu-static 0.4 --rolling-resistance 0.0005 --format json
      nbody-eq shell --surface cone --half-angle 40 --rpm 60
      nbody-eq shell --surface paraboloid --focal-length 0.25 --r 0.1 --planet moon
    """
    if opts["plot_omega"] and not opts["plot_file"]:
        raise phys.ShellError("--plot-omega needs --plot FILE")
    if opts["plot_file"]:
        _plot_ready(opts["plot_file"])
    surface = build_surface(opts["surface"], opts)
    field = build_field(ctx, opts)
    friction_opts = ("mu_static", "mu_sliding", "rolling_resistance", "mu")
    frictions = None
    if any(opts[k] is not None for k in friction_opts) or opts["rolling"] is not None:
        frictions = phys.decide_friction(opts["mu_static"], opts["mu_sliding"], opts["rolling_resistance"],
                                         opts["ball_radius"], opts["mu"], opts["rolling"])
    if opts["ball_radius"] is not None and isinstance(surface, phys.Sphere) \
            and opts["ball_radius"] >= surface.radius:
        raise phys.ShellError("--ball-radius must be smaller than --shell-radius")
    points, every = radii_and_edges(surface, field, frictions, opts)
    rows = []
    for r, fr, edge in points:
        row = phys.orbit(surface, r, field, fr, opts["ball_radius"])
        if edge is not None:
            row["edge"] = edge
        rows.append(row)
    notes = []
    if field.turned_over:
        notes.append("note: the fluid is denser than the ball: the shell is turned over (opening downwards); "
                     "g_eff = |g (1 - rho_fluid/rho_ball)|")
    if frictions and frictions[0].mode == "undecided":
        notes.append("note: mu'/R = mu_static: rolling or sliding stays undecided; both regimes are listed")
    text = render(rows, opts["fmt"], notes if opts["fmt"] == "table" else [])
    if every is not None:
        if opts["fmt"] == "table":
            text = every + "\n"
        else:
            click.echo(f"nbody-eq shell: {every}", err=True)
    if opts["output"]:
        with open(opts["output"], "w", encoding="utf-8") as fh:
            fh.write(text)
    else:
        click.echo(text, nl=False)
    if opts["plot_file"]:
        _plot_rows(rows, opts, surface)


def _plot_ready(path: str) -> None:
    """Refuse a --plot file name without a known extension, or a missing matplotlib, before any work."""
    from nbody_eq.errors import NbodyEqError
    from nbody_eq.render import figures as plot

    try:
        plot.output_format(path)
        plot.pyplot()
    except NbodyEqError as exc:
        raise _Fail(str(exc)) from None


def _plot_title(opts: dict[str, Any]) -> str:
    shape = ", ".join(f"{_flag(k)[2:]} {_cell(opts[k])}" for k in SHAPE_OPTIONS[opts["surface"]]
                      if opts.get(k) is not None)
    where = f" on {opts['planet']}" if opts.get("planet") else ""
    return f"{opts['surface']} ({shape}){where}" if shape else opts["surface"] + where


def _plot_rows(rows: list[dict[str, Any]], opts: dict[str, Any], surface: phys.Surface) -> None:
    from nbody_eq.errors import NbodyEqError
    from nbody_eq.render import figures as plot

    if not rows:
        click.echo("nbody-eq shell: --plot: no rows to draw; nothing written", err=True)
        return
    try:
        plot.draw_shell(rows, opts["plot_file"], quantity="omega" if opts["plot_omega"] else "v",
                        title=_plot_title(opts))
    except NbodyEqError as exc:
        raise _Fail(str(exc)) from None
