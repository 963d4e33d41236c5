"""Distance pairs on a Dask cluster (``--scheduler tcp://HOST:PORT`` or ``local``).

    run_pairs(prepared, pairs, metric, scheduler, jobs, on_block)   blocks on the cluster
    connect(scheduler, jobs, timeout) -> context manager yielding a Client

The unit of work is :func:`mocapgeo.library.pairs.pair_block`, the very function of a local run,
fed the same canonical pairs: the values are the local ones, bit for bit.  The prepared curves
are scattered once to every worker (``broadcast=True``); each task carries only its (B, 2) pair
indices.  Results are handed to ``on_block`` as they complete (``distributed.as_completed``), so
the matrix, the ``--cache`` file and the progress bar follow the cluster.  ``pair_block`` is
pure, so when a worker is lost the scheduler reruns its unfinished blocks elsewhere and the
outcome is unchanged.

Block rule (:func:`mocapgeo.library.pairs.block_size`): first one probe task per worker thread
times single pairs for :data:`PROBE_SECONDS` (those pairs are results too); the first probe
back gives the seconds per pair the rule needs.

The curves travel as a :class:`Shipment`, which the workers rebuild in aligned memory.
``dask.distributed`` (extra ``distributed``) is imported only here, and only when asked for.
"""

from __future__ import annotations

import contextlib
import copy
import logging
import re
import time
import warnings
from collections.abc import Callable

import numpy as np
from threadpoolctl import threadpool_limits

from mocapgeo import __version__
from mocapgeo.errors import MocapError
from mocapgeo.library.pairs import block_size, pair_block
from mocapgeo.threads import BLAS_THREADS

#: how long the probe task times pairs, one at a time, after a warm-up pair (seconds)
PROBE_SECONDS = 0.5
#: most pairs sent to the probe task (it rarely gets through more in PROBE_SECONDS)
PROBE_MAX_PAIRS = 4096
#: how long to wait for the scheduler to answer (Dask's time syntax; the default of
#: ``connect_timeout``)
CONNECT_TIMEOUT = "10s"
#: how long to wait for a first worker on a remote cluster (seconds)
WORKER_TIMEOUT = 60.0
#: the value of ``--scheduler`` that starts a LocalCluster on this machine
LOCAL = "local"
#: what a scheduler address looks like: tcp://host:port, tls://..., or host:port
ADDRESS = re.compile(r"^(?:[a-z][a-z0-9+.-]*://\S+|[\w.\-]+:\d+|\[[0-9a-fA-F:]+\]:\d+)$")
#: the level below which a LocalCluster's own log lines are not shown: its shutdown logs
#: warnings and tracebacks (workers killed, comms closed) that say nothing about the result,
#: and every failure of a block comes back as a result
SHUTDOWN_LOG_LEVEL = logging.CRITICAL
#: the only interface a LocalCluster listens on
LOOPBACK = "127.0.0.1"

OnBlock = Callable[[np.ndarray, tuple[np.ndarray, list[tuple[int, str]]]], None]


def check_address(scheduler: str) -> str:
    """``scheduler`` if it is 'local' or looks like a scheduler address, else MocapError."""
    if scheduler == LOCAL or ADDRESS.match(scheduler):
        return scheduler
    raise MocapError(f"the scheduler must be 'local' or a Dask scheduler address such as "
                     f"tcp://HOST:8786, not {scheduler!r}")


def _import_distributed():
    try:
        import distributed
    except ImportError:
        raise MocapError("a Dask scheduler needs dask.distributed: pip install "
                         "'mocapgeo[distributed]'") from None
    return distributed


@contextlib.contextmanager
def connect(scheduler: str, jobs: int = 1, *, timeout: str = CONNECT_TIMEOUT):
    """A Client of the scheduler at ``scheduler``, or of a new LocalCluster when 'local'.

    timeout: how long to wait for the scheduler to answer (Dask's time syntax, e.g. '10s').

    local: ``jobs`` worker processes of one thread each, on 127.0.0.1, no dashboard; it is shut
    down on exit.  A remote cluster must have at least one worker within WORKER_TIMEOUT.  The
    workers must run this mocapgeo version (MocapError otherwise: values could differ).
    """
    distributed = _import_distributed()
    check_address(scheduler)
    with contextlib.ExitStack() as stack:
        if scheduler == LOCAL:
            with warnings.catch_warnings():
                # the scheduler's HTTP endpoint (no dashboard) moves off a busy port 8787
                warnings.filterwarnings("ignore", message="Port .* is already in use")
                cluster = stack.enter_context(distributed.LocalCluster(
                    n_workers=max(1, int(jobs)), threads_per_worker=1, processes=True,
                    host=LOOPBACK, scheduler_port=0, dashboard_address=None,
                    silence_logs=SHUTDOWN_LOG_LEVEL))
            address = cluster.scheduler_address
        else:
            address = scheduler
        try:
            client = stack.enter_context(distributed.Client(
                address, timeout=timeout, set_as_default=False))
        except (OSError, TimeoutError, ValueError) as e:
            raise MocapError(f"cannot reach the Dask scheduler at {address}: "
                             f"{e or type(e).__name__}") from None
        try:
            client.wait_for_workers(1, timeout=WORKER_TIMEOUT)
        except (OSError, TimeoutError) as e:
            raise MocapError(f"the Dask scheduler at {address} has no worker "
                             f"({e or 'timed out'})") from None
        _check_versions(client)
        yield client


def _worker_version() -> str:
    return __version__


def _check_versions(client) -> None:
    try:
        versions = client.run(_worker_version)
    except Exception as e:  # noqa: BLE001 - whatever a worker raises: it cannot run mocapgeo
        raise MocapError(f"the Dask workers cannot run mocapgeo ({type(e).__name__}: {e}); "
                         "install the same mocapgeo on every worker") from None
    wrong = {a: v for a, v in versions.items() if v != __version__}
    if wrong:
        a, v = min(wrong.items())
        raise MocapError(f"Dask worker {a} runs mocapgeo {v}, this is {__version__}; "
                         "the values could differ (install the same version everywhere)")


def probe_block(prepared, pairs: np.ndarray, metric: str, seconds: float = PROBE_SECONDS):
    """Time pairs one at a time: (n done, (values, failures), seconds per pair).

    The first pair warms up (numba loads or compiles its code) and is not timed unless it is
    the only one; then at least one pair is timed, and more until ``seconds`` have passed or
    ``pairs`` (B, 2) is exhausted.
    Each pair is computed alone by pair_block, so the values are those of any other block.
    """
    pairs = np.asarray(pairs, dtype=np.intp).reshape(-1, 2)
    values, failures = [], []
    t0 = time.perf_counter()
    t1 = None
    k = 0
    while k < len(pairs) and (k < 2 or time.perf_counter() - t1 < seconds):
        v, f = pair_block(prepared, pairs[k:k + 1], metric)
        values.append(v)
        failures.extend((k, msg) for _, msg in f)
        k += 1
        if t1 is None:
            t1 = time.perf_counter()
    timed = k - 1
    cost = (time.perf_counter() - t1) / timed if timed else t1 - t0
    return k, (np.concatenate(values), failures), cost


class Shipment:
    """Prepared curves as sent to the workers, rebuilt there in freshly allocated arrays.

    Dask hands numpy arrays over in the buffers they arrived in, which can be misaligned (seen:
    35 bytes off a 64-byte boundary), and numpy is ~25 % slower on misaligned float64 (the
    'open' metric, measured).  Unpickling goes through :func:`_realigned`, which deep-copies
    the arrays into aligned memory once per worker.
    """

    def __init__(self, prepared):
        self.prepared = prepared

    def __reduce__(self):
        return _realigned, (self.prepared,)


def _realigned(prepared) -> Shipment:
    return Shipment(copy.deepcopy(prepared))


def _block_task(shipment: Shipment, pairs: np.ndarray, metric: str):
    with threadpool_limits(BLAS_THREADS):   # the cluster's workers may run any BLAS setting
        return pair_block(shipment.prepared, pairs, metric)


def _probe_task(shipment: Shipment, pairs: np.ndarray, metric: str):
    with threadpool_limits(BLAS_THREADS):
        return probe_block(shipment.prepared, pairs, metric)


def run_pairs(prepared, pairs: np.ndarray, metric: str, scheduler: str, jobs: int = 1,
              on_block: OnBlock | None = None, block: int | None = None,
              client=None, *, connect_timeout: str = CONNECT_TIMEOUT) -> np.ndarray:
    """Distances of ``pairs`` (P, 2) (indices into ``prepared``, canonical order) on Dask.

    prepared: from :func:`mocapgeo.library.dataset.metric_data`; scheduler: 'local' (a LocalCluster
    of ``jobs`` workers) or an address; on_block(rows, (values, failures)) is called in this
    process as each block completes, rows (B,) indexing ``pairs``, failures [(row in block,
    message)] as from pair_block.  block: pairs per block (skips the probe), default by the
    rule.  client: an existing distributed Client to use instead of ``scheduler``;
    connect_timeout: for :func:`connect`.
    Returns (P,) float64 distances, NaN where a pair failed.
    """
    pairs = np.asarray(pairs, dtype=np.intp).reshape(-1, 2)
    out = np.full(len(pairs), np.nan)
    if not len(pairs):
        return out

    def deliver(rows, result):
        out[rows] = result[0]
        if on_block is not None:
            on_block(rows, result)

    if client is None:
        with connect(scheduler, jobs, timeout=connect_timeout) as c:
            _run(c, prepared, pairs, metric, deliver, block)
    else:
        _run(client, prepared, pairs, metric, deliver, block)
    return out


def _stopped(why: str) -> str:
    return f"{why}; the blocks finished so far are kept in the pair cache, if one is given"


def _lost(why: str) -> str:
    return _stopped(f"lost the Dask cluster ({why})")


def _run(client, prepared, pairs: np.ndarray, metric: str, deliver, block: int | None) -> None:
    """Scatter, probe (unless ``block`` is given), submit blocks, deliver results as they come.

    One probe per worker thread, on its own slice of the pairs, so no thread idles while the
    cost is measured; the first probe back sets the block size, each probe's untouched tail
    is then cut into blocks like the rest.
    """
    distributed = _import_distributed()

    [data] = client.scatter([Shipment(prepared)], broadcast=True, hash=False)
    threads = max(1, sum(client.nthreads().values()))
    done = distributed.as_completed(loop=client.loop, with_results=True)
    jobs: dict = {}  # future -> (is a probe, rows of pairs)

    def submit(rows: np.ndarray, probe: bool = False) -> None:
        if probe:
            fut = client.submit(_probe_task, data, pairs[rows], metric, pure=False)
        else:
            fut = client.submit(_block_task, data, pairs[rows], metric)
        jobs[fut] = (probe, rows)
        done.add(fut)

    def submit_blocks(rows: np.ndarray) -> None:
        for s in range(0, len(rows), block):
            submit(rows[s:s + block])

    rows = np.arange(len(pairs))
    if block is None:
        share = min(PROBE_MAX_PAIRS, -(-len(pairs) // threads))
        probed = min(len(pairs), share * threads)
        for s in range(0, probed, share):
            submit(rows[s:s + share], probe=True)
        rest = rows[probed:]
    else:
        submit_blocks(rows)
    try:
        for fut, result in done:
            if fut.status != "finished":  # cancelled: the scheduler went away
                raise MocapError(_lost(f"a block was {fut.status}"))
            probe, rows = jobs.pop(fut)
            if not probe:
                deliver(rows, result)
                continue
            n, result, cost = result
            deliver(rows[:n], result)
            if block is None:
                block = block_size(len(pairs) - n, threads, cost)
                submit_blocks(rest)
            submit_blocks(rows[n:])
    except distributed.KilledWorker as e:
        raise MocapError(_stopped(f"Dask gave up on a block whose workers kept dying ({e})")
                         ) from None
    except (distributed.client.FutureCancelledError, OSError, TimeoutError) as e:
        raise MocapError(_lost(f"{type(e).__name__}: {e}")) from None
    finally:
        if jobs:
            client.cancel(list(jobs))
        client.cancel([data])
