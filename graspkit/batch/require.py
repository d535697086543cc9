"""The ``--require`` expression language of ``graspkit batch``: column names, numbers, comparisons,
``and`` / ``or`` / ``not``; parsed with :mod:`ast` (no ``eval``) and evaluated on column arrays.
"""

from __future__ import annotations

import ast
from typing import Iterable, Mapping

import numpy as np

from ..exceptions import UnknownName
from .candidates import _err
from .fast import REQUIRE_NAMES

__all__ = ["parse_require"]

# ================================================================================================
# --require expressions (safe: parsed with ast, evaluated on column arrays)
# ================================================================================================

_CMP = {ast.Eq: np.equal, ast.NotEq: np.not_equal, ast.Lt: np.less, ast.LtE: np.less_equal,
        ast.Gt: np.greater, ast.GtE: np.greater_equal}


class Requirement:
    """A parsed ``--require`` expression: column names, numbers, comparisons, ``and``/``or``/``not``."""

    def __init__(self, text: str, names: Iterable[str] = REQUIRE_NAMES):
        from ..io.limits import check_limit
        from ..io.sanitize import short

        self.text = text
        self.allowed = tuple(names)
        check_limit("require_chars", len(text), field="--require")
        shown = self._shown = short(text, 60)
        try:
            tree = ast.parse(text.strip(), mode="eval")
        except SyntaxError as e:
            raise _err(f"--require {shown}: not a complete expression ({e.msg}); write comparisons such as "
                       "'pure_squeeze>=1 and kinematic==0'", None) from None
        except (RecursionError, MemoryError):
            raise _err(f"--require {shown}: nested too deeply", None, "--require") from None
        depth, stack = 0, [(tree.body, 1)]
        while stack:                                  # nesting depth, without recursion
            node, d = stack.pop()
            depth = max(depth, d)
            stack.extend((c, d + 1) for c in ast.iter_child_nodes(node))
        check_limit("require_depth", depth, field="--require")
        self._check(tree.body)
        self.tree = tree.body

    def _bad(self, node, what):
        raise _err(f"--require {self._shown}: {what} is not allowed (only column names, numbers, comparisons "
                   f"==, !=, <, <=, >, >=, and, or, not, parentheses)", None)

    def _check(self, node):
        if isinstance(node, ast.BoolOp):
            for v in node.values:
                self._check(v)
        elif isinstance(node, ast.UnaryOp):
            if not isinstance(node.op, (ast.Not, ast.USub, ast.UAdd)):
                self._bad(node, type(node.op).__name__)
            self._check(node.operand)
        elif isinstance(node, ast.Compare):
            for op in node.ops:
                if type(op) not in _CMP:
                    self._bad(node, f"operator {type(op).__name__}")
            self._check(node.left)
            for c in node.comparators:
                self._check(c)
        elif isinstance(node, ast.Name):
            if node.id not in self.allowed:
                raise _err(f"--require {self._shown}: "
                           + UnknownName("column", node.id, self.allowed, n=1, note=f"columns: {', '.join(self.allowed)}").message,
                           None)
        elif isinstance(node, ast.Constant):
            if isinstance(node.value, bool) or not isinstance(node.value, (int, float)):
                self._bad(node, f"constant {node.value!r}")
        else:
            self._bad(node, type(node).__name__)

    def __call__(self, cols: Mapping[str, np.ndarray]) -> np.ndarray:
        n = len(next(iter(cols.values())))
        out = self._eval(self.tree, cols)
        return np.broadcast_to(np.asarray(out, dtype=bool), (n,)).copy()

    def _eval(self, node, cols):
        if isinstance(node, ast.BoolOp):
            vals = [np.asarray(self._eval(v, cols), dtype=bool) for v in node.values]
            f = np.logical_and if isinstance(node.op, ast.And) else np.logical_or
            return f.reduce(vals)
        if isinstance(node, ast.UnaryOp):
            v = self._eval(node.operand, cols)
            if isinstance(node.op, ast.Not):
                return np.logical_not(np.asarray(v, dtype=bool))
            return -np.asarray(v) if isinstance(node.op, ast.USub) else np.asarray(v)
        if isinstance(node, ast.Compare):
            left = self._eval(node.left, cols)
            res = True
            for op, c in zip(node.ops, node.comparators):
                right = self._eval(c, cols)
                res = np.logical_and(res, _CMP[type(op)](left, right))
                left = right
            return res
        if isinstance(node, ast.Name):
            return np.asarray(cols[node.id])
        return node.value                                       # checked numeric constant


def parse_require(text: str | None) -> Requirement | None:
    """Parse (and check) a ``--require`` expression; ``None`` for no requirement."""
    if text is None or not str(text).strip():
        return None
    return Requirement(str(text))


