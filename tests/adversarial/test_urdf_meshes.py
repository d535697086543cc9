"""Hostile URDFs and meshes: size limits before Pinocchio allocates, zero axes, urdfdom's stderr
folded into graspkit's one line, mesh embedding in view --html restricted (issue #13)."""

from __future__ import annotations

import base64
import os
from pathlib import Path

import pytest

from .harness import assert_one_line, binary_stl, digest, model_copy, run


def _chain_urdf(n: int, axis: str = "0 0 1") -> str:
    links = "".join(f'<link name="l{k}"/>' for k in range(n + 1))
    joints = "".join(f'<joint name="j{k}" type="revolute"><parent link="l{k}"/><child link="l{k + 1}"/>'
                     f'<origin xyz="0 0 0.01"/><axis xyz="{axis}"/>'
                     f'<limit lower="-1" upper="1" effort="1" velocity="1"/></joint>' for k in range(n))
    return f'<?xml version="1.0"?><robot name="chain">{links}{joints}</robot>'


def _config(tmp: Path, urdf_text: str, link: str = "l1", name: str = "hand.urdf") -> Path:
    (tmp / name).write_text(urdf_text)
    cfg = tmp / "g.yaml"
    cfg.write_text(f"hand: {name}\ncontacts: [{{link: {link}, point: [0, 0, 0], normal: [0, 0, 1]}}]\n"
                   "contact_stiffness: 100\njoint_stiffness: 1\n")
    return cfg


URDF_CASES = [
    ("joints_1000", _chain_urdf(1000), "l1", ["joints", "GRASPKIT_MAX_URDF_JOINTS"]),
    ("joints_5000", _chain_urdf(5000), "l1", ["GRASPKIT_MAX_URDF_JOINTS"]),
    ("zero_axis", _chain_urdf(2, "0 0 0"), "l1", ["axis", "zero"]),
    ("axis_text", _chain_urdf(2, "x y z"), "l1", ["axis xyz must be 3 numbers"]),
    ("axis_nan", _chain_urdf(2, "nan 0 1"), "l1", ["axis xyz must be 3 numbers"]),
    ("missing_child", _chain_urdf(2).replace('<child link="l2"/>', '<child link="nope"/>'), "l1",
     ["does not parse", "child link [nope]"]),
    ("two_roots", _chain_urdf(2).replace("</robot>", '<link name="orphan"/></robot>'), "l1", ["hand"]),
    ("not_xml", "<robot><link name='a'>", "a", ["does not parse"]),
    ("not_robot", "<?xml version='1.0'?><world/>", "a", ["expected <robot>"]),
    ("mimic_text_multiplier", _chain_urdf(2).replace('<axis xyz="0 0 1"/><limit', '<axis xyz="0 0 1"/>'
                                                      '<mimic joint="j0" multiplier="lots"/><limit', 1)
     , "l1", ["does not parse", "mimic"]),
    ("xxe", '<?xml version="1.0"?><!DOCTYPE r [<!ENTITY x SYSTEM "file:///etc/passwd">]><robot name="r">'
            '<link name="a">&x;</link></robot>', "a", ["hand"]),
    ("entity_bomb", '<?xml version="1.0"?><!DOCTYPE r [<!ENTITY a "aaaaaaaaaa">' + "".join(
        f'<!ENTITY {chr(98 + k)} "{("&" + chr(97 + k) + ";") * 10}">' for k in range(8))
     + ']><robot name="r"><link name="&i;"/></robot>', "a", ["hand"]),
]


@pytest.mark.parametrize("case,text,link,parts", URDF_CASES, ids=[c[0] for c in URDF_CASES])
def test_hostile_urdf(tmp_path, case, text, link, parts):
    cfg = _config(tmp_path, text, link)
    before = digest([tmp_path])
    res = run(["validate", cfg])
    assert_one_line(res, "g.yaml", *parts)
    assert "at line" not in res.err and "urdfdom/" not in res.err      # no raw urdfdom lines leak
    assert digest([tmp_path]) == before


def test_joint_limit_can_be_raised(tmp_path):
    cfg = _config(tmp_path, _chain_urdf(250), "l250")
    assert_one_line(run(["validate", cfg]), "GRASPKIT_MAX_URDF_JOINTS=250")
    res = run(["validate", cfg], env={"GRASPKIT_MAX_URDF_JOINTS": 300})
    assert res.rc == 0, res.err


def test_urdf_byte_limit(tmp_path):
    cfg = _config(tmp_path, _chain_urdf(3))
    assert_one_line(run(["validate", cfg], env={"GRASPKIT_MAX_URDF_BYTES": 100}), "GRASPKIT_MAX_URDF_BYTES")


# --- meshes in view --html -------------------------------------------------------------------------
SECRET = b"root:x:0:0:root:/root:/bin/bash\nsecret-token-0123456789\n"


def _html_has(html: str, data: bytes) -> bool:
    """Whether ``data`` appears in the page (raw, or inside a base64 msgpack payload)."""
    import re

    import umsgpack

    if data.decode(errors="ignore") in html:
        return True
    for b64 in re.findall(r"data:application/octet-binary;base64,([A-Za-z0-9+/=]+)", html):
        blob = base64.b64decode(b64)
        if data in blob or data in str(umsgpack.unpackb(blob)).encode(errors="ignore"):
            return True
    return False


@pytest.mark.parametrize("case", ["symlink_obj", "dotdot", "absolute", "file_uri", "text_as_stl", "passwd_as_dae",
                                  "symlinked_folder"])
def test_html_embeds_only_meshes_under_the_urdf(tmp_path, case):
    outside = tmp_path / "outside"
    outside.mkdir()
    secret = outside / "secret.txt"
    secret.write_bytes(SECRET)
    mesh = {"symlink_obj": "leak.obj", "dotdot": "../outside/secret.stl", "absolute": str(outside / "secret.stl"),
            "file_uri": f"file://{outside / 'secret.stl'}", "text_as_stl": "fake.stl", "passwd_as_dae": "fake.dae",
            "symlinked_folder": "sub/secret.stl"}[case]
    (outside / "secret.stl").write_bytes(SECRET)
    cfg = model_copy(tmp_path, mesh=mesh)
    model = tmp_path / "model"
    if case == "symlink_obj":
        (model / "leak.obj").unlink()
        (model / "leak.obj").symlink_to(secret)
    if case in ("text_as_stl", "passwd_as_dae"):
        (model / mesh).write_bytes(SECRET)              # replaces the valid STL model_copy wrote
    if case == "symlinked_folder":
        (model / "sub").symlink_to(outside)
    out = tmp_path / "scene.html"
    before = digest([tmp_path])
    res = run(["view", cfg, "--html", out])
    assert res.rc == 0, res.err
    assert "mesh skipped" in res.out and "palm" in res.out                       # says what was skipped
    html = out.read_text()
    assert not _html_has(html, b"secret-token-0123456789")
    after = digest([tmp_path])
    after.pop(str(out))
    assert after == before


def test_html_embeds_a_real_mesh(tmp_path):
    cfg = model_copy(tmp_path, mesh="palm.stl")
    out = tmp_path / "scene.html"
    res = run(["view", cfg, "--html", out])
    assert res.rc == 0 and "mesh skipped" not in res.out, res.out
    assert _html_has(out.read_text(), binary_stl(2)[84:120])


@pytest.mark.parametrize("attr,value", [("rgba", "red green blue 1"), ("rgba", "1 0 0"), ("xyz", "a b c"),
                                        ("radius", "wide")])
def test_bad_visual_attributes_are_warnings(tmp_path, attr, value):
    """URDF attributes the viewer cannot read: the default is drawn and the warning says so (a correct result)."""
    cfg = model_copy(tmp_path, mesh=None)
    urdf = tmp_path / "model" / "hand.urdf"
    text = urdf.read_text()
    text = {"rgba": lambda t: t.replace('rgba="0.6 0.6 0.65 1"', f'rgba="{value}"'),
            "xyz": lambda t: t.replace('<origin xyz="0 0.5 0" rpy="-1.57079632679 0 0"/>',
                                       f'<origin xyz="{value}" rpy="-1.57079632679 0 0"/>', 1),
            "radius": lambda t: t.replace('radius="0.05"', f'radius="{value}"', 1)}[attr](text)
    urdf.write_text(text)
    out = tmp_path / "s.html"
    res = run(["view", cfg, "--html", out])
    assert res.rc == 0, res.err
    assert value in res.out and "default" in res.out and out.stat().st_size > 100_000
