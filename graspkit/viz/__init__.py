"""Visualisation: the MeshCat scene of a grasp and its modes, and matplotlib figures of planar grasps.

* :class:`GraspScene` (``scene.py``): hand URDF visuals, object, contact frames, preload arrows and
  one ``modes/<name>`` group per mode, animated; ``.vis``, ``.paths``, ``.show_mode(name)``,
  ``.save_html(file)``, ``.close()``.
* :func:`plot_grasp` (``planar.py``): Figure 4 / 6 style panels of a planar grasp.
* :func:`cli_view`, :func:`cli_plot`: the ``graspkit view`` and ``graspkit plot`` commands.
"""

from __future__ import annotations

from pathlib import Path

from .animate import Mode, compute_modes
from .planar import plot_grasp
from .scene import GraspScene, ViewerServer, scene_paths_in_html

__all__ = ["GraspScene", "ViewerServer", "Mode", "compute_modes", "plot_grasp", "cli_view", "cli_plot",
           "scene_paths_in_html"]


#: actuation models whose modes ``--mode <model>:<mode>`` adds to the scene (next to the config's own)
EXTRA_MODELS = ("elastic", "rigid")


def _load(config):
    from ..api import load

    return load(config)


def cli_view(config, mode: str | None = None, scale: float = 1.0, port: int | None = None, html=None,
             *, wait: bool = True) -> GraspScene:
    """``graspkit view``: serve the scene on 127.0.0.1 and print its URL (blocks until Ctrl-C when
    ``wait``), or with ``html`` write a static page that renders offline and return.

    ``mode``: a mode name, kind or ``kind:k`` of the config's actuation model; ``elastic:<mode>``
    (or ``rigid:<mode>``, or just ``elastic``) adds that model's modes to the scene (named
    ``elastic_<mode>``) and shows the one asked for, e.g. the fully actuated kinematic
    displacements next to a synergy model's."""
    from .animate import resolve_mode

    problem = _load(config)
    extra = ()
    head = (mode or "").replace("-", "_").split(":")[0].split("_")[0]
    if head in EXTRA_MODELS and head != problem.config.actuation:
        extra = (head,)          # e.g. --mode elastic:kinematic: the fully actuated modes as well
    scene = GraspScene(problem, port=port, scale=scale, extra_models=extra)
    try:
        name = resolve_mode(scene.modes, mode)
    except KeyError as err:
        scene.close()
        from ..exceptions import ConfigError

        raise ConfigError(str(err).strip("'\""), field="--mode") from None
    scene.show_mode(name)
    modes = ", ".join(scene.modes) or "(none)"
    for w in scene.warnings:
        print(f"warning: {w}")
    shown = name or "all, in sequence"
    if html is not None:
        out = scene.save_html(html)
        scene.close()
        print(f"wrote {out} (mode: {shown}; modes: {modes})")
    else:
        print(f"MeshCat viewer: {scene.url}")
        print(f"mode: {shown}; modes: {modes} (toggle /meshcat/modes/<name> in the scene tree)")
    print(scene.legend)
    print(scene.modes_legend(name))
    if html is None and wait:
        import time

        try:
            while scene.server.running:
                time.sleep(0.5)
        except KeyboardInterrupt:
            pass
        finally:
            scene.close()
    return scene


def cli_plot(config, out) -> "object":
    """``graspkit plot``: Figure 4 / 6 style panels of a planar grasp to ``out`` (PNG)."""
    problem = _load(config)
    if not problem.linearization.planar:
        from ..exceptions import ConfigError

        raise ConfigError("graspkit plot draws planar grasps (plane: xy); use graspkit view for this grasp",
                          file=str(config))
    fig = plot_grasp(problem, out=Path(out))
    print(f"wrote {out} ({len(fig.graspkit_modes)} panels: {', '.join(fig.graspkit_modes)})")
    return fig
