"""graspkit: quasi-static grasp analysis for synergistic underactuated robotic hands.

Fundamental Grasp Matrix, GEROME-B, grasp properties and task subspaces (Gabiccini, Farnioli,
Bicchi). Start with :func:`load`::

    import graspkit
    g = graspkit.load("configs/paper_precision_synergy.yaml")
    print(g.analyze())
    g.respond(sigma_r=[1.0])["f"]
"""

from __future__ import annotations

try:
    from importlib.metadata import PackageNotFoundError, version as _version

    __version__ = _version("graspkit")
except PackageNotFoundError:  # pragma: no cover (running from a source tree without install)
    __version__ = "0.1.0"

from .exceptions import ConfigError, GraspkitError

__all__ = ["load", "__version__", "GraspkitError", "ConfigError"]


def load(path):
    """Read a YAML grasp configuration -> :class:`graspkit.api.GraspProblem` (``.analyze()``,
    ``.respond(**inputs)``, ``.linearization``, ``.system(model=None)``, ``.grasp``)."""
    from .api import load as _load

    return _load(path)
