"""Euler channels that depend on the rotations only: one continuous chart of each joint's path.

    continuous_euler(motion) -> Motion       the same poses; every joint's triples continuous
    reexpress(motion, flips, turns) -> Motion   the same poses written with other triples (tests)

A file may write one rotation as several Euler triples: (a, b, c), (a + 180, 180 - b, c + 180)
(three distinct axes; (a + 180, -b, c + 180) for repeated ones) and any of them +- 360 per
angle.  Files from some pipelines switch between them from frame to frame.  Loops, blends and
means work on curves of channel values, so they must not see the choice: each works on
:func:`continuous_euler` of its inputs, whose channels are a function of the joints' rotations
alone.  On the first frame every joint's triple is scipy's principal one (angles in
(-180, 180], the middle one in [-90, 90] for distinct axes); on every later frame it is the
equivalent triple nearest to the previous frame's (:func:`mocapgeo.body.features.joint_channels`),
so the channels are continuous in time, as other tools need to interpolate them.  A file that
is already continuous keeps its values (shifted by whole turns where its first frame is not
principal), so its loops, blends and distances are unchanged; a file that flips gets the path
its rotations take.  Joints of 1 or 2 rotation channels (ASF) can only be rewritten by whole
turns: their first frame is wrapped to (-180, 180] and the rest unwrapped.

Why a chart of the rotations and not quaternions or rotation vectors: the geometry (SRV curves,
closure, warps) works on curves in R^n; a continuous Euler chart is such a curve, differs from
the file's own values only where those jump, and keeps every result on continuous files
(all of CMU) as it was; a rotation-vector chart would change every channel's scale and
coupling, and with them every threshold measured on CMU.  Near gimbal lock (middle angle
+- 90 degrees) a chart is stretched whatever its branch; the nearest-triple rule still keeps it
continuous there.
"""

from __future__ import annotations

import numpy as np

from mocapgeo.body.model import Motion


def _rotation_columns(skeleton, joint) -> list[int]:
    return [c for c in joint.channels if skeleton.channels[c].kind == "rotation"]


def _wrap(a: np.ndarray) -> np.ndarray:
    """Angles mapped to (-pi, pi]."""
    return np.pi - (np.pi - a) % (2.0 * np.pi)


def continuous_euler(motion: Motion) -> Motion:
    """The same poses with every joint's Euler triples continuous in time and determined by
    its rotations (module docstring).  World positions are those of ``motion`` to rounding."""
    import warnings

    from scipy.spatial.transform import Rotation

    from mocapgeo.body.features import _alternative

    sk = motion.skeleton
    if motion.n_frames == 0:
        return motion
    degrees = sk.angle_unit == "deg"
    frames = np.array(motion.frames)
    triples, firsts, seconds = [], [], []
    for j in sk.joints:
        cols = _rotation_columns(sk, j)
        if not cols:
            continue
        rad = np.deg2rad(frames[:, cols]) if degrees else frames[:, cols]
        if len(cols) == 3:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", UserWarning)  # gimbal lock: either is exact
                first = Rotation.from_euler(j.euler, rad).as_euler(j.euler)
            triples.append(cols)
            firsts.append(first)
            seconds.append(_alternative(first, j.euler))
        else:
            turns = np.round((_wrap(rad[0]) - rad[0]) / (2.0 * np.pi))   # whole turns only
            values = np.unwrap(rad + 2.0 * np.pi * turns, axis=0)
            frames[:, cols] = np.rad2deg(values) if degrees else values
    if triples:
        first, second = np.stack(firsts, axis=1), np.stack(seconds, axis=1)  # (F, J3, 3)
        out = np.empty_like(first)
        out[0] = first[0]
        for k in range(1, len(first)):
            d1 = _wrap(first[k] - out[k - 1])
            d2 = _wrap(second[k] - out[k - 1])
            pick = (np.sum(d2 ** 2, axis=1) < np.sum(d1 ** 2, axis=1))[:, None]
            out[k] = out[k - 1] + np.where(pick, d2, d1)
        for n, cols in enumerate(triples):
            frames[:, cols] = np.rad2deg(out[:, n]) if degrees else out[:, n]
    return motion.with_frames(frames)


def reexpress(motion: Motion, flips: np.ndarray, turns: np.ndarray) -> Motion:
    """The same poses written with other Euler triples.

    flips: (F, J) bool, a joint's 3-channel triple on a frame replaced by its alternative
    (a + 180, 180 - b, c + 180) (repeated axes: (a + 180, -b, c + 180)); turns: (F, C) int,
    whole turns (+-360 degrees) added to each rotation column (position columns ignored).
    """
    sk = motion.skeleton
    half = 180.0 if sk.angle_unit == "deg" else np.pi
    frames = np.array(motion.frames)
    flips = np.asarray(flips, dtype=bool)
    for i, j in enumerate(sk.joints):
        cols = _rotation_columns(sk, j)
        if len(cols) != 3:
            continue
        rows = flips[:, i]
        a, b, c = (frames[rows, k] for k in cols)
        distinct = len(set(j.euler.lower())) == 3
        frames[rows, cols[0]] = a + half
        frames[rows, cols[1]] = (half - b) if distinct else -b
        frames[rows, cols[2]] = c + half
    rot = sk.rotation_columns()
    frames[:, rot] += 2.0 * half * np.asarray(turns)[:, rot]
    return motion.with_frames(frames)


#: a 3-channel joint whose middle Euler angle comes this close (radians) to gimbal lock
#: (+-90 degrees for distinct axes, 0 or 180 for repeated ones) is curved by its rotation
#: vector instead (:class:`RotationChart`)
GIMBAL_MARGIN = np.deg2rad(25.0)
#: rotation-vector chart values are kept to this many decimals (radians): a joint that does
#: not move has a chart of exact zeros, not of rounding noise
CHART_DECIMALS = 12


class RotationChart:
    """Rotation vectors for the joints whose Euler chart is stretched over a clip.

    Near gimbal lock a small turn of a joint is a large change of two of its Euler angles, so
    a correction spread over its channels (a loop's closure) turns it far.  For each such
    joint (non-root, 3 rotation channels, middle angle within ``GIMBAL_MARGIN`` of the lock
    on some frame of the clip) the chart replaces its three channels by the rotation vector of
    E_ref^-1 E (E: the channel rotation, E_ref: its mean over the clip), radians, continuous
    while the joint stays within 180 degrees of its mean; :meth:`decode` goes back to the
    Euler triples nearest given ones.  Both depend on the rotations only.

    joints: [(positions of the joint's 3 channels among ``columns``, Euler sequence,
    E_ref)]; columns: the frame columns the curve holds (radians), in curve order.
    """

    def __init__(self, clip: Motion, columns):
        from scipy.spatial.transform import Rotation

        sk = clip.skeleton
        columns = [int(c) for c in columns]
        where = {c: k for k, c in enumerate(columns)}
        degrees = sk.angle_unit == "deg"
        self.joints = []
        for i, j in enumerate(sk.joints):
            cols = _rotation_columns(sk, j)
            if i == 0 or len(cols) != 3 or not all(c in where for c in cols):
                continue
            rad = np.deg2rad(clip.frames[:, cols]) if degrees else clip.frames[:, cols]
            rot = Rotation.from_euler(j.euler, rad)
            with np.errstate(all="ignore"):
                import warnings

                with warnings.catch_warnings():
                    warnings.simplefilter("ignore", UserWarning)
                    middle = rot.as_euler(j.euler)[:, 1]
            lock = np.pi / 2 if len(set(j.euler.lower())) == 3 else 0.0
            near = (np.abs(np.abs(middle) - lock) if lock else
                    np.minimum(np.abs(middle), np.pi - np.abs(middle)))
            if np.min(near) < GIMBAL_MARGIN:
                self.joints.append(([where[c] for c in cols], j.euler, rot.mean()))

    def __bool__(self) -> bool:
        return bool(self.joints)

    def encode(self, angles: np.ndarray) -> np.ndarray:
        """(F, k) radians of the columns -> the same with the charted joints' rotation vectors."""
        from scipy.spatial.transform import Rotation

        out = np.array(angles, dtype=np.float64, copy=True)
        for pos, euler, ref in self.joints:
            v = (ref.inv() * Rotation.from_euler(euler, angles[:, pos])).as_rotvec()
            out[:, pos] = np.round(v, CHART_DECIMALS)
        return out

    def decode(self, values: np.ndarray, near: np.ndarray) -> np.ndarray:
        """(F, k) chart values -> radians, each charted joint's triple the one nearest to
        ``near`` (F, k) radians (the clip's own values, for continuity)."""
        from scipy.spatial.transform import Rotation

        from mocapgeo.body.features import joint_channels

        out = np.array(values, dtype=np.float64, copy=True)
        for pos, euler, ref in self.joints:
            rot = ref * Rotation.from_rotvec(values[:, pos])
            out[:, pos] = joint_channels(rot, euler, reference=near[:, pos])
        return out
