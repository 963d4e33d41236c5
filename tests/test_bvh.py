"""BVH reader and writer: real files from several tools, round trips, FK, strictness, damage."""

from __future__ import annotations

import re

import numpy as np
import pytest
from conftest import SAMPLES, SHARED, needs_shared
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from mocapgeo.body.convert import to_bvh
from mocapgeo.body.kinematics import skeleton_height, world_positions
from mocapgeo.body.model import Channel, Joint, Motion, Skeleton
from mocapgeo.errors import MocapError
from mocapgeo.io import load, read_text
from mocapgeo.io.bvh import MAX_INDENT, format_rows, read_bvh, write_bvh
from mocapgeo.io.numbers import fmt, fmt_row

BVH_DIR = SHARED / "bvh"
#: every shared BVH: (path under bvh/, joints, frames, fps) as the data README describes them
SHARED_BVHS = [
    ("bvh-python/test_freebvh.bvh", 55, 69, 30),
    ("bvh-python/test_mocapbank.bvh", 19, 455, 30),
    ("bvhio/example.bvh", 18, 2, 30),
    ("bvhtoolbox-sdist/test_freebvh_crlf.bvh", 55, 69, 30),
    ("cmu-imusim-motionbuilder/16_15.bvh", 29, 471, 120),
    ("cmu-imusim-motionbuilder/walk.bvh", 9, 471, 120),
    ("fairmotion-synthetic/pfnn_hierarchy.bvh", 31, 60, 30),
    ("fairmotion-synthetic/sinusoidal.bvh", 4, 120, 60),
    ("mixamo/Joe_Walk-In-Circle.bvh", 65, 753, 60),
    ("pymo/AV_8Walk_Meredith_HVHA_Rep1.bvh", 23, 1064, 120),
]
REL_FK = 1e-9

SMALL = """HIERARCHY
ROOT Hips
{
  OFFSET 1 2 3
  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
  JOINT Spine
  {
    OFFSET 0 5 0
    CHANNELS 3 Zrotation Xrotation Yrotation
    End Site
    {
      OFFSET 0 4 0
    }
  }
  JOINT Leg
  {
    OFFSET 2 -1 0
    CHANNELS 3 Xrotation Yrotation Zrotation
    End Site
    {
      OFFSET 0 -6 0
    }
  }
}
MOTION
Frames: 2
Frame Time: 0.04
0 10 0 0 0 0 10 20 30 40 50 60
1 10 0 90 45 -30 0.5 -1e-3 2 3 4 5
"""


def sample_bvh_text(frames: int = 12) -> str:
    """A BVH of a shipped sample (16_15.amc converted), a few frames: always present."""
    m = load(str(SAMPLES / "16_15.amc"))
    return write_bvh(m.with_frames(m.frames[:frames]))


def read(text: str) -> object:
    return read_bvh(text, "t.bvh")


def same_hierarchy(a, b) -> bool:
    if not a.same_layout(b):
        return False
    for x, y in zip(a.joints, b.joints):
        if not np.array_equal(x.offset, y.offset) or x.channels != y.channels:
            return False
        if (x.end_site is None) != (y.end_site is None):
            return False
        if x.end_site is not None and not np.array_equal(x.end_site, y.end_site):
            return False
    return True


def fk_points(motion, ends_of):
    """Joint positions plus the end sites that skeleton ``ends_of`` has (by joint name)."""
    rots_pos = world_positions(motion, end_sites=False)
    names = motion.skeleton.names
    from mocapgeo.body.kinematics import world_transforms

    rots, pos = world_transforms(motion)
    ends = []
    for j in ends_of.joints:
        if j.end_site is not None:
            i = names.index(j.name)
            ends.append(pos[:, i] + rots[i].apply(np.array(j.end_site)))
    return np.concatenate([rots_pos] + [e[:, None] for e in ends], axis=1)


def assert_round_trip(m):
    """read(write(m)) is the normalised form of m exactly and has m's world positions."""
    text = write_bvh(m)
    back = read(text)
    norm = to_bvh(m)
    assert same_hierarchy(back.skeleton, norm.skeleton)
    assert np.array_equal(back.frames, norm.frames)
    assert back.frame_time == m.frame_time
    assert write_bvh(back) == text  # idempotent, deterministic
    h = skeleton_height(m.skeleton) or 1.0
    a = fk_points(m, m.skeleton)
    b = fk_points(back, m.skeleton)
    assert np.abs(a - b).max() <= REL_FK * h
    assert text.endswith("\n") and "\r" not in text
    return back


# -- real files ---------------------------------------------------------------------------------
@needs_shared
@pytest.mark.parametrize("rel,joints,frames,fps", SHARED_BVHS, ids=[r[0] for r in SHARED_BVHS])
def test_shared_bvh_reads_and_round_trips(rel, joints, frames, fps):
    m = load(str(BVH_DIR / rel))
    sk = m.skeleton
    assert len(sk.joints) == joints and m.n_frames == frames
    assert round(m.fps) == fps and sk.source_format == "bvh" and sk.angle_unit == "deg"
    assert sk.joints[0].parent == -1
    text = read_text(str(BVH_DIR / rel))
    declared = sum(int(x) for x in re.findall(r"CHANNELS\s+(\d+)", text))
    assert sk.n_channels == declared
    back = assert_round_trip(m)
    # the hierarchy's names, parents and rotation orders are kept
    assert back.skeleton.names == sk.names
    assert [j.parent for j in back.skeleton.joints] == [j.parent for j in sk.joints]
    assert [j.euler for j in back.skeleton.joints] == [j.euler for j in sk.joints]


@needs_shared
def test_crlf_copy_reads_exactly_like_the_lf_copy():
    a = load(str(BVH_DIR / "bvh-python/test_freebvh.bvh"))
    b = load(str(BVH_DIR / "bvhtoolbox-sdist/test_freebvh_crlf.bvh"))
    assert same_hierarchy(a.skeleton, b.skeleton) and np.array_equal(a.frames, b.frames)
    assert write_bvh(a) == write_bvh(b)


@needs_shared
def test_leaf_without_end_site_gets_its_incoming_bone():
    m = load(str(BVH_DIR / "fairmotion-synthetic/sinusoidal.bvh"))
    assert all(j.end_site is None for j in m.skeleton.joints)
    back = read(write_bvh(m))
    leaf = back.skeleton.joints[-1]
    assert np.array_equal(leaf.end_site, m.skeleton.joints[-1].offset)
    assert [j.end_site is None for j in back.skeleton.joints] == [True, True, True, False]


def test_sample_conversion_round_trips():
    assert_round_trip(read(sample_bvh_text()))


# -- semantics ------------------------------------------------------------------------------------
def test_small_file_values_and_layout():
    m = read(SMALL)
    sk = m.skeleton
    assert sk.names == ["Hips", "Spine", "Leg"] and [j.euler for j in sk.joints] == [
        "ZXY", "ZXY", "XYZ"]
    assert m.frame_time == 0.04 and m.frames[1, 7] == -1e-3
    p = world_positions(m, end_sites=False)
    # position channels replace the root OFFSET (1 2 3)
    assert np.allclose(p[0, 0], [0, 10, 0]) and np.allclose(p[1, 0], [1, 10, 0])
    assert np.allclose(p[0, 1], [0, 15, 0])
    text = write_bvh(m)
    assert "OFFSET 0 0 0\n" in text.split("JOINT")[0]
    assert "Frame Time: 0.04\n" in text and "-0.001" in text and "e-" not in text
    assert_round_trip(m)


def test_liberal_layout_reads_the_same():
    ref = read(SMALL)
    messy = SMALL.replace("\n", "  \r\n").replace("  OFFSET", "\t\tOFFSET\t")
    messy = messy.replace("HIERARCHY", "hierarchy\n\n").replace("End Site", "end site")
    messy = messy.replace("JOINT Spine\r\n  {", "JOINT Spine {").replace("Frames: 2", "Frames:\t2")
    messy = messy.replace("Frame Time: 0.04", "Frame Time:   0.04").replace(
        "0 10 0 0", "\n0   10\t0 0") + "\n\n"
    m = read(messy)
    assert same_hierarchy(m.skeleton, ref.skeleton) and np.array_equal(m.frames, ref.frames)


def _with_positions(text: str, joint_line: str, channels: str) -> str:
    return text.replace(joint_line, channels, 1)


def test_position_channels_on_other_joints_and_partial_channels():
    # Spine gets a varying Yposition, Leg a constant Xposition; root only Yposition + 2 rotations
    text = (SMALL.replace("CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation",
                          "CHANNELS 3 Yposition Zrotation Xrotation")
            .replace("CHANNELS 3 Zrotation Xrotation Yrotation",
                     "CHANNELS 4 Yposition Zrotation Xrotation Yrotation")
            .replace("CHANNELS 3 Xrotation Yrotation Zrotation", "CHANNELS 2 Xposition Zrotation"))
    text = text.replace("0 10 0 0 0 0 10 20 30 40 50 60", "10 5 6 7 8 9 1 1 0")
    text = text.replace("1 10 0 90 45 -30 0.5 -1e-3 2 3 4 5", "11 -5 3 4 9 10 1 1 3")
    m = read(text)
    sk = m.skeleton
    assert [len(j.channels) for j in sk.joints] == [3, 4, 2]
    p = world_positions(m, end_sites=False)
    assert np.allclose(p[:, 0], [[1, 10, 3], [1, 11, 3]])  # missing axes keep the OFFSET
    back = assert_round_trip(m)
    j = back.skeleton.joints
    assert len(j[0].channels) == 6 and np.array_equal(j[0].offset, np.zeros(3))
    assert len(j[1].channels) == 6 and np.array_equal(j[1].offset, np.zeros(3))  # varies
    assert len(j[2].channels) == 3 and np.array_equal(j[2].offset, [1, -1, 0])  # constant
    assert j[0].euler == "ZYX" and j[2].euler == "ZXY"


def test_rotations_before_positions_are_reordered_exactly():
    text = SMALL.replace("CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation",
                         "CHANNELS 6 Yrotation Xposition Zrotation Yposition Xrotation Zposition")
    m = read(text)
    assert m.skeleton.joints[0].euler == "YZX"
    back = assert_round_trip(m)
    assert back.skeleton.joints[0].euler == "YZX"
    assert np.array_equal(back.frames[:, :6], m.frames[:, [1, 3, 5, 0, 2, 4]])


def test_joint_without_channels_and_zero_offset_leaf():
    text = SMALL.replace("CHANNELS 3 Xrotation Yrotation Zrotation", "CHANNELS 0").replace(
        " 40 50 60", "").replace(" 3 4 5\n", "\n")
    text = text.replace("    End Site\n    {\n      OFFSET 0 -6 0\n    }\n", "").replace(
        "OFFSET 2 -1 0", "OFFSET 0 0 0")
    m = read(text)
    back = assert_round_trip(m)
    leg = back.skeleton.joints[2]
    assert len(leg.channels) == 3 and leg.end_site is not None and leg.end_site[1] > 0


def test_joints_not_in_file_order_are_written_depth_first():
    # breadth-first joint order: Hips, Spine, Leg, Head (Head is Spine's child)
    sk = Skeleton((Joint("Hips", -1, [0, 1, 0], (0, 1, 2, 3, 4, 5), "ZXY"),
                   Joint("Spine", 0, [0, 2, 0], (6, 7, 8), "XYZ"),
                   Joint("Leg", 0, [1, -1, 0], (9,), "X", end_site=[0, -3, 0]),
                   Joint("Head", 1, [0, 1, 0], (10, 11), "YZ", end_site=[0, 1, 0])),
                  tuple([Channel(0, "position", a) for a in "xyz"]
                        + [Channel(0, "rotation", a) for a in "zxy"]
                        + [Channel(1, "rotation", a) for a in "xyz"]
                        + [Channel(2, "rotation", "x"), Channel(3, "rotation", "y"),
                           Channel(3, "rotation", "z")]))
    rng = np.random.default_rng(3)
    m = Motion(sk, rng.uniform(-90, 90, (5, 12)), 0.1)
    back = read(write_bvh(m))
    assert back.skeleton.names == ["Hips", "Spine", "Head", "Leg"]
    perm = [sk.names.index(n) for n in back.skeleton.names]
    a = world_positions(m, end_sites=False)[:, perm]
    assert np.abs(a - world_positions(back, end_sites=False)).max() < 1e-12


def test_deep_hierarchy_has_no_recursion_limit():
    depth = 3000
    text = ["HIERARCHY"]
    for k in range(depth):
        text += [("ROOT" if k == 0 else "JOINT") + f" j{k}", "{", "OFFSET 0 1 0",
                 "CHANNELS 1 Zrotation"]
    text += ["}"] * depth + ["MOTION", "Frames: 1", "Frame Time: 1", " ".join(["1"] * depth)]
    m = read("\n".join(text))
    assert len(m.skeleton.joints) == depth
    written = write_bvh(m)
    back = read(written)
    assert back.skeleton.names == m.skeleton.names
    assert [j.parent for j in back.skeleton.joints] == [j.parent for j in m.skeleton.joints]
    # indentation stops growing (the text stays linear in the joints); braces still nest
    tabs = max(len(line) - len(line.lstrip("\t")) for line in written.splitlines())
    assert tabs == MAX_INDENT + 2                  # End Site OFFSET under the deepest joint


# -- strictness -----------------------------------------------------------------------------------
def _damage(old: str, new: str, count: int = 1) -> str:
    assert old in SMALL, old
    return SMALL.replace(old, new, count)


BAD = [
    ("", "empty file", None),
    ("   \n\n", "empty file", None),
    (_damage("HIERARCHY", "HIERARCHIE"), "not a BVH file", 1),
    (SMALL[:SMALL.index("MOTION")], "truncated", 24),
    (SMALL[:SMALL.index("  JOINT Leg")], "truncated", 14),
    (_damage("CHANNELS 3 Zrotation", "CHANNELS 4 Zrotation"), "CHANNELS says 4 but names 3", 9),
    (_damage("CHANNELS 3 Zrotation Xrotation Yrotation",
             "CHANNELS 3 Zrotation Xrotation Qrotation"), "unknown channel 'Qrotation'", 9),
    (_damage("CHANNELS 3 Zrotation Xrotation Yrotation",
             "CHANNELS 3 Zrotation Xrotation Zrotation"), "given twice", 9),
    (_damage("10 20 30 40 50 60", "10 20 30 40 50"), "row too short", 28),
    (_damage("10 20 30 40 50 60", "10 20 30 40 50 60 70"), "row too long", 28),
    (_damage("Frames: 2", "Frames: 3"), "truncated: Frames: says 3 but only 2", 26),
    (_damage("Frames: 2", "Frames: 1"), "Frames: says 1 but 2 rows", 26),
    (_damage("Frames: 2", "Frames: 0"), "holds no motion", 26),
    (_damage("Frames: 2", "Frames: two"), "not a whole number", 26),
    (_damage("0.5 -1e-3", "0.5 abc"), "'abc' is not a number", 29),
    (_damage("0.5 -1e-3", "0.5 nan"), "not a finite number", 29),
    (_damage("0.5 -1e-3", "0.5 -inf"), "not a finite number", 29),
    (_damage("0.5 -1e-3", "0.5 1e999"), "overflows", 29),
    (_damage("0.5 -1e-3", "0.5 1,5"), "not a number", 29),
    (_damage("  JOINT Leg\n  {", "  JOINT Leg\n"), "expected '{'", 17),
    (SMALL.replace("}\nMOTION", "MOTION"), "MOTION inside joint 'Hips'", 24),
    (SMALL.replace("}\nMOTION", "}\n}\nMOTION"), "expected MOTION", 25),
    (_damage("JOINT Leg", "JOINT Spine"), "duplicate joint name 'Spine'", 15),
    (_damage("OFFSET 0 5 0", "OFFSET 0 5"), "OFFSET needs 3 numbers", 8),
    (_damage("OFFSET 0 5 0", "OFSET 0 5 0"), "unknown keyword 'OFSET'", 8),
    (_damage("OFFSET 0 5 0", "OFFSET 0 five 0"), "'five' is not a number", 8),
    (_damage("Frame Time: 0.04", "Frame Time: 0"), "must be positive", 27),
    (_damage("Frame Time: 0.04", "Frame Time: -0.04"), "must be positive", 27),
    (_damage("Frame Time: 0.04", "Frame Time: fast"), "not a number", 27),
    (_damage("Frame Time: 0.04", "FrameTime 0.04"), "expected 'Frame Time", 27),
    (_damage("Frame Time: 0.04\n", ""), "expected 'Frame Time", 27),
    (_damage("ROOT Hips", "ROOT"), "ROOT without a name", 2),
    (_damage("}\nMOTION", "}\nROOT Other\n{\n}\nMOTION"), "a second ROOT", 25),
    (_damage("  OFFSET 1 2 3\n", ""), "has no OFFSET", 5),
    (_damage("      OFFSET 0 4 0", "      CHANNELS 0"), "only an OFFSET", 12),
]


@pytest.mark.parametrize("text,message,line", BAD, ids=[b[1] for b in BAD])
def test_bad_input_is_one_clear_error(text, message, line):
    with pytest.raises(MocapError) as info:
        read(text)
    err = info.value
    assert message in err.message, err.message
    assert err.path == "t.bvh" and err.line == line, str(err)
    assert str(err).startswith("t.bvh:") and "\n" not in str(err)


# -- damaged real files: only MocapError escapes -------------------------------------------------
def _damaged_texts():
    base = [sample_bvh_text(6)]
    if (BVH_DIR / "bvhio/example.bvh").is_file():
        base.append(read_text(str(BVH_DIR / "bvhio/example.bvh")))
        base.append(read_text(str(BVH_DIR / "fairmotion-synthetic/sinusoidal.bvh"))[:6000])
    return base


_TEXTS = _damaged_texts()
_GARBAGE = st.sampled_from(["", " ", "\n", "{", "}", "nan", "x", "-", "1e999", "JOINT", "End",
                            "OFFSET", "CHANNELS 3", "\t", "Frames:", "0.5", "\r", "é", "1.2.3",
                            "²", "١", "1_0"])


@st.composite
def damaged(draw):
    text = draw(st.sampled_from(_TEXTS))
    for _ in range(draw(st.integers(1, 3))):
        kind = draw(st.sampled_from(["cut", "insert", "delete_line", "dup_line", "replace"]))
        n = len(text)
        at = draw(st.integers(0, max(n - 1, 0)))
        if kind == "cut":
            text = text[:at]
        elif kind == "insert":
            text = text[:at] + draw(_GARBAGE) + text[at:]
        elif kind == "replace":
            end = min(n, at + draw(st.integers(1, 8)))
            text = text[:at] + draw(_GARBAGE) + text[end:]
        else:
            lines = text.split("\n")
            k = draw(st.integers(0, max(len(lines) - 1, 0)))
            if kind == "delete_line":
                del lines[k]
            else:
                lines.insert(k, lines[k])
            text = "\n".join(lines)
    return text


@settings(deadline=None, max_examples=300, suppress_health_check=[HealthCheck.too_slow])
@given(damaged())
def test_damaged_bvh_raises_only_mocap_error(text):
    try:
        m = read(text)
    except MocapError as e:
        assert e.path == "t.bvh" and "\n" not in str(e)
        return
    assert np.isfinite(m.frames).all() and m.n_frames >= 1
    assert read(write_bvh(m)).n_frames == m.n_frames


# -- writer numbers -------------------------------------------------------------------------------
@settings(deadline=None, max_examples=200)
@given(st.lists(st.floats(allow_nan=False, allow_infinity=False, width=64), min_size=1,
                max_size=12))
def test_format_rows_is_fmt(values):
    row = np.array(values)
    assert format_rows(row[None, :]) == fmt_row(row) + "\n"
    assert np.array_equal(np.array([float(t) for t in format_rows(row[None]).split()]), row)


def test_format_rows_edge_values():
    v = np.array([[0.0, -0.0, 1.0, -1.0, 10.0, 1e-5, -2.5e-7, 1e16, 123456789012.0, 0.1, -0.05]])
    assert format_rows(v) == fmt_row(v[0]) + "\n"
    assert " ".join(fmt(x) for x in v[0]) == format_rows(v).strip()
    with pytest.raises(ValueError):
        format_rows(np.array([[1.0, np.nan]]))
