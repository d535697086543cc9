"""Reading a configuration's YAML: graspkit's reader (a plain document: one pass over libyaml's
events; anything else: libyaml event scan for the limits + libyaml composer + safe constructor +
duplicate-key check, the "full reader") against PyYAML's pure-Python safe composer on the same
text, in one run (issue #13 hardening; issue #14 asks for config loading <= 3 ms). A second line
per config times the one-pass reader against the full reader on the same text.

Plain script: ``python benchmarks/yaml_reader.py [repeats]``; prints the median per bundled config
and the speed-up."""

import statistics
import sys
import time
from pathlib import Path

import yaml

from graspkit.config.schema import load_config
from graspkit.io.yaml_reader import HAVE_LIBYAML, load_yaml, loads_yaml, loads_yaml_full

ROOT = Path(__file__).resolve().parents[1]


def median_ms(f, repeats):
    f()
    ts = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        f()
        ts.append(time.perf_counter() - t0)
    return 1e3 * statistics.median(ts)


def pure_python(path):
    loader = yaml.SafeLoader(path.read_text(encoding="utf-8"))
    try:
        return loader.construct_document(loader.get_single_node())
    finally:
        loader.dispose()


def main(repeats: int = 200) -> None:
    print(f"libyaml available: {HAVE_LIBYAML}")
    for cfg in sorted((ROOT / "configs").glob("*.yaml")):
        ours = median_ms(lambda: load_yaml(cfg), repeats)
        ref = median_ms(lambda: pure_python(cfg), repeats)
        full = median_ms(lambda: load_config(cfg), repeats)
        print(f"{cfg.name:32s} graspkit reader {ours:6.2f} ms  pure-Python SafeLoader {ref:6.2f} ms  "
              f"(x{ref / ours:.1f})  load_config (YAML + schema) {full:6.2f} ms")
        text = cfg.read_text(encoding="utf-8")
        one = median_ms(lambda: loads_yaml(text, cfg), repeats)
        three = median_ms(lambda: loads_yaml_full(text, cfg), repeats)
        print(f"{'':32s} one-pass reader {one:6.2f} ms  full reader (scan + compose + construct) {three:6.2f} ms  "
              f"(x{three / one:.1f}; the full reader reads what is not plain YAML)")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 200)
