"""The reference (full) path of ``graspkit batch``: one candidate at a time through ``build_fgm`` ->
:func:`graspkit.analysis.subspaces.decompose` -> Find-X; the fast path (:mod:`graspkit.batch.fast`)
must give the same rows.
"""

from __future__ import annotations

import numpy as np

from ..core.fgm import build_fgm
from ..core.linearization import Linearization
from ..core.rank import DEFAULT_RTOL, NEAR_FACTOR, svd_rank
from ..core.solve import find_x, solution_space
from .fast import DIM_COLUMNS, RESULT_COLUMNS, _synergy_params

__all__ = ["evaluate_full"]

# ================================================================================================
# Full (reference) path
# ================================================================================================

def evaluate_full(lin: Linearization, S: np.ndarray, *, Ks=None, Sigma=None, rtol: float = DEFAULT_RTOL) -> dict:
    """The same row as :func:`evaluate_fast` for one candidate, by the full FGM machinery.

    ``build_fgm(soft_synergy)`` -> :func:`graspkit.analysis.subspaces.decompose` (method ``svd``; its scaled
    null space gives the closures) -> Find-X on that basis for the unit synergy responses
    (``R_f``, ``R_u`` of the canonical form).
    """
    from ..analysis.subspaces import decompose, scaled_null_space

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


