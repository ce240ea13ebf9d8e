"""Issue 23, item 3: validate is consistent (the word, the exit code and the JSON agree), and a
configuration's plausibility warnings reach `validate`'s JSON and `solve`'s document."""

import json
import textwrap

import pytest
from click.testing import CliRunner

from nbody_eq.cli import main

# a 1.8 m box whose joint point is 5 m outside it (x = 5.9 m, the face at 0.9 m)
OUTSIDE = textwrap.dedent("""\
    bodies:
      - {name: bus, mass: 100, shape: {box: [1.8, 1.8, 1.8]}}
      - {name: arm, mass: 5, shape: {box: [2, 0.2, 0.2]}}
    joints:
      - {bodies: [bus, arm], points: [[5.9, 0, 0], [-1, 0, 0]]}
    """)
INSIDE = OUTSIDE.replace("[5.9, 0, 0]", "[0.9, 0, 0]")


def run(*args):
    return CliRunner().invoke(main, [str(a) for a in args])


@pytest.fixture
def files(tmp_path):
    (tmp_path / "outside.yaml").write_text(OUTSIDE)
    (tmp_path / "inside.yaml").write_text(INSIDE)
    return tmp_path / "outside.yaml", tmp_path / "inside.yaml"


@pytest.mark.parametrize("strict", [False, True])
def test_validate_word_exit_code_and_json_agree(files, strict):
    outside, inside = files
    flag = ["--strict"] if strict else []
    table = run("validate", outside, inside, *flag)
    doc = json.loads(run("validate", outside, inside, *flag, "--format", "json").stdout)
    status = {r["file"]: r["status"] for r in doc["files"]}
    words = {line.split()[1].rstrip(":"): line.split()[0] for line in table.stdout.splitlines()}
    assert words == status  # the table's word is the JSON's status, file by file
    assert status[str(inside)] == "ok"
    assert status[str(outside)] == ("invalid" if strict else "ok")
    assert table.exit_code == (2 if strict else 0)
    assert (table.exit_code == 0) == all(s == "ok" for s in status.values())
    record = next(r for r in doc["files"] if r["file"] == str(outside))
    assert len(record["warnings"]) == 1 and "joints[0].points[0]" in record["warnings"][0]
    assert (record["error"] is not None) == strict
    if strict:
        assert "--strict" in record["error"] and f"nbody-eq: error: {outside}" in table.stderr


def test_the_warning_names_the_point_and_the_box(files):
    outside, _ = files
    doc = json.loads(run("validate", outside, "--format", "json").stdout)
    (warning,) = doc["files"][0]["warnings"]
    assert "[5.9, 0, 0]" in warning and "[1.8, 1.8, 1.8]" in warning and "'bus'" in warning


def test_solve_document_carries_the_warnings_and_from_reads_it_back(files, tmp_path):
    outside, inside = files
    saved = tmp_path / "eq.json"
    solved = run("solve", outside, "--no-spatial", "--format", "json", "-o", saved)
    assert solved.exit_code == 1  # (the spatial family not searched: fast)
    doc = json.loads(saved.read_text())
    expected = json.loads(run("validate", outside, "--format", "json").stdout)["files"][0]["warnings"]
    assert doc["warnings"] == expected
    assert f"nbody-eq: warning: {expected[0]}" in solved.stderr
    clean = json.loads(run("solve", inside, "--no-spatial", "--format", "json").stdout)
    assert "warnings" not in clean  # optional: only when there is one
    back = run("stability", outside, "--from", saved, "-e", "E0001")
    assert back.exit_code == 1 and "E0001" in back.stdout, back.output  # incomplete, as the saved solve
