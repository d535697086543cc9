"""The Python API that mirrors the ``graspkit`` command.

>>> import graspkit
>>> g = graspkit.load("configs/paper_precision_synergy.yaml")
>>> res = g.analyze()              # Analysis: prints as a report, .to_dict() is the JSON report
>>> r = g.respond(sigma_r=[1.0])   # Response of every FGM variable (Find-X)
>>> r["f"]
array([ 0.9039,  0.    , -0.9039,  0.    ])

Every result prints well in a terminal (``__str__``/``__repr__``) and in a notebook
(``_repr_markdown_``).
"""

from __future__ import annotations

import os
import time
from functools import cached_property
from pathlib import Path
from typing import Mapping, Sequence

import numpy as np

from .config.build import BuiltGrasp, build_grasp
from .config.reader import config_path
from .config.schema import GraspConfig, load_config
from .exceptions import ArgumentError, ConfigError, GraspkitError, RankError, UnknownName
from .core.fgm import MODELS, BlockSystem, build_fgm, models_of, with_default_inputs
from .core.lapack import singular_values
from .core.linearization import Linearization
from .core.rank import RankDecision, decide_rank, null_space, svd_rank
from .core.memo import remember
from .core.scaling import block_plan, contact_groups, equilibration, object_groups, planned_block_scales
from .report.analysis import json_ready
from .report.labelled import UNITS, LabelledArray, variable_labels

__all__ = ["load", "GraspProblem", "Analysis", "ResponseResult", "LabelledArray", "variable_labels", "REPORT_VERSION",
           "with_default_inputs"]

#: Version of the JSON report layout (docs/report.md); bumped on incompatible changes.
REPORT_VERSION = 1


def load(path: str | os.PathLike) -> "GraspProblem":
    """Read a YAML grasp configuration (a path, or the name of a bundled one such as
    ``"paper_precision_synergy"``), check it against its hand and build the grasp."""
    return GraspProblem.from_file(path)


class _ReadOnly:
    """A read-only view of a (pydantic) config section: attribute reads pass through (lists become
    tuples, dicts read-only mappings, sections views again); any assignment raises."""

    __slots__ = ("_obj",)

    def __init__(self, obj):
        object.__setattr__(self, "_obj", obj)

    def __getattr__(self, name):
        v = getattr(self._obj, name)
        return v if callable(v) else _freeze(v)

    def __setattr__(self, name, value):
        raise TypeError(f"a grasp's config is read-only; make a changed grasp with g.with_joints(...), "
                        f"g.with_preload(...), g.with_synergies(...), g.with_contacts(...) or g.with_object_pose(...)")

    def __repr__(self) -> str:
        return f"read-only {self._obj!r}"

    def model_dump(self, **kw) -> dict:
        return self._obj.model_dump(**kw)


def _freeze(v):
    from types import MappingProxyType

    from pydantic import BaseModel

    if isinstance(v, BaseModel):
        return _ReadOnly(v)
    if isinstance(v, dict):
        return MappingProxyType({k: _freeze(x) for k, x in v.items()})
    if isinstance(v, (list, tuple)):
        return tuple(_freeze(x) for x in v)
    return v


class GraspProblem:
    """A configured grasp: the validated config, the built Grasp and (lazily) its linearisation.

    Attributes: ``config`` (a read-only view of the :class:`~graspkit.config.schema.GraspConfig`),
    ``path``, ``built`` (:class:`~graspkit.config.build.BuiltGrasp`: hand, contacts, object,
    preload, notes), ``hand``, ``grasp``; ``linearization`` is computed on first use.

    A GraspProblem never changes. What-if variants are new grasps, each equal to loading the
    config with that change (the loaded hand model is re-used, not parsed again)::

        g2 = g.with_joints({"joint_1.0": 0.9})          # g is unchanged
        g3 = g.with_preload(squeeze=5.0)
        g4 = g.with_synergies(S, names=["close", "spread"])
        g5 = g.with_contacts({"thumb": {"model": "soft_finger"}})
        g6 = g.with_object_pose(position=[0.1, 0.02, 0.01])
    """

    def __init__(self, config: GraspConfig, built: BuiltGrasp, path: str | None = None):
        d = self.__dict__
        d["_config"] = config
        d["built"] = built
        d["path"] = path
        d["timings"] = {}
        for k in ("preload", "external_wrench", "Kq", "S", "Ks"):       # the built arrays are the grasp's own
            v = getattr(built, k, None)
            if isinstance(v, np.ndarray):
                v.setflags(write=False)

    def __setattr__(self, name, value):
        raise TypeError(f"GraspProblem is immutable (cannot set {name!r}); use its with_* methods for a changed grasp")

    @property
    def config(self):
        """The configuration (read-only view; ``config.model_dump()`` gives a plain, editable dict)."""
        return _ReadOnly(self._config)

    @classmethod
    def from_file(cls, path: str | os.PathLike) -> "GraspProblem":
        """Load a configuration file, or a bundled configuration by name (e.g. ``"human_tripod"``)."""
        t0 = time.perf_counter()
        path = config_path(path)
        cfg = load_config(path)
        built = build_grasp(cfg, path)
        g = cls(cfg, built, str(path))
        g.timings["load"] = time.perf_counter() - t0
        return g

    @classmethod
    def from_dict(cls, data: Mapping, base_dir: str | os.PathLike = ".") -> "GraspProblem":
        """Build from an in-memory mapping (paths resolve against ``base_dir``)."""
        from .config.schema import validate_mapping

        cfg = validate_mapping(dict(data), None)
        fake = Path(base_dir) / "<dict>.yaml"
        return cls(cfg, build_grasp(cfg, fake), None)

    # what-if ------------------------------------------------------------------------------------
    def _with(self, change: Mapping, field: str) -> "GraspProblem":
        """A new grasp from this config with the top-level sections of ``change`` replaced."""
        from .config.schema import validate_mapping

        data = self._config.model_dump(exclude_none=True)
        data.update(change)
        data = {k: v for k, v in data.items() if v is not None}
        where = f"{self.path or '<grasp>'} + {field}"
        t0 = time.perf_counter()
        cfg = validate_mapping(_plain(data), where)
        base = self.path if self.path is not None else Path.cwd() / "<dict>.yaml"
        try:
            built = build_grasp(cfg, base, hand=self.hand.copy())
        except ConfigError as err:                  # name the change, not only the file
            raise ConfigError(err.problem, file=where, field=err.field) from None
        g = GraspProblem(cfg, built, self.path)
        g.timings["load"] = time.perf_counter() - t0
        return g

    def with_joints(self, values: Mapping[str, float] | None = None, **more: float) -> "GraspProblem":
        """This grasp at other joint values (``{"joint_1.0": 0.9}``; names that are Python
        identifiers may be keywords). Unnamed joints keep the config's values; contacts given in a
        link frame move with their links, ``frame: world`` ones stay where the config put them."""
        joints = dict(self._config.joints)
        joints.update({str(k): float(v) for k, v in dict(values or {}, **more).items()})
        return self._with({"joints": joints}, "with_joints")

    def with_preload(self, forces=None, *, squeeze: float | None = None, external_wrench=None) -> "GraspProblem":
        """This grasp with another preload: ``forces`` (mapping contact -> components, a list per
        contact, or one vector of length c in contact order), or ``squeeze`` [N] (normal pushes
        projected on the internal forces); ``external_wrench`` (w̄, {B} components) is kept unless
        given. As the config's ``preload`` section (docs/config.md)."""
        if forces is not None and squeeze is not None:
            raise ArgumentError("with_preload: give either forces or squeeze, not both")
        pre = self._config.preload.model_dump(exclude_none=True)
        if forces is not None or squeeze is not None:
            pre.pop("forces", None)
            pre.pop("squeeze", None)
        if forces is not None:
            pre["forces"] = _plain(forces)
        if squeeze is not None:
            pre["squeeze"] = float(squeeze)
        if external_wrench is not None:
            pre["external_wrench"] = [float(x) for x in np.ravel(external_wrench)]
        return self._with({"preload": pre}, "with_preload")

    def with_synergies(self, S, *, names: Sequence[str] | None = None, stiffness=None,
                       actuation: str | None = None) -> "GraspProblem":
        """This grasp with the synergy matrix ``S`` (n_q x n_σ, rows in ``hand.joint_names`` order,
        or a mapping joint -> row). ``names``/``stiffness`` default to the config's when the count
        of synergies is unchanged. The actuation stays the config's when it uses synergies,
        otherwise becomes ``soft_synergy`` (or ``actuation``)."""
        joints = list(self.hand.joint_names)
        if isinstance(S, Mapping):
            matrix = {str(j): [float(x) for x in np.ravel(r)] for j, r in S.items()}
        else:
            M = np.atleast_2d(np.asarray(S, dtype=float))
            if M.ndim != 2 or M.shape[0] != len(joints):
                raise ArgumentError(f"with_synergies: S must have {len(joints)} rows (the hand's joints: "
                                    f"{', '.join(joints)}), got shape {M.shape}")
            matrix = {j: [float(x) for x in row] for j, row in zip(joints, M) if np.any(row)}
        ns = len(next(iter(matrix.values()))) if matrix else 0
        syn = {"matrix": matrix}
        old = self._config.synergies
        if names is not None:
            syn["names"] = list(names)
        elif old is not None and old.names and len(old.names) == ns:
            syn["names"] = list(old.names)
        if stiffness is not None:
            syn["stiffness"] = _plain(stiffness)
        elif old is not None and (isinstance(old.stiffness, float) or len(old.stiffness) == ns):
            syn["stiffness"] = _plain(old.stiffness)
        act = actuation or (self._config.actuation if self._config.actuation in ("soft_synergy", "eigengrasp")
                            else "soft_synergy")
        return self._with({"synergies": syn, "actuation": act}, "with_synergies")

    def with_contacts(self, contacts) -> "GraspProblem":
        """This grasp with other contacts: a list of contact entries (as the config's ``contacts``:
        replaces them all), or a mapping contact name -> fields to change, e.g.
        ``{"thumb": {"model": "soft_finger"}, "index": {"stiffness": 500.0}}`` (with ``contacts: auto``
        the names are the touching links, and the result lists them: found again on the surfaces)."""
        current = [c.model_dump(exclude_none=True) for c in self.built.contact_entries]   # 'auto' expanded
        if isinstance(contacts, Mapping):
            names = [c.get("name") or f"c{i + 1}" for i, c in enumerate(current)]
            for k in contacts:
                if k not in names:
                    raise UnknownName("contact", k, names, where="in with_contacts")
            new = []
            for name, c in zip(names, current):
                c = dict(c, **_plain(dict(contacts.get(name, {}))))
                new.append(c)
        else:
            new = [_plain(dict(c)) for c in contacts]
        return self._with({"contacts": new}, "with_contacts")

    def with_object_pose(self, position=None, *, rotation=None, rpy=None) -> "GraspProblem":
        """This grasp with the object frame {B} at ``position`` [m] and/or ``rotation`` (3x3) or
        ``rpy`` [rad] (world frame); what is not given stays."""
        obj = self._config.object.model_dump(exclude_none=True)
        pose = dict(obj.get("pose", {}))
        if position is not None:
            pose["position"] = [float(x) for x in np.ravel(position)]
        if rotation is not None or rpy is not None:
            pose.pop("rotation", None)
            pose.pop("rpy", None)
            if rotation is not None:
                pose["rotation"] = np.asarray(rotation, dtype=float).tolist()
            if rpy is not None:
                pose["rpy"] = [float(x) for x in np.ravel(rpy)]
        obj["pose"] = pose
        return self._with({"object": obj}, "with_object_pose")

    # pieces -------------------------------------------------------------------------------------
    @property
    def hand(self):
        return self.built.hand

    @property
    def grasp(self):
        return self.built.grasp

    @property
    def rtol(self) -> float:
        return self._config.rtol                  # a float (the read-only view would return it as is)

    @property
    def notes(self) -> list[str]:
        return list(self.built.notes)

    @cached_property
    def linearization(self) -> Linearization:
        from .kinematics.grasp import linearize

        t0 = time.perf_counter()
        lin = linearize(self.grasp)            # errors keep their type (ModelError, StiffnessError, ...)
        self.timings["linearize"] = time.perf_counter() - t0
        for v in vars(lin).values():           # the cached matrices are the grasp's own: read-only
            if isinstance(v, np.ndarray):
                v.setflags(write=False)
        return lin

    @cached_property
    def _kinematic_ranks(self) -> tuple[RankDecision, RankDecision]:
        """Rank decisions of the grasp matrix G and of the hand Jacobian J (report key ``ranks``),
        each taken on its unit-group scaling (:func:`graspkit.core.scaling.grasp_matrix_scales`,
        ``jacobian_scales``; their groups' block plans memoised by :func:`_kinematic_plans`), so that
        margins do not change with the units; computed once per grasp."""
        lin = self.linearization
        g_plan, j_plan = _kinematic_plans(lin)
        return (_scaled_rank(lin.G, *planned_block_scales(lin.G, g_plan), self.rtol, "rank G"),
                _scaled_rank(lin.J, *planned_block_scales(lin.J, j_plan), self.rtol, "rank J"))

    def system(self, model: str | None = None, inputs: Sequence[str] | None = None) -> BlockSystem:
        """The FGM of ``model`` (default: the config's actuation) with ``inputs`` (default: the
        config's ``inputs``, else the model's default).

        Errors keep their type (:class:`~graspkit.exceptions.ArgumentError`, ``UnknownName``,
        ``RankError``) for arguments given here; when the inputs come from the config file, an
        unusable choice is a :class:`~graspkit.exceptions.ConfigError` of field ``inputs``."""
        cfg = self._config                         # read only here (strings and a list of names)
        model = model or cfg.actuation
        from_config = inputs is None and model == cfg.actuation and cfg.inputs is not None
        if inputs is None and model == cfg.actuation:
            inputs = cfg.inputs
        lin = self.linearization
        if model in MODELS and model not in models_of(lin):
            raise ConfigError(f"the {model} model needs synergies (add a synergies section)", file=self.path,
                              field="synergies")
        try:
            return build_fgm(lin, model=model, inputs=tuple(inputs) if inputs else None)
        except ArgumentError as err:
            if not from_config:
                raise
            raise ConfigError(str(err), file=self.path, field="inputs") from err

    def input_files(self) -> dict[str, str]:
        """Every file this problem was read from, ``path -> what``: the config, the URDF, the meshes
        it names, the synergy file or set (an output may be none of them: :mod:`graspkit.io.output`)."""
        files: dict[str, str] = {}
        if self.path:
            files[str(self.path)] = "the input config"
        urdf = getattr(self.hand, "urdf_path", None)
        if urdf is not None:
            files[str(urdf)] = "the hand's URDF"
            for m in getattr(self.hand, "mesh_files", ()):
                files.setdefault(str(m), "a mesh of the hand")
        sc = self.config.synergies
        if sc is not None:
            if sc.file is not None:
                q = Path(os.path.expanduser(sc.file))
                files[str(q if q.is_absolute() else self.built.base / q)] = "the synergy file"
            elif sc.set is not None and urdf is not None:
                folder = Path(urdf).parent
                files[str(folder / f"{sc.set}_synergies.csv")] = "the synergy set"
                files[str(folder / "joint_order.txt")] = "the synergy joint order"
        shape = self.config.object.shape
        if shape is not None and getattr(shape, "file", None):
            files[str(self.built.base / Path(os.path.expanduser(shape.file)))] = "the object's mesh"
        return files

    # results ------------------------------------------------------------------------------------
    def analyze(self, model: str | None = None, inputs: Sequence[str] | None = None) -> "Analysis":
        """Full analysis: FGM summary, ranks of G and J, §4 properties, task subspaces, warnings."""
        return Analysis.compute(self, model=model, inputs=inputs)

    def forces(self, mu: float | None = None, *, fmin: float | None = None, fmax: float | None = None,
               sigma_r=None, directions=None):
        """Forces under friction (``graspkit forces``): :class:`graspkit.grasp_forces.ForcesReport`."""
        from .grasp_forces import grasp_forces

        return grasp_forces(self, mu, fmin=fmin, fmax=fmax, sigma_r=sigma_r, directions=directions)

    def quality(self, mu: float | None = None, **kw):
        """Quality indices (``graspkit quality``): :class:`graspkit.grasp_forces.QualityReport`."""
        from .grasp_forces import grasp_quality

        return grasp_quality(self, mu, **kw)

    def respond(self, inputs: Sequence[str] | None = None, model: str | None = None, **values) -> "ResponseResult":
        """Find-X response of every variable to the given input values (unset inputs are zero).

        ``inputs`` chooses the independent variables (default: the config's); the keyword
        arguments must name inputs, e.g. ``g.respond(sigma_r=[1.0])``.
        """
        system = self.system(model, inputs)
        bad = [k for k in values if k not in system.inputs]
        if bad:
            other = [k for k in bad if k in system.names]
            if other:
                ins = list(system.inputs)
                k = 0 if other[0] in ("u", "w", "f", "C_o") else 1
                ins[k] = other[0]
                hint = (f"; to prescribe {other[0]}, make it an input with 'inputs:' in the config or "
                        f"--inputs (e.g. --inputs {','.join(ins)})")
            else:
                hint = f" (variables: {', '.join(system.names)})"
            raise ArgumentError(f"{', '.join(bad)} is not an input of the {system.model} FGM (inputs: "
                                f"{', '.join(system.inputs)}){hint}")
        sizes = system.sizes
        for k, v in values.items():
            n = np.size(v)
            if n != sizes[k]:
                raise ArgumentError(f"input {k} takes {sizes[k]} values, got {n}")
        from .core.solve import find_x                    # not at import: a command that solves nothing skips it

        resp = find_x(system, values, rtol=self.rtol)     # RankError when the inputs do not determine it
        return ResponseResult(resp, self)

    def modes(self, subspace: str | None = None, model: str | None = None) -> dict[str, LabelledArray]:
        """The named basis of each task subspace (``graspkit modes``; the viewer and the figures
        show the same modes): ``{subspace: LabelledArray}``, rows the components of f, u, q and the
        inputs, columns the modes (``pure_squeeze_1`` ...). Model default: the config's actuation."""
        from .report.modes import modes_tables

        return modes_tables(with_default_inputs(self.system(model)), subspace, self.rtol,
                            synergy_names=self.built.synergy_names)

    def __repr__(self) -> str:
        lin = self.__dict__.get("linearization")
        size = f", c={lin.c}, nq={lin.nq}" if lin is not None else ""
        return (f"GraspProblem({self.config.name or self.path!r}, hand={self.hand.name!r}, "
                f"contacts={len(self.built.contacts)}, actuation={self.config.actuation!r}{size})")

    def _repr_markdown_(self) -> str:
        return (f"**{self.config.name or self.path}** — hand `{self.hand.name}`, {len(self.hand.joint_names)} joints, "
                f"{len(self.built.contacts)} contacts, actuation `{self.config.actuation}`")


# ----------------------------------------------------------------------------------------------
class ResponseResult:
    """Find-X response (eq. 39): ``r["f"]`` etc.; ``to_dict()`` maps each variable to its vector."""

    def __init__(self, response, problem: GraspProblem | None = None):
        self.response = response
        self.problem = problem

    @property
    def values(self) -> dict:
        return self.response.values

    @property
    def inputs(self) -> dict:
        return self.response.inputs

    def __getitem__(self, name: str) -> np.ndarray:
        return self.response.values[name]

    def to_dict(self) -> dict:
        return {n: [float(x) for x in v] for n, v in self.response.values.items()}

    def labels(self, name: str) -> list[str]:
        """Names of the components of variable ``name`` (see :func:`variable_labels`)."""
        syn = self.problem.built.synergy_names if self.problem is not None else ()
        return variable_labels(self.response.system.lin, name, self.response.values[name].size, syn)

    def labelled(self, name: str) -> LabelledArray:
        """Variable ``name`` of the response as a labelled vector (``r.labelled("f")["c1.fx"]``)."""
        return LabelledArray(self.response.values[name], self.labels(name), name=name, unit=UNITS.get(name, ""))

    def to_frame(self):
        """A pandas DataFrame, one row per component: variable, label, value (optional extra pandas)."""
        try:
            import pandas as pd
        except ImportError:
            raise GraspkitError("to_frame() needs pandas: pip install 'graspkit[pandas]'") from None
        rows = [(n, lab, float(x)) for n, v in self.response.values.items() for lab, x in zip(self.labels(n), v)]
        return pd.DataFrame(rows, columns=["variable", "label", "value"])

    def to_json(self) -> str:
        import json

        return json.dumps({n: {"labels": self.labels(n), "values": [float(x) for x in v]}
                           for n, v in self.response.values.items()}, indent=2)

    def __repr__(self) -> str:
        from .report.analysis import response_text

        return response_text(self)

    def _repr_markdown_(self) -> str:
        from .report.analysis import response_markdown

        return response_markdown(self)


# ----------------------------------------------------------------------------------------------
#: the §4 entries of the report, copied from properties.GraspProperties.to_dict()
_PROPERTY_KEYS = ("internal_forces", "force_transmission", "object_displacements", "compliance", "compliance_eigen",
                  "stiffness", "stiffness_eigen", "compliance_asymmetry", "stiffness_times_compliance_error",
                  "condition_A_d")


def _subspaces(system: BlockSystem, rtol: float):
    """Task subspaces of ``system`` (graspkit.analysis.subspaces, decomposition (56)) ->
    (Decomposition, ScaledNullSpace); the report's entries are made by :func:`_subspace_entries`."""
    from .analysis.subspaces import decompose, scaled_null_space

    space = scaled_null_space(system, rtol)
    return decompose(system, "svd", rtol, space=space), space


def _subspace_entries(dec, space) -> tuple[dict, dict]:
    """The report's ``subspaces`` and ``subspaces_info``.

    ``subspaces`` maps each subspace name (``internal`` = N(w) of eq. 49, then the seven of
    :mod:`graspkit.analysis.subspaces`) to ``{dim, margin, near, conditions, equation}``;
    ``subspaces_info`` holds the method, the sizes, whether SVD and RREF agree
    (:func:`graspkit.analysis.subspaces.methods_cross_check`, run here) and the warnings (the
    decomposition's, then the cross-check's).
    """
    from .analysis.subspaces import methods_cross_check, subspace_summary

    summary = subspace_summary(dec, space)
    info = {k: summary[k] for k in ("model", "inputs", "method", "rtol", "null_dim", "actuation_level", "scaling")
            if k in summary}
    info["methods_agree"], warning = methods_cross_check(dec, space)
    info["warnings"] = list(summary.get("warnings", [])) + ([warning] if warning else [])
    return summary["subspaces"], info


def _kinematic_groups(lin: Linearization) -> tuple:
    """The unit groups ``(rows, cols)`` of G and of J that
    :func:`~graspkit.core.scaling.grasp_matrix_scales` and
    :func:`~graspkit.core.scaling.jacobian_scales` build (object force / moment components, the
    contacts' from their labels, one group of joints), memoised by the shapes and the labels (the
    label parsing costs as much as scaling these small matrices)."""
    key = (lin.G.shape, lin.J.shape, tuple(lin.f_labels))
    hit = _KINEMATIC_GROUPS.get(key)
    if hit is None:
        (nw, c), nq = lin.G.shape, lin.J.shape[1]
        rows_g, f = object_groups(nw), contact_groups(lin.f_labels, c)
        hit = ((rows_g, f), (contact_groups(lin.f_labels, lin.J.shape[0]), (np.arange(nq),)))
        for groups in hit:
            for part in groups:
                for g in part:
                    g.setflags(write=False)
        remember(_KINEMATIC_GROUPS, key, hit)
    return hit


_KINEMATIC_GROUPS: dict = {}


def _kinematic_plans(lin: Linearization) -> tuple:
    """The :func:`~graspkit.core.scaling.block_plan` of G's and of J's :func:`_kinematic_groups`,
    memoised by the same key (the plans are read-only index sets)."""
    key = (lin.G.shape, lin.J.shape, tuple(lin.f_labels))
    hit = _KINEMATIC_PLANS.get(key)
    if hit is None:
        hit = tuple(block_plan(M.shape, *groups) for M, groups in zip((lin.G, lin.J), _kinematic_groups(lin)))
        remember(_KINEMATIC_PLANS, key, hit)
    return hit


_KINEMATIC_PLANS: dict = {}


def _scaled_rank(M: np.ndarray, dr: np.ndarray, dc: np.ndarray, rtol: float, label: str) -> RankDecision:
    """Rank decision of ``diag(dr) M diag(dc)`` from its singular values alone (no vectors)."""
    Ms = dr[:, None] * M * dc[None, :]
    if Ms.size == 0:
        return svd_rank(Ms, rtol, label=label)[3]
    return decide_rank(singular_values(Ms), rtol, label=label)      # dgesdd, as numpy's svd


def _rank_dict(dec: RankDecision, label: str) -> dict:
    d = dec.to_dict()
    d["label"] = label
    return d


class Analysis:
    """The result of :meth:`GraspProblem.analyze`. ``to_dict()`` is the JSON report
    (docs/report.md); ``str()`` the text report; ``_repr_markdown_`` for notebooks.

    :meth:`compute` takes every numerical decision (FGM, §4 properties, stability, task
    subspaces, ranks of G and J); the report dictionary (``report``, ``to_dict()``) is assembled
    and made JSON-ready on first use, with the SVD / RREF cross-check of the subspaces."""

    def __init__(self, problem: GraspProblem, system: BlockSystem, report: dict | None = None, properties=None,
                 subspaces=None, *, parts: dict | None = None):
        self.problem = problem
        self.system = system
        self._report = report
        self._parts = parts
        self.properties = properties
        self.subspaces = subspaces

    @property
    def report(self) -> dict:
        """The JSON-ready report dictionary (docs/report.md), built on first use."""
        if self._report is None:
            self._report = self._build_report()
            self._parts = None
        return self._report

    @classmethod
    def compute(cls, problem: GraspProblem, model: str | None = None, inputs=None) -> "Analysis":
        from .analysis.properties import grasp_properties

        t = problem.timings
        rtol = problem.rtol
        lin = problem.linearization
        t0 = time.perf_counter()
        system = problem.system(model, inputs)
        default = with_default_inputs(system)
        A = system.A
        t_build = time.perf_counter() - t0
        # the §4 properties first: their canonical form C = A_d^-1 A_i (App. D) then gives the
        # FGM's null space without another LU solve (solution_space(canonical=...))
        from .core.solve import solution_space

        t0 = time.perf_counter()
        props, prop_warnings = None, []
        try:
            props = grasp_properties(default, rtol=rtol)
            prop_warnings += list(props.warnings)
        except GraspkitError as err:
            prop_warnings.append(f"grasp properties unavailable: {err}")
        stability, load_stiff = _stability(problem, props)
        if stability is not None and stability.warning():
            prop_warnings.append(stability.warning())
        t["properties"] = time.perf_counter() - t0

        t0 = time.perf_counter()
        warnings_: list[str] = list(problem.notes)
        try:                                              # rank decision on the equilibrated FGM
            space = solution_space(system, rtol, canonical=None if props is None else props.canonical)
            nullity, dec_a = space.dim, space.decision
        except RankError as err:                          # rank deficient: report the same decision
            warnings_.append(str(err))
            dr, dc = equilibration(system)
            _, dec_a = null_space(A * dr[:, None] * dc[None, :], rtol, label="rank A (FGM, equilibrated)")
            nullity = A.shape[1] - dec_a.rank
        warnings_ += prop_warnings                        # in the report's order: FGM, then §4
        t["fgm"] = t_build + time.perf_counter() - t0

        t0 = time.perf_counter()
        sub_obj, sub_space = None, None
        try:
            sub_obj, sub_space = _subspaces(default, rtol)
            warnings_ += [str(w) for w in sub_obj.warnings]
        except GraspkitError as err:
            warnings_.append(f"task subspaces unavailable: {err}")
        t["subspaces"] = time.perf_counter() - t0

        dec_g, dec_j = problem._kinematic_ranks             # G and J in their unit-group scaling
        later: list[str] = []                             # after the subspaces' cross-check warning
        for dec in (dec_a, dec_g, dec_j):
            if dec.near:
                later.append(f"{dec.label} is decided within a factor {dec.margin:.3g} of the tolerance")
        if dec_g.rank < lin.nw:
            later.append(f"G has rank {dec_g.rank} < {lin.nw}: the contacts cannot resist every external wrench")
        parts = {"default": default, "nullity": nullity, "dec_a": dec_a, "dec_g": dec_g, "dec_j": dec_j,
                 "stability": stability, "load_stiff": load_stiff, "space": sub_space,
                 "warnings": warnings_, "later": later,
                 "joints": problem.hand.configuration()}         # the hand's state now, not when reported
        return cls(problem, system, None, props, sub_obj, parts=parts)

    def _build_report(self) -> dict:
        """The report dictionary of :meth:`compute`'s results, JSON-ready (docs/report.md)."""
        from ._version import __version__

        p, problem, system, props = self._parts, self.problem, self.system, self.properties
        lin, cfg, built = problem.linearization, problem.config, problem.built
        dec_a, stability, load_stiff = p["dec_a"], p["stability"], p["load_stiff"]
        sub_dict, sub_info = None, None
        warnings_ = list(p["warnings"])
        if self.subspaces is not None:
            sub_dict, sub_info = _subspace_entries(self.subspaces, p["space"])
            warnings_ += sub_info["warnings"][len(self.subspaces.warnings):]     # the cross-check's
        warnings_ += p["later"]
        ref = lin.reference
        contacts = []
        pos = None if ref is None else ref.contact_positions_world
        for k, c in enumerate(built.contacts):
            contacts.append({"name": c.name, "link": c.link, "model": c.model, "size": c.size,
                             "position_world": None if pos is None else np.asarray(pos[k], dtype=float).tolist()})
        pd = {} if props is None else props.to_dict()
        if load_stiff is not None:                       # world-fixed load: K_g - L_w, C_eff (stability.py)
            pd.update(load_stiff)
        report = {
            "report_version": REPORT_VERSION,
            "graspkit_version": __version__,
            "config": problem.path,
            "name": cfg.name,
            "model": {
                "hand": problem.hand.name,
                "urdf": None if problem.hand.urdf_path is None else str(problem.hand.urdf_path),
                "planar": lin.planar,
                "actuation": system.model,
                "joints": list(lin.joint_names),
                "joint_configuration": {k: float(v) for k, v in p["joints"].items()},
                "contacts": contacts,
                "f_labels": list(lin.f_labels),
                "synergies": list(built.synergy_names) if lin.S is not None else [],
                "sizes": {"c": lin.c, "nq": lin.nq, "nw": lin.nw, "ns": lin.ns},
                "object_pose": np.asarray(np.eye(4) if ref is None else ref.object_pose).tolist(),
                "object_shape": None if ref is None else ref.object_shape,
            },
            "contacts": list(built.contact_geometry),          # as used: world frame, m
            "fgm": {
                "shape": list(system.A.shape),
                "nullity": int(p["nullity"]),
                "inputs": list(system.inputs),
                "dependent": list(system.dependent),
                "variables": {v.name: v.size for v in system.variables},
                "rank": _rank_dict(dec_a, dec_a.label or "rank A (FGM)"),
            },
            "ranks": {"G": _rank_dict(p["dec_g"], "rank G"), "J": _rank_dict(p["dec_j"], "rank J")},
            "preload": {"f": np.asarray(built.preload, dtype=float).tolist(), "labels": list(lin.f_labels),
                        "external_wrench": np.asarray(built.external_wrench, dtype=float).tolist(),
                        "balance_error": built.balance_error, "source": built.preload_source,
                        "tau": np.asarray(lin.J.T @ built.preload if ref is None else ref.tau_reference,
                                          dtype=float).tolist()},
            "matrices": {k: (None if getattr(lin, k) is None else np.asarray(getattr(lin, k), dtype=float))
                         for k in ("G", "Gt", "J", "Q", "U", "Kc", "Kq", "S", "Ks", "Sigma")},   # lists below
            "properties_inputs": list(p["default"].inputs),
            **{k: pd.get(k) for k in _PROPERTY_KEYS},
            "stability": None if stability is None else stability.to_dict(),
            "load_stiffness": None if load_stiff is None else load_stiff["load_stiffness"],
            "subspaces": sub_dict,
            "subspaces_info": sub_info,
            "rtol": problem.rtol,
            "warnings": list(dict.fromkeys(warnings_)),       # each once, in order
        }
        return json_ready(report)

    # labelled results -------------------------------------------------------------------------
    def _lab(self, name: str, n: int) -> list[str]:
        return variable_labels(self.problem.linearization, name, n, self.problem.built.synergy_names)

    def _prop(self, key):
        return None if self.properties is None else getattr(self.properties, key)

    @property
    def compliance(self) -> LabelledArray | None:
        """Grasp compliance C_g = -W_u (§4): δu = C_g δw; rows u, columns w."""
        C = self._prop("compliance")
        return None if C is None else LabelledArray(C, self._lab("u", C.shape[0]), self._lab("w", C.shape[1]),
                                                    name="compliance", unit="m/N, rad/(N·m)")

    @property
    def stiffness(self) -> LabelledArray | None:
        """Grasp stiffness K_g = C_g^-1 (§4): δw = K_g δu; rows w, columns u."""
        K = self._prop("stiffness")
        return None if K is None else LabelledArray(K, self._lab("w", K.shape[0]), self._lab("u", K.shape[1]),
                                                    name="stiffness", unit="N/m, N·m/rad")

    @property
    def force_transmission(self) -> LabelledArray | None:
        """-W_f (§4): the contact forces that balance an external wrench; rows f, columns w."""
        W = self._prop("force_transmission")
        return None if W is None else LabelledArray(W, self._lab("f", W.shape[0]), self._lab("w", W.shape[1]),
                                                    name="force_transmission")

    @property
    def internal_forces(self) -> LabelledArray | None:
        """Orthonormal basis of the controllable internal forces range(R_f) (§4); rows f, columns h1, h2, ..."""
        B = self._prop("internal_forces")
        return None if B is None else LabelledArray(B, self._lab("f", B.shape[0]),
                                                    [f"h{k + 1}" for k in range(B.shape[1])], name="internal_forces")

    @property
    def object_displacements(self) -> LabelledArray | None:
        """Orthonormal basis of the controllable object displacements range(R_u) (§4); rows u, columns d1, ..."""
        B = self._prop("object_displacements")
        return None if B is None else LabelledArray(B, self._lab("u", B.shape[0]),
                                                    [f"d{k + 1}" for k in range(B.shape[1])],
                                                    name="object_displacements")

    def to_dict(self) -> dict:
        return self.report

    def to_json(self) -> str:
        from .report.analysis import render

        return render(self.report, "json")

    def __str__(self) -> str:
        from .report.analysis import render

        return render(self.report, "text")

    def __repr__(self) -> str:
        f = self.report["fgm"]
        return (f"Analysis({self.report['name'] or self.report['config']!r}: FGM {f['shape'][0]}x{f['shape'][1]}, "
                f"nullity {f['nullity']}, inputs {f['inputs']})")

    def _repr_markdown_(self) -> str:
        from .report.analysis import render

        return render(self.report, "markdown")


def _stability(problem: GraspProblem, props):
    """The stiffness check of ``analyze`` and, for world-fixed loads, the report entries of the
    stiffness and compliance with the load stiffness (graspkit.analysis.stability)."""
    from .grasp_forces import check_stability, world_load_stiffness

    if props is None:
        return None, None
    stab = check_stability(problem, props)
    L_w = world_load_stiffness(problem)
    if L_w is None:
        return stab, None
    from .analysis.properties import symmetric_eigen
    from .analysis.stability import world_fixed_response

    r = world_fixed_response(props.canonical, L_w, props.stiffness)
    out = {"load_stiffness": L_w, "compliance": r.compliance, "compliance_eigen": symmetric_eigen(r.compliance).to_dict()}
    if r.stiffness is not None:
        out.update(stiffness=r.stiffness, stiffness_eigen=symmetric_eigen(r.stiffness).to_dict())
    return stab, out


def _plain(x):
    """Plain Python data (lists, dicts, floats) of numpy arrays and nested containers, for the schema."""
    if isinstance(x, Mapping):
        return {str(k): _plain(v) for k, v in x.items()}
    if isinstance(x, np.ndarray):
        return x.tolist()
    if isinstance(x, (list, tuple)):
        return [_plain(v) for v in x]
    if isinstance(x, np.generic):
        return x.item()
    return x
