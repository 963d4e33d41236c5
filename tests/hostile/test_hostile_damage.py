"""Damaged bytes of every input format (BVH, AMC, ASF, CSV and JSON matrices, the pair cache,
the index), built from the samples: each reader returns a whole result or raises MocapError
with one line naming the file, never another exception; a damaged cache never yields a value
it was not given."""

from __future__ import annotations

import json
import warnings

import pytest
from _tool import SAMPLES
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from mocapgeo.errors import MocapError
from mocapgeo.io import dumps, load, load_skeleton
from mocapgeo.io import matrix as matrix_io
from mocapgeo.io.pair_cache import PairCache
from mocapgeo.library import dataset
from mocapgeo.library import distance as dist

#: frames kept of the sample take, so that each example parses in milliseconds
FRAMES = 12
DAMAGE = settings(deadline=None, max_examples=60,
                  suppress_health_check=[HealthCheck.function_scoped_fixture])


def _short_amc() -> str:
    out, frames = [], 0
    for line in (SAMPLES / "16_15.amc").read_text().splitlines(keepends=True):
        if line.strip().isdigit():
            frames += 1
            if frames > FRAMES:
                break
        out.append(line)
    return "".join(out)


@pytest.fixture(scope="module")
def originals(tmp_path_factory) -> dict[str, bytes]:
    folder = tmp_path_factory.mktemp("orig")
    amc = _short_amc()
    (folder / "16.asf").write_bytes((SAMPLES / "16.asf").read_bytes())
    (folder / "16_15.amc").write_text(amc)
    motion = load(str(folder / "16_15.amc"))
    files = [str(SAMPLES / t) for t in ("16_01.amc", "16_15.amc", "16_35.amc")]
    opts = dist.options("open", 10)
    cs = dataset.load_set(files, opts.curve)
    dm = dist.distance_matrix(cs, opts)
    dataset.save_index(cs, str(folder / "db.npz"))
    cache = PairCache(str(folder / "cache"), {"metric": "open"})
    pairs = [(cs.keys[0], cs.keys[1], float(dm.matrix[0, 1])),
             (cs.keys[0], cs.keys[2], float(dm.matrix[0, 2]))]
    cache.put(pairs)
    return {"bvh": dumps(motion, "bvh").encode(), "amc": amc.encode(),
            "asf": (SAMPLES / "16.asf").read_bytes(),
            "csv": matrix_io.dumps_matrix(dm, "csv").encode(),
            "json": matrix_io.dumps_matrix(dm, "json").encode(),
            "npz": (folder / "db.npz").read_bytes(),
            "cache": open(cache.path, "rb").read(),
            "cache_pairs": json.dumps(pairs).encode()}


@st.composite
def damaged(draw, data: bytes) -> bytes:
    """``data`` truncated, with bytes flipped, inserted or deleted."""
    b = bytearray(data)
    for _ in range(draw(st.integers(1, 6))):
        how = draw(st.sampled_from(["flip", "insert", "delete", "truncate"]))
        if not b:
            break
        i = draw(st.integers(0, len(b) - 1))
        if how == "flip":
            b[i] ^= draw(st.integers(1, 255))
        elif how == "insert":
            b[i:i] = draw(st.binary(min_size=1, max_size=8))
        elif how == "delete":
            del b[i:i + draw(st.integers(1, 16))]
        else:
            del b[i:]
    return bytes(b)


def _one_line(e: MocapError, path) -> None:
    text = str(e)
    assert "\n" not in text and str(path) in text, text


def _read(kind: str, path):
    if kind in ("bvh", "amc"):
        return load(str(path), asf=str(SAMPLES / "16.asf") if kind == "amc" else None)
    if kind == "asf":
        return load_skeleton(str(path))
    if kind in ("csv", "json"):
        return matrix_io.read_matrix(str(path))
    return dataset.load_index(str(path))


@DAMAGE
@pytest.mark.parametrize("kind", ["bvh", "amc", "asf", "csv", "json", "npz"])
@given(data=st.data())
def test_a_damaged_file_is_read_whole_or_refused_in_one_line(originals, tmp_path, kind, data):
    path = tmp_path / f"damaged.{kind}"
    path.write_bytes(data.draw(damaged(originals[kind])))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")          # e.g. the ASF unit warning
        try:
            _read(kind, path)
        except MocapError as e:
            _one_line(e, path)


@DAMAGE
@given(data=st.data())
def test_a_damaged_cache_never_yields_a_value_it_was_not_given(originals, tmp_path, data):
    folder = tmp_path / "cache"
    probe = PairCache(str(folder), {"metric": "open"})
    with open(probe.path, "wb") as fh:
        fh.write(data.draw(damaged(originals["cache"])))
    pairs = json.loads(originals["cache_pairs"])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            back = PairCache(str(folder), {"metric": "open"})
        except MocapError as e:
            _one_line(e, probe.path)
            return
    found = [back.get(a, b) for a, b, _ in pairs]
    assert all(v is None or v == d for v, (_, _, d) in zip(found, pairs))
    assert len(back) == sum(v is not None for v in found)     # nothing made up
