"""ASF/AMC reader and writer: mapping onto the model, exact round trips, CRLF, FK sanity."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import SAMPLES, SHARED, SUBJECT16, needs_shared
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from mocapgeo.body.kinematics import point_names, world_positions
from mocapgeo.errors import MocapError
from mocapgeo.io import load, load_skeleton, read_text
from mocapgeo.io.amc import DEFAULT_FRAME_TIME, read_amc, write_amc
from mocapgeo.io.asf import read_asf, write_asf

SAMPLE_AMCS = ["16_01.amc", "16_15.amc", "16_35.amc"]
SUBJECT16_AMCS = sorted(p.name for p in SUBJECT16.glob("*.amc")) if SUBJECT16.is_dir() else []


@pytest.fixture(scope="module")
def skel():
    return load_skeleton(str(SAMPLES / "16.asf"))


@pytest.fixture(scope="module")
def subject16_asf(shared):
    return load_skeleton(str(SUBJECT16 / "16.asf"))


@pytest.fixture(scope="module")
def walk(skel):
    return read_amc(read_text(str(SAMPLES / "16_15.amc")), skel, "16_15.amc")


def same_skeleton(a, b) -> bool:
    """Same joints (names, parents, offsets, axes, euler, end sites) and channels."""
    if not a.same_layout(b) or a.angle_unit != b.angle_unit:
        return False
    for x, y in zip(a.joints, b.joints):
        if not (np.array_equal(x.offset, y.offset) and np.array_equal(x.axis, y.axis)
                and x.channels == y.channels
                and (x.end_site is None) == (y.end_site is None)
                and (x.end_site is None or np.array_equal(x.end_site, y.end_site))):
            return False
    return True


def assert_round_trip(motion, asf):
    """AMC -> text -> AMC (against the ASF ``asf``) gives the same float64 values, bone order
    and hierarchy; the writer is deterministic and idempotent."""
    text = write_amc(motion)
    back = read_amc(text, asf, "written.amc")
    assert np.array_equal(back.frames, motion.frames)
    for key in ("amc_order", "amc_first_frame", "amc_header", "hierarchy"):
        assert back.skeleton.meta[key] == motion.skeleton.meta[key]
    assert same_skeleton(back.skeleton, motion.skeleton)
    assert write_amc(back) == text
    return text


# -- mapping onto the model ---------------------------------------------------------------------
def test_asf_maps_onto_the_model(skel):
    names = skel.names
    assert names[0] == "root" and len(names) == 31 and skel.source_format == "asf"
    assert skel.angle_unit == "deg" and skel.n_channels == 62
    for i, j in enumerate(skel.joints[1:], 1):
        assert j.parent < i
    bones = {b["name"]: b for b in skel.meta["bones"]}
    lhip, lfemur = skel.joints[skel.index("lhipjoint")], skel.joints[skel.index("lfemur")]
    assert np.array_equal(lhip.offset, np.zeros(3))  # children of the root start at it
    expected = np.asarray(bones["lhipjoint"]["direction"]) * bones["lhipjoint"]["length"]
    assert np.array_equal(lfemur.offset, expected)  # parent bone's direction * length
    assert lhip.channels == () and lhip.end_site is None
    toes = skel.joints[skel.index("ltoes")]
    assert np.array_equal(toes.end_site,
                          np.asarray(bones["ltoes"]["direction"]) * bones["ltoes"]["length"])
    assert lfemur.euler == "xyz" and skel.joints[skel.index("lfoot")].euler == "xz"
    assert skel.joints[skel.index("ltibia")].euler == "x"
    assert skel.joints[skel.index("lclavicle")].euler == "yz"
    # axis "0 0 20 XYZ" is a 20 degree turn about z
    assert np.allclose(lfemur.axis, Rotation.from_euler("z", 20, degrees=True).as_matrix())
    # axis "180 -30 -90 XYZ" = Rz(-90) Ry(-30) Rx(180) (extrinsic xyz)
    hum = skel.joints[skel.index("lhumerus")].axis
    rz, ry, rx = (Rotation.from_euler(a, v, degrees=True).as_matrix()
                  for a, v in (("z", -90), ("y", -30), ("x", 180)))
    assert np.allclose(hum, rz @ ry @ rx)
    root = skel.joints[0]
    assert root.euler == "xyz" and np.array_equal(root.axis, np.eye(3))
    assert [(c.kind, c.axis) for c in (skel.channels[k] for k in root.channels)] == [
        ("position", "x"), ("position", "y"), ("position", "z"),
        ("rotation", "x"), ("rotation", "y"), ("rotation", "z")]
    assert set(skel.columns("joint_translation")) == set()


def test_amc_columns_follow_the_file(walk):
    sk = walk.skeleton
    assert walk.n_frames == 471 and walk.frame_time == DEFAULT_FRAME_TIME
    assert sk.meta["amc_order"][:3] == ("root", "lowerback", "upperback")
    assert sk.meta["amc_first_frame"] == 1
    first = [line.split() for line in read_text(str(SAMPLES / "16_15.amc")).split("\n")[4:33]]
    values = [float(v) for row in first for v in row[1:]]
    assert np.array_equal(walk.frames[0], values)  # columns in AMC line and dof order
    # every column belongs to exactly one joint, and joint.channels point back at it
    cols = sorted(c for j in sk.joints for c in j.channels)
    assert cols == list(range(sk.n_channels))
    for i, j in enumerate(sk.joints):
        assert all(sk.channels[c].joint == i for c in j.channels)
    assert not walk.frames.flags.writeable


def test_frame_time_and_source(skel):
    m = read_amc(read_text(str(SAMPLES / "16_01.amc")), skel, "x.amc", frame_time=1 / 60)
    assert m.frame_time == 1 / 60 and m.source == "x.amc"


def test_walk_looks_like_a_human_walking(walk):
    """FK: feet near the floor, head on top, bone lengths constant, the root travels."""
    p = world_positions(walk)
    names = point_names(walk.skeleton)
    ix = {n: i for i, n in enumerate(names)}
    height = np.ptp(p[:, :, 1], axis=1)
    lowest = np.minimum(p[:, ix["ltoes/end"], 1], p[:, ix["rtoes/end"], 1])
    assert np.all(lowest < 0.1 * height)  # a foot on the ground in every frame
    assert np.all(p[:, ix["head/end"], 1] > p[:, ix["thorax"], 1])
    assert np.all(p[:, ix["thorax"], 1] > p[:, ix["root"], 1])
    assert np.all(p[:, ix["root"], 1] > p[:, ix["ltibia"], 1])
    assert np.linalg.norm(p[-1, 0] - p[0, 0]) > 2 * np.median(height)  # walks away
    sk = walk.skeleton
    for i, j in enumerate(sk.joints[1:], 1):
        d = np.linalg.norm(p[:, i] - p[:, j.parent], axis=1)
        assert np.allclose(d, np.linalg.norm(j.offset), atol=1e-9)


# -- round trips --------------------------------------------------------------------------------
@pytest.mark.parametrize("name", SAMPLE_AMCS)
def test_sample_round_trip(name, skel):
    m = read_amc(read_text(str(SAMPLES / name)), skel, name)
    text = assert_round_trip(m, skel)
    lines = text.split("\n")
    assert lines[1:4] == [":FULLY-SPECIFIED", ":DEGREES", "1"] and text.endswith("\n")
    assert "\r" not in text
    values = [tok for line in lines[3:] for tok in line.split()[1:]]
    assert all(set(v) <= set("0123456789.-") for v in values)  # positional, finite


@needs_shared
@pytest.mark.parametrize("name", SUBJECT16_AMCS)
def test_subject16_round_trip(name, subject16_asf):
    m = load(str(SUBJECT16 / name), asf=subject16_asf)
    assert m.n_frames > 0
    assert_round_trip(m, subject16_asf)


@needs_shared
def test_crlf_parses_like_lf():
    crlf = SHARED / "cmu" / "crlf"
    raw_asf = (crlf / "16.asf").read_bytes().decode()
    raw_amc = (crlf / "16_15.amc").read_bytes().decode()
    assert "\r\n" in raw_asf and "\r\n" in raw_amc
    lf = load(str(SUBJECT16 / "16_15.amc"))
    for text_asf, text_amc in ((raw_asf, raw_amc),  # the raw text, \r and all
                               (read_text(str(crlf / "16.asf")),
                                read_text(str(crlf / "16_15.amc")))):
        sk = read_asf(text_asf, str(crlf / "16.asf"))
        m = read_amc(text_amc, sk, str(crlf / "16_15.amc"))
        assert np.array_equal(m.frames, lf.frames)
        assert same_skeleton(m.skeleton, lf.skeleton)
        meta = {k: v for k, v in m.skeleton.meta.items() if k != "asf_path"}
        assert meta == {k: v for k, v in lf.skeleton.meta.items() if k != "asf_path"}
    assert load(str(crlf / "16_15.amc")).frames.tobytes() == lf.frames.tobytes()


def test_asf_round_trip(skel):
    text = write_asf(skel)
    back = read_asf(text, "written.asf")
    assert same_skeleton(back, skel)
    strip = ("asf_path",)
    assert ({k: v for k, v in back.meta.items() if k not in strip}
            == {k: v for k, v in skel.meta.items() if k not in strip})
    assert write_asf(back) == text


def test_asf_infinite_limits_round_trip():
    text = read_text(str(SAMPLES / "16.asf")).replace("limits (-160.0 20.0)", "limits (-inf inf)")
    sk = read_asf(text)
    lfemur = next(b for b in sk.meta["bones"] if b["name"] == "lfemur")
    assert lfemur["limits"][0] == (-np.inf, np.inf)
    assert read_asf(write_asf(sk)).meta["bones"] == sk.meta["bones"]


def test_radians_and_first_frame_are_kept(skel):
    text = read_text(str(SAMPLES / "16_15.amc"))
    head, body = text.split(":DEGREES\n")
    frames = body.split("\n")
    # renumber from 7 and switch to radians
    per = 1 + 29
    for k in range(0, len(frames) - 1, per):
        frames[k] = str(7 + k // per)
    m = read_amc(head + ":RADIANS\n" + "\n".join(frames), skel)
    assert m.skeleton.angle_unit == "rad" and m.skeleton.meta["amc_first_frame"] == 7
    out = write_amc(m)
    assert ":RADIANS\n7\n" in out
    assert np.array_equal(read_amc(out, skel).frames, m.frames)
    assert np.allclose(m.angles(unwrap=False), m.frames[:, m.skeleton.rotation_columns()])


def test_unit_defaults_to_the_asf(skel):
    text = read_text(str(SAMPLES / "16_15.amc")).replace(":DEGREES\n", "")
    assert read_amc(text, skel).skeleton.angle_unit == "deg"
    rad = read_asf(read_text(str(SAMPLES / "16.asf")).replace("angle deg", "angle rad"))
    assert rad.angle_unit == "rad"
    m = read_amc(text, rad)
    assert m.skeleton.angle_unit == "rad" and ":RADIANS" in write_amc(m)


def test_bone_order_may_change_between_frames(skel, walk):
    lines = read_text(str(SAMPLES / "16_15.amc")).split("\n")
    k = 4 + 30  # frame 2's root line
    lines[k], lines[k + 1] = lines[k + 1], lines[k]
    m = read_amc("\n".join(lines), skel)
    assert np.array_equal(m.frames, walk.frames)


def test_write_refuses_a_bvh_skeleton(walk):
    from dataclasses import replace

    from mocapgeo.body.model import Motion

    bvh_like = Motion(replace(walk.skeleton, source_format="bvh"), walk.frames, walk.frame_time)
    with pytest.raises(MocapError, match="ASF"):
        write_amc(bvh_like)
    with pytest.raises(MocapError, match="ASF"):
        write_asf(bvh_like.skeleton)


@settings(deadline=None, max_examples=40)
@given(st.data())
def test_any_finite_values_round_trip_exactly(walk, data):
    """Random float64 values (tiny, huge, negative zero, subnormal) survive AMC text exactly."""
    n = data.draw(st.integers(1, 3))
    floats = st.floats(allow_nan=False, allow_infinity=False, width=64)
    flat = data.draw(st.lists(floats, min_size=n * walk.skeleton.n_channels,
                              max_size=n * walk.skeleton.n_channels))
    m = walk.with_frames(np.asarray(flat).reshape(n, -1))
    back = read_amc(write_amc(m), walk.skeleton)
    assert np.array_equal(back.frames, m.frames)
