"""Labelled arrays: a numpy vector or matrix whose rows (and columns) carry names.

Results of the Python API (:mod:`graspkit.api`) name what each entry is: joints (``joint_1.0``),
contact-force components (``c1.fx``: contact ``c1``, x axis of its object-side contact frame),
object-motion and wrench axes (``u.x`` ... ``u.rz``, ``w.x`` ...: {B} axes for ``u_param: body``,
world axes for ``world``), synergies (``sigma_r.close_all``), or modes (``pure_squeeze_1``).

>>> C = LabelledArray(np.eye(3), rows=("u.x", "u.y", "u.rz"), cols=("w.x", "w.y", "w.rz"), name="compliance")
>>> C["u.x", "w.x"]
1.0
>>> C["u.y"]                      # a row (LabelledArray over the columns)

``to_dict()`` / ``to_json()`` give ``{"name", "unit", "rows", "cols", "values"}``; ``to_frame()``
a pandas DataFrame (the optional extra ``pip install graspkit[pandas]``). Values are a read-only
copy: a result never changes after it is made.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from ..core.linearization import MOTION_AXES

__all__ = ["LabelledArray", "variable_labels", "UNITS"]


@dataclass(frozen=True, eq=False)
class LabelledArray:
    """``values`` (1-D or 2-D, read-only) with ``rows`` (and, for 2-D, ``cols``) labels."""

    values: np.ndarray
    rows: tuple[str, ...]
    cols: tuple[str, ...] | None = None
    name: str = ""
    unit: str = ""

    def __post_init__(self):
        v = np.array(self.values, dtype=float)            # a copy: the caller's array stays theirs
        v.setflags(write=False)
        object.__setattr__(self, "values", v)
        object.__setattr__(self, "rows", tuple(str(r) for r in self.rows))
        if self.cols is not None:
            object.__setattr__(self, "cols", tuple(str(c) for c in self.cols))
        if v.ndim not in (1, 2) or v.shape[0] != len(self.rows):
            raise ValueError(f"{self.name or 'array'}: {len(self.rows)} row labels for shape {v.shape}")
        if v.ndim == 2 and (self.cols is None or v.shape[1] != len(self.cols)):
            raise ValueError(f"{self.name or 'array'}: {0 if self.cols is None else len(self.cols)} column labels "
                             f"for shape {v.shape}")
        if v.ndim == 1 and self.cols is not None:
            raise ValueError(f"{self.name or 'array'}: column labels for a vector")
        for what, labels in (("row", self.rows), ("column", self.cols or ())):
            if len(set(labels)) != len(labels):
                raise ValueError(f"{self.name or 'array'}: repeated {what} labels")

    # numpy-like --------------------------------------------------------------------------------
    def __array__(self, dtype=None, copy=None):
        return np.array(self.values, dtype=dtype) if copy else np.asarray(self.values, dtype=dtype)

    @property
    def shape(self) -> tuple[int, ...]:
        return self.values.shape

    def __len__(self) -> int:
        return len(self.rows)

    @property
    def T(self) -> "LabelledArray":
        if self.cols is None:
            return self
        return LabelledArray(self.values.T, self.cols, self.rows, self.name, self.unit)

    def _index(self, labels, key):
        if isinstance(key, str):
            try:
                return labels.index(key)
            except ValueError:
                from ..exceptions import UnknownName

                raise UnknownName("label", key, labels, where=f"of {self.name or 'this array'}") from None
        return key

    def __getitem__(self, key):
        """``a["c1.fx"]`` (entry of a vector, row of a matrix), ``a["u.x", "w.y"]``; integers and
        slices index like numpy (and return plain arrays)."""
        if isinstance(key, tuple) and len(key) == 2 and self.cols is not None:
            r, c = self._index(self.rows, key[0]), self._index(self.cols, key[1])
            out = self.values[r, c]
            return float(out) if np.ndim(out) == 0 else out
        if isinstance(key, str):
            i = self._index(self.rows, key)
            if self.cols is None:
                return float(self.values[i])
            return LabelledArray(self.values[i], self.cols, None, f"{self.name}[{key}]", self.unit)
        return self.values[key]

    def col(self, label: str) -> "LabelledArray":
        """Column ``label`` as a labelled vector over the rows."""
        if self.cols is None:
            raise KeyError(f"{self.name or 'this array'} is a vector")
        j = self._index(self.cols, label)
        return LabelledArray(self.values[:, j], self.rows, None, f"{self.name}[:, {label}]", self.unit)

    def as_dict(self) -> dict:
        """``{row label: value}`` (vectors) or ``{row label: {column label: value}}``."""
        if self.cols is None:
            return {r: float(x) for r, x in zip(self.rows, self.values)}
        return {r: {c: float(x) for c, x in zip(self.cols, row)} for r, row in zip(self.rows, self.values)}

    # export ------------------------------------------------------------------------------------
    def to_dict(self) -> dict:
        return {"name": self.name, "unit": self.unit, "rows": list(self.rows),
                "cols": None if self.cols is None else list(self.cols), "values": self.values.tolist()}

    def to_json(self, **kw) -> str:
        import json                      # here, not at import (``graspkit validate`` writes no JSON)

        return json.dumps(self.to_dict(), **({"indent": 2} | kw))

    def to_frame(self):
        """A pandas DataFrame (index = rows, columns = cols; a vector gives one column ``name``)."""
        try:
            import pandas as pd
        except ImportError:
            from ..exceptions import GraspkitError

            raise GraspkitError("to_frame() needs pandas: pip install 'graspkit[pandas]'") from None
        if self.cols is None:
            return pd.DataFrame({self.name or "value": self.values}, index=list(self.rows))
        return pd.DataFrame(self.values, index=list(self.rows), columns=list(self.cols))

    def __eq__(self, other) -> bool:
        return (isinstance(other, LabelledArray) and self.rows == other.rows and self.cols == other.cols
                and self.values.shape == other.values.shape and bool(np.array_equal(self.values, other.values)))

    __hash__ = None

    def _repr_markdown_(self) -> str:
        """A Markdown table (notebooks)."""
        f = lambda x: f"{x:.4g}" if abs(x) > 1e-12 * max(1.0, np.abs(self.values).max(initial=0.0)) else "0"  # noqa: E731
        cols = self.cols if self.cols is not None else (self.name or "value",)
        rows = self.values.reshape(len(self.rows), -1)
        out = [f"**{self.name or 'LabelledArray'}**" + (f" [{self.unit}]" if self.unit else ""), "",
               "| | " + " | ".join(f"`{c}`" for c in cols) + " |", "|---" * (len(cols) + 1) + "|"]
        out += [f"| `{r}` | " + " | ".join(f(x) for x in row) + " |" for r, row in zip(self.rows, rows)]
        return "\n".join(out)

    def __repr__(self) -> str:
        head = f"{self.name or 'LabelledArray'}" + (f" [{self.unit}]" if self.unit else "")
        fmt = lambda x: f"{x: .4g}" if abs(x) > 1e-12 * max(1.0, np.abs(self.values).max(initial=0.0)) else " 0"  # noqa: E731
        w = max([len(r) for r in self.rows] + [1])
        if self.cols is None:
            return head + "\n" + "\n".join(f"  {r:<{w}} {fmt(x)}" for r, x in zip(self.rows, self.values))
        cells = [[fmt(x) for x in row] for row in self.values]
        cw = [max([len(c)] + [len(cells[i][j]) for i in range(len(cells))]) for j, c in enumerate(self.cols)]
        lines = [head, "  " + " " * w + " " + " ".join(f"{c:>{cw[j]}}" for j, c in enumerate(self.cols))]
        lines += [f"  {r:<{w}} " + " ".join(f"{cells[i][j]:>{cw[j]}}" for j in range(len(self.cols)))
                  for i, r in enumerate(self.rows)]
        return "\n".join(lines)


#: units of the FGM variables (docs/report.md)
UNITS = {"f": "N, N·m", "tau": "N·m", "eta": "synergy force", "u": "m, rad", "C_h": "m, rad", "C_o": "m, rad",
         "q": "rad", "q_r": "rad", "sigma": "synergy units", "sigma_r": "synergy units", "w": "N, N·m"}


def variable_labels(lin, name: str, n: int, synergy_names: Sequence[str] = ()) -> list[str]:
    """Names of the ``n`` components of FGM variable ``name``: contact-force components for f,
    C_h, C_o (``c1.fx``: contact, axis of its object contact frame), joints for tau, q, q_r,
    synergies for eta, sigma, sigma_r (``sigma_r.close_all``), object axes for u, w (``u.x`` ...
    ``u.rz``; planar ``u.x, u.y, u.rz``); otherwise ``name[k]``."""
    if lin is None:
        return [f"{name}[{k}]" for k in range(n)]
    if name in ("f", "C_h", "C_o") and len(lin.f_labels) == n:
        return list(lin.f_labels) if name == "f" else [f"{name}.{lab}" for lab in lin.f_labels]
    if name in ("tau", "q", "q_r") and len(lin.joint_names) == n:
        return list(lin.joint_names) if name == "q" else [f"{name}.{j}" for j in lin.joint_names]
    if name in ("eta", "sigma", "sigma_r") and synergy_names and len(synergy_names) == n:
        return [f"{name}.{s}" for s in synergy_names]
    if name in ("u", "w"):
        comp = MOTION_AXES[3 if lin.planar else 6]
        if len(comp) == n:
            return [f"{name}.{c}" for c in comp]
    return [f"{name}[{k}]" for k in range(n)]
