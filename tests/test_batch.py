"""Batch runs: several files and directories, gates, the exit-code contract, validate, examples."""

import csv
import io
import json
import shutil
from pathlib import Path

import pytest
from click.testing import CliRunner

from nbody_eq.cli import main
from nbody_eq.render import documents

CONFIGS = Path(__file__).parent.parent / "configs"
SMALL = ["single-box.yaml", "single-lagrange.yaml", "single-debra-delp.yaml", "paper-3.3.yaml", "paper-3.6.yaml"]
SPHERE = "bodies: [{name: ball, mass: 1, shape: {sphere: {radius: 1}}}]\n"


def run(*args, spatial=False):
    """The CLI; ``solve`` on the planar and collinear families only unless ``spatial`` (the batch
    machinery does not depend on the families, and the spatial search is most of a solve's time)."""
    extra = ["--no-spatial"] if args[0] == "solve" and not spatial else []
    return CliRunner().invoke(main, [str(a) for a in args] + extra)


@pytest.fixture()
def designs(tmp_path):
    d = tmp_path / "designs"
    d.mkdir()
    for name in SMALL:
        shutil.copy(CONFIGS / name, d / name)
    (d / "zz-broken-yaml.yaml").write_text("bodies: [1, 2\n")
    (d / "zz-bad-mass.yml").write_text("bodies: [{name: a, mass: -1, inertia: [1, 1, 1]}]\n")
    (d / "notes.txt").write_text("not a config")
    return d


def test_broken_files_do_not_hide_the_others(designs):
    result = run("solve", designs, "--format", "json")
    assert result.exit_code == 2
    doc = documents.loads(result.stdout)
    assert doc["schema"] == "nbody-eq/batch/5"
    files = [Path(r["file"]).name for r in doc["results"]]
    assert files == sorted(SMALL) + ["zz-bad-mass.yml", "zz-broken-yaml.yaml"]
    solved = [r for r in doc["results"] if r["result"]]
    assert len(solved) == 5 and all(r["result"]["equilibria"] and r["result"]["complete_searched"]
                                    for r in solved)
    # --no-spatial: the two-body files are incomplete (their 3-D equilibria not searched), the single
    # bodies complete
    status = {Path(r["file"]).name: r["status"] for r in solved}
    assert status == {name: "incomplete" if name.startswith("paper") else "ok" for name in SMALL}
    errors = {Path(r["file"]).name: r["error"] for r in doc["results"] if r["status"] == "invalid"}
    assert "bodies[0].mass" in errors["zz-bad-mass.yml"]
    assert "malformed YAML" in errors["zz-broken-yaml.yaml"]
    assert "zz-bad-mass.yml" in result.stderr and "zz-broken-yaml.yaml" in result.stderr


def test_require_stable_gate_names_the_file(tmp_path):
    for name in SMALL[:3]:
        shutil.copy(CONFIGS / name, tmp_path / name)
    (tmp_path / "sphere.yaml").write_text(SPHERE)  # a sphere: every verdict undetermined, none stable
    result = run("solve", tmp_path, "--require", "stable")
    assert result.exit_code == 3
    assert "sphere.yaml" in result.stderr and "no stable equilibrium" in result.stderr
    assert "single-box.yaml" not in result.stderr
    assert run("solve", tmp_path / "single-box.yaml", "--require", "stable").exit_code == 0


@pytest.mark.slow
def test_count_gates():
    cfg = CONFIGS / "paper-3.3.yaml"
    # a gate that passes leaves the exit code of the result: 1, its 3-D equilibria not searched
    assert run("solve", cfg, "--require", "count:planar-x1x2>=16").exit_code == 1
    assert run("solve", cfg, "--require", "count:planar-x1x2==16").exit_code == 1
    failed = run("solve", cfg, "--require", "count:planar-x1x2>16")
    assert failed.exit_code == 3 and "count of planar-x1x2 is 16" in failed.stderr
    bad = run("solve", cfg, "--require", "count:planar-x9>=1")
    assert bad.exit_code == 2 and "unknown gate" in bad.output


def test_invalid_beats_gate_beats_incomplete(designs):
    """When several apply, the highest exit code wins: 3 (gate) over 2 (invalid)."""
    (designs / "sphere.yaml").write_text(SPHERE)
    assert run("solve", designs, "--require", "stable").exit_code == 3


@pytest.mark.slow
def test_jobs_give_byte_identical_json(designs):
    one = run("solve", designs, "--format", "json", "--jobs", "1", spatial=True)
    two = run("solve", designs, "--format", "json", "--jobs", "2", spatial=True)
    assert one.exit_code == two.exit_code == 2
    assert one.stdout == two.stdout


@pytest.mark.slow
def test_batch_formats_agree(designs):
    doc = documents.loads(run("solve", designs, "--format", "json").stdout)
    rows = list(csv.DictReader(io.StringIO(run("solve", designs, "--format", "csv").stdout)))
    lines = [json.loads(s) for s in run("solve", designs, "--format", "jsonl").stdout.splitlines()]
    table = run("solve", designs).stdout
    by_file = {r["file"]: r for r in doc["results"]}
    for f, r in by_file.items():
        ids = [e["id"] for e in (r["result"] or {}).get("equilibria", [])]
        assert [row["id"] for row in rows if row["file"] == f] == ids
        assert [x["id"] for x in lines if x.get("file") == f and x["record"] == "equilibrium"] == ids
        assert Path(f).name in table
        assert r["status"] in table
    assert [x["file"] for x in lines if x["record"] == "file"] == list(by_file)


def test_validate(designs, tmp_path):
    good = run("validate", CONFIGS)
    assert good.exit_code == 0 and good.stdout.count("ok  ") == len(list(CONFIGS.glob("*.yaml")))
    bad = run("validate", designs)
    assert bad.exit_code == 2 and "zz-bad-mass.yml" in bad.stderr
    odd = tmp_path / "odd.yaml"
    odd.write_text("bodies:\n- {name: a, mass: 1, shape: {box: [1, 1, 1]}}\n"
                   "- {name: b, mass: 1, shape: {box: [1, 1, 1]}}\n"
                   "joints: [{bodies: [a, b], points: [[3, 0, 0], [-0.5, 0, 0]]}]\n")
    warned = run("validate", odd)
    assert warned.exit_code == 0 and "outside body 'a'" in warned.stderr
    assert run("validate", odd, "--strict").exit_code == 2
    assert run("validate", tmp_path / "missing.yaml").exit_code == 2


@pytest.mark.parametrize("config", [  # the mechanism-as-built files take seconds each: with -m slow
    pytest.param(p.name, marks=pytest.mark.slow) if "built:" in p.read_text() else p.name
    for p in sorted(CONFIGS.glob("*.yaml"))])
def test_every_example_config_solves_completely(config):
    """Every searched family certified; complete (exit 0) only up to two bodies, where the default
    search covers every family — and for the mechanisms as built (hinges and universal joints)."""
    result = run("solve", CONFIGS / config, "--format", "json", spatial=True)  # the default search
    doc = documents.loads(result.stdout)
    assert doc["equilibria"]
    if "built:" in (CONFIGS / config).read_text():  # issue 20: hinges and universal joints, proven complete
        assert result.exit_code == 0, result.stderr
        assert doc["complete"] and doc["scope"][0]["family"] == "as built"
        assert doc["scope"][0]["proof"] == "proven" and doc["scope"][0]["reason"] is None
    else:
        assert doc["complete_searched"]
        bodies = len(doc["system"]["bodies"])
        spatial = next((s for s in doc["scope"] if s["family"] == "spatial"), None)
        assert doc["complete"] == (bodies <= 2) == (spatial is None or spatial["searched"])
        assert result.exit_code == (0 if doc["complete"] else 1), result.stderr
    assert all(e["residual"] < 1e-9 for e in doc["equilibria"])
    assert all(e["stability"]["verdict"] in ("stable", "gyroscopic", "unstable", "undetermined")
               for e in doc["equilibria"])
