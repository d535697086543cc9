"""Names from configs and candidate files cannot inject into Markdown, CSV cells or terminals (issue #13)."""

from __future__ import annotations

import csv
import json
import re

import pytest
import yaml

from .harness import CONFIGS, assert_one_line, digest, run

HOSTILE = {
    "html": "<img src=x onerror=alert(1)><script>alert(2)</script>",
    "pipe": "a | b | c",
    "newline": "line1\n# Heading\n- item",
    "backticks": "``` code ``` and `x`",
    "link": "[click](javascript:alert(1))",
    "escape": "\x1b[31mred\x1b[0m\x1b]0;title\x07",
    "carriage": "safe\rEVIL",
    "bidi": "abc\u202edcba",
}


def _config(tmp, name: str, contact: str = "c1"):
    cfg = yaml.safe_load((CONFIGS / "paper_precision_synergy.yaml").read_text())
    cfg["name"] = name
    cfg["contacts"][0]["name"] = contact
    cfg["preload"]["forces"] = {contact: [1.0, 1.0], "c2": [-1.0, 1.0]}
    p = tmp / "g.yaml"
    p.write_text(yaml.safe_dump(cfg, allow_unicode=True))
    return p


def _md_rows_ok(md: str) -> None:
    """Every Markdown table row has as many unescaped cell separators as its header."""
    blocks, cur = [], []
    for ln in md.splitlines():
        if ln.startswith("|"):
            cur.append(ln)
        elif cur:
            blocks.append(cur)
            cur = []
    blocks += [cur] if cur else []
    for b in blocks:
        counts = {len(re.findall(r"(?<!\\)\|", ln)) for ln in b}
        assert len(counts) == 1, b


@pytest.mark.parametrize("kind", list(HOSTILE))
def test_markdown_report(tmp_path, kind):
    text = HOSTILE[kind]
    cfg = _config(tmp_path, text, contact="k" + text.replace("\n", " "))
    before = digest([tmp_path])
    res = run(["analyze", cfg, "-f", "markdown"])
    assert res.rc == 0, res.err
    md = res.out
    assert "<script" not in md and "<img" not in md and not re.search(r"(?<!\\)\]\(javascript", md)
    assert not re.search(r"^(# Heading|- item)", md, re.M)            # no block injected by a newline
    assert not any(ord(c) < 32 and c not in "\n\t" for c in md) and "\u202e" not in md
    _md_rows_ok(md)
    assert digest([tmp_path]) == before


@pytest.mark.parametrize("kind", ["escape", "carriage", "bidi", "html"])
def test_terminal_text_report(tmp_path, kind):
    cfg = _config(tmp_path, HOSTILE[kind], contact="k" + HOSTILE[kind])
    res = run(["analyze", cfg])
    assert res.rc == 0, res.err
    assert "\x1b" not in res.out and "\r" not in res.out and "\x07" not in res.out and "\u202e" not in res.out


def test_json_keeps_names_exactly(tmp_path):
    cfg = _config(tmp_path, HOSTILE["escape"] + HOSTILE["html"])
    res = run(["analyze", cfg, "-f", "json"])
    assert res.rc == 0 and json.loads(res.out)["name"] == HOSTILE["escape"] + HOSTILE["html"]
    assert "\x1b" not in res.out                                   # JSON escapes it (\u001b)


@pytest.mark.parametrize("where", ["link", "joint"])
def test_error_messages_strip_control_characters(tmp_path, where):
    cfg = yaml.safe_load((CONFIGS / "paper_precision_synergy.yaml").read_text())
    bad = "evil\x1b[2J\rname\nnext"
    if where == "link":
        cfg["contacts"][0]["link"] = bad
    else:
        cfg["joints"] = {bad: 0.0}
    p = tmp_path / "g.yaml"
    p.write_text(yaml.safe_dump(cfg))
    line = assert_one_line(run(["validate", p]), "g.yaml")
    assert "\x1b" not in line and "\r" not in line


FORMULAS = ["=HYPERLINK(\"http://evil\",\"x\")", "+cmd|' /C calc'!A0", "-2+3", "@SUM(A1:A9)", "\t=1", "\r=1"]


def test_csv_cells_are_not_formulas(tmp_path):
    cands = tmp_path / "c.yaml"
    S = [[0.3], [0.0], [-0.3], [0.0]]
    cands.write_text(yaml.safe_dump({"joint_names": ["j1", "j2", "j3", "j4"],
                                     "candidates": [{"name": n, "S": S} for n in FORMULAS]}))
    cfg = _config(tmp_path, "=cmd()")
    out = tmp_path / "r.csv"
    res = run(["batch", cfg, "--synergies", cands, "--out", out])
    assert res.rc == 0, res.err
    with open(out, newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert [r["name"] for r in rows] == ["'" + n.replace("\r", "") for n in FORMULAS]
    assert {r["grasp"] for r in rows} == {"'=cmd()"}
    for r in rows:                                              # numbers untouched
        float(r["margin"]), int(r["rank_S"])
    assert "\x1b" not in res.out


def test_batch_console_strips_escapes(tmp_path):
    cands = tmp_path / "c.yaml"
    cands.write_text(yaml.safe_dump({"candidates": [{"name": "\x1b[31mred\rX", "S": [[0.3], [0], [-0.3], [0]]}]}))
    res = run(["batch", _config(tmp_path, "g\x1b]0;t\x07"), "--synergies", cands])
    assert res.rc == 0, res.err
    assert "\x1b" not in res.out and "\r" not in res.out and "\x07" not in res.out
