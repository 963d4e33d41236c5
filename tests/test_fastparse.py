"""The compiled motion-row reader: bit-exact against float()/loadtxt, refuses all it cannot read.

``parse_rows`` must give Python's ``float()`` bits for every token it accepts, and ``None``
(hand over to the careful path) for everything else; ``read_bvh`` must behave the same with
and without it, error messages included.
"""

from __future__ import annotations

import math
import sys

import numpy as np
import pytest
from conftest import SAMPLES, SHARED, needs_shared
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from mocapgeo.errors import MocapError
from mocapgeo.io import bvh, load, read_text
from mocapgeo.io._fastparse import parse_rows
from mocapgeo.io.numbers import fmt

SETTINGS = settings(deadline=None, max_examples=150,
                    suppress_health_check=[HealthCheck.too_slow])
BVH_FILES = sorted((SHARED / "bvh").glob("*/*.bvh"))

FORMATS = [fmt, repr, "{:.6f}".format, "{:g}".format, "{:e}".format, "{:.3e}".format,
           "{:+.4f}".format, "{:.17g}".format, "{:.20f}".format, "{:.0f}".format,
           "{:.25e}".format]


def bits(a) -> np.ndarray:
    return np.asarray(a, dtype=np.float64).view(np.int64)


def as_rows(tokens: list[str], n_cols: int, seps: list[str], blanks: list[bool]) -> bytes:
    lines = []
    for r in range(len(tokens) // n_cols):
        if blanks[r % len(blanks)]:
            lines.append(seps[r % len(seps)])
        row = tokens[r * n_cols:(r + 1) * n_cols]
        sep = seps[r % len(seps)] or " "
        lines.append(sep + sep.join(row) + sep)
    return "\n".join(lines).encode("ascii")


finite = st.floats(allow_nan=False, allow_infinity=False)
formatted = st.tuples(finite, st.sampled_from(FORMATS)).map(lambda t: t[1](t[0]))
digits = st.text("0123456789", min_size=0, max_size=25)
decimal = st.builds(
    lambda sign, zeros, i, dot, f, e: sign + zeros + i + dot + f + e,
    st.sampled_from(["", "+", "-"]), st.sampled_from(["", "0", "000"]), digits,
    st.sampled_from([".", ""]), digits,
    st.one_of(st.just(""), st.builds(lambda c, s, z, n: c + s + z + str(n),
                                     st.sampled_from("eE"), st.sampled_from(["", "+", "-"]),
                                     st.sampled_from(["", "0", "00"]),
                                     st.integers(0, 400))),
).filter(lambda s: any(ch.isdigit() for ch in s.split("e")[0].split("E")[0]))
separators = st.lists(st.sampled_from([" ", "\t", "  ", " \t ", ""]), min_size=1, max_size=4)


@SETTINGS
@given(st.integers(1, 7), st.data(), separators, st.lists(st.booleans(), min_size=1, max_size=3))
def test_values_equal_python_float_bit_for_bit(n_cols, data, seps, blanks):
    rows = data.draw(st.integers(1, 6))
    tokens = data.draw(st.lists(st.one_of(formatted, decimal), min_size=n_cols * rows,
                                max_size=n_cols * rows))
    expect = [float(t) for t in tokens]
    got = parse_rows(as_rows(tokens, n_cols, seps, blanks), n_cols, rows)
    if not all(math.isfinite(x) for x in expect):
        assert got is None
        return
    assert got is not None and got.shape == (rows, n_cols)
    assert np.array_equal(bits(got.ravel()), bits(expect))


@pytest.mark.parametrize("token", [
    "0", "-0", "+0", "-0.0", "0e999", "-0e-999", ".5", "5.", "+.5", "-5.", "007", "1e22",
    "1e23", "9007199254740992", "9007199254740993", "123456789012345678901234567890",
    "0.1", "1e-22", "1e-23", "4.9e-324", "2.2250738585072014e-308", "1.7976931348623157e308",
    "1e-400", "2.5E+03", "2.5e-0003", "0.000000000000000000000000000001",
])
def test_edge_tokens(token):
    got = parse_rows(f"{token} 1\n".encode(), 2, 1)
    assert got is not None
    assert bits(got[0, 0]) == bits(float(token))


@pytest.mark.parametrize("block", [
    "1 2 3\n4 5\n",  # a row short
    "1 2 3\n4 5 6 7\n",  # a row long
    "1 2 3\n4 5 6\n7 8 9\n",  # more rows than allowed
    "1 2 nan\n", "1 2 -inf\n", "1 2 1e999\n", "1 2 -1e400\n", "1 2 abc\n", "1 2 1,5\n",
    "1 2 1e\n", "1 2 .\n", "1 2 -\n", "1 2 --1\n", "1 2 1.2.3\n", "1 2 0x10\n", "1 2 1_0\n",
    "1 2 3\r\n", "1 2\v3\n", "1 2\f3\n", "1 2 e5\n", "1 2 3e+\n",
])
def test_refuses_what_it_cannot_read(block):
    assert parse_rows(block.encode(), 3, 2) is None


def test_counts_rows_and_skips_blank_lines():
    got = parse_rows(b"\n  \n1 2\n\t\n3 4", 2, 5)
    assert got.tolist() == [[1.0, 2.0], [3.0, 4.0]]
    assert parse_rows(b"", 2, 5) is None  # nothing to read: the careful path words it


TIES = [f"{2 ** k + off}e{e}" for k in range(53, 60) for off in range(-3, 4)
        for e in (-23, -22, -5, -4, -1, 0, 1, 5, 22, 23)] + [
    "144115188075855870e-1", "288230376151711740e-1", "291239260719744780e-1"]


@pytest.mark.parametrize("token", TIES)
def test_halfway_and_near_halfway_products(token):
    """Mantissas just above 2**53 times powers of ten: ties round to even, like float()."""
    got = parse_rows(f"{token}\n".encode(), 1, 1)
    assert got is not None and bits(got[0, 0]) == bits(float(token))


#: random doubles per run of the bulk check below
N_RANDOM = 200_000


def test_random_doubles_bit_for_bit():
    """Random bit patterns (every exponent, subnormals) in repr and %.16e form, and random
    18-digit mantissas times 10**q over the whole range: bit-exact against float()."""
    rng = np.random.default_rng(20261214)
    v = rng.integers(np.iinfo(np.int64).min, np.iinfo(np.int64).max, N_RANDOM,
                     dtype=np.int64).view(np.float64)
    v = v[np.isfinite(v)].tolist()
    tokens = [repr(x) for x in v] + [f"{x:.16e}" for x in v[:N_RANDOM // 4]]
    tokens += [f"{m}e{q}" for m, q in zip(rng.integers(1, 10 ** 18, N_RANDOM // 4).tolist(),
                                           rng.integers(-320, 290, N_RANDOM // 4).tolist())]
    expect = np.array([float(t) for t in tokens])
    got = parse_rows(" ".join(tokens).encode(), len(tokens), 1)
    assert got is not None and np.array_equal(bits(got[0]), bits(expect))


def test_many_slow_tokens_hand_over():
    tokens = ["0.1234567890123456789012345"] * 4000  # 25 digits: all need float()
    assert parse_rows(" ".join(tokens).encode(), 4000, 1) is None
    tokens[0] = "0.5"
    few = " ".join(tokens[:1] + ["1.5"] * 3999).encode()
    assert parse_rows(few, 4000, 1) is not None


# -- read_bvh with and without the kernel ---------------------------------------------------------
def force_kernel(monkeypatch) -> None:
    """Make read_bvh use the compiled reader on blocks of any size."""
    monkeypatch.setattr(bvh, "WARM_MIN_VALUES", 0)
    monkeypatch.setattr(bvh, "COLD_MIN_BYTES", 0)


def test_kernel_only_where_it_pays(monkeypatch):
    body = ["1 2.5 -3"] * 10_000  # 30,000 values, 80 KB
    assert bvh._fast_rows(body, 3, len(body)) is not None  # numba loaded: warm
    assert bvh._fast_rows(body[:10], 3, 10) is None  # too small to bother
    monkeypatch.delitem(sys.modules, "numba")
    monkeypatch.delitem(sys.modules, "mocapgeo.io._fastparse")
    assert bvh._fast_rows(body, 3, len(body)) is None  # cold: numba's start-up would not pay
    assert bvh._fast_rows(["1 \u00e9 2"] * 10_000, 3, 10_000) is None  # not ASCII


def test_without_the_compiled_reader_loadtxt_reads(monkeypatch):
    """No numba, or nowhere to cache its code: the rows are still read, the same."""
    body = ["1 2.5 -3"] * 10_000
    monkeypatch.setitem(sys.modules, "mocapgeo.io._fastparse", None)  # import fails
    assert bvh._fast_rows(body, 3, len(body)) is None
    text = bvh.write_bvh(load(SAMPLES / "16_35.amc"))
    force_kernel(monkeypatch)
    slow = bvh.read_bvh(text, "t.bvh").frames
    monkeypatch.delitem(sys.modules, "mocapgeo.io._fastparse")
    assert np.array_equal(bits(bvh.read_bvh(text, "t.bvh").frames), bits(slow))


def test_damaged_frames_count_does_not_size_the_output():
    assert bvh._fast_rows(["1 2 3"] * 10_000, 3, 10 ** 12).shape == (10_000, 3)
    # a million blank lines: no 720 MB buffer for the rows they cannot hold
    assert bvh._fast_rows([""] * 10 ** 6, 90, 10 ** 6).shape == (0, 90)
    assert parse_rows(b"1 2 3\n4 5 6", 3, 10 ** 15).shape == (2, 3)


def motion_block(text: str) -> list[str]:
    lines = text.replace("\r\n", "\n").split("\n")
    at = next(i for i, ln in enumerate(lines) if ln.strip().lower().startswith("frame time"))
    return lines[at + 1:]


@needs_shared
@pytest.mark.parametrize("path", BVH_FILES, ids=[p.name for p in BVH_FILES])
def test_real_files_equal_loadtxt(path, monkeypatch):
    text = read_text(path)
    rows = motion_block(text)
    ref = np.loadtxt(rows, comments=None, ndmin=2)
    got = parse_rows("\n".join(rows).encode("ascii"), ref.shape[1], ref.shape[0])
    assert got is not None and np.array_equal(bits(got), bits(ref))
    force_kernel(monkeypatch)
    assert np.array_equal(bits(bvh.read_bvh(text, str(path)).frames), bits(ref))


@pytest.mark.parametrize("name", ["16_01.amc", "16_15.amc", "16_35.amc"])
def test_samples_written_by_us_equal_loadtxt(name, monkeypatch):
    """Rows in shortest round-trip form (up to 17 digits: the Eisel-Lemire path)."""
    text = bvh.write_bvh(load(SAMPLES / name))
    rows = motion_block(text)
    ref = np.loadtxt(rows, comments=None, ndmin=2)
    got = parse_rows("\n".join(rows).encode("ascii"), ref.shape[1], ref.shape[0])
    assert got is not None and np.array_equal(bits(got), bits(ref))
    force_kernel(monkeypatch)
    assert np.array_equal(bits(bvh.read_bvh(text, name).frames), bits(ref))


def _outcome(text: str):
    try:
        return "ok", bits(bvh.read_bvh(text, "t.bvh").frames).tolist()
    except MocapError as err:
        return "error", str(err)


def _both(text: str, monkeypatch):
    with monkeypatch.context() as m:
        m.setattr(bvh, "_fast_rows", lambda *a: None)
        slow = _outcome(text)
    with monkeypatch.context() as m:
        force_kernel(m)
        fast = _outcome(text)
    return slow, fast


def test_bad_rows_give_the_same_messages(monkeypatch):
    from test_bvh import BAD

    for text, _, _ in BAD:
        slow, fast = _both(text, monkeypatch)
        assert slow == fast


SINUSOIDAL = SHARED / "bvh" / "fairmotion-synthetic" / "sinusoidal.bvh"


@needs_shared
@settings(deadline=None, max_examples=120,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
@given(data=st.data())
def test_damaged_motion_block_same_outcome(data, monkeypatch):
    text = read_text(SINUSOIDAL)
    start = text.lower().index("frame time")
    for _ in range(data.draw(st.integers(1, 3))):
        at = data.draw(st.integers(start, len(text) - 1))
        new = data.draw(st.sampled_from(["", " ", "\t", "\n", ".", "-", "+", "e", "E", "0", "9",
                                         "x", "nan", "1e999", "\u00a0", "\v", "12345678901234567890"]))
        cut = data.draw(st.integers(0, 2))
        text = text[:at] + new + text[at + cut:]
    slow, fast = _both(text, monkeypatch)
    assert slow == fast
