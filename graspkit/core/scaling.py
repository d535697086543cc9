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

from .fgm import BlockSystem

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
    out = {}
    for v in system.variables:
        n = v.size
        if v.name in ("u", "w") and n in _OBJECT_GROUPS:
            out[v.name] = tuple(np.arange(n)[s] for s in _OBJECT_GROUPS[n])
        elif v.name in ("f", "C_h", "C_o") and n:
            out[v.name] = _contact_groups(labels, n)
        else:
            out[v.name] = (np.arange(n),)
    return out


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


def curtis_reid(entries: Sequence[tuple[int, int, float]], n_rows: int, n_cols: int) -> tuple[np.ndarray, np.ndarray]:
    """Curtis–Reid scaling on block norms: ``(ρ, γ)`` minimising ``Σ (log N_hg − ρ_h − γ_g)^2`` over
    the non-zero blocks ``entries = [(h, g, log N_hg), ...]`` (minimum-norm least squares).

    ``exp(ρ_h + γ_g)`` is the typical size of block (h, g); a change of unit of a column group
    (or a rescaled row group) shifts its ``γ`` (``ρ``) by exactly the log of the factor, up to a
    common shift of ρ against γ, which does not change any decision.
    """
    b = np.array([val for _, _, val in entries], dtype=float)
    x = curtis_reid_operator([(h, g) for h, g, _ in entries], n_rows, n_cols) @ b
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


def block_entries(A: np.ndarray, rows: Sequence[np.ndarray], cols: Sequence[np.ndarray]) -> list:
    """``[(h, g, log |A[rows_h, cols_g]|_2)]`` for the non-zero blocks."""
    out = []
    for h, r in enumerate(rows):
        Ar = A[r]
        for g, c in enumerate(cols):
            B = Ar[:, c]
            if B.size and np.any(B):
                out.append((h, g, float(np.log(_spectral_norm(B)))))
    return out


def _spectral_norm(B: np.ndarray) -> float:
    """``|B|_2``; exact shortcut for (rectangular-)diagonal blocks such as identities and stiffnesses."""
    d = np.diagonal(B)
    if np.count_nonzero(B) == np.count_nonzero(d):
        return float(np.abs(d).max())
    return float(np.linalg.norm(B, 2))


def group_scales(system: BlockSystem) -> tuple[np.ndarray, np.ndarray]:
    """``(D_r, D_c)``: row and column scales with ``diag(D_r) A diag(D_c)`` of unit typical block size.

    Curtis–Reid on the spectral norms of the unit-homogeneous blocks of ``A`` (:func:`curtis_reid`
    on :func:`scaling_groups`): ``D_r = exp(-ρ)``, ``D_c = exp(-γ)``. Computed every call; use
    :func:`equilibration` for the cached value.
    """
    A = system.A
    rows, cols = scaling_groups(system)
    rho, gamma = curtis_reid(block_entries(A, rows, cols), len(rows), len(cols))
    dr, dc = np.ones(A.shape[0]), np.ones(A.shape[1])
    for h, r in enumerate(rows):
        dr[r] = np.exp(-rho[h])
    for g, c in enumerate(cols):
        dc[c] = np.exp(-gamma[g])
    return dr, dc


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


def block_scales(M: np.ndarray, rows: Sequence[np.ndarray], cols: Sequence[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """``(d_r, d_c)`` with ``diag(d_r) M diag(d_c)`` of unit typical block size: :func:`curtis_reid`
    on the spectral norms of the blocks ``M[rows_h, cols_g]``: :func:`group_scales` of the FGM,
    and of G and J."""
    M = np.asarray(M, dtype=float)
    rho, gamma = curtis_reid(block_entries(M, rows, cols), len(rows), len(cols))
    dr, dc = np.ones(M.shape[0]), np.ones(M.shape[1])
    for h, r in enumerate(rows):
        dr[r] = np.exp(-rho[h])
    for g, c in enumerate(cols):
        dc[c] = np.exp(-gamma[g])
    return dr, dc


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
