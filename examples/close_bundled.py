"""The bundled grasps made from geometry: ``graspkit close configs/open/NAME.yaml --out
configs/NAME.yaml`` for every open posture in ``configs/open/``.

    python3 examples/close_bundled.py            # check: close each into a temporary folder, compare
    python3 examples/close_bundled.py --write [NAME ...]   # regenerate configs/NAME.yaml

After ``--write``, regenerate their golden reports: ``python3 tests/test_report_golden.py
--regenerate NAME ...``.
"""

from __future__ import annotations

import json
import subprocess
import sys
import tempfile
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]


def close(src: Path, out: Path) -> dict:
    p = subprocess.run([sys.executable, "-m", "graspkit", "close", str(src.relative_to(ROOT)), "--out", str(out),
                        "--format", "json"], cwd=ROOT, capture_output=True, text=True)
    if p.returncode:
        sys.exit(p.stderr.strip())
    return json.loads(p.stdout)


def main(argv: list[str]) -> int:
    write = "--write" in argv
    names = [a for a in argv if a != "--write"]
    opens = [p for p in sorted((ROOT / "configs" / "open").glob("*.yaml")) if not names or p.stem in names]
    stale = []
    with tempfile.TemporaryDirectory() as tmp:
        for p in opens:
            target = ROOT / "configs" / p.name
            out = target if write else Path(tmp) / p.name
            res = close(p, out)
            gaps = max(abs(c["gap"]) for c in res["contacts"])
            if not write:
                bundled = yaml.safe_load(target.read_text()) if target.is_file() else {}
                same = set(bundled.get("joints", {})) == set(res["joints"]) and all(
                    abs(bundled["joints"][j] - v) < 1e-9 for j, v in res["joints"].items())
                stale += [] if same else [p.stem]
            print(f"{p.stem:24s} {len(res['contacts'])} contacts, largest gap {gaps:.2e} m, "
                  f"{len(res['stopped'])} joints stopped" + ("" if write or p.stem not in stale else "  STALE"))
    if stale:
        print(f"out of date: {', '.join(stale)} (run with --write)")
        return 1
    print(f"all {len(opens)} bundled grasps from geometry {'written' if write else 'are up to date'}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
