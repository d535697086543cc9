"""Wall time of a CLI start: ``graspkit validate CONFIG`` beside the floor of its imports.

    python3 benchmarks/startup.py [--repeat 15] [--config configs/allegro_tripod.yaml]

Each command runs ``--repeat`` times in a fresh interpreter (alternating, so that the machine's load
hits them alike); printed are the median and the minimum wall time of

* ``python3 -c pass``                          the interpreter alone;
* ``python3 -c "import numpy, pinocchio"``     what ``validate`` cannot avoid (it loads the URDF);
* ``python3 -m graspkit validate CONFIG``      the command;
* ``<bin>/graspkit validate CONFIG``           the console script next to ``sys.executable``, if any;
* ``python3 -c "import numpy, pinocchio, typer, pydantic, yaml, ..."``  every library ``validate``
  needs, imported as it imports them (typer's pydantic adapters, pydantic's plugin look-up): the
  floor of any typer + pydantic command;
* the same ended by ``os._exit`` after the exit functions, as graspkit's program ends
  (``graspkit.cli._exit_program``: no module teardown);
* the same in the environment graspkit's program sets for itself (``cli._program_environment``:
  ``OPENBLAS_NUM_THREADS=1``, ``PYDANTIC_DISABLE_PLUGINS=1``): the floor of the program as it runs;
* with ``--compare DIR``: ``python3 -m graspkit validate CONFIG`` of the checkout in DIR (e.g. the
  main branch) in the same alternation, and the speed-up against it;

and the command's time above the floor and its ratio to the target of 0.25 s. Python byte-code is
cached in a temporary ``PYTHONPYCACHEPREFIX`` (warmed first), as an installed package has its
``.pyc`` files: with ``PYTHONDONTWRITEBYTECODE`` set and no cache every graspkit module would be
compiled again on every start. The repository root is put first on ``PYTHONPATH``.
"""

from __future__ import annotations

import argparse
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
TARGET = 0.25
LIBRARIES = "import numpy, pinocchio, typer, pydantic, yaml"
#: the libraries as validate imports them: typer's command building imports its pydantic adapters
#: (TypeAdapter), a pydantic model looks up pydantic plugins (importlib.metadata), graspkit reads
#: YAML with libyaml's parser
LIBRARIES_CODE = ("import numpy, pinocchio, typer, typer.main, typer._adapters, pydantic.main, yaml, yaml._yaml; "
                  "from pydantic.plugin._loader import get_plugins; list(get_plugins())")
COMPARED = "python3 -m graspkit validate (--compare)"
#: the same libraries, the process ended as graspkit's program ends (os._exit after the exit functions)
LIBRARIES_EXIT = "  the same, ended by os._exit"
#: ... and in the environment graspkit's program sets (one BLAS thread, no pydantic plugin scan)
LIBRARIES_PROGRAM = "  the same, in the program's environment"
PROGRAM_ENV = {"OPENBLAS_NUM_THREADS": "1", "PYDANTIC_DISABLE_PLUGINS": "1"}


#: CPU time (user + system) of each command's last run, beside its wall time: on a shared machine the
#: wall time also holds the waits for a core, the CPU time much less so
CPU: list[float] = []


def wall(cmd: list[str], env: dict, cwd: Path = ROOT) -> float:
    r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    res = subprocess.run(cmd, env=env, cwd=cwd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    dt = time.perf_counter() - t0
    r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    CPU.append((r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime))
    if res.returncode != 0:
        raise SystemExit(f"{' '.join(cmd)} failed ({res.returncode}): {res.stderr.decode()[-500:]}")
    return dt


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=15)
    ap.add_argument("--config", default="configs/allegro_tripod.yaml")
    ap.add_argument("--compare", metavar="DIR", help="also time the graspkit of the checkout in DIR (e.g. main)")
    args = ap.parse_args()
    py = sys.executable
    script = Path(py).parent / "graspkit"
    cmds = {
        "python3 -c pass": [py, "-c", "pass"],
        "import numpy, pinocchio": [py, "-c", "import numpy, pinocchio"],
        "python3 -m graspkit validate": [py, "-m", "graspkit", "validate", args.config],
    }
    if script.is_file():
        cmds["graspkit validate (console script)"] = [str(script), "validate", args.config]
    cmds[LIBRARIES] = [py, "-c", LIBRARIES_CODE]
    cmds[LIBRARIES_EXIT] = [py, "-c", LIBRARIES_CODE + "; import atexit, os; atexit._run_exitfuncs(); os._exit(0)"]
    cmds[LIBRARIES_PROGRAM] = cmds[LIBRARIES_EXIT]
    config = str((ROOT / args.config).resolve())
    if args.compare:
        cmds[COMPARED] = [py, "-m", "graspkit", "validate", config]
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]).rstrip(os.pathsep),
                   PYTHONPYCACHEPREFIX=cache)
        env.pop("PYTHONDONTWRITEBYTECODE", None)
        envs, cwds = {k: env for k in cmds}, {k: ROOT for k in cmds}
        envs[LIBRARIES_PROGRAM] = dict(env, **PROGRAM_ENV)
        if args.compare:                               # the other checkout first on the path, and the cwd
            other = Path(args.compare).resolve()       # (python -m puts the cwd first)
            envs[COMPARED] = dict(env, PYTHONPATH=os.pathsep.join([str(other), os.environ.get("PYTHONPATH", "")]).rstrip(os.pathsep))
            cwds[COMPARED] = other
        for k, cmd in cmds.items():                    # warm the byte-code cache and the file cache
            wall(cmd, envs[k], cwds[k])
        times: dict[str, list[float]] = {k: [] for k in cmds}
        cpu: dict[str, list[float]] = {k: [] for k in cmds}
        for _ in range(args.repeat):
            for k, cmd in cmds.items():
                times[k].append(wall(cmd, envs[k], cwds[k]))
                cpu[k].append(CPU[-1])
    print(f"wall time of {args.repeat} fresh starts each (median / min), config {args.config}")
    for k, ts in times.items():
        print(f"  {k:36s} {statistics.median(ts):6.3f} s  / {min(ts):6.3f} s")
    # the same runs' CPU time (user + system of the child): less sensitive than the wall time to the
    # other processes of a shared machine (it still counts the interpreter's own threads, e.g. BLAS)
    print(f"CPU time (user + system) of the same {args.repeat} starts each (median / min):")
    for k, ts in cpu.items():
        print(f"  {k:36s} {statistics.median(ts):6.3f} s  / {min(ts):6.3f} s")
    spread = {k: (statistics.quantiles(ts, n=4)[2] - statistics.quantiles(ts, n=4)[0]) if len(ts) > 1 else 0.0
              for k, ts in times.items()}
    print("noise: interquartile range of the wall times: "
          + ", ".join(f"{k.strip()} {v * 1e3:.0f} ms" for k, v in spread.items() if k in
                      ("python3 -m graspkit validate", COMPARED, LIBRARIES_EXIT, LIBRARIES_PROGRAM)))
    cmd = statistics.median(times["python3 -m graspkit validate"])
    c_cmd, c_libs_exit = statistics.median(cpu["python3 -m graspkit validate"]), statistics.median(cpu[LIBRARIES_EXIT])
    print(f"validate CPU: {c_cmd:.3f} s median, above the libraries' os._exit floor {c_cmd - c_libs_exit:+.3f} s")
    libs_program = statistics.median(times[LIBRARIES_PROGRAM])
    print(f"validate above the libraries' floor in the program's environment ({', '.join(f'{k}={v}' for k, v in PROGRAM_ENV.items())}, "
          f"os._exit): {cmd - libs_program:+.3f} s (median); that floor: {libs_program:.3f} s median, "
          f"{min(times[LIBRARIES_PROGRAM]):.3f} s min -> ratio to the target {TARGET / libs_program:.2f}")
    if args.compare:
        c_other = statistics.median(cpu[COMPARED])
        print(f"CPU speed-up against {args.compare}: {c_other:.3f} s -> {c_cmd:.3f} s = {c_other / c_cmd:.2f}x (medians)")

    # the figures printed since the first version of this script, the speed-up last
    floor = statistics.median(times["import numpy, pinocchio"])
    cmd = statistics.median(times["python3 -m graspkit validate"])
    print(f"validate above the numpy + pinocchio import floor: {cmd - floor:.3f} s (median)")
    print(f"validate: {cmd:.3f} s median, {min(times['python3 -m graspkit validate']):.3f} s min; "
          f"target {TARGET} s -> ratio {TARGET / cmd:.2f} (>= 1 meets it)")
    libs = statistics.median(times[LIBRARIES])
    print(f"validate above the floor of its libraries (numpy, pinocchio, typer, pydantic, yaml): {cmd - libs:.3f} s "
          f"(median); that floor alone: {libs:.3f} s -> ratio to the target {TARGET / libs:.2f}")
    libs_exit = statistics.median(times[LIBRARIES_EXIT])
    print(f"validate above that floor ended as graspkit ends (os._exit, no module teardown): {cmd - libs_exit:.3f} s; "
          f"that floor: {libs_exit:.3f} s -> ratio to the target {TARGET / libs_exit:.2f}")
    if args.compare:
        other = statistics.median(times[COMPARED])
        lo, lo_other = min(times["python3 -m graspkit validate"]), min(times[COMPARED])
        print(f"speed-up against {args.compare}: {other:.3f} s -> {cmd:.3f} s = {other / cmd:.2f}x (medians, same run; "
              f"minimums {lo_other:.3f} s -> {lo:.3f} s = {lo_other / lo:.2f}x)")


if __name__ == "__main__":
    main()
