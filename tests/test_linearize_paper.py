"""linearize() on the URDFs of models/ reproduces the paper's printed matrices (sec. 9).

Precision grasp: eqs. (66), (68), (69). Power grasp: eqs. (76), (78), (79), with one erratum:
Q[4, 1] (1-based) is -3, not the printed +3 (eq. 111 gives ad(xi_1) xi_4 . w_2 = (-0.5, 2.5).(1, -1)
= -3, and only -3 makes the paper's own kinematic displacement (80) have dtau_4 = 0).
"""

from pathlib import Path

import numpy as np
import pytest

from graspkit.kinematics.contacts import Contact
from graspkit.kinematics.grasp import Grasp, ObjectFrame, contact_positions_world, linearize
from graspkit.kinematics.hand import Hand

MODELS = Path(__file__).resolve().parents[1] / "graspkit" / "models"
S3 = np.sqrt(3) / 2


@pytest.fixture(scope="module")
def precision():
    hand = Hand.load(MODELS / "paper_precision" / "hand.urdf")
    cts = [Contact("c1", "f1_tip", (0, 0, 0), model="planar_hard_finger", stiffness=10),
           Contact("c2", "f2_tip", (0, 0, 0), model="planar_hard_finger", stiffness=10)]
    return Grasp(hand, cts, ObjectFrame(shape={"type": "cylinder", "radius": 1.0, "length": 0.2}),
                 preload=[1, 1, -1, 1], Kq=10, planar=True)


@pytest.fixture(scope="module")
def power():
    hand = Hand.load("paper_power")
    cts = [Contact(f"c{i}", f"c{i}", (0, 0, 0), model="planar_hard_finger", stiffness=10) for i in range(1, 5)]
    return Grasp(hand, cts, preload=[1, 1, 1, -1, -1, 1, -1, -1], Kq=10, planar=True)


def test_precision_matrices(precision):
    lin = linearize(precision)
    G = [[1, 0, 1, 0], [0, 1, 0, 1], [0, -1, 0, 1]]
    J = [[-1.866, -0.866, 0, 0], [0.5, 0.5, 0, 0], [0, 0, -1.866, -0.866], [0, 0, -0.5, -0.5]]
    Q = [[0, 0, 0, 0], [1, 0, 0, 0], [0, 0, 0, 0], [0, 0, 1, 0]]
    U = [[1, -1, 3.366], [1, -1, 2.366], [1, 1, 3.366], [1, 1, 2.366]]
    np.testing.assert_allclose(lin.G, G, atol=1e-3)        # (66)
    np.testing.assert_allclose(lin.Gt, G, atol=1e-3)       # {B} parallel to {A}: Gt = G
    np.testing.assert_allclose(lin.J, J, atol=1e-3)        # (68)
    np.testing.assert_allclose(lin.Q, Q, atol=1e-3)        # (69)
    np.testing.assert_allclose(lin.U, U, atol=1e-3)        # (69)
    np.testing.assert_allclose(lin.Kc, 10 * np.eye(4))
    assert lin.planar and lin.nw == 3 and lin.c == 4 and lin.nq == 4
    assert lin.f_labels == ("c1.fx", "c1.fy", "c2.fx", "c2.fy")
    assert lin.joint_names == ("j1", "j2", "j3", "j4")
    np.testing.assert_allclose(lin.reference.object_pose[:3, 3], [1.5, 1 + S3, 0], atol=1e-12)
    np.testing.assert_allclose(lin.reference.contact_positions_world, [[0.5, 1 + S3, 0], [2.5, 1 + S3, 0]], atol=1e-12)
    np.testing.assert_allclose(lin.reference.preload_wrench_body, [0, 2, 0], atol=1e-12)


def test_power_matrices(power):
    lin = linearize(power)
    G = [[1, 0, 1, 0, 1, 0, 1, 0], [0, 1, 0, 1, 0, 1, 0, 1], [1, -1, -1, -1, 1, 1, -1, 1]]
    J = np.zeros((8, 8))
    J[:4, :4] = [[-1.5, -0.5, -0.5, 0], [0.5, 0.5, -0.5, 0], [-3.5, -2.5, -2.5, -1], [0.5, 0.5, -0.5, 1]]
    J[4:, 4:] = [[-1.5, -0.5, -0.5, 0], [-0.5, -0.5, 0.5, 0], [-3.5, -2.5, -2.5, -1], [-0.5, -0.5, 0.5, -1]]
    Q = np.zeros((8, 8))
    Q[2, :2] = [2, 2]
    Q[3, :3] = [-3, -2, -3]          # erratum: printed [3, -2, -3]
    Q[6, 4:6] = [2, 2]
    Q[7, 4:7] = [-3, -2, -3]
    U = [[0, -2, 3], [0, -2, 3], [0, -2, 1], [-1, -1, 2], [0, 2, 3], [0, 2, 3], [0, 2, 1], [-1, 1, 2]]
    np.testing.assert_allclose(lin.G, G, atol=1e-3)        # (76)
    np.testing.assert_allclose(lin.J, J, atol=1e-3)        # (78)
    np.testing.assert_allclose(lin.Q, Q, atol=1e-3)        # (79)
    np.testing.assert_allclose(lin.U, U, atol=1e-3)        # (79)
    np.testing.assert_allclose(lin.reference.object_pose[:3, 3], [1.5, 2.5, 0], atol=1e-12)
    np.testing.assert_allclose(lin.reference.preload_wrench_body, 0, atol=1e-12)   # w-bar = 0


def test_power_erratum_is_consistent_with_eq_80(power):
    """Kinematic displacement du_x (eq. 80): dq = 1e-3 [-1, 1, 0, 0, -1, 1, 0, 0] with df = 0 needs
    dtau = Q dq + U du = 0 (reference: dtau = 0), which holds with Q[3, 0] = -3."""
    lin = linearize(power)
    dq = 1e-3 * np.array([-1, 1, 0, 0, -1, 1, 0, 0])
    du = np.array([1e-3, 0, 0])
    np.testing.assert_allclose(lin.J @ dq, lin.Gt.T @ du, atol=1e-12)     # congruence C_h = C_o
    np.testing.assert_allclose(lin.Q @ dq + lin.U @ du, 0, atol=1e-12)


def test_precision_kinematic_displacement_eq_70(precision):
    lin = linearize(precision)
    dq = 1e-3 * np.array([-1, 1, -1, 1])
    du = np.array([1e-3, 0, 0])
    np.testing.assert_allclose(lin.J @ dq, lin.Gt.T @ du, atol=1e-12)
    np.testing.assert_allclose(lin.Q @ dq + lin.U @ du, 1e-3 * np.array([1, 0, 1, 0]), atol=1e-9)


def test_contact_positions_helper(precision):
    np.testing.assert_allclose(contact_positions_world(precision), [[0.5, 1 + S3, 0], [2.5, 1 + S3, 0]], atol=1e-12)
    p = contact_positions_world(precision, {"j1": np.pi / 2})   # finger 1 swings left
    np.testing.assert_allclose(p[0], [-(1 + S3), 0.5, 0], atol=1e-12)
    np.testing.assert_allclose(p[1], [2.5, 1 + S3, 0], atol=1e-12)


def test_planar_frictionless_normal(precision):
    """planar_frictionless transmits fy of a frame whose y axis is the in-plane normal."""
    hand = precision.hand
    cts = [Contact("c1", "f1_tip", (0, 0, 0), normal=(1, 0, 0), model="planar_frictionless"),
           Contact("c2", "f2_tip", (0, 0, 0), normal=(-1, 0, 0), model="planar_frictionless")]
    lin = linearize(Grasp(hand, cts, planar=True, preload=[1, 1]))
    np.testing.assert_allclose(lin.G, [[1, -1], [0, 0], [0, 0]], atol=1e-12)
    np.testing.assert_allclose(lin.J[0], [-1.866, -0.866, 0, 0], atol=1e-3)


def test_linearize_runs_kinematics_once(precision, monkeypatch):
    """One pass of forward kinematics + Jacobians + Hessians serves frames, poses, J, Q and U."""
    import graspkit.kinematics.grasp as grasp_mod

    calls = []
    real = grasp_mod.kinematics
    monkeypatch.setattr(grasp_mod, "kinematics", lambda *a, **k: calls.append(k) or real(*a, **k))
    lin = linearize(precision)
    assert calls == [{"hessians": True}]
    np.testing.assert_allclose(lin.Q, [[0, 0, 0, 0], [1, 0, 0, 0], [0, 0, 0, 0], [0, 0, 1, 0]], atol=1e-3)
