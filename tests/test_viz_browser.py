"""Browser tests of the MeshCat scenes: static pages rendered by headless Chromium.

Each scene is exported at two phases of one mode (static pages, no animation), both pages are
screenshot in parallel, and the test asserts that the picture is not blank (pixel spread and
fraction of non-background pixels) and that the two frames differ (joints and object moved).
The page panel (issue #16): the legend after the page's scripts names the mode on screen (the
default, and one chosen with ``#mode=``), choosing a mode changes the picture, and the object
(found as the pixels that change when it is hidden, ``#hide=object``) lies inside the frame.
Scenes: the Allegro tripod (meshes), the paper's planar power grasp, and the SynGrasp human hand
tripod (issue #9: capsule / box visuals, 0.1 m scale, the first synergy's Find-X response).
"""

import html as html_lib
import os
import re
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
import pytest

from browser import CHROMIUM, content_box, content_fraction, dump_dom, screenshot

ROOT = Path(__file__).resolve().parents[1]
if CHROMIUM is None and os.environ.get("GRASPKIT_REQUIRE_BROWSER"):     # .ci/run: must run, not skip
    raise RuntimeError("GRASPKIT_REQUIRE_BROWSER is set but no chromium / chromium-browser / google-chrome is on PATH")

pytestmark = [pytest.mark.browser,
              pytest.mark.skipif(CHROMIUM is None, reason="headless Chromium not installed")]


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


# the page panel: legend, selector, framing -----------------------------------------------------------
SCENES = (("allegro", "configs/allegro_tripod.yaml"), ("power", "configs/paper_power.yaml"),
          ("human", "configs/human_tripod.yaml"))


@pytest.fixture(scope="module")
def panel_pages(tmp_path_factory):
    """One static page per scene (its first mode shown), screenshot with ``#mode=none``, with the
    object hidden too, and with the second mode chosen; its DOM read with and without ``#mode=``."""
    import graspkit
    from graspkit.viz import GraspScene

    out = tmp_path_factory.mktemp("viz_panel")
    info, shots, doms = {}, [], []
    for key, cfg in SCENES:
        with GraspScene(graspkit.load(ROOT / cfg)) as sc:
            names = list(sc.modes)
            sc.show_mode(names[0])
            page = sc.save_html(out / f"{key}.html")
            info[key] = (page, names, {n: m.label for n, m in sc.modes.items()})
        for tag, frag in (("none", "#mode=none"), ("noobj", "#mode=none&hide=object"), ("other", f"#mode={names[1]}")):
            shots.append((key, tag, page, frag))
        doms += [(key, "default", page, ""), (key, "other", page, f"#mode={names[1]}")]
    with ThreadPoolExecutor(max_workers=4) as ex:
        imgs = list(ex.map(lambda j: screenshot(j[2], out / f"{j[0]}_{j[1]}.png", fragment=j[3]), shots))
        texts = list(ex.map(lambda j: dump_dom(j[2], fragment=j[3]), doms))
    return (info, {(k, t): im for (k, t, _, _), im in zip(shots, imgs)},
            {(k, t): d for (k, t, _, _), d in zip(doms, texts)}, out)


def _legend(dom: str) -> str:
    m = re.search(r'<div id="graspkit-legend"[^>]*>(.*?)</div>', dom, re.S)
    assert m, "no legend in the page"
    return html_lib.unescape(m.group(1))


@pytest.mark.parametrize("key", [k for k, _ in SCENES])
def test_legend_names_the_shown_mode(panel_pages, key):
    info, _, doms, _ = panel_pages
    _, names, labels = info[key]
    first, second = _legend(doms[key, "default"]), _legend(doms[key, "other"])
    assert labels[names[0]] in first and f"{names[0]} (1 of {len(names)})" in first
    assert labels[names[1]] in second and f"{names[1]} (2 of {len(names)})" in second
    assert len(second.splitlines()) <= 4                          # a short legend, not a wall of text
    assert "orange: preload" in second and "violet: δf" in second
    sel = re.search(r'<select id="graspkit-mode"[^>]*>(.*?)</select>', doms[key, "other"], re.S).group(1)
    assert sel.count("<option") == len(names) + 2                  # every mode, scene only, all in sequence


@pytest.mark.parametrize("key", [k for k, _ in SCENES])
def test_selector_changes_the_picture(panel_pages, key):
    _, imgs, _, out = panel_pages
    a, b = imgs[key, "none"], imgs[key, "other"]
    changed = float((np.abs(a - b).max(axis=2) > 40).mean())
    assert changed > 0.003, f"{key}: choosing a mode changed {changed:.3%} of the pixels ({out})"


@pytest.mark.parametrize("key", [k for k, _ in SCENES])
def test_object_inside_the_frame(panel_pages, key):
    _, imgs, _, out = panel_pages
    a, b = imgs[key, "none"], imgs[key, "noobj"]
    mask = np.abs(a - b).max(axis=2) > 12                        # the pixels the object covers
    frac = float(mask.mean())
    assert 0.02 < frac < 0.7, f"{key}: the object covers {frac:.1%} of the view ({out})"
    x0, y0, x1, y1 = content_box(a, mask)
    H, W = mask.shape
    assert x0 > 0.02 * W and x1 < 0.98 * W and y0 > 0.02 * H and y1 < 0.98 * H, (key, (x0, y0, x1, y1))
    assert content_fraction(a) > 0.05


def test_sequence_legend_names_the_mode_on_screen(panel_pages):
    """``#mode=all``: the page plays the modes in turn and the legend names the one on screen."""
    info, _, _, _ = panel_pages
    page, names, labels = info["power"]
    first = _legend(dump_dom(page, fragment="#mode=all", budget_ms=500)).splitlines()
    later = _legend(dump_dom(page, fragment="#mode=all", budget_ms=6000)).splitlines()
    assert len(first) == len(later) == 4
    assert first[0] == f"{labels[names[0]]} — {names[0]} (1 of {len(names)}) · all modes in sequence"
    k = int(re.search(r"\((\d+) of ", later[0]).group(1))
    assert k > 1 and later[0].startswith(labels[names[k - 1]]) and later[0].endswith("· all modes in sequence")
