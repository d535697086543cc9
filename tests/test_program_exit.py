"""The program's exit (``graspkit.cli._exit_program``): the console script and ``python -m graspkit``
end with :func:`os._exit` after the exit functions, skipping the interpreter's module teardown.
These tests run the program in a subprocess and check what a normal exit guarantees: the exit
status, every byte of a large output through a pipe, and the :mod:`atexit` functions."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CONFIG = ROOT / "configs" / "paper_precision.yaml"


def _program(*words: str, before: str = "pass") -> subprocess.CompletedProcess:
    code = (f"import sys; {before}; sys.argv = ['graspkit', *{list(words)!r}]; "
            "from graspkit.cli import app; app()")
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, timeout=120)


def test_exit_status_and_one_line_error():
    ok = _program("validate", str(CONFIG))
    assert ok.returncode == 0 and ok.stdout.startswith("ok: ")
    bad = _program("validate", str(ROOT / "no-such-config.yaml"))
    assert bad.returncode == 2
    assert bad.stderr.strip().splitlines() == [f"{ROOT / 'no-such-config.yaml'}: file not found"]
    usage = _program("no-such-command")
    assert usage.returncode == 2 and "No such command" in usage.stderr


def test_large_output_through_a_pipe_is_complete():
    run = _program("analyze", str(ROOT / "configs" / "human_tripod.yaml"), "--format", "json")
    assert run.returncode == 0
    report = json.loads(run.stdout)                      # every byte arrived: the JSON parses
    assert len(run.stdout) > 8192 and "subspaces" in report   # more than one buffer of a piped stdout


def test_exit_functions_run():
    run = _program("validate", str(CONFIG),
                   before="import atexit; atexit.register(lambda: print('exit function ran', flush=True))")
    assert run.returncode == 0 and run.stdout.rstrip().endswith("exit function ran")


def test_non_daemon_thread_is_waited_for():
    # a running non-daemon thread: the normal exit (which joins it) is taken, so its output arrives
    before = ("import threading, time; threading.Thread(target=lambda: (time.sleep(0.5), "
              "print('thread finished', flush=True))).start()")
    run = _program("validate", str(CONFIG), before=before)
    assert run.returncode == 0 and "thread finished" in run.stdout
