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

Start-up cost (every command that reads a config builds this schema once per process): the field
annotations are real types, not strings (no ``from __future__ import annotations``: pydantic would
evaluate every string again), and the sections are built with ``defer_build``: only
:class:`GraspConfig`'s validator is made (holding every section's schema) when a config is first
validated, instead of one validator and serializer per section at import; a section validated on
its own builds its own on first use.
"""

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

__all__ = ["GraspConfig", "load_config", "json_schema", "format_loc", "translate_validation_error", "shape_fields"]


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

    model_config = ConfigDict(extra="forbid", validate_default=True, defer_build=True)   # built on first use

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
    point: list[float] | None = Field(None, description="Contact point [m], 3 numbers, in `frame` coordinates. Omit "
                                                      "(with normal) to find it on the surfaces: the nearest point "
                                                      "of the link's collision geometry and object.shape, on the "
                                                      "object, with the object's inward normal there.")
    normal: list[float] | None = Field(None, description="Contact normal pointing INTO the object, in `frame` axes "
                                                         "(normalised: silently when its length is within 0.1% of 1, with a note otherwise; not zero). Spatial models: the contact frame's z "
                                                         "axis; planar models: its y axis. Omit in planar problems for "
                                                         "a frame parallel to the world (palm) axes.")
    rotation: list[list[float]] | None = Field(None, description="Explicit 3x3 rotation of the contact frame (columns = "
                                                                 "its axes in `frame` axes); overrides `normal` for the frame. With both, "
                                                                 "`normal` is only the true normal for friction "
                                                                 "(e.g. a frame parallel to the palm).")
    frame: Literal["link", "world"] = Field("link", description="Frame of `point`, `normal` and `rotation`: the link "
                                                                 "frame, or the world (palm) frame {A} at the "
                                                                 "reference configuration.")
    model: str | None = Field(None, description="Contact model: frictionless, hard_finger, soft_finger, complete; "
                                                "planar: planar_frictionless, planar_hard_finger, planar_complete. "
                                                "Default: hard_finger (planar_hard_finger when plane is set).")
    stiffness: Any = Field(None, description="Contact stiffness: a number k [N/m] (k*I), a mapping {normal, tangential, "
                                             "torsional, rolling} [N/m, N*m/rad], or a full SPD c_i x c_i matrix. "
                                             "Default: the top-level contact_stiffness.")
    friction: float | None = Field(None, description="Friction coefficient mu (> 0) of this contact (graspkit forces, "
                                                     "quality); default: the top-level friction.")
    torsional_friction: float | None = Field(None, description="Soft fingers: torsional friction gamma [m], "
                                                               "|m_n| <= gamma f_n; default: the top-level "
                                                               "torsional_friction.")
    bilateral: bool = Field(False, description="The contact can pull (glued, suction): no friction cone, and a "
                                               "preload with a negative normal force is accepted.")

    @field_validator("friction", "torsional_friction", mode="before")
    @classmethod
    def _mu(cls, v, info):
        return None if v is None else _positive(v, info.field_name)

    @field_validator("point", mode="before")
    @classmethod
    def _point(cls, v):
        return None if v is None else _vector(v, 3, "point")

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
        from ..kinematics.contacts import STIFFNESS_KEYS

        bad = [k for k in v if k not in STIFFNESS_KEYS]
        if bad:
            raise ValueError(UnknownName("stiffness key", bad[0], STIFFNESS_KEYS).message)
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

    type: Literal["sphere", "box", "cylinder", "capsule", "mesh", "circle", "square", "none"] = Field(
        ..., description="sphere (radius), box (size), cylinder (radius, length), capsule (radius, length), mesh "
                         "(file, scale; its convex hull is used for contact), planar circle (radius), planar square "
                         "(size), or none. The shape is the object's collision geometry at object.pose.")
    radius: float | None = Field(None, description="Radius [m] (sphere, cylinder, capsule, circle).")
    size: list[float] | None = Field(None, description="Side lengths [m] (box: 3, square: 2 or 1).")
    length: float | None = Field(None, description="Length [m] along the {B} z axis (cylinder; capsule: between "
                                                   "the centres of its end spheres).")
    file: str | None = Field(None, description="Mesh file (STL, OBJ, PLY, ...), relative to this YAML file.")
    scale: float | list[float] | None = Field(None, description="Mesh scale: a number or 3 numbers (default 1).")

    @field_validator("scale", mode="before")
    @classmethod
    def _scale(cls, v):
        if v is None or not isinstance(v, (list, tuple)):
            return None if v is None else _positive(v, "scale")
        s = _vector(v, 3, "scale")
        if any(x <= 0 for x in s):
            raise ValueError("scale entries must be positive")
        return s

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
                "capsule": ["radius", "length"], "mesh": ["file"], "square": ["size"], "none": [],
                "point": []}[self.type]
        missing = [k for k in need if getattr(self, k) is None]
        if missing:
            raise ValueError(f"a {self.type} needs {', '.join(missing)}")
        return self


def shape_fields(shape: ShapeConfig) -> dict:
    """The given fields of a shape section (``ShapeConfig`` or ``LinkShapeConfig``) as a plain dict
    (lists copied), the fields left at None omitted: ``shape.model_dump()`` without its None values.

    A shape holds only strings, numbers and lists of them, so the dict is read off the fields: a
    section is built lazily (``defer_build``), and its ``model_dump`` would first build the
    section's own validator and serializer (~1 ms), which loading a config otherwise never needs."""
    def plain(v):
        return [plain(x) for x in v] if isinstance(v, list) else v

    return {k: plain(v) for k in type(shape).model_fields if (v := getattr(shape, k)) is not None}


class LinkShapeConfig(ShapeConfig):
    """Collision geometry of a hand link, in link coordinates (replaces the URDF's for that link)."""

    type: Literal["sphere", "box", "cylinder", "capsule", "mesh", "point"] = Field(
        ..., description="sphere (radius), box (size), cylinder or capsule (radius, length, along the shape's z), "
                         "mesh (file: its convex hull), or point (a zero-size tip).")
    position: list[float] | None = Field(None, description="Shape centre in link coordinates [m] (default origin).")
    rotation: list[list[float]] | None = Field(None, description="3x3 rotation of the shape in the link frame.")
    rpy: list[float] | None = Field(None, description="Alternative to rotation: roll, pitch, yaw [rad].")

    @field_validator("position", "rpy", mode="before")
    @classmethod
    def _vec3(cls, v, info):
        return None if v is None else _vector(v, 3, info.field_name)

    @field_validator("rotation", mode="before")
    @classmethod
    def _rot(cls, v):
        return _rotation(v)


class HandConfig(_Strict):
    """A hand selected out of a robot: the other joints are locked (Pinocchio reduced model)."""

    model: str = Field(..., description="Robot: an example-robot-data name (see `graspkit models`, e.g. "
                                        "g1_29dof_with_hand_rev_1_0, talos_full_v2) or a URDF path.")
    joints: list[str] | None = Field(None, description="The hand's joints (every other joint is locked).")
    root_link: str | None = Field(None, description="Alternative to joints: every moving joint below this link; "
                                                    "the world frame is then this link's frame.")
    locked: dict[str, float] = Field(default_factory=dict, description="Values of locked joints [rad or m] "
                                                                        "(default 0 clipped into the limits).")
    prefix_map: dict[str, str] = Field(default_factory=dict, description="<mimic> leader names as written -> the "
                                                                          "real joint names (fixes URDFs whose "
                                                                          "mimic tags miss a prefix).")

    @model_validator(mode="after")
    def _one(self):
        if (self.joints is None) == (self.root_link is None):
            raise ValueError("select the hand with exactly one of joints or root_link")
        return self


class ClosingConfig(_Strict):
    """How `graspkit close` closes the hand (command-line options override)."""

    direction: dict[str, float] | None = Field(None, description="Closing direction of a fully actuated hand: "
                                                                 "joint -> rate (unlisted joints do not move).")
    synergy: int | None = Field(None, description="Close along synergy column K (1-based); default: all columns "
                                                  "at equal rates.")
    rates: list[float] | None = Field(None, description="Synergy rates when closing along all columns (default: "
                                                        "all 1), e.g. [-1, 0] to close along minus the first.")
    mode: Literal["freeze", "rigid", "compliant"] = Field("freeze", description="freeze: stop the joints from a "
                                                          "touching link back to the base; rigid: stop every joint "
                                                          "at the first touch; compliant: keep driving the "
                                                          "synergy reference (preload from the joint springs).")
    gap: float = Field(1e-4, description="A link touches below this gap [m] (default 0.1 mm).")
    max_step: float = Field(0.02, description="Largest joint change per closing step [rad or m].")
    squeeze: float = Field(0.0, description="Synergy reference driven on after the last touch (preload).")

    @field_validator("direction", mode="before")
    @classmethod
    def _dir(cls, v):
        if v is None:
            return v
        if not isinstance(v, dict) or not v:
            raise ValueError("direction must be a mapping joint name -> rate")
        return {str(k): _finite(x, f"rate of {k}") for k, x in v.items()}

    @field_validator("gap", "max_step", mode="before")
    @classmethod
    def _pos(cls, v, info):
        return _positive(v, info.field_name)

    @field_validator("rates", mode="before")
    @classmethod
    def _rates(cls, v):
        return None if v is None else _vector(v, None, "rates")

    @model_validator(mode="after")
    def _one_way(self):
        if self.direction is not None and (self.rates is not None or self.synergy is not None):
            raise ValueError("give either direction (fully actuated) or synergy/rates, not both")
        return self

    @field_validator("synergy", mode="before")
    @classmethod
    def _syn(cls, v):
        if v is not None and (isinstance(v, bool) or not isinstance(v, int) or v < 1):
            raise ValueError(f"synergy must be a positive integer (1-based column), got {v!r}")
        return v


class ObjectConfig(_Strict):
    """The grasped object: the pose of its frame {B}, the parametrisation of u and its shape."""

    pose: PoseConfig = Field(default_factory=PoseConfig, description="Pose of {B} in the world frame.")
    u_param: Literal["world", "body"] = Field("world", description="Parametrisation of the object configuration u: "
                                                                   "'world' (translation of the {B} origin along world "
                                                                   "axes [m], rotation about world-parallel axes through "
                                                                   "it [rad]) or 'body' (body twist coordinates).")
    shape: ShapeConfig | None = Field(None, description="Shape, for reports and figures.")
    mass: float | None = Field(None, description="Mass [kg]: its weight m*gravity, fixed in the world and applied at "
                                                 "center_of_mass, is added to preload.external_wrench (w-bar).")
    gravity: list[float] | None = Field(None, description="Gravity acceleration [m/s^2], world components; default "
                                                          "[0, 0, -9.81] ([0, -9.81, 0] in planar problems).")
    center_of_mass: list[float] | None = Field(None, description="Centre of mass [m] in {B} coordinates; default "
                                                                 "the {B} origin.")

    @field_validator("mass", mode="before")
    @classmethod
    def _mass(cls, v):
        return None if v is None else _positive(v, "mass")

    @field_validator("gravity", "center_of_mass", mode="before")
    @classmethod
    def _vec3(cls, v, info):
        return None if v is None else _vector(v, 3, info.field_name)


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
    world_fixed: bool = Field(False, description="external_wrench is fixed in the world (its {B} components turn "
                                                 "when the object rotates: the load stiffness enters the grasp "
                                                 "stiffness, compliance and stability check). The weight from "
                                                 "object.mass always is.")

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
    hessian: Any = Field(None, description="Non-constant synergies (Sigma != 0, eqs. 30-33): the map q_r = f(sigma) "
                                           "given by its Jacobian S (matrix/file/set) and, here, its second "
                                           "derivatives at the reference: joint -> symmetric n_sigma x n_sigma matrix "
                                           "d2 q_r,j / d sigma2 [rad per unit sigma^2] (a number for one synergy). "
                                           "Joints not listed: zero. Then Sigma = sum_j tau_j H_j (eq. 31).")

    @field_validator("hessian", mode="before")
    @classmethod
    def _hessian(cls, v):
        if v is None:
            return v
        if not isinstance(v, dict) or not v:
            raise ValueError("hessian must be a mapping joint name -> n_sigma x n_sigma matrix (a number for one synergy)")
        out = {}
        for j, m in v.items():
            M = [[_finite(m, f"hessian of {j}")]] if not isinstance(m, (list, tuple)) else _matrix(m, what=f"hessian of {j}")
            if len(M) != len(M[0]) or not np.allclose(M, np.transpose(M), rtol=1e-9, atol=1e-12):
                raise ValueError(f"hessian of {j} must be a symmetric square matrix")
            out[str(j)] = M
        return out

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


class DisturbanceConfig(_Strict):
    """The disturbance set resisted by the optimal command of ``graspkit forces``: changes of the
    external wrench on the object, {B} components [N, N*m] (6 entries, 3 planar)."""

    wrenches: list[list[float]] | None = Field(None, description="A list of disturbance wrenches (vertices); each, "
                                                                  "and no disturbance, must be resisted.")
    box: list[float] | None = Field(None, description="Half-widths h >= 0 of the box |dw_k| <= h_k; its 2^k "
                                                      "vertices are resisted (exact for the box, by convexity).")

    @field_validator("wrenches", mode="before")
    @classmethod
    def _wrenches(cls, v):
        if v is None:
            return v
        if not isinstance(v, (list, tuple)) or not all(isinstance(r, (list, tuple)) for r in v):
            raise ValueError("wrenches must be a list of wrenches (lists of numbers)")
        return [_vector(r, what=f"wrench {k}") for k, r in enumerate(v)]

    @field_validator("box", mode="before")
    @classmethod
    def _box(cls, v):
        if v is None:
            return v
        h = _vector(v, what="box")
        if any(x < 0 for x in h):
            raise ValueError(f"box half-widths must be >= 0, got {h}")
        return h


class GraspConfig(_Strict):
    """A grasp to analyse (the top level of a graspkit YAML file)."""

    name: str | None = Field(None, description="A title for reports.")
    description: str | None = Field(None, description="Free text.")
    hand: str | HandConfig = Field(..., description="URDF path (relative to this YAML file) or a model name: a folder "
                                                    "of the bundled graspkit/models/ (e.g. paper_precision) or an "
                                                    "example-robot-data URDF (e.g. allegro_right_hand); or a mapping "
                                                    "{model, joints | root_link, locked, prefix_map} selecting one "
                                                    "hand out of a robot.")
    plane: Literal["xy"] | None = Field(None, description="'xy' for planar problems (u, w = vx, vy, wz / fx, fy, mz); "
                                                          "omit for spatial problems.")
    joints: dict[str, float] = Field(default_factory=dict, description="Reference joint configuration by joint "
                                                                        "name [rad or m]; unnamed joints are 0 clipped "
                                                                        "into their limits.")
    contacts: list[ContactConfig] | Literal["auto"] = Field(..., description="The contacts (at least one), or "
                                                                          "'auto': every distal link touching the "
                                                                          "object (within gap_tolerance).")
    link_geometry: dict[str, LinkShapeConfig | list[LinkShapeConfig]] = Field(
        default_factory=dict, description="Collision geometry by link name, in link coordinates (replaces the "
                                          "URDF's <collision> of that link), e.g. a fingertip sphere.")
    gap_tolerance: float = Field(1e-3, description="Largest gap or penetration [m] of a contact found on the "
                                                   "surfaces, and of a given point from both surfaces (warning).")
    closing: ClosingConfig = Field(default_factory=ClosingConfig, description="Settings of `graspkit close`.")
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
    friction: float | None = Field(None, description="Default friction coefficient mu (> 0) of every contact "
                                                     "(graspkit forces, quality); --mu overrides it.")
    torsional_friction: float | None = Field(None, description="Default torsional friction gamma [m] of soft fingers "
                                                               "(|m_n| <= gamma f_n).")
    fmin: float | None = Field(None, description="Smallest normal force of every (unilateral) contact [N], >= 0.")
    fmax: float | None = Field(None, description="Largest magnitude of every contact force |f_i| [N] (force part).")
    disturbances: DisturbanceConfig | None = Field(None, description="Disturbance set resisted by the optimal command.")

    @field_validator("friction", "torsional_friction", mode="before")
    @classmethod
    def _friction(cls, v, info):
        return None if v is None else _positive(v, info.field_name)

    @field_validator("fmin", mode="before")
    @classmethod
    def _fmin(cls, v):
        if v is None:
            return v
        x = _finite(v, "fmin")
        if x < 0:
            raise ValueError(f"fmin must be >= 0, got {x:g}")
        return x

    @field_validator("fmax", mode="before")
    @classmethod
    def _fmax(cls, v, info):
        if v is None:
            return v
        x = _positive(v, "fmax")
        fmin = info.data.get("fmin")
        if fmin is not None and x < fmin:
            raise ValueError(f"fmax ({x:g}) is smaller than fmin ({fmin:g})")
        return x

    @field_validator("joints", mode="before")
    @classmethod
    def _joints(cls, v):
        if v is None:
            return {}
        if not isinstance(v, dict):
            raise ValueError("joints must be a mapping joint name -> value")
        return {str(k): _finite(x, f"joint {k}") for k, x in v.items()}

    @field_validator("gap_tolerance", mode="before")
    @classmethod
    def _gap(cls, v):
        return _positive(v, "gap_tolerance")

    @field_validator("contacts", mode="before")
    @classmethod
    def _contacts(cls, v):
        from ..io.limits import LIMITS, limit

        if v == "auto":
            return v
        if not isinstance(v, list) or not v:
            raise ValueError("contacts must be a non-empty list (or 'auto')")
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


_UNION_TAGS = ("str", "HandConfig", "LinkShapeConfig")
_BRANCH_TYPES = ("literal_error", "string_type", "model_type", "model_attributes_type", "dict_type", "list_type")


def _is_union_tag(part) -> bool:
    """Pydantic names the branch of a union in error locations (``list[ContactConfig]``,
    ``literal['auto']``, ``HandConfig``, ...): not a field of the file."""
    return isinstance(part, str) and ("[" in part or part in _UNION_TAGS)


def _union_errors(err: ValidationError) -> list[dict]:
    """The errors with union branch tags removed from their locations; the errors of the branch
    that does not match the input's kind (e.g. ``'auto'`` when a list was given) are dropped."""
    errs = err.errors(include_url=False)
    kept = [e for e in errs if not (e.get("type") in _BRANCH_TYPES and e.get("loc") and _is_union_tag(e["loc"][-1]))]
    out = []
    for e in kept or errs:
        e = dict(e)
        e["loc"] = tuple(p for p in e.get("loc", ()) if not _is_union_tag(p))
        out.append(e)
    return out


def translate_validation_error(err: ValidationError, file: str | None) -> ConfigError:
    """The first pydantic error as a one-line ConfigError (field path + problem)."""
    errors = _union_errors(err)
    e = errors[0]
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
    n = len(errors)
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


