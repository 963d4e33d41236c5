"""Damaged ASF/AMC input: one clear MocapError ``path:line: what`` and never anything else."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import SAMPLES, SHARED, SUBJECT16, needs_shared
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from mocapgeo.body.kinematics import world_positions
from mocapgeo.errors import MocapError
from mocapgeo.io import load, read_text
from mocapgeo.io.amc import read_amc
from mocapgeo.io.asf import read_asf

ASF_TEXT = read_text(str(SAMPLES / "16.asf"))
AMC_LINES = read_text(str(SAMPLES / "16_15.amc")).split("\n")
#: header (3 lines) and the first four frames (30 lines each): small, so mutations hit often
AMC_TEXT = "\n".join(AMC_LINES[:3 + 4 * 30]) + "\n"
SKELETON = read_asf(ASF_TEXT, "16.asf")


def amc_error(text: str) -> MocapError:
    with pytest.raises(MocapError) as info:
        read_amc(text, SKELETON, "t.amc")
    assert info.value.path == "t.amc"
    return info.value


def asf_error(text: str) -> MocapError:
    with pytest.raises(MocapError) as info:
        read_asf(text, "t.asf")
    assert info.value.path == "t.asf"
    return info.value


def replace_line(text: str, lineno: int, new: str) -> str:
    lines = text.split("\n")
    lines[lineno - 1] = new
    return "\n".join(lines)


def line_of(text: str, start: str, nth: int = 1) -> int:
    hits = [k + 1 for k, s in enumerate(text.split("\n")) if s.strip().startswith(start)]
    return hits[nth - 1]


# -- AMC ----------------------------------------------------------------------------------------
@needs_shared
def test_mismatched_dofs_file_is_refused_naming_the_bone():
    bad = SHARED / "bad" / "16_11_mismatched_dofs.amc"
    with pytest.raises(MocapError) as info:
        load(str(bad), asf=str(SUBJECT16 / "16.asf"))
    err = info.value
    assert err.path == str(bad) and err.line == 5
    assert "lhipjoint" in str(err) and "16.asf" in str(err) and "no degrees of freedom" in str(err)
    assert str(err).startswith(f"{bad}:5: ")


@pytest.mark.parametrize("text, line, words", [
    ("", 1, "empty"),
    ("\n\n", 1, "empty"),
    (":FULLY-SPECIFIED\n:DEGREES\n", None, "no frames"),
    (":FULLY-SPECIFIED\n:DEGREES\n:SPEED\n1\n", 3, "unknown AMC keyword"),
    (":DEGREES\n:RADIANS\n1\n", 2, "twice"),
    (":DEGREES\nroot 1 2 3 4 5 6\n", 2, "before the first frame"),
])
def test_amc_header_defects(text, line, words):
    err = amc_error(text)
    assert words in err.message
    if line is not None:
        assert err.line == line


def test_amc_value_defects():
    root = line_of(AMC_TEXT, "root")
    cases = [
        (root, "root 1 2 3 4 5", "5 values", "root"),
        (root, "root 1 2 3 4 5 6 7", "7 values", "root"),
        (root, "root 1 2 3 4 5 nan", "not a number", "nan"),
        (root, "root 1 2 3 4 5 inf", "not a number", "inf"),
        (root, "root 1 2 3 4 5 1e999", "out of range", "1e999"),
        (root, "root 1 2 3 4 5 0x1A", "not a number", "0x1A"),
        (root, "root 1 2 3 4 5 1_0", "not a number", "1_0"),
        (root, "root 1 2 3 4 5 1.2.3", "not a number", "1.2.3"),
        (root, "rooot 1 2 3 4 5 6", "unknown bone", "16.asf"),
        (root, "lhipjoint 1 2 3", "no degrees of freedom", "lhipjoint"),
        (root, "lhipjoint", "no degrees of freedom", "lhipjoint"),
        (root + 1, "root 1 2 3 4 5 6", "twice", "root"),
        (root + 1, ":DEGREES", "keyword", ":DEGREES"),
        (root - 1, "-1", "not a non-negative integer", "-1"),
    ]
    for lineno, new, words, token in cases:
        err = amc_error(replace_line(AMC_TEXT, lineno, new))
        assert err.line == lineno, (new, err)
        assert words in err.message and token in err.message, (new, err)


def test_amc_frame_defects():
    second = line_of(AMC_TEXT, "2")
    err = amc_error(replace_line(AMC_TEXT, second, "3"))
    assert err.line == second and "consecutively" in err.message
    # a bone missing from frame 1: reported at that frame's number line, naming the bone
    lines = AMC_TEXT.split("\n")
    k = line_of(AMC_TEXT, "lfoot")
    err = amc_error("\n".join(lines[:k - 1] + lines[k:]))
    assert err.line == line_of(AMC_TEXT, "1") and "lfoot" in err.message
    # truncated inside the last frame
    err = amc_error("\n".join(lines[:3 + 3 * 30 + 12]))
    assert "truncated" in err.message and err.line == 3 + 3 * 30 + 1


# -- ASF ----------------------------------------------------------------------------------------
def test_asf_defects():
    lfemur_name = line_of(ASF_TEXT, "name lfemur")
    hier = line_of(ASF_TEXT, "lfemur ltibia")
    cases = [
        ("", "empty", None),
        (ASF_TEXT.replace(":units", ":unitz"), "unknown section", line_of(ASF_TEXT, ":units")),
        (ASF_TEXT.replace("name lfemur", "name lhipjoint"), "used twice", lfemur_name),
        (ASF_TEXT.replace("id 2 ", "id 1"), "id 1 used twice", lfemur_name - 1),
        (ASF_TEXT.replace("lfemur ltibia", "lfemur ltibiaX"), "unknown bone 'ltibiaX'", hier),
        (ASF_TEXT.replace("lfemur ltibia", "lfemur ltibia lfemur"), "two parents", hier),
        (ASF_TEXT.replace("    lhipjoint lfemur\n", "    ltibia lfemur\n"), "cycle", None),
        (ASF_TEXT.replace("    lhand lfingers\n", ""), "'lfingers' is not in the hierarchy",
         line_of(ASF_TEXT, "name lfingers")),
        (ASF_TEXT.replace("dof rx\n    limits (-10.0 170.0)", "dof rx l\n limits (-10.0 170.0)",
                          1), "'l' (bone length) is not supported", None),
        (ASF_TEXT.replace("dof rx ry rz", "dof rx tx rz", 1), "translation", None),
        (ASF_TEXT.replace("length 7.03469", "length nan"), "not a number", None),
        (ASF_TEXT.replace("length 7.03469", "length -1"), "negative", None),
        (ASF_TEXT.replace("axis 0 0 20  XYZ", "axis 0 0 20 XYX", 1), "permutation", None),
        (ASF_TEXT.replace("angle deg", "angle grad"), "deg or rad", None),
        (ASF_TEXT.replace("(-160.0 20.0)", "(-160.0 nan)"), "not a number", None),
        (ASF_TEXT.replace("(-160.0 20.0)", "(20.0 -160.0)"), "above", None),
        (ASF_TEXT.replace("    dof rx ry rz\n    limits (-160.0 20.0)", "    dof rx ry\n"
                          "    limits (-160.0 20.0)", 1), "3 limits for 2 dofs", None),
        (ASF_TEXT.replace("order TX TY TZ RX RY RZ", "order TX TY TZ RX RY RW"), "RW", None),
        (ASF_TEXT.replace("     direction 0.34202 -0.939693 0  \n", "", 1), "'direction'", None),
        (ASF_TEXT.replace("     id 3 \n", "     colour red\n"), "unknown bone keyword", None),
        (ASF_TEXT[:ASF_TEXT.index(":hierarchy")], "no :hierarchy", None),
        (ASF_TEXT[:ASF_TEXT.index("  begin\n    root")] + ":hierarchy\n", "begin", None),
        (ASF_TEXT[:ASF_TEXT.rindex("  end")], "truncated", None),
        (ASF_TEXT[:ASF_TEXT.index("id 3")], "truncated", None),
        (ASF_TEXT.replace(":root", ":root\n   scale 2"), "unknown root keyword", None),
        (ASF_TEXT + ":units\n", "second :units", None),
    ]
    for text, words, line in cases:
        err = asf_error(text)
        assert words in err.message, (words, err)
        if line is not None:
            assert err.line == line, (words, err)


# -- mutation fuzzing ---------------------------------------------------------------------------
GARBAGE = ["nan", "NaN", "inf", "-inf", "1e999", "-1e400", "abc", "", "1.2.3", "--1", "0x10",
           "1_000", "٣", ":FULLY-SPECIFIED", ":RADIANS", ":root", ":hierarchy", "begin", "end",
           "root", "lhipjoint", "(", ")", "(0 1)", "dof", "l", "tx", "#", "7", "-3", "1e5",
           "\t", "\x00", "é", "limits"]


@st.composite
def damaged(draw, text: str):
    """``text`` with 1-3 random line deletions, duplications, swaps, truncations, token swaps."""
    lines = text.split("\n")
    for _ in range(draw(st.integers(1, 3))):
        n = len(lines)
        if n == 0:
            break
        i = draw(st.integers(0, n - 1))
        kind = draw(st.sampled_from(["delete", "duplicate", "swap", "truncate", "token",
                                     "insert_nan"]))
        if kind == "delete":
            del lines[i]
        elif kind == "duplicate":
            lines.insert(i, lines[i])
        elif kind == "swap":
            j = draw(st.integers(0, n - 1))
            lines[i], lines[j] = lines[j], lines[i]
        elif kind == "truncate":
            cut = draw(st.integers(0, len(lines[i])))
            lines = lines[:i] + [lines[i][:cut]]
        elif kind == "token":
            toks = lines[i].split() or [""]
            k = draw(st.integers(0, len(toks) - 1))
            toks[k] = draw(st.sampled_from(GARBAGE) | st.text(max_size=4))
            lines[i] = " ".join(toks)
        else:
            toks = lines[i].split()
            if len(toks) > 1:
                toks[draw(st.integers(1, len(toks) - 1))] = draw(st.sampled_from(["nan", "inf"]))
            lines[i] = " ".join(toks)
    crlf = draw(st.booleans())
    return ("\r\n" if crlf else "\n").join(lines)


def assert_valid_motion(m) -> None:
    sk = m.skeleton
    assert m.frames.shape == (m.n_frames, sk.n_channels) and m.n_frames >= 1
    assert np.all(np.isfinite(m.frames))
    assert sorted(c for j in sk.joints for c in j.channels) == list(range(sk.n_channels))
    assert np.all(np.isfinite(world_positions(m)))


@settings(deadline=None, max_examples=250, suppress_health_check=[HealthCheck.too_slow])
@given(damaged(AMC_TEXT))
def test_damaged_amc_raises_only_mocap_error(text):
    try:
        m = read_amc(text, SKELETON, "d.amc")
    except MocapError as e:
        assert e.path == "d.amc" and e.message
        return
    assert_valid_motion(m)


@settings(deadline=None, max_examples=250, suppress_health_check=[HealthCheck.too_slow])
@given(damaged(ASF_TEXT))
def test_damaged_asf_raises_only_mocap_error(text):
    try:
        sk = read_asf(text, "d.asf")
    except MocapError as e:
        assert e.path == "d.asf" and e.message
        return
    try:
        m = read_amc(AMC_TEXT, sk, "ok.amc")
    except MocapError:
        return
    assert_valid_motion(m)
