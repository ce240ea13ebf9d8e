"""Issue 21, items 2, 3 and 5: nothing read back is trusted, and usage errors come before the work.

- item 2: ``--from`` reads a saved solve document with the limits of a config file and re-verifies
  every equilibrium in it against the config (rotations, residual, families, verdict, interference);
- item 3: ``sweep --resume`` keeps no sample record that was edited or that recomputation contradicts;
- item 5: options that name a part of the system (joints, ids) are checked before the solve.
"""

import json
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

import nbody_eq as nq
from nbody_eq.cli import main
from nbody_eq.render import documents

CONFIGS = Path(__file__).parent.parent / "configs"
P33 = CONFIGS / "paper-3.3.yaml"  # two boxes with shapes: verdicts and interference pairs to tamper with
CHAIN3 = CONFIGS / "chain-3.yaml"  # three bodies: with --spatial its solve takes minutes


def run(*args):
    return CliRunner().invoke(main, [str(a) for a in args])


def one_line_error(r) -> str:
    """The last stderr line, checked to be the project's one-line error."""
    line = r.stderr.strip().splitlines()[-1]
    assert line.startswith("nbody-eq: error: "), r.stderr
    return line


# ------------------------------------------------------------------------------------------ item 2
@pytest.fixture(scope="module")
def saved33(tmp_path_factory):
    """A genuine solve document of paper-3.3 (planar and collinear families) and its parsed form."""
    result = nq.solve(nq.load_system(str(P33)), spatial=False)
    path = tmp_path_factory.mktemp("saved") / "p33.json"
    text = documents.dumps(documents.solve_dict(result))
    path.write_text(text)
    return path, json.loads(text)


def _rz(deg: float) -> np.ndarray:
    c, s = np.cos(np.radians(deg)), np.sin(np.radians(deg))
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def test_a_genuine_saved_document_is_reused_as_it_was_solved(saved33):
    path, doc = saved33
    r = run("stability", P33, "--from", path, "--format", "json", "-q")
    assert r.exit_code == 1, r.output  # saved without the 3-D family: incomplete, as it was solved
    out = json.loads(r.stdout)
    assert out["complete_searched"] and not out["complete"]
    assert [e["id"] for e in out["equilibria"]] == [e["id"] for e in doc["equilibria"]]
    assert [e["stability"]["verdict"] for e in out["equilibria"]] == [e["verdict"] for e in doc["equilibria"]]


@pytest.mark.parametrize("tamper, why", [
    ("stretch", "is not orthonormal"),
    ("mirror", "determinant"),
    ("turn", "not an equilibrium of this system"),
    ("verdict", "saved verdict 'stable' is not the verdict"),
    ("family", "families"),
    ("interference", "interference pairs"),
    ("duplicate", "listed twice"),
])
def test_item2_a_tampered_equilibrium_is_refused_naming_its_id_and_why(saved33, tmp_path, tamper, why):
    path, doc = saved33
    doc = json.loads(json.dumps(doc))
    k = 5
    e = doc["equilibria"][k]
    R = np.array(e["rotations"])
    if tamper == "stretch":  # one entry changed in the 4th digit
        R[0, 0, 0] *= 1.001
    elif tamper == "mirror":  # still orthonormal, but a reflection
        R[1] = -R[1]
    elif tamper == "turn":  # a proper rotation, 10° off the equilibrium
        R[0] = _rz(10.0) @ R[0]
    elif tamper == "verdict":  # an unstable one declared stable
        k = next(k for k, x in enumerate(doc["equilibria"]) if x["verdict"] == "unstable")
        e = doc["equilibria"][k]
        e["verdict"] = "stable"
    elif tamper == "family":
        e["families"] = ["planar-x2x3"] if "planar-x2x3" not in e["families"] else ["planar-x1x2"]
    elif tamper == "interference":
        e["interference"] = [] if e["interference"] else [["box1", "box2"]]
    elif tamper == "duplicate":
        k = k + 1
        doc["equilibria"][k]["id"] = e["id"]
        e = doc["equilibria"][k]
    e["rotations"] = R.tolist() if tamper in ("stretch", "mirror", "turn") else e["rotations"]
    bad = tmp_path / "tampered.json"
    bad.write_text(json.dumps(doc))
    r = run("stability", P33, "--from", bad, "-e", "E0001", "-q")  # any listed one is verified
    assert r.exit_code == 2, r.output
    line = one_line_error(r)
    assert str(bad) in line and f"equilibria[{k}]" in line and e["id"] in line and why in line, line


@pytest.mark.parametrize("literal", ["NaN", "Infinity", "-Infinity", "1e999"])
def test_item2_non_finite_numbers_are_refused(saved33, tmp_path, literal):
    path, _ = saved33
    text = path.read_text()
    first = text.index('"rotations": [')
    at = text.index("[", text.index("[", first + 14) + 1) + 1  # first number of the first rotation
    end = text.index(",", at)
    bad = tmp_path / "nan.json"
    bad.write_text(text[:at] + literal + text[end:])
    r = run("stability", P33, "--from", bad, "-q")
    assert r.exit_code == 2, r.output
    line = one_line_error(r)
    assert str(bad) in line and ("not a number" in line or "not a finite" in line), line


_REFUSALS = """
import json, sys, time
from click.testing import CliRunner
from nbody_eq.cli import main
import nbody_eq.cli.stability, nbody_eq.render.saved  # imported before the clock starts
out = []
for path in sys.argv[2:]:
    start = time.monotonic()
    r = CliRunner().invoke(main, ["stability", sys.argv[1], "--from", path, "-q"])
    out.append([r.exit_code, r.stderr, time.monotonic() - start, repr(r.exception)])
print(json.dumps(out))
"""


def test_item2_a_device_a_fifo_and_a_huge_file_are_refused_at_once(tmp_path):
    """Read with the config layer's limits: refused from what the file is, before reading it, each
    within a second (in a child process with a memory cap: a reader without limits blocks on the FIFO
    and never ends /dev/zero)."""
    fifo = tmp_path / "results.fifo"
    os.mkfifo(fifo)
    sparse = tmp_path / "huge.json"
    with open(sparse, "wb") as fh:
        fh.truncate(2 * 2**30)  # 2 GB, sparse: costs no disk
    cases = {"/dev/zero": "is a character device", str(fifo): "is a FIFO", str(sparse): "file is 2147483648 bytes, more than the limit"}
    cap = "import resource; resource.setrlimit(resource.RLIMIT_AS, (4 * 2**30, 4 * 2**30))\n"
    p = subprocess.run([sys.executable, "-c", cap + _REFUSALS, str(P33), *cases], capture_output=True, text=True,
                       timeout=60, stdin=subprocess.DEVNULL)
    assert p.returncode == 0, p.stderr[-2000:]
    for (path, why), (code, stderr, seconds, exc) in zip(cases.items(), json.loads(p.stdout), strict=True):
        assert code == 2, (path, stderr, exc)
        assert stderr.strip().startswith(f"nbody-eq: error: {path}: {why}") and stderr.count("\n") == 1, stderr
        assert seconds < 1.0


# ------------------------------------------------------------------------------------------ item 3
BOX = CONFIGS / "single-box.yaml"
SWEEP = ("sweep", BOX, "--vary", "bodies.bus.shape.box[0]=2.2:4.6:7", "--anchor-every", "4", "--format",
         "jsonl", "-q", "--no-spatial")  # anchors 0, 4, 6; a second per run


def _digest(header: dict, record: dict) -> str:
    """docs/sweep.md: SHA-256 of [header, record without its digest] as canonical JSON."""
    import hashlib

    body = {k: v for k, v in record.items() if k != "digest"}
    text = json.dumps([header, body], sort_keys=True, separators=(",", ":"), ensure_ascii=False)
    return hashlib.sha256(text.encode()).hexdigest()


@pytest.fixture(scope="module")
def full_sweep(tmp_path_factory):
    out = tmp_path_factory.mktemp("sweep") / "full.jsonl"
    r = run(*SWEEP, "-o", out)
    assert r.exit_code == 0, r.output
    return out.read_text().splitlines(keepends=True)


def _killed_after(lines, samples: int, edit) -> str:
    """The header and the first ``samples`` sample records (one of them changed by ``edit``), then half
    a line: what a killed run leaves, edited."""
    records = [json.loads(x) for x in lines[:1 + samples]]
    edit(records)
    return "".join(json.dumps(r, ensure_ascii=False) + "\n" for r in records) + lines[1 + samples][:20]


def _more_stable(record: dict) -> None:
    record["total"] += 1
    record["verdicts"]["stable"] += 1


def test_item3_resume_recomputes_an_edited_sample_and_what_follows(full_sweep, tmp_path):
    """Sample 1 edited (one more class, stable) in a file killed after sample 4: the resume would
    otherwise continue at the anchor 4 and keep samples 0..3 as they are."""
    part = tmp_path / "part.jsonl"
    part.write_text(_killed_after(full_sweep, 5, lambda rs: _more_stable(rs[2])))
    r = run(*SWEEP, "-o", part, "--resume")
    assert r.exit_code == 0, r.output
    assert "sample 1 does not match its digest" in r.stderr
    assert part.read_text().splitlines(keepends=True) == full_sweep  # counts and events as never edited


def _declared_stable(record: dict) -> None:
    """One unstable class declared stable, counts and points alike (a consistent forgery)."""
    point = next(p for p in record["points"] if p[2] == "unstable")
    point[2] = "stable"
    record["verdicts"]["unstable"] -= 1
    record["verdicts"]["stable"] += 1


def test_item3_a_record_that_does_not_add_up_is_not_kept_even_with_its_digest(full_sweep, tmp_path):
    """Sample 1 with one more stable class in its counts only, its digest made to match: its counts no
    longer match its points, so it and what follows are computed again."""
    def forge(rs):
        _more_stable(rs[2])
        rs[2]["digest"] = _digest(rs[0], rs[2])

    part = tmp_path / "part.jsonl"
    part.write_text(_killed_after(full_sweep, 5, forge))
    r = run(*SWEEP, "-o", part, "--resume")
    assert r.exit_code == 0, r.output
    assert "the record of sample 1 is inconsistent: its points are not its classes" in r.stderr
    assert part.read_text().splitlines(keepends=True) == full_sweep


def test_item3_a_resumed_sample_that_recomputation_contradicts_is_replaced(full_sweep, tmp_path):
    """Sample 4 forged consistently (an unstable class declared stable in its counts and points) and
    its digest made to match — what no check of the record can tell: it is the resume's anchor,
    computed again, and the recomputed record replaces it."""
    def forge(rs):
        _declared_stable(rs[5])
        rs[5]["digest"] = _digest(rs[0], rs[5])

    part = tmp_path / "part.jsonl"
    part.write_text(_killed_after(full_sweep, 5, forge))
    r = run(*SWEEP, "-o", part, "--resume")
    assert r.exit_code == 0, r.output
    got = [json.loads(x) for x in part.read_text().splitlines()]
    want = [json.loads(x) for x in full_sweep]
    assert got[:-1] == want[:-1]  # header, samples and events as never changed
    assert got[-1]["notes"] == ["sample 4: the file being resumed had another result; replaced by the "
                                "recomputed one"]
    assert {k: v for k, v in got[-1].items() if k != "notes"} == {k: v for k, v in want[-1].items()
                                                                    if k != "notes"}


def test_item3_every_streamed_sample_carries_the_digest_of_its_record(full_sweep):
    header = json.loads(full_sweep[0])
    samples = [json.loads(x) for x in full_sweep if '"record": "sample"' in x]
    assert len(samples) == 7 and all(s["digest"] == _digest(header, s) for s in samples)


# ------------------------------------------------------------------------------------------ item 5
@pytest.fixture
def no_solve(monkeypatch):
    """Any solve fails the test: the usage error must come before it."""
    from nbody_eq.cli import pipeline

    def refuse(*args, **kwargs):
        raise AssertionError("solved before the usage error was reported")

    monkeypatch.setattr(pipeline, "solve", refuse)


@pytest.mark.parametrize("args, why", [
    (("stability", CHAIN3, "--spatial", "--joint", "jX=ball"), "unknown joint 'jX' (joints: j1, j2)"),
    (("stability", CHAIN3, "--spatial", "--joint", "j1=hinge"), "a hinge needs 'axis'"),
    (("stability", CHAIN3, "--spatial", "--min-stiffness", "j9"), "unknown joint 'j9'"),
    (("stability", CHAIN3, "--spatial", "-e", "E00x1"), "'E00x1' is not an equilibrium id"),
    (("plot", CHAIN3, "--spatial", "-e", "0", "-o", "{tmp}/x.png"), "'0' is not an equilibrium id"),
    (("stability", CHAIN3, "--spatial", "--joint", "j1=ball", "--joint", "j1=hinge,axis=0:0:1"),
     "joint 'j1' is given twice"),
    (("stability", CHAIN3, "--from", "{tmp}/none.json", "--seed", "3"), "--seed has no effect with --from"),
    (("plot", CHAIN3, "--from", "{tmp}/none.json", "--skip", "collinear", "--stable", "-o", "{tmp}/x.png"),
     "--skip has no effect with --from"),
])
def test_item5_usage_errors_come_before_the_solve(no_solve, tmp_path, args, why):
    args = [str(a).replace("{tmp}", str(tmp_path)) for a in args]
    start = time.monotonic()
    r = run(*args)
    assert time.monotonic() - start < 2.0
    assert r.exit_code == 2, r.output
    assert why in one_line_error(r)


def test_item5_sweep_usage_errors_come_before_the_sweep(monkeypatch):
    from nbody_eq.sweep import run as sweep_run

    def refuse(*args, **kwargs):
        raise AssertionError("swept before the usage error was reported")

    monkeypatch.setattr(sweep_run, "run_sweep", refuse)
    r = run("sweep", CHAIN3, "--vary", "bodies.b3.mass=4:12:5", "--no-events", "--event-tol", "0.01")
    assert r.exit_code == 2, r.output
    assert one_line_error(r).endswith("--event-tol has no meaning with --no-events")


def test_item5_an_unknown_joint_with_a_slow_solve_is_reported_within_seconds():
    """The real command (no stand-in for the solver): three bodies with --spatial take minutes."""
    start = time.monotonic()
    p = subprocess.run([sys.executable, "-m", "nbody_eq", "stability", str(CHAIN3), "--spatial", "--joint",
                        "jX=ball"], capture_output=True, text=True, timeout=60, stdin=subprocess.DEVNULL)
    assert time.monotonic() - start < 5.0  # interpreter start-up included
    assert p.returncode == 2
    assert p.stderr.strip() == "nbody-eq: error: --joint: unknown joint 'jX' (joints: j1, j2)"
