"""Candidate synergy files of ``graspkit batch --synergies FILE``: ``.npy`` stacks, ``.npz`` (``S`` or
``s1, s2, ...`` of mixed widths), ``.csv`` (one matrix, joint names in the first column), ``.yaml``
(``candidates:`` list); their alignment to a hand's joint order.
"""

from __future__ import annotations

import csv
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

import numpy as np

from ..exceptions import ConfigError, GraspkitError, UnknownName
from ..io.limits import check_array_header
from ..io.sanitize import one_line, short

__all__ = ["Candidates", "load_candidates", "align_candidates"]

# ================================================================================================
# Candidate files
# ================================================================================================

@dataclass
class Candidates:
    """N candidate synergy matrices, their joint order and optional names.

    ``S`` is a stack N x nq x ns when every candidate has the same number of synergies; with
    different widths ``S`` is a tuple of N matrices (nq x ns_i), evaluated grouped by ``ns``
    (:meth:`by_width`).
    """

    S: np.ndarray | tuple
    joint_names: tuple | None = None
    names: tuple | None = None
    Ks: np.ndarray | None = None
    source: str = ""

    @property
    def n(self) -> int:
        return len(self.S) if isinstance(self.S, tuple) else self.S.shape[0]

    @property
    def mixed(self) -> bool:
        return isinstance(self.S, tuple)

    @property
    def n_rows(self) -> int:
        """Rows (joints) of every candidate."""
        return self.S[0].shape[0] if self.mixed else self.S.shape[1]

    def by_width(self) -> dict:
        """``ns -> (indices, stack len(indices) x nq x ns)``, in increasing ``ns``."""
        if not self.mixed:
            return {self.S.shape[2]: (np.arange(self.n), self.S)}
        widths = np.array([m.shape[1] for m in self.S])
        out = {}
        for ns in sorted(set(widths.tolist())):
            idx = np.flatnonzero(widths == ns)
            out[ns] = (idx, np.stack([self.S[i] for i in idx]))
        return out


def _err(msg: str, file, field=None) -> ConfigError:
    return ConfigError(msg, file=None if file is None else str(file), field=field)


def _real(arr, file, what: str = "candidates"):
    """``arr`` as a float array; complex (the imaginary part would be lost), object, text or ragged
    arrays are refused."""
    a = np.asarray(arr) if not isinstance(arr, np.ndarray) else arr
    if np.iscomplexobj(a):
        raise _err(f"{what} are complex numbers ({a.dtype}); give real matrices (the imaginary part would be lost)",
                   file)
    if a.dtype == object or a.dtype.kind in "USV":
        raise _err(f"{what} must be numbers (got {a.dtype.name} entries)", file)
    return a.astype(float, copy=False)


def _stack(arr, file) -> np.ndarray:
    S = _real(arr, file)
    if S.ndim == 2:                      # N x nq: one synergy per candidate
        S = S[:, :, None]
    if S.ndim != 3:
        raise _err(f"candidate stack must be N x n_q x n_sigma (or N x n_q for one synergy), got shape {S.shape}",
                   file)
    if not np.all(np.isfinite(S)):
        bad = np.argwhere(~np.isfinite(S))[0]
        raise _err(f"candidate {bad[0]}: entry [{bad[1]}, {bad[2]}] is not finite", file)
    return S


def _names_list(v, file, what) -> tuple:
    names = tuple(str(x) for x in np.asarray(v).ravel().tolist())
    if len(set(names)) != len(names):
        dup = next(n for n in names if names.count(n) > 1)
        raise _err(f"{what}: {dup!r} appears twice", file, what)
    return names


def load_candidates(path: str | os.PathLike) -> Candidates:
    """Read candidate synergy matrices.

    Formats:

    * ``.npy``: an array N x n_q x n_σ (or N x n_q: one synergy each), rows in the grasp's joint order;
    * ``.npz``: ``S`` (or the only array) as above; optional ``joint_names`` (n_q strings), ``names``
      (N candidate names), ``Ks`` (synergy stiffness: number, diagonal or n_σ x n_σ);
    * ``.csv``: a header of joint names; one row per synergy column; an optional ``candidate``
      column groups rows into candidates (rows with the same value, in order, are its columns),
      otherwise every row is one candidate with one synergy; or one matrix with the joint names in the
      first column (rows = joints, columns = synergies, optional header row);
    * ``.yaml``/``.yml``: ``joint_names: [...]`` (optional), ``Ks`` (optional) and
      ``candidates: [ {name: ..., S: [[...] per joint]} | [[...] per joint] , ...]``; the matrices
      may have different numbers of columns (n_σ);
    * ``.npz`` with arrays ``s1, s2, ...`` instead of ``S``: one candidate (n_q x n_σ) or a stack
      each, any n_σ (with the optional ``joint_names``, ``names``, ``Ks`` as above).
    """
    p = Path(path)
    if not p.is_file():
        raise _err("synergy file not found", p)
    suf = p.suffix.lower()
    jn = names = Ks = None
    try:
        if suf in (".npy", ".npz"):
            check_array_header(p)          # declared sizes and dtypes, before numpy allocates anything
        if suf == ".npy":
            S = _stack(np.load(p, allow_pickle=False), p)
        elif suf == ".npz":
            with np.load(p, allow_pickle=False) as z:
                keys = list(z.keys())
                key = "S" if "S" in keys else None
                numbered = sorted((k for k in keys if k[:1] in "sS" and k[1:].isdigit()), key=lambda k: int(k[1:]))
                if key is None and numbered:
                    S = _mixed_or_stack([m for k in numbered for m in (z[k] if z[k].ndim == 3 else [z[k]])],
                                        p, "npz")
                    key = "numbered"
                if key is None:
                    arrays = [k for k in keys if k not in ("joint_names", "names", "Ks")]
                    if len(arrays) != 1:
                        raise _err(f"npz must hold an array 'S' (found {', '.join(keys) or 'nothing'})", p)
                    key = arrays[0]
                if key != "numbered":
                    S = _stack(z[key], p)
                if "joint_names" in keys:
                    jn = _names_list(z["joint_names"], p, "joint_names")
                if "names" in keys:
                    names = _names_list(z["names"], p, "names")
                if "Ks" in keys:
                    Ks = _real(z["Ks"], p, "Ks")
        elif suf in (".csv", ".txt"):
            S, jn, names = _read_csv(p)
        elif suf in (".yaml", ".yml"):
            S, jn, names, Ks = _read_yaml(p)
        else:
            raise _err(f"unknown synergy file type {suf!r} (use .npy, .npz, .csv or .yaml)", p)
    except GraspkitError:
        raise
    except (OSError, ValueError, KeyError, TypeError) as e:
        raise _err(f"cannot read candidates: {one_line(str(e))[:160]}", p) from None
    c = Candidates(S, jn, names, Ks, str(p))
    if c.n == 0:
        raise _err("the file holds no candidates", p)
    if jn is not None and len(jn) != c.n_rows:
        raise _err(f"joint_names has {len(jn)} names but the candidates have {c.n_rows} rows", p, "joint_names")
    if names is not None and len(names) != c.n:
        raise _err(f"names has {len(names)} entries for {c.n} candidates", p, "names")
    return c


def _read_csv(p: Path):
    with open(p, newline="", encoding="utf-8") as fh:
        rows = [r for r in csv.reader(fh) if r and not r[0].lstrip().startswith("#")]
    if rows and len(rows[-1]) > 1 and not _is_number(rows[-1][0]) and not any(
            h.strip() == "candidate" for h in rows[0]):
        return _read_csv_matrix(rows, p)
    if len(rows) < 2:
        raise _err("CSV needs a header of joint names and at least one row", p)
    header = [h.strip() for h in rows[0]]
    try:
        float(header[0])
        raise _err("CSV needs a header row of joint names", p)
    except ValueError:
        pass
    group_col = header.index("candidate") if "candidate" in header else None
    joints = tuple(h for i, h in enumerate(header) if i != group_col)
    groups: dict[str, list] = {}
    for ln, r in enumerate(rows[1:], start=2):
        if len(r) != len(header):
            raise _err(f"line {ln}: {len(r)} fields, header has {len(header)}", p)
        try:
            vals = [float(x) for i, x in enumerate(r) if i != group_col]
        except ValueError as e:
            raise _err(f"line {ln}: {e}", p) from None
        key = r[group_col].strip() if group_col is not None else str(len(groups))
        groups.setdefault(key, []).append(vals)
    ns = {len(v) for v in groups.values()}
    if len(ns) != 1:
        raise _err(f"candidates have different numbers of synergies ({sorted(ns)})", p)
    S = _stack(np.array([np.array(v).T for v in groups.values()]), p)
    names = tuple(groups) if group_col is not None else None
    return S, joints, names


def _is_number(x: str) -> bool:
    try:
        float(x)
    except ValueError:
        return False
    return True


def _read_csv_matrix(rows: list, p: Path):
    """One matrix with the joint names in the first column (optional header row): n_q rows x n_σ columns."""
    if all(not _is_number(x) for x in rows[0][1:]):
        rows = rows[1:]                                   # header (e.g. joint, s1, s2)
    if not rows:
        raise _err("CSV holds a header but no joint rows", p)
    joints, vals = [], []
    for ln, r in enumerate(rows, start=1):
        if len(r) != len(rows[0]):
            raise _err(f"row {r[0].strip()!r}: {len(r) - 1} values, the first row has {len(rows[0]) - 1}", p)
        try:
            vals.append([float(x) for x in r[1:]])
        except ValueError as e:
            raise _err(f"row {r[0].strip()!r}: {e}", p) from None
        joints.append(r[0].strip())
    if len(set(joints)) != len(joints):
        raise _err("a joint name appears twice in the first column", p, "joint_names")
    return _stack(np.array(vals)[None], p), tuple(joints), None


def _read_yaml(p: Path):
    from ..config.reader import read_yaml

    if not p.read_text(encoding="utf-8").strip():
        raise _err("the file is empty (expected a mapping with a 'candidates' list)", p)
    data = read_yaml(p)
    if not isinstance(data, dict) or "candidates" not in data:
        raise _err("YAML must be a mapping with a 'candidates' list", p)
    if not isinstance(data["candidates"], list):
        raise _err(f"must be a list of matrices (or of {{name, S}} mappings), got {short(data['candidates'], 40)}",
                   p, "candidates")
    if "joint_names" in data and not isinstance(data["joint_names"], list):
        raise _err(f"must be a list of joint names, got {short(data['joint_names'], 40)}", p, "joint_names")
    jn = _names_list(data["joint_names"], p, "joint_names") if "joint_names" in data else None
    mats, names = [], []
    for i, c in enumerate(data["candidates"]):
        where = f"candidates[{i}]"
        if isinstance(c, dict):
            if "S" not in c:
                raise _err("candidate needs an 'S' matrix", p, where)
            names.append(str(c.get("name", i)))
            m, where = c["S"], where + ".S"
        else:
            names.append(str(i))
            m = c
        if not isinstance(m, list) or not m or not all(isinstance(r, (list, int, float)) and not isinstance(r, bool)
                                                       for r in m):
            raise _err(f"must be a matrix (a list of rows of numbers), got {short(m, 40)}", p, where)
        try:
            a = np.asarray(m, dtype=float)
        except (ValueError, TypeError):
            raise _err(f"must be a matrix of numbers with rows of equal length, got {short(m, 40)}", p, where) from None
        mats.append(a[:, None] if a.ndim == 1 else a)
    named = any(isinstance(c, dict) and "name" in c for c in data["candidates"])
    try:
        Ks = np.asarray(data["Ks"], dtype=float) if "Ks" in data else None
    except (ValueError, TypeError):
        raise _err(f"must be a number, a list or a matrix, got {short(data['Ks'], 40)}", p, "Ks") from None
    return _mixed_or_stack(mats, p, "candidates"), jn, (tuple(names) if named else None), Ks


def _mixed_or_stack(mats: Sequence[np.ndarray], p, what: str):
    """One stack when all candidates are nq x ns, else a tuple of matrices (same nq, any ns)."""
    if not mats:
        return np.zeros((0, 0, 0))
    mats = [np.asarray(m, dtype=float) for m in mats]
    mats = [m[:, None] if m.ndim == 1 else m for m in mats]
    if any(m.ndim != 2 for m in mats):
        raise _err("every candidate must be an n_q x n_sigma matrix", p, what)
    rows = {m.shape[0] for m in mats}
    if len(rows) != 1:
        raise _err(f"candidates have different numbers of joint rows ({sorted(rows)})", p, what)
    if len({m.shape for m in mats}) == 1:
        return _stack(np.array(mats), p)
    for i, m in enumerate(mats):
        if not np.all(np.isfinite(m)):
            raise _err(f"candidate {i}: an entry is not finite", p, what)
        if m.shape[1] == 0:
            raise _err(f"candidate {i}: no synergy columns", p, what)
    return tuple(mats)


def align_candidates(cands: Candidates, joint_names: Sequence[str], grasp: str = "grasp") -> np.ndarray:
    """``S`` with its rows in the grasp's joint order (checked by name when the file names them)."""
    joint_names = tuple(joint_names)
    S = cands.S
    if isinstance(S, tuple):
        return tuple(align_candidates(Candidates(m[None], cands.joint_names, source=cands.source), joint_names,
                                      grasp)[0] for m in S)
    if cands.joint_names is None:
        if S.shape[1] != len(joint_names):
            raise _err(f"candidates have {S.shape[1]} rows but grasp {grasp} has {len(joint_names)} joints "
                       f"({', '.join(joint_names)}); add joint_names to the file", cands.source)
        return S
    unknown = [j for j in cands.joint_names if j not in joint_names]
    if unknown:
        raise _err(UnknownName("joint", unknown[0], joint_names, where=f"for grasp {grasp}", n=1,
                               note=f"joints: {', '.join(joint_names)}").message, cands.source, "joint_names")
    missing = [j for j in joint_names if j not in cands.joint_names]
    if missing:
        raise _err(f"no rows for joint(s) {', '.join(missing)} of grasp {grasp}", cands.source, "joint_names")
    order = [cands.joint_names.index(j) for j in joint_names]
    return S[:, order, :]


