"""Data shipped inside the package: hand models and grasp configurations (found with importlib.resources).

* ``graspkit/models/<name>/hand.urdf`` (+ data: the Santello synergies and SynGrasp's paradigmatic
  hand for ``human_paradigmatic``; see ``graspkit/models/README.md``) — a config or
  :meth:`graspkit.kinematics.hand.Hand.load` names them by ``<name>``;
* ``graspkit/configs/<name>.yaml`` — the bundled grasp configurations (in a checkout a link to the
  repository's ``configs/``, copied into wheels); ``graspkit analyze <name>`` runs one of them
  from any directory.
"""

from __future__ import annotations

from importlib.resources import files
from pathlib import Path

__all__ = ["models_dir", "bundled_models", "configs_dir", "bundled_configs"]


def models_dir() -> Path:
    """The folder of the bundled hand models (``graspkit/models``)."""
    return Path(str(files(__name__)))


def bundled_models() -> dict[str, Path]:
    """Model names -> ``hand.urdf`` of every bundled model (``paper_precision``, ``human_paradigmatic``, ...)."""
    return {f.parent.name: f for f in sorted(models_dir().glob("*/hand.urdf"))}


def configs_dir() -> Path:
    """The folder of the bundled grasp configurations (``graspkit/configs``)."""
    return Path(str(files("graspkit"))) / "configs"


def bundled_configs() -> dict[str, Path]:
    """Config names (file stems) -> paths of the bundled grasp configurations."""
    d = configs_dir()
    return {f.stem: f for f in sorted(d.glob("*.yaml"))} if d.is_dir() else {}
