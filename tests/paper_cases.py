"""The paper's two example grasps (§9) as :class:`~graspkit.core.linearization.Linearization` records.

Built directly from the printed matrices, so that tests of the linear algebra do not depend on
the kinematics code:

* :func:`precision_linearization` — §9.1, two fingers, 4 revolute joints, circle (planar):
  G (66), G_t = G, J (68), Q and U (69), K_c = 10 I_4, K_q = 10 I_4, K_σ = 10; synergy (74).
* :func:`power_linearization` — §9.2, spider hand, 8 revolute joints, square (planar):
  G (76), G_t = G, J (78), Q and U (79), K_c = 10 I_8, K_q = 10 I_8, K_σ = 10; synergy (83).

``S=None`` gives the record without synergies (for the ``rigid`` / ``elastic`` models); pass
``S=PRECISION_S`` (or any ``nq x ns`` matrix) for the ``soft_synergy`` / ``eigengrasp`` models.
The printed 3-4 digit values are used as they are (e.g. ``1.866``, not ``1 + sqrt(3)/2``). On
these printed matrices the printed S (74) is an exact pure squeeze; the "tolerance trap" of
docs/paper_numbers.md (§9.1.2, u ≈ 7e-7 per unit σ_r) appears with ``exact=True`` (geometry with
sqrt(3)) or with ``PRECISION_S_EXACT`` on the printed matrices.
"""

from __future__ import annotations

import numpy as np

from graspkit.core.linearization import Linearization

#: Synergy (74) of the precision grasp, as printed (rounded to 4 digits).
PRECISION_S = np.array([[-0.2866], [0.0034], [0.2866], [-0.0034]])
#: The fully actuated pure-squeeze direction that (74) rounds (docs/paper_numbers.md).
PRECISION_S_EXACT = np.array([[-0.2866], [0.0033974], [0.2866], [-0.0033974]])
#: Synergy (83) of the power grasp.
POWER_S = np.array([[-0.65], [0.0], [-0.32], [-0.40], [0.65], [0.0], [0.32], [0.40]])

#: Preloads f-bar (docs/paper_numbers.md §9.1, §9.2).
PRECISION_PRELOAD = np.array([1.0, 1.0, -1.0, 1.0])
POWER_PRELOAD = np.array([1.0, 1.0, 1.0, -1.0, -1.0, 1.0, -1.0, -1.0])


def _synergy(S, default):
    if S is None:
        return None
    if isinstance(S, str) and S == "paper":
        return default
    return np.asarray(S, dtype=float)


def precision_linearization(S=None, exact=False) -> Linearization:
    """Precision grasp of §9.1 (eqs. 66, 68, 69); ``S="paper"`` gives the synergy (74).

    ``exact=True`` replaces the printed 1.866 / 0.866 / 3.366 / 2.366 of (68)-(69) by
    ``1 + sqrt(3)/2``, ``sqrt(3)/2``, ``1.5 + (1 + sqrt(3)/2)``, ``0.5 + (1 + sqrt(3)/2)`` (the
    geometry of docs/paper_numbers.md). With the printed matrices the printed S (74) is an exact
    pure squeeze; with the exact geometry it is off by ~7e-7 (the "tolerance trap").
    """
    G = np.array([[1.0, 0, 1, 0],
                  [0, 1, 0, 1],
                  [0, -1, 0, 1]])                                     # (66)
    J = np.array([[-1.866, -0.866, 0, 0],
                  [0.500, 0.500, 0, 0],
                  [0, 0, -1.866, -0.866],
                  [0, 0, -0.500, -0.500]])                            # (68)
    Q = np.array([[0.0, 0, 0, 0],
                  [1, 0, 0, 0],
                  [0, 0, 0, 0],
                  [0, 0, 1, 0]])                                      # (69)
    U = np.array([[1.0, -1, 3.366],
                  [1, -1, 2.366],
                  [1, 1, 3.366],
                  [1, 1, 2.366]])                                     # (69)
    if exact:
        a, b = 1 + np.sqrt(3) / 2, np.sqrt(3) / 2
        J[0, :2] = J[2, 2:] = [-a, -b]
        U[[0, 2], 2] = 1.5 + a
        U[[1, 3], 2] = 0.5 + a
    S = _synergy(S, PRECISION_S)
    return Linearization(G=G, Gt=G.copy(), J=J, Q=Q, U=U, Kc=10 * np.eye(4), Kq=10 * np.eye(4),
                         S=S, Ks=None if S is None else 10 * np.eye(S.shape[1] if S.ndim == 2 else 1),
                         planar=True, contact_names=("c1", "c2"),
                         f_labels=("c1.fx", "c1.fy", "c2.fx", "c2.fy"),
                         preload=PRECISION_PRELOAD, source="paper §9.1, eqs. (66)-(69), (74)")


def power_linearization(S=None) -> Linearization:
    """Power grasp of §9.2 (eqs. 76, 78, 79); ``S="paper"`` gives the synergy (83)."""
    G = np.array([[1.0, 0, 1, 0, 1, 0, 1, 0],
                  [0, 1, 0, 1, 0, 1, 0, 1],
                  [1, -1, -1, -1, 1, 1, -1, 1]])                      # (76)
    J = np.zeros((8, 8))
    J[:4, :4] = [[-1.5, -0.5, -0.5, 0],
                 [0.5, 0.5, -0.5, 0],
                 [-3.5, -2.5, -2.5, -1],
                 [0.5, 0.5, -0.5, 1]]
    J[4:, 4:] = [[-1.5, -0.5, -0.5, 0],
                 [-0.5, -0.5, 0.5, 0],
                 [-3.5, -2.5, -2.5, -1],
                 [-0.5, -0.5, 0.5, -1]]                               # (78)
    Q = np.zeros((8, 8))
    Q[2, :2] = [2, 2]
    Q[3, :3] = [-3, -2, -3]    # printed text shows Q[4,1] = 3; the geometry (and the paper's
                               # compliance) give -3, mirror of Q[8,5] = -3: an extraction/print slip
    Q[6, 4:6] = [2, 2]
    Q[7, 4:7] = [-3, -2, -3]                                          # (79)
    U = np.array([[0.0, -2, 3],
                  [0, -2, 3],
                  [0, -2, 1],
                  [-1, -1, 2],
                  [0, 2, 3],
                  [0, 2, 3],
                  [0, 2, 1],
                  [-1, 1, 2]])                                        # (79)
    S = _synergy(S, POWER_S)
    return Linearization(G=G, Gt=G.copy(), J=J, Q=Q, U=U, Kc=10 * np.eye(8), Kq=10 * np.eye(8),
                         S=S, Ks=None if S is None else 10 * np.eye(S.shape[1] if S.ndim == 2 else 1),
                         planar=True, contact_names=("c1", "c2", "c3", "c4"),
                         f_labels=tuple(f"c{i}.{a}" for i in range(1, 5) for a in ("fx", "fy")),
                         preload=POWER_PRELOAD, source="paper §9.2, eqs. (76)-(79), (83)")


def random_linearization(rng, c=4, nq=4, ns=1, nw=3, planar=True, synergy=True) -> Linearization:
    """A random grasp with random SPD stiffnesses (for property tests)."""
    def spd(n):
        M = rng.standard_normal((n, n))
        return M @ M.T + n * np.eye(n)
    G = rng.standard_normal((nw, c))
    Gt = G + 0.3 * rng.standard_normal((nw, c))
    S = rng.standard_normal((nq, ns)) if synergy else None
    return Linearization(G=G, Gt=Gt, J=rng.standard_normal((c, nq)), Q=rng.standard_normal((nq, nq)),
                         U=rng.standard_normal((nq, nw)), Kc=spd(c), Kq=spd(nq), S=S,
                         Ks=spd(ns) if synergy else None,
                         Sigma=0.5 * rng.standard_normal((ns, ns)) if synergy else None,
                         planar=planar and nw == 3)
