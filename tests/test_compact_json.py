"""Issue 23, item 4: compact JSON. ``solve --format json`` (nbody-eq/solve/5) writes the equilibria as a
table — the column names once, every distinct verdict reason once, one row per equilibrium on one line —
so that configs/paper-3.3-all-branches.yaml (144 equilibria) takes at most 70 KB; nothing is rounded or
dropped (the table unpacks to exactly the solve/4 objects), and ``--from`` reads solve/5 and solve/4."""

import json
from pathlib import Path

import pytest
from click.testing import CliRunner

import nbody_eq as nq
from nbody_eq.cli import main
from nbody_eq.render import documents

ROOT = Path(__file__).parent.parent
P33 = ROOT / "configs" / "paper-3.3.yaml"
GOLDEN = ROOT / "tests" / "data" / "house_golden"  # the live CLI output: tests/test_house_byte_identical.py
MAX_BYTES = 70_000  # the target for paper-3.3-all-branches


def run(*args):
    return CliRunner().invoke(main, [str(a) for a in args])


def golden_text(name: str) -> str:
    """The ``solve --format json`` text of an example config, as the CLI writes it (its golden document,
    which tests/test_house_byte_identical.py holds equal to a live solve)."""
    return documents.dumps(json.loads((GOLDEN / f"{name}.json").read_text())["document"])


@pytest.fixture(scope="module")
def p33():
    """paper-3.3 solved without the spatial family (a fraction of a second): the in-memory document."""
    return documents.solve_dict(nq.solve(nq.load_system(str(P33)), spatial=False))


def test_paper_3_3_all_branches_is_at_most_70_kb_and_one_row_per_equilibrium():
    text = golden_text("paper-3.3-all-branches")
    assert len(text.encode()) <= MAX_BYTES
    raw = json.loads(text)
    table = raw["equilibria"]
    assert raw["schema"] == "nbody-eq/solve/5" and raw["total"] == len(table["rows"]) == 144
    lines = {line.strip().rstrip(",") for line in text.splitlines()}
    assert all(json.dumps(row, ensure_ascii=False) in lines for row in table["rows"])  # a row, one line
    assert len(set(table["reasons"])) == len(table["reasons"])  # each reason written once


@pytest.mark.slow  # 3 s: megabytes of JSON (tests/test_pack_keeps_every_value_exactly is the fast one)
def test_every_example_config_is_smaller_packed_and_unpacks_to_the_same_objects():
    """Packing is lossless: the unpacked document is the solve/4-form one, and writing that one out as
    objects (the old layout) is bigger for every example config."""
    for path in sorted(GOLDEN.glob("*.json")):
        packed = json.loads(path.read_text())["document"]
        doc = documents.unpack(packed)
        assert isinstance(doc["equilibria"], list) and len(doc["equilibria"]) == doc["total"], path.name
        assert documents.unpack(json.loads(documents.dumps(documents.pack(doc)))) == doc, path.name
        if len(doc["equilibria"]) > 1:
            assert len(documents.dumps(packed)) < len(documents.dumps(doc)), path.name


def test_pack_keeps_every_value_exactly(p33):
    text = documents.dumps(documents.pack(p33))
    back = documents.loads(text)
    assert back == p33  # == on floats: not one number changed (0 written as 0 is 0.0)
    cert = [e["certificate"] for e in back["equilibria"]]
    assert all(isinstance(c["radius"], float) for c in cert if c["radius"])  # bounds stay as written
    assert '"residual": 0.0' not in text and "0.0," not in text  # integral numbers without a fraction


def test_pack_of_irregular_records_groups_only_what_is_uniform():
    """Objects of differing keys stay objects in their cell; a ``reason`` at any depth is pooled; records
    of different keys are written as objects (no table)."""
    records = [
        {"id": "E0001", "stability": {"verdict": "stable", "reason": "r1", "ball_joint": None},
         "certificate": None, "extra": {"a": 1}},
        {"id": "E0002", "stability": {"verdict": "unstable", "reason": "r2",
                                      "ball_joint": {"verdict": "stable", "reason": "r1"}},
         "certificate": {"method": "none"}, "extra": {"b": 2.0}},
        {"id": "E0003", "stability": None, "certificate": {"method": "none"}, "extra": None},
    ]
    table = documents.equilibria_table(records)
    assert table["reasons"] == ["r1", "r2"]
    assert table["columns"] == ["id", {"stability": ["verdict", "reason", {"ball_joint": ["verdict", "reason"]}]},
                                {"certificate": ["method"]}, "extra"]
    assert table["rows"][1] == ["E0002", ["unstable", 1, ["stable", 0]], ["none"], {"b": 2.0}]
    assert documents.equilibria_records(table) == records
    assert documents.equilibria_table(records + [{"id": "E0004"}]) == records + [{"id": "E0004"}]
    assert documents.unpack({"equilibria": records}) == {"equilibria": records}  # solve/4 form: as it is
    assert documents.equilibria_records(documents.equilibria_table([])) == []  # nothing listed


def test_from_reads_solve_5_and_solve_4_and_reproduces_ids_and_verdicts(p33, tmp_path):
    new, old = tmp_path / "p33-5.json", tmp_path / "p33-4.json"
    new.write_text(documents.dumps(documents.pack(p33)))
    old.write_text(json.dumps({**p33, "schema": "nbody-eq/solve/4"}, indent=2, ensure_ascii=False))
    want = [(e["id"], e["verdict"]) for e in p33["equilibria"]]
    for saved in (new, old):
        r = run("stability", P33, "--from", saved, "--format", "json", "-q")
        assert r.exit_code == 1, r.output  # saved without the spatial family: incomplete, as solved
        got = json.loads(r.stdout)["equilibria"]
        assert [(e["id"], e["stability"]["verdict"]) for e in got] == want


@pytest.mark.parametrize("tamper, why", [
    (lambda t: t["rows"][3].pop(), "equilibria.rows[3]: expected a list of"),
    (lambda t: t["rows"][2][8].__setitem__(1, 99), "equilibria.rows[2].stability.reason: expected an index"),
    (lambda t: t.__setitem__("columns", "id"), "equilibria.columns: expected a list"),
    (lambda t: t.__setitem__("reasons", [1]), "equilibria.reasons: expected a list of strings"),
    (lambda t: t["columns"].__setitem__(1, "id"), "equilibria.columns: column 'id' listed twice"),
])
def test_from_refuses_a_malformed_table_in_one_line(p33, tmp_path, tamper, why):
    packed = documents.pack(p33)
    assert packed["equilibria"]["columns"][8] == {"stability": list(p33["equilibria"][0]["stability"])}
    tamper(packed["equilibria"])
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(packed))
    r = run("stability", P33, "--from", bad, "-q")
    assert r.exit_code == 2
    line = r.stderr.strip().splitlines()[-1]
    assert line.startswith(f"nbody-eq: error: {bad}") and why in line, r.stderr


def test_numbers_below_the_underflow_are_written_zero_and_others_keep_their_digits():
    """The left-overs of a quadratically converged iteration (1e-200 and below) differ with the batch's
    arithmetic (--jobs): they are written 0, while round-off-level numbers keep their 12 digits."""
    from nbody_eq.render.documents import number

    assert number(-2.13119735391e-255) == 0.0 and number(7.0e-264) == 0.0
    assert number(1.23456789012345e-17) == 1.23456789012e-17 and number(-3.0e-120) == -3.0e-120
