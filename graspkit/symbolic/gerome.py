"""Symbolic GEROME-B (Algorithm 1, §3.3): pivots by Definition 1, the null-pivot fix (43), the block
Gauss-Jordan elimination, and the canonical formulas of each FGM model (eqs. 123-132).

Works on the block systems of :mod:`graspkit.symbolic.blocks`; the numbers are checked against
the numeric canonical form by :mod:`graspkit.symbolic.numeric`.
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction
from typing import Iterable, Sequence

from sympy import Inverse, MatrixSymbol, Transpose
from sympy.matrices.expressions.matexpr import MatrixExpr

from ..core.fgm import FULLY_ACTUATED, FULLY_ACTUATED_ROWS, MODELS, match_pivots
from ..exceptions import SingularPivotError
from .blocks import _SHAPES, SIZE_SYMBOLS, Block, SymbolicEquation, SymbolicSystem, block_to_expr, symbolic_fgm, to_str

__all__ = ["select_pivots", "null_pivot_fix", "eliminate", "gerome_b_symbolic", "SymbolicCanonicalForm",
           "canonical_formulas"]

# ------------------------------------------------------------------------------------------------
# GEROME-B
# ------------------------------------------------------------------------------------------------
_INVERSE_NAMES = ("H", "L", "M", "N", "P", "V", "X", "Y", "Z")
_ALIAS_NAMES = ("T", "E", "F", "K", "D")


@dataclass
class Definition:
    """A named sub-expression: ``symbol = block`` (kind "alias") or ``symbol = block^{-1}``
    (kind "inverse")."""

    name: str
    symbol: MatrixSymbol
    kind: str
    block: Block
    ref: str = ""

    def expr(self, factor=True) -> MatrixExpr:
        e = block_to_expr(self.block, factor)
        return Inverse(e) if self.kind == "inverse" else e


class _Namer:
    """Hands out the names of eq. (130) (``H``, ``L``; ``T``) and records the definitions."""

    def __init__(self, taken: Iterable[str] = ()):
        self.taken = set(taken) | set(_SHAPES) | set(SIZE_SYMBOLS)
        self.definitions: list[Definition] = []

    def _next(self, pool: Sequence[str]) -> str:
        for n in pool:
            if n not in self.taken:
                self.taken.add(n)
                return n
        k = 1
        while f"{pool[0]}{k}" in self.taken:
            k += 1
        self.taken.add(f"{pool[0]}{k}")
        return f"{pool[0]}{k}"

    def define(self, kind: str, block: Block, name: str | None = None, ref: str = "") -> MatrixSymbol:
        name = name or self._next(_INVERSE_NAMES if kind == "inverse" else _ALIAS_NAMES)
        self.taken.add(name)
        shape = (block.cols, block.rows) if kind == "inverse" else block.shape
        sym = MatrixSymbol(name, *shape)
        self.definitions.append(Definition(name, sym, kind, block, ref))
        return sym


def select_pivots(system: SymbolicSystem) -> tuple[dict[str, str], list[str], list[str]]:
    """Definition 1: a pivot for every dependent variable, at most one per row and column, on a
    block that is square and full rank by assumption. Diagonal pivots (row named like the
    variable, eq. 33) are preferred; the rest is a bipartite matching (augmenting paths).

    Returns ``(pivot_row_of_variable, unmatched_variables, free_rows)``.
    """
    ok = {v: [eq.name for eq in system.equations
              if system.assumptions.admissible(system.block(eq, v))] for v in system.dependent}
    row_of = match_pivots(system.dependent, ok)
    var_of = {r: v for v, r in row_of.items()}
    unmatched = [v for v in system.dependent if v not in row_of]
    free = [eq.name for eq in system.equations if eq.name not in var_of]
    return row_of, unmatched, free


def _row_add(target: dict, source: dict, left: Block) -> None:
    """Third block operation (eq. 42): ``target += left @ source``."""
    for v, b in source.items():
        nb = (target[v] + left @ b) if v in target else left @ b
        if nb.is_zero:
            target.pop(v, None)
        else:
            target[v] = nb


def _row_scale(row: dict, delta: Block) -> None:
    """Second block operation (eq. 41): ``row := delta @ row``."""
    for v in list(row):
        row[v] = delta @ row[v]


def null_pivot_fix(system: SymbolicSystem, rows: dict[str, dict], row_of: dict[str, str],
                   variable: str, free_row: str, log: list[str]) -> bool:
    """Eq. (43): fill ``free_row`` so that its block of ``variable`` becomes an admissible pivot,
    by eliminating the blocks of the already pivoted variables with their pivot rows (in the FGM:
    ``row w -= G row f``, ``-= G Kc row C_h``, ``+= G Kc row C_o``; the block of ``u`` becomes
    ``-G Kc Gt^T``). Works on ``rows`` in place; returns False if it gets stuck."""
    row = rows[free_row]
    names = list(system.variables)
    done: set[str] = set()  # each pivot row is used once: the fix terminates (no tau <-> q cycles)
    while True:
        if variable in row and system.assumptions.admissible(row[variable]):
            log.append(f"null-pivot fix (43): row {free_row} now pivots {variable} on {to_str(row[variable].expr())}")
            return True
        candidates = [x for x in names if x in row and x != variable and x in row_of
                      and x not in system.inputs and x not in done]
        if not candidates:
            return False
        x = candidates[0]
        done.add(x)
        p = rows[row_of[x]]
        inv = system.assumptions.monomial_inverse(p[x])
        if inv is None:
            return False
        lam = -(row[x] @ inv)
        _row_add(row, p, lam)
        log.append(f"null-pivot fix (43): row {free_row} += ({to_str(lam.expr())}) * row {row_of[x]}  [removes {x}]")


def _substitute_alias(b: Block, d: Definition) -> Block:
    """Replace ``k * d.block`` inside ``b`` by ``k * d.symbol`` (exact sub-sum match)."""
    w0, k0 = next(iter(d.block.terms.items()))
    if w0 not in b.terms:
        return b
    k = b.terms[w0] / k0
    if not all(b.terms.get(w) == k * kw for w, kw in d.block.terms.items()):
        return b
    terms = {w: v for w, v in b.terms.items() if w not in d.block.terms}
    terms[(d.symbol,)] = terms.get((d.symbol,), Fraction(0)) + k
    return Block(b.rows, b.cols, terms)


def eliminate(system: SymbolicSystem, rows: dict[str, dict], row_of: dict[str, str],
              namer: _Namer, log: list[str]) -> None:
    """Algorithm 1 on the pivot rows, in the order of the equations: scale the pivot row by
    ``Delta = P_hh^{-1}`` (eq. 41), then clear the pivot column in every other row with
    ``Lambda = -P_kh`` (eq. 42). A pivot that is a sum (Schur complement) is invertible by the rank
    assumption of §3; its inverse is named (H, L, ...), and so is every compound block of its row
    (T, ...), as in eq. (130)."""
    var_of = {r: v for v, r in row_of.items()}
    for eq in system.equations:
        h = eq.name
        v = var_of[h]
        row = rows[h]
        P = row.get(v)
        if P is None or P.is_zero:
            raise SingularPivotError(f"GEROME-B: the pivot of {v} in row {h} {eq.ref} became zero during elimination")
        delta = system.assumptions.monomial_inverse(P)
        if delta is None:
            if P.is_monomial:
                w, k = P.monomial()
                delta = Block(P.cols, P.rows, {(Inverse(block_to_expr(Block(P.rows, P.cols, {w: 1}), False)),): 1 / k})
            else:
                sym = namer.define("inverse", P)
                system.assumptions.atoms.add(sym.name)
                log.append(f"pivot {v} in row {h}: {sym.name} = ({to_str(P.expr())})**(-1)  (assumed invertible)")
                for x in list(row):
                    if x != v and len(row[x].terms) > 1:
                        b = row[x]
                        sign = -1 if next(iter(b.terms.values())) < 0 else 1
                        alias = namer.define("alias", b.scale(sign))
                        row[x] = Block.atom(alias, sign)
                        log.append(f"  name {alias.name} = {to_str(b.scale(sign).expr())}")
                delta = Block.atom(sym)
        _row_scale(row, delta)
        row[v] = Block.identity(system.variables[v])
        for other in system.equations:
            k = other.name
            if k != h and v in rows[k]:
                _row_add(rows[k], row, -rows[k][v])


def gerome_b_symbolic(system: SymbolicSystem, namer: _Namer | None = None,
                      log: list[str] | None = None) -> dict[str, dict[str, Block]]:
    """GEROME-B on a symbolic block system: pivots (Definition 1), null-pivot fix (eq. 43),
    Algorithm 1. Returns ``coef[var][input]`` with ``d var + sum coef d input = 0`` (eq. 44).

    Raises :class:`SingularPivotError` when a dependent variable has no admissible pivot and no
    free row can be filled to give one.
    """
    return _gerome_b(system, namer, log)[0]


def _gerome_b(system: SymbolicSystem, namer: _Namer | None = None,
              log: list[str] | None = None) -> tuple[dict[str, dict[str, Block]], dict[str, str]]:
    """:func:`gerome_b_symbolic`, also returning the pivot row of every variable."""
    namer = namer or _Namer(system.variables)
    log = [] if log is None else log
    rows = {eq.name: dict(eq.blocks) for eq in system.equations}
    row_of, unmatched, free = select_pivots(system)
    for v in unmatched:
        for r in list(free):
            trial = {k: dict(b) for k, b in rows.items()}
            steps: list[str] = []
            if null_pivot_fix(system, trial, row_of, v, r, steps):
                rows, row_of[v] = trial, r
                free.remove(r)
                log.extend(steps)
                break
        else:
            raise SingularPivotError(
                f"GEROME-B: no admissible pivot (square, full rank, Definition 1) for variable {v!r}"
                + (f"; rows {', '.join(free)} cannot be filled to give one (eq. 43)" if free else ""))
    log.append("pivots: " + ", ".join(f"{v}<-row {row_of[v]}" for v in system.dependent))
    eliminate(system, rows, row_of, namer, log)
    coef = {}
    for v in system.dependent:
        row = rows[row_of[v]]
        stray = [x for x in row if x != v and x not in system.inputs]
        if stray:
            raise SingularPivotError(f"GEROME-B: row {row_of[v]} still couples {v} with {stray}")
        coef[v] = {i: row.get(i, Block.zero(system.variables[v], system.variables[i])) for i in system.inputs}
    return coef, row_of


def _is_plain(b: Block) -> bool:
    """A signed single block symbol or its transpose (not worth a name)."""
    if not b.is_monomial:
        return False
    w, _ = b.monomial()
    return len(w) == 1 and (isinstance(w[0], MatrixSymbol) and w[0].name in _SHAPES
                            or isinstance(w[0], Transpose) and getattr(w[0].arg, "name", None) in _SHAPES)


def reduce_subsystem(system: SymbolicSystem, equations: Sequence[str], dependent: Sequence[str],
                     namer: _Namer, log: list[str], tag: str = "f", refs: tuple[str, str] = ("", "")) -> SymbolicSystem:
    """Replace some rows by their own canonical form with named blocks (the route of (129)):
    GEROME-B on the sub-system of ``equations`` with unknowns ``dependent`` (the other variables in
    those rows are its inputs); each non-trivial block gets the name ``W{tag}_v`` (first input) or
    ``R{tag}_v`` (second), e.g. ``Wf_tau`` = W_tau^f of (123)."""
    eqs = [e for e in system.equations if e.name in equations]
    present = [v for v in system.variables if any(v in e.blocks for e in eqs)]
    others = [v for v in present if v not in dependent]
    sub_inputs = tuple(sorted(others, key=lambda v: (v not in system.inputs, others.index(v))))
    sub = SymbolicSystem({v: system.variables[v] for v in present}, eqs, sub_inputs, "sub", system.assumptions)
    log.append(f"reduce rows {', '.join(equations)} first (fully actuated part, eqs. 121-124):")
    coef, row_of = _gerome_b(sub, namer, log)
    new_rows = {}
    for v in dependent:
        blocks = {v: Block.identity(system.variables[v])}
        for j, i in enumerate(sub_inputs):
            b = coef[v][i]
            if b.is_zero:
                continue
            if _is_plain(b):  # e.g. R_{C^h}^f = -J stays inline
                blocks[i] = b
            else:
                kind = "W" if j == 0 else "R" if j == 1 else ""
                name = f"{kind}{tag}_{v}" if kind else f"{tag}_{v}_{i}"
                blocks[i] = Block.atom(namer.define("alias", b, name, refs[min(j, 1)]))
        new_rows[v] = blocks
    var_of = {r: v for v, r in row_of.items()}
    out = []
    for e in system.equations:  # keep the row order: the reduced row of u stays in place of (8)
        if e.name in equations:
            out.append(SymbolicEquation(e.name, new_rows[var_of[e.name]], e.ref))
        else:
            out.append(e)
    return SymbolicSystem(system.variables, out, system.inputs, system.model, system.assumptions)


# ------------------------------------------------------------------------------------------------
# results
# ------------------------------------------------------------------------------------------------
_PAPER_REFS = {"rigid": ("(123)", "(124)"), "elastic": ("(127)", "(128)"), "soft_synergy": ("(131)", "(132)"),
               "eigengrasp": ("(121)+(62)", "(121)+(62)")}


@dataclass
class SymbolicCanonicalForm:
    """Symbolic canonical form (eq. 44): ``coef[var][input]`` blocks, the named definitions they
    use (in dependency order), and a log of the block operations."""

    system: SymbolicSystem
    coef: dict
    definitions: list
    log: list

    @property
    def inputs(self) -> tuple[str, ...]:
        return self.system.inputs

    @property
    def dependent(self) -> tuple[str, ...]:
        return self.system.dependent

    def W(self, var: str) -> MatrixExpr:
        """Coefficient of the first input (``w`` for the paper's models), factored, with names."""
        return self.coef[var][self.inputs[0]].expr()

    def R(self, var: str) -> MatrixExpr:
        """Coefficient of the second input (q, q_r, sigma_r or sigma)."""
        return self.coef[var][self.inputs[1]].expr()

    def raw(self, e: MatrixExpr) -> MatrixExpr:
        """``e`` with every named definition replaced by its value (only block symbols left)."""
        subs = {}
        for d in self.definitions:
            subs[d.symbol] = d.expr().xreplace(subs)
        return e.xreplace(subs)

    def refs(self) -> tuple[str, str]:
        return _PAPER_REFS.get(self.system.model, ("", ""))

    def to_dict(self) -> dict:
        """JSON-ready: ``definitions`` (raw block symbols only, readable by parse_expr),
        ``nested_definitions`` (in terms of earlier names), ``W``/``R`` (may use the names)."""
        out = {"model": self.system.model, "inputs": list(self.inputs),
               "convention": f"d nu + W_nu d {self.inputs[0]} + R_nu d {self.inputs[1] if len(self.inputs) > 1 else ''} = 0",
               "definitions": {d.name: to_str(self.raw(d.expr())) for d in self.definitions},
               "nested_definitions": {d.name: to_str(d.expr()) for d in self.definitions},
               "shapes": {d.name: [str(x) for x in d.symbol.shape] for d in self.definitions},
               "W": {v: to_str(self.W(v)) for v in self.dependent}}
        if len(self.inputs) > 1:
            out["R"] = {v: to_str(self.R(v)) for v in self.dependent}
        return out


def canonical_formulas(model: str | SymbolicSystem = "soft_synergy", staged: bool = True) -> SymbolicCanonicalForm:
    """GEROME-B on a paper model (name) or on a :class:`SymbolicSystem`.

    ``staged`` (paper models other than ``rigid``): reduce the fully actuated rows first and name
    their blocks ``Wf_*``/``Rf_*`` (eqs. 122-124, 129), then run GEROME-B on (129) - this gives
    the forms (127)-(128), (130)-(132).
    """
    system = symbolic_fgm(model) if isinstance(model, str) else model
    namer, log = _Namer(system.variables), []
    work = system
    fa_rows, fa_dep = FULLY_ACTUATED_ROWS, FULLY_ACTUATED
    if (staged and system.model in ("elastic", "soft_synergy", "eigengrasp")
            and tuple(system.inputs) == MODELS[system.model]):
        work = reduce_subsystem(system, fa_rows, fa_dep, namer, log, "f", ("(123)", "(124)"))
    coef = gerome_b_symbolic(work, namer, log)
    for d in namer.definitions:  # name the compound coefficients (T) wherever they occur
        if d.kind == "alias" and len(d.block.terms) > 1:
            for v in coef:
                for i in coef[v]:
                    coef[v][i] = _substitute_alias(coef[v][i], d)
    return SymbolicCanonicalForm(system, coef, namer.definitions, log)


