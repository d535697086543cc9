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
from .exceptions import ArgumentError, ConfigError, GraspkitError, RankError
from .core.fgm import MODELS, BlockSystem, build_fgm
from .core.linearization import Linearization
from .core.rank import RankDecision, null_space, svd_rank
from .core.scaling import equilibration, grasp_matrix_scales, jacobian_scales
from .core.solve import find_x, solution_space
from .report.analysis import json_ready

__all__ = ["load", "GraspProblem", "Analysis", "ResponseResult", "REPORT_VERSION", "with_default_inputs"]

#: Version of the JSON report layout (docs/report.md); bumped on incompatible changes.
REPORT_VERSION = 1


def load(path: str | os.PathLike) -> "GraspProblem":
    """Read a YAML grasp configuration (a path, or the name of a bundled one such as
    ``"paper_precision_synergy"``), check it against its hand and build the grasp."""
    return GraspProblem.from_file(path)


class GraspProblem:
    """A configured grasp: the validated config, the built Grasp and (lazily) its linearisation.

    Attributes: ``config`` (:class:`~graspkit.config.schema.GraspConfig`), ``path``, ``built``
    (:class:`~graspkit.config.build.BuiltGrasp`: hand, contacts, object, preload, notes), ``hand``,
    ``grasp``; ``linearization`` is computed on first use.
    """

    def __init__(self, config: GraspConfig, built: BuiltGrasp, path: str | None = None):
        self.config = config
        self.built = built
        self.path = path
        self.timings: dict[str, float] = {}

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

    # pieces -------------------------------------------------------------------------------------
    @property
    def hand(self):
        return self.built.hand

    @property
    def grasp(self):
        return self.built.grasp

    @property
    def rtol(self) -> float:
        return self.config.rtol

    @property
    def notes(self) -> list[str]:
        return list(self.built.notes)

    @cached_property
    def linearization(self) -> Linearization:
        from .kinematics.grasp import linearize

        t0 = time.perf_counter()
        lin = linearize(self.grasp)            # errors keep their type (ModelError, StiffnessError, ...)
        self.timings["linearize"] = time.perf_counter() - t0
        return lin

    def system(self, model: str | None = None, inputs: Sequence[str] | None = None) -> BlockSystem:
        """The FGM of ``model`` (default: the config's actuation) with ``inputs`` (default: the
        config's ``inputs``, else the model's default).

        Errors keep their type (:class:`~graspkit.exceptions.ArgumentError`, ``UnknownName``,
        ``RankError``) for arguments given here; when the inputs come from the config file, an
        unusable choice is a :class:`~graspkit.exceptions.ConfigError` of field ``inputs``."""
        model = model or self.config.actuation
        from_config = inputs is None and model == self.config.actuation and self.config.inputs is not None
        if inputs is None and model == self.config.actuation:
            inputs = self.config.inputs
        lin = self.linearization
        if model in ("soft_synergy", "eigengrasp") and lin.S is None:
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
        return files

    # results ------------------------------------------------------------------------------------
    def analyze(self, model: str | None = None, inputs: Sequence[str] | None = None) -> "Analysis":
        """Full analysis: FGM summary, ranks of G and J, §4 properties, task subspaces, warnings."""
        return Analysis.compute(self, model=model, inputs=inputs)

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
        resp = find_x(system, values, rtol=self.rtol)     # RankError when the inputs do not determine it
        return ResponseResult(resp, self)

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
        lin = self.response.system.lin
        n = self.response.values[name].size
        if lin is None:
            return [f"{name}[{k}]" for k in range(n)]
        if name in ("f", "C_h", "C_o"):
            return list(lin.f_labels)
        if name in ("tau", "q", "q_r"):
            return list(lin.joint_names)
        if name in ("eta", "sigma", "sigma_r") and self.problem is not None and self.problem.built.synergy_names:
            names = self.problem.built.synergy_names
            if len(names) == n:
                return [f"{name}.{s}" for s in names]
        if name in ("u", "w"):
            comp = ("x", "y", "rz") if lin.planar else ("x", "y", "z", "rx", "ry", "rz")
            return [f"{name}.{c}" for c in comp]
        return [f"{name}[{k}]" for k in range(n)]

    def __repr__(self) -> str:
        from .report.analysis import response_text

        return response_text(self)

    def _repr_markdown_(self) -> str:
        from .report.analysis import response_markdown

        return response_markdown(self)


# ----------------------------------------------------------------------------------------------
def with_default_inputs(system: BlockSystem) -> BlockSystem:
    """``system`` with its model's default inputs (fgm.MODELS), the inputs of §4 and §5-6.

    Shares the matrix, the scaling and the null space with ``system`` (BlockSystem.with_inputs)."""
    default = MODELS[system.model]
    return system if tuple(system.inputs) == default else system.with_inputs(default)


#: the §4 entries of the report, copied from properties.GraspProperties.to_dict()
_PROPERTY_KEYS = ("internal_forces", "force_transmission", "object_displacements", "compliance", "compliance_eigen",
                  "stiffness", "stiffness_eigen", "compliance_asymmetry", "stiffness_times_compliance_error",
                  "condition_A_d")


def _subspaces(system: BlockSystem, rtol: float):
    """Task subspaces of ``system`` (graspkit.analysis.subspaces, decomposition (56)) -> (Decomposition, dict).

    The dict maps each subspace name (``internal`` = N(w) of eq. 49, then the seven of
    :mod:`graspkit.analysis.subspaces`) to ``{dim, margin, near, conditions, equation}``; ``_info`` holds
    the method, the null-space dimension, whether SVD and RREF agree, and warnings.
    """
    from .analysis.subspaces import subspace_report

    dec, d = subspace_report(system, rtol, with_decomposition=True)
    info = {k: d[k] for k in ("model", "inputs", "method", "rtol", "null_dim", "actuation_level", "scaling") if k in d}
    info["methods_agree"] = d["methods_agree"]
    info["warnings"] = list(d.get("warnings", []))
    return dec, d["subspaces"], info


def _rank_dict(dec: RankDecision, label: str) -> dict:
    d = dec.to_dict()
    d["label"] = label
    return d


class Analysis:
    """The result of :meth:`GraspProblem.analyze`. ``to_dict()`` is the JSON report
    (docs/report.md); ``str()`` the text report; ``_repr_markdown_`` for notebooks."""

    def __init__(self, problem: GraspProblem, system: BlockSystem, report: dict, properties=None,
                 subspaces=None):
        self.problem = problem
        self.system = system
        self.report = report
        self.properties = properties
        self.subspaces = subspaces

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
        warnings_: list[str] = list(problem.notes)
        try:
            space = solution_space(system, rtol)          # rank decision on the equilibrated FGM
            nullity, dec_a = space.dim, space.decision
        except RankError as err:                          # rank deficient: report the same decision
            warnings_.append(str(err))
            dr, dc = equilibration(system)
            _, dec_a = null_space(A * dr[:, None] * dc[None, :], rtol, label="rank A (FGM, equilibrated)")
            nullity = A.shape[1] - dec_a.rank
        t["fgm"] = time.perf_counter() - t0

        t0 = time.perf_counter()
        props = None
        try:
            props = grasp_properties(default, rtol=rtol)
            warnings_ += list(props.warnings)
        except GraspkitError as err:
            warnings_.append(f"grasp properties unavailable: {err}")
        t["properties"] = time.perf_counter() - t0

        t0 = time.perf_counter()
        sub_obj, sub_dict, sub_info = None, None, None
        try:
            sub_obj, sub_dict, sub_info = _subspaces(default, rtol)
            warnings_ += [str(w) for w in sub_info.get("warnings", [])]
        except GraspkitError as err:
            warnings_.append(f"task subspaces unavailable: {err}")
        t["subspaces"] = time.perf_counter() - t0

        # G and J decided in their unit-group scaling (graspkit.scaling), so their margins do not
        # change with the units, like every other decision
        dr, dc = grasp_matrix_scales(lin.G, lin.f_labels)
        _, _, _, dec_g = svd_rank(dr[:, None] * lin.G * dc[None, :], rtol, label="rank G")
        dr, dc = jacobian_scales(lin.J, lin.f_labels)
        _, _, _, dec_j = svd_rank(dr[:, None] * lin.J * dc[None, :], rtol, label="rank J")
        for dec in (dec_a, dec_g, dec_j):
            if dec.near:
                warnings_.append(f"{dec.label} is decided within a factor {dec.margin:.3g} of the tolerance")
        cfg, built = problem.config, problem.built
        if dec_g.rank < lin.nw:
            warnings_.append(f"G has rank {dec_g.rank} < {lin.nw}: the contacts cannot resist every external wrench")
        ref = lin.reference
        contacts = []
        pos = None if ref is None else ref.contact_positions_world
        for k, c in enumerate(built.contacts):
            contacts.append({"name": c.name, "link": c.link, "model": c.model, "size": c.size,
                             "position_world": None if pos is None else [float(x) for x in pos[k]]})
        from ._version import __version__

        pd = {} if props is None else props.to_dict()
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
                "joint_configuration": {k: float(v) for k, v in problem.hand.configuration().items()},
                "contacts": contacts,
                "f_labels": list(lin.f_labels),
                "synergies": list(built.synergy_names) if lin.S is not None else [],
                "sizes": {"c": lin.c, "nq": lin.nq, "nw": lin.nw, "ns": lin.ns},
                "object_pose": np.asarray(np.eye(4) if ref is None else ref.object_pose).tolist(),
                "object_shape": None if ref is None else ref.object_shape,
            },
            "fgm": {
                "shape": list(A.shape),
                "nullity": int(nullity),
                "inputs": list(system.inputs),
                "dependent": list(system.dependent),
                "variables": {v.name: v.size for v in system.variables},
                "rank": _rank_dict(dec_a, dec_a.label or "rank A (FGM)"),
            },
            "ranks": {"G": _rank_dict(dec_g, "rank G"), "J": _rank_dict(dec_j, "rank J")},
            "preload": {"f": [float(x) for x in built.preload], "labels": list(lin.f_labels),
                        "external_wrench": [float(x) for x in built.external_wrench],
                        "balance_error": built.balance_error, "source": built.preload_source,
                        "tau": [float(x) for x in (lin.J.T @ built.preload if ref is None else ref.tau_reference)]},
            "matrices": {k: (None if getattr(lin, k) is None else np.asarray(getattr(lin, k)).tolist())
                         for k in ("G", "Gt", "J", "Q", "U", "Kc", "Kq", "S", "Ks", "Sigma")},
            "properties_inputs": list(default.inputs),
            **{k: pd.get(k) for k in _PROPERTY_KEYS},
            "subspaces": sub_dict,
            "subspaces_info": sub_info,
            "rtol": rtol,
            "warnings": list(dict.fromkeys(warnings_)),       # each once, in order
        }
        return cls(problem, system, json_ready(report), props, sub_obj)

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
