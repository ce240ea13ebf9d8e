"""One equilibrium, one id: the same id names the same equilibrium in solve, stability and plot, whatever
the seed, the family filter or the job count."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner
from compare import assert_same_document

import nbody_eq as nq
from nbody_eq.cli import main
from nbody_eq.render import documents

CONFIGS = Path(__file__).parent.parent / "configs"
SYSTEM = CONFIGS / "paper-3.6-all-branches.yaml"  # its x2x3 branches go through the seeded homotopy


def run(*args):
    return CliRunner().invoke(main, [str(a) for a in args])


def ids_and_rotations(*args, config: Path = SYSTEM) -> dict[str, np.ndarray]:
    result = run("solve", config, "--format", "json", *args)
    doc = documents.loads(result.stdout)
    # every searched family certified; exit 0 only when every family was searched (a --family filter
    # leaves the spatial family out, and the default leaves it out for three bodies: exit 1)
    assert doc["complete_searched"], result.stderr
    assert result.exit_code == (0 if doc["complete"] else 1), result.stderr
    return {e["id"]: np.array(e["rotations"]) for e in doc["equilibria"]}


@pytest.fixture(scope="module")
def reference() -> dict[str, np.ndarray]:
    return ids_and_rotations()


def same_equilibrium(system: nq.System, R1: np.ndarray, R2: np.ndarray) -> bool:
    """Dynamically equivalent: every body's inertia tensor and joint points equal in orbit axes."""
    from nbody_eq.equilibria.equivalence import features

    return bool(np.max(np.abs(features(system, R1[None]) - features(system, R2[None]))) < 1e-8)


@pytest.mark.parametrize("seeds", [(1, 7), pytest.param((2, 3, 4, 5, 6, 8, 9), marks=pytest.mark.slow)])
def test_ids_do_not_depend_on_the_seed(reference, seeds):
    # the command's own solve (seed 0) against the library's with seeds 1-9 (verdicts do not enter ids);
    # two of them in the fast run, the rest with -m slow
    system = nq.load_system(str(SYSTEM))
    for seed in seeds:
        other = {e.id: e.rotations for e in nq.solve(system, seed=seed, stability=False).equilibria}
        assert other.keys() == reference.keys()
        assert all(same_equilibrium(system, reference[k], other[k]) for k in reference)


@pytest.mark.parametrize("config, family", [  # x1x2 and x1x3 (exact, like collinear) with -m slow
    pytest.param(SYSTEM, "planar-x1x2", marks=pytest.mark.slow),
    pytest.param(SYSTEM, "planar-x1x3", marks=pytest.mark.slow),
    pytest.param(SYSTEM, "planar-x2x3", marks=pytest.mark.slow), (CONFIGS / "chain-3.yaml", "collinear")])
def test_ids_do_not_depend_on_the_family_filter(config, family):
    system = nq.load_system(str(config))
    full = ids_and_rotations(config=config)
    listed = ids_and_rotations("--family", family, "--seed", 3, config=config)
    assert listed and set(listed) < set(full)
    assert all(same_equilibrium(system, full[k], R) for k, R in listed.items())


@pytest.mark.slow  # seconds: with -m slow (test_batch.py checks --jobs byte for byte)
def test_ids_do_not_depend_on_the_job_count(reference, tmp_path):
    for name in ("paper-3.6-all-branches.yaml", "paper-3.3.yaml", "single-box.yaml"):
        shutil.copy(CONFIGS / name, tmp_path / name)
    docs = []
    for jobs in ("1", "2"):
        result = run("solve", tmp_path, "--format", "json", "--jobs", jobs)
        assert result.exit_code == 0, result.stderr
        docs.append(documents.loads(result.stdout))
    assert_same_document(docs[0], docs[1])  # ids, families, verdicts exact; floats to 1e-12
    mine = next(r for r in docs[1]["results"] if r["file"].endswith("paper-3.6-all-branches.yaml"))
    assert {e["id"] for e in mine["result"]["equilibria"]} == set(reference)


@pytest.mark.slow  # seconds: with -m slow (keeps the README test command under two minutes)
def test_stability_and_plot_name_the_same_equilibrium(reference, monkeypatch, tmp_path):
    system = nq.load_system(str(SYSTEM))
    stable = [e["id"] for e in documents.loads(run("solve", SYSTEM, "--family", "planar-x2x3", "--seed", 5,
                                              "--format", "json").stdout)["equilibria"]][:3]
    for eid in stable:
        doc = json.loads(run("stability", SYSTEM, "-e", eid, "--seed", 8, "--format", "json").stdout)
        assert [e["id"] for e in doc["equilibria"]] == [eid]
        assert same_equilibrium(system, reference[eid], np.array(doc["equilibria"][0]["rotations"]))
    drawn = []
    from nbody_eq.render import figures

    monkeypatch.setattr(figures, "draw_equilibrium", lambda system, eq, path, shapes: drawn.append(eq))
    for eid in stable:
        assert run("plot", SYSTEM, "-e", eid.lower().replace("e00", "e"), "--seed", 9,
                   "-o", tmp_path / "x.png").exit_code == 0
    assert [e.id for e in drawn] == stable
    assert all(same_equilibrium(system, reference[e.id], e.rotations) for e in drawn)


@pytest.mark.slow
def test_saved_results_are_reused_and_refused_for_another_system(reference, tmp_path):
    saved = tmp_path / "eq.json"
    assert run("solve", SYSTEM, "--format", "json", "-o", saved).exit_code == 0
    eid = next(iter(reference))
    doc = json.loads(run("stability", SYSTEM, "--from", saved, "-e", eid, "--format", "json").stdout)
    assert np.allclose(doc["equilibria"][0]["rotations"], reference[eid])
    other = run("stability", CONFIGS / "paper-3.6.yaml", "--from", saved, "--quiet")
    assert other.exit_code == 2 and "another system" in other.stderr
    assert len(other.stderr.strip().splitlines()) == 1
