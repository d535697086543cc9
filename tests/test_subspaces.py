"""Task subspaces (§5-6) and input recovery (§9) on the paper's grasps and on random grasps."""

from __future__ import annotations

import json
import os
import sys
from dataclasses import replace

import numpy as np
import pytest

sys.path.insert(0, os.path.dirname(__file__))
from paper_cases import (PRECISION_S, PRECISION_S_EXACT, power_linearization,  # noqa: E402
                         precision_linearization, random_linearization)

from graspkit.core.fgm import build_fgm  # noqa: E402
from graspkit.core.rank import DEFAULT_RTOL  # noqa: E402
from graspkit.core.solve import find_x  # noqa: E402
from graspkit.core import lapack
from graspkit.analysis.subspaces import SUBSPACE_NAMES, compare_methods, decompose, kinematic_displacement, realize, rref_split, scaled_null_space, squeeze
from graspkit.analysis.subspaces import _normalise_columns, _null_space, methods_cross_check, subspace_report, subspace_summary
from graspkit.exceptions import ArgumentError, UnknownName
from graspkit.report.modes import decomposition_text, modes_dict, modes_text

PAPER = {
    # case -> (system factory, expected dims) (docs/paper_numbers.md §9)
    "precision_elastic": (lambda: build_fgm(precision_linearization(), "elastic"),
                          dict(kinematic=3, pure_squeeze=1, spurious_squeeze=0, redundant=0, external=3,
                               external_structural=0, internal_other=0)),
    "precision_synergy": (lambda: build_fgm(precision_linearization("paper"), "soft_synergy"),
                          dict(kinematic=0, pure_squeeze=1, spurious_squeeze=0, redundant=0, external=3,
                               external_structural=2, internal_other=0)),
    "power_elastic": (lambda: build_fgm(power_linearization(), "elastic"),
                      dict(kinematic=3, pure_squeeze=5, spurious_squeeze=0, redundant=0, external=3,
                           external_structural=0, internal_other=0)),
    "power_synergy": (lambda: build_fgm(power_linearization("paper"), "soft_synergy"),
                      dict(kinematic=0, pure_squeeze=1, spurious_squeeze=0, redundant=0, external=3,
                           internal_other=0)),
}


@pytest.mark.parametrize("case", list(PAPER))
@pytest.mark.parametrize("method", ["svd", "rref"])
def test_paper_dimensions(case, method):
    make, expected = PAPER[case]
    system = make()
    dec = decompose(system, method)
    for name, dim in expected.items():
        assert dec.dims[name] == dim, (case, method, name, dec.dims)
    assert sum(dec.dims[n] for n in SUBSPACE_NAMES if n != "external_structural") == dec.null_dim
    # each basis vector satisfies A dy = 0 and its defining conditions
    A = system.A
    for sub in dec.subspaces.values():
        assert sub.basis.shape == (A.shape[1], sub.dim)
        if sub.dim:
            assert np.abs(A @ sub.basis).max() < 1e-9
    for i in range(dec["pure_squeeze"].dim):
        m = dec["pure_squeeze"].mode(i)
        assert np.abs(m["w"]).max() < 1e-9 and np.abs(m["u"]).max() < 1e-9 and np.abs(m["f"]).max() == pytest.approx(1.0)
    for i in range(dec["kinematic"].dim):
        m = dec["kinematic"].mode(i)
        assert np.abs(m["w"]).max() < 1e-9 and np.abs(m["f"]).max() < 1e-9


def test_paper_null_dims_and_inputs():
    assert decompose(build_fgm(precision_linearization(), "elastic")).null_dim == 7
    dec = decompose(build_fgm(power_linearization(), "elastic"))
    assert dec.null_dim == 11 and build_fgm(power_linearization(), "elastic").shape == (43, 54)
    # inputs of every basis vector reproduce it through Find-X
    system = build_fgm(precision_linearization("paper"), "soft_synergy")
    dec = decompose(system)
    for sub in dec.subspaces.values():
        for i in range(sub.dim):
            r = find_x(system, {n: sub.inputs[n][:, i] for n in system.inputs})
            assert np.allclose(r.y, sub.basis[:, i], atol=1e-9)


def test_precision_synergy_squeeze_direction():
    """§9.1.2: the pure squeeze of S (74) is f ∝ [0.9039, 0, -0.9039, 0] per unit sigma_r."""
    system = build_fgm(precision_linearization("paper"), "soft_synergy")
    ps = decompose(system)["pure_squeeze"]
    m = ps.mode(0)
    assert np.allclose(m["f"] / m["f"][0], [1, 0, -1, 0], atol=1e-6)
    assert np.allclose(m["f"] / m["sigma_r"][0], [0.9039, 0, -0.9039, 0], atol=1e-4)


def test_tolerance_trap():
    """docs/paper_numbers.md §9.1.2: the printed S (74) on the exact geometry leaves u ~ 7e-7."""
    system = build_fgm(precision_linearization("paper", exact=True), "soft_synergy")
    u = find_x(system, {"sigma_r": [1.0]})["u"]
    assert 3e-7 < np.abs(u).max() < 2e-6
    dec = decompose(system)                                    # DEFAULT_RTOL = 1e-5
    assert dec.dims["pure_squeeze"] == 1 and dec.dims["spurious_squeeze"] == 0
    assert dec["pure_squeeze"].near and 2 < dec["pure_squeeze"].margin < 100
    assert any("pure_squeeze" in w for w in dec.warnings)
    for rtol in (1e-7, 1e-9):                                  # exact-zero-like test: spurious
        for method in ("svd", "rref"):
            tight = decompose(system, method, rtol=rtol)
            assert tight.dims["pure_squeeze"] == 0 and tight.dims["spurious_squeeze"] == 1, (rtol, method)
    rref = decompose(system, "rref")
    assert rref.dims == dec.dims and rref["pure_squeeze"].near
    # the same trap with printed matrices and the unrounded S; printed S on printed matrices is exact
    assert decompose(build_fgm(precision_linearization(PRECISION_S_EXACT), "soft_synergy"))["pure_squeeze"].near
    clean = decompose(build_fgm(precision_linearization(PRECISION_S), "soft_synergy"))
    assert clean.dims["pure_squeeze"] == 1 and not clean["pure_squeeze"].near
    assert clean["pure_squeeze"].margin > 1e3


# --- kinematic displacements (70)-(72), (80)-(82) and the squeeze (73) -------------------------

PRECISION_KINEMATIC = [
    # du, dtau, dq  (docs/paper_numbers.md; (71) with its sign erratum)
    ((0.001, 0, 0), [0.001, 0, 0.001, 0], [-0.001, 0.001, -0.001, 0.001]),
    ((0, -0.001, 0), [0.0010, 0.0027, -0.0010, -0.0027], [0.0017, -0.0037, -0.0017, 0.0037]),
    ((0, 0, 0.001), [0.003366, 0.0041, 0.003366, 0.0041], [0.0017, -0.0037, 0.0017, -0.0037]),
]


@pytest.mark.parametrize("du,tau,q", PRECISION_KINEMATIC)
def test_precision_kinematic_displacements(du, tau, q):
    system = build_fgm(precision_linearization(), "elastic")
    r = kinematic_displacement(system, du)
    assert r.feasible and r.free_dim == 0 and r.relative_residual < 1e-10
    assert np.allclose(r["tau"], tau, atol=6e-5), r["tau"]
    assert np.allclose(r["q"], q, atol=6e-5), r["q"]
    assert np.allclose(r["f"], 0) and np.allclose(r["w"], 0) and np.allclose(r["u"], du)
    # the input q_r that produces it, and (23) by hand: tau = U du + Q dq (f = 0)
    L = precision_linearization()
    assert np.allclose(r["tau"], L.U @ np.asarray(du) + L.Q @ r["q"], atol=1e-12)
    assert np.allclose(r.inputs["q_r"], r["q"] + r["tau"] / 10.0)


def test_precision_eq72_digits():
    """(72): paper prints 0.0033, 0.0040 (truncated). From the printed matrices dtau_2 = 2.366e-3 +
    dq_1 = 4.098e-3 (docs/paper_numbers.md gives 4.066e-3, i.e. 2.366e-3 + the rounded 1.7e-3)."""
    r = kinematic_displacement(build_fgm(precision_linearization(), "elastic"), (0, 0, 0.001))
    assert np.floor(r["tau"] * 1e4) / 1e4 == pytest.approx([0.0033, 0.0040, 0.0033, 0.0040])
    assert r["tau"][1] == pytest.approx(0.002366 + 0.001 * np.sqrt(3), abs=1e-6)


POWER_KINEMATIC = [
    ((0.001, 0, 0), [0] * 8, [-1, 1, 0, 0, -1, 1, 0, 0]),
    ((0, 0.001, 0), [-2, -2, 0, 0, 2, 2, 0, 0], [0, 1, -1, 0, 0, -1, 1, 0]),
    ((0, 0, 0.001), [3, 3, 0, 0, 3, 3, 0, 0], [-1.5, 1, 1.5, 0, -1.5, 1, 1.5, 0]),
]


@pytest.mark.parametrize("du,tau,q", POWER_KINEMATIC)
def test_power_kinematic_displacements(du, tau, q):
    r = kinematic_displacement(build_fgm(power_linearization(), "elastic"), du)
    assert r.feasible and r.free_dim == 0
    assert np.allclose(r["tau"], 1e-3 * np.asarray(tau), atol=1e-9)
    assert np.allclose(r["q"], 1e-3 * np.asarray(q), atol=1e-9)


def test_precision_squeeze_eq73_and_infeasible():
    system = build_fgm(precision_linearization(), "elastic")
    r = squeeze(system, [0.001, 0, -0.001, 0])
    assert r.feasible
    # (73): -0.0018 -0.0010 0.0018 0.0010 (first digits truncated) ; q = 1e-4 [-1, 1, 1, -1]
    assert np.allclose(r["tau"], [-0.001866, -0.000966, 0.001866, 0.000966], atol=1e-6)
    assert np.allclose(r["q"], [-1e-4, 1e-4, 1e-4, -1e-4], atol=1e-9)
    bad = squeeze(system, [0.001, 0.001, 0, 0])                  # only one squeeze direction exists
    assert not bad.feasible and bad.relative_residual > 0.1 and "residual" in bad.reason
    json.dumps(bad.to_dict())
    # a du that no kinematic displacement of the synergy hand can produce
    syn = build_fgm(precision_linearization("paper"), "soft_synergy")
    k = kinematic_displacement(syn, (0.001, 0, 0))
    assert not k.feasible


# --- RREF vs SVD, invariances -------------------------------------------------------------------

def test_rref_split_basic():
    M = np.array([[1.0, 2.0, 3.0], [2.0, 4.0, 6.0]])            # rank 1, 3 basis vectors
    sp = rref_split(M, 1e-10)
    assert sp.rank == 1 and sp.int.shape == (3, 2)
    assert np.abs(M @ sp.int).max() < 1e-12
    assert np.linalg.matrix_rank(sp.Pi) == 3


RANDOM_SHAPES = [  # (model, c, nq, ns, nw)
    ("soft_synergy", 4, 4, 1, 3), ("soft_synergy", 6, 4, 2, 3), ("soft_synergy", 9, 6, 2, 6),
    ("elastic", 4, 4, 1, 3), ("elastic", 6, 3, 1, 3), ("rigid", 6, 5, 1, 3), ("eigengrasp", 6, 6, 2, 3),
    ("soft_synergy", 4, 6, 3, 3), ("elastic", 4, 6, 1, 3),
]


@pytest.mark.parametrize("seed", range(3))
@pytest.mark.parametrize("model,c,nq,ns,nw", RANDOM_SHAPES)
def test_rref_agrees_with_svd_on_random_grasps(seed, model, c, nq, ns, nw):
    rng = np.random.default_rng(100 * seed + c + 7 * nq)
    lin = random_linearization(rng, c=c, nq=nq, ns=ns, nw=nw, planar=nw == 3)
    cmp = compare_methods(build_fgm(lin, model))
    assert cmp["agree"], cmp
    d = cmp["svd"]
    assert sum(d[n] for n in SUBSPACE_NAMES if n != "external_structural") == \
        scaled_null_space(build_fgm(lin, model)).dim


@pytest.mark.parametrize("case", list(PAPER))
def test_rref_agrees_with_svd_on_paper(case):
    assert compare_methods(PAPER[case][0]())["agree"]


def _rotated(lin, T, P):
    """Scene rotated by T (acting on u and w) and contacts permuted by P (acting on f)."""
    return replace(lin, G=T @ lin.G @ P.T, Gt=T @ lin.Gt @ P.T, J=P @ lin.J, U=lin.U @ T.T,
                   Kc=P @ lin.Kc @ P.T, f_labels=(), contact_names=())


def _planar_rotation(theta):
    c, s = np.cos(theta), np.sin(theta)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]])


@pytest.mark.parametrize("case", ["precision", "power", "random"])
def test_rotation_and_contact_order_invariance(case):
    rng = np.random.default_rng(5)
    if case == "precision":
        lin, model = precision_linearization("paper"), "soft_synergy"
        P = np.eye(4)[[2, 3, 0, 1]]                           # swap the two contacts
    elif case == "power":
        lin, model = power_linearization(), "elastic"
        P = np.eye(8)[[6, 7, 2, 3, 0, 1, 4, 5]]
    else:
        lin, model = random_linearization(rng, c=6, nq=5, ns=2), "soft_synergy"
        P = np.eye(6)[rng.permutation(6)]
    base = decompose(build_fgm(lin, model))
    for theta in (0.3, 2.0):
        T = _planar_rotation(theta)
        moved = decompose(build_fgm(_rotated(lin, T, P), model))
        assert moved.dims == base.dims
        for n in SUBSPACE_NAMES:
            a, b = base[n].margin, moved[n].margin
            assert (not np.isfinite(a) and not np.isfinite(b)) or b == pytest.approx(a, rel=1e-3) or min(a, b) > 1e8


def _rescaled(lin, D, E):
    """u' = D u and w' = E w (other units)."""
    Di = np.linalg.inv(D)
    return replace(lin, G=E @ lin.G, Gt=Di.T @ lin.Gt, U=lin.U @ Di)


def test_unit_change_invariance():
    """A change of unit of a whole variable block (u in mm, also rad -> mrad) leaves every
    decision and margin unchanged; since the scaling is per unit group with Curtis-Reid row and
    column scales, so do changes that rescale an equation (w in kN rescales (8)) or that differ
    inside a block (u in mm and rad)."""
    lin = precision_linearization("paper", exact=True)
    a = decompose(build_fgm(lin, "soft_synergy"))
    b = decompose(build_fgm(_rescaled(lin, 1e3 * np.eye(3), np.eye(3)), "soft_synergy"))
    assert a.dims == b.dims
    for n in SUBSPACE_NAMES:
        assert b[n].margin == pytest.approx(a[n].margin, rel=1e-6) or min(a[n].margin, b[n].margin) > 1e8
    c = decompose(build_fgm(_rescaled(lin, np.diag([1e3, 1e3, 1.0]), 1e-3 * np.eye(3)), "soft_synergy"))
    assert c.dims == a.dims
    for n in SUBSPACE_NAMES:
        assert c[n].margin == pytest.approx(a[n].margin, rel=1e-6) or min(a[n].margin, c[n].margin) > 1e8


# --- reports ------------------------------------------------------------------------------------

def test_report_helpers_are_json():
    system = build_fgm(precision_linearization("paper"), "soft_synergy")
    rep = subspace_report(system)
    assert rep["methods_agree"] and rep["dims"]["pure_squeeze"] == 1 and rep["rtol"] == DEFAULT_RTOL
    json.dumps(rep)
    md = modes_dict(build_fgm(precision_linearization(), "elastic"), "kinematic")
    assert md["subspaces"]["kinematic"]["dim"] == 3 and len(md["subspaces"]["kinematic"]["modes"]) == 3
    json.dumps(md)
    txt = modes_text(build_fgm(precision_linearization(), "elastic"))
    assert "pure_squeeze" in txt and "pure_squeeze_1: pure squeeze s1" in txt and "c1.fx" in txt
    assert "pure_squeeze" in decomposition_text(decompose(system))
    with pytest.raises(UnknownName, match="unknown subspace 'nonsense'"):
        modes_dict(system, "nonsense")


def test_subspace_report_is_summary_and_cross_check():
    """``graspkit analyze`` builds the report's subspaces from subspace_summary (no factorisation)
    and, when the report is rendered, methods_cross_check: together they are subspace_report; the
    cross-check reports a disagreement of the dimensions when there is one."""
    for make, _ in PAPER.values():
        system = make()
        space = scaled_null_space(system)
        dec = decompose(system, space=space)
        out = subspace_summary(dec, space)
        out["methods_agree"], warning = methods_cross_check(dec, space)
        assert out == subspace_report(system) and out["methods_agree"] and warning is None
        assert out["subspaces"]["internal"]["dim"] == space.closure(("w",)).dim
        assert methods_cross_check(decompose(system, "rref", space=space), space) == (True, None)
    # a decomposition whose pure squeeze is one dimension larger than the RREF finds
    bent = replace(dec, subspaces={**dec.subspaces, "pure_squeeze": replace(dec["pure_squeeze"], dim=dec["pure_squeeze"].dim + 1)})
    agree, warning = methods_cross_check(bent, space)
    assert not agree and "SVD and RREF subspace dimensions disagree" in warning and "'pure_squeeze': 2" in warning


def _normalise_reference(system, Y, var):
    """Column by column: the largest entry of the ``var`` block (of the whole column if the block
    vanishes) becomes +1."""
    Y = Y.copy()
    for i in range(Y.shape[1]):
        part = Y[:, i] if var == "y" else Y[system.slice(var), i]
        if part.size == 0 or np.max(np.abs(part)) == 0:
            part = Y[:, i]
        j = int(np.argmax(np.abs(part)))
        if part[j] != 0:
            Y[:, i] /= part[j]
    return Y


def test_normalise_columns_matches_column_by_column():
    system = PAPER["precision_synergy"][0]()
    rng = np.random.default_rng(5)
    n = system.shape[1]
    for var in ("f", "u", "q", "w", "y"):
        Y = rng.standard_normal((n, 6))
        Y[system.slice("f") if var == "y" else system.slice(var), 1] = 0.0   # block vanishes: whole column
        Y[:, 2] = 0.0                                                          # zero column stays
        Y[system.slice("u"), 3] = -5.0                                         # ties: the first
        got = _normalise_columns(system, Y, var)
        assert np.array_equal(got, _normalise_reference(system, Y, var))
    assert _normalise_columns(system, np.zeros((n, 0)), "f").shape == (n, 0)


def _rref_reference(M, tol):
    """Gauss-Jordan on ``M^T`` and ``Pi`` kept as two arrays (the §6 procedure written out)."""
    M = np.atleast_2d(np.asarray(M, dtype=float))
    r, k = M.shape
    L, Pi = M.T.copy(), np.eye(k)
    rank, pivots, smallest = 0, [], np.inf
    for col in range(r):
        if rank == k:
            break
        rows = np.arange(rank, k)
        rel = np.abs(L[rows, col]) / np.linalg.norm(Pi[rows], axis=1)
        j = int(np.argmax(rel))
        if rel[j] <= tol:
            continue
        p = rows[j]
        L[[rank, p]], Pi[[rank, p]] = L[[p, rank]], Pi[[p, rank]]
        smallest = min(smallest, float(rel[j]))
        piv = L[rank, col]
        L[rank] /= piv
        Pi[rank] /= piv
        for i in range(k):
            if i != rank and L[i, col] != 0:
                f = L[i, col]
                L[i] -= f * L[rank]
                Pi[i] -= f * Pi[rank]
        pivots.append(col)
        rank += 1
    return rank, tuple(pivots), Pi, smallest


def test_rref_split_matches_reference():
    rng = np.random.default_rng(11)
    for t in range(300):
        r, k = int(rng.integers(1, 20)), int(rng.integers(1, 11))
        M = rng.standard_normal((r, k))
        if t % 3 == 0:                                   # rank deficient, with exact zeros
            M = M[:, :max(1, k // 2)] @ rng.standard_normal((max(1, k // 2), k))
            M[rng.random(M.shape) < 0.3] = 0.0
        sp = rref_split(M, 1e-5)
        rank, pivots, Pi, smallest = _rref_reference(M, 1e-5)
        assert (sp.rank, sp.pivots) == (rank, pivots)
        assert np.array_equal(sp.Pi, Pi) and (sp.smallest_pivot == smallest or rank == 0)


def test_direct_svd_is_numpys():
    """The closures' SVD (core.lapack.svd: LAPACK gesdd called directly) gives numpy.linalg.svd's factors (the same
    routine: equal up to the last bits of the LAPACK build), and the null space / decision of
    core.rank.null_space."""
    from graspkit.core.rank import null_space

    rng = np.random.default_rng(3)
    for t in range(200):
        m, k = int(rng.integers(1, 40)), int(rng.integers(1, 12))
        M = rng.standard_normal((m, k))
        if t % 2:
            M = M[:, :1] @ rng.standard_normal((1, k)) + 1e-7 * M       # numerically rank 1
        for full in (True, False):
            U, s, Vt = lapack.svd(M, full_matrices=full)
            U0, s0, Vt0 = np.linalg.svd(M, full_matrices=full)
            assert U.shape == U0.shape and Vt.shape == Vt0.shape
            np.testing.assert_allclose(s, s0, rtol=1e-13, atol=1e-15 * s0[0])
            r = len(s)
            np.testing.assert_allclose((U[:, :r] * s) @ Vt[:r], M, atol=1e-13 * s0[0])   # an SVD of M
            np.testing.assert_allclose(U.T @ U, np.eye(U.shape[1]), atol=1e-13)
            np.testing.assert_allclose(Vt @ Vt.T, np.eye(Vt.shape[0]), atol=1e-13)
        X, dec = _null_space(M, 1e-5, "t")
        X0, dec0 = null_space(M, 1e-5, scale=1.0, label="t")
        assert dec.rank == dec0.rank and X.shape == X0.shape
        assert dec.margin == pytest.approx(dec0.margin, rel=1e-12) or min(dec.margin, dec0.margin) > 1e8
        if X.shape[1]:
            np.testing.assert_allclose(X @ X.T, X0 @ X0.T, atol=1e-9)           # the same subspace
    X, dec = _null_space(np.zeros((3, 0)), 1e-5, "empty")
    assert X.shape == (0, 0) and dec == null_space(np.zeros((3, 0)), 1e-5, scale=1.0, label="empty")[1]


def test_realize_checks_arguments():
    system = build_fgm(precision_linearization(), "elastic")
    with pytest.raises(ArgumentError, match=r"target u: expected 3 values, got 2"):
        realize(system, {"u": [1, 2]})
    with pytest.raises(ArgumentError, match=r"\['f'\] are both targets and held at zero"):
        realize(system, {"f": [0, 0, 0, 0]}, zero=("w", "f"))
    with pytest.raises(ArgumentError, match="are not variables of this system"):
        realize(system, {"sigma": [1.0]})


# --- mixed units inside one variable (force / moment, translation / rotation groups) -------------

def _margins(dec):
    return {n: dec[n].margin for n in SUBSPACE_NAMES}


def _same_margins(a, b, rel=1e-6):
    assert a.dims == b.dims
    for n in SUBSPACE_NAMES:
        x, y = a[n].margin, b[n].margin
        assert (not np.isfinite(x) and not np.isfinite(y)) or y == pytest.approx(x, rel=rel) or min(x, y) > 1e8, n


@pytest.mark.parametrize("case", ["precision", "random_spatial"])
def test_moment_unit_change_invariance(case):
    """w's moments in N·mm (eq. (8) moment rows x 1000), u's translations in mm (rotations in rad),
    and both: every dimension and margin unchanged (Curtis-Reid scaling of the unit groups)."""
    if case == "precision":
        lin = precision_linearization("paper", exact=True)
        Em, Dm = np.diag([1.0, 1.0, 1e3]), np.diag([1e3, 1e3, 1.0])
    else:
        rng = np.random.default_rng(11)
        lin = random_linearization(rng, c=9, nq=7, ns=2, nw=6, planar=False)
        lin = replace(lin, f_labels=tuple(f"c{i}.{a}" for i in range(3) for a in ("fx", "fy", "fz")))
        Em, Dm = np.diag([1.0, 1, 1, 1e3, 1e3, 1e3]), np.diag([1e3, 1e3, 1e3, 1, 1, 1])
    base = decompose(build_fgm(lin, "soft_synergy"))
    for D, E in ((np.eye(lin.nw), Em), (Dm, np.eye(lin.nw)), (Dm, Em), (Dm, 1e-3 * Em)):
        _same_margins(base, decompose(build_fgm(_rescaled(lin, D, E), "soft_synergy")))


def test_soft_finger_torsion_unit_change_invariance():
    """f with moments (soft finger: fx, fy, fz, mz): the torsional moment in N·mm changes nothing."""
    rng = np.random.default_rng(4)
    lin = random_linearization(rng, c=8, nq=6, ns=2, nw=6, planar=False)
    lin = replace(lin, f_labels=tuple(f"c{i}.{a}" for i in range(2) for a in ("fx", "fy", "fz", "mz")))
    P = np.diag([1.0, 1, 1, 1e3] * 2)                # f' = P f, C' = P^-1 C (so Kc' = P Kc P stays SPD)
    Pi = np.linalg.inv(P)
    moved = replace(lin, G=lin.G @ Pi, Gt=lin.Gt @ Pi, J=Pi @ lin.J, Kc=P @ lin.Kc @ P)
    _same_margins(decompose(build_fgm(lin, "soft_synergy")), decompose(build_fgm(moved, "soft_synergy")))


@pytest.fixture(scope="module")
def human_tripod():
    from pathlib import Path
    from graspkit.api import load
    path = Path(__file__).resolve().parents[1] / "configs" / "human_tripod.yaml"
    return load(path).linearization


def test_human_tripod_no_false_near(human_tripod):
    """Lever arms ~0.03 m: moments and forces of w differ by ~30x; w is an input, so rank Γ[w] is
    full by construction and must not be reported near the tolerance (it was, x34.9)."""
    system = build_fgm(human_tripod, "soft_synergy")
    dec = decompose(system)
    assert dec.dims["external"] == 6 and dec.dims["external_structural"] == 4
    assert not dec["external"].near and not dec["external_structural"].near
    assert not any(w.startswith(("external", "spurious")) for w in dec.warnings), dec.warnings
    E = np.diag([1.0, 1, 1, 1e3, 1e3, 1e3])                    # w moments in N·mm
    _same_margins(dec, decompose(build_fgm(replace(human_tripod, G=E @ human_tripod.G), "soft_synergy")))


def test_rref_split_equals_rowwise_elimination():
    """The vectorised elimination of rref_split gives bit-for-bit the row-by-row one (sparse, rank-
    deficient, repeated columns)."""
    from graspkit.analysis.subspaces import rref_split

    rng = np.random.default_rng(5)
    for _ in range(500):
        r, k = rng.integers(1, 12, size=2)
        M = rng.standard_normal((r, k)) * (rng.random((r, k)) < rng.random())
        if rng.random() < 0.3:
            M[:, 0] = M[:, -1]
        got = rref_split(M, 1e-5)
        rank, pivots, Pi, smallest = _rref_reference(M, 1e-5)   # the row-by-row elimination
        assert got.rank == rank and got.pivots == pivots and np.array_equal(got.Pi, Pi)
        assert got.smallest_pivot == smallest or (rank == 0 and np.isinf(smallest))


@pytest.mark.parametrize("config", ["paper_precision", "paper_power", "paper_power_synergy", "allegro_tripod",
                                    "human_syngrasp_example", "human_tripod"])
def test_rref_dims_only_equals_the_rref_decomposition(config):
    """subspace_report's SVD / RREF cross-check counts the RREF dimensions without building the
    bases: the same dims as decompose(..., "rref"), for every model of the config."""
    import warnings
    from pathlib import Path

    from graspkit.analysis.subspaces import _rref_dims, actuation_variables, decompose, scaled_null_space
    from graspkit.api import load

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        lin = load(Path(__file__).resolve().parents[1] / "configs" / f"{config}.yaml").linearization
    models = ["rigid", "elastic"] + (["soft_synergy"] if lin.S is not None else [])
    for model in models:
        system = build_fgm(lin, model)
        space = scaled_null_space(system)
        for rtol_space in (space, scaled_null_space(system, 1e-2)):
            act = actuation_variables(system, None)
            want = decompose(system, "rref", rtol_space.rtol, space=rtol_space).dims
            assert _rref_dims(rtol_space, act) == want, (config, model)


def test_external_directions_from_the_closure_svd_equal_the_direct_ones():
    """decompose takes the external directions (the top of block(w) on the whole null space) from the
    SVD that decided N(w) (issue #14): the same singular values and directions (up to sign) as
    _top_directions of block(w) on X = I, on every bundled config and on random grasps; and
    lapack.eigvalsh_stack (the group norms) gives numpy's eigvalsh bit for bit."""
    import warnings
    from pathlib import Path

    from graspkit.analysis.subspaces import _top_directions, _top_directions_of_svd
    from graspkit.api import load
    from graspkit.core.fgm import with_default_inputs

    systems = []
    for cfg in sorted((Path(__file__).resolve().parents[1] / "configs").glob("*.yaml")):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            systems.append(with_default_inputs(load(cfg).system()))
    rng = np.random.default_rng(7)
    systems += [build_fgm(random_linearization(rng), m) for m in ("elastic", "soft_synergy")]
    for system in systems:
        space = scaled_null_space(system)
        k, cw = space.dim, space.closure(("w",))
        m = k - cw.dim
        X0, s0 = _top_directions(space.block("w"), np.eye(k), m)
        X, s = _top_directions_of_svd(*cw.svd, k, m)
        assert X.shape == X0.shape
        if m:
            np.testing.assert_allclose(s, s0, rtol=1e-13, atol=1e-15)
            sign = np.where(np.einsum("ij,ij->j", X, X0) < 0, -1.0, 1.0)
            np.testing.assert_allclose(X * sign, X0, atol=1e-10)
        dec = decompose(system, space=space)
        np.testing.assert_allclose(np.abs(dec["external"].coords.T @ X), np.eye(m), atol=1e-10)
    G = rng.standard_normal((5, 4, 4))
    G = G @ np.swapaxes(G, 1, 2)
    assert np.array_equal(lapack.eigvalsh_stack(G), np.linalg.eigvalsh(G))
    G[1, 0, 0] = np.nan                                 # numpy's answer for a non-finite input
    with pytest.raises(np.linalg.LinAlgError):
        np.linalg.eigvalsh(G)
    with pytest.raises(np.linalg.LinAlgError):
        lapack.eigvalsh_stack(G)


def test_group_norms_and_normalised_rows_of_scaled_null_space():
    """scaled_null_space's group norms (one gather, product and eigvalsh per Gram size, issue #14) are
    the spectral norms of the groups of Γ̃ (SVD), and the normalised rows it sets are those of the
    ScaledNullSpace.normalised property, bit for bit; on every bundled config and model."""
    import warnings
    from pathlib import Path

    from graspkit.analysis.subspaces import ScaledNullSpace
    from graspkit.api import load
    from graspkit.core.fgm import models_of

    for cfg in sorted((Path(__file__).resolve().parents[1] / "configs").glob("*.yaml")):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            lin = load(cfg).linearization
        for model in models_of(lin):
            space = scaled_null_space(build_fgm(lin, model))
            system = space.system
            for v in system.variables:
                B = space.Gamma_scaled[system.slice(v.name)]
                for g, nrm in zip(space.groups[v.name], space.block_norm[v.name]):
                    ref = np.linalg.norm(B[g], 2) if B[g].size else 0.0
                    assert nrm == (pytest.approx(ref, rel=1e-13) if ref > DEFAULT_RTOL else 0.0), (cfg.stem, model, v.name)
            fresh = ScaledNullSpace(system, space.Gamma_scaled, space.col_scale, space.block_norm, space.decision,
                                    space.rtol, space.groups)
            assert np.array_equal(fresh.normalised, space.normalised)


def test_full_column_rank_closures_decided_from_singular_values():
    """A closure matrix with at least as many rows as columns is decided from its singular values
    alone (issue #14) and needs no vectors when of full column rank: the decision of the SVD with
    vectors (rank, kept, margin to 1e-13), an empty null space; a rank-deficient one still gets
    the SVD's null space and its (s, Vt)."""
    from graspkit.analysis.subspaces import _null_space_svd
    from graspkit.core.rank import null_space

    rng = np.random.default_rng(3)
    for m, k, deficient in ((12, 10, False), (47, 10, False), (10, 10, False), (27, 10, True), (6, 10, True)):
        M = rng.standard_normal((m, k))
        if deficient and m >= k:
            M[:, -2:] = M[:, :2] @ rng.standard_normal((2, 2))         # rank k - 2
        X, dec, svd = _null_space_svd(M, 1e-5, "t")
        X0, dec0 = null_space(M, 1e-5, scale=1.0, label="t")
        assert dec.rank == dec0.rank and X.shape == X0.shape
        assert dec.sigma_kept == pytest.approx(dec0.sigma_kept, rel=1e-13)
        assert dec.margin == pytest.approx(dec0.margin, rel=1e-13) or min(dec.margin, dec0.margin) > 1e8
        if dec.rank == k:
            assert svd is None and X.shape == (k, 0)
        else:
            assert svd is not None
            np.testing.assert_allclose(X @ X.T, X0 @ X0.T, atol=1e-10)
