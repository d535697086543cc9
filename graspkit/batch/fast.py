"""The vectorised fast path of ``graspkit batch``: many candidate synergy matrices on one grasp at once.

(The other parts of the batch: :mod:`~graspkit.batch.reference` (full path), :mod:`~graspkit.batch.candidates`,
:mod:`~graspkit.batch.require`, :mod:`~graspkit.batch.engine`.)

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
zero, decided exactly as :mod:`graspkit.analysis.subspaces` does (Curtis–Reid scaling of the unit groups of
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

Decisions (:func:`_closure_decisions`): from Gram eigenvalues where every value is kept clearly and
accurately, else by the SVD. The closure ``(f, w)`` (on the Allegro tripod the one that most often
sets the row's margin) is decided first; each further closure only where one Cholesky factorisation
of its shifted Gram does not prove it full rank with a margin above the row's margin so far (then
it changes neither a dimension nor the row's minimum margin).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..core.closed_form import fully_actuated_blocks
from ..core.fgm import FULLY_ACTUATED, build_fgm
from ..core.linearization import Linearization, expand_stiffness
from ..core.rank import DEFAULT_RTOL, NEAR_FACTOR, decide_ranks
from ..exceptions import BlockShapeError, RankError

__all__ = ["COLUMNS", "DIM_COLUMNS", "FRICTION_COLUMNS", "BatchPrecomputation", "precompute", "evaluate_fast"]

#: Integer dimension columns, in output order.
DIM_COLUMNS: tuple[str, ...] = ("rank_S", "internal_forces", "pure_squeeze", "kinematic", "spurious_squeeze",
                                "redundant", "internal_other", "external", "external_structural")
#: Numeric result columns (one value per row), in output order (``candidate``, ``name``, ``grasp``
#: come first, ``pass`` last).
RESULT_COLUMNS: tuple[str, ...] = DIM_COLUMNS + ("margin", "near", "df_norm", "du_norm")
#: Columns added by ``graspkit batch --mu`` (a friction template on the grasp): the smallest common
#: friction coefficient and the best friction margin [N] of each candidate
#: (graspkit.analysis.forces.mu_star / optimal_command; inf when unbounded, nan when none).
FRICTION_COLUMNS: tuple[str, ...] = ("mu_star", "friction_margin")
COLUMNS: tuple[str, ...] = ("candidate", "grasp") + RESULT_COLUMNS + ("pass",)
#: Names a ``--require`` expression may use.
REQUIRE_NAMES: tuple[str, ...] = ("candidate",) + RESULT_COLUMNS

#: Default number of candidates evaluated together by the fast path: large enough that the per-call
#: overhead is spread thin, small enough that a chunk's (N x rows x k) temporaries stay in cache
#: (on the 2-core test machine chunks of 1000 ran 15-40% faster than 5000, one or two threads).
DEFAULT_CHUNK: int = 1000


# ================================================================================================
# Batched linear-algebra helpers
# ================================================================================================

def _transpose(X: np.ndarray) -> np.ndarray:
    return np.swapaxes(X, -1, -2)


def _lmul(A: np.ndarray, X: np.ndarray) -> np.ndarray:
    """``A @ X[n]`` for every n, for a fixed ``A`` (m x p) and ``X`` (N x p x k), as one GEMM."""
    N, p, k = X.shape
    if A.shape[0] == 0 or N == 0:
        return np.zeros((N, A.shape[0], k))
    Y = A @ np.ascontiguousarray(np.moveaxis(X, 0, 1)).reshape(p, N * k)
    return np.moveaxis(Y.reshape(A.shape[0], N, k), 0, 1)


def _rows(idx: np.ndarray):
    """``idx`` (increasing row indices) as a slice when it is a contiguous range (a view, not a copy)."""
    if len(idx) and idx[-1] - idx[0] + 1 == len(idx):
        return slice(int(idx[0]), int(idx[-1]) + 1)
    return idx


def _decide(s: np.ndarray, thr: np.ndarray | float) -> tuple[np.ndarray, np.ndarray]:
    """``(rank, margin)`` per row of ``s``: :func:`graspkit.core.rank.decide_ranks`."""
    return decide_ranks(s, thr)[:2]


def _svals(M: np.ndarray) -> np.ndarray:
    if M.shape[1] == 0 or M.shape[2] == 0:
        return np.zeros((M.shape[0], 0))
    return np.linalg.svd(M, compute_uv=False)


# ================================================================================================
# Per-grasp precomputation (everything that does not depend on S)
# ================================================================================================

#: Variables of the rigid canonical form (121)-(124), plus q (W_q^f = 0, R_q^f = -I).
_RIGID = FULLY_ACTUATED + ("q",)        # the blocks of the rigid canonical form, with q


@dataclass
class BatchPrecomputation:
    """What the fast path keeps per grasp (independent of the candidate synergies).

    Attributes:
        name: label; nq, nw, ns: sizes; Ks, Sigma: synergy stiffness and Σ used
            for every candidate (ns x ns).
        Wr, Rr: rigid canonical-form blocks ``W_v^f``, ``R_v^f`` (v in f, τ, u, C_h, C_o; q with
            ``W_q^f = 0``, ``R_q^f = -I``); H: ``(K_q - R_τ^f)^{-1}``; HW: ``H W_τ^f``;
            MT: ``(I + R_τ^f H) W_τ^f``; Kq: ``K_q``; RtH: ``R_τ^f H``.
        groups: ``(variable, row indices in the variable)`` of every column unit group of the FGM
            (:func:`graspkit.core.scaling.scaling_groups`), in order; gamma0, gamma0_zero, gamma_b:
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
    friction: object = None       # a ForceModel template (batch --mu): mu_star, friction_margin columns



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

    Ks = expand_stiffness("synergy stiffness", derive(lin.Ks, np.eye(ns)) if Ks is None else Ks, ns, "synergies")
    if Sigma is None:
        Sigma = derive(lin.Sigma, np.zeros((ns, ns)))
    Sigma = np.asarray(Sigma, dtype=float)
    Sigma = Sigma * np.eye(ns) if Sigma.ndim == 0 else Sigma           # Σ: symmetric, not necessarily definite
    if Sigma.shape != (ns, ns):
        raise BlockShapeError(f"Sigma must be {ns}x{ns}, got {Sigma.shape}")
    return Ks, Sigma


def _scale_model(system) -> tuple:
    """Curtis–Reid log scales of ``system``'s column groups as ``gamma0 + b log|S|_2`` (and for S = 0).

    Only the blocks ``-S^T`` (row group of (31), columns τ) and ``-S`` (row group of (29), columns
    σ) depend on S; both have norm ``|S|_2``. The least-squares solution is linear in the log norms.
    """
    from ..core.scaling import block_entries, curtis_reid_operator, scaling_groups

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

    def design(ents):          # the γ rows of the Curtis–Reid map of these blocks
        return curtis_reid_operator([(h, g) for h, g, _ in ents], H, G)[H:]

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
               rtol: float = DEFAULT_RTOL) -> BatchPrecomputation:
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
    return BatchPrecomputation(name, nq, nw, ns, Ks, Sigma, Wr, Rr, H, HW, MT, RtH, lin.Kq,
                    groups, gamma0, gamma0_zero, gamma_b, np.array(Gg), np.array(Gi, dtype=int), rtol)


# ================================================================================================
# Fast path
# ================================================================================================

def _norm2(B: np.ndarray) -> np.ndarray:
    """Spectral norm of each matrix of the stack ``B`` (N x r x k), from the smaller Gram (its
    largest eigenvalue :func:`_gram_lmax`, to a few ulps)."""
    if B.shape[1] == 0 or B.shape[2] == 0:
        return np.zeros(B.shape[0])
    Gm = B @ _transpose(B) if B.shape[1] <= B.shape[2] else _transpose(B) @ B
    return np.sqrt(np.maximum(_gram_lmax(Gm), 0.0))


def _gram_lmax(Gm: np.ndarray) -> np.ndarray:
    """Largest eigenvalue of each symmetric positive semi-definite matrix of the stack ``Gm``
    (N x p x p); for ``p <= 3`` vectorised over N without a LAPACK call per matrix.

    * ``p <= 2``: closed form; ``p = 3``: the trigonometric formula ``λ = q + 2 p' cos(φ)`` with
      ``q = tr/3``, ``p'^2 = |Gm - q I|_F^2 / 6``, ``cos 3φ = det((Gm - q I)/p') / 2`` (LAPACK's
      ``dsyevd`` on the candidates whose two largest eigenvalues nearly coincide, where the formula
      loses digits);
    * ``p > 3``: ``dsyevd``.
    """
    N, p = Gm.shape[0], Gm.shape[1]
    if p == 1:
        return Gm[:, 0, 0].copy()
    if p == 2:
        a, b, c = Gm[:, 0, 0], Gm[:, 0, 1], Gm[:, 1, 1]
        return 0.5 * (a + c) + np.hypot(0.5 * (a - c), b)
    if N == 0:
        return np.zeros(0)
    if p == 3:
        a, b, c = Gm[:, 0, 0], Gm[:, 1, 1], Gm[:, 2, 2]
        x, y, z = Gm[:, 0, 1], Gm[:, 0, 2], Gm[:, 1, 2]
        q = (a + b + c) / 3.0
        a, b, c = a - q, b - q, c - q
        off = x * x + y * y + z * z
        pp = np.sqrt((a * a + b * b + c * c + 2.0 * off) / 6.0)
        with np.errstate(divide="ignore", invalid="ignore"):
            inv = np.where(pp > 0, 1.0 / pp, 0.0)
            a, b, c, x, y, z = a * inv, b * inv, c * inv, x * inv, y * inv, z * inv
            r = 0.5 * (a * (b * c - z * z) - x * (x * c - z * y) + y * (x * z - b * y))
        r = np.clip(r, -1.0, 1.0)
        lam = q + 2.0 * pp * np.cos(np.arccos(r) / 3.0)
        bad = r < -1.0 + 1e-6                                   # λ1 ~ λ2: cos(φ) is ill-conditioned in r
        if bad.any():
            lam[bad] = np.linalg.eigvalsh(Gm[bad])[:, -1]
        return lam
    return np.linalg.eigvalsh(Gm)[:, -1]


def _posdef(A: np.ndarray) -> np.ndarray:
    """Whether each symmetric matrix of the stack ``A`` (N x p x p) is positive definite in floating
    point: LAPACK's ``dpotrf`` (Cholesky, no pivoting) succeeds on it. Success means ``A + E`` is
    positive definite for a backward error ``|E|_2 <= c p^2 eps max_i A_ii``.

    numpy's batched Cholesky raises on the first failure; its gufunc returns NaN for the failed
    matrices of the stack instead (``invalid`` ignored), which is what is read here."""
    if A.shape[0] == 0 or A.shape[1] == 0:
        return np.ones(A.shape[0], dtype=bool)
    with np.errstate(invalid="ignore", over="ignore", divide="ignore", under="ignore"):
        L = _cholesky_lo(np.ascontiguousarray(A, dtype=float), signature="d->d")
    return np.isfinite(L).all(axis=(1, 2))


try:                                                  # the gufunc behind np.linalg.cholesky
    from numpy.linalg._umath_linalg import cholesky_lo as _cholesky_lo
except ImportError:                                   # pragma: no cover - another numpy layout
    def _cholesky_lo(A, signature=None):
        out = np.empty_like(A)
        for n, a in enumerate(A):
            try:
                out[n] = np.linalg.cholesky(a)
            except np.linalg.LinAlgError:
                out[n] = np.nan
        return out


def _svals_tall(S: np.ndarray) -> np.ndarray:
    """Singular values (descending) of each matrix of the stack ``S`` (N x n x p, n >= p): in closed
    form for p <= 2 (``p = 2``: Gram–Schmidt ``S = Q [[r11, r12], [0, r22]]``, then LAPACK's
    ``dlas2`` formulas for the 2 x 2 triangle; errors of order ``eps |S|``, as the SVD's), else SVD."""
    N, n, p = S.shape
    if p == 0 or n < p:
        return _svals(S)
    if p == 1:
        return np.sqrt((S[:, :, 0] ** 2).sum(axis=1))[:, None]
    if p > 2:
        return _svals(S)
    s1, s2 = S[:, :, 0], S[:, :, 1]
    f = np.sqrt((s1 ** 2).sum(axis=1))                        # r11
    with np.errstate(divide="ignore", invalid="ignore"):
        q1 = s1 / np.where(f > 0, f, 1.0)[:, None]
        g = (q1 * s2).sum(axis=1)                             # r12
        h = np.sqrt(((s2 - g[:, None] * q1) ** 2).sum(axis=1))  # r22
        h = np.where(f > 0, h, 0.0)
        g = np.where(f > 0, g, np.sqrt((s2 ** 2).sum(axis=1)))
        fa, ga, ha = np.abs(f), np.abs(g), np.abs(h)
        mn, mx = np.minimum(fa, ha), np.maximum(fa, ha)
        # dlas2: singular values of [[f, g], [0, h]]
        big = np.maximum(mx, ga)
        small = np.minimum(mx, ga)
        z_max = np.where(big > 0, big * np.sqrt(1.0 + (small / np.where(big > 0, big, 1.0)) ** 2), 0.0)
        safe_mx = np.where(mx > 0, mx, 1.0)
        as_, at = 1.0 + mn / safe_mx, (mx - mn) / safe_mx
        au = (ga / safe_mx) ** 2
        c1 = 2.0 / (np.sqrt(as_ * as_ + au) + np.sqrt(at * at + au))
        safe_ga = np.where(ga > 0, ga, 1.0)
        au2 = mx / safe_ga
        c2 = 1.0 / (np.sqrt(1.0 + (as_ * au2) ** 2) + np.sqrt(1.0 + (at * au2) ** 2))
        smin = np.where(mn == 0, 0.0, np.where(ga < mx, mn * c1, np.where(au2 == 0, mn * mx / safe_ga, 2.0 * mn * c2 * au2)))
        smax = np.where(mn == 0, z_max, np.where(ga < mx, mx / c1, np.where(au2 == 0, ga, ga / (2.0 * c2))))
    return np.stack([smax, smin], axis=1)


#: A closure decided from Gram eigenvalues is kept when its smallest eigenvalue clears the threshold
#: by this relative factor and its estimated rounding error by ``_GRAM_TRUST`` (relative error of
#: the singular value then below ~1e-7); other candidates are decided by the SVD.
_GRAM_CLEAR = 1e-6
_GRAM_TRUST = 1e7


def _closure_decisions(Bz: np.ndarray, rtol: float, floor: np.ndarray | None = None
                       ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(rank, margin, full)`` of the stacked normalised blocks ``Bz`` (N x m x k) per candidate,
    as ``_decide(_svals(Bz), rtol)``.

    From the eigenvalues of the smaller Gram where every singular value is kept clearly and
    accurately (``full``: rank ``min(m, k)``, no dropped value, margin ``s_min / rtol``); the SVD on
    the other candidates (any value near the tolerance, dropped or too small to be read from a
    Gram: the dimensions are then exactly the SVD's).

    ``floor`` (per candidate, optional): a margin the caller already has for the candidate's row.
    Where a Cholesky factorisation of ``Gm - t I`` succeeds with ``t = max(rtol^2 (1 + c),
    trust err, (floor rtol)^2)`` (the same clear-and-accurate conditions, with the trace bounding
    the largest eigenvalue), the smallest eigenvalue exceeds ``t`` up to the factorisation's
    backward error ``O(p^2 eps tr) <= 1e-7 t``: the decision is ``full`` and its margin is at
    least ``floor``; it is returned as ``inf`` (``min(floor, margin)`` is unchanged to ~1e-8) and
    no eigenvalue is computed for that candidate."""
    N, m, k = Bz.shape
    rank = np.zeros(N, dtype=np.int64)
    margin = np.full(N, np.inf)
    full = np.zeros(N, dtype=bool)
    if N == 0 or m == 0 or k == 0:          # no singular value: rank 0, margin inf
        full[:] = k == 0                     # (full column rank only when there is no column)
        return rank, margin, full
    Gm = _transpose(Bz) @ Bz if m >= k else Bz @ _transpose(Bz)
    todo = np.arange(N)
    if floor is not None:
        err = 20.0 * (m + k) * np.finfo(float).eps * np.trace(Gm, axis1=1, axis2=2)
        with np.errstate(over="ignore", invalid="ignore"):
            t = np.maximum(np.maximum(rtol * rtol * (1.0 + _GRAM_CLEAR), _GRAM_TRUST * err), (floor * rtol) ** 2)
        p = Gm.shape[1]
        shifted = Gm.copy()
        shifted[:, np.arange(p), np.arange(p)] -= t[:, None]
        cert = np.isfinite(t) & _posdef(shifted)
        rank[cert] = min(m, k)
        full[cert] = True
        todo = np.nonzero(~cert)[0]
        if todo.size == 0:
            return rank, margin, full
        Gm = Gm[todo]
    lam = np.linalg.eigvalsh(Gm)
    lmin, lmax = lam[:, 0], lam[:, -1]
    err = 20.0 * (m + k) * np.finfo(float).eps * np.maximum(lmax, 0.0)
    ok = (lmin > rtol * rtol * (1.0 + _GRAM_CLEAR)) & (lmin > _GRAM_TRUST * err)
    idx = todo[ok]
    full[idx] = True
    rank[idx] = min(m, k)
    margin[idx] = np.sqrt(lmin[ok]) / rtol
    rest = todo[~ok]
    if rest.size:
        r, mg = _decide(_svals(Bz[rest]), rtol)
        rank[rest], margin[rest] = r, mg
    return rank, margin, full


#: The closures of the decomposition (zero sets), as in subspaces._decompose_svd (the actuation
#: level of the soft-synergy model is subspaces.ACTUATION_LEVEL["soft_synergy"] = (eta, sigma_r)).
_CLOSURES = (("w",), ("u", "w"), ("f", "w"), ("f", "u", "w"), ("f", "u", "q", "w"),
             ("eta", "sigma_r"), ("eta", "w", "sigma_r"))
#: The variables whose normalised blocks the closures stack.
_CLOSURE_VARS = frozenset(v for z in _CLOSURES for v in z)


def evaluate_fast(pre: BatchPrecomputation, S: np.ndarray) -> dict:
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
                for c in result_columns(pre)}
    St = _transpose(S)
    # --- rank of S (own scale) and the group scales d_g = exp(gamma0 + b log|S|_2) -----------------
    sS = _svals_tall(S)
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

    # M_v = -([W_v, 0] + R_v [HX, Y]) for v = f, u (one GEMM)
    nf = pre.Rr["f"].shape[0]
    Mfu = -_lmul(np.vstack([pre.Rr["f"], pre.Rr["u"]]), Zb)
    Mfu[:, :nf, :nw] -= pre.Wr["f"]
    Mfu[:, nf:, :nw] -= pre.Wr["u"]
    eye_sr = np.hstack([np.zeros((ns, nw)), np.eye(ns)])
    M = {"f": Mfu[:, :nf], "u": Mfu[:, nf:], "q": Zb,
         "eta": _lmul(Ks, eye_sr[None] - Msig), "q_r": S @ Msig, "sigma": Msig}
    # M_w = [I, 0] and M_sigma_r = [0, I]: their row i is the unit vector of column first + i
    unit_col = {"w": 0, "sigma_r": nw}
    # --- Gram of the scaled solution basis D M and its Cholesky factor ----------------------------
    nG = pre.G_groups.shape[-1]
    Grig = ((d[:, pre.G_index] ** 2) @ pre.G_groups.reshape(len(pre.G_index), -1)).reshape(N, nG, nG)   # one GEMM
    Kg = _transpose(Z) @ (Grig @ Z)
    for g, (v, idx) in enumerate(pre.groups):
        if v in unit_col:                                         # (E^T E: the unit columns' diagonal)
            c = unit_col[v] + idx
            Kg[:, c, c] += (d[:, g] ** 2)[:, None]
        elif v in M and v not in _RIGID:
            Mg = M[v][:, _rows(idx)]
            Kg += (d[:, g] ** 2)[:, None, None] * (_transpose(Mg) @ Mg)
    Lk = np.linalg.cholesky(Kg)
    Rinv_T = np.ascontiguousarray(_transpose(np.linalg.inv(Lk)))       # so that (D M) Rinv_T is orthonormal
    # --- normalised group blocks of Γ̃ and the closures (as subspaces.ScaledNullSpace) -----------
    # (the rows of every closure variable's groups through one batched GEMM with Rinv_T; the rows
    # of the unit blocks w, sigma_r are rows of Rinv_T)
    cg = [(g, v, idx) for g, (v, idx) in enumerate(pre.groups) if v in _CLOSURE_VARS]
    cg.sort(key=lambda e: e[1] in unit_col)                       # (stable: the unit blocks last)
    top = [M[v][:, _rows(idx)] for _, v, idx in cg if v not in unit_col]
    Ball = np.concatenate([np.concatenate(top, axis=1) @ Rinv_T]
                          + [Rinv_T[:, _rows(unit_col[v] + idx)] for _, v, idx in cg if v in unit_col], axis=1)
    rows_of: dict = {}
    start = 0
    for g, v, idx in cg:
        B = Ball[:, start:start + len(idx)]                     # a view: scaled in place
        B *= d[:, g][:, None, None]
        nrm = _norm2(B)
        B /= np.where(nrm > rtol, nrm, 1.0)[:, None, None]
        rows_of.setdefault(v, []).extend(range(start, start + len(idx)))
        start += len(idx)

    def stack(names):
        r = [i for n in names for i in rows_of[n]]
        return Ball[:, r[0]:r[-1] + 1] if r == list(range(r[0], r[-1] + 1)) else Ball[:, r]

    floor = marg_S.copy()                                         # the row margin so far

    def closure(names, todo=None, exact=False):
        """(d(Z), margin, full column rank) of the closure of ``names``; only the candidates in
        ``todo`` are decided, the others get d = 0, margin inf (their closure has full column
        rank: see below). Unless ``exact``, a candidate whose closure clears the row's margin so
        far gets margin inf (_closure_decisions' ``floor``: the row's minimum is unchanged)."""
        Bz = stack(names)
        if todo is None:
            r, mg, full = _closure_decisions(Bz, rtol, None if exact else floor)
            dz, full = k - r, full & (Bz.shape[1] >= k)
        else:
            dz, mg, full = np.zeros(N, dtype=np.int64), np.full(N, np.inf), np.ones(N, dtype=bool)
            idx = np.nonzero(todo)[0]
            if idx.size:
                r, m_, f_ = _closure_decisions(Bz[idx], rtol, None if exact else floor[idx])
                dz[idx], mg[idx], full[idx] = k - r, m_, f_ & (Bz.shape[1] >= k)
        np.minimum(floor, mg, out=floor)
        return dz, mg, full

    # A closure stacks more rows than any closure it contains (its zero set is larger): its
    # singular values are at least theirs (interlacing). Where a contained closure has full column
    # rank (every one of its k values kept), the larger one has too, with a margin at least as
    # large: d = 0, and it cannot lower the row's margin; only the other candidates decide it.
    # The closure that most often gives the row's margin (on the Allegro tripod) is decided exactly
    # first; the others then only where they do not clear the margin so far.
    cwf = closure(("f", "w"), exact=True)
    ca, cw, cwu, caw = (closure(z) for z in (("eta", "sigma_r"), ("w",), ("u", "w"), ("eta", "w", "sigma_r")))
    cwuf = closure(("f", "u", "w"), ~(cwu[2] | cwf[2]))
    cwufq = closure(("f", "u", "q", "w"), ~(cwu[2] | cwf[2] | cwuf[2]))
    out = {"rank_S": rank_S,
           "internal_forces": cw[0] - cwf[0],
           "pure_squeeze": cwu[0] - cwuf[0],
           "kinematic": cwf[0] - cwuf[0],
           "spurious_squeeze": np.maximum(cw[0] - cwu[0] - cwf[0] + cwuf[0], 0),
           "redundant": cwuf[0] - cwufq[0],
           "internal_other": cwufq[0],
           "external": k - cw[0],
           "external_structural": ca[0] - caw[0]}
    margin = floor                         # = min(marg_S, the closures' margins)
    out["margin"] = margin
    out["near"] = margin < NEAR_FACTOR
    Y = Zb[:, :, nw:]
    out["df_norm"] = np.sqrt((_lmul(pre.Rr["f"], Y) ** 2).sum(axis=(1, 2)))
    out["du_norm"] = np.sqrt((_lmul(pre.Rr["u"], Y) ** 2).sum(axis=(1, 2)))
    if pre.friction is not None:
        out.update(friction_columns(pre.friction, M["f"], nw))
    return {c: np.asarray(out[c]) for c in result_columns(pre)}


def result_columns(pre: BatchPrecomputation) -> tuple[str, ...]:
    """:data:`RESULT_COLUMNS`, plus :data:`FRICTION_COLUMNS` when the grasp has a friction template."""
    return RESULT_COLUMNS + (FRICTION_COLUMNS if pre.friction is not None else ())


def friction_columns(template, Mf: np.ndarray, nw: int) -> dict:
    """``mu_star`` and ``friction_margin`` per candidate: the force model of ``template``
    (:class:`graspkit.analysis.forces.ForceModel`: preload, cones, limits, disturbances) with the
    candidate's ``W_f = -M_f[:, :nw]`` and ``R_f = -M_f[:, nw:]`` (``df = M_f (dw, dσ_r)``)."""
    from ..analysis.forces import UNBOUNDED, ForceModel, mu_star, optimal_command

    mus, margins = np.full(len(Mf), np.nan), np.full(len(Mf), np.nan)
    for i, M in enumerate(Mf):
        fm = ForceModel(template.f_bar, -M[:, :nw], -M[:, nw:], template.cones, template.command, template.fmin,
                        template.fmax, template.disturbances)
        ms = mu_star(fm)
        opt = optimal_command(fm)
        mus[i] = np.nan if ms.value is None else ms.value
        margins[i] = np.inf if opt.status == UNBOUNDED else (np.nan if opt.margin is None else opt.margin)
    return {"mu_star": mus, "friction_margin": margins}


