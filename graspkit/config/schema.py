"""The YAML grasp configuration: schema (pydantic v2), validation and loading (the grasp is built
from it by :mod:`graspkit.config.build`; YAML is read by :mod:`graspkit.config.reader`).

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

import math
import os
from typing import Any, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator
from pydantic_core import PydanticCustomError

from ..core.fgm import VARIABLE_ORDER
from ..core.rank import DEFAULT_RTOL
from ..exceptions import ConfigError, GraspkitError, UnknownName
from ..io.sanitize import short
from .reader import read_yaml

__all__ = ["GraspConfig", "load_config", "json_schema", "format_loc", "translate_validation_error"]


# ------------------------------------------------------------------------------------------------
# schema helpers
#: Largest magnitude of a number in a configuration: beyond it products overflow (a stiffness of
#: 1e308 has no converging eigenvalues), so such values are refused at their field.
MAX_MAGNITUDE: float = 1e100


def _finite(x: Any, what: str = "value") -> float:
    if isinstance(x, bool) or not isinstance(x, (int, float)):
        raise ValueError(f"{what} must be a number, got {short(x)}")
    try:
        x = float(x)
    except OverflowError:
        raise ValueError(f"{what} is out of range ({len(str(abs(x)))} digits)") from None
    if not math.isfinite(x):
        raise ValueError(f"{what} must be finite, got {x}")
    if abs(x) > MAX_MAGNITUDE:
        raise ValueError(f"{what} is out of range, got {x:g} (|x| must be at most {MAX_MAGNITUDE:g})")
    return x


def _vector(v: Any, n: int | None = None, what: str = "vector") -> list[float]:
    if not isinstance(v, (list, tuple)):
        raise ValueError(f"{what} must be a list of numbers, got {short(v)}")
    out = [_finite(x, f"{what} entry {k}") for k, x in enumerate(v)]
    if n is not None and len(out) != n:
        raise ValueError(f"{what} must have {n} entries, got {len(out)}")
    return out


def _matrix(v: Any, shape: tuple[int | None, int | None] = (None, None), what: str = "matrix") -> list[list[float]]:
    if not isinstance(v, (list, tuple)) or not v or not all(isinstance(r, (list, tuple)) for r in v):
        raise ValueError(f"{what} must be a list of rows (a list of lists of numbers), got {short(v)}")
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
    from ..core.linearization import check_stiffness

    try:
        check_stiffness(what, np.asarray(rows, dtype=float))
    except GraspkitError as err:
        raise ValueError(str(err)) from None
    return rows


def _rotation(v: Any) -> list[list[float]] | None:
    """A 3x3 proper rotation (the test of spatial.is_rotation, as Contact and ObjectFrame use it)."""
    from ..kinematics.spatial import is_rotation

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
                    raise PydanticCustomError("unknown_key", f"keys must be strings, got {short(key)}".replace("{", "{{").replace("}", "}}"),
                                              {"key": str(key)})
                if key not in allowed:
                    msg = UnknownName("key", key, allowed, cutoff=0.6, note=f"allowed: {', '.join(allowed)}").message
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
        from ..kinematics.contacts import CONTACT_MODELS

        if v is None:
            return v
        if not isinstance(v, str) or v not in CONTACT_MODELS:
            raise ValueError(UnknownName("contact model", v, CONTACT_MODELS).message)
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
            raise ValueError(UnknownName("stiffness key", bad[0], ("normal", "tangential", "torsional", "rolling")).message)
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
            from ..kinematics.spatial import rotation_rpy

            return rotation_rpy(*self.rpy)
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
        raise ValueError(f"forces must be a mapping contact name -> list, or a list of lists, got {short(v)}")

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
            raise ValueError(f"count must be a positive integer, got {short(v)}")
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
                                       "bundled graspkit/models/ (e.g. paper_precision) or an example-robot-data URDF "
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
        from ..io.limits import LIMITS, limit

        if not isinstance(v, list) or not v:
            raise ValueError("contacts must be a non-empty list")
        if len(v) > limit("contacts"):
            lim = LIMITS["contacts"]
            raise ValueError(f"{len(v)} contacts exceed the limit of {limit('contacts')} (raise it with "
                             f"{lim.env}={len(v)})")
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
                raise ValueError(UnknownName("variable", s, VARIABLE_ORDER).message)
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
    def _pushing_squeeze(self):
        sq = self.preload.squeeze
        if sq is not None and sq < 0 and not all(getattr(c, "bilateral", False) for c in self.contacts):
            raise PydanticCustomError("negative_squeeze", "a negative squeeze ({sq}) makes every contact pull; contacts "
                                      "can only push, so the squeeze must be positive (unless every contact is "
                                      "bilateral)", {"sq": f"{sq:g}"})
        return self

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
    if typ == "negative_squeeze":
        loc += ["preload", "squeeze"]
    if typ == "row_length":
        loc.append(ctx.get("joint", "?"))
        msg = f"has {ctx.get('got')} entries, expected {ctx.get('n')} (as the first row)"
    for prefix in ("Value error, ", "Assertion failed, "):
        if msg.startswith(prefix):
            msg = msg[len(prefix):]
    if typ == "missing":
        msg = "required field is missing"
    elif typ == "literal_error":
        msg = f"{msg}, got {short(e.get('input'))}"
    elif typ in ("float_parsing", "float_type", "string_type", "list_type", "dict_type", "model_type",
                 "int_type", "int_parsing", "finite_number"):
        msg = f"{msg}, got {short(e.get('input'))}"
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


