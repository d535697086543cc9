"""graspkit: quasi-static grasp analysis for synergistic underactuated robotic hands.

Fundamental Grasp Matrix, GEROME-B, grasp properties and task subspaces (Gabiccini, Farnioli,
Bicchi). Start with :func:`load` (a YAML config path, or the name of a bundled config)::

    import graspkit
    g = graspkit.load("paper_precision_synergy")          # or "configs/paper_precision_synergy.yaml"
    print(g.analyze())
    g.respond(sigma_r=[1.0])["f"]

The curated API below is imported on first use (``import graspkit`` stays light); each name lives in
one module of the layout (docs/architecture.md):

=========================  ==========================================================================
``load``, ``GraspProblem``, ``Analysis``  ``graspkit.api`` — a configured grasp: ``.analyze()``, ``.respond()``, ...
``Linearization``           ``graspkit.core.linearization`` — G, G_t, J, Q, U, stiffnesses (§2)
``build_fgm``, ``MODELS``, ``BlockSystem``  ``graspkit.core.fgm`` — the Fundamental Grasp Matrix (33), (121), (125)
``find_x``, ``canonical_form``, ``gerome_b``, ``solution_space``  ``graspkit.core.solve`` — §3
``DEFAULT_RTOL``, ``RankDecision``  ``graspkit.core.rank`` — SVD rank decisions with margins
``grasp_properties``        ``graspkit.analysis.properties`` — §4
``decompose``, ``realize``, ``kinematic_displacement``, ``squeeze``  ``graspkit.analysis.subspaces`` — §5-6
``sieve``, ``census``       ``graspkit.analysis.taxonomy`` — §7
``canonical_formulas``      ``graspkit.symbolic.gerome`` — symbolic GEROME-B (App. D)
``Hand``, ``Contact``, ``Grasp``, ``ObjectFrame``, ``linearize``  ``graspkit.kinematics`` — Pinocchio
``named_modes``, ``LabelledArray``  ``graspkit.analysis.modes``, ``graspkit.report.labelled`` — ``graspkit modes``
``forces``, ``quality``, ``ForcesReport``, ``QualityReport``  ``graspkit.grasp_forces`` (``grasp_forces``, ``grasp_quality``) — ``graspkit forces`` / ``quality``: ``graspkit.forces(g, mu=0.8)`` = ``g.forces(mu=0.8)``
``close_config``, ``closed_yaml``  ``graspkit.config.close`` — ``graspkit close`` (the closed config and its YAML)
``models_table``, ``hand_from_robot``  ``graspkit.kinematics.robot`` — ``graspkit models``, one hand out of a robot
``GraspkitError``, ``ConfigError``, ``ArgumentError``, ``UnknownName``, ...  ``graspkit.exceptions``
=========================  ==========================================================================
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING

from .exceptions import (ArgumentError, BlockShapeError, ConfigError, GraspkitError, ModelError, NonFiniteError,
                         RankError, SingularPivotError, StiffnessError, UnknownName)

#: name -> module of every lazily imported name of the curated API
_LAZY = {
    "load": "api", "GraspProblem": "api", "Analysis": "api",
    "Linearization": "core.linearization",
    "build_fgm": "core.fgm", "BlockSystem": "core.fgm", "MODELS": "core.fgm",
    "find_x": "core.solve", "canonical_form": "core.solve", "gerome_b": "core.solve", "solution_space": "core.solve",
    "DEFAULT_RTOL": "core.rank", "RankDecision": "core.rank",
    "grasp_properties": "analysis.properties",
    "decompose": "analysis.subspaces", "realize": "analysis.subspaces",
    "kinematic_displacement": "analysis.subspaces", "squeeze": "analysis.subspaces",
    "named_modes": "analysis.modes", "LabelledArray": "report.labelled",
    "sieve": "analysis.taxonomy", "census": "analysis.taxonomy",
    "canonical_formulas": "symbolic.gerome",
    "Hand": "kinematics.hand", "Contact": "kinematics.contacts",
    "Grasp": "kinematics.grasp", "ObjectFrame": "kinematics.grasp", "linearize": "kinematics.grasp",
    # "module:attr" where the name differs (graspkit.grasp_forces is the module's own name)
    "forces": "grasp_forces:grasp_forces", "quality": "grasp_forces:grasp_quality", "ForcesReport": "grasp_forces",
    "QualityReport": "grasp_forces",
    "close_config": "config.close", "closed_yaml": "config.close",
    "models_table": "kinematics.robot", "hand_from_robot": "kinematics.robot",
}

__all__ = ["__version__", *_LAZY,
           "GraspkitError", "ConfigError", "ArgumentError", "UnknownName", "RankError", "SingularPivotError",
           "ModelError", "StiffnessError", "BlockShapeError", "NonFiniteError"]


def __getattr__(name: str):
    if name == "__version__":       # read from the installed metadata (importlib.metadata: ~10 ms) on first use
        from ._version import __version__

        globals()[name] = __version__
        return __version__
    mod = _LAZY.get(name)
    if mod is None:
        raise AttributeError(f"module 'graspkit' has no attribute {name!r}")
    mod, _, attr = mod.partition(":")
    value = getattr(importlib.import_module(f".{mod}", __name__), attr or name)
    globals()[name] = value          # later look-ups skip __getattr__
    return value


def __dir__():
    return sorted(set(globals()) | set(__all__))


if TYPE_CHECKING:  # pragma: no cover (for type checkers and IDEs: the same names, eagerly)
    from ._version import __version__
    from .analysis.modes import named_modes
    from .analysis.properties import grasp_properties
    from .analysis.subspaces import decompose, kinematic_displacement, realize, squeeze
    from .analysis.taxonomy import census, sieve
    from .api import Analysis, GraspProblem, load
    from .config.close import close_config, closed_yaml
    from .core.fgm import MODELS, BlockSystem, build_fgm
    from .core.linearization import Linearization
    from .core.rank import DEFAULT_RTOL, RankDecision
    from .core.solve import canonical_form, find_x, gerome_b, solution_space
    from .kinematics.contacts import Contact
    from .kinematics.grasp import Grasp, ObjectFrame, linearize
    from .grasp_forces import ForcesReport, QualityReport
    from .grasp_forces import grasp_forces as forces
    from .grasp_forces import grasp_quality as quality
    from .kinematics.hand import Hand
    from .kinematics.robot import hand_from_robot, models_table
    from .report.labelled import LabelledArray
    from .symbolic.gerome import canonical_formulas
