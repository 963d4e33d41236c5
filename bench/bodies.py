"""Benchmark: bodies, not columns of numbers (roles, the rig-free feature, rotation handling).

    python bench/bodies.py [--results] [--quick] [-j N]

Measures, on the shared data:

1. roles: how many of the 18 roles are found on every BVH file and CMU skeleton;
2. the rig-free feature, two candidates (shape metric, default weights):
   (a) 'bones': world bone directions in the body's heading frame (mocapgeo.body.directions);
   (b) 'rest': each segment's rotation relative to a common rest pose (a T pose: torso up,
       legs down, arms out), i.e. W_a(t) W_a(rest)^-1 S with S the smallest rotation turning
       the common rest direction onto the rig's, in the heading frame, as rotation vectors;
   on MotionBuilder's 16_15.bvh against the 58 subject-16 AMC takes (rank of its own take,
   and the nearest other take's distance over its own take's), and the subject-16 scores
   (3 coarse labels at 3 clusters, average linkage; leave-one-out 1-NN on the fine labels)
   of 'bones' against the default 'rotvec' (pairs from bench/subject16.py's cache);
3. the other subjects' walks and runs (cmu/other-subjects): ARI and 1-NN, rotvec vs bones;
   subject-16 takes retargeted onto three other rigs (Mixamo, pymo, MotionBuilder) and kept at
   every 4th frame (30 fps), each queried against the 58 AMC takes: is its nearest take the
   one it came from, and of its class;
4. rotations: loopify on every loopable shared BVH and on re-expressed copies (random frames
   written as the other Euler triple, channels +-360): the loops' world gap (body heights), the
   pose change of the loop against the input window (body heights, in place), and the world
   seam acceleration over its median inside, also on subject-16 walks and runs.

``--results`` writes docs/results/bodies.md.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

from mocapgeo.threads import single_blas_thread

single_blas_thread()              # one BLAS thread, as the command line runs (before numpy)

import numpy as np
from _paths import LABELS, ROOT, SHARED, SUBJECT16

sys.path.insert(0, str(ROOT))

RESULTS = ROOT / "docs" / "results" / "bodies.md"
MB = SHARED / "bvh" / "cmu-imusim-motionbuilder" / "16_15.bvh"
OTHERS = SHARED / "cmu" / "other-subjects"
#: subject-16 takes whose loops are measured (walks and runs)
LOOP_TAKES = ("16_15", "16_16", "16_21", "16_31", "16_35", "16_36", "16_45", "16_55")
#: the common rest directions of candidate (b), by segment (y up, the body facing +z, left +x)
REST_DIRECTIONS = {
    ("pelvis", "spine"): (0, 1, 0), ("spine", "head"): (0, 1, 0),
    ("right_hip", "left_hip"): (1, 0, 0), ("right_shoulder", "left_shoulder"): (1, 0, 0),
    ("left_hip", "left_knee"): (0, -1, 0), ("left_knee", "left_ankle"): (0, -1, 0),
    ("right_hip", "right_knee"): (0, -1, 0), ("right_knee", "right_ankle"): (0, -1, 0),
    ("left_shoulder", "left_elbow"): (1, 0, 0), ("left_elbow", "left_wrist"): (1, 0, 0),
    ("right_shoulder", "right_elbow"): (-1, 0, 0), ("right_elbow", "right_wrist"): (-1, 0, 0),
}


def parse_args(argv):
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--results", action="store_true", help=f"write {RESULTS}")
    p.add_argument("--quick", action="store_true", help="skip the subject-16 matrices")
    p.add_argument("-j", "--jobs", type=int, default=os.cpu_count() or 1)
    p.add_argument("--cache", default=str(ROOT / "build" / "paper" / "pairs"))
    return p.parse_args(argv)


def roles_table() -> list[str]:
    from mocapgeo.body.roles import ROLES, find_roles
    from mocapgeo.io import load, load_skeleton

    lines = ["| file | roles found | missing |", "|---|---|---|"]
    files = sorted((SHARED / "bvh").rglob("*.bvh")) + sorted((SHARED / "cmu").rglob("*.asf"))
    for f in files:
        if "crlf" in str(f):
            continue
        sk = load_skeleton(str(f)) if f.suffix == ".asf" else load(str(f)).skeleton
        r = find_roles(sk)
        lines.append(f"| {f.relative_to(SHARED)} | {len(r.joints)} / {len(ROLES)} | "
                     f"{', '.join(r.missing(ROLES)) or '-'} |")
    return lines


def rest_feature(motion, options):
    """Candidate (b): (M+1, n) curve of rest-relative segment rotations + heading + route."""
    from scipy.spatial.transform import Rotation

    from mocapgeo.body.directions import SEGMENTS, body_heading
    from mocapgeo.body.features import rotation_vectors
    from mocapgeo.body.kinematics import UP, world_transforms
    from mocapgeo.body.model import Motion
    from mocapgeo.body.roles import find_roles
    from mocapgeo.library.motion_curves import ground_path
    from mocapgeo.manifold.curves import resample

    roles = find_roles(motion.skeleton).require()
    j = roles.joints
    rots, pos = world_transforms(motion)
    rest_m = Motion(motion.skeleton, np.zeros((1, motion.skeleton.n_channels)), 1.0)
    rest_rots, rest_pos = world_transforms(rest_m)
    heading = body_heading(pos, roles)
    axis = np.zeros(3)
    axis[UP] = 1.0
    turn = Rotation.from_rotvec(-heading[:, None] * axis[None, :])
    cols = []
    for a, b in SEGMENTS:
        d = rest_pos[0, j[b]] - rest_pos[0, j[a]]
        d = d / np.linalg.norm(d)
        u = np.asarray(REST_DIRECTIONS[a, b], dtype=float)
        s, _ = Rotation.align_vectors(d[None, :], u[None, :])
        rel = rots[j[a]] * rest_rots[j[a]][0].inv() * s
        cols.append(rotation_vectors(turn * rel))
    cols.append(options.heading_weight * heading[:, None])
    cols.append(ground_path(motion, pos[:, j["pelvis"]], heading[0]))
    return resample(np.column_stack(cols), options.samples)


def curve_pairs(curves, pairs, opts, jobs) -> np.ndarray:
    """(P,) distances of the pairs (P, 2) of curves (N, M+1, n) made with ``opts.curve``,
    whatever features made them (an anonymous CurveSet)."""
    from mocapgeo.library import dataset
    from mocapgeo.library import distance as dist

    keys = tuple(f"{i}" for i in range(len(curves)))
    cs = dataset.CurveSet(keys, keys, ("",) * len(curves), keys, np.asarray(curves),
                          opts.curve)
    return np.asarray(dist.compute_pairs(cs, pairs, opts, jobs=jobs))


def query_rank(curve_fn, db_paths, probe, opts, jobs):
    """(rank of the probe's own take, own distance, nearest other distance, seconds)."""
    from mocapgeo.io import load

    t0 = time.perf_counter()
    paths = [str(probe)] + list(db_paths)
    curves = np.stack([curve_fn(load(p), opts.curve) for p in paths])
    d = curve_pairs(curves, [(0, k) for k in range(1, len(paths))], opts, jobs)
    names = [Path(p).stem for p in db_paths]
    order = np.argsort(d)
    rank = [names[i] for i in order].index("16_15") + 1
    own = float(d[names.index("16_15")])
    other = float(min(v for n, v in zip(names, d) if n != "16_15"))
    return rank, own, other, time.perf_counter() - t0


def cross_rig(jobs) -> list[str]:
    from mocapgeo.library import distance as dist
    from mocapgeo.library import motion_curves

    db = sorted(str(p) for p in SUBJECT16.glob("*.amc"))
    opts = dist.options("shape", features="bones")
    lines = ["| feature | rank of 16_15 | d(own take) | d(nearest other) | other / own |",
             "|---|---|---|---|---|"]
    for name, fn in (("(a) bones", motion_curves.motion_curve), ("(b) rest", rest_feature)):
        rank, own, other, sec = query_rank(fn, db, MB, opts, jobs)
        lines.append(f"| {name} | {rank} | {own:.3f} | {other:.3f} | {other / own:.2f} |")
        print(f"  cross-rig {name}: rank {rank}, {sec:.0f} s", file=sys.stderr)
    return lines


#: rigs the retarget queries play subject-16 takes on
RETARGET_RIGS = {"Mixamo": "mixamo/Joe_Walk-In-Circle.bvh",
                 "pymo": "pymo/AV_8Walk_Meredith_HVHA_Rep1.bvh",
                 "MotionBuilder": "cmu-imusim-motionbuilder/16_15.bvh"}
#: subject-16 takes retargeted (walks, runs, turns, stops)
RETARGET_TAKES = ("16_01", "16_08", "16_11", "16_15", "16_16", "16_21", "16_31", "16_35",
                  "16_36", "16_45", "16_46", "16_55", "16_57", "16_58")
#: every this many frames are kept (120 fps -> 30 fps)
RETARGET_STEP = 4


def retarget_queries(jobs) -> list[str]:
    from mocapgeo.body.retarget import retarget
    from mocapgeo.body.retime import decimate
    from mocapgeo.io import load, read_text
    from mocapgeo.io.labels import read_labels
    from mocapgeo.library import distance as dist
    from mocapgeo.library import motion_curves

    coarse = read_labels(read_text(str(LABELS / "subject16.tsv")))
    opts = dist.options("shape", features="bones")
    db = sorted(str(p) for p in SUBJECT16.glob("*.amc"))
    names = [Path(p).stem for p in db]
    takes = {Path(p).stem: load(p) for p in db}
    db_curves = [motion_curves.motion_curve(takes[nm], opts.curve) for nm in names]
    lines = [("| rig (30 fps) | own take nearest | nearest of its class | d(own take) | "
              "d(nearest other) |"), "|---|---|---|---|---|"]
    n = len(db)
    for rig, rel in RETARGET_RIGS.items():
        skeleton = load(str(SHARED / "bvh" / rel)).skeleton
        probes = [decimate(retarget(takes[t], skeleton), RETARGET_STEP) for t in RETARGET_TAKES]
        curves = np.stack(db_curves + [motion_curves.motion_curve(m, opts.curve) for m in probes])
        pairs = [(n + k, i) for k in range(len(probes)) for i in range(n)]
        d = curve_pairs(curves, pairs, opts, jobs).reshape(len(probes), n)
        own_ok = class_ok = 0
        own_d, other_d = [], []
        for k, take in enumerate(RETARGET_TAKES):
            best = names[int(np.argmin(d[k]))]
            own_ok += best == take
            class_ok += coarse.get(best) == coarse.get(take)
            own_d.append(d[k, names.index(take)])
            other_d.append(min(v for nm, v in zip(names, d[k]) if nm != take))
        lines.append(f"| {rig} | {own_ok} / {len(probes)} | {class_ok} / {len(probes)} | "
                     f"{min(own_d):.3f}-{max(own_d):.3f} | {min(other_d):.3f}-{max(other_d):.3f} |")
        print(f"  retargets onto {rig}: {own_ok} / {len(probes)}", file=sys.stderr)
    return lines


def scores(paths, labels_tsv, features, jobs, cache, fine_tsv=None):
    from mocapgeo.io import read_text
    from mocapgeo.io.labels import match_labels, read_labels
    from mocapgeo.library import distance as dist
    from mocapgeo.library.cluster import cluster_matrix
    from mocapgeo.library.evaluate import nn1_accuracy

    dm = dist.distance_matrix(paths, dist.options("shape", features=features), jobs=jobs,
                              cache=cache)
    coarse = match_labels(dm.names, read_labels(read_text(str(labels_tsv))))
    c = cluster_matrix(dm.matrix, dm.names, "average", k=len(set(coarse)), labels=coarse)
    out = {"ari": c.scores["ari"], "nn1": c.scores["nn1"]}
    if fine_tsv is not None:
        fine = match_labels(dm.names, read_labels(read_text(str(fine_tsv))))
        out["fine_nn1"] = nn1_accuracy(dm.matrix, fine)
    return out


def library_scores(jobs, cache) -> list[str]:
    s16 = sorted(str(p) for p in SUBJECT16.glob("*.amc"))
    others = sorted(str(p) for p in OTHERS.glob("*/*.amc"))
    lines = ["| set | features | ARI (average, 3 / 2 clusters) | 1-NN | fine 1-NN |",
             "|---|---|---|---|---|"]
    for features in ("rotvec", "bones"):
        t0 = time.perf_counter()
        s = scores(s16, LABELS / "subject16.tsv", features, jobs, cache,
                   LABELS / "subject16_fine.tsv")
        lines.append(f"| subject 16 (58) | {features} | {s['ari']:.3f} | {s['nn1']:.3f} | "
                     f"{s['fine_nn1']:.3f} |")
        o = scores(others, OTHERS / "LABELS.tsv", features, jobs, cache)
        lines.append(f"| other subjects (11) | {features} | {o['ari']:.3f} | {o['nn1']:.3f} | - |")
        print(f"  scores {features}: {time.perf_counter() - t0:.0f} s", file=sys.stderr)
    return lines


def loop_rows(motion, name, rng) -> list[str]:
    from mocapgeo.body.kinematics import skeleton_height, world_positions
    from mocapgeo.body.rotations import reexpress
    from mocapgeo.errors import MocapError
    from mocapgeo.loop.loopify import loopify

    sk = motion.skeleton
    flips = rng.random((motion.n_frames, len(sk.joints))) < 0.5
    turns = rng.integers(-1, 2, (motion.n_frames, sk.n_channels))
    try:
        a = loopify(motion)
        b = loopify(reexpress(motion, flips, turns))
    except MocapError as e:
        return [f"| {name} | refused: {e.message} | | | | | | |"]
    gap = np.max(np.abs(world_positions(a.motion) - world_positions(b.motion)))
    gap /= skeleton_height(sk)
    r = a.report.to_dict()
    return [(f"| {name} | {gap:.1e} | {r['change']['pose_max_heights']:.3f} | "
             f"{r['before']['world_gap_max_heights'] / 2:.3f} | "
             f"{r['before']['world_accel_ratio']:.2f} | {r['after']['world_accel_ratio']:.2f} | "
             f"{root_seam(motion, a):.2f} | {r['after']['velocity_gap_deg_s']:.0f} |")]


def root_seam(motion, result) -> float:
    """The root's world acceleration (in place) where the loop wraps, over the larger of its
    median inside the loop and the capture's own at the window's last frame
    (:func:`mocapgeo.loop.seam.capture_accel_ratio`)."""
    from mocapgeo.body.kinematics import world_positions
    from mocapgeo.body.rotations import continuous_euler
    from mocapgeo.loop.loopify import in_place_motions
    from mocapgeo.loop.seam import capture_accel_ratio

    before, after = in_place_motions(continuous_euler(motion), result)
    return capture_accel_ratio(world_positions(after)[:-1, 0], world_positions(before)[:, 0])


def rotations() -> list[str]:
    from mocapgeo.io import load

    rng = np.random.default_rng(0)
    lines = [("| take | loop of re-expressed input vs loop (heights) | pose change (heights) | "
              "half the window's world gap (heights) | seam accel / median, before | after | "
              "root seam accel / max(median, capture's) | velocity gap after (deg/s) |"),
             "|---|---|---|---|---|---|---|---|"]
    files = [p for p in sorted((SHARED / "bvh").rglob("*.bvh")) if "crlf" not in str(p)]
    for f in files:
        lines += loop_rows(load(str(f)), str(f.relative_to(SHARED)), rng)
    for t in LOOP_TAKES:
        lines += loop_rows(load(str(SUBJECT16 / f"{t}.amc")), t, rng)
    return lines


def main(argv=None) -> int:
    args = parse_args(sys.argv[1:] if argv is None else argv)
    if not SUBJECT16.is_dir():
        print(f"bodies.py: {SUBJECT16} is missing (set MOCAPGEO_SHARED)", file=sys.stderr)
        return 1
    t0 = time.perf_counter()
    out = ["# Bodies: roles, the rig-free feature, rotations", "",
           "Written by `python bench/bodies.py --results` (see docs/bodies.md).", "",
           "## Roles found", ""] + roles_table()
    out += ["", "## Cross-rig query: MotionBuilder 16_15.bvh against the 58 subject-16 AMC takes",
            "", "Shape metric, default weights; rank 1 = its own take is the nearest.", ""]
    out += cross_rig(args.jobs)
    out += ["", "## Retargets at 30 fps against the 58 subject-16 AMC takes", "",
            (f"{len(RETARGET_TAKES)} subject-16 takes ({', '.join(RETARGET_TAKES)}) retargeted "
             f"by roles onto each rig and kept at every {RETARGET_STEP}th frame; shape metric, "
             "bones features; class = the coarse label of data/labels."), ""]
    out += retarget_queries(args.jobs)
    if not args.quick:
        out += ["", "## Library scores: default rotvec against bones", "",
                ("Shape metric; subject 16: 3 coarse labels, average linkage cut at 3; other "
                 "subjects: walk / run cut at 2; 1-NN leave-one-out."), ""]
        out += library_scores(args.jobs, args.cache)
    out += ["", "## Rotations: loopify on re-expressed files and the world-space seam", "",
            ("Re-expressed: half the (frame, joint) triples written as the other Euler triple, "
             "channels +-360 at random. Pose change: the loop against the input window, joint "
             "positions in place (body heights); a closed loop can come no nearer its window "
             "than half the window's own world gap. Seam accel: the joints' world acceleration "
             "where the loop wraps over its median inside; root seam accel: the root's there "
             "over the larger of its median and the capture's own at the window's last frame "
             "(1 = as smooth as the loop inside or the capture there)."), ""]
    out += rotations()
    out += ["", f"Total {time.perf_counter() - t0:.0f} s on this machine.", ""]
    text = "\n".join(out)
    print(text)
    if args.results:
        from mocapgeo.io.atomic import write_text

        RESULTS.parent.mkdir(parents=True, exist_ok=True)
        write_text(str(RESULTS), text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
