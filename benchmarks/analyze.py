"""Median time of a full analysis, split by stage, on the paper cases and the Allegro tripod.

    python benchmarks/analyze.py [--repeat N]

Stages: load (YAML + schema + hand URDF + contacts + preload check), linearize (G, J, Q, U with
Pinocchio Hessians), fgm (assembly + equilibrated rank decision), canonical (A_d^-1 A_i, eq. 46),
properties (§4: internal forces, compliance, stiffness), subspaces (decomposition (56), SVD and
RREF). Prints a plain table (milliseconds).
"""

from __future__ import annotations

import argparse
import statistics
import time
import warnings
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CASES = ["paper_precision", "paper_precision_synergy", "paper_power", "paper_power_synergy", "allegro_tripod"]
STAGES = ["load", "linearize", "fgm", "canonical", "properties", "subspaces", "total"]


def one(path: Path) -> dict:
    from graspkit.api import _subspaces, load
    from graspkit.grasp import linearize
    from graspkit.properties import grasp_properties
    from graspkit.solve import canonical_form, solution_space

    t = {}
    t0 = time.perf_counter()
    g = load(path)
    t1 = time.perf_counter()
    lin = linearize(g.grasp)
    g.__dict__["linearization"] = lin
    t2 = time.perf_counter()
    system = g.system()
    solution_space(system, g.rtol)
    t3 = time.perf_counter()
    canonical_form(system)
    t4 = time.perf_counter()
    grasp_properties(system, rtol=g.rtol)
    t5 = time.perf_counter()
    _subspaces(system, g.rtol)
    t6 = time.perf_counter()
    t.update(load=t1 - t0, linearize=t2 - t1, fgm=t3 - t2, canonical=t4 - t3, properties=t5 - t4,
             subspaces=t6 - t5, total=t6 - t0)
    return t


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=7)
    args = ap.parse_args()
    warnings.simplefilter("ignore")
    import graspkit  # noqa: F401  (imports outside the timings)

    one(ROOT / "configs" / "paper_precision.yaml")      # warm-up (imports, Hessian layout check)
    print(f"median of {args.repeat} runs, milliseconds")
    head = f"{'case':26s}" + "".join(f"{s:>11s}" for s in STAGES)
    print(head)
    print("-" * len(head))
    for case in CASES:
        runs = [one(ROOT / "configs" / f"{case}.yaml") for _ in range(args.repeat)]
        med = {s: statistics.median(r[s] for r in runs) * 1e3 for s in STAGES}
        print(f"{case:26s}" + "".join(f"{med[s]:11.2f}" for s in STAGES))


if __name__ == "__main__":
    main()
