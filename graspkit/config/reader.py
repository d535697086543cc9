"""Safe YAML reading of configuration files: no Python tags, duplicate keys rejected, errors as
:class:`graspkit.exceptions.ConfigError` (``file: field: problem``).
"""

from __future__ import annotations

import os
from pathlib import Path

import yaml

from ..exceptions import ConfigError

__all__ = ["read_yaml", "config_path"]

# ------------------------------------------------------------------------------------------------
# YAML reading
def _duplicate_key(node) -> tuple | None:
    """First duplicate mapping key in a composed YAML node tree: ``(key, mark)`` or None.

    Works on ``yaml.compose`` nodes (no object is constructed), so it adds no unsafe parsing."""
    stack = [node]
    while stack:
        n = stack.pop()
        if isinstance(n, yaml.MappingNode):
            seen = set()
            for k, v in n.value:
                key = (k.tag, k.value) if isinstance(k, yaml.ScalarNode) else None
                if key is not None:
                    if key in seen:
                        return k.value, k.start_mark
                    seen.add(key)
                stack.append(v)
        elif isinstance(n, yaml.SequenceNode):
            stack.extend(n.value)
    return None


def config_path(path: str | os.PathLike) -> Path:
    """The file of a configuration argument: ``path`` itself when it exists or looks like a path,
    else the bundled configuration of that name (``graspkit analyze human_tripod`` from any folder,
    see :func:`graspkit.models.bundled_configs`)."""
    p = Path(path)
    s = str(path)
    if p.exists() or p.suffix or "/" in s or os.sep in s:
        return p
    from ..models import bundled_configs

    return bundled_configs().get(s, p)


def read_yaml(path: str | os.PathLike) -> dict:
    """Read a YAML mapping with a safe loader; ConfigError with line/column on syntax errors."""
    p = Path(path)
    if not p.is_file():
        raise ConfigError("file not found" if not p.exists() else "not a file", file=str(path))
    try:
        text = p.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as err:
        raise ConfigError(f"cannot read: {err}", file=str(path)) from None
    loader = yaml.SafeLoader(text)               # the only parser of config files: no Python tags
    try:
        node = loader.get_single_node()          # parsed once: the node tree for the duplicate check,
        data = None if node is None else loader.construct_document(node)   # then the objects
        dup = _duplicate_key(node) if isinstance(data, dict) else None
    except yaml.MarkedYAMLError as err:
        mark = err.problem_mark or err.context_mark
        where = f"line {mark.line + 1}, column {mark.column + 1}" if mark is not None else "YAML"
        problem = " ".join(str(x) for x in (err.context, err.problem) if x)
        if "could not determine a constructor" in problem:
            problem += " (only plain YAML is accepted: no !!python tags)"
        raise ConfigError(f"YAML syntax error: {problem}", file=str(path), field=where) from None
    except yaml.YAMLError as err:
        raise ConfigError(f"YAML error: {err}", file=str(path)) from None
    finally:
        loader.dispose()
    if dup is not None:
        key, mark = dup
        raise ConfigError(f"YAML error: duplicate key {key!r} (a later value would silently replace the first)",
                          file=str(path), field=f"line {mark.line + 1}, column {mark.column + 1}")
    if data is None:
        raise ConfigError("the file is empty (expected a mapping with at least 'hand' and 'contacts')", file=str(path))
    if not isinstance(data, dict):
        raise ConfigError(f"the top level must be a mapping of keys (hand, contacts, ...), got a {type(data).__name__}",
                          file=str(path))
    return data


