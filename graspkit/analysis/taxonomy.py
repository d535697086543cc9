"""The complete taxonomy of the grasp (paper §7): the generic sieve and the grasp-specific census.

A *nullity pattern* says, for every FGM variable, whether its variation is zero (0) or not (*).
There are ``2^11 = 2048`` patterns for the soft-synergy FGM (33).

**Generic sieve** (:func:`sieve`, §7.1–7.2). Each equation ``Σ_v B_v dv = 0`` of the FGM forbids
the patterns in which a variable ``v`` whose block ``B_v`` is injective is non-zero while every other
variable of the equation is zero. A block is injective when it is an identity block (always), a
stiffness (``K_c``, ``K_q``, ``K_σ`` nonsingular) or by one of the paper's genericity assumptions
(``G_t`` full row rank in (14), ``S`` full column rank in (29)/(62)). These rules are exactly the
ones §7 lists:

* in-level (Tables 2–5): (25) forbids I.D, I.F, I.G; (27) H.D, H.F, H.G; (32) S.D, S.F, S.G,
  leaving ``4 × 5³ = 500`` combinations;
* intra-level: (8) ``w ≠ 0 ⇒ f ≠ 0`` (the paper invokes "G full row rank"; the implication holds for
  any G because the block of w in (8) is the identity); (14) ``u ≠ 0 ⇔ C_o ≠ 0``; (19)
  ``C_h ≠ 0 ⇒ q ≠ 0``; (29) ``q_r ≠ 0 ⇔ σ ≠ 0``; (31) ``η ≠ 0 ⇒ τ ≠ 0 or σ ≠ 0`` (it gives the
  paper's "H.H only with S.H"); (23) ``τ ≠ 0 ⇒ f, u or q ≠ 0`` ("not O.D with I.H and H.C").

**Discrepancy with the paper.** Applying exactly these rules leaves **73** combinations (72
non-trivial); the paper states 57 (56). The rules as printed give the pairings listed in §7.2
one by one (checked in the tests), so the difference must come from a constraint that the text
does not state (Figure 2 is missing). We report 73 and do not force 57 (see :data:`PAPER_COUNT`).
One hypothesis reproduces 57 exactly: a *constant* synergy matrix, ``Σ = 0`` in (31), so that
``δη = S^T δτ`` and ``η ≠ 0 ⇒ τ ≠ 0`` (``sieve(constant_synergy=True)``; the paper's examples
have ``Σ = 0``). It removes the 16 combinations with ``τ = 0``, ``η ≠ 0`` (H.E / H.H with S.A,
S.B, S.C). We found no other single natural genericity assumption that gives 57.

**Grasp-specific census** (:func:`census`). For one grasp, a pattern with zero set ``Z`` and
non-zero set ``N`` is realised by some solution iff for every ``v ∈ N``:
``d(Z) > d(Z ∪ {v})``, with ``d(Z) = dim N(Z)`` (then a generic point of ``N(Z)`` has every ``v ∈ N``
non-zero: a finite union of proper subspaces cannot cover it). Dimensions come from
:class:`graspkit.analysis.subspaces.ScaledNullSpace` (same scaling and tolerance as the subspaces), one SVD
per zero set, cached. Feasible patterns that the generic rules forbid are flagged with the rule
and the assumption that fails for this grasp.
"""

from __future__ import annotations

from dataclasses import dataclass
from itertools import product
from typing import Iterable, Sequence

import numpy as np

from ..core.fgm import BlockSystem, build_fgm
from ..core.linearization import Linearization
from ..core.rank import DEFAULT_RTOL, NEAR_FACTOR
from .subspaces import ScaledNullSpace, scaled_null_space

#: The four levels of §7 and their variables, in the column order of Tables 2–5.
LEVELS: dict[str, tuple[str, ...]] = {
    "O": ("w", "u"),
    "I": ("f", "C_o", "C_h"),
    "H": ("tau", "q", "q_r"),
    "S": ("eta", "sigma", "sigma_r"),
}

#: Combinations reported by the paper after the intra-level rules (with / without the trivial one).
PAPER_COUNT: tuple[int, int] = (57, 56)

#: (equation, variable) -> assumption under which the variable's block is injective (non-identity).
ASSUMED_INJECTIVE: dict[tuple[str, str], str] = {
    ("(25)", "C_h"): "K_c nonsingular",
    ("(25)", "C_o"): "K_c nonsingular",
    ("(27)", "q"): "K_q nonsingular",
    ("(27)", "q_r"): "K_q nonsingular",
    ("(32)", "sigma"): "K_sigma nonsingular",
    ("(32)", "sigma_r"): "K_sigma nonsingular",
    ("(14)", "u"): "G_t full row rank (every object displacement stretches a contact spring)",
    ("(29)", "sigma"): "S full column rank",
    ("(62)", "sigma"): "S full column rank",
}

#: Order of the sieve steps: in-level equations first (Tables 2-5), then §7.2 in the paper's order.
STEP_ORDER: tuple[str, ...] = ("(25)", "(27)", "(32)", "(8)", "(14)", "(19)", "(29)", "(62)", "(31)", "(23)")

#: Short statement of each equation (for the step descriptions).
EQUATION_TEXT: dict[str, str] = {
    "(25)": "contact springs df = K_c (dC_h - dC_o)",
    "(27)": "joint springs dtau = K_q (dq_r - dq)",
    "(32)": "synergy springs deta = K_sigma (dsigma_r - dsigma)",
    "(8)": "object equilibrium G df + dw = 0",
    "(14)": "object contact frames dC_o = G_t^T du",
    "(19)": "hand contact frames dC_h = J dq",
    "(29)": "synergy dq_r = S dsigma",
    "(62)": "eigengrasp dq = S dsigma",
    "(31)": "synergy forces deta = S^T dtau + Sigma dsigma",
    "(23)": "hand equilibrium dtau = J^T df + U du + Q dq",
}

_LETTERS3 = {(1, 1, 1): "A", (1, 1, 0): "B", (1, 0, 1): "C", (1, 0, 0): "D",
             (0, 1, 1): "E", (0, 1, 0): "F", (0, 0, 1): "G", (0, 0, 0): "H"}
_LETTERS2 = {(1, 1): "A", (1, 0): "B", (0, 1): "C", (0, 0): "D"}


# ----------------------------------------------------------------------------------------------
# Rules
# ----------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class Rule:
    """``var ≠ 0 ⇒ some variable of others ≠ 0``, from one equation whose ``var`` block is injective.

    ``assumption`` is None for an identity block (always true), otherwise what must hold.
    """

    equation: str
    var: str
    others: tuple[str, ...]
    assumption: str | None = None

    def violated(self, nonzero: frozenset | set) -> bool:
        return self.var in nonzero and not any(o in nonzero for o in self.others)

    @property
    def text(self) -> str:
        rhs = " or ".join(self.others) if self.others else "(nothing)"
        return f"{self.var} != 0 => {rhs} != 0"

    def to_dict(self) -> dict:
        return {"equation": self.equation, "rule": self.text, "assumption": self.assumption}


def _is_identity(b: np.ndarray) -> bool:
    b = np.asarray(b, dtype=float)
    return b.ndim == 2 and b.shape[0] == b.shape[1] and np.array_equal(b, np.eye(b.shape[0]))


def rules_for(system: BlockSystem) -> list[Rule]:
    """The sieve rules implied by the equations of ``system`` (see module docstring)."""
    out = []
    for eq in system.equations:
        # variables with an all-zero block (e.g. Sigma = 0 in (31)) do not take part
        names = [n for n in system.names if n in eq.blocks and np.any(np.asarray(eq.blocks[n]) != 0)]
        for v in names:
            key = (eq.ref, v)
            if _is_identity(eq.blocks[v]):
                assumption = None
            elif key in ASSUMED_INJECTIVE:
                assumption = ASSUMED_INJECTIVE[key]
            else:
                continue
            out.append(Rule(eq.ref, v, tuple(n for n in names if n != v), assumption))
    return out


def _ordered_equations(system: BlockSystem) -> list[str]:
    refs = list(dict.fromkeys(eq.ref for eq in system.equations))
    known = [r for r in STEP_ORDER if r in refs]
    return known + [r for r in refs if r not in known]


def group_labels(nonzero: Iterable[str], names: Sequence[str]) -> list[str]:
    """Level groups (Tables 2–5) of a pattern, e.g. ``["O.D", "I.C", "H.A", "S.E"]``.

    A level whose variables are not all in ``names`` is written with its variables, e.g. for the
    rigid model ``"H[tau*,q0]"``; a level with no variable in ``names`` is left out.
    """
    nz = set(nonzero)
    out = []
    for lev, vars_ in LEVELS.items():
        present = [v for v in vars_ if v in names]
        if not present:
            continue
        bits = tuple(int(v in nz) for v in vars_)
        if len(present) == len(vars_):
            out.append(f"{lev}.{(_LETTERS2 if len(vars_) == 2 else _LETTERS3)[bits]}")
        else:
            out.append(f"{lev}[" + ",".join(f"{v}{'*' if v in nz else '0'}" for v in present) + "]")
    return out


# ----------------------------------------------------------------------------------------------
# Generic sieve (§7.1-7.2)
# ----------------------------------------------------------------------------------------------

def prototype_system(model: str = "soft_synergy", constant_synergy: bool = False) -> BlockSystem:
    """A structural prototype of ``model`` (random matrices, fixed seed): only its block pattern
    (which blocks are identities, which variables each equation involves) is used by the sieve.
    ``constant_synergy=True`` sets ``Sigma = 0`` (S independent of σ, eq. 31: dη = S^T dτ)."""
    rng = np.random.default_rng(0)
    c, nq, ns, nw = 4, 4, 1, 3
    spd = lambda n: (lambda M: M @ M.T + n * np.eye(n))(rng.standard_normal((n, n)))  # noqa: E731
    lin = Linearization(G=rng.standard_normal((nw, c)), Gt=rng.standard_normal((nw, c)),
                        J=rng.standard_normal((c, nq)), Q=rng.standard_normal((nq, nq)),
                        U=rng.standard_normal((nq, nw)), Kc=spd(c), Kq=spd(nq),
                        S=rng.standard_normal((nq, ns)), Ks=spd(ns),
                        Sigma=np.zeros((ns, ns)) if constant_synergy else rng.standard_normal((ns, ns)),
                        planar=True)
    return build_fgm(lin, model)


@dataclass(frozen=True)
class SieveStep:
    equation: str
    description: str
    rules: tuple[Rule, ...]
    in_level: bool
    remaining: int

    def to_dict(self) -> dict:
        assumptions = sorted({r.assumption for r in self.rules if r.assumption})
        return {"rule": self.description, "equation": self.equation, "remaining": self.remaining,
                "in_level": self.in_level, "implications": [r.text for r in self.rules],
                "assumptions": assumptions}


@dataclass(frozen=True)
class Sieve:
    """Result of the generic sieve: the steps with their counts and the surviving patterns."""

    model: str
    names: tuple[str, ...]
    steps: tuple[SieveStep, ...]
    patterns: tuple[frozenset, ...]
    rules: tuple[Rule, ...]
    constant_synergy: bool = False

    @property
    def count(self) -> int:
        return len(self.patterns)

    def allows(self, nonzero: Iterable[str]) -> bool:
        return frozenset(nonzero) in set(self.patterns)

    def combinations(self) -> list[list[str]]:
        return [group_labels(p, self.names) for p in self.patterns]

    def note(self) -> str:
        if self.model != "soft_synergy":
            return ""
        if self.constant_synergy:
            return (f"With a constant synergy matrix (Sigma = 0 in (31): eta != 0 => tau != 0) the rules leave "
                    f"{self.count} combinations, the paper's {PAPER_COUNT[0]}; without that assumption, 73.")
        return (f"The intra-level rules as printed in §7.2 leave {self.count} combinations "
                f"({self.count - 1} without the trivial one); the paper states {PAPER_COUNT[0]} "
                f"({PAPER_COUNT[1]}). Assuming a constant synergy matrix (Sigma = 0 in (31), so eta != 0 "
                "=> tau != 0) gives exactly 57; the text does not state that rule.")

    def to_dict(self) -> dict:
        """``{"steps": [{"rule", "equation", "remaining"}, ...], "combinations": [[...], ...]}``."""
        d = {"model": self.model, "variables": list(self.names), "total": 2 ** len(self.names),
             "steps": [{"rule": "all nullity patterns", "equation": "", "remaining": 2 ** len(self.names)}]
             + [s.to_dict() for s in self.steps],
             "count": self.count, "nontrivial": self.count - int(frozenset() in set(self.patterns)),
             "combinations": self.combinations()}
        d["constant_synergy"] = self.constant_synergy
        if self.model == "soft_synergy":
            d["paper_count"] = PAPER_COUNT[0]
            d["note"] = self.note()
        return d



def _describe(ref: str, rules: Sequence[Rule], in_level: bool) -> str:
    base = EQUATION_TEXT.get(ref, f"equation {ref}")
    kind = "in-level" if in_level else "intra-level"
    return f"{kind} {base}: " + "; ".join(r.text for r in rules)


def sieve(model: str | BlockSystem = "soft_synergy", constant_synergy: bool = False) -> Sieve:
    """The generic sieve of §7 for an actuation model (or the structure of a given system).

    ``constant_synergy=True`` assumes ``Sigma = 0`` in (31) (adds ``η ≠ 0 ⇒ τ ≠ 0``): for the
    soft-synergy model this gives exactly the paper's 57 combinations (see module docstring).
    """
    system = prototype_system(model, constant_synergy) if isinstance(model, str) else model
    names = system.names
    rules = rules_for(system)
    level_of = {v: lev for lev, vs in LEVELS.items() for v in vs}
    alive = [frozenset(n for n, b in zip(names, bits) if b) for bits in product((1, 0), repeat=len(names))]
    steps = []
    eq_vars = {eq.ref: [n for n in names if n in eq.blocks] for eq in system.equations}
    # in-level steps first (they are independent of the others, so the order only changes the counts shown)
    for ref in _ordered_equations(system):
        rs = [r for r in rules if r.equation == ref]
        if not rs:
            continue
        in_level = len({level_of.get(v, v) for v in eq_vars[ref]}) == 1
        alive = [p for p in alive if not any(r.violated(p) for r in rs)]
        steps.append(SieveStep(ref, _describe(ref, rs, in_level), tuple(rs), in_level, len(alive)))
    return Sieve(system.model, names, tuple(steps), tuple(alive), tuple(rules), bool(constant_synergy))


# ----------------------------------------------------------------------------------------------
# Grasp-specific census
# ----------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class Pattern:
    """A feasible nullity pattern of one grasp.

    ``dim`` is ``d(Z)``, the dimension of the closure (all solutions with ``zero`` = 0);
    ``margin`` the smallest margin of the rank decisions that made it feasible;
    ``forbidden_by`` the generic rules it violates (an assumption fails for this grasp).
    """

    nonzero: tuple[str, ...]
    zero: tuple[str, ...]
    dim: int
    margin: float
    groups: tuple[str, ...]
    forbidden_by: tuple[Rule, ...] = ()

    @property
    def near(self) -> bool:
        return self.margin < NEAR_FACTOR

    def to_dict(self) -> dict:
        d = {"nonzero": list(self.nonzero), "zero": list(self.zero), "dim": self.dim,
             "groups": list(self.groups), "margin": None if not np.isfinite(self.margin) else float(self.margin),
             "near": self.near}
        if self.forbidden_by:
            d["forbidden_by"] = [r.to_dict() for r in self.forbidden_by]
        return d


@dataclass(frozen=True)
class Census:
    """Feasible nullity patterns of one grasp (``feasible``, trivial pattern included last)."""

    model: str
    names: tuple[str, ...]
    null_dim: int
    feasible: tuple[Pattern, ...]
    rtol: float
    n_zero_sets: int

    @property
    def count(self) -> int:
        return len(self.feasible)

    @property
    def violations(self) -> list[Pattern]:
        return [p for p in self.feasible if p.forbidden_by]

    def failed_assumptions(self) -> list[str]:
        out = []
        for p in self.violations:
            for r in p.forbidden_by:
                a = r.assumption or f"none (identity block in {r.equation}): a rank decision near the tolerance"
                if a not in out:
                    out.append(a)
        return out

    def to_dict(self) -> dict:
        """``{"feasible": [{"nonzero", "zero", "dim", ...}, ...], ...}``."""
        return {"model": self.model, "variables": list(self.names), "null_dim": self.null_dim, "rtol": self.rtol,
                "count": self.count, "nontrivial": sum(1 for p in self.feasible if p.nonzero),
                "feasible": [p.to_dict() for p in self.feasible],
                "failed_assumptions": self.failed_assumptions(),
                "near": any(p.near for p in self.feasible)}



def census(system: BlockSystem, rtol: float = DEFAULT_RTOL, space: ScaledNullSpace | None = None) -> Census:
    """Which nullity patterns over ``system.names`` have a solution, each with ``d(Z)``."""
    space = scaled_null_space(system, rtol) if space is None else space
    names = system.names
    n = len(names)
    rules = rules_for(system)
    dims, margins = {}, {}
    for mask in range(1 << n):
        zero = [names[i] for i in range(n) if mask >> i & 1]
        cl = space.closure(zero)                               # cached per zero set
        dims[mask], margins[mask] = cl.dim, cl.margin
    feasible = []
    for mask in range(1 << n):
        free = [i for i in range(n) if not mask >> i & 1]
        ok = all(dims[mask] > dims[mask | 1 << i] for i in free)
        if not ok:
            continue
        margin = min([margins[mask]] + [margins[mask | 1 << i] for i in free])
        nz = tuple(names[i] for i in free)
        zs = tuple(names[i] for i in range(n) if mask >> i & 1)
        bad = tuple(r for r in rules if r.violated(set(nz)))
        feasible.append(Pattern(nz, zs, dims[mask], margin, tuple(group_labels(nz, names)), bad))
    feasible.sort(key=lambda p: (-p.dim, -len(p.nonzero), [names.index(v) for v in p.zero]))
    return Census(system.model, names, space.dim, tuple(feasible), rtol, 1 << n)


