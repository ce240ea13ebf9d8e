"""Issue 23, items 4, 6 and 8: compact JSON and tables that fit the terminal, honest small words in the
verdicts and the interference column, and pictures with units, equivalent boxes, joint axes, labels
apart, counts stepping at the located events and the shell's target rate."""

import json
import re
from functools import cache
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
from click.testing import CliRunner

from nbody_eq.cli import main
from nbody_eq.config import load_config
from nbody_eq.equilibria.enumerate import solve_system
from nbody_eq.model import System
from nbody_eq.render import documents, tables

CONFIGS = Path(__file__).resolve().parent.parent / "configs"
PROSE = ("note:", "continuum:", "diagnostic:")  # lines of words, not of a table


def run(*args, env=None):
    return CliRunner().invoke(main, [str(a) for a in args], env=env)


@cache
def solved(name: str, families: tuple[str, ...] | None = None):
    system = System.from_config(load_config(CONFIGS / f"{name}.yaml"))
    return system, solve_system(system, families=families)


def shapes_of(system) -> list:
    """The bodies' shapes as the plot command passes them (None: known by the inertia only)."""
    return [b.shape for b in system.config.bodies]


def table_lines(text: str) -> list[str]:
    """The lines of a solve table below its headline, without the prose lines at its end."""
    return [line for line in text.splitlines()[1:] if not line.startswith(PROSE)]


# ------------------------------------------------------------------------------------------ item 4
def test_item4_json_writes_each_matrix_and_vector_on_one_line():
    doc = documents.solve_dict(solved("single-box")[1])
    text = documents.dumps(doc)
    assert json.loads(text) == json.loads(json.dumps(doc))  # the same document, valid JSON
    lines = text.splitlines()
    # every body's rotation matrix, and every vector, is on one line: no line holds a lone number
    assert not [line for line in lines if re.fullmatch(r"\s*-?[\d.e+-]+,?", line)]
    for eq in doc["equilibria"]:
        for R in eq["rotations"]:
            assert any(json.dumps(R) in line for line in lines)
        assert any(json.dumps(eq["stability"]["principal_moments"]) in line for line in lines)
    assert len(text) < 0.8 * len(json.dumps(doc, indent=2, ensure_ascii=False))  # 0.67 for 144 equilibria
    assert max(map(len, lines)) <= documents.JSON_WIDTH + 40  # no document on one endless line


def test_item4_solve_json_file_is_the_compact_document(tmp_path):
    out = tmp_path / "eq.json"
    r = run("solve", CONFIGS / "single-box.yaml", "--format", "json", "-o", out, "-q")
    assert r.exit_code == 0, r.output
    text = out.read_text()
    doc = json.loads(text)
    assert doc["schema"] == documents.SOLVE_SCHEMA and text == documents.dumps(doc)
    assert all(json.dumps(e["rotations"][0]) in text  # a matrix, one line (in its row: solve/5's table)
               for e in documents.unpack(doc)["equilibria"])


@pytest.mark.slow
def test_item4_table_fits_the_width_and_wide_prints_everything():
    _, result = solved("hinged-panels")
    doc = documents.solve_dict(result)
    wide = tables.solve_table(doc)
    assert max(map(len, table_lines(wide))) > 200  # the layout of before: one line per body
    for width in (110, tables.PIPE_WIDTH):
        fitted = tables.solve_table(doc, width=width)
        assert max(map(len, table_lines(fitted))) <= width
        assert re.findall(r"\bE\d{4}\b", fitted) == re.findall(r"\bE\d{4}\b", wide)  # every row kept
        for name in doc["system"]["bodies"]:  # every body's attitude still shown for every row
            assert fitted.count(f"{name}:") >= len(doc["equilibria"])
    assert tables.solve_table(doc, width=None) == wide


@pytest.mark.slow
def test_item4_cli_fits_columns_and_wide_does_not(tmp_path):
    narrow = run("solve", CONFIGS / "hinged-panels.yaml", "-q", env={"COLUMNS": "110"})
    wide = run("solve", CONFIGS / "hinged-panels.yaml", "-q", "--wide", env={"COLUMNS": "110"})
    assert narrow.exit_code == wide.exit_code == 1  # incomplete: 3-D not searched by default
    assert max(map(len, table_lines(narrow.stdout))) <= 110 < max(map(len, table_lines(wide.stdout)))
    run("solve", CONFIGS / "hinged-panels.yaml", "-q", "-o", tmp_path / "t.txt")
    assert max(map(len, table_lines((tmp_path / "t.txt").read_text()))) <= tables.PIPE_WIDTH


def test_item4_attitude_text_wraps_one_axis_per_line():
    c, s = np.cos(0.3), np.sin(0.3)
    R = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    one = tables.attitude_text(R, name="bus")
    wrapped = tables.attitude_text(R, name="bus", sep="\n", digits=2)
    assert one == f"bus: e1=({c:+.4f},{s:+.4f},+0.0000) e2=({-s:+.4f},{c:+.4f},+0.0000) e3+x3"
    assert wrapped.splitlines() == ["bus:", f"e1=({c:+.2f},{s:+.2f},+0.00)", f"e2=({-s:+.2f},{c:+.2f},+0.00)",
                                    "e3+x3"]
    assert tables.attitude_text(np.eye(3), name="bus", sep="\n") == "bus: e1+x1 e2+x2 e3+x3"


# ------------------------------------------------------------------------------------------ item 6
def test_item6_interference_is_na_with_fewer_than_two_shaped_bodies():
    system, result = solved("single-box")  # one body with a shape: no pair to judge
    assert sum(b.shape is not None for b in system.bodies) == 1
    assert all(e.interference is None for e in result.equilibria)
    doc = documents.solve_dict(result)
    assert all(e["interference"] is None for e in doc["equilibria"])  # null: not judged (docs/schema.md)
    text = tables.solve_table(doc)
    assert "interference" not in text and " none " not in text
    _, pair = solved("paper-3.3", ("planar-x1x2",))  # two shaped bodies: judged, 'none' is a finding
    assert all(e.interference is not None for e in pair.equilibria)
    assert "none" in tables.solve_table(documents.solve_dict(pair))


def test_item6_free_spin_reasons_count_the_printed_negative_eigenvalues():
    _, result = solved("dumbbell", ("planar-x1x3",))
    spun = [e.stability for e in result.equilibria if e.stability.removed_spins]
    assert spun
    counted = 0
    for st in spun:
        said = re.match(r"(\d+) negative gamma eigenvalues?\b", st.reason or "")
        if said:
            assert int(said.group(1)) == st.negative_modes, st.reason
            counted += 1
        if "odd number" in (st.reason or ""):  # the parity that is not the printed count's is named
            assert said and ("Routh" in st.reason or st.negative_modes % 2 == 1), st.reason
    even_odd = [st for st in spun if "odd number" in st.reason and st.negative_modes % 2 == 0]
    assert even_odd and all("reduced (Routh) stiffness" in st.reason for st in even_odd)  # E0067's case
    assert counted == sum(st.negative_modes > 0 for st in spun)


def test_item6_plain_odd_reason_states_its_count():
    _, result = solved("paper-3.3", ("planar-x1x2",))
    odd = [e.stability for e in result.equilibria if "odd number" in (e.stability.reason or "")]
    assert odd
    for st in odd:
        assert st.negative_modes % 2 == 1 and st.reason.startswith(f"{st.negative_modes} negative gamma")


# ------------------------------------------------------------------------------------------ item 8
@pytest.fixture
def figures():
    pytest.importorskip("matplotlib")
    from nbody_eq.render import figures as f

    yield f
    f.pyplot().close("all")


def legend_texts(fig) -> list[str]:
    return [t.get_text() for leg in fig.legends + [a.get_legend() for a in fig.axes if a.get_legend()]
            for t in leg.get_texts()]


def test_item8_axes_in_metres_and_inertia_bodies_as_equivalent_boxes(figures):
    system, result = solved("single-lagrange")  # a body known by its inertia only
    fig = figures.equilibrium_figure(system, result.equilibria[0], shapes_of(system))
    panels = [ax for ax in fig.axes if ax.get_xlabel()]
    assert len(panels) == 3
    assert all(ax.get_xlabel().endswith("(m)") and ax.get_ylabel().endswith("(m)") for ax in panels)
    name = system.bodies[0].name
    assert f"{name} (equivalent box)" in legend_texts(fig)
    assert "equivalent box" in fig._supxlabel.get_text()


def test_item8_shaped_bodies_are_not_called_equivalent(figures):
    system, result = solved("single-box")
    fig = figures.equilibrium_figure(system, result.equilibria[0], shapes_of(system))
    assert legend_texts(fig) == ["bus"]


def test_item8_hinge_and_universal_axes_are_drawn(figures):
    system, result = solved("hinged-panels", ("planar-x1x2",))
    eq = result.equilibria[0]
    fig = figures.equilibrium_figure(system, eq, shapes_of(system))
    assert {"hinge axis", "universal axis"} <= set(legend_texts(fig))
    sc = figures.scene(system, eq.rotations)
    for joint, drawn in zip(system.joints, sc["joints"], strict=True):
        assert len(drawn["axes"]) == len(joint.axes)
        for k, (a, owner) in enumerate(zip(joint.axes, joint.bodies, strict=False)):
            assert np.allclose(drawn["axes"][k], eq.rotations[owner] @ a)
    # in the x1x2 panel the hinge axis is a dash-dot segment through the hinge point along R a
    hinge = next(j for j in sc["joints"] if j["type"] == "hinge")
    ax = fig.axes[0]
    segs = [ln for ln in ax.get_lines() if ln.get_linestyle() == "-." and len(ln.get_xdata()) == 2]
    mids = [np.mean(np.column_stack([ln.get_xdata(), ln.get_ydata()]), axis=0) for ln in segs]
    assert any(np.allclose(m, hinge["at"][[0, 1]]) for m in mids)


@pytest.mark.slow
def test_item8_cm_labels_do_not_overlap(figures):
    half = 1.0
    placed = [(np.array([0.0, 0.0]), ["bus"]), (np.array([0.12, 0.01]), ["panel1"]),
              (np.array([0.2, -0.01]), ["panel2"]), (np.array([0.9, 0.0]), ["far"])]
    lifts = {names[0]: lift for _, names, lift in figures._label_lifts(placed, half)}
    assert len({lifts["bus"], lifts["panel1"], lifts["panel2"]}) == 3  # three close labels: three heights
    assert lifts["far"] == 0.0  # a label with room stays where it was
    # drawn: no two CM labels' boxes intersect
    system, result = solved("hinged-panels", ("planar-x1x2",))
    fig = figures.equilibrium_figure(system, result.equilibria[0], shapes_of(system))
    fig.canvas.draw()
    names = {b.name for b in system.bodies}
    for ax in fig.axes:
        boxes = [t.get_window_extent() for t in ax.texts
                 if t.get_text() and set(t.get_text().split(", ")) <= names]
        for i, a in enumerate(boxes):
            assert not any(a.overlaps(b) for b in boxes[i + 1:])


def _fake_sweep(events):
    from nbody_eq.sweep.records import Counts

    param = SimpleNamespace(address="joints.j1.points[0][1]", field="joints[0].points[0][1]", log=False)
    xs, totals, stables = [0.0, 1.0, 2.0, 3.0], [4, 6, 6, 8], [1, 1, 2, 2]
    samples = [SimpleNamespace(values=(x,), index=k, ok=True, counts=Counts.of(t, {}, {"stable": st}),
                               points=(SimpleNamespace(branch="a", value=10.0 * x, verdict="stable"),
                                       SimpleNamespace(branch="b", value=-5.0 * x, verdict="unstable")))
               for k, (x, t, st) in enumerate(zip(xs, totals, stables, strict=True))]
    sweep = SimpleNamespace(params=[param], system={"name": "fake", "bodies": ["bus"]},
                            problem=SimpleNamespace(coordinate="tilt:bus"))
    return SimpleNamespace(sweep=sweep, samples=samples, events=events)


def test_item8_sweep_counts_step_at_the_located_events(figures):
    from nbody_eq.render import sweep_figures
    from nbody_eq.sweep.records import Counts

    fold = SimpleNamespace(kind="fold", parameter=0.3, between=(0, 1), above=Counts.of(6, {}, {"stable": 1}))
    turn = SimpleNamespace(kind="stability", parameter=1.8, between=(1, 2), above=Counts.of(6, {}, {"stable": 2}))
    result = _fake_sweep([fold, turn])
    x, y = sweep_figures.count_steps([s.values[0] for s in result.samples],
                                     [s.counts.total for s in result.samples], result.events, lambda c: c.total)
    # 4 up to the fold at 0.3 (not the midpoint 0.5), 6 from there; no event in (2, 3): midpoint 2.5
    assert [v for u, v in zip(x, y, strict=True) if u < 0.3] == [4] and y[x.index(0.3)] == 6
    assert 0.5 not in x and 2.5 in x and y[x.index(2.5)] == 8
    xl, _ = sweep_figures.count_steps([1.0, 4.0], [1, 2], [], lambda c: c.total, log=True)
    assert xl == [1.0, 2.0, 4.0]  # a log parameter's gap: its geometric middle
    fig = sweep_figures.sweep_figure(result)
    ax, cx = fig.axes[0], fig.axes[1]
    steps = [ln for a in fig.axes[1:] for ln in a.get_lines() if ln.get_drawstyle() == "steps-post"]
    assert len(steps) == 2
    assert 0.3 in list(steps[0].get_xdata()) and 1.8 in list(steps[1].get_xdata())
    assert cx.get_xlabel() == "joints.j1.points[0][1] (m)"
    fig.canvas.draw()
    legend = ax.get_legend().get_window_extent()
    assert legend.x0 >= ax.get_window_extent().x1  # beside the curves, not over them


def test_item8_parameter_labels_carry_units():
    from nbody_eq.render.sweep_figures import parameter_label

    def label(address, field):
        return parameter_label(SimpleNamespace(address=address, field=field))

    assert label("bodies.tip.mass", "bodies[2].mass") == "bodies.tip.mass (kg)"
    assert label("joints.h.stiffness", "joints[0].stiffness") == "joints.h.stiffness (N·m/rad)"
    assert label("bodies.bus.inertia[1]", "bodies[0].inertia[1]") == "bodies.bus.inertia[1] (kg·m²)"
    assert label("orbit.period", "orbit.period") == "orbit.period (s)"


def test_item8_shell_plot_of_v_shows_an_omega_target(figures):
    r = np.linspace(0.05, 0.45, 30)
    omega = np.sqrt(9.81 / 0.5) * np.ones_like(r) * (1 + r)
    curve = [{"r": float(a), "v": float(w * a), "omega": float(w)} for a, w in zip(r, omega, strict=True)]
    data = {"curve": curve, "points": [], "limits": [], "target": ("omega", 5.0), "intervals": [],
            "motion": "carried", "finite_ball": False}
    fig = figures.shell_figure(data, quantity="v")
    ax = fig.axes[0]
    target = [ln for ln in ax.get_lines() if ln.get_label().startswith("target ω = 5 rad/s")]
    assert len(target) == 1
    assert np.allclose(target[0].get_ydata(), 5.0 * r)  # v = ω r_m at the target rate
    same = figures.shell_figure(data, quantity="omega")  # on its own axis: the horizontal line
    assert any(ln.get_label().startswith("target ω = 5 rad/s") and np.allclose(ln.get_ydata(), 5.0)
               for ln in same.axes[0].get_lines())
