"""The CRF's scoring and parameter estimation (the paper's Section 8).

The score of a candidate is φ·θ. The weights θ maximize the average log pseudolikelihood of
adjacent pairs on the tuning split: for every clause i with gold neighbours z*_{i-1} and
z*_{i+1}, the candidates z for z_i are normalized with

    p(z | z*_{i-1}, z*_{i+1}) ∝ exp(θ·φ_i(z*_{i-1}, z) + θ·φ_{i+1}(z, z*_{i+1}))

An instance holds, per candidate, that summed feature vector and whether the candidate is
gold. Several candidates may be gold (different entries grounding to the demonstrated
postcondition): their probabilities are summed. Weights start at 0; plain gradient ascent with
a fixed step, so the result is deterministic.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class PLInstance:
    """One clause of the tuning split: ``feats`` is (candidates × features), ``gold`` a mask."""

    feats: np.ndarray
    gold: np.ndarray
    #: per row, Jaccard of its postcondition with the demonstrated one (for diagnostics)
    quality: np.ndarray | None = None
    #: per row, whether it is a candidate inference would see (not an added gold form)
    real: np.ndarray | None = None
    #: optional soft target over the rows (non-negative; replaces the uniform weight of the
    #: gold rows): the objective is then the cross-entropy E_target[log p]
    target: np.ndarray | None = None

    def __post_init__(self) -> None:
        if self.feats.ndim != 2 or self.gold.shape != (self.feats.shape[0],):
            raise ValueError("feats must be (n, k) and gold a length-n mask")
        if not self.gold.any():
            raise ValueError("an instance needs at least one gold candidate")


@dataclass(frozen=True)
class TrainResult:
    """Learned weights and the average log pseudolikelihood after each iteration."""

    weights: np.ndarray
    history: tuple[float, ...]


def score(theta: np.ndarray, feats: np.ndarray) -> np.ndarray:
    """φ·θ for each row of ``feats``."""
    return feats @ theta


def _logsumexp(x: np.ndarray) -> float:
    m = float(np.max(x))
    return m + float(np.log(np.sum(np.exp(x - m))))


def log_pl(theta: np.ndarray, instances: Sequence[PLInstance]) -> float:
    """The average log pseudolikelihood of the gold candidates."""
    if not instances:
        return 0.0
    total = 0.0
    for inst in instances:
        s = score(theta, inst.feats)
        if inst.target is not None:
            t = inst.target / inst.target.sum()
            total += float(t @ s) - _logsumexp(s)
            continue
        total += _logsumexp(s[inst.gold]) - _logsumexp(s)
    return total / len(instances)


def gradient(theta: np.ndarray, instances: Sequence[PLInstance]) -> np.ndarray:
    """∂ log_pl / ∂θ: per instance E_{p(·|gold)}[φ] − E_p[φ], averaged."""
    g = np.zeros_like(theta, dtype=float)
    if not instances:
        return g
    for inst in instances:
        s = score(theta, inst.feats)
        p = np.exp(s - s.max())
        p /= p.sum()
        if inst.target is not None:
            g += (inst.target / inst.target.sum()) @ inst.feats - p @ inst.feats
            continue
        sg = s[inst.gold]
        q = np.exp(sg - sg.max())
        q /= q.sum()
        g += q @ inst.feats[inst.gold] - p @ inst.feats
    return g / len(instances)


def top1_quality(theta: np.ndarray, instances: Sequence[PLInstance]) -> float:
    """Mean ``quality`` of the best-scored real candidate (0 where there is none)."""
    vals = []
    for inst in instances:
        if inst.quality is None:
            continue
        real = inst.real if inst.real is not None else np.ones(len(inst.gold), dtype=bool)
        if not real.any():
            vals.append(0.0)
            continue
        s = np.where(real, score(theta, inst.feats), -np.inf)
        vals.append(float(inst.quality[int(np.argmax(s))]))
    return sum(vals) / len(vals) if vals else 0.0


def train(
    instances: Sequence[PLInstance],
    n_features: int,
    iterations: int = 300,
    step: float = 0.005,
    mask: np.ndarray | None = None,
) -> TrainResult:
    """Gradient ascent on :func:`log_pl` from θ = 0.

    ``step`` multiplies the gradient of the *summed* log pseudolikelihood divided by N (the
    number of instances), i.e. the paper's learning rate 0.005/N on the sum is ``step=0.005``
    here on the average. ``mask`` (0/1 per feature) keeps switched-off features at 0.
    """
    theta = np.zeros(n_features, dtype=float)
    m = np.ones(n_features) if mask is None else np.asarray(mask, dtype=float)
    history = []
    for _ in range(iterations):
        theta = theta + step * gradient(theta, instances) * m
        history.append(log_pl(theta, instances))
    return TrainResult(theta, tuple(history))
