"""Experiment (issue 6): do walks and runs of subjects never seen cluster?  A proxy from subject 16.

    python studies/cross_subject/cross_subject.py [--subjects 3] [--takes 12] [-M 100]
        [--metrics l2,open,closed,shape] [--features euler,rotvec] [--plain]
        [--rest-turn DEG] [--crop F] [--warp A] [-j 1] [--work DIR] [--out FILE]
    python studies/cross_subject/cross_subject.py --subject16 [--metrics ...]

We hold no other subject's data, so each "other subject" is made from subject 16: what differs
between CMU subjects' files is changed, the world motion is kept (:func:`synthetic_variant`,
:func:`reexpress`).

* skeleton: every bone's ASF ``length`` scaled by its own factor in ``LENGTH_RANGE``; every
  3-dof bone's ``axis`` C turned in its own frame by a random rotation of ``AXIS_TURN_DEG``
  degrees (a calibration: the same pose gets other Euler angles); unless ``--plain``, every
  3-dof bone's rest direction (bind pose) also turned, with its subtree, by up to
  ``REST_TURN_DEG``.  1-2-dof bones keep their channels (their axes follow the parent's rest
  turn), since their channels could not express a rotation about another axis;
* motion: each 3-dof joint's new Euler angles come from L' = A_parent L A_j^-1 (A: the rest
  turns; L = C E C^-1 the old local rotation) as C'^-1 L' C' decomposed in the bone's own
  order (:func:`mocapgeo.body.features.joint_channels`, nearest to the old angles); the
  whole take is turned about the vertical by a random angle and moved on the floor; unless
  ``--plain``, the clip is cut at both ends (up to ``CROP``), played with a smooth tempo change
  (``WARP``), and every second subject is resampled to 60 fps;
* check (printed per subject): by forward kinematics every joint's world rotation W'_j A_j
  equals the old one turned about the vertical, and on the old bone lengths every world
  position too (errors ~1e-14); the largest channel step before and after (no new jumps).

The files are written with our ASF/AMC writers (``subjA.asf``, ``subjA_15.amc``, ...) beside
links to subject 16's walks and runs, and measured with the real command line
(feature set 'euler', today's default): ``mocapgeo distance FILES -o m.csv`` and ``mocapgeo
cluster m.csv -k 2 --labels walk_run.tsv``.  Feature set 'rotvec' builds the curves of the
same files from :func:`mocapgeo.body.features.joint_rotation_vectors` (+ the default
heading column) and runs the same library calls (``ops.distance.distance_matrix`` on a
CurveSet, ``ops.cluster.cluster_matrix``).  Printed per (features, metric), average linkage:
ARI / purity / 1-NN on walk vs run; "subject 1-NN", how often a synthetic take's nearest other
motion is of its own subject (near 1 when a metric splits by subject); and each copy's
distance to its original over the original's distance to its nearest other take of subject
16 (median and max; below 1 the copy is nearer than any other take).
``--subject16``: all 58 takes, Euler default against rotation vectors, every linkage.
"""

from __future__ import annotations

import argparse
import copy
import hashlib
import json
import subprocess
import sys
import tempfile
import time
import warnings
from dataclasses import dataclass, replace
from pathlib import Path

from mocapgeo.threads import single_blas_thread

single_blas_thread()              # one BLAS thread, as the command line runs (before numpy)

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "bench"))   # for _paths
from _paths import LABELS as LABEL_DIR
from _paths import ROOT, SUBJECT16, append_lines

LABELS = LABEL_DIR / "subject16.tsv"
MOCAPGEO = ROOT / ".venv" / "bin" / "mocapgeo"
#: per-bone length factors of a synthetic subject
LENGTH_RANGE = (0.85, 1.15)
#: angle (degrees) of the random turn of each 3-dof bone's axis
AXIS_TURN_DEG = (10.0, 30.0)
#: largest turn (degrees) of a 3-dof bone's rest direction (bind pose), with its subtree
REST_TURN_DEG = 5.0
#: largest share of a take's frames cut at each end (the clip starts at another phase)
CROP = 0.1
#: largest amplitude of the smooth tempo change (1 = the tempo may stop)
WARP = 0.3
#: the take's displacement on the floor (ASF length units, each of x and z)
FLOOR_SHIFT = 100.0
#: the labels compared (the issue's check is walks and runs)
CLASSES = ("walk", "run")
SUBJECT_NAMES = "ABCDEFGH"
#: frames kept for a half-rate (60 fps) subject: every FRAME_STEP-th of the 120 fps take
FRAME_STEP = 2
#: the vertical axis (CMU files are y-up)
UP = np.array([0.0, 1.0, 0.0])


# -- a synthetic subject --------------------------------------------------------------------------

def random_turn(rng, low_deg: float, high_deg: float):
    """A Rotation about a uniformly random axis by an angle uniform in [low, high] degrees."""
    from scipy.spatial.transform import Rotation

    axis = rng.normal(size=3)
    axis /= np.linalg.norm(axis)
    return Rotation.from_rotvec(np.deg2rad(rng.uniform(low_deg, high_deg)) * axis)


@dataclass(frozen=True)
class Variant:
    """A synthetic subject's skeleton: its ASF ``meta`` and, per joint name, the world turn
    A_j of that bone's rest pose (bind pose), so that W'_j = W_j A_j^-1 keeps every bone's
    world direction and L'_j = A_parent L_j A_j^-1."""

    meta: dict
    rest: dict


def synthetic_variant(skeleton, rng, rest_turn_deg: float) -> Variant:
    """Another subject from an ASF ``skeleton``: every bone's length scaled (LENGTH_RANGE);
    every 3-dof bone's rest direction turned (with its subtree) by up to ``rest_turn_deg``
    degrees and its axis C turned by AXIS_TURN_DEG in its own frame; the other bones follow
    their parent's rest turn (their channels then keep their values)."""
    from scipy.spatial.transform import Rotation

    from mocapgeo.io.asf import rotation

    meta = copy.deepcopy(dict(skeleton.meta))
    unit = meta["asf_units"]["angle"]
    bones = {b["name"]: dict(b) for b in meta["bones"]}
    rest = {skeleton.joints[0].name: Rotation.identity()}
    for j in skeleton.joints[1:]:                       # parents come first
        b = bones[j.name]
        a = rest[skeleton.joints[j.parent].name]
        calibration = Rotation.identity()
        if len(b["dof"]) == 3:
            if rest_turn_deg > 0:
                a = random_turn(rng, rest_turn_deg / 2, rest_turn_deg) * a
            calibration = random_turn(rng, *AXIS_TURN_DEG)
        rest[j.name] = a
        c = Rotation.from_matrix(rotation(b["axis_order"], b["axis"], unit))
        b["length"] = float(b["length"] * rng.uniform(*LENGTH_RANGE))
        b["direction"] = tuple(float(x) for x in a.apply(np.asarray(b["direction"])))
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)  # gimbal lock: still the same C
            b["axis"] = tuple(float(x) for x in (a * c * calibration).as_euler(
                b["axis_order"].lower(), degrees=unit == "deg"))
    meta["bones"] = tuple(bones[b["name"]] for b in meta["bones"])
    return Variant(meta, rest)


def synthetic_skeleton(skeleton, meta, path: str):
    """``skeleton`` (with its column layout) carrying the offsets, axes, end sites of ``meta``."""
    from mocapgeo.io.asf import skeleton_from_meta

    ref = skeleton_from_meta(meta, path)
    joints = []
    for j in skeleton.joints:
        r = ref.joints[ref.index(j.name)]
        joints.append(replace(j, offset=r.offset, axis=r.axis, end_site=r.end_site))
    return replace(skeleton, joints=tuple(joints), meta=dict(ref.meta, **{
        k: v for k, v in skeleton.meta.items() if k.startswith("amc_")}))


def restyle(motion, rng, crop: float, warp: float):
    """The take cut by up to ``crop`` of its frames at each end and played with a smooth
    tempo change: frame k of the result is the original at s(u) = u + a sin(2 pi u) / (2 pi),
    u = k / (F - 1), |a| <= ``warp`` < 1 (monotone, ends kept); channels interpolated
    linearly (angles unwrapped)."""
    F = motion.n_frames
    k0, k1 = (int(k) for k in rng.integers(0, int(crop * F) + 1, size=2))
    n = F - k0 - k1
    u = np.linspace(0.0, 1.0, n)
    a = rng.uniform(-warp, warp)
    t = k0 + (u + a * np.sin(2 * np.pi * u) / (2 * np.pi)) * (n - 1)
    values = np.array(motion.frames)
    rot = motion.skeleton.rotation_columns()
    unwrapped = motion.angles(rot)
    values[:, rot] = np.rad2deg(unwrapped) if motion.skeleton.angle_unit == "deg" else unwrapped
    frames = np.column_stack([np.interp(t, np.arange(F), values[:, c])
                              for c in range(values.shape[1])])
    return motion.with_frames(frames)


def reexpress(motion, skeleton, rest: dict, turn, shift: np.ndarray, step: int = 1,
              scale: float = 1.0):
    """The same world motion on ``skeleton`` (its rest pose turned by ``rest``, its axes C'),
    its root path scaled by ``scale`` (the skeletons' height ratio), turned by ``turn`` (a
    Rotation about the vertical) and moved by ``shift`` (3,), keeping every ``step``-th
    frame: L'_j = A_parent L_j A_j^-1 = C'_j E'_j C'_j^-1 for 3-dof joints
    (E' nearest to the old angles), the channels of the others kept (there A_j = A_parent)."""
    from mocapgeo.body.features import joint_channels
    from mocapgeo.body.kinematics import local_rotations

    sk = motion.skeleton
    deg = sk.angle_unit == "deg"
    frames = np.array(motion.frames)
    for i, (old, new) in enumerate(zip(sk.joints, skeleton.joints)):
        rot = [c for c in old.channels if sk.channels[c].kind == "rotation"]
        if i == 0:
            pos = [c for c in old.channels if sk.channels[c].kind == "position"]
            axes = ["xyz".index(sk.channels[c].axis) for c in pos]
            t = np.broadcast_to(old.offset, (motion.n_frames, 3)).copy()
            t[:, axes] = motion.frames[:, pos]
            frames[:, pos] = (turn.apply(scale * t) + shift)[:, axes]
            a = joint_channels(turn * local_rotations(motion, 0), old.euler, new.axis)
        elif len(rot) == 3:
            local = (rest[sk.joints[old.parent].name] * local_rotations(motion, i)
                     * rest[old.name].inv())
            a = joint_channels(local, old.euler, new.axis, reference=motion.angles(rot))
        else:
            continue
        frames[:, rot] = np.rad2deg(a) if deg else a
    out = replace(motion, skeleton=skeleton, frames=frames)
    if step > 1:
        out = out.with_frames(out.frames[::step], frame_time=motion.frame_time * step)
    return out


def fk_errors(original, synthetic, rest: dict, turn, shift, step: int, scale: float) -> dict:
    """Forward-kinematics check of a re-expression: the largest angle (radians) between each
    joint's world rotation W'_j A_j in ``synthetic`` and the original's turned, turn W_j; the
    largest world position error of the same frames on the original's bone lengths (joints
    relative to the root; the root against turn(scale p) + shift); and the
    largest frame-to-frame step of any rotation channel before and after (radians)."""
    from mocapgeo.body.kinematics import world_positions, world_transforms

    r0, _ = world_transforms(original)
    r1, _ = world_transforms(synthetic)
    names = original.skeleton.names
    rot_err = max(float(np.max(((turn * a[::step]).inv() * b * rest[n]).magnitude()))
                  for a, b, n in zip(r0, r1, names))
    same_lengths = replace(synthetic, skeleton=replace(synthetic.skeleton, joints=tuple(
        replace(new, offset=rest[names[new.parent]].apply(np.array(old.offset)) if new.parent >= 0
                else new.offset,
                end_site=None if old.end_site is None else rest[old.name].apply(np.array(old.end_site)))
        for old, new in zip(original.skeleton.joints, synthetic.skeleton.joints))))
    w0, w1 = world_positions(original)[::step], world_positions(same_lengths)
    p0 = turn.apply((w0 - w0[:, :1]).reshape(-1, 3))
    p1 = (w1 - w1[:, :1]).reshape(-1, 3)
    root = np.abs(turn.apply(scale * w0[:, 0]) + shift - w1[:, 0]).max()

    def steps(m):
        return float(np.abs(np.diff(m.angles(), axis=0)).max()) if m.n_frames > 1 else 0.0

    return {"fk_rotation_err_rad": rot_err, "fk_position_err": float(max(np.max(np.abs(p0 - p1)), root)),
            "step_before_rad": steps(original), "step_after_rad": steps(synthetic)}


def make_subject(name: str, seed: int, takes: list[str], folder: Path, half_rate: bool,
                 rest_turn_deg: float, crop: float, warp: float) -> dict:
    """Write ``name``.asf and ``name``_NN.amc (copies of subject 16's ``takes``) into folder."""
    from scipy.spatial.transform import Rotation

    from mocapgeo.body.kinematics import skeleton_height
    from mocapgeo.io import load, load_skeleton
    from mocapgeo.io.amc import write_amc
    from mocapgeo.io.asf import write_asf
    from mocapgeo.io.atomic import write_text

    rng = np.random.default_rng(seed)
    base = load_skeleton(str(SUBJECT16 / "16.asf"))
    variant = synthetic_variant(base, rng, rest_turn_deg)
    asf_path = folder / f"{name}.asf"
    new_base = synthetic_skeleton(base, variant.meta, str(asf_path))
    write_text(str(asf_path), write_asf(new_base))
    scale = skeleton_height(new_base) / skeleton_height(base)
    worst: dict = {}
    step = FRAME_STEP if half_rate else 1
    for take in takes:
        m = restyle(load(str(SUBJECT16 / f"{take}.amc"), asf=base), rng, crop, warp)
        turn = Rotation.from_rotvec(rng.uniform(-np.pi, np.pi) * UP)
        shift = np.array([rng.uniform(-FLOOR_SHIFT, FLOOR_SHIFT), 0.0,
                          rng.uniform(-FLOOR_SHIFT, FLOOR_SHIFT)])
        sk = synthetic_skeleton(m.skeleton, variant.meta, str(asf_path))
        syn = reexpress(m, sk, variant.rest, turn, shift, step, scale)
        for k, v in fk_errors(m, syn, variant.rest, turn, shift, step, scale).items():
            worst[k] = max(worst.get(k, 0.0), v)
        write_text(str(folder / f"{name}_{take.split('_')[1]}.amc"), write_amc(syn))
    return {"subject": name, "seed": seed, "fps": 120 / step, "takes": len(takes),
            "height_ratio": scale, **worst}


# -- measuring ------------------------------------------------------------------------------------

def subject_of(name: str) -> str:
    return name.split("_")[0]


def take_of(name: str) -> str:
    return name.split("_")[1]


def same_subject_rate(names, D) -> float:
    """Fraction of the synthetic subjects' takes whose nearest other motion is of the same
    subject (~1: the metric groups by subject; an invariant one finds the original first)."""
    from mocapgeo.library.evaluate import nearest_neighbours

    nn = nearest_neighbours(D)
    rows = [i for i, n in enumerate(names) if subject_of(n) != "16"]
    return float(np.mean([subject_of(names[nn[i]]) == subject_of(names[i]) for i in rows]))


def summary(names, D, labels: dict[str, str], method: str = "average") -> dict:
    """Walk/run scores at k = 2, the subject 1-NN rate, and the self-copy distance ratio."""
    from mocapgeo.library.cluster import cluster_matrix
    names = list(names)
    truth = [labels[take_of(n)] for n in names]
    s = dict(cluster_matrix(D, names, method, k=len(CLASSES), labels=truth).scores)
    s["ari_ward"] = cluster_matrix(D, names, "ward", k=len(CLASSES), labels=truth).scores["ari"]
    s["subject_nn1"] = same_subject_rate(names, D)
    index = {n: i for i, n in enumerate(names)}
    originals = [i for i, n in enumerate(names) if subject_of(n) == "16"]
    ratios = []
    for i, n in enumerate(names):
        if subject_of(n) == "16":
            continue
        o = index[f"16_{take_of(n)}"]
        nn = min(D[o, j] for j in originals if j != o)
        ratios.append(D[o, i] / nn)
    s["self_ratio_median"] = float(np.median(ratios))
    s["self_ratio_max"] = float(np.max(ratios))
    return s


def cli_matrix(files: list[str], metric: str, samples: int, jobs: int, work: Path):
    """The real command line: ``mocapgeo distance`` to a CSV, read back (names, matrix)."""
    from mocapgeo.io.matrix import read_matrix

    out = work / f"euler-{metric}.csv"
    subprocess.run([str(MOCAPGEO), "distance", "-q", *files, "--metric", metric,
                    "-M", str(samples), "-j", str(jobs), "-o", str(out)], check=True)
    dm = read_matrix(str(out))
    return list(dm.names), dm.matrix, out


def cli_cluster(matrix_csv: Path, labels_tsv: Path, work: Path) -> dict:
    """``mocapgeo cluster m.csv -k 2 --labels`` -> its JSON scores."""
    out = work / (matrix_csv.stem + "-clusters.json")
    subprocess.run([str(MOCAPGEO), "cluster", "-q", str(matrix_csv), "-k", str(len(CLASSES)),
                    "--labels", str(labels_tsv), "-o", str(out)], check=True)
    return json.loads(out.read_text())["scores"]


def rotvec_curve(motion, options):
    """(M+1, n) the curve ``ops.motion_curves.motion_curve`` makes, its joint Euler channels replaced
    by the joints' rotation vectors (the heading, route ... columns it appends are kept)."""
    from mocapgeo.body.features import joint_rotation_vectors
    from mocapgeo.library.motion_curves import channel_columns, motion_curve
    from mocapgeo.manifold.curves import resample

    if options.channels != "joints":
        raise ValueError("rotation-vector curves replace the joint channels only")
    euler = motion_curve(motion, options)
    extra = euler[:, len(channel_columns(motion.skeleton, options.channels)):]
    return np.column_stack([resample(joint_rotation_vectors(motion), options.samples), extra])


def rotvec_matrix(files: list[str], metric: str, samples: int, jobs: int):
    """The matrix of the same files (default options of ``metric``) with rotation-vector
    curves (:func:`rotvec_curve`), through ``ops.distance.distance_matrix`` on a CurveSet."""
    from mocapgeo.io import load, load_skeleton
    from mocapgeo.library import distance as dist
    from mocapgeo.library.dataset import CurveSet

    opts = dist.options(metric, samples)
    curves, names, keys = [], [], []
    for f in files:
        stem = Path(f).stem
        m = load(f, asf=load_skeleton(str(Path(f).parent / f"{subject_of(stem)}.asf")))
        c = rotvec_curve(m, opts.curve)
        curves.append(c)
        names.append(stem)
        keys.append(hashlib.sha256(c.tobytes()).hexdigest())
    cs = CurveSet(tuple(names), tuple(files), tuple(keys), tuple(keys), np.stack(curves),
                  opts.curve)
    dm = dist.distance_matrix(cs, opts, jobs=jobs)
    return list(dm.names), dm.matrix


def subject16_table(metrics: list[str], samples: int, jobs: int, cache: str | None,
                    save: str | None = None) -> list[str]:
    """Rows for all 58 takes of subject 16 (3 labels, cut at 3; fine 1-NN on 9 labels), each
    linkage: the Euler default (``ops.distance``, pairs from ``cache``) against rotation
    vectors (:func:`rotvec_matrix`).  Does the convention-free feature keep subject 16's
    results?"""
    from mocapgeo.io import read_text
    from mocapgeo.io.labels import match_labels, read_labels
    from mocapgeo.library import distance as dist
    from mocapgeo.library.cluster import METHODS, cluster_matrix

    paths = sorted(str(x) for x in SUBJECT16.glob("16_*.amc"))
    rows = []
    for metric in metrics:
        for feats in ("euler", "rotvec"):
            if feats == "euler":
                dm = dist.distance_matrix(paths, dist.options(metric, samples), jobs=jobs,
                                          cache=cache or None)
                names, D = list(dm.names), dm.matrix
            else:
                names, D = rotvec_matrix(paths, metric, samples, jobs)
            if save:
                np.savetxt(Path(save) / f"subject16-{feats}-{metric}.txt", D,
                           header=" ".join(names))
            coarse = match_labels(names, read_labels(read_text(str(LABELS))))
            fine = match_labels(names, read_labels(read_text(str(LABELS.with_name(
                "subject16_fine.tsv")))))
            scores = [cluster_matrix(D, names, m, k=len(set(coarse)), labels=coarse).scores
                      for m in METHODS]
            f = cluster_matrix(D, names, "average", k=len(set(fine)), labels=fine).scores
            rows.append(f"| {feats} | {metric} | "
                        + " / ".join(f"{x['ari']:.3f}" for x in scores)
                        + f" | {scores[0]['purity']:.3f} | {scores[0]['nn1']:.3f} |"
                          f" {f['nn1']:.3f} |")
            print(rows[-1])
            sys.stdout.flush()
    return rows


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--subjects", type=int, default=3)
    p.add_argument("--takes", type=int, default=12, help="copied takes per subject (half walks)")
    p.add_argument("-M", "--samples", type=int, default=100)
    p.add_argument("--metrics", default="l2,open,closed,shape")
    p.add_argument("--features", default="euler,rotvec")
    p.add_argument("--all-rate", action="store_true", help="keep 120 fps for every subject")
    p.add_argument("--rest-turn", type=float, default=REST_TURN_DEG,
                   help="largest turn of a 3-dof bone's rest direction (degrees)")
    p.add_argument("--crop", type=float, default=CROP, help="largest share cut at each end")
    p.add_argument("--warp", type=float, default=WARP, help="largest tempo change a")
    p.add_argument("--plain", action="store_true",
                   help="conventions only: no rest turn, crop, warp or half rate")
    p.add_argument("-j", "--jobs", type=int, default=1)
    p.add_argument("--work", default=None, help="folder for the files (default: a temp one)")
    p.add_argument("--out", default=None, help="append the markdown rows to this file")
    p.add_argument("--subject16", action="store_true",
                   help="instead: all 58 takes of subject 16, Euler default vs rotation vectors")
    p.add_argument("--cache", default=str(ROOT / "build" / "paper" / "pairs"),
                   help="pair cache of the Euler default (shared with bench/subject16.py);"
                        " '' = none")
    args = p.parse_args(argv)
    if args.subject16:
        print("| features | metric | ARI average / complete / single / ward | purity (average)"
              " | 1-NN | fine 1-NN |\n|---|---|---|---|---|---|")
        rows = subject16_table(args.metrics.split(","), args.samples, args.jobs, args.cache,
                               args.work)
        if args.out:
            with open(args.out, "a", encoding="utf-8") as fh:
                fh.write("\n".join(rows) + "\n")
        return 0
    from mocapgeo.io import read_text
    from mocapgeo.io.labels import read_labels, write_labels

    labels = {k.split("_")[1]: v for k, v in read_labels(read_text(str(LABELS))).items()
              if v in CLASSES}
    work = Path(args.work or tempfile.mkdtemp(prefix="cross_subject-"))
    work.mkdir(parents=True, exist_ok=True)
    files = []
    for take in sorted(labels):
        link = work / f"16_{take}.amc"
        if not link.exists():
            link.symlink_to(SUBJECT16 / f"16_{take}.amc")
        files.append(str(link))
    if not (work / "16.asf").exists():
        (work / "16.asf").symlink_to(SUBJECT16 / "16.asf")
    for s in range(args.subjects):
        rng = np.random.default_rng(1000 + s)
        takes = []
        for cls in CLASSES:
            pool = sorted(t for t, v in labels.items() if v == cls)
            takes += [f"16_{t}" for t in rng.choice(pool, args.takes // 2, replace=False)]
        info = make_subject(f"subj{SUBJECT_NAMES[s]}", s, sorted(takes), work,
                            half_rate=not (args.all_rate or args.plain) and s % 2 == 1,
                            rest_turn_deg=0.0 if args.plain else args.rest_turn,
                            crop=0.0 if args.plain else args.crop,
                            warp=0.0 if args.plain else args.warp)
        files += [str(work / f"subj{SUBJECT_NAMES[s]}_{t.split('_')[1]}.amc")
                  for t in sorted(takes)]
        print(f"# {json.dumps(info)}", file=sys.stderr)
    all_labels = {Path(f).stem: labels[take_of(Path(f).stem)] for f in files}
    labels_tsv = work / "walk_run.tsv"
    labels_tsv.write_text(write_labels(all_labels))
    print(f"# {len(files)} motions in {work}", file=sys.stderr)
    print("| features | metric | ARI | purity | 1-NN | subject 1-NN | copy / NN (median, max) |"
          " CLI ARI | ARI ward |\n|---|---|---|---|---|---|---|---|---|")
    rows = []
    for feats in args.features.split(","):
        for metric in args.metrics.split(","):
            t0 = time.process_time()
            cli = None
            if feats == "euler":
                names, D, csv_path = cli_matrix(files, metric, args.samples, args.jobs, work)
                cli = cli_cluster(csv_path, labels_tsv, work)
            else:
                names, D = rotvec_matrix(files, metric, args.samples, args.jobs)
                np.savetxt(work / f"rotvec-{metric}.txt", D, header=" ".join(names))
            s = summary(names, D, labels)
            cli_ari = "" if cli is None else f"{cli['ari']:.3f}"
            row = (f"| {feats} | {metric} | {s['ari']:.3f} | {s['purity']:.3f} | "
                   f"{s['nn1']:.3f} | {s['subject_nn1']:.3f} | {s['self_ratio_median']:.3f},"
                   f" {s['self_ratio_max']:.3f} | {cli_ari} | {s['ari_ward']:.3f} |")
            rows.append(row)
            print(row)
            sys.stdout.flush()
            print(f"#   ({feats} {metric}: {time.process_time() - t0:.1f} s CPU here)",
                  file=sys.stderr)
    if args.out:
        append_lines(args.out, rows)
    return 0


if __name__ == "__main__":
    sys.exit(main())
