"""Blends and means of motions: exact ends, geodesic distances, loops, root motion, quality."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import SAMPLES, SUBJECT16, needs_shared
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from mocapgeo.blending import blend as bl
from mocapgeo.blending import mean as mn
from mocapgeo.blending import quality, rootblend
from mocapgeo.body.kinematics import local_rotations, world_positions
from mocapgeo.body.model import Channel, Joint, Motion, Skeleton
from mocapgeo.errors import MocapError
from mocapgeo.manifold import closed as closed_curves
from mocapgeo.manifold import curves, sphere


def _load(name, folder=SAMPLES):
    from mocapgeo import io

    return io.load(str(folder / name))


@pytest.fixture(scope="module")
def walk():
    return _load("16_15.amc")


@pytest.fixture(scope="module")
def run():
    return _load("16_35.amc")


@pytest.fixture(scope="module")
def shape_clips(walk, run):
    return bl.cut_clips(walk, run, "shape")


def _chain(euler="xyz", unit="deg") -> Skeleton:
    """Root (3 positions + 3 rotations), a hip and a knee with a foot end site."""
    chans = [Channel(0, "position", a) for a in "xyz"] + [Channel(0, "rotation", a)
                                                         for a in euler.lower()]
    chans += [Channel(1, "rotation", a) for a in euler.lower()] + [Channel(2, "rotation", "x")]
    joints = [Joint("root", -1, [0, 0, 0], range(6), euler),
              Joint("hip", 0, [0, -5, 0], range(6, 9), euler),
              Joint("knee", 1, [0, -5, 0], (9,), euler[0], end_site=np.array([0, -5, 1.0]))]
    return Skeleton(joints, chans, unit, "bvh")


def _synthetic(skel: Skeleton, frames: int, speed: float, turn: float, phase: float,
               ft: float = 1 / 60) -> Motion:
    t = np.arange(frames) * ft
    f = np.zeros((frames, skel.n_channels))
    heading = turn * t
    f[:, 0] = speed * np.cumsum(np.sin(heading)) * ft
    f[:, 2] = speed * np.cumsum(np.cos(heading)) * ft
    f[:, 1] = 10 + 0.3 * np.sin(4 * np.pi * t + phase)
    f[:, 3:6] = np.column_stack([5 * np.sin(2 * np.pi * t), np.rad2deg(heading),
                                 3 * np.cos(2 * np.pi * t)])
    f[:, 6] = 30 * np.sin(2 * np.pi * t + phase)
    f[:, 9] = 20 + 15 * np.sin(2 * np.pi * t + phase + 1)
    return Motion(skel, f, ft, source="synthetic.bvh")


# -- root motion -------------------------------------------------------------------------------

@settings(deadline=None, max_examples=25)
@given(speed=st.floats(0, 50), turn=st.floats(-2, 2), phase=st.floats(0, 6.3),
       frames=st.integers(5, 80), euler=st.sampled_from(["xyz", "ZXY", "zyx", "YXZ"]))
def test_root_split_and_rebuild_round_trip(speed, turn, phase, frames, euler):
    m = _synthetic(_chain(euler), frames, speed, turn, phase)
    tr = rootblend.root_track(m)
    planar = rootblend.integrate_path(tr.start, tr.frame, tr.path)
    _, pos_cols = rootblend.root_columns(m)
    assert np.allclose(planar, m.frames[:, pos_cols][:, [0, 2]], atol=1e-9)
    angles, pos = rootblend.root_values(m, tr.psi, tr.tilt, planar, tr.height)
    frames = np.array(m.frames)
    rot_cols, _ = rootblend.root_columns(m)
    frames[:, rot_cols] = angles
    frames[:, pos_cols] = pos
    back = m.with_frames(frames)
    r0, r1 = local_rotations(m, 0), local_rotations(back, 0)
    assert np.allclose((r0.inv() * r1).magnitude(), 0, atol=1e-9)
    assert np.allclose(world_positions(back), world_positions(m), atol=1e-8)


def test_heading_is_the_twist_about_up():
    m = _synthetic(_chain("xyz"), 30, 10, 1.0, 0.0)
    tr = rootblend.root_track(m)
    # the tilt holds no rotation about y: its twist is zero
    c = Rotation.from_euler("xyz", tr.tilt)
    q = c.as_quat()
    assert np.allclose(np.arctan2(q[:, 1], q[:, 3]), 0, atol=1e-9)


def _yawing_walker(yaw_deg: float, phase: float, frames: int = 240) -> Motion:
    """The chain walking straight along +z at a constant speed, its pelvis yawing by
    ``yaw_deg`` once per second (a gait cycle), the legs swinging."""
    m = _synthetic(_chain("xyz"), frames, 30.0, 0.0, phase)
    f = np.array(m.frames)
    t = np.arange(frames) * m.frame_time
    f[:, 0] = 0.0
    f[:, 2] = 30.0 * t
    f[:, 4] = yaw_deg * np.sin(2 * np.pi * t + phase)
    return m.with_frames(f)


def test_blended_root_of_straight_walks_goes_straight_at_their_speed():
    # two takes walking straight at one speed, their pelvis yaw in opposite phase: the
    # blend's root walks straight at that speed.  Measured in the pelvis frame (as before
    # issue 5) the two paths wiggle with the yaw, and mixed and integrated with the mixed
    # yaw they do not cancel: the forward speed rippled by 1 - cos(30 deg) = 13 %
    a, b = _yawing_walker(30.0, 0.0), _yawing_walker(30.0, np.pi)
    for s in (0.25, 0.5):
        mo = bl.blend(a, b, [s], space="open", fit_feet=False).motions[0]
        _, pos_cols = rootblend.root_columns(mo)
        xz = mo.frames[:, pos_cols][:, [0, 2]]
        speed = np.diff(xz[:, 1]) / mo.frame_time
        inner = slice(60, -60)    # the travel heading's low-pass is mirrored at the ends
        assert np.abs(speed[inner] / 30.0 - 1.0).max() < 1e-3, s
        assert np.abs(xz[inner, 0]).max() < 0.01


def test_travel_heading_keeps_turns_and_drops_the_gait_yaw():
    ft = 1 / 120
    sigma = rootblend.HEADING_SMOOTHING_S / ft
    t = np.arange(481) * ft                      # 4 s, 4 gait cycles
    yaw = np.deg2rad(10) * np.sin(2 * np.pi * t)
    frame = rootblend.travel_heading(0.4 * t + yaw, sigma, closed=False)
    assert np.abs(frame - 0.4 * t).max() < 2e-3     # 0.7 % of the yaw is left
    # a cycle: the turn per cycle kept exactly, the yaw (periodic over the steps) gone
    t = np.arange(121) * ft
    psi = 0.4 * t + np.deg2rad(10) * np.sin(2 * np.pi * t)
    frame = rootblend.travel_heading(psi, sigma, closed=True)
    assert np.abs(frame - 0.4 * t).max() < 2e-3
    assert frame[-1] - frame[0] == pytest.approx(psi[-1] - psi[0], abs=1e-12)


def test_cycle_track_extends_with_drift():
    m = _synthetic(_chain(), 61, 20, 0.5, 0.0)
    tr = rootblend.root_track(m, closed=True)
    psi1, frame1, path1 = tr.at(np.array([1.25]))
    psi0, frame0, path0 = tr.at(np.array([0.25]))
    assert np.isclose(psi1[0] - psi0[0], tr.psi[-1] - tr.psi[0])
    assert np.isclose(frame1[0] - frame0[0], tr.frame[-1] - tr.frame[0])
    assert np.allclose(path1 - path0, tr.path[-1] - tr.path[0])
    assert np.allclose(tr.position(1.0), tr.position(0.999999), atol=1e-3)


# -- exact ends, distances, loops ---------------------------------------------------------------

def test_open_blend_ends_reproduce_the_inputs(walk, run):
    res = bl.blend(walk, run, [0.0, 1.0], space="open")
    a0 = res.motions[0]
    assert a0.n_frames == walk.n_frames
    assert np.abs(a0.frames - walk.frames).max() < 1e-9
    assert np.abs(world_positions(a0) - world_positions(walk)).max() < 1e-9
    b1 = res.motions[1]
    assert b1.n_frames == run.n_frames
    # B is resampled through A's grid (470 samples): its poses come back closely
    assert np.abs(world_positions(b1) - world_positions(run)).max() < 0.05


@pytest.mark.parametrize("space", ["open", "closed", "shape"])
def test_curve_ends_exact_and_distance_linear(walk, run, shape_clips, space):
    if space == "open":
        ca, cb = bl.make_clip(walk), bl.make_clip(run)
    else:
        ca, cb, _ = shape_clips
    s_values = [0.25, 0.5, 0.75]
    m = 60
    g = bl.geometry(ca, cb, space, m, s_values)
    # each end = its smooth part's geodesic end + its detail (B's at its aligned times)
    assert np.abs(bl.blend_curve(g, 0.0) - (g.srv_a.curve() + g.detail_a)).max() < 1e-9
    assert np.abs(bl.blend_curve(g, 1.0) - (g.srv_b.curve() + g.detail_b)).max() < 1e-9
    if space == "open":
        assert np.abs(g.srv_a.curve() + g.detail_a - g.ca).max() < 1e-9
        assert np.abs(g.srv_b.curve() + g.detail_b - g.cb).max() < 1e-9
        for s in s_values:
            q = sphere.slerp(g.srv_a.q, g.srv_b.q, s)
            assert abs(float(sphere.distance(g.srv_a.q, q)) - s * g.length) <= 1e-3 * g.length
        return
    steps = sphere.distance(g.path[:-1], g.path[1:])
    along = np.concatenate([[0.0], np.cumsum(steps)]) / steps.sum()
    k = len(g.path) - 1
    assert np.allclose(along, np.arange(k + 1) / k, atol=1e-3)
    for s in s_values:
        q = bl.point_on_path(g.path, s, True)
        assert np.linalg.norm(closed_curves.residual(q)) < 1e-10


@pytest.mark.parametrize("space", ["closed", "shape"])
def test_closed_blends_are_loops(shape_clips, space):
    ca, cb, _ = shape_clips
    res = bl.blend_clips(ca, cb, [0.3, 0.5], space=space)
    g = bl.geometry(ca, cb, space, ca.n_frames, [0.3, 0.5])
    for s, mo in zip([0.3, 0.5], res.motions):
        c = bl.blend_curve(g, s)
        srvc = curves.to_srv(c, closed=True)
        full = curves.srv_inverse(srvc.q * np.sqrt(srvc.length), c[0], closed=False)
        assert np.abs(full[-1] - full[0]).max() < 1e-9
        # written joint angles go round: the seam step is like the steps inside
        ang = mo.angles(mo.skeleton.columns("joint_rotation"))
        inner = np.abs(np.diff(ang, axis=0)).max()
        seam = np.abs(ang[0] - ang[-1]).max()
        assert seam <= 1.5 * inner


def test_durations_and_frame_rates(walk, run):
    slow = run.with_frames(run.frames[::2], frame_time=2 * run.frame_time)
    res = bl.blend(walk, slow, [0.5], space="open")
    mo = res.motions[0]
    expect = 0.5 * walk.duration + 0.5 * slow.duration
    assert mo.frame_time == walk.frame_time
    assert abs(mo.duration - expect) <= walk.frame_time
    res = bl.blend(walk, slow, [0.5], space="open", frame_time=1 / 30)
    assert res.motions[0].frame_time == pytest.approx(1 / 30)


def test_different_layouts_are_refused(walk):
    other = _synthetic(_chain(), 40, 10, 0, 0)
    with pytest.raises(MocapError, match="same joints and channels"):
        bl.blend(walk, other, [0.5])


def test_inputs_are_not_modified(walk, run):
    before = walk.frames.copy(), run.frames.copy()
    bl.blend(walk, run, [0.5], space="open")
    assert np.array_equal(walk.frames, before[0]) and np.array_equal(run.frames, before[1])


def test_synthetic_blend_keeps_root_consistent():
    sk = _chain()
    a = _synthetic(sk, 121, 30, 0.0, 0.0)
    b = _synthetic(sk, 121, 60, 0.4, 0.5)
    res = bl.blend(a, b, [0.0, 0.5, 1.0], space="open", fit_feet=False)
    d = [np.linalg.norm(m.frames[-1, [0, 2]] - m.frames[0, [0, 2]]) for m in res.motions]
    assert d[0] < d[1] < d[2]
    assert np.abs(res.motions[0].frames - a.frames).max() < 1e-9


# -- quality -------------------------------------------------------------------------------------

def test_foot_points_are_the_feet(walk):
    from mocapgeo.body.kinematics import point_names

    names = {point_names(walk.skeleton)[i] for i in quality.foot_points(walk.skeleton)}
    assert {"lfoot", "rfoot"} <= names
    assert not any("hand" in n or "head" in n for n in names)


def test_foot_fit_removes_added_sliding(walk):
    frames = np.array(walk.frames)
    frames[:, 0] += 20.0 * np.arange(walk.n_frames) * walk.frame_time   # root slides 20 u/s
    sliding = walk.with_frames(frames)
    fitted = rootblend.fit_to_feet(sliding)
    # with the fit's own contacts (each point's own floor: none of the added skating left) and
    # with the former single floor (the fit with that floor left 8 % to 11 %)
    for floor in ("take", "point"):
        before = quality.foot_skating(walk, floor=floor)
        added = quality.foot_skating(sliding, floor=floor) - before
        assert added > 2.5 * before
        assert quality.foot_skating(fitted, floor=floor) - before < 0.2 * added
    # heights and poses relative to the root are untouched
    assert np.allclose(fitted.frames[:, 1], walk.frames[:, 1])
    assert np.allclose(fitted.frames[:, 3:], walk.frames[:, 3:])


def test_shape_blend_skates_no_more_than_the_inputs(shape_clips):
    ca, cb, _ = shape_clips
    worst = max(quality.foot_skating(ca.motion), quality.foot_skating(cb.motion))
    res = bl.blend_clips(ca, cb, [0.25, 0.5, 0.75], space="shape")
    geo_sk = [quality.foot_skating(m) for m in res.motions]
    # (on this pair the plain linear blend skates about as little: README.md, "mocapgeo blend")
    assert max(geo_sk) <= 1.1 * worst
    # smoothness that does not reward moving less: within 1.1 x the rougher input (0.76 here)
    qa, qb = quality.quality(ca.motion), quality.quality(cb.motion)
    # and, since the detail split (issue 5), the low-passed jerk too (0.81, feet 0.95 here;
    # 0.96 and 1.16 without the split)
    for key in ("jerk_dimless", "foot_jerk_dimless", "jerk_smooth", "foot_jerk_smooth"):
        rough = max(qa[key], qb[key])
        assert max(quality.quality(m)[key] for m in res.motions) <= 1.1 * rough, key


@needs_shared
def test_shared_walk_run_pair_skating():
    a = _load("16_21.amc", SUBJECT16)
    b = _load("16_45.amc", SUBJECT16)
    ca, cb, _ = bl.cut_clips(a, b, "shape")
    worst = max(quality.foot_skating(ca.motion), quality.foot_skating(cb.motion))
    res = bl.blend_clips(ca, cb, [0.5], space="shape")
    lin = bl.blend_clips(ca, cb, [0.5], space="shape", method="linear")
    sk = quality.foot_skating(res.motions[0])
    assert sk <= 1.1 * worst
    assert sk < quality.foot_skating(lin.motions[0])
    # on this pair the plain linear blend's out-of-phase mix is the rougher (542 against 274)
    q_geo, q_lin = quality.quality(res.motions[0]), quality.quality(lin.motions[0])
    dj_worst = max(quality.dimensionless_jerk(ca.motion), quality.dimensionless_jerk(cb.motion))
    assert q_geo["jerk_dimless"] <= 1.1 * dj_worst
    assert q_geo["jerk_dimless"] < q_lin["jerk_dimless"]
    assert q_geo["foot_slide"] < q_lin["foot_slide"]
    q_a, q_b = quality.quality(ca.motion), quality.quality(cb.motion)
    for key in ("jerk_smooth", "foot_jerk_smooth"):
        assert q_geo[key] <= 1.1 * max(q_a[key], q_b[key]), key


# -- where jerk comes from (issue 5) ------------------------------------------------------------

def test_detail_split_adds_up_and_keeps_loops():
    rng = np.random.default_rng(5)
    t = np.arange(180) / 180
    clean = np.stack([np.sin(2 * np.pi * t), np.cos(2 * np.pi * t)], axis=1)
    c = clean + 0.01 * rng.standard_normal(clean.shape)
    for closed in (True, False):
        smooth, detail = bl.split_detail(c, closed, 2.0)
        assert np.abs(smooth + detail - c).max() < 1e-15
        # the low-pass keeps the movement and takes the noise
        assert 0.007 < detail.std() < 0.011
        inner = slice(None) if closed else slice(8, -8)
        assert np.abs(smooth - clean)[inner].max() < 0.015
    smooth, _ = bl.split_detail(c, True, 2.0)
    # periodic for loops: the seam step is like the steps inside
    assert np.abs(smooth[0] - smooth[-1]).max() < 2 * np.abs(np.diff(smooth, axis=0)).max()


@settings(deadline=None, max_examples=30)
@given(st.integers(8, 60), st.integers(1, 4), st.floats(0.0, 4.0), st.integers(0, 59),
       st.integers(0, 2 ** 31))
def test_detail_split_is_exact_and_start_free_on_loops(n, dims, sigma, roll, seed):
    c = np.random.default_rng(seed).standard_normal((n, dims))
    for closed in (True, False):
        smooth, detail = bl.split_detail(c, closed, sigma)
        assert np.abs(smooth + detail - c).max() < 1e-12
    # a loop's split does not depend on where the loop starts
    k = roll % n
    smooth, _ = bl.split_detail(c, True, sigma)
    rolled, _ = bl.split_detail(np.roll(c, -k, axis=0), True, sigma)
    assert np.abs(rolled - np.roll(smooth, -k, axis=0)).max() < 1e-12


def _at_clock(g, ca, cb, s):
    """(geo-raw at the blend's clock and duration, A and B at that duration; the clock of
    a motion with weights (1, 0) is A's own pace, with (0, 1) B's own pace (through phi))."""
    ft, sk = ca.motion.frame_time, ca.motion.skeleton
    n = bl.output_frames((1 - s) * ca.duration + s * cb.duration, ft, True)
    w = (1 - s, s)
    geo = bl.to_motion(bl.blend_curve(g, s), g, ca, cb, w, ft, sk, n, "g")[0]
    end_a = bl.to_motion(g.srv_a.curve() + g.detail_a, g, ca, cb, (1.0, 0.0), ft, sk, n, "a")[0]
    end_b = bl.to_motion(g.srv_b.curve() + g.detail_b, g, ca, cb, (0.0, 1.0), ft, sk, n, "b")[0]
    return geo, end_a, end_b


def test_geodesic_jerk_stays_within_its_ends_at_the_blend_clock(shape_clips):
    # the blend is made of A and B played at its duration (each at its own pace); the
    # geodesic between them must not add jerk of its own (without the detail split it added
    # 1.2x at s = 0.5)
    ca, cb, _ = shape_clips
    s_values = (0.25, 0.5, 0.75)
    g = bl.geometry(ca, cb, "shape", ca.n_frames, s_values)
    for s in s_values:
        q = [quality.quality(m) for m in _at_clock(g, ca, cb, s)]
        for key in ("jerk_smooth", "foot_jerk_smooth"):
            assert q[0][key] <= 1.1 * max(q[1][key], q[2][key]), (s, key)


def test_geodesic_adds_no_high_frequencies(shape_clips):
    # against the registration-curve linear mix (same alignment, same clock), the geodesic's
    # jerk above 8 Hz is no larger (it was 1.30-1.35x without the detail split)
    ca, cb, _ = shape_clips
    g = bl.geometry(ca, cb, "shape", ca.n_frames, [0.5])
    gl = bl.geometry(ca, cb, "shape", ca.n_frames, [0.5], method="linear-aligned")
    geo = _at_clock(g, ca, cb, 0.5)[0]
    ft, sk = ca.motion.frame_time, ca.motion.skeleton
    lin = bl.to_motion(bl.blend_curve(gl, 0.5, method="linear-aligned"), gl, ca, cb, (0.5, 0.5), ft, sk,
                       geo.n_frames, "l")[0]
    edges = (0.0, 8.0, 16.0, 1e9)
    bands = [quality.jerk_bands(world_positions(m, end_sites=False), ft, edges)
             for m in (geo, lin)]
    ratio = bands[0] / bands[1]
    assert np.all(ratio[1:] <= 1.1), ratio
    # Parseval: the bands add up to the spectral RMS jerk of the whole loop
    total = quality.jerk_bands(world_positions(geo, end_sites=False), ft, (0.0, 1e9))[0]
    assert np.isclose(np.sqrt(np.sum(bands[0] ** 2)), total, rtol=1e-9)


def _check_clock_adds_little_jerk(ca, cb):
    # each input played at the blend's clock (its warp's speed changes) against itself at
    # its own pace, at s = 0.5: with the warp smoothed over 3 % of the cycle (before session
    # 3) the clock made them 1.24-2.0x as jerky per unit of movement (DJ) and 1.4-2.4x in
    # smooth jerk; smoothed over BlendOptions.warp_smoothing at most 1.06x and 1.13x
    g = bl.geometry(ca, cb, "shape", ca.n_frames, [0.5])
    ft, sk = ca.motion.frame_time, ca.motion.skeleton
    n = bl.output_frames(0.5 * (ca.duration + cb.duration), ft, True)
    u = g.blend_time_inverse(curves.sample_times(n, True), 0.5)
    for end, w in ((g.srv_a.curve() + g.detail_a, (1.0, 0.0)),
                   (g.srv_b.curve() + g.detail_b, (0.0, 1.0))):
        own = quality.quality(bl.to_motion(end, g, ca, cb, w, ft, sk, n, "own")[0])
        clock = quality.quality(bl.assemble(end, u, [ca, cb], w, [lambda v: v, g.b_time], ft,
                                            sk, "clock")[0])
        assert clock["jerk_dimless"] <= 1.1 * own["jerk_dimless"], w
        assert clock["jerk_smooth"] <= 1.2 * own["jerk_smooth"], w


def test_blend_clock_adds_little_jerk(shape_clips):
    ca, cb, _ = shape_clips
    _check_clock_adds_little_jerk(ca, cb)


@needs_shared
def test_shared_blend_clock_adds_little_jerk():
    a, b = (_load(f"{name}.amc", SUBJECT16) for name in ("16_22", "16_46"))
    ca, cb, _ = bl.cut_clips(a, b, "shape")
    _check_clock_adds_little_jerk(ca, cb)


def _departure_and_measures(ca, cb, s_values):
    """Per s: (fraction of the geodesic blend's departure from the linear mix of its ends
    above 16 Hz, its quality, the registration linear mix's quality), with and without the
    band limit of the departure."""
    import dataclasses

    g = bl.geometry(ca, cb, "shape", ca.n_frames, s_values)
    gl = bl.geometry(ca, cb, "shape", ca.n_frames, s_values, method="linear-aligned")
    ft, sk = ca.motion.frame_time, ca.motion.skeleton
    out = []
    for gg in (g, dataclasses.replace(g, durations=(0.0, 0.0))):
        rows = []
        for s in s_values:
            dur = (1 - s) * ca.duration + s * cb.duration
            ends = (1 - s) * (g.srv_a.curve() + g.detail_a) + s * (g.srv_b.curve() + g.detail_b)
            d = bl.blend_curve(gg, s) - ends
            power = np.abs(np.fft.rfft(d, axis=0)) ** 2
            high = power[np.fft.rfftfreq(len(d), dur / len(d)) > 16].sum() / power.sum()
            n = bl.output_frames(dur, ft, True)
            geo, lin = (quality.quality(bl.to_motion(bl.blend_curve(x, s, method=meth), x, ca,
                                                     cb, (1 - s, s), ft, sk, n, "x")[0])
                        for x, meth in ((gg, "geodesic"), (gl, "linear-aligned")))
            rows.append((high, geo, lin))
        out.append(rows)
    return out


def _check_band_limit(ca, cb):
    fixed, plain = _departure_and_measures(ca, cb, (0.25, 0.5, 0.75))
    for (hi, geo, lin), (hi0, geo0, lin0) in zip(fixed, plain):
        # the geodesic departs from the linear mix only in the movement band
        assert hi < 1e-5 < hi0
    # at s = 0.5 the geodesic is no jerkier per unit of movement than the registration
    # linear mix of the same aligned curves (without the band limit: 1.02-1.05x)
    geo, lin = fixed[1][1], fixed[1][2]
    assert geo["jerk_dimless"] <= 1.015 * lin["jerk_dimless"]
    assert plain[1][1]["jerk_dimless"] > 1.015 * lin["jerk_dimless"]


def test_geodesic_departs_from_the_linear_mix_only_in_the_movement_band(shape_clips):
    ca, cb, _ = shape_clips
    _check_band_limit(ca, cb)


@needs_shared
@pytest.mark.parametrize("pair", [("16_22", "16_46"), ("16_32", "16_46")])
def test_shared_geodesic_departs_only_in_the_movement_band(pair):
    a, b = (_load(f"{name}.amc", SUBJECT16) for name in pair)
    ca, cb, _ = bl.cut_clips(a, b, "shape")
    _check_band_limit(ca, cb)


def test_linear_blend_of_a_take_with_itself_shifted_is_a_low_pass(walk):
    # a take blended with itself 5 frames later: the geodesic gives the take back (jerk within
    # 5 %), the linear blend averages the two phases, a two-tap low-pass, and so scores 0.64x
    # the raw and the dimensionless jerk: less jerk than the linear blend is no test of a
    # blend that keeps its inputs' movement
    _, _, cut = bl.cut_clips(walk, walk, "shape", cycles=(1, 1))
    w0, w1 = cut["a"]["window"]
    ca, cb, _ = bl.cut_clips(walk, walk, "shape", windows=((w0, w1), (w0 + 5, w1 + 5)))
    qa = quality.quality(ca.motion.with_frames(ca.motion.frames[:ca.n_frames]))
    geo = quality.quality(bl.blend_clips(ca, cb, [0.5], space="shape").motions[0])
    lin = quality.quality(bl.blend_clips(ca, cb, [0.5], space="shape", method="linear").motions[0])
    for key in ("jerk_smooth", "jerk_dimless"):
        assert abs(geo[key] / qa[key] - 1.0) < 0.05, key
        assert lin[key] < 0.8 * qa[key], key


def _scaled(motion: Motion, k: float) -> Motion:
    """``motion`` on a skeleton k times as large (offsets, end sites, root positions)."""
    from dataclasses import replace

    skel = motion.skeleton
    joints = [replace(j, offset=k * j.offset,
                      end_site=None if j.end_site is None else k * j.end_site)
              for j in skel.joints]
    frames = np.array(motion.frames)
    pos_cols = [i for i, c in enumerate(skel.channels) if c.kind == "position"]
    frames[:, pos_cols] *= k
    return Motion(replace(skel, joints=tuple(joints)), frames, motion.frame_time)


def _smooth_path(t, period, amps, travel):
    """(F, 3, 3) positions of three points: smooth periodic swings plus steady travel."""
    w = 2 * np.pi / period
    base = np.stack([np.sin(w * t), np.cos(2 * w * t + 0.3), np.sin(3 * w * t + 1.0)], axis=-1)
    pts = [a * np.roll(base, i, axis=-1) for i, a in enumerate(amps)]
    return np.stack(pts, axis=1) + travel * t[:, None, None]


@settings(deadline=None, max_examples=15)
@given(st.floats(0.1, 10.0), st.floats(-3.0, 3.0), st.floats(0.0, 2 * np.pi))
def test_dimensionless_jerk_ignores_amplitude_travel_and_pose(amp, speed, yaw):
    t = np.arange(240) / 120.0
    base = _smooth_path(t, 1.0, (1.0, 0.5, 2.0), np.zeros(3))
    moved = amp * base @ Rotation.from_euler("y", yaw).as_matrix().T
    moved = moved + np.array([speed, 0.0, 0.3 * speed]) * t[:, None, None] + [5.0, 1.0, -2.0]
    q0 = quality.jerk_measures(base, 1 / 120)
    q1 = quality.jerk_measures(moved, 1 / 120)
    assert np.isclose(q1["jerk_dimless"], q0["jerk_dimless"], rtol=1e-9)
    assert np.isclose(q1["jerk_smooth"], amp * q0["jerk_smooth"], rtol=1e-9)   # raw: amplitude
    assert np.isclose(q1["jerk"], amp * q0["jerk"], rtol=1e-9)


@settings(deadline=None, max_examples=10)
@given(st.floats(0.6, 1.6), st.sampled_from([1 / 120, 1 / 60, 1 / 100, 1 / 30]))
def test_dimensionless_jerk_ignores_playback_speed_and_frame_rate(c, frame_time):
    """The same movement played c times slower, sampled at another rate: jerk_dimless holds
    (to the fixed low-pass's few-% damping), raw jerk scales as c^-3."""
    def measures(c, ft):
        t = np.arange(round(2.0 * c / ft) + 1) * ft
        return quality.jerk_measures(_smooth_path(t, c, (1.0, 0.5, 2.0), np.ones(3)), ft)

    ref = measures(1.0, 1 / 120)
    q = measures(c, frame_time)
    assert np.isclose(q["jerk_dimless"], ref["jerk_dimless"], rtol=0.05)
    assert np.isclose(q["jerk"] * c ** 3, ref["jerk"], rtol=0.05)


def test_dimensionless_jerk_of_a_circle():
    t = np.arange(241) / 120.0                                  # two turns in 2 s
    pts = np.stack([np.cos(2 * np.pi * t), 0 * t, np.sin(2 * np.pi * t)], axis=-1)[:, None]
    dj = quality.jerk_measures(pts, 1 / 120)["jerk_dimless"]
    # (the ends trimmed after the low-pass leave not quite whole turns: 0.4 %)
    assert np.isclose(dj, (2 * np.pi * 2) ** 2, rtol=1e-2)


@pytest.mark.parametrize("name", ["16_15.amc", "16_35.amc"])
def test_quality_is_invariant_to_skeleton_size(name):
    m = _load(name)
    m = m.with_frames(m.frames[:200])
    q, q3 = quality.quality(m), quality.quality(_scaled(m, 3.0))
    for key in ("foot_slide", "jerk_dimless", "foot_jerk_dimless"):
        assert np.isclose(q3[key], q[key], rtol=1e-8), key
    for key in ("foot_skating", "jerk", "jerk_smooth", "foot_jerk_smooth"):
        assert np.isclose(q3[key], 3.0 * q[key], rtol=1e-8), key


def test_frame_rate_does_not_bias_jerk(walk):
    """16_15 at 120 fps and every second frame at 60 fps: the low-passed measures agree (to
    0.5 %; the raw per-sample jerk, mostly capture noise, drops to 0.12x)."""
    m = walk
    half = m.with_frames(m.frames[::2], frame_time=2 * m.frame_time)
    q, qh = quality.quality(m), quality.quality(half)
    for key in ("jerk_smooth", "jerk_dimless", "foot_jerk_smooth", "foot_jerk_dimless"):
        assert np.isclose(qh[key], q[key], rtol=0.03), (key, q[key], qh[key])


def test_foot_slide_is_a_fraction_that_sees_sliding(walk):
    frames = np.array(walk.frames)
    frames[:, 0] += 20.0 * np.arange(walk.n_frames) * walk.frame_time   # root slides 20 u/s
    sliding = walk.with_frames(frames)
    s0, s1 = quality.foot_slide(walk), quality.foot_slide(sliding)
    assert 0.0 <= s0 < 0.1 and s0 < s1 <= 1.0
    # sliding shows at half and double the contact height too (at double, swinging feet near
    # the floor count as well: the walk alone then slides 0.21 of its feet's travel)
    for h in (quality.POINT_CONTACT_HEIGHT / 2, 2 * quality.POINT_CONTACT_HEIGHT):
        assert quality.foot_skating(sliding, contact_height=h) > 2 * quality.foot_skating(
            walk, contact_height=h)


# -- means ---------------------------------------------------------------------------------------

def _open_curves(motions, m):
    clips, _ = mn.clips_for(motions, "open")
    c0 = bl.resample_clip(clips[0], m)
    return [sphere.normalize(curves.srv(bl.resample_clip(c, m)))
            for c in clips[:1]] + [sphere.normalize(curves.srv(
                bl.match_turns(bl.resample_clip(c, m), c0, c0.shape[1] - 1))) for c in clips[1:]]


def test_open_mean_is_closer_than_any_member(walk, run):
    jump = _load("16_01.amc")
    motions = [walk, run, jump]
    m = 80
    res = mn.mean_motion(motions, space="open", samples=m)
    qs = _open_curves(motions, m)
    cost_mean = sum(d ** 2 for d in res.report.distances)
    for qi in qs:
        cost_i = sum(float(sphere.distance(qi, qj)) ** 2 for qj in qs)
        assert cost_mean < cost_i
    assert res.report.costs == sorted(res.report.costs, reverse=True)
    assert res.motion.n_frames > 2


def test_mean_with_one_weight_is_that_motion(walk, run):
    res = mn.mean_motion([walk, run], weights=[1, 0], space="open", samples=walk.n_frames - 1)
    assert np.abs(world_positions(res.motion) - world_positions(walk)).max() < 1e-6


def test_mean_weights_checked(walk, run):
    with pytest.raises(MocapError):
        mn.mean_motion([walk, run], weights=[1, -1])
    with pytest.raises(MocapError):
        mn.mean_motion([walk, run], weights=[1])


@settings(deadline=None, max_examples=20)
@given(s=st.floats(0.0, 1.0), phase=st.floats(0, 6.3), speed=st.floats(5, 60))
def test_open_blend_is_symmetric_in_its_ends(s, phase, speed):
    sk = _chain()
    a = _synthetic(sk, 61, 30, 0.0, 0.0)
    b = _synthetic(sk, 61, speed, 0.3, phase)
    g_ab = bl.geometry(bl.make_clip(a), bl.make_clip(b), "open", 60, [s])
    g_ba = bl.geometry(bl.make_clip(b), bl.make_clip(a), "open", 60, [1 - s])
    c_ab = bl.blend_curve(g_ab, s)
    c_ba = bl.blend_curve(g_ba, 1 - s)
    assert np.abs(c_ab - c_ba).max() < 1e-9
    d = float(sphere.distance(g_ab.srv_a.q, sphere.slerp(g_ab.srv_a.q, g_ab.srv_b.q, s)))
    assert abs(d - s * g_ab.length) < 1e-9


def test_same_layout_other_skeleton_writes_the_chosen_one():
    from dataclasses import replace

    sk_a = _chain()
    joints = list(sk_a.joints)
    joints[1] = replace(joints[1], offset=np.array([0, -7.0, 0]))
    sk_b = replace(sk_a, joints=tuple(joints))
    a = _synthetic(sk_a, 61, 30, 0.0, 0.0)
    b = Motion(sk_b, _synthetic(sk_a, 61, 40, 0.0, 0.5).frames, a.frame_time, "b.bvh")
    res = bl.blend(a, b, [0.5], space="open")
    assert res.motions[0].skeleton is sk_a
    res = bl.blend(a, b, [0.5], space="open", skeleton=sk_b)
    assert res.motions[0].skeleton is sk_b


def test_blends_are_continuous_at_the_ends(walk, run):
    res = bl.blend(walk, run, [0.0, 1e-4], space="open")
    a0, a1 = res.motions
    assert a0.n_frames == a1.n_frames
    assert np.abs(world_positions(a0) - world_positions(a1)).max() < 0.05
    assert bl.fit_strength(0.0) == 0.0 == bl.fit_strength(1.0)
    assert bl.fit_strength(0.5) == 1.0


def test_closed_mean_is_closer_than_any_member(walk, run):
    from mocapgeo.manifold import geodesic

    jump = _load("16_01.amc")
    motions = [walk, run, jump]
    m = 40
    res = mn.mean_motion(motions, space="closed", samples=m)
    clips, _ = mn.clips_for(motions, "closed")
    c0 = bl.resample_clip(clips[0], m)
    qs = [closed_curves.project(curves.to_srv(bl.match_turns(bl.resample_clip(c, m), c0,
                                                   c0.shape[1] - 1), True).q) for c in clips]
    cost_mean = sum(d ** 2 for d in res.report.distances)
    for i, qi in enumerate(qs):
        cost_i = sum(geodesic.path_straighten(qi, qj).length ** 2
                     for j, qj in enumerate(qs) if j != i)
        assert cost_mean < cost_i
    assert res.report.converged


def test_cycle_counts_matched(shape_clips):
    _, _, cut = shape_clips
    assert (cut["a"]["cycles"], cut["b"]["cycles"]) == (1, 1)
    tried = cut["cycle_pairs_tried"]
    assert tried["1:1"] == min(tried.values())


@pytest.mark.parametrize("k", [2, 3])
def test_repeated_cycle_is_the_loop_turned_and_moved_each_cycle(run, k):
    one = bl.find_cycle(run, cycles=1)
    assert one.turn != 0.0                # the sample run veers a little: the turn matters
    rep = bl.repeat_cycle(one, k)
    m = one.n_frames
    assert rep.n_frames == k * m and rep.loop.n_frames == k * m + 1
    assert rep.repeats == k and rep.cycles == k
    p1, pk = world_positions(one.loop), world_positions(rep.loop)
    spin = Rotation.from_rotvec([0.0, one.turn, 0.0])
    o = p1[0, 0]
    d = np.array([one.displacement[0], 0.0, one.displacement[1]])
    expect = p1[:m]
    for j in range(k):
        assert np.abs(pk[j * m:(j + 1) * m] - expect).max() < 1e-9
        expect = spin.apply((expect - o).reshape(-1, 3)).reshape(expect.shape) + o + d
    # the frame after the last cycle is the next cycle's first pose, as for one cycle
    assert np.abs(pk[k * m] - expect[0]).max() < 1e-9
    np.testing.assert_allclose(pk[m], p1[m], atol=1e-9)
    # the k-cycle loop drifts by k turns and the summed displacements
    tr = bl.make_clip(rep.loop, 0, rep.n_frames, closed=True).root
    assert tr.psi[-1] - tr.psi[0] == pytest.approx(k * one.turn, abs=1e-9)
    assert rep.turn == pytest.approx(k * one.turn)
    np.testing.assert_allclose(pk[k * m, 0, [0, 2]] - o[[0, 2]], rep.displacement, atol=1e-9)


def test_a_take_too_short_for_two_cycles_has_its_cycle_repeated(run):
    short = run.with_frames(run.frames[:150])      # one run cycle is ~95 frames
    cyc = bl.find_cycle(short, cycles=2)
    assert cyc is not None and cyc.repeats == 2 and cyc.n_frames == 2 * cyc.window.n_frames


@needs_shared
def test_a_double_period_walk_matches_a_short_run_played_twice():
    """16_39 (147 frames) holds one run cycle; 16_26's detected period holds two gait cycles.
    Matched 1:1 the blend warped two strides onto one and skated 1.09x the worse input."""
    a = _load("16_26.amc", SUBJECT16)
    b = _load("16_39.amc", SUBJECT16)
    ca, cb, cut = bl.cut_clips(a, b, "shape")
    assert (cut["a"]["cycles"], cut["b"]["cycles"], cut["b"]["repeats"]) == (1, 2, 2)
    worse = max(quality.foot_skating(c.motion.with_frames(c.motion.frames[:c.n_frames]))
                for c in (ca, cb))
    res = bl.blend_clips(ca, cb, [0.5], space="shape")
    assert quality.foot_skating(res.motions[0]) < 0.5 * worse


@needs_shared
def test_two_run_cycles_match_a_double_period_walk():
    a = _load("16_24.amc", SUBJECT16)     # its detected period holds two gait cycles
    b = _load("16_37.amc", SUBJECT16)
    _, _, cut = bl.cut_clips(a, b, "shape")
    assert (cut["a"]["cycles"], cut["b"]["cycles"]) == (1, 2)


@settings(deadline=None, max_examples=40)
@given(st.integers(1, 9), st.sampled_from([4, 8, 16]), st.integers(0, 4))
def test_path_segments_follow_the_options(num, base, extra):
    """Every asked s falls on a path point when the options' grid allows it, else the
    options' default number of segments is used."""
    options = bl.BlendOptions(path_segments=base, max_path_segments=base + extra * base // 2)
    s_values = [num / 10]
    k = bl.path_segments(s_values, options)
    grid = range(base, options.max_path_segments + 1, base // 2)
    fits = [g for g in grid if abs(num / 10 * g - round(num / 10 * g)) < 1e-9]
    assert k == (fits[0] if fits else base)
    assert bl.path_segments(s_values) == bl.path_segments(s_values, bl.BlendOptions())
