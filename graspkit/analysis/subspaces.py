"""Task subspaces of the solution space Γ (paper §5), their RREF and SVD computation (§6), and
input recovery (§9: kinematic displacements and squeezes).

Every solution ``dy = Γ x`` of the Fundamental Grasp Equation ``A dy = 0`` (33) is classified by
which variables vanish. Write ``N(Z) = {dy ∈ N(A) : dv = 0 for v ∈ Z}`` (the *closure* of the
zero set ``Z``) and ``d(Z) = dim N(Z)``. The decomposition (56) of Γ is

=================== =============================== ======== ======================================
name                conditions                      eq.      dimension
=================== =============================== ======== ======================================
external            w = *                           (50)     d(∅) − d(w)
pure_squeeze        w = 0, u = 0, f = *             (51)     d(w,u) − d(w,u,f)
spurious_squeeze    w = 0, f = *, u = * (rest)      (52)     d(w) − d(w,u) − d(w,f) + d(w,u,f)
kinematic           w = 0, f = 0, u = *             (53)     d(w,f) − d(w,f,u)
redundant           w = 0, f = 0, u = 0, q = *      (54)     d(w,f,u) − d(w,f,u,q)
internal_other      w = f = u = q = 0               (56)     d(w,f,u,q)   (first column of (56))
external_structural w = *, f = *, τ* = 0, q* = 0    (55/61)  d(Z_a) − d(Z_a ∪ {w})
=================== =============================== ======== ======================================

The internal space ``N(w)`` (49) is the direct sum of the sum ``N(w,u) + N(w,f)`` (whose
intersection is ``N(w,u,f)``) and the spurious squeezes, so the first six rows add up to
``dim Γ``. The spurious squeezes are the internal solutions that are *not* a pure squeeze plus a
kinematic displacement: a complement, every non-zero element of which has ``f ≠ 0`` and ``u ≠ 0``.
Each subspace's basis is a complement of the smaller closure in the larger one, chosen by SVD as
the directions along which the distinguishing variable responds most.

**External structural forces** (55, 61): ``Z_a`` are the actuation-level variables, which must be
held fixed: ``soft_synergy`` (η, σ_r) as in (55); ``eigengrasp`` (η, σ) per (61);
``rigid`` and ``elastic`` (τ, q) per §9.1.1 ("impose the nullity of δq and δτ"). For ``elastic``
this is the same subspace as (τ, q_r), because (27) ``τ + K_q q − K_q q_r = 0`` with ``K_q``
nonsingular makes any two of (τ, q, q_r) zero imply the third. The subspace is a *part of* the
external one, not a further term of the direct sum. For another actuation pass ``actuation=``.

**Scaling.** The variables have different units (N, m, rad, N·m), and some mix units *inside*
one variable: ``u`` and ``w`` are ``[x, y, z | rx, ry, rz]`` (planar ``[x, y | θz]``), ``f``,
``C_h``, ``C_o`` hold forces (translations) and, for soft-finger / complete contacts, moments
(rotations) (read from ``lin.f_labels``, e.g. ``"thumb.fx"``, ``"c1.mz"``). On a hand-sized grasp
(lever arms ~0.03 m) moments and forces differ by ~30x, and a scaling per whole variable reports
false near decisions (``rank Γ[w]`` of an input). So every scale is per *unit group*
(:func:`unit_groups`): the translation/rotation or force/moment components of a variable; one
group for the others (τ, q, q_r, η, σ, σ_r: joint and synergy spaces). The groups and the
scaling live in :mod:`graspkit.core.scaling`, shared with every other rank decision of graspkit.

Rank decisions are made on dimensionless quantities: (i) the columns of ``A`` are scaled per
column group by **Curtis–Reid scaling of the block norms** (:func:`graspkit.core.scaling.group_scales`): with row groups
(each equation split like the variable it is named after: (8) into force and moment rows, (25),
(19), (14) like f) and the non-zero block norms ``N_hg = |A_hg|_2``, ``(ρ, γ)`` minimise
``Σ (log N_hg − ρ_h − γ_g)^2`` (least squares, minimum norm), and ``ỹ_g = e^{γ_g} dy_g``. A
change of unit of any group — also one that rescales an equation, such as w's moments in N·mm,
which multiplies the moment rows of (8) — shifts ``ρ``/``γ`` by exactly the log of the factor, so
Γ̃ and every decision are unchanged (the common shift of ρ against γ is a global factor). (ii) Γ̃,
an orthonormal basis of the scaled null space, is cut into group blocks ``Γ̃_g`` and each is
divided by its spectral norm, so ``|Γ̃_g x| / |x| ≤ 1`` with equality for the null-space direction
along which the group responds most; (iii) a stacked block matrix has a direction counted as zero
when its singular value is below ``rtol`` (absolute, i.e. relative to that largest response),
``rtol = DEFAULT_RTOL`` of :mod:`graspkit.core.solve`. Block norms are invariant under rotations
within a group and permutations of contacts, so rotating the scene or reordering contacts leaves
every decision unchanged. Bases and inputs are reported back in the original units. The scales
depend on ``S`` only through ``|S|_2`` (the blocks ``-S^T`` of (31) and ``-S`` of (29)):
``γ = γ_0 + b log|S|_2``, which the batch fast path (:mod:`graspkit.batch.fast`) uses.

**The tolerance trap** (docs/paper_numbers.md §9.1): the printed synergy (74) leaves ``u`` of
relative size ≈ 1e-6 per unit ``σ_r`` (with the exact geometry); with ``DEFAULT_RTOL = 1e-5`` it is a
pure squeeze with a margin of ≈ 14 (flagged ``near``), with ``rtol < 1e-6`` a spurious squeeze.
(On the *printed* matrices (68)-(69) the printed S is an exact pure squeeze.)

Limits of the scaling: a change of units that is not diagonal per group (e.g. a non-uniform
change inside one group: x in mm, y in m) can move margins; so can a group that is not
unit-homogeneous (a hand with prismatic and revolute joints shares one τ/q group).

Two methods give the same decomposition: ``method="svd"`` (default: closures as null spaces of
stacked normalised blocks, dimensions from :func:`graspkit.core.rank.null_space` decisions) and
``method="rref"`` (the paper's §6 procedure, eqs. 57–60: ``rref([Γ_v^T | I])`` with an explicit
pivot tolerance, iterated on the variable of interest). They are compared in the tests.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from typing import Iterable, Mapping, Sequence

import numpy as np

from ..exceptions import ArgumentError
from ..core import lapack
from ..core.fgm import BlockSystem
from ..core.scaling import unit_groups
from ..core.rank import DEFAULT_RTOL, NEAR_FACTOR, RankDecision, decide_rank, null_space, svd_rank
from ..core.memo import remember
from ..core.solve import solution_space

#: Subspaces of the decomposition (56), in the order of its columns, then the external ones.
SUBSPACE_NAMES: tuple[str, ...] = ("internal_other", "pure_squeeze", "spurious_squeeze", "kinematic",
                                   "redundant", "external", "external_structural")

#: Actuation-level variables held fixed for the external structural forces (eqs. 55, 61, §9.1.1).
ACTUATION_LEVEL: dict[str, tuple[str, ...]] = {
    "rigid": ("tau", "q"),
    "elastic": ("tau", "q"),
    "soft_synergy": ("eta", "sigma_r"),
    "eigengrasp": ("eta", "sigma"),
}

#: name -> (conditions, equation, variable whose size normalises the displayed modes)
SUBSPACE_INFO: dict[str, tuple[str, str, str]] = {
    "internal_other": ("w = 0, f = 0, u = 0, q = 0 (completes the internal space)", "(56)", "y"),
    "pure_squeeze": ("w = 0, u = 0, f = *", "(51)", "f"),
    "spurious_squeeze": ("w = 0, f = *, u = * (internal, not pure squeeze + kinematic)", "(52)", "f"),
    "kinematic": ("w = 0, f = 0, u = *", "(53)", "u"),
    "redundant": ("w = 0, f = 0, u = 0, q = *", "(54)", "q"),
    "external": ("w = *", "(50)", "w"),
    "external_structural": ("w = *, f = *, actuation level = 0", "(55), (61)", "w"),
}


def actuation_variables(system: BlockSystem, actuation: Sequence[str] | None = None) -> tuple[str, ...]:
    """The actuation-level variables ``Z_a`` of (55)/(61) for ``system`` (see module docstring)."""
    if actuation is not None:
        bad = [n for n in actuation if n not in system.names]
        if bad:
            raise ArgumentError(f"actuation variables {bad} are not variables of this system ({', '.join(system.names)})")
        return tuple(actuation)
    if system.model in ACTUATION_LEVEL:
        return ACTUATION_LEVEL[system.model]
    if "eta" in system.names:
        return ("eta", "sigma_r") if "sigma_r" in system.names else ("eta", "sigma")
    return tuple(n for n in ("tau", "q") if n in system.names)


# ----------------------------------------------------------------------------------------------
# The scaled null space and the closures N(Z)
# ----------------------------------------------------------------------------------------------

@dataclass
class ScaledNullSpace:
    """Γ̃: orthonormal basis of the null space of the group-equilibrated FGM (see "Scaling").

    Attributes:
        system: the :class:`BlockSystem`.
        Gamma_scaled: Γ̃ (n x k), orthonormal, in equilibrated units ``ỹ = d * dy``.
        col_scale: variable -> per-component scales ``d_v`` (so ``dy_v = ỹ_v / col_scale[v]``).
        groups: variable -> its unit-homogeneous component groups (:func:`unit_groups`).
        block_norm: variable -> ``|Γ̃_g|_2`` of each of its groups (0 if the group vanishes on
            the whole null space).
        decision: rank decision of the FGM (from :func:`graspkit.core.solve.solution_space`).
        rtol: tolerance of every later rank decision.
    """

    system: BlockSystem
    Gamma_scaled: np.ndarray
    col_scale: dict
    block_norm: dict
    decision: RankDecision
    rtol: float
    groups: dict = field(default_factory=dict)
    _closures: dict = field(default_factory=dict, repr=False)

    @property
    def dim(self) -> int:
        return self.Gamma_scaled.shape[1]

    @cached_property
    def normalised(self) -> np.ndarray:
        """Γ̃ with every unit group ``Γ̃_g`` divided by ``|Γ̃_g|_2`` (n x k, read-only): the rows of
        :meth:`block` for every variable at once."""
        system = self.system
        scale = np.ones(self.Gamma_scaled.shape[0])       # |Γ̃_g|_2 of each row's group (1: vanishing group)
        for v in system.variables:
            rows = scale[system.slice(v.name)]
            groups = self.groups.get(v.name) or (np.arange(rows.shape[0]),)
            for g, nrm in zip(groups, self.block_norm[v.name]):
                if nrm > 0:
                    rows[g] = nrm
        b = self.Gamma_scaled / scale[:, None]
        b.setflags(write=False)
        return b

    @cached_property
    def slices(self) -> dict:
        """variable -> its rows of ``y`` (as :meth:`BlockSystem.slice`)."""
        return {n: self.system.slice(n) for n in self.system.names}

    @cached_property
    def y_scale(self) -> np.ndarray:
        """``d`` of every component of ``y`` (``dy = ỹ / d``), in the order of the variables."""
        return np.concatenate([self.col_scale[v.name] for v in self.system.variables])

    def block(self, name: str) -> np.ndarray:
        """Normalised block of ``name``: each unit group ``Γ̃_g`` divided by ``|Γ̃_g|_2`` (k columns)."""
        return self.normalised[self.system.slice(name)]

    def stacked(self, names: Iterable[str]) -> np.ndarray:
        names = list(names)
        if not names:
            return np.zeros((0, self.dim))
        if len(names) == 1:
            return self.block(names[0])
        return np.concatenate([self.block(n) for n in names])

    def to_y(self, X: np.ndarray) -> np.ndarray:
        """``dy`` (original units) of the null-space coordinates ``X`` (k x m)."""
        return (self.Gamma_scaled @ X) / self.y_scale[:, None]

    def closure(self, zero: Iterable[str]) -> "Closure":
        """``N(Z)`` for the zero set ``Z`` (cached): dimension, basis in coordinates, decision."""
        key = frozenset(zero)
        if key not in self._closures:
            names = [n for n in self.system.names if n in key]
            M = self.stacked(names)
            svd = None
            if M.shape[0] == 0:
                X = np.eye(self.dim)
                dec = RankDecision(0, 0, self.rtol, self.rtol, np.inf, 0.0, np.inf, "no constraint")
            else:
                X, dec, svd = _null_space_svd(M, self.rtol, f"rank Γ[{','.join(names)}]")
            self._closures[key] = Closure(tuple(names), X.shape[1], X, dec, svd)
        return self._closures[key]

    def dim_of(self, zero: Iterable[str]) -> int:
        return self.closure(zero).dim


@dataclass(frozen=True)
class Closure:
    """``N(Z)``: solutions with every variable of ``zero`` equal to zero."""

    zero: tuple[str, ...]
    dim: int
    X: np.ndarray               # basis in null-space coordinates (k x dim), orthonormal
    decision: RankDecision
    #: ``(s, Vt)`` of the SVD of the stacked normalised blocks that decided it (None: no constraint)
    svd: tuple | None = field(default=None, repr=False, compare=False)

    @property
    def margin(self) -> float:
        return self.decision.margin

    def to_dict(self) -> dict:
        return {"zero": list(self.zero), "dim": self.dim, "decision": self.decision.to_dict()}


def scaled_null_space(system: BlockSystem, rtol: float = DEFAULT_RTOL) -> ScaledNullSpace:
    """Γ̃ for ``system``: the orthonormal null basis of the group-scaled FGM from
    :func:`graspkit.core.solve.solution_space` (rank check included), and its group norms."""
    space = solution_space(system, rtol)
    Gs = space.scaled                                   # N(D_r A D_c), orthonormal, ỹ = dy / D_c
    d = 1.0 / space.col_scale
    groups = unit_groups(system)
    col_scale = {v.name: d[system.slice(v.name)] for v in system.variables}     # views of d (fresh)
    names, stacks, row_group = _group_layout(system, groups, Gs.shape[1])
    # |Γ̃_g|_2 of every group: the largest eigenvalue of the smaller Gram (B B^T, or B^T B for a
    # group of more rows than columns), one gather, one stacked product and one eigvalsh per size
    norm_of = [0.0] * len(names)
    padded = np.concatenate([Gs, np.zeros((1, Gs.shape[1]))])      # row -1: zeros (padding)
    for which, index, wide in stacks:
        P = padded[index]                               # (groups, rows, k)
        Gm = P @ P.transpose(0, 2, 1) if wide else P.transpose(0, 2, 1) @ P
        lam = lapack.eigvalsh_stack(Gm)[:, -1]
        for i, val in zip(which, lam.tolist()):
            norm_of[i] = max(val, 0.0) ** 0.5
    block_norm: dict = {v.name: () for v in system.variables}
    kept = [nrm if nrm > rtol else 0.0 for nrm in norm_of]
    for name, nrm in zip(names, kept):
        block_norm[name] += (nrm,)
    out = ScaledNullSpace(system, Gs, col_scale, block_norm, space.decision, rtol, groups)
    # its normalised rows (the property's numbers): each row over its group's norm, 1 for a
    # vanishing group or a row of no group
    scale = np.array([nrm if nrm > 0 else 1.0 for nrm in kept] + [1.0])[row_group]
    b = Gs / scale[:, None]
    b.setflags(write=False)
    out.__dict__["normalised"] = b
    return out


def _group_layout(system: BlockSystem, groups: dict, k: int) -> tuple[list, list, np.ndarray]:
    """The unit groups of Γ̃'s rows (k columns) for :func:`scaled_null_space`, memoised per FGM
    structure (else by the variables' sizes and the groups) and ``k``: ``(names, stacks,
    row_group)`` — the variable of each group in order; per Gram size ``(group numbers, row index
    (groups x rows), wide)``, ``wide`` when the Gram is ``B B^T`` (a group of at most ``k`` rows),
    the taller groups padded to one height by ``-1`` (a row of zeros, which leaves ``B^T B`` as it
    is); and the group of each row of Γ̃ (-1: none)."""
    structure = system.derived.get("core.fgm.structure")     # build_fgm's key (sizes, labels)
    if structure is not None:
        key = (structure, k)
    else:
        key = (tuple((v.name, v.size) for v in system.variables),
               tuple((n, tuple(tuple(g.tolist()) for g in gs)) for n, gs in groups.items()), k)
    hit = _GROUP_LAYOUT.get(key)
    if hit is None:
        names, rows = [], []
        for v in system.variables:
            base = np.arange(system.slice(v.name).start, system.slice(v.name).stop)
            for g in groups[v.name]:
                names.append(v.name)
                rows.append(base[g])
        by_size: dict = {}
        for i, r in enumerate(rows):
            if len(r) and k:
                by_size.setdefault(min(len(r), k) if len(r) <= k else ("tall", k), []).append(i)
        stacks = []
        for size, which in by_size.items():
            wide = size != ("tall", k)
            height = max(len(rows[i]) for i in which)
            index = np.full((len(which), height), -1)
            for j, i in enumerate(which):
                index[j, :len(rows[i])] = rows[i]
            index.setflags(write=False)
            stacks.append((tuple(which), index, wide))
        row_group = np.full(system.shape[1], -1)         # each row's group (-1: none)
        for i, r in enumerate(rows):
            row_group[r] = i
        row_group.setflags(write=False)
        hit = (names, stacks, row_group)
        remember(_GROUP_LAYOUT, key, hit)
    return hit


_GROUP_LAYOUT: dict = {}


def _null_space(M: np.ndarray, rtol: float, label: str) -> tuple[np.ndarray, RankDecision]:
    """:func:`graspkit.core.rank.null_space` of the stacked normalised blocks ``M`` (scale 1: the
    blocks have unit spectral norm), through :func:`graspkit.core.lapack.svd`: the full ``V`` when ``M`` has fewer rows
    than columns, the thin SVD otherwise."""
    return _null_space_svd(M, rtol, label)[:2]


def _null_space_svd(M: np.ndarray, rtol: float, label: str) -> tuple[np.ndarray, RankDecision, tuple | None]:
    """:func:`_null_space` and the SVD ``(s, Vt)`` it came from (None for an empty ``M``, or one of
    full column rank: at least as many rows as columns are first decided from the singular values
    alone, ``dgesdd`` without vectors at about half the cost, and a full column rank leaves an empty
    null space: no vectors needed)."""
    if M.size == 0:
        return (*null_space(M, rtol, scale=1.0, label=label), None)
    if M.shape[0] >= M.shape[1]:
        dec = decide_rank(lapack.singular_values(M), rtol, scale=1.0, label=label)
        if dec.rank == M.shape[1]:
            return np.zeros((M.shape[1], 0)), dec, None
    _, s, Vt = lapack.svd(M, full_matrices=M.shape[0] < M.shape[1])
    dec = decide_rank(s, rtol, scale=1.0, label=label)
    return Vt[dec.rank:].T.copy(), dec, (s, Vt)


# ----------------------------------------------------------------------------------------------
# RREF with an explicit pivot tolerance (§6, eq. 57)
# ----------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class RREFSplit:
    """Result of ``rref([M^T | I])`` (eqs. 57–59) on the rows of ``M^T`` (one per basis vector).

    ``Pi`` is the (invertible) row transformation: the first ``rank`` rows of ``Pi`` combine the
    basis vectors into the "external" part (``M`` non-zero, ``^1Γ_ext``), the others into the
    "internal" part (``M x = 0``, ``^1Γ_int``) (eq. 60). ``margin`` is
    ``min(smallest pivot / tol, tol / largest entry left)``, entries measured relative to the norm
    of their row of ``Pi`` (scaled partial pivoting).
    """

    rank: int
    Pi: np.ndarray
    pivots: tuple[int, ...]
    tol: float
    smallest_pivot: float
    largest_left: float
    margin: float

    @property
    def ext(self) -> np.ndarray:
        return self.Pi[:self.rank].T

    @property
    def int(self) -> np.ndarray:
        return self.Pi[self.rank:].T


def rref_split(M: np.ndarray, tol: float = DEFAULT_RTOL) -> RREFSplit:
    """Gauss–Jordan reduction of ``[M^T | I]`` with scaled partial pivoting and pivot tolerance.

    ``M`` (r x k) maps null-space coordinates to the (normalised) block of the variable of
    interest. A pivot is accepted when ``|entry| > tol * |row of Pi|``: the block's response is
    then above ``tol`` times the size of the combination.
    """
    M = np.atleast_2d(np.asarray(M, dtype=float))
    r, k = M.shape
    T = np.empty((k, r + k))           # [L | Pi]: L = M^T (one row per basis vector), Pi = I
    T[:, :r] = M.T
    T[:, r:] = np.eye(k)
    Pi = T[:, r:]
    rank, pivots, smallest = 0, [], np.inf
    for col in range(r):
        if rank == k:
            break
        P = Pi[rank:]
        scale = np.sqrt(np.add.reduce(P * P, axis=1))      # |row of Pi| (as np.linalg.norm)
        rel = np.abs(T[rank:, col]) / scale
        j = int(rel.argmax())
        if rel[j] <= tol:
            continue
        if j:
            row = T[rank].copy()
            T[rank] = T[rank + j]
            T[rank + j] = row
        smallest = min(smallest, float(rel[j]))
        T[rank] /= T[rank, col]
        fct = T[:, col].copy()                 # eliminate the column from every other row at once
        fct[rank] = 0.0                        # (a zero factor leaves its row as it is, up to the sign of 0)
        T -= fct[:, None] * T[rank]
        pivots.append(col)
        rank += 1
    L, Pi = T[:, :r], np.ascontiguousarray(Pi)
    if rank < k:
        scale = np.linalg.norm(Pi[rank:], axis=1)
        largest = float(np.max(np.abs(L[rank:]).max(axis=1) / scale)) if r else 0.0
    else:
        largest = 0.0
    m_keep = smallest / tol if rank else np.inf
    m_drop = tol / largest if largest > 0 else np.inf
    return RREFSplit(rank, Pi, tuple(pivots), tol, smallest, largest, min(m_keep, m_drop))


# ----------------------------------------------------------------------------------------------
# The decomposition (56)
# ----------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class Subspace:
    """One task subspace: basis of ``dy`` (columns, original units) and its inputs.

    Attributes:
        name, conditions, equation: see :data:`SUBSPACE_INFO`.
        dim: dimension. coords: its basis in the coordinates of Γ̃ (k x dim, orthonormal columns).
        basis: ``n x dim`` (columns are ``dy``), each column scaled so that its distinguishing
            variable (f, u, q or w) has largest entry +1 (computed from ``coords`` on first use).
        inputs: input variable -> ``size x dim`` matrix: the inputs (e.g. ``dw``, ``dq_r``,
            ``dsigma_r``) that produce each basis vector.
        margin: smallest margin of the rank decisions that fixed ``dim``; near: margin < 100.
        decisions: those decisions (labels, ranks, margins).
        space: the :class:`ScaledNullSpace` of ``coords``.
    """

    name: str
    conditions: str
    equation: str
    dim: int
    coords: np.ndarray
    margin: float
    decisions: tuple = ()
    variable_names: tuple = ()
    slices: dict = field(default_factory=dict, repr=False)
    space: ScaledNullSpace | None = field(default=None, repr=False, compare=False)

    @cached_property
    def basis(self) -> np.ndarray:
        n = self.space.Gamma_scaled.shape[0]
        if not self.dim:
            return np.zeros((n, 0))
        return _normalise_columns(self.space.system, self.space.to_y(self.coords), SUBSPACE_INFO[self.name][2])

    @cached_property
    def inputs(self) -> dict:
        return {n: self.basis[self.slices[n]] for n in self.space.system.inputs}

    @property
    def near(self) -> bool:
        return self.margin < NEAR_FACTOR

    def mode(self, i: int) -> dict:
        """Blocks (variable -> vector) of basis vector ``i``."""
        return {n: self.basis[s, i] for n, s in self.slices.items()}

    def to_dict(self, basis: bool = False) -> dict:
        out = {"name": self.name, "conditions": self.conditions, "equation": self.equation,
               "dim": self.dim, "margin": None if not np.isfinite(self.margin) else float(self.margin),
               "near": self.near}
        if basis:
            out["modes"] = [{"index": i,
                             "values": {n: v.tolist() for n, v in self.mode(i).items()},
                             "inputs": {n: m[:, i].tolist() for n, m in self.inputs.items()}}
                            for i in range(self.dim)]
        return out


@dataclass(frozen=True)
class Decomposition:
    """The decomposition (56) of the solution space of one :class:`BlockSystem`.

    ``subspaces[name]`` for every name in :data:`SUBSPACE_NAMES`; ``dims`` the dimensions;
    ``null_dim`` = dim Γ; ``warnings`` plain sentences (near decisions, inconsistencies).
    """

    system: BlockSystem
    method: str
    rtol: float
    null_dim: int
    subspaces: dict
    actuation: tuple
    warnings: tuple
    closures: tuple = ()

    @property
    def dims(self) -> dict:
        return {n: s.dim for n, s in self.subspaces.items()}

    @property
    def near(self) -> bool:
        return any(s.near for s in self.subspaces.values())

    def __getitem__(self, name: str) -> Subspace:
        return self.subspaces[name]

    def to_dict(self, bases: bool = False) -> dict:
        """Plain dict for JSON reports (``graspkit analyze``): dims, margins, warnings."""
        return {"model": self.system.model, "inputs": list(self.system.inputs), "method": self.method,
                "rtol": self.rtol, "null_dim": self.null_dim, "actuation_level": list(self.actuation),
                "scaling": "Curtis-Reid scaling of the unit-homogeneous blocks of A; Γ unit groups normalised to unit spectral norm",
                "dims": self.dims,
                "subspaces": {n: s.to_dict(basis=bases) for n, s in self.subspaces.items()},
                "near": self.near, "warnings": list(self.warnings)}



def _normalise_columns(system: BlockSystem, Y: np.ndarray, var: str) -> np.ndarray:
    """Scale each column so that its ``var`` block (whole vector if ``var == "y"``) has max entry +1
    (a column whose block vanishes: its largest entry overall; a zero column stays)."""
    if Y.shape[1] == 0:
        return Y.copy()
    part = Y if var == "y" else Y[system.slice(var)]
    if part.shape[0] == 0:
        part = Y
    mag = np.abs(part)
    j = np.argmax(mag, axis=0)                    # the first of equal magnitudes, as argmax
    cols = np.arange(Y.shape[1])
    lead = part[j, cols]
    if part is not Y and not np.all(lead):        # the block vanishes on a column: its whole vector
        whole = Y[np.argmax(np.abs(Y), axis=0), cols]
        lead = np.where(mag.max(axis=0) == 0, whole, lead)
    return Y / np.where(lead != 0, lead, 1.0)[None, :]


def _top_directions(M: np.ndarray, X: np.ndarray, m: int) -> tuple[np.ndarray, np.ndarray | None]:
    """The ``m`` directions of span(X) (orthonormal columns) along which ``M`` responds most, and
    the singular values of ``M X`` (descending, padded with zeros to one per column of ``X``);
    ``None`` instead of them when ``m == 0`` (nothing asked: no SVD)."""
    k = X.shape[1]
    if M.shape[0] == 0 or k == 0:
        return X[:, :max(m, 0)], np.zeros(k)
    if m == 0:
        return np.zeros((X.shape[0], 0)), None
    _, s, Vt = lapack.svd(M @ X, full_matrices=False)                         # m <= rank(M X) rows of Vt suffice
    s = np.concatenate([s, np.zeros(k - len(s))])
    return (X @ Vt[:m].T if m > 0 else np.zeros((X.shape[0], 0))), s


def _top_directions_of_svd(s: np.ndarray, Vt: np.ndarray, k: int, m: int) -> tuple[np.ndarray, np.ndarray | None]:
    """:func:`_top_directions` of ``M`` on the whole null space (``X = I``, k columns) from the SVD
    ``(s, Vt)`` of ``M`` already computed (a closure's): the same directions and singular values."""
    if m == 0:
        return np.zeros((k, 0)), None
    return Vt[:m].T.copy(), np.concatenate([s, np.zeros(k - len(s))])


def _complement_of_sum(X: np.ndarray, parts: Sequence[np.ndarray], m: int) -> np.ndarray:
    """``m`` directions of span(X) orthogonal to span(parts) (X orthonormal)."""
    if m <= 0:
        return np.zeros((X.shape[0], 0))
    P = np.hstack([p for p in parts if p.size] or [np.zeros((X.shape[0], 0))])
    if P.shape[1] == 0:
        return X[:, :m]
    U, s, _ = np.linalg.svd(X.T @ P, full_matrices=True)
    return X @ U[:, -m:]


def _make_subspace(space: ScaledNullSpace, name: str, X: np.ndarray, decisions) -> Subspace:
    """The subspace spanned by the null-space coordinates ``X`` (its basis in ``dy`` on first use)."""
    info = SUBSPACE_INFO[name]
    margins = [d.margin for d in decisions]
    margin = float(min(margins)) if margins else np.inf
    return Subspace(name, info[0], info[1], X.shape[1], X, margin, tuple(decisions), space.system.names,
                    space.slices, space)


def decompose(system: BlockSystem, method: str = "svd", rtol: float = DEFAULT_RTOL,
              actuation: Sequence[str] | None = None, space: ScaledNullSpace | None = None) -> Decomposition:
    """The decomposition (56) of the solution space of ``system`` (any actuation model).

    Args:
        system: a :class:`BlockSystem` (from :func:`graspkit.core.fgm.build_fgm` or custom); it must
            contain ``w``, ``u``, ``f`` and ``q``.
        method: ``"svd"`` (default) or ``"rref"`` (§6, eqs. 57–60).
        rtol: tolerance of every rank / pivot decision (see "Scaling" in the module docstring).
        actuation: actuation-level variables for the external structural forces (default: see
            :data:`ACTUATION_LEVEL`).
    """
    if method not in ("svd", "rref"):
        raise ValueError(f"method must be 'svd' or 'rref', got {method!r}")
    missing = [n for n in ("w", "u", "f", "q") if n not in system.names]
    if missing:
        raise ArgumentError(f"the decomposition (56) needs the variables w, u, f, q; missing: {', '.join(missing)}")
    space = scaled_null_space(system, rtol) if space is None else space
    act = actuation_variables(system, actuation)
    if method == "svd":
        return _decompose_svd(space, act)
    return _decompose_rref(space, act)


def _decompose_svd(space: ScaledNullSpace, act: tuple) -> Decomposition:
    system, k = space.system, space.dim
    c = space.closure
    C0 = c(())
    Cw, Cwu, Cwf, Cwuf, Cwufq = c(("w",)), c(("w", "u")), c(("w", "f")), c(("w", "u", "f")), c(("w", "u", "f", "q"))
    Ca, Caw = c(act), c(act + ("w",))
    warnings = []
    d_spur = Cw.dim - Cwu.dim - Cwf.dim + Cwuf.dim
    if d_spur < 0:
        warnings.append(f"inconsistent rank decisions: d(w) - d(w,u) - d(w,f) + d(w,u,f) = {d_spur} < 0; "
                        "the tolerance cuts through a cluster of singular values")
        d_spur = 0
    # each subspace: the directions of the larger closure along which its distinguishing variable
    # responds most; the same singular values check that they agree with the stacked decisions
    tops: dict = {}
    for name, var, outer, inner in (("pure_squeeze", "f", Cwu, Cwuf), ("kinematic", "u", Cwf, Cwuf),
                                    ("redundant", "q", Cwuf, Cwufq), ("external", "w", C0, Cw),
                                    ("external_structural", "w", Ca, Caw)):
        m = outer.dim - inner.dim
        if not outer.zero and inner.zero == (var,) and inner.svd is not None:
            X, s = _top_directions_of_svd(*inner.svd, k, m)    # M X = M (X = I): N(var)'s own SVD
        else:
            X, s = _top_directions(space.block(var), outer.X, m)
        if m and (s[m - 1] <= space.rtol or (outer.dim > m and s[m] > space.rtol)):
            warnings.append(f"{name}: nested and stacked rank decisions disagree near the tolerance")
        tops[name] = (X, [inner.decision] if name == "external" else [outer.decision, inner.decision])
    tops["internal_other"] = (Cwufq.X, [Cwufq.decision])
    tops["spurious_squeeze"] = (_complement_of_sum(Cw.X, [Cwu.X, Cwf.X], d_spur),
                                [Cw.decision, Cwu.decision, Cwf.decision, Cwuf.decision])
    subs = {name: _make_subspace(space, name, *tops[name]) for name in SUBSPACE_NAMES}
    warnings += _near_warnings(subs)
    return Decomposition(system, "svd", space.rtol, k, subs, act, tuple(warnings),
                         (C0, Cw, Cwu, Cwf, Cwuf, Cwufq, Ca, Caw))


def _near_warnings(subs: Mapping[str, Subspace]) -> list:
    out = []
    for n, s in subs.items():
        if s.near:
            worst = min(s.decisions, key=lambda d: d.margin)
            out.append(f"{n}: dimension {s.dim} decided within a factor {s.margin:.3g} of the tolerance "
                       f"({worst.label}: threshold {worst.threshold:.3g}, kept {worst.sigma_kept:.3g}, "
                       f"dropped {worst.sigma_dropped:.3g}); a looser or tighter rtol may change it")
    return out


def _rref_decision(split: RREFSplit, label: str) -> RankDecision:
    return RankDecision(split.rank, split.Pi.shape[0], split.tol, split.tol,
                        split.smallest_pivot if split.rank else np.inf, split.largest_left, split.margin, label)


def _rref_dims(space: ScaledNullSpace, act: tuple) -> dict:
    """The dimensions of :func:`_decompose_rref` (its ``dims``) without building the subspaces'
    bases: the same splits, counted (for the SVD / RREF cross-check of :func:`subspace_report`)."""
    return _decompose_rref(space, act, dims_only=True)


def _decompose_rref(space: ScaledNullSpace, act: tuple, dims_only: bool = False) -> Decomposition | dict:
    """The paper's §6 procedure: split Γ by ``rref([Γ_v^T | I])``, iterate on the internal part.
    With ``dims_only``: only the ``dims`` dict of the result."""
    system, k, tol = space.system, space.dim, space.rtol

    def split(X: np.ndarray, names: Sequence[str]):
        """(ext part, int part, decision) of span(X) for the variables ``names``."""
        M = space.stacked(names) @ X
        if X.shape[1] == 0:
            return X, X, RankDecision(0, 0, tol, tol, np.inf, 0.0, np.inf, f"rref Γ[{','.join(names)}]")
        sp = rref_split(M, tol)
        return X @ sp.ext, X @ sp.int, _rref_decision(sp, f"rref Γ[{','.join(names)}]")

    I = np.eye(k)
    Ew, Iw, dw = split(I, ["w"])                       # (58)-(60): external / internal
    _, Iwu, dwu = split(Iw, ["u"])                     # internal with u = 0
    P, Iwuf, dwuf = split(Iwu, ["f"])                  # pure squeeze / u = f = 0
    _, Iwf, dwf = split(Iw, ["f"])                     # internal with f = 0
    K, Iwfu, dwfu = split(Iwf, ["u"])                  # kinematic / f = u = 0
    R, Iwufq, dwufq = split(Iwuf, ["q"])               # redundant / f = u = q = 0
    _, Ia, da = split(I, list(act))                    # actuation level zero
    Es, _, das = split(Ia, ["w"])                      # external structural
    warnings = []
    if Iwuf.shape[1] != Iwfu.shape[1]:
        warnings.append(f"RREF: d(w,u,f) = {Iwuf.shape[1]} but d(w,f,u) = {Iwfu.shape[1]} (order of the "
                        "iteration changes a decision near the tolerance)")
    # spurious: complement of N(w,u) + N(w,f) in N(w): rank of [Iwu Iwf] by RREF on its columns
    both = np.hstack([Iwu, Iwf])
    if both.shape[1]:
        sp = rref_split(both / np.linalg.norm(both, axis=0), tol)
        r_sum = sp.rank
        dsum = _rref_decision(sp, "rref [N(w,u) N(w,f)]")
    else:
        r_sum, dsum = 0, RankDecision(0, 0, tol, tol, np.inf, 0.0, np.inf, "rref [N(w,u) N(w,f)]")
    d_spur = Iw.shape[1] - r_sum
    if dims_only:                  # the column counts of the bases below (in SUBSPACE_NAMES order)
        n = {"external": Ew, "pure_squeeze": P, "kinematic": K, "redundant": R, "internal_other": Iwufq,
             "external_structural": Es}
        return {name: max(d_spur, 0) if name == "spurious_squeeze" else n[name].shape[1] for name in SUBSPACE_NAMES}
    orth = lambda X: np.linalg.qr(X)[0] if X.shape[1] else X  # noqa: E731
    Xw = orth(Iw)
    spur = _complement_of_sum(Xw, [both], d_spur)
    subs = {
        "internal_other": _make_subspace(space, "internal_other", orth(Iwufq), [dw, dwu, dwuf, dwufq]),
        "pure_squeeze": _make_subspace(space, "pure_squeeze", P, [dw, dwu, dwuf]),
        "spurious_squeeze": _make_subspace(space, "spurious_squeeze", spur, [dw, dwu, dwf, dsum]),
        "kinematic": _make_subspace(space, "kinematic", K, [dw, dwf, dwfu]),
        "redundant": _make_subspace(space, "redundant", R, [dw, dwu, dwuf, dwufq]),
        "external": _make_subspace(space, "external", Ew, [dw]),
        "external_structural": _make_subspace(space, "external_structural", Es, [da, das]),
    }
    warnings += _near_warnings(subs)
    return Decomposition(system, "rref", tol, k, subs, act, tuple(warnings))


def compare_methods(system: BlockSystem, rtol: float = DEFAULT_RTOL) -> dict:
    """Dimensions by both methods: ``{"svd": dims, "rref": dims, "agree": bool}``."""
    space = scaled_null_space(system, rtol)
    a = decompose(system, "svd", rtol, space=space).dims
    b = decompose(system, "rref", rtol, space=space).dims
    return {"svd": a, "rref": b, "agree": a == b}


# ----------------------------------------------------------------------------------------------
# Input recovery: kinematic displacements (70)-(72), (80)-(82), squeezes (73)
# ----------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class Realization:
    """The inputs and the full ``dy`` that realise a desired value of some variables.

    Attributes:
        target: variable -> desired value; zero: variables held at zero.
        feasible: whether the target is reached (relative residual <= rtol).
        residual: ``|achieved - target|`` (least squares); relative_residual: divided by ``|target|``.
        values: variable -> block of ``dy`` (closest solution; minimum norm in Γ̃ coordinates).
        inputs: the system's input variables -> their values in ``dy``.
        free_dim: dimension of the solutions that leave the target and zero set unchanged
            (0: the realisation is unique).
        reason: sentence, empty when feasible.
    """

    target: dict
    zero: tuple
    feasible: bool
    residual: float
    relative_residual: float
    values: dict
    inputs: dict
    free_dim: int
    reason: str = ""
    decision: RankDecision | None = None

    def __getitem__(self, name: str) -> np.ndarray:
        return self.values[name]

    def to_dict(self) -> dict:
        return {"target": {k: np.asarray(v).tolist() for k, v in self.target.items()}, "zero": list(self.zero),
                "feasible": self.feasible, "residual": self.residual, "relative_residual": self.relative_residual,
                "values": {k: v.tolist() for k, v in self.values.items()},
                "inputs": {k: v.tolist() for k, v in self.inputs.items()},
                "free_dim": self.free_dim, "reason": self.reason}


def realize(system: BlockSystem, target: Mapping[str, object], zero: Sequence[str] = ("w", "f"),
            rtol: float = DEFAULT_RTOL, space: ScaledNullSpace | None = None) -> Realization:
    """Find ``dy ∈ N(A)`` with ``dv = 0`` for ``v ∈ zero`` and ``dv = target[v]``, by least squares.

    With ``zero=("w", "f")`` and ``target={"u": du}`` this is a kinematic grasp displacement (53),
    eqs. (70)–(72), (80)–(82); with ``zero=("w", "u")`` and ``target={"f": df}`` a pure squeeze
    (51). If the target is not reachable the closest solution is returned with
    ``feasible=False`` and the residual.
    """
    zero = tuple(zero)
    bad = [n for n in zero if n not in system.names]
    if bad:
        raise ArgumentError(f"variables {bad} held at zero are not variables of this system ({', '.join(system.names)})")
    space = scaled_null_space(system, rtol) if space is None else space
    clo = space.closure(zero)
    tnames = [n for n in system.names if n in target]
    unknown = [n for n in target if n not in system.names]
    if unknown:
        raise ArgumentError(f"target variables {unknown} are not variables of this system ({', '.join(system.names)})")
    clash = [n for n in tnames if n in zero]
    if clash:
        raise ArgumentError(f"variables {clash} are both targets and held at zero")
    tvec = []
    for n in tnames:
        v = np.atleast_1d(np.asarray(target[n], dtype=float)).ravel()
        if v.size != system.sizes[n]:
            raise ArgumentError(f"target {n}: expected {system.sizes[n]} values, got {v.size}")
        tvec.append(v)
    t = np.concatenate(tvec) if tvec else np.zeros(0)
    Yz = space.to_y(clo.X)                            # basis of N(Z) in original units
    rows = np.concatenate([np.arange(system.shape[1])[system.slice(n)] for n in tnames]) if tnames else np.zeros(0, int)
    M = Yz[rows]
    if clo.dim == 0 or M.size == 0:
        x = np.zeros(clo.dim)
        dec = None
        free = clo.dim
    else:
        U_, s, Vt, dec = svd_rank(M, rtol, label=f"rank of {','.join(tnames)} on N({','.join(zero)})")
        r = dec.rank
        x = Vt[:r].T @ ((U_[:, :r].T @ t) / s[:r]) if r else np.zeros(clo.dim)
        free = clo.dim - r
    y = Yz @ x
    achieved = y[rows] if len(rows) else np.zeros(0)
    res = float(np.linalg.norm(achieved - t))
    tn = float(np.linalg.norm(t))
    rel = res / tn if tn > 0 else res
    feasible = rel <= max(rtol, 1e-9) * 10
    reason = ""
    if not feasible:
        reason = (f"no solution with {', '.join(zero)} = 0 reaches the requested {', '.join(tnames)}: "
                  f"least-squares residual {res:.3g} ({rel:.3g} relative); N({','.join(zero)}) has dimension "
                  f"{clo.dim} and {', '.join(tnames)} spans only {0 if dec is None else dec.rank} of "
                  f"{len(t)} components there")
    vals = system.split(y)
    for n in zero:                                     # exact zeros where imposed
        vals[n] = np.zeros_like(vals[n])
    return Realization({n: target[n] for n in tnames}, zero, bool(feasible), res, rel, vals,
                       {n: vals[n] for n in system.inputs}, int(free), reason, dec)


def kinematic_displacement(system: BlockSystem, du, rtol: float = DEFAULT_RTOL, **kw) -> Realization:
    """Kinematic grasp displacement (53): the ``dy`` with ``dw = 0``, ``df = 0`` and ``du`` given."""
    return realize(system, {"u": du}, ("w", "f"), rtol, **kw)


def squeeze(system: BlockSystem, df, rtol: float = DEFAULT_RTOL, **kw) -> Realization:
    """Pure squeeze (51): the ``dy`` with ``dw = 0``, ``du = 0`` and ``df`` given (if reachable)."""
    return realize(system, {"f": df}, ("w", "u"), rtol, **kw)


def subspace_report(system: BlockSystem, rtol: float = DEFAULT_RTOL, method: str = "svd", *,
                    with_decomposition: bool = False):
    """For ``graspkit analyze``: dims and margins of the decomposition (56), both methods compared.

    ``subspaces`` also holds ``internal`` (N(w), eq. 49) first. With ``with_decomposition`` returns
    ``(Decomposition, dict)``. The same as :func:`subspace_summary` of :func:`decompose` plus
    ``methods_agree`` (and a warning when they disagree) from :func:`methods_cross_check`.
    """
    space = scaled_null_space(system, rtol)
    dec = decompose(system, method, rtol, space=space)
    out = subspace_summary(dec, space)
    out["methods_agree"], warning = methods_cross_check(dec, space)
    if warning:
        out["warnings"].append(warning)
    return (dec, out) if with_decomposition else out


def subspace_summary(dec: Decomposition, space: ScaledNullSpace) -> dict:
    """:meth:`Decomposition.to_dict` (no bases) with ``internal`` (N(w), eq. 49: dim, margin,
    near of the closure ``N(w)``, already decided) first in ``subspaces``; no new factorisation."""
    out = dec.to_dict(bases=False)
    cw = space.closure(("w",)).decision
    internal = {"name": "internal", "conditions": "w = 0", "equation": "(49)", "dim": int(space.dim_of(("w",))),
                "margin": float(cw.margin) if np.isfinite(cw.margin) else None, "near": bool(cw.near)}
    out["subspaces"] = {"internal": internal, **out["subspaces"]}
    return out


def methods_cross_check(dec: Decomposition, space: ScaledNullSpace) -> tuple[bool, str | None]:
    """Do the SVD and the RREF (§6) methods give the same dimensions of the decomposition ``dec``
    (made on ``space``)? ``(agree, warning or None)``. For an SVD decomposition only the RREF
    dimensions are computed (:func:`_rref_dims`: the same splits, no bases)."""
    if dec.method == "svd":
        other = _rref_dims(space, dec.actuation)
    else:
        other = decompose(dec.system, "svd", space.rtol, dec.actuation, space=space).dims
    agree = dec.dims == other
    return agree, None if agree else f"SVD and RREF subspace dimensions disagree: {dec.dims} vs {other}"
