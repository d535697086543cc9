"""Collision geometry: nearest points on the object's surface and inward normals, checked against
independent closed-form nearest points (a round fingertip of radius r at centre t: the object
point is the primitive's closest point to t, the gap |t - p| - r, the normal (p - t)/|p - t|)."""

import numpy as np
import pinocchio as pin
import pytest
import trimesh

from graspkit.exceptions import ModelError
from graspkit.kinematics.hand import Hand
from graspkit.kinematics.geometry import hand_geometry, nearest_pair, nearest_pairs, object_geometry, point_distances

TIP_R = 0.1


def _random_pose(rng, centre):
    g = np.eye(4)
    g[:3, :3] = pin.exp3(rng.normal(size=3))
    g[:3, 3] = centre
    return g


def _closest(kind, prm, p):
    """Closest surface point (body frame) to an OUTSIDE point p, and the outward face normal."""
    if kind == "sphere":
        return prm["radius"] * p / np.linalg.norm(p)
    if kind == "box":
        return np.clip(p, -0.5 * np.asarray(prm["size"]), 0.5 * np.asarray(prm["size"]))
    if kind == "cylinder":
        r, h = prm["radius"], prm["length"] / 2
        rho = np.hypot(p[0], p[1])
        xy = p[:2] * min(1.0, r / rho)
        return np.r_[xy, np.clip(p[2], -h, h)]
    if kind == "capsule":
        r, h = prm["radius"], prm["length"] / 2
        a = np.array([0, 0, np.clip(p[2], -h, h)])
        return a + r * (p - a) / np.linalg.norm(p - a)
    raise AssertionError(kind)


SHAPES = [
    ("sphere", {"radius": 0.3}),
    ("box", {"size": [0.4, 0.6, 0.8]}),
    ("cylinder", {"radius": 0.25, "length": 0.7}),
    ("capsule", {"radius": 0.2, "length": 0.5}),
]


@pytest.fixture(scope="module")
def tip():
    hand = Hand.load("paper_precision")
    hg = hand_geometry(hand, {"f1_tip": {"type": "sphere", "radius": TIP_R}})
    t = hand.link_placement("f1_tip")[:3, 3]
    return hand, hg, t


@pytest.mark.parametrize("kind,prm", SHAPES)
def test_primitive_points_and_normals(tip, kind, prm):
    hand, hg, t = tip
    rng = np.random.default_rng(3)
    checked = 0
    for _ in range(40):
        g = _random_pose(rng, t + rng.normal(size=3) * 0.6)
        obj = object_geometry({"type": kind, **prm}, g)
        p_b = obj.to_body(t)
        if obj.signed_distance(t) <= TIP_R + 1e-3:
            continue                        # only separated configurations have a closed form here
        q_b = _closest(kind, prm, p_b)
        q_w = g[:3, :3] @ q_b + g[:3, 3]
        pair = nearest_pair(hg, "f1_tip", obj)
        assert np.linalg.norm(pair.point - q_w) < 1e-6
        assert abs(pair.gap - (np.linalg.norm(t - q_w) - TIP_R)) < 1e-6
        assert abs(obj.signed_distance(pair.point)) < 1e-6          # on the object's surface
        n_expect = (q_w - t) / np.linalg.norm(q_w - t)               # inward: from the finger into the object
        assert np.linalg.norm(pair.normal - n_expect) < 1e-6
        assert np.linalg.norm(pair.point_link - (t + TIP_R * n_expect)) < 1e-6
        checked += 1
    assert checked >= 10


def test_analytic_normal_on_faces():
    """The analytic normal at face points (no witness direction needed): box, cylinder cap and side."""
    g = _random_pose(np.random.default_rng(0), [0.1, 0.2, 0.3])
    R = g[:3, :3]
    box = object_geometry({"type": "box", "size": [0.2, 0.4, 0.6]}, g)
    p = g[:3, :3] @ np.array([0.03, 0.2, -0.1]) + g[:3, 3]                 # on the +y face
    assert np.linalg.norm(box.inward_normal(p) - (-R[:, 1])) < 1e-12
    cyl = object_geometry({"type": "cylinder", "radius": 0.1, "length": 0.4}, g)
    p = R @ np.array([0.06, 0.08, 0.05]) + g[:3, 3]                         # side
    assert np.linalg.norm(cyl.inward_normal(p) - R @ np.array([-0.6, -0.8, 0])) < 1e-12
    p = R @ np.array([0.02, 0.01, -0.2]) + g[:3, 3]                         # bottom cap
    assert np.linalg.norm(cyl.inward_normal(p) - R[:, 2]) < 1e-12


def test_mesh_object_uses_convex_hull(tip, tmp_path):
    """A box written as an STL: the hull's nearest points and normals equal the box's."""
    hand, hg, t = tip
    size = [0.4, 0.6, 0.8]
    path = tmp_path / "box.stl"
    trimesh.creation.box(extents=size).export(path)
    rng = np.random.default_rng(5)
    checked = 0
    for _ in range(30):
        g = _random_pose(rng, t + rng.normal(size=3) * 0.6)
        mesh = object_geometry({"type": "mesh", "file": str(path)}, g)
        box = object_geometry({"type": "box", "size": size}, g)
        if box.signed_distance(t) <= TIP_R + 1e-3:
            continue
        a, b = nearest_pair(hg, "f1_tip", mesh), nearest_pair(hg, "f1_tip", box)
        assert np.linalg.norm(a.point - b.point) < 1e-6 and abs(a.gap - b.gap) < 1e-6
        assert np.linalg.norm(a.normal - b.normal) < 1e-6
        checked += 1
    assert checked >= 8
    # a non-convex mesh (an L of two boxes): contact is with its hull
    L = trimesh.util.concatenate([trimesh.creation.box(extents=[1, 0.2, 0.2]),
                                  trimesh.creation.box(extents=[0.2, 1, 0.2])])
    L.export(tmp_path / "L.stl")
    obj = object_geometry({"type": "mesh", "file": str(tmp_path / "L.stl")})
    hull = trimesh.Trimesh(L.vertices).convex_hull
    inside = np.array([0.2, 0.2, 0.0])            # in the hull, outside both boxes
    slack = np.einsum("ij,ij->i", hull.face_normals, hull.vertices[hull.faces[:, 0]]) - hull.face_normals @ inside
    assert abs(obj.signed_distance(inside) - (-slack.min())) < 1e-8


def test_penetration_is_negative_gap(tip):
    hand, hg, t = tip
    obj = object_geometry({"type": "sphere", "radius": 0.5}, _random_pose(np.random.default_rng(1), t + [0.55, 0, 0]))
    pair = nearest_pair(hg, "f1_tip", obj)
    assert abs(pair.gap - (0.55 - 0.5 - TIP_R)) < 1e-6 and pair.gap < 0


def test_point_tips_of_paper_urdf_and_circle():
    """The paper's planar URDF has point tips: at q = 0 both lie on the circle of sec. 9.1."""
    hand = Hand.load("paper_precision")
    hg = hand_geometry(hand)
    g = np.eye(4)
    g[:3, 3] = [1.5, 1 + np.sqrt(3) / 2, 0]
    obj = object_geometry({"type": "circle", "radius": 1.0}, g)
    p1, p2 = nearest_pairs(hg, ["f1_tip", "f2_tip"], obj)
    assert abs(p1.gap) < 1e-9 and abs(p2.gap) < 1e-9
    assert np.linalg.norm(p1.normal - [1, 0, 0]) < 1e-9 and np.linalg.norm(p2.normal - [-1, 0, 0]) < 1e-9
    d_link, d_obj = point_distances(hg, "f1_tip", obj, p1.point + [0, 0.01, 0])
    assert abs(d_link - 0.01) < 1e-9 and 0 < d_obj < 0.01


def test_whole_scene_moves_contacts_rigidly():
    """Moving the hand base and the object by one rigid motion moves point and normal rigidly."""
    spec = {"type": "cylinder", "radius": 0.03, "length": 0.2}
    g_obj = np.eye(4)
    g_obj[:3, 3] = [0.12, 0.02, 0.01]
    M = _random_pose(np.random.default_rng(9), [0.3, -0.2, 0.5])
    out = []
    for base, gobj in ((None, g_obj), (M, M @ g_obj)):
        hand = Hand.load("allegro_right_hand", base_placement=base)
        hand.set_configuration({"joint_1.0": 0.8, "joint_2.0": 0.8})
        out.append(nearest_pair(hand_geometry(hand), "link_3.0_tip", object_geometry(spec, gobj)))
    a, b = out
    assert np.linalg.norm(M[:3, :3] @ a.point + M[:3, 3] - b.point) < 1e-9
    assert np.linalg.norm(M[:3, :3] @ a.normal - b.normal) < 1e-9
    assert abs(a.gap - b.gap) < 1e-9


def test_bad_shapes(tmp_path):
    with pytest.raises(ModelError, match="unsupported object shape 'cone'"):
        object_geometry({"type": "cone", "radius": 1})
    with pytest.raises(ModelError, match="mesh file not found"):
        object_geometry({"type": "mesh", "file": str(tmp_path / "nope.stl")})
    (tmp_path / "junk.stl").write_text("this is not a mesh")
    with pytest.raises(ModelError, match="cannot read mesh"):
        object_geometry({"type": "mesh", "file": str(tmp_path / "junk.stl")})
    hand = Hand.load("paper_precision")
    with pytest.raises(ModelError, match=r"link 'f1_link1' has no collision geometry; give one in link_geometry.f1_link1"):
        hand_geometry(hand).link_objects("f1_link1")
