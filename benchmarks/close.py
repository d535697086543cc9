"""Time of `graspkit close` on the Allegro tripod, and of contact detection at fixed joints.

    python benchmarks/close.py [--repeat N]

* closing: :func:`graspkit.kinematics.closing.close_hand` from the open posture of
  ``configs/open/allegro_tripod.yaml`` along its synergy 1 until the three fingertip spheres touch
  (freeze mode, steps of 0.02 rad, refined to a gap below 1e-10 m); target <= 10 ms. The config,
  URDF and collision geometry are loaded once, outside the timing (the whole command, Python
  start-up included, is timed too, for reference).
* detection: the three contacts' nearest point pairs and normals at the closed joints
  (:func:`graspkit.kinematics.geometry.nearest_pairs`: one forward kinematics + 3 coal distances);
  target <= 1 ms.

Prints medians (milliseconds) and their ratio to the targets. BLAS threads are limited to one.
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")   # before numpy is imported

import argparse
import statistics
import subprocess
import sys
import time
import warnings
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CONFIG = ROOT / "configs" / "open" / "allegro_tripod.yaml"


def median_ms(fn, repeat: int) -> float:
    fn()                                   # warm-up
    ts = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t0)
    return 1e3 * statistics.median(ts)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=50)
    args = ap.parse_args()
    sys.path.insert(0, str(ROOT))
    from graspkit.config.build import _synergies, load_hand, set_joints
    from graspkit.config.geometry import build_scene
    from graspkit.config.schema import load_config
    from graspkit.kinematics.closing import close_hand, closing_direction
    from graspkit.kinematics.geometry import nearest_pairs

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        cfg = load_config(CONFIG)
        base = CONFIG.parent
        hand, _ = load_hand(cfg, base, str(CONFIG))
        set_joints(cfg, hand, str(CONFIG))
        scene = build_scene(cfg, hand, base, str(CONFIG), need_object=True)
        S, _, _ = _synergies(cfg, hand, base, str(CONFIG))
    d = closing_direction(S, cfg.closing.synergy)
    links = {c.name: c.link for c in cfg.contacts}
    z0 = hand.z.copy()
    res = close_hand(scene.hand, scene.obj, links, z0, d)
    t_close = median_ms(lambda: close_hand(scene.hand, scene.obj, links, z0, d), args.repeat)
    q = hand.full_q(res.z)
    t_detect = median_ms(lambda: nearest_pairs(scene.hand, list(links.values()), scene.obj, q), args.repeat * 20)
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-m", "graspkit", "close", str(CONFIG), "--format", "json"], cwd=ROOT, env=env,
                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, check=True)
    t_cmd = 1e3 * (time.perf_counter() - t0)
    print(f"Allegro tripod ({CONFIG.relative_to(ROOT)}), {len(links)} contacts, {res.evaluations} gap "
          f"evaluations per closing, gaps {', '.join(f'{p.gap:.1e}' for p in res.contacts.values())} m")
    print(f"{'stage':34s} {'median [ms]':>12s} {'target [ms]':>12s} {'ratio':>7s}")
    for label, t, target in (("closing (close_hand)", t_close, 10.0), ("contact detection at fixed joints", t_detect, 1.0)):
        print(f"{label:34s} {t:12.3f} {target:12.1f} {t / target:7.3f}")
    print(f"{'whole command (one run, start-up)':34s} {t_cmd:12.1f}")


if __name__ == "__main__":
    main()
