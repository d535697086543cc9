"""The §7 taxonomy as a report (``graspkit taxonomy [CONFIG]``): the generic sieve of a model and the
census of one grasp, as a dictionary (JSON) or text.
"""

from __future__ import annotations

import numpy as np

from ..analysis.taxonomy import Census, Sieve, census, sieve
from ..core.fgm import BlockSystem
from ..core.rank import DEFAULT_RTOL


def _sieve_of(system: BlockSystem | None, model: str) -> Sieve:
    """The sieve of ``system``'s model (of its own structure for a custom system), else of ``model``."""
    if system is None:
        return sieve(model)
    return sieve(system if system.model == "custom" else system.model)


def taxonomy_report(system: BlockSystem | None = None, model: str = "soft_synergy",
                    rtol: float = DEFAULT_RTOL) -> dict:
    """For ``graspkit taxonomy [CONFIG] --format json``: the generic sieve of the model, and the
    census of the grasp when one is given (``{"sieve": ..., "census": ...}``)."""
    sv = _sieve_of(system, model)
    out = {"sieve": sv.to_dict()}
    if system is not None:
        out["census"] = census(system, rtol).to_dict()
    return out


def taxonomy_text(system: BlockSystem | None = None, model: str = "soft_synergy", rtol: float = DEFAULT_RTOL) -> str:
    """Text version of :func:`taxonomy_report`."""
    sv = _sieve_of(system, model)
    parts = [sieve_text(sv)]
    if system is not None:
        parts.append(census_text(census(system, rtol)))
    return "\n\n".join(parts)


def sieve_text(sv: Sieve) -> str:
    """The generic sieve (§7) as text: the count after each rule."""
    d = sv.to_dict()
    lines = [f"generic sieve ({sv.model}): {d['total']} nullity patterns of {', '.join(sv.names)}"]
    for s in d["steps"][1:]:
        lines.append(f"  {s['equation']:6s} {s['rule']:60s} -> {s['remaining']}")
    lines.append(f"  {sv.count} combinations remain ({d['nontrivial']} non-trivial)")
    if d.get("note"):
        lines.append("  note: " + d["note"])
    return "\n".join(lines)


def census_text(cen: Census) -> str:
    """The census of one grasp as text: one line per feasible nullity pattern."""
    lines = [f"census ({cen.model}): {cen.count} feasible nullity patterns "
             f"(null space dim {cen.null_dim}, rtol {cen.rtol:g})"]
    for p in cen.feasible:
        m = "inf" if not np.isfinite(p.margin) else f"{p.margin:.3g}"
        flag = "" if not p.forbidden_by else "  FORBIDDEN by " + ", ".join(f"{r.equation} {r.text}" for r in p.forbidden_by)
        lines.append(f"  dim {p.dim:2d}  {' '.join(p.groups):22s} nonzero: {', '.join(p.nonzero) or '-'}"
                     f"  (margin x{m}{' NEAR' if p.near else ''}){flag}")
    for a in cen.failed_assumptions():
        lines.append(f"  failed assumption: {a}")
    return "\n".join(lines)
