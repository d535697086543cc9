"""Quality indices (graspkit.analysis.quality) and stability (graspkit.analysis.stability).

Ferrari–Canny of two opposed planar hard fingers on a disc (radius R, contacts (∓R, 0), normals
±x, L = R), derived by hand: with a = 1/√(1+μ²), b = μ/√(1+μ²) the primitive wrenches are
(±a, ±b, ∓b) — four points with centroid 0 forming a tetrahedron whose faces are all at distance
ε_L1 = ab/√(b² + 2a²) = μ/√((1+μ²)(2+μ²)); the L∞ set conv{0,P1,P2} ⊕ conv{0,P3,P4} has support
function h(u) = max(0, a u_x + b|u_y − u_m|) + max(0, −a u_x + b|u_y + u_m|), minimised on the
unit sphere at u ∝ (2b/a, 1, 1): ε_L∞ = √2 ab/√(a² + 2b²) = √2 μ/√((1+μ²)(1+2μ²)).
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml
from scipy.linalg import expm

sys.path.insert(0, str(Path(__file__).parent))

from graspkit.analysis.forces import contact_cones  # noqa: E402
from graspkit.analysis.quality import (characteristic_length, ferrari_canny, object_velocity_map,  # noqa: E402
                                       syngrasp_indices)
from graspkit.analysis.stability import load_stiffness, stiffness_check, world_fixed_response  # noqa: E402
from graspkit.api import GraspProblem  # noqa: E402
from graspkit.analysis.properties import grasp_properties  # noqa: E402
from graspkit.core.solve import canonical_form  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
SYNGRASP = ROOT / "tests" / "data" / "syngrasp_paradigmatic" / "paradigmatic_demo_case.json"


def _disc(R):
    return np.array([[1.0, 0, 1, 0], [0, 1, 0, 1], [0, -R, 0, R]])


@pytest.mark.parametrize("mu", [0.2, 0.5, 1.0, 3.0])
@pytest.mark.parametrize("R", [0.05, 1.0])
def test_ferrari_canny_two_fingers_on_a_disc(mu, R):
    cones = contact_cones(["a", "b"], ["planar_hard_finger"] * 2, [[1, 0], [-1, 0]], mu)
    fc = ferrari_canny(_disc(R), cones, R)
    assert fc.l1 == pytest.approx(mu / math.sqrt((1 + mu ** 2) * (2 + mu ** 2)), rel=1e-10)
    assert fc.linf == pytest.approx(math.sqrt(2) * mu / math.sqrt((1 + mu ** 2) * (1 + 2 * mu ** 2)), rel=1e-10)
    assert fc.to_dict()["length"] == R


def test_ferrari_canny_zero_without_force_closure():
    # both fingers on the same side: no force closure
    cones = contact_cones(["a", "b"], ["planar_hard_finger"] * 2, [[1, 0], [1, 0]], 0.5)
    G = np.array([[1.0, 0, 1, 0], [0, 1, 0, 1], [0, -1, 0, -1.0]])
    fc = ferrari_canny(G, cones, 1.0)
    assert fc.l1 == 0.0 and fc.linf == 0.0


def _matrix(m):
    return np.array(m["data"], dtype=float).reshape(m["shape"])


def test_syngrasp_indices_match_syngrasp():
    d = json.loads(SYNGRASP.read_text())["outputs"]
    q = {k: _matrix(v).item() for k, v in d["quality"].items()}
    ind = syngrasp_indices(_matrix(d["G"]), _matrix(d["J"]))
    assert ind.sigma_min_G == pytest.approx(q["minSVG"], rel=1e-10)
    assert ind.isotropy_G == pytest.approx(q["graspIsotropyIndex"], rel=1e-10)
    assert ind.distance_singular == pytest.approx(q["distSingularConfiguration"], rel=1e-10)
    assert ind.uniformity == pytest.approx(q["unifTransf"], rel=1e-10)
    assert ind.ellipsoid_volume == pytest.approx(q["manipEllipsoidVolume"], rel=1e-8)
    assert ind.blind_to == ("synergies", "units")


def test_syngrasp_indices_are_blind_to_units():
    """Same grasp in mm instead of m: σ_min(H_O) scales by 1000 (H_O's rows mix m/s and rad/s)."""
    g = GraspProblem.from_dict(yaml.safe_load((ROOT / "configs" / "human_syngrasp_example.yaml").read_text()),
                               ROOT / "configs")
    lin = g.linearization
    si = syngrasp_indices(lin.G, lin.J)
    D = np.diag([1, 1, 1, 1e3, 1e3, 1e3])
    mm = syngrasp_indices(D @ lin.G, 1e3 * lin.J)
    assert mm.ellipsoid_volume != pytest.approx(si.ellipsoid_volume, rel=1e-3)
    H = np.linalg.pinv(lin.G).T @ lin.J                  # (G^T (G G^T)^-1)^T J, independently
    assert object_velocity_map(lin.G, lin.J) == pytest.approx(H, abs=1e-9 * np.abs(H).max())
    q = json.loads(SYNGRASP.read_text())["outputs"]["quality"]   # SynGrasp's grasp is this one, in mm
    assert mm.distance_singular == pytest.approx(_matrix(q["distSingularConfiguration"]).item(), rel=1e-6)
    assert mm.sigma_min_G == pytest.approx(_matrix(q["minSVG"]).item(), rel=1e-6)


def test_characteristic_length():
    assert characteristic_length({"type": "sphere", "radius": 0.04}) == 0.04
    assert characteristic_length({"type": "square", "size": [2.0, 2.0]}) == pytest.approx(math.sqrt(2))
    assert characteristic_length(None, [[0.03, 0.04, 0]]) == pytest.approx(0.05)


# ----------------------------------------------------------------------------------------------
def _allegro(squeeze, path=ROOT / "tests" / "data" / "allegro_tripod_origins.yaml"):
    d = yaml.safe_load(path.read_text())
    d["preload"]["squeeze"] = squeeze
    return GraspProblem.from_dict(d, path.parent)


def test_stability_warning_allegro_10N_squeeze():
    g = _allegro(10.0)
    p = grasp_properties(g.system())
    chk = stiffness_check(p.stiffness, 0.0399)
    assert not chk.stable
    assert chk.smallest == pytest.approx(-0.66, abs=0.01)       # the number
    assert chk.eigenvalues_scaled[0] < 0                          # same sign in N/m (congruence)
    assert chk.direction_label.startswith("rotation")
    assert "not positive definite" in chk.warning()
    # the unstable direction really loses stiffness: u^T K u < 0
    u = chk.direction
    assert u @ p.stiffness @ u < 0
    ok = stiffness_check(grasp_properties(_allegro(2.0).system()).stiffness, 0.0399)
    assert ok.stable and ok.warning() is None
    # the bundled tripod closed from geometry: unstable at 10 N too, its eigenvalue the smallest of the
    # symmetric part of K_g with rotations scaled by the radius (checked by numpy's eigvalsh here)
    K = grasp_properties(_allegro(10.0, ROOT / "configs" / "allegro_tripod.yaml").system()).stiffness
    new = stiffness_check(K, 0.0399)
    D = np.diag([1.0, 1.0, 1.0, 1 / 0.0399, 1 / 0.0399, 1 / 0.0399])
    assert not new.stable and new.eigenvalues_scaled[0] == pytest.approx(
        np.linalg.eigvalsh(D @ (K + K.T) / 2 @ D)[0], rel=1e-9)


def _rot(theta):
    x, y, z = theta
    return expm(np.array([[0, -z, y], [z, 0, -x], [-y, x, 0]]))


def test_world_fixed_load_stiffness_against_equilibrium_differences():
    """Object held by the Allegro tripod (its linear response C_g, W_f), loaded by gravity at a
    body-fixed point r: the exact load in {B} is w(u) = [R(θ)ᵀR₀ F; r × R(θ)ᵀR₀ F] (θ about
    world-parallel axes). The equilibrium u = C_g (δw + w(u) − w(0)) is solved by fixed-point
    iteration for small δw; its finite differences must equal C_eff, not C_g."""
    g = _allegro(2.0)
    cf = canonical_form(g.system())
    p = grasp_properties(g.system())
    R0 = np.asarray(g.linearization.reference.object_pose)[:3, :3]
    F = np.array([0.0, 0.0, -0.3 * 9.81])
    r = np.array([0.004, -0.003, 0.01])
    L = load_stiffness(R0, F, point_body=r)
    resp = world_fixed_response(cf, L, p.stiffness)
    C = -cf.W("u")

    def w_load(u):
        fb = (_rot(u[3:]) @ R0).T @ F
        return np.r_[fb, np.cross(r, fb)]

    w0 = w_load(np.zeros(6))
    eps = 1e-4
    cols = []
    for k in range(6):
        dw = np.zeros(6)
        dw[k] = eps * (1.0 if k < 3 else 0.05)
        u = np.zeros(6)
        for _ in range(200):
            u_new = C @ (dw + w_load(u) - w0)
            if np.abs(u_new - u).max() < 1e-16:
                break
            u = u_new
        cols.append(u / dw[k])
    fd = np.column_stack(cols)
    scale = np.abs(resp.compliance).max()
    assert np.abs(fd - resp.compliance).max() < 1e-3 * scale
    assert np.abs(fd - C).max() > 3e-3 * scale                 # the term matters: C_g alone is off
    assert resp.stiffness @ resp.compliance == pytest.approx(np.eye(6), abs=1e-8)
    # its size next to K_g: the rotational block and the translation-rotation block
    Kg = p.stiffness
    rel_rot = np.abs(L[3:, 3:]).max() / np.abs(Kg[3:, 3:]).max()
    rel_tr = np.abs(L[:3, 3:]).max() / np.abs(Kg[:3, 3:]).max()
    assert rel_rot > 0 and rel_tr > 0


def test_world_fixed_planar_body_parametrisation():
    R0 = np.eye(3)
    F = np.array([0.0, -2.0, 0.0])
    Lw = load_stiffness(R0, F, planar=True)
    th = 1e-6                                              # finite difference of f^b = R(θ)ᵀ F
    fb = _rot([0, 0, th]).T @ F
    assert Lw[:2, 2] == pytest.approx((fb[:2] - F[:2]) / th, abs=1e-5)
    assert np.all(Lw[:, :2] == 0)
    Lb = load_stiffness(R0, F, u_param="body")
    assert Lb == pytest.approx(load_stiffness(R0, F))      # R0 = I: both parametrisations agree
