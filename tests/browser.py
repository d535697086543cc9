"""Headless Chromium helpers for the viewer tests: screenshots and the DOM after the page's scripts.

    python tests/browser.py page.html out.png [#mode=pure_squeeze_1]   # a screenshot to look at

The flags render MeshCat's WebGL with the software rasteriser (no GPU, no sandbox in containers,
no network). ``--virtual-time-budget`` lets the page's scripts and first frames run before the
capture; static pages render in well under a second of virtual time.
"""

from __future__ import annotations

import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

CHROMIUM = next((p for p in (shutil.which(n) for n in ("chromium", "chromium-browser", "google-chrome")) if p), None)
BUDGET_MS = 2500
FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--enable-unsafe-swiftshader", "--disable-quic",
         "--no-first-run", "--disable-background-networking", "--disable-component-update", "--disable-sync"]


def _url(html: Path | str, fragment: str = "") -> str:
    s = str(html)
    if s.startswith(("http://", "https://")):
        return s + fragment
    return Path(html).resolve().as_uri() + fragment


def screenshot(html, png: Path, budget_ms: int = BUDGET_MS, fragment: str = "", size=(1200, 900)) -> np.ndarray:
    """Screenshot of ``html`` (a file or an http URL, plus ``fragment`` such as ``#mode=x``) -> RGB array."""
    from PIL import Image

    png = Path(png)
    with tempfile.TemporaryDirectory() as profile:
        subprocess.run([CHROMIUM, *FLAGS, f"--user-data-dir={profile}", f"--window-size={size[0]},{size[1]}",
                        f"--virtual-time-budget={budget_ms}", f"--screenshot={png}", _url(html, fragment)],
                       stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, timeout=120, check=False)
    if not png.is_file():
        raise AssertionError(f"Chromium wrote no screenshot of {html}")
    return np.asarray(Image.open(png).convert("RGB"), dtype=np.int16)


def dump_dom(html, budget_ms: int = BUDGET_MS, fragment: str = "") -> str:
    """The page's DOM after its scripts ran (``--dump-dom``), as HTML text."""
    with tempfile.TemporaryDirectory() as profile:
        p = subprocess.run([CHROMIUM, *FLAGS, f"--user-data-dir={profile}", f"--virtual-time-budget={budget_ms}",
                            "--dump-dom", _url(html, fragment)], capture_output=True, text=True, timeout=120,
                           check=False)
    return p.stdout


def content_fraction(img: np.ndarray, tol: int = 40) -> float:
    """Fraction of pixels that differ from the background. MeshCat's background is a vertical
    gradient, so the background colour of each row is that row's median colour."""
    bg = np.median(img, axis=1, keepdims=True)
    return float((np.abs(img - bg).max(axis=2) > tol).mean())


def content_box(img: np.ndarray, mask: np.ndarray | None = None, tol: int = 40):
    """Bounding box ``(x0, y0, x1, y1)`` of the non-background pixels (or of ``mask``), or None."""
    if mask is None:
        bg = np.median(img, axis=1, keepdims=True)
        mask = np.abs(img - bg).max(axis=2) > tol
    ys, xs = np.nonzero(mask)
    if xs.size == 0:
        return None
    return int(xs.min()), int(ys.min()), int(xs.max()), int(ys.max())


if __name__ == "__main__":
    if CHROMIUM is None:
        sys.exit("no Chromium found")
    screenshot(sys.argv[1], Path(sys.argv[2]), fragment=sys.argv[3] if len(sys.argv) > 3 else "")
    print(f"wrote {sys.argv[2]}")
