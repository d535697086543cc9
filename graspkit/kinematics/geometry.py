"""Collision geometry of the object and of the hand links, nearest point pairs, gaps and normals.

Everything is a coal collision object (coal ships with Pinocchio):

* the **object**: ``sphere`` (radius), ``box`` (size: 3 full side lengths), ``cylinder`` (radius,
  length along the {B} z axis), ``capsule`` (radius, length of the segment between the two
  hemisphere centres, along {B} z), ``mesh`` (a file read by trimesh, optional ``scale``; its
  **convex hull** is used for contact, the mesh itself is drawn), and the planar ``circle`` /
  ``square`` of plane-xy problems (a cylinder / box whose z extent is 10x the in-plane size).
  It sits at the object pose ``g_ab`` (4x4, world frame {A}).
* the **hand**: the URDF's ``<collision>`` elements (:func:`pinocchio.buildGeomFromUrdf`; a mesh
  is replaced by its convex hull), plus shapes given per link in link coordinates, which replace
  the URDF's geometry of that link (:func:`hand_geometry`).

Nearest points (:func:`nearest_pair`): for every collision object of a link, coal's GJK/EPA
distance with tight tolerances (1e-12) gives the signed distance (``gap`` > 0 separated, < 0
penetrating, metres) and the witness points on both surfaces. The contact point is the witness
point on the **object's** surface; the contact normal is the object's **inward** surface normal
there, computed analytically for primitives (:meth:`ObjectGeometry.inward_normal`: sphere
``-p/|p|``, box face, cylinder side or cap, capsule ``-(p - p_axis)/r``; at edges and corners the
direction between the witness points), and from the hull's face planes for meshes.
"""

from __future__ import annotations

import threading
from dataclasses import dataclass, field, replace
from pathlib import Path

import coal
import numpy as np
import pinocchio as pin

from ..exceptions import ModelError
from ..io.file_state import file_state

__all__ = ["read_mesh", "OBJECT_SHAPES", "LINK_SHAPES", "ObjectGeometry", "HandGeometry", "NearestPair", "shape_geometry",
           "object_geometry", "hand_geometry", "nearest_pair", "nearest_pairs", "point_distances"]

OBJECT_SHAPES = ("sphere", "box", "cylinder", "capsule", "mesh", "circle", "square")
LINK_SHAPES = ("sphere", "box", "cylinder", "capsule", "point", "mesh")
PLANAR_DEPTH = 10.0       # z extent of a planar circle / square, in multiples of its in-plane size
_EDGE_TOL = 1e-9          # a point within this of two faces is on an edge (m)


def _request() -> coal.DistanceRequest:
    req = coal.DistanceRequest()
    req.enable_signed_distance = True
    req.gjk_tolerance = 1e-12
    req.epa_tolerance = 1e-12
    return req


_REQ = _request()


def _transform(g: np.ndarray) -> coal.Transform3s:
    return coal.Transform3s(np.ascontiguousarray(g[:3, :3]), np.ascontiguousarray(g[:3, 3]))


def read_mesh(path, scale=1.0):
    """The triangle mesh of a file (trimesh, any format it reads) with ``scale`` (a number or one per
    axis) applied to its vertices: the one reader of object meshes (contact geometry and drawings).
    Raises what trimesh raises for an unreadable file."""
    import trimesh

    mesh = trimesh.load(str(path), force="mesh")
    mesh.apply_scale(np.broadcast_to(np.asarray(1.0 if scale is None else scale, dtype=float), (3,)))
    return mesh


def _load_mesh(spec: dict, base_dir: Path | None):
    import trimesh

    fn = spec.get("file")
    if not fn:
        raise ModelError("a mesh needs file (a path to an STL/OBJ/PLY/... file)")
    p = Path(str(fn)).expanduser()
    if not p.is_absolute() and base_dir is not None:
        p = Path(base_dir) / p
    if not p.is_file():
        raise ModelError(f"mesh file not found: {p}")
    try:
        verts = np.asarray(read_mesh(p, spec.get("scale", 1.0)).vertices, dtype=float)
    except Exception as err:  # noqa: BLE001 (trimesh raises many kinds)
        raise ModelError(f"cannot read mesh {p}: {err}") from None
    if verts.ndim != 2 or len(verts) < 4 or not np.all(np.isfinite(verts)):
        raise ModelError(f"cannot read mesh {p}: it has no usable vertices")
    try:
        hull = trimesh.Trimesh(vertices=verts, process=False).convex_hull
    except Exception as err:  # noqa: BLE001 (qhull errors)
        raise ModelError(f"mesh {p}: no convex hull ({err}); is it flat?") from None
    if hull.volume <= 0:
        raise ModelError(f"mesh {p}: its convex hull has no volume (a flat mesh)")
    return p, verts, hull


def _convex(points: np.ndarray) -> coal.ConvexBase:
    v = coal.StdVec_Vec3s()
    for x in np.asarray(points, dtype=float):
        v.append(x)
    return coal.Convex.convexHull(v, False, None)


def shape_geometry(spec: dict, base_dir: Path | None = None):
    """A coal collision geometry from a shape mapping ``{type, radius, size, length, file, scale}``
    (units m; box ``size`` = full side lengths; cylinder/capsule along local z).

    Returns ``(geometry, extra)``; ``extra`` holds a mesh's path, vertices and trimesh hull.
    Raises ModelError for an unsupported type or missing / unreadable parameters and files.
    """
    t = spec.get("type")

    def need(k):
        v = spec.get(k)
        if v is None:
            raise ModelError(f"a {t} needs {k}")
        return v
    extra: dict = {}
    if t == "sphere":
        g = coal.Sphere(float(need("radius")))
    elif t == "point":
        g = coal.Sphere(0.0)
    elif t == "box":
        s = [float(x) for x in need("size")]
        if len(s) != 3:
            raise ModelError(f"a box needs 3 side lengths, got {len(s)}")
        g = coal.Box(*s)
    elif t == "cylinder":
        g = coal.Cylinder(float(need("radius")), float(need("length")))
    elif t == "capsule":
        g = coal.Capsule(float(need("radius")), float(need("length")))
    elif t == "circle":
        r = float(need("radius"))
        g = coal.Cylinder(r, 2 * PLANAR_DEPTH * r)
    elif t == "square":
        s = [float(x) for x in need("size")]
        s = s * 2 if len(s) == 1 else s
        g = coal.Box(s[0], s[1], PLANAR_DEPTH * max(s))
    elif t == "mesh":
        path, verts, hull = _load_mesh(spec, base_dir)
        g = _convex(hull.vertices)
        extra = {"path": path, "vertices": verts, "hull": hull}
    else:
        raise ModelError(f"unsupported shape type {t!r} (supported: {', '.join(OBJECT_SHAPES + ('point',))})")
    return g, extra


@dataclass
class ObjectGeometry:
    """The object's collision geometry at the pose ``pose`` (4x4 ``g_ab``, world frame).

    ``kind``: the shape type; ``params``: its parameters; ``geometry``: the coal object (convex hull
    for meshes); ``hull_planes`` (meshes): outward unit normals ``n_k`` and offsets ``d_k`` of the
    hull's faces in {B} (``n_k . p = d_k`` on face k).
    """

    kind: str
    params: dict
    geometry: object
    pose: np.ndarray
    mesh_path: Path | None = None
    hull_planes: tuple[np.ndarray, np.ndarray] | None = None
    _tf: object = field(default=None, repr=False)

    def __post_init__(self):
        self.pose = np.asarray(self.pose, dtype=float)
        self._tf = _transform(self.pose)

    @property
    def transform(self) -> coal.Transform3s:
        return self._tf

    def moved(self, g) -> "ObjectGeometry":
        """The same object at ``g @ pose`` (``g`` 4x4: a rigid motion of the world)."""
        return replace(self, pose=np.asarray(g, dtype=float) @ self.pose, _tf=None)

    def to_body(self, p_world) -> np.ndarray:
        R, t = self.pose[:3, :3], self.pose[:3, 3]
        return R.T @ (np.asarray(p_world, dtype=float) - t)

    def signed_distance(self, p_world) -> float:
        """Signed distance (m) of a world point from the surface: > 0 outside, < 0 inside.

        Closed form for primitives (coal's EPA is unreliable for a point exactly on a face); for a
        mesh the hull's face planes inside and coal's distance outside."""
        p = self.to_body(p_world)
        t, prm = self.kind, self.params
        if t == "sphere":
            return float(np.linalg.norm(p) - prm["radius"])
        if t == "capsule":
            h = 0.5 * float(prm["length"])
            return float(np.linalg.norm(p - [0.0, 0.0, np.clip(p[2], -h, h)]) - prm["radius"])
        if t in ("cylinder", "circle", "box", "square"):
            if t in ("box", "square"):
                s = np.asarray(prm["size"], dtype=float)
                h = 0.5 * (s if t == "box" else np.r_[np.resize(s, 2), PLANAR_DEPTH * s.max()])
                e = np.abs(p) - h
            else:
                r = float(prm["radius"])
                hz = 0.5 * (float(prm["length"]) if t == "cylinder" else 2 * PLANAR_DEPTH * r)
                e = np.array([np.hypot(p[0], p[1]) - r, abs(p[2]) - hz])
            return float(np.linalg.norm(np.maximum(e, 0.0)) + min(e.max(), 0.0))
        N, d = self.hull_planes
        inside = float((N @ p - d).max())
        if inside <= 0:
            return inside
        res = coal.DistanceResult()
        return float(coal.distance(_POINT, _transform(_translation(p_world)), self.geometry, self._tf, _REQ, res))

    def inward_normal(self, p_world, toward=None) -> np.ndarray:
        """Unit inward surface normal (world axes) at the surface point ``p_world``.

        Analytic for primitives; the hull face for meshes. On an edge or corner (box, cylinder rim,
        hull edge) the normal is not unique: it is ``toward`` (a world direction pointing into the
        object, e.g. from the finger's witness point to the object's) when given, else the
        normalised mean of the adjacent faces' normals.
        """
        p = self.to_body(p_world)
        t, prm = self.kind, self.params
        R = self.pose[:3, :3]
        faces = None
        if t == "sphere":
            n = -p / np.linalg.norm(p)
        elif t == "capsule":
            h = 0.5 * float(prm["length"])
            a = np.array([0.0, 0.0, np.clip(p[2], -h, h)])
            n = -(p - a) / np.linalg.norm(p - a)
        elif t in ("cylinder", "circle"):
            r = float(prm["radius"])
            h = 0.5 * (float(prm["length"]) if t == "cylinder" else 2 * PLANAR_DEPTH * r)
            rho = float(np.hypot(p[0], p[1]))
            faces = []
            if abs(rho - r) <= 1e-7 * max(1.0, r) + _EDGE_TOL:
                faces.append(-np.array([p[0], p[1], 0.0]) / rho)
            if abs(abs(p[2]) - h) <= _EDGE_TOL + 1e-7 * max(1.0, h):
                faces.append(np.array([0.0, 0.0, -np.sign(p[2])]))
            if not faces:      # not on the surface: the nearest feature
                faces = [-np.array([p[0], p[1], 0.0]) / rho] if r - rho < h - abs(p[2]) else \
                    [np.array([0.0, 0.0, -np.sign(p[2])])]
        elif t in ("box", "square"):
            s = np.asarray(prm["size"], dtype=float)
            if t == "square":
                s = np.r_[np.resize(s, 2), PLANAR_DEPTH * s.max()]
            h = 0.5 * s
            slack = h - np.abs(p)
            on = np.flatnonzero(np.abs(slack) <= _EDGE_TOL + 1e-7 * h)
            if on.size == 0:
                on = [int(np.argmin(slack))]
            faces = [-np.sign(p[k]) * np.eye(3)[k] for k in on]
        elif t == "mesh":
            N, d = self.hull_planes
            res = N @ p - d
            on = np.flatnonzero(np.abs(res) <= _EDGE_TOL + 1e-7 * np.abs(d).max())
            if on.size == 0:
                on = [int(np.argmax(res))]
            cand = []
            for k in on:        # coplanar triangles of one facet count once
                if not any(np.dot(N[k], c) > 1 - 1e-9 for c in cand):
                    cand.append(N[k])
            faces = [-c for c in cand]
        else:  # pragma: no cover (constructed only from OBJECT_SHAPES)
            raise ModelError(f"unsupported shape type {t!r}")
        if faces is not None:
            if len(faces) == 1:
                n = faces[0]
            elif toward is not None and np.linalg.norm(toward) > 0:
                return np.asarray(toward, dtype=float) / np.linalg.norm(toward)
            else:
                n = np.sum(faces, axis=0)
                n = n / np.linalg.norm(n)
        return R @ n


_POINT = coal.Sphere(0.0)


def _translation(p) -> np.ndarray:
    g = np.eye(4)
    g[:3, 3] = np.asarray(p, dtype=float)
    return g


def object_geometry(shape: dict, pose=None, *, base_dir: Path | None = None) -> ObjectGeometry:
    """:class:`ObjectGeometry` of a shape mapping (see :func:`shape_geometry`) at pose ``g_ab``."""
    if not isinstance(shape, dict) or shape.get("type") in (None, "none"):
        raise ModelError("the object has no shape; give object.shape (sphere, box, cylinder, capsule or mesh)")
    if shape["type"] not in OBJECT_SHAPES:
        raise ModelError(f"unsupported object shape {shape['type']!r} (supported: {', '.join(OBJECT_SHAPES)})")
    g, extra = shape_geometry(shape, base_dir)
    planes = None
    if shape["type"] == "mesh":
        hull = extra["hull"]
        N = np.asarray(hull.face_normals, dtype=float)
        planes = (N, np.einsum("ij,ij->i", N, np.asarray(hull.vertices)[hull.faces[:, 0]]))
    return ObjectGeometry(shape["type"], dict(shape), g, np.eye(4) if pose is None else pose,
                          mesh_path=extra.get("path"), hull_planes=planes)


# ----------------------------------------------------------------------------------------------
# hand geometry
@dataclass
class HandGeometry:
    """Collision geometry of a hand: a Pinocchio GeometryModel over ``hand.model`` and, per link
    name, the indices of its collision objects (``by_link``). ``sources[link]`` says where a
    link's geometry came from (``"urdf"`` or ``"config"``)."""

    hand: object
    model: pin.GeometryModel
    by_link: dict[str, list[int]]
    sources: dict[str, str]

    def link_objects(self, link: str, *, key: str = "link_geometry") -> list[int]:
        """Collision object indices of ``link``; ModelError naming the config key that gives one."""
        ids = self.by_link.get(link)
        if not ids:
            raise ModelError(f"link {link!r} has no collision geometry; give one in {key}.{link} "
                             "(e.g. {type: sphere, radius: 0.01, position: [0, 0, 0]})")
        return ids


def _placement(spec: dict) -> pin.SE3:
    R = np.eye(3)
    if spec.get("rotation") is not None:
        R = np.asarray(spec["rotation"], dtype=float)
    elif spec.get("rpy") is not None:
        R = pin.rpy.rpyToMatrix(*[float(x) for x in spec["rpy"]])
    return pin.SE3(R, np.asarray(spec.get("position") or [0.0, 0.0, 0.0], dtype=float))


def _urdf_keeping_collisions(path, links) -> str:
    """The URDF text with the ``<collision>`` elements of every link not in ``links`` removed."""
    import xml.etree.ElementTree as ET

    root = ET.parse(path).getroot()
    keep = set(links)
    for link in root.iter("link"):
        if link.get("name") not in keep:
            for c in link.findall("collision"):
                link.remove(c)
    return ET.tostring(root, encoding="unicode")


#: the URDF collision objects of loaded hands: key (below) -> (Pinocchio model, objects)
_URDF_GEOMETRY: dict[tuple, tuple] = {}
_URDF_GEOMETRY_SIZE = 16
_URDF_GEOMETRY_LOCK = threading.Lock()


def _urdf_collision_objects(hand) -> tuple:
    """``(link, name, parent joint, parent frame, placement, coal geometry)`` of every ``<collision>``
    element of the hand's URDF (a mesh replaced by its convex hull), read by
    :func:`pinocchio.buildGeomFromUrdf`.

    Cached per process for the same Pinocchio model (hands loaded from one unchanged URDF share
    it), URDF and mesh files in the same state (device, inode, size, mtime), package folders and
    kept links; the coal geometries are shared (nothing changes them after they are built)."""
    model = hand.model
    keep = hand.collision_links                      # a hand out of a robot: only its links' meshes
    key = (id(model), file_state(hand.urdf_path), tuple(str(d) for d in hand.package_dirs),
           None if keep is None else tuple(sorted(keep)), tuple(file_state(m) for m in hand.mesh_files))
    hit = _URDF_GEOMETRY.get(key)
    if hit is not None and hit[0] is model:
        return hit[1]
    try:
        if keep is None:
            gm = pin.buildGeomFromUrdf(model, str(hand.urdf_path), pin.GeometryType.COLLISION,
                                       package_dirs=list(hand.package_dirs))
        else:
            gm = pin.buildGeomFromUrdfString(model, _urdf_keeping_collisions(hand.urdf_path, keep),
                                             pin.GeometryType.COLLISION, package_dirs=list(hand.package_dirs))
    except Exception as err:  # noqa: BLE001 (pinocchio raises ValueError/RuntimeError)
        raise ModelError(f"{hand.name}: cannot read the URDF's collision geometry: {err}") from None
    objects = []
    for go in gm.geometryObjects:
        geo = go.geometry
        if isinstance(geo, coal.BVHModelBase):      # a mesh: its convex hull
            geo.buildConvexRepresentation(False)
            geo = _convex(np.asarray(geo.convex.points()))
        objects.append((model.frames[go.parentFrame].name, go.name, go.parentJoint, go.parentFrame,
                        pin.SE3(go.placement), geo))
    objects = tuple(objects)
    with _URDF_GEOMETRY_LOCK:
        while len(_URDF_GEOMETRY) >= _URDF_GEOMETRY_SIZE:
            _URDF_GEOMETRY.pop(next(iter(_URDF_GEOMETRY)))
        _URDF_GEOMETRY[key] = (model, objects)
    return objects


def hand_geometry(hand, link_shapes: dict | None = None, *, base_dir: Path | None = None,
                  urdf: bool = True) -> HandGeometry:
    """Collision geometry of ``hand`` (:class:`graspkit.hand.Hand`): the URDF's ``<collision>``
    elements (meshes replaced by their convex hulls) and ``link_shapes`` ``{link: shape or [shapes]}``,
    each shape a mapping as in :func:`shape_geometry` (``point`` allowed) plus ``position`` /
    ``rotation`` or ``rpy`` in link coordinates. A link named in ``link_shapes`` loses its URDF geometry.
    """
    model = hand.model
    urdf_objects = _urdf_collision_objects(hand) if urdf and hand.urdf_path is not None else ()
    link_shapes = dict(link_shapes or {})
    out = pin.GeometryModel()
    by_link: dict[str, list[int]] = {}
    sources: dict[str, str] = {}
    for link, name, parent_joint, parent_frame, placement, geo in urdf_objects:
        if link in link_shapes:
            continue
        g2 = pin.GeometryObject(name, parent_joint, parent_frame, placement, geo)
        by_link.setdefault(link, []).append(out.addGeometryObject(g2))
        sources[link] = "urdf"
    for link, specs in link_shapes.items():
        fid = hand.link_frame_id(link)
        fr = model.frames[fid]
        for k, spec in enumerate(specs if isinstance(specs, list) else [specs]):
            geo, _ = shape_geometry(spec, base_dir)
            M = fr.placement * _placement(spec)          # joint frame <- link frame <- shape
            go = pin.GeometryObject(f"{link}_cfg_{k}", fr.parentJoint, fid, M, geo)
            by_link.setdefault(link, []).append(out.addGeometryObject(go))
        sources[link] = "config"
    return HandGeometry(hand, out, by_link, sources)


# ----------------------------------------------------------------------------------------------
# nearest points
@dataclass
class NearestPair:
    """Nearest points of a link and the object (world frame, m).

    ``point``: on the object's surface (the contact point); ``point_link``: on the link's surface;
    ``normal``: the object's inward unit normal at ``point``; ``gap``: signed distance (> 0
    separated, < 0 penetration depth); ``geometry``: the link's collision object used.
    """

    link: str
    point: np.ndarray
    point_link: np.ndarray
    normal: np.ndarray
    gap: float
    geometry: str


def _link_pose_world(data: pin.Data, go) -> np.ndarray:
    return (data.oMi[go.parentJoint] * go.placement).homogeneous


def nearest_pair(hgeom: HandGeometry, link: str, obj: ObjectGeometry, q=None, *, fk: bool = True,
                 key: str = "link_geometry") -> NearestPair:
    """Nearest point pair of ``link``'s collision geometry and the object at the full configuration
    ``q`` (default: the hand's current ``q``). ``fk=False`` reuses the hand's current forward
    kinematics (after :func:`nearest_pairs` or :func:`pinocchio.forwardKinematics`)."""
    hand = hgeom.hand
    if fk:
        pin.forwardKinematics(hand.model, hand.data, hand.q if q is None else np.asarray(q, dtype=float))
    best = None
    for gid in hgeom.link_objects(link, key=key):
        go = hgeom.model.geometryObjects[gid]
        res = coal.DistanceResult()
        d = coal.distance(go.geometry, _transform(_link_pose_world(hand.data, go)), obj.geometry, obj.transform,
                          _REQ, res)
        if best is None or d < best[0]:
            best = (float(d), np.array(res.getNearestPoint1()), np.array(res.getNearestPoint2()), go.name)
    d, p_link, p_obj, name = best
    toward = (p_obj - p_link) if d > 0 else (p_link - p_obj)
    if np.linalg.norm(toward) < 1e-12:
        toward = None
    return NearestPair(link, p_obj, p_link, obj.inward_normal(p_obj, toward), d, name)


def nearest_pairs(hgeom: HandGeometry, links, obj: ObjectGeometry, q=None, *,
                  key: str = "link_geometry") -> list[NearestPair]:
    """:func:`nearest_pair` for several links at one forward kinematics pass."""
    hand = hgeom.hand
    pin.forwardKinematics(hand.model, hand.data, hand.q if q is None else np.asarray(q, dtype=float))
    return [nearest_pair(hgeom, ln, obj, fk=False, key=key) for ln in links]


def point_distances(hgeom: HandGeometry, link: str, obj: ObjectGeometry, p_world, q=None) -> tuple[float, float]:
    """Distances (m, >= 0) of a world point from ``link``'s collision surface and from the object's
    surface: the check of a contact point given in the config."""
    hand = hgeom.hand
    pin.forwardKinematics(hand.model, hand.data, hand.q if q is None else np.asarray(q, dtype=float))
    tp = _transform(_translation(p_world))
    d_link = np.inf
    for gid in hgeom.link_objects(link):
        go = hgeom.model.geometryObjects[gid]
        res = coal.DistanceResult()
        d_link = min(d_link, abs(float(coal.distance(_POINT, tp, go.geometry,
                                                     _transform(_link_pose_world(hand.data, go)), _REQ, res))))
    return d_link, abs(obj.signed_distance(p_world))
