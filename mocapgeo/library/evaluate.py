"""How well a clustering or a distance matrix matches known labels.

Four scores, written with numpy only (no scikit-learn):

    adjusted_rand_index(truth, pred)      Hubert & Arabie's ARI: 1 = same partition, ~0 = chance
    normalized_mutual_info(truth, pred)   I(U; V) / mean(H(U), H(V)) (arithmetic mean, nats)
    purity(truth, pred)                   share of items whose cluster's majority label is theirs
    nn1_accuracy(D, truth)                leave-one-out 1-nearest-neighbour accuracy on D

``truth`` and ``pred`` are sequences of N hashable labels (any type); ``D`` is an (N, N)
distance matrix. All scores lie in [0, 1] except ARI, which can be slightly negative.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np


def contingency(truth: Sequence, pred: Sequence) -> np.ndarray:
    """(classes, clusters) table of counts; rows and columns in sorted label order."""
    truth = list(truth)
    pred = list(pred)
    if len(truth) != len(pred):
        raise ValueError(f"{len(truth)} true labels but {len(pred)} predicted ones")
    if not truth:
        raise ValueError("no items to score")
    _, t = np.unique(np.array(truth, dtype=object).astype(str), return_inverse=True)
    _, p = np.unique(np.array(pred, dtype=object).astype(str), return_inverse=True)
    table = np.zeros((t.max() + 1, p.max() + 1), dtype=np.int64)
    np.add.at(table, (t, p), 1)
    return table


def _pairs(counts: np.ndarray) -> float:
    """Number of unordered pairs within each count, summed: sum n (n - 1) / 2."""
    counts = np.asarray(counts, dtype=np.float64)
    return float(np.sum(counts * (counts - 1.0)) / 2.0)


def adjusted_rand_index(truth: Sequence, pred: Sequence) -> float:
    """Adjusted Rand index of two partitions of the same N items (1.0 when identical).

    When both partitions are trivial in the same way (all in one group, or all singletons)
    the index is 1.0, as the expected and maximal indices coincide.
    """
    table = contingency(truth, pred)
    n = int(table.sum())
    index = _pairs(table)
    rows = _pairs(table.sum(axis=1))
    cols = _pairs(table.sum(axis=0))
    total = n * (n - 1) / 2.0
    expected = rows * cols / total if total else 0.0
    maximum = (rows + cols) / 2.0
    if maximum == expected:
        return 1.0
    return float((index - expected) / (maximum - expected))


def _entropy(counts: np.ndarray) -> float:
    """Shannon entropy (nats) of a distribution given by counts."""
    p = np.asarray(counts, dtype=np.float64)
    p = p[p > 0] / p.sum()
    return float(-np.sum(p * np.log(p)))


def normalized_mutual_info(truth: Sequence, pred: Sequence) -> float:
    """Mutual information normalised by the arithmetic mean of the two entropies.

    Two trivial partitions (both with zero entropy) score 1.0.
    """
    table = contingency(truth, pred).astype(np.float64)
    n = table.sum()
    pij = table / n
    pi = pij.sum(axis=1, keepdims=True)
    pj = pij.sum(axis=0, keepdims=True)
    nz = pij > 0
    mi = float(np.sum(pij[nz] * np.log(pij[nz] / (pi @ pj)[nz])))
    h = (_entropy(table.sum(axis=1)) + _entropy(table.sum(axis=0))) / 2.0
    if h == 0.0:
        return 1.0
    return float(min(max(mi / h, 0.0), 1.0))


def purity(truth: Sequence, pred: Sequence) -> float:
    """Fraction of items labelled like the majority of their cluster."""
    table = contingency(truth, pred)
    return float(table.max(axis=0).sum() / table.sum())


def nearest_neighbours(D: np.ndarray) -> np.ndarray:
    """(N,) index of each item's nearest other item in the (N, N) matrix ``D``.

    Ties go to the lowest index, so the result is deterministic.
    """
    D = np.array(D, dtype=np.float64)
    if D.ndim != 2 or D.shape[0] != D.shape[1] or D.shape[0] < 2:
        raise ValueError(f"need a square matrix of at least 2 items, not shape {D.shape}")
    np.fill_diagonal(D, np.inf)
    return np.argmin(D, axis=1)


def nn1_accuracy(D: np.ndarray, truth: Sequence) -> float:
    """Leave-one-out 1-nearest-neighbour accuracy: share of items whose nearest other
    item (in the (N, N) distance matrix ``D``) has the same label."""
    truth = np.array([str(t) for t in truth], dtype=object)
    if len(truth) != len(D):
        raise ValueError(f"{len(truth)} labels for a {len(D)} x {len(D)} matrix")
    nn = nearest_neighbours(D)
    return float(np.mean(truth[nn] == truth))


def scores(D: np.ndarray, truth: Sequence, pred: Sequence) -> dict[str, float]:
    """All four scores: ``ari``, ``nmi``, ``purity``, ``nn1`` (the last depends only on D)."""
    return {
        "ari": adjusted_rand_index(truth, pred),
        "nmi": normalized_mutual_info(truth, pred),
        "purity": purity(truth, pred),
        "nn1": nn1_accuracy(D, truth),
    }
