"""Friction overlay of the MeshCat scene: cones at the contacts coloured by margin, forces as arrows.

:func:`draw_friction` adds, to a :class:`~graspkit.viz.scene.GraspScene`, one group per contact:

* ``friction/cones/<name>``: the friction cone ``‖f_t‖ ≤ μ f_n`` (half-angle atan μ) with its apex at
  the contact point, opening along the inward normal, semi-transparent, coloured by the margin
  of the displayed forces (green: inside with margin; yellow: near the boundary; red: outside);
* ``friction/forces/<name>``: the optimal contact forces of ``graspkit forces`` (the command that
  maximises the smallest margin), at the scene's preload arrow scale (m per N).

The forces come from the JSON dictionary of :class:`graspkit.grasp_forces.ForcesReport` (``optimal``
when it is solved, else ``at_command``).
"""

from __future__ import annotations

import numpy as np
import meshcat.geometry as mg

from ..kinematics.contacts import normal_world
from .animate import contact_forces_world
from .primitives import ArrowStyle, _scaled_pose, draw_arrow, rotation_y_to

FORCE_COLOR = 0x2050D0
CONE_FRACTION = 0.25     # cone height: this fraction of the object size


def margin_color(margin: float | None, scale: float) -> int:
    """Green (margin ≥ scale) through yellow (0) to red (≤ −scale); grey for bilateral contacts."""
    if margin is None:
        return 0x909090
    t = max(-1.0, min(1.0, margin / scale)) if scale > 0 else (1.0 if margin > 0 else -1.0)
    if t >= 0:
        r, g = int(230 * (1 - t)), 200
    else:
        r, g = 220, int(200 * (1 + t))
    return (r << 16) | (g << 8) | 40


def draw_friction(scene, report: dict) -> dict:
    """Draw the cones and the optimal forces of ``report`` (``ForcesReport.to_dict()``) in ``scene``;
    returns ``{"forces": "optimal" | "at_command", "paths": [...]}``."""
    lin, vis = scene.lin, scene.vis
    opt = report["optimal"]
    which = "optimal" if opt.get("contacts") else "at_command"
    contacts = opt["contacts"] if which == "optimal" else report["at_command"]["contacts"]
    f = np.concatenate([np.asarray(c["f"], dtype=float) for c in contacts])
    F = contact_forces_world(lin, f)
    D = getattr(scene, "object_size", None) or scene.L
    h = CONE_FRACTION * D
    Rs, P = lin.reference.contact_rotations_world, np.asarray(lin.reference.contact_positions_world)
    scale = max((abs(c["f_n"]) * k["mu"] for c, k in zip(contacts, report["contacts"])), default=1.0) or 1.0
    style = ArrowStyle.for_size(min(scene.L, 2.5 * D), FORCE_COLOR)
    paths = []
    for c, k, R, p, Fi in zip(contacts, report["contacts"], Rs, P, F):
        n = normal_world(R, np.asarray(k["normal"], dtype=float), k["model"].startswith("planar"))
        name = c["name"].replace("/", "_")
        pc = f"friction/cones/{name}"
        if not k["bilateral"]:
            mat = mg.MeshLambertMaterial(color=margin_color(c["margin"], 0.5 * scale), opacity=0.35, transparent=True)
            vis[pc].set_object(mg.Cylinder(h, radiusTop=k["mu"] * h, radiusBottom=0.0), mat)
            vis[pc].set_transform(_scaled_pose(rotation_y_to(n), p + 0.5 * h * n))
            paths.append(pc)
        pf = f"friction/forces/{name}"
        draw_arrow(vis[pf], p, scene.force_scale * Fi, style)
        paths.append(pf)
    return {"forces": which, "paths": paths}


def friction_legend(report: dict, scene) -> str:
    """One line: what the cones and the blue arrows mean."""
    opt = report["optimal"]
    what = (f"optimal command {report['command']} = {opt['sigma_r']} (smallest margin {opt['margin']:.3g} N)"
            if opt.get("contacts") else f"the preload (optimal: {opt['status']})")
    return (f"friction cones (half-angle atan mu) coloured by margin (green inside, red outside); blue arrows: "
            f"forces at {what}, 1 m = {1 / scene.force_scale:.3g} N")


__all__ = ["draw_friction", "friction_legend", "margin_color"]
