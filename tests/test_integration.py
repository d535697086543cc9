"""Cross-branch integration: what each issue's branch did alone, checked together (forces and
quality on found / ``contacts: auto`` grasps, the contacts' true normals in the report, hands out of
a robot through what-if copies and the viewer, every bundled config through ``forces``)."""

from __future__ import annotations

import json
import warnings
from pathlib import Path

import numpy as np
import pytest
import yaml
from typer.testing import CliRunner

import graspkit
from graspkit.cli import app

ROOT = Path(__file__).resolve().parents[1]
CONFIGS = ROOT / "configs"
runner = CliRunner()


def _auto_cylinder(tmp_path) -> Path:
    """The bundled Allegro cylinder grasp with ``contacts: auto`` (the same four touching tips)."""
    d = yaml.safe_load((CONFIGS / "allegro_cylinder.yaml").read_text())
    d["contacts"] = "auto"
    p = tmp_path / "cyl_auto.yaml"
    p.write_text(yaml.safe_dump(d, sort_keys=False))
    return p


def test_forces_and_quality_on_contacts_auto(tmp_path):
    """``contacts: auto`` (a string in the config) used to crash forces/quality (AttributeError on
    'a'.friction). The auto grasp finds the same four contacts as the explicit one, so its forces
    report equals the explicit config's, contact by contact."""
    p = _auto_cylinder(tmp_path)
    ra = runner.invoke(app, ["forces", str(p), "--mu", "0.5", "--format", "json"])
    assert ra.exit_code == 0, ra.output
    re_ = runner.invoke(app, ["forces", str(CONFIGS / "allegro_cylinder.yaml"), "--mu", "0.5", "--format", "json"])
    assert re_.exit_code == 0, re_.output
    a, e = json.loads(ra.stdout), json.loads(re_.stdout)
    link = {c["name"]: c["link"] for c in yaml.safe_load((CONFIGS / "allegro_cylinder.yaml").read_text())["contacts"]}
    by_link_e = {link[c["name"]]: c for c in e["at_command"]["contacts"]}
    assert sorted(c["name"] for c in a["at_command"]["contacts"]) == sorted(by_link_e)
    for c in a["at_command"]["contacts"]:               # auto names the contacts by their links
        np.testing.assert_allclose(c["f"], by_link_e[c["name"]]["f"], atol=1e-9)
        assert c["margin"] == pytest.approx(by_link_e[c["name"]]["margin"], abs=1e-9)
    assert a["optimal"]["margin"] == pytest.approx(e["optimal"]["margin"], abs=1e-6)
    rq = runner.invoke(app, ["quality", str(p), "--mu", "0.5", "--format", "json"])
    assert rq.exit_code == 0, rq.output
    q = json.loads(rq.stdout)
    assert q["ferrari_canny"] is not None and q["synergy_aware"] is not None


def test_with_contacts_on_contacts_auto(tmp_path):
    """The mapping form of with_contacts names the found contacts (their links) of an auto grasp."""
    g = graspkit.load(_auto_cylinder(tmp_path))
    names = [c.name for c in g.built.contacts]
    assert len(names) == 4 and "link_3.0_tip" in names
    h = g.with_contacts({"link_3.0_tip": {"model": "soft_finger"}})
    assert {c.name: c.model for c in h.built.contacts} == {n: ("soft_finger" if n == "link_3.0_tip" else "hard_finger")
                                                           for n in names}
    assert [c.model for c in g.built.contacts] == ["hard_finger"] * 4            # g unchanged
    np.testing.assert_allclose(h.built.contact_geometry[0]["point"], g.built.contact_geometry[0]["point"], atol=1e-12)


@pytest.mark.parametrize("name, normals", [
    ("paper_precision_synergy", [[1, 0, 0], [-1, 0, 0]]),      # issue #15: c1 +x, c2 -x (frames parallel to the palm)
    ("paper_precision_sigma", [[1, 0, 0], [-1, 0, 0]]),
])
def test_report_contacts_give_the_true_normal(name, normals):
    """analyze's ``contacts[].normal`` is the true normal (the one friction uses), not the y axis of a
    frame given by ``rotation`` (it said [0, 1, 0] for both contacts)."""
    r = runner.invoke(app, ["analyze", str(CONFIGS / f"{name}.yaml"), "--format", "json"])
    assert r.exit_code == 0, r.output
    got = [c["normal"] for c in json.loads(r.stdout)["contacts"]]
    np.testing.assert_allclose(got, normals, atol=1e-12)


@pytest.mark.parametrize("cfg", sorted(CONFIGS.glob("*.yaml")), ids=lambda p: p.stem)
def test_report_normal_agrees_with_the_friction_normal(cfg):
    """For every bundled config: the world normal of the report, written in the contact frame's
    force components, is the normal the friction cones use (built.normals)."""
    from graspkit.kinematics.grasp import contact_frames, contact_poses_world

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        g = graspkit.load(cfg)
    b = g.built
    poses = contact_poses_world(g.hand, contact_frames(g.hand, b.contacts))
    checked = 0
    for c, n, geo, T in zip(b.contacts, b.normals, b.contact_geometry, poses):
        if n is None or n.size == 1:
            continue
        comp = T[:3, :3].T @ np.asarray(geo["normal"])
        np.testing.assert_allclose(comp[:n.size], n, atol=1e-9, err_msg=c.name)
        checked += 1
    assert checked == sum(1 for n in b.normals if n is not None and n.size > 1)


@pytest.mark.parametrize("cfg", sorted(CONFIGS.glob("*.yaml")), ids=lambda p: p.stem)
def test_forces_on_every_bundled_config(cfg):
    """``graspkit forces CONFIG --mu 0.5`` runs (a report with a finite mu_star or a status) or
    fails with one clean line (exit 2); every paper config has its true normals (#15)."""
    r = runner.invoke(app, ["forces", str(cfg), "--mu", "0.5", "--format", "json"])
    if r.exit_code == 0:
        d = json.loads(r.stdout)
        assert d["mu"] == [0.5] * len(d["contacts"]) and d["optimal"]["status"]
    else:
        assert r.exit_code == 2, r.output
        assert len(r.output.strip().splitlines()) == 1 and "Traceback" not in r.output, r.output
        assert not cfg.stem.startswith("paper_"), r.output


def test_robot_hand_survives_what_if_copies():
    """A hand out of a robot keeps its robot, locked joints and own links through with_* (the copy of
    the hand dropped them: the what-if grasp read the whole robot's collision meshes)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        g = graspkit.load("g1_dex3_tripod")
        h = g.with_preload(squeeze=2.0)
    assert g.hand.robot_name == h.hand.robot_name == "g1_29dof_with_hand_rev_1_0"
    assert h.hand.locked == g.hand.locked and len(g.hand.locked) > 30
    assert h.hand.collision_links == g.hand.collision_links
    assert "right_hand_palm_link" in g.hand.collision_links and "pelvis" not in g.hand.collision_links
    assert h.hand.collision_links is not g.hand.collision_links            # its own copy
    np.testing.assert_allclose([c["point"] for c in h.built.contact_geometry],
                               [c["point"] for c in g.built.contact_geometry], atol=1e-12)


def test_viewer_draws_only_the_hand_of_a_reduced_robot_model():
    """With ``hand: {model: robot, root_link: ...}`` (a reduced model: the other joints locked) the
    viewer drew all 49 links of the G1 (a 35 MB page): only the right hand's links now."""
    from graspkit.viz.scene import GraspScene

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        g = graspkit.load("g1_dex3_tripod")
        sc = GraspScene(g, modes={}, vis=None)
    try:
        drawn = set(sc.paths["hand"])
        assert drawn and all(lk.startswith("right_hand_") for lk in drawn), sorted(drawn)
        assert "right_hand_palm_link" in drawn and "pelvis" in sc.hidden_links and len(sc.hidden_links) > 30
    finally:
        sc.close()


def test_robot_hand_selected_by_joints_owns_its_links():
    """``hand: {model: robot, joints: [...]}``: the hand's links are those its joints move and the
    links they hang from (not the legs, not the other hand)."""
    from graspkit.kinematics.robot import hand_from_robot

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        h = hand_from_robot("g1_29dof_with_hand_rev_1_0", joints=["right_hand_index_0_joint",
                                                                  "right_hand_index_1_joint"])
    assert h.collision_links == {"right_hand_palm_link", "right_hand_index_0_link", "right_hand_index_1_link"}
    assert h.copy().collision_links == h.collision_links


def test_package_triple_slash_mesh_is_resolved(tmp_path):
    """example-robot-data's Talos URDF writes ``package:///example-robot-data/...``: the viewer found
    none of its meshes (48 warnings, no gripper drawn)."""
    from graspkit.kinematics.hand import resolve_mesh

    f = tmp_path / "pkg" / "robots" / "m.stl"
    f.parent.mkdir(parents=True)
    f.write_text("solid m\nendsolid m\n")
    assert resolve_mesh("package:///pkg/robots/m.stl", tmp_path, [tmp_path]) == f
    assert resolve_mesh("package://pkg/robots/m.stl", tmp_path, [tmp_path]) == f
    assert resolve_mesh("package:///pkg/robots/none.stl", tmp_path, [tmp_path]) is None


def test_compliant_close_preload_pushes_and_is_the_compliant_equilibrium(tmp_path):
    """``close --mode compliant``: the written spring preload was a least-squares ``J^T f = tau``
    that ignored the fingers' settling and pulled at three of the Allegro tripod's contacts (-1.6 N),
    so ``analyze`` refused the closed config. Now it is the equilibrium of the compliant grasp,
    checked here by solving the three equations directly (no preload, no load: no geometric terms):
    ``f = K_c (J dq - G^T u)``, ``J^T f = K_q (dz - dq)``, ``G f = 0``."""
    from graspkit.config.close import close_config

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        cc = close_config(str(CONFIGS / "open" / "allegro_tripod.yaml"), mode="compliant")
    from graspkit.config.close import closed_yaml

    out = tmp_path / "closed.yaml"
    out.write_text(closed_yaml(cc, out))
    r = runner.invoke(app, ["analyze", str(out), "--format", "json"])
    assert r.exit_code == 0, r.output                                  # was: "the preload pulls at contact 'thumb'"
    g = graspkit.load(out)
    lin = g.linearization
    f = np.concatenate([cc.preload[c.name] for c in g.built.contacts])
    assert all(n is not None and float(n @ f[3 * i:3 * i + 3]) > 0.05 for i, n in enumerate(g.built.normals))
    dz = cc.result.z_ref - cc.result.z
    nz, nu = lin.J.shape[1], lin.G.shape[0]
    J, G, Kc, Kq = lin.J, lin.G, lin.Kc, lin.Kq
    # unknowns [dq, u]: J^T Kc (J dq - G^T u) + Kq dq = Kq dz ;  G Kc (J dq - G^T u) = 0
    A = np.block([[J.T @ Kc @ J + Kq, -J.T @ Kc @ G.T], [G @ Kc @ J, -G @ Kc @ G.T]])
    x = np.linalg.solve(A, np.concatenate([Kq @ dz, np.zeros(nu)]))
    f_ref = Kc @ (J @ x[:nz] - G.T @ x[nz:])
    np.testing.assert_allclose(f, f_ref, atol=1e-9 * max(1.0, np.abs(f_ref).max()))
    assert np.linalg.norm(G @ f) < 1e-9


def test_report_md_names_every_key_of_forces_quality_close():
    """docs/report.md names every top-level JSON key of forces, quality and close (analyze's are
    checked in test_config), and each key of the contacts / per-contact entries."""
    doc = (ROOT / "docs" / "report.md").read_text()
    outs = {}
    for cmd, cfg in (("forces", CONFIGS / "allegro_tripod.yaml"), ("quality", CONFIGS / "allegro_tripod.yaml"),
                     ("close", CONFIGS / "open" / "allegro_tripod.yaml")):
        r = runner.invoke(app, [cmd, str(cfg), "--format", "json"])
        assert r.exit_code == 0, r.output
        outs[cmd] = json.loads(r.stdout)
    keys = set(outs["close"]) | set(outs["close"]["contacts"][0]) | set(outs["forces"]) | set(outs["quality"])
    keys |= set(outs["forces"]["at_command"]) | set(outs["forces"]["at_command"]["contacts"][0])
    keys |= set(outs["forces"]["optimal"]) | set(outs["forces"]["mu_star"])
    keys |= set(outs["quality"]["syngrasp"]) | set(outs["quality"]["synergy_aware"] or {})
    missing = sorted(k for k in keys if f"`{k}`" not in doc and k not in doc)
    assert not missing, f"not in docs/report.md: {missing}"
    assert len(keys) > 40


@pytest.mark.parametrize("name", ["paper_precision", "allegro_tripod"])
def test_kinematic_mode_names_use_the_row_labels(name):
    """The named kinematic modes (#16) say which component of u is 1 with the same axis names as the
    labelled rows (u.rz; planar modes said δu_alpha), and that component is 1 in the mode."""
    from graspkit.analysis.modes import named_modes
    from graspkit.core.fgm import with_default_inputs
    from graspkit.report.labelled import variable_labels

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        g = graspkit.load(name)
    lin = g.linearization
    rows = variable_labels(lin, "u", lin.G.shape[0])
    modes = [m for m in named_modes(with_default_inputs(g.system("rigid")), lin=lin).values() if m.kind == "kinematic"]
    assert modes
    for m in modes:
        axis = m.label.split("δu_")[1].split(" ")[0]
        k = rows.index(f"u.{axis}")
        assert m.get("u")[k] == pytest.approx(1.0)
