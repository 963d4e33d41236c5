"""Means of motions with the movement/detail split (issue 5): exactness, the Karcher
property on the movements, weights, and the split's effect on real takes."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from conftest import SAMPLES, SUBJECT16, needs_shared
from hypothesis import given, settings
from hypothesis import strategies as st

from mocapgeo.blending import blend as bl
from mocapgeo.blending import mean as mn
from mocapgeo.blending import quality as bq
from mocapgeo.body.kinematics import world_positions
from mocapgeo.manifold import closed as closed_curves
from mocapgeo.manifold import curves, geodesic, sphere
from mocapgeo.manifold import mean as km

#: frames of the windows of the sample walk used as a synthetic set
WINDOW = 90
#: start frames of those windows (same take, other phases: a set of similar walks)
STARTS = (0, 17, 40, 63)


def _load(name, folder=SAMPLES):
    from mocapgeo import io

    return io.load(str(folder / name))


@pytest.fixture(scope="module")
def trio():
    return [_load(n) for n in ("16_15.amc", "16_35.amc", "16_01.amc")]


@pytest.fixture(scope="module")
def windows():
    walk = _load("16_15.amc")
    return [walk.with_frames(walk.frames[s:s + WINDOW], source=f"walk@{s}") for s in STARTS]


def _movements(motions, space, m):
    """Unit SRVs (N, m, n) of the inputs' movements, built here from the blend's pieces."""
    clips, _ = mn.clips_for(motions, space)
    closed = space != "open"
    c0 = bl.resample_clip(clips[0], m)
    qs = []
    for clip in clips:
        c = bl.match_turns(bl.resample_clip(clip, m), c0, c0.shape[1] - 1)
        smooth, _ = bl.split_detail(c, closed, bl.BlendOptions().detail_smoothing_s * m / clip.duration)
        q = curves.to_srv(smooth, closed).q
        qs.append(closed_curves.project(q) if closed else q)
    return np.stack(qs)


def _dist(a, b, closed):
    return geodesic.path_straighten(a, b).length if closed else float(sphere.distance(a, b))


@pytest.mark.parametrize(("space", "m"), [("open", 80), ("closed", 40)])
def test_mean_of_movements_is_closer_than_any_member(trio, space, m):
    """Issue 5's check on the curve level, with the split: the mean's sum of squared
    distances to the movements is below every member's."""
    closed = space == "closed"
    res = mn.mean_motion(trio, space=space, samples=m)
    qs = _movements(trio, space, m)
    ref = km.karcher_mean(qs, closed=closed)
    # the mean averages exactly these movements
    np.testing.assert_allclose(res.report.distances, ref.distances, atol=1e-9)
    cost_mean = sum(d ** 2 for d in res.report.distances)
    for i, qi in enumerate(qs):
        cost_i = sum(_dist(qi, qj, closed) ** 2 for j, qj in enumerate(qs) if j != i)
        assert cost_mean < cost_i
    assert res.report.converged
    assert res.report.detail_smoothing_s == bl.BlendOptions().detail_smoothing_s
    assert res.report.costs == sorted(res.report.costs, reverse=True)


def test_shape_mean_is_closer_than_any_member(trio):
    """The same in motion space: the mean's cost to the smoothly aligned movements (an upper
    bound of its motion-space cost) is below each member's cost in motion-space distances."""
    from mocapgeo.manifold import reparam

    m = 40
    res = mn.mean_motion(trio, space="shape", samples=m)
    qs = _movements(trio, "shape", m)
    cost_mean = sum(d ** 2 for d in res.report.distances)
    for i, qi in enumerate(qs):
        cost_i = sum(reparam.distance(qi, qj, closed=True) ** 2
                     for j, qj in enumerate(qs) if j != i)
        assert cost_mean < cost_i


def test_split_brings_noisy_takes_closer(trio):
    """Capture noise the takes do not share makes raw curves look far apart (the reason for
    the split): the movements of walk, run and jump loops lie nearer their mean."""
    split = mn.mean_motion(trio, space="closed", samples=40)
    raw = mn.mean_motion(trio, space="closed", samples=40,
                         options=replace(mn.MEAN_OPTIONS, detail_smoothing_s=0.0))
    assert raw.report.detail_smoothing_s == 0.0
    assert split.report.costs[-1] < raw.report.costs[-1]


@settings(deadline=None, max_examples=12)
@given(member=st.integers(0, len(STARTS) - 1), method=st.sampled_from(mn.METHODS))
def test_one_weight_gives_that_member(windows, member, method):
    w = np.zeros(len(windows))
    w[member] = 3.0
    res = mn.mean_motion(windows, weights=w, space="open", samples=WINDOW - 1, method=method)
    assert res.motion.n_frames == WINDOW
    got, want = world_positions(res.motion), world_positions(windows[member])
    assert np.abs(got - want).max() < 1e-6


@settings(deadline=None, max_examples=10)
@given(order=st.permutations(range(len(STARTS))),
       weights=st.lists(st.floats(0.2, 5.0), min_size=len(STARTS), max_size=len(STARTS)),
       scale=st.floats(0.1, 10.0))
def test_mean_ignores_the_order_and_scale_of_the_weights(windows, order, weights, scale):
    """Permuting inputs and weights together, or scaling all weights, gives the same mean
    (the first input's grid and frame time are the same here)."""
    a = mn.mean_motion(windows, weights=weights, space="open", samples=WINDOW - 1)
    b = mn.mean_motion([windows[i] for i in order],
                       weights=[scale * weights[i] for i in order],
                       space="open", samples=WINDOW - 1)
    assert np.abs(world_positions(a.motion) - world_positions(b.motion)).max() < 1e-6
    np.testing.assert_allclose(sorted(a.report.distances), sorted(b.report.distances),
                               atol=1e-9)


@pytest.mark.parametrize("space", ["open", "closed"])
def test_equal_inputs_give_the_input(windows, space):
    x = windows[0] if space == "open" else _load("16_15.amc")
    res = mn.mean_motion([x, x, x], weights=[1, 2, 3], space=space, fit_feet=False)
    clip = mn.clips_for([x], space)[0][0]
    want = clip.motion.with_frames(clip.motion.frames[:clip.n_frames])
    assert res.motion.n_frames == want.n_frames
    assert np.abs(world_positions(res.motion) - world_positions(want)).max() < 1e-6
    assert max(res.report.distances) < 1e-6


def test_shape_mean_with_one_weight_is_that_loop(trio):
    walk, run, _ = trio
    res = mn.mean_motion([walk, run], weights=[1, 0], space="shape")
    clip = mn.clips_for([walk], "shape")[0][0]
    want = clip.motion.with_frames(clip.motion.frames[:clip.n_frames])
    assert res.motion.n_frames == want.n_frames
    assert np.abs(world_positions(res.motion) - world_positions(want)).max() < 1e-6


def test_linear_mean_of_open_takes_is_the_weighted_average(windows):
    res = mn.mean_motion(windows[:2], weights=[1, 3], space="open", samples=WINDOW - 1,
                         method="linear", fit_feet=False)
    assert res.report.method == "linear"
    cols = windows[0].skeleton.columns("joint_rotation")
    want = 0.25 * windows[0].angles(cols) + 0.75 * windows[1].angles(cols)
    np.testing.assert_allclose(res.motion.angles(cols), want, atol=1e-9)


def _smooth_jerk(motion):
    return bq.quality(motion)["jerk_smooth"]


@needs_shared
def test_walk_mean_jerk_within_its_inputs():
    """Closed mean of three subject-16 walks: the split lowers its low-passed jerk, which
    stays within 1.1x the worse input's (without the split it does not)."""
    motions = [_load(f"{n}.amc", SUBJECT16) for n in ("16_15", "16_16", "16_21")]
    split = mn.mean_motion(motions, space="closed")
    raw = mn.mean_motion(motions, space="closed",
                         options=replace(mn.MEAN_OPTIONS, detail_smoothing_s=0.0))
    clips, _ = mn.clips_for(motions, "closed")
    worst = max(_smooth_jerk(c.motion.with_frames(c.motion.frames[:c.n_frames]))
                for c in clips)
    assert _smooth_jerk(split.motion) < _smooth_jerk(raw.motion)
    assert _smooth_jerk(split.motion) <= 1.1 * worst


def test_shape_mean_of_walk_and_run_within_its_inputs(trio):
    """On the shipped samples: the motion-space mean of the walk and the run skates and jerks
    (low-passed and dimensionless) no more than 1.1x the worse input (session 2's mean, on raw
    curves and unsmoothed warps: 1.9x on smooth jerk, 0.93x on skating, bench/mean.py)."""
    walk, run, _ = trio
    res = mn.mean_motion([walk, run], space="shape")
    clips, _ = mn.clips_for([walk, run], "shape")
    inputs = [bq.quality(c.motion.with_frames(c.motion.frames[:c.n_frames])) for c in clips]
    got = bq.quality(res.motion)
    for key in ("foot_skating", "jerk_smooth", "jerk_dimless"):
        assert got[key] <= 1.1 * max(q[key] for q in inputs), key
