"""Invalid configurations: exit code 2, one line naming the file and the field, never a traceback."""

import textwrap

import pytest
import yaml
from click.testing import CliRunner
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from nbody_eq.cli import main
from nbody_eq.config import parse_yaml
from nbody_eq.errors import ConfigError

GOOD = textwrap.dedent("""\
    name: two-boxes
    bodies:
      - name: box1
        mass: 32.0
        inertia: [45.333, 173.333, 213.333]
      - name: box2
        mass: 18.0
        shape: {box: [6, 3, 1]}
    joints:
      - name: j1
        bodies: [box1, box2]
        points: [[4, 0, 0], [-3, 0, 0]]
    orbit:
      period: 5400
    """)


def mutate(old: str, new: str) -> str:
    assert old in GOOD
    return GOOD.replace(old, new)


BAD = {  # kind -> (yaml text, field path expected in the message, a word expected in the message)
    "not a mapping": ("- 1\n- 2\n", "", "mapping"),
    "malformed yaml": ("bodies: [1, 2\n", "", "malformed"),
    "unknown top key": (GOOD + "orbitt: 3\n", "orbitt", "did you mean 'orbit'"),
    "unknown body key": (mutate("mass: 32.0", "mas: 32.0"), "bodies[0].mas", "did you mean 'mass'"),
    "missing body name": (mutate("  - name: box1\n    mass: 32.0", "  - mass: 32.0"), "bodies[0].name",
                          "missing"),
    "duplicate body name": (mutate("name: box2", "name: box1"), "bodies[1].name", "duplicate"),
    "negative mass": (mutate("mass: 32.0", "mass: -1"), "bodies[0].mass", "> 0"),
    "mass is text": (mutate("mass: 32.0", "mass: heavy"), "bodies[0].mass", "number"),
    "mass is bool": (mutate("mass: 32.0", "mass: true"), "bodies[0].mass", "number"),
    "nan inertia": (mutate("[45.333, 173.333, 213.333]", "[.nan, 1, 1]"), "bodies[0].inertia[0]", "finite"),
    "inf mass": (mutate("mass: 32.0", "mass: .inf"), "bodies[0].mass", "finite"),
    "huge number": (mutate("mass: 32.0", "mass: 1e300"), "bodies[0].mass", "range"),
    "number as text": (mutate("mass: 32.0", "mass: '32 kg'"), "bodies[0].mass", "number"),
    "triangle inequality": (mutate("[45.333, 173.333, 213.333]", "[1, 1, 3]"), "bodies[0].inertia",
                            "triangle"),
    "not positive definite": (mutate("[45.333, 173.333, 213.333]", "[[1, 2, 0], [2, 1, 0], [0, 0, 1]]"),
                              "bodies[0].inertia", "positive definite"),
    "asymmetric inertia": (mutate("[45.333, 173.333, 213.333]", "[[2, 0.5, 0], [0, 2, 0], [0, 0, 2]]"),
                           "bodies[0].inertia", "symmetric"),
    "wrong inertia length": (mutate("[45.333, 173.333, 213.333]", "[1, 2]"), "bodies[0].inertia", "3"),
    "inertia and shape": (mutate("shape: {box: [6, 3, 1]}", "shape: {box: [6, 3, 1]}\n    inertia: [1, 1, 1]"),
                          "bodies[1]", "not both"),
    "unknown shape": (mutate("box: [6, 3, 1]", "cube: 2"), "bodies[1].shape.cube", "valid keys"),
    "zero normal": (mutate("mass: 18.0", "mass: 18.0\n    normal: [0, 0, 0]"), "bodies[1].normal", "zero"),
    "non-principal normal": (mutate("mass: 18.0", "mass: 18.0\n    normal: [1, 1, 0]"), "bodies[1].normal",
                             "principal"),
    "unknown joint body": (mutate("bodies: [box1, box2]", "bodies: [box1, box3]"), "joints[0].bodies[1]",
                           "unknown body"),
    "self joint": (mutate("bodies: [box1, box2]", "bodies: [box1, box1]"), "joints[0].bodies", "two different"),
    "wrong point length": (mutate("[-3, 0, 0]]", "[-3, 0]]"), "joints[0].points[1]", "3 numbers"),
    "too few joints": (GOOD.split("joints:")[0] + "joints: []\n", "joints", "exactly 1"),
    "bad joint type": (mutate("points: [[4, 0, 0], [-3, 0, 0]]", "points: [[4, 0, 0], [-3, 0, 0]]\n"
                              "    type: slider"), "joints[0].type", "ball"),
    "hinge without axis": (mutate("points: [[4, 0, 0], [-3, 0, 0]]", "points: [[4, 0, 0], [-3, 0, 0]]\n"
                                  "    type: hinge"), "joints[0].axis", "hinge"),
    "negative stiffness": (mutate("points: [[4, 0, 0], [-3, 0, 0]]", "points: [[4, 0, 0], [-3, 0, 0]]\n"
                                  "    stiffness: -1"), "joints[0].stiffness", ">= 0"),
    "two orbit sizes": (mutate("period: 5400", "period: 5400\n  radius: 7e6"), "orbit", "exactly one"),
    "empty bodies": ("bodies: []\n", "bodies", "non-empty"),
}

CYCLE = textwrap.dedent("""\
    bodies:
      - {name: a, mass: 1, inertia: [1, 1, 1]}
      - {name: b, mass: 1, inertia: [1, 1, 1]}
      - {name: c, mass: 1, inertia: [1, 1, 1]}
      - {name: d, mass: 1, inertia: [1, 1, 1]}
    joints:
      - {bodies: [a, b], points: [[1, 0, 0], [-1, 0, 0]]}
      - {bodies: [b, c], points: [[1, 0, 0], [-1, 0, 0]]}
      - {bodies: [c, a], points: [[1, 0, 0], [-1, 0, 0]]}
    """)
BAD["cycle (disconnected)"] = (CYCLE, "joints[2]", "loop")
BAD["too many bodies"] = ("bodies:\n" + "".join(f"  - {{name: b{i}, mass: 1, inertia: [1, 1, 1]}}\n"
                                                 for i in range(65)), "bodies", "limit")


def test_good_config_parses():
    cfg = parse_yaml(GOOD, "good.yaml")
    assert [b.name for b in cfg.bodies] == ["box1", "box2"]
    assert cfg.mean_motion == pytest.approx(2 * 3.141592653589793 / 5400)


@pytest.mark.parametrize("kind", sorted(BAD))
def test_invalid_config_is_refused_with_one_clear_line(kind, tmp_path):
    text, field, word = BAD[kind]
    path = tmp_path / "sat.yaml"
    path.write_text(text)
    result = CliRunner().invoke(main, ["solve", str(path)])
    assert result.exit_code == 2, result.output
    lines = [line for line in result.stderr.strip().splitlines() if not line.startswith(" ")]  # excerpts
    assert all(line.startswith(f"nbody-eq: error: {path}:") for line in lines), result.stderr
    assert len(lines) == 1 or kind == "duplicate body name", result.stderr  # (and the joint's 'box2' unknown)
    assert f": {field}:" in lines[0] or (field == "" and "sat.yaml:" in lines[0]), lines[0]
    assert word.lower() in lines[0].lower(), lines[0]
    assert "Traceback" not in result.output


def test_at_least_15_kinds():
    assert len(BAD) >= 15


def test_missing_file_is_refused(tmp_path):
    result = CliRunner().invoke(main, ["describe", str(tmp_path / "nope.yaml")])
    assert result.exit_code == 2
    assert "no such file" in result.stderr


def _mutations():
    base = yaml.safe_load(GOOD)
    scalars = st.one_of(st.none(), st.booleans(), st.integers(-10**30, 10**30), st.floats(allow_nan=True),
                        st.text(max_size=8), st.lists(st.floats(-5, 5), max_size=4))
    paths = st.sampled_from([("bodies", 0, "mass"), ("bodies", 0, "inertia"), ("bodies", 1, "shape"),
                             ("joints", 0, "points"), ("joints", 0, "bodies"), ("orbit", "period"),
                             ("bodies", 1, "normal"), ("joints", 0, "type"), ("name",), ("bodies",)])
    return st.tuples(st.just(base), paths, scalars)


@pytest.mark.slow
@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(_mutations())
def test_mutated_configs_never_raise_anything_but_config_error(case):
    import copy

    base, path, value = case
    doc = copy.deepcopy(base)
    target = doc
    for key in path[:-1]:
        target = target[key]
    target[path[-1]] = value
    try:
        parse_yaml(yaml.safe_dump(doc), "fuzz.yaml")
    except ConfigError as exc:  # one line per error, each naming the file and its position
        assert all(line.startswith("fuzz.yaml") for line in str(exc).splitlines())


@settings(max_examples=150, deadline=None)
@given(st.text(max_size=200))
def test_random_text_never_raises_anything_but_config_error(text):
    try:
        parse_yaml(text, "fuzz.yaml")
    except ConfigError as exc:  # one line per error, each naming the file
        assert all(line.startswith("fuzz.yaml") for line in str(exc).splitlines())
