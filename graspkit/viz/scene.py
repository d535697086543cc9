"""The MeshCat scene of a grasp: hand URDF visuals, object, contact frames, preload arrows, modes.

>>> import graspkit
>>> from graspkit.viz import GraspScene
>>> sc = GraspScene(graspkit.load("configs/paper_power.yaml"))   # starts a viewer on 127.0.0.1
>>> sc.show_mode("pure_squeeze_1"); print(sc.url)
>>> sc.vis["my/extra"].set_object(...)                           # add your own objects
>>> sc.save_html("power.html"); sc.close()

Scene tree (MeshCat paths below ``/meshcat``; ``.`` in URDF names becomes ``_``):

* ``hand/<link>/visual_<k>`` the link's URDF visuals (``hand/<link>`` carries the link pose);
* ``object/shape``, ``object/frame``  the object at pose ``g_ab`` (``object`` carries it);
* ``contacts/<name>``  contact frame triads; ``preload/<name>``  preload force arrows;
  ``gaps/<name>``  the link-object gap of a contact (a red segment, when above 1 micrometre);
* ``modes/<mode>/forces/<name>``  the mode's δf arrows, ``modes/<mode>/twist``  its object twist
  (screw axis + velocity arrow); one ``modes/<mode>`` group per mode, toggled visible;
* ``legend/text``, ``legend/force_bar``  the scale legend (also printed and overlaid in HTML);
  the label faces the default camera (read from behind it is mirrored).

Sizes follow the object size D (largest preload arrow 0.4 D); 3D mode amplitudes put the largest
contact / object point displacement at 0.2 D (see :mod:`graspkit.viz.animate`). ``extra_models``
adds other actuation models' modes (``elastic_kinematic_1``). Full guide: ``docs/viewer.md``.

Visuals are read from the URDF (box, cylinder, sphere, mesh: STL/OBJ/DAE directly, other formats
via trimesh); link poses come from Pinocchio (so a ``base_placement`` of the hand applies). A
missing or unreadable mesh is a warning, never a failure.

The viewer server is MeshCat's own ZMQ/tornado bridge, started by :class:`ViewerServer` with both
its sockets bound to 127.0.0.1 (MeshCat's web server listens on every interface by default).
"""

from __future__ import annotations

import atexit
import math
import re
import subprocess
import sys
import time
import warnings
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

with warnings.catch_warnings():      # meshcat 0.3.2 imports zmq.eventloop.ioloop (deprecated)
    warnings.simplefilter("ignore", DeprecationWarning)
    import meshcat
    import meshcat.geometry as mg
    import meshcat.animation as manim

from ..exceptions import ViewerError
from ..kinematics.grasp import contact_frames
from ..kinematics.geometry import read_mesh
from ..kinematics.hand import link_placements_world, resolve_mesh
from ..kinematics.spatial import rotation_rpy
from .animate import (JOINT_CAP, POINT_TARGET, Mode, compute_modes, contact_forces_world, display_amplitude, mode_amplitude,
                      object_pose_at, resolve_mode, saturate, u_to_twist)
from .primitives import (TINY, ArrowStyle, animate_arrow, color_hex, draw_arrow, draw_screw, draw_triad,
                         rotation_y_to, set_arrow, text_label, _scaled_pose)

__all__ = ["ViewerServer", "GraspScene", "urdf_visuals", "scene_paths_in_html", "extra_model_modes"]

PRELOAD_COLOR = 0xE07020   # orange
DF_COLOR = 0x8040D0        # violet: no frame axis is violet (frames are red / green / blue)
TWIST_COLOR = 0x202020     # object velocity and screw axis: near black
SKELETON_COLOR = 0x404040  # planar hands: links as segments, joints as white balls
OBJECT_COLOR = 0x4A90D9
FOV_DEG = 75.0             # MeshCat's default camera: vertical field of view
VIEW_TURN = (0.7, -0.5)  # default 3D camera: palm->object direction + these multiples of its side / up axes
ARROW_FRACTION = 0.4     # the largest preload (and each mode's largest δf) arrow: this fraction of the object size


def _trimesh_shape(shape: dict):
    """A trimesh of a capsule (radius, length between the sphere centres, along z) or of a mesh
    file (``file`` resolved by the config loader, ``scale``), in {B} coordinates; None (with a
    warning) for an unreadable mesh."""
    import trimesh

    if shape["type"] == "capsule":
        return trimesh.creation.capsule(height=float(shape["length"]), radius=float(shape["radius"]))
    try:
        mesh = read_mesh(shape["file"], shape.get("scale"))
    except Exception as err:  # noqa: BLE001 (display only: a warning, never a failure)
        warnings.warn(f"object mesh not drawn: {shape['file']}: {err}", stacklevel=2)
        return None
    return mesh if len(mesh.vertices) else None


def _trimesh_geometry(shape: dict):
    m = _trimesh_shape(shape)
    return mg.TriangularMeshGeometry(np.asarray(m.vertices, dtype=float), np.asarray(m.faces, dtype=np.uint32))


# ----------------------------------------------------------------------------------------------
# server on 127.0.0.1
def _die_with_parent() -> None:
    """In the server subprocess: be sent SIGTERM when the parent dies, even by SIGKILL (Linux
    ``prctl(PR_SET_PDEATHSIG)``), and watch the parent as a fallback elsewhere: no orphan server."""
    import os
    import signal
    import threading

    parent = os.getppid()
    try:
        import ctypes

        ctypes.CDLL(None, use_errno=True).prctl(1, int(signal.SIGTERM))     # PR_SET_PDEATHSIG
    except Exception:  # noqa: BLE001 (not Linux)
        pass

    def watch():
        while True:
            if os.getppid() != parent:
                os._exit(0)
            time.sleep(0.5)

    threading.Thread(target=watch, daemon=True).start()


def _serve(port: int | None, page: str | None = None) -> None:   # runs in the subprocess
    _die_with_parent()
    import tornado.web
    from meshcat.servers.zmqserver import ZMQWebSocketBridge

    orig = tornado.web.Application.listen

    def listen(self, p, address="127.0.0.1", **kw):
        return orig(self, p, address="127.0.0.1", **kw)

    tornado.web.Application.listen = listen

    class Page(tornado.web.RequestHandler):
        """``/graspkit``: the scene's page (MeshCat viewer + graspkit panel), written by GraspScene."""

        def get(self):
            try:
                html = Path(page).read_text(encoding="utf-8")
            except (OSError, TypeError):
                html = "<p>graspkit: the scene is being drawn; reload in a moment.</p>"
            self.set_header("Cache-Control", "no-store")
            self.set_header("Content-Type", "text/html; charset=utf-8")
            self.write(html)

    make_app = ZMQWebSocketBridge.make_app

    def make_app_with_page(self):
        app = make_app(self)
        app.add_handlers(r".*", [(r"/graspkit/?", Page)])
        return app

    ZMQWebSocketBridge.make_app = make_app_with_page
    bridge = ZMQWebSocketBridge(host="127.0.0.1", port=port)
    print(f"zmq_url={bridge.zmq_url}", flush=True)
    print(f"web_url={bridge.web_url}", flush=True)
    try:
        bridge.run()
    except KeyboardInterrupt:
        pass


class ViewerServer:
    """A MeshCat server subprocess bound to 127.0.0.1 (web server on ``port`` or the first free
    port from 7000). It also serves ``page_url`` (``/graspkit``): the file ``page_path`` (in a
    private temporary folder), which :class:`GraspScene` writes. ``stop()`` (also at exit)
    terminates it, waits for it and removes the folder."""

    def __init__(self, port: int | None = None, timeout: float = 20.0):
        import tempfile

        self._dir = tempfile.mkdtemp(prefix="graspkit-viewer-")
        self.page_path = Path(self._dir) / "page.html"
        code = f"from graspkit.viz.scene import _serve; _serve({port!r}, {str(self.page_path)!r})"
        self.proc = subprocess.Popen([sys.executable, "-u", "-c", code], stdout=subprocess.PIPE,
                                     stderr=subprocess.DEVNULL, stdin=subprocess.DEVNULL, start_new_session=True)
        self.pid = self.proc.pid
        self.zmq_url = self.web_url = None
        t0 = time.monotonic()
        while self.web_url is None:
            line = self.proc.stdout.readline().decode("utf-8", "replace").strip()
            if line.startswith("zmq_url="):
                self.zmq_url = line.split("=", 1)[1]
            elif line.startswith("web_url="):
                self.web_url = line.split("=", 1)[1]
            elif self.proc.poll() is not None:
                raise ViewerError(f"the MeshCat server exited with code {self.proc.returncode}"
                                  + (f" (is port {port} busy?)" if port else ""))
            if time.monotonic() - t0 > timeout:
                self.stop()
                raise ViewerError("the MeshCat server did not start")
        atexit.register(self.stop)

    @property
    def running(self) -> bool:
        return self.proc.poll() is None

    @property
    def page_url(self) -> str:
        """The graspkit page (MeshCat viewer + mode selector and legend)."""
        return self.web_url.rsplit("/static/", 1)[0] + "/graspkit"

    def stop(self) -> None:
        if self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(5)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait(5)
        if self.proc.stdout:
            self.proc.stdout.close()
        import shutil

        shutil.rmtree(self._dir, ignore_errors=True)


class RecordingWindow:
    """Stands in for MeshCat's ``ViewerWindow`` without any server: keeps the scene tree in this
    process with the bookkeeping of MeshCat's own server (set_object / set_transform /
    set_property / set_animation / delete) and renders it as a standalone page
    (:meth:`get_scene`), so ``graspkit view --html`` opens no port and starts no process."""

    web_url = None

    def __init__(self):
        from meshcat.servers.tree import SceneTree

        self.tree = SceneTree()

    def send(self, command) -> None:
        import umsgpack
        from meshcat.servers.tree import SceneTree, find_node

        d = command.lower()
        cmd, path, data = d["type"], [p for p in d["path"].split("/") if p], umsgpack.packb(d)
        if cmd == "delete":
            if path:
                parent = find_node(self.tree, path[:-1])
                parent.pop(path[-1], None)
            else:
                self.tree = SceneTree()
            return
        node = find_node(self.tree, path)
        if cmd == "set_transform":
            node.transform = data
        elif cmd == "set_object":
            node.object, node.properties = data, []
        elif cmd == "set_property":
            node.properties.append(data)
        elif cmd == "set_animation":
            node.animation = data

    def get_scene(self) -> str:
        """The static page of the scene (as MeshCat's server's ``get_scene``)."""
        import base64
        import os

        from meshcat.servers.tree import walk
        from meshcat.servers.zmqserver import VIEWER_ROOT

        cmds = []
        for node in walk(self.tree):
            for blob in ([node.object] if node.object is not None else []) + list(node.properties) + \
                    [b for b in (node.transform, node.animation) if b is not None]:
                cmds.append('fetch("data:application/octet-binary;base64,' + base64.b64encode(blob).decode("ascii")
                            + '").then(res => res.arrayBuffer()).then(buffer => '
                              "viewer.handle_command_bytearray(new Uint8Array(buffer)));")
        with open(os.path.join(VIEWER_ROOT, "main.min.js"), encoding="utf-8") as fh:
            js = fh.read()
        return ("<!DOCTYPE html>\n<html>\n<head> <meta charset=utf-8> <title>MeshCat</title> </head>\n<body>\n"
                '<div id="meshcat-pane"></div>\n<script>\n' + js + "\n</script>\n<script>\n"
                'var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));\n' + "\n".join(cmds)
                + "\n</script>\n<style> body {margin: 0; } #meshcat-pane { width: 100vw; height: 100vh; "
                  "overflow: hidden; } </style>\n</body>\n</html>\n")


# ----------------------------------------------------------------------------------------------
# URDF visuals
def _floats(s, n, default, notes=None, what="value"):
    """``n`` numbers from a URDF attribute; the default (and a note) when it is not ``n`` finite numbers."""
    if s is None:
        return list(default)
    try:
        v = [float(x) for x in s.split()]
    except ValueError:
        v = []
    if len(v) == n and all(math.isfinite(x) for x in v):
        return v
    if notes is not None:
        notes.append(f"{what}: {s[:40]!r} is not {n} numbers; the default {tuple(default)} is used")
    return list(default)


def urdf_visuals(urdf_path, package_dirs=()) -> tuple[dict, list[str]]:
    """``{link: [(kind, params, origin 4x4, rgba)]}`` from a URDF's ``<visual>`` tags, and warnings.

    kind: box (size), cylinder (radius, length), sphere (radius), mesh (path, scale).
    """
    from .meshes import allowed_roots, mesh_problem

    urdf_path = Path(urdf_path)
    root = ET.parse(urdf_path).getroot()
    roots = allowed_roots(urdf_path, package_dirs)
    out, notes = {}, []
    mats = {}
    for m in root.findall("material"):
        c = m.find("color")
        if c is not None:
            mats[m.get("name")] = _floats(c.get("rgba"), 4, (0.7, 0.7, 0.7, 1), notes,
                                          f"material {m.get('name')!r} rgba")
    for link in root.findall("link"):
        items = []
        for vis in link.findall("visual"):
            o = vis.find("origin")
            where = f"link {link.get('name')!r} visual"
            T = _scaled_pose(rotation_rpy(*_floats(o.get("rpy") if o is not None else None, 3, (0, 0, 0), notes,
                                                   f"{where} rpy")),
                             _floats(o.get("xyz") if o is not None else None, 3, (0, 0, 0), notes, f"{where} xyz"))
            rgba = (0.7, 0.7, 0.72, 1.0)
            m = vis.find("material")
            if m is not None:
                c = m.find("color")
                if c is not None:
                    rgba = _floats(c.get("rgba"), 4, rgba, notes, f"{where} rgba")
                    if m.get("name"):
                        mats.setdefault(m.get("name"), rgba)
                elif m.get("name") in mats:
                    rgba = mats[m.get("name")]
            g = vis.find("geometry")
            if g is None or len(g) == 0:
                continue
            e = g[0]
            if e.tag == "box":
                items.append(("box", {"size": _floats(e.get("size"), 3, (0.01,) * 3, notes, f"{where} box size")},
                              T, rgba))
            elif e.tag == "cylinder":
                items.append(("cylinder", {"radius": _floats(e.get("radius"), 1, (0.01,), notes, f"{where} radius")[0],
                                           "length": _floats(e.get("length"), 1, (0.01,), notes, f"{where} length")[0]},
                              T, rgba))
            elif e.tag == "sphere":
                items.append(("sphere", {"radius": _floats(e.get("radius"), 1, (0.01,), notes, f"{where} radius")[0]},
                              T, rgba))
            elif e.tag == "mesh":
                fn = e.get("filename", "")
                p = resolve_mesh(fn, urdf_path.parent, package_dirs)
                if p is None:
                    notes.append(f"mesh not found (link {link.get('name')!r} not drawn): {fn}")
                    continue
                why = mesh_problem(p, roots)
                if why is not None:
                    notes.append(f"mesh skipped (link {link.get('name')!r} not drawn): {fn}: {why}")
                    continue
                items.append(("mesh", {"path": p, "scale": _floats(e.get("scale"), 3, (1, 1, 1), notes,
                                                                   f"{where} mesh scale")}, T, rgba))
        if items:
            out[link.get("name")] = items
    return out, notes


def _mesh_geometry(path: Path):
    suf = path.suffix.lower()
    if suf == ".stl":
        return mg.StlMeshGeometry.from_file(str(path))
    if suf == ".obj":
        return mg.ObjMeshGeometry.from_file(str(path))
    if suf == ".dae":
        return mg.DaeMeshGeometry.from_file(str(path))
    import trimesh   # other formats: convert

    m = trimesh.load(str(path), force="mesh")
    return mg.StlMeshGeometry(m.export(file_type="stl"))


def _safe(name: str) -> str:
    return re.sub(r"[^A-Za-z0-9_\-]", "_", str(name))


def _nice(x: float) -> float:
    """1, 2 or 5 times a power of ten, close to ``x``."""
    if x <= 0 or not np.isfinite(x):
        return 1.0
    e = math.floor(math.log10(x))
    m = x / 10 ** e
    return (1 if m < 1.5 else 2 if m < 3.5 else 5 if m < 7.5 else 10) * 10 ** e


# ----------------------------------------------------------------------------------------------
def _problem_parts(problem, lin=None, grasp=None, system=None):
    """(grasp, lin, system) from a GraspProblem-like object or the explicit pieces."""
    if problem is not None:
        grasp = grasp or problem.grasp
        lin = lin or problem.linearization
        if system is None:
            system = problem.system()
    if grasp is None or lin is None:
        raise ValueError("GraspScene needs a problem (graspkit.load(...)) or grasp= and lin=")
    if system is None:
        from ..core.fgm import build_fgm

        system = build_fgm(lin, model="elastic" if lin.S is None else "soft_synergy")
    return grasp, lin, system


class GraspScene:
    """A grasp drawn in MeshCat, with its modes. Attributes a notebook user can build on:

    ``vis`` (the ``meshcat.Visualizer``), ``server`` (:class:`ViewerServer` or None when ``vis``
    was given), ``paths`` (logical name -> MeshCat path, e.g. ``paths["hand"]["link_3.0"]``,
    ``paths["object"]``, ``paths["preload"]["c1"]``, ``paths["modes"]["pure_squeeze_1"]``),
    ``modes`` (name -> :class:`~graspkit.viz.animate.Mode`), ``legend`` (text), ``url``,
    ``object_size`` (D, m), ``force_scale`` (m of arrow per N of preload), ``mode_info[name]``
    (amplitude, its basis, largest point displacement (m), largest joint displacement (rad), δf
    arrow scale (m per N), largest displayed δf (N)), ``mode_legend(name)`` (one line per mode).

    ``extra_models`` (e.g. ``("elastic",)``) adds the modes of other actuation models of the same
    linearisation, named ``<model>_<mode>`` (``elastic_kinematic_1``) and labelled ``[<model>] ...``.
    ``offline=True`` builds the scene without any server (:class:`RecordingWindow`): for
    :meth:`static_html` / :meth:`save_html` only (``graspkit view --html``).
    """

    def __init__(self, problem=None, *, grasp=None, lin=None, system=None, vis=None, port: int | None = None,
                 scale: float = 1.0, modes: dict | None = None, fps: int = 20, seconds_per_mode: float = 2.0,
                 rtol: float | None = None, extra_models=(), offline: bool = False):
        self.grasp, self.lin, self.system = _problem_parts(problem, lin, grasp, system)
        self.hand = self.grasp.hand
        self.planar = bool(self.lin.planar)
        self.scale = float(scale)
        self.fps, self.seconds_per_mode = int(fps), float(seconds_per_mode)
        self.warnings: list[str] = []
        if rtol is None and problem is not None:
            rtol = getattr(problem, "rtol", None)
        self.modes: dict[str, Mode] = modes if modes is not None else compute_modes(self.system, self.lin, rtol=rtol)
        self.extra_models = tuple(m for m in (extra_models or ()) if m != getattr(self.system, "model", None))
        for model in self.extra_models:         # e.g. the fully actuated (elastic) modes next to a synergy model
            self.modes.update(extra_model_modes(model, self.lin, problem=problem, rtol=rtol))
        self.server = None
        if vis is None and offline:                  # static pages only: no server, no port
            vis = meshcat.Visualizer(window=RecordingWindow())
        if vis is None:
            self.server = ViewerServer(port)
            with _quiet():
                vis = meshcat.Visualizer(zmq_url=self.server.zmq_url)
        self.vis = vis
        self.paths: dict = {"hand": {}, "contacts": {}, "preload": {}, "modes": {}, "mode_forces": {}, "gaps": {}}
        self.current_mode: str | None = "none"     # nothing shown until show_mode()
        # contacts as used, with their link-object gaps (config problems): drawn as segments
        self._contact_geometry = list(getattr(getattr(problem, "built", None), "contact_geometry", None) or [])
        self._build()
        self._write_live_page()

    # geometry of the grasp ------------------------------------------------------------------------
    @property
    def url(self) -> str | None:
        """The live page (``/graspkit``: MeshCat + mode selector and legend), None without a server."""
        return self.server.page_url if self.server is not None else None

    def _link_poses(self, dq=None) -> dict:
        hand = self.hand
        z = hand.z.copy() if dq is None else hand.z + np.asarray(dq, dtype=float)
        return link_placements_world(hand, z, data=self._data)     # the scene's own pin.Data

    def _contact_state(self, link_poses, du=None):
        """World contact poses (hand side, moving with their links) and the object pose."""
        poses = [link_poses[cf.link] @ cf.local for cf in self._contact_frames]
        g_ab = self.lin.reference.object_pose
        g = g_ab if du is None else object_pose_at(g_ab, du, self.planar, self.lin.reference.u_param)
        return poses, g

    def _build(self):
        lin, hand = self.lin, self.hand
        ref = lin.reference
        model = hand.model
        visuals, notes = ({}, []) if hand.urdf_path is None else urdf_visuals(hand.urdf_path, hand.package_dirs)
        for n in notes:
            warnings.warn(f"{hand.name}: {n}", stacklevel=3)
        self.warnings += notes
        self._data = model.createData()       # the viewer's kinematics state, separate from hand.data
        self._link_frames = dict(hand.link_frame_ids)
        # the contact frames fixed to their links (g_{link,c}), as linearize() attached them
        self._contact_frames = contact_frames(hand, self.grasp.contacts)
        contact_links = {cf.link for cf in self._contact_frames}
        shown = self._hand_links(contact_links)          # a hand inside a robot: only the hand
        self.hidden_links = sorted(lk for lk in visuals if lk not in shown)
        visuals = {lk: v for lk, v in visuals.items() if lk in shown}
        poses0 = self._link_poses()
        P = np.asarray(ref.contact_positions_world, dtype=float)
        g_ab = np.asarray(ref.object_pose, dtype=float)
        pts = [P, g_ab[:3, 3][None]] + [T[:3, 3][None] for lk, T in poses0.items()
                                        if lk in shown and (lk in visuals or lk in contact_links or self.planar)]
        for lk, items in visuals.items():      # visual extents (box corners, sphere / cylinder radius)
            if lk in poses0:
                pts += [_visual_extent(poses0[lk], kind, prm, T) for kind, prm, T, _ in items]
        self._obj_points = self._object_points(P, g_ab)
        pts.append((g_ab[:3, :3] @ self._obj_points.T).T + g_ab[:3, 3])
        pts = np.vstack(pts)
        self.center = 0.5 * (pts.min(axis=0) + pts.max(axis=0))
        self.L = L = max(float(np.linalg.norm(pts.max(axis=0) - pts.min(axis=0))), 1e-3)
        shape_pts = self._obj_points[:self._n_shape_points] if self._n_shape_points else self._obj_points
        D = self.object_size = max(float(np.ptp(shape_pts, axis=0).max()), 0.02 * L)
        self._hand_center = self._palm_center(poses0, visuals)
        # what the camera frames: planar, the whole hand; 3D, the object and the contacts
        obj_world = (g_ab[:3, :3] @ self._obj_points.T).T + g_ab[:3, 3]
        frame_pts = pts if self.planar else np.vstack([P, obj_world])
        self.view_center = 0.5 * (frame_pts.min(axis=0) + frame_pts.max(axis=0))
        self.view_radius = max(float(np.linalg.norm(frame_pts - self.view_center, axis=1).max()), 0.5 * D)
        self._frame_extent = np.ptp(frame_pts, axis=0)
        vis = self.vis
        vis.delete()

        # hand
        for link, items in visuals.items():
            if link not in self._link_frames:
                continue
            p = f"hand/{_safe(link)}"
            self.paths["hand"][link] = p
            for k, (kind, prm, T, rgba) in enumerate(items):
                mat = mg.MeshLambertMaterial(color=color_hex(rgba), opacity=float(rgba[3]), transparent=rgba[3] < 1)
                node = vis[p][f"visual_{k}"]
                Tv = T.copy()
                try:
                    if kind == "box":
                        node.set_object(mg.Box(prm["size"]), mat)
                    elif kind == "sphere":
                        node.set_object(mg.Sphere(prm["radius"]), mat)
                    elif kind == "cylinder":
                        node.set_object(mg.Cylinder(prm["length"], prm["radius"]), mat)
                        Tv = T @ _scaled_pose(np.array([[1, 0, 0], [0, 0, -1], [0, 1, 0]]))   # MeshCat y axis -> URDF z
                    else:
                        node.set_object(_mesh_geometry(prm["path"]), mat)
                        Tv = T @ np.diag(list(prm["scale"]) + [1.0])
                except Exception as err:  # noqa: BLE001 (unreadable mesh: warn, draw the rest)
                    msg = f"{hand.name}: cannot draw visual {k} of link {link!r}: {err}"
                    warnings.warn(msg, stacklevel=3)
                    self.warnings.append(msg)
                    continue
                node.set_transform(Tv)
            vis[p].set_transform(poses0[link])
        if self.planar:
            self._draw_skeleton(poses0, shown)

        # object
        self.paths["object"] = "object"
        self._draw_object(g_ab, P, L)

        # contacts and preload
        # arrows are sized by the object (a 0.1 m hand and a 2 m planar hand read alike)
        La = min(L, 2.5 * D) if self.planar else 1.5 * D
        self.style_preload = ArrowStyle.for_size(La, PRELOAD_COLOR)
        self.style_df = ArrowStyle.for_size(La, DF_COLOR, weight=1.25)
        F0 = contact_forces_world(lin, lin.preload if lin.preload is not None else np.zeros(lin.c))
        self._F0 = F0
        fmax = float(np.linalg.norm(F0, axis=1).max(initial=0.0))
        self._fref = fmax if fmax > 0 else 1.0
        self.force_scale = ARROW_FRACTION * D / self._fref     # m of arrow per N
        cposes, _ = self._contact_state(poses0)
        for name, T, F in zip(lin.contact_names, cposes, F0):
            pc = f"contacts/{_safe(name)}"
            self.paths["contacts"][name] = pc
            draw_triad(vis[pc], T, min(0.08 * L, 0.22 * D), radius=0.035 * min(0.08 * L, 0.22 * D))
            pp = f"preload/{_safe(name)}"
            self.paths["preload"][name] = pp
            draw_arrow(vis[pp], *self._force_arrow(T[:3, 3], self.force_scale * F), self.style_preload)
        self._draw_gaps()

        # modes
        self._mode_amp, self._df_scale, self._mode_dF, self.mode_info = {}, {}, {}, {}
        for name, m in self.modes.items():
            mp = f"modes/{_safe(name)}"
            self.paths["modes"][name] = mp
            dF = self._mode_dF[name] = contact_forces_world(lin, m.get("f", lin.c))
            dmax = float(np.linalg.norm(dF, axis=1).max(initial=0.0))
            if dmax <= 1e-9 * self._fref:       # round-off forces (kinematic modes): no arrows
                dmax = 0.0
            pd = self._point_displacement(m, poses0)       # per unit of the mode vector
            qmax = float(np.abs(m.get("q")).max(initial=0.0))
            if self.planar:
                amp, basis = mode_amplitude(m, L, self.scale, self.planar), "planar"
            else:
                amp, basis = display_amplitude(pd, qmax, D, self.scale, dmax, self._fref)
            self._mode_amp[name] = amp
            # δf arrows: the force at full displayed amplitude, largest drawn ARROW_FRACTION * D long
            self._df_scale[name] = ARROW_FRACTION * D / dmax if dmax > 0 else 0.0
            self.mode_info[name] = self._mode_info(name, amp, basis, dmax, pd, qmax)
            self.paths["mode_forces"][name] = {}
            for cname, T, d in zip(lin.contact_names, cposes, dF):
                fp = f"{mp}/forces/{_safe(cname)}"
                self.paths["mode_forces"][name][cname] = fp
                draw_arrow(vis[fp], *self._force_arrow(T[:3, 3], self._df_scale[name] * d), self.style_df)
            self.mode_info[name]["screw_axis"] = None
            if "u" in m.values:
                v, w = u_to_twist(m.get("u"), self.planar)
                if max(np.linalg.norm(v), np.linalg.norm(w)) > 1e-9 * max(1.0, np.abs(m.get("q")).max(initial=0.0)):
                    # the twist with w normalised by the view size so rotations and translations compare;
                    # the screw axis is the part of its line within the view around the object
                    Lt = 1.2 * self.view_radius
                    _, drawn = draw_screw(vis[f"{mp}/twist"], v, w, g_ab[:3, 3], L=Lt, color=TWIST_COLOR,
                                          clip_center=self.view_center, clip_radius=self.view_radius)
                    self.mode_info[name]["screw_axis"] = ("drawn" if drawn else "outside the view") \
                        if np.linalg.norm(w) > 1e-12 else None
            vis[mp].set_property("visible", False)

        self._draw_legend(L)
        self._set_camera()

    def _force_arrow(self, p, vec):
        """``(tail, vector)`` of a contact force arrow at contact point ``p``: in 3D the arrow ends at
        the contact (the finger pushes there; its shaft stays outside the object), planar scenes
        start it there (as in ``graspkit plot`` and the paper's figures)."""
        vec = np.asarray(vec, dtype=float)
        return (np.asarray(p, dtype=float), vec) if self.planar else (np.asarray(p, dtype=float) - vec, vec)

    def _hand_links(self, contact_links) -> set:
        """Links drawn: those moved by the joints of the contacts' deepest common ancestor (the
        hand, when it is part of a robot), or every link when that ancestor is the root. A hand taken
        out of a robot (reduced model, ``hand.collision_links``): its own links."""
        if self.hand.collision_links is not None:
            return {lk for lk in self._link_frames if lk in self.hand.collision_links}
        model = self.hand.model
        chains = []
        for lk in contact_links:
            j = model.frames[self._link_frames[lk]].parentJoint if lk in self._link_frames else 0
            chain = []
            while True:
                chain.append(j)
                if j == 0:
                    break
                j = model.parents[j]
            chains.append(chain[::-1])                       # root ... joint
        lca = 0
        if len(chains) >= 2:
            for level in zip(*chains):
                if len(set(level)) != 1:
                    break
                lca = level[0]
        if lca == 0:
            return set(self._link_frames)

        def below(j):
            while j != 0:
                if j == lca:
                    return True
                j = model.parents[j]
            return False

        return {lk for lk, fid in self._link_frames.items() if below(model.frames[fid].parentJoint)}

    def _draw_skeleton(self, poses0, shown) -> None:
        """Planar hands: each link as a segment between its joint and the next (and its tip frames),
        each joint as a ball, drawn under ``hand/<link>/skeleton`` so they move with the links.
        A joint's origin is the origin of the first link it moves (URDF child links sit on their joint)."""
        model = self.hand.model
        r = 0.01 * self.L
        link_mat = mg.MeshLambertMaterial(color=SKELETON_COLOR)
        joint_mat = mg.MeshLambertMaterial(color=0xF4F4F4)
        owner = {}                                           # joint -> the first body link it moves
        for lk, fid in self._link_frames.items():
            owner.setdefault(model.frames[fid].parentJoint, lk)
        origin = {j: poses0[lk][:3, 3] for j, lk in owner.items() if lk in poses0}
        ends = {j: [] for j in range(model.njoints)}
        for j in range(1, model.njoints):
            if j in origin:
                ends[model.parents[j]].append(origin[j])
        for lk, fid in self._link_frames.items():
            j = model.frames[fid].parentJoint
            if j > 0 and owner.get(j) != lk and lk in poses0:
                ends[j].append(poses0[lk][:3, 3])            # tip frames on the joint's body
        for j in range(1, model.njoints):
            lk = owner.get(j)
            if lk is None or lk not in shown or j not in origin:
                continue
            p = self.paths["hand"].setdefault(lk, f"hand/{_safe(lk)}")
            Tinv = np.linalg.inv(poses0[lk])
            a = (Tinv @ np.append(origin[j], 1.0))[:3]
            node = self.vis[p]["skeleton"]
            node["joint"].set_object(mg.Sphere(1.6 * r), joint_mat)
            node["joint"].set_transform(_scaled_pose(p=a))
            for k, e in enumerate(ends[j]):
                b = (Tinv @ np.append(e, 1.0))[:3]
                n = float(np.linalg.norm(b - a))
                if n < 1e-9:
                    continue
                node[f"link_{k}"].set_object(mg.Cylinder(n, r), link_mat)
                node[f"link_{k}"].set_transform(_scaled_pose(rotation_y_to(b - a), 0.5 * (a + b)))
            self.vis[p].set_transform(poses0[lk])

    def _object_points(self, P, g_ab) -> np.ndarray:
        """Points of the object in {B} whose displacement sets the mode amplitude: the shape's
        extreme points (box / square corners, sphere / circle / cylinder axis points) and the contacts."""
        shape = self.lin.reference.object_shape or {}
        t = shape.get("type")
        Pb = (np.asarray(P, dtype=float) - g_ab[:3, 3]) @ g_ab[:3, :3]
        mesh = _trimesh_shape(shape) if t in ("capsule", "mesh") else None
        if mesh is not None:
            v = mesh.bounds
            pts = np.array([[a, b, c] for a in v[:, 0] for b in v[:, 1] for c in v[:, 2]])
        elif t in ("box", "square"):
            sz = list(shape["size"]) * (2 if len(shape["size"]) == 1 else 1)
            h = np.array((sz + [0.0])[:3], dtype=float) / 2
            pts = np.array([[a, b, c] for a in (-1, 1) for b in (-1, 1) for c in (-1, 1)]) * h
        else:
            if t in ("sphere", "circle", "cylinder"):
                r = float(shape["radius"])
            else:
                r = max(float(np.min(np.linalg.norm(Pb, axis=1))), 1e-6)
            hz = 0.0 if self.planar else (float(shape.get("length") or 0.0) / 2 if t == "cylinder" else r)
            pts = np.array([[r, 0, 0], [-r, 0, 0], [0, r, 0], [0, -r, 0], [0, 0, hz], [0, 0, -hz]])
        self._n_shape_points = len(pts) if t else 0
        return np.vstack([pts, Pb])

    def _palm_center(self, poses0, visuals) -> np.ndarray:
        """World centre of the root link's visuals (its origin without visuals)."""
        root = next(iter(self._link_frames), None)
        if root is None:
            return np.zeros(3)
        T = poses0[root]
        items = visuals.get(root) or []
        if not items:
            return T[:3, 3].copy()
        return np.mean([(T @ Tv)[:3, 3] for _, _, Tv, _ in items], axis=0)

    def _point_displacement(self, m: Mode, poses0) -> float:
        """Largest displacement (m) of a hand contact point or an object point per unit of mode ``m``
        (finite difference of the forward kinematics and of the object pose)."""
        q = m.get("q", self.hand.nz) if "q" in m.values else None
        u = m.get("u") if "u" in m.values else None
        size = max(np.abs(q).max(initial=0.0) if q is not None else 0.0,
                   np.abs(u).max(initial=0.0) if u is not None else 0.0)
        if size < 1e-15:
            return 0.0
        t = 1e-6 / size
        g_ab = self.lin.reference.object_pose
        c0, _ = self._contact_state(poses0)
        links = self._link_poses(t * q) if q is not None else poses0
        c1, g1 = self._contact_state(links, t * u if u is not None else None)
        d = [np.linalg.norm(a[:3, 3] - b[:3, 3]) for a, b in zip(c0, c1)]
        w0 = (g_ab[:3, :3] @ self._obj_points.T).T + g_ab[:3, 3]
        w1 = (g1[:3, :3] @ self._obj_points.T).T + g1[:3, 3]
        d += list(np.linalg.norm(w1 - w0, axis=1))
        return float(max(d, default=0.0)) / t

    def _mode_info(self, name: str, amp: float, basis: str, dmax: float, pd: float, qmax: float) -> dict:
        """``mode_info[name]``: the displacements at the displayed amplitude ``amp`` of a mode whose
        unit vector moves points by ``pd`` (m), joints by ``qmax`` (rad), forces by ``dmax`` (N)."""
        qd = amp * qmax
        return {"amplitude": amp, "basis": basis, "point_displacement": amp * pd, "joint_displacement": qd,
                "joint_saturated": (not self.planar) and qd > 0.8 * JOINT_CAP,
                "force_scale": self._df_scale[name] / amp if amp > 0 and dmax > 0 else 0.0,
                "force_max": amp * dmax if amp > 0 and dmax > 0 else 0.0}

    def modes_legend(self, name: str | None = None) -> str:
        """:meth:`mode_legend` of mode ``name``, or of every mode (None, "all")."""
        names = [name] if name in self.modes else [] if name == "none" else list(self.modes)
        return "\n".join(self.mode_legend(n) for n in names)

    def mode_lines(self, name: str) -> list[str]:
        """The legend of mode ``name`` on screen: what it is, then its scale (two short lines)."""
        i, m = self.mode_info[name], self.modes[name]
        k = list(self.modes).index(name) + 1
        head = f"{m.label} — {name} ({k} of {len(self.modes)})"
        parts = [f"shown ×{i['amplitude']:.3g}"]
        if i["point_displacement"] > 0:
            parts.append(f"points move ≤ {_length(i['point_displacement'])} "
                         f"({100 * i['point_displacement'] / self.object_size:.0f}% of D)")
        if i["joint_displacement"] > 0:
            parts.append(f"joints ≤ {i['joint_displacement']:.2g} rad"
                         + (f" (saturated at {JOINT_CAP:g})" if i["joint_saturated"] else ""))
        if i["force_max"] > 0:
            unit = self.arrow_unit
            parts.append(f"violet δf: {_length(unit)} = {unit / i['force_scale']:.3g} N"
                         f" (largest {i['force_max']:.3g} N)")
        if i.get("screw_axis") == "outside the view":
            parts.append("screw axis outside the view")
        return [head, "; ".join(parts)]

    def mode_legend(self, name: str) -> str:
        """One line: mode ``name``, what it is, and what its displayed amplitude and δf arrows mean."""
        return ": ".join(self.mode_lines(name))

    def legend_lines(self, name: str | None) -> list[str]:
        """The page legend (at most four lines) with mode ``name`` on screen ("none": scene only)."""
        if name == "none" or not self.modes:
            top = ["scene only (no mode shown)" + ("" if self.modes else ": this grasp has no modes")]
        elif name is None or name == "all":
            top = [f"all {len(self.modes)} modes in sequence, {self.seconds_per_mode:g} s each"]
        else:
            top = self.mode_lines(name)
        return top + self._legend_lines

    def _draw_gaps(self, min_gap: float = 1e-6):
        """A red segment ``gaps/<name>`` from the link's nearest point ``p - gap n`` to the contact
        point ``p`` for every contact whose link-object gap exceeds ``min_gap`` (m); penetrations
        (gap < 0) too."""
        for c in self._contact_geometry:
            gap, n = c.get("gap"), c.get("normal")
            if gap is None or n is None or abs(gap) <= min_gap:
                continue
            p = np.asarray(c["point"], dtype=float)
            ends = np.column_stack([p - gap * np.asarray(n, dtype=float), p]).astype(np.float32)
            path = f"gaps/{_safe(c['name'])}"
            self.paths["gaps"][c["name"]] = path
            self.vis[path].set_object(mg.Line(mg.PointsGeometry(ends), mg.LineBasicMaterial(color=0xD02020)))

    def _draw_object(self, g_ab, P, L):
        vis = self.vis
        shape = self.lin.reference.object_shape or None
        mat = mg.MeshLambertMaterial(color=OBJECT_COLOR, opacity=0.55, transparent=True)
        t = shape.get("type") if shape else None
        thick = 0.03 * L if self.planar else None
        Rz = np.array([[1, 0, 0], [0, 0, -1], [0, 1, 0]])      # MeshCat cylinder y axis -> {B} z
        Ts = np.eye(4)
        if t == "sphere":
            geo = mg.Sphere(shape["radius"])
        elif t == "box":
            geo = mg.Box(shape["size"])
        elif t == "square":
            s = list(shape["size"]) * (2 if len(shape["size"]) == 1 else 1)
            geo = mg.Box([s[0], s[1], thick or 0.1 * s[0]])
        elif t in ("cylinder", "circle"):
            geo = mg.Cylinder(shape.get("length") or thick or shape["radius"], shape["radius"])
            Ts = _scaled_pose(Rz)
        elif t in ("capsule", "mesh") and _trimesh_shape(shape) is not None:
            geo = _trimesh_geometry(shape)     # the surface itself (a mesh is drawn, its hull touches)
        else:   # no shape given (or an unreadable mesh): a sphere through the nearest contact
            r = max(float(np.min(np.linalg.norm(P - g_ab[:3, 3], axis=1))), 0.02 * L)
            geo = mg.Cylinder(thick, r) if self.planar else mg.Sphere(r)
            Ts = _scaled_pose(Rz) if self.planar else Ts
        if self.planar:      # slab just below the plane z = 0, so arrows and links stay visible
            Ts = _scaled_pose(p=[0.0, 0.0, -0.6 * thick]) @ Ts
        vis["object/shape"].set_object(geo, mat)
        vis["object/shape"].set_transform(Ts)
        size = min(0.12 * L, 0.3 * self.object_size)
        draw_triad(vis["object/frame"], np.eye(4), size, radius=0.03 * size)
        vis["object"].set_transform(g_ab)

    def _view(self):
        """Default camera: offset ``v`` from the view centre (world, z up) and the screen's right
        and up axes. Planar: from the top, the whole hand in the frame. 3D: looking from the
        object's side of the palm (palm centre -> object centre), turned sideways and raised, so the
        palm never hides the grasp; the object and the contacts fill the frame."""
        half = math.tan(math.radians(FOV_DEG) / 2)
        if self.planar:
            ext = self._frame_extent
            d = 1.3 * max(0.5 * ext[1] / half, 0.5 * ext[0] / (1.33 * half), 1e-3)
            return np.array([0.0, -0.02 * d, d]), np.array([1.0, 0.0, 0.0]), np.array([0.0, 1.0, 0.0])
        n = self.lin.reference.object_pose[:3, 3] - self._hand_center
        n = n / np.linalg.norm(n) if np.linalg.norm(n) > 1e-9 else np.array([0.9, -1.0, 0.7]) / np.linalg.norm([0.9, -1.0, 0.7])
        z = np.array([0.0, 0.0, 1.0])
        up = z - n * (n @ z)
        up = up / np.linalg.norm(up) if np.linalg.norm(up) > 0.3 else np.array([0.0, 1.0, 0.0])
        side = np.cross(n, up)
        a, b = VIEW_TURN
        v = n + a * side + b * up
        v = 1.8 * self.view_radius / math.sin(math.radians(FOV_DEG) / 2) * v / np.linalg.norm(v)
        f = -v / np.linalg.norm(v)
        right = np.cross(f, z)
        right = right / np.linalg.norm(right) if np.linalg.norm(right) > 1e-6 else np.array([1.0, 0.0, 0.0])
        return v, right, np.cross(right, f)

    def _draw_legend(self, L):
        D = self.object_size
        fref = _nice(self._fref)
        bar = fref * self.force_scale
        self.arrow_unit = unit = _nice(0.25 * D)          # "1 cm of arrow = ... N"
        pre = (f"orange: preload, {_length(unit)} = {unit / self.force_scale:.3g} N (bar {fref:g} N)"
               if np.any(self._F0) else "no preload (this grasp has no preload)")
        self._legend_lines = [
            f"{pre}; object size D = {_length(D)}",
            "violet: δf · black: object velocity, screw axis · frames x y z: red green blue"]
        if self.hidden_links:
            self._legend_lines[-1] += f" · {len(self.hidden_links)} links of the robot not drawn"
        self.legend = "\n".join(self._legend_lines)
        v, right, up = self._view()
        self._screen = (right, up)
        dist = float(np.linalg.norm(v))
        h = dist * math.tan(math.radians(FOV_DEG) / 2)     # half height of the view at its centre
        # below the framed content, in the margin the camera leaves (left half of the view)
        content = 0.5 * self._frame_extent[1] if self.planar else self.view_radius
        base = self.view_center - 0.6 * h * right - 0.5 * (content + h) * up
        if not np.any(self._F0):                 # no preload: no force bar to read arrows against
            self.paths["legend"] = "legend"
            return
        draw_arrow(self.vis["legend/force_bar"], base, bar * right, self.style_preload)
        try:       # a textured plane facing the default camera (+z of the label toward the viewer)
            R = np.column_stack([right, up, np.cross(right, up)])
            text_label(self.vis["legend/text"], f"preload {fref:g} N", position=base + (bar + 0.03 * h) * right,
                       height=0.06 * h, R=R)
        except Exception:  # noqa: BLE001 (PIL missing a font: keep the printed legend)
            pass
        self.paths["legend"] = "legend"

    def _set_camera(self):
        # OrbitControls aims at the world origin (Object3D.lookAt takes world coordinates), so the
        # content is centred there: /meshcat carries the translation -view_center.
        vis, c = self.vis, self.view_center
        v, _, _ = self._view()
        vis["/meshcat"].set_transform(_scaled_pose(p=-c))
        pos = [v[0], v[2], -v[1]]          # rotated frame (x, y, z) -> world (x, -z, y)
        dist = float(np.linalg.norm(v))
        vis["/Cameras/default/rotated/<object>"].set_property("position", [float(x) for x in pos])
        vis["/Cameras/default/rotated/<object>"].set_property("far", float(50 * max(dist, self.L)))
        vis["/Cameras/default/rotated/<object>"].set_property("near", float(0.01 * dist))
        # MeshCat's 1 m grid and world axes cut through a hand-sized scene (the palm plane is z = 0)
        vis["/Grid"].set_property("visible", False)
        vis["/Axes"].set_property("visible", False)

    # posing -------------------------------------------------------------------------------------
    def _state(self, name: str | None, s: float):
        """Link poses, contact poses, object pose, object rotation since the reference and the mode, for
        mode ``name`` at phase ``s``."""
        m = self.modes.get(name) if name else None
        amp = self._mode_amp.get(name, 0.0) * s if m else 0.0
        dq = amp * m.get("q", self.hand.nz) if m and "q" in m.values else None
        if dq is not None and not self.planar:
            dq = saturate(dq)         # free fingers: at most ±1 rad (see animate.display_amplitude)
        du = amp * m.get("u") if m and "u" in m.values else None
        links = self._link_poses(dq)
        cposes, g = self._contact_state(links, du)
        R = g[:3, :3] @ self.lin.reference.object_pose[:3, :3].T
        return links, cposes, g, R, m

    def _pose(self, target, name: str | None, s: float, arrow) -> None:
        """Pose hand, object, contact frames, preload and δf arrows of mode ``name`` at phase ``s``
        on ``target`` (the visualizer with :func:`set_arrow`, or an animation frame with
        :func:`animate_arrow`)."""
        links, cposes, g, R, m = self._state(name, s)
        for link, p in self.paths["hand"].items():
            target[p].set_transform(links[link])
        target["object"].set_transform(g)
        for (cname, pc), T, F in zip(self.paths["contacts"].items(), cposes, self._F0):
            target[pc].set_transform(T)
            arrow(target[self.paths["preload"][cname]], *self._force_arrow(T[:3, 3], self.force_scale * (R @ F)),
                  self.style_preload)
        if m is not None:
            for (cname, fp), T, d in zip(self.paths["mode_forces"][name].items(), cposes, self._mode_dF[name]):
                arrow(target[fp], *self._force_arrow(T[:3, 3], self._df_scale[name] * s * (R @ d)), self.style_df)

    def set_phase(self, name: str | None, s: float) -> None:
        """Pose the scene statically at ``s`` (in [-1, 1]) of mode ``name``'s displayed amplitude."""
        self._pose(self.vis, name, s, set_arrow)

    def show_mode(self, name: str | None = None, *, animate: bool = True, phase: float | None = None,
                  repetitions: int = 1000) -> str | None:
        """Make mode ``name`` visible (others hidden) and start its animation (or pose it at
        ``phase``). ``"none"``: the scene alone (no mode, reference pose); None or ``"all"``: every
        mode, animated in turn. Returns the resolved mode name (None for the sequence)."""
        name = resolve_mode(self.modes, name)
        self.current_mode = name
        for n, p in self.paths["modes"].items():
            self.vis[p].set_property("visible", name is None or n == name)
        if name == "none":
            self.vis.set_animation(self._rest_animation(), play=True, repetitions=1)
            self.set_phase(None, 0.0)
            self._write_live_page()
            return name
        if phase is not None:
            self.set_phase(name, phase)
        elif name is not None:
            self.set_phase(name, 0.0)
        if animate and self.modes:
            self.vis.set_animation(self.animation(name), play=True, repetitions=repetitions)
        self._write_live_page()
        return name

    def _rest_animation(self) -> manim.Animation:
        """Two identical frames of the reference pose: replaces a running mode animation."""
        anim = manim.Animation(default_framerate=self.fps)
        for i in (0, 1):
            with anim.at_frame(self.vis, i) as fr:
                self._pose(fr, None, 0.0, animate_arrow)
        return anim

    def animation(self, name: str | None = None) -> manim.Animation:
        """A MeshCat animation of mode ``name`` (None: all modes in sequence): joints and object
        move by ``s(t) δq``, ``s(t) δu`` with ``s = amplitude sin(2 pi t / T)``; δf arrows grow and
        shrink with ``s``; in the sequence, each mode's group is shrunk to nothing outside its turn."""
        names = list(self.modes) if name is None else [name]
        anim = manim.Animation(default_framerate=self.fps)
        n = self._frames_per_mode
        frame = 0
        for nm in names:
            for i in range(n + 1):
                s = math.sin(2 * math.pi * i / n)
                with anim.at_frame(self.vis, frame + i) as fr:
                    self._pose(fr, nm, s, animate_arrow)
                    for other, mp in self.paths["modes"].items():
                        if name is None or other == nm:     # undo a sequence's shrinking
                            k = 1.0 if other == nm else TINY
                            fr[mp].set_property("scale", "vector3", [k, k, k])
            frame += n + 1
        return anim

    @property
    def _frames_per_mode(self) -> int:
        return max(int(round(self.fps * self.seconds_per_mode)), 4)

    # the page panel -------------------------------------------------------------------------------
    def _commands(self, name: str | None) -> list[bytes]:
        """Packed MeshCat commands (as the server would forward them) that show ``name`` (computed
        once per mode: the scene's modes and amplitudes do not change after it is built)."""
        cache = self.__dict__.setdefault("_command_cache", {})
        if name not in cache:
            cache[name] = self._pack_commands(name)
        return cache[name]

    def _pack_commands(self, name: str | None) -> list[bytes]:
        import umsgpack
        from meshcat.commands import SetAnimation, SetProperty

        cmds = [SetProperty("visible", bool(name is None or n == name), self.vis[p].path)
                for n, p in self.paths["modes"].items()]
        anim = self._rest_animation() if name == "none" else self.animation(name)
        cmds.append(SetAnimation(anim, play=True, repetitions=1 if name == "none" else 1000))
        return [umsgpack.packb(c.lower()) for c in cmds]

    def panel(self, *, apply_initial: bool = False) -> str:
        """The page panel (:mod:`graspkit.viz.page`): mode selector and legend, the current mode first."""
        from .page import ModeEntry, panel_html

        entries = [ModeEntry(n, f"{k}. {m.label}", self.legend_lines(n), self._commands(n))
                   for k, (n, m) in enumerate(self.modes.items(), 1)]
        entries.append(ModeEntry("none", "scene only", self.legend_lines("none"), self._commands("none")))
        if len(self.modes) > 1:           # the page plays the modes' own commands in turn: no extra data
            entries.append(ModeEntry("all", "all, in sequence", self.legend_lines("all"), []))
        cur = self.current_mode
        initial = "all" if cur is None and len(self.modes) > 1 else (cur if cur in self.modes else "none")
        apply_initial = apply_initial or initial == "all"
        return panel_html(self.grasp.name or self.hand.name, entries, initial,
                          seconds_per_mode=(self._frames_per_mode + 1) / self.fps, sequence=list(self.modes),
                          apply_initial=apply_initial, toggles={"object": self._visibility_commands("object/shape")})

    def _visibility_commands(self, path: str) -> tuple[list[bytes], list[bytes]]:
        """Packed ``set_property visible`` commands (show, hide) of scene path ``path``."""
        import umsgpack
        from meshcat.commands import SetProperty

        return tuple([umsgpack.packb(SetProperty("visible", v, self.vis[path].path).lower())] for v in (True, False))

    def _write_live_page(self) -> None:
        if self.server is not None:
            from .page import live_page

            tmp = self.server.page_path.with_suffix(".tmp")
            tmp.write_text(live_page(self.panel()), encoding="utf-8")
            tmp.replace(self.server.page_path)

    # output -------------------------------------------------------------------------------------
    def static_html(self, *, legend: bool = True) -> str:
        """A standalone HTML page of the current scene (renders offline), with the panel
        (mode selector and legend; ``legend=False``: MeshCat's page alone)."""
        from .page import static_page

        html = self.vis.static_html()
        return static_page(html, self.panel(apply_initial=False)) if legend else html

    def save_html(self, path, inputs=None, **kw) -> Path:
        """Write :meth:`static_html` to ``path`` safely (:func:`graspkit.io.output.write_text`;
        never over one of ``inputs``, a mapping path -> what)."""
        from ..io.output import write_text

        write_text(path, self.static_html(**kw), inputs, option="--html")
        return Path(path)

    def close(self) -> None:
        """Stop the viewer server (if this scene started it) and close the ZMQ socket."""
        try:
            self.vis.window.zmq_socket.close(linger=0)
        except Exception:  # noqa: BLE001
            pass
        if self.server is not None:
            self.server.stop()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def _length(x: float) -> str:
    return f"{1000 * x:.3g} mm" if abs(x) < 0.1 else f"{x:.3g} m"


def _visual_extent(T_link, kind, prm, T_vis) -> np.ndarray:
    """World points bounding one URDF visual (box corners; sphere / cylinder / mesh: centre ± radius)."""
    T = T_link @ T_vis
    if kind == "box":
        h = np.asarray(prm["size"], dtype=float) / 2
        c = np.array([[a, b, e] for a in (-1, 1) for b in (-1, 1) for e in (-1, 1)]) * h
        return (T[:3, :3] @ c.T).T + T[:3, 3]
    r = prm.get("radius", 0.0) + (0.5 * prm.get("length", 0.0) if kind == "cylinder" else 0.0)
    return T[:3, 3] + np.vstack([np.eye(3) * r, -np.eye(3) * r])


def extra_model_modes(model: str, lin, *, problem=None, rtol=None) -> dict:
    """The modes of actuation ``model`` (e.g. "elastic"), renamed ``<model>_<name>``, labelled ``[<model>]``."""
    if problem is not None:
        system = problem.system(model)
    else:
        from ..core.fgm import build_fgm

        system = build_fgm(lin, model=model)
    out = {}
    for name, m in compute_modes(system, lin, rtol=rtol).items():
        n = f"{model}_{name}"
        out[n] = Mode(n, m.kind, f"[{model}] {m.label}", m.values)
    return out


class _quiet:
    """Silence MeshCat's 'You can open the visualizer...' print."""

    def __enter__(self):
        import io
        import contextlib

        self._cm = contextlib.redirect_stdout(io.StringIO())
        self._cm.__enter__()

    def __exit__(self, *exc):
        self._cm.__exit__(*exc)


def scene_paths_in_html(html: str) -> set[str]:
    """MeshCat paths of the drawing commands embedded in a static page (decodes the msgpack
    payloads): an independent check of what the page holds."""
    import base64

    import umsgpack

    out = set()
    for b64 in re.findall(r"data:application/octet-binary;base64,([A-Za-z0-9+/=]+)", html):
        try:
            cmd = umsgpack.unpackb(base64.b64decode(b64))
        except Exception:  # noqa: BLE001
            continue
        if isinstance(cmd, dict) and "path" in cmd:
            out.add(str(cmd["path"]))
    return out
