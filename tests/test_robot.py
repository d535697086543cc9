"""One hand out of a whole robot (Pinocchio reduced model)."""

import warnings

import numpy as np
import pinocchio as pin
import pytest

from graspkit.exceptions import ModelError, UnknownName
from graspkit.kinematics.hand import world_jacobian, kinematics
from graspkit.kinematics.robot import hand_from_robot, models_table, resolve_robot, robot_models

G1 = "g1_29dof_with_hand_rev_1_0"


@pytest.fixture(scope="module")
def g1_hand():
    return hand_from_robot(G1, root_link="right_hand_palm_link")


def test_g1_hand_alone_has_only_hand_joints(g1_hand):
    """43 joints in the robot, 7 in the hand: the Jacobian of a fingertip has no columns of the
    legs or of the other arm, and the kinematics below the palm equal the full model's."""
    full = pin.buildModelFromUrdf(str(resolve_robot(G1)[0]))
    assert full.nq == 43
    h = g1_hand
    assert h.nz == 7 and all(j.startswith("right_hand_") for j in h.joint_names)
    # tips relative to the palm: full model at neutral + the same hand joints == reduced model
    rng = np.random.default_rng(2)
    z = np.clip(rng.normal(size=h.nz) * 0.5, h.lower, h.upper)
    h.set_configuration(dict(zip(h.joint_names, z)))
    qf = np.clip(np.zeros(full.nq), full.lowerPositionLimit, full.upperPositionLimit)
    for n, v in zip(h.joint_names, z):
        qf[full.joints[full.getJointId(n)].idx_q] = v
    df = full.createData()
    pin.framesForwardKinematics(full, df, qf)
    palm = df.oMf[full.getFrameId("right_hand_palm_link")]
    for link in ("right_hand_index_1_link", "right_hand_thumb_2_link", "right_hand_middle_1_link"):
        expect = (palm.inverse() * df.oMf[full.getFrameId(link)]).homogeneous
        assert np.allclose(h.link_placement(link), expect, atol=1e-12)
    kinematics(h.model, h.data, h.q)
    J = world_jacobian(h.model, h.data, h.link_frame_id("right_hand_index_1_link"))
    assert J.shape == (6, 7)
    assert np.linalg.matrix_rank(J[:, [h.joint_index("right_hand_index_0_joint"),
                                       h.joint_index("right_hand_index_1_joint")]]) == 2
    with pytest.raises(ModelError, match="which no joint moves"):
        h.moving_link_frame_id("left_hand_index_1_link")


def test_select_by_joints_and_locked_values():
    joints = ["right_hand_index_0_joint", "right_hand_index_1_joint"]
    h = hand_from_robot(G1, joints=joints, locked={"right_elbow_joint": 0.5})
    assert h.joint_names == tuple(joints)
    assert h.locked["right_elbow_joint"] == 0.5
    with pytest.raises(UnknownName, match=r"unknown joint 'right_hand_index_9_joint' of g1_29dof_with_hand_rev_1_0 \(not "
                                          r"a moving joint of the robot\); did you mean"):
        hand_from_robot(G1, joints=["right_hand_index_9_joint"])
    with pytest.raises(ModelError, match="exactly one of joints"):
        hand_from_robot(G1)


def test_every_example_robot_data_urdf_has_a_name():
    models = robot_models()
    for name in ("talos", "talos_reduced", "talos_full_v2", G1, "alex_psyonic_hands", "allegro_right_hand",
                 "paper_precision", "panda"):
        assert name in models
    rows = {r["name"]: r["hands"] for r in models_table()}
    assert rows["allegro_right_hand"] == ["palm_link"]
    assert set(rows[G1]) == {"left_hand_palm_link", "right_hand_palm_link"}
    assert "gripper_right_base_link" in rows["talos"] and rows["alex_psyonic_hands"] == ["LeftGripperYawLink", "RightGripperYawLink"]
    assert rows["double_pendulum"] == [] and rows["go2"] == []


def test_talos_gripper_and_fixed_mimic_warning():
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        h = hand_from_robot("talos", root_link="gripper_right_base_link")
    assert h.joint_names == ("gripper_right_joint",)
    assert any("fixed; their <mimic> of 'gripper_right_joint' is ignored" in str(w.message) for w in caught)


def test_alex_psyonic_mimic_prefix_resolved_or_mapped():
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        h = hand_from_robot("alex_psyonic_hands", root_link="RightPsyonicAbilityBaseLink")
    assert any("8 <mimic> tags name unknown joints, read with the follower's own prefix ('Left_index_q2' mimics "
               "'index_q1': read as 'Left_index_q1'" in str(w.message) for w in caught)
    assert h.mimics["Right_index_q2"].leader == "Right_index_q1"
    assert h.nz == 6 and h.model.nq == 10
    # an explicit prefix map wins over the guess (here: map the unprefixed names to the right hand)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        h2 = hand_from_robot("alex_psyonic_hands", root_link="LeftPsyonicAbilityBaseLink",
                             prefix_map={"index_q1": "Right_index_q1"})
    assert "Left_index_q2" not in h2.mimics           # follows a locked (right-hand) joint: locked too
    assert "Left_index_q2" not in h2.joint_names


def test_every_robot_with_a_hand_loads_it_or_says_why():
    """Every example-robot-data robot with a hand root found loads that hand alone (nz >= 1 and
    only joints below the root), or fails with one ModelError line (never another exception)."""
    from graspkit.kinematics.robot import _parse_urdf, hand_joints_below

    loaded = 0
    for row in models_table():
        for root in row["hands"][:1]:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                try:
                    h = hand_from_robot(row["name"], root_link=root)
                except ModelError as err:
                    assert "\n" not in str(err)
                    continue
            below = set(hand_joints_below(_parse_urdf(resolve_robot(row["name"])[0]), root))
            assert h.nz >= 1 and set(h.all_joint_names) <= below
            loaded += 1
    assert loaded >= 25


def test_whole_robots_load_by_name_as_hands():
    """hand: <name> works for every example-robot-data folder layout (robots/*/robots/ too)."""
    from graspkit.kinematics.hand import Hand

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        talos = Hand.load("talos")
        full = Hand.load("talos_full_v2")
    assert talos.urdf_path.name == "talos_reduced.urdf" and talos.nz > 30
    assert full.mimics and full.nz < full.model.nq           # the gripper fingers follow their motor joint
