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


def _tag(ref: str) -> str:
    """``"(123)"`` -> ``"123"`` (the equation number for ``\\tag``)."""
    return ref.strip().strip("()").strip()


def _equations(cf) -> list[tuple[str, str, str]]:
    """``(lhs, rhs, equation reference or "")`` of every line of the canonical form, in order:
    the convention (44), the definitions, then W_nu and R_nu of every dependent variable."""
    wref, rref = cf.refs()
    i0, i1 = (_LATEX_VAR.get(v, v) for v in cf.inputs)
    out = [(r"d\nu + W_{\nu}\, d" + i0 + r" + R_{\nu}\, d" + i1, "0", "(44)")]
    out += [(_latex_name(d.name), to_latex(d.expr()), d.ref or "") for d in cf.definitions]
    out += [(_latex_coef("W", v), to_latex(cf.W(v)), wref if k == 0 else "") for k, v in enumerate(cf.dependent)]
    out += [(_latex_coef("R", v), to_latex(cf.R(v)), rref if k == 0 else "") for k, v in enumerate(cf.dependent)]
    return out


def _notes(cf) -> list[str]:
    if cf.system.model != "soft_synergy":
        return []
    return ["(131) W_u has + K_q S L T (the paper prints a minus sign there: a misprint, checked numerically);",
            "(131) W_eta has - Sigma L T (the paper prints + Sigma L T; they agree only when Sigma = 0)."]


def symbolic_report(model: str = "soft_synergy", fmt: str = "text") -> str:
    """The symbolic canonical form of ``model`` as text, LaTeX (one complete ``align`` environment,
    amsmath: one line per formula, the paper's equation numbers as ``\\tag``), Markdown (for
    notebooks: headings and ``$$\\begin{aligned}...\\end{aligned}$$`` blocks) or JSON."""
    if fmt not in ("text", "latex", "markdown", "json"):
        raise ValueError(f"unknown format {fmt!r}; choose text, latex, markdown or json")
    cf = canonical_formulas(model)
    inputs = cf.inputs
    if fmt == "json":
        return json.dumps(cf.to_dict(), indent=2)
    wref, rref = cf.refs()
    if fmt == "latex":
        eqs, seen, body = _equations(cf), set(), []
        for lhs, rhs, ref in eqs:                       # each number tagged once (W^f_f and W^f_tau share 123)
            tag = _tag(ref) if ref and _tag(ref) not in seen else None
            seen.add(tag)
            body.append(f"  {lhs} &= {rhs}" + (rf" \tag{{{tag}}}" if tag else r" \notag"))
        return "\n".join([f"% GEROME-B canonical form of the {cf.system.model} FGM (graspkit symbolic); needs amsmath",
                           *[f"% note: {n}" for n in _notes(cf)],
                           r"\begin{align}", " \\\\\n".join(body), r"\end{align}"])
    if fmt == "markdown":
        eqs = _equations(cf)
        nd = 1 + len(cf.definitions)

        def block(rows):
            inner = " \\\\\n".join(f"{lhs} &= {rhs}" + (rf" && \text{{{ref}}}" if ref else "") for lhs, rhs, ref in rows)
            return "$$\n\\begin{aligned}\n" + inner + "\n\\end{aligned}\n$$"

        parts = [f"### GEROME-B canonical form, model `{cf.system.model}`", "",
                 f"Convention (eq. 44): $d\\nu + W_\\nu\\, d{_LATEX_VAR.get(inputs[0], inputs[0])} + R_\\nu\\, "
                 f"d{_LATEX_VAR.get(inputs[1], inputs[1])} = 0$ for every dependent variable $\\nu$.", ""]
        if cf.definitions:
            parts += ["**Definitions**", "", block(eqs[1:nd]), ""]
        k = len(cf.dependent)
        parts += [f"**W** (coefficients of d{inputs[0]}) {wref}", "", block(eqs[nd:nd + k]), "",
                  f"**R** (coefficients of d{inputs[1]}) {rref}", "", block(eqs[nd + k:]), ""]
        parts += [f"- {n}" for n in _notes(cf)]
        return "\n".join(parts).rstrip() + "\n"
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
    notes = _notes(cf)
    if notes:
        lines.append("notes: " + notes[0])
        lines += [f"       {n}" for n in notes[1:]]
    return "\n".join(lines)
