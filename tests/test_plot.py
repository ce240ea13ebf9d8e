"""Pictures: `nbody-eq plot` (an equilibrium in three projections, the stable gallery) and
`nbody-eq shell --plot`; geometry of the drawn boxes; a clear message without matplotlib."""

from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from nbody_eq.cli.plot import plot
from nbody_eq.cli.shell import shell
from nbody_eq.config import load_config, parse_yaml
from nbody_eq.equilibria.enumerate import solve_system
from nbody_eq.model import System
from nbody_eq.render import figures as draw

pytest.importorskip("matplotlib")
import matplotlib.image as mpimg  # noqa: E402

CONFIGS = Path(__file__).resolve().parent.parent / "configs"
PAPER_36 = str(CONFIGS / "paper-3.6.yaml")
SPHERE = ["--surface", "sphere", "--shell-radius", "0.5", "--r-range", "0.05:0.45:30"]
FRICTION = ["--ball-radius", "0.01", "--mu-static", "0.4", "--rolling-resistance", "0.0005"]


def run(command, *args):
    return CliRunner().invoke(command, [str(a) for a in args])


def image_stats(path):
    img = mpimg.imread(path)
    assert img.ndim == 3 and img.shape[2] in (3, 4)
    rgb = img[..., :3].astype(float)
    non_white = np.mean(rgb.min(axis=2) < 0.9)
    return img.shape[:2], float(rgb.var()), float(non_white), rgb


def assert_png(path, min_w=800, min_h=300):
    data = Path(path).read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    (h, w), var, non_white, _ = image_stats(path)
    assert w >= min_w and h >= min_h
    assert var > 1e-3, "blank image"
    assert non_white > 0.02, f"only {non_white:.3%} non-white pixels"
    return h, w


# --------------------------------------------------------------------------------------------- geometry
def test_equivalent_box_recovers_the_edges():
    cfg = load_config(PAPER_36)
    for body, edges in zip(cfg.bodies, ([8, 4, 1], [6, 3, 1]), strict=True):
        got, axes = draw.equivalent_box(body.mass, body.inertia)
        order = np.argmax(np.abs(axes), axis=0)  # which body axis each principal axis is
        assert np.allclose(got[np.argsort(order)], edges)


def test_equivalent_box_clips_negative_squares():
    edges, _ = draw.equivalent_box(1.0, np.diag([1.0, 1.0, 2.0]))  # a flat disc-like body: I1+I2 = I3
    assert np.all(np.isfinite(edges)) and np.min(edges) == 0.0


def test_scene_corners_and_joints_in_orbit_axes():
    cfg = load_config(PAPER_36)
    system = System.from_config(cfg)
    eq = next(e for e in solve_system(system).equilibria if e.id == "E0018")
    sc = draw.scene(system, eq.rotations, [b.shape for b in cfg.bodies])
    cms = system.cm_positions(eq.rotations)
    for i, (b, edges) in enumerate(zip(sc["bodies"], ([8, 4, 1], [6, 3, 1]), strict=True)):
        corners = cms[i] + (draw._CUBE * edges) @ eq.rotations[i].T
        assert np.allclose(np.sort(b["hull"], axis=0), np.sort(corners, axis=0))
    joint = system.joints[0]
    other_side = cms[joint.bodies[1]] + eq.rotations[joint.bodies[1]] @ joint.points[1]
    assert np.allclose(sc["joints"][0]["at"], other_side, atol=1e-9)
    # planar-x1x3: everything drawn has x2 within the boxes' half thickness
    assert np.abs(np.vstack([b["hull"] for b in sc["bodies"]])[:, 1]).max() <= 0.5 + 1e-9


def test_hull_2d_square_and_degenerate():
    square = np.array([[0, 0], [1, 0], [1, 1], [0, 1], [0.5, 0.5]])
    assert len(draw._hull_2d(square)) == 4
    assert len(draw._hull_2d(np.array([[0, 0], [1, 0], [2, 0]]))) <= 2


# --------------------------------------------------------------------------------------------- plot CLI
@pytest.mark.slow
def test_plot_png_has_size_and_content(tmp_path):
    out = tmp_path / "e18.png"
    res = run(plot, PAPER_36, "--equilibrium", "E0018", "-o", out)
    assert res.exit_code == 0, res.output
    h, w = assert_png(out, min_w=1000, min_h=400)
    assert w > 2 * h  # three projections side by side


@pytest.mark.slow
def test_plot_svg(tmp_path):
    out = tmp_path / "e1.svg"
    res = run(plot, PAPER_36, "-e", "1", "-o", out)  # '1' names E0001
    assert res.exit_code == 0, res.output
    text = out.read_text()
    assert "<svg" in text and "paper-3.6" in text and "E0001" in text and "planar-x1x2" in text
    assert "flight" in text and "Earth" in text


@pytest.mark.slow  # seconds: with -m slow (keeps the README test command under two minutes)
def test_plot_stable_gallery(tmp_path):
    out = tmp_path / "stable.png"
    res = run(plot, PAPER_36, "--stable", "-o", out)
    assert res.exit_code == 0, res.output
    h, w = assert_png(out)
    assert h > 0.6 * w  # two rows (E0018 and E0024) of three projections; one row is ~0.38 w


def test_gallery_without_stable_equilibria(tmp_path):
    cfg = parse_yaml("name: lone\nbodies: [{name: b, mass: 1, inertia: [1.0, 0.8, 0.9]}]\n")
    system = System.from_config(cfg)
    out = tmp_path / "none.png"
    assert draw.draw_gallery(system, [], out) == 0
    assert out.read_bytes()[:4] == b"\x89PNG"


@pytest.mark.slow  # seconds: with -m slow (keeps the README test command under two minutes)
def test_gallery_cap(tmp_path):
    system = System.from_config(load_config(PAPER_36))
    eqs = solve_system(system).equilibria
    assert draw.draw_gallery(system, eqs, tmp_path / "g.png", cap=3, title="equilibria") == 3


def test_unknown_id_exit_2_names_it(tmp_path):
    out = tmp_path / "x.png"
    res = run(plot, PAPER_36, "--equilibrium", "E0999", "-o", out, "--quiet")  # one line even when loaded
    assert res.exit_code == 2
    assert "E0999" in res.stderr and "E0001..E0276" in res.stderr
    assert res.stderr.startswith("nbody-eq: error: ") and len(res.stderr.strip().splitlines()) == 1
    assert not out.exists()


@pytest.mark.parametrize("args", [[], ["--stable", "-e", "E0001"]])
def test_exactly_one_of_equilibrium_or_stable(tmp_path, args):
    res = run(plot, PAPER_36, *args, "-o", tmp_path / "x.png")
    assert res.exit_code == 2 and "exactly one of --equilibrium" in res.stderr


def test_bad_extension_and_bad_config(tmp_path):
    res = run(plot, PAPER_36, "-e", "E0001", "-o", tmp_path / "x.jpg")
    assert res.exit_code == 2 and ".png" in res.stderr
    bad = tmp_path / "bad.yaml"
    bad.write_text("bodies: [{name: a, mass: -1, inertia: [1, 1, 1]}]\n")
    res = run(plot, bad, "-e", "E0001", "-o", tmp_path / "x.png")
    assert res.exit_code == 2 and "bodies[0].mass" in res.stderr


@pytest.mark.slow
def test_cylinder_sphere_and_inertia_only_bodies(tmp_path):
    cfg = tmp_path / "mixed.yaml"
    cfg.write_text("""name: mixed
bodies:
  - {name: rod, mass: 10, shape: {cylinder: {radius: 0.5, length: 6}}}
  - {name: core, mass: 40, inertia: [[30, 2, 0], [2, 20, 0], [0, 0, 15]]}
  - {name: ball, mass: 5, shape: {sphere: {radius: 1}}}
joints:
  - {bodies: [rod, core], points: [[3, 0, 0], [0, 0, 2]]}
  - {bodies: [core, ball], points: [[0, 0, -2], [0, 0, 1]]}
""")
    system = System.from_config(load_config(cfg))
    eq = solve_system(system).equilibria[0]
    out = tmp_path / "mixed.png"
    res = run(plot, cfg, "-e", eq.id, "-o", out)
    assert res.exit_code in (0, 1), res.output  # 1 only if the enumeration is not certified complete
    assert_png(out)


# --------------------------------------------------------------------------------------------- shell
def _band_pixels(rgb):
    """Pixels of the light-blue friction band (tab:blue at alpha 0.2 over white)."""
    band = np.array([0.82, 0.89, 0.94])
    return int(np.sum(np.abs(rgb - band).max(axis=2) < 0.04))


@pytest.mark.slow
def test_shell_plot_with_friction_band(tmp_path):
    out = tmp_path / "v.png"
    res = run(shell, *SPHERE, *FRICTION, "--plot", out)
    assert res.exit_code == 0, res.output
    assert "v_min" in res.stdout  # the table still goes to stdout
    assert_png(out, min_w=600, min_h=400)
    banded = _band_pixels(image_stats(out)[3])
    plain = tmp_path / "plain.png"
    assert run(shell, *SPHERE, "--plot", plain).exit_code == 0
    assert banded > 5000 and _band_pixels(image_stats(plain)[3]) < 1000


def test_shell_plot_omega_unbounded_band_svg(tmp_path):
    out = tmp_path / "w.svg"
    res = run(shell, "--surface", "cone", "--half-angle", "5", "--r-range", "0.1:0.3:10", "--mu", "0.2",
              "--sliding", "--plot", out, "--plot-omega", "--format", "json")
    assert res.exit_code == 0, res.output
    text = out.read_text()
    assert "<svg" in text and "unbounded" in text


def test_shell_plot_option_errors(tmp_path):
    res = run(shell, *SPHERE, "--plot-omega")
    assert res.exit_code == 2 and "--plot-omega needs --plot" in res.stderr
    res = run(shell, *SPHERE, "--plot", tmp_path / "v.gif")
    assert res.exit_code == 2 and ".png" in res.stderr
