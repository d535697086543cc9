"""--out / --html safety against real devices, links, inputs and concurrent batch runs (issue #13)."""

from __future__ import annotations

import os
import socket
import stat
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from .harness import CONFIGS, ROOT, assert_no_process, assert_one_line, digest, env_with, model_copy, run

PREC = CONFIGS / "paper_precision_synergy.yaml"


def _is_chr(p) -> bool:
    return stat.S_ISCHR(os.stat(p).st_mode)


# --- devices and standard output -----------------------------------------------------------------
@pytest.mark.parametrize("cmd", [["analyze", PREC, "-f", "json"], ["schema"], ["symbolic", "--model", "rigid"],
                                 ["respond", PREC, "--set", "sigma_r=1"]])
def test_dev_null_stays_a_device(cmd):
    res = run([*cmd, "--out", "/dev/null"])
    assert res.rc == 0, res.err
    assert _is_chr("/dev/null")


@pytest.mark.parametrize("cmd", [["analyze", PREC], ["schema"], ["respond", PREC, "--set", "sigma_r=1"]])
def test_dev_full_is_one_line(cmd):
    assert_one_line(run([*cmd, "--out", "/dev/full"]), "/dev/full", "--out", "No space left")
    assert _is_chr("/dev/full")


@pytest.mark.parametrize("target", ["-", "/dev/stdout"])
def test_out_to_stdout(target):
    res = run(["analyze", PREC, "-f", "json", "--out", target])
    assert res.rc == 0, res.err
    import json
    assert json.loads(res.out)["fgm"]["nullity"] > 0
    assert "wrote" not in res.err


def test_html_to_dev_null_starts_no_server():
    res = run(["view", PREC, "--html", "/dev/null"])       # the harness asserts no process is left
    assert res.rc == 0, res.err
    assert _is_chr("/dev/null")


def test_fifo_is_written_in_place(tmp_path):
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    got = []
    t = threading.Thread(target=lambda: got.append(open(fifo, "rb").read()))
    t.start()
    res = run(["schema", "--out", fifo])
    t.join(30)
    assert res.rc == 0, res.err
    assert stat.S_ISFIFO(os.stat(fifo).st_mode) and b'"$schema"' in got[0]


def test_fifo_without_reader_is_one_line_not_a_hang(tmp_path):
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    assert_one_line(run(["schema", "--out", fifo], timeout=60), "pipe", "--out", "no process is reading")
    assert stat.S_ISFIFO(os.stat(fifo).st_mode)


@pytest.mark.parametrize("target", ["/proc/version", "/proc/self/status", "/sys/kernel/notes"])
def test_unwritable_system_files(target):
    if not os.path.exists(target):
        pytest.skip(f"{target} does not exist here")
    before = open(target, "rb").read() if target != "/proc/self/status" else None
    assert_one_line(run(["schema", "--out", target]), target, "--out")
    if before is not None:
        assert open(target, "rb").read() == before


def test_socket_is_refused(tmp_path):
    path = tmp_path / "sock"
    s = socket.socket(socket.AF_UNIX)
    s.bind(str(path))
    try:
        assert_one_line(run(["schema", "--out", path]), "sock", "--out", "not a regular file")
    finally:
        s.close()


# --- inputs may not be overwritten -------------------------------------------------------------------
@pytest.mark.parametrize("how", ["same", "symlink", "hardlink", "relative"])
def test_out_is_the_config(tmp_path, how):
    cfg = model_copy(tmp_path)
    target = {"same": cfg, "symlink": tmp_path / "link.yaml", "hardlink": tmp_path / "hard.yaml",
              "relative": Path("..") / tmp_path.name / "grasp.yaml"}[how]
    if how == "symlink":
        target.symlink_to(cfg)
    if how == "hardlink":
        os.link(cfg, target)
    before = digest([tmp_path])
    assert_one_line(run(["analyze", cfg, "--out", target], cwd=tmp_path), "--out", "input config")
    assert digest([tmp_path]) == before


@pytest.mark.parametrize("which,what", [("model/hand.urdf", "URDF"), ("model/palm.stl", "mesh"),
                                        ("S.csv", "synergy file")])
def test_out_is_a_file_the_run_reads(tmp_path, which, what):
    cfg = model_copy(tmp_path, synergy_file=True)
    before = digest([tmp_path])
    assert_one_line(run(["analyze", cfg, "--out", tmp_path / which]), which.split("/")[-1], "--out", what)
    assert_one_line(run(["view", cfg, "--html", tmp_path / which]), "--html", what)
    assert digest([tmp_path]) == before


@pytest.mark.parametrize("target,problem", [(".", "is a directory"), ("missing/r.txt", "does not exist"),
                                            ("/dev/null/r.txt", "Not a directory")])
def test_bad_out_targets(tmp_path, target, problem):
    assert_one_line(run(["analyze", PREC, "--out", target], cwd=tmp_path), "--out", problem)


# --- regular files: atomic, mode kept, links kept ---------------------------------------------------
def test_existing_mode_is_kept(tmp_path):
    out = tmp_path / "r.md"
    out.write_text("old")
    os.chmod(out, 0o640)
    assert run(["analyze", PREC, "-f", "markdown", "--out", out]).rc == 0
    assert stat.S_IMODE(os.stat(out).st_mode) == 0o640 and out.read_text().startswith("## graspkit")


def test_new_file_gets_the_umask_mode(tmp_path):
    out = tmp_path / "new.json"
    assert run(["schema", "--out", out]).rc == 0
    assert stat.S_IMODE(os.stat(out).st_mode) == 0o666 & ~0o022


def test_symlink_target_is_replaced_and_the_link_kept(tmp_path):
    real = tmp_path / "real.json"
    real.write_text("old")
    link = tmp_path / "link.json"
    link.symlink_to(real)
    assert run(["schema", "--out", link]).rc == 0
    assert link.is_symlink() and os.readlink(link) == str(real) and '"$schema"' in real.read_text()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["link.json", "real.json"]       # no temp left


def test_temp_name_symlink_is_never_followed(tmp_path, monkeypatch):
    """A symlink planted at the temp file's name (the old predictable .NAME.tmpPID, or any name
    tempfile picks) is not written through: tempfile opens with O_EXCL | O_NOFOLLOW."""
    import tempfile

    from graspkit.io.output import write_text

    victim = tmp_path / "victim.txt"
    victim.write_text("precious")
    names = iter(["planted", "fresh"])
    monkeypatch.setattr(tempfile, "_get_candidate_names", lambda: names)
    (tmp_path / ".out.txt.planted.tmp").symlink_to(victim)
    (tmp_path / f".out.txt.tmp{os.getpid()}").symlink_to(victim)
    write_text(tmp_path / "out.txt", "new\n")
    assert victim.read_text() == "precious" and (tmp_path / "out.txt").read_text() == "new\n"
    assert (tmp_path / ".out.txt.planted.tmp").is_symlink()


def test_failed_rename_leaves_target_and_no_temp(tmp_path, monkeypatch):
    from graspkit.exceptions import OutputError
    from graspkit.io.output import write_text

    out = tmp_path / "out.txt"
    out.write_text("old")

    def boom(*a):
        raise OSError(28, "No space left on device")
    monkeypatch.setattr(os, "replace", boom)
    with pytest.raises(OutputError, match="No space left"):
        write_text(out, "new")
    assert out.read_text() == "old" and [p.name for p in tmp_path.iterdir()] == ["out.txt"]


# --- batch ------------------------------------------------------------------------------------------
def _candidates(path: Path, n: int, ns: int = 1) -> Path:
    rng = np.random.default_rng(0)
    np.save(path, rng.normal(size=(n, 4, ns)))
    return path


def test_batch_checks_everything_before_truncating(tmp_path):
    out = tmp_path / "results.csv"
    out.write_text("precious,table\n")
    bad = tmp_path / "bad.npy"
    np.save(bad, np.zeros((3, 5, 1)))            # 5 rows for a 4-joint hand: fails after loading
    nan = tmp_path / "nan.yaml"
    nan.write_text("candidates: [[[.nan], [1], [2], [3]]]\n")
    ok = _candidates(tmp_path / "ok.npy", 2)
    before = digest([tmp_path])
    assert_one_line(run(["batch", PREC, "--synergies", bad, "--out", out]), "bad.npy", "rows")
    assert_one_line(run(["batch", PREC, "--synergies", nan, "--out", out]), "nan.yaml", "not finite")
    assert_one_line(run(["batch", PREC, tmp_path / "missing.yaml", "--synergies", ok, "--out", out]), "missing.yaml")
    assert_one_line(run(["batch", PREC, "--synergies", ok, "--out", out, "--require", "nonsense >= 1"]),
                    "--require", "unknown column")
    assert digest([tmp_path]) == before and out.read_text() == "precious,table\n"


@pytest.mark.parametrize("which", ["candidates", "config"])
def test_batch_out_is_an_input(tmp_path, which):
    cands = _candidates(tmp_path / "c.npy", 2)
    cfg = model_copy(tmp_path)
    target = cands if which == "candidates" else cfg
    before = digest([tmp_path])
    assert_one_line(run(["batch", cfg, "--synergies", cands, "--out", target]), "--out")
    assert digest([tmp_path]) == before


def test_batch_to_dev_null_and_stdout(tmp_path):
    cands = _candidates(tmp_path / "c.npy", 3)
    assert run(["batch", PREC, "--synergies", cands, "--out", "/dev/null"]).rc == 0 and _is_chr("/dev/null")
    res = run(["batch", PREC, "--synergies", cands, "--out", "-"])
    assert res.rc == 0, res.err
    lines = res.out.splitlines()
    assert lines[0].startswith("candidate,") and len(lines) == 4       # only the table on stdout
    assert "rows in" in res.err


def test_second_batch_on_a_locked_output_is_refused(tmp_path):
    """Deterministic: this process holds the lock, the run must refuse and leave the file alone."""
    from graspkit.io.output import LockedOutput

    out = tmp_path / "r.csv"
    out.write_text("first run's rows\n")
    cands = _candidates(tmp_path / "c.npy", 3)
    with LockedOutput(out):
        assert_one_line(run(["batch", PREC, "--synergies", cands, "--out", out]), "r.csv", "--out", "locked")
    assert out.read_text() == "first run's rows\n"


def test_two_concurrent_batch_runs(tmp_path):
    """Two real runs on one --out: the second is refused while the first writes; the first's table
    is complete (no interleaved or lost rows)."""
    n = 120_000
    cands = _candidates(tmp_path / "big.npy", n)
    out = tmp_path / "r.csv"
    env = env_with(GRASPKIT_TEST_MARK="concurrent-" + tmp_path.name)
    first = subprocess.Popen([sys.executable, "-m", "graspkit", "batch", str(PREC), "--synergies", str(cands),
                              "--out", str(out)], env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        t0 = time.monotonic()
        while (not out.exists() or out.stat().st_size == 0) and first.poll() is None and time.monotonic() - t0 < 300:
            time.sleep(0.05)
        assert first.poll() is None, "the first run ended before the second could start; make n larger"
        second = run(["batch", PREC, "--synergies", cands, "--out", out])
        assert_one_line(second, "r.csv", "locked")
        _, err = first.communicate(timeout=600)
        assert first.returncode == 0, err
    finally:
        if first.poll() is None:
            first.kill()
            first.wait()
    rows = out.read_text().splitlines()
    assert len(rows) == n + 1 and rows[0].startswith("candidate,")
    assert [int(r.split(",", 1)[0]) for r in rows[1:]] == list(range(n))
    assert_no_process("concurrent-" + tmp_path.name)
