"""A damaged or hostile index file (.npz) is refused with a MocapError naming it, whatever the
damage: truncation, flipped bytes, a pickle, another zip.  Nothing is ever unpickled."""

from __future__ import annotations

import io
import pickle
import zipfile

import numpy as np
import pytest
from conftest import SAMPLES
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from mocapgeo.errors import MocapError
from mocapgeo.library import dataset
from mocapgeo.library import distance as dist


@pytest.fixture(scope="module")
def index_bytes(tmp_path_factory) -> bytes:
    path = tmp_path_factory.mktemp("ix") / "db.npz"
    files = sorted(str(p) for p in SAMPLES.glob("*.amc"))
    dataset.save_index(dataset.load_set(files, dist.options("open", 20).curve), str(path))
    return path.read_bytes()


def _refused_or_whole(data: bytes, path) -> None:
    path.write_bytes(data)
    try:
        cs = dataset.load_index(str(path))
    except MocapError as e:
        assert str(path) in str(e)
        return
    # damage that zip's CRCs cannot see (e.g. in a directory field): still a valid set
    assert len(cs.names) == cs.curves.shape[0]


@settings(deadline=None, max_examples=40, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.data())
def test_damaged_index_is_refused_cleanly(index_bytes, tmp_path, data):
    how = data.draw(st.sampled_from(["truncate", "flip"]))
    b = bytearray(index_bytes)
    if how == "truncate":
        b = b[:data.draw(st.integers(0, len(b) - 1))]
    else:
        for i in data.draw(st.lists(st.integers(0, len(b) - 1), min_size=1, max_size=8)):
            b[i] ^= data.draw(st.integers(1, 255))
    _refused_or_whole(bytes(b), tmp_path / "damaged.npz")


def test_pickles_and_foreign_zips_are_refused(tmp_path):
    p = tmp_path / "evil.npz"
    p.write_bytes(pickle.dumps({"tag": "mocapgeo-index-3"}))
    with pytest.raises(MocapError, match="pickled"):
        dataset.load_index(str(p))
    buf = io.BytesIO()
    np.savez(buf, tag=np.array([{"a": 1}], dtype=object))        # an object array inside
    p.write_bytes(buf.getvalue())
    with pytest.raises(MocapError, match="pickled"):
        dataset.load_index(str(p))
    with zipfile.ZipFile(p, "w") as z:
        z.writestr("readme.txt", "hello")
    with pytest.raises(MocapError, match="not a mocapgeo index"):
        dataset.load_index(str(p))
