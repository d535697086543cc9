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
default inputs and checks it against ``A_d^{-1} A_i`` in the tests. :func:`closed_form` writes each
block straight into its place in ``C`` (the coefficients are views of it) with the operands of the
formulas as written, so the bits are those of separate products; the grasp stiffness
(:func:`closed_form_stiffness`) reuses the products it shares with (123)–(124).
"""

from __future__ import annotations

import math

import numpy as np

from ..exceptions import RankError, UnknownName
from . import lapack
from .fgm import FULLY_ACTUATED, MODEL_VARIABLES, MODELS, SYNERGY_MODELS
from .linearization import Linearization
from .memo import remember

#: Condition number above which an inverted block is reported as (numerically) singular.
SINGULAR_COND = 1e12

#: Key of ``BlockSystem.derived`` under which :func:`graspkit.core.solve.canonical_form` keeps the
#: products of :func:`fully_actuated_blocks` that :func:`closed_form_stiffness` reuses (they depend on
#: ``A`` only).
CLOSED_FORM_PRODUCTS = "core.closed_form.products"


class BlockInverse:
    """One small matrix ``K`` inverted by the closed form, with its condition number
    ``condition = s_max / s_min`` (2-norm, from the SVD of ``K``).

    ``bound``: an upper bound of the condition number, ``2 |K|_F |K^{-1}|_F`` from the inverse the
    solve gave (``cond_2 <= |K|_F |K^{-1}|_F``; the factor 2 covers the rounding of the computed
    inverse), or None. When a bound is known, the SVD is made only when the condition number is
    read, or when the bound does not settle a threshold (:meth:`exceeds`)."""

    __slots__ = ("name", "equation", "bound", "_matrix", "_condition")

    def __init__(self, name: str, equation: str, condition: float | None = None, *,
                 matrix: np.ndarray | None = None, bound: float | None = None):
        self.name, self.equation, self.bound = name, equation, bound
        self._matrix, self._condition = matrix, condition

    @property
    def condition(self) -> float:
        if self._condition is None:
            self._condition, self._matrix = _condition_number(self._matrix), None
        return self._condition

    def exceeds(self, limit: float) -> bool:
        """``condition > limit``, without the SVD when the bound is at most ``limit``."""
        if self._condition is None and self.bound is not None and self.bound <= limit:
            return False
        return self.condition > limit

    def __repr__(self) -> str:
        return f"BlockInverse(name={self.name!r}, equation={self.equation!r}, condition={self.condition!r})"


def _condition_number(K: np.ndarray) -> float:
    s = lapack.singular_values(K)
    return float(s[0] / s[-1]) if s[-1] > 0 else np.inf


def _frobenius(a: np.ndarray) -> float:
    v = a.ravel()
    return math.sqrt(v.dot(v))


def _solve(name: str, equation: str, K: np.ndarray, B: np.ndarray, log: list, inverse=None) -> np.ndarray:
    """``K^{-1} B`` by LU, after checking that ``K`` (a named block) is not singular
    (condition number at most :data:`SINGULAR_COND`, else :class:`RankError`).

    ``inverse``: a function of the solution giving ``K^{-1}`` (when ``B`` holds an invertible
    matrix), or None. With it the LU solve comes first and bounds the condition number
    (:class:`BlockInverse`); the SVD decides only when the bound exceeds :data:`SINGULAR_COND`.
    Both ways give the same decision, the same solution (numpy's LU) and the same condition number."""
    if inverse is None:
        cond = _condition_number(K)
        block = BlockInverse(name, equation, cond)
    else:
        X = lapack.solve_quiet(K, B)                          # exactly singular: NaN, no warning
        bound = 2.0 * _frobenius(K) * _frobenius(inverse(X))  # NaN if X is not finite
        block = BlockInverse(name, equation, matrix=K, bound=bound)
        if bound <= SINGULAR_COND:
            log.append(block)
            return X
        cond = block.condition
    log.append(block)
    if not np.isfinite(cond) or cond > SINGULAR_COND:
        raise RankError(f"{name} {equation} is singular (condition number {cond:.3g}): the inputs do not determine the system")
    return lapack.solve_nonsingular(K, B)


def _diagonal(K: np.ndarray) -> np.ndarray | None:
    """The diagonal of ``K`` if ``K`` is diagonal with no zero on it, else None."""
    d = K.diagonal()
    return d if np.count_nonzero(K) == np.count_nonzero(d) == d.size else None


def _hstack(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``np.hstack([a, b])`` of two 2-D float arrays with the same rows."""
    out = np.empty((a.shape[0], a.shape[1] + b.shape[1]))
    out[:, :a.shape[1]], out[:, a.shape[1]:] = a, b
    return out


def fully_actuated_blocks(lin: Linearization, log: list | None = None,
                          products: dict | None = None) -> tuple[dict, dict]:
    """``(W^f, R^f)``: the fully actuated canonical form (123)–(124), variables f, tau, u, C_h, C_o.

    ``products``: a dict that receives the products :func:`closed_form_stiffness` needs too
    (``K_c G_t^T``, ``G K_c G_t^T``, ``G K_c``, ``J^T K_c``, ``J^T K_c J``), computed here with
    the same operands, so that both get the same bits."""
    log = [] if log is None else log
    G, Gt, J, Q, U, Kc = lin.G, lin.Gt, lin.J, lin.Q, lin.U, lin.Kc
    nw = lin.nw
    KcGtT = Kc @ Gt.T                                         # c x nw
    M = G @ KcGtT                                             # G K_c G_t^T
    GKc = G @ Kc
    Minv_G_Kc = _solve("G K_c G_t^T", "(123)", M, _hstack(_eye(nw), GKc), log, lambda X: X[:, :nw])
    Minv, N = Minv_G_Kc[:, :nw], Minv_G_Kc[:, nw:] @ J        # M^-1, M^-1 G K_c J
    JtKcGtT_U = J.T @ KcGtT - U
    GtN = Gt.T @ N
    JtKc = J.T @ Kc
    JtKcJ = JtKc @ J
    if products is not None:
        products.update(KcGtT=KcGtT, M=M, GKc=GKc, JtKc=JtKc, JtKcJ=JtKcJ)
    W = {"f": KcGtT @ Minv, "tau": JtKcGtT_U @ Minv, "u": -Minv,
         "C_h": np.zeros((lin.c, nw)), "C_o": -Gt.T @ Minv}                          # (123)
    R = {"f": Kc @ (GtN - J), "tau": -Q - JtKcJ + JtKcGtT_U @ N,
         "u": -N, "C_h": -J, "C_o": -GtN}                                             # (124)
    return W, R


def _eye(n: int) -> np.ndarray:
    """``np.eye(n)``, read-only and shared."""
    out = _EYES.get(n)
    if out is None:
        out = np.eye(n)
        out.setflags(write=False)
        remember(_EYES, n, out)
    return out


_EYES: dict = {}


def _layout(model: str, c: int, nq: int, nw: int, ns: int) -> tuple[dict, int, int, int]:
    """``(rows, n_rows, first, second)``: the rows of each dependent variable of ``model`` in ``C``
    (in the order of :data:`~graspkit.core.fgm.MODEL_VARIABLES`, as ``BlockSystem.dependent``),
    their number, and the columns of the first input (``w``) and of the hand input."""
    key = (model, c, nq, nw, ns)
    hit = _LAYOUTS.get(key)
    if hit is None:
        sizes = {"f": c, "tau": nq, "eta": ns, "u": nw, "C_h": c, "C_o": c, "q": nq, "q_r": nq,
                 "sigma": ns, "w": nw, "sigma_r": ns}
        rows, r = {}, 0
        for v in MODEL_VARIABLES[model]:
            if v not in MODELS[model]:
                rows[v] = slice(r, r + sizes[v])
                r += sizes[v]
        hit = remember(_LAYOUTS, key, (rows, r, sizes[MODELS[model][0]], sizes[MODELS[model][1]]))
    return hit


_LAYOUTS: dict = {}


def closed_form(lin: Linearization, model: str, products: dict | None = None) -> tuple[np.ndarray, dict, list]:
    """``(C, coef, log)``: the canonical form's ``C`` (dependent variables of ``model`` in the order
    of ``BlockSystem.dependent``, its default inputs' columns), ``coef[var][input]`` as views of
    ``C``, and the log of inverted blocks. Each block is computed with the operations (and
    operands) of the formulas above, written straight into its place in ``C``; ``products`` as in
    :func:`fully_actuated_blocks`."""
    if model not in MODELS:
        raise UnknownName("actuation model", model, MODELS)
    log: list = []
    Wf, Rf = fully_actuated_blocks(lin, log, products)
    nw = lin.nw
    rows, r, k, kx = _layout(model, lin.c, lin.nq, nw, lin.ns if model in SYNERGY_MODELS else 0)
    x = MODELS[model][1]
    C = np.empty((r, k + kx))
    w_of = {v: C[s, :k] for v, s in rows.items()}             # coef[v][w], coef[v][x]: views of C
    x_of = {v: C[s, k:] for v, s in rows.items()}
    if model == "rigid":
        for v in FULLY_ACTUATED:
            w_of[v][...], x_of[v][...] = Wf[v], Rf[v]
    elif model == "eigengrasp":                               # q = S sigma (62), eta = S^T tau + Sigma sigma (31)
        S, Sg = lin.S, lin.Sigma
        for v in FULLY_ACTUATED:
            w_of[v][...] = Wf[v]
            np.matmul(Rf[v], S, out=x_of[v])
        np.matmul(S.T, Wf["tau"], out=w_of["eta"])
        np.subtract(S.T @ Rf["tau"] @ S, Sg, out=x_of["eta"])
        w_of["q"][...] = 0.0
        np.negative(S, out=x_of["q"])
    else:
        Kq = lin.Kq
        kq = _diagonal(Kq)                                    # H^-1 = (H^-1 K_q) K_q^-1 for a diagonal K_q
        HX = _solve("K_q - R_tau^f", "(127), (130) H", Kq - Rf["tau"], _hstack(Wf["tau"], Kq), log,
                    None if kq is None else (lambda HX: HX[:, nw:] / kq[None, :]))
        X, Y = HX[:, :nw], HX[:, nw:]                         # H W_tau^f, H K_q
        if model == "elastic":                                # (127)-(128)
            for v in FULLY_ACTUATED:
                np.add(Wf[v], Rf[v] @ X, out=w_of[v])
                np.matmul(Rf[v], Y, out=x_of[v])
            np.negative(HX, out=C[rows["q"]])                 # [-X, -Y]
        else:                                                 # soft_synergy (130)-(132)
            S, Ks, Sg = lin.S, lin.Ks, lin.Sigma
            T = S.T @ (Wf["tau"] + Rf["tau"] @ X)             # (130)
            ks = _diagonal(Ks)                                # L = (L K_sigma) K_sigma^-1 for a diagonal K_sigma
            LT_LKs = _solve("K_sigma + Sigma - S^T R_tau^f H K_q S", "(130) L^-1", Ks + Sg - S.T @ Rf["tau"] @ Y @ S,
                            _hstack(T, Ks), log, None if ks is None else (lambda X: X[:, nw:] / ks[None, :]))
            LT, LKs = LT_LKs[:, :nw], LT_LKs[:, nw:]
            YS = Y @ S
            HZ = X + YS @ LT                                  # H (W_tau^f + K_q S L T)
            V = YS @ LKs                                      # H K_q S L K_sigma
            for v in FULLY_ACTUATED:                          # (131), (132)
                if v != "tau":
                    np.add(Wf[v], Rf[v] @ HZ, out=w_of[v])
                    np.matmul(Rf[v], V, out=x_of[v])
            # eta (31) from tau and sigma: products of contiguous operands (a view of C as the
            # operand of a product can change its last bits)
            tau_w, tau_x, sigma_w, sigma_x = Wf["tau"] + Rf["tau"] @ HZ, Rf["tau"] @ V, -LT, -LKs
            w_of["tau"][...], x_of["tau"][...], w_of["sigma"][...], x_of["sigma"][...] = tau_w, tau_x, sigma_w, sigma_x
            np.add(S.T @ tau_w, Sg @ sigma_w, out=w_of["eta"])
            np.add(S.T @ tau_x, Sg @ sigma_x, out=x_of["eta"])
            np.negative(HZ, out=w_of["q"])
            np.negative(V, out=x_of["q"])
            mS = -S
            np.matmul(mS, LT, out=w_of["q_r"])
            np.matmul(mS, LKs, out=x_of["q_r"])
    return C, {v: {"w": w_of[v], x: x_of[v]} for v in rows}, log


def closed_form_coefficients(lin: Linearization, model: str) -> tuple[dict, list]:
    """``coef[var][input]`` of ``model`` with its default inputs, and the log of inverted blocks
    (:func:`closed_form`'s, whose ``C`` holds them)."""
    _, coef, log = closed_form(lin, model)
    return coef, log


def closed_form_stiffness(lin: Linearization, model: str, products: dict | None = None) -> np.ndarray:
    """``K_g = dw/du`` with the hand input of ``model`` held (its default: ``q``, ``q_r``, ``σ_r``,
    ``σ``), from the equations directly (§4.4), without the swapped FGM.

    With ``f = K_c (J q - G_t^T u)`` (25, 19, 14), ``w = -G f`` (8) and ``τ = J^T f + U u + Q q``
    (23): rigid and eigengrasp (``q = S σ = 0``, 62) give ``K_g = G K_c G_t^T``; with joint springs
    ``τ = -K_q q`` (27, ``q_r = 0``), ``H_e q = (J^T K_c G_t^T - U) u`` with
    ``H_e = K_q + Q + J^T K_c J``; soft synergies add ``q_r = S σ`` (29) and
    ``(K_σ + Σ + S^T K_q S) σ = S^T K_q q`` (31, 32, ``σ_r = 0``), one solve of size ``nq + ns``.
    Then ``K_g = G K_c G_t^T - G K_c J (dq/du)``. Raises ``numpy.linalg.LinAlgError`` when that
    solve is singular (the caller falls back to the swapped FGM). ``products``: those
    :func:`fully_actuated_blocks` recorded for ``lin`` (the same bits as computing them here).
    """
    G, Gt, J, Kc = lin.G, lin.Gt, lin.J, lin.Kc
    p = products if products else {}
    KcGtT = p["KcGtT"] if p else Kc @ Gt.T
    M = p["M"] if p else G @ KcGtT                           # G K_c G_t^T
    if model in ("rigid", "eigengrasp"):
        return M
    JtKc = p["JtKc"] if p else J.T @ Kc
    JtKcJ = p["JtKcJ"] if p else JtKc @ J
    nq, nw = J.shape[1], G.shape[0]
    if model == "elastic":
        He = lin.Kq + lin.Q + JtKcJ                          # H_e, then the right-hand side (nq x nw)
        dq = lapack.solve_quiet(He, JtKc @ Gt.T - lin.U)
    elif model == "soft_synergy":
        S, Kq = lin.S, lin.Kq
        ns = S.shape[1]
        KqS = Kq @ S
        big = np.empty((nq + ns, nq + ns))                   # [[H_e, -K_q S], [-S^T K_q, K_s + Sigma + S^T K_q S]]
        He = np.add(lin.Kq, lin.Q, out=big[:nq, :nq])
        He += JtKcJ
        np.negative(KqS, out=big[:nq, nq:])
        big[nq:, :nq] = big[:nq, nq:].T
        Ls = np.add(lin.Ks, lin.Sigma, out=big[nq:, nq:])
        Ls += S.T @ KqS
        b = np.empty((nq + ns, nw))                          # [J^T K_c G_t^T - U; 0]
        np.matmul(JtKc, Gt.T, out=b[:nq])
        b[:nq] -= lin.U
        b[nq:] = 0.0
        dq = lapack.solve_quiet(big, b)[:nq]
    else:
        raise UnknownName("actuation model", model, MODELS)
    total = float(np.add.reduce(dq, axis=None))       # NaN (singular) and inf propagate into the sum
    if total - total != 0.0:
        raise np.linalg.LinAlgError("singular")
    return M - ((p["GKc"] if p else G @ Kc) @ J) @ dq
