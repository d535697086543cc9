"""`graspkit close`, contacts found on the surfaces in configs, and the bundled grasps made from geometry."""

from __future__ import annotations

import json
import os
import warnings
from pathlib import Path

import numpy as np
import pytest
import yaml
from typer.testing import CliRunner

import graspkit
from graspkit.cli import app

ROOT = Path(__file__).resolve().parents[1]
OPEN = ROOT / "configs" / "open"
BUNDLED = sorted(p.stem for p in OPEN.glob("*.yaml"))


def run(*args, cwd=ROOT):
    old = os.getcwd()
    os.chdir(cwd)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return CliRunner().invoke(app, [str(a) for a in args])
    finally:
        os.chdir(old)


def analyze_json(path) -> dict:
    res = run("analyze", path, "--format", "json")
    assert res.exit_code == 0, res.output
    return json.loads(res.stdout)


def _pose(obj: dict) -> np.ndarray:
    from graspkit.config.schema import PoseConfig

    pc = PoseConfig(**obj["pose"])
    g = np.eye(4)
    if pc.rotation_matrix() is not None:
        g[:3, :3] = pc.rotation_matrix()
    g[:3, 3] = pc.position
    return g


def analytic(shape: dict, g: np.ndarray, p: np.ndarray) -> tuple[float, np.ndarray]:
    """Signed distance of a world point from a primitive's surface and the inward normal there
    (independent closed forms: sphere, circle, cylinder side/cap, box face)."""
    R, c = g[:3, :3], g[:3, 3]
    b = R.T @ (p - c)
    t = shape["type"]
    if t == "sphere":
        return np.linalg.norm(b) - shape["radius"], R @ (-b / np.linalg.norm(b))
    if t in ("circle", "cylinder"):
        rho = np.hypot(b[0], b[1])
        h = shape["length"] / 2 if t == "cylinder" else np.inf
        if abs(abs(b[2]) - h) < 1e-9:
            return 0.0, R @ np.array([0, 0, -np.sign(b[2])])
        return rho - shape["radius"], R @ (-np.array([b[0], b[1], 0]) / rho)
    if t == "box":
        h = 0.5 * np.asarray(shape["size"])
        k = int(np.argmin(np.abs(np.abs(b) - h)))
        return abs(b[k]) - h[k], R @ (-np.sign(b[k]) * np.eye(3)[k])
    raise AssertionError(t)


@pytest.mark.parametrize("name", BUNDLED)
def test_bundled_grasp_contacts_on_both_surfaces(name):
    """Every bundled grasp made from geometry: each contact used by the analysis is within 0.1 mm
    of the object's surface (independent closed form) and of its link's collision surface, and its
    normal is the analytic inward normal to 1e-6."""
    from graspkit.config.build import build_grasp
    from graspkit.config.schema import load_config
    from graspkit.kinematics.geometry import point_distances

    path = ROOT / "configs" / f"{name}.yaml"
    rep = analyze_json(path)
    data = yaml.safe_load(path.read_text())
    g = _pose(data["object"])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        built = build_grasp(load_config(path), path)
    assert len(rep["contacts"]) == len(data["contacts"]) >= 2
    for c in rep["contacts"]:
        p = np.asarray(c["point"])
        d, n = analytic(data["object"]["shape"], g, p)
        assert abs(d) < 1e-4, (c["name"], d)
        assert abs(c["gap"]) < 1e-4
        assert np.linalg.norm(np.asarray(c["normal"]) - n) < 1e-6, (c["name"], c["normal"], n)
        d_link, d_obj = point_distances(built.scene.hand, c["link"], built.scene.obj, p)
        assert d_link < 1e-4 and d_obj < 1e-4
    assert not [w for w in rep["warnings"] if "given point" in w]


@pytest.mark.parametrize("name", BUNDLED)
def test_bundled_grasp_is_what_close_makes(name, tmp_path):
    """Closing the open posture again reproduces the bundled config (joints to 1e-9), and the
    written file is accepted by analyze with the same contacts (round trip)."""
    res = run("close", OPEN / f"{name}.yaml", "--format", "json", "--out", tmp_path / "closed.yaml")
    assert res.exit_code == 0, res.output
    out = json.loads(res.stdout)
    assert set(out) == {"joints", "sigma", "contacts", "stopped"}
    assert all(set(c) == {"name", "link", "point", "normal", "gap"} for c in out["contacts"])
    bundled = yaml.safe_load((ROOT / "configs" / f"{name}.yaml").read_text())
    for j, v in out["joints"].items():
        assert abs(bundled["joints"][j] - v) < 1e-9, j
    rep = analyze_json(tmp_path / "closed.yaml")
    for a, b in zip(out["contacts"], rep["contacts"]):
        assert a["name"] == b["name"]
        assert np.linalg.norm(np.subtract(a["point"], b["point"])) < 1e-9
        assert np.linalg.norm(np.subtract(a["normal"], b["normal"])) < 1e-9
    head = (tmp_path / "closed.yaml").read_text().splitlines()[0]
    assert head.startswith("# Made by `graspkit close")


def test_paper_precision_closes_onto_section_9_1():
    """The closed paper hand is the sec. 9.1 grasp: q = 0, and the same analysis as the
    hand-typed paper_precision_synergy.yaml up to the contact frames' rotation (subspace dims)."""
    closed = yaml.safe_load((ROOT / "configs" / "paper_precision_close.yaml").read_text())
    assert max(abs(v) for v in closed["joints"].values()) < 1e-6
    a = analyze_json(ROOT / "configs" / "paper_precision_close.yaml")
    b = analyze_json(ROOT / "configs" / "paper_precision_synergy.yaml")
    dims = lambda r: {k: v["dim"] for k, v in r["subspaces"].items() if isinstance(v, dict) and "dim" in v}
    assert dims(a) == dims(b)
    assert a["fgm"]["nullity"] == b["fgm"]["nullity"]
    pa = np.array([c["point"] for c in a["contacts"]])
    assert np.allclose(pa, [[0.5, 1 + np.sqrt(3) / 2, 0], [2.5, 1 + np.sqrt(3) / 2, 0]], atol=1e-6)


def test_g1_hand_alone_has_no_redundant_motions():
    rep = analyze_json(ROOT / "configs" / "g1_dex3_tripod.yaml")
    assert rep["model"]["sizes"]["nq"] == 7
    assert rep["subspaces"]["redundant"]["dim"] == 0


def _write(tmp_path, data, name="g.yaml") -> Path:
    p = tmp_path / name
    p.write_text(yaml.safe_dump(data, sort_keys=False))
    return p


def _paper_open() -> dict:
    data = yaml.safe_load((OPEN / "paper_precision_close.yaml").read_text())
    data["hand"] = "paper_precision"
    return data


def test_link_frame_contact_moves_with_its_link(tmp_path):
    """Changing a joint of the closed config moves the link-frame contact rigidly with its link."""
    from graspkit.kinematics.hand import Hand

    closed = yaml.safe_load((ROOT / "configs" / "allegro_tripod.yaml").read_text())
    hand = Hand.load("allegro_right_hand")
    before = {c["name"]: c for c in analyze_json(ROOT / "configs" / "allegro_tripod.yaml")["contacts"]}
    hand.set_configuration(closed["joints"])
    g0 = hand.link_placement("link_3.0_tip")
    closed["joints"]["joint_1.0"] += 0.3
    closed["object"]["shape"] = {"type": "none"}         # the moved contact is off the sphere now
    p = _write(tmp_path, closed)
    after = {c["name"]: c for c in analyze_json(p)["contacts"]}
    hand.set_configuration(closed["joints"])
    g1 = hand.link_placement("link_3.0_tip")
    M = g1 @ np.linalg.inv(g0)
    pi = np.asarray(before["index"]["point"])
    assert np.linalg.norm(M[:3, :3] @ pi + M[:3, 3] - after["index"]["point"]) < 1e-12
    assert np.linalg.norm(M[:3, :3] @ before["index"]["normal"] - np.asarray(after["index"]["normal"])) < 1e-12
    assert np.linalg.norm(np.subtract(after["index"]["point"], pi)) > 0.01
    assert np.allclose(after["thumb"]["point"], before["thumb"]["point"], atol=1e-12)


def test_contacts_found_in_analyze_and_auto(tmp_path):
    """A config at the closed joints with contacts lacking point/normal: found on the surfaces;
    contacts: auto finds the same two tips."""
    data = _paper_open()
    data["joints"] = {"j1": 0.0, "j2": 0.0, "j3": 0.0, "j4": 0.0}
    rep = analyze_json(_write(tmp_path, data))
    assert [c["name"] for c in rep["contacts"]] == ["c1", "c2"]
    assert np.allclose(rep["contacts"][0]["normal"], [1, 0, 0], atol=1e-9)
    data["contacts"] = "auto"
    data["preload"] = {"external_wrench": [0.0, 0.0, 0.0]}
    rep = analyze_json(_write(tmp_path, data, "auto.yaml"))
    assert sorted(c["link"] for c in rep["contacts"]) == ["f1_tip", "f2_tip"]


def test_given_point_off_the_surfaces_is_warned(tmp_path):
    data = yaml.safe_load((ROOT / "configs" / "paper_precision_synergy.yaml").read_text())
    data["hand"] = "paper_precision"
    data["object"]["pose"]["position"][1] += 0.1          # the preload still balances (fx1 + fx2 = 0)
    res = run("validate", _write(tmp_path, data))
    assert res.exit_code == 0, res.output
    d = (np.sqrt(1.01) - 1) * 1e3
    assert (f"the given point is 0 mm from the collision surface of link 'f1_tip' and {d:.4g} mm from the object's "
            "surface") in " ".join(res.output.split())


def test_compliant_mode_preload_from_springs(tmp_path):
    """Compliant closing with the object shifted: finger 2 touches first and its reference runs on
    until finger 1 touches; the written preload balances the spring torques' internal part."""
    data = _paper_open()
    data["object"]["pose"]["position"][0] += 0.05
    src = _write(tmp_path, data)
    res = run("close", src, "--mode", "compliant", "--out", tmp_path / "c.yaml")
    assert res.exit_code == 0, res.output
    closed = yaml.safe_load((tmp_path / "c.yaml").read_text())
    f = closed["preload"]["forces"]
    assert np.linalg.norm(f["c1"]) > 1e-3 and np.linalg.norm(f["c2"]) > 1e-3
    rep = analyze_json(tmp_path / "c.yaml")
    assert rep["preload"]["balance_error"] < 1e-9
    g = graspkit.load(tmp_path / "c.yaml")
    for c, n in zip(g.built.contacts, g.built.normals):       # the springs push the fingers onto the object
        assert float(n @ np.asarray(f[c.name])) > 1e-3, (c.name, f[c.name])
    res = run("close", src, "--mode", "freeze", "--format", "json")
    assert res.exit_code == 0
    frz = json.loads(res.stdout)
    assert set(frz) == {"joints", "sigma", "contacts", "stopped"} and len(frz["contacts"]) == 2
    assert all(0 <= c["gap"] < 1e-4 for c in frz["contacts"])          # touching (within 0.1 mm), never penetrating


@pytest.mark.parametrize("edit,expect", [
    (lambda d: d["object"].update(shape={"type": "mesh", "file": "missing.stl"}), "object.shape.file: mesh file not found"),
    (lambda d: d["object"].update(shape={"type": "mesh", "file": "junk.stl"}), "object.shape.file: cannot read mesh"),
    (lambda d: d["object"].update(shape={"type": "cone", "radius": 1}), "object.shape.type"),
    (lambda d: d["contacts"].__setitem__(0, {"name": "c1", "link": "f1_link2"}),
     "contacts[0].link: link 'f1_link2' has no collision geometry; give one in link_geometry.f1_link2"),
    (lambda d: (d.update(closing={"mode": "rigid"}), d["object"]["pose"]["position"].__setitem__(0, 1.55)),
     "contacts: contact 'c1' (link 'f1_tip') is never reached: its gap stays"),
    (lambda d: d.update(joints={"j1": -0.02, "j2": 0, "j3": 0.02, "j4": 0}), "joints: the start posture already penetrates"),
])
def test_close_bad_input_one_line(tmp_path, edit, expect):
    (tmp_path / "junk.stl").write_text("solid nonsense")
    data = _paper_open()
    edit(data)
    res = run("close", _write(tmp_path, data))
    assert res.exit_code == 2, res.output
    lines = res.output.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in res.output
    assert expect in lines[0], lines[0]


def test_hand_joints_not_in_robot_one_line(tmp_path):
    data = {"hand": {"model": "talos_full_v2", "joints": ["gripper_right_joint", "gripper_rigth_joint"]},
            "contacts": [{"link": "gripper_right_fingertip_1_link"}], "joint_stiffness": 1.0,
            "object": {"pose": {"position": [0, 0, -0.125]}, "shape": {"type": "box", "size": [0.09, 0.04, 0.03]}}}
    res = run("analyze", _write(tmp_path, data))
    assert res.exit_code == 2
    line = res.output.strip()
    assert "\n" not in line and ("hand.joints: unknown joint 'gripper_rigth_joint' of talos_full_v2 (not a moving "
                                  "joint of the robot); did you mean 'gripper_right_joint'") in line


def test_models_lists_robots_and_hands():
    res = run("models", "--format", "json")
    assert res.exit_code == 0
    rows = {r["name"]: r["hands"] for r in json.loads(res.stdout)}
    assert "gripper_right_base_link" in rows["talos"] and rows["allegro_right_hand"] == ["palm_link"]
    text = run("models").output
    assert "g1_29dof_with_hand_rev_1_0" in text and "right_hand_palm_link" in text


def test_mesh_object_end_to_end_and_drawn(tmp_path):
    """A mesh object (an icosphere written as STL, relative to the config): `close` finds the
    contacts on its convex hull (within 0.1 mm of the hull's faces), `analyze` accepts the closed
    file, and the viewer draws the mesh itself."""
    import trimesh

    import graspkit
    from graspkit.viz import GraspScene, scene_paths_in_html

    (tmp_path / "meshes").mkdir()
    ico = trimesh.creation.icosphere(subdivisions=3, radius=0.0399)
    ico.export(tmp_path / "meshes" / "ball.stl")
    data = yaml.safe_load((OPEN / "allegro_tripod.yaml").read_text())
    data["object"]["shape"] = {"type": "mesh", "file": "meshes/ball.stl"}
    src = _write(tmp_path, data)
    (tmp_path / "out").mkdir()
    res = run("close", src, "--out", tmp_path / "out" / "closed.yaml", "--format", "json")
    assert res.exit_code == 0, res.output
    closed_text = (tmp_path / "out" / "closed.yaml").read_text()
    assert "file: ../meshes/ball.stl" in closed_text            # relative to the new file's folder
    rep = analyze_json(tmp_path / "out" / "closed.yaml")
    c0 = np.asarray(data["object"]["pose"]["position"])
    N = ico.face_normals
    d = np.einsum("ij,ij->i", N, ico.vertices[ico.faces[:, 0]])
    for c in rep["contacts"]:
        p = np.asarray(c["point"]) - c0
        assert abs((N @ p - d).max()) < 1e-4 and c["gap"] < 1e-4
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        with GraspScene(graspkit.load(tmp_path / "out" / "closed.yaml")) as sc:
            html = sc.static_html()
    assert "/meshcat/object/shape" in scene_paths_in_html(html)


def test_close_with_auto_contacts(tmp_path):
    """contacts: auto closes onto every distal link that touches: the two point tips."""
    data = _paper_open()
    data["contacts"] = "auto"
    data["preload"] = {"external_wrench": [0.0, 0.0, 0.0]}
    res = run("close", _write(tmp_path, data), "--format", "json", "--out", tmp_path / "closed.yaml")
    assert res.exit_code == 0, res.output
    out = json.loads(res.stdout)
    assert sorted(c["link"] for c in out["contacts"]) == ["f1_tip", "f2_tip"]
    assert max(abs(v) for v in out["joints"].values()) < 1e-6
    assert analyze_json(tmp_path / "closed.yaml")["fgm"]["shape"] == [29, 33]   # soft synergy, as paper_precision_synergy


def test_viewer_draws_contact_gaps(tmp_path):
    """Given contacts 3 mm off the object: the viewer draws each gap as a segment gaps/<name>."""
    import graspkit
    from graspkit.viz import GraspScene, scene_paths_in_html

    data = yaml.safe_load((ROOT / "configs" / "allegro_tripod.yaml").read_text())
    data["object"]["shape"]["radius"] -= 0.003
    p = _write(tmp_path, data)
    rep = analyze_json(p)
    assert all(abs(c["gap"] - 0.003) < 1e-9 for c in rep["contacts"])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        with GraspScene(graspkit.load(p)) as sc:
            paths = scene_paths_in_html(sc.static_html())
    assert {"/meshcat/gaps/thumb", "/meshcat/gaps/index", "/meshcat/gaps/middle"} <= set(paths)


def test_paper_hand_with_round_tips(tmp_path):
    """Optional round tips (link_geometry spheres of radius 0.1 replacing the URDF's point tips):
    the fingers stop earlier, with the tip centres 1.1 from the circle's centre and the contact
    points on the circle, between the centres."""
    from graspkit.kinematics.hand import Hand

    data = _paper_open()
    data["joints"] = {"j1": 0.1433, "j2": -0.0017, "j3": -0.1433, "j4": 0.0017}      # -0.5 S: wider
    data["link_geometry"] = {t: {"type": "sphere", "radius": 0.1} for t in ("f1_tip", "f2_tip")}
    res = run("close", _write(tmp_path, data), "--format", "json")
    assert res.exit_code == 0, res.output
    out = json.loads(res.stdout)
    hand = Hand.load("paper_precision")
    hand.set_configuration(out["joints"])
    c = np.array(data["object"]["pose"]["position"])
    for contact, tip in zip(out["contacts"], ("f1_tip", "f2_tip")):
        centre = hand.link_placement(tip)[:3, 3]
        assert abs(np.linalg.norm(centre - c) - 1.1) < 1e-6
        p = np.asarray(contact["point"])
        assert abs(np.linalg.norm(p - c) - 1.0) < 1e-9
        assert np.linalg.norm(np.cross(p - c, centre - c)) < 1e-6            # on the line of centres
    assert out["sigma"][0] < 0.5                                              # stopped before q = 0
