"""Regression tests for problems found in review: each once misbehaved."""

from pathlib import Path

import numpy as np
from click.testing import CliRunner

from nbody_eq.cli import main
from nbody_eq.config import parse_yaml
from nbody_eq.equilibria.enumerate import solve_system
from nbody_eq.equilibria.equivalence import classes
from nbody_eq.equilibria.residual import relative_residual
from nbody_eq.model import System
from nbody_eq.render import documents

CONFIGS = Path(__file__).parent.parent / "configs"


def run(*args):
    return CliRunner().invoke(main, [str(a) for a in args])


def small_body_system(scale: float) -> System:
    return System.from_config(parse_yaml(f"""
bodies:
  - {{name: bus, mass: 100, inertia: [1000, 2000, 2500]}}
  - {{name: sensor, mass: 0.1, inertia: [{2e-4 * scale}, {4e-4 * scale}, {5e-4 * scale}]}}
joints:
  - {{bodies: [bus, sensor], points: [[1, 0, 0], [0, 0, 0]]}}
"""))


def test_a_small_body_among_large_ones_is_still_told_apart():
    """Features are scaled per body: a 100 g sensor's attitudes must not merge."""
    small = solve_system(small_body_system(1.0), stability=False)
    larger = solve_system(small_body_system(5.0), stability=False)
    assert len(small.equilibria) == len(larger.equilibria)
    R = np.array([e.rotations for e in small.equilibria])
    assert len(classes(small.system, R)[1]) == len(R)


def test_a_sphere_on_a_centre_joint_gives_no_spurious_continua():
    system = System.from_config(parse_yaml("""
bodies:
  - {name: cyl, mass: 2, shape: {cylinder: {radius: 0.5, length: 3}}}
  - {name: box, mass: 3, shape: {box: [4, 2, 1]}}
  - {name: ball, mass: 1, shape: {sphere: {radius: 0.3}}}
joints:
  - {bodies: [cyl, box], points: [[1.5, 0, 0], [-2, 0, 0]]}
  - {bodies: [box, ball], points: [[2, 0, 0], [0, 0, 0]]}
"""))
    result = solve_system(system, stability=False)
    assert result.complete_searched and not result.complete and not result.continua  # 3 bodies: no spatial
    R = np.array([e.rotations for e in result.equilibria])
    assert np.all(relative_residual(system, R) < 1e-9)
    assert len(classes(system, R)[1]) == len(R)
    assert all(e.multiplicity == "continuous" for e in result.equilibria)


def test_underflowing_sizes_are_refused(tmp_path):
    f = tmp_path / "tiny.yaml"
    f.write_text("bodies: [{name: a, mass: 1e-200, inertia: [1e-200, 2e-200, 2.5e-200]}]\n")
    result = run("solve", f)
    assert result.exit_code == 2 and "below the limit" in result.stderr
    assert run("validate", f).exit_code == 2


def test_negative_seed_is_a_usage_error():
    result = run("solve", CONFIGS / "paper-3.6.yaml", "--seed", "-1")
    assert result.exit_code == 2 and result.stderr.count("\n") == 1 and "--seed" in result.stderr


def test_shape_sizes_written_as_text_validate(tmp_path):
    f = tmp_path / "s.yaml"
    f.write_text('bodies: [{name: c, mass: 1, shape: {cylinder: {radius: "1e0", length: "3e0"}}}]\n')
    assert run("validate", f).exit_code == 0
    assert run("solve", f).exit_code == 0


def test_duplicate_keys_are_refused(tmp_path):
    f = tmp_path / "dup.yaml"
    f.write_text("bodies: [{name: a, mass: 1, mass: 2, inertia: [1, 1, 1]}]\n")
    result = run("solve", f)
    assert result.exit_code == 2 and "duplicate key 'mass'" in result.stderr and f"{f}:1:" in result.stderr


def test_shell_range_count_is_bounded():
    from nbody_eq.cli.shell import shell

    result = CliRunner().invoke(shell, ["--surface", "paraboloid", "--focal-length", "0.25",
                                        "--r-range", "0:1:100000000"])
    assert result.exit_code == 2 and "limit" in result.output


def test_a_numerical_failure_in_one_file_keeps_the_batch(tmp_path, monkeypatch):
    import nbody_eq.cli.pipeline as solve_module

    real = solve_module.solve

    def flaky(system, **kwargs):
        if system.name == "single-lagrange":
            raise FloatingPointError("simulated")
        return real(system, **kwargs)

    monkeypatch.setattr(solve_module, "solve", flaky)
    result = run("solve", CONFIGS / "single-box.yaml", CONFIGS / "single-lagrange.yaml", "--format", "json")
    assert result.exit_code == 1
    doc = documents.loads(result.stdout)
    assert doc["results"][0]["status"] == "ok" and doc["results"][0]["result"]["equilibria"]
    assert doc["results"][1]["status"] == "incomplete" and "simulated" in doc["results"][1]["error"]


def test_size_limits_say_so_instead_of_running_away():
    from nbody_eq.equilibria import planar

    system = System.from_config(parse_yaml("""
bodies:
""" + "".join(f"  - {{name: b{i}, mass: 1, shape: {{box: [4, 2, 1]}}, normal: [0, 0, 1]}}\n" for i in range(12))
        + "joints:\n" + "".join(f"  - {{bodies: [b{i}, b{i + 1}], points: [[2, 0, 0], [-2, 0, 0]]}}\n"
                               for i in range(11))))
    result = planar.planar_equilibria(system, "planar-x1x2")
    assert not result.complete and "limit" in result.diagnostics[0]
