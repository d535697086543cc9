"""Hand loading, configuration, mimic coupling and the error messages users see."""

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from graspkit.kinematics.contacts import Contact, selection_matrix, stiffness_matrix
from graspkit.exceptions import ModelError, StiffnessError, UnknownName
from graspkit.kinematics.grasp import Grasp, linearize
from graspkit.kinematics.hand import Hand, available_models, check_hessian_layout

DATA = Path(__file__).resolve().parent / "data"
MODELS = Path(__file__).resolve().parents[1] / "graspkit" / "models"


@pytest.fixture(scope="module")
def allegro():
    return Hand.load("allegro_right_hand")


def test_load_by_name(allegro):
    assert allegro.nz == 16 and allegro.model.nq == 16
    assert allegro.joint_names[4] == "joint_12.0"      # Pinocchio depth-first order: index, thumb, middle, ring
    assert "link_15.0_tip" in allegro.link_names
    assert {"allegro_right_hand", "allegro_left_hand", "paper_precision", "paper_power"} <= set(available_models())


def test_default_configuration_is_zero_clipped(allegro):
    allegro.set_configuration({})
    k = allegro.joint_names.index("joint_12.0")        # thumb base: lower limit 0.263 > 0
    assert allegro.z[k] == pytest.approx(allegro.lower[k]) and allegro.lower[k] > 0
    assert np.count_nonzero(allegro.z) == 1


def test_configuration_warnings_and_names(allegro):
    warns = allegro.set_configuration({"joint_1.0": 5.0, "joint_2.0": 0.2})
    assert len(warns) == 1 and "joint_1.0" in warns[0] and "outside its limits" in warns[0]
    assert allegro.configuration()["joint_2.0"] == 0.2
    with pytest.raises(UnknownName, match=r"unknown joint 'joint_1\.O'.*did you mean 'joint_1\.0'"):
        allegro.set_configuration({"joint_1.O": 0.1})
    allegro.set_configuration({})


def test_unknown_model_name():
    with pytest.raises(UnknownName, match=r"unknown hand model 'allegro_rigth_hand'.*did you mean 'allegro_right_hand'"):
        Hand.load("allegro_rigth_hand")
    with pytest.raises(ModelError, match="URDF file not found"):
        Hand.load("no/such/hand.urdf")


def test_unparsable_urdf():
    with pytest.raises(ModelError, match=r"URDF does not parse: .*broken\.urdf"):
        Hand.load(DATA / "broken.urdf")


def test_unknown_link_and_fixed_link(allegro):
    with pytest.raises(UnknownName, match=r"unknown link 'link_3.0_tipp'.*did you mean 'link_3.0_tip'"):
        linearize(Grasp(allegro, [Contact("c1", "link_3.0_tipp", (0, 0, 0), normal=(0, 0, 1))]))
    with pytest.raises(ModelError, match="which no joint moves"):
        linearize(Grasp(allegro, [Contact("c1", "palm_link", (0, 0, 0), normal=(0, 0, 1))]))


def test_zero_and_non_unit_normal():
    with pytest.raises(ModelError, match="the normal is zero"):
        Contact("c1", "link_3.0_tip", (0, 0, 0), normal=(0, 0, 0))
    with pytest.warns(UserWarning, match="normalised"):
        ct = Contact("c1", "link_3.0_tip", (0, 0, 0), normal=(0, 0, 2))
    assert np.allclose(ct.normal, [0, 0, 1]) and ct.notes
    with pytest.raises(UnknownName, match="unknown contact model 'hardfinger'.*hard_finger"):
        Contact("c1", "x", (0, 0, 0), normal=(0, 0, 1), model="hardfinger")
    with pytest.raises(ModelError, match="needs a normal or a rotation"):
        linearize(Grasp(Hand.load("paper_power"), [Contact("c1", "c1", (0, 0, 0))]))


def test_planar_checks():
    hand = Hand.load(MODELS / "paper_precision" / "hand.urdf")
    with pytest.raises(ModelError, match="must lie in the plane"):
        linearize(Grasp(hand, [Contact("c1", "f1_tip", (0, 0, 0), normal=(0, 0, 1), model="planar_hard_finger")], planar=True))
    with pytest.raises(ModelError, match="spatial models"):
        Grasp(hand, [Contact("c1", "f1_tip", (0, 0, 0), normal=(1, 0, 0))], planar=True)


def test_selection_and_stiffness():
    assert selection_matrix("soft_finger").shape == (6, 4)
    np.testing.assert_array_equal(selection_matrix("planar_complete").T @ np.arange(6), [0, 1, 5])
    np.testing.assert_allclose(stiffness_matrix("soft_finger", {"normal": 3, "tangential": 2, "torsional": 1}),
                               np.diag([2, 2, 3, 1]))
    np.testing.assert_allclose(stiffness_matrix("planar_hard_finger", {"normal": 3, "tangential": 2}), np.diag([2, 3]))
    with pytest.raises(StiffnessError, match=r"positive definite, got eigenvalues \[-1\.0, -1\.0, -1\.0\]"):
        stiffness_matrix("hard_finger", -np.eye(3))
    with pytest.raises(StiffnessError, match=r"unknown stiffness keys \['shear'\]"):
        stiffness_matrix("hard_finger", {"normal": 1, "shear": 2})
    with pytest.raises(UnknownName, match="unknown contact model 'soft_fingr'.*did you mean 'soft_finger'"):
        stiffness_matrix("soft_fingr", 1.0)


def test_hessian_layout_checked(allegro):
    assert check_hessian_layout() in ("native", "fortran_fix")
    # the layout chosen on the test chain also reads the Allegro's Hessians right (independent FD)
    from graspkit.kinematics.hand import kinematics, world_jacobian_derivative_fd, world_jacobian_hessian

    m, d = allegro.model, allegro.data
    q = np.random.default_rng(3).uniform(allegro.lower, allegro.upper)
    fid = allegro.link_frame_id("link_15.0_tip")
    kinematics(m, d, q, hessians=True)
    H = world_jacobian_hessian(m, d, fid)
    fd = world_jacobian_derivative_fd(m, d, q, fid)
    for k in range(m.nv):
        np.testing.assert_allclose(H[:, :, k], fd[:, :, k], atol=1e-8)
    assert np.abs(H).max() > 1e-2


# -------------------------------------------------------------------------------------------- mimic
@pytest.fixture(scope="module")
def mimic():
    with pytest.warns(UserWarning, match="mesh not found"):
        return Hand.load(DATA / "mimic_finger.urdf")


def test_mimic_coupling_structure(mimic):
    assert mimic.joint_names == ("j1", "j2") and mimic.model.nq == 3
    np.testing.assert_allclose(mimic.S_m, [[1, 0], [0, 1], [0, 0.7]])
    np.testing.assert_allclose(mimic.b, [0, 0, 0.1])
    assert any("does_not_exist.stl" in w for w in mimic.load_warnings)
    with pytest.raises(ModelError, match="coupled by <mimic> to 'j2'"):
        mimic.set_configuration({"j3": 0.1})


def test_mimic_J_Q_are_finite_differences(mimic):
    """J_z = J S_m and Q_z = S_m^T Q S_m: both equal finite differences in the independent z."""
    mimic.set_configuration({"j1": 0.3, "j2": -0.4})
    ct = Contact("c1", "tip", (0.01, 0.0, 0.0), normal=(0.6, 0.0, 0.8), model="soft_finger")
    f = np.array([0.3, -0.2, 1.0, 0.05])
    lin = linearize(Grasp(mimic, [ct], preload=f))
    assert lin.J.shape == (4, 2) and lin.Q.shape == (2, 2)
    g_ac = lin.reference.contact_poses[0]
    m, d = mimic.model, mimic.data
    fid = mimic.link_frame_id("tip")
    from graspkit.kinematics.spatial import adjoint, inverse

    def J_of(z):
        q = mimic.full_q(z)
        pin.computeJointJacobians(m, d, q)
        pin.updateFramePlacements(m, d)
        return ct.B.T @ adjoint(inverse(g_ac)) @ pin.getFrameJacobian(m, d, fid, pin.WORLD)

    def pos(z):   # contact point in world, to check J_z against a motion
        pin.framesForwardKinematics(m, d, mimic.full_q(z))
        return (d.oMf[fid].homogeneous @ np.append(ct.point, 1))[:3]

    z0, h = mimic.z, 1e-6
    Jfull = J_of(z0)
    np.testing.assert_allclose(lin.J, Jfull @ mimic.S_m, atol=1e-14)
    for k in range(2):
        e = np.zeros(2)
        e[k] = h
        dp = (pos(z0 + e) - pos(z0 - e)) / (2 * h)                     # linear velocity of the point
        np.testing.assert_allclose(lin.J[:3, k], g_ac[:3, :3].T @ dp, atol=1e-8)
        dtau = ((J_of(z0 + e) @ mimic.S_m).T @ f - (J_of(z0 - e) @ mimic.S_m).T @ f) / (2 * h)
        np.testing.assert_allclose(lin.Q[:, k], dtau, rtol=1e-6, atol=1e-9)
    assert np.abs(lin.Q).max() > 1e-3


def test_hessian_layout_error(monkeypatch):
    import graspkit.kinematics.hand as hand_mod
    from graspkit.exceptions import HessianLayoutError

    monkeypatch.setattr(hand_mod, "_HESSIAN_LAYOUT", None)
    monkeypatch.setattr(hand_mod.pin, "getFrameKinematicHessian", lambda *a: np.ones((6, 4, 4)))
    with pytest.raises(HessianLayoutError, match=r"matches no known memory layout.*add the new layout"):
        check_hessian_layout()


def test_other_unusable_urdfs(tmp_path):
    p = tmp_path / "notrobot.urdf"
    p.write_text("<?xml version='1.0'?><model name='x'/>")
    with pytest.raises(ModelError, match="root element is <model>"):
        Hand.load(p)
    p = tmp_path / "continuous.urdf"
    p.write_text("""<?xml version='1.0'?><robot name='c'><link name='a'/><link name='b'/>
      <joint name='j' type='continuous'><parent link='a'/><child link='b'/><axis xyz='0 0 1'/></joint></robot>""")
    with pytest.raises(ModelError, match="only revolute and prismatic"):
        Hand.load(p)
    assert Hand.load("allegro_right_hand").load_warnings == []
