"""One interpretable basis per task subspace, named: the modes that ``graspkit modes``, the viewer,
the figures and the Python API all show.

The subspaces come from :func:`graspkit.analysis.subspaces.decompose` (decomposition (56)); each
basis is then re-chosen where the paper does so (§9):

* **kinematic** grasp displacements with ``δu`` along the object axes, one axis at a time (eqs.
  70-72, 80-82, via :func:`~graspkit.analysis.subspaces.kinematic_displacement`), labelled
  ``δu_x = 1`` ...;
* **pure squeezes** as pairs of opposite forces along the line joining two contacts (Figure 6(d),
  via :func:`~graspkit.analysis.subspaces.squeeze`), longest pairs first, labelled ``pair c1-c4``;
* directions these do not reach, and the other subspaces (spurious squeeze, redundant motions,
  the rest of the internal space, external and external structural forces), from the
  decomposition's basis (each vector scaled so its distinguishing variable has largest entry +1).

A :class:`NamedMode` is one solution ``dy`` of the FGM (blocks by variable name) with a name such
as ``kinematic_1``, ``pure_squeeze_2``, ``spurious_squeeze_1``, ``redundant_1``. Units: the
blocks of ``dy`` in the FGM's units (N, N·m, m, rad).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from itertools import combinations

import numpy as np

from ..core.linearization import MOTION_AXES
from ..core.rank import DEFAULT_RTOL
from .subspaces import SUBSPACE_INFO, SUBSPACE_NAMES, decompose, kinematic_displacement, scaled_null_space, squeeze

__all__ = ["NamedMode", "named_modes", "MODE_TITLES", "contact_forces_world", "world_forces_to_f"]

#: subspace -> words for its modes (the paper's §5-6 names)
MODE_TITLES = {"internal_other": "other internal motion", "pure_squeeze": "pure squeeze",
               "spurious_squeeze": "spurious squeeze", "kinematic": "kinematic grasp displacement",
               "redundant": "redundant motion of the hand", "external": "external wrench response",
               "external_structural": "external structural force"}


@dataclass
class NamedMode:
    """One mode: ``values[var]`` is its block of ``dy``; ``kind`` its subspace (or ``response``)."""

    name: str
    kind: str
    label: str
    values: dict = field(default_factory=dict)

    def get(self, var: str, n: int = 0) -> np.ndarray:
        v = self.values.get(var)
        return np.zeros(n) if v is None else np.asarray(v, dtype=float)


def contact_forces_world(lin, f) -> np.ndarray:
    """World force vectors (p x 3) of contact-force components ``f`` (object contact frames)."""
    f = np.asarray(f, dtype=float).ravel()
    Rs = lin.reference.contact_rotations_world
    Bs = lin.reference.B
    out, k = [], 0
    for R, B in zip(Rs, Bs):
        n = B.shape[1]
        w = B @ f[k:k + n]
        out.append(R @ w[:3])
        k += n
    return np.array(out)


def world_forces_to_f(lin, F) -> np.ndarray:
    """Contact-force components (length c) of world force vectors ``F`` (p x 3), projected on the
    directions each contact model transmits."""
    parts = []
    for R, B, Fi in zip(lin.reference.contact_rotations_world, lin.reference.B, np.asarray(F, dtype=float)):
        w = np.concatenate([R.T @ Fi, np.zeros(3)])
        parts.append(B.T @ w)
    return np.concatenate(parts)


# ----------------------------------------------------------------------------------------------
def _independent(vecs: list[np.ndarray], v: np.ndarray, tol: float = 1e-6) -> bool:
    if np.linalg.norm(v) < 1e-12:
        return False
    if not vecs:
        return True
    M = np.column_stack(vecs + [v])
    s = np.linalg.svd(M / np.linalg.norm(M, axis=0), compute_uv=False)
    return s[-1] > tol


def _pair_candidates(lin) -> list[tuple[str, np.ndarray]]:
    """Opposite unit forces along the line of each pair of contacts (compressive), longest first,
    ties broken by the distance of the pair's midpoint from the palm origin."""
    ref = getattr(lin, "reference", None)
    if ref is None:
        return []                       # matrices without geometry: the decomposition's basis
    P = np.asarray(ref.contact_positions_world, dtype=float)
    names = list(lin.contact_names)
    cands = []
    for i, j in combinations(range(len(P)), 2):
        d = P[j] - P[i]
        L = np.linalg.norm(d)
        if L < 1e-12:
            continue
        F = np.zeros_like(P)
        F[i] = d / L
        F[j] = -d / L
        key = (-round(L, 6), float(np.linalg.norm((P[i] + P[j]) / 2)))
        cands.append((key, f"{names[i]}-{names[j]}", world_forces_to_f(lin, F)))
    cands.sort(key=lambda t: t[0])
    return [(lab, f) for _, lab, f in cands]


def _from_basis(sub, system):
    return [system.split(sub.basis[:, i]) for i in range(sub.dim)]


def _compressive(vals: dict, lin) -> dict:
    """``vals`` or its opposite, whichever pushes the contacts toward the object origin on the whole
    (a squeeze read as a squeeze); unchanged without contact geometry."""
    ref = getattr(lin, "reference", None)
    if "f" not in vals or ref is None:
        return vals
    F = contact_forces_world(lin, vals["f"])
    P = np.asarray(ref.contact_positions_world, dtype=float)
    inward = float(np.sum(F * (np.asarray(ref.object_pose)[:3, 3] - P)))
    return {k: -np.asarray(v) for k, v in vals.items()} if inward < 0 else vals


def named_modes(system, rtol: float | None = None, *, kinds=None, method: str = "svd", lin=None,
                dec=None) -> dict[str, NamedMode]:
    """The named basis of every task subspace of ``system`` (in ``kinds``, default all of
    :data:`~graspkit.analysis.subspaces.SUBSPACE_NAMES` in that order), as ``{name: NamedMode}``.
    ``lin`` defaults to ``system.lin`` (contact positions for the squeeze pairs)."""
    rtol = DEFAULT_RTOL if rtol is None else rtol
    lin = system.lin if lin is None else lin
    space = scaled_null_space(system, rtol)
    dec = decompose(system, method, rtol, space=space) if dec is None else dec
    kinds = tuple(kinds or SUBSPACE_NAMES)
    modes: dict[str, NamedMode] = {}
    nw = system.sizes["u"]
    axes = MOTION_AXES[3 if lin.planar else 6]

    if "kinematic" in kinds and dec["kinematic"].dim:
        found, us = [], []
        for j in range(nw):
            if len(found) == dec["kinematic"].dim:
                break
            e = np.zeros(nw)
            e[j] = 1.0
            r = kinematic_displacement(system, e, rtol, space=space)
            if r.feasible and _independent(us, r.values["u"]):
                found.append((f"δu_{axes[j]} = 1", r.values))
                us.append(r.values["u"])
        if len(found) < dec["kinematic"].dim:       # no axis-aligned displacement: decomposition basis
            for vals in _from_basis(dec["kinematic"], system):
                if len(found) < dec["kinematic"].dim and _independent(us, vals["u"]):
                    found.append(("kinematic grasp displacement", vals))
                    us.append(vals["u"])
        for k, (lab, vals) in enumerate(found, 1):
            modes[f"kinematic_{k}"] = NamedMode(f"kinematic_{k}", "kinematic", f"kinematic grasp displacement {lab}", vals)

    if "pure_squeeze" in kinds and dec["pure_squeeze"].dim:
        found, fs = [], []
        for lab, f in _pair_candidates(lin):
            if len(found) == dec["pure_squeeze"].dim:
                break
            r = squeeze(system, f, rtol, space=space)
            if r.feasible and _independent(fs, r.values["f"]):
                found.append((f"pair {lab}", r.values))
                fs.append(r.values["f"])
        for vals in _from_basis(dec["pure_squeeze"], system):
            vals = _compressive(vals, lin)
            if len(found) < dec["pure_squeeze"].dim and _independent(fs, vals["f"]):
                found.append(("", vals))
                fs.append(vals["f"])
        for k, (lab, vals) in enumerate(found, 1):
            modes[f"pure_squeeze_{k}"] = NamedMode(f"pure_squeeze_{k}", "pure_squeeze",
                                                   f"pure squeeze s{k}" + (f" ({lab})" if lab else ""), vals)

    for kind in SUBSPACE_NAMES:           # the others: the decomposition's basis
        if kind in kinds and kind not in ("kinematic", "pure_squeeze"):
            for k, vals in enumerate(_from_basis(dec[kind], system), 1):
                if kind == "spurious_squeeze":
                    vals = _compressive(vals, lin)
                modes[f"{kind}_{k}"] = NamedMode(f"{kind}_{k}", kind, f"{MODE_TITLES[kind]} {k}", vals)
    order = {k: i for i, k in enumerate(SUBSPACE_NAMES)}
    return dict(sorted(modes.items(), key=lambda kv: order[kv[1].kind]))
