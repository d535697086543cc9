"""Symbolic GEROME-B (issue #6): formulas vs the numeric canonical form and vs Appendix D.

Random grasp matrices (c=6, nq=5, nw=3, ns=2; SPD stiffnesses; Gt close to G so that G Kc Gt^T is
well conditioned) are substituted into the symbolic formulas and compared with the numeric
canonical form A_d^{-1} A_i (eq. 46) of graspkit.core.fgm.build_fgm, and with the paper's printed closed
forms (123), (124), (127), (128), (130)-(132) implemented below as independent numpy expressions.
"""

import json
import time

import numpy as np
import pytest
import sympy as sp
from sympy import Identity, MatrixSymbol

from graspkit.exceptions import SingularPivotError
from graspkit.core.fgm import build_fgm
from graspkit.core.linearization import Linearization
from graspkit.symbolic.blocks import Assumptions, Block, SymbolicSystem, block_symbols, expr_to_block, parse_formula, symbol_table, symbolic_fgm, to_str
from graspkit.symbolic.gerome import canonical_formulas
from graspkit.symbolic.numeric import compare_numeric, evaluate, numeric_coefficients
from graspkit.report.symbolic import symbolic_report

MODELS = ("rigid", "elastic", "soft_synergy", "eigengrasp")
TOL = 1e-9


def _spd(rng, n):
    A = rng.normal(size=(n, n))
    return A @ A.T / n + np.eye(n)


def random_lin(seed=0, c=6, nq=5, nw=3, ns=2, sigma=True):
    rng = np.random.default_rng(seed)
    G = rng.normal(size=(nw, c))
    return Linearization(G=G, Gt=G + 0.3 * rng.normal(size=(nw, c)), J=rng.normal(size=(c, nq)),
                         Q=0.3 * rng.normal(size=(nq, nq)), U=0.3 * rng.normal(size=(nq, nw)),
                         Kc=_spd(rng, c), Kq=_spd(rng, nq), S=rng.normal(size=(nq, ns)), Ks=_spd(rng, ns),
                         Sigma=0.3 * rng.normal(size=(ns, ns)) if sigma else None)


@pytest.fixture(scope="module", params=[0, 1, 2])
def lin(request):
    out = random_lin(request.param)
    assert np.linalg.cond(out.G @ out.Kc @ out.Gt.T) < 1e4
    return out


@pytest.fixture(scope="module")
def formulas():
    return {m: canonical_formulas(m) for m in MODELS}


def rel(a, b):
    return np.linalg.norm(a - b) / max(np.linalg.norm(b), 1e-300)


# ---------------------------------------------------------------------------------------------
# the paper's printed closed forms, as independent numpy expressions
# ---------------------------------------------------------------------------------------------
def paper_fully_actuated(l):
    """(123), (124)."""
    G, Gt, J, Q, U, Kc = l.G, l.Gt, l.J, l.Q, l.U, l.Kc
    N = np.linalg.inv(G @ Kc @ Gt.T)
    W = {"f": Kc @ Gt.T @ N, "tau": (J.T @ Kc @ Gt.T - U) @ N, "u": -N,
         "C_h": np.zeros((l.c, l.nw)), "C_o": -Gt.T @ N}
    R = {"f": Kc @ (Gt.T @ N @ G @ Kc - np.eye(l.c)) @ J,
         "tau": -Q - J.T @ Kc @ J + (J.T @ Kc @ Gt.T - U) @ N @ G @ Kc @ J,
         "u": -N @ G @ Kc @ J, "C_h": -J, "C_o": -Gt.T @ N @ G @ Kc @ J}
    return W, R


def paper_elastic(l):
    """(127), (128)."""
    Wf, Rf = paper_fully_actuated(l)
    H = np.linalg.inv(l.Kq - Rf["tau"])
    W = {v: Wf[v] + Rf[v] @ H @ Wf["tau"] for v in Wf}
    W["q"] = -H @ Wf["tau"]
    R = {v: Rf[v] @ H @ l.Kq for v in Rf}
    R["q"] = -H @ l.Kq
    return W, R


def paper_HLT(l):
    """(130)."""
    _, Rf = paper_fully_actuated(l)
    Wf, _ = paper_fully_actuated(l)
    H = np.linalg.inv(l.Kq - Rf["tau"])
    L = np.linalg.inv(l.Ks + l.Sigma - l.S.T @ Rf["tau"] @ H @ l.Kq @ l.S)
    T = l.S.T @ (np.eye(l.nq) + Rf["tau"] @ H) @ Wf["tau"]
    return H, L, T


def paper_soft(l, printed=False):
    """(131), (132); ``printed``: W_u^s with the paper's minus sign (erratum)."""
    Wf, Rf = paper_fully_actuated(l)
    H, L, T = paper_HLT(l)
    S, Kq, Ks, Sg = l.S, l.Kq, l.Ks, l.Sigma
    X = Wf["tau"] + Kq @ S @ L @ T
    W = {v: Wf[v] + Rf[v] @ H @ X for v in Wf}
    if printed:
        W["u"] = Wf["u"] + Rf["u"] @ H @ (Wf["tau"] - Kq @ S @ L @ T)
    W["eta"] = S.T @ Wf["tau"] + Sg @ L @ T + S.T @ Rf["tau"] @ H @ X   # as printed
    W.update(q=-H @ X, q_r=-S @ L @ T, sigma=-L @ T)
    P = H @ Kq @ S @ L @ Ks
    R = {v: Rf[v] @ P for v in Rf}
    R.update(eta=(S.T @ Rf["tau"] @ H @ Kq @ S - Sg) @ L @ Ks, q=-P, q_r=-S @ L @ Ks, sigma=-L @ Ks)
    return W, R


# ---------------------------------------------------------------------------------------------
# formulas == numeric canonical form
# ---------------------------------------------------------------------------------------------
@pytest.mark.parametrize("model", MODELS)
def test_symbolic_fgm_is_build_fgm(model, lin):
    """symbolic_fgm writes the FGM again with symbols: same variables, rows (names, order, refs)
    and, evaluated with the same matrices, the same blocks as graspkit.core.fgm.build_fgm."""
    from graspkit.symbolic.numeric import _eval, _matrices, _sizes

    sym, num = symbolic_fgm(model), build_fgm(lin, model)
    assert tuple(sym.variables) == num.names and sym.inputs == num.inputs
    assert [(e.name, e.ref) for e in sym.equations] == [(e.name, e.ref) for e in num.equations]
    env = _matrices(lin)
    sizes = _sizes(env)
    for eq in sym.equations:
        for v in sym.variables:
            block = sym.block(eq, v)
            got = np.zeros_like(num.block(eq.name, v)) if block.is_zero else _eval(block.expr(False), env, sizes)
            np.testing.assert_allclose(got, num.block(eq.name, v), atol=1e-14, err_msg=f"{model}: row {eq.name}, {v}")


@pytest.mark.parametrize("model", MODELS)
def test_formulas_match_numeric_canonical_form(model, lin, formulas):
    err = compare_numeric(formulas[model], build_fgm(lin, model))
    assert max(err.values()) < TOL, err


@pytest.mark.parametrize("model", MODELS)
def test_json_strings_read_back_and_match(model, lin, formulas):
    data = json.loads(json.dumps(formulas[model].to_dict()))
    err = compare_numeric(data, build_fgm(lin, model))
    assert max(err.values()) < TOL
    table = symbol_table()
    blocks = set(block_symbols().values())
    for text in data["definitions"].values():  # self-contained: block symbols only
        e = sp.parse_expr(text, local_dict=table)
        assert e.free_symbols - set(table[k] for k in ("c", "nq", "nw", "ns")) <= blocks


@pytest.mark.parametrize("model", MODELS)
def test_numeric_references_agree(model, lin):
    """The two numeric references agree: A_d^{-1} A_i (LU) and the closed form of graspkit.core.closed_form."""
    system = build_fgm(lin, model)
    a, b = numeric_coefficients(system, "lu"), numeric_coefficients(system, "auto")
    for v in system.dependent:
        for i in system.inputs:
            assert np.allclose(a[v][i], b[v][i], rtol=1e-10, atol=1e-12)


def test_numeric_reference_is_Ad_inverse_Ai(lin):
    """The numeric reference (A_d^{-1} A_i of graspkit.core.solve) solves A dy = 0."""
    system = build_fgm(lin, "soft_synergy")
    coef = numeric_coefficients(system)
    A = system.A
    for k in range(3):
        di = {"w": np.eye(3)[:, k], "sigma_r": np.zeros(2)}
        y = np.zeros(system.shape[1])
        for i, v in di.items():
            y[system.slice(i)] = v
        for v in system.dependent:
            y[system.slice(v)] = -sum(coef[v][i] @ di[i] for i in system.inputs)
        assert np.linalg.norm(A @ y) < 1e-10


# ---------------------------------------------------------------------------------------------
# formulas == Appendix D (with the errata)
# ---------------------------------------------------------------------------------------------
def _check(ours, W, R, inputs):
    for v in W:
        assert rel(ours["coef"][v][inputs[0]], W[v]) < TOL or np.linalg.norm(W[v]) == 0 and \
            np.linalg.norm(ours["coef"][v][inputs[0]]) < 1e-12, ("W", v)
        assert rel(ours["coef"][v][inputs[1]], R[v]) < TOL, ("R", v)


def test_rigid_equals_123_124(lin, formulas):
    W, R = paper_fully_actuated(lin)
    _check(evaluate(formulas["rigid"], lin), W, R, ("w", "q"))
    num = numeric_coefficients(build_fgm(lin, "rigid"))
    _check({"coef": num}, W, R, ("w", "q"))
    assert np.allclose(num["C_h"]["w"], 0) and np.allclose(num["C_h"]["q"], -lin.J)


def test_elastic_equals_127_128(lin, formulas):
    W, R = paper_elastic(lin)
    _check(evaluate(formulas["elastic"], lin), W, R, ("w", "q_r"))
    _check({"coef": numeric_coefficients(build_fgm(lin, "elastic"))}, W, R, ("w", "q_r"))


def test_definitions_equal_130(lin, formulas):
    H, L, T = paper_HLT(lin)
    d = evaluate(formulas["soft_synergy"], lin)["definitions"]
    assert rel(d["H"], H) < TOL and rel(d["L"], L) < TOL and rel(d["T"], T) < TOL
    Wf, Rf = paper_fully_actuated(lin)
    for v in ("f", "tau", "u", "C_o"):
        assert rel(d[f"Wf_{v}"], Wf[v]) < TOL and rel(d[f"Rf_{v}"], Rf[v]) < TOL


def test_soft_synergy_equals_131_132_with_erratum(lin, formulas):
    W, R = paper_soft(lin)
    ours = evaluate(formulas["soft_synergy"], lin)
    num = numeric_coefficients(build_fgm(lin, "soft_synergy"))
    W_ok = {v: b for v, b in W.items() if v != "eta"}
    _check(ours, W_ok, R, ("w", "sigma_r"))
    _check({"coef": num}, W_ok, R, ("w", "sigma_r"))
    # erratum (131): the printed W_u^s (minus K_q S L T) does not match
    printed, _ = paper_soft(lin, printed=True)
    assert rel(printed["u"], num["u"]["w"]) > 1e-3


def test_W_eta_131_sign_of_Sigma(formulas):
    """(131) prints W_eta = S^T W_tau + Sigma L T + ...; the FGM gives - Sigma L T (R_eta of (132)
    has the right - Sigma). With Sigma = 0 (the Linearization default) both agree."""
    for sigma in (True, False):
        l = random_lin(7, sigma=sigma)
        num = numeric_coefficients(build_fgm(l, "soft_synergy"))["eta"]["w"]
        printed = paper_soft(l)[0]["eta"]
        H, L, T = paper_HLT(l)
        fixed = printed - 2 * l.Sigma @ L @ T
        assert rel(fixed, num) < TOL
        assert (rel(printed, num) > 1e-3) == sigma
        assert rel(evaluate(formulas["soft_synergy"], l)["W"]["eta"], num) < TOL


# ---------------------------------------------------------------------------------------------
# structure: pivots, null-pivot fix, names
# ---------------------------------------------------------------------------------------------
def test_null_pivot_fix_is_the_papers_three_steps(formulas):
    log = [s for s in formulas["rigid"].log if s.startswith("null-pivot")]
    assert log[0].endswith("row w += (-G) * row f  [removes f]")
    assert log[1].endswith("row w += (-G*Kc) * row C_h  [removes C_h]")
    assert log[2].endswith("row w += (G*Kc) * row C_o  [removes C_o]")
    assert log[3].endswith("row w now pivots u on -G*Kc*Gt.T")


def test_printed_formulas_have_the_papers_shape(formulas):
    soft = formulas["soft_synergy"]
    names = [d.name for d in soft.definitions]
    assert names[-3:] == ["H", "L", "T"]
    assert to_str(soft.definitions[-3].expr()) == "(Kq - Rf_tau)**(-1)"
    assert to_str(soft.definitions[-1].expr()) == "S.T*(Identity(nq) + Rf_tau*H)*Wf_tau"
    assert to_str(soft.W("f")) == "Wf_f + Rf_f*H*(Wf_tau + Kq*S*L*T)"
    assert to_str(soft.W("u")) == "Wf_u + Rf_u*H*(Wf_tau + Kq*S*L*T)"
    assert to_str(soft.R("sigma")) == "-L*Ks"
    assert to_str(formulas["elastic"].W("q")) == "-H*Wf_tau"
    rigid = formulas["rigid"]
    assert to_str(rigid.W("f")) == "Kc*Gt.T*(G*Kc*Gt.T)**(-1)"
    assert to_str(rigid.R("f")) == "Kc*(Gt.T*(G*Kc*Gt.T)**(-1)*G*Kc - Identity(c))*J"
    assert to_str(rigid.W("tau")) == "(J.T*Kc*Gt.T - U)*(G*Kc*Gt.T)**(-1)"


def test_pivot_rules():
    m = block_symbols()
    a = Assumptions.default()
    assert a.admissible(expr_to_block(Identity(sp.Symbol("n"))))
    assert a.admissible(expr_to_block(-m["Kq"]))
    assert a.admissible(expr_to_block(-m["G"] * m["Kc"] * m["Gt"].T))
    assert a.admissible(expr_to_block(m["Kq"] * sp.Inverse(m["Kq"] + m["Q"])))
    assert not a.admissible(expr_to_block(m["Q"]))            # square, rank unknown
    assert not a.admissible(expr_to_block(m["J"]))            # not square
    assert not a.admissible(Block.zero(*m["Kq"].shape))       # zero block
    assert not a.admissible(expr_to_block(m["Kq"] + m["Q"]))  # a sum is not assumed full rank


def test_other_inputs_grasp_stiffness(lin):
    """u as input (grasp stiffness, §3): no null pivot, GEROME-B still matches the numbers."""
    cf = canonical_formulas(symbolic_fgm("soft_synergy", inputs=("u", "sigma_r")))
    err = compare_numeric(cf, build_fgm(lin, "soft_synergy", inputs=("u", "sigma_r")))
    assert max(err.values()) < TOL


def test_unstaged_elimination_matches(lin):
    cf = canonical_formulas("soft_synergy", staged=False)
    assert max(compare_numeric(cf, build_fgm(lin, "soft_synergy")).values()) < TOL


# ---------------------------------------------------------------------------------------------
# user-defined block systems
# ---------------------------------------------------------------------------------------------
def test_user_defined_system():
    n, m = sp.symbols("n m", integer=True, positive=True)
    K, P, B = MatrixSymbol("Kq", n, n), MatrixSymbol("P", n, m), MatrixSymbol("B", n, n)
    system = SymbolicSystem.from_exprs(
        {"x": n, "y": n, "z": m},
        {"x": {"x": K, "y": -K, "z": P}, "y": {"y": Identity(n), "x": B, "z": -P}}, inputs=("z",))
    cf = canonical_formulas(system)
    rng = np.random.default_rng(3)
    vals = {"Kq": _spd(rng, 4), "P": rng.normal(size=(4, 2)), "B": 0.2 * rng.normal(size=(4, 4))}
    A = np.block([[vals["Kq"], -vals["Kq"], vals["P"]], [vals["B"], np.eye(4), -vals["P"]]])
    X = np.linalg.solve(A[:, :8], A[:, 8:])
    got = evaluate(cf, vals)["W"]
    assert rel(np.vstack([got["x"], got["y"]]), X) < TOL
    # H: inverse of the Schur complement Kq^{-1}... of the second pivot; T: its compound coefficient
    assert [d.name for d in cf.definitions] == ["H", "T"]


def test_no_admissible_pivot_raises():
    n = sp.Symbol("n", integer=True, positive=True)
    A, B, P = (MatrixSymbol(k, n, n) for k in ("A", "B", "P"))
    system = SymbolicSystem.from_exprs({"x": n, "y": n, "z": n},
                                       {"e1": {"x": A, "y": Identity(n)}, "e2": {"x": B, "y": P, "z": Identity(n)}},
                                       inputs=("z",))
    with pytest.raises(SingularPivotError, match="'x'"):
        canonical_formulas(system)
    ok = SymbolicSystem.from_exprs({"x": n, "y": n, "z": n},
                                   {"e1": {"x": A, "y": Identity(n)}, "e2": {"x": B, "y": P, "z": Identity(n)}},
                                   inputs=("z",), invertible=[B - P * A])  # declared full rank
    cf = canonical_formulas(ok)
    assert any("null-pivot fix" in s for s in cf.log)
    rng = np.random.default_rng(5)
    vals = {k: rng.normal(size=(3, 3)) for k in "ABP"}
    M = np.block([[vals["A"], np.eye(3), np.zeros((3, 3))], [vals["B"], vals["P"], np.eye(3)]])
    X = np.linalg.solve(M[:, :6], M[:, 6:])
    got = evaluate(cf, vals)["W"]
    assert rel(np.vstack([got["x"], got["y"]]), X) < TOL


def test_force_controlled_synergies_report_singular_pivot():
    """eta as input: sigma's only full-rank block would be a Schur complement (a sum), which
    Definition 1 does not assume invertible -> reported, not guessed."""
    with pytest.raises(SingularPivotError):
        canonical_formulas(symbolic_fgm("soft_synergy", inputs=("w", "eta")))


# ---------------------------------------------------------------------------------------------
# report formats and speed
# ---------------------------------------------------------------------------------------------
@pytest.mark.parametrize("model", MODELS)
def test_runs_in_well_under_a_second(model):
    t = time.perf_counter()
    for fmt in ("text", "latex", "json"):
        symbolic_report(model, fmt)
    # measured 0.1 s (rigid) to 0.35 s (soft_synergy) for the three formats; 3 s is CI headroom
    assert time.perf_counter() - t < 3.0


def test_report_formats():
    latex = symbolic_report("soft_synergy", "latex")
    assert r"W_{f} &= W^{f}_{f} + R^{f}_{f} H \left(W^{f}_{\tau} + K_{q} \bar{S} L T\right)" in latex
    assert r"H &= \left(K_{q} - R^{f}_{\tau}\right)^{-1}" in latex
    assert r"{}^{b}G K_{c} {}^{b}\bar{G}_{t}^{T}" in latex
    text = symbolic_report("soft_synergy", "text")
    assert "W_u = Wf_u + Rf_u*H*(Wf_tau + Kq*S*L*T)" in text
    data = json.loads(symbolic_report("soft_synergy", "json"))
    assert {"H", "L", "T"} <= set(data["definitions"]) and set(data["W"]) == set(data["R"])
    assert set(data["W"]) == {"f", "tau", "eta", "u", "C_h", "C_o", "q", "q_r", "sigma"}
    shapes = {k: tuple(v) for k, v in data["shapes"].items()}
    parse_formula(data["W"]["f"], {k: tuple(sp.sympify(x, locals=symbol_table()) for x in s)
                                   for k, s in shapes.items()})
    with pytest.raises(ValueError):
        symbolic_report("soft_synergy", "html")


@pytest.mark.parametrize("model", MODELS)
def test_latex_is_one_align_block(model):
    """``--format latex``: comments, then one complete amsmath ``align`` environment: one ``&=`` per
    line, lines joined by ``\\\\``, each equation number tagged once, and every line parses as math
    (matplotlib's mathtext, an independent TeX-subset parser)."""
    import re

    from matplotlib.mathtext import MathTextParser

    latex = symbolic_report(model, "latex")
    lines = latex.splitlines()
    assert all(ln.startswith("%") for ln in lines[:lines.index(r"\begin{align}")])
    assert lines[-1] == r"\end{align}" and latex.count(r"\begin{align}") == 1
    body = lines[lines.index(r"\begin{align}") + 1:-1]
    assert all(ln.endswith(" \\\\") for ln in body[:-1]) and not body[-1].endswith("\\\\")
    tags = re.findall(r"\\tag\{([^}]*)\}", latex)
    assert "44" in tags and len(tags) == len(set(tags))
    parser = MathTextParser("agg")
    for ln in body:
        assert ln.count("&=") == 1, ln
        assert ln.count("{") == ln.count("}"), ln
        math = re.sub(r"\\tag\{[^}]*\}|\\notag|\\\\$", "", ln).replace("&=", "=").strip()
        parser.parse(f"${math}$")


def test_markdown_for_notebooks():
    md = symbolic_report("soft_synergy", "markdown")
    assert md.startswith("### GEROME-B canonical form, model `soft_synergy`")
    assert md.count("$$\n\\begin{aligned}") == 3 and md.count("\\end{aligned}\n$$") == 3   # definitions, W, R
    assert r"W_{f} &= W^{f}_{f} + R^{f}_{f} H" in md and r"&& \text{(123)}" in md
    assert "REFERENCE_NUMBERS" not in md + symbolic_report("soft_synergy", "text")
