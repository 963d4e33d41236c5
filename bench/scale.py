"""Benchmark: distance pairs per second against workers, in process, on a pool and on Dask.

The database is the first N (--motions, default 20) of subject 16's 58 takes as they are; above
58 the takes are repeated with small random time warps t -> t + a sin(pi t), |a| <= WARP.  For
each metric the same pairs are computed in this process (``compute_pairs``, -j 1: the serial
baseline), on the local process pool (-j 2), on a LocalCluster of 1 worker and on one of 2
workers (one thread each, 127.0.0.1), the cluster path being exactly that of ``mocapgeo
distance --scheduler``.  Printed: wall time, pairs per second and the speed-up against the
serial run of each, the 1-worker cost against the serial one (target: within 10 %), the
2-worker speed-up (target: >= 1.7 on 2 cores), whether all runs gave identical values, and what
the measured rates make of the whole CMU database and of a 10,000-motion library.  Cluster
start-up is not timed (it is paid once per run, not per pair); scattering, the probe and
streaming the results are.

    .venv/bin/python bench/scale.py [--motions 20] [--metrics shape] [--shape-pairs 0]
                                    [--repeat 1] [--seed 7] [--results]

--motions 58 is subject 16's whole matrix (1,653 pairs).  shape, at 10-40 ms a pair, computes a
random sample of --shape-pairs of its pairs (0 = all); the other metrics all pairs.  With
--repeat R the runs are interleaved R times and the best time of each is kept (the machine may
be shared).  --results writes docs/results/scale.md.  Exit status 1 if the values ever differ.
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
from _paths import ROOT, SUBJECT16

#: largest warp amplitude a (|a| < 1/pi keeps the warp increasing)
WARP = 0.05
#: the speed targets
SPEEDUP_TARGET = 1.7
COST_TOLERANCE = 0.10
#: libraries the measured rates are extrapolated to: (what, motions)
LIBRARIES = (("the CMU database", 2548), ("a studio library", 10000))
#: the cluster size the 1-worker rate is extrapolated to
CLUSTER_WORKERS = 64
RESULTS = ROOT / "docs" / "results" / "scale.md"


def database(n: int, seed: int):
    """A CurveSet of n motions (M = 100): subject 16's first n takes, or, above 58, warped
    copies of all of them (keys from the curves)."""
    from mocapgeo.library import dataset, motion_curves
    from mocapgeo.manifold.curves import evaluate, sample_times

    paths = sorted(glob.glob(os.path.join(SUBJECT16, "*.amc")))
    if not paths:
        sys.exit(f"bench/scale.py: no AMC files in {SUBJECT16} (set MOCAPGEO_SHARED)")
    if n <= len(paths):
        return dataset.load_set(paths[:n], motion_curves.CurveOptions())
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
    ap.add_argument("--motions", type=int, default=20, help="58: subject 16's whole matrix")
    ap.add_argument("--metrics", default="shape")
    ap.add_argument("--shape-pairs", type=int, default=0, help="0 = all pairs")
    ap.add_argument("--repeat", type=int, default=1, help="rounds; the best time is kept")
    ap.add_argument("--seed", type=int, default=7)
    ap.add_argument("--results", action="store_true", help=f"write {RESULTS.relative_to(ROOT)}")
    args = ap.parse_args(argv)

    from mocapgeo.library import dask_backend, dataset
    from mocapgeo.library import distance as dist
    from mocapgeo.library.pairs import pair_block

    lines = []

    def say(text=""):
        print(text, flush=True)
        lines.append(text)

    t0 = time.perf_counter()
    cs = database(args.motions, args.seed)
    what = "subject 16's first" if len(cs) < 58 else "subject 16's" if len(cs) == 58 else \
        "warped copies of subject 16's"
    say(f"{len(cs)} motions ({what} takes) at M = {cs.options.samples}, read in "
        f"{time.perf_counter() - t0:.1f} s; {os.cpu_count()} cores, load average "
        f"{os.getloadavg()[0]:.1f} at the start")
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
                client.run(pair_block, dataset.metric_data(cs.curves[:2], metric),
                           np.array([[0, 1]]), metric)
            best = {k: math.inf for k in ("local", "pool", 1, 2)}
            same = True
            for _ in range(args.repeat):  # rounds interleave the runs, so load hits all alike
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
            for line in report(metric, len(pairs), best, start, same):
                say(line)
    say(f"load average {os.getloadavg()[0]:.1f} at the end")
    if args.results:
        write_results(" ".join(["bench/scale.py", *(argv if argv is not None else sys.argv[1:])]),
                      len(cs), lines)
    return 1 if failed else 0


def write_results(command: str, n: int, lines: list[str]) -> None:
    """docs/results/scale.md: what was run, how to read it, and the printed lines."""
    RESULTS.write_text(f"""# Pairs per second against workers

Back to [results](../results.md). Written by `{command}` ({n} motions; `--motions 58` is
subject 16's whole matrix, the default 20 its first 20 takes).

Each run computes the same pairs: serially in one process (`-j 1`, the baseline), on the local
process pool (`-j 2`), and on a Dask `LocalCluster` of 1 and of 2 worker processes (one thread
each, 127.0.0.1), as `mocapgeo distance --scheduler` does. Cluster start-up is not counted.
The two cores are shared with other jobs: the load averages say how busy the machine was, and
with a load above 2 a speed-up says as much about the other jobs as about the workers
([dask](dask.md) has runs on a quiet machine). The last lines scale the measured rates to
bigger libraries: on 2 cores at the best 2-process rate, and on {CLUSTER_WORKERS} workers at
{CLUSTER_WORKERS} times the 1-worker rate (linear scaling: the work is independent blocks of
pairs, but a real cluster adds its network and scheduler, so read that as the least time).

```
""" + "\n".join(lines) + "\n```\n")


def duration(seconds: float) -> str:
    """'41 s', '12.5 min', '3.2 h' or '4.1 days'."""
    for unit, size in (("days", 86400), ("h", 3600), ("min", 60)):
        if seconds >= 2 * size:
            return f"{seconds / size:.1f} {unit}"
    return f"{seconds:.0f} s"


def report(metric: str, n_pairs: int, best: dict, start: dict, same: bool) -> list[str]:
    """The lines of one metric's result."""
    ratio = best[1] / best["local"]
    speedup = best[1] / best[2]
    out = [f"== {metric}: {n_pairs} pairs"]
    names = {"local": "serial (-j 1)", "pool": "pool (-j 2)", 1: "dask 1 worker",
             2: "dask 2 workers"}
    for k, name in names.items():
        extra = f"  (cluster start {start[k]:.1f} s, not counted)" if k in start else ""
        out.append(f"  {name:15s} {best[k]:8.2f} s  {n_pairs / best[k]:8.1f} pairs/s  "
                   f"x{best['local'] / best[k]:.2f} of serial{extra}")
    out.append(f"  cost per pair, 1 worker / serial: {ratio:.3f} (target <= "
               f"{1 + COST_TOLERANCE:.2f}: {'met' if ratio <= 1 + COST_TOLERANCE else 'MISSED'})")
    out.append(f"  speed-up 2 workers / 1: {speedup:.2f} (target >= {SPEEDUP_TARGET}: "
               f"{'met' if speedup >= SPEEDUP_TARGET else 'MISSED'})")
    out.append(f"  values: {'identical' if same else 'DIFFERENT'} in all runs")
    two = n_pairs / min(best["pool"], best[2])
    many = CLUSTER_WORKERS * n_pairs / best[1]
    for what, n in LIBRARIES:
        p = n * (n - 1) // 2
        out.append(f"  {what} ({n:,} motions, {p:,} pairs): {duration(p / two)} on 2 cores, "
                   f"{duration(p / many)} on {CLUSTER_WORKERS} workers")
    return out


if __name__ == "__main__":
    sys.exit(main())
