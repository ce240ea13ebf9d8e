"""Sweep building blocks, no sweeps: parameter addressing and ranges, the continuation's Jacobian and
corrector, class matching, coordinates."""

from pathlib import Path

import numpy as np
import pytest
import yaml

import nbody_eq as nq
from nbody_eq.errors import ConfigError, UsageError
from nbody_eq.model import so3
from nbody_eq.sweep import track
from nbody_eq.sweep.parameters import parse_vary, resolve, sample_system, with_values

CONFIGS = Path(__file__).parent.parent / "configs"


def raw(name):
    return yaml.safe_load((CONFIGS / name).read_text())


@pytest.mark.parametrize("address, path, value", [
    ("bodies.tip.mass", ("bodies", 2, "mass"), 10.0),
    ("bodies[2].mass", ("bodies", 2, "mass"), 10.0),
    ("bodies.bus.shape.box[1]", ("bodies", 0, "shape", "box", 1), 1.2),
    ("bodies.tip.shape.sphere.radius", ("bodies", 2, "shape", "sphere", "radius"), 0.15),
    ("joints.root.points[1][0]", ("joints", 0, "points", 1, 0), -5.0),
    ("orbit.period", ("orbit", "period"), 5800.0),
    ("joints.end.stiffness", ("joints", 1, "stiffness"), None),  # optional, absent from the file
])
def test_addresses_resolve_by_name(address, path, value):
    p, _, current = resolve(raw("dumbbell.yaml"), address)
    assert p == path and current == value


def test_unnamed_joints_are_addressed_by_default_name():
    p, field, current = resolve(raw("chain-3.yaml"), "joints.j2.points[0][0]")
    assert p == ("joints", 1, "points", 0, 0) and field == "joints[1].points[0][0]" and current == 3.0


@pytest.mark.parametrize("address, words", [
    ("bodies.tip.mas", ["'mas'", "did you mean 'mass'"]),
    ("bodies.tipp.mass", ["no body named 'tipp'", "'tip'"]),
    ("joints.root.points[2][0]", ["out of range", "2 entries"]),
    ("joints.root.points[1]", ["not a number", "[index]"]),
    ("bodies.bus.name", ["not a number"]),
    ("orbit.radius", ["no field 'radius'"]),
])
def test_bad_addresses_are_one_line_errors_naming_the_field(address, words):
    with pytest.raises(UsageError) as exc:
        parse_vary(f"{address}=1:2:3", raw("dumbbell.yaml"))
    text = str(exc.value)
    assert "\n" not in text and address in text
    for w in words:
        assert w in text


@pytest.mark.parametrize("rng, words", [
    ("1:2", "lo:hi:count"), ("1:2:0", "outside"), ("0:2:5:log", "lo > 0"), ("a:2:5", "not a number"),
    ("1:2:5:cubic", "lo:hi:count:log"), ("1:1:4", "lo equals hi"),
])
def test_bad_ranges(rng, words):
    with pytest.raises(UsageError, match=words):
        parse_vary(f"bodies.tip.mass={rng}", raw("dumbbell.yaml"))


def test_values_linear_and_log_and_the_files_sample():
    p = parse_vary("bodies.tip.mass=2:20:10", raw("dumbbell.yaml"))
    assert np.allclose(p.values, np.linspace(2, 20, 10)) and p.file_sample() == 4  # 2 + 4*2 = 10
    q = parse_vary("bodies.tip.mass=1:100:3:log", raw("dumbbell.yaml"))
    assert np.allclose(q.values, [1, 10, 100]) and q.file_sample() == 1


def test_a_sample_value_that_makes_the_file_invalid_names_the_field():
    r = raw("dumbbell.yaml")
    p = parse_vary("bodies.tip.mass=-1:1:3", r)
    with pytest.raises(ConfigError, match=r"bodies\[2\]\.mass"):
        sample_system(r, "dumbbell.yaml", (p,), (-1.0,))
    assert with_values(r, (p,), (3.5,))["bodies"][2]["mass"] == 3.5 and r["bodies"][2]["mass"] == 10.0


# ------------------------------------------------------------------------------------------ numerics
@pytest.fixture(scope="module")
def paper33():
    system = nq.load_system(CONFIGS / "paper-3.3.yaml")
    return system, nq.solve(system)


def test_gamma_is_the_jacobian_of_the_orbit_axes_torque(paper33):
    system, result = paper33
    R = np.array(result.equilibria[7].rotations)[None]
    _, _, gamma = nq.linearise(system, R)
    h, m = 1e-6, 3 * system.n
    J = np.zeros((m, m))
    for k in range(m):
        d = np.zeros(m)
        d[k] = h
        plus = so3.exp(d.reshape(1, -1, 3)) @ R  # exp(φ̃_i) R_i, body by body
        minus = so3.exp(-d.reshape(1, -1, 3)) @ R
        J[:, k] = (track.gradient(system, plus) - track.gradient(system, minus))[0] / (2 * h)
    assert np.abs(J - gamma[0]).max() < 1e-6 * np.abs(gamma).max()


def test_newton_returns_perturbed_equilibria_to_their_own_classes(paper33):
    system, result = paper33
    R = np.array([e.rotations for e in result.equilibria])
    rng = np.random.default_rng(1)
    start = so3.exp(0.02 * rng.standard_normal((len(R), system.n, 3))) @ R
    spec = track.Spectrum.at(system, R)
    fixed, conv, first = track.correct(system, start, spec)
    assert conv.all() and (first < track.MAX_CORRECTION).all()
    link = track.match(track.features(system, fixed), track.features(system, R))
    assert (link == np.arange(len(R))).all()
    # and without a chord (full Newton)
    fixed2, conv2, _ = track.correct(system, start, None)
    assert conv2.all() and (track.match(track.features(system, fixed2), track.features(system, R))
                            == np.arange(len(R))).all()


def test_features_are_equal_for_equivalent_tuples_and_match_refuses_ambiguity(paper33):
    system, result = paper33
    R = np.array(result.equilibria[3].rotations)
    flipped = R.copy()
    flipped[0] = R[0] @ np.diag([1.0, -1.0, -1.0])  # box1 turned 180° about e1, on which its joint lies
    f = track.features(system, np.stack([R, flipped]))
    assert np.abs(f[0] - f[1]).max() < 1e-12
    assert (track.match(f, f[:1]) == -1).all()  # two rows claim the same class: neither is matched


def test_verdict_shortcut_agrees_with_the_stability_module(paper33):
    system, result = paper33
    R = np.array([e.rotations for e in result.equilibria])
    codes = track.verdicts(system, R, track.Spectrum.at(system, R))
    assert [track.VERDICTS[c] for c in codes] == [str(e.verdict) for e in result.equilibria]


def test_coordinates():
    names = ["a", "b"]
    R = np.array([[np.eye(3), np.eye(3)]])
    assert track.Coordinate.parse(None, names)(R)[0] == pytest.approx(90.0)  # e1 horizontal
    assert track.Coordinate.parse("tilt:b:e3", names)(R)[0] == pytest.approx(0.0)
    assert track.Coordinate.parse("R:a[2][2]", names)(R)[0] == 1.0
    c = np.cos(0.3)
    s = np.sin(0.3)
    yaw = np.array([[[[c, -s, 0], [s, c, 0], [0, 0, 1]], np.eye(3).tolist()]])[0][None]
    assert track.Coordinate.parse("yaw:a", names)(yaw)[0] == pytest.approx(np.degrees(0.3))
    with pytest.raises(ValueError, match="no body named"):
        track.Coordinate.parse("tilt:c", names)
