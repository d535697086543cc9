"""Bundled data inside the package, bundled config names, and the structured errors (issue #12).

The wheel itself is built, installed in a clean venv and run by ``.ci/run``; these tests check, from
the checkout, what that relies on.
"""

from __future__ import annotations

import fnmatch
import json
import os
import re
from pathlib import Path

import pytest
from typer.testing import CliRunner

import graspkit
from graspkit.cli import app
from graspkit.config.reader import config_path
from graspkit.exceptions import ArgumentError, GraspkitError, UnknownName
from graspkit.models import bundled_configs, bundled_models, configs_dir, models_dir

ROOT = Path(__file__).resolve().parents[1]
PKG = ROOT / "graspkit"


def test_models_live_in_the_package():
    assert models_dir() == PKG / "models"
    models = bundled_models()
    assert {"paper_precision", "paper_power", "human_paradigmatic"} <= set(models)
    assert all(p.is_file() and p.is_relative_to(PKG) for p in models.values())
    assert (models_dir() / "human_paradigmatic" / "santello_synergies.csv").is_file()


def test_bundled_configs_are_the_repository_configs():
    assert configs_dir().resolve() == (ROOT / "configs").resolve()
    assert set(bundled_configs()) == {p.stem for p in (ROOT / "configs").glob("*.yaml")}


def test_package_data_covers_every_bundled_file():
    """Every file under graspkit/models and graspkit/configs matches a package-data pattern of
    pyproject.toml, so a wheel holds it (a new kind of data file must be added there)."""
    text = (ROOT / "pyproject.toml").read_text()          # (tomllib is 3.11+; the package supports 3.10)
    block = re.search(r"\[tool\.setuptools\.package-data\]\s*graspkit\s*=\s*\[(.*?)\]", text, re.S).group(1)
    patterns = re.findall(r'"([^"]+)"', block)
    files = [p.relative_to(PKG).as_posix() for d in ("models", "configs") for p in (PKG / d).rglob("*")
             if p.is_file() and "__pycache__" not in p.parts and p.suffix != ".pyc"]
    files = [f for f in files if f != "models/__init__.py"]          # a module, shipped as code
    missing = [f for f in files if not any(fnmatch.fnmatch(f, pat) for pat in patterns)]
    assert files and not missing, missing
    assert "py.typed" in patterns and (PKG / "py.typed").is_file()


def test_bundled_config_name_from_another_folder(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert config_path("human_tripod") == bundled_configs()["human_tripod"]
    assert config_path("missing.yaml") == Path("missing.yaml")           # a path stays a path
    res = CliRunner().invoke(app, ["analyze", "paper_precision_synergy", "--format", "json"])
    assert res.exit_code == 0, res.output
    report = json.loads(res.stdout)
    assert report["fgm"]["shape"] == [29, 33] and report["model"]["hand"] == "paper_precision"
    assert graspkit.load("paper_precision").system().shape == (23, 30)
    res = CliRunner().invoke(app, ["analyze", "no_such_config"])
    assert res.exit_code == 2 and "file not found" in res.stderr and "Traceback" not in res.stderr
    assert os.getcwd() == str(tmp_path)


def test_unknown_name_is_the_one_did_you_mean():
    err = UnknownName("subspace", "pure_sqeeze", ["pure_squeeze", "kinematic", "redundant"])
    assert str(err) == ("unknown subspace 'pure_sqeeze'; did you mean 'pure_squeeze'? "
                        "(choose one of pure_squeeze, kinematic, redundant)")
    assert err.kind == "subspace" and err.name == "pure_sqeeze" and err.suggestions == ("pure_squeeze",)
    assert isinstance(err, KeyError) and isinstance(err, GraspkitError)
    far = UnknownName("joint", "zzz", [f"j{k}" for k in range(30)], where="of hand h")
    assert str(far) == "unknown joint 'zzz' of hand h" and far.hint == ""      # long lists are not printed
    with pytest.raises(UnknownName, match="unknown actuation model 'elastc'; did you mean 'elastic'"):
        from graspkit.core.fgm import build_fgm
        from paper_cases import precision_linearization

        build_fgm(precision_linearization(), "elastc")


def test_argument_errors_are_value_errors_not_rank_errors():
    from graspkit.core.fgm import build_fgm
    from graspkit.core.solve import find_x
    from graspkit.exceptions import RankError
    from paper_cases import precision_linearization

    system = build_fgm(precision_linearization(), "elastic")
    with pytest.raises(ArgumentError, match="input w: expected 3 values, got 2") as ei:
        find_x(system, {"w": [1.0, 2.0]})
    assert isinstance(ei.value, ValueError) and not isinstance(ei.value, RankError)
    with pytest.raises(ArgumentError, match="needs exactly 7 input components"):
        system.with_inputs(("w",))


def test_result_records_have_to_dict():
    from graspkit.core.fgm import build_fgm
    from graspkit.core.solve import canonical_form, solution_space
    from graspkit.report.analysis import to_json
    from paper_cases import precision_linearization

    system = build_fgm(precision_linearization(), "elastic")
    cf = canonical_form(system).to_dict()
    assert cf["inputs"] == ["w", "q_r"] and len(cf["coef"]["u"]["w"]) == 3
    ns = solution_space(system).to_dict()
    assert ns["dim"] == 7 and ns["decision"]["rank"] == 23          # 23x30 FGM (125), nullity 7
    json.loads(to_json({"cf": cf, "ns": ns}))
