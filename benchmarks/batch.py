"""Benchmark of ``graspkit batch``: fast path vs the full FGM path per candidate.

Allegro tripod (configs/allegro_tripod.yaml), n_sigma = 2, N random candidates (default 100,000)
through the fast path (graspkit.batch.engine.run_batch, chunks of DEFAULT_CHUNK = 1000, table kept in memory, no file),
and the full path (build_fgm -> subspaces.decompose -> Find-X per candidate) on a subset (default
200). The two are checked to agree on that subset and on a family of candidates built to cross the
tolerance (a second synergy fading through it: rank S and five subspaces change dimension inside
it). In the same run, one chunk through the certified fast path (graspkit.batch.fast.evaluate_fast)
and through the former fast path (evaluate_fast_exact, now only its fallback): CPU time, median
of repeats, and their ratio. ``--profile``: where the certified path's time goes (CPU time per
line of graspkit.batch.fast._evaluate_certified, top lines). ``--against REF``: the same chunk through
the fast path of a git ref (its graspkit/batch/fast.py), interleaved with this tree's. The LAST line is ``speedup: X``
(throughput ratio fast / full).

    python3 benchmarks/batch.py [--n 100000] [--full 200] [--chunk 1000] [--dask-workers 0] [--profile]
                                [--against main]
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")   # before numpy is imported (as benchmarks/analyze.py)
if "OPENBLAS_CORETYPE" in os.environ:                # old-OpenBLAS workaround that slows a current
    os.environ.pop("OPENBLAS_CORETYPE")              # numpy: unset in this process only
    os.environ.pop("OPENBLAS_L2_SIZE", None)

import argparse
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
TARGET = 100_000                                     # candidates/s (issue #14)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=100_000, help="candidates for the fast path")
    ap.add_argument("--full", type=int, default=200, help="candidates for the full path (subset)")
    ap.add_argument("--chunk", type=int, default=1000)
    ap.add_argument("--dask-workers", type=int, default=0, help="also time the Dask engine (LocalCluster)")
    ap.add_argument("--config", default=str(ROOT / "configs" / "allegro_tripod.yaml"))
    ap.add_argument("--profile", action="store_true", help="CPU time per line of the certified path")
    ap.add_argument("--against", metavar="REF", help="also time graspkit/batch/fast.py of this git ref (e.g. "
                    "main) on the same chunk, interleaved with this tree's (old vs new in one process)")
    args = ap.parse_args()

    from graspkit.batch.candidates import Candidates
    from graspkit.batch.engine import run_batch, run_batch_dask
    from graspkit.batch import fast as fastmod
    from graspkit.batch.fast import DIM_COLUMNS, evaluate_fast, evaluate_fast_exact, precompute
    from graspkit.batch.reference import evaluate_full_batch
    from graspkit.api import load
    from graspkit.core.fgm import build_fgm
    from graspkit.analysis.subspaces import decompose, scaled_null_space

    t = time.perf_counter()
    lin = load(args.config).linearization
    print(f"grasp: {args.config} (c={lin.c}, nq={lin.nq}, nw={lin.nw}); loaded in {time.perf_counter() - t:.2f} s")
    rng = np.random.default_rng(0)
    S = rng.standard_normal((args.n, lin.nq, 2))
    cands = Candidates(S)

    t = time.perf_counter()
    pre = precompute(lin, 2)
    t_pre = time.perf_counter() - t
    # stage timing of the fast path on one chunk
    n1 = min(args.chunk, args.n)
    t = time.perf_counter()
    evaluate_fast(pre, S[:n1])
    t_chunk = time.perf_counter() - t
    t = time.perf_counter()
    c0 = time.process_time()
    res = run_batch([("allegro_tripod", lin)], cands, chunk=args.chunk, progress=False)
    t_fast = time.perf_counter() - t
    c_fast = time.process_time() - c0
    rate_fast = args.n / t_fast
    print(f"fast path: precompute {t_pre * 1e3:.1f} ms; {args.n} candidates in {t_fast:.2f} s "
          f"({rate_fast:,.0f} candidates/s, {t_fast / args.n * 1e6:.1f} us each; one chunk of {n1}: {t_chunk:.3f} s)")
    print(f"fast path CPU time of this process (all threads): {c_fast:.2f} s ({args.n / c_fast:,.0f} candidates "
          f"per CPU-second; wall {t_fast:.2f} s on {os.cpu_count()} cores shared with the machine's other load: "
          f"uptime load average {os.getloadavg()[0]:.2f})")
    # the same run on one thread (the default uses min(cores, 4) threads: on a machine whose other
    # load already occupies the cores, the threads only contend for the GIL)
    t = time.perf_counter()
    c0 = time.process_time()
    run_batch([("allegro_tripod", lin)], cands, chunk=args.chunk, progress=False, threads=1, keep=False)
    t_one, c_one = time.perf_counter() - t, time.process_time() - c0
    print(f"fast path on one thread: {args.n} candidates in {t_one:.2f} s ({args.n / t_one:,.0f} candidates/s wall, "
          f"{args.n / c_one:,.0f} per CPU-second)")
    # the same run on worker processes (run_batch(processes=...), `graspkit batch --processes N`):
    # a chunk's small numpy calls hold the GIL, processes use every core; same table
    nproc = os.cpu_count() or 1
    t = time.perf_counter()
    res_p = run_batch([("allegro_tripod", lin)], cands, chunk=args.chunk, progress=False, processes=nproc)
    t_proc = time.perf_counter() - t
    same = all(np.array_equal(res_p.columns[k], res.columns[k]) for k in res.columns)
    rate_proc = args.n / t_proc
    print(f"fast path on {nproc} processes: {args.n} candidates in {t_proc:.2f} s ({rate_proc:,.0f} candidates/s wall, "
          f"pool start included); table identical to the threads' run: {same}")
    # the certified path vs the former fast path (its fallback) on the same chunk, CPU time of this
    # process (other processes on the machine do not count), interleaved repeats
    Sc = np.ascontiguousarray(S[:n1])
    cpu = {"new": [], "old": []}
    for _ in range(7):
        for key, f in (("new", evaluate_fast), ("old", evaluate_fast_exact)):
            t = time.process_time()
            f(pre, Sc)
            cpu[key].append(time.process_time() - t)
    t_new, t_old = float(np.median(cpu["new"])), float(np.median(cpu["old"]))
    _, ok = fastmod._evaluate_certified(pre, Sc)
    print(f"one chunk of {n1}, CPU time (median of 7): certified path {t_new * 1e3:.1f} ms "
          f"({n1 / t_new:,.0f} candidates/s per core), former fast path {t_old * 1e3:.1f} ms "
          f"({n1 / t_old:,.0f}/s) -> ratio {t_old / t_new:.2f}; certified {ok.mean():.2%} of the chunk "
          f"(the rest by the former path)")
    if args.against:
        against(args.against, lin, pre, Sc, evaluate_fast)
    if args.profile:
        profile_certified(fastmod, pre, Sc)

    if args.dask_workers:
        t = time.perf_counter()
        rd = run_batch_dask([("allegro_tripod", lin)], cands, workers=args.dask_workers, chunk=args.chunk,
                                  progress=False)
        td = time.perf_counter() - t
        same = all(np.array_equal(res.columns[c], rd.columns[c]) for c in res.columns)
        print(f"dask ({args.dask_workers} workers, LocalCluster, incl. start): {td:.2f} s "
              f"({args.n / td:,.0f} candidates/s); same table: {same}")

    m = min(args.full, args.n)
    stages = {"build_fgm": 0.0, "scaled_null_space": 0.0, "decompose": 0.0}
    t = time.perf_counter()
    full = evaluate_full_batch(lin, S[:m])
    t_full = time.perf_counter() - t
    rate_full = m / t_full
    for s in S[:min(m, 20)]:                                   # where the full path spends its time
        t0 = time.perf_counter()
        system = build_fgm(lin.with_synergies(s, Ks=pre.Ks, Sigma=pre.Sigma), "soft_synergy")
        t1 = time.perf_counter()
        space = scaled_null_space(system)
        t2 = time.perf_counter()
        decompose(system, "svd", space=space)
        t3 = time.perf_counter()
        stages["build_fgm"] += t1 - t0
        stages["scaled_null_space"] += t2 - t1
        stages["decompose"] += t3 - t2
    k = min(m, 20)
    print(f"full path: {m} candidates in {t_full:.2f} s ({rate_full:,.1f} candidates/s, "
          f"{t_full / m * 1e3:.1f} ms each; build_fgm {stages['build_fgm'] / k * 1e3:.2f} ms, "
          f"scaled_null_space {stages['scaled_null_space'] / k * 1e3:.2f} ms, "
          f"decompose {stages['decompose'] / k * 1e3:.2f} ms)")
    fast = {c: v[:m] for c, v in res.columns.items()}
    dims_ok = all(np.array_equal(fast[c], full[c]) for c in DIM_COLUMNS)
    small = (fast["margin"] < 1e6) | (full["margin"] < 1e6)
    merr = float(np.max(np.abs(fast["margin"][small] / full["margin"][small] - 1))) if small.any() else 0.0
    nerr = max(float(np.max(np.abs(fast[c] - full[c]) / np.abs(full[c]))) for c in ("df_norm", "du_norm"))
    print(f"agreement on {m}: dims identical {dims_ok}; margin max rel err {merr:.2e}; norms max rel err {nerr:.2e}")
    # candidates built to sit at the tolerance: S = [s1, s1 + t s2], t from 1e-8 to 0.1
    r2 = np.random.default_rng(1)
    s1, s2 = r2.standard_normal(lin.nq), r2.standard_normal(lin.nq)
    ts = np.concatenate([np.logspace(-8, -1, 29), np.linspace(4e-6, 2.5e-5, 43)])
    Sf = np.stack([np.column_stack([s1, s1 + t * s2]) for t in ts])
    a, b = evaluate_fast(pre, Sf), evaluate_full_batch(lin, Sf)
    fdims = all(np.array_equal(a[c], b[c]) for c in DIM_COLUMNS)
    changed = sum(len(np.unique(b[c])) > 1 for c in DIM_COLUMNS)
    both = (a["margin"] < 1e6) & (b["margin"] < 1e6)
    ferr = float(np.max(np.abs(a["margin"][both] / b["margin"][both] - 1)))
    print(f"agreement on {len(Sf)} candidates crossing the tolerance ({changed} dimension columns change, "
          f"smallest margin {b['margin'].min():.4f}): dims identical {fdims}; margin max rel err {ferr:.2e}")
    print(f"target {TARGET:,} candidates/s: fast path {rate_fast:,.0f}/s -> ratio {rate_fast / TARGET:.2f} (>= 1 meets it)")
    print(f"target {TARGET:,} candidates/s on this machine's {nproc} cores: fast path on {nproc} processes "
          f"{rate_proc:,.0f}/s -> ratio {rate_proc / TARGET:.2f} (>= 1 meets it)")
    print(f"speedup: {rate_fast / rate_full:.0f}")


def against(ref: str, lin, pre, S, evaluate_fast, repeats: int = 25) -> None:
    """CPU time of ``evaluate_fast`` on the chunk ``S``: this tree's vs ``git show REF:graspkit/batch/fast.py``
    (loaded as a sibling module, so it uses this tree's other modules), interleaved repeats, and
    whether the two give the same dimensions (margins: the largest relative difference)."""
    import importlib.util
    import subprocess
    import sys
    import tempfile

    src = subprocess.run(["git", "-C", str(ROOT), "show", f"{ref}:graspkit/batch/fast.py"], check=True,
                         capture_output=True, text=True).stdout
    with tempfile.NamedTemporaryFile("w", suffix=".py", delete=False) as fh:
        fh.write(src)
    name = "graspkit.batch._fast_" + "".join(c if c.isalnum() else "_" for c in ref)
    spec = importlib.util.spec_from_file_location(name, fh.name)
    old = importlib.util.module_from_spec(spec)
    sys.modules[name] = old
    spec.loader.exec_module(old)
    os.unlink(fh.name)
    pre_old = old.precompute(lin, pre.ns, Ks=pre.Ks, Sigma=pre.Sigma, rtol=pre.rtol)
    a, b = evaluate_fast(pre, S), old.evaluate_fast(pre_old, S)
    same = all(np.array_equal(a[c], b[c]) for c in old.DIM_COLUMNS)
    mdiff = float(np.max(np.abs(a["margin"] / b["margin"] - 1)))
    cpu = {"new": [], "old": []}
    for _ in range(repeats):
        for key, f, p in (("new", evaluate_fast, pre), ("old", old.evaluate_fast, pre_old)):
            t = time.process_time()
            f(p, S)
            cpu[key].append(time.process_time() - t)
    t_new, t_old = float(np.median(cpu["new"])), float(np.median(cpu["old"]))
    print(f"against {ref}: one chunk of {len(S)}, CPU time (median of {repeats}): this tree {t_new * 1e3:.2f} ms "
          f"({len(S) / t_new:,.0f}/s per core), {ref} {t_old * 1e3:.2f} ms ({len(S) / t_old:,.0f}/s) -> ratio "
          f"{t_old / t_new:.2f} (min {min(cpu['old']) / min(cpu['new']):.2f}); dims identical {same}, margins max "
          f"rel diff {mdiff:.1e}; load average {os.getloadavg()[0]:.2f}")


def profile_certified(fastmod, pre, S, repeats: int = 20, top: int = 15) -> None:
    """CPU time per line of ``_evaluate_certified`` (a line tracer: adds ~10%), the top lines."""
    import collections
    import inspect
    import sys

    code = fastmod._evaluate_certified.__code__
    tot = collections.Counter()
    last = [None, 0.0]

    def local(frame, event, arg):
        if event in ("line", "return"):
            now = time.process_time()
            if last[0] is not None:
                tot[last[0]] += now - last[1]
            last[0] = frame.f_lineno if event == "line" else None
            last[1] = time.process_time()
        return local

    def glob(frame, event, arg):
        return local if frame.f_code is code else None

    sys.settrace(glob)
    try:
        for _ in range(repeats):
            fastmod._evaluate_certified(pre, S)
    finally:
        sys.settrace(None)
    lines, first = inspect.getsourcelines(fastmod._evaluate_certified)
    total = sum(tot.values())
    print(f"profile of the certified path (CPU, per chunk of {len(S)}, traced): {total / repeats * 1e3:.2f} ms")
    for ln, t in sorted(tot.items(), key=lambda x: -x[1])[:top]:
        print(f"  {t / repeats * 1e3:6.2f} ms {t / total:5.1%}  {lines[ln - first].strip()[:90]}")


if __name__ == "__main__":
    main()
