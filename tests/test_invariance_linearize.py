"""Frame invariance of linearize():

* moving the whole scene by a rigid transform M (hand base placement, object pose moved with it)
  leaves G, J, Q (and Kc, the contact frames' components) unchanged; with u_param="world" the
  object coordinates' axes rotate with M, so Gt' = blkdiag(R0, R0) Gt and U' = U blkdiag(R0, R0)^T;
  with u_param="body" nothing changes;
* reordering the contacts permutes G's columns, J's rows and Kc consistently (Q, U unchanged).
"""

import numpy as np
import pinocchio as pin
import pytest
from scipy.linalg import block_diag

from graspkit.kinematics.contacts import Contact
from graspkit.kinematics.grasp import Grasp, ObjectFrame, linearize
from graspkit.kinematics.hand import Hand
from graspkit.kinematics.spatial import homogeneous

TIPS = ["link_3.0_tip", "link_15.0_tip", "link_7.0_tip", "link_11.0_tip"]


def make(hand, u_param, order=(0, 1, 2, 3), R_obj=None, seed=0):
    rng = np.random.default_rng(seed)
    hand.set_configuration(dict(zip(hand.joint_names, rng.uniform(hand.lower, hand.upper))))
    normals = rng.normal(size=(4, 3))
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    points = rng.normal(scale=0.01, size=(4, 3))
    models = ["soft_finger", "hard_finger", "soft_finger", "frictionless"]
    stiff = [np.diag([1.0, 2.0, 3.0, 0.1]), 5.0, {"normal": 7.0, "tangential": 4.0, "torsional": 0.2}, 9.0]
    pre = [rng.normal(size=4), rng.normal(size=3), rng.normal(size=4), rng.normal(size=1)]
    cts = [Contact(f"c{i + 1}", TIPS[i], points[i], normal=normals[i], model=models[i], stiffness=stiff[i]) for i in order]
    return Grasp(hand, cts, ObjectFrame(rotation=R_obj, u_param=u_param), preload=np.concatenate([pre[i] for i in order]), Kq=3.0)


@pytest.fixture(scope="module")
def M():
    rng = np.random.default_rng(42)
    return homogeneous(pin.exp3(rng.normal(size=3)), rng.normal(size=3))


@pytest.mark.parametrize("u_param", ["world", "body"])
def test_rigid_motion_of_the_scene(M, u_param):
    R_obj = pin.exp3(np.array([0.3, -0.2, 0.5]))
    lin = linearize(make(Hand.load("allegro_right_hand"), u_param, R_obj=R_obj))
    moved = Hand.load("allegro_right_hand", base_placement=M)
    lin2 = linearize(make(moved, u_param, R_obj=M[:3, :3] @ R_obj))
    R0 = block_diag(M[:3, :3], M[:3, :3])
    # the scene really moved
    np.testing.assert_allclose(lin2.reference.contact_positions_world,
                               lin.reference.contact_positions_world @ M[:3, :3].T + M[:3, 3], atol=1e-12)
    np.testing.assert_allclose(lin2.reference.object_pose, M @ lin.reference.object_pose, atol=1e-12)
    for name in ("G", "J", "Q", "Kc"):
        np.testing.assert_allclose(getattr(lin2, name), getattr(lin, name), atol=1e-10, err_msg=name)
    if u_param == "world":
        np.testing.assert_allclose(lin2.Gt, R0 @ lin.Gt, atol=1e-10)
        np.testing.assert_allclose(lin2.U, lin.U @ R0.T, atol=1e-10)
        assert np.abs(lin2.U - lin.U).max() > 1e-3       # U does change with "world"
    else:
        np.testing.assert_allclose(lin2.Gt, lin.Gt, atol=1e-10)
        np.testing.assert_allclose(lin2.U, lin.U, atol=1e-10)


def test_contacts_given_in_world_follow_the_transform(M):
    """Equivalent formulation: keep the hand, give contacts in world; moving them with M and the
    base with M is the same grasp as before."""
    hand = Hand.load("allegro_right_hand")
    g = make(hand, "world")
    lin = linearize(g)
    world_cts = []
    for ct, R in zip(g.contacts, lin.reference.contact_rotations_world):
        p = lin.reference.contact_positions_world[g.contacts.index(ct)]
        world_cts.append(Contact(ct.name, ct.link, M[:3, :3] @ p + M[:3, 3], rotation=M[:3, :3] @ R, frame="world",
                                 model=ct.model, stiffness=ct.stiffness))
    moved = Hand.load("allegro_right_hand", base_placement=M)
    moved.set_configuration(hand.configuration())
    lin2 = linearize(Grasp(moved, world_cts, ObjectFrame(rotation=M[:3, :3]), preload=g.preload, Kq=3.0))
    for name in ("G", "J", "Q"):
        np.testing.assert_allclose(getattr(lin2, name), getattr(lin, name), atol=1e-10, err_msg=name)


def test_reordering_contacts_permutes_consistently():
    hand = Hand.load("allegro_right_hand")
    lin = linearize(make(hand, "world"))
    order = (2, 0, 3, 1)
    lin2 = linearize(make(hand, "world", order=order))
    sizes = [4, 3, 4, 1]
    starts = np.r_[0, np.cumsum(sizes)[:-1]]
    perm = np.concatenate([np.arange(starts[i], starts[i] + sizes[i]) for i in order])
    np.testing.assert_allclose(lin2.G, lin.G[:, perm], atol=1e-12)
    np.testing.assert_allclose(lin2.Gt, lin.Gt[:, perm], atol=1e-12)
    np.testing.assert_allclose(lin2.J, lin.J[perm], atol=1e-12)
    np.testing.assert_allclose(lin2.Kc, lin.Kc[np.ix_(perm, perm)], atol=1e-12)
    np.testing.assert_allclose(lin2.preload, lin.preload[perm])
    np.testing.assert_allclose(lin2.Q, lin.Q, atol=1e-12)
    np.testing.assert_allclose(lin2.U, lin.U, atol=1e-12)
    assert list(lin2.f_labels) == [lin.f_labels[k] for k in perm]
