"""The shortcuts of the analysis (issue #14) agree with the computations they replace.

* block norms of the equilibration (exact for diagonal blocks, Gram eigenvalues otherwise) = the
  SVD's spectral norms of every block, on every model of every bundled config;
* ``closed_form_stiffness`` = ``-coef[w][u]`` of the FGM solved with ``u`` in place of ``w``;
* the null space solved from the inputs' columns spans the SVD's null space, and its rank decision
  (Gram eigenvalues) = the SVD's; an ill-conditioned FGM takes the SVD path;
* eigenvector signs of the reported eigen-decompositions do not depend on the input's sign.
"""

from pathlib import Path

import numpy as np
import pytest

from graspkit.analysis.properties import grasp_properties, symmetric_eigen
from graspkit.core.closed_form import closed_form_stiffness
from graspkit.core.fgm import MODELS, build_fgm, models_of
from graspkit.core.rank import null_space
from graspkit.core.scaling import block_entries, equilibration, scaling_groups
from graspkit.core.solve import _null_space_from_inputs, canonical_form, solution_space
from graspkit.exceptions import RankError

ROOT = Path(__file__).resolve().parents[1]
CONFIGS = sorted((ROOT / "configs").glob("*.yaml"))


def systems():
    import warnings

    from graspkit.api import load

    out = []
    for cfg in CONFIGS:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            lin = load(cfg).linearization
        for m in models_of(lin):
            out.append(pytest.param(lin, m, id=f"{cfg.stem}-{m}"))
    return out


SYSTEMS = systems()


@pytest.mark.parametrize("lin,model", SYSTEMS)
def test_block_norms_equal_svd(lin, model):
    system = build_fgm(lin, model)
    rows, cols = scaling_groups(system)
    A = system.A
    ref = []
    for h, r in enumerate(rows):
        for g, c in enumerate(cols):
            B = A[np.ix_(r, c)]
            if B.size and np.any(B):
                ref.append((h, g, float(np.log(np.linalg.norm(B, 2)))))
    new = block_entries(A, rows, cols)
    assert [e[:2] for e in new] == [e[:2] for e in ref]
    assert max(abs(a[2] - b[2]) for a, b in zip(new, ref)) < 1e-13


@pytest.mark.parametrize("lin,model", SYSTEMS)
def test_closed_form_stiffness_equals_swapped_fgm(lin, model):
    system = build_fgm(lin, model)
    swapped = system.with_inputs(("u",) + system.inputs[1:])
    ref = -canonical_form(swapped, "lu").coef["w"]["u"]
    K = closed_form_stiffness(lin, model)
    assert np.abs(K - ref).max() <= 1e-12 * np.abs(ref).max()
    props = grasp_properties(system)
    assert np.abs(props.stiffness - ref).max() <= 1e-12 * np.abs(ref).max()


@pytest.mark.parametrize("lin,model", SYSTEMS)
def test_null_space_from_inputs_equals_svd(lin, model):
    system = build_fgm(lin, model)
    dr, dc = equilibration(system)
    As = system.A * dr[:, None] * dc[None, :]
    found = _null_space_from_inputs(system, As, 1e-5)
    assert found is not None                    # every bundled FGM is well conditioned
    Q, dec = found
    X, ref = null_space(As, 1e-5, label=dec.label)
    assert Q.shape == X.shape
    assert np.allclose(Q.T @ Q, np.eye(Q.shape[1]), atol=1e-12)
    assert np.abs(As @ Q).max() < 1e-12 * np.abs(As).max()
    # same subspace: the projector onto one annihilates the other's complement
    assert np.abs(Q - X @ (X.T @ Q)).max() < 1e-10
    assert dec.rank == ref.rank and dec.size == ref.size
    for k in ("threshold", "sigma_kept", "margin"):
        assert getattr(dec, k) == pytest.approx(getattr(ref, k), rel=1e-10)
    assert solution_space(system).decision.margin == pytest.approx(ref.margin, rel=1e-10)


def ill_conditioned_precision_fgm():
    """The paper's precision grasp (elastic FGM) with one joint stiffness scaled by 1e4: its
    equilibrated matrix ``D_r A D_c`` is ill conditioned (checked). Returns ``(system, D_r A D_c)``."""
    import warnings
    from dataclasses import replace

    from graspkit.api import load

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        lin = load(ROOT / "configs" / "paper_precision.yaml").linearization
    Kq = lin.Kq.copy()
    Kq[0, 0] *= 1e4
    system = build_fgm(replace(lin, Kq=Kq), "elastic")
    dr, dc = equilibration(system)
    As = system.A * dr[:, None] * dc[None, :]
    s = np.linalg.svd(As, compute_uv=False)
    assert s[-1] / s[0] <= 1e-3, "the perturbation did not make the FGM ill conditioned"
    return system, As


def test_ill_conditioned_fgm_takes_the_svd_path():
    """Scaling one joint's stiffness far apart makes D_r A D_c ill conditioned: no fast path, and
    solution_space still returns the SVD's decision."""
    system, As = ill_conditioned_precision_fgm()
    assert _null_space_from_inputs(system, As, 1e-5) is None
    _, ref = null_space(As, 1e-5)
    assert solution_space(system).decision.margin == pytest.approx(ref.margin, rel=1e-12)


def test_eigenvector_signs_do_not_flip():
    rng = np.random.default_rng(1)
    M = rng.normal(size=(6, 6))
    a, b = symmetric_eigen(M), symmetric_eigen(M + 1e-15 * rng.normal(size=(6, 6)))
    assert np.allclose(a.vectors, b.vectors, atol=1e-9)
    lead = a.vectors[np.argmax(np.abs(a.vectors), axis=0), np.arange(6)]
    assert np.all(lead > 0)


def test_decide_rank_equals_decide_ranks():
    """The scalar rank decision follows the vectorised rule exactly (edge cases included)."""
    from graspkit.core.rank import decide_rank, decide_ranks

    rng = np.random.default_rng(4)
    rows = [np.sort(rng.random(8) * 10.0 ** rng.integers(-9, 1, 8))[::-1] for _ in range(200)]
    rows += [np.zeros(4), np.array([1.0, 1e-5, 1e-5, 0.0]), np.array([np.inf, 1.0]), np.zeros(0),
             np.array([2e-5, 1e-5]), np.array([1.0, 1e-5 * (1 + 1e-12)])]
    for s in rows:
        for rtol in (1e-5, 1e-2):
            for scale in (None, 1.0, 0.0):
                d = decide_rank(s, rtol, scale=scale)
                ref = (s[0] if len(s) else 0.0) if scale is None else scale
                thr = rtol * ref if ref > 0 else 0.0
                r, m, k, dr = decide_ranks(s[None, :] if len(s) else np.zeros((1, 0)), thr)
                assert (d.rank, d.threshold) == (int(r[0]), thr)
                assert np.array_equal([d.margin, d.sigma_kept, d.sigma_dropped], [m[0], k[0], dr[0]], equal_nan=True)


def _null_space_both_ways(system):
    """(null space from the canonical form, from the LU solve) of ``_null_space_from_inputs``."""
    dr, dc = equilibration(system)
    As = system.A * dr[:, None] * dc[None, :]
    return (_null_space_from_inputs(system, As, 1e-5, canonical=canonical_form(system)),
            _null_space_from_inputs(system, As, 1e-5), As)


def _assert_same_null_space(a, b, As):
    (Q, dec), (Q_lu, dec_lu) = a, b
    assert dec == dec_lu                            # the decision is taken before either solve
    assert Q.shape == Q_lu.shape
    assert np.abs(As @ Q).max() < 1e-12 * np.abs(As).max()
    # the same QR of (nearly) the same [-C~; I]: equal columns, up to the sign a Householder
    # reflection takes from an entry that is round-off in both
    sign = np.where(np.einsum("ij,ij->j", Q, Q_lu) < 0, -1.0, 1.0)
    assert np.abs(Q * sign - Q_lu).max() < 1e-10


@pytest.mark.parametrize("lin,model", SYSTEMS)
def test_null_space_from_the_canonical_form_equals_the_lu_solve(lin, model):
    """solution_space(canonical=C) (the closed form of App. D, as analyze passes it) gives the basis
    of the LU solve As_d^-1 As_i on every bundled config and model."""
    system = build_fgm(lin, model)
    a, b, As = _null_space_both_ways(system)
    _assert_same_null_space(a, b, As)


@pytest.mark.parametrize("seed", range(6))
def test_null_space_from_the_canonical_form_on_random_grasps(seed):
    from paper_cases import random_linearization

    rng = np.random.default_rng(seed)
    nw = 3 if seed % 2 else 6
    c = nw + int(rng.integers(0, 4))                # G of full row rank: every model has a closed form
    lin = random_linearization(rng, c=c, nq=int(rng.integers(3, 8)), ns=int(rng.integers(1, 3)), nw=nw,
                               planar=nw == 3)
    compared = 0
    for model in MODELS:
        system = build_fgm(lin, model)
        try:
            a, b, As = _null_space_both_ways(system)
        except RankError:                           # a random grasp whose A_d is singular for this model
            continue
        if b is None:                               # ill conditioned: both take the SVD path
            assert a is None
            continue
        _assert_same_null_space(a, b, As)
        compared += 1
    assert compared >= 2


def test_canonical_form_of_another_matrix_or_inputs_is_not_used():
    """A canonical form of other inputs, or a wrong one, falls back to the LU solve (the residual
    check rejects a C that does not solve the FGM); the decision of a rank-deficient or
    ill-conditioned FGM is the SVD's, canonical form or not."""
    from dataclasses import replace

    from paper_cases import precision_linearization

    lin = precision_linearization()
    system = build_fgm(lin, "elastic")
    dr, dc = equilibration(system)
    As = system.A * dr[:, None] * dc[None, :]
    Q_lu, dec_lu = _null_space_from_inputs(system, As, 1e-5)
    cf = canonical_form(system)
    wrong = replace(cf, C=cf.C * (1 + 1e-6))        # off by 1e-6: residual ~1e-6 >> 1e-10 s_max
    Q, dec = _null_space_from_inputs(system, As, 1e-5, canonical=wrong)
    assert np.abs(Q - Q_lu).max() < 1e-12 and dec == dec_lu
    other = canonical_form(system.with_inputs(("u",) + system.inputs[1:]), "lu")
    Q, dec = _null_space_from_inputs(system, As, 1e-5, canonical=other)
    assert np.abs(Q - Q_lu).max() < 1e-12
    # ill conditioned: no fast path, with or without C
    bad, As_bad = ill_conditioned_precision_fgm()
    assert _null_space_from_inputs(bad, As_bad, 1e-5, canonical=canonical_form(bad, "lu")) is None
    # rank deficient (one row of D_r A D_c repeated): no fast path, C given or not (the decision
    # comes first; the caller's SVD then reports the deficiency)
    As_def = As.copy()
    As_def[1] = As_def[0]
    assert _null_space_from_inputs(system, As_def, 1e-5, canonical=cf) is None
    # near the tolerance (rtol just below s_min / s_max: margin < 1.01): the SVD decides, C or not
    rtol = dec_lu.sigma_kept / (dec_lu.threshold / 1e-5) / 1.005
    assert _null_space_from_inputs(system, As, rtol, canonical=cf) is None


def test_kinematic_groups_give_the_scales_of_grasp_matrix_scales_and_jacobian_scales():
    """analyze's ranks of G and J (GraspProblem._kinematic_ranks) scale with groups memoised by
    shapes and labels (api._kinematic_groups): the scales of grasp_matrix_scales / jacobian_scales
    bit for bit, on every bundled config; the memoised index arrays are read-only."""
    import warnings

    from graspkit.api import _kinematic_groups, load
    from graspkit.core.scaling import block_scales, grasp_matrix_scales, jacobian_scales

    for cfg in CONFIGS:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            lin = load(cfg).linearization
        g_groups, j_groups = _kinematic_groups(lin)
        assert _kinematic_groups(lin) is _kinematic_groups(lin)
        for M, groups, ref in ((lin.G, g_groups, grasp_matrix_scales(lin.G, lin.f_labels)),
                               (lin.J, j_groups, jacobian_scales(lin.J, lin.f_labels))):
            for a, b in zip(block_scales(M, *groups), ref):
                assert np.array_equal(a, b), cfg.stem
            assert not any(g.flags.writeable for part in groups for g in part)


def _block_scales_reference(M, rows, cols):
    """block_scales as first written (fancy-indexed blocks, numpy.linalg.eigvalsh per Gram): the
    reference the sliced / planned path must agree with bit for bit."""
    from graspkit.core.scaling import curtis_reid

    M = np.asarray(M, dtype=float)
    out = []
    cols_i = [np.asarray(c, dtype=int) for c in cols]
    for h, r in enumerate(rows):
        if not len(r):
            continue
        r = np.asarray(r, dtype=int)[:, None]
        for g, c in enumerate(cols_i):
            if not len(c):
                continue
            B = M[r, c]
            nz = np.count_nonzero(B)
            if not nz:
                continue
            d = B.diagonal()
            if nz == np.count_nonzero(d):
                top = float(np.abs(d).max())
            else:
                Gm = B @ B.T if B.shape[0] <= B.shape[1] else B.T @ B
                top = max(float(np.linalg.eigvalsh(Gm)[-1]), 0.0) ** 0.5
            out.append((h, g, float(np.log(top))))
    rho, gamma = curtis_reid(out, len(rows), len(cols))
    dr, dc = np.ones(M.shape[0]), np.ones(M.shape[1])
    for h, r in enumerate(rows):
        dr[r] = np.exp(-rho[h])
    for g, c in enumerate(cols):
        dc[c] = np.exp(-gamma[g])
    return dr, dc


def test_planned_block_scales_agree_bit_for_bit_with_the_fancy_indexed_reference():
    """block_scales / planned_block_scales (contiguous groups sliced, plans memoised by
    api._kinematic_plans, numpy's eigvalsh kernel called directly, one vectorised log and exp
    instead of one per block / group) give the reference's scales bit for bit: on G and J of every bundled config, and on random matrices with contiguous, scattered
    and empty groups, zero, diagonal and rectangular-diagonal blocks."""
    import warnings

    from graspkit.api import _kinematic_groups, _kinematic_plans, load
    from graspkit.core.scaling import block_scales, planned_block_scales

    for cfg in CONFIGS:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            lin = load(cfg).linearization
        assert _kinematic_plans(lin) is _kinematic_plans(lin)
        for M, groups, plan in zip((lin.G, lin.J), _kinematic_groups(lin), _kinematic_plans(lin)):
            ref = _block_scales_reference(M, *groups)
            for a, b, c in zip(planned_block_scales(M, plan), block_scales(M, *groups), ref):
                assert np.array_equal(a, c) and np.array_equal(b, c), cfg.stem
    rng = np.random.default_rng(14)
    for trial in range(300):
        m, n = rng.integers(1, 13, size=2)
        M = rng.normal(size=(m, n)) * 10.0 ** rng.uniform(-6, 6, size=(m, n)).round(0)
        M[rng.random((m, n)) < rng.uniform(0, 0.7)] = 0.0
        if trial % 5 == 0:                               # a (rectangular-)diagonal matrix
            M = np.zeros((m, n))
            k = min(m, n)
            M[np.arange(k), np.arange(k)] = rng.normal(size=k)
        perm_r = rng.permutation(m) if trial % 2 else np.arange(m)
        perm_c = rng.permutation(n) if trial % 3 else np.arange(n)
        rows = [np.sort(g) if trial % 4 else g for g in np.array_split(perm_r, rng.integers(1, 4))]
        cols = [np.sort(g) if trial % 4 else g for g in np.array_split(perm_c, rng.integers(1, 4))]
        for a, b in zip(block_scales(M, rows, cols), _block_scales_reference(M, rows, cols)):
            assert np.array_equal(a, b), trial
    with pytest.raises(ValueError, match="block plan"):                # a plan fits one shape only
        planned_block_scales(np.ones((3, 4)), _kinematic_plans(lin)[0])
