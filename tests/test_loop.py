"""loopify library: window search, seam ramp, root motion, closure and seam quality.

Synthetic gaits (exact period, known travel and turn) test the parts; the samples and the
shared walks, runs and other tools' BVH files test the acceptance numbers.
"""

from __future__ import annotations

import numpy as np
import pytest
from conftest import SAMPLES, SHARED, SUBJECT16, needs_shared
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from mocapgeo.body.kinematics import local_rotations, world_positions
from mocapgeo.body.model import Channel, Joint, Motion, Skeleton
from mocapgeo.errors import MocapError
from mocapgeo.io import load
from mocapgeo.loop import rootmotion, seam
from mocapgeo.loop.loopify import LoopOptions, in_place_motions, loopify, seam_ramp
from mocapgeo.loop.window import (
    Window,
    WindowOptions,
    cycle_period,
    find_window,
    lag_differences,
    pose_features,
)
from mocapgeo.manifold.closed import residual

# acceptance numbers of loopify
POSE_GAP = 1e-6          # rad, every angle
JERK_RATIO = 1.25        # seam velocity change / median inside
RMS_CHANGE = 2.0         # degrees
MAX_CHANGE = 10.0        # degrees
ROOT_SEAM = 1.4          # the root's world acceleration at the seam / the capture's there
POSE_CHANGE = 0.03       # skeleton heights, any joint, the loop against its window (in place)
#: takes none of whose windows closes within the window search's world-gap limit (the nearest
#: is this far apart, in heights): their pose change is only held to about half of that
NO_CLOSE_WINDOW = {"16_55": 0.085}

# -- a synthetic walker ---------------------------------------------------------------------


def _skeleton() -> Skeleton:
    """A BVH-style biped: root (6 channels, ZXY), two legs (hip ZXY, knee X), spine, arms."""
    joints, channels = [], []

    def add(name, parent, offset, axes, end=None, position=False):
        cols = []
        if position:
            for a in "xyz":
                cols.append(len(channels))
                channels.append(Channel(len(joints), "position", a))
        for a in axes:
            cols.append(len(channels))
            channels.append(Channel(len(joints), "rotation", a.lower()))
        joints.append(Joint(name, parent, offset, cols, axes, end_site=end))
        return len(joints) - 1

    root = add("hips", -1, (0, 0, 0), "ZXY", position=True)
    for side, s in (("l", 1), ("r", -1)):
        hip = add(f"{side}hip", root, (s * 1.0, -0.5, 0), "ZXY")
        add(f"{side}knee", hip, (0, -4.0, 0), "X", end=(0, -4.0, 0))
    spine = add("spine", root, (0, 1.0, 0), "ZXY")
    add("head", spine, (0, 3.0, 0), "X", end=(0, 1.0, 0))
    for side, s in (("l", 1), ("r", -1)):
        sh = add(f"{side}arm", spine, (s * 1.5, 2.5, 0), "ZXY")
        add(f"{side}elbow", sh, (0, -3.0, 0), "X", end=(0, -3.0, 0))
    return Skeleton(joints, channels, "deg", "bvh")


def walker(seconds=5.0, fps=60.0, period=1.0, speed=10.0, turn_per_s=0.0, ramp=0.8,
           noise=0.15, seed=0) -> Motion:
    """A walk with a standing start and stop (``ramp`` seconds each), noise in degrees."""
    sk = _skeleton()
    t = np.arange(round(seconds * fps) + 1) / fps
    a = np.clip(np.minimum(t, t[-1] - t) / ramp, 0.0, 1.0) if ramp > 0 else np.ones_like(t)
    a = a * a * (3 - 2 * a)
    phi = 2 * np.pi * np.cumsum(a) / fps / period
    rng = np.random.default_rng(seed)
    f = np.zeros((len(t), sk.n_channels))

    def put(joint, axis, values):
        j = sk.index(joint)
        col = next(c for c in sk.joints[j].channels
                   if sk.channels[c].axis == axis and sk.channels[c].kind == "rotation")
        f[:, col] = values + noise * rng.standard_normal(len(t))

    for side, s in (("l", 1), ("r", -1)):
        put(f"{side}hip", "x", -25 * a * np.sin(phi) * s)
        put(f"{side}knee", "x", 30 * a * (1 + np.sin(phi * s + 1.0)))
        put(f"{side}arm", "x", 20 * a * np.sin(phi) * s)
        put(f"{side}elbow", "x", -15 - 10 * a * (1 + np.sin(phi * s)))
    put("spine", "y", 6 * a * np.sin(phi))
    put("head", "x", 3 * a * np.sin(2 * phi))
    yaw = np.deg2rad(turn_per_s) * np.cumsum(a) / fps
    put("hips", "y", np.rad2deg(yaw))
    put("hips", "z", 2 * a * np.sin(phi))
    v = speed * a
    step = np.stack([np.sin(yaw), np.cos(yaw)], axis=1) * (v / fps)[:, None]
    track = np.vstack([[0.0, 0.0], np.cumsum(step[:-1], axis=0)])
    f[:, 0], f[:, 2] = track[:, 0], track[:, 1]
    f[:, 1] = 8.5 + 0.3 * a * np.cos(2 * phi)
    return Motion(sk, f, 1.0 / fps, "walker")


# -- window search --------------------------------------------------------------------------


@settings(deadline=None, max_examples=25)
@given(st.integers(5, 40), st.integers(1, 4), st.integers(0, 10_000))
def test_lag_differences_match_the_direct_sum(frames, dims, seed):
    x = np.random.default_rng(seed).standard_normal((frames, dims))
    d = lag_differences(x, frames - 1)
    direct = [np.mean(np.sum((x[p:] - x[:len(x) - p]) ** 2, axis=1)) for p in range(frames)]
    np.testing.assert_allclose(d, direct, rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize("period", [0.8, 1.1])
def test_cycle_period_of_a_synthetic_walk(period):
    m = walker(seconds=6.0, period=period, ramp=0.0)
    p = cycle_period(pose_features(m).x, m.fps)
    assert p is not None and abs(p / m.fps - period) < 1.5 / m.fps


def test_no_period_in_a_non_periodic_motion():
    m = walker(seconds=3.0, period=50.0, ramp=0.0)  # one slow sweep: nothing repeats
    assert cycle_period(pose_features(m).x, m.fps) is None


def test_window_is_a_whole_cycle_inside_the_steady_part():
    m = walker(seconds=6.0, period=1.0, ramp=1.0)
    w = find_window(m)
    assert w.cycles == 1 and abs(w.n_frames - 60) <= 2
    assert w.start >= 60 and w.end <= m.n_frames - 60  # not in the standing start or stop
    w2 = find_window(m, cycles=2)
    assert w2.cycles == 2 and abs(w2.n_frames - 120) <= 3


def test_window_refuses_a_take_too_short():
    m = walker(seconds=0.3)
    with pytest.raises(MocapError, match="too short"):
        find_window(m)


# -- seam ramp ------------------------------------------------------------------------------


def _groups(n, cut):
    """Columns split at ``cut``: [0..cut) together, each later column alone."""
    return [np.arange(cut)] + [np.array([c]) for c in range(cut, n)] if cut else None


@settings(deadline=None, max_examples=40)
@given(st.integers(8, 80), st.integers(1, 6), st.integers(0, 6), st.integers(0, 10_000))
def test_seam_ramp_removes_the_jump_locally(m, n, cut, seed):
    """Each group's jump shrinks to J sin(pi / 4L) of its own ramp, only the frames within
    L of the seam move, and the correction is odd about the seam."""
    rng = np.random.default_rng(seed)
    cut = min(cut, n)
    scales = 10.0 ** rng.uniform(-3, 0, n)          # channels that move a lot and very little
    q = np.cumsum(rng.standard_normal((m, n)) * 0.1 * scales, axis=0) + rng.standard_normal(n)
    q0 = q.copy()
    groups = _groups(n, cut)
    out, half = seam_ramp(q, groups)
    assert np.array_equal(q, q0)  # input untouched
    for g, cols in enumerate(groups or [np.arange(n)]):
        assert 1 <= half[g] <= m // 2
        jump = np.linalg.norm(q[0, cols] - q[-1, cols])
        new_jump = np.linalg.norm(out[0, cols] - out[-1, cols])
        assert new_jump <= jump * np.sin(np.pi / (4 * half[g])) + 1e-12
        moved = np.nonzero(np.any(out[:, cols] != q[:, cols], axis=1))[0]
        assert np.all((moved < half[g]) | (moved >= m - half[g]))
    np.testing.assert_allclose((out - q).sum(axis=0), 0.0, atol=1e-12)


@settings(deadline=None, max_examples=40)
@given(st.integers(16, 200), st.floats(0.1, 1.0), st.integers(0, 10_000))
def test_seam_ramp_is_as_gentle_as_each_group(m, slope, seed):
    """Unless capped by the window, a group's ramp adds at most ``ramp_slope`` times its own
    median frame-to-frame change to any step, however small that group's motion is next to
    the others'; alone, the small channels would get the big ones' steep ramp."""
    rng = np.random.default_rng(seed)
    q = np.cumsum(rng.standard_normal((m, 4)) * [1.0, 1.0, 1e-2, 1e-3], axis=0)
    q[-1] += 0.5                                    # the same jump on every channel
    options = LoopOptions(ramp_slope=slope)
    groups = _groups(4, 2)
    out, half = seam_ramp(q, groups, options=options)
    cap = min(max(1, int(m * options.max_ramp_fraction)), m // 2)
    for g, cols in enumerate(groups):
        med = np.median(np.linalg.norm(np.diff(q[:, cols], axis=0), axis=1))
        added = np.linalg.norm(np.diff(out[:, cols] - q[:, cols], axis=0), axis=1).max()
        if half[g] < cap:
            assert added <= slope * med * (1 + 1e-9)
    _, together = seam_ramp(q, options=options)
    assert np.all(half[1:] >= together[0])


@settings(deadline=None, max_examples=40)
@given(st.integers(8, 80), st.integers(1, 12), st.floats(0.1, 2.0), st.integers(0, 10_000))
def test_seam_ramp_follows_its_options(m, min_ramp, slope, seed):
    """The ramp's half-width is at least ``min_ramp`` (as far as the window allows) and a
    smaller ``ramp_slope`` never makes it narrower; the default options are the defaults."""
    rng = np.random.default_rng(seed)
    q = np.cumsum(rng.standard_normal((m, 3)) * 0.1, axis=0) + rng.standard_normal(3)
    _, half = seam_ramp(q, options=LoopOptions(min_ramp=min_ramp, ramp_slope=slope))
    cap = min(max(1, int(m * LoopOptions().max_ramp_fraction)), m // 2)
    assert half[0] == cap or half[0] >= min_ramp
    _, flatter = seam_ramp(q, options=LoopOptions(min_ramp=min_ramp, ramp_slope=slope / 2))
    assert flatter[0] >= half[0]
    assert np.array_equal(seam_ramp(q)[1], seam_ramp(q, options=LoopOptions())[1])


# -- root motion ----------------------------------------------------------------------------


@pytest.mark.parametrize("turn", [0.0, 40.0])
def test_root_split_and_join_reproduce_the_window(turn):
    m = walker(seconds=4.0, turn_per_s=turn, ramp=0.0, noise=0.0)
    win = m.with_frames(m.frames[30:91])
    sp = rootmotion.split_root(win)
    assert abs(np.rad2deg(sp.turn) - turn) < 1.0
    np.testing.assert_allclose(sp.periodic[[0, -1]], 0.0, atol=1e-9)
    h, ang = rootmotion.join_root(sp, m.skeleton, sp.periodic, sp.angles)
    lay = sp.layout
    np.testing.assert_allclose(h, win.frames[:, [lay.position[0], lay.position[2]]], atol=1e-9)
    rot = win.skeleton.joints[0]
    back = Rotation.from_euler(rot.euler, ang)
    orig = local_rotations(win, 0)
    assert np.max((back.inv() * orig).magnitude()) < 1e-9
    if turn:
        assert np.linalg.norm(sp.displacement) > 0


# -- loopify on synthetic data --------------------------------------------------------------


def _played_seam(motion: Motion, result=None):
    """Joint-angle seam of a written loop played over and over, read from its frames.

    The root's rotation is left out: with a turning loop it carries the per-cycle turn, which
    an engine chains like the travel (the report's own measure covers it, turned back).  So
    are the joints the loop curved by rotation vectors (near gimbal lock, where Euler angles
    are no measure of smoothness): the world-space checks judge them.
    """
    cols = motion.skeleton.columns("joint_rotation")
    if result is not None and result.layout.chart:
        charted = {int(result.columns[p]) for pos, _, _ in result.layout.chart.joints
                   for p in pos}
        cols = np.array([c for c in cols if int(c) not in charted], dtype=np.intp)
    ang = motion.angles(cols)
    return seam.angle_seam(ang, ang[0], motion.frame_time)


def check_loop(original: Motion, result):
    """The acceptance checks on a LoopResult."""
    r = result.report
    out = result.motion
    m = result.window.n_frames
    assert out.n_frames == m
    # pose gap at the seam of the closed curve, every angle (eq. 10)
    gap = np.abs(result.after[m] - result.after[0])
    assert gap.max() <= POSE_GAP
    # the file holds the closed curve (the angles written back are the curve's)
    np.testing.assert_allclose(out.angles(result.columns)[:, ~_root_mask(out, result)],
                               result.after[:m][:, ~_root_mask(out, result)], atol=1e-9)
    # velocity change across the seam as played, against the median inside
    played = _played_seam(out, result)
    assert played.jerk_ratio <= JERK_RATIO, played
    assert r.after["jerk_ratio"] <= JERK_RATIO
    # world gap at the seam below the median frame-to-frame movement (in place)
    _, ip_after = in_place_motions(original, result)
    w = world_positions(ip_after)
    ws = seam.world_seam(w[:m], w[m])
    assert np.all(ws.gap < ws.median_step + 1e-12)
    # and the step where the loop wraps is an ordinary frame's step (1.25: as for the velocity)
    assert r.after["world_step_ratio"] <= JERK_RATIO
    # angle changes
    assert r.change["rms_deg"] <= RMS_CHANGE
    assert r.change["max_deg"] <= MAX_CHANGE
    if r.root["written_with_drift"]:
        _check_root_travel(original, result)
    # the closure moves the body by about half the window's world gap, never much more
    assert r.change["pose_max_heights"] <= max(POSE_CHANGE, 0.75 * r.before["world_gap_max_heights"])
    return played


def check_pose_kept(result, name: str) -> None:
    """A take with a window that closes within the search's world-gap limit gets such a
    window, and its loop keeps the pose within POSE_CHANGE of the window."""
    r = result.report
    if name in NO_CLOSE_WINDOW:
        assert r.before["world_gap_max_heights"] <= 1.25 * NO_CLOSE_WINDOW[name]
        return
    assert r.before["world_gap_max_heights"] <= WindowOptions().max_world_gap + 1e-9
    assert r.change["pose_max_heights"] <= POSE_CHANGE


def _check_root_travel(original: Motion, result):
    """The written root travels on: the next cycle's frame 0 (frame 0 + displacement) is one
    ordinary step after the last frame, and the root rotation is the original's (the root
    carries the drift here: compare with the original, not the turned-back curve)."""
    out = result.motion
    lay = rootmotion.root_layout(out.skeleton)
    if not lay.travels:
        return
    h = out.frames[:, [lay.position[0], lay.position[2]]]
    disp = np.asarray(result.report.root["displacement"])
    steps = np.linalg.norm(np.diff(h, axis=0), axis=1)
    wrap = np.linalg.norm(h[0] + disp - h[-1])
    assert wrap <= 2.0 * np.median(steps) + 1e-3 * np.linalg.norm(disp)
    win = original.with_frames(original.frames[result.window.start:result.window.end])
    diff = (local_rotations(win, 0).inv() * local_rotations(out, 0)).magnitude()
    assert np.rad2deg(diff.max()) < MAX_CHANGE


def _root_mask(motion, result):
    return np.isin(result.columns, motion.skeleton.columns("root_rotation"))


def test_loopify_synthetic_walk_is_closed_smooth_and_travels():
    m = walker(seconds=6.0, speed=10.0)
    frames0 = m.frames.copy()
    res = loopify(m)
    assert np.array_equal(m.frames, frames0)
    check_loop(m, res)
    r = res.report
    # travel: 10 units/s over the window's whole 1 s cycles, along +z
    dx, dz = r.root["displacement"]
    assert abs(dz - 10.0 * res.window.cycles) < 0.3 and abs(dx) < 0.3
    out = res.motion
    lay = rootmotion.root_layout(out.skeleton)
    z = out.frames[:, lay.position[2]]
    assert np.all(np.diff(z) > 0)  # keeps moving forward inside the loop
    # chaining: frame 0 of the next cycle = frame 0 + displacement, one normal step ahead
    step = z[0] + dz - z[-1]
    assert 0 < step < 2 * np.median(np.diff(z))


def test_loopify_in_place_and_turning_loop():
    m = walker(seconds=6.0, turn_per_s=30.0)
    res = loopify(m, in_place=True)
    check_loop(m, res)
    r = res.report
    assert abs(r.root["turn_deg"] / r.window["seconds"] - 30.0) < 2.0  # per second
    out = res.motion
    lay = rootmotion.root_layout(out.skeleton)
    h = out.frames[:, [lay.position[0], lay.position[2]]]
    # in place: the horizontal track is periodic (no travel), the heading does not drift
    assert np.linalg.norm(h[-1] - h[0]) < 2 * np.median(np.linalg.norm(np.diff(h, axis=0),
                                                                      axis=1)) + 1e-9
    yaw = np.rad2deg(np.unwrap(local_rotations(out, 0).as_euler("YXZ")[:, 0]))
    assert np.ptp(yaw) < 10.0


def test_closure_alone_leaves_the_velocity_jump_c1_removes_it():
    m = walker(seconds=6.0, noise=0.05)
    c0 = loopify(m, smooth_seam=False)
    c1 = loopify(m)
    assert c0.report.after["pose_gap_max_deg"] < 1e-6
    assert c1.report.after["jerk_ratio"] <= c0.report.after["jerk_ratio"]
    assert c1.report.after["jerk_ratio"] <= JERK_RATIO


def test_user_window_and_errors():
    m = walker(seconds=4.0)
    res = loopify(m, start=70, end=130)
    assert res.window == Window(70, 130, None, None, res.window.cost, "user")
    assert res.motion.n_frames == 60
    with pytest.raises(MocapError, match="does not fit"):
        loopify(m, start=10, end=m.n_frames)
    with pytest.raises(MocapError, match="too short"):
        loopify(m, start=10, end=12)
    still = m.with_frames(np.repeat(m.frames[:1], m.n_frames, axis=0))
    with pytest.raises(MocapError, match="does not move"):
        loopify(still, start=0, end=50)


@settings(deadline=None, max_examples=15)
@given(period=st.floats(0.7, 1.3), speed=st.floats(0.0, 20.0), turn=st.floats(-40.0, 40.0),
       noise=st.floats(0.0, 0.4), seed=st.integers(0, 1000))
def test_loopify_any_walker_meets_the_issue_numbers(period, speed, turn, noise, seed):
    m = walker(seconds=4.5, period=period, speed=speed, turn_per_s=turn, noise=noise,
               ramp=0.5, seed=seed)
    check_loop(m, loopify(m))


def test_projection_residual_is_tiny():
    m = walker(seconds=5.0)
    res = loopify(m)
    from mocapgeo.manifold.curves import srv

    q = srv(res.curve_after[:-1], closed=True)
    assert np.linalg.norm(residual(q)) < 1e-9


# -- real takes -----------------------------------------------------------------------------


@pytest.mark.parametrize("name", ["16_15", "16_35"])
def test_samples_loop_within_the_issue_numbers(name):
    m = load(str(SAMPLES / f"{name}.amc"))
    res = loopify(m)
    check_loop(m, res)
    check_root_seam(m, res)
    check_pose_kept(res, name)
    assert res.report.root["distance"] > 0
    assert res.report.before["jerk_ratio"] > res.report.after["jerk_ratio"]


def check_root_seam(motion: Motion, res) -> None:
    """The root, which carries every joint, is no rougher where the loop wraps than inside
    it, or than the capture itself is at those frames: its world acceleration (in place) at
    the seam is at most ROOT_SEAM times the larger of its median inside the loop and the
    capture's own at the window's last frame."""
    from mocapgeo.body.rotations import continuous_euler

    before, after = in_place_motions(continuous_euler(motion), res)
    ratio = seam.capture_accel_ratio(world_positions(after)[:-1, 0],
                                     world_positions(before)[:, 0])
    assert ratio <= ROOT_SEAM, ratio


SUBJECT16_TAKES = ["16_15", "16_16", "16_21", "16_35", "16_36", "16_45", "16_55"]
OTHER_TOOLS = ["cmu-imusim-motionbuilder/16_15.bvh", "pymo/AV_8Walk_Meredith_HVHA_Rep1.bvh",
               "mixamo/Joe_Walk-In-Circle.bvh"]


@needs_shared
@pytest.mark.parametrize("name", SUBJECT16_TAKES)
def test_subject16_walks_and_runs(name):
    m = load(str(SUBJECT16 / f"{name}.amc"))
    res = loopify(m)
    check_loop(m, res)
    check_root_seam(m, res)
    check_pose_kept(res, name)
    disp = res.report.root["displacement"]
    assert np.hypot(*disp) > 10.0  # a walk or run moves on by a stride per cycle


@needs_shared
@pytest.mark.parametrize("rel", OTHER_TOOLS)
def test_other_subjects_and_tools(rel):
    m = load(str(SHARED / "bvh" / rel))
    res = loopify(m)
    check_loop(m, res)
    check_root_seam(m, res)
    check_pose_kept(res, rel)
