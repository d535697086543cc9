"""The one YAML reader of graspkit (configs, candidate files): safe, bounded, YAML 1.2 numbers, fast.

:func:`load_yaml` reads a file in three steps:

1. **Size** (:data:`~graspkit.io.limits.LIMITS` ``yaml_bytes``) before reading it.
2. **Event scan** (libyaml's C parser when available; it is not recursive): the nesting depth
   (``yaml_depth``) and the number of nodes with every alias expanded (``yaml_nodes``) are counted
   from the event stream, with the expanded size of every anchor, *before* any node tree is built:
   a 300-byte alias bomb (9 levels of 9 aliases, 3.9e8 nodes) or a 50,000-level nesting (which
   crashes libyaml's recursive composer) stops here with one line naming the limit.
3. **Compose and construct** with the C composer and the safe constructor (no Python tags), then
   the duplicate-key check on the node graph (each node visited once, so aliases cost nothing).

A *plain* document (mappings, sequences and untagged str / int / float / bool / null scalars; no
anchors, aliases, complex or duplicate keys: every bundled config) is instead built in one pass
over libyaml's events with the same resolution and the same limits (steps 2-3 at once, about 2x
faster); anything else, and every error, goes through the three steps above.

Scalars are resolved as the YAML 1.2 core schema does for numbers: ``2e3`` and ``1e-6`` are
floats (YAML 1.1 reads them as strings), ``010`` is 10, ``0o17`` and ``0x1F`` are octal and hex,
``1_000`` is a string; a YAML 1.1 sexagesimal number such as ``1:30`` (90 in YAML 1.1) is refused
(quote it for a string). Integers of more than 100 digits are refused. Booleans and null are as in
YAML 1.1 (``true/false/yes/no/on/off``, ``null/~``).

Errors are :class:`~graspkit.exceptions.ConfigError` (``file: line L, column C: problem``) or
:class:`~graspkit.exceptions.LimitError`; echoed text is cut to a short prefix.
"""

from __future__ import annotations

import os
import re

import yaml
from yaml import events as _ev
from yaml.constructor import ConstructorError, SafeConstructor
from yaml.resolver import Resolver

from ..exceptions import ConfigError, LimitError
from .limits import LIMITS, check_limit, limit
from .sanitize import one_line, short

__all__ = ["load_yaml", "loads_yaml", "HAVE_LIBYAML"]

HAVE_LIBYAML = bool(getattr(yaml, "__with_libyaml__", False))

_SEXAGESIMAL_TAG = "tag:graspkit:sexagesimal"
_INT_RE = re.compile(r"^(?:[-+]?[0-9]+|0o[0-7]+|0x[0-9a-fA-F]+)$")
_FLOAT_RE = re.compile(r"^(?:[-+]?(?:\.[0-9]+|[0-9]+(?:\.[0-9]*)?)(?:[eE][-+]?[0-9]+)?"
                       r"|[-+]?\.(?:inf|Inf|INF)|\.(?:nan|NaN|NAN))$")
_SEXA_RE = re.compile(r"^[-+]?[0-9][0-9_]*(?::[0-5]?[0-9])+(?:\.[0-9_]*)?$")
_MAX_INT_DIGITS = 100


class _Resolver12(Resolver):
    """YAML 1.1 resolver with YAML 1.2 core numbers and sexagesimal marked for refusal."""

    yaml_implicit_resolvers = {
        k: [(tag, rx) for tag, rx in v if tag not in ("tag:yaml.org,2002:int", "tag:yaml.org,2002:float")]
        for k, v in Resolver.yaml_implicit_resolvers.items()}


_Resolver12.add_implicit_resolver("tag:yaml.org,2002:int", _INT_RE, list("-+0123456789"))
_Resolver12.add_implicit_resolver("tag:yaml.org,2002:float", _FLOAT_RE, list("-+.0123456789"))
_Resolver12.add_implicit_resolver(_SEXAGESIMAL_TAG, _SEXA_RE, list("-+0123456789"))


def _int12(value: str) -> int:
    """A YAML 1.2 core integer (decimal, ``0o`` octal, ``0x`` hex); the caller checks the digits."""
    if value.startswith("0o"):
        return int(value[2:], 8)
    if value.startswith("0x"):
        return int(value[2:], 16)
    return int(value, 10)


def _float12(value: str) -> float:
    """A YAML 1.2 core float (``.inf``, ``-.inf``, ``.nan`` in any of their spellings)."""
    value = value.lower()
    if value.lstrip("+-") == ".inf":
        return float("-inf") if value.startswith("-") else float("inf")
    if value == ".nan":
        return float("nan")
    return float(value)


class _Constructor(SafeConstructor):
    def construct_int12(self, node):
        value = self.construct_scalar(node)
        digits = value.lstrip("+-")
        if len(digits) > _MAX_INT_DIGITS:
            raise ConstructorError(None, None, f"an integer of {len(digits)} digits is out of range", node.start_mark)
        return _int12(value)

    def construct_float12(self, node):
        return _float12(self.construct_scalar(node))

    def construct_sexagesimal(self, node):
        raise ConstructorError(None, None, f"{short(node.value, 30)} is a YAML 1.1 sexagesimal number (base 60); write "
                               "the value in decimal, or quote it for a string", node.start_mark)


_Constructor.add_constructor("tag:yaml.org,2002:int", _Constructor.construct_int12)
_Constructor.add_constructor("tag:yaml.org,2002:float", _Constructor.construct_float12)
_Constructor.add_constructor(_SEXAGESIMAL_TAG, _Constructor.construct_sexagesimal)

if HAVE_LIBYAML:
    from yaml._yaml import CParser as _Parser

    class _Loader(_Parser, _Constructor, _Resolver12):
        def __init__(self, stream):
            _Parser.__init__(self, stream)
            _Constructor.__init__(self)
            _Resolver12.__init__(self)

    class _Scanner(_Parser):
        pass
else:  # pragma: no cover - the pure-Python parser (slower, same rules)
    from yaml.composer import Composer
    from yaml.parser import Parser
    from yaml.reader import Reader
    from yaml.scanner import Scanner

    class _Loader(Reader, Scanner, Parser, Composer, _Constructor, _Resolver12):
        def __init__(self, stream):
            Reader.__init__(self, stream)
            Scanner.__init__(self)
            Parser.__init__(self)
            Composer.__init__(self)
            _Constructor.__init__(self)
            _Resolver12.__init__(self)

    class _Scanner(Reader, Scanner, Parser):
        def __init__(self, stream):
            Reader.__init__(self, stream)
            Scanner.__init__(self)
            Parser.__init__(self)


def _where(mark) -> str | None:
    return None if mark is None else f"line {mark.line + 1}, column {mark.column + 1}"


def _scan(text: str, file) -> None:
    """Depth and alias-expanded size from the event stream (no node tree is built)."""
    max_depth, max_nodes = limit("yaml_depth"), limit("yaml_nodes")
    p = _Scanner(text)
    Scalar, Alias = _ev.ScalarEvent, _ev.AliasEvent
    Start = (_ev.SequenceStartEvent, _ev.MappingStartEvent)
    End = (_ev.SequenceEndEvent, _ev.MappingEndEvent)
    counts, anchors, sizes, total = [0], [None], {}, 0
    try:
        while True:
            ev = p.get_event()
            if ev is None or isinstance(ev, _ev.StreamEndEvent):
                break
            t = type(ev)
            if t is Scalar:
                counts[-1] += 1
                total += 1
                if ev.anchor is not None:
                    sizes[ev.anchor] = 1
            elif t is Alias:
                n = sizes.get(ev.anchor, 1)
                counts[-1] += n
                total += n
            elif t in Start:
                counts.append(1)
                anchors.append(ev.anchor)
                total += 1
                if len(counts) - 1 > max_depth:
                    lim = LIMITS["yaml_depth"]
                    raise LimitError(f"more than {max_depth} {lim.what} (raise it with {lim.env})", file=file,
                                     field=_where(ev.start_mark))
            elif t in End:
                n = counts.pop()
                a = anchors.pop()
                if a is not None:
                    sizes[a] = n
                counts[-1] += n
            else:
                continue
            if total > max_nodes:
                lim = LIMITS["yaml_nodes"]
                raise LimitError(f"more than {max_nodes} {lim.what}; aliases (*name) expand to copies "
                                 f"(raise it with {lim.env})", file=file, field=_where(ev.start_mark))
    finally:
        p.dispose()


def _duplicate_key(node) -> tuple | None:
    """First duplicate mapping key of a composed node graph, each node visited once."""
    stack, seen_nodes = [node], set()
    while stack:
        n = stack.pop()
        if id(n) in seen_nodes:
            continue
        seen_nodes.add(id(n))
        if isinstance(n, yaml.MappingNode):
            keys = set()
            for k, v in n.value:
                if isinstance(k, yaml.ScalarNode):
                    key = (k.tag, k.value)
                    if key in keys:
                        return k.value, k.start_mark
                    keys.add(key)
                stack.append(v)
        elif isinstance(n, yaml.SequenceNode):
            stack.extend(n.value)
    return None


_NOT_PLAIN = object()      # what _plain_document returns for a document it leaves to the full reader
_STR, _INT, _FLOAT = "tag:yaml.org,2002:str", "tag:yaml.org,2002:int", "tag:yaml.org,2002:float"
_BOOL, _NULL = "tag:yaml.org,2002:bool", "tag:yaml.org,2002:null"


def _plain_scalar(value: str, implicit: tuple) -> tuple:
    """``(resolved tag, Python value)`` of an untagged scalar as :class:`_Resolver12` resolves and
    :class:`_Constructor` constructs it, for the tags str, int, float, bool and null; ``(tag,
    _NOT_PLAIN)`` for any other tag (timestamp, merge ``<<``, sexagesimal, ...) or an integer of too
    many digits."""
    tag = _STR
    if implicit[0]:                    # a plain scalar: the implicit resolvers of its first character
        table = _Resolver12.yaml_implicit_resolvers
        for t, rx in table.get(value[:1], []) + table.get(None, []):
            if rx.match(value):
                tag = t
                break
    if tag is _STR:
        return tag, value
    if tag == _INT:
        return tag, (_int12(value) if len(value.lstrip("+-")) <= _MAX_INT_DIGITS else _NOT_PLAIN)
    if tag == _FLOAT:
        return tag, _float12(value)
    if tag == _BOOL:
        return tag, SafeConstructor.bool_values[value.lower()]
    if tag == _NULL:
        return tag, None
    return tag, _NOT_PLAIN


def _plain_document(text: str):
    """The document of ``text`` built in one pass over libyaml's events, when it is plain YAML: one
    document of mappings, sequences and untagged scalars resolving to str, int, float, bool or
    null, without anchors, aliases, complex or duplicate keys, within the depth and node limits.

    Returns :data:`_NOT_PLAIN` for anything else (and on any parser error): :func:`loads_yaml`
    then reads the text with the full reader (event scan, composer, safe constructor, duplicate-key
    check), which gives the same value for a plain document and the errors for the rest. The
    result is the same as the full reader's: keys compared as the duplicate-key check does
    (resolved tag and source text), later equal keys replace earlier ones as in the constructor."""
    max_depth, max_nodes = limit("yaml_depth"), limit("yaml_nodes")
    p = _Scanner(text)
    Scalar, MapStart, MapEnd = _ev.ScalarEvent, _ev.MappingStartEvent, _ev.MappingEndEvent
    SeqStart, SeqEnd = _ev.SequenceStartEvent, _ev.SequenceEndEvent
    # open containers: [container, keys seen (mappings) or None, pending key, key expected]
    stack: list[list] = []
    root, total = _NOT_PLAIN, 0
    try:
        if type(p.get_event()) is not _ev.StreamStartEvent or type(p.get_event()) is not _ev.DocumentStartEvent:
            return _NOT_PLAIN
        while True:
            ev = p.get_event()
            t = type(ev)
            if t is Scalar:
                if ev.anchor is not None or ev.tag is not None:
                    return _NOT_PLAIN
                total += 1
                tag, value = _plain_scalar(ev.value, ev.implicit)
                if value is _NOT_PLAIN:
                    return _NOT_PLAIN
                if stack and stack[-1][3]:                # a mapping key
                    top = stack[-1]
                    key = (tag, ev.value)
                    if key in top[1]:
                        return _NOT_PLAIN                 # the full reader names the duplicate
                    top[1].add(key)
                    top[2], top[3] = value, False
                    continue
            elif t is MapStart or t is SeqStart:
                if ev.anchor is not None or ev.tag is not None or (stack and stack[-1][3]):
                    return _NOT_PLAIN                     # anchored, tagged, or a complex key
                total += 1
                if len(stack) >= max_depth or total > max_nodes:
                    return _NOT_PLAIN
                stack.append([{}, set(), None, True] if t is MapStart else [[], None, None, False])
                continue
            elif t is MapEnd or t is SeqEnd:
                value = stack.pop()[0]
            elif t is _ev.DocumentEndEvent:
                break
            else:                                         # an alias, a second document, ...
                return _NOT_PLAIN
            if total > max_nodes:
                return _NOT_PLAIN
            if not stack:
                root = value
            elif stack[-1][1] is None:
                stack[-1][0].append(value)
            else:
                top = stack[-1]
                top[0][top[2]] = value
                top[3] = True
        if root is _NOT_PLAIN or type(p.get_event()) is not _ev.StreamEndEvent:
            return _NOT_PLAIN
        return root
    except Exception:  # noqa: BLE001 (a syntax or reader error: the full reader reports it)
        return _NOT_PLAIN
    finally:
        p.dispose()


def loads_yaml(text: str, file=None):
    """Parse YAML ``text`` by the rules of this module (``file`` names it in errors): a plain
    document in one pass over libyaml's events (:func:`_plain_document`), anything else (and every
    error) by the full reader (:func:`loads_yaml_full`)."""
    if HAVE_LIBYAML:
        data = _plain_document(text)
        if data is not _NOT_PLAIN:
            return data
    return loads_yaml_full(text, file)


def loads_yaml_full(text: str, file=None):
    """The full reader: event scan for the limits (:func:`_scan`), composer, safe constructor and
    duplicate-key check. Same value as :func:`loads_yaml` for any text; slower on plain documents."""
    f = None if file is None else str(file)
    try:
        _scan(text, f)
        loader = _Loader(text)
        try:
            node = loader.get_single_node()
            dup = None if node is None else _duplicate_key(node)
            if dup is not None:
                key, mark = dup
                raise ConfigError(f"YAML error: duplicate key {short(key, 40)} (a later value would silently replace "
                                  "the first)", file=f, field=_where(mark))
            return None if node is None else loader.construct_document(node)
        finally:
            loader.dispose()
    except yaml.MarkedYAMLError as err:
        mark = err.problem_mark or err.context_mark
        problem = " ".join(str(x) for x in (err.context, err.problem) if x)
        if "could not determine a constructor" in problem:
            problem += " (only plain YAML is accepted: no !!python tags)"
        kind = "YAML error" if isinstance(err, ConstructorError) else "YAML syntax error"
        raise ConfigError(f"{kind}: {one_line(problem)[:200]}", file=f, field=_where(mark) or "YAML") from None
    except yaml.reader.ReaderError as err:
        line = text.count("\n", 0, err.position) + 1
        col = err.position - (text.rfind("\n", 0, err.position) + 1) + 1
        raise ConfigError(f"YAML error: character #x{err.character if isinstance(err.character, int) else ord(err.character):04x} "
                          f"is not allowed ({err.reason})", file=f, field=f"line {line}, column {col}") from None
    except yaml.YAMLError as err:
        raise ConfigError(f"YAML error: {one_line(str(err))[:200]}", file=f) from None
    except RecursionError:
        raise LimitError("YAML nesting too deep to compose", file=f) from None


def load_yaml(path):
    """Read and parse the YAML file ``path`` (size, depth and alias limits; YAML 1.2 numbers)."""
    p = os.fspath(path)
    try:
        size = os.stat(p).st_size
    except FileNotFoundError:
        raise ConfigError("file not found", file=str(path)) from None
    except OSError as err:
        raise ConfigError(f"cannot read: {err.strerror}", file=str(path)) from None
    if not os.path.isfile(p):
        raise ConfigError("not a file", file=str(path))
    check_limit("yaml_bytes", size, file=path)
    try:
        with open(p, "rb") as fh:
            raw = fh.read(limit("yaml_bytes") + 1)
        text = raw.decode("utf-8")
    except UnicodeDecodeError as err:
        raise ConfigError(f"not UTF-8 text (byte {err.start})", file=str(path)) from None
    except OSError as err:
        raise ConfigError(f"cannot read: {err.strerror}", file=str(path)) from None
    check_limit("yaml_bytes", len(raw), file=path)
    return loads_yaml(text, path)
