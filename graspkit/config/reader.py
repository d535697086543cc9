"""Reading of configuration files: the bounded, safe YAML reader of :mod:`graspkit.io.yaml_reader`
(no Python tags, duplicate keys rejected, size / depth / alias limits, YAML 1.2 numbers), errors as
:class:`graspkit.exceptions.ConfigError` (``file: field: problem``).
"""

from __future__ import annotations

import os
from pathlib import Path

from ..exceptions import ConfigError
from ..io.yaml_reader import load_yaml

__all__ = ["read_yaml", "config_path"]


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
    """Read a YAML mapping (:func:`graspkit.io.yaml_reader.load_yaml`: safe, size/depth/alias limits,
    YAML 1.2 numbers, duplicate keys refused); ConfigError with line/column on syntax errors."""
    data = load_yaml(path)
    if data is None:
        raise ConfigError("the file is empty (expected a mapping with at least 'hand' and 'contacts')", file=str(path))
    if not isinstance(data, dict):
        raise ConfigError(f"the top level must be a mapping of keys (hand, contacts, ...), got a {type(data).__name__}",
                          file=str(path))
    return data
