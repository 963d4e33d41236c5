"""ASF/AMC -> BVH conversion: exact world positions, exact Euler extraction, continuity,
and the cross-format check against MotionBuilder's BVH of the same take."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import SAMPLES, SHARED, SUBJECT16, needs_shared
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from mocapgeo.body.convert import (
    complete_order,
    euler_angles,
    is_normalised,
    rotation_order,
    to_bvh,
)
from mocapgeo.body.kinematics import (
    local_rotations,
    point_names,
    skeleton_height,
    world_positions,
)
from mocapgeo.io import load, load_skeleton
from mocapgeo.io.bvh import read_bvh, write_bvh

ORDERS = ["XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX"]
#: world positions of the conversion agree to this fraction of the skeleton height
REL_EXACT = 1e-6
SAMPLE_AMCS = ["16_01.amc", "16_15.amc", "16_35.amc"]
#: shared takes checked through the text: jumps, runs, walks, turns
SHARED_TAKES = ["16_02.amc", "16_08.amc", "16_11.amc", "16_21.amc", "16_44.amc", "16_58.amc"]
#: CMU ASF lengths are inches * 0.45 (``:units length 0.45``); MotionBuilder wrote centimetres
INCH_CM = 2.54
CMU_LENGTH_UNIT = 0.45


def assert_same_world(a, b, rel=REL_EXACT):
    pa, pb = world_positions(a), world_positions(b)
    assert point_names(a.skeleton) == point_names(b.skeleton)
    h = skeleton_height(a.skeleton)
    err = np.abs(pa - pb).max() / h
    assert err <= rel, err
    return err


def converted_through_text(m):
    return read_bvh(write_bvh(m), "converted.bvh")


# -- Euler extraction ------------------------------------------------------------------------------
def _near_lock_rotations(order, eps, n=64, seed=0):
    rng = np.random.default_rng(seed)
    a = rng.uniform(-np.pi, np.pi, (n, 3))
    a[:, 1] = rng.choice([-1.0, 1.0], n) * (np.pi / 2 - eps * rng.uniform(0, 1, n))
    return Rotation.from_euler(order, a)


@pytest.mark.parametrize("order", ORDERS)
@pytest.mark.parametrize("eps", [0.0, 1e-15, 1e-9, 1e-7, 1e-5, 0.3])
def test_euler_extraction_reproduces_the_rotation(order, eps):
    rot = _near_lock_rotations(order, eps)
    ang = euler_angles(rot, order)
    back = Rotation.from_euler(order, ang)
    assert (back.inv() * rot).magnitude().max() < 1e-12


@settings(deadline=None, max_examples=60)
@given(st.sampled_from(ORDERS), st.integers(0, 2**32 - 1))
def test_euler_extraction_random_rotations(order, seed):
    rot = Rotation.random(50, random_state=seed)
    ang = euler_angles(rot, order)
    assert (Rotation.from_euler(order, ang).inv() * rot).magnitude().max() < 1e-12


@pytest.mark.parametrize("order", ORDERS)
def test_euler_angles_are_continuous_through_gimbal_lock_and_wraps(order):
    # a smooth path: the middle angle sweeps through +90 degrees, the others turn past 180
    t = np.linspace(0, 1, 400)
    true = np.column_stack([3.5 * np.pi * t - 1, 0.3 + 1.8 * t, -2.5 * np.pi * t])
    rot = Rotation.from_euler(order, true)
    ang = euler_angles(rot, order)
    assert (Rotation.from_euler(order, ang).inv() * rot).magnitude().max() < 1e-12
    step_true = np.abs(np.diff(true, axis=0)).max()
    assert np.abs(np.diff(ang, axis=0)).max() <= 3 * step_true


def test_complete_order_puts_missing_axes_in_the_middle():
    assert complete_order("ZX") == ("ZYX", [0, 2])
    assert complete_order("X") == ("XYZ", [0])
    assert complete_order("YZX") == ("YZX", [0, 1, 2])


# -- ASF -> BVH --------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def skel():
    return load_skeleton(str(SAMPLES / "16.asf"))


@pytest.mark.parametrize("name", SAMPLE_AMCS)
def test_sample_conversion_is_exact(name, skel):
    m = load(str(SAMPLES / name), asf=skel)
    frames = m.frames.copy()
    n = to_bvh(m)
    assert np.array_equal(m.frames, frames)  # input untouched
    assert is_normalised(n.skeleton) and to_bvh(n) is n
    back = converted_through_text(m)
    assert_same_world(m, back)
    sk = back.skeleton
    assert np.array_equal(sk.joints[0].offset, np.zeros(3)) and len(sk.joints[0].channels) == 6
    assert all(len(j.channels) == 3 for j in sk.joints[1:])
    assert all(np.array_equal(j.axis, np.eye(3)) and j.euler.isupper() for j in sk.joints)
    assert sk.names == m.skeleton.names and back.frame_time == m.frame_time


def test_orders_depend_on_the_skeleton_only(skel):
    a = to_bvh(load(str(SAMPLES / "16_01.amc"), asf=skel)).skeleton
    b = to_bvh(load(str(SAMPLES / "16_35.amc"), asf=skel)).skeleton
    assert a.same_layout(b)
    orders = {j.name: rotation_order(j, skel.source_format) for j in skel.joints if j.euler}
    assert orders["root"] == "YXZ"  # heading first: turning stays off gimbal lock
    assert orders["lowerback"] == "ZYX"  # identity axis: extrinsic xyz == intrinsic ZYX
    assert orders["ltibia"][1] not in "X"  # the knee's flexion is never the middle angle


def test_converted_angles_are_smooth(skel):
    """Euler steps stay within a small factor of the joint's true rotation step."""
    m = load(str(SAMPLES / "16_35.amc"), asf=skel)
    n = to_bvh(m)
    for i, j in enumerate(n.skeleton.joints):
        if not m.skeleton.joints[i].euler:
            continue
        rot = local_rotations(m, i)
        true_step = np.rad2deg((rot[:-1].inv() * rot[1:]).magnitude())
        cols = [c for c in j.channels if n.skeleton.channels[c].kind == "rotation"]
        step = np.abs(np.diff(n.frames[:, cols], axis=0)).max(axis=1)
        assert np.all(step <= 3 * true_step + 1e-9), j.name


@needs_shared
@pytest.mark.parametrize("name", SHARED_TAKES)
def test_shared_takes_convert_exactly(name):
    m = load(str(SUBJECT16 / name))
    assert_same_world(m, converted_through_text(m))


@needs_shared
def test_all_subject16_takes_convert_exactly_and_stay_off_gimbal_lock():
    skel = load_skeleton(str(SUBJECT16 / "16.asf"))
    worst_middle = 0.0
    for path in sorted(SUBJECT16.glob("*.amc")):
        m = load(str(path), asf=skel)
        n = to_bvh(m)
        assert_same_world(m, n)
        mids = [j.channels[-2] for j in n.skeleton.joints]
        worst_middle = max(worst_middle, np.abs(n.frames[:, mids]).max())
    assert worst_middle < 75.0, worst_middle  # measured: about 62 degrees


@needs_shared
def test_crlf_copies_convert_to_the_same_bytes():
    a = load(str(SHARED / "cmu" / "crlf" / "16_15.amc"))
    b = load(str(SUBJECT16 / "16_15.amc"))
    assert write_bvh(a) == write_bvh(b)


# -- cross-format: MotionBuilder's BVH of 16_15 ---------------------------------------------------
def similarity(x, y):
    """Scale s, rotation R, translation t minimising |y - (s R x + t)| over rows (Umeyama)."""
    mx, my = x.mean(0), y.mean(0)
    x0, y0 = x - mx, y - my
    u, sv, vt = np.linalg.svd(x0.T @ y0)
    d = np.diag([1.0, 1.0, np.sign(np.linalg.det(u @ vt))])
    r = (u @ d @ vt).T
    s = float((sv * np.diag(d)).sum() / (x0 ** 2).sum())
    t = my - s * r @ mx
    return s, r, t


@needs_shared
def test_motionbuilder_bvh_matches_the_amc_up_to_centimetres():
    """16_15.bvh (MotionBuilder) is 16_15.amc in centimetres: scale 2.54 / 0.45, rotation and
    translation zero, residual ~2e-4 cm on every 4th frame (its keys); the frames in between
    were interpolated by the exporter (up to ~42 cm off at the left wrist in frame 2)."""
    amc = load(str(SUBJECT16 / "16_15.amc"))
    bvh = load(str(SHARED / "bvh" / "cmu-imusim-motionbuilder" / "16_15.bvh"))
    assert amc.n_frames == bvh.n_frames and abs(amc.frame_time - bvh.frame_time) < 1e-8
    common = [n for n in bvh.skeleton.names if n in amc.skeleton.names]
    assert len(common) == 29  # every BVH joint; the ASF adds lhipjoint and rhipjoint
    ia = [amc.skeleton.index(n) for n in common]
    ib = [bvh.skeleton.index(n) for n in common]
    pa = world_positions(amc, end_sites=False)[:, ia]
    pb = world_positions(bvh, end_sites=False)[:, ib]
    keys = slice(None, None, 4)
    s, r, t = similarity(pa[keys].reshape(-1, 3), pb[keys].reshape(-1, 3))
    assert abs(s / (INCH_CM / CMU_LENGTH_UNIT) - 1) < 1e-6
    assert np.rad2deg(Rotation.from_matrix(r).magnitude()) < 1e-4
    assert np.abs(t).max() < 1e-3  # position channels replace the root OFFSET (6.9 97.4 -152)
    fit = s * pa @ r.T + t
    err = np.linalg.norm(fit - pb, axis=2)
    height = np.ptp(pb[..., 1])
    assert err[keys].max() < 1e-5 * height
    assert np.sqrt((err[keys] ** 2).mean()) < 1e-3
    between = np.ones(len(err), bool)
    between[keys] = False
    assert err[between].max() > 100 * err[keys].max()  # the exporter's in-between frames
