"""graspkit forces / quality / analyze stability / batch --mu through the CLI, and their bad inputs
(one clean line, exit 2)."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
import yaml
from typer.testing import CliRunner

from graspkit.cli import app

ROOT = Path(__file__).resolve().parents[1]
CONFIGS = ROOT / "configs"
runner = CliRunner()


def run(*args):
    return runner.invoke(app, [str(a) for a in args])


def _write(tmp_path, name, data):
    p = tmp_path / name
    p.write_text(yaml.safe_dump(data, sort_keys=False))
    return p


def _cfg(name):
    return yaml.safe_load((CONFIGS / name).read_text())


def test_forces_json_paper_91():
    """§9.1 with S of (74), μ = 0.8, fmax = 5 N: f̄ = [1, 1, −1, 1] (margins 0.8 − 1), the optimum puts
    both normal forces at √(fmax² − 1) (tangential stays 1 N): margin 0.8 √24 − 1."""
    r = run("forces", CONFIGS / "paper_precision_synergy.yaml", "--mu", "0.8", "--fmax", "5", "--format", "json")
    assert r.exit_code == 0, r.output
    d = json.loads(r.stdout)
    for key in ("at_command", "optimal", "mu_star", "max_disturbance"):
        assert key in d
    a = d["at_command"]
    assert set(a) >= {"sigma_r", "feasible", "contacts"} and a["sigma_r"] == [0.0] and not a["feasible"]
    assert set(a["contacts"][0]) >= {"name", "f", "f_n", "f_t", "margin", "angle_margin_deg"}
    assert [c["margin"] for c in a["contacts"]] == pytest.approx([-0.2, -0.2])
    assert a["contacts"][0]["angle_margin_deg"] == pytest.approx(math.degrees(math.atan(0.8)) - 45.0)
    o = d["optimal"]
    assert o["status"] == "optimal" and o["feasible"]
    assert o["margin"] == pytest.approx(0.8 * math.sqrt(24) - 1, rel=1e-6)
    assert o["barrier_cost"] is not None

    def v(s, k=0.01):     # SGVcost's barrier term and its C1 quadratic continuation (Bicchi; docs/report.md)
        return 1 / (2 * s * s) if s < -k else 1.5 / k ** 4 * s * s + 4 / k ** 3 * s + 3 / k ** 2
    fmin = d["fmin"] if d["fmin"] is not None else 1.0                          # SynGrasp's example value
    V = sum(v(fmin - c["f_n"]) + v(np.linalg.norm(c["f"]) - 5.0) + v(np.linalg.norm(c["f"]) / math.sqrt(1.64) - c["f_n"])
            for c in o["contacts"])
    assert o["barrier_cost"] == pytest.approx(V, rel=1e-6)                      # ‖f‖ = fmax: the quadratic branch
    assert V > 2 * 3 / 0.01 ** 2 * 0.99
    assert d["mu_star"]["value"] == pytest.approx(1 / math.sqrt(24), rel=1e-6)   # tan of the force at fmax
    assert len(d["max_disturbance"]) == 6 and {"direction", "fixed_command", "reoptimised"} <= set(d["max_disturbance"][0])


def test_forces_sigma_r_and_named_direction():
    r = run("forces", CONFIGS / "paper_precision_synergy.yaml", "--mu", "0.8", "--sigma-r", "0.5",
            "--direction", "-fy", "--direction", "0,1,0", "--format", "json")
    assert r.exit_code == 0, r.output
    d = json.loads(r.stdout)
    k = 0.9039
    assert d["at_command"]["contacts"][0]["f_n"] == pytest.approx(1 + 0.5 * k, rel=1e-4)
    assert [m["label"] for m in d["max_disturbance"]] == ["-fy", "0,1,0"]


def test_forces_infeasible_is_a_result_with_certificate(tmp_path):
    d = _cfg("paper_precision_synergy.yaml")
    d["hand"] = "paper_precision"
    d["disturbances"] = {"wrenches": [[3.0, 0.0, 0.0]]}                     # a 3 N push along +x
    p = _write(tmp_path, "push.yaml", d)
    r = run("forces", p, "--mu", "0.3", "--fmax", "2", "--format", "json")
    assert r.exit_code == 0, r.output
    o = json.loads(r.stdout)["optimal"]
    assert not o["feasible"] and o["certificate"]["contact"] in ("c1", "c2")
    t = run("forces", p, "--mu", "0.3", "--fmax", "2")
    assert "cannot be satisfied" in t.stdout


@pytest.mark.parametrize("args, field", [
    (["--mu", "0"], "--mu"), (["--mu", "-1"], "--mu"),
    (["--mu", "0.5", "--fmin", "3", "--fmax", "1"], "--fmax"),
    (["--mu", "0.5", "--direction", "+fq"], "unknown direction"),
    (["--mu", "0.5", "--direction", "1,2"], "--direction"),
    (["--mu", "0.5", "--sigma-r", "1,2"], "--sigma-r"),
])
def test_forces_bad_options(args, field):
    r = run("forces", CONFIGS / "paper_precision_synergy.yaml", *args)
    assert r.exit_code == 2
    err = r.stderr.strip()
    assert "\n" not in err and "Traceback" not in err and field in err, err


def test_forces_bad_configs(tmp_path):
    d = _cfg("paper_precision_synergy.yaml")
    d["hand"] = "paper_precision"
    bad = dict(d, disturbances={"wrenches": [[1.0, 0.0]]})
    r = run("forces", _write(tmp_path, "dist.yaml", bad), "--mu", "0.5")
    assert r.exit_code == 2 and "disturbances.wrenches[0]" in r.stderr and "3 entries" in r.stderr
    nonormal = yaml.safe_load(yaml.safe_dump(d))
    del nonormal["contacts"][1]["normal"]
    r = run("forces", _write(tmp_path, "nonormal.yaml", nonormal), "--mu", "0.5")
    assert r.exit_code == 2 and "contacts[1].normal" in r.stderr and "no normal" in r.stderr
    r = run("forces", _write(tmp_path, "nomu.yaml", d))
    assert r.exit_code == 2 and "friction" in r.stderr
    r = run("forces", _write(tmp_path, "mu0.yaml", dict(d, friction=0)))
    assert r.exit_code == 2 and "friction" in r.stderr
    for res in (r,):
        assert "\n" not in res.stderr.strip()


def _allegro(tmp_path, **changes):
    d = _cfg("allegro_tripod.yaml")
    for k, v in changes.items():
        d[k] = v if not isinstance(v, dict) else {**d.get(k, {}), **v}
    return _write(tmp_path, "allegro.yaml", d)


def test_analyze_stability_warning_allegro_10N(tmp_path):
    d = yaml.safe_load((ROOT / "tests" / "data" / "allegro_tripod_origins.yaml").read_text())
    d["preload"]["squeeze"] = 10.0          # the tripod issue #15 measured (contacts at the tip origins)
    p = _write(tmp_path, "allegro_origins.yaml", d)
    r = run("analyze", p, "--format", "json")
    assert r.exit_code == 0, r.output
    d = json.loads(r.stdout)
    assert not d["stability"]["stable"] and d["stability"]["smallest"] == pytest.approx(-0.658, abs=5e-3)
    assert any("not positive definite" in w and "rotation" in w for w in d["warnings"])
    t = run("analyze", p)
    assert "not positive definite" in t.stdout
    ok = json.loads(run("analyze", CONFIGS / "allegro_tripod.yaml", "--format", "json").stdout)
    assert ok["stability"]["stable"] and not any("positive definite" in w for w in ok["warnings"])


def test_pulling_preload_is_an_error_unless_bilateral(tmp_path):
    p = _allegro(tmp_path, preload={"squeeze": -2.0})
    r = run("analyze", p)                  # every contact would pull: refused at the squeeze itself
    assert r.exit_code == 2 and "pull" in r.stderr and "preload.squeeze" in r.stderr
    d = _cfg("paper_precision.yaml")       # the paper's preload reversed: the object pushed up, c1 and c2 pull
    d["preload"] = {"forces": {"c1": [-1.0, -1.0], "c2": [1.0, -1.0]}, "external_wrench": [0.0, 2.0, 0.0]}
    r = run("analyze", _write(tmp_path, "pull.yaml", d))
    assert r.exit_code == 2 and "pulls at contact 'c1'" in r.stderr and "contacts[0]" in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1
    d["contacts"][0]["bilateral"] = d["contacts"][1]["bilateral"] = True
    assert run("analyze", _write(tmp_path, "pull_bil.yaml", d)).exit_code == 0
    d = _cfg("allegro_tripod.yaml")
    d["preload"]["squeeze"] = -2.0
    for c in d["contacts"]:
        c["bilateral"] = True
    r = run("analyze", _write(tmp_path, "bil.yaml", d))
    assert r.exit_code == 0, r.output


def test_world_fixed_weight_enters_stiffness(tmp_path):
    """object.mass: w̄ gets the weight (balanced by the preload) and K = K_g − L_w in the report."""
    d = _cfg("allegro_tripod.yaml")
    d["object"]["mass"] = 0.2
    p = _write(tmp_path, "heavy.yaml", d)
    r = run("analyze", p, "--format", "json")
    assert r.exit_code == 0, r.output
    rep = json.loads(r.stdout)
    assert rep["preload"]["external_wrench"][2] == pytest.approx(-0.2 * 9.81)
    L = np.array(rep["load_stiffness"])
    d0 = dict(d)
    d0["object"] = dict(d["object"])
    del d0["object"]["mass"]
    d0["preload"] = dict(d["preload"], external_wrench=rep["preload"]["external_wrench"])
    rep0 = json.loads(run("analyze", _write(tmp_path, "follow.yaml", d0), "--format", "json").stdout)
    assert rep0["load_stiffness"] is None
    K0, K = np.array(rep0["stiffness"]), np.array(rep["stiffness"])
    assert K == pytest.approx(K0 - L, abs=1e-9 * np.abs(K0).max())
    assert np.abs(L).max() > 0
    d0["preload"]["world_fixed"] = True                     # the same wrench declared world-fixed
    rep1 = json.loads(run("analyze", _write(tmp_path, "fixed.yaml", d0), "--format", "json").stdout)
    assert np.array(rep1["load_stiffness"]) == pytest.approx(L)


def test_quality_json(tmp_path):
    r = run("quality", CONFIGS / "paper_precision_synergy.yaml", "--mu", "0.8", "--format", "json")
    assert r.exit_code == 0, r.output
    d = json.loads(r.stdout)
    assert set(d["ferrari_canny"]) >= {"l1", "linf", "length"} and d["ferrari_canny"]["length"] == 1.0
    assert d["syngrasp"]["blind_to"] == ["synergies", "units"]
    assert d["synergy_aware"]["internal_forces_dim"] == 1
    # two planar hard fingers, opposed normals, on the unit circle (contacts at (∓1, 0) from {B}):
    mu = 0.8
    assert d["ferrari_canny"]["l1"] == pytest.approx(mu / math.sqrt((1 + mu ** 2) * (2 + mu ** 2)), rel=1e-9)
    r = run("quality", CONFIGS / "human_syngrasp_example.yaml")     # no μ: SynGrasp's indices only, a note
    assert r.exit_code == 0 and "friction-based indices unavailable" in r.stdout


def test_batch_mu_columns(tmp_path):
    import graspkit

    d = _cfg("allegro_tripod.yaml")
    d["fmax"] = 10.0
    p = _write(tmp_path, "allegro.yaml", d)
    S = graspkit.load(p).linearization.S
    rng = np.random.default_rng(1)
    np.save(tmp_path / "c.npy", np.stack([S, S + 0.1 * rng.standard_normal(S.shape)]))
    out = tmp_path / "b.csv"
    r = run("batch", p, "--synergies", tmp_path / "c.npy", "--mu", "0.5", "--out", out)
    assert r.exit_code == 0, r.output
    import csv

    rows = list(csv.DictReader(out.open()))
    assert "mu_star" in rows[0] and "friction_margin" in rows[0]
    direct = json.loads(run("forces", p, "--mu", "0.5", "--format", "json").stdout)
    assert float(rows[0]["friction_margin"]) == pytest.approx(direct["optimal"]["margin"], rel=1e-6)
    assert float(rows[0]["mu_star"]) == pytest.approx(direct["mu_star"]["value"], rel=1e-5, abs=1e-9)
    r = run("batch", p, "--synergies", tmp_path / "c.npy", "--mu", "-1")
    assert r.exit_code == 2 and "--mu" in r.stderr


def test_view_friction_overlay(tmp_path):
    from graspkit.viz import scene_paths_in_html
    from graspkit.viz.friction import margin_color

    out = tmp_path / "scene.html"
    r = run("view", CONFIGS / "allegro_tripod.yaml", "--mu", "0.5", "--html", out)
    assert r.exit_code == 0, r.output
    paths = set(scene_paths_in_html(out.read_text()))
    for name in ("thumb", "index", "middle"):
        assert f"/meshcat/friction/cones/{name}" in paths and f"/meshcat/friction/forces/{name}" in paths
    assert "friction cones" in r.stdout
    assert margin_color(1.0, 1.0) == 0x00C828 and margin_color(-1.0, 1.0) == 0xDC0028
    r = run("view", CONFIGS / "allegro_tripod.yaml", "--mu", "0", "--html", out)
    assert r.exit_code == 2 and "--mu" in r.stderr
