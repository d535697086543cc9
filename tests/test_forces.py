"""Forces under friction (graspkit.analysis.forces) against closed forms and polyhedral LP brackets.

Pinch of a sphere (tests/force_cases.py): normal force N' = N + c_s σ_r at both fingers, tangential
load T = m g / 2 each. By hand:
* margin at σ_r: μ N' − T; command for a margin of 0 at μ: σ_r = (T/μ − N)/c_s;
* optimal with fmax: N' = √(fmax² − T²), margin μ N' − T (both fingers);
* μ* with fmax: T / √(fmax² − T²);
* largest extra weight (−z) at σ_r: 2 μ N' − m g; re-optimised: 2 μ fmax/√(1+μ²) − m g;
* largest +y load: 2 √(μ² N'² − T²); +x load (finger 1 unloads by d/2): min(2 N' − m g/μ,
  2 (√(fmax² − T²) − N')) (finger 2 reaches fmax);
* torque about the normal axis x (soft fingers, split equally): 2 γ N'.
§9.1 (paper, S of eq. 74): f̄ = [1, 1, −1, 1], normals c1 +x, c2 −x, δf = 0.9039 δσ_r along the
normals (§9.1.2): margins μ(1 + 0.9039 σ) − 1.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parent))

from force_cases import PINCH, lp_mu_star, lp_optimal_margin, pinch_linearization, pinch_squeeze_gain  # noqa: E402

from graspkit.analysis.forces import (INFEASIBLE, OPTIMAL, UNBOUNDED, barrier_cost, box_vertices,  # noqa: E402
                                      contact_cones, contact_margins, force_model, forces_at,
                                      max_disturbance, mu_star, optimal_command)
from graspkit.api import GraspProblem  # noqa: E402
from graspkit.exceptions import ForceInputError  # noqa: E402
from graspkit.core.fgm import build_fgm  # noqa: E402
from graspkit.core.solve import canonical_form, find_x  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
MU, GAMMA, FMAX = 0.5, 0.01, 10.0
P = PINCH
T = P["mg"] / 2
CS = pinch_squeeze_gain()


def pinch_model(mu=MU, fmax=FMAX, **kw):
    lin = pinch_linearization("soft_finger")
    cf = canonical_form(build_fgm(lin, "soft_synergy"))
    cones = contact_cones(["c1", "c2"], ["soft_finger"] * 2, [[0, 0, 1], [0, 0, 1]], mu, torsion=GAMMA)
    return force_model(cf, cones, fmax=fmax, **kw)


def test_pinch_squeeze_gain_is_the_series_springs():
    fm = pinch_model()
    assert fm.R[[2, 6], 0] == pytest.approx([-CS, -CS], rel=1e-12)   # df = -R_f dσ: +c_s along both normals


@pytest.mark.parametrize("sigma", [0.0, 0.01, -0.005])
def test_pinch_margins_at_command(sigma):
    fm = pinch_model()
    at = forces_at(fm, [sigma])
    Np = P["N"] + CS * sigma
    for c in at.contacts:
        assert c.f_n == pytest.approx(Np, rel=1e-12)
        assert c.f_t == pytest.approx(T, rel=1e-12)
        assert c.margin == pytest.approx(MU * Np - T, rel=1e-10)
        assert c.angle_margin_deg == pytest.approx(math.degrees(math.atan(MU) - math.atan2(T, Np)), rel=1e-10)
    assert at.feasible == (MU * Np - T >= 0)


def test_pinch_command_needed_for_mu():
    mu = 0.25                                           # needs N' = T/μ = 4 N > N = 3 N
    fm = pinch_model(mu=mu)
    s_need = (T / mu - P["N"]) / CS
    assert forces_at(fm, [s_need]).margin == pytest.approx(0.0, abs=1e-12)
    assert not forces_at(fm, [s_need * (1 - 1e-6)]).feasible
    assert forces_at(fm, [s_need * (1 + 1e-6)]).feasible


def test_pinch_optimal_and_mu_star_with_fmax():
    fm = pinch_model()
    opt = optimal_command(fm)
    Nopt = math.sqrt(FMAX ** 2 - T ** 2)
    assert opt.status == OPTIMAL and opt.feasible
    assert opt.margin == pytest.approx(MU * Nopt - T, rel=1e-7)
    assert opt.command[0] == pytest.approx((Nopt - P["N"]) / CS, rel=1e-6)
    ms = mu_star(fm)
    assert ms.value == pytest.approx(T / Nopt, rel=1e-6) and not ms.scale_free


def test_pinch_optimal_with_box_disturbance_is_worst_vertex():
    h = 1.5                                              # vertical load ±1.5 N: worst is +1.5 N of weight
    fm = pinch_model(disturbances=box_vertices([0, 0, h, 0, 0, 0]))
    Tw = (P["mg"] + h) / 2
    assert optimal_command(fm).margin == pytest.approx(MU * math.sqrt(FMAX ** 2 - Tw ** 2) - Tw, rel=1e-7)


def test_pinch_unbounded_without_fmax():
    fm = pinch_model(fmax=None)
    assert optimal_command(fm).status == UNBOUNDED
    assert mu_star(fm).value == pytest.approx(0.0, abs=1e-6)     # squeeze harder and harder: μ* -> 0


@pytest.mark.parametrize("sigma", [0.0, 0.02])
def test_pinch_max_disturbance_closed_form(sigma):
    fm = pinch_model()
    Np = P["N"] + CS * sigma
    down = max_disturbance(fm, [0, 0, -1, 0, 0, 0], [sigma])
    assert down.fixed_command == pytest.approx(2 * MU * Np - P["mg"], rel=1e-7)
    assert down.reoptimised == pytest.approx(2 * MU * FMAX / math.sqrt(1 + MU ** 2) - P["mg"], rel=1e-7)
    side = max_disturbance(fm, [0, 1, 0, 0, 0, 0], [sigma])
    assert side.fixed_command == pytest.approx(2 * math.sqrt(MU ** 2 * Np ** 2 - T ** 2), rel=1e-7)
    push = max_disturbance(fm, [1, 0, 0, 0, 0, 0], [sigma])
    Nmax = math.sqrt(FMAX ** 2 - T ** 2)
    assert push.fixed_command == pytest.approx(min(2 * Np - P["mg"] / MU, 2 * (Nmax - Np)), rel=1e-7)
    twist = max_disturbance(fm, [0, 0, 0, 1, 0, 0], [sigma])
    assert twist.fixed_command == pytest.approx(2 * GAMMA * Np, rel=1e-7)


def test_pinch_infeasible_certificate_names_the_unloaded_finger():
    # a push of 5 N along +x unloads finger 1 (N' - 2.5 N) while finger 2 must stay below fmax = 4 N
    fm = pinch_model(fmax=4.0, disturbances=[[5.0, 0, 0, 0, 0, 0]])
    opt = optimal_command(fm)
    assert opt.status == OPTIMAL and not opt.feasible and opt.margin < 0
    cert = opt.certificate
    assert cert is not None and cert.contacts[0] == "c1", cert.to_dict()
    assert str(cert).startswith("contact c1 cannot be satisfied")


def test_infeasible_limits_are_reported_with_certificate():
    # fmin = fmax = 3 N with a 5 N push along +x: no command can keep both normal forces at 3 N
    fm = pinch_model(fmax=3.0, disturbances=[[5.0, 0, 0, 0, 0, 0]]).with_limits(fmin=3.0, fmax=3.0)
    o = optimal_command(fm)
    assert o.status == INFEASIBLE and not o.feasible and o.certificate.contacts


def test_clarabel_inside_highs_brackets_pinch_and_box():
    for fm in (pinch_model(), pinch_model(disturbances=box_vertices([0.5, 0.3, 1.0, 0.002, 0, 0]))):
        t = optimal_command(fm).margin
        lo, hi = lp_optimal_margin(fm, "inner"), lp_optimal_margin(fm, "outer")
        assert lo - 1e-7 <= t <= hi + 1e-7, (lo, t, hi)


def _config_model(path, mu, g=None, **kw):
    import graspkit

    g = graspkit.load(ROOT / "configs" / path) if g is None else g
    lin = g.linearization
    cf = canonical_form(g.system())
    normals = [[0.0, 0.0, 1.0]] * len(lin.contact_names)     # the configs' normals are the frames' z axes
    gam = 0.005 if any(m == "soft_finger" for m in lin.reference.contact_models) else None
    cones = contact_cones(lin.contact_names, lin.reference.contact_models, normals, mu, torsion=gam)
    return force_model(cf, cones, **kw), g


@pytest.mark.parametrize("cfg", ["allegro_tripod.yaml", "human_tripod.yaml"])
def test_clarabel_inside_highs_brackets_configs(cfg):
    fm, _ = _config_model(cfg, 0.4, fmax=15.0, disturbances=box_vertices([0.3, 0.3, 0.3, 0, 0, 0]))
    opt = optimal_command(fm)
    lo, hi = lp_optimal_margin(fm, "inner"), lp_optimal_margin(fm, "outer")
    assert opt.status == OPTIMAL
    assert lo - 1e-6 <= opt.margin <= hi + 1e-6, (lo, opt.margin, hi)
    ms = mu_star(fm)
    mlo, mhi = lp_mu_star(fm, "outer"), lp_mu_star(fm, "inner")
    assert mlo * (1 - 1e-5) <= ms.value <= mhi * (1 + 1e-5), (mlo, ms.value, mhi)


def test_paper_91_synergy_closed_form():
    """§9.1 with S of (74): true normals c1 +x, c2 −x (contact frames parallel to the palm)."""
    import graspkit

    g = graspkit.load(ROOT / "configs" / "paper_precision_synergy.yaml")
    cf = canonical_form(g.system())
    cones = contact_cones(["c1", "c2"], ["planar_hard_finger"] * 2, [[1, 0], [-1, 0]], 0.8)
    fm = force_model(cf, cones)
    at = forces_at(fm)
    assert [c.margin for c in at.contacts] == pytest.approx([0.8 - 1.0, 0.8 - 1.0], abs=1e-9)   # f_n = f_t = 1
    assert not at.feasible
    k = 0.9039                                           # δf per unit δσ_r, §9.1.2
    assert -fm.R[:, 0] == pytest.approx([k, 0, -k, 0], abs=5e-5)
    s_need = (1 / 0.8 - 1) / k                           # μ(1 + k σ) = 1
    assert forces_at(fm, [s_need]).margin == pytest.approx(0.0, abs=2e-4)
    # largest extra weight (−y) at a fixed command: transmission of a unit load by Find-X (Γ, eq. 39),
    # an independent solve of the FGM, then the margin μ(1 + kσ + a d) − (1 + d/2) = 0 in closed form
    r = find_x(g.system(), {"w": [0.0, -1.0, 0.0]})
    a = r["f"][0]                                        # normal force change of c1 per N of weight
    assert r["f"][1] == pytest.approx(0.5) and r["f"][2] == pytest.approx(-a)
    sigma = 0.5
    d = (0.8 * (1 + k * sigma) - 1) / (0.5 - 0.8 * a)
    got = max_disturbance(fm, [0, -1, 0], [sigma])
    assert got.fixed_command == pytest.approx(d, rel=1e-4)


def test_soft_finger_margin_formula():
    cones = contact_cones(["s"], ["soft_finger"], [[0, 0, 1]], 0.5, torsion=0.02)
    f = np.array([0.3, 0.4, 2.0, 0.015])                 # ‖f_t‖ = 0.5, (μ/γ)|m_n| = 0.375
    c = contact_margins(cones, f)[0]
    assert c.margin == pytest.approx(0.5 * 2.0 - 0.5) and c.torsion == pytest.approx(0.015)
    f[3] = 0.03                                          # torsion dominates: (0.5/0.02) 0.03 = 0.75
    assert contact_margins(cones, f)[0].margin == pytest.approx(1.0 - 0.75)


def test_barrier_cost_is_sgvcost():
    """SGVcost's three constraint functions, by hand, at one force."""
    cones = contact_cones(["h"], ["hard_finger"], [[0, 0, 1]], 0.8)
    f = np.array([0.6, 0.0, 2.0])
    cs = contact_margins(cones, f)
    from graspkit.analysis.forces import ForceModel

    model = ForceModel(f, np.zeros((3, 1)), np.zeros((3, 1)), cones, fmin=1.0, fmax=30.0)
    nrm = math.hypot(0.6, 2.0)
    sig = [1.0 - 2.0, nrm - 30.0, nrm / math.sqrt(1 + 0.64) - 2.0]
    assert barrier_cost(model, cs) == pytest.approx(sum(1 / (2 * s * s) for s in sig))
    k = 0.01                                            # the quadratic continuation is C1 at σ = -k
    a, b, c = 3 / (2 * k ** 4), 4 / k ** 3, 3 / k ** 2
    assert a * k * k - b * k + c == pytest.approx(1 / (2 * k * k))
    assert -2 * a * k + b == pytest.approx(1 / k ** 3)




@pytest.mark.parametrize("ns", [4, 5, 6, 7, 8, 9])
def test_mu_star_human_example_scale_free(ns):
    """μ* on SynGrasp's example grasp (no preload: scale-free) for 4…9 synergies, against an
    independent formulation: bisection on μ of the HiGHS feasibility LP with 64-facet circumscribed
    (lower bound) and inscribed (upper bound) pyramids, normalised f_n ≥ 1; and the command returned
    really puts every force in the cone of μ*."""
    import yaml

    data = yaml.safe_load((ROOT / "configs" / "human_syngrasp_example.yaml").read_text())
    data["synergies"]["count"] = ns
    g = GraspProblem.from_dict(data, ROOT / "configs")
    fm, _ = _config_model(None, 1.0, g=g)
    ms = mu_star(fm)
    assert ms.scale_free and ms.value is not None
    lo, hi = lp_mu_star(fm, "outer"), lp_mu_star(fm, "inner")
    assert lo * (1 - 1e-5) - 1e-6 <= ms.value <= hi * (1 + 1e-5) + 1e-6, (lo, ms.value, hi)
    f = fm.forces(ms.command)
    cs = contact_margins(fm.with_mu(ms.value).cones, f)
    assert min(c.f_n for c in cs) > 0
    assert max(c.f_t / c.f_n for c in cs) <= ms.value * (1 + 1e-5) + 1e-6


def test_bad_force_inputs():
    with pytest.raises(ForceInputError, match="mu must be positive"):
        contact_cones(["a"], ["hard_finger"], [[0, 0, 1]], 0.0)
    with pytest.raises(ForceInputError, match="no normal"):
        contact_cones(["a"], ["hard_finger"], [None], 0.5)
    with pytest.raises(ForceInputError, match="smaller than fmin"):
        pinch_model(fmax=1.0).with_limits(fmin=2.0, fmax=1.0)
    with pytest.raises(ForceInputError, match="6 components"):
        pinch_model(disturbances=[[1.0, 2.0]])
    with pytest.raises(ForceInputError, match="torsional friction"):
        contact_cones(["a"], ["soft_finger"], [[0, 0, 1]], 0.5)


def test_mu_star_paper_92_synergy_is_scale_free():
    """§9.2 with S of (83): the synergy scales the preload f̄ = [1, 1, 1, -1, -1, 1, -1, -1] itself (its
    δf is along f̄), no load: the command can scale the forces down to zero, so μ* is taken over
    nonzero forces, all at 45° to the normals ±x: μ* = 1 exactly (not 0)."""
    import graspkit

    g = graspkit.load(ROOT / "configs" / "paper_power_synergy.yaml")
    cf = canonical_form(g.system())
    n = [[1, 0], [1, 0], [-1, 0], [-1, 0]]
    fm = force_model(cf, contact_cones(["c1", "c2", "c3", "c4"], ["planar_hard_finger"] * 4, n, 0.5), fmax=4.0)
    assert fm.scale_free
    ms = mu_star(fm)
    assert ms.scale_free and ms.value == pytest.approx(1.0, rel=1e-6)
