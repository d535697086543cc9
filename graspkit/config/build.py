"""From a validated configuration to a grasp: the hand, contacts, object frame, preload (with its
balance check), joint stiffness and synergies (:func:`build_grasp` -> :class:`BuiltGrasp`).
"""

from __future__ import annotations

import os
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ..core.linearization import expand_stiffness
from ..exceptions import ConfigError, GraspkitError, StiffnessError, UnknownName
from .files import read_matrix_file
from .schema import GraspConfig, shape_fields

if TYPE_CHECKING:  # the kinematics types are imported where the grasp is built (Pinocchio on first use)
    from ..kinematics.contacts import Contact
    from ..kinematics.grasp import Grasp, ObjectFrame
    from ..kinematics.hand import Hand

__all__ = ["build_grasp", "BuiltGrasp"]

# ------------------------------------------------------------------------------------------------
# config -> Grasp
@dataclass(frozen=True)
class BuiltGrasp:
    """What :func:`build_grasp` makes of a configuration: the kinematic :class:`~graspkit.kinematics.grasp.Grasp`
    and what was decided on the way (the role of each grasp type: ``Grasp`` is the kinematic
    description that :func:`~graspkit.kinematics.grasp.linearize` takes, ``BuiltGrasp`` is the result
    of reading a config, :class:`graspkit.api.GraspProblem` is the user's handle on both).

    Attributes:
        config: the validated configuration; path: its file (or None); base: folder paths resolve against.
        hand, contacts, object, grasp: the parts and the assembled ``Grasp`` (with the preload).
        preload: ``f̄`` (c,) [N, N*m], object contact frames; external_wrench: ``w̄`` (nw,);
        balance_error: ``|G f̄ + w̄|``; preload_source: ``"forces"``, ``"balance"`` or ``"squeeze"``.
        Kq, S, Ks: joint stiffness (nq x nq), synergy matrix (nq x ns) and stiffness (or None).
        synergy_names: names of the synergy columns; planar: plane ``xy`` problem; notes: warnings.
        normals: per contact, the inward normal in its force components (or None), for friction;
        world_loads: the world-fixed loads ``{force, couple, point}`` (object weight,
        ``preload.world_fixed``); disturbances: ``{wrenches, box}`` arrays (or None) of the config.
        scene: the collision scene (:class:`graspkit.config.geometry.Scene`) or None;
        contact_geometry: per contact as used, ``{name, link, model, point, normal, gap}`` (world, m).
        contact_entries: per contact, its config entry (``contacts: auto`` expanded to one entry per
        touching link): read per-contact options (friction, bilateral, ...) here, not in ``config.contacts``.
    """

    config: GraspConfig
    path: str | None
    base: Path
    hand: Hand
    contacts: list[Contact]
    object: ObjectFrame
    grasp: Grasp
    preload: np.ndarray
    external_wrench: np.ndarray
    balance_error: float
    preload_source: str
    Kq: np.ndarray
    S: np.ndarray | None
    Ks: np.ndarray | None
    synergy_names: list[str] = field(default_factory=list)
    planar: bool = False
    notes: list[str] = field(default_factory=list)
    normals: list = field(default_factory=list)
    world_loads: list = field(default_factory=list)
    disturbances: dict = field(default_factory=lambda: {"wrenches": None, "box": None})
    scene: Any = None
    contact_geometry: list[dict] = field(default_factory=list)
    contact_entries: list = field(default_factory=list)


def _err(msg, file, field):
    return ConfigError(msg, file=file, field=field)


def _rel(base: Path, p: str) -> Path:
    q = Path(os.path.expanduser(p))
    return Path(os.path.normpath(q if q.is_absolute() else (base / q)))


def _looks_like_path(s: str) -> bool:
    from ..kinematics.hand import looks_like_path

    return looks_like_path(s)


def load_hand(cfg: GraspConfig, base: Path, file: str | None):
    from ..kinematics.hand import Hand

    src = cfg.hand
    if not isinstance(src, str):          # one hand out of a robot (HandConfig)
        return _robot_hand(src, base, file)
    target = str(_rel(base, src)) if _looks_like_path(src) else src
    if _looks_like_path(src) and not Path(target).is_file():
        raise _err(f"URDF file not found: {target}", file, "hand")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            hand = Hand.load(target)
        except GraspkitError as err:
            raise _err(str(err), file, "hand") from None
    return hand, [str(w.message) for w in caught]


def set_joints(cfg: GraspConfig, hand, file: str | None) -> list[str]:
    """Set the hand to the config's ``joints`` (names checked); returns the limit notes."""
    for j in cfg.joints:
        try:
            hand.joint_index(j)
        except GraspkitError as err:
            raise _err(str(err).split(": ", 1)[-1] if str(err).startswith(hand.name) else str(err), file,
                       f"joints.{j}") from None
    try:
        return hand.set_configuration(dict(cfg.joints))
    except GraspkitError as err:
        raise _err(str(err), file, "joints") from None


def _robot_hand(hc, base: Path, file: str | None):
    from ..kinematics.robot import hand_from_robot

    model = str(_rel(base, hc.model)) if _looks_like_path(hc.model) else hc.model
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            hand = hand_from_robot(model, joints=hc.joints, root_link=hc.root_link, locked=hc.locked,
                                   prefix_map=hc.prefix_map)
        except UnknownName as err:
            field = {"joint": "hand.joints", "locked joint": "hand.locked", "link": "hand.root_link"}.get(err.kind,
                                                                                                    "hand.model")
            raise _err(str(err), file, field) from None
        except GraspkitError as err:
            raise _err(str(err), file, "hand.prefix_map" if "mimic" in str(err) else "hand") from None
    return hand, [str(w.message) for w in caught]


def _joint_stiffness(cfg: GraspConfig, joint_names, file) -> np.ndarray:
    v, n = cfg.joint_stiffness, len(joint_names)
    if isinstance(v, dict):
        default = v.get("default")
        unknown = [k for k in v if k != "default" and k not in joint_names]
        if unknown:
            raise _err(UnknownName("joint", unknown[0], joint_names, list_max=0).message, file,
                       f"joint_stiffness.{unknown[0]}")
        missing = [j for j in joint_names if j not in v]
        if missing and default is None:
            raise _err(f"no stiffness for joint(s) {', '.join(missing)} (list every joint or add a 'default' entry)",
                       file, "joint_stiffness")
        v = [v.get(j, default) for j in joint_names]
    try:
        return expand_stiffness("joint stiffness", v, n, f"joints ({', '.join(joint_names)})")
    except StiffnessError as err:
        raise _err(str(err), file, "joint_stiffness") from None


def _synergies(cfg: GraspConfig, hand, base: Path, file) -> tuple[np.ndarray, np.ndarray, list[str]]:
    sc = cfg.synergies
    names_j = list(hand.joint_names)
    nq = len(names_j)
    if sc.matrix is not None:
        unknown = [j for j in sc.matrix if j not in names_j]
        if unknown:
            raise _err(UnknownName("joint", unknown[0], names_j, list_max=0).message, file,
                       f"synergies.matrix.{unknown[0]}")
        ns = len(next(iter(sc.matrix.values())))
        S = np.zeros((nq, ns))
        for j, row in sc.matrix.items():
            S[names_j.index(j)] = row
        field = "synergies.matrix"
    else:
        if sc.file is not None:
            field = "synergies.file"
            M, row_names = read_matrix_file(_rel(base, sc.file), file, field)
        else:
            field = "synergies.set"
            urdf = getattr(hand, "urdf_path", None)
            folder = Path(urdf).parent if urdf else None
            cand = folder / f"{sc.set}_synergies.csv" if folder else None
            if cand is None or not cand.is_file():
                shipped = sorted(p.name[: -len("_synergies.csv")] for p in folder.glob("*_synergies.csv")) if folder else []
                raise _err(f"no synergy set {sc.set!r} shipped with hand {hand.name!r}"
                           + (f" (available: {', '.join(shipped)})" if shipped else " (it ships none)"), file, field)
            M, row_names = read_matrix_file(cand, file, field)
            order = folder / "joint_order.txt"
            if row_names is None and order.is_file():
                row_names = [ln.strip() for ln in order.read_text().splitlines() if ln.strip()]
        if row_names is not None:
            if len(row_names) != M.shape[0]:
                raise _err(f"{len(row_names)} joint names for {M.shape[0]} rows", file, field)
            unknown = [j for j in row_names if j not in names_j]
            if unknown:
                raise _err(f"unknown joint {unknown[0]!r} in the synergy rows", file, field)
            S = np.zeros((nq, M.shape[1]))
            for r, j in enumerate(row_names):
                S[names_j.index(j)] = M[r]
        else:
            if M.shape[0] != nq:
                raise _err(f"the matrix has {M.shape[0]} rows but the hand has {nq} joints "
                           f"({', '.join(names_j)}); rows must follow the hand's joint order", file, field)
            S = M
    if sc.count is not None:
        if sc.count > S.shape[1]:
            raise _err(f"asks for {sc.count} synergies but the matrix has {S.shape[1]}", file, "synergies.count")
        S = S[:, : sc.count]
    ns = S.shape[1]
    if not np.any(S):
        raise _err("the synergy matrix is zero", file, field)
    try:
        Ks = expand_stiffness("synergy stiffness", sc.stiffness, ns, "synergies")
    except StiffnessError as err:
        raise _err(str(err), file, "synergies.stiffness") from None
    names = sc.names or [f"s{i + 1}" for i in range(ns)]
    if len(names) != ns:
        raise _err(f"{len(names)} names for {ns} synergies", file, "synergies.names")
    return S, Ks, list(names)


def _synergy_hessian(cfg: GraspConfig, joint_names: list[str], ns: int, file) -> np.ndarray | None:
    """``synergies.hessian`` as an n_q x n_sigma x n_sigma array (None when not given)."""
    hs = cfg.synergies.hessian
    if hs is None:
        return None
    H = np.zeros((len(joint_names), ns, ns))
    for j, M in hs.items():
        if j not in joint_names:
            raise _err(UnknownName("joint", j, joint_names, list_max=0).message, file, f"synergies.hessian.{j}")
        M = np.asarray(M, dtype=float)
        if M.shape != (ns, ns):
            raise _err(f"must be {ns}x{ns} (one row and column per synergy), got {M.shape[0]}x{M.shape[1]}", file,
                       f"synergies.hessian.{j}")
        H[joint_names.index(j)] = M
    return H


def build_grasp(cfg: GraspConfig, path: str | os.PathLike | None = None, *, hand=None) -> BuiltGrasp:
    """Check a validated config against its hand and build the :class:`graspkit.kinematics.grasp.Grasp`.

    Checks: the hand loads, joint and link names exist, contact models fit the plane, preload
    shapes fit the contacts and the preload balances the external wrench (G f + w = 0).
    ``hand``: an already loaded :class:`~graspkit.kinematics.hand.Hand` of ``cfg.hand`` (a fresh
    copy, which this call poses), instead of loading the URDF again.
    """
    from ..kinematics.contacts import PLANAR_MODELS, Contact, contact_normal_components
    from ..kinematics.grasp import Grasp, ObjectFrame, balancing_preload, reference_grasp_matrix

    file = None if path is None else str(path)
    base = Path(path).resolve().parent if path is not None else Path.cwd()
    notes: list[str] = []
    hand, hand_notes = load_hand(cfg, base, file) if hand is None else (hand, list(hand.load_warnings))
    notes += hand_notes
    planar = cfg.plane == "xy"
    notes += set_joints(cfg, hand, file)

    # collision scene: contacts found on the surfaces, given points checked
    from .geometry import found_contact_link_frame

    scene, contact_cfgs, found = _scene_and_contacts(cfg, hand, base, file, notes)

    # contacts
    contacts, seen = [], set()
    for i, cc in enumerate(contact_cfgs):
        where = f"contacts[{i}]" if cfg.contacts != "auto" else "contacts"
        name = cc.name or f"c{i + 1}"
        if name in seen:
            raise _err(f"duplicate contact name {name!r}", file, f"{where}.name")
        seen.add(name)
        model = cc.model or ("planar_hard_finger" if planar else "hard_finger")
        if planar and model not in PLANAR_MODELS:
            raise _err(f"contact model {model!r} in a planar problem (plane: xy); use planar_{model}"
                       if f"planar_{model}" in PLANAR_MODELS else
                       f"contact model {model!r} in a planar problem (plane: xy); use a planar_* model", file,
                       f"{where}.model")
        if not planar and model in PLANAR_MODELS:
            raise _err(f"planar contact model {model!r} needs plane: xy at the top level", file, f"{where}.model")
        if cc.link not in hand.link_names:
            raise _err(UnknownName("link", cc.link, hand.link_names, where=f"of hand {hand.name!r}", list_max=0).message, file,
                       f"{where}.link")
        try:
            hand.moving_link_frame_id(cc.link, what=f"contact {name!r}")
        except GraspkitError as err:
            raise _err(str(err), file, f"{where}.link") from None
        stiff = cc.stiffness if cc.stiffness is not None else cfg.contact_stiffness
        if stiff is None:
            raise _err("no contact stiffness: give contacts[i].stiffness or a top-level contact_stiffness", file,
                       f"{where}.stiffness")
        if planar and cc.normal is not None and abs(cc.normal[2]) > 1e-9 and cc.frame == "world":
            raise _err("a planar contact's normal must lie in the plane xy (z component 0)", file, f"{where}.normal")
        point, normal, frame = cc.point, cc.normal, cc.frame
        if point is None:
            if cc.normal is not None or cc.rotation is not None:
                raise _err("give point together with normal/rotation, or omit all to find them on the surfaces",
                           file, f"{where}.point")
            pair = _find_contact(scene, name, cc.link, cfg.gap_tolerance, file, where)
            found[name] = pair
            point, normal = found_contact_link_frame(hand, pair)
            frame = "link"
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            try:
                c = Contact(name=name, link=cc.link, point=tuple(point), normal=None if normal is None else
                            tuple(normal), rotation=None if cc.rotation is None else np.asarray(cc.rotation),
                            frame=frame, model=model,
                            stiffness=np.asarray(stiff) if isinstance(stiff, list) else stiff)
            except GraspkitError as err:
                raise _err(str(err), file, where) from None
        notes += [str(w.message) for w in caught]
        contacts.append(c)
    contact_geometry = _contact_geometry(hand, contacts, scene, found, cfg.gap_tolerance, notes)

    # object
    pose = cfg.object.pose
    shape = None
    if cfg.object.shape is not None and cfg.object.shape.type != "none":
        shape = shape_fields(cfg.object.shape)
        if "file" in shape:                  # a mesh: the file as found from this config's folder
            shape["file"] = str(_rel(base, shape["file"]))
    obj = ObjectFrame(position=None if pose.position is None else tuple(pose.position),
                      rotation=pose.rotation_matrix(), u_param=cfg.object.u_param, shape=shape)

    # joint stiffness and synergies
    Kq = _joint_stiffness(cfg, list(hand.joint_names), file)
    S = Ks = H = None
    syn_names: list[str] = []
    if cfg.synergies is not None:
        S, Ks, syn_names = _synergies(cfg, hand, base, file)
        H = _synergy_hessian(cfg, list(hand.joint_names), S.shape[1], file)
        if cfg.actuation in ("rigid", "elastic"):
            notes.append(f"synergies are ignored by the {cfg.actuation} model")

    # preload: build once without it to get G, then with it
    c_sizes = [c.size for c in contacts]
    ctot = sum(c_sizes)
    nw = 3 if planar else 6
    pre = cfg.preload
    w_bar = np.zeros(nw)
    if pre.external_wrench is not None:
        if len(pre.external_wrench) != nw:
            raise _err(f"must have {nw} entries ({'fx, fy, mz' if planar else 'fx, fy, fz, mx, my, mz'}), "
                       f"got {len(pre.external_wrench)}", file, "preload.external_wrench")
        w_bar = np.asarray(pre.external_wrench, dtype=float)
    w_bar, world_loads = _world_loads(cfg, w_bar, planar, file)
    disturbances = _disturbances(cfg, nw, planar, file)

    def make(preload_vec):
        try:
            syn = cfg.actuation in ("soft_synergy", "eigengrasp")
            return Grasp(hand, contacts, obj, preload=preload_vec, Kq=Kq, S=S if syn else None,
                         Ks=Ks if syn else None, S_hessian=H if syn else None, planar=planar)
        except GraspkitError as err:
            raise _err(str(err), file, None) from None

    grasp0 = make(np.zeros(ctot))
    try:
        G = reference_grasp_matrix(grasp0)
    except GraspkitError as err:
        raise _err(str(err), file, "contacts") from None
    if G.shape != (nw, ctot):
        raise _err(f"internal: grasp matrix has shape {G.shape}, expected {(nw, ctot)}", file, None)

    if pre.forces is not None:
        fv = pre.forces
        if isinstance(fv, dict):
            unknown = [k for k in fv if k not in [c.name for c in contacts]]
            if unknown:
                raise _err(UnknownName("contact", unknown[0], [c.name for c in contacts]).message, file,
                           f"preload.forces.{unknown[0]}")
            parts = []
            for c in contacts:
                v = fv.get(c.name, [0.0] * c.size)
                if len(v) != c.size:
                    raise _err(f"has {len(v)} entries; a {c.model} contact takes {c.size} ({', '.join(c.labels)})",
                               file, f"preload.forces.{c.name}")
                parts.append(v)
            f_bar = np.concatenate(parts) if parts else np.zeros(0)
        elif fv and isinstance(fv[0], list):
            if len(fv) != len(contacts):
                raise _err(f"has {len(fv)} entries for {len(contacts)} contacts", file, "preload.forces")
            for k, (v, c) in enumerate(zip(fv, contacts)):
                if len(v) != c.size:
                    raise _err(f"has {len(v)} entries; a {c.model} contact takes {c.size} ({', '.join(c.labels)})",
                               file, f"preload.forces[{k}]")
            f_bar = np.concatenate([np.asarray(v, dtype=float) for v in fv])
        else:
            if len(fv) != ctot:
                raise _err(f"has {len(fv)} entries; the contacts take {ctot} ({', '.join(l for c in contacts for l in c.labels)})",
                           file, "preload.forces")
            f_bar = np.asarray(fv, dtype=float)
        how = "forces"
    else:
        f_bar, squeezes = balancing_preload(G, w_bar, contacts, pre.squeeze or 0.0)
        if pre.squeeze and not squeezes:
            notes.append("preload.squeeze: the normal pushes have no internal component (the contacts cannot squeeze)")
        how = "squeeze" if pre.squeeze else "balance"
    residual = G @ f_bar + w_bar
    err = float(np.linalg.norm(residual))
    scale = max(1.0, float(np.linalg.norm(f_bar)))
    if err > pre.tolerance * scale:
        limits = [n.split(": ", 1)[-1] for n in hand_notes + notes if "outside its limits" in n]
        raise _err(f"the preload does not balance the external wrench: G f + w = "
                   f"{np.array2string(residual, precision=4, suppress_small=True, separator=', ')} "
                   f"(|error| = {err:.4g}, tolerance {pre.tolerance * scale:.2g})"
                   + (f"; note: {'; '.join(dict.fromkeys(limits))}" if limits else ""), file, "preload")
    normals = []
    for i, c in enumerate(contacts):
        try:
            normals.append(contact_normal_components(c))
        except GraspkitError as e:
            raise _err(str(e), file, f"contacts[{i}].normal") from None
    _check_pull(contacts, normals, contact_cfgs, f_bar, file)
    grasp = make(f_bar)
    return BuiltGrasp(config=cfg, path=file, base=base, hand=hand, contacts=contacts, object=obj, grasp=grasp,
                      preload=f_bar, external_wrench=w_bar, balance_error=err, preload_source=how,
                      Kq=Kq, S=S, Ks=Ks, synergy_names=syn_names, planar=planar, notes=notes,
                      normals=normals, world_loads=world_loads, disturbances=disturbances,
                      scene=scene, contact_geometry=contact_geometry, contact_entries=list(contact_cfgs))


_PLANAR = [0, 1, 5]


def _world_loads(cfg: GraspConfig, w_bar: np.ndarray, planar: bool, file) -> tuple[np.ndarray, list[dict]]:
    """Add the weight of ``object.mass`` to w-bar and list the world-fixed loads ``{force, couple,
    point}`` (world components [N, N*m], point of application in {B} [m]) for the load stiffness."""
    R_b = cfg.object.pose.rotation_matrix()
    R_b = np.eye(3) if R_b is None else np.asarray(R_b, dtype=float)
    loads = []
    if cfg.preload.world_fixed and np.any(w_bar):
        w6 = np.zeros(6)
        w6[_PLANAR if planar else slice(None)] = w_bar
        loads.append({"force": R_b @ w6[:3], "couple": R_b @ w6[3:], "point": np.zeros(3)})
    ob = cfg.object
    if ob.mass is not None:
        g = np.asarray(ob.gravity if ob.gravity is not None else ([0.0, -9.81, 0.0] if planar else [0.0, 0.0, -9.81]))
        if planar and abs(g[2]) > 0:
            raise _err("in a planar problem gravity must lie in the plane xy (z component 0)", file, "object.gravity")
        r = np.zeros(3) if ob.center_of_mass is None else np.asarray(ob.center_of_mass, dtype=float)
        if planar and abs(r[2]) > 0:
            raise _err("in a planar problem the centre of mass must lie in the plane xy", file, "object.center_of_mass")
        F = ob.mass * g
        fb = R_b.T @ F
        w6 = np.r_[fb, np.cross(r, fb)]
        w_bar = w_bar + (w6[_PLANAR] if planar else w6)
        loads.append({"force": F, "couple": np.zeros(3), "point": r})
    elif ob.gravity is not None or ob.center_of_mass is not None:
        raise _err("gravity and center_of_mass need object.mass", file, "object.mass")
    return w_bar, loads


def _disturbances(cfg: GraspConfig, nw: int, planar: bool, file) -> dict:
    """The disturbance set, checked against the number of wrench components."""
    d = cfg.disturbances
    out = {"wrenches": None, "box": None}
    if d is None:
        return out
    comps = "fx, fy, mz" if planar else "fx, fy, fz, mx, my, mz"
    if d.wrenches is not None:
        for k, w in enumerate(d.wrenches):
            if len(w) != nw:
                raise _err(f"must have {nw} entries ({comps}), got {len(w)}", file, f"disturbances.wrenches[{k}]")
        out["wrenches"] = np.asarray(d.wrenches, dtype=float).reshape(-1, nw)
    if d.box is not None:
        if len(d.box) != nw:
            raise _err(f"must have {nw} half-widths ({comps}), got {len(d.box)}", file, "disturbances.box")
        out["box"] = np.asarray(d.box, dtype=float)
    return out


def _check_pull(contacts, normals, contact_cfgs, f_bar: np.ndarray, file) -> None:
    """A preload whose normal force is negative (the contact pulls) is an error unless the contact
    is ``bilateral``. Contacts without a known normal are not checked."""
    k = 0
    for i, (c, cc, n) in enumerate(zip(contacts, contact_cfgs, normals)):
        if n is not None and not cc.bilateral:        # the force components lead every contact's block
            fn = float(n @ f_bar[k:k + n.size])
            if fn < -1e-9 * max(1.0, float(np.abs(f_bar).max())):
                raise _err(f"the preload pulls at contact {c.name!r} (normal force {fn:.4g} N < 0): a contact can only "
                           "push; set bilateral: true if it can pull", file, f"contacts[{i}]")
        k += c.size



def _scene_and_contacts(cfg: GraspConfig, hand, base: Path, file, notes: list):
    """The collision scene (or None), the contact entries (``contacts: auto`` expanded to every
    distal link within ``gap_tolerance``) and the dict of found contacts (filled later)."""
    from ..kinematics.geometry import nearest_pairs
    from .geometry import build_scene, distal_links
    from .schema import ContactConfig

    auto = cfg.contacts == "auto"
    need = auto or any(cc.point is None for cc in cfg.contacts)
    scene = None
    if need:
        scene = build_scene(cfg, hand, base, file, need_object=True)
    elif cfg.object.shape is not None and cfg.object.shape.type != "none" and cfg.object.pose.position is not None:
        try:                       # for the check of given points only: never fatal
            scene = build_scene(cfg, hand, base, file)
        except ConfigError as err:
            notes.append(f"contact points not checked against the surfaces: {err.problem}")
    entries = cfg.contacts
    if auto:
        links = distal_links(scene.hand)
        pairs = nearest_pairs(scene.hand, links, scene.obj, hand.q) if links else []
        touching = [p for p in pairs if abs(p.gap) <= cfg.gap_tolerance]
        if not touching:
            near = min(pairs, key=lambda p: p.gap) if pairs else None
            raise _err("no distal link touches the object within gap_tolerance"
                       + (f" (nearest: {near.link!r} at {near.gap * 1e3:.4g} mm)" if near else
                          " (no link has collision geometry)"), file, "contacts")
        entries = [ContactConfig(name=p.link, link=p.link) for p in touching]
    return scene, entries, {}


def _find_contact(scene, name: str, link: str, tol: float, file, where: str):
    from ..kinematics.geometry import nearest_pair
    from .geometry import check_gap

    try:
        pair = nearest_pair(scene.hand, link, scene.obj)
    except GraspkitError as err:
        raise _err(str(err), file, f"{where}.link") from None
    check_gap(name, pair, tol, file, where)
    return pair


def _contact_geometry(hand, contacts, scene, found: dict, tol: float, notes: list) -> list[dict]:
    """Per contact, as used (world frame, m): ``{name, link, model, point, normal, gap}``; ``gap``
    is the link-object gap (None without collision geometry), ``normal`` None for a planar
    contact given without one. Adds a note for given points off the surfaces (both distances)."""
    from ..kinematics.contacts import contact_normal_world
    from ..kinematics.geometry import nearest_pair
    from ..kinematics.grasp import contact_frames, contact_poses_world
    from .geometry import check_given_point

    g_ac = contact_poses_world(hand, contact_frames(hand, contacts))
    out = []
    for c, g in zip(contacts, g_ac):
        gap = None
        if c.name in found:
            gap = found[c.name].gap
        elif scene is not None and scene.obj is not None:
            if scene.hand.by_link.get(c.link):
                gap = nearest_pair(scene.hand, c.link, scene.obj).gap
            note = check_given_point(scene, c.name, c.link, g[:3, 3], tol)
            if note:
                notes.append(note)
        has_normal = c.normal is not None or c.rotation is not None or c.name in found
        normal = contact_normal_world(c, g).tolist() if has_normal else None
        out.append({"name": c.name, "link": c.link, "model": c.model, "point": g[:3, 3].tolist(), "normal": normal,
                    "gap": gap})
    return out
