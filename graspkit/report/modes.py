"""The task-subspace modes as a report (``graspkit modes CONFIG [--subspace NAME]``): the named basis
of each subspace (:func:`graspkit.analysis.modes.named_modes`, the one the viewer and the figures
show) as labelled tables (text: rows = f, u, q and input components, columns = modes) or JSON.

JSON layout: ``{model, inputs, null_dim, rtol, method, warnings, subspaces: {name: {name,
conditions, equation, dim, margin, near, labels: {variable: [component labels]}, modes: [{name,
label, values: {variable: [...]}, inputs: {input: [...]}}]}}}``.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from ..analysis.modes import named_modes
from ..analysis.subspaces import SUBSPACE_NAMES, Decomposition, Realization, decompose
from ..core.fgm import BlockSystem
from .labelled import LabelledArray, variable_labels
from ..core.rank import DEFAULT_RTOL
from ..exceptions import UnknownName

__all__ = ["modes_dict", "modes_text", "modes_tables", "TABLE_VARIABLES"]

#: the variables a modes table shows (then the system's inputs)
TABLE_VARIABLES = ("f", "u", "q")


def _names(subspace: str | None) -> list[str]:
    names = list(SUBSPACE_NAMES) if subspace is None else [subspace]
    bad = [n for n in names if n not in SUBSPACE_NAMES]
    if bad:
        raise UnknownName("subspace", bad[0], SUBSPACE_NAMES)
    return names


def _compute(system: BlockSystem, subspace, rtol, method):
    dec = decompose(system, method, rtol)
    names = _names(subspace)
    return dec, names, named_modes(system, rtol, kinds=names, method=method, dec=dec)


def modes_tables(system: BlockSystem, subspace: str | None = None, rtol: float = DEFAULT_RTOL,
                 method: str = "svd", synergy_names: Sequence[str] = ()) -> dict[str, LabelledArray]:
    """``{subspace: LabelledArray}``: rows the components of f, u, q and the inputs (``c1.fx``,
    ``u.x``, ``j1``, ``sigma_r.s1``), columns the modes (``pure_squeeze_1`` ...)."""
    _, names, modes = _compute(system, subspace, rtol, method)
    return _tables(system, names, modes, synergy_names)


def _tables(system, names, modes, synergy_names):
    vars_ = list(dict.fromkeys(v for v in (*TABLE_VARIABLES, *system.inputs) if v in system.sizes))
    rows = [lab for v in vars_ for lab in variable_labels(system.lin, v, system.sizes[v], synergy_names)]
    out = {}
    for n in names:
        ms = [m for m in modes.values() if m.kind == n]
        M = np.array([np.concatenate([m.get(v, system.sizes[v]) for v in vars_]) for m in ms]).T \
            if ms else np.zeros((len(rows), 0))
        out[n] = LabelledArray(M.reshape(len(rows), len(ms)), rows, [m.name for m in ms], name=n)
    return out


def modes_dict(system: BlockSystem, subspace: str | None = None, rtol: float = DEFAULT_RTOL,
               method: str = "svd", synergy_names: Sequence[str] = ()) -> dict:
    """For ``graspkit modes CONFIG [--subspace NAME] --format json``: the named bases, labelled."""
    dec, names, modes = _compute(system, subspace, rtol, method)
    labels = {v: variable_labels(system.lin, v, system.sizes[v], synergy_names) for v in system.names}
    subs = {}
    for n in names:
        d = dec[n].to_dict()
        d["labels"] = labels
        d["modes"] = [{"name": m.name, "label": m.label,
                       "values": {v: np.asarray(x, dtype=float).tolist() for v, x in m.values.items()},
                       "inputs": {v: np.asarray(m.values[v], dtype=float).tolist() for v in system.inputs
                                  if v in m.values}}
                      for m in modes.values() if m.kind == n]
        subs[n] = d
    return {"model": system.model, "inputs": list(system.inputs), "null_dim": dec.null_dim, "rtol": rtol,
            "method": method, "warnings": [str(w) for w in dec.warnings], "subspaces": subs}


def _num(x: float, scale: float) -> str:
    if abs(x) <= 1e-9 * max(scale, 1e-300):
        return "0"
    s = f"{x:.4g}"
    return "0" if s in ("-0", "0", "-0.0") else s


def modes_text(system: BlockSystem, subspace: str | None = None, rtol: float = DEFAULT_RTOL,
               method: str = "svd", synergy_names: Sequence[str] = ()) -> str:
    """Text of :func:`modes_dict`: per subspace a header, the modes' names and labels, and a table
    (rows f, u, q and input components; columns modes)."""
    dec, names, modes = _compute(system, subspace, rtol, method)
    tables = _tables(system, names, modes, synergy_names)
    lines = [f"null space dim {dec.null_dim} ({system.model}, inputs {', '.join(system.inputs)}, method {method}); "
             "modes: the named basis of each subspace (graspkit view and plot show the same)"]
    for n in names:
        s = dec[n]
        m = "inf" if not np.isfinite(s.margin) else f"{s.margin:.3g}"
        lines.append("")
        lines.append(f"{n} {s.equation}: dim {s.dim}, margin x{m}{' NEAR' if s.near else ''}  [{s.conditions}]")
        T = tables[n]
        if not T.cols:
            continue
        for mode in (x for x in modes.values() if x.kind == n):
            lines.append(f"  {mode.name}: {mode.label}")
        scale = float(np.abs(T.values).max(initial=0.0))
        cells = [[_num(x, scale) for x in row] for row in T.values]
        w = max(len(r) for r in T.rows)
        cw = [max([len(c)] + [len(r[j]) for r in cells]) for j, c in enumerate(T.cols)]
        lines.append("  " + " " * w + "  " + "  ".join(f"{c:>{cw[j]}}" for j, c in enumerate(T.cols)))
        for r, row in zip(T.rows, cells):
            lines.append(f"  {r:<{w}}  " + "  ".join(f"{x:>{cw[j]}}" for j, x in enumerate(row)))
    lines += [f"warning: {w}" for w in dec.warnings]
    return "\n".join(lines)


def decomposition_text(dec: Decomposition) -> str:
    """Short text table of a decomposition (56): one line per subspace with dim and margin."""
    lines = [f"null space dim {dec.null_dim} ({dec.system.model}, inputs {', '.join(dec.system.inputs)}; "
             f"method {dec.method}, rtol {dec.rtol:g})"]
    for n, s in dec.subspaces.items():
        m = "inf" if not np.isfinite(s.margin) else f"{s.margin:.3g}"
        lines.append(f"  {n:20s} {s.dim:3d}   {s.equation:10s} margin x{m}{'  NEAR tolerance' if s.near else ''}")
    lines += [f"  warning: {w}" for w in dec.warnings]
    return "\n".join(lines)


def realization_text(r: Realization) -> str:
    """A realisation of a desired δu or δf (``graspkit realize``): feasibility, residual, inputs, response."""
    head = (f"{'feasible' if r.feasible else 'NOT feasible'}: target " + ", ".join(
            f"{k} = [{', '.join(f'{x:.6g}' for x in np.ravel(v))}]" for k, v in r.target.items()) + f" with {', '.join(r.zero)} = 0; residual {r.residual:.3g}"
            + (f" (relative {r.relative_residual:.3g})" if r.target else "")
            + (f"; {r.free_dim} more free direction(s)" if r.free_dim else "; unique" if r.feasible else ""))
    lines = [head] + ([f"  reason: {r.reason}"] if r.reason else [])
    lines.append("  inputs: " + ", ".join(f"{k} = {np.array2string(np.asarray(v), precision=6, suppress_small=True)}"
                                          for k, v in r.inputs.items()))
    lines += [f"  {k:8s} {np.array2string(np.asarray(v), precision=6, suppress_small=True)}" for k, v in r.values.items()]
    return "\n".join(lines)
