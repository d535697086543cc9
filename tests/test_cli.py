"""The ``graspkit`` command (issue #4): analyze / respond / validate / schema and the wrappers."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from graspkit.cli import app

ROOT = Path(__file__).resolve().parents[1]
CONFIGS = ROOT / "configs"
runner = CliRunner()

PAPER = {
    "paper_precision": ((23, 30), 7, [[0.5129, 0, 0.2335], [0, 0.0588, 0], [0.1539, 0, 0.1314]],
                        dict(kinematic=3, pure_squeeze=1, spurious_squeeze=0, redundant=0, external=3,
                             external_structural=0)),
    "paper_precision_synergy": ((29, 33), 4, [[0.5129, 0, 0.2335], [0, 0.0588, 0], [0.1539, 0, 0.1314]],
                                dict(pure_squeeze=1, external=3, external_structural=2)),
    "paper_power": ((43, 54), 11, [[0.1633, 0, -0.0355], [0, 0.0644, 0], [-0.0381, 0, 0.0360]],
                    dict(kinematic=3, pure_squeeze=5, spurious_squeeze=0, redundant=0, external=3,
                         external_structural=0)),
    "paper_power_synergy": ((53, 57), 4, [[0.1633, 0, -0.0355], [0, 0.0644, 0], [-0.0381, 0, 0.0360]],
                            dict(pure_squeeze=1, external=3)),
}


def run(*args):
    res = runner.invoke(app, [str(a) for a in args])
    return res


@pytest.mark.parametrize("name", sorted(PAPER))
def test_analyze_json_paper(name):
    shape, nullity, Cg, dims = PAPER[name]
    res = run("analyze", CONFIGS / f"{name}.yaml", "--format", "json")
    assert res.exit_code == 0, res.stderr
    d = json.loads(res.stdout)
    assert d["fgm"]["shape"] == list(shape) and d["fgm"]["nullity"] == nullity
    assert d["fgm"]["inputs"][0] == "w"
    np.testing.assert_allclose(d["compliance"], Cg, atol=1e-4)
    for k, v in dims.items():
        assert d["subspaces"][k]["dim"] == v, k
    assert d["subspaces"]["internal"]["dim"] == nullity - 3
    for k in ("internal", "external", "pure_squeeze", "spurious_squeeze", "kinematic", "redundant",
              "external_structural"):
        assert set(d["subspaces"][k]) >= {"dim", "margin"}
    for k in ("G", "J", "Q", "U"):
        assert isinstance(d["matrices"][k][0], list)
    assert np.shape(d["matrices"]["G"]) == (3, {"paper_precision": 4}.get(name.replace("_synergy", ""), 8))
    assert d["internal_forces"]["dim"] == len(d["internal_forces"]["basis"][0]) if d["internal_forces"]["dim"] else True
    assert d["ranks"]["G"]["rank"] == 3 and d["ranks"]["G"]["margin"] > 100


def test_respond_precision_synergy():
    res = run("respond", CONFIGS / "paper_precision_synergy.yaml", "--set", "sigma_r=1", "--format", "json")
    assert res.exit_code == 0, res.stderr
    d = json.loads(res.stdout)
    np.testing.assert_allclose(d["f"], [0.9039, 0, -0.9039, 0], atol=1e-4)
    assert np.abs(d["u"]).max() < 1e-5
    assert set(d) == {"f", "tau", "eta", "u", "C_h", "C_o", "q", "q_r", "sigma", "w", "sigma_r"}


def test_respond_power_synergy():
    res = run("respond", CONFIGS / "paper_power_synergy.yaml", "--set", "sigma_r=1", "--format", "json")
    d = json.loads(res.stdout)
    np.testing.assert_allclose(d["f"], 0.5043 * np.array([1, 1, 1, -1, -1, 1, -1, -1]), atol=1e-4)
    assert np.abs(d["u"]).max() < 1e-9


def test_respond_with_inputs_option():
    """A unit downward load dw = (0, -1, 0) moves the object by C_g dw (the second column of C_g, negated)."""
    res = run("respond", CONFIGS / "paper_precision.yaml", "--inputs", "w,q_r", "--set", "w=0,-1,0",
              "--format", "json")
    assert res.exit_code == 0, res.stderr
    d = json.loads(res.stdout)
    np.testing.assert_allclose(d["u"], [0, -0.0588, 0], atol=1e-4)
    res = run("respond", CONFIGS / "paper_precision.yaml", "--inputs", "u,q_r", "--set", "u=0.001,0,0",
              "--format", "json")
    assert res.exit_code == 0, res.stderr
    np.testing.assert_allclose(json.loads(res.stdout)["u"], [0.001, 0, 0], atol=1e-15)


def test_respond_non_input_is_an_error():
    res = run("respond", CONFIGS / "paper_precision_synergy.yaml", "--set", "u=1,0,0")
    assert res.exit_code == 2
    assert "--inputs" in res.stderr and "inputs:" in res.stderr and res.stderr.count("\n") == 1


@pytest.mark.parametrize("arg,fragment", [("sigma_r", "NAME=V1"), ("sigma_r=a", "must be numbers"),
                                          ("sigma_r=1,2", "takes 1 values")])
def test_respond_bad_set(arg, fragment):
    res = run("respond", CONFIGS / "paper_precision_synergy.yaml", "--set", arg)
    assert res.exit_code == 2 and fragment in res.stderr


def test_analyze_text_allegro_readable():
    res = run("analyze", CONFIGS / "allegro_tripod.yaml")
    assert res.exit_code == 0, res.stderr
    out = res.stdout
    for s in ("allegro_right_hand", "85 × 93", "close_all", "Grasp compliance", "Task subspaces", "Rank decisions",
              "thumb.fz", "Controllable internal forces"):
        assert s in out, s


def test_analyze_markdown_and_out(tmp_path):
    out = tmp_path / "r.md"
    res = run("analyze", CONFIGS / "paper_power.yaml", "--format", "markdown", "--out", out)
    assert res.exit_code == 0, res.stderr
    text = out.read_text()
    assert text.startswith("## graspkit analysis") and "43×54" in text


def test_out_never_overwrites_config(tmp_path):
    cfg = tmp_path / "c.yaml"
    cfg.write_text((CONFIGS / "paper_precision.yaml").read_text())
    before = cfg.read_text()
    res = run("analyze", cfg, "--out", cfg)
    assert res.exit_code == 2 and "refusing to overwrite" in res.stderr
    assert cfg.read_text() == before


def test_validate_ok():
    res = run("validate", CONFIGS / "allegro_tripod.yaml")
    assert res.exit_code == 0 and res.stdout.startswith("ok: ")
    assert "16 joints" in res.stdout and "3 contacts" in res.stdout


def test_schema_is_json_schema():
    res = run("schema")
    s = json.loads(res.stdout)
    assert s["type"] == "object" and "contacts" in s["properties"] and s["additionalProperties"] is False


def test_modes_json():
    res = run("modes", CONFIGS / "paper_precision.yaml", "--subspace", "kinematic", "--format", "json")
    assert res.exit_code == 0, res.stderr
    d = json.loads(res.stdout)
    assert d["subspaces"]["kinematic"]["dim"] == 3


def test_modes_unknown_subspace():
    res = run("modes", CONFIGS / "paper_precision.yaml", "--subspace", "kinematc")
    assert res.exit_code == 2 and "did you mean 'kinematic'" in res.stderr


def test_symbolic_and_taxonomy():
    res = run("symbolic", "--model", "soft_synergy", "--format", "latex")
    assert res.exit_code == 0, res.stderr
    assert "W" in res.stdout
    res = run("taxonomy", "--format", "json")
    assert res.exit_code == 0, res.stderr
    assert "sieve" in json.loads(res.stdout)


@pytest.mark.parametrize("args", [["view", "X", "--mode", "kinematic", "--scale", "2", "--port", "7001"],
                                  ["plot", "X", "--out", "OUT.png"],
                                  ["batch", "X", "X", "--synergies", "S.npy", "--out", "r.csv", "--workers", "2",
                                   "--require", "pure_squeeze >= 1", "--scheduler", "tcp://127.0.0.1:1"]])
def test_hooks_forward_options(monkeypatch, tmp_path, args):
    """view/plot/batch call graspkit.cli.cli_view / cli_plot / cli_batch with the options."""
    import graspkit.cli as cli_mod

    seen = {}
    for name in ("cli_view", "cli_plot", "cli_batch"):
        monkeypatch.setattr(cli_mod, name, lambda **kw: seen.update(kw))
    cfg = str(CONFIGS / "paper_precision.yaml")
    argv = [cfg if a == "X" else (str(tmp_path / a) if a in ("OUT.png", "r.csv") else a) for a in args]
    res = runner.invoke(app, argv)
    assert res.exit_code == 0, res.stderr
    if args[0] == "view":
        assert seen["mode"] == "kinematic" and seen["scale"] == 2.0 and seen["port"] == 7001 and seen["html"] is None
    elif args[0] == "plot":
        assert str(seen["out"]).endswith("OUT.png")
    else:
        assert len(seen["configs"]) == 2 and seen["workers"] == 2 and seen["require"] == "pure_squeeze >= 1"
        assert seen["scheduler"] == "tcp://127.0.0.1:1" and str(seen["synergies"]) == "S.npy"


def test_realize_kinematic_displacements_of_the_paper():
    """`graspkit realize`: eq. (71) with its sign erratum and eq. (82), as the paper shows them."""
    r = CliRunner().invoke(app, ["realize", str(CONFIGS / "paper_precision.yaml"), "--target", "u=0,-0.001,0",
                                 "--format", "json"])
    assert r.exit_code == 0, r.output
    d = json.loads(r.output)
    assert d["feasible"] and d["zero"] == ["w", "f"]
    np.testing.assert_allclose(d["values"]["tau"], [0.0010, 0.0027, -0.0010, -0.0027], atol=6e-5)
    np.testing.assert_allclose(d["values"]["q"], [0.0017, -0.0037, -0.0017, 0.0037], atol=6e-5)
    r = CliRunner().invoke(app, ["realize", str(CONFIGS / "paper_power.yaml"), "-t", "u=0,0,0.001", "-f", "json"])
    d = json.loads(r.output)
    np.testing.assert_allclose(d["values"]["tau"], 1e-3 * np.array([3, 3, 0, 0, 3, 3, 0, 0]), atol=1e-9)
    np.testing.assert_allclose(d["values"]["q"], 1e-3 * np.array([-1.5, 1, 1.5, 0, -1.5, 1, 1.5, 0]), atol=1e-9)


def test_realize_reports_an_infeasible_target():
    # with the synergy (74) the object cannot be moved with zero force change: no kinematic displacement
    r = CliRunner().invoke(app, ["realize", str(CONFIGS / "paper_precision_synergy.yaml"), "-t", "u=0.001,0,0"])
    assert r.exit_code == 0
    assert r.output.startswith("NOT feasible") and "reason:" in r.output
    r = CliRunner().invoke(app, ["realize", str(CONFIGS / "paper_precision.yaml"), "-t", "x=1"])
    assert r.exit_code == 2 and "x" in r.output


def test_realize_unknown_variables_name_the_option():
    """--target / --zero with a name that is not an FGM variable: one line naming the option, status 2."""
    cfg = str(CONFIGS / "paper_precision_synergy.yaml")
    for args, option in ((["-t", "u=0.001,0,0", "--zero", "foo"], "--zero"), (["-t", "bar=1"], "--target")):
        r = run("realize", cfg, *args)
        assert r.exit_code == 2, r.output
        assert r.exception is None or isinstance(r.exception, SystemExit)
        line, = r.stderr.strip().splitlines()
        assert line.startswith(cfg + f": {option}: ") and "is not a variable" in line
    r = run("realize", cfg, "-t", "sigma_r=1")           # not reachable: no "unique" next to NOT feasible
    assert r.exit_code == 0 and r.stdout.startswith("NOT feasible") and "unique" not in r.stdout.splitlines()[0]


def test_output_guards_name_their_option(tmp_path):
    cfg = tmp_path / "g.yaml"
    cfg.write_text((CONFIGS / "paper_precision.yaml").read_text())
    r = run("view", cfg, "--html", cfg)
    assert r.exit_code == 2 and f"{cfg}: --html: refusing to overwrite" in r.stderr
    r = run("view", cfg, "--html", tmp_path / "nodir" / "x.html")
    assert r.exit_code == 2 and "--html: folder" in r.stderr and "does not exist" in r.stderr
    cands = tmp_path / "c.csv"
    cands.write_text("j1,1\nj2,0\nj3,1\nj4,0\n")
    r = run("batch", cfg, "--synergies", cands, "--out", cands)
    assert r.exit_code == 2 and "refusing to overwrite the candidates file" in r.stderr
    assert cands.read_text() == "j1,1\nj2,0\nj3,1\nj4,0\n"
    r = run("batch", cfg, "--synergies", cands, "--workers", "0")
    assert r.exit_code == 2 and "--workers: must be at least 1" in r.stderr
