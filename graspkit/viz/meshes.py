"""Which mesh files a scene may embed (``graspkit view``, ``view --html``).

A URDF's mesh ``filename`` can point anywhere: an absolute path, ``../../``, a ``file://`` URI, or a
symbolic link; the bytes of an embedded mesh end up in the HTML page (and in the browser). A mesh
is embedded only when

* its file, **symbolic links resolved**, lies under the URDF's folder or under one of the package
  directories the URDF's ``package://`` URIs are resolved against (:func:`allowed_roots`), and
* it **parses as a mesh of its extension** (:func:`mesh_problem`): binary STL whose size matches
  its triangle count, or ASCII STL with facets; OBJ whose every line is an OBJ statement and that
  has vertices; COLLADA (``.dae``) XML with a ``<COLLADA>`` root; other formats when trimesh loads
  triangles from them.

Anything else is skipped and the scene's warnings say which file and why.
"""

from __future__ import annotations

import os
import re
import struct
from pathlib import Path

__all__ = ["allowed_roots", "mesh_problem", "MAX_MESH_BYTES"]

#: Largest mesh file embedded (bytes).
MAX_MESH_BYTES = 200_000_000

_OBJ_STATEMENTS = {"v", "vt", "vn", "vp", "f", "l", "p", "o", "g", "s", "mtllib", "usemtl", "cstype", "deg", "curv",
                   "curv2", "surf", "parm", "trim", "hole", "scrv", "sp", "end", "con", "mg", "bevel", "c_interp",
                   "d_interp", "lod", "shadow_obj", "trace_obj", "ctech", "stech", "bmat", "step", "call", "csh"}


def allowed_roots(urdf_path, package_dirs=()) -> list[Path]:
    """The folders meshes may come from: the URDF's folder and the package directories (resolved)."""
    roots = [Path(os.path.realpath(Path(urdf_path).parent))]
    for d in package_dirs:
        r = Path(os.path.realpath(d))
        if r.is_dir() and r not in roots:
            roots.append(r)
    return roots


def _under(p: Path, roots) -> bool:
    return any(p == r or r in p.parents for r in roots)


def _stl_problem(path: Path, size: int) -> str | None:
    with open(path, "rb") as fh:
        head = fh.read(84)
        if len(head) >= 84:
            n = struct.unpack("<I", head[80:84])[0]
            if size == 84 + 50 * n and n > 0:
                return None
        fh.seek(0)
        text = fh.read(4096).decode("ascii", "replace").lstrip().lower()
    if text.startswith("solid") and "facet" in text:
        return None
    return "not an STL mesh (neither binary with a matching triangle count nor ASCII with facets)"


def _obj_problem(path: Path) -> str | None:
    vertices = 0
    with open(path, "rb") as fh:
        for k, raw in enumerate(fh):
            line = raw.decode("utf-8", "replace").strip()
            if not line or line.startswith("#"):
                continue
            word = line.split(None, 1)[0]
            if word not in _OBJ_STATEMENTS:
                return f"not an OBJ mesh (line {k + 1} is no OBJ statement)"
            if word == "v":
                vertices += 1
    return None if vertices else "not an OBJ mesh (no vertices)"


def _dae_problem(path: Path) -> str | None:
    import xml.etree.ElementTree as ET

    try:
        root = ET.parse(path).getroot()
    except ET.ParseError:
        return "not a COLLADA mesh (not XML)"
    return None if re.sub(r"^\{.*\}", "", root.tag) == "COLLADA" else "not a COLLADA mesh (no <COLLADA> root)"


def _other_problem(path: Path) -> str | None:
    try:
        import trimesh

        m = trimesh.load(str(path), force="mesh")
        return None if len(getattr(m, "faces", ())) else "no triangles"
    except Exception:  # noqa: BLE001 (trimesh raises many kinds)
        return f"not a {path.suffix or 'mesh'} mesh trimesh can read"


def mesh_problem(path, roots) -> str | None:
    """Why the mesh file ``path`` may not be embedded, or None when it may (module docstring)."""
    real = Path(os.path.realpath(path))
    if not _under(real, roots):
        shown = f"{path} -> {real}" if Path(path).is_symlink() else str(real)
        return f"{shown} is outside the URDF's folder and package directories"
    try:
        size = real.stat().st_size
    except OSError as err:
        return f"cannot read ({err.strerror})"
    if not real.is_file():
        return "not a regular file"
    if size > MAX_MESH_BYTES:
        return f"larger than {MAX_MESH_BYTES} bytes"
    suf = real.suffix.lower() if real.suffix else Path(path).suffix.lower()
    try:
        if suf == ".stl":
            return _stl_problem(real, size)
        if suf == ".obj":
            return _obj_problem(real)
        if suf == ".dae":
            return _dae_problem(real)
        return _other_problem(real)
    except OSError as err:
        return f"cannot read ({err.strerror})"
