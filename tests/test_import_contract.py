"""The import contract of the package layout (docs/architecture.md, "Import contract").

Every module of ``graspkit/`` is parsed (``ast``, nothing is imported) and every import statement —
at module level and inside functions — is checked against these rules:

1. ``core/`` is numpy/scipy only: it imports no third-party package but numpy and scipy, and of
   graspkit only ``core`` and ``exceptions`` (so neither Pinocchio, config, report, cli nor viz);
2. ``analysis/`` imports neither ``viz``, ``cli``, ``report``, ``api`` nor a renderer (rich, matplotlib);
3. ``kinematics/`` is the only subpackage importing Pinocchio or coal;
4. there are no import cycles between subpackages (top-level modules such as ``api``, ``cli``,
   ``exceptions`` count as one node each);
5. exception classes are defined only in ``exceptions.py``;
5b. the numerics layers never call ``print`` (text comes from report/, viz/, cli.py);
6. nothing under ``graspkit/`` refers to files a user of the package does not have
   (``ARCHITECTURE.md``, ``REFERENCE_NUMBERS.md``, ``../shared``).
"""

from __future__ import annotations

import ast
import sys
from collections import defaultdict
from pathlib import Path

import pytest

PKG = Path(__file__).resolve().parents[1] / "graspkit"
STDLIB = set(sys.stdlib_module_names) | {"__future__"}


def _modules() -> dict[str, Path]:
    out = {}
    for p in sorted(PKG.rglob("*.py")):
        rel = p.relative_to(PKG.parent).with_suffix("")
        if "models" in rel.parts:          # data folders (generate_urdf.py is a script, not part of the API)
            continue
        parts = list(rel.parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = p
    return out


MODULES = _modules()


def _imports(mod: str, path: Path) -> list[tuple[str, int]]:
    """Absolute names of everything ``mod`` imports, with line numbers."""
    is_pkg = path.name == "__init__.py"
    pkg = mod.split(".") if is_pkg else mod.split(".")[:-1]
    out = []
    for n in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(n, ast.Import):
            out += [(a.name, n.lineno) for a in n.names]
        elif isinstance(n, ast.ImportFrom):
            if n.level:
                base = ".".join(pkg[:len(pkg) - (n.level - 1)] + ([n.module] if n.module else []))
            else:
                base = n.module
            for a in n.names:       # `from . import x`: x may be a module
                sub = f"{base}.{a.name}"
                out.append((sub if sub in MODULES else base, n.lineno))
    return out


IMPORTS = {m: _imports(m, p) for m, p in MODULES.items()}


def _layer(mod: str) -> str:
    """The subpackage (or top-level module) of a graspkit module name."""
    parts = mod.split(".")
    return parts[1] if len(parts) > 1 else "__init__"


def _violations(pred) -> list[str]:
    return [f"{MODULES[m].relative_to(PKG.parent)}:{line}: imports {t}"
            for m, imps in IMPORTS.items() for t, line in imps if pred(m, t)]


def test_the_walk_sees_the_layout():
    layers = {_layer(m) for m in MODULES}
    assert {"kinematics", "core", "analysis", "symbolic", "batch", "config", "report", "viz", "cli", "api",
            "exceptions"} <= layers
    assert any(t == "pinocchio" for t, _ in IMPORTS["graspkit.kinematics.hand"])   # the walk finds imports


def test_core_is_numpy_and_scipy_only():
    def bad(m, t):
        if _layer(m) != "core":
            return False
        top = t.split(".")[0]
        if top == "graspkit":
            return _layer(t) not in ("core", "exceptions")
        return top not in STDLIB and top not in ("numpy", "scipy")
    assert not _violations(bad)


def test_analysis_does_not_render_or_drive_the_cli():
    forbidden = {"viz", "cli", "report", "api"}

    def bad(m, t):
        if _layer(m) != "analysis":
            return False
        top = t.split(".")[0]
        return (top == "graspkit" and _layer(t) in forbidden) or top in ("rich", "matplotlib", "meshcat", "typer")
    assert not _violations(bad)


def test_only_kinematics_imports_pinocchio():
    def bad(m, t):
        return t.split(".")[0] in ("pinocchio", "coal", "hppfcl") and _layer(m) != "kinematics"
    assert not _violations(bad)


def _graph() -> dict[str, set[str]]:
    g = defaultdict(set)
    for m, imps in IMPORTS.items():
        for t, _ in imps:
            if t.split(".")[0] == "graspkit" and _layer(t) != _layer(m):
                g[_layer(m)].add(_layer(t))
    return g


def _cycle(g: dict[str, set[str]]) -> list[str] | None:
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(v):
        state[v] = 1
        stack.append(v)
        for w in sorted(g.get(v, ())):
            if state.get(w) == 1:
                return stack[stack.index(w):] + [w]
            if w not in state:
                c = visit(w)
                if c:
                    return c
        state[v] = 2
        stack.pop()
        return None

    for v in sorted(g):
        if v not in state:
            c = visit(v)
            if c:
                return c
    return None


def test_no_import_cycles_between_subpackages():
    c = _cycle(_graph())
    assert c is None, "import cycle: " + " -> ".join(c)


def test_cycle_finder_finds_cycles():
    assert _cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert _cycle({"a": {"b"}, "b": {"c"}}) is None


def _exception_classes() -> list[str]:
    out = []
    for m, p in MODULES.items():
        if m == "graspkit.exceptions":
            continue
        for n in ast.walk(ast.parse(p.read_text(encoding="utf-8"))):
            if isinstance(n, ast.ClassDef):
                names = [b.id if isinstance(b, ast.Name) else b.attr if isinstance(b, ast.Attribute) else ""
                         for b in n.bases]
                if any(b.endswith(("Error", "Exception", "Warning")) for b in names):
                    out.append(f"{p.relative_to(PKG.parent)}:{n.lineno}: class {n.name}")
    return out


def test_exception_classes_live_in_exceptions_py():
    assert not _exception_classes()


@pytest.mark.parametrize("needle", ["ARCHITECTURE.md", "REFERENCE_NUMBERS.md", "../shared", "shared/paper"])
def test_package_cites_only_what_it_ships(needle):
    hits = [str(p.relative_to(PKG.parent)) for p in sorted(PKG.rglob("*")) if p.is_file()
            and p.suffix in (".py", ".md", ".yaml", ".txt") and needle in p.read_text(encoding="utf-8", errors="ignore")]
    assert not hits, f"{needle} cited in {hits}"


def test_curated_top_level():
    """``graspkit.__all__`` names resolve, each to the object of its home module (one source)."""
    import importlib

    import graspkit

    assert {"load", "Linearization", "build_fgm", "find_x", "canonical_form", "grasp_properties", "decompose",
            "sieve", "census", "UnknownName", "__version__",
            # the new commands' functions (issue #12): forces, quality, close, models, modes
            "forces", "quality", "close_config", "models_table", "named_modes"} <= set(graspkit.__all__)
    assert all(f"``{n}``" in graspkit.__doc__ for n in graspkit._LAZY), "the docstring table lists every name"
    for name in graspkit.__all__:
        obj = getattr(graspkit, name)
        mod = graspkit._LAZY.get(name)
        if mod is not None:
            mod, _, attr = mod.partition(":")
            assert obj is getattr(importlib.import_module(f"graspkit.{mod}"), attr or name)
    import graspkit.grasp_forces                          # a module of the same name as a function must not shadow it
    assert graspkit.forces is graspkit.grasp_forces.grasp_forces and callable(graspkit.quality)
    with pytest.raises(AttributeError):
        graspkit.no_such_name   # noqa: B018
    assert (PKG / "py.typed").is_file()


def test_numerics_do_not_print():
    """Layers below the front end return values; only report/, viz/ and cli.py write text."""
    quiet = {"core", "analysis", "kinematics", "symbolic", "batch", "config", "api", "exceptions"}
    hits = []
    for m, p in MODULES.items():
        if _layer(m) not in quiet:
            continue
        for n in ast.walk(ast.parse(p.read_text(encoding="utf-8"))):
            if isinstance(n, ast.Call) and isinstance(n.func, ast.Name) and n.func.id == "print":
                hits.append(f"{p.relative_to(PKG.parent)}:{n.lineno}")
    assert not hits, hits


#: what ``graspkit validate`` never imports (issue #14: a CLI that starts at once); rich only for
#: help and usage errors, numpy.random not at all
NOT_FOR_VALIDATE = ("scipy", "sympy", "meshcat", "dask", "distributed", "matplotlib", "trimesh", "rich",
                    "numpy.random",
                    # graspkit's own modules that validate does not run (the solvers: graspkit.api imports
                    # them where it solves), nor the analysis, report renderers, batch, viz and symbolic layers
                    "graspkit.core.solve", "graspkit.core.closed_form", "graspkit.analysis", "graspkit.batch",
                    "graspkit.viz", "graspkit.symbolic", "graspkit.grasp_forces", "graspkit.report.modes",
                    "graspkit.report.forces", "graspkit.report.taxonomy", "graspkit.report.symbolic")


def _modules_after(argv: list[str]) -> tuple[int, set[str]]:
    """Exit status and ``sys.modules`` of a fresh ``python -m graspkit ARGV`` (run in a subprocess)."""
    import json
    import os
    import subprocess

    # the modules are reported by an exit function: the program ends with os._exit after them
    code = ("import atexit, json, runpy, sys\n"
            "atexit.register(lambda: sys.stderr.write('\\nMODULES ' + json.dumps(sorted(sys.modules)) + '\\n'))\n"
            f"sys.argv = ['graspkit', *{argv!r}]\n"
            "runpy.run_module('graspkit', run_name='__main__', alter_sys=True)\n")
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(PKG.parent), os.environ.get("PYTHONPATH", "")]))
    res = subprocess.run([sys.executable, "-c", code], cwd=PKG.parent, env=env, capture_output=True, text=True,
                         timeout=120)
    mods = json.loads(res.stderr.rsplit("MODULES ", 1)[1])
    return res.returncode, set(mods)


def _heavy(mods: set[str]) -> list[str]:
    return sorted(m for m in mods if any(m == n or m.startswith(n + ".") for n in NOT_FOR_VALIDATE))


@pytest.mark.parametrize("config", ["configs/allegro_tripod.yaml", "configs/human_syngrasp_example.yaml"])
def test_validate_imports_no_heavy_package(config):
    rc, mods = _modules_after(["validate", config])
    assert rc == 0
    assert {"numpy", "pinocchio", "pydantic", "yaml", "typer", "graspkit.config.schema"} <= mods   # the walk sees them
    assert not _heavy(mods), _heavy(mods)


def test_a_usage_error_still_gets_the_one_line_formatter():
    rc, mods = _modules_after(["validate", "configs/allegro_tripod.yaml", "--no-such-option"])
    assert rc == 2 and "typer.rich_utils" in mods          # rich only on this error path
