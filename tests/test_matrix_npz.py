"""The NPZ distance-matrix format: exact round trip (float64), float32 rounding, same bytes for
the same matrix, damaged files refused in one line, and distance -> cluster through it."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
from conftest import ROOT, SAMPLES
from hypothesis import given, settings
from hypothesis import strategies as st

from mocapgeo.errors import MocapError
from mocapgeo.io import matrix as matrix_io

SAMPLE_FILES = [str(SAMPLES / f) for f in ("16_01.amc", "16_15.amc", "16_35.amc")]


def _matrix(n: int, seed: int) -> matrix_io.DistanceMatrix:
    rng = np.random.default_rng(seed)
    m = rng.uniform(0, 3, (n, n))
    m = np.triu(m, 1)
    m = m + m.T
    return matrix_io.DistanceMatrix([f"m{i}" for i in range(n)], m, metric="shape",
                                    options={"samples": 100, "w": 0.25}, version="9.9",
                                    sha256=[f"{i:064x}" for i in range(n)])


@settings(max_examples=20, deadline=None)
@given(n=st.integers(1, 30), seed=st.integers(0, 2 ** 31))
def test_round_trip_is_exact_and_bytes_are_reproducible(tmp_path_factory, n, seed):
    dm = _matrix(n, seed)
    path = tmp_path_factory.mktemp("npz") / "m.npz"
    matrix_io.write_matrix(dm, str(path))
    back = matrix_io.read_matrix(str(path))
    assert back.names == dm.names and np.array_equal(back.matrix, dm.matrix)
    assert (back.metric, back.options, back.version, back.sha256) == \
        (dm.metric, dm.options, dm.version, dm.sha256)
    assert path.read_bytes() == matrix_io.dumps_binary(dm) == matrix_io.dumps_binary(dm)
    assert matrix_io.is_npz_matrix(str(path))


def test_float32_stores_the_rounded_values(tmp_path):
    dm = _matrix(12, 3)
    path = tmp_path / "m.npz"
    matrix_io.write_matrix(dm, str(path), dtype="float32")
    back = matrix_io.read_matrix(str(path))
    assert np.array_equal(back.matrix, dm.matrix.astype(np.float32).astype(np.float64))
    assert len(path.read_bytes()) < len(matrix_io.dumps_binary(dm))


@settings(max_examples=30, deadline=None)
@given(cut=st.integers(0, 2000))
def test_a_truncated_file_is_refused_in_one_line(tmp_path_factory, cut):
    data = matrix_io.dumps_binary(_matrix(20, 1))
    path = tmp_path_factory.mktemp("bad") / "m.npz"
    path.write_bytes(data[:cut])
    with pytest.raises(MocapError) as e:
        matrix_io.read_matrix(str(path))
    assert "\n" not in str(e.value)


def test_pickled_arrays_and_other_npz_files_are_refused(tmp_path):
    path = tmp_path / "m.npz"
    np.savez(path, format=np.array(matrix_io.NPZ_TAG), names=np.array(["a", "b"]),
             condensed=np.array([object()], dtype=object))
    with pytest.raises(MocapError, match="cannot read"):
        matrix_io.read_matrix(str(path))
    other = tmp_path / "index.npz"
    np.savez(other, curves=np.zeros(3))
    assert not matrix_io.is_npz_matrix(str(other))
    with pytest.raises(MocapError, match="not a distance matrix"):
        matrix_io.read_matrix(str(other))


def run(*args):
    return subprocess.run([sys.executable, "-m", "mocapgeo", *map(str, args)], check=False,
                          cwd=ROOT, capture_output=True, text=True, timeout=600)


def test_distance_npz_then_cluster_equals_the_csv_route(tmp_path):
    csv, npz = tmp_path / "d.csv", tmp_path / "d.npz"
    for out in (csv, npz):
        r = run("distance", *SAMPLE_FILES, "--metric", "l2", "-M", "24", "-o", out)
        assert r.returncode == 0, r.stderr
    assert np.array_equal(matrix_io.read_matrix(str(npz)).matrix,
                          matrix_io.read_matrix(str(csv)).matrix)
    a, b = run("cluster", csv, "-k", "2"), run("cluster", npz, "-k", "2")
    assert a.returncode == 0 and b.returncode == 0, b.stderr
    assert a.stdout == b.stdout


@pytest.mark.parametrize("args", [["-o", "-", "--format", "npz"], ["--float32", "-o", "-"],
                                  ["--query", SAMPLE_FILES[0], "-o", "x.npz"]])
def test_npz_misuse_is_a_usage_error(args):
    r = run("distance", *SAMPLE_FILES, "--metric", "l2", "-M", "24", *args)
    assert r.returncode == 2 and r.stdout == ""
