"""Small dense LAPACK calls with little overhead (the matrices of one grasp are 3x3 to 40x40).

``numpy.linalg`` spends more time checking and wrapping its arguments than LAPACK spends on a
6x6 matrix; the analysis of one grasp makes about a dozen such calls. These wrappers call
SciPy's LAPACK (``scipy.linalg.lapack``, imported on first use) directly on float64 arrays and
behave like the ``numpy.linalg`` function they name: the same LAPACK routine (``gesdd``,
``syevd`` on the lower triangle, ``geqrf`` + ``orgqr``), the same results up to the last bits of
the BLAS build, and numpy itself for anything else (stacks, empty arrays, a routine that does not
converge, which numpy then reports). Linear solves are numpy's own LU (its ``gesv`` gives the
reports' last digits; SciPy's differs there on some 20 x 20 systems): :func:`solve_nonsingular`
calls numpy's solve kernel directly for a matrix already known to be regular.
"""

from __future__ import annotations

import numpy as np

_LAPACK = None
try:                                      # numpy.linalg.solve's kernel (the same LU, bit for bit)
    from numpy.linalg import _umath_linalg as _UMATH
    _UMATH.solve
except (ImportError, AttributeError):     # pragma: no cover - another numpy layout: the public solve
    _UMATH = None
try:                                      # numpy.errstate(all="ignore") for one call, without the context manager
    from numpy._core._multiarray_umath import _make_extobj
    from numpy._core._ufunc_config import _extobj_contextvar as _EXTOBJ
    _QUIET = _make_extobj(all="ignore")
except (ImportError, AttributeError, TypeError):     # pragma: no cover - another numpy layout: numpy.errstate
    _EXTOBJ = _QUIET = None


def _lapack():
    global _LAPACK
    if _LAPACK is None:
        from scipy.linalg import lapack

        _LAPACK = lapack
    return _LAPACK


def _quietly(kernel, *args, signature: str):
    """``kernel(*args, signature=signature)`` (one of numpy's linalg gufuncs) with floating-point
    errors ignored for this one call: ``numpy.errstate(all="ignore")`` without the context manager
    (numpy's own error-state context variable)."""
    token = _EXTOBJ.set(_QUIET)
    try:
        return kernel(*args, signature=signature)
    finally:
        _EXTOBJ.reset(token)


def _finite(x: np.ndarray) -> bool:
    """Every entry of ``x`` finite (NaN and inf propagate into the sum)."""
    total = float(np.add.reduce(x, axis=None)) if x.size else 0.0
    return total - total == 0.0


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


def eigvalsh_stack(a: np.ndarray) -> np.ndarray:
    """``numpy.linalg.eigvalsh(a)`` of a float64 stack of symmetric matrices (``(..., n, n)``, lower
    triangle), ascending: numpy's own kernel (the same bits) without its argument checks; a
    non-finite result (no convergence, non-finite input) is redone by ``numpy.linalg.eigvalsh``,
    which raises or returns what it returns."""
    if _UMATH is None or _EXTOBJ is None or a.dtype != np.float64 or a.ndim < 2 or not a.size:
        return np.linalg.eigvalsh(a)
    w = _quietly(_UMATH.eigvalsh_lo, a, signature="d->d")
    return w if _finite(w) else np.linalg.eigvalsh(a)


def eigh(a: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``numpy.linalg.eigh(a)`` of a float64 symmetric ``a`` (or stack; lower triangle): numpy's own
    kernel (the same bits) without its argument checks; ``(w ascending, V)``. A non-finite result
    (no convergence, non-finite input) is redone by ``numpy.linalg.eigh``, which raises or returns
    what it returns."""
    if _UMATH is None or _EXTOBJ is None or a.dtype != np.float64 or a.ndim < 2 or not a.size:
        return tuple(np.linalg.eigh(a))
    w, v = _quietly(_UMATH.eigh_lo, a, signature="d->dd")
    return (w, v) if _finite(w) else tuple(np.linalg.eigh(a))


def svd(a: np.ndarray, full_matrices: bool = True) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``numpy.linalg.svd(a, full_matrices)`` of a 2-D ``a`` (``dgesdd``): ``(U, s, Vt)``."""
    if a.ndim != 2 or not a.size:
        return np.linalg.svd(a, full_matrices=full_matrices)
    u, s, vt, info = _lapack().dgesdd(a, compute_uv=1, full_matrices=int(full_matrices))
    return (u, s, vt) if info == 0 else np.linalg.svd(a, full_matrices=full_matrices)


def qr_q(a: np.ndarray) -> np.ndarray:
    """``numpy.linalg.qr(a)[0]`` (reduced, m x min(m, n)) of a 2-D ``a``: ``dgeqrf`` then ``dorgqr``."""
    m, n = a.shape if a.ndim == 2 else (0, 0)
    if a.ndim != 2 or not a.size:
        return np.linalg.qr(a)[0]
    lapack = _lapack()
    qr, tau, _, info = lapack.dgeqrf(a)
    if info != 0:
        return np.linalg.qr(a)[0]
    k = min(m, n)
    q, _, info = lapack.dorgqr(qr[:, :k], tau)
    return q if info == 0 else np.linalg.qr(a)[0]


def solve_quiet(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``numpy.linalg.solve(a, b)`` (2-D float64 ``a``, ``b``: numpy's LU kernel, the same bits) with
    floating-point errors ignored and no checks: an exactly singular ``a`` gives NaN, without a
    warning or an exception (the caller tests the result). The error state is set for the one call
    (numpy's own context variable; ``numpy.errstate`` where numpy has another layout)."""
    if _UMATH is None or _EXTOBJ is None or a.dtype != np.float64 or b.dtype != np.float64:
        with np.errstate(all="ignore"):
            try:
                return np.linalg.solve(a, b)
            except np.linalg.LinAlgError:
                return np.full(np.shape(b), np.nan)
    return _quietly(_UMATH.solve, a, b, signature="dd->d")


def solve_nonsingular(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``numpy.linalg.solve(a, b)`` (2-D float64 ``a``, ``b``) for an ``a`` whose condition number the
    caller has checked: numpy's LU kernel without its argument checks; a non-finite result (an
    exactly singular LU after all, or non-finite input) is redone by ``numpy.linalg.solve``,
    which raises (``LinAlgError`` for a singular ``a``, with no floating-point warning first) or
    returns what it returns."""
    if _UMATH is None or _EXTOBJ is None or a.ndim != 2 or b.ndim != 2 or a.dtype != np.float64 \
            or b.dtype != np.float64:
        return np.linalg.solve(a, b)
    x = _quietly(_UMATH.solve, a, b, signature="dd->d")
    return x if _finite(x) else np.linalg.solve(a, b)
