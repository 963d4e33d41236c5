"""The manifold C^c of closed curves: residual, normal basis, projection (helper core)."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import SUBJECT16, needs_shared
from core_synth import curve_params, smooth_curve, subject16_curve, unit_srv
from hypothesis import given, settings
from hypothesis import strategies as st

from mocapgeo.manifold import closed as closed_curves
from mocapgeo.manifold import curves, sphere

#: the projection's target |G(q)|
TOL = 1e-12


@settings(deadline=None, max_examples=30)
@given(curve_params)
def test_srv_of_a_closed_curve_has_zero_residual(params):
    seed, m, n = params
    q = curves.to_srv(smooth_curve(seed, m, n, closed=True), closed=True).q
    assert np.linalg.norm(closed_curves.residual(q)) < 1e-12


@settings(deadline=None, max_examples=40)
@given(curve_params, st.floats(0.0, 20.0))
def test_projection_closes_and_is_idempotent(params, drift):
    seed, m, n = params
    q = curves.to_srv(smooth_curve(seed, m, n, closed=False, drift=drift)).q   # open: not closed
    q0 = q.copy()
    p, info = closed_curves.project(q, info=True)
    np.testing.assert_array_equal(q, q0)
    assert np.linalg.norm(closed_curves.residual(p)) <= TOL
    assert float(sphere.norm(p)) == pytest.approx(1.0, abs=1e-14)
    assert info["residual"] <= TOL
    again = closed_curves.project(p)
    assert np.abs(again - p).max() < 1e-12


def test_projection_converges_from_far_random_curves():
    rng = np.random.default_rng(7)
    for n in (2, 10, 62, 120):
        steps = rng.normal(size=(300, n)) + rng.normal(size=n)   # a drifting random walk
        walk = np.cumsum(steps, axis=0)
        q = curves.to_srv(walk, closed=False).q
        assert np.linalg.norm(closed_curves.residual(q)) > 0.1
        p, info = closed_curves.project(q, info=True)
        assert np.linalg.norm(closed_curves.residual(p)) <= TOL, (n, info)
        assert info["iterations"] <= 30


def test_projection_of_a_stack_matches_one_by_one():
    qs = np.stack([curves.to_srv(smooth_curve(s, 50, 6, False, drift=3.0)).q
                   for s in range(4)])
    together = closed_curves.project(qs)
    for q, p in zip(qs, together):
        np.testing.assert_allclose(closed_curves.project(q), p, atol=1e-13)


def test_large_projection():
    q = curves.to_srv(smooth_curve(11, 2000, 200, False, drift=4.0)).q
    assert np.linalg.norm(closed_curves.residual(q)) > 0.1
    p, info = closed_curves.project(q, info=True)
    assert np.linalg.norm(closed_curves.residual(p)) <= TOL
    assert info["iterations"] <= 10


def test_normal_basis_is_the_gradient_of_the_residual():
    q = unit_srv(3, 12, 4, closed=False)
    b = closed_curves.normal_basis(q)
    rng = np.random.default_rng(0)
    w = rng.normal(size=q.shape)
    step = 1e-6
    dg = (closed_curves.residual(q + step * w) - closed_curves.residual(q - step * w)) / (2 * step)
    np.testing.assert_allclose(dg, [sphere.inner(bi, w) for bi in b], rtol=1e-6, atol=1e-9)


@settings(deadline=None, max_examples=30)
@given(curve_params)
def test_tangent_projection(params):
    seed, m, n = params
    q = unit_srv(seed, m, n, closed=True)
    rng = np.random.default_rng(seed)
    w = rng.normal(size=q.shape)
    t = closed_curves.project_tangent(q, w)
    assert abs(float(sphere.inner(t, q))) < 1e-10
    dg = closed_curves.TangentSpaces(q[None]).normal(t, 0)
    assert float(sphere.norm(dg)) < 1e-10 * float(sphere.norm(w))
    np.testing.assert_allclose(closed_curves.project_tangent(q, t), t, atol=1e-12)
    # moving along a tangent keeps G small to second order
    step = 1e-4
    moved = sphere.normalize(q + step * t / float(sphere.norm(t)))
    assert np.linalg.norm(closed_curves.residual(moved)) < 10 * step ** 2


@needs_shared
@pytest.mark.parametrize("scale", [None, 10.0])
def test_every_subject16_take_projects(scale):
    for path in sorted(SUBJECT16.glob("*.amc")):
        q = subject16_curve(path, 200, closed=True, translation_scale=scale)
        assert np.linalg.norm(closed_curves.residual(q)) <= TOL, path.name


def test_sample_takes_project(samples):
    for name in ("16_01.amc", "16_15.amc", "16_35.amc"):
        q = subject16_curve(samples / name, 100, closed=True, translation_scale=10.0)
        assert q.shape == (100, 62)
        assert np.linalg.norm(closed_curves.residual(q)) <= TOL
