"""The grasp's modes for display, and their poses (joints and object moved by δq, δu).

A :class:`Mode` (= :class:`graspkit.analysis.modes.NamedMode`) is one solution ``dy`` of the FGM
(blocks by variable name) with a name such as ``kinematic_1``, ``pure_squeeze_2``,
``spurious_squeeze_1``, ``redundant_1`` or ``response_sigma_r_1`` (Find-X response to a unit
synergy reference). The bases are the named ones of :mod:`graspkit.analysis.modes` (kinematic
displacements along the object axes, pure squeezes as contact pairs), computed there once for
``graspkit modes``, the viewer, the figures and the Python API.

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

import numpy as np

from ..analysis.modes import NamedMode, contact_forces_world, named_modes, world_forces_to_f
from ..exceptions import UnknownName
from ..kinematics.spatial import exp_so3

__all__ = ["Mode", "compute_modes", "resolve_mode", "mode_amplitude", "display_amplitude", "saturate",
           "object_pose_at", "u_to_twist",
           "contact_forces_world", "world_forces_to_f"]


#: a displayed mode (the analysis' named mode: ``name``, ``kind``, ``label``, ``values``, ``get``)
Mode = NamedMode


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


#: the subspaces whose modes the viewer and the figures show, in display order
DISPLAY_KINDS = ("kinematic", "pure_squeeze", "spurious_squeeze", "redundant")


def compute_modes(system, lin, *, rtol: float | None = None, kinds=None) -> dict[str, Mode]:
    """The displayed modes of ``system`` (a BlockSystem of ``lin``), in order: kinematic, pure
    squeeze, spurious squeeze, redundant (the named bases of :func:`graspkit.analysis.modes.named_modes`,
    the same as ``graspkit modes``), then Find-X responses to unit synergy inputs (``response``)."""
    from ..core.rank import DEFAULT_RTOL
    from ..core.solve import find_x

    rtol = DEFAULT_RTOL if rtol is None else rtol
    kinds = tuple(kinds or DISPLAY_KINDS + ("response",))
    sub = [k for k in DISPLAY_KINDS if k in kinds]
    named = named_modes(system, rtol, kinds=sub, lin=lin) if sub else {}
    modes: dict[str, Mode] = {n: m for kind in sub for n, m in named.items() if m.kind == kind}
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
    ``kind_k``; None / "all" -> None (all modes in sequence); "none" -> "none" (the scene alone, no
    mode). :class:`UnknownName` lists the choices."""
    if name is None or name == "all":
        return None
    if name.strip().lower() == "none":
        return "none"
    s = name.strip().replace(":", "_").replace("-", "_")
    if s in modes:
        return s
    alias = {"kinematic_grasp_displacement": "kinematic", "squeeze": "pure_squeeze", "spurious": "spurious_squeeze",
             "redundant_motion": "redundant", "find_x": "response", "findx": "response"}
    s = alias.get(s, s)
    for m in modes.values():
        if m.kind == s or m.name.startswith(s + "_"):
            return m.name
    raise UnknownName("mode", name, [*modes, "none", "all"], list_max=10**6,
                      note=None if modes else "the grasp has no modes; none (the scene alone) remains")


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
