"""Every command of README.md (and docs/viewer.md) runs as written, on a fresh copy of the repository.

The commands are read from the documents themselves: every line of an indented or ``bash`` fenced
code block that starts with a program (``graspkit``, ``python``, ``mkdir``, ...), continuation
lines joined. Each runs with ``bash -c`` in a temporary copy of the tracked files (a fresh clone:
no outputs of earlier runs), in document order, and must exit 0 without a traceback. What is not
run is named here: ``pip install`` (the package under test is already importable: PYTHONPATH is
set to the copy) and README's own test command (it would run this test again). A ``graspkit view``
without ``--html`` serves until Ctrl-C: it is started, its URL fetched, then interrupted (SIGINT),
and must exit 0 and stop its server.

Also checked: the quick start writes only into its output folder (nothing tracked changes, no
file appears elsewhere), README's test command is the one ``.ci/run`` runs, and the README's
Python snippet runs and prints the numbers its comment promises.
"""

from __future__ import annotations

import hashlib
import os
import re
import shlex
import shutil
import signal
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PROGRAMS = ("graspkit", "python", "python3", "mkdir", "pip", "cd", "rm", "ls")
#: command segments (split at ``&&``) the test does not run, and why
NOT_RUN = {
    "pip install -e .": "the package under test is importable from the copy (PYTHONPATH)",
    'pip install -e ".[test,dask]"': "as above",
    "python3 -m pytest -q": "README's test command: it runs this test",
}


def code_blocks(text: str) -> list[tuple[str, list[str]]]:
    """``(kind, lines)`` of every code block: kind ``"python"`` for a block of Python statements
    (first line an import), else ``"shell"``. Indented (4 spaces after a blank line) and fenced
    (```` ``` ````, ```` ```bash ````, ```` ```python ````) blocks."""
    blocks, lines = [], text.splitlines()
    i = 0
    while i < len(lines):
        ln = lines[i]
        m = re.match(r"^```\s*(\w*)", ln)
        if m:
            lang, body = m.group(1), []
            i += 1
            while i < len(lines) and not lines[i].startswith("```"):
                body.append(lines[i])
                i += 1
            i += 1
            if lang in ("", "bash", "sh", "shell", "console"):
                blocks.append(("shell", body))
            elif lang == "python":
                blocks.append(("python", body))
            continue
        if ln.startswith("    ") and (i == 0 or not lines[i - 1].strip()):
            body = []
            while i < len(lines) and (lines[i].startswith("    ") or not lines[i].strip()):
                body.append(lines[i][4:])
                i += 1
            while body and not body[-1].strip():
                body.pop()
            first = body[0].strip() if body else ""
            blocks.append(("python" if first.startswith(("import ", "from ")) else "shell", body))
            continue
        i += 1
    return blocks


def shell_commands(text: str) -> list[str]:
    """Logical command lines (``\\`` continuations joined) of the shell blocks that start with a program."""
    out = []
    for kind, body in code_blocks(text):
        if kind != "shell":
            continue
        cur = ""
        for ln in body:
            cur += ln.rstrip()
            if cur.endswith("\\"):
                cur = cur[:-1] + " "
                continue
            s = " ".join(cur.split())
            cur = ""
            if s.split(" ", 1)[0] in PROGRAMS:
                out.append(s)
    return out


def runnable(cmd: str) -> tuple[str, list[str]]:
    """``cmd`` without the segments of :data:`NOT_RUN` -> (what to run, the segments left out)."""
    code = cmd.split(" #", 1)[0].strip() if not cmd.startswith("#") else ""
    parts = [p.strip() for p in code.split("&&")]
    keep = [p for p in parts if p not in NOT_RUN]
    return " && ".join(keep), [p for p in parts if p in NOT_RUN]


def fresh_copy(dst: Path) -> Path:
    """The tracked files of the repository (``git ls-files``; without git, the tree minus caches)."""
    try:
        files = subprocess.run(["git", "-C", str(ROOT), "ls-files", "-z"], capture_output=True, check=True,
                               timeout=30).stdout.decode().split("\0")
        files = [f for f in files if f and ((ROOT / f).is_file() or (ROOT / f).is_symlink())]
    except (OSError, subprocess.CalledProcessError):
        files = [str(p.relative_to(ROOT)) for p in ROOT.rglob("*") if p.is_file()
                 and not any(x in p.parts for x in (".git", "__pycache__", ".pytest_cache"))]
    for f in files:
        (dst / f).parent.mkdir(parents=True, exist_ok=True)
        if (ROOT / f).is_symlink():                     # e.g. graspkit/configs -> ../configs
            os.symlink(os.readlink(ROOT / f), dst / f)
        else:
            shutil.copy2(ROOT / f, dst / f)
    return dst


def _digest(root: Path) -> dict[str, str]:
    return {str(p.relative_to(root)): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in root.rglob("*") if p.is_file() and "__pycache__" not in p.parts}


def _env(clone: Path) -> dict:
    env = dict(os.environ)
    env["PYTHONPATH"] = str(clone)
    env.pop("DISPLAY", None)
    env["MPLBACKEND"] = "Agg"
    return env


def _serve_and_interrupt(cmd: str, clone: Path) -> str:
    """Start a serving ``graspkit view``, fetch its URL, interrupt it; returns its output."""
    argv = shlex.split(cmd, comments=True)
    p = subprocess.Popen(argv, cwd=clone, env=_env(clone), stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                         text=True, start_new_session=True)
    lines, url = [], None
    t0 = time.monotonic()
    try:
        while url is None and time.monotonic() - t0 < 120:
            ln = p.stdout.readline()
            if not ln:
                break
            lines.append(ln)
            m = re.search(r"graspkit viewer: (http://127\.0\.0\.1:\d+\S*)", ln)
            if m:
                url = m.group(1)
        assert url, f"{cmd}: no viewer URL printed:\n{''.join(lines)}"
        with urllib.request.urlopen(url, timeout=20) as r:
            assert r.status == 200 and b"meshcat" in r.read().lower()
        p.send_signal(signal.SIGINT)
        rest, _ = p.communicate(timeout=30)
    finally:
        if p.poll() is None:
            os.killpg(p.pid, signal.SIGKILL)
            p.wait(10)
    assert p.returncode == 0, f"{cmd}: exit {p.returncode} after Ctrl-C:\n{''.join(lines)}{rest}"
    return "".join(lines) + rest


def run_document(doc: Path, clone: Path) -> list[tuple[str, str]]:
    """Run every command of ``doc`` in ``clone``, in order; returns (command, output) pairs."""
    done = []
    for cmd in shell_commands(doc.read_text(encoding="utf-8")):
        code, _ = runnable(cmd)
        if not code:
            continue
        if code.startswith("graspkit view") and "--html" not in code:
            done.append((cmd, _serve_and_interrupt(code, clone)))
            continue
        p = subprocess.run(["bash", "-c", f"set -o pipefail; {code}"], cwd=clone, env=_env(clone),
                           capture_output=True, text=True, timeout=600)
        out = p.stdout + p.stderr
        assert p.returncode == 0, f"{doc.name}: `{cmd}` exited {p.returncode}:\n{out[-3000:]}"
        assert "Traceback" not in out, f"{doc.name}: `{cmd}`:\n{out[-3000:]}"
        done.append((cmd, out))
    return done


# ----------------------------------------------------------------------------------------------
def test_commands_are_found():
    """The parser sees the commands a reader sees (a guard against running nothing)."""
    cmds = shell_commands((ROOT / "README.md").read_text(encoding="utf-8"))
    assert cmds[0].startswith("pip install -e . && graspkit analyze configs/allegro_tripod.yaml")
    assert cmds[1] == 'pip install -e ".[test,dask]" && python3 -m pytest -q'
    assert sum(c.startswith("graspkit ") for c in cmds) >= 15
    assert any(c.startswith("graspkit batch") and "--require" in c for c in cmds)   # the joined continuation
    for c in cmds:
        _, skipped = runnable(c)
        assert set(skipped) <= set(NOT_RUN)


def test_ci_runs_the_readme_test_command():
    """.ci/run installs as README says and runs README's pytest command (possibly split by markers)."""
    cmds = shell_commands((ROOT / "README.md").read_text(encoding="utf-8"))
    install, test = (p.strip() for p in cmds[1].split("&&"))
    ci = [ln.strip() for ln in (ROOT / ".ci" / "run").read_text().splitlines() if ln.strip() and not ln.startswith("#")]
    assert any(install in ln for ln in ci), f"{install} not in .ci/run"
    runs = [ln for ln in ci if "-m pytest" in ln]
    assert runs and all(test in ln for ln in runs), runs


@pytest.fixture(scope="module")
def readme_run(tmp_path_factory):
    if shutil.which("graspkit") is None:
        pytest.skip("the graspkit command is not installed (pip install -e .)")
    clone = fresh_copy(tmp_path_factory.mktemp("clone"))
    before = _digest(clone)
    done = run_document(clone / "README.md", clone)
    return clone, before, _digest(clone), done


def test_every_readme_command_runs(readme_run):
    _, _, _, done = readme_run
    ran = [c for c, _ in done]
    assert any(c.startswith("graspkit batch") for c in ran)
    assert any(c.startswith("graspkit view") and "--html" not in c for c in ran)      # served, then Ctrl-C
    assert any(c.startswith("python examples/") for c in ran)


def test_quick_start_writes_only_its_output_folder(readme_run):
    clone, before, after, _ = readme_run
    changed = [f for f in before if after.get(f) != before[f]]
    assert not changed, f"README commands changed tracked files: {changed}"
    new = sorted(set(after) - set(before))
    assert new, "the quick start wrote nothing"
    outside = [f for f in new if not f.startswith("out/")]
    assert not outside, f"README commands wrote outside out/: {outside}"
    for f in ("out/power.json", "out/power.html", "out/power.png", "out/candidates.npy", "out/results.csv",
              "out/grasp.schema.json"):
        assert f in new, f


def test_readme_outputs_are_what_they_say(readme_run):
    import json

    clone, _, _, done = readme_run
    rep = json.loads((clone / "out" / "power.json").read_text())
    assert rep["model"]["sizes"]["c"] == 8 and rep["fgm"]["nullity"] > 0
    rows = (clone / "out" / "results.csv").read_text().splitlines()
    assert len(rows) > 1 and rows[0].startswith("candidate,")
    passed = [r for r in rows[1:] if r.endswith(",true")]
    assert 0 < len(passed) < len(rows) - 1, "the README's --require keeps some candidates and rejects others"
    version = next(out for c, out in done if c.startswith("graspkit --version"))
    import graspkit

    assert graspkit.__version__ in version


def test_readme_python_snippet(tmp_path):
    """The README's Python block runs in the repository root and prints what its comment says."""
    blocks = [b for k, b in code_blocks((ROOT / "README.md").read_text(encoding="utf-8")) if k == "python"]
    assert blocks, "README has no Python block"
    for body in blocks:
        code = "\n".join(body)
        promised = re.findall(r"#\s*(\[[^\]]+\])", code)
        # run as a script: the last expression of each line is printed, as in a notebook cell
        script = "\n".join(ln.split("#", 1)[0].rstrip() for ln in body)
        p = subprocess.run([sys.executable, "-c", _as_cell(script)], cwd=ROOT, env=_env(ROOT), capture_output=True,
                           text=True, timeout=300)
        assert p.returncode == 0, p.stderr[-3000:]
        for want in promised:
            nums = [float(x) for x in re.findall(r"-?\d+(?:\.\d+)?", want)]
            vals = [float(x) for x in re.findall(r"-?\d+(?:\.\d+)?(?:e[-+]?\d+)?", p.stdout)]
            assert any(all(abs(a - b) < 1e-3 for a, b in zip(nums, vals[i:i + len(nums)]))
                       for i in range(len(vals) - len(nums) + 1)), f"{want} not printed:\n{p.stdout[-2000:]}"


def _as_cell(script: str) -> str:
    """Python source that runs ``script`` like a notebook cell: a line that ends in an expression prints it."""
    return ("import ast, sys\n"
            f"src = {script!r}\n"
            "tree = ast.parse(src)\n"
            "ns = {}\n"
            "for node in tree.body:\n"
            "    if isinstance(node, ast.Expr):\n"
            "        v = eval(compile(ast.Expression(node.value), '<readme>', 'eval'), ns)\n"
            "        if v is not None: print(repr(v))\n"
            "    else:\n"
            "        exec(compile(ast.Module([node], []), '<readme>', 'exec'), ns)\n")


def test_viewer_doc_commands_run(tmp_path):
    """docs/viewer.md's command block runs as written too (static pages and the served viewer)."""
    if shutil.which("graspkit") is None:
        pytest.skip("the graspkit command is not installed")
    clone = fresh_copy(tmp_path / "clone")
    done = run_document(clone / "docs" / "viewer.md", clone)
    assert len(done) >= 3
