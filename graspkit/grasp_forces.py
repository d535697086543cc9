"""Forces, quality and stability of a configured grasp: the glue between a
:class:`~graspkit.api.GraspProblem` (config, contacts, loads) and the numerics of
:mod:`graspkit.analysis.forces`, :mod:`graspkit.analysis.quality` and
:mod:`graspkit.analysis.stability`. Used by ``graspkit forces``, ``graspkit quality``, the
stability warning of ``graspkit analyze`` and ``graspkit batch --mu``.

Example::

    g = graspkit.load("configs/paper_precision_synergy.yaml")
    r = g.forces(mu=0.8, fmax=5.0)      # ForcesReport; r.to_dict() is the JSON of graspkit forces
    r.optimal.margin                    # 0.8 * sqrt(24) - 1 = 2.919 N
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from .analysis.forces import (DisturbanceLimit, ForceModel, ForcesAt, MuStar, OptimalForces, box_vertices,
                              contact_cones, force_model, forces_at, max_disturbance, mu_star, optimal_command)
from .analysis.quality import (FerrariCanny, SynergyIndices, SynGraspIndices, axis_directions, characteristic_length,
                               ferrari_canny, syngrasp_indices, synergy_indices)
from .analysis.stability import StabilityCheck, load_stiffness, stiffness_check, world_fixed_response
from .core.linearization import WRENCH_AXES
from .core.solve import canonical_form
from .core.fgm import with_default_inputs
from .exceptions import ConfigError, ForceInputError, GraspkitError, UnknownName

#: JSON layout version of ``graspkit forces`` / ``graspkit quality`` (docs/report.md).
FORCES_REPORT_VERSION = 1

_AXES = WRENCH_AXES


def world_load_stiffness(problem) -> np.ndarray | None:
    """``L_w`` of every world-fixed load of the config (object weight, ``preload.world_fixed``), or
    None when there is none (:func:`graspkit.analysis.stability.load_stiffness`)."""
    loads = getattr(problem.built, "world_loads", None) or []
    if not loads:
        return None
    lin = problem.linearization
    R = np.asarray(lin.reference.object_pose)[:3, :3]
    u_param = lin.reference.u_param
    return sum(load_stiffness(R, ld["force"], couple_world=ld["couple"], point_body=ld["point"], u_param=u_param,
                              planar=lin.planar) for ld in loads)


def _friction_values(problem, mu):
    """Per-contact μ and γ: ``mu`` (the --mu option) else contacts[i].friction else the top-level."""
    cfg = problem.config
    mus, gams = [], []
    for i, cc in enumerate(problem.built.contact_entries):      # config.contacts may be 'auto'
        m = mu if mu is not None else (cc.friction if cc.friction is not None else cfg.friction)
        if m is None and not cc.bilateral:
            raise ConfigError("no friction coefficient: give --mu, contacts[i].friction or a top-level friction",
                              file=problem.path, field=f"contacts[{i}].friction")
        mus.append(m)
        gams.append(cc.torsional_friction if cc.torsional_friction is not None else cfg.torsional_friction)
    return mus, gams


def problem_force_model(problem, mu: float | None = None, *, fmin: float | None = None,
                        fmax: float | None = None, with_disturbances: bool = True) -> ForceModel:
    """The :class:`~graspkit.analysis.forces.ForceModel` of a configured grasp: canonical form with
    the model's default inputs, preload f̄, true normals, μ/γ per contact, limits (arguments override
    the config) and the disturbance set; with a world-fixed load, ``W_f`` and ``R_f`` include the load
    stiffness (:func:`graspkit.analysis.stability.world_fixed_response`)."""
    if mu is not None and not 0 < mu < np.inf:
        raise ForceInputError(f"--mu: must be positive and finite, got {mu:g}")
    cfg, built = problem.config, problem.built
    fmin = cfg.fmin if fmin is None else fmin
    fmax = cfg.fmax if fmax is None else fmax
    if fmin is not None and not 0 <= fmin < np.inf:
        raise ForceInputError(f"--fmin: must be >= 0 and finite, got {fmin:g}")
    if fmax is not None and not 0 < fmax < np.inf:
        raise ForceInputError(f"--fmax: must be positive and finite, got {fmax:g}")
    if fmin is not None and fmax is not None and fmax < fmin:
        raise ForceInputError(f"--fmax: fmax ({fmax:g}) is smaller than fmin ({fmin:g})")
    for i, (c, n) in enumerate(zip(built.contacts, built.normals)):
        if n is None:
            raise ConfigError(f"contact {c.name!r} has no normal: friction needs the true inward normal (give "
                              "'normal'; with 'rotation' it is kept only for friction)", file=problem.path,
                              field=f"contacts[{i}].normal")
    mus, gams = _friction_values(problem, mu)
    for i, (c, g) in enumerate(zip(built.contacts, gams)):
        if c.model == "soft_finger" and g is None and not built.contact_entries[i].bilateral:
            raise ConfigError("a soft finger needs torsional_friction (gamma [m], |m_n| <= gamma f_n) for friction",
                              file=problem.path, field=f"contacts[{i}].torsional_friction")
    bil = [c.name for c, cc in zip(built.contacts, built.contact_entries) if cc.bilateral]
    cf = canonical_form(with_default_inputs(problem.system()))
    lin = problem.linearization
    cones = contact_cones([c.name for c in built.contacts], [c.model for c in built.contacts], built.normals,
                          [1.0 if m is None else m for m in mus], torsion=gams, bilateral=bil)
    D = None
    if with_disturbances:
        parts = []
        if built.disturbances["wrenches"] is not None:
            parts.append(built.disturbances["wrenches"])
        if built.disturbances["box"] is not None:
            parts.append(box_vertices(built.disturbances["box"]))
        D = np.vstack(parts) if parts else None
    fm = force_model(cf, cones, lin.preload, fmin=fmin, fmax=fmax, disturbances=D)
    L = world_load_stiffness(problem)
    if L is not None:
        resp = world_fixed_response(cf, L)
        fm = ForceModel(fm.f_bar, resp.W_f, resp.R_f, fm.cones, fm.command, fm.fmin, fm.fmax, fm.disturbances)
    return fm


def parse_direction(text: str, nw: int, length: float = 1.0) -> tuple[str, np.ndarray]:
    """``--direction``: ``w1,...,wk`` (nw numbers, {B} components [N, N*m]) or an axis name with a
    sign (``+fz``, ``-mx``; moments carry ``length`` N·m, as in the default set)."""
    names = _AXES[nw]
    t = text.strip()
    m = re.fullmatch(r"([+-]?)([a-z]{2})", t)
    if m:
        if m.group(2) not in names:
            raise UnknownName("direction", t, [f"{sg}{a}" for a in names for sg in "+-"], where="--direction")
        d = np.zeros(nw)
        k = names.index(m.group(2))
        d[k] = (-1.0 if m.group(1) == "-" else 1.0) * (length if m.group(2).startswith("m") else 1.0)
        return (m.group(1) or "+") + m.group(2), d
    try:
        vals = [float(x) for x in t.strip("[]").split(",") if x.strip()]
    except ValueError:
        raise UnknownName("direction", t, [f"{sg}{a}" for a in names for sg in "+-"], where="--direction") from None
    if len(vals) != nw:
        raise ForceInputError(f"--direction: a direction has {nw} components ({', '.join(names)}), got {len(vals)}")
    d = np.asarray(vals)
    if not np.all(np.isfinite(d)) or not np.any(d):
        raise ForceInputError(f"--direction: a direction must be finite and nonzero, got {t!r}")
    return t, d


def _length(problem) -> float:
    lin = problem.linearization
    g_ab = np.asarray(lin.reference.object_pose)
    pos_b = (np.asarray(lin.reference.contact_positions_world) - g_ab[:3, 3]) @ g_ab[:3, :3]
    return characteristic_length(lin.reference.object_shape, pos_b)


@dataclass
class ForcesReport:
    """``graspkit forces``: ``at_command``, ``optimal``, ``mu_star``, ``max_disturbance``."""

    problem: object
    model: ForceModel
    at_command: ForcesAt
    optimal: OptimalForces
    mu_star: MuStar
    max_disturbance: list[DisturbanceLimit]

    def to_dict(self) -> dict:
        m = self.model
        cmd = m.command
        return {
            "forces_report_version": FORCES_REPORT_VERSION,
            "config": self.problem.path,
            "name": self.problem.config.name,
            "command": cmd,
            "mu": [k.mu for k in m.cones],
            "fmin": m.fmin, "fmax": m.fmax,
            "n_disturbance_vertices": int(m.disturbances.shape[0]),
            "world_fixed_load": world_load_stiffness(self.problem) is not None,
            "contacts": [{"name": k.name, "model": k.model, "normal": k.normal.tolist(), "mu": k.mu,
                          "torsional_friction": k.torsion, "bilateral": k.bilateral} for k in m.cones],
            "at_command": self.at_command.to_dict(),
            "optimal": self.optimal.to_dict(),
            "mu_star": self.mu_star.to_dict(),
            "max_disturbance": [d.to_dict() for d in self.max_disturbance],
        }

    def __str__(self) -> str:
        from .report.forces import forces_text

        return forces_text(self.to_dict())


def grasp_forces(problem, mu: float | None = None, *, fmin: float | None = None, fmax: float | None = None,
                 sigma_r: Sequence[float] | None = None, directions: Sequence[str] | None = None) -> ForcesReport:
    """Everything ``graspkit forces`` reports (:class:`ForcesReport`)."""
    fm = problem_force_model(problem, mu, fmin=fmin, fmax=fmax)
    if sigma_r is not None and len(sigma_r) != fm.nx:
        raise ForceInputError(f"--sigma-r: the command {fm.command} has {fm.nx} components, got {len(sigma_r)}")
    L = _length(problem)
    dirs = ([parse_direction(d, fm.nw, L) for d in directions] if directions
            else [(nm, d) for nm, d in axis_directions(fm.nw, L)])
    at = forces_at(fm, sigma_r)
    opt = optimal_command(fm)
    ms = mu_star(fm)
    md = [max_disturbance(fm, d, sigma_r, label=nm) for nm, d in dirs]
    return ForcesReport(problem, fm, at, opt, ms, md)


@dataclass
class QualityReport:
    """``graspkit quality``: SynGrasp's indices, synergy-aware ones, Ferrari–Canny ε, stability."""

    problem: object
    syngrasp: SynGraspIndices
    synergy: SynergyIndices | None
    ferrari_canny: FerrariCanny | None
    stability: StabilityCheck | None
    notes: list

    def to_dict(self) -> dict:
        return {"forces_report_version": FORCES_REPORT_VERSION, "config": self.problem.path,
                "name": self.problem.config.name, "syngrasp": self.syngrasp.to_dict(),
                "synergy_aware": None if self.synergy is None else self.synergy.to_dict(),
                "ferrari_canny": None if self.ferrari_canny is None else self.ferrari_canny.to_dict(),
                "stability": None if self.stability is None else self.stability.to_dict(),
                "notes": list(self.notes)}

    def __str__(self) -> str:
        from .report.forces import quality_text

        return quality_text(self.to_dict())


def grasp_quality(problem, mu: float | None = None, *, length: float | None = None, edges: int = 8) -> QualityReport:
    """Every index of ``graspkit quality`` (:class:`QualityReport`). Needs μ and the normals for the
    friction-based ones (ε, μ*, margins); without them only SynGrasp's indices are given, with a note."""
    from .analysis.properties import grasp_properties

    lin = problem.linearization
    notes = ["SynGrasp's indices are blind to synergies and to units (G and H_O mix N with N*m, m/s with rad/s)"]
    sg = syngrasp_indices(lin.G, lin.J)
    L = _length(problem) if length is None else float(length)
    system = with_default_inputs(problem.system())
    props = grasp_properties(system, rtol=problem.rtol)
    stab = check_stability(problem, props)
    try:
        fm = problem_force_model(problem, mu)
    except ConfigError as err:                 # no normal / no friction in the config: a note, not an error
        notes.append(f"friction-based indices unavailable: {err.problem}")
        return QualityReport(problem, sg, None, None, stab, notes)
    fc = ferrari_canny(lin.G, fm.cones, L, edges)
    syn = synergy_indices(fm, canonical_form(system), props.internal_decision,
                          None if stab is None else stab.eigenvalues, length=L)
    return QualityReport(problem, sg, syn, fc, stab, notes)


def check_stability(problem, props) -> StabilityCheck | None:
    """The stiffness check of ``analyze``: ``K_g`` (minus the load stiffness of world-fixed loads)."""
    if props is None or props.stiffness is None:
        return None
    K = props.stiffness
    L_w = world_load_stiffness(problem)
    if L_w is not None:
        K = K - L_w
    try:
        length = _length(problem)
    except GraspkitError:
        length = 1.0
    return stiffness_check(K, length)


__all__ = ["problem_force_model", "grasp_forces", "ForcesReport", "grasp_quality", "QualityReport",
           "check_stability", "world_load_stiffness", "parse_direction", "FORCES_REPORT_VERSION"]
