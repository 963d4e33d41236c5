"""Curves: SRV map and its exact inverse, resampling, Motion <-> curve (helper core)."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import SUBJECT16, needs_shared
from core_synth import curve_params, smooth_curve
from hypothesis import given, settings
from hypothesis import strategies as st

from mocapgeo import io
from mocapgeo.library import motion_curves
from mocapgeo.manifold import curves, sphere

#: round-trip tolerance relative to the curve's extent
EXACT = 1e-12


def _rel_err(a, b):
    return np.max(np.abs(a - b)) / max(1.0, np.max(np.abs(b)))


@settings(deadline=None, max_examples=40)
@given(curve_params, st.booleans(), st.floats(0.0, 5.0))
def test_srv_inverse_is_exact(params, closed, drift):
    seed, m, n = params
    c = smooth_curve(seed, m, n, closed, drift) * 3.0 + 1.0
    c_before = c.copy()
    s = curves.to_srv(c, closed)
    assert s.q.shape == (m, n)
    assert abs(float(sphere.norm(s.q)) - 1.0) < 1e-13
    assert _rel_err(s.curve(), c) < EXACT
    np.testing.assert_array_equal(c, c_before)           # input untouched
    # the length is the polyline's length
    seg = (np.roll(c, -1, 0) - c) if closed else np.diff(c, axis=0)
    assert s.length == pytest.approx(np.linalg.norm(seg, axis=1).sum(), rel=1e-12)


def test_srv_with_pauses_round_trips():
    c = np.array([[0.0, 0], [1, 0], [1, 0], [1, 0], [1, 2], [0, 2]])
    for closed in (False, True):
        s = curves.to_srv(c, closed)
        assert np.all(s.q[1] == 0) and np.all(s.q[2] == 0)
        assert _rel_err(s.curve(), c) < EXACT


def test_zero_length_curve_is_refused():
    with pytest.raises(ValueError):
        curves.to_srv(np.ones((5, 3)))


@settings(deadline=None, max_examples=20)
@given(curve_params, st.booleans(), st.sampled_from(curves.KINDS))
def test_resample_keeps_samples(params, closed, kind):
    seed, m, n = params
    c = smooth_curve(seed, m, n, closed)
    same = curves.resample(c, m, closed, kind)
    assert _rel_err(same, c) < 1e-12
    fine = curves.resample(c, 2 * m, closed, kind)
    assert fine.shape == ((2 * m, n) if closed else (2 * m + 1, n))
    np.testing.assert_allclose(fine[::2][:len(c)], c, atol=1e-12 * max(1, np.abs(c).max()))


def test_closed_resample_is_periodic():
    c = smooth_curve(3, 40, 5, closed=True)
    t = np.array([0.1, 0.35, 0.9])
    for kind in curves.KINDS:
        a = curves.evaluate(c, t, closed=True, kind=kind)
        b = curves.evaluate(c, t + 1.0, closed=True, kind=kind)
        np.testing.assert_allclose(a, b, atol=1e-12)


def test_cubic_resampling_is_accurate():
    t = np.linspace(0, 1, 41)
    c = np.stack([np.sin(2 * np.pi * t), np.cos(2 * np.pi * t)], axis=1)
    fine = curves.resample(c, 400, closed=False, kind="cubic")
    tf = np.linspace(0, 1, 401)
    exact = np.stack([np.sin(2 * np.pi * tf), np.cos(2 * np.pi * tf)], axis=1)
    assert np.abs(fine - exact).max() < 1e-4


def _same_angles(a, b, unit):
    """Frames equal modulo a full turn (unwrapping may add turns)."""
    turn = 360.0 if unit == "deg" else 2 * np.pi
    d = np.mod(a - b + turn / 2, turn) - turn / 2
    return np.abs(d).max()


@pytest.mark.parametrize("name", ["16_01.amc", "16_15.amc", "16_35.amc"])
@pytest.mark.parametrize("scale", [None, 10.0])
def test_motion_curve_round_trip_samples(samples, name, scale):
    m = io.load(samples / name)
    c = motion_curves.channel_curve(m, translation_scale=scale)
    n = len(m.skeleton.rotation_columns()) + (3 if scale else 0)
    assert c.shape == (m.n_frames, n)
    assert np.all(np.abs(np.diff(c[:, :], axis=0)) < np.pi)   # unwrapped
    back = motion_curves.curve_to_motion(c, m, translation_scale=scale)
    assert back.n_frames == m.n_frames and back.frame_time == m.frame_time
    assert _same_angles(back.frames, m.frames, m.skeleton.angle_unit) < 1e-9
    # through the SRV and back
    s = curves.to_srv(c)
    again = motion_curves.curve_to_motion(s.curve(), m, translation_scale=scale)
    assert _same_angles(again.frames, m.frames, m.skeleton.angle_unit) < 1e-9


def test_curve_to_motion_resamples(samples):
    m = io.load(samples / "16_15.amc")
    c = motion_curves.channel_curve(m)
    short = motion_curves.curve_to_motion(c, m, n_frames=100)
    assert short.frames.shape == (100, m.skeleton.n_channels)
    np.testing.assert_allclose(short.frames[[0, -1]], back_ends(m), atol=1e-9)
    loop = motion_curves.curve_to_motion(curves.resample(c, 50, closed=True), m, n_frames=50,
                                  closed=True)
    assert loop.n_frames == 50


def back_ends(m):
    """First and last frames with angles unwrapped as the curve holds them."""
    c = motion_curves.channel_curve(m)
    frames = np.array(m.frames[[0, -1]])
    cols = motion_curves.curve_columns(m.skeleton)
    frames[:, cols] = np.rad2deg(c[[0, -1]]) if m.skeleton.angle_unit == "deg" else c[[0, -1]]
    return frames


def test_bad_scale_is_refused(samples):
    m = io.load(samples / "16_15.amc")
    with pytest.raises(ValueError):
        motion_curves.channel_curve(m, translation_scale=0.0)


@needs_shared
def test_all_subject16_takes_round_trip():
    for path in sorted(SUBJECT16.glob("*.amc")):
        m = io.load(path)
        for scale in (None, 5.0):
            c = motion_curves.channel_curve(m, translation_scale=scale)
            for closed in (False, True):
                s = curves.to_srv(c, closed)
                assert _rel_err(s.curve(), c) < EXACT, path.name


@needs_shared
def test_bvh_motions_round_trip():
    from conftest import SHARED

    paths = sorted((SHARED / "bvh").rglob("*.bvh"))[:6]
    assert paths
    for path in paths:
        m = io.load(path)
        c = motion_curves.channel_curve(m, translation_scale=10.0)
        back = motion_curves.curve_to_motion(c, m, translation_scale=10.0)
        assert _same_angles(back.frames, m.frames, m.skeleton.angle_unit) < 1e-9, path.name
