"""Experiment: how much weight should the root's heading channel get (subject 16, issue 6)?

    python studies/subject16_heading/subject16_heading.py [-w W ...] [--metrics shape,...]
        [--channels rotations,joints] [-j N] [--cache DIR] [--out FILE]

The fine labels of subject 16 (straight / veer / 90-degree turn / stop) differ by the path the
actor walked, i.e. by the root's heading.  For each metric, channel selection and heading weight
W (``mocapgeo distance --heading-weight W``) this computes the 58 x 58 matrix through
``ops.distance.distance_matrix`` (pairs kept in --cache, shared with ``bench/subject16.py``),
clusters it with each linkage and prints coarse ARI / purity / 1-NN (3 clusters) and the fine
labels' leave-one-out 1-NN.  Not part of ``make paper``: a cold run takes ~1 min per shape
matrix and ~1.5 min per closed one on 2 cores.  The weight it finds is tuned on this very set.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

from mocapgeo.threads import single_blas_thread

single_blas_thread()              # one BLAS thread, as the command line runs (before numpy)

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "bench"))   # for _paths
from _paths import LABELS, ROOT, SUBJECT16, append_lines

#: heading weights tried by default (0 = no heading column)
WEIGHTS = (0.0, 2.0, 5.0, 10.0, 15.0, 20.0)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("-w", "--weights", nargs="+", type=float, default=list(WEIGHTS))
    p.add_argument("--metrics", default="shape")
    p.add_argument("--channels", default="joints")
    p.add_argument("-j", "--jobs", type=int, default=os.cpu_count() or 1)
    p.add_argument("--cache", default=str(ROOT / "build" / "paper" / "pairs"))
    p.add_argument("--out", default=None, help="append the markdown rows to this file")
    args = p.parse_args(argv)
    from mocapgeo.io import read_text
    from mocapgeo.io.labels import match_labels, read_labels
    from mocapgeo.library import distance as dist
    from mocapgeo.library.cluster import METHODS, cluster_matrix

    paths = sorted(str(x) for x in SUBJECT16.glob("*.amc"))
    header = ("| metric | channels | heading weight | linkage | ARI | purity | 1-NN | fine 1-NN |"
              "\n|---|---|---|---|---|---|---|---|")
    print(header)
    rows = []
    for metric in args.metrics.split(","):
        for channels in args.channels.split(","):
            for w in args.weights:
                opts = dist.options(metric, channels=channels, heading_weight=w)
                t0 = time.perf_counter()
                dm = dist.distance_matrix(paths, opts, jobs=args.jobs, cache=args.cache)
                secs = time.perf_counter() - t0
                coarse = match_labels(dm.names, read_labels(read_text(
                    str(LABELS / "subject16.tsv"))))
                fine = match_labels(dm.names, read_labels(read_text(
                    str(LABELS / "subject16_fine.tsv"))))
                for method in METHODS:
                    c = cluster_matrix(dm.matrix, dm.names, method, k=len(set(coarse)),
                                       labels=coarse).scores
                    f = cluster_matrix(dm.matrix, dm.names, method, k=len(set(fine)),
                                       labels=fine).scores
                    row = (f"| {metric} | {channels} | {w:g} | {method} | {c['ari']:.3f} | "
                           f"{c['purity']:.3f} | {c['nn1']:.3f} | {f['nn1']:.3f} |")
                    rows.append(row)
                    print(row)
                print(f"  ({metric} {channels} w={w:g}: {secs:.1f} s)", file=sys.stderr)
                sys.stdout.flush()
    if args.out:
        append_lines(args.out, rows)
    return 0


if __name__ == "__main__":
    sys.exit(main())
