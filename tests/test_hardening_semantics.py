"""Issue 21, items 4, 8 and 9: limits bound every family before the work, validate / solve / stability
agree on a universal joint in gimbal lock, and a family asked for but not searched is never complete."""

from __future__ import annotations

import json
from pathlib import Path

import click
import numpy as np
import pytest
from click.testing import CliRunner

from nbody_eq.cli import main
from nbody_eq.config import parse_yaml
from nbody_eq.equilibria import enumerate as enumeration
from nbody_eq.equilibria import spatial as spatial_module
from nbody_eq.model import System
from nbody_eq.render import documents

CONFIGS = Path(__file__).parent.parent / "configs"
PAPER = CONFIGS / "paper-3.3.yaml"
SINGLE = CONFIGS / "single-box.yaml"
SWEEP = ["sweep", str(SINGLE), "--vary", "bodies.box.mass=1:2:2", "--format", "json", "--quiet"]
# §3.3's boxes joined by a universal joint whose two axes are both the bodies' e3: in gimbal lock
# wherever the two boxes are aligned about e3 (48 of its 144 planar and collinear classes)
GIMBAL = """\
name: gimbal
bodies:
  - {name: box1, mass: 32.0, shape: {box: [8, 4, 1]}}
  - {name: box2, mass: 18.0, shape: {box: [6, 3, 1]}}
joints:
  - {name: j1, bodies: [box1, box2], points: [[4, 0, 0], [-3, 0, 0]], type: universal,
     axes: [[0, 0, 1], [0, 0, 1]], stiffness: 1}
"""
# four boxes in a chain, every joint point on the bodies' e1 axes, e3 normal to the planes: fast
CHAIN4 = "bodies:\n" + "".join(f"  - {{name: b{i}, mass: {2 + i}, shape: {{box: [{4 + i}, 2, 1]}}, "
                               "normal: [0, 0, 1]}\n"
                               for i in range(4)) + \
    "joints:\n" + "".join(f"  - {{bodies: [b{i}, b{i + 1}], points: [[{(4 + i) / 2}, 0, 0], "
                          f"[{-(5 + i) / 2}, 0, 0]]}}\n" for i in range(3))


def run(*args):
    return CliRunner().invoke(main, [str(a) for a in args])


def last_line(text: str) -> str:
    return text.strip().splitlines()[-1]


# ------------------------------------------------------------------------------------------ item 4
def test_item4_max_equilibria_bounds_the_spatial_family_before_the_work(monkeypatch):
    """--max-equilibria 1 listed 48 classes (the spatial family drew on no budget); now the spatial
    family is not searched because of the limit — decided from its generic root count before any path
    is tracked (the solver is never called) — and the scope, diagnostics and exit code say so."""
    def never(*args, **kwargs):
        raise AssertionError("the spatial family was solved although it cannot fit the limit")

    monkeypatch.setattr(spatial_module, "spatial_equilibria", never)
    result = run("solve", PAPER, "--max-equilibria", "200", "--format", "json", "--quiet")
    assert result.exit_code == 1, result.output
    doc = documents.loads(result.stdout)
    scope = {s["family"]: s for s in doc["scope"]}
    assert not scope["spatial"]["searched"] and "because of the limit" in scope["spatial"]["reason"]
    assert "its generic root count, 960 attitude tuples" in scope["spatial"]["reason"]  # n = 2
    assert not doc["complete"] and "3-D equilibria were not searched (because of the limit" in \
        doc["incompleteness"]
    assert any(d.startswith("spatial: not searched because of the limit") for d in doc["diagnostics"])
    tuples = sum(s["tuples"] for s in doc["summary"])
    assert 0 < tuples <= 200 and len(doc["equilibria"]) <= tuples  # the planar families fitted
    one = documents.loads(run("solve", PAPER, "--max-equilibria", "1", "--format", "json", "--quiet").stdout)
    assert len(one["equilibria"]) <= 1


def test_item4_the_spatial_bound_is_a_bound():
    """The bound the limit is checked against holds for what the spatial family then returns."""
    system = System.from_config(parse_yaml(PAPER.read_text()))
    bound = spatial_module.spatial_tuple_bound(system)
    assert bound == 960
    result = enumeration.solve(system, stability=False, max_equilibria=bound + 500)
    spatial_rows = [s for s in result.summary if s.family == "spatial"]
    assert spatial_rows and 0 < spatial_rows[0].solutions <= bound and result.complete


def float_options():
    """Every option of every command whose values are floats."""
    for name in main.list_commands(None):
        for p in main.get_command(None, name).params:
            kind = p.type
            if isinstance(kind, (click.types.FloatParamType, click.FloatRange)) or kind.name == "float":
                yield name, p


def test_item4_every_float_option_is_the_finite_float_type():
    """One parameter type for every float option (cli/options.py): NaN and inf are refused everywhere."""
    from nbody_eq.cli.options import FiniteFloat

    found = list(float_options())
    assert {("sweep", "event_tol"), ("shell", "g")} <= {(c, p.name) for c, p in found}
    wrong = [f"{c} --{p.name}" for c, p in found if not isinstance(p.type, FiniteFloat)]
    assert not wrong
    for _, p in found:
        for bad in ("nan", "inf", "-inf"):
            with pytest.raises(click.BadParameter, match="not finite"):
                p.type.convert(bad, p, None)


@pytest.mark.parametrize("value", ["nan", "inf"])
def test_item4_event_tol_refuses_nan_and_inf(value):
    result = run(*SWEEP, "--event-tol", value)
    assert result.exit_code == 2 and "--event-tol" in last_line(result.output)
    assert last_line(result.output).startswith("nbody-eq: error: ")


@pytest.mark.parametrize("gate, word", [("stable@5:1", "reversed"), ("stable@nan:1", "finite"),
                                        ("complete@1:inf", "finite")])
def test_item4_bad_gate_range_is_a_usage_error_up_front(gate, word):
    result = run(*SWEEP, "--require", gate)
    assert result.exit_code == 2 and word in last_line(result.output) and not result.stdout.strip()


def test_item4_empty_dask_scheduler_is_an_error():
    result = run(*SWEEP, "--dask-scheduler", "")
    assert result.exit_code == 2 and "--dask-scheduler" in last_line(result.output)
    assert not result.stdout.strip()  # no silent local run


# ------------------------------------------------------------------------------------------ item 8
@pytest.fixture(scope="module")
def gimbal(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("gimbal") / "gimbal.yaml"
    path.write_text(GIMBAL)
    return path


def locked(doc_equilibrium: dict) -> bool:
    """Independent of the library's check: box1's e3 parallel to box2's e3 in orbit axes."""
    R = np.array(doc_equilibrium["rotations"])
    return bool(np.linalg.norm(np.cross(R[0] @ [0, 0, 1], R[1] @ [0, 0, 1])) < 1e-9)


def test_item8_solve_gives_gimbal_locked_equilibria_an_undetermined_verdict(gimbal, tmp_path):
    """solve exited 1 with nothing written; now every equilibrium is listed, the locked ones (and only
    they) 'undetermined' with the reason, in JSON and in the table."""
    out = tmp_path / "eq.json"
    result = run("solve", gimbal, "--skip", "spatial", "--format", "json", "-o", out, "--quiet")
    assert result.exit_code == 1, result.output  # incomplete only because the 3-D family was skipped
    doc = documents.loads(out.read_text())
    assert doc["complete_searched"] and len(doc["equilibria"]) == 144
    lock = [locked(e) for e in doc["equilibria"]]
    assert sum(lock) == 48
    for e, is_locked in zip(doc["equilibria"], lock, strict=True):
        assert (e["verdict"] == "undetermined" and "gimbal lock" in e["stability"]["reason"]) == is_locked
        if is_locked:  # the ball-joint verdict beside it, as for any build whose class differs
            assert e["stability"]["ball_joint"]["verdict"] in ("stable", "unstable", "gyroscopic")
    table = run("solve", gimbal, "--skip", "spatial", "--all", "--wide", "--quiet")  # one line per row
    assert table.stdout.count("undetermined (ball joints:") == 48


@pytest.mark.slow
def test_item8_stability_lists_the_locked_equilibria_too(gimbal):
    result = run("stability", gimbal, "--skip", "spatial", "--format", "json", "--quiet")
    assert result.exit_code == 1, result.output
    doc = documents.loads(result.stdout)
    assert len(doc["equilibria"]) == 144 and not doc["diagnostics"]
    stuck = [e for e in doc["equilibria"] if locked(e)]
    assert len(stuck) == 48
    assert all(e["stability"]["verdict"] == "undetermined" and "gimbal lock" in e["stability"]["reason"]
               and "gimbal lock at j1" in e["coordinates"]["joints"] and "mechanisms" not in e
               for e in stuck)
    free = [e for e in doc["equilibria"] if not locked(e)]
    assert all(e["mechanisms"]["joints"][0]["type"] == "universal" for e in free)


def test_item8_validate_warns_and_the_joint_check_is_the_config_layers(gimbal, tmp_path):
    """validate said nothing; now it warns.  The same universal joint given with --joint is checked by
    the config layer exactly as in the file: accepted (not refused as 'parallel'), the same verdicts."""
    result = run("validate", gimbal)
    assert result.exit_code == 0 and "gimbal lock" in result.stderr and "joints[0].axes" in result.stderr
    plain = tmp_path / "plain.yaml"
    plain.write_text(GIMBAL.replace(", type: universal,\n     axes: [[0, 0, 1], [0, 0, 1]], stiffness: 1", ""))
    assert "gimbal" not in run("validate", plain).stderr
    by_file = json.loads(run("stability", gimbal, "--skip", "spatial", "--format", "json", "-q",
                             "-e", "1", "-e", "60").stdout)
    by_flag = json.loads(run("stability", plain, "--skip", "spatial", "--format", "json", "-q", "-e", "1",
                             "-e", "60", "--joint", "j1=universal,axes=0:0:1/0:0:1,k=1").stdout)
    assert [e["stability"] for e in by_flag["equilibria"]] == [e["stability"] for e in by_file["equilibria"]]
    bad = run("stability", plain, "--skip", "spatial", "-q", "--joint", "j1=universal,axes=0:0:1/0:0:1,k=-1")
    assert bad.exit_code == 2 and "expected a number >= 0" in last_line(bad.output)


# ------------------------------------------------------------------------------------------ item 9
def test_item9_a_family_asked_for_but_not_searched_is_never_complete(tmp_path):
    """solve chain4.yaml --family spatial --require complete exited 0 with complete: true and 0 spatial
    equilibria; now both gates fail and the document says why."""
    path = tmp_path / "chain4.yaml"
    path.write_text(CHAIN4)
    result = run("solve", path, "--family", "spatial", "--require", "complete", "--format", "json", "-q")
    assert result.exit_code == 3
    doc = documents.loads(result.stdout)
    assert doc["equilibria"] == [] and not doc["complete"] and not doc["complete_searched"]
    assert any("spatial: asked for (--family) but not searched (n = 4 > 3 bodies)" == d
               for d in doc["diagnostics"])
    assert "gate failed: complete: not complete: the 3-D equilibria were not searched" in result.stderr
    narrow = run("solve", path, "--family", "spatial", "--require", "complete:searched", "-q")
    assert narrow.exit_code == 3 and "gate failed: complete:searched" in narrow.stderr
