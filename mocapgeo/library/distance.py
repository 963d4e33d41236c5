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
    nearest(probe, inputs, k, opts, ...) -> Neighbours (probe name, names, distances)
    compute_pairs(curve_set, pairs, opts, ...) -> (P,) distances

The pair loop is cut into blocks of index pairs (:func:`mocapgeo.library.pairs.block_size`);
each block is computed by the pure function :func:`mocapgeo.library.pairs.pair_block`, so the same function runs in-process, on a process pool (``jobs``) and on
a Dask cluster (``scheduler``, :mod:`mocapgeo.library.dask_backend`).  Each unordered pair is
computed once in a canonical order, so the matrix is symmetric, has a zero diagonal and does
not depend on ``jobs`` or on the order of the inputs.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from dataclasses import dataclass, field, replace

import numpy as np

from mocapgeo import __version__
from mocapgeo.body.model import Motion
from mocapgeo.errors import MocapError
from mocapgeo.io.matrix import DistanceMatrix
from mocapgeo.io.pair_cache import PairCache
from mocapgeo.library import search
from mocapgeo.library.compute import POOL_MIN_SECONDS, compute_pairs
from mocapgeo.library.dask_backend import CONNECT_TIMEOUT
from mocapgeo.library.dataset import (
    CurveError,
    CurveSet,
    MixedLayouts,
    Preparation,
    is_index,
    load_index,
    load_set,
    metric_data,
    motion_set,
    rig_free,
)
from mocapgeo.library.motion_curves import (
    DEFAULT_CHANNELS,
    DEFAULT_FEATURES,
    DEFAULT_HEADING_WEIGHT,
    DEFAULT_ROUTE_WEIGHT,
    DEFAULT_SAMPLES,
    DEFAULT_SMOOTH,
    CurveOptions,
)
from mocapgeo.manifold import geodesic

METRICS = ("l2", "open", "closed", "shape")
#: the metric used when none is asked for (evidence: README.md, "Choices, on subject 16")
DEFAULT_METRIC = "shape"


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
            d.update(path_segments=geodesic.DEFAULT_K, path_tol=geodesic.DEFAULT_TOL,
                     path_max_iter=geodesic.DEFAULT_MAX_ITER)
        return d


#: the curve settings (CurveOptions fields) a metric uses unless told otherwise, measured on
#: subject 16.  l2, the paper's linear baseline, compares the joints' Euler angles themselves:
#: no heading column (the absolute heading is where the actor faced) and no route.  The SRV
#: metrics see rates of change: the joints' rotation vectors, the heading's turns and the route
#: term, which stand in for the root's Euler channels and mean the same for every file
#: convention (studies/subject16_heading/, studies/subject16_route/), low-passed at the
#: motion's time scale, since the SRV of raw capture is mostly its noise (docs/metric.md)
METRIC_DEFAULTS = {
    "l2": {"channels": DEFAULT_CHANNELS, "heading_weight": 0.0, "route_weight": 0.0,
           "features": "euler", "smooth": 0.0},
    **{m: {"channels": DEFAULT_CHANNELS, "heading_weight": DEFAULT_HEADING_WEIGHT,
           "route_weight": DEFAULT_ROUTE_WEIGHT, "features": DEFAULT_FEATURES,
           "smooth": DEFAULT_SMOOTH}
       for m in ("open", "closed", "shape")},
}


def options(metric: str = DEFAULT_METRIC, samples: int = DEFAULT_SAMPLES,
            channels: str | None = None, root_weight: float = 1.0,
            heading_weight: float | None = None,
            route_weight: float | None = None, features: str | None = None,
            joint_map: tuple[tuple[str, str], ...] = (),
            smooth: float | None = None) -> DistanceOptions:
    """DistanceOptions(metric, CurveOptions(samples, channels, root_weight, heading_weight,
    route_weight, features, joint_map, smooth)); None takes the metric's ``METRIC_DEFAULTS``."""
    given = {"channels": channels, "heading_weight": heading_weight,
             "route_weight": route_weight, "features": features, "smooth": smooth}
    defaults = METRIC_DEFAULTS.get(metric, METRIC_DEFAULTS[DEFAULT_METRIC])  # unknown: refused
    chosen = {k: defaults[k] if v is None else v for k, v in given.items()}
    return DistanceOptions(metric, CurveOptions(samples, root_weight=root_weight,
                                                joint_map=joint_map, **chosen))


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
                    scheduler: str | None = None, *,
                    pool_min_seconds: float = POOL_MIN_SECONDS,
                    connect_timeout: str = CONNECT_TIMEOUT):
    """The matrix of all pairs of ``inputs``: a :class:`mocapgeo.io.matrix.DistanceMatrix`.

    inputs: motion paths (.amc/.bvh; sorted here by name), .npz indexes, or a CurveSet;
    opts: DistanceOptions (default: shape, M = 100, joint rotations and route); jobs: workers;
    cache: a :class:`mocapgeo.io.pair_cache.PairCache`, a folder path, or None;
    progress(done, total); on_failure(message) per failed pair (then MocapError is raised at
    the end, naming how many failed: never a NaN in the matrix); asf: skeleton for AMC files;
    on_error(MocapError) per unreadable file (it is left out), else the first error raises.
    scheduler: a Dask scheduler address or 'local'; pool_min_seconds, connect_timeout: when a
    process pool pays and how long to wait for a scheduler (see :func:`compute_pairs`).
    """
    opts = opts or DistanceOptions()
    cs = gather(inputs, opts.curve, asf=asf, on_error=on_error)
    opts = replace(opts, curve=cs.options)
    cs, prepared = prepared_set(cs, opts.metric, on_error)
    n = len(cs)
    cache = _open_cache(cache, opts)
    iu, ju = np.triu_indices(n, 1)
    failures = _Failures(on_failure)
    values = compute_pairs(cs, list(zip(iu, ju)), opts, jobs=jobs, cache=cache,
                           progress=progress, on_failure=_pair_failure_reporter(cs, failures),
                           prepared=prepared, scheduler=scheduler,
                           pool_min_seconds=pool_min_seconds, connect_timeout=connect_timeout)
    if failures:
        raise MocapError(f"{len(failures)} of {len(values)} pairs failed; no matrix written")
    m = np.zeros((n, n))
    m[iu, ju] = values
    m[ju, iu] = values
    return DistanceMatrix(cs.names, m, metric=opts.metric, options=opts.as_dict(),
                          version=__version__, sha256=cs.sha256)


@dataclass(frozen=True, eq=False)
class Neighbours:
    """The motions nearest to a probe, nearest first (ties by name).

    probe: the probe's name; names: (k,) the neighbours' names; distances: (k,) float64, their
    distances to the probe (radians of the metric), read-only.
    """

    probe: str
    names: tuple[str, ...]
    distances: np.ndarray

    def __post_init__(self):
        d = np.array(self.distances, dtype=np.float64)
        if d.shape != (len(self.names),):
            raise ValueError(f"{len(self.names)} names but distances of shape {d.shape}")
        d.setflags(write=False)
        object.__setattr__(self, "names", tuple(self.names))
        object.__setattr__(self, "distances", d)


def nearest(probe, inputs, k: int, opts: DistanceOptions | None = None, jobs: int = 1,
            cache=None, progress=None, on_failure=None, asf: str | None = None,
            on_error=None, scheduler: str | None = None,
            note: Callable[[str], None] | None = None,
            preparation: Preparation | None = None) -> Neighbours:
    """The ``k`` motions of ``inputs`` nearest to ``probe`` (a path or a Motion), without the
    full matrix.

    Returns the :class:`Neighbours`, sorted by distance then name.  Entries with the
    probe's own content (the same file) are left out.  shape: the exact search of
    :mod:`mocapgeo.library.search` (lower bounds prune, the answer is the full scan's; note(msg)
    is told how many distances it computed); the others compute every distance.  Every curve
    is prepared once, by ``preparation`` (a new :class:`Preparation` of the metric when None;
    one given must be of the metric and of the curves' route weight).  Other arguments as
    distance_matrix.
    """
    if k < 1:
        raise MocapError(f"-k must be at least 1, not {k}")
    opts = opts or DistanceOptions()

    def probe_set(curve: CurveOptions) -> CurveSet:
        if isinstance(probe, Motion):
            return motion_set([probe], curve)
        return load_set([str(probe)], curve, asf=asf)

    reported: set[str] = set()

    def report_once(e: MocapError) -> None:   # a file failing both ways is told once
        if str(e) not in reported:
            reported.add(str(e))
            on_error(e)

    report = None if on_error is None else report_once
    inputs = inputs if isinstance(inputs, CurveSet) else list(inputs)
    p = probe_set(opts.curve)
    db = gather(inputs, opts.curve, asf=asf, on_error=report)
    if p.options != db.options or p.layouts[0] not in db.layouts:
        # another rig: everything is compared on its body
        curve = rig_free(opts.curve)
        opts = replace(opts, curve=curve)
        p = probe_set(curve)
        db = gather(db.paths if isinstance(inputs, CurveSet) else inputs, curve, asf=asf,
                    on_error=report)
    if preparation is None:
        preparation = Preparation(opts.metric, p.options.route_weight)
    prepared_set(p, opts.metric, None, preparation)
    keep = [i for i, key in enumerate(db.keys) if key != p.keys[0]]
    if not keep:
        raise MocapError("the database holds nothing but the probe itself")
    db = db.subset(keep)
    if opts.metric == "shape":
        stored = {}
        for path in ([] if isinstance(inputs, CurveSet) else inputs):
            if _is_path(path) and is_index(path):
                stored.update(search.load_shape_norms(str(path)))

        def pruned_search(db):
            return search.knn(p, db, k, opts, norms=search.norms_for(db, stored, preparation),
                              jobs=jobs, cache=_open_cache(cache, opts), on_failure=on_failure,
                              scheduler=scheduler, preparation=preparation)

        try:
            found = pruned_search(db)
        except CurveError:            # a take with no shape curve: named, then left out
            found = pruned_search(prepared_set(db, opts.metric, on_error, preparation)[0])
        if progress:
            progress(found.computed, found.computed)
        if note:
            note(f"computed {found.computed} of {found.candidates} distances (the lower bound"
                 f" pruned {100 * found.pruned:.0f} %)")
        return Neighbours(p.names[0], found.names, found.distances)
    cs, prepared = prepared_set(CurveSet.concat([p, db]), opts.metric, on_error, preparation)
    db = cs.subset(range(1, len(cs)))
    failures = _Failures(on_failure)
    values = compute_pairs(cs, [(0, j) for j in range(1, len(cs))], opts, jobs=jobs,
                           cache=_open_cache(cache, opts), progress=progress,
                           on_failure=_pair_failure_reporter(cs, failures), prepared=prepared,
                           scheduler=scheduler)
    if failures:
        raise MocapError(f"{len(failures)} of {len(values)} pairs failed")
    order = sorted(range(len(values)), key=lambda r: (values[r], db.names[r]))[:k]
    return Neighbours(p.names[0], [db.names[r] for r in order], values[order])


def gather(inputs, curve_opts: CurveOptions, asf: str | None = None,
           on_error: Callable[[MocapError], None] | None = None) -> CurveSet:
    """A CurveSet of motion paths, .npz indexes and Motions in memory (or a CurveSet, checked),
    sorted by name.

    An index must have been built with the same curve options (else MocapError), or with the
    rig-free ones that a set mixing skeletons gets (:func:`dataset.load_set`).  Inputs of
    different skeletons are compared with those: the set's options then say 'bones'.  A Motion
    is named after its ``source`` (:func:`mocapgeo.library.dataset.motion_set`).
    """
    if isinstance(inputs, CurveSet):
        sets = [inputs]
    else:
        inputs = list(inputs)
        if not inputs:
            raise MocapError("no motions given")
        motions = [x for x in inputs if isinstance(x, Motion)]
        paths = [str(p) for p in inputs if not isinstance(p, Motion) and _is_path(p)]
        if len(motions) + len(paths) != len(inputs):
            bad = next(x for x in inputs if not isinstance(x, Motion) and not _is_path(x))
            raise MocapError(f"an input of type {type(bad).__name__} is neither a Motion nor a path;"
                             " give Motions, motion file paths or .npz indexes")
        sets = []
        for p in paths:
            if is_index(p):
                ix = load_index(p)
                if ix.options == rig_free(curve_opts) != curve_opts:
                    return gather(inputs, ix.options, asf=asf, on_error=on_error)
                if ix.options != curve_opts:
                    o = ix.options
                    raise MocapError(f"the index was built with other curve options (samples"
                                     f" {o.samples}, channels {o.channels}, root_weight"
                                     f" {o.root_weight:g}, heading_weight {o.heading_weight:g},"
                                     f" route_weight {o.route_weight:g}, features"
                                     f" {o.features}, smooth {o.smooth:g}); rebuild it or use"
                                     " those options", p)
                sets.append(ix)
        files = [p for p in paths if not is_index(p)]
        if files:
            sets.append(load_set(files, curve_opts, asf=asf, on_error=on_error))
        if motions:
            sets.append(motion_set(motions, curve_opts))
    for s in sets:
        if s.options not in (curve_opts, rig_free(curve_opts)):
            raise MocapError(f"curves made with {s.options}, asked for {curve_opts}")
    if len({s.options for s in sets}) > 1 and not isinstance(inputs, CurveSet):
        return gather(inputs, rig_free(curve_opts), asf=asf, on_error=on_error)
    try:
        cs = CurveSet.concat(sets) if len(sets) > 1 else sets[0]
    except MixedLayouts:
        if isinstance(inputs, CurveSet) or curve_opts == rig_free(curve_opts):
            raise
        return gather(inputs, rig_free(curve_opts), asf=asf, on_error=on_error)
    if len(set(cs.names)) != len(cs.names):
        dup = sorted({x for x in cs.names if cs.names.count(x) > 1})
        raise MocapError(f"two inputs share the name {dup[0]!r} (give each motion once)")
    order = sorted(range(len(cs)), key=lambda i: (cs.names[i], cs.paths[i]))
    return cs.subset(order)


def prepared_set(cs: CurveSet, metric: str, on_error: Callable[[MocapError], None] | None,
                 preparation: Preparation | None = None):
    """(cs, its prepared curves for ``metric``) without the motions whose curve cannot be
    prepared.

    Each such motion is a MocapError naming its file (a take of two frames, NaN curves in an
    index): raised at once without ``on_error``, else handed to it and the motion left out.
    preparation: a :class:`Preparation` of ``metric`` and the set's route weight that prepares
    the curves (and keeps them); without it, :func:`metric_data`.
    """
    if preparation is None:
        def prepare(s):
            return metric_data(s.curves, metric, s.options.route_weight)
    else:
        prepare = preparation.require(metric, cs.options.route_weight).of
    try:
        return cs, prepare(cs)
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
    return cs, prepare(cs)


def _is_path(x) -> bool:
    return isinstance(x, (str, os.PathLike))


def _open_cache(cache, opts: DistanceOptions):
    if cache is None or not isinstance(cache, (str, os.PathLike)):
        return cache

    return PairCache(cache, opts.as_dict())
