"""Convention-free joint features: each joint's rotation relative to its parent, as a rotation vector.

A joint's Euler channels depend on the file's conventions (ASF: the bone's ``axis`` C, which each
subject's calibration sets differently; BVH: the channel order), so the same physical pose has
different channel values in two files.  The local rotation relative to the parent in the bind
(rest) frame does not: L = C E C^-1 for ASF, the channel rotation E itself for BVH (C = I), as
:func:`mocapgeo.body.kinematics.local_rotations` computes it.  Its rotation vector (axis
times angle, radians, in the parent's rest frame) is the feature:

    feature_joints(skeleton) -> [joint index]        non-root joints with rotation channels
    feature_names(skeleton, joints) -> ['lfemur.x', ...]   3 per joint
    rotation_vectors(rotations) -> (F, 3)            continuous in time (consistent quaternion sign)
    joint_rotation_vectors(motion, joints) -> (F, 3 J)   the features of a motion
    joint_channels(local, euler, axis, reference) -> (F, 3) the inverse: channel values of L

For a rotation about one axis with C = I the feature is that axis' Euler angle (to first
order for small rotations about several axes); for a 1-dof joint the vector stays on the
joint's fixed axis and its length is the channel's angle, so such a joint weighs exactly as its
Euler channel does in a distance.

Invariant to the axis C and the Euler order, not to the rest pose: a rig whose bind pose puts
a bone elsewhere (MotionBuilder's BVH of CMU hangs the thighs straight down, the ASF has them
20 degrees out) has other local rotations for the same world motion.  Continuity holds while a
joint's rotation stays below 2 pi from the identity along its path (any real joint).
"""

from __future__ import annotations

import warnings

import numpy as np
from scipy.spatial.transform import Rotation

from mocapgeo.body.model import Motion, Skeleton

#: names of the three rotation-vector components of a joint
COMPONENTS = ("x", "y", "z")
#: |vector part| of a quaternion below which the rotation vector uses its small-angle form
SMALL_VECTOR = 1e-12


def feature_joints(skeleton: Skeleton) -> list[int]:
    """Indices of the non-root joints that have rotation channels (the featured joints)."""
    return [i for i, j in enumerate(skeleton.joints) if i > 0 and any(
        skeleton.channels[c].kind == "rotation" for c in j.channels)]


def feature_names(skeleton: Skeleton, joints: list[int] | None = None) -> list[str]:
    """Column names of :func:`joint_rotation_vectors`: ``<joint>.x``, ``.y``, ``.z`` per joint."""
    joints = feature_joints(skeleton) if joints is None else joints
    return [f"{skeleton.joints[i].name}.{a}" for i in joints for a in COMPONENTS]


def _continuous_quaternions(rotations: Rotation) -> np.ndarray:
    """(F, 4) quaternions (x, y, z, w) of ``rotations``, signs chosen so that consecutive ones
    point the same way (q_k . q_(k-1) >= 0), the first with w >= 0."""
    q = rotations.as_quat().reshape(-1, 4)
    if not len(q):
        return q
    flips = np.ones(len(q))
    flips[0] = -1.0 if q[0, 3] < 0 else 1.0
    flips[1:] = np.where(np.einsum("ij,ij->i", q[1:], q[:-1]) < 0, -1.0, 1.0)
    return q * np.cumprod(flips)[:, None]


def rotation_vectors(rotations: Rotation) -> np.ndarray:
    """(F, 3) radians: rotation vectors of a time series of F rotations, continuous in time.

    The quaternion sign is kept consistent frame to frame (:func:`_continuous_quaternions`), so
    a joint turning through 180 degrees gives angles past pi instead of a jump to -pi; the
    vector's length is 2 atan2(|v|, w) in [0, 2 pi] (v, w: the quaternion's vector and scalar).
    """
    q = _continuous_quaternions(rotations)
    v, w = q[:, :3], q[:, 3]
    s = np.linalg.norm(v, axis=1)
    small = s < SMALL_VECTOR
    scale = np.where(small, 2.0 / np.where(small, w, 1.0),
                     2.0 * np.arctan2(s, w) / np.where(small, 1.0, s))
    return v * scale[:, None]


def joint_rotation_vectors(motion: Motion, joints: list[int] | None = None) -> np.ndarray:
    """(F, 3 J) radians: each joint's local rotation relative to its parent (L = C E C^-1) as a
    continuous rotation vector, joint after joint in the order of ``joints`` (default
    :func:`feature_joints`); column names from :func:`feature_names`."""
    from mocapgeo.body.kinematics import local_rotations

    joints = feature_joints(motion.skeleton) if joints is None else joints
    if not joints:
        return np.zeros((motion.n_frames, 0))
    return np.concatenate([rotation_vectors(local_rotations(motion, j)) for j in joints],
                          axis=1)


def _alternative(angles: np.ndarray, euler: str) -> np.ndarray:
    """The other Euler triple of the same rotations: (a + pi, pi - b, c + pi) for three
    distinct axes (Tait-Bryan), (a + pi, -b, c + pi) for repeated ones (proper Euler)."""
    alt = angles + np.array([np.pi, 0.0, np.pi])
    alt[:, 1] = (np.pi - angles[:, 1]) if len(set(euler.lower())) == 3 else -angles[:, 1]
    return alt


def _wrap(a: np.ndarray) -> np.ndarray:
    """Angles mapped to [-pi, pi)."""
    return (a + np.pi) % (2.0 * np.pi) - np.pi


def joint_channels(local: Rotation, euler: str, axis: np.ndarray | None = None,
                 reference: np.ndarray | None = None) -> np.ndarray:
    """(F, 3) radians: the Euler channel values E of a 3-dof joint with ``axis`` C (3, 3) whose
    local rotations are ``local`` (F,): E = C^-1 L C decomposed in the scipy sequence ``euler``.

    Of the two Euler triples of each rotation (and their 2 pi shifts) the one nearest to
    ``reference`` (F, 3) radians is returned; without it, the one nearest to the previous frame,
    so that the channels are continuous in time.  Inverse of
    :func:`mocapgeo.body.kinematics.local_rotations` for 3-dof joints.
    """
    if len(euler) != 3:
        raise ValueError(f"joint_channels needs a 3-axis sequence, not {euler!r}")
    e = local
    if axis is not None and not np.array_equal(axis, np.eye(3)):
        c = Rotation.from_matrix(axis)
        e = c.inv() * local * c
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # gimbal lock: either triple is exact
        first = e.as_euler(euler).reshape(-1, 3)
    second = _alternative(first, euler)
    if reference is not None:
        ref = np.asarray(reference, dtype=np.float64).reshape(first.shape)
        d1, d2 = _wrap(first - ref), _wrap(second - ref)
        pick = np.sum(d2 ** 2, axis=1) < np.sum(d1 ** 2, axis=1)
        return ref + np.where(pick[:, None], d2, d1)
    out = np.empty_like(first)
    prev = None
    for k in range(len(first)):
        if prev is None:
            out[k] = first[k]
        else:
            d1, d2 = _wrap(first[k] - prev), _wrap(second[k] - prev)
            out[k] = prev + (d2 if np.sum(d2 ** 2) < np.sum(d1 ** 2) else d1)
        prev = out[k]
    return out
