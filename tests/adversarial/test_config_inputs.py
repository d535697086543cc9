"""Hostile configuration files (YAML structure, numbers, values): one line naming file and field,
exit 2, inputs unchanged, bounded memory, no process left (issue #13)."""

from __future__ import annotations

from pathlib import Path

import pytest

from .harness import CONFIGS, assert_one_line, digest, run

BASE = (CONFIGS / "paper_precision.yaml").read_text()
ALIAS_BOMB = "".join([f"{c}: &{c} [" + ",".join(["*" + p if p else "x"] * 9) + "]\n"
                      for c, p in zip("abcdefghi", [None] + list("abcdefgh"))])   # 9^9 = 3.9e8 nodes in 300 bytes


def _with(text: str, **top) -> str:
    """BASE with top-level keys replaced by raw YAML snippets."""
    lines = [ln for ln in BASE.splitlines() if ln.split(":", 1)[0].strip() not in top or ln.startswith(" ")]
    out, skip = [], False
    for ln in BASE.splitlines():
        key = ln.split(":", 1)[0]
        if not ln.startswith((" ", "#")) and key in top:
            skip = True
            continue
        if skip and ln.startswith(" "):
            continue
        skip = False
        out.append(ln)
    del lines
    return "\n".join(out) + "\n" + "".join(f"{k}: {v}\n" for k, v in top.items()) + text


# (case id, file text, fragments the one line must hold besides the file name)
CASES = [
    ("alias_bomb", ALIAS_BOMB, ["GRASPKIT_MAX_YAML_NODES"]),
    ("alias_bomb_in_config", _with(ALIAS_BOMB.replace("a: &a", "zz: &a")), ["GRASPKIT_MAX_YAML_NODES"]),
    ("nesting_450", "hand: " + "[" * 450 + "]" * 450 + "\n", ["GRASPKIT_MAX_YAML_DEPTH"]),
    ("nesting_50000", "hand: " + "[" * 50000 + "]" * 50000 + "\n", ["GRASPKIT_MAX_YAML_DEPTH"]),
    ("nesting_block_mappings", "".join(" " * k + f"k{k}:\n" for k in range(200)) + " " * 200 + "x: 1\n",
     ["GRASPKIT_MAX_YAML_DEPTH"]),
    ("sexagesimal", _with("", joint_stiffness="1:30"), ["line", "sexagesimal"]),
    ("sexagesimal_negative", _with("", joint_stiffness="-2:30:15"), ["sexagesimal"]),
    ("int_400_digits", _with("", joint_stiffness="1" * 400), ["400 digits"]),
    ("int_5000_digits", _with("", joint_stiffness="9" * 5000), ["5000 digits"]),
    ("float_1e308", _with("", joint_stiffness="1.0e+308"), ["joint_stiffness", "out of range"]),
    ("float_overflow_inf", _with("", joint_stiffness="1e999"), ["joint_stiffness", "finite"]),
    ("stiffness_matrix_1e308", _with("", joint_stiffness="[[1.0e+308, 0, 0, 0], [0, 1.0e+308, 0, 0], "
                                         "[0, 0, 1.0e+308, 0], [0, 0, 0, 1.0e+308]]"), ["joint_stiffness"]),
    ("contact_stiffness_1e308", _with("", contact_stiffness="1.0e+308"), ["contact_stiffness", "out of range"]),
    ("nan", _with("", joint_stiffness=".nan"), ["joint_stiffness", "finite"]),
    ("negative_squeeze", _with("", preload="{squeeze: -2}"), ["preload.squeeze", "pull"]),
    ("duplicate_key", BASE + "joint_stiffness: 3\n", ["duplicate key 'joint_stiffness'"]),
    ("duplicate_key_nested", BASE.replace("pose: {position:", "pose: {rpy: [0, 0, 0], rpy: [0, 0, 1], position:"),
     ["duplicate key 'rpy'"]),
    ("duplicate_key_via_alias", "anchors: &m {x: 1, x: 2}\n" + BASE + "other: *m\n", ["duplicate key 'x'"]),
    ("python_tag", "hand: !!python/object/apply:os.system [echo hacked]\n", ["no !!python tags"]),
    ("python_name_tag", BASE + "z: !!python/name:os.system\n", ["no !!python tags"]),
    ("unknown_alias", BASE + "z: *nowhere\n", ["alias"]),
    ("tab_indent", "hand: paper_precision\ncontacts:\n\t- {link: f1_tip}\n", ["line 3"]),
    ("not_utf8", None, ["not UTF-8"]),
    ("nul_byte", "hand: paper\x00precision\n", ["line 1"]),
    ("top_level_scalar", "42\n", ["top level must be a mapping"]),
    ("top_level_alias_list", "- &a [1]\n- *a\n", ["top level must be a mapping"]),
    ("contacts_number", _with("", contacts="5"), ["contacts", "non-empty list"]),
    ("contacts_null", _with("", contacts="null"), ["contacts"]),
    ("contact_link_huge", BASE.replace("link: f1_tip", "link: " + "A" * 100000), ["contacts[0].link", "..."]),
    ("joint_name_huge", _with("", joints="\n  ? " + "B" * 100000 + "\n  : 0.0"), ["joints.", "..."]),
    ("echo_list_cut", _with("", joint_stiffness="[" + ",".join(["[1, 2]"] * 5000) + "]"), ["joint_stiffness"]),
    ("deep_list_value", _with("", joint_stiffness="[" * 60 + "]" * 60), ["joint_stiffness"]),
    ("key_unhashable", BASE + "? [1, 2]\n: 3\n", ["unhashable key"]),
    ("key_not_string", BASE + "1: 3\n", ["keys must be strings"]),
    ("empty_document", "---\n...\n", ["empty"]),
    ("two_documents", BASE + "---\nhand: x\n", ["line"]),
    ("bool_as_number", _with("", joint_stiffness="yes"), ["joint_stiffness", "number"]),
    ("rotation_not_rotation", BASE.replace("pose: {position:", "pose: {rotation: [[2, 0, 0], [0, 1, 0], [0, 0, 1]], position:"),
     ["object.pose.rotation"]),
]


@pytest.mark.parametrize("case,text,parts", CASES, ids=[c[0] for c in CASES])
def test_hostile_config(tmp_path, case, text, parts):
    cfg = tmp_path / f"{case}.yaml"
    if text is None:
        cfg.write_bytes(b"hand: paper_precision\nname: \xff\xfe bad\n")
    else:
        cfg.write_text(text)
    before = digest([tmp_path])
    res = run(["validate", cfg])
    line = assert_one_line(res, cfg.name, *parts)
    assert len(line) < 600, line                         # echoed values are cut short
    assert digest([tmp_path]) == before


@pytest.mark.parametrize("limit,value,text", [
    ("GRASPKIT_MAX_YAML_BYTES", 200, BASE),
    ("GRASPKIT_MAX_YAML_DEPTH", 2, BASE),
    ("GRASPKIT_MAX_YAML_NODES", 20, BASE),
    ("GRASPKIT_MAX_CONTACTS", 1, BASE),
])
def test_limits_name_their_variable_and_can_be_raised(tmp_path, limit, value, text):
    cfg = tmp_path / "c.yaml"
    cfg.write_text(text)
    assert_one_line(run(["validate", cfg], env={limit: value}), "c.yaml", limit)
    assert run(["validate", cfg], env={limit: 10 ** 8}).rc == 0


def test_bad_limit_value_is_one_line(tmp_path):
    cfg = tmp_path / "c.yaml"
    cfg.write_text(BASE)
    assert_one_line(run(["validate", cfg], env={"GRASPKIT_MAX_YAML_DEPTH": "lots"}), "GRASPKIT_MAX_YAML_DEPTH",
                    "positive integer")


@pytest.mark.parametrize("snippet,value", [("2e3", 2000.0), ("1e-6", 1e-6), ("+1.5E+2", 150.0), ("010", 10.0),
                                           ("0x10", 16.0), ("0o10", 8.0)])
def test_yaml_12_numbers_are_numbers(tmp_path, snippet, value):
    """YAML 1.2 reads 2e3 and 1e-6 as floats (YAML 1.1: strings), 010 as ten: a correct result."""
    from graspkit.config.schema import load_config

    cfg = tmp_path / "c.yaml"
    cfg.write_text(_with("", joint_stiffness=snippet))
    assert load_config(cfg).joint_stiffness == value
    res = run(["validate", cfg])
    assert res.rc == 0, res.err
