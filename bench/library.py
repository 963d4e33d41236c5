"""Benchmark: exact K-nearest search (``distance --query``) in a library of 10,000 motions
generated from the real takes (CMU subject 16 and the other subjects' walks and runs).

Each library motion is a variant of one source take, made on its frames (120 fps) and then
resampled to the curve grid as ``mocapgeo index`` does: another tempo (a uniform speed-up or
slow-down of 0.7-1.4 and a smooth time warp t + a sin(pi t) / pi, |a| <= WARP), another frame
rate (24, 30, 60 or 120 fps), a crop (CROP..100 % of the frames), a mirror image (left and
right swapped and reflected, in MIRROR of the variants) and small noise (up to NOISE rad on
the joint features); its name says its source and what was done.  The generated curves are
cached in build/ (.npz, no pickle), keyed by the options.

Printed: library generation (or cache) time; index build time (the bounds of every curve, on
--jobs processes) and the size of the index file; then for --probes random library members:
the exact search against the rest of the library (median and quantiles of its wall time, the
fraction of the library it never computed a distance for) and, as the check, the brute-force
scan on a subset of the library (--subset random members plus every variant of the probe's
own source; the full scan of 10,000 pairs a probe is about 4 minutes of CPU): its top-K must
equal the pruned search's top-K on that subset, names and values.  Pair distances of the
check are cached in build/ (a PairCache), so a rerun only times.

    .venv/bin/python bench/library.py [--motions 10000] [--probes 100] [--subset 40] [-k 5]
                                      [--jobs 2] [--seed 7] [--results]
"""

from __future__ import annotations

import argparse
import dataclasses
import glob
import hashlib
import os
import sys
import time

from mocapgeo.threads import single_blas_thread

single_blas_thread()

import numpy as np
from _paths import ROOT, SHARED, SUBJECT16

#: largest amplitude a of the time warp t + a sin(pi t) / pi (|a| < 1 keeps it increasing)
WARP = 0.25
#: uniform speed factors of a tempo change (the frame count is divided by it)
SPEEDS = (0.7, 1.4)
#: frame rates of the variants (the sources are 120 fps)
FRAME_RATES = (24, 30, 60, 120)
SOURCE_FPS = 120
#: a crop keeps at least this fraction of the frames
CROP = 0.75
#: fraction of the variants that are mirror images
MIRROR = 0.25
#: largest standard deviation (rad) of the noise on the joint features
NOISE = 0.01
#: the median query time target (seconds, 2 cores)
QUERY_TARGET = 2.0
RESULTS = ROOT / "docs" / "results" / "library.md"


def source_paths() -> list[str]:
    paths = sorted(glob.glob(os.path.join(SUBJECT16, "*.amc")))
    paths += sorted(glob.glob(os.path.join(SHARED, "cmu", "other-subjects", "*", "*.amc")))
    if not paths:
        sys.exit(f"bench/library.py: no AMC files in {SUBJECT16} (set MOCAPGEO_SHARED)")
    return paths


def source_frames(paths, options):
    """[(name, (F, n) frame features)] and the feature names: the curve of each take at its
    own frames (``motion_curve`` with M = F - 1 resamples onto the frames themselves)."""
    from mocapgeo.body.features import feature_names
    from mocapgeo.io import load
    from mocapgeo.library import motion_curves

    out, names = [], None
    for p in paths:
        motion = load(p)
        names = names or feature_names(motion.skeleton)
        opts = dataclasses.replace(options, samples=motion.n_frames - 1)
        out.append((os.path.splitext(os.path.basename(p))[0],
                    motion_curves.motion_curve(motion, opts)))
    return out, names


def mirror_map(feature_names: list[str], n: int, heading_weight: float):
    """(columns, signs) taking a curve (.., n) to its mirror image across the body's sagittal
    plane (x -> -x): left and right joints swapped, rotation vectors reflected as axial
    vectors (x kept, y and z negated), the heading negated, the route's sideways column
    negated."""
    index = {name: i for i, name in enumerate(feature_names)}
    cols = np.arange(n)
    signs = np.ones(n)
    for i, name in enumerate(feature_names):
        joint, comp = name.rsplit(".", 1)
        other = {"l": "r", "r": "l"}.get(joint[0], "") + joint[1:]
        cols[i] = index.get(f"{other}.{comp}", i)
        signs[i] = 1.0 if comp == "x" else -1.0
    extra = len(feature_names)
    if heading_weight > 0:
        signs[extra] = -1.0
        extra += 1
    signs[n - 1] = -1.0                                   # route: (forward, sideways)
    return cols, signs


def variant(frames: np.ndarray, rng, mirror, options) -> tuple[np.ndarray, str]:
    """One variant (M+1, n) of a take's frame features (F, n), and what was done to it."""
    from mocapgeo.library.motion_curves import ROUTE_DIMS
    from mocapgeo.manifold.curves import resample

    f = frames.shape[0]
    what = []
    # crop: a window of the frames; the route restarts there, turned to the window's heading
    keep = rng.uniform(CROP, 1.0)
    if keep < 0.999:
        n_keep = max(8, round(keep * f))
        s = int(rng.integers(0, f - n_keep + 1))
        x = frames[s:s + n_keep].copy()
        what.append(f"crop {s}+{n_keep}")
        if options.route_weight > 0:
            h = 0.0
            if options.heading_weight > 0:
                col = frames.shape[1] - ROUTE_DIMS - 1
                h = (frames[s, col] - frames[0, col]) / options.heading_weight
            c, sn = np.cos(h), np.sin(h)
            r = x[:, -ROUTE_DIMS:] - x[0, -ROUTE_DIMS:]
            x[:, -ROUTE_DIMS:] = np.column_stack([c * r[:, 0] + sn * r[:, 1],
                                                  c * r[:, 1] - sn * r[:, 0]])
    else:
        x = frames.copy()
    # tempo and frame rate: the frames sampled at warped times, at the new rate
    speed = rng.uniform(*SPEEDS)
    fps = int(rng.choice(FRAME_RATES))
    a = rng.uniform(-WARP, WARP)
    n_out = max(8, round(len(x) / speed * fps / SOURCE_FPS))
    t = np.linspace(0.0, 1.0, n_out)
    t = t + a * np.sin(np.pi * t) / np.pi
    src = np.linspace(0.0, 1.0, len(x))
    x = np.column_stack([np.interp(t, src, x[:, j]) for j in range(x.shape[1])])
    what.append(f"x{speed:.2f} warp {a:+.2f} {fps} fps")
    if rng.uniform() < MIRROR:
        cols, signs = mirror
        x = x[:, cols] * signs
        what.append("mirror")
    sigma = rng.uniform(0, NOISE)
    joints = x.shape[1] - (ROUTE_DIMS if options.route_weight > 0 else 0) - \
        (1 if options.heading_weight > 0 else 0)
    x[:, :joints] += sigma * rng.normal(size=(len(x), joints))
    what.append(f"noise {sigma:.3f}")
    return resample(x, options.samples), ", ".join(what)


def library(n: int, seed: int, options):
    """CurveSet of n motions (the sources first, then variants) and their labels; cached."""
    from mocapgeo.library import dataset

    tag = hashlib.sha256(repr((n, seed, options, WARP, SPEEDS, FRAME_RATES, CROP, MIRROR,
                               NOISE)).encode()).hexdigest()[:12]
    cache = ROOT / "build" / f"library-{n}-{tag}.npz"
    if cache.exists():
        with np.load(cache, allow_pickle=False) as z:
            names, labels, curves = z["names"].tolist(), z["labels"].tolist(), z["curves"]
    else:
        paths = source_paths()
        sources, feature_names = source_frames(paths, options)
        mirror = mirror_map(feature_names, sources[0][1].shape[1], options.heading_weight)
        rng = np.random.default_rng(seed)
        names = [name for name, _ in sources]
        labels = [f"{name}: source" for name in names]
        curves = [_resample(x, options) for _, x in sources]
        while len(curves) < n:
            k = int(rng.integers(len(sources)))
            name, frames = sources[k]
            c, what = variant(frames, rng, mirror, options)
            names.append(f"{name}~{len(curves):05d}")
            labels.append(f"{name}: {what}")
            curves.append(c)
        curves = np.stack(curves[:n])
        names, labels = names[:n], labels[:n]
        cache.parent.mkdir(exist_ok=True)
        np.savez(cache, names=np.array(names), labels=np.array(labels), curves=curves)
    keys = tuple(hashlib.sha256(c.tobytes()).hexdigest() for c in curves)
    return dataset.CurveSet(tuple(names), tuple(names), keys, keys, curves, options), labels


def _resample(frames: np.ndarray, options) -> np.ndarray:
    from mocapgeo.manifold.curves import resample

    return resample(frames, options.samples)


def _norms_chunk(args):
    from mocapgeo.library import search

    curves, route_weight = args
    return search.shape_norms(curves, route_weight)[0]


def build_index(cs, jobs: int) -> tuple[np.ndarray, float, int]:
    """(norms (N, n), seconds, bytes of the index file): ``mocapgeo index``'s work on jobs
    processes (the curves are made already), written to build/."""
    from mocapgeo.library import dataset

    t0 = time.perf_counter()
    chunks = [(cs.curves[s:s + 250], cs.options.route_weight)
              for s in range(0, len(cs), 250)]
    if jobs > 1:
        import multiprocessing
        from concurrent.futures import ProcessPoolExecutor

        with ProcessPoolExecutor(jobs, mp_context=multiprocessing.get_context("forkserver")) \
                as pool:
            norms = np.concatenate(list(pool.map(_norms_chunk, chunks)))
    else:
        norms = np.concatenate([_norms_chunk(c) for c in chunks])
    path = ROOT / "build" / f"library-{len(cs)}.index.npz"
    dataset.save_index(cs, str(path), shape_norms=norms)
    return norms, time.perf_counter() - t0, path.stat().st_size


def main(argv=None) -> int:
    from mocapgeo.io.pair_cache import PairCache
    from mocapgeo.library import dataset, search
    from mocapgeo.library import distance as dist

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--motions", type=int, default=10000)
    ap.add_argument("--probes", type=int, default=100)
    ap.add_argument("--subset", type=int, default=40,
                    help="random library members in each probe's brute-force check")
    ap.add_argument("-k", type=int, default=5)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--seed", type=int, default=7)
    ap.add_argument("--results", action="store_true", help=f"write {RESULTS.relative_to(ROOT)}")
    args = ap.parse_args(argv)
    opts = dist.options("shape")
    lines = []

    def say(text=""):
        print(text, flush=True)
        lines.append(text)

    t0 = time.perf_counter()
    cs, labels = library(args.motions, args.seed, opts.curve)
    sources = [label.split(":")[0] for label in labels]
    say(f"library: {len(cs)} motions from {len(set(sources))} takes, curves {cs.curves.shape}"
        f" ({time.perf_counter() - t0:.1f} s, cached in build/); {os.cpu_count()} cores,"
        f" load average {os.getloadavg()[0]:.1f}")
    norms, build_s, size = build_index(cs, args.jobs)
    say(f"index: bounds of {len(cs)} curves in {build_s:.1f} s on {args.jobs} processes; file"
        f" {size / 2 ** 20:.1f} MiB ({size / len(cs) / 1024:.1f} KiB a motion)")
    rng = np.random.default_rng(args.seed + 1)
    probes = rng.choice(len(cs), size=min(args.probes, len(cs)), replace=False)
    cache = PairCache(str(ROOT / "build" / "library-pairs"), opts.as_dict())
    times, pruned, computed, agree = [], [], [], 0
    for n_probe, i in enumerate(probes):
        rest = np.array([j for j in range(len(cs)) if j != i])
        probe, db = cs.subset([i]), cs.subset(rest)
        t1 = time.perf_counter()
        found = search.knn(probe, db, args.k, opts, norms=norms[rest], jobs=args.jobs)
        times.append(time.perf_counter() - t1)
        pruned.append(found.pruned)
        computed.append(found.computed)
        # the check: brute force on a subset holding the probe's whole source family
        family = [j for j in rest if sources[j] == sources[i]]
        others = rng.choice([j for j in rest if sources[j] != sources[i]],
                            size=min(args.subset, len(rest) - len(family)), replace=False)
        sub = np.array(sorted(set(family) | set(others.tolist())))
        full = dist.compute_pairs(dataset.CurveSet.concat([probe, cs.subset(sub)]),
                                  [(0, r + 1) for r in range(len(sub))], opts,
                                  jobs=args.jobs, cache=cache)
        order = sorted(range(len(sub)), key=lambda r: (full[r], cs.names[sub[r]]))[:args.k]
        on_sub = search.knn(probe, cs.subset(sub), args.k, opts, norms=norms[sub],
                            jobs=args.jobs, cache=cache)
        same = on_sub.names == [cs.names[sub[r]] for r in order] and \
            np.array_equal(on_sub.distances, full[order])
        agree += same
        print(f"  probe {n_probe + 1:3d} {cs.names[i]:12s} {times[-1]:6.2f} s, computed "
              f"{found.computed:5d} of {found.candidates}, top-{args.k} "
              f"{' '.join(found.names)}; subset of {len(sub)}: "
              f"{'same' if same else 'DIFFERENT'}", flush=True)
    t = np.array(times)
    say(f"queries: {len(t)} probes, k = {args.k}, {args.jobs} processes: median {np.median(t):.2f}"
        f" s (quartiles {np.percentile(t, 25):.2f} .. {np.percentile(t, 75):.2f}, max"
        f" {t.max():.2f}); target <= {QUERY_TARGET:g} s: "
        f"{'met' if np.median(t) <= QUERY_TARGET else 'MISSED'}")
    say(f"pruning: median {100 * np.median(pruned):.2f} % of the library never computed (mean"
        f" {np.mean(computed):.0f} exact distances a query, min {min(computed)}, max"
        f" {max(computed)})")
    say(f"check: top-{args.k} of the pruned search == brute-force top-{args.k} on each probe's"
        f" subset (its {args.subset} random members plus its source's variants): {agree} of"
        f" {len(t)}")
    if args.results:
        RESULTS.parent.mkdir(exist_ok=True)
        RESULTS.write_text("# Exact nearest-neighbour search in a 10,000-motion library\n\n"
                           "Written by `bench/library.py --results`.\n\n```\n"
                           + "\n".join(lines) + "\n```\n")
    return 0 if agree == len(t) else 1


if __name__ == "__main__":
    sys.exit(main())
