"""Pictures (optional extra ``nbody-eq[plot]``): equilibria in the orbit frame, and shell speeds v(r).

matplotlib is imported lazily, inside the functions, with the ``Agg`` backend; without it every drawing
function raises :class:`PlotUnavailable` (exit code 2) with a one-line install hint.

Orbit frame: x1 along the flight direction, x2 the orbit normal, x3 the local vertical away from the
Earth.  ``R_i`` maps body axes to orbit axes: column k is body axis e_k, and a point p of body i (body
axes, from its CM) sits at ``cm_i + R_i @ p``.
"""

from __future__ import annotations

import textwrap
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from nbody_eq.errors import NbodyEqError
from nbody_eq.tolerances import FIGURE_EXTENT_FLOOR

INSTALL_HINT = "plotting needs matplotlib: pip install 'nbody-eq[plot]'"
FORMATS = ("png", "svg", "pdf")
GALLERY_CAP = 24
LENGTH_UNIT = "m"  # the configuration's lengths (docs/config.md: SI units)
# the paper's three projections: (horizontal axis, vertical axis) as orbit-axis indices
PROJECTIONS = ((0, 1), (0, 2), (1, 2))
COLORS = ("tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple", "tab:brown", "tab:pink",
          "tab:olive", "tab:cyan", "tab:gray")


class PlotUnavailable(NbodyEqError):
    """matplotlib is not installed (or cannot be imported)."""


def pyplot():
    """``matplotlib.pyplot`` on the non-interactive Agg backend, or :class:`PlotUnavailable`."""
    try:
        import matplotlib

        matplotlib.use("Agg", force=True)
        import matplotlib.pyplot as plt
    except ImportError:
        raise PlotUnavailable(INSTALL_HINT) from None
    return plt


def output_format(path: str | Path) -> str:
    """The figure format from the file name's extension.

    Parameters
    ----------
    path : str or pathlib.Path
        The output file.

    Returns
    -------
    str
        png, svg or pdf (an NbodyEqError naming the file otherwise).
    """
    ext = Path(path).suffix.lower().lstrip(".")
    if ext not in FORMATS:
        raise NbodyEqError(f"{path}: cannot tell the figure format; the file name must end in "
                           f"{', '.join('.' + f for f in FORMATS)}")
    return ext


# --------------------------------------------------------------------------------------------- geometry
def equivalent_box(mass: float, inertia: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The homogeneous box with the same mass and principal moments: I1 = m(b²+c²)/12 etc., so
    a² = 6(I2+I3-I1)/m; negative squares clip at 0.

    Parameters
    ----------
    mass : float
        The body's mass.
    inertia : numpy.ndarray
        Its inertia (3, 3), body axes.

    Returns
    -------
    tuple of numpy.ndarray
        Edge lengths (a, b, c) and the box's axes (columns, body axes).
    """
    moments, axes = np.linalg.eigh(0.5 * (inertia + inertia.T))
    total = moments.sum()
    squares = 6.0 * (total - 2.0 * moments) / mass
    return np.sqrt(np.clip(squares, 0.0, None)), axes


def _number(x: Any) -> float:
    return float(x)


def body_outline(mass: float, inertia: np.ndarray, shape: dict | None) -> dict:
    """What to draw for one body, in body axes.

    Parameters
    ----------
    mass : float
        The body's mass.
    inertia : numpy.ndarray
        Its inertia (3, 3).
    shape : dict or None
        The config's shape (None: the equivalent box).

    Returns
    -------
    dict
        ``{"kind": "box", "edges": (a, b, c), "axes": 3x3}``, ``{"kind": "cylinder", "radius", "length"}``
        (axis e1) or ``{"kind": "sphere", "radius"}``.
    """
    if shape:
        kind, params = next(iter(shape.items()))
        if kind == "box":
            return {"kind": "box", "edges": np.array([_number(v) for v in params]), "axes": np.eye(3)}
        if kind == "cylinder":
            return {"kind": "cylinder", "radius": _number(params["radius"]),
                    "length": _number(params["length"])}
        if kind == "sphere":
            return {"kind": "sphere", "radius": _number(params["radius"])}
    edges, axes = equivalent_box(mass, inertia)
    return {"kind": "box", "edges": edges, "axes": axes, "equivalent": True}


_CUBE = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], dtype=float) / 2
_CUBE_EDGES = [(i, j) for i in range(8) for j in range(i + 1, 8) if np.sum(_CUBE[i] != _CUBE[j]) == 1]


def outline_points(outline: dict, n_circle: int = 48) -> tuple[np.ndarray, list[np.ndarray]]:
    """Points of the body's surface whose convex hull is the body, and its wire frame.

    Parameters
    ----------
    outline : dict
        What :func:`body_outline` returned.
    n_circle : int
        Points per circle of a cylinder or sphere.

    Returns
    -------
    tuple
        The points (body axes, from the CM) and the polylines to draw.
    """
    if outline["kind"] == "box":
        corners = (_CUBE * outline["edges"]) @ outline["axes"].T
        return corners, [corners[[i, j]] for i, j in _CUBE_EDGES]
    t = np.linspace(0.0, 2 * np.pi, n_circle + 1)
    if outline["kind"] == "cylinder":
        r, half = outline["radius"], outline["length"] / 2
        rims = [np.column_stack([np.full_like(t, x), r * np.cos(t), r * np.sin(t)]) for x in (-half, half)]
        sides = [np.array([[-half, r * c, r * s], [half, r * c, r * s]])
                 for c, s in ((1, 0), (0, 1), (-1, 0), (0, -1))]
        return np.vstack(rims), rims + sides
    r = outline["radius"]  # sphere: three great circles; the hull of their points is (nearly) the sphere
    c, s, z = r * np.cos(t), r * np.sin(t), np.zeros_like(t)
    circles = [np.column_stack(v) for v in ((c, s, z), (c, z, s), (z, c, s))]
    return np.vstack(circles), circles


def _hull_2d(points: np.ndarray) -> np.ndarray:
    """Convex hull of 2-D points (Andrew's monotone chain), counter-clockwise; degenerate input ok."""
    pts = sorted(set(map(tuple, np.round(points, 12))))
    if len(pts) <= 2:
        return np.array(pts)

    def cross(o, a, b):
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    lower: list = []
    for p in pts:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], p) <= 0:
            lower.pop()
        lower.append(p)
    upper: list = []
    for p in reversed(pts):
        while len(upper) >= 2 and cross(upper[-2], upper[-1], p) <= 0:
            upper.pop()
        upper.append(p)
    return np.array(lower[:-1] + upper[:-1])


def scene(system, rotations: np.ndarray, shapes: Sequence[dict | None] | None = None) -> dict:
    """Everything to draw for one attitude tuple, in orbit axes from the system CM: per body its hull and
    wire frame, per joint its point and free axes (unit vectors; none for a ball joint).

    Parameters
    ----------
    system : System
        The system.
    rotations : numpy.ndarray
        The attitude tuple (n, 3, 3).
    shapes : sequence of dict or None, optional
        Per body, the config's shape (drawn as it is); None: the equivalent box of its inertia.

    Returns
    -------
    dict
        ``bodies``, ``joints`` and the half-width ``extent``.
    """
    rotations = np.asarray(rotations, dtype=float)
    cms = system.cm_positions(rotations)
    shapes = list(shapes) if shapes is not None else [None] * system.n
    bodies = []
    for i, body in enumerate(system.bodies):
        outline = body_outline(body.mass, body.inertia, shapes[i])
        hull, wires = outline_points(outline)
        R = rotations[i]
        bodies.append({"name": body.name, "cm": cms[i], "outline": outline,
                       "hull": cms[i] + hull @ R.T, "wires": [cms[i] + w @ R.T for w in wires],
                       "axis1": R[:, 0]})
    joints = []
    for joint in system.joints:
        i = joint.bodies[0]
        # a hinge's axis is fixed in the first body; a universal joint's second axis in the second
        owners = joint.bodies[:len(joint.axes)]
        joints.append({"name": joint.name, "type": joint.type, "at": cms[i] + rotations[i] @ joint.points[0],
                       "axes": [rotations[k] @ np.asarray(a, float) for k, a in zip(owners, joint.axes,
                                                                                     strict=True)]})
    extent = max([np.abs(b["hull"]).max() for b in bodies] + [np.abs(j["at"]).max() for j in joints]
                 + [FIGURE_EXTENT_FLOOR])
    return {"bodies": bodies, "joints": joints, "extent": float(extent)}


# --------------------------------------------------------------------------------------------- drawing
LABEL_WIDTH, LABEL_HEIGHT = 0.35, 0.09  # the room one CM label takes, as fractions of the half-width
LABEL_STEP = 9.0  # points a label is lifted above a neighbour it would cover


def _label_lifts(placed: list[tuple[np.ndarray, list[str]]], half: float) -> list[tuple]:
    """(at, names, lift in points) per CM label: a label that would cover one already placed (to its
    right and about level) is lifted above it, so that no two labels overlap."""
    out: list[tuple] = []
    for at, names in sorted(placed, key=lambda p: (p[0][1], p[0][0])):
        lift = 0.0
        for other, _, other_lift in out:
            dx, dy = (at - other) / half
            if abs(dx) < LABEL_WIDTH and abs(dy) < LABEL_HEIGHT and lift <= other_lift:
                lift = other_lift + LABEL_STEP
        out.append((at, names, lift))
    return out


_OUT_OF_PAGE = {(0, 1): (2, +1), (0, 2): (1, -1), (1, 2): (0, +1)}  # (axis, sign) towards the viewer


def _draw_projection(ax, sc: dict, proj: tuple[int, int], half: float, *, labels: bool = True,
                     legend_names: bool = True) -> None:
    h, v = proj
    depth_axis, depth_sign = _OUT_OF_PAGE[proj]
    order = sorted(range(len(sc["bodies"])), key=lambda k: depth_sign * sc["bodies"][k]["cm"][depth_axis])
    placed: list[tuple[np.ndarray, list[str]]] = []  # CM labels, merged where CMs nearly coincide
    for z, k in enumerate(order):  # far bodies first
        b = sc["bodies"][k]
        color = COLORS[k % len(COLORS)]
        hull = _hull_2d(b["hull"][:, [h, v]])
        equivalent = bool(b["outline"].get("equivalent"))  # known by its inertia only
        if len(hull) >= 3:
            ax.fill(hull[:, 0], hull[:, 1], facecolor=color, alpha=0.2 if equivalent else 0.35,
                    edgecolor=color, linewidth=1.2, linestyle="--" if equivalent else "-", zorder=2 + z,
                    label=(f"{b['name']} (equivalent box)" if equivalent else b["name"]) if legend_names
                    else None)
        for w in b["wires"]:
            ax.plot(w[:, h], w[:, v], color=color, linewidth=0.5, alpha=0.8, zorder=2 + z,
                    linestyle=":" if equivalent else "-")
        at = b["cm"][[h, v]]
        ax.plot(*at, marker="+", color="black", markersize=7, mew=1.2, zorder=50)
        near = next((p for p in placed if np.linalg.norm(p[0] - at) < 0.08 * half), None)
        if near is None:
            placed.append((at, [b["name"]]))
        else:
            near[1].append(b["name"])
    if labels:
        for at, names_here, lift in _label_lifts(placed, half):
            ax.annotate(", ".join(names_here), tuple(at), xytext=(4, 3 + lift), textcoords="offset points",
                        fontsize=7, zorder=51)
    for j in sc["joints"]:
        ax.plot(j["at"][h], j["at"][v], "o", color="black", markersize=4, zorder=52)
        for a in j["axes"]:  # the free axis through the joint point, a fifth of the panel long
            ends = np.array([j["at"] - 0.1 * half * a, j["at"] + 0.1 * half * a])
            ax.plot(ends[:, h], ends[:, v], "-.", color="black", linewidth=1.1, zorder=53,
                    label=f"{j['type']} axis" if legend_names else None)
    ax.plot(0, 0, marker="x", color="0.35", markersize=5, zorder=40)  # the system CM
    # orbit axes, in the upper-left corner (the panel is square: equal aspect, equal limits)
    names = ("x1", "x2", "x3")
    o, arm = np.array([0.07, 0.78]), 0.14
    grey = {"color": "0.3", "fontsize": 7, "transform": ax.transAxes}
    for axis, d in ((h, (arm, 0)), (v, (0, arm))):
        ax.annotate("", xy=tuple(o + d), xytext=tuple(o), xycoords="axes fraction",
                    arrowprops={"arrowstyle": "->", "color": "0.3", "lw": 0.9})
        ax.text(*(o + 1.15 * np.array(d) + (0.0 if d[0] else -0.015, 0.0 if d[1] else -0.01)),
                names[axis], ha="left", va="center" if d[0] else "bottom", **grey)
    ax.text(*o, "⊙" if depth_sign > 0 else "⊗", ha="center", va="center", **grey)
    ax.text(o[0] + 0.02, o[1] - 0.05, f"{names[depth_axis]} {'out of' if depth_sign > 0 else 'into'} page",
            ha="left", va="center", **grey)
    # flight direction and Earth
    tv = {"fontsize": 7, "color": "darkred", "transform": ax.transAxes}
    arrow = {"arrowstyle": "-|>", "color": "darkred", "lw": 1.2}
    if h == 0:
        ax.annotate("", xy=(0.30, 0.05), xytext=(0.05, 0.05), xycoords="axes fraction", arrowprops=arrow)
        ax.text(0.05, 0.08, "flight (+x1)", **tv)
    if v == 2:
        ax.annotate("", xy=(0.95, 0.05), xytext=(0.95, 0.30), xycoords="axes fraction", arrowprops=arrow)
        ax.text(0.93, 0.33, "Earth (−x3)", ha="right", **tv)
    if depth_axis == 0:
        ax.text(0.05, 0.05, "⊙ flight (+x1, out of page)", **tv)
    if depth_axis == 2:
        ax.text(0.95, 0.05, "⊗ Earth (−x3, into page)", ha="right", **tv)
    ax.set_xlim(-half, half)
    ax.set_ylim(-half, half)
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlabel(f"{names[h]} ({LENGTH_UNIT})", fontsize=8, labelpad=1)
    ax.set_ylabel(f"{names[v]} ({LENGTH_UNIT})", fontsize=8, labelpad=1)
    ax.tick_params(labelsize=6)
    ax.grid(True, linewidth=0.3, alpha=0.5)
    ax.set_title(f"{names[h]}{names[v]}-plane", fontsize=8)


def _legend(fig, ax, system) -> None:
    """The bodies' colours, in the configuration's order (the panels draw far bodies first), then the
    joint axes, each kind once."""
    handles, names = ax.get_legend_handles_labels()
    order = {b.name: k for k, b in enumerate(system.bodies)}
    pairs = dict(sorted(zip(names, handles, strict=True),
                        key=lambda nh: order.get(nh[0].removesuffix(" (equivalent box)"), len(order))))
    fig.legend(list(pairs.values()), list(pairs), loc="outside right upper", fontsize=7, frameon=False)


def _verdict(eq) -> str:
    text = "not assessed" if eq.stability is None else eq.stability.verdict.value
    if eq.interference:
        text += "  OVERLAP: " + ", ".join("+".join(p) for p in eq.interference)
    return text


def equilibrium_title(system, eq) -> str:
    """The title of an equilibrium's figure: system, id, families and verdict.

    Parameters
    ----------
    system : System
        The system.
    eq : Equilibrium
        The equilibrium.

    Returns
    -------
    str
        One line.
    """
    return f"{system.name}  {eq.id}  [{', '.join(eq.families) or '—'}]  {_verdict(eq)}"


def save(fig, path: str | Path) -> None:
    """A figure to a file in the format its extension names, by the rules of every output
    (:func:`nbody_eq.outputs.write_output`: atomically, a device or FIFO in place).

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure.
    path : str or pathlib.Path
        The output file; its extension names the format (.png, .svg or .pdf).
    """
    import io

    from nbody_eq.outputs import write_output

    buffer = io.BytesIO()
    fig.savefig(buffer, format=output_format(path), dpi=120)
    write_output(path, buffer.getvalue())


def _key(scenes: Sequence[dict]) -> str:
    """The symbols' key for a figure's foot line."""
    equivalent = any(b["outline"].get("equivalent") for sc in scenes for b in sc["bodies"])
    return ("+ CM, • joint, × system CM" + (", -·- joint axis" if any(j["axes"] for j in scenes[0]["joints"])
                                             else "")
            + ("; dashed: equivalent box (same mass and principal moments)" if equivalent else ""))


def equilibrium_figure(system, eq, shapes: Sequence[dict | None] | None = None):
    """One equilibrium in the three projections, side by side.

    Parameters
    ----------
    system : System
        The system.
    eq : Equilibrium
        The equilibrium.
    shapes : sequence of dict or None, optional
        Per body, the config's shape (drawn as it is); None: the equivalent box of its inertia.

    Returns
    -------
    matplotlib.figure.Figure
        The figure (close it).
    """
    plt = pyplot()
    sc = scene(system, eq.rotations, shapes)
    half = 1.15 * sc["extent"]
    fig, axes = plt.subplots(1, 3, figsize=(12, 4.6), layout="constrained")
    for ax, proj in zip(axes, PROJECTIONS, strict=True):
        _draw_projection(ax, sc, proj, half, legend_names=ax is axes[0])
    fig.suptitle(equilibrium_title(system, eq), fontsize=11)
    reason = None if eq.stability is None else eq.stability.reason
    foot = "   ".join(t for t in (f"branch {eq.branch}" if eq.branch else "", str(reason or "")) if t)
    foot = textwrap.fill(foot + f"   ({_key([sc])})", 200)
    fig.supxlabel(foot, fontsize=7, color="0.3")
    _legend(fig, axes[0], system)
    return fig


def draw_equilibrium(system, eq, path: str | Path, shapes: Sequence[dict | None] | None = None) -> None:
    """One equilibrium in the three projections, side by side, to a file.

    Parameters
    ----------
    system : System
        The system.
    eq : Equilibrium
        The equilibrium.
    path : str or pathlib.Path
        The output file; its extension names the format (.png, .svg or .pdf).
    shapes : sequence of dict or None, optional
        Per body, the config's shape (drawn as it is); None: the equivalent box of its inertia.
    """
    output_format(path)
    fig = equilibrium_figure(system, eq, shapes)
    try:
        save(fig, path)
    finally:
        pyplot().close(fig)


def draw_gallery(system, equilibria: Sequence, path: str | Path,
                 shapes: Sequence[dict | None] | None = None, *, title: str = "stable equilibria",
                 cap: int = GALLERY_CAP) -> int:
    """One row of three projections per equilibrium, to a file.

    Parameters
    ----------
    system : System
        The system.
    equilibria : sequence of Equilibrium
        Those to draw.
    path : str or pathlib.Path
        The output file; its extension names the format (.png, .svg or .pdf).
    shapes : sequence of dict or None, optional
        Per body, the config's shape (drawn as it is); None: the equivalent box of its inertia.
    title : str
        The figure's title.
    cap : int
        The most drawn (default GALLERY_CAP).

    Returns
    -------
    int
        How many were drawn.
    """
    output_format(path)
    plt = pyplot()
    shown = list(equilibria)[:cap]
    if not shown:
        fig = plt.figure(figsize=(6, 2))
        fig.text(0.5, 0.5, f"{system.name}: no {title}", ha="center", va="center", fontsize=12)
        try:
            save(fig, path)
        finally:
            plt.close(fig)
        return 0
    scenes = [scene(system, eq.rotations, shapes) for eq in shown]
    half = 1.15 * max(sc["extent"] for sc in scenes)  # one scale for the whole gallery
    fig = plt.figure(figsize=(11, 3.6 * len(shown) + 0.5), layout="constrained")
    rows = fig.subfigures(len(shown), 1, squeeze=False)[:, 0]
    for k, (sub, eq, sc) in enumerate(zip(rows, shown, scenes, strict=True)):
        axes = sub.subplots(1, 3)
        for col, (ax, proj) in enumerate(zip(axes, PROJECTIONS, strict=True)):
            _draw_projection(ax, sc, proj, half, legend_names=k == 0 and col == 0)
        sub.suptitle(f"{eq.id}  [{', '.join(eq.families) or '—'}]  {_verdict(eq)}", fontsize=9,
                     fontweight="bold")
    noun = title if len(equilibria) != 1 else title.replace("equilibria", "equilibrium")
    heading = f"{system.name}: {len(equilibria)} {noun}"
    if len(equilibria) > len(shown):
        heading += f" (first {len(shown)} shown)"
    fig.suptitle(heading, fontsize=12)
    fig.supxlabel(_key(scenes), fontsize=7, color="0.3")
    _legend(fig, rows[0].axes[0], system)
    try:
        save(fig, path)
    finally:
        plt.close(fig)
    return len(shown)


# --------------------------------------------------------------------------------------------- shell
def draw_shell(data: dict, path: str | Path, *, quantity: str = "v", title: str = "") -> None:
    """:func:`shell_figure` to a file.

    Parameters
    ----------
    data : dict
        ``nbody_eq.shell.report.plot_data``.
    path : str or pathlib.Path
        The output file; its extension names the format (.png, .svg or .pdf).
    quantity : str
        ``"v"`` or ``"omega"``.
    title : str
        The figure's title.
    """
    output_format(path)
    fig = shell_figure(data, quantity=quantity, title=title)
    try:
        save(fig, path)
    finally:
        pyplot().close(fig)


def shell_figure(data: dict, *, quantity: str = "v", title: str = ""):
    """The shell's v(r) (``quantity="v"``) or ω(r) (``"omega"``): the densely sampled curve (labelled
    frictionless, or rolling), the friction band [v_min, v_max] shaded where there is one (an unbounded
    upper edge to the top of the axes), the contact-point speed of a finite ball (dashed), the table's
    rows as markers, r_min/r_max as vertical lines, an inversion's target as a horizontal line (a target
    of the other quantity as the curve it means here, v = ω r_m) and its allowed radius intervals along
    the axis.

    Parameters
    ----------
    data : dict
        ``nbody_eq.shell.report.plot_data``.
    quantity : str
        ``"v"`` or ``"omega"``.
    title : str
        The figure's title.

    Returns
    -------
    matplotlib.figure.Figure
        The figure (close it).
    """
    plt = pyplot()
    curve, points = data["curve"], data.get("points", [])
    lo_key, hi_key = f"{quantity}_min", f"{quantity}_max"
    symbol = {"v": "v", "omega": "ω"}[quantity]
    unit = {"v": "m/s", "omega": "rad/s"}[quantity]
    what = "rolling without slipping" if data.get("motion") == "rolling" else "frictionless"
    target = data.get("target")
    target_y = None
    if target is not None and target[0] == quantity:
        target_y = target[1]
    groups: dict[tuple, list[dict]] = {}
    for row in curve:
        groups.setdefault((row.get("mode"), row.get("mu")), []).append(row)
    # the y range: the rows, the target and most of the curve (a curve rising without bound near a rim
    # or a limit would otherwise squash everything else)
    shown = [row[quantity] for row in points] + ([target_y] if target_y is not None else [])
    values = [row[k] for row in curve for k in (quantity, hi_key) if row.get(k) is not None]
    if values:
        shown.append(float(np.quantile(values, 0.9)))
    top = 1.15 * max(shown) if shown else 1.0
    fig, ax = plt.subplots(figsize=(7.5, 4.8), layout="constrained")
    for k, ((mode, mu), group) in enumerate(groups.items()):
        group = sorted(group, key=lambda row: row["r"])
        color = COLORS[k % len(COLORS)]
        r = np.array([row["r"] for row in group])
        y = np.array([row[quantity] for row in group])
        regime = "" if mode in (None, "frictionless") else f"; band: {mode}, μ = {mu:g}"
        label = f"{symbol} ({what}{', ball centre' if data.get('finite_ball') and quantity == 'v' else ''})"
        if len(groups) > 1:
            label += regime
        ax.plot(r, y, "-", color=color, linewidth=1.5, label=label)
        if quantity == "v" and data.get("finite_ball") and "v_contact" in group[0]:
            ax.plot(r, [row["v_contact"] for row in group], "--", color=color, linewidth=1,
                    label=f"v_contact ({what}, contact point)")
        if mode not in (None, "frictionless") and lo_key in group[0]:
            lo = np.array([row[lo_key] for row in group], dtype=float)
            hi = np.array([top * 10 if row[hi_key] is None else row[hi_key] for row in group], dtype=float)
            ax.fill_between(r, lo, hi, color=color, alpha=0.2, linewidth=0,
                            label=f"friction band [{symbol}_min, {symbol}_max] ({mode}, μ = {mu:g})")
            if any(row[hi_key] is None for row in group):
                ax.text(0.02, 0.97, f"{hi_key} unbounded where the band reaches the top", fontsize=7,
                        transform=ax.transAxes, va="top", color="0.3")
    if points:
        ax.plot([row["r"] for row in points], [row[quantity] for row in points], "o", color="black",
                markersize=3.5, label="table rows", zorder=5)
    r_lo, r_hi = (min(row["r"] for row in curve), max(row["r"] for row in curve)) if curve else (0, 0)
    outside = []
    for name, x in data.get("limits", []):
        if not r_lo <= x <= r_hi:
            outside.append(f"{name} = {x:.4g} m")
            continue
        ax.axvline(x, color="0.35", linestyle=":", linewidth=1)
        ax.text(x, 0.02, f" {name} = {x:.4g} m", rotation=90, fontsize=7, va="bottom",
                transform=ax.get_xaxis_transform(), color="0.25")
    if outside:
        ax.text(0.98, 0.03, "outside the plot: " + ", ".join(outside), fontsize=7, ha="right",
                transform=ax.transAxes, color="0.25")
    if target_y is not None:
        ax.axhline(target_y, color="tab:red", linewidth=1, linestyle="-.",
                   label=f"target {symbol} = {target_y:.4g} {unit}")
    elif target is not None and groups:  # a target rate of the other quantity, as this one: v = ω r_m
        kind, value = target
        first = sorted(next(iter(groups.values())), key=lambda row: row["r"])
        rows = [row for row in first if row.get(kind)]
        other = {"v": ("v", "m/s"), "omega": ("ω", "rad/s")}[kind]
        ax.plot([row["r"] for row in rows], [value * row[quantity] / row[kind] for row in rows], "-.",
                color="tab:red", linewidth=1,
                label=f"target {other[0]} = {value:.4g} {other[1]} (v = ω r_m)")
    for i, (a, b) in enumerate(data.get("intervals", [])):
        right = b if np.isfinite(b) else ax.get_xlim()[1]
        ax.axvspan(a, right, ymin=0, ymax=0.03, color="tab:green", alpha=0.7,
                   label="allowed r for the target" if i == 0 else None)
    ax.set_ylim(0, top)
    ax.set_xlabel("r (m), distance of the contact point from the axis")
    ax.set_ylabel(f"{symbol} ({unit})")
    ax.grid(True, linewidth=0.3, alpha=0.5)
    ax.legend(fontsize=7.5)
    if title:
        ax.set_title(title, fontsize=9)
    return fig
