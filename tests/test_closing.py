"""Closing a hand along its synergies onto the object's collision geometry."""

import numpy as np
import pytest

from graspkit.exceptions import ModelError
from graspkit.kinematics.hand import Hand
from graspkit.kinematics.closing import chain_joints, close_hand, closing_direction
from graspkit.kinematics.geometry import hand_geometry, nearest_pairs, object_geometry

S74 = np.array([-0.2866, 0.0034, 0.2866, -0.0034])      # paper eq. (74)
CENTRE = [1.5, 1 + np.sqrt(3) / 2, 0.0]                 # paper sec. 9.1: circle of radius 1


@pytest.fixture(scope="module")
def paper():
    hand = Hand.load("paper_precision")
    g = np.eye(4)
    g[:3, 3] = CENTRE
    return hand, hand_geometry(hand), object_geometry({"type": "circle", "radius": 1.0}, g)


@pytest.mark.parametrize("mode", ["freeze", "rigid", "compliant"])
def test_paper_precision_hand_closes_onto_its_grasp(paper, mode):
    """From the wider posture z = -0.15 S the synergy S (74) closes the hand onto the sec. 9.1
    grasp: q = 0, tips at (0.5, 1 + sqrt3/2) and (2.5, 1 + sqrt3/2), normals +-x."""
    hand, hg, obj = paper
    res = close_hand(hg, obj, {"c1": "f1_tip", "c2": "f2_tip"}, -0.15 * S74, S74, mode=mode)
    assert np.abs(res.z).max() < 1e-6
    assert abs(res.t - 0.15) < 1e-6
    p1, p2 = res.contacts["c1"], res.contacts["c2"]
    assert np.linalg.norm(p1.point - [0.5, CENTRE[1], 0]) < 1e-6
    assert np.linalg.norm(p2.point - [2.5, CENTRE[1], 0]) < 1e-6
    assert np.linalg.norm(p1.normal - [1, 0, 0]) < 1e-6 and np.linalg.norm(p2.normal - [-1, 0, 0]) < 1e-6
    assert 0 <= p1.gap < 1e-4 and 0 <= p2.gap < 1e-4
    assert set(res.stopped) == {"j1", "j2", "j3", "j4"}


def test_freeze_stops_only_the_touching_chain(paper):
    """Object shifted right: finger 2 touches first; freeze stops j3, j4 and finger 1 keeps closing;
    rigid stops everything at the first touch, and finger 1 is then never reached."""
    hand, hg, obj = paper
    g = obj.pose.copy()
    g[0, 3] += 0.05
    shifted = obj.moved(np.eye(4) + np.pad(np.array([[0.05], [0], [0]]), ((0, 1), (3, 0))))
    assert np.allclose(shifted.pose, g)
    res = close_hand(hg, shifted, {"c1": "f1_tip", "c2": "f2_tip"}, -0.15 * S74, S74)
    assert res.touch_t["c2"] < res.touch_t["c1"]
    assert res.stopped["j3"] == res.stopped["j4"] == "contact c2"
    assert res.stopped["j1"] == "contact c1"
    for p in res.contacts.values():
        assert 0 <= p.gap < 1e-4 and abs(shifted.signed_distance(p.point)) < 1e-9
    # the frozen finger 2 is where it was at its touch: z3 = clip(z0 + t_touch d)
    assert abs(res.z[2] - (-0.15 + res.touch_t["c2"]) * S74[2]) < 1e-12
    with pytest.raises(ModelError, match=r"contact 'c1' \(link 'f1_tip'\) is never reached: its gap stays"):
        close_hand(hg, shifted, {"c1": "f1_tip", "c2": "f2_tip"}, -0.15 * S74, S74, mode="rigid")


def test_start_posture_penetrating(paper):
    hand, hg, obj = paper
    with pytest.raises(ModelError, match=r"already penetrates the object: contact 'c[12]' \(link 'f[12]_tip'\) is [0-9.]+ mm inside"):
        close_hand(hg, obj, {"c1": "f1_tip", "c2": "f2_tip"}, 0.1 * S74, S74)


def test_joint_limits_respected():
    """Allegro index closing onto a sphere out of its reach: every joint ends at its limit, reason
    'limit', and the contact is reported never reached with its gap."""
    hand = Hand.load("allegro_right_hand")
    hg = hand_geometry(hand)
    g = np.eye(4)
    g[:3, 3] = [0.3, 0.0, 0.3]
    obj = object_geometry({"type": "sphere", "radius": 0.02}, g)
    d = np.zeros(hand.nz)
    for j in ("joint_1.0", "joint_2.0", "joint_3.0"):
        d[hand.joint_index(j)] = 1.0
    with pytest.raises(ModelError, match=r"contact 'index' \(link 'link_3.0_tip'\) is never reached: its gap stays [0-9.]+ mm"):
        close_hand(hg, obj, {"index": "link_3.0_tip"}, hand.z_default, d)
    res = close_hand(hg, obj, {"index": "link_3.0_tip"}, hand.z_default, d, required=False)
    assert res.contacts == {} and res.notes
    for j in ("joint_1.0", "joint_2.0", "joint_3.0"):
        k = hand.joint_index(j)
        assert res.stopped[j] == "limit" and res.z[k] == pytest.approx(hand.upper[k])


def test_allegro_tripod_closes_with_tips_on_the_sphere():
    """Allegro thumb/index/middle along a synergy onto a 4 cm sphere: each 12 mm fingertip sphere
    touches (0 <= gap < 0.1 mm), the contact point is on the object (to 1e-9) and the normal is
    the sphere's analytic inward normal (to 1e-9)."""
    hand = Hand.load("allegro_right_hand")
    hg = hand_geometry(hand)
    c = np.array([0.10772, 0.02196, 0.00975])
    g = np.eye(4)
    g[:3, 3] = c
    obj = object_geometry({"type": "sphere", "radius": 0.0399}, g)
    S = np.zeros((hand.nz, 1))
    for j, v in {"joint_1.0": 0.4, "joint_2.0": 0.4, "joint_3.0": 0.3, "joint_5.0": 0.4, "joint_6.0": 0.4,
                 "joint_7.0": 0.3, "joint_13.0": 0.2, "joint_14.0": 0.3, "joint_15.0": 0.3}.items():
        S[hand.joint_index(j), 0] = v
    z0 = hand.z_from({"joint_12.0": 1.19, "joint_13.0": 0.5})
    links = {"thumb": "link_15.0_tip", "index": "link_3.0_tip", "middle": "link_7.0_tip"}
    res = close_hand(hg, obj, links, z0, closing_direction(S))
    assert set(res.contacts) == set(links)
    for n, p in res.contacts.items():
        assert 0 <= p.gap < 1e-4
        assert abs(np.linalg.norm(p.point - c) - 0.0399) < 1e-9
        assert np.linalg.norm(p.normal - (c - p.point) / 0.0399) < 1e-9
        assert set(hand.joint_names[k] for k in chain_joints(hand, links[n])) <= set(
            j for j, why in res.stopped.items() if why == f"contact {n}") | {"joint_0.0", "joint_4.0", "joint_12.0"}
    # the result is reproduced at fixed joints by contact detection alone
    again = nearest_pairs(hg, links.values(), obj, hand.full_q(res.z))
    for p, q in zip(res.contacts.values(), again):
        assert np.linalg.norm(p.point - q.point) < 1e-12


def test_closing_direction():
    S = np.array([[1.0, 0.0], [0.5, 2.0]])
    assert np.allclose(closing_direction(S), [1.0, 2.5])
    assert np.allclose(closing_direction(S, 2), [0.0, 2.0])
    with pytest.raises(ModelError, match="synergy 3 does not exist"):
        closing_direction(S, 3)
