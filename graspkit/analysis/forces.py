"""Contact forces under friction: margins, optimal commands, minimum friction, disturbance resistance.

Force model (paper §4.1–4.2, eq. 47). With the default inputs ``(w, x)`` of the actuation model
(``x`` = ``q`` rigid, ``q_r`` elastic, ``sigma_r`` soft synergies, ``sigma`` eigengrasps), the
canonical form gives ``df + W_f dw + R_f dx = 0``, so every contact force the hand can produce is

    f(dx, dw) = f̄ − R_f dx − W_f dw                                                     (F)

with ``f̄`` the preload (balancing the reference external wrench w̄: ``G f̄ + w̄ = 0``), ``dx`` the
command change and ``dw`` a change of the external wrench on the object ({B} components, N and
N·m). Unlike SynGrasp's particular solution ``−G⁺w``, ``−W_f`` is the transmission of the actual
(compliant) hand, so a command optimised here is one the hand can realise.

Friction (contact frame components; ``n`` the unit inward normal of the contact's force part,
``f_n = nᵀf``, ``f_t`` the rest of the force):

* hard finger (spatial 3, planar 2 force components): ``‖f_t‖ ≤ μ f_n``;
* soft finger, linear form with torsional friction ``γ`` [m]: ``‖f_t‖ ≤ μ f_n`` and
  ``|m_n| ≤ γ f_n`` (Prattichizzo & Trinkle, Springer Handbook of Robotics ch. 28);
* frictionless: ``f_n ≥ 0``; complete (glued) contacts: friction on the force part, moments free;
* ``bilateral`` contacts: no cone (they may pull).

Margin of contact ``i`` [N]: ``m_i = μ f_n − max(‖f_t‖, (μ/γ)|m_n|)`` (hard: ``μ f_n − ‖f_t‖``;
frictionless: ``μ f_n``); ``m_i ≥ 0`` iff the force is inside its cone. Angle margin:
``atan μ − angle(f, n)``. Limits: ``f_n ≥ fmin`` and ``‖f_i‖ ≤ fmax`` (force part, N).

Cone programs are solved with Clarabel (interior point, second-order cones) called directly;
an infeasible problem returns Clarabel's primal infeasibility certificate (dual ray ``z ≥_K* 0``
with ``Aᵀz = 0``, ``bᵀz < 0``) split by contact, which names the contacts whose constraints cannot
be met together.

* :func:`forces_at` — forces, margins at a command (``at_command``);
* :func:`optimal_command` — maximise the smallest margin over the command, subject to the cones,
  the limits and every vertex of a disturbance set (exact for a box, convexity) (``optimal``);
* :func:`mu_star` — the smallest common μ for which a command keeps every force in its cone;
* :func:`max_disturbance` — the largest ``d`` such that ``d·direction`` is resisted, at a fixed
  command and with the command re-optimised;
* :func:`barrier_cost` — Bicchi's smooth barrier cost as SynGrasp's ``SGVcost`` evaluates it
  (Gabiccini, Bicchi, Prattichizzo, Malvezzi, Auton. Robots 31, 2011), for comparison.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field
from typing import Sequence

import clarabel
import numpy as np
import scipy.sparse as sp

from ..exceptions import ForceInputError

#: Force components (within a contact's block of f) and torsional component of each contact model.
FORCE_PART: dict[str, tuple[tuple[int, ...], int | None]] = {
    "frictionless": ((0,), None),
    "hard_finger": ((0, 1, 2), None),
    "soft_finger": ((0, 1, 2), 3),
    "complete": ((0, 1, 2), None),
    "planar_frictionless": ((0,), None),
    "planar_hard_finger": ((0, 1), None),
    "planar_complete": ((0, 1), None),
}
_BLOCK_SIZE = {"frictionless": 1, "hard_finger": 3, "soft_finger": 4, "complete": 6,
               "planar_frictionless": 1, "planar_hard_finger": 2, "planar_complete": 3}

#: Statuses of a cone program, as reported.
OPTIMAL, INFEASIBLE, UNBOUNDED = "optimal", "infeasible", "unbounded"

#: Largest μ tried by :func:`mu_star` before reporting that no friction suffices.
MU_MAX = 1e6


# ----------------------------------------------------------------------------------------------
# contacts and the force model
@dataclass(frozen=True)
class ContactCone:
    """Friction data of one contact.

    Attributes:
        name, model: contact name and model (:data:`FORCE_PART`).
        start: index of the contact's first component in ``f``.
        normal: unit inward normal in the components of the contact's force part (3 spatial,
            2 planar, 1 frictionless), object contact frame {C^o}.
        mu: friction coefficient (> 0); torsion: ``γ`` [m] of a soft finger (``|m_n| ≤ γ f_n``).
        bilateral: the contact may pull: no cone, no ``fmin``.
    """

    name: str
    model: str
    start: int
    normal: np.ndarray
    mu: float
    torsion: float | None = None
    bilateral: bool = False

    @property
    def size(self) -> int:
        return _BLOCK_SIZE[self.model]

    @property
    def force_index(self) -> np.ndarray:
        return self.start + np.asarray(FORCE_PART[self.model][0])

    @property
    def torsion_index(self) -> int | None:
        k = FORCE_PART[self.model][1]
        return None if k is None else self.start + k

    @property
    def tangents(self) -> np.ndarray:
        """Orthonormal basis (columns) of the force components orthogonal to the normal."""
        n = self.normal
        if n.size == 1:
            return np.zeros((1, 0))
        _, _, Vt = np.linalg.svd(n[None, :])
        return Vt[1:].T

    def with_mu(self, mu: float) -> "ContactCone":
        return ContactCone(self.name, self.model, self.start, self.normal, mu, self.torsion, self.bilateral)


def contact_cones(names: Sequence[str], models: Sequence[str], normals: Sequence, mu, *,
                  torsion=None, bilateral: Sequence[str] = ()) -> tuple[ContactCone, ...]:
    """Build the :class:`ContactCone` of each contact, in the order of ``f``.

    ``normals[i]`` is the inward normal in contact frame {C_i^o} components of the force part (or
    None: an error, friction needs the true normal). ``mu`` and ``torsion`` are one value or one
    per contact (``torsion`` is needed by soft fingers only).
    """
    n_c = len(names)
    mus = _per_contact(mu, n_c, "friction")
    gams = _per_contact(torsion, n_c, "torsional friction")
    out, start = [], 0
    for k, (name, model) in enumerate(zip(names, models)):
        if model not in FORCE_PART:
            raise ForceInputError(f"contact {name!r}: unknown contact model {model!r}")
        nf = len(FORCE_PART[model][0])
        bil = name in bilateral
        if normals[k] is None:
            raise ForceInputError(f"contact {name!r} has no normal: friction needs the true contact normal "
                                  "(give 'normal' in the config)")
        n = np.asarray(normals[k], dtype=float).reshape(-1)
        if n.size != nf or not np.all(np.isfinite(n)) or np.linalg.norm(n) < 1e-12:
            raise ForceInputError(f"contact {name!r}: normal must be {nf} finite numbers, not zero, got {n.tolist()}")
        m = mus[k]
        if not bil and (m is None or not m > 0 or not math.isfinite(m)):
            raise ForceInputError(f"contact {name!r}: friction coefficient mu must be positive and finite, got {m}")
        g = gams[k] if FORCE_PART[model][1] is not None else None
        if FORCE_PART[model][1] is not None and not bil and (g is None or not g > 0 or not math.isfinite(g)):
            raise ForceInputError(f"contact {name!r}: a soft finger needs a positive torsional friction "
                                  f"(|m_n| <= torsion * f_n, torsion in m), got {g}")
        out.append(ContactCone(name, model, start, n / np.linalg.norm(n), float(m) if m is not None else 1.0,
                               None if g is None else float(g), bil))
        start += _BLOCK_SIZE[model]
    return tuple(out)


def _per_contact(v, n: int, what: str) -> list:
    if v is None or np.ndim(v) == 0:
        return [None if v is None else float(v)] * n
    v = list(v)
    if len(v) != n:
        raise ForceInputError(f"{what}: expected one value or {n} (one per contact), got {len(v)}")
    return [None if x is None else float(x) for x in v]


@dataclass(frozen=True)
class ForceModel:
    """``f(dx, dw) = f̄ − R_f dx − W_f dw`` (eq. F of the module docstring) with its contacts.

    Attributes:
        f_bar: preload f̄ (c), W: ``W_f`` (c x nw), R: ``R_f`` (c x nx), command: the name of the
        hand input (``sigma_r``, ``q_r``, ``q``, ``sigma``); cones: one :class:`ContactCone` per contact;
        fmin, fmax: limits (N) or None; disturbances: vertices of the disturbance set (k x nw,
        {B} components), each resisted by :func:`optimal_command` (the nominal dw = 0 always is).
    """

    f_bar: np.ndarray
    W: np.ndarray
    R: np.ndarray
    cones: tuple[ContactCone, ...]
    command: str = "sigma_r"
    fmin: float | None = None
    fmax: float | None = None
    disturbances: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))

    def __post_init__(self):
        c = self.f_bar.size
        if self.W.shape[0] != c or self.R.shape[0] != c:
            raise ForceInputError(f"force model: f̄ has {c} entries, W_f {self.W.shape}, R_f {self.R.shape}")
        if sum(k.size for k in self.cones) != c:
            raise ForceInputError(f"force model: the contacts have {sum(k.size for k in self.cones)} components, f has {c}")
        if self.fmin is not None and (not math.isfinite(self.fmin) or self.fmin < 0):
            raise ForceInputError(f"fmin must be a finite number >= 0, got {self.fmin}")
        if self.fmax is not None and (not math.isfinite(self.fmax) or self.fmax <= 0):
            raise ForceInputError(f"fmax must be a positive finite number, got {self.fmax}")
        if self.fmin is not None and self.fmax is not None and self.fmax < self.fmin:
            raise ForceInputError(f"fmax ({self.fmax:g}) is smaller than fmin ({self.fmin:g})")
        D = np.asarray(self.disturbances, dtype=float)
        D = np.zeros((0, self.nw)) if D.size == 0 else np.atleast_2d(D)
        if D.shape[1] != self.nw:
            raise ForceInputError(f"a disturbance must have {self.nw} components (the external wrench), got {D.shape[1]}")
        object.__setattr__(self, "disturbances", D)

    @property
    def nw(self) -> int:
        return self.W.shape[1]

    @property
    def nx(self) -> int:
        return self.R.shape[1]

    @property
    def mu(self) -> np.ndarray:
        return np.array([k.mu for k in self.cones])

    def forces(self, dx=None, dw=None) -> np.ndarray:
        """``f̄ − R_f dx − W_f dw``."""
        f = self.f_bar.copy()
        if dx is not None:
            f -= self.R @ _vec(dx, self.nx, f"{self.command}")
        if dw is not None:
            f -= self.W @ _vec(dw, self.nw, "disturbance")
        return f

    def with_mu(self, mu) -> "ForceModel":
        mus = _per_contact(mu, len(self.cones), "friction")
        cones = tuple(k.with_mu(m) for k, m in zip(self.cones, mus))
        return ForceModel(self.f_bar, self.W, self.R, cones, self.command, self.fmin, self.fmax, self.disturbances)

    def with_limits(self, fmin=None, fmax=None) -> "ForceModel":
        return ForceModel(self.f_bar, self.W, self.R, self.cones, self.command, fmin, fmax, self.disturbances)

    @property
    def scale_free(self) -> bool:
        """The reachable forces ``f̄ − R_f dx`` form a linear subspace and nothing bounds them from
        below: no disturbance, no positive ``fmin``, and no preload or one the command can scale
        away (``f̄ ∈ range(R_f)``: then there is no load either, since ``G R_f = 0``). Every feasible
        force can then be scaled, down to zero."""
        if np.any(self.disturbances) or self.fmin:
            return False
        nf = float(np.linalg.norm(self.f_bar))
        if nf == 0.0:
            return True
        x = np.linalg.lstsq(self.R, self.f_bar, rcond=None)[0]
        return float(np.linalg.norm(self.R @ x - self.f_bar)) <= 1e-9 * nf


def force_model(canonical, cones: Sequence[ContactCone], f_bar=None, *, fmin=None, fmax=None,
                disturbances=None) -> ForceModel:
    """The force model of a :class:`~graspkit.solve.CanonicalForm` with inputs ``(w, x)``.

    ``f_bar`` defaults to the linearisation's preload.
    """
    inputs = canonical.inputs
    if len(inputs) != 2 or inputs[0] != "w":
        raise ForceInputError(f"the force model needs inputs (w, <hand input>), got {inputs}")
    lin = canonical.system.lin
    c = canonical.coef["f"]["w"].shape[0]
    if f_bar is None:
        f_bar = np.zeros(c) if lin is None or lin.preload is None else lin.preload
    return ForceModel(np.asarray(f_bar, dtype=float).copy(), canonical.W("f"), canonical.R("f"), tuple(cones),
                      inputs[1], fmin, fmax, np.zeros((0, canonical.coef["f"]["w"].shape[1]))
                      if disturbances is None else disturbances)


def box_vertices(half_widths) -> np.ndarray:
    """Vertices of the box ``|dw_k| ≤ h_k`` (only the nonzero half-widths vary): 2^k x nw."""
    h = np.asarray(half_widths, dtype=float).reshape(-1)
    if np.any(h < 0) or not np.all(np.isfinite(h)):
        raise ForceInputError(f"disturbance box half-widths must be finite and >= 0, got {h.tolist()}")
    nz = np.flatnonzero(h)
    out = []
    for signs in itertools.product((-1.0, 1.0), repeat=len(nz)):
        v = np.zeros(h.size)
        v[nz] = np.asarray(signs) * h[nz]
        out.append(v)
    return np.array(out)


def _vec(v, n: int, what: str) -> np.ndarray:
    a = np.atleast_1d(np.asarray(v, dtype=float)).reshape(-1)
    if a.size != n:
        raise ForceInputError(f"{what}: expected {n} values, got {a.size}")
    if not np.all(np.isfinite(a)):
        raise ForceInputError(f"{what}: values must be finite")
    return a


# ----------------------------------------------------------------------------------------------
# margins at given forces
@dataclass(frozen=True)
class ContactForce:
    """Force of one contact and its friction margins (object contact frame components)."""

    name: str
    f: np.ndarray
    f_n: float
    f_t: float
    torsion: float | None
    margin: float | None
    angle_margin_deg: float | None
    bilateral: bool = False

    def to_dict(self) -> dict:
        return {"name": self.name, "f": self.f.tolist(), "f_n": self.f_n, "f_t": self.f_t, "m_n": self.torsion,
                "margin": self.margin, "angle_margin_deg": self.angle_margin_deg, "bilateral": self.bilateral}


def contact_margins(cones: Sequence[ContactCone], f: np.ndarray) -> list[ContactForce]:
    """Per-contact ``f_n``, ``‖f_t‖``, margin ``μ f_n − max(‖f_t‖, (μ/γ)|m_n|)`` [N] and angle
    margin ``atan μ − angle(f, n)`` [deg] (None for bilateral contacts; the angle margin also for a
    zero force)."""
    out = []
    for k in cones:
        fi = f[k.start:k.start + k.size]
        fF = f[k.force_index]
        fn = float(k.normal @ fF)
        ft = float(np.linalg.norm(k.tangents.T @ fF))
        mn = None if k.torsion_index is None else float(f[k.torsion_index])
        if k.bilateral:
            out.append(ContactForce(k.name, fi.copy(), fn, ft, mn, None, None, True))
            continue
        slip = ft if mn is None else max(ft, k.mu / k.torsion * abs(mn))
        angle = None if ft == 0.0 and fn == 0.0 else math.degrees(math.atan2(ft, fn))   # no force: no angle
        out.append(ContactForce(k.name, fi.copy(), fn, ft, mn, k.mu * fn - slip,
                                None if angle is None else math.degrees(math.atan(k.mu)) - angle))
    return out


def _within_limits(model: ForceModel, contacts: list[ContactForce], tol: float) -> bool:
    for k, cf in zip(model.cones, contacts):
        if model.fmin is not None and not k.bilateral and cf.f_n < model.fmin - tol:
            return False
        if model.fmax is not None and np.linalg.norm(cf.f[np.asarray(FORCE_PART[k.model][0])]) > model.fmax + tol:
            return False
    return True


@dataclass(frozen=True)
class ForcesAt:
    """The forces at one command (and disturbance): ``at_command`` of ``graspkit forces``."""

    command: np.ndarray
    disturbance: np.ndarray | None
    contacts: list
    feasible: bool
    margin: float | None

    def to_dict(self) -> dict:
        return {"sigma_r": self.command.tolist(), "feasible": self.feasible, "margin": self.margin,
                "disturbance": None if self.disturbance is None else self.disturbance.tolist(),
                "contacts": [c.to_dict() for c in self.contacts]}


def _smallest_margin(contacts) -> float | None:
    ms = [c.margin for c in contacts if c.margin is not None]
    return min(ms) if ms else None


def forces_at(model: ForceModel, command=None, disturbance=None, *, tol: float = 1e-9) -> ForcesAt:
    """Forces and margins at command change ``command`` (default 0: the preload) and external
    wrench change ``disturbance``; feasible when every margin ≥ 0 and the limits hold (to ``tol`` N)."""
    x = np.zeros(model.nx) if command is None else _vec(command, model.nx, model.command)
    dw = None if disturbance is None else _vec(disturbance, model.nw, "disturbance")
    f = model.forces(x, dw)
    cs = contact_margins(model.cones, f)
    m = _smallest_margin(cs)
    feasible = (m is None or m >= -tol) and _within_limits(model, cs, tol)
    return ForcesAt(x, dw, cs, bool(feasible), m)


# ----------------------------------------------------------------------------------------------
# cone programs
class _Program:
    """``min qᵀz`` s.t. ``A z + s = b``, ``s ∈ K`` (Clarabel's standard form), rows tagged by contact."""

    def __init__(self, nz: int):
        self.nz = nz
        self.A: list[np.ndarray] = []
        self.b: list[np.ndarray] = []
        self.cones: list = []
        self.tags: list[tuple[str, str, int]] = []     # (contact, constraint kind, rows)

    def add(self, kind: str, expr_const: np.ndarray, expr_lin: np.ndarray, tag: tuple[str, str]):
        """Constrain the affine expression ``e = expr_const + expr_lin z`` to the cone ``kind``
        (``"nonneg"``: e ≥ 0; ``"soc"``: e_0 ≥ ‖e_1:‖; ``"zero"``: e = 0)."""
        e0 = np.atleast_1d(expr_const).astype(float)
        E = np.atleast_2d(expr_lin).astype(float)
        self.A.append(-E)
        self.b.append(e0)
        m = e0.size
        self.cones.append((kind, m))
        self.tags.append((tag[0], tag[1], m))

    def solve(self, q: np.ndarray):
        A = sp.csc_matrix(np.vstack(self.A))
        b = np.concatenate(self.b)
        cones = []
        for kind, m in self.cones:
            if kind == "soc":
                cones.append(clarabel.SecondOrderConeT(m))
            elif kind == "nonneg":
                cones.append(clarabel.NonnegativeConeT(m))
            else:
                cones.append(clarabel.ZeroConeT(m))
        settings = clarabel.DefaultSettings()
        settings.verbose = False
        P = sp.csc_matrix((self.nz, self.nz))
        sol = clarabel.DefaultSolver(P, np.asarray(q, dtype=float), A, b, cones, settings).solve()
        return _Solution(sol, self)


@dataclass
class Certificate:
    """Why a cone program is infeasible: the weight of each contact in Clarabel's Farkas certificate.

    ``weights[name]`` is ``‖z_rows of that contact‖`` normalised to a largest weight of 1; ``kinds``
    the constraint kinds (cone, torsion, fmin, fmax, normalisation) with nonzero weight;
    ``contacts`` are the contacts with weight > 1e-6, heaviest first: their constraints cannot hold
    together (the first one is reported as the contact that cannot be satisfied).
    """

    weights: dict
    kinds: dict
    contacts: list

    def to_dict(self) -> dict:
        return {"contact": self.contacts[0] if self.contacts else None, "contacts": self.contacts,
                "weights": self.weights, "constraints": self.kinds}

    def __str__(self) -> str:
        if not self.contacts:
            return "no contact singled out"
        c = self.contacts[0]
        return f"contact {c} cannot be satisfied ({', '.join(self.kinds.get(c, []))})"


class _Solution:
    def __init__(self, sol, prog: _Program):
        st = str(sol.status)
        self.raw_status = st
        self.x = np.asarray(sol.x)
        self.time = float(sol.solve_time)
        if st in ("Solved", "AlmostSolved"):
            self.status = OPTIMAL
        elif st in ("PrimalInfeasible", "AlmostPrimalInfeasible"):
            self.status = INFEASIBLE
        elif st in ("DualInfeasible", "AlmostDualInfeasible"):
            self.status = UNBOUNDED
        else:
            self.status = f"failed ({st})"
        self.certificate = None
        if self.status == INFEASIBLE:
            z = np.asarray(sol.z)
            w, kinds, k = {}, {}, 0
            for name, kind, m in prog.tags:
                v = float(np.linalg.norm(z[k:k + m]))
                k += m
                w[name] = w.get(name, 0.0) + v
                if v > 0:
                    kinds.setdefault(name, {})
                    kinds[name][kind] = kinds[name].get(kind, 0.0) + v
            top = max(w.values()) if w else 0.0
            weights = {n: (v / top if top > 0 else 0.0) for n, v in w.items()}
            names = sorted((n for n, v in weights.items() if v > 1e-6), key=lambda n: -weights[n])
            kk = {n: sorted((kd for kd, v in kinds.get(n, {}).items() if v > 1e-6 * top), key=lambda s: s)
                  for n in names}
            self.certificate = Certificate(weights, kk, names)


def _add_contact_constraints(prog: _Program, model: ForceModel, f0: np.ndarray, M: np.ndarray,
                             t_col: int | None, tag_suffix: str = "", normalise: bool = False,
                             limits: bool = True) -> None:
    """Cones, limits (and the scale-free normalisation ``f_n ≥ 1``) of every contact for the forces
    ``f = f0 + M z``; ``t_col`` is the column of the margin variable ``t`` (margins ≥ t) or None (≥ 0)."""
    et = np.zeros(prog.nz)
    if t_col is not None:
        et[t_col] = 1.0
    for k in model.cones:
        idx = k.force_index
        fF0, MF = f0[idx], M[idx]
        n = k.normal
        fn0, Mn = n @ fF0, n @ MF
        if not k.bilateral:
            T = k.tangents
            cone0 = np.concatenate([[k.mu * fn0], T.T @ fF0])
            coneM = np.vstack([k.mu * Mn - et, T.T @ MF])
            prog.add("soc" if T.shape[1] else "nonneg", cone0, coneM, (k.name, "cone"))
            j = k.torsion_index
            if j is not None:
                r = k.mu / k.torsion
                prog.add("nonneg", np.array([k.mu * fn0 - r * f0[j], k.mu * fn0 + r * f0[j]]),
                         np.vstack([k.mu * Mn - et - r * M[j], k.mu * Mn - et + r * M[j]]), (k.name, "torsion"))
            if normalise:
                prog.add("nonneg", np.array([fn0 - 1.0]), Mn[None, :], (k.name, "normalisation f_n >= 1"))
            elif limits and model.fmin is not None and model.fmin > 0:
                prog.add("nonneg", np.array([fn0 - model.fmin]), Mn[None, :], (k.name, "fmin"))
        if limits and model.fmax is not None and not normalise:
            prog.add("soc", np.concatenate([[model.fmax], fF0]), np.vstack([np.zeros(prog.nz), MF]), (k.name, "fmax"))


def _vertices(model: ForceModel) -> np.ndarray:
    """Nominal load (0) and the disturbance vertices."""
    return np.vstack([np.zeros((1, model.nw)), model.disturbances])


@dataclass(frozen=True)
class OptimalForces:
    """``optimal`` of ``graspkit forces``: the command maximising the smallest margin.

    ``margin`` is the optimal worst-case margin t* [N] (over contacts and disturbance vertices);
    ``feasible`` iff t* ≥ 0; ``contacts`` at the nominal load; ``certificate`` when infeasible;
    ``barrier_cost`` Bicchi's cost (:func:`barrier_cost`) at the optimum; ``solve_time`` of Clarabel [s].
    """

    status: str
    feasible: bool
    command: np.ndarray | None
    margin: float | None
    contacts: list
    certificate: Certificate | None
    barrier_cost: float | None
    solve_time: float
    note: str = ""

    def to_dict(self) -> dict:
        return {"status": self.status, "feasible": self.feasible,
                "sigma_r": None if self.command is None else self.command.tolist(), "margin": self.margin,
                "contacts": [c.to_dict() for c in self.contacts], "barrier_cost": self.barrier_cost,
                "certificate": None if self.certificate is None else self.certificate.to_dict(),
                "solve_time_s": self.solve_time, "note": self.note}


def _feasibility(model: ForceModel, *, normalise: bool = False) -> _Solution:
    """Is there a command with every margin ≥ 0 at every vertex (and the limits)?"""
    nx = model.nx
    prog = _Program(nx)
    for v in _vertices(model):
        _add_contact_constraints(prog, model, model.forces(None, v), -model.R, None, normalise=normalise)
    return prog.solve(np.zeros(nx))


def optimal_command(model: ForceModel) -> OptimalForces:
    """Maximise ``t`` over ``(dx, t)`` s.t. every margin at every vertex ≥ t and the limits.

    Without ``fmax`` the margin of a grasp that can squeeze grows without bound: the status is then
    ``unbounded`` (give ``fmax``). When t* < 0, the feasibility problem (margins ≥ 0) is solved too
    and its infeasibility certificate is reported.
    """
    nx = model.nx
    prog = _Program(nx + 1)
    M = np.hstack([-model.R, np.zeros((model.f_bar.size, 1))])
    for v in _vertices(model):
        _add_contact_constraints(prog, model, model.forces(None, v), M, nx)
    q = np.zeros(nx + 1)
    q[nx] = -1.0
    sol = prog.solve(q)
    t_solve = sol.time
    if sol.status == UNBOUNDED:
        return OptimalForces(UNBOUNDED, True, None, None, [], None, None, t_solve,
                             "the margin grows without bound with the squeeze: give fmax")
    if sol.status == INFEASIBLE:                # only the limits can make (dx, t) infeasible
        return OptimalForces(INFEASIBLE, False, None, None, [], sol.certificate, None, t_solve,
                             "the limits fmin/fmax cannot be met by any command")
    if sol.status != OPTIMAL:
        return OptimalForces(sol.status, False, None, None, [], None, None, t_solve)
    x, t = sol.x[:nx], float(sol.x[nx])
    at = forces_at(model, x)
    cert = None
    feasible = t >= -1e-9
    if not feasible:
        feas = _feasibility(model)
        t_solve += feas.time
        cert = feas.certificate
    return OptimalForces(OPTIMAL, bool(feasible), x, t, at.contacts, cert, barrier_cost(model, at.contacts),
                         t_solve)


@dataclass(frozen=True)
class MuStar:
    """``mu_star`` of ``graspkit forces``: the smallest common μ for which some command keeps every
    force in its cone (within the limits, at every disturbance vertex).

    ``value`` is None when no μ ≤ :data:`MU_MAX` suffices (``certificate`` then says which contact
    cannot be satisfied). ``scale_free`` (:attr:`ForceModel.scale_free`: no load, no fmin, and no
    preload or one the command can scale away): zero forces would trivially do, so the search is over
    every nonzero reachable force with all ``f_n > 0`` (normalised ``f_n ≥ 1``; fmax does not apply).
    ``bracket``: the final bisection interval; ``command`` a command feasible at the upper end;
    ``unloaded``: contacts left without normal force by that command (no load on them: give fmin
    to ask for a squeeze).
    """

    value: float | None
    bracket: tuple[float, float]
    scale_free: bool
    command: np.ndarray | None
    certificate: Certificate | None
    iterations: int
    solve_time: float
    unloaded: tuple[str, ...] = ()

    def to_dict(self) -> dict:
        return {"value": self.value, "bracket": list(self.bracket), "scale_free": self.scale_free,
                "unloaded_contacts": list(self.unloaded),
                "sigma_r": None if self.command is None else self.command.tolist(),
                "certificate": None if self.certificate is None else self.certificate.to_dict(),
                "iterations": self.iterations, "solve_time_s": self.solve_time}


def mu_star(model: ForceModel, *, rtol: float = 1e-7, atol: float = 1e-10) -> MuStar:
    """Smallest common μ (bisection on the convex feasibility problem, monotone in μ).

    Feasible sets grow with μ, so ``feasible(μ)`` is monotone; bisection stops when the bracket is
    narrower than ``rtol · μ + atol``. Contacts' own μ are replaced by the common value; bilateral
    contacts have no cone.
    """
    free = model.scale_free
    t_total, it = 0.0, 0

    def feas(mu):
        nonlocal t_total, it
        s = _feasibility(model.with_mu(mu), normalise=free)
        t_total += s.time
        it += 1
        return s

    hi = 1.0
    s_hi = feas(hi)
    while s_hi.status != OPTIMAL and hi < MU_MAX:
        hi = min(hi * 8.0, MU_MAX)
        s_hi = feas(hi)
    if s_hi.status != OPTIMAL:
        return MuStar(None, (hi, math.inf), free, None, s_hi.certificate, it, t_total)
    lo = hi / 8.0 if hi > 1.0 else 0.0
    x_hi = s_hi.x[:model.nx].copy()
    hi = min(hi, _mu_needed(model, x_hi))
    while hi - lo > rtol * hi + atol:
        mid = 0.5 * (lo + hi)
        s = feas(mid)
        if s.status == OPTIMAL:
            x_hi = s.x[:model.nx].copy()
            hi = min(mid, _mu_needed(model, x_hi))
        else:
            lo = mid
    cs = contact_margins(model.cones, model.forces(x_hi))
    scale = max([abs(c.f_n) for c in cs] + [1e-300])
    unloaded = tuple(c.name for c in cs if not c.bilateral and c.f_n <= 1e-7 * scale)
    return MuStar(hi, (lo, hi), free, x_hi, None, it, t_total, unloaded)


def _mu_needed(model: ForceModel, command: np.ndarray) -> float:
    """The smallest common μ for which ``command`` itself puts every force in its cone, at every
    vertex: ``max ‖f_t‖ / f_n`` (a command feasible at μ also is at this value, since the torsion
    and limit constraints do not depend on μ). Tightens the bisection of :func:`mu_star`."""
    worst = 0.0
    for v in _vertices(model):
        f = model.forces(command, v)
        for k in model.cones:
            if k.bilateral or k.tangents.shape[1] == 0:
                continue
            fF = f[k.force_index]
            fn, ft = float(k.normal @ fF), float(np.linalg.norm(k.tangents.T @ fF))
            if ft > 0:
                worst = max(worst, ft / fn if fn > 0 else math.inf)
    return worst


@dataclass(frozen=True)
class DisturbanceLimit:
    """Largest ``d ≥ 0`` with ``d·direction`` resisted: at the fixed command and re-optimised."""

    direction: np.ndarray
    label: str
    fixed_command: float | None
    fixed_status: str
    reoptimised: float | None
    reoptimised_status: str
    reoptimised_command: np.ndarray | None

    def to_dict(self) -> dict:
        return {"direction": self.direction.tolist(), "label": self.label, "fixed_command": self.fixed_command,
                "fixed_status": self.fixed_status, "reoptimised": self.reoptimised,
                "reoptimised_status": self.reoptimised_status,
                "reoptimised_sigma_r": None if self.reoptimised_command is None else self.reoptimised_command.tolist()}


def max_disturbance(model: ForceModel, direction, command=None, *, label: str = "") -> DisturbanceLimit:
    """``max d`` s.t. ``f̄ − R_f dx − W_f d·direction`` is inside every cone and the limits, with
    ``dx`` = ``command`` (fixed; default 0) and with ``dx`` free (re-optimised).

    ``None`` with status ``unbounded`` when any load along the direction is resisted (re-optimised
    without fmax, typically); status ``infeasible`` (d = None) when even d = 0 is not.
    """
    d = _vec(direction, model.nw, "direction")
    x0 = np.zeros(model.nx) if command is None else _vec(command, model.nx, model.command)
    Wd = model.W @ d
    res = []
    for free in (False, True):
        nz = model.nx + 1 if free else 1
        prog = _Program(nz)
        if free:
            f0, M = model.f_bar.copy(), np.hstack([-model.R, -Wd[:, None]])
        else:
            f0, M = model.forces(x0), -Wd[:, None]
        _add_contact_constraints(prog, model, f0, M, None)
        e = np.zeros(nz)
        e[-1] = 1.0
        prog.add("nonneg", np.zeros(1), e[None, :], ("load", "d >= 0"))
        q = np.zeros(nz)
        q[-1] = -1.0
        sol = prog.solve(q)
        val = max(float(sol.x[-1]), 0.0) if sol.status == OPTIMAL else None    # d >= 0 (solver round-off)
        res.append((val, sol.status, sol.x[:model.nx].copy() if free and sol.status == OPTIMAL else None))
    return DisturbanceLimit(d, label, res[0][0], res[0][1], res[1][0], res[1][1], res[1][2])


# ----------------------------------------------------------------------------------------------
def barrier_cost(model: ForceModel, contacts: Sequence[ContactForce], *, k: float = 0.01,
                 fmin: float | None = None, fmax: float | None = None) -> float:
    """Bicchi's smooth barrier cost as SynGrasp's ``SGVcost`` evaluates it, at the given forces.

    For each contact, three constraint functions (≤ 0 when satisfied):
    ``σ_1 = fmin − f_n``, ``σ_2 = ‖f‖ − fmax``, ``σ_3 = ‖f‖/√(1+μ²) − f_n`` (inside the cone), and
    ``V = Σ v(σ)`` with ``v(σ) = 1/(2σ²)`` for ``σ < −k`` and its C¹ quadratic continuation
    ``a σ² + b σ + c`` (``a = 3/(2k⁴)``, ``b = 4/k³``, ``c = 3/k²``) otherwise. ``fmin``/``fmax``
    default to the model's, else SynGrasp's example values 1 and 30 N. Only the force part of each
    contact enters (SGVcost is for hard fingers); bilateral contacts are skipped.
    """
    fmin = (model.fmin if model.fmin is not None else 1.0) if fmin is None else fmin
    fmax = (model.fmax if model.fmax is not None else 30.0) if fmax is None else fmax
    a, b, c = 3.0 / (2 * k ** 4), 4.0 / k ** 3, 3.0 / k ** 2
    V = 0.0
    for cone, cf in zip(model.cones, contacts):
        if cone.bilateral:
            continue
        fF = cf.f[np.asarray(FORCE_PART[cone.model][0])]
        nrm = float(np.linalg.norm(fF))
        alpha = 1.0 / math.sqrt(1.0 + cone.mu ** 2)
        for s in (fmin - cf.f_n, nrm - fmax, alpha * nrm - cf.f_n):
            V += 1.0 / (2 * s * s) if s < -k else a * s * s + b * s + c
    return V


__all__ = ["ContactCone", "contact_cones", "ForceModel", "force_model", "box_vertices", "ContactForce",
           "contact_margins", "ForcesAt", "forces_at", "Certificate", "OptimalForces", "optimal_command",
           "MuStar", "mu_star", "DisturbanceLimit", "max_disturbance", "barrier_cost", "FORCE_PART"]
