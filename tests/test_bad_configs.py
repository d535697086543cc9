"""Every bad configuration gives one stderr line naming the file, the field path and the problem,
exit status 2, no traceback (issue #4)."""

from __future__ import annotations

import copy
import math
import subprocess
import sys
from pathlib import Path

import pytest
import yaml
from typer.testing import CliRunner

from graspkit.cli import app
from graspkit.config.build import build_grasp
from graspkit.config.reader import read_yaml
from graspkit.config.schema import validate_mapping
from graspkit.exceptions import ConfigError, GraspkitError

HERE = Path(__file__).parent
BAD = HERE / "bad_configs"
ROOT = HERE.parent

# file -> (field path expected in the message (None: no field), fragment of the problem)
CASES = {
    "yaml_syntax.yaml": ("line 5, column 5", "YAML syntax error"),
    "unknown_top_key.yaml": ("joint_stifness", "did you mean 'joint_stiffness'"),
    "unknown_contact_key.yaml": ("contacts[0].pointt", "did you mean 'point'"),
    "wrong_type.yaml": ("joint_stiffness", "must be a number"),
    "wrong_matrix_shape.yaml": ("contacts[0].rotation", "must be 3x3, got 2x3"),
    "unknown_joint.yaml": ("joints.j9", "unknown joint 'j9'"),
    "unknown_link.yaml": ("contacts[0].link", "did you mean 'f1_tip'"),
    "missing_urdf.yaml": ("hand", "URDF file not found"),
    "negative_stiffness.yaml": ("contact_stiffness", "must be positive"),
    "unbalanced_preload.yaml": ("preload", "does not balance the external wrench"),
    "nan_value.yaml": ("contacts[0].point", "must be finite"),
    "zero_normal.yaml": ("contacts[1].normal", "the normal is zero"),
    "wrong_contact_model.yaml": ("contacts[1].model", "did you mean 'planar_hard_finger'"),
    "synergy_rows_mismatch.yaml": ("synergies.matrix.j2", "has 1 entries, expected 2"),
    "missing_synergy_file.yaml": ("synergies.file", "synergy file not found"),
    "bad_inputs.yaml": ("inputs", "did you mean 'q_r'"),
    "python_tag.yaml": ("line 12, column 18", "no !!python tags"),
    "duplicate_key.yaml": ("line 14, column 1", "duplicate key 'actuation'"),
    "missing_hand.yaml": ("hand", "required field is missing"),
    "spatial_model_in_plane.yaml": ("contacts[0].model", "use planar_hard_finger"),
    "preload_wrong_size.yaml": ("preload.forces.c1", "takes 2"),
    "synergies_missing.yaml": ("synergies", "needs a synergies section"),
    "unknown_actuation.yaml": ("actuation", "'elastc'"),
    "unknown_synergy_joint.yaml": ("synergies.matrix.j7", "unknown joint 'j7'"),
    "top_level_list.yaml": (None, "top level must be a mapping"),
    "wrong_input_count.yaml": ("inputs", "needs exactly 7 input components"),
    "external_wrench_size.yaml": ("preload.external_wrench", "must have 3 entries"),
    "unknown_preload_contact.yaml": ("preload.forces.c3", "unknown contact 'c3'"),
    "joint_stiffness_incomplete.yaml": ("joint_stiffness", "no stiffness for joint(s) j3, j4"),
    "synergy_file_rows.yaml": ("synergies.file", "has 3 rows but the hand has 4 joints"),
    "empty.yaml": (None, "the file is empty"),
    "infinite_stiffness.yaml": ("joint_stiffness", "must be finite"),
    "contact_on_palm.yaml": ("contacts[0].link", "no joint moves"),
    "nonorthogonal_rotation.yaml": ("contacts[0].rotation", "proper rotation"),
    "both_forces_and_squeeze.yaml": ("preload", "either forces or squeeze"),
    "synergy_count_too_big.yaml": ("synergies.count", "asks for 3 synergies"),
    # the unbalanced preload is a consequence of the joint value: the message says so
    "joint_out_of_limits.yaml": ("preload", "joint 'j1' = 99 is outside its limits"),
}

runner = CliRunner()


def test_at_least_twenty_distinct_bad_files():
    files = sorted(p.name for p in BAD.glob("*.yaml"))
    assert len(CASES) >= 20
    assert set(CASES) == set(files), "every file in tests/bad_configs has an expectation (and vice versa)"


@pytest.mark.parametrize("name", sorted(CASES))
def test_bad_config_one_line(name):
    field, fragment = CASES[name]
    path = BAD / name
    res = runner.invoke(app, ["validate", str(path)])
    assert res.exit_code == 2, (res.stdout, res.stderr)
    err = res.stderr
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    line = lines[0]
    assert "Traceback" not in err
    assert line.startswith(str(path) + ": "), line
    if field is not None:
        assert f": {field}: " in line, line
    assert fragment in line, line
    assert res.stdout == ""


def test_loader_raises_config_error_with_file_and_field():
    path = BAD / "zero_normal.yaml"
    with pytest.raises(ConfigError) as ei:
        build_grasp(validate_mapping(read_yaml(path), str(path)), path)
    assert ei.value.file == str(path) and ei.value.field == "contacts[1].normal"


def test_synergy_csv_with_header_and_joint_names(tmp_path):
    """synergies.file: a csv with a header row and a first column of joint names (docs/config.md)."""
    cfg = yaml.safe_load((BAD / "synergy_file_rows.yaml").read_text())
    cfg["hand"] = str((BAD / cfg["hand"]).resolve())
    cfg["synergies"] = {"file": "s.csv"}
    (tmp_path / "s.csv").write_text("joint,squeeze\nj3,0.2866\nj1,-0.2866\nj2,0.0034\nj4,-0.0034\n")
    (tmp_path / "g.yaml").write_text(yaml.safe_dump(cfg))
    b = build_grasp(validate_mapping(read_yaml(tmp_path / "g.yaml"), str(tmp_path / "g.yaml")), tmp_path / "g.yaml")
    assert b.S.ravel().tolist() == [-0.2866, 0.0034, 0.2866, -0.0034]


def test_python_tag_is_rejected_and_not_executed(tmp_path):
    marker = tmp_path / "pwned"
    bad = tmp_path / "evil.yaml"
    bad.write_text(f"hand: !!python/object/apply:os.system ['touch {marker}']\n")
    with pytest.raises(ConfigError, match="no !!python tags"):
        read_yaml(bad)
    assert not marker.exists()


def test_subprocess_error_line_no_traceback():
    """The installed console entry point (one real process): one line, status 2."""
    path = BAD / "unknown_link.yaml"
    p = subprocess.run([sys.executable, "-m", "graspkit", "analyze", str(path)], capture_output=True, text=True,
                       timeout=120)
    assert p.returncode == 2
    assert "Traceback" not in p.stderr
    assert p.stderr.strip().count("\n") == 0
    assert "contacts[0].link" in p.stderr and "f1_tip" in p.stderr


# ----------------------------------------------------------------------------------------------
# property-based: mutated configs never raise anything but GraspkitError
hypothesis = pytest.importorskip("hypothesis")
from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

GOOD = yaml.safe_load((ROOT / "configs" / "paper_precision_synergy.yaml").read_text())
GOOD["hand"] = str((ROOT / "configs" / GOOD["hand"]).resolve())

junk = st.one_of(
    st.none(), st.booleans(), st.integers(-5, 5), st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=6), st.lists(st.floats(-3, 3), max_size=4),
    st.lists(st.lists(st.integers(-2, 2), max_size=3), max_size=3),
    st.dictionaries(st.text(max_size=4), st.integers(-2, 2), max_size=2),
    st.sampled_from(["elastic", "soft_synergy", "planar_hard_finger", "hard_finger", "f1_tip", "j1", "xy", "u",
                     "sigma_r", [0, 0, 0], [[1, 0, 0], [0, 1, 0], [0, 0, 1]], {"normal": 1.0}, -1.0, 0.0, 1e300]),
)


def _paths(obj, prefix=()):
    yield prefix
    if isinstance(obj, dict):
        for k, v in obj.items():
            yield from _paths(v, prefix + (k,))
    elif isinstance(obj, list):
        for i, v in enumerate(obj):
            yield from _paths(v, prefix + (i,))


ALL_PATHS = [p for p in _paths(GOOD) if p]


def _mutate(data, path, op, value):
    d = copy.deepcopy(data)
    parent = d
    for k in path[:-1]:
        parent = parent[k]
    key = path[-1]
    if op == "delete":
        del parent[key]
    elif op == "replace":
        parent[key] = value
    elif op == "rename" and isinstance(parent, dict):
        parent[str(key) + "x"] = parent.pop(key)
    elif op == "wrap":
        parent[key] = [parent[key]]
    return d


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(muts=st.lists(st.tuples(st.sampled_from(ALL_PATHS), st.sampled_from(["delete", "replace", "rename", "wrap"]),
                               junk), min_size=1, max_size=3))
def test_mutated_configs_only_raise_graspkit_errors(muts):
    data = GOOD
    for path, op, value in muts:
        try:
            data = _mutate(data, path, op, value)
        except (KeyError, IndexError, TypeError):
            continue                       # the path vanished through an earlier mutation
    try:
        cfg = validate_mapping(data, "mutated.yaml")
        build_grasp(cfg, ROOT / "configs" / "mutated.yaml")
    except GraspkitError as err:
        assert "\n" not in str(err)
        assert str(err).startswith("mutated.yaml") or "configs" in str(err) or err.__class__ is not ConfigError


def test_nan_never_accepted():
    d = copy.deepcopy(GOOD)
    d["contacts"][0]["point"] = [math.nan, 0, 0]
    with pytest.raises(ConfigError, match="finite"):
        validate_mapping(d, "x.yaml")
