"""Time of the friction cone programs of ``graspkit forces`` on the human hand (Clarabel).

    python benchmarks/forces.py [--repeat N]

Cases (the force model is built once, outside the timings):

* ``human_syngrasp_example`` (SynGrasp's example grasp, 5 hard fingers, 4 Santello synergies, no
  preload) with SynGrasp's example values μ = 0.8, fmin = 1 N, fmax = 30 N: SynGrasp minimises its
  barrier ``SGVcost`` with ``fminsearch`` (recorded: benchmarks/data/syngrasp_timings.json,
  ``fminsearch_demo``) and does not meet the cones; here one optimal solve certifies infeasibility.
  Also with 7 synergies (feasible).
* ``human_tripod`` (3 soft fingers, 2 synergies, 2 N squeeze), μ = 0.5, γ = 5 mm, fmax = 10 N.

Prints the median wall time [ms] of one ``optimal_command`` (build + Clarabel solve; target
≤ 2 ms), of Clarabel's own solve time, and of ``mu_star`` (bisection), and the ratio to SynGrasp's
recorded ``fminsearch`` time. Timings on a shared machine are noisy: compare ratios from one run.
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")   # before numpy is imported

import argparse
import json
import statistics
import time
import warnings
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]


def _problem(name: str, **changes):
    from graspkit.api import GraspProblem

    d = yaml.safe_load((ROOT / "configs" / f"{name}.yaml").read_text())
    for k, v in changes.items():
        if k == "count":
            d["synergies"]["count"] = v
        elif k == "torsion":
            d["torsional_friction"] = v
        else:
            d[k] = v
    return GraspProblem.from_dict(d, ROOT / "configs")


def _median_ms(fn, repeat: int) -> tuple[float, object]:
    out, times = None, []
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return 1e3 * statistics.median(times), out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=50)
    args = ap.parse_args()
    warnings.simplefilter("ignore")
    from graspkit.analysis.forces import mu_star, optimal_command
    from graspkit.grasp_forces import problem_force_model

    syn = json.loads((ROOT / "benchmarks" / "data" / "syngrasp_timings.json").read_text())
    t_fmin = 1e3 * syn["timings"]["fminsearch_demo"][0]
    cases = [
        ("human_syngrasp_example (4 syn., mu 0.8, fmin 1, fmax 30)", _problem("human_syngrasp_example"),
         dict(mu=0.8, fmin=1.0, fmax=30.0)),
        ("human_syngrasp_example (7 syn., mu 0.8, fmin 1, fmax 30)", _problem("human_syngrasp_example", count=7),
         dict(mu=0.8, fmin=1.0, fmax=30.0)),
        ("human_tripod (soft, mu 0.5, fmax 10)", _problem("human_tripod", torsion=0.005), dict(mu=0.5, fmax=10.0)),
    ]
    print(f"median of {args.repeat} runs, milliseconds; SynGrasp fminsearch on its example grasp: {t_fmin:.1f} ms")
    print(f"{'case':58s} {'optimal':>8s} {'clarabel':>9s} {'status':>10s} {'margin':>9s} {'mu_star':>8s} "
          f"{'mu*':>8s} {'fminsearch/optimal':>19s}")
    for label, g, kw in cases:
        fm = problem_force_model(g, kw["mu"], fmin=kw.get("fmin"), fmax=kw.get("fmax"))
        optimal_command(fm)                                  # warm-up
        t_opt, opt = _median_ms(lambda: optimal_command(fm), args.repeat)
        t_mu, ms = _median_ms(lambda: mu_star(fm), max(3, args.repeat // 10))
        margin = "—" if opt.margin is None else f"{opt.margin:.4g}"
        mus = "none" if ms.value is None else f"{ms.value:.4g}"
        print(f"{label:58s} {t_opt:8.3f} {1e3 * opt.solve_time:9.3f} {opt.status if opt.feasible else 'infeasible':>10s} "
              f"{margin:>9s} {t_mu:8.2f} {mus:>8s} {t_fmin / t_opt:19.0f}")


if __name__ == "__main__":
    main()
