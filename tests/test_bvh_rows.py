"""The BVH motion block is read correctly rounded: every value has the bits of Python's
``float()`` of its token, whatever its form (the 6 decimals of other tools, the 17 digits of
our writer, exponents, ties, subnormals), and a value that is not finite is refused."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import SAMPLES, SHARED, needs_shared
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from mocapgeo.errors import MocapError
from mocapgeo.io import bvh, load, read_text
from mocapgeo.io.numbers import fmt

BVH_FILES = sorted((SHARED / "bvh").glob("*/*.bvh"))
#: a root with six channels: rows of six values
HEAD = ("HIERARCHY\nROOT hips\n{\n  OFFSET 0 0 0\n  CHANNELS 6 Xposition Yposition Zposition "
        "Zrotation Xrotation Yrotation\n  End Site\n  {\n    OFFSET 0 1 0\n  }\n}\nMOTION\n"
        "Frames: FRAMES\nFrame Time: 0.0083333\n")
COLS = 6
FORMATS = [fmt, repr, "{:.6f}".format, "{:g}".format, "{:e}".format, "{:+.4f}".format,
           "{:.17g}".format, "{:.20f}".format, "{:.0f}".format, "{:.25e}".format]


def bits(a) -> np.ndarray:
    return np.asarray(a, dtype=np.float64).view(np.int64)


def bvh_of(tokens: list[str], sep: str = " ") -> str:
    rows = [sep.join(tokens[k:k + COLS]) for k in range(0, len(tokens), COLS)]
    return HEAD.replace("FRAMES", str(len(rows))) + "\n".join(rows) + "\n"


def motion_tokens(text: str) -> list[str]:
    lines = text.replace("\r\n", "\n").split("\n")
    at = next(i for i, ln in enumerate(lines) if ln.strip().lower().startswith("frame time"))
    return " ".join(lines[at + 1:]).split()


finite = st.floats(allow_nan=False, allow_infinity=False, width=64)
formatted = st.tuples(finite, st.sampled_from(FORMATS)).map(lambda t: t[1](t[0]))
digits = st.text("0123456789", min_size=1, max_size=25)
decimal = st.builds(lambda sign, i, f, e: f"{sign}{i}.{f}{e}", st.sampled_from(["", "+", "-"]),
                    digits, digits,
                    st.sampled_from(["", "e5", "E-7", "e+300", "e-320", "e22", "e23"]))


@settings(deadline=None, max_examples=150, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(st.one_of(formatted, decimal), min_size=COLS, max_size=6 * COLS),
       st.sampled_from([" ", "\t", "  ", " \t "]))
def test_values_are_python_float_bit_for_bit(tokens, sep):
    tokens = tokens[:len(tokens) // COLS * COLS]
    expect = [float(t) for t in tokens]
    text = bvh_of(tokens, sep)
    if not np.isfinite(expect).all():
        with pytest.raises(MocapError):
            bvh.read_bvh(text, "t.bvh")
        return
    got = bvh.read_bvh(text, "t.bvh").frames
    assert np.array_equal(bits(got.ravel()), bits(expect))


TIES = [f"{2 ** k + off}e{e}" for k in range(53, 60) for off in range(-3, 4)
        for e in (-23, -22, -5, -1, 0, 1, 22, 23)] + [
    "144115188075855870e-1", "288230376151711740e-1", "4.9e-324", "2.2250738585072014e-308",
    "1.7976931348623157e308", "1e-400", "-0", "007", ".5", "5."]


def test_ties_and_extremes_round_like_float():
    tokens = TIES + ["0"] * (-len(TIES) % COLS)
    got = bvh.read_bvh(bvh_of(tokens), "t.bvh").frames
    assert np.array_equal(bits(got.ravel()), bits([float(t) for t in tokens]))


def test_random_doubles_bit_for_bit():
    """Random bit patterns (every exponent, subnormals) in repr and %.16e form."""
    rng = np.random.default_rng(20261221)
    v = rng.integers(np.iinfo(np.int64).min, np.iinfo(np.int64).max, 60_000,
                     dtype=np.int64).view(np.float64)
    v = v[np.isfinite(v)].tolist()
    tokens = [repr(x) for x in v] + [f"{x:.16e}" for x in v]
    tokens = tokens[:len(tokens) // COLS * COLS]
    got = bvh.read_bvh(bvh_of(tokens), "t.bvh").frames
    assert np.array_equal(bits(got.ravel()), bits([float(t) for t in tokens]))


@pytest.mark.parametrize("name", ["16_01.amc", "16_15.amc", "16_35.amc"])
def test_samples_as_we_write_them_read_back_bit_for_bit(name):
    text = bvh.write_bvh(load(SAMPLES / name))
    got = bvh.read_bvh(text, name)
    assert np.array_equal(bits(got.frames.ravel()), bits([float(t) for t in motion_tokens(text)]))
    assert bvh.write_bvh(got) == text


@needs_shared
@pytest.mark.parametrize("path", BVH_FILES, ids=[p.name for p in BVH_FILES])
def test_real_files_read_bit_for_bit(path):
    text = read_text(path)
    got = bvh.read_bvh(text, str(path)).frames
    assert np.array_equal(bits(got.ravel()), bits([float(t) for t in motion_tokens(text)]))


def test_a_damaged_frames_count_is_named():
    text = bvh_of(["1"] * 12).replace("Frames: 2", "Frames: 1000000000000")
    with pytest.raises(MocapError, match="truncated"):
        bvh.read_bvh(text, "t.bvh")
