"""Distances between motions: the matrix of all pairs, and the K nearest to a probe.

Metrics (docs/geometry.md §3-§6, the paper's Sec. 4.3), all on curves resampled to M segments
on [0, 1]:

    l2      linear baseline: L2 distance of the joint-angle curves (radians)
    open    arc length on the unit sphere of SRVs, C^o
    closed  geodesic length on the closed curves C^c, both projected (path-straightening)
    shape   motion space: closed curves, optimal over start point and warp

With a route (``route_weight`` > 0, the default of every metric but l2) the distance is
sqrt(d^2 + (route_weight * d_route)^2): the metric's distance of the angle curves and the
elastic distance of the root's two paths on the ground (:func:`mocapgeo.library.motion_curves.route`),
the product of the two spaces.

    options(metric, samples, channels=None, root_weight=1, heading_weight=None,
            route_weight=None, features=None) -> DistanceOptions
    distance_matrix(inputs, opts, jobs=1, cache=None, ...) -> DistanceMatrix
    nearest(probe, inputs, k, opts, ...) -> (probe name, names, distances)
    compute_pairs(curve_set, pairs, opts, ...) -> (P,) distances
    pair_block(prepared, pairs, metric) -> ((B,) distances, failures)   the pure unit of work

The pair loop is cut into blocks of index pairs; each block is computed by the pure function
:func:`pair_block`, so the same function runs in-process, on a process pool (``jobs``) and on
a Dask cluster (``scheduler``, :mod:`mocapgeo.library.dask_backend`).  Each unordered pair is
computed once in a canonical order, so the matrix is symmetric, has a zero diagonal and does
not depend on ``jobs`` or on the order of the inputs.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from mocapgeo.errors import MocapError
from mocapgeo.library.dataset import CurveSet, Routed, route_distance
from mocapgeo.library.motion_curves import (
    DEFAULT_CHANNELS,
    DEFAULT_FEATURES,
    DEFAULT_HEADING_WEIGHT,
    DEFAULT_ROUTE_WEIGHT,
    DEFAULT_SAMPLES,
    CurveOptions,
)

METRICS = ("l2", "open", "closed", "shape")
#: the metric used when none is asked for (evidence: README.md, "Choices, on subject 16")
DEFAULT_METRIC = "shape"
#: blocks handed to each worker at least, so that a slow block does not idle the others
BLOCKS_PER_WORKER = 8
#: most pairs in one block (keeps the progress bar and the cache moving)
MAX_BLOCK = 64
#: rough seconds per pair at M = 100 on one core (bench/matrix.py), to decide on a pool
PAIR_SECONDS = {"l2": 2e-5, "open": 3e-5, "closed": 0.06, "shape": 0.03}
#: serial work (estimated seconds) below which -j runs in-process: a process pool takes ~0.5 s
POOL_MIN_SECONDS = 2.0


@dataclass(frozen=True)
class DistanceOptions:
    """metric: one of METRICS; curve: how motions become curves (samples, channels)."""

    metric: str = DEFAULT_METRIC
    curve: CurveOptions = field(default_factory=CurveOptions)

    def __post_init__(self):
        if self.metric not in METRICS:
            raise MocapError(f"unknown metric {self.metric!r} (known: {', '.join(METRICS)})")

    def as_dict(self) -> dict:
        """Everything the distances depend on (written to JSON files and cache keys)."""
        d = {"metric": self.metric, **self.curve.as_dict()}
        if self.metric == "closed":
            from mocapgeo.manifold import geodesic

            d.update(path_segments=geodesic.DEFAULT_K, path_tol=geodesic.DEFAULT_TOL,
                     path_max_iter=geodesic.DEFAULT_MAX_ITER)
        return d


#: the curve settings (CurveOptions fields) a metric uses unless told otherwise, measured on
#: subject 16.  l2, the paper's linear baseline, compares the joints' Euler angles themselves:
#: no heading column (the absolute heading is where the actor faced) and no route.  The SRV
#: metrics see rates of change: the joints' rotation vectors, the heading's turns and the route
#: term, which stand in for the root's Euler channels and mean the same for every file
#: convention (studies/subject16_heading/, studies/subject16_route/)
METRIC_DEFAULTS = {
    "l2": {"channels": DEFAULT_CHANNELS, "heading_weight": 0.0, "route_weight": 0.0,
           "features": "euler"},
    **{m: {"channels": DEFAULT_CHANNELS, "heading_weight": DEFAULT_HEADING_WEIGHT,
           "route_weight": DEFAULT_ROUTE_WEIGHT, "features": DEFAULT_FEATURES}
       for m in ("open", "closed", "shape")},
}


def options(metric: str = DEFAULT_METRIC, samples: int = DEFAULT_SAMPLES,
            channels: str | None = None, root_weight: float = 1.0,
            heading_weight: float | None = None,
            route_weight: float | None = None, features: str | None = None) -> DistanceOptions:
    """DistanceOptions(metric, CurveOptions(samples, channels, root_weight, heading_weight,
    route_weight, features)); None takes the metric's ``METRIC_DEFAULTS``."""
    given = {"channels": channels, "heading_weight": heading_weight,
             "route_weight": route_weight, "features": features}
    defaults = METRIC_DEFAULTS.get(metric, METRIC_DEFAULTS[DEFAULT_METRIC])  # unknown: refused
    chosen = {k: defaults[k] if v is None else v for k, v in given.items()}
    return DistanceOptions(metric, CurveOptions(samples, root_weight=root_weight, **chosen))


# -- one pair ----------------------------------------------------------------------------------

def _l2(a: np.ndarray, b: np.ndarray) -> float:
    """L2 distance on [0, 1] of two (M+1, n) curves, trapezoid rule (radians)."""
    d2 = np.sum((a - b) ** 2, axis=1)
    m = len(d2) - 1
    return math.sqrt(max(float(d2.sum() - 0.5 * (d2[0] + d2[-1])) / m, 0.0))


def _open(a: np.ndarray, b: np.ndarray) -> float:
    from mocapgeo.manifold import sphere

    return float(sphere.distance(a, b))


def _closed(a: np.ndarray, b: np.ndarray) -> float:
    """Path-straightening length, started from the curve of smaller bytes (so the value does
    not depend on the pair's order, which follows the version-bearing content keys)."""
    from mocapgeo.manifold import geodesic

    return float(geodesic.distance(a, b, closed=True))


def _shape(a, b) -> float:
    from mocapgeo.manifold import reparam

    return float(reparam.pair_distance(a, b))


PAIR_FUNCTIONS: dict[str, Callable[[np.ndarray, np.ndarray], float]] = {
    "l2": _l2, "open": _open, "closed": _closed, "shape": _shape}


def pair_block(prepared, pairs: np.ndarray, metric: str
               ) -> tuple[np.ndarray, list[tuple[int, str]]]:
    """Distances of a block of pairs: the pure unit of work of every scheduler.

    prepared: per-metric data of N curves from :func:`mocapgeo.library.dataset.metric_data` (a
    :class:`mocapgeo.library.dataset.Routed` adds the weighted route distance in quadrature);
    pairs: (B, 2) int indices into ``prepared``, each pair in its canonical order;
    Returns (B,) distances (NaN where a pair failed) and [(row in block, message)] failures.
    Each pair is computed on its own, so a value never depends on the block it is in.
    """
    f = PAIR_FUNCTIONS[metric]
    routed = isinstance(prepared, Routed)
    main = prepared.main if routed else prepared
    pairs = np.asarray(pairs, dtype=np.intp).reshape(-1, 2)
    out = np.full(len(pairs), np.nan)
    failures = []
    for r, (i, j) in enumerate(pairs):
        try:
            d = f(main[i], main[j])
            if routed:
                d = math.hypot(d, prepared.weight * route_distance(prepared.route[i],
                                                                   prepared.route[j]))
        except (ValueError, ArithmeticError, np.linalg.LinAlgError) as e:
            failures.append((r, str(e) or type(e).__name__))
            continue
        if not math.isfinite(d) or d < 0:
            failures.append((r, f"the distance came out as {d}"))
            continue
        out[r] = d
    return out, failures


def canonical(keys: Sequence[str], i: int, j: int) -> tuple[int, int]:
    """The order a pair is computed in: the curve of smaller content key first (ties: index).

    A value then depends on the two curves only, not on their names or the input order.
    """
    return (i, j) if (keys[i], i) <= (keys[j], j) else (j, i)


def block_size(n_pairs: int, workers: int) -> int:
    """Pairs per block: ceil(P / (workers * BLOCKS_PER_WORKER)), between 1 and MAX_BLOCK."""
    return max(1, min(MAX_BLOCK, -(-n_pairs // max(1, workers * BLOCKS_PER_WORKER))))


# -- many pairs --------------------------------------------------------------------------------

_WORKER: dict = {}


def _init_worker(prepared, metric: str, main_pid: int) -> None:
    from mocapgeo.library.workers import start_worker

    start_worker(main_pid)
    _WORKER["prepared"] = prepared
    _WORKER["metric"] = metric


def _worker_block(pairs: np.ndarray):
    return pair_block(_WORKER["prepared"], pairs, _WORKER["metric"])


def compute_pairs(cs: CurveSet, pairs: Sequence[tuple[int, int]], opts: DistanceOptions,
                  jobs: int = 1, cache=None,
                  progress: Callable[[int, int], None] | None = None,
                  on_failure: Callable[[int, int, str], None] | None = None,
                  prepared=None, scheduler: str | None = None) -> np.ndarray:
    """Distances of ``pairs`` (indices into ``cs``) -> (P,) float64, NaN where a pair failed.

    Each pair is put in canonical order first; pairs found in ``cache`` (a PairCache) are not
    recomputed, new ones are added to it block by block.  jobs > 1 runs the blocks on a
    process pool (forkserver), the prepared curves sent once to each worker.  progress(done,
    total) is called as blocks finish; on_failure(i, j, message) for each failed pair.
    scheduler: run the blocks on Dask instead ('local' or tcp://HOST:PORT, see
    :mod:`mocapgeo.library.dask_backend`; ``jobs`` is then the LocalCluster's worker count).
    """
    from mocapgeo.library.dataset import metric_data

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
    if prepared is None:
        prepared = metric_data(cs.curves, opts.metric, cs.options.route_weight)
    todo = np.asarray(todo, dtype=np.intp)
    workers = max(1, min(int(jobs), len(todo)))
    if len(todo) * PAIR_SECONDS[opts.metric] < POOL_MIN_SECONDS:
        workers = 1  # starting the pool would cost more than it saves
    size = block_size(len(todo), workers)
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
        from mocapgeo.library import dask_backend

        dask_backend.run_pairs(prepared, canon[todo], opts.metric, scheduler, jobs=jobs,
                               on_block=lambda idx, result: finish(todo[idx], result))
        return values
    if workers == 1:
        for rows in blocks:
            finish(rows, pair_block(prepared, canon[rows], opts.metric))
        return values
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor, as_completed

    ctx = multiprocessing.get_context("forkserver" if os.name == "posix" else "spawn")
    from mocapgeo.library.workers import stop_pool

    with ProcessPoolExecutor(max_workers=workers, mp_context=ctx, initializer=_init_worker,
                             initargs=(prepared, opts.metric, os.getpid())) as pool:
        try:
            futures = {pool.submit(_worker_block, canon[rows]): rows for rows in blocks}
            for fut in as_completed(futures):
                finish(futures[fut], fut.result())
        except BaseException:
            stop_pool(pool)           # interrupted: the blocks in flight are not waited for
            raise
    return values


class _Failures(list):
    """Messages of failed pairs, each also handed to ``forward`` (if any) as it comes."""

    def __init__(self, forward: Callable[[str], None] | None):
        super().__init__()
        self.forward = forward

    def __call__(self, msg: str) -> None:
        self.append(msg)
        if self.forward:
            self.forward(msg)


def _pair_failure_reporter(cs: CurveSet, on_failure):
    """on_failure(i, j, msg) -> on_failure(message naming both motions)."""
    if on_failure is None:
        return None
    return lambda i, j, msg: on_failure(f"{cs.paths[i]} x {cs.paths[j]}: {msg}")


def distance_matrix(inputs, opts: DistanceOptions | None = None, jobs: int = 1, cache=None,
                    progress: Callable[[int, int], None] | None = None,
                    on_failure: Callable[[str], None] | None = None,
                    asf: str | None = None, on_error: Callable[[MocapError], None] | None = None,
                    scheduler: str | None = None):
    """The matrix of all pairs of ``inputs``: a :class:`mocapgeo.io.matrix.DistanceMatrix`.

    inputs: motion paths (.amc/.bvh; sorted here by name), .npz indexes, or a CurveSet;
    opts: DistanceOptions (default: shape, M = 100, joint rotations and route); jobs: workers;
    cache: a :class:`mocapgeo.io.pair_cache.PairCache`, a folder path, or None;
    progress(done, total); on_failure(message) per failed pair (then MocapError is raised at
    the end, naming how many failed: never a NaN in the matrix); asf: skeleton for AMC files;
    on_error(MocapError) per unreadable file (it is left out), else the first error raises.
    scheduler: a Dask scheduler address or 'local' (see :func:`compute_pairs`).
    """
    from mocapgeo import __version__
    from mocapgeo.io.matrix import DistanceMatrix

    opts = opts or DistanceOptions()
    cs, prepared = prepared_set(gather(inputs, opts.curve, asf=asf, on_error=on_error),
                                opts.metric, on_error)
    n = len(cs)
    cache = _open_cache(cache, opts)
    iu, ju = np.triu_indices(n, 1)
    failures = _Failures(on_failure)
    values = compute_pairs(cs, list(zip(iu, ju)), opts, jobs=jobs, cache=cache,
                           progress=progress, on_failure=_pair_failure_reporter(cs, failures),
                           prepared=prepared, scheduler=scheduler)
    if failures:
        raise MocapError(f"{len(failures)} of {len(values)} pairs failed; no matrix written")
    m = np.zeros((n, n))
    m[iu, ju] = values
    m[ju, iu] = values
    return DistanceMatrix(cs.names, m, metric=opts.metric, options=opts.as_dict(),
                          version=__version__, sha256=cs.sha256)


def nearest(probe, inputs, k: int, opts: DistanceOptions | None = None, jobs: int = 1,
            cache=None, progress=None, on_failure=None, asf: str | None = None,
            on_error=None, scheduler: str | None = None,
            note: Callable[[str], None] | None = None) -> tuple[str, list[str], np.ndarray]:
    """The ``k`` motions of ``inputs`` nearest to ``probe`` (a path), without the full matrix.

    Returns (probe name, names, distances) sorted by distance then name.  Entries with the
    probe's own content (the same file) are left out.  shape: the exact search of
    :mod:`mocapgeo.library.search` (lower bounds prune, the answer is the full scan's; note(msg)
    is told how many distances it computed); the others compute every distance.  Other
    arguments as distance_matrix.
    """
    if k < 1:
        raise MocapError(f"-k must be at least 1, not {k}")
    opts = opts or DistanceOptions()
    from mocapgeo.library.dataset import is_index, load_set

    p, _ = prepared_set(load_set([probe], opts.curve, asf=asf), opts.metric, None)
    db = gather(inputs, opts.curve, asf=asf, on_error=on_error)
    keep = [i for i, key in enumerate(db.keys) if key != p.keys[0]]
    if not keep:
        raise MocapError("the database holds nothing but the probe itself")
    db = db.subset(keep)
    if opts.metric == "shape":
        from mocapgeo.library import search
        from mocapgeo.library.dataset import CurveError

        stored = {}
        for path in ([] if isinstance(inputs, CurveSet) else inputs):
            if is_index(path):
                stored.update(search.load_shape_norms(str(path)))

        def pruned_search(db):
            return search.knn(p, db, k, opts, norms=search.norms_for(db, stored), jobs=jobs,
                              cache=_open_cache(cache, opts), on_failure=on_failure,
                              scheduler=scheduler)

        try:
            found = pruned_search(db)
        except CurveError:            # a take with no shape curve: named, then left out
            found = pruned_search(prepared_set(db, opts.metric, on_error)[0])
        if progress:
            progress(found.computed, found.computed)
        if note:
            note(f"computed {found.computed} of {found.candidates} distances (the lower bound"
                 f" pruned {100 * found.pruned:.0f} %)")
        return p.names[0], found.names, found.distances
    cs, prepared = prepared_set(CurveSet.concat([p, db]), opts.metric, on_error)
    db = cs.subset(range(1, len(cs)))
    failures = _Failures(on_failure)
    values = compute_pairs(cs, [(0, j) for j in range(1, len(cs))], opts, jobs=jobs,
                           cache=_open_cache(cache, opts), progress=progress,
                           on_failure=_pair_failure_reporter(cs, failures), prepared=prepared,
                           scheduler=scheduler)
    if failures:
        raise MocapError(f"{len(failures)} of {len(values)} pairs failed")
    order = sorted(range(len(values)), key=lambda r: (values[r], db.names[r]))[:k]
    return p.names[0], [db.names[r] for r in order], values[order]


def gather(inputs, curve_opts: CurveOptions, asf: str | None = None,
           on_error: Callable[[MocapError], None] | None = None) -> CurveSet:
    """A CurveSet of motion paths and .npz indexes (or a CurveSet, checked), sorted by name.

    An index must have been built with the same curve options (else MocapError).
    """
    from mocapgeo.library.dataset import is_index, load_index, load_set

    if isinstance(inputs, CurveSet):
        sets = [inputs]
    else:
        inputs = [str(p) for p in inputs]
        if not inputs:
            raise MocapError("no motions given")
        sets = []
        files = [p for p in inputs if not is_index(p)]
        for p in inputs:
            if is_index(p):
                ix = load_index(p)
                if ix.options != curve_opts:
                    o = ix.options
                    raise MocapError(f"the index was built with other curve options (samples"
                                     f" {o.samples}, channels {o.channels}, root_weight"
                                     f" {o.root_weight:g}, heading_weight {o.heading_weight:g},"
                                     f" route_weight {o.route_weight:g}, features"
                                     f" {o.features}); rebuild it or use those options", p)
                sets.append(ix)
        if files:
            sets.append(load_set(files, curve_opts, asf=asf, on_error=on_error))
    for s in sets:
        if s.options != curve_opts:
            raise MocapError(f"curves made with {s.options}, asked for {curve_opts}")
    cs = CurveSet.concat(sets) if len(sets) > 1 else sets[0]
    if len(set(cs.names)) != len(cs.names):
        dup = sorted({x for x in cs.names if cs.names.count(x) > 1})
        raise MocapError(f"two inputs share the name {dup[0]!r} (give each motion once)")
    order = sorted(range(len(cs)), key=lambda i: (cs.names[i], cs.paths[i]))
    return cs.subset(order)


def prepared_set(cs: CurveSet, metric: str, on_error: Callable[[MocapError], None] | None):
    """(cs, its prepared curves for ``metric``) without the motions whose curve cannot be
    prepared.

    Each such motion is a MocapError naming its file (a take of two frames, NaN curves in an
    index): raised at once without ``on_error``, else handed to it and the motion left out.
    """
    from mocapgeo.library.dataset import CurveError, metric_data

    try:
        return cs, metric_data(cs.curves, metric, cs.options.route_weight)
    except CurveError as e:
        bad = dict(e.bad)
    errors = [MocapError(f"no {metric} curve can be made of it: {why}", cs.paths[i])
              for i, why in bad.items()]
    if on_error is None:
        raise errors[0]
    for err in errors:
        on_error(err)
    keep = [i for i in range(len(cs)) if i not in bad]
    if not keep:
        raise MocapError("no motion could be read")
    cs = cs.subset(keep)
    return cs, metric_data(cs.curves, metric, cs.options.route_weight)


def _open_cache(cache, opts: DistanceOptions):
    if cache is None or not isinstance(cache, (str, os.PathLike)):
        return cache
    from mocapgeo.io.pair_cache import PairCache

    return PairCache(cache, opts.as_dict())
