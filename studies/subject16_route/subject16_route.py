"""Experiment: the route term's weight on subject 16 (issue 6's fine labels), cross-validated.

    python studies/subject16_route/subject16_route.py [--metric shape] [-H 0 5] [-w 0 0.1 ...]
        [-j N] [--cache DIR] [--verify] [--out FILE]

The fine labels (straight / veer / 90-degree turn / stop) differ by the root's path on the
ground.  The distances compare it beside the angle curves: d = sqrt(d_curves^2 + (w d_route)^2)
(``mocapgeo distance --route-weight w``, :func:`mocapgeo.library.motion_curves.route`).  For each heading
weight H the curves' matrix (route off) is computed once through ``distance_matrix`` (pairs kept
in --cache, shared with ``bench/subject16.py``), the route matrix once, and every w combines the
two exactly as ``pair_block`` does (``--verify`` recomputes the default w through the library and
reports the largest difference).  Printed per (H, w): coarse ARI for the four linkages at 3 clusters, purity and
1-NN (average), fine 1-NN on all takes and within the walks and within the runs alone.

Then the choice of w without peeking at the takes it is scored on: choose w on the walks (best
walk fine 1-NN among the weights whose coarse clustering stays exact with all four linkages;
ties: the middle of the tied weights) and report the runs' fine 1-NN at that w, and the other
way round.
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

from mocapgeo.threads import single_blas_thread

single_blas_thread()              # one BLAS thread, as the command line runs (before numpy)

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "bench"))   # for _paths
from _paths import LABELS, ROOT, SUBJECT16, append_lines

#: route weights tried by default (0 = no route)
WEIGHTS = (0.0, 0.1, 0.2, 0.25, 0.3, 0.35, 0.4, 0.45, 0.5, 0.6, 0.8)
#: heading weights tried by default
HEADINGS = (0.0, 5.0)


def route_matrix(cs) -> np.ndarray:
    """(N, N) route distances of a CurveSet whose curves end with the route columns."""
    from mocapgeo.library import dataset

    routes = dataset.metric_data(cs.curves, "l2", route_weight=1.0).route
    n = len(routes)
    out = np.zeros((n, n))
    for i in range(n):
        for j in range(i + 1, n):
            out[i, j] = out[j, i] = dataset.route_distance(routes[i], routes[j])
    return out


def fine_nn_within(d, names, coarse, fine, gait) -> float:
    from mocapgeo.library.evaluate import nn1_accuracy

    idx = [i for i, n in enumerate(names) if coarse[i] == gait]
    return nn1_accuracy(d[np.ix_(idx, idx)], [fine[i] for i in idx])


def choose(rows, on: str, check: str):
    """(w chosen on ``on``, score of ``check`` there): best ``on`` among the weights whose
    coarse clustering stays exact with every linkage; ties -> the middle weight of the tied."""
    ok = [r for r in rows if min(r["ari"].values()) == 1.0]
    best = max(r[on] for r in ok)
    tied = [r for r in ok if r[on] == best]
    pick = tied[len(tied) // 2]
    return pick["w"], pick[check]


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--metric", default="shape")
    p.add_argument("-H", "--headings", nargs="+", type=float, default=list(HEADINGS))
    p.add_argument("-w", "--weights", nargs="+", type=float, default=list(WEIGHTS))
    p.add_argument("-j", "--jobs", type=int, default=os.cpu_count() or 1)
    p.add_argument("--cache", default=str(ROOT / "build" / "paper" / "pairs"))
    p.add_argument("--verify", action="store_true",
                   help="check one combined matrix against distance_matrix with the route")
    p.add_argument("--out", default=None, help="append the markdown rows to this file")
    args = p.parse_args(argv)
    from mocapgeo.cli.cluster import DEFAULT_METHOD
    from mocapgeo.io import read_text
    from mocapgeo.io.labels import match_labels, read_labels
    from mocapgeo.library import dataset, motion_curves
    from mocapgeo.library import distance as dist
    from mocapgeo.library.cluster import METHODS, cluster_matrix

    paths = sorted(str(x) for x in SUBJECT16.glob("*.amc"))
    cs = dataset.load_set(paths, motion_curves.CurveOptions(route_weight=1.0))
    routes = route_matrix(cs)
    header = ("| metric | heading | route w | ARI avg / compl / single / ward | purity | 1-NN | "
              "fine 1-NN | walks | runs |")
    lines = [header, "|---|---|---|---|---|---|---|---|---|"]
    print("\n".join(lines), flush=True)
    summary = []
    for h in args.headings:
        plain = dist.distance_matrix(paths, dist.options(args.metric, heading_weight=h,
                                                         route_weight=0.0),
                                     jobs=args.jobs, cache=args.cache)
        names = list(plain.names)
        coarse = match_labels(names, read_labels(read_text(str(LABELS / "subject16.tsv"))))
        fine = match_labels(names, read_labels(read_text(str(LABELS / "subject16_fine.tsv"))))
        rows = []
        for w in args.weights:
            d = np.hypot(plain.matrix, w * routes)
            sc = {m: cluster_matrix(d, names, m, k=3, labels=coarse).scores for m in METHODS}
            f = cluster_matrix(d, names, DEFAULT_METHOD, k=len(set(fine)), labels=fine).scores
            row = {"w": w, "ari": {m: s["ari"] for m, s in sc.items()}, "fine": f["nn1"],
                   "walk": fine_nn_within(d, names, coarse, fine, "walk"),
                   "run": fine_nn_within(d, names, coarse, fine, "run")}
            rows.append(row)
            s = sc[DEFAULT_METHOD]
            line = (f"| {args.metric} | {h:g} | {w:g} | "
                    + " / ".join(f"{row['ari'][m]:.3f}" for m in METHODS)
                    + f" | {s['purity']:.3f} | {s['nn1']:.3f} | {row['fine']:.3f} | "
                    f"{row['walk']:.3f} | {row['run']:.3f} |")
            lines.append(line)
            print(line, flush=True)
        w_walk, runs_at = choose(rows, "walk", "run")
        w_run, walks_at = choose(rows, "run", "walk")
        summary.append(f"heading {h:g}: chosen on the walks w = {w_walk:g} -> runs' fine 1-NN "
                       f"{runs_at:.3f}; chosen on the runs w = {w_run:g} -> walks' fine 1-NN "
                       f"{walks_at:.3f}")
        if args.verify and h == motion_curves.DEFAULT_HEADING_WEIGHT:
            w = motion_curves.DEFAULT_ROUTE_WEIGHT
            full = dist.distance_matrix(paths, dist.options(args.metric, heading_weight=h,
                                                            route_weight=w),
                                        jobs=args.jobs, cache=args.cache)
            combined = np.hypot(plain.matrix, w * routes)
            err = np.abs(full.matrix - combined).max() / combined.max()
            summary.append(f"verify (heading {h:g}, route {w:g}): distance_matrix and the "
                           f"combined matrix differ by at most {err:.1e} (relative)")
    print("\n".join(summary))
    if args.out:
        append_lines(args.out, lines + [""] + summary)
    return 0


if __name__ == "__main__":
    sys.exit(main())
