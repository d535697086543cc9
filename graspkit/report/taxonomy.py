"""The §7 taxonomy as a report (``graspkit taxonomy [CONFIG]``): the generic sieve of a model and the
census of one grasp, as a dictionary (JSON) or text.
"""

from __future__ import annotations

import re

import numpy as np

from ..analysis.taxonomy import LEVELS, Census, Sieve, census, sieve
from ..core.fgm import BlockSystem
from ..core.rank import DEFAULT_RTOL


#: The level groups of Tables 2-5 in words (``*``: the variable varies, ``0``: it does not); the
#: quoted phrases are the paper's (§7.1-7.3), the rest reads the table row.
GROUP_WORDS: dict[str, str] = {
    "O.A": "the load changes and the object moves",
    "O.B": "the load changes, the object stays",
    "O.C": "the object moves without a load change",
    "O.D": "no load change, the object stays",
    "I.A": "contact forces change, object and hand contact frames move",
    "I.B": "contact forces change, the object contact frames move, the hand ones stay",
    "I.C": "contact forces change, the hand contact frames move, the object ones stay",
    "I.D": "contact forces change with no frame moving (not allowed: \"without a corresponding deformation "
           "of the virtual contact spring\")",
    "I.E": "both contact frames move, no contact force change",
    "I.F": "object contact frames move alone (not allowed: a deformed spring without force)",
    "I.G": "hand contact frames move alone (not allowed: a deformed spring without force)",
    "I.H": "no contact force change, no contact frame moves",
    "H.A": "joint torques, joints and joint references all change",
    "H.B": "joint torques and joints change, the references are held",
    "H.C": "joint torques and references change, the joints stay",
    "H.D": "joint torques change alone (not allowed by (27))",
    "H.E": "joints and references move without a torque change (a \"redundant motion of the hand that does "
           "not require to change the joint torques\")",
    "H.F": "joints move alone (not allowed by (27))",
    "H.G": "references move alone (not allowed by (27))",
    "H.H": "nothing changes at the hand level",
    "S.A": "\"the most general case, where all synergistic actuation is involved\"",
    "S.B": "\"the synergy reference configuration is held changing the generalized forces at the synergy level\"",
    "S.C": "synergy forces and references change, the synergies stay",
    "S.D": "synergy forces change alone (not allowed by (32))",
    "S.E": "\"reconfigure the synergy actuation, without changing the generalized forces\"",
    "S.F": "synergies move alone (not allowed by (32))",
    "S.G": "synergy references move alone (not allowed by (32))",
    "S.H": "nothing changes at the synergy level",
}

_LEVEL_WORDS = {"O": "object level", "I": "hand/object interface", "H": "hand level", "S": "synergy level"}
_LETTERS = "ABCDEFGH"


def group_pattern(code: str) -> str:
    """``"S.B"`` -> ``"eta*, sigma*, sigma_r0"``: the table row of a group (``*`` varies, ``0`` zero)."""
    lev, letter = code.split(".")
    vars_ = LEVELS[lev]
    k = _LETTERS.index(letter)
    bits = [1 - (k >> (len(vars_) - 1 - i) & 1) for i in range(len(vars_))]   # A = all *, last = all 0
    return ", ".join(f"{v}{'*' if b else '0'}" for v, b in zip(vars_, bits))


def codes_legend(codes) -> list[str]:
    """One line per code: the code, its table row and the paper's words."""
    order = {c: i for i, c in enumerate(GROUP_WORDS)}
    return [f"  {c}  ({group_pattern(c)})  {GROUP_WORDS[c]}" for c in sorted(set(codes), key=order.get)]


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
    out["groups"] = {c: {"pattern": group_pattern(c), "words": w} for c, w in GROUP_WORDS.items()}
    return out


def taxonomy_text(system: BlockSystem | None = None, model: str = "soft_synergy", rtol: float = DEFAULT_RTOL) -> str:
    """Text version of :func:`taxonomy_report`."""
    sv = _sieve_of(system, model)
    parts = [sieve_text(sv)]
    if system is not None:
        parts.append(census_text(census(system, rtol)))
    codes = re.findall(r"\b([OIHS]\.[A-H])\b", parts[-1])
    if codes:
        parts.append("level groups (Tables 2-5; * varies, 0 zero; O object, I interface, H hand, S synergy level):\n"
                     + "\n".join(codes_legend(codes)))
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
