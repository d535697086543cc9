"""The paper's closed forms of Appendix D, written independently in numpy (test oracle).

``fully_actuated`` is (123)-(124), ``elastic`` is (127)-(128), ``soft_synergy`` is (130)-(132) with
the sign errata of (131): ``W_u^s = W_u^f + R_u^f H (W_tau^f + K_q S L T)`` (docs/paper_numbers.md) and
``W_eta^s = S^T W_tau^f - Sigma L T + S^T R_tau^f H (...)`` (the paper prints ``+ Sigma L T``; the
difference vanishes when Sigma = 0, as in the paper's examples).
Each returns ``(W, R)``: dicts variable name -> block, sign convention ``dv + W dw + R dx = 0``.
"""

from __future__ import annotations

import numpy as np

inv = np.linalg.inv  # an oracle may invert: it is checked against the solver, not used by it


def random_matrices(rng, c=6, nq=5, nw=3, ns=2):
    """Random, well-conditioned grasp matrices (SPD stiffnesses)."""
    def spd(n, lo=1.0):
        M = rng.normal(size=(n, n))
        return M @ M.T + lo * n * np.eye(n)

    return dict(G=rng.normal(size=(nw, c)), Gt=rng.normal(size=(nw, c)), J=rng.normal(size=(c, nq)),
                Q=0.3 * rng.normal(size=(nq, nq)), U=0.3 * rng.normal(size=(nq, nw)),
                Kc=spd(c), Kq=spd(nq), Ks=spd(ns), S=rng.normal(size=(nq, ns)), Sigma=0.3 * rng.normal(size=(ns, ns)))


def fully_actuated(m):
    G, Gt, J, Q, U, Kc = m["G"], m["Gt"], m["J"], m["Q"], m["U"], m["Kc"]
    M = inv(G @ Kc @ Gt.T)
    W = {"f": Kc @ Gt.T @ M, "tau": (J.T @ Kc @ Gt.T - U) @ M, "u": -M,
         "C_h": np.zeros((J.shape[0], G.shape[0])), "C_o": -Gt.T @ M}
    R = {"f": Kc @ (Gt.T @ M @ G @ Kc - np.eye(len(Kc))) @ J,
         "tau": -Q - J.T @ Kc @ J + (J.T @ Kc @ Gt.T - U) @ M @ G @ Kc @ J,
         "u": -M @ G @ Kc @ J, "C_h": -J, "C_o": -Gt.T @ M @ G @ Kc @ J}
    return W, R


def elastic(m):
    Wf, Rf = fully_actuated(m)
    Kq = m["Kq"]
    H = inv(Kq - Rf["tau"])
    W = {v: Wf[v] + Rf[v] @ H @ Wf["tau"] for v in ("f", "tau", "u", "C_o")}
    W["C_h"] = Rf["C_h"] @ H @ Wf["tau"]
    W["q"] = -H @ Wf["tau"]
    R = {v: Rf[v] @ H @ Kq for v in ("f", "tau", "u", "C_h", "C_o")}
    R["q"] = -H @ Kq
    return W, R


def soft_synergy(m, *, printed_131_sign=False):
    """(130)-(132). ``printed_131_sign=True`` uses the paper's printed (wrong) signs of W_u^s and W_eta^s."""
    Wf, Rf = fully_actuated(m)
    Kq, Ks, S, Sg = m["Kq"], m["Ks"], m["S"], m["Sigma"]
    H = inv(Kq - Rf["tau"])                                            # (130)
    L = inv(Ks + Sg - S.T @ Rf["tau"] @ H @ Kq @ S)
    T = S.T @ (np.eye(len(Kq)) + Rf["tau"] @ H) @ Wf["tau"]
    X = Wf["tau"] + Kq @ S @ L @ T
    W = {"f": Wf["f"] + Rf["f"] @ H @ X, "tau": Wf["tau"] + Rf["tau"] @ H @ X,
         # (131) prints "+ Sigma L T"; with eta = S^T tau + Sigma sigma (31) and W_sigma = -L T the
         # term is -Sigma L T (a second sign erratum, invisible when Sigma = 0)
         "eta": S.T @ Wf["tau"] + (Sg @ L @ T if printed_131_sign else -Sg @ L @ T) + S.T @ Rf["tau"] @ H @ X,
         "u": Wf["u"] + Rf["u"] @ H @ ((Wf["tau"] - Kq @ S @ L @ T) if printed_131_sign else X),
         "C_h": Rf["C_h"] @ H @ X, "C_o": Wf["C_o"] + Rf["C_o"] @ H @ X, "q": -H @ X,
         "q_r": -S @ L @ T, "sigma": -L @ T}                         # (131)
    Y = H @ Kq @ S @ L @ Ks
    R = {"f": Rf["f"] @ Y, "tau": Rf["tau"] @ Y, "eta": (S.T @ Rf["tau"] @ H @ Kq @ S - Sg) @ L @ Ks,
         "u": Rf["u"] @ Y, "C_h": Rf["C_h"] @ Y, "C_o": Rf["C_o"] @ Y, "q": -Y,
         "q_r": -S @ L @ Ks, "sigma": -L @ Ks}                       # (132)
    return W, R
