"""The canonical form of the paper's actuation models in closed form (Appendix D), numerically.

GEROME-B applied to the block structure of (121), (125), (33) and (121 + 62) gives each block
``W_ν``, ``R_ν`` of the canonical form as products of the small matrices of the grasp (App. D).
Evaluating those products costs a few solves with ``nw x nw``, ``nq x nq`` and ``ns x ns``
matrices instead of a factorisation of the whole FGM, and names the matrix that fails when the
grasp is degenerate:

* ``M = G K_c G_t^T`` (nw x nw): the contacts must restrain the object (eq. 123);
* ``K_q - R_τ^f`` (nq x nq): ``H`` of eq. (130) (elastic and synergy models);
* ``K_σ + Σ - S^T R_τ^f H K_q S`` (ns x ns): ``L^{-1}`` of eq. (130) (soft synergies).

Sign convention as in (44): ``dν + W_ν dw + R_ν dx = 0``. Formulas: (123)–(124) fully actuated,
(127)–(128) elastic joints, (130)–(132) soft synergies with the errata of (131) (``W_u`` has
``+ K_q S L T``; ``W_η = S^T W_τ + Σ W_σ``, i.e. ``- Σ L T``), eigengrasps from (121) + (62).
Every inverse is a solve. :func:`graspkit.core.solve.canonical_form` uses this for a model with its
default inputs and checks it against ``A_d^{-1} A_i`` in the tests.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..exceptions import RankError, UnknownName
from . import lapack
from .fgm import FULLY_ACTUATED, MODELS
from .linearization import Linearization

#: Condition number above which an inverted block is reported as (numerically) singular.
SINGULAR_COND = 1e12


@dataclass(frozen=True)
class BlockInverse:
    """One small matrix inverted by the closed form, with its condition number."""

    name: str
    equation: str
    condition: float


def _solve(name: str, equation: str, K: np.ndarray, B: np.ndarray, log: list) -> np.ndarray:
    """``K^{-1} B`` by LU, after checking that ``K`` (a named block) is not singular."""
    s = lapack.singular_values(K)
    cond = float(s[0] / s[-1]) if s[-1] > 0 else np.inf
    log.append(BlockInverse(name, equation, cond))
    if not np.isfinite(cond) or cond > SINGULAR_COND:
        raise RankError(f"{name} {equation} is singular (condition number {cond:.3g}): the inputs do not determine the system")
    return lapack.solve_nonsingular(K, B)


def _hstack(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``np.hstack([a, b])`` of two 2-D float arrays with the same rows."""
    out = np.empty((a.shape[0], a.shape[1] + b.shape[1]))
    out[:, :a.shape[1]], out[:, a.shape[1]:] = a, b
    return out


def fully_actuated_blocks(lin: Linearization, log: list | None = None) -> tuple[dict, dict]:
    """``(W^f, R^f)``: the fully actuated canonical form (123)–(124), variables f, tau, u, C_h, C_o."""
    log = [] if log is None else log
    G, Gt, J, Q, U, Kc = lin.G, lin.Gt, lin.J, lin.Q, lin.U, lin.Kc
    KcGtT = Kc @ Gt.T                                         # c x nw
    M = G @ KcGtT                                             # G K_c G_t^T
    Minv_G_Kc = _solve("G K_c G_t^T", "(123)", M, _hstack(np.eye(lin.nw), G @ Kc), log)
    Minv, N = Minv_G_Kc[:, :lin.nw], Minv_G_Kc[:, lin.nw:] @ J  # M^-1, M^-1 G K_c J
    JtKcGtT_U = J.T @ KcGtT - U
    GtN = Gt.T @ N
    W = {"f": KcGtT @ Minv, "tau": JtKcGtT_U @ Minv, "u": -Minv,
         "C_h": np.zeros((lin.c, lin.nw)), "C_o": -Gt.T @ Minv}                      # (123)
    R = {"f": Kc @ (GtN - J), "tau": -Q - J.T @ Kc @ J + JtKcGtT_U @ N,
         "u": -N, "C_h": -J, "C_o": -GtN}                                             # (124)
    return W, R


def closed_form_coefficients(lin: Linearization, model: str) -> tuple[dict, list]:
    """``coef[var][input]`` of ``model`` with its default inputs, and the log of inverted blocks."""
    log: list = []
    Wf, Rf = fully_actuated_blocks(lin, log)
    if model == "rigid":
        return {v: {"w": Wf[v], "q": Rf[v]} for v in FULLY_ACTUATED}, log
    if model == "eigengrasp":                                # q = S sigma (62), eta = S^T tau + Sigma sigma (31)
        S, Sg = lin.S, lin.Sigma
        coef = {v: {"w": Wf[v], "sigma": Rf[v] @ S} for v in FULLY_ACTUATED}
        coef["eta"] = {"w": S.T @ Wf["tau"], "sigma": S.T @ Rf["tau"] @ S - Sg}
        coef["q"] = {"w": np.zeros((lin.nq, lin.nw)), "sigma": -S}
        return coef, log
    Kq = lin.Kq
    HX = _solve("K_q - R_tau^f", "(127), (130) H", Kq - Rf["tau"], _hstack(Wf["tau"], Kq), log)
    X, Y = HX[:, :lin.nw], HX[:, lin.nw:]                    # H W_tau^f, H K_q
    if model == "elastic":                                   # (127)-(128)
        coef = {v: {"w": Wf[v] + Rf[v] @ X, "q_r": Rf[v] @ Y} for v in FULLY_ACTUATED}
        coef["q"] = {"w": -X, "q_r": -Y}
        return coef, log
    if model != "soft_synergy":
        raise UnknownName("actuation model", model, MODELS)
    S, Ks, Sg = lin.S, lin.Ks, lin.Sigma
    T = S.T @ (Wf["tau"] + Rf["tau"] @ X)                    # (130)
    LT_LKs = _solve("K_sigma + Sigma - S^T R_tau^f H K_q S", "(130) L^-1", Ks + Sg - S.T @ Rf["tau"] @ Y @ S,
                    _hstack(T, Ks), log)
    LT, LKs = LT_LKs[:, :lin.nw], LT_LKs[:, lin.nw:]
    YS = Y @ S
    HZ = X + YS @ LT                                         # H (W_tau^f + K_q S L T)
    V = YS @ LKs                                             # H K_q S L K_sigma
    coef = {v: {"w": Wf[v] + Rf[v] @ HZ, "sigma_r": Rf[v] @ V} for v in FULLY_ACTUATED}       # (131), (132)
    coef["q"] = {"w": -HZ, "sigma_r": -V}
    coef["q_r"] = {"w": -S @ LT, "sigma_r": -S @ LKs}
    coef["sigma"] = {"w": -LT, "sigma_r": -LKs}
    coef["eta"] = {k: S.T @ coef["tau"][k] + Sg @ coef["sigma"][k] for k in ("w", "sigma_r")}  # (31)
    return coef, log


def closed_form_stiffness(lin: Linearization, model: str) -> np.ndarray:
    """``K_g = dw/du`` with the hand input of ``model`` held (its default: ``q``, ``q_r``, ``σ_r``,
    ``σ``), from the equations directly (§4.4), without the swapped FGM.

    With ``f = K_c (J q - G_t^T u)`` (25, 19, 14), ``w = -G f`` (8) and ``τ = J^T f + U u + Q q``
    (23): rigid and eigengrasp (``q = S σ = 0``, 62) give ``K_g = G K_c G_t^T``; with joint springs
    ``τ = -K_q q`` (27, ``q_r = 0``), ``H_e q = (J^T K_c G_t^T - U) u`` with
    ``H_e = K_q + Q + J^T K_c J``; soft synergies add ``q_r = S σ`` (29) and
    ``(K_σ + Σ + S^T K_q S) σ = S^T K_q q`` (31, 32, ``σ_r = 0``), one solve of size ``nq + ns``.
    Then ``K_g = G K_c G_t^T - G K_c J (dq/du)``. Raises ``numpy.linalg.LinAlgError`` when that
    solve is singular (the caller falls back to the swapped FGM).
    """
    G, Gt, J, Kc = lin.G, lin.Gt, lin.J, lin.Kc
    KcGtT = Kc @ Gt.T
    M = G @ KcGtT                                            # G K_c G_t^T
    if model in ("rigid", "eigengrasp"):
        return M
    JtKc = J.T @ Kc
    He = lin.Kq + lin.Q + JtKc @ J
    rhs = JtKc @ Gt.T - lin.U                                # nq x nw
    if model == "elastic":
        dq = np.linalg.solve(He, rhs)
    elif model == "soft_synergy":
        S, Kq = lin.S, lin.Kq
        KqS = Kq @ S
        nq, ns = S.shape
        big = np.empty((nq + ns, nq + ns))
        big[:nq, :nq], big[:nq, nq:] = He, -KqS
        big[nq:, :nq], big[nq:, nq:] = -KqS.T, lin.Ks + lin.Sigma + S.T @ KqS
        b = np.zeros((nq + ns, rhs.shape[1]))
        b[:nq] = rhs
        dq = np.linalg.solve(big, b)[:nq]
    else:
        raise UnknownName("actuation model", model, MODELS)
    total = float(np.add.reduce(dq, axis=None))       # NaN and inf propagate into the sum
    if total - total != 0.0:
        raise np.linalg.LinAlgError("singular")
    return M - (G @ Kc @ J) @ dq
