"""``mocapgeo distance --scheduler tcp://...`` against a real dask.distributed cluster.

The test starts a LocalCluster of two worker processes (one thread each, 127.0.0.1 only) and
runs the installed command line against its address, as a user with a cluster does: the matrix
file must hold the bytes of ``-j 1``, also when a worker is killed (SIGKILL) mid-run.
"""

from __future__ import annotations

import os
import signal
import subprocess
import time

import pytest
from conftest import MOCAPGEO, ROOT, SAMPLES, SUBJECT16, needs_shared

distributed = pytest.importorskip(
    "distributed", reason="dask.distributed is not installed (pip install 'mocapgeo[distributed]')")

pytestmark = pytest.mark.filterwarnings("ignore:Port .* is already in use")

SAMPLE_FILES = [str(SAMPLES / f) for f in ("16_01.amc", "16_15.amc", "16_35.amc")]
#: subject-16 takes of the killed-worker run: 190 pairs, a few seconds on two workers, so
#: the job is still running when the first blocks are in the cache (the probe's)
KILL_TAKES = 20
#: how long the test waits for anything (seconds): a hung run fails instead of hanging
TIMEOUT = 300


def _command(paths, *args) -> list[str]:
    return [*MOCAPGEO, "distance", *paths, *map(str, args)]


def _run(paths, *args) -> subprocess.CompletedProcess:
    return subprocess.run(_command(paths, *args), cwd=ROOT, capture_output=True, text=True,
                          timeout=TIMEOUT, check=False)


def _cache_lines(folder) -> int:
    return sum(f.read_bytes().count(b"\n") for f in folder.glob("pairs-*.jsonl"))


@pytest.mark.parametrize("metric", ["l2", "shape"])
def test_scheduler_address_gives_the_bytes_of_one_job(cluster, metric, tmp_path):
    address, _ = cluster
    assert address.startswith("tcp://127.0.0.1:")
    serial = _run(SAMPLE_FILES, "--metric", metric, "-j", "1", "-o", "-")
    assert serial.returncode == 0, serial.stderr
    out = tmp_path / "m.csv"
    on = _run(SAMPLE_FILES, "--metric", metric, "--scheduler", address, "-o", out, "-v")
    assert on.returncode == 0, on.stderr
    assert "Traceback" not in on.stderr
    assert f"with Dask at {address}" in on.stderr
    assert out.read_bytes() == serial.stdout.encode()


@needs_shared
def test_a_worker_killed_mid_run_leaves_the_matrix_of_one_job(cluster, tmp_path):
    address, client = cluster
    takes = sorted(str(p) for p in SUBJECT16.glob("*.amc"))[:KILL_TAKES]
    paths = [str(tmp_path / "takes.npz")]   # read once: the runs below compute pairs only
    made = subprocess.run([*MOCAPGEO, "index", *takes, "-o", *paths], cwd=ROOT,
                          capture_output=True, text=True, timeout=TIMEOUT, check=False)
    assert made.returncode == 0, made.stderr
    serial = _run(paths, "-j", "1", "-o", "-")
    assert serial.returncode == 0, serial.stderr
    client.wait_for_workers(2, timeout=TIMEOUT)
    pids = client.run(os.getpid)
    cache, out = tmp_path / "cache", tmp_path / "m.csv"
    job = subprocess.Popen(_command(paths, "--scheduler", address, "--cache", cache, "-o", out),
                           cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + TIMEOUT
        busy = []
        # the first blocks are in the cache and a worker holds a block: kill that one
        while not (_cache_lines(cache) and busy) and job.poll() is None \
                and time.monotonic() < deadline:
            time.sleep(0.02)
            busy = [a for a, keys in client.processing().items() if keys]
        victim = pids[(busy or sorted(pids))[0]]
        os.kill(victim, signal.SIGKILL)
        running = job.poll() is None
        _, err = job.communicate(timeout=TIMEOUT)
    finally:
        if job.poll() is None:
            job.kill()
            job.wait()
    assert running and busy, "the job ended before a busy worker was killed: give it more pairs"
    if job.returncode != 0:   # Dask gave up: one line, and the finished blocks are kept
        lines = [ln for ln in err.splitlines() if ln.strip()]
        assert len(lines) == 1 and "Traceback" not in err, err
        again = _run(paths, "--scheduler", address, "--cache", cache, "-o", out)
        assert again.returncode == 0, again.stderr
    else:
        assert "Traceback" not in err, err
    assert out.read_bytes() == serial.stdout.encode()
    client.wait_for_workers(2, timeout=TIMEOUT)   # the nanny restarted the killed worker
    assert victim not in client.run(os.getpid).values()
