"""Reproduce the numerical section (§9) of Gabiccini, Farnioli & Bicchi from the YAML configs.

Every result is printed beside the paper's value; lines marked ERRATUM are where the printed paper
is wrong (see docs/paper_numbers.md: the sign of δτ in (71), the truncated digits of (72)).

    python examples/paper_section9.py
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

import graspkit
from graspkit.analysis.subspaces import kinematic_displacement

CONFIGS = Path(__file__).resolve().parents[1] / "configs"
FAILURES: list[str] = []


def vec(v, digits: int = 4) -> str:
    v = np.ravel(np.asarray(v, dtype=float))
    v = np.where(np.abs(v) < 0.5 * 10.0 ** -digits, 0.0, v)
    if np.all(np.abs(v - np.round(v)) == 0):
        return "[" + ", ".join(str(int(x)) for x in v) + "]"
    return "[" + ", ".join(f"{x:+.{digits}f}" for x in v) + "]"


def check(label: str, ours, paper, tol: float = 1e-4, note: str = "") -> None:
    ours_a, paper_a = np.asarray(ours, dtype=float), np.asarray(paper, dtype=float)
    ok = ours_a.shape == paper_a.shape and np.allclose(ours_a, paper_a, atol=tol)
    mark = "ok " if ok else "DIFF"
    if not ok:
        FAILURES.append(label)
    if ours_a.ndim == 0 or ours_a.size == 1 and ours_a.ndim <= 1:
        o, p = f"{float(ours_a.ravel()[0]):g}", f"{float(paper_a.ravel()[0]):g}"
    elif ours_a.ndim == 2:
        o = "; ".join(vec(r) for r in ours_a)
        p = "; ".join(vec(r) for r in paper_a)
    else:
        d = 6 if tol < 1e-4 else 4
        o, p = vec(ours_a, d), vec(paper_a, d)
    print(f"  [{mark}] {label:28s} ours  {o}")
    print(f"         {'':28s} paper {p}{'   ' + note if note else ''}")


def header(text: str) -> None:
    print("\n" + text + "\n" + "-" * len(text))


def section(name: str, cfg: str, paper: dict) -> None:
    g = graspkit.load(CONFIGS / cfg)
    a = g.analyze().to_dict()
    header(f"{name}  ({cfg})")
    check("FGM rows x columns", a["fgm"]["shape"], paper["shape"])
    check("nullity of A", a["fgm"]["nullity"], paper["nullity"])
    for k, v in paper["subspaces"].items():
        check(f"dim {k}", a["subspaces"][k]["dim"], v)
    if "compliance" in paper:
        check("compliance C_g", a["compliance"], paper["compliance"])
    for du, (tau, q, note) in paper.get("kinematic", {}).items():
        r = kinematic_displacement(g.system(), du, rtol=g.rtol)
        check(f"du = {du}: dtau", r["tau"], tau, 2e-6 if len(str(tau[0])) > 6 else 5e-5, note)
        check(f"du = {du}: dq", r["q"], q, 5e-5)
    if "squeeze" in paper:
        r = g.respond(sigma_r=[1.0])
        check("dsigma_r = 1: df", r["f"], paper["squeeze"])
        check("dsigma_r = 1: du", r["u"], [0, 0, 0], 1e-5)
    if a["subspaces"]["pure_squeeze"].get("near"):
        m = a["subspaces"]["pure_squeeze"]["margin"]
        print(f"  note: the pure squeeze is decided within a factor {m:.3g} of rtol = {a['rtol']:g} "
              "(the printed S is rounded: the tolerance trap of §9.1)")


def main() -> int:
    section("§9.1 precision grasp, elastic joints (eq. 125)", "paper_precision.yaml", {
        "shape": [23, 30], "nullity": 7,
        "subspaces": {"kinematic": 3, "pure_squeeze": 1, "spurious_squeeze": 0, "redundant": 0, "external": 3,
                      "external_structural": 0},
        "compliance": [[0.5129, 0, 0.2335], [0, 0.0588, 0], [0.1539, 0, 0.1314]],
        "kinematic": {
            (0.001, 0, 0): ([0.001, 0, 0.001, 0], [-0.001, 0.001, -0.001, 0.001], "(70)"),
            (0, -0.001, 0): ([0.0010, 0.0027, -0.0010, -0.0027], [0.0017, -0.0037, -0.0017, 0.0037],
                             "ERRATUM (71): the paper prints dtau = [-0.0010, -0.0027, +0.0010, +0.0027] (opposite sign)"),
            (0, 0, 0.001): ([0.003366, 0.004098, 0.003366, 0.004098], [0.0017, -0.0037, 0.0017, -0.0037],
                            "ERRATUM (72): the paper prints 0.0033 / 0.0040 (truncated, not rounded); exact "
                            "tau_2 = 2.366e-3 + sqrt(3)e-3 (docs/paper_numbers.md's 0.004066 adds the rounded 1.7e-3)"),
        },
    })
    section("§9.1 precision grasp, soft synergy S (74) (eq. 33)", "paper_precision_synergy.yaml", {
        "shape": [29, 33], "nullity": 4,
        "subspaces": {"pure_squeeze": 1, "external": 3, "external_structural": 2},
        "squeeze": [0.9039, 0, -0.9039, 0],
    })
    section("§9.2 power grasp, elastic joints (eq. 125)", "paper_power.yaml", {
        "shape": [43, 54], "nullity": 11,
        "subspaces": {"kinematic": 3, "pure_squeeze": 5, "spurious_squeeze": 0, "redundant": 0, "external": 3,
                      "external_structural": 0},
        "compliance": [[0.1633, 0, -0.0355], [0, 0.0644, 0], [-0.0381, 0, 0.0360]],
        "kinematic": {
            (0.001, 0, 0): ([0] * 8, [-0.001, 0.001, 0, 0, -0.001, 0.001, 0, 0], "(80)"),
            (0, 0.001, 0): ([-0.002, -0.002, 0, 0, 0.002, 0.002, 0, 0], [0, 0.001, -0.001, 0, 0, -0.001, 0.001, 0],
                            "(81)"),
            (0, 0, 0.001): ([0.003, 0.003, 0, 0, 0.003, 0.003, 0, 0],
                            [-0.0015, 0.001, 0.0015, 0, -0.0015, 0.001, 0.0015, 0], "(82)"),
        },
    })
    section("§9.2 power grasp, soft synergy S (83) (eq. 33)", "paper_power_synergy.yaml", {
        "shape": [53, 57], "nullity": 4,
        "subspaces": {"pure_squeeze": 1, "external": 3},
        "squeeze": list(0.5043 * np.array([1, 1, 1, -1, -1, 1, -1, -1])),
    })
    print()
    if FAILURES:
        print(f"{len(FAILURES)} result(s) differ from the paper: {', '.join(FAILURES)}")
        return 1
    print("all results agree with the paper (errata marked)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
