"""Benchmark of the manifold core: projection onto C^c, path-straightening geodesics, elastic
distances (open, and closed over all start points), numba compile times.

Every ratio is measured in the same run against (a) fdasrsf where it runs (import guarded;
it crashes or is 2-D only for some operations: reported, not hidden), (b) a plain numpy
reference written the textbook way (explicit normal basis, loops over coordinates) and,
for the elastic distances and their accuracy, (c) the session-1 alignment code (polyline
action), read from git history at BASELINE_COMMIT, timed alternately
with the current code in CPU time.
Data: subject-16 whole takes (n = 62: 59 rotation channels + root translation / 10) resampled
to M = 100, 200, 400, and synthetic smooth curves for the growth in n (8, 32, 62, 120).

    .venv/bin/python bench/core.py [--quick] [--no-fdasrsf]
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
import warnings
from functools import partial

#: one core, as the targets say (and multithreaded BLAS on small matrices of a busy machine
#: is slower than one thread); set before numpy is imported, inherited by the subprocesses
from mocapgeo.threads import single_blas_thread

single_blas_thread()

import numpy as np
from _paths import SAMPLES, SUBJECT16

#: the commit whose alignment code (session 1: polyline action) is the speed/accuracy baseline
BASELINE_COMMIT = "736bcbd"
#: root translation scale (length units per radian) that makes n = 62
TRANSLATION_SCALE = 10.0
#: targets of issue 3 at M = 100, one core (seconds per call)
TARGETS = {"projection": 1e-3, "geodesic": 0.1, "open distance": 2e-3,
           "closed distance": 20e-3}
#: each timing repeats a call until this much time has passed (seconds) ...
MIN_TIME = 0.3
#: ... or this many calls
MAX_CALLS = 50


def timed(fn, *args, min_time: float = MIN_TIME, max_calls: int = MAX_CALLS,
          **kwargs) -> float:
    """Median CPU seconds per call of fn(*args, **kwargs) (one warm-up call first): CPU time,
    as the interleaved distance timings, because other jobs on a shared machine stretch the
    wall clock (the projection's wall-clock median once doubled between two runs)."""
    fn(*args, **kwargs)
    times = []
    start = time.perf_counter()
    while len(times) < max_calls and (time.perf_counter() - start < min_time or len(times) < 3):
        t0 = time.process_time()
        fn(*args, **kwargs)
        times.append(time.process_time() - t0)
    return float(np.median(times))


def exponent(xs, ts) -> float:
    """Fitted exponent p of t ~ x^p (least squares in log-log)."""
    return float(np.polyfit(np.log(xs), np.log(ts), 1)[0])


# -- data ------------------------------------------------------------------------------------

def take_curves(names, m: int):
    """Unit SRVs (m, 62) of whole subject-16 takes read as open curves: not closed."""
    from mocapgeo import io
    from mocapgeo.library import motion_curves
    from mocapgeo.manifold import curves

    folder = SUBJECT16 if os.path.isdir(SUBJECT16) else SAMPLES
    out = []
    for name in names:
        c = motion_curves.channel_curve(io.load(os.path.join(folder, name + ".amc")),
                                   TRANSLATION_SCALE)
        out.append(curves.to_srv(curves.resample(c, m)).q)
    return out


def synthetic(seed: int, m: int, n: int) -> np.ndarray:
    """Unit SRV (m, n) of a random smooth periodic curve plus a drift (not closed)."""
    from mocapgeo.manifold import curves

    rng = np.random.default_rng(seed)
    t = np.arange(m + 1) / m
    c = sum(np.sin(2 * np.pi * f * t[:, None] + rng.uniform(0, 6, n)) * rng.normal(size=n) / f
            for f in range(1, 5))
    c = c + t[:, None] * rng.normal(size=n)
    return curves.to_srv(c).q


# -- plain numpy references ------------------------------------------------------------------

def reference_project(q: np.ndarray, tol: float = 1e-12, max_iter: int = 100) -> np.ndarray:
    """Textbook Newton projection: explicit basis b_i (n, M, n), Jacobian by a double loop."""
    from mocapgeo.manifold import closed as closed_curves
    from mocapgeo.manifold import sphere

    q = sphere.normalize(q)
    n = q.shape[1]
    for _ in range(max_iter):
        r = closed_curves.residual(q)
        if np.linalg.norm(r) <= tol:
            break
        basis = closed_curves.normal_basis(q)
        jac = np.empty((n, n))
        for i in range(n):
            for j in range(n):
                jac[i, j] = sphere.inner(basis[i], basis[j])
        beta = np.linalg.solve(jac, -r)
        step = np.tensordot(beta, basis, axes=1)
        t = 1.0
        while t > 1e-9:
            cand = sphere.normalize(q + t * step)
            if np.linalg.norm(closed_curves.residual(cand)) < np.linalg.norm(r):
                break
            t *= 0.5
        q = cand
    return q


# -- fdasrsf ---------------------------------------------------------------------------------

def fdasrsf_or_none():
    try:
        import fdasrsf.curve_functions as cf
        import fdasrsf.geodesic as gd
    except ImportError:
        return None
    return cf, gd


def curve_of(q: np.ndarray) -> np.ndarray:
    """fdasrsf's layout (n, T) of the closed polyline of q."""
    from mocapgeo.manifold import curves

    c = curves.srv_inverse(q, np.zeros(q.shape[1]), closed=False)
    return np.ascontiguousarray(c.T)


def try_call(fn, *args, **kwargs) -> float | str:
    """Seconds per call of fn(*args, **kwargs), or 'fails: ErrorType: message' if it raises."""
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return timed(fn, *args, min_time=0.0, max_calls=1, **kwargs)
    except Exception as e:                       # noqa: BLE001 - reported, not hidden
        return f"fails: {type(e).__name__}: {str(e)[:60]}"


# -- report ----------------------------------------------------------------------------------

def row(what: str, ours: float, baselines: dict[str, float | str | None]):
    cells = [f"{what:38s} {ours * 1e3:9.3f} ms"]
    for name, base in baselines.items():
        if isinstance(base, float):
            ratio = base / ours
            cells.append(f"{name} {base * 1e3:9.1f} ms (x{ratio:7.0f})" if ratio >= 10 else
                         f"{name} {base * 1e3:9.2f} ms (x{ratio:7.2f})")
        elif base:
            cells.append(f"{name} {base}")
    print("  ".join(cells), flush=True)


def bench_projection(ms, fd):
    from mocapgeo.manifold import closed as closed_curves

    print("\n== projection onto C^c of a whole take (walk 16_15, n = 62, not periodic)")
    times = []
    for m in ms:
        (q,) = take_curves(["16_15"], m)
        ours = timed(closed_curves.project, q)
        times.append(ours)
        res = np.linalg.norm(closed_curves.residual(closed_curves.project(q)))
        base = {"numpy-ref": timed(reference_project, q, min_time=0.0, max_calls=3)}
        if fd is not None and m == ms[0]:
            cf, _ = fd
            base["fdasrsf"] = try_call(cf.project_curve, np.ascontiguousarray(q.T))
        row(f"M = {m:4d}  |G| after = {res:.1e}", ours, base)
        if m == ms[0]:
            check("projection", ours)
    if len(ms) > 1:
        print(f"  growth in M: t ~ M^{exponent(ms, times):.2f}")
    if fd is not None:
        cf, _ = fd
        q3 = synthetic(1, ms[0], 3)
        ours3 = timed(closed_curves.project, q3)
        fd3 = try_call(cf.project_curve, np.ascontiguousarray(q3.T))
        row(f"M = {ms[0]:4d}, n = 3 (fdasrsf's case)", ours3, {"fdasrsf": fd3})


def bench_geodesic(ms, fd):
    from mocapgeo.manifold import closed as closed_curves
    from mocapgeo.manifold import geodesic

    print("\n== closed geodesic by path-straightening (walk 16_15 -> run 16_35, n = 62)")
    times = []
    for m in ms:
        a, b = (closed_curves.project(q) for q in take_curves(["16_15", "16_35"], m))
        g = geodesic.path_straighten(a, b)
        ours = timed(geodesic.path_straighten, a, b, min_time=0.5, max_calls=5)
        times.append(ours)
        row(f"M = {m:4d}  L = {g.length:.5f}, {g.iterations} it", ours, {})
        if m == ms[0]:
            check("geodesic", ours)
    if len(ms) > 1:
        print(f"  growth in M: t ~ M^{exponent(ms, times):.2f}")
    if fd is not None:
        _, gd = fd
        a2, b2 = (closed_curves.project(synthetic(s, ms[0], 2)) for s in (3, 4))
        ours2 = timed(geodesic.path_straighten, a2, b2, k=5, max_calls=5)
        fd2 = try_call(gd.path_straightening, curve_of(a2), curve_of(b2), init="geod",
                       T=ms[0], k=5)
        row(f"M = {ms[0]:4d}, n = 2, K = 5 (fdasrsf's case)", ours2, {"fdasrsf": fd2})
        a62, b62 = (closed_curves.project(q) for q in take_curves(["16_15", "16_35"], ms[0]))
        fd62 = try_call(gd.path_straightening, curve_of(a62), curve_of(b62), init="geod",
                        T=ms[0], k=5)
        print(f"  fdasrsf at n = 62: {fd62 if isinstance(fd62, str) else f'{fd62:.2f} s'}")


def bench_growth_in_n(m, ns):
    from mocapgeo.manifold import closed as closed_curves
    from mocapgeo.manifold import geodesic

    print(f"\n== growth in n (synthetic, M = {m})")
    tp, tg = [], []
    for n in ns:
        q0, q1 = synthetic(5, m, n), synthetic(6, m, n)
        tp.append(timed(closed_curves.project, q0))
        a, b = closed_curves.project(q0), closed_curves.project(q1)
        tg.append(timed(geodesic.path_straighten, a, b, min_time=0.3, max_calls=5))
        print(f"  n = {n:4d}: projection {tp[-1] * 1e3:8.3f} ms   geodesic {tg[-1] * 1e3:8.1f} ms",
              flush=True)
    print(f"  growth in n: projection t ~ n^{exponent(ns, tp):.2f}, "
          f"geodesic t ~ n^{exponent(ns, tg):.2f}")


#: subject-16 pairs (walks, runs, jumps, turns) for the elastic distances; the samples' three
#: pairs when the shared data is absent
DISTANCE_PAIRS = [("16_15", "16_35"), ("16_01", "16_15"), ("16_11", "16_40"),
                  ("16_20", "16_31"), ("16_02", "16_57"), ("16_08", "16_45"),
                  ("16_24", "16_29"), ("16_33", "16_52")]
SAMPLE_PAIRS = [("16_15", "16_35"), ("16_01", "16_15"), ("16_01", "16_35")]
#: repeats of each interleaved old/new timing (the minimum CPU time counts)
AB_REPEATS = 3
#: smooth test curves for the accuracy d(c, c o gamma): count, Fourier modes (amplitude 1/f^3)
ACCURACY_CURVES = 12
ACCURACY_MODES = 3


def ab_timed(old, new, repeats: int = AB_REPEATS) -> tuple[float, float]:
    """Minimum CPU seconds of old() and new(), run alternately (one warm-up call each)."""
    old(), new()
    t_old = t_new = np.inf
    for _ in range(repeats):
        t0 = time.process_time()
        old()
        t1 = time.process_time()
        new()
        t2 = time.process_time()
        t_old, t_new = min(t_old, t1 - t0), min(t_new, t2 - t1)
    return t_old, t_new


def smooth_curve(seed: int, m: int, closed: bool, gamma=None):
    """Unit SRV (m, n) of a random smooth curve c o gamma (n = 2..120), sampled on m segments
    (projected onto C^c when closed)."""
    from mocapgeo.manifold import closed as closed_curves
    from mocapgeo.manifold import curves

    rng = np.random.default_rng(seed)
    n = int(rng.integers(2, 121))
    f = np.arange(1, ACCURACY_MODES + 1)
    coef = rng.normal(size=(ACCURACY_MODES, 2, n)) / (f ** 3.0)[:, None, None]
    drift = np.zeros(n) if closed else rng.normal(size=n)
    t = curves.sample_times(m if closed else m + 1, closed)
    t = t if gamma is None else gamma(t)
    c = t[:, None] * drift
    for k in range(ACCURACY_MODES):
        w = 2 * np.pi * (k + 1) * t[:, None]
        c = c + np.cos(w) * coef[k, 0] + np.sin(w) * coef[k, 1]
    q = curves.to_srv(c, closed).q
    return closed_curves.project(q) if closed else q


def baseline():
    """The session-1 alignment module (``reparam`` and its ``_dp``) at BASELINE_COMMIT
    (:func:`_history.module_at`)."""
    from _history import module_at

    module_at(BASELINE_COMMIT, "mocapgeo/manifold/_dp.py", "baseline_dp")
    return module_at(BASELINE_COMMIT, "mocapgeo/manifold/reparam.py", "baseline_reparam",
                     [("from mocapgeo.manifold import _dp", "import baseline_dp as _dp")])


def bench_accuracy(ms):
    from mocapgeo.manifold import reparam

    old = baseline()

    print("\n== accuracy: d(c, c o gamma) (rad) for smooth random curves, warps "
          "t + a sin(pi t) / pi (|a| <= 0.6) and, closed, any start point")
    for closed in (False, True):
        for m in ms:
            rng = np.random.default_rng(2026)
            d_old, d_new = [], []
            for _ in range(ACCURACY_CURVES):
                seed, a, s = int(rng.integers(2 ** 31)), rng.uniform(-0.6, 0.6), rng.uniform()
                if closed:
                    def gamma(t, a=a, s=s):
                        return s + t + a * np.sin(2 * np.pi * t) / (2 * np.pi)
                else:
                    def gamma(t, a=a):
                        return t + a * np.sin(np.pi * t) / np.pi
                b, g = smooth_curve(seed, m, closed), smooth_curve(seed, m, closed, gamma)
                d_old.append(old.distance(b, g, closed=closed))
                d_new.append(reparam.distance(b, g, closed=closed))
            print(f"  {'closed' if closed else 'open  '} M = {m:4d}: session 1 mean "
                  f"{np.mean(d_old):.1e} max {np.max(d_old):.1e}   now mean {np.mean(d_new):.1e}"
                  f" max {np.max(d_new):.1e}", flush=True)


def bench_distances(ms, fd, quick):
    from mocapgeo.manifold import reparam

    old = baseline()

    pairs = DISTANCE_PAIRS if os.path.isdir(SUBJECT16) else SAMPLE_PAIRS
    if quick:
        pairs = pairs[:3]
    names = sorted({x for pair in pairs for x in pair})
    print(f"\n== elastic distances, symmetric (pair_distance on prepared curves), mean of "
          f"{len(pairs)} subject-16 pairs, n = 62; CPU time, session-1 code "
          f"(git {BASELINE_COMMIT}) interleaved")
    for closed in (False, True):
        what = "closed, all start points" if closed else "open"
        times = []
        for m in ms:
            srvs = dict(zip(names, take_curves(names, m)))
            t_old, t_new, change = [], [], []
            for x, y in pairs:
                pn = reparam.prepare(srvs[x], closed), reparam.prepare(srvs[y], closed)
                po = old.prepare(srvs[x], closed), old.prepare(srvs[y], closed)
                to, tn = ab_timed(partial(old.pair_distance, *po),
                                  partial(reparam.pair_distance, *pn))
                t_old.append(to)
                t_new.append(tn)
                change.append(reparam.pair_distance(*pn) - old.pair_distance(*po))
            ours = float(np.mean(t_new))
            times.append(ours)
            base = {"session 1": float(np.mean(t_old))}
            if fd is not None and m == ms[0] and not (closed and quick):
                cf, _ = fd
                a, b = srvs[pairs[0][0]], srvs[pairs[0][1]]
                base["fdasrsf"] = try_call(cf.elastic_distance_curve, curve_of(a), curve_of(b),
                                           closed=int(closed), rotation=False)
            row(f"{what:24s} M = {m:4d}", ours, base)
            print(f"  {'':24s} distance now - session 1: mean {np.mean(change):+.1e}, "
                  f"max |.| {np.max(np.abs(change)):.1e}", flush=True)
            if m == ms[0]:
                check("closed distance" if closed else "open distance", ours)
        if len(ms) > 1:
            print(f"  growth in M ({what}): t ~ M^{exponent(ms, times):.2f}")


def bench_distance_growth_in_n(m, ns):
    from mocapgeo.manifold import reparam

    print(f"\n== elastic distances, growth in n (synthetic, M = {m}, CPU time)")
    for closed in (False, True):
        ts = []
        for n in ns:
            pa, pb = (reparam.prepare(synthetic(s, m, n), closed) for s in (5, 6))
            ts.append(ab_timed(partial(int), partial(reparam.pair_distance, pa, pb))[1])
            print(f"  {'closed' if closed else 'open  '} n = {n:4d}: {ts[-1] * 1e3:8.2f} ms",
                  flush=True)
        print(f"  growth in n ({'closed' if closed else 'open'}): t ~ n^{exponent(ns, ts):.2f}")


def bench_numba():
    print("\n== numba compile time of the DP (fresh cache dir: cold, then cached)")
    code = ("import time, numpy as np; t0 = time.perf_counter();"
            "from mocapgeo.manifold import reparam;"
            "r = np.random.default_rng(0); a = r.normal(size=(50, 4)); b = r.normal(size=(50, 4));"
            "reparam.distance(a, b); reparam.distance(a, b, closed=True);"
            "print(time.perf_counter() - t0)")
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache)
        runs = []
        for _ in range(2):
            out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                                 text=True, check=False)
            if out.returncode != 0:
                print("  failed:", out.stderr.strip().splitlines()[-1:])
                return
            runs.append(float(out.stdout.strip()))
    print(f"  import + first open and closed distance: cold {runs[0]:.2f} s, "
          f"cached {runs[1]:.2f} s")


MISSED = []


def check(target: str, seconds: float):
    if seconds > TARGETS[target]:
        MISSED.append(f"{target}: {seconds * 1e3:.2f} ms > {TARGETS[target] * 1e3:.0f} ms")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true",
                    help="M = 100 only, fewer baselines, no numba compile timing")
    ap.add_argument("--no-fdasrsf", action="store_true", help="skip the fdasrsf baselines")
    args = ap.parse_args()
    fd = None if args.no_fdasrsf else fdasrsf_or_none()
    if fd is None and not args.no_fdasrsf:
        print("fdasrsf is not installed: its baselines are skipped")
    ms = [100] if args.quick else [100, 200, 400]
    ns = [8, 62] if args.quick else [8, 32, 62, 120]
    print(f"mocapgeo manifold core; data: {SUBJECT16 if os.path.isdir(SUBJECT16) else SAMPLES}")
    print("times are medians of CPU time per call on one process; ratios = baseline / ours")
    bench_projection(ms, fd)
    bench_geodesic(ms, fd)
    bench_growth_in_n(100, ns)
    bench_distances(ms, fd, args.quick)
    bench_distance_growth_in_n(100, ns)
    bench_accuracy([100] if args.quick else [50, 100, 200])
    if not args.quick:
        bench_numba()
    print("\ntargets at M = 100:", "all met" if not MISSED else "missed: " + "; ".join(MISSED))
    return 0


if __name__ == "__main__":
    sys.exit(main())
