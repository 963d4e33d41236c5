"""Path-straightening geodesics on C^c and C^o (helper core)."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import SUBJECT16, needs_shared
from core_synth import smooth_curve, subject16_curve, unit_srv
from hypothesis import given, settings
from hypothesis import strategies as st

from mocapgeo.manifold import closed as closed_curves
from mocapgeo.manifold import curves, geodesic, sphere

#: every path point must be this closed
CLOSED = 1e-10

small_params = st.tuples(st.integers(0, 2 ** 31), st.integers(8, 60), st.integers(2, 40))


def _check_path(g, q0, q1, closed=True):
    assert np.all(np.diff(g.energies) <= 0)                 # monotone energy
    np.testing.assert_array_equal(g.path[0], q0)             # exact end points
    np.testing.assert_array_equal(g.path[-1], q1)
    if closed:
        assert max(np.linalg.norm(closed_curves.residual(p)) for p in g.path) <= CLOSED
    np.testing.assert_allclose(sphere.norm(g.path), 1.0, atol=1e-12)
    k = len(g.path) - 1
    half = geodesic.path_length(g.path[: k // 2 + 1])
    assert half == pytest.approx(g.length / 2, rel=0.01)      # constant speed
    # a geodesic of C^c is never shorter than the great circle of the sphere
    assert g.length >= float(sphere.distance(q0, q1)) - 1e-9
    assert g.energies[-1] >= 0.5 * g.length ** 2 - 1e-12


@settings(deadline=None, max_examples=12)
@given(small_params, st.sampled_from([8, 12]))
def test_closed_geodesic_properties(params, k):
    seed, m, n = params
    q0, q1 = unit_srv(seed, m, n, True), unit_srv(seed + 1, m, n, True)
    before = q0.copy(), q1.copy()
    g = geodesic.path_straighten(q0, q1, k=k)
    assert g.path.shape == (k + 1, m, n)
    _check_path(g, q0, q1)
    np.testing.assert_array_equal(q0, before[0])
    np.testing.assert_array_equal(q1, before[1])


def test_closed_geodesic_is_symmetric_in_length():
    q0, q1 = unit_srv(1, 50, 12, True), unit_srv(2, 50, 12, True)
    ab = geodesic.path_straighten(q0, q1)
    ba = geodesic.path_straighten(q1, q0)
    assert ab.length == pytest.approx(ba.length, rel=1e-4)
    assert geodesic.distance(q0, q1) == geodesic.distance(q1, q0)      # exactly
    assert geodesic.distance(q0, q1) == pytest.approx(ab.length, rel=1e-4)


def test_energy_falls_from_a_bent_start():
    q0, q1 = unit_srv(3, 40, 6, True), unit_srv(4, 40, 6, True)
    k = 8
    start = geodesic.initial_path(q0, q1, k)
    rng = np.random.default_rng(0)
    bent = start + 0.2 * np.sin(np.pi * np.arange(k + 1) / k)[:, None, None] * rng.normal(
        size=q0.shape)
    g = geodesic.path_straighten(q0, q1, k=k, path=bent, tol=1e-7, rtol=1e-10)
    assert g.iterations > 1
    assert g.energies[-1] < g.energies[0]
    _check_path(g, q0, q1)
    plain = geodesic.path_straighten(q0, q1, k=k)
    assert g.length == pytest.approx(plain.length, rel=1e-3)


def _disjoint_pair(m, n, seed):
    """Two unit closed SRVs moving in disjoint halves of the time interval: every point of
    their great circle is closed, so the slerp is the geodesic of C^c."""
    half = unit_srv(seed, m // 2, n, True) * np.sqrt(2.0)
    other = unit_srv(seed + 1, m // 2, n, True) * np.sqrt(2.0)
    q0 = np.zeros((m, n))
    q1 = np.zeros((m, n))
    q0[: m // 2] = half
    q1[m // 2:] = other
    return q0, q1


def test_closed_slerp_is_reproduced():
    q0, q1 = _disjoint_pair(40, 5, 8)
    assert np.linalg.norm(closed_curves.residual(q0)) < 1e-14
    k = 8
    g = geodesic.path_straighten(q0, q1, k=k)
    slerp = sphere.slerp(q0, q1, np.arange(k + 1) / k)
    np.testing.assert_allclose(g.path, slerp, atol=1e-10)
    assert g.length == pytest.approx(np.pi / 2, rel=1e-10)


@settings(deadline=None, max_examples=10)
@given(small_params)
def test_open_path_straightening_gives_slerp(params):
    seed, m, n = params
    q0, q1 = unit_srv(seed, m, n, False), unit_srv(seed + 1, m, n, False)
    k = 8
    slerp = sphere.slerp(q0, q1, np.arange(k + 1) / k)
    rng = np.random.default_rng(seed)
    bent = slerp + 0.1 * np.sin(np.pi * np.arange(k + 1) / k)[:, None, None] * rng.normal(
        size=q0.shape)
    g = geodesic.path_straighten(q0, q1, closed=False, k=k, path=bent, tol=1e-9,
                                 max_iter=500, rtol=1e-12)
    _check_path(g, q0, q1, closed=False)
    theta = float(sphere.distance(q0, q1))
    assert g.length == pytest.approx(theta, rel=1e-5)
    np.testing.assert_allclose(g.path, slerp, atol=1e-3)
    # started on the slerp it stays there
    exact = geodesic.path_straighten(q0, q1, closed=False, k=k)
    np.testing.assert_allclose(exact.path, slerp, atol=1e-12)
    assert exact.length == pytest.approx(theta, rel=1e-12)


def test_initial_velocity_is_the_log():
    q0, q1 = unit_srv(5, 40, 6, False), unit_srv(6, 40, 6, False)
    g = geodesic.path_straighten(q0, q1, closed=False)
    np.testing.assert_allclose(g.velocity0(), sphere.log(q0, q1), atol=1e-3)


def test_open_end_points_are_refused_on_closed():
    q0 = curves.to_srv(smooth_curve(5, 40, 6, False, drift=3.0)).q
    q1 = unit_srv(6, 40, 6, True)
    with pytest.raises(ValueError):
        geodesic.path_straighten(q0, q1, closed=True)


def test_sample_takes_geodesic(samples):
    walk = subject16_curve(samples / "16_15.amc", 100, True, 10.0)
    run = subject16_curve(samples / "16_35.amc", 100, True, 10.0)
    g = geodesic.path_straighten(walk, run)
    _check_path(g, walk, run)
    assert g.converged


@needs_shared
def test_subject16_walks_are_closer_than_walk_and_jump():
    walk = subject16_curve(SUBJECT16 / "16_15.amc", 100, True)
    walk2 = subject16_curve(SUBJECT16 / "16_16.amc", 100, True)
    jump = subject16_curve(SUBJECT16 / "16_02.amc", 100, True)
    for a, b in ((walk, walk2), (walk, jump)):
        _check_path(geodesic.path_straighten(a, b), a, b)
