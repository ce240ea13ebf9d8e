"""The ``nbody-eq stability`` command, with a stand-in for the enumerators (``nbody_eq.equilibria.enumerate``)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from nbody_eq.cli.stability import stability
from nbody_eq.render import documents

ROOT = Path(__file__).resolve().parents[1]
PAPER = str(ROOT / "configs" / "paper-3.6.yaml")
DEBRA = str(ROOT / "configs" / "single-debra-delp.yaml")


@pytest.fixture
def cli():
    """The real command; the paper's system listed in its x1x3 plane (12 equilibria, §4.4)."""
    runner = CliRunner()

    def run(*args):
        args = list(args)
        if args and args[0] == PAPER and "--family" not in args:
            args += ["--family", "planar-x1x3"]
        return runner.invoke(stability, args)

    return run


def _json(result):
    """The document; every searched family certified, and exit 0 exactly when every family was searched
    (the paper's system listed in one plane: its 3-D equilibria are not searched, exit 1)."""
    assert result.exit_code in (0, 1), result.output
    doc = documents.loads(result.output)
    assert doc["schema"] == "nbody-eq/stability/3"
    assert doc["complete_searched"] and result.exit_code == (0 if doc["complete"] else 1)
    return doc


def test_json_paper_verdicts_and_forces(cli):
    doc = _json(cli(PAPER, "--format", "json"))
    eqs = doc["equilibria"]
    assert len(eqs) == 12
    stable = [e for e in eqs if e["stability"]["verdict"] == "stable"]
    assert len(stable) == 2
    assert all(round(e["stability"]["min_gamma_eigenvalue"], 2) == 18.73 for e in stable)
    for e in stable:  # stable: every root on the imaginary axis, 6 frequencies
        assert len(e["pencil"]["frequencies"]) == 6 and not e["pencil"]["growth_rates"]
        assert e["inertia"]["criterion"]
        forces = e["joint_forces"]
        total = np.sum([b["force"] for b in forces["bodies"]], axis=0)
        assert np.allclose(total, 0, atol=1e-9)
        assert np.allclose(forces["joints"][0]["force"], forces["bodies"][1]["force"])  # box2 is beyond j1
        assert "force_n" not in forces["joints"][0]  # no orbit given


def test_min_stiffness_exists_and_not(cli):
    doc = _json(cli(PAPER, "--format", "json", "--min-stiffness", "j1"))
    passing = [e for e in doc["equilibria"]
               if e["inertia"]["criterion"] and e["stability"]["verdict"] != "stable"]
    assert len(passing) == 2
    for e in passing:
        ms = e["min_stiffness"]
        assert ms["exists"] and 0 < ms["stiffness"] < np.inf
    failing = [e for e in doc["equilibria"] if not e["inertia"]["criterion"]]
    assert failing and all(not e["min_stiffness"]["exists"] for e in failing)


def test_joint_override_hinge(cli):
    first, second = [e["id"] for e in _json(cli(PAPER, "--format", "json"))["equilibria"][:2]]
    doc = _json(cli(PAPER, "--format", "json", "--equilibrium", first, "--equilibrium", second,
                    "--joint", "j1=hinge,axis=0:0:1,k=5000,c=10"))
    assert [e["id"] for e in doc["equilibria"]] == [first, second]
    for e in doc["equilibria"]:
        m = e["mechanisms"]
        assert m["joints"][0]["type"] == "hinge" and m["free_coordinates"] == 4
        if not e["inertia"]["criterion"]:
            assert m["verdict_complete_damping"] == "unstable"


def test_table_and_modes(cli):
    result = cli(DEBRA, "--modes")
    assert result.exit_code == 0, result.output
    assert "gyroscopic" in result.output and "Hz" in result.output and "mode shapes" in result.output
    doc = _json(cli(DEBRA, "--format", "json", "--modes"))
    gyro = [e for e in doc["equilibria"] if e["stability"]["verdict"] == "gyroscopic"]
    assert len(gyro) == 1  # one class (of four attitudes) in the DeBra–Delp region
    e = gyro[0]
    assert len(e["modes"]) == 3 and len(e["pencil"]["periods_s"]) == 3
    assert np.isclose(e["pencil"]["orbit_period_s"], 5400)


@pytest.mark.parametrize("args, word", [
    (["--equilibrium", "E9999"], "E9999"),
    (["--min-stiffness", "nope"], "nope"),
    (["--joint", "nope=hinge,axis=0:0:1"], "nope"),
    (["--joint", "j1=hinge"], "axis"),
    (["--joint", "j1=hinge,axis=0:0:0"], "axis"),
    (["--joint", "j1=universal,axes=1:0:0"], "two directions"),  # parallel axes are a valid build (gimbal
    (["--joint", "j1=hinge,axis=0:0:nan"], "expected a number"),  # lock where the bodies align: item 8)
    (["--joint", "j1=spring,axis=0:0:1"], "type"),
    (["--joint", "j1=hinge,axis=0:0:1,k=-1"], "k"),
    (["--per-axis"], "--min-stiffness"),
])
def test_errors_exit_2(cli, args, word):
    result = cli(PAPER, *args)
    assert result.exit_code == 2
    assert word in result.output


def test_missing_config_exit_2(cli, tmp_path):
    result = cli(str(tmp_path / "missing.yaml"))
    assert result.exit_code == 2 and "missing.yaml" in result.output


@pytest.mark.slow
def test_table_has_no_leaked_keys_tuples_or_zero_modes():
    """dumbbell (real enumeration): forces in newton columns, no `force_n`, no tuple cells, no mode of
    numerically zero frequency (the free spins are removed, not listed as modes)."""
    result = CliRunner().invoke(stability, [str(ROOT / "configs" / "dumbbell.yaml")])
    assert result.exit_code == 1, result.output  # three bodies: the 3-D equilibria are not searched
    out = result.output
    assert "incomplete: the 3-D equilibria were not searched" in out
    assert "force_n" not in out and "(0, 0, 0)" not in out and "[N]:" in out
    assert "free spins removed (cyclic coordinates): boom, tip" in out
    assert out.count("verdict: stable") == 2 and "verdict: undetermined" not in out
    freqs = [float(line.split()[1]) for line in out.splitlines()
             if line.strip()[:1].isdigit() and len(line.split()) == 4 and "." in line.split()[1]]
    assert freqs and min(freqs) > 1e-3
