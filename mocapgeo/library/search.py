"""Exact K nearest neighbours under the shape metric, pruned by a lower bound.

    shape_norms(curves, route_weight) -> (N, n) per-coordinate norms of the shape SRVs
    prepared_norms(prepared) -> the same of curves already prepared (metric_data)
    lower_bounds(probe_norms, probe_route, norms, routes, weight, M) -> (N,) radians
    knn(probe, db, k, opts, ...) -> Found (names, distances, how many were computed)

The bound (docs/geometry.md §6): a reparametrization (q o gamma) sqrt(gamma') keeps the L2 norm of
every coordinate function of q, so by Cauchy-Schwarz on each coordinate
<q1, (q2 o gamma) sqrt(gamma')> <= sum_i |q1_i| |q2_i| for every warp and start point, and the
shape distance is at least arccos(sum_i |q1_i| |q2_i|), the angle between the two curves'
vectors of coordinate norms (O(n) a pair once the norms are stored).  The route term has no
warp, so it enters exactly: the bound of the whole distance is
sqrt(max(0, bound - slack)^2 + (route_weight * d_route)^2).  The slack (BOUND_SLACK_CELLS / M)
covers what
the discrete action (a spline resampled at knots, then projected onto C^c) does to the
coordinate norms; tests/test_search.py checks the bound against the distance as computed.

The search scores every entry's bound, then computes exact distances in increasing order of
the bound and stops when the next bound exceeds the K-th smallest distance found: every entry
left out has a distance above it, so the answer is the brute-force scan's (same pair function,
same canonical order, ties broken by name).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mocapgeo.errors import MocapError
from mocapgeo.io.npz import open_npz
from mocapgeo.library.compute import compute_pairs
from mocapgeo.library.dataset import CurveSet, Preparation, Routed, metric_data
from mocapgeo.library.motion_curves import ROUTE_DIMS
from mocapgeo.manifold.curves import srv

#: radians times M taken off the coordinate-norm bound before it prunes: the discrete action
#: changes the coordinate norms by O(1/M) (the bound exceeded the computed distance by up to
#: 0.05 rad at M = 16 and 0.023 at M = 32 on warped, rescaled copies; on subject 16 at M = 100
#: it stays 0.24 rad below), so 0.02 rad at M = 100
BOUND_SLACK_CELLS = 2.0
#: exact distances computed per round, at least (the bound order is refined in rounds)
ROUND = 16


def shape_norms(curves: np.ndarray, route_weight: float) -> tuple[np.ndarray, np.ndarray | None]:
    """Per-coordinate L2 norms (N, n) of the shape metric's unit SRVs of (N, M+1, n') curves,
    rows of unit length, and the route SRVs (N, M, ROUTE_DIMS) (None without a route)."""
    return prepared_norms(metric_data(curves, "shape", route_weight))


def prepared_norms(prepared) -> tuple[np.ndarray, np.ndarray | None]:
    """:func:`shape_norms` of the shape metric's ``metric_data`` (or a Preparation's)."""
    main = prepared.main if isinstance(prepared, Routed) else prepared
    norms = np.stack([_norms(p.q) for p in main]) if len(main) else np.zeros((0, 0))
    return norms, (prepared.route if isinstance(prepared, Routed) else None)


def load_shape_norms(path: str) -> dict[str, np.ndarray]:
    """{content key: norms (n,)} stored in an index (empty if it holds none)."""
    with open_npz(path) as z:
        if "shape_norms" not in z.files:
            return {}
        norms = z["shape_norms"]
        keys = z["keys"].tolist()
    if norms.shape[0] != len(keys) or not np.all(np.isfinite(norms)):
        raise MocapError("the index's shape bounds do not match its curves; rebuild it", path)
    return dict(zip(keys, norms))


def norms_for(cs, stored: dict[str, np.ndarray], preparation=None) -> np.ndarray:
    """:func:`shape_norms` (N, n) of CurveSet ``cs``: the stored ones by content key, the rest
    computed (by ``preparation``, a :class:`mocapgeo.library.dataset.Preparation` of the shape
    metric, when given: a search that follows then prepares none of them again)."""
    missing = [i for i, key in enumerate(cs.keys) if key not in stored]
    fresh = None
    if missing and preparation is None:
        fresh = shape_norms(cs.curves[missing], cs.options.route_weight)[0]
    elif missing:
        fresh = prepared_norms(preparation.of(cs.subset(missing)))[0]
    out = [None] * len(cs)
    for r, i in enumerate(missing):
        out[i] = fresh[r]
    for i, key in enumerate(cs.keys):
        if out[i] is None:
            out[i] = stored[key]
    return np.stack(out)


def route_srvs(curves: np.ndarray) -> np.ndarray:
    """SRVs (N, M, ROUTE_DIMS) of the route columns of (N, M+1, n) curves (as ``metric_data``)."""
    return np.stack([srv(c) for c in np.asarray(curves)[:, :, -ROUTE_DIMS:]])


def _norms(q: np.ndarray) -> np.ndarray:
    """|q_i| (n,) on [0, 1] of an SRV q (M, n): sqrt(sum_t q_ti^2 / M)."""
    return np.sqrt(np.einsum("ti,ti->i", q, q) / q.shape[0])


def slack(samples: int) -> float:
    """Radians taken off the coordinate-norm bound at M = samples."""
    return BOUND_SLACK_CELLS / samples


def lower_bounds(probe_norms: np.ndarray, probe_route: np.ndarray | None, norms: np.ndarray,
                 routes: np.ndarray | None, weight: float, samples: int) -> np.ndarray:
    """(N,) lower bounds (radians) of the shape distance from the probe to each entry.

    probe_norms (n,), norms (N, n): :func:`shape_norms`; probe_route (M, 2), routes (N, M, 2):
    route SRVs, weight: route_weight (routes None when it is 0); samples: M.
    """
    cos = np.clip(norms @ probe_norms, -1.0, 1.0)
    main = np.maximum(np.arccos(cos) - slack(samples), 0.0)
    if routes is None or weight == 0:
        return main
    d_route = np.sqrt(np.mean(np.sum((routes - probe_route) ** 2, axis=2), axis=1))
    return np.hypot(main, weight * d_route)


@dataclass(frozen=True)
class Found:
    """What the search found: names, distances (K,) sorted by (distance, name); computed: exact
    distances computed; candidates: entries searched."""

    names: list[str]
    distances: np.ndarray
    computed: int
    candidates: int

    @property
    def pruned(self) -> float:
        """Fraction of the entries whose exact distance was never computed."""
        return 1.0 - self.computed / self.candidates if self.candidates else 0.0


def knn(probe, db, k: int, opts, norms: np.ndarray | None = None, jobs: int = 1, cache=None,
        on_failure=None, scheduler: str | None = None, preparation=None) -> Found:
    """The k entries of CurveSet ``db`` nearest to the one-curve CurveSet ``probe`` (shape).

    norms: :func:`shape_norms` of ``db`` (an index stores them; computed here when None: then
    every entry is prepared, but only the unpruned pairs are computed).  preparation: the
    :class:`mocapgeo.library.dataset.Preparation` (shape metric, the curves' route weight) that
    prepares every curve the search needs, once; a new one when None.  Other arguments as
    :func:`mocapgeo.library.compute.compute_pairs`.  A failed pair raises MocapError.
    """
    if opts.metric != "shape":
        raise MocapError(f"the pruned search needs the shape metric, not {opts.metric}")
    weight = probe.options.route_weight
    preparation = (preparation or Preparation("shape", weight)).require("shape", weight)
    if norms is None:
        norms, routes = prepared_norms(preparation.of(db))
    else:
        routes = route_srvs(db.curves) if weight > 0 else None
    p_norms, p_route = prepared_norms(preparation.of(probe))
    bounds = lower_bounds(p_norms[0], None if p_route is None else p_route[0], norms, routes,
                          weight, probe.options.samples)
    order = np.argsort(bounds, kind="stable")
    best: list[tuple[float, str]] = []
    done = 0
    failed = []
    while done < len(order):
        kth = best[k - 1][0] if len(best) >= k else np.inf
        stop = int(np.searchsorted(bounds[order], kth, side="right"))
        if stop <= done:
            break
        take = order[done:min(stop, done + max(ROUND, k, done))]
        cs = CurveSet.concat([probe, db.subset(take)])
        values = compute_pairs(cs, [(0, j) for j in range(1, len(cs))], opts, jobs=jobs,
                               cache=cache, scheduler=scheduler, preparation=preparation,
                               on_failure=lambda i, j, msg, cs=cs: failed.append(
                                   f"{cs.paths[i]} x {cs.paths[j]}: {msg}"))
        if failed:
            if on_failure:
                for msg in failed:
                    on_failure(msg)
            raise MocapError(f"{len(failed)} of {len(values)} pairs failed")
        best = sorted(best + [(float(v), db.names[i]) for v, i in zip(values, take)])[:k]
        done += len(take)
    return Found([n for _, n in best], np.array([v for v, _ in best]), done, len(order))
