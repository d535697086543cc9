"""Grasps with closed-form forces, and polyhedral (HiGHS) oracles of the friction cone programs.

Two-finger pinch of a sphere (radius r, centre = {B} origin, identity rotation): Cartesian fingers
(three prismatic joints each, q = fingertip displacement in world axes, so J_i = R_iᵀ), contacts at
(∓r, 0, 0) with inward normals ±x, hard fingers with stiffness diag(k_t, k_t, k_n) in the contact
frames (z = normal), joint stiffness k_q, one squeeze synergy S = [1, 0, 0, -1, 0, 0]ᵀ with stiffness
K_σ, Q = U = 0 (J constant; the preload's rotation term is left out of this model). The preload
holds the weight m g (world -z): normal force N and tangential m g / 2 at each finger.

Closed forms (derived by hand, see test_forces.py): squeeze per unit σ_r
``c_s = k_f K_σ / (K_σ + 2 k_f)`` with ``k_f = k_n k_q / (k_n + k_q)`` (springs in series; the
synergy spring carries both fingers); a vertical or y load splits equally between the fingers as
tangential force; an x load changes the two normal forces by ∓d/2 (the synergy is not loaded).
"""

from __future__ import annotations

import math

import numpy as np
from scipy.linalg import block_diag
from scipy.optimize import linprog

from graspkit.analysis.forces import FORCE_PART, ForceModel
from graspkit.core.linearization import Linearization

R1 = np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])     # x_c = y, y_c = z, z_c = +x
R2 = np.array([[0.0, 0.0, -1.0], [1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])   # x_c = y, y_c = -z, z_c = -x

PINCH = dict(r=0.04, kn=2000.0, kt=1000.0, kq=500.0, ks=300.0, N=3.0, mg=2.0)


def hat(p):
    return np.array([[0, -p[2], p[1]], [p[2], 0, -p[0]], [-p[1], p[0], 0]])


def pinch_linearization(model: str = "hard_finger", p=PINCH) -> Linearization:
    r, N, mg = p["r"], p["N"], p["mg"]
    pts = [np.array([-r, 0, 0]), np.array([r, 0, 0])]
    Rs = [R1, R2]
    Gs = [np.vstack([R, hat(pt) @ R]) for R, pt in zip(Rs, pts)]
    kc = np.diag([p["kt"], p["kt"], p["kn"]])
    if model == "soft_finger":
        Gs = [np.hstack([G, np.r_[np.zeros(3), R[:, 2]][:, None]]) for G, R in zip(Gs, Rs)]
        kc = np.diag([p["kt"], p["kt"], p["kn"], 0.05])
    G = np.hstack(Gs)
    ci = Gs[0].shape[1]
    J = block_diag(*[np.vstack([R.T, np.zeros((ci - 3, 3))]) for R in Rs])
    f1 = np.r_[0.0, mg / 2, N, np.zeros(ci - 3)]
    f2 = np.r_[0.0, -mg / 2, N, np.zeros(ci - 3)]
    S = np.array([[1.0], [0], [0], [-1.0], [0], [0]])
    return Linearization(G=G, Gt=G, J=J, Q=np.zeros((6, 6)), U=np.zeros((6, 6)), Kc=block_diag(kc, kc),
                         Kq=p["kq"] * np.eye(6), S=S, Ks=np.array([[p["ks"]]]), Sigma=np.zeros((1, 1)),
                         contact_names=("c1", "c2"), preload=np.r_[f1, f2])


def pinch_squeeze_gain(p=PINCH) -> float:
    kf = p["kn"] * p["kq"] / (p["kn"] + p["kq"])
    return kf * p["ks"] / (p["ks"] + 2 * kf)


# ----------------------------------------------------------------------------------------------
# polyhedral oracles (scipy HiGHS)
def _facets(m: int) -> np.ndarray:
    th = 2 * np.pi * (np.arange(m) + 0.5) / m
    return np.column_stack([np.cos(th), np.sin(th)])


def lp_rows(model: ForceModel, f0, M, side: str, m: int, *, t_col=None, normalise=False):
    """Rows ``A z <= b`` of the polyhedral approximation of the contact constraints for
    ``f = f0 + M z``. side="inner": feasible set inside the SOCP's and margin below the circular
    margin (facet terms divided by cos(π/m), fmax ball replaced by its inscribed cube);
    side="outer": feasible set containing it, margin above (circumscribed facets, enclosing cube)."""
    nz = M.shape[1]
    et = np.zeros(nz)
    if t_col is not None:
        et[t_col] = 1.0
    A, b = [], []
    cosm = math.cos(math.pi / m)
    for k in model.cones:
        idx = k.force_index
        fF0, MF = f0[idx], M[idx]
        n, T = k.normal, k.tangents
        fn0, Mn = n @ fF0, n @ MF
        if not k.bilateral:
            if T.shape[1] == 2:
                dirs = _facets(m) @ T.T
                scale = 1.0 / cosm if side == "inner" else 1.0
            elif T.shape[1] == 1:
                dirs = np.vstack([T[:, 0], -T[:, 0]])
                scale = 1.0
            else:
                dirs = np.zeros((0, n.size))
                scale = 1.0
            # margin_j = mu f_n - scale a_j^T f_t >= t   <=>   -(mu Mn - scale a_j MF - et) z <= mu fn0 - scale a_j fF0
            rows = [(k.mu * Mn - scale * (a @ MF) - et, k.mu * fn0 - scale * (a @ fF0)) for a in dirs]
            if not len(dirs):
                rows = [(k.mu * Mn - et, k.mu * fn0)]
            j = k.torsion_index
            if j is not None:
                rr = k.mu / k.torsion
                rows += [(k.mu * Mn - et - s * rr * M[j], k.mu * fn0 - s * rr * f0[j]) for s in (1, -1)]
            if normalise:
                rows.append((Mn, fn0 - 1.0))
            elif model.fmin:
                rows.append((Mn, fn0 - model.fmin))
            for g, h in rows:                       # g z + h >= 0  ->  -g z <= h
                A.append(-g)
                b.append(h)
        if model.fmax is not None and not normalise:
            half = model.fmax / math.sqrt(len(idx)) if side == "inner" else model.fmax
            for s in (1.0, -1.0):                   # |f_k| <= half
                for kk in range(len(idx)):
                    A.append(s * MF[kk])
                    b.append(half - s * fF0[kk])
    return np.array(A), np.array(b)


def lp_optimal_margin(model: ForceModel, side: str, m: int = 64) -> float:
    nx = model.nx
    M = np.hstack([-model.R, np.zeros((model.f_bar.size, 1))])
    A, b = [], []
    for v in np.vstack([np.zeros((1, model.nw)), model.disturbances]):
        a, bb = lp_rows(model, model.forces(None, v), M, side, m, t_col=nx)
        A.append(a)
        b.append(bb)
    c = np.zeros(nx + 1)
    c[nx] = -1.0
    res = linprog(c, A_ub=np.vstack(A), b_ub=np.concatenate(b), bounds=[(None, None)] * (nx + 1), method="highs")
    assert res.status == 0, res.message
    return float(res.x[nx])


def lp_feasible(model: ForceModel, side: str, m: int = 64, normalise: bool = False) -> bool:
    nx = model.nx
    A, b = [], []
    for v in np.vstack([np.zeros((1, model.nw)), model.disturbances]):
        a, bb = lp_rows(model, model.forces(None, v), -model.R, side, m, normalise=normalise)
        A.append(a)
        b.append(bb)
    res = linprog(np.zeros(nx), A_ub=np.vstack(A), b_ub=np.concatenate(b), bounds=[(None, None)] * nx, method="highs")
    return res.status == 0


def lp_mu_star(model: ForceModel, side: str, m: int = 64, rtol: float = 1e-6) -> float:
    """Bisection on μ with the polyhedral feasibility LP: side="outer" gives a lower bound of μ*,
    "inner" an upper bound."""
    free = model.scale_free
    lo, hi = 0.0, 1.0
    while not lp_feasible(model.with_mu(hi), side, m, free):
        lo, hi = hi, hi * 4
        assert hi < 1e6
    while hi - lo > rtol * hi:
        mid = 0.5 * (lo + hi)
        if lp_feasible(model.with_mu(mid), side, m, free):
            hi = mid
        else:
            lo = mid
    return hi


__all__ = ["pinch_linearization", "pinch_squeeze_gain", "PINCH", "lp_optimal_margin", "lp_mu_star",
           "lp_feasible", "FORCE_PART"]
