"""The sphere C^o: inner product, distance, log/exp, slerp, transport (helper core)."""

from __future__ import annotations

import numpy as np
import pytest
from core_synth import curve_params, unit_srv
from hypothesis import given, settings
from hypothesis import strategies as st

from mocapgeo.manifold import sphere


def _pair(params):
    seed, m, n = params
    return unit_srv(seed, m, n, False), unit_srv(seed + 1, m, n, False)


@settings(deadline=None, max_examples=40)
@given(curve_params)
def test_distance_is_exactly_symmetric(params):
    a, b = _pair(params)
    assert sphere.inner(a, b) == sphere.inner(b, a)
    assert sphere.distance(a, b) == sphere.distance(b, a)
    assert sphere.distance(a, a) < 1e-14
    assert 0.0 <= sphere.distance(a, b) <= np.pi


@settings(deadline=None, max_examples=40)
@given(curve_params)
def test_exp_inverts_log(params):
    a, b = _pair(params)
    a0, b0 = a.copy(), b.copy()
    v = sphere.log(a, b)
    assert abs(float(sphere.inner(v, a))) < 1e-12                # tangent
    assert float(sphere.norm(v)) == pytest.approx(float(sphere.distance(a, b)), rel=1e-10)
    np.testing.assert_allclose(sphere.exp(a, v), b, atol=1e-10)
    np.testing.assert_array_equal(a, a0)
    np.testing.assert_array_equal(b, b0)


@settings(deadline=None, max_examples=30)
@given(curve_params, st.floats(0.0, 1.0))
def test_slerp_is_the_geodesic(params, s):
    a, b = _pair(params)
    theta = float(sphere.distance(a, b))
    np.testing.assert_array_equal(sphere.slerp(a, b, 0.0), a)
    np.testing.assert_array_equal(sphere.slerp(a, b, 1.0), b)
    p = sphere.slerp(a, b, s)
    assert float(sphere.norm(p)) == pytest.approx(1.0, abs=1e-12)
    assert float(sphere.distance(a, p)) == pytest.approx(s * theta, abs=1e-7)
    assert float(sphere.distance(p, b)) == pytest.approx((1 - s) * theta, abs=1e-7)
    np.testing.assert_allclose(p, sphere.exp(a, s * sphere.log(a, b)), atol=1e-10)


def test_slerp_of_an_array_of_times():
    a, b = unit_srv(1, 30, 4, False), unit_srv(2, 30, 4, False)
    s = np.linspace(0, 1, 7)
    path = sphere.slerp(a, b, s)
    assert path.shape == (7, 30, 4)
    d = sphere.distance(path[:-1], path[1:])
    np.testing.assert_allclose(d, d[0], rtol=1e-8)


def test_log_of_the_same_point_is_zero():
    a = unit_srv(5, 20, 3, False)
    assert float(sphere.norm(sphere.log(a, a))) < 1e-7
    np.testing.assert_allclose(sphere.exp(a, np.zeros_like(a)), a, atol=1e-15)


@settings(deadline=None, max_examples=30)
@given(curve_params)
def test_transport_keeps_norm_and_tangency(params):
    a, b = _pair(params)
    rng = np.random.default_rng(params[0])
    v = sphere.project_tangent(a, rng.normal(size=a.shape))
    t = sphere.transport(v, a, b)
    assert abs(float(sphere.inner(t, b))) < 1e-10
    assert float(sphere.norm(t)) == pytest.approx(float(sphere.norm(v)), rel=1e-10)
    # the geodesic's own velocity is carried to its velocity at the end
    u = sphere.log(a, b)
    np.testing.assert_allclose(sphere.transport(u, a, b), -sphere.log(b, a), atol=1e-9)


def test_antipodal_slerp_is_refused():
    a = unit_srv(5, 20, 3, False)
    with pytest.raises(ValueError):
        sphere.slerp(a, -a, 0.5)


def test_normalize_refuses_zero():
    with pytest.raises(ValueError):
        sphere.normalize(np.zeros((4, 2)))
