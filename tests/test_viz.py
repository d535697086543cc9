"""The viewer without a browser: scene tree, modes, animation, server lifetime, planar figures."""

import shutil
import time
import warnings
from pathlib import Path

import numpy as np
import pytest

import graspkit
from graspkit.cli import cli_plot, cli_view
from graspkit.exceptions import UnknownName
from graspkit.viz import GraspScene, ViewerServer, scene_paths_in_html
from graspkit.viz.animate import compute_modes, resolve_mode

ROOT = Path(__file__).resolve().parents[1]
CFG = ROOT / "configs"


@pytest.fixture(scope="module")
def power():
    return graspkit.load(CFG / "paper_power.yaml")


@pytest.fixture(scope="module")
def power_scene(power):
    with GraspScene(power) as sc:
        yield sc


@pytest.fixture(scope="module")
def allegro_scene():
    with GraspScene(graspkit.load(CFG / "allegro_tripod.yaml")) as sc:
        yield sc


def _pid_gone(pid: int) -> bool:
    psutil = pytest.importorskip("psutil")
    if not psutil.pid_exists(pid):
        return True
    try:
        return psutil.Process(pid).status() == psutil.STATUS_ZOMBIE
    except psutil.NoSuchProcess:
        return True


def test_power_scene_tree(power_scene):
    sc = power_scene
    html = sc.static_html()
    paths = scene_paths_in_html(html)
    links = {"palm", "f1_link1", "f1_link4", "f2_link3", "c1", "c4"}
    assert links <= set(sc.paths["hand"])
    for lk in links:
        assert f"/meshcat/hand/{lk}/visual_0" in paths
    assert "/meshcat/object/shape" in paths
    for c in ("c1", "c2", "c3", "c4"):         # one preload arrow (shaft + head) and frame per contact
        assert {f"/meshcat/preload/{c}/shaft", f"/meshcat/preload/{c}/head", f"/meshcat/contacts/{c}/z"} <= paths
    assert len([p for p in paths if p.startswith("/meshcat/preload/") and p.endswith("/shaft")]) == 4
    assert set(sc.modes) == {"kinematic_1", "kinematic_2", "kinematic_3"} | {f"pure_squeeze_{k}" for k in range(1, 6)}
    for name in sc.modes:                     # one group per mode, δf arrow per contact
        assert f"/meshcat/modes/{name}/forces/c1/shaft" in paths
    assert "/meshcat/modes/kinematic_1/twist/velocity/shaft" in paths      # translation: velocity arrow
    assert "/meshcat/modes/kinematic_3/twist/axis/shaft" in paths          # rotation: screw axis
    assert "/meshcat/legend/force_bar/shaft" in paths and 'id="graspkit-legend"' in html
    assert "1 N" in sc.legend


def test_allegro_scene_has_meshes(allegro_scene):
    sc = allegro_scene
    assert not [w for w in sc.warnings if "mesh" in w]
    paths = scene_paths_in_html(sc.static_html())
    for lk in ("palm_link", "link_3.0_tip", "link_7.0_tip", "link_15.0_tip", "link_11.0"):
        assert f"/meshcat/hand/{lk.replace('.', '_')}/visual_0" in paths
    assert "/meshcat/object/shape" in paths
    for c in ("thumb", "index", "middle"):
        assert f"/meshcat/preload/{c}/shaft" in paths
    assert any(n.startswith("response_sigma_r") for n in sc.modes)


def test_power_modes_match_paper(power):
    """Kinematic displacement (80): δu_x with δq ∝ [-1, 1, 0, 0, -1, 1, 0, 0]; five squeeze pairs."""
    modes = compute_modes(power.system(), power.linearization)
    k1 = modes["kinematic_1"]
    np.testing.assert_allclose(k1.values["u"], [1, 0, 0], atol=1e-8)
    np.testing.assert_allclose(k1.values["q"], [-1, 1, 0, 0, -1, 1, 0, 0], atol=1e-6)
    np.testing.assert_allclose(k1.values["f"], 0, atol=1e-8)
    pairs = [modes[f"pure_squeeze_{k}"].label for k in range(1, 6)]
    assert not any("c2-c4" in p for p in pairs)          # Figure 6(d): not the top side
    for k in range(1, 6):
        np.testing.assert_allclose(modes[f"pure_squeeze_{k}"].values["u"], 0, atol=1e-8)
    assert resolve_mode(modes, "pure_squeeze") == "pure_squeeze_1"
    assert resolve_mode(modes, "kinematic:2") == "kinematic_2"
    with pytest.raises(UnknownName, match="unknown mode 'nope'"):
        resolve_mode(modes, "nope")


def test_animation_moves_hand_object_and_arrows(power_scene):
    sc = power_scene
    anim = sc.animation("kinematic_1")
    clips = {p.lower(): c for p, c in anim.clips.items()}
    obj = clips["/meshcat/object"].tracks["position"].values
    assert np.ptp(np.array(obj)[:, 0]) > 0.1 * sc.L * 0.5          # the object moves along x
    link = clips["/meshcat/hand/f1_link1"].tracks["quaternion"].values
    assert np.ptp(np.array(link), axis=0).max() > 1e-3             # a link rotates
    sq = sc.animation("pure_squeeze_1").clips
    head = {p.lower(): c for p, c in sq.items()}["/meshcat/modes/pure_squeeze_1/forces/c1/shaft"]
    lengths = np.array(head.tracks["scale"].values)[:, 1]
    assert lengths.max() > 0.1 * sc.object_size and lengths.min() < 1e-3     # δf arrow grows and shrinks
    seq = sc.animation(None)                                        # every mode in turn
    assert len(seq.clips) > len(anim.clips)


def test_server_binds_localhost_and_stops(tmp_path):
    psutil = pytest.importorskip("psutil")
    srv = ViewerServer()
    pid = srv.pid
    try:
        assert srv.web_url.startswith("http://127.0.0.1:") and srv.zmq_url.startswith("tcp://127.0.0.1:")
        listening = []
        for _ in range(20):
            try:
                listening = [c.laddr for c in psutil.Process(pid).net_connections(kind="inet")
                             if c.status == psutil.CONN_LISTEN]
            except psutil.AccessDenied:
                pytest.skip("cannot inspect the server's sockets")
            if len(listening) >= 2:
                break
            time.sleep(0.1)
        assert listening and all(a.ip == "127.0.0.1" for a in listening), listening
    finally:
        srv.stop()
    assert _pid_gone(pid)


def test_scene_close_leaves_no_process(power):
    sc = GraspScene(power, modes={})
    pid = sc.server.pid
    assert sc.url.startswith("http://127.0.0.1:")
    sc.close()
    assert _pid_gone(pid)
    import psutil

    me = psutil.Process()
    assert not [p for p in me.children(recursive=True) if p.pid == pid]


def test_cli_view_html(tmp_path, capsys):
    out = tmp_path / "power.html"
    sc = cli_view(CFG / "paper_power.yaml", mode="kinematic_3", scale=2.0, html=out)
    text = capsys.readouterr().out
    assert out.is_file() and out.stat().st_size > 100_000
    html = out.read_text()
    assert "MeshCat.Viewer" in html and "kinematic grasp displacement" in html
    assert "orange: preload" in text and "kinematic_3" in text
    assert sc.server is None                      # --html starts no MeshCat server at all


def test_missing_mesh_is_a_warning(tmp_path):
    from graspkit.kinematics.contacts import Contact
    from graspkit.kinematics.grasp import Grasp, ObjectFrame, linearize
    from graspkit.kinematics.hand import Hand

    src = (ROOT / "graspkit" / "models" / "paper_precision" / "hand.urdf").read_text()
    bad = src.replace("<link name=\"palm\">", "<link name=\"palm\"><visual><geometry><mesh filename=\"nowhere.stl\"/>"
                      "</geometry></visual>", 1)
    (tmp_path / "hand.urdf").write_text(bad)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        hand = Hand.load(tmp_path / "hand.urdf")
    cts = [Contact("c1", "f1_tip", (0, 0, 0), model="planar_hard_finger", stiffness=10),
           Contact("c2", "f2_tip", (0, 0, 0), model="planar_hard_finger", stiffness=10)]
    grasp = Grasp(hand, cts, ObjectFrame(shape={"type": "circle", "radius": 1.0}), preload=[1, 1, -1, 1], Kq=10,
                  planar=True)
    with pytest.warns(UserWarning, match="mesh not found"):
        sc = GraspScene(grasp=grasp, lin=linearize(grasp))
    try:
        assert "palm" in sc.paths["hand"] and len(sc.modes) == 4        # 3 kinematic + 1 squeeze
    finally:
        sc.close()


def test_plot_power(tmp_path, capsys):
    out = tmp_path / "power.png"
    fig = cli_plot(CFG / "paper_power.yaml", out)
    assert out.is_file() and out.stat().st_size > 30_000
    from PIL import Image

    w, h = Image.open(out).size
    assert w > 800 and h > 400
    assert len(fig.graspkit_panels) == 8
    assert [m.split("_")[0] for m in fig.graspkit_modes].count("kinematic") == 3
    assert sum(m.startswith("pure_squeeze") for m in fig.graspkit_modes) == 5


def test_plot_precision(tmp_path):
    fig = cli_plot(CFG / "paper_precision.yaml", tmp_path / "precision.png")
    assert sum(m.startswith("kinematic") for m in fig.graspkit_modes) == 3
    assert sum(m.startswith("pure_squeeze") for m in fig.graspkit_modes) == 1
    assert len(fig.graspkit_panels) == 4


def test_plot_cli_command(tmp_path):
    typer_testing = pytest.importorskip("typer.testing")
    from graspkit.cli import app

    out = tmp_path / "p.png"
    res = typer_testing.CliRunner().invoke(app, ["plot", str(CFG / "paper_power.yaml"), "--out", str(out)])
    assert res.exit_code == 0, res.output
    assert out.is_file()


def test_plot_refuses_spatial(tmp_path):
    from graspkit.exceptions import ConfigError

    with pytest.raises(ConfigError, match="planar"):
        cli_plot(CFG / "allegro_tripod.yaml", tmp_path / "x.png")


# the SynGrasp paradigmatic human hand (issue #9) ---------------------------------------------------
FINGERS = ("thumb", "index", "middle", "ring", "little")


@pytest.fixture(scope="module")
def human_scene():
    with GraspScene(graspkit.load(CFG / "human_tripod.yaml"), extra_models=("elastic",)) as sc:
        yield sc


def test_human_tripod_scene_tree(human_scene):
    sc = human_scene
    paths = scene_paths_in_html(sc.static_html())
    assert "/meshcat/hand/palm/visual_0" in paths                   # palm box
    for finger in FINGERS:                                          # every phalanx of every finger
        for k in (2, 3, 4):
            assert f"/meshcat/hand/{finger}_link_{k}/visual_0" in paths, (finger, k)
    assert "/meshcat/object/shape" in paths
    for c in ("thumb", "index", "middle"):                          # frame + one preload arrow per contact
        assert {f"/meshcat/contacts/{c}/z", f"/meshcat/preload/{c}/shaft", f"/meshcat/preload/{c}/head"} <= paths
    assert len([p for p in paths if p.startswith("/meshcat/preload/") and p.endswith("/shaft")]) == 3
    assert not sc.warnings


def test_human_tripod_sizes_follow_the_object(human_scene):
    sc = human_scene
    D = sc.object_size
    assert D == pytest.approx(2 * 0.0246)                           # sphere diameter, not the 0.2 m scene
    # 2 N squeeze: the largest preload arrow is 40% of D; the legend states N per m of arrow
    F = np.linalg.norm(sc._F0, axis=1).max()
    assert F == pytest.approx(2.0, rel=0.3)
    assert F * sc.force_scale == pytest.approx(0.4 * D)
    unit = sc.arrow_unit                                            # a round length near D / 4
    assert 0.1 * D < unit < 0.5 * D
    assert f"{1000 * unit:.3g} mm = {unit / sc.force_scale:.3g} N" in sc.legend
    assert sc.style_preload.radius < 0.05 * D


def test_human_modes_amplitude_and_animation(human_scene):
    sc = human_scene
    assert {"response_sigma_r_1", "response_sigma_r_2"} <= set(sc.modes)
    for name, info in sc.mode_info.items():
        if info["basis"] == "points":     # the largest contact / object point moves by 20% of D
            assert info["point_displacement"] == pytest.approx(0.2 * sc.object_size, rel=1e-3), name
    info = sc.mode_info["response_sigma_r_1"]
    assert info["basis"] == "points" and info["force_max"] > 0
    leg = sc.mode_legend("response_sigma_r_1")
    assert "% of D" in leg and f"violet δf: {1000 * sc.arrow_unit:.3g} mm = {sc.arrow_unit / info['force_scale']:.3g} N" in leg
    clips = {p.lower(): c for p, c in sc.animation("response_sigma_r_1").clips.items()}
    obj = np.array(clips["/meshcat/object"].tracks["position"].values)
    assert np.ptp(obj, axis=0).max() > 1e-4                        # the sphere moves
    for finger in FINGERS:                                          # every finger is animated
        q = np.array(clips[f"/meshcat/hand/{finger}_link_4"].tracks["quaternion"].values)
        assert np.ptp(q, axis=0).max() > 1e-3, finger
    assert "/meshcat/modes/response_sigma_r_1/forces/thumb/shaft" in clips


def test_human_elastic_modes_alongside(human_scene):
    sc = human_scene
    el = [n for n in sc.modes if n.startswith("elastic_")]
    assert "elastic_kinematic_1" in el and any(n.startswith("elastic_pure_squeeze") for n in el)
    assert sc.modes["elastic_kinematic_1"].label.startswith("[elastic]")
    assert resolve_mode(sc.modes, "elastic:kinematic") == "elastic_kinematic_1"
    # a free-finger (ring / little) redundant motion: no contact moves, joints at 0.3 rad
    red = sc.mode_info["elastic_redundant_1"]
    assert red["basis"] == "joints" and red["joint_displacement"] == pytest.approx(0.3)


def test_cli_view_human_configs(tmp_path, capsys):
    out = tmp_path / "tripod.html"
    cli_view(CFG / "human_tripod.yaml", mode="elastic:kinematic", html=out)
    text = capsys.readouterr().out
    assert "elastic_kinematic_1" in text and "orange: preload, " in text and "% of D" in text
    assert 'id="graspkit-legend"' in out.read_text()
    out5 = tmp_path / "five.html"
    sc = cli_view(CFG / "human_syngrasp_example.yaml", html=out5)
    paths = scene_paths_in_html(out5.read_text())
    for finger in FINGERS:                                          # five hard-finger tips
        assert f"/meshcat/contacts/{finger}/z" in paths and f"/meshcat/preload/{finger}/shaft" in paths
    assert "no preload" in sc.legend


# figures that follow the model (issue #16) ---------------------------------------------------------
def _label_boxes(fig):
    fig.canvas.draw()
    r = fig.canvas.get_renderer()
    for ax in fig.graspkit_panels:
        for t in ax.texts:
            if t.get_gid() == "graspkit-label":
                yield ax, t, t.get_window_extent(r)


@pytest.mark.parametrize("config", ["paper_power", "paper_precision", "paper_power_synergy"])
def test_plot_labels_clear_links_and_arrows(tmp_path, config):
    """Every s_k label's box misses every link (line padded by half its width), joint and arrow shaft
    (matplotlib's own path / box intersection, independent of the placement code)."""
    from matplotlib.path import Path as MPath
    from matplotlib.transforms import Bbox

    fig = cli_plot(CFG / f"{config}.yaml", tmp_path / "f.png")
    n = 0
    for ax, t, box in _label_boxes(fig):
        n += 1
        for ln in ax.lines:
            if ln.get_gid() == "graspkit-link":
                half = 0.5 * ln.get_linewidth() * fig.dpi / 72
                b = Bbox.from_extents(box.x0 - half, box.y0 - half, box.x1 + half, box.y1 + half)
                xy = ax.transData.transform(np.column_stack(ln.get_data()))
                assert not MPath(xy).intersects_bbox(b, filled=False), (config, t.get_text(), "link")
        for a in ax.texts:
            if a.get_gid() == "graspkit-arrow":
                xy = ax.transData.transform([a.xyann, a.xy])
                assert not MPath(xy).intersects_bbox(box, filled=False), (config, t.get_text(), "arrow")
        for p in ax.patches:
            if p.get_gid() == "graspkit-joint":
                ext = p.get_window_extent(fig.canvas.get_renderer())
                assert not ext.overlaps(box) or not MPath.circle(
                    ax.transData.transform(p.center), ext.width / 2).intersects_bbox(box), (config, t.get_text(), "joint")
    assert n == (10 if config == "paper_power" else 2 if config == "paper_precision" else 0)


@pytest.mark.parametrize("config", ["paper_power", "paper_precision", "paper_power_synergy"])
def test_plot_object_whole_and_panels_filled(tmp_path, config):
    fig = cli_plot(CFG / f"{config}.yaml", tmp_path / "f.png")
    g = graspkit.load(CFG / f"{config}.yaml")
    shape = g.linearization.reference.object_shape
    c = np.asarray(g.linearization.reference.object_pose)[:2, 3]
    r = shape["radius"] if "radius" in shape else shape["size"][0] / 2      # circle, or the axis-aligned square
    for ax in fig.graspkit_panels:
        (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
        assert x0 < c[0] - r and c[0] + r < x1 and y0 < c[1] - r and c[1] + r < y1     # the object is whole
    W, H = fig.get_size_inches() * fig.dpi
    used = sum(ax.get_window_extent().width * ax.get_window_extent().height for ax in fig.graspkit_panels)
    assert used / (W * H) > 0.55, f"panels cover only {used / (W * H):.0%} of the figure"


def test_plot_follows_the_actuation_model(tmp_path, capsys):
    syn = cli_plot(CFG / "paper_power_synergy.yaml", tmp_path / "s.png")
    full = cli_plot(CFG / "paper_power.yaml", tmp_path / "f.png")
    el = cli_plot(CFG / "paper_power_synergy.yaml", tmp_path / "e.png", model="elastic")
    assert syn.graspkit_model == "soft_synergy" and full.graspkit_model == el.graspkit_model == "elastic"
    assert "response_sigma_r_1" in syn.graspkit_modes and "kinematic_1" not in syn.graspkit_modes
    assert el.graspkit_modes == full.graspkit_modes
    assert (tmp_path / "s.png").read_bytes() != (tmp_path / "f.png").read_bytes()
    typer_testing = pytest.importorskip("typer.testing")
    from graspkit.cli import app

    res = typer_testing.CliRunner().invoke(app, ["plot", str(CFG / "paper_power_synergy.yaml"), "--model", "elastic",
                                                 "--out", str(tmp_path / "c.png")])
    assert res.exit_code == 0 and "elastic model, 8 panels" in res.output


def test_only_the_hand_of_a_robot_is_drawn(tmp_path):
    """A hand inside a whole robot (Unitree G1 with Dex3 hands, example-robot-data): only the links
    below the contacts' common ancestor (the right hand) are embedded; the camera frames the grasp."""
    import yaml

    cfg = {"name": "G1 right hand", "hand": "g1_29dof_with_hand_rev_1_0", "contact_stiffness": 1000.0,
           "joint_stiffness": 5.0, "actuation": "elastic",
           "contacts": [{"name": n, "link": f"right_hand_{n}_link", "point": [0, 0, 0], "normal": [0, 0, 1]}
                        for n in ("thumb_2", "index_1", "middle_1")]}
    p = tmp_path / "g1.yaml"
    p.write_text(yaml.safe_dump(cfg))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        g = graspkit.load(p)
        sc = GraspScene(g, modes={}, vis=None)
    try:
        drawn = set(sc.paths["hand"])
        assert drawn and all(lk.startswith("right_hand_") or lk == "right_wrist_yaw_link" for lk in drawn), sorted(drawn)
        assert "right_hand_palm_link" in drawn and "pelvis" in sc.hidden_links and len(sc.hidden_links) > 30
        paths = scene_paths_in_html(sc.static_html())
        assert not [q for q in paths if "/hand/left_" in q or "/hand/pelvis" in q or "/hand/torso" in q]
        assert f"{len(sc.hidden_links)} links of the robot not drawn" in sc.legend
        assert sc.view_radius < 0.2                           # framed on the hand's grasp, not the 1.3 m robot
    finally:
        sc.close()


def test_live_page_has_the_panel(power):
    """The served page (/graspkit) carries the selector and the legend of the mode shown, updated by show_mode."""
    import urllib.request

    with GraspScene(power) as sc:
        assert sc.url.startswith("http://127.0.0.1:") and sc.url.endswith("/graspkit")
        sc.show_mode("pure_squeeze_2")
        with urllib.request.urlopen(sc.url, timeout=20) as r:
            page = r.read().decode()
        assert 'id="graspkit-mode"' in page and 'id="graspkit-legend"' in page and "viewer.connect()" in page
        legend = page.split('id="graspkit-legend">', 1)[1].split("</div>", 1)[0]
        assert sc.modes["pure_squeeze_2"].label in legend and "pure_squeeze_2 (5 of 8)" in legend
        with urllib.request.urlopen(sc.url.replace("/graspkit", "/static/main.min.js"), timeout=20) as r:
            assert r.status == 200                           # MeshCat's viewer script, served alongside


def test_mode_none_is_the_scene_alone(tmp_path, capsys):
    out = tmp_path / "none.html"
    sc = cli_view(CFG / "paper_power.yaml", mode="none", html=out)
    assert sc.current_mode == "none" and "mode: none (the scene alone)" in capsys.readouterr().out
    html = out.read_text()
    legend = html.split('id="graspkit-legend">', 1)[1].split("</div>", 1)[0]
    assert legend.startswith("scene only")


def test_screw_axis_is_clipped_to_the_view():
    """clip_line_to_sphere: the chord of a line through a sphere; a line that misses it gives None."""
    from graspkit.viz.primitives import clip_line_to_sphere

    a, b = clip_line_to_sphere([5.0, 0.3, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, 0.0], 0.5)
    h = np.sqrt(0.5 ** 2 - 0.3 ** 2)
    np.testing.assert_allclose(sorted([a[0], b[0]]), [-h, h])
    np.testing.assert_allclose([a[1], b[1]], [0.3, 0.3])
    assert clip_line_to_sphere([0.0, 2.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 0.0], 0.5) is None


def test_planar_scene_draws_joints_and_links(power_scene):
    paths = scene_paths_in_html(power_scene.static_html())
    joints = [p for p in paths if p.endswith("/skeleton/joint")]
    links = [p for p in paths if "/skeleton/link_" in p]
    assert len(joints) == 8 and len(links) >= 8            # the spider hand's 8 joints, a segment per link
    assert "/meshcat/hand/f1_link1/skeleton/joint" in paths
