"""What the CLI start-up work (issue #14) changed, each shown equal to what it replaces:

* the shape sections are read without pydantic's serializer (``config.schema.shape_fields``, as the
  sections are built lazily): the same dict as ``model_dump()`` without its None values;
* the deferred schema build (``defer_build``) validates like an eagerly built copy of the schema;
* ``io.sanitize.terminal`` / ``one_line`` skip the control-character pattern for printable ASCII
  (the pattern is compiled on first use): the same text as the pattern gives;
* the program (console script, ``python -m graspkit``) sets ``OPENBLAS_NUM_THREADS=1`` and
  ``PYDANTIC_DISABLE_PLUGINS=1`` in its own environment unless the caller set them, while ``import
  graspkit`` and ``CliRunner`` leave the environment alone (``cli._program_environment``); with one
  BLAS thread the reports are the same as with two.

Timings are measured in ``benchmarks/startup.py``, not here.
"""

from __future__ import annotations

import copy
import os
import random
import re
import subprocess
import sys
from pathlib import Path

import pytest
from pydantic import ValidationError

from graspkit.config.reader import read_yaml
from graspkit.config.schema import GraspConfig, LinkShapeConfig, ShapeConfig, shape_fields, validate_mapping

ROOT = Path(__file__).resolve().parents[1]
CONFIGS = sorted((ROOT / "configs").glob("*.yaml"))

SHAPES = [
    (ShapeConfig, {"type": "sphere", "radius": 0.04}),
    (ShapeConfig, {"type": "box", "size": [0.1, 0.2, 0.3]}),
    (ShapeConfig, {"type": "cylinder", "radius": 1, "length": 2}),
    (ShapeConfig, {"type": "mesh", "file": "m.stl", "scale": [1, 2, 3]}),
    (ShapeConfig, {"type": "mesh", "file": "m.stl", "scale": 0.5}),
    (ShapeConfig, {"type": "none"}),
    (LinkShapeConfig, {"type": "sphere", "radius": 0.01, "position": [0, 0, 0.02]}),
    (LinkShapeConfig, {"type": "box", "size": [1, 1, 1], "rotation": [[1, 0, 0], [0, 1, 0], [0, 0, 1]]}),
    (LinkShapeConfig, {"type": "point", "rpy": [0.1, 0.2, 0.3]}),
]


@pytest.mark.parametrize("cls, data", SHAPES)
def test_shape_fields_is_model_dump_without_none(cls, data):
    shape = cls.model_validate(data)
    d = shape_fields(shape)
    assert d == {k: v for k, v in shape.model_dump().items() if v is not None}
    for k, v in d.items():                               # lists are copies: the config stays as it was
        if isinstance(v, list):
            assert v is not getattr(shape, k)
            v.append(None)
    assert shape_fields(shape) == {k: v for k, v in shape.model_dump().items() if v is not None}


def test_shape_fields_of_every_shipped_shape():
    n = 0
    for path in CONFIGS:
        cfg = validate_mapping(read_yaml(path), str(path))
        shapes = [cfg.object.shape] if cfg.object.shape is not None else []
        for spec in (cfg.link_geometry or {}).values():
            shapes += spec if isinstance(spec, list) else [spec]
        for s in shapes:
            assert shape_fields(s) == {k: v for k, v in s.model_dump().items() if v is not None}
            n += 1
    assert n >= 5


#: the control characters removed before (the pattern of io.sanitize, compiled at import then)
_CONTROL_BEFORE = re.compile("[\x00-\x08\x0b-\x1f\x7f-\x9f\u202a-\u202e\u2066-\u2069]")


def test_terminal_and_one_line_as_the_pattern_gives():
    from graspkit.io.sanitize import one_line, terminal

    rng = random.Random(14)
    alphabet = [chr(c) for c in range(0, 0xA1)] + ["\u202a", "\u202e", "\u2066", "\u2069", "\u2067", "é", "∑", "\u3000",
                                                   "\U0001f600", "\u2028", "\u200b"]
    texts = ["", " ", "ok: configs/a.yaml: hand h (16 joints)", "tab\there", "a\nb", "\x1b[31mred\x1b[0m", "x\u202ey"]
    texts += ["".join(rng.choice(alphabet) for _ in range(rng.randint(0, 30))) for _ in range(3000)]
    for t in texts:
        assert terminal(t) == _CONTROL_BEFORE.sub("", t), repr(t)
        assert one_line(t) == " ".join(_CONTROL_BEFORE.sub(" ", t).split()), repr(t)
    assert terminal(12) == "12" and one_line(None) == "None"


class _Eager(GraspConfig):
    """The top level built at class creation (as before ``defer_build``); its sections are the same classes."""

    model_config = {"defer_build": False}


def _outcome(cls, data):
    try:
        return "ok", cls.model_validate(data).model_dump(mode="json")
    except ValidationError as err:
        return "error", [(e["type"], e["loc"], e["msg"]) for e in err.errors(include_url=False)]


def test_deferred_schema_validates_like_an_eager_one():
    mutations = [
        lambda d: d,
        lambda d: d.update(joint_stiffness=-1),
        lambda d: d.update(contacts=[{"link": "x", "pointt": [0, 0, 0]}]),
        lambda d: d.update(object={"shape": {"type": "box"}}),
        lambda d: d.update(closing={"gap": 0, "synergy": 0}),
        lambda d: d.update(hand={"model": "m", "joints": ["a"], "root_link": "b"}),
        lambda d: d.update(link_geometry={"l": [{"type": "sphere"}, {"type": "point", "rpy": [1, 2]}]}),
        lambda d: d.update(preload={"forces": [[1, 2]], "squeeze": 1.0}),
        lambda d: d.update(synergies={"matrix": {"a": [1, 2], "b": [1]}}),
        lambda d: d.update(disturbances={"box": [-1]}),
    ]
    n_errors = 0
    for path in CONFIGS:
        base = read_yaml(path)
        for change in mutations:
            data = copy.deepcopy(base)
            change(data)
            got, want = _outcome(GraspConfig, data), _outcome(_Eager, data)
            assert got == want, (path.name, got, want)
            n_errors += got[0] == "error"
    assert n_errors >= len(CONFIGS) * (len(mutations) - 2)


VARS = ("PYDANTIC_DISABLE_PLUGINS", "OPENBLAS_NUM_THREADS")


def _program(words: list[str], env: dict | None = None, before: str = "") -> subprocess.CompletedProcess:
    """A program run (``app()`` without arguments, as the console script) in a subprocess, with
    ``VARS`` removed from the environment and ``env`` added."""
    code = (f"import sys; {before}\n"
            f"sys.argv = ['graspkit', *{words!r}]\n"
            "from graspkit.cli import app; app()\n")
    e = dict(os.environ, PYTHONPATH=os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]))
    for k in VARS:
        e.pop(k, None)
    e.update(env or {})
    res = subprocess.run([sys.executable, "-c", code], cwd=ROOT, env=e, capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr
    return res


def _program_env(env: dict | None = None) -> dict:
    """``VARS`` in the environment at the end of a ``graspkit validate`` run, and the number of the
    process's threads (Linux: /proc/self/status) then."""
    report = ("import atexit, os\n"
              "def _report():\n"
              "    threads = next((l.split()[1] for l in open('/proc/self/status') if l.startswith('Threads:')), None) "
              "if os.path.exists('/proc/self/status') else None\n"
              f"    sys.stderr.write('\\nENV %r\\n' % ({{k: os.environ.get(k) for k in {VARS!r}}} | {{'threads': threads}}))\n"
              "atexit.register(_report)")
    res = _program(["validate", "configs/paper_precision.yaml"], env, before=report)
    assert res.stdout.startswith("ok: ")
    import ast

    return ast.literal_eval(res.stderr.rsplit("ENV ", 1)[1].strip())


def test_program_sets_its_environment_unless_the_caller_chose():
    got = _program_env()
    assert {k: got[k] for k in VARS} == {"PYDANTIC_DISABLE_PLUGINS": "1", "OPENBLAS_NUM_THREADS": "1"}
    if got["threads"] is not None:                       # numpy was imported after: its BLAS has no worker thread
        assert got["threads"] == "1"
        assert _program_env({"OPENBLAS_NUM_THREADS": "2"})["threads"] == "2"     # OpenBLAS: 1 worker thread
    got = _program_env({"PYDANTIC_DISABLE_PLUGINS": "", "OPENBLAS_NUM_THREADS": "2"})    # the caller's choice is kept
    assert {k: got[k] for k in VARS} == {"PYDANTIC_DISABLE_PLUGINS": "", "OPENBLAS_NUM_THREADS": "2"}
    assert _program_env({"PYDANTIC_DISABLE_PLUGINS": "logfire"})["PYDANTIC_DISABLE_PLUGINS"] == "logfire"


@pytest.mark.parametrize("config", ["configs/allegro_tripod.yaml", "configs/human_tripod.yaml"])
def test_one_blas_thread_gives_the_same_reports(config):
    """The program's one BLAS thread: the analysis report and the modes are the same as with two."""
    for words in (["analyze", config, "-f", "json"], ["modes", config, "-f", "json"]):
        one = _program(words).stdout
        two = _program(words, {"OPENBLAS_NUM_THREADS": "2"}).stdout
        assert one == two and len(one) > 1000


def test_library_and_cli_runner_leave_the_environment_alone():
    from typer.testing import CliRunner

    import graspkit.api  # noqa: F401
    from graspkit.cli import app

    before = {k: os.environ.get(k) for k in VARS}
    r = CliRunner().invoke(app, ["validate", str(ROOT / "configs" / "paper_precision.yaml")])
    assert r.exit_code == 0, r.output
    assert {k: os.environ.get(k) for k in VARS} == before


def test_plugins_are_looked_up_when_the_caller_asks(tmp_path):
    """With the variable set empty, pydantic's plugin look-up runs as without graspkit's default: a
    pydantic plugin on the path (an entry point of group ``pydantic``) is loaded by the program."""
    dist = tmp_path / "graspkit_probe_plugin-0.dist-info"
    dist.mkdir()
    (dist / "METADATA").write_text("Metadata-Version: 2.1\nName: graspkit-probe-plugin\nVersion: 0\n")
    (dist / "entry_points.txt").write_text("[pydantic]\nprobe = graspkit_probe_plugin:plugin\n")
    (tmp_path / "graspkit_probe_plugin.py").write_text(
        "import sys\n"
        "class _Plugin:\n"
        "    def new_schema_validator(self, *a, **k):\n"
        "        sys.stderr.write('PROBE PLUGIN USED\\n')\n"
        "        return None, None, None\n"
        "plugin = _Plugin()\n")
    before = f"sys.path.insert(0, {str(tmp_path)!r})"
    runs = {name: "PROBE PLUGIN USED" in _program(["validate", "configs/paper_precision.yaml"], extra, before).stderr
            for name, extra in (("default", {}), ("asked", {"PYDANTIC_DISABLE_PLUGINS": ""}))}
    assert runs == {"default": False, "asked": True}
