"""The command line: help texts, describe, solve on a single body, output formats agree."""

import csv
import io
import json
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from nbody_eq.cli import main
from nbody_eq.render import documents

CONFIGS = Path(__file__).parent.parent / "configs"


def run(*args):
    return CliRunner().invoke(main, [str(a) for a in args])


@pytest.mark.parametrize("command", [[], ["describe"], ["solve"], ["stability"], ["validate"], ["shell"], ["plot"]])
def test_help_shows_an_example(command):
    result = run(*command, "--help")
    assert result.exit_code == 0
    assert "Example" in result.output and "nbody-eq " in result.output


def test_describe_json_has_the_contract_keys_and_paper_numbers():
    result = run("describe", CONFIGS / "paper-3.3.yaml", "--format", "json")
    assert result.exit_code == 0, result.output
    doc = documents.loads(result.stdout)
    assert set(doc["bodies"][0]) >= {"name", "mass", "inertia", "barycentre", "augmented_inertia"}
    assert doc["bodies"][0]["augmented_inertia"][1][1] == pytest.approx(357.653, abs=5e-4)
    assert np.array(doc["A"]).shape == (6, 6)
    assert np.array(doc["B"]).shape == (2, 2, 3)


def test_describe_table_shows_the_paper_numbers():
    out = run("describe", CONFIGS / "paper-3.3.yaml").output
    for number in ("45.3333", "357.653", "159.18", "-138.24"):
        assert number in out


def test_single_body_has_six_classes_of_four():
    result = run("solve", CONFIGS / "single-box.yaml", "--format", "json")
    assert result.exit_code == 0, result.output
    doc = documents.loads(result.stdout)
    assert doc["schema"] == "nbody-eq/solve/5"
    assert doc["complete"] is True
    eqs = doc["equilibria"]
    assert len(eqs) == 6
    assert all(e["multiplicity"] == 4 and e["families"] == ["single-body"] for e in eqs)
    assert all(e["residual"] < 1e-12 for e in eqs)
    # each class puts a different principal axis along each orbit axis
    perms = {tuple(np.argmax(np.abs(np.array(e["rotations"][0])), axis=1)) for e in eqs}
    assert len(perms) == 6


def test_axisymmetric_single_body_has_three_classes():
    import textwrap

    from nbody_eq.config import parse_yaml
    from nbody_eq.equilibria.enumerate import solve_system
    from nbody_eq.model import System

    cfg = parse_yaml(textwrap.dedent("""\
        bodies: [{name: rod, mass: 2, shape: {cylinder: {radius: 0.1, length: 2}}}]
        """))
    result = solve_system(System.from_config(cfg))
    assert len(result.equilibria) == 3
    assert all(e.multiplicity == "continuous" for e in result.equilibria)


def test_formats_agree(tmp_path):
    cfg = CONFIGS / "single-box.yaml"
    doc = documents.loads(run("solve", cfg, "--format", "json").stdout)
    rows = list(csv.DictReader(io.StringIO(run("solve", cfg, "--format", "csv").stdout)))
    lines = [json.loads(s) for s in run("solve", cfg, "--format", "jsonl").stdout.splitlines()]
    table = run("solve", cfg).stdout
    assert [r["id"] for r in rows] == [e["id"] for e in doc["equilibria"]]
    assert [r["id"] for r in lines if r["record"] == "equilibrium"] == [e["id"] for e in doc["equilibria"]]
    for row, eq in zip(rows, doc["equilibria"], strict=True):
        assert np.allclose([float(row[k]) for k in row if k.startswith("R_")], np.ravel(eq["rotations"]))
    assert all(e["id"] in table for e in doc["equilibria"])
    out = tmp_path / "eq.json"
    assert run("solve", cfg, "--format", "json", "-o", out).exit_code == 0
    assert documents.loads(out.read_text()) == doc


def test_stability_accepts_several_files_and_keeps_going(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("bodies: [{name: a, mass: 0, inertia: [1, 1, 1]}]\n")
    result = run("stability", CONFIGS / "single-box.yaml", bad, CONFIGS / "single-lagrange.yaml",
                 "--format", "json")
    assert result.exit_code == 2
    doc = documents.loads(result.stdout)
    assert doc["schema"] == "nbody-eq/stability-batch/3"
    assert [r["error"] is None for r in doc["results"]] == [True, False, True]
    assert "bodies[0].mass" in result.stderr
    assert all(r["result"]["equilibria"] for r in doc["results"] if r["result"])


def test_usage_errors_are_one_line():
    result = run("stability", CONFIGS / "paper-3.6.yaml", "--equilibrium", "E9999", "--quiet")
    assert result.exit_code == 2
    assert result.stderr.strip().count("\n") == 0 and "E9999" in result.stderr


def test_an_uncertified_branch_exits_1_and_still_writes_the_output(monkeypatch):
    """A branch the homotopy solver cannot certify: exit code 1, a diagnostic naming the branch, and the
    rest of the output still written."""
    import nbody_eq.equilibria.planar_system as adapters

    real = adapters.solve_planar_system

    def failing(P, **kwargs):
        result = real(P, **kwargs)
        result.certificate.complete = False
        result.certificate.reason = "2 paths failed after re-tracking (simulated)"
        return result

    monkeypatch.setattr(adapters, "solve_planar_system", failing)
    result = run("solve", CONFIGS / "paper-3.6.yaml", "--format", "json")
    assert result.exit_code == 1
    doc = documents.loads(result.stdout)
    assert doc["complete"] is False
    assert sum(e["families"] != ["spatial"] for e in doc["equilibria"]) == 36  # + the fully 3-D ones
    assert any("planar-x2x3 box1:+e3 box2:+e3" in d and "simulated" in d for d in doc["diagnostics"])
    assert "simulated" in result.stderr


@pytest.mark.slow
def test_progress_goes_to_stderr_only_and_quiet_silences_it(monkeypatch):
    """Every progress message on stderr (here without the 5 s delay before the first line and the
    thinning of a plain stderr), stdout exactly the document, and nothing at all on stderr with --quiet."""
    from nbody_eq.cli import options

    init = options.Progress.__init__
    monkeypatch.setattr(options.Progress, "__init__",
                        lambda self, quiet=False, **kw: init(self, quiet, min_interval=0.0, delay=0.0))
    config = CONFIGS / "paper-3.6-all-branches.yaml"
    loud = CliRunner().invoke(main, ["solve", str(config), "--format", "json"])
    assert loud.exit_code == 0, loud.stderr
    assert documents.loads(loud.stdout)["complete"]  # stdout parses: no message leaked into it
    lines = loud.stderr.splitlines()
    assert any(x.startswith("nbody-eq: planar-x2x3") for x in lines)
    assert any("spatial n = 2" in x and "regular=" in x for x in lines)  # the homotopy's own path counts
    quiet = CliRunner().invoke(main, ["solve", str(config), "--format", "json", "--quiet"])
    assert quiet.exit_code == 0 and quiet.stderr == "" and quiet.stdout == loud.stdout


def test_jobs_on_one_file_tracks_on_that_many_threads_with_the_same_document(monkeypatch):
    """`solve -j 3` on one file runs its homotopy solves inside tracker_threads(3) (several files: one
    thread each, the files are the parallel work); the document is -j 1's."""
    from nbody_eq.homotopy import solver, threads

    asked: list[int] = []
    real = solver._threads_for

    def spy(*args, **kwargs):
        asked.append(threads.current())
        return real(*args, **kwargs)

    monkeypatch.setattr(solver, "_threads_for", spy)
    one = run("solve", CONFIGS / "generic-pair.yaml", "--format", "json", "-j", "1")
    assert one.exit_code == 0, one.output
    assert asked and set(asked) == {1}
    asked.clear()
    three = run("solve", CONFIGS / "generic-pair.yaml", "--format", "json", "-j", "3")
    assert three.exit_code == 0, three.output
    assert asked and set(asked) == {3}
    assert three.stdout == one.stdout
