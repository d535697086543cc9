"""Grasp quality indices: SynGrasp's five, synergy-aware ones, and the Ferrari–Canny ε.

**SynGrasp's indices** (``SGminSVG``, ``SGgraspIsotropyIndex``, ``SGdistSingularConfiguration``,
``SGunifTransf``, ``SGmanipEllipsoidVolume``), from ``G`` and ``H_O = (Gᵀ(GGᵀ)⁻¹)ᵀ J`` (object
velocity per joint velocity of a rigid, fully actuated hand, nw x nq):

* ``sigma_min_G`` = σ_min(G); ``isotropy_G`` = σ_min(G)/σ_max(G);
* ``distance_singular`` = σ_min(H_O); ``uniformity`` = σ_max(H_O)/σ_min(H_O);
* ``ellipsoid_volume`` = √det(H_O H_Oᵀ) = Π σ_k(H_O).

They are **blind to synergies** (no S, no stiffness: every joint is assumed independently driven)
and **to units** (G and H_O mix N with N·m, m/s with rad/s: the values change with the unit of
length and with the reference point), and say nothing about friction.

**Synergy-aware indices** from the canonical form (inputs ``(w, x)``, ``x`` the hand command): the
singular values of ``R_u`` (object motion per unit command) and ``R_f`` (contact force per unit
command), the dimension of the controllable internal forces ``range(R_f)`` with the margin of its
rank decision, μ*, the best friction margin, the stiffness eigenvalues
(:mod:`graspkit.analysis.stability`) and a disturbance radius: the smallest, over the ± axes of
``w`` (moments as ``L`` times a unit force), of the largest load the hand resists with its command
re-optimised within fmin/fmax (:func:`graspkit.analysis.forces.max_disturbance`).

**Ferrari–Canny ε** (Ferrari & Canny, ICRA 1992): primitive wrenches of unit-magnitude forces along
the edges of each contact's (inscribed, ``edges``-sided) friction pyramid, ``w_ij = G_i f_ij``,
torques divided by a characteristic length ``L``; ε is the radius of the largest origin-centred
ball inside

* L1: ``conv(∪_ij w_ij)`` (sum of contact force magnitudes ≤ 1);
* L∞: ``⊕_i conv({0} ∪ {w_ij}_j)`` (each contact force magnitude ≤ 1);

0 when the origin is not inside (no force closure). Computed with Qhull (scipy.spatial.ConvexHull).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.spatial import ConvexHull, QhullError

from ..core.linearization import WRENCH_AXES
from ..exceptions import ForceInputError
from .forces import FORCE_PART, ContactCone

#: Default number of edges of the inscribed friction pyramid of a spatial contact.
DEFAULT_EDGES = 8


# ----------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class SynGraspIndices:
    """SynGrasp's five indices (module docstring). ``blind_to`` says what they ignore."""

    sigma_min_G: float
    isotropy_G: float
    distance_singular: float
    uniformity: float
    ellipsoid_volume: float
    blind_to: tuple[str, ...] = ("synergies", "units")

    def to_dict(self) -> dict:
        return {"sigma_min_G": self.sigma_min_G, "isotropy_G": self.isotropy_G,
                "distance_singular": self.distance_singular, "uniformity": self.uniformity,
                "ellipsoid_volume": self.ellipsoid_volume, "blind_to": list(self.blind_to)}


def object_velocity_map(G: np.ndarray, J: np.ndarray) -> np.ndarray:
    """``H_O = (Gᵀ(GGᵀ)⁻¹)ᵀ J = (GGᵀ)⁻¹ G J`` (nw x nq), solved, not inverted."""
    G = np.asarray(G, dtype=float)
    return np.linalg.solve(G @ G.T, G @ np.asarray(J, dtype=float))


def syngrasp_indices(G: np.ndarray, J: np.ndarray) -> SynGraspIndices:
    """The five indices of SynGrasp from ``G`` (nw x c) and ``J`` (c x nq)."""
    sG = np.linalg.svd(G, compute_uv=False)
    H = object_velocity_map(G, J)
    sH = np.linalg.svd(H, compute_uv=False)
    smin = float(sH[-1]) if sH.size else 0.0
    return SynGraspIndices(float(sG[-1]), float(sG[-1] / sG[0]), smin,
                           float(sH[0] / smin) if smin > 0 else math.inf, float(np.prod(sH)))


# ----------------------------------------------------------------------------------------------
def primitive_forces(cone: ContactCone, edges: int = DEFAULT_EDGES) -> np.ndarray:
    """Unit-magnitude forces along the edges of the contact's inscribed friction pyramid (rows,
    in the contact's components; soft fingers: each edge with torsion ``± γ f_n``, scaled likewise).
    Bilateral contacts use the same cone (ε is defined for unilateral contacts)."""
    n, T, mu = cone.normal, cone.tangents, cone.mu
    size = cone.size
    idx = np.asarray(FORCE_PART[cone.model][0])
    if T.shape[1] == 0:
        dirs = [n]
    elif T.shape[1] == 1:
        dirs = [n + mu * T[:, 0], n - mu * T[:, 0]]
    else:
        th = 2 * np.pi * np.arange(edges) / edges
        dirs = [n + mu * (math.cos(a) * T[:, 0] + math.sin(a) * T[:, 1]) for a in th]
    out = []
    for d in dirs:
        scale = 1.0 / np.linalg.norm(d)
        torsions = [None] if cone.torsion_index is None else [cone.torsion, -cone.torsion]
        for g in torsions:
            f = np.zeros(size)
            f[idx] = d * scale
            if g is not None:
                f[cone.torsion_index - cone.start] = g * (n @ d) * scale
            out.append(f)
    return np.array(out)


def primitive_wrenches(G: np.ndarray, cones, length: float, edges: int = DEFAULT_EDGES) -> list[np.ndarray]:
    """Per contact, the primitive wrenches ``G_i f_ij`` with moments divided by ``length`` (rows)."""
    nw = G.shape[0]
    rot = slice(3, 6) if nw == 6 else slice(2, 3)
    out = []
    for k in cones:
        Gi = G[:, k.start:k.start + k.size]
        W = primitive_forces(k, edges) @ Gi.T
        W[:, rot] /= length
        out.append(W)
    return out


def _hull_radius(points: np.ndarray) -> float:
    """Largest origin-centred ball inside ``conv(points)`` (0 if the origin is outside or the hull
    is flat)."""
    try:
        hull = ConvexHull(points)
    except (QhullError, ValueError):
        return 0.0
    off = -hull.equations[:, -1]                       # n·x + c <= 0 inside, |n| = 1: distance -c
    return float(max(off.min(), 0.0))


def _minkowski_vertices(sets: list[np.ndarray]) -> np.ndarray:
    """Vertices of ``⊕_i conv(sets[i])``, pruning to hull vertices after each sum."""
    acc = np.zeros((1, sets[0].shape[1]))
    for S in sets:
        pts = (acc[:, None, :] + S[None, :, :]).reshape(-1, acc.shape[1])
        try:
            acc = pts[ConvexHull(pts).vertices]
        except (QhullError, ValueError):
            acc = pts
    return acc


@dataclass(frozen=True)
class FerrariCanny:
    """ε in L1 and L∞ (dimensionless: wrench units of N with moments divided by ``length``)."""

    l1: float
    linf: float
    length: float
    edges: int

    def to_dict(self) -> dict:
        return {"l1": self.l1, "linf": self.linf, "length": self.length, "edges": self.edges}


def ferrari_canny(G: np.ndarray, cones, length: float, edges: int = DEFAULT_EDGES) -> FerrariCanny:
    """Ferrari–Canny ε_L1 and ε_L∞ of contacts ``cones`` with grasp matrix ``G`` (module docstring)."""
    if not length > 0:
        raise ForceInputError(f"characteristic length must be positive, got {length}")
    prims = primitive_wrenches(np.asarray(G, dtype=float), cones, length, edges)
    l1 = _hull_radius(np.vstack(prims))
    with_zero = [np.vstack([np.zeros((1, P.shape[1])), P]) for P in prims]
    linf = _hull_radius(_minkowski_vertices(with_zero))
    return FerrariCanny(l1, linf, float(length), edges)


def characteristic_length(shape: dict | None, contact_positions_body=None) -> float:
    """The object's radius (sphere, circle, cylinder) or half diagonal (box, square); else the largest
    distance of a contact from the {B} origin."""
    if shape:
        t = shape.get("type")
        if t in ("sphere", "circle", "cylinder") and shape.get("radius"):
            return float(shape["radius"])
        if t in ("box", "square", "rectangle") and shape.get("size") is not None:
            return 0.5 * float(np.linalg.norm(np.asarray(shape["size"], dtype=float)))
    if contact_positions_body is not None and len(contact_positions_body):
        d = float(np.max(np.linalg.norm(np.asarray(contact_positions_body, dtype=float), axis=1)))
        if d > 0:
            return d
    raise ForceInputError("no characteristic length: give the object's shape or the length explicitly")


# ----------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class SynergyIndices:
    """Synergy-aware indices (module docstring)."""

    sigma_R_u: np.ndarray
    sigma_R_f: np.ndarray
    internal_dim: int
    internal_margin: float | None
    mu_star: float | None
    best_margin: float | None
    best_margin_status: str
    stiffness_eigenvalues: np.ndarray | None
    disturbance_radius: float | None
    disturbance_worst: str | None
    extra: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        return {"singular_values_R_u": self.sigma_R_u.tolist(), "singular_values_R_f": self.sigma_R_f.tolist(),
                "internal_forces_dim": self.internal_dim, "internal_forces_margin": self.internal_margin,
                "mu_star": self.mu_star, "best_margin": self.best_margin,
                "best_margin_status": self.best_margin_status,
                "stiffness_eigenvalues": None if self.stiffness_eigenvalues is None else self.stiffness_eigenvalues.tolist(),
                "disturbance_radius": self.disturbance_radius, "disturbance_worst_direction": self.disturbance_worst,
                **self.extra}


def axis_directions(nw: int, length: float) -> list[tuple[str, np.ndarray]]:
    """± each axis of ``w``; moment axes carry ``length`` N·m (a unit force at arm ``length``)."""
    names = WRENCH_AXES[nw]
    out = []
    for k, nm in enumerate(names):
        for s in (1.0, -1.0):
            d = np.zeros(nw)
            d[k] = s * (length if nm.startswith("m") else 1.0)
            out.append((("+" if s > 0 else "-") + nm, d))
    return out


def synergy_indices(model, canonical, internal_decision, stiffness_eigen=None, *, length: float) -> SynergyIndices:
    """Synergy-aware indices of a force model (:class:`graspkit.analysis.forces.ForceModel`) and
    its canonical form; ``internal_decision`` is the rank decision of ``R_f`` (§4.1)."""
    from .forces import max_disturbance, mu_star, optimal_command

    sRu = np.linalg.svd(canonical.R("u"), compute_uv=False)
    sRf = np.linalg.svd(canonical.R("f"), compute_uv=False)
    ms = mu_star(model)
    opt = optimal_command(model)
    worst, radius = None, None
    limits = [max_disturbance(model, d, label=nm) for nm, d in axis_directions(model.nw, length)]
    vals = [(lim.reoptimised, lim.label) for lim in limits]
    if all(v is not None for v, _ in vals):
        radius, worst = min(vals)
    elif any(lim.reoptimised_status not in ("optimal", "unbounded") for lim in limits):
        bad = [lim for lim in limits if lim.reoptimised_status not in ("optimal", "unbounded")]
        radius, worst = 0.0, bad[0].label
    else:
        finite = [(v, n) for v, n in vals if v is not None]
        radius, worst = min(finite) if finite else (None, None)
    return SynergyIndices(sRu, sRf, int(internal_decision.rank),
                          None if not np.isfinite(internal_decision.margin) else float(internal_decision.margin),
                          ms.value, opt.margin, opt.status,
                          None if stiffness_eigen is None else np.asarray(stiffness_eigen),
                          radius, worst)


__all__ = ["SynGraspIndices", "syngrasp_indices", "object_velocity_map", "primitive_forces", "primitive_wrenches",
           "FerrariCanny", "ferrari_canny", "characteristic_length", "SynergyIndices", "synergy_indices",
           "axis_directions", "DEFAULT_EDGES"]
