"""Running ``graspkit`` on hostile inputs: in a subprocess with bounded memory, checking that the
inputs are byte-identical afterwards and that no process is left behind (every :func:`run`).

:func:`run` starts ``python -m graspkit ARGS`` with ``RLIMIT_AS`` (2 GB by default) and a unique
marker in its environment; afterwards every process carrying the marker (a MeshCat server it
started, for instance) must be gone. :func:`assert_one_line` checks the error contract: exit status 2,
exactly one line on stderr, no traceback, the file and the field named, no control characters.
"""

from __future__ import annotations

import hashlib
import os
import resource
import subprocess
import sys
import time
import uuid
from dataclasses import dataclass
from pathlib import Path

import psutil

ROOT = Path(__file__).resolve().parents[2]
CONFIGS = ROOT / "configs"
MEMORY_LIMIT = 2 * 1024 ** 3


@dataclass
class Result:
    rc: int
    out: str
    err: str
    marker: str

    @property
    def lines(self) -> list[str]:
        return [ln for ln in self.err.splitlines() if ln.strip()]


def _limit_memory(limit: int):
    def pre():
        resource.setrlimit(resource.RLIMIT_AS, (limit, limit))
    return pre


def env_with(**extra) -> dict:
    env = dict(os.environ)
    env["PYTHONPATH"] = str(ROOT) + os.pathsep + env.get("PYTHONPATH", "")
    env.setdefault("OPENBLAS_NUM_THREADS", "1")
    env.setdefault("OMP_NUM_THREADS", "1")
    env.update({k: str(v) for k, v in extra.items()})
    return env


def marked(marker: str) -> list[psutil.Process]:
    """Live processes whose environment carries ``marker``."""
    found = []
    for p in psutil.process_iter():
        try:
            if p.environ().get("GRASPKIT_TEST_MARK") == marker and p.status() != psutil.STATUS_ZOMBIE:
                found.append(p)
        except (psutil.NoSuchProcess, psutil.AccessDenied, psutil.ZombieProcess):
            continue
    return found


OUTPUT_OPTIONS = ("--out", "-o", "--html")


def _input_args(args, cwd) -> list[Path]:
    """The regular files named on a command line, except the values of output options."""
    out, skip = [], False
    for a in map(str, args):
        if skip:
            skip = False
            continue
        if a in OUTPUT_OPTIONS:
            skip = True
            continue
        p = Path(cwd or ".") / a if not os.path.isabs(a) else Path(a)
        try:
            if p.is_file() and not a.startswith("/dev/"):
                out.append(p)
        except OSError:                      # e.g. a --require expression too long for a file name
            continue
    return out


def run(args, *, cwd=None, env=None, timeout: float = 180, memory: int = MEMORY_LIMIT, stdin=None) -> Result:
    """``python -m graspkit *args`` in a memory-bounded subprocess; asserts that no marked process
    survives and that every input file on the command line is byte-identical afterwards."""
    marker = uuid.uuid4().hex
    e = env_with(GRASPKIT_TEST_MARK=marker, **(env or {}))
    inputs = _input_args(args, cwd)
    before = digest(inputs)
    p = subprocess.run([sys.executable, "-m", "graspkit", *map(str, args)], cwd=cwd, env=e, capture_output=True,
                       text=True, timeout=timeout, preexec_fn=_limit_memory(memory), stdin=stdin or subprocess.DEVNULL)
    assert_no_process(marker)
    assert digest(inputs) == before, "an input file changed"
    return Result(p.returncode, p.stdout, p.stderr, marker)


def assert_no_process(marker: str, wait: float = 5.0) -> None:
    t0 = time.monotonic()
    left = marked(marker)
    while left and time.monotonic() - t0 < wait:
        time.sleep(0.1)
        left = marked(marker)
    assert not left, f"processes left behind: {[(p.pid, p.cmdline()) for p in left]}"


def assert_one_line(res: Result, *parts: str) -> str:
    """Exit 2, one stderr line naming every ``parts`` (file, field, ...), no traceback or control bytes."""
    assert res.rc == 2, (res.rc, res.err[-2000:])
    assert "Traceback" not in res.err, res.err[-3000:]
    assert len(res.lines) == 1, res.err[-2000:]
    line = res.lines[0]
    assert not any(ord(ch) < 32 or 0x7f <= ord(ch) < 0xa0 for ch in line), repr(line)
    for p in parts:
        assert str(p) in line, (p, line)
    return line


def digest(paths) -> dict:
    """sha256 of every file under ``paths`` (files or folders; symlinks not followed)."""
    out = {}
    for p in map(Path, paths):
        files = [p] if not p.is_dir() or p.is_symlink() else [q for q in p.rglob("*")]
        for q in files:
            if q.is_symlink():
                out[str(q)] = "link:" + os.readlink(q)
            elif q.is_file():
                out[str(q)] = hashlib.sha256(q.read_bytes()).hexdigest()
    return out


def copy_config(name: str, dst: Path, **changes) -> Path:
    """``configs/<name>.yaml`` with top-level keys replaced (YAML text appended; ``None`` removes)."""
    import yaml

    cfg = yaml.safe_load((CONFIGS / f"{name}.yaml").read_text())
    for k, v in changes.items():
        if v is None:
            cfg.pop(k, None)
        else:
            cfg[k] = v
    dst.write_text(yaml.safe_dump(cfg, sort_keys=False))
    return dst


def binary_stl(n: int = 1) -> bytes:
    """A valid binary STL of ``n`` triangles."""
    import struct

    tri = struct.pack("<12fH", 0, 0, 1, 0, 0, 0, 0.01, 0, 0, 0, 0.01, 0, 0)
    return b"graspkit test mesh".ljust(80, b" ") + struct.pack("<I", n) + tri * n


def model_copy(tmp: Path, mesh: str | None = "palm.stl", synergy_file: bool = False) -> Path:
    """The paper precision hand as a URDF in ``tmp/model`` (a palm ``<mesh>`` named ``mesh``, a valid
    STL written there when the name is a plain file name) and a config ``tmp/grasp.yaml`` using it."""
    import yaml

    model = tmp / "model"
    model.mkdir()
    urdf = (ROOT / "graspkit" / "models" / "paper_precision" / "hand.urdf").read_text()
    if mesh is not None:
        urdf = urdf.replace('<geometry><box size="3.4 0.2 0.1"/></geometry>',
                            f'<geometry><mesh filename="{mesh}"/></geometry>', 1)
        if "/" not in mesh and ":" not in mesh and not (model / mesh).exists():
            (model / mesh).write_bytes(binary_stl(2))
    (model / "hand.urdf").write_text(urdf)
    cfg = yaml.safe_load((CONFIGS / "paper_precision_synergy.yaml").read_text())
    cfg["hand"] = "model/hand.urdf"
    if synergy_file:
        (tmp / "S.csv").write_text("j1,-0.2866\nj2,0.0034\nj3,0.2866\nj4,-0.0034\n")
        cfg["synergies"] = {"file": "S.csv", "stiffness": 10.0}
    out = tmp / "grasp.yaml"
    out.write_text(yaml.safe_dump(cfg, sort_keys=False))
    return out
