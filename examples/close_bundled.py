"""Regenerate the bundled grasps made from geometry: ``graspkit close configs/open/NAME.yaml --out
configs/NAME.yaml`` for every open posture in ``configs/open/`` (or only the NAMEs given).

    python3 examples/close_bundled.py [NAME ...]

Then regenerate their golden reports: ``python3 tests/test_report_golden.py --regenerate NAME ...``.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def main(names: list[str]) -> int:
    opens = sorted((ROOT / "configs" / "open").glob("*.yaml"))
    if names:
        opens = [p for p in opens if p.stem in names]
    for p in opens:
        out = ROOT / "configs" / p.name
        rc = subprocess.call([sys.executable, "-m", "graspkit", "close", str(p.relative_to(ROOT)), "--out",
                              str(out.relative_to(ROOT)), "--format", "json"], cwd=ROOT, stdout=subprocess.DEVNULL)
        if rc:
            return rc
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
