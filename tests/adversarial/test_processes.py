"""graspkit view: the MeshCat server never outlives the command (SIGTERM, SIGHUP, even SIGKILL of
the parent); --html starts none; bad or busy ports and non-finite scales are one line (issue #13)."""

from __future__ import annotations

import queue
import signal
import socket
import subprocess
import sys
import threading
import time
import uuid

import psutil
import pytest

from .harness import CONFIGS, assert_no_process, assert_one_line, env_with, marked, run

CFG = CONFIGS / "paper_precision_synergy.yaml"


def _free_port() -> int:
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()
    return port


def _port_free(port: int, wait: float = 5.0) -> bool:
    """Whether a server could listen on ``port`` (as MeshCat's does: SO_REUSEADDR, so a closed
    socket's TIME_WAIT does not count; only a live listener does)."""
    t0 = time.monotonic()
    while True:
        s = socket.socket()
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            s.bind(("127.0.0.1", port))
            s.listen()
            return True
        except OSError:
            if time.monotonic() - t0 > wait:
                return False
            time.sleep(0.1)
        finally:
            s.close()


def _start_view(port: int):
    marker = uuid.uuid4().hex
    p = subprocess.Popen([sys.executable, "-m", "graspkit", "view", str(CFG), "--port", str(port)],
                         env=env_with(GRASPKIT_TEST_MARK=marker), stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                         text=True)
    lines: queue.Queue = queue.Queue()          # read in a thread: a silent viewer cannot hang the test
    threading.Thread(target=lambda: [lines.put(ln) for ln in p.stdout], daemon=True).start()
    t0, line = time.monotonic(), ""
    while "graspkit viewer:" not in line:
        try:
            line = lines.get(timeout=max(0.1, 120 - (time.monotonic() - t0)))
        except queue.Empty:
            p.kill()
            raise AssertionError("viewer did not print its URL within 120 s") from None
    assert len(marked(marker)) >= 2                       # the command and its server
    return p, marker


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGHUP, signal.SIGINT])
def test_signal_stops_the_server(sig):
    port = _free_port()
    p, marker = _start_view(port)
    p.send_signal(sig)
    p.wait(60)
    assert_no_process(marker, wait=10)
    assert _port_free(port)                              # the next run gets the same port


def test_server_dies_with_a_killed_parent():
    port = _free_port()
    p, marker = _start_view(port)
    p.kill()                                             # SIGKILL: no handler runs in the parent
    p.wait(30)
    assert_no_process(marker, wait=15)


def test_html_starts_no_server(tmp_path):
    out = tmp_path / "s.html"
    res = run(["view", CFG, "--html", out])             # run() asserts no process is left behind
    assert res.rc == 0 and out.stat().st_size > 100_000, res.err
    assert "graspkit viewer" not in res.out


def test_html_opens_no_port(tmp_path):
    """While --html runs, the process has no listening socket and no child process."""
    marker = uuid.uuid4().hex
    p = subprocess.Popen([sys.executable, "-m", "graspkit", "view", str(CFG), "--html", str(tmp_path / "s.html")],
                         env=env_with(GRASPKIT_TEST_MARK=marker), stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    listening, children = False, 0
    proc = psutil.Process(p.pid)
    while p.poll() is None:
        try:
            listening |= any(c.status == psutil.CONN_LISTEN for c in proc.net_connections())
            children = max(children, len(proc.children(recursive=True)))
        except psutil.NoSuchProcess:
            break
        time.sleep(0.02)
    assert p.wait(120) == 0 and not listening and children == 0
    assert_no_process(marker)


def test_busy_port_is_one_line():
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    s.listen()
    port = s.getsockname()[1]
    try:
        assert_one_line(run(["view", CFG, "--port", port]), "--port", str(port))
    finally:
        s.close()


@pytest.mark.parametrize("args,field", [(["--port", "-1"], "--port"), (["--port", "70000"], "--port"),
                                        (["--port", "0"], "--port"), (["--scale", "nan"], "--scale"),
                                        (["--scale", "inf"], "--scale"), (["--scale", "-inf"], "--scale")])
def test_bad_view_options(args, field):
    assert_one_line(run(["view", CFG, *args, "--html", "/dev/null"]), field)
