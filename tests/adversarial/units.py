"""A grasp in other length units: the URDF and the config rewritten from metres to millimetres.

:func:`scaled_case` copies a model folder and a config into a temp folder with every length
multiplied by ``L`` (URDF origins, primitive sizes, mesh scales, prismatic limits; contact points,
object position and shape) and every stiffness, preload and wrench converted alike (N/m -> N/mm:
/L; N*m/rad, N*m -> N*mm/rad, N*mm: *L). Forces in N, angles in rad stay."""

from __future__ import annotations

import re
import shutil
import xml.etree.ElementTree as ET
from pathlib import Path

import yaml


def _scale_vec(text: str, L: float) -> str:
    return " ".join(repr(float(x) * L) for x in text.split())


def scale_urdf(src: Path, dst: Path, L: float) -> None:
    tree = ET.parse(src)
    for el in tree.iter():
        if el.tag == "origin" and el.get("xyz"):
            el.set("xyz", _scale_vec(el.get("xyz"), L))
        elif el.tag == "box" and el.get("size"):
            el.set("size", _scale_vec(el.get("size"), L))
        elif el.tag in ("cylinder", "sphere"):
            for k in ("radius", "length"):
                if el.get(k):
                    el.set(k, repr(float(el.get(k)) * L))
        elif el.tag == "mesh":
            el.set("scale", _scale_vec(el.get("scale", "1 1 1"), L))
    for j in tree.iter("joint"):
        if j.get("type") == "prismatic":
            lim = j.find("limit")
            if lim is not None:
                for k in ("lower", "upper"):
                    if lim.get(k):
                        lim.set(k, repr(float(lim.get(k)) * L))
    tree.write(dst)


def _stiffness(v, L, moment_only=False):
    if isinstance(v, dict):
        return {k: (x * L if k in ("torsional", "rolling") else x / L) for k, x in v.items()}
    if isinstance(v, (int, float)):
        return v / L
    raise ValueError("scaled_case handles scalar or mapping contact stiffness")


def scaled_case(config: Path, tmp: Path, L: float = 1000.0) -> Path:
    """Write ``config`` (and its hand's folder) in units of ``1/L`` metres under ``tmp``; returns the new config."""
    config = Path(config)
    cfg = yaml.safe_load(config.read_text())
    hand = cfg["hand"]
    if hand.endswith(".urdf") or "/" in hand:
        urdf = (config.parent / hand).resolve()
    else:                                              # a model name (bundled or example-robot-data)
        from graspkit.kinematics.hand import available_models

        urdf = available_models()[hand]
    folder = tmp / urdf.parent.name
    shutil.copytree(urdf.parent, folder)
    scale_urdf(urdf, folder / urdf.name, L)
    cfg["hand"] = str(folder / urdf.name)
    for c in cfg["contacts"]:
        c["point"] = [x * L for x in c["point"]]
        if "stiffness" in c:
            c["stiffness"] = _stiffness(c["stiffness"], L)
    if "contact_stiffness" in cfg:
        cfg["contact_stiffness"] = _stiffness(cfg["contact_stiffness"], L)
    obj = cfg.get("object", {})
    pose = obj.get("pose", {})
    if "position" in pose:
        pose["position"] = [x * L for x in pose["position"]]
    shape = obj.get("shape", {})
    for k in ("radius", "length"):
        if k in shape:
            shape[k] *= L
    if "size" in shape:
        shape["size"] = [x * L for x in shape["size"]]
    for specs in (cfg.get("link_geometry") or {}).values():      # link shapes [m]
        for spec in (specs if isinstance(specs, list) else [specs]):
            for k in ("radius", "length"):
                if k in spec:
                    spec[k] *= L
            for k in ("size", "position"):
                if k in spec:
                    spec[k] = [x * L for x in spec[k]]
    for k in ("gap_tolerance", "torsional_friction"):          # [m]
        if k in cfg:
            cfg[k] *= L
    for c in cfg["contacts"]:
        if "torsional_friction" in c:
            c["torsional_friction"] *= L
    js = cfg["joint_stiffness"]
    cfg["joint_stiffness"] = {k: x * L for k, x in js.items()} if isinstance(js, dict) else js * L
    pre = cfg.get("preload", {})
    if "external_wrench" in pre:
        w = pre["external_wrench"]
        pre["external_wrench"] = [x * (L if i >= (2 if len(w) == 3 else 3) else 1) for i, x in enumerate(w)]
    if "forces" in pre and any(c.get("model", "hard_finger") not in ("hard_finger", "planar_hard_finger",
                                                                     "frictionless", "planar_frictionless")
                               for c in cfg["contacts"]):
        raise ValueError("scaled_case handles preload forces of contacts without moments only")
    syn = cfg.get("synergies")
    if syn and "stiffness" in syn:
        st = syn["stiffness"]
        syn["stiffness"] = [x * L for x in st] if isinstance(st, list) else st * L
    out = tmp / ("mm_" + config.name)
    out.write_text(yaml.safe_dump(cfg, sort_keys=False))
    return out


def moment_scale(labels, L: float):
    """Per-component unit factor of f (moments *L) for comparing preloads."""
    import numpy as np

    return np.array([L if str(lab).rsplit(".", 1)[-1].startswith("m") else 1.0 for lab in labels])
