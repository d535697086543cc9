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
  ``k x k`` matrices (``k = nw + ns``) and ``k``-column blocks change, evaluated for a whole chunk
  of candidates at once with numpy products and Cholesky factorisations over the candidate axis.
  Two fast evaluations, the first with the second as its fallback:

  - :func:`_evaluate_certified` (the generic candidates, no eigensolver): the solution set is
    parametrised by ``(w, σ)`` (:class:`_SigmaBasis`: every variable is ``F_v w + P_v S σ``, no
    solve per candidate); ``K = Σ_g d_g^2 M_g^T M_g = L L^T`` from precomputed ``F_g^T F_g`` and
    products with ``P S`` (the rigid and ``q_r`` part as ``S^T (Σ_g d_g^2 P_g^T P_g) S``); ``R = L^{-T}``
    by forward substitution (Cholesky and inverse over the candidate axis: :func:`_cholesky_soa`,
    :func:`_inv_lower_soa`); per block (f, u, w, and η with
    σ_r) its rows of ``D M R``, its group norms and the Grams of its normalised rows, which the
    closures sum. Extreme eigenvalues are Rayleigh quotients at the dominant vector of the Gram
    (or of its inverse ``L_G^{-T} L_G^{-1}``) raised to the power 128 by squarings, certified by
    the trace bound ``λ_max <= tr(G^128)^(1/128)`` to ``_CERT_EPS = 1e-7`` (LAPACK where it does not
    certify: the two extreme eigenvalues within ~10%). A candidate stays on this path when every
    decision is generic and clear: rank S = n_σ; (f, w) [exactly], (η, σ_r), (w), (u, w),
    (η, w, σ_r) [each only where one Cholesky of ``G - t I`` does not prove it above the row's
    margin so far] of full rank with the smallest value above ``rtol (1 + 5e-7)`` and read
    accurately from the Gram (else the stack's SVD); (f, u, w) and (f, u, q, w) then have full
    column rank (interlacing). The dimensions follow from the sizes; the margin is certified.
  - :func:`evaluate_fast_exact` (the former fast path) for every other candidate: near the
    tolerance, rank-deficient closures, other grasps' non-generic structure, a friction template.

Exact-path algebra (inputs ``x = (w, σ_r)``, ``k = nw + ns`` columns; ``dv = M_v x``):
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

Exact-path decisions (:func:`_closure_decisions`): from Gram eigenvalues where every value is kept
clearly and accurately, else by the SVD. The closure ``(f, w)`` (on the Allegro tripod the one
that most often sets the row's margin) is decided first; each further closure only where one
Cholesky factorisation of its shifted Gram does not prove it full rank with a margin above the
row's margin so far (then it changes neither a dimension nor the row's minimum margin).

Rows do not depend on the chunk they are evaluated in (every product is per candidate; a single
candidate is evaluated as a pair: numpy takes other kernels for one matrix).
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
#: (on the 2-core test machine chunks of 1000 ran 15-40% faster than 5000, one or two threads; the
#: certified path: 500 to 2000 within noise, 4000 and more 10-25% slower, 250 and fewer slower).
DEFAULT_CHUNK: int = 1000


#: Bytes of freed memory the C heap keeps at its top instead of returning them to the OS (glibc's
#: ``M_TOP_PAD``, set once per process by the first :func:`evaluate_fast`; set this to 0 before
#: to leave the allocator alone). A chunk's temporaries are ~15 MB, freed and allocated again on
#: every chunk; returned to the OS, they are faulted back in page by page: about 3,700 page faults
#: and 30% of the fast path's time per chunk of 1000 on the 2-core test machine.
HEAP_PAD: int = 64 << 20
_heap_padded = False


def _pad_heap() -> None:
    """Once per process, on glibc: ``mallopt(M_TOP_PAD, HEAP_PAD)`` (see :data:`HEAP_PAD`)."""
    global _heap_padded
    if _heap_padded:
        return
    _heap_padded = True
    import platform

    if HEAP_PAD > 0 and platform.system() == "Linux" and platform.libc_ver()[0] == "glibc":
        import ctypes

        try:
            ctypes.CDLL(None).mallopt(-2, min(int(HEAP_PAD), 1 << 30))   # M_TOP_PAD = -2 (malloc.h)
        except (OSError, AttributeError):                                # pragma: no cover
            pass


# ================================================================================================
# Batched linear-algebra helpers
# ================================================================================================

def _transpose(X: np.ndarray) -> np.ndarray:
    return np.swapaxes(X, -1, -2)


def _lmul(A: np.ndarray, X: np.ndarray) -> np.ndarray:
    """``A @ X[n]`` for every n, for a fixed ``A`` (m x p) and ``X`` (N x p x k): one product per
    candidate (a single GEMM over the ``N k`` columns is not faster here, and BLAS picks other
    kernels for few columns: a row would depend on its chunk in the last bits)."""
    N, p, k = X.shape
    if A.shape[0] == 0 or N == 0:
        return np.zeros((N, A.shape[0], k))
    return A @ X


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
        friction: a force-model template (``batch --mu``); basis: the :class:`_SigmaBasis` of the
            certified path (None: the exact path only).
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
    basis: object = None          # _SigmaBasis: the fixed blocks of the (w, sigma) parametrisation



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
                    groups, gamma0, gamma0_zero, gamma_b, np.array(Gg), np.array(Gi, dtype=int), rtol,
                    basis=_sigma_basis(Wr, Rr, HW, H @ lin.Kq, np.hstack([MT, RtH @ lin.Kq]), Ks, groups))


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


#: :func:`_svals_gram2` reads the smaller singular value of a two-column ``S`` from its Gram only
#: where ``s_min / s_max`` exceeds this (relative error then below ``~eps / ratio^2 = 2e-8``).
_GRAM2_RATIO = 1e-4


def _svals_gram2(G: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(s_max, s_min, accurate)`` of two-column matrices from their Grams ``G = S^T S`` (N x 2 x 2):
    ``λ_max = (a + c)/2 + hypot((a - c)/2, b)``, ``λ_min = (a c - b^2) / λ_max``; the absolute error
    of ``λ_min`` is a few ``eps λ_max``, so ``s_min`` is relatively accurate to ``~eps (s_max /
    s_min)^2``: ``accurate`` where ``s_min / s_max > _GRAM2_RATIO`` (the others: the SVD's path)."""
    a, b, c = G[:, 0, 0], G[:, 0, 1], G[:, 1, 1]
    with np.errstate(divide="ignore", invalid="ignore"):
        lmax = 0.5 * (a + c) + np.hypot(0.5 * (a - c), b)
        lmin = (a * c - b * b) / lmax
        smax, smin = np.sqrt(lmax), np.sqrt(np.maximum(lmin, 0.0))
        accurate = smin > _GRAM2_RATIO * smax
    return smax, smin, accurate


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


def evaluate_fast_exact(pre: BatchPrecomputation, S: np.ndarray) -> dict:
    """All result columns for a stack of candidates ``S`` (N x nq x ns) by the exact vectorised path
    (LAPACK eigenvalues / SVDs for every decision that the Cholesky certificates do not settle).

    The fallback of :func:`evaluate_fast` for the candidates its certificates do not cover (and
    the former fast path, kept callable for the benchmark). Returns ``dict column -> array (N,)``
    with the columns of :data:`RESULT_COLUMNS`.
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


# ================================================================================================
# Certified fast path (the generic candidates) and the dispatch
# ================================================================================================

@dataclass
class _SigmaBasis:
    """The fixed blocks of the solution set of the soft-synergy FGM parametrised by ``(w, σ)``.

    With ``x = (w, σ)`` (instead of ``(w, σ_r)``; the same column space, so the same singular
    values of every closure) every variable is ``v = F_v w + P_v S σ`` for v in f, τ, u, C_h, C_o
    (``F_v = -(W_v^f + R_v^f H W_τ^f)``, ``P_v = -R_v^f H K_q``) and q (``F_q = H W_τ^f``,
    ``P_q = H K_q``); ``q_r = S σ``; ``η = -T w + J σ`` and ``σ_r = K_σ^{-1}(-T w + (K_σ + J) σ)``
    with ``T = S^T (I + R_τ^f H) W_τ^f``, ``J = Σ - S^T R_τ^f H K_q S`` (from (130)-(132):
    ``σ = L (T w + K_σ σ_r)``, ``L^{-1} = K_σ + J``). No solve per candidate is needed.

    Attributes:
        F, P: the rows of every rigid group stacked (the groups of f, then u, then the others);
            row_group: each row's group index; n_f, n_u: rows of f and of u (first).
        FF: per rigid group g, the flattened ``F_g^T F_g`` (``K_ww = Σ_g d_g^2 F_g^T F_g + ...``);
            rig: those groups' indices; PFP, pg: per rigid group and per ``q_r`` group (``P = I``
            on its rows, ``F = 0``) the flattened ``[P_g^T F_g, P_g^T P_g]`` (nq x (nw + nq)) and
            the groups' indices (``K_σw = S^T Σ_g d_g^2 P_g^T F_g + ...``,
            ``K_σσ = S^T (Σ_g d_g^2 P_g^T P_g) S + ...``).
        MTP: ``[(I + R_τ^f H) W_τ^f, R_τ^f H K_q]`` (``S^T MTP`` gives ``T`` and ``J``);
        Ki: ``K_σ^{-1}``.
    """

    F: np.ndarray
    P: np.ndarray
    row_group: np.ndarray
    n_f: int
    n_u: int
    FF: np.ndarray
    rig: np.ndarray
    MTP: np.ndarray
    Ki: np.ndarray
    PFP: np.ndarray
    pg: np.ndarray


def _sigma_basis(Wr: dict, Rr: dict, HW: np.ndarray, HKq: np.ndarray, MTP: np.ndarray, Ks: np.ndarray,
                 groups: tuple) -> _SigmaBasis | None:
    """The :class:`_SigmaBasis` of a grasp (None when ``K_σ`` is singular: the exact path only)."""
    try:
        Ki = np.linalg.inv(Ks)
    except np.linalg.LinAlgError:
        return None
    F = {v: -(Wr[v] + Rr[v] @ HW) for v in _RIGID}
    P = {v: -Rr[v] @ HKq for v in _RIGID}
    order = sorted((g for g, (v, _) in enumerate(groups) if v in F),
                   key=lambda g: (groups[g][0] != "f", groups[g][0] != "u", g))
    Fs = [F[groups[g][0]][groups[g][1]] for g in order]
    Ps = [P[groups[g][0]][groups[g][1]] for g in order]
    rows = np.concatenate([np.full(len(groups[g][1]), g) for g in order])
    n_f = sum(len(groups[g][1]) for g in order if groups[g][0] == "f")
    n_u = sum(len(groups[g][1]) for g in order if groups[g][0] == "u")
    rig = np.array(sorted(order), dtype=int)
    FF = np.array([(F[groups[g][0]][groups[g][1]].T @ F[groups[g][0]][groups[g][1]]).ravel() for g in rig])
    nq, nw = HKq.shape[0], HW.shape[1]
    qr = [g for g, (v, _) in enumerate(groups) if v == "q_r"]
    PFP = []
    for g in rig:
        Pg, Fg = P[groups[g][0]][groups[g][1]], F[groups[g][0]][groups[g][1]]
        PFP.append(np.hstack([Pg.T @ Fg, Pg.T @ Pg]).ravel())
    for g in qr:                                      # q_r = S sigma: P = the rows idx of I, F = 0
        PFP.append(np.hstack([np.zeros((nq, nw)), np.diag(np.isin(np.arange(nq), groups[g][1]).astype(float))]).ravel())
    return _SigmaBasis(np.vstack(Fs), np.vstack(Ps), rows, n_f, n_u, FF, rig, MTP, Ki, np.array(PFP),
                       np.r_[rig, np.array(qr, dtype=int)])


def _cholesky_soa(A: np.ndarray, shift: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """``(L, ok)``: the lower Cholesky factor of each symmetric matrix of the stack ``A`` (N x p x p),
    of ``A - shift I`` when ``shift`` (N,) is given, over the stack axis at once: ``L`` in the
    "structure of arrays" layout (p x p x N, ``L[i, j]`` the entries of all candidates; only the
    lower triangle is the factor), one numpy operation per entry block (faster than LAPACK's
    ``dpotrf`` per 8 x 8 matrix, and no per-matrix copies). Left-looking:
    ``l_jj = sqrt(a_jj - Σ_{k<j} l_jk^2)``, ``l_ij = (a_ij - Σ_{k<j} l_ik l_jk) / l_jj``, the sums
    in the order k = 0, 1, ... for every candidate (a row does not depend on its chunk).

    ``ok``: every pivot positive (``dpotrf`` succeeds): then ``A + E`` is positive definite for a
    backward error ``|E|_2 <= c p^2 eps max_i A_ii`` (any ordering of the Cholesky recurrences has
    this bound). Where not ``ok`` the factor holds NaN or inf."""
    N, p, _ = A.shape
    W = np.array(np.moveaxis(A, 0, -1), dtype=float, order="C")          # a copy (even for N = 1)
    if shift is not None:
        W[np.arange(p), np.arange(p)] -= shift
    with np.errstate(invalid="ignore", divide="ignore", over="ignore", under="ignore"):
        for j in range(p):
            s = W[j:, j]
            if j:
                s -= (W[j:, :j] * W[j, :j]).sum(axis=1)
            d = np.sqrt(s[0])
            s[0] = d
            s[1:] *= 1.0 / d
        ok = np.all(np.einsum("iin->in", W) > 0, axis=0)
    return W, ok


def _inv_lower_soa(L: np.ndarray) -> np.ndarray:
    """Inverse ``X`` of the lower-triangular matrices held in the lower triangle of ``L`` (p x p x N,
    :func:`_cholesky_soa`'s layout), in that layout: forward substitution row by row over the whole
    stack, ``X_ii = 1 / L_ii``, ``X_{i,:i} = -(Σ_k L_ik X_{k,:i}) / L_ii`` (k increasing)."""
    p = L.shape[0]
    X = np.zeros(L.shape)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        inv_d = 1.0 / np.einsum("iin->in", L)
        for i in range(p):
            row = X[i]
            row[i] = 1.0
            for k in range(i):
                row[:k + 1] -= L[i, k] * X[k, :k + 1]
            row *= inv_d[i]
    return X


def _inv_lower(L: np.ndarray) -> np.ndarray:
    """Inverse of each lower-triangular matrix of the stack ``L`` (N x p x p) (:func:`_inv_lower_soa`)."""
    return np.ascontiguousarray(np.moveaxis(_inv_lower_soa(np.moveaxis(L, 0, -1)), -1, 0))


#: Squarings of the (inverse) Gram before its Rayleigh quotient (``G^128``): the quotient's error is
#: about ``λ (1 - r) r^256`` and the trace bound's ``λ r^128 / 128`` for the ratio ``r < 1`` of the
#: two extreme eigenvalues (both below the certificate's width for ``r < 0.9``; closer pairs fail
#: the certificate and go to LAPACK). 7 was the fastest on the Allegro tripod (6: 18% of the
#: f-group norms fail; 8: more time in the products than saved).
_SQUARINGS = 7
#: Relative width of the certificate of an extreme eigenvalue read from a Rayleigh quotient (the
#: trace bound of :func:`_dominant_vector` on the other side).
_CERT_EPS = 1e-7


def _diag(X: np.ndarray) -> np.ndarray:
    """The diagonals of the stack ``X`` (N x p x p, C-contiguous) as a writable strided view (N x p)."""
    N, p, _ = X.shape
    return X.reshape(N, p * p)[:, ::p + 1]


def _dominant_vector(W: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(x, log_up)`` for each PSD matrix of the stack ``W`` (N x p x p): ``x`` close to its
    dominant eigenvector, the column of ``W^(2^_SQUARINGS)`` with the largest diagonal entry, and
    ``log_up = log tr(W^n) / n`` (``n = 2^_SQUARINGS``), the log of an upper bound of its largest
    eigenvalue (``λ_1^n <= Σ λ_i^n``; tight to ``Σ_{i>1} (λ_i/λ_1)^n / n`` relative).

    ``W`` is scaled to unit trace (eigenvalues in ``[0, 1]``, the largest ``>= 1/p``); after ``m``
    squarings the largest is ``>= p^-(2^m)``, so the powers are renormalised by their trace only
    when that bound would fall below ``2^-160`` (on 8 x 8 matrices once, after the sixth): nothing
    overflows, the dominant part never underflows; the scales are kept in ``log_up``."""
    p = W.shape[1]
    lg = np.log2(max(p, 2))
    with np.errstate(divide="ignore", invalid="ignore", over="ignore", under="ignore"):
        t = np.einsum("nii->n", W)
        X = W * (1.0 / t)[:, None, None]
        Y = np.empty_like(X)
        logc = np.log(t)
        power = 1                                  # of the last unit-trace matrix
        for j in range(_SQUARINGS):
            np.matmul(X, X, out=Y)
            X, Y = Y, X
            logc *= 2.0
            power *= 2
            if j < _SQUARINGS - 1 and 2 * power * lg > 160:
                t = np.einsum("nii->n", X)
                X *= (1.0 / t)[:, None, None]
                logc += np.log(t)
                power = 1
        diag = np.einsum("nii->ni", X)
        i = np.argmax(diag, axis=1)
        log_up = (logc + np.log(diag.sum(axis=1))) / 2.0 ** _SQUARINGS
        return X[np.arange(len(X)), :, i], log_up


def _rayleigh(G: np.ndarray, x: np.ndarray) -> np.ndarray:
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        return np.einsum("ni,ni->n", x, (G @ x[:, :, None])[:, :, 0]) / np.einsum("ni,ni->n", x, x)


def _shifted_posdef(G: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Whether ``G - t I`` is positive definite (:func:`_posdef`'s criterion, by :func:`_cholesky_soa`),
    for each matrix of ``G``."""
    if G.shape[0] == 0 or G.shape[1] == 0:
        return np.isfinite(t)
    return np.isfinite(t) & _cholesky_soa(G, t)[1]


def _certified_lmax(G: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(λ, ok)``: the largest eigenvalue of each PSD matrix of ``G`` (N x p x p) without an
    eigensolver: ``λ`` is the Rayleigh quotient at :func:`_dominant_vector`'s vector (so
    ``λ <= λ_max`` up to rounding), ``ok`` where its trace bound ``tr(G^n)^(1/n) >= λ_max`` is
    below ``λ (1 + _CERT_EPS)`` (the largest eigenvalue is then within ``_CERT_EPS`` of ``λ``; not
    where the two largest eigenvalues are within a few per cent of each other)."""
    x, log_up = _dominant_vector(G)
    lam = _rayleigh(G, x)
    with np.errstate(divide="ignore", invalid="ignore"):
        return lam, (lam > 0) & (log_up - np.log(lam) < np.log1p(_CERT_EPS))


def _lmax(G: np.ndarray) -> np.ndarray:
    """The largest eigenvalue of each PSD matrix of ``G``: :func:`_certified_lmax`, LAPACK's
    ``dsyevd`` where it is not certified."""
    lam, ok = _certified_lmax(G)
    if not ok.all():
        lam[~ok] = np.linalg.eigvalsh(G[~ok])[:, -1]
    return lam


def _certified_lmin(G: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(λ, ok)``: the smallest eigenvalue of each symmetric positive definite matrix of ``G``
    without an eigensolver: the Rayleigh quotient of ``G`` (so ``λ >= λ_min``) at the dominant
    vector of ``G^{-1} = L^{-T} L^{-1}`` (Cholesky, :func:`_inv_lower`); ``ok`` where the trace
    bound of ``G^{-1}`` puts ``λ_min`` above ``λ (1 - _CERT_EPS)`` (its rounding, from the
    Cholesky factor, is of order ``p eps cond(G)``, below 1e-8 for the Grams decided here: see
    ``_GRAM_TRUST``). Not ``ok`` where ``G`` is not numerically positive definite."""
    p = G.shape[1]
    L, fin = _cholesky_soa(G)
    L[:, :, ~fin] = np.eye(p)[:, :, None]
    Li = _inv_lower_soa(L)                                       # (p, p, N)
    x, log_up = _dominant_vector(np.ascontiguousarray(Li.transpose(2, 1, 0)) @ np.ascontiguousarray(Li.transpose(2, 0, 1)))
    lam = _rayleigh(G, x)
    with np.errstate(divide="ignore", invalid="ignore"):
        return lam, fin & (lam > 0) & (-log_up - np.log(lam) > np.log1p(-_CERT_EPS))


def _lmin(G: np.ndarray, certify: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """``(λ, pd)``: the smallest eigenvalue of each symmetric matrix of ``G`` where it is
    numerically positive definite (``pd``): :func:`_certified_lmin`, LAPACK's ``dsyevd`` where
    the certificate fails (two smallest eigenvalues within a few per cent), for ``p < 8`` (where
    ``dsyevd`` is as fast as the certificate) and when not ``certify`` (the caller's choice for
    stacks that are usually a few matrices: the certificate's fixed cost of ~0.2 ms is more than
    ``dsyevd``'s ~3 us per 8 x 8 matrix). (A row's value must not depend on its chunk: the choice
    is never by the number of matrices.)"""
    if G.shape[1] < 8 or not certify:
        lam = np.linalg.eigvalsh(G)[:, 0]
        return lam, lam > 0
    lam, ok = _certified_lmin(G)
    redo = np.nonzero(~ok)[0]
    if redo.size:
        lam[redo] = np.linalg.eigvalsh(G[redo])[:, 0]
    return lam, lam > 0


#: Largest bound on the condition number of the scaled solution Gram ``K`` (with unit diagonal) on
#: the certified path (its orthonormal basis is then exact to ~1e-8).
_COND_MAX = 1e8

#: The closures the certified path decides (the others contain (f, w): full column rank there).
_GENERIC_CLOSURES = (("f", "w"), ("eta", "sigma_r"), ("w",), ("u", "w"), ("eta", "w", "sigma_r"))


def _evaluate_certified(pre: BatchPrecomputation, S: np.ndarray) -> tuple[dict, np.ndarray]:
    """``(columns, ok)``: the result columns of the candidates ``S`` (N x nq x ns) whose every rank
    decision is generic and clear, and ``ok`` marking them (the rest are for the exact path).

    Generic and clear: ``rank S = n_σ``; the scaled solution Gram well conditioned
    (:data:`_COND_MAX`); every closure of :data:`_GENERIC_CLOSURES` of full rank ``min(rows, k)``
    with its smallest singular value above ``rtol (1 + 5e-7)``, read from its Gram where that is
    accurate (``_GRAM_TRUST``), else from the SVD of its stack; the closure (f, w) with at least
    ``k`` rows (so (f, u, w) and (f, u, q, w) have full column rank too, with larger margins:
    interlacing). Then every dimension is fixed by the closures' sizes, and the margin is the
    smallest ``s_min / rtol`` (to ``_CERT_EPS / 2`` relative): extreme eigenvalues from
    :func:`_lmin`, :func:`_lmax` (certified Rayleigh quotients, LAPACK where they do not certify);
    a closure whose shifted Gram one Cholesky factorisation proves above the row's margin so far
    is not evaluated further (as in :func:`_closure_decisions`).
    """
    N, nq, ns = S.shape
    nw, rtol, b = pre.nw, pre.rtol, pre.basis
    k = nw + ns
    St = np.ascontiguousarray(_transpose(S))
    if ns == 2:                  # from the 2 x 2 Gram where that is accurate (else: the exact path)
        s0, s1, accurate = _svals_gram2(St @ S)
    else:
        sS = _svals_tall(S)
        s0, s1, accurate = sS[:, 0], sS[:, -1], True
    with np.errstate(divide="ignore", invalid="ignore"):
        marg_S = s1 / (rtol * s0)                                     # rank S = ns: the kept side only
    ok = (marg_S > 1.0) & accurate
    with np.errstate(divide="ignore"):
        logs = np.log(np.where(ok, s0, 1.0))
    d = np.exp(pre.gamma0[None] + logs[:, None] * pre.gamma_b[None])        # (N, groups)
    d2 = d * d
    # --- the Gram K = M^T D^2 M of the scaled solution basis, x = (w, sigma) ---------------------
    # rigid rows and q_r: K_ww = Σ d_g^2 F_g^T F_g, K_σw = S^T Σ d_g^2 P_g^T F_g, K_σσ = S^T (Σ d_g^2 P_g^T P_g) S
    ntop = b.n_f + b.n_u
    Y = b.P[:ntop] @ S                                                # P_v S, the rows of f and u
    K = np.empty((N, k, k))
    K[:, :nw, :nw] = (d2[:, b.rig] @ b.FF).reshape(N, nw, nw)
    SM = St @ (d2[:, b.pg] @ b.PFP).reshape(N, nq, nw + nq)         # S^T [Σ d^2 P^T F, Σ d^2 P^T P]
    K[:, nw:, :nw] = SM[:, :, :nw]
    K[:, nw:, nw:] = SM[:, :, nw:] @ S
    U = St @ b.MTP                                                   # S^T [(I + R_tau H) W_tau, R_tau H K_q]
    T = U[:, :, :nw]                                                 # (N, ns, nw)
    J = pre.Sigma[None] - U[:, :, nw:] @ S
    # eta and sigma_r rows, [-T, J] and K_sigma^{-1} [-T, K_sigma + J] (the unit rows: below)
    Mx = {"eta": np.concatenate([-T, J], axis=2)}
    Mx["sigma_r"] = b.Ki @ np.concatenate([-T, pre.Ks[None] + J], axis=2)
    extra, rows_x = [], []
    Kd = _diag(K)
    for g, (v, idx) in enumerate(pre.groups):
        if v == "w":
            Kd[:, idx] += d2[:, g][:, None]
        elif v == "sigma":
            Kd[:, nw + idx] += d2[:, g][:, None]
        elif v in Mx:
            extra.append(Mx[v][:, _rows(idx)] * d[:, g][:, None, None])
            rows_x.append((g, v, len(idx)))
    if extra:
        E = np.concatenate(extra, axis=1)
        K += _transpose(E) @ E
    K[:, :nw, nw:] = _transpose(K[:, nw:, :nw])
    Lk, fin = _cholesky_soa(K)                                       # (k, k, N) layout
    ok &= fin
    Lk[:, :, ~fin] = np.eye(k)[:, :, None]
    R = np.ascontiguousarray(_inv_lower_soa(Lk).transpose(2, 1, 0))  # L_K^{-T}: D M R is orthonormal
    # D M R is orthonormal to ~eps cond(K_s) (K_s = D_K^{-1/2} K D_K^{-1/2}, unit diagonal: Cholesky's
    # error bound): keep that far below the certificates' width. cond_2(K_s) <= tr(K_s) |K_s^{-1}|_2
    # <= k |D_K^{1/2} R|_F^2 = k Σ_j K_jj |row j of R|^2 (K_s^{-1} = (D_K^{1/2} R)(D_K^{1/2} R)^T)
    cond = k * np.einsum("ni,ni->n", np.einsum("nii->ni", K), (R * R).sum(axis=2))
    ok &= cond < _COND_MAX
    # --- the closure variables' group blocks of the orthonormal basis D M R, per block -----------
    # blocks: "f", "u" (rigid rows [F, P S] R), "x" (eta and sigma_r rows), "w" (rows of R); each
    # row scaled by its group's d_g. Per block: its group norms, then the Gram of its normalised
    # rows on the k side (and on the rows' side for the closures with fewer than k rows).
    Btop = np.empty((N, ntop, k))                                     # [F, P S] R for the f and u rows
    Btop[:, :, :nw] = b.F[:ntop]
    Btop[:, :, nw:] = Y
    Btop = Btop @ R
    Btop *= d[:, b.row_group[:ntop]][:, :, None]
    parts = {"f": (Btop[:, :b.n_f], b.row_group[:b.n_f]), "u": (Btop[:, b.n_f:], b.row_group[b.n_f:ntop])}
    if extra:
        parts["x"] = (E @ R, np.concatenate([np.full(m, g) for g, _, m in rows_x]))
    w_rows = np.concatenate([idx for _, (v, idx) in enumerate(pre.groups) if v == "w"] or [np.zeros(0, int)])
    w_grp = np.concatenate([np.full(len(idx), g) for g, (v, idx) in enumerate(pre.groups) if v == "w"] or [np.zeros(0, int)])
    if w_rows.size:
        parts["w"] = (R[:, _rows(w_rows)] * d[:, w_grp][:, :, None], w_grp)
    big, side = {}, {}                          # Grams of the normalised blocks: k x k, rows x rows
    normed = {}                                 # (block, 1 / its rows' group norms)
    pending, smalls = [], []                    # blocks of several groups; their groups of <= 3 rows
    for v, (B, grp) in parts.items():
        m = B.shape[1]
        if m == 0:
            continue
        bounds = np.flatnonzero(np.r_[True, grp[1:] != grp[:-1], True])
        spans = list(zip(bounds[:-1], bounds[1:]))
        inv = np.empty((N, m))
        BT = np.ascontiguousarray(_transpose(B))   # (products with contiguous operands: faster)
        if len(spans) == 1 and m > 3:           # one large group: its k x k Gram gives the norm
            Gk = BT @ B
            Gs = B @ BT if m <= k else None
            c = _inv_norm(_lmax(Gk if m > k else Gs), rtol)
            c2 = (c * c)[:, None, None]
            big[v] = Gk * c2
            inv[:] = c[:, None]
            normed[v] = (B, inv)
            if m < k:
                side[v] = (Gs, inv)
            continue
        Gs = B @ BT                             # (N, m, m): the groups' small Grams on its diagonal
        pending.append((v, B, BT, Gs, inv, spans))
        smalls += [(len(pending) - 1, lo, hi) for lo, hi in spans if hi - lo <= 3]
    if smalls:                                  # the 3 x 3 (or smaller) group norms of every block at once
        P3 = np.zeros((N, len(smalls), 3, 3))
        for j, (i, lo, hi) in enumerate(smalls):
            P3[:, j, :hi - lo, :hi - lo] = pending[i][3][:, lo:hi, lo:hi]
        lam3 = _inv_norm(_gram_lmax(P3.reshape(-1, 3, 3)), rtol).reshape(N, len(smalls))
        for j, (i, lo, hi) in enumerate(smalls):
            pending[i][4][:, lo:hi] = lam3[:, j, None]
    for v, B, BT, Gs, inv, spans in pending:
        for lo, hi in spans:
            if hi - lo > 3:
                Bg = B[:, lo:hi]
                lam = _lmax(np.ascontiguousarray(Gs[:, lo:hi, lo:hi]) if hi - lo <= k else BT[:, :, lo:hi] @ Bg)
                inv[:, lo:hi] = _inv_norm(lam, rtol)[:, None]
        normed[v] = (B, inv)
        BT *= inv[:, None, :]
        big[v] = BT @ (B * inv[:, :, None])
        if B.shape[1] < k:
            side[v] = (Gs, inv)                 # the normalised rows' Gram D_inv Gs D_inv, when needed
    block_of = {"f": "f", "u": "u", "w": "w", "eta": "x", "sigma_r": "x"}
    rows_of = {v: parts[v][0].shape[1] for v in parts}

    def stack_svals(names, idx):
        """Singular values of the closure's normalised stack for the candidates ``idx`` (SVD)."""
        blocks = sorted({block_of[v] for v in names})
        return _svals(np.concatenate([normed[v][0][idx] * normed[v][1][idx][:, :, None] for v in blocks], axis=1))

    def stack_gram(names):
        """(rows, Gram of the closure's normalised stack on its smaller side, or None)."""
        blocks = sorted({block_of.get(v) for v in names} - {None})
        if len(blocks) != len({block_of.get(v) for v in names}) or any(v not in big for v in blocks):
            return 0, None
        m = sum(rows_of[v] for v in blocks)
        if m >= k:
            Gm = big[blocks[0]]
            for v in blocks[1:]:
                Gm = Gm + big[v]
            return m, Gm
        if len(blocks) != 1:
            return m, None
        Gs, inv = side[blocks[0]]
        return m, Gs * inv[:, :, None] * inv[:, None, :]

    floor = marg_S.copy()
    thr = rtol * rtol * (1.0 + _GRAM_CLEAR)
    dims = {}
    for z in _GENERIC_CLOSURES:
        m, Gm = stack_gram(z)
        if Gm is None or (z == ("f", "w") and m < k):   # not the generic structure
            ok[:] = False
        if not ok.any():
            return {}, ok
        dims[z] = k - min(m, k)
        err = (_GRAM_TRUST * 20.0 * (m + k) * np.finfo(float).eps) * np.einsum("nii->n", Gm)
        if z == ("f", "w"):
            todo = np.nonzero(ok)[0]
        else:
            with np.errstate(over="ignore", invalid="ignore"):
                t = np.maximum(np.maximum(thr, err), (floor * rtol) ** 2)
            todo = np.nonzero(ok & ~_shifted_posdef(Gm, t))[0]
        if todo.size:
            # (f, w) for every candidate: certified; the others only where they may set the margin
            lam, pd = _lmin(Gm if todo.size == N else Gm[todo], certify=z == ("f", "w"))
            low = lam * (1.0 - _CERT_EPS)
            good = pd & (low > thr) & (low > err[todo])
            marg = np.sqrt(np.maximum(lam, 0.0)) / rtol
            svd = np.nonzero(pd & (low > thr) & ~good)[0]     # clear, but the Gram is too coarse
            if svd.size:                                       # to read it: the stack's SVD
                sv = stack_svals(z, todo[svd])[:, min(m, k) - 1]
                good[svd] = sv > rtol * (1.0 + _GRAM_CLEAR)
                marg[svd] = sv / rtol
            ok[todo[~good]] = False
            floor[todo] = np.minimum(floor[todo], marg)
    dw, dwf, dwu = dims[("w",)], dims[("f", "w")], dims[("u", "w")]
    da, daw = dims[("eta", "sigma_r")], dims[("eta", "w", "sigma_r")]
    const = {"internal_forces": dw - dwf, "pure_squeeze": dwu, "kinematic": dwf,
             "spurious_squeeze": max(dw - dwu - dwf, 0), "redundant": 0, "internal_other": 0,
             "external": k - dw, "external_structural": da - daw}
    out = {"rank_S": np.full(N, ns, dtype=np.int64)}
    for c, val in const.items():
        out[c] = np.full(N, val, dtype=np.int64)
    out["margin"] = floor
    out["near"] = floor < NEAR_FACTOR
    # response to the unit synergy inputs: sigma = (K_sigma + J)^{-1} K_sigma dsigma_r, w = 0
    X = _solve_small(pre.Ks[None] + J, np.broadcast_to(pre.Ks, (N, ns, ns)))
    resp = Y @ X
    out["df_norm"] = np.sqrt((resp[:, :b.n_f] ** 2).sum(axis=(1, 2)))
    out["du_norm"] = np.sqrt((resp[:, b.n_f:] ** 2).sum(axis=(1, 2)))
    return out, ok


def _solve_small(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """``A^{-1} B`` for stacks of 2 x 2 ``A`` by Cramer's rule (``np.linalg.solve`` otherwise)."""
    if A.shape[1] != 2:
        return np.linalg.solve(A, B)
    a, b, c, d = A[:, 0, 0], A[:, 0, 1], A[:, 1, 0], A[:, 1, 1]
    with np.errstate(divide="ignore", invalid="ignore"):
        inv_det = 1.0 / (a * d - b * c)
    X = np.empty(B.shape)
    X[:, 0] = (d[:, None] * B[:, 0] - b[:, None] * B[:, 1]) * inv_det[:, None]
    X[:, 1] = (a[:, None] * B[:, 1] - c[:, None] * B[:, 0]) * inv_det[:, None]
    return X


def _inv_norm(nrm2: np.ndarray, rtol: float) -> np.ndarray:
    """``1 / |B|_2`` from ``|B|_2^2`` (1 where the block is below ``rtol``: left as it is, as in
    :mod:`graspkit.analysis.subspaces`)."""
    nrm = np.sqrt(np.maximum(nrm2, 0.0))
    return 1.0 / np.where(nrm > rtol, nrm, 1.0)


def evaluate_fast(pre: BatchPrecomputation, S: np.ndarray) -> dict:
    """All result columns for a stack of candidates ``S`` (N x nq x ns), vectorised over N.

    The candidates whose decisions :func:`_evaluate_certified` certifies (generic dimensions, every
    singular value clear of the tolerance) are evaluated there; the others (near the tolerance,
    rank-deficient closures, an uncertified eigenvalue) by :func:`evaluate_fast_exact`. Returns
    ``dict column -> array (N,)`` with the columns of :data:`RESULT_COLUMNS` (and
    :data:`FRICTION_COLUMNS` with a friction template).
    """
    _pad_heap()
    S = np.asarray(S, dtype=float)
    if S.ndim == 2:
        S = S[None]
    if S.shape[1:] != (pre.nq, pre.ns) or pre.friction is not None or pre.basis is None or len(S) == 0:
        return evaluate_fast_exact(pre, S)
    if len(S) == 1:                      # (see below: one matrix takes other kernels)
        return {c: v[:1] for c, v in evaluate_fast(pre, S[[0, 0]]).items()}
    S = np.ascontiguousarray(S)
    res, ok = _evaluate_certified(pre, S)
    if ok.all():
        return {c: res[c] for c in RESULT_COLUMNS}
    if not ok.any():
        return evaluate_fast_exact(pre, S)
    bad = np.nonzero(~ok)[0]
    # (at least two candidates: numpy / BLAS use other kernels for one matrix, and a row must not
    # depend on its chunk in the last bit)
    rest = evaluate_fast_exact(pre, S[bad] if bad.size > 1 else S[np.r_[bad, bad]])
    out = {}
    for c in RESULT_COLUMNS:
        col = np.empty(len(S), dtype=rest[c].dtype)
        col[ok] = res[c][ok]
        col[bad] = rest[c][:bad.size]
        out[c] = col
    return out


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


