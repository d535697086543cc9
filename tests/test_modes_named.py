"""One named basis per subspace, everywhere: ``graspkit modes`` (text and JSON), the Python API,
the viewer and the figures show the same vectors, with labels."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

import graspkit
from graspkit.api import with_default_inputs
from graspkit.cli import app
from graspkit.viz.animate import compute_modes

ROOT = Path(__file__).resolve().parents[1]
CFG = ROOT / "configs"


def _run(*args):
    r = CliRunner().invoke(app, list(args))
    assert r.exit_code == 0, r.output
    return r.output


def test_modes_text_is_a_labelled_table():
    out = _run("modes", str(CFG / "paper_power.yaml"), "--subspace", "pure_squeeze")
    lines = out.splitlines()
    head = next(ln for ln in lines if ln.strip().startswith("pure_squeeze_1 ") or ln.split() == [
        f"pure_squeeze_{k}" for k in range(1, 6)])
    assert head.split() == [f"pure_squeeze_{k}" for k in range(1, 6)]        # columns: modes
    rows = [ln.split()[0] for ln in lines[lines.index(head) + 1:]]
    assert rows[:8] == ["c1.fx", "c1.fy", "c2.fx", "c2.fy", "c3.fx", "c3.fy", "c4.fx", "c4.fy"]
    assert rows[8:11] == ["u.x", "u.y", "u.rz"] and rows[11:19] == [f"j{k}" for k in range(1, 9)]
    assert "q_r.j1" in rows and "w.x" in rows                                # the inputs that produce them
    assert "pure_squeeze_1: pure squeeze s1 (pair c1-c4)" in out
    assert not re.search(r"(?<![\w.])-0(\.0*)?(?![\d.])", out)              # no "-0" / "-0." entries
    assert not re.search(r"\s-0\.\s", out)


def test_modes_json_paper_numbers_and_labels():
    d = json.loads(_run("modes", str(CFG / "paper_power.yaml"), "--format", "json", "--subspace", "kinematic"))
    k = d["subspaces"]["kinematic"]
    assert k["dim"] == 3 and [m["name"] for m in k["modes"]] == ["kinematic_1", "kinematic_2", "kinematic_3"]
    m1 = k["modes"][0]
    np.testing.assert_allclose(m1["values"]["u"], [1, 0, 0], atol=1e-8)           # eq. (80): δu_x = 1
    np.testing.assert_allclose(m1["values"]["q"], [-1, 1, 0, 0, -1, 1, 0, 0], atol=1e-6)
    assert k["labels"]["u"] == ["u.x", "u.y", "u.rz"] and k["labels"]["q"][0] == "j1"
    assert set(m1["inputs"]) == {"w", "q_r"}


@pytest.mark.parametrize("config", ["paper_power", "allegro_tripod", "human_tripod"])
def test_one_basis_everywhere(config):
    """The modes of ``graspkit modes``, GraspProblem.modes() and the viewer are the same vectors."""
    g = graspkit.load(CFG / f"{config}.yaml")
    system = with_default_inputs(g.system())
    d = json.loads(_run("modes", str(CFG / f"{config}.yaml"), "--format", "json"))
    tables = g.modes()
    viewer = compute_modes(g.system(), g.linearization, rtol=g.rtol)
    for kind in ("kinematic", "pure_squeeze", "spurious_squeeze", "redundant"):
        cli = d["subspaces"][kind]["modes"]
        assert len(cli) == d["subspaces"][kind]["dim"] == tables[kind].shape[1]
        for m in cli:
            np.testing.assert_allclose(tables[kind].col(m["name"])[: system.sizes["f"]], m["values"]["f"], atol=1e-12)
            v = viewer[m["name"]]
            assert v.label == m["label"]
            for var in ("f", "u", "q"):
                np.testing.assert_allclose(v.values[var], m["values"][var], atol=1e-12)


def test_planar_figure_panels_use_the_same_basis(tmp_path):
    from graspkit.cli import cli_plot

    g = graspkit.load(CFG / "paper_power.yaml")
    fig = cli_plot(CFG / "paper_power.yaml", tmp_path / "p.png")
    names = set(g.modes()["kinematic"].cols) | set(g.modes()["pure_squeeze"].cols)
    assert set(fig.graspkit_modes) == names
