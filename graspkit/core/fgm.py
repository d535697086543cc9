"""The Fundamental Grasp Matrix as a named-block linear system, and the actuation models.

A grasp linearised about an equilibrium obeys ``A dy = 0`` (eq. 33), where ``A`` is the
Fundamental Grasp Matrix (FGM) and ``dy`` stacks the variations of named variables (the
augmented configuration). :class:`BlockSystem` keeps that structure: variables with names and
sizes, equations as named block rows (``dict`` variable name -> block), and a choice of inputs
(independent variables). The dense matrix ``A`` is assembled on demand.

Variables (paper Table 1; docs/architecture.md "Names of the FGM variables"), in this order:

====== =============================== ====== ==================================================
name   paper                           size   meaning
====== =============================== ====== ==================================================
f      δf_{c^h}^{c^o}                  c      contact force, hand on object, object contact frames
tau    δτ                              nq     joint torques
eta    δη                              ns     synergy generalised forces
u      δu                              nw     object configuration
C_h    δC_{ac^h}^{c^o}                 c      hand contact frame displacement
C_o    δC_{ac^o}^{c^o}                 c      object contact frame displacement
q      δq                              nq     joint configuration
q_r    δq_r                            nq     joint reference configuration
sigma  δσ                              ns     synergy configuration
w      δw_e^b                          nw     external wrench on the object, body frame
sigma_r δσ_r                           ns     synergy references
====== =============================== ====== ==================================================

Actuation models (:data:`MODELS`, default inputs in brackets):

* ``rigid`` (eq. 121; [w, q]): equations (25), (23), (8), (19), (14).
* ``elastic`` (eq. 125; [w, q_r]): rigid + joint springs (27).
* ``soft_synergy`` (eq. 33; [w, sigma_r]): elastic + (29), (31), (32).
* ``eigengrasp`` (eq. 121 + 62; [w, sigma]): rigid + ``dq = S dsigma`` and (31).

Any other inputs with the same total size may be chosen (``u`` for ``w`` gives the grasp
stiffness; ``eta`` for ``sigma_r`` force-controlled synergies), and equations and variables may be
added for another actuation (§8) with :meth:`BlockSystem.extended`.

Equation (8) is kept in its original form ``G df + dw = 0``; the null-pivot fix of eq. (43) is
applied by GEROME-B (:func:`graspkit.core.solve.gerome_b`), not baked into ``A``, so that ``A`` is the
paper's (33) and (121)/(125) are reproduced by :func:`graspkit.core.solve.gerome_b` itself.
"""

from __future__ import annotations

from dataclasses import InitVar, dataclass, field
from functools import cached_property
from typing import Iterable, Mapping, Sequence

import numpy as np

from ..exceptions import ArgumentError, BlockShapeError, NonFiniteError, UnknownName
from .linearization import Linearization
from .memo import remember

#: Canonical order of the FGM variables (eq. 33).
VARIABLE_ORDER: tuple[str, ...] = ("f", "tau", "eta", "u", "C_h", "C_o", "q", "q_r", "sigma", "w", "sigma_r")

#: One-line meaning of each variable, for reports.
VARIABLE_DOC: dict[str, str] = {
    "f": "contact force variation, hand on object, object contact frames",
    "tau": "joint torques",
    "eta": "synergy generalised forces",
    "u": "object configuration",
    "C_h": "hand contact frame displacement",
    "C_o": "object contact frame displacement",
    "q": "joint configuration",
    "q_r": "joint reference configuration",
    "sigma": "synergy configuration",
    "w": "external wrench on the object, body frame",
    "sigma_r": "synergy references",
}

#: Actuation model name -> default inputs (first: object side, second: hand side).
MODELS: dict[str, tuple[str, str]] = {
    "rigid": ("w", "q"),
    "elastic": ("w", "q_r"),
    "soft_synergy": ("w", "sigma_r"),
    "eigengrasp": ("w", "sigma"),
}

#: Actuation model name -> its variables, in the paper's column order (eqs. 121, 125, 33; 121 + 62).
MODEL_VARIABLES: dict[str, tuple[str, ...]] = {
    "rigid": ("f", "tau", "u", "C_h", "C_o", "q", "w"),
    "elastic": ("f", "tau", "u", "C_h", "C_o", "q", "q_r", "w"),
    "soft_synergy": VARIABLE_ORDER,
    "eigengrasp": ("f", "tau", "eta", "u", "C_h", "C_o", "q", "sigma", "w"),
}

#: The actuation models with synergy variables: they need a synergy matrix ``S`` (eqs. 29, 31, 62).
SYNERGY_MODELS: tuple[str, ...] = tuple(m for m, v in MODEL_VARIABLES.items() if "sigma" in v)


def models_of(lin: Linearization) -> tuple[str, ...]:
    """The actuation models :func:`build_fgm` can assemble from ``lin``: every one of
    :data:`MODELS`, less :data:`SYNERGY_MODELS` when ``lin`` has no synergy matrix."""
    return tuple(m for m in MODELS if lin.S is not None or m not in SYNERGY_MODELS)


#: The fully actuated (rigid) subsystem (121): its equation rows and the variables they determine
#: given ``(w, q)`` — the canonical form (122)-(124) ``W^f``, ``R^f`` of every model's reduction.
FULLY_ACTUATED_ROWS: tuple[str, ...] = ("f", "tau", "w", "C_h", "C_o")
FULLY_ACTUATED: tuple[str, ...] = tuple(v for v in MODEL_VARIABLES["rigid"] if v not in MODELS["rigid"])


def model_equations(model: str, m: Mapping, eye) -> list[tuple[str, dict, str]]:
    """The equation rows of the FGM of ``model``: ``[(row name, {variable: block}, paper eq.)]``.

    The one statement of the model table, shared by :func:`build_fgm` (numeric blocks) and
    :func:`graspkit.symbolic.blocks.symbolic_fgm` (matrix symbols): ``m`` maps ``G, Gt, J, Q, U, Kc,
    Kq, Ks, S, Sigma`` to blocks that support ``-`` and ``.T``; ``eye(v)`` is the identity of the size
    of variable ``v``. Rows follow the paper's order (pivots on the block diagonal):

    * ``f``   (25): ``df - K_c dC_h + K_c dC_o = 0``
    * ``tau`` (23): ``-J^T df + dtau - U du - Q dq = 0``
    * ``eta`` (31): ``-S^T dtau + deta - Sigma dsigma = 0``            (synergy models)
    * ``w``   (8):  ``G df + dw = 0``
    * ``C_h`` (19): ``dC_h - J dq = 0``
    * ``C_o`` (14): ``-G_t^T du + dC_o = 0``
    * ``q``   (27): ``dtau + K_q dq - K_q dq_r = 0``                   (elastic, soft_synergy)
    * ``q``   (62): ``dq - S dsigma = 0``                              (eigengrasp)
    * ``q_r`` (29): ``dq_r - S dsigma = 0``                            (soft_synergy)
    * ``sigma`` (32): ``deta + K_s dsigma - K_s dsigma_r = 0``         (soft_synergy)
    """
    if model not in MODELS:
        raise UnknownName("actuation model", model, MODELS)
    rows = [("f", {"f": eye("f"), "C_h": -m["Kc"], "C_o": m["Kc"]}, "(25)"),
            ("tau", {"f": -m["J"].T, "tau": eye("tau"), "u": -m["U"], "q": -m["Q"]}, "(23)")]
    if model in SYNERGY_MODELS:
        rows.append(("eta", {"tau": -m["S"].T, "eta": eye("eta"), "sigma": -m["Sigma"]}, "(31)"))
    rows += [("w", {"f": m["G"], "w": eye("w")}, "(8)"),
             ("C_h", {"C_h": eye("C_h"), "q": -m["J"]}, "(19)"),
             ("C_o", {"u": -m["Gt"].T, "C_o": eye("C_o")}, "(14)")]
    if model in ("elastic", "soft_synergy"):
        rows.append(("q", {"tau": eye("q"), "q": m["Kq"], "q_r": -m["Kq"]}, "(27)"))
    if model == "soft_synergy":
        rows.append(("q_r", {"q_r": eye("q_r"), "sigma": -m["S"]}, "(29)"))
        rows.append(("sigma", {"eta": eye("sigma"), "sigma": m["Ks"], "sigma_r": -m["Ks"]}, "(32)"))
    if model == "eigengrasp":
        rows.append(("q", {"q": eye("q"), "sigma": -m["S"]}, "(62)"))
    return rows


@dataclass(frozen=True)
class Variable:
    """A block of the augmented configuration ``y``: name, size and meaning."""

    name: str
    size: int
    doc: str = ""


@dataclass(frozen=True)
class Equation:
    """A block row of the FGM: ``sum_v blocks[v] @ dv = 0``.

    Attributes:
        name: short label (by convention the variable whose identity block sits in this row, as
            in eq. (33): the row of (25) is ``"f"``; the equilibrium (8) is ``"w"``).
        blocks: variable name -> matrix (rows x size of that variable); absent means zero.
        ref: the paper's equation number, e.g. ``"(25)"``.
    """

    name: str
    blocks: Mapping[str, np.ndarray]
    ref: str = ""

    @property
    def rows(self) -> int:
        return next(iter(self.blocks.values())).shape[0]

    @classmethod
    def _of(cls, name: str, blocks: Mapping[str, np.ndarray], ref: str) -> "Equation":
        """``cls(name, blocks, ref)`` without the frozen dataclass ``__init__`` (build_fgm's rows)."""
        eq = object.__new__(cls)
        eq.__dict__.update(name=name, blocks=blocks, ref=ref)
        return eq


@dataclass(frozen=True)
class BlockSystem:
    """A homogeneous linear system ``A dy = 0`` with named variables and named block rows.

    Use :func:`build_fgm` for the paper's actuation models, or build one directly for another
    actuation (§8). Construction checks every block's shape and finiteness.

    ``derived``: storage for results that depend on ``A`` only (not on the inputs), shared by the
    systems :meth:`with_inputs` makes. The modules that compute such results own their keys and
    fill it (:func:`graspkit.core.scaling.equilibration`, :func:`graspkit.core.solve.solution_space`);
    the system itself never reads it.

    ``checked=True`` (:func:`build_fgm` from a checked :class:`Linearization`, :meth:`with_inputs`
    of a system already built) skips the per-block shape and finiteness checks, not the inputs'.
    """

    variables: tuple[Variable, ...]
    equations: tuple[Equation, ...]
    inputs: tuple[str, ...]
    model: str = "custom"
    lin: Linearization | None = field(default=None, compare=False, repr=False)
    derived: dict = field(default_factory=dict, compare=False, repr=False)
    checked: InitVar[bool] = False

    def __post_init__(self, checked: bool = False):
        # build_fgm's systems: the structure (variables, equation rows, inputs) was checked once; its
        # structure-only properties are kept and given to every system of that structure
        memo_key = (self.derived.get("core.fgm.structure"), self.inputs) if checked else (None,)
        if memo_key[0] is not None:
            hit = _CHECKED.get(memo_key)
            if hit is not None:                # (the dicts copied: each system's own, as computed)
                self.__dict__.update(names=hit[0], dependent=hit[1], shape=hit[2], sizes=dict(hit[3]),
                                     _slices=dict(hit[4]))
                return
        names = [v.name for v in self.variables]
        if len(set(names)) != len(names):
            raise BlockShapeError(f"duplicate variable names in {names}")
        sizes = {v.name: v.size for v in self.variables}
        for eq in () if checked else self.equations:
            if not eq.blocks:
                raise BlockShapeError(f"equation {eq.name} {eq.ref}: has no blocks")
            rows = {np.shape(b)[0] for b in eq.blocks.values()}
            if len(rows) != 1:
                raise BlockShapeError(f"equation {eq.name} {eq.ref}: blocks have different row counts {sorted(rows)}")
            for vname, block in eq.blocks.items():
                if vname not in sizes:
                    raise BlockShapeError(f"equation {eq.name} {eq.ref}: unknown variable {vname!r}")
                b = block if type(block) is np.ndarray and block.dtype == np.float64 else np.asarray(block, dtype=float)
                if b.ndim != 2 or b.shape[1] != sizes[vname]:
                    raise BlockShapeError(
                        f"equation {eq.name} {eq.ref}, block of {vname}: expected {sizes[vname]} columns, got shape {b.shape}")
                total = float(np.add.reduce(b, axis=None)) if b.size else 0.0
                if total - total != 0.0 and not np.all(np.isfinite(b)):   # a finite sum has no NaN/inf
                    raise NonFiniteError(f"equation {eq.name} {eq.ref}, block of {vname}: contains NaN or inf")
        for name in self.inputs:
            if name not in sizes:
                raise UnknownName("input variable", name, names)
        if len(set(self.inputs)) != len(self.inputs):
            raise ArgumentError(f"inputs {self.inputs} name a variable twice")
        n_in = sum(sizes[n] for n in self.inputs)
        r, c = self.shape
        if n_in != c - r:
            raise ArgumentError(
                f"inputs {', '.join(self.inputs)} have {n_in} components but the system has "
                f"{c} unknowns and {r} equations: it needs exactly {c - r} input components")
        if memo_key[0] is not None:
            remember(_CHECKED, memo_key, (self.names, self.dependent, self.shape, dict(self.sizes), dict(self._slices)))

    # structure ----------------------------------------------------------------------------------
    @cached_property
    def names(self) -> tuple[str, ...]:
        return tuple(v.name for v in self.variables)

    @cached_property
    def sizes(self) -> dict[str, int]:
        return {v.name: v.size for v in self.variables}

    @cached_property
    def dependent(self) -> tuple[str, ...]:
        return tuple(n for n in self.names if n not in self.inputs)

    @cached_property
    def shape(self) -> tuple[int, int]:
        return sum(eq.rows for eq in self.equations), sum(v.size for v in self.variables)

    @cached_property
    def _offsets(self) -> dict[str, int]:
        out, k = {}, 0
        for v in self.variables:
            out[v.name] = k
            k += v.size
        return out

    @cached_property
    def _slices(self) -> dict[str, slice]:
        return {n: slice(k, k + self.sizes[n]) for n, k in self._offsets.items()}

    def slice(self, name: str) -> slice:
        """Columns of variable ``name`` in ``A`` (entries of ``y``)."""
        try:
            return self._slices[name]
        except KeyError:
            raise KeyError(f"no variable {name!r} in this system (variables: {', '.join(self.names)})") from None

    def row_slices(self) -> list[slice]:
        out, k = [], 0
        for eq in self.equations:
            out.append(slice(k, k + eq.rows))
            k += eq.rows
        return out

    def split(self, y: np.ndarray) -> dict[str, np.ndarray]:
        """Blocks of a solution vector (or of the rows of a basis matrix), by variable name."""
        y = np.asarray(y)
        return {n: y[self.slice(n)] for n in self.names}

    @cached_property
    def A(self) -> np.ndarray:
        """The dense FGM (rows: equations in order; columns: variables in order). Read-only.

        For an FGM of :func:`build_fgm`, the flat positions of its blocks' entries (blocks in the
        equations' order, each row-major) are memoised per structure, and ``A`` is filled by one
        scatter of the blocks laid end to end: the same entries as the block assignments."""
        r, c = self.shape
        key = self.derived.get("core.fgm.structure")
        index = None if key is None else _A_INDEX.get(key)
        A = np.zeros((r, c))
        if index is not None:
            A.put(index, np.concatenate([b for eq in self.equations for b in eq.blocks.values()], axis=None))
        else:
            places, exact = [], True
            for rs, eq in zip(self.row_slices(), self.equations):
                for vname, block in eq.blocks.items():
                    cs = self.slice(vname)
                    A[rs, cs] = block
                    exact &= np.shape(block) == (rs.stop - rs.start, cs.stop - cs.start)
                    places.append((np.arange(rs.start, rs.stop)[:, None] * c + np.arange(cs.start, cs.stop)).ravel())
            if key is not None and exact:              # (a broadcast block keeps the assignments)
                index = np.concatenate(places) if places else np.zeros(0, dtype=np.intp)
                index.setflags(write=False)
                remember(_A_INDEX, key, index)
        A.setflags(write=False)
        return A

    def block(self, equation: str, variable: str) -> np.ndarray:
        """The block of ``variable`` in the equation named ``equation`` (zeros if absent)."""
        eq = self.equation(equation)
        if variable in eq.blocks:
            return np.asarray(eq.blocks[variable], dtype=float)
        return np.zeros((eq.rows, self.sizes[variable]))

    def equation(self, name: str) -> Equation:
        for eq in self.equations:
            if eq.name == name:
                return eq
        raise KeyError(f"no equation {name!r} (equations: {', '.join(e.name for e in self.equations)})")

    # variants -----------------------------------------------------------------------------------
    def with_inputs(self, inputs: Sequence[str]) -> "BlockSystem":
        """The same equations with other independent variables (same total size)."""
        other = BlockSystem(self.variables, self.equations, tuple(inputs), self.model, self.lin,
                            derived=self.derived, checked=True)   # same matrix A: share what depends on A only
        return other

    def extended(self, variables: Iterable[Variable] = (), equations: Iterable[Equation] = (),
                 inputs: Sequence[str] | None = None, model: str = "custom") -> "BlockSystem":
        """Add variables and equations (another actuation, §8) and choose the inputs."""
        return BlockSystem(self.variables + tuple(variables), self.equations + tuple(equations),
                           tuple(self.inputs if inputs is None else inputs), model, self.lin)

    def __repr__(self) -> str:  # short, notebook friendly
        r, c = self.shape
        return (f"BlockSystem(model={self.model!r}, shape={r}x{c}, variables=[{', '.join(f'{v.name}:{v.size}' for v in self.variables)}], "
                f"inputs={list(self.inputs)})")


#: flat positions in ``A`` of the blocks' entries, per build_fgm structure (:attr:`BlockSystem.A`)
_A_INDEX: dict = {}


def match_pivots(dependent: Sequence[str], candidates: Mapping[str, Sequence[str]]) -> dict[str, str]:
    """Definition 1's pivot assignment as a bipartite matching: variable -> equation name.

    ``candidates[v]`` lists the equations whose block of ``v`` is an admissible pivot (square and
    full rank, numerically or by assumption). The paper's diagonal (the equation named after the
    variable, eq. 33) is taken first where admissible, then augmenting paths match the rest, one
    pivot per equation. Unmatched variables are absent from the result (null pivots, eq. 43).
    Shared by the numeric (:func:`graspkit.core.solve.gerome_b`) and symbolic GEROME-B.
    """
    row_of: dict[str, str] = {}
    var_of: dict[str, str] = {}
    for v in dependent:
        if v in candidates.get(v, ()):
            row_of[v], var_of[v] = v, v

    def augment(v, seen):
        for r in candidates.get(v, ()):
            if r in seen:
                continue
            seen.add(r)
            if r not in var_of or augment(var_of[r], seen):
                row_of[v], var_of[r] = r, v
                return True
        return False

    for v in dependent:
        if v not in row_of:
            augment(v, set())
    return row_of


def build_fgm(lin: Linearization, model: str = "soft_synergy", inputs: Sequence[str] | None = None) -> BlockSystem:
    """Assemble the Fundamental Grasp Matrix of ``model`` from a :class:`Linearization`.

    Variables :data:`MODEL_VARIABLES`, rows :func:`model_equations` (eqs. 33, 121, 125; eigengrasp:
    121 + 62), default inputs :data:`MODELS`.
    """
    if model not in MODELS:
        raise UnknownName("actuation model", model, MODELS)
    needs_s = model in SYNERGY_MODELS
    if needs_s and lin.S is None:
        raise BlockShapeError(f"model {model!r} needs a synergy matrix S (nq x ns), none given")
    c, nq, nw = lin.c, lin.nq, lin.nw
    ns = lin.ns if needs_s else 0
    key = ("build_fgm", model, c, nq, nw, ns, tuple(lin.f_labels))   # the structure of A
    hit = _STRUCTURES.get(key)
    if hit is None:
        size = {"f": c, "tau": nq, "eta": ns, "u": nw, "C_h": c, "C_o": c, "q": nq, "q_r": nq,
                "sigma": ns, "w": nw, "sigma_r": ns}
        variables = tuple(Variable(n, size[n], VARIABLE_DOC[n]) for n in MODEL_VARIABLES[model])
        eyes = {}
        for n, k in size.items():                      # identity blocks, shared read-only
            eyes[n] = np.eye(k)
            eyes[n].setflags(write=False)
        tags = {k: _Source(k) for k in _LIN_BLOCKS}    # the same rows with the blocks' sources
        sources = tuple((b.name, b.transposed) for _, row, _ in model_equations(model, tags, lambda v: _Source(None))
                        for b in row.values())
        hit = remember(_STRUCTURES, key, (variables, eyes, sources))
    variables, eyes, sources = hit
    blocks = {k: getattr(lin, k) for k in _LIN_BLOCKS}
    eqs = tuple(Equation._of(n, b, ref) for n, b, ref in model_equations(model, blocks, eyes.__getitem__))
    chosen = tuple(MODELS[model] if inputs is None else inputs)
    # the Linearization checked every block (shape, finiteness): the blocks here are those,
    # their negatives and identities
    return BlockSystem(variables, eqs, chosen, model, lin, {"core.fgm.structure": key, BLOCK_SOURCES: sources},
                       checked=True)


#: Key of ``BlockSystem.derived`` under which :func:`build_fgm` records where each block comes from:
#: per block of :func:`graspkit.core.scaling._block_list`'s order, ``(name, transposed)`` with the
#: :class:`Linearization` attribute the block is (up to its sign) that matrix or its transpose, or
#: ``(None, False)`` for an identity block.
BLOCK_SOURCES = "core.fgm.sources"

_LIN_BLOCKS = ("G", "Gt", "J", "Q", "U", "Kc", "Kq", "Ks", "S", "Sigma")


class _Source:
    """A block of :func:`model_equations` by its source: the Linearization matrix and whether it is
    transposed (the sign is dropped)."""

    __slots__ = ("name", "transposed")

    def __init__(self, name: str | None, transposed: bool = False):
        self.name, self.transposed = name, transposed

    def __neg__(self) -> "_Source":
        return self

    @property
    def T(self) -> "_Source":
        return _Source(self.name, not self.transposed)


#: build_fgm's structures: (model, sizes, labels) -> (variables, identity blocks, block sources)
_STRUCTURES: dict = {}

#: (build_fgm's structure key, inputs) -> the structure-only properties of a checked BlockSystem
_CHECKED: dict = {}


def with_default_inputs(system: BlockSystem) -> BlockSystem:
    """``system`` with its model's default inputs (:data:`MODELS`), the inputs of §4 and §5-6.

    Shares the matrix, the scaling and the null space with ``system`` (BlockSystem.with_inputs)."""
    default = MODELS[system.model]
    return system if tuple(system.inputs) == default else system.with_inputs(default)
