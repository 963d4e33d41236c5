"""The curve low-pass (``--smooth``): a take at another pace, frame rate or lightly blurred is
still itself, and the distance does not depend on M (docs/metric.md)."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import SAMPLES, SHARED, SUBJECT16, needs_shared, sample
from hypothesis import given, settings
from hypothesis import strategies as st

from mocapgeo.body import retime
from mocapgeo.errors import MocapError
from mocapgeo.library import dataset
from mocapgeo.library import distance as dist
from mocapgeo.library import motion_curves as mcurves
from mocapgeo.library import pairs as pairs_mod
from mocapgeo.library.motion_curves import CurveOptions
from mocapgeo.manifold.curves import ANTIALIAS_GAIN, antialias_sigma, lowpass, resample

OTHERS = SHARED / "cmu" / "other-subjects"
#: the bar of the copies: distance to the copy over distance to the nearest other take
COPY_RATIO = 0.1
#: the bar of the grid: relative change of a distance from M = 100 to M = 400
GRID_CHANGE = 0.05


# -- the filter --------------------------------------------------------------------------------

@settings(max_examples=30, deadline=None)
@given(n=st.integers(20, 200), sigma=st.floats(0.3, 4.0), slope=st.floats(-3, 3),
       offset=st.floats(-3, 3))
def test_lowpass_keeps_straight_curves_and_their_ends(n, sigma, slope, offset):
    """Point reflection at the ends: a straight curve is its own low-pass (ends, slope)."""
    t = np.linspace(0.0, 1.0, n)[:, None]
    c = np.hstack([offset + slope * t, np.full_like(t, offset)])
    assert np.allclose(lowpass(c, sigma), c, rtol=0, atol=1e-12)


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), sigma=st.floats(0.5, 5.0))
def test_lowpass_of_a_loop_keeps_its_mean_and_input(seed, sigma):
    c = np.random.default_rng(seed).normal(size=(64, 3))
    before = c.copy()
    out = lowpass(c, sigma, closed=True)
    assert np.array_equal(c, before)
    assert np.allclose(out.mean(axis=0), c.mean(axis=0), rtol=0, atol=1e-12)
    assert np.all(out.std(axis=0) < c.std(axis=0))


@pytest.mark.parametrize("m", [25, 100])
def test_antialias_filter_leaves_the_gain_at_the_target_nyquist(m):
    """A wiggle at the M grid's Nyquist frequency keeps ANTIALIAS_GAIN of its amplitude; one
    at a tenth of it almost all."""
    segments = 40 * m
    t = np.linspace(0.0, 1.0, segments + 1)
    sigma = antialias_sigma(segments + 1, m)
    for freq, kept in ((m / 2, ANTIALIAS_GAIN), (m / 20, 0.98)):
        wave = np.sin(2 * np.pi * freq * t)[:, None]
        inner = slice(segments // 4, 3 * segments // 4)
        amp = np.abs(lowpass(wave, sigma)[inner]).max()
        assert amp == pytest.approx(kept, abs=0.01)
    assert antialias_sigma(51, 50) == antialias_sigma(31, 50) == 0.0    # nothing to alias


def test_smoothing_follows_the_motion_not_its_frame_rate():
    """The low-pass's width in seconds is (nearly) the same at 120, 60 and 30 fps."""
    m = sample("16_15")
    opts = CurveOptions()
    seconds = [mcurves.smoothing_sigma(x, opts) * x.frame_time
               for x in (m, retime.decimate(m, 2), retime.decimate(m, 4))]
    assert seconds[0] > 0
    assert np.allclose(seconds, seconds[0], rtol=0.05)
    assert mcurves.smoothing_sigma(m, CurveOptions(smooth=0.0)) == 0.0


def test_smooth_zero_samples_the_frames_as_they_are():
    m = sample("16_35")
    opts = CurveOptions(30, smooth=0.0)
    raw = mcurves.motion_curve(m, CurveOptions(m.n_frames - 1, smooth=0.0))
    assert np.array_equal(mcurves.motion_curve(m, opts), resample(raw, 30))


def test_smooth_is_part_of_every_key_and_checked():
    a, b = CurveOptions(50), CurveOptions(50, smooth=0.05)
    assert a.smooth == mcurves.DEFAULT_SMOOTH > 0
    assert dist.options("l2").curve.smooth == 0.0                 # the paper's baseline
    assert dist.options("shape").curve.smooth == mcurves.DEFAULT_SMOOTH
    assert dataset.content_key("f", "s", a) != dataset.content_key("f", "s", b)
    for bad in (-0.1, float("nan"), float("inf"), 2.0):
        with pytest.raises(MocapError, match="smooth must be"):
            CurveOptions(50, smooth=bad)


def test_cli_smooth_default_matches_the_library():
    from mocapgeo.cli.distance import SMOOTH_DEFAULT

    assert SMOOTH_DEFAULT == mcurves.DEFAULT_SMOOTH


# -- on real takes -----------------------------------------------------------------------------

def _shape(motions, samples: int = mcurves.DEFAULT_SAMPLES) -> np.ndarray:
    """(N-1,) shape distances of motions[0] to each of the others (default options)."""
    opts = dist.options("shape", samples)
    curves = np.stack([mcurves.motion_curve(x, opts.curve) for x in motions])
    prepared = dataset.metric_data(curves, "shape", opts.curve.route_weight)
    pairs = np.array([(0, j) for j in range(1, len(motions))])
    d, fails = pairs_mod.pair_block(prepared, pairs, "shape")
    assert not fails
    return d


def _take(folder, name):
    from mocapgeo.io import load

    return load(str(next(folder.glob(f"**/{name}.amc"))))


#: (folder, take, its nearest other take in its folder with the default options: subject 16's
#: 58, other-subjects' 11; bench/metric.py and `mocapgeo distance --query` find them)
REAL = [(SUBJECT16, "16_15", "16_47"), (OTHERS, "02_01", "02_02"), (OTHERS, "127_09", "127_10")]
#: copies within COPY_RATIO of the nearest other take: (label, copy of a Motion)
SAME = [("pace +15 %", lambda m: retime.replay(m, retime.pace_warp(0.15))),
        ("pace -15 %", lambda m: retime.replay(m, retime.pace_warp(-0.15))),
        ("60 fps", lambda m: retime.decimate(m, 2))]
#: copies that stay nearer than the nearest other take by the factor measured in
#: docs/results/metric.md, short of COPY_RATIO (docs/metric.md says why): (label, copy, bar)
NEARER = [("30 fps", lambda m: retime.decimate(m, 4), 0.2),
          ("Gaussian 2 frames", lambda m: retime.blur(m, 2.0), 0.15),
          ("Gaussian 4 frames", lambda m: retime.blur(m, 4.0), 0.4)]


@needs_shared
@pytest.mark.parametrize("folder, name, nearest", REAL)
def test_copies_of_a_take_are_nearer_than_any_other_take(folder, name, nearest):
    """Replayed at +-15 % pace or at 60 fps: within COPY_RATIO of the distance to the nearest
    other take; at 30 fps or blurred by 2 and 4 frames, within the measured bars."""
    take = _take(folder, name)
    copies = [f(take) for _, f in SAME] + [f(take) for _, f, _ in NEARER]
    d = _shape([take, _take(folder, nearest), *copies])
    ratio = dict(zip([x[0] for x in SAME + NEARER], d[1:] / d[0]))
    bars = {label: COPY_RATIO for label, _ in SAME} | {label: bar for label, _, bar in NEARER}
    assert all(ratio[k] <= bars[k] for k in bars), ratio


@needs_shared
def test_distance_has_converged_at_the_default_grid():
    """Two runs (about 4 of their periods long, so the motion filter is wider than the M = 100
    grid's anti-alias filter): the distance at M = 100 is within GRID_CHANGE of M = 400's.
    Longer takes need a finer grid (docs/metric.md)."""
    a, b = _take(OTHERS, "127_09"), _take(OTHERS, "127_10")
    opts = dist.options("shape").curve
    assert all(mcurves.smoothing_sigma(x, opts) > antialias_sigma(x.n_frames, 100)
               for x in (a, b))
    coarse, = _shape([a, b], 100)
    fine, = _shape([a, b], 400)
    assert abs(coarse - fine) <= GRID_CHANGE * fine, (coarse, fine)


def test_samples_stay_themselves_when_replayed():
    """The shipped takes (no shared data needed): the walk replayed at +-15 % pace or at 60 fps
    is within COPY_RATIO of its distance to the run."""
    assert SAMPLES.is_dir()
    walk, run = sample("16_15"), sample("16_35")
    d = _shape([walk, run, *(f(walk) for _, f in SAME)])
    assert np.all(d[1:] <= COPY_RATIO * d[0]), d / d[0]
