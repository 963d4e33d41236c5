"""Distance pairs on Dask: the same values as a local run, also when a worker dies mid-run."""

from __future__ import annotations

import os
import signal
import subprocess

import numpy as np
import pytest
from conftest import MOCAPGEO, ROOT, SAMPLES, SUBJECT16, needs_shared
from hypothesis import given, settings
from hypothesis import strategies as st

from mocapgeo.errors import MocapError
from mocapgeo.library import dask_backend as db
from mocapgeo.library import dataset, motion_curves
from mocapgeo.library import distance as dist
from mocapgeo.library.pairs import (
    BLOCKS_PER_WORKER,
    MAX_BLOCK_SECONDS,
    MIN_BLOCK_SECONDS,
    block_size,
    pair_block,
)

distributed = pytest.importorskip(
    "distributed", reason="dask.distributed is not installed (pip install 'mocapgeo[distributed]')")

#: a scheduler without dashboard still serves HTTP; it moves off a busy 8787 with a warning
pytestmark = pytest.mark.filterwarnings("ignore:Port .* is already in use")

SAMPLE_FILES = [str(SAMPLES / f) for f in ("16_01.amc", "16_15.amc", "16_35.amc")]
#: subject-16 takes used on the cluster (66 pairs: several blocks, a few seconds of work)
SUBJECT16_TAKES = 12


# -- pure parts (no cluster) -------------------------------------------------------------------

@settings(deadline=None, max_examples=200)
@given(st.integers(1, 10**8), st.integers(1, 5000), st.floats(1e-7, 100.0))
def test_block_rule(n_pairs, threads, cost):
    b = block_size(n_pairs, threads, cost)
    assert 1 <= b <= n_pairs
    low = int(np.ceil(MIN_BLOCK_SECONDS / cost))
    if b < n_pairs:  # a block is never under the minimum of work, unless it is all there is
        assert b >= low
    assert b * cost <= MAX_BLOCK_SECONDS + 1e-9 or b == min(low, n_pairs)
    even = -(-n_pairs // (threads * BLOCKS_PER_WORKER))
    if low <= even and even * cost <= MAX_BLOCK_SECONDS:
        assert b == even  # neither bound binds: ~BLOCKS_PER_THREAD blocks per thread


def test_addresses():
    for ok in ("local", "tcp://127.0.0.1:8786", "tls://sched.example.org:8786", "node7:8786",
               "[::1]:8786"):
        assert db.check_address(ok) == ok
    for bad in ("", "foo", "127.0.0.1", "tcp://", "local host:1"):
        with pytest.raises(MocapError):
            db.check_address(bad)


def test_probe_gives_the_values_of_a_block():
    cs = dataset.load_set(SAMPLE_FILES, motion_curves.CurveOptions(40))
    prepared = dataset.metric_data(cs.curves, "shape")
    pairs = np.array([(0, 1), (0, 2), (1, 2)])
    n, (values, failures), cost = db.probe_block(prepared, pairs, "shape", seconds=10.0)
    assert n == 3 and failures == [] and cost > 0
    assert np.array_equal(values, pair_block(prepared, pairs, "shape")[0])
    n, (values, _), _ = db.probe_block(prepared, pairs, "shape", seconds=0.0)
    assert n == 2  # the warm-up pair, then one timed pair
    assert np.array_equal(values, pair_block(prepared, pairs[:2], "shape")[0])


def test_unreachable_scheduler_is_one_clear_error():
    cs = dataset.load_set(SAMPLE_FILES, motion_curves.CurveOptions(40))
    with pytest.raises(MocapError, match="cannot reach the Dask scheduler at tcp://127.0.0.1:9"):
        dist.distance_matrix(cs, dist.DistanceOptions("l2", cs.options),
                             scheduler="tcp://127.0.0.1:9", connect_timeout="1s")


# -- on a LocalCluster -------------------------------------------------------------------------

def _subject16() -> list[str]:
    return sorted(str(p) for p in SUBJECT16.glob("*.amc"))[:SUBJECT16_TAKES]


@pytest.mark.parametrize("metric", ["l2", "open", "shape"])
def test_samples_matrix_equals_the_local_one(cluster, metric, tmp_path):
    address, _ = cluster
    cs = dataset.load_set(SAMPLE_FILES, motion_curves.CurveOptions())
    opts = dist.DistanceOptions(metric, cs.options)
    local = dist.distance_matrix(cs, opts)
    seen = []
    on = dist.distance_matrix(cs, opts, cache=str(tmp_path), scheduler=address,
                              progress=lambda d, t: seen.append((d, t)))
    assert np.array_equal(on.matrix, local.matrix) and on.names == local.names
    assert seen[0] == (0, 3) and seen[-1] == (3, 3)
    # the cache holds every pair the cluster computed: a rerun needs no cluster at all
    again = dist.distance_matrix(cs, opts, cache=str(tmp_path), scheduler="tcp://0.0.0.0:1")
    assert np.array_equal(again.matrix, local.matrix)


@needs_shared
def test_subject16_matrix_and_query_equal_the_local_ones(cluster):
    address, _ = cluster
    cs = dataset.load_set(_subject16(), motion_curves.CurveOptions())
    opts = dist.DistanceOptions("shape", cs.options)
    local = dist.distance_matrix(cs, opts, jobs=1)
    done = []
    on = dist.distance_matrix(cs, opts, scheduler=address,
                              progress=lambda d, t: done.append(d))
    assert np.array_equal(on.matrix, local.matrix)
    assert done == sorted(done) and done[-1] == len(cs) * (len(cs) - 1) // 2
    assert len(done) >= 3  # the probe and at least one further block stream in
    probe = cs.paths[3]
    near_local = dist.nearest(probe, cs.paths, 4, opts)
    near_on = dist.nearest(probe, cs.paths, 4, opts, scheduler=address)
    assert near_on.names == near_local.names
    assert np.array_equal(near_on.distances, near_local.distances)


def _pairs(n: int) -> np.ndarray:
    iu, ju = np.triu_indices(n, 1)
    return np.stack([iu, ju], axis=1)


@pytest.mark.parametrize("source", ["samples", pytest.param("subject16", marks=needs_shared)])
def test_a_worker_killed_mid_run_costs_nothing_but_time(cluster, source):
    address, client = cluster
    paths = SAMPLE_FILES if source == "samples" else _subject16()
    cs = dataset.load_set(paths, motion_curves.CurveOptions())
    prepared = dataset.metric_data(cs.curves, "shape")
    pairs = _pairs(len(cs))
    if source == "samples":
        pairs = np.concatenate([pairs] * 8)  # enough blocks to kill a worker among them
    expected, _ = pair_block(prepared, pairs, "shape")
    pids = client.run(os.getpid)
    killed = []
    delivered = np.zeros(len(pairs), dtype=int)

    def on_block(rows, result):
        delivered[rows] += 1
        if not killed:  # first result in: kill a worker that is busy with a block
            busy = [a for a, keys in client.processing().items() if keys] or list(pids)
            killed.append(pids[busy[0]])
            os.kill(pids[busy[0]], signal.SIGKILL)

    values = db.run_pairs(prepared, pairs, "shape", address, on_block=on_block, block=1)
    assert killed and np.array_equal(values, expected)
    assert np.all(delivered == 1)  # every block once: none lost, none twice
    client.wait_for_workers(2, timeout=120)  # the nanny restarts the killed worker
    assert killed[0] not in client.run(os.getpid).values()


def test_cli_local_cluster_writes_the_local_bytes(tmp_path):
    def run(*args):
        return subprocess.run([*MOCAPGEO, "distance", *SAMPLE_FILES,
                               "-M", "40", *args], cwd=ROOT, capture_output=True, text=True,
                              timeout=600, check=False)

    local = run("-o", "-")
    assert local.returncode == 0, local.stderr
    out = tmp_path / "m.csv"
    on = run("--scheduler", "local", "-j", "2", "-o", str(out))
    assert on.returncode == 0, on.stderr
    assert "Traceback" not in on.stderr and "distributed." not in on.stderr   # quiet shutdown
    assert out.read_text() == local.stdout
    bad = run("--scheduler", "nowhere")
    assert bad.returncode == 2 and "--scheduler" in bad.stderr
