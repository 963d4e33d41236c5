"""A set of motions as prepared curves: parse, select channels, resample to M, prepare per metric.

    CurveOptions(samples, channels, root_weight, heading_weight, route_weight, features)
                                             what a curve is made of (part of every cache key)
    heading(motion) -> (F,)                  the root's heading about the vertical, unwrapped
    route(motion) -> (F, 2)                  the root's path on the ground, start frame, heights
    CurveSet                                 names, file sha256s, content keys, curves (N, M+1, n)
    load_set(paths, options, ...) -> CurveSet
    prepare(curves, metric, route_weight) -> (N, ...) or Routed
                                             per-metric arrays that the pair functions read
    save_index(cs, path) / load_index(path)  the ``mocapgeo index`` file (.npz, no pickle)

A curve is the motion's angle channels in radians, unwrapped (MATH.md s.1), resampled on the
rescaled time axis [0, 1] to M + 1 points (M segments), so that clips of any length and frame
rate compare on the same grid.  Root translation enters only through the route (below).

With ``heading_weight`` > 0 the curve gets one more column: the root's heading (its yaw about
the vertical ``kinematics.UP``), computed from the root's world rotation by forward kinematics, so it
means the same whatever Euler convention the file uses (ASF extrinsic xyz, BVH ZXY, YXZ, ...).
The heading of a rotation R is the angle h of the rotation about the vertical nearest to R
(chordal / Frobenius distance): h = atan2(R_xz - R_zx, R_xx + R_zz) for y up.  That is the
angle of the sum of the root's local z axis projected on the ground and its local x axis
projected and turned by -90 degrees, so it stays defined when either axis tilts to vertical
(it is undefined only for a body upside down and turned half round, a measure-zero set).

With ``route_weight`` > 0 the curve ends with ``ROUTE_DIMS`` more columns: the :func:`route`,
the path of the root on the ground from its first frame, turned so that the initial heading
points forward and divided by the skeleton's height.  It is compared apart from the rest
(:func:`prepare`, :class:`Routed`): the distance of two motions is
sqrt(d(rest)^2 + (route_weight * d_route)^2), d_route the L2 distance of the routes' SRVs (the
elastic distance of the two paths, translation removed, no warp).  So where a take starts,
which way it faces and how tall the actor is do not matter, and the route does not share the
unit normalisation of the joint curves (which would trade the gait for the path).
"""

from __future__ import annotations

import hashlib
import os
import zipfile
import zlib
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass

import numpy as np

from mocapgeo.errors import MocapError

#: channel selections: joint rotations only, or with the root's rotation
CHANNELS = ("joints", "rotations")
#: what a joint contributes: its Euler channels as the file has them, the rotation vector of
#: its local rotation C E C^-1 (convention-free: mocapgeo.body.features), or, for the whole
#: body, its bones' world directions in its heading frame (rig-free: mocapgeo.body.directions)
FEATURES = ("euler", "rotvec", "bones")
#: default joint features of the SRV metrics and the index: rotvec scores as euler does on
#: subject 16 and is exactly the same for any ASF calibration (axis) or Euler order, as another
#: subject's files have (bench/experiments/cross_subject.py); l2 keeps the paper's Euler angles
DEFAULT_FEATURES = "rotvec"
#: default number of segments of the resampled curves (the paper's scale)
DEFAULT_SAMPLES = 100
#: fewest segments a curve may have (the DP warp and the FFT shift need a few)
MIN_SAMPLES = 8
#: fewest frames a motion must have to make a curve
MIN_FRAMES = 2
#: largest closure residual |G(q)| accepted after projecting onto C^c
CLOSURE_TOL = 1e-8
#: tag and layout version of the index file; bump when its arrays change meaning
INDEX_TAG = "mocapgeo-index-4"
#: default channel selection: joint rotations; the root's Euler channels are convention-specific,
#: its heading column (below) carries the turn instead (bench/experiments/subject16_heading.py)
DEFAULT_CHANNELS = "joints"
#: default weight of the heading column (radians of joint angle per radian of heading); 0 = off.
#: Chosen on CMU subject 16 in the middle of the flat region 2..10 (README, "make paper")
DEFAULT_HEADING_WEIGHT = 5.0
#: columns of the route: forward and sideways on the ground, in skeleton heights
ROUTE_DIMS = 2
#: default weight of the route term (distance units per unit of route SRV distance); 0 = off.
#: Chosen on subject 16 on the walks and checked on the runs, and the other way round: the
#: middle of 0.2..0.3, where every linkage stays exact (bench/experiments/subject16_route.py)
DEFAULT_ROUTE_WEIGHT = 0.25
#: bytes read at a time when hashing a file
HASH_CHUNK = 1 << 20


@dataclass(frozen=True)
class CurveOptions:
    """What a curve is made of.

    samples: M segments on [0, 1]; channels: 'joints' (non-root rotations) or 'rotations'
    (the root's rotation too); root_weight: factor on the root's rotation columns (with
    'rotations'), i.e. a weighted Euclidean metric on joint space in which turning the whole
    body by one radian counts as much as ``root_weight`` radians of one joint;
    heading_weight: factor on the extra heading column (:func:`heading`, any channels), 0 =
    no heading column; route_weight: factor on the route term (:func:`route`, compared apart
    from the other columns), 0 = no route columns; features: 'euler' (the joints' Euler
    channels) or 'rotvec' (each joint's local rotation as a rotation vector, 3 columns a joint,
    the same whatever the file's axes and Euler orders) or 'bones' (the world directions of
    the body's segments found by role, in the body's heading frame: the same whatever the rig,
    its rest pose and joint names; the heading column and the route are then the body's, from
    the hips and shoulders and the pelvis); joint_map: (joint name, role) pairs naming joints
    that the role finder does not know (``--joint-map``, used by 'bones').
    """

    samples: int = DEFAULT_SAMPLES
    channels: str = DEFAULT_CHANNELS
    root_weight: float = 1.0
    heading_weight: float = DEFAULT_HEADING_WEIGHT
    route_weight: float = DEFAULT_ROUTE_WEIGHT
    features: str = DEFAULT_FEATURES
    joint_map: tuple[tuple[str, str], ...] = ()

    def __post_init__(self):
        if int(self.samples) < MIN_SAMPLES:
            raise MocapError(f"--samples must be at least {MIN_SAMPLES}, not {self.samples}")
        if self.channels not in CHANNELS:
            raise MocapError(f"unknown channel selection {self.channels!r} (known: "
                             f"{', '.join(CHANNELS)})")
        w = float(self.root_weight)
        if not (np.isfinite(w) and w > 0):
            raise MocapError(f"--root-weight must be positive, not {self.root_weight}")
        hw = float(self.heading_weight)
        if not (np.isfinite(hw) and hw >= 0):
            raise MocapError(f"--heading-weight must be 0 or positive, not {self.heading_weight}")
        if self.features not in FEATURES:
            raise MocapError(f"unknown joint features {self.features!r} (known: "
                             f"{', '.join(FEATURES)})")
        rw = float(self.route_weight)
        if not (np.isfinite(rw) and rw >= 0):
            raise MocapError(f"--route-weight must be 0 or positive, not {self.route_weight}")
        object.__setattr__(self, "samples", int(self.samples))
        object.__setattr__(self, "root_weight", w)
        object.__setattr__(self, "heading_weight", hw + 0.0)
        object.__setattr__(self, "route_weight", rw + 0.0)
        object.__setattr__(self, "joint_map", tuple((str(j), str(r)) for j, r in self.joint_map))

    def as_dict(self) -> dict:
        """The options as plain data (JSON); ``joint_map`` only when one is given."""
        d = asdict(self)
        if self.joint_map:
            d["joint_map"] = [list(p) for p in self.joint_map]
        else:
            del d["joint_map"]
        return d


@dataclass(frozen=True, eq=False)
class CurveSet:
    """N prepared motions, in the order of ``names``.

    names: unique display names (file stems, or relative paths when stems clash);
    paths: the files; sha256: hex digest of each file's bytes;
    keys: content key of each curve (file + skeleton digests + curve options), used by caches;
    curves: (N, M+1, n) float64 radians, read-only; options: the CurveOptions used;
    layouts: each curve's :func:`layout_key` ('' for the rig-free 'bones' features, which
    compare across skeletons; empty tuple: all '').
    """

    names: tuple[str, ...]
    paths: tuple[str, ...]
    sha256: tuple[str, ...]
    keys: tuple[str, ...]
    curves: np.ndarray
    options: CurveOptions
    layouts: tuple[str, ...] = ()

    def __post_init__(self):
        c = np.array(self.curves, dtype=np.float64, copy=True)
        n = len(self.names)
        if c.ndim != 3 or c.shape[0] != n:
            raise ValueError(f"curves must be ({n}, M+1, n), got {c.shape}")
        if not self.layouts:
            object.__setattr__(self, "layouts", ("",) * n)
        for f in ("names", "paths", "sha256", "keys", "layouts"):
            if len(getattr(self, f)) != n:
                raise ValueError(f"{f} must hold {n} entries")
            object.__setattr__(self, f, tuple(str(x) for x in getattr(self, f)))
        c.setflags(write=False)
        object.__setattr__(self, "curves", c)

    def __len__(self) -> int:
        return len(self.names)

    def subset(self, idx: Sequence[int]) -> CurveSet:
        """The entries at ``idx`` (in that order)."""
        idx = [int(i) for i in idx]
        return CurveSet(tuple(self.names[i] for i in idx), tuple(self.paths[i] for i in idx),
                        tuple(self.sha256[i] for i in idx), tuple(self.keys[i] for i in idx),
                        self.curves[idx] if idx else self.curves[:0], self.options,
                        tuple(self.layouts[i] for i in idx))

    @staticmethod
    def concat(sets: Sequence[CurveSet]) -> CurveSet:
        """One set of the entries of ``sets`` in order (same options and dimension).

        MixedLayouts if their skeleton-specific curves come from different skeleton layouts."""
        sets = [s for s in sets if len(s)]
        if not sets:
            raise ValueError("no curves")
        first = sets[0]
        kinds = {k for s in sets for k in s.layouts}
        if len(kinds) > 1:
            raise MixedLayouts(f"{first.paths[0]} and the other inputs have different skeletons")
        for s in sets[1:]:
            if s.options != first.options or s.curves.shape[1:] != first.curves.shape[1:]:
                raise MocapError(f"{s.paths[0]}: its curves ({s.curves.shape[2]} channels,"
                                 f" {s.options}) do not match {first.paths[0]}'s"
                                 f" ({first.curves.shape[2]} channels, {first.options})")
        return CurveSet(sum((s.names for s in sets), ()), sum((s.paths for s in sets), ()),
                        sum((s.sha256 for s in sets), ()), sum((s.keys for s in sets), ()),
                        np.concatenate([s.curves for s in sets]), first.options,
                        sum((s.layouts for s in sets), ()))


class MixedLayouts(MocapError):
    """Skeleton-specific curves (Euler channels, rotation vectors) of different skeletons met."""


#: the features that compare motions of different skeletons
RIG_FREE = "bones"


def layout_key(skeleton) -> str:
    """Hex digest of a skeleton's layout (joint names, parents, Euler orders, channels): two
    skeletons have the same key iff :meth:`Skeleton.same_layout` holds."""
    text = repr((skeleton.names, [j.parent for j in skeleton.joints],
                 [j.euler for j in skeleton.joints],
                 [(c.joint, c.kind, c.axis) for c in skeleton.channels]))
    return hashlib.sha256(text.encode()).hexdigest()


def rig_free(options: CurveOptions) -> CurveOptions:
    """``options`` with the rig-free features, as a set mixing skeletons is compared."""
    from dataclasses import replace

    return replace(options, features=RIG_FREE)


# -- hashing -----------------------------------------------------------------------------------

def file_sha256(path: str) -> str:
    """Hex sha256 of the file's bytes."""
    h = hashlib.sha256()
    try:
        with open(path, "rb") as fh:
            for chunk in iter(lambda: fh.read(HASH_CHUNK), b""):
                h.update(chunk)
    except OSError as e:
        raise MocapError(e.strerror or str(e), path) from None
    return h.hexdigest()


def content_key(file_sha: str, skeleton_sha: str, options: CurveOptions) -> str:
    """The key of one curve: what it was made from and how (hex sha256, 64 characters)."""
    from mocapgeo import __version__

    text = (f"{file_sha}|{skeleton_sha}|{options.samples}|{options.channels}|"
            f"{options.root_weight!r}|{options.heading_weight!r}|{options.route_weight!r}|"
            f"{options.features}|{options.joint_map!r}|{__version__}")
    return hashlib.sha256(text.encode()).hexdigest()


def _skeleton_file(path: str, asf: str | None) -> str | None:
    """The ASF file an AMC is read with (None for BVH)."""
    if not path.lower().endswith(".amc"):
        return None
    from mocapgeo.io import find_asf

    return asf or find_asf(path)


# -- curves ------------------------------------------------------------------------------------

def channel_columns(skeleton, channels: str) -> np.ndarray:
    """Frame columns (int) of the angle channels a curve is made of."""
    groups = ("joint_rotation",) if channels == "joints" else ("root_rotation", "joint_rotation")
    return skeleton.columns(*groups)


def heading(motion) -> np.ndarray:
    """(F,) radians: the root's heading about the vertical (``kinematics.UP``) on each frame,
    unwrapped in time.

    From the root's world rotation R (forward kinematics, so independent of the Euler
    convention): the angle of the rotation about the vertical nearest to R (module docstring).
    """
    from mocapgeo.body.kinematics import UP, local_rotations

    m = local_rotations(motion, 0).as_matrix().reshape(-1, 3, 3)
    u = UP
    a, b = (u + 1) % 3, (u + 2) % 3          # the ground plane's axes, right-handed about up
    h = np.arctan2(m[:, b, a] - m[:, a, b], m[:, a, a] + m[:, b, b])
    return np.unwrap(h)


def route(motion) -> np.ndarray:
    """(F, ROUTE_DIMS) the root's path on the ground: (forward, sideways) from its first frame.

    The root's world position (forward kinematics, so any channel convention) minus its first
    frame's, projected on the ground plane, turned by minus the first frame's :func:`heading`
    (the actor starts facing forward) and divided by the skeleton's height (dimensionless: a
    tall and a short actor walking the same route alike).  A straight walk runs along the
    first column; a 90-degree turn ends along the second.
    """
    from mocapgeo.body.kinematics import local_translations

    # the root has no parent: its local translation is its world position
    return ground_path(motion, local_translations(motion, 0), heading(motion)[0])


def ground_path(motion, position: np.ndarray, heading0: float) -> np.ndarray:
    """(F, ROUTE_DIMS) a point's path (F, 3) on the ground from its first frame, turned by
    minus ``heading0`` radians, in the motion's skeleton heights (:func:`route`)."""
    from mocapgeo.body.kinematics import UP, skeleton_height

    height = skeleton_height(motion.skeleton)
    if not (np.isfinite(height) and height > 0):
        raise MocapError("the skeleton has no height to measure its route by",
                         motion.source or None)
    a, b = (UP + 1) % 3, (UP + 2) % 3        # forward at heading 0, and the way it turns to
    da, db = position[:, a] - position[0, a], position[:, b] - position[0, b]
    c, s = np.cos(heading0), np.sin(heading0)
    return np.column_stack([c * da + s * db, c * db - s * da]) / height


def motion_curve(motion, options: CurveOptions) -> np.ndarray:
    """(M+1, n) radians: the motion's selected angle channels, unwrapped, time-rescaled (with
    ``features`` 'rotvec' the joints' rotation vectors replace their Euler channels; with
    'bones' the body's bone directions replace every angle channel); with
    ``heading_weight`` > 0 the weighted :func:`heading` is the next column; with
    ``route_weight`` > 0 the (unweighted) :func:`route` fills the last ``ROUTE_DIMS``."""
    from mocapgeo.manifold.curves import resample

    if motion.n_frames < MIN_FRAMES:
        raise MocapError(f"has {motion.n_frames} frame(s); a curve needs at least {MIN_FRAMES}",
                         motion.source or None)
    if options.features == "bones":
        return resample(_body_columns(motion, options), options.samples)
    cols = channel_columns(motion.skeleton, options.channels)
    if len(cols) == 0:
        raise MocapError(f"no angle channels to compare (channels={options.channels!r})",
                         motion.source or None)
    if options.features == "rotvec":
        from mocapgeo.body.features import joint_rotation_vectors

        angles = joint_rotation_vectors(motion)
        if options.channels == "rotations":
            root = motion.angles(motion.skeleton.columns("root_rotation"))
            angles = np.column_stack([options.root_weight * root, angles])
    else:
        from mocapgeo.body.rotations import continuous_euler

        angles = continuous_euler(motion).angles(cols)
        if options.channels == "rotations" and options.root_weight != 1.0:
            root = np.isin(cols, motion.skeleton.columns("root_rotation"))
            angles[:, root] *= options.root_weight
    if options.heading_weight > 0:
        angles = np.column_stack([angles, options.heading_weight * heading(motion)])
    if options.route_weight > 0:
        angles = np.column_stack([angles, route(motion)])
    return resample(angles, options.samples)


def _body_columns(motion, options: CurveOptions) -> np.ndarray:
    """(F, n) the 'bones' columns: bone directions, weighted body heading, body route."""
    from mocapgeo.body.directions import bone_directions
    from mocapgeo.body.roles import JointMap, find_roles

    roles = find_roles(motion.skeleton, JointMap(options.joint_map))
    body = bone_directions(motion, roles)
    cols = [body.directions]
    if options.heading_weight > 0:
        cols.append(options.heading_weight * body.heading[:, None])
    if options.route_weight > 0:
        cols.append(ground_path(motion, body.pelvis, body.heading[0]))
    return np.column_stack(cols)


def _display_names(paths: Sequence[str]) -> list[str]:
    """File stems; where two stems clash, the paths relative to their common folder."""
    stems = [os.path.splitext(os.path.basename(p))[0] for p in paths]
    if len(set(stems)) == len(stems):
        return stems
    common = os.path.commonpath([os.path.abspath(p) for p in paths]) if paths else ""
    names = [os.path.relpath(os.path.abspath(p), common) if stems.count(s) > 1 else s
             for p, s in zip(paths, stems)]
    if len(set(names)) != len(names):
        names = [os.path.abspath(p) for p in paths]
    return names


def load_set(paths: Sequence[str], options: CurveOptions, asf: str | None = None,
             on_error: Callable[[MocapError], None] | None = None,
             reuse: CurveSet | None = None) -> CurveSet:
    """Read ``paths`` (.amc with their ASF, .bvh) into a CurveSet, in the order given.

    on_error: called with each file's MocapError, which is then left out; without it the first
    error is raised.  reuse: a CurveSet (an index) whose entries are taken as they are when
    their content key matches (no parsing).  Motions of different skeleton layouts are
    compared on their bodies: if they meet, the whole set is made with the rig-free features
    (:func:`rig_free`, 'bones'), whatever ``options.features`` says.
    """
    errors: list[MocapError] = []
    try:
        cs = _load_set(paths, options, asf, None if on_error is None else errors.append, reuse)
    except MixedLayouts:
        return load_set(paths, rig_free(options), asf, on_error, reuse)
    for e in errors:
        on_error(e)
    return cs


def _load_set(paths, options, asf, on_error, reuse) -> CurveSet:
    """:func:`load_set` without the switch: MixedLayouts when layouts differ (not 'bones')."""
    from mocapgeo.io import load, load_skeleton

    known = {} if reuse is None else {k: i for i, k in enumerate(reuse.keys)}
    skeletons: dict[str, tuple[str, object]] = {}
    kept, curves, shas, keys, layouts = [], [], [], [], []
    for p in paths:
        try:
            sha = file_sha256(p)
            skel_path = _skeleton_file(p, asf)
            if skel_path is not None and skel_path not in skeletons:
                skeletons[skel_path] = (file_sha256(skel_path), load_skeleton(skel_path))
            skel_sha, skel = skeletons[skel_path] if skel_path else ("", None)
            key = content_key(sha, skel_sha, options)
            if key in known:
                curve, layout = reuse.curves[known[key]], reuse.layouts[known[key]]
            else:
                motion = load(p, asf=skel)
                curve = motion_curve(motion, options)
                layout = "" if options.features == RIG_FREE else layout_key(motion.skeleton)
            if layouts and layout != layouts[0]:
                raise MixedLayouts(f"its skeleton differs from {kept[0]}'s", p)
            if curves and curve.shape != curves[0].shape:
                raise MocapError(f"has {curve.shape[1]} angle channels, {kept[0]} has"
                                 f" {curves[0].shape[1]}; distances need one skeleton layout", p)
        except MixedLayouts:
            raise
        except MocapError as e:
            if on_error is None:
                raise
            on_error(e.with_path(p))
            continue
        kept.append(p)
        curves.append(curve)
        shas.append(sha)
        keys.append(key)
        layouts.append(layout)
    if not kept:
        raise MocapError("no motion could be read")
    return CurveSet(tuple(_display_names(kept)), tuple(kept), tuple(shas), tuple(keys),
                    np.stack(curves), options, tuple(layouts))


# -- per-metric preparation --------------------------------------------------------------------

@dataclass(frozen=True, eq=False)
class Routed:
    """Prepared curves whose last ``ROUTE_DIMS`` columns are a route, kept apart.

    main: the per-metric data of the other columns (as :func:`prepare` gives without a route);
    route: (N, M, ROUTE_DIMS) SRVs of the routes (not normalised); weight: route_weight.
    """

    main: object
    route: np.ndarray
    weight: float

    def __len__(self) -> int:
        return len(self.route)


def route_distance(qa: np.ndarray, qb: np.ndarray) -> float:
    """L2 distance on [0, 1] of two (M, ROUTE_DIMS) route SRVs: the elastic distance of the
    two paths (translation removed, no warp), in sqrt(skeleton heights)."""
    d2 = np.sum((np.asarray(qa) - np.asarray(qb)) ** 2, axis=1)
    return float(np.sqrt(np.mean(d2)))


def prepare(curves: np.ndarray, metric: str, route_weight: float = 0.0):
    """Per-metric data of (N, M+1, n) curves, indexable by curve: what the pair functions read.

    l2: the curves themselves (N, M+1, n); open: unit SRVs (N, M, n); closed: unit SRVs
    projected onto the closed curves C^c (N, M, n); shape: a list of N
    :class:`mocapgeo.manifold.reparam.Prepared` (projected SRV and its spectrum).
    route_weight > 0 (the curves' options): the last ``ROUTE_DIMS`` columns are a route; the
    result is then a :class:`Routed` of the above for the other columns and the routes' SRVs.
    Each curve is prepared on its own (the result never depends on the set it is in).
    Raises MocapError naming the index of a curve that cannot be prepared (e.g. no motion).
    """
    curves = np.asarray(curves, dtype=np.float64)
    if route_weight > 0:
        if curves.ndim != 3 or curves.shape[2] <= ROUTE_DIMS:
            raise MocapError(f"curves of shape {curves.shape} hold no route columns")
        from mocapgeo.manifold.curves import srv

        routes = np.stack([srv(c) for c in curves[:, :, -ROUTE_DIMS:]])
        return Routed(prepare(curves[:, :, :-ROUTE_DIMS], metric), routes, float(route_weight))
    if metric == "l2":
        return curves.copy()
    from mocapgeo.manifold import closed
    from mocapgeo.manifold import curves as mc

    out = []
    for i, c in enumerate(curves):
        try:
            q, _ = mc.normalize(mc.srv(c))
            if metric in ("closed", "shape"):
                q, info = closed.project(q, info=True)
                if not info["residual"] <= CLOSURE_TOL:
                    raise ValueError(f"projection onto closed curves did not converge"
                                     f" (|G| = {info['residual']:.3g})")
            if metric == "shape":
                from mocapgeo.manifold import reparam

                q = reparam.prepare(q, closed=True)
        except (ValueError, ArithmeticError, np.linalg.LinAlgError) as e:
            raise MocapError(f"curve {i}: {e}") from None
        out.append(q)
    return out if metric == "shape" else np.stack(out)


# -- the index file ----------------------------------------------------------------------------

def save_index(cs: CurveSet, path: str, shape_norms: np.ndarray | None = None) -> None:
    """Write ``cs`` to an .npz (atomic, no pickle): names, paths, hashes, keys, curves, options;
    shape_norms (N, n): the shape search's bounds (:mod:`mocapgeo.library.search`), if given."""
    import io

    from mocapgeo.io.atomic import write_bytes

    buf = io.BytesIO()
    np.savez_compressed(
        buf, tag=np.array(INDEX_TAG), names=np.array(cs.names, dtype=str),
        paths=np.array(cs.paths, dtype=str), sha256=np.array(cs.sha256, dtype=str),
        keys=np.array(cs.keys, dtype=str), curves=cs.curves,
        samples=np.array(cs.options.samples), channels=np.array(cs.options.channels),
        root_weight=np.array(cs.options.root_weight),
        heading_weight=np.array(cs.options.heading_weight),
        route_weight=np.array(cs.options.route_weight), features=np.array(cs.options.features),
        joint_map=np.array(cs.options.joint_map, dtype=str).reshape(-1, 2),
        layouts=np.array(cs.layouts, dtype=str),
        **({} if shape_norms is None else {"shape_norms": np.asarray(shape_norms, np.float64)}))
    write_bytes(path, buf.getvalue())


def load_index(path: str) -> CurveSet:
    """Read an index written by :func:`save_index` (MocapError if it is not one)."""
    try:
        with np.load(path, allow_pickle=False) as z:
            if "tag" not in z.files or str(z["tag"]) != INDEX_TAG:
                raise MocapError(f"not a mocapgeo index (expected {INDEX_TAG}; rebuild it with"
                                 " 'mocapgeo index')", path)
            options = CurveOptions(int(z["samples"]), str(z["channels"]),
                                   float(z["root_weight"]), float(z["heading_weight"]),
                                   float(z["route_weight"]), str(z["features"]),
                                   tuple(tuple(p) for p in z["joint_map"].tolist())
                                   if "joint_map" in z.files else ())
            return CurveSet(tuple(z["names"].tolist()), tuple(z["paths"].tolist()),
                            tuple(z["sha256"].tolist()), tuple(z["keys"].tolist()),
                            z["curves"], options, tuple(z["layouts"].tolist()))
    except MocapError:
        raise
    except ValueError as e:
        if "pickle" in str(e):                  # numpy refusing object arrays
            raise MocapError("not a mocapgeo index: it holds pickled Python objects, which are "
                             "never loaded", path) from None
        raise MocapError(f"cannot read the index: {e}", path) from None
    except (OSError, KeyError, EOFError, zipfile.BadZipFile, zlib.error) as e:
        raise MocapError(f"cannot read the index: {e}", path) from None


def is_index(path: str) -> bool:
    return str(path).lower().endswith(".npz")
