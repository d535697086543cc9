"""Rigid-body algebra on twists and wrenches (paper App. A; Murray, Li & Sastry 1994).

Conventions: twists ``xi = [v; w]`` (linear first), wrenches ``w = [f; m]`` (force first), as in
Pinocchio. A pose ``g_ab`` (4x4 homogeneous matrix, or ``pinocchio.SE3``) maps coordinates in {B}
to coordinates in {A}. All functions take and return plain numpy arrays; Pinocchio's SE3, Motion
and Force are used inside as the reference implementation.

* ``adjoint(g)``         ``Ad_g`` (6x6): ``xi^a = Ad_{g_ab} xi^b``                    (eq. 1)
* ``coadjoint(g)``       ``Ad_g^{-T}`` (6x6): ``w^a = Ad_{g_ab}^{-T} w^b``            (eq. 2)
* ``ad(xi)``             ``ad_xi`` (6x6): ``ad_xi eta = [xi, eta]`` (Lie bracket, eq. 96)
* ``dual_cross(xi, w)``  ``xi x* w = -ad_xi^T w``: rate of change of a wrench carried by a body
                         moving with twist ``xi`` (used for U, eq. 120)
* ``dual_cross_matrix(w)`` the 6x6 matrix of ``xi -> xi x* w``
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin


def hat(v) -> np.ndarray:
    """Skew-symmetric matrix ``v^`` with ``v^ x = v x x`` (3-vector -> 3x3)."""
    return np.array(pin.skew(np.asarray(v, dtype=float).reshape(3)))


def se3(g) -> pin.SE3:
    """A ``pinocchio.SE3`` from a 4x4 homogeneous matrix (or an SE3, returned as is)."""
    if isinstance(g, pin.SE3):
        return g
    g = np.asarray(g, dtype=float)
    if g.shape != (4, 4):
        raise ValueError(f"a pose must be a 4x4 homogeneous matrix, got shape {g.shape}")
    return pin.SE3(g[:3, :3].copy(), g[:3, 3].copy())


def homogeneous(R=None, p=None) -> np.ndarray:
    """4x4 homogeneous matrix from a rotation (default I) and a translation (default 0)."""
    g = np.eye(4)
    if R is not None:
        g[:3, :3] = np.asarray(R, dtype=float).reshape(3, 3)
    if p is not None:
        g[:3, 3] = np.asarray(p, dtype=float).reshape(3)
    return g


def inverse(g) -> np.ndarray:
    """``g^{-1}`` as a 4x4 matrix."""
    return se3(g).inverse().homogeneous


def adjoint(g) -> np.ndarray:
    """``Ad_g = [[R, p^ R], [0, R]]`` (6x6), maps twists in {B} to twists in {A} for ``g = g_ab`` (eq. 1)."""
    return np.array(se3(g).toActionMatrix())


def coadjoint(g) -> np.ndarray:
    """``Ad_g^{-T} = [[R, 0], [p^ R, R]]`` (6x6), maps wrenches in {B} to wrenches in {A} for ``g = g_ab`` (eq. 2)."""
    return np.array(se3(g).toDualActionMatrix())


def ad(xi) -> np.ndarray:
    """``ad_xi = [[w^, v^], [0, w^]]`` (6x6) for ``xi = [v; w]``: ``ad_xi eta = xi x eta``."""
    return np.array(pin.Motion(np.asarray(xi, dtype=float).reshape(6)).action)


def dual_cross(xi, w) -> np.ndarray:
    """Dual (co-adjoint) cross product ``xi x* w = -ad_xi^T w = [w_xi x f; w_xi x m + v_xi x f]``.

    Both in the same frame's components (here: world, moments about the world origin).
    """
    return np.array(pin.Motion(np.asarray(xi, dtype=float).reshape(6)).cross(
        pin.Force(np.asarray(w, dtype=float).reshape(6))).vector)


def dual_cross_matrix(w) -> np.ndarray:
    """``D_w`` (6x6) with ``D_w xi = xi x* w`` for every twist ``xi``: ``[[0, -f^], [-f^, -m^]]``
    for ``w = [f; m]`` (the dual cross product is linear in ``xi``; lets U (eq. 120) be one product
    per contact instead of one :func:`dual_cross` per contact and object coordinate)."""
    w = np.asarray(w, dtype=float).reshape(6)
    D = np.zeros((6, 6))
    D[:3, 3:] = D[3:, :3] = -hat(w[:3])
    D[3:, 3:] = -hat(w[3:])
    return D


def rotation_about_point_twist(axis, point) -> np.ndarray:
    """Spatial twist (at the world origin) of a unit rotation about ``axis`` through ``point``: ``[p x a; a]`` (eq. 102)."""
    a = np.asarray(axis, dtype=float).reshape(3)
    p = np.asarray(point, dtype=float).reshape(3)
    return np.concatenate([np.cross(p, a), a])


def rotation_rpy(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """``R = Rz(yaw) Ry(pitch) Rx(roll)`` (URDF ``rpy``, fixed axes x, y, z), by Pinocchio."""
    return np.asarray(pin.rpy.rpyToMatrix(float(roll), float(pitch), float(yaw)))


def exp_so3(w) -> np.ndarray:
    """Rotation ``exp(hat(w))`` of the rotation vector ``w`` [rad] (Rodrigues), by Pinocchio."""
    return np.asarray(pin.exp3(np.asarray(w, dtype=float).reshape(3)))


def is_rotation(R, tol: float = 1e-9) -> bool:
    """True if ``R`` is a 3x3 proper orthogonal matrix to ``tol``."""
    R = np.asarray(R, dtype=float)
    return R.shape == (3, 3) and np.allclose(R.T @ R, np.eye(3), atol=tol) and np.linalg.det(R) > 0
