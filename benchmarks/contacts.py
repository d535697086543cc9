"""Cost of loading a grasp against the number of contacts (issue #13: 1000 contacts took over 90 s).

Writes Allegro-tripod configurations with N hard-finger contacts (the three fingertips repeated,
points jittered by 1 mm), then times, in one run: reading + schema, building the grasp (hand, contact
frames, squeeze preload), linearize (kinematics, G, J, Q, U, stiffness checks) and the FGM
assembly; prints each stage in ms, the time per contact, and the ratio of the largest to the smallest
N per contact (1.0 = linear); then ``analyze`` of the same grasp (load, ``GraspProblem.analyze``,
JSON rendering) for every N up to ANALYZE_MAX (default 1000), with its per-contact ratio, and for N
up to DENSE_MAX (default 300) the same ``analyze`` with the former dense null space of the FGM
(``core.solve.SPARSE_MIN_ROWS`` raised) and the ratio of the two. Plain script:
``python benchmarks/contacts.py [N1,N2,...] [ANALYZE_MAX] [DENSE_MAX]``.

Where the time went before (graspkit 0.1 at commit 30e80a7): the SPD check of the c x c contact
stiffness ``K_c`` by one dense ``eigvalsh`` (cubic in the contacts, twice per load), the squeeze
projector ``I - G^+ G`` built as a c x c matrix, and the pure-Python YAML composer. Now ``K_c`` is
checked per diagonal block (one batched ``eigvalsh`` of 3x3 blocks), the projection is applied to
the vector, and YAML is composed by libyaml.

``analyze`` was cubic (profile at 300 contacts, commit ef0d046: 8.3 of 11.8 s in
``core.solve._null_space_from_inputs``, of it 6.7 s one dense ``eigvalsh`` of the 2738 x 2738 Gram of
the equilibrated FGM, 0.7 s its dense LU; 1.7 s the equilibration's block norms on dense ``|A|``
copies). Now, from 600 FGM rows, the rank of A is decided from ``s_min`` and ``s_max`` by Lanczos
on the sparse FGM and its null basis solved by a sparse LU, and the block norms are read from the
non-zeros. What still grows with c^2: the dense FGM itself (``build_fgm``, about 9c x 9c) and the
products over it (equilibrated copy, ``np.nonzero``), and the c x c matrices of the report (the
JSON rendering).
"""

import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import yaml

ROOT = Path(__file__).resolve().parents[1]


def write_config(n: int, folder: Path, seed: int = 0) -> Path:
    """``folder/many_N.yaml``: the Allegro tripod with ``n`` hard-finger contacts, the three base
    contacts repeated in their own frames (link frames: the points stay on the fingertips),
    jittered by 1 mm with ``numpy.random.default_rng(seed)``."""
    cfg = yaml.safe_load((ROOT / "configs" / "allegro_tripod.yaml").read_text())
    base = cfg["contacts"]
    rng = np.random.default_rng(seed)
    cfg["contacts"] = [{"name": f"c{i}", "link": base[i % 3]["link"],
                        "frame": base[i % 3].get("frame", "world"), "model": "hard_finger",
                        "point": (np.array(base[i % 3]["point"]) + rng.normal(scale=1e-3, size=3)).tolist(),
                        "normal": base[i % 3]["normal"]} for i in range(n)]
    cfg["actuation"] = "elastic"
    cfg.pop("synergies", None)
    p = folder / f"many_{n}.yaml"
    p.write_text(yaml.safe_dump(cfg))
    return p


def main(ns=(30, 100, 300, 1000), analyze_max: int = 1000, dense_max: int = 300) -> None:
    import os

    os.environ.setdefault("GRASPKIT_MAX_CONTACTS", str(max(ns)))
    from graspkit.api import load
    from graspkit.config.build import build_grasp
    from graspkit.config.schema import load_config
    from graspkit.core import solve
    from graspkit.core.fgm import build_fgm
    from graspkit.kinematics.grasp import linearize
    from graspkit.report.analysis import render

    per, per_an = {}, {}
    with tempfile.TemporaryDirectory() as d:
        load_config(write_config(3, Path(d)))                 # warm-up: imports, Hessian layout check
        load(write_config(3, Path(d))).analyze()
        for n in ns:
            p = write_config(n, Path(d))
            t = [time.perf_counter()]
            cfg = load_config(p)
            t.append(time.perf_counter())
            built = build_grasp(cfg, p)
            t.append(time.perf_counter())
            lin = linearize(built.grasp)
            t.append(time.perf_counter())
            A = build_fgm(lin, "elastic")
            t.append(time.perf_counter())
            ms = [1e3 * (b - a) for a, b in zip(t, t[1:])]
            per[n] = (t[3] - t[0]) / n
            print(f"{n:5d} contacts: read+schema {ms[0]:8.1f} ms  build {ms[1]:8.1f} ms  linearize {ms[2]:8.1f} ms  "
                  f"FGM {A.A.shape[0]}x{A.A.shape[1]} {ms[3]:8.1f} ms  | load per contact {1e3 * per[n]:.3f} ms")
            if n > analyze_max:
                continue
            # `graspkit analyze --format json` without the process start: load, analyze, render
            t = [time.perf_counter()]
            g = load(p)
            t.append(time.perf_counter())
            res = g.analyze()
            t.append(time.perf_counter())
            render(res.to_dict(), "json")
            t.append(time.perf_counter())
            ms = [1e3 * (b - a) for a, b in zip(t, t[1:])]
            per_an[n] = (t[2] - t[1]) / n
            line = (f"{'':5s}  analyze: load {ms[0]:8.1f} ms  analyze {ms[1]:9.1f} ms  json {ms[2]:8.1f} ms  "
                    f"| analyze per contact {1e3 * per_an[n]:.3f} ms")
            if n <= dense_max:       # the same analyze with the dense null space (the former path)
                g = load(p)
                keep, solve.SPARSE_MIN_ROWS = solve.SPARSE_MIN_ROWS, 1 << 62
                try:
                    t0 = time.perf_counter()
                    g.analyze()
                    dense = time.perf_counter() - t0
                finally:
                    solve.SPARSE_MIN_ROWS = keep
                line += f"  | dense null space {1e3 * dense:9.1f} ms (x{dense / (t[2] - t[1]):.1f})"
            print(line)
    lo, hi = min(ns), max(ns)
    print(f"per-contact time of load (read+build+linearize), {hi} vs {lo} contacts: x{per[hi] / per[lo]:.2f} "
          "(1.0 = linear)")
    if len(per_an) > 1:
        lo, hi = min(per_an), max(per_an)
        print(f"per-contact time of analyze, {hi} vs {lo} contacts: x{per_an[hi] / per_an[lo]:.2f} "
              f"(1.0 = linear, {hi / lo:.0f} = quadratic)")


if __name__ == "__main__":
    main(tuple(int(x) for x in sys.argv[1].split(",")) if len(sys.argv) > 1 else (30, 100, 300, 1000),
         int(sys.argv[2]) if len(sys.argv) > 2 else 1000, int(sys.argv[3]) if len(sys.argv) > 3 else 300)
