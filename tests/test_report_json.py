"""``json_ready``: the JSON-safe copy of a report (numpy -> lists, NaN/inf -> None), fast paths
(whole float lists, matrices, lists of plain values, finite float64 arrays) against a plain walk."""

from __future__ import annotations

import json
import math

import numpy as np

from graspkit.report.analysis import json_ready


def _reference(x):
    """Element by element: containers walked, numpy converted, non-finite floats -> None."""
    if isinstance(x, dict):
        return {str(k): _reference(v) for k, v in x.items()}
    if isinstance(x, np.ndarray):
        return _reference(x.tolist())
    if isinstance(x, (list, tuple)):
        return [_reference(v) for v in x]
    if isinstance(x, (bool, np.bool_)):
        return bool(x)
    if isinstance(x, np.integer):
        return int(x)
    if isinstance(x, (float, np.floating)):
        return float(x) if math.isfinite(x) else None
    return x


def test_json_ready_matches_a_plain_walk():
    nan, inf = float("nan"), float("inf")
    rng = np.random.default_rng(0)
    M = rng.standard_normal((4, 3))
    bad = M.copy()
    bad[1, 2], bad[3, 0] = nan, -inf
    cases = [
        M, bad, M.tolist(), bad.tolist(), [[1.0, 2.0], [3.0]], [[1.0, nan], [inf, 2.0]], [[1.0, 2.0], [3, 4.0]],
        [[1e308, 1e308], [1e308, 1.0]],                       # a sum that overflows, entries finite
        ["c1.fx", "c1.fy"], [1, True, None, "x"], (1.0, 2.0), [np.float64(1.0), 2.0], [1.0, nan],
        [], [[]], [[], []], np.zeros((0, 3)), np.arange(3), np.array([True, False]), np.float64(inf), np.int64(3),
        {"a": {"b": [bad, M, ("x", np.int64(2))]}, 1: [{"c": nan}]},
    ]
    for x in cases:
        got, want = json_ready(x), _reference(x)
        assert got == want and json.dumps(got, allow_nan=False) == json.dumps(want, allow_nan=False), x


def test_json_ready_copies():
    rows = [[1.0, 2.0], [3.0, 4.0]]
    out = json_ready(rows)
    out[0][0] = 9.0
    assert rows[0][0] == 1.0 and out is not rows
