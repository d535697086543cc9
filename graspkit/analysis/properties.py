"""Grasp properties read off the canonical form (paper §4).

With inputs ``(w, x)`` — ``x`` the hand input (``q``, ``q_r``, ``sigma_r`` or ``sigma``) — the
canonical form (44) gives ``df + W_f dw + R_f dx = 0`` (47) and ``du + W_u dw + R_u dx = 0`` (48):

* controllable internal forces: ``range(R_f)`` (§4.1);
* contact force transmission of the external wrench: ``-W_f`` (§4.2);
* controllable object displacements: ``range(R_u)`` (§4.3);
* grasp compliance ``C_g = -W_u`` (§4.4), maps ``dw`` [N, N*m] to ``du`` [m, rad];
* grasp stiffness ``K_g``: the same system with ``u`` as input in place of ``w``, then
  ``dw = -coef[w][u] du``; ``K_g C_g = I`` is checked and its residual reported.

Under preload ``C_g`` is in general not symmetric (the Q and U terms): the relative asymmetry
``|C_g - C_g^T| / |C_g|`` is reported, and the eigen-decomposition of the symmetric part.

Frames: ``dw`` has {B} components, ``du`` is in the parametrisation of ``u``; with ``u_param:
world`` and a rotated {B}, ``C_g`` maps {B} components to world ones, and its "symmetric part"
would mix two frames. The asymmetry and both eigen-decompositions are therefore taken of the
matrices in {B} on both sides: ``C_B = J_o C_g`` (``J_o``, eq. 13, maps ``du`` to the {B} twist;
``blkdiag(R_ab^T, R_ab^T)`` for ``world``, ``I`` for ``body``) and ``K_B = K_g J_o^{-1}``.
``C_g``, ``K_g`` themselves are reported as computed (in the parametrisation of ``u``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..exceptions import ArgumentError
from ..core.closed_form import CLOSED_FORM_PRODUCTS, _eye, closed_form_stiffness
from ..core.fgm import MODELS, BlockSystem
from ..core import lapack
from ..core.rank import DEFAULT_RTOL, COND_WARN, RankDecision, decide_rank, range_basis
from ..core.memo import remember
from ..core.solve import CanonicalForm, _dep_ind_columns, canonical_form


@dataclass(frozen=True)
class Eigen:
    """Eigen-decomposition of the symmetric part of a 6x6 (3x3 planar) matrix, ascending."""

    values: np.ndarray
    vectors: np.ndarray

    def to_dict(self) -> dict:
        return {"values": self.values.tolist(), "vectors": self.vectors.tolist()}


def symmetric_eigen(M: np.ndarray) -> Eigen:
    """Eigenvalues (ascending) and unit eigenvectors of ``(M + M^T) / 2``; each vector's sign is
    fixed so that its entry of largest magnitude (the first of equal ones) is positive, so that a
    report does not flip with the rounding of ``M``."""
    vals, vecs = np.linalg.eigh(0.5 * (M + M.T))
    if vecs.size:
        lead = vecs[np.argmax(np.abs(vecs) > np.abs(vecs).max(axis=0) * (1 - 1e-9), axis=0), np.arange(vecs.shape[1])]
        vecs = vecs * np.where(lead < 0, -1.0, 1.0)[None, :]
    return Eigen(vals, vecs)


@dataclass(frozen=True)
class GraspProperties:
    """The §4 properties of one grasp, with the rank decision of every subspace.

    Attributes:
        internal_forces: orthonormal basis of ``range(R_f)`` (c x n_h); decision: its rank decision.
        force_transmission: ``-W_f`` (c x nw).
        object_displacements: orthonormal basis of ``range(R_u)`` (nw x n_u).
        compliance: ``C_g = -W_u`` (nw x nw); stiffness: ``K_g`` (nw x nw) or None if ``u`` cannot
            be an input (e.g. a grasp that does not restrain the object).
        stiffness_check: ``|K_g C_g - I|_max``; asymmetry: ``|C_B - C_B^T|_F / |C_B|_F`` with
            ``C_B = J_o C_g`` (module docstring: frames); object_jacobian: ``J_o`` (None: identity).
        condition: condition number of ``A_d`` (inputs w, x); warnings: plain sentences.
    """

    canonical: CanonicalForm
    internal_forces: np.ndarray
    internal_decision: RankDecision
    object_displacements: np.ndarray
    displacement_decision: RankDecision
    compliance: np.ndarray
    stiffness: np.ndarray | None
    stiffness_check: float
    warnings: tuple[str, ...]

    # force_transmission, object_jacobian and asymmetry: values derived from the canonical form and
    # the linearisation that no decision or warning needs, computed on first use (kept in __dict__)
    @property
    def force_transmission(self) -> np.ndarray:
        """``-W_f`` (c x nw): contact forces per unit external wrench, with the sign of (47)."""
        out = self.__dict__.get("_force_transmission")
        if out is None:
            out = self.__dict__["_force_transmission"] = -self.canonical.W("f")
        return out

    @property
    def object_jacobian(self) -> np.ndarray | None:
        """``J_o`` (eq. 13) of the linearisation (:func:`object_jacobian_of`; None: unknown)."""
        d = self.__dict__
        if "_object_jacobian" not in d:
            d["_object_jacobian"] = object_jacobian_of(self.canonical.system)
        return d["_object_jacobian"]

    @property
    def asymmetry(self) -> float:
        """``|C_B - C_B^T|_F / |C_B|_F`` with ``C_B = J_o C_g`` (module docstring: frames)."""
        out = self.__dict__.get("_asymmetry")
        if out is None:
            out = self.__dict__["_asymmetry"] = compliance_asymmetry(self.compliance, self.object_jacobian)
        return out

    @property
    def condition(self) -> float:
        """Condition number of ``A_d`` (inputs w, x): :attr:`CanonicalForm.condition`."""
        return self.canonical.condition

    def _Jo(self) -> np.ndarray:
        return np.eye(len(self.compliance)) if self.object_jacobian is None else self.object_jacobian

    @property
    def compliance_body(self) -> np.ndarray:
        """``C_B = J_o C_g``: {B} twist components per unit {B} wrench (one frame on both sides)."""
        return self._Jo() @ self.compliance

    @property
    def stiffness_body(self) -> np.ndarray | None:
        """``K_B = K_g J_o^{-1}``: {B} wrench per unit {B} twist."""
        return None if self.stiffness is None else np.linalg.solve(self._Jo().T, self.stiffness.T).T

    @property
    def compliance_eigen(self) -> Eigen:
        """Eigen-decomposition of the symmetric part of ``C_B`` (module docstring: frames)."""
        return symmetric_eigen(self.compliance_body)

    @property
    def stiffness_eigen(self) -> Eigen | None:
        """Eigen-decomposition of the symmetric part of ``K_B``."""
        return None if self.stiffness is None else symmetric_eigen(self.stiffness_body)

    def to_dict(self) -> dict:
        return {
            "internal_forces": {"dim": int(self.internal_forces.shape[1]), "basis": self.internal_forces.tolist(),
                                "decision": self.internal_decision.to_dict()},
            "force_transmission": self.force_transmission.tolist(),
            "object_displacements": {"dim": int(self.object_displacements.shape[1]),
                                     "basis": self.object_displacements.tolist(),
                                     "decision": self.displacement_decision.to_dict()},
            "compliance": self.compliance.tolist(),
            "compliance_eigen": self.compliance_eigen.to_dict(),
            "stiffness": None if self.stiffness is None else self.stiffness.tolist(),
            "stiffness_eigen": None if self.stiffness is None else self.stiffness_eigen.to_dict(),
            "stiffness_times_compliance_error": self.stiffness_check,
            "compliance_asymmetry": self.asymmetry,
            "condition_A_d": self.condition,
            "warnings": list(self.warnings),
        }


def grasp_stiffness(system: BlockSystem, *, rank_decided: bool = False) -> np.ndarray:
    """``K_g``: the wrench needed per unit object displacement, hand input held (§4.4).

    The FGM is solved with ``u`` in place of the first input (``w``); the canonical row of ``w``
    reads ``dw + coef[w][u] du + ... = 0``, so ``K_g = -coef[w][u]``. ``rank_decided=True`` when
    the caller has already decided that ``C_g`` is invertible (then so is the swapped ``A_d``, by
    the Schur complement of the exchanged columns), to skip a second rank decision; a paper model
    with its default inputs then uses :func:`~graspkit.core.closed_form.closed_form_stiffness`
    (the same equations solved for ``dq/du`` directly, one ``(nq + ns)`` solve instead of the
    FGM's), which the tests compare with the swapped FGM.
    """
    ext, hand_in = system.inputs[0], system.inputs[1:]
    if ext != "w":
        raise ArgumentError(f"grasp stiffness needs w as the first input, got {system.inputs}")
    if rank_decided and system.lin is not None and system.inputs == MODELS.get(system.model):
        try:                                         # a paper model with its default inputs
            return closed_form_stiffness(system.lin, system.model, system.derived.get(CLOSED_FORM_PRODUCTS))
        except np.linalg.LinAlgError:
            pass
    swapped = system.with_inputs(("u", *hand_in))
    return -canonical_form(swapped, "lu", check_rank=not rank_decided).coef["w"]["u"]


def _range_in_user_units(scaled: np.ndarray, col_scale: np.ndarray, rtol: float, scale: float, label: str):
    """Orthonormal basis of ``range(coef[var][inp])`` (user units) from its equilibrated block
    ``scaled`` (the rank decided there) and the column scales ``col_scale`` of ``var``."""
    if not scaled.size:
        return range_basis(scaled, rtol, label=label, scale=scale)
    U, s, _ = lapack.svd(scaled, full_matrices=False)        # range_basis(scaled, ...), without its copy
    dec = decide_rank(s, rtol, label=label, scale=scale)
    if dec.rank == 0:
        return U[:, :0].copy(), dec
    Q = lapack.qr_q(col_scale[:, None] * U[:, :dec.rank])     # ỹ = dy / D_c -> dy
    return Q, dec


def _places(system: BlockSystem) -> tuple:
    """``(rows, k, dep, w, x, f, u)``: the rows of each dependent variable in the canonical form's
    ``C``, the number of columns of the first input in ``C``, the columns of ``A`` of the dependent
    variables (:func:`_dep_ind_columns`) and the slices of ``y`` of the inputs ``w``, ``x`` and of
    ``f``, ``u`` (memoised per structure)."""
    key = (system.derived.get("core.fgm.structure"), system.inputs)
    hit = _ROWS.get(key) if key[0] is not None else None
    if hit is None:
        rows, r = {}, 0
        for v in system.dependent:
            rows[v] = slice(r, r + system.sizes[v])
            r += system.sizes[v]
        w, x = system.inputs
        hit = (rows, system.sizes[w], _dep_ind_columns(system)[0], system.slice(w), system.slice(x),
               system.slice("f"), system.slice("u"))
        if key[0] is not None:
            remember(_ROWS, key, hit)
    return hit


_ROWS: dict = {}


def grasp_properties(system: BlockSystem, rtol: float = DEFAULT_RTOL) -> GraspProperties:
    """All §4 properties of ``system`` (inputs must be ``(w, x)``, the default of every model)."""
    if len(system.inputs) != 2 or system.inputs[0] != "w":
        raise ArgumentError(f"grasp properties need inputs (w, <hand input>), got {system.inputs}")
    cf = canonical_form(system)
    Wu = cf.W("u")
    # Ranks of R_f, R_u are decided in equilibrated units (graspkit.core.scaling) and relative to the
    # whole response to the hand input (all of C's columns for x), so that a block that is merely
    # rounding noise next to the rest of the response (du for the printed synergy (74)) counts as 0.
    # The bases are the ranges found there, mapped back to the user's units.
    rows, k, dep, w_cols, x_cols, f_cols, u_cols = _places(system)     # R̃_f, R̃_u: rows of C̃_x
    d = cf.col_scale
    d_u = d[u_cols]
    Cx = cf.C[:, k:] * (d[x_cols][None, :] / d[dep][:, None])      # cf.scaled_coef's numbers
    # |C̃_x|_2 from its (ns x ns) Gram: the largest eigenvalue is exact to a few ulps
    scale = float(np.sqrt(max(lapack.eigvalsh(Cx.T @ Cx)[-1], 0.0))) if Cx.size else 0.0
    internal, dec_f = _range_in_user_units(Cx[rows["f"]], d[f_cols], rtol, scale,
                                           "rank R_f (controllable internal forces)")
    disp, dec_u = _range_in_user_units(Cx[rows["u"]], d_u, rtol, scale,
                                       "rank R_u (controllable object displacements)")
    Cg = -Wu                                                    # §4.4
    warnings = []
    if cf.condition_exceeds(COND_WARN):
        warnings.append(f"A_d is ill-conditioned (cond {cf.condition:.2g}): results may be unreliable")
    for dec in (dec_f, dec_u):
        if dec.near:
            warnings.append(f"{dec.label} is decided within a factor {dec.margin:.3g} of the tolerance")
    # K_g exists iff C_g is invertible (decided in equilibrated units)
    Cgs = Wu * (d[w_cols][None, :] / d_u[:, None])             # C̃_g: cf.scaled_coef("u", "w")
    dec_c = decide_rank(lapack.singular_values(Cgs), rtol, label="rank C_g (grasp compliance)")
    if dec_c.rank == len(Cg):
        Kg = grasp_stiffness(system, rank_decided=True)
        E = Kg @ Cg
        E -= _eye(len(Cg))                                      # K_g C_g - I
        check = float(np.abs(E, out=E).max())
        if check > 1e-6:
            warnings.append(f"K_g C_g differs from I by {check:.2g}")
    else:
        Kg, check = None, float("nan")
        warnings.append(f"grasp stiffness undefined: {dec_c} (the grasp does not resist every object motion)")
    if dec_c.near:
        warnings.append(f"{dec_c.label} is decided within a factor {dec_c.margin:.3g} of the tolerance")
    out = object.__new__(GraspProperties)    # GraspProperties(...) without the frozen __init__
    out.__dict__.update(canonical=cf, internal_forces=internal, internal_decision=dec_f,
                        object_displacements=disp, displacement_decision=dec_u, compliance=Cg, stiffness=Kg,
                        stiffness_check=check, warnings=tuple(warnings))
    return out


def compliance_asymmetry(Cg: np.ndarray, Jo: np.ndarray | None) -> float:
    """``|C_B - C_B^T|_F / |C_B|_F`` with ``C_B = J_o C_g`` (one frame, {B}, on both sides; ``J_o``
    None: the identity); 0 for ``C_B = 0``. Frobenius norms as numpy.linalg.norm computes them."""
    Cb = Cg if Jo is None else Jo @ Cg
    v, a = Cb.ravel(), (Cb - Cb.T).ravel()
    norm = math.sqrt(v.dot(v))
    return math.sqrt(a.dot(a)) / norm if norm > 0 else 0.0


def object_jacobian_of(system: BlockSystem) -> np.ndarray | None:
    """``J_o`` (eq. 13) of the system's linearisation, planar rows/columns taken; None if unknown."""
    lin = getattr(system, "lin", None)
    ref = None if lin is None else getattr(lin, "reference", None)
    Jo = None if ref is None else ref.J_o
    if Jo is None:
        return None
    Jo = np.asarray(Jo, dtype=float)
    if lin.planar and Jo.shape == (6, 6):
        idx = [0, 1, 5]
        Jo = Jo[np.ix_(idx, idx)]
    return Jo if Jo.shape == (lin.nw, lin.nw) else None
