"""Benchmark: the subject-16 distance matrix (58 motions, 1653 pairs) per metric.

Prints, for each metric: wall time of the whole matrix at M = 100 with -j 1 and -j 2 (speed-up),
time per pair against M, and, as the baseline measured in the same run, fdasrsf's elastic
distance (open and closed curves, warp by DP) on a few of the same curves, extrapolated to the
matrix.  No cache: every pair is computed.

    .venv/bin/python bench/matrix.py [--metrics open,shape] [--samples 25,50,100,200]
                                     [--pairs 40] [--no-serial] [--no-baseline]
"""

from __future__ import annotations

import argparse
import glob
import os
import sys
import time

from mocapgeo.threads import single_blas_thread

single_blas_thread()              # one BLAS thread, as the command line runs (before numpy)

import numpy as np
from _paths import SUBJECT16

#: the speed targets of issue 6 (seconds of wall time for the 58 x 58 matrix at M = 100, -j 2)
TARGETS = {"open": 5.0, "shape": 60.0}
MATRIX_SAMPLES = 100
BASELINE_PAIRS = {"open": 3, "closed": 1}


def load(samples: int):
    from mocapgeo.library import dataset, motion_curves

    paths = sorted(glob.glob(os.path.join(SUBJECT16, "*.amc")))
    if not paths:
        sys.exit(f"bench/matrix.py: no AMC files in {SUBJECT16} (set MOCAPGEO_SHARED)")
    return dataset.load_set(paths, motion_curves.CurveOptions(samples))


def matrix_time(cs, metric: str, jobs: int) -> tuple[float, np.ndarray]:
    from mocapgeo.library import distance as dist

    t0 = time.perf_counter()
    dm = dist.distance_matrix(cs, dist.DistanceOptions(metric, cs.options), jobs=jobs)
    return time.perf_counter() - t0, dm.matrix


def per_pair(metric: str, samples: list[int], n_pairs: int) -> list[tuple[int, float, float]]:
    """(M, wall s, CPU s per pair) on the first n_pairs pairs, in one process, after warm-up."""
    from mocapgeo.library import dataset
    from mocapgeo.library import distance as dist

    out = []
    for m in samples:
        cs = load(m)
        prepared = dataset.metric_data(cs.curves, metric, cs.options.route_weight)
        iu, ju = np.triu_indices(len(cs), 1)
        pairs = np.stack([iu, ju], 1)[:n_pairs]
        dist.pair_block(prepared, pairs[:1], metric)  # compile / warm up
        t0, c0 = time.perf_counter(), time.process_time()
        dist.pair_block(prepared, pairs, metric)
        out.append((m, (time.perf_counter() - t0) / len(pairs),
                    (time.process_time() - c0) / len(pairs)))
    return out


def fdasrsf_pair(metric: str, cs) -> float | None:
    """Seconds per pair of fdasrsf.curve_functions.elastic_distance_curve (None if absent)."""
    closed = {"open": 0, "closed": 1}.get(metric)
    if closed is None:
        return None
    try:
        from fdasrsf.curve_functions import elastic_distance_curve
    except ImportError:
        return None
    times = []
    for k in range(BASELINE_PAIRS[metric]):
        a = np.ascontiguousarray(cs.curves[k].T)
        b = np.ascontiguousarray(cs.curves[k + 1].T)
        t0 = time.perf_counter()
        elastic_distance_curve(a.copy(), b.copy(), closed=closed, rotation=False)
        times.append(time.perf_counter() - t0)
    return float(np.median(times))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--metrics", default="l2,open,closed,shape")
    ap.add_argument("--samples", default="25,50,100,200")
    ap.add_argument("--pairs", type=int, default=40, help="pairs timed per M")
    ap.add_argument("--no-serial", action="store_true", help="skip the -j 1 matrix")
    ap.add_argument("--no-baseline", action="store_true", help="skip fdasrsf")
    args = ap.parse_args(argv)
    metrics = args.metrics.split(",")
    samples = [int(s) for s in args.samples.split(",")]

    t0 = time.perf_counter()
    cs = load(MATRIX_SAMPLES)
    n = len(cs)
    n_pairs = n * (n - 1) // 2
    print(f"loaded {n} motions of subject 16 at M = {MATRIX_SAMPLES} in "
          f"{time.perf_counter() - t0:.2f} s ({n_pairs} pairs), {os.cpu_count()} cores, "
          f"load average {os.getloadavg()[0]:.1f} (other work on the machine slows -j 2)")
    failed = False
    walls: dict[str, float] = {}
    for metric in metrics:
        print(f"== {metric}")
        par, m2 = matrix_time(cs, metric, 2)
        line = f"  matrix -j 2: {par:.2f} s ({1e3 * par / n_pairs:.2f} ms/pair)"
        if not args.no_serial:
            ser, m1 = matrix_time(cs, metric, 1)
            same = "identical" if np.array_equal(m1, m2) else "DIFFERENT"
            line += f"; -j 1: {ser:.2f} s; speed-up {ser / par:.2f}; matrices {same}"
            failed |= same != "identical"
        target = TARGETS.get(metric)
        if target is not None:
            ok = par <= target
            line += f"; target <= {target:.0f} s: {'met' if ok else 'MISSED'}"
        print(line)
        for m, t, cpu in per_pair(metric, samples, args.pairs):
            print(f"  M = {m:4d}: {1e3 * t:8.2f} ms/pair wall, {1e3 * cpu:8.2f} ms CPU"
                  " (one process)")
        walls[metric] = par
    if not args.no_baseline:
        print("== baseline: fdasrsf.curve_functions.elastic_distance_curve (warp by DP, no"
              " rotation), same curves")
        for kind in ("open", "closed"):
            base = fdasrsf_pair(kind, cs)
            if base is None:
                print("  fdasrsf is not installed (extra 'bench')")
                break
            line = (f"  {kind}: {1e3 * base:.0f} ms/pair -> {base * n_pairs / 60:.1f} min for"
                    " the matrix on one core")
            ours = walls.get("shape")
            if ours:
                line += f"; mocapgeo shape -j 2 is {base * n_pairs / ours:.0f}x faster"
            print(line)
    print(f"load average at the end: {os.getloadavg()[0]:.1f}")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
