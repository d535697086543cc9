"""Numerics found while hardening (issue #13): round-off blocks count as zero (Talos gripper), rank
margins of G and J and the soft-finger squeeze preload are unit-invariant, the compliance's
symmetric part is taken in one frame, the stiffness check is linear in the contacts."""

from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np
import pytest
import yaml

import graspkit
from graspkit.api import GraspProblem
from graspkit.core.linearization import check_stiffness, diagonal_blocks
from graspkit.exceptions import StiffnessError

from .harness import CONFIGS, ROOT
from .units import moment_scale, scaled_case

TALOS = ROOT / "tests" / "data" / "talos_gripper_box.yaml"


def test_talos_gripper_is_full_rank_with_subspaces():
    g = graspkit.load(TALOS)
    lin = g.linearization
    assert np.all(lin.Q == 0) and np.all(lin.U == 0)        # the squeeze cancels on the rigid last link
    r = g.analyze().to_dict()
    A = r["fgm"]["rank"]
    assert A["rank"] == r["fgm"]["shape"][0] == 47 and A["margin"] > 1e3
    assert r["subspaces"] is not None and r["subspaces"]["internal"]["dim"] == 7
    assert not [w for w in r["warnings"] if "rank deficient" in w]
    # the preload does not change the FGM: same decision as without it
    cfg = yaml.safe_load(TALOS.read_text())
    cfg.pop("preload")
    r0 = GraspProblem.from_dict(cfg, TALOS.parent).analyze().to_dict()
    assert r0["fgm"]["rank"]["margin"] == pytest.approx(A["margin"], rel=1e-12)


def test_real_preload_terms_are_kept():
    """Q and U of the paper's precision grasp (a preload that does not cancel) are untouched."""
    lin = graspkit.load(CONFIGS / "paper_precision.yaml").linearization
    assert np.abs(lin.Q).max() > 0.1 and np.abs(lin.U).max() > 0.1


def _margins(r: dict) -> dict:
    out = {"G": r["ranks"]["G"]["margin"], "J": r["ranks"]["J"]["margin"], "A": r["fgm"]["rank"]["margin"],
           "R_f": r["internal_forces"]["decision"]["margin"], "R_u": r["object_displacements"]["decision"]["margin"]}
    out.update({f"sub.{k}": v["margin"] for k, v in (r["subspaces"] or {}).items()
                if isinstance(v, dict) and "margin" in v})
    return out


@pytest.mark.parametrize("name", ["human_tripod", "allegro_tripod", "paper_power_synergy"])
def test_units_metres_to_millimetres(name):
    """Every margin, the preload (soft fingers: N and N*m mixed) and the compliance are the same grasp
    in millimetres; before, the J margin of the human tripod went from 266.8 to 30.3."""
    L = 1000.0
    with tempfile.TemporaryDirectory() as d:
        mm = scaled_case(CONFIGS / f"{name}.yaml", Path(d), L)
        a = graspkit.load(CONFIGS / f"{name}.yaml").analyze().to_dict()
        b = graspkit.load(mm).analyze().to_dict()
    ma, mb = _margins(a), _margins(b)
    assert ma.keys() == mb.keys()
    for k in ma:
        if ma[k] is None:
            assert mb[k] is None, k
        elif ma[k] > 1e8:            # threshold / a dropped singular value that is round-off (~eps)
            assert mb[k] > 1e8, k
        else:
            assert mb[k] == pytest.approx(ma[k], rel=1e-9), k
    fa, fb = np.array(a["preload"]["f"]), np.array(b["preload"]["f"])
    assert np.abs(fa * moment_scale(a["preload"]["labels"], L) - fb).max() <= 1e-12 * np.abs(fb).max()
    nw = len(a["compliance"])
    Du = np.diag([L if (i < nw // 2 if nw == 6 else i < 2) else 1.0 for i in range(nw)])   # du: m -> mm
    Dw = np.diag([1.0 if (i < nw // 2 if nw == 6 else i < 2) else L for i in range(nw)])   # dw: N*m -> N*mm
    Ca, Cb = np.array(a["compliance"]), np.array(b["compliance"])
    assert np.abs(Du @ Ca @ np.linalg.inv(Dw) - Cb).max() <= 1e-9 * np.abs(Cb).max()
    assert [w for w in a["warnings"]] == [w for w in b["warnings"]]   # no new warning from the units


def test_compliance_symmetric_part_in_one_frame(tmp_path):
    """Rotated {B}: u_param world and body describe the same grasp, so the asymmetry and the
    eigenvalues of the symmetric part (taken in {B} on both sides) agree; before, 1.04 vs 0.013."""
    cfg = yaml.safe_load((CONFIGS / "allegro_tripod.yaml").read_text())
    cfg["object"]["pose"]["rpy"] = [0.4, -0.7, 1.1]
    res = {}
    for up in ("world", "body"):
        cfg["object"]["u_param"] = up
        res[up] = GraspProblem.from_dict(cfg, CONFIGS).analyze().to_dict()
    w, b = res["world"], res["body"]
    assert w["compliance_asymmetry"] == pytest.approx(b["compliance_asymmetry"], rel=1e-9)
    assert b["compliance_asymmetry"] < 0.05
    np.testing.assert_allclose(w["compliance_eigen"]["values"], b["compliance_eigen"]["values"], rtol=1e-9,
                               atol=1e-12)
    np.testing.assert_allclose(w["stiffness_eigen"]["values"], b["stiffness_eigen"]["values"], rtol=1e-9)
    # the compliance itself stays in the parametrisation of u: they differ by J_o
    assert not np.allclose(w["compliance"], b["compliance"])


def test_unrotated_object_frame_is_unchanged():
    r = graspkit.load(CONFIGS / "allegro_tripod.yaml").analyze()
    C = np.array(r.to_dict()["compliance"])
    assert r.to_dict()["compliance_asymmetry"] == pytest.approx(np.linalg.norm(C - C.T) / np.linalg.norm(C), rel=1e-12)


def test_blockwise_stiffness_check_agrees_with_the_full_check():
    rng = np.random.default_rng(3)
    blocks = []
    for k in (3, 1, 4, 3, 2):
        M = rng.normal(size=(k, k))
        blocks.append(M @ M.T + 0.1 * np.eye(k))
    from scipy.linalg import block_diag

    K = block_diag(*blocks)
    assert [b.stop - b.start for b in diagonal_blocks(K)] == [3, 1, 4, 3, 2]
    check_stiffness("K", K)
    bad = K.copy()
    bad[5, 5] = -50.0                                      # one block indefinite
    with pytest.raises(StiffnessError, match="positive definite"):
        check_stiffness("K", bad)
    low = K.copy()
    low[12, 0] = 0.3                                       # a coupling below the blocks only: asymmetric
    with pytest.raises(StiffnessError, match="symmetric"):
        check_stiffness("K", low)
    both = K.copy()
    both[12, 0] = both[0, 12] = 0.01                       # a symmetric coupling: one block, still SPD
    assert len(diagonal_blocks(both)) == 1
    check_stiffness("K", both)
