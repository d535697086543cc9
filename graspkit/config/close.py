"""``graspkit close``: close a config's hand onto its object and write the closed config.

:func:`close_config` reads the config, takes its ``joints`` as the open posture, builds the
collision scene (:mod:`graspkit.config.geometry`) and closes the hand
(:func:`graspkit.kinematics.closing.close_hand`) along

* its synergies: every column at equal unit rates (or the rates ``closing.rates``), or column K
  (``--synergy K`` or ``closing.synergy``), ``d = S a``; ``sigma`` then reports ``t a`` (the
  config's joints are ``sigma = 0``);
* or, for a fully actuated config, ``closing.direction`` (joint -> rate); ``sigma`` is ``[t]``.

The contacts are the config's contact entries (their links; given points are ignored) or, with
``contacts: auto``, every distal link that touches. The closed config (:func:`closed_yaml`) has
the closed joints, link-frame contacts on both surfaces and a header comment; when the
synergy reference ends beyond the posture (``compliant`` mode, or ``--squeeze``) its preload is
the joint springs' one: the minimum-norm forces balancing the external wrench plus the response of
the compliant grasp (elastic FGM) to the joint references ``z_ref - z`` (:func:`_spring_preload`),
written as ``preload.forces``.
"""

from __future__ import annotations

import copy
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..exceptions import ConfigError, GraspkitError
from ..kinematics.closing import ClosingResult, close_hand, closing_direction
from .build import _looks_like_path, _rel, _synergies, build_grasp, load_hand, set_joints
from .geometry import build_scene, distal_links, found_contact_link_frame
from .reader import read_yaml
from .schema import validate_mapping

__all__ = ["ClosedConfig", "close_config", "closed_yaml", "close_json"]


@dataclass
class ClosedConfig:
    """What :func:`close_config` found: the closing result, the contact names and links, the
    closed config mapping (``data``, paths relative to the input's folder), ``sigma``, and the
    spring preload (``preload`` per contact, or None) with its residual ``|J^T f - tau|``."""

    path: str
    result: ClosingResult
    hand: object
    contacts: dict[str, str]
    data: dict
    sigma: list[float]
    mode: str
    synergy: int | None
    preload: dict | None
    preload_residual: float | None
    notes: list[str]


def close_config(path, *, synergy: int | None = None, mode: str | None = None,
                 squeeze: float | None = None) -> ClosedConfig:
    """Close the hand of the config at ``path`` (module docstring). Errors are ConfigError lines."""
    file = str(path)
    base = Path(path).resolve().parent
    raw = read_yaml(path)
    cfg = validate_mapping(raw, file)
    cl = cfg.closing
    mode = mode or cl.mode
    synergy = synergy if synergy is not None else cl.synergy
    squeeze = cl.squeeze if squeeze is None else float(squeeze)
    hand, notes = load_hand(cfg, base, file)
    notes += set_joints(cfg, hand, file)
    scene = build_scene(cfg, hand, base, file, need_object=True)

    auto = cfg.contacts == "auto"
    if auto:
        links = {ln: ln for ln in distal_links(scene.hand)}
        if not links:
            raise ConfigError("contacts: auto needs links with collision geometry (URDF <collision> or link_geometry)",
                              file=file, field="contacts")
    else:
        links = {}
        for i, cc in enumerate(cfg.contacts):
            name = cc.name or f"c{i + 1}"
            if name in links:
                raise ConfigError(f"duplicate contact name {name!r}", file=file, field=f"contacts[{i}].name")
            try:
                hand.moving_link_frame_id(cc.link, what=f"contact {name!r}")
                scene.hand.link_objects(cc.link)
            except GraspkitError as err:
                raise ConfigError(str(err), file=file, field=f"contacts[{i}].link") from None
            links[name] = cc.link

    if cl.direction is not None:
        d = np.zeros(hand.nz)
        for j, rate in cl.direction.items():
            try:
                d[hand.joint_index(j)] = rate
            except GraspkitError as err:
                raise ConfigError(str(err), file=file, field=f"closing.direction.{j}") from None
        a = None
        if synergy is not None:
            raise ConfigError("--synergy needs synergies; this config closes along closing.direction", file=file,
                              field="closing.synergy")
    elif cfg.synergies is not None:
        S, _, _ = _synergies(cfg, hand, base, file)
        try:
            d = closing_direction(S, synergy)
        except GraspkitError as err:
            raise ConfigError(str(err), file=file, field="--synergy") from None
        a = np.ones(S.shape[1]) if synergy is None else np.eye(S.shape[1])[synergy - 1]
        if synergy is None and cl.rates is not None:
            if len(cl.rates) != S.shape[1]:
                raise ConfigError(f"has {len(cl.rates)} entries for {S.shape[1]} synergies", file=file,
                                  field="closing.rates")
            a = np.asarray(cl.rates, dtype=float)
            d = S @ a
    else:
        raise ConfigError("nothing to close along: give synergies, or closing.direction (joint: rate) for a fully "
                          "actuated hand", file=file, field="closing.direction")
    try:
        res = close_hand(scene.hand, scene.obj, links, hand.z, d, mode=mode, gap_tol=cl.gap, max_step=cl.max_step,
                         squeeze=squeeze, required=not auto)
    except GraspkitError as err:
        raise ConfigError(str(err), file=file, field="joints" if "start posture" in str(err) else "contacts") from None
    notes += res.notes
    if not res.contacts:
        raise ConfigError("no link touches the object after closing", file=file, field="contacts")
    sigma = (res.t * a).tolist() if a is not None else [res.t]

    hand.set_configuration(res.z)
    data = copy.deepcopy(raw)
    data["joints"] = {n: float(v) for n, v in zip(hand.joint_names, res.z)}
    entries = []
    by_name = {} if auto else {(cc.name or f"c{i + 1}"): raw["contacts"][i] for i, cc in enumerate(cfg.contacts)}
    for name, pair in res.contacts.items():
        e = {k: v for k, v in (by_name.get(name) or {"name": name, "link": links[name]}).items()
             if k not in ("point", "normal", "rotation", "frame")}
        e.setdefault("name", name)
        p, n = found_contact_link_frame(hand, pair)
        e.update({"frame": "link", "point": [float(x) for x in p], "normal": [float(x) for x in n]})
        entries.append(e)
    data["contacts"] = entries
    preload, residual = None, None
    if np.any(np.abs(res.z_ref - res.z) > 0):
        preload, residual = _spring_preload(data, file, res.z_ref - res.z)
        pre = {k: v for k, v in (raw.get("preload") or {}).items() if k in ("external_wrench", "tolerance")}
        data["preload"] = {"forces": preload, **pre}
    return ClosedConfig(file, res, hand, {n: links[n] for n in res.contacts}, data, sigma, mode, synergy, preload,
                        residual, notes)


def _spring_preload(data: dict, file: str, dz: np.ndarray) -> tuple[dict, float]:
    """Contact forces of the closed grasp when the joint references run ``dz = z_ref - z`` beyond the
    posture: the minimum-norm balance of the external wrench ``-G⁺ w̄`` plus the quasi-static response
    of the compliant grasp (elastic FGM, eq. 33 with inputs ``q_r``, ``w``) to ``δq_r = dz``, ``δw = 0``:
    fingers, contacts and object settle together, so ``G δf = 0`` and ``J^T δf = K_q (δq_r - δq)``.
    The residual returned is ``|J^T f - tau|`` with ``tau = K_q dz`` (the spring torque the fingers'
    settling ``δq`` relieves). (A least-squares ``J^T f = tau`` ignores that settling and made
    contacts pull.)"""
    from ..core.fgm import build_fgm
    from ..core.solve import find_x
    from ..kinematics.grasp import linearize

    trial = copy.deepcopy(data)
    trial["preload"] = {k: v for k, v in (data.get("preload") or {}).items() if k == "external_wrench"}
    for entry in trial["contacts"]:     # this build is for G, J and w-bar only: its balancing preload may pull
        entry["bilateral"] = True
    b = build_grasp(validate_mapping(trial, file), file)
    lin = linearize(b.grasp)
    system = build_fgm(lin, model="elastic", inputs=("w", "q_r"))
    df = find_x(system, {"q_r": np.asarray(dz, dtype=float), "w": np.zeros(lin.G.shape[0])}).values["f"]
    f = np.asarray(lin.preload, dtype=float) + df        # lin.preload: -G⁺ w̄ of the trial build
    residual = float(np.linalg.norm(lin.J.T @ f - b.Kq @ dz))
    out, k = {}, 0
    for c in b.contacts:
        out[c.name] = [float(x) for x in f[k:k + c.size]]
        k += c.size
    return out, residual


def _relocate(data: dict, src_base: Path, out_base: Path) -> dict:
    """Rewrite the config's relative file paths (hand, hand.model, object.shape.file,
    synergies.file, link_geometry files) from the input's folder to the output's."""
    def move(p):
        if not isinstance(p, str) or not _looks_like_path(p) and not p.endswith((".stl", ".obj", ".ply", ".npy", ".csv",
                                                                                 ".dae", ".off", ".glb")):
            return p
        if os.path.isabs(os.path.expanduser(p)):
            return p
        return os.path.relpath(_rel(src_base, p), out_base)
    d = copy.deepcopy(data)
    if isinstance(d.get("hand"), str):
        d["hand"] = move(d["hand"])
    elif isinstance(d.get("hand"), dict) and "model" in d["hand"]:
        d["hand"]["model"] = move(d["hand"]["model"])
    shape = (d.get("object") or {}).get("shape")
    if isinstance(shape, dict) and "file" in shape:
        shape["file"] = move(shape["file"])
    if isinstance(d.get("synergies"), dict) and "file" in d["synergies"]:
        d["synergies"]["file"] = move(d["synergies"]["file"])
    for spec in (d.get("link_geometry") or {}).values():
        for s in (spec if isinstance(spec, list) else [spec]):
            if isinstance(s, dict) and "file" in s:
                s["file"] = move(s["file"])
    return d


def closed_yaml(cc: ClosedConfig, out: str | os.PathLike | None = None) -> str:
    """The closed config as YAML text (paths relative to ``out``'s folder) with a header comment."""
    import yaml

    from .._version import __version__

    src = Path(cc.path)
    out_base = Path(out).resolve().parent if out is not None else src.resolve().parent
    data = _relocate(cc.data, src.resolve().parent, out_base)
    import textwrap

    how = f"--mode {cc.mode}" + (f" --synergy {cc.synergy}" if cc.synergy is not None else "")
    gaps = ", ".join(f"{n} {p.gap * 1e3:.3g} mm" for n, p in cc.result.contacts.items())
    text = (f"Made by `graspkit close {cc.path} {how}` (graspkit {__version__}): the hand closed from that config's "
            f"joints (t = {cc.result.t:.6g}, sigma = [{', '.join(f'{x:.6g}' for x in cc.sigma)}]); contacts found on "
            f"both surfaces, in link frames (gaps: {gaps}). Stopped joints: "
            + (", ".join(f"{j} ({why})" for j, why in cc.result.stopped.items()) or "none") + ".")
    if cc.preload is not None:
        text += f" Preload from the joint springs K_q (z_ref - z) (|J^T f - tau| = {cc.preload_residual:.3g})."
    head = textwrap.wrap(text, 100, initial_indent="# ", subsequent_indent="# ", break_on_hyphens=False)
    return "\n".join(head) + "\n" + yaml.safe_dump(data, sort_keys=False, default_flow_style=None, width=110,
                                                   allow_unicode=True)


def close_json(cc: ClosedConfig) -> dict:
    """``{joints, sigma, contacts: [{name, link, point, normal, gap}], stopped}`` (world frame, m)."""
    return {"joints": {n: float(v) for n, v in zip(cc.hand.joint_names, cc.result.z)},
            "sigma": [float(x) for x in cc.sigma],
            "contacts": [{"name": n, "link": p.link, "point": p.point.tolist(), "normal": p.normal.tolist(),
                          "gap": float(p.gap)} for n, p in cc.result.contacts.items()],
            "stopped": dict(cc.result.stopped)}
