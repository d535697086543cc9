"""One hand out of a whole robot: Pinocchio's reduced model with every other joint locked.

``hand_from_robot(model, joints=[...])`` or ``hand_from_robot(model, root_link="right_hand_palm_link")``
loads a robot URDF (an example-robot-data name, e.g. ``g1_29dof_with_hand_rev_1_0``, ``talos``, or
a path), keeps the selected joints (``root_link``: every moving joint below that link in the URDF
tree) and locks all the others at ``locked`` values (default: the neutral posture, 0 clipped into
the limits) with :func:`pinocchio.buildReducedModel`. Locked joints become fixed: they do not
enter ``J``, ``Q`` or the subspaces (no "redundant" motions from legs or the other arm).

World frame: with ``root_link`` the world is that link's frame at the locked posture (the palm
frame {A}, as for a stand-alone hand); with ``joints`` it is the robot's root link.

``<mimic>`` tags: a mimic on a fixed joint is ignored with a warning; a mimic on a locked joint is
dropped (the joint is fixed); a kept joint mimicking a locked one is locked too (warned). A mimic
whose leader does not exist is resolved by ``prefix_map`` (``{written name: real name}``) or,
failing that, by the follower's own prefix when that names a joint (example-robot-data's
``alex_psyonic_hands.urdf``: ``Left_index_q2`` mimics ``index_q1`` -> ``Left_index_q1``; warned);
otherwise a ModelError says which prefix_map entry would fix it.
"""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pinocchio as pin

from ..exceptions import GraspkitError, ModelError, UnknownName
from .hand import Hand, Mimic, _parse_urdf, available_models, example_robot_data_dir, looks_like_path, place_base

__all__ = ["robot_models", "resolve_robot", "hand_from_robot", "hand_joints_below", "hand_roots", "models_table"]

def robot_models() -> dict[str, Path]:
    """Every loadable model name -> URDF path (:func:`graspkit.kinematics.hand.available_models`:
    example-robot-data's ``robots/*/urdf`` and ``robots/*/robots`` URDFs, e.g. Talos, the aliases
    such as ``talos``, and the bundled models)."""
    return available_models()


def resolve_robot(name_or_path) -> tuple[Path, str]:
    """URDF path and display name of a robot name or path; ModelError with close matches."""
    s = str(name_or_path)
    p = Path(s).expanduser()
    if looks_like_path(s):
        if not p.is_file():
            raise ModelError(f"URDF file not found: {s}")
        return p.resolve(), p.stem
    models = robot_models()
    if s not in models:
        raise UnknownName("robot model", s, models, n=3, note="see `graspkit models`")
    return models[s], s


def _tree(root) -> tuple[dict[str, list], dict[str, dict]]:
    """children[link] -> [(joint name, child link)], joints[name] -> {type, parent, child, mimic}."""
    children: dict[str, list] = {}
    joints: dict[str, dict] = {}
    for j in root.iter("joint"):
        par, ch = j.find("parent"), j.find("child")
        if par is None or ch is None:
            continue
        m = j.find("mimic")
        joints[j.get("name")] = {"type": j.get("type"), "parent": par.get("link"), "child": ch.get("link"),
                                 "mimic": None if m is None else Mimic(j.get("name"), m.get("joint"),
                                                                       float(m.get("multiplier", 1.0)),
                                                                       float(m.get("offset", 0.0)))}
        children.setdefault(par.get("link"), []).append((j.get("name"), ch.get("link")))
    return children, joints


def _links_below(children: dict, link: str) -> set[str]:
    out, stack = {link}, [link]
    while stack:
        for _, ch in children.get(stack.pop(), []):
            out.add(ch)
            stack.append(ch)
    return out


def hand_joints_below(root, link: str) -> list[str]:
    """Moving joints of the URDF subtree below ``link`` (URDF XML root element)."""
    children, joints = _tree(root)
    out, stack = [], [link]
    while stack:
        for jn, ch in children.get(stack.pop(), []):
            if joints[jn]["type"] not in ("fixed", "floating", "planar"):
                out.append(jn)
            stack.append(ch)
    return out


def _resolve_mimics(name, joints: dict, prefix_map: dict, notes: list) -> list[Mimic]:
    out, fixed, guessed = [], {}, []
    for jn, info in joints.items():
        m = info["mimic"]
        if m is None:
            continue
        if info["type"] == "fixed":
            fixed.setdefault(m.leader, []).append(jn)
            continue
        leader = prefix_map.get(m.leader, m.leader)
        if leader not in joints:
            guess = None
            if "_" in jn:
                for k in range(1, jn.count("_") + 1):
                    pref = "_".join(jn.split("_")[:k]) + "_"
                    if pref + m.leader in joints:
                        guess = pref + m.leader
                        break
            if guess is None:
                raise ModelError(f"{name}: joint {jn!r} mimics unknown joint {m.leader!r}{UnknownName('joint', m.leader, joints).hint}; "
                                 f"map it to the real joint with hand.prefix_map: {{{m.leader}: <joint name>}}")
            guessed.append((jn, m.leader, guess))
            leader = guess
        out.append(Mimic(jn, leader, m.multiplier, m.offset))
    if guessed:
        ex = "; ".join(f"{j!r} mimics {w!r}: read as {g!r}" for j, w, g in guessed[:2])
        notes.append(f"{name}: {len(guessed)} <mimic> tag{'s' if len(guessed) > 1 else ''} name unknown joints, read "
                     f"with the follower's own prefix ({ex}{', ...' if len(guessed) > 2 else ''}); set "
                     "hand.prefix_map to choose others")
    for leader, js in fixed.items():
        notes.append(f"{name}: joint{'s' if len(js) > 1 else ''} {', '.join(repr(j) for j in js)} "
                     f"{'are' if len(js) > 1 else 'is'} fixed; {'their' if len(js) > 1 else 'its'} <mimic> of "
                     f"{leader!r} is ignored (they do not move with it)")
    return out


def hand_from_robot(name_or_path, *, joints=None, root_link: str | None = None, locked: dict | None = None,
                    prefix_map: dict | None = None, package_dirs=None) -> Hand:
    """The hand of a robot as a :class:`~graspkit.hand.Hand` over a reduced Pinocchio model (module
    docstring). Exactly one of ``joints`` (names) or ``root_link`` selects it; ``locked`` gives
    values of locked joints (others: 0 clipped into limits). ``hand.locked`` holds the values used."""
    if (joints is None) == (root_link is None):
        raise ModelError("select the hand with exactly one of joints: [...] or root_link: <link>")
    path, name = resolve_robot(name_or_path)
    root = _parse_urdf(path)
    notes: list[str] = []
    children, urdf_joints = _tree(root)
    mimics = _resolve_mimics(name, urdf_joints, dict(prefix_map or {}), notes)
    try:
        full = pin.buildModelFromUrdf(str(path))
    except Exception as err:  # noqa: BLE001
        raise ModelError(f"URDF does not parse: {path}: {err}") from None
    moving = [full.names[j] for j in range(1, full.njoints)]
    if root_link is not None:
        links = {f.name for f in full.frames if f.type == pin.FrameType.BODY}
        if root_link not in links:
            raise UnknownName("link", root_link, sorted(links), where=f"of {name}", list_max=0)
        keep = hand_joints_below(root, root_link)
        if not keep:
            raise ModelError(f"{name}: no moving joint below link {root_link!r}")
    else:
        keep = [str(j) for j in joints]
        for j in keep:
            if j not in moving:
                raise UnknownName("joint", j, moving, where=f"of {name} (not a moving joint of the robot)", list_max=0)
    keep_set = set(keep)
    by_name = {m.joint: m for m in mimics}
    for j in list(keep):                 # a kept follower of a locked leader is locked with it
        m = by_name.get(j)
        while m is not None and m.leader in keep_set:
            m = by_name.get(m.leader)
        if m is not None and m.leader not in keep_set:
            notes.append(f"{name}: joint {j!r} mimics the locked joint {m.leader!r}; locked too")
            keep_set.discard(j)
    locked = dict(locked or {})
    for j in locked:
        if j not in moving:
            raise UnknownName("locked joint", j, moving, where=f"of {name} (not a moving joint of the robot)",
                              list_max=0)
        if j in keep_set:
            raise ModelError(f"{name}: joint {j!r} is both selected and locked")
    q = pin.neutral(full)              # continuous joints (nq = 2): their neutral; the others below
    for j in range(1, full.njoints):
        n = full.names[j]
        jm = full.joints[j]
        if jm.nq == jm.nv:
            lo, hi = full.lowerPositionLimit[jm.idx_q], full.upperPositionLimit[jm.idx_q]
            q[jm.idx_q] = float(np.clip(locked.get(n, 0.0), lo, hi))
        elif n in locked:
            raise ModelError(f"{name}: locked joint {n!r} ({jm.shortname()}) takes no single value")
    lock_ids = [j for j in range(1, full.njoints) if full.names[j] not in keep_set]
    try:
        model = pin.buildReducedModel(full, lock_ids, q)
    except Exception as err:  # noqa: BLE001 (pinocchio raises ValueError/RuntimeError)
        raise ModelError(f"{name}: Pinocchio cannot lock the other joints of this URDF ({err}); select the hand "
                         "with joints: [...] or use a URDF whose link and joint names are distinct") from None
    if root_link is not None:            # world = the root link's frame at the locked posture
        data = full.createData()
        pin.framesForwardKinematics(full, data, q)
        place_base(model, data.oMf[full.getFrameId(root_link, pin.FrameType.BODY)].inverse())
    dirs = [str(d) for d in (package_dirs or [])]
    share = example_robot_data_dir()
    if share is not None:
        dirs.append(str(share))
    dirs.append(str(path.parent))
    kept_mimics = [m for m in mimics if m.joint in keep_set and m.leader in keep_set]
    for n in notes:
        warnings.warn(n, stacklevel=2)
    hand = Hand(model, name=f"{name}[{root_link or ','.join(keep)}]", urdf_path=path, mimics=kept_mimics,
                load_warnings=notes, package_dirs=dirs)
    hand.locked = {full.names[j]: float(q[full.joints[j].idx_q]) for j in lock_ids if full.joints[j].nq == 1}
    if root_link is not None:      # the hand's links: collision geometry is read (and drawn) for them only
        hand.collision_links = _links_below(children, root_link)
    else:                          # the links the selected joints move, and the links they hang from
        tops = [urdf_joints[j] for j in keep_set if j in urdf_joints]
        hand.collision_links = set().union(*(_links_below(children, t["child"]) for t in tops),
                                           {t["parent"] for t in tops})
    hand.robot_name = name
    return hand


def hand_roots(root) -> list[str]:
    """Links that look like a hand's root: named like a hand, palm, gripper or PSYONIC base, with a
    moving joint below, and no such link above them (URDF XML root element)."""
    import re

    handlike = re.compile(r"hand|palm|gripper|psyonic", re.I)
    children, joints = _tree(root)
    parent = {info["child"]: info["parent"] for info in joints.values()}
    out = []
    for link in (el.get("name") for el in root.iter("link")):
        if not handlike.search(link or "") or not hand_joints_below(root, link):
            continue
        up, above = parent.get(link), False
        while up is not None:
            if handlike.search(up) and hand_joints_below(root, up):
                above = True
                break
            up = parent.get(up)
        if not above:
            out.append(link)
    return out


def models_table() -> list[dict]:
    """``graspkit models``: every loadable name with its URDF path and its hand root links
    (:func:`hand_roots`; empty: no hand found)."""
    rows, seen = [], {}
    for n, p in sorted(robot_models().items()):
        if p not in seen:
            try:
                seen[p] = hand_roots(_parse_urdf(p))
            except GraspkitError:
                seen[p] = []
        rows.append({"name": n, "urdf": str(p), "hands": seen[p]})
    return rows
