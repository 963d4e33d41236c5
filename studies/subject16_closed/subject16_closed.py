"""Experiment: why the unaligned `closed` metric is at chance on subject 16 (issue 6), with evidence.

    python studies/subject16_closed/subject16_closed.py [-M 100] [-j N] [--cache DIR] [--shape]
        [--out FILE]

The paper (Sec. 4.3) compares whole takes on the closed curves C^c after projection, without
reparametrization, and calls it only slightly worse than motion space.  Here it is at chance.
For several curve choices this prints, for the unit SRVs projected onto C^c:

* the mean inner product <q_a, q_b> of two takes of the same coarse class and of two classes
  (a class signal needs the first clearly above the second);
* the mean inner product of a take with itself shifted in time by 1/16, 1/8 and 1/4 of its
  length (how fast a phase offset, which two independent takes always have, kills it);
* what the projection onto C^c changes in each group of columns (share of the group's SRV
  energy |Pq - q|^2 / |q|^2): monotone channels (the root's travel) are bent back to their
  start;
* the closed matrix's scores: coarse ARI for the four linkages at 3 clusters, purity and
  1-NN (average), fine 1-NN (with ``--shape`` the same for motion space).

Curve choices: the default curves (joint rotations + heading x5, route term x0.25 beside them);
joint rotations alone; and the paper's likely curves, every channel of the AMC (root rotation,
joint rotations and the root's translation) with the translation in file units or in skeleton
heights x5.  A cold run takes several minutes (each closed matrix ~45 s on 2 quiet cores).
"""

from __future__ import annotations

import argparse
import hashlib
import os
import sys
from pathlib import Path

from mocapgeo.threads import single_blas_thread

single_blas_thread()              # one BLAS thread, as the command line runs (before numpy)

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "bench"))   # for _paths
from _paths import LABELS, ROOT, SUBJECT16, append_lines

#: time shifts (fractions of the take) at which a take is compared with itself
SHIFTS = (1 / 16, 1 / 8, 1 / 4)
#: weight of the root translation in skeleton heights, for the scaled variant
TRANSLATION_WEIGHT = 5.0


def translation_set(paths, samples: int, scale: str):
    """CurveSet of every AMC channel: root and joint rotations (radians), then the root's
    translation minus its first frame, in file units (``scale='file'``) or in skeleton heights
    times TRANSLATION_WEIGHT; returns (CurveSet, column groups {name: slice})."""
    from mocapgeo.body.kinematics import skeleton_height
    from mocapgeo.io import load, load_skeleton
    from mocapgeo.library import dataset, motion_curves
    from mocapgeo.manifold.curves import resample

    sk = load_skeleton(str(SUBJECT16 / "16.asf"))
    height = skeleton_height(sk)
    rot_cols = sk.columns("root_rotation", "joint_rotation")
    tr_cols = sk.columns("root_translation")
    curves = []
    for p in paths:
        m = load(p, asf=sk)
        tr = np.asarray(m.frames[:, tr_cols]) - np.asarray(m.frames[0, tr_cols])
        if scale != "file":
            tr = TRANSLATION_WEIGHT * tr / height
        curves.append(resample(np.column_stack([m.angles(rot_cols), tr]), samples))
    curves = np.stack(curves)
    keys = tuple(hashlib.sha256(c.tobytes()).hexdigest() for c in curves)
    names = tuple(Path(p).stem for p in paths)
    opts = motion_curves.CurveOptions(samples, "rotations", heading_weight=0.0, route_weight=0.0)
    n_rot = len(rot_cols)
    groups = {"rotations": slice(0, n_rot), "translation": slice(n_rot, n_rot + len(tr_cols))}
    return dataset.CurveSet(names, tuple(paths), keys, keys, curves, opts), groups


def projected(curves):
    """(N, M, n) unit SRVs projected onto C^c, and (N, M, n) the unit SRVs before."""
    from mocapgeo.manifold import closed as closed_curves
    from mocapgeo.manifold import curves as mc

    before = np.stack([mc.unit_and_length(mc.srv(c))[0] for c in curves])
    return np.stack([closed_curves.project(q) for q in before]), before


def inner(a, b) -> float:
    return float(np.sum(a * b) / a.shape[0])


def cosine_stats(q, coarse):
    """(mean <q_a, q_b> within a class, between classes, {shift: mean <q, q shifted>})."""
    n = len(q)
    within, between = [], []
    for i in range(n):
        for j in range(i + 1, n):
            (within if coarse[i] == coarse[j] else between).append(inner(q[i], q[j]))
    m = q.shape[1]
    shifted = {s: float(np.mean([inner(x, np.roll(x, round(s * m), axis=0)) for x in q]))
               for s in SHIFTS}
    return float(np.mean(within)), float(np.mean(between)), shifted


def removed(q, before, groups) -> dict[str, float]:
    """{group: |Pq - q|^2 over |q|^2 in its columns (mean over takes): what the projection
    changes."""
    out = {}
    for g, sl in groups.items():
        d = np.sum((q[:, :, sl] - before[:, :, sl]) ** 2, axis=(1, 2))
        e = np.sum(before[:, :, sl] ** 2, axis=(1, 2))
        out[g] = float(np.mean(d / e))
    return out


def scores(dm, coarse, fine):
    from mocapgeo.cli.cluster import DEFAULT_METHOD
    from mocapgeo.library.cluster import METHODS, cluster_matrix
    from mocapgeo.library.evaluate import nn1_accuracy

    sc = {m: cluster_matrix(dm.matrix, dm.names, m, k=3, labels=coarse).scores for m in METHODS}
    return (" / ".join(f"{sc[m]['ari']:.3f}" for m in METHODS),
            sc[DEFAULT_METHOD]["purity"], sc[DEFAULT_METHOD]["nn1"], nn1_accuracy(dm.matrix, fine))


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("-M", "--samples", type=int, default=100)
    p.add_argument("-j", "--jobs", type=int, default=os.cpu_count() or 1)
    p.add_argument("--cache", default=str(ROOT / "build" / "paper" / "pairs"))
    p.add_argument("--shape", action="store_true", help="also score motion space (shape)")
    p.add_argument("--out", default=None, help="append the markdown to this file")
    args = p.parse_args(argv)
    from mocapgeo.io import read_text
    from mocapgeo.io.labels import match_labels, read_labels
    from mocapgeo.library import dataset, motion_curves
    from mocapgeo.library import distance as dist

    paths = sorted(str(x) for x in SUBJECT16.glob("*.amc"))
    names = [Path(x).stem for x in paths]
    coarse = match_labels(names, read_labels(read_text(str(LABELS / "subject16.tsv"))))
    fine = match_labels(names, read_labels(read_text(str(LABELS / "subject16_fine.tsv"))))
    variants = []
    for label, kw in (("joints + heading 5, route 0.25 (default)", {}),
                      ("joints", {"heading_weight": 0.0, "route_weight": 0.0})):
        opts = dist.options("closed", args.samples, **kw)
        cs = dataset.load_set(paths, opts.curve)
        main_cols = cs.curves.shape[2] - (motion_curves.ROUTE_DIMS if opts.curve.route_weight else 0)
        variants.append((label, cs, opts, {"angles": slice(0, main_cols)}))
    for scale, label in (("file", "all AMC channels, translation in file units"),
                         ("height", f"all AMC channels, translation x{TRANSLATION_WEIGHT:g}/height")):
        cs, groups = translation_set(paths, args.samples, scale)
        variants.append((label, cs, dist.DistanceOptions("closed", cs.options), groups))
    head = ("| curves | <q_a,q_b> same class / other | self, shifted 1/16 / 1/8 / 1/4 | "
            "projection changes | closed ARI avg / compl / single / ward | purity | 1-NN | "
            "fine 1-NN |")
    lines = [head, "|---|---|---|---|---|---|---|---|"]
    print("\n".join(lines), flush=True)
    shape_lines = []
    for label, cs, opts, groups in variants:
        curves = cs.curves
        if opts.curve.route_weight:
            curves = curves[:, :, :-motion_curves.ROUTE_DIMS]
        q, before = projected(curves)
        w, b, shifted = cosine_stats(q, coarse)
        gone = removed(q, before, groups)
        dm = dist.distance_matrix(cs, opts, jobs=args.jobs, cache=args.cache)
        ari, pur, nn, fnn = scores(dm, coarse, fine)
        line = (f"| {label} | {w:.3f} / {b:.3f} | "
                + " / ".join(f"{shifted[s]:.3f}" for s in SHIFTS) + " | "
                + ", ".join(f"{g} {v:.1%}" for g, v in gone.items())
                + f" | {ari} | {pur:.3f} | {nn:.3f} | {fnn:.3f} |")
        lines.append(line)
        print(line, flush=True)
        if args.shape:
            sopts = dist.DistanceOptions("shape", opts.curve)
            sdm = dist.distance_matrix(cs, sopts, jobs=args.jobs, cache=args.cache)
            ari, pur, nn, fnn = scores(sdm, coarse, fine)
            shape_lines.append(f"| {label} (shape) | {ari} | {pur:.3f} | {nn:.3f} | {fnn:.3f} |")
            print(shape_lines[-1], flush=True)
    if args.out:
        append_lines(args.out, lines + [""] + shape_lines)
    return 0


if __name__ == "__main__":
    sys.exit(main())
