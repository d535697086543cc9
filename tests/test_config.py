"""The YAML schema, the loader and the Python API (issue #4)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import yaml

import graspkit
from graspkit.config.schema import GraspConfig, json_schema, load_config, validate_mapping
from graspkit.exceptions import ArgumentError, ConfigError

ROOT = Path(__file__).resolve().parents[1]
CONFIGS = ROOT / "configs"
PRECISION = yaml.safe_load((CONFIGS / "paper_precision.yaml").read_text())


def _cfg(tmp_path, data, name="g.yaml") -> Path:
    p = tmp_path / name
    p.write_text(yaml.safe_dump(data, sort_keys=False))
    return p


def _precision(tmp_path, **changes) -> dict:
    d = json.loads(json.dumps(PRECISION))
    d["hand"] = str(ROOT / "graspkit" / "models" / "paper_precision" / "hand.urdf")
    d.update(changes)
    return d


def test_every_field_documented_with_units():
    schema = json_schema()
    assert schema["title"] == "graspkit grasp configuration"
    missing = []

    def walk(props, where):
        for k, v in props.items():
            if not v.get("description"):
                missing.append(f"{where}.{k}")

    walk(schema["properties"], "root")
    for name, d in schema["$defs"].items():
        walk(d.get("properties", {}), name)
        assert d.get("additionalProperties") is False, name
    assert not missing, missing
    text = json.dumps(schema)
    for unit in ("[m]", "[N/m]", "N*m/rad", "[rad"):
        assert unit in text


def test_all_shipped_configs_validate():
    paths = sorted(CONFIGS.glob("*.yaml")) + sorted((CONFIGS / "open").glob("*.yaml"))
    assert len(paths) >= 20                        # 13 bundled grasps + 7 open postures of graspkit close
    for p in paths:
        cfg = load_config(p)
        assert isinstance(cfg, GraspConfig)
        assert cfg.name, f"{p.name}: a bundled config says what it is (name:)"


@pytest.mark.parametrize("name,shape,nullity", [
    ("paper_precision", (23, 30), 7), ("paper_precision_synergy", (29, 33), 4),
    ("paper_power", (43, 54), 11), ("paper_power_synergy", (53, 57), 4)])
def test_api_fgm_sizes(name, shape, nullity):
    g = graspkit.load(CONFIGS / f"{name}.yaml")
    s = g.system()
    assert s.shape == shape and s.shape[1] - s.shape[0] == nullity


def test_api_analysis_and_response():
    g = graspkit.load(CONFIGS / "paper_precision_synergy.yaml")
    res = g.analyze()
    d = res.to_dict()
    np.testing.assert_allclose(d["compliance"], [[0.5129, 0, 0.2335], [0, 0.0588, 0], [0.1539, 0, 0.1314]], atol=1e-4)
    assert d["fgm"] == {**d["fgm"], "shape": [29, 33], "nullity": 4, "inputs": ["w", "sigma_r"]}
    assert d["subspaces"]["pure_squeeze"]["dim"] == 1 and d["subspaces"]["external_structural"]["dim"] == 2
    assert d["internal_forces"]["dim"] == 1
    json.dumps(d, allow_nan=False)
    assert "29" in res._repr_markdown_() and "graspkit analysis" in str(res)
    r = g.respond(sigma_r=[1.0])
    np.testing.assert_allclose(r["f"], [0.9039, 0, -0.9039, 0], atol=1e-4)
    assert np.abs(r["u"]).max() < 1e-5
    assert "sigma_r" in repr(r) and "| `f` |" in r._repr_markdown_()
    assert "GraspProblem" in repr(g) and g.linearization.c == 4


def test_respond_rejects_non_input_with_advice():
    g = graspkit.load(CONFIGS / "paper_precision_synergy.yaml")
    with pytest.raises(ArgumentError, match="--inputs"):
        g.respond(u=[1, 0, 0])
    r = g.respond(inputs=["u", "sigma_r"], u=[0.001, 0, 0])      # stiffness-type question
    assert abs(r["u"][0] - 0.001) < 1e-15


def test_config_inputs_override(tmp_path):
    p = _cfg(tmp_path, _precision(tmp_path, inputs=["u", "q_r"]))
    g = graspkit.load(p)
    assert g.system().inputs == ("u", "q_r")
    # kinematic displacement (eq. 70): du = (0.001, 0, 0) with f = 0 needs dq_r too; here q_r = 0:
    r = g.respond(u=[0.001, 0, 0])
    assert r["w"].shape == (3,)
    d = g.analyze().to_dict()                                   # properties use the default inputs
    assert d["fgm"]["inputs"] == ["u", "q_r"] and d["properties_inputs"] == ["w", "q_r"]


def test_squeeze_preload_is_balanced_and_internal(tmp_path):
    d = _precision(tmp_path)
    d["preload"] = {"squeeze": 2.0, "external_wrench": [0.0, -2.0, 0.0]}
    for c in d["contacts"]:
        c["normal"] = [1.0, 0.0, 0.0] if c["name"] == "c1" else [-1.0, 0.0, 0.0]
    g = graspkit.load(_cfg(tmp_path, d))
    b = g.built
    G = g.linearization.G
    assert b.balance_error < 1e-12
    np.testing.assert_allclose(G @ b.preload + b.external_wrench, 0, atol=1e-12)
    assert b.preload_source == "squeeze"


def test_preload_list_forms(tmp_path):
    a = _precision(tmp_path)
    a["preload"] = {"forces": [[1, 1], [-1, 1]], "external_wrench": [0, -2, 0]}
    b = _precision(tmp_path)
    b["preload"] = {"forces": [1, 1, -1, 1], "external_wrench": [0, -2, 0]}
    fa = graspkit.load(_cfg(tmp_path, a, "a.yaml")).built.preload
    fb = graspkit.load(_cfg(tmp_path, b, "b.yaml")).built.preload
    np.testing.assert_array_equal(fa, fb)
    np.testing.assert_array_equal(fa, [1, 1, -1, 1])


def test_joint_stiffness_forms(tmp_path):
    d = _precision(tmp_path, joint_stiffness={"j1": 5.0, "default": 10.0})
    Kq = graspkit.load(_cfg(tmp_path, d)).built.Kq
    np.testing.assert_array_equal(np.diag(Kq), [5, 10, 10, 10])
    d = _precision(tmp_path, joint_stiffness=[1, 2, 3, 4])
    np.testing.assert_array_equal(np.diag(graspkit.load(_cfg(tmp_path, d)).built.Kq), [1, 2, 3, 4])


@pytest.mark.parametrize("kind", ["npy", "csv", "csv_named"])
def test_synergy_files(tmp_path, kind):
    S = np.array([[-0.2866], [0.0034], [0.2866], [-0.0034]])
    if kind == "npy":
        np.save(tmp_path / "S.npy", S)
        f = "S.npy"
    elif kind == "csv":
        (tmp_path / "S.csv").write_text("\n".join(f"{x:.4f}" for x in S[:, 0]) + "\n")
        f = "S.csv"
    else:       # first column names the joints, rows in any order
        (tmp_path / "S.csv").write_text("j3,0.2866\nj1,-0.2866\nj2,0.0034\nj4,-0.0034\n")
        f = "S.csv"
    d = _precision(tmp_path, actuation="soft_synergy", synergies={"file": f, "stiffness": 10.0})
    g = graspkit.load(_cfg(tmp_path, d))
    np.testing.assert_allclose(g.linearization.S, S)
    r = g.respond(sigma_r=[1.0])
    np.testing.assert_allclose(r["f"], [0.9039, 0, -0.9039, 0], atol=1e-4)


def test_shipped_synergy_set_santello(tmp_path):
    d = {
        "hand": str(ROOT / "graspkit" / "models" / "human_paradigmatic" / "hand.urdf"),
        "joints": yaml.safe_load((ROOT / "graspkit" / "models" / "human_paradigmatic" / "mean_posture.yaml").read_text())["qm_by_joint"],
        "contacts": [{"name": n, "link": f"{n}_tip", "point": [0, 0, 0], "normal": [0, 0, 1]}
                     for n in ("thumb", "index", "middle")],
        "contact_stiffness": 1000.0,
        "joint_stiffness": 1.0,
        "actuation": "soft_synergy",
        "synergies": {"set": "santello", "count": 4, "stiffness": 1.0},
    }
    g = graspkit.load(_cfg(tmp_path, d))
    S = g.built.S
    full = np.loadtxt(ROOT / "graspkit" / "models" / "human_paradigmatic" / "santello_synergies.csv", delimiter=",")
    assert S.shape == (20, 4)
    np.testing.assert_array_equal(S, full[:, :4])
    d["synergies"] = {"set": "nope"}
    with pytest.raises(ConfigError, match="available: santello"):
        graspkit.load(_cfg(tmp_path, d, "b.yaml"))


def test_unknown_key_suggestion_and_path():
    d = json.loads(json.dumps(PRECISION))
    d["object"]["pose"]["positon"] = d["object"]["pose"].pop("position")
    with pytest.raises(ConfigError) as ei:
        validate_mapping(d, "f.yaml")
    assert ei.value.field == "object.pose.positon"
    assert "did you mean 'position'" in str(ei.value)
    assert str(ei.value).startswith("f.yaml: object.pose.positon: ")


def test_allegro_tripod_config():
    g = graspkit.load(CONFIGS / "allegro_tripod.yaml")
    lin = g.linearization
    assert lin.nq == 16 and lin.c == 9 and lin.ns == 2
    # contacts sit on a sphere of radius 0.0399 m around the object frame origin
    p = lin.reference.contact_positions_world - lin.reference.object_pose[:3, 3]
    np.testing.assert_allclose(np.linalg.norm(p, axis=1), 0.0399, atol=2e-4)
    # normals (contact frame z) point to the centre
    for k, R in enumerate(lin.reference.contact_rotations_world):
        assert R[:, 2] @ (-p[k] / np.linalg.norm(p[k])) > 0.999
    assert g.built.balance_error < 1e-9
    assert g.hand.configuration()["joint_12.0"] >= g.hand.lower[g.hand.joint_names.index("joint_12.0")]


def test_docs_cover_every_field():
    """docs/config.md documents every field of the schema (kept in sync)."""
    from graspkit.config.schema import (ContactConfig, DisturbanceConfig, ObjectConfig, PoseConfig, PreloadConfig,
                                        ShapeConfig, SynergyConfig)

    text = (ROOT / "docs" / "config.md").read_text()
    for cls, prefix in [(GraspConfig, ""), (ContactConfig, "contacts[i]."), (ObjectConfig, "object."),
                        (PoseConfig, "object.pose."), (ShapeConfig, "object.shape."), (PreloadConfig, "preload."),
                        (SynergyConfig, "synergies."), (DisturbanceConfig, "disturbances.")]:
        for name in cls.model_fields:
            assert f"`{prefix}{name}`" in text, f"{prefix}{name} missing from docs/config.md"
    report = (ROOT / "docs" / "report.md").read_text()
    d = graspkit.load(CONFIGS / "paper_precision.yaml").analyze().to_dict()
    for key in d:
        assert f"`{key}`" in report, f"report key {key} missing from docs/report.md"


def test_stiffness_matrix_checked_at_its_field():
    """A non-SPD stiffness matrix fails in the schema, at its field (linearization.check_stiffness)."""
    for K, problem in (([[1, 2], [0, 1]], "symmetric"), ([[1, 0], [0, -1]], "positive definite")):
        d = json.loads(json.dumps(PRECISION))
        d["joint_stiffness"] = K
        with pytest.raises(ConfigError) as ei:
            validate_mapping(d, "f.yaml")
        assert ei.value.field == "joint_stiffness" and problem in str(ei.value)
    d = json.loads(json.dumps(PRECISION))
    d["object"]["pose"]["rotation"] = [[1, 0, 0], [0, 1, 0], [0, 0, -1]]          # det -1
    with pytest.raises(ConfigError, match="proper rotation") as ei:
        validate_mapping(d, "f.yaml")
    assert ei.value.field == "object.pose.rotation"
