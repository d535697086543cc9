"""Batch evaluation of many candidate synergy matrices on one or more grasps (``graspkit batch``).

For every (candidate ``S``, grasp) pair a row of the output table holds:

================== =================================================================================
column             meaning
================== =================================================================================
candidate          index of the candidate in the synergy file (0-based)
name               candidate name (only when the file gives names)
grasp              grasp name (config ``name`` or the file stem)
rank_S             numerical rank of ``S`` (relative tolerance ``rtol`` of its own largest singular value)
internal_forces    dim of the controllable internal forces: ``d(w) - d(w,f)`` (= rank of ``R_f``) (§4.1)
pure_squeeze       (51) ``d(w,u) - d(w,u,f)``
kinematic          (53) ``d(w,f) - d(w,f,u)``
spurious_squeeze   (52) ``d(w) - d(w,u) - d(w,f) + d(w,u,f)``
redundant          (54) ``d(w,u,f) - d(w,u,f,q)``
internal_other     (56) ``d(w,u,f,q)``
external           (50) ``dim Γ - d(w)``
external_structural (55) ``d(eta,sigma_r) - d(eta,sigma_r,w)``
margin             smallest margin of the row's rank decisions (all closures above and ``rank_S``)
near               ``margin < 100`` (a decision within a factor 100 of the tolerance)
df_norm            ``|R_f|_F``: Frobenius norm of ``δf`` over the unit synergy inputs ``δσ_r = e_k`` (w = 0)
du_norm            ``|R_u|_F``: the same for the object displacement ``δu``
pass               the ``--require`` expression on this row (True when none is given)
================== =================================================================================

``d(Z)`` is the dimension of the solutions of the soft-synergy FGM (33) with every variable of ``Z``
zero, decided exactly as :mod:`graspkit.subspaces` does (Curtis–Reid scaling of the unit groups of
the FGM, orthonormal basis Γ̃ of its null space, unit groups normalised to unit spectral norm,
singular values ``<= rtol`` are zero; see "Scaling" there).

Candidate files (:func:`load_candidates`) may mix numbers of synergies: a YAML ``candidates`` list
of matrices of different widths, or an ``.npz`` with arrays ``s1, s2, ...`` (one n_q x n_σ matrix
or a stack each, in numeric order). Candidates are grouped by n_σ internally (one precompute per
grasp and n_σ); rows keep the file's order. Synergy stiffness and Σ for n_σ columns: the file's
``Ks`` (a number: ``k I``), else the grasp's when it has n_σ synergies, else derived from the
grasp's when it is a multiple of the identity (the config's ``stiffness: 0.001`` per synergy gives
``0.001 I_{n_σ}``; Σ = 0 gives 0), else ``I`` and ``0``.

Two paths compute the same table:

* the **full path** (:func:`evaluate_full`): per candidate ``build_fgm`` -> ``subspaces.decompose``
  -> Find-X on its null-space basis for ``R_f``, ``R_u`` (the reference);
* the **fast path** (:func:`evaluate_fast`): per grasp the ``S``-independent part is precomputed
  once (:func:`precompute`: the rigid canonical form ``W^f``, ``R^f`` (121)-(124),
  ``H = (K_q - R_τ^f)^{-1}`` (130), the equilibration of the fixed FGM columns); per candidate only
  ``ns x ns`` and ``(nw + ns)``-column matrices change, and they are evaluated for a whole chunk of
  candidates at once with numpy batched matmul / solve / Cholesky / SVD over the candidate axis.

Fast-path algebra (inputs ``x = (w, σ_r)``, ``k = nw + ns`` columns; ``dv = M_v x``):
``M_σ = [L T, L K_σ]`` with ``L = (K_σ + Σ - S^T R_τ^f H K_q S)^{-1}``, ``T = S^T (I + R_τ^f H) W_τ^f``;
``M_q = [H X, Y] = [H W_τ^f, 0] + H K_q S M_σ``; for ``v`` in f, τ, u, C_h, C_o:
``M_v = -([W_v^f, 0] + R_v^f [H X, Y])``; ``M_η = K_σ([0, I] - M_σ)``; ``M_{q_r} = S M_σ``;
``M_w = [I, 0]``; ``M_{σ_r} = [0, I]``. This is (130)-(132) with the erratum of (131). With
``D`` the FGM column scales, ``K = Σ_v |A_v|^2 M_v^T M_v = L_K L_K^T`` (Cholesky) and
``Γ̃_v = |A_v| M_v L_K^{-T}`` spans the same equilibrated null space as the full path's Γ̃ (an
orthonormal basis, up to a rotation that does not change any singular value). The group scales
are ``d_g = exp(γ0_g + b_g log|S|_2)`` (the Curtis–Reid solution is linear in the log block norms and
only the ``S`` blocks depend on the candidate). ``K`` is formed from precomputed per-group Grams of
the ``S``-independent blocks, so the cost per candidate does not depend on the number of contacts.
"""

from __future__ import annotations

import ast
import csv
import io
import math
import os
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Iterable, Mapping, Sequence

import numpy as np

from .exceptions import BlockShapeError, ConfigError, GraspkitError, RankError
from .fgm import build_fgm
from .linearization import Linearization
from .closed_form import fully_actuated_blocks
from .solve import DEFAULT_RTOL, NEAR_FACTOR, find_x, solution_space, svd_rank

__all__ = ["COLUMNS", "DIM_COLUMNS", "Candidates", "GraspPre", "precompute", "evaluate_fast", "evaluate_full",
           "load_candidates", "align_candidates", "parse_require", "run_batch", "run_batch_dask", "BatchResult",
           "cli_batch", "summary_table"]

#: Integer dimension columns, in output order.
DIM_COLUMNS: tuple[str, ...] = ("rank_S", "internal_forces", "pure_squeeze", "kinematic", "spurious_squeeze",
                                "redundant", "internal_other", "external", "external_structural")
#: Numeric result columns (one value per row), in output order (``candidate``, ``name``, ``grasp``
#: come first, ``pass`` last).
RESULT_COLUMNS: tuple[str, ...] = DIM_COLUMNS + ("margin", "near", "df_norm", "du_norm")
COLUMNS: tuple[str, ...] = ("candidate", "grasp") + RESULT_COLUMNS + ("pass",)
#: Names a ``--require`` expression may use.
REQUIRE_NAMES: tuple[str, ...] = ("candidate",) + RESULT_COLUMNS

#: Default number of candidates evaluated together by the fast path.
DEFAULT_CHUNK: int = 5000


# ================================================================================================
# Batched linear-algebra helpers
# ================================================================================================

def _T(X: np.ndarray) -> np.ndarray:
    return np.swapaxes(X, -1, -2)


def _lmul(A: np.ndarray, X: np.ndarray) -> np.ndarray:
    """``A @ X[n]`` for every n, for a fixed ``A`` (m x p) and ``X`` (N x p x k), as one GEMM."""
    N, p, k = X.shape
    if A.shape[0] == 0 or N == 0:
        return np.zeros((N, A.shape[0], k))
    Y = A @ np.ascontiguousarray(np.moveaxis(X, 0, 1)).reshape(p, N * k)
    return np.moveaxis(Y.reshape(A.shape[0], N, k), 0, 1)


def _decide(s: np.ndarray, thr: np.ndarray | float) -> tuple[np.ndarray, np.ndarray]:
    """Vectorised :func:`graspkit.solve.decide_rank`: ``(rank, margin)`` per row of ``s`` (descending).

    ``thr`` is the absolute threshold (``rtol * scale``), a scalar or one per row; a row whose
    reference magnitude is 0 has ``thr = 0`` and gets rank 0, margin inf (as ``decide_rank``).
    """
    s = np.asarray(s, dtype=float)
    N, m = s.shape
    thr = np.broadcast_to(np.asarray(thr, dtype=float), (N,))
    valid = thr > 0
    rank = np.where(valid, (s > thr[:, None]).sum(axis=1), 0)
    idx = np.arange(N)
    with np.errstate(divide="ignore", invalid="ignore"):
        kept = np.where(rank > 0, s[idx, np.clip(rank - 1, 0, max(m - 1, 0))] if m else np.inf, np.inf)
        dropped = np.where(rank < m, s[idx, np.clip(rank, 0, max(m - 1, 0))] if m else 0.0, 0.0)
        m_keep = np.where(rank > 0, kept / np.where(valid, thr, 1.0), np.inf)
        m_drop = np.where(dropped > 0, thr / np.where(dropped > 0, dropped, 1.0), np.inf)
    margin = np.where(valid, np.minimum(m_keep, m_drop), np.inf)
    return rank.astype(np.int64), margin


def _svals(M: np.ndarray) -> np.ndarray:
    if M.shape[1] == 0 or M.shape[2] == 0:
        return np.zeros((M.shape[0], 0))
    return np.linalg.svd(M, compute_uv=False)


# ================================================================================================
# Per-grasp precomputation (everything that does not depend on S)
# ================================================================================================

#: Variables of the rigid canonical form (121)-(124), plus q (W_q^f = 0, R_q^f = -I).
_RIGID = ("f", "tau", "u", "C_h", "C_o", "q")


@dataclass
class GraspPre:
    """What the fast path keeps per grasp (independent of the candidate synergies).

    Attributes:
        name: label; nq, nw, ns: sizes; Ks, Sigma: synergy stiffness and Σ used
            for every candidate (ns x ns).
        Wr, Rr: rigid canonical-form blocks ``W_v^f``, ``R_v^f`` (v in f, τ, u, C_h, C_o; q with
            ``W_q^f = 0``, ``R_q^f = -I``); H: ``(K_q - R_τ^f)^{-1}``; HW: ``H W_τ^f``;
            MT: ``(I + R_τ^f H) W_τ^f``; Kq: ``K_q``; RtH: ``R_τ^f H``.
        groups: ``(variable, row indices in the variable)`` of every column unit group of the FGM
            (:func:`graspkit.scaling.scaling_groups`), in order; gamma0, gamma0_zero, gamma_b:
            its log scale is ``gamma0 + gamma_b log|S|_2`` (``gamma0_zero`` when ``S = 0``).
        G_groups: per rigid-variable group, the Gram ``E_g^T E_g`` of ``E = [W_v^f | R_v^f]``
            (rows of the group) and its index in ``groups``.
        rtol: tolerance of every rank decision.
    """

    name: str
    nq: int
    nw: int
    ns: int
    Ks: np.ndarray
    Sigma: np.ndarray
    Wr: dict
    Rr: dict
    H: np.ndarray
    HW: np.ndarray
    MT: np.ndarray
    RtH: np.ndarray
    Kq: np.ndarray
    groups: tuple
    gamma0: np.ndarray
    gamma0_zero: np.ndarray
    gamma_b: np.ndarray
    G_groups: np.ndarray
    G_index: np.ndarray
    rtol: float = DEFAULT_RTOL


def _synergy_params(lin: Linearization, ns: int, Ks=None, Sigma=None) -> tuple[np.ndarray, np.ndarray]:
    """``K_σ`` and ``Σ`` for candidates with ``ns`` synergies.

    Given > the grasp's (same ``ns``) > derived from the grasp's: a scalar, or a grasp ``K_σ`` /
    ``Σ`` that is a multiple of the identity (``k I``, e.g. the config's ``0.001`` per synergy),
    gives ``k I_ns`` for any ``ns``; otherwise ``I`` and ``0``.
    """
    def derive(M, default):
        if M is None or lin.S is None:
            return default
        M = np.asarray(M, dtype=float)
        if M.ndim == 0:
            return float(M)
        if lin.ns == ns:
            return M
        if M.ndim == 2 and np.array_equal(M, M[0, 0] * np.eye(M.shape[0])):
            return float(M[0, 0])                                # k I
        if M.ndim == 1 and np.all(M == M[0]):
            return float(M[0])
        return default

    if Ks is None:
        Ks = derive(lin.Ks, np.eye(ns))
    Ks = np.asarray(Ks, dtype=float)
    Ks = Ks * np.eye(ns) if Ks.ndim == 0 else (np.diag(Ks) if Ks.ndim == 1 else Ks)
    if Sigma is None:
        Sigma = derive(lin.Sigma, np.zeros((ns, ns)))
    Sigma = np.asarray(Sigma, dtype=float)
    Sigma = Sigma * np.eye(ns) if Sigma.ndim == 0 else Sigma
    if Ks.shape != (ns, ns) or Sigma.shape != (ns, ns):
        raise BlockShapeError(f"synergy stiffness / Sigma must be {ns}x{ns}, got {Ks.shape} and {Sigma.shape}")
    return Ks, Sigma


def _scale_model(system) -> tuple:
    """Curtis–Reid log scales of ``system``'s column groups as ``gamma0 + b log|S|_2`` (and for S = 0).

    Only the blocks ``-S^T`` (row group of (31), columns τ) and ``-S`` (row group of (29), columns
    σ) depend on S; both have norm ``|S|_2``. The least-squares solution is linear in the log norms.
    """
    from .scaling import block_entries, scaling_groups

    rows, cols = scaling_groups(system)
    entries = block_entries(system.A, rows, cols)
    row_of = {}
    for rs, eq in zip(system.row_slices(), system.equations):
        for h, r in enumerate(rows):
            if r.size and rs.start <= r[0] < rs.stop:
                row_of[h] = eq.name
    col_of = {}
    for g, c in enumerate(cols):
        for v in system.variables:
            sl = system.slice(v.name)
            if c.size and sl.start <= c[0] < sl.stop:
                col_of[g] = (v.name, c - sl.start)
    dep = [i for i, (h, g, _) in enumerate(entries) if (row_of[h], col_of[g][0]) in (("eta", "tau"), ("q_r", "sigma"))]
    H, G = len(rows), len(cols)

    def design(ents):
        M = np.zeros((len(ents), H + G))
        for i, (h, g, _) in enumerate(ents):
            M[i, h] = 1.0
            M[i, H + g] = 1.0
        return np.linalg.pinv(M)[H:] if len(ents) else np.zeros((G, 0))

    P = design(entries)
    b = np.array([e[2] for e in entries])
    fixed = np.ones(len(entries), dtype=bool)
    fixed[dep] = False
    gamma0 = P[:, fixed] @ b[fixed]
    gamma_b = P[:, ~fixed].sum(axis=1)
    kept = [e for i, e in enumerate(entries) if fixed[i]]
    gamma0_zero = design(kept) @ np.array([e[2] for e in kept]) if kept else np.zeros(G)
    return tuple(col_of[g] for g in range(G)), gamma0, gamma0_zero, gamma_b


def precompute(lin: Linearization, ns: int, *, Ks=None, Sigma=None, name: str = "grasp",
               rtol: float = DEFAULT_RTOL) -> GraspPre:
    """The S-independent part of the soft-synergy analysis of ``lin`` (per grasp, once)."""
    Ks, Sigma = _synergy_params(lin, ns, Ks, Sigma)
    nq, nw = lin.nq, lin.nw
    Wr, Rr = fully_actuated_blocks(lin)                          # W^f, R^f (123)-(124), App. D
    Wr["q"], Rr["q"] = np.zeros((nq, nw)), -np.eye(nq)
    Rt = Rr["tau"]
    try:
        H = np.linalg.solve(lin.Kq - Rt, np.eye(nq))            # (130)
    except np.linalg.LinAlgError:
        raise RankError(f"grasp {name}: K_q - R_tau^f is singular; the elastic-joint grasp is not determined") from None
    HW = H @ Wr["tau"]
    RtH = Rt @ H
    MT = (np.eye(nq) + RtH) @ Wr["tau"]
    # group scales of the soft-synergy FGM (scaling.column_scales) as a function of |S|_2, from
    # an FGM assembled with a dummy S (only the pattern and the S-independent blocks are used)
    dummy = build_fgm(lin.with_synergies(np.ones((nq, ns)), Ks=Ks, Sigma=Sigma), "soft_synergy")
    groups, gamma0, gamma0_zero, gamma_b = _scale_model(dummy)
    E = {v: np.hstack([Wr[v], Rr[v]]) for v in _RIGID}
    Gg, Gi = [], []
    for g, (v, idx) in enumerate(groups):
        if v in E:
            Gg.append(E[v][idx].T @ E[v][idx])
            Gi.append(g)
    return GraspPre(name, nq, nw, ns, Ks, Sigma, Wr, Rr, H, HW, MT, RtH, lin.Kq,
                    groups, gamma0, gamma0_zero, gamma_b, np.array(Gg), np.array(Gi, dtype=int), rtol)


# ================================================================================================
# Fast path
# ================================================================================================

def _norm2(B: np.ndarray) -> np.ndarray:
    """Spectral norm of each matrix of the stack ``B`` (N x r x k), from the smaller Gram."""
    if B.shape[1] == 0 or B.shape[2] == 0:
        return np.zeros(B.shape[0])
    Gm = B @ _T(B) if B.shape[1] <= B.shape[2] else _T(B) @ B
    if Gm.shape[1] == 1:
        return np.sqrt(np.maximum(Gm[:, 0, 0], 0.0))
    return np.sqrt(np.maximum(np.linalg.eigvalsh(Gm)[:, -1], 0.0))


#: The closures of the decomposition (zero sets), as in subspaces._decompose_svd (the actuation
#: level of the soft-synergy model is subspaces.ACTUATION_LEVEL["soft_synergy"] = (eta, sigma_r)).
_CLOSURES = (("w",), ("u", "w"), ("f", "w"), ("f", "u", "w"), ("f", "u", "q", "w"),
             ("eta", "sigma_r"), ("eta", "w", "sigma_r"))
#: The variables whose normalised blocks the closures stack.
_CLOSURE_VARS = frozenset(v for z in _CLOSURES for v in z)


def evaluate_fast(pre: GraspPre, S: np.ndarray) -> dict:
    """All result columns for a stack of candidates ``S`` (N x nq x ns), vectorised over N.

    Returns ``dict column -> array (N,)`` with the columns of :data:`RESULT_COLUMNS`.
    """
    S = np.asarray(S, dtype=float)
    if S.ndim == 2:
        S = S[None]
    N, nq, ns = S.shape
    if nq != pre.nq or ns != pre.ns:
        raise BlockShapeError(f"candidates are {nq}x{ns}, grasp {pre.name} expects {pre.nq}x{pre.ns}")
    nw, rtol = pre.nw, pre.rtol
    k = nw + ns
    Ks, Sg = pre.Ks, pre.Sigma
    if N == 0:
        return {c: np.zeros(0, dtype=int if c in DIM_COLUMNS else (bool if c == "near" else float))
                for c in RESULT_COLUMNS}
    St = _T(S)
    # --- rank of S (own scale) and the group scales d_g = exp(gamma0 + b log|S|_2) -----------------
    sS = _svals(S)
    rank_S, marg_S = _decide(sS, rtol * sS[:, 0])
    s0 = sS[:, 0]
    with np.errstate(divide="ignore"):
        logs = np.where(s0 > 0, np.log(np.where(s0 > 0, s0, 1.0)), 0.0)
    gam = np.where((s0 > 0)[:, None], pre.gamma0[None] + logs[:, None] * pre.gamma_b[None], pre.gamma0_zero[None])
    d = np.exp(gam)                                               # (N, groups)
    # --- synergy level: M_sigma = [L T, L K_sigma] -----------------------------------------------
    KqS = _lmul(pre.Kq, S)
    HKqS = _lmul(pre.H, KqS)
    P = St @ _lmul(pre.RtH, KqS)                                  # S^T R_tau H K_q S
    Linv = (Ks + Sg)[None] - P
    T = St @ pre.MT[None]                                         # (130)
    rhs = np.concatenate([T, np.broadcast_to(Ks, (N, ns, ns))], axis=2)
    Msig = np.linalg.solve(Linv, rhs)                             # (N, ns, k)
    Zb = HKqS @ Msig                                              # [H X, Y] = [H W, 0] + H K_q S M_sigma
    Zb[:, :, :nw] += pre.HW
    Iw = np.hstack([np.eye(nw), np.zeros((nw, ns))])
    Z = np.concatenate([np.broadcast_to(Iw, (N, nw, k)), Zb], axis=1)

    def M_rigid(v):                                               # M_v = -([W_v, 0] + R_v [HX, Y])
        out = -_lmul(pre.Rr[v], Zb)
        out[:, :, :nw] -= pre.Wr[v]
        return out

    eye_sr = np.hstack([np.zeros((ns, nw)), np.eye(ns)])
    M = {"f": M_rigid("f"), "u": M_rigid("u"), "q": Zb,
         "eta": _lmul(Ks, eye_sr[None] - Msig), "q_r": S @ Msig, "sigma": Msig,
         "w": np.broadcast_to(Iw, (N, nw, k)), "sigma_r": np.broadcast_to(eye_sr, (N, ns, k))}
    # --- Gram of the scaled solution basis D M and its Cholesky factor ----------------------------
    Grig = np.einsum("ng,gij->nij", d[:, pre.G_index] ** 2, pre.G_groups)
    Kg = _T(Z) @ (Grig @ Z)
    for g, (v, idx) in enumerate(pre.groups):
        if v in M and v not in _RIGID:
            Mg = M[v][:, idx]
            Kg += (d[:, g] ** 2)[:, None, None] * (_T(Mg) @ Mg)
    Lk = np.linalg.cholesky(Kg)
    Rinv_T = _T(np.linalg.inv(Lk))                                # so that (D M) Rinv_T is orthonormal
    # --- normalised group blocks of Γ̃ and the closures (as subspaces.ScaledNullSpace) -----------
    parts: dict = {}
    for g, (v, idx) in enumerate(pre.groups):
        if v not in _CLOSURE_VARS:
            continue
        B = d[:, g][:, None, None] * (M[v][:, idx] @ Rinv_T)
        nrm = _norm2(B)
        ok = nrm > rtol
        parts.setdefault(v, []).append(B / np.where(ok, nrm, 1.0)[:, None, None])
    blocks = {v: np.concatenate(p, axis=1) for v, p in parts.items()}

    def closure(names):
        s = _svals(np.concatenate([blocks[n] for n in names], axis=1))
        r, m = _decide(s, rtol)
        return k - r, m

    cw, cwu, cwf, cwuf, cwufq, ca, caw = (closure(z) for z in _CLOSURES)
    out = {"rank_S": rank_S,
           "internal_forces": cw[0] - cwf[0],
           "pure_squeeze": cwu[0] - cwuf[0],
           "kinematic": cwf[0] - cwuf[0],
           "spurious_squeeze": np.maximum(cw[0] - cwu[0] - cwf[0] + cwuf[0], 0),
           "redundant": cwuf[0] - cwufq[0],
           "internal_other": cwufq[0],
           "external": k - cw[0],
           "external_structural": ca[0] - caw[0]}
    margin = np.minimum.reduce([marg_S, cw[1], cwu[1], cwf[1], cwuf[1], cwufq[1], ca[1], caw[1]])
    out["margin"] = margin
    out["near"] = margin < NEAR_FACTOR
    Y = Zb[:, :, nw:]
    out["df_norm"] = np.sqrt((_lmul(pre.Rr["f"], Y) ** 2).sum(axis=(1, 2)))
    out["du_norm"] = np.sqrt((_lmul(pre.Rr["u"], Y) ** 2).sum(axis=(1, 2)))
    return {c: np.asarray(out[c]) for c in RESULT_COLUMNS}


# ================================================================================================
# Full (reference) path
# ================================================================================================

def evaluate_full(lin: Linearization, S: np.ndarray, *, Ks=None, Sigma=None, rtol: float = DEFAULT_RTOL) -> dict:
    """The same row as :func:`evaluate_fast` for one candidate, by the full FGM machinery.

    ``build_fgm(soft_synergy)`` -> :func:`graspkit.subspaces.decompose` (method ``svd``; its scaled
    null space gives the closures) -> Find-X on that basis for the unit synergy responses
    (``R_f``, ``R_u`` of the canonical form).
    """
    from .subspaces import decompose, scaled_null_space

    S = np.asarray(S, dtype=float)
    S = S.reshape(lin.nq, -1) if S.ndim == 1 else S
    ns = S.shape[1]
    Ks, Sigma = _synergy_params(lin, ns, Ks, Sigma)
    system = build_fgm(lin.with_synergies(S, Ks=Ks, Sigma=Sigma), "soft_synergy")
    space = scaled_null_space(system, rtol)
    dec = decompose(system, "svd", rtol, space=space)
    _, _, _, dS = svd_rank(S, rtol, label="rank S")
    cw, cwf = space.closure(("w",)), space.closure(("w", "f"))   # cached by decompose
    dims = dec.dims
    margins = [d.margin for d in dec.closures[1:]] + [dS.margin]
    # response to the unit synergy inputs (w = 0, δσ_r = e_k): Find-X (38)-(39) on the basis Γ that
    # scaled_null_space used (cached); the same as canonical_form's -R_f, -R_u, without its
    # unscaled A_d rank check (which refuses badly scaled but well-posed grasps)
    basis = solution_space(system, rtol)
    resp = [find_x(system, {"sigma_r": e}, rtol=rtol, space=basis) for e in np.eye(ns)]
    row = {"rank_S": dS.rank, "internal_forces": cw.dim - cwf.dim}
    row.update({n: dims[n] for n in DIM_COLUMNS[2:]})          # the decomposition's own dimensions
    row["margin"] = float(min(margins))
    row["near"] = bool(row["margin"] < NEAR_FACTOR)
    row["df_norm"] = float(np.linalg.norm([r["f"] for r in resp]))      # |R_f|_F
    row["du_norm"] = float(np.linalg.norm([r["u"] for r in resp]))
    return row


def evaluate_full_batch(lin: Linearization, S: np.ndarray, **kw) -> dict:
    """:func:`evaluate_full` over a stack (N x nq x ns), as column arrays like :func:`evaluate_fast`."""
    rows = [evaluate_full(lin, s, **kw) for s in np.asarray(S, dtype=float)]
    return {c: np.array([r[c] for r in rows]) for c in RESULT_COLUMNS}


# ================================================================================================
# Candidate files
# ================================================================================================

@dataclass
class Candidates:
    """N candidate synergy matrices, their joint order and optional names.

    ``S`` is a stack N x nq x ns when every candidate has the same number of synergies; with
    different widths ``S`` is a tuple of N matrices (nq x ns_i), evaluated grouped by ``ns``
    (:meth:`by_width`).
    """

    S: np.ndarray | tuple
    joint_names: tuple | None = None
    names: tuple | None = None
    Ks: np.ndarray | None = None
    source: str = ""

    @property
    def n(self) -> int:
        return len(self.S) if isinstance(self.S, tuple) else self.S.shape[0]

    @property
    def mixed(self) -> bool:
        return isinstance(self.S, tuple)

    @property
    def n_rows(self) -> int:
        """Rows (joints) of every candidate."""
        return self.S[0].shape[0] if self.mixed else self.S.shape[1]

    def by_width(self) -> dict:
        """``ns -> (indices, stack len(indices) x nq x ns)``, in increasing ``ns``."""
        if not self.mixed:
            return {self.S.shape[2]: (np.arange(self.n), self.S)}
        widths = np.array([m.shape[1] for m in self.S])
        out = {}
        for ns in sorted(set(widths.tolist())):
            idx = np.flatnonzero(widths == ns)
            out[ns] = (idx, np.stack([self.S[i] for i in idx]))
        return out


def _err(msg: str, file, field=None) -> ConfigError:
    return ConfigError(msg, file=None if file is None else str(file), field=field)


def _stack(arr, file) -> np.ndarray:
    S = np.asarray(arr, dtype=float)
    if S.ndim == 2:                      # N x nq: one synergy per candidate
        S = S[:, :, None]
    if S.ndim != 3:
        raise _err(f"candidate stack must be N x n_q x n_sigma (or N x n_q for one synergy), got shape {S.shape}",
                   file)
    if not np.all(np.isfinite(S)):
        bad = np.argwhere(~np.isfinite(S))[0]
        raise _err(f"candidate {bad[0]}: entry [{bad[1]}, {bad[2]}] is not finite", file)
    return S


def _names_list(v, file, what) -> tuple:
    names = tuple(str(x) for x in np.asarray(v).ravel().tolist())
    if len(set(names)) != len(names):
        dup = next(n for n in names if names.count(n) > 1)
        raise _err(f"{what}: {dup!r} appears twice", file, what)
    return names


def load_candidates(path: str | os.PathLike) -> Candidates:
    """Read candidate synergy matrices.

    Formats:

    * ``.npy``: an array N x n_q x n_σ (or N x n_q: one synergy each), rows in the grasp's joint order;
    * ``.npz``: ``S`` (or the only array) as above; optional ``joint_names`` (n_q strings), ``names``
      (N candidate names), ``Ks`` (synergy stiffness: number, diagonal or n_σ x n_σ);
    * ``.csv``: a header of joint names; one row per synergy column; an optional ``candidate``
      column groups rows into candidates (rows with the same value, in order, are its columns),
      otherwise every row is one candidate with one synergy; or one matrix with the joint names in the
      first column (rows = joints, columns = synergies, optional header row);
    * ``.yaml``/``.yml``: ``joint_names: [...]`` (optional), ``Ks`` (optional) and
      ``candidates: [ {name: ..., S: [[...] per joint]} | [[...] per joint] , ...]``; the matrices
      may have different numbers of columns (n_σ);
    * ``.npz`` with arrays ``s1, s2, ...`` instead of ``S``: one candidate (n_q x n_σ) or a stack
      each, any n_σ (with the optional ``joint_names``, ``names``, ``Ks`` as above).
    """
    p = Path(path)
    if not p.is_file():
        raise _err("synergy file not found", p)
    suf = p.suffix.lower()
    jn = names = Ks = None
    try:
        if suf == ".npy":
            S = _stack(np.load(p, allow_pickle=False), p)
        elif suf == ".npz":
            with np.load(p, allow_pickle=False) as z:
                keys = list(z.keys())
                key = "S" if "S" in keys else None
                numbered = sorted((k for k in keys if k[:1] in "sS" and k[1:].isdigit()), key=lambda k: int(k[1:]))
                if key is None and numbered:
                    S = _mixed_or_stack([m for k in numbered for m in (z[k] if z[k].ndim == 3 else [z[k]])],
                                        p, "npz")
                    key = "numbered"
                if key is None:
                    arrays = [k for k in keys if k not in ("joint_names", "names", "Ks")]
                    if len(arrays) != 1:
                        raise _err(f"npz must hold an array 'S' (found {', '.join(keys) or 'nothing'})", p)
                    key = arrays[0]
                if key != "numbered":
                    S = _stack(z[key], p)
                if "joint_names" in keys:
                    jn = _names_list(z["joint_names"], p, "joint_names")
                if "names" in keys:
                    names = _names_list(z["names"], p, "names")
                if "Ks" in keys:
                    Ks = np.asarray(z["Ks"], dtype=float)
        elif suf in (".csv", ".txt"):
            S, jn, names = _read_csv(p)
        elif suf in (".yaml", ".yml"):
            S, jn, names, Ks = _read_yaml(p)
        else:
            raise _err(f"unknown synergy file type {suf!r} (use .npy, .npz, .csv or .yaml)", p)
    except GraspkitError:
        raise
    except (OSError, ValueError, KeyError) as e:
        raise _err(f"cannot read candidates: {e}", p) from None
    c = Candidates(S, jn, names, Ks, str(p))
    if c.n == 0:
        raise _err("the file holds no candidates", p)
    if jn is not None and len(jn) != c.n_rows:
        raise _err(f"joint_names has {len(jn)} names but the candidates have {c.n_rows} rows", p, "joint_names")
    if names is not None and len(names) != c.n:
        raise _err(f"names has {len(names)} entries for {c.n} candidates", p, "names")
    return c


def _read_csv(p: Path):
    with open(p, newline="", encoding="utf-8") as fh:
        rows = [r for r in csv.reader(fh) if r and not r[0].lstrip().startswith("#")]
    if rows and len(rows[-1]) > 1 and not _is_number(rows[-1][0]) and not any(
            h.strip() == "candidate" for h in rows[0]):
        return _read_csv_matrix(rows, p)
    if len(rows) < 2:
        raise _err("CSV needs a header of joint names and at least one row", p)
    header = [h.strip() for h in rows[0]]
    try:
        float(header[0])
        raise _err("CSV needs a header row of joint names", p)
    except ValueError:
        pass
    group_col = header.index("candidate") if "candidate" in header else None
    joints = tuple(h for i, h in enumerate(header) if i != group_col)
    groups: dict[str, list] = {}
    for ln, r in enumerate(rows[1:], start=2):
        if len(r) != len(header):
            raise _err(f"line {ln}: {len(r)} fields, header has {len(header)}", p)
        try:
            vals = [float(x) for i, x in enumerate(r) if i != group_col]
        except ValueError as e:
            raise _err(f"line {ln}: {e}", p) from None
        key = r[group_col].strip() if group_col is not None else str(len(groups))
        groups.setdefault(key, []).append(vals)
    ns = {len(v) for v in groups.values()}
    if len(ns) != 1:
        raise _err(f"candidates have different numbers of synergies ({sorted(ns)})", p)
    S = _stack(np.array([np.array(v).T for v in groups.values()]), p)
    names = tuple(groups) if group_col is not None else None
    return S, joints, names


def _is_number(x: str) -> bool:
    try:
        float(x)
    except ValueError:
        return False
    return True


def _read_csv_matrix(rows: list, p: Path):
    """One matrix with the joint names in the first column (optional header row): n_q rows x n_σ columns."""
    if all(not _is_number(x) for x in rows[0][1:]):
        rows = rows[1:]                                   # header (e.g. joint, s1, s2)
    if not rows:
        raise _err("CSV holds a header but no joint rows", p)
    joints, vals = [], []
    for ln, r in enumerate(rows, start=1):
        if len(r) != len(rows[0]):
            raise _err(f"row {r[0].strip()!r}: {len(r) - 1} values, the first row has {len(rows[0]) - 1}", p)
        try:
            vals.append([float(x) for x in r[1:]])
        except ValueError as e:
            raise _err(f"row {r[0].strip()!r}: {e}", p) from None
        joints.append(r[0].strip())
    if len(set(joints)) != len(joints):
        raise _err("a joint name appears twice in the first column", p, "joint_names")
    return _stack(np.array(vals)[None], p), tuple(joints), None


def _read_yaml(p: Path):
    from .config import read_yaml

    if not p.read_text(encoding="utf-8").strip():
        raise _err("the file is empty (expected a mapping with a 'candidates' list)", p)
    data = read_yaml(p)
    if not isinstance(data, dict) or "candidates" not in data:
        raise _err("YAML must be a mapping with a 'candidates' list", p)
    jn = _names_list(data["joint_names"], p, "joint_names") if "joint_names" in data else None
    mats, names = [], []
    for i, c in enumerate(data["candidates"]):
        if isinstance(c, dict):
            if "S" not in c:
                raise _err("candidate needs an 'S' matrix", p, f"candidates[{i}]")
            names.append(str(c.get("name", i)))
            m = c["S"]
        else:
            names.append(str(i))
            m = c
        a = np.asarray(m, dtype=float)
        mats.append(a[:, None] if a.ndim == 1 else a)
    named = any(isinstance(c, dict) and "name" in c for c in data["candidates"])
    Ks = np.asarray(data["Ks"], dtype=float) if "Ks" in data else None
    return _mixed_or_stack(mats, p, "candidates"), jn, (tuple(names) if named else None), Ks


def _mixed_or_stack(mats: Sequence[np.ndarray], p, what: str):
    """One stack when all candidates are nq x ns, else a tuple of matrices (same nq, any ns)."""
    if not mats:
        return np.zeros((0, 0, 0))
    mats = [np.asarray(m, dtype=float) for m in mats]
    mats = [m[:, None] if m.ndim == 1 else m for m in mats]
    if any(m.ndim != 2 for m in mats):
        raise _err("every candidate must be an n_q x n_sigma matrix", p, what)
    rows = {m.shape[0] for m in mats}
    if len(rows) != 1:
        raise _err(f"candidates have different numbers of joint rows ({sorted(rows)})", p, what)
    if len({m.shape for m in mats}) == 1:
        return _stack(np.array(mats), p)
    for i, m in enumerate(mats):
        if not np.all(np.isfinite(m)):
            raise _err(f"candidate {i}: an entry is not finite", p, what)
        if m.shape[1] == 0:
            raise _err(f"candidate {i}: no synergy columns", p, what)
    return tuple(mats)


def align_candidates(cands: Candidates, joint_names: Sequence[str], grasp: str = "grasp") -> np.ndarray:
    """``S`` with its rows in the grasp's joint order (checked by name when the file names them)."""
    joint_names = tuple(joint_names)
    S = cands.S
    if isinstance(S, tuple):
        return tuple(align_candidates(Candidates(m[None], cands.joint_names, source=cands.source), joint_names,
                                      grasp)[0] for m in S)
    if cands.joint_names is None:
        if S.shape[1] != len(joint_names):
            raise _err(f"candidates have {S.shape[1]} rows but grasp {grasp} has {len(joint_names)} joints "
                       f"({', '.join(joint_names)}); add joint_names to the file", cands.source)
        return S
    unknown = [j for j in cands.joint_names if j not in joint_names]
    if unknown:
        import difflib
        close = difflib.get_close_matches(unknown[0], joint_names, n=1)
        hint = f"; did you mean {close[0]!r}?" if close else ""
        raise _err(f"unknown joint {unknown[0]!r} for grasp {grasp} (joints: {', '.join(joint_names)}){hint}",
                   cands.source, "joint_names")
    missing = [j for j in joint_names if j not in cands.joint_names]
    if missing:
        raise _err(f"no rows for joint(s) {', '.join(missing)} of grasp {grasp}", cands.source, "joint_names")
    order = [cands.joint_names.index(j) for j in joint_names]
    return S[:, order, :]


# ================================================================================================
# --require expressions (safe: parsed with ast, evaluated on column arrays)
# ================================================================================================

_CMP = {ast.Eq: np.equal, ast.NotEq: np.not_equal, ast.Lt: np.less, ast.LtE: np.less_equal,
        ast.Gt: np.greater, ast.GtE: np.greater_equal}


class Requirement:
    """A parsed ``--require`` expression: column names, numbers, comparisons, ``and``/``or``/``not``."""

    def __init__(self, text: str, names: Iterable[str] = REQUIRE_NAMES):
        self.text = text
        self.allowed = tuple(names)
        try:
            tree = ast.parse(text.strip(), mode="eval")
        except SyntaxError as e:
            raise _err(f"--require {text!r}: not a complete expression ({e.msg}); write comparisons such as "
                       "'pure_squeeze>=1 and kinematic==0'", None) from None
        self._check(tree.body)
        self.tree = tree.body

    def _bad(self, node, what):
        raise _err(f"--require {self.text!r}: {what} is not allowed (only column names, numbers, comparisons "
                   f"==, !=, <, <=, >, >=, and, or, not, parentheses)", None)

    def _check(self, node):
        if isinstance(node, ast.BoolOp):
            for v in node.values:
                self._check(v)
        elif isinstance(node, ast.UnaryOp):
            if not isinstance(node.op, (ast.Not, ast.USub, ast.UAdd)):
                self._bad(node, type(node.op).__name__)
            self._check(node.operand)
        elif isinstance(node, ast.Compare):
            for op in node.ops:
                if type(op) not in _CMP:
                    self._bad(node, f"operator {type(op).__name__}")
            self._check(node.left)
            for c in node.comparators:
                self._check(c)
        elif isinstance(node, ast.Name):
            if node.id not in self.allowed:
                import difflib
                close = difflib.get_close_matches(node.id, self.allowed, n=1)
                hint = f"; did you mean {close[0]!r}?" if close else ""
                raise _err(f"--require {self.text!r}: unknown column {node.id!r}{hint} "
                           f"(columns: {', '.join(self.allowed)})", None)
        elif isinstance(node, ast.Constant):
            if isinstance(node.value, bool) or not isinstance(node.value, (int, float)):
                self._bad(node, f"constant {node.value!r}")
        else:
            self._bad(node, type(node).__name__)

    def __call__(self, cols: Mapping[str, np.ndarray]) -> np.ndarray:
        n = len(next(iter(cols.values())))
        out = self._eval(self.tree, cols)
        return np.broadcast_to(np.asarray(out, dtype=bool), (n,)).copy()

    def _eval(self, node, cols):
        if isinstance(node, ast.BoolOp):
            vals = [np.asarray(self._eval(v, cols), dtype=bool) for v in node.values]
            f = np.logical_and if isinstance(node.op, ast.And) else np.logical_or
            return f.reduce(vals)
        if isinstance(node, ast.UnaryOp):
            v = self._eval(node.operand, cols)
            if isinstance(node.op, ast.Not):
                return np.logical_not(np.asarray(v, dtype=bool))
            return -np.asarray(v) if isinstance(node.op, ast.USub) else np.asarray(v)
        if isinstance(node, ast.Compare):
            left = self._eval(node.left, cols)
            res = True
            for op, c in zip(node.ops, node.comparators):
                right = self._eval(c, cols)
                res = np.logical_and(res, _CMP[type(op)](left, right))
                left = right
            return res
        if isinstance(node, ast.Name):
            return np.asarray(cols[node.id])
        return node.value                                       # checked numeric constant


def parse_require(text: str | None) -> Requirement | None:
    """Parse (and check) a ``--require`` expression; ``None`` for no requirement."""
    if text is None or not str(text).strip():
        return None
    return Requirement(str(text))


# ================================================================================================
# Engine: chunks of candidates, all grasps, written as they finish
# ================================================================================================

def _chunk_data(S_list: Sequence[dict], start: int, end: int) -> list:
    """The candidates ``start .. end`` of every grasp: ``[{ns: (positions in the chunk, stack)}]``."""
    out = []
    for per in S_list:
        d = {}
        for ns, (idx, S) in per.items():
            lo, hi = np.searchsorted(idx, [start, end])
            if hi > lo:
                d[ns] = (idx[lo:hi] - start, S[lo:hi])
        out.append(d)
    return out


def _chunk_table(pres: Sequence[dict], data: Sequence[dict], start: int, n: int,
                 names: Sequence[str] | None, requirement: Requirement | None) -> dict:
    """Rows for candidates ``start .. start + n`` and every grasp (candidate-major order).

    ``pres[g]``: ``ns -> GraspPre`` of grasp g; ``data[g]``: ``ns -> (positions, stack)`` from
    :func:`_chunk_data` (candidates grouped by their number of synergies).
    """
    per = []
    for pg, dg in zip(pres, data):
        cols = {}
        for ns, (pos, S) in dg.items():
            r = evaluate_fast(pg[ns], S)
            for c in RESULT_COLUMNS:
                if c not in cols:
                    cols[c] = np.zeros(n, dtype=r[c].dtype)
                cols[c][pos] = r[c]
        per.append(cols)
    G = len(pres)
    cols: dict = {"candidate": np.repeat(np.arange(start, start + n), G)}
    if names is not None:
        cols["name"] = np.repeat(np.asarray(names, dtype=object), G)
    cols["grasp"] = np.tile(np.array([next(iter(p.values())).name for p in pres], dtype=object), n)
    for c in RESULT_COLUMNS:
        cols[c] = np.stack([r[c] for r in per], axis=1).reshape(-1)
    cols["pass"] = requirement(cols) if requirement is not None else np.ones(n * G, dtype=bool)
    return cols


def _fmt(v) -> str:
    if isinstance(v, (bool, np.bool_)):
        return "true" if v else "false"
    if isinstance(v, (float, np.floating)):
        return repr(float(v))
    return str(v)


class TableWriter:
    """Writes result chunks to ``.csv`` (appended and flushed per chunk) or ``.parquet`` (pyarrow)."""

    def __init__(self, path: str | os.PathLike | None):
        self.path = None if path is None else Path(path)
        self.rows = 0
        self._pq = None
        self._header = None
        if self.path is None:
            return
        suf = self.path.suffix.lower()
        if suf == ".parquet":
            try:
                import pyarrow  # noqa: F401
                import pyarrow.parquet  # noqa: F401
            except ImportError:
                raise _err("parquet output needs pyarrow (pip install pyarrow), or write .csv", self.path,
                           "--out") from None
            self.kind = "parquet"
        elif suf in (".csv", ".txt"):
            self.kind = "csv"
        else:
            raise _err(f"unknown output type {suf!r}; use .csv or .parquet", self.path, "--out")
        if self.path.parent and not self.path.parent.exists():
            raise _err("output folder does not exist", self.path.parent, "--out")
        if self.kind == "csv":
            self.path.write_text("", encoding="utf-8")          # truncate: a new run, a new table

    def write(self, cols: Mapping[str, np.ndarray]) -> None:
        if self.path is None:
            self.rows += len(cols["candidate"])
            return
        n = len(cols["candidate"])
        if self.kind == "csv":
            buf = io.StringIO()
            w = csv.writer(buf, lineterminator="\n")
            if self._header is None:
                self._header = list(cols)
                w.writerow(self._header)
            arrays = [cols[c] for c in self._header]
            for i in range(n):
                w.writerow([_fmt(a[i]) for a in arrays])
            with open(self.path, "a", encoding="utf-8") as fh:
                fh.write(buf.getvalue())
                fh.flush()
                os.fsync(fh.fileno())
        else:
            import pyarrow as pa
            import pyarrow.parquet as pq
            table = pa.table({c: (v.astype(str) if v.dtype == object else v) for c, v in cols.items()})
            if self._pq is None:
                self._pq = pq.ParquetWriter(str(self.path), table.schema)
            self._pq.write_table(table)
        self.rows += n

    def close(self) -> None:
        if self._pq is not None:
            self._pq.close()
            self._pq = None


@dataclass
class BatchResult:
    """The whole table (column arrays, candidate-major rows) and run statistics."""

    columns: dict
    grasps: tuple
    n_candidates: int
    elapsed: float
    engine: str
    out: str | None = None
    requirement: str | None = None

    @property
    def n_rows(self) -> int:
        return len(self.columns["candidate"]) if self.columns else 0

    def rows(self) -> list[dict]:
        keys = list(self.columns)
        return [{k: self.columns[k][i] for k in keys} for i in range(self.n_rows)]

    def grasp_rows(self, grasp: str) -> dict:
        sel = self.columns["grasp"] == grasp
        return {k: v[sel] for k, v in self.columns.items()}


def _concat(chunks: list[dict]) -> dict:
    if not chunks:
        return {}
    return {k: np.concatenate([c[k] for c in chunks]) for k in chunks[0]}


def _progress(total: int, enabled: bool | None):
    from rich.console import Console
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn

    console = Console(stderr=True)
    disable = (not console.is_terminal) if enabled is None else (not enabled)
    return Progress(TextColumn("[bold]batch"), BarColumn(), MofNCompleteColumn(), TextColumn("candidates"),
                    TimeRemainingColumn(), console=console, disable=disable, transient=False)


def _prepare(grasps, cands: Candidates, rtol: float | None):
    """Per grasp: ``{ns: precompute}`` and ``{ns: (candidate indices, stack in its joint order)}``."""
    if isinstance(grasps, Mapping):
        grasps = list(grasps.items())
    pres, S_list, seen = [], [], set()
    widths = cands.by_width()
    for item in grasps:
        name, lin, g_rtol = (*item, None)[:3]
        if name in seen:
            raise _err(f"two grasps are named {name!r}", None)
        seen.add(name)
        p, d = {}, {}
        for ns, (idx, S) in widths.items():
            A = align_candidates(Candidates(S, cands.joint_names, source=cands.source), lin.joint_names, name)
            p[ns] = precompute(lin, ns, Ks=cands.Ks, name=name,
                               rtol=rtol if rtol is not None else (g_rtol or DEFAULT_RTOL))
            d[ns] = (idx, np.ascontiguousarray(A))
        pres.append(p)
        S_list.append(d)
    return pres, S_list


def run_batch(grasps, cands: Candidates | np.ndarray, *, out=None, require: str | Requirement | None = None,
              chunk: int = DEFAULT_CHUNK, rtol: float | None = None, progress: bool | None = None,
              client=None, keep: bool = True, threads: int | None = None) -> BatchResult:
    """Evaluate every candidate on every grasp with the fast path; write chunks as they finish.

    Args:
        grasps: ``{name: Linearization}`` or a sequence of ``(name, Linearization[, rtol])``.
        cands: :class:`Candidates` (or a stack N x nq x ns in every grasp's joint order).
        out: ``.csv`` / ``.parquet`` path, or None (table kept in memory only).
        require: ``--require`` expression (string or parsed); sets the ``pass`` column.
        chunk: candidates per chunk (one task per chunk with Dask).
        client: a ``dask.distributed.Client``: chunks run on its cluster (same table).
        progress: show a rich progress bar (default: when stderr is a terminal).
        keep: keep the whole table in memory (``BatchResult.columns``).
        threads: local engine only: chunks evaluated by this many threads (default: CPU count, at
            most 4; the batched LAPACK calls release the GIL). Rows are written in order either way.
    """
    t0 = time.perf_counter()
    if not isinstance(cands, Candidates):
        cands = Candidates(_stack(cands, None))
    req = parse_require(require) if isinstance(require, (str, type(None))) else require
    writer = TableWriter(out)
    pres, S_list = _prepare(grasps, cands, rtol)
    N = cands.n
    chunk = max(1, int(chunk))
    starts = list(range(0, N, chunk))
    names = cands.names
    done: list[dict] = []

    def emit(cols, bar, task):
        writer.write(cols)
        if keep:
            done.append(cols)
        bar.advance(task, len(cols["candidate"]) // max(1, len(pres)))

    try:
        with _progress(N, progress) as bar:
            task = bar.add_task("batch", total=N)
            if client is None:
                job = lambda s: _chunk_table(pres, _chunk_data(S_list, s, min(N, s + chunk)), s,  # noqa: E731
                                             min(N, s + chunk) - s, None if names is None else names[s:s + chunk],
                                             req)
                nthreads = max(1, int(threads if threads is not None else min(os.cpu_count() or 1, 4)))
                if nthreads == 1 or len(starts) == 1:
                    for s in starts:
                        emit(job(s), bar, task)
                else:                                       # numpy's LAPACK loops release the GIL
                    from concurrent.futures import ThreadPoolExecutor
                    with ThreadPoolExecutor(nthreads) as ex:
                        window = []
                        for s in starts:                    # bounded look-ahead, written in order
                            window.append(ex.submit(job, s))
                            if len(window) > 2 * nthreads:
                                emit(window.pop(0).result(), bar, task)
                        for f in window:
                            emit(f.result(), bar, task)
            else:
                from distributed import as_completed
                pres_f = client.scatter(pres, broadcast=True)
                futs = {}
                for i, s in enumerate(starts):
                    e = min(N, s + chunk)
                    f = client.submit(_chunk_table, pres_f, _chunk_data(S_list, s, e), s, e - s,
                                      None if names is None else names[s:e], req, pure=False)
                    futs[f] = i
                pending, nxt = {}, 0
                for f in as_completed(list(futs)):
                    pending[futs[f]] = f.result()
                    f.release()
                    while nxt in pending:                      # write in order, as soon as contiguous
                        emit(pending.pop(nxt), bar, task)
                        nxt += 1
    finally:
        writer.close()
    engine = "local" if client is None else "dask"
    return BatchResult(_concat(done), tuple(next(iter(p.values())).name for p in pres), N,
                       time.perf_counter() - t0, engine,
                       None if out is None else str(out), None if req is None else req.text)


def dask_client(workers: int | None = None, scheduler: str | None = None):
    """A ``dask.distributed.Client``: to ``scheduler`` if given, else a LocalCluster of ``workers``
    threads in this process (``processes=False``; fits a small machine). Close it after use."""
    try:
        from distributed import Client, LocalCluster
    except ImportError:
        raise _err("the Dask engine needs dask[distributed]: pip install graspkit[dask]", None) from None
    if scheduler:
        return Client(scheduler)
    n = max(1, int(workers or 1))
    cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=False, dashboard_address=None)
    return Client(cluster)


def close_client(client) -> None:
    """Close a client made by :func:`dask_client` (and its LocalCluster, if it made one)."""
    cluster = getattr(client, "cluster", None)
    client.close()
    if cluster is not None:
        cluster.close()


def run_batch_dask(grasps, cands, *, workers: int | None = None, scheduler: str | None = None, **kw) -> BatchResult:
    """:func:`run_batch` on a Dask cluster (``scheduler`` address, or a LocalCluster of ``workers``)."""
    client = dask_client(workers, scheduler)
    try:
        return run_batch(grasps, cands, client=client, **kw)
    finally:
        close_client(client)


# ================================================================================================
# Summary and CLI entry point
# ================================================================================================

def _range(v: np.ndarray) -> str:
    if v.size == 0:
        return "-"
    lo, hi = int(v.min()), int(v.max())
    return str(lo) if lo == hi else f"{lo}–{hi}"


#: Short console headers of the result columns (the full names are those of the --out file).
SHORT_HEADERS = {"candidate": "#", "grasp": "g", "rank_S": "rkS", "internal_forces": "intf", "pure_squeeze": "pure",
                 "kinematic": "kin", "spurious_squeeze": "spur", "redundant": "red", "internal_other": "into",
                 "external": "ext", "external_structural": "estr", "margin": "margin", "near": "near",
                 "df_norm": "|df|", "du_norm": "|du|", "pass": "pass"}


def rows_table(res: BatchResult):
    """A compact rich Table of every row (grasps as g1, g2, ... and short headers, so it fits 80 columns)."""
    from rich import box
    from rich.table import Table

    t = Table(title="rows", box=box.SIMPLE_HEAD, padding=0, pad_edge=False,
              caption="g: grasps above; " + ", ".join(f"{v} = {k}" for k, v in SHORT_HEADERS.items()
                                                      if v != k and k not in ("candidate", "grasp")))
    gidx = {g: f"g{i + 1}" for i, g in enumerate(res.grasps)}
    for c in res.columns:
        t.add_column(SHORT_HEADERS.get(c, c), justify="right", no_wrap=True)
    for r in res.rows():
        t.add_row(*(gidx.get(v, str(v)) if k == "grasp" else ("yes" if v else "no") if isinstance(v, (bool, np.bool_))
                    else f"{v:.2g}" if k == "margin" else f"{v:.3g}" if isinstance(v, (float, np.floating))
                    else _fmt(v) for k, v in r.items()))
    return t


def summary_table(res: BatchResult):
    """A rich Table: one line per grasp g1, g2, ... (candidates, pass, near decisions, smallest margin, dim ranges)."""
    from rich import box
    from rich.table import Table

    t = Table(title=f"graspkit batch: {res.n_candidates} candidates x {len(res.grasps)} grasp(s)"
                    + (f", require: {res.requirement}" if res.requirement else ""),
              box=box.SIMPLE_HEAD, padding=0, pad_edge=False, caption="dims: min–max over the candidates; near: margin < 100")
    short = {c: SHORT_HEADERS[c] for c in ("internal_forces", "pure_squeeze", "kinematic", "spurious_squeeze",
                                           "redundant", "internal_other", "external", "external_structural", "rank_S")}
    for h in ("grasp", "cand.", "pass", "near", "min margin", *short.values()):
        t.add_column(h, justify="left" if h == "grasp" else "right", no_wrap=True)
    for i, g in enumerate(res.grasps):
        r = res.grasp_rows(g)
        n = len(r["candidate"])
        mm = float(np.min(r["margin"])) if n else float("inf")
        t.add_row(f"g{i + 1}", str(n), str(int(r["pass"].sum())), str(int(r["near"].sum())),
                  "inf" if not np.isfinite(mm) else f"{mm:.3g}", *(_range(r[c]) for c in short))
    return t


def _load_problem(path):
    try:
        from .api import load
    except ImportError:                      # pragma: no cover - api.py is part of the package
        raise _err("graspkit.api is not available", path) from None
    g = load(path)
    name = getattr(g.config, "name", None) or Path(path).stem
    return name, g.linearization, getattr(g.config, "rtol", None)


def cli_batch(configs: Sequence[str], synergies: str, out: str | None = None, require: str | None = None,
              workers: int | None = None, scheduler: str | None = None, *, chunk: int = DEFAULT_CHUNK,
              console=None, progress: bool | None = None) -> int:
    """``graspkit batch CONFIG [CONFIG ...] --synergies FILE [--out F] [--require EXPR] [--workers N]
    [--scheduler ADDRESS]``: evaluate all candidates on all grasps, write the table, print a summary.

    Uses the Dask engine when ``workers`` or ``scheduler`` is given. Returns the exit status (0);
    user errors raise :class:`~graspkit.exceptions.GraspkitError` (the CLI prints them, status 2).
    """
    from rich.console import Console

    console = console or Console()
    if not configs:
        raise _err("give at least one grasp configuration", None)
    req = parse_require(require)                     # fail fast on a bad expression
    if out is not None:
        suf = Path(out).suffix.lower()
        if suf == ".parquet":
            TableWriter(out)                         # raises the pyarrow error before any work
        elif suf not in (".csv", ".txt"):
            raise _err(f"unknown output type {suf!r}; use .csv or .parquet", out, "--out")
    cands = load_candidates(synergies)
    grasps, names = [], set()
    for p in configs:
        name, lin, rtol = _load_problem(p)
        base, k = name, 2
        while name in names:
            name, k = f"{base}#{k}", k + 1
        names.add(name)
        grasps.append((name, lin, rtol))
    if workers is not None or scheduler is not None:
        res = run_batch_dask(grasps, cands, workers=workers, scheduler=scheduler, out=out, require=req,
                             chunk=chunk, progress=progress)
    else:
        res = run_batch(grasps, cands, out=out, require=req, chunk=chunk, progress=progress)
    console.print("grasps: " + "; ".join(f"g{i + 1} = {g}" for i, g in enumerate(res.grasps)))
    if res.n_rows <= 40:
        console.print(rows_table(res))
    console.print(summary_table(res))
    rate = res.n_rows / res.elapsed if res.elapsed > 0 else float("inf")
    console.print(f"{res.n_rows} rows in {res.elapsed:.2f} s ({rate:,.0f} rows/s, engine {res.engine})"
                  + (f"; written to {res.out}" if res.out else ""))
    return 0
