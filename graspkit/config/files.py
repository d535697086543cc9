"""Matrix files a configuration refers to (synergies): ``.npy``, ``.csv`` (optional joint-name column),
``.yaml``; read and checked (finite, shape).
"""

from __future__ import annotations

import threading
from pathlib import Path

import numpy as np

from ..exceptions import ConfigError
from ..io.file_state import file_state

__all__ = ["read_matrix_file"]


#: matrices read by this process: file state (:func:`graspkit.io.file_state.file_state`) -> (M, names)
_READ: dict[tuple, tuple[np.ndarray, list[str] | None]] = {}
_READ_SIZE = 32
_READ_LOCK = threading.Lock()


def read_matrix_file(path: Path, file, field) -> tuple[np.ndarray, list[str] | None]:
    """``(M, row names or None)`` of a synergy matrix file; :class:`ConfigError` at ``file: field`` otherwise.

    A ``.csv`` / ``.txt`` file read before in this process and unchanged since (same device, inode,
    size and mtime) is not parsed again; the caller gets its own copy of the matrix and names."""
    if not path.is_file():
        raise ConfigError(f"synergy file not found: {path}", file=file, field=field)
    if path.suffix not in (".csv", ".txt"):             # (np.load is fast; its size limit is checked each time)
        return _read_matrix_file(path, file, field)
    key = file_state(path)
    hit = _READ.get(key) if key[1] is not None else None
    if hit is None:
        hit = _read_matrix_file(path, file, field)
        if key[1] is not None:
            with _READ_LOCK:
                while len(_READ) >= _READ_SIZE:
                    _READ.pop(next(iter(_READ)), None)
                _READ[key] = hit
    M, names = hit
    return M.copy(), None if names is None else list(names)


def _read_matrix_file(path: Path, file, field) -> tuple[np.ndarray, list[str] | None]:
    try:
        if path.suffix == ".npy":
            from ..io.limits import check_array_header

            try:
                check_array_header(path)                # declared size and dtype before loading
            except ConfigError as err:
                raise ConfigError(f"{path.name}: {err.problem}", file=file, field=field) from None
            M = np.load(path, allow_pickle=False)
            names = None
        elif path.suffix in (".csv", ".txt"):
            rows = [ln for ln in path.read_text(encoding="utf-8").splitlines() if ln.strip() and not ln.lstrip().startswith("#")]
            cells = [[c.strip() for c in ln.split(",")] for ln in rows]
            names = None

            def num(c):
                try:
                    return float(c)
                except ValueError:
                    return None
            if cells and num(cells[0][0]) is None and all(num(c) is not None for c in cells[0][1:]) and len(cells[0]) > 1:
                names = [r[0] for r in cells]            # first column: joint names
                cells = [r[1:] for r in cells]
            elif cells and all(num(c) is None for c in cells[0]):
                cells = cells[1:]                         # header row
                if cells and len(cells[0]) > 1 and num(cells[0][0]) is None:
                    names = [r[0] for r in cells]        # header row, then a first column of joint names
                    cells = [r[1:] for r in cells]
            vals = [[num(c) for c in r] for r in cells]
            if any(x is None for r in vals for x in r):
                raise ValueError("non-numeric entry")
            if len({len(r) for r in vals}) > 1:
                raise ValueError("rows have different lengths")
            M = np.asarray(vals, dtype=float)
        else:
            raise ConfigError(f"synergy file must be .npy or .csv, got {path.name}", file=file, field=field)
    except ConfigError:
        raise
    except Exception as err:  # noqa: BLE001 (numpy raises many kinds)
        raise ConfigError(f"cannot read {path}: {err}", file=file, field=field) from None
    M = np.atleast_2d(np.asarray(M, dtype=float))
    if M.ndim != 2 or M.size == 0:
        raise ConfigError(f"{path.name} must hold a 2-D matrix (joints x synergies), got shape {M.shape}", file=file, field=field)
    if not np.all(np.isfinite(M)):
        raise ConfigError(f"{path.name} holds NaN or inf", file=file, field=field)
    return M, names


