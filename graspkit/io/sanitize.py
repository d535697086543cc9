"""Text from users (names in configs and candidate files, paths, URDF names) made inert where it is
shown: Markdown (:func:`markdown`, :func:`markdown_code`), CSV cells (:func:`csv_cell`) and
terminals (:func:`terminal`, :func:`one_line`).

* Markdown: HTML (``& < >``), table separators ``|``, backticks, link brackets and backslashes are
  escaped; newlines become spaces (a name cannot start a new block).
* CSV: a cell starting with ``= + - @``, a tab or a carriage return is read as a formula by
  spreadsheets (``=HYPERLINK(...)``, ``+cmd``, ``@SUM``): such a text cell gets a leading ``'``
  (the OWASP recommendation). Numeric columns are never touched.
* Terminal: C0/C1 control characters (escape sequences, carriage returns, backspaces, bells) and
  Unicode bidirectional overrides are removed; newlines and tabs are kept by :func:`terminal`,
  turned into spaces by :func:`one_line`.
"""

from __future__ import annotations

import re

from ..exceptions import cut_quoted

__all__ = ["terminal", "one_line", "markdown", "markdown_code", "csv_cell", "short", "cut_quoted"]

# C0 controls except \t \n, DEL, C1 controls, bidi embedding/override/isolate marks (compiled on
# first use by re's cache: printable ASCII, the common case, never needs it)
_CONTROL = "[\x00-\x08\x0b-\x1f\x7f-\x9f\u202a-\u202e\u2066-\u2069]"
_MD_SPECIAL = re.compile(r"([\\`|\[\]<>&*_#])")
_MD_ENTITY = {"<": "&lt;", ">": "&gt;", "&": "&amp;"}
_FORMULA_START = ("=", "+", "-", "@", "\t", "\r")


def _plain(s: str) -> bool:
    """Printable ASCII only (no character of ``_CONTROL``): nothing to remove."""
    return s.isascii() and s.isprintable()


def terminal(text: str) -> str:
    """``text`` without control characters (escape sequences, ``\\r``, ``\\b``, bidi overrides);
    newlines and tabs kept."""
    s = str(text)
    return s if _plain(s) else re.sub(_CONTROL, "", s)


def one_line(text: str) -> str:
    """``text`` on one line: control characters removed, every run of whitespace one space."""
    s = str(text)
    return " ".join((s if _plain(s) else re.sub(_CONTROL, " ", s)).split())


def short(value, n: int = 60) -> str:
    """``repr(value)`` cut to ``n`` characters (``...`` marks the cut): values echoed in messages."""
    try:
        r = repr(value)
    except Exception:  # noqa: BLE001 (a hostile __repr__ cannot break a message)
        r = f"<{type(value).__name__}>"
    r = one_line(r)
    if len(r) <= n:
        return r
    return r[: n - 4] + "..." + r[0] if r[0] in "'\"" else r[: n - 3] + "..."   # a cut string stays quoted


def markdown(text) -> str:
    """``text`` as literal Markdown inline text (escaped; one line)."""
    s = one_line(text)
    return _MD_SPECIAL.sub(lambda m: _MD_ENTITY.get(m.group(1), "\\" + m.group(1)), s)


def markdown_code(text) -> str:
    """``text`` as a Markdown code span: fenced by more backticks than it contains, ``|`` escaped
    (GFM tables split cells on it even inside code); one line."""
    s = one_line(text).replace("|", "\\|")
    run = max((len(m) for m in re.findall(r"`+", s)), default=0)
    fence = "`" * (run + 1)
    pad = " " if s.startswith("`") or s.endswith("`") or not s.strip() else ""
    return f"{fence}{pad}{s}{pad}{fence}"


def csv_cell(text) -> str:
    """A text cell that spreadsheets do not evaluate: a leading ``'`` before ``= + - @ \\t \\r``;
    control characters other than tab and newline are removed (a lone ``\\r`` would end the row for
    some readers, and Python's csv module does not quote it)."""
    s = str(text)
    if s.startswith(_FORMULA_START):
        s = "'" + s
    return terminal(s)
