"""Clustering scores: hand-computed values, brute-force pair counts, invariances."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mocapgeo.library.evaluate import (
    adjusted_rand_index,
    contingency,
    nearest_neighbours,
    nn1_accuracy,
    normalized_mutual_info,
    purity,
    scores,
)

TRUTH = ["a", "a", "a", "b", "b", "b"]
PRED = [1, 1, 2, 2, 3, 3]


def test_hand_computed_example():
    # contingency [[2, 1, 0], [0, 1, 2]]: pairs within cells 2, rows 6, columns 3, total 15
    # expected 6 * 3 / 15 = 1.2, max (6 + 3) / 2 = 4.5 -> ARI (2 - 1.2) / (4.5 - 1.2)
    assert adjusted_rand_index(TRUTH, PRED) == pytest.approx(0.8 / 3.3, abs=1e-15)
    # I = 2/3 ln 2, H(U) = ln 2, H(V) = ln 3
    nmi = (2 / 3 * math.log(2)) / ((math.log(2) + math.log(3)) / 2)
    assert normalized_mutual_info(TRUTH, PRED) == pytest.approx(nmi, abs=1e-15)
    assert purity(TRUTH, PRED) == pytest.approx(5 / 6)
    assert contingency(TRUTH, PRED).tolist() == [[2, 1, 0], [0, 1, 2]]


def test_known_published_values():
    # the classic 3-class example (Hubert & Arabie style): truth / pred below, ARI by hand:
    truth = [0, 0, 0, 0, 0, 1, 1, 1, 1, 1, 2, 2, 2, 2, 2]
    pred = [0, 0, 0, 0, 1, 1, 1, 1, 1, 2, 2, 2, 2, 2, 2]
    # table [[4,1,0],[0,4,1],[0,0,5]]: cells 6+6+10=22, rows 3*10=30, cols 6+10+15=31, n=15
    expected = 30 * 31 / 105
    ari = (22 - expected) / ((30 + 31) / 2 - expected)
    assert adjusted_rand_index(truth, pred) == pytest.approx(ari, abs=1e-14)
    assert purity(truth, pred) == pytest.approx(13 / 15)


def test_perfect_and_trivial_partitions():
    assert adjusted_rand_index(TRUTH, ["x", "x", "x", "y", "y", "y"]) == 1.0
    assert normalized_mutual_info(TRUTH, [5, 5, 5, 7, 7, 7]) == pytest.approx(1.0)
    assert adjusted_rand_index([1, 1, 1], [2, 2, 2]) == 1.0
    assert normalized_mutual_info([1, 1, 1], [2, 2, 2]) == 1.0
    # one cluster for everything: chance level, purity = largest class share
    assert adjusted_rand_index(TRUTH, [0] * 6) == pytest.approx(0.0)
    assert normalized_mutual_info(TRUTH, [0] * 6) == pytest.approx(0.0)
    assert purity(TRUTH, [0] * 6) == pytest.approx(0.5)
    # singletons: purity 1 (why purity alone is not enough), ARI 0
    assert purity(TRUTH, range(6)) == 1.0
    assert adjusted_rand_index(TRUTH, range(6)) == pytest.approx(0.0)


def test_nn1_hand_example():
    x = np.array([0.0, 1.0, 5.0, 5.5, 20.0])
    D = np.abs(x[:, None] - x[None, :])
    # nearest: 0->1, 1->0, 2->3, 3->2, 4->3
    assert nearest_neighbours(D).tolist() == [1, 0, 3, 2, 3]
    assert nn1_accuracy(D, ["a", "a", "b", "b", "b"]) == 1.0
    assert nn1_accuracy(D, ["a", "a", "b", "b", "c"]) == pytest.approx(4 / 5)
    assert nn1_accuracy(D, ["a", "b", "a", "b", "a"]) == 0.0
    assert D[0, 0] == 0.0  # the input is not modified


def test_nn1_ties_go_to_the_lowest_index():
    D = np.array([[0, 1, 1], [1, 0, 2], [1, 2, 0]], dtype=float)
    assert nearest_neighbours(D).tolist() == [1, 0, 0]


def test_scores_bundle_and_errors():
    D = np.abs(np.arange(6.0)[:, None] - np.arange(6.0)[None, :])
    s = scores(D, TRUTH, PRED)
    assert set(s) == {"ari", "nmi", "purity", "nn1"}
    with pytest.raises(ValueError):
        adjusted_rand_index([1, 2], [1])
    with pytest.raises(ValueError):
        purity([], [])
    with pytest.raises(ValueError):
        nn1_accuracy(D, TRUTH[:3])


def _brute_ari(a, b):
    """ARI from explicit pair counting (independent of the contingency formula)."""
    n = len(a)
    pairs = list(itertools.combinations(range(n), 2))
    both = sum(a[i] == a[j] and b[i] == b[j] for i, j in pairs)
    sa = sum(a[i] == a[j] for i, j in pairs)
    sb = sum(b[i] == b[j] for i, j in pairs)
    expected = sa * sb / len(pairs)
    maximum = (sa + sb) / 2
    return 1.0 if maximum == expected else (both - expected) / (maximum - expected)


def _brute_nmi(a, b):
    n = len(a)
    ha = -sum(a.count(x) / n * math.log(a.count(x) / n) for x in set(a))
    hb = -sum(b.count(x) / n * math.log(b.count(x) / n) for x in set(b))
    mi = 0.0
    for x in set(a):
        for y in set(b):
            nxy = sum(1 for i in range(n) if a[i] == x and b[i] == y)
            if nxy:
                mi += nxy / n * math.log(nxy * n / (a.count(x) * b.count(y)))
    h = (ha + hb) / 2
    return 1.0 if h == 0 else mi / h


partitions = st.integers(2, 14).flatmap(
    lambda n: st.tuples(st.lists(st.integers(0, 3), min_size=n, max_size=n),
                        st.lists(st.integers(0, 4), min_size=n, max_size=n)))


@settings(deadline=None, max_examples=80)
@given(partitions)
def test_against_brute_force_and_invariances(pair):
    a, b = pair
    ari = adjusted_rand_index(a, b)
    assert ari == pytest.approx(_brute_ari(a, b), abs=1e-12)
    assert ari == pytest.approx(adjusted_rand_index(b, a), abs=1e-12)
    nmi = normalized_mutual_info(a, b)
    assert nmi == pytest.approx(min(max(_brute_nmi(a, b), 0.0), 1.0), abs=1e-12)
    assert 0.0 <= nmi <= 1.0
    assert nmi == pytest.approx(normalized_mutual_info(b, a), abs=1e-12)
    assert 0.0 < purity(a, b) <= 1.0
    assert adjusted_rand_index(a, a) == 1.0
    assert purity(a, a) == 1.0
    # renaming clusters changes nothing
    renamed = [f"c{x * 7 + 1}" for x in b]
    assert adjusted_rand_index(a, renamed) == pytest.approx(ari, abs=1e-12)
    assert purity(a, renamed) == pytest.approx(purity(a, b), abs=1e-12)
    # permuting the items together changes nothing
    perm = np.random.default_rng(len(a)).permutation(len(a))
    pa, pb = [a[i] for i in perm], [b[i] for i in perm]
    assert adjusted_rand_index(pa, pb) == pytest.approx(ari, abs=1e-12)
    assert normalized_mutual_info(pa, pb) == pytest.approx(nmi, abs=1e-12)
