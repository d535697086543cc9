"""Figures of planar grasps in the style of the paper's Figures 4 and 6 (matplotlib, Agg).

One panel per mode of the grasp's actuation model (the config's, or ``model``): the kinematic
grasp displacements (reference hand and object in light grey, displaced ones in colour, the
object displacement as a blue arrow or arc), the pure and spurious squeezes (the δf arrows in
violet, a pure squeeze's pair labelled ``s_k`` / ``-s_k``) and, with synergies, the Find-X
responses to a unit synergy reference. Every panel shows the hand (links as segments, joints as
circles, the palm as a bar), the object (circle or square, from the config's shape) and the
preload arrows (orange). The modes are the named bases of :mod:`graspkit.analysis.modes` (the same
as ``graspkit modes`` and ``graspkit view``).

Layout: every panel has the same limits, those of everything drawn in any panel (hands and objects
at rest and displaced, arrows, arcs), plus a margin; the figure's size follows that aspect ratio.
Labels are placed, among a few candidate spots around their arrow, where they overlap no link,
joint, arrow or other label (:func:`label_overlaps` checks it from the drawn artists).
"""

from __future__ import annotations

import math

import numpy as np

from ..kinematics.hand import kinematic_skeleton
from .animate import DISPLAY_KINDS, compute_modes, contact_forces_world, mode_amplitude, object_pose_at, u_to_twist

__all__ = ["plot_grasp", "hand_segments", "label_overlaps", "PRELOAD", "DELTA_F", "DELTA_U"]

PRELOAD, DELTA_F, DELTA_U = "#e07020", "#8040d0", "#2060e0"     # the viewer's colours (orange, violet, blue)


def hand_segments(hand, dz=None):
    """Planar drawing data at ``z + dz``: ``(segments [(p, q)], joints [p], bases [p])`` (xy) of
    :func:`graspkit.kinematics.hand.kinematic_skeleton`."""
    z = hand.z if dz is None else hand.z + np.asarray(dz, dtype=float)
    segs, joints, bases = kinematic_skeleton(hand, z)
    return [(a[:2], b[:2]) for a, b in segs], [p[:2] for p in joints], [p[:2] for p in bases]


def _draw_hand(ax, hand, dz, color, lw, zorder, L):
    segs, joints, bases = hand_segments(hand, dz)
    for a, b in segs:
        ax.plot([a[0], b[0]], [a[1], b[1]], color=color, lw=lw, solid_capstyle="round", zorder=zorder,
                gid="graspkit-link")
    for p in joints:
        ax.add_patch(_circle(p, 0.045 * L, fc="white", ec=color, lw=1.2, zorder=zorder + 0.5, gid="graspkit-joint"))
    if bases:
        B = np.array(bases)
        lo, hi = B[:, 0].min() - 0.08 * L, B[:, 0].max() + 0.08 * L
        y = B[:, 1].min() - 0.05 * L
        ax.plot([lo, hi], [y, y], color="0.35", lw=4, zorder=zorder - 1)
        for x in np.linspace(lo, hi, 12):
            ax.plot([x, x - 0.03 * L], [y, y - 0.04 * L], color="0.45", lw=0.8, zorder=zorder - 1)
    return segs, joints, bases


def _circle(p, r, **kw):
    from matplotlib.patches import Circle

    return Circle((float(p[0]), float(p[1])), r, **kw)


def _draw_object(ax, shape, g, P, L, **kw):
    from matplotlib.patches import Circle, Polygon

    c = g[:3, 3][:2]
    R = g[:2, :2]
    t = (shape or {}).get("type")
    if t in ("circle", "sphere", "cylinder"):
        r = shape["radius"]
        ax.add_patch(Circle(tuple(c), r, **kw))
        ax.plot([c[0], c[0] + r * R[0, 0]], [c[1], c[1] + r * R[1, 0]], color=kw.get("ec", "k"), lw=0.8,
                zorder=kw.get("zorder", 1))
        return c + r * np.array([[1, 0], [-1, 0], [0, 1], [0, -1]])
    if t in ("square", "box"):
        s = list(shape["size"])
        a, b = (s[0], s[0]) if len(s) == 1 else (s[0], s[1])
    else:
        r = float(np.max(np.linalg.norm(P[:, :2] - c, axis=1)))
        a = b = 2 * r / math.sqrt(2)
    corners = np.array([[-a / 2, -b / 2], [a / 2, -b / 2], [a / 2, b / 2], [-a / 2, b / 2]]) @ R.T + c
    ax.add_patch(Polygon(corners, closed=True, **kw))
    return corners


def _arrow(ax, p, v, color, width, zorder=5):
    """An arrow from ``p`` along ``v``; returns its segment (for label placement and limits)."""
    if np.linalg.norm(v) < 1e-12:
        return None
    ax.annotate("", xy=(p[0] + v[0], p[1] + v[1]), xytext=(p[0], p[1]),
                arrowprops=dict(arrowstyle="-|>", color=color, lw=width, mutation_scale=10 + 3 * width),
                zorder=zorder, gid="graspkit-arrow")
    return (np.asarray(p[:2], dtype=float), np.asarray(p[:2], dtype=float) + np.asarray(v[:2], dtype=float))


# label placement ------------------------------------------------------------------------------
def _seg_box_distance(a, b, box) -> float:
    """Distance from segment ``ab`` to the axis-aligned box ``(x0, y0, x1, y1)`` (0 if they meet)."""
    x0, y0, x1, y1 = box
    a, b = np.asarray(a, float), np.asarray(b, float)
    if _seg_hits_box(a, b, box):
        return 0.0
    corners = [np.array(c) for c in ((x0, y0), (x1, y0), (x1, y1), (x0, y1))]
    d = [_point_seg(c, a, b) for c in corners]
    for p in (a, b):
        dx = max(x0 - p[0], 0.0, p[0] - x1)
        dy = max(y0 - p[1], 0.0, p[1] - y1)
        d.append(math.hypot(dx, dy))
    return float(min(d))


def _point_seg(p, a, b) -> float:
    ab = b - a
    t = 0.0 if ab @ ab < 1e-300 else float(np.clip((p - a) @ ab / (ab @ ab), 0.0, 1.0))
    return float(np.linalg.norm(p - (a + t * ab)))


def _seg_hits_box(a, b, box) -> bool:
    x0, y0, x1, y1 = box
    inside = lambda p: x0 <= p[0] <= x1 and y0 <= p[1] <= y1  # noqa: E731
    if inside(a) or inside(b):
        return True
    edges = [((x0, y0), (x1, y0)), ((x1, y0), (x1, y1)), ((x1, y1), (x0, y1)), ((x0, y1), (x0, y0))]

    def cross(o, p, q):
        return (p[0] - o[0]) * (q[1] - o[1]) - (p[1] - o[1]) * (q[0] - o[0])

    for c, d in edges:
        d1, d2 = cross(c, d, a), cross(c, d, b)
        d3, d4 = cross(a, b, c), cross(a, b, d)
        if d1 * d2 < 0 and d3 * d4 < 0:
            return True
    return False


def label_overlaps(ax, text, renderer, pad_px: float = 1.0) -> list[str]:
    """What label ``text`` overlaps in ``ax``, from the drawn artists (display pixels): link lines
    (``gid graspkit-link``, half their line width), joint circles, arrows (shaft from tail to tip)
    and other labels. An empty list: the label is clear."""
    box = text.get_window_extent(renderer)
    b = (box.x0 - pad_px, box.y0 - pad_px, box.x1 + pad_px, box.y1 + pad_px)
    hits = []
    dpi = ax.figure.dpi
    for ln in ax.lines:
        if ln.get_gid() != "graspkit-link":
            continue
        xy = ax.transData.transform(np.column_stack(ln.get_data()))
        half = 0.5 * ln.get_linewidth() * dpi / 72
        for a, c in zip(xy[:-1], xy[1:]):
            if _seg_box_distance(a, c, b) < half:
                hits.append("link")
    for pa in ax.patches:
        if pa.get_gid() == "graspkit-joint":
            c = ax.transData.transform(pa.center)
            r = abs(ax.transData.transform((pa.center[0] + pa.radius, pa.center[1]))[0] - c[0])
            dx = max(b[0] - c[0], 0.0, c[0] - b[2])
            dy = max(b[1] - c[1], 0.0, c[1] - b[3])
            if math.hypot(dx, dy) < r:
                hits.append("joint")
    for t in ax.texts:
        if t is text:
            continue
        if t.get_gid() == "graspkit-arrow":
            xy = ax.transData.transform([t.xy, t.xyann]) if hasattr(t, "xyann") else None
            if xy is not None and _seg_box_distance(xy[0], xy[1], b) < 2.0:
                hits.append("arrow")
        elif t.get_gid() == "graspkit-label":
            o = t.get_window_extent(renderer)
            if not (o.x1 < b[0] or o.x0 > b[2] or o.y1 < b[1] or o.y0 > b[3]):
                hits.append("label")
    return hits


def _place_label(ax, renderer, tail, vec, text, color, L):
    """Put ``text`` at the first clear spot: behind the tail (as in Fig. 6(d)), beside it (both
    sides), beyond the head; else the spot with the fewest overlaps."""
    v = np.asarray(vec, dtype=float)
    n = np.linalg.norm(v)
    u = v / n if n > 0 else np.array([1.0, 0.0])
    side = np.array([-u[1], u[0]])
    d = 0.07 * L
    spots = [tail - (0.45 * n) * u, tail - (0.25 * n + d) * u, tail + d * side, tail - d * side,
             tail + v + d * u, tail + 0.5 * v + d * side, tail + 0.5 * v - d * side,
             tail - (0.25 * n + d) * u + d * side, tail - (0.25 * n + d) * u - d * side]
    best, art = None, None
    for p in spots:
        t = ax.text(p[0], p[1], text, color=color, fontsize=8, ha="center", va="center", zorder=9,
                    gid="graspkit-label")
        hits = label_overlaps(ax, t, renderer)
        if not hits:
            if art is not None:
                art.remove()
            return t
        if best is None or len(hits) < best:
            if art is not None:
                art.remove()
            best, art = len(hits), t
        else:
            t.remove()
    return art


def _layout(ncols: int, nrows: int, lo, hi):
    """Figure size (inches) for panels of the data aspect ratio."""
    w = 3.0
    h = w * (hi[1] - lo[1]) / max(hi[0] - lo[0], 1e-12)
    h = float(np.clip(h, 1.2, 4.5))
    return (w * ncols + 0.2, (h + 0.35) * nrows + 0.45)


def plot_grasp(problem=None, *, grasp=None, lin=None, out=None, modes=None, scale: float = 1.0,
               ncols: int | None = None, model: str | None = None, system=None):
    """Draw a planar grasp, one panel per mode of its actuation model (``model``, default the
    config's; modes as in ``graspkit modes``: kinematic displacements, pure and spurious squeezes,
    redundant motions, responses to a unit synergy reference). Returns the matplotlib Figure
    (``fig.graspkit_modes`` lists the panels' mode names, ``fig.graspkit_model`` the model);
    saves it to ``out`` (PNG) when given."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure   # no pyplot: renders with Agg, leaves the user's backend alone

    from ..core.fgm import build_fgm

    if problem is not None:
        grasp = grasp or problem.grasp
        lin = lin or problem.linearization
    if not lin.planar:
        raise ValueError("graspkit plot draws planar grasps (plane: xy); use `graspkit view` for spatial ones")
    hand = grasp.hand
    if system is None:
        system = problem.system(model) if problem is not None else build_fgm(
            lin, model=model or ("elastic" if lin.S is None else "soft_synergy"))
    if modes is None:
        rtol = getattr(problem, "rtol", None) if problem is not None else None
        modes = compute_modes(system, lin, rtol=rtol, kinds=DISPLAY_KINDS + ("response",))
    names = list(modes)
    ref = lin.reference
    P = np.asarray(ref.contact_positions_world, dtype=float)
    g0 = np.asarray(ref.object_pose, dtype=float)
    segs, joints, _ = hand_segments(hand)
    pts = np.vstack([P[:, :2], np.array(joints), g0[:2, 3][None]] + [np.array(s) for s in segs])
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    L = float(np.linalg.norm(hi - lo))
    F0 = contact_forces_world(lin, lin.preload if lin.preload is not None else np.zeros(lin.c))
    fmax = float(np.linalg.norm(F0, axis=1).max(initial=0.0))
    fscale = 0.12 * L / fmax if fmax > 0 else 0.0
    shape = ref.object_shape

    n = max(len(names), 1)
    ncols = ncols or min(n, 4)
    nrows = math.ceil(n / ncols)
    fig = Figure(dpi=110)
    FigureCanvasAgg(fig)
    model_name = getattr(system, "model", model or "")
    import textwrap

    title = (f"{grasp.name or hand.name}: modes of the {model_name} model (inputs {', '.join(system.inputs)}); "
             f"orange: preload, {fmax:.3g} N = {0.12 * L:.2g} m; violet: δf; blue: δu")
    fig.suptitle("\n".join(textwrap.wrap(title, 38 * ncols)), fontsize=9)
    axes, extents, pending = [], [], []
    for k in range(n):
        ax = fig.add_subplot(nrows, ncols, k + 1)
        axes.append(ax)
        ax.set_aspect("equal")
        ax.set_xticks([])
        ax.set_yticks([])
        if not names:
            ax.set_title("no modes", fontsize=9)
            continue
        m = modes[names[k]]
        moving = m.kind in ("kinematic", "redundant", "response")
        ext = [pts]
        _, j0, b0 = _draw_hand(ax, hand, None, "0.75" if moving else "0.2", 2.5, 2, L)
        if b0:                                   # the palm bar and its hatching
            B = np.array(b0)
            ext.append(np.array([[B[:, 0].min() - 0.11 * L, B[:, 1].min() - 0.1 * L],
                                 [B[:, 0].max() + 0.08 * L, B[:, 1].min() - 0.05 * L]]))
        ext.append(_draw_object(ax, shape, g0, P, L, fc=(0.29, 0.56, 0.85, 0.25 if moving else 0.45),
                                ec="0.5", lw=1.0, ls="--" if moving else "-", zorder=1))
        for p, F in zip(P, F0):
            seg = _arrow(ax, p, fscale * F, PRELOAD, 1.4, zorder=6)
            if seg is not None:
                ext.append(np.array(seg))
        a = mode_amplitude(m, L, scale, True)
        if moving:
            g1 = object_pose_at(g0, a * m.get("u", 3), True, ref.u_param)
            ext.append(_draw_object(ax, shape, g1, P, L, fc=(0.29, 0.56, 0.85, 0.45), ec="k", lw=1.0, zorder=1.5))
            s1, j1, _ = _draw_hand(ax, hand, a * m.get("q", hand.nz), "0.15", 2.5, 3, L)
            ext += [np.array(j1)] + [np.array(sg) for sg in s1]
            v, w = u_to_twist(m.get("u", 3), True)
            c = g0[:2, 3]
            if np.linalg.norm(v) > 1e-9 * max(1.0, abs(w[2]) * L):
                seg = _arrow(ax, c, 0.25 * L * v[:2] / np.linalg.norm(v), DELTA_U, 2.0, zorder=7)
                ext.append(np.array(seg))
            if abs(w[2]) > 1e-12:
                from matplotlib.patches import FancyArrowPatch

                r = 0.12 * L
                th0, th1 = (-0.6, 1.9) if w[2] > 0 else (1.9, -0.6)
                ax.add_patch(FancyArrowPatch(c + r * np.array([math.cos(th0), math.sin(th0)]),
                                             c + r * np.array([math.cos(th1), math.sin(th1)]),
                                             connectionstyle=f"arc3,rad={0.5 if w[2] > 0 else -0.5}",
                                             arrowstyle="-|>", mutation_scale=12, color=DELTA_U, lw=2, zorder=7))
                ext.append(c + r * np.array([[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]]))
        dF = contact_forces_world(lin, m.get("f", lin.c))
        dmax = float(np.linalg.norm(dF, axis=1).max(initial=0.0))
        if dmax > 1e-9 * max(fmax, 1.0):
            idx = [i for i in range(len(P)) if np.linalg.norm(dF[i]) > 1e-6 * dmax]
            for j, i in enumerate(idx):
                vec = 0.22 * L * dF[i, :2] / dmax
                seg = _arrow(ax, P[i, :2], vec, DELTA_F, 2.2, zorder=8)
                ext.append(np.array(seg))
                if m.kind == "pure_squeeze" and len(idx) == 2:
                    num = names[k].rsplit("_", 1)[-1]
                    pending.append((ax, P[i, :2], vec, f"s{num}" if j == 0 else f"-s{num}"))
        ax.set_title(f"({chr(97 + k)}) {m.label}", fontsize=8)
        extents.append(np.vstack([e for e in ext if e is not None and len(e)]))
    allp = np.vstack(extents) if extents else pts
    lo, hi = allp.min(axis=0), allp.max(axis=0)
    pad = 0.08 * float(np.max(hi - lo))
    lo, hi = lo - pad, hi + pad
    for ax in axes:
        ax.set_xlim(lo[0], hi[0])
        ax.set_ylim(lo[1], hi[1])
    fig.set_size_inches(*_layout(ncols, nrows, lo, hi))
    fig.set_layout_engine("constrained")
    fig.canvas.draw()                           # the layout fixes the transforms the labels need
    renderer = fig.canvas.get_renderer()
    for ax, tail, vec, text in pending:
        _place_label(ax, renderer, tail, vec, text, DELTA_F, L)
    fig.graspkit_modes = names
    fig.graspkit_panels = axes[:n] if names else []
    fig.graspkit_model = model_name
    if out is not None:
        fig.savefig(str(out))
    return fig
