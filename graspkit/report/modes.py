"""The task-subspace modes as a report (``graspkit modes CONFIG [--subspace NAME]``): bases and the
inputs that produce them, as a dictionary (JSON) or text.
"""

from __future__ import annotations

import numpy as np

from ..analysis.subspaces import SUBSPACE_NAMES, Decomposition, Realization, decompose
from ..core.fgm import BlockSystem
from ..core.rank import DEFAULT_RTOL
from ..exceptions import UnknownName


def modes_dict(system: BlockSystem, subspace: str | None = None, rtol: float = DEFAULT_RTOL,
               method: str = "svd") -> dict:
    """For ``graspkit modes CONFIG [--subspace NAME] --format json``: bases and their inputs."""
    dec = decompose(system, method, rtol)
    names = list(SUBSPACE_NAMES) if subspace is None else [subspace]
    bad = [n for n in names if n not in dec.subspaces]
    if bad:
        raise UnknownName("subspace", bad[0], SUBSPACE_NAMES)
    return {"model": system.model, "inputs": list(system.inputs), "null_dim": dec.null_dim, "rtol": rtol,
            "method": method, "warnings": list(dec.warnings),
            "subspaces": {n: dec[n].to_dict(basis=True) for n in names}}


def modes_text(system: BlockSystem, subspace: str | None = None, rtol: float = DEFAULT_RTOL,
               method: str = "svd", precision: int = 4) -> str:
    """Text version of :func:`modes_dict` (one block per mode, one line per variable)."""
    d = modes_dict(system, subspace, rtol, method)
    fmt = lambda v: np.array2string(np.asarray(v), precision=precision, suppress_small=True,  # noqa: E731
                                    max_line_width=200)
    lines = [f"null space dim {d['null_dim']} ({d['model']}, inputs {', '.join(d['inputs'])})"]
    for n, s in d["subspaces"].items():
        m = "inf" if s["margin"] is None else f"{s['margin']:.3g}"
        lines.append(f"{n} {s['equation']}: dim {s['dim']}, margin x{m}{' NEAR' if s['near'] else ''}  [{s['conditions']}]")
        for mode in s.get("modes", []):
            lines.append(f"  mode {mode['index'] + 1}: inputs " +
                         ", ".join(f"{k} = {fmt(v)}" for k, v in mode["inputs"].items()))
            for var, v in mode["values"].items():
                lines.append(f"    {var:8s} {fmt(v)}")
    lines += [f"warning: {w}" for w in d["warnings"]]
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
