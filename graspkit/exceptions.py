"""All graspkit exceptions, in one place.

Every error a user can cause derives from :class:`GraspkitError`; the CLI turns it into one line
on stderr and exit status 2. Messages name the object (file, field, block, variable) and what is
wrong with it.
"""

from __future__ import annotations


class GraspkitError(Exception):
    """Base class of every error graspkit raises on purpose."""


class BlockShapeError(GraspkitError, ValueError):
    """A block of a linear system has the wrong shape for its equation or variable."""


class NonFiniteError(GraspkitError, ValueError):
    """A matrix holds NaN or inf."""


class StiffnessError(GraspkitError, ValueError):
    """A stiffness matrix is not square, not symmetric or not positive definite."""


class RankError(GraspkitError, ArithmeticError):
    """A rank assumption fails (e.g. the chosen inputs do not determine the system)."""


class SingularPivotError(RankError):
    """GEROME-B found no admissible (square, full-rank) pivot block."""


class ModelError(GraspkitError, ValueError):
    """A hand model (URDF, link, joint, contact) is unusable as given."""


class ConfigError(GraspkitError, ValueError):
    """A grasp configuration file is invalid. ``str(err)`` is one line: ``file: field: problem``."""

    def __init__(self, message: str, *, file: str | None = None, field: str | None = None):
        self.file = file
        self.field = field
        self.problem = message
        parts = [p for p in (file, field) if p]
        super().__init__(": ".join([*parts, message]))


class HessianLayoutError(GraspkitError, RuntimeError):
    """Pinocchio's kinematic Hessian does not match a finite difference (layout changed)."""
