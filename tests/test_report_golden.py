"""Golden JSON reports: ``graspkit analyze CONFIG --format json`` of every bundled config must not change.

The files under ``tests/data/reports/`` were produced by the code before the package was split into
subpackages (issue #12); the test recomputes every report and compares it with its golden:

- every key of the golden is present (keys added since are allowed), recursively;
- numbers agree to ``rtol = 1e-9``, ``atol = 1e-12``; lists have equal lengths; other values are equal;
- path-valued strings (``config``, ``model.urdf``) are compared by what follows ``configs/`` or
  ``models/``, since they depend on where the checkout (or the installed package) lives.

A change of numbers that is intended (new geometry, new margins, ...) regenerates the goldens in one
line, from the repository root, and says why in the commit message::

    python3 tests/test_report_golden.py --regenerate            # every bundled config
    python3 tests/test_report_golden.py --regenerate human_tripod  # only some
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
GOLDEN = ROOT / "tests" / "data" / "reports"
CONFIGS = sorted((ROOT / "configs").glob("*.yaml"))
RTOL, ATOL = 1e-9, 1e-12
PATH_KEYS = {"config", "urdf"}


def report(config: Path) -> dict:
    """The JSON report of ``graspkit analyze CONFIG --format json``, run through the CLI in-process
    with the working directory at the repository root (so ``config`` reads ``configs/NAME.yaml``)."""
    import os

    from typer.testing import CliRunner

    from graspkit.cli import app

    cwd = os.getcwd()
    os.chdir(ROOT)
    try:
        res = CliRunner().invoke(app, ["analyze", str(config.relative_to(ROOT)), "--format", "json"])
    finally:
        os.chdir(cwd)
    assert res.exit_code == 0, res.output
    return json.loads(res.stdout)


def _norm_path(s: str) -> str:
    s = s.replace("\\", "/")
    for anchor in ("configs/", "models/", "example-robot-data/"):
        if anchor in s:
            return anchor + s.rsplit(anchor, 1)[1]
    return s


def compare(golden, new, where: str = "") -> list[str]:
    """Differences between a golden report and a new one (empty list: equal within tolerance)."""
    key = where.rsplit(".", 1)[-1]
    if isinstance(golden, dict):
        if not isinstance(new, dict):
            return [f"{where}: expected an object, got {type(new).__name__}"]
        out = []
        for k, v in golden.items():
            if k not in new:
                out.append(f"{where}.{k}: missing")
            else:
                out += compare(v, new[k], f"{where}.{k}")
        return out
    if isinstance(golden, list):
        if not isinstance(new, list):
            return [f"{where}: expected a list, got {type(new).__name__}"]
        if len(golden) != len(new):
            return [f"{where}: length {len(new)} != golden {len(golden)}"]
        out = []
        for i, (a, b) in enumerate(zip(golden, new)):
            out += compare(a, b, f"{where}[{i}]")
        return out
    if isinstance(golden, bool) or golden is None or isinstance(golden, str):
        if isinstance(golden, str) and isinstance(new, str) and key in PATH_KEYS:
            golden, new = _norm_path(golden), _norm_path(new)
        return [] if golden == new and type(golden) is type(new) else [f"{where}: {new!r} != golden {golden!r}"]
    if isinstance(golden, (int, float)):
        if isinstance(new, bool) or not isinstance(new, (int, float)):
            return [f"{where}: expected a number, got {new!r}"]
        if not math.isclose(new, golden, rel_tol=RTOL, abs_tol=ATOL):
            return [f"{where}: {new!r} != golden {golden!r}"]
        return []
    return [f"{where}: unexpected golden value {golden!r}"]  # pragma: no cover


def test_every_bundled_config_has_a_golden():
    assert CONFIGS, "no bundled configs found"
    missing = [c.stem for c in CONFIGS if not (GOLDEN / f"{c.stem}.json").is_file()]
    assert not missing, f"no golden report for {missing}: run python3 tests/test_report_golden.py --regenerate"


@pytest.mark.parametrize("config", CONFIGS, ids=[c.stem for c in CONFIGS])
def test_report_matches_golden(config):
    golden = json.loads((GOLDEN / f"{config.stem}.json").read_text())
    diffs = compare(golden, report(config))
    assert not diffs, f"{len(diffs)} difference(s) from tests/data/reports/{config.stem}.json:\n" + "\n".join(diffs[:20])


def test_compare_detects_changes():
    g = {"a": [1.0, 2.0], "b": {"c": "x"}, "urdf": "/x/models/h/hand.urdf"}
    assert compare(g, {"a": [1.0, 2.0], "b": {"c": "x"}, "urdf": "/y/graspkit/models/h/hand.urdf", "new": 1}) == []
    assert compare(g, {"a": [1.0, 2.0 + 1e-6], "b": {"c": "x"}, "urdf": "models/h/hand.urdf"})
    assert compare(g, {"a": [1.0], "b": {"c": "x"}, "urdf": "models/h/hand.urdf"})
    assert compare(g, {"a": [1.0, 2.0], "b": {}, "urdf": "models/h/hand.urdf"})


def _regenerate(names: list[str]) -> None:
    GOLDEN.mkdir(parents=True, exist_ok=True)
    for config in CONFIGS:
        if names and config.stem not in names:
            continue
        (GOLDEN / f"{config.stem}.json").write_text(json.dumps(report(config), indent=2) + "\n")
        print(f"wrote {(GOLDEN / f'{config.stem}.json').relative_to(ROOT)}")


if __name__ == "__main__":
    if len(sys.argv) < 2 or sys.argv[1] != "--regenerate":
        sys.exit("usage: python3 tests/test_report_golden.py --regenerate [CONFIG_NAME ...]")
    sys.path.insert(0, str(ROOT))
    _regenerate(sys.argv[2:])
