"""The per-call shortcuts of linearize and of the SynGrasp-equivalent analysis (issue #14) give the
numbers of the computations they replace, bit for bit:

* ``linearize`` called again on a grasp (its plan kept, the Jacobians read from ``data.J``, the
  Hessian contraction over the support rows) equals the first call and a new Grasp's; a changed
  contact list or joint stiffness rebuilds the plan; the plan's frame placements (references into
  ``data.oMf``) follow a new configuration and a deep copy; a NaN reaches the one finiteness sum;
* the equilibration's block norms gathered from the Linearization's matrices (build_fgm's FGM) and
  from the equations' blocks (any other system) equal ``block_entries`` of the assembled FGM (the
  non-zero pass over ``A``), on every model of every bundled config;
* ``core.lapack`` equals ``numpy.linalg``.
"""

import warnings
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from graspkit.core import lapack
from graspkit.core.fgm import MODELS, BlockSystem, build_fgm, models_of
from graspkit.core.scaling import _block_list, _layout, _layout_values, block_entries, scaling_groups
from graspkit.exceptions import NonFiniteError
from graspkit.kinematics.grasp import Grasp, linearize

ROOT = Path(__file__).resolve().parents[1]
CONFIGS = sorted((ROOT / "configs").glob("*.yaml"))
KEYS = ("G", "Gt", "J", "Q", "U", "Kc", "Kq", "S", "Ks", "Sigma")


def grasp_of(cfg: Path) -> Grasp:
    import warnings

    from graspkit.api import load

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return load(cfg).grasp


def same(a, b) -> bool:
    return all((getattr(a, k) is None and getattr(b, k) is None) or np.array_equal(getattr(a, k), getattr(b, k))
               for k in KEYS)


@pytest.mark.parametrize("cfg", CONFIGS, ids=[c.stem for c in CONFIGS])
def test_linearize_again_is_bitwise_the_first(cfg):
    grasp = grasp_of(cfg)
    fresh = replace(grasp)                          # a new Grasp: no plan yet
    first = linearize(fresh)
    again = [linearize(grasp) for _ in range(3)]
    assert all(same(first, lin) for lin in again)
    assert np.array_equal(np.array(first.reference.contact_poses), np.array(again[-1].reference.contact_poses))
    assert first.reference.q_reference == again[-1].reference.q_reference


def test_plan_follows_the_contacts_and_the_stiffness():
    grasp = grasp_of(ROOT / "configs" / "allegro_tripod.yaml")
    lin = linearize(grasp)
    grasp.Kq = 2.0 * np.asarray(lin.Kq).diagonal()  # a new object: the plan is rebuilt
    assert np.allclose(linearize(grasp).Kq, 2.0 * lin.Kq)
    c2 = sum(ct.size for ct in grasp.contacts[:2])
    grasp.contacts, grasp.preload = grasp.contacts[:2], np.asarray(grasp.preload)[:c2]   # the layout follows
    two = linearize(grasp)
    assert two.c == sum(ct.size for ct in grasp.contacts)
    assert same(two, linearize(replace(grasp)))
    with pytest.raises(ValueError):                 # the plan's stiffness blocks are shared, read-only
        two.Kc[0, 0] = 1.0


def test_plan_follows_the_configuration_and_copies():
    """The plan's references into ``data.oMf`` follow a new configuration; a deep copy of the grasp
    (its hand and data copied) gets the copy's frames, not a snapshot of the original's."""
    import copy

    grasp = grasp_of(ROOT / "configs" / "allegro_tripod.yaml")
    hand = grasp.hand
    first = linearize(grasp)
    moved = copy.deepcopy(grasp)
    moved.hand.set_configuration(dict(zip(hand.joint_names, 0.5 * (hand.lower + hand.upper))))
    lin = linearize(moved)
    assert not np.array_equal(lin.J, first.J)
    assert same(lin, linearize(replace(moved)))              # a new Grasp on the moved hand
    assert same(first, linearize(grasp))                     # the original is where it was
    bad = replace(grasp, preload=np.full(grasp.c, np.nan))  # the one finiteness sum sees a NaN
    with pytest.raises(NonFiniteError):
        linearize(bad)


def unshared(grasp: Grasp):
    """``linearize`` of a copy of ``grasp`` with a plan built afresh (the plans' memo emptied)."""
    from graspkit.kinematics import grasp as G

    G._PLANS.clear()
    return linearize(replace(grasp))


def linearize_problem(problem):
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return problem.linearization


@pytest.mark.parametrize("cfg", CONFIGS, ids=[c.stem for c in CONFIGS])
def test_a_second_load_shares_the_plan_and_its_numbers(cfg):
    """A second load of one config shares the first plan's structure (the memo of equal hand model,
    contacts and stiffness values) with its own hand and frames when the two hands share their
    Pinocchio model; its numbers are those of a plan built afresh, bit for bit."""
    first, second = grasp_of(cfg), grasp_of(cfg)
    a, b = linearize(first), linearize(second)
    pa, pb = first._linearize_plan, second._linearize_plan
    shared = first.hand.model is second.hand.model           # (the URDF cache keeps the models of most hands)
    assert pb is not pa and (pb.xb_index is pa.xb_index) == shared and (pb.Kc is pa.Kc) == shared
    assert pb.hand is second.hand and pa.hand is first.hand                    # per-grasp state
    assert (pb._oMf is None) == (pb.fixed is not None) and (pb._oMf is None or pb._oMf[0] is second.hand.data)
    assert same(a, b) and same(b, unshared(second))
    assert np.array_equal(np.array(b.reference.contact_poses), np.array(unshared(second).reference.contact_poses))


def test_the_plans_memo_keeps_no_hand_alive():
    """The memo of plan structures keeps the hand model, not a grasp's hand and its data."""
    import gc
    import weakref

    from graspkit.kinematics import grasp as G

    G._PLANS.clear()
    grasp = grasp_of(ROOT / "configs" / "allegro_tripod.yaml")
    linearize(grasp)
    assert len(G._PLANS) == 1
    ref = weakref.ref(grasp.hand)
    del grasp
    gc.collect()
    assert ref() is None
    again = grasp_of(ROOT / "configs" / "allegro_tripod.yaml")
    assert same(linearize(again), unshared(again))


def test_plans_of_other_contacts_or_stiffness_are_not_shared():
    """One hand, other contacts (another config, a moved point, another model or stiffness), an
    edited Kq or K_sigma: each gets its own plan, and its numbers are a fresh plan's."""
    a, b = grasp_of(ROOT / "configs" / "human_syngrasp_example.yaml"), grasp_of(ROOT / "configs" / "human_tripod.yaml")
    assert a.hand.model is b.hand.model                      # one hand model (the URDF cache)
    la, lb = linearize(a), linearize(b)
    assert a._linearize_plan.xb_index is not b._linearize_plan.xb_index or la.c == lb.c
    assert same(lb, unshared(b)) and same(la, unshared(a))
    ct = a.contacts[0]
    variants = [replace(ct, point=np.asarray(ct.point) + 1e-3),
                replace(ct, model="soft_finger" if ct.model != "soft_finger" else "hard_finger"),
                replace(ct, stiffness=7.0)]
    for new in variants:
        moved = replace(a, contacts=[new, *a.contacts[1:]], preload=None)
        lin = linearize(moved)
        assert moved._linearize_plan.Kc is not a._linearize_plan.Kc
        assert same(lin, unshared(moved))
    stiff = replace(a, Kq=3.0 * np.asarray(la.Kq).diagonal())
    assert np.array_equal(linearize(stiff).Kq, 3.0 * la.Kq) and same(linearize(stiff), unshared(stiff))
    if la.S is not None:
        ks = replace(a, Ks=2.0 * np.ones(la.S.shape[1]))
        assert np.array_equal(linearize(ks).Ks, 2.0 * np.eye(la.S.shape[1]))


@pytest.mark.parametrize("case", ["human_syngrasp_example", "allegro_tripod"])
def test_what_if_problems_share_plans_and_keep_their_numbers(case):
    """The what-if API (with_joints, with_preload, with_contacts, with_object_pose) on a loaded
    problem: each result's linearization equals a fresh plan's; a new posture or preload keeps the
    contacts' values, so its plan shares the loaded one's structure."""
    import warnings

    from graspkit.api import load

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        g = load(ROOT / "configs" / f"{case}.yaml")
        base = linearize_problem(g)
        name = g.hand.joint_names[1]
        others = [g.with_joints({name: g.hand.configuration()[name] + 0.05}),
                  g.with_preload(squeeze=2.0),
                  g.with_contacts({g.grasp.contacts[0].name: {"stiffness": 250.0}}),
                  g.with_object_pose([0.001, 0.0, 0.0])]
    lins = [linearize_problem(h) for h in others]
    plans = [h.grasp._linearize_plan for h in others]
    for h, lin in zip(others, lins):
        assert same(lin, unshared(h.grasp))
    assert not np.array_equal(linearize_problem(others[0]).J, base.J)
    assert not np.array_equal(linearize_problem(others[2]).Kc, base.Kc)
    shared = g.grasp._linearize_plan
    if others[0].hand.model is g.hand.model:
        assert plans[0].Kc is shared.Kc and plans[1].Kc is shared.Kc and plans[2].Kc is not shared.Kc


@pytest.mark.parametrize("cfg", CONFIGS, ids=[c.stem for c in CONFIGS])
def test_block_norms_from_the_blocks_equal_those_of_A(cfg):
    lin = linearize(grasp_of(cfg))
    for model in models_of(lin):
        system = build_fgm(lin, model)
        rows, cols = scaling_groups(system)
        layout = _layout(system)
        ref = block_entries(system.A, rows, cols)
        assert layout[7] is not None                    # build_fgm's: from the Linearization's matrices
        for values in (_layout_values(system, layout[7]), None):
            if values is None:                          # the same layout from the blocks laid end to end
                bare = BlockSystem(system.variables, system.equations, system.inputs, system.model, system.lin)
                layout = _layout(bare)
                assert layout[7] is None
                values = np.concatenate([np.asarray(b, dtype=float).ravel() for b in _block_list(bare)])
            new = layout[2].norms(values)
            assert [e[:2] for e in new] == [e[:2] for e in ref]
            assert [np.log(e[2]) for e in new] == [e[2] for e in ref]


def test_lapack_wrappers_equal_numpy():
    rng = np.random.default_rng(5)
    for shape in ((6, 6), (15, 4), (4, 15), (20, 20), (3, 1)):
        a = rng.normal(size=shape)
        for full in (True, False):
            U, s, Vt = np.linalg.svd(a, full_matrices=full)
            u, s2, vt = lapack.svd(a, full_matrices=full)
            assert u.shape == U.shape and vt.shape == Vt.shape
            assert np.allclose(np.abs(u.T @ U).diagonal()[:min(shape)], 1.0, atol=1e-12)
            assert np.allclose(s2, s, rtol=1e-14, atol=0)
        assert np.allclose(lapack.singular_values(a), np.linalg.svd(a, compute_uv=False), rtol=1e-14, atol=0)
        q = lapack.qr_q(a)
        assert q.shape == np.linalg.qr(a)[0].shape and np.allclose(q @ (q.T @ a), a, atol=1e-12)
        sym = a.T @ a
        assert np.allclose(lapack.eigvalsh(sym), np.linalg.eigvalsh(sym), rtol=1e-12, atol=1e-12 * np.abs(sym).max())
        w, V = lapack.eigh(sym)                        # numpy's kernel: numpy's bits
        W, VV = np.linalg.eigh(sym)
        assert np.array_equal(w, W) and np.array_equal(V, VV)
        assert np.array_equal(lapack.eigh(np.stack([sym, 2.0 * sym]))[0], np.linalg.eigh(np.stack([sym, 2.0 * sym]))[0])
        if shape[0] == shape[1]:
            b = rng.normal(size=(shape[0], 3))
            assert np.array_equal(lapack.solve_nonsingular(a, b), np.linalg.solve(a, b))
    with warnings.catch_warnings():                      # singular after all: numpy's error, no warning first
        warnings.simplefilter("error")
        with pytest.raises(np.linalg.LinAlgError):
            lapack.solve_nonsingular(np.ones((3, 3)), np.ones((3, 1)))
    with pytest.raises(np.linalg.LinAlgError):            # a non-finite input: numpy's own error
        lapack.eigh(np.full((6, 6), np.nan))

    for n in (3, 6, 24):                               # solve_quiet: numpy's bits; singular: NaN, silently
        a, b = rng.normal(size=(n, n)), rng.normal(size=(n, 4))
        assert np.array_equal(lapack.solve_quiet(a, b), np.linalg.solve(a, b))
    before = np.geterr()
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert np.all(np.isnan(lapack.solve_quiet(np.ones((3, 3)), np.ones((3, 1)))))
    assert np.geterr() == before                       # the error state is restored


@pytest.mark.parametrize("cfg", CONFIGS, ids=[c.stem for c in CONFIGS])
def test_hessian_rows_from_each_tensor_equal_the_stacked_copy(cfg):
    """The contraction of the kinematic Hessians takes the support rows from each joint's tensor
    once the support pattern is known (memoised): the same Q and magnitudes as from the stacked copy."""
    from graspkit.kinematics import hand as H
    from graspkit.kinematics.grasp import _plan

    grasp = grasp_of(cfg)
    linearize(grasp)
    plan = _plan(grasp)
    if plan.hessian_layout != "fortran_fix":
        pytest.skip("Pinocchio's native Hessian layout: hessian_wrench_product")
    model, data = grasp.hand.model, grasp.hand.data
    rng = np.random.default_rng(7)
    wm = np.ascontiguousarray(rng.normal(size=(2, len(plan.uniq), 6)))
    key = (id(model), tuple(plan.uniq))
    H._SUPPORT_ROWS.pop(key, None)
    stacked = H._contract_hessians(model, data, plan.uniq, wm)      # the stacked copy (and the memo)
    assert key in H._SUPPORT_ROWS
    again = H._contract_hessians(model, data, plan.uniq, wm)        # from each tensor
    assert all(np.array_equal(a, b) for a, b in zip(stacked, again))
