"""Visualisation: the MeshCat scene of a grasp and its modes, and matplotlib figures of planar grasps.

* :class:`GraspScene` (``scene.py``): hand URDF visuals, object, contact frames, preload arrows and
  one ``modes/<name>`` group per mode, animated; ``.vis``, ``.paths``, ``.show_mode(name)``,
  ``.save_html(file)``, ``.close()``.
* :func:`plot_grasp` (``planar.py``): Figure 4 / 6 style panels of a planar grasp.
"""

from __future__ import annotations

from .animate import Mode, compute_modes
from .planar import plot_grasp
from .scene import GraspScene, ViewerServer, scene_paths_in_html

__all__ = ["GraspScene", "ViewerServer", "Mode", "compute_modes", "plot_grasp", "scene_paths_in_html"]
