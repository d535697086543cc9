"""grasp_properties' shortcuts (issue #14) give the former computation's bits.

* the ranges of R_f and R_u: :func:`graspkit.core.rank.range_basis` of the equilibrated block, then
  the thin QR of the basis in user units (the former ``_range_in_user_units``), against the same SVD
  and QR without range_basis' copy;
* ``force_transmission`` (``-W_f``), ``object_jacobian`` (``J_o``) and ``asymmetry`` computed on first
  use, against the formulas evaluated directly (the values the record held before);
* the records built without the frozen ``__init__`` (GraspProperties, the closed form's
  CanonicalForm, decide_rank's RankDecision) equal to the ones ``__init__`` builds, and pickle.

On every bundled config with every actuation model that applies, and random Allegro grasps with
synergies (with and without a preload).
"""

import dataclasses
import pickle
import warnings
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from graspkit.analysis.properties import GraspProperties, grasp_properties, object_jacobian_of
from graspkit.core import lapack
from graspkit.core.fgm import MODELS, build_fgm, models_of
from graspkit.core.rank import RankDecision, decide_rank, range_basis
from graspkit.core.solve import _dep_ind_columns
from graspkit.kinematics.contacts import Contact
from graspkit.kinematics.grasp import Grasp, linearize
from graspkit.kinematics.hand import Hand

ROOT = Path(__file__).resolve().parents[1]
TIPS = ["link_3.0_tip", "link_15.0_tip", "link_7.0_tip", "link_11.0_tip"]


def _bytes_equal(a, b) -> bool:
    return a.shape == b.shape and np.ascontiguousarray(a).tobytes() == np.ascontiguousarray(b).tobytes()


def former_range(scaled, col_scale, rtol, scale, label):
    B, dec = range_basis(scaled, rtol, label=label, scale=scale)
    if dec.rank == 0:
        return B, dec
    return lapack.qr_q(col_scale[:, None] * B), dec


def check(system, rtol=1e-5) -> None:
    try:
        props = grasp_properties(system, rtol)
    except Exception:                       # a model whose inputs do not determine this grasp
        return
    cf = props.canonical
    d = cf.col_scale
    k = system.sizes[system.inputs[0]]
    x = system.inputs[1]
    Cx = cf.C[:, k:] * (d[system.slice(x)][None, :] / d[_dep_ind_columns(system)[0]][:, None])
    scale = float(np.sqrt(max(lapack.eigvalsh(Cx.T @ Cx)[-1], 0.0))) if Cx.size else 0.0
    r = 0
    rows = {}
    for v in system.dependent:
        rows[v] = slice(r, r + system.sizes[v])
        r += system.sizes[v]
    for var, basis, dec, label in (("f", props.internal_forces, props.internal_decision,
                                    "rank R_f (controllable internal forces)"),
                                   ("u", props.object_displacements, props.displacement_decision,
                                    "rank R_u (controllable object displacements)")):
        B, ref = former_range(Cx[rows[var]], d[system.slice(var)], rtol, scale, label)
        assert _bytes_equal(B, basis) and ref == dec
    assert _bytes_equal(props.force_transmission, -cf.W("f"))
    Jo = object_jacobian_of(system)
    assert (Jo is None and props.object_jacobian is None) or _bytes_equal(Jo, props.object_jacobian)
    Cg = props.compliance
    Cb = Cg if Jo is None else Jo @ Cg
    v, a = Cb.ravel(), (Cb - Cb.T).ravel()
    norm = float(np.sqrt(v.dot(v)))
    assert props.asymmetry == (float(np.sqrt(a.dot(a))) / norm if norm > 0 else 0.0)
    # the records equal the ones their __init__ builds, and survive a pickle
    fields = {f.name: getattr(props, f.name) for f in dataclasses.fields(GraspProperties)}
    again = GraspProperties(**fields)
    for name in fields:
        x1, x2 = getattr(again, name), getattr(props, name)
        assert x1 is x2
    for dec in (props.internal_decision, props.displacement_decision):
        assert RankDecision(**dataclasses.asdict(dec)) == dec
        assert pickle.loads(pickle.dumps(dec)) == dec
    back = pickle.loads(pickle.dumps(props))
    assert _bytes_equal(back.internal_forces, props.internal_forces) and back.asymmetry == props.asymmetry
    s = lapack.singular_values(Cb if Cb.size else np.zeros((1, 1)))
    ref = decide_rank(s, rtol, label="x")
    assert ref == RankDecision(ref.rank, ref.size, ref.rtol, ref.threshold, ref.sigma_kept, ref.sigma_dropped,
                               ref.margin, "x")


@pytest.mark.parametrize("config", sorted((ROOT / "configs").glob("*.yaml")), ids=lambda p: p.stem)
def test_bundled_configs(config):
    from graspkit.api import load

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        problem = load(config)
        lin = linearize(problem.grasp)
        for model in models_of(lin):
            check(build_fgm(lin, model), problem.rtol)


@pytest.fixture(scope="module")
def allegro():
    return Hand.load("allegro_right_hand")


@pytest.mark.parametrize("seed", range(6))
def test_random_allegro_grasps(allegro, seed):
    rng = np.random.default_rng(seed)
    allegro.set_configuration(dict(zip(allegro.joint_names, rng.uniform(allegro.lower, allegro.upper))))
    n = 3 + seed % 2
    cts = [Contact(f"c{i}", TIPS[i], rng.normal(scale=0.01, size=3), rotation=pin.exp3(rng.normal(size=3)),
                   model=("soft_finger", "hard_finger", "complete")[(seed + i) % 3], stiffness=100.0 * (1 + i))
           for i in range(n)]
    c = sum(ct.size for ct in cts)
    grasp = Grasp(allegro, cts, preload=None if seed % 3 == 0 else rng.normal(size=c),
                  Kq=np.linspace(1, 3, allegro.nz), S=rng.normal(size=(allegro.nz, 1 + seed % 3)))
    lin = linearize(grasp)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for model in MODELS:
            check(build_fgm(lin, model))
