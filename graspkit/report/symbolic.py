"""Rendering of the symbolic canonical form (``graspkit symbolic --model M --format text|latex|json``).
"""

from __future__ import annotations

import json

from ..symbolic.blocks import _LATEX_VAR, _latex_name, to_latex, to_str
from ..symbolic.gerome import canonical_formulas

__all__ = ["symbolic_report"]

# ------------------------------------------------------------------------------------------------
# report (CLI: graspkit symbolic --model M --format text|latex|json)
# ------------------------------------------------------------------------------------------------
def _latex_coef(kind: str, v: str) -> str:
    return f"{kind}_{{{_LATEX_VAR.get(v, v)}}}"


def symbolic_report(model: str = "soft_synergy", fmt: str = "text") -> str:
    """The symbolic canonical form of ``model`` as text, LaTeX lines (``W_{f} = ...``) or JSON."""
    if fmt not in ("text", "latex", "json"):
        raise ValueError(f"unknown format {fmt!r}; choose text, latex or json")
    cf = canonical_formulas(model)
    inputs = cf.inputs
    if fmt == "json":
        return json.dumps(cf.to_dict(), indent=2)
    wref, rref = cf.refs()
    if fmt == "latex":
        lines = [f"% GEROME-B canonical form, model {cf.system.model}: "
                 f"d nu + W_nu d {inputs[0]} + R_nu d {inputs[1]} = 0 (eq. 44)"]
        for d in cf.definitions:
            lhs = _latex_name(d.name)
            lines.append(f"{lhs} = {to_latex(d.expr())}" + (f" \\quad {d.ref}" if d.ref else ""))
        for v in cf.dependent:
            lines.append(f"{_latex_coef('W', v)} = {to_latex(cf.W(v))}")
        for v in cf.dependent:
            lines.append(f"{_latex_coef('R', v)} = {to_latex(cf.R(v))}")
        return "\n".join(lines)
    lines = [f"GEROME-B symbolic canonical form, model {cf.system.model} (Algorithm 1, eqs. 40-44)",
             f"convention: d nu + W_nu d{inputs[0]} + R_nu d{inputs[1]} = 0",
             "block operations:"] + [f"  {s}" for s in cf.log]
    if cf.definitions:
        lines.append("definitions:")
        for d in cf.definitions:
            lines.append(f"  {d.name} = {to_str(d.expr())}" + (f"    {d.ref}" if d.ref else ""))
    lines.append(f"W (coefficient of d{inputs[0]}) {wref}:")
    lines += [f"  W_{v} = {to_str(cf.W(v))}" for v in cf.dependent]
    lines.append(f"R (coefficient of d{inputs[1]}) {rref}:")
    lines += [f"  R_{v} = {to_str(cf.R(v))}" for v in cf.dependent]
    if cf.system.model == "soft_synergy":
        lines.append("notes: (131) W_u has + K_q S L T (the paper prints a minus: erratum in docs/paper_numbers.md);")
        lines.append("       (131) W_eta has - Sigma L T (the paper prints + Sigma L T; equal only when Sigma = 0).")
    return "\n".join(lines)
