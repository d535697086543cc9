"""The closed form written straight into ``C`` (issue #14) gives the bits of the former computation.

:func:`graspkit.core.closed_form.closed_form` evaluates App. D with the same products as before
(separate ``coef[var][input]`` arrays, then copied into ``C`` by ``canonical_form``), writing each
block into its place in ``C``; ``closed_form_stiffness`` reuses the closed form's products. Both
must agree bit for bit with the former code (kept here as the reference) — the reports print
margins of rounding-noise blocks (``sigma_dropped`` ~ 1e-17), which any change of the rounding
would move — on every model of every bundled config and on random synergy matrices.
"""

from pathlib import Path

import numpy as np
import pytest

from graspkit.core.closed_form import (CLOSED_FORM_PRODUCTS, FULLY_ACTUATED, SINGULAR_COND, closed_form,
                                       closed_form_coefficients, closed_form_stiffness)
from graspkit.core.fgm import MODELS, build_fgm, models_of
from graspkit.core.solve import canonical_form
from graspkit.exceptions import RankError

ROOT = Path(__file__).resolve().parents[1]
CONFIGS = sorted((ROOT / "configs").glob("*.yaml"))


# --- the former computation (graspkit 257cb70), the reference ---------------------------------
def _solve_ref(K, B, conds):
    s = np.linalg.svd(K, compute_uv=False)
    cond = float(s[0] / s[-1]) if s[-1] > 0 else np.inf
    conds.append(cond)
    if not np.isfinite(cond) or cond > SINGULAR_COND:
        raise RankError("singular")
    return np.linalg.solve(K, B)


def _fully_actuated_ref(lin, conds):
    G, Gt, J, Q, U, Kc = lin.G, lin.Gt, lin.J, lin.Q, lin.U, lin.Kc
    KcGtT = Kc @ Gt.T
    M = G @ KcGtT
    Minv_G_Kc = _solve_ref(M, np.hstack([np.eye(lin.nw), G @ Kc]), conds)
    Minv, N = Minv_G_Kc[:, :lin.nw], Minv_G_Kc[:, lin.nw:] @ J
    JtKcGtT_U = J.T @ KcGtT - U
    GtN = Gt.T @ N
    W = {"f": KcGtT @ Minv, "tau": JtKcGtT_U @ Minv, "u": -Minv,
         "C_h": np.zeros((lin.c, lin.nw)), "C_o": -Gt.T @ Minv}
    R = {"f": Kc @ (GtN - J), "tau": -Q - J.T @ Kc @ J + JtKcGtT_U @ N,
         "u": -N, "C_h": -J, "C_o": -GtN}
    return W, R


def _coefficients_ref(lin, model):
    conds = []
    Wf, Rf = _fully_actuated_ref(lin, conds)
    if model == "rigid":
        return {v: {"w": Wf[v], "q": Rf[v]} for v in FULLY_ACTUATED}, conds
    if model == "eigengrasp":
        S, Sg = lin.S, lin.Sigma
        coef = {v: {"w": Wf[v], "sigma": Rf[v] @ S} for v in FULLY_ACTUATED}
        coef["eta"] = {"w": S.T @ Wf["tau"], "sigma": S.T @ Rf["tau"] @ S - Sg}
        coef["q"] = {"w": np.zeros((lin.nq, lin.nw)), "sigma": -S}
        return coef, conds
    Kq = lin.Kq
    HX = _solve_ref(Kq - Rf["tau"], np.hstack([Wf["tau"], Kq]), conds)
    X, Y = HX[:, :lin.nw], HX[:, lin.nw:]
    if model == "elastic":
        coef = {v: {"w": Wf[v] + Rf[v] @ X, "q_r": Rf[v] @ Y} for v in FULLY_ACTUATED}
        coef["q"] = {"w": -X, "q_r": -Y}
        return coef, conds
    S, Ks, Sg = lin.S, lin.Ks, lin.Sigma
    T = S.T @ (Wf["tau"] + Rf["tau"] @ X)
    LT_LKs = _solve_ref(Ks + Sg - S.T @ Rf["tau"] @ Y @ S, np.hstack([T, Ks]), conds)
    LT, LKs = LT_LKs[:, :lin.nw], LT_LKs[:, lin.nw:]
    YS = Y @ S
    HZ = X + YS @ LT
    V = YS @ LKs
    coef = {v: {"w": Wf[v] + Rf[v] @ HZ, "sigma_r": Rf[v] @ V} for v in FULLY_ACTUATED}
    coef["q"] = {"w": -HZ, "sigma_r": -V}
    coef["q_r"] = {"w": -S @ LT, "sigma_r": -S @ LKs}
    coef["sigma"] = {"w": -LT, "sigma_r": -LKs}
    coef["eta"] = {k: S.T @ coef["tau"][k] + Sg @ coef["sigma"][k] for k in ("w", "sigma_r")}
    return coef, conds


def _stiffness_ref(lin, model):
    G, Gt, J, Kc = lin.G, lin.Gt, lin.J, lin.Kc
    KcGtT = Kc @ Gt.T
    M = G @ KcGtT
    if model in ("rigid", "eigengrasp"):
        return M
    JtKc = J.T @ Kc
    He = lin.Kq + lin.Q + JtKc @ J
    rhs = JtKc @ Gt.T - lin.U
    if model == "elastic":
        dq = np.linalg.solve(He, rhs)
    else:
        S, Kq = lin.S, lin.Kq
        KqS = Kq @ S
        nq, ns = S.shape
        big = np.empty((nq + ns, nq + ns))
        big[:nq, :nq], big[:nq, nq:] = He, -KqS
        big[nq:, :nq], big[nq:, nq:] = -KqS.T, lin.Ks + lin.Sigma + S.T @ KqS
        b = np.zeros((nq + ns, rhs.shape[1]))
        b[:nq] = rhs
        dq = np.linalg.solve(big, b)[:nq]
    return M - (G @ Kc @ J) @ dq


def _lins():
    import warnings

    from graspkit.api import load

    rng = np.random.default_rng(14)
    out = []
    for cfg in CONFIGS:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            lin = load(cfg).linearization
        out.append(pytest.param(lin, id=cfg.stem))
        if lin.S is not None:                  # random synergies, stiffnesses and Sigma on the same grasp
            for k in range(2):
                S = rng.standard_normal(lin.S.shape)
                ns = S.shape[1]
                A = rng.standard_normal((ns, ns))
                out.append(pytest.param(lin.with_synergies(S, Ks=np.diag(rng.uniform(0.5, 5.0, ns)),
                                                           Sigma=0.1 * (A + A.T)), id=f"{cfg.stem}-random{k}"))
    return out


LINS = _lins()


@pytest.mark.parametrize("lin", LINS)
def test_closed_form_bits_equal_former_computation(lin):
    for model in models_of(lin):
        system = build_fgm(lin, model)
        ref, conds = _coefficients_ref(lin, model)
        C, coef, log = closed_form(lin, model)
        assert list(coef) == list(system.dependent) and set(ref) == set(coef)
        # C as canonical_form assembled it before: coef[v][inputs] row after row
        C_ref = np.vstack([np.hstack([ref[v][i] for i in system.inputs]) for v in system.dependent])
        assert np.array_equal(C, C_ref), model
        for v in coef:
            for i in coef[v]:
                assert np.array_equal(coef[v][i], ref[v][i]), (model, v, i)
                assert np.shares_memory(coef[v][i], C)
        assert [b.condition for b in log] == conds
        cf = canonical_form(system)
        assert np.array_equal(cf.C, C_ref) and cf.condition == max(conds)
        # the stiffness with the closed form's products = computed alone
        alone = closed_form_stiffness(lin, model)
        shared = closed_form_stiffness(lin, model, system.derived[CLOSED_FORM_PRODUCTS])
        assert np.array_equal(alone, shared) and np.array_equal(alone, _stiffness_ref(lin, model)), model
        legacy, _ = closed_form_coefficients(lin, model)
        assert all(np.array_equal(legacy[v][i], ref[v][i]) for v in ref for i in ref[v])


def test_closed_form_singular_block_raises_rank_error():
    from dataclasses import replace

    from graspkit.api import load

    lin = load(ROOT / "configs" / "human_syngrasp_example.yaml").linearization
    G, Gt = lin.G.copy(), lin.Gt.copy()
    G[5], Gt[5] = 0.0, 0.0                     # no contact resists rotation about z: G K_c G_t^T singular
    bad = replace(lin, G=G, Gt=Gt)
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")                 # the clean error only: no floating-point warning
        for model in MODELS:
            with pytest.raises(RankError, match=r"G K_c G_t\^T \(123\) is singular \(condition number inf\)"):
                closed_form(bad, model)
            with pytest.raises(RankError, match=r"G K_c G_t\^T \(123\) is singular"):
                canonical_form(build_fgm(bad, model))


# --- condition numbers: bounded by the solve, the SVD only when read or needed -------------------
def test_condition_bound_settles_the_same_decisions():
    """Each inverted block (``G K_c G_t^T``, ``K_q - R_tau^f``, ``L^-1``) is bounded by
    ``2 |K|_F |K^-1|_F`` from its solve; its exact condition number (read lazily) is the SVD's, and
    every threshold decision equals ``cond > limit``."""
    from graspkit.core.closed_form import BlockInverse

    for p in LINS:
        lin = p.values[0]
        if lin.S is None:
            continue
        _, _, log = closed_form(lin, "soft_synergy")
        conds = _coefficients_ref(lin, "soft_synergy")[1]                  # M, H, L^-1 by the SVD
        for i, (block, exact) in enumerate(zip(log, conds)):
            assert block.bound is not None and block._condition is None    # no SVD made yet
            for limit in (exact / 2, exact * (1 - 1e-12), exact * (1 + 1e-12), block.bound, 1e10, 1e12):
                fresh = closed_form(lin, "soft_synergy")[2][i]
                assert fresh.exceeds(limit) == (exact > limit)
            assert exact <= block.bound and block.condition == exact
        cf = canonical_form(build_fgm(lin, "soft_synergy"))
        assert cf.condition_exceeds(1e10) == (cf.condition > 1e10)
        assert BlockInverse("K", "(0)", 3.0).exceeds(2.0) and not BlockInverse("K", "(0)", 3.0).exceeds(3.0)


def test_bounded_solve_of_a_singular_block_raises_without_warnings():
    import warnings

    from graspkit.core.closed_form import _solve

    rng = np.random.default_rng(3)
    U, _, Vt = np.linalg.svd(rng.normal(size=(5, 5)))
    for s_min in (0.0, 1e-13, 1e-11):                  # exactly singular, cond 1e13 (singular), cond 1e11
        K = U @ np.diag([1.0, 0.5, 0.3, 0.2, s_min]) @ Vt
        if s_min == 0.0:
            K = np.ones((5, 5))                        # an exactly zero LU pivot
        B = np.hstack([rng.normal(size=(5, 2)), np.eye(5)])
        s = np.linalg.svd(K, compute_uv=False)
        cond = s[0] / s[-1] if s[-1] > 0 else np.inf
        log = []
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            if cond > SINGULAR_COND:
                with pytest.raises(RankError, match=r"K \(0\) is singular"):
                    _solve("K", "(0)", K, B, log, lambda X: X[:, 2:])
            else:
                X = _solve("K", "(0)", K, B, log, lambda X: X[:, 2:])
                assert np.array_equal(X, np.linalg.solve(K, B))
        assert log[0].condition == cond
