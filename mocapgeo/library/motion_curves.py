"""The one map from a Motion to a curve (and back): what the geometry of ``mocapgeo.manifold`` sees.

    CurveOptions(samples, channels, root_weight, heading_weight, route_weight, features,
                 smooth)                     what a comparison curve is made of
    time_scale(motion) -> frames             the motion's own time scale (its RMS period)
    smoothing_sigma(motion, options) -> frames   the low-pass before resampling
    motion_curve(motion, options) -> (M+1, n)  the curve the library compares (resampled)
    heading(motion) -> (F,)                  the root's heading about the vertical, unwrapped
    route(motion) -> (F, 2)                  the root's path on the ground, start frame, heights
    channel_curve(motion, translation_scale) -> (F, n)   the frames' channels as a curve,
                                             invertible by curve_to_motion

A comparison curve is the motion's angle channels in radians, unwrapped (docs/geometry.md §1),
or each joint's rotation vector, resampled on the rescaled time axis [0, 1] to M + 1 points (M
segments), so that clips of any length and frame rate compare on the same grid.  Root
translation enters only through the route (below).

With ``smooth`` > 0 every column is low-passed before it is resampled (docs/metric.md): a
zero-phase Gaussian whose standard deviation is ``smooth`` times the motion's
:func:`time_scale` (its RMS period), widened where needed to the anti-alias filter of the M
grid (:func:`mocapgeo.manifold.curves.antialias_sigma`).  The SRV is a derivative and weighs
fast wiggles strongly; the filter keeps what belongs to the motion and drops capture noise
and what M points cannot represent, so that the distances depend less on the frame rate, on
the tempo and on M.

With ``heading_weight`` > 0 the curve gets one more column: the root's heading (its yaw about
the vertical ``kinematics.UP``), computed from the root's world rotation by forward
kinematics, so it means the same whatever Euler convention the file uses (ASF extrinsic xyz,
BVH ZXY, YXZ, ...).  The heading of a rotation R is the angle h of the rotation about the
vertical nearest to R (chordal / Frobenius distance): h = atan2(R_xz - R_zx, R_xx + R_zz) for
y up.  That is the angle of the sum of the root's local z axis projected on the ground and its
local x axis projected and turned by -90 degrees, so it stays defined when either axis tilts
to vertical (it is undefined only for a body upside down and turned half round, a measure-zero
set).

With ``route_weight`` > 0 the curve ends with ``ROUTE_DIMS`` more columns: the :func:`route`,
the path of the root on the ground from its first frame, turned so that the initial heading
points forward and divided by the skeleton's height (compared apart from the rest:
:func:`mocapgeo.library.dataset.metric_data`).

:func:`channel_curve` keeps the frames as they are (no resampling, no features): the rotation
channels (root and joints) in radians, unwrapped along time, and the root translation only
when a ``translation_scale`` (length units per radian) is given (its columns divided by the
scale); columns follow the frame columns' order.  :func:`curve_to_motion` is its inverse.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from mocapgeo.body.directions import bone_directions
from mocapgeo.body.features import joint_rotation_vectors
from mocapgeo.body.kinematics import UP, local_rotations, local_translations, skeleton_height
from mocapgeo.body.roles import JointMap, find_roles
from mocapgeo.body.rotations import continuous_euler
from mocapgeo.errors import MocapError
from mocapgeo.manifold.curves import antialias_sigma, evaluate, lowpass, resample, sample_times

#: channel selections: joint rotations only, or with the root's rotation
CHANNELS = ("joints", "rotations")
#: what a joint contributes: its Euler channels as the file has them, the rotation vector of
#: its local rotation C E C^-1 (convention-free: mocapgeo.body.features), or, for the whole
#: body, its bones' world directions in its heading frame (rig-free: mocapgeo.body.directions)
FEATURES = ("euler", "rotvec", "bones")
#: default joint features of the SRV metrics and the index: rotvec scores as euler does on
#: subject 16 and is exactly the same for any ASF calibration (axis) or Euler order, as another
#: subject's files have (studies/cross_subject/); l2 keeps the paper's Euler angles
DEFAULT_FEATURES = "rotvec"
#: default number of segments of the resampled curves (the paper's scale)
DEFAULT_SAMPLES = 100
#: fewest segments a curve may have (the DP warp and the FFT shift need a few)
MIN_SAMPLES = 8
#: fewest frames a motion must have to make a curve
MIN_FRAMES = 2
#: its heading column (below) carries the turn instead (studies/subject16_heading/)
DEFAULT_CHANNELS = "joints"
#: default weight of the heading column (radians of joint angle per radian of heading); 0 = off.
#: Chosen on CMU subject 16 in the middle of the flat region 2..10 (README, "make paper")
DEFAULT_HEADING_WEIGHT = 5.0
#: columns of the route: forward and sideways on the ground, in skeleton heights
ROUTE_DIMS = 2
#: default weight of the route term (distance units per unit of route SRV distance); 0 = off.
#: Chosen on subject 16 on the walks and checked on the runs, and the other way round: the
#: middle of 0.2..0.3, where every linkage stays exact (studies/subject16_route/)
DEFAULT_ROUTE_WEIGHT = 0.25
#: default smoothing of the SRV metrics and the index: the low-pass's standard deviation as a
#: fraction of the motion's time scale, 0 = off (docs/metric.md; bench/metric.py measures it)
DEFAULT_SMOOTH = 0.03
#: largest smoothing accepted (periods): wider, the filter blurs the cycle itself away
MAX_SMOOTH = 0.5
#: the rate of change of :func:`time_scale` is a central difference over +- this (seconds)
VELOCITY_SPAN_S = 1.0 / 30.0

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
    that the role finder does not know (``--joint-map``, used by 'bones'); smooth: standard deviation of the
    Gaussian low-pass applied before resampling, as a fraction of the motion's
    :func:`time_scale` (periods), 0 = none (the curve samples the frames as they are).
    """

    samples: int = DEFAULT_SAMPLES
    channels: str = DEFAULT_CHANNELS
    root_weight: float = 1.0
    heading_weight: float = DEFAULT_HEADING_WEIGHT
    route_weight: float = DEFAULT_ROUTE_WEIGHT
    features: str = DEFAULT_FEATURES
    joint_map: tuple[tuple[str, str], ...] = ()
    smooth: float = DEFAULT_SMOOTH

    def __post_init__(self):
        if int(self.samples) < MIN_SAMPLES:
            raise MocapError(f"samples must be at least {MIN_SAMPLES}, not {self.samples}")
        if self.channels not in CHANNELS:
            raise MocapError(f"unknown channel selection {self.channels!r} (known: "
                             f"{', '.join(CHANNELS)})")
        w = float(self.root_weight)
        if not (np.isfinite(w) and w > 0):
            raise MocapError(f"root_weight must be positive, not {self.root_weight}")
        hw = float(self.heading_weight)
        if not (np.isfinite(hw) and hw >= 0):
            raise MocapError(f"heading_weight must be 0 or positive, not {self.heading_weight}")
        if self.features not in FEATURES:
            raise MocapError(f"unknown joint features {self.features!r} (known: "
                             f"{', '.join(FEATURES)})")
        rw = float(self.route_weight)
        if not (np.isfinite(rw) and rw >= 0):
            raise MocapError(f"route_weight must be 0 or positive, not {self.route_weight}")
        sm = float(self.smooth)
        if not (np.isfinite(sm) and 0 <= sm <= MAX_SMOOTH):
            raise MocapError(f"smooth must be between 0 and {MAX_SMOOTH:g} periods, not "
                             f"{self.smooth}")
        object.__setattr__(self, "smooth", sm + 0.0)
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
    # the root has no parent: its local translation is its world position
    return ground_path(motion, local_translations(motion, 0), heading(motion)[0])


def ground_path(motion, position: np.ndarray, heading0: float) -> np.ndarray:
    """(F, ROUTE_DIMS) a point's path (F, 3) on the ground from its first frame, turned by
    minus ``heading0`` radians, in the motion's skeleton heights (:func:`route`)."""
    height = skeleton_height(motion.skeleton)
    if not (np.isfinite(height) and height > 0):
        raise MocapError("the skeleton has no height to measure its route by",
                         motion.source or None)
    a, b = (UP + 1) % 3, (UP + 2) % 3        # forward at heading 0, and the way it turns to
    da, db = position[:, a] - position[0, a], position[:, b] - position[0, b]
    c, s = np.cos(heading0), np.sin(heading0)
    return np.column_stack([c * da + s * db, c * db - s * da]) / height


def time_scale(motion) -> float:
    """The motion's own time scale, in frames (> 0): its RMS period 2 pi |x|_rms / |x'|_rms.

    x: the joints' angles (radians, continuous Euler triples, the motion's linear trend
    removed), x' their rate of change
    (central differences over +- ``VELOCITY_SPAN_S``, so not one noisy frame).  A sinusoid
    of period T gives T; a gait gives a fraction of its cycle (its harmonics weighted by
    their energy), a jump the pace of its swing.  Unlike a detected gait period it is defined
    for every motion and moves little with the frame rate, the tempo or a light blur (a
    period search jumps between one and two cycles, or finds none, on short takes).
    """
    # the Euler triples nearest frame to frame: a file writing the same rotations otherwise
    # (the other triple, +-360) has the same time scale
    angles = continuous_euler(motion).angles(motion.skeleton.columns("joint_rotation"))
    f = len(angles)
    span = max(1, round(VELOCITY_SPAN_S * motion.fps))
    if angles.shape[1] == 0 or f <= 2 * span:
        return float(max(1, f - 1))
    t = np.arange(f, dtype=np.float64)
    basis = np.column_stack([np.ones(f), t - t.mean()])
    coef, *_ = np.linalg.lstsq(basis, angles, rcond=None)
    spread = np.sqrt(np.mean(np.sum((angles - basis @ coef) ** 2, axis=1)))
    rate = np.sqrt(np.mean(np.sum((angles[2 * span:] - angles[:-2 * span]) ** 2, axis=1))) / (
        2 * span)                                    # radians per frame
    if not (rate > 0 and spread > 0):
        return float(max(1, f - 1))
    return float(min(2 * np.pi * spread / rate, f - 1))


def smoothing_sigma(motion, options: CurveOptions) -> float:
    """Standard deviation (frames) of the low-pass of :func:`motion_curve`: ``smooth`` times
    the :func:`time_scale`, at least the anti-alias filter of ``samples`` (0 if smooth = 0)."""
    if options.smooth <= 0:
        return 0.0
    return max(options.smooth * time_scale(motion),
               antialias_sigma(motion.n_frames, options.samples))


def motion_curve(motion, options: CurveOptions) -> np.ndarray:
    """(M+1, n) radians: the motion's selected angle channels, unwrapped, time-rescaled (with
    ``features`` 'rotvec' the joints' rotation vectors replace their Euler channels; with
    'bones' the body's bone directions replace every angle channel); with
    ``heading_weight`` > 0 the weighted :func:`heading` is the next column; with
    ``route_weight`` > 0 the (unweighted) :func:`route` fills the last ``ROUTE_DIMS``.
    Every column is low-passed by :func:`smoothing_sigma` before it is resampled."""
    if motion.n_frames < MIN_FRAMES:
        raise MocapError(f"has {motion.n_frames} frame(s); a curve needs at least {MIN_FRAMES}",
                         motion.source or None)
    if options.features == "bones":
        body = _body_columns(motion, options)
        return resample(lowpass(body, smoothing_sigma(motion, options)), options.samples)
    cols = channel_columns(motion.skeleton, options.channels)
    if len(cols) == 0:
        raise MocapError(f"no angle channels to compare (channels={options.channels!r})",
                         motion.source or None)
    if options.features == "rotvec":
        angles = joint_rotation_vectors(motion)
        if options.channels == "rotations":
            root = motion.angles(motion.skeleton.columns("root_rotation"))
            angles = np.column_stack([options.root_weight * root, angles])
    else:
        angles = continuous_euler(motion).angles(cols)
        if options.channels == "rotations" and options.root_weight != 1.0:
            root = np.isin(cols, motion.skeleton.columns("root_rotation"))
            angles[:, root] *= options.root_weight
    if options.heading_weight > 0:
        angles = np.column_stack([angles, options.heading_weight * heading(motion)])
    if options.route_weight > 0:
        angles = np.column_stack([angles, route(motion)])
    return resample(lowpass(angles, smoothing_sigma(motion, options)), options.samples)


def _body_columns(motion, options: CurveOptions) -> np.ndarray:
    """(F, n) the 'bones' columns: bone directions, weighted body heading, body route."""
    roles = find_roles(motion.skeleton, JointMap(options.joint_map))
    body = bone_directions(motion, roles)
    cols = [body.directions]
    if options.heading_weight > 0:
        cols.append(options.heading_weight * body.heading[:, None])
    if options.route_weight > 0:
        cols.append(ground_path(motion, body.pelvis, body.heading[0]))
    return np.column_stack(cols)


def curve_columns(skeleton, translation_scale: float | None = None) -> np.ndarray:
    """Frame columns (ascending) that make the curve: rotations, plus root translation if scaled."""
    groups = ["root_rotation", "joint_rotation"]
    if translation_scale is not None:
        groups.append("root_translation")
    return skeleton.columns(*groups)


def _column_scales(skeleton, cols: np.ndarray, translation_scale: float | None) -> np.ndarray:
    """Per curve column: 1 for rotations, ``translation_scale`` for positions."""
    if translation_scale is not None and not (np.isfinite(translation_scale)
                                              and translation_scale > 0):
        raise ValueError(f"translation_scale must be positive, got {translation_scale}")
    kinds = [skeleton.channels[c].kind for c in cols]
    return np.array([translation_scale if k == "position" else 1.0 for k in kinds])


def _is_rotation(skeleton, cols: np.ndarray) -> np.ndarray:
    return np.array([skeleton.channels[c].kind == "rotation" for c in cols], dtype=bool)


def channel_curve(motion, translation_scale: float | None = None) -> np.ndarray:
    """(F, n) curve of a Motion: radians (unwrapped) and, if scaled, root translation / scale.

    The F frames are the points of an open curve with M = F - 1 segments, or of a closed curve
    with M = F segments (the loop closes from the last frame to the first).
    """
    sk = motion.skeleton
    cols = curve_columns(sk, translation_scale)
    scales = _column_scales(sk, cols, translation_scale)
    rot = _is_rotation(sk, cols)
    out = np.empty((motion.n_frames, len(cols)))
    out[:, rot] = motion.angles(cols[rot])
    out[:, ~rot] = motion.frames[:, cols[~rot]] / scales[~rot]
    return out


def curve_to_motion(curve: np.ndarray, motion, n_frames: int | None = None,
                    closed: bool = False, translation_scale: float | None = None,
                    kind: str = "linear", frame_time: float | None = None):
    """A Motion like ``motion`` whose curve columns hold ``curve`` resampled to ``n_frames``.

    curve: (N, n) in the layout of :func:`channel_curve` (same ``translation_scale``);
    open: its points span [0, 1] and map to frames 0..n_frames-1 (first and last kept);
    closed: its N points go round the circle and frame j is at t = j / n_frames (frame
    n_frames would repeat frame 0).  Columns outside the curve (e.g. root translation when not
    scaled) are resampled linearly from ``motion`` on the same time grid.  n_frames defaults
    to N; frame_time defaults to ``motion.frame_time``.  Angles are written unwrapped, in the
    file's unit.
    """
    sk = motion.skeleton
    c = np.asarray(curve, dtype=np.float64)
    cols = curve_columns(sk, translation_scale)
    if c.ndim != 2 or c.shape[1] != len(cols):
        raise ValueError(f"curve must be (N, {len(cols)}), got {c.shape}")
    n_frames = len(c) if n_frames is None else int(n_frames)
    if n_frames < 1:
        raise ValueError(f"n_frames must be positive, got {n_frames}")
    t = sample_times(n_frames, closed) if n_frames > 1 else np.zeros(1)
    values = evaluate(c, t, closed, kind)
    src_t = sample_times(motion.n_frames, closed) if motion.n_frames > 1 else np.zeros(1)
    frames = np.empty((n_frames, sk.n_channels))
    for j in range(sk.n_channels):
        frames[:, j] = np.interp(t, src_t, motion.frames[:, j])
    scales = _column_scales(sk, cols, translation_scale)
    is_rot = _is_rotation(sk, cols)
    rot_values = values[:, is_rot]
    if sk.angle_unit == "deg":
        rot_values = np.rad2deg(rot_values)
    frames[:, cols[is_rot]] = rot_values
    frames[:, cols[~is_rot]] = values[:, ~is_rot] * scales[~is_rot]
    return motion.with_frames(frames, frame_time=frame_time)
