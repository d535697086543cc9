"""All graspkit exceptions, in one place.

Every error a user can cause derives from :class:`GraspkitError`; the CLI turns it into one line
on stderr and exit status 2. Messages name the object (file, field, block, variable) and what is
wrong with it.
"""

from __future__ import annotations

import re
from typing import Iterable

#: A value quoted as ``repr`` writes it (``'...'`` or ``"..."``), for :func:`cut_quoted`.
#: a quoted value as ``repr`` writes it (compiled on first use, by re's cache: errors only)
_QUOTED = r"(?<!\w)'(?:[^'\\]|\\.)*'(?!\w)" + "|" + r'(?<!\w)"(?:[^"\\]|\\.)*"(?!\w)'


def cut_quoted(text: str, n: int = 60) -> str:
    """Every quoted value (``'...'`` or ``"..."``, as ``repr`` writes them) longer than ``n``
    characters in ``text`` cut to a prefix: messages that echo user values stay short."""
    return re.sub(_QUOTED, lambda m: m.group(0) if len(m.group(0)) <= n + 2 else m.group(0)[: n - 3] + "..." + m.group(0)[0],
                  str(text))


class GraspkitError(Exception):
    """Base class of every error graspkit raises on purpose."""


class BlockShapeError(GraspkitError, ValueError):
    """A block of a linear system has the wrong shape for its equation or variable."""


class NonFiniteError(GraspkitError, ValueError):
    """A matrix holds NaN or inf."""


class StiffnessError(GraspkitError, ValueError):
    """A stiffness matrix is not square, not symmetric or not positive definite."""


class ArgumentError(GraspkitError, ValueError):
    """A function argument is invalid: a variable that the system does not have, a wrong number
    of values, a clash of options. (Rank assumptions that fail are :class:`RankError`.)"""


class UnknownName(GraspkitError, KeyError):
    """A name that is not one of the known ``choices`` (a joint, link, contact, model, variable, ...).

    The only place that makes "did you mean" hints: ``str(err)`` (also :attr:`message`) is
    ``unknown <kind> '<name>' [<where>]; did you mean '<a>' or '<b>'? (<note>)``, where ``note`` defaults to
    the list of choices when there are at most ``list_max`` of them. Attributes: ``kind``, ``name``,
    ``choices`` (tuple), ``suggestions`` (the close matches, best first).
    """

    def __init__(self, kind: str, name, choices: Iterable, *, where: str | None = None, n: int = 2,
                 cutoff: float = 0.5, note: str | None = None, list_max: int = 20):
        self.kind, self.name = kind, name
        self.choices = tuple(choices)
        import difflib                   # on the error path only (``import graspkit`` stays light)

        self.suggestions = tuple(difflib.get_close_matches(str(name), [str(c) for c in self.choices], n=n,
                                                           cutoff=cutoff))
        if note is None and 0 < len(self.choices) <= list_max:
            note = "choose one of " + ", ".join(str(c) for c in self.choices)
        self.message = (f"unknown {kind} {name!r}" + (f" {where}" if where else "") + self.hint
                        + (f" ({note})" if note else ""))
        super().__init__(self.message)

    @property
    def hint(self) -> str:
        """``"; did you mean 'a' or 'b'?"`` (empty when nothing is close)."""
        if not self.suggestions:
            return ""
        return "; did you mean " + " or ".join(repr(c) for c in self.suggestions) + "?"

    def __str__(self) -> str:          # KeyError would quote the message
        return self.message


class RankError(GraspkitError, ArithmeticError):
    """A rank assumption fails (e.g. the chosen inputs do not determine the system)."""


class SingularPivotError(RankError):
    """GEROME-B found no admissible (square, full-rank) pivot block."""


class ModelError(GraspkitError, ValueError):
    """A hand model (URDF, link, joint, contact) is unusable as given."""


class ConfigError(GraspkitError, ValueError):
    """A grasp configuration file is invalid. ``str(err)`` is one line: ``file: field: problem``."""

    def __init__(self, message: str, *, file: str | None = None, field: str | None = None):
        message = cut_quoted(message)                 # echoed values: a short prefix
        if field is not None and len(field) > 120:
            field = field[:117] + "..."
        self.file = file
        self.field = field
        self.problem = message
        parts = [p for p in (file, field) if p]
        super().__init__(": ".join([*parts, message]))


class HessianLayoutError(GraspkitError, RuntimeError):
    """Pinocchio's kinematic Hessian does not match a finite difference (layout changed)."""


class ForceInputError(ArgumentError):
    """A force-analysis input is unusable: friction coefficient, limits, normal, disturbance size."""


class LimitError(ConfigError):
    """An input exceeds a size limit of :mod:`graspkit.io.limits` (the message names the
    environment variable that raises it)."""


class OutputError(ConfigError):
    """An output target (``--out``, ``--html``) is refused or cannot be written; nothing was replaced."""


class ViewerError(GraspkitError, RuntimeError):
    """The MeshCat viewer server could not be started (busy port, no server in time)."""
