"""Behaviour without the optional extras: these tests run whether or not the extra is installed (they hide
it); the tests that need an extra skip without it, all the same way (``pytest.importorskip``)."""

import sys
from pathlib import Path

import pytest
from click.testing import CliRunner

from nbody_eq.cli.plot import plot
from nbody_eq.cli.shell import shell
from nbody_eq.cli.sweep import sweep

CONFIGS = Path(__file__).parent.parent / "configs"
PAPER_36 = str(CONFIGS / "paper-3.6.yaml")
SPHERE = ["--surface", "sphere", "--shell-radius", "0.5", "--r-range", "0.05:0.45:30"]


def run(command, *args):
    return CliRunner().invoke(command, [str(a) for a in args])


@pytest.fixture
def no_matplotlib(monkeypatch):
    for name in list(sys.modules):
        if name == "matplotlib" or name.startswith("matplotlib."):
            monkeypatch.setitem(sys.modules, name, None)
    monkeypatch.setitem(sys.modules, "matplotlib", None)


def test_plot_without_matplotlib(tmp_path, no_matplotlib):
    out = tmp_path / "x.png"
    res = run(plot, PAPER_36, "-e", "E0018", "-o", out)
    assert res.exit_code == 2
    assert res.stderr.strip() == "nbody-eq: error: plotting needs matplotlib: pip install 'nbody-eq[plot]'"
    assert not out.exists()


def test_shell_plot_without_matplotlib(tmp_path, no_matplotlib):
    res = run(shell, *SPHERE, "--plot", tmp_path / "v.png")
    assert res.exit_code == 2
    assert "plotting needs matplotlib: pip install 'nbody-eq[plot]'" in res.stderr
    assert len(res.stderr.strip().splitlines()) == 1 and res.stdout == ""


def test_sweep_plot_without_matplotlib(tmp_path, no_matplotlib):
    res = run(sweep, CONFIGS / "paper-3.3.yaml", "--vary", "bodies.box2.mass=8:14:3", "-q", "--plot",
              tmp_path / "m.png")
    assert res.exit_code == 2 and "plotting needs matplotlib: pip install 'nbody-eq[plot]'" in res.stderr
    assert not (tmp_path / "m.png").exists()


def test_without_dask_the_scheduler_option_names_the_extra(monkeypatch):
    monkeypatch.setitem(sys.modules, "distributed", None)
    r = run(sweep, CONFIGS / "paper-3.3.yaml", "--vary", "bodies.box2.mass=8:14:3", "--dask-scheduler",
            "tcp://127.0.0.1:8786")
    assert r.exit_code == 2
    assert r.stderr.strip().count("\n") == 0 and "nbody-eq[cluster]" in r.stderr
