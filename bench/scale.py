"""Benchmark: distance pairs on Dask, 1 worker against 2, and against the local run.

The database is N motions (default 500): subject 16's 58 takes, repeated with small random
time warps t -> t + a sin(pi t), |a| <= WARP.  For each metric the same pairs are computed in this
process (``compute_pairs``, -j 1), on the local process pool (-j 2: the speed-up two processes
get on this machine right now, a yardstick when it is shared), on a LocalCluster of 1 worker
and on one of 2 workers (one thread each, 127.0.0.1), the cluster path being exactly that of
``mocapgeo distance --scheduler``.  Printed: wall time and cost per pair of each, the 1-worker
cost against the local one (target: within 10 %), the 2-worker speed-up (target: >= 1.7 on
2 cores) and whether all runs gave identical values.  Cluster start-up is not timed (it is
paid once per run, not per pair); scattering, the probe and streaming the results are.

    .venv/bin/python bench/scale.py [--motions 500] [--metrics open,shape]
                                    [--shape-pairs 1000] [--repeat 1] [--seed 7]

open computes the full matrix (124,750 pairs for 500 motions); shape, at 20-40 ms a pair, a
random sample of --shape-pairs of its pairs (0 = all: about an hour on one core for 500).
With --repeat R the runs are interleaved R times and the best time of each is kept (the
machine may be shared).  Exit status 1 if the values ever differ.
"""

from __future__ import annotations

import argparse
import contextlib
import glob
import hashlib
import math
import os
import sys

# one BLAS thread per process, as the command line runs (mocapgeo.cli.main); before numpy loads,
# so that the local pool and the Dask workers (which inherit it) compete on equal terms
from mocapgeo.threads import single_blas_thread

single_blas_thread()
import time

import numpy as np
from _paths import SUBJECT16

#: largest warp amplitude a (|a| < 1/pi keeps the warp increasing)
WARP = 0.05
#: targets of issue 7
SPEEDUP_TARGET = 1.7
COST_TOLERANCE = 0.10


def database(n: int, seed: int):
    """A CurveSet of n warped copies of subject 16's takes (M = 100), keys from the curves."""
    from mocapgeo.library import dataset, motion_curves
    from mocapgeo.manifold.curves import evaluate, sample_times

    paths = sorted(glob.glob(os.path.join(SUBJECT16, "*.amc")))
    if not paths:
        sys.exit(f"bench/scale.py: no AMC files in {SUBJECT16} (set MOCAPGEO_SHARED)")
    base = dataset.load_set(paths, motion_curves.CurveOptions())
    rng = np.random.default_rng(seed)
    t = sample_times(base.curves.shape[1], closed=False)
    names, curves, keys = [], [], []
    for k in range(n):
        i, copy = k % len(base), k // len(base)
        a = 0.0 if copy == 0 else rng.uniform(-WARP, WARP)
        c = evaluate(base.curves[i], t + a * np.sin(np.pi * t))
        names.append(f"{base.names[i]}~{copy}")
        curves.append(c)
        keys.append(hashlib.sha256(c.tobytes()).hexdigest())
    idx = [k % len(base) for k in range(n)]
    return dataset.CurveSet(tuple(names), tuple(base.paths[i] for i in idx),
                            tuple(base.sha256[i] for i in idx), tuple(keys), np.stack(curves),
                            base.options)


def pair_list(n: int, sample: int, seed: int) -> list[tuple[int, int]]:
    iu, ju = np.triu_indices(n, 1)
    if 0 < sample < len(iu):
        pick = np.sort(np.random.default_rng(seed).choice(len(iu), sample, replace=False))
        iu, ju = iu[pick], ju[pick]
    return list(zip(iu.tolist(), ju.tolist()))


def timed(cs, pairs, opts, scheduler=None, jobs=1) -> tuple[float, np.ndarray]:
    from mocapgeo.library import distance as dist

    t0 = time.perf_counter()
    values = dist.compute_pairs(cs, pairs, opts, jobs=jobs, scheduler=scheduler)
    return time.perf_counter() - t0, values


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--motions", type=int, default=500)
    ap.add_argument("--metrics", default="open,shape")
    ap.add_argument("--shape-pairs", type=int, default=1000)
    ap.add_argument("--repeat", type=int, default=1, help="rounds; the best time is kept")
    ap.add_argument("--seed", type=int, default=7)
    args = ap.parse_args(argv)

    from mocapgeo.library import dask_backend, dataset
    from mocapgeo.library import distance as dist

    t0 = time.perf_counter()
    cs = database(args.motions, args.seed)
    print(f"{len(cs)} motions (subject 16 x warps) at M = {cs.options.samples} in "
          f"{time.perf_counter() - t0:.1f} s; {os.cpu_count()} cores")
    failed = False
    with contextlib.ExitStack() as stack:
        clients, start = {}, {}
        for workers in (1, 2):
            t0 = time.perf_counter()
            clients[workers] = stack.enter_context(dask_backend.connect("local", jobs=workers))
            start[workers] = time.perf_counter() - t0
        for metric in args.metrics.split(","):
            opts = dist.DistanceOptions(metric, cs.options)
            pairs = pair_list(len(cs), args.shape_pairs if metric == "shape" else 0, args.seed)
            # warm up this process and the workers alike (imports, numba), then time
            timed(cs, pairs[:1], opts)
            for client in clients.values():
                client.run(dist.pair_block, dataset.metric_data(cs.curves[:2], metric),
                           np.array([[0, 1]]), metric)
            best = {k: math.inf for k in ("local", "pool", 1, 2)}
            same = True
            for _ in range(args.repeat):  # rounds interleave the three, so load hits all alike
                wall, ref = timed(cs, pairs, opts)
                best["local"] = min(best["local"], wall)
                wall, values = timed(cs, pairs, opts, jobs=2)
                best["pool"] = min(best["pool"], wall)
                same &= np.array_equal(values, ref)
                for w, client in clients.items():
                    wall, values = timed(cs, pairs, opts, scheduler=client.scheduler.address)
                    best[w] = min(best[w], wall)
                    same &= np.array_equal(values, ref)
            failed |= not same
            report(metric, len(pairs), best, start, same)
    return 1 if failed else 0


def report(metric: str, n_pairs: int, best: dict, start: dict, same: bool) -> None:
    ms = 1e3 / n_pairs
    ratio = best[1] / best["local"]
    speedup = best[1] / best[2]
    print(f"== {metric}: {n_pairs} pairs")
    print(f"  local (-j 1)    {best['local']:8.2f} s  {best['local'] * ms:7.3f} ms/pair")
    print(f"  local (-j 2)    {best['pool']:8.2f} s  {best['pool'] * ms:7.3f} ms/pair  (process "
          f"pool: speed-up {best['local'] / best['pool']:.2f}, what the machine gives now)")
    for w in (1, 2):
        print(f"  dask {w} worker{'s' if w > 1 else ' '}  {best[w]:8.2f} s  {best[w] * ms:7.3f} "
              f"ms/pair  (cluster start {start[w]:.1f} s, not counted)")
    print(f"  cost per pair, 1 worker / local: {ratio:.3f} (target <= "
          f"{1 + COST_TOLERANCE:.2f}: {'met' if ratio <= 1 + COST_TOLERANCE else 'MISSED'})")
    print(f"  speed-up 2 workers / 1: {speedup:.2f} (target >= {SPEEDUP_TARGET}: "
          f"{'met' if speedup >= SPEEDUP_TARGET else 'MISSED'})")
    print(f"  values: {'identical' if same else 'DIFFERENT'} in all runs")


if __name__ == "__main__":
    sys.exit(main())
