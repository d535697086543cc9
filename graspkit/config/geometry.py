"""The config's collision scene: the hand's collision geometry (URDF + ``link_geometry``), the
object's (``object.shape`` at ``object.pose``), contacts found on the surfaces, and the checks of
given contact points. Used by :func:`graspkit.config.build.build_grasp` and ``graspkit close``.

A contact without ``point`` is found at the config's joints: the nearest point pair of its link's
collision geometry and the object; the point is on the object's surface, the normal the object's
inward normal there (:mod:`graspkit.kinematics.geometry`). Its gap must be within
``gap_tolerance`` (default 1 mm): a larger gap, or a penetration deeper than it, is an error
naming the contact, the link and the gap. A given point farther than the tolerance from its
link's collision surface or from the object's surface is a warning naming both distances.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..exceptions import ConfigError, GraspkitError, UnknownName
from ..kinematics.geometry import HandGeometry, NearestPair, ObjectGeometry, hand_geometry, object_geometry, point_distances
from .schema import shape_fields

__all__ = ["Scene", "build_scene", "distal_links", "found_contact_link_frame", "check_gap", "check_given_point"]


@dataclass
class Scene:
    """Hand and object collision geometry of a config (``obj`` None: the object has no shape)."""

    hand: HandGeometry
    obj: ObjectGeometry | None


def build_scene(cfg, hand, base: Path, file: str | None, *, need_object: bool = False) -> Scene:
    """The collision scene of ``cfg`` with ``hand`` at its reference configuration.

    ``need_object``: raise (naming ``object.shape`` / ``object.pose.position``) when the object
    has no shape or no position, instead of returning ``obj=None``."""
    shapes = {}
    for link, spec in (cfg.link_geometry or {}).items():
        if link not in hand.link_names:
            raise ConfigError(str(UnknownName("link", link, hand.link_names, where=f"of hand {hand.name!r}",
                                              list_max=0)), file=file, field=f"link_geometry.{link}")
        shapes[link] = [shape_fields(s) for s in spec] if isinstance(spec, list) else shape_fields(spec)
    try:
        hg = hand_geometry(hand, shapes, base_dir=base)
    except GraspkitError as err:
        bad = next((ln for ln in shapes if ln in str(err)), None)
        raise ConfigError(str(err), file=file, field=f"link_geometry.{bad}" if bad else "hand") from None
    shape = cfg.object.shape
    if shape is None or shape.type == "none":
        if need_object:
            raise ConfigError("contacts found from geometry need the object's shape (sphere, box, cylinder, capsule "
                              "or mesh)", file=file, field="object.shape")
        return Scene(hg, None)
    pose = cfg.object.pose
    if pose.position is None:
        if need_object:
            raise ConfigError("contacts found from geometry need the object's position", file=file,
                              field="object.pose.position")
        return Scene(hg, None)
    g = np.eye(4)
    R = pose.rotation_matrix()
    if R is not None:
        g[:3, :3] = R
    g[:3, 3] = pose.position
    try:
        obj = object_geometry(shape_fields(shape), g, base_dir=base)
    except GraspkitError as err:
        field = "object.shape.file" if shape.type == "mesh" else "object.shape"
        raise ConfigError(str(err), file=file, field=field) from None
    return Scene(hg, obj)


def distal_links(hgeom: HandGeometry) -> list[str]:
    """Links with collision geometry carried by a joint that no other joint follows (fingertips)."""
    model = hgeom.hand.model
    parents = set(model.parents[1:])
    out = []
    for link in hgeom.by_link:
        fid = hgeom.hand.link_frame_id(link)
        j = model.frames[fid].parentJoint
        if j > 0 and j not in parents:
            out.append(link)
    return out


def found_contact_link_frame(hand, pair: NearestPair) -> tuple[list[float], list[float]]:
    """A found contact's point and normal in its link's frame (at the hand's current ``q``)."""
    g = hand.link_placement(pair.link)
    R, t = g[:3, :3], g[:3, 3]
    return (R.T @ (pair.point - t)).tolist(), (R.T @ pair.normal).tolist()


def check_gap(name: str, pair: NearestPair, tol: float, file, where: str) -> None:
    """ConfigError when a found contact's gap exceeds the tolerance or it penetrates deeper."""
    if pair.gap > tol:
        raise ConfigError(f"contact {name!r} (link {pair.link!r}) does not touch the object: gap {pair.gap * 1e3:.4g} mm "
                          f"> gap_tolerance {tol * 1e3:.4g} mm (move the object, change the joints, or run "
                          "graspkit close)", file=file, field=where)
    if pair.gap < -tol:
        raise ConfigError(f"contact {name!r} (link {pair.link!r}) penetrates the object by {-pair.gap * 1e3:.4g} mm "
                          f"(> gap_tolerance {tol * 1e3:.4g} mm)", file=file, field=where)


def check_given_point(scene: Scene, name: str, link: str, p_world, tol: float) -> str | None:
    """A note when a given contact point is farther than ``tol`` from its link's collision surface
    or from the object's surface (both distances named); None when it is within both (a link
    without collision geometry is not checked)."""
    if scene.obj is None:
        return None
    if scene.hand.by_link.get(link):
        d_link, d_obj = point_distances(scene.hand, link, scene.obj, p_world)
        link_txt = f"{d_link * 1e3:.4g} mm from the collision surface of link {link!r}"
    else:
        d_link, d_obj = 0.0, abs(scene.obj.signed_distance(p_world))
        link_txt = f"on link {link!r} (no collision geometry: not checked; give one in link_geometry.{link})"
    if d_link <= tol and d_obj <= tol:
        return None
    return (f"contact {name!r}: the given point is {link_txt} and {d_obj * 1e3:.4g} mm from the object's surface "
            f"(gap_tolerance {tol * 1e3:.4g} mm); omit point and normal to find them on the surfaces")
