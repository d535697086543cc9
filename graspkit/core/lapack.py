"""Small dense LAPACK calls with little overhead (the matrices of one grasp are 3x3 to 40x40).

``numpy.linalg`` spends more time checking and wrapping its arguments than LAPACK spends on a
6x6 matrix; the analysis of one grasp makes about a dozen such calls. These wrappers call
SciPy's LAPACK (``scipy.linalg.lapack``, imported on first use) directly on float64 arrays and
behave like the ``numpy.linalg`` function they name: the same LAPACK routine (``gesv``,
``gesdd``, ``syevd`` on the lower triangle), the same results up to the last bits of the BLAS
build, ``numpy.linalg.LinAlgError`` where numpy raises it, and numpy itself for anything else
(stacks, empty or non-finite arrays, a routine that does not converge).
"""

from __future__ import annotations

import numpy as np

_LAPACK = None


def _lapack():
    global _LAPACK
    if _LAPACK is None:
        from scipy.linalg import lapack

        _LAPACK = lapack
    return _LAPACK


def solve(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``numpy.linalg.solve(a, b)`` for a square 2-D ``a`` and a 2-D ``b``: LU with partial
    pivoting (``dgesv``); ``LinAlgError`` for an exactly singular ``a``."""
    if a.ndim != 2 or b.ndim != 2 or not a.size or not b.size:
        return np.linalg.solve(a, b)
    _, _, x, info = _lapack().dgesv(a, b)
    return x if info == 0 else np.linalg.solve(a, b)     # numpy decides (and raises) otherwise


def singular_values(a: np.ndarray) -> np.ndarray:
    """``numpy.linalg.svd(a, compute_uv=False)`` of a 2-D ``a`` (``dgesdd``), descending."""
    if a.ndim != 2 or not a.size:
        return np.linalg.svd(a, compute_uv=False)
    _, s, _, info = _lapack().dgesdd(a, compute_uv=0)
    return s if info == 0 else np.linalg.svd(a, compute_uv=False)


def eigvalsh(a: np.ndarray) -> np.ndarray:
    """``numpy.linalg.eigvalsh(a)`` of a 2-D symmetric ``a`` (lower triangle, ``dsyevd``), ascending."""
    if a.ndim != 2 or not a.size:
        return np.linalg.eigvalsh(a)
    w, _, info = _lapack().dsyevd(a, compute_v=0, lower=1)
    return w if info == 0 else np.linalg.eigvalsh(a)
