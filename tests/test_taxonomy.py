"""The generic sieve of §7 and the grasp-specific census."""

from __future__ import annotations

import json
import os
import sys
from itertools import product

import numpy as np
import pytest
import scipy.linalg as sla

sys.path.insert(0, os.path.dirname(__file__))
from paper_cases import power_linearization, precision_linearization, random_linearization  # noqa: E402

from graspkit.core.fgm import build_fgm  # noqa: E402
from graspkit.core.linearization import Linearization  # noqa: E402
from graspkit.analysis.taxonomy import census, group_labels, sieve  # noqa: E402
from graspkit.report.taxonomy import taxonomy_report, taxonomy_text  # noqa: E402


def test_sieve_counts():
    sv = sieve()
    d = sv.to_dict()
    counts = [(s["equation"], s["remaining"]) for s in d["steps"]]
    assert counts[0] == ("", 2048)
    assert counts[1:4] == [("(25)", 1280), ("(27)", 800), ("(32)", 500)]       # 4 x 5^3 after in-level
    assert [e for e, _ in counts[4:]] == ["(8)", "(14)", "(19)", "(29)", "(31)", "(23)"]
    assert sv.count == 73 and d["nontrivial"] == 72 and d["paper_count"] == 57
    assert "57" in d["note"] and "73" in d["note"]
    assert len(d["combinations"]) == 73 and ["O.D", "I.H", "H.H", "S.H"] in d["combinations"]
    json.dumps(d)
    # the hypothesis that reproduces the paper's count: constant synergy (Sigma = 0)
    assert sieve(constant_synergy=True).count == 57


def test_sieve_in_level_groups():
    """After the in-level steps: exactly the groups of Tables 2-5 that are not greyed out."""
    sv = sieve()
    allowed = set(map(tuple, sv.combinations()))
    levels = {tuple(c)[i] for c in allowed for i in range(1)}
    assert levels == {"O.A", "O.B", "O.C", "O.D"}
    for i, lev in enumerate("IHS"):
        seen = {c[i + 1] for c in allowed}
        assert seen <= {f"{lev}.{x}" for x in "ABCEH"}


def _pairs(sv, i, j):
    out = {}
    for c in sv.combinations():
        out.setdefault(c[i], set()).add(c[j])
    return out


def test_sieve_reproduces_the_pairings_of_section_7_2():
    sv = sieve()
    oi = _pairs(sv, 0, 1)
    assert oi == {"O.A": {"I.A", "I.B"}, "O.B": {"I.C"}, "O.C": {"I.A", "I.B", "I.E"}, "O.D": {"I.C", "I.H"}}
    ih = _pairs(sv, 1, 2)
    for g in ("I.A", "I.C", "I.E"):
        assert ih[g] == {"H.A", "H.B", "H.E"}
    assert ih["I.B"] == {"H.A", "H.B", "H.C", "H.E", "H.H"}
    # I.H occurs only with O.D, and (23) then forbids H.C
    assert ih["I.H"] == {"H.A", "H.B", "H.E", "H.H"}
    hs = _pairs(sv, 2, 3)
    assert hs == {"H.A": {"S.A", "S.B", "S.E"}, "H.B": {"S.C", "S.H"}, "H.C": {"S.A", "S.B", "S.E"},
                  "H.E": {"S.A", "S.B", "S.E"}, "H.H": {"S.H"}}
    assert not any(c[:3] == ["O.D", "I.H", "H.C"] for c in sv.combinations())
    # the count of chains built from those pairings alone, minus O.D-I.H-H.C-*, is 73
    n = sum(1 for o, i, h, s in product(oi, ih, hs, ["S.A", "S.B", "S.C", "S.E", "S.H"])
            if i in oi[o] and h in ih[i] and s in hs[h] and (o, i, h) != ("O.D", "I.H", "H.C"))
    assert n == sv.count == 73


def test_sieve_other_models():
    for model in ("rigid", "elastic", "eigengrasp"):
        d = sieve(model).to_dict()
        assert d["steps"][-1]["remaining"] == d["count"] > 1
        json.dumps(d)
    assert group_labels({"tau"}, ("f", "tau", "u", "C_h", "C_o", "q", "w")) == ["O.D", "I.H", "H[tau*,q0]"]


# --- census -------------------------------------------------------------------------------------

def brute_force_feasible(system, rng, tol=1e-7):
    """Independent check (raw FGM, no scaling, scipy): for every zero set Z, the null space of
    Γ_Z with Γ = null(A), a random point of it, and which variables are non-zero there.
    (Z, complement) is feasible iff that generic point has every variable outside Z non-zero."""
    A = system.A
    names = system.names
    Gam = sla.null_space(A, rcond=1e-9)
    out = set()
    for bits in product((0, 1), repeat=len(names)):
        Z = [n for n, b in zip(names, bits) if b]
        if Z:
            M = np.vstack([Gam[system.slice(n)] for n in Z])
            N = Gam @ sla.null_space(M, rcond=1e-9)
        else:
            N = Gam
        y = N @ rng.standard_normal(N.shape[1]) if N.shape[1] else np.zeros(A.shape[1])
        scale = max(np.abs(y).max(), 1e-300)
        nz = {n for n in names if np.abs(y[system.slice(n)]).max() > tol * scale}
        if nz == set(names) - set(Z):
            out.add(frozenset(nz))
    return out


@pytest.mark.parametrize("seed,model,c,nq,ns", [(0, "soft_synergy", 4, 4, 1), (1, "soft_synergy", 6, 4, 2),
                                                 (2, "elastic", 4, 3, 1), (3, "soft_synergy", 4, 5, 2),
                                                 (4, "eigengrasp", 6, 5, 1)])
def test_census_matches_brute_force(seed, model, c, nq, ns):
    rng = np.random.default_rng(seed)
    lin = random_linearization(rng, c=c, nq=nq, ns=ns)
    system = build_fgm(lin, model)
    cs = census(system)
    mine = {frozenset(p.nonzero) for p in cs.feasible}
    assert mine == brute_force_feasible(system, rng)
    assert not cs.violations                                   # random grasps meet the assumptions
    assert all(sieve(model).allows(p.nonzero) for p in cs.feasible)
    json.dumps(cs.to_dict())


@pytest.mark.parametrize("lin_factory", [lambda: precision_linearization("paper"), lambda: power_linearization("paper")])
def test_census_paper_grasps(lin_factory):
    system = build_fgm(lin_factory(), "soft_synergy")
    cs = census(system)
    d = cs.to_dict()
    assert 5 <= d["count"] <= 12 and d["null_dim"] == 4
    assert d["feasible"][0]["dim"] == 4 and d["feasible"][0]["zero"] == []
    assert {"nonzero": [], "zero": list(system.names), "dim": 0}.items() <= d["feasible"][-1].items()
    assert not cs.violations
    # the pure squeeze pattern: w = u = C_o = 0, f != 0 (O.D, I.C)
    assert any(p.groups[:2] == ("O.D", "I.C") for p in cs.feasible)
    json.dumps(d)
    # rotating the scene and reordering the contacts leaves the census unchanged
    L = lin_factory()
    T = np.array([[0.0, -1, 0], [1, 0, 0], [0, 0, 1]])
    P = np.eye(L.c)[np.r_[2:L.c, 0:2]]
    from dataclasses import replace
    L2 = replace(L, G=T @ L.G @ P.T, Gt=T @ L.Gt @ P.T, J=P @ L.J, U=L.U @ T.T, Kc=P @ L.Kc @ P.T, f_labels=())
    c2 = census(build_fgm(L2, "soft_synergy"))
    assert [(p.nonzero, p.dim) for p in c2.feasible] == [(p.nonzero, p.dim) for p in cs.feasible]


def test_census_flags_failed_assumption():
    """One planar hard-finger contact (c = 2 < nw = 3): G_t is not full row rank, so the object
    can rotate without stretching the contact spring (u != 0 with C_o = 0), which (14) forbids
    generically; the census says which assumption fails."""
    rng = np.random.default_rng(3)
    G = np.array([[1.0, 0], [0, 1], [0.5, -0.3]])
    spd = lambda n: (lambda M: M @ M.T + n * np.eye(n))(rng.standard_normal((n, n)))  # noqa: E731
    lin = Linearization(G=G, Gt=G.copy(), J=rng.standard_normal((2, 3)), Q=rng.standard_normal((3, 3)),
                        U=rng.standard_normal((3, 3)), Kc=spd(2), Kq=spd(3), planar=True)
    system = build_fgm(lin, "elastic")
    cs = census(system)
    assert cs.violations
    assert any("G_t full row rank" in a for a in cs.failed_assumptions())
    bad = cs.violations[0].to_dict()
    assert "forbidden_by" in bad and bad["forbidden_by"][0]["equation"] == "(14)"
    mine = {frozenset(p.nonzero) for p in cs.feasible}
    assert mine == brute_force_feasible(system, rng)


def test_taxonomy_report_helpers():
    rep = taxonomy_report()
    assert rep["sieve"]["count"] == 73 and "census" not in rep
    system = build_fgm(precision_linearization("paper"), "soft_synergy")
    rep = taxonomy_report(system)
    assert rep["census"]["count"] >= 5
    json.dumps(rep)
    txt = taxonomy_text(system)
    assert "73 combinations" in txt and "census" in txt
