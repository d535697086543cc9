"""Cross-check against SynGrasp 2.2 on its paradigmatic-hand example grasp (issue #9).

The reference numbers are SynGrasp 2.2's, run in GNU Octave on its paradigmatic hand (bundled in
tests/data/syngrasp_paradigmatic/, see its README; mm units there, SI here). The grasp is built from
configs/human_syngrasp_example.yaml, i.e. from the repository alone.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

import graspkit
from graspkit.core.fgm import build_fgm
from graspkit.analysis.properties import grasp_properties
from graspkit.analysis.subspaces import decompose

ROOT = Path(__file__).resolve().parents[1]
CASE = ROOT / "tests" / "data" / "syngrasp_paradigmatic" / "paradigmatic_demo_case.json"
CONFIG = ROOT / "configs" / "human_syngrasp_example.yaml"

MM = 1e-3
#: SynGrasp compliance maps [N; N*mm] -> [mm; rad]; ours [N; N*m] -> [m; rad].
OUT_SI = np.diag([MM] * 3 + [1.0] * 3)
IN_SI = np.diag([1.0] * 3 + [1 / MM] * 3)


def _m(entry) -> np.ndarray:
    return np.array(entry["data"], dtype=float).reshape(entry["shape"])


@pytest.fixture(scope="module")
def case():
    return json.loads(CASE.read_text())


@pytest.fixture(scope="module")
def problem():
    return graspkit.load(CONFIG)


def test_fingertips_and_normals(case, problem):
    lin = problem.linearization
    points = lin.reference.contact_positions_world
    np.testing.assert_allclose(points, _m(case["inputs"]["contact_points"]).T * MM, rtol=0, atol=1e-12)
    normals = np.array([R[:, 2] for R in lin.reference.contact_rotations_world])   # contact z = normal
    np.testing.assert_allclose(normals, _m(case["inputs"]["contact_normals"]).T, atol=1e-9)
    np.testing.assert_allclose(lin.reference.object_pose[:3, 3], _m(case["inputs"]["object_center"]).ravel() * MM,
                               atol=1e-12)


def test_singular_values_of_G_and_J(case, problem):
    lin = problem.linearization
    G_si = np.diag([1.0] * 3 + [MM] * 3) @ _m(case["outputs"]["G"])   # moment rows N*mm -> N*m
    J_si = _m(case["outputs"]["J"]) * MM                               # mm/rad -> m/rad
    np.testing.assert_allclose(np.linalg.svd(lin.G, compute_uv=False), np.linalg.svd(G_si, compute_uv=False),
                               rtol=1e-9)
    np.testing.assert_allclose(np.linalg.svd(lin.J, compute_uv=False), np.linalg.svd(J_si, compute_uv=False),
                               rtol=1e-9, atol=1e-15)


def test_compliance_and_internal_forces(case, problem):
    props = grasp_properties(problem.system())
    C_si = OUT_SI @ _m(case["outputs"]["C_grasp"]) @ IN_SI
    err = np.abs(props.compliance - C_si).max() / np.abs(C_si).max()
    assert err < 1e-6
    assert props.internal_forces.shape[1] == int(_m(case["outputs"]["nh"]).item()) == 4
    # same subspace as SynGrasp's orthonormal basis E (compare projectors, bases are not unique):
    # SynGrasp's forces are world components, ours are in the contact frames: rotate ours to world
    R = problem.linearization.reference.contact_rotations_world
    E_world = np.vstack([R[i] @ props.internal_forces[3 * i:3 * i + 3] for i in range(5)])
    E_ref = _m(case["outputs"]["E_internal_forces"])
    np.testing.assert_allclose(E_world @ np.linalg.pinv(E_world), E_ref @ E_ref.T, atol=1e-8)


def test_case_b_nonuniform_stiffness(case, problem):
    """SynGrasp's case B: Kc = blkdiag(k_i I3), Kq = diag(1.0 .. 2.9), Kz = diag(0.5 .. 2), mm units."""
    lin = problem.linearization
    b = case["caseB"]
    lin_b = lin.__class__(**{**{k: getattr(lin, k) for k in ("G", "Gt", "J", "Q", "U", "S", "Sigma", "planar",
                                                             "joint_names", "contact_names", "f_labels", "preload")},
                             "Kc": _m(b["Kc"]) / MM, "Kq": _m(b["Kq"]) * MM, "Ks": _m(b["Kz"]) * MM})
    props = grasp_properties(build_fgm(lin_b, "soft_synergy"))
    C_si = OUT_SI @ _m(b["C_grasp"]) @ IN_SI
    assert np.abs(props.compliance - C_si).max() / np.abs(C_si).max() < 1e-6


def test_synergy_sweep(case, problem):
    """SynGrasp's sweep over n_sigma = 1..15: internal forces nh = min(n_sigma, 9) (column 3), and its
    rigid-body motion count nrb = cols(ker P) (column 4) equals our kinematic + redundant dimensions."""
    table = _m(case["sweep"]["table"])
    santello = np.loadtxt(ROOT / "graspkit" / "models" / "human_paradigmatic" / "santello_synergies.csv", delimiter=",")
    lin = problem.linearization
    for row in table[:15]:
        k = int(row[0])
        system = build_fgm(lin.with_synergies(santello[:, :k], Ks=1e-3 * np.eye(k)), "soft_synergy")
        props = grasp_properties(system)
        assert props.internal_forces.shape[1] == int(row[2]) == min(k, 9), k
        dims = decompose(system).dims
        assert dims["pure_squeeze"] + dims["spurious_squeeze"] == int(row[2]), k
        assert dims["kinematic"] + dims["redundant"] == int(row[3]), k
