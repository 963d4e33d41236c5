"""What the curve low-pass (``--smooth``) does to the motion-space distance, on real takes.

    python bench/metric.py [--smooth 0,0.01,0.02,0.04] [-j 2] [--results]

For each candidate ``smooth`` (the Gaussian's standard deviation in cycles of the motion,
0 = the raw frames as they are) on the ``shape`` metric:

- copies of each take of ``cmu/other-subjects`` that show the same motion (replayed at another
  pace within +-15 %, at 60 and 30 fps, blurred by a Gaussian of 2 and 4 frames,
  :mod:`mocapgeo.body.retime`): the copy's distance over the take's distance to its nearest
  other take (the range over the takes; the bar is 0.1);
- the distances of each take to its nearest other take at M = 100 and M = 400 (largest
  relative change; the bar is 5 %);
- subject 16 (58 takes): ARI at 3 clusters (average linkage) and fine 1-NN
  (data/labels/subject16_fine.tsv), and other-subjects' ARI (walk / run);
- the wall time of subject 16's 58 x 58 matrix with ``-j``, against smooth = 0 in this run.

Then the table of docs/metric.md: one walk against copies of itself and another walk of the
same person, at M = 100 and 200, raw and with the default.  ``--results`` writes all of it to
docs/results/metric.md.
"""

from __future__ import annotations

import argparse
import os
import sys
import time

from mocapgeo.threads import single_blas_thread

single_blas_thread()              # as the command line runs; before numpy is imported

import numpy as np
from _paths import LABELS, ROOT, SHARED, SUBJECT16

OTHERS = SHARED / "cmu" / "other-subjects"
RESULTS = ROOT / "docs" / "results" / "metric.md"
#: the take and the other walk of the same person for the table (CMU 07_01 / 07_08 when the
#: shared data has them, else the two walks of subject 2)
TABLE_TAKES = (("07_01", "07_08"), ("02_01", "02_02"))
#: the copies every take is compared with: (label, kind, argument)
COPIES = (("pace +-15 %", "pace", 0.15), ("60 fps", "fps", 2), ("30 fps", "fps", 4),
          ("Gaussian 2 frames", "blur", 2.0), ("Gaussian 4 frames", "blur", 4.0))
#: the bars of the checks
RATIO_BAR = 0.1
CONVERGENCE_BAR = 0.05
#: grids of the convergence check
COARSE, FINE = 100, 400


def parse_args(argv):
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--smooth", default="0.02,0.03,0.05",
                   help="candidate --smooth values (periods), comma separated")
    p.add_argument("-j", "--jobs", type=int, default=2)
    p.add_argument("--results", action="store_true", help=f"write {RESULTS}")
    return p.parse_args(argv)


def copy_of(motion, kind: str, arg):
    from mocapgeo.body import retime

    if kind == "pace":
        return retime.replay(motion, retime.pace_warp(arg))
    if kind == "fps":
        return retime.decimate(motion, arg)
    return retime.blur(motion, arg)


def curves(motions, smooth: float, samples: int):
    """(N, M+1, n) shape-metric curves of Motions with the given smoothing."""
    from mocapgeo.library import distance, motion_curves

    opts = distance.options("shape", samples, smooth=smooth).curve
    return np.stack([motion_curves.motion_curve(m, opts) for m in motions]), opts


def pair_distances(curve_stack, opts, pair_list) -> np.ndarray:
    from mocapgeo.library import dataset, pairs

    prepared = dataset.metric_data(curve_stack, "shape", opts.route_weight)
    d, fails = pairs.pair_block(prepared, np.asarray(pair_list), "shape")
    if fails:
        raise RuntimeError(f"pairs failed: {fails}")
    return d


def others_matrix(motions, smooth: float, samples: int) -> np.ndarray:
    """(N, N) shape distances of the other-subjects takes."""
    c, opts = curves(motions, smooth, samples)
    n = len(motions)
    iu, ju = np.triu_indices(n, 1)
    d = pair_distances(c, opts, np.stack([iu, ju], 1))
    out = np.zeros((n, n))
    out[iu, ju] = out[ju, iu] = d
    return out


def copy_ratios(motions, matrix, smooth: float, samples: int) -> dict[str, np.ndarray]:
    """{copy label: (N,) copy distance / nearest other take's distance}."""
    n = len(motions)
    nearest = np.where(np.eye(n, dtype=bool), np.inf, matrix).min(axis=1)
    out = {}
    for label, kind, arg in COPIES:
        c, opts = curves(list(motions) + [copy_of(m, kind, arg) for m in motions], smooth,
                         samples)
        d = pair_distances(c, opts, np.stack([np.arange(n), np.arange(n) + n], 1))
        out[label] = d / nearest
    return out


def convergence(motions, matrix, smooth: float) -> float:
    """Largest relative change of each take's nearest-other distance from M = 100 to 400."""
    n = len(motions)
    nn = np.argmin(np.where(np.eye(n, dtype=bool), np.inf, matrix), axis=1)
    pairs = sorted({(min(i, j), max(i, j)) for i, j in enumerate(nn)})
    worst = 0.0
    coarse = {p: matrix[p] for p in pairs}
    c, opts = curves(motions, smooth, FINE)
    fine = pair_distances(c, opts, pairs)
    for p, f in zip(pairs, fine):
        worst = max(worst, abs(coarse[p] - f) / f)
    return worst


def subject16(smooth: float, jobs: int, coarse_labels, fine_labels):
    """(ARI, fine 1-NN, seconds) of subject 16's shape matrix."""
    from mocapgeo.io.labels import match_labels
    from mocapgeo.library import distance
    from mocapgeo.library.cluster import cluster_matrix
    from mocapgeo.library.evaluate import nn1_accuracy

    paths = sorted(str(p) for p in SUBJECT16.glob("*.amc"))
    t0 = time.perf_counter()
    dm = distance.distance_matrix(paths, distance.options("shape", smooth=smooth), jobs=jobs)
    seconds = time.perf_counter() - t0
    lc = match_labels(dm.names, coarse_labels)
    lf = match_labels(dm.names, fine_labels)
    ari = cluster_matrix(dm.matrix, dm.names, "average", k=len(set(lc)), labels=lc).scores["ari"]
    return ari, nn1_accuracy(dm.matrix, lf), seconds


def others_ari(names, matrix, labels) -> float:
    from mocapgeo.io.labels import match_labels
    from mocapgeo.library.cluster import cluster_matrix

    lab = match_labels(names, labels)
    return cluster_matrix(matrix, names, "average", k=len(set(lab)), labels=lab).scores["ari"]


def issue_table(smooth_values) -> list[str]:
    """The table of docs/metric.md: one walk against copies of itself and another walk."""
    from mocapgeo.body import retime
    from mocapgeo.io import load

    for a, b in TABLE_TAKES:
        pa = sorted(OTHERS.glob(f"*/{a}.amc"))
        pb = sorted(OTHERS.glob(f"*/{b}.amc"))
        if pa and pb:
            break
    take, other = load(str(pa[0])), load(str(pb[0]))
    smoothed = retime.blur(take, 4.0)
    rows = [(("itself replayed at another pace, gamma(t) = t + 0.06 sin(2 pi t) / (2 pi) "
              "(pace within +-6 %)"), take, retime.replay(take, retime.pace_warp(0.06))),
            ("the same, pace within +-12 %", take, retime.replay(take, retime.pace_warp(0.12))),
            ("itself at 30 fps", take, retime.decimate(take, 4)),
            ("itself smoothed by a Gaussian of 4 frames (33 ms)", take, smoothed),
            (f"another walk of the same person ({b})", take, other),
            ("the smoothed take against itself replayed at another pace (+-6 %)", smoothed,
             retime.replay(smoothed, retime.pace_warp(0.06)))]
    grids = (100, 200)
    head = f"| pair ({a}, {take.n_frames} frames, against ...) | " + " | ".join(
        f"smooth {s:g}, M = {m}" for s in smooth_values for m in grids) + " |"
    lines = [head, "|" + "---|" * (head.count("|") - 1)]
    for label, x, y in rows:
        cells = []
        for s in smooth_values:
            for m in grids:
                c, opts = curves([x, y], s, m)
                cells.append(f"{pair_distances(c, opts, [(0, 1)])[0]:.4f}")
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    return lines


def main(argv=None) -> int:
    args = parse_args(sys.argv[1:] if argv is None else argv)
    from mocapgeo.io import load, read_text
    from mocapgeo.io.labels import read_labels
    from mocapgeo.library.motion_curves import DEFAULT_SMOOTH

    if not (SUBJECT16.is_dir() and OTHERS.is_dir()):
        print(f"metric.py: {SUBJECT16} or {OTHERS} is missing (set MOCAPGEO_SHARED)",
              file=sys.stderr)
        return 1
    smooth_values = [float(s) for s in args.smooth.split(",") if s.strip()]
    paths = sorted(OTHERS.glob("*/*.amc"), key=lambda p: p.stem)
    names = [p.stem for p in paths]
    motions = [load(str(p)) for p in paths]
    coarse = read_labels(read_text(str(LABELS / "subject16.tsv")))
    fine = read_labels(read_text(str(LABELS / "subject16_fine.tsv")))
    others_labels = read_labels(read_text(str(OTHERS / "LABELS.tsv")))
    print(f"{len(motions)} other-subjects takes; subject 16; {os.cpu_count()} cores, load "
          f"average {os.getloadavg()[0]:.1f}", file=sys.stderr)

    head = ("| smooth (periods) | " + " | ".join(f"{c[0]}: copy / nearest" for c in COPIES)
            + " | nearest at M = 100 vs 400 | subject 16 ARI | subject 16 fine 1-NN"
            f" | other subjects ARI | 58 x 58 matrix, -j {args.jobs} | vs smooth 0 |")
    lines = [head, "|" + "---|" * (head.count("|") - 1)]
    base_seconds = None
    for s in [0.0] + [v for v in smooth_values if v != 0.0]:
        t0 = time.perf_counter()
        matrix = others_matrix(motions, s, COARSE)
        ratios = copy_ratios(motions, matrix, s, COARSE)
        conv = convergence(motions, matrix, s)
        ari16, nn16, seconds = subject16(s, args.jobs, coarse, fine)
        base_seconds = seconds if base_seconds is None else base_seconds
        cells = [f"{r.min():.3f}-{r.max():.3f}" for r in ratios.values()]
        line = (f"| {s:g}{' (default)' if s == DEFAULT_SMOOTH else ''} | " + " | ".join(cells)
                + f" | {100 * conv:.1f} % | {ari16:.3f} | {nn16:.3f} | "
                f"{others_ari(names, matrix, others_labels):.3f} | {seconds:.1f} s | "
                f"{seconds / base_seconds:.2f} |")
        lines.append(line)
        print(line, flush=True)
        print(f"  ({time.perf_counter() - t0:.0f} s)", file=sys.stderr)
    shown = [0.0, DEFAULT_SMOOTH]
    table = issue_table(shown)
    print("\n".join(table))
    intro = ("Motion-space distance (`shape`, M = 100 unless said, other options at their "
             "defaults) with the curves low-passed by a Gaussian of `smooth` times the motion's "
             "RMS period (0 = the raw frames). Copies of each of the "
             f"{len(motions)} takes of `cmu/other-subjects` ({', '.join(names)}): the copy's "
             "distance over the take's distance to its nearest other take, the range over the "
             f"takes (bar {RATIO_BAR:g}). Convergence: largest relative change of the "
             f"nearest-other distances from M = {COARSE} to {FINE} (bar "
             f"{100 * CONVERGENCE_BAR:.0f} %). Subject 16: ARI at 3 clusters (average "
             "linkage), fine 1-NN on data/labels/subject16_fine.tsv. Time: subject 16's "
             "matrix, no cache, this run.")
    walk = ("One walk against copies of itself and another walk (`shape`, smooth 0 and the "
            f"default {DEFAULT_SMOOTH:g}):")
    machine = (f"Machine: {os.cpu_count()} cores shared with other work (load average "
               f"{os.getloadavg()[0]:.1f} at the end).")
    text = ["# The curve low-pass on real takes (`bench/metric.py`)", "", intro, "", *lines,
            "", walk, "", *table, "", machine, ""]
    if args.results:
        from mocapgeo.io.atomic import write_text

        RESULTS.parent.mkdir(parents=True, exist_ok=True)
        write_text(str(RESULTS), "\n".join(text))
        print(f"wrote {RESULTS}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
