"""The what-if Python API: immutable grasps, ``with_*`` variants, labelled results.

Each ``with_*`` variant must equal loading the config file with the same change written into the
YAML (linearisation matrices and the whole JSON report, bit for bit up to round-off), must re-use
the loaded hand model, and no call may change the grasp it is called on.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import yaml

import graspkit
from graspkit.api import GraspProblem
from graspkit.report.labelled import LabelledArray

ROOT = Path(__file__).resolve().parents[1]
CFG = ROOT / "configs"
MATRICES = ("G", "Gt", "J", "Q", "U", "Kc", "Kq", "S", "Ks")


def _fresh(tmp_path: Path, name: str, edit) -> GraspProblem:
    """Load ``configs/<name>.yaml`` after ``edit(data)`` changed its YAML mapping (written to tmp)."""
    data = yaml.safe_load((CFG / f"{name}.yaml").read_text())
    edit(data)
    p = tmp_path / f"{name}_edited.yaml"
    p.write_text(yaml.safe_dump(data, sort_keys=False))
    return graspkit.load(p)


def _same(a: GraspProblem, b: GraspProblem) -> None:
    la, lb = a.linearization, b.linearization
    for k in MATRICES:
        x, y = getattr(la, k), getattr(lb, k)
        assert (x is None) == (y is None), k
        if x is not None:
            np.testing.assert_allclose(x, y, rtol=1e-12, atol=1e-12, err_msg=k)
    np.testing.assert_allclose(a.built.preload, b.built.preload, atol=1e-12)
    ra, rb = a.analyze().to_dict(), b.analyze().to_dict()
    ra.pop("config"), rb.pop("config")
    assert json.dumps(ra, sort_keys=True) == json.dumps(rb, sort_keys=True)


@pytest.fixture(scope="module")
def precision():
    return graspkit.load(CFG / "paper_precision_synergy.yaml")


@pytest.fixture(scope="module")
def allegro():
    return graspkit.load(CFG / "allegro_tripod.yaml")


def test_with_joints_equals_edited_file(allegro, tmp_path):
    g2 = allegro.with_joints({"joint_1.0": 0.9, "joint_13.0": 0.7})
    _same(g2, _fresh(tmp_path, "allegro_tripod", lambda d: d["joints"].update({"joint_1.0": 0.9, "joint_13.0": 0.7})))
    assert g2.hand.model is allegro.hand.model               # the loaded model is re-used, not parsed again
    assert g2.hand is not allegro.hand and g2.hand.data is not allegro.hand.data
    bundled = yaml.safe_load((CFG / "allegro_tripod.yaml").read_text())["joints"]["joint_1.0"]
    assert g2.hand.configuration()["joint_1.0"] == 0.9 and allegro.hand.configuration()["joint_1.0"] == bundled != 0.9
    assert not np.allclose(g2.linearization.J, allegro.linearization.J)     # the change is real


def test_with_preload_equals_edited_file(precision, allegro, tmp_path):
    def edit(d):
        d["preload"] = {"squeeze": 1.5, "external_wrench": [0.0, -2.0, 0.0]}
    _same(precision.with_preload(squeeze=1.5), _fresh(tmp_path, "paper_precision_synergy", edit))
    f = {"thumb": [0.0, 0.0, 3.0], "index": [0.0, 0.0, 3.0], "middle": [0.0, 0.0, 3.0]}
    g = allegro.with_preload(squeeze=3.0)
    assert g.built.preload_source == "squeeze"
    _same(g, _fresh(tmp_path, "allegro_tripod", lambda d: d["preload"].update({"squeeze": 3.0})))
    flat = precision.with_preload([1.0, 1.0, -1.0, 1.0])          # one vector in contact order
    np.testing.assert_allclose(flat.built.preload, precision.built.preload)
    with pytest.raises(graspkit.ConfigError, match="with_preload: preload: the preload does not balance"):
        allegro.with_preload(f)           # 3 N along each normal: the normals do not sum to zero, refused as in a file


def test_with_synergies_equals_edited_file(precision, tmp_path):
    S = np.array([[-0.3], [0.0], [0.3], [0.0]])
    _same(precision.with_synergies(S), _fresh(
        tmp_path, "paper_precision_synergy",
        lambda d: d["synergies"].update({"matrix": {"j1": [-0.3], "j3": [0.3]}})))
    two = precision.with_synergies(np.array([[1.0, 0], [0, 1], [-1, 0], [0, 1]]), names=["squeeze", "tilt"])
    assert two.linearization.S.shape == (4, 2) and two.built.synergy_names == ["squeeze", "tilt"]
    el = graspkit.load(CFG / "paper_precision.yaml").with_synergies(S)      # elastic -> soft_synergy
    assert el.config.actuation == "soft_synergy" and el.linearization.S is not None


def test_with_contacts_equals_edited_file(allegro, tmp_path):
    def edit(d):
        d["contacts"][0]["model"] = "soft_finger"
        d["preload"] = {"squeeze": 2.0, "external_wrench": [0.0] * 6}
    g = allegro.with_contacts({"thumb": {"model": "soft_finger"}})
    _same(g, _fresh(tmp_path, "allegro_tripod", edit))
    assert g.linearization.c == allegro.linearization.c + 1
    from graspkit.exceptions import ArgumentError, UnknownName

    with pytest.raises(UnknownName, match="did you mean 'thumb'"):
        allegro.with_contacts({"thum": {"model": "soft_finger"}})
    with pytest.raises(ArgumentError, match="either forces or squeeze"):
        allegro.with_preload([0.0] * 9, squeeze=1.0)
    with pytest.raises(ArgumentError, match="S must have 16 rows"):
        allegro.with_synergies(np.ones((4, 1)))


def test_with_object_pose_equals_edited_file(allegro, tmp_path):
    pos = [0.108, 0.022, 0.011]
    g = allegro.with_object_pose(position=pos, rpy=[0.0, 0.0, 0.3])
    _same(g, _fresh(tmp_path, "allegro_tripod", lambda d: d["object"]["pose"].update({"position": pos,
                                                                                       "rpy": [0.0, 0.0, 0.3]})))
    assert not np.allclose(g.linearization.G, allegro.linearization.G)


def _snapshot(g: GraspProblem) -> str:
    lin = g.linearization
    d = {"config": g.config.model_dump(), "z": g.hand.z.tolist(), "q": g.hand.q.tolist(),
         "preload": g.built.preload.tolist(),
         "lin": {k: None if getattr(lin, k) is None else np.asarray(getattr(lin, k)).tolist() for k in MATRICES}}
    return json.dumps(d, sort_keys=True, default=str)


def test_no_call_mutates_a_grasp(allegro):
    before = _snapshot(allegro)
    report = json.dumps(allegro.analyze().to_dict(), sort_keys=True)
    allegro.with_joints({"joint_1.0": 1.0}).analyze()
    allegro.with_preload(squeeze=5.0).respond(sigma_r=[1.0, 0.0])
    allegro.with_synergies(np.ones((16, 1))).analyze()
    allegro.with_contacts({"index": {"stiffness": 500.0}}).analyze()
    allegro.with_object_pose(position=[0.1, 0.02, 0.0]).analyze()
    allegro.respond(sigma_r=[0.0, 1.0])
    allegro.analyze().compliance
    allegro.forces(mu=0.5)                                  # the #15 entry points share the cached grasp too
    allegro.quality(mu=0.5)
    allegro.modes()
    assert _snapshot(allegro) == before
    assert json.dumps(allegro.analyze().to_dict(), sort_keys=True) == report


def test_report_built_later_is_the_report_of_the_analysis(allegro):
    """The report dict is assembled on first use: made after other calls on the grasp (and on its
    variants, which share the hand model), it is the one made right after analyze, and it is
    built once."""
    now = allegro.analyze()
    expected = json.dumps(now.to_dict(), sort_keys=True)
    later = allegro.analyze()
    allegro.with_joints({"joint_1.0": 1.0}).analyze().to_dict()
    allegro.respond(sigma_r=[0.0, 1.0])
    allegro.modes()
    allegro.forces(mu=0.5)
    assert json.dumps(later.to_dict(), sort_keys=True) == expected
    assert later.to_dict() is later.to_dict() and later.report is later.to_dict()
    assert later.to_dict()["subspaces_info"]["methods_agree"] is True


def test_a_grasp_cannot_be_changed_in_place(allegro):
    with pytest.raises(TypeError):
        allegro.config.joints["joint_1.0"] = 0.9          # was silently ignored before
    with pytest.raises(TypeError, match="with_joints"):
        allegro.config.actuation = "elastic"
    with pytest.raises(TypeError, match="immutable"):
        allegro.path = "x.yaml"
    with pytest.raises(ValueError):
        allegro.built.preload[0] = 1.0                    # the built arrays are read-only
    with pytest.raises(ValueError):
        allegro.linearization.G[0, 0] = 1.0               # and so are the cached linearisation's
    assert isinstance(allegro.config.contacts, tuple)


def test_labels_of_results(precision, allegro):
    a = precision.analyze()
    C = a.compliance
    assert C.rows == ("u.x", "u.y", "u.rz") and C.cols == ("w.x", "w.y", "w.rz")
    assert C["u.x", "w.x"] == pytest.approx(0.5129, abs=5e-5)            # paper §9.1, C_g (1,1)
    np.testing.assert_allclose(np.asarray(a.stiffness) @ np.asarray(C), np.eye(3), atol=1e-9)
    assert a.internal_forces.rows == ("c1.fx", "c1.fy", "c2.fx", "c2.fy") and a.internal_forces.cols == ("h1",)
    assert a.force_transmission.cols == ("w.x", "w.y", "w.rz")
    r = precision.respond(sigma_r=[1.0])
    f = r.labelled("f")
    assert f["c1.fx"] == pytest.approx(0.9039, abs=5e-5) and f["c2.fx"] == pytest.approx(-0.9039, abs=5e-5)
    assert r.labels("q") == ["j1", "j2", "j3", "j4"] and r.labels("sigma_r") == ["sigma_r.squeeze"]
    assert r.labels("tau")[0] == "tau.j1"
    ra = allegro.respond(sigma_r=[1.0, 0.0])
    assert ra.labels("u") == ["u.x", "u.y", "u.z", "u.rx", "u.ry", "u.rz"]
    assert ra.labels("sigma_r") == ["sigma_r.close_all", "sigma_r.thumb_opposition"]
    assert ra.labels("f")[:3] == ["thumb.fx", "thumb.fy", "thumb.fz"]
    d = json.loads(r.to_json())
    assert d["f"]["labels"] == list(f.rows) and d["f"]["values"][0] == pytest.approx(0.9039, abs=5e-5)


def test_labelled_array():
    A = LabelledArray([[1.0, 2.0], [3.0, 4.0]], rows=("a", "b"), cols=("x", "y"), name="A")
    assert A["b", "x"] == 3.0 and A["a"]["y"] == 2.0 and A.col("y")["b"] == 4.0
    assert A.T["y", "a"] == 2.0
    with pytest.raises(KeyError, match="did you mean 'a'"):
        A["aa"]
    src = np.ones(2)
    v = LabelledArray(src, rows=("p", "q"))
    src[0] = 5.0                                           # a copy: the caller's array stays theirs
    assert v["p"] == 1.0
    with pytest.raises(ValueError):
        v.values[0] = 2.0
    with pytest.raises(ValueError, match="row labels"):
        LabelledArray(np.ones(3), rows=("p", "q"))
    d = json.loads(A.to_json())
    assert d == {"name": "A", "unit": "", "rows": ["a", "b"], "cols": ["x", "y"], "values": [[1.0, 2.0], [3.0, 4.0]]}
    assert A == LabelledArray(d["values"], d["rows"], d["cols"])
    assert "x" in repr(A) and "b" in repr(A)
    md = A._repr_markdown_().splitlines()                 # notebooks
    assert md[2] == "| | `x` | `y` |" and md[4] == "| `a` | 1 | 2 |" and md[5] == "| `b` | 3 | 4 |"


def test_to_frame(precision):
    pd = pytest.importorskip("pandas")
    df = precision.analyze().compliance.to_frame()
    assert list(df.index) == ["u.x", "u.y", "u.rz"] and list(df.columns) == ["w.x", "w.y", "w.rz"]
    assert df.loc["u.x", "w.x"] == pytest.approx(0.5129, abs=5e-5)
    long = precision.respond(sigma_r=[1.0]).to_frame()
    assert isinstance(long, pd.DataFrame) and set(long.columns) == {"variable", "label", "value"}
    row = long[(long.variable == "f") & (long.label == "c1.fx")]
    assert float(row.value.iloc[0]) == pytest.approx(0.9039, abs=5e-5)
