"""SIGTERM and SIGINT to a running ``distance`` (-j 2 and -j 1), from a Popen driver: exit 143 /
130 with one line, no process of the run left 5 s later (the forkserver, the resource tracker
and the workers included), and the cache resumes to the matrix an uninterrupted run gives.
SIGKILL of the parent: the workers notice (kernel death signal, watchdog) and end too.  The
same for a `loopify -j 2` batch, which leaves only whole loops behind."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import pytest
from _tool import SAMPLES, WALL_SECONDS, env

#: copies of each sample take (each a distinct file): 15 takes, 105 pairs, enough for a pool
COPIES = 5
#: seconds after the run's end by which every process of it must be gone
GRACE_SECONDS = 5


@pytest.fixture(scope="module")
def library(tmp_path_factory):
    folder = tmp_path_factory.mktemp("many")
    (folder / "16.asf").write_bytes((SAMPLES / "16.asf").read_bytes())
    for k in range(COPIES):
        for take in ("16_01", "16_15", "16_35"):
            data = (SAMPLES / f"{take}.amc").read_bytes()
            (folder / f"{take}c{k}.amc").write_bytes(f"# copy {k}\n".encode() + data)
    return folder


def _group(pgid: int) -> list[int]:
    """Live (non-zombie) processes of process group ``pgid``, from /proc."""
    out = []
    for d in os.listdir("/proc"):
        if not d.isdigit():
            continue
        try:
            with open(f"/proc/{d}/stat", "rb") as fh:
                stat = fh.read()
        except OSError:
            continue
        fields = stat[stat.rfind(b")") + 2:].split()
        if int(fields[2]) == pgid and fields[0] not in (b"Z", b"X"):
            out.append(int(d))
    return out


def _start(library, cache, jobs):
    return subprocess.Popen([sys.executable, "-m", "mocapgeo", "distance", "-j", str(jobs),
                             "--cache", str(cache), str(library)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, env=env(), start_new_session=True)


def _wait_for_blocks(p, cache) -> None:
    """Until the run has stored a block of pairs (then it is in the middle of its work)."""
    t0 = time.monotonic()
    while time.monotonic() - t0 < WALL_SECONDS:
        files = list(cache.glob("*.jsonl")) if cache.is_dir() else []
        if files and files[0].stat().st_size > 0:
            return
        assert p.poll() is None, p.stderr.read().decode()
        time.sleep(0.1)
    raise AssertionError("no block finished")


@pytest.fixture(scope="module")
def reference(library):
    r = subprocess.run([sys.executable, "-m", "mocapgeo", "distance", str(library)],
                       capture_output=True, env=env(), timeout=WALL_SECONDS * 2, check=False)
    assert r.returncode == 0, r.stderr.decode()
    return r.stdout


def _kill_the_parent_and_see_its_workers_end(p) -> None:
    """SIGKILL the run's main process; within GRACE_SECONDS no other process of its group may
    be left (the driver does not reap the parent yet: a zombie parent must count as gone), and
    its pipes are closed (no hang)."""
    os.kill(p.pid, signal.SIGKILL)
    deadline = time.monotonic() + GRACE_SECONDS
    while [q for q in _group(p.pid) if q != p.pid] and time.monotonic() < deadline:
        time.sleep(0.2)
    assert [q for q in _group(p.pid) if q != p.pid] == []
    p.communicate(timeout=WALL_SECONDS)


@pytest.mark.parametrize("jobs", [2, 1])
@pytest.mark.parametrize("sig, code", [(signal.SIGTERM, 143), (signal.SIGINT, 130)])
def test_a_signal_ends_the_run_and_all_its_processes_and_the_cache_resumes(
        library, reference, tmp_path, jobs, sig, code):
    cache = tmp_path / "cache"
    p = _start(library, cache, jobs)
    try:
        _wait_for_blocks(p, cache)
        os.kill(p.pid, sig)
        out, err = p.communicate(timeout=WALL_SECONDS)
    finally:
        if p.poll() is None:
            os.killpg(p.pid, signal.SIGKILL)
    err = err.decode()
    assert p.returncode == code, err
    assert "Traceback" not in err and "SystemError" not in err
    assert err.strip().splitlines()[-1] in ("mocapgeo: terminated", "mocapgeo: interrupted")
    assert out == b""                                   # no matrix from an interrupted run
    time.sleep(GRACE_SECONDS)
    assert _group(p.pid) == []
    resumed = subprocess.run([sys.executable, "-m", "mocapgeo", "distance", "-j", str(jobs),
                              "--cache", str(cache), str(library)], capture_output=True,
                             env=env(), timeout=WALL_SECONDS * 2, check=False)
    assert resumed.returncode == 0, resumed.stderr.decode()
    assert resumed.stdout == reference


def test_sigkill_of_the_parent_leaves_no_worker(library, tmp_path):
    cache = tmp_path / "cache"
    p = _start(library, cache, 2)
    try:
        _wait_for_blocks(p, cache)
        _kill_the_parent_and_see_its_workers_end(p)
    finally:
        if p.poll() is None:
            os.killpg(p.pid, signal.SIGKILL)


#: inputs of the loopify batch: enough that a signal finds both workers busy
LOOP_INPUTS = 12


@pytest.fixture
def loop_batch(tmp_path):
    """LOOP_INPUTS distinct takes beside their skeleton, and an empty output folder."""
    folder = tmp_path / "takes"
    folder.mkdir()
    (folder / "16.asf").write_bytes((SAMPLES / "16.asf").read_bytes())
    takes = []
    for k in range(LOOP_INPUTS):
        take = ("16_15", "16_35")[k % 2]
        path = folder / f"{take}c{k}.amc"
        path.write_bytes(f"# copy {k}\n".encode() + (SAMPLES / f"{take}.amc").read_bytes())
        takes.append(path)
    out = tmp_path / "loops"
    out.mkdir()
    return takes, out


def _start_loopify(takes, out):
    return subprocess.Popen([sys.executable, "-m", "mocapgeo", "loopify", "-j", "2", "-o",
                             str(out), *map(str, takes)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, env=env(), start_new_session=True)


def _end_group(p) -> None:
    """SIGKILL whatever of ``p``'s process group is left (after a failed check)."""
    try:
        os.killpg(p.pid, signal.SIGKILL)
    except ProcessLookupError:
        pass
    p.wait(timeout=WALL_SECONDS)


def _wait_for_a_loop(p, out) -> None:
    """Until the batch has written its first loop (then both workers are at work)."""
    t0 = time.monotonic()
    while time.monotonic() - t0 < WALL_SECONDS:
        if any(f.suffix == ".bvh" for f in out.iterdir()):
            return
        assert p.poll() is None, p.stderr.read().decode()
        time.sleep(0.05)
    raise AssertionError("no loop written")


def _complete_loops_only(out, takes) -> None:
    """Every file left in ``out`` is a whole loop of one of the inputs (no temporary file,
    nothing cut short), and some inputs were never looped."""
    from mocapgeo.io import load

    names = sorted(f.name for f in out.iterdir())
    assert all(n.endswith("_loop.bvh") for n in names), names
    assert 0 < len(names) < len(takes)
    for n in names:
        assert load(str(out / n)).n_frames > 1


def test_sigterm_ends_a_loopify_pool_and_leaves_only_whole_loops(loop_batch):
    takes, out = loop_batch
    p = _start_loopify(takes, out)
    try:
        _wait_for_a_loop(p, out)
        os.kill(p.pid, signal.SIGTERM)
        _, err = p.communicate(timeout=WALL_SECONDS)
    finally:
        _end_group(p)
    err = err.decode()
    assert p.returncode == 143, err
    assert "Traceback" not in err
    assert err.strip().splitlines()[-1] == "mocapgeo: terminated"
    time.sleep(GRACE_SECONDS)
    assert _group(p.pid) == []
    _complete_loops_only(out, takes)


def test_sigkill_of_a_loopify_parent_leaves_no_worker(loop_batch):
    takes, out = loop_batch
    p = _start_loopify(takes, out)
    try:
        _wait_for_a_loop(p, out)
        _kill_the_parent_and_see_its_workers_end(p)
    finally:
        _end_group(p)
