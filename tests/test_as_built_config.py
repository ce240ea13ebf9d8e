"""Issue 20, the configuration keys ``built`` and ``rest``: every bad-input rule gives one line naming
the file and field, before any work; good input gives the rotation and the angles in radians."""

from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest

from nbody_eq.config import parse_yaml
from nbody_eq.errors import ConfigError

BASE = """
bodies:
  - {{name: bus, mass: 10, inertia: [3, 4, 5]}}
  - {{name: arm, mass: 1, inertia: [1, 2, 2.5]}}
joints:
  - {{bodies: [bus, arm], points: [[1, 0, 0], [-1, 0, 0]], {extra}}}
"""
EYE = "[[1, 0, 0], [0, 1, 0], [0, 0, 1]]"
HINGE = "type: hinge, axis: [1, 0, 0]"
UNIVERSAL = "type: universal, axes: [[1, 0, 0], [0, 1, 0]]"


def parse(extra: str):
    return parse_yaml(BASE.format(extra=extra), "f.yaml")


@pytest.mark.parametrize(("extra", "field", "words"), [
    (f"{HINGE}, built: [[1, 0, 0], [0, 1, 0], [0, 0, -1]]", "joints[0].built", "det"),
    (f"{HINGE}, built: [[1, 0, 0], [0, 1, 0], [0, 0, 1.000001]]", "joints[0].built", "orthonormal"),
    (f"{HINGE}, built: [[1, 0, 0], [0, 1, 0], [0, 0, .nan]]", "joints[0].built[2][2]", "finite"),
    (f"{HINGE}, built: [[1, 0, 0], [0, 1, 0], [0, 0, .inf]]", "joints[0].built[2][2]", "finite"),
    (f"{HINGE}, built: [[1, 0, 0], [0, 1, 0]]", "joints[0].built", "3x3"),
    (f"{HINGE}, built: {{axis: [0, 0, 0], angle: 5}}", "joints[0].built.axis", "non-zero"),
    (f"{HINGE}, built: {{axis: [0, 0, 1]}}", "joints[0].built", "missing angle"),
    (f"type: universal, axes: [[1, 0, 0], [1, 0, 0]], built: {EYE}", "joints[0].built", "perpendicular"),
    (f"{HINGE}, built: {EYE}, rest: 5", "joints[0].rest", "no 'stiffness'"),
    (f"{HINGE}, built: {EYE}, rest: 5, stiffness: 0", "joints[0].rest", "stiffness is 0"),
    (f"{UNIVERSAL}, built: {EYE}, rest: [1, 2], stiffness: [1, 0]", "joints[0].rest", "angle 2"),
    (f"{HINGE}, built: {EYE}, rest: [5, 3], stiffness: 1", "joints[0].rest", "expected 1 angle"),
    (f"{UNIVERSAL}, built: {EYE}, rest: 5, stiffness: 1", "joints[0].rest", "list of 2"),
    (f"{HINGE}, built: {EYE}, rest: .nan, stiffness: 1", "joints[0].rest", "finite"),
    (f"{HINGE}, rest: 5, stiffness: 1", "joints[0].rest", "without 'built'"),
    (f"built: {EYE}, rest: [1, 2, 3], stiffness: 1", "joints[0].rest", "ball joint"),
])
def test_bad_input_names_the_field(extra: str, field: str, words: str) -> None:
    with pytest.raises(ConfigError) as info:
        parse(extra)
    assert info.value.field == field
    assert words in info.value.detail
    assert "\n" not in str(info.value)


def test_matrix_and_axis_angle_forms_agree() -> None:
    C = parse(f"{HINGE}, built: {{axis: [0, 0, 2], angle: 90}}, stiffness: 3, rest: 30").joints[0]
    assert np.allclose(C.built, [[0, -1, 0], [1, 0, 0], [0, 0, 1]], atol=1e-15)
    assert C.rest == pytest.approx((math.radians(30),))
    M = parse(f"{HINGE}, built: [[0, -1, 0], [1, 0, 0], [0, 0, 1]]").joints[0]
    assert np.allclose(M.built, C.built, atol=1e-15) and M.rest == (0.0,)
    # a matrix orthonormal to 1e-10 is accepted and made exactly orthonormal
    near = parse(f"{HINGE}, built: [[1, 0, 0], [0, 1, 0], [0, 0, 1.0000000001]]").joints[0].built
    assert np.max(np.abs(near.T @ near - np.eye(3))) < 1e-15


def test_a_joint_without_built_is_as_before() -> None:
    joint = parse(f"{HINGE}, stiffness: 2").joints[0]
    assert joint.built is None and joint.rest == ()
    from nbody_eq.model import System

    assert not System.from_config(parse(HINGE)).as_built
    assert System.from_config(parse(f"{HINGE}, built: {EYE}")).as_built


def test_cli_gives_one_line_and_exit_2(tmp_path) -> None:
    path = tmp_path / "bad.yaml"
    path.write_text(BASE.format(extra=f"{HINGE}, built: [[1, 0, 0], [0, 1, 0], [0, 0, -1]]"))
    run = subprocess.run([sys.executable, "-m", "nbody_eq", "solve", str(path)], capture_output=True,
                         text=True, timeout=60)
    assert run.returncode == 2
    assert run.stderr.strip().count("\n") == 0
    assert run.stderr.startswith(f"nbody-eq: error: {path}:6:96: joints[0].built: not a rotation")
