"""Every example runs (subprocess), exits 0 and prints its key numbers."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = sorted((ROOT / "examples").glob("*.py"))

EXPECT = {
    "paper_section9.py": ["all results agree with the paper", "[23, 30]", "[29, 33]", "[43, 54]", "[53, 57]",
                          "+0.5129", "+0.1633", "+0.9039", "+0.5043", "ERRATUM (71)", "ERRATUM (72)"],
    "allegro_tripod.py": ["FGM 85x93, nullity 8", "rank G = 6", "controllable internal forces: 2",
                          "close_all", "thumb_opposition", "graspkit analysis"],
    "close_bundled.py": ["all 7 bundled grasps from geometry are up to date", "g1_dex3_tripod", "paper_precision_close"],
}


def test_every_example_has_expectations():
    assert {p.name for p in EXAMPLES} == set(EXPECT)


@pytest.mark.parametrize("path", EXAMPLES, ids=lambda p: p.name)
def test_example_runs(path):
    p = subprocess.run([sys.executable, str(path)], capture_output=True, text=True, cwd=ROOT, timeout=300)
    assert p.returncode == 0, p.stderr[-2000:]
    assert "Traceback" not in p.stderr
    for s in EXPECT[path.name]:
        assert s in p.stdout, s
    assert "DIFF" not in p.stdout
