"""nbody_eq.model.so3, the one SO(3) module, against independent references: scipy's Rotation, the cross
product, explicit rotation matrices, and its own identities (exp/log inverse, orthonormality)."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from nbody_eq.model import so3


@pytest.fixture
def rotvecs():
    rng = np.random.default_rng(7)
    phi = rng.normal(size=(200, 3))
    phi *= (rng.uniform(0.0, np.pi, 200) / np.linalg.norm(phi, axis=1))[:, None]  # angles in [0, π)
    phi[:3] = [[0.0, 0.0, 0.0], [1e-9, -2e-9, 0.5e-9], [1e-5, 0.0, -1e-5]]  # the series branch, and near it
    return phi


def test_skew_is_the_cross_product_and_vee_inverts_it(rotvecs):
    w = np.random.default_rng(1).normal(size=rotvecs.shape)
    assert np.allclose(np.einsum("kab,kb->ka", so3.skew(rotvecs), w), np.cross(rotvecs, w), atol=1e-15)
    assert np.array_equal(so3.skew(rotvecs), -np.swapaxes(so3.skew(rotvecs), -1, -2))
    assert np.array_equal(so3.vee(so3.skew(rotvecs)), rotvecs)


def test_exp_is_scipys_rotation_of_the_rotation_vector(rotvecs):
    assert np.allclose(so3.exp(rotvecs), Rotation.from_rotvec(rotvecs).as_matrix(), rtol=0, atol=1e-15)


def test_exp_keeps_extended_precision():
    phi = np.array([0.3, -0.4, 1.2], dtype=np.longdouble)
    R = so3.exp(phi)
    assert R.dtype == np.longdouble
    defect = np.abs(R.T @ R - np.eye(3, dtype=np.longdouble)).max()
    assert defect <= 16 * np.finfo(np.longdouble).eps


def test_log_inverts_exp(rotvecs):
    assert np.allclose(so3.log(so3.exp(rotvecs)), rotvecs, rtol=0, atol=1e-12)


def test_rodrigues_is_the_rotation_about_an_axis():
    c, s = np.cos(0.7), np.sin(0.7)
    about_z = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    assert np.allclose(so3.rodrigues([0.0, 0.0, 5.0], 0.7), about_z, atol=1e-15)
    axes = np.eye(3)
    assert np.allclose(so3.rodrigues(axes, np.full(3, np.pi)) @ axes[:, :, None],  # a half turn keeps its axis
                       axes[:, :, None], atol=1e-15)


def test_angle_between_is_the_angle_of_the_relative_rotation(rotvecs):
    R1 = so3.exp(rotvecs[::-1])
    R2 = so3.exp(rotvecs) @ R1
    assert np.allclose(so3.angle_between(R1, R2)[3:], np.linalg.norm(rotvecs, axis=1)[3:], atol=1e-7)


def test_rotation_checks_reject_reflections_and_scalings(rotvecs):
    R = so3.exp(rotvecs)
    assert so3.is_rotation(R).all()
    assert not so3.is_rotation(R * np.array([1.0, 1.0, -1.0])).any()  # orthonormal, det −1
    assert not so3.is_rotation(1.001 * R).any()
    near = so3.nearest_rotation(R + 1e-6 * np.random.default_rng(2).normal(size=R.shape))
    assert so3.is_rotation(near, tol=1e-13).all() and np.allclose(near, R, atol=1e-5)


def test_the_docstring_examples_hold():
    """The numpydoc examples of so3 (and of the homotopy options and certificate) are run, not just read."""
    import doctest

    from nbody_eq.homotopy import certificate, options

    for module in (so3, options, certificate):
        failed, tried = doctest.testmod(module, optionflags=doctest.NORMALIZE_WHITESPACE)
        assert tried > 0 and failed == 0, module.__name__
