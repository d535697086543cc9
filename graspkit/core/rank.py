"""Numerical rank decisions with explicit tolerances and reported margins.

A singular value ``s_k`` of ``M`` counts as non-zero when ``s_k > rtol * s_max`` (``s_max`` the
largest singular value, or a given ``scale``); every decision records its threshold, the smallest
kept and the largest dropped singular value and the margin between them (:class:`RankDecision`).
Used by every rank, null-space and range computation of the package (``core.solve``,
``analysis.subspaces``, ``analysis.properties``, the vectorised ``batch.fast``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import lapack

#: Default relative tolerance of every rank decision (singular values below ``rtol * s_max`` are 0).
#: Looser than the rounding of the paper's printed synergy (74) (≈5e-7 relative), tight enough for
#: double precision on well-scaled grasps.
DEFAULT_RTOL: float = 1e-5

#: A rank decision whose margin is below this factor is reported as "near the tolerance".
NEAR_FACTOR: float = 100.0

#: Condition number above which a solve is reported as unreliable.
COND_WARN: float = 1e10


@dataclass(frozen=True)
class RankDecision:
    """The outcome of one numerical rank decision, with its margin.

    Attributes:
        rank: number of singular values above the threshold.
        size: number of singular values considered (min of the matrix dimensions, or the number of
            columns for null-space decisions).
        rtol: relative tolerance used; threshold: ``rtol * s_max`` (absolute).
        sigma_kept: smallest singular value counted as non-zero (``inf`` if none).
        sigma_dropped: largest singular value counted as zero (``0`` if none).
        margin: ``min(sigma_kept / threshold, threshold / sigma_dropped)``; ``inf`` when nothing
            is close. Values >= 100 are comfortable; below that see :attr:`near`.
        label: what was decided (for reports), e.g. ``"rank A"``.
    """

    rank: int
    size: int
    rtol: float
    threshold: float
    sigma_kept: float
    sigma_dropped: float
    margin: float
    label: str = ""

    @property
    def near(self) -> bool:
        """True when the decision is within a factor :data:`NEAR_FACTOR` of the tolerance."""
        return self.margin < NEAR_FACTOR

    def to_dict(self) -> dict:
        return {"label": self.label, "rank": self.rank, "size": self.size, "rtol": self.rtol,
                "threshold": self.threshold, "sigma_kept": _finite_or_none(self.sigma_kept),
                "sigma_dropped": self.sigma_dropped, "margin": _finite_or_none(self.margin),
                "near": self.near}

    def __str__(self) -> str:
        m = "inf" if not np.isfinite(self.margin) else f"{self.margin:.3g}"
        return f"{self.label or 'rank'} = {self.rank}/{self.size} (margin x{m}{', NEAR tolerance' if self.near else ''})"


def _finite_or_none(x: float):
    return float(x) if np.isfinite(x) else None


def decide_rank(s: np.ndarray, rtol: float = DEFAULT_RTOL, *, size: int | None = None,
                scale: float | None = None, label: str = "") -> RankDecision:
    """Rank decision on singular values ``s`` (descending).

    ``scale`` replaces ``s[0]`` as the reference magnitude (use it to decide the rank of a
    sub-block relative to the whole matrix it was cut from).
    """
    sl = np.asarray(s, dtype=float).reshape(-1).tolist()
    size = len(sl) if size is None else size
    ref = (sl[0] if sl else 0.0) if scale is None else float(scale)
    thr = rtol * ref if ref > 0.0 else 0.0
    # decide_ranks' rule for one row, on Python floats (a few us instead of a dozen array
    # operations; tests/test_fast_paths.py checks that both agree)
    if not thr > 0.0:
        return RankDecision(0, size, rtol, thr, np.inf, 0.0, np.inf, label)
    rank = sum(1 for v in sl if v > thr)
    kept = sl[rank - 1] if rank else np.inf
    dropped = sl[rank] if rank < len(sl) else 0.0
    margin = min(kept / thr, thr / dropped if dropped > 0 else np.inf)
    out = object.__new__(RankDecision)     # RankDecision(...) without the frozen __init__'s per-field setattr
    out.__dict__.update(rank=rank, size=size, rtol=rtol, threshold=thr, sigma_kept=float(kept),
                        sigma_dropped=float(dropped), margin=float(margin), label=label)
    return out


def decide_ranks(s: np.ndarray, thr) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The rank decision of :func:`decide_rank` for every row of ``s`` (N x m, each row descending) at
    once: ``(rank, margin, sigma_kept, sigma_dropped)``, arrays of length N.

    ``thr`` is the absolute threshold (``rtol`` times the reference magnitude), a scalar or one per
    row; ``s_k > thr`` counts. The margin is ``min(sigma_kept / thr, thr / sigma_dropped)`` (inf
    where a side is empty). A row with ``thr <= 0`` (reference magnitude 0) has rank 0 and margin inf.
    Used by :func:`decide_rank` and by the vectorised batch path (:mod:`graspkit.batch.fast`).
    """
    s = np.atleast_2d(np.asarray(s, dtype=float))
    N, m = s.shape
    thr = np.broadcast_to(np.asarray(thr, dtype=float), (N,))
    valid = thr > 0
    rank = np.where(valid, (s > thr[:, None]).sum(axis=1), 0)
    idx = np.arange(N)
    with np.errstate(divide="ignore", invalid="ignore"):
        kept = np.where(rank > 0, s[idx, np.clip(rank - 1, 0, max(m - 1, 0))] if m else np.inf, np.inf)
        dropped = np.where(valid & (rank < m), s[idx, np.clip(rank, 0, max(m - 1, 0))] if m else 0.0, 0.0)
        m_keep = np.where(rank > 0, kept / np.where(valid, thr, 1.0), np.inf)
        m_drop = np.where(dropped > 0, thr / np.where(dropped > 0, dropped, 1.0), np.inf)
    margin = np.where(valid, np.minimum(m_keep, m_drop), np.inf)
    return rank.astype(np.int64), margin, kept, dropped


def svd_rank(M: np.ndarray, rtol: float = DEFAULT_RTOL, *, label: str = "", scale: float | None = None):
    """Full SVD ``M = U diag(s) V^T`` and the rank decision. Returns ``(U, s, Vt, decision)``."""
    M = np.atleast_2d(np.asarray(M, dtype=float))
    if M.size == 0:
        return (np.zeros((M.shape[0], M.shape[0])), np.zeros(0), np.eye(M.shape[1]),
                RankDecision(0, 0, rtol, 0.0, np.inf, 0.0, np.inf, label))
    U, s, Vt = lapack.svd(M, full_matrices=True)
    return U, s, Vt, decide_rank(s, rtol, label=label, scale=scale)


def null_space(M: np.ndarray, rtol: float = DEFAULT_RTOL, *, label: str = "null space",
               scale: float | None = None) -> tuple[np.ndarray, RankDecision]:
    """Orthonormal basis (columns) of ``N(M)`` and the rank decision that fixed its dimension."""
    M = np.atleast_2d(np.asarray(M, dtype=float))
    m, k = M.shape
    if M.size == 0 or m < k:
        _, _, Vt, dec = svd_rank(M, rtol, label=label, scale=scale)
    else:                              # all of V is in the thin SVD; no m x m U
        _, s, Vt = lapack.svd(M, full_matrices=False)
        dec = decide_rank(s, rtol, label=label, scale=scale)
    return Vt[dec.rank:].T.copy(), dec


def range_basis(M: np.ndarray, rtol: float = DEFAULT_RTOL, *, label: str = "range",
                scale: float | None = None) -> tuple[np.ndarray, RankDecision]:
    """Orthonormal basis (columns) of ``range(M)`` and the rank decision."""
    M = np.atleast_2d(np.asarray(M, dtype=float))
    if not M.size:
        U, _, _, dec = svd_rank(M, rtol, label=label, scale=scale)
        return U[:, :dec.rank].copy(), dec
    U, s, _ = lapack.svd(M, full_matrices=False)     # the rank <= min(m, n) columns of U are in the thin SVD
    dec = decide_rank(s, rtol, label=label, scale=scale)
    return U[:, :dec.rank].copy(), dec


