"""``linearize`` without a preload (issue #14): Q = U = 0 set directly and no kinematic Hessians,
bit for bit what the general computation (Hessian contraction, U products, drop_roundoff) gives.

Q (eqs. 22, 107) and U (eq. 120) are linear in the preload wrenches; with every f-bar_i = 0 each of
their terms is a signed zero, and drop_roundoff (threshold 0) writes +0.0 into every entry. The
general path is kept (``graspkit.kinematics.grasp._ZERO_PRELOAD_SHORTCUT = False``) and compared
here on every bundled config, random Allegro grasps (every spatial contact model, both ``u``
parametrisations, link- and world-frame contacts), a URDF with ``<mimic>`` joints and the paper's
planar hands: every matrix of the Linearization and of its ReferenceGeometry has the same bytes,
strides and signs of zero, and so have the §4 properties computed from them.
"""

import dataclasses
import warnings
from pathlib import Path

import numpy as np
import pytest

from graspkit.kinematics import grasp as grasp_mod
from graspkit.kinematics.contacts import Contact
from graspkit.kinematics.grasp import Grasp, linearize
from graspkit.kinematics.hand import Hand
from allegro_cases import TIPS, allegro, random_scene, scene_grid  # noqa: F401 (allegro: a fixture)

ROOT = Path(__file__).resolve().parents[1]


def _same(a, b, what: str) -> None:
    if isinstance(a, np.ndarray):
        assert isinstance(b, np.ndarray) and a.shape == b.shape and a.dtype == b.dtype, what
        assert a.strides == b.strides and a.tobytes() == b.tobytes(), what      # bytes: signs of 0 too
    elif isinstance(a, (tuple, list)):
        assert type(a) is type(b) and len(a) == len(b), what
        for k, (x, y) in enumerate(zip(a, b)):
            _same(x, y, f"{what}[{k}]")
    elif isinstance(a, dict):
        assert a.keys() == b.keys(), what
        for k in a:
            _same(a[k], b[k], f"{what}.{k}")
    else:
        assert a == b or (a is None and b is None), what


def _general(grasp: Grasp):
    grasp_mod._ZERO_PRELOAD_SHORTCUT = False
    try:
        return linearize(grasp)
    finally:
        grasp_mod._ZERO_PRELOAD_SHORTCUT = True


def assert_bitwise(grasp: Grasp) -> None:
    fast = linearize(grasp)
    ref = _general(grasp)
    assert not np.any(fast.Q) and not np.any(fast.U)
    assert not np.signbit(fast.Q).any() and not np.signbit(fast.U).any()
    for f in dataclasses.fields(fast):
        if f.name != "reference":
            _same(getattr(fast, f.name), getattr(ref, f.name), f.name)
    _same(fast.reference.__dict__, ref.reference.__dict__, "reference")
    if fast.S is not None and not fast.planar:
        from graspkit.analysis.properties import grasp_properties
        from graspkit.core.fgm import build_fgm

        def props(lin):
            try:
                return grasp_properties(build_fgm(lin, "soft_synergy"))
            except Exception as e:          # a degenerate grasp (e.g. one frictionless contact)
                return f"{type(e).__name__}: {e}"

        a, b = props(fast), props(ref)
        if isinstance(a, str) or isinstance(b, str):
            assert a == b
            return
        for name in ("internal_forces", "object_displacements", "compliance", "stiffness", "force_transmission",
                     "stiffness_check", "asymmetry", "warnings"):
            _same(getattr(a, name), getattr(b, name), name)
        _same(a.canonical.C, b.canonical.C, "C")
        assert a.internal_decision == b.internal_decision and a.displacement_decision == b.displacement_decision


@scene_grid
@pytest.mark.parametrize("preload", ["none", "zeros", "negative_zeros"])
def test_allegro_random(allegro, model, u_param, n, preload):
    rng = np.random.default_rng(100 * n + len(model) + len(u_param) + len(preload))
    cts, obj = random_scene(allegro, rng, model, u_param, n, rotate_object=n > 1)
    c = sum(ct.size for ct in cts)
    f = {"none": None, "zeros": np.zeros(c), "negative_zeros": -np.zeros(c)}[preload]
    S = rng.normal(size=(allegro.nz, 2))
    assert_bitwise(Grasp(allegro, cts, obj, preload=f, Kq=np.linspace(1, 2, allegro.nz), S=S))


def test_a_preload_takes_the_general_path(allegro):
    """One non-zero preload component: the Hessians are contracted (Q != 0 here)."""
    cts = [Contact(f"c{i + 1}", t, (0.0, 0.0, 0.0), normal=(0.0, 0.0, 1.0), model="soft_finger", stiffness=100.0)
           for i, t in enumerate(TIPS)]
    f = np.zeros(16)
    f[2] = 1.0
    lin = linearize(Grasp(allegro, cts, preload=f, Kq=1.0))
    assert np.any(lin.Q)
    _same(lin.Q, _general(Grasp(allegro, cts, preload=f, Kq=1.0)).Q, "Q")


def test_mimic_hand():
    hand = Hand.load(ROOT / "tests" / "data" / "mimic_finger.urdf")
    link = [n for n in hand.link_names if hand.model.frames[hand.link_frame_id(n)].parentJoint != 0][-1]
    rng = np.random.default_rng(5)
    hand.set_configuration(dict(zip(hand.joint_names, rng.uniform(hand.lower, hand.upper))))
    cts = [Contact("tip", link, (0.01, 0.0, 0.02), normal=(1, 0, 0), model="soft_finger", stiffness=10.0)]
    assert_bitwise(Grasp(hand, cts, Kq=3.0))


@pytest.mark.parametrize("config", sorted((ROOT / "configs").glob("*.yaml")), ids=lambda p: p.stem)
def test_bundled_configs_without_preload(config):
    """Every bundled config (paper planar hands, human paradigmatic hand, Allegro, ...), its preload
    removed."""
    from graspkit.api import load

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        g = load(config).grasp
    assert_bitwise(dataclasses.replace(g, preload=None))
