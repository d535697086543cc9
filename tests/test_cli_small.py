"""Small user-facing things of issue #16: --version, taxonomy codes in words, symbolic formats on the CLI."""

from __future__ import annotations

import itertools
import json
from pathlib import Path

import pytest
from typer.testing import CliRunner

import graspkit
from graspkit.analysis.taxonomy import LEVELS, group_labels
from graspkit.cli import app
from graspkit.report.taxonomy import GROUP_WORDS, group_pattern

ROOT = Path(__file__).resolve().parents[1]


def _run(*args):
    r = CliRunner().invoke(app, list(args))
    assert r.exit_code == 0, r.output
    return r.output


def test_version_option():
    assert _run("--version").strip() == f"graspkit {graspkit.__version__}"
    assert _run("-V").strip() == f"graspkit {graspkit.__version__}"
    assert _run("version").strip() == graspkit.__version__


def test_group_patterns_match_the_classifier():
    """group_pattern (the words' table rows) agrees with the classifier group_labels on every pattern."""
    names = [v for vs in LEVELS.values() for v in vs]
    for lev, vars_ in LEVELS.items():
        for bits in itertools.product((0, 1), repeat=len(vars_)):
            nz = {v for v, b in zip(vars_, bits) if b}
            code = next(c for c in group_labels(nz, names) if c.startswith(lev + "."))
            assert group_pattern(code) == ", ".join(f"{v}{'*' if b else '0'}" for v, b in zip(vars_, bits))
            assert code in GROUP_WORDS


def test_taxonomy_prints_words_next_to_codes():
    out = _run("taxonomy", str(ROOT / "configs" / "paper_precision_synergy.yaml"))
    legend = out.split("level groups (Tables 2-5")[1]
    codes = set(c for ln in out.splitlines() if ln.strip().startswith("dim") for c in ln.split()[2:6])
    for c in codes:                                    # every code of the census, explained once
        assert f"  {c}  ({group_pattern(c)})  {GROUP_WORDS[c]}" in legend
    assert "S.E  (eta0, sigma*, sigma_r*)" in legend
    d = json.loads(_run("taxonomy", "--format", "json"))
    assert d["groups"]["H.E"]["pattern"] == "tau0, q*, q_r*" and "redundant motion" in d["groups"]["H.E"]["words"]


@pytest.mark.parametrize("fmt", ["latex", "markdown"])
def test_symbolic_formats_on_the_cli(fmt):
    out = _run("symbolic", "--model", "elastic", "--format", fmt)
    assert (r"\begin{align}" in out and out.rstrip().endswith(r"\end{align}")) if fmt == "latex" else \
        out.startswith("### GEROME-B canonical form, model `elastic`")


def test_stiffness_kinds_documented_and_used():
    """docs/config.md's table is STIFFNESS_KINDS, and stiffness_matrix takes those entries
    (planar_complete's mz is a rolling / bending rotation: it takes `rolling`, not `torsional`)."""
    import re

    import numpy as np

    from graspkit.kinematics.contacts import STIFFNESS_KINDS, component_labels, stiffness_matrix

    doc = (ROOT / "docs" / "config.md").read_text()
    k = {"normal": 1.0, "tangential": 2.0, "torsional": 3.0, "rolling": 4.0}
    for model, kinds in STIFFNESS_KINDS.items():
        row = re.search(rf"^\s*\| `{model}` \| (.+?) \|", doc, re.M).group(1)
        listed = [tuple(x.strip().split(":")) for x in re.sub(r"\(.*?\)", "", row).split(",")]
        assert [(c, kd.strip()) for c, kd in listed] == list(zip(component_labels(model), kinds)), model
        np.testing.assert_array_equal(np.diag(stiffness_matrix(model, k)), [k[x] for x in kinds])
    assert STIFFNESS_KINDS["planar_complete"][2] == "rolling" and STIFFNESS_KINDS["soft_finger"][3] == "torsional"
