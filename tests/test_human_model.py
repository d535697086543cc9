"""SynGrasp paradigmatic human hand (models/human_paradigmatic): URDF vs SynGrasp 2.2 numbers.

The cross-checks read SynGrasp 2.2's own numbers for this hand, bundled in
tests/data/syngrasp_paradigmatic/ (SynGrasp run in GNU Octave on its paradigmatic hand; see its README).
"""

from __future__ import annotations

import importlib.util
import json
import math
from pathlib import Path

import numpy as np
import pytest

import pinocchio as pin

ROOT = Path(__file__).resolve().parents[1]
MODEL_DIR = ROOT / "graspkit" / "models" / "human_paradigmatic"
URDF = MODEL_DIR / "hand.urdf"
REF_JSON = ROOT / "tests" / "data" / "syngrasp_paradigmatic" / "paradigmatic_demo_case.json"

FINGERS = ("thumb", "index", "middle", "ring", "little")
JOINTS = [f"{f}_{j}" for f in FINGERS for j in range(1, 5)]
TIPS = [f"{f}_tip" for f in FINGERS]
RTOL = 1e-9


def _load_generator():
    spec = importlib.util.spec_from_file_location("_gen_human_paradigmatic",
                                                  MODEL_DIR / "generate_urdf.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _mat(m):
    return np.asarray(m["data"], dtype=float).reshape(m["shape"])


def _close(actual, desired, rtol=RTOL):
    """Relative check scaled by the size of the reference (robust to zero entries)."""
    actual, desired = np.asarray(actual, float), np.asarray(desired, float)
    scale = max(float(np.abs(desired).max()), 1.0)
    np.testing.assert_allclose(actual, desired, rtol=rtol, atol=rtol * scale)


@pytest.fixture(scope="module")
def gen():
    return _load_generator()


@pytest.fixture(scope="module")
def ref():
    return json.loads(REF_JSON.read_text())


@pytest.fixture(scope="module")
def model():
    return pin.buildModelFromUrdf(str(URDF))


@pytest.fixture(scope="module")
def qm():
    import yaml

    doc = yaml.safe_load((MODEL_DIR / "mean_posture.yaml").read_text())
    assert doc["units"] == "rad"
    assert doc["joint_order"] == JOINTS
    q = np.asarray(doc["qm"], dtype=float)
    assert q.shape == (20,)
    assert [doc["qm_by_joint"][n] for n in JOINTS] == list(q)
    return q


def _fk(model, q):
    data = model.createData()
    pin.forwardKinematics(model, data, q)
    pin.updateFramePlacements(model, data)
    return data


def _dh_fk(finger: dict, q4) -> list[np.ndarray]:
    """Pure-numpy SynGrasp DH chain (mm): [base, T_1, ..., T_4] (frame 0..4)."""
    T = np.asarray(finger["base"], float)
    frames = [T]
    for (alpha, a, _theta, d), th in zip(finger["dh"], q4):
        ct, st, ca, sa = math.cos(th), math.sin(th), math.cos(alpha), math.sin(alpha)
        A = np.array([[ct, -st * ca, st * sa, a * ct],
                      [st, ct * ca, -ct * sa, a * st],
                      [0.0, sa, ca, d],
                      [0.0, 0.0, 0.0, 1.0]])
        T = T @ A
        frames.append(T)
    return frames


# ----------------------------------------------------------------------------- repo only
def test_urdf_regenerates_byte_identically(gen):
    assert gen.build_urdf() == URDF.read_text(encoding="utf-8")
    assert gen.build_urdf() == gen.build_urdf()
    assert gen.main(["--check"]) == 0


def test_pinocchio_joint_order_is_syngrasp_column_order(model, gen):
    assert model.nq == model.nv == 20
    assert list(model.names)[1:] == JOINTS == gen.joint_names()
    assert [model.idx_qs[model.getJointId(n)] for n in JOINTS] == list(range(20))
    assert all(model.joints[i].shortname() == "JointModelRZ" for i in range(1, 21))
    for tip in TIPS:
        assert model.existFrame(tip)
    assert (MODEL_DIR / "joint_order.txt").read_text().split() == JOINTS


def test_mean_posture_inside_limits(model, qm):
    assert np.all(qm > model.lowerPositionLimit) and np.all(qm < model.upperPositionLimit)


def test_santello_matrix_shape():
    S = np.loadtxt(MODEL_DIR / "santello_synergies.csv", delimiter=",")
    assert S.shape == (20, 15) and np.all(np.isfinite(S))


def test_urdf_matches_dh_at_random_configurations(model, gen):
    data_file = gen.load_data()
    assert data_file["units"]["length"] == "mm"
    rng = np.random.default_rng(9)
    for _ in range(5):
        q = rng.uniform(-2.0, 2.0, 20)
        data = _fk(model, q)
        for k, finger in enumerate(data_file["fingers"]):
            frames = _dh_fk(finger, q[4 * k:4 * k + 4])
            tip = data.oMf[model.getFrameId(TIPS[k])]
            _close(tip.translation * 1000.0, frames[-1][:3, 3])
            _close(tip.rotation, frames[-1][:3, :3])
            for j in range(4):  # joint j+1 sits on frame j (z axis = joint axis)
                oMi = data.oMi[model.getJointId(f"{FINGERS[k]}_{j + 1}")]
                _close(oMi.translation * 1000.0, frames[j][:3, 3])
                _close(oMi.rotation[:, 2], frames[j][:3, 2])


def test_yourdfpy_loads_and_agrees_with_pinocchio(model, qm):
    import yourdfpy
    robot = yourdfpy.URDF.load(str(URDF), load_meshes=False, build_collision_scene_graph=False)
    assert list(robot.actuated_joint_names) == JOINTS
    robot.update_cfg(qm)
    data = _fk(model, qm)
    for tip in TIPS:
        T = robot.get_transform(tip, "palm")
        _close(T, data.oMf[model.getFrameId(tip)].homogeneous)


# ----------------------------------------------------------------------------- vs SynGrasp
def test_data_files_equal_syngrasp_export(ref, gen, qm):
    data_file = gen.load_data()
    for k, (f_ref, f) in enumerate(zip(ref["model"]["fingers"], data_file["fingers"])):
        assert f["name"] == FINGERS[k]
        np.testing.assert_array_equal(np.asarray(f["base"], float), _mat(f_ref["base"]))
        np.testing.assert_array_equal(np.asarray(f["dh"], float), _mat(f_ref["DH_home"]))
        assert f["q_index"] == [4 * k + 1, 4 * k + 2, 4 * k + 3, 4 * k + 4]
        assert list(_mat(f_ref["q_index"]).ravel()) == f["q_index"]
    np.testing.assert_array_equal(qm, _mat(ref["inputs"]["qm"]).ravel())
    np.testing.assert_array_equal(qm, _mat(ref["inputs"]["q"]).ravel())
    S = np.loadtxt(MODEL_DIR / "santello_synergies.csv", delimiter=",")
    np.testing.assert_array_equal(S, _mat(ref["inputs"]["S_santello_full"]))
    np.testing.assert_array_equal(S[:, :4], _mat(ref["inputs"]["S"]))


def test_fingertips_and_joints_at_qm(ref, model, qm):
    data = _fk(model, qm)
    for k, f in enumerate(ref["model"]["fingers"]):
        np.testing.assert_array_equal(_mat(f["DH_grasp"])[:, 2], qm[4 * k:4 * k + 4])
        T_ref = _mat(f["tip_T_grasp"])
        tip = data.oMf[model.getFrameId(TIPS[k])]
        _close(tip.translation * 1000.0, T_ref[:3, 3])
        _close(tip.rotation, T_ref[:3, :3])
        pos = _mat(f["joint_positions_grasp"])      # 3x5: joints 1..4, then the tip
        axes = _mat(f["joint_axes_grasp"])          # 3x4: z_{j-1}
        points = _mat(f["joint_points_grasp"])      # 3x4: o_{j-1}
        for j in range(4):
            oMi = data.oMi[model.getJointId(f"{FINGERS[k]}_{j + 1}")]
            _close(oMi.translation * 1000.0, pos[:, j])
            _close(oMi.translation * 1000.0, points[:, j])
            _close(oMi.rotation[:, 2], axes[:, j])
        _close(tip.translation * 1000.0, pos[:, 4])


def test_home_pose_and_twists_match(ref, model):
    q0 = np.zeros(20)
    data = model.createData()
    pin.computeJointJacobians(model, data, q0)
    pin.updateFramePlacements(model, data)
    for k, f in enumerate(ref["model"]["fingers"]):
        T_ref = _mat(f["tip_T_home"])
        T = data.oMf[model.getFrameId(TIPS[k])]
        _close(T.translation * 1000.0, T_ref[:3, 3])
        _close(T.rotation, T_ref[:3, :3])
        # Space-frame twists [v; w] (v = -w x p) = columns of Pinocchio's WORLD Jacobian.
        tw = _mat(f["twists_home_space"])
        for j in range(4):
            jid = model.getJointId(f"{FINGERS[k]}_{j + 1}")
            col = pin.getJointJacobian(model, data, jid, pin.WORLD)[:, model.idx_vs[jid]]
            _close(np.r_[col[:3] * 1000.0, col[3:]], tw[:, j])


def test_contacts_are_at_the_fingertips(ref, model, qm):
    """SGaddFtipContact: link 4 (last), alpha = 1, hard finger -> contact = fingertip frame."""
    inp = ref["inputs"]
    cp = _mat(inp["contact_points"])
    np.testing.assert_array_equal(_mat(inp["contact_finger"]).ravel(), [1, 2, 3, 4, 5])
    np.testing.assert_array_equal(_mat(inp["contact_link"]).ravel(), [4] * 5)
    np.testing.assert_array_equal(_mat(inp["contact_alpha"]).ravel(), [1] * 5)
    np.testing.assert_array_equal(_mat(inp["contact_type"]).ravel(), [1] * 5)
    np.testing.assert_array_equal(_mat(inp["cp_raw"])[:3], cp)
    data = _fk(model, qm)
    dh = _load_generator().load_data()["fingers"]
    for k in range(5):
        tip = data.oMf[model.getFrameId(TIPS[k])].translation * 1000.0
        _close(tip, cp[:, k])
        # Same point from SynGrasp's rule: frame of link l (joint l) * Tx(alpha * a_l).
        a4 = dh[k]["dh"][3][1] / 1000.0
        oMi = data.oMi[model.getJointId(f"{FINGERS[k]}_4")]
        _close(oMi.act(np.array([1.0 * a4, 0.0, 0.0])) * 1000.0, cp[:, k])


def test_tip_jacobian_equals_syngrasp_J(ref, model, qm):
    data = model.createData()
    pin.computeJointJacobians(model, data, qm)
    pin.updateFramePlacements(model, data)
    rows_lwa, rows_world = [], []
    for tip in TIPS:
        fid = model.getFrameId(tip)
        rows_lwa.append(pin.getFrameJacobian(model, data, fid, pin.LOCAL_WORLD_ALIGNED)[:3])
        Jw = pin.getFrameJacobian(model, data, fid, pin.WORLD)  # spatial: velocity of origin
        p = data.oMf[fid].translation
        rows_world.append(Jw[:3] - pin.skew(p) @ Jw[3:])        # v_tip = v_O + w x p
    J_ref = _mat(ref["outputs"]["J"])                          # 15x20, mm/rad
    assert J_ref.shape == (15, 20)
    J = np.vstack(rows_lwa) * 1000.0
    _close(J, J_ref)
    _close(np.vstack(rows_world) * 1000.0, J_ref)
    assert np.linalg.norm(J - J_ref) / np.linalg.norm(J_ref) < RTOL
