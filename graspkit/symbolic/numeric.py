"""Numeric evaluation of symbolic formulas, and their comparison with the numeric canonical form.

:func:`evaluate` substitutes matrices (a :class:`~graspkit.core.linearization.Linearization` or a
mapping) into the formulas of :func:`graspkit.symbolic.gerome.canonical_formulas`;
:func:`numeric_coefficients` gives the numeric ``coef[var][input]`` of eq. (46) and
:func:`compare_numeric` their relative differences.
"""

from __future__ import annotations

import json
from typing import Mapping

import numpy as np
import sympy as sp
from sympy import Identity, Inverse, MatAdd, MatMul, MatrixSymbol, Transpose, ZeroMatrix
from sympy.matrices.expressions.matexpr import MatrixExpr

from .blocks import _SHAPES, SIZE_SYMBOLS, c, nq, ns, nw, parse_formula
from .gerome import SymbolicCanonicalForm

__all__ = ["evaluate", "compare_numeric", "numeric_coefficients"]

# ------------------------------------------------------------------------------------------------
# numbers
# ------------------------------------------------------------------------------------------------
def _matrices(m) -> dict[str, np.ndarray]:
    if isinstance(m, Mapping):
        return {k: np.asarray(v, dtype=float) for k, v in m.items() if v is not None}
    return {k: np.asarray(getattr(m, k), dtype=float) for k in _SHAPES if getattr(m, k, None) is not None}


def _sizes(mats: Mapping[str, np.ndarray]) -> dict:
    out = {}
    if "G" in mats:
        out[nw], out[c] = mats["G"].shape
    if "J" in mats:
        out[c], out[nq] = mats["J"].shape
    if "S" in mats:
        out[nq], out[ns] = mats["S"].shape
    elif "Ks" in mats:
        out[ns] = mats["Ks"].shape[0]
    return out


def _eval(e, env: Mapping[str, np.ndarray], sizes: dict) -> np.ndarray:
    """Evaluate ``e`` with numpy, first binding the size symbols of its matrices to numbers."""
    for a in e.atoms(MatrixSymbol):
        if a.name in env:
            for dim, n in zip(a.shape, np.shape(env[a.name])):
                if isinstance(dim, sp.Symbol):
                    sizes.setdefault(dim, n)
    return _num(e, env, sizes)


def _num(e, env: Mapping[str, np.ndarray], sizes: Mapping) -> np.ndarray:
    """Evaluate a sympy matrix expression with numpy."""
    dim = lambda x: int(sp.sympify(x).xreplace(sizes))  # noqa: E731
    if isinstance(e, MatrixSymbol):
        if e.name not in env:
            raise KeyError(f"no numeric value for matrix {e.name!r}")
        return env[e.name]
    if isinstance(e, Identity):
        return np.eye(dim(e.shape[0]))
    if isinstance(e, ZeroMatrix):
        return np.zeros((dim(e.shape[0]), dim(e.shape[1])))
    if isinstance(e, MatAdd):
        return sum(_num(a, env, sizes) for a in e.args)
    if isinstance(e, MatMul):
        k, out = 1.0, None
        for a in e.args:
            if isinstance(a, MatrixExpr):
                x = _num(a, env, sizes)
                out = x if out is None else out @ x
            else:
                k *= float(a)
        return k * out
    if isinstance(e, Transpose):
        return _num(e.arg, env, sizes).T
    if isinstance(e, Inverse):
        return np.linalg.inv(_num(e.arg, env, sizes))
    if isinstance(e, sp.MatPow):
        return np.linalg.matrix_power(_num(e.base, env, sizes), int(e.exp))
    raise TypeError(f"cannot evaluate {e!r}")


def evaluate(formulas, matrices) -> dict:
    """Substitute numbers: ``formulas`` is a :class:`SymbolicCanonicalForm`, its ``to_dict()``
    or that JSON text; ``matrices`` a dict name -> array or a Linearization (attributes G, Gt, J,
    Q, U, Kc, Kq, S, Ks, Sigma). Returns ``{"definitions": {...}, "W": {var: array}, "R": {...},
    "coef": {var: {input: array}}}``."""
    env = _matrices(matrices)
    sizes = _sizes(env)
    out = {"definitions": {}, "W": {}, "R": {}, "coef": {}}
    if isinstance(formulas, SymbolicCanonicalForm):
        for d in formulas.definitions:
            env[d.name] = out["definitions"][d.name] = _eval(d.expr(), env, sizes)
        for v, row in formulas.coef.items():
            out["coef"][v] = {i: _eval(b.expr(), env, sizes) for i, b in row.items()}
        inputs = formulas.inputs
    else:
        data = json.loads(formulas) if isinstance(formulas, str) else formulas
        shapes = {n: tuple(sp.sympify(x, locals=SIZE_SYMBOLS) for x in s) for n, s in data.get("shapes", {}).items()}
        for name, text in data.get("definitions", {}).items():
            env[name] = out["definitions"][name] = _eval(parse_formula(text), env, sizes)
        inputs = tuple(data["inputs"])
        for key, inp in (("W", inputs[0]), ("R", inputs[1] if len(inputs) > 1 else None)):
            for v, text in data.get(key, {}).items():
                out["coef"].setdefault(v, {})[inp] = _eval(parse_formula(text, shapes), env, sizes)
    for v, row in out["coef"].items():
        out["W"][v] = row[inputs[0]]
        if len(inputs) > 1:
            out["R"][v] = row[inputs[1]]
    return out


def numeric_coefficients(system, method: str = "lu") -> dict[str, dict[str, np.ndarray]]:
    """Numeric canonical form ``coef[var][input]`` of a numeric :class:`graspkit.core.fgm.BlockSystem`
    (eq. 46) from :func:`graspkit.core.solve.canonical_form`; the default ``"lu"`` (``A_d^{-1} A_i``) is
    independent of the closed forms the symbolic derivation reproduces."""
    from ..core.solve import canonical_form

    cf = canonical_form(system, method)
    return {v: {i: np.asarray(cf.coef[v][i]) for i in system.inputs} for v in system.dependent}


def compare_numeric(formulas, system) -> dict[tuple[str, str], float]:
    """Relative error ``|symbolic - numeric| / |numeric|`` of every block, the symbolic formulas
    evaluated with ``system.lin`` against :func:`numeric_coefficients` of the numeric system.
    Blocks that are zero numerically (norm below 1e-9 of the largest) are compared to the
    largest block instead."""
    sym = evaluate(formulas, system.lin)["coef"]
    num = numeric_coefficients(system)
    scale = max(np.linalg.norm(b) for row in num.values() for b in row.values())
    out = {}
    for v, row in num.items():
        for i, b in row.items():
            nb = np.linalg.norm(b)
            den = nb if nb > 1e-9 * scale else scale
            out[(v, i)] = float(np.linalg.norm(sym[v][i] - b) / den)
    return out


