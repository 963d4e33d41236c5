"""Convention-free joint features (mocapgeo.body.features): rotation vectors of the local
rotations, invariant to the ASF axis C, continuous in time, equal to Euler angles about one axis."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from conftest import SAMPLES, SHARED, SUBJECT16, needs_shared
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from mocapgeo.body import features as ft
from mocapgeo.body.kinematics import local_rotations
from mocapgeo.body.model import Channel, Joint, Motion, Skeleton
from mocapgeo.io import load

#: frames of the sample take used by the property tests (keeps them quick)
FRAMES = 120
#: tolerance of "exactly equal" for features recomputed through another axis (radians)
EXACT = 1e-9
#: largest axis turn for which re-expressed channels must stay continuous (degrees)
MAX_CALIBRATION_TURN_DEG = 30.0
SEQUENCES = ("xyz", "zxy", "yxz", "XYZ", "ZXY", "ZYX", "zxz", "YXY")

unit_floats = st.floats(-1.0, 1.0, allow_nan=False)
vectors = st.tuples(unit_floats, unit_floats, unit_floats).filter(
    lambda v: np.linalg.norm(v) > 1e-3)


@pytest.fixture(scope="module")
def walk() -> Motion:
    m = load(str(SAMPLES / "16_15.amc"))
    return m.with_frames(m.frames[:FRAMES])


def _three_dof(skeleton: Skeleton) -> list[int]:
    return [i for i in ft.feature_joints(skeleton) if len(skeleton.joints[i].channels) == 3]


def _with_axis(motion: Motion, joint: int, axis: np.ndarray) -> Motion:
    """``motion`` with ``joint``'s axis C replaced and its Euler channels re-expressed so that
    the local rotation C E C^-1 stays the same."""
    sk = motion.skeleton
    j = sk.joints[joint]
    cols = list(j.channels)
    angles = ft.joint_channels(local_rotations(motion, joint), j.euler, axis,
                             reference=motion.angles(cols, unwrap=False))
    joints = list(sk.joints)
    joints[joint] = replace(j, axis=axis)
    moved = replace(motion, skeleton=replace(sk, joints=tuple(joints)))
    return moved.with_angles(cols, angles)


def _chain(euler: str, axis=None) -> Skeleton:
    """A root without channels and one joint with rotation channels in ``euler``."""
    n = len(euler)
    return Skeleton(
        (Joint("root", -1, np.zeros(3)),
         Joint("j", 0, np.zeros(3), channels=tuple(range(n)), euler=euler,
               axis=np.eye(3) if axis is None else axis, end_site=np.ones(3))),
        tuple(Channel(1, "rotation", a.lower()) for a in euler), angle_unit="rad")


def _smooth_path(rng, frames: int, start_angle: float, step: float) -> Rotation:
    """``frames`` rotations: a random start of angle ``start_angle`` turned a little (``step``
    radians at most) each frame about a slowly changing random axis."""
    start = Rotation.from_rotvec(start_angle * _unit(rng.normal(size=3)))
    axes = np.cumsum(rng.normal(size=(frames, 3)) * 0.1, axis=0) + rng.normal(size=3)
    steps = Rotation.from_rotvec(step * axes / np.linalg.norm(axes, axis=1)[:, None])
    out = [start]
    for k in range(1, frames):
        out.append(steps[k] * out[-1])
    return Rotation.concatenate(out)


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v)


# -- invariance -----------------------------------------------------------------------------------

@settings(deadline=None, max_examples=25)
@given(vec=vectors, angle=st.floats(np.deg2rad(1.0), np.pi * 0.95), pick=st.integers(0, 100))
def test_features_invariant_to_the_axis_of_a_joint(walk, vec, angle, pick):
    joints = _three_dof(walk.skeleton)
    joint = joints[pick % len(joints)]
    old = Rotation.from_matrix(walk.skeleton.joints[joint].axis)
    axis = (old * Rotation.from_rotvec(angle * _unit(np.array(vec)))).as_matrix()
    moved = _with_axis(walk, joint, axis)
    assert not np.allclose(moved.frames, walk.frames)  # the channels did change ...
    np.testing.assert_allclose(ft.joint_rotation_vectors(moved),
                               ft.joint_rotation_vectors(walk), rtol=0, atol=EXACT)
    # ... and for turns of a calibration's size (the proxy's 10-30 degrees) the re-expressed
    # channels are as continuous as the file's (larger turns may pass near gimbal lock)
    if angle <= np.deg2rad(MAX_CALIBRATION_TURN_DEG):
        cols = list(walk.skeleton.joints[joint].channels)
        jump_old = np.abs(np.diff(walk.angles(cols), axis=0)).max()
        jump_new = np.abs(np.diff(moved.angles(cols), axis=0)).max()
        assert jump_new < 2 * jump_old


def _smooth_euler(rng, seq: str, frames: int) -> np.ndarray:
    """(frames, 3) radians: a smooth random Euler path whose middle angle keeps clear of
    gimbal lock (|b| < 1.2 for three distinct axes, 0.4 < b < 2.7 for repeated ones)."""
    e = np.cumsum(rng.uniform(-0.05, 0.05, (frames, 3)), axis=0) + rng.uniform(-3, 3, 3)
    distinct = len(set(seq.lower())) == 3
    lo, hi = (-1.2, 1.2) if distinct else (0.4, 2.7)
    b = e[:, 1] - e[0, 1]
    e[:, 1] = np.clip(b + rng.uniform(lo, hi), lo, hi)
    return e


@settings(deadline=None, max_examples=30)
@given(seq=st.sampled_from(SEQUENCES), vec=vectors, angle=st.floats(0.0, np.pi),
       seed=st.integers(0, 2 ** 32 - 1))
def test_euler_angles_invert_local_rotations(seq, vec, angle, seed):
    axis = Rotation.from_rotvec(angle * _unit(np.array(vec))).as_matrix()
    rng = np.random.default_rng(seed)
    e0 = _smooth_euler(rng, seq, 60)
    local = local_rotations(Motion(_chain(seq, axis), e0, 1 / 120), 1)
    # near a reference: exactly the angles the rotations were made from
    guess = e0 + rng.uniform(-0.3, 0.3, e0.shape)
    np.testing.assert_allclose(ft.joint_channels(local, seq, axis, reference=guess), e0,
                               rtol=0, atol=EXACT)
    # without one: continuous, on one branch, so the steps are the path's own
    e = ft.joint_channels(local, seq, axis)
    back = local_rotations(Motion(_chain(seq, axis), e, 1 / 120), 1)
    assert np.max((back.inv() * local).magnitude()) < EXACT
    np.testing.assert_allclose(np.abs(np.diff(e, axis=0)), np.abs(np.diff(e0, axis=0)),
                               rtol=0, atol=EXACT)


# -- continuity -----------------------------------------------------------------------------------

@settings(deadline=None, max_examples=30)
@given(seed=st.integers(0, 2 ** 32 - 1), start=st.floats(0.0, 3.1), step=st.floats(1e-3, 0.05))
def test_rotation_vectors_are_continuous_and_exact(seed, start, step):
    rng = np.random.default_rng(seed)
    path = _smooth_path(rng, 80, start, step)
    v = ft.rotation_vectors(path)
    assert v.shape == (80, 3)
    # the vector describes the rotation exactly ...
    assert np.max((Rotation.from_rotvec(v).inv() * path).magnitude()) < EXACT
    # ... and moves continuously (no 2 pi flips): a step of angle s moves it by O(s)
    # unless the path nears the identity of the other sheet (angle 2 pi), which 80 small
    # steps from angle <= 3.1 do not reach
    if np.linalg.norm(v, axis=1).max() < 1.9 * np.pi:
        assert np.abs(np.diff(v, axis=0)).max() < 30 * step


def test_rotation_through_pi_does_not_flip():
    theta = np.linspace(0.0, 1.8 * np.pi, 200)
    axis = _unit(np.array([1.0, -2.0, 0.5]))
    v = ft.rotation_vectors(Rotation.from_rotvec(np.outer(theta, axis)))
    np.testing.assert_allclose(v, np.outer(theta, axis), atol=1e-12)
    # scipy's own rotation vector jumps at pi: the feature must not
    assert np.abs(np.diff(Rotation.from_rotvec(np.outer(theta, axis)).as_rotvec(),
                          axis=0)).max() > np.pi


def test_empty_and_identity():
    assert ft.rotation_vectors(Rotation.identity(0)).shape == (0, 3)
    np.testing.assert_array_equal(ft.rotation_vectors(Rotation.identity(5)), np.zeros((5, 3)))


# -- equal to Euler angles about one axis ----------------------------------------------------------

@settings(deadline=None, max_examples=30)
@given(axis=st.sampled_from("xyz"),
       angles=st.lists(st.floats(-3.1, 3.1), min_size=2, max_size=30))
def test_single_axis_equals_its_euler_angle(axis, angles):
    m = Motion(_chain(axis), np.array(angles)[:, None], 1 / 120)
    v = ft.joint_rotation_vectors(m)
    expected = np.zeros((len(angles), 3))
    expected[:, "xyz".index(axis)] = angles
    # always the same rotation: the axis' component is the angle up to 2 pi (a jump of more
    # than pi between frames is continued on the quaternion's other sheet), the others are 0
    k = "xyz".index(axis)
    np.testing.assert_allclose(np.delete(v, k, axis=1), 0.0, atol=1e-12)
    wrapped = (v[:, k] - np.array(angles) + np.pi) % (2 * np.pi) - np.pi
    np.testing.assert_allclose(wrapped, 0.0, atol=1e-9)
    if np.abs(np.diff(angles)).max() < np.pi / 2:
        np.testing.assert_allclose(v, expected, atol=1e-9)


@settings(deadline=None, max_examples=30)
@given(seq=st.sampled_from(("xyz", "zxy", "XYZ", "ZXY", "YXZ")),
       e=st.tuples(*[st.floats(-0.02, 0.02)] * 3))
def test_small_rotations_match_euler_angles_to_first_order(seq, e):
    m = Motion(_chain(seq), np.array([e]), 1 / 120)
    v = ft.joint_rotation_vectors(m)[0]
    expected = np.zeros(3)
    for a, x in zip(seq.lower(), e):
        expected["xyz".index(a)] += x
    assert np.abs(v - expected).max() <= np.max(np.abs(e)) ** 2 + 1e-15


# -- real files -----------------------------------------------------------------------------------

@pytest.mark.parametrize("name", ["16_01.amc", "16_15.amc", "16_35.amc"])
def test_samples(name):
    m = load(str(SAMPLES / name))
    frames = m.frames.copy()
    joints = ft.feature_joints(m.skeleton)
    v = ft.joint_rotation_vectors(m)
    assert v.shape == (m.n_frames, 3 * len(joints))
    assert len(ft.feature_names(m.skeleton)) == v.shape[1]
    assert np.all(np.isfinite(v)) and np.linalg.norm(v.reshape(m.n_frames, -1, 3),
                                                     axis=2).max() < 2 * np.pi
    np.testing.assert_array_equal(m.frames, frames)
    for k, j in enumerate(joints):
        r = Rotation.from_rotvec(v[:, 3 * k:3 * k + 3])
        assert np.max((r.inv() * local_rotations(m, j)).magnitude()) < EXACT
    # a joint's feature moves between frames no more than its rotation does (continuity)
    for k, j in enumerate(joints):
        lr = local_rotations(m, j)
        step = (lr[1:] * lr[:-1].inv()).magnitude()
        move = np.linalg.norm(np.diff(v[:, 3 * k:3 * k + 3], axis=0), axis=1)
        assert np.all(move <= 2.0 * step + 1e-9)


def test_one_dof_joint_weighs_as_its_channel():
    m = load(str(SAMPLES / "16_35.amc"))
    sk = m.skeleton
    tibia = sk.index("ltibia")
    assert sk.joints[tibia].euler == "x"
    k = ft.feature_joints(sk).index(tibia)
    v = ft.joint_rotation_vectors(m)[:, 3 * k:3 * k + 3]
    angle = m.angles(list(sk.joints[tibia].channels))[:, 0]
    np.testing.assert_allclose(np.linalg.norm(np.diff(v, axis=0), axis=1),
                               np.abs(np.diff(angle)), atol=1e-9)


@needs_shared
def test_subject16_features_are_finite_and_continuous():
    for path in sorted(SUBJECT16.glob("16_*.amc"))[::6]:
        m = load(str(path))
        v = ft.joint_rotation_vectors(m)
        assert np.all(np.isfinite(v))
        assert np.linalg.norm(v.reshape(m.n_frames, -1, 3), axis=2).max() < 2 * np.pi


@needs_shared
def test_motionbuilder_bvh_matches_amc_where_the_bind_poses_agree():
    """The MotionBuilder BVH of 16_15 uses other conventions (ZXY channels, C = I): the spine,
    neck and clavicles, whose rest poses agree, get the AMC's features (to file rounding);
    arms and legs do not, since the BVH's rest pose hangs them differently (a bind-pose
    change, which no per-joint convention-free feature can undo)."""
    a = load(str(SUBJECT16 / "16_15.amc"))
    b = load(str(SHARED / "bvh" / "cmu-imusim-motionbuilder" / "16_15.bvh"))
    assert a.n_frames == b.n_frames
    agree = ("lowerback", "upperback", "thorax", "lowerneck", "upperneck", "head",
             "lclavicle", "rclavicle")
    for name in agree:
        va = ft.joint_rotation_vectors(a, [a.skeleton.index(name)])
        vb = ft.joint_rotation_vectors(b, [b.skeleton.index(name)])
        assert np.abs(va - vb).max() < 1e-3, name
    # the Euler channels themselves differ (another order): the features are what agrees
    ca = a.angles(list(a.skeleton.joints[a.skeleton.index("thorax")].channels))
    cb = b.angles(list(b.skeleton.joints[b.skeleton.index("thorax")].channels))
    assert np.abs(ca - cb).max() > 1e-2
