"""A grasp (hand + contacts + object frame + preload + actuation) and its linearisation.

:func:`linearize` evaluates, at the hand's reference configuration and the object's reference
pose (``u = 0``), the matrices of the Fundamental Grasp Equation (33):

* ``G``  (eq. 6):   ``^bG = [Ad_{g_{b c_i}}^{-T} B_i ...]``, body frame {B}, ``w + G f = 0`` (7).
* ``Gt`` (eq. 14):  ``G_t^T = G^T J_o``, ``J_o`` mapping ``u-dot`` to the body twist (13).
* ``J``  (eq. 17):  ``^{c^o}J_i = B_i^T Ad_{g_{c_i a}} ^aJ_i``, ``^aJ_i`` the WORLD Jacobian of the
  link carrying contact i.
* ``Q``  (eqs. 22, 107): ``Q = sum_i sum_k (d ^aJ_i / d q_k)^T w_i^a`` (column k), with the world
  wrench ``w_i^a = Ad_{g_{a c_i}}^{-T} B_i f_i`` of the preload held fixed (object fixed).
* ``U``  (eqs. 22, 114-120): ``U_j = sum_i ^aJ_i^T (xi_oj x* w_i^a)``, ``xi_oj`` the world twist of
  object coordinate j (the preload moves rigidly with the object).
* ``S``, ``Sigma`` (eqs. 29, 31): from a synergy function ``q_r = f(sigma)`` by central finite
  differences, ``Sigma = d(S^T tau-bar)/d sigma`` with ``tau-bar = J^T f-bar``; or, for a map given
  by its Jacobian ``S`` and Hessians ``S_hessian``, ``Sigma = sum_j tau-bar_j S_hessian[j]``.

Object coordinates ``u`` ("world", default): translation of the {B} origin along world axes, then
rotation about world-parallel axes through the {B} origin (Pinocchio LOCAL_WORLD_ALIGNED):
``J_o = blkdiag(R_ab^T, R_ab^T)``, ``xi_oj = [e_j; 0]`` (j < 3) and ``[p_b x e_j; e_j]``.
"body": ``J_o = I``, ``xi_oj = Ad_{g_ab} e_j``.

Planar grasps (plane xy): rows/columns ``[0, 1, 5]`` = (vx, vy, wz) / (fx, fy, mz) of G, Gt, U.

The matrix-level core downstream never imports this module: it gets a plain
:class:`~graspkit.core.linearization.Linearization`. Joint coordinates are the hand's independent
joints (``hand.joint_names``), mimic coupling applied (``J S_m``, ``S_m^T Q S_m``, ``S_m^T U``).
"""

from __future__ import annotations

import operator
from dataclasses import dataclass, field
from typing import Callable, Sequence

import numpy as np

from .contacts import CONTACT_MODELS, Contact, contact_normal_components, contact_rotation_local, contact_rotation_world
from ..exceptions import ModelError
from ..core.memo import remember
from .hand import (Hand, _contract_hessians, check_hessian_layout, frame_placement_world, hessian_wrench_product,
                   joint_world_jacobians, kinematics)
from ..core.linearization import Linearization, ReferenceGeometry, expand_stiffness
from ..core.scaling import grasp_matrix_scales, scaled_pinv
from .spatial import adjoint, coadjoint, dual_cross_matrix, homogeneous, inverse, is_rotation

PLANAR_INDICES = [0, 1, 5]   # (vx, vy, wz) / (fx, fy, mz)
_EYE4 = np.eye(4)
_EYE4.setflags(write=False)
_EYE6 = np.eye(6)
_EYE6.setflags(write=False)
U_PARAMS = ("world", "body")


@dataclass
class ObjectFrame:
    """The object frame {B} at the reference.

    Args:
        position: origin of {B} in world (m); None -> centroid of the contact points.
        rotation: 3x3 world rotation of {B}; None -> identity (parallel to the palm frame {A}).
        u_param: ``"world"`` or ``"body"`` parametrisation of ``u`` (module docstring).
        shape: display shape dict (``{"type": "sphere", "radius": r}``, box, cylinder, mesh): carried
            along for the viewer only.
    """

    position: Sequence[float] | None = None
    rotation: np.ndarray | None = None
    u_param: str = "world"
    shape: dict | None = None

    def __post_init__(self):
        if self.u_param not in U_PARAMS:
            raise ModelError(f"object: u_param must be one of {U_PARAMS}, got {self.u_param!r}")
        if self.rotation is not None and not is_rotation(self.rotation, 1e-6):
            raise ModelError("object: rotation is not a proper rotation matrix")

    def pose_world(self, contact_poses_world: Sequence[np.ndarray]) -> np.ndarray:
        """``g_ab`` (4x4): ``position`` (default: the centroid of the contact points) and ``rotation``
        (default: identity, {B} parallel to {A}). The one statement of the object-frame default."""
        return self._pose_from_points(np.asarray(contact_poses_world, dtype=float)[:, :3, 3])

    def _pose_from_points(self, points: np.ndarray) -> np.ndarray:
        """:meth:`pose_world` from the contact points (p x 3) alone."""
        g = _EYE4.copy()
        if self.rotation is not None:
            g[:3, :3] = np.asarray(self.rotation, dtype=float)
        if self.position is None:
            g[:3, 3] = points.sum(axis=0) / len(points)        # the mean, as np.mean computes it
        else:
            g[:3, 3] = np.asarray(self.position, dtype=float).reshape(3)
        return g


@dataclass
class Grasp:
    """Everything :func:`linearize` needs.

    Args:
        hand: a :class:`~graspkit.kinematics.hand.Hand` at its reference configuration (``hand.q``).
        contacts: list of :class:`~graspkit.kinematics.contacts.Contact`.
        obj: the object frame (default :class:`ObjectFrame()`).
        preload: reference contact forces f-bar (length c, object contact frames, N / N*m); default 0.
        Kq: joint stiffness (scalar, vector of nz, or nz x nz SPD), N*m/rad.
        S: synergy matrix (nz x ns), or None; ignored when ``synergy_function`` is given.
        S_hessian: with ``S``, a non-constant synergy map given by its derivatives at the reference:
            ``S_hessian[j] = d^2 q_r,j / d sigma^2`` (nz x ns x ns); then (eq. 31)
            ``Sigma = sum_j tau-bar_j S_hessian[j]``. None: a constant S (Sigma = 0).
        Ks: synergy stiffness (scalar, vector or matrix); default identity when synergies exist.
        synergy_function: ``q_r = f(sigma)`` (independent joints), evaluated around ``sigma_ref``.
        sigma_ref: reference synergy values (default zeros of size ``n_sigma``, else ``S``'s columns, else 1).
        n_sigma: number of synergies for ``synergy_function`` if ``sigma_ref`` is not given.
        planar: plane-xy problem (nw = 3); all contacts must use planar models.
    """

    hand: Hand
    contacts: list[Contact]
    obj: ObjectFrame = field(default_factory=ObjectFrame)
    preload: Sequence[float] | None = None
    Kq: float | Sequence[float] | np.ndarray = 1.0
    S: np.ndarray | None = None
    Ks: float | Sequence[float] | np.ndarray | None = None
    S_hessian: np.ndarray | None = None
    synergy_function: Callable | None = None
    sigma_ref: Sequence[float] | None = None
    n_sigma: int | None = None
    planar: bool = False
    name: str | None = None

    def __post_init__(self):
        if not self.contacts:
            raise ModelError("a grasp needs at least one contact")
        names = [c.name for c in self.contacts]
        dup = sorted({n for n in names if names.count(n) > 1})
        if dup:
            raise ModelError(f"contact names must be unique, repeated: {dup}")
        if self.planar:
            bad = [c.name for c in self.contacts if not c.planar]
            if bad:
                raise ModelError(f"planar grasp: contacts {bad} use spatial models; use planar_hard_finger, "
                                 "planar_frictionless or planar_complete")

    @property
    def c(self) -> int:
        return sum(ct.size for ct in self.contacts)


# --------------------------------------------------------------------------------------------
# matrix-level pieces (plain numpy)
def grasp_matrix_body(g_ab, contact_poses_world, Bs) -> np.ndarray:
    """``^bG`` (6 x c), eq. 6: ``[Ad_{g_{b c_i}}^{-T} B_i]`` with ``g_{b c_i} = g_ab^{-1} g_{a c_i}``."""
    g_ba = inverse(g_ab)
    return np.hstack([coadjoint(g_ba @ g_ac) @ B for g_ac, B in zip(contact_poses_world, Bs)])


def object_jacobian(R_ab, u_param: str = "world") -> np.ndarray:
    """``J_o`` (6x6) at u = 0, eq. 13: body twist of {B} = ``J_o u-dot``."""
    if u_param == "body":
        return np.eye(6)
    Rt = np.asarray(R_ab, dtype=float).T
    Jo = np.zeros((6, 6))
    Jo[:3, :3] = Jo[3:, 3:] = Rt
    return Jo


def object_twists_world(g_ab, u_param: str = "world") -> np.ndarray:
    """Columns ``xi_oj`` (6x6): world twists (at the world origin) of the object coordinates u_j, eq. 116."""
    return adjoint(g_ab) @ object_jacobian(np.asarray(g_ab)[:3, :3], u_param)


def hand_jacobian_contact(world_jacobians, contact_poses_world, Bs) -> np.ndarray:
    """``^{c^o}J`` (c x nq), eq. 17: rows ``B_i^T Ad_{g_{c_i a}} ^aJ_i``."""
    return np.vstack([B.T @ adjoint(inverse(g_ac)) @ J for J, g_ac, B in zip(world_jacobians, contact_poses_world, Bs)])


def preload_wrenches_world(contact_poses_world, Bs, preload_blocks) -> list[np.ndarray]:
    """``w_i^a = Ad_{g_{a c_i}}^{-T} B_i f_i`` (6-vectors, world components, moments about the origin)."""
    return [coadjoint(g_ac) @ (B @ f) for g_ac, B, f in zip(contact_poses_world, Bs, preload_blocks)]


#: An entry of Q or U below this multiple of the machine epsilon times the largest magnitude of the
#: terms summed is round-off and set to exactly 0 (:func:`drop_roundoff`).
ROUNDOFF_FACTOR: float = 1e3


def drop_roundoff(M: np.ndarray, magnitude: np.ndarray) -> np.ndarray:
    """``M`` with the entries ``|M_ij| <= ROUNDOFF_FACTOR * eps * max(magnitude)`` set to 0.

    ``magnitude`` is the same sum as ``M`` taken over the absolute values of its terms; its
    largest entry is the scale at which the sum was computed. An entry far below it is round-off:
    of terms that cancel (the squeeze preload of fingertips on one rigid link) or of factors that
    are themselves round-off (Hessian entries of parallel joint axes) — Q and U of 1e-15 instead of
    0 on the Talos gripper. Left in, such noise is a "block" of the FGM that the unit-group scaling
    scales up to unit size, and a full-rank FGM looks rank deficient. Both sides change alike with
    the units, so the test is unit-invariant.
    """
    out = np.array(M, dtype=float)
    if out.size and np.size(magnitude):
        out[np.abs(out) <= ROUNDOFF_FACTOR * np.finfo(float).eps * float(np.max(magnitude))] = 0.0
    return out


def q_matrix(world_hessians, wrenches_world) -> np.ndarray:
    """``Q`` (nq x nq), eqs. 22, 107: ``Q[:, k] = sum_i (d ^aJ_i/d q_k)^T w_i^a`` (wrench fixed in world);
    round-off of cancelling terms is exactly 0 (:func:`drop_roundoff`)."""
    W, H = np.asarray(wrenches_world), np.asarray(world_hessians)
    if W.size == 0:
        return np.einsum("pa,paik->ik", W, H)
    return drop_roundoff(np.einsum("pa,paik->ik", W, H), np.einsum("pa,paik->ik", np.abs(W), np.abs(H)))


def u_matrix(world_jacobians, wrenches_world, object_twists) -> np.ndarray:
    """``U`` (nq x 6), eq. 120: ``U[:, j] = sum_i ^aJ_i^T (xi_oj x* w_i^a)``; round-off of
    cancelling terms is exactly 0 (:func:`drop_roundoff`)."""
    D = [dual_cross_matrix(w) for w in wrenches_world]
    U = sum(J.T @ Dw for J, Dw in zip(world_jacobians, D)) @ object_twists
    mag = sum(np.abs(J).T @ np.abs(Dw) for J, Dw in zip(world_jacobians, D)) @ np.abs(object_twists)
    return drop_roundoff(U, mag)


def synergy_matrices(f: Callable, sigma_ref, tau_ref, *, h: float = 1e-5,
                     h_hessian: float = 1e-4) -> tuple[np.ndarray, np.ndarray]:
    """``S = df/dsigma`` (eq. 29) and ``Sigma = d(S^T tau)/dsigma`` = Hessian of ``tau . f`` (eq. 31),
    by central finite differences: step ``h`` for S, ``h_hessian`` for Sigma (truncation error
    O(h^2) for both; the second difference divides rounding by ``h_hessian^2``, hence the larger step)."""
    s0 = np.asarray(sigma_ref, dtype=float).reshape(-1)
    ns = s0.size
    tau = np.asarray(tau_ref, dtype=float)
    ev = lambda s: np.asarray(f(s), dtype=float).reshape(-1)  # noqa: E731
    f0 = ev(s0)
    if f0.shape != tau.shape:
        raise ModelError(f"synergy function returns {f0.size} values, the hand has {tau.size} joints")
    E = np.eye(ns) * h
    S = np.column_stack([(ev(s0 + E[j]) - ev(s0 - E[j])) / (2 * h) for j in range(ns)])
    phi = lambda s: tau @ ev(s)  # noqa: E731
    Sig = np.zeros((ns, ns))
    E = np.eye(ns) * h_hessian
    for a in range(ns):
        for b in range(a, ns):
            ea, eb = E[a], E[b]
            Sig[a, b] = Sig[b, a] = ((phi(s0 + ea + eb) - phi(s0 + ea - eb) - phi(s0 - ea + eb) + phi(s0 - ea - eb))
                                     / (4 * h_hessian ** 2))
    return S, Sig


# --------------------------------------------------------------------------------------------
# contact frames on the hand
@dataclass(frozen=True)
class ContactFrame:
    """A contact frame rigidly attached to a link: ``g_{a c} = g_{a,link}(q) g_{link,c}``."""

    name: str
    link: str
    frame_id: int          # Pinocchio frame id of the link
    local: np.ndarray      # g_{link, c} (4x4)


def contact_frames(hand: Hand, contacts: Sequence[Contact]) -> list[ContactFrame]:
    """Attach each contact to its link, at the hand's current (reference) configuration: contacts
    given in the world frame are converted to the link frame with the link's pose at ``hand.q``."""
    kinematics(hand.model, hand.data, hand.q)
    return _attach(hand, contacts)


def _attach(hand: Hand, contacts: Sequence[Contact]) -> list[ContactFrame]:
    """:func:`contact_frames` without the kinematics pass (``hand.data`` must hold ``hand.q``'s)."""
    out = []
    for ct in contacts:
        fid = hand.moving_link_frame_id(ct.link, what=f"contact {ct.name!r}")
        g_al = frame_placement_world(hand.model, hand.data, fid)
        R_frame = np.eye(3) if ct.frame == "world" else g_al[:3, :3]
        R_world = contact_rotation_world(ct, R_frame)
        p_world = ct.point if ct.frame == "world" else g_al[:3, :3] @ ct.point + g_al[:3, 3]
        out.append(ContactFrame(ct.name, ct.link, fid, inverse(g_al) @ homogeneous(R_world, p_world)))
    return out


def contact_poses_world(hand: Hand, frames: Sequence[ContactFrame], q=None) -> list[np.ndarray]:
    """``g_{a c_i}`` (4x4 each) at the full configuration ``q`` (default ``hand.q``)."""
    kinematics(hand.model, hand.data, hand.q if q is None else q)
    return _poses(hand, frames)


def _poses(hand: Hand, frames: Sequence[ContactFrame]) -> list[np.ndarray]:
    """:func:`contact_poses_world` at the configuration of the last kinematics pass on ``hand.data``."""
    return [frame_placement_world(hand.model, hand.data, cf.frame_id) @ cf.local for cf in frames]


def contact_positions_world(grasp: Grasp, q=None) -> np.ndarray:
    """World contact points (p x 3, m) for independent joint values ``q`` (dict by name or array in
    ``hand.joint_names`` order; default the reference), the contacts moving with their links.
    For animations: the contact frames are fixed at the reference configuration."""
    hand = grasp.hand
    frames = contact_frames(hand, grasp.contacts)
    q_full = hand.q if q is None else hand.full_q(hand.z_from(q))
    return np.array([g[:3, 3] for g in contact_poses_world(hand, frames, q_full)])


# --------------------------------------------------------------------------------------------
def reference_grasp_matrix(grasp: Grasp) -> np.ndarray:
    """``G`` (eq. 6) of ``grasp`` at its reference (reduced to the plane for planar grasps), without the
    Hessians of a full :func:`linearize`: what a preload has to balance."""
    g_ac = contact_poses_world(grasp.hand, contact_frames(grasp.hand, grasp.contacts))
    G = grasp_matrix_body(grasp.obj.pose_world(g_ac), g_ac, [c.B for c in grasp.contacts])
    return G[PLANAR_INDICES] if grasp.planar else G


def balancing_preload(G: np.ndarray, w: np.ndarray, contacts: Sequence[Contact] = (), squeeze: float = 0.0):
    """A preload ``f̄`` with ``G f̄ + w = 0`` (eq. 8): the minimum-norm balance ``-G⁺ w`` plus, when
    ``squeeze`` is non-zero, the internal part ``(I - G⁺ G) f_n`` of a push of ``squeeze`` along every
    contact normal (a squeeze that does not disturb the balance, §4.1).

    ``G⁺`` is the pseudo-inverse in the metric of G's unit-group scaling
    (:func:`graspkit.core.scaling.scaled_pinv`): with soft-finger contacts ``f`` mixes N and N·m, and
    a plain pseudo-inverse would make the preload (and everything downstream) change with the units.
    For force-only contacts and a full-rank G it equals the plain one.

    Returns ``(f̄, squeezes)``; ``squeezes`` is False when the normal pushes have no internal component
    (the contacts cannot squeeze the object)."""
    G = np.asarray(G, dtype=float)
    Gp = scaled_pinv(G, *grasp_matrix_scales(G, [lab for c in contacts for lab in c.labels]))
    f_bar = -Gp @ np.asarray(w, dtype=float)
    if not squeeze:
        return f_bar, False
    fn, k = np.zeros(G.shape[1]), 0
    for c in contacts:
        n = contact_normal_components(c)      # the true normal, also in a frame given by its rotation
        if n is not None:
            fn[k:k + n.size] = squeeze * n    # the force components lead every contact's block
        else:
            for i, lab in enumerate(c.labels):
                if lab.endswith(".fy" if c.planar else ".fz"):
                    fn[k + i] = squeeze
        k += c.size
    f_int = fn - Gp @ (G @ fn)                                       # (I - G⁺ G) f_n
    return f_bar + f_int, bool(np.linalg.norm(f_int) >= 1e-9 * max(1.0, abs(squeeze)))


# hat(v) = (v @ _HAT).reshape(3, 3) for a 3-vector v (rows of a stack: one product for all):
# _HAT[k, 3 i + j] = -eps_ijk
_HAT = np.zeros((3, 9))
for _i, _j, _k in ((0, 1, 2), (1, 2, 0), (2, 0, 1)):
    _HAT[_k, 3 * _i + _j], _HAT[_k, 3 * _j + _i] = -1.0, 1.0
_HAT_ABS = np.abs(_HAT)
_HAT_NEG = -_HAT
_I3 = np.eye(3)
_I3.setflags(write=False)
_LAYOUTS: dict = {}


def _contact_layout(cts: Sequence[Contact]) -> tuple:
    """Per contact model sequence (memoised by names and models): for each of the c constraints the
    wrench component it transmits (``comp``) and its contact (``owner``), the block sizes and starts,
    the selection matrices ``B_i`` (read-only), the labels and the contact names."""
    key = tuple((ct.name, ct.model) for ct in cts)
    lay = _LAYOUTS.get(key)
    if lay is None:
        sizes = [ct.size for ct in cts]
        comp = np.array([k for ct in cts for k in CONTACT_MODELS[ct.model]], dtype=int)
        owner = np.repeat(np.arange(len(cts)), sizes)
        starts = np.cumsum([0] + sizes[:-1])
        Bs = [ct.B for ct in cts]
        for B in Bs:
            B.setflags(write=False)
        lay = remember(_LAYOUTS, key, (comp, owner, tuple(sizes), starts, Bs,
                                       tuple(lab for ct in cts for lab in ct.labels), tuple(ct.name for ct in cts)))
    return lay


_K_INDEX: dict = {}


def _k_index(P: int) -> np.ndarray:
    """For :func:`linearize`: the entries of K (2 x p x 6 x 6, ``[[0, h_f], [h_f, h_m]]`` per contact)
    in its hat matrices laid end to end (4 p x 9) followed by a 0 (index ``36 p``). Memoised per p."""
    Kidx = _K_INDEX.get(P)
    if Kidx is None:
        Kidx = np.full((2, P, 6, 6), 36 * P)
        Kidx[:, :, :, 3:] = np.arange(36 * P).reshape(2, P, 6, 3)
        Kidx[:, :, 3:, :3] = Kidx[:, :, :3, 3:]
        Kidx.setflags(write=False)
        remember(_K_INDEX, P, Kidx)
    return Kidx


class _Plan:
    """What :func:`linearize` needs of a grasp that does not depend on the configuration or the
    preload: the contact layout (:func:`_contact_layout`), the Pinocchio frame and joint of every
    contact, the contacts' rotations and points in their frames, ``K_c`` and ``K_q`` (read-only)
    and the labels of the reference geometry. Kept on the grasp (:func:`_plan`) and rebuilt when
    the hand, the contacts (the objects in ``grasp.contacts``), ``Kq`` or ``Ks`` are other objects;
    a :class:`~graspkit.kinematics.contacts.Contact` is a value, never changed in place."""

    def __init__(self, hand: Hand, cts: Sequence[Contact], Kq, Ks):
        self.hand, self.cts, self.Kq_in, self.Ks_in = hand, tuple(cts), Kq, Ks
        (self.comp, self.owner, self.sizes, self.starts, self.Bs, self.f_labels,
         self.names) = _contact_layout(cts)
        # X_i B_i's entries (c x 6) in one array of the poses g_{a c_i} (16 p), the p_i^ R_i (9 p), a 0:
        # X_i = [[R_i, 0], [p_i^ R_i, R_i]], column comp of contact owner per constraint
        P = len(cts)
        i, k, a = self.owner[:, None], self.comp[:, None], np.arange(6)[None, :]
        self.xb_index = np.where(k < 3, np.where(a < 3, 16 * i + 4 * a + k, 16 * P + 9 * i + 3 * (a - 3) + k),
                                 np.where(a < 3, 25 * P, 16 * i + 4 * (a - 3) + k - 3))
        self.k_index = _k_index(P)
        self.hessian_layout = check_hessian_layout()    # (once per process)
        links = [hand.moving_link_joint(ct.link, what=f"contact {ct.name!r}") for ct in cts]
        fids = [fj[0] for fj in links]
        self.fids = list(dict.fromkeys(fids))          # contacts on one link share its placement
        self.fsel = None if len(self.fids) == len(cts) else np.array([self.fids.index(f) for f in fids])
        jids = [fj[1] for fj in links]
        self.uniq = list(dict.fromkeys(jids))          # contacts on one link share J and H
        self.sel = None if len(self.uniq) == len(cts) else np.array([self.uniq.index(j) for j in jids])
        if self.sel is not None:                       # contacts grouped by joint (stable), for sums per joint
            self.by_joint = np.argsort(self.sel, kind="stable")
            self.joint_starts = np.searchsorted(np.asarray(self.sel)[self.by_joint], np.arange(len(self.uniq)))
        Ls = [contact_rotation_local(ct) for ct in cts]
        self.pts = np.array([ct.point for ct in cts])
        self.pts_col = self.pts[:, :, None]
        # the poses g_{a c_i} (16 p; bottom rows [0 0 0 1]), then room for p_i^ R_i (9 p) and a 0
        self.g_template = np.zeros(25 * len(cts) + 1)
        self.g_template[:16 * len(cts)].reshape(-1, 4, 4)[:, 3, 3] = 1.0
        world = [ct.frame == "world" for ct in cts]
        self.world = [i for i, w in enumerate(world) if w]
        self.fixed = None                              # (R, p) when every contact is given in the world
        self.L = None if any(L is None for L in Ls) else np.array(Ls)   # rotations in their frames
        self.Ls, self.world_flags = Ls, world
        if all(world):
            self.fixed = (np.array([contact_rotation_world(ct, _I3) if L is None else L for ct, L in zip(cts, Ls)]),
                          self.pts)
        self.Kq = expand_stiffness("Kq", Kq, hand.nz, "joints")
        self.Kq.setflags(write=False)
        self.Ks_by_size: dict = {}
        c = self.comp.size
        self.Kc = np.zeros((c, c))
        for ct, a, n in zip(cts, self.starts, self.sizes):
            self.Kc[a:a + n, a:a + n] = ct.K
        self.Kc.setflags(write=False)
        self.contact_links = tuple(ct.link for ct in cts)
        self.contact_models = tuple(ct.model for ct in cts)
        self.notes = tuple(n for ct in cts for n in ct.notes)
        self.Bs_tuple = tuple(self.Bs)
        self.joint_names = tuple(hand.joint_names)
        self._q_key, self._q_ref = None, None
        self._oMf = None

    def __getstate__(self) -> dict:
        """Copies and pickles do not keep the references into ``data.oMf`` (a deep copy of them
        would be a snapshot, not the new data's frames)."""
        state = dict(self.__dict__)
        state["_oMf"] = None
        return state

    def matches(self, hand: Hand, cts: Sequence[Contact], Kq, Ks) -> bool:
        mine = self.cts
        return (hand is self.hand and Kq is self.Kq_in and Ks is self.Ks_in and len(cts) == len(mine)
                and all(map(operator.is_, cts, mine)))

    def configuration(self, hand: Hand) -> dict:
        """``hand.configuration()`` (a new dict), computed again only when ``hand.q`` changed."""
        q = hand.q
        key = q.tobytes()
        if key != self._q_key:
            self._q_key, self._q_ref = key, hand.configuration()
        return dict(self._q_ref)

    def synergy_stiffness(self, ns: int) -> np.ndarray:
        """``K_sigma`` (ns x ns, read-only): the identity by default."""
        K = self.Ks_by_size.get(ns)
        if K is None:
            K = np.eye(ns) if self.Ks_in is None else expand_stiffness("Ks", self.Ks_in, ns, "synergies")
            K.setflags(write=False)
            self.Ks_by_size[ns] = K
        return K

    def poses(self, data) -> np.ndarray:
        """A new array (25 p + 1) that begins with ``g_{a c_i}`` (p x 4 x 4) of the contact frames at
        the configuration of the last kinematics pass on ``data`` (world rotations and origins written
        into it); the rest, zero, for :func:`linearize` (``p_i^ R_i``, then a 0)."""
        buf = self.g_template.copy()
        g_ac = buf[:16 * len(self.cts)].reshape(-1, 4, 4)
        R, p = g_ac[:, :3, :3], g_ac[:, :3, 3]
        if self.fixed is not None:
            R[...], p[...] = self.fixed
            return buf
        cts, pts = self.cts, self.pts
        refs = self._oMf
        if refs is None or refs[0] is not data:         # Pinocchio's SE3 of each frame, by reference
            oMf = data.oMf                              # into data.oMf (they follow every kinematics pass)
            refs = self._oMf = (data, [oMf[f] for f in self.fids])
        g_al = np.array([M.homogeneous for M in refs[1]])
        if self.fsel is not None:
            g_al = g_al.take(self.fsel, 0)
        R_al = g_al[:, :3, :3]
        if self.L is None:
            R[...] = np.array([contact_rotation_world(ct, _I3 if w else Ra) for ct, w, Ra in zip(cts, self.world_flags, R_al)])
        else:
            np.matmul(R_al, self.L, out=R)
        np.add((R_al @ self.pts_col)[:, :, 0], g_al[:, :3, 3], out=p)
        for i in self.world:
            R[i] = contact_rotation_world(cts[i], _I3) if self.Ls[i] is None else self.Ls[i]
            p[i] = pts[i]
        return buf


_PLANS: dict = {}
#: a plan's per-grasp state; the rest of its attributes (its structure) is what :data:`_PLANS` keeps
_PER_GRASP = frozenset(("hand", "cts", "Kq_in", "Ks_in", "_q_key", "_q_ref", "_oMf"))


def _array_key(value) -> tuple | None:
    """A stiffness value (number, numbers, matrix or None) as a hashable key: shape and bytes."""
    if value is None:
        return None
    a = np.asarray(value, dtype=float)
    return a.shape, a.tobytes()


def _plan_key(hand: Hand, cts: Sequence[Contact], Kq, Ks) -> tuple:
    """What a :class:`_Plan` is computed from: the hand's Pinocchio model (by identity; the URDF
    cache shares it between loads of one hand), its independent joints, every contact's value
    (name, link, model, frame, point, normal, rotation, K, notes) and the values of ``Kq``, ``Ks``."""
    return (id(hand.model), hand.nz, tuple(hand.joint_names), _array_key(Kq), _array_key(Ks),
            tuple((ct.name, ct.link, ct.model, ct.frame, ct.point.tobytes(),
                   None if ct.normal is None else ct.normal.tobytes(),
                   None if ct.rotation is None else (ct.rotation.shape, ct.rotation.tobytes()),
                   ct.K.tobytes(), tuple(ct.notes)) for ct in cts))


def _plan(grasp: Grasp) -> _Plan:
    """The :class:`_Plan` of ``grasp`` (kept on it as ``_linearize_plan``). A new grasp whose hand
    model, contacts and stiffness values equal those of an earlier plan's (a second load of one
    configuration, a sweep over postures or preloads) shares that plan's structure (memoised by
    :func:`_plan_key`; its arrays are not written after construction) with its own per-grasp state
    (hand, configuration, the references into ``data.oMf``). The memo keeps the model (so that its
    identity in the key stays unique) and the structure, not the grasp's hand and data."""
    plan = grasp.__dict__.get("_linearize_plan")
    hand, cts, Kq, Ks = grasp.hand, grasp.contacts, grasp.Kq, grasp.Ks
    if plan is None or not plan.matches(hand, cts, Kq, Ks):
        key = _plan_key(hand, cts, Kq, Ks)
        shared = _PLANS.get(key)
        if shared is None or shared[0] is not hand.model:
            plan = _Plan(hand, cts, Kq, Ks)
            remember(_PLANS, key, (hand.model, {k: v for k, v in plan.__dict__.items() if k not in _PER_GRASP}))
        else:
            plan = _Plan.__new__(_Plan)
            plan.__dict__.update(shared[1])
            plan.hand, plan.cts, plan.Kq_in, plan.Ks_in = hand, tuple(cts), Kq, Ks
            plan._q_key = plan._q_ref = plan._oMf = None
        grasp.__dict__["_linearize_plan"] = plan
    return plan


_EPS = float(np.finfo(float).eps)


def _drop_into(dest: np.ndarray, M: np.ndarray, magnitude: np.ndarray) -> np.ndarray:
    """:func:`drop_roundoff` of a float64 ``M`` written into ``dest`` (may be ``M``); returns ``dest``."""
    if dest is not M:
        np.copyto(dest, M)
    if magnitude.size:
        np.copyto(dest, 0.0, where=np.abs(M) <= ROUNDOFF_FACTOR * _EPS * float(magnitude.max()))
    return dest


_add_reduce = np.add.reduce

#: :func:`linearize` without a preload sets Q = U = 0 and skips the kinematic Hessians (False: the
#: general computation, which gives the same bits; tests/test_linearize_unpreloaded.py compares them)
_ZERO_PRELOAD_SHORTCUT = True


def linearize(grasp: Grasp) -> Linearization:
    """Linearise ``grasp`` at the hand's reference configuration and the object pose (u = 0).

    Returns a :class:`~graspkit.core.linearization.Linearization` with G, Gt, J, Q, U, Kc, Kq, S, Ks,
    Sigma (module docstring for the formulas), ``preload`` in the object contact frames, labels
    and ``meta``: ``contact_positions_world`` (p x 3), ``contact_rotations_world`` (p x 3 x 3),
    ``contact_poses`` (list of 4x4 g_{a c_i}),
    ``object_pose`` (4x4 g_ab), ``object_shape``, ``B`` (list of 6 x c_i), ``contact_links``,
    ``contact_models``, ``hand``, ``u_param``, ``J_o``, ``preload_wrench_body`` (G f-bar),
    ``q_reference`` (independent joints), ``notes``.

    One kinematics pass (joint Jacobians, frame placements, kinematic Hessians), then every
    contact at once: with ``X_i = Ad_{g_{a c_i}}^{-T} = [[R_i, 0], [p_i^ R_i, R_i]]`` and ``X_i B_i``
    its selected columns, ``^bG = Ad_{g_{ba}}^{-T} [X_i B_i]`` (6), the rows of ``J`` are
    ``(X_i B_i)^T ^aJ_i`` (17, since ``Ad_{g_{c a}} = X_i^T``), ``w_i^a = X_i B_i f_i``, ``Q`` one
    contraction of the joints' Hessians with those wrenches (107) and ``U = sum_i ^aJ_i^T D(w_i^a)
    xi_o`` (120) as two matrix products over the stacked contacts. What does not depend on the
    configuration or the preload (the contact layout, frames and joints, ``K_c``, ``K_q``) is
    computed once per grasp (:class:`_Plan`); ``K_c``, ``K_q``, ``K_sigma`` are read-only.
    """
    hand, cts = grasp.hand, grasp.contacts
    model, data = hand.model, hand.data
    plan = _plan(grasp)
    P, nv = len(cts), model.nv
    comp, owner, starts, uniq, sel = plan.comp, plan.owner, plan.starts, plan.uniq, plan.sel
    c = comp.size
    f_bar = np.zeros(c) if grasp.preload is None else np.asarray(grasp.preload, dtype=float).reshape(-1)
    if f_bar.size != c:
        raise ModelError(f"preload has {f_bar.size} values, the contacts transmit c = {c} components")
    # Q and U are linear in the preload (22, 107, 120): without one (every f-bar_i = 0) they are exactly
    # 0 (drop_roundoff's +0.0 in every entry), and the kinematic Hessians are not needed
    preloaded = bool(f_bar.any()) or not _ZERO_PRELOAD_SHORTCUT
    kinematics(model, data, hand.q, hessians=preloaded)     # the one kinematics pass
    pose_buf = plan.poses(data)                         # [g_ac (16 p), room for p_i^ R_i (9 p), 0]
    g_ac = pose_buf[:16 * P].reshape(P, 4, 4)
    R, p = g_ac[:, :3, :3], g_ac[:, :3, 3]
    Jw = joint_world_jacobians(model, data, uniq)
    if sel is not None:
        Jw = Jw.take(sel, 0)

    # object frame {B}
    obj = grasp.obj
    g_ab = obj._pose_from_points(p)
    R_b, p_b = g_ab[:3, :3], g_ab[:3, 3]

    if grasp.planar:
        _check_planar(cts, g_ac, Jw, R_b)

    pb = np.empty((P + 1, 3))
    pb[:P], pb[P] = p, p_b
    sk = (pb @ _HAT).reshape(P + 1, 3, 3)               # p_i^, p_b^
    np.matmul(sk[:P], R, out=pose_buf[16 * P:25 * P].reshape(P, 3, 3))
    XB = pose_buf.take(plan.xb_index)                   # (c, 6): column of X_i B_i per constraint
    C_ba = np.zeros((6, 6))                             # Ad_{g_ba}^{-T}, g_ba = g_ab^{-1}
    C_ba[:3, :3] = C_ba[3:, 3:] = R_b.T
    np.matmul(-R_b.T, sk[P], out=C_ba[3:, :3])
    # G, Gt, J, Q (Fortran order), U are written into views of one array: one sum checks them finite
    body = obj.u_param == "body"
    nG, nGt, nJ = 6 * c, 0 if body else 6 * c, c * nv
    out = np.empty(nG + nGt + nJ + nv * nv + nv * 6)
    G = np.matmul(C_ba, XB.T, out=out[:nG].reshape(6, c))                               # (6)
    if body:                                            # object_jacobian(R_b, u_param), inline
        Jo, Gt = _EYE6.copy(), G
    else:
        if obj.rotation is None:                        # R_b = I exactly (ObjectFrame.pose_world)
            Jo = _EYE6.copy()
        else:
            Jo = np.zeros((6, 6))
            Jo[:3, :3] = Jo[3:, 3:] = R_b.T
        Gt = np.matmul(Jo.T, G, out=out[nG:nG + nGt].reshape(6, c))                     # (14)
    o = nG + nGt
    J = np.matmul(XB[:, None, :], Jw.take(owner, 0), out=out[o:o + nJ].reshape(c, 1, nv))[:, 0]   # (17)
    o += nJ
    if not preloaded:                                   # Q = U = 0 (above)
        out[o:] = 0.0
        Q, U = out[o:o + nv * nv].reshape(nv, nv).T, out[o + nv * nv:].reshape(nv, 6)
    else:
        XBf = np.empty((2, c, 6))                           # the terms of w_i^a and their sizes, summed at once
        np.multiply(XB, f_bar[:, None], out=XBf[0])
        np.abs(XBf[0], out=XBf[1])
        WW = np.add.reduceat(XBf, starts, axis=1)           # [w_i^a (p x 6), sizes of its terms]
        WW_c = WW                                           # per contact (WW becomes per joint below)
        if sel is not None:                                 # wrenches summed per joint, in contact order
            WW = np.add.reduceat(WW.take(plan.by_joint, 1), plan.joint_starts, axis=1)
        if plan.hessian_layout == "fortran_fix":            # (22), (107): hessian_wrench_product of the stack
            Q, Q_mag = _contract_hessians(model, data, uniq, WW)
        else:
            Q, Q_mag = hessian_wrench_product(model, data, uniq, WW[0], magnitudes=WW[1])
        Q = _drop_into(out[o:o + nv * nv].reshape(nv, nv).T, Q, Q_mag)   # round-off exactly 0 (drop_roundoff)
        U = out[o + nv * nv:].reshape(nv, 6)
        # U (120): sum_i ^aJ_i^T D(w_i) xi_o, D(w) = [[0, -f^], [-f^, -m^]] (spatial.dual_cross_matrix):
        # with ^aJ_i = [v_i; w_i], A = [A1 | A2] = -sum_i ^aJ_i^T [[0, f_i^], [f_i^, m_i^]] in one product,
        # A1 = -sum_i w_i^T f_i^, A2 = -sum_i (v_i^T f_i^ + w_i^T m_i^); the same with the terms' sizes
        # (|J|, bounds of |f^|, |m^|) for drop_roundoff
        # (one product for both: -hat(|v|) has the entries -|v_j| and 0 only, so |-hat(|v|)| = hat_abs(|v|))
        hats = np.empty(36 * P + 1)                         # -[f_i^; m_i^] (2 p x 9), -[|f_i|^; |m_i|^] (2 p x 9), 0
        np.matmul(WW_c.reshape(4 * P, 3), _HAT_NEG, out=hats[:36 * P].reshape(4 * P, 9))
        np.abs(hats[18 * P:36 * P], out=hats[18 * P:36 * P])   # |f_i^|, |m_i^| bounds
        hats[36 * P] = 0.0
        K = hats.take(plan.k_index)                         # [[0, h_f], [h_f, h_m]] per contact (2 x p x 6 x 6)
        JT = Jw.reshape(6 * P, nv).T
        A = np.matmul(JT, K[0].reshape(6 * P, 6), out=None if body else U)   # (-(x y) = x (-y), up to the sign of 0: dropped)
        Am = np.abs(JT) @ K[1].reshape(6 * P, 6)
        A[:, 3:] += A[:, :3] @ sk[P]                       # xi_o = Ad_{g_ab} J_o = [[I, p_b^], [0, I]] (world)
        Am[:, 3:] += Am[:, :3] @ np.abs(sk[P])
        if body:                                            # xi_o = Ad_{g_ab} = that times blkdiag(R_b, R_b)
            aR = np.abs(R_b)
            U_mag = np.empty((nv, 6))
            U[:, :3], U[:, 3:] = A[:, :3] @ R_b, A[:, 3:] @ R_b
            U_mag[:, :3], U_mag[:, 3:] = Am[:, :3] @ aR, Am[:, 3:] @ aR
        else:
            U_mag = Am
        _drop_into(U, U, U_mag)
    finite_sum = None if hand.mimics or grasp.planar else _add_reduce(out, None)

    # mimic coupling q = S_m z + b
    if hand.mimics:
        Sm = hand.S_m
        J, Q, U = J @ Sm, Sm.T @ Q @ Sm, Sm.T @ U
    nz = hand.nz

    if grasp.planar:
        G, Gt, U = G[PLANAR_INDICES], Gt[PLANAR_INDICES], U[:, PLANAR_INDICES]

    Kc, Kq = plan.Kc, plan.Kq

    S = Sigma = Ks = None
    tau_bar = J.T @ f_bar
    if grasp.synergy_function is not None:
        s0 = grasp.sigma_ref
        if s0 is None:
            s0 = np.zeros(grasp.n_sigma or (np.shape(grasp.S)[1] if grasp.S is not None else 1))
        S, Sigma = synergy_matrices(grasp.synergy_function, s0, tau_bar)
    elif grasp.S is not None:
        S = np.asarray(grasp.S, dtype=float).reshape(nz, -1)
        Sigma = np.zeros((S.shape[1], S.shape[1]))
        if grasp.S_hessian is not None:            # eq. (31): d(S^T tau)/d sigma at constant tau-bar
            H = np.asarray(grasp.S_hessian, dtype=float)
            if H.shape != (nz, S.shape[1], S.shape[1]):
                raise ModelError(f"S_hessian must be {nz} x {S.shape[1]} x {S.shape[1]}, got {H.shape}")
            Sigma = np.einsum("j,jab->ab", tau_bar, H)
            Sigma = 0.5 * (Sigma + Sigma.T)
    if S is not None:
        Ks = plan.synergy_stiffness(S.shape[1])

    reference = ReferenceGeometry._from_linearize(
        hand=hand.name, grasp=grasp.name, contact_poses=tuple(g_ac),
        contact_links=plan.contact_links, contact_models=plan.contact_models,
        object_pose=g_ab, object_shape=obj.shape, u_param=obj.u_param, J_o=Jo, B=plan.Bs_tuple,
        preload_wrench_body=G @ f_bar, tau_reference=tau_bar, q_reference=plan.configuration(hand),
        notes=plan.notes)
    return Linearization._from_linearize(
        finite_sum=finite_sum,
        G=G, Gt=Gt, J=J, Q=Q, U=U, Kc=Kc, Kq=Kq, S=S, Ks=Ks, Sigma=Sigma, planar=grasp.planar,
        joint_names=plan.joint_names, contact_names=plan.names,
        f_labels=plan.f_labels, preload=f_bar, reference=reference,
        source=f"linearize({grasp.name!r}) of hand {hand.name!r}")


def _check_planar(frames, g_ac, Js, R_b, tol: float = 1e-9) -> None:
    ez = np.array([0.0, 0.0, 1.0])
    if not np.allclose(R_b[:, 2], ez, atol=tol):
        raise ModelError("planar grasp: the object frame's z axis must be the world z axis")
    for cf, g, J in zip(frames, g_ac, Js):
        if not np.allclose(g[:3, 2], ez, atol=tol):
            raise ModelError(f"planar grasp: contact {cf.name!r} frame's z axis is not the world z axis")
        off = np.abs(J[[2, 3, 4]]).max() if J.size else 0.0
        if off > tol * max(1.0, np.abs(J).max()):
            raise ModelError(f"planar grasp: link {cf.link!r} moves out of the plane xy (max |vz, wx, wy| = {off:.3g}); "
                             "joint axes must be along z")
