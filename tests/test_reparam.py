"""Reparametrization, DP alignment and motion-space distances (docs/geometry.md §6)."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import SAMPLES, SUBJECT16, needs_shared
from hypothesis import given, settings
from hypothesis import strategies as st

from mocapgeo.manifold import _dp, curves, reparam, sphere
from mocapgeo.manifold import closed as closed_curves

#: the accuracy asked of d(c, c o phi) at M = 100 (radians), for every curve sampled
#: from a continuous c o gamma, and on average
RECOVERY_TOL = 5e-3
SAMPLED_TOL = 5e-3
#: what the spline action reaches at M = 100: at most 6.6e-6 over 120 random curves, warps and
#: shifts (the polyline action left 3e-3 on average, 6e-3 at most)
SPLINE_TOL = 1e-4
#: the recovery error falls at least like M^-RATE (measured: about M^-3.5) from M = 25 to 50,
#: when it is at least RATE_FLOOR at M = 25 (below, the arccos floor 1.5e-8 gets near at M = 50)
RATE = 2.5
RATE_FLOOR = 1e-6
#: a curve warped by the discrete action is in the same orbit: recovered to ~1e-8 (the
#: arccos floor) as a rule; on very coarse grids (M < 10) up to ~1e-2
ORBIT_TOL = 1e-3
#: Fourier modes (amplitude 1/f^3) of the synthetic smooth curves
MODES = 3
#: the DP's largest step by default
D = reparam.AlignOptions().max_step


class SmoothCurve:
    """A random smooth curve in R^n as a function of t (periodic when closed)."""

    def __init__(self, seed: int, n: int, closed: bool):
        rng = np.random.default_rng(seed)
        f = np.arange(1, MODES + 1)
        self.coef = rng.normal(size=(MODES, 2, n)) / (f ** 3.0)[:, None, None]
        self.drift = np.zeros(n) if closed else rng.normal(size=n)
        self.closed = closed

    def __call__(self, t: np.ndarray) -> np.ndarray:
        t = np.asarray(t, dtype=float)[:, None]
        out = t * self.drift
        for k in range(MODES):
            w = 2 * np.pi * (k + 1) * t
            out = out + np.cos(w) * self.coef[k, 0] + np.sin(w) * self.coef[k, 1]
        return out

    def srv(self, m: int, gamma=None) -> np.ndarray:
        """Unit SRV on m segments of c o gamma (gamma = identity by default)."""
        t = curves.sample_times(m if self.closed else m + 1, self.closed)
        c = self(t if gamma is None else gamma(t))
        q, _ = curves.unit_and_length(curves.srv(c, closed=self.closed))
        return closed_curves.project(q) if self.closed else q


def open_warp(a: float, k: int):
    """A smooth increasing map of [0, 1] onto itself (|a| < 1)."""
    return lambda t: t + a * np.sin(np.pi * k * t) / (np.pi * k)


def circle_map(a: float, shift: float):
    """A smooth circle diffeomorphism with start-point shift (periods)."""
    return lambda t: shift + t + a * np.sin(2 * np.pi * t) / (2 * np.pi)


def random_q(seed: int, m: int, n: int) -> np.ndarray:
    return np.random.default_rng(seed).normal(size=(m, n))


def random_warp(seed: int, m: int) -> np.ndarray:
    """A rough random warp: increasing samples (m+1,) from 0 to 1, sometimes flat."""
    steps = np.random.default_rng(seed).exponential(size=m)
    steps[steps < 0.1] = 0.0
    cum = np.cumsum(steps)
    phi = np.concatenate([[0.0], cum]) / cum[-1]
    phi[-1] = 1.0
    return phi


seeds = st.integers(0, 2 ** 31)
dims = st.integers(2, 120)


# -- the group action ------------------------------------------------------------------------

@settings(deadline=None, max_examples=25)
@given(seeds, st.integers(2, 60), dims, st.booleans())
def test_identity_warp_and_integer_shifts_are_exact(seed, m, n, closed):
    q = random_q(seed, m, n)
    q.setflags(write=False)
    assert np.array_equal(reparam.warp(q, reparam.identity(m), closed=closed), q)
    if closed:
        s = int(seed % (3 * m)) - m
        assert np.array_equal(reparam.shift(q, s / m), np.roll(q, -s, axis=0))
        assert np.array_equal(reparam.shift(q, 1.0), q)


def spline_reference(q: np.ndarray, t: np.ndarray, closed: bool) -> np.ndarray:
    """Points (len(t), n) at times t of the cubic spline through q's polyline, by scipy:
    not-a-knot when open; closed: periodic after removing the curve's increment per period."""
    from scipy.interpolate import CubicSpline

    m = q.shape[0]
    c = curves.srv_inverse(q, np.zeros(q.shape[1]), closed=False)    # (M+1, n) vertices
    x = np.arange(m + 1) / m
    if not closed:
        return CubicSpline(x, c, axis=0)(t)
    step = c[m] - c[0]
    flat = c - x[:, None] * step
    flat[m] = flat[0]
    per = np.floor(t)
    return (CubicSpline(x, flat, axis=0, bc_type="periodic")(t - per)
            + (t - per)[:, None] * step + per[:, None] * step)


@settings(deadline=None, max_examples=25)
@given(seeds, st.integers(3, 60), dims, st.booleans(), st.floats(-2.0, 2.0))
def test_warp_is_the_srv_of_the_spline_at_the_warped_times(seed, m, n, closed, s):
    """The action samples the cubic spline of q's polyline at gamma(t_k) and takes the SRV
    of those points again (checked against scipy's spline)."""
    q = random_q(seed, m, n)
    phi = random_warp(seed + 1, int(seed % 90) + 1)
    shift_ = s if closed else 0.0
    out = reparam.warp(q, phi, closed=closed, shift=shift_)
    assert out.shape == (len(phi) - 1, n)
    assert np.all(np.isfinite(out))
    points = spline_reference(q, phi + shift_, closed)
    expected = curves.srv(points, closed=False)
    assert np.allclose(out, expected, rtol=0.0, atol=1e-8 * (1 + np.abs(expected).max()))


@settings(deadline=None, max_examples=15)
@given(seeds, dims, st.floats(-0.8, 0.8), st.floats(-0.8, 0.8))
def test_composition_up_to_discretization(seed, n, a, b):
    """(q o phi) o psi = q o (phi o psi), the gap shrinking with M; norm kept likewise."""
    c = SmoothCurve(seed, n, closed=False)
    gaps, norms = [], []
    for m in (50, 100, 200):
        q = c.srv(m)
        grid = reparam.identity(m)
        phi, psi = open_warp(a, 1)(grid), open_warp(b, 2)(grid)
        lhs = reparam.warp(reparam.warp(q, phi), psi)
        rhs = reparam.warp(q, reparam.compose(phi, psi))
        gaps.append(float(sphere.distance(sphere.normalize(lhs), sphere.normalize(rhs))))
        norms.append(abs(float(sphere.norm(rhs)) - 1.0))
    for m, gap, nerr in zip((50, 100, 200), gaps, norms):
        assert gap <= 2.0 / m              # first order in h
        assert nerr <= 10.0 / m ** 2       # second order in h


@settings(deadline=None, max_examples=15)
@given(seeds, dims, st.floats(-0.8, 0.8), st.floats(-3.0, 3.0))
def test_closed_curve_stays_closed(seed, n, a, s):
    q = SmoothCurve(seed, n, closed=True).srv(64)
    grid = reparam.identity(64)
    out = reparam.warp(q, circle_map(a, 0.0)(grid), closed=True, shift=s)
    assert np.linalg.norm(closed_curves.residual(out)) <= 1e-12
    assert np.linalg.norm(closed_curves.residual(closed_curves.project(out))) <= 1e-12
    # fractional shifts compose: s then -s returns to q up to discretization
    back = reparam.shift(reparam.shift(q, s), -s)
    assert float(sphere.distance(q, sphere.normalize(back))) <= 0.05


def test_warp_checks_and_inverse():
    q = random_q(0, 10, 3)
    for bad in ([0.0, 0.6, 0.5, 1.0], [0.1, 1.0], [0.0, 0.9], [[0.0, 1.0]]):
        with pytest.raises(ValueError):
            reparam.warp(q, np.array(bad))
    with pytest.raises(ValueError):
        reparam.warp(q, reparam.identity(10), closed=False, shift=0.5)
    phi = open_warp(0.7, 1)(reparam.identity(200))
    ident = reparam.compose(phi, reparam.invert(phi))
    assert np.max(np.abs(ident - reparam.identity(200))) < 1e-3


# -- the DP -----------------------------------------------------------------------------------

@pytest.mark.parametrize("d", [6, 7])
def test_move_table(d):
    di, dj, start, ca, cc_, length = _dp.move_table(d)
    assert len(di) == sum(np.gcd(i, j) == 1 for i in range(1, d + 1) for j in range(1, d + 1))
    for m in range(len(di)):
        sl = slice(start[m], start[m + 1])
        assert start[m + 1] - start[m] == di[m] + dj[m] - 1   # coprime: no lattice point inside
        assert np.isclose(length[sl].sum(), di[m])
        assert np.all((ca[sl] >= 0) & (ca[sl] < di[m]) & (cc_[sl] >= 0) & (cc_[sl] < dj[m]))


@settings(deadline=None, max_examples=15)
@given(seeds, st.integers(2, 80), st.integers(2, 80), dims)
def test_dp_warp_is_a_warp_and_beats_the_straight_path(seed, mb, mg, n):
    if max(mb, mg) > D * min(mb, mg):
        with pytest.raises(ValueError):
            reparam.dp_warp(random_q(seed, mb, n), random_q(seed + 1, mg, n))
        return
    b, g = random_q(seed, mb, n), random_q(seed + 1, mg, n)
    phi = reparam.dp_warp(b, g)
    assert phi.shape == (mb + 1,) and phi[0] == 0.0 and phi[-1] == 1.0
    assert np.all(np.diff(phi) > 0)
    if mb == mg:   # the DP optimum is at least the identity path's exact integral
        s = b @ g.T
        di, dj, start, ca, cc_, length = _dp.move_table(D)
        w = length * np.repeat(np.sqrt(dj / di) / mb, np.diff(start))
        best, ki, kj = _dp.dp_warp_kernel(s, di, dj, start, ca, cc_, w)
        assert best >= np.trace(s) / mb - 1e-12
        assert ki[0] == kj[0] == 0 and ki[-1] == mb and kj[-1] == mg


def test_the_step_limit_is_an_option():
    """Cell counts 1:3 need steps of 3: refused with max_step = 2, a warp with the default."""
    b, g = random_q(1, 10, 3), random_q(2, 30, 3)
    with pytest.raises(ValueError, match="steps up to 2"):
        reparam.dp_warp(b, g, options=reparam.AlignOptions(max_step=2))
    phi = reparam.dp_warp(b, g)
    assert phi.shape == (11,) and np.all(np.diff(phi) > 0)
    with pytest.raises(TypeError):
        reparam.AlignOptions(2)                           # keyword-only


@pytest.mark.parametrize("bad", [{"max_step": 0}, {"start_candidates": 0}, {"refine_sweeps": -1},
                                 {"refine_iterations": 2.5}, {"blur_tol": float("nan")},
                                 {"refine_max_move": 0.0}, {"start_margin": -0.1}])
def test_align_options_refuse_what_the_search_cannot_do(bad):
    [name] = bad
    with pytest.raises(ValueError, match=f"AlignOptions.{name} must be"):
        reparam.AlignOptions(**bad)


def test_dp_of_a_curve_with_itself_is_the_identity():
    q = SmoothCurve(3, 10, closed=False).srv(80)
    assert np.allclose(reparam.dp_warp(q, q), reparam.identity(80))


@settings(deadline=None, max_examples=10)
@given(seeds, st.integers(8, 80), dims, st.integers(0, 10 ** 6))
def test_shared_inner_matrix_gives_the_same_dp(seed, m, n, k):
    """The DP from S's rolled columns (one S per pair, S^T for the other way) equals dp_warp
    on the rolled curve bit for bit."""
    a = SmoothCurve(seed, n, True).srv(m)
    b = SmoothCurve(seed + 3, n, True).srv(m)
    pa, pb = reparam.prepare(a, True), reparam.prepare(b, True)
    s = reparam._inner(pa, pb)
    k %= m
    assert np.array_equal(reparam._dp_on_inner(np.roll(s, -k, axis=1), D),
                          reparam.dp_warp(pa.q, np.roll(pb.q, -k, axis=0)))
    assert np.array_equal(reparam._dp_on_inner(np.roll(s.T, -k, axis=1), D),
                          reparam.dp_warp(pb.q, np.roll(pa.q, -k, axis=0)))


@settings(deadline=None, max_examples=10)
@given(seeds, st.integers(4, 60), dims, st.booleans())
def test_objective_step_only_above_its_floor(seed, m, n, closed):
    """The Gauss-Newton step written with a trial's cosine (floor below it) is bit for bit the
    step computed on its own; at or below the floor the step buffer is left alone."""
    b = SmoothCurve(seed, n, closed).srv(m)
    g = SmoothCurve(seed + 1, n, closed).srv(m)
    w, cum, d = reparam._spline(g, closed)
    u = np.sort(np.random.default_rng(seed).uniform(0.0, m, m + 1))
    if not closed:                                        # open: fixed end knots
        u[0], u[-1] = 0.0, float(m)
    fresh, trial = np.zeros(m + 1), np.zeros(m + 1)
    f = _dp.warp_objective(b, w, cum, d, u, closed, True, fresh, -np.inf)
    assert _dp.warp_objective(b, w, cum, d, u, closed, True, trial, f - 1e-9) == f
    assert np.array_equal(trial, fresh)
    untouched = np.full(m + 1, 7.0)
    assert _dp.warp_objective(b, w, cum, d, u, closed, True, untouched, f) == f
    assert np.all(untouched == 7.0)
    assert _dp.warp_objective(b, w, cum, d, u, closed, False, untouched, -np.inf) == f


@settings(deadline=None, max_examples=15)
@given(seeds, st.integers(3, 60), dims, st.booleans())
def test_spline_positions_and_derivatives(seed, m, n, closed):
    """The kernel's spline points match scipy's, its derivatives central differences, and
    integer knots give the polyline's vertices bit for bit."""
    q = random_q(seed, m, n)
    w, cum, d = reparam._spline(q, closed)
    rng = np.random.default_rng(seed)
    lo, hi = (-m, 2 * m) if closed else (0.0, m)
    u = np.concatenate([rng.uniform(lo, hi, 20), np.arange(m + 1.0)])
    pos, der = np.empty((len(u), n)), np.empty((len(u), n))
    cell = np.empty(len(u), np.int64)
    _dp.positions(w, cum, d, u, closed, pos, cell, der, True)
    scale = 1 + np.abs(pos).max()
    assert np.allclose(pos, spline_reference(q, u / m, closed), rtol=0.0, atol=1e-10 * scale)
    assert np.array_equal(pos[20:], cum / m)
    eps = 1e-6
    inside = (u[:20] > lo + eps) & (u[:20] < hi - eps)
    plus, minus = np.empty((20, n)), np.empty((20, n))
    _dp.positions(w, cum, d, u[:20] + eps, closed, plus, cell[:20], der[:0], False)
    _dp.positions(w, cum, d, u[:20] - eps, closed, minus, cell[:20], der[:0], False)
    fd = (plus - minus) / (2 * eps)
    assert np.allclose(der[:20][inside], fd[inside], rtol=0.0, atol=1e-6 * (1 + np.abs(fd).max()))


# -- alignment and distances ------------------------------------------------------------------

@settings(deadline=None, max_examples=12)
@given(seeds, st.integers(24, 120), dims, st.booleans(), st.floats(-4.0, 4.0))
def test_orbit_recovered_exactly(seed, m, n, closed, s):
    """q and its image under the discrete action (warp, and any real shift when closed).

    From M = 24 up: on coarser grids the blurred refinement stage can stall in a local optimum
    (seen: 1.3e-3 at M = 16, n = 2), a documented limit of the method, not of the action.
    """
    q = SmoothCurve(seed, n, closed).srv(m)
    grid = reparam.identity(m)
    phi = circle_map(0.5, 0.0)(grid) if closed else open_warp(0.5, 1)(grid)
    g = reparam.warp(q, phi, closed=closed, shift=s if closed else 0.0)
    assert reparam.distance(q, g, closed=closed) <= ORBIT_TOL


@settings(deadline=None, max_examples=12)
@given(seeds, dims, st.floats(-0.6, 0.6), st.integers(1, 2))
def test_open_warp_recovered(seed, n, a, k):
    c = SmoothCurve(seed, n, closed=False)
    d = reparam.distance(c.srv(100), c.srv(100, open_warp(a, k)))
    assert d <= SAMPLED_TOL


@settings(deadline=None, max_examples=12)
@given(seeds, dims, st.floats(-0.6, 0.6), st.floats(0.0, 1.0))
def test_closed_shift_and_warp_recovered(seed, n, a, s):
    """Any start point, integer or fractional, plus a warp."""
    c = SmoothCurve(seed, n, closed=True)
    d = reparam.distance(c.srv(100), c.srv(100, circle_map(a, s)), closed=True)
    assert d <= SAMPLED_TOL


@pytest.mark.parametrize("closed", [False, True])
def test_recovery_on_average(closed):
    """Mean over a fixed set of curves, warps and (fractional) shifts at M = 100."""
    rng = np.random.default_rng(2026)
    ds = []
    for _ in range(12):
        c = SmoothCurve(int(rng.integers(2 ** 31)), int(rng.integers(2, 121)), closed)
        a = rng.uniform(-0.6, 0.6)
        gamma = circle_map(a, rng.uniform()) if closed else open_warp(a, 1)
        ds.append(reparam.distance(c.srv(100), c.srv(100, gamma), closed=closed))
    assert np.mean(ds) <= RECOVERY_TOL


@pytest.mark.parametrize("closed", [False, True])
def test_recovery_improves_with_m(closed):
    c = SmoothCurve(12345, 40, closed)
    gamma = circle_map(0.5, 0.37) if closed else open_warp(0.5, 1)
    ds = [reparam.distance(c.srv(m), c.srv(m, gamma), closed=closed) for m in (50, 100, 200)]
    assert ds[0] > ds[1] > ds[2]


@settings(deadline=None, max_examples=6)
@given(seeds, dims, st.floats(-0.6, 0.6), st.floats(0.0, 1.0), st.booleans())
def test_recovery_falls_much_faster_than_one_over_m(seed, n, a, s, closed):
    """The spline action's error is far below the bound and falls like a high power
    of 1/M (the polyline action's fell like 1/M)."""
    c = SmoothCurve(seed, n, closed)
    gamma = circle_map(a, s) if closed else open_warp(a, 1)
    ms = (25, 50, 100)
    ds = [reparam.distance(c.srv(m), c.srv(m, gamma), closed=closed) for m in ms]
    assert ds[-1] <= SPLINE_TOL
    if ds[0] >= RATE_FLOOR and ds[1] > 0:   # (a near 0: nothing to recover, rounding is
        # all; ds[1] == 0 when the shift is a whole number of cells at M = 50 only)
        assert np.log(ds[0] / ds[1]) / np.log(ms[1] / ms[0]) >= RATE


@settings(deadline=None, max_examples=12)
@given(seeds, st.integers(8, 60), dims, st.booleans())
def test_symmetric_and_never_above_unaligned(seed, m, n, closed):
    a = SmoothCurve(seed, n, closed).srv(m)
    b = SmoothCurve(seed + 1, n, closed).srv(m)
    pa, pb = reparam.prepare(a, closed), reparam.prepare(b, closed)
    d = reparam.pair_distance(pa, pb)
    assert d == reparam.pair_distance(pb, pa)
    assert d <= float(sphere.distance(pa.q, pb.q))
    al = reparam.align(a, b, closed=closed)
    assert al.distance <= float(sphere.distance(pa.q, pb.q))
    if closed:              # both ways in full; open pairs align the second way from the first
        assert d <= al.distance


@settings(deadline=None, max_examples=10)
@given(seeds, st.integers(8, 60), dims, st.booleans())
def test_alignment_is_what_it_says(seed, m, n, closed):
    """al.q is the action of (shift, phi) on g, made unit (and closed); al.distance its angle."""
    b = SmoothCurve(seed, n, closed).srv(m)
    g = SmoothCurve(seed + 7, n, closed).srv(m)
    b0, g0 = b.copy(), g.copy()
    al = reparam.align(b, g, closed=closed)
    assert np.array_equal(b, b0) and np.array_equal(g, g0)
    q = reparam.warp(reparam.prepare(g, closed).q, al.phi, closed=closed, shift=al.shift)
    q = closed_curves.project(q) if closed else sphere.normalize(q)
    assert float(sphere.distance(q, al.q)) <= 1e-6
    assert abs(al.distance - float(sphere.distance(reparam.prepare(b, closed).q, al.q))) <= 1e-9
    assert 0.0 <= al.shift < 1.0 and (closed or al.shift == 0.0)
    if closed:
        assert np.linalg.norm(closed_curves.residual(al.q)) <= 1e-10


def test_bad_pairs_are_refused():
    a = reparam.prepare(random_q(0, 20, 3))
    with pytest.raises(ValueError):
        reparam.pair_distance(a, reparam.prepare(random_q(1, 21, 3)))
    with pytest.raises(ValueError):
        reparam.pair_distance(a, reparam.prepare(random_q(1, 20, 3), closed=True))
    with pytest.raises(ValueError):
        reparam.prepare(np.zeros((1, 3)))


def test_geodesic_option():
    """geodesic=True: the path-straightening length, symmetric, at least the arc distance."""
    a = SmoothCurve(1, 6, True).srv(40)
    b = SmoothCurve(2, 6, True).srv(40)
    pa, pb = reparam.prepare(a, True), reparam.prepare(b, True)
    d = reparam.pair_distance(pa, pb)
    dg = reparam.pair_distance(pa, pb, geodesic=True)
    assert dg == reparam.pair_distance(pb, pa, geodesic=True)
    assert dg >= d - 1e-9


# -- real motions ------------------------------------------------------------------------------

def _motion_srv(path, m: int, closed: bool) -> np.ndarray:
    from mocapgeo import io
    from mocapgeo.library import motion_curves

    curve = curves.resample(motion_curves.channel_curve(io.load(path)), m, closed=closed)
    q, _ = curves.unit_and_length(curves.srv(curve, closed=closed))
    return q


def _check_real(paths, closed):
    """Exact recovery of a warped take; elastic distance below the unaligned one."""
    qs = [_motion_srv(p, 100, closed) for p in paths]
    grid = reparam.identity(100)
    warped = reparam.warp(qs[0], open_warp(0.4, 1)(grid), closed=closed,
                          shift=0.3 if closed else 0.0)
    assert reparam.distance(qs[0], warped, closed=closed) <= RECOVERY_TOL
    prepared = [reparam.prepare(q, closed) for q in qs]
    for i in range(len(qs)):
        for j in range(i + 1, len(qs)):
            d = reparam.pair_distance(prepared[i], prepared[j])
            assert d == reparam.pair_distance(prepared[j], prepared[i])
            assert d < float(sphere.distance(prepared[i].q, prepared[j].q))
    return prepared


@pytest.mark.parametrize("closed", [False, True])
def test_samples(closed):
    _check_real([SAMPLES / f"16_{k}.amc" for k in ("15", "35", "01")], closed)


@needs_shared
def test_subject16_walks_are_nearer_to_walks():
    """Two walks are nearer to each other than a walk is to a jump (open and closed)."""
    names = ("16_15", "16_16", "16_01")
    for closed in (False, True):
        p = _check_real([SUBJECT16 / f"{k}.amc" for k in names], closed)
        walk_walk = reparam.pair_distance(p[0], p[1])
        walk_jump = reparam.pair_distance(p[0], p[2])
        assert walk_walk < walk_jump


@settings(deadline=None, max_examples=30)
@given(seeds, st.integers(2, 200))
def test_inverse_knots_invert_the_warp(seed, m):
    """The second direction of an open pair starts from the inverse warp: increasing, the same
    ends, the identity for the identity, and phi(phi^-1(j)) = j at every cell j of g."""
    rng = np.random.default_rng(seed)
    inner = np.sort(rng.uniform(0.01, m - 0.01, m - 1)) + np.arange(1, m) * 1e-6 / m
    u = np.concatenate([[0.0], inner, [float(m)]])                   # strictly increasing
    v = reparam._inverse_knots(u)
    assert v[0] == 0.0 and v[-1] == m and np.all(np.diff(v) >= 0)
    ident = np.arange(m + 1, dtype=np.float64)
    assert np.array_equal(reparam._inverse_knots(ident), ident)
    # phi (piecewise linear through the knots) maps each inverse knot back onto its cell
    assert np.max(np.abs(np.interp(v, ident, u) - ident)) <= 1e-9 * m


@settings(deadline=None, max_examples=8)
@given(seeds, st.integers(8, 60), dims)
def test_open_pair_second_direction_never_below_its_start(seed, m, n):
    """The refinement from the inverse warp never ends below where it started, nor below no
    alignment: the distance is at most the unaligned one and the first direction's."""
    pa = reparam.prepare(SmoothCurve(seed, n, False).srv(m))
    pb = reparam.prepare(SmoothCurve(seed + 1, n, False).srv(m))
    if not reparam._precedes(pa, pb):
        pa, pb = pb, pa
    (f1, u1), (f2, _) = reparam._open_pair(pa, pb, reparam.AlignOptions())
    start = reparam._cos(pb.q, pa.splines()[0], reparam._inverse_knots(u1), False)
    assert f2 >= start - 1e-12
    assert f2 >= float(sphere.angle_cos(pb.q, pa.q))
    d = reparam.pair_distance(pa, pb)
    assert d <= float(np.arccos(np.clip(f1, -1, 1))) + 1e-12


def test_prepared_travels_without_its_spline_cache():
    """Worker processes get a Prepared's arrays, not the splines cached by an earlier pair;
    the distance is the same bits either way."""
    import pickle

    pa = reparam.prepare(random_q(3, 40, 5))
    pb = reparam.prepare(random_q(4, 40, 5))
    d = reparam.pair_distance(pa, pb)
    sent = pickle.loads(pickle.dumps(pa))
    assert "_splines" in pa.__dict__ and "_splines" not in sent.__dict__
    assert reparam.pair_distance(sent, pickle.loads(pickle.dumps(pb))) == d
