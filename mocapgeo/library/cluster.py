"""Hierarchical clustering of a distance matrix: linkage, cuts, cophenetic fit, tree output.

    check_matrix(D, names)               validated (N, N) float64 copy (symmetric, zero diagonal)
    linkage(D, method)                   scipy linkage matrix Z, (N-1, 4)
    cut(Z, k=None, threshold=None)       (N,) cluster numbers 1.., numbered by first member
    widest_gap_k(Z)                      the k whose cut lies in the widest gap of merge heights
    cophenetic_correlation(Z, D)         Pearson correlation of D and the tree's distances
    leaf_order(Z)                        (N,) item indices in dendrogram order
    tree(Z, names)                       nested {"name"|"children", "height"} dict
    newick(Z, names)                     Newick text with branch lengths (height differences)
    cluster_matrix(D, names, ...)        all of the above plus scores against labels: Clustering
    dumps_clustering(c, fmt)             the clusters file: CSV (name, cluster) or JSON (all)

Distances are whatever the matrix holds (radians of the sphere for geodesic metrics).
``ward`` is given the condensed distances as they are: scipy's Lance-Williams update for Ward
assumes Euclidean distances, so on geodesic distances its merge heights are not variances
but a Ward-like criterion; the tree is still well defined and monotone.
"""

from __future__ import annotations

import csv
import io
import json
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy.cluster.hierarchy import cophenet, fcluster, leaves_list
from scipy.cluster.hierarchy import linkage as _linkage

from mocapgeo.io.numbers import fmt as number_text
from mocapgeo.library.evaluate import scores as _scores

METHODS = ("average", "complete", "single", "ward")

#: largest |D - D^T| and |diag D| accepted, relative to the largest entry
SYMMETRY_TOLERANCE = 1e-9
#: distances above this (about the square root of the largest float) are divided by the
#: largest one for the linkage and the correlation, which square them
LARGE_DISTANCE = 1e150


def check_matrix(D, names: Sequence[str] | None = None) -> np.ndarray:
    """A validated float64 copy of the (N, N) distance matrix ``D`` (ValueError otherwise).

    It must be square, finite, non-negative, symmetric with a zero diagonal (up to
    SYMMETRY_TOLERANCE relative to its largest entry), and have N >= 2 (and len(names) == N).
    The copy is exactly symmetric (the mean of D and D^T) with an exact zero diagonal.
    """
    D = np.array(D, dtype=np.float64)
    if D.ndim != 2 or D.shape[0] != D.shape[1]:
        raise ValueError(f"a distance matrix must be square, not of shape {D.shape}")
    n = D.shape[0]
    if n < 2:
        raise ValueError("clustering needs at least 2 items")
    if names is not None and len(names) != n:
        raise ValueError(f"{len(names)} names for a {n} x {n} matrix")
    if not np.all(np.isfinite(D)):
        raise ValueError("the distance matrix holds NaN or infinite entries")
    if np.any(D < 0):
        raise ValueError("the distance matrix holds negative entries")
    scale = max(float(D.max()), 1.0)
    if np.max(np.abs(D - D.T)) > SYMMETRY_TOLERANCE * scale:
        raise ValueError("the distance matrix is not symmetric")
    if np.max(np.abs(np.diag(D))) > SYMMETRY_TOLERANCE * scale:
        raise ValueError("the distance matrix has a non-zero diagonal")
    D = D / 2.0 + D.T / 2.0           # the mean of the two, without overflow near 1e308
    np.fill_diagonal(D, 0.0)
    return D


def condensed(D: np.ndarray) -> np.ndarray:
    """(N (N-1) / 2,) upper-triangle entries of a checked (N, N) matrix, row by row."""
    i, j = np.triu_indices(D.shape[0], k=1)
    return D[i, j]


def linkage(D, method: str = "average") -> np.ndarray:
    """scipy linkage matrix (N-1, 4) of the (N, N) distance matrix ``D`` with ``method``."""
    if method not in METHODS:
        raise ValueError(f"unknown linkage method {method!r} (known: {', '.join(METHODS)})")
    d = condensed(check_matrix(D))
    scale = _scale(d)
    Z = _linkage(d / scale if scale != 1.0 else d, method=method)
    if scale != 1.0:
        Z[:, 2] *= scale
        if not np.all(np.isfinite(Z[:, 2])):
            raise ValueError(f"the {method} tree's heights overflow a float (distances near "
                             f"{float(d.max()):.3g})")
    return Z


def _scale(d: np.ndarray) -> float:
    """1, or the power of two at or below the largest distance when they are so large that squaring
    them (ward, the correlation) would overflow: the linkages here are the same for distances
    divided by it, and dividing by a power of two is exact."""
    top = float(d.max(initial=0.0))
    return math.ldexp(1.0, math.frexp(top)[1] - 1) if top > LARGE_DISTANCE else 1.0


def _renumber(raw: np.ndarray) -> np.ndarray:
    """Cluster numbers 1.. in the order in which the items first show each cluster."""
    mapping: dict[int, int] = {}
    for c in raw:
        mapping.setdefault(int(c), len(mapping) + 1)
    return np.array([mapping[int(c)] for c in raw], dtype=np.int64)


def cut(Z: np.ndarray, k: int | None = None, threshold: float | None = None) -> np.ndarray:
    """(N,) cluster numbers (1..) from cutting the tree into ``k`` clusters, or at height
    ``threshold`` (items merged at a height <= threshold share a cluster). Exactly one of
    the two must be given. Cluster 1 holds the first item, the next new number the next
    item in a new cluster, and so on."""
    n = Z.shape[0] + 1
    if (k is None) == (threshold is None):
        raise ValueError("give exactly one of k and threshold")
    if k is not None:
        if not 1 <= k <= n:
            raise ValueError(f"k must lie in 1..{n} for {n} items, not {k}")
        raw = fcluster(Z, t=k, criterion="maxclust")
        if len(set(raw.tolist())) != k:  # ties in merge heights: cut by merge order instead
            raw = _cut_by_merges(Z, k)
    else:
        if not np.isfinite(threshold) or threshold < 0:
            raise ValueError(f"the threshold must be a non-negative number, not {threshold}")
        raw = fcluster(Z, t=threshold, criterion="distance")
    return _renumber(raw)


def _cut_by_merges(Z: np.ndarray, k: int) -> np.ndarray:
    """(N,) raw cluster ids after the first N - k merges of Z (exact k even with tied heights)."""
    n = Z.shape[0] + 1
    parent = np.arange(2 * n - 1)
    for m in range(n - k):
        a, b = int(Z[m, 0]), int(Z[m, 1])
        parent[a] = parent[b] = n + m
    roots = np.empty(n, dtype=np.int64)
    for i in range(n):
        r = i
        while parent[r] != r:
            r = parent[r]
        roots[i] = r
    return roots


def widest_gap_k(Z: np.ndarray) -> int:
    """Number of clusters of the cut through the widest gap between successive merge heights
    (at least 2 when there are at least 3 items; ties go to the smaller k)."""
    n = Z.shape[0] + 1
    if n <= 2:
        return 1
    heights = Z[:, 2]
    gaps = np.diff(heights)  # gap m lies between merge m and m + 1: cutting there leaves n-1-m
    ks = n - 1 - np.arange(len(gaps))
    best = np.flatnonzero(gaps == gaps.max())
    return int(ks[best].min())


def cophenetic_correlation(Z: np.ndarray, D) -> float | None:
    """Pearson correlation between the (N, N) distances ``D`` and the tree's cophenetic ones;
    None where it is undefined: the distances or the tree's heights do not vary (two items,
    or all pairs equally far)."""
    d = condensed(check_matrix(D))
    tree_d = cophenet(Z)
    if np.ptp(d) == 0.0 or np.ptp(tree_d) == 0.0:
        return None
    scale = _scale(d)                  # a correlation does not change with the scale
    if scale != 1.0:
        Z = Z.copy()
        Z[:, 2] /= scale
        d = d / scale
    return float(cophenet(Z, d)[0])


def leaf_order(Z: np.ndarray) -> np.ndarray:
    """(N,) item indices from left to right in the dendrogram."""
    return leaves_list(Z)


def _children(Z: np.ndarray, node: int) -> tuple[int, int]:
    n = Z.shape[0] + 1
    row = Z[node - n]
    return int(row[0]), int(row[1])


def tree(Z: np.ndarray, names: Sequence[str]) -> dict:
    """The dendrogram as nested dicts: a leaf is ``{"name": str, "height": 0.0}``, an inner
    node ``{"height": h, "size": items below, "children": [left, right]}`` (scipy's order,
    the same as the dendrogram's left to right)."""
    n = Z.shape[0] + 1
    if len(names) != n:
        raise ValueError(f"{len(names)} names for a tree of {n} items")
    nodes: list[dict] = [{"name": str(s), "height": 0.0} for s in names]
    for m in range(n - 1):
        a, b = _children(Z, n + m)
        nodes.append({"height": float(Z[m, 2]), "size": int(Z[m, 3]),
                      "children": [nodes[a], nodes[b]]})
    return nodes[-1]


#: characters that force a Newick label into single quotes
_NEWICK_SPECIAL = set(" \t\n()[]':;,")


def _newick_label(name: str) -> str:
    if name and not (set(name) & _NEWICK_SPECIAL):
        return name
    return "'" + name.replace("'", "''") + "'"


def newick(Z: np.ndarray, names: Sequence[str], fmt=None) -> str:
    """Newick text of the tree, branch length = parent height - child height, ending ';'.

    ``fmt`` turns a float into text (default :func:`mocapgeo.io.numbers.fmt`, the shortest
    round-trip positional form).
    """
    fmt = number_text if fmt is None else fmt
    n = Z.shape[0] + 1
    if len(names) != n:
        raise ValueError(f"{len(names)} names for a tree of {n} items")
    heights = np.concatenate([np.zeros(n), Z[:, 2]])
    text = [_newick_label(str(s)) for s in names]
    for m in range(n - 1):
        a, b = _children(Z, n + m)
        h = heights[n + m]
        la = fmt(max(float(h - heights[a]), 0.0))
        lb = fmt(max(float(h - heights[b]), 0.0))
        text.append(f"({text[a]}:{la},{text[b]}:{lb})")
    return text[-1] + ";"


# -- one clustering, all its numbers, and its files --------------------------------------------

#: formats of the clusters file
CLUSTER_FORMATS = ("csv", "json")
#: the ``format`` tag of a JSON clusters file
JSON_TAG = "mocapgeo-clusters"


@dataclass(frozen=True, eq=False)
class Clustering:
    """The result of :func:`cluster_matrix`.

    names: N item names; method: linkage method; Z: (N-1, 4) scipy linkage;
    clusters: (N,) cluster numbers 1..k; k: number of clusters; threshold: the cut height
    asked for (None for a cut by k); cut_rule: how k was chosen ('k', 'threshold', 'labels',
    'widest-gap'); cophenetic: cophenetic correlation (None: undefined, see
    :func:`cophenetic_correlation`); labels: N true labels or None;
    scores: {'ari', 'nmi', 'purity', 'nn1'} against the labels, or None.
    """

    names: tuple[str, ...]
    method: str
    Z: np.ndarray
    clusters: np.ndarray
    k: int
    threshold: float | None
    cut_rule: str
    cophenetic: float | None
    labels: tuple[str, ...] | None = None
    scores: dict | None = None


def cluster_matrix(D, names: Sequence[str], method: str = "average", k: int | None = None,
                   threshold: float | None = None,
                   labels: Sequence[str] | None = None) -> Clustering:
    """Cluster the (N, N) distances ``D`` of items ``names``; cut by ``k`` or ``threshold``.

    With neither, k is the number of distinct ``labels`` if given, else :func:`widest_gap_k`.
    With ``labels`` (N true labels), the four scores of :mod:`mocapgeo.library.evaluate`.
    """
    D = check_matrix(D, names)
    if k is not None and threshold is not None:
        raise ValueError("give k or threshold, not both")
    if labels is not None and len(labels) != len(names):
        raise ValueError(f"{len(labels)} labels for {len(names)} items")
    Z = linkage(D, method)
    if threshold is not None:
        rule = "threshold"
        clusters = cut(Z, threshold=threshold)
    else:
        rule = "k" if k is not None else ("labels" if labels is not None else "widest-gap")
        if k is None:
            k = len(set(labels)) if labels is not None else widest_gap_k(Z)
        clusters = cut(Z, k=k)
    found = int(clusters.max())
    scored = None if labels is None else _scores(D, labels, clusters)
    return Clustering(tuple(str(n) for n in names), method, Z, clusters, found, threshold, rule,
                      cophenetic_correlation(Z, D),
                      None if labels is None else tuple(str(x) for x in labels), scored)


def dumps_clustering(c: Clustering, fmt_name: str, metric: str = "", source: str = "",
                     version: str = "") -> str:
    """The clusters as 'csv' (``name,cluster[,label]`` rows in name order) or 'json' (clusters,
    nested tree, Newick, cophenetic correlation, scores, provenance; sorted keys). Same
    clustering -> same bytes; NaN/inf refused."""
    if fmt_name == "csv":
        buf = io.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        w.writerow(["name", "cluster"] + (["label"] if c.labels is not None else []))
        for i, name in enumerate(c.names):
            w.writerow([name, int(c.clusters[i])] + ([c.labels[i]] if c.labels is not None
                                                     else []))
        return buf.getvalue()
    if fmt_name != "json":
        raise ValueError(f"unknown clusters format {fmt_name!r} (known: csv, json)")
    rows = [{"name": n, "cluster": int(c.clusters[i])} for i, n in enumerate(c.names)]
    if c.labels is not None:
        for row, label in zip(rows, c.labels):
            row["label"] = label
    doc = {
        "format": JSON_TAG,
        "method": c.method,
        "k": c.k,
        "threshold": c.threshold,
        "cut": c.cut_rule,
        "metric": metric,
        "source": source,
        "version": version,
        "cophenetic_correlation": c.cophenetic,
        "clusters": rows,
        "leaf_order": [c.names[i] for i in leaf_order(c.Z)],
        "tree": tree(c.Z, c.names),
        "newick": newick(c.Z, c.names),
        "scores": c.scores,
    }
    return json.dumps(doc, sort_keys=True, indent=1, allow_nan=False) + "\n"
