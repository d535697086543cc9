"""Closing a hand onto the object along a direction of its joints (a synergy, or a given direction).

The hand moves from the open posture ``z0`` (independent joints) along ``z(t) = clip(z0 + t d)``
(``d``: ``S a`` for synergies with rates ``a`` -- all ones, or the unit vector of column K -- or a
direction given for a fully actuated hand; ``clip``: the URDF joint limits). The gaps of the
contact links to the object (:func:`graspkit.kinematics.geometry.nearest_pair`) are checked every
step (at most ``max_step`` rad/m of any joint); when a gap falls below ``gap_tol`` within a step,
the first touching time is bracketed and refined (Illinois regula falsi on the signed gap) until
the gap is below ``fine_tol`` (default 1e-10 m) on the separated side, so the result never
penetrates and its gap is far below the 0.1 mm the step-and-bisect of GraspIt! reaches.

Modes, when a contact link touches:

* ``freeze`` (GraspIt!'s ``autoGrasp``): every joint from the touching link back to the base
  stops; the other joints keep moving until every contact touches or nothing can move.
* ``rigid``: every joint stops at the first touch.
* ``compliant``: the posture is the one of ``freeze`` (the held object stops each finger where it
  touches), but the synergy **reference** keeps running until the last contact touches (plus
  ``squeeze``): ``z_ref = clip(z0 + (t_end + squeeze) d)``; the joint springs' torques
  ``K_q (z_ref - z)`` are the preload source (:attr:`ClosingResult.z_ref`). In ``freeze`` and
  ``rigid`` mode a ``squeeze`` drives the reference on from the closed posture:
  ``z_ref = clip(z + squeeze d)``.

``stopped`` tells, per joint that stopped, why: ``"contact <name>"``, ``"limit"`` or ``"rigid"``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..exceptions import ModelError
from .geometry import HandGeometry, NearestPair, ObjectGeometry, nearest_pairs

__all__ = ["MODES", "ClosingResult", "close_hand", "chain_joints", "closing_direction"]

MODES = ("freeze", "rigid", "compliant")


@dataclass
class ClosingResult:
    """The closed posture: independent joints ``z`` (``hand.joint_names`` order), the closing
    parameter ``t`` at the end, the contacts' nearest pairs by contact name, ``stopped``
    (joint name -> reason), ``touch_t`` (contact name -> t of its touch), ``evaluations`` (gap
    evaluations: one forward kinematics and one coal distance per open contact) and ``z_ref`` (the
    synergy reference at the end: ``z`` unless ``compliant`` or squeezed)."""

    z: np.ndarray
    t: float
    contacts: dict[str, NearestPair]
    stopped: dict[str, str]
    touch_t: dict[str, float]
    z_ref: np.ndarray
    evaluations: int = 0
    mode: str = "freeze"
    notes: list[str] = field(default_factory=list)


def chain_joints(hand, link: str) -> np.ndarray:
    """Indices (in ``hand.joint_names``) of the independent joints that move ``link``: the joints
    from the link back to the base (mimic followers mapped to their leaders)."""
    fid = hand.link_frame_id(link)
    jid = hand.model.frames[fid].parentJoint
    rows = [hand.model.idx_qs[j] for j in hand.model.supports[jid] if j > 0]
    cols = np.flatnonzero(np.any(hand.S_m[rows] != 0, axis=0)) if rows else np.zeros(0, dtype=int)
    return cols


def closing_direction(S: np.ndarray, synergy: int | None = None) -> np.ndarray:
    """``d = S a``: all synergy columns at equal unit rates (``synergy=None``) or column K
    (1-based ``synergy``)."""
    S = np.atleast_2d(np.asarray(S, dtype=float))
    if synergy is None:
        return S @ np.ones(S.shape[1])
    if not 1 <= synergy <= S.shape[1]:
        raise ModelError(f"synergy {synergy} does not exist (the hand has {S.shape[1]} synergies: 1..{S.shape[1]})")
    return S[:, synergy - 1].copy()


def close_hand(hgeom: HandGeometry, obj: ObjectGeometry, contacts: dict[str, str], z0, d, *,
               mode: str = "freeze", gap_tol: float = 1e-4, fine_tol: float = 1e-10, max_step: float = 0.02,
               squeeze: float = 0.0, penetration_tol: float = 1e-6, required: bool = True,
               max_steps: int = 100000) -> ClosingResult:
    """Close the hand along ``d`` from ``z0`` until every contact link touches (module docstring).

    Args:
        contacts: contact name -> link name (each link needs collision geometry).
        z0: open posture (independent joints); d: closing direction (same size; rad or m per unit t).
        gap_tol: a contact counts as touching below this gap (m); fine_tol: the refinement's target.
        max_step: largest joint change per step (rad or m), against passing through thin objects.
        required: if False (``contacts: auto``), contacts that never touch are dropped, not errors.
    Raises ModelError: start posture penetrating (by how much), a contact never reached (its
    finger and remaining gap), a zero direction, an unknown mode.
    """
    if mode not in MODES:
        raise ModelError(f"unknown closing mode {mode!r} (use {', '.join(MODES)})")
    hand = hgeom.hand
    z0 = np.asarray(z0, dtype=float).reshape(hand.nz)
    d = np.asarray(d, dtype=float).reshape(hand.nz)
    if not np.any(d):
        raise ModelError("the closing direction is zero: no joint moves")
    lo, hi = hand.lower, hand.upper
    names = list(contacts)
    chains = {n: chain_joints(hand, contacts[n]) for n in names}
    frozen = np.zeros(hand.nz, dtype=bool)
    zf = z0.copy()
    count = [0]

    def posture(t):
        z = np.clip(z0 + t * d, lo, hi)
        return np.where(frozen, zf, z)

    def pairs(t, which):
        count[0] += 1
        return dict(zip(which, nearest_pairs(hgeom, [contacts[n] for n in which], obj, hand.full_q(posture(t)))))

    stopped: dict[str, str] = {}
    touch_t: dict[str, float] = {}
    found: dict[str, NearestPair] = {}

    def freeze(n, t):
        idx = chains[n] if mode != "rigid" else np.arange(hand.nz)
        z = posture(t)
        for k in idx:
            if not frozen[k] and d[k] != 0:
                frozen[k] = True
                zf[k] = z[k]
                stopped[hand.joint_names[k]] = "rigid" if mode == "rigid" else f"contact {n}"

    start = pairs(0.0, names)
    bad = [(n, p) for n, p in start.items() if p.gap < -penetration_tol]
    if bad:
        n, p = min(bad, key=lambda x: x[1].gap)
        raise ModelError(f"the start posture already penetrates the object: contact {n!r} (link {p.link!r}) is "
                         f"{-p.gap * 1e3:.3g} mm inside; open the hand (joints) or move the object")
    for n, p in start.items():
        if p.gap <= gap_tol:
            found[n], touch_t[n] = p, 0.0
    for n in found:
        freeze(n, 0.0)
    dt = max_step / np.abs(d).max()
    t = 0.0

    def movable(n):
        z = posture(t)
        return [k for k in chains[n] if not frozen[k] and d[k] != 0
                and not ((d[k] > 0 and z[k] >= hi[k]) or (d[k] < 0 and z[k] <= lo[k]))]

    steps = 0
    while True:
        open_ = [n for n in names if n not in found]
        if not open_ or (mode == "rigid" and found):
            break
        open_ = [n for n in open_ if movable(n)]
        if not open_:
            break
        steps += 1
        if steps > max_steps:
            break
        t1 = t + dt
        g1 = pairs(t1, open_)
        hits = [n for n in open_ if g1[n].gap <= gap_tol]
        if not hits:
            t = t1
            continue
        # first touch in (t, t1]: refine each hit on its signed gap, keep the earliest
        best = None
        for n in hits:
            s, p = _refine(lambda s, n=n: pairs(s, [n])[n], t, t1, g1[n], fine_tol)
            if best is None or s < best[0]:
                best = (s, n, p)
        t = best[0]
        now = pairs(t, open_)
        found[best[1]], touch_t[best[1]] = now[best[1]], t
        for n in open_:             # others touching at the same instant (else refined next step)
            if now[n].gap <= fine_tol:
                found[n], touch_t[n] = now[n], t
        for n in [m for m in open_ if m in found]:
            freeze(n, t)
        for n in open_:             # stopped by the freeze, and within gap_tol: touching too
            if n not in found and not movable(n) and now[n].gap <= gap_tol:
                found[n], touch_t[n] = now[n], t
    z = posture(t)
    for k in range(hand.nz):
        if not frozen[k] and d[k] != 0 and (z[k] <= lo[k] or z[k] >= hi[k]):
            stopped[hand.joint_names[k]] = "limit"
    final = pairs(t, names)
    missing = [n for n in names if n not in found]
    notes = []
    if missing and required:
        n = min(missing, key=lambda m: final[m].gap)
        why = "its joints are at their limits or stopped by other contacts" if not steps > max_steps else \
            f"no touch after {max_steps} steps"
        raise ModelError(f"contact {n!r} (link {contacts[n]!r}) is never reached: its gap stays "
                         f"{final[n].gap * 1e3:.4g} mm ({why}); change the open posture, the object pose or the "
                         "closing direction")
    for n in missing:
        notes.append(f"link {contacts[n]!r} does not touch (gap {final[n].gap * 1e3:.4g} mm): dropped")
    kept = {n: final[n] for n in names if n in found}
    z_ref = np.clip(z0 + (t + squeeze) * d, lo, hi) if mode == "compliant" else np.clip(z + squeeze * d, lo, hi)
    return ClosingResult(z=z, t=t, contacts=kept, stopped=stopped, touch_t=touch_t, z_ref=z_ref,
                         evaluations=count[0], mode=mode, notes=notes)


def _refine(pair_at, a: float, b: float, pb: NearestPair, tol: float, max_iter: int = 200):
    """The earliest touch in [a, b]: the separated side ``a`` (gap > 0) of a bracket of the signed
    gap's zero, narrowed by the Illinois method until its gap is below ``tol`` (or the bracket is
    at machine precision). A gap in [0, tol] at ``b`` returns ``b``."""
    fb = pb.gap
    if fb >= 0:
        return b, pb
    pa = pair_at(a)
    fa = pa.gap
    side = 0
    for _ in range(max_iter):
        if pa.gap <= tol or b - a <= 1e-15 * max(1.0, abs(b)):
            break
        c = b - fb * (b - a) / (fb - fa)
        if not a < c < b:
            c = 0.5 * (a + b)
        pc = pair_at(c)
        fc = pc.gap
        if fc >= 0:
            a, fa, pa = c, fc, pc
            if side == -1:
                fb *= 0.5
            side = -1
        else:
            b, fb = c, fc
            if side == 1:
                fa *= 0.5
            side = 1
    return a, pa
