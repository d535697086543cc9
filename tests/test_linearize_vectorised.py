"""The vectorised ``linearize`` (all contacts at once, one Hessian contraction) equals the per-contact
composition of the documented matrix-level pieces (eqs. 6, 13, 14, 17, 107, 120) to 1e-12.

The reference below is the implementation ``linearize`` had before it was vectorised (issue #14):
one ``Ad`` product per contact, Pinocchio frame Jacobians and frame Hessians per contact
(:func:`~graspkit.kinematics.hand.world_jacobian_hessian`, layout checked by finite differences),
``grasp_matrix_body``, ``hand_jacobian_contact``, ``q_matrix`` and ``u_matrix``. Cases: the Allegro
hand with 1-4 contacts of every spatial model, world- and link-frame contacts, both ``u``
parametrisations, two contacts on one link (shared joint Hessian); the paper's planar hands; the
human paradigmatic hand; a URDF with ``<mimic>`` joints; every bundled config.
"""

from pathlib import Path

import numpy as np
import pytest

from graspkit.kinematics.contacts import Contact
from graspkit.kinematics.grasp import (Grasp, _attach, _poses, grasp_matrix_body, hand_jacobian_contact,
                                       linearize, object_jacobian, object_twists_world, preload_wrenches_world,
                                       q_matrix, u_matrix)
from graspkit.kinematics.hand import Hand, kinematics, world_jacobian, world_jacobian_hessian
from graspkit.kinematics.spatial import homogeneous
from allegro_cases import TIPS, allegro, random_scene, scene_grid  # noqa: F401 (allegro: a fixture)

ROOT = Path(__file__).resolve().parents[1]
KEYS = ("G", "Gt", "J", "Q", "U", "Kc", "Kq")


def reference(grasp: Grasp) -> dict:
    """G, Gt, J, Q, U, Kc, Kq and the contact poses, contact by contact (the pre-#14 linearize)."""
    hand, cts = grasp.hand, grasp.contacts
    model, data = hand.model, hand.data
    kinematics(model, data, hand.q, hessians=True)
    frames = _attach(hand, cts)
    g_ac = _poses(hand, frames)
    Js = [world_jacobian(model, data, cf.frame_id) for cf in frames]
    Hs = [world_jacobian_hessian(model, data, cf.frame_id) for cf in frames]
    Bs = [ct.B for ct in cts]
    p_b = np.mean([g[:3, 3] for g in g_ac], axis=0) if grasp.obj.position is None else np.asarray(grasp.obj.position)
    R_b = np.eye(3) if grasp.obj.rotation is None else np.asarray(grasp.obj.rotation)
    g_ab = homogeneous(R_b, p_b)
    f = np.asarray(grasp.preload, dtype=float)
    blocks = np.split(f, np.cumsum([B.shape[1] for B in Bs])[:-1])
    G = grasp_matrix_body(g_ab, g_ac, Bs)
    Gt = object_jacobian(R_b, grasp.obj.u_param).T @ G
    J = hand_jacobian_contact(Js, g_ac, Bs)
    w = preload_wrenches_world(g_ac, Bs, blocks)
    Q = q_matrix(Hs, w)
    U = u_matrix(Js, w, object_twists_world(g_ab, grasp.obj.u_param))
    Sm = hand.S_m
    J, Q, U = J @ Sm, Sm.T @ Q @ Sm, Sm.T @ U
    if grasp.planar:
        G, Gt, U = G[[0, 1, 5]], Gt[[0, 1, 5]], U[:, [0, 1, 5]]
    c = len(f)
    Kc = np.zeros((c, c))
    a = 0
    for ct in cts:
        Kc[a:a + ct.size, a:a + ct.size] = ct.K
        a += ct.size
    Kq = np.asarray(grasp.Kq, dtype=float)
    Kq = float(Kq) * np.eye(hand.nz) if Kq.ndim == 0 else (np.diag(Kq) if Kq.ndim == 1 else Kq)
    return {"G": G, "Gt": Gt, "J": J, "Q": Q, "U": U, "Kc": Kc, "Kq": Kq, "poses": np.array(g_ac), "g_ab": g_ab}


def assert_same(grasp: Grasp, tol: float = 1e-12) -> None:
    ref = reference(grasp)
    lin = linearize(grasp)
    for k in KEYS:
        M = getattr(lin, k)
        assert M.shape == ref[k].shape, k
        scale = max(1.0, np.abs(ref[k]).max())
        assert np.abs(M - ref[k]).max() <= tol * scale, (k, np.abs(M - ref[k]).max())
    assert np.abs(np.array(lin.reference.contact_poses) - ref["poses"]).max() <= tol
    assert np.abs(lin.reference.object_pose - ref["g_ab"]).max() <= tol
    assert np.allclose(lin.reference.preload_wrench_body, ref["G"] @ lin.preload, atol=tol, rtol=0)


@scene_grid
def test_allegro_random(allegro, model, u_param, n):
    rng = np.random.default_rng(100 * n + len(model) + len(u_param))
    cts, obj = random_scene(allegro, rng, model, u_param, n)
    c = sum(ct.size for ct in cts)
    assert_same(Grasp(allegro, cts, obj, preload=rng.normal(size=c), Kq=np.linspace(1, 2, allegro.nz)))


def test_allegro_two_contacts_on_one_link(allegro):
    """Contacts sharing a link share its joint's Jacobian and Hessian (summed wrenches in Q)."""
    rng = np.random.default_rng(3)
    allegro.set_configuration(dict(zip(allegro.joint_names, rng.uniform(allegro.lower, allegro.upper))))
    cts = [Contact("a", TIPS[0], (0.0, 0.0, 0.0), normal=(0, 0, 1), model="soft_finger", stiffness=100.0),
           Contact("b", TIPS[0], (0.01, 0.0, 0.0), normal=(0, 1, 0), model="hard_finger", stiffness=50.0),
           Contact("c", TIPS[1], (0.0, 0.01, 0.0), normal=(1, 0, 0), model="complete", stiffness=20.0),
           Contact("d", TIPS[0], (0.0, 0.0, 0.01), normal=(0.6, 0.8, 0), model="frictionless", stiffness=10.0)]
    assert_same(Grasp(allegro, cts, preload=rng.normal(size=14), Kq=2.0))


def test_benchmark_grasp(allegro):
    """The grasp of benchmarks/linearize.py: 4 soft fingers at the fingertip origins."""
    rng = np.random.default_rng(0)
    allegro.set_configuration(dict(zip(allegro.joint_names, rng.uniform(allegro.lower, allegro.upper))))
    cts = [Contact(f"c{i + 1}", t, (0.0, 0.0, 0.0), normal=(0.0, 0.0, 1.0), model="soft_finger", stiffness=100.0)
           for i, t in enumerate(TIPS)]
    assert_same(Grasp(allegro, cts, preload=rng.normal(size=16), Kq=1.0))



def test_built_linearization_equals_validated_one(allegro):
    """linearize's ``built=True`` (only the finiteness of its own blocks checked) gives the object the
    full validation gives; a non-finite block still raises the validation's error."""
    import dataclasses

    from graspkit.core.linearization import Linearization
    from graspkit.exceptions import NonFiniteError

    rng = np.random.default_rng(1)
    allegro.set_configuration(dict(zip(allegro.joint_names, rng.uniform(allegro.lower, allegro.upper))))
    cts = [Contact(f"c{i + 1}", t, (0.0, 0.0, 0.0), normal=(0.0, 0.0, 1.0), model="soft_finger", stiffness=100.0)
           for i, t in enumerate(TIPS)]
    lin = linearize(Grasp(allegro, cts, preload=rng.normal(size=16), Kq=1.0))
    kw = {f.name: getattr(lin, f.name) for f in dataclasses.fields(lin)}
    full = Linearization(**kw)
    for f in dataclasses.fields(lin):
        a, b = getattr(lin, f.name), getattr(full, f.name)
        assert (np.array_equal(a, b) if isinstance(a, np.ndarray) else a == b), f.name
    for key in KEYS:
        bad = dict(kw)
        bad[key] = kw[key].copy()
        bad[key][0, 0] = np.nan
        with pytest.raises(NonFiniteError):
            Linearization(**bad, built=True)


def test_mimic_hand():
    hand = Hand.load(ROOT / "tests" / "data" / "mimic_finger.urdf")
    link = [n for n in hand.link_names if hand.model.frames[hand.link_frame_id(n)].parentJoint != 0][-1]
    rng = np.random.default_rng(5)
    hand.set_configuration(dict(zip(hand.joint_names, rng.uniform(hand.lower, hand.upper))))
    cts = [Contact("tip", link, (0.01, 0.0, 0.02), normal=(1, 0, 0), model="soft_finger", stiffness=10.0)]
    assert_same(Grasp(hand, cts, preload=rng.normal(size=4), Kq=3.0))


@pytest.mark.parametrize("config", sorted((ROOT / "configs").glob("*.yaml")), ids=lambda p: p.stem)
def test_bundled_configs(config):
    """Every bundled config (paper planar hands, human paradigmatic hand, Allegro tripod)."""
    import warnings

    from graspkit.api import load

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        assert_same(load(config).grasp)
