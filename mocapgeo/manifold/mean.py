"""Weighted Karcher means of unit SRVs on C^o, C^c and motion space (docs/geometry.md §7).

The mean minimizes the cost  f(mu) = sum_i w_i d^2(mu, q_i) / 2  (weights normalized to sum 1).
Gradient steps mu <- exp_mu(eps v) with v = sum_i w_i log_mu(q_i) = -grad f:

- open (C^o): log/exp of the sphere (closed form), d = arc distance;
- closed (C^c): log_mu(q_i) is the initial velocity of the path-straightening geodesic from mu
  to q_i (tangent to C^c, norm = its length L_i, d = L_i); the step shoots along v on the
  sphere and projects back onto C^c ("shoot then project", a retraction of C^c).

eps starts at 1 (the exact Newton step in flat space) and is halved until the cost does not
rise, so the cost history is non-increasing.  Start: the weighted extrinsic mean
sum w_i q_i, normalized (and projected for C^c); weights (1, 0, ..., 0) thus give q_1.
Stop: |v| <= tol, or the cost falls by less than ``COST_RTOL`` (relative), or no step lowers it.

Motion space (:func:`aligned_mean`) alternates: align every q_i to the current mean (an
``align(mu, q) -> q'`` function, by default from :mod:`mocapgeo.manifold.reparam`), then take
the Karcher mean of the aligned curves, until the cost stops falling.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from mocapgeo.manifold import closed as closed_curves
from mocapgeo.manifold import geodesic, reparam, sphere

#: default stop threshold on the norm of the mean tangent v (radians)
DEFAULT_TOL = 1e-5
#: default iteration budget of the gradient descent
DEFAULT_MAX_ITER = 50
#: stop when an accepted step lowers the cost by less than this fraction
COST_RTOL = 1e-10
#: step halvings tried before declaring that the cost cannot be lowered
MAX_HALVINGS = 10
#: default rounds of (align, mean) on motion space
DEFAULT_ROUNDS = 5
#: default stop of the rounds: one that lowers the cost by less than this fraction (the
#: alignment itself finds distances to about 1e-3, so finer gains are its noise)
DEFAULT_ROUND_RTOL = 1e-3


@dataclass(frozen=True, eq=False)
class KarcherMean:
    """Result of :func:`karcher_mean` / :func:`aligned_mean`.

    mean: (M, n) unit SRV (closed to 1e-12 for C^c); distances: (N,) d(mean, q_i) (radians);
    costs: (iterations+1,) cost history, non-increasing; gradient: final |v|;
    iterations: accepted steps (rounds for aligned_mean); converged: a stop rule was met;
    aligned: (N, M, n) the inputs as aligned to the mean (aligned_mean; else the inputs).
    """

    mean: np.ndarray
    distances: np.ndarray
    costs: np.ndarray
    gradient: float
    iterations: int
    converged: bool
    aligned: np.ndarray

    @property
    def cost(self) -> float:
        return float(self.costs[-1])


def _weights(weights, n: int) -> np.ndarray:
    w = np.ones(n) if weights is None else np.asarray(weights, dtype=np.float64)
    if w.shape != (n,) or not np.all(np.isfinite(w)) or np.any(w < 0) or not w.sum() > 0:
        raise ValueError(f"weights must be {n} finite non-negative numbers, not all zero")
    return w / w.sum()


def _logs(mu: np.ndarray, qs: np.ndarray, need: np.ndarray, closed: bool,
          geodesic_options: dict) -> tuple[np.ndarray, np.ndarray]:
    """(log_mu q_i (N, M, n), d(mu, q_i) (N,)) for the curves with ``need``; others get 0."""
    logs = np.zeros_like(qs)
    dists = np.zeros(len(qs))
    for i, q in enumerate(qs):
        if not need[i]:
            continue
        if not closed:
            logs[i] = sphere.log(mu, q)
            dists[i] = float(sphere.distance(mu, q))
        else:
            g = geodesic.path_straighten(mu, q, closed=True, **geodesic_options)
            v = closed_curves.project_tangent(mu, g.velocity0())
            nv = float(sphere.norm(v))
            logs[i] = v * (g.length / nv) if nv > 0 else v
            dists[i] = g.length
    return logs, dists


def _start(qs: np.ndarray, w: np.ndarray, closed: bool) -> np.ndarray:
    """Weighted extrinsic mean, normalized (projected for C^c); the heaviest q if it vanishes."""
    if np.count_nonzero(w) == 1:
        return qs[int(np.argmax(w))].copy()
    avg = np.einsum("i,imn->mn", w, qs)
    if float(sphere.norm(avg)) < 1e-8:
        avg = qs[int(np.argmax(w))]
    avg = sphere.normalize(avg)
    return closed_curves.project(avg) if closed else avg


def _step(mu: np.ndarray, v: np.ndarray, eps: float, closed: bool) -> np.ndarray:
    nxt = sphere.exp(mu, eps * v)
    return closed_curves.project(nxt) if closed else nxt


def karcher_mean(qs: np.ndarray, weights=None, closed: bool = False,
                 tol: float = DEFAULT_TOL, max_iter: int = DEFAULT_MAX_ITER,
                 init: np.ndarray | None = None,
                 geodesic_options: dict | None = None) -> KarcherMean:
    """Weighted Karcher mean of unit SRVs qs (N, M, n) on C^o (closed=False) or C^c.

    weights: (N,) non-negative, default equal; init: optional (M, n) starting mean (unit,
    closed for C^c); geodesic_options: keyword arguments of
    :func:`geodesic.path_straighten` (closed only).  Inputs must be unit (and closed for C^c).
    """
    qs = np.asarray(qs, dtype=np.float64)
    if qs.ndim != 3 or len(qs) == 0:
        raise ValueError(f"qs must be (N, M, n) with N >= 1, got {qs.shape}")
    w = _weights(weights, len(qs))
    gopts = dict(geodesic_options or {})
    need = w > 0
    mu = _start(qs, w, closed) if init is None else np.array(init, dtype=np.float64)
    logs, dists = _logs(mu, qs, need, closed, gopts)
    cost = 0.5 * float(np.dot(w, dists ** 2))
    costs = [cost]
    it = 0
    converged = False
    v = np.einsum("i,imn->mn", w, logs)
    grad = float(sphere.norm(v))
    while it < max_iter:
        if grad <= tol:
            converged = True
            break
        eps = 1.0
        accepted = None
        for _ in range(MAX_HALVINGS):
            cand = _step(mu, v, eps, closed)
            c_logs, c_dists = _logs(cand, qs, need, closed, gopts)
            c_cost = 0.5 * float(np.dot(w, c_dists ** 2))
            if c_cost <= cost:
                accepted = cand, c_logs, c_dists, c_cost
                break
            eps *= 0.5
        if accepted is None:
            converged = True
            break
        it += 1
        mu, logs, dists, new_cost = accepted
        decrease = cost - new_cost
        cost = new_cost
        costs.append(cost)
        v = np.einsum("i,imn->mn", w, logs)
        grad = float(sphere.norm(v))
        if decrease <= COST_RTOL * cost:
            converged = True
            break
    if not np.all(need):
        _, rest = _logs(mu, qs, ~need, closed, gopts)
        dists = np.where(need, dists, rest)
    return KarcherMean(mu, dists, np.asarray(costs), grad, it, converged, qs)


def aligned_mean(qs: np.ndarray, weights=None, closed: bool = False,
                 align: Callable[[np.ndarray, np.ndarray], np.ndarray] | None = None,
                 rounds: int = DEFAULT_ROUNDS, round_rtol: float = DEFAULT_ROUND_RTOL,
                 **options) -> KarcherMean:
    """Karcher mean on motion space: alternate alignment to the mean and :func:`karcher_mean`.

    qs: (N, M, n) unit SRVs; align(mu, q) -> q reparametrized (and, for closed curves,
    start-shifted) to best match mu, unit (and closed); default: the reparam module's
    alignment.  The mean's own parametrization is that of the start (the weighted extrinsic
    mean).  Stops after ``rounds`` rounds or when a round lowers the cost by less than the
    fraction ``round_rtol`` (converged); the returned costs hold the cost after each round.
    options go to :func:`karcher_mean`.
    """
    qs = np.asarray(qs, dtype=np.float64)
    if align is None:
        align = _default_align(closed)
    w = _weights(weights, len(qs))
    result = karcher_mean(qs, w, closed, **options)
    costs = [result.cost]
    best = result
    done = 0
    converged = False
    for _ in range(rounds):
        aligned = np.stack([q if wi == 0 else align(best.mean, q) for q, wi in zip(qs, w)])
        result = karcher_mean(aligned, w, closed, init=best.mean, **options)
        done += 1
        if result.cost >= best.cost * (1.0 - round_rtol):
            converged = True
            if result.cost < best.cost:
                best = result
                costs.append(result.cost)
            break
        best = result
        costs.append(result.cost)
    return KarcherMean(best.mean, best.distances, np.asarray(costs), best.gradient, done,
                       converged, best.aligned)


def _default_align(closed: bool):
    return lambda mu, q: reparam.align(mu, q, closed=closed).q
