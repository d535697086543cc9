"""The hand: a Pinocchio kinematic model loaded from URDF, its configuration, and its WORLD-frame
Jacobians and kinematic Hessians (paper sec. 2.3, App. B and C.1).

Frames: the world frame is the palm frame {A} (the URDF root link, optionally moved by a
``base_placement``). ``^aJ`` is the spatial Jacobian of Murray, Li & Sastry (columns: joint twists
``[v; w]`` at the world origin, world axes; eq. 100) = Pinocchio's ``WORLD`` frame Jacobian. It
does not depend on the point of the link it is evaluated for, so a contact frame rigidly attached
to a link has the link's WORLD Jacobian and Hessian: contact frames are never added to the model.

Coordinates: Pinocchio's ``q`` holds every moving joint of the URDF (``<mimic>`` joints too, which
Pinocchio loads as ordinary joints by default). The hand's independent coordinates ``z`` (names
``hand.joint_names``) are the non-mimic joints; ``q = S_m z + b`` (``S_m`` nq x nz, ``b`` from the
mimic offsets), hence ``J_z = J S_m`` and ``Q_z = S_m^T Q S_m``. Units: rad (revolute), m (prismatic).

Default configuration: every joint not named is 0 clipped into its URDF limits (so a joint whose
range excludes 0, like the Allegro thumb base, sits at its nearest limit).
"""

from __future__ import annotations

import functools
import glob
import importlib.metadata
import os
import threading
import warnings
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pinocchio as pin

from ..exceptions import HessianLayoutError, ModelError, UnknownName
from ..core.memo import remember
from ..io.file_state import file_state
from ..models import bundled_models
from .spatial import se3

__all__ = ["Hand", "example_robot_data_dir", "available_models", "kinematics", "world_jacobian", "world_jacobian_derivative_fd", "looks_like_path", "place_base",
           "world_jacobian_hessian", "frame_placement_world", "check_hessian_layout", "joint_world_jacobians",
           "hessian_wrench_product"]

# --------------------------------------------------------------------------------------------
# finding URDFs
@functools.lru_cache(maxsize=1)
def example_robot_data_dir() -> Path | None:
    """The ``share`` folder of the example-robot-data package (to pass as ``package_dirs``), or None
    (looked up once per process: installed packages do not move under a running process)."""
    try:
        share = Path(importlib.metadata.distribution("example-robot-data").locate_file("cmeel.prefix/share"))
    except importlib.metadata.PackageNotFoundError:
        return None
    return share if share.is_dir() else None


# example-robot-data loader names that are not a URDF file stem
MODEL_ALIASES = {"talos": "talos_reduced", "talos_full": "talos_full_v2", "g1": "g1_29dof_with_hand_rev_1_0",
                 "allegro_hand": "allegro_right_hand"}


def available_models() -> dict[str, Path]:
    """Model names -> URDF paths: the bundled ``graspkit/models/<name>/hand.urdf``, every
    ``robots/*/urdf/<name>.urdf`` and ``robots/*/robots/<name>.urdf`` of example-robot-data (e.g.
    ``allegro_right_hand``, ``talos_full_v2``) and the aliases of :data:`MODEL_ALIASES`."""
    found = dict(_example_robot_data_models())
    found.update(_bundled_models())
    for alias, target in MODEL_ALIASES.items():
        if target in found:
            found.setdefault(alias, found[target])
    return found


@functools.lru_cache(maxsize=1)
def _bundled_models() -> tuple[tuple[str, Path], ...]:
    """``(name, hand.urdf)`` of the bundled models (:func:`graspkit.models.bundled_models`, listed once
    per process like example-robot-data's: the package's files do not change under a running process)."""
    return tuple(bundled_models().items())


@functools.lru_cache(maxsize=1)
def _example_robot_data_models() -> tuple[tuple[str, Path], ...]:
    """``(name, URDF path)`` of example-robot-data's robots (listed once per process)."""
    found: dict[str, Path] = {}
    share = example_robot_data_dir()
    if share is not None:
        for sub in ("urdf", "robots"):
            for f in sorted(glob.glob(str(share / "example-robot-data" / "robots" / "*" / sub / "*.urdf"))):
                found.setdefault(Path(f).stem, Path(f))
    return tuple(found.items())


def _model_urdf(name: str) -> Path | None:
    """``available_models().get(name)`` without listing every example-robot-data robot: a bundled
    model wins, then the first (sorted) ``robots/*/urdf/<name>.urdf``, then ``robots/*/robots/<name>.urdf``
    (the order in which :func:`available_models` keeps the first of equal names), then an alias."""
    bundled = dict(_bundled_models())
    if name in bundled:
        return bundled[name]
    share = example_robot_data_dir()
    if share is not None and name and not name.startswith(".") and "/" not in name and os.sep not in name:
        for sub in ("urdf", "robots"):
            hits = sorted(glob.glob(os.path.join(glob.escape(str(share / "example-robot-data" / "robots")), "*", sub,
                                                 glob.escape(name) + ".urdf")))
            if hits:
                return Path(hits[0])
    target = MODEL_ALIASES.get(name)
    return _model_urdf(target) if target is not None and target != name else None


def looks_like_path(s: str) -> bool:
    """Whether a ``hand`` / robot argument names a file rather than a model: it ends in ``.urdf`` /
    ``.xml`` or holds a path separator (one rule for hands, robots and config entries)."""
    s = str(s)
    return s.endswith((".urdf", ".xml")) or "/" in s or os.sep in s


def _resolve(name_or_path) -> tuple[Path, str]:
    s = str(name_or_path)
    if looks_like_path(s) or Path(s).is_file():
        p = Path(s).expanduser()
        if not p.is_file():
            raise ModelError(f"URDF file not found: {s}")
        return p.resolve(), p.stem if p.name != "hand.urdf" else p.parent.name
    hit = _model_urdf(s)
    if hit is not None:
        return hit, s
    models = available_models()
    if s not in models:
        raise UnknownName("hand model", s, models, n=3,
                          note=f"give a URDF path or one of {len(models)} known names, e.g. allegro_right_hand")
    return models[s], s


# --------------------------------------------------------------------------------------------
# URDF text: parse check, mimic tags, mesh references
@dataclass(frozen=True)
class Mimic:
    joint: str        # the coupled joint
    leader: str       # the joint it follows
    multiplier: float
    offset: float


def _parse_urdf(path: Path) -> ET.Element:
    """Parse a URDF after checking its size; then check its joints and links against the limits
    (:mod:`graspkit.io.limits`: ``urdf_bytes``, ``urdf_joints``, ``urdf_links``) before Pinocchio
    allocates anything (a 1000-joint chain needs tens of GB in ``createData``), and refuse moving
    joints with a zero axis."""
    try:
        _check_urdf_size(path, path.stat().st_size)
        root = ET.parse(path).getroot()
    except ET.ParseError as err:
        raise ModelError(f"URDF does not parse: {path}: {err}") from None
    except OSError as err:
        raise ModelError(f"URDF cannot be read: {path}: {err.strerror}") from None
    if root.tag != "robot":
        raise ModelError(f"URDF does not parse: {path}: root element is <{root.tag}>, expected <robot>")
    joints = _moving_joints(root)
    _check_urdf_counts(path, len(joints), _count_links(root))
    for j in joints:
        if j.get("type") in ("revolute", "continuous", "prismatic"):
            ax = j.find("axis")
            if ax is not None and ax.get("xyz") is not None:
                try:
                    v = [float(x) for x in ax.get("xyz").split()]
                except ValueError:
                    v = None
                if v is None or len(v) != 3 or not all(np.isfinite(v)):
                    raise ModelError(f"URDF {path}: joint {j.get('name')!r}: axis xyz must be 3 numbers, got "
                                     f"{ax.get('xyz')[:40]!r}")
                if float(np.linalg.norm(v)) < 1e-9:
                    raise ModelError(f"URDF {path}: joint {j.get('name')!r}: axis xyz=\"{ax.get('xyz')}\" is zero; a "
                                     f"{j.get('type')} joint needs a direction")
    return root


def _moving_joints(root: ET.Element) -> list[ET.Element]:
    return [j for j in root.iter("joint") if j.get("type") not in (None, "fixed")]


def _count_links(root: ET.Element) -> int:
    return sum(1 for _ in root.iter("link"))


def _check_urdf_size(path: Path, size: int) -> None:
    from ..io.limits import check_limit

    check_limit("urdf_bytes", size, file=path)


def _check_urdf_counts(path: Path, joints: int, links: int) -> None:
    from ..io.limits import check_limit

    check_limit("urdf_joints", joints, file=path, field="joints")
    check_limit("urdf_links", links, file=path, field="links")


@dataclass
class _ParsedUrdf:
    """What :meth:`Hand.load` reads of one URDF file: the parsed XML, its counts for the limits,
    the Pinocchio model and the hands built on it per class (templates: loads get clones)."""

    root: ET.Element
    size: int
    joints: int
    links: int
    mimics: tuple
    model: pin.Model
    templates: dict = field(default_factory=dict)


#: parsed URDFs of this process, keyed by the resolved path and the file's state (device, inode,
#: size, modification time in ns): an edited or replaced file is parsed again
_URDF_CACHE: dict[tuple, _ParsedUrdf] = {}
_URDF_CACHE_SIZE = 16
_CACHE_LOCK = threading.Lock()


def _parsed_urdf(path: Path) -> _ParsedUrdf:
    """The parsed URDF and its Pinocchio model, from the cache when the file is unchanged (the
    limits are checked again on every load: they may have changed)."""
    key = file_state(path)
    hit = _URDF_CACHE.get(key) if key[1] is not None else None
    if hit is not None:
        _check_urdf_size(path, hit.size)
        _check_urdf_counts(path, hit.joints, hit.links)
        return hit
    root = _parse_urdf(path)
    with _CapturedStderr() as cap:                    # urdfdom prints its errors on fd 2
        try:
            model = pin.buildModelFromUrdf(str(path))
            err = None
        except Exception as e:  # noqa: BLE001 (pinocchio raises ValueError/RuntimeError)
            err = e
    if err is not None:
        said = _urdfdom_problem(cap.text)
        raise ModelError(f"URDF does not parse: {path}: {err}" + (f" (urdfdom: {said})" if said else ""))
    mimics = tuple(_mimics(root, path))
    parsed = _ParsedUrdf(root=root, size=path.stat().st_size, joints=len(_moving_joints(root)),
                         links=_count_links(root), mimics=mimics, model=model)
    if key[1] is not None:
        with _CACHE_LOCK:                             # (threads of a Dask worker load grasps too)
            while len(_URDF_CACHE) >= _URDF_CACHE_SIZE:
                _URDF_CACHE.pop(next(iter(_URDF_CACHE)))
            _URDF_CACHE[key] = parsed
    return parsed


def _urdf_float(el: ET.Element, key: str, default: float, path, what: str) -> float:
    raw = el.get(key)
    if raw is None:
        return default
    try:
        x = float(raw)
    except ValueError:
        x = float("nan")
    if not np.isfinite(x):
        raise ModelError(f"URDF {path}: {what}: {key} must be a finite number, got {raw[:40]!r}")
    return x


def _mimics(root: ET.Element, path=None) -> list[Mimic]:
    out = []
    for j in root.iter("joint"):
        m = j.find("mimic")
        if m is not None:
            what = f"joint {j.get('name')!r} <mimic>"
            out.append(Mimic(j.get("name"), m.get("joint"), _urdf_float(m, "multiplier", 1.0, path, what),
                             _urdf_float(m, "offset", 0.0, path, what)))
    return out


def resolve_mesh(filename: str, urdf_dir: Path, package_dirs=()) -> Path | None:
    """The file of a URDF ``<mesh filename=...>``: ``package://`` looked up in ``package_dirs``,
    ``file://`` and absolute paths as given, other paths relative to the URDF's folder; None when
    it does not exist. (Shared by :meth:`Hand.load` and the viewer.)"""
    if filename.startswith("package://"):
        rel = filename[len("package://"):].lstrip("/")     # example-robot-data's Talos writes package:///
        for d in package_dirs:                             # (os.path: a URDF names tens of meshes)
            p = os.path.join(os.fspath(d), rel)
            if os.path.isfile(p):
                return Path(p)
        return None
    if filename.startswith("file://"):
        p = Path(filename[len("file://"):])
    else:
        p = Path(filename) if Path(filename).is_absolute() else Path(urdf_dir) / filename
    return p if p.is_file() else None



def mesh_references(root: ET.Element, urdf_dir: Path, package_dirs) -> list[tuple[str, Path | None]]:
    """``(filename, resolved file or None)`` of every ``<mesh>`` of a parsed URDF."""
    found: dict[str, Path | None] = {}           # a file named twice (visual and collision) is looked up once
    out = []
    for m in root.iter("mesh"):
        fn = m.get("filename", "")
        if fn not in found:
            found[fn] = resolve_mesh(fn, urdf_dir, package_dirs)
        out.append((fn, found[fn]))
    return out


def _missing_meshes(root: ET.Element, urdf_dir: Path, package_dirs: list[str]) -> list[str]:
    return [fn for fn, p in mesh_references(root, urdf_dir, package_dirs) if p is None]


class _CapturedStderr:
    """Redirect file descriptor 2 (C++ libraries such as urdfdom print there) into a temp file;
    ``.text`` holds what was printed."""

    def __enter__(self):
        import sys
        import tempfile

        sys.stderr.flush()
        self._tmp = tempfile.TemporaryFile()
        self._saved = os.dup(2)
        os.dup2(self._tmp.fileno(), 2)
        self.text = ""
        return self

    def __exit__(self, *exc):
        os.dup2(self._saved, 2)
        os.close(self._saved)
        self._tmp.seek(0)
        self.text = self._tmp.read(20000).decode("utf-8", "replace")
        self._tmp.close()
        return False


def _urdfdom_problem(text: str) -> str:
    """What matters of urdfdom's stderr: its ``Error:``/``Warning:`` lines, without the C++ source
    locations (``at line 456 in .../urdfdom/...``)."""
    keep = []
    for ln in text.splitlines():
        ln = ln.strip()
        if not ln or (ln.startswith("at line ") and " in " in ln):
            continue
        keep.append(ln)
    return "; ".join(dict.fromkeys(keep))[:300]


# --------------------------------------------------------------------------------------------
# free functions over (model, data)
def kinematics(model: pin.Model, data: pin.Data, q, *, hessians: bool = False) -> None:
    """Forward kinematics, joint Jacobians and frame placements at ``q`` (and kinematic Hessians)."""
    q = np.asarray(q, dtype=float)
    pin.computeJointJacobians(model, data, q)
    pin.updateFramePlacements(model, data)
    if hessians:
        pin.computeJointKinematicHessians(model, data, q)


def frame_placement_world(model: pin.Model, data: pin.Data, frame_id: int) -> np.ndarray:
    """``g_af`` (4x4): pose of frame ``frame_id`` in the world, after :func:`kinematics`."""
    return data.oMf[frame_id].homogeneous.copy()


def world_jacobian(model: pin.Model, data: pin.Data, frame_id: int) -> np.ndarray:
    """``^aJ`` (6 x nv): spatial (WORLD) Jacobian of the link carrying frame ``frame_id`` (eq. 100),
    ``xi^a = ^aJ qdot`` with ``xi^a = [v; w]`` the twist at the world origin in world axes."""
    return np.array(pin.getFrameJacobian(model, data, frame_id, pin.WORLD))


_HESSIAN_LAYOUT: str | None = None   # "fortran_fix" or "native", decided once per process


def _fix_layout(H: np.ndarray, layout: str) -> np.ndarray:
    if layout == "native":
        return np.array(H)
    # Pinocchio 4.1 Python binding: the row-major buffer of the 6 x nv x nv tensor comes back with
    # column-major strides; re-read it in Fortran order (check_hessian_layout decides which applies)
    return np.reshape(np.ravel(H, order="K"), H.shape, order="F")


def world_jacobian_derivative_fd(model: pin.Model, data: pin.Data, q, frame_id: int, h: float = 1e-6) -> np.ndarray:
    """Central finite difference ``fd[:, i, k] ≈ d ^aJ_i / d q_k`` (6 x nv x nv) of the WORLD Jacobian of
    the link carrying ``frame_id`` at ``q`` (nq = nv joints): the oracle of the kinematic Hessians.
    Leaves ``data`` at ``q - h e_k`` of the last joint; call :func:`kinematics` again before reading it."""
    q = np.asarray(q, dtype=float)
    fd = np.zeros((6, model.nv, model.nv))
    for k in range(model.nv):
        e = np.zeros(model.nq)
        e[k] = h
        kinematics(model, data, q + e)
        Jp = world_jacobian(model, data, frame_id)
        kinematics(model, data, q - e)
        fd[:, :, k] = (Jp - world_jacobian(model, data, frame_id)) / (2 * h)
    return fd


def check_hessian_layout(*, tol: float = 1e-6) -> str:
    """Decide, once per process, how to read ``getFrameKinematicHessian``'s array.

    Builds a 4-joint test chain with skew axes, compares both candidate layouts with a central
    finite difference of the WORLD Jacobian, and returns the layout for which
    ``H[:, i, k] = d ^aJ_i / d q_k``. Raises :class:`HessianLayoutError` if neither matches.
    """
    global _HESSIAN_LAYOUT
    if _HESSIAN_LAYOUT is not None:
        return _HESSIAN_LAYOUT
    model = pin.Model()
    parent = 0
    axes = [pin.JointModelRX(), pin.JointModelRY(), pin.JointModelRZ(), pin.JointModelPY()]
    # generic skew placements and configuration: fixed golden-angle samples in [-1, 1] (numpy.random,
    # 10 ms to import, is not needed for them)
    x = np.sin(np.arange(1.0, 29.0) * 2.399963229728653)
    for k, jm in enumerate(axes):
        M = pin.SE3(pin.exp3(x[6 * k:6 * k + 3]), x[6 * k + 3:6 * k + 6])
        parent = model.addJoint(parent, jm, M, f"j{k}")
    model.addFrame(pin.Frame("tip", parent, 0, pin.SE3.Identity(), pin.FrameType.OP_FRAME))
    data = model.createData()
    fid = model.getFrameId("tip")
    q = x[24:24 + model.nq]
    kinematics(model, data, q, hessians=True)
    H_raw = np.array(pin.getFrameKinematicHessian(model, data, fid, pin.WORLD))
    fd = world_jacobian_derivative_fd(model, data, q, fid)
    errors = {layout: np.abs(_fix_layout(H_raw, layout) - fd).max() for layout in ("native", "fortran_fix")}
    best = min(errors, key=errors.get)
    if errors[best] > tol * max(1.0, np.abs(fd).max()):
        raise HessianLayoutError(f"pinocchio {pin.__version__}: getFrameKinematicHessian matches no known memory "
                                 f"layout (max error vs finite difference: {errors}); cannot compute Q. Known "
                                 "good: pinocchio 4.1; add the new layout to hand._fix_layout")
    _HESSIAN_LAYOUT = best
    return best


def world_jacobian_hessian(model: pin.Model, data: pin.Data, frame_id: int) -> np.ndarray:
    """``H`` (6 x nv x nv) with ``H[:, i, k] = d ^aJ_i / d q_k`` for the link carrying ``frame_id``
    (App. C.1, eq. 111: nonzero only for joint k before joint i on the chain: ``ad(xi_k') xi_i'``).

    Needs :func:`kinematics` with ``hessians=True``. The array layout is checked once per process
    against a finite difference (:func:`check_hessian_layout`).
    """
    layout = check_hessian_layout()
    return _fix_layout(pin.getFrameKinematicHessian(model, data, frame_id, pin.WORLD), layout)


def link_placements_world(hand: "Hand", z=None, *, data: pin.Data | None = None) -> dict[str, np.ndarray]:
    """``{link: g_a,link}`` (4x4, palm frame {A}) of every URDF link at the independent joint
    coordinates ``z`` (default ``hand.z``).

    Runs its own kinematics pass on ``data`` (default: a new ``pin.Data``), never on ``hand.data``,
    so a viewer or a drawing does not change the state :func:`graspkit.kinematics.grasp.linearize`
    works on."""
    model = hand.model
    data = model.createData() if data is None else data
    pin.forwardKinematics(model, data, hand.full_q(hand.z if z is None else z))
    pin.updateFramePlacements(model, data)
    return {name: data.oMf[fid].homogeneous.copy() for name, fid in hand.link_frame_ids.items()}


def kinematic_skeleton(hand: "Hand", z=None, *, data: pin.Data | None = None):
    """Stick figure of the hand at ``z`` (default ``hand.z``), in {A}: ``(segments [(p, q)], joints [p],
    bases [p])`` — each joint origin linked to its parent joint's, each link frame to its joint
    (when apart), joints attached to the root as bases. Own ``data`` as :func:`link_placements_world`."""
    model = hand.model
    data = model.createData() if data is None else data
    pin.forwardKinematics(model, data, hand.full_q(hand.z if z is None else z))
    pin.updateFramePlacements(model, data)
    segs, joints, bases = [], [], []
    for j in range(1, model.njoints):
        p = data.oMi[j].translation.copy()
        joints.append(p)
        par = model.parents[j]
        if par > 0:
            segs.append((data.oMi[par].translation.copy(), p))
        else:
            bases.append(p)
    for fid in hand.link_frame_ids.values():
        f = model.frames[fid]
        if f.parentJoint > 0:
            a, b = data.oMi[f.parentJoint].translation, data.oMf[fid].translation
            if np.linalg.norm(b - a) > 1e-9:
                segs.append((a.copy(), b.copy()))
    return segs, joints, bases


def place_base(model: pin.Model, M: pin.SE3) -> None:
    """Put the model's root link at pose ``M`` in the world (in place): the placements of the
    joints and frames attached to the universe are premultiplied by ``M``."""
    for j in range(1, model.njoints):
        if model.parents[j] == 0:
            model.jointPlacements[j] = M * model.jointPlacements[j]
    for k in range(1, len(model.frames)):       # not the universe frame itself
        fr = model.frames[k]
        if fr.parentJoint == 0:
            fr.placement = M * fr.placement
            model.frames[k] = fr


def support_velocities(model: pin.Model, joint_id: int) -> np.ndarray:
    """Velocity indices (into ``v``, ``nv``) of the joints from the root to ``joint_id``, itself
    included: the columns its WORLD Jacobian and kinematic Hessian can fill."""
    return np.array([v for j in model.supports[joint_id] if j > 0
                     for v in range(model.idx_vs[j], model.idx_vs[j] + model.nvs[j])], dtype=int)


def joint_world_jacobians(model: pin.Model, data: pin.Data, joint_ids) -> np.ndarray:
    """``^aJ`` (n x 6 x nv) of the joints ``joint_ids``, after :func:`kinematics`: the WORLD
    Jacobian of any frame rigidly attached to joint j's body (eq. 100), one array for all: the
    columns of ``data.J`` (every joint's world twist) in joint j's support, zero elsewhere — what
    ``pin.getJointJacobian`` returns, compared with it on the first call per model and joints."""
    key = (id(model), tuple(joint_ids))
    hit = _SUPPORT_MASKS.get(key)
    if hit is None or hit[0] is not model:
        ref = np.array([pin.getJointJacobian(model, data, j, pin.WORLD) for j in joint_ids])
        mask = np.zeros((len(joint_ids), 1, model.nv), dtype=bool)
        for p, j in enumerate(joint_ids):
            mask[p, 0, support_velocities(model, j)] = True
        same = np.array_equal(np.where(mask, np.ascontiguousarray(data.J), 0.0), ref)
        remember(_SUPPORT_MASKS, key, (model, mask if same else None))
        return ref
    if hit[1] is None:                                 # not that pattern: Pinocchio's per joint
        return np.array([pin.getJointJacobian(model, data, j, pin.WORLD) for j in joint_ids])
    return np.where(hit[1], np.ascontiguousarray(data.J), 0.0)      # C order, as np.array of the list


_SUPPORT_MASKS: dict = {}


def hessian_wrench_product(model: pin.Model, data: pin.Data, joint_ids, wrenches, *, magnitudes=None):
    """``Q[i, k] = sum_j w_j . H_j[:, i, k]`` (nv x nv), ``H_j[:, i, k] = d ^aJ_j,i / d q_k`` the
    WORLD kinematic Hessian of joint ``joint_ids[j]`` and ``w_j`` (6) a world wrench (eq. 107).

    Needs :func:`kinematics` with ``hessians=True``. One contraction over every joint at once;
    Pinocchio's memory layout of the Hessian is read as :func:`check_hessian_layout` decided
    (the same reading as :func:`world_jacobian_hessian`).

    With ``magnitudes`` (n x 6, entrywise bounds ``m_j >= |w_j|``, e.g. the sums of the absolute
    wrenches of the contacts on joint j's body) returns ``(Q, M)``, ``M[i, k] = sum_j m_j . |H_j[:, i, k]|``
    the size of the terms summed (for telling cancellation round-off from a genuine entry).
    """
    layout = check_hessian_layout()
    nv = model.nv
    W = np.ascontiguousarray(wrenches, dtype=float).reshape(len(joint_ids), 6)
    if layout == "native":
        raw = [pin.getJointKinematicHessian(model, data, j, pin.WORLD) for j in joint_ids]
        H = np.array(raw).reshape(6 * len(raw), nv * nv)
        Q = (W.reshape(-1) @ H).reshape(nv, nv)
        if magnitudes is None:
            return Q
        return Q, (np.asarray(magnitudes, dtype=float).reshape(-1) @ np.abs(H)).reshape(nv, nv)
    if magnitudes is None:
        return _contract_hessians(model, data, joint_ids, W[None])[0]
    wm = np.empty((2, len(joint_ids), 6))
    wm[0], wm[1] = W, np.asarray(magnitudes, dtype=float).reshape(len(joint_ids), 6)
    return _contract_hessians(model, data, joint_ids, wm)


def _contract_hessians(model: pin.Model, data: pin.Data, joint_ids, wm: np.ndarray) -> tuple:
    """:func:`hessian_wrench_product` (Fortran-order layout) of the stacked wrenches ``wm``
    (m x n x 6, float64, C order; m = 1: ``W``, m = 2: ``W`` and the magnitudes): the m matrices."""
    nv, n = model.nv, len(joint_ids)
    raw = [pin.getJointKinematicHessian(model, data, j, pin.WORLD) for j in joint_ids]
    m = wm.shape[0]
    hit = _SUPPORT_ROWS.get((id(model), tuple(joint_ids)))
    if m == 2 and hit is not None and hit[0] is model and all(h.flags.c_contiguous for h in raw):
        # the support rows taken from each tensor's own buffer (read as nv^2 rows of 6, as below):
        # the gathered rows of the stacked copy, without the copy
        rows, target, local = hit[1]
        both = np.empty((2, n, rows.shape[1], 6))
        for p, h in enumerate(raw):
            h.reshape(nv * nv, 6).take(local[p], 0, out=both[0, p])
        return _contract_rows(both, wm, target, nv)
    # buffer of each tensor read in Fortran order (_fix_layout): element [a, i, k] at a + 6 i + 6 nv k
    if all(h.flags.c_contiguous for h in raw):        # the buffer in index order: one copy for all
        buf = np.array(raw).reshape(n, nv * nv, 6)
    else:
        buf = np.array([np.ravel(h, order="K") for h in raw]).reshape(n, nv * nv, 6)
    # only the entries (i, k) with both joints in joint j's support can be non-zero: gather those
    # rows of every tensor (padded to one length with a zero row) and sum each product into Q
    rows, target, _ = _support_rows(model, joint_ids, buf)
    if m == 1:
        return (_scatter(buf.reshape(n * nv * nv, 6).take(rows, 0) @ wm[0, :, :, None], target, nv),)
    both = np.empty((2, n, rows.shape[1], 6))
    buf.reshape(n * nv * nv, 6).take(rows, 0, out=both[0])
    return _contract_rows(both, wm, target, nv)


def _contract_rows(both: np.ndarray, wm: np.ndarray, target: np.ndarray, nv: int) -> tuple:
    """Q and its magnitudes from the gathered Hessian rows ``both[0]`` (``both[1]`` receives their
    absolute values) and the stacked wrenches ``wm`` (2 x n x 6)."""
    np.abs(both[0], out=both[1])
    QM = both @ wm[:, :, :, None]
    # Q and M in one bincount: M's products go to the bins after Q's (padding bin nv^2 between)
    QM = np.bincount(_pair_targets(target, nv), QM.ravel(), 2 * (nv * nv + 1))
    return QM[:nv * nv].reshape(nv, nv).T, QM[nv * nv + 1:-1].reshape(nv, nv).T


def _scatter(products: np.ndarray, target: np.ndarray, nv: int) -> np.ndarray:
    """``Q`` (nv x nv) from the products of :func:`hessian_wrench_product` (n x rows x 1), each
    added to its entry ``target`` = ``k nv + i`` in joint order (``nv^2``: padding, dropped)."""
    return np.bincount(target.ravel(), products.ravel(), nv * nv + 1)[:-1].reshape(nv, nv).T


_PAIR_TARGETS: dict = {}


def _pair_targets(target: np.ndarray, nv: int) -> np.ndarray:
    """``target`` (of :func:`_support_rows`) flattened and followed by itself shifted by
    ``nv^2 + 1``: the bins of Q and then of M in one ``np.bincount`` (each bin sums the same
    products in the same order as a bincount of its own). Memoised per ``target`` array."""
    hit = _PAIR_TARGETS.get(id(target))
    if hit is None or hit[0] is not target:
        t = target.ravel()
        pair = np.concatenate([t, t + (nv * nv + 1)])
        pair.setflags(write=False)
        hit = remember(_PAIR_TARGETS, id(target), (target, pair))
    return hit[1]


_SUPPORT_ROWS: dict = {}


def _support_rows(model: pin.Model, joint_ids, buf: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """For :func:`hessian_wrench_product`: per joint ``joint_ids[j]``, the rows ``j nv^2 + k nv + i``
    of the stacked Hessians ``buf`` (n x nv^2 x 6, row ``k nv + i`` = ``H_j[:, i, k]``) with ``i``
    and ``k`` in its support (the velocity indices of the joints from the root to it), padded to
    one length with the index of a row outside every support (zero), and their entries
    ``k nv + i`` of ``Q`` (padding: ``nv^2``), and the same rows per joint inside its own tensor
    (``rows[j] - j nv^2``, the padding a zero row of its own). Memoised per model and joints; the
    first call for them checks that every row outside the supports is zero (else every row is used)."""
    key = (id(model), tuple(joint_ids))
    hit = _SUPPORT_ROWS.get(key)
    if hit is not None and hit[0] is model:
        return hit[1]
    n, nv = len(joint_ids), model.nv
    ts = []
    for j in joint_ids:
        sup = support_velocities(model, j)
        ts.append(np.sort((sup[None, :] * nv + sup[:, None]).ravel()))
    rest = np.ones(n * nv * nv, dtype=bool)
    for p, t in enumerate(ts):
        rest[p * nv * nv + t] = False
    width = max((t.size for t in ts), default=0)
    pad = int(np.argmax(rest)) if rest.any() else 0                # (no padding without a free row)
    rows = np.full((n, width), pad)
    target = np.full((n, width), nv * nv)
    for p, t in enumerate(ts):
        rows[p, :t.size] = p * nv * nv + t
        target[p, :t.size] = t
    local = rows - (np.arange(n) * nv * nv)[:, None]
    for p, t in enumerate(ts):                                      # the padding: a zero row of its own
        free = rest[p * nv * nv:(p + 1) * nv * nv]
        local[p, t.size:] = int(np.argmax(free)) if free.any() else 0
    if np.any(buf.reshape(n * nv * nv, 6)[rest]):                  # not the support pattern: every row
        rows = np.arange(n * nv * nv).reshape(n, nv * nv)
        target = np.tile(np.arange(nv * nv), (n, 1))
        local = np.tile(np.arange(nv * nv), (n, 1))
    for a in (rows, target, local):
        a.setflags(write=False)
    remember(_SUPPORT_ROWS, key, (model, (rows, target, local)))
    return rows, target, local


# --------------------------------------------------------------------------------------------
class Hand:
    """A hand: Pinocchio model + data, the mimic coupling ``q = S_m z + b`` and the current ``q``.

    Build with :meth:`Hand.load`. Attributes: ``name``, ``urdf_path``, ``model`` (pin.Model),
    ``data`` (the pin.Data of the grasp's kinematics passes, owned by
    :func:`~graspkit.kinematics.grasp.linearize` and :func:`~graspkit.kinematics.grasp.contact_frames`;
    viewers and drawings use their own through :func:`link_placements_world`), ``q`` (full Pinocchio configuration), ``joint_names`` (independent joints, Pinocchio
    q order), ``S_m``, ``b``, ``link_names``, ``load_warnings`` (e.g. missing meshes: display only).
    """

    def __init__(self, model: pin.Model, *, name: str, urdf_path: Path | None = None,
                 mimics: list[Mimic] = (), load_warnings: list[str] = (), package_dirs=()):
        self.model = model
        self.data = model.createData()
        self.name = name
        self.urdf_path = urdf_path
        self.package_dirs = list(package_dirs)
        self.load_warnings = list(load_warnings)
        self.mesh_files: tuple = ()          # mesh files the URDF names (set by load; display only)
        #: a hand out of a robot (:func:`graspkit.kinematics.robot.hand_from_robot`): the robot's name,
        #: the values of its locked joints and the hand's own links (their collision geometry is read,
        #: and viewers draw only them); None / {} for a plain hand
        self.robot_name: str | None = None
        self.locked: dict[str, float] = {}
        self.collision_links: set[str] | None = None
        for j in range(1, model.njoints):
            jm = model.joints[j]
            if jm.nq != jm.nv:
                raise ModelError(f"{name}: joint {model.names[j]!r} ({jm.shortname()}) has nq != nv; "
                                 "only revolute and prismatic joints are supported (give continuous "
                                 "joints limits, i.e. make them revolute)")
        self.all_joint_names: tuple[str, ...] = tuple(model.names[j] for j in range(1, model.njoints))
        idx_q = {model.names[j]: model.idx_qs[j] for j in range(1, model.njoints)}
        self._idx_q = idx_q
        self.mimics = {m.joint: m for m in mimics if m.joint in idx_q}
        for m in self.mimics.values():
            if m.leader not in idx_q:
                raise ModelError(f"{name}: joint {m.joint!r} mimics unknown joint {m.leader!r}")
        self.joint_names: tuple[str, ...] = tuple(n for n in self.all_joint_names if n not in self.mimics)
        nq, nz = model.nq, len(self.joint_names)
        col = {n: k for k, n in enumerate(self.joint_names)}
        S = np.zeros((nq, nz))
        b = np.zeros(nq)
        for n in self.all_joint_names:
            mult, off, lead, seen = 1.0, 0.0, n, set()
            while lead in self.mimics:        # compose chains of mimics
                if lead in seen:
                    raise ModelError(f"{name}: cyclic <mimic> tags through joint {lead!r}")
                seen.add(lead)
                m = self.mimics[lead]
                off += mult * m.offset
                mult *= m.multiplier
                lead = m.leader
            S[idx_q[n], col[lead]] = mult
            b[idx_q[n]] = off
        self.S_m, self.b = S, b
        self._z_index = np.array([idx_q[n] for n in self.joint_names], dtype=int)
        #: URDF link name -> Pinocchio frame id (BODY frames, in model order)
        self.link_frame_ids: dict[str, int] = {f.name: model.getFrameId(f.name, pin.FrameType.BODY)
                                               for f in model.frames if f.type == pin.FrameType.BODY}
        self.link_names: tuple[str, ...] = tuple(self.link_frame_ids)
        self.lower = np.array(model.lowerPositionLimit)[self._z_index]
        self.upper = np.array(model.upperPositionLimit)[self._z_index]
        self.z_default = np.clip(0.0, self.lower, self.upper)
        self._link_joints: dict[str, tuple[int, int]] = {}
        self.q = self.full_q(self.z_default)

    # loading ------------------------------------------------------------------------------------
    @classmethod
    def load(cls, name_or_path, *, base_placement=None, package_dirs=None) -> "Hand":
        """Load the kinematic model of a URDF (by path or by model name, see :func:`available_models`).

        ``base_placement`` (4x4 or pin.SE3): pose of the URDF root link in the world {A}
        (default identity). Only the kinematic tree is built; meshes are checked for existence
        and reported in ``load_warnings`` (they matter for display only).
        """
        path, name = _resolve(name_or_path)
        parsed = _parsed_urdf(path)            # parsed once per file state in a process
        dirs = [str(d) for d in (package_dirs or [])]
        share = example_robot_data_dir()
        if share is not None:
            dirs.append(str(share))
        dirs.append(str(path.parent))
        refs = mesh_references(parsed.root, path.parent, dirs)      # looked up on every load
        notes = [f"{name}: mesh not found (display only): {fn}" for fn, p in refs if p is None]
        for n in notes:
            warnings.warn(n, stacklevel=2)
        if base_placement is not None:          # a moved base: the hand's own copy of the model
            model = pin.Model(parsed.model)
            place_base(model, se3(base_placement))
            hand = cls(model, name=name, urdf_path=path, mimics=list(parsed.mimics), load_warnings=notes,
                       package_dirs=dirs)
        else:
            template = parsed.templates.get(cls)
            if template is None:               # the coupling, names and limits derived once
                template = parsed.templates[cls] = cls(parsed.model, name=name, urdf_path=path,
                                                       mimics=list(parsed.mimics))
            hand = template._clone(name=name, load_warnings=notes, package_dirs=dirs)
        hand.mesh_files = tuple(p for _, p in refs if p is not None)
        return hand

    def _clone(self, *, name: str, load_warnings: list[str], package_dirs) -> "Hand":
        """A new Hand on this hand's (read-only) model, as ``Hand(self.model, ...)`` makes it (the
        coupling, names, limits and default configuration copied, not derived again), with its own
        data at the default configuration."""
        h = object.__new__(type(self))
        h.__dict__.update(self.__dict__)
        h.data = self.model.createData()
        h.name, h.load_warnings, h.package_dirs = name, list(load_warnings), list(package_dirs)
        h.mesh_files, h.robot_name, h.locked, h.collision_links = (), None, {}, None
        h.mimics, h._idx_q, h.link_frame_ids = dict(self.mimics), dict(self._idx_q), dict(self.link_frame_ids)
        for k in ("S_m", "b", "_z_index", "lower", "upper", "z_default"):
            setattr(h, k, getattr(self, k).copy())
        h._link_joints = {}
        h.q = h.full_q(h.z_default)
        return h

    def copy(self) -> "Hand":
        """A new Hand on the same (read-only) Pinocchio model: its own data and configuration,
        starting at this hand's ``q``. What-if grasps (:mod:`graspkit.api`) re-use a loaded
        model this way instead of parsing the URDF again."""
        h = Hand(self.model, name=self.name, urdf_path=self.urdf_path, mimics=list(self.mimics.values()),
                 load_warnings=self.load_warnings, package_dirs=self.package_dirs)
        h.q = self.q.copy()
        h.mesh_files = self.mesh_files
        h.robot_name, h.locked = self.robot_name, dict(self.locked)
        h.collision_links = None if self.collision_links is None else set(self.collision_links)
        return h

    # coordinates ----------------------------------------------------------------------------
    @property
    def nz(self) -> int:
        """Number of independent joints."""
        return len(self.joint_names)

    @property
    def z(self) -> np.ndarray:
        """Current independent coordinates (``joint_names`` order)."""
        return self.q[self._z_index].copy()

    def full_q(self, z) -> np.ndarray:
        """``q = S_m z + b`` (Pinocchio order) from independent coordinates ``z``."""
        z = np.asarray(z, dtype=float).reshape(self.nz)
        return self.S_m @ z + self.b

    def z_from(self, values) -> np.ndarray:
        """Independent coordinates from a dict ``{joint name: value}`` (others at their defaults)
        or a full-length array in ``joint_names`` order."""
        if isinstance(values, dict):
            z = self.z_default.copy()
            for n, v in values.items():
                z[self.joint_index(n)] = float(v)
            return z
        z = np.asarray(values, dtype=float).reshape(-1)
        if z.shape != (self.nz,):
            raise ModelError(f"{self.name}: a configuration needs {self.nz} values ({', '.join(self.joint_names)}), got {z.size}")
        return z

    def joint_index(self, name: str) -> int:
        """Index of an independent joint in ``joint_names``; :class:`UnknownName` (with close matches) otherwise."""
        if name in self.mimics:
            raise ModelError(f"{self.name}: joint {name!r} is coupled by <mimic> to {self.mimics[name].leader!r}; "
                             "set that joint instead")
        try:
            return self.joint_names.index(name)
        except ValueError:
            raise UnknownName("joint", name, self.joint_names, where=f"of {self.name}", n=3, list_max=0) from None

    def set_configuration(self, values) -> list[str]:
        """Set the reference configuration; unnamed joints take 0 clipped into their limits.

        Returns a list of warnings for values outside the URDF limits (the caller decides whether
        to fail). Unknown joint names raise ModelError.
        """
        z = self.z_from(values)
        q = self.full_q(z)
        lo, hi = np.array(self.model.lowerPositionLimit), np.array(self.model.upperPositionLimit)
        out = []
        for n in self.all_joint_names:
            k = self._idx_q[n]
            if q[k] < lo[k] - 1e-12 or q[k] > hi[k] + 1e-12:
                tag = f" (mimic of {self.mimics[n].leader!r})" if n in self.mimics else ""
                out.append(f"{self.name}: joint {n!r}{tag} = {q[k]:.6g} is outside its limits [{lo[k]:.6g}, {hi[k]:.6g}]")
        self.q = q
        return out

    def configuration(self) -> dict[str, float]:
        """Current independent joint values by name."""
        return dict(zip(self.joint_names, self.z.tolist()))

    # links --------------------------------------------------------------------------------------
    def link_frame_id(self, link: str) -> int:
        """Pinocchio frame id of a URDF link; :class:`UnknownName` (with close matches) for unknown names."""
        if link not in self.link_names:
            raise UnknownName("link", link, self.link_names, where=f"of {self.name}", n=3, list_max=0)
        return self.link_frame_ids[link]

    def moving_link_frame_id(self, link: str, *, what: str = "contact") -> int:
        """Like :meth:`link_frame_id`, but ModelError if no joint moves the link (fixed to the palm)."""
        fid = self.link_frame_id(link)
        if self.model.frames[fid].parentJoint == 0:
            raise ModelError(f"{self.name}: {what} on link {link!r}, which no joint moves (it is fixed to the "
                             "palm); its Jacobian is zero")
        return fid

    def moving_link_joint(self, link: str, *, what: str = "contact") -> tuple[int, int]:
        """``(frame id, parent joint id)`` of a moving link (:meth:`moving_link_frame_id`), cached
        per link name (frame ids and the kinematic tree do not change after loading)."""
        hit = self._link_joints.get(link)
        if hit is None:
            fid = self.moving_link_frame_id(link, what=what)
            hit = self._link_joints[link] = (fid, self.model.frames[fid].parentJoint)
        return hit

    def link_placement(self, link: str, q=None) -> np.ndarray:
        """``g_a,link`` (4x4) at the full configuration ``q`` (default: the current one)."""
        fid = self.link_frame_id(link)
        q = self.q if q is None else np.asarray(q, dtype=float)
        data = self.model.createData()                     # not self.data: that is linearize()'s
        pin.forwardKinematics(self.model, data, q)
        return pin.updateFramePlacement(self.model, data, fid).homogeneous.copy()

    def __repr__(self) -> str:
        return f"Hand({self.name!r}, nz={self.nz}, nq={self.model.nq}, links={len(self.link_names)})"
