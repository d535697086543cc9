"""Rendering of analysis reports: text (rich tables), Markdown and JSON.

The input is the report dictionary of :meth:`graspkit.api.Analysis.to_dict` (documented in
``docs/report.md``); every renderer is a pure function of it.
"""

from __future__ import annotations

import io
from itertools import chain

import numpy as np

from ..io.sanitize import markdown as md_text
from ..io.sanitize import markdown_code as md_code
from ..io.sanitize import terminal

__all__ = ["render", "to_json", "json_ready", "FORMATS", "response_text", "response_markdown", "response_json", "fmt_num", "matrix_text"]

FORMATS = ("text", "json", "markdown")

SUBSPACE_ORDER = ("internal", "external", "pure_squeeze", "spurious_squeeze", "kinematic", "redundant",
                  "external_structural")


def fmt_num(x, digits: int = 4) -> str:
    if x is None:
        return "—"
    x = float(x)
    if not np.isfinite(x):
        return str(x)
    if abs(x) < 0.5 * 10 ** (-digits - 2):
        return "0"
    if abs(x) >= 1e5 or abs(x) < 1e-3:
        return f"{x:.{digits - 1}e}"
    s = f"{x:.{digits}f}"
    return s.rstrip("0").rstrip(".") if "." in s else s


def _fixed(x, digits: int = 4) -> str:
    if x is None:
        return "—"
    x = float(x)
    if abs(x) < 0.5 * 10 ** (-digits):
        x = 0.0
    return f"{x:.{digits}f}"


def _margin(m) -> str:
    return "∞" if m is None else f"×{m:.3g}"


def matrix_text(M, digits: int = 4) -> str:
    """Plain aligned rows (for Markdown code blocks and reprs)."""
    if M is None:
        return "—"
    A = np.atleast_2d(np.asarray(M, dtype=float))
    if A.size == 0:
        return "[]"
    cells = [[_fixed(x, digits) for x in row] for row in A]
    w = max(len(c) for r in cells for c in r)
    return "\n".join("[" + "  ".join(c.rjust(w) for c in r) + "]" for r in cells)


# ----------------------------------------------------------------------------------------------
def render(report: dict, fmt: str = "text", *, width: int = 110) -> str:
    if fmt == "json":
        import json                      # here, not at import: a command that writes no JSON skips it

        return json.dumps(report, indent=2, allow_nan=False) + "\n"
    if fmt == "markdown":
        return _markdown(report)
    if fmt == "text":
        return _text(report, width=width)
    raise ValueError(f"unknown format {fmt!r} (choose {', '.join(FORMATS)})")


def _u_labels(report) -> list[str]:
    return ["x", "y", "θz"] if report["model"]["planar"] else ["x", "y", "z", "θx", "θy", "θz"]


def _w_labels(report) -> list[str]:
    return ["fx", "fy", "mz"] if report["model"]["planar"] else ["fx", "fy", "fz", "mx", "my", "mz"]


def _rank_rows(report) -> list[tuple[str, dict]]:
    """The rank decisions every renderer shows: G, J and the FGM A."""
    return [("G (grasp matrix)", report["ranks"]["G"]), ("J (hand Jacobian)", report["ranks"]["J"]),
            ("A (FGM)", report["fgm"]["rank"])]


def _subspace_rows(report) -> list[tuple[str, object, str, str]]:
    """``(name, dim, margin text, "eq. conditions")`` of each subspace, in the order of decomposition (56)."""
    items = report.get("subspaces") or {}
    names = [n for n in SUBSPACE_ORDER if n in items] + [n for n in items if n not in SUBSPACE_ORDER]
    return [(n, v["dim"], _margin(v.get("margin")),
             " ".join(str(x) for x in (v.get("equation"), v.get("conditions")) if x))
            for n, v in ((n, items[n]) for n in names) if isinstance(v, dict) and "dim" in v]


# text -----------------------------------------------------------------------------------------
def _tbl(con, title: str):
    from rich import box
    from rich.table import Table

    _title(con, title)
    return Table(box=box.SIMPLE_HEAD, pad_edge=False)


def _title(con, text: str) -> None:
    con.print()
    con.print(text, style="bold", markup=False, highlight=False)


def _text(r: dict, width: int = 110) -> str:
    from rich import box
    from rich.console import Console
    from rich.panel import Panel
    from rich.table import Table

    buf = io.StringIO()
    con = Console(file=buf, width=width, force_terminal=False, color_system=None, record=False, highlight=False)
    warnings_ = [terminal(w) for w in r.get("warnings", [])]         # printed with markup off
    r = _user_strings(r, _rich_literal)          # names from configs are text, never rich markup
    r["warnings"] = warnings_
    m, f = r["model"], r["fgm"]

    head = Table.grid(padding=(0, 2))
    head.add_column(style="bold")
    head.add_column()
    head.add_row("config", str(r.get("config") or "—"))
    head.add_row("hand", f"{m['hand']} ({m['sizes']['nq']} joints{', planar xy' if m['planar'] else ''})")
    head.add_row("actuation", m["actuation"] + (f" ({m['sizes']['ns']} synerg{'y' if m['sizes']['ns'] == 1 else 'ies'}: "
                                                 f"{', '.join(m['synergies'])})"
                                                 if m["synergies"] else ""))
    head.add_row("contacts", f"{len(m['contacts'])} (c = {m['sizes']['c']} force components)")
    head.add_row("FGM", f"{f['shape'][0]} × {f['shape'][1]}, nullity {f['nullity']}, rank margin "
                        f"{_margin(f['rank']['margin'])}")
    head.add_row("inputs", ", ".join(f["inputs"]) + f"   (dependent: {', '.join(f['dependent'])})")
    head.add_row("rtol", f"{r['rtol']:g}")
    con.print(Panel(head, title=f"graspkit analysis — {r.get('name') or m['hand']}", box=box.ROUNDED,
                    expand=False))

    t = _tbl(con, "Contacts")
    for col in ("name", "link", "model", "position (world) [m]", "preload f̄"):
        t.add_column(col)
    labels, fbar, k = r["preload"]["labels"], r["preload"]["f"], 0
    for c in m["contacts"]:
        vals = fbar[k:k + c["size"]]
        comp = [lab.split(".")[-1] for lab in labels[k:k + c["size"]]]
        k += c["size"]
        pos = "—" if c["position_world"] is None else "[" + ", ".join(_fixed(x, 4) for x in c["position_world"]) + "]"
        t.add_row(c["name"], c["link"], c["model"], pos, ", ".join(f"{n}={fmt_num(v)}" for n, v in zip(comp, vals)))
    con.print(t)
    con.print(f"preload balance |G f̄ + w̄| = {r['preload']['balance_error']:.3g}   "
              f"(w̄ = [{', '.join(fmt_num(x) for x in r['preload']['external_wrench'])}])")

    t = _tbl(con, "Rank decisions")
    for col in ("matrix", "rank", "of", "margin", "smallest kept σ", "largest dropped σ"):
        t.add_column(col, justify="right" if col not in ("matrix",) else "left")
    for name, d in _rank_rows(r):
        flag = " NEAR" if d.get("near") else ""
        t.add_row(name, str(d["rank"]), str(d["size"]), _margin(d["margin"]) + flag, fmt_num(d["sigma_kept"]),
                  fmt_num(d["sigma_dropped"]))
    con.print(t)

    inf = r.get("internal_forces")
    if inf is not None:
        t = _tbl(con, f"Controllable internal forces: dim {inf['dim']} (margin "
                        f"{_margin(inf.get('decision', {}).get('margin'))}), range(R_f) in object contact frames")
        t.add_column("f")
        for j in range(inf["dim"]):
            t.add_column(f"e{j + 1}", justify="right")
        for i, lab in enumerate(m["f_labels"]):
            t.add_row(lab, *[_fixed(inf["basis"][i][j]) for j in range(inf["dim"])])
        if inf["dim"]:
            con.print(t)
        else:
            con.print(f"Controllable internal forces: none (margin {_margin(inf.get('decision', {}).get('margin'))})")

    for key, title, unit in (("compliance", "Grasp compliance C_g = −W_u", "δu per unit δw"),
                             ("stiffness", "Grasp stiffness K_g", "δw per unit δu")):
        M = r.get(key)
        if M is None:
            continue
        t = _tbl(con, f"{title} ({unit})")
        t.add_column("")
        for lab in _w_labels(r) if key == "compliance" else _u_labels(r):
            t.add_column(lab, justify="right")
        for lab, row in zip(_u_labels(r) if key == "compliance" else _w_labels(r), M):
            t.add_row(lab, *[_fixed(x) for x in row])
        con.print(t)
        eig = r.get(f"{key}_eigen")
        if eig:
            t = _tbl(con, f"eigen-decomposition of the symmetric part of {key.split('_')[0]}")
            t.add_column("eigenvalue", justify="right")
            # an eigenvector is an input direction of the map: a wrench for C_g, a motion for K_g
            for lab in _w_labels(r) if key == "compliance" else _u_labels(r):
                t.add_column(lab, justify="right")
            V = np.asarray(eig["vectors"])
            for j, val in enumerate(eig["values"]):
                t.add_row(fmt_num(val), *[_fixed(x) for x in V[:, j]])
            con.print(t)
    if r.get("compliance_asymmetry") is not None:
        con.print(f"compliance asymmetry |C_g − C_gᵀ|/|C_g| = {r['compliance_asymmetry']:.3g}"
                  + ("" if r.get("stiffness_times_compliance_error") is None else
                     f";  |K_g C_g − I|max = {r['stiffness_times_compliance_error']:.2g}"))

    rows = _subspace_rows(r)
    if rows:
        t = _tbl(con, "Task subspaces")
        for col in ("subspace", "dim", "margin", "eq. and conditions"):
            t.add_column(col, justify="right" if col in ("dim", "margin") else "left")
        for n, d, mg, doc in rows:
            t.add_row(n, str(d), mg, doc)
        con.print(t)
    elif r.get("subspaces") is None:
        con.print("Task subspaces: not computed")

    if r["warnings"]:
        con.print("[bold]Warnings[/bold]")
        for w in r["warnings"]:
            con.print(f"  • {w}", markup=False, highlight=False)
    else:
        con.print("Warnings: none")
    return buf.getvalue()


# markdown ---------------------------------------------------------------------------------------
def _md_table(header, rows) -> str:
    out = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    out += ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]
    return "\n".join(out)


def _markdown(r: dict) -> str:
    config, hand = r.get("config"), r["model"]["hand"]
    r = _user_strings(r, md_text)                # names from configs cannot inject HTML, tables or blocks
    m, f = r["model"], r["fgm"]
    out = [f"## graspkit analysis — {r.get('name') or m['hand']}", ""]
    out += [f"- **config**: {md_code(config)}",
            f"- **hand**: {md_code(hand)}, {m['sizes']['nq']} joints{' (planar xy)' if m['planar'] else ''}",
            f"- **actuation**: `{m['actuation']}`" + (f", synergies {', '.join(m['synergies'])}" if m["synergies"] else ""),
            f"- **contacts**: {len(m['contacts'])} (c = {m['sizes']['c']})",
            f"- **FGM**: {f['shape'][0]}×{f['shape'][1]}, nullity {f['nullity']}, inputs {', '.join(f'`{x}`' for x in f['inputs'])}",
            ""]
    out.append(_md_table(["matrix", "rank", "of", "margin"],
                         [(n, d["rank"], d["size"], _margin(d["margin"]) + (" **near**" if d.get("near") else ""))
                          for n, d in _rank_rows(r)]))
    inf = r.get("internal_forces")
    if inf is not None:
        out += ["", f"**Controllable internal forces**: dim {inf['dim']}"]
        if inf["dim"]:
            out += ["", _md_table(["f", *[f"e{j + 1}" for j in range(inf["dim"])]],
                                  [(lab, *[_fixed(inf["basis"][i][j]) for j in range(inf["dim"])])
                                   for i, lab in enumerate(m["f_labels"])])]
    for key, title in (("compliance", "Grasp compliance C_g"), ("stiffness", "Grasp stiffness K_g")):
        if r.get(key) is not None:
            out += ["", f"**{title}**", "", "```", matrix_text(r[key]), "```"]
            eig = r.get(f"{key}_eigen")
            if eig:
                out.append("eigenvalues (symmetric part): " + ", ".join(fmt_num(v) for v in eig["values"]))
    rows = _subspace_rows(r)
    if rows:
        out += ["", "**Task subspaces**", "",
                _md_table(["subspace", "dim", "margin"], [(n, d, mg) for n, d, mg, _ in rows])]
    if r["warnings"]:
        out += ["", "**Warnings**", ""] + [f"- {w}" for w in r["warnings"]]
    return "\n".join(out) + "\n"


def _rich_literal(text: str) -> str:
    from rich.markup import escape

    return escape(terminal(text))


def _user_strings(r: dict, fix) -> dict:
    """A copy of report ``r`` with ``fix`` applied to every string a user wrote (names in the config
    and the URDF, paths, warnings that quote them); numbers and graspkit's own keys untouched."""
    r = dict(r)
    m = dict(r["model"])
    for k in ("name", "config"):
        if isinstance(r.get(k), str):
            r[k] = fix(r[k])
    for k in ("hand", "urdf"):
        if isinstance(m.get(k), str):
            m[k] = fix(m[k])
    for k in ("joints", "f_labels", "synergies"):
        if isinstance(m.get(k), list):
            m[k] = [fix(x) if isinstance(x, str) else x for x in m[k]]
    if isinstance(m.get("contacts"), list):
        m["contacts"] = [{**c, **{k: fix(c[k]) for k in ("name", "link") if isinstance(c.get(k), str)}}
                         for c in m["contacts"]]
    if isinstance(r.get("preload"), dict) and isinstance(r["preload"].get("labels"), list):
        r["preload"] = {**r["preload"], "labels": [fix(x) if isinstance(x, str) else x for x in r["preload"]["labels"]]}
    r["warnings"] = [fix(w) if isinstance(w, str) else w for w in r.get("warnings", [])]
    r["model"] = m
    return r


# responses --------------------------------------------------------------------------------------
def response_json(resp) -> str:
    import json

    return json.dumps(resp.to_dict(), indent=2, allow_nan=False) + "\n"


def response_text(resp, *, width: int = 110) -> str:
    from rich import box
    from rich.console import Console
    from rich.table import Table

    buf = io.StringIO()
    con = Console(file=buf, width=width, force_terminal=False, color_system=None, highlight=False)
    given = ", ".join(f"{k} = [{', '.join(fmt_num(x) for x in v)}]" for k, v in resp.inputs.items())
    t = _tbl(con, f"Find-X response to {given}")
    t.add_column("variable", no_wrap=True)
    t.add_column("values (component=value)")
    for name, v in resp.values.items():
        labs = resp.labels(name)
        t.add_row(name + (" (input)" if name in resp.inputs else ""),
                  "  ".join(f"{lab}={_fixed(x)}" for lab, x in zip(labs, v)))
    con.print(t)
    con.print(f"|A dy| = {resp.response.residual:.2g}")
    return buf.getvalue()


def response_markdown(resp) -> str:
    rows = [(f"`{n}`" + (" (input)" if n in resp.inputs else ""), "[" + ", ".join(_fixed(x) for x in v) + "]")
            for n, v in resp.values.items()]
    return _md_table(["variable", "value"], rows) + "\n"


# JSON ---------------------------------------------------------------------------------------------
_FLOAT_ONLY = {float}
_LIST_ONLY = {list}
_PLAIN = {str, int, bool, type(None)}                         # JSON values as they are


def json_ready(x):
    """JSON-safe copy: numpy -> lists/floats, NaN/inf -> None, tuples -> lists.

    Exact types first (a report is mostly lists of Python floats from ``tolist()``): a list of
    floats with a finite sum has no NaN or inf and is copied whole, and so is a list of such lists
    (a matrix) or of strings, ints, bools and None; a finite float64 array becomes its ``tolist()`` in one go (no walk over its rows)."""
    t = type(x)
    if t is float:
        return x if x - x == 0.0 else None
    if t is list or t is tuple:
        types = set(map(type, x))
        if types == _FLOAT_ONLY:
            total = sum(x)
            return list(x) if total - total == 0.0 else [v if v - v == 0.0 else None for v in x]
        if types <= _PLAIN:                                   # names, labels, sizes, flags
            return list(x)
        if types == _LIST_ONLY:                               # a matrix, row by row
            flat = list(chain.from_iterable(x))
            if flat and set(map(type, flat)) == _FLOAT_ONLY:
                total = sum(flat)
                if total - total == 0.0:
                    return [list(r) for r in x]
        return [json_ready(v) for v in x]
    if t is dict:
        return {str(k): json_ready(v) for k, v in x.items()}
    if t is str or t is int or t is bool or x is None:
        return x
    if t is np.ndarray:
        if x.dtype == np.float64 and np.isfinite(x).all():
            return x.tolist()                            # nested lists of finite floats: JSON as they are
        return json_ready(x.tolist())
    if isinstance(x, dict):
        return {str(k): json_ready(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [json_ready(v) for v in x]
    if isinstance(x, np.ndarray):
        return json_ready(x.tolist())
    if isinstance(x, (np.bool_, bool)):
        return bool(x)
    if isinstance(x, (np.integer,)):
        return int(x)
    if isinstance(x, (float, np.floating)):
        x = float(x)
        return x if np.isfinite(x) else None
    return x


def to_json(obj) -> str:
    """JSON text of a result dictionary (numpy -> lists, NaN/inf -> null), ending in a newline."""
    import json

    return json.dumps(json_ready(obj), indent=2, allow_nan=False) + "\n"
