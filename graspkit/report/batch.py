"""Console tables (rich) of a batch result: every row (when few) and a per-grasp summary, sized for 80
columns.
"""

from __future__ import annotations

import numpy as np

from ..batch.engine import BatchResult, _fmt
from ..io.sanitize import terminal

__all__ = ["summary_table"]

# ================================================================================================
# Summary and CLI entry point
# ================================================================================================

def _range(v: np.ndarray) -> str:
    if v.size == 0:
        return "-"
    lo, hi = int(v.min()), int(v.max())
    return str(lo) if lo == hi else f"{lo}–{hi}"


#: Short console headers of the result columns (the full names are those of the --out file).
SHORT_HEADERS = {"candidate": "#", "grasp": "g", "rank_S": "rkS", "internal_forces": "intf", "pure_squeeze": "pure",
                 "kinematic": "kin", "spurious_squeeze": "spur", "redundant": "red", "internal_other": "into",
                 "external": "ext", "external_structural": "estr", "margin": "margin", "near": "near",
                 "df_norm": "|df|", "du_norm": "|du|", "pass": "pass"}


def rows_table(res: BatchResult):
    """A compact rich Table of every row (grasps as g1, g2, ... and short headers, so it fits 80 columns)."""
    from rich import box
    from rich.table import Table

    t = Table(title="rows", box=box.SIMPLE_HEAD, padding=0, pad_edge=False,
              caption="g: grasps above; " + ", ".join(f"{v} = {k}" for k, v in SHORT_HEADERS.items()
                                                      if v != k and k not in ("candidate", "grasp")))
    gidx = {g: f"g{i + 1}" for i, g in enumerate(res.grasps)}
    for c in res.columns:
        t.add_column(SHORT_HEADERS.get(c, c), justify="right", no_wrap=True)
    for r in res.rows():
        t.add_row(*(gidx.get(v, str(v)) if k == "grasp" else ("yes" if v else "no") if isinstance(v, (bool, np.bool_))
                    else f"{v:.2g}" if k == "margin" else f"{v:.3g}" if isinstance(v, (float, np.floating))
                    else _text(v) for k, v in r.items()))
    return t


def _text(v) -> str:
    """A cell: names from candidate files shown literally (no rich markup, no control characters)."""
    from rich.markup import escape

    return escape(terminal(_fmt(v))) if isinstance(v, (str, np.str_)) else _fmt(v)


def summary_table(res: BatchResult):
    """A rich Table: one line per grasp g1, g2, ... (candidates, pass, near decisions, smallest margin, dim ranges)."""
    from rich import box
    from rich.table import Table

    t = Table(title=f"graspkit batch: {res.n_candidates} candidates x {len(res.grasps)} grasp(s)"
                    + (f", require: {_text(res.requirement)}" if res.requirement else ""),
              box=box.SIMPLE_HEAD, padding=0, pad_edge=False, caption="dims: min–max over the candidates; near: margin < 100")
    short = {c: SHORT_HEADERS[c] for c in ("internal_forces", "pure_squeeze", "kinematic", "spurious_squeeze",
                                           "redundant", "internal_other", "external", "external_structural", "rank_S")}
    for h in ("grasp", "cand.", "pass", "near", "min margin", *short.values()):
        t.add_column(h, justify="left" if h == "grasp" else "right", no_wrap=True)
    for i, g in enumerate(res.grasps):
        r = res.grasp_rows(g)
        n = len(r["candidate"])
        mm = float(np.min(r["margin"])) if n else float("inf")
        t.add_row(f"g{i + 1}", str(n), str(int(r["pass"].sum())), str(int(r["near"].sum())),
                  "inf" if not np.isfinite(mm) else f"{mm:.3g}", *(_range(r[c]) for c in short))
    return t


