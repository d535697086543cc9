"""Hostile candidate files, --require expressions and --set values (issue #13)."""

from __future__ import annotations

import io
import zipfile

import numpy as np
import pytest
from numpy.lib import format as npf

from .harness import CONFIGS, assert_one_line, digest, run

CFG = CONFIGS / "paper_precision_synergy.yaml"
S_OK = "[[0.3], [0.0], [-0.3], [0.0]]"

YAML_CASES = [
    ("number", "candidates: 5\n", ["candidates", "list"]),
    ("null", "candidates: null\n", ["candidates", "list"]),
    ("string", "candidates: abc\n", ["candidates", "list"]),
    ("mapping", "candidates: {a: 1}\n", ["candidates", "list"]),
    ("list_of_strings", "candidates: [a, b]\n", ["candidates[0]", "matrix"]),
    ("ragged", "candidates: [[[1, 2], [3]]]\n", ["candidates[0]", "equal length"]),
    ("no_S", "candidates: [{name: x}]\n", ["candidates[0]", "'S'"]),
    ("S_number", "candidates: [{S: 3}]\n", ["candidates[0].S", "matrix"]),
    ("S_nested_deep", "candidates: [" + "[" * 40 + "1" + "]" * 40 + "]\n", ["c.yaml"]),
    ("joint_names_number", f"joint_names: 4\ncandidates: [{S_OK}]\n", ["joint_names", "list"]),
    ("Ks_text", f"Ks: soft\ncandidates: [{S_OK}]\n", ["Ks"]),
    ("wrong_rows", "candidates: [[[1], [2], [3]]]\n", ["rows"]),
    ("empty_list", "candidates: []\n", ["no candidates"]),
    ("empty_file", "", ["empty"]),
    ("alias_bomb", "a: &a [" + ",".join(["0.1"] * 9) + "]\n" + "".join(
        f"{c}: &{c} [" + ",".join(["*" + p] * 9) + "]\n" for p, c in zip("abcdefg", "bcdefgh"))
     + "candidates: [*h]\n", ["GRASPKIT_MAX_YAML_NODES"]),
    ("infinite", "candidates: [[[.inf], [0], [0], [0]]]\n", ["not finite"]),
    ("sexagesimal", "candidates: [[[1:30], [0], [0], [0]]]\n", ["sexagesimal"]),
]


@pytest.mark.parametrize("case,text,parts", YAML_CASES, ids=[c[0] for c in YAML_CASES])
def test_hostile_yaml_candidates(tmp_path, case, text, parts):
    cands = tmp_path / "c.yaml"
    cands.write_text(text)
    before = digest([tmp_path])
    assert_one_line(run(["batch", CFG, "--synergies", cands]), "c.yaml", *parts)
    assert digest([tmp_path]) == before


def _npy_bytes(header_shape, dtype="<f8", data=b"") -> bytes:
    buf = io.BytesIO()
    npf.write_array_header_1_0(buf, {"descr": dtype, "fortran_order": False, "shape": header_shape})
    return buf.getvalue() + data


def _write(tmp, case) -> object:
    p = tmp / ("c.npz" if "npz" in case else "c.npy")
    if case == "complex_npy":
        np.save(p, np.ones((2, 4, 1)) * (1 + 2j))
    elif case == "complex_npz":
        np.savez(p, S=np.ones((2, 4, 1)) * (1 + 1j))
    elif case == "complex_Ks_npz":
        np.savez(p, S=np.ones((2, 4, 1)), Ks=np.array([1 + 1j]))
    elif case == "object_npy":
        np.save(p, np.array([[1], "x"], dtype=object), allow_pickle=True)
    elif case == "strings_npy":
        np.save(p, np.array([["a", "b"]]))
    elif case == "huge_declared_npy":                       # 12.8 GB declared, 200 bytes on disk
        p.write_bytes(_npy_bytes((100000, 16, 1000)))
    elif case == "huge_declared_npz":
        with zipfile.ZipFile(p, "w", zipfile.ZIP_DEFLATED) as z:
            z.writestr("S.npy", _npy_bytes((100000, 16, 1000)))
    elif case == "many_arrays_npz":                         # each small, together over the limit
        with zipfile.ZipFile(p, "w", zipfile.ZIP_DEFLATED) as z:
            for k in range(1, 40):
                z.writestr(f"s{k}.npy", _npy_bytes((1000, 4, 8000)))
    elif case == "truncated_npy":
        p.write_bytes(_npy_bytes((10, 4, 1), data=b"\0" * 16))
    elif case == "not_zip_npz":
        p.write_bytes(b"PK\x03\x04 definitely not a zip")
    elif case == "bad_magic_npy":
        p.write_bytes(b"\x93NUMPY\x09\x09garbage")
    elif case == "nan_npy":
        a = np.ones((2, 4, 1))
        a[1, 2, 0] = np.nan
        np.save(p, a)
    return p


NPY_CASES = [("complex_npy", ["complex"]), ("complex_npz", ["complex"]), ("complex_Ks_npz", ["complex"]),
             ("object_npy", ["objects"]), ("strings_npy", ["numbers"]),
             ("huge_declared_npy", ["GRASPKIT_MAX_ARRAY_BYTES"]), ("huge_declared_npz", ["GRASPKIT_MAX_ARRAY_BYTES"]),
             ("many_arrays_npz", ["GRASPKIT_MAX_ARRAY_BYTES"]), ("truncated_npy", ["c.npy"]),
             ("not_zip_npz", ["npz"]), ("bad_magic_npy", ["npy"]), ("nan_npy", ["candidate 1", "not finite"])]


@pytest.mark.parametrize("case,parts", NPY_CASES, ids=[c[0] for c in NPY_CASES])
def test_hostile_array_candidates(tmp_path, case, parts):
    p = _write(tmp_path, case)
    before = digest([tmp_path])
    assert_one_line(run(["batch", CFG, "--synergies", p], memory=1024 ** 3), p.name, *parts)   # 1 GB address space
    assert digest([tmp_path]) == before


def test_synergy_file_of_a_config_is_checked_too(tmp_path):
    import yaml

    (tmp_path / "S.npy").write_bytes(_npy_bytes((100000, 100000)))
    cfg = yaml.safe_load(CFG.read_text())
    cfg["synergies"] = {"file": "S.npy"}
    (tmp_path / "g.yaml").write_text(yaml.safe_dump(cfg))
    assert_one_line(run(["validate", tmp_path / "g.yaml"], memory=1024 ** 3), "synergies.file",
                    "GRASPKIT_MAX_ARRAY_BYTES")


@pytest.mark.parametrize("csv_text,parts", [("j1,1+2j\nj2,0\nj3,0\nj4,0\n", ["c.csv"]),
                                            ("j1,j2,j3,j4\n1,2,3\n", ["line 2"]),
                                            ("j1,j2,j3,j4\n1,2,3,x\n", ["line 2"])])
def test_hostile_csv_candidates(tmp_path, csv_text, parts):
    p = tmp_path / "c.csv"
    p.write_text(csv_text)
    assert_one_line(run(["batch", CFG, "--synergies", p]), *parts)


REQUIRE = [
    ("(" * 5000 + "pure_squeeze" + ")" * 5000, "GRASPKIT_MAX_REQUIRE_CHARS"),
    ("not " * 400 + "near", "GRASPKIT_MAX_REQUIRE_DEPTH"),
    ("-" * 1500 + "1 > 0", "GRASPKIT_MAX_REQUIRE_DEPTH"),
    ("(" * 250 + "near" + ")" * 250, "nested"),
    ("__import__('os').system('echo hi')", "not allowed"),
    ("margin.real > 0", "not allowed"),
    ("(lambda: 1)()", "not allowed"),
    ("near == 'yes'", "not allowed"),
    ("pure_squeeze >= 1 and " * 200 + "near", "GRASPKIT_MAX_REQUIRE_CHARS"),
    ("margin ** 999999 > 1", "not allowed"),
]


@pytest.mark.parametrize("expr,part", REQUIRE, ids=[f"require{k}" for k in range(len(REQUIRE))])
def test_hostile_require(tmp_path, expr, part):
    cands = tmp_path / "c.yaml"
    cands.write_text(f"candidates: [{S_OK}]\n")
    line = assert_one_line(run(["batch", CFG, "--synergies", cands, "--require", expr]), "--require", part)
    assert len(line) < 700


@pytest.mark.parametrize("sets,fmt", [(["sigma_r=1e308"], "json"), (["sigma_r=1e308"], "text"),
                                      (["sigma_r=1e400"], "json"), (["sigma_r=nan"], "json"),
                                      (["w=1,2"], "json"), (["sigma_r=1", "sigma_r=2"], "json"),
                                      (["sigma_r=1,x"], "json"), (["=1"], "json")])
def test_hostile_set(sets, fmt):
    args = ["respond", CFG, "-f", fmt]
    for s in sets:
        args += ["--set", s]
    assert_one_line(run(args), "--set")


def test_respond_large_but_finite_is_a_result():
    import json

    res = run(["respond", CFG, "-f", "json", "--set", "sigma_r=1e100"])
    assert res.rc == 0, res.err
    d = json.loads(res.out)
    assert all(np.isfinite(v).all() for v in d.values())
    small = json.loads(run(["respond", CFG, "-f", "json", "--set", "sigma_r=1"]).out)
    f, f1 = np.array(d["f"]), np.array(small["f"])
    assert np.abs(f - 1e100 * f1).max() <= 1e-9 * 1e100 * np.abs(f1).max()          # linear: scaled by 1e100


@pytest.mark.parametrize("args,part", [(["view", CFG, "--port", "abc"], "'--port'"),
                                       (["view", CFG, "--scale", "big"], "'--scale'"),
                                       (["analyze"], "Missing argument"),
                                       (["analyze", CFG, "--bogus"], "--bogus"),
                                       (["analyze", CFG, "--format", "pdf"], "'--format'"),
                                       (["nosuchcommand"], "nosuchcommand")])
def test_usage_errors_are_one_line(args, part):
    assert_one_line(run(args), "graspkit", part, "-h")
