"""Pictures of a sweep (``nbody-eq sweep --plot``; needs ``nbody-eq[plot]``):

- one parameter: the bifurcation diagram — every branch's coordinate against the parameter, coloured
  by verdict, the events as vertical lines (folds/pitchforks solid, stability changes dashed), and
  below it the number of equilibria in all and the number of stable ones, stepping at the located
  events (at the middle of a gap only where a change has no located event); the legend beside the
  curves; the parameter axis labelled with the field's unit;
- two parameters: the map of the number of stable equilibria (failed samples hatched), beside the map
  of the number of equilibria in all.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from nbody_eq.render.figures import output_format, pyplot, save

VERDICT_COLORS = {
    "stable": "tab:green",
    "gyroscopic": "tab:orange",
    "unstable": "0.55",
    "undetermined": "tab:purple",
}
EVENT_STYLES = {
    "fold": ("tab:red", "-"),
    "pitchfork": ("tab:blue", "-"),
    "bifurcation": ("tab:brown", "-"),
    "stability": ("tab:green", "--"),
}


# the unit of a swept field, by the last name in its address (the config's units: docs/config.md)
FIELD_UNITS = (("inertia", "kg·m²"), ("mass", "kg"), ("points", "m"), ("box", "m"), ("radius", "m"),
               ("length", "m"), ("stiffness", "N·m/rad"), ("damping", "N·m·s/rad"), ("mean_motion", "rad/s"),
               ("period", "s"), ("mu", "m³/s²"))


def parameter_label(param) -> str:
    """The axis label of a swept parameter: its address and, where the field has one, its unit.

    Parameters
    ----------
    param : Parameter
        The parameter.

    Returns
    -------
    str
        The label.
    """
    names = [n for n in param.field.replace("]", "").replace("[", ".").split(".") if not n.isdigit()]
    unit = next((u for key, u in FIELD_UNITS if names and names[-1] == key), None)
    return param.address + (f" ({unit})" if unit else "")


def count_steps(xs, counts, events, of, *, log: bool = False) -> tuple[list[float], list[float]]:
    """A step line (``where="post"``) of ``counts`` per sample that changes at the located events between
    neighbouring samples, ``of(event.above)`` after each; at the middle of a gap (the geometric one for a
    ``log`` parameter) only where the count changes with no event located in it.

    Parameters
    ----------
    xs : sequence of float
        The samples' parameter values.
    counts : sequence of float
        The count at each sample.
    events : sequence of Event
        The located events.
    of : callable
        The count of an event's ``above`` counts.
    log : bool
        Whether the parameter is swept logarithmically.

    Returns
    -------
    tuple of list of float
        (x, y) of the step line.
    """
    x, y = [xs[0]], [counts[0]]
    for k in range(len(xs) - 1):
        a, b = xs[k], xs[k + 1]
        inside = sorted((e for e in events if min(e.between) == k), key=lambda e: (e.parameter - a) * (b - a))
        for e in inside:
            x.append(e.parameter)
            y.append(of(e.above))
        if not inside and counts[k + 1] != counts[k]:
            x.append(float(np.sqrt(a * b)) if log else 0.5 * (a + b))
            y.append(counts[k + 1])
        x.append(b)
        y.append(counts[k + 1])
    return x, y


def sweep_figure(result):
    """The sweep's figure: the diagram for one parameter, the maps for two.

    Parameters
    ----------
    result : SweepResult
        The sweep's result.

    Returns
    -------
    matplotlib.figure.Figure
        The figure (close it).
    """
    return _diagram(result) if len(result.sweep.params) == 1 else _map(result)


def draw_sweep(result, path: str | Path) -> None:
    """The sweep's figure (:func:`sweep_figure`) to a file.

    Parameters
    ----------
    result : SweepResult
        The sweep's result.
    path : str or pathlib.Path
        The output file (.png, .svg or .pdf).
    """
    output_format(path)
    fig = sweep_figure(result)
    try:
        save(fig, path)
    finally:
        pyplot().close(fig)


def _title(result) -> str:
    return f"{result.sweep.system['name']}: " + ", ".join(p.address for p in result.sweep.params)


def _diagram(result):
    from matplotlib.collections import LineCollection
    from matplotlib.lines import Line2D

    plt = pyplot()
    fig, (ax, cx) = plt.subplots(2, 1, figsize=(10.5, 7.5), sharex=True, height_ratios=(3, 1.2),
                                 layout="constrained")
    param = result.sweep.params[0]
    branches: dict[str, list] = {}
    for s in result.samples:
        for p in s.points or ():
            branches.setdefault(p.branch, []).append((s.values[0], p.value, p.verdict, s.index))
    segments = {v: [] for v in VERDICT_COLORS}
    dots = {v: ([], []) for v in VERDICT_COLORS}
    for pts in branches.values():
        for (x0, y0, v0, k0), (x1, y1, _, k1) in zip(pts, pts[1:], strict=False):
            if k1 == k0 + 1 and np.isfinite(y0) and np.isfinite(y1):
                segments[v0].append([(x0, y0), (x1, y1)])
        for x, y, v, _ in pts:
            dots[v][0].append(x)
            dots[v][1].append(y)
    for v, segs in segments.items():
        if segs:
            ax.add_collection(
                LineCollection(
                    segs,
                    colors=VERDICT_COLORS[v],
                    linewidths=1.6 if v == "stable" else 0.8,
                    zorder=3 if v == "stable" else 2,
                )
            )
        if dots[v][0]:
            ax.scatter(
                dots[v][0],
                dots[v][1],
                s=6 if v == "stable" else 2,
                color=VERDICT_COLORS[v],
                zorder=3 if v == "stable" else 2,
            )
    for e in result.events:
        color, style = EVENT_STYLES.get(e.kind, ("k", ":"))
        for a in (ax, cx):
            a.axvline(e.parameter, color=color, linestyle=style, linewidth=0.9, alpha=0.8)
    coord = result.sweep.problem.coordinate or f"tilt:{result.sweep.system['bodies'][0]}"
    ax.set_ylabel(f"{coord}" + (" (deg)" if not coord.startswith("R:") else ""))
    ax.autoscale_view()
    ax.set_title(_title(result))
    handles = [Line2D([], [], color=c, lw=2, label=v) for v, c in VERDICT_COLORS.items() if dots[v][0]]
    handles += [
        Line2D([], [], color=EVENT_STYLES[k][0], ls=EVENT_STYLES[k][1], label=k)
        for k in EVENT_STYLES
        if any(e.kind == k for e in result.events)
    ]
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0, fontsize=8,
              frameon=False)  # beside the curves, never over them
    xs = [s.values[0] for s in result.samples]
    total = [s.counts.total if s.counts else np.nan for s in result.samples]
    stable = [s.counts.verdict("stable") if s.counts else np.nan for s in result.samples]
    cx.step(*count_steps(xs, total, result.events, lambda c: c.total, log=param.log), where="post",
            color="k", label="equilibria")
    cx2 = cx.twinx()
    cx2.step(*count_steps(xs, stable, result.events, lambda c: c.verdict("stable"), log=param.log),
             where="post", color="tab:green", label="stable")
    cx2.set_ylabel("stable", color="tab:green")
    cx.set_ylabel("equilibria")
    failed = [s.values[0] for s in result.samples if not s.ok]
    if failed:
        cx.plot(failed, [0] * len(failed), "rx", label="failed")
    cx.set_xlabel(parameter_label(param))
    if param.log:
        cx.set_xscale("log")
    return fig


def _map(result):
    plt = pyplot()
    p1, p2 = result.sweep.params
    shape = (p2.count, p1.count)
    stable = np.full(shape, np.nan)
    total = np.full(shape, np.nan)
    for s in result.samples:
        i, j = s.grid
        if s.counts is not None and s.ok:
            stable[j, i] = s.counts.verdict("stable")
            total[j, i] = s.counts.total
    fig, axes = plt.subplots(1, 2, figsize=(12, 5))
    for ax, data, label, cmap in (
        (axes[0], stable, "stable equilibria", "viridis"),
        (axes[1], total, "equilibria", "cividis"),
    ):
        x, y = _edges(p1), _edges(p2)
        mesh = ax.pcolormesh(
            x, y, np.ma.masked_invalid(data), cmap=plt.get_cmap(cmap, _levels(data)), shading="flat"
        )
        bad = np.isnan(data)
        if bad.any():
            ax.pcolormesh(
                x, y, np.ma.masked_where(~bad, np.ones(shape)), hatch="xx", alpha=0.0, shading="flat"
            )
        from matplotlib.ticker import MaxNLocator

        bar = fig.colorbar(mesh, ax=ax, label=label)
        bar.locator = MaxNLocator(integer=True)
        bar.update_ticks()
        if shape[0] * shape[1] <= 400:
            xc, yc = p1.values, p2.values
            lo, hi = (
                np.nanmin(data) if np.isfinite(data).any() else 0,
                np.nanmax(data) if np.isfinite(data).any() else 1,
            )
            for j in range(shape[0]):
                for i in range(shape[1]):
                    if np.isfinite(data[j, i]):
                        bright = hi > lo and (data[j, i] - lo) / (hi - lo) > 0.6
                        ax.text(
                            xc[i],
                            yc[j],
                            f"{int(data[j, i])}",
                            ha="center",
                            va="center",
                            fontsize=7,
                            color="k" if bright else "w",
                        )
        ax.set_xlabel(parameter_label(p1))
        ax.set_ylabel(parameter_label(p2))
        if p1.log:
            ax.set_xscale("log")
        if p2.log:
            ax.set_yscale("log")
        ax.set_title(label)
    fig.suptitle(_title(result))
    fig.tight_layout()
    return fig


def _levels(data: np.ndarray) -> int:
    finite = data[np.isfinite(data)]
    return max(2, min(20, int(finite.max() - finite.min()) + 1)) if finite.size else 2


def _edges(p) -> np.ndarray:
    """Cell edges around the sample values (geometric midpoints for log spacing)."""
    v = p.values
    if len(v) == 1:
        return np.array([v[0] - 0.5, v[0] + 0.5]) if not p.log else np.array([v[0] / 1.5, v[0] * 1.5])
    if p.log:
        mid = np.sqrt(v[1:] * v[:-1])
        return np.concatenate([[v[0] ** 2 / mid[0]], mid, [v[-1] ** 2 / mid[-1]]])
    mid = 0.5 * (v[1:] + v[:-1])
    return np.concatenate([[2 * v[0] - mid[0]], mid, [2 * v[-1] - mid[-1]]])
