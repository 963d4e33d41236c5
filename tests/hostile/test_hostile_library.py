"""Hostile matrices, caches and indexes, and the bad take in a library, built at test time from
the samples: a one-line error naming the file (exit 1), within the memory and CPU bounds, and
nothing written or changed; or, where the case is survivable, the run's result and a warning."""

from __future__ import annotations

import json
import os
import shutil

import numpy as np
import pytest
from _tool import SAMPLES, assert_refused, assert_refused_cleanly, run, state

from mocapgeo.io import matrix as matrix_io
from mocapgeo.io.pair_cache import PairCache, entry_check
from mocapgeo.library import dataset
from mocapgeo.library import distance as dist

TAKES = ("16_01.amc", "16_15.amc", "16_35.amc")
#: the quick metric and sample count of these cases (the CLI's defaults but -M)
ARGS = ("--metric", "open", "-M", "20")


@pytest.fixture()
def lib(tmp_path):
    for f in ("16.asf",) + TAKES:
        shutil.copy(SAMPLES / f, tmp_path / f)
    return tmp_path


def _cache_path(folder) -> str:
    """Where `distance ... ARGS --cache folder` keeps its pairs."""
    return PairCache(str(folder), dist.options("open", 20).as_dict()).path


def _two_frames(src, dst) -> None:
    """The AMC ``src`` cut to its first two frames, written to ``dst``."""
    out, frames = [], 0
    for line in src.read_text().splitlines(keepends=True):
        if line.strip().isdigit():
            frames += 1
            if frames > 2:
                break
        out.append(line)
    dst.write_text("".join(out))


# -- matrices ------------------------------------------------------------------------------------

def _json_matrix(path, cell: str, names=("a", "b")) -> None:
    path.write_text(f'{{"names": {list(names)!r}, "matrix": [[0, {cell}], [{cell}, 0]]}}'
                    .replace("'", '"'))


@pytest.mark.parametrize("digits", [400, 5001])
def test_a_json_matrix_with_a_long_integer_is_refused(tmp_path, digits):
    _json_matrix(tmp_path / "m.json", "1" + "0" * (digits - 1))
    assert_refused_cleanly(tmp_path, ["cluster", "m.json", "-k", "1"], ["m.json"])


def test_a_json_matrix_nested_100000_deep_is_refused(tmp_path):
    (tmp_path / "m.json").write_text('{"names": ' + "[" * 100_000 + "]" * 100_000 + "}")
    assert_refused_cleanly(tmp_path, ["cluster", "m.json", "-k", "1"],
                           ["m.json", "nested too deeply"])


def test_a_200_mb_csv_matrix_is_refused_within_the_bounds(tmp_path):
    """A header of 20 million names: refused from its length, before it is held."""
    with open(tmp_path / "m.csv", "w") as fh:
        fh.write("name")
        chunk = "".join(f",m{i}" for i in range(100_000))
        while fh.tell() < 200 * 2**20:
            fh.write(chunk)
        fh.write("\nm0,0\n")
    assert_refused_cleanly(tmp_path, ["cluster", "m.csv", "-k", "1"], ["m.csv", "header"])


def test_a_finite_1e308_matrix_clusters_and_is_not_called_nan(tmp_path):
    (tmp_path / "m.csv").write_text("name,a,b,c\na,0,1e308,1\nb,1e308,0,1\nc,1,1,0\n")
    for method in ("average", "complete", "single", "ward"):
        r = run("cluster", "m.csv", "-k", "2", "--method", method, "-o", f"{method}.json",
                cwd=tmp_path)
        assert r.returncode == 0, r.stderr.decode()
        doc = json.loads((tmp_path / f"{method}.json").read_text())
        assert "NaN" not in r.stderr.decode() and "nan" not in r.stderr.decode()
        assert sorted(c["cluster"] for c in doc["clusters"]) == [1, 1, 2]


# -- the pair cache ------------------------------------------------------------------------------

def _filled_cache(lib):
    """Run once to fill the cache; returns (cache file, first stdout)."""
    r = run("distance", *ARGS, *TAKES, "--cache", "cache", cwd=lib, cpu=60)
    assert r.returncode == 0, r.stderr.decode()
    return lib / "cache" / os.path.basename(_cache_path(lib / "cache")), r.stdout


@pytest.mark.parametrize("edit", ["true", "0.5", "1e308", '"0.25"', "-1.0"])
def test_an_edited_cache_value_is_dropped_and_recomputed(lib, edit):
    path, first = _filled_cache(lib)
    lines = path.read_text().splitlines()
    rec = json.loads(lines[0])
    lines[0] = lines[0].replace(f'"d": {rec["d"]!r}', f'"d": {edit}')
    assert lines[0] != json.dumps(rec)
    path.write_text("\n".join(lines) + "\n")
    r = run("distance", *ARGS, *TAKES, "--cache", "cache", cwd=lib, cpu=60)
    err = r.stderr.decode()
    assert r.returncode == 0 and "Traceback" not in err
    assert r.stdout == first                      # the edited pair was computed again
    assert f"{path.name}: dropped 1 damaged cache entry (line 1" in err


def test_a_pair_stored_twice_with_two_values_is_dropped_and_said(lib):
    path, first = _filled_cache(lib)
    rec = json.loads(path.read_text().splitlines()[0])
    d = rec["d"] * 2
    forged = {"a": rec["a"], "b": rec["b"], "d": d, "sum": entry_check(rec["a"], rec["b"], d)}
    with open(path, "a") as fh:
        fh.write(json.dumps(forged) + "\n")
    r = run("distance", *ARGS, *TAKES, "--cache", "cache", cwd=lib, cpu=60)
    assert r.returncode == 0 and r.stdout == first
    assert "one pair with two distances" in r.stderr.decode()


def test_a_non_utf8_cache_line_is_dropped_and_later_runs_work(lib):
    path, first = _filled_cache(lib)
    with open(path, "ab") as fh:
        fh.write(b'{"a": "\xff\xfe", "b": "x", "d": 1.0}\n')
    for _ in range(2):
        r = run("distance", *ARGS, *TAKES, "--cache", "cache", cwd=lib, cpu=60)
        assert r.returncode == 0 and r.stdout == first
        assert "not UTF-8" in r.stderr.decode()


def test_a_symlinked_cache_file_is_refused_and_its_target_untouched(lib, tmp_path_factory):
    other = tmp_path_factory.mktemp("elsewhere")
    target = other / "precious.txt"
    target.write_text("mine\n")
    path = _cache_path(lib / "cache")
    os.symlink(target, path)
    assert_refused_cleanly(lib, ["distance", *ARGS, *TAKES, "--cache", "cache"],
                           [os.path.basename(path), "symlink"])
    assert target.read_text() == "mine\n"


def test_a_fifo_cache_file_is_refused(lib):
    path = _cache_path(lib / "cache")
    os.mkfifo(path)
    assert_refused_cleanly(lib, ["distance", *ARGS, *TAKES, "--cache", "cache"],
                           [os.path.basename(path), "regular"])


def test_a_full_cache_disk_keeps_the_finished_matrix(lib):
    """The cache file may not grow (RLIMIT_FSIZE: EFBIG, as a full disk gives ENOSPC)."""
    plain = run("distance", *ARGS, *TAKES, cwd=lib, cpu=60)
    path = _cache_path(lib / "cache")
    rec = {"a": "x", "b": "y", "d": 1.0, "sum": entry_check("x", "y", 1.0)}
    with open(path, "w") as fh:
        fh.write((json.dumps(rec) + "\n") * 100)
    size = os.path.getsize(path)
    r = run("distance", *ARGS, *TAKES, "--cache", "cache", "-o", "-", cwd=lib, cpu=60,
            file_size=size)
    err = r.stderr.decode()
    assert r.returncode == 0, err
    assert r.stdout == plain.stdout
    assert "cannot write the cache" in err and "Traceback" not in err
    assert os.path.getsize(path) == size


# -- one bad take ----------------------------------------------------------------------------

def test_a_two_frame_take_is_named_and_keep_going_computes_the_rest(lib):
    _two_frames(lib / "16_15.amc", lib / "16_99.amc")
    args = ["distance", "--metric", "shape", "-M", "20", *TAKES, "16_99.amc"]
    line = assert_refused_cleanly(lib, args + ["-o", "m.csv"], ["16_99.amc"])
    assert "curve 3" not in line
    r = run(*args, "--keep-going", cwd=lib, cpu=60)
    err = r.stderr.decode()
    assert r.returncode == 1 and "Traceback" not in err and "16_99.amc" in err
    assert matrix_io.read_matrix(r.stdout.decode()).names == ("16_01", "16_15", "16_35")


# -- indexes ---------------------------------------------------------------------------------

def _index(lib, **change) -> str:
    """An index of the samples (open, M = 20), with arrays replaced by ``change``."""
    cs = dataset.load_set([str(lib / t) for t in TAKES], dist.options("open", 20).curve)
    dataset.save_index(cs, str(lib / "db.npz"))
    with np.load(lib / "db.npz", allow_pickle=False) as z:
        arrays = {k: z[k] for k in z.files}
    arrays.update(change)
    os.unlink(lib / "db.npz")
    np.savez_compressed(lib / "db.npz", **arrays)
    return arrays


def test_an_index_whose_curves_disagree_with_its_sample_count_is_refused(lib):
    arrays = _index(lib)
    _index(lib, curves=arrays["curves"][:, ::2])
    assert_refused_cleanly(lib, ["distance", *ARGS, "db.npz"], ["db.npz", "--samples 20"])


def test_an_index_of_20000_zero_curves_is_refused_within_the_bounds(lib):
    arrays = _index(lib)
    n = 20_000
    zeros = np.zeros((n,) + arrays["curves"].shape[1:])
    names = np.array([f"z{i}" for i in range(n)])
    _index(lib, curves=zeros, names=names, paths=names, sha256=names,
           keys=np.array([f"{i:064x}" for i in range(n)]))
    assert os.path.getsize(lib / "db.npz") < 2 * 2**20
    assert_refused_cleanly(lib, ["distance", *ARGS, "--query", "16_01.amc", "db.npz"],
                           ["db.npz"])


def test_nan_curves_in_an_index_are_named_and_keep_going_computes_the_rest(lib):
    arrays = _index(lib)
    curves = arrays["curves"].copy()
    curves[1, 3, 0] = np.nan
    _index(lib, curves=curves)
    name = str(arrays["paths"][1])
    line = assert_refused_cleanly(lib, ["distance", *ARGS, "db.npz"], [name, "NaN"])
    assert "curve 1" not in line
    r = run("distance", *ARGS, "db.npz", "--keep-going", cwd=lib, cpu=60)
    assert r.returncode == 1 and name in r.stderr.decode()
    assert len(matrix_io.read_matrix(r.stdout.decode()).names) == 2


# -- loopify: all or nothing -------------------------------------------------------------------

def test_loopify_with_an_unwritable_report_leaves_no_loop(lib):
    before = state(lib)
    r = run("loopify", "16_15.amc", "-o", "loop.bvh", "--report", "missing/report.json",
            cwd=lib, cpu=60)
    assert_refused(r, ["report.json"])
    assert state(lib) == before


def test_a_two_frame_take_is_named_by_index_and_query(lib):
    _two_frames(lib / "16_15.amc", lib / "16_99.amc")
    takes = [*TAKES, "16_99.amc"]
    line = assert_refused_cleanly(lib, ["index", "-M", "20", *takes, "-o", "db.npz"],
                                  ["16_99.amc"])
    assert "curve 3" not in line
    r = run("index", "-M", "20", *takes, "-o", "db.npz", "--keep-going", cwd=lib, cpu=60)
    assert r.returncode == 1 and "16_99.amc" in r.stderr.decode()
    assert len(dataset.load_index(str(lib / "db.npz"))) == 3
    r = run("distance", "-M", "20", "--query", "16_01.amc", "-k", "1", "16_15.amc",
            "16_35.amc", "16_99.amc", "--keep-going", cwd=lib, cpu=60)
    err = r.stderr.decode()
    assert r.returncode == 1 and "16_99.amc" in err and "Traceback" not in err
    assert r.stdout.count(b"\n") == 2                      # header and one neighbour
