"""The pruned K-nearest search: its bound is below the shape distance as computed, and its
answer is the brute-force scan's (names, order and values)."""

from __future__ import annotations

import hashlib

import numpy as np
import pytest
from conftest import SAMPLES, SUBJECT16, needs_shared
from core_synth import smooth_curve
from hypothesis import given, settings
from hypothesis import strategies as st

from mocapgeo.library import dataset, motion_curves, search
from mocapgeo.library import distance as dist
from mocapgeo.library.pairs import pair_block
from mocapgeo.manifold import reparam


def _bound(qa: np.ndarray, qb: np.ndarray) -> float:
    cos = float(np.clip(search._norms(qa) @ search._norms(qb), -1.0, 1.0))
    return float(np.arccos(cos))


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2 ** 31), m=st.integers(16, 80), n=st.integers(2, 24),
       amp=st.floats(-0.25, 0.25), start=st.floats(0, 1), scale=st.floats(0.3, 3.0))
def test_bound_is_below_the_computed_distance(seed, m, n, amp, start, scale):
    """b = a warped, started elsewhere and one coordinate scaled: the case where the bound is
    tight (equal to the true distance without the warp); it stays below the computed one."""
    from mocapgeo.manifold import curves

    c = smooth_curve(seed, m, n, closed=True)
    t = curves.sample_times(m, closed=True)
    gamma = start + t + amp * np.sin(2 * np.pi * t) / (2 * np.pi)
    cb = smooth_curve(seed, m, n, closed=True) * 0.0
    for j in range(n):
        cb[:, j] = np.interp(gamma % 1.0, np.append(t, 1.0), np.append(c[:, j], c[0, j]))
    cb[:, seed % n] *= scale
    pa = reparam.prepare(curves.to_srv(c, True).q, closed=True)
    pb = reparam.prepare(curves.to_srv(cb, True).q, closed=True)
    d = reparam.pair_distance(pa, pb)
    assert _bound(pa.q, pb.q) - search.slack(m) <= d


@needs_shared
def test_bound_is_below_the_subject16_distances():
    cs = dataset.load_set(sorted(str(p) for p in SUBJECT16.glob("16_[0-4]?.amc"))[::4],
                          motion_curves.CurveOptions(40))
    prepared = dataset.metric_data(cs.curves, "shape", cs.options.route_weight)
    norms, routes = search.shape_norms(cs.curves, cs.options.route_weight)
    for i in range(len(cs)):
        lb = search.lower_bounds(norms[i], routes[i], norms, routes, cs.options.route_weight, 40)
        for j in range(i + 1, len(cs)):
            d, _ = pair_block(prepared, np.array([[i, j]]), "shape")
            assert lb[j] <= d[0]


def _synthetic_set(n_curves: int, m: int, seed: int) -> dataset.CurveSet:
    """Curves (M+1, 8): 6 joint columns and 2 route columns; every third one a near copy of
    curve 0 (noise), so that the search has something to prune."""
    rng = np.random.default_rng(seed)
    base = smooth_curve(seed, m, 8, closed=False, drift=0.5)
    curves = []
    for i in range(n_curves):
        c = base + 0.02 * rng.normal(size=base.shape) if i % 3 == 0 else \
            smooth_curve(seed + 1 + i, m, 8, closed=False, drift=0.5)
        curves.append(c)
    curves = np.stack(curves)
    keys = [hashlib.sha256(c.tobytes()).hexdigest() for c in curves]
    names = [f"c{i:02d}" for i in range(n_curves)]
    return dataset.CurveSet(tuple(names), tuple(names), tuple(keys), tuple(keys), curves,
                            motion_curves.CurveOptions(m))


@pytest.mark.parametrize("k", [1, 3])
def test_knn_equals_the_brute_force_scan_and_prunes(k):
    cs = _synthetic_set(24, 24, 5)
    probe, db = cs.subset([0]), cs.subset(range(1, len(cs)))
    opts = dist.DistanceOptions("shape", cs.options)
    found = search.knn(probe, db, k, opts)
    every = dist.compute_pairs(cs, [(0, j) for j in range(1, len(cs))], opts)
    order = sorted(range(len(db)), key=lambda r: (every[r], db.names[r]))[:k]
    assert found.names == [db.names[r] for r in order]
    assert np.array_equal(found.distances, every[order])
    assert found.computed < found.candidates


def test_query_through_an_index_equals_the_files(tmp_path):
    """--query on an index (bounds stored) answers as on the files (bounds computed), and an
    index grown by one file keeps the stored bounds of the others."""
    from click.testing import CliRunner

    from mocapgeo.cli.main import cli

    files = sorted(str(p) for p in SAMPLES.glob("*.amc"))
    index = tmp_path / "db.npz"
    runner = CliRunner()
    args = ["-M", "24"]
    r = runner.invoke(cli, ["index", *files[:2], "-o", str(index), *args])
    assert r.exit_code == 0, r.output
    first = search.load_shape_norms(str(index))
    r = runner.invoke(cli, ["index", *files, "-o", str(index), *args])
    assert r.exit_code == 0 and "2 reused" in r.output, r.output
    grown = search.load_shape_norms(str(index))
    assert len(grown) == 3 and all(np.array_equal(grown[key], v) for key, v in first.items())
    on_index = runner.invoke(cli, ["distance", "--query", files[0], "-k", "2", str(index),
                                   *args])
    on_files = runner.invoke(cli, ["distance", "--query", files[0], "-k", "2", *files, *args])
    assert on_index.exit_code == 0 and on_index.stdout == on_files.stdout


def test_knn_prepares_nothing_but_through_its_preparation():
    """The search reads every prepared curve from the Preparation it is given: with the curves
    themselves poisoned (NaN: preparing them again would fail) it still answers as the
    brute-force scan of the real curves, and the Preparation prepares nothing more."""
    cs = _synthetic_set(12, 24, 9)
    opts = dist.DistanceOptions("shape", cs.options)
    prep = dataset.Preparation("shape", cs.options.route_weight)
    prep.of(cs)
    assert prep.made == len(cs)
    poisoned = dataset.CurveSet(cs.names, cs.paths, cs.sha256, cs.keys,
                                np.full_like(cs.curves, np.nan), cs.options)
    probe, db = poisoned.subset([0]), poisoned.subset(range(1, len(cs)))
    found = search.knn(probe, db, 3, opts, preparation=prep)
    assert prep.made == len(cs)
    every = dist.compute_pairs(cs, [(0, j) for j in range(1, len(cs))], opts)
    order = sorted(range(len(db)), key=lambda r: (every[r], db.names[r]))[:3]
    assert found.names == [db.names[r] for r in order]
    assert np.array_equal(found.distances, every[order])


@pytest.mark.parametrize("metric", ["shape", "open"])
def test_query_on_files_prepares_each_curve_once(metric):
    files = sorted(str(p) for p in SAMPLES.glob("*.amc"))
    opts = dist.options(metric, 24)
    prep = dataset.Preparation(metric, opts.curve.route_weight)
    got = dist.nearest(files[1], files, 2, opts, preparation=prep)
    assert prep.made == len(files)   # the probe and the two others, once each
    ref = dist.nearest(files[1], files, 2, opts)
    assert got.probe == ref.probe and got.names == ref.names
    assert np.array_equal(got.distances, ref.distances)
    with pytest.raises(dist.MocapError, match="cannot prepare"):
        dist.nearest(files[1], files, 2, opts, preparation=dataset.Preparation("l2"))


def test_a_preparation_equals_metric_data_and_keeps_what_it_made():
    cs = _synthetic_set(6, 16, 3)
    for metric in ("l2", "open", "shape"):
        for weight in (0.0, 0.25):
            prep = dataset.Preparation(metric, weight)
            part = prep.of(cs.subset([4, 1]))
            whole = prep.of(cs.subset([1, 0, 4, 1]))
            assert prep.made == 3
            ref = dataset.metric_data(cs.curves[[1, 0, 4, 1]], metric, weight)
            ref_part = dataset.metric_data(cs.curves[[4, 1]], metric, weight)
            for got, want in ((whole, ref), (part, ref_part)):
                main_g = got.main if weight else got
                main_w = want.main if weight else want
                if weight:
                    assert np.array_equal(got.route, want.route)
                if metric == "shape":
                    assert all(np.array_equal(a.q, b.q) for a, b in zip(main_g, main_w))
                else:
                    assert np.array_equal(main_g, main_w)
            pairs = np.array([[0, 1], [1, 2], [0, 3]])
            assert np.array_equal(pair_block(whole, pairs, metric)[0],
                                  pair_block(ref, pairs, metric)[0])


def test_a_search_whose_pairs_are_cached_prepares_only_the_probe(tmp_path):
    from mocapgeo.io.pair_cache import PairCache

    cs = _synthetic_set(12, 24, 4)
    opts = dist.DistanceOptions("shape", cs.options)
    probe, db = cs.subset([0]), cs.subset(range(1, len(cs)))
    norms = search.shape_norms(db.curves, cs.options.route_weight)[0]
    cache = PairCache(str(tmp_path), opts.as_dict())
    first = search.knn(probe, db, 3, opts, norms=norms, cache=cache)
    prep = dataset.Preparation("shape", cs.options.route_weight)
    again = search.knn(probe, db, 3, opts, norms=norms, cache=cache, preparation=prep)
    assert prep.made == 1     # the probe's bound; every distance came from the cache
    assert again.names == first.names and np.array_equal(again.distances, first.distances)
