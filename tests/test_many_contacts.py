"""The sparse path of the FGM's null space (issue #13: ``analyze`` cubic in the contacts) agrees
with the dense one it replaces for large grasps, and with the SVD.

``_null_space_from_inputs(..., "sparse")`` decides the rank of the equilibrated FGM from its
extreme singular values (Lanczos on the sparse Gram, Rayleigh quotients) and solves the basis with a
sparse LU; ``"dense"`` is the former path (``eigvalsh`` of the dense Gram, dense LU), the full SVD
the reference. Checked on every model of every bundled config, on Allegro grasps with many
jittered contacts (random seeds, the benchmark's configs), near the tolerance (the sparse path
defers to the dense one) and on an ill-conditioned FGM (both give up: the SVD decides). The whole
JSON report of ``graspkit analyze`` on a many-contact grasp is the same with either path.
"""

from __future__ import annotations

import importlib.util
import json
import re
import warnings
from pathlib import Path

import numpy as np
import pytest

from graspkit.core import solve
from graspkit.core.fgm import build_fgm
from graspkit.core.rank import NEAR_FACTOR, null_space
from graspkit.core.scaling import equilibration

from test_fast_paths import ROOT, SYSTEMS, ill_conditioned_precision_fgm
from test_report_golden import compare

REL = 1e-9


def _bench():
    spec = importlib.util.spec_from_file_location("bench_contacts", ROOT / "benchmarks" / "contacts.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _scaled(system) -> np.ndarray:
    dr, dc = equilibration(system)
    return system.A * dr[:, None] * dc[None, :]


def _same(found, ref_basis, ref_dec):
    """The sparse path's (Q, decision) spans ``ref_basis`` and repeats ``ref_dec`` to 1e-9."""
    Q, dec = found
    assert Q.shape == ref_basis.shape
    assert np.allclose(Q.T @ Q, np.eye(Q.shape[1]), atol=1e-12)
    assert np.abs(Q - ref_basis @ (ref_basis.T @ Q)).max() < REL       # same subspace
    assert (dec.rank, dec.size, dec.label, dec.sigma_dropped) == (ref_dec.rank, ref_dec.size, ref_dec.label,
                                                                  ref_dec.sigma_dropped)
    for k in ("threshold", "sigma_kept", "margin"):
        assert getattr(dec, k) == pytest.approx(getattr(ref_dec, k), rel=REL)
    assert dec.near == ref_dec.near


def _sparse_dense_svd_agree(system):
    """The sparse and dense paths of the solution space and the plain SVD null space of the
    equilibrated FGM give the same basis and decision; returns the equilibrated matrix and the sparse result."""
    As = _scaled(system)
    dense = solve._null_space_from_inputs(system, As, 1e-5, "dense")
    sparse = solve._null_space_from_inputs(system, As, 1e-5, "sparse")
    assert dense is not None and sparse is not None
    _same(sparse, *dense)
    X, ref = null_space(As, 1e-5, label=dense[1].label)
    _same(sparse, X, ref)
    return As, sparse


@pytest.mark.parametrize("lin,model", SYSTEMS)
def test_sparse_equals_dense_on_bundled_grasps(lin, model):
    _sparse_dense_svd_agree(build_fgm(lin, model))


@pytest.fixture(scope="module")
def many(tmp_path_factory):
    """Linearizations of Allegro grasps with many contacts: (n, seed) -> (config path, lin)."""
    import os

    from graspkit.api import load

    bench = _bench()
    folder = tmp_path_factory.mktemp("many")
    out = {}
    old = os.environ.get("GRASPKIT_MAX_CONTACTS")
    os.environ["GRASPKIT_MAX_CONTACTS"] = "1000"
    try:
        for n, seed in ((12, 3), (40, 1), (120, 2)):
            sub = folder / f"s{seed}"
            sub.mkdir()
            path = bench.write_config(n, sub, seed=seed)
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                out[n] = (path, load(path).linearization)
    finally:
        if old is None:
            os.environ.pop("GRASPKIT_MAX_CONTACTS")
        else:
            os.environ["GRASPKIT_MAX_CONTACTS"] = old
    return out


@pytest.mark.parametrize("n", [12, 40, 120])
@pytest.mark.parametrize("model", ["rigid", "elastic"])
def test_sparse_equals_dense_and_svd_on_many_contacts(many, n, model):
    system = build_fgm(many[n][1], model)
    As, sparse = _sparse_dense_svd_agree(system)
    if n == 120:                              # 9c > SPARSE_MIN_ROWS rows: the default takes the sparse path
        assert As.shape[0] >= solve.SPARSE_MIN_ROWS
        auto = solve._null_space_from_inputs(system, As, 1e-5)
        _same(auto, *sparse)


def test_near_tolerance_defers_to_the_dense_decision(many):
    """With rtol chosen so that the margin is 10 (< NEAR_FACTOR), the sparse path returns the
    dense path's result itself."""
    system = build_fgm(many[40][1], "elastic")
    As = _scaled(system)
    s = np.linalg.svd(As, compute_uv=False)
    rtol = s[-1] / s[0] / 10.0
    sparse = solve._null_space_from_inputs(system, As, rtol, "sparse")
    dense = solve._null_space_from_inputs(system, As, rtol, "dense")
    assert dense is not None and dense[1].margin < NEAR_FACTOR
    assert dense[1].margin == pytest.approx(10.0, rel=1e-6)
    assert np.array_equal(sparse[0], dense[0]) and sparse[1] == dense[1]


def test_ill_conditioned_fgm_takes_the_svd_path_from_the_sparse_path_too():
    system, As = ill_conditioned_precision_fgm()
    assert solve._null_space_from_inputs(system, As, 1e-5, "sparse") is None


def test_ill_conditioned_fgm_on_the_sparse_path_gets_the_svd_decision(monkeypatch):
    """solution_space with a sparse D_r A D_c (SPARSE_MIN_ROWS = 0) on the ill-conditioned FGM
    above: the SVD's decision, as on the dense path."""
    system, As = ill_conditioned_precision_fgm()
    _, ref = null_space(As, 1e-5)
    monkeypatch.setattr(solve, "SPARSE_MIN_ROWS", 0)
    dec = solve.solution_space(system).decision
    assert (dec.rank, dec.size) == (ref.rank, ref.size)
    assert dec.margin == pytest.approx(ref.margin, rel=1e-12)


def _analyze_json(path: Path, monkeypatch, min_rows: int) -> dict:
    from typer.testing import CliRunner

    from graspkit.cli import app

    monkeypatch.setenv("GRASPKIT_MAX_CONTACTS", "1000")
    monkeypatch.setattr(solve, "SPARSE_MIN_ROWS", min_rows)
    res = CliRunner().invoke(app, ["analyze", str(path), "--format", "json"])
    assert res.exit_code == 0, res.output
    return json.loads(res.stdout)


def _round_off_free(x):
    """Strings with the round-off singular values they quote (``dropped 2.1e-13``: zero singular
    values of a basis block, noise of the last bits) replaced by a placeholder."""
    if isinstance(x, dict):
        return {k: _round_off_free(v) for k, v in x.items()}
    if isinstance(x, list):
        return [_round_off_free(v) for v in x]
    if isinstance(x, str):
        return re.sub(r"dropped ([0-9.]+e-1[0-9]|0)\b", "dropped <round-off>", x)
    return x


def test_report_is_the_same_with_either_path(many, monkeypatch):
    path = many[120][0]
    dense = _analyze_json(path, monkeypatch, min_rows=10**9)
    sparse = _analyze_json(path, monkeypatch, min_rows=0)
    assert sparse["fgm"]["rank"]["rank"] == dense["fgm"]["rank"]["rank"]
    assert compare(_round_off_free(dense), _round_off_free(sparse)) == []
