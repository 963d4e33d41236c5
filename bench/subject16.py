"""The paper's clustering test (Sec. 4.3, Fig. 6) on all 58 motions of CMU subject 16.

    python bench/subject16.py [--samples M] [-j N] [--cache DIR] [--out DIR] [--check]

For each metric (l2 = the linear baseline, open, closed = the paper's choice, shape = motion
space) the 58 x 58 matrix is computed once (finished pairs are kept in --cache, so a rerun
takes seconds), then clustered with each linkage and scored against the coarse labels
(jump / run / walk, cut at 3 clusters) and the fine ones (data/labels/subject16_fine.tsv,
cut at as many clusters as classes). Writes:

    OUT/<metric>.json                  the distance matrices (mocapgeo distance's JSON)
    OUT/subject16.md                   the table (markdown), also printed
    docs/img/subject16_dendrograms.png l2 and shape dendrograms side by side (default linkage)

``--check`` exits 1 unless the geodesic metrics meet the clustering bar with the default linkage
(ARI >= 0.90, purity >= 0.95, 1-NN 1.00 on 3 labels, 1-NN >= 0.90 on the fine ones, each
beating l2).
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

from mocapgeo.threads import single_blas_thread

single_blas_thread()              # as the command line runs; before numpy is imported

from _paths import LABELS, ROOT, SUBJECT16

FIGURE = ROOT / "docs" / "img" / "subject16_dendrograms.png"

METRICS = ("l2", "open", "closed", "shape")
#: the metrics the clustering bar applies to, and the linear baseline they must beat
GEODESIC = ("closed", "shape")
BASELINE = "l2"
#: the clustering bar (coarse labels at 3 clusters, default linkage)
BAR = {"ari": 0.90, "purity": 0.95, "nn1": 1.0, "fine_nn1": 0.90}
#: the two panels of the figure
FIGURE_METRICS = ("l2", "shape")
#: the curve options printed under the table
CURVE_KEYS = ("samples", "channels", "features", "root_weight", "heading_weight",
              "route_weight")


def parse_args(argv):
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--samples", "-M", type=int, default=None, help="curve segments M")
    p.add_argument("-j", "--jobs", type=int, default=os.cpu_count() or 1)
    p.add_argument("--cache", default=str(ROOT / "build" / "paper" / "pairs"))
    p.add_argument("--out", default=str(ROOT / "build" / "paper"))
    p.add_argument("--figure", default=str(FIGURE))
    p.add_argument("--metrics", default=",".join(METRICS))
    p.add_argument("--channels", default=None, help="curve channels (distance --channels)")
    p.add_argument("--root-weight", type=float, default=None, help="distance --root-weight")
    p.add_argument("--heading-weight", type=float, default=None,
                   help="distance --heading-weight")
    p.add_argument("--route-weight", type=float, default=None, help="distance --route-weight")
    p.add_argument("--features", default=None, help="distance --features (euler, rotvec)")
    p.add_argument("--check", action="store_true", help="exit 1 if the bar is not met")
    return p.parse_args(argv)


def matrices(paths, metrics, curve, jobs, cache, out):
    """{metric: DistanceMatrix}, computed through the pair cache; seconds per metric."""
    from mocapgeo.io.matrix import write_matrix
    from mocapgeo.library import distance as dist

    found, seconds = {}, {}
    given = {k: v for k, v in curve.items() if v is not None}
    for metric in metrics:
        opts = dist.options(metric, **given)
        t0 = time.perf_counter()
        dm = dist.distance_matrix(paths, opts, jobs=jobs, cache=cache)
        seconds[metric] = time.perf_counter() - t0
        write_matrix(dm, str(Path(out) / f"{metric}.json"))
        found[metric] = dm
        print(f"  {metric:6s} {len(dm.names)} x {len(dm.names)} in {seconds[metric]:.1f} s",
              file=sys.stderr)
    return found, seconds


def evaluate(found, coarse, fine):
    """{(metric, method): {scores}}: coarse at 3 clusters, fine at as many as classes."""
    from mocapgeo.io.labels import match_labels
    from mocapgeo.library.cluster import METHODS, cluster_matrix

    rows = {}
    for metric, dm in found.items():
        lc = match_labels(dm.names, coarse)
        lf = match_labels(dm.names, fine)
        for method in METHODS:
            c = cluster_matrix(dm.matrix, dm.names, method, k=len(set(lc)), labels=lc)
            f = cluster_matrix(dm.matrix, dm.names, method, k=len(set(lf)), labels=lf)
            rows[metric, method] = {**c.scores, "coph": c.cophenetic,
                                    **{f"fine_{k}": v for k, v in f.scores.items()}}
    return rows


def table(rows, n_fine) -> str:
    """The markdown table of all metrics and methods."""
    head = ("| metric | linkage | ARI | NMI | purity | 1-NN | fine ARI | fine NMI | fine purity"
            " | fine 1-NN | cophenetic |")
    lines = [head, "|" + "---|" * (head.count("|") - 1)]
    for (metric, method), s in rows.items():
        lines.append(f"| {metric} | {method} | {s['ari']:.3f} | {s['nmi']:.3f} | "
                     f"{s['purity']:.3f} | {s['nn1']:.3f} | {s['fine_ari']:.3f} | "
                     f"{s['fine_nmi']:.3f} | {s['fine_purity']:.3f} | {s['fine_nn1']:.3f} | "
                     f"{s['coph']:.3f} |")
    lines.append("")
    lines.append(f"Coarse: 3 labels (jump 9, run 23, walk 26), cut at 3 clusters. Fine: "
                 f"{n_fine} labels (jump; walk or run x straight, veer, 90-degree turn, stop), "
                 f"cut at {n_fine} clusters. 1-NN = leave-one-out nearest-neighbour accuracy "
                 "(does not depend on the linkage).")
    return "\n".join(lines) + "\n"


def check(rows, method) -> list[str]:
    """Failures of the clustering bar for the default linkage ``method`` (empty = all met)."""
    bad = []
    base = rows.get((BASELINE, method))
    for metric in GEODESIC:
        s = rows.get((metric, method))
        if s is None:
            bad.append(f"{metric}: not computed")
            continue
        for key, bar in BAR.items():
            if s[key] < bar:
                bad.append(f"{metric} {key} {s[key]:.3f} < {bar}")
        if base is not None:
            for key in ("ari", "purity", "fine_nn1"):
                if s[key] <= base[key] and s[key] < 1.0:
                    bad.append(f"{metric} {key} {s[key]:.3f} does not beat {BASELINE}'s "
                               f"{base[key]:.3f}")
    return bad


def figure(found, coarse, method, path):
    from mocapgeo.io.labels import match_labels
    from mocapgeo.library.cluster import cluster_matrix
    from mocapgeo.plot.cluster import save_comparison_figure

    panels = []
    for metric in FIGURE_METRICS:
        if metric not in found:
            continue
        dm = found[metric]
        lc = match_labels(dm.names, coarse)
        c = cluster_matrix(dm.matrix, dm.names, method, k=len(set(lc)), labels=lc)
        s = c.scores
        panels.append((f"{metric}: ARI {s['ari']:.2f}, purity {s['purity']:.2f}", c))
    save_comparison_figure(path, panels, title=f"CMU subject 16, {method} linkage, 3 clusters")


def main(argv=None) -> int:
    args = parse_args(sys.argv[1:] if argv is None else argv)
    from mocapgeo.cli.cluster import DEFAULT_METHOD
    from mocapgeo.io import read_text
    from mocapgeo.io.labels import read_labels

    if not SUBJECT16.is_dir():
        print(f"subject16.py: {SUBJECT16} is missing (set MOCAPGEO_SHARED)", file=sys.stderr)
        return 1
    metrics = [m.strip() for m in args.metrics.split(",") if m.strip()]
    paths = sorted(str(p) for p in SUBJECT16.glob("*.amc"))
    Path(args.out).mkdir(parents=True, exist_ok=True)
    coarse = read_labels(read_text(str(LABELS / "subject16.tsv")))
    fine = read_labels(read_text(str(LABELS / "subject16_fine.tsv")))
    print(f"subject 16: {len(paths)} motions, metrics {', '.join(metrics)}", file=sys.stderr)
    curve = {"samples": args.samples, "channels": args.channels, "root_weight": args.root_weight,
             "heading_weight": args.heading_weight, "route_weight": args.route_weight,
             "features": args.features}
    found, seconds = matrices(paths, metrics, curve, args.jobs, args.cache, args.out)
    rows = evaluate(found, coarse, fine)
    text = table(rows, len(set(fine.values())))
    text += "\nCurves: " + "; ".join(
        f"{m}: " + ", ".join(f"{k} {v}" for k, v in sorted(dm.options.items())
                             if k in CURVE_KEYS)
        for m, dm in found.items()) + ".\n"
    text += "\nWall time per matrix (this run, cached pairs are free): " + ", ".join(
        f"{m} {s:.1f} s" for m, s in seconds.items()) + "\n"
    from mocapgeo.io.atomic import write_text

    write_text(str(Path(args.out) / "subject16.md"), text)
    print(text)
    if args.figure:
        Path(args.figure).parent.mkdir(parents=True, exist_ok=True)
        figure(found, coarse, DEFAULT_METHOD, args.figure)
        print(f"figure: {args.figure}", file=sys.stderr)
    bad = check(rows, DEFAULT_METHOD)
    for b in bad:
        print(f"below the bar: {b}", file=sys.stderr)
    if not bad:
        print(f"clustering bar met with {DEFAULT_METHOD} linkage", file=sys.stderr)
    return 1 if (bad and args.check) else 0


if __name__ == "__main__":
    sys.exit(main())
