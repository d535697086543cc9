"""Grasp stability: the stiffness eigenvalue check, and the load stiffness of world-fixed loads.

**Stiffness check.** A grasp at equilibrium is stable (quasi-statically, for small object motions
with the hand inputs held) when the symmetric part of the grasp stiffness ``K_g`` (§4.4,
:func:`graspkit.analysis.properties.grasp_stiffness`) is positive definite. Positive definiteness
is invariant under every congruence ``Tᵀ K T`` — a change of reference point, of axes, or of units
of ``u`` with the dual change of ``w`` — so the *sign* of the smallest eigenvalue means the same in
every frame. Its size and direction do depend on units: they are reported both in SI {B}
components (m, rad -> N, N·m) and in length-homogeneous components (rotations as arc lengths
``L θ``, moments as forces ``m / L``, ``L`` a characteristic length), where every eigenvalue is in
N/m: ``K̃ = D K D`` with ``D = diag(1, 1, 1, 1/L, 1/L, 1/L)`` (planar ``diag(1, 1, 1/L)``).

**World-fixed loads.** The FGM (33) takes the external wrench ``w`` in {B} components and its
variation as an input. A load fixed in the world (gravity ``F = m g``, or any world-fixed w̄)
changes its {B} components when the object rotates: with ``u`` = (translation, rotation about
world-parallel axes through the {B} origin) and ``R₀`` the reference rotation of {B},

    f^b = Rᵀ F,   δf^b = R₀ᵀ [F]× δθ,   m^b = r × f^b + Rᵀ M,   δm^b = [r]× R₀ᵀ [F]× δθ + R₀ᵀ [M]× δθ

(``r`` the body-fixed point of application in {B}, ``M`` a world-fixed couple; ``u`` in body axes:
``R₀ᵀ[F]×`` becomes ``[f^b]×``). So ``δw_total = δw + L_w δu`` with the *load stiffness*

    L_w = [[0, R₀ᵀ[F]×], [0, [r]× R₀ᵀ[F]× + R₀ᵀ[M]×]]        (nw x nw, only rotation columns)

and, eliminating it from the canonical form (``δu = C_g δw_total``, ``δf = −W_f δw_total − R_f δx``):

    K_eff = K_g − L_w,   C_eff = C_g (I − L_w C_g)^{-1},   W_f,eff = W_f (I − L_w C_g)^{-1},
    R_f,eff = R_f − W_f L_w (I − C_g L_w)^{-1} R_u

(each inverse is a solve). Tested against finite differences of the equilibrium with the exact
load kinematics.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..core import lapack
from ..exceptions import ForceInputError

PLANAR = [0, 1, 5]
AXES_SPATIAL = ("translation x", "translation y", "translation z", "rotation x", "rotation y", "rotation z")
AXES_PLANAR = ("translation x", "translation y", "rotation z")


def _hat(v) -> np.ndarray:
    x, y, z = np.asarray(v, dtype=float)
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def load_stiffness(R_ab, force_world, *, couple_world=None, point_body=None, u_param: str = "world",
                   planar: bool = False) -> np.ndarray:
    """``L_w`` (6x6, planar 3x3): ``δw^b = L_w δu`` for a load fixed in the world (module docstring).

    Args:
        R_ab: reference rotation of {B} in the world (3x3).
        force_world: the load's force ``F`` [N], world components (gravity: ``m g``).
        couple_world: a world-fixed couple ``M`` [N·m] (default 0).
        point_body: point of application of ``F`` in {B} [m] (default: the {B} origin).
        u_param: ``"world"`` (rotations about world-parallel axes) or ``"body"``.
    """
    R = np.asarray(R_ab, dtype=float)
    F = np.asarray(force_world, dtype=float).reshape(3)
    M = np.zeros(3) if couple_world is None else np.asarray(couple_world, dtype=float).reshape(3)
    r = np.zeros(3) if point_body is None else np.asarray(point_body, dtype=float).reshape(3)
    if u_param == "world":
        dF, dM = R.T @ _hat(F), R.T @ _hat(M)
    elif u_param == "body":
        dF, dM = _hat(R.T @ F), _hat(R.T @ M)
    else:
        raise ForceInputError(f"u_param must be 'world' or 'body', got {u_param!r}")
    L = np.zeros((6, 6))
    L[:3, 3:] = dF
    L[3:, 3:] = _hat(r) @ dF + dM
    return L[np.ix_(PLANAR, PLANAR)] if planar else L


@dataclass(frozen=True)
class WorldFixedResponse:
    """The canonical-form blocks with the load stiffness of a world-fixed load eliminated."""

    load_stiffness: np.ndarray
    compliance: np.ndarray
    stiffness: np.ndarray | None
    W_f: np.ndarray
    R_f: np.ndarray


def world_fixed_response(canonical, L_w: np.ndarray, stiffness: np.ndarray | None = None) -> WorldFixedResponse:
    """``C_eff``, ``K_eff``, ``W_f,eff``, ``R_f,eff`` (module docstring) from a canonical form with
    inputs ``(w, x)``; ``stiffness`` is ``K_g`` when known (else ``K_eff`` is None)."""
    C = -canonical.W("u")
    Wf, Rf, Ru = canonical.W("f"), canonical.R("f"), canonical.R("u")
    n = C.shape[0]
    I = np.eye(n)
    A = I - L_w @ C                                    # (I − L C)
    C_eff = np.linalg.solve(A.T, C.T).T                # C (I − L C)^{-1}
    W_eff = np.linalg.solve(A.T, Wf.T).T               # W_f (I − L C)^{-1}
    R_eff = Rf - Wf @ L_w @ np.linalg.solve(I - C @ L_w, Ru)
    K_eff = None if stiffness is None else stiffness - L_w
    return WorldFixedResponse(L_w, C_eff, K_eff, W_eff, R_eff)


@dataclass(frozen=True)
class StabilityCheck:
    """Eigenvalues of the symmetric part of ``K_g`` (ascending), SI and length-scaled, and the
    direction (object motion, SI components) of the smallest one."""

    eigenvalues: np.ndarray
    eigenvalues_scaled: np.ndarray
    length: float
    direction: np.ndarray
    direction_label: str
    stable: bool

    @property
    def smallest(self) -> float:
        return float(self.eigenvalues[0])

    def warning(self) -> str | None:
        if self.stable:
            return None
        return (f"grasp stiffness is not positive definite: smallest eigenvalue of its symmetric part "
                f"{self.smallest:.3g} (SI, {{B}} components; {self.eigenvalues_scaled[0]:.3g} N/m with rotations "
                f"scaled by L = {self.length:.3g} m), direction mostly {self.direction_label}: the grasp is "
                "unstable for that object motion")

    def to_dict(self) -> dict:
        return {"stable": self.stable, "eigenvalues": self.eigenvalues.tolist(),
                "eigenvalues_scaled": self.eigenvalues_scaled.tolist(), "length": self.length,
                "smallest": self.smallest, "direction": self.direction.tolist(),
                "direction_label": self.direction_label}


def stiffness_check(K: np.ndarray, length: float, *, rtol: float = 1e-9) -> StabilityCheck:
    """Is ``sym(K)`` positive definite? A value ``≤ rtol · max|eig|`` counts as non-positive.

    The eigen-decomposition is taken on the length-scaled ``K̃`` (so that the direction compares
    translations and rotations in metres); the SI eigenvalues are those of ``sym(K)`` itself
    (same signs, by Sylvester's law of inertia).
    """
    K = np.asarray(K, dtype=float)
    n = K.shape[0]
    if not length > 0:
        raise ForceInputError(f"characteristic length must be positive, got {length}")
    d = np.ones(n)
    rot = slice(3, 6) if n == 6 else slice(2, 3)
    d[rot] = 1.0 / length
    Ks = d[:, None] * K * d[None, :]
    ev_s, V = lapack.eigh(0.5 * (Ks + Ks.T))          # numpy.linalg.eigh / eigvalsh, the same kernels
    ev = lapack.eigvalsh_stack(0.5 * (K + K.T))
    v = V[:, 0]
    u = v * d                                          # ũ = D^{-1} u  ->  u = D ũ (rotations in rad)
    u = u / np.linalg.norm(u)
    u = u if u[np.argmax(np.abs(u))] > 0 else -u
    names = AXES_SPATIAL if n == 6 else AXES_PLANAR
    label = names[int(np.argmax(np.abs(v)))]
    stable = bool(ev_s[0] > rtol * np.abs(ev_s).max())
    return StabilityCheck(ev, ev_s, float(length), u, label, stable)


__all__ = ["load_stiffness", "world_fixed_response", "WorldFixedResponse", "stiffness_check", "StabilityCheck"]
