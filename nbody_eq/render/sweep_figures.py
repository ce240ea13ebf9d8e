"""Pictures of a sweep (``nbody-eq sweep --plot``; needs ``nbody-eq[plot]``):

- one parameter: the bifurcation diagram — every branch's coordinate against the parameter, coloured
  by verdict, the events as vertical lines (folds/pitchforks solid, stability changes dashed), and
  below it the number of equilibria in all and the number of stable ones per sample;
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


def draw_sweep(result, path: str | Path) -> None:
    """The sweep's figure to ``path`` (.png, .svg or .pdf)."""
    output_format(path)
    if len(result.sweep.params) == 1:
        fig = _diagram(result)
    else:
        fig = _map(result)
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
    fig, (ax, cx) = plt.subplots(2, 1, figsize=(9, 7.5), sharex=True, height_ratios=(3, 1.2))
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
    ax.legend(handles=handles, loc="best", fontsize=8, framealpha=0.85)
    xs = [s.values[0] for s in result.samples]
    total = [s.counts.total if s.counts else np.nan for s in result.samples]
    stable = [s.counts.verdict("stable") if s.counts else np.nan for s in result.samples]
    cx.step(xs, total, where="mid", color="k", label="equilibria")
    cx2 = cx.twinx()
    cx2.step(xs, stable, where="mid", color="tab:green", label="stable")
    cx2.set_ylabel("stable", color="tab:green")
    cx.set_ylabel("equilibria")
    failed = [s.values[0] for s in result.samples if not s.ok]
    if failed:
        cx.plot(failed, [0] * len(failed), "rx", label="failed")
    cx.set_xlabel(param.address)
    if param.log:
        cx.set_xscale("log")
    fig.tight_layout()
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
        ax.set_xlabel(p1.address)
        ax.set_ylabel(p2.address)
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
