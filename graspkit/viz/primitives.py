"""MeshCat drawing primitives: arrows (cylinder shaft + cone head), screw axes, frames, labels.

MeshCat 0.3.2 has no arrow primitive. An arrow is a scene path ``P`` with two children:

* ``P/shaft``: a unit-height cylinder (MeshCat cylinders run along their local y axis),
  translated to half its length and scaled to the shaft length;
* ``P/head``: a cone (cylinder with ``radiusTop = 0``) of fixed size, translated to the tip and
  scaled down for arrows shorter than twice the head.

``P`` carries the pose: origin at the arrow's tail, local y axis along the arrow. Changing the
length only rescales/moves the children, so an animation can make an arrow grow and shrink with
position / quaternion / scale tracks (MeshCat animations have no matrix tracks).

Sizes are in scene units (m); callers pick a force scale (m per N) and print it as the legend.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import meshcat.geometry as mg

__all__ = ["ArrowStyle", "rotation_y_to", "arrow_pose", "arrow_parts", "draw_arrow", "animate_arrow",
           "draw_screw", "screw_of_twist", "clip_line_to_sphere", "draw_triad", "text_label", "color_hex", "TINY"]

TINY = 1e-6          # scale used for "invisible" (zero-length) parts; three.js dislikes exact zeros


def color_hex(c) -> int:
    """``0xRRGGBB`` from an int or an (r, g, b[, a]) tuple in [0, 1] (components clipped to it)."""
    if isinstance(c, int):
        return c
    r, g, b = (int(round(255 * min(max(float(x), 0.0), 1.0))) for x in tuple(c)[:3])
    return (r << 16) | (g << 8) | b


@dataclass(frozen=True)
class ArrowStyle:
    """Look of an arrow: shaft radius, head length and radius (m), colour, opacity."""

    radius: float = 0.005
    head_length: float = 0.02
    head_radius: float = 0.011
    color: int = 0xE07020
    opacity: float = 1.0

    @staticmethod
    def for_size(L: float, color: int = 0xE07020, weight: float = 1.0) -> "ArrowStyle":
        """Proportions for a scene of characteristic size ``L``."""
        r = 0.012 * L * weight
        return ArrowStyle(radius=r, head_length=5 * r, head_radius=2.3 * r, color=color)


def rotation_y_to(d) -> np.ndarray:
    """A rotation whose y axis is the unit vector along ``d`` (identity for d = 0)."""
    d = np.asarray(d, dtype=float)
    n = np.linalg.norm(d)
    if n < 1e-15:
        return np.eye(3)
    y = d / n
    a = np.array([1.0, 0.0, 0.0]) if abs(y[0]) < 0.9 else np.array([0.0, 0.0, 1.0])
    x = np.cross(y, a)
    x /= np.linalg.norm(x)
    z = np.cross(x, y)
    return np.column_stack([x, y, z])


def _scaled_pose(R=None, p=None, s=None) -> np.ndarray:
    T = np.eye(4)
    if R is not None:
        T[:3, :3] = R
    if s is not None:
        T[:3, :3] = T[:3, :3] @ np.diag(s)
    if p is not None:
        T[:3, 3] = p
    return T


def arrow_pose(origin, vec) -> np.ndarray:
    """Pose (4x4, no scale) of an arrow path: origin at the tail, y axis along ``vec``."""
    return _scaled_pose(rotation_y_to(vec), np.asarray(origin, dtype=float))


def arrow_parts(length: float, style: ArrowStyle):
    """``(shaft_pos, shaft_scale, head_pos, head_scale)`` of an arrow of ``length`` (m) in its frame."""
    L = max(float(length), 0.0)
    h = min(style.head_length, 0.5 * L) if L > 0 else 0.0
    k = max(h / style.head_length, TINY)
    ls = max(L - h, TINY)
    return [0.0, ls / 2, 0.0], [1.0, ls, 1.0], [0.0, ls + h / 2, 0.0], [k, k, k]


def draw_arrow(vis, origin, vec, style: ArrowStyle) -> None:
    """Create (or replace) an arrow at ``vis`` from ``origin`` along ``vec`` (length = |vec|)."""
    mat = mg.MeshLambertMaterial(color=style.color, opacity=style.opacity, transparent=style.opacity < 1)
    vis["shaft"].set_object(mg.Cylinder(1.0, style.radius), mat)
    vis["head"].set_object(mg.Cylinder(style.head_length, radiusTop=0.0, radiusBottom=style.head_radius), mat)
    set_arrow(vis, origin, vec, style)


def set_arrow(vis, origin, vec, style: ArrowStyle) -> None:
    """Move / resize an existing arrow (static transforms)."""
    vec = np.asarray(vec, dtype=float)
    vis.set_transform(arrow_pose(origin, vec))
    sp, ss, hp, hs = arrow_parts(np.linalg.norm(vec), style)
    vis["shaft"].set_transform(_scaled_pose(p=sp, s=ss))
    vis["head"].set_transform(_scaled_pose(p=hp, s=hs))


def animate_arrow(frame, origin, vec, style: ArrowStyle) -> None:
    """Key-frame an arrow in a MeshCat animation frame (``anim.at_frame(vis_path, i)``)."""
    vec = np.asarray(vec, dtype=float)
    frame.set_transform(arrow_pose(origin, vec))
    sp, ss, hp, hs = arrow_parts(np.linalg.norm(vec), style)
    frame["shaft"].set_transform(_scaled_pose(p=sp))
    frame["shaft"].set_property("scale", "vector3", ss)
    frame["head"].set_transform(_scaled_pose(p=hp))
    frame["head"].set_property("scale", "vector3", hs)


# ----------------------------------------------------------------------------------------------
def screw_of_twist(v, w, p_ref, *, eps: float = 1e-12):
    """Screw of the twist ``(v, w)`` given at point ``p_ref`` (v = velocity of that point).

    Returns ``(point_on_axis, direction, pitch, magnitude, kind)``: for ``|w| > eps`` the axis
    through ``p_ref + w x v / |w|^2`` along ``w``, pitch ``w.v / |w|^2``, magnitude ``|w|`` and kind
    ``"rotation"``; otherwise a pure translation along ``v`` through ``p_ref`` (pitch inf,
    magnitude ``|v|``, kind ``"translation"``).
    """
    v, w, p = (np.asarray(a, dtype=float) for a in (v, w, p_ref))
    nw = np.linalg.norm(w)
    if nw > eps:
        return p + np.cross(w, v) / nw ** 2, w / nw, float(w @ v) / nw ** 2, nw, "rotation"
    nv = np.linalg.norm(v)
    return p, (v / nv if nv > 0 else np.array([0.0, 0.0, 1.0])), np.inf, nv, "translation"


def clip_line_to_sphere(point, d, center, radius):
    """The segment ``(start, end)`` of the line ``point + t d`` (``d`` unit) inside the sphere
    ``|x - center| <= radius``, or None when the line misses it."""
    point, d, c = (np.asarray(a, dtype=float) for a in (point, d, center))
    t0 = float((c - point) @ d)
    closest = point + t0 * d
    gap = float(np.linalg.norm(c - closest))
    if gap >= radius:
        return None
    h = float(np.sqrt(radius ** 2 - gap ** 2))
    return closest - h * d, closest + h * d


def draw_screw(vis, v, w, p_ref, *, L: float, color: int = 0x202020, translation_color: int | None = None,
               clip_center=None, clip_radius: float | None = None):
    """Draw the object twist ``(v, w)`` at ``p_ref``: the screw axis (thin arrow along ``w``:
    right-hand rotation sense, with a dot at the point of the axis nearest ``p_ref``) and the
    velocity of ``p_ref`` (arrow, ``0.5 L`` long for a pure translation). The axis is the part of
    the line inside the sphere ``clip_center``, ``clip_radius`` (default: ``p_ref``, ``L / 2``); a
    line that misses it is not drawn. Returns the screw tuple of :func:`screw_of_twist` and whether
    the axis was drawn."""
    scr = screw_of_twist(v, w, p_ref)
    point, d, pitch, mag, kind = scr
    st = ArrowStyle.for_size(L, color, weight=0.35)
    drawn = False
    if kind == "rotation":
        c = np.asarray(p_ref if clip_center is None else clip_center, dtype=float)
        seg = clip_line_to_sphere(point, d, c, 0.5 * L if clip_radius is None else clip_radius)
        if seg is not None:
            a, b = seg
            draw_arrow(vis["axis"], a, b - a, st)
            mat = mg.MeshLambertMaterial(color=color)
            vis["axis_point"].set_object(mg.Sphere(2.5 * st.radius), mat)
            vis["axis_point"].set_transform(_scaled_pose(p=point + float((c - point) @ d) * d))
            drawn = True
    vn = np.linalg.norm(v)
    if vn > 1e-12:
        draw_arrow(vis["velocity"], p_ref, 0.5 * L * np.asarray(v) / max(vn, np.linalg.norm(w) * L, 1e-300),
                   ArrowStyle.for_size(L, translation_color or color, weight=0.5))
    return scr, drawn


def draw_triad(vis, T, size: float, radius: float | None = None) -> None:
    """A coordinate frame: red/green/blue cylinders along x/y/z of pose ``T``."""
    r = radius or 0.06 * size
    for name, axis, col in (("x", 0, 0xE03030), ("y", 1, 0x30B030), ("z", 2, 0x3050E0)):
        R = rotation_y_to(np.eye(3)[axis])
        vis[name].set_object(mg.Cylinder(size, r), mg.MeshLambertMaterial(color=col))
        vis[name].set_transform(_scaled_pose(R, R[:, 1] * size / 2))
    vis.set_transform(np.asarray(T, dtype=float))


def text_label(vis, text: str, *, position, height: float, color=(0, 0, 0), R=None) -> None:
    """A flat text label: PNG texture on a thin box whose local x runs along the text, y up the
    text, and +z toward the reader; ``R`` (3x3, columns x, y, z in the parent frame) orients it
    (default: facing +z). ``position`` is the left end of the label's middle line.

    MeshCat 0.3.2 has no text geometry; PIL renders the text into an image. The box's -z face
    shows the texture mirrored, so ``R`` must turn +z toward the camera (GraspScene uses the
    default camera's screen axes); read from behind, the label is mirrored.
    """
    import io

    from PIL import Image, ImageDraw, ImageFont

    font = ImageFont.load_default()
    lines = text.splitlines() or [""]
    probe = ImageDraw.Draw(Image.new("RGB", (1, 1)))
    wpx = max(int(probe.textlength(ln, font=font)) for ln in lines) + 8
    hpx = 14 * len(lines) + 6
    sc = 4
    img = Image.new("RGB", (wpx, hpx), (255, 255, 255))
    dr = ImageDraw.Draw(img)
    for i, ln in enumerate(lines):
        dr.text((4, 3 + 14 * i), ln, fill=tuple(int(255 * c) for c in color), font=font)
    img = img.resize((wpx * sc, hpx * sc), Image.NEAREST)
    buf = io.BytesIO()
    img.save(buf, format="PNG")
    w = height * wpx / hpx
    tex = mg.ImageTexture(image=mg.PngImage(buf.getvalue()))
    vis.set_object(mg.Box([w, height, 1e-4]), mg.MeshBasicMaterial(map=tex))
    R = np.eye(3) if R is None else np.asarray(R, dtype=float)
    vis.set_transform(_scaled_pose(R, np.asarray(position, dtype=float) + R[:, 0] * (w / 2)))
