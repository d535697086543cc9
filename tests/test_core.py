"""Core engine (issue #2): FGM sizes, Find-X, canonical form, GEROME-B, §4 properties.

Numbers are the paper's (docs/paper_numbers.md), from its printed matrices; Appendix D closed forms
come from an independent numpy oracle (tests/appendix_d.py).
"""

import numpy as np
import pytest

import appendix_d
from graspkit.exceptions import ArgumentError, BlockShapeError, NonFiniteError, RankError, SingularPivotError, StiffnessError
from graspkit.core.fgm import MODELS, BlockSystem, Equation, Variable, build_fgm
from graspkit.core.linearization import Linearization
from graspkit.analysis.properties import grasp_properties
from graspkit.core.solve import canonical_form, find_x, gerome_b, solution_space
from paper_cases import power_linearization, precision_linearization

S74 = [-0.2866, 0.0034, 0.2866, -0.0034]
S83 = [-0.65, 0, -0.32, -0.40, 0.65, 0, 0.32, 0.40]
C_PRECISION = [[0.5129, 0, 0.2335], [0, 0.0588, 0], [0.1539, 0, 0.1314]]
C_POWER = [[0.1633, 0, -0.0355], [0, 0.0644, 0], [-0.0381, 0, 0.0360]]


def test_precision_elastic_sizes_and_compliance():
    system = build_fgm(precision_linearization(), "elastic")
    assert system.shape == (23, 30)
    assert solution_space(system).dim == 7
    props = grasp_properties(system)
    np.testing.assert_allclose(props.compliance, C_PRECISION, atol=6e-5)
    assert props.asymmetry > 0.1          # not symmetric under preload
    assert props.stiffness_check < 1e-9   # K_g C_g = I
    assert props.internal_forces.shape[1] == 1


def test_precision_synergy_response():
    system = build_fgm(precision_linearization(S=S74), "soft_synergy")
    assert system.shape == (29, 33)
    assert solution_space(system).dim == 4
    r = find_x(system, {"sigma_r": [1.0], "w": [0, 0, 0]})
    np.testing.assert_allclose(r["f"], [0.9039, 0, -0.9039, 0], atol=6e-5)
    assert np.abs(r["u"]).max() < 1e-5
    assert r.residual < 1e-12


def test_power_elastic_and_synergy():
    system = build_fgm(power_linearization(), "elastic")
    assert system.shape == (43, 54)
    space = solution_space(system)
    assert space.Gamma.shape == (54, 11)
    np.testing.assert_allclose(grasp_properties(system).compliance, C_POWER, atol=6e-5)
    syn = build_fgm(power_linearization(S=S83), "soft_synergy")
    assert syn.shape == (53, 57)
    r = find_x(syn, {"sigma_r": [1.0]})
    np.testing.assert_allclose(r["f"], 0.5043 * np.array([1, 1, 1, -1, -1, 1, -1, -1]), atol=6e-5)
    np.testing.assert_allclose(r["u"], 0, atol=1e-9)


@pytest.mark.parametrize("model", list(MODELS))
@pytest.mark.parametrize("case", ["precision", "power"])
def test_find_x_solves_and_matches_canonical_form(model, case):
    lin = (precision_linearization if case == "precision" else power_linearization)(S=S74 if case == "precision" else S83)
    system = build_fgm(lin, model)
    rng = np.random.default_rng(1)
    values = {n: rng.normal(size=system.sizes[n]) for n in system.inputs}
    r = find_x(system, values)
    assert np.linalg.norm(system.A @ r.y) < 1e-10 * max(1.0, np.linalg.norm(r.y))
    for method in ("lu", "auto"):
        via_cf = canonical_form(system, method).response(values)
        for name in system.names:
            np.testing.assert_allclose(r[name], via_cf[name], atol=1e-9, err_msg=f"{method} {name}")


@pytest.mark.parametrize("model", list(MODELS))
def test_gerome_b_equals_numeric_canonical_form(model):
    m = appendix_d.random_matrices(np.random.default_rng(7))
    lin = Linearization(**m)
    system = build_fgm(lin, model)
    cg, trace = gerome_b(system, return_trace=True)
    lu = canonical_form(system, "lu")
    np.testing.assert_allclose(cg.C, lu.C, rtol=1e-9, atol=1e-9)
    # the closed form of App. D (graspkit.core.closed_form) is a third route to the same blocks
    np.testing.assert_allclose(canonical_form(system, "closed_form").C, lu.C, rtol=1e-9, atol=1e-9)
    # the null pivot of u is fixed by the paper's three steps (eq. 43): rows (25), (19), (14)
    assert [(t, s) for t, s, _ in trace.fixes] == [("w", "f"), ("w", "C_h"), ("w", "C_o")]
    assert trace.pivots["u"] == "w"


@pytest.mark.parametrize("method", ["lu", "closed_form"])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_appendix_d_closed_forms(seed, method):
    m = appendix_d.random_matrices(np.random.default_rng(seed))
    lin = Linearization(**m)
    for model, oracle in (("rigid", appendix_d.fully_actuated), ("elastic", appendix_d.elastic),
                          ("soft_synergy", appendix_d.soft_synergy)):
        cf = canonical_form(build_fgm(lin, model), method)
        W, R = oracle(m)
        for v in W:
            scale = max(1.0, np.abs(W[v]).max(), np.abs(R[v]).max())
            np.testing.assert_allclose(cf.W(v), W[v], atol=1e-9 * scale, err_msg=f"{model} W_{v}")
            np.testing.assert_allclose(cf.R(v), R[v], atol=1e-9 * scale, err_msg=f"{model} R_{v}")
    # the printed signs of W_u^s and W_eta^s in (131) are wrong (errata)
    W_printed, _ = appendix_d.soft_synergy(m, printed_131_sign=True)
    cf = canonical_form(build_fgm(lin, "soft_synergy"))
    assert not np.allclose(cf.W("u"), W_printed["u"], atol=1e-6)
    assert not np.allclose(cf.W("eta"), W_printed["eta"], atol=1e-6)


def test_stiffness_times_compliance_is_identity_on_random_grasps():
    for seed in range(3):
        lin = Linearization(**appendix_d.random_matrices(np.random.default_rng(seed)))
        for model in ("elastic", "soft_synergy"):
            props = grasp_properties(build_fgm(lin, model))
            np.testing.assert_allclose(props.stiffness @ props.compliance, np.eye(3), atol=1e-9)


def test_other_inputs_u_for_w_and_eta_for_sigma_r():
    lin = precision_linearization(S=S74)
    du = np.array([0.001, 0.0, 0.0005])
    # u in place of w: the wrench that holds the object displaced is K_g du (sigma_r held)
    r = find_x(build_fgm(lin, "soft_synergy", inputs=("u", "sigma_r")), {"u": du})
    np.testing.assert_allclose(r["w"], grasp_properties(build_fgm(lin, "soft_synergy")).stiffness @ du, atol=1e-12)
    # eta in place of sigma_r (force-controlled synergy): u -> w and back w -> u are inverse maps
    r = find_x(build_fgm(lin, "soft_synergy", inputs=("u", "eta")), {"u": du})
    back = find_x(build_fgm(lin, "soft_synergy", inputs=("w", "eta")), {"w": r["w"]})
    np.testing.assert_allclose(back["u"], du, atol=1e-12)
    assert np.linalg.norm(build_fgm(lin, "soft_synergy", inputs=("u", "eta")).A @ r.y) < 1e-12


def test_custom_actuation_added_equation():
    # §8: add a tendon variable t with t = a^T q_r to the elastic model; it is a new dependent variable
    lin = precision_linearization()
    base = build_fgm(lin, "elastic")
    a = np.array([[1.0, 2.0, 0.0, -1.0]])
    system = base.extended([Variable("t", 1, "tendon length")],
                           [Equation("t", {"t": np.eye(1), "q_r": -a}, "(custom)")])
    r = find_x(system, {"q_r": [1, 0, 0, 0]})
    np.testing.assert_allclose(r["t"], a @ r["q_r"])
    np.testing.assert_allclose(canonical_form(system).C, gerome_b(system).C, atol=1e-9)


# bad input ----------------------------------------------------------------------------------------

def test_bad_block_sizes_name_the_block():
    m = appendix_d.random_matrices(np.random.default_rng(0))
    m["J"] = m["J"][:, :4]
    with pytest.raises(BlockShapeError, match="Q: expected shape 4x4"):
        Linearization(**m)
    with pytest.raises(BlockShapeError, match="block of q"):
        BlockSystem((Variable("q", 2), Variable("w", 1)), (Equation("e", {"q": np.ones((1, 3)), "w": np.eye(1)}),), ("w",))


def test_bad_stiffness_and_nan():
    m = appendix_d.random_matrices(np.random.default_rng(0))
    with pytest.raises(StiffnessError, match="Kc: stiffness must be positive definite"):
        Linearization(**{**m, "Kc": -np.eye(6)})
    with pytest.raises(StiffnessError, match="Kq: stiffness must be symmetric"):
        Linearization(**{**m, "Kq": m["Kq"] + np.triu(np.ones((5, 5)), 1)})
    bad = m["G"].copy()
    bad[1, 2] = np.nan
    with pytest.raises(NonFiniteError, match=r"G: entry \[1, 2\]"):
        Linearization(**{**m, "G": bad})


def test_inputs_that_do_not_determine_the_system():
    lin = precision_linearization(S=S74)
    with pytest.raises(ArgumentError, match="needs exactly 4 input components"):
        build_fgm(lin, "soft_synergy", inputs=("w",))
    # C_o = G_t^T u (14) spans only 3 of its 4 directions: as the only input it cannot be set freely
    system = build_fgm(lin, "soft_synergy", inputs=("C_o",))
    with pytest.raises(RankError, match="do not determine the system"):
        find_x(system, {})
    with pytest.raises(RankError, match="do not determine the system"):
        canonical_form(system)


def test_closed_form_names_the_singular_block():
    # one contact with a single normal force cannot restrain a planar object: G K_c G_t^T singular
    lin = precision_linearization()
    one = Linearization(G=lin.G[:, :1], Gt=lin.Gt[:, :1], J=lin.J[:1], Q=lin.Q, U=lin.U, Kc=10 * np.eye(1),
                        Kq=lin.Kq, planar=True)
    with pytest.raises(RankError, match=r"G K_c G_t\^T \(123\) is singular"):
        canonical_form(build_fgm(one, "elastic"), "closed_form")
    with pytest.raises(RankError, match="do not determine the system"):
        canonical_form(build_fgm(one, "elastic"), "lu")


def test_singular_pivot_is_reported():
    # the only equation of x has a zero block for x: no admissible pivot, no way to fill it
    system = BlockSystem((Variable("x", 1), Variable("y", 1), Variable("z", 1)),
                         (Equation("e1", {"x": np.zeros((1, 1)), "y": np.eye(1), "z": np.eye(1)}),
                          Equation("e2", {"y": np.eye(1), "z": 2 * np.eye(1)})), ("z",))
    with pytest.raises(SingularPivotError, match="no full-rank pivot for x"):
        gerome_b(system)
