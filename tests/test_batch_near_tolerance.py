"""The batch fast path's shortcuts (issue #14) keep the full path's dimensions on candidates built
to sit at the tolerance, and its margins to 1e-6.

* a family of Allegro-tripod candidates ``S = [s1, s1 + t s2]`` whose second synergy fades
  through the tolerance: rank S, the internal forces, the pure / spurious squeezes, the
  kinematic, redundant and external structural subspaces all change dimension inside the family,
  with margins down to 1.003; fast path = full path (build_fgm -> decompose -> Find-X) on every one;
* the closure decision from Gram eigenvalues = the SVD decision on stacks whose smallest singular
  value is put at ``rtol (1 + e)`` for |e| from 1e-9 to 10, with dropped values, rank-deficient and
  empty stacks;
* the closed-form singular values of n x 2 stacks = LAPACK's, including parallel, zero and
  tiny columns.
"""

from pathlib import Path

import numpy as np
import pytest

from graspkit.batch import fast
from graspkit.batch.reference import evaluate_full_batch

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def tripod():
    import warnings

    from graspkit.api import load

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        lin = load(ROOT / "configs" / "allegro_tripod.yaml").linearization
    return lin, fast.precompute(lin, 2)


def fading(lin, seed=1):
    rng = np.random.default_rng(seed)
    s1, s2 = rng.standard_normal(lin.nq), rng.standard_normal(lin.nq)
    ts = np.concatenate([np.logspace(-8, -1, 29), np.linspace(4e-6, 2.5e-5, 43)])
    return np.stack([np.column_stack([s1, s1 + t * s2]) for t in ts])


def test_fading_synergy_crosses_the_tolerance(tripod):
    lin, pre = tripod
    S = fading(lin)
    a = fast.evaluate_fast(pre, S)
    b = evaluate_full_batch(lin, S)
    for c in fast.DIM_COLUMNS:
        assert np.array_equal(a[c], b[c]), c
    # the family really crosses decisions: several columns change, margins come close to 1
    changed = [c for c in fast.DIM_COLUMNS if len(np.unique(b[c])) > 1]
    assert len(changed) >= 5, changed
    assert b["margin"].min() < 1.1
    both = (a["margin"] < 1e6) & (b["margin"] < 1e6)
    assert np.abs(a["margin"][both] / b["margin"][both] - 1).max() < 1e-6
    assert np.array_equal(a["near"], b["near"])
    for c in ("df_norm", "du_norm"):
        assert np.allclose(a[c], b[c], rtol=1e-9, atol=0)


def _stack(N, m, k, svals, rng):
    out = np.zeros((N, m, k))
    for n in range(N):
        U = np.linalg.qr(rng.standard_normal((m, m)))[0]
        V = np.linalg.qr(rng.standard_normal((k, k)))[0]
        s = np.zeros(min(m, k))
        s[:len(svals[n])] = svals[n]
        out[n] = U[:, :len(s)] @ np.diag(s) @ V[:len(s)]
    return out


@pytest.mark.parametrize("m,k", [(6, 8), (12, 8), (8, 8), (4, 8), (20, 5)])
def test_gram_closure_decision_equals_svd(m, k):
    rng = np.random.default_rng(m * 10 + k)
    rtol = 1e-5
    p = min(m, k)
    svals = []
    for e in (-10, -1e-1, -1e-3, -1e-6, -1e-9, 1e-9, 1e-6, 1e-3, 1e-1, 1.0, 10.0, 1e3, 1e5):
        s = np.sort(rng.uniform(0.1, 1.0, p))[::-1]
        s[-1] = rtol * (1 + e) if e > -1 else rtol * 1e-3
        svals.append(s)
    svals.append(np.concatenate([np.ones(p - 1), [1e-16]]))            # a dropped rounding value
    svals.append(np.concatenate([np.ones(p - 2), [3e-6, 1e-9]]))        # dropped near the threshold
    svals.append(np.ones(p))
    svals.append(np.zeros(p))
    B = _stack(len(svals), m, k, svals, rng)
    rank, margin, full = fast._closure_decisions(B, rtol)
    r_ref, m_ref = fast._decide(fast._svals(B), rtol)
    assert np.array_equal(rank, r_ref)
    fin = np.isfinite(m_ref) & (m_ref < 1e6)
    assert np.allclose(margin[fin], m_ref[fin], rtol=1e-7, atol=0)
    assert np.array_equal(np.isfinite(margin), np.isfinite(m_ref))
    assert full.any() and not full.all()          # both paths were taken

    # with a margin floor: same ranks and full flags as the SVD; min(floor, margin) = the SVD's
    # margin clipped at the floor, for floors below, at and above each stack's own margin
    m_full = fast._decide(fast._svals(B), rtol)[1]
    for fl in (np.full(len(B), 1.0), np.full(len(B), 1e4), np.where(np.isfinite(m_full), m_full, 1.0) * (1 + 1e-9),
               np.where(np.isfinite(m_full), m_full, 1.0) * 0.5, np.full(len(B), np.inf)):
        r2, m2, f2 = fast._closure_decisions(B, rtol, fl)
        assert np.array_equal(r2, r_ref)
        assert np.array_equal(f2, full)
        want, got = np.minimum(fl, m_ref), np.minimum(fl, m2)
        fin = np.isfinite(want) & (want < 1e6)
        assert np.allclose(got[fin], want[fin], rtol=1e-7, atol=0)
        assert np.array_equal(np.isfinite(got), np.isfinite(want))


def test_gram_largest_eigenvalue_and_positive_definiteness():
    """_gram_lmax (closed forms up to 3 x 3, LAPACK above) = eigvalsh, also where the two largest
    eigenvalues coincide or the Gram is singular; _posdef = all eigenvalues positive."""
    rng = np.random.default_rng(7)
    for p in (1, 2, 3, 4, 8):
        Gs = []
        for _ in range(300):
            A = rng.standard_normal((p, p + 2))
            Gs.append(A @ A.T)
        U = np.linalg.qr(rng.standard_normal((p, p)))[0]
        for lam in ([1.0] * p, [1.0, 1.0 - 1e-9] + [0.1] * (p - 2), [2.0, 2.0 - 1e-4] + [0.0] * (p - 2),
                    [1.0] + [0.0] * (p - 1), [0.0] * p, [1e-300] * p, [1e150] + [1.0] * (p - 1)):
            Gs.append(U @ np.diag(lam[:p]) @ U.T)
        G = np.array(Gs)
        ref = np.linalg.eigvalsh(G)
        got = fast._gram_lmax(G)
        assert np.all(np.abs(got - ref[:, -1]) <= 1e-13 * np.abs(ref).max(axis=1) + 1e-300), p
        shifted = G - (rng.uniform(0.0, 1.3, len(G)) * ref[:, -1])[:, None, None] * np.eye(p)
        pos = np.linalg.eigvalsh(shifted)[:, 0]
        clear = np.abs(pos) > 1e-12 * np.abs(ref).max(axis=1)
        assert np.array_equal(fast._posdef(shifted)[clear], (pos > 0)[clear]), p
        assert fast._posdef(shifted)[clear].any() and not fast._posdef(shifted)[clear].all()


def test_closed_form_singular_values_of_two_columns():
    rng = np.random.default_rng(3)
    n = 16
    a, b = rng.standard_normal(n), rng.standard_normal(n)
    cases = [np.column_stack([a, b]), np.column_stack([a, a]), np.column_stack([a, -2 * a]),
             np.column_stack([a, a + 1e-9 * b]), np.column_stack([a, np.zeros(n)]),
             np.column_stack([np.zeros(n), b]), np.zeros((n, 2)), np.column_stack([1e-200 * a, b]),
             np.column_stack([1e150 * a, 1e150 * b]), np.column_stack([a, 1e-12 * b])]
    cases += list(rng.standard_normal((200, n, 2)))
    S = np.array(cases)
    got = fast._svals_tall(S)
    ref = np.linalg.svd(S, compute_uv=False)
    scale = ref[:, :1]
    assert np.all(np.abs(got - ref) <= 1e-14 * np.where(scale > 0, scale, 1.0))
    one = fast._svals_tall(S[:, :, :1])
    assert np.allclose(one[:, 0], np.linalg.norm(S[:, :, 0], axis=1), rtol=1e-15, atol=0)


# ------------------------------------------------------------------------------------------------
# the certified path (no eigensolver for the generic candidates) and its helpers
# ------------------------------------------------------------------------------------------------

def _spd(rng, N, p, spectra):
    out = []
    for n in range(N):
        Q = np.linalg.qr(rng.standard_normal((p, p)))[0]
        out.append(Q @ np.diag(spectra[n % len(spectra)]) @ Q.T)
    return np.array(out)


@pytest.mark.parametrize("p", [3, 6, 8])
def test_certified_extreme_eigenvalues(p):
    """_certified_lmin / _certified_lmax = eigvalsh to the certificate's width where they certify;
    they refuse (not silently wrong) where the two extreme eigenvalues are too close; _lmin / _lmax
    (LAPACK where refused) always agree."""
    rng = np.random.default_rng(p)
    spectra = [np.sort(10.0 ** rng.uniform(-5, 0, p)) for _ in range(40)]
    for gap in (1e-12, 1e-6, 1e-3, 0.02, 0.1, 0.5):                    # close pairs at both ends
        s = np.sort(rng.uniform(0.01, 1.0, p))
        s[1] = s[0] * (1 + gap)
        s[-2] = s[-1] / (1 + gap)
        spectra.append(s)
    G = _spd(rng, 4 * len(spectra), p, spectra)
    ref = np.linalg.eigvalsh(G)
    for fn, col, side in ((fast._certified_lmin, 0, -1), (fast._certified_lmax, -1, 1)):
        lam, ok = fn(G)
        assert ok.mean() > 0.7 and not ok.all(), fn.__name__
        rel = (lam - ref[:, col]) / ref[:, col]
        assert np.all(np.abs(rel[ok]) < fast._CERT_EPS), fn.__name__
        assert np.all(side * rel[ok] <= 1e-9), fn.__name__             # the Rayleigh side (to rounding)
    lam, pd = fast._lmin(G)
    assert pd.all() and np.allclose(lam, ref[:, 0], rtol=fast._CERT_EPS, atol=0)
    assert np.allclose(fast._lmax(G), ref[:, -1], rtol=fast._CERT_EPS, atol=0)
    # not positive definite: refused
    G[0] -= 2 * ref[0, 0] * np.eye(p)
    assert not fast._certified_lmin(G[:2])[1][0] and not fast._lmin(G[:2])[1][0]


def test_triangular_inverse_and_small_solve():
    rng = np.random.default_rng(4)
    A = rng.standard_normal((50, 8, 11))
    L = np.linalg.cholesky(A @ np.swapaxes(A, 1, 2))
    assert np.allclose(fast._inv_lower(L), np.linalg.inv(L), rtol=1e-12, atol=1e-12)
    M, B = rng.standard_normal((50, 2, 2)), rng.standard_normal((50, 2, 3))
    assert np.allclose(fast._solve_small(M, B), np.linalg.solve(M, B), rtol=1e-10, atol=1e-12)


def test_certified_path_on_the_tripod(tripod):
    """Random Allegro-tripod candidates are nearly all certified (the path the benchmark times), and
    the certified rows are the full path's: the same dimensions, margins within 1e-6; the fading
    family near the tolerance goes to the exact path where a decision is not clear, and the rows
    of evaluate_fast do not depend on the chunk they are evaluated in."""
    lin, pre = tripod
    rng = np.random.default_rng(11)
    S = rng.standard_normal((300, lin.nq, 2))
    res, ok = fast._evaluate_certified(pre, S)
    assert ok.mean() > 0.98
    ref = evaluate_full_batch(lin, S[ok][:120])
    for c in fast.DIM_COLUMNS:
        assert np.array_equal(res[c][ok][:120], ref[c]), c
    assert np.abs(res["margin"][ok][:120] / ref["margin"] - 1).max() < 1e-6
    for c in ("df_norm", "du_norm"):
        assert np.allclose(res[c][ok][:120], ref[c], rtol=1e-9, atol=0)
    F = fading(lin)
    _, okf = fast._evaluate_certified(pre, F)
    assert okf.any() and not okf.all()                      # both paths on the family
    whole = fast.evaluate_fast(pre, np.concatenate([S[:40], F]))
    parts = [fast.evaluate_fast(pre, S[:40][i:i + 7]) for i in range(0, 40, 7)] + [fast.evaluate_fast(pre, f[None]) for f in F[:5]]
    for c in fast.RESULT_COLUMNS:
        assert np.array_equal(np.concatenate([p[c] for p in parts]), whole[c][:45]), c


def test_stack_cholesky_and_two_column_gram():
    """_cholesky_soa (over the stack axis) = LAPACK's Cholesky, with and without a shift, fails
    exactly where the shifted matrix is not positive definite (clear cases), and does not depend on
    the stack it is in; _svals_gram2 = the SVD where it claims accuracy, refuses near rank one."""
    rng = np.random.default_rng(5)
    for p in (1, 2, 4, 8):
        A = rng.standard_normal((60, p, p + 1))
        G = A @ np.swapaxes(A, 1, 2)
        L, ok = fast._cholesky_soa(G)
        assert ok.all()
        assert np.allclose(np.tril(np.moveaxis(L, -1, 0)), np.linalg.cholesky(G), rtol=1e-12, atol=1e-12)
        X = np.moveaxis(fast._inv_lower_soa(L), -1, 0)
        assert np.allclose(X, np.linalg.inv(np.linalg.cholesky(G)), rtol=1e-10, atol=1e-10)
        lam = np.linalg.eigvalsh(G)
        t = lam[:, 0] * rng.choice([0.5, 1.5], len(G))                  # clearly below / above λ_min
        _, ok = fast._cholesky_soa(G, t)
        assert np.array_equal(ok, t < lam[:, 0]) and ok.any() and not ok.all()
        L7, _ = fast._cholesky_soa(G[3:10], t[3:10])
        L1, _ = fast._cholesky_soa(G[4:5], t[4:5])
        Ls, _ = fast._cholesky_soa(G, t)
        assert np.array_equal(L7, Ls[:, :, 3:10], equal_nan=True) and np.array_equal(L1, Ls[:, :, 4:5], equal_nan=True)
    a, b = rng.standard_normal((2, 16))
    S = np.concatenate([rng.standard_normal((200, 16, 2)),
                        np.stack([np.column_stack([a, a + e * b]) for e in (1e-2, 1e-3, 1e-5, 1e-7, 0.0)])])
    smax, smin, acc = fast._svals_gram2(np.swapaxes(S, 1, 2) @ S)
    ref = np.linalg.svd(S, compute_uv=False)
    assert acc[:200].all() and not acc[-3:].any()
    assert np.allclose(smax, ref[:, 0], rtol=1e-14, atol=0)
    assert np.allclose(smin[acc], ref[acc, 1], rtol=1e-8, atol=0)
