"""The matrix-level record of a linearised grasp (everything below ``linearize()``).

A :class:`Linearization` holds the matrices of the Fundamental Grasp Equation (33) evaluated at the
reference equilibrium, as plain numpy arrays. Nothing here imports Pinocchio: a record can be
filled from a URDF by :func:`graspkit.kinematics.grasp.linearize`, or by hand from the paper's printed
matrices (eqs. 66, 68, 69, 74, 76, 78, 79, 83).

Sizes (paper notation): ``c = #f`` contact constraints, ``nq = #q`` joints, ``nw = #w = #u`` object
freedoms (6 spatial, 3 planar: (vx, vy, wz) / (fx, fy, mz)), ``ns = #sigma`` synergies.

Frames and units: ``f`` in the object contact frames {C^o} (N, N*m); ``u`` as parametrised by the
grasp (default: translation of the {B} origin along world axes [m], rotation about world-parallel
axes through the {B} origin [rad]); ``w`` the external wrench on the object in {B} components.
"""

from __future__ import annotations

from dataclasses import MISSING, InitVar, dataclass, field, fields, replace

import numpy as np

from ..exceptions import BlockShapeError, NonFiniteError, StiffnessError

#: Names of the object-motion components of ``u`` ({B} origin translation, rotation) and of the
#: wrench components of ``w``, by size (6 spatial, 3 planar), in component order: the one source for
#: labels (``u.rz``), mode names (``δu_rz = 1``) and disturbance directions (``+fz``).
MOTION_AXES = {6: ("x", "y", "z", "rx", "ry", "rz"), 3: ("x", "y", "rz")}
WRENCH_AXES = {6: ("fx", "fy", "fz", "mx", "my", "mz"), 3: ("fx", "fy", "mz")}


def _as_matrix(name: str, value, shape: tuple[int, int]) -> np.ndarray:
    if type(value) is np.ndarray and value.dtype == np.float64 and value.shape == shape:
        total = float(np.add.reduce(value, axis=None)) if value.size else 0.0
        if total - total == 0.0:       # a finite sum: no NaN or inf entry (they propagate)
            return value
    a = np.atleast_2d(np.asarray(value, dtype=float))
    if a.shape != shape:
        raise BlockShapeError(f"{name}: expected shape {shape[0]}x{shape[1]}, got {a.shape[0]}x{a.shape[1]}")
    if not np.all(np.isfinite(a)):
        bad = np.argwhere(~np.isfinite(a))[0]
        raise NonFiniteError(f"{name}: entry [{bad[0]}, {bad[1]}] is {a[tuple(bad)]}")
    return a


def _finite_arrays(blocks) -> bool:
    """Whether every block is a 2-D float64 array with only finite entries (a finite sum of the
    blocks' sums: NaN and inf propagate)."""
    total = 0.0
    for b in blocks:               # each block's sum: NaN and inf propagate (a sum never hides one)
        if type(b) is not np.ndarray or b.dtype is not _F64 or b.ndim != 2:
            return False
        if b.size:
            total += _add_reduce(b, None)
    return float(total - total) == 0.0


_F64 = np.dtype(np.float64)
_add_reduce = np.add.reduce


def check_stiffness(name: str, K: np.ndarray, *, sym_rtol: float = 1e-6, pd_rtol: float = 1e-9) -> None:
    """Raise :class:`StiffnessError` unless ``K`` is square, symmetric (to ``sym_rtol`` of its largest
    entry) and positive definite (smallest eigenvalue above ``pd_rtol`` of its largest entry).

    Checked per diagonal block (:func:`diagonal_blocks`; the contact stiffness has one block per
    contact), so the cost is linear in the number of contacts instead of cubic."""
    if K.ndim != 2 or K.shape[0] != K.shape[1]:
        raise StiffnessError(f"{name}: stiffness must be square, got {K.shape}")
    if not K.size:
        return
    d = np.diagonal(K)
    if np.count_nonzero(K) == np.count_nonzero(d):     # diagonal: symmetric, eigenvalues d
        dl = d.tolist()
        lo, total = min(dl), sum(dl)
        if total - total == 0.0 and lo > pd_rtol * max(max(dl), -lo, 1e-300):
            return                 # finite and positive definite
    rows, cols = np.nonzero(K)                       # the one pass over the c x c entries
    vals = K[rows, cols]
    scale = float(np.abs(vals).max()) if vals.size else 0.0
    if scale == 0:
        shown = [0.0] * K.shape[0] if K.shape[0] <= 6 else "smallest 0"
        raise StiffnessError(f"{name}: stiffness must be positive definite, got eigenvalues {shown}")
    blocks = diagonal_blocks(K, (rows, cols))
    start = np.zeros(K.shape[0], dtype=int)
    for b in blocks:
        start[b] = b.start
    if np.any(start[rows] != start[cols]):           # an entry below the blocks: check K as one block
        blocks = [slice(0, K.shape[0])]
    stacks = _block_stacks(K / scale if len(blocks) == 1 else K, blocks)
    if len(blocks) > 1:
        stacks = [B / scale for B in stacks]         # entries in [-1, 1]: no overflow below
    asym = max(float(np.abs(B - np.swapaxes(B, 1, 2)).max()) for B in stacks)
    if asym > sym_rtol:
        raise StiffnessError(f"{name}: stiffness must be symmetric (max |K - K^T| = {asym * scale:.3g})")
    try:
        eig = np.concatenate([np.linalg.eigvalsh(0.5 * (B + np.swapaxes(B, 1, 2))).ravel() for B in stacks])
    except np.linalg.LinAlgError:
        raise StiffnessError(f"{name}: the eigenvalues of the stiffness do not converge (entries up to "
                             f"{scale:.3g})") from None
    if eig.min() <= pd_rtol:
        eig = eig * scale
        shown = np.round(np.sort(eig), 6).tolist() if eig.size <= 6 else f"smallest {eig.min():.3g}"
        raise StiffnessError(f"{name}: stiffness must be positive definite, got eigenvalues {shown}")


def _block_stacks(K: np.ndarray, blocks: list[slice]) -> list[np.ndarray]:
    """The diagonal blocks of ``K``, stacked by size (one (n_blocks, k, k) array per size k)."""
    by_size: dict[int, list[int]] = {}
    for b in blocks:
        by_size.setdefault(b.stop - b.start, []).append(b.start)
    out = []
    for k, starts in by_size.items():
        idx = np.asarray(starts)[:, None] + np.arange(k)[None, :]
        out.append(K[idx[:, :, None], idx[:, None, :]])
    return out


def diagonal_blocks(K: np.ndarray, nonzero: tuple | None = None) -> list[slice]:
    """The finest partition of ``range(n)`` into consecutive slices with ``K`` block diagonal on
    them as far as its upper part goes: a boundary after row i when no nonzero of rows ``<= i`` lies
    right of column i (entries below the blocks are for the caller to check). ``nonzero``: the
    ``np.nonzero(K)`` already computed. Linear in the number of nonzeros after that one pass."""
    n = K.shape[0]
    if n == 0:
        return []
    rows, cols = np.nonzero(K) if nonzero is None else nonzero
    last = np.arange(n)
    np.maximum.at(last, rows, cols)
    reach = np.maximum.accumulate(last)
    ends = np.flatnonzero(reach == np.arange(n)) + 1
    starts = np.r_[0, ends[:-1]]
    return [slice(int(a), int(b)) for a, b in zip(starts, ends)]


def expand_stiffness(name: str, value, n: int, what: str = "components") -> np.ndarray:
    """The ``n x n`` stiffness matrix of ``value``: a number ``k`` (``k I``), ``n`` numbers (the
    diagonal) or an ``n x n`` matrix; checked by :func:`check_stiffness` (finite, symmetric, positive
    definite). The one place that expands contact, joint and synergy stiffnesses (eqs. 25, 27, 32);
    ``what`` names the ``n`` things in the messages (``"joints"``, ``"synergies"``)."""
    K = np.asarray(value, dtype=float)
    if K.ndim == 0:
        k = float(K)
        K = k * np.eye(n)
        if k > 0.0 and k - k == 0.0:   # k I with a finite k > 0: symmetric positive definite
            return K
    elif K.ndim == 1:
        if K.size != n:
            raise StiffnessError(f"{name}: has {K.size} entries for {n} {what}")
        K = np.diag(K)
    elif K.shape != (n, n):
        raise StiffnessError(f"{name}: must be {n}x{n} ({n} {what}), got {'x'.join(map(str, K.shape))}")
    if not np.all(np.isfinite(K)):
        raise StiffnessError(f"{name}: stiffness must be finite")
    check_stiffness(name, K)
    return K


@dataclass(frozen=True)
class ReferenceGeometry:
    """Where the matrices of a :class:`Linearization` were computed (filled by
    :func:`graspkit.kinematics.grasp.linearize`; None for matrices given by hand).

    Attributes (world = palm frame {A}, SI units):
        hand, grasp: names. contact_poses: ``g_ac`` (4x4) of each contact frame (object side).
        contact_links, contact_models: per contact. object_pose: ``g_ab`` (4x4) of the object frame {B}.
        object_shape: display shape (dict) or None. u_param: ``"world"`` or ``"body"`` (eq. 14).
        J_o: (nw x nw) object Jacobian (``G_t^T = G^T J_o``). B: per contact, its selection matrix.
        preload_wrench_body: ``G f̄`` (nw,). tau_reference: ``J^T f̄`` (nq,). q_reference: joint values
        by name. notes: warnings of the contact models.
    """

    hand: str
    grasp: str
    contact_poses: tuple
    contact_links: tuple[str, ...]
    contact_models: tuple[str, ...]
    object_pose: np.ndarray
    object_shape: dict | None
    u_param: str
    J_o: np.ndarray
    B: tuple
    preload_wrench_body: np.ndarray
    tau_reference: np.ndarray
    q_reference: dict
    notes: tuple[str, ...] = ()

    @classmethod
    def _from_linearize(cls, **values) -> "ReferenceGeometry":
        """``cls(**values)`` without the dataclass ``__init__`` (one dict update instead of a frozen
        ``__setattr__`` per field): for :func:`graspkit.kinematics.grasp.linearize`, which passes every
        field."""
        obj = object.__new__(cls)
        obj.__dict__.update(values)
        return obj

    @property
    def contact_positions_world(self) -> np.ndarray:
        """(n_contacts x 3) contact points."""
        return np.array([g[:3, 3] for g in self.contact_poses])

    @property
    def contact_rotations_world(self) -> np.ndarray:
        """(n_contacts x 3 x 3) contact frame axes (columns; z = the contact normal)."""
        return np.array([g[:3, :3] for g in self.contact_poses])


@dataclass(frozen=True)
class Linearization:
    """Matrices of the linearised grasp at the reference configuration (eq. 33).

    Attributes:
        G: ``{}^bG`` (nw x c), grasp matrix in body frame (eq. 6); equilibrium ``w + G f = 0`` (8).
        Gt: ``{}^bG_t`` (nw x c), with ``G_t^T = G^T J_o`` (eq. 14): ``C_o = G_t^T u``.
        J: ``{}^{c^o}J`` (c x nq), hand Jacobian in object contact frames (eq. 17): ``C_h = J q`` (19).
        Q: (nq x nq) ``d(J^T f)/dq`` at the preload (eq. 22).
        U: (nq x nw) ``d(J^T f)/du`` at the preload (eqs. 22, 120).
        Kc: (c x c) contact stiffness, SPD (eq. 25). Kq: (nq x nq) joint stiffness, SPD (eq. 27).
        S: (nq x ns) synergy matrix (eq. 29), or None for models without synergies.
        Ks: (ns x ns) synergy stiffness K_sigma (eq. 32); Sigma: (ns x ns) ``d(S^T tau)/dsigma`` (eq. 31).
        planar: True for problems in the plane xy (nw = 3).
        joint_names, contact_names: labels for reports (lengths nq and number of contacts).
        f_labels: one label per contact constraint (length c), e.g. ``"c1.fx"``.
        preload: the reference contact forces f-bar (length c), for reports and figures.
        reference: the :class:`ReferenceGeometry` of a linearised URDF grasp (None otherwise).
        source: where the numbers come from, in words (e.g. the paper's equations).
    """

    G: np.ndarray
    Gt: np.ndarray
    J: np.ndarray
    Q: np.ndarray
    U: np.ndarray
    Kc: np.ndarray
    Kq: np.ndarray
    S: np.ndarray | None = None
    Ks: np.ndarray | None = None
    Sigma: np.ndarray | None = None
    planar: bool = False
    joint_names: tuple[str, ...] = ()
    contact_names: tuple[str, ...] = ()
    f_labels: tuple[str, ...] = ()
    preload: np.ndarray | None = None
    reference: ReferenceGeometry | None = field(default=None, compare=False)
    source: str = field(default="", compare=False)
    #: set only by graspkit.kinematics.grasp.linearize: G, Gt, J, Q, U, Kc, Kq are float64 arrays it
    #: built with the right shapes, Kc (block diagonal of checked contact stiffnesses) and Kq (from
    #: expand_stiffness) already checked; only their finiteness is then checked (one sum for all).
    built: InitVar[bool] = False

    def __post_init__(self, built: bool = False):
        set_ = lambda k, v: object.__setattr__(self, k, v)  # noqa: E731 (frozen dataclass)
        blocks = (self.G, self.Gt, self.J, self.Q, self.U, self.Kc, self.Kq)
        if built and self.G.shape[0] in (3, 6) and _finite_arrays(blocks):
            nw, c = self.G.shape
            nq = self.J.shape[1]
        else:
            G = np.atleast_2d(np.asarray(self.G, dtype=float))
            nw, c = G.shape
            if nw not in (3, 6):
                raise BlockShapeError(f"G: expected 3 (planar) or 6 rows, got {nw}")
            J = np.atleast_2d(np.asarray(self.J, dtype=float))
            nq = J.shape[1]
            set_("G", _as_matrix("G", G, (nw, c)))
            set_("Gt", _as_matrix("Gt", self.Gt, (nw, c)))
            set_("J", _as_matrix("J", J, (c, nq)))
            set_("Q", _as_matrix("Q", self.Q, (nq, nq)))
            set_("U", _as_matrix("U", self.U, (nq, nw)))
            set_("Kc", _as_matrix("Kc", self.Kc, (c, c)))
            set_("Kq", _as_matrix("Kq", self.Kq, (nq, nq)))
            check_stiffness("Kc", self.Kc)
            check_stiffness("Kq", self.Kq)
        if self.S is not None:
            S = np.asarray(self.S, dtype=float)
            S = S.reshape(nq, -1) if S.ndim == 1 else S
            set_("S", _as_matrix("S", S, (nq, S.shape[1] if S.ndim == 2 else 1)))
            ns = self.S.shape[1]
            set_("Ks", _as_matrix("Ks", np.eye(ns) if self.Ks is None else self.Ks, (ns, ns)))
            set_("Sigma", _as_matrix("Sigma", np.zeros((ns, ns)) if self.Sigma is None else self.Sigma, (ns, ns)))
            check_stiffness("Ks", self.Ks)
        if self.planar and nw != 3:
            raise BlockShapeError(f"planar grasp needs nw = 3, got {nw}")
        if self.preload is not None:
            set_("preload", np.asarray(self.preload, dtype=float).reshape(c))
        if not self.joint_names:
            set_("joint_names", tuple(f"q{k + 1}" for k in range(nq)))
        if not self.f_labels:
            set_("f_labels", tuple(f"f{k + 1}" for k in range(c)))

    @classmethod
    def _from_linearize(cls, finite_sum=None, **values) -> "Linearization":
        """The record :func:`graspkit.kinematics.grasp.linearize` returns: ``cls(**values, built=True)``
        without the dataclass ``__init__``. G, Gt, J, Q, U (and S, Sigma with synergies) are float64
        arrays it built with the right shapes, and only their finiteness is checked (one sum each;
        or, given ``finite_sum``, the sum of every entry of G, Gt, J, Q, U that the caller took in one
        reduction over the one array they are views of: NaN and inf propagate into it);
        K_c, K_q and K_sigma are its checked stiffnesses. Anything else (S or Sigma not of shape
        nq x ns, ns x ns) takes ``__init__``, which reports it."""
        G, S = values["G"], values.get("S")
        if finite_sum is None:
            blocks = (G, values["Gt"], values["J"], values["Q"], values["U"])
            finite = True
        else:
            blocks, finite = (), float(finite_sum - finite_sum) == 0.0
        if S is not None:
            blocks += (S, values["Sigma"])
        if (G.shape[0] not in (3, 6) or not finite or not _finite_arrays(blocks)
                or (S is not None and (S.shape[0] != values["J"].shape[1]
                                       or values["Sigma"].shape != (S.shape[1], S.shape[1])
                                       or values["Ks"].shape != (S.shape[1], S.shape[1])))):
            return cls(**values, built=True)
        obj = object.__new__(cls)
        d = obj.__dict__
        if len(values) < len(_FIELD_DEFAULTS) + 7:     # not every field given: the defaults first
            d.update(_FIELD_DEFAULTS)
        d.update(values)
        nq, c = values["J"].shape[1], G.shape[1]
        if d["preload"] is not None:
            d["preload"] = np.asarray(d["preload"], dtype=float).reshape(c)
        if not d["joint_names"]:
            d["joint_names"] = tuple(f"q{k + 1}" for k in range(nq))
        if not d["f_labels"]:
            d["f_labels"] = tuple(f"f{k + 1}" for k in range(c))
        return obj

    # sizes ------------------------------------------------------------------------------------
    @property
    def c(self) -> int:
        """Number of contact constraints #f."""
        return self.G.shape[1]

    @property
    def nq(self) -> int:
        return self.J.shape[1]

    @property
    def nw(self) -> int:
        """Object freedoms #w = #u (3 planar, 6 spatial)."""
        return self.G.shape[0]

    @property
    def ns(self) -> int:
        return 0 if self.S is None else self.S.shape[1]

    def with_synergies(self, S, Ks=None, Sigma=None) -> "Linearization":
        """Same grasp with another synergy matrix (and stiffness K_sigma, Sigma)."""
        S = np.asarray(S, dtype=float)
        S = S.reshape(self.nq, -1) if S.ndim == 1 else S
        return replace(self, S=S, Ks=Ks, Sigma=Sigma)


#: Linearization's fields with defaults (for Linearization._from_linearize)
_FIELD_DEFAULTS = {f.name: f.default for f in fields(Linearization) if f.default is not MISSING}
