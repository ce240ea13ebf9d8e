"""The model's shape after issue 24: one joint type carrying its free axes (config, stability and the
mechanism as built read the same table), a joint that owns its mechanism instead of repeating its
fields, a frozen System built by factories, and family results that are not changed after they are
built."""

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from nbody_eq import config, config_as_built
from nbody_eq.api import load_system
from nbody_eq.equilibria import FamilyResult
from nbody_eq.errors import ConfigError
from nbody_eq.model import joints
from nbody_eq.model.scaling import idealise, nondimensionalise, rescaled
from nbody_eq.stability import FREE_AXES, Mechanism

CONFIGS = Path(__file__).parent.parent / "configs"


def test_one_joint_type_table_serves_config_stability_and_the_mechanism_as_built():
    assert config.JOINT_TYPES is joints.JOINT_TYPES
    assert FREE_AXES is joints.FREE_AXES is config_as_built.FREE_AXES
    # each type's free axes are what the physics says: a ball turns about 3 axes, a hinge 1, a universal 2
    assert {t.name: (t.free, t.given_axes) for t in joints.JOINT_TYPES.values()} == {
        "ball": (3, 0), "hinge": (1, 1), "universal": (2, 2)}
    with pytest.raises(ValueError, match="ball, hinge, universal"):
        joints.joint_type("slider")


def test_the_config_reads_per_axis_springs_by_the_joint_types_free_axes(tmp_path):
    """A universal joint takes two stiffness values (its two free axes), a hinge refuses two."""
    system = load_system(str(CONFIGS / "hinged-panels.yaml"))
    for joint in system.joints:
        assert len(joint.mechanism.values("stiffness")) == joints.JOINT_TYPES[joint.type].free
    text = (CONFIGS / "hinged-panels.yaml").read_text().replace("stiffness: 0.05", "stiffness: [0.05, 0.02]", 1)
    path = tmp_path / "two-on-a-hinge.yaml"
    path.write_text(text)
    with pytest.raises(ConfigError, match="stiffness"):
        load_system(str(path))


def test_a_joint_owns_its_mechanism():
    system = load_system(str(CONFIGS / "hinged-panels.yaml"))
    for joint in system.joints:
        m = joint.mechanism
        assert isinstance(m, Mechanism) and Mechanism.of(joint) is m
        assert (joint.type, joint.axes, joint.stiffness, joint.damping) == (m.type, m.axes, m.stiffness,
                                                                            m.damping)
    field_names = {f.name for f in dataclasses.fields(type(system.joints[0]))}
    assert not field_names & {"type", "axes", "stiffness", "damping"}  # not repeated beside the mechanism


def test_the_system_is_frozen_and_its_factories_say_what_they_made():
    system = load_system(str(CONFIGS / "hinged-panels.yaml"))
    with pytest.raises(dataclasses.FrozenInstanceError):
        system.name = "other"
    with pytest.raises(dataclasses.FrozenInstanceError):
        system.units_from_original = None
    assert system.config is not None and system.units_from_original is None and not system.idealised
    dimensionless = nondimensionalise(system)
    assert dimensionless.dimensionless is dimensionless and dimensionless.total_mass == pytest.approx(1.0)
    assert dimensionless.units_from_original == system.units
    # springs are torques per radian: they scale with the inertia unit, the joint type stays
    k = np.array([j.stiffness[0] for j in system.joints])
    k_dimensionless = np.array([j.stiffness[0] for j in dimensionless.joints])
    assert np.allclose(k_dimensionless * system.units.inertia, k, rtol=1e-14)
    assert [j.type for j in dimensionless.joints] == [j.type for j in system.joints]
    canonical = system.canonical
    assert canonical.idealised and canonical.canonical is canonical and canonical.dimensionless is canonical
    assert isinstance(canonical.idealisation_notes, tuple)
    assert idealise(dimensionless).idealised
    big = rescaled(system, 10.0, 2.0)
    assert big.total_mass == pytest.approx(10.0 * system.total_mass)
    assert np.allclose(big.joints[0].stiffness, np.asarray(system.joints[0].stiffness) * 40.0)


def test_a_family_result_is_not_changed_after_it_is_built():
    result = FamilyResult.empty("collinear", 2)
    with pytest.raises(dataclasses.FrozenInstanceError):
        result.rotations = None


def test_the_stability_requests_are_checked_by_the_library():
    """The domain rules of ``stability`` (one rebuild per joint, a known joint for the smallest spring,
    each equilibrium once however it is named) live in the library, not in the command."""
    from nbody_eq.equilibria.enumerate import solve
    from nbody_eq.errors import UsageError
    from nbody_eq.stability.requests import chosen_equilibria, joint_overrides

    system = load_system(str(CONFIGS / "hinged-panels.yaml"))
    overrides = joint_overrides(system, ["hinge1=ball"], "hinge2")
    assert list(overrides) == [0] and overrides[0].free == 3
    with pytest.raises(UsageError, match="given twice"):
        joint_overrides(system, ["hinge1=ball", "hinge1=hinge,axis=0:0:1"], None)
    with pytest.raises(UsageError, match="unknown joint 'nope'.*hinge1, hinge2"):
        joint_overrides(system, [], "nope")
    single = load_system(str(CONFIGS / "single-box.yaml"))
    result = solve(single, stability=False)
    assert [e.id for e in chosen_equilibria(result, ["e2", "E0002", "2", "1"], "single-box.yaml")] == [
        "E0002", "E0001"]
    assert len(chosen_equilibria(result, [], "single-box.yaml")) == len(result.equilibria) > 2
    with pytest.raises(UsageError, match="unknown equilibrium 'E9999'"):
        chosen_equilibria(result, ["E9999"], "single-box.yaml")
