"""Scaling of the FGM for unit-free rank decisions (every rank decision in graspkit uses it).

The FGM mixes units (N/m next to N*m/rad, forces next to lengths), also inside one variable (u: m
and rad; w: N and N*m). Its columns are split into **unit-homogeneous groups** (:func:`unit_groups`:
translation/rotation of u and w, force/moment components of f, C_h, C_o from the contact labels,
one group for every other variable) and its rows likewise (an equation named after a variable of
its size is split like it). **Curtis–Reid scaling** on the spectral norms of the resulting blocks
(:func:`curtis_reid`) gives row and column scales such that every non-zero block of
``D_r A D_c`` has a typical size of one (:func:`group_scales`). A change of unit of any group —
including one that rescales an equation — shifts its scale by exactly that factor, so every rank
decision and margin is independent of the units chosen; rotating the scene or permuting contacts
leaves the block norms unchanged.

Used by :func:`graspkit.core.solve.solution_space` and :func:`graspkit.core.solve.canonical_form` (rank of
``A``, ``A_d``), :mod:`graspkit.analysis.properties` (ranks of ``R_f``, ``R_u``, ``C_g``),
:mod:`graspkit.analysis.subspaces` (the closures) and the batch fast path (which precomputes it per grasp);
:func:`grasp_matrix_scales` / :func:`jacobian_scales` do the same for G and J (their rank margins
in the report, and the squeeze preload's pseudo-inverse of G).

Round-off blocks: a block that is round-off (Q and U of 1e-15 when a squeeze cancels on one rigid
body) would be scaled up to unit size here and make a full-rank FGM look rank deficient. The block
norms alone cannot tell such blocks apart (the graph of blocks has few cycles: dropping the noise or
dropping as many genuine blocks fits the rest equally well), so round-off is set to exactly zero
where it arises, against the magnitude of the terms it came from
(:func:`graspkit.kinematics.grasp.drop_roundoff`).
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from . import lapack
from .fgm import BLOCK_SOURCES, BlockSystem
from .memo import remember

#: Unit-homogeneous component groups of the spatial (6) and planar (3) object twists / wrenches.
_OBJECT_GROUPS = {6: (slice(0, 3), slice(3, 6)), 3: (slice(0, 2), slice(2, 3))}


def _contact_groups(labels: Sequence[str], n: int) -> tuple[np.ndarray, ...]:
    """Force (fx, fy, fz) and moment (mx, my, mz) components of the contact constraints, from the
    labels ``"<contact>.<component>"``; one group when the labels do not name components."""
    if len(labels) != n:
        return (np.arange(n),)
    kinds = []
    for lab in labels:
        comp = str(lab).rsplit(".", 1)[-1]
        if comp not in ("fx", "fy", "fz", "mx", "my", "mz"):
            return (np.arange(n),)
        kinds.append(comp[0])
    out = tuple(np.array([i for i, k in enumerate(kinds) if k == kind], dtype=int) for kind in ("f", "m"))
    return tuple(g for g in out if g.size)


def unit_groups(system: BlockSystem) -> dict:
    """variable -> tuple of index arrays (into the variable's block): its unit-homogeneous components.

    ``u``, ``w``: ``(x, y, z | rx, ry, rz)`` spatial, ``(x, y | θz)`` planar (by size 6 / 3);
    ``f``, ``C_h``, ``C_o``: force / moment components (translation / rotation for the contact
    frame displacements) from ``lin.f_labels`` (``"thumb.fx"``, ``"c1.mz"``; see
    :func:`graspkit.kinematics.contacts.component_labels`); every other variable is one group.
    """
    lin = system.lin
    labels = tuple(getattr(lin, "f_labels", ()) or ()) if lin is not None else ()
    key = (tuple((v.name, v.size) for v in system.variables), labels)
    out = _UNIT_MEMO.get(key)
    if out is None:                     # memoised by sizes and labels (read-only index arrays)
        out = {}
        for v in system.variables:
            n = v.size
            if v.name in ("u", "w") and n in _OBJECT_GROUPS:
                out[v.name] = tuple(np.arange(n)[s] for s in _OBJECT_GROUPS[n])
            elif v.name in ("f", "C_h", "C_o") and n:
                out[v.name] = _contact_groups(labels, n)
            else:
                out[v.name] = (np.arange(n),)
            for g in out[v.name]:
                g.setflags(write=False)
        remember(_UNIT_MEMO, key, out)
    return dict(out)


_UNIT_MEMO: dict = {}


def scaling_groups(system: BlockSystem) -> tuple[list, list]:
    """Row groups and column groups (absolute index arrays into ``A``) of the group scaling.

    Columns: the :func:`unit_groups` of every variable, in variable order. Rows: an equation named
    after a variable of the same size (its pivot: (25) ``f``, (8) ``w``, (19) ``C_h``, (14)
    ``C_o``, ...) is split like that variable; other equations are one group.
    """
    groups = unit_groups(system)
    cols = []
    for v in system.variables:
        s = system.slice(v.name)
        base = np.arange(s.start, s.stop)
        cols += [base[g] for g in groups[v.name] if g.size]
    rows = []
    sizes = system.sizes
    for rs, eq in zip(system.row_slices(), system.equations):
        base = np.arange(rs.start, rs.stop)
        if eq.name in groups and sizes[eq.name] == base.size:
            rows += [base[g] for g in groups[eq.name] if g.size]
        else:
            rows.append(base)
    return rows, cols


def _design_pinv(pattern: tuple, n_rows: int, n_cols: int) -> np.ndarray:
    """:func:`curtis_reid_operator` of a block pattern ``((h, g), ...)``, memoised (the pattern of
    an FGM depends on its structure, not on its numbers; read-only result)."""
    key = (pattern, n_rows, n_cols)
    P = _PINV_MEMO.get(key)
    if P is None:
        P = curtis_reid_operator(list(pattern), n_rows, n_cols)
        P.setflags(write=False)
        remember(_PINV_MEMO, key, P)
    return P


_PINV_MEMO: dict = {}


def curtis_reid(entries: Sequence[tuple[int, int, float]], n_rows: int, n_cols: int) -> tuple[np.ndarray, np.ndarray]:
    """Curtis–Reid scaling on block norms: ``(ρ, γ)`` minimising ``Σ (log N_hg − ρ_h − γ_g)^2`` over
    the non-zero blocks ``entries = [(h, g, log N_hg), ...]`` (minimum-norm least squares).

    ``exp(ρ_h + γ_g)`` is the typical size of block (h, g); a change of unit of a column group
    (or a rescaled row group) shifts its ``γ`` (``ρ``) by exactly the log of the factor, up to a
    common shift of ρ against γ, which does not change any decision. The minimum-norm solution is
    ``pinv(M) b`` with ``M`` the 0/1 design matrix of the pattern, memoised per pattern.
    """
    if not len(entries):
        return np.zeros(n_rows), np.zeros(n_cols)
    P = _design_pinv(tuple((h, g) for h, g, _ in entries), n_rows, n_cols)
    x = P @ np.array([e[2] for e in entries])
    return x[:n_rows], x[n_rows:]


def curtis_reid_operator(blocks: Sequence[tuple[int, int]], n_rows: int, n_cols: int) -> np.ndarray:
    """The linear map ``P`` ((n_rows + n_cols) x len(blocks)) of the Curtis–Reid solution: ``(ρ; γ) = P b``
    for the log norms ``b`` of the non-zero blocks ``(h, g)`` — the pseudo-inverse of the design
    matrix (a 1 in the columns of ``ρ_h`` and ``γ_g`` per block), i.e. the minimum-norm least squares.

    The scales are linear in the log block norms, which the batch path uses to update them when only
    the synergy blocks change (:mod:`graspkit.batch.fast`)."""
    M = np.zeros((len(blocks), n_rows + n_cols))
    for i, (h, g) in enumerate(blocks):
        M[i, h] = 1.0
        M[i, n_rows + g] = 1.0
    return np.linalg.pinv(M) if len(blocks) else np.zeros((n_rows + n_cols, 0))


class _Blocks:
    """The row and column groups of ``A`` (each row / column in at most one group), with the group
    and the local index inside it of every row and column: the non-zero and the (rectangular-)
    diagonal blocks are then found from the non-zero entries of ``A`` alone (linear in them)."""

    def __init__(self, rows: Sequence[np.ndarray], cols: Sequence[np.ndarray], shape: tuple[int, int]):
        self.rows = [np.asarray(r, dtype=int) for r in rows if len(r)]
        self.cols = [np.asarray(c, dtype=int) for c in cols if len(c)]
        self.rid = [h for h, r in enumerate(rows) if len(r)]
        self.cid = [g for g, c in enumerate(cols) if len(c)]
        # group (-1: none) and local index of each row / column of A
        self.rgroup, self.rloc = self._membership(self.rows, shape[0])
        self.cgroup, self.cloc = self._membership(self.cols, shape[1])

    @staticmethod
    def _membership(groups: list, n: int) -> tuple[np.ndarray, np.ndarray]:
        group, loc = np.full(n, -1), np.zeros(n, dtype=int)
        for k, idx in enumerate(groups):
            group[idx] = k
            loc[idx] = np.arange(len(idx))
        return group, loc

    def norms(self, A: np.ndarray) -> list:
        """``[(h, g, |A_hg|_2)]`` of the non-zero blocks (h, g: indices into the original groups)."""
        if not self.rows or not self.cols:
            return []
        i, j = np.nonzero(A)
        gi, gj = self.rgroup[i], self.cgroup[j]
        keep = (gi >= 0) & (gj >= 0)
        i, j, gi, gj = i[keep], j[keep], gi[keep], gj[keep]
        v = np.abs(A[i, j])
        ng = len(self.cols)
        flat = gi * ng + gj
        absmax, offmax = np.zeros(len(self.rows) * ng), np.zeros(len(self.rows) * ng)
        np.maximum.at(absmax, flat, v)               # |A| of each block
        off = self.rloc[i] != self.cloc[j]
        np.maximum.at(offmax, flat[off], v[off])     # |A| off each block's diagonal
        absmax, any_off = absmax.reshape(len(self.rows), ng), offmax.reshape(len(self.rows), ng) > 0
        hs, gs = np.nonzero(absmax)
        hs, gs = hs.tolist(), gs.tolist()
        vals = absmax[hs, gs].tolist()          # diagonal blocks: the largest |entry|, exactly
        # the other blocks: sqrt of the largest eigenvalue of the smaller Gram (B B^T or B^T B),
        # one batched eigvalsh per Gram size
        by_size: dict = {}
        for k in np.nonzero(any_off[hs, gs])[0].tolist():
            h, g = hs[k], gs[k]
            B = A[np.ix_(self.rows[h], self.cols[g])]
            Gm = B @ B.T if B.shape[0] <= B.shape[1] else B.T @ B
            by_size.setdefault(Gm.shape[0], []).append((k, Gm))
        for items in by_size.values():
            lam = np.linalg.eigvalsh(np.array([Gm for _, Gm in items]))[:, -1]
            for (k, _), val in zip(items, lam.tolist()):
                vals[k] = max(val, 0.0) ** 0.5
        return [(self.rid[h], self.cid[g], val) for h, g, val in zip(hs, gs, vals)]


def block_entries(A: np.ndarray, rows: Sequence[np.ndarray], cols: Sequence[np.ndarray]) -> list:
    """``[(h, g, log |A[rows_h, cols_g]|_2)]`` for the non-zero blocks, in row-major block order.

    Exact for (rectangular-)diagonal blocks (identities, diagonal stiffnesses: the largest
    ``|entry|``); the others from the largest eigenvalue of the smaller Gram ``B B^T`` or ``B^T B``
    (relative accuracy of a few ulps, as the SVD's largest singular value).
    """
    return [(h, g, float(np.log(v))) for h, g, v in _Blocks(rows, cols, A.shape).norms(A)]


_LAYOUT_MEMO: dict = {}
_ONE_ZERO = np.array([1.0, 0.0])
_ONE_ZERO.setflags(write=False)


class _GroupedLayout:
    """The blocks ``A[rows_h, cols_g]`` of :func:`scaling_groups` that the equations can fill (a
    block of no equation's variable is zero in every matrix of the structure), gathered in one
    ``take`` from the equations' blocks laid end to end (row-major, in the order of
    :func:`_block_list`; so ``A`` itself is not needed) — for an FGM of
    :func:`~graspkit.core.fgm.build_fgm`, from the Linearization's matrices its blocks are made of
    (:data:`~graspkit.core.fgm.BLOCK_SOURCES`; the sign of a block changes no norm) and its
    identity blocks' norms fixed once: block after block, each row-major (a
    block's segment, reshaped, is ``A[np.ix_(rows_h, cols_g)]`` entry for entry), with a 0/1 mask of
    the entries off each block's diagonal. The largest ``|entry|`` of every block, and of its
    off-diagonal part, are then one ``maximum.reduceat`` each over that vector, instead of a pass
    over the non-zeros of ``A`` and one gather per block."""

    def __init__(self, rows: Sequence[np.ndarray], cols: Sequence[np.ndarray], shape: tuple[int, int],
                 source: np.ndarray, constants: tuple[int, np.ndarray] | None = None):
        """``source``: the place of each entry of ``A`` in the values (-1: none); with
        ``constants = (base, c)``, the values from ``base`` on are always ``c``: a block of constants
        alone that is (rectangular-)diagonal (an identity) has its norm fixed here."""
        rows = [np.asarray(r, dtype=int) for r in rows]
        cols = [np.asarray(c, dtype=int) for c in cols]
        take, off, starts, self.blocks, fixed, live = [], [], [], [], [], []
        base, constants = (None, None) if constants is None else constants
        k = 0
        for h, r in enumerate(rows):
            for g, c in enumerate(cols):
                if not len(r) or not len(c):
                    continue
                src = source[np.ix_(r, c)].ravel()
                if not np.any(src >= 0):
                    continue
                o = (np.arange(len(r))[:, None] != np.arange(len(c))[None, :]).ravel()
                if base is not None and np.all(src >= base):
                    vals = np.abs(constants[src - base])
                    if not np.any(vals[o]):              # an identity (or zero): |B|_2 = max |entry|
                        self.blocks.append((h, g, -1, len(r), len(c)))
                        fixed.append(float(vals.max()))
                        continue
                take.append(src)
                off.append(o)
                live.append(len(self.blocks))
                self.blocks.append((h, g, k, len(r), len(c)))
                fixed.append(0.0)
                starts.append(k)
                k += len(r) * len(c)
        take = np.concatenate(take) if take else np.zeros(0, dtype=int)
        self.partial = bool(np.any(take < 0))           # a block partly outside the equations' blocks
        self.take = np.where(take < 0, 0, take)
        self.zero = take < 0
        self.off = np.concatenate(off).astype(float) if off else np.zeros(0)
        self.starts = np.asarray(starts, dtype=int)
        self.fixed = np.asarray(fixed, dtype=float)     # the norm of each fixed block (0: computed)
        self.live = np.asarray(live, dtype=int)         # the blocks computed, in block order
        for a in (self.take, self.zero, self.off, self.starts, self.fixed, self.live):
            a.setflags(write=False)

    def block_norms(self, values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(nonzero, norms)``: which of :attr:`blocks` are non-zero (a bool array) and their
        ``|A_hg|_2`` (in block order), from ``values`` (the equations' blocks laid end to end): the
        numbers of :meth:`_Blocks.norms` (the same block entries in the same order go into every
        Gram). The largest ``|entry|`` of a (rectangular-)diagonal block, exactly; else the square
        root of the largest eigenvalue of its smaller Gram (``B B^T`` or ``B^T B``)."""
        if not self.blocks:
            return np.zeros(0, dtype=bool), np.zeros(0)
        top = self.fixed.copy()
        if self.live.size:
            v = values.take(self.take)
            if self.partial:
                v[self.zero] = 0.0
            a = np.abs(v)
            top[self.live] = np.maximum.reduceat(a, self.starts)
            a *= self.off
            grams = self.live[np.maximum.reduceat(a, self.starts) > 0.0].tolist()
        else:
            grams = []
        nonzero = top > 0.0
        # not (rectangular-)diagonal: |B|_2 from its Gram; the FGM repeats blocks (J and -J^T, S and
        # -S^T, G and G_t^T): a Gram equal to one already seen (the same bytes) has the same eigenvalues
        seen: dict = {}
        for i in grams:
            _, _, k, nr, nc = self.blocks[i]
            B = v[k:k + nr * nc].reshape(nr, nc)
            Gm = B @ B.T if nr <= nc else B.T @ B
            val = seen.get(key := Gm.tobytes())
            if val is None:                      # one dsyevd per Gram (numpy's stacked call costs more)
                val = seen[key] = max(float(lapack.eigvalsh(Gm)[-1]), 0.0) ** 0.5
            top[i] = val
        return nonzero, top[nonzero]

    def norms(self, values: np.ndarray) -> list:
        """``[(h, g, |A_hg|_2)]`` of the non-zero blocks, in row-major block order (:meth:`block_norms`)."""
        nonzero, vals = self.block_norms(values)
        blocks = [b for b, nz in zip(self.blocks, nonzero.tolist()) if nz]
        return [(h, g, val) for (h, g, *_), val in zip(blocks, vals.tolist())]


def _block_list(system: BlockSystem) -> list:
    """The equations' blocks in order (equation after equation, each in its ``blocks`` order)."""
    return [b for eq in system.equations for b in eq.blocks.values()]


def _layout(system: BlockSystem) -> tuple:
    """(rows, cols, _GroupedLayout, row group of each row, column group of each column) of
    ``system``, memoised by what :func:`scaling_groups` reads (variables, equation names and sizes,
    labels) and by the variables each equation has a block of; for an FGM of
    :func:`~graspkit.core.fgm.build_fgm`, by the structure key it records in ``system.derived``."""
    derived = system.derived
    hit = derived.get("core.scaling.layout")
    if hit is not None:
        return hit
    key = derived.get("core.fgm.structure")
    if key is None:
        lin = system.lin
        labels = tuple(getattr(lin, "f_labels", ()) or ()) if lin is not None else ()
        key = (tuple((v.name, v.size) for v in system.variables),
               tuple((eq.name, eq.rows, tuple(eq.blocks)) for eq in system.equations), labels)
    hit = _LAYOUT_MEMO.get(key)
    if hit is None:
        rows, cols = scaling_groups(system)
        r, c = system.shape
        rg, cg = np.full(r, -1), np.full(c, -1)
        for h, idx in enumerate(rows):
            rg[idx] = h
        for g, idx in enumerate(cols):
            cg[idx] = g
        source = np.full((r, c), -1)                   # entry of A -> its place in the values
        tags = derived.get(BLOCK_SOURCES) if system.lin is not None else None
        if tags is not None and len(tags) != sum(len(eq.blocks) for eq in system.equations):
            tags = None                                # (not build_fgm's equations)
        k, names, where = 0, [], {}
        if tags is not None:                           # the values: the Linearization's matrices laid end to end, then 1, 0
            for name, _ in tags:
                if name is not None and name not in where:
                    where[name] = k
                    names.append(name)
                    k += np.size(getattr(system.lin, name))
            one = k
        i = 0
        for rs, eq in zip(system.row_slices(), system.equations):
            for name in eq.blocks:
                cs = system.slice(name)
                nr, nc = rs.stop - rs.start, cs.stop - cs.start
                if tags is None:                       # the blocks laid end to end
                    source[rs, cs] = np.arange(k, k + nr * nc).reshape(nr, nc)
                    k += nr * nc
                elif tags[i][0] is None:               # an identity: 1 on the diagonal, 0 off it
                    source[rs, cs] = np.where(np.eye(nr, nc, dtype=bool), one, one + 1)
                else:                                  # (minus) the matrix or its transpose
                    tr = tags[i][1]
                    pos = where[tags[i][0]] + np.arange(nr * nc).reshape((nc, nr) if tr else (nr, nc))
                    source[rs, cs] = pos.T if tr else pos
                i += 1
        # (rho; gamma; 0)[index] gives the log scale of each row, then of each column (0: no group)
        n = len(rows) + len(cols)
        index = np.concatenate([np.where(rg >= 0, rg, n), np.where(cg >= 0, len(rows) + cg, n)])
        hit = (rows, cols, _GroupedLayout(rows, cols, (r, c), source, None if tags is None else (one, _ONE_ZERO)),
               rg, cg, index, {}, None if tags is None else tuple(names))
        remember(_LAYOUT_MEMO, key, hit)
    derived["core.scaling.layout"] = hit
    return hit


def _layout_values(system: BlockSystem, names: tuple | None) -> np.ndarray:
    """The values the :class:`_GroupedLayout` of ``system`` gathers from: the equations' blocks laid
    end to end, or for an FGM of :func:`~graspkit.core.fgm.build_fgm` (``names``: the
    Linearization's matrices its blocks are made of) those matrices, then 1 and 0 (identity blocks)."""
    if names is None:
        return np.concatenate(_block_list(system), axis=None, dtype=float)
    lin = system.lin
    return np.concatenate([getattr(lin, n) for n in names] + [_ONE_ZERO], axis=None, dtype=float)


def group_scales(system: BlockSystem) -> tuple[np.ndarray, np.ndarray]:
    """``(D_r, D_c)``: row and column scales with ``diag(D_r) A diag(D_c)`` of unit typical block size.

    Curtis–Reid on the spectral norms of the unit-homogeneous blocks of ``A`` (:func:`curtis_reid`
    on :func:`scaling_groups`): ``D_r = exp(-ρ)``, ``D_c = exp(-γ)``. Computed every call; use
    :func:`equilibration` for the cached value.
    """
    rows, cols, blocks, _, _, index, pinvs, names = _layout(system)
    nonzero, vals = blocks.block_norms(_layout_values(system, names))
    n = len(rows) + len(cols)
    x = np.zeros(n + 1)                           # (rho; gamma; 0)
    if vals.size:
        P = pinvs.get(key := nonzero.tobytes())   # curtis_reid's operator, per pattern of this layout
        if P is None:
            pattern = tuple((h, g) for (h, g, *_), nz in zip(blocks.blocks, nonzero.tolist()) if nz)
            P = pinvs[key] = _design_pinv(pattern, len(rows), len(cols))
        x[:n] = P @ np.log(vals)
    d = np.exp(-x)[index]
    r = system.shape[0]
    return d[:r], d[r:]


def equilibration(system: BlockSystem) -> tuple[np.ndarray, np.ndarray]:
    """:func:`group_scales` of ``system``, computed once per matrix ``A`` (kept in
    ``system.derived``, which the systems of :meth:`~graspkit.core.fgm.BlockSystem.with_inputs` share)."""
    key = "core.scaling.equilibration"
    if key not in system.derived:
        system.derived[key] = group_scales(system)
    return system.derived[key]


def column_scales(system: BlockSystem) -> np.ndarray:
    """``d = 1 / D_c`` (one per component of ``y``): ``exp(γ_g)`` of the component's column group;
    the equilibrated variables are ``ỹ = d * dy``."""
    return 1.0 / equilibration(system)[1]


# ------------------------------------------------------------------------------------------------
# the same scaling for the kinematic matrices G and J (rank margins, squeeze preload)
def object_groups(n: int) -> tuple[np.ndarray, ...]:
    """Unit groups of an object twist / wrench of size ``n`` (6: translation | rotation, 3 planar:
    x, y | θz); one group for other sizes."""
    return tuple(np.arange(n)[s] for s in _OBJECT_GROUPS[n]) if n in _OBJECT_GROUPS else (np.arange(n),)


def contact_groups(labels: Sequence[str], n: int) -> tuple[np.ndarray, ...]:
    """Force / moment (for J: translation / rotation) components of the ``n`` contact constraints."""
    return _contact_groups(labels, n)


def _index(group: np.ndarray) -> slice | np.ndarray:
    """A slice for a contiguous ascending group (a view, no gather), else the index array."""
    g = np.asarray(group, dtype=int)
    if g.ndim == 1 and g.size and int(g[-1]) - int(g[0]) + 1 == g.size and bool((np.diff(g) == 1).all()):
        return slice(int(g[0]), int(g[-1]) + 1)
    return g


def _block(M: np.ndarray, r: slice | np.ndarray, c: slice | np.ndarray) -> np.ndarray:
    """``M[np.ix_(rows_h, cols_g)]`` (C-contiguous) for groups given by :func:`_index`."""
    if isinstance(r, slice) or isinstance(c, slice):
        return np.ascontiguousarray(M[r][:, c])
    return M[r[:, None], c]


class BlockPlan:
    """The non-empty row and column groups of a ``shape`` matrix as indices (:func:`_index`), and
    where each row's / column's scale comes from in ``exp(-(ρ; γ; 0))`` (``rmap``, ``cmap``: the
    entry of its group, the last, 1, for none), for :func:`planned_block_scales`; built once per
    group layout (:func:`block_plan`)."""

    __slots__ = ("shape", "n_rows", "n_cols", "rows", "cols", "rmap", "cmap")

    def __init__(self, shape: tuple[int, int], rows: Sequence[np.ndarray], cols: Sequence[np.ndarray]):
        self.shape = tuple(shape)
        self.n_rows, self.n_cols = len(rows), len(cols)
        self.rows = [(h, _index(r)) for h, r in enumerate(rows) if len(r)]
        self.cols = [(g, _index(c)) for g, c in enumerate(cols) if len(c)]
        none = self.n_rows + self.n_cols
        self.rmap, self.cmap = np.full(self.shape[0], none), np.full(self.shape[1], none)
        for h, r in self.rows:
            self.rmap[r] = h
        for g, c in self.cols:
            self.cmap[c] = self.n_rows + g
        for m in (self.rmap, self.cmap):
            m.setflags(write=False)


def block_plan(shape: tuple[int, int], rows: Sequence[np.ndarray], cols: Sequence[np.ndarray]) -> BlockPlan:
    """The :class:`BlockPlan` of the groups ``rows`` / ``cols`` (each row / column in at most one)
    of a ``shape`` matrix."""
    return BlockPlan(shape, rows, cols)


def _small_block_tops(M: np.ndarray, plan: BlockPlan) -> tuple[tuple, list]:
    """The norms of :func:`block_entries` of a small matrix with few groups (G, J: 2 x 2 blocks at
    most), block by block: ``(((h, g), ...), [N_hg, ...])`` for the non-zero blocks, the same
    numbers (the largest ``|entry|`` of a (rectangular-)diagonal block, else the square root of the
    largest eigenvalue of the same smaller Gram, gathered the same way) without the scatter over
    the non-zeros of ``M``, whose set-up costs more than these blocks' arithmetic. Groups must be
    disjoint (every row / column in at most one group), as :func:`block_entries` requires.
    A block is a C-contiguous copy of ``M[rows_h][:, cols_g]`` (a contiguous group is sliced,
    another gathered: the same array); its Gram's eigenvalues come from numpy's own ``eigvalsh``
    kernel (:func:`graspkit.core.lapack.eigvalsh_stack`: the bits of ``numpy.linalg.eigvalsh``, no
    SciPy: ``validate``'s preload check scales G, tests/test_import_contract.py)."""
    pattern, tops = [], []
    for h, r in plan.rows:
        for g, c in plan.cols:
            B = _block(M, r, c)
            nz = np.count_nonzero(B)
            if not nz:
                continue
            d = B.diagonal()
            if nz <= d.size and nz == np.count_nonzero(d):      # (rectangular-)diagonal: the largest |entry|
                top = float(np.abs(d).max())
            else:
                Gm = B @ B.T if B.shape[0] <= B.shape[1] else B.T @ B
                top = max(float(lapack.eigvalsh_stack(Gm)[-1]), 0.0) ** 0.5
            pattern.append((h, g))
            tops.append(top)
    return tuple(pattern), tops


def planned_block_scales(M: np.ndarray, plan: BlockPlan) -> tuple[np.ndarray, np.ndarray]:
    """:func:`block_scales` of ``M`` on a :class:`BlockPlan` of its groups (the caller's, memoised):
    :func:`curtis_reid`'s ``(ρ, γ)`` (its memoised operator times the log norms, taken at once),
    then ``exp(-ρ_h)`` / ``exp(-γ_g)`` spread over the groups' rows / columns by the plan's maps."""
    M = np.asarray(M, dtype=float)
    if M.shape != plan.shape:
        raise ValueError(f"a block plan of a {plan.shape} matrix used on one of shape {M.shape}")
    pattern, tops = _small_block_tops(M, plan)
    n = plan.n_rows + plan.n_cols
    e = np.ones(n + 1)                                  # exp(-(ρ; γ)), then 1 for no group
    if pattern:
        np.exp(-(_design_pinv(pattern, plan.n_rows, plan.n_cols) @ np.log(tops)), out=e[:n])
    return e[plan.rmap], e[plan.cmap]


def block_scales(M: np.ndarray, rows: Sequence[np.ndarray], cols: Sequence[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """``(d_r, d_c)`` with ``diag(d_r) M diag(d_c)`` of unit typical block size: :func:`curtis_reid`
    on the spectral norms of the blocks ``M[rows_h, cols_g]`` (:func:`block_entries`' numbers, block by
    block: meant for the few blocks of G and J; the FGM's go through :func:`group_scales`)."""
    return planned_block_scales(M, block_plan(np.shape(M), rows, cols))


def grasp_matrix_scales(G: np.ndarray, f_labels: Sequence[str]) -> tuple[np.ndarray, np.ndarray]:
    """:func:`block_scales` of ``G`` (nw x c): rows the force / moment components of ``w``,
    columns the force / moment components of ``f`` (from the contact labels)."""
    nw, c = np.shape(G)
    return block_scales(G, object_groups(nw), contact_groups(f_labels, c))


def jacobian_scales(J: np.ndarray, f_labels: Sequence[str]) -> tuple[np.ndarray, np.ndarray]:
    """:func:`block_scales` of ``J`` (c x nq): rows the translation / rotation components of the
    contact constraints (the labels' force / moment components), columns the joints (one group,
    as ``q`` in the FGM)."""
    c, nq = np.shape(J)
    return block_scales(J, contact_groups(f_labels, c), (np.arange(nq),))


def scaled_pinv(M: np.ndarray, dr: np.ndarray, dc: np.ndarray) -> np.ndarray:
    """``diag(d_c) (diag(d_r) M diag(d_c))^+ diag(d_r)``: the pseudo-inverse of ``M`` in the metric of
    its group scaling. Unlike ``M^+`` it does not change with the units: a change of unit of a row
    or column group rescales the result exactly like the unknowns."""
    Ms = dr[:, None] * np.asarray(M, dtype=float) * dc[None, :]
    return dc[:, None] * np.linalg.pinv(Ms) * dr[None, :]
