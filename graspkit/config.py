"""The YAML grasp configuration: schema (pydantic v2), loading and translation into a Grasp.

A configuration file describes one grasp: the hand (a URDF path relative to the YAML file, or a
model name such as ``allegro_right_hand``), its joint configuration by joint name, the contacts,
the object frame, the preload, the joint stiffness, the actuation model and its synergies, the
inputs of the Fundamental Grasp Matrix, the plane of planar problems and the rank tolerance.
The field-by-field reference is ``docs/config.md``; ``graspkit schema`` prints the JSON Schema.

Every problem with a file raises :class:`graspkit.exceptions.ConfigError` whose ``str`` is one
line ``<file>: <field path>: <problem>``, e.g. ``grasp.yaml: contacts[2].normal: the normal is
zero``. YAML is read with a safe loader (no Python tags) that also rejects duplicate keys.

Units: SI throughout (m, rad, N, N*m, N/m, N*m/rad).
"""

from __future__ import annotations

import difflib
import math
import os
import warnings
from pathlib import Path
from typing import Any, Literal

import numpy as np
import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator
from pydantic_core import PydanticCustomError

from .exceptions import ConfigError, GraspkitError
from .fgm import MODELS, VARIABLE_ORDER
from .solve import DEFAULT_RTOL

__all__ = ["GraspConfig", "load_config", "read_yaml", "json_schema", "build_grasp", "BuiltGrasp",
           "format_loc", "translate_validation_error"]


# ------------------------------------------------------------------------------------------------
# YAML reading
def _duplicate_key(node) -> tuple | None:
    """First duplicate mapping key in a composed YAML node tree: ``(key, mark)`` or None.

    Works on ``yaml.compose`` nodes (no object is constructed), so it adds no unsafe parsing."""
    stack = [node]
    while stack:
        n = stack.pop()
        if isinstance(n, yaml.MappingNode):
            seen = set()
            for k, v in n.value:
                key = (k.tag, k.value) if isinstance(k, yaml.ScalarNode) else None
                if key is not None:
                    if key in seen:
                        return k.value, k.start_mark
                    seen.add(key)
                stack.append(v)
        elif isinstance(n, yaml.SequenceNode):
            stack.extend(n.value)
    return None


def read_yaml(path: str | os.PathLike) -> dict:
    """Read a YAML mapping with a safe loader; ConfigError with line/column on syntax errors."""
    p = Path(path)
    if not p.is_file():
        raise ConfigError("file not found" if not p.exists() else "not a file", file=str(path))
    try:
        text = p.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as err:
        raise ConfigError(f"cannot read: {err}", file=str(path)) from None
    loader = yaml.SafeLoader(text)               # the only parser of config files: no Python tags
    try:
        node = loader.get_single_node()          # parsed once: the node tree for the duplicate check,
        data = None if node is None else loader.construct_document(node)   # then the objects
        dup = _duplicate_key(node) if isinstance(data, dict) else None
    except yaml.MarkedYAMLError as err:
        mark = err.problem_mark or err.context_mark
        where = f"line {mark.line + 1}, column {mark.column + 1}" if mark is not None else "YAML"
        problem = " ".join(str(x) for x in (err.context, err.problem) if x)
        if "could not determine a constructor" in problem:
            problem += " (only plain YAML is accepted: no !!python tags)"
        raise ConfigError(f"YAML syntax error: {problem}", file=str(path), field=where) from None
    except yaml.YAMLError as err:
        raise ConfigError(f"YAML error: {err}", file=str(path)) from None
    finally:
        loader.dispose()
    if dup is not None:
        key, mark = dup
        raise ConfigError(f"YAML error: duplicate key {key!r} (a later value would silently replace the first)",
                          file=str(path), field=f"line {mark.line + 1}, column {mark.column + 1}")
    if data is None:
        raise ConfigError("the file is empty (expected a mapping with at least 'hand' and 'contacts')", file=str(path))
    if not isinstance(data, dict):
        raise ConfigError(f"the top level must be a mapping of keys (hand, contacts, ...), got a {type(data).__name__}",
                          file=str(path))
    return data


# ------------------------------------------------------------------------------------------------
# schema helpers
def _finite(x: Any, what: str = "value") -> float:
    if isinstance(x, bool) or not isinstance(x, (int, float)):
        raise ValueError(f"{what} must be a number, got {x!r}")
    x = float(x)
    if not math.isfinite(x):
        raise ValueError(f"{what} must be finite, got {x}")
    return x


def _vector(v: Any, n: int | None = None, what: str = "vector") -> list[float]:
    if not isinstance(v, (list, tuple)):
        raise ValueError(f"{what} must be a list of numbers, got {v!r}")
    out = [_finite(x, f"{what} entry {k}") for k, x in enumerate(v)]
    if n is not None and len(out) != n:
        raise ValueError(f"{what} must have {n} entries, got {len(out)}")
    return out


def _matrix(v: Any, shape: tuple[int | None, int | None] = (None, None), what: str = "matrix") -> list[list[float]]:
    if not isinstance(v, (list, tuple)) or not v or not all(isinstance(r, (list, tuple)) for r in v):
        raise ValueError(f"{what} must be a list of rows (a list of lists of numbers), got {v!r}")
    rows = [_vector(r, what=f"{what} row {k}") for k, r in enumerate(v)]
    ncol = {len(r) for r in rows}
    if len(ncol) != 1:
        raise ValueError(f"{what} rows have different lengths {sorted(ncol)}")
    r, c = len(rows), ncol.pop()
    if (shape[0] is not None and r != shape[0]) or (shape[1] is not None and c != shape[1]):
        want = f"{shape[0] if shape[0] is not None else 'n'}x{shape[1] if shape[1] is not None else 'n'}"
        raise ValueError(f"{what} must be {want}, got {r}x{c}")
    return rows


def _positive(x: Any, what: str) -> float:
    x = _finite(x, what)
    if x <= 0:
        raise ValueError(f"{what} must be positive, got {x:g}")
    return x


def _spd(rows: list[list[float]], what: str) -> list[list[float]]:
    """The SPD check of every stiffness (linearization.check_stiffness), at the schema's field."""
    from .linearization import check_stiffness

    try:
        check_stiffness(what, np.asarray(rows, dtype=float))
    except GraspkitError as err:
        raise ValueError(str(err)) from None
    return rows


def _rotation(v: Any) -> list[list[float]] | None:
    """A 3x3 proper rotation (the test of spatial.is_rotation, as Contact and ObjectFrame use it)."""
    from .spatial import is_rotation

    if v is None:
        return v
    R = np.asarray(_matrix(v, (3, 3), "rotation"))
    if not is_rotation(R, 1e-6):
        raise ValueError("rotation must be a proper rotation matrix (orthonormal, det +1)")
    return R.tolist()


class _Strict(BaseModel):
    """Base of every section: unknown keys are errors, with close-match suggestions."""

    model_config = ConfigDict(extra="forbid", validate_default=True)

    @model_validator(mode="before")
    @classmethod
    def _unknown_keys(cls, data):
        if isinstance(data, dict):
            allowed = list(cls.model_fields)
            for key in data:
                if not isinstance(key, str):
                    raise PydanticCustomError("unknown_key", f"keys must be strings, got {key!r}".replace("{", "{{").replace("}", "}}"),
                                              {"key": str(key)})
                if key not in allowed:
                    close = difflib.get_close_matches(key, allowed, n=2, cutoff=0.6)
                    hint = f"; did you mean {' or '.join(repr(c) for c in close)}?" if close else ""
                    msg = f"unknown key {key!r}{hint} (allowed: {', '.join(allowed)})"
                    raise PydanticCustomError("unknown_key", msg.replace("{", "{{").replace("}", "}}"), {"key": key})
        return data


# ------------------------------------------------------------------------------------------------
# sections
class ContactConfig(_Strict):
    """One contact of a hand link with the object."""

    name: str | None = Field(None, description="Label of the contact (default c1, c2, ...); used in force labels "
                                               "such as c1.fx and as key of preload.forces.")
    link: str = Field(..., description="URDF link carrying the contact (e.g. link_3.0_tip).")
    point: list[float] = Field(..., description="Contact point [m], 3 numbers, in `frame` coordinates.")
    normal: list[float] | None = Field(None, description="Contact normal pointing INTO the object, in `frame` axes "
                                                         "(normalised: silently when its length is within 0.1% of 1, with a note otherwise; not zero). Spatial models: the contact frame's z "
                                                         "axis; planar models: its y axis. Omit in planar problems for "
                                                         "a frame parallel to the world (palm) axes.")
    rotation: list[list[float]] | None = Field(None, description="Explicit 3x3 rotation of the contact frame (columns = "
                                                                 "its axes in `frame` axes); overrides `normal`.")
    frame: Literal["link", "world"] = Field("link", description="Frame of `point`, `normal` and `rotation`: the link "
                                                                 "frame, or the world (palm) frame {A} at the "
                                                                 "reference configuration.")
    model: str | None = Field(None, description="Contact model: frictionless, hard_finger, soft_finger, complete; "
                                                "planar: planar_frictionless, planar_hard_finger, planar_complete. "
                                                "Default: hard_finger (planar_hard_finger when plane is set).")
    stiffness: Any = Field(None, description="Contact stiffness: a number k [N/m] (k*I), a mapping {normal, tangential, "
                                             "torsional, rolling} [N/m, N*m/rad], or a full SPD c_i x c_i matrix. "
                                             "Default: the top-level contact_stiffness.")

    @field_validator("point", mode="before")
    @classmethod
    def _point(cls, v):
        return _vector(v, 3, "point")

    @field_validator("normal", mode="before")
    @classmethod
    def _normal(cls, v):
        if v is None:
            return v
        n = _vector(v, 3, "normal")
        norm = float(np.linalg.norm(n))
        if norm < 1e-12:
            raise ValueError("the normal is zero; give a direction pointing into the object")
        if abs(norm - 1.0) < 1e-3:          # rounding of a unit vector: normalise silently
            n = [x / norm for x in n]
        return n

    @field_validator("rotation", mode="before")
    @classmethod
    def _rotation(cls, v):
        return _rotation(v)

    @field_validator("model", mode="before")
    @classmethod
    def _model(cls, v):
        from .contacts import CONTACT_MODELS

        if v is None:
            return v
        if not isinstance(v, str) or v not in CONTACT_MODELS:
            close = difflib.get_close_matches(str(v), CONTACT_MODELS, n=2, cutoff=0.5)
            hint = f"; did you mean {' or '.join(repr(c) for c in close)}?" if close else ""
            raise ValueError(f"unknown contact model {v!r}{hint} (known: {', '.join(CONTACT_MODELS)})")
        return v

    @field_validator("stiffness", mode="before")
    @classmethod
    def _stiffness(cls, v):
        return _check_contact_stiffness(v)


def _check_contact_stiffness(v):
    if v is None:
        return v
    if isinstance(v, dict):
        bad = [k for k in v if k not in ("normal", "tangential", "torsional", "rolling")]
        if bad:
            close = difflib.get_close_matches(str(bad[0]), ["normal", "tangential", "torsional", "rolling"], n=1)
            hint = f"; did you mean {close[0]!r}?" if close else ""
            raise ValueError(f"unknown stiffness key {bad[0]!r}{hint} (use normal, tangential, torsional, rolling)")
        if "normal" not in v:
            raise ValueError("a stiffness mapping needs at least 'normal'")
        return {k: _positive(x, f"stiffness {k}") for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return _spd(_matrix(v, what="stiffness matrix"), "stiffness matrix")
    return _positive(v, "stiffness")


class PoseConfig(_Strict):
    """Pose of the object frame {B} in the world (palm) frame {A}."""

    position: list[float] | None = Field(None, description="Origin of {B} [m] in world coordinates; default: the "
                                                           "centroid of the contact points.")
    rotation: list[list[float]] | None = Field(None, description="3x3 rotation of {B} (columns = its axes in world "
                                                                 "axes); default identity.")
    rpy: list[float] | None = Field(None, description="Alternative to rotation: roll, pitch, yaw [rad] (R = Rz Ry Rx).")

    @field_validator("position", mode="before")
    @classmethod
    def _pos(cls, v):
        return None if v is None else _vector(v, 3, "position")

    @field_validator("rotation", mode="before")
    @classmethod
    def _rot(cls, v):
        return _rotation(v)

    @field_validator("rpy", mode="before")
    @classmethod
    def _rpy(cls, v):
        return None if v is None else _vector(v, 3, "rpy")

    @model_validator(mode="after")
    def _one_rotation(self):
        if self.rotation is not None and self.rpy is not None:
            raise ValueError("give either rotation or rpy, not both")
        return self

    def rotation_matrix(self) -> np.ndarray | None:
        if self.rotation is not None:
            return np.asarray(self.rotation, dtype=float)
        if self.rpy is not None:
            r, p, y = self.rpy
            cx, sx, cy, sy, cz, sz = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
            Rx = np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]])
            Ry = np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
            Rz = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]])
            return Rz @ Ry @ Rx
        return None


class ShapeConfig(_Strict):
    """Object shape (for reports and display; the analysis needs only the contacts)."""

    type: Literal["sphere", "box", "cylinder", "circle", "square", "none"] = Field(
        ..., description="sphere (radius), box (size), cylinder (radius, length), planar circle (radius), "
                         "planar square (size), or none.")
    radius: float | None = Field(None, description="Radius [m] (sphere, cylinder, circle).")
    size: list[float] | None = Field(None, description="Side lengths [m] (box: 3, square: 2 or 1).")
    length: float | None = Field(None, description="Length [m] along the {B} z axis (cylinder).")

    @field_validator("radius", "length", mode="before")
    @classmethod
    def _pos(cls, v, info):
        return None if v is None else _positive(v, info.field_name)

    @field_validator("size", mode="before")
    @classmethod
    def _size(cls, v):
        if v is None:
            return v
        s = _vector(v, None, "size")
        if not s or any(x <= 0 for x in s):
            raise ValueError("size entries must be positive")
        return s

    @model_validator(mode="after")
    def _needs(self):
        need = {"sphere": ["radius"], "circle": ["radius"], "cylinder": ["radius", "length"], "box": ["size"],
                "square": ["size"], "none": []}[self.type]
        missing = [k for k in need if getattr(self, k) is None]
        if missing:
            raise ValueError(f"a {self.type} needs {', '.join(missing)}")
        return self


class ObjectConfig(_Strict):
    """The grasped object: the pose of its frame {B}, the parametrisation of u and its shape."""

    pose: PoseConfig = Field(default_factory=PoseConfig, description="Pose of {B} in the world frame.")
    u_param: Literal["world", "body"] = Field("world", description="Parametrisation of the object configuration u: "
                                                                   "'world' (translation of the {B} origin along world "
                                                                   "axes [m], rotation about world-parallel axes through "
                                                                   "it [rad]) or 'body' (body twist coordinates).")
    shape: ShapeConfig | None = Field(None, description="Shape, for reports and figures.")


class PreloadConfig(_Strict):
    """The reference contact forces f-bar (preload), which must balance the external wrench."""

    forces: Any = Field(None, description="Per-contact preload forces in the contact frames' components [N, N*m]: a "
                                          "mapping contact name -> list (c_i entries, e.g. [fx, fy] for a planar hard "
                                          "finger) or a list of such lists in contact order.")
    external_wrench: list[float] | None = Field(None, description="Reference external wrench w-bar on the object, "
                                                                  "{B} components [N, N*m] (6 entries, 3 planar: fx, "
                                                                  "fy, mz). Default zero. Equilibrium: G f + w = 0.")
    squeeze: float | None = Field(None, description="Alternative to forces: internal squeeze [N]. Every contact pushes "
                                                    "along its normal with this force, projected onto the internal "
                                                    "forces (null space of G); plus the minimum-norm forces "
                                                    "balancing external_wrench.")
    tolerance: float = Field(1e-6, description="Largest accepted |G f + w| [N, N*m] (relative to max(1, |f|)).")

    @field_validator("forces", mode="before")
    @classmethod
    def _forces(cls, v):
        if v is None:
            return v
        if isinstance(v, dict):
            return {str(k): _vector(x if isinstance(x, (list, tuple)) else [x], what=f"forces of {k}")
                    for k, x in v.items()}
        if isinstance(v, (list, tuple)):
            if all(isinstance(x, (list, tuple)) for x in v):
                return [_vector(x, what=f"forces of contact {k}") for k, x in enumerate(v)]
            return _vector(v, what="forces")      # one flat list, all contacts in order
        raise ValueError(f"forces must be a mapping contact name -> list, or a list of lists, got {v!r}")

    @field_validator("external_wrench", mode="before")
    @classmethod
    def _w(cls, v):
        return None if v is None else _vector(v, None, "external_wrench")

    @field_validator("squeeze", mode="before")
    @classmethod
    def _sq(cls, v):
        return None if v is None else _finite(v, "squeeze")

    @field_validator("tolerance", mode="before")
    @classmethod
    def _tol(cls, v):
        return _positive(v, "tolerance")

    @model_validator(mode="after")
    def _one(self):
        if self.forces is not None and self.squeeze is not None:
            raise ValueError("give either forces or squeeze, not both")
        return self


class SynergyConfig(_Strict):
    """The synergy matrix S (joints x synergies) and the synergy stiffness K_sigma."""

    matrix: Any = Field(None, description="Inline S by joint name: joint -> list of n_sigma numbers (a number for one "
                                          "synergy). Joints not listed get zero rows.")
    file: str | None = Field(None, description="A .npy or .csv file with S (rows = joints in the hand's joint order, "
                                               "or a first csv column of joint names), relative to the YAML file.")
    set: str | None = Field(None, description="A synergy set shipped with the hand model (file "
                                              "<set>_synergies.csv beside its URDF), e.g. santello.")
    count: int | None = Field(None, description="Use only the first `count` columns (synergies) of the matrix.")
    names: list[str] | None = Field(None, description="Names of the synergies (default s1, s2, ...).")
    stiffness: Any = Field(1.0, description="Synergy stiffness K_sigma: a number (k*I), a list (diagonal) or an SPD "
                                            "n_sigma x n_sigma matrix (units of the synergy generalised force per "
                                            "unit sigma).")

    @field_validator("matrix", mode="before")
    @classmethod
    def _matrix(cls, v):
        if v is None:
            return v
        if not isinstance(v, dict) or not v:
            raise ValueError("matrix must be a mapping joint name -> list of numbers (one per synergy)")
        out, n = {}, None
        for j, row in v.items():
            r = _vector(row if isinstance(row, (list, tuple)) else [row], what=f"row of {j}")
            if n is None:
                n = len(r)
            elif len(r) != n:
                raise PydanticCustomError("row_length", "row of {joint} has {got} entries, expected {n} (as the first row)",
                                          {"joint": str(j), "got": len(r), "n": n})
            out[str(j)] = r
        if n == 0:
            raise ValueError("synergy rows are empty")
        return out

    @field_validator("count", mode="before")
    @classmethod
    def _count(cls, v):
        if v is None:
            return v
        if isinstance(v, bool) or not isinstance(v, int) or v < 1:
            raise ValueError(f"count must be a positive integer, got {v!r}")
        return v

    @field_validator("stiffness", mode="before")
    @classmethod
    def _stiff(cls, v):
        if isinstance(v, (list, tuple)) and v and all(isinstance(r, (list, tuple)) for r in v):
            return _spd(_matrix(v, what="synergy stiffness"), "synergy stiffness")
        if isinstance(v, (list, tuple)):
            return [_positive(x, "synergy stiffness entry") for x in v]
        return _positive(v, "synergy stiffness")

    @model_validator(mode="after")
    def _one_source(self):
        given = [k for k in ("matrix", "file", "set") if getattr(self, k) is not None]
        if len(given) != 1:
            raise ValueError("give exactly one of matrix, file or set" + (f" (got {', '.join(given)})" if given else ""))
        return self


class GraspConfig(_Strict):
    """A grasp to analyse (the top level of a graspkit YAML file)."""

    name: str | None = Field(None, description="A title for reports.")
    description: str | None = Field(None, description="Free text.")
    hand: str = Field(..., description="URDF path (relative to this YAML file) or a model name: a folder of the "
                                       "repository's models/ (e.g. paper_precision) or an example-robot-data URDF "
                                       "(e.g. allegro_right_hand).")
    plane: Literal["xy"] | None = Field(None, description="'xy' for planar problems (u, w = vx, vy, wz / fx, fy, mz); "
                                                          "omit for spatial problems.")
    joints: dict[str, float] = Field(default_factory=dict, description="Reference joint configuration by joint "
                                                                        "name [rad or m]; unnamed joints are 0 clipped "
                                                                        "into their limits.")
    contacts: list[ContactConfig] = Field(..., description="The contacts (at least one).")
    contact_stiffness: Any = Field(None, description="Default contact stiffness of every contact (same forms as "
                                                     "contacts[i].stiffness).")
    object: ObjectConfig = Field(default_factory=ObjectConfig, description="The object frame and shape.")
    preload: PreloadConfig = Field(default_factory=PreloadConfig, description="Reference contact forces.")
    joint_stiffness: Any = Field(..., description="Joint stiffness K_q [N*m/rad]: a number (k*I), a mapping joint "
                                                  "name -> k (every joint, or with a 'default' entry), or an SPD "
                                                  "n_q x n_q matrix in the hand's joint order.")
    actuation: Literal["rigid", "elastic", "soft_synergy", "eigengrasp"] = Field(
        "elastic", description="Actuation model: rigid (eq. 121), elastic (eq. 125), soft_synergy (eq. 33), "
                               "eigengrasp (eq. 121 + 62).")
    synergies: SynergyConfig | None = Field(None, description="Synergy matrix and stiffness (soft_synergy, eigengrasp).")
    inputs: list[str] | None = Field(None, description="Input variables of the FGM, overriding the model's default "
                                                       "(e.g. [u, sigma_r] for the grasp stiffness).")
    rtol: float = Field(DEFAULT_RTOL, description="Relative tolerance of every rank decision (singular values below "
                                                  "rtol * s_max count as zero).")

    @field_validator("joints", mode="before")
    @classmethod
    def _joints(cls, v):
        if v is None:
            return {}
        if not isinstance(v, dict):
            raise ValueError("joints must be a mapping joint name -> value")
        return {str(k): _finite(x, f"joint {k}") for k, x in v.items()}

    @field_validator("contacts", mode="before")
    @classmethod
    def _contacts(cls, v):
        if not isinstance(v, list) or not v:
            raise ValueError("contacts must be a non-empty list")
        return v

    @field_validator("contact_stiffness", mode="before")
    @classmethod
    def _cs(cls, v):
        return _check_contact_stiffness(v)

    @field_validator("joint_stiffness", mode="before")
    @classmethod
    def _js(cls, v):
        if isinstance(v, dict):
            if not v:
                raise ValueError("joint_stiffness mapping is empty")
            return {str(k): _positive(x, f"stiffness of {k}") for k, x in v.items()}
        if isinstance(v, (list, tuple)) and v and all(isinstance(r, (list, tuple)) for r in v):
            return _spd(_matrix(v, what="joint stiffness"), "joint stiffness")
        if isinstance(v, (list, tuple)):
            return [_positive(x, "joint stiffness entry") for x in v]
        return _positive(v, "joint stiffness")

    @field_validator("inputs", mode="before")
    @classmethod
    def _inputs(cls, v):
        if v is None:
            return v
        if isinstance(v, str):
            v = [s.strip() for s in v.split(",")]
        if not isinstance(v, list) or not v:
            raise ValueError("inputs must be a list of variable names, e.g. [u, sigma_r]")
        for s in v:
            if s not in VARIABLE_ORDER:
                close = difflib.get_close_matches(str(s), VARIABLE_ORDER, n=2, cutoff=0.5)
                hint = f"; did you mean {' or '.join(repr(c) for c in close)}?" if close else ""
                raise ValueError(f"unknown variable {s!r}{hint} (variables: {', '.join(VARIABLE_ORDER)})")
        if len(set(v)) != len(v):
            raise ValueError(f"inputs name a variable twice: {v}")
        return v

    @field_validator("rtol", mode="before")
    @classmethod
    def _rtol(cls, v):
        x = _positive(v, "rtol")
        if x >= 1:
            raise ValueError(f"rtol must be below 1, got {x:g}")
        return x

    @model_validator(mode="after")
    def _synergy_needed(self):
        if self.actuation in ("soft_synergy", "eigengrasp") and self.synergies is None:
            raise PydanticCustomError("missing_synergies", "the {model} model needs a synergies section",
                                      {"model": self.actuation})
        return self


# ------------------------------------------------------------------------------------------------
# pydantic error -> one line
def format_loc(loc) -> str:
    """``("contacts", 2, "normal")`` -> ``"contacts[2].normal"``."""
    out = ""
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        else:
            out += ("." if out else "") + str(part)
    return out


def translate_validation_error(err: ValidationError, file: str | None) -> ConfigError:
    """The first pydantic error as a one-line ConfigError (field path + problem)."""
    e = err.errors(include_url=False)[0]
    loc = list(e.get("loc", ()))
    typ = e.get("type", "")
    msg = e.get("msg", "invalid value")
    ctx = e.get("ctx") or {}
    if typ == "unknown_key":
        loc.append(ctx.get("key", "?"))
    if typ == "missing_synergies":
        loc.append("synergies")
    if typ == "row_length":
        loc.append(ctx.get("joint", "?"))
        msg = f"has {ctx.get('got')} entries, expected {ctx.get('n')} (as the first row)"
    for prefix in ("Value error, ", "Assertion failed, "):
        if msg.startswith(prefix):
            msg = msg[len(prefix):]
    if typ == "missing":
        msg = "required field is missing"
    elif typ == "literal_error":
        msg = f"{msg}, got {e.get('input')!r}"
    elif typ in ("float_parsing", "float_type", "string_type", "list_type", "dict_type", "model_type",
                 "int_type", "int_parsing", "finite_number"):
        msg = f"{msg}, got {e.get('input')!r}"
    n = len(err.errors())
    if n > 1:
        msg += f" (and {n - 1} more error{'s' if n > 2 else ''})"
    return ConfigError(msg, file=file, field=format_loc(loc) or None)


def validate_mapping(data: dict, file: str | None = None) -> GraspConfig:
    try:
        return GraspConfig.model_validate(data)
    except ValidationError as err:
        raise translate_validation_error(err, file) from None


def load_config(path: str | os.PathLike) -> GraspConfig:
    """Read and validate a YAML file (schema only; :func:`build_grasp` checks it against the hand)."""
    return validate_mapping(read_yaml(path), str(path))


def json_schema() -> dict:
    """JSON Schema of the configuration (for editor completion)."""
    s = GraspConfig.model_json_schema()
    s["$schema"] = "https://json-schema.org/draft/2020-12/schema"
    s["title"] = "graspkit grasp configuration"
    return s


# ------------------------------------------------------------------------------------------------
# config -> Grasp
class BuiltGrasp:
    """What :func:`build_grasp` produces: the hand, the contacts, the object frame, the Grasp, the
    preload and its balance check, the actuation settings and the warnings collected on the way."""

    def __init__(self, **kw):
        self.__dict__.update(kw)


def _err(msg, file, field):
    return ConfigError(msg, file=file, field=field)


def _rel(base: Path, p: str) -> Path:
    q = Path(os.path.expanduser(p))
    return Path(os.path.normpath(q if q.is_absolute() else (base / q)))


def _looks_like_path(s: str) -> bool:
    return s.endswith((".urdf", ".xml")) or "/" in s or os.sep in s


def load_hand(cfg: GraspConfig, base: Path, file: str | None):
    from .hand import Hand

    src = cfg.hand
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


def _joint_stiffness(cfg: GraspConfig, joint_names, file) -> np.ndarray:
    v, n = cfg.joint_stiffness, len(joint_names)
    if isinstance(v, float):
        return v * np.eye(n)
    if isinstance(v, dict):
        default = v.get("default")
        unknown = [k for k in v if k != "default" and k not in joint_names]
        if unknown:
            close = difflib.get_close_matches(unknown[0], joint_names, n=1)
            hint = f"; did you mean {close[0]!r}?" if close else ""
            raise _err(f"unknown joint {unknown[0]!r}{hint}", file, f"joint_stiffness.{unknown[0]}")
        missing = [j for j in joint_names if j not in v]
        if missing and default is None:
            raise _err(f"no stiffness for joint(s) {', '.join(missing)} (list every joint or add a 'default' entry)",
                       file, "joint_stiffness")
        return np.diag([v.get(j, default) for j in joint_names])
    K = np.asarray(v, dtype=float)
    if K.ndim == 1:
        if K.size != n:
            raise _err(f"has {K.size} entries but the hand has {n} joints ({', '.join(joint_names)})", file,
                       "joint_stiffness")
        return np.diag(K)
    if K.shape != (n, n):
        raise _err(f"matrix must be {n}x{n} (the hand's joints), got {K.shape[0]}x{K.shape[1]}", file, "joint_stiffness")
    return K


def _read_matrix_file(path: Path, file, field) -> tuple[np.ndarray, list[str] | None]:
    if not path.is_file():
        raise _err(f"synergy file not found: {path}", file, field)
    try:
        if path.suffix == ".npy":
            M = np.load(path, allow_pickle=False)
            names = None
        elif path.suffix in (".csv", ".txt"):
            rows = [ln for ln in path.read_text(encoding="utf-8").splitlines() if ln.strip() and not ln.lstrip().startswith("#")]
            cells = [[c.strip() for c in ln.split(",")] for ln in rows]
            names = None

            def num(c):
                try:
                    return float(c)
                except ValueError:
                    return None
            if cells and num(cells[0][0]) is None and all(num(c) is not None for c in cells[0][1:]) and len(cells[0]) > 1:
                names = [r[0] for r in cells]            # first column: joint names
                cells = [r[1:] for r in cells]
            elif cells and all(num(c) is None for c in cells[0]):
                cells = cells[1:]                         # header row
                if cells and len(cells[0]) > 1 and num(cells[0][0]) is None:
                    names = [r[0] for r in cells]        # header row, then a first column of joint names
                    cells = [r[1:] for r in cells]
            vals = [[num(c) for c in r] for r in cells]
            if any(x is None for r in vals for x in r):
                raise ValueError("non-numeric entry")
            if len({len(r) for r in vals}) > 1:
                raise ValueError("rows have different lengths")
            M = np.asarray(vals, dtype=float)
        else:
            raise _err(f"synergy file must be .npy or .csv, got {path.name}", file, field)
    except ConfigError:
        raise
    except Exception as err:  # noqa: BLE001 (numpy raises many kinds)
        raise _err(f"cannot read {path}: {err}", file, field) from None
    M = np.atleast_2d(np.asarray(M, dtype=float))
    if M.ndim != 2 or M.size == 0:
        raise _err(f"{path.name} must hold a 2-D matrix (joints x synergies), got shape {M.shape}", file, field)
    if not np.all(np.isfinite(M)):
        raise _err(f"{path.name} holds NaN or inf", file, field)
    return M, names


def _synergies(cfg: GraspConfig, hand, base: Path, file) -> tuple[np.ndarray, np.ndarray, list[str]]:
    sc = cfg.synergies
    names_j = list(hand.joint_names)
    nq = len(names_j)
    if sc.matrix is not None:
        unknown = [j for j in sc.matrix if j not in names_j]
        if unknown:
            close = difflib.get_close_matches(unknown[0], names_j, n=1)
            hint = f"; did you mean {close[0]!r}?" if close else ""
            raise _err(f"unknown joint {unknown[0]!r}{hint}", file, f"synergies.matrix.{unknown[0]}")
        ns = len(next(iter(sc.matrix.values())))
        S = np.zeros((nq, ns))
        for j, row in sc.matrix.items():
            S[names_j.index(j)] = row
        field = "synergies.matrix"
    else:
        if sc.file is not None:
            field = "synergies.file"
            M, row_names = _read_matrix_file(_rel(base, sc.file), file, field)
        else:
            field = "synergies.set"
            urdf = getattr(hand, "urdf_path", None)
            folder = Path(urdf).parent if urdf else None
            cand = folder / f"{sc.set}_synergies.csv" if folder else None
            if cand is None or not cand.is_file():
                shipped = sorted(p.name[: -len("_synergies.csv")] for p in folder.glob("*_synergies.csv")) if folder else []
                raise _err(f"no synergy set {sc.set!r} shipped with hand {hand.name!r}"
                           + (f" (available: {', '.join(shipped)})" if shipped else " (it ships none)"), file, field)
            M, row_names = _read_matrix_file(cand, file, field)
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
    k = sc.stiffness
    if isinstance(k, float):
        Ks = k * np.eye(ns)
    else:
        Ks = np.asarray(k, dtype=float)
        if Ks.ndim == 1:
            if Ks.size != ns:
                raise _err(f"has {Ks.size} entries for {ns} synergies", file, "synergies.stiffness")
            Ks = np.diag(Ks)
        elif Ks.shape != (ns, ns):
            raise _err(f"must be {ns}x{ns}, got {Ks.shape[0]}x{Ks.shape[1]}", file, "synergies.stiffness")
    names = sc.names or [f"s{i + 1}" for i in range(ns)]
    if len(names) != ns:
        raise _err(f"{len(names)} names for {ns} synergies", file, "synergies.names")
    return S, Ks, list(names)


def build_grasp(cfg: GraspConfig, path: str | os.PathLike | None = None) -> BuiltGrasp:
    """Check a validated config against its hand and build the :class:`graspkit.grasp.Grasp`.

    Checks: the hand loads, joint and link names exist, contact models fit the plane, preload
    shapes fit the contacts and the preload balances the external wrench (G f + w = 0).
    """
    from .contacts import PLANAR_MODELS, Contact
    from .grasp import Grasp, ObjectFrame

    file = None if path is None else str(path)
    base = Path(path).resolve().parent if path is not None else Path.cwd()
    notes: list[str] = []
    hand, hand_notes = load_hand(cfg, base, file)
    notes += hand_notes
    planar = cfg.plane == "xy"

    # joints
    for j in cfg.joints:
        try:
            hand.joint_index(j)
        except GraspkitError as err:
            raise _err(str(err).split(": ", 1)[-1] if str(err).startswith(hand.name) else str(err), file,
                       f"joints.{j}") from None
    try:
        notes += hand.set_configuration(dict(cfg.joints))
    except GraspkitError as err:
        raise _err(str(err), file, "joints") from None

    # contacts
    contacts, seen = [], set()
    for i, cc in enumerate(cfg.contacts):
        where = f"contacts[{i}]"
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
            close = difflib.get_close_matches(cc.link, hand.link_names, n=2, cutoff=0.5)
            hint = f"; did you mean {' or '.join(repr(c) for c in close)}?" if close else ""
            raise _err(f"unknown link {cc.link!r} of hand {hand.name!r}{hint}", file, f"{where}.link")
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
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            try:
                c = Contact(name=name, link=cc.link, point=tuple(cc.point), normal=None if cc.normal is None else
                            tuple(cc.normal), rotation=None if cc.rotation is None else np.asarray(cc.rotation),
                            frame=cc.frame, model=model,
                            stiffness=np.asarray(stiff) if isinstance(stiff, list) else stiff)
            except GraspkitError as err:
                raise _err(str(err), file, where) from None
        notes += [str(w.message) for w in caught]
        contacts.append(c)

    # object
    pose = cfg.object.pose
    shape = None
    if cfg.object.shape is not None and cfg.object.shape.type != "none":
        shape = {k: v for k, v in cfg.object.shape.model_dump().items() if v is not None}
    obj = ObjectFrame(position=None if pose.position is None else tuple(pose.position),
                      rotation=pose.rotation_matrix(), u_param=cfg.object.u_param, shape=shape)

    # joint stiffness and synergies
    Kq = _joint_stiffness(cfg, list(hand.joint_names), file)
    S = Ks = None
    syn_names: list[str] = []
    if cfg.synergies is not None:
        S, Ks, syn_names = _synergies(cfg, hand, base, file)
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

    def make(preload_vec):
        try:
            return Grasp(hand, contacts, obj, preload=preload_vec, Kq=Kq,
                         S=S if cfg.actuation in ("soft_synergy", "eigengrasp") else None,
                         Ks=Ks if cfg.actuation in ("soft_synergy", "eigengrasp") else None, planar=planar)
        except GraspkitError as err:
            raise _err(str(err), file, None) from None

    grasp0 = make(np.zeros(ctot))
    try:
        G = _grasp_matrix(grasp0)
    except GraspkitError as err:
        raise _err(str(err), file, "contacts") from None
    if G.shape != (nw, ctot):
        raise _err(f"internal: grasp matrix has shape {G.shape}, expected {(nw, ctot)}", file, None)

    if pre.forces is not None:
        fv = pre.forces
        if isinstance(fv, dict):
            unknown = [k for k in fv if k not in [c.name for c in contacts]]
            if unknown:
                close = difflib.get_close_matches(unknown[0], [c.name for c in contacts], n=1)
                hint = f"; did you mean {close[0]!r}?" if close else ""
                raise _err(f"unknown contact {unknown[0]!r}{hint}", file, f"preload.forces.{unknown[0]}")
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
        f_bar = -np.linalg.pinv(G) @ w_bar
        if pre.squeeze:
            fn = np.zeros(ctot)
            k = 0
            for c in contacts:
                idx = [i for i, lab in enumerate(c.labels) if lab.endswith(".fy" if c.planar else ".fz")]
                for i in idx:
                    fn[k + i] = pre.squeeze
                k += c.size
            P = np.eye(ctot) - np.linalg.pinv(G) @ G
            f_int = P @ fn
            if np.linalg.norm(f_int) < 1e-9 * max(1.0, abs(pre.squeeze)):
                notes.append("preload.squeeze: the normal pushes have no internal component (the contacts cannot squeeze)")
            f_bar = f_bar + f_int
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
    grasp = make(f_bar)
    return BuiltGrasp(config=cfg, path=file, base=base, hand=hand, contacts=contacts, object=obj, grasp=grasp,
                      preload=f_bar, external_wrench=w_bar, balance_error=err, preload_source=how,
                      Kq=Kq, S=S, Ks=Ks, synergy_names=syn_names, planar=planar, notes=notes)


def _grasp_matrix(grasp) -> np.ndarray:
    """G of a Grasp at its reference (eq. 6), without the Hessians a full linearisation needs."""
    from .grasp import PLANAR_INDICES, contact_frames, contact_poses_world, grasp_matrix_body
    from .spatial import homogeneous

    g_ac = contact_poses_world(grasp.hand, contact_frames(grasp.hand, grasp.contacts))
    p_b = (np.mean([g[:3, 3] for g in g_ac], axis=0) if grasp.obj.position is None
           else np.asarray(grasp.obj.position, float))
    R_b = np.eye(3) if grasp.obj.rotation is None else np.asarray(grasp.obj.rotation, float)
    G = grasp_matrix_body(homogeneous(R_b, p_b), g_ac, [c.B for c in grasp.contacts])
    return G[PLANAR_INDICES] if grasp.planar else G
