"""Issue 11, items 6 and 7: hostile configuration files give one clear ConfigError line (exit 2), quickly,
never a traceback, a hang, unbounded reads or non-finite derived numbers."""

import json
import os
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from nbody_eq import config as config_module
from nbody_eq.cli import main
from nbody_eq.config import MAX_YAML_NODES, load_config, parse_config, parse_yaml
from nbody_eq.equilibria.enumerate import solve_system
from nbody_eq.errors import ConfigError
from nbody_eq.model import System

ROOT = Path(__file__).parent.parent
PAIR = textwrap.dedent("""\
    bodies:
      - {name: a, mass: 32, shape: {box: [8, 4, 1]}}
      - {name: b, mass: 18, shape: {box: [6, 3, 1]}}
    joints:
      - {bodies: [a, b], points: [[4, 0, 0], [-3, 0, 0]]}
    """)


def refused(text: str, source: str = "hostile.yaml") -> ConfigError:
    with pytest.raises(ConfigError) as info:
        parse_yaml(text, source)
    message = str(info.value)
    assert "\n" not in message and message.startswith(source)
    return info.value


# ------------------------------------------------------------------ numbers
def test_400_digit_integer_is_out_of_range_not_an_overflow():
    err = refused(PAIR.replace("mass: 32", "mass: " + "9" * 400))
    assert err.field == "bodies[0].mass" and "out of range" in err.detail and "401 digits" in err.detail
    assert len(str(err)) < 200


def test_integer_beyond_python_conversion_limit():
    err = refused(PAIR.replace("mass: 32", "mass: " + "7" * 5000))
    assert "malformed YAML" in err.detail and "4300" in err.detail


@pytest.mark.parametrize("orbit,field,word", [
    ("{radius: 1e-110}", "orbit.radius", "cubed"),  # r³ underflows to 0: was ZeroDivisionError
    ("{radius: 1e-100}", "orbit.radius", "mean motion"),  # ω0 = inf: was Infinity/NaN in JSON
    ("{period: 1e-300}", "orbit.period", "mean motion"),  # ω0 = 6e300: was OverflowError in stability
    ("{mean_motion: 1e-31}", "orbit.mean_motion", "mean motion"),
])
def test_orbit_derivations_are_checked_for_range(orbit, field, word):
    err = refused(PAIR + f"orbit: {orbit}\n")
    assert err.field == field and word in err.detail


def test_a_small_but_valid_orbit_gives_finite_json(tmp_path):
    path = tmp_path / "low.yaml"
    path.write_text(PAIR + "orbit: {radius: 1.0e-3}\n")  # ω0 = 6.3e11 rad/s: inside the range
    assert load_config(path).mean_motion == pytest.approx(np.sqrt(3.986004418e14 / 1e-9))
    result = CliRunner().invoke(main, ["solve", str(path), "--format", "json", "--family", "planar-x1x2"])
    assert result.exit_code == 1, result.output  # certified, but the 3-D equilibria not searched (--family)

    def no_constant(name):
        raise AssertionError(f"invalid JSON token {name}")

    json.loads(result.stdout, parse_constant=no_constant)


# ------------------------------------------------------------------ reads
def test_dev_zero_is_refused_without_reading():
    t0 = time.perf_counter()
    with pytest.raises(ConfigError, match="character device"):
        load_config("/dev/zero")
    assert time.perf_counter() - t0 < 2


def test_fifo_is_refused_without_blocking(tmp_path):
    fifo = tmp_path / "pipe.yaml"
    os.mkfifo(fifo)
    code = ("import sys\nfrom nbody_eq.config import load_config\nfrom nbody_eq.errors import ConfigError\n"
            f"try:\n    load_config({str(fifo)!r})\nexcept ConfigError as e:\n    print(e)\n    sys.exit(2)\n")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60, cwd=ROOT)
    assert proc.returncode == 2 and "FIFO" in proc.stdout


def test_directory_and_missing_file(tmp_path):
    with pytest.raises(ConfigError, match="directory"):
        load_config(tmp_path)
    with pytest.raises(ConfigError, match="no such file"):
        load_config(tmp_path / "nope.yaml")


def test_reads_are_bounded_by_bytes_read(tmp_path, monkeypatch):
    path = tmp_path / "big.yaml"
    path.write_text(PAIR + "#" * 5000 + "\n")
    monkeypatch.setattr(config_module, "MAX_FILE_BYTES", 1000)
    with pytest.raises(ConfigError, match="limit of 1000"):
        load_config(path)
    path.write_text(PAIR)
    assert load_config(path).bodies[0].mass == 32


def test_invalid_utf8_names_the_byte(tmp_path):
    path = tmp_path / "latin1.yaml"
    path.write_bytes(PAIR.replace("name: a", "name: \xe9").encode("latin-1"))
    with pytest.raises(ConfigError, match="not UTF-8"):
        load_config(path)


# ------------------------------------------------------------------ YAML
BOMB = "".join(f"{a}: &{a} [{', '.join([f'*{b}'] * 9)}]\n" for a, b in zip("bcdefghi", "abcdefgh", strict=True))
BOMB = 'a: &a ["x", "x", "x", "x", "x", "x", "x", "x", "x"]\n' + BOMB + "bodies: *i\n"


def test_alias_bomb_is_refused_quickly():
    assert len(BOMB) < 500  # 9^9 = 387 million strings when expanded
    t0 = time.perf_counter()
    err = refused(BOMB)
    assert time.perf_counter() - t0 < 2
    assert "expands to more than" in err.detail and str(MAX_YAML_NODES) in err.detail


def test_shared_aliases_within_the_limit_still_work():
    text = PAIR.replace("- {name: b, mass: 18, shape: {box: [6, 3, 1]}}",
                        "- {name: b, mass: 18, shape: &shape {box: [6, 3, 1]}}") + "name: shared\n"
    assert parse_yaml(text).bodies[1].shape == {"box": [6.0, 3.0, 1.0]}


def test_an_error_message_never_builds_the_whole_value():
    """A bad value is described in a few characters however large it is (here 2^40 shared leaves, and an
    integer of 501 digits), through the public parser."""
    value: list = ["x"]
    for _ in range(40):  # 2^40 leaves if expanded
        value = [value, value]
    t0 = time.perf_counter()
    with pytest.raises(ConfigError) as err:
        parse_config({"name": "a", "bodies": [{"name": "b", "mass": value, "inertia": [1, 1, 1]}]})
    described = str(err.value).split("found ", 1)[1]
    assert len(described) <= 60 and time.perf_counter() - t0 < 0.1
    with pytest.raises(ConfigError, match="integer of about 501 digits"):
        parse_config({"name": "a", "bodies": [{"name": "b", "mass": 10**500, "inertia": [1, 1, 1]}]})


def test_merge_keys_are_accepted_and_explicit_keys_win():
    text = textwrap.dedent("""\
        bodies:
          - &first {name: a, mass: 32, shape: {box: [8, 4, 1]}}
          - {<<: *first, name: b, mass: 18}
        joints:
          - {bodies: [a, b], points: [[4, 0, 0], [-3, 0, 0]]}
        """)
    cfg = parse_yaml(text)
    assert [b.name for b in cfg.bodies] == ["a", "b"]
    assert cfg.bodies[1].mass == 18 and cfg.bodies[1].shape == {"box": [8.0, 4.0, 1.0]}


def test_duplicate_keys_are_still_refused():
    err = refused(PAIR.replace("mass: 32,", "mass: 32, mass: 33,"))
    assert "duplicate key 'mass'" in err.detail and err.line == 2 and str(err).startswith("hostile.yaml:2:")


def test_reader_error_has_a_position():
    err = refused(PAIR.replace("name: b", "name: b\x07"))
    assert err.line == 3 and err.column == 13 and "#x0007" in err.detail


# ------------------------------------------------------------------ physics edge cases
def test_two_spheres_joined_at_their_cms_solve():
    system = System.from_config(parse_yaml(textwrap.dedent("""\
        bodies:
          - {name: a, mass: 1, shape: {sphere: {radius: 1}}}
          - {name: b, mass: 2, shape: {sphere: {radius: 1}}}
        joints:
          - {bodies: [a, b], points: [[0, 0, 0], [0, 0, 0]]}
        """)))
    result = solve_system(system, stability=False)
    assert result.complete and len(result.equilibria) == 1
    assert result.equilibria[0].multiplicity == "continuous"


def test_normal_is_snapped_onto_the_principal_axis():
    cfg = parse_yaml(PAIR.replace("shape: {box: [8, 4, 1]}}", "shape: {box: [8, 4, 1]}, normal: [0, 1e-8, 1]}"))
    assert np.array_equal(cfg.bodies[0].normal, [0.0, 0.0, 1.0])


def test_universal_joint_with_axes_parallel_somewhere_is_a_valid_file(tmp_path):
    """validate and the config agree: the axes (one fixed in each body) are valid directions; whether
    they become parallel is a property of an equilibrium, not of the file."""
    path = tmp_path / "u.yaml"
    path.write_text(PAIR.replace("- {bodies: [a, b], points: [[4, 0, 0], [-3, 0, 0]]}",
                                 "- {bodies: [a, b], points: [[4, 0, 0], [-3, 0, 0]], type: universal,\n"
                                 "     axes: [[0, 0, 1], [0, 0, 1]]}"))
    cfg = load_config(path)
    assert cfg.joints[0].type == "universal"
    result = CliRunner().invoke(main, ["validate", str(path)])
    assert result.exit_code == 0 and "ok" in result.output


@pytest.mark.parametrize("name", ["validate", "describe"])
def test_cli_gives_one_line_for_hostile_files(name, tmp_path):
    cases = {"bigint": PAIR.replace("mass: 32", "mass: " + "9" * 400), "bomb": BOMB,
             "radius": PAIR + "orbit: {radius: 1e-100}\n"}
    for key, text in cases.items():
        path = tmp_path / f"{key}.yaml"
        path.write_text(text)
        result = CliRunner().invoke(main, [name, str(path)])
        assert result.exit_code == 2, (key, result.output)
        lines = [line for line in result.output.splitlines() if line.strip()]
        assert len(lines) == 1 and lines[0].startswith("nbody-eq: error: ") and str(path) in lines[0]
        assert "Traceback" not in result.output
