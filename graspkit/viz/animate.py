"""The grasp's modes for display, and their poses (joints and object moved by δq, δu).

A :class:`Mode` is one solution ``dy`` of the FGM (blocks by variable name) with a name such as
``kinematic_1``, ``pure_squeeze_2``, ``spurious_squeeze_1``, ``redundant_1`` or
``response_sigma_r_1`` (Find-X response to a unit synergy reference).

The subspaces come from :func:`graspkit.analysis.subspaces.decompose`; bases are then re-chosen where the
paper does so for its figures: kinematic displacements with ``δu`` along the object axes (eqs.
70-72, 80-82, via :func:`graspkit.analysis.subspaces.kinematic_displacement`) and pure squeezes as
pairs of opposite forces along the line joining two contacts (Figure 6(d), via
:func:`graspkit.analysis.subspaces.squeeze`), longest pairs first; directions these do not reach are
filled from the decomposition's basis.

Display amplitude (3D scenes, :func:`display_amplitude`): a mode is scaled so that the largest
displacement of a contact point (hand or object side) or of an object "corner" is 20% of the
object size D, times the user's ``scale``; joints the contacts do not constrain (a free finger) are
shown saturated at ±1 rad (:func:`saturate`) instead of setting the amplitude. A mode that moves
no contact or object point is scaled so its largest joint rotation is 0.3 rad; one that moves
nothing at all so its largest contact force equals the largest preload force (1 N without one).
Planar figures (``planar.py``) keep :func:`mode_amplitude`: largest joint / object rotation 0.3 rad
or object translation 0.15 L (L the scene size).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from itertools import combinations

import numpy as np

from ..exceptions import UnknownName
from ..kinematics.spatial import exp_so3

__all__ = ["Mode", "compute_modes", "resolve_mode", "mode_amplitude", "display_amplitude", "saturate",
           "object_pose_at", "u_to_twist",
           "contact_forces_world", "world_forces_to_f"]


@dataclass
class Mode:
    """One displayed solution of the FGM: ``values[var]`` is its block of ``dy``."""

    name: str
    kind: str            # kinematic, pure_squeeze, spurious_squeeze, redundant, response
    label: str
    values: dict = field(default_factory=dict)

    def get(self, var: str, n: int = 0) -> np.ndarray:
        v = self.values.get(var)
        return np.zeros(n) if v is None else np.asarray(v, dtype=float)


# ----------------------------------------------------------------------------------------------
def u_to_twist(u, planar: bool) -> tuple[np.ndarray, np.ndarray]:
    """``(v, w)`` (3 + 3) of an object configuration vector (3 planar: ux, uy, u_alpha)."""
    u = np.asarray(u, dtype=float).ravel()
    if planar or u.size == 3:
        return np.array([u[0], u[1], 0.0]), np.array([0.0, 0.0, u[2]])
    return u[:3].copy(), u[3:6].copy()


def object_pose_at(g_ab: np.ndarray, du, planar: bool, u_param: str = "world") -> np.ndarray:
    """Object pose after the displacement ``du`` ("world": translate the {B} origin along world axes
    and rotate about world-parallel axes through it; "body": ``g_ab exp(du^)`` to first order)."""
    v, w = u_to_twist(du, planar)
    g = np.array(g_ab, dtype=float)
    out = np.eye(4)
    if u_param == "body":
        R = g[:3, :3]
        out[:3, :3] = R @ exp_so3(w)
        out[:3, 3] = g[:3, 3] + R @ v
    else:
        out[:3, :3] = exp_so3(w) @ g[:3, :3]
        out[:3, 3] = g[:3, 3] + v
    return out


def contact_forces_world(lin, f) -> np.ndarray:
    """World force vectors (p x 3) of contact-force components ``f`` (object contact frames)."""
    f = np.asarray(f, dtype=float).ravel()
    Rs = lin.reference.contact_rotations_world
    Bs = lin.reference.B
    out, k = [], 0
    for R, B in zip(Rs, Bs):
        n = B.shape[1]
        w = B @ f[k:k + n]
        out.append(R @ w[:3])
        k += n
    return np.array(out)


def world_forces_to_f(lin, F) -> np.ndarray:
    """Contact-force components (length c) of world force vectors ``F`` (p x 3), projected on the
    directions each contact model transmits."""
    parts = []
    for R, B, Fi in zip(lin.reference.contact_rotations_world, lin.reference.B, np.asarray(F, dtype=float)):
        w = np.concatenate([R.T @ Fi, np.zeros(3)])
        parts.append(B.T @ w)
    return np.concatenate(parts)


# ----------------------------------------------------------------------------------------------
def _independent(vecs: list[np.ndarray], v: np.ndarray, tol: float = 1e-6) -> bool:
    if np.linalg.norm(v) < 1e-12:
        return False
    if not vecs:
        return True
    M = np.column_stack(vecs + [v])
    s = np.linalg.svd(M / np.linalg.norm(M, axis=0), compute_uv=False)
    return s[-1] > tol


def _pair_candidates(lin) -> list[tuple[str, np.ndarray]]:
    """Opposite unit forces along the line of each pair of contacts (compressive), longest first,
    ties broken by the distance of the pair's midpoint from the palm origin."""
    P = np.asarray(lin.reference.contact_positions_world, dtype=float)
    names = list(lin.contact_names)
    cands = []
    for i, j in combinations(range(len(P)), 2):
        d = P[j] - P[i]
        L = np.linalg.norm(d)
        if L < 1e-12:
            continue
        F = np.zeros_like(P)
        F[i] = d / L
        F[j] = -d / L
        key = (-round(L, 6), float(np.linalg.norm((P[i] + P[j]) / 2)))
        cands.append((key, f"{names[i]}-{names[j]}", world_forces_to_f(lin, F)))
    cands.sort(key=lambda t: t[0])
    return [(lab, f) for _, lab, f in cands]


def _from_basis(sub, system):
    return [system.split(sub.basis[:, i]) for i in range(sub.dim)]


def compute_modes(system, lin, *, rtol: float | None = None, kinds=None) -> dict[str, Mode]:
    """The displayed modes of ``system`` (a BlockSystem of ``lin``), in order: kinematic, pure
    squeeze, spurious squeeze, redundant, then Find-X responses to unit synergy inputs."""
    from ..core.rank import DEFAULT_RTOL
    from ..core.solve import find_x
    from ..analysis.subspaces import decompose, kinematic_displacement, scaled_null_space, squeeze

    rtol = DEFAULT_RTOL if rtol is None else rtol
    space = scaled_null_space(system, rtol)
    dec = decompose(system, rtol=rtol, space=space)
    kinds = kinds or ("kinematic", "pure_squeeze", "spurious_squeeze", "redundant", "response")
    modes: dict[str, Mode] = {}
    nw = lin.nw
    axes = ["x", "y", "alpha"] if lin.planar else ["x", "y", "z", "rx", "ry", "rz"]

    if "kinematic" in kinds and dec["kinematic"].dim:
        found, us = [], []
        for j in range(nw):
            if len(found) == dec["kinematic"].dim:
                break
            e = np.zeros(nw)
            e[j] = 1.0
            r = kinematic_displacement(system, e, rtol, space=space)
            if r.feasible and _independent(us, r.values["u"]):
                found.append((f"δu_{axes[j]} = 1", r.values))
                us.append(r.values["u"])
        if len(found) < dec["kinematic"].dim:       # no axis-aligned displacement: decomposition basis
            for vals in _from_basis(dec["kinematic"], system):
                if len(found) < dec["kinematic"].dim and _independent(us, vals["u"]):
                    found.append(("kinematic grasp displacement", vals))
                    us.append(vals["u"])
        for k, (lab, vals) in enumerate(found, 1):
            modes[f"kinematic_{k}"] = Mode(f"kinematic_{k}", "kinematic", f"kinematic grasp displacement {lab}", vals)

    if "pure_squeeze" in kinds and dec["pure_squeeze"].dim:
        found, fs = [], []
        for lab, f in _pair_candidates(lin):
            if len(found) == dec["pure_squeeze"].dim:
                break
            r = squeeze(system, f, rtol, space=space)
            if r.feasible and _independent(fs, r.values["f"]):
                found.append((f"pair {lab}", r.values))
                fs.append(r.values["f"])
        for vals in _from_basis(dec["pure_squeeze"], system):
            if len(found) < dec["pure_squeeze"].dim and _independent(fs, vals["f"]):
                found.append(("", vals))
                fs.append(vals["f"])
        for k, (lab, vals) in enumerate(found, 1):
            modes[f"pure_squeeze_{k}"] = Mode(f"pure_squeeze_{k}", "pure_squeeze",
                                              f"pure squeeze s{k}" + (f" ({lab})" if lab else ""), vals)

    for kind, title in (("spurious_squeeze", "spurious squeeze"), ("redundant", "redundant motion of the hand")):
        if kind in kinds:
            for k, vals in enumerate(_from_basis(dec[kind], system), 1):
                modes[f"{kind}_{k}"] = Mode(f"{kind}_{k}", kind, f"{title} {k}", vals)

    if "response" in kinds:
        for inp in system.inputs:
            if inp in ("sigma_r", "sigma", "eta"):
                for k in range(system.sizes[inp]):
                    e = np.zeros(system.sizes[inp])
                    e[k] = 1.0
                    try:
                        r = find_x(system, {inp: e}, rtol=rtol)
                    except Exception:  # noqa: BLE001 (a response is optional decoration)
                        continue
                    modes[f"response_{inp}_{k + 1}"] = Mode(f"response_{inp}_{k + 1}", "response",
                                                            f"Find-X response to δ{inp}[{k + 1}] = 1",
                                                            dict(r.values))
    return modes


def resolve_mode(modes: dict, name: str | None) -> str | None:
    """Mode name from a user string: exact name, ``kind`` (first of that kind), ``kind:k`` or
    ``kind_k``; None / "all" -> None (all modes in sequence). :class:`UnknownName` lists the choices."""
    if name is None or name == "all":
        return None
    s = name.strip().replace(":", "_").replace("-", "_")
    if s in modes:
        return s
    alias = {"kinematic_grasp_displacement": "kinematic", "squeeze": "pure_squeeze", "spurious": "spurious_squeeze",
             "redundant_motion": "redundant", "find_x": "response", "findx": "response"}
    s = alias.get(s, s)
    for m in modes.values():
        if m.kind == s or m.name.startswith(s + "_"):
            return m.name
    raise UnknownName("mode", name, modes, list_max=10**6, note=None if modes else "the grasp has no modes")


def mode_amplitude(mode: Mode, L: float, scale: float = 1.0, planar: bool = False) -> float:
    """Factor turning the mode's ``dy`` into a visible displacement (see module docstring)."""
    q = mode.get("q")
    v, w = u_to_twist(mode.get("u", 3 if planar else 6), planar)
    m = max(np.abs(q).max(initial=0.0) / 0.3, np.abs(w).max(initial=0.0) / 0.3,
            np.abs(v).max(initial=0.0) / (0.15 * L))
    return scale / m if m > 1e-15 else 0.0


#: display targets of :func:`display_amplitude`
POINT_TARGET = 0.2       # largest contact / object point displacement, fraction of the object size
JOINT_CAP = 1.0          # rad: displayed joint displacements saturate here (free fingers)
JOINT_FALLBACK = 0.3     # rad: largest joint rotation of a mode that moves no contact / object point


def saturate(dq, cap: float = JOINT_CAP) -> np.ndarray:
    """Displayed joint displacement: ``cap tanh(dq / cap)`` (linear below ~cap/2, never beyond cap)."""
    dq = np.asarray(dq, dtype=float)
    return cap * np.tanh(dq / cap)


def display_amplitude(point_disp: float, qmax: float, size: float, scale: float = 1.0, fmax: float = 0.0,
                      fref: float = 1.0) -> tuple[float, str]:
    """``(amplitude, basis)`` for a mode whose unit vector moves contact / object points by at most
    ``point_disp`` (m), joints by at most ``qmax`` (rad), contact forces by at most ``fmax`` (N);
    ``size`` is the object size. ``basis`` says which rule set it: "points", "joints" or "forces"."""
    if point_disp > 1e-3 * qmax * size and point_disp > 1e-12 * size:
        return scale * POINT_TARGET * size / point_disp, "points"
    if qmax > 1e-12:
        return scale * JOINT_FALLBACK / qmax, "joints"
    if fmax > 1e-12:
        return scale * fref / fmax, "forces"
    return 0.0, "none"
