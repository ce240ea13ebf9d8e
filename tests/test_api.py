"""The public Python API: what `import nbody_eq` promises (names, types, errors, no click inside)."""

from __future__ import annotations

import dataclasses
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import nbody_eq as nq
from nbody_eq.render import documents

ROOT = Path(__file__).parent.parent
CONFIG = ROOT / "configs" / "paper-3.3.yaml"


def test_every_public_name_resolves():
    for name in nq.__all__:
        assert getattr(nq, name) is not None, name
    assert nq.__version__.count(".") == 2


def test_version_is_single_sourced():
    import tomllib

    meta = tomllib.loads((ROOT / "pyproject.toml").read_text())
    assert "version" in meta["project"].get("dynamic", []) and "version" not in meta["project"]
    assert meta["tool"]["setuptools"]["dynamic"]["version"] == {"attr": "nbody_eq.__version__"}


def test_solve_counts_what_the_command_lists():
    from click.testing import CliRunner

    from nbody_eq.cli import main

    result = nq.solve(nq.load_system(str(CONFIG)))
    doc = documents.loads(CliRunner().invoke(main, ["solve", str(CONFIG), "--format", "json"]).stdout)
    assert len(result.equilibria) == len(doc["equilibria"]) > 0
    assert [e.id for e in result.equilibria] == [e["id"] for e in doc["equilibria"]]


def test_results_are_typed_and_frozen():
    result = nq.solve(nq.load_system(str(CONFIG)))
    assert isinstance(result, nq.SolveResult) and dataclasses.is_dataclass(result)
    e = result.equilibria[0]
    assert isinstance(e, nq.Equilibrium)
    with pytest.raises(dataclasses.FrozenInstanceError):
        e.id = "E9999"
    with pytest.raises(ValueError):
        e.rotations[0, 0, 0] = 2.0  # read-only array
    assert isinstance(e.verdict, nq.Verdict) and isinstance(e.stability, nq.StabilityVerdict)
    assert all(isinstance(s, nq.BranchSummary) for s in result.summary)
    assert all(isinstance(s, nq.FamilyScope) for s in result.scope)
    assert set(e.families) <= set(nq.FAMILIES)
    assert result.find(e.id.lower().replace("e000", "e")) is e


def test_load_system_from_text_path_and_stdin(monkeypatch):
    import io

    text = CONFIG.read_text()
    a, b = nq.load_system(text=text), nq.load_system(CONFIG)
    assert np.array_equal(a.A, b.A)
    monkeypatch.setattr(sys, "stdin", io.TextIOWrapper(io.BytesIO(text.encode())))
    assert np.array_equal(nq.load_system("-").A, b.A)


def test_errors_are_one_family():
    with pytest.raises(nq.ConfigError) as info:
        nq.load_system(text="bodies: [{name: a, mass: -1, inertia: [1, 1, 1]}]\n")
    assert isinstance(info.value, nq.NbodyEqError) and "bodies[0].mass" in str(info.value)
    with pytest.raises(nq.UsageError):
        nq.solve(nq.load_system(str(CONFIG)), families=["planar-x9x9"])
    assert issubclass(nq.UsageError, nq.NbodyEqError)


def test_analyse_explains_one_equilibrium():
    system = nq.load_system(str(CONFIG))
    e = nq.solve(system).equilibria[0]
    report = nq.analyse(system, e)
    assert isinstance(report, nq.StabilityReport) and report.id == e.id
    assert report.verdict.verdict is e.verdict
    assert len(report.gamma_eigenvalues) == 3 * system.n


@pytest.mark.slow
def test_the_library_does_not_import_click():
    code = ("import sys, nbody_eq as n; r = n.solve(n.load_system('configs/paper-3.3.yaml')); "
            "n.analyse(r.system, r.equilibria[0]); print('click' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"
