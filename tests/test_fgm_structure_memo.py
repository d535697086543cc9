"""build_fgm's systems share their structure-only properties (issue #14): the checks of a
structure and inputs run once; another system of the same structure has the same names, sizes,
shape, dependent variables and slices as a system checked in full (its own dicts), systems pickle,
and wrong inputs still raise."""

from pathlib import Path

import numpy as np
import pytest

from graspkit.core.fgm import BlockSystem, build_fgm
from graspkit.exceptions import ArgumentError, UnknownName

ROOT = Path(__file__).resolve().parents[1]


def test_memoised_structure_equals_a_full_check():
    import warnings

    from graspkit.api import load

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        lin = load(ROOT / "configs" / "human_syngrasp_example.yaml").linearization
    for inputs in (None, ("u", "sigma_r"), ("w", "eta")):
        a, b = build_fgm(lin, inputs=inputs), build_fgm(lin, inputs=inputs)     # the second from the memo
        full = BlockSystem(a.variables, a.equations, a.inputs, a.model, lin)   # no structure key: checked in full
        for s in (a, b):
            assert (s.names, dict(s.sizes), s.shape, s.dependent) == (full.names, full.sizes, full.shape, full.dependent)
            assert [s.slice(n) for n in s.names] == [full.slice(n) for n in full.names]
            assert np.array_equal(s.A, full.A)
        assert np.array_equal(a.with_inputs(("u", "sigma_r")).A, full.A)
    b.sizes["f"] = 1                                                  # each system's own dicts
    assert build_fgm(lin, inputs=inputs).sizes["f"] == a.sizes["f"] == full.sizes["f"] != 1
    import pickle

    c = pickle.loads(pickle.dumps(a))                                 # systems (and what holds them) pickle
    assert (c.names, c.sizes, c.shape) == (a.names, a.sizes, a.shape) and np.array_equal(c.A, a.A)
    for _ in range(2):                                                # not memoised: raises every time
        with pytest.raises(ArgumentError):
            build_fgm(lin, inputs=("w",))
        with pytest.raises(UnknownName):
            build_fgm(lin, inputs=("w", "nope"))


@pytest.mark.parametrize("name", ["human_syngrasp_example", "paper_precision", "paper_power_synergy", "allegro_tripod"])
def test_dense_fgm_by_one_scatter_equals_the_block_assignments(name):
    """``A`` of a build_fgm system is one scatter of its blocks (positions memoised per structure):
    entry for entry the matrix the block assignments give (a system without the structure key),
    for every model, the first system of a structure and the later ones."""
    import warnings

    from graspkit.api import load
    from graspkit.core import fgm
    from graspkit.core.fgm import models_of

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        lin = load(ROOT / "configs" / f"{name}.yaml").linearization
    fgm._A_INDEX.clear()
    for model in models_of(lin):
        first, later = build_fgm(lin, model), build_fgm(lin, model)
        plain = BlockSystem(first.variables, first.equations, first.inputs, first.model, lin)
        assert plain.derived.get("core.fgm.structure") is None
        ref = plain.A
        assert np.array_equal(first.A, ref) and np.array_equal(later.A, ref)
        assert first.derived["core.fgm.structure"] in fgm._A_INDEX
        assert not later.A.flags.writeable


def test_models_of_a_linearization_are_those_build_fgm_assembles():
    """``models_of``: every model with a synergy matrix; without one, the models with no synergy
    variables, and build_fgm refuses exactly the others."""
    import dataclasses
    import warnings

    from graspkit.api import load
    from graspkit.core.fgm import MODELS, SYNERGY_MODELS, models_of
    from graspkit.exceptions import BlockShapeError

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        lin = load(ROOT / "configs" / "human_syngrasp_example.yaml").linearization
    assert models_of(lin) == tuple(MODELS) and set(SYNERGY_MODELS) == {"soft_synergy", "eigengrasp"}
    bare = dataclasses.replace(lin, S=None, Ks=None, Sigma=None)
    assert models_of(bare) == ("rigid", "elastic")
    for model in SYNERGY_MODELS:
        with pytest.raises(BlockShapeError):
            build_fgm(bare, model)
    for model in models_of(bare):
        assert build_fgm(bare, model).model == model
