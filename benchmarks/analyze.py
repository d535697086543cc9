"""Median time of a full analysis, split by stage, on the paper cases and the Allegro tripod.

    python benchmarks/analyze.py [--repeat N]

Times ``graspkit.load(path).analyze()`` itself, by the stages it records in
``GraspProblem.timings``: load (YAML + schema + hand URDF + contacts + preload check), linearize
(G, J, Q, U with Pinocchio Hessians), fgm (assembly + equilibrated rank decision), properties (§4,
including the canonical form A_d^-1 A_i of eq. 46: internal forces, compliance, stiffness),
subspaces (decomposition (56) by SVD: dims, margins, warnings); total is the wall time of the
whole call, ranks of G and J included. Prints a plain table (milliseconds). The report dictionary
(``to_dict()``: JSON-ready, with the SVD / RREF cross-check of the subspaces) is built on first
use; its time is printed after the targets, with analyze + to_dict (what ``graspkit analyze``
computes before rendering).

The column ``analyze`` is ``total - load``. Then the SynGrasp comparison (issue #9): SynGrasp 2.2's recorded Octave timings for its example
grasp on the paradigmatic hand (benchmarks/data/syngrasp_timings.json) beside graspkit's median on
the same grasp (configs/human_syngrasp_example.yaml), "from a loaded model": the URDF is parsed
once; each run linearises (contacts, G, J, Q, U), assembles the FGM, and computes what SynGrasp's
analysis gives (the input-output maps of the canonical form, grasp compliance and stiffness, the
controllable internal forces, and the rigid-body motions = kinematic + redundant subspaces).

Last, the issue #14 targets on that grasp with their ratios (target / measured: >= 1 meets it):
the SynGrasp-equivalent analysis (<= 0.5 ms, i.e. >= 4x SynGrasp's 1.96 ms), the full analyze
(<= 2 ms) and the config load (<= 3 ms), with the largest single items inside the full analyze
(the FGM's rank decision, the null basis, the SVDs; timed in separate runs); beside the load, the same load with the per-process caches
emptied and the full YAML reader (what every load cost before them).

BLAS threads are limited to one (the matrices are small: threads only add overhead on 2 cores).
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")   # before numpy is imported
if "OPENBLAS_CORETYPE" in os.environ:                # a workaround for old OpenBLAS builds: it slows a
    os.environ.pop("OPENBLAS_CORETYPE")              # current numpy; unset (with L2_SIZE) in this
    os.environ.pop("OPENBLAS_L2_SIZE", None)         # process only, never in tests or CI

import argparse
import json
import statistics
import time
import warnings
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CASES = ["paper_precision", "paper_precision_synergy", "paper_power", "paper_power_synergy", "allegro_tripod",
         "human_syngrasp_example", "human_tripod"]
STAGES = ["load", "linearize", "fgm", "properties", "subspaces", "analyze", "total"]
#: issue #14 targets, milliseconds (SynGrasp-equivalent analysis, full analyze, config load)
TARGETS = {"syngrasp": 0.5, "analyze": 2.0, "load": 3.0}


def one(path: Path, report: bool = False) -> dict:
    """Stage timings of ``load(path).analyze()`` (seconds); with ``report`` also ``report``: the
    first ``to_dict()`` of the result (the JSON-ready report, built on first use)."""
    from graspkit.api import load

    t0 = time.perf_counter()
    g = load(path)
    g.linearization
    a = g.analyze()
    total = time.perf_counter() - t0
    out = {**{s: g.timings[s] for s in STAGES[:-2]}, "analyze": total - g.timings["load"], "total": total}
    if report:
        t1 = time.perf_counter()
        a.to_dict()
        out["report"] = time.perf_counter() - t1
    return out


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
    meds = {}
    for case in CASES:
        runs = [one(ROOT / "configs" / f"{case}.yaml") for _ in range(args.repeat)]
        meds[case] = med = {s: statistics.median(r[s] for r in runs) * 1e3 for s in STAGES}
        print(f"{case:26s}" + "".join(f"{med[s]:11.2f}" for s in STAGES))
    print("(analyze = total - load: linearize + FGM + properties + subspaces + ranks of G, J; the report dict is "
          "built on first use, timed below)")
    same, rich = syngrasp_comparison(args.repeat)
    # the issue #14 targets on SynGrasp's grasp, in this run
    case = ROOT / "configs" / "human_syngrasp_example.yaml"
    runs = [one(case, report=True) for _ in range(max(args.repeat, 25))]
    analyze = statistics.median(r["analyze"] for r in runs) * 1e3
    load = statistics.median(r["load"] for r in runs) * 1e3
    report = statistics.median(r["report"] for r in runs) * 1e3
    with_report = statistics.median(r["analyze"] + r["report"] for r in runs) * 1e3
    stages = {s: statistics.median(r[s] for r in runs) * 1e3 for s in STAGES[1:5]}
    ref = json.loads((ROOT / "benchmarks" / "data" / "syngrasp_timings.json").read_text())["timings"]
    print()
    print("targets (issue #14), human_syngrasp_example, medians of this run:")
    print(f"  SynGrasp-equivalent analysis  {same:8.3f} ms  target {TARGETS['syngrasp']:.2f} ms "
          f"(ratio {TARGETS['syngrasp'] / same:.2f}); SynGrasp analysis / graspkit = "
          f"{ref['analysis'][1] * 1e3 / same:.2f}x (target >= 4x)")
    print(f"  with the decomposition (56)   {rich:8.3f} ms")
    print(f"  full analyze (analyze column) {analyze:8.3f} ms  target {TARGETS['analyze']:.2f} ms "
          f"(ratio {TARGETS['analyze'] / analyze:.2f})")
    other = statistics.median(r["analyze"] - sum(r[s] for s in STAGES[1:5]) for r in runs) * 1e3
    fast = sorted(r["analyze"] for r in runs)[len(runs) // 10] * 1e3
    print("  where the full analyze goes:  " + ", ".join(f"{k} {v:.3f}" for k, v in stages.items())
          + f", other (ranks of G and J, orchestration) {other:.3f} ms (medians per stage); the fastest "
          f"tenth of the runs {fast:.3f} ms (the rest: this machine's noise)")
    fresh, shared = fresh_plan_runs(case, max(args.repeat, 25))
    print(f"  full analyze, a new linearize plan for each load {fresh:8.3f} ms (the plans' memo emptied: the first "
          f"load of a hand + contact layout) against {shared:8.3f} ms with the plan's structure shared "
          f"(alternated in this run; the analyze column's case)")
    inner = fgm_split(case, max(args.repeat, 25))
    print("  inside those stages (medians, separate runs): " + ", ".join(f"{k} {v:.3f}" for k, v in inner.items())
          + " ms")
    print(f"  the report dict (first to_dict(): JSON-ready conversion + SVD/RREF cross-check of the "
          f"subspaces) {report:8.3f} ms; analyze + to_dict {with_report:8.3f} ms")
    print(f"  config load                   {load:8.3f} ms  target {TARGETS['load']:.2f} ms "
          f"(ratio {TARGETS['load'] / load:.2f})")
    cold = statistics.median(cold_load(case) for _ in range(max(args.repeat, 25))) * 1e3
    print(f"  config load without the caches{cold:8.3f} ms  (URDF, synergy CSV parsed and collision geometry built again, the full "
          f"YAML reader; the first load of a file in a process): the caches and the one-pass reader give "
          f"{cold / load:.2f}x")


def fresh_plan_runs(path: Path, n: int) -> tuple[float, float]:
    """Medians (ms) of the analyze column of ``one(path)`` with the linearize plans' memo
    (``graspkit.kinematics.grasp._PLANS``) emptied before each load, and without, alternated."""
    from graspkit.kinematics import grasp

    fresh, shared = [], []
    for _ in range(n):
        grasp._PLANS.clear()
        fresh.append(one(path)["analyze"])
        shared.append(one(path)["analyze"])
    return statistics.median(fresh) * 1e3, statistics.median(shared) * 1e3


def fgm_split(path: Path, n: int) -> dict:
    """Medians (ms) of the largest single items inside the fgm and subspaces stages of ``one(path)``,
    timed by wrapping them: the rank decision of the equilibrated FGM (extreme eigenvalues of its
    Gram: dsyrk, dsytrd, two dstebz), the null basis from the canonical form (thin QR of
    [-C~; I]), the SVDs of the subspace closures and directions (all of core.lapack.svd's calls,
    the §4 ranges included)."""
    from graspkit.core import lapack, solve

    names = {"rank decision of A (Gram eigenvalues)": (solve, "_extreme_gram_eigenvalues"),
             "null basis (QR)": (solve, "_basis_from_inputs"),
             "lapack.svd calls": (lapack, "svd")}
    acc: dict = {}
    saved = []

    def timed(key, f):
        def w(*a, **k):
            t0 = time.perf_counter()
            try:
                return f(*a, **k)
            finally:
                acc[key] = acc.get(key, 0.0) + time.perf_counter() - t0
        return w

    for key, (mod, name) in names.items():
        saved.append((mod, name, getattr(mod, name)))
        setattr(mod, name, timed(key, getattr(mod, name)))
    per = {k: [] for k in names}
    try:
        for _ in range(n):
            acc.clear()
            one(path)
            for k in names:
                per[k].append(acc.get(k, 0.0))
    finally:
        for mod, name, f in saved:
            setattr(mod, name, f)
    return {k: statistics.median(v) * 1e3 for k, v in per.items()}


def cold_load(path: Path) -> float:
    """Seconds of ``graspkit.load(path)`` with the per-process caches emptied (parsed URDFs, URDF
    collision geometry, synergy CSV files) and the full YAML reader instead of the one-pass one: the load as before
    issue #14's caching, in this run."""
    from graspkit.config import files
    from graspkit.io import yaml_reader
    from graspkit.kinematics import geometry, hand
    from graspkit.api import load

    hand._URDF_CACHE.clear()
    geometry._URDF_GEOMETRY.clear()
    files._READ.clear()
    fast, yaml_reader.loads_yaml = yaml_reader.loads_yaml, yaml_reader.loads_yaml_full
    try:
        return load(path).timings["load"]
    finally:
        yaml_reader.loads_yaml = fast


def syngrasp_analysis(problem, *, subspaces: bool, stages: dict | None = None) -> float:
    """Seconds for SynGrasp's analysis of a loaded model: linearize, FGM, canonical form (the maps
    V, P, Q, T, Y of SGquasistaticMaps), grasp compliance and stiffness (SGgraspStiffness), the
    controllable internal forces (ima P) and the rigid-body motions (ker P = n_sigma - rank R_f);
    with ``subspaces`` also graspkit's full decomposition (56), which SynGrasp does not have."""
    from graspkit.core.fgm import build_fgm
    from graspkit.kinematics.grasp import linearize
    from graspkit.analysis.properties import grasp_properties
    from graspkit.analysis.subspaces import decompose

    t0 = time.perf_counter()
    lin = linearize(problem.grasp)
    ta = time.perf_counter()
    system = build_fgm(lin, "soft_synergy")
    tb = time.perf_counter()
    props = grasp_properties(system, rtol=problem.rtol)
    tc = time.perf_counter()
    rigid_body = lin.ns - props.internal_decision.rank
    if subspaces:
        dims = decompose(system, rtol=problem.rtol).dims
        rigid_body = dims["kinematic"] + dims["redundant"]
    t1 = time.perf_counter()
    assert props.internal_forces.shape[1] == 4 and rigid_body == 0
    if stages is not None:                  # seconds per stage (issue #14 profile)
        for k, v in (("linearize", ta - t0), ("build_fgm", tb - ta), ("grasp_properties", tc - tb)):
            stages.setdefault(k, []).append(v)
    return t1 - t0


def syngrasp_comparison(repeat: int) -> tuple[float, float]:
    from graspkit.api import load

    ref = json.loads((ROOT / "benchmarks" / "data" / "syngrasp_timings.json").read_text())["timings"]
    problem = load(ROOT / "configs" / "human_syngrasp_example.yaml")
    n = max(repeat, 25)
    same, rich, stages = [], [], {}
    for flag, acc in ((False, same), (True, rich)):
        syngrasp_analysis(problem, subspaces=flag)                       # warm-up
        acc.extend(syngrasp_analysis(problem, subspaces=flag, stages=None if flag else stages) for _ in range(n))
    same, rich = statistics.median(same), statistics.median(rich)
    full, analysis = ref["full"][1], ref["analysis"][1]
    print()
    print("SynGrasp paradigmatic-hand example, median times (SynGrasp 2.2 in Octave: recorded; graspkit: measured)")
    print(f"  SynGrasp full (build the grasp + analysis)                    {full * 1e3:8.2f} ms")
    print(f"  SynGrasp analysis only (maps, stiffness, internal forces, rb) {analysis * 1e3:8.2f} ms")
    print(f"  graspkit, same analysis from the loaded model (linearize + FGM + canonical form + properties)"
          f" {same * 1e3:8.2f} ms  -> SynGrasp full / graspkit = {full / same:.1f}x")
    print(f"  graspkit, with the task-subspace decomposition as well                                     "
          f" {rich * 1e3:8.2f} ms  -> SynGrasp full / graspkit = {full / rich:.1f}x")
    print(f"  SynGrasp analysis only / graspkit same analysis = {analysis / same:.2f}x")
    print("  graspkit same analysis by stage (medians): " + ", ".join(
        f"{k} {statistics.median(v) * 1e3:.3f} ms" for k, v in stages.items())
        + " (grasp_properties: canonical form App. D, equilibration, ranks of R_f, R_u, C_g, K_g)")
    warm = warm_stages(problem)
    print("  graspkit same analysis, each stage repeated alone (warm caches; medians of 300 calls, a new FGM for each "
          "grasp_properties, whose equilibration is kept per FGM): " + ", ".join(
        f"{k} {v * 1e3:.3f} ms" for k, v in warm.items()) + f"; sum {sum(warm.values()) * 1e3:.3f} ms (the analysis in "
        f"sequence also pays refilling the caches each stage's code and data need)")
    pre = preloaded_problem(problem)
    syngrasp_analysis(pre, subspaces=False)                               # warm-up (its plan)
    loaded = statistics.median(syngrasp_analysis(pre, subspaces=False) for _ in range(n))
    print(f"  graspkit same analysis with a preload on the same contacts (linearize's general path: kinematic "
          f"Hessians, Q, U; the example has no preload, so Q = U = 0 without them) {loaded * 1e3:8.2f} ms")
    return same * 1e3, rich * 1e3


def preloaded_problem(problem):
    """``problem``'s grasp and rtol with a preload: 0.1 N along each contact normal (the ``fz``
    components), for the timing of linearize's general path."""
    import dataclasses
    import types

    import numpy as np

    g = problem.grasp
    f = np.zeros(g.c)
    a = 0
    for ct in g.contacts:
        f[a + min(2, ct.size - 1)] = 0.1
        a += ct.size
    return types.SimpleNamespace(grasp=dataclasses.replace(g, preload=f), rtol=problem.rtol)


def warm_stages(problem, number: int = 300) -> dict:
    """Seconds per call of each stage of :func:`syngrasp_analysis` repeated alone: the median of
    ``number`` single calls after 20 unmeasured ones (as the medians in sequence; a new FGM for each
    ``grasp_properties``, whose equilibration is kept per FGM)."""
    from graspkit.analysis.properties import grasp_properties
    from graspkit.core.fgm import build_fgm
    from graspkit.kinematics.grasp import linearize

    lin = linearize(problem.grasp)
    rtol = problem.rtol
    systems = [build_fgm(lin, "soft_synergy") for _ in range(number + 20)]
    calls = {"linearize": lambda i: linearize(problem.grasp), "build_fgm": lambda i: build_fgm(lin, "soft_synergy"),
             "grasp_properties": lambda i: grasp_properties(systems[i], rtol=rtol)}
    out = {}
    for name, f in calls.items():
        times = []
        for i in range(number + 20):
            t0 = time.perf_counter()
            f(i)
            times.append(time.perf_counter() - t0)
        out[name] = statistics.median(times[20:])
    return out


if __name__ == "__main__":
    main()
