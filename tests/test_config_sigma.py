"""Non-constant synergies from YAML (Σ ≠ 0, eqs. 30-33): ``synergies.hessian``.

Checked against an independent path: the same map written as a Python function q_r = f(σ)
(quadratic), whose S and Σ linearize() takes by central finite differences.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

import graspkit
from graspkit.kinematics.grasp import linearize

ROOT = Path(__file__).resolve().parents[1]
CFG = ROOT / "configs"


@pytest.fixture(scope="module")
def sigma_grasp():
    return graspkit.load(CFG / "paper_precision_sigma.yaml")


def test_sigma_from_the_hessian(sigma_grasp):
    lin = sigma_grasp.linearization
    tau = lin.J.T @ lin.preload                               # τ̄ = Jᵀ f̄
    np.testing.assert_allclose(lin.Sigma, [[0.5 * tau[0] - 0.5 * tau[2]]], rtol=1e-12)   # eq. (31)
    assert abs(lin.Sigma[0, 0]) > 0.1
    np.testing.assert_allclose(lin.S[:, 0], [-0.2866, 0.0034, 0.2866, -0.0034])


def test_equals_the_synergy_function_path(sigma_grasp):
    """The same map as q_r = z + S σ + ½ σ² h (finite differences in linearize): same Σ, same response."""
    g = sigma_grasp.grasp
    S = np.array([-0.2866, 0.0034, 0.2866, -0.0034])
    h = np.array([0.5, 0.0, -0.5, 0.0])
    z = g.hand.z

    def f(s):
        return z + S * s[0] + 0.5 * h * s[0] ** 2

    other = dataclasses.replace(g, S=None, S_hessian=None, synergy_function=f, sigma_ref=np.zeros(1))
    lin_f = linearize(other)
    np.testing.assert_allclose(lin_f.Sigma, sigma_grasp.linearization.Sigma, rtol=1e-6)
    np.testing.assert_allclose(lin_f.S, sigma_grasp.linearization.S, atol=1e-9)
    from graspkit.core.fgm import build_fgm
    from graspkit.core.solve import find_x

    a = find_x(build_fgm(lin_f, "soft_synergy"), {"sigma_r": [1.0]}).values["f"]
    b = sigma_grasp.respond(sigma_r=[1.0])["f"]
    np.testing.assert_allclose(a, b, rtol=1e-6, atol=1e-9)


def test_sigma_changes_the_synergy_response(sigma_grasp):
    """Σ enters L = (K_σ + Σ - ...)^-1: the force per unit σ_r differs from the constant-S grasp's
    (0.9039 N, §9.1)."""
    const = graspkit.load(CFG / "paper_precision_synergy.yaml")
    f_sigma = sigma_grasp.respond(sigma_r=[1.0])["f"][0]
    f_const = const.respond(sigma_r=[1.0])["f"][0]
    assert f_const == pytest.approx(0.9039, abs=5e-5) and abs(f_sigma - f_const) > 0.05


def test_hessian_errors(tmp_path):
    import yaml

    base = yaml.safe_load((CFG / "paper_precision_sigma.yaml").read_text())
    for hess, msg in (({"j9": 0.5}, "synergies.hessian.j9: unknown joint 'j9'"),
                      ({"j1": [[1.0, 0.0], [0.0, 1.0]]}, "synergies.hessian.j1: must be 1x1"),
                      ({"j1": [[1.0, 2.0], [0.0, 1.0]]}, "symmetric")):
        d = dict(base, synergies=dict(base["synergies"], hessian=hess))
        p = tmp_path / "h.yaml"
        p.write_text(yaml.safe_dump(d))
        with pytest.raises(graspkit.ConfigError, match=msg.replace("(", r"\(")):
            graspkit.load(p)
