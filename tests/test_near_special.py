"""Issue 11, item 2: distinct equilibria near special geometry are not merged.  Two tuples are one class
only when they are the same equilibrium to within the verifier's accuracy; geometry within round-off of
special is made exactly special (with a note), so there is no band in between where counts drift."""

from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from nbody_eq.config import load_config, parse_yaml
from nbody_eq.equilibria.enumerate import solve_system
from nbody_eq.equilibria.equivalence import (
    attitude_accuracy,
    equivalence_classes,
    features,
    refine_tuples,
    torque_jacobian,
)
from nbody_eq.equilibria.residual import relative_residual, torques
from nbody_eq.model import System

CONFIGS = Path(__file__).parent.parent / "configs"
TEXT = (CONFIGS / "paper-3.3-all-branches.yaml").read_text()


def off_axis(y: float, z: float = 0.0) -> System:
    """§3.3 with box1's joint point moved off its e1 axis."""
    return System.from_config(parse_yaml(TEXT.replace("[[4, 0, 0]", f"[[4, {y!r}, {z!r}]")))


@pytest.mark.parametrize("offset", [1e-6, 1e-7, 1e-9, 1e-11])
def test_off_axis_joint_point_keeps_every_distinct_equilibrium(offset):
    """Was 192 / 96 / 144 classes at 1e-6 / 1e-7 / 1e-9, all 'complete'."""
    result = solve_system(off_axis(offset), stability=False, spatial=False)
    assert result.complete_searched
    # 192: no published count for this geometry; the count at offset 1e-6, where the classes lie ~1e-6
    # apart, far above the verifier's resolution — every smaller offset must keep it (the test is that
    # the count does not drift); each class verifies to 1e-12 below
    assert len(result.equilibria) == 192
    R = np.array([e.rotations for e in result.equilibria])
    assert np.all(relative_residual(result.system, R) < 1e-12)
    if offset <= 1e-7:
        assert any("distinct equilibria are closer than" in n for n in result.notes)


def test_off_axis_in_the_other_direction():
    result = solve_system(off_axis(0.0, 1e-9), stability=False, spatial=False)
    assert result.complete_searched and len(result.equilibria) == 192  # the count of the offset 1e-6 above


@pytest.mark.parametrize("offset,noted", [(1e-12, True), (1e-14, False), (0.0, False)])
def test_round_off_close_to_special_is_special(offset, noted):
    result = solve_system(off_axis(offset), stability=False, spatial=False)
    # 144: the special geometry's count, SPEC §3 "verified, §3.3 example"
    assert result.complete_searched and len(result.equilibria) == 144
    assert any("treated as exactly special" in n for n in result.notes) == noted


def test_torque_jacobian_is_the_derivative_of_the_residual():
    rng = np.random.default_rng(3)
    system = off_axis(0.3, 0.2)
    R = Rotation.random(2, random_state=rng).as_matrix()[None]
    J = torque_jacobian(system, R)[0]
    h = 1e-6
    fd = np.zeros((6, 6))
    for col in range(6):
        step = np.zeros((2, 3))
        step.reshape(-1)[col] = h
        plus = R[0] @ Rotation.from_rotvec(step).as_matrix()
        minus = R[0] @ Rotation.from_rotvec(-step).as_matrix()
        fd[:, col] = (torques(system, plus) - torques(system, minus)).reshape(-1) / (2 * h)
    assert np.allclose(J, fd, atol=1e-7 * np.abs(J).max())


def test_refinement_pulls_a_perturbed_copy_onto_the_same_equilibrium():
    system = System.from_config(load_config(CONFIGS / "paper-3.3-all-branches.yaml")).canonical
    result = solve_system(system, stability=False, spatial=False)
    R = np.array([e.rotations for e in result.equilibria[:10]])
    kick = Rotation.from_rotvec(np.full((10 * 2, 3), 3e-11)).as_matrix().reshape(10, 2, 3, 3)
    noisy = R @ kick
    refined, acc = refine_tuples(system, noisy)
    assert np.abs(refined - R).max() < 1e-14 and np.all(acc < 1e-13)
    assert np.all(attitude_accuracy(system, noisy) > 1e-12)  # before refinement: the kick is seen
    merged = equivalence_classes(system, np.concatenate([R, noisy]))
    assert merged.labels.max() + 1 == 10 and not merged.diagnostics
    assert np.array_equal(merged.labels[:10], merged.labels[10:])


def test_distinct_but_close_tuples_are_not_merged():
    """Two verified tuples 1e-10 apart in their features, each accurate to ~1e-15: two classes."""
    result = solve_system(off_axis(1e-9), stability=False, spatial=False)
    merged = equivalence_classes(result.system, np.array([e.rotations for e in result.equilibria]))
    assert merged.labels.max() + 1 == 192 and not merged.diagnostics  # the count at offset 1e-6 above


def test_unresolvable_pair_is_a_diagnostic_not_a_merge(monkeypatch):
    """Two tuples whose accuracy is poor (an accuracy function that says 1e-6 rad) and that are 1e-8
    apart: kept apart, and the enumeration is told it cannot vouch for the count."""
    system = System.from_config(load_config(CONFIGS / "paper-3.3-all-branches.yaml"))
    R = np.array([e.rotations for e in solve_system(system, stability=False, spatial=False).equilibria[:1]])
    near = R @ Rotation.from_rotvec(np.full((2, 3), 1e-8)).as_matrix()[None]
    import nbody_eq.equilibria.equivalence as eq

    monkeypatch.setattr(eq, "refine_tuples", lambda s, rot: (np.asarray(rot), np.full(len(rot), 1e-6)))
    merged = equivalence_classes(system, np.concatenate([R, near]))
    assert merged.labels.tolist() == [0, 1]
    assert merged.diagnostics and "may be one equilibrium or two" in merged.diagnostics[0]


PAPER_36 = (CONFIGS / "paper-3.6-all-branches.yaml").read_text()


def beside_the_fold(y: float) -> System:
    """§3.6 with joint j1's point at (4, y, 0): a fold of planar-x2x3 equilibria at y = 0.66967…"""
    return System.from_config(parse_yaml(PAPER_36.replace("[[4, 2, 0]", f"[[4, {y!r}, 0]")))


def test_copies_off_the_rotation_group_by_round_off_refine_onto_one_equilibrium():
    """Newton by right factors exp(ψ̃) keeps a start's defect |RᵀR − E|; beside a fold (σ_min of the
    torque Jacobian 3e-3) a defect of 1e-16 moves the residual's zero by ~4e-14, which kept two copies
    of one equilibrium (from the planar and the spatial solver) apart.  Refinement works on rotations."""
    system = beside_the_fold(0.669775).canonical
    result = solve_system(system, stability=False, families=("planar-x2x3",))
    R = np.array([e.rotations for e in result.equilibria])
    sv = np.linalg.svd(torque_jacobian(system, R), compute_uv=False)
    worst = int(np.argmin(sv[:, -1] / sv[:, 0]))
    R = R[worst:worst + 1]
    assert sv[worst, -1] / sv[worst, 0] < 0.05  # the ill-conditioned one
    skewed = R @ (np.eye(3) + 1e-15 * np.array([[1.0, 0.3, 0.0], [0.3, -1.0, 0.2], [0.0, 0.2, 0.5]]))
    assert np.abs(np.swapaxes(skewed, -1, -2) @ skewed - np.eye(3)).max() > 1e-15
    refined, acc = refine_tuples(system, np.concatenate([R, skewed]))
    f = features(system, refined)
    # before: 1.1e-13 apart, beyond MERGE_FACTOR x the accuracies (2.8e-14): two classes
    assert np.abs(f[0] - f[1]).max() <= acc.sum()


@pytest.mark.slow
def test_one_class_per_equilibrium_beside_a_fold():
    """Beside the fold the planar and the spatial solver each find the same 56 planar-x2x3 tuples; the
    union used to count 8 of them twice at some parameters (416 or 412 classes) and not at others (408):
    a count that flickered from solve to solve.  Every value past the fold has 408, each class once."""
    counts = []
    for y in (0.6697, 0.669775, 0.669875605):
        result = solve_system(beside_the_fold(y), stability=False)
        assert result.complete_searched
        counts.append(len(result.equilibria))
        planar = [e for e in result.equilibria if "planar-x2x3" in e.families]
        assert len(planar) == 56 and not any(e.branch == "spatial" for e in planar)
    assert counts == [408, 408, 408]
