"""Solving the Fundamental Grasp Equation: Find-X, canonical form, GEROME-B.

* rank decisions (SVD with an explicit relative tolerance and a margin) come from
  :mod:`graspkit.core.rank` (:func:`~graspkit.core.rank.svd_rank`, ``null_space``, ``range_basis``);
* :func:`solution_space`: the null-space basis Γ of the FGM (eq. 36), decided on the equilibrated matrix;
* :func:`find_x` (§3.1, eqs. 36–39): null-space basis Γ of the FGM, then ``x = Γ_i^{-1} dy_i`` and
  ``dy = Γ x`` for the chosen inputs.
* :func:`canonical_form` (§3.3, eqs. 45–46): ``A_c = [I, A_d^{-1} A_i]`` numerically.
* :func:`gerome_b` (§3.2, Algorithm 1 with Definition 1's pivots and the null-pivot fix of
  eq. 43): the same canonical form by block Gauss–Jordan elimination on the block structure.

Scaling: the FGM mixes units (N/m next to N*m/rad, forces next to lengths), so every rank
decision on ``A`` or on one of its sub-matrices is taken on the *equilibrated* matrix
``D_r A D_c`` (:mod:`graspkit.core.scaling`: Curtis–Reid scaling of unit-homogeneous blocks,
cached per matrix by :func:`graspkit.core.scaling.equilibration`). The column scales ``D_c`` define
a natural unit per variable component; bases are returned in the user's units (``Γ = D_c Γ̃``) and their scaled counterparts
are kept for further rank decisions.

Tolerance: a singular value ``s_k`` of ``M`` counts as non-zero when ``s_k > rtol * s_max``
(``threshold = rtol * s_max``). The *margin* of the decision is the factor by which the closest
singular value clears the threshold, ``min(s_kept / threshold, threshold / s_dropped)``; a
decision with margin below :data:`~graspkit.core.rank.NEAR_FACTOR` (100) is flagged as near.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Mapping

import numpy as np

from ..exceptions import ArgumentError, RankError, SingularPivotError
from .closed_form import CLOSED_FORM_PRODUCTS, closed_form
from .fgm import MODEL_VARIABLES, MODELS, BlockSystem, match_pivots
from .lapack import qr_q
from .scaling import equilibration
from .rank import DEFAULT_RTOL, NEAR_FACTOR, RankDecision, decide_rank, null_space, svd_rank
from .memo import remember

# ----------------------------------------------------------------------------------------------
# Find-X (§3.1)
# ----------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class NullSpace:
    """Basis Γ of the solution space of ``A dy = 0`` (eq. 36) with its rank decision.

    Attributes:
        Gamma: basis in the user's units, ``Γ = diag(col_scale) Γ̃``.
        scaled: ``Γ̃``, an orthonormal basis of the null space of the equilibrated FGM
            ``D_r A D_c``; take rank decisions on its blocks (unit-free).
        col_scale: ``D_c`` (one positive number per component of ``y``).
    """

    system: BlockSystem
    Gamma: np.ndarray
    decision: RankDecision
    scaled: np.ndarray
    col_scale: np.ndarray

    def block(self, name: str) -> np.ndarray:
        """Γ_ν: the rows of Γ for variable ``name`` (eq. 37), user units."""
        return self.Gamma[self.system.slice(name)]

    def scaled_block(self, name: str) -> np.ndarray:
        """Γ̃_ν: the rows of the equilibrated basis for variable ``name`` (for rank decisions)."""
        return self.scaled[self.system.slice(name)]

    @property
    def dim(self) -> int:
        return self.Gamma.shape[1]

    def to_dict(self, basis: bool = False) -> dict:
        """``{dim, decision[, Gamma]}`` (JSON-ready with :func:`graspkit.report.analysis.json_ready`)."""
        out = {"dim": self.dim, "decision": self.decision.to_dict()}
        if basis:
            out["Gamma"] = self.Gamma.tolist()
        return out


_RANK_A = "rank A (FGM, equilibrated)"


#: FGMs with at least this many rows take the sparse path of :func:`_null_space_from_inputs`
#: (Lanczos on the sparse FGM, sparse LUs: linear in the contacts instead of cubic); smaller
#: ones the dense path (faster there, and the bundled grasps' reports stay as they were).
SPARSE_MIN_ROWS: int = 600


def _extreme_singular_values(S) -> tuple[float, float] | None:
    """``(s_min, s_max)`` of a sparse ``S`` (r x n, r < n, full row rank expected), or None.

    Lanczos (ARPACK ``eigsh``, ``tol=0``: to machine precision) on ``S S^T``, never formed (a few
    dense columns of ``S``, the joints', would make it dense): its largest eigenpair from products
    ``S (S^T x)``, its smallest as the largest of ``(S S^T)^{-1}``, applied through a sparse LU of
    the augmented matrix ``[[I, S^T], [S, 0]]`` (``[x; y] = [0; b]`` gives ``y = -(S S^T)^{-1} b``;
    minimum-degree ordering on ``K + K^T``: fill linear in the contacts). Each singular value is then
    the Rayleigh quotient ``|S^T v|`` of the unit eigenvector ``v``, whose error is quadratic in that
    of ``v`` (a few ulps). None if ARPACK does not converge or ``S`` is found rank deficient (the
    caller takes the dense path).
    """
    import scipy.sparse as sp
    import scipy.sparse.linalg as sla

    r, n = S.shape
    start = np.ones(r)                                 # deterministic Lanczos start
    try:
        with np.errstate(all="ignore"):
            lu = sla.splu(sp.bmat([[sp.identity(n), S.T], [S, None]], format="csc"), permc_spec="MMD_AT_PLUS_A")
            pad = np.zeros(n + r)

            def gram_inv(b):
                pad[n:] = b
                return -lu.solve(pad)[n:]

            gram = sla.LinearOperator((r, r), matvec=lambda x: S @ (S.T @ x), dtype=float)
            vmax = sla.eigsh(gram, k=1, which="LA", tol=0, v0=start)[1][:, 0]
            vmin = sla.eigsh(sla.LinearOperator((r, r), matvec=gram_inv, dtype=float), k=1, which="LA",
                             tol=0, v0=start)[1][:, 0]
    except (sla.ArpackError, sla.ArpackNoConvergence, RuntimeError, ValueError, np.linalg.LinAlgError):
        return None
    vals = [float(np.linalg.norm(S.T @ v) / np.linalg.norm(v)) for v in (vmin, vmax)]
    if not all(np.isfinite(vals)):
        return None
    return vals[0], vals[1]


def _extreme_gram_eigenvalues(S: np.ndarray) -> tuple[float, float] | None:
    """``(λ_min, λ_max)`` of ``S S^T`` (S dense r x n, 2 <= r <= n), or None (LAPACK fails, r < 2).

    The Gram's lower triangle by ``dsyrk``, its tridiagonal form by ``dsytrd`` (Householder, the
    reduction ``numpy.linalg.eigvalsh`` makes too, here with a block size of 8: stable timings, no
    threaded rank-64 updates on a busy machine), then only the two extreme eigenvalues of the
    tridiagonal by bisection (``dstebz``, to ``eps |T|``): 0.26 ms on the 119-row FGM against
    0.39 ms for the full ``eigvalsh``, whose extreme eigenvalues it matches to about 1e-12
    relative (both backward stable; ``λ_min`` carries ``eps * cond^2`` either way).
    """
    from scipy.linalg import blas, lapack

    r = S.shape[0]
    if r < 2:                                               # (no tridiagonal to bisect: the SVD decides)
        return None
    gram = blas.dsyrk(1.0, S.T, trans=1, lower=1)           # S S^T, lower triangle (S.T: no copy)
    _, d, e, _, info = lapack.dsytrd(gram, lower=1, lwork=8 * r, overwrite_a=1)
    if info != 0 or not (np.all(np.isfinite(d)) and np.all(np.isfinite(e))):
        return None                                         # (the caller's SVD then decides)
    out = []
    for k in (1, r):                                        # range "I": the k-th smallest only
        m, w, _, _, info = lapack.dstebz(d, e, 3, 0.0, 0.0, k, k, 0.0, "E")
        if info != 0 or m != 1:
            return None
        out.append(float(w[0]))
    return out[0], out[1]


def _lu_solve(a: np.ndarray, b: np.ndarray) -> np.ndarray | None:
    """``a^{-1} b`` by LAPACK ``dgesv`` (LU with partial pivoting, as ``numpy.linalg.solve``) called
    through SciPy, without numpy's argument handling (on the FGM's 119 x 119 ``A_d``: 0.09 ms against
    0.16 ms); None when ``a`` is exactly singular (a zero pivot)."""
    from scipy.linalg import lapack

    _, _, x, info = lapack.dgesv(a, b)
    return x if info == 0 else None


def _scaled_canonical(system: BlockSystem, canonical: "CanonicalForm | None", dep, ind) -> np.ndarray | None:
    """``As_d^{-1} As_i = D_c,d^{-1} C D_c,i`` (the equilibrated FGM's ``D_r`` cancels) from a
    canonical form ``C = A_d^{-1} A_i`` of the same matrix and inputs, or None (none given, or one
    of another matrix or other inputs)."""
    if (canonical is None or canonical.system.derived is not system.derived      # another matrix A
            or canonical.system.inputs != system.inputs):
        return None
    C = canonical.C
    if C.shape != (len(dep), len(ind)):
        return None
    dc = equilibration(system)[1]
    return C * (dc[ind][None, :] / dc[dep][:, None])


def _null_space_from_inputs(system: BlockSystem, As: np.ndarray, rtol: float, method: str = "auto",
                            canonical: "CanonicalForm | None" = None):
    """The decision and an orthonormal basis of ``N(As)`` without the SVD of ``As`` (r x n), or None.

    For a well-conditioned ``As`` (``s_min / s_max > 1e-3``) of full row rank, the rank decision
    needs only ``s_max`` (threshold ``rtol s_max``) and ``s_min`` (the smallest kept value: margin
    ``s_min / threshold``, nothing dropped). Two ways to get them:

    * ``"dense"``: square roots of the extreme eigenvalues of ``As As^T``
      (:func:`_extreme_gram_eigenvalues`: one tridiagonal reduction, r^3, and two bisections);
      the decision is taken when its margin is at least 1.01.
    * ``"sparse"``: :func:`_extreme_singular_values` on the sparse ``As`` (about 8 non-zeros per
      row on the FGM; linear in the contacts), taken only when its margin is at least :data:`~graspkit.core.rank.NEAR_FACTOR`
      (else the dense path decides).
    * ``"auto"`` (default): sparse when ``r >= SPARSE_MIN_ROWS``, dense otherwise.

    ``As`` is a dense array or a SciPy sparse matrix (densified only for the dense path).

    The basis: with the system's inputs, ``ỹ_d = -As_d^{-1} As_i ỹ_i`` (a dense or sparse LU
    solve; on the dense path ``D_c,d^{-1} C D_c,i`` when a ``canonical`` form ``C = A_d^{-1} A_i``
    of the same matrix and inputs is given, e.g. the closed form of App. D that
    :func:`graspkit.analysis.properties.grasp_properties` computes, with the LU solve as the
    fallback when its basis fails the residual check), orthonormalised by a thin QR of the
    n x (n - r) matrix ``[-As_d^{-1} As_i; I]`` (linear in r; :func:`graspkit.core.lapack.qr_q`);
    None if ``As_d`` is singular or the basis leaves a residual above ``1e-10 s_max`` (the caller
    takes the full SVD). It spans the same space as the SVD's (a
    rotation of it, which changes no singular value of any of its blocks).
    """
    r, n = As.shape
    if r == 0 or r >= n:
        return None
    dense_in = isinstance(As, np.ndarray)
    if method == "auto":
        method = "sparse" if r >= SPARSE_MIN_ROWS else "dense"
    dep, ind = _dep_ind_columns(system)
    if len(dep) != r:
        return None
    if method == "sparse":
        import scipy.sparse as sp
        import scipy.sparse.linalg as sla

        S = sp.csr_matrix(As)
        dense_As = (lambda: As) if dense_in else S.toarray
        ext = _extreme_singular_values(S)
        if ext is None or not ext[0] > 1e-3 * ext[1]:
            return _null_space_from_inputs(system, dense_As(), rtol, "dense")
        s_min, s_max = ext
        thr = rtol * s_max
        dec = RankDecision(r, r, rtol, thr, s_min, 0.0, s_min / thr, _RANK_A)   # decide_rank's rule
        if dec.margin < NEAR_FACTOR:
            return _null_space_from_inputs(system, dense_As(), rtol, "dense")
        try:
            with np.errstate(all="ignore"):
                Ct = sla.splu(S[:, dep].tocsc()).solve(S[:, ind].toarray())
        except RuntimeError:                            # exactly singular As_d
            return None
        s_top = s_max
        residual = lambda Q: np.abs(S @ Q).max()        # noqa: E731
    elif method == "dense":
        As = As if dense_in else As.toarray()
        ext = _extreme_gram_eigenvalues(As)
        if ext is None or not ext[0] > 1e-6 * ext[1]:
            return None
        s_min, s_max = ext[0] ** 0.5, ext[1] ** 0.5
        thr = rtol * s_max
        if not s_min > thr:
            return None
        dec = RankDecision(r, r, rtol, thr, s_min, 0.0, s_min / thr, _RANK_A)   # decide_rank's rule
        if dec.margin < 1.01:
            return None
        Ct = _scaled_canonical(system, canonical, dep, ind)
        if Ct is not None:
            Q = _basis_from_inputs(Ct, dep, ind, n, r)
            if Q is not None and np.abs(As @ Q).max() <= 1e-10 * s_max:
                return Q, dec
        Ct = _lu_solve(As[:, dep], As[:, ind])
        if Ct is None:
            return None
        s_top = s_max
        residual = lambda Q: np.abs(As @ Q).max()       # noqa: E731
    else:
        raise ValueError(f"unknown method {method!r}: choose auto, dense or sparse")
    Q = _basis_from_inputs(Ct, dep, ind, n, r)
    if Q is None or not residual(Q) <= 1e-10 * s_top:
        return None
    return Q, dec


def _basis_from_inputs(Ct: np.ndarray, dep: np.ndarray, ind: np.ndarray, n: int, r: int) -> np.ndarray | None:
    """Orthonormal basis (thin QR) of the columns of ``[-Ct; I]`` (rows ``dep``, then ``ind``, put in
    place), or None if ``Ct`` is not finite."""
    if not np.all(np.isfinite(Ct)):
        return None
    N = np.zeros((n, n - r))
    N[dep] = -Ct
    N[ind, np.arange(n - r)] = 1.0
    return qr_q(N)                                      # dgeqrf + dorgqr, as numpy.linalg.qr


def solution_space(system: BlockSystem, rtol: float = DEFAULT_RTOL, *,
                   canonical: "CanonicalForm | None" = None) -> NullSpace:
    """Γ, a basis of ``N(A)`` (eq. 36). Raises :class:`RankError` if ``A`` is rank deficient.

    Computed once per FGM and tolerance (``N(A)`` does not depend on the choice of inputs: systems
    made by :meth:`BlockSystem.with_inputs` share it). The rank decision is taken on the
    equilibrated ``D_r A D_c``; a well-conditioned one is decided from the eigenvalues of its Gram
    (the extreme ones by Lanczos on the sparse matrix for ``SPARSE_MIN_ROWS`` rows or more) and its
    null space solved from the inputs' columns (:func:`_null_space_from_inputs`), else by SVD.
    ``canonical``: a canonical form ``C = A_d^{-1} A_i`` of ``system`` (same matrix and inputs)
    already at hand, which gives that null space without a new LU solve (results may differ from
    the LU's in the last bits; the same residual check applies).
    """
    cache = system.derived.setdefault("core.solve.solution_space", {})     # per rtol
    if rtol in cache:
        return NullSpace(system, *cache[rtol])
    A = system.A
    dr, dc = equilibration(system)
    if A.shape[0] >= SPARSE_MIN_ROWS:                 # D_r A D_c sparse, entries (dr_i a_ij) dc_j as below
        import scipy.sparse as sp

        As = sp.diags(dr) @ sp.csr_matrix(A) @ sp.diags(dc)
    else:
        As = np.multiply(A, dr[:, None])              # (A * dr[:, None]) * dc[None, :], one temporary
        As *= dc
    found = _null_space_from_inputs(system, As, rtol, canonical=canonical)
    if found is None and not isinstance(As, np.ndarray):
        As = As.toarray()
    scaled, dec = found if found is not None else null_space(As, rtol, label=_RANK_A)
    r, c = A.shape
    if dec.rank < r:
        raise RankError(
            f"the FGM ({r}x{c}, model {system.model}) is rank deficient: rank {dec.rank} < {r} rows "
            f"(smallest singular value {dec.sigma_dropped:.3g} vs threshold {dec.threshold:.3g}); "
            "the paper assumes full row rank (eq. 34)")
    entry = (dc[:, None] * scaled, dec, scaled, dc)
    for arr in (entry[0], entry[2]):
        arr.setflags(write=False)                     # shared by every caller: read-only
    cache[rtol] = entry
    return NullSpace(system, *entry)


@dataclass(frozen=True)
class Response:
    """The response ``dy`` of every variable to given inputs (eq. 39).

    ``values[name]`` is the block of ``dy`` for variable ``name``; ``residual`` is ``|A dy|``.
    """

    system: BlockSystem
    y: np.ndarray
    values: dict
    inputs: dict
    decision: RankDecision
    residual: float

    def __getitem__(self, name: str) -> np.ndarray:
        return self.values[name]

    def to_dict(self) -> dict:
        return {n: v.tolist() for n, v in self.values.items()}

    def __repr__(self) -> str:
        body = "\n".join(f"  {n:8s} {np.array2string(v, precision=4, suppress_small=True)}" for n, v in self.values.items())
        return f"Response(inputs={ {k: v.tolist() for k, v in self.inputs.items()} }, |A dy|={self.residual:.2g})\n{body}"


def _input_vector(system: BlockSystem, values: Mapping[str, object]) -> tuple[np.ndarray, dict]:
    sizes = system.sizes
    unknown = [k for k in values if k not in system.inputs]
    if unknown:
        raise ArgumentError(f"{', '.join(unknown)} not an input of this system (inputs: {', '.join(system.inputs)}); "
                        "choose inputs with system.with_inputs(...)")
    parts, given = [], {}
    for name in system.inputs:
        v = np.zeros(sizes[name]) if name not in values else np.atleast_1d(np.asarray(values[name], dtype=float)).ravel()
        if v.shape != (sizes[name],):
            raise ArgumentError(f"input {name}: expected {sizes[name]} values, got {v.size}")
        if not np.all(np.isfinite(v)):
            raise ArgumentError(f"input {name}: values must be finite, got {v.tolist()}")
        parts.append(v)
        given[name] = v
    return np.concatenate(parts) if parts else np.zeros(0), given


def _input_block(space: NullSpace) -> tuple[np.ndarray, RankDecision]:
    """``Γ_i``: the rows of Γ for the inputs (eq. 38), and the decision that it is invertible."""
    system = space.system
    Gi = np.vstack([space.block(n) for n in system.inputs])
    Gi_scaled = np.vstack([space.scaled_block(n) for n in system.inputs])
    _, _, _, dec = svd_rank(Gi_scaled, label=f"rank Γ[{', '.join(system.inputs)}]", scale=1.0)
    if dec.rank < Gi.shape[1]:
        raise RankError(
            f"inputs {', '.join(system.inputs)} do not determine the system: rank of Γ_inputs is "
            f"{dec.rank} < {Gi.shape[1]} (smallest singular value {dec.sigma_dropped:.3g}, tolerance {dec.threshold:.3g})")
    return Gi, dec


def find_x(system: BlockSystem, values: Mapping[str, object] | None = None, *, rtol: float = DEFAULT_RTOL,
           space: NullSpace | None = None) -> Response:
    """Find-X (eqs. 36–39): the response of every variable to the given inputs (unset ones are 0)."""
    space = solution_space(system, rtol) if space is None else space
    yi, given = _input_vector(system, values or {})
    Gi, dec = _input_block(space)
    with np.errstate(over="ignore", invalid="ignore"):   # huge inputs: a non-finite response, reported by callers
        x = np.linalg.solve(Gi, yi)                 # eq. (38), solved, not inverted
        y = space.Gamma @ x                         # eq. (39)
        residual = float(np.linalg.norm(system.A @ y))
    return Response(system, y, system.split(y), given, dec, residual)


# ----------------------------------------------------------------------------------------------
# Canonical form (§3.3)
# ----------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class CanonicalForm:
    """The FGM in canonical form ``[I, C] [dy_d; dy_i] = 0`` (eqs. 44, 46).

    ``coef[var][inp]`` is the block of ``C`` in the rows of dependent variable ``var`` and the
    columns of input ``inp``, so that ``d var + sum_inp coef[var][inp] d inp = 0``. With the
    default inputs ``(w, sigma_r)`` these are the paper's ``W_var`` and ``R_var``.
    """

    system: BlockSystem
    C: np.ndarray
    coef: dict
    method: str
    _condition: float | tuple = field(repr=False)      # a number, or the closed form's BlockInverse log
    _col_scale: np.ndarray | None = field(default=None, repr=False)

    @property
    def condition(self) -> float:
        """cond(equilibrated ``A_d``) (``lu``), the largest condition number of the blocks the closed
        form inverted (computed on first use), or NaN."""
        c = self._condition
        return max(b.condition for b in c) if isinstance(c, tuple) else c

    def condition_exceeds(self, limit: float) -> bool:
        """``condition > limit`` (the closed form's bounds settle it without an SVD where they can)."""
        c = self._condition
        return any(b.exceeds(limit) for b in c) if isinstance(c, tuple) else c > limit

    @property
    def col_scale(self) -> np.ndarray:
        """``D_c`` of the FGM's equilibration (:func:`graspkit.core.scaling.equilibration`)."""
        return equilibration(self.system)[1] if self._col_scale is None else self._col_scale

    def scaled_coef(self, var: str, inp: str) -> np.ndarray:
        """``coef[var][inp]`` in the equilibrated units ``ỹ = dy / D_c`` (for rank decisions)."""
        d = self.col_scale
        return self.coef[var][inp] * (d[self.system.slice(inp)][None, :] / d[self.system.slice(var)][:, None])

    @property
    def inputs(self) -> tuple[str, ...]:
        return self.system.inputs

    def W(self, var: str) -> np.ndarray:
        """Coefficient of the first input (the external wrench ``w`` by default)."""
        return self.coef[var][self.inputs[0]]

    def R(self, var: str) -> np.ndarray:
        """Coefficient of the second input (the hand input: ``q``, ``q_r``, ``sigma_r``, ``sigma``)."""
        return self.coef[var][self.inputs[1]]

    def to_dict(self) -> dict:
        """``{method, condition, inputs, dependent, coef: {var: {input: matrix}}}`` (eq. 46)."""
        return {"method": self.method, "condition": float(self.condition), "inputs": list(self.inputs),
                "dependent": list(self.system.dependent),
                "coef": {v: {i: np.asarray(b).tolist() for i, b in d.items()} for v, d in self.coef.items()}}

    def response(self, values: Mapping[str, object]) -> dict:
        """``d var = -sum_inp coef[var][inp] d inp`` for every dependent variable."""
        yi, given = _input_vector(self.system, values)
        yd = -self.C @ yi
        dep = _split_rows(self.system, self.system.dependent, yd)
        return {**dep, **given}


def _split_rows(system: BlockSystem, names, M) -> dict:
    out, k = {}, 0
    for n in names:
        s = system.sizes[n]
        out[n] = M[k:k + s]
        k += s
    return out


def _coef_dict(system: BlockSystem, C: np.ndarray) -> dict:
    rows = _split_rows(system, system.dependent, C)
    out = {}
    for var, block in rows.items():
        cols = _split_rows(system, system.inputs, block.T)
        out[var] = {inp: b.T for inp, b in cols.items()}
    return out


def _dep_ind_columns(system: BlockSystem):
    """Columns of ``A`` of the dependent variables and of the inputs (read-only, per inputs)."""
    structure = system.derived.get("core.fgm.structure")      # build_fgm's: memoised per structure
    cache = system.derived.setdefault("core.solve.columns", {}) if structure is None else _COLUMNS
    key = system.inputs if structure is None else (structure, system.inputs)
    hit = cache.get(key)
    if hit is None:
        cols = np.arange(system.shape[1])
        hit = tuple(np.concatenate([cols[system.slice(n)] for n in names]) for names in (system.dependent, system.inputs))
        for a in hit:
            a.setflags(write=False)
        remember(cache, key, hit)
    return hit


_COLUMNS: dict = {}


def canonical_form(system: BlockSystem, method: str = "auto", *, check_rank: bool = True) -> CanonicalForm:
    """The canonical form ``C`` (eqs. 44, 46), ``d var + sum_inp coef[var][inp] d inp = 0``.

    Methods:
        ``"lu"``: ``C = A_d^{-1} A_i`` (eq. 46) by an LU solve, after a rank check of the
            equilibrated ``A_d``; ``condition`` is cond(equilibrated ``A_d``).
        ``"closed_form"``: App. D evaluated with small solves (:mod:`graspkit.core.closed_form`), for a
            paper model with its default inputs; ``condition`` is the largest condition number of
            the blocks it inverts (``G K_c G_t^T``, ``K_q - R_τ^f``, ``L^{-1}``).
        ``"auto"`` (default): ``closed_form`` when it applies, else ``lu``.

    ``check_rank=False`` skips the SVD rank decision of ``A_d`` in the ``lu`` method, for callers
    that have already decided it another way (``condition`` is then NaN).
    """
    structure = system.derived.get("core.fgm.structure")      # build_fgm's (model, sizes, ...): its variables
    applies = (system.lin is not None and system.model in MODELS and system.inputs == MODELS[system.model]
               and ((structure is not None and structure[1] == system.model)
                    or system.names == MODEL_VARIABLES[system.model]))    # C's rows in closed_form's order
    if method == "closed_form" and not applies:
        raise ArgumentError(f"no closed form for model {system.model!r} with inputs {system.inputs}")
    if method in ("auto", "closed_form") and applies:
        C, coef, log = closed_form(system.lin, system.model, system.derived.setdefault(CLOSED_FORM_PRODUCTS, {}))
        cf = object.__new__(CanonicalForm)     # CanonicalForm(...) without the frozen __init__
        cf.__dict__.update(system=system, C=C, coef=coef, method="closed form (App. D)", _condition=tuple(log),
                           _col_scale=None)
        return cf
    if method not in ("auto", "lu", "closed_form"):
        raise ValueError(f"unknown method {method!r}: choose auto, lu or closed_form")
    A = system.A
    dep, ind = _dep_ind_columns(system)
    Ad, Ai = A[:, dep], A[:, ind]
    if Ad.shape[0] != Ad.shape[1]:
        raise ArgumentError(f"A_d is {Ad.shape[0]}x{Ad.shape[1]}: the inputs leave the system under/over-determined")
    dr, dc = equilibration(system)
    cond = float("nan")
    if check_rank:
        s = np.linalg.svd(Ad * dr[:, None] * dc[None, dep], compute_uv=False)   # unit-free decision
        cond = float(s[0] / s[-1]) if s[-1] > 0 else np.inf
        dec = decide_rank(s, label="rank A_d (equilibrated)")
    if check_rank and dec.rank < Ad.shape[0]:
        raise RankError(
            f"inputs {', '.join(system.inputs)} do not determine the system: A_d has rank {dec.rank} < {Ad.shape[0]} "
            f"(smallest singular value {dec.sigma_dropped:.3g}, threshold {dec.threshold:.3g})")
    C = np.linalg.solve(Ad, Ai)                      # LU with partial pivoting (LAPACK gesv)
    return CanonicalForm(system, C, _coef_dict(system, C), "A_d^-1 A_i (eq. 46)", cond, dc)


# ----------------------------------------------------------------------------------------------
# GEROME-B (§3.2, Algorithm 1)
# ----------------------------------------------------------------------------------------------

@dataclass
class GeromeTrace:
    """What GEROME-B did: the pivot of each dependent variable and the null-pivot fix steps."""

    pivots: dict = field(default_factory=dict)        # variable -> equation name
    fixes: list = field(default_factory=list)         # (target equation, source equation, variable)


def _admissible(block: np.ndarray, rtol: float) -> bool:
    """Definition 1: a pivot is a square, full-rank block (checked numerically)."""
    if block.shape[0] != block.shape[1] or not np.any(block):
        return False
    s = np.linalg.svd(block, compute_uv=False)
    return s[-1] > rtol * max(s[0], 1.0)


def _assign_pivots(system: BlockSystem, P: np.ndarray, rs: list, rtol: float) -> dict:
    """Match each dependent variable to one equation whose block is an admissible pivot.

    Prefers the paper's diagonal (equation named after the variable), then any free equation
    (augmenting paths). Variables left unmatched get an equation with a matching row count whose
    block is zero: the null pivot, fixed later as in eq. (43).
    """
    eq_names = [e.name for e in system.equations]
    cand = {v: [eq_names[k] for k, r in enumerate(rs) if _admissible(P[r, system.slice(v)], rtol)]
            for v in system.dependent}
    pivots = {v: eq_names.index(e) for v, e in match_pivots(system.dependent, cand).items()}
    match_eq = {k: v for v, k in pivots.items()}
    free = [k for k in range(len(rs)) if k not in match_eq]
    for v in system.dependent:
        if v in pivots:
            continue
        size = system.sizes[v]
        fit = [k for k in free if rs[k].stop - rs[k].start == size]
        if not fit:
            raise SingularPivotError(
                f"GEROME-B: no equation can pivot variable {v} (size {size}); free equations: "
                f"{', '.join(eq_names[k] for k in free) or 'none'}")
        pivots[v] = fit[0]
        free.remove(fit[0])
    return pivots


def _fix_null_pivot(system, P, rs, pivots, v, rtol, trace):
    """Fill the null pivot of variable ``v`` (eq. 43).

    Row ``h`` (the pivot row of ``v``) has no admissible block for ``v``. Eliminate from it, in
    variable order, the blocks of other dependent variables using their own pivot rows
    (``row_h -= P_hj P_kj^{-1} row_k``), until the block of ``v`` becomes admissible. On the FGM
    (33) this is the paper's three steps: ``-G`` x row (25), ``-G K_c`` x row (19),
    ``+G K_c`` x row (14).
    """
    h = pivots[v]
    rh = rs[h]
    eq_names = [e.name for e in system.equations]
    for _ in range(4 * len(system.dependent)):
        if _admissible(P[rh, system.slice(v)], rtol):
            return
        for j in system.dependent:
            if j == v:
                continue
            cj = system.slice(j)
            if not np.any(np.abs(P[rh, cj]) > 0):
                continue
            k = pivots[j]
            piv = P[rs[k], cj]
            if not _admissible(piv, rtol):
                continue
            P[rh] -= P[rh, cj] @ np.linalg.solve(piv, P[rs[k]])
            P[rh, cj] = 0.0
            trace.fixes.append((eq_names[h], eq_names[k], j))
            break
        else:
            break
    if not _admissible(P[rh, system.slice(v)], rtol):
        raise SingularPivotError(
            f"GEROME-B: equation {eq_names[h]} {system.equations[h].ref} gives no full-rank pivot for {v} "
            "even after eliminating the other dependent variables (eq. 43)")


def gerome_b(system: BlockSystem, *, rtol: float = 1e-10, return_trace: bool = False):
    """Canonical form by GEROME-B (Algorithm 1) on the block structure of ``system``.

    Pivots follow Definition 1 (square, full rank, one per block row and column, never on an input
    column); a null pivot is fixed as in eq. (43); then for each pivot ``h``:
    ``row_h <- P_hh^{-1} row_h`` (second Gauss operation, eq. 41) and, for every other row ``k``,
    ``row_k <- row_k - P_kh row_h`` (third operation, eq. 42). The rows are finally permuted
    (first operation, eq. 40) so that dependent variables appear in order, giving ``[I, C]``.
    """
    P = system.A.copy()
    rs = system.row_slices()
    trace = GeromeTrace()
    pivots = _assign_pivots(system, P, rs, rtol)
    for v in system.dependent:
        if not _admissible(P[rs[pivots[v]], system.slice(v)], rtol):
            _fix_null_pivot(system, P, rs, pivots, v, rtol, trace)
    eq_names = [e.name for e in system.equations]
    trace.pivots = {v: eq_names[k] for v, k in pivots.items()}
    for v in system.dependent:                       # Algorithm 1
        h = rs[pivots[v]]
        cv = system.slice(v)
        piv = P[h, cv]
        if not _admissible(piv, rtol):
            raise SingularPivotError(
                f"GEROME-B: pivot of {v} in equation {eq_names[pivots[v]]} became singular during elimination")
        P[h] = np.linalg.solve(piv, P[h])            # M^2(Δ = P_hh^{-1})
        for k, rk in enumerate(rs):
            if rk == h:
                continue
            lam = P[rk, cv].copy()
            if np.any(lam):
                P[rk] -= lam @ P[h]                  # M^3(Λ = -P_kh)
    dep, ind = _dep_ind_columns(system)
    order = np.concatenate([np.arange(P.shape[0])[rs[pivots[v]]] for v in system.dependent])
    Pc = P[order]                                    # M^1: rows in the order of the variables
    C = Pc[:, ind]
    off = np.abs(Pc[:, dep] - np.eye(len(dep))).max() if len(dep) else 0.0
    if off > 1e-6 * max(1.0, np.abs(C).max()):
        raise SingularPivotError(f"GEROME-B did not reach the canonical form (max |A_d - I| = {off:.3g})")
    cf = CanonicalForm(system, C, _coef_dict(system, C), "GEROME-B (Algorithm 1)", float("nan"))
    return (cf, trace) if return_trace else cf
