"""Issue #9: ``graspkit batch configs/human_syngrasp_example.yaml --synergies <first k Santello columns,
k = 1..15>`` reproduces SynGrasp's sweep: internal forces nh = min(k, 9), and kinematic + redundant
= SynGrasp's nrb = [0]*9 + [1..6]. The candidates have different n_sigma in one file (grouped by
n_sigma inside graspkit.batch.fast); each gets the config's per-synergy stiffness K_sigma = 0.001 I_k."""

import csv
from pathlib import Path

import numpy as np
import pytest

from graspkit.batch.candidates import align_candidates, load_candidates
from graspkit.batch.fast import DIM_COLUMNS, _synergy_params
from graspkit.batch.reference import evaluate_full
from graspkit.cli import cli_batch
from graspkit.exceptions import ConfigError

ROOT = Path(__file__).resolve().parents[1]
MODEL = ROOT / "graspkit" / "models" / "human_paradigmatic"
CONFIG = ROOT / "configs" / "human_syngrasp_example.yaml"
KS = range(1, 16)
NH = [min(k, 9) for k in KS]
NRB = [0] * 9 + [1, 2, 3, 4, 5, 6]


def santello():
    S = np.loadtxt(MODEL / "santello_synergies.csv", delimiter=",")
    joints = [ln.strip() for ln in (MODEL / "joint_order.txt").read_text().splitlines() if ln.strip()]
    assert S.shape[0] == len(joints)
    return S, joints


def write_yaml(path: Path, reverse_joints: bool = False) -> Path:
    """Candidates file: joint_names + one matrix (rows = joints) per candidate, widths 1..15."""
    S, joints = santello()
    order = list(range(len(joints)))[::-1] if reverse_joints else list(range(len(joints)))
    lines = ["joint_names: [" + ", ".join(joints[i] for i in order) + "]", "candidates:"]
    for k in KS:
        lines.append(f"  - name: k{k}")
        lines.append("    S: " + repr([[float(x) for x in S[i, :k]] for i in order]))
    path.write_text("\n".join(lines) + "\n")
    return path


def write_npz(path: Path) -> Path:
    S, joints = santello()
    np.savez(path, joint_names=np.array(joints), **{f"s{k}": S[:, :k] for k in KS})
    return path


def read_rows(path: Path) -> list[dict]:
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def check_sweep(rows):
    assert [int(r["candidate"]) for r in rows] == list(range(15))
    assert [int(r["rank_S"]) for r in rows] == list(KS)
    assert [int(r["internal_forces"]) for r in rows] == NH
    assert [int(r["pure_squeeze"]) + int(r["spurious_squeeze"]) for r in rows] == NH
    assert [int(r["kinematic"]) + int(r["redundant"]) for r in rows] == NRB


@pytest.fixture(scope="module")
def problem():
    from graspkit.api import load
    return load(CONFIG)


def test_mixed_width_files_group_by_nsigma(tmp_path):
    y = load_candidates(write_yaml(tmp_path / "c.yaml", reverse_joints=True))
    z = load_candidates(write_npz(tmp_path / "c.npz"))
    assert y.mixed and z.mixed and y.n == z.n == 15 and y.names[0] == "k1"
    assert list(z.by_width()) == list(KS)
    S, joints = santello()
    for k, (idx, stack) in z.by_width().items():
        assert idx.tolist() == [k - 1] and stack.shape == (1, 20, k)
    for a, b in zip(align_candidates(y, joints), align_candidates(z, joints)):
        np.testing.assert_array_equal(a, b)
    (tmp_path / "bad.yaml").write_text("candidates:\n  - [[1, 0], [0, 1]]\n  - [[1], [0], [0]]\n")
    with pytest.raises(ConfigError, match="joint rows"):
        load_candidates(tmp_path / "bad.yaml")


def test_stiffness_per_synergy_for_any_width(problem):
    lin = problem.linearization
    for k in (1, 4, 7):
        Ks, Sigma = _synergy_params(lin, k)
        np.testing.assert_array_equal(Ks, 1e-3 * np.eye(k))
        np.testing.assert_array_equal(Sigma, np.zeros((k, k)))


def test_syngrasp_sweep_via_cli(problem, tmp_path):
    from typer.testing import CliRunner
    from graspkit.cli import app

    out = tmp_path / "sweep.csv"
    res = CliRunner().invoke(app, ["batch", str(CONFIG), "--synergies", str(write_yaml(tmp_path / "c.yaml", True)),
                                   "--out", str(out)])
    assert res.exit_code == 0, res.output
    rows = read_rows(out)
    check_sweep(rows)
    assert [r["name"] for r in rows] == [f"k{k}" for k in KS]


def test_syngrasp_sweep_npz_and_full_path(problem, tmp_path):
    from io import StringIO
    from rich.console import Console

    out = tmp_path / "sweep.csv"
    rc = cli_batch([str(CONFIG)], str(write_npz(tmp_path / "c.npz")), out=str(out),
                         console=Console(file=StringIO(), width=200), progress=False)
    assert rc == 0
    rows = read_rows(out)
    check_sweep(rows)
    # the fast path agrees with the full FGM path (build_fgm + subspaces.decompose), K_sigma = 0.001 I_k
    S, _ = santello()
    lin = problem.linearization
    for k in (1, 9, 10, 15):
        full = evaluate_full(lin, S[:, :k])
        for c in DIM_COLUMNS:
            assert int(rows[k - 1][c]) == full[c], (k, c)
        assert float(rows[k - 1]["margin"]) == pytest.approx(full["margin"], rel=1e-6) or full["margin"] > 1e6
