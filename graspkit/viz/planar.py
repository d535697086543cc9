"""Figures of planar grasps in the style of the paper's Figures 4 and 6 (matplotlib, Agg).

One panel per mode of the fully actuated (elastic-joint) grasp: the kinematic grasp
displacements (reference hand and object in light grey, displaced ones in colour, the object
displacement as a blue arrow) and the pure squeezes (the δf pair arrows ``s_k`` / ``-s_k`` in
green). Every panel shows the hand (links as segments, joints as circles, the palm as a bar), the
object (circle or square, from the config's shape) and the preload arrows (orange).
"""

from __future__ import annotations

import math

import numpy as np

from ..kinematics.hand import kinematic_skeleton
from .animate import compute_modes, contact_forces_world, mode_amplitude, object_pose_at, u_to_twist

__all__ = ["plot_grasp", "hand_segments"]


def hand_segments(hand, dz=None):
    """Planar drawing data at ``z + dz``: ``(segments [(p, q)], joints [p], bases [p])`` (xy) of
    :func:`graspkit.kinematics.hand.kinematic_skeleton`."""
    z = hand.z if dz is None else hand.z + np.asarray(dz, dtype=float)
    segs, joints, bases = kinematic_skeleton(hand, z)
    return [(a[:2], b[:2]) for a, b in segs], [p[:2] for p in joints], [p[:2] for p in bases]


def _draw_hand(ax, hand, dz, color, lw, zorder, L):
    segs, joints, bases = hand_segments(hand, dz)
    for a, b in segs:
        ax.plot([a[0], b[0]], [a[1], b[1]], color=color, lw=lw, solid_capstyle="round", zorder=zorder)
    for p in joints:
        ax.add_patch(_circle(p, 0.045 * L, fc="white", ec=color, lw=1.2, zorder=zorder + 0.5))
    if bases:
        B = np.array(bases)
        lo, hi = B[:, 0].min() - 0.08 * L, B[:, 0].max() + 0.08 * L
        y = B[:, 1].min() - 0.05 * L
        ax.plot([lo, hi], [y, y], color="0.35", lw=4, zorder=zorder - 1)
        for x in np.linspace(lo, hi, 12):
            ax.plot([x, x - 0.03 * L], [y, y - 0.04 * L], color="0.45", lw=0.8, zorder=zorder - 1)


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
        return
    if t in ("square", "box"):
        s = list(shape["size"])
        a, b = (s[0], s[0]) if len(s) == 1 else (s[0], s[1])
    else:
        r = float(np.max(np.linalg.norm(P[:, :2] - c, axis=1)))
        a = b = 2 * r / math.sqrt(2)
    corners = np.array([[-a / 2, -b / 2], [a / 2, -b / 2], [a / 2, b / 2], [-a / 2, b / 2]]) @ R.T + c
    ax.add_patch(Polygon(corners, closed=True, **kw))


def _arrow(ax, p, v, color, width, zorder=5, label=None):
    if np.linalg.norm(v) < 1e-12:
        return
    ax.annotate("", xy=(p[0] + v[0], p[1] + v[1]), xytext=(p[0], p[1]),
                arrowprops=dict(arrowstyle="-|>", color=color, lw=width, mutation_scale=10 + 3 * width),
                zorder=zorder)
    if label:                         # behind the tail (outside the object), as in the paper's Fig. 6(d)
        ax.text(p[0] - 0.45 * v[0], p[1] - 0.45 * v[1], label, color=color, fontsize=8, ha="center", va="center",
                zorder=zorder)


def plot_grasp(problem=None, *, grasp=None, lin=None, out=None, modes=None, scale: float = 1.0, ncols: int | None = None):
    """Draw a planar grasp, one panel per mode (kinematic displacements, then pure squeezes) of
    the fully actuated elastic-joint FGM. Returns the matplotlib Figure (``fig.graspkit_modes``
    lists the mode names of the panels in order); saves it to ``out`` (PNG) when given."""
    from matplotlib.figure import Figure   # no pyplot: renders with Agg, leaves the user's backend alone

    from ..core.fgm import build_fgm

    if problem is not None:
        grasp = grasp or problem.grasp
        lin = lin or problem.linearization
    if not lin.planar:
        raise ValueError("graspkit plot draws planar grasps (plane: xy); use `graspkit view` for spatial ones")
    hand = grasp.hand
    if modes is None:
        system = build_fgm(lin, model="elastic")
        rtol = getattr(problem, "rtol", None) if problem is not None else None
        modes = compute_modes(system, lin, rtol=rtol, kinds=("kinematic", "pure_squeeze"))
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
    fig = Figure(figsize=(3.6 * ncols, 3.6 * nrows + 0.5), dpi=110)
    fig.suptitle(f"{grasp.name or hand.name}: modes of the fully actuated grasp "
                 f"(orange: preload, {fmax:.3g} N = {0.12 * L:.2g} m; green: δf; blue: δu)", fontsize=10)
    pad = 0.18 * L
    for k in range(n):
        ax = fig.add_subplot(nrows, ncols, k + 1)
        ax.set_aspect("equal")
        ax.set_xlim(lo[0] - pad, hi[0] + pad)
        ax.set_ylim(lo[1] - pad, hi[1] + pad)
        ax.set_xticks([])
        ax.set_yticks([])
        if not names:
            ax.set_title("no internal modes", fontsize=9)
            continue
        m = modes[names[k]]
        _draw_hand(ax, hand, None, "0.75" if m.kind == "kinematic" else "0.2", 2.5, 2, L)
        _draw_object(ax, shape, g0, P, L, fc=(0.29, 0.56, 0.85, 0.25 if m.kind == "kinematic" else 0.45),
                     ec="0.5", lw=1.0, ls="--" if m.kind == "kinematic" else "-", zorder=1)
        for p, F in zip(P, F0):
            _arrow(ax, p, fscale * F, "#e07020", 1.4, zorder=6)
        if m.kind == "kinematic":
            a = mode_amplitude(m, L, scale, True)
            g1 = object_pose_at(g0, a * m.get("u"), True, ref.u_param)
            _draw_object(ax, shape, g1, P, L, fc=(0.29, 0.56, 0.85, 0.45), ec="k", lw=1.0, zorder=1.5)
            _draw_hand(ax, hand, a * m.get("q"), "0.15", 2.5, 3, L)
            v, w = u_to_twist(m.get("u"), True)
            if np.linalg.norm(v) > 1e-12:
                _arrow(ax, g0[:2, 3], 0.25 * L * v[:2] / np.linalg.norm(v), "#2060e0", 2.0, zorder=7)
            if abs(w[2]) > 1e-12:
                from matplotlib.patches import FancyArrowPatch

                r = 0.12 * L
                c = g0[:2, 3]
                th0, th1 = (-0.6, 1.9) if w[2] > 0 else (1.9, -0.6)
                ax.add_patch(FancyArrowPatch(c + r * np.array([math.cos(th0), math.sin(th0)]),
                                             c + r * np.array([math.cos(th1), math.sin(th1)]),
                                             connectionstyle=f"arc3,rad={0.5 if w[2] > 0 else -0.5}",
                                             arrowstyle="-|>", mutation_scale=12, color="#2060e0", lw=2, zorder=7))
        dF = contact_forces_world(lin, m.get("f", lin.c))
        dmax = float(np.linalg.norm(dF, axis=1).max(initial=0.0))
        if dmax > 1e-12:
            idx = [i for i in range(len(P)) if np.linalg.norm(dF[i]) > 1e-6 * dmax]
            for j, i in enumerate(idx):
                lab = None
                if m.kind == "pure_squeeze":
                    num = names[k].rsplit("_", 1)[-1]
                    lab = f"s{num}" if j == 0 else (f"-s{num}" if j == 1 and len(idx) == 2 else None)
                _arrow(ax, P[i, :2], 0.22 * L * dF[i, :2] / dmax, "#20a040", 2.2, zorder=8, label=lab)
        ax.set_title(f"({chr(97 + k)}) {m.label}", fontsize=8)
    fig.graspkit_modes = names
    fig.graspkit_panels = fig.axes[:n]
    if out is not None:
        fig.savefig(str(out))
    return fig
