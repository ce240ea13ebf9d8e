"""Issue 26: ``complete`` means every equilibrium of the system — every family searched and certified.
A family left unsearched (by default, by --skip, by a limit) makes it false, with the reason in
``scope``; ``complete_searched`` / ``--require complete:searched`` keep the narrower claim."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest
from click.testing import CliRunner
from test_hardening_semantics import CHAIN4

from nbody_eq.cli import main
from nbody_eq.config import parse_yaml
from nbody_eq.equilibria.enumerate import solve
from nbody_eq.model import System
from nbody_eq.render import documents

CONFIGS = Path(__file__).parent.parent / "configs"
THREE = CONFIGS / "hinged-panels.yaml"  # three bodies: the spatial family is not searched by default
TWO = CONFIGS / "paper-3.3.yaml"
ONE = CONFIGS / "single-box.yaml"


def run(*args):
    return CliRunner().invoke(main, [str(a) for a in args])


def solved(*args) -> tuple[int, dict, str]:
    result = run("solve", *args, "--format", "json", "--quiet")
    return result.exit_code, documents.loads(result.stdout), result.stderr


def spatial_scope(doc: dict) -> dict:
    return next(s for s in doc["scope"] if s["family"] == "spatial")


@pytest.fixture(scope="module")
def chain4(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("chain4") / "chain4.yaml"
    path.write_text(CHAIN4)
    return path


@pytest.mark.slow
def test_default_three_body_search_is_not_complete():
    code, doc, stderr = solved(THREE)
    assert not spatial_scope(doc)["searched"] and "not searched by default" in spatial_scope(doc)["reason"]
    assert doc["complete"] is False and doc["complete_searched"] is True
    assert doc["incompleteness"].startswith("incomplete: the 3-D equilibria were not searched")
    assert code == 1 and "the 3-D equilibria were not searched" in stderr  # exit 1, said why
    table = run("solve", THREE, "--quiet").stdout.splitlines()[0]
    assert "INCOMPLETE: the 3-D equilibria were not searched (by default: n = 3 > 2 bodies" in table
    gate = run("solve", THREE, "--require", "complete", "--quiet")
    assert gate.exit_code == 3 and "gate failed: complete: not complete: the 3-D equilibria" in gate.stderr
    narrow = run("solve", THREE, "--require", "complete:searched", "--quiet")
    assert narrow.exit_code == 1 and "gate failed" not in narrow.stderr


def test_skip_spatial_on_a_two_body_file_is_not_complete():
    code, doc, _ = solved(TWO, "--skip", "spatial")
    assert code == 1 and not doc["complete"] and doc["complete_searched"]
    assert spatial_scope(doc) == {"family": "spatial", "searched": False,
                                  "reason": "not requested (--no-spatial or --skip)", "proof": "none",
                                  "certified_distinct": None}
    gate = run("solve", TWO, "--skip", "spatial", "--require", "complete", "--quiet")
    assert gate.exit_code == 3 and "3-D equilibria were not searched (--no-spatial or --skip)" in gate.stderr
    skipped_plane = run("solve", TWO, "--skip", "planar-x2x3", "--no-spatial", "--require", "complete", "-q")
    assert skipped_plane.exit_code == 3 and "planar-x2x3 equilibria were not searched" in skipped_plane.stderr


@pytest.mark.slow
def test_four_bodies_are_never_complete(chain4):
    code, doc, _ = solved(chain4, "--spatial")
    assert spatial_scope(doc) == {"family": "spatial", "searched": False,
                                  "reason": "not searched: n = 4 > 3 bodies", "proof": "none",
                                  "certified_distinct": None}
    assert code == 1 and not doc["complete"] and doc["complete_searched"] and doc["equilibria"]
    lines = run("solve", chain4, "--format", "jsonl", "-q").stdout.splitlines()
    end = json.loads(lines[-1])
    assert end["record"] == "end" and end["complete"] is False and end["complete_searched"] is True
    assert end["incompleteness"] == "incomplete: the 3-D equilibria were not searched (n = 4 > 3 bodies)"


@pytest.mark.slow
def test_a_batch_says_complete_per_file(chain4, tmp_path):
    for path in (ONE, THREE, chain4):
        shutil.copy(path, tmp_path / path.name)
    gated = run("solve", tmp_path, "--require", "complete", "--format", "json", "--quiet")
    assert gated.exit_code == 3
    doc = documents.loads(gated.stdout)
    assert doc["schema"] == "nbody-eq/batch/5" and doc["exit_code"] == 3
    by = {Path(r["file"]).name: r for r in doc["results"]}
    assert {k: (r["result"]["complete"], r["result"]["complete_searched"], bool(r["gate_failures"]))
            for k, r in by.items()} == {"single-box.yaml": (True, True, False),
                                        "hinged-panels.yaml": (False, True, True),
                                        "chain4.yaml": (False, True, True)}
    assert by["single-box.yaml"]["status"] == "ok" and by["chain4.yaml"]["status"] == "gate-failed"
    narrow = run("solve", tmp_path, "--require", "complete:searched", "--quiet")
    assert narrow.exit_code == 1  # every searched family certified; two files incomplete
    rows = [line.split() for line in narrow.stdout.splitlines() if line.split()[:1] and
            line.split()[0].endswith(".yaml")]
    assert [(Path(r[0]).name, r[1], r[4]) for r in rows] == [("chain4.yaml", "incomplete", "NO"),
                                                           ("hinged-panels.yaml", "incomplete", "NO"),
                                                           ("single-box.yaml", "ok", "yes")]


@pytest.mark.slow
def test_a_searched_and_certified_two_body_file_is_complete():
    code, doc, _ = solved(TWO, "--require", "complete")
    assert code == 0 and doc["complete"] is True and doc["complete_searched"] is True
    assert all(s["searched"] for s in doc["scope"]) and doc["incompleteness"] is None
    assert "complete: every family searched and certified" in run("solve", TWO, "-q").stdout.splitlines()[0]


def test_the_library_says_the_same():
    """SolveResult.complete is the document's; a single body has every family (it has one)."""
    three = solve(System.from_config(parse_yaml(THREE.read_text())), stability=False)
    assert three.complete_searched and not three.complete and "3-D" in three.incompleteness
    one = solve(System.from_config(parse_yaml(ONE.read_text())), stability=False)
    assert one.complete and one.incompleteness is None


def test_a_saved_result_keeps_both_claims(tmp_path):
    saved = tmp_path / "three.json"
    assert run("solve", THREE, "--format", "json", "-o", saved, "-q").exit_code == 1
    again = run("stability", THREE, "--from", saved, "--format", "json", "-q", "-e", "1")
    doc = documents.loads(again.stdout)
    assert again.exit_code == 1 and doc["complete"] is False and doc["complete_searched"] is True
    assert doc["schema"] == "nbody-eq/stability/3"
