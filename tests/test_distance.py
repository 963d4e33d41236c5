"""Distances between motions: matrix files, the pair cache, the index, and the metrics."""

from __future__ import annotations

import json

import numpy as np
import pytest
from conftest import SAMPLES, SUBJECT16, needs_shared
from hypothesis import given, settings
from hypothesis import strategies as st

from mocapgeo.errors import MocapError
from mocapgeo.io import matrix as matrix_io
from mocapgeo.io.pair_cache import PairCache
from mocapgeo.library import compute, dataset
from mocapgeo.library import distance as dist
from mocapgeo.library.dataset import CurveSet
from mocapgeo.library.motion_curves import CurveOptions
from mocapgeo.library.pairs import PAIR_FUNCTIONS, block_size, pair_block

M = 40


def synthetic_set(n_curves=6, m=M, n=7, seed=0) -> CurveSet:
    """n_curves smooth periodic-ish angle curves (m+1, n) with distinct content keys."""
    rng = np.random.default_rng(seed)
    t = np.linspace(0.0, 1.0, m + 1)[:, None]
    curves = np.stack([
        rng.uniform(-1, 1, n) + 0.5 * np.sin(2 * np.pi * (rng.integers(1, 3) * t
                                                          + rng.uniform(0, 1, n)))
        for _ in range(n_curves)])
    names = tuple(f"m{i:02d}" for i in range(n_curves))
    keys = tuple(f"{(i * 7919) % 97:064x}" for i in range(n_curves))
    return CurveSet(names, tuple(n + ".amc" for n in names), ("",) * n_curves, keys, curves,
                    CurveOptions(m, route_weight=0))


# -- matrix files ------------------------------------------------------------------------------

def random_matrix(n, seed):
    rng = np.random.default_rng(seed)
    a = rng.uniform(0, 3, (n, n)) ** 3
    m = np.triu(a, 1)
    return m + m.T


@settings(deadline=None, max_examples=30)
@given(n=st.integers(1, 7), seed=st.integers(0, 2**31), fmt=st.sampled_from(["csv", "json"]),
       names=st.lists(st.text(st.characters(min_codepoint=32), min_size=1, max_size=8)
                      .map(str.strip).filter(bool), min_size=7, max_size=7, unique=True))
def test_matrix_files_round_trip_bit_for_bit(n, seed, fmt, names):
    dm = matrix_io.DistanceMatrix(names[:n], random_matrix(n, seed), metric="open",
                                  options={"samples": 3}, version="x", sha256=["ab"] * n)
    text = matrix_io.dumps_matrix(dm, fmt)
    back = matrix_io.read_matrix(text)
    assert back.names == dm.names
    assert np.array_equal(back.matrix, dm.matrix)
    assert matrix_io.dumps_matrix(back, "csv") == matrix_io.dumps_matrix(dm, "csv")
    if fmt == "json":
        assert (back.metric, back.options, back.sha256) == ("open", {"samples": 3}, dm.sha256)
        assert matrix_io.dumps_matrix(back, "json") == text


def test_csv_layout_and_file_reading(tmp_path):
    dm = matrix_io.DistanceMatrix(["a", "b"], [[0, 0.1], [0.1, 0]])
    p = tmp_path / "d.csv"
    matrix_io.write_matrix(dm, str(p))
    assert p.read_text() == "name,a,b\na,0,0.1\nb,0.1,0\n"
    (tmp_path / "crlf.csv").write_bytes(p.read_bytes().replace(b"\n", b"\r\n"))
    assert np.array_equal(matrix_io.read_matrix(str(tmp_path / "crlf.csv")).matrix, dm.matrix)
    with pytest.raises(MocapError, match="extension"):
        matrix_io.write_matrix(dm, str(tmp_path / "d.txt"))


def test_writers_refuse_nan():
    dm = matrix_io.DistanceMatrix(["a", "b"], [[0, np.nan], [np.nan, 0]])
    for fmt in ("csv", "json"):
        with pytest.raises(ValueError):
            matrix_io.dumps_matrix(dm, fmt)


@pytest.mark.parametrize("text,what", [
    ("name,a,b\na,0,1\n", "rows"),
    ("name,a,b\na,0,1\nc,1,0\n", "row name"),
    ("name,a,b\na,0,x\nb,1,0\n", "not a number"),
    ("name,a,b\na,0,1\nb,2,0\n", "symmetric"),
    ("name,a,b\na,1,1\nb,1,0\n", "diagonal"),
    ("name,a,b\na,0,nan\nb,nan,0\n", "NaN"),
    ("name,a,a\na,0,1\na,1,0\n", "unique"),
    ('{"names": ["a"], "matrix": [[0, 1]]}', "rows of"),
    ('{"names": ["a"]', "invalid JSON"),
    ("   \n", "empty"),
])
def test_bad_matrix_files_give_one_line(text, what):
    with pytest.raises(MocapError, match=what) as e:
        matrix_io.read_matrix(text if "\n" in text else text + "\n")
    assert "\n" not in str(e.value)


@settings(deadline=None, max_examples=60)
@given(cut=st.integers(0, 400), junk=st.text(max_size=5), fmt=st.sampled_from(["csv", "json"]))
def test_damaged_matrix_files_raise_only_mocaperror(cut, junk, fmt):
    dm = matrix_io.DistanceMatrix(["a", "b", "c"], random_matrix(3, 1), metric="l2")
    text = matrix_io.dumps_matrix(dm, fmt)
    damaged = text[:cut] + junk + text[cut + len(junk):]
    try:
        back = matrix_io.read_matrix(damaged + "\n")
    except MocapError as e:
        assert "\n" not in str(e)
    else:
        assert back.matrix.shape[0] == len(back.names)
        assert np.all(np.isfinite(back.matrix))


# -- the pair cache ----------------------------------------------------------------------------

def test_cache_keeps_values_bit_for_bit_and_survives_a_torn_line(tmp_path):
    c = PairCache(str(tmp_path), {"metric": "open", "samples": 10})
    vals = [("a", "b", 0.1 + 0.2), ("a", "c", 1 / 3)]
    c.put(vals)
    with open(c.path, "a") as fh:
        fh.write('{"a": "b", "b": "c", "d": 0.')  # killed mid-line
    again = PairCache(str(tmp_path), {"metric": "open", "samples": 10})
    assert again.get("a", "b") == 0.1 + 0.2 and again.get("a", "c") == 1 / 3
    assert again.get("b", "c") is None and len(again) == 2
    again.put([("b", "c", 2.5)])
    assert PairCache(str(tmp_path), {"metric": "open", "samples": 10}).get("b", "c") == 2.5
    other = PairCache(str(tmp_path), {"metric": "open", "samples": 11})
    assert len(other) == 0 and other.path != c.path


# -- metrics on synthetic curves ---------------------------------------------------------------

@pytest.mark.parametrize("metric", ["l2", "open", "closed", "shape"])
def test_matrix_symmetric_zero_diagonal_and_order_invariant(metric):
    cs = synthetic_set()
    opts = dist.DistanceOptions(metric, cs.options)
    dm = dist.distance_matrix(cs, opts)
    m = dm.matrix
    assert np.array_equal(m, m.T) and np.all(np.diag(m) == 0) and np.all(m[~np.eye(6, dtype=bool)] > 0)
    perm = [3, 0, 5, 1, 4, 2]
    shuffled = dist.distance_matrix(cs.subset(perm), opts)  # inputs in another order
    assert shuffled.names == dm.names and np.array_equal(shuffled.matrix, m)
    # the same curves under reversed names: each pair keeps its value, bit for bit
    renamed = CurveSet(cs.names[::-1], cs.paths, cs.sha256, cs.keys, cs.curves, cs.options)
    r = dist.distance_matrix(renamed, opts).matrix
    assert np.array_equal(r[::-1, ::-1], m)


def test_l2_is_the_trapezoid_l2_norm_and_satisfies_the_triangle_inequality():
    cs = synthetic_set(5)
    m = dist.distance_matrix(cs, dist.DistanceOptions("l2", cs.options)).matrix
    a, b = cs.curves[0], cs.curves[1]
    t = np.linspace(0, 1, M + 1)
    assert m[0, 1] == pytest.approx(np.sqrt(np.trapezoid(np.sum((a - b) ** 2, 1), t)), rel=1e-12)
    for i in range(5):
        for j in range(5):
            assert np.all(m[i, j] <= m[i] + m[:, j] + 1e-12)


@settings(deadline=None, max_examples=20)
@given(offset=st.floats(-3, 3), scale=st.floats(0.2, 5), seed=st.integers(0, 1000))
def test_open_distance_ignores_constant_offsets_and_speed_scale(offset, scale, seed):
    cs = synthetic_set(2, seed=seed)
    a = cs.curves[0]
    moved = offset + scale * a  # same shape of motion, other rest pose and amplitude
    q = dataset.metric_data(np.stack([a, moved, cs.curves[1]]), "open")
    assert pair_block(q, [[0, 1]], "open")[0][0] == pytest.approx(0.0, abs=2e-7)
    d, fails = pair_block(q, [[0, 2], [1, 2]], "open")
    assert not fails and d[0] == pytest.approx(d[1], abs=1e-9)


@settings(deadline=None, max_examples=8)
@given(shift=st.integers(1, M - 1), seed=st.integers(0, 1000))
def test_shape_distance_ignores_the_start_point_of_a_cycle(shift, seed):
    rng = np.random.default_rng(seed)
    t = np.arange(M + 1)[:, None] / M
    phase, amp = rng.uniform(0, 1, 5), rng.uniform(0.3, 1, 5)
    cycle = amp * np.sin(2 * np.pi * (t + phase)) + 0.2 * np.sin(4 * np.pi * (t + phase[::-1]))
    later = amp * np.sin(2 * np.pi * (t + shift / M + phase)) + 0.2 * np.sin(
        4 * np.pi * (t + shift / M + phase[::-1]))
    other = rng.uniform(0.3, 1, 5) * np.sin(2 * np.pi * (2 * t + phase))
    prepared = dataset.metric_data(np.stack([cycle, later, other]), "shape")
    d, fails = pair_block(prepared, [[0, 1], [0, 2]], "shape")
    assert not fails
    assert d[0] < 1e-6 < d[1]


def test_closed_distance_is_a_geodesic_on_closed_curves():
    cs = synthetic_set(3)
    q = dataset.metric_data(cs.curves, "closed")
    from mocapgeo.manifold import closed as closed_curves
    from mocapgeo.manifold import sphere

    assert np.max(np.abs(closed_curves.residual(q))) < 1e-8
    d, _ = pair_block(q, [[0, 1]], "closed")
    chord = float(sphere.distance(q[0], q[1]))
    assert chord - 1e-9 <= d[0] <= np.pi  # not shorter than the great circle of L2


@pytest.mark.parametrize("metric", ["closed", "shape", "open"])
def test_values_do_not_follow_the_content_keys(metric):
    """The keys carry the mocapgeo version; reversing their order (what a version bump could
    do) must leave every value as it was, bit for bit (0.3.0 moved closed ones by 2e-5)."""
    cs = synthetic_set(5)
    opts = dist.DistanceOptions(metric, cs.options)
    m = dist.distance_matrix(cs, opts).matrix
    flipped = CurveSet(cs.names, cs.paths, cs.sha256, tuple(f"{9 - i}" for i in range(5)),
                       cs.curves, cs.options)
    assert np.array_equal(dist.distance_matrix(flipped, opts).matrix, m)


def test_failed_pairs_are_reported_not_written(monkeypatch):
    cs = synthetic_set(4)

    def broken(a, b):
        if a[0, 0] == cs.curves[2][0, 0] or b[0, 0] == cs.curves[2][0, 0]:
            raise ValueError("did not converge")
        return 1.0

    monkeypatch.setitem(PAIR_FUNCTIONS, "l2", broken)
    seen = []
    with pytest.raises(MocapError, match="3 of 6 pairs failed"):
        dist.distance_matrix(cs, dist.DistanceOptions("l2", cs.options), on_failure=seen.append)
    assert len(seen) == 3 and all("m02.amc" in s and "did not converge" in s for s in seen)


def test_block_size_rule():
    shape = compute.PAIR_SECONDS["shape"]
    assert block_size(1, 2, shape) == 1
    assert block_size(1653, 2, shape) == 104          # 8 blocks a worker
    assert block_size(100, 2, shape) == 17            # each at least 0.5 s of work
    assert block_size(10**6, 2, shape) == 2000        # each at most 60 s
    assert all(1 <= block_size(p, w, c) <= p for p in (1, 10, 10**6)
               for w in (1, 2, 64) for c in compute.PAIR_SECONDS.values())


def test_parallel_matrix_equals_serial_and_cache_resumes(tmp_path):
    cs = synthetic_set(7)
    opts = dist.DistanceOptions("closed", cs.options)
    serial = dist.distance_matrix(cs, opts, jobs=1)
    progress = []
    par = dist.distance_matrix(cs, opts, jobs=2, cache=str(tmp_path),
                               progress=lambda d, t: progress.append((d, t)),
                               pool_min_seconds=0.0)   # the pool even for a small job
    assert np.array_equal(serial.matrix, par.matrix)
    assert progress[0] == (0, 21) and progress[-1] == (21, 21)
    # a rerun finds every pair in the cache and computes nothing
    progress.clear()
    again = dist.distance_matrix(cs, opts, cache=str(tmp_path),
                                 progress=lambda d, t: progress.append((d, t)))
    assert progress == [(21, 21)] and np.array_equal(again.matrix, serial.matrix)
    # a grown database computes only the new pairs
    grown = CurveSet.concat([cs, synthetic_set(8, seed=5).subset([7])])
    grown = CurveSet(grown.names[:7] + ("m99",), grown.paths, grown.sha256,
                     grown.keys[:7] + ("f" * 64,), grown.curves, grown.options)
    progress.clear()
    bigger = dist.distance_matrix(grown, opts, cache=str(tmp_path),
                                  progress=lambda d, t: progress.append((d, t)))
    assert progress[0] == (21, 28)
    assert np.array_equal(bigger.matrix[:7, :7], serial.matrix)


def test_pairs_against_one_probe_match_the_matrix_row():
    cs = synthetic_set(6)
    opts = dist.DistanceOptions("open", cs.options)
    dm = dist.distance_matrix(cs, opts)
    values = dist.compute_pairs(cs, [(0, j) for j in range(1, 6)], opts)
    assert np.array_equal(values, dm.matrix[0, 1:])


# -- real files --------------------------------------------------------------------------------

def sample_paths():
    return [str(SAMPLES / f) for f in ("16_01.amc", "16_15.amc", "16_35.amc")]


def test_samples_curves_and_index_round_trip(tmp_path):
    opts = CurveOptions(50, "joints")
    cs = dataset.load_set(sample_paths(), opts)
    assert cs.names == ("16_01", "16_15", "16_35")
    assert cs.curves.shape == (3, 51, cs.curves.shape[2]) and cs.curves.shape[2] > 40
    assert len(set(cs.keys)) == 3 and all(len(s) == 64 for s in cs.sha256)
    ix = tmp_path / "db.npz"
    dataset.save_index(cs, str(ix))
    back = dataset.load_index(str(ix))
    assert back.names == cs.names and back.keys == cs.keys
    assert np.array_equal(back.curves, cs.curves)
    # the root rotation joins with --channels rotations
    wide = dataset.load_set(sample_paths()[:1], CurveOptions(50, "rotations"))
    assert wide.curves.shape[2] == cs.curves.shape[2] + 3
    assert wide.keys[0] != cs.keys[0]


def test_samples_matrix_from_files_equals_matrix_from_index(tmp_path):
    opts = dist.options("open", 50)
    direct = dist.distance_matrix(sample_paths()[::-1], opts)
    ix = tmp_path / "db.npz"
    dataset.save_index(dataset.load_set(sample_paths(), opts.curve), str(ix))
    via = dist.distance_matrix([str(ix)], opts)
    assert direct.names == via.names == ("16_01", "16_15", "16_35")
    assert np.array_equal(direct.matrix, via.matrix)
    with pytest.raises(MocapError, match="samples 50"):
        dist.distance_matrix([str(ix)], dist.options("open", 60))


def test_samples_walk_nearer_run_than_jump():
    dm = dist.distance_matrix(sample_paths(), dist.options("shape", 40))
    jump, walk, run = 0, 1, 2
    assert dm.matrix[walk, run] < dm.matrix[walk, jump]


def test_bad_file_is_one_line_and_keep_going_leaves_it_out(tmp_path):
    bad = tmp_path / "16_99.amc"
    bad.write_text(":FULLY-SPECIFIED\n:DEGREES\n1\nroot 1 2\n")
    (tmp_path / "16.asf").write_text((SAMPLES / "16.asf").read_text())
    paths = sample_paths()[:2] + [str(bad)]
    opts = CurveOptions(20)
    with pytest.raises(MocapError) as e:
        dataset.load_set(paths, opts, asf=str(SAMPLES / "16.asf"))
    assert "16_99.amc" in str(e.value) and "\n" not in str(e.value)
    errors = []
    cs = dataset.load_set(paths, opts, asf=str(SAMPLES / "16.asf"), on_error=errors.append)
    assert len(cs) == 2 and len(errors) == 1


@needs_shared
def test_subject16_nearest_neighbours_share_the_class():
    """A few takes of each class: each one's nearest neighbour under 'shape' is of its class."""
    takes = {"jump": ["16_01", "16_02", "16_05"], "walk": ["16_15", "16_16", "16_21"],
             "run": ["16_35", "16_36", "16_45"]}
    paths = [str(SUBJECT16 / f"{t}.amc") for ts in takes.values() for t in ts]
    label = {t: c for c, ts in takes.items() for t in ts}
    dm = dist.distance_matrix(paths, dist.options("shape", 40))
    m = dm.matrix + np.diag(np.full(len(paths), np.inf))
    for i, name in enumerate(dm.names):
        assert label[dm.names[int(np.argmin(m[i]))]] == label[name]
    doc = json.loads(matrix_io.dumps_matrix(dm, "json"))
    assert doc["sha256"][0] == dataset.file_sha256(str(SUBJECT16 / "16_01.amc"))
