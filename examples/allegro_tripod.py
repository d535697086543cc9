"""The Python API on a real hand: the Allegro right hand holding a sphere with three fingertips.

    python examples/allegro_tripod.py            # analysis, a synergy response, the grasp stiffness
    python examples/allegro_tripod.py --design   # recompute the contact placement used by the config

The config (configs/allegro_tripod.yaml) uses hard-finger contacts at the thumb, index and middle
fingertip origins, normals toward the sphere centre, a 2 N squeeze and two soft synergies
("close_all" and "thumb_opposition").
"""

from __future__ import annotations

import sys
import warnings
from pathlib import Path

import numpy as np

import graspkit

CONFIG = Path(__file__).resolve().parents[1] / "configs" / "allegro_tripod.yaml"
TIPS = {"thumb": "link_15.0_tip", "index": "link_3.0_tip", "middle": "link_7.0_tip"}


def design() -> None:
    """Fingertip positions at the config's joint values, the sphere through them, the normals."""
    from graspkit.config.schema import load_config
    from graspkit.kinematics.hand import Hand

    cfg = load_config(CONFIG)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")          # missing meshes: display only
        hand = Hand.load(cfg.hand)
    print("limit warnings:", hand.set_configuration(cfg.joints) or "none")
    P = np.round([hand.link_placement(link)[:3, 3] for link in TIPS.values()], 5)
    a, b = P[1] - P[0], P[2] - P[0]
    n = np.cross(a, b)
    centre = P[0] + (np.cross(n, a) * b.dot(b) + np.cross(b, n) * a.dot(a)) / (2 * n.dot(n))
    centre = np.round(centre, 5)
    print("sphere centre [m]:", centre.tolist(), " radius [m]:", np.round(np.linalg.norm(P - centre, axis=1), 5).tolist())
    for (name, link), p in zip(TIPS.items(), P):
        nrm = (centre - p) / np.linalg.norm(centre - p)
        print(f"  {name:7s} {link:14s} point {p.tolist()}  normal {np.round(nrm, 4).tolist()}")


def main() -> int:
    if "--design" in sys.argv:
        design()
        return 0
    g = graspkit.load(CONFIG)
    print(g)
    lin = g.linearization
    print(f"c = {lin.c} contact force components, nq = {lin.nq} joints, ns = {lin.ns} synergies")
    res = g.analyze()
    d = res.to_dict()
    print(f"FGM {d['fgm']['shape'][0]}x{d['fgm']['shape'][1]}, nullity {d['fgm']['nullity']}, "
          f"inputs {d['fgm']['inputs']}")
    print(f"rank G = {d['ranks']['G']['rank']} (margin x{d['ranks']['G']['margin']:.3g}), "
          f"rank J = {d['ranks']['J']['rank']} (margin x{d['ranks']['J']['margin']:.3g})")
    print(f"controllable internal forces: {d['internal_forces']['dim']}")
    print("subspaces:", {k: v["dim"] for k, v in d["subspaces"].items()})
    ev = np.asarray(d["stiffness_eigen"]["values"])
    print("grasp stiffness eigenvalues (symmetric part):", np.array2string(ev, precision=4))
    print(f"preload balance |G f + w| = {d['preload']['balance_error']:.2g}")

    # what does each synergy do to the contact forces and to the object?
    for k, name in enumerate(g.built.synergy_names):
        ds = np.zeros(lin.ns)
        ds[k] = 0.1
        r = g.respond(sigma_r=ds)
        print(f"d sigma_r[{name}] = 0.1: |df| = {np.linalg.norm(r['f']):.4f} N, "
              f"du = {np.array2string(r['u'], precision=4, suppress_small=True)}")
    # grasp stiffness by Find-X with u as input: the wrench needed to push the sphere 1 mm along x
    r = g.respond(inputs=["u", "sigma_r"], u=[0.001, 0, 0, 0, 0, 0])
    print("wrench for du_x = 1 mm:", np.array2string(r["w"], precision=4, suppress_small=True))
    print()
    print(res)        # the full rich report
    return 0


if __name__ == "__main__":
    sys.exit(main())
