"""The tile coder and the learners against plain-Python references of model.md §3–§4, bit for bit."""

from __future__ import annotations

import math

import numpy as np
import pytest

import fqi_cmac
from reference import RefLearner, RefTiles

PI = math.pi
LAYOUTS = {
    "car": (fqi_cmac.TileCoder.car_on_hill, RefTiles(10, [-2.0, -5.0], [2.0, 5.0], [10, 10], 2, [False, False])),
    "acrobot": (
        fqi_cmac.TileCoder.acrobot,
        RefTiles(20, [-PI, -PI, -4 * PI, -9 * PI], [PI, PI, 4 * PI, 9 * PI], [10] * 4, 3, [True, True, False, False]),
    ),
}


def random_states(ref: RefTiles, n: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    lo, hi = np.array(ref.lo), np.array(ref.hi)
    span = hi - lo
    # Beyond the box too: clamping and wrapping are part of the contract.
    states = rng.uniform(lo - 0.3 * span, hi + 0.3 * span, size=(n, ref.d))
    # And exactly on cell boundaries, where a float floor could round the wrong way.
    k = rng.integers(0, 10 * ref.g, size=(n // 4, ref.d))
    states[: n // 4] = lo + k * (span / (10 * ref.g))
    return states


@pytest.mark.parametrize("name", sorted(LAYOUTS))
def test_tile_coder_equals_reference(name):
    make, ref = LAYOUTS[name]
    coder = make()
    assert coder.n_features == ref.per_grid * ref.g and coder.n_grids == ref.g
    states = random_states(ref, 2000, 1)
    actions = np.random.default_rng(2).integers(0, ref.k, len(states))
    got = coder.encode(states, actions)
    assert got.dtype == np.int64 and got.shape == (len(states), ref.g)
    expected = [ref.encode(s, int(a)) for s, a in zip(states.tolist(), actions)]
    assert got.tolist() == expected
    bases = coder.encode(states)
    assert np.array_equal(bases + actions[:, None], got)


def test_tile_coder_parameters_round_trip_and_validate():
    coder = fqi_cmac.TileCoder(4, [0.0, 0.0], [1.0, 2.0], [3, 5], 2, offsets="uniform")
    assert coder.params["offsets"] == "uniform"
    assert coder.n_features == 4 * 4 * 6 * 2
    with pytest.raises(ValueError, match="n_grids"):
        fqi_cmac.TileCoder(0, [0.0], [1.0], 3, 2)
    with pytest.raises(ValueError, match="resolution"):
        fqi_cmac.TileCoder(4, [0.0], [1.0], 0, 2)
    with pytest.raises(ValueError, match="lo"):
        fqi_cmac.TileCoder(4, [1.0], [0.0], 3, 2)


KINDS = {
    "cmac": fqi_cmac.CMAC,
    "acmac": fqi_cmac.ACMAC,
    "aecmac": fqi_cmac.AECMAC,
    "aecmac-exact": fqi_cmac.ExactMean,
}


@pytest.mark.parametrize("kind", sorted(KINDS))
@pytest.mark.parametrize("name", sorted(LAYOUTS))
def test_learners_equal_reference(kind, name):
    make, ref = LAYOUTS[name]
    coder = make()
    learner = KINDS[kind](coder, alpha=0.05, n_duplicates=3)
    reference = RefLearner(kind, coder.n_features, ref.g, alpha=0.05, n_duplicates=3)
    rng = np.random.default_rng(5)
    # Two fits (warm start), on states in the box so that features are shared between patterns.
    for fit in range(2):
        states = rng.uniform(np.array(ref.lo), np.array(ref.hi), size=(300, ref.d))
        actions = rng.integers(0, ref.k, 300)
        targets = rng.normal(-10.0, 5.0, 300)
        report = learner.fit(states, actions, targets)
        feats = [ref.encode(s, int(a)) for s, a in zip(states.tolist(), actions)]
        reference.fit(feats, targets.tolist())
        assert report.finite and report.n_patterns == 900
        if kind == "aecmac":
            assert report.alpha == 1.0 / 900
        assert learner.weights.tolist() == reference.w
        if kind == "aecmac-exact":
            break
    probe = rng.uniform(np.array(ref.lo), np.array(ref.hi), size=(200, ref.d))
    values = learner.predict(probe)
    assert values.shape == (200, ref.k)
    expected = [[reference.value(ref.encode(s, a)) for a in range(ref.k)] for s in probe.tolist()]
    assert values.tolist() == expected
    greedy = learner.greedy(probe)
    assert greedy.tolist() == [int(np.argmax(row)) for row in expected]
    policy = learner.q_function
    assert [policy(s) for s in probe[:20]] == greedy[:20].tolist()


def test_learner_parameters_are_validated_with_the_rust_messages():
    coder = fqi_cmac.TileCoder.car_on_hill()
    with pytest.raises(ValueError, match=r"alpha should be in \(0, 1\], but is 2"):
        fqi_cmac.CMAC(coder, alpha=2.0)
    with pytest.raises(ValueError, match="n_duplicates should be at least 1, but is 0"):
        fqi_cmac.ACMAC(coder, n_duplicates=0)
    with pytest.raises(ValueError, match="n_duplicates"):
        fqi_cmac.ACMAC(coder, n_duplicates=-1)
    with pytest.raises(ValueError, match="order"):
        fqi_cmac.ACMAC(coder, order="backwards")
    with pytest.raises(TypeError, match="TileCoder"):
        fqi_cmac.CMAC("car")


def test_learner_input_errors_name_the_argument():
    learner = fqi_cmac.ACMAC(fqi_cmac.TileCoder.car_on_hill())
    s, a, y = np.zeros((3, 2)), np.array([0, 1, 0]), np.zeros(3)
    with pytest.raises(ValueError, match="states should have 2 columns"):
        learner.fit(np.zeros((3, 3)), a, y)
    with pytest.raises(ValueError, match=r"actions\[1\] should be an action index in \[0, 2\), but is 5"):
        learner.fit(s, [0, 5, 0], y)
    with pytest.raises(ValueError, match="actions should have one entry per state"):
        learner.fit(s, [0, 1], y)
    with pytest.raises(ValueError, match="targets should have one entry per state"):
        learner.fit(s, a, np.zeros(4))
    with pytest.raises(ValueError, match="targets should be finite, but entry 2 is NaN"):
        learner.fit(s, a, [0.0, 1.0, np.nan])
    with pytest.raises(ValueError, match="states should be finite, but row 1 column 0 is inf"):
        learner.predict([[0.0, 0.0], [np.inf, 0.0]])
    with pytest.raises(TypeError, match="actions should hold integers"):
        learner.fit(s, [0.0, 1.0, 0.0], y)
    with pytest.raises(TypeError, match="states should hold numbers"):
        learner.predict([["a", "b"]])
    assert np.all(learner.weights == 0.0)  # nothing was fitted by the failed calls
