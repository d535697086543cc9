"""Contact models (selection matrices ``B_i``, eq. 4), contact stiffness (eq. 24) and contact frames.

A contact ``i`` transmits ``c_i`` wrench components, expressed in the object contact frame
{C_i^o}: ``w_i = B_i f_i`` with ``B_i`` (6 x c_i) a column selection of the identity, wrench order
``[fx, fy, fz, mx, my, mz]``.

Spatial models (contact frame z axis = contact normal, pointing INTO the object):

==================  ===  =========================
``frictionless``      1  fz
``hard_finger``       3  fx, fy, fz
``soft_finger``       4  fx, fy, fz, mz
``complete``          6  fx, fy, fz, mx, my, mz
==================  ===  =========================

Planar models (plane xy of the world; contact frame z axis = world z, the plane normal; when a
normal is given it is the frame's y axis, pointing INTO the object, and x = y x z; the normal must
lie in the plane):

========================  ===  ==============
``planar_frictionless``     1  fy (the normal)
``planar_hard_finger``      2  fx, fy
``planar_complete``         3  fx, fy, mz
========================  ===  ==============

With neither a normal nor a rotation a planar contact frame is parallel to the world axes (the
paper's examples, sec. 9: all contact frames parallel to the palm frame {A}).

Spatial tangent axes: x is the axis of the frame the contact is given in (link or world) least
aligned with the normal, made orthogonal to it; y = z x x (:func:`frame_from_normal`). Give an
explicit ``rotation`` to choose them yourself.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field

import numpy as np

from ..exceptions import ModelError, StiffnessError, UnknownName
from ..core.linearization import expand_stiffness
from .spatial import hat, is_rotation

# model name -> indices of the transmitted wrench components [fx, fy, fz, mx, my, mz]
CONTACT_MODELS: dict[str, tuple[int, ...]] = {
    "frictionless": (2,),
    "hard_finger": (0, 1, 2),
    "soft_finger": (0, 1, 2, 5),
    "complete": (0, 1, 2, 3, 4, 5),
    "planar_frictionless": (1,),
    "planar_hard_finger": (0, 1),
    "planar_complete": (0, 1, 5),
}
PLANAR_MODELS = frozenset(m for m in CONTACT_MODELS if m.startswith("planar_"))
COMPONENT_NAMES = ("fx", "fy", "fz", "mx", "my", "mz")
# which stiffness kind ("normal", "tangential", "torsional", "rolling") each component has: forces
# along the normal / in the tangent plane, moments about the normal (torsional: soft_finger's mz,
# complete's mz) or about a tangent axis (rolling / bending: complete's mx, my, and planar_complete's
# mz, a rotation about the plane's normal z, which is perpendicular to the contact normal y)
_KIND_SPATIAL = ("tangential", "tangential", "normal", "rolling", "rolling", "torsional")
_KIND_PLANAR = ("tangential", "normal", "tangential", "rolling", "rolling", "rolling")

#: model -> stiffness kind of each transmitted component (docs/config.md, "Contact stiffness")
#: The keys of a contact stiffness mapping (config ``stiffness`` / ``contact_stiffness``).
STIFFNESS_KEYS = ("normal", "tangential", "torsional", "rolling")

STIFFNESS_KINDS: dict[str, tuple[str, ...]] = {
    m: tuple((_KIND_PLANAR if m.startswith("planar_") else _KIND_SPATIAL)[k] for k in idx)
    for m, idx in CONTACT_MODELS.items()}


def _check_model(model: str) -> None:
    if model not in CONTACT_MODELS:
        raise UnknownName("contact model", model, CONTACT_MODELS, n=3)


def selection_matrix(model: str) -> np.ndarray:
    """``B_i`` (6 x c_i) of a contact model (eq. 4): columns of I_6 selecting the transmitted components."""
    _check_model(model)
    return np.eye(6)[:, list(CONTACT_MODELS[model])]


def component_labels(model: str) -> tuple[str, ...]:
    """Names of the transmitted components, e.g. ``("fx", "fy", "fz")`` for ``hard_finger``."""
    _check_model(model)
    return tuple(COMPONENT_NAMES[k] for k in CONTACT_MODELS[model])


def stiffness_matrix(model: str, stiffness, *, name: str = "contact") -> np.ndarray:
    """Contact stiffness block ``K_ci`` (c_i x c_i, eq. 24), in the contact frame's components.

    ``stiffness`` is a scalar (``k I``), a dict with keys ``normal``, ``tangential``, ``torsional``,
    ``rolling`` (component kinds: :data:`STIFFNESS_KINDS`; ``torsional`` for the moment about the
    normal, ``rolling`` for moments about a tangent axis: complete's mx, my and planar_complete's mz;
    missing kinds default to ``normal``), or a full symmetric positive definite c_i x c_i matrix.
    Units N/m for forces, N*m/rad for moments.
    """
    _check_model(model)
    idx = CONTACT_MODELS[model]
    ci = len(idx)
    if isinstance(stiffness, dict):
        unknown = set(stiffness) - set(STIFFNESS_KEYS)
        if unknown:
            raise StiffnessError(f"{name}: unknown stiffness keys {sorted(unknown)} (use {', '.join(STIFFNESS_KEYS)})")
        if "normal" not in stiffness:
            raise StiffnessError(f"{name}: a stiffness dict needs at least 'normal'")
        kinds = _KIND_PLANAR if model in PLANAR_MODELS else _KIND_SPATIAL
        K = np.diag([float(stiffness.get(kinds[k], stiffness["normal"])) for k in idx])
        return expand_stiffness(name, K, ci, f"force components of {model}")
    return expand_stiffness(name, stiffness, ci, f"force components of {model}")


@dataclass
class Contact:
    """A contact of a hand link with the object.

    Args:
        name: label (used in ``f_labels`` as ``"<name>.fx"``).
        link: name of the hand link (URDF link) carrying the contact.
        point: contact point (m), in ``frame`` coordinates.
        normal: contact normal pointing INTO the object, in ``frame`` axes (normalised; a zero normal
            is an error). Spatial models: the contact frame's z axis. Planar models: its y axis.
        rotation: explicit 3x3 rotation of the contact frame (columns = its axes in ``frame`` axes);
            overrides ``normal``.
        frame: ``"link"`` (point/normal/rotation in the link frame) or ``"world"`` (in the world
            frame {A} at the hand's reference configuration).
        model: one of :data:`CONTACT_MODELS`.
        stiffness: see :func:`stiffness_matrix` (default 1.0).
    """

    name: str
    link: str
    point: tuple | np.ndarray
    normal: tuple | np.ndarray | None = None
    rotation: np.ndarray | None = None
    frame: str = "link"
    model: str = "hard_finger"
    stiffness: float | dict | np.ndarray = 1.0
    notes: list = field(default_factory=list, compare=False)

    def __post_init__(self):
        _check_model(self.model)
        if self.frame not in ("link", "world"):
            raise ModelError(f"contact {self.name!r}: frame must be 'link' or 'world', got {self.frame!r}")
        p = np.asarray(self.point, dtype=float).reshape(-1)
        if p.shape != (3,) or not np.all(np.isfinite(p)):
            raise ModelError(f"contact {self.name!r}: point must be 3 finite numbers, got {self.point!r}")
        self.point = p
        if self.rotation is not None:
            R = np.asarray(self.rotation, dtype=float)
            if not is_rotation(R, 1e-6):
                raise ModelError(f"contact {self.name!r}: rotation is not a proper rotation matrix")
            self.rotation = R
        if self.normal is not None:
            n = np.asarray(self.normal, dtype=float).reshape(-1)
            if n.shape != (3,) or not np.all(np.isfinite(n)):
                raise ModelError(f"contact {self.name!r}: normal must be 3 finite numbers, got {self.normal!r}")
            norm = np.linalg.norm(n)
            if norm < 1e-12:
                raise ModelError(f"contact {self.name!r}: the normal is zero; give a direction pointing into the object")
            if abs(norm - 1.0) > 1e-9:
                msg = f"contact {self.name!r}: normal {n.tolist()} has length {norm:.6g}; normalised"
                self.notes.append(msg)
                warnings.warn(msg, stacklevel=3)
            self.normal = n / norm
        self.K = stiffness_matrix(self.model, self.stiffness, name=f"contact {self.name!r}")

    @property
    def planar(self) -> bool:
        return self.model in PLANAR_MODELS

    @property
    def B(self) -> np.ndarray:
        """Selection matrix ``B_i`` (6 x c_i), eq. 4."""
        return selection_matrix(self.model)

    @property
    def size(self) -> int:
        return len(CONTACT_MODELS[self.model])

    @property
    def labels(self) -> tuple[str, ...]:
        return tuple(f"{self.name}.{c}" for c in component_labels(self.model))


def frame_from_normal(n) -> np.ndarray:
    """Rotation whose z axis is the unit vector ``n``; x is the coordinate axis (of the frame ``n``
    is given in) least aligned with ``n`` (lowest index on ties) made orthogonal to it, y = z x x.
    Deterministic, and invariant under moving the frame ``n`` is given in."""
    n = np.asarray(n, dtype=float) / np.linalg.norm(n)
    e = np.eye(3)[int(np.argmin(np.abs(n)))]
    x = e - e.dot(n) * n
    x /= np.linalg.norm(x)
    return np.column_stack([x, hat(n) @ x, n])


def planar_frame_from_normal(n, plane_normal=(0.0, 0.0, 1.0), *, name: str = "contact") -> np.ndarray:
    """Rotation with y = the in-plane normal ``n``, z = the plane normal, x = y x z.

    Raises ModelError if ``n`` is not in the plane (|n . z| > 1e-6).
    """
    z = np.asarray(plane_normal, dtype=float)
    n = np.asarray(n, dtype=float) / np.linalg.norm(n)
    if abs(n.dot(z)) > 1e-6:
        raise ModelError(f"{name}: a planar contact's normal must lie in the plane xy, got {np.round(n, 6).tolist()}")
    y = n - n.dot(z) * z
    y /= np.linalg.norm(y)
    return np.column_stack([hat(y) @ z, y, z])


_FRAME_MEMO: dict[bytes, np.ndarray] = {}


def contact_rotation_local(contact: Contact) -> np.ndarray | None:
    """Rotation of a contact frame in the axes of the frame it is given in (link or world):
    ``contact_rotation_world(contact, R_frame) == R_frame @ contact_rotation_local(contact)``.

    None for planar contacts given by a normal (or by nothing), whose frame depends on the given
    frame's world pose (the plane normal is the world z axis). :func:`frame_from_normal` is memoised by the normal's value
    (read-only results), as ``linearize`` asks for it on every call.
    """
    if contact.rotation is not None:
        return contact.rotation
    if contact.planar or contact.normal is None:
        return None
    key = np.asarray(contact.normal, dtype=float).tobytes()
    F = _FRAME_MEMO.get(key)
    if F is None:
        if len(_FRAME_MEMO) > 4096:
            _FRAME_MEMO.clear()
        F = _FRAME_MEMO[key] = frame_from_normal(contact.normal)
        F.setflags(write=False)
    return F


def contact_rotation_world(contact: Contact, R_frame: np.ndarray) -> np.ndarray:
    """World rotation of the contact frame; ``R_frame`` is the world rotation of the frame the
    contact is given in (the link's at the reference configuration, or I for ``"world"``).

    The tangent axes are chosen in the given frame's coordinates (:func:`frame_from_normal`), so a
    contact given on a link keeps its frame when the whole hand is moved. Planar frames use the
    world z axis (expressed in the given frame) as the plane normal.
    """
    R_frame = np.asarray(R_frame, dtype=float)
    if contact.rotation is not None:
        return R_frame @ contact.rotation
    if contact.normal is not None:
        if contact.planar:
            plane_normal = R_frame.T @ np.array([0.0, 0.0, 1.0])
            return R_frame @ planar_frame_from_normal(contact.normal, plane_normal, name=f"contact {contact.name!r}")
        return R_frame @ frame_from_normal(contact.normal)
    if contact.planar:
        return np.eye(3)
    raise ModelError(f"contact {contact.name!r}: a {contact.model} contact needs a normal or a rotation")


def contact_normal_components(contact: Contact) -> np.ndarray | None:
    """The inward normal in the components of the contact's force part (object contact frame), or
    None when no normal was given.

    With a ``normal`` only, it is the frame's z axis (spatial: ``[0, 0, 1]``; frictionless ``[1]``)
    or y axis (planar: ``[0, 1]``; planar frictionless ``[1]``). With both ``rotation`` and
    ``normal`` (both in ``frame`` axes) the normal is ``rotationᵀ n`` in the frame's components: the
    frame stays as given (e.g. parallel to the palm) and the normal is the true one for friction.
    """
    if contact.normal is None:
        return None
    if contact.model in ("frictionless", "planar_frictionless"):
        return np.ones(1)
    if contact.rotation is None:
        return np.array([0.0, 1.0]) if contact.planar else np.array([0.0, 0.0, 1.0])
    n = contact.rotation.T @ contact.normal
    if contact.planar:
        if abs(n[2]) > 1e-6:
            raise ModelError(f"contact {contact.name!r}: a planar contact's normal must lie in the plane of its frame")
        n = n[:2] / np.linalg.norm(n[:2])
    return n


def normal_world(R_ac: np.ndarray, n_components: np.ndarray | None, planar: bool) -> np.ndarray:
    """Unit inward normal in world axes from its components in a contact frame of world rotation
    ``R_ac`` (3x3): ``R_ac[:, :k] n`` for the k force components of the frame, or the frame's normal
    axis (z; planar: y) for a single normal component (frictionless) or no components (None: the
    convention of a frame given without a normal)."""
    R = np.asarray(R_ac, dtype=float)[:3, :3]
    if n_components is None or np.size(n_components) == 1:
        return R[:, 1].copy() if planar else R[:, 2].copy()
    n = R[:, :np.size(n_components)] @ np.ravel(n_components)
    return n / np.linalg.norm(n)


def contact_normal_world(contact: Contact, g_ac: np.ndarray) -> np.ndarray:
    """The inward normal of ``contact`` in world axes, with ``g_ac`` (4x4) the world pose of its
    frame: the true normal (:func:`contact_normal_components`) when one was given, else the frame's
    normal axis (:func:`normal_world`)."""
    return normal_world(np.asarray(g_ac)[:3, :3], contact_normal_components(contact), contact.planar)
