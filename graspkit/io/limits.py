"""Size limits of every input graspkit reads, checked before anything large is allocated.

Each limit has a default and an environment variable that raises (or lowers) it; the error names
that variable, e.g. ``hand.urdf: joints: 1000 joints exceed the limit of 200 (raise it with
GRASPKIT_MAX_URDF_JOINTS=1000)``. The table, with the reasons for the defaults, is in
``docs/config.md`` ("Limits").

===================== ================================ ======== ===========================================
name                  environment variable             default  what is counted
===================== ================================ ======== ===========================================
yaml_bytes            GRASPKIT_MAX_YAML_BYTES          10 MB    size of a YAML file (config or candidates)
yaml_depth            GRASPKIT_MAX_YAML_DEPTH          64       nesting depth of YAML collections
yaml_nodes            GRASPKIT_MAX_YAML_NODES          1000000  YAML nodes with every alias expanded
urdf_bytes            GRASPKIT_MAX_URDF_BYTES          50 MB    size of a URDF file
urdf_joints           GRASPKIT_MAX_URDF_JOINTS         200      joints of a URDF (Pinocchio's data grows fast)
urdf_links            GRASPKIT_MAX_URDF_LINKS          400      links of a URDF
array_bytes           GRASPKIT_MAX_ARRAY_BYTES         1 GB     bytes an .npy/.npz array declares (header)
contacts              GRASPKIT_MAX_CONTACTS            1000     contacts of one grasp
require_chars         GRASPKIT_MAX_REQUIRE_CHARS       2000     characters of a --require expression
require_depth         GRASPKIT_MAX_REQUIRE_DEPTH       50       nesting depth of a --require expression
===================== ================================ ======== ===========================================
"""

from __future__ import annotations

import os
from dataclasses import dataclass

from ..exceptions import LimitError

__all__ = ["Limit", "LIMITS", "limit", "check_limit", "check_array_header", "npy_declared_bytes"]


@dataclass(frozen=True)
class Limit:
    """A size limit: its default, its environment variable and what it counts (for messages)."""

    name: str
    default: int
    what: str

    @property
    def env(self) -> str:
        return f"GRASPKIT_MAX_{self.name.upper()}"


LIMITS: dict[str, Limit] = {lim.name: lim for lim in (
    Limit("yaml_bytes", 10_000_000, "bytes of YAML"),
    Limit("yaml_depth", 64, "levels of YAML nesting"),
    Limit("yaml_nodes", 1_000_000, "YAML nodes (aliases expanded)"),
    Limit("urdf_bytes", 50_000_000, "bytes of URDF"),
    Limit("urdf_joints", 200, "joints"),
    Limit("urdf_links", 400, "links"),
    Limit("array_bytes", 1_000_000_000, "bytes of declared array data"),
    Limit("contacts", 1000, "contacts"),
    Limit("require_chars", 2000, "characters"),
    Limit("require_depth", 50, "levels of nesting"),
)}


def limit(name: str) -> int:
    """The current value of limit ``name``: its environment variable if set (a positive integer,
    ``_`` separators allowed), else the default."""
    lim = LIMITS[name]
    raw = os.environ.get(lim.env)
    if raw is None or not raw.strip():
        return lim.default
    try:
        value = int(raw.strip().replace("_", ""))
    except ValueError:
        raise LimitError(f"must be a positive integer, got {raw[:40]!r}", field=lim.env) from None
    if value < 1:
        raise LimitError(f"must be a positive integer, got {value}", field=lim.env)
    return value


def check_limit(name: str, value: int, *, file=None, field: str | None = None) -> None:
    """Raise :class:`LimitError` (``file: field: N what exceed the limit of L (raise it with ENV=N)``)
    when ``value`` exceeds limit ``name``."""
    cap = limit(name)
    if value > cap:
        lim = LIMITS[name]
        raise LimitError(f"{value} {lim.what} exceed the limit of {cap} (raise it with {lim.env}={value})",
                         file=None if file is None else str(file), field=field)


def npy_declared_bytes(fh) -> tuple[tuple, object, int]:
    """``(shape, dtype, bytes)`` declared by the header of the ``.npy`` stream ``fh`` (positioned at
    its start), read without loading the data (numpy.lib.format)."""
    import numpy as np
    from numpy.lib import format as npf

    import struct

    version = npf.read_magic(fh)
    if version not in ((1, 0), (2, 0), (3, 0)):
        raise ValueError(f"unsupported .npy format version {version}")
    size = fh.read(2 if version == (1, 0) else 4)        # header length, checked before numpy reads it
    if len(size) != (2 if version == (1, 0) else 4):
        raise ValueError("truncated header")
    hlen = struct.unpack("<H" if version == (1, 0) else "<I", size)[0]
    if hlen > 10_000:
        raise ValueError(f"header of {hlen} bytes (at most 10000)")
    header = fh.read(hlen)
    if len(header) != hlen:
        raise ValueError("truncated header")
    import ast

    d = ast.literal_eval(header.decode("latin1" if version != (3, 0) else "utf8"))
    if not isinstance(d, dict) or not {"descr", "fortran_order", "shape"} <= set(d):
        raise ValueError("header is not a .npy header")
    shape = tuple(int(k) for k in d["shape"])
    if any(k < 0 for k in shape):
        raise ValueError(f"negative dimension in shape {shape}")
    dtype = npf.descr_to_dtype(d["descr"])
    n = 1
    for k in shape:
        n *= int(k)
    return tuple(shape), dtype, n * np.dtype(dtype).itemsize


def check_array_header(path, *, field: str | None = None) -> None:
    """Check every array of an ``.npy`` or ``.npz`` file against ``array_bytes`` (and refuse object
    and complex arrays) from the headers alone, before numpy allocates anything."""
    import zipfile

    import numpy as np

    from ..exceptions import ConfigError

    path = os.fspath(path)
    total = 0

    def one(fh, name):
        nonlocal total
        try:
            shape, dtype, nbytes = npy_declared_bytes(fh)
        except (ValueError, OSError, EOFError, SyntaxError, TypeError, MemoryError) as err:
            raise ConfigError(f"not a valid .npy array{f' ({name})' if name else ''}: {str(err)[:120]}",
                              file=path, field=field) from None
        if dtype.hasobject:
            raise ConfigError(f"array {name or ''} holds Python objects; only numeric arrays are read".replace("  ", " "),
                              file=path, field=field)
        if np.issubdtype(dtype, np.complexfloating):
            raise ConfigError(f"array {name or ''} is complex ({dtype}); give real numbers (the imaginary part "
                              "would be lost)".replace("  ", " "), file=path, field=field)
        total += nbytes
        check_limit("array_bytes", total, file=path, field=field)

    if path.lower().endswith(".npz"):
        try:
            with zipfile.ZipFile(path) as z:
                for info in z.infolist():
                    if info.filename.endswith(".npy"):
                        with z.open(info) as fh:
                            one(fh, info.filename[:-4])
        except zipfile.BadZipFile as err:
            raise ConfigError(f"not a valid .npz archive: {err}", file=path, field=field) from None
    else:
        with open(path, "rb") as fh:
            one(fh, None)
