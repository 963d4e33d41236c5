"""Running many distance pairs: in this process, on a process pool, or on a Dask cluster.

    compute_pairs(curve_set, pairs, opts, jobs, cache, ...) -> (P,) distances

The pairs are put in canonical order, cut into blocks (:func:`mocapgeo.library.pairs.block_size`)
and each block computed by :func:`mocapgeo.library.pairs.pair_block`, wherever it runs, so a
value never depends on the executor, ``jobs`` or the block it was in.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from concurrent.futures import as_completed

import numpy as np
from threadpoolctl import threadpool_limits

from mocapgeo.library import dask_backend
from mocapgeo.library.dataset import CurveSet, metric_data
from mocapgeo.library.pairs import block_size, canonical, pair_block
from mocapgeo.library.workers import stop_pool, worker_pool
from mocapgeo.threads import BLAS_THREADS

#: rough seconds per pair at M = 100 on one core (bench/matrix.py), to decide on a pool
PAIR_SECONDS = {"l2": 2e-5, "open": 3e-5, "closed": 0.06, "shape": 0.03}
#: serial work (estimated seconds) below which -j runs in-process: a process pool takes ~0.5 s
#: (the default of ``pool_min_seconds``)
POOL_MIN_SECONDS = 2.0

_WORKER: dict = {}


def _init_worker(prepared, metric: str) -> None:
    threadpool_limits(BLAS_THREADS)  # for library callers too, whose environment may not say
    _WORKER["prepared"] = prepared
    _WORKER["metric"] = metric


def _worker_block(pairs: np.ndarray):
    return pair_block(_WORKER["prepared"], pairs, _WORKER["metric"])


def compute_pairs(cs: CurveSet, pairs: Sequence[tuple[int, int]], opts,
                  jobs: int = 1, cache=None,
                  progress: Callable[[int, int], None] | None = None,
                  on_failure: Callable[[int, int, str], None] | None = None,
                  prepared=None, scheduler: str | None = None, preparation=None, *,
                  pool_min_seconds: float = POOL_MIN_SECONDS,
                  connect_timeout: str = dask_backend.CONNECT_TIMEOUT) -> np.ndarray:
    """Distances of ``pairs`` (indices into ``cs``) -> (P,) float64, NaN where a pair failed.

    opts: the :class:`mocapgeo.library.distance.DistanceOptions` (its ``metric`` is used).

    Each pair is put in canonical order first; pairs found in ``cache`` (a PairCache) are not
    recomputed, new ones are added to it block by block.  jobs > 1 runs the blocks on a
    process pool (forkserver), the prepared curves sent once to each worker.  progress(done,
    total) is called as blocks finish; on_failure(i, j, message) for each failed pair.
    scheduler: run the blocks on Dask instead ('local' or tcp://HOST:PORT, see
    :mod:`mocapgeo.library.dask_backend`; ``jobs`` is then the LocalCluster's worker count).
    prepared: the curves' ``metric_data``, if already made; else, when a pair is not in the
    cache, ``preparation.of(cs)`` (a :class:`mocapgeo.library.dataset.Preparation`) or
    ``metric_data``.
    pool_min_seconds: estimated serial work (seconds) below which jobs > 1 still runs
    in-process; connect_timeout: how long to wait for the Dask scheduler (Dask's time syntax).
    """
    canon = np.array([canonical(cs.keys, i, j) for i, j in pairs], dtype=np.intp).reshape(-1, 2)
    values = np.full(len(canon), np.nan)
    todo = []
    for r, (i, j) in enumerate(canon):
        hit = None if cache is None else cache.get(cs.keys[i], cs.keys[j])
        if hit is None:
            todo.append(r)
        else:
            values[r] = hit
    total, done = len(canon), len(canon) - len(todo)
    if progress:
        progress(done, total)
    if not todo:
        return values
    if prepared is None and preparation is not None:
        prepared = preparation.of(cs)
    elif prepared is None:
        prepared = metric_data(cs.curves, opts.metric, cs.options.route_weight)
    todo = np.asarray(todo, dtype=np.intp)
    workers = max(1, min(int(jobs), len(todo)))
    if len(todo) * PAIR_SECONDS[opts.metric] < pool_min_seconds:
        workers = 1  # starting the pool would cost more than it saves
    size = block_size(len(todo), workers, PAIR_SECONDS[opts.metric])
    blocks = [todo[s:s + size] for s in range(0, len(todo), size)]

    def finish(rows, result):
        nonlocal done
        vals, fails = result
        values[rows] = vals
        failed = {r for r, _ in fails}
        for r, msg in fails:
            i, j = canon[rows[r]]
            if on_failure:
                on_failure(int(i), int(j), msg)
        if cache is not None:
            cache.put([(cs.keys[canon[rows[r]][0]], cs.keys[canon[rows[r]][1]], float(vals[r]))
                       for r in range(len(rows)) if r not in failed])
        done += len(rows)
        if progress:
            progress(done, total)

    if scheduler is not None:
        dask_backend.run_pairs(prepared, canon[todo], opts.metric, scheduler, jobs=jobs,
                               on_block=lambda idx, result: finish(todo[idx], result),
                               connect_timeout=connect_timeout)
        return values
    if workers == 1:
        for rows in blocks:
            finish(rows, pair_block(prepared, canon[rows], opts.metric))
        return values
    with worker_pool(workers, _init_worker, (prepared, opts.metric)) as pool:
        try:
            futures = {pool.submit(_worker_block, canon[rows]): rows for rows in blocks}
            for fut in as_completed(futures):
                finish(futures[fut], fut.result())
        except BaseException:
            stop_pool(pool)           # interrupted: the blocks in flight are not waited for
            raise
    return values
