"""Symbolic GEROME-B: the canonical form of the FGM with matrix-valued blocks (§3.2-3.3, App. D).

This module holds the block algebra (:class:`Block`), the printers (text, LaTeX), the assumptions
and :func:`symbolic_fgm`; the elimination (:func:`~graspkit.symbolic.gerome.select_pivots`,
``null_pivot_fix``, ``eliminate``, ``canonical_formulas``) is in :mod:`graspkit.symbolic.gerome`, the
numeric checks in :mod:`graspkit.symbolic.numeric`. Overview of the method:

The numeric canonical form (eq. 46) is ``A_d^{-1} A_i``; this module derives the same blocks as
*formulas* in the named matrices of the grasp (``G``, ``Gt``, ``J``, ``Kc``, ``Kq``, ``Ks``, ``Q``,
``U``, ``S``, ``Sigma``), by the paper's block Gauss-Jordan elimination:

* the three block operations of eqs. (40)-(42) (exchange, pre-multiply a row by a full rank
  ``Delta``, add ``Lambda`` times a row to another one) acting on rows whose blocks are
  non-commutative polynomials in those matrices (:class:`Block`);
* pivots chosen by Definition 1 (square, full rank by assumption, the only pivot in its row and
  column, not multiplying an input) - :func:`select_pivots`;
* the null-pivot fix of eq. (43) for a dependent variable that has no admissible pivot (``u`` in
  the FGM: the row of (8) has a zero there) - :func:`null_pivot_fix`;
* Algorithm 1 - :func:`eliminate`.

Readability: the blocks of the fully actuated canonical form (122)-(124) are named ``Wf_nu`` /
``Rf_nu`` when an elastic or synergistic model is reduced (the paper's route through (129)); the
inverse of every pivot that is a sum (a Schur complement, invertible by the rank assumption of §3)
gets a name (``H``, ``L``: eq. 130), and so does a compound coefficient of such a pivot row
(``T``: eq. 130). With these names the results print as (127), (128), (131), (132).

Sign convention (eq. 44): ``d nu + W_nu d w + R_nu d input = 0``; ``W`` is the coefficient of the
first input, ``R`` of the second.

Errata found by the derivation (tests/test_symbolic.py checks both numerically): (131)
``W_u^s = W_u^f + R_u^f H (W_tau^f + K_q S L T)`` (the paper prints ``-``), and
``W_eta^s = S^T W_tau^f - Sigma L T + S^T R_tau^f H (W_tau^f + K_q S L T)`` (the paper prints
``+ Sigma L T``; the two agree only for ``Sigma = 0``, the Linearization default).

Blocks are kept as dictionaries ``word -> rational coefficient`` (a word is a tuple of atomic
matrices), so sums cancel exactly and nothing calls ``sympy.simplify``; sympy expressions are
built only for printing, and every model reduces in milliseconds.

Full-rank assumption (Definition 1): an atom is invertible when it is an identity, a stiffness
(``Kc``, ``Kq``, ``Ks``), a name introduced for an inverse, or the inverse of anything; a product
is invertible when it splits into invertible atoms and "assumed invertible" products (default
``G Kc Gt^T``, the object-level stiffness of (121)); a zero or non-square block never is.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from fractions import Fraction
from typing import Iterable, Mapping, Sequence

import sympy as sp
from sympy import Identity, Inverse, MatAdd, MatMul, MatrixSymbol, Transpose, ZeroMatrix
from sympy.matrices.expressions.matexpr import MatrixExpr
from sympy.printing.latex import LatexPrinter
from sympy.printing.str import StrPrinter

from ..exceptions import ArgumentError, BlockShapeError, UnknownName
from ..core.fgm import MODEL_VARIABLES, MODELS, model_equations

__all__ = ["SIZE_SYMBOLS", "block_symbols", "symbol_table", "Block", "SymbolicSystem", "symbolic_fgm",
           "to_str", "to_latex", "parse_formula"]

# ------------------------------------------------------------------------------------------------
# symbols
# ------------------------------------------------------------------------------------------------
c, nq, nw, ns = sp.symbols("c nq nw ns", integer=True, positive=True)
#: The size symbols: #f = c, #q = #tau = nq, #w = #u = nw, #sigma = ns.
SIZE_SYMBOLS: dict[str, sp.Symbol] = {"c": c, "nq": nq, "nw": nw, "ns": ns}

_SHAPES = {"G": (nw, c), "Gt": (nw, c), "J": (c, nq), "Kc": (c, c), "Kq": (nq, nq), "Ks": (ns, ns),
           "Q": (nq, nq), "U": (nq, nw), "S": (nq, ns), "Sigma": (ns, ns)}
#: Symmetric (stiffness) matrices: ``K^T = K``; they are also invertible (SPD).
STIFFNESS = ("Kc", "Kq", "Ks")
#: Variable sizes of the FGM (eq. 33, Table 1).
VARIABLE_SIZES = {"f": c, "tau": nq, "eta": ns, "u": nw, "C_h": c, "C_o": c, "q": nq, "q_r": nq,
                  "sigma": ns, "w": nw, "sigma_r": ns}


def block_symbols() -> dict[str, MatrixSymbol]:
    """The grasp matrices as sympy ``MatrixSymbol`` s with symbolic sizes (Linearization names)."""
    return {name: MatrixSymbol(name, *shape) for name, shape in _SHAPES.items()}


def symbol_table(extra: Mapping[str, tuple] | None = None) -> dict[str, object]:
    """``local_dict`` for :func:`sympy.parse_expr`: block symbols, size symbols, and ``extra``
    names (``name -> shape``), e.g. the definitions ``H``, ``L``, ``T`` of a report."""
    table: dict[str, object] = dict(SIZE_SYMBOLS)
    table.update(block_symbols())
    table.update({"Identity": Identity, "ZeroMatrix": ZeroMatrix})
    for name, shape in (extra or {}).items():
        table[name] = MatrixSymbol(name, *shape)
    return table


def parse_formula(text: str, extra: Mapping[str, tuple] | None = None) -> MatrixExpr:
    """Read back a formula string of :func:`to_str` / the JSON report."""
    return sp.parse_expr(text, local_dict=symbol_table(extra))


# ------------------------------------------------------------------------------------------------
# blocks: non-commutative polynomials in atomic matrices
# ------------------------------------------------------------------------------------------------
def _eqdim(a, b) -> bool:
    """Structural equality of two sizes (ints or symbols)."""
    return sp.sympify(a) == sp.sympify(b)


class Block:
    """A matrix block ``sum_k coeff_k * (a_k1 a_k2 ...)``: a dict ``word -> Fraction``.

    A word is a tuple of atoms (``MatrixSymbol``, its transpose, an ``Inverse``); the empty word is
    the identity (square blocks only). The zero block has no terms. Operations check shapes.
    """

    __slots__ = ("rows", "cols", "terms")

    def __init__(self, rows, cols, terms: Mapping[tuple, Fraction] | None = None):
        self.rows, self.cols = sp.sympify(rows), sp.sympify(cols)
        self.terms: dict[tuple, Fraction] = {w: Fraction(k) for w, k in (terms or {}).items() if k != 0}

    # constructors -------------------------------------------------------------------------------
    @classmethod
    def identity(cls, n) -> "Block":
        return cls(n, n, {(): Fraction(1)})

    @classmethod
    def zero(cls, rows, cols) -> "Block":
        return cls(rows, cols)

    @classmethod
    def atom(cls, a: MatrixExpr, coeff=1) -> "Block":
        return cls(a.shape[0], a.shape[1], {(a,): Fraction(coeff)})

    # algebra --------------------------------------------------------------------------------------
    def _check_same_shape(self, other: "Block", op: str):
        if not (_eqdim(self.rows, other.rows) and _eqdim(self.cols, other.cols)):
            raise BlockShapeError(f"cannot {op} blocks of shapes {self.shape} and {other.shape}")

    def __add__(self, other: "Block") -> "Block":
        self._check_same_shape(other, "add")
        terms = dict(self.terms)
        for w, k in other.terms.items():
            terms[w] = terms.get(w, Fraction(0)) + k
        return Block(self.rows, self.cols, terms)

    def __neg__(self) -> "Block":
        return self.scale(-1)

    def __sub__(self, other: "Block") -> "Block":
        return self + (-other)

    def scale(self, k) -> "Block":
        return Block(self.rows, self.cols, {w: v * Fraction(k) for w, v in self.terms.items()})

    def __matmul__(self, other: "Block") -> "Block":
        if not _eqdim(self.cols, other.rows):
            raise BlockShapeError(f"cannot multiply blocks of shapes {self.shape} and {other.shape}")
        terms: dict[tuple, Fraction] = {}
        for w1, k1 in self.terms.items():
            for w2, k2 in other.terms.items():
                w = w1 + w2
                terms[w] = terms.get(w, Fraction(0)) + k1 * k2
        return Block(self.rows, other.cols, terms)

    def transpose(self) -> "Block":
        return Block(self.cols, self.rows,
                     {tuple(_atom_T(a) for a in reversed(w)): k for w, k in self.terms.items()})

    # predicates -------------------------------------------------------------------------------------
    @property
    def shape(self):
        return (self.rows, self.cols)

    @property
    def is_zero(self) -> bool:
        return not self.terms

    @property
    def is_square(self) -> bool:
        return _eqdim(self.rows, self.cols)

    @property
    def is_monomial(self) -> bool:
        return len(self.terms) == 1

    def monomial(self) -> tuple[tuple, Fraction]:
        (w, k), = self.terms.items()
        return w, k

    def ratio_to(self, other: "Block") -> Fraction | None:
        """``k`` with ``self == k * other`` (both non-zero), else None."""
        if self.is_zero or other.is_zero or set(self.terms) != set(other.terms):
            return None
        w0 = next(iter(other.terms))
        k = self.terms[w0] / other.terms[w0]
        return k if all(self.terms[w] == k * other.terms[w] for w in other.terms) else None

    def atoms(self) -> set:
        return {a for w in self.terms for a in w}

    def __eq__(self, other) -> bool:
        return isinstance(other, Block) and self.shape == other.shape and self.terms == other.terms

    def __hash__(self):
        return hash((self.shape, frozenset(self.terms.items())))

    def __repr__(self) -> str:
        return f"Block({to_str(self.expr())})"

    def expr(self, factor: bool = True) -> MatrixExpr:
        """This block as a sympy matrix expression (common left/right factors pulled out)."""
        return block_to_expr(self, factor=factor)


def _is_symmetric(a) -> bool:
    return isinstance(a, MatrixSymbol) and a.name in STIFFNESS


def _atom_T(a: MatrixExpr) -> MatrixExpr:
    """Transpose of an atom (stiffnesses are symmetric)."""
    if isinstance(a, Transpose):
        return a.arg
    if isinstance(a, Inverse):
        inner = a.arg
        if isinstance(inner, MatrixSymbol):
            return Inverse(_atom_T(inner))
        return Inverse(block_to_expr(expr_to_block(inner).transpose(), factor=False))
    return a if _is_symmetric(a) else Transpose(a)


def _atom_inv(a: MatrixExpr) -> MatrixExpr:
    return a.arg if isinstance(a, Inverse) else Inverse(a)


def expr_to_block(e) -> Block:
    """Convert a sympy matrix expression (MatrixSymbol, Identity, ZeroMatrix, MatAdd, MatMul,
    scalar multiples, Transpose, Inverse, MatPow) to a :class:`Block`."""
    if isinstance(e, Block):
        return e
    if isinstance(e, ZeroMatrix):
        return Block.zero(*e.shape)
    if isinstance(e, Identity):
        return Block.identity(e.shape[0])
    if isinstance(e, MatrixSymbol):
        return Block.atom(e)
    if isinstance(e, MatAdd):
        parts = [expr_to_block(a) for a in e.args]
        out = parts[0]
        for p in parts[1:]:
            out = out + p
        return out
    if isinstance(e, MatMul):
        scalar, mats = Fraction(1), []
        for a in e.args:
            if isinstance(a, MatrixExpr):
                mats.append(expr_to_block(a))
            else:
                scalar *= Fraction(str(sp.Rational(a)))
        out = mats[0]
        for m in mats[1:]:
            out = out @ m
        return out.scale(scalar)
    if isinstance(e, Transpose):
        return expr_to_block(e.arg).transpose()
    if isinstance(e, (Inverse, sp.MatPow)):
        base, exp = (e.arg, -1) if isinstance(e, Inverse) else (e.base, e.exp)
        b = expr_to_block(base)
        if exp == -1:
            if b.is_monomial:
                w, k = b.monomial()
                if len(w) == 1:
                    return Block(b.cols, b.rows, {(_atom_inv(w[0]),): 1 / k})
                return Block(b.cols, b.rows, {(Inverse(block_to_expr(Block(b.rows, b.cols, {w: 1}), False)),): 1 / k})
            return Block.atom(Inverse(block_to_expr(b, factor=False)))
        if exp.is_Integer and exp > 0:
            out = b
            for _ in range(int(exp) - 1):
                out = out @ b
            return out
    raise BlockShapeError(f"unsupported matrix expression {e!r} ({type(e).__name__})")


# ------------------------------------------------------------------------------------------------
# from blocks to readable sympy expressions
# ------------------------------------------------------------------------------------------------
def _word_expr(word: tuple, coeff: Fraction, n) -> MatrixExpr:
    factors = list(word) if word else [Identity(n)]
    k = sp.Rational(coeff.numerator, coeff.denominator)
    if k == 1:
        return factors[0] if len(factors) == 1 else MatMul(*factors)
    return MatMul(k, *factors)


def _common_prefix(a: tuple, b: tuple) -> int:
    n = 0
    while n < min(len(a), len(b)) and a[n] == b[n]:
        n += 1
    return n


def _common_suffix(a: tuple, b: tuple) -> int:
    n = 0
    while n < min(len(a), len(b)) and a[-1 - n] == b[-1 - n]:
        n += 1
    return n


def _factor_terms(terms: list[tuple[tuple, Fraction]], rows, cols) -> MatrixExpr:
    """Greedy factoring of a sum of words: find the pair of terms sharing the longest common
    prefix + suffix, pull these out of every term that has them, recurse on the middle and on the
    rest. ``Kc Gt^T N G Kc J - Kc J`` -> ``Kc (Gt^T N G Kc - I) J`` (eq. 124)."""
    if len(terms) == 1:
        w, k = terms[0]
        return _word_expr(w, k, rows)
    best = (0, 0, 0)  # score, prefix, suffix
    for i in range(len(terms)):
        for j in range(i + 1, len(terms)):
            a, b = terms[i][0], terms[j][0]
            p = _common_prefix(a, b)
            s = _common_suffix(a[p:], b[p:])
            if p + s > best[0]:
                best = (p + s, p, s)
    score, p, s = best
    if score == 0:
        return _sum_positive_first([_word_expr(w, k, rows) for w, k in terms])
    first = next(t for t in terms
                 if len(t[0]) >= p + s and any(_common_prefix(t[0], u[0]) >= p and u is not t
                                               and _common_suffix(t[0][p:], u[0][p:]) >= s for u in terms))
    pre, suf = first[0][:p], first[0][len(first[0]) - s:]
    group, rest, at = [], [], None
    for idx, (w, k) in enumerate(terms):
        if len(w) >= p + s and w[:p] == pre and w[len(w) - s:] == suf:
            group.append((w[p:len(w) - s], k))
            at = idx if at is None else at
        else:
            rest.append((idx, w, k))
    sign = Fraction(-1) if all(k < 0 for _, k in group) else Fraction(1)
    group = [(w, k * sign) for w, k in group]
    mid_rows = pre[-1].shape[1] if pre else rows
    mid_cols = suf[0].shape[0] if suf else cols
    middle = _factor_terms(group, mid_rows, mid_cols)
    factors = [*pre, middle, *suf]
    grouped = MatMul(*factors) if sign == 1 else MatMul(-1, *factors)
    before = [(w, k) for idx, w, k in rest if idx < at]
    after = [(w, k) for idx, w, k in rest if idx > at]
    parts = ([_factor_terms(before, rows, cols)] if before else []) + [grouped] + \
            ([_factor_terms(after, rows, cols)] if after else [])
    return parts[0] if len(parts) == 1 else _sum_positive_first(parts)


def _sum_positive_first(parts: list) -> MatrixExpr:
    """A sum with its positive terms first (``J^T Kc Gt^T - U``, as the paper writes it)."""
    flat = []
    for p in parts:
        flat.extend(p.args if isinstance(p, MatAdd) else [p])
    flat.sort(key=lambda t: _split_sign(t)[0])
    return MatAdd(*flat)


def block_to_expr(b: Block, factor: bool = True) -> MatrixExpr:
    """A :class:`Block` as a sympy expression (``factor``: pull out common left/right factors)."""
    if b.is_zero:
        return ZeroMatrix(b.rows, b.cols)
    terms = list(b.terms.items())
    if not factor or len(terms) == 1:
        parts = [_word_expr(w, k, b.rows) for w, k in terms]
        return parts[0] if len(parts) == 1 else _sum_positive_first(parts)
    return _factor_terms(terms, b.rows, b.cols)


# ------------------------------------------------------------------------------------------------
# printing
# ------------------------------------------------------------------------------------------------
def _split_sign(e):
    """(negative?, expression without the sign) for a printed term."""
    if isinstance(e, MatMul) and e.args and not isinstance(e.args[0], MatrixExpr) and e.args[0].is_negative:
        k = -e.args[0]
        rest = e.args[1:]
        return True, (MatMul(*rest) if k == 1 and len(rest) > 1 else rest[0] if k == 1 else MatMul(k, *rest))
    return False, e


class _Str(StrPrinter):
    """Plain-text printer readable back by ``sympy.parse_expr``: keeps the order of sums,
    identities as ``Identity(n)``, transposes as ``X.T``, inverses as ``(...)**(-1)``."""

    def _print_MatAdd(self, expr):
        out = []
        for i, t in enumerate(expr.args):
            neg, body = _split_sign(t)
            s = self.parenthesize(body, sp.printing.precedence.PRECEDENCE["Add"]) if isinstance(body, MatAdd) else self._print(body)
            out.append(("- " if neg else "+ ") + s if i else ("-" if neg else "") + s)
        return " ".join(out)

    def _print_Identity(self, expr):
        return f"Identity({self._print(expr.shape[0])})"

    def _print_ZeroMatrix(self, expr):
        return f"ZeroMatrix({self._print(expr.shape[0])}, {self._print(expr.shape[1])})"


#: LaTeX names of the block symbols (paper notation) and of the named sub-expressions.
LATEX_NAMES = {"G": r"{}^{b}G", "Gt": r"{}^{b}\bar{G}_{t}", "J": r"\bar{J}", "Kc": r"K_{c}",
               "Kq": r"K_{q}", "Ks": r"K_{\sigma}", "Q": r"\bar{Q}", "U": r"\bar{U}", "S": r"\bar{S}",
               "Sigma": r"\bar{\Sigma}"}
_LATEX_VAR = {"f": "f", "tau": r"\tau", "eta": r"\eta", "u": "u", "C_h": "C^{h}", "C_o": "C^{o}",
              "q": "q", "q_r": "q_{r}", "sigma": r"\sigma", "w": "w", "sigma_r": r"\sigma_{r}"}


def _latex_name(name: str) -> str:
    if name in LATEX_NAMES:
        return LATEX_NAMES[name]
    for kind in ("W", "R"):  # Wf_tau -> W^{f}_{\tau}
        if name.startswith(kind) and "_" in name:
            tag, var = name[1:].split("_", 1)
            if var in _LATEX_VAR:
                return f"{kind}^{{{tag}}}_{{{_LATEX_VAR[var]}}}"
    return name


class _Latex(LatexPrinter):
    """sympy's LaTeX printer with the paper's symbol names, ``I`` for identities, sums kept in
    order and transposes of symbols written ``X^{T}`` without parentheses."""

    def _print_MatrixSymbol(self, expr):
        return _latex_name(expr.name)

    def _print_Identity(self, expr):
        return "I"

    def _print_ZeroMatrix(self, expr):
        return "0"

    def _print_Transpose(self, expr):
        if isinstance(expr.arg, MatrixSymbol):
            return f"{self._print(expr.arg)}^{{T}}"
        return rf"\left({self._print(expr.arg)}\right)^{{T}}"

    def _print_Inverse(self, expr):
        if isinstance(expr.arg, MatrixSymbol) and "^" not in self._print(expr.arg):
            return f"{self._print(expr.arg)}^{{-1}}"
        return rf"\left({self._print(expr.arg)}\right)^{{-1}}"

    def _print_MatAdd(self, expr):
        out = []
        for i, t in enumerate(expr.args):
            neg, body = _split_sign(t)
            s = self._print(body)
            out.append(("- " if neg else "+ ") + s if i else ("-" if neg else "") + s)
        return " ".join(out)

    def _print_MatMul(self, expr):
        neg, body = _split_sign(expr)
        if neg:
            return "-" + self._print(body)
        parts = []
        for a in body.args if isinstance(body, MatMul) else [body]:
            s = self._print(a)
            parts.append(rf"\left({s}\right)" if isinstance(a, MatAdd) else s)
        return " ".join(parts)


def to_str(e: MatrixExpr) -> str:
    """Plain text of a formula (see :class:`_Str`)."""
    return _Str().doprint(e)


def to_latex(e: MatrixExpr) -> str:
    """LaTeX of a formula with the paper's names (``{}^{b}G``, ``K_{c}``, ``\\bar{J}``, ...)."""
    return _Latex().doprint(e)


# ------------------------------------------------------------------------------------------------
# the full-rank assumption (Definition 1)
# ------------------------------------------------------------------------------------------------
@dataclass
class Assumptions:
    """What GEROME-B may assume invertible (Definition 1's full-rank square blocks).

    Attributes:
        atoms: names of invertible square matrix symbols (stiffnesses, named inverses).
        products: words assumed invertible (default ``G Kc Gt^T``).
        blocks: other blocks (e.g. sums) declared invertible by the user.
    """

    atoms: set = field(default_factory=lambda: set(STIFFNESS))
    products: set = field(default_factory=set)
    blocks: list = field(default_factory=list)

    @classmethod
    def default(cls, extra: Iterable = ()) -> "Assumptions":
        sym = block_symbols()
        out = cls(products={(sym["G"], sym["Kc"], Transpose(sym["Gt"]))})
        for e in extra:
            out.declare(e)
        return out

    def declare(self, e) -> None:
        """Declare a matrix symbol, product or sum invertible."""
        if isinstance(e, str):
            self.atoms.add(e)
            return
        if isinstance(e, MatrixSymbol):
            self.atoms.add(e.name)
            return
        b = expr_to_block(e)
        if b.is_monomial:
            self.products.add(b.monomial()[0])
        else:
            self.blocks.append(b)

    def atom_invertible(self, a) -> bool:
        if not _eqdim(a.shape[0], a.shape[1]):
            return False
        if isinstance(a, Inverse):
            return True
        if isinstance(a, Transpose):
            return self.atom_invertible(a.arg)
        return isinstance(a, MatrixSymbol) and a.name in self.atoms

    def segments(self, word: tuple) -> list[tuple] | None:
        """Split ``word`` into invertible atoms and assumed-invertible products, or None."""
        best: list = [None] * (len(word) + 1)
        best[0] = []
        for end in range(1, len(word) + 1):
            for start in range(end):
                if best[start] is None:
                    continue
                seg = word[start:end]
                if (len(seg) == 1 and self.atom_invertible(seg[0])) or seg in self.products:
                    best[end] = best[start] + [seg]
                    break
        return best[len(word)]

    def admissible(self, b: Block) -> bool:
        """Definition 1: a non-zero square block that is full rank by assumption."""
        if b.is_zero or not b.is_square:
            return False
        if b.is_monomial:
            return self.segments(b.monomial()[0]) is not None
        return any(b.ratio_to(x) is not None for x in self.blocks)

    def monomial_inverse(self, b: Block) -> Block | None:
        """Inverse of an admissible monomial, factor by factor, or None."""
        if not b.is_monomial:
            return None
        w, k = b.monomial()
        segs = self.segments(w)
        if segs is None:
            return None
        inv = []
        for seg in reversed(segs):
            inv.append(_atom_inv(seg[0]) if len(seg) == 1 else Inverse(MatMul(*seg)))
        return Block(b.cols, b.rows, {tuple(inv): 1 / k})


# ------------------------------------------------------------------------------------------------
# symbolic block systems
# ------------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class SymbolicEquation:
    """A block row ``sum_v blocks[v] dv = 0`` (blocks are :class:`Block`)."""

    name: str
    blocks: Mapping[str, Block]
    ref: str = ""


@dataclass
class SymbolicSystem:
    """A block system with symbolic blocks: variables (name -> size), equations, inputs.

    Build one for another actuation with :meth:`from_exprs`; the paper's models with
    :func:`symbolic_fgm` (same equations, row order and names as :func:`graspkit.core.fgm.build_fgm`).
    """

    variables: dict
    equations: list
    inputs: tuple
    model: str = "custom"
    assumptions: Assumptions = field(default_factory=Assumptions.default)

    @classmethod
    def from_exprs(cls, variables: Mapping[str, object] | Sequence[tuple[str, object]],
                   equations: Mapping[str, Mapping[str, object]] | Sequence[tuple[str, Mapping[str, object]]],
                   inputs: Sequence[str], invertible: Iterable = (), refs: Mapping[str, str] | None = None,
                   model: str = "custom") -> "SymbolicSystem":
        """``variables``: name -> size (int or sympy symbol); ``equations``: name -> {variable:
        sympy matrix expression}; ``inputs``: the independent variables; ``invertible``: extra
        symbols / products / sums assumed full rank (stiffnesses Kc, Kq, Ks and ``G Kc Gt^T``
        always are)."""
        var = dict(variables.items() if isinstance(variables, Mapping) else variables)
        eqs = equations.items() if isinstance(equations, Mapping) else equations
        rows = [SymbolicEquation(n, {v: expr_to_block(e) for v, e in blocks.items()}, (refs or {}).get(n, ""))
                for n, blocks in eqs]
        return cls(var, rows, tuple(inputs), model, Assumptions.default(invertible))

    def __post_init__(self):
        for eq in self.equations:
            if not eq.blocks:
                raise BlockShapeError(f"equation {eq.name}: has no blocks")
            r = next(iter(eq.blocks.values())).rows
            for v, b in eq.blocks.items():
                if v not in self.variables:
                    raise BlockShapeError(f"equation {eq.name}: unknown variable {v!r}")
                if not (_eqdim(b.rows, r) and _eqdim(b.cols, self.variables[v])):
                    raise BlockShapeError(
                        f"equation {eq.name}, block of {v}: shape {b.shape}, expected ({r}, {self.variables[v]})")
        for n in self.inputs:
            if n not in self.variables:
                raise UnknownName("input variable", n, self.variables)
        n_rows = sp.Add(*[self.rows_of(eq) for eq in self.equations])
        n_dep = sp.Add(*[self.variables[v] for v in self.dependent])
        if sp.expand(n_rows - n_dep) != 0:
            raise ArgumentError(f"inputs {', '.join(self.inputs)} leave {n_dep} dependent unknowns for {n_rows} equations")

    @staticmethod
    def rows_of(eq: SymbolicEquation):
        return next(iter(eq.blocks.values())).rows

    @property
    def dependent(self) -> tuple[str, ...]:
        return tuple(v for v in self.variables if v not in self.inputs)

    def block(self, eq: SymbolicEquation, v: str) -> Block:
        return eq.blocks.get(v) or Block.zero(self.rows_of(eq), self.variables[v])


def symbolic_fgm(model: str = "soft_synergy", inputs: Sequence[str] | None = None) -> SymbolicSystem:
    """The FGM of a paper model with symbolic blocks - the rows, order and signs of
    :func:`graspkit.core.fgm.build_fgm` (eqs. 33, 121, 125; eigengrasp 121 + 62)."""
    if model not in MODELS:
        raise UnknownName("actuation model", model, MODELS)
    rows = model_equations(model, block_symbols(), lambda v: Identity(VARIABLE_SIZES[v]))
    return SymbolicSystem.from_exprs([(v, VARIABLE_SIZES[v]) for v in MODEL_VARIABLES[model]],
                                     [(n, b) for n, b, _ in rows], MODELS[model] if inputs is None else inputs,
                                     refs={n: r for n, _, r in rows}, model=model)


