"""Rotations are rotations: outputs do not depend on how a file writes its Euler triples.

Every file is re-expressed at random (hypothesis: which frames get the other triple
(a + 180, 180 - b, c + 180), which channels +- 360 degrees); loopify, blend, mean and the
distance curves must give the same bodies (forward kinematics) to 1e-9 of the height."""

from __future__ import annotations

import functools
import itertools

import numpy as np
import pytest
from conftest import SHARED, needs_shared, sample, sample_bvh
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from mocapgeo.body.kinematics import skeleton_height, world_positions
from mocapgeo.body.rotations import continuous_euler, reexpress

#: world positions must agree to this fraction of the body height
TOL = 1e-9
#: every BVH of the shared data and a few subject-16 takes, by path relative to SHARED
SHARED_FILES = sorted(str(p.relative_to(SHARED)) for p in (SHARED / "bvh").rglob("*.bvh")) + [
    "cmu/subject16/16_11.amc", "cmu/subject16/16_38.amc", "cmu/subject16/16_01.amc"]
#: files loopify is run on (long enough to loop, and moving)
LOOPED = ["bvh/bvh-python/test_mocapbank.bvh", "bvh/pymo/AV_8Walk_Meredith_HVHA_Rep1.bvh",
          "bvh/cmu-imusim-motionbuilder/16_15.bvh", "bvh/fairmotion-synthetic/sinusoidal.bvh",
          "bvh/bvh-python/test_freebvh.bvh", "cmu/subject16/16_38.amc"]
SLOW = settings(max_examples=2, deadline=None, suppress_health_check=[HealthCheck.too_slow])


@functools.cache
def shared(path: str):
    from mocapgeo.io import load

    return load(str(SHARED / path))


def random_rewrite(motion, seed: int, share: float):
    """``motion`` with a share of its (frame, joint) triples flipped, channels +- 360."""
    rng = np.random.default_rng(seed)
    sk = motion.skeleton
    flips = rng.random((motion.n_frames, len(sk.joints))) < share
    turns = rng.integers(-1, 2, (motion.n_frames, sk.n_channels))
    return reexpress(motion, flips, turns)


def body_gap(a, b) -> float:
    """Largest distance of two motions' joints and end sites, in body heights."""
    assert a.n_frames == b.n_frames
    return float(np.max(np.abs(world_positions(a) - world_positions(b)))
                 / skeleton_height(a.skeleton))


rewrites = st.tuples(st.integers(0, 2 ** 31), st.sampled_from([0.05, 0.5, 1.0]))


@needs_shared
@pytest.mark.parametrize("path", SHARED_FILES)
@settings(max_examples=2, deadline=None)
@given(rewrite=rewrites)
def test_rewrites_keep_the_bodies_and_the_chart(path, rewrite):
    m = shared(path)
    r = random_rewrite(m, *rewrite)
    assert body_gap(m, r) < TOL
    cm, cr = continuous_euler(m), continuous_euler(r)
    assert body_gap(m, cm) < TOL
    assert np.max(np.abs(cm.frames - cr.frames)) < 1e-7       # degrees: one chart
    rot = m.skeleton.rotation_columns()
    if len(cm.frames) > 1:                                     # no whole turns left in time
        assert np.max(np.abs(np.diff(cm.frames[:, rot], axis=0))) < 180.0


def test_continuous_file_keeps_its_values():
    """A continuous file (CMU AMC) is its own chart, up to whole turns per channel."""
    m = sample("16_35")
    d = continuous_euler(m).frames - m.frames
    turns = d / 360.0
    assert np.allclose(turns, np.round(turns), atol=1e-9)
    assert np.all(np.ptp(turns, axis=0) < 1e-9)


@needs_shared
@pytest.mark.parametrize("path", LOOPED)
@SLOW
@given(rewrite=rewrites)
def test_loopify_ignores_the_triples(path, rewrite):
    from mocapgeo.loop.loopify import loopify

    m = shared(path)
    a, b = loopify(m), loopify(random_rewrite(m, *rewrite))
    assert (a.window.start, a.window.end) == (b.window.start, b.window.end)
    assert body_gap(a.motion, b.motion) < TOL


@SLOW
@given(rewrite=rewrites)
def test_loopify_ignores_the_triples_of_samples(rewrite):
    from mocapgeo.loop.loopify import loopify

    for m in (sample("16_35"), sample_bvh("16_15")):
        a, b = loopify(m), loopify(random_rewrite(m, *rewrite))
        assert body_gap(a.motion, b.motion) < TOL


@SLOW
@given(ra=rewrites, rb=rewrites)
def test_blend_and_mean_ignore_the_triples(ra, rb):
    from mocapgeo.blending.blend import blend
    from mocapgeo.blending.mean import mean_motion

    a, b = sample("16_15"), sample("16_35")
    a2, b2 = random_rewrite(a, *ra), random_rewrite(b, *rb)
    one, two = blend(a, b, [0.0, 0.5], space="open"), blend(a2, b2, [0.0, 0.5], space="open")
    for x, y in zip(one.motions, two.motions):
        assert body_gap(x, y) < TOL
    assert body_gap(mean_motion([a, b]).motion, mean_motion([a2, b2]).motion) < TOL


@settings(max_examples=5, deadline=None)
@given(rewrite=rewrites)
def test_distances_ignore_the_triples(rewrite):
    from mocapgeo.library import dataset, motion_curves, pairs
    from mocapgeo.library import distance as dist

    a, b = sample("16_15"), sample("16_35")
    a2 = random_rewrite(a, *rewrite)
    # the low-pass follows the motion's own time scale, which the triples must not move
    assert abs(motion_curves.time_scale(a) - motion_curves.time_scale(a2)) < 1e-9
    for metric, features, samples in itertools.product(
            ("l2", "shape"), motion_curves.FEATURES, (24, motion_curves.DEFAULT_SAMPLES)):
        opts = dist.options(metric, samples, features=features)
        ca, cb = (motion_curves.motion_curve(x, opts.curve) for x in (a, b))
        c2 = motion_curves.motion_curve(a2, opts.curve)
        assert np.max(np.abs(ca - c2)) < 1e-9
        if metric == "shape":
            prepared = dataset.metric_data(np.stack([ca, cb, c2]), metric,
                                           opts.curve.route_weight)
            d, _ = pairs.pair_block(prepared, np.array([[0, 1], [2, 1]]), metric)
            assert abs(d[0] - d[1]) < 1e-9


@needs_shared
def test_gimbal_joints_loop_by_their_rotations():
    """MotionBuilder's 16_15.bvh bends its feet through gimbal lock (middle angle -90): the
    chart curves them by rotation vectors, the loop keeps the pose within 0.03 of the height
    of the window it came from, and decoding the window gives it back."""
    from mocapgeo.body.rotations import RotationChart
    from mocapgeo.loop.loopify import loopify

    m = continuous_euler(shared("bvh/cmu-imusim-motionbuilder/16_15.bvh"))
    cols = m.skeleton.rotation_columns()
    chart = RotationChart(m, cols)
    names = {m.skeleton.joints[m.skeleton.channels[cols[p[0]]].joint].name
             for p, _, _ in chart.joints}
    assert {"lfoot", "rfoot"} <= names
    ang = m.angles(cols)
    assert np.max(np.abs(chart.decode(chart.encode(ang), ang) - ang)) < 1e-9
    r = loopify(m)
    assert r.report.change["pose_max_heights"] < 0.03
