"""Karcher means on C^o, C^c and motion space (helper core)."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import SUBJECT16, needs_shared
from core_synth import subject16_curve, unit_srv
from hypothesis import given, settings
from hypothesis import strategies as st

from mocapgeo.manifold import closed as closed_curves
from mocapgeo.manifold import geodesic, mean, sphere


def _cost(mu, qs, w, closed):
    w = np.asarray(w, dtype=float) / np.sum(w)
    if closed:
        d = [geodesic.path_straighten(mu, q).length for q in qs]
    else:
        d = [float(sphere.distance(mu, q)) for q in qs]
    return 0.5 * float(np.dot(w, np.square(d)))


@settings(deadline=None, max_examples=15)
@given(st.integers(0, 2 ** 31), st.integers(2, 5), st.integers(2, 120),
       st.lists(st.floats(0.1, 10.0), min_size=5, max_size=5))
def test_open_mean_beats_every_input(seed, count, n, weights):
    qs = np.stack([unit_srv(seed + i, 40, n, False) for i in range(count)])
    w = weights[:count]
    before = qs.copy()
    r = mean.karcher_mean(qs, w)
    np.testing.assert_array_equal(qs, before)
    assert r.converged
    assert np.all(np.diff(r.costs) <= 0)
    assert float(sphere.norm(r.mean)) == pytest.approx(1.0, abs=1e-12)
    assert r.cost == pytest.approx(_cost(r.mean, qs, w, False), rel=1e-9)
    for q in qs:
        assert r.cost < _cost(q, qs, w, False)


def test_open_mean_of_two_is_the_midpoint():
    a, b = unit_srv(1, 50, 7, False), unit_srv(2, 50, 7, False)
    r = mean.karcher_mean(np.stack([a, b]))
    np.testing.assert_allclose(r.mean, sphere.slerp(a, b, 0.5), atol=1e-6)
    r = mean.karcher_mean(np.stack([a, b]), [3.0, 1.0])
    np.testing.assert_allclose(r.mean, sphere.slerp(a, b, 0.25), atol=1e-6)


@pytest.mark.parametrize("closed", [False, True])
def test_one_hot_weights_give_that_curve(closed):
    qs = np.stack([unit_srv(s, 30, 5, closed) for s in range(3)])
    for i in range(3):
        w = np.zeros(3)
        w[i] = 1.0
        r = mean.karcher_mean(qs, w, closed=closed)
        np.testing.assert_allclose(r.mean, qs[i], atol=1e-12)
        assert r.distances[i] < 1e-6
        assert r.distances[i - 1] > 0.1


def test_closed_mean_beats_every_input():
    qs = np.stack([unit_srv(10 + s, 30, 6, True) for s in range(3)])
    w = [1.0, 2.0, 0.5]
    r = mean.karcher_mean(qs, w, closed=True)
    assert np.linalg.norm(closed_curves.residual(r.mean)) <= 1e-12
    assert np.all(np.diff(r.costs) <= 0)
    assert r.iterations >= 1
    for q in qs:
        assert r.cost < _cost(q, qs, w, True)


def test_bad_weights_are_refused():
    qs = np.stack([unit_srv(s, 20, 3, False) for s in range(2)])
    for w in ([0, 0], [1, -1], [1, np.nan], [1, 2, 3]):
        with pytest.raises(ValueError):
            mean.karcher_mean(qs, w)


def test_aligned_mean_with_a_given_alignment():
    # aligning by identity reduces to the plain mean
    qs = np.stack([unit_srv(s, 30, 4, False) for s in range(3)])
    r = mean.aligned_mean(qs, align=lambda mu, q: q)
    plain = mean.karcher_mean(qs)
    np.testing.assert_allclose(r.mean, plain.mean, atol=1e-12)


def test_aligned_mean_on_sample_walks(samples):
    pytest.importorskip("mocapgeo.manifold.reparam")
    names = ["16_15.amc", "16_35.amc"]
    qs = np.stack([subject16_curve(samples / n, 60, False) for n in names])
    plain = mean.karcher_mean(qs)
    r = mean.aligned_mean(qs, rounds=2)
    assert r.cost <= plain.cost + 1e-12
    assert np.all(np.diff(r.costs) <= 1e-12)


@needs_shared
def test_mean_of_subject16_walks():
    names = ["16_15.amc", "16_16.amc", "16_21.amc", "16_22.amc"]
    qs = np.stack([subject16_curve(SUBJECT16 / n, 100, False) for n in names])
    r = mean.karcher_mean(qs)
    assert r.converged
    for q in qs:
        assert r.cost < _cost(q, qs, np.ones(len(qs)), False)
    closed = np.stack([subject16_curve(SUBJECT16 / n, 60, True) for n in names[:3]])
    rc = mean.karcher_mean(closed, closed=True, max_iter=5)
    assert np.linalg.norm(closed_curves.residual(rc.mean)) <= 1e-12
    assert np.all(np.diff(rc.costs) <= 0)
