"""The CRF's pseudolikelihood: analytic gradient vs numerical, training behaviour."""

from __future__ import annotations

import numpy as np
import pytest

from envlex.model import crf


def _instances(seed: int = 0) -> list[crf.PLInstance]:
    rng = np.random.default_rng(seed)
    out = []
    for n in (3, 5, 2, 7):
        feats = rng.normal(size=(n, 4))
        gold = np.zeros(n, dtype=bool)
        gold[rng.integers(n)] = True
        if n > 4:
            gold[0] = True  # two gold candidates: their probabilities are summed
        out.append(crf.PLInstance(feats, gold))
    return out


def _numerical(theta: np.ndarray, inst: list[crf.PLInstance], eps: float = 1e-6) -> np.ndarray:
    g = np.zeros_like(theta)
    for k in range(len(theta)):
        d = np.zeros_like(theta)
        d[k] = eps
        g[k] = (crf.log_pl(theta + d, inst) - crf.log_pl(theta - d, inst)) / (2 * eps)
    return g


def test_gradient_matches_numerical_at_zero_and_elsewhere() -> None:
    inst = _instances()
    for theta in (np.zeros(4), np.array([0.3, -1.2, 0.7, 2.0])):
        np.testing.assert_allclose(crf.gradient(theta, inst), _numerical(theta, inst), atol=1e-6)


def test_one_gradient_step_matches_numerical_step() -> None:
    inst = _instances(1)
    res = crf.train(inst, 4, iterations=1, step=0.5)
    expected = 0.5 * _numerical(np.zeros(4), inst)
    np.testing.assert_allclose(res.weights, expected, atol=1e-6)
    assert res.history[0] > crf.log_pl(np.zeros(4), inst)


def test_training_increases_pseudolikelihood_and_is_deterministic() -> None:
    inst = _instances(2)
    a = crf.train(inst, 4, iterations=50, step=0.5)
    b = crf.train(inst, 4, iterations=50, step=0.5)
    np.testing.assert_array_equal(a.weights, b.weights)
    assert a.history[-1] > a.history[0] > crf.log_pl(np.zeros(4), inst)


def test_mask_keeps_features_at_zero() -> None:
    inst = _instances(3)
    res = crf.train(inst, 4, iterations=20, step=0.5, mask=np.array([1, 0, 1, 0]))
    assert res.weights[1] == 0 and res.weights[3] == 0 and res.weights[0] != 0


def test_top1_quality_ignores_added_rows() -> None:
    feats = np.array([[0.0], [1.0], [2.0]])
    inst = crf.PLInstance(
        feats,
        np.array([False, False, True]),
        np.array([0.5, 0.2, 1.0]),
        np.array([True, True, False]),
    )
    assert crf.top1_quality(np.array([1.0]), [inst]) == 0.2  # row 2 is not a real candidate
    assert crf.top1_quality(np.array([-1.0]), [inst]) == 0.5


def test_instance_needs_a_gold_candidate() -> None:
    with pytest.raises(ValueError):
        crf.PLInstance(np.zeros((2, 3)), np.zeros(2, dtype=bool))


def test_separable_gold_gets_positive_weight() -> None:
    # The gold candidate is the one with the larger first feature: its weight must grow.
    feats = np.array([[1.0, 0.0], [0.0, 0.0], [0.2, 0.0]])
    inst = [crf.PLInstance(feats, np.array([True, False, False]))]
    res = crf.train(inst, 2, iterations=30, step=1.0)
    assert res.weights[0] > 0 and res.weights[1] == 0
