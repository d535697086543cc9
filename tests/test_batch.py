"""Batch evaluation of candidate synergies (issue #8): fast path == full FGM path, I/O, --require, Dask.

The full path (build_fgm -> subspaces.decompose -> canonical_form per candidate) is the reference;
the fast path (graspkit.batch.fast.evaluate_fast) must give the same dims on every row and the same
margins and response norms to rounding. Margins above 1e6 are rounding noise in both paths (a
singular value that is exactly zero in exact arithmetic), so there both must only be large; below,
the relative tolerance is 1e-8 + 1e-11 * margin (a margin m is a singular value thr / m).
"""

import csv
import io
from pathlib import Path

import numpy as np
import pytest

import graspkit.batch.engine as batch_engine
from graspkit.batch.candidates import Candidates, align_candidates, load_candidates
from graspkit.batch.engine import close_client, dask_client, run_batch
from graspkit.batch.fast import DIM_COLUMNS, _decide, evaluate_fast, precompute
from graspkit.batch.reference import evaluate_full, evaluate_full_batch
from graspkit.batch.require import parse_require
from graspkit.cli import cli_batch
from graspkit.exceptions import ConfigError
from graspkit.core.rank import decide_rank
from paper_cases import (POWER_S, PRECISION_S, power_linearization, precision_linearization,
                         random_linearization)

ROOT = Path(__file__).resolve().parents[1]


def assert_agree(A, B):
    for c in DIM_COLUMNS + ("near",):
        bad = np.flatnonzero(A[c] != B[c])
        assert bad.size == 0, f"{c}: fast {A[c][bad[:5]]} vs full {B[c][bad[:5]]} at rows {bad[:5]}"
    small = (A["margin"] < 1e6) | (B["margin"] < 1e6)
    a, b = A["margin"][small], B["margin"][small]
    # a margin m means a singular value thr / m: its rounding error grows with m
    assert np.all(np.abs(a - b) <= (1e-8 + 1e-11 * b) * b), np.max(np.abs(a / b - 1))
    assert np.all(A["margin"][~small] >= 1e6) and np.all(B["margin"][~small] >= 1e6)
    for c in ("df_norm", "du_norm"):
        scale = max(float(np.max(np.abs(B[c]))), 1e-300)
        np.testing.assert_allclose(A[c], B[c], rtol=1e-8, atol=1e-10 * scale)


def structured(rng, N, nq, ns):
    """Random candidates, every 4th with zero rows (undriven joints), some with repeated columns."""
    S = rng.standard_normal((N, nq, ns))
    for i in range(0, N, 4):
        S[i][rng.random(nq) < 0.5] = 0.0
        if ns > 1 and i % 8 == 0:
            S[i][:, 1] = S[i][:, 0]
    return S


# ------------------------------------------------------------------------------------------------
# the rank decision helper
# ------------------------------------------------------------------------------------------------

def test_vectorised_decision_matches_decide_rank():
    rng = np.random.default_rng(0)
    s = np.sort(10.0 ** rng.uniform(-9, 1, size=(200, 4)), axis=1)[:, ::-1]
    s[:20, 2:] = 0.0
    s[20:30] = 0.0
    thr = 1e-5 * rng.uniform(0.1, 10, 200)
    thr[30:35] = 0.0
    rank, margin = _decide(s, thr)

    def reference(row, t):                  # the definition, one row at a time, by plain loops
        if t <= 0:
            return 0, np.inf
        r = sum(1 for x in row if x > t)
        m_keep = row[r - 1] / t if r else np.inf
        m_drop = t / row[r] if r < len(row) and row[r] > 0 else np.inf
        return r, min(m_keep, m_drop)

    for i in range(200):
        d = decide_rank(s[i], 1e-5, scale=thr[i] / 1e-5)
        r_ref, m_ref = reference(list(s[i]), thr[i])
        assert rank[i] == d.rank == r_ref
        for m in (margin[i], d.margin):
            assert m == pytest.approx(m_ref, rel=1e-12) or (np.isinf(m) and np.isinf(m_ref))


# ------------------------------------------------------------------------------------------------
# fast path == full path
# ------------------------------------------------------------------------------------------------

@pytest.mark.parametrize("shape", [dict(c=4, nq=4, ns=1, nw=3), dict(c=6, nq=5, ns=2, nw=3),
                                   dict(c=9, nq=7, ns=3, nw=6, planar=False), dict(c=12, nq=6, ns=2, nw=6, planar=False)])
def test_fast_matches_full_random_grasps(shape):
    rng = np.random.default_rng(sum(shape.values()) if all(isinstance(v, int) for v in shape.values()) else 7)
    lin = random_linearization(rng, **shape)
    S = structured(rng, 24, lin.nq, shape["ns"])
    S[1] = lin.S                                   # the grasp's own synergies (own Ks, Sigma)
    pre = precompute(lin, shape["ns"])
    assert_agree(evaluate_fast(pre, S), evaluate_full_batch(lin, S))


def test_fast_matches_full_with_given_stiffness():
    rng = np.random.default_rng(3)
    lin = random_linearization(rng, c=6, nq=5, ns=2, nw=3)
    Ks = np.array([[3.0, 0.5], [0.5, 2.0]])
    Sigma = np.array([[0.2, 0.0], [0.1, -0.3]])
    S = structured(rng, 12, 5, 2)
    pre = precompute(lin, 2, Ks=Ks, Sigma=Sigma)
    assert_agree(evaluate_fast(pre, S), evaluate_full_batch(lin, S, Ks=Ks, Sigma=Sigma))


@pytest.mark.parametrize("case", ["precision", "power"])
@pytest.mark.parametrize("ns", [1, 2])
def test_fast_matches_full_paper_grasps(case, ns):
    lin = precision_linearization(S="paper") if case == "precision" else power_linearization(S="paper")
    rng = np.random.default_rng(ns)
    S = structured(rng, 30, lin.nq, ns)
    Ks = lin.Ks if ns == 1 else None
    assert_agree(evaluate_fast(precompute(lin, ns, Ks=Ks), S), evaluate_full_batch(lin, S, Ks=Ks))


def test_paper_synergies_reference_numbers():
    """docs/paper_numbers.md: precision + S(74): pure squeeze 1, external 3, external structural 2;
    power + S(83): pure squeeze 1 (and 3 external)."""
    prec, powr = precision_linearization(S="paper"), power_linearization(S="paper")
    for lin, S in ((prec, PRECISION_S), (powr, POWER_S)):
        fast = {k: v[0] for k, v in evaluate_fast(precompute(lin, 1), S[None]).items()}
        full = evaluate_full(lin, S)
        for row in (fast, full):
            assert row["pure_squeeze"] == 1 and row["external"] == 3 and row["rank_S"] == 1
            assert row["kinematic"] == 0 and row["spurious_squeeze"] == 0 and row["internal_forces"] == 1
        assert fast["margin"] == pytest.approx(full["margin"], rel=1e-8)
    assert evaluate_full(prec, PRECISION_S)["external_structural"] == 2
    assert evaluate_fast(precompute(prec, 1), PRECISION_S[None])["external_structural"][0] == 2
    # δσ_r = 1 gives δf = 0.9039 [1, 0, -1, 0] (docs/paper_numbers.md): |R_f|_F = 0.9039 sqrt(2)
    assert evaluate_fast(precompute(prec, 1), PRECISION_S[None])["df_norm"][0] == pytest.approx(0.9039 * 2 ** 0.5, abs=2e-4)
    assert evaluate_fast(precompute(powr, 1), POWER_S[None])["df_norm"][0] == pytest.approx(0.5043 * 8 ** 0.5, abs=5e-4)


@pytest.fixture(scope="module")
def allegro():
    from graspkit.api import load
    path = ROOT / "configs" / "allegro_tripod.yaml"
    return load(path).linearization


def test_fast_matches_full_allegro_tripod(allegro):
    rng = np.random.default_rng(8)
    S = structured(rng, 12, allegro.nq, 2)
    S[0] = allegro.S
    ring = [allegro.joint_names.index(j) for j in ("joint_8.0", "joint_9.0", "joint_10.0", "joint_11.0")]
    S[1] = 0.0
    S[1][ring] = rng.standard_normal((4, 2))       # the ring finger touches nothing: redundant motion
    pre = precompute(allegro, 2)
    A, B = evaluate_fast(pre, S), evaluate_full_batch(allegro, S)
    assert_agree(A, B)
    assert A["redundant"][1] == 2 and A["internal_forces"][1] == 0 and A["df_norm"][1] < 1e-12


# ------------------------------------------------------------------------------------------------
# --require
# ------------------------------------------------------------------------------------------------

def test_require_evaluates_on_columns():
    cols = {"pure_squeeze": np.array([0, 1, 2, 1]), "kinematic": np.array([0, 0, 1, 0]),
            "margin": np.array([5.0, 1e3, 1e4, 50.0]), "near": np.array([True, False, False, True])}
    assert parse_require("pure_squeeze>=1 and kinematic==0")(cols).tolist() == [False, True, False, True]
    assert parse_require("not near or 1 < pure_squeeze <= 2")(cols).tolist() == [False, True, True, False]
    assert parse_require("(margin > 100) and -1 < kinematic")(cols).tolist() == [False, True, True, False]
    assert parse_require(None) is None and parse_require("  ") is None


@pytest.mark.parametrize("expr", ["__import__('os').system('true')", "pure_squeeze.real > 0", "pure_squeeze + 1 > 2",
                                  "open('x')", "pure_squeeze in [1]", "pure_squeez >= 1", "grasp == 'a'",
                                  "[x for x in ()]", "lambda: 1", "pure_squeeze >= ", "True"])
def test_require_rejects_everything_else(expr):
    with pytest.raises(ConfigError):
        parse_require(expr)


# ------------------------------------------------------------------------------------------------
# candidate files
# ------------------------------------------------------------------------------------------------

JOINTS = ("q1", "q2", "q3", "q4")


def test_candidate_formats_and_reordering(tmp_path):
    rng = np.random.default_rng(1)
    S = rng.standard_normal((3, 4, 2))
    perm = [2, 0, 3, 1]                                      # file order of the joints
    np.save(tmp_path / "c.npy", S)
    np.savez(tmp_path / "c.npz", S=S[:, perm], joint_names=np.array([JOINTS[i] for i in perm]),
             names=np.array(["a", "b", "c"]))
    lines = ["candidate," + ",".join(JOINTS[i] for i in perm)]
    for n in range(3):
        for k in range(2):
            lines.append(f"cand{n}," + ",".join(repr(float(S[n, i, k])) for i in perm))
    (tmp_path / "c.csv").write_text("\n".join(lines) + "\n")
    (tmp_path / "c.yaml").write_text(
        "joint_names: [" + ", ".join(JOINTS[i] for i in perm) + "]\nKs: 4.0\ncandidates:\n" +
        "".join(f"  - name: y{n}\n    S: {S[n][perm].tolist()}\n" for n in range(3)))
    for f in ("c.npy", "c.npz", "c.csv", "c.yaml"):
        c = load_candidates(tmp_path / f)
        np.testing.assert_array_equal(align_candidates(c, JOINTS), S)
    assert load_candidates(tmp_path / "c.npz").names == ("a", "b", "c")
    assert load_candidates(tmp_path / "c.csv").names == ("cand0", "cand1", "cand2")
    assert float(load_candidates(tmp_path / "c.yaml").Ks) == 4.0
    (tmp_path / "one.csv").write_text("q1,q2,q3,q4\n1,0,0,0\n0,1,0,0\n")
    assert load_candidates(tmp_path / "one.csv").S.shape == (2, 4, 1)


def test_candidate_joint_errors(tmp_path):
    np.savez(tmp_path / "bad.npz", S=np.zeros((2, 4, 1)), joint_names=np.array(["q1", "q2", "q3", "qX"]))
    with pytest.raises(ConfigError, match="unknown joint 'qX'"):
        align_candidates(load_candidates(tmp_path / "bad.npz"), JOINTS)
    with pytest.raises(ConfigError, match="no rows for joint"):
        align_candidates(load_candidates(tmp_path / "bad.npz"), ("q1", "q2", "q3", "qX", "q5"))
    np.save(tmp_path / "short.npy", np.zeros((2, 3, 1)))
    with pytest.raises(ConfigError, match="3 rows but grasp"):
        align_candidates(load_candidates(tmp_path / "short.npy"), JOINTS)
    with pytest.raises(ConfigError, match="not found"):
        load_candidates(tmp_path / "missing.npy")
    (tmp_path / "x.json").write_text("{}")
    with pytest.raises(ConfigError, match="unknown synergy file type"):
        load_candidates(tmp_path / "x.json")


# ------------------------------------------------------------------------------------------------
# engine: chunks, output, interruption, Dask
# ------------------------------------------------------------------------------------------------

def _grasps():
    return {"precision": precision_linearization(S="paper"), "precision_b": precision_linearization(S="paper")}


def test_run_batch_writes_csv_in_chunks(tmp_path):
    rng = np.random.default_rng(5)
    S = rng.standard_normal((57, 4, 1))
    S[3] = PRECISION_S
    out = tmp_path / "r.csv"
    res = run_batch(_grasps(), Candidates(S), out=out, require="pure_squeeze>=1 and kinematic==0", chunk=10)
    lines = out.read_text().splitlines()
    header = lines[0].split(",")
    for c in ("candidate", "grasp", "rank_S", "internal_forces", "pure_squeeze", "kinematic", "spurious_squeeze",
              "redundant", "external_structural", "margin", "df_norm", "du_norm", "pass"):
        assert c in header
    assert len(lines) == 1 + 2 * 57 and res.n_rows == 114
    rows = [dict(zip(header, ln.split(","))) for ln in lines[1:]]
    assert [r["candidate"] for r in rows[:4]] == ["0", "0", "1", "1"]            # candidate-major
    assert rows[6]["pass"] == "true" and rows[6]["pure_squeeze"] == "1"          # candidate 3 = S(74)
    ref = evaluate_fast(precompute(precision_linearization(S="paper"), 1), S)
    np.testing.assert_array_equal(res.columns["pure_squeeze"][::2], ref["pure_squeeze"])
    assert [float(r["margin"]) for r in rows[::2]] == ref["margin"].tolist()    # repr round trip


@pytest.mark.parametrize("threads", [1, 2])
def test_interrupted_run_keeps_finished_chunks(tmp_path, monkeypatch, threads):
    calls = {"n": 0}
    real = evaluate_fast

    def flaky(pre, S):
        calls["n"] += 1
        if calls["n"] == 5:                            # serial: third chunk, first grasp
            raise KeyboardInterrupt
        return real(pre, S)

    monkeypatch.setattr(batch_engine, "evaluate_fast", flaky)
    out = tmp_path / "r.csv"
    with pytest.raises(KeyboardInterrupt):
        run_batch(_grasps(), Candidates(np.random.default_rng(0).standard_normal((50, 4, 1))), out=out, chunk=10,
                  threads=threads)
    lines = out.read_text().splitlines() if out.exists() else []
    rows = max(0, len(lines) - 1)                         # header, written with the first chunk
    if threads == 1:
        assert rows == 2 * 20                             # the two finished chunks, both grasps
    else:                                                 # threads finish chunks out of order: the
        assert rows % 20 == 0 and 0 <= rows < 2 * 50      # file keeps a prefix of whole chunks


def test_parquet_needs_pyarrow(tmp_path):
    try:
        import pyarrow  # noqa: F401
        pytest.skip("pyarrow installed")
    except ImportError:
        pass
    with pytest.raises(ConfigError, match="pyarrow"):
        run_batch(_grasps(), Candidates(np.ones((2, 4, 1))), out=tmp_path / "r.parquet")


def test_worker_processes_same_table(tmp_path):
    """run_batch(processes=2): chunks evaluated in worker processes (forked on Linux) give the same
    table and the same CSV bytes as one thread, with a requirement, two grasps and mixed numbers of
    synergies (candidates grouped by n_sigma within a chunk)."""
    rng = np.random.default_rng(12)
    mats = [rng.standard_normal((4, 1 + k % 2)) for k in range(95)]
    mats[7] = PRECISION_S
    kw = dict(require="internal_forces >= 1 and kinematic == 0", chunk=20)
    one = run_batch(_grasps(), Candidates(tuple(mats)), out=tmp_path / "a.csv", threads=1, **kw)
    many = run_batch(_grasps(), Candidates(tuple(mats)), out=tmp_path / "b.csv", processes=2, **kw)
    assert many.engine == one.engine == "local" and many.n_rows == one.n_rows == 2 * 95
    for c in one.columns:
        np.testing.assert_array_equal(one.columns[c], many.columns[c])
    assert (tmp_path / "a.csv").read_text() == (tmp_path / "b.csv").read_text()
    assert one.columns["pass"].any() and not one.columns["pass"].all()       # the requirement decides


def test_worker_process_error_reaches_the_caller(monkeypatch):
    """An error in a worker process is raised by run_batch (the pool is shut down)."""
    def broken(pre, S):
        raise FloatingPointError("broken chunk")

    monkeypatch.setattr(batch_engine, "evaluate_fast", broken)     # inherited by the forked workers
    if batch_engine.os.name != "posix":
        pytest.skip("the patch reaches forked workers only")
    with pytest.raises(FloatingPointError, match="broken chunk"):
        run_batch(_grasps(), Candidates(np.ones((60, 4, 1))), chunk=10, processes=2)


def test_cli_processes_option(tmp_path):
    from typer.testing import CliRunner
    from graspkit.cli import app

    S = np.random.default_rng(2).standard_normal((30, 16, 2))
    np.save(tmp_path / "c.npy", S)
    cfg = str(ROOT / "configs" / "allegro_tripod.yaml")
    runs = {}
    for extra in ([], ["--processes", "2"]):
        out = tmp_path / f"r{len(extra)}.csv"
        res = CliRunner().invoke(app, ["batch", cfg, "--synergies", str(tmp_path / "c.npy"), "--out", str(out), *extra])
        assert res.exit_code == 0, res.output
        runs[len(extra)] = out.read_text()
    assert runs[0] == runs[2] and len(runs[0].splitlines()) == 31
    for bad, msg in ((["--processes", "0"], "--processes: must be at least 1, got 0"),
                     (["--processes", "2", "--workers", "2"], "--processes: is for the local engine")):
        res = CliRunner().invoke(app, ["batch", cfg, "--synergies", str(tmp_path / "c.npy"), *bad])
        assert res.exit_code == 2 and msg in res.output


def test_dask_local_cluster_same_table(tmp_path):
    pytest.importorskip("distributed")
    rng = np.random.default_rng(9)
    S = rng.standard_normal((230, 4, 2))
    kw = dict(require="internal_forces >= 1", chunk=40)
    local = run_batch(_grasps(), Candidates(S), out=tmp_path / "a.csv", **kw)
    client = dask_client(workers=2)
    try:
        remote = run_batch(_grasps(), Candidates(S), out=tmp_path / "b.csv", client=client, **kw)
    finally:
        close_client(client)
    assert remote.engine == "dask"
    for c in local.columns:
        np.testing.assert_array_equal(local.columns[c], remote.columns[c])
    assert (tmp_path / "a.csv").read_text() == (tmp_path / "b.csv").read_text()


def test_cli_batch_end_to_end(tmp_path):
    from rich.console import Console
    cfg = ROOT / "configs" / "paper_precision_synergy.yaml"
    from graspkit.api import load
    joints = load(cfg).linearization.joint_names
    S = np.stack([PRECISION_S, -PRECISION_S, np.array([[1.0], [0], [0], [0]])])
    np.savez(tmp_path / "s.npz", S=S[:, ::-1], joint_names=np.array(joints[::-1]))
    buf = io.StringIO()
    rc = cli_batch([str(cfg)], str(tmp_path / "s.npz"), out=str(tmp_path / "o.csv"),
                         require="pure_squeeze>=1 and kinematic==0", workers=None, scheduler=None,
                         console=Console(file=buf, width=200))
    assert rc == 0
    with open(tmp_path / "o.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))              # the grasp name holds a comma: quoted
    assert [r["pass"] for r in rows] == ["true", "true", "false"]
    assert rows[0]["pure_squeeze"] == "1" and rows[0]["external_structural"] == "2"
    assert "graspkit batch" in buf.getvalue()
    with pytest.raises(ConfigError):
        cli_batch([str(cfg)], str(tmp_path / "s.npz"), require="import os")


def test_csv_with_joint_names_in_the_first_column(tmp_path):
    """README / --help: a .csv holds one matrix with the joint names in the first column (header optional)."""
    (tmp_path / "a.csv").write_text("joint,s1,s2\nq3,1,0\nq1,0,1\nq2,2,0\nq4,0,3\n")
    (tmp_path / "b.csv").write_text("q3,1,0\nq1,0,1\nq2,2,0\nq4,0,3\n")
    for f in ("a.csv", "b.csv"):
        c = load_candidates(tmp_path / f)
        assert c.S.shape == (1, 4, 2) and c.joint_names == ("q3", "q1", "q2", "q4")
        S = align_candidates(c, ["q1", "q2", "q3", "q4"])
        np.testing.assert_array_equal(S[0], [[0, 1], [2, 0], [1, 0], [0, 3]])
    (tmp_path / "c.csv").write_text("q1,1\nq2,x\n")
    with pytest.raises(ConfigError, match="row 'q2'"):
        load_candidates(tmp_path / "c.csv")
    (tmp_path / "e.yaml").write_text("")
    with pytest.raises(ConfigError, match="'candidates' list"):
        load_candidates(tmp_path / "e.yaml")


def test_cli_batch_console_fits_80_columns(tmp_path):
    from rich.console import Console
    cfgs = [str(ROOT / "configs" / f"paper_power{s}.yaml") for s in ("", "_synergy")]
    np.save(tmp_path / "s.npy", np.random.default_rng(1).standard_normal((3, 8, 1)))
    buf = io.StringIO()
    assert cli_batch(cfgs, str(tmp_path / "s.npy"), require="pure_squeeze>=1",
                           console=Console(file=buf, width=80)) == 0
    text = buf.getvalue()
    assert "…" not in text and "g1 = Paper §9.2 power grasp (elastic joints)" in text
    rows = [ln.split() for ln in text.splitlines() if ln.split()[:2] in (["0", "g1"], ["0", "g2"])]
    assert len(rows) == 2 and all(r[-1] == "no" for r in rows)      # whole rows, one line each
