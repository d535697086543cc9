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
    "whatif_sweep.py": ["C_g(u.x, w.x) = 0.5129 m/N (paper §9.1: 0.5129)", "K_xx [N/m]",
                        "at j1 = 0: K_xx = 4.1773 N/m, C_xx = 0.5129 m/N", "wrote "],
    "make_candidates.py": ["wrote ", "50 candidates of 16 joints x 2 synergies (candidate 0 = the config's S)"],
}

#: command-line arguments of the examples that take some ({tmp}: the test's temporary folder)
ARGS = {
    "whatif_sweep.py": ["--out", "{tmp}/sweep.png"],
    "make_candidates.py": ["configs/allegro_tripod.yaml", "50", "{tmp}/candidates.npy"],
}


def test_every_example_has_expectations():
    assert {p.name for p in EXAMPLES} == set(EXPECT)


@pytest.mark.parametrize("path", EXAMPLES, ids=lambda p: p.name)
def test_example_runs(path, tmp_path):
    args = [a.format(tmp=tmp_path) for a in ARGS.get(path.name, [])]
    p = subprocess.run([sys.executable, str(path), *args], capture_output=True, text=True, cwd=ROOT, timeout=300)
    assert p.returncode == 0, p.stderr[-2000:]
    assert "Traceback" not in p.stderr
    for s in EXPECT[path.name]:
        assert s in p.stdout, s
    assert "DIFF" not in p.stdout


def test_candidates_file(tmp_path):
    """make_candidates.py: candidate 0 is the config's S, columns of unit norm, reproducible, never overwritten."""
    import numpy as np

    import graspkit

    out = tmp_path / "c.npy"
    cmd = [sys.executable, str(ROOT / "examples" / "make_candidates.py"), "configs/allegro_tripod.yaml", "12", str(out)]
    subprocess.run(cmd, cwd=ROOT, check=True, capture_output=True, timeout=300)
    C = np.load(out)
    S = graspkit.load(ROOT / "configs" / "allegro_tripod.yaml").built.S
    assert C.shape == (12, 16, 2)
    np.testing.assert_allclose(C[0], S / np.linalg.norm(S, axis=0))
    np.testing.assert_allclose(np.linalg.norm(C, axis=1), 1.0)
    assert np.linalg.matrix_rank(C[4]) == 1                      # the rank-deficient kind
    stamp = out.stat().st_mtime_ns
    p = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert p.returncode == 0 and "kept as it is" in p.stdout and out.stat().st_mtime_ns == stamp
