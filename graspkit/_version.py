"""The installed version of graspkit (one source for the package, the CLI and the JSON report)."""

from __future__ import annotations

try:
    from importlib.metadata import PackageNotFoundError, version as _version

    __version__ = _version("graspkit")
except PackageNotFoundError:  # pragma: no cover (running from a source tree without install)
    __version__ = "0.1.0"
