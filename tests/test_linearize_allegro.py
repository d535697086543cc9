"""linearize() on the Allegro right hand (example-robot-data) against independent oracles:

* Q and U are central finite differences of J^T f-bar (relative error < 1e-6): for Q the object
  (hence the world wrench of the preload) is fixed and the joints move; for U the joints are fixed
  and the object contact frames move rigidly with the object along each coordinate u_j.
* contact positions equal yourdfpy forward kinematics (joint values passed by name) to 1e-9.
* G, J, Gt follow their definitions (eqs. 6, 14, 17) checked with a virtual object motion.
"""

import numpy as np
import pinocchio as pin
import pytest
import yourdfpy

from graspkit.kinematics.contacts import Contact
from graspkit.kinematics.grasp import Grasp, ObjectFrame, contact_positions_world, linearize
from graspkit.kinematics.hand import Hand
from graspkit.kinematics.spatial import adjoint, homogeneous, inverse

TIPS = ["link_3.0_tip", "link_15.0_tip", "link_7.0_tip", "link_11.0_tip"]   # index, thumb, middle, ring


@pytest.fixture(scope="module")
def hand():
    return Hand.load("allegro_right_hand")


def _unit(v):
    return v / np.linalg.norm(v)


def random_grasp(hand, seed, n_contacts, model, u_param="world"):
    rng = np.random.default_rng(seed)
    z = rng.uniform(hand.lower, hand.upper)
    warn = hand.set_configuration(dict(zip(hand.joint_names, z)))
    assert warn == []
    cts = [Contact(f"c{i + 1}", TIPS[i], rng.normal(scale=0.01, size=3), normal=_unit(rng.normal(size=3)),
                   model=model, stiffness={"normal": 100.0, "tangential": 50.0, "torsional": 0.1})
           for i in range(n_contacts)]
    R = pin.exp3(rng.normal(size=3))
    obj = ObjectFrame(rotation=R, u_param=u_param)
    c = sum(ct.size for ct in cts)
    return Grasp(hand, cts, obj, preload=rng.normal(size=c), Kq=np.linspace(1, 2, hand.nz))


def tau_object_fixed(hand, lin, fids, q):
    """J(q)^T f-bar with the object contact frames g_ac held at their reference poses."""
    m, d = hand.model, hand.data
    pin.computeJointJacobians(m, d, q)
    pin.updateFramePlacements(m, d)
    tau = np.zeros(m.nv)
    k = 0
    for g_ac, B, fid in zip(lin.reference.contact_poses, lin.reference.B, fids):
        aJ = pin.getFrameJacobian(m, d, fid, pin.WORLD)
        Ji = B.T @ adjoint(inverse(g_ac)) @ aJ
        tau += Ji.T @ lin.preload[k:k + B.shape[1]]
        k += B.shape[1]
    return tau


def object_pose(g_ab, u, u_param):
    """g_ab(u): 'world' = translate the {B} origin along world axes, rotate about world axes through it."""
    if u_param == "body":
        return g_ab @ pin.exp6(pin.Motion(np.asarray(u, float))).homogeneous
    return homogeneous(pin.exp3(u[3:]) @ g_ab[:3, :3], g_ab[:3, 3] + u[:3])


def tau_hand_fixed(hand, lin, fids, g_ab_u):
    """J(u)^T f-bar with the joints fixed and the contact frames carried by the object at g_ab_u."""
    m, d = hand.model, hand.data
    pin.computeJointJacobians(m, d, hand.q)
    pin.updateFramePlacements(m, d)
    g_ab = lin.reference.object_pose
    tau = np.zeros(m.nv)
    k = 0
    for g_ac, B, fid in zip(lin.reference.contact_poses, lin.reference.B, fids):
        g_ac_u = g_ab_u @ inverse(g_ab) @ g_ac
        aJ = pin.getFrameJacobian(m, d, fid, pin.WORLD)
        tau += (B.T @ adjoint(inverse(g_ac_u)) @ aJ).T @ lin.preload[k:k + B.shape[1]]
        k += B.shape[1]
    return tau


def rel_err(a, b):
    return np.abs(a - b).max() / max(np.abs(b).max(), 1e-12)


@pytest.mark.parametrize("n_contacts,model,u_param,seed", [
    (3, "hard_finger", "world", 1), (4, "hard_finger", "body", 2),
    (3, "soft_finger", "body", 3), (4, "soft_finger", "world", 4)])
def test_Q_U_are_finite_differences(hand, n_contacts, model, u_param, seed):
    grasp = random_grasp(hand, seed, n_contacts, model, u_param)
    lin = linearize(grasp)
    fids = [hand.link_frame_id(ct.link) for ct in grasp.contacts]
    q0, h = hand.q.copy(), 1e-5
    Q_fd = np.zeros((hand.nz, hand.nz))
    for k in range(hand.nz):
        e = np.zeros(hand.nz)
        e[k] = h
        Q_fd[:, k] = (tau_object_fixed(hand, lin, fids, q0 + e) - tau_object_fixed(hand, lin, fids, q0 - e)) / (2 * h)
    assert rel_err(lin.Q, Q_fd) < 1e-6
    g_ab = lin.reference.object_pose
    U_fd = np.zeros((hand.nz, 6))
    for j in range(6):
        e = np.zeros(6)
        e[j] = h
        U_fd[:, j] = (tau_hand_fixed(hand, lin, fids, object_pose(g_ab, e, u_param))
                      - tau_hand_fixed(hand, lin, fids, object_pose(g_ab, -e, u_param))) / (2 * h)
    assert rel_err(lin.U, U_fd) < 1e-6
    # tau-bar = J^T f-bar, and Q is not symmetric in general (no potential)
    np.testing.assert_allclose(lin.reference.tau_reference, lin.J.T @ lin.preload, atol=1e-12)
    assert lin.Q.shape == (16, 16) and lin.U.shape == (16, 6)


@pytest.mark.parametrize("u_param", ["world", "body"])
def test_G_Gt_J_definitions(hand, u_param):
    """C_o = Gt^T du is the contact-frame velocity of a virtual object motion, in contact axes,
    selected by B^T (eqs. 10-14); G^T is the same map from body twists (eq. 12)."""
    grasp = random_grasp(hand, 5, 4, "soft_finger", u_param)
    lin = linearize(grasp)
    g_ab = lin.reference.object_pose
    rng = np.random.default_rng(6)
    du, h = rng.normal(size=6), 1e-6
    rows = []
    for g_ac, B in zip(lin.reference.contact_poses, lin.reference.B):
        # body velocity of the object contact frame: log(g_ac^-1 g_ac(u)) / h
        g_ac_u = object_pose(g_ab, h * du, u_param) @ inverse(g_ab) @ g_ac
        g_ac_m = object_pose(g_ab, -h * du, u_param) @ inverse(g_ab) @ g_ac
        xi_c = (pin.log6(pin.SE3(inverse(g_ac) @ g_ac_u)).vector - pin.log6(pin.SE3(inverse(g_ac) @ g_ac_m)).vector) / (2 * h)
        rows.append(B.T @ xi_c)
    np.testing.assert_allclose(lin.Gt.T @ du, np.concatenate(rows), atol=1e-7)
    np.testing.assert_allclose(lin.Gt.T, lin.G.T @ lin.reference.J_o, atol=1e-14)


def test_contact_positions_match_yourdfpy(hand):
    grasp = random_grasp(hand, 7, 4, "hard_finger")
    robot = yourdfpy.URDF.load(str(hand.urdf_path), load_meshes=False, build_collision_scene_graph=False)
    rng = np.random.default_rng(8)
    for trial in range(3):
        cfg = dict(zip(hand.joint_names, rng.uniform(hand.lower, hand.upper)))
        robot.update_cfg(cfg)
        p = contact_positions_world(grasp, cfg)
        lin_points = []
        for ct in grasp.contacts:
            T = robot.get_transform(ct.link)
            lin_points.append(T[:3, :3] @ ct.point + T[:3, 3])
        np.testing.assert_allclose(p, lin_points, atol=1e-9)
    # at the reference, the linearisation's contact positions agree with yourdfpy too
    lin = linearize(grasp)
    robot.update_cfg(hand.configuration())
    for ct, pw in zip(grasp.contacts, lin.reference.contact_positions_world):
        T = robot.get_transform(ct.link)
        np.testing.assert_allclose(pw, T[:3, :3] @ ct.point + T[:3, 3], atol=1e-9)


def test_contact_frame_axes(hand):
    grasp = random_grasp(hand, 9, 3, "hard_finger")
    lin = linearize(grasp)
    for ct, R in zip(grasp.contacts, lin.reference.contact_rotations_world):
        R_link = hand.link_placement(ct.link)[:3, :3]
        np.testing.assert_allclose(R[:, 2], R_link @ ct.normal, atol=1e-12)   # z = normal, into the object
        np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-12)
    assert lin.f_labels[:4] == ("c1.fx", "c1.fy", "c1.fz", "c2.fx")
    assert lin.Kc[2, 2] == 100.0 and lin.Kc[0, 0] == 50.0


def test_synergy_function(hand):
    grasp = random_grasp(hand, 10, 4, "hard_finger")
    z0 = hand.z
    A = np.random.default_rng(11).normal(size=(hand.nz, 2))
    grasp.synergy_function = lambda s: z0 + A @ s + 0.5 * A @ (s * s)
    grasp.n_sigma = 2
    lin = linearize(grasp)
    np.testing.assert_allclose(lin.S, A, atol=1e-8)
    tau = lin.J.T @ lin.preload
    np.testing.assert_allclose(lin.Sigma, np.diag(A.T @ tau), atol=1e-5)   # d(S^T tau)/dsigma
    assert lin.Ks.shape == (2, 2)
