"""The fast paths of loading a config (issue #14): the one-pass YAML reader against the full reader,
and the per-process cache of parsed URDFs (keyed by the file's state) against a fresh parse."""

from __future__ import annotations

import math
import os
import random
import shutil
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from graspkit.exceptions import GraspkitError, LimitError
from graspkit.io import yaml_reader as yr
from graspkit.kinematics import hand as hand_mod
from graspkit.kinematics.hand import Hand

ROOT = Path(__file__).resolve().parents[1]
MODELS = ROOT / "graspkit" / "models"


# ------------------------------------------------------------------------------------------------
# YAML: the one-pass reader gives what the full reader gives, on every text
def _read(fn, text):
    try:
        return "ok", fn(text, "f.yaml")
    except GraspkitError as err:
        return "error", str(err)


def _same(a, b) -> bool:
    """Equal values of equal types, dict keys in the same order (NaN equal to NaN)."""
    if type(a) is not type(b):
        return False
    if isinstance(a, float):
        return a == b or (math.isnan(a) and math.isnan(b))
    if isinstance(a, dict):
        return ([type(k) for k in a] == [type(k) for k in b] and list(a) == list(b)
                and all(_same(a[k], b[k]) for k in a))
    if isinstance(a, list):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b))
    return a == b


SNIPPETS = [
    "", "---\n", "~", "a", "42\n", "a: 1\na: 2", "1: a\n01: b", "1: a\n1.0: b", "? [a]\n: 1", "a: &x 1\nb: *x",
    "a: !!str 1", "a: !foo 1", "<<: {a: 1}", "a: 2001-12-14", "a: 1:30", "a: 1_000", "=: 1",
    "a: 0o17\nb: 0x1F\nc: 010\nd: +5\ne: -0", "a: .inf\nb: -.Inf\nc: .NaN\nd: 1e3\ne: .5\nf: 5.",
    "a: yes\nb: No\nc: on\nd: OFF\ne: null\nf: Null\ng: ~\nh:", "a: '1'\nb: \"x\"\nc: |\n  t\n",
    "- a\n- [1, 2]\n- {b: c}", "--- 1\n--- 2", "a: [1, 2", "a: b: c", "\t- a", "a: \x07", "a: " + "9" * 101,
    "a: " + "9" * 100, "%YAML 1.1\n---\na: 1", "{a: 1, a: 2}", "a:\n  b:\n    c: [1, {d: .nan}]",
    "[" * 30 + "1" + "]" * 30, ".nan: 1\n.nan: 2", "true: 1\nyes: 2", "null: 1\n~: 2", "a: 1\n...\n",
    "a: -.5e-3\nb: +1.", "a: 12:30:45", "a: 0b101", "a: 1.2.3", "hand: " + "[" * 600 + "]" * 600 + "\n",
]


def _random_texts(n: int, seed: int = 14) -> list[str]:
    rng = random.Random(seed)
    atoms = ["1", "-2", "3.5", "1e-6", ".inf", "yes", "x", "'q'", "null", "~", "0x1F", "0o7", "1_0", "2020-01-01",
             "1:2", "a b", '"s"', "[1, 2]", "{k: v}", "", "&a 1", "*a", "!!float 1"]
    keys = ["a", "b", "c", "1", "01", "1.0", "yes", "true", "x", "'a'", "k1", "k2", "k3", "k4"]
    out = []
    for _ in range(n):
        lines = []
        for _ in range(rng.randint(1, 8)):
            key = rng.choice(keys)
            if rng.random() < 0.3:
                lines.append(f"{key}:")
                lines += [f"  - {rng.choice(atoms)}" for _ in range(rng.randint(1, 3))]
            else:
                lines.append(f"{key}: {rng.choice(atoms)}")
        out.append("\n".join(lines) + "\n")
    return out


def _corpus() -> list[str]:
    files = sorted((ROOT / "configs").glob("*.yaml")) + sorted((ROOT / "tests" / "bad_configs").glob("*.yaml"))
    from adversarial.test_config_inputs import CASES

    return ([f.read_text(encoding="utf-8", errors="replace") for f in files] + SNIPPETS
            + [t for _, t, _ in CASES if t is not None] + _random_texts(1500))


@pytest.mark.skipif(not yr.HAVE_LIBYAML, reason="the one-pass reader needs libyaml")
def test_one_pass_yaml_agrees_with_the_full_reader():
    texts = _corpus()
    plain = 0
    for text in texts:
        fast, full = _read(yr.loads_yaml, text), _read(yr.loads_yaml_full, text)
        assert fast[0] == full[0], (text[:200], fast, full)
        assert _same(fast[1], full[1]) if fast[0] == "ok" else fast[1] == full[1], (text[:200], fast, full)
        plain += yr._plain_document(text) is not yr._NOT_PLAIN
    assert 300 < plain < len(texts) - 300        # both paths are exercised


@pytest.mark.skipif(not yr.HAVE_LIBYAML, reason="the one-pass reader needs libyaml")
def test_bundled_configs_take_the_one_pass_reader():
    for cfg in sorted((ROOT / "configs").glob("*.yaml")):
        assert yr._plain_document(cfg.read_text(encoding="utf-8")) is not yr._NOT_PLAIN, cfg.name


@pytest.mark.parametrize("text", ["a: 1\nb: {c: [1, 2]}\n", "[" * 10 + "]" * 10 + "\n"])
def test_one_pass_yaml_keeps_the_limits(monkeypatch, text):
    monkeypatch.setenv("GRASPKIT_MAX_YAML_DEPTH", "1")
    with pytest.raises(LimitError, match="GRASPKIT_MAX_YAML_DEPTH"):
        yr.loads_yaml(text, "f.yaml")
    monkeypatch.setenv("GRASPKIT_MAX_YAML_DEPTH", "100")
    monkeypatch.setenv("GRASPKIT_MAX_YAML_NODES", "3")
    with pytest.raises(LimitError, match="GRASPKIT_MAX_YAML_NODES"):
        yr.loads_yaml(text, "f.yaml")


# ------------------------------------------------------------------------------------------------
# URDF: a cached load is a fresh, independent hand equal to one built from a new parse
def _fresh(path: Path, name: str) -> Hand:
    root = hand_mod._parse_urdf(path)
    return Hand(pin.buildModelFromUrdf(str(path)), name=name, urdf_path=path, mimics=hand_mod._mimics(root, path))


def _state(h: Hand) -> dict:
    out = {}
    for k, v in vars(h).items():
        if k in ("model", "data"):
            continue
        out[k] = v.tolist() if isinstance(v, np.ndarray) else v
    return out


def test_cached_hand_equals_a_fresh_parse_and_is_independent():
    path = MODELS / "human_paradigmatic" / "hand.urdf"
    a, b = Hand.load("human_paradigmatic"), Hand.load("human_paradigmatic")
    assert a.model is b.model                              # parsed once
    fresh = _fresh(path, "human_paradigmatic")
    sa, sf = _state(a), _state(fresh)
    for k in ("mesh_files", "load_warnings", "package_dirs"):   # set by load, not by the constructor
        sa.pop(k), sf.pop(k)
    assert sa == sf
    assert a.data is not b.data and a.q is not b.q and a.S_m is not b.S_m
    a.set_configuration({a.joint_names[0]: 0.3})
    assert b.z[0] == b.z_default[0] and a.z[0] == 0.3     # posing one does not pose the other
    a.moving_link_joint(a.link_names[-1])
    assert b._link_joints == {}


def test_edited_urdf_is_parsed_again(tmp_path):
    src = MODELS / "paper_precision" / "hand.urdf"
    path = tmp_path / "hand.urdf"
    shutil.copy(src, path)
    first = Hand.load(str(path))
    assert Hand.load(str(path)).model is first.model
    text = path.read_text()
    assert 'lower="-3.14159"' in text
    st = os.stat(path)
    path.write_text(text.replace('lower="-3.14159"', 'lower="-2.00000"', 1))      # same size
    os.utime(path, ns=(st.st_atime_ns, st.st_mtime_ns + 10 ** 9))
    second = Hand.load(str(path))
    assert second.model is not first.model                  # another file state: a new parse
    assert np.isclose(second.lower, -2.0).sum() == 1 and not np.isclose(first.lower, -2.0).any()


def test_limits_are_checked_on_a_cached_load(monkeypatch):
    Hand.load("paper_power")
    monkeypatch.setenv("GRASPKIT_MAX_URDF_JOINTS", "1")
    with pytest.raises(LimitError, match="GRASPKIT_MAX_URDF_JOINTS"):
        Hand.load("paper_power")


def test_base_placement_does_not_move_the_cached_model():
    plain = Hand.load("paper_precision")
    M = np.eye(4)
    M[:3, 3] = [0.1, 0.2, 0.3]
    moved = Hand.load("paper_precision", base_placement=M)
    assert moved.model is not plain.model
    again = Hand.load("paper_precision")
    assert again.model is plain.model
    fid = plain.link_frame_id(plain.link_names[-1])
    np.testing.assert_allclose(again.link_placement(plain.link_names[-1])[:3, 3],
                               _fresh(MODELS / "paper_precision" / "hand.urdf", "p").link_placement(
                                   plain.link_names[-1])[:3, 3], atol=0)
    np.testing.assert_allclose(moved.link_placement(plain.link_names[-1])[:3, 3] - M[:3, 3],
                               again.link_placement(plain.link_names[-1])[:3, 3], atol=1e-12)
    assert fid == moved.link_frame_id(plain.link_names[-1])


# ------------------------------------------------------------------------------------------------
# collision geometry of the URDF: shared between loads of one file state, rebuilt when a mesh changes
_URDF_WITH_MESH = """<?xml version="1.0"?>
<robot name="probe">
  <link name="palm"/>
  <joint name="j1" type="revolute">
    <parent link="palm"/><child link="tip"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
  <link name="tip">
    <collision><origin xyz="1 0 0" rpy="0 0 0"/><geometry><mesh filename="tet.stl"/></geometry></collision>
  </link>
</robot>
"""


def _tetrahedron(scale: float) -> str:
    v = scale * np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], dtype=float)
    faces = [(0, 2, 1), (0, 1, 3), (0, 3, 2), (1, 2, 3)]
    out = ["solid tet"]
    for f in faces:
        a, b, c = v[list(f)]
        n = np.cross(b - a, c - a)
        n /= np.linalg.norm(n)
        out += [f"facet normal {n[0]:.6f} {n[1]:.6f} {n[2]:.6f}", "outer loop",
                *[f"vertex {p[0]:.6f} {p[1]:.6f} {p[2]:.6f}" for p in (a, b, c)], "endloop", "endfacet"]
    return "\n".join(out + ["endsolid tet", ""])


def _gap(hand, point) -> float:
    from graspkit.kinematics.geometry import hand_geometry, object_geometry, nearest_pair

    g = np.eye(4)
    g[:3, 3] = point
    return nearest_pair(hand_geometry(hand), "tip", object_geometry({"type": "sphere", "radius": 0.1}, g)).gap


def test_collision_geometry_is_shared_and_follows_the_mesh_file(tmp_path):
    from graspkit.kinematics.geometry import hand_geometry

    (tmp_path / "hand.urdf").write_text(_URDF_WITH_MESH)
    mesh = tmp_path / "tet.stl"
    mesh.write_text(_tetrahedron(0.1))
    a, b = Hand.load(str(tmp_path / "hand.urdf")), Hand.load(str(tmp_path / "hand.urdf"))
    ga, gb = hand_geometry(a), hand_geometry(b)
    assert ga.model.geometryObjects[0].geometry is gb.model.geometryObjects[0].geometry     # built once
    assert ga.by_link == gb.by_link == {"tip": [0]} and ga.hand is a and gb.hand is b
    point = [1.3, 0.0, 0.0]                    # the sphere's centre on the x axis beyond the mesh
    assert _gap(a, point) == pytest.approx(0.3 - 0.1 - 0.1, abs=1e-6)       # (STL stores float32)
    st = os.stat(mesh)
    mesh.write_text(_tetrahedron(0.15))           # the same mesh file, larger
    os.utime(mesh, ns=(st.st_atime_ns, st.st_mtime_ns + 10 ** 9))
    c = Hand.load(str(tmp_path / "hand.urdf"))
    assert c.model is a.model                     # the URDF did not change
    assert hand_geometry(c).model.geometryObjects[0].geometry is not ga.model.geometryObjects[0].geometry
    assert _gap(c, point) == pytest.approx(0.3 - 0.15 - 0.1, abs=1e-6)


# ------------------------------------------------------------------------------------------------
# synergy CSV files: parsed once per file state, every caller gets its own arrays
def test_synergy_csv_is_read_again_after_an_edit(tmp_path):
    from graspkit.config.files import read_matrix_file

    path = tmp_path / "s.csv"
    path.write_text("j1,1.0,2.0\nj2,3.0,4.0\n")
    a, names = read_matrix_file(path, "c.yaml", "synergies.file")
    b, _ = read_matrix_file(path, "c.yaml", "synergies.file")
    assert names == ["j1", "j2"] and a.tolist() == [[1.0, 2.0], [3.0, 4.0]] and a is not b
    a[0, 0] = 99.0
    names.append("x")
    again, names2 = read_matrix_file(path, "c.yaml", "synergies.file")
    assert again[0, 0] == 1.0 and names2 == ["j1", "j2"]        # the caller's changes do not leak
    st = os.stat(path)
    path.write_text("j1,5.0,6.0\nj2,7.0,8.0\n")                   # same size
    os.utime(path, ns=(st.st_atime_ns, st.st_mtime_ns + 10 ** 9))
    assert read_matrix_file(path, "c.yaml", "synergies.file")[0].tolist() == [[5.0, 6.0], [7.0, 8.0]]
    path.write_text("j1,nan,6.0\nj2,7.0,8.0\n")
    with pytest.raises(GraspkitError, match="NaN or inf"):
        read_matrix_file(path, "c.yaml", "synergies.file")
