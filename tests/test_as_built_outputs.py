"""Issue 20, the outputs of the mechanism as built: JSON per equilibrium and joint (angles, spring and
constraint torques, force), the table's joint column, exit code 1 (not certified), sweeps over
``rest`` and ``stiffness``, and verdicts confirmed by the oracle's constrained nonlinear simulator."""

from __future__ import annotations

import numpy as np
import pytest
import yaml
from click.testing import CliRunner

from nbody_eq.cli import main
from nbody_eq.config import parse_config
from nbody_eq.equilibria.enumerate import solve
from nbody_eq.model import System
from nbody_eq.render import documents

PANEL = {
    "name": "bus-panel",
    "bodies": [{"name": "bus", "mass": 10, "inertia": [3.0, 4.0, 5.0]},
               {"name": "panel", "mass": 1, "shape": {"box": [0.05, 2.0, 1.0]}}],
    "joints": [{"name": "sada", "bodies": ["bus", "panel"], "points": [[0, 1, 0], [0, -1.1, 0]],
                "type": "hinge", "axis": [0, 1, 0], "built": np.eye(3).tolist(), "stiffness": 0.4,
                "rest": 20}],
}


def write(tmp_path, cfg: dict, name: str = "panel.yaml"):
    path = tmp_path / name
    path.write_text(yaml.safe_dump(cfg))
    return path


@pytest.mark.slow
def test_json_and_table_carry_the_joints(tmp_path) -> None:
    from nbody_eq.render.tables import solve_table

    path = write(tmp_path, PANEL)
    out = tmp_path / "out.json"
    run = CliRunner().invoke(main, ["solve", str(path), "--format", "json", "-o", str(out)])
    assert run.exit_code == 0  # proven complete (the reduced branch and prune over the hinge angle)
    doc = documents.loads(out.read_text())
    assert doc["complete"] is True and doc["proven"] is True and doc["scope"][0]["family"] == "as built"
    for e in doc["equilibria"]:
        (j,) = e["joints"]
        assert set(j) >= {"angles_deg", "spring_torque", "constraint_torque", "force"}
        strain = (np.radians(j["angles_deg"][0] - 20.0) + np.pi) % (2 * np.pi) - np.pi
        assert j["spring_torque"][0] == pytest.approx(-0.4 * strain, abs=1e-9)
    table = solve_table(doc)
    assert "joints as built" in table and "sada: " in table


def stable_angles(cfg: dict) -> list[float]:
    result = solve(System.from_config(parse_config(cfg)))
    return sorted(e.joints[0]["angles_deg"][0] for e in result.equilibria if e.verdict == "stable")


@pytest.mark.slow
def test_the_stable_panel_follows_the_preload() -> None:
    """The gravity gradient pulls the panel towards an orbit axis, the spring towards its rest: the
    equilibrium angle lies between, and moves with the preload."""
    low, high = ({**PANEL, "joints": [{**PANEL["joints"][0], "rest": r}]} for r in (10, 40))
    a, b = stable_angles(low), stable_angles(high)
    assert a and len(a) == len(b)
    assert all(y > x for x, y in zip(a, b, strict=True))


@pytest.mark.parametrize("vary", ["joints.sada.rest=0:40:2",
                                  pytest.param("joints.sada.stiffness=0.2:0.8:2", marks=pytest.mark.slow)])
def test_sweep_over_rest_and_stiffness(tmp_path, vary: str) -> None:
    path = write(tmp_path, PANEL)
    out = tmp_path / "sweep.json"
    run = CliRunner().invoke(main, ["sweep", str(path), "--vary", vary, "--format", "json", "-o", str(out)])
    assert run.exit_code == 0, run.output  # every sample proven complete
    doc = documents.loads(out.read_text())
    totals = [s["total"] for s in doc["samples"]]
    assert len(totals) == 2 and min(totals) > 0
    assert all(s["complete"] is True for s in doc["samples"])


@pytest.mark.slow
def test_a_sweep_passes_its_proof_budget_to_every_sample(tmp_path) -> None:
    """--proof-budget reaches each sample's solve: one box cannot prove the panel preloaded to 20° or 40°
    complete (at 0° it can: one zero per assignment), so every sample is incomplete (exit 1), the
    search's points still counted, and the header says so."""
    path = write(tmp_path, PANEL)
    out = tmp_path / "sweep.json"
    run = CliRunner().invoke(main, ["sweep", str(path), "--vary", "joints.sada.rest=20:40:2", "--no-events",
                                    "--proof-budget", "1", "--format", "json", "-o", str(out)])
    assert run.exit_code == 1, run.output
    doc = documents.loads(out.read_text())
    assert doc["settings"]["proof_budget"] == 1
    assert all(s["status"] == "incomplete" and s["total"] > 0 for s in doc["samples"])


@pytest.mark.slow
def test_verdicts_confirmed_by_the_constrained_simulator() -> None:
    oracle = pytest.importorskip("tests.oracles.as_built")
    system = System.from_config(parse_config(PANEL))
    result = solve(system)
    theirs = oracle.AsBuilt(PANEL)
    from nbody_eq.model.as_built import Mechanism

    mech = Mechanism(system)
    checked = set()
    for e in result.equilibria:
        if e.verdict not in ("stable", "unstable") or e.verdict in checked:
            continue
        state = mech.state_from_attitudes(e.rotations[None])
        conf = theirs.at(state.root[0], state.angles[0])
        run = oracle.simulate(theirs, conf, orbits=3.0, size=1e-6, damping=False)
        if e.verdict == "stable":
            assert not run.escaped and run.deviation.max() < 1e-3
        else:
            assert run.escaped or run.deviation.max() > 1e-3
        checked.add(e.verdict)
    assert checked == {"stable", "unstable"}


def test_the_detailed_report_covers_the_mechanism_as_built_but_not_the_ball_joint_options() -> None:
    """The report of the mechanism as built (tests/test_as_built_report.py checks its numbers); the
    options that rebuild joints or look for a spring are the ball-joint report's and are refused."""
    from nbody_eq.api import analyse
    from nbody_eq.errors import UsageError
    from nbody_eq.stability import mechanisms_of

    system = System.from_config(parse_config(PANEL))
    level = np.array([np.eye(3), np.eye(3)])  # zero drive angle: the spring, preloaded to 20°, is loaded
    report = analyse(system, level).as_dict()
    assert report["as_built"]["coordinates"] == ["bus.x1", "bus.x2", "bus.x3", "sada"]
    assert report["as_built"]["residual"] > 1e-3  # not an equilibrium, and the report says so
    with pytest.raises(UsageError, match="--min-stiffness: not available for the mechanism as built"):
        analyse(system, level, min_stiffness="sada")
    with pytest.raises(UsageError, match="--joint: not available for the mechanism as built"):
        analyse(system, level, mechanisms=mechanisms_of(system))
    bent = level.copy()
    bent[1] = np.array([[1.0, 0, 0], [0, 0, -1], [0, 1, 0]])  # a turn about e1: the hinge cannot take it
    with pytest.raises(UsageError, match="not a configuration of the mechanism as built"):
        analyse(system, bent)


def test_a_saved_result_belongs_to_one_build() -> None:
    """A different preload or mounting is another system: a saved result is not reused for it."""
    from nbody_eq.render.documents import fingerprint

    base = fingerprint(System.from_config(parse_config(PANEL)))
    for change in ({"rest": 25}, {"built": {"axis": [0, 1, 0], "angle": 5}}):
        cfg = {**PANEL, "joints": [{**PANEL["joints"][0], **change}]}
        assert fingerprint(System.from_config(parse_config(cfg))) != base
