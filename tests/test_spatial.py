"""Spatial algebra (graspkit.kinematics.spatial) against the closed forms of App. A and Murray et al."""

import numpy as np
import pinocchio as pin
import pytest

from graspkit.kinematics import spatial as sp


@pytest.fixture
def g():
    rng = np.random.default_rng(0)
    return sp.homogeneous(pin.exp3(rng.normal(size=3)), rng.normal(size=3))


def test_hat_is_cross_product():
    a, b = np.array([1.0, -2.0, 0.5]), np.array([0.3, 0.7, -1.1])
    np.testing.assert_allclose(sp.hat(a) @ b, np.cross(a, b), atol=1e-15)


def test_adjoint_closed_form(g):
    R, p = g[:3, :3], g[:3, 3]
    Ad = np.block([[R, sp.hat(p) @ R], [np.zeros((3, 3)), R]])
    np.testing.assert_allclose(sp.adjoint(g), Ad, atol=1e-14)
    np.testing.assert_allclose(sp.coadjoint(g), np.linalg.inv(Ad).T, atol=1e-12)
    np.testing.assert_allclose(sp.adjoint(sp.inverse(g)), np.linalg.inv(Ad), atol=1e-12)


def test_power_preserved(g):
    """w^a . xi^a = w^b . xi^b: Ad and Ad^{-T} are dual."""
    rng = np.random.default_rng(1)
    xi, w = rng.normal(size=6), rng.normal(size=6)
    assert np.isclose((sp.coadjoint(g) @ w) @ (sp.adjoint(g) @ xi), w @ xi)


def test_ad_and_dual_cross():
    rng = np.random.default_rng(2)
    xi, eta, w = rng.normal(size=(3, 6))
    # ad_xi eta = d/dt Ad_{exp(t xi)} eta at t = 0
    h = 1e-6
    fd = (sp.adjoint(pin.exp6(pin.Motion(h * xi)).homogeneous) - sp.adjoint(pin.exp6(pin.Motion(-h * xi)).homogeneous)) / (2 * h)
    np.testing.assert_allclose(sp.ad(xi), fd, atol=1e-8)
    np.testing.assert_allclose(sp.dual_cross(xi, w), -sp.ad(xi).T @ w, atol=1e-13)
    np.testing.assert_allclose(sp.ad(xi) @ eta, pin.Motion(xi).cross(pin.Motion(eta)).vector, atol=1e-13)
    # closed form [[w^, v^], [0, w^]] (ad now reads Pinocchio's Motion.action)
    W, V = sp.hat(xi[3:]), sp.hat(xi[:3])
    np.testing.assert_allclose(sp.ad(xi), np.block([[W, V], [np.zeros((3, 3)), W]]), atol=1e-15)
    # the matrix of xi -> xi x* w, for every xi (columns: unit twists)
    D = sp.dual_cross_matrix(w)
    np.testing.assert_allclose(D, np.column_stack([sp.dual_cross(e, w) for e in np.eye(6)]), atol=1e-15)
    np.testing.assert_allclose(D @ xi, sp.dual_cross(xi, w), atol=1e-13)


def test_rotation_twist():
    xi = sp.rotation_about_point_twist([0, 0, 1], [0, 1, 0])
    np.testing.assert_allclose(xi, [1, 0, 0, 0, 0, 1])   # paper eq. (67), xi_2 with L = 1
    with pytest.raises(ValueError):
        sp.se3(np.eye(3))
