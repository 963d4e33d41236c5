"""The bounds of an .npz (an index or a matrix) come from its contents, not from a fixed size.

A file larger than ``mocapgeo.io.MAX_INPUT_BYTES`` whose arrays are what they declare is read;
a decompression bomb (a small file of zeros declaring a gigabyte) and an array header claiming
more than its zip member holds are refused with one line naming the file, inside the hostile
bounds (500 MB of memory, 10 s of CPU), before any array is allocated.
"""

from __future__ import annotations

import io
import shutil
import zipfile

import numpy as np
import pytest
from _tool import SAMPLES, assert_refused_cleanly

from mocapgeo.errors import MocapError
from mocapgeo.io import MAX_INPUT_BYTES
from mocapgeo.io import matrix as matrix_io
from mocapgeo.io.npz import MAX_INFLATION, SLACK_BYTES, open_npz
from mocapgeo.library import dataset, search
from mocapgeo.library import distance as dist

TAKES = ("16_01.amc", "16_15.amc", "16_35.amc")
ARGS = ("--metric", "open", "-M", "20")
#: what a bomb declares: twice the hostile memory bound
BOMB_BYTES = 2**30
CHUNK = 2**22


@pytest.fixture()
def lib(tmp_path):
    for f in ("16.asf",) + TAKES:
        shutil.copy(SAMPLES / f, tmp_path / f)
    return tmp_path


def _arrays(data: bytes) -> dict[str, np.ndarray]:
    with np.load(io.BytesIO(data), allow_pickle=False) as z:
        return {k: z[k] for k in z.files}


def _index_arrays(lib) -> dict[str, np.ndarray]:
    cs = dataset.load_set([str(lib / t) for t in TAKES], dist.options("open", 20).curve)
    dataset.save_index(cs, str(lib / "db.npz"))
    arrays = _arrays((lib / "db.npz").read_bytes())
    (lib / "db.npz").unlink()
    return arrays


def _matrix_arrays() -> dict[str, np.ndarray]:
    names = ("a", "b", "c")
    m = np.array([[0, 1, 2], [1, 0, 3], [2, 3, 0]], float)
    return _arrays(matrix_io.dumps_binary(matrix_io.DistanceMatrix(names, m, metric="l2")))


def _write(path, arrays: dict, special: dict | None = None, compress=zipfile.ZIP_DEFLATED):
    """An .npz of ``arrays``; each member of ``special`` is name -> (header shape, dtype,
    bytes of data to write, chunk), written as is after its header."""
    with zipfile.ZipFile(path, "w", compress) as zf:
        for name, a in arrays.items():
            with zf.open(f"{name}.npy", "w", force_zip64=True) as fh:
                np.lib.format.write_array(fh, a, allow_pickle=False)
        for name, (shape, dtype, nbytes, chunk) in (special or {}).items():
            with zf.open(f"{name}.npy", "w", force_zip64=True) as fh:
                np.lib.format.write_array_header_1_0(fh, {
                    "descr": np.lib.format.dtype_to_descr(np.dtype(dtype)),
                    "fortran_order": False, "shape": shape})
                for s in range(0, nbytes, len(chunk)):
                    fh.write(chunk[:min(len(chunk), nbytes - s)])


def _bomb(path, arrays: dict, name: str) -> None:
    """``arrays`` with ``name`` replaced by BOMB_BYTES of deflated zeros, as its header says."""
    a = arrays[name]
    row = int(np.prod(a.shape[1:], dtype=np.int64)) * a.dtype.itemsize
    shape = (BOMB_BYTES // row,) + a.shape[1:]
    rest = {k: v for k, v in arrays.items() if k != name}
    _write(path, rest, {name: (shape, a.dtype, shape[0] * row, bytes(CHUNK))})


def _liar(path, arrays: dict, name: str) -> None:
    """``arrays`` with ``name``'s header claiming 10^6 times the rows its data holds."""
    a = arrays[name]
    rest = {k: v for k, v in arrays.items() if k != name}
    _write(path, rest, {name: ((a.shape[0] * 10**6,) + a.shape[1:], a.dtype, a.nbytes,
                               a.tobytes())})


def test_an_index_bomb_is_refused_before_it_inflates(lib):
    _bomb(lib / "db.npz", _index_arrays(lib), "curves")
    assert (lib / "db.npz").stat().st_size * MAX_INFLATION + SLACK_BYTES < BOMB_BYTES
    line = assert_refused_cleanly(lib, ["distance", *ARGS, "db.npz"], ["db.npz"])
    assert "inflate" in line


def test_a_matrix_bomb_is_refused_before_it_inflates(lib):
    _bomb(lib / "m.npz", _matrix_arrays(), "condensed")
    line = assert_refused_cleanly(lib, ["cluster", "m.npz", "-k", "2"], ["m.npz"])
    assert "inflate" in line


@pytest.mark.parametrize("what", ["index", "matrix"])
def test_a_header_claiming_more_than_its_data_is_refused(lib, what):
    if what == "index":
        _liar(lib / "x.npz", _index_arrays(lib), "curves")
        args = ["distance", *ARGS, "x.npz"]
    else:
        _liar(lib / "x.npz", _matrix_arrays(), "condensed")
        args = ["cluster", "x.npz", "-k", "2"]
    line = assert_refused_cleanly(lib, args, ["x.npz"])
    assert "declares shape" in line


def test_a_lone_npy_named_npz_is_refused(lib):
    np.save(lib / "x.npy", np.zeros(3))
    (lib / "x.npy").rename(lib / "x.npz")
    assert_refused_cleanly(lib, ["distance", *ARGS, "x.npz"], ["x.npz"])


@pytest.mark.parametrize("what", ["index", "matrix"])
def test_an_npz_over_the_input_limit_is_read(lib, what):
    """A stored (uncompressed) member of MAX_INPUT_BYTES zeros beside the arrays: the file is
    over the limit of other inputs, inflates 1 : 1, and reads as the same index or matrix
    (the reader loads the members it needs, not the padding)."""
    arrays = _index_arrays(lib) if what == "index" else _matrix_arrays()
    big = lib / "big.npz"
    _write(big, arrays, {"padding": ((MAX_INPUT_BYTES + 1,), np.uint8, MAX_INPUT_BYTES + 1,
                                     bytes(CHUNK))}, compress=zipfile.ZIP_STORED)
    small = lib / "small.npz"
    _write(small, arrays)
    try:
        assert big.stat().st_size > MAX_INPUT_BYTES
        if what == "index":
            a, b = dataset.load_index(str(big)), dataset.load_index(str(small))
            assert a.names == b.names and a.keys == b.keys
            assert np.array_equal(a.curves, b.curves)
            assert search.load_shape_norms(str(big)).keys() == \
                search.load_shape_norms(str(small)).keys()
        else:
            assert matrix_io.is_npz_matrix(str(big))
            a, b = matrix_io.read_matrix(str(big)), matrix_io.read_matrix(str(small))
            assert a.names == b.names and np.array_equal(a.matrix, b.matrix)
    finally:
        big.unlink()


def test_the_bound_is_the_files_own_size():
    """A zip declaring more than MAX_INFLATION x its size + SLACK_BYTES is refused unread."""
    a = np.arange(12.0)
    data = io.BytesIO()
    with zipfile.ZipFile(data, "w", zipfile.ZIP_DEFLATED) as zf, zf.open("a.npy", "w") as fh:
        np.lib.format.write_array(fh, a)
    raw = data.getvalue()
    with open_npz(raw) as z:
        assert np.array_equal(z["a"], a)
    size = len(raw)
    # the same file, its declared size raised past the bound: refused without reading it
    infos = zipfile.ZipFile(io.BytesIO(raw)).infolist()
    declared = infos[0].file_size
    over = MAX_INFLATION * size + SLACK_BYTES + 1
    forged = raw.replace(declared.to_bytes(4, "little"), over.to_bytes(4, "little"))
    assert forged != raw
    with pytest.raises(MocapError, match="inflate"), open_npz(forged, "forged.npz"):
        pass
