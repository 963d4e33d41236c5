"""The unit of work of every distance executor: a block of index pairs, and how big a block is.

    pair_block(prepared, pairs, metric) -> ((B,) distances, failures)   pure: a pair's value
                                                                       never depends on its block
    canonical(keys, i, j) -> (i, j) or (j, i)                         the order a pair runs in
    block_size(n_pairs, workers, seconds_per_pair) -> pairs per block  the one block rule

Block rule (in-process and process pool: ``seconds_per_pair`` from ``compute.PAIR_SECONDS``; Dask: from
a probe task, :mod:`mocapgeo.library.dask_backend`):

    B = ceil(P / (workers * BLOCKS_PER_WORKER)),  clamped to
        [ceil(MIN_BLOCK_SECONDS / c), max(that, floor(MAX_BLOCK_SECONDS / c))]

so every worker gets about ``BLOCKS_PER_WORKER`` blocks (a slow or lost block idles the others
little), each block is at least ``MIN_BLOCK_SECONDS`` of work (a task's overhead, ~1 ms, stays
small), and none holds more than ``MAX_BLOCK_SECONDS`` (what a lost worker can cost, and how
long the progress bar and the cache may stall).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np

from mocapgeo.library.dataset import Routed, route_distance
from mocapgeo.manifold import geodesic, reparam, sphere

#: blocks each worker receives (at least, when the bounds allow)
BLOCKS_PER_WORKER = 8
#: least work in a block (seconds)
MIN_BLOCK_SECONDS = 0.5
#: most work in a block (seconds)
MAX_BLOCK_SECONDS = 60.0


def _l2(a: np.ndarray, b: np.ndarray) -> float:
    """L2 distance on [0, 1] of two (M+1, n) curves, trapezoid rule (radians)."""
    d2 = np.sum((a - b) ** 2, axis=1)
    m = len(d2) - 1
    return math.sqrt(max(float(d2.sum() - 0.5 * (d2[0] + d2[-1])) / m, 0.0))


def _open(a: np.ndarray, b: np.ndarray) -> float:
    return float(sphere.distance(a, b))


def _closed(a: np.ndarray, b: np.ndarray) -> float:
    """Path-straightening length, started from the curve of smaller bytes (so the value does
    not depend on the pair's order, which follows the version-bearing content keys)."""
    return float(geodesic.distance(a, b, closed=True))


def _shape(a, b) -> float:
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


def block_size(n_pairs: int, workers: int, seconds_per_pair: float) -> int:
    """Pairs per block by the rule of the module docstring (at least 1, at most n_pairs)."""
    if n_pairs <= 0:
        return 1
    c = max(float(seconds_per_pair), 1e-12)
    even = -(-n_pairs // max(1, workers * BLOCKS_PER_WORKER))
    low = math.ceil(MIN_BLOCK_SECONDS / c)
    high = max(low, math.floor(MAX_BLOCK_SECONDS / c))
    return max(1, min(max(even, low), high, n_pairs))
