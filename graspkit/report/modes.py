"""The task-subspace modes as a report (``graspkit modes CONFIG [--subspace NAME]``): bases and the
inputs that produce them, as a dictionary (JSON) or text.
"""

from __future__ import annotations

import numpy as np

from ..analysis.subspaces import SUBSPACE_NAMES, decompose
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
