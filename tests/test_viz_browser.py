"""Browser tests of the MeshCat scenes: static pages rendered by headless Chromium.

Each scene is exported at two phases of one mode (static pages, no animation), both pages are
screenshot in parallel, and the test asserts that the picture is not blank (pixel spread and
fraction of non-background pixels) and that the two frames differ (joints and object moved).
Scenes: the Allegro tripod (meshes), the paper's planar power grasp, and the SynGrasp human hand
tripod (issue #9: capsule / box visuals, 0.1 m scale, the first synergy's Find-X response).
"""

import os
import shutil
import subprocess
import tempfile
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
CHROMIUM = next((p for p in (shutil.which(n) for n in ("chromium", "chromium-browser", "google-chrome")) if p), None)
if CHROMIUM is None and os.environ.get("GRASPKIT_REQUIRE_BROWSER"):     # .ci/run: must run, not skip
    raise RuntimeError("GRASPKIT_REQUIRE_BROWSER is set but no chromium / chromium-browser / google-chrome is on PATH")

pytestmark = [pytest.mark.browser,
              pytest.mark.skipif(CHROMIUM is None, reason="headless Chromium not installed")]

# The flags that render MeshCat in headless Chromium (software WebGL, virtual time). The virtual time
# budget is shorter than the usual 8000 ms: static pages render in well under a second of
# virtual time, and every second costs wall time with the software renderer.
BUDGET_MS = 2500


def screenshot(html: Path, png: Path, budget_ms: int = BUDGET_MS) -> np.ndarray:
    from PIL import Image

    with tempfile.TemporaryDirectory() as profile:
        subprocess.run([CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--enable-unsafe-swiftshader",
                        "--disable-quic", "--no-first-run", "--disable-background-networking",
                        "--disable-component-update", "--disable-sync", f"--user-data-dir={profile}",
                        "--window-size=1200,900", f"--virtual-time-budget={budget_ms}", f"--screenshot={png}",
                        html.resolve().as_uri()],
                       stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, timeout=90, check=False)
    assert png.is_file(), f"Chromium wrote no screenshot of {html}"
    return np.asarray(Image.open(png).convert("RGB"), dtype=np.int16)


def content_fraction(img: np.ndarray, tol: int = 40) -> float:
    """Fraction of pixels that differ from the background. MeshCat's background is a vertical
    gradient, so the background colour of each row is that row's median colour."""
    bg = np.median(img, axis=1, keepdims=True)
    return float((np.abs(img - bg).max(axis=2) > tol).mean())


def _moving_mode(scene):
    for name, m in scene.modes.items():
        if "q" in m.values and np.abs(m.values["q"]).max() > 1e-9:
            return name
    pytest.fail(f"no mode moves the joints: {list(scene.modes)}")


@pytest.fixture(scope="module")
def shots(tmp_path_factory):
    """Two static pages per scene (phases 0 and 1 of a moving mode), screenshot in parallel."""
    import graspkit
    from graspkit.viz import GraspScene

    out = tmp_path_factory.mktemp("viz_browser")
    jobs, info = [], {}
    for key, cfg, mode in (("allegro", "configs/allegro_tripod.yaml", None), ("power", "configs/paper_power.yaml", None),
                           ("human", "configs/human_tripod.yaml", "response_sigma_r_1")):
        with GraspScene(graspkit.load(ROOT / cfg)) as sc:
            mode = mode or _moving_mode(sc)
            info[key] = (sc, mode)
            for k, phase in enumerate((0.0, 1.0)):
                sc.show_mode(mode, animate=False, phase=phase)
                html = sc.save_html(out / f"{key}_{k}.html")
                jobs.append((key, k, html, out / f"{key}_{k}.png"))
    with ThreadPoolExecutor(max_workers=len(jobs)) as ex:
        imgs = list(ex.map(lambda j: screenshot(j[2], j[3]), jobs))
    return {(key, k): img for (key, k, _, _), img in zip(jobs, imgs)}, info, out


@pytest.mark.parametrize("key", ["allegro", "power", "human"])
def test_scene_is_not_blank(shots, key):
    imgs, _, _ = shots
    for k in (0, 1):
        img = imgs[key, k]
        assert img.shape == (900, 1200, 3)
        assert img.std() > 15, f"{key} frame {k}: picture looks blank (pixel std {img.std():.1f})"
        frac = content_fraction(img)
        assert frac > 0.02, f"{key} frame {k}: only {frac:.2%} of the pixels differ from the background"


@pytest.mark.parametrize("key", ["allegro", "power", "human"])
def test_two_animation_frames_differ(shots, key):
    imgs, info, _ = shots
    a, b = imgs[key, 0], imgs[key, 1]
    changed = float((np.abs(a - b).max(axis=2) > 40).mean())
    assert changed > 0.003, f"{key} ({info[key][1]}): frames at phase 0 and 1 differ in only {changed:.3%} of pixels"


def test_human_hand_colours_present(shots):
    """The human tripod shows skin-coloured phalanges / palm and the blue sphere, not just background."""
    imgs, _, out = shots
    img = imgs["human", 0]
    r, g, b = img[..., 0], img[..., 1], img[..., 2]
    skin = (r > 150) & (r > g + 15) & (g > b + 15)              # URDF skin / palm colours (0.87 0.72 0.6)
    assert skin.mean() > 0.01, f"only {skin.mean():.2%} skin-coloured pixels ({out})"
    orange = (r > 150) & (g > 50) & (g < 160) & (b < 90) & (r > g + 50)   # preload legend bar / arrows
    assert orange.sum() > 300
