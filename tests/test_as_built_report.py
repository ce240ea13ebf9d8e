"""The detailed stability report of the mechanism as built (issue 20), against independent derivations:

- its Hessian of V is the second difference of the oracle's potential (tests/oracles/as_built.py: the
  system's second moment walked from the root, no A matrix) at the oracle's own critical points;
- its roots with the dampers are those of a linear fit of the oracle's nonlinear simulation (Kane's
  equations) near a stable equilibrium;
- its joint reactions (moment, spring torque, constraint torque across the axes, force) are the
  Newton–Euler balance of the bodies beyond each joint, computed here from the oracle's kinematics;
- a change of units (mass ×1e6, length ×1e-3, orbit rate ×0.5) leaves equilibria, ids and verdicts
  alone and scales the loads by mass·length²·ω0² (torques) and mass·length·ω0² (forces);
- the command: ids and verdicts those of ``solve``, ``--equilibrium`` selection, the table, and the
  options that do not apply refused before any work.
"""

from __future__ import annotations

import functools
import json
from pathlib import Path

import numpy as np
import pytest
import yaml
from oracles.as_built import X3, AsBuilt, critical_points, simulate
from test_as_built_oracle import random_config

import nbody_eq
from nbody_eq.config import parse_config
from nbody_eq.model import System
from nbody_eq.render import documents
from nbody_eq.stability.as_built_report import analyse_as_built

ROOT = Path(__file__).resolve().parent.parent
OMEGA = np.array([0.0, 1.0, 0.0])  # the orbit frame's rate (ω0 = 1) about x2

# a bus with a panel on a sprung, damped drive about the bus's e2 axis (built: the panel's e1 along the
# bus's e2), its joint off the principal planes so that the hinge carries a torque across its axis
PANEL = {"name": "panel-drive",
         "bodies": [{"name": "bus", "mass": 5.0, "shape": {"box": [1.0, 1.4, 0.7]}},
                    {"name": "panel", "mass": 1.0, "shape": {"box": [2.0, 1.0, 0.05]}}],
         "joints": [{"name": "drive", "bodies": ["bus", "panel"], "points": [[0.1, 0.7, 0.05], [-1.2, 0, 0]],
                     "type": "hinge", "axis": [0, 1, 0], "built": [[0, -1, 0], [1, 0, 0], [0, 0, 1]],
                     "rest": 10, "stiffness": 2.0, "damping": 0.5}]}


def system_of(cfg: dict) -> System:
    return System.from_config(parse_config(cfg))


def oracle_points(cfg: dict, starts: int = 120, seed: int = 1):
    """The oracle's critical points of V and their body attitudes."""
    mech = AsBuilt(cfg)
    crit = critical_points(mech, starts, seed=seed)
    return mech, crit, mech.kinematics(crit.conf)[0]


@functools.cache
def random_mechanism(seed: int, kinds: tuple[str, ...]):
    """A random mechanism (tests/test_as_built_oracle.py), some of its critical points by the oracle."""
    cfg = random_config(np.random.default_rng(seed), list(kinds))
    return (cfg, *oracle_points(cfg, starts=24))


def second_difference(mech: AsBuilt, conf, h: float = 1e-4) -> np.ndarray:
    """∂²V/∂x_a∂x_b in the oracle's local coordinates at one configuration, by second differences of V."""
    d = mech.dof
    E = np.eye(d) * h
    V = lambda x: float(mech.potential(mech.moved(conf, x)))  # noqa: E731
    H = np.zeros((d, d))
    for a in range(d):
        for b in range(a, d):
            H[a, b] = H[b, a] = (V(E[a] + E[b]) - V(E[a] - E[b]) - V(E[b] - E[a]) + V(-E[a] - E[b])) / (4 * h * h)
    return H


# ------------------------------------------------------------------------------- the matrices
MECHANISMS = [(5, ("hinge", "universal")), (6, ("hinge", "ball", "hinge"))]


@pytest.mark.parametrize(("seed", "kinds"), MECHANISMS)
def test_hessian_is_the_second_difference_of_the_oracle_potential(seed: int, kinds: tuple[str, ...]) -> None:
    """At critical points the oracle finds on random mechanisms (built hinges, universal and ball joints,
    preloaded springs), the report's Hessian in root attitude × joint coordinates is the second difference
    of the oracle's V — and its coordinates are the oracle's, in the same order."""
    cfg, mech, crit, R = random_mechanism(seed, kinds)
    assert len(crit) >= 4
    system = system_of(cfg)
    for e in range(3):
        report = analyse_as_built(system, R[e])
        ours = np.asarray(report["as_built"]["hessian"])
        theirs = second_difference(mech, crit.conf[e])
        assert ours.shape == (mech.dof, mech.dof)
        assert np.abs(ours - theirs).max() < 1e-5 * np.abs(theirs).max()
        # the γ eigenvalues and the verdict's negative modes are those of this matrix
        ev = np.linalg.eigvalsh(theirs)
        assert np.allclose(report["gamma_eigenvalues"], ev, atol=1e-5 * np.abs(ev).max())
        assert report["stability"]["negative_modes"] == int(crit.index[e])


def fitted_roots(run, dt: float) -> np.ndarray:
    """Continuous-time eigenvalues of the best linear map y_{k+1} = Φ y_k over a trajectory's samples."""
    Y = run.y.T
    Phi = Y[:, 1:] @ np.linalg.pinv(Y[:, :-1])
    return np.log(np.linalg.eigvals(Phi).astype(complex)) / dt


@pytest.mark.parametrize("damping", [True, pytest.param(False, marks=pytest.mark.slow)])
def test_roots_are_those_of_a_linear_fit_of_the_nonlinear_motion(damping: bool) -> None:
    """Near a stable equilibrium (the oracle's minimum of V) the oracle's simulation of the constrained
    mechanism, started 1e-4 off, is linear; the eigenvalues of the fitted one-step map are the report's
    roots with the dampers (``damped_eigenvalues``) or, without them, its undamped pencil."""
    cfg = PANEL if damping else {**PANEL, "joints": [{**PANEL["joints"][0], "damping": 0.0}]}
    mech, crit, R = oracle_points(cfg, starts=100, seed=7)
    e = int(np.flatnonzero(crit.index == 0)[0])
    report = analyse_as_built(system_of(cfg), R[e])
    assert report["stability"]["verdict"] == "stable"
    key = report["as_built"]["damped_eigenvalues"] if damping else report["pencil"]["eigenvalues"]
    ours = np.array([complex(*z) for z in key])
    assert len(ours) == 2 * mech.dof
    samples, span = 48, 4.0  # time in units of 1/ω0: the slowest mode turns 2.5 rad within the span
    rng = np.random.default_rng(11)
    y0 = rng.normal(size=2 * mech.dof) * 1e-5
    run = simulate(mech, crit.conf[e], orbits=span / (2 * np.pi), y0=y0, limit=np.inf, damping=damping,
                   samples=samples)
    fit = fitted_roots(run, span / (samples - 1))
    scale = np.abs(ours).max()
    assert np.abs(ours * span / samples).max() < np.pi  # no aliasing of the fastest mode
    gaps = np.abs(ours[:, None] - fit[None]).min(axis=1)
    assert gaps.max() < 2e-4 * scale, (ours, fit)
    if damping:
        assert report["as_built"]["asymptotically_stable"] and report["as_built"]["max_real_part"] < 0


# ------------------------------------------------------------------------------- joint reactions
def newton_euler(mech: AsBuilt, conf, joint: str) -> tuple[np.ndarray, np.ndarray]:
    """(moment about the joint point, force) the joint exerts on the bodies beyond it (seen from the root)
    at a configuration at rest in the orbit frame (units ω0 = 1): minus the tidal forces and the gravity-
    gradient torques on them, plus their accelerations' and angular-momentum rates' (Ω × J Ω) demand."""
    R, r = mech.kinematics(conf)
    beyond = mech._beyond()[joint]
    j, near = next((j, i) for j, i, _ in mech.walk if j.name == joint)
    p = r[near] + R[near] @ (j.points[0] if near == j.first else j.points[1])
    moment, force = np.zeros(3), np.zeros(3)
    for k in beyond:
        m, J = mech.masses[k], R[k] @ mech.inertias[k] @ R[k].T
        tidal = m * (3 * (r[k] @ X3) * X3 - r[k])
        demand = m * np.cross(OMEGA, np.cross(OMEGA, r[k])) - tidal  # m a − F on body k
        force += demand
        moment += np.cross(r[k] - p, demand) + np.cross(OMEGA, J @ OMEGA) - 3 * np.cross(X3, J @ X3)
    return moment, force


@pytest.mark.parametrize(("seed", "kinds"), MECHANISMS)
def test_joint_reactions_are_the_newton_euler_balance_of_the_bodies_beyond(seed: int, kinds) -> None:
    """At the oracle's critical points: the report's moment per joint is the one the Newton–Euler balance
    of the bodies beyond it needs; along the free axes it is the spring torque −k (θ − rest) (θ from the
    oracle's coordinates), across them the constraint torque; the force is the balance's force."""
    cfg, mech, crit, R = random_mechanism(seed, kinds)
    system = system_of(cfg)
    loaded = 0.0
    for e in range(4):
        joints = analyse_as_built(system, R[e])["as_built"]["joints"]
        for j, row in zip(mech.joints, joints, strict=True):
            moment, force = newton_euler(mech, crit.conf[e], j.name)
            size = max(np.abs(moment).max(), 1e-3 * mech.scale)
            assert np.abs(np.asarray(row["moment"]) - moment).max() < 1e-7 * size
            assert np.abs(np.asarray(row["force"]) - force).max() < 1e-7 * max(np.abs(force).max(), mech.scale)
            axes = np.asarray(row["axes"])
            if j.kind in ("hinge", "universal"):
                strain = (crit.conf.angles[e, j.angles] - j.rest + np.pi) % (2 * np.pi) - np.pi
                assert np.allclose(row["spring_torque"], axes @ moment, atol=1e-7 * size)
                assert np.allclose(row["spring_torque"], -j.k * strain, atol=1e-7 * size)
                across = moment - axes.T @ (axes @ moment)
                assert np.abs(np.asarray(row["constraint_torque"]) - across).max() < 1e-7 * size
                assert row["constraint_torque_norm"] == pytest.approx(np.linalg.norm(across), abs=1e-7 * size)
                loaded = max(loaded, np.linalg.norm(across) / size)
            else:  # a ball carries no torque but its spring's
                assert np.abs(row["constraint_torque"]).max() == 0.0
    assert loaded > 1e-2  # the hinges did carry a torque across their axes somewhere


# ------------------------------------------------------------------------------------------ units
def rescaled(cfg: dict, mass: float, length: float, rate: float) -> dict:
    """The same satellite in other units: masses ×mass, lengths ×length, the orbit rate ×rate (its period
    ÷rate), springs ×mass·length²·rate², dampers ×mass·length²·rate."""
    out = yaml.safe_load(yaml.safe_dump(cfg))
    for body in out["bodies"]:
        body["mass"] *= mass
        if "inertia" in body:
            body["inertia"] = (np.asarray(body["inertia"], float) * mass * length**2).tolist()
        if "shape" in body:
            (kind, size), = body["shape"].items()
            body["shape"] = {kind: {k: v * length for k, v in size.items()} if isinstance(size, dict)
                             else [x * length for x in size]}
    torque = mass * length**2 * rate**2
    for joint in out["joints"]:
        joint["points"] = (np.asarray(joint["points"], float) * length).tolist()
        for key, factor in (("stiffness", torque), ("damping", torque / rate)):
            if key in joint:
                joint[key] = (np.asarray(joint[key], float) * factor).tolist()
    orbit = out["orbit"]
    if "period" in orbit:
        orbit["period"] = float(orbit["period"]) / rate
    else:  # ω0² = μ / r³
        orbit["radius"] = float(orbit["radius"]) * rate ** (-2 / 3)
    return out


def reports(cfg: dict, every: int, budget: int | None = None):
    """The solve of ``cfg`` (its proof of completeness spending at most ``budget`` boxes) and the reports
    of every ``every``-th of its equilibria."""
    system = system_of(cfg)
    result = nbody_eq.solve(system, proof_budget=budget)
    return result, [nbody_eq.analyse(system, e).as_dict() for e in result.equilibria[::every]]


def check_units(cfg: dict, mass: float = 1e6, length: float = 1e-3, rate: float = 0.5, every: int = 1,
                budget: int | None = None) -> None:
    base, base_reports = reports(cfg, every, budget)
    other, other_reports = reports(rescaled(cfg, mass, length, rate), every, budget)
    assert base.complete == other.complete
    assert [e.id for e in base.equilibria] == [e.id for e in other.equilibria]
    torque, force = mass * length**2 * rate**2, mass * length * rate**2
    w0 = system_of(cfg).mean_motion
    for a, b in zip(base.equilibria, other.equilibria, strict=True):
        assert np.abs(np.asarray(a.rotations) - np.asarray(b.rotations)).max() < 1e-7
        assert a.stability.verdict == b.stability.verdict
    for a, ra, rb in zip(base.equilibria[::every], base_reports, other_reports, strict=True):
        assert a.stability.verdict.value == ra["stability"]["verdict"] == rb["stability"]["verdict"]
        assert ra["stability"]["negative_modes"] == rb["stability"]["negative_modes"]
        # frequencies in ω0 stay, in Hz they follow the orbit rate
        assert np.allclose(ra["pencil"]["frequencies"], rb["pencil"]["frequencies"], rtol=1e-6, atol=1e-9)
        assert np.allclose(np.asarray(ra["pencil"]["frequencies_hz"]) * rate, rb["pencil"]["frequencies_hz"],
                           rtol=1e-6, atol=1e-9 * w0)
        ha, hb = (np.asarray(r["as_built"]["hessian_si"]) for r in (ra, rb))
        assert np.abs(ha * torque - hb).max() < 1e-6 * np.abs(hb).max()
        for ja, jb in zip(ra["as_built"]["joints"], rb["as_built"]["joints"], strict=True):
            assert np.allclose(ja["angles_deg"] or ja["rotation_deg"], jb["angles_deg"] or jb["rotation_deg"],
                               atol=1e-6)
            big = np.abs(ha).max() * torque  # the gravity-gradient stiffness × 1 rad: the torques' scale
            for key in ("moment", "spring_torque", "constraint_torque"):
                assert np.allclose(np.asarray(ja[key]) * torque, jb[key], rtol=1e-6, atol=1e-7 * big), key
            assert np.allclose(np.asarray(ja["force"]) * force, jb["force"], rtol=1e-6,
                               atol=1e-7 * big * force / torque / system_of(cfg).length_scale)


@pytest.mark.slow
def test_a_change_of_units_scales_the_loads_and_nothing_else() -> None:
    """A bus with a preloaded panel drive (SI, a 90-minute orbit) written with masses ×1e6, lengths
    ×1e-3 and an orbit turning half as fast (springs and dampers in step): the same equilibria, ids
    and verdicts; torques ×mass·length²·ω0², forces ×mass·length·ω0², frequencies in Hz ×rate (the
    reports of every fourth equilibrium compared; the shipped configs, all of them, with -m slow)."""
    check_units({**PANEL, "joints": [{**PANEL["joints"][0], "stiffness": 2e-5, "damping": 1e-3}],
                 "orbit": {"period": 5400}}, every=4)


@pytest.mark.slow
@pytest.mark.parametrize(("name", "budget"), [("bus-arrays-as-built.yaml", None),  # proven: 7 s a solve
                                              ("bus-two-arrays.yaml", 1)])  # the search's way: 66 s proven
def test_a_change_of_units_on_the_shipped_as_built_configs(name: str, budget: int | None) -> None:
    check_units(yaml.safe_load((ROOT / "configs" / name).read_text()), budget=budget)


# ------------------------------------------------------------------------------------ the command
def run(*args: str):
    """The command in this process (click's runner: exit code, stdout and stderr apart)."""
    from click.testing import CliRunner

    from nbody_eq.cli import main

    return CliRunner().invoke(main, list(args))


@pytest.fixture(scope="module")
def panel_file(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("asreport") / "panel.yaml"
    path.write_text(yaml.safe_dump({**PANEL, "joints": [{**PANEL["joints"][0], "stiffness": 2e-5,
                                                         "damping": 1e-3}],
                                    "orbit": {"period": 5400}}))
    return path


@pytest.mark.slow
def test_the_command_reports_solves_ids_and_verdicts_with_units(panel_file: Path) -> None:
    solved = documents.loads(run("solve", str(panel_file), "--format", "json").stdout)
    doc = documents.loads(run("stability", str(panel_file), "--format", "json").stdout)
    assert doc["schema"] == "nbody-eq/stability/3"
    assert [e["id"] for e in doc["equilibria"]] == [e["id"] for e in solved["equilibria"]]
    assert [e["stability"]["verdict"] for e in doc["equilibria"]] == [e["verdict"] for e in solved["equilibria"]]
    for ours, theirs in zip(doc["equilibria"], solved["equilibria"], strict=True):
        ab = ours["as_built"]
        assert ab["coordinates"] == ["bus.x1", "bus.x2", "bus.x3", "drive"]
        assert ab["units"]["torque"] == "N·m" and ab["units"]["force"] == "N"
        assert ab["springs_si"] == [0.0, 0.0, 0.0, pytest.approx(2e-5)]
        w2, length = doc["mean_motion"] ** 2, nbody_eq.load_system(str(panel_file)).length_scale
        assert ab["scales"] == {"torque": pytest.approx(w2 * 6.0 * length**2),  # total mass 6
                                "force": pytest.approx(w2 * 6.0 * length)}
        for key in ("angles_deg", "spring_torque", "constraint_torque"):  # the loads solve lists
            assert np.allclose(ab["joints"][0][key], theirs["joints"][0][key], rtol=1e-6, atol=1e-15)
        ev = np.linalg.eigvalsh(np.asarray(ab["hessian"]))
        assert np.allclose(ours["gamma_eigenvalues"], ev, atol=1e-9 * np.abs(ev).max())
    stable = next(e["id"] for e in solved["equilibria"] if e["verdict"] == "stable")
    table = run("stability", str(panel_file), "-e", stable[1:].lstrip("0"))
    assert table.exit_code == 0  # proven complete: the reduced branch and prune over the drive angle
    assert f"{stable}  [" in table.stdout and table.stdout.count("verdict:") == 1
    for words in ("mechanism as built: 4 coordinates (bus.x1, bus.x2, bus.x3, drive)",
                  "Hessian of V, springs included [N·m/rad]:", "gyroscopic matrix [N·m·s/rad]:",
                  "drive k = 2e-05, c = 0.001", "roots of the linearisation [ω0]:", "(asymptotically stable)",
                  "torques [N·m], forces [N]", "constraint torque (across axes)"):
        assert words in table.stdout, words


@pytest.mark.parametrize("option", [["--joint", "drive=hinge,axis=0:1:0"], ["--min-stiffness", "drive"]])
def test_options_of_the_ball_joint_report_are_refused_before_the_solve(panel_file: Path, option) -> None:
    out = run("stability", str(panel_file), *option)
    assert out.exit_code == 2 and out.stdout == ""
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("nbody-eq: error: ")
    assert f"{option[0]}: not available for the mechanism as built" in lines[0]
    assert "Traceback" not in out.stderr


@pytest.mark.slow
def test_modes_are_the_bodies_motions_of_each_root(panel_file: Path) -> None:
    """``--modes``: one shape per conjugate pair, φ per body; the panel's φ minus the bus's is a turn
    about the drive's axis only (the hinge allows nothing else)."""
    system = nbody_eq.load_system(str(panel_file))
    result = nbody_eq.solve(system)
    eq = next(e for e in result.equilibria if e.stability.verdict.value == "stable")
    report = nbody_eq.analyse(system, eq, modes=True).as_dict()
    axis = np.asarray(report["as_built"]["joints"][0]["axes"][0])
    assert len(report["modes"]) == len(report["pencil"]["frequencies"]) == 4
    for mode in report["modes"]:
        phi = {b: np.array([complex(*z) for z in v]) for b, v in mode["shape"].items()}
        relative = phi["panel"] - phi["bus"]
        assert np.abs(relative - axis * (axis @ relative)).max() < 1e-9


@pytest.fixture(scope="module")
def panel_saved(panel_file: Path, tmp_path_factory) -> tuple[Path, dict]:
    saved = tmp_path_factory.mktemp("asreport-saved") / "panel.json"
    assert run("solve", str(panel_file), "--format", "json", "-o", str(saved)).exit_code == 0  # proven
    return saved, documents.loads(saved.read_text())


@pytest.mark.slow
def test_a_saved_as_built_result_is_read_back_with_its_ids_verdicts_loads_and_proofs(
        panel_file: Path, panel_saved) -> None:
    """``--from`` on a document of the mechanism as built: every equilibrium is verified against the
    config (a state of the built joints, a critical point of V), proven again and judged again; the
    re-rendered document lists the same ids, verdicts, certificates and joint loads."""
    saved, before = panel_saved
    out = run("solve", str(panel_file), "--from", str(saved), "--format", "json")
    assert out.exit_code == 0  # as complete as it was
    after = documents.loads(out.stdout)
    assert [e["id"] for e in after["equilibria"]] == [e["id"] for e in before["equilibria"]]
    for a, b in zip(before["equilibria"], after["equilibria"], strict=True):
        assert (a["verdict"], a["families"], a["multiplicity"], a["interference"]) == \
            (b["verdict"], b["families"], b["multiplicity"], b["interference"])
        assert a["certificate"] == b["certificate"]  # each point proven again, in the same box
        assert np.allclose(a["joints"][0]["angles_deg"], b["joints"][0]["angles_deg"], atol=1e-8)
        assert np.allclose(a["joints"][0]["constraint_torque"], b["joints"][0]["constraint_torque"],
                           rtol=1e-6, atol=1e-15)
    assert after["scope"] == before["scope"] and after["summary"] == before["summary"]
    # stability --from: the same equilibria and verdicts as without
    fresh = documents.loads(run("stability", str(panel_file), "--format", "json").stdout)
    reused = run("stability", str(panel_file), "--from", str(saved), "--format", "json")
    assert reused.exit_code == 0
    reused = documents.loads(reused.stdout)
    assert [(e["id"], e["stability"]["verdict"]) for e in reused["equilibria"]] == \
        [(e["id"], e["stability"]["verdict"]) for e in fresh["equilibria"]]
    for a, b in zip(fresh["equilibria"], reused["equilibria"], strict=True):
        assert np.allclose(a["stability"]["min_gamma_eigenvalue"], b["stability"]["min_gamma_eigenvalue"])


@pytest.mark.parametrize("tamper", ["across", "along", "verdict", "multiplicity"])
def test_a_tampered_as_built_result_is_refused_in_one_line(panel_file: Path, panel_saved, tmp_path: Path,
                                                           tamper: str) -> None:
    saved, doc = panel_saved
    doc = documents.loads(json.dumps(doc))
    e = doc["equilibria"][1]
    c, s_ = np.cos(0.01), np.sin(0.01)
    turn = {"across": [[c, -s_, 0], [s_, c, 0], [0, 0, 1]],  # about the panel's x3: across the hinge
            "along": [[1, 0, 0], [0, c, -s_], [0, s_, c]]}  # about its x1, the hinge axis (C ᵀ h = e1)
    if tamper in turn:
        e["rotations"][1] = (np.array(e["rotations"][1]) @ np.array(turn[tamper])).tolist()
    why = {"across": "its attitudes are not reachable through the joints as built",
           "along": "not an equilibrium of the mechanism as built (relative residual of grad V",
           "verdict": "is not the verdict of its attitude", "multiplicity": "has no free spin"}[tamper]
    if tamper == "verdict":
        e["verdict"] = "stable" if e["verdict"] != "stable" else "unstable"
    elif tamper == "multiplicity":
        e["multiplicity"] = "continuous"
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(doc))
    out = run("stability", str(panel_file), "--from", str(bad))
    assert out.exit_code == 2 and out.stdout == ""
    line = out.stderr.strip()
    assert "\n" not in line and line.startswith(f"nbody-eq: error: {bad}: equilibria[1]: ") and why in line


@pytest.mark.slow  # about 4–5 s: the continuum is also covered by test_as_built_certificate (slow)
def test_a_free_spin_is_removed_from_the_report_as_from_the_verdict() -> None:
    """A boom axisymmetric about its unsprung hinge turns freely: the report keeps the coordinate in its
    matrices (the Hessian's row and column of it vanish), removes it from γ's eigenvalues and the pencil
    (one coordinate fewer), names the boom, and its verdict is solve's."""
    cfg = {"bodies": [{"name": "bus", "mass": 10, "inertia": [3, 4, 5]},
                      {"name": "boom", "mass": 1, "shape": {"cylinder": {"radius": 0.05, "length": 2.0}}}],
           "joints": [{"name": "roll", "bodies": ["bus", "boom"], "points": [[1, 0, 0], [-1, 0, 0]],
                       "type": "hinge", "axis": [1, 0, 0], "built": np.eye(3).tolist()}]}
    system = system_of(cfg)
    result = nbody_eq.solve(system)
    for eq in result.equilibria[:4]:
        report = nbody_eq.analyse(system, eq, modes=True).as_dict()
        H = np.asarray(report["as_built"]["hessian"])
        assert H.shape == (4, 4) and np.abs(H[3]).max() < 1e-6 * np.abs(H).max()
        assert report["coordinates"] == {"free": 3, "removed_spins": ["boom"], "joints": "as built"}
        assert len(report["gamma_eigenvalues"]) == 3
        assert report["stability"]["verdict"] == eq.stability.verdict.value
        assert len(report["pencil"]["eigenvalues"]) == 6


@pytest.mark.slow
def test_the_readme_example_prints_what_the_readme_says() -> None:
    """README's worked example as built: every line it shows of ``stability -e E0013`` is printed, but
    for round-off-level numbers (1e-15 and below), which depend on the machine's arithmetic."""
    import re

    text = (ROOT / "README.md").read_text()
    command = "$ nbody-eq stability configs/bus-two-arrays.yaml -e E0013\n"
    shown = text[text.index(command) + len(command):].split("```")[0].splitlines()
    out = run("stability", str(ROOT / "configs" / "bus-two-arrays.yaml"), "-e", "E0013").stdout.splitlines()
    assert len(shown) >= 30
    for line in shown:
        if not re.search(r"e-(1[5-9]|[2-9]\d)", line):
            assert line in out, line
