"""Forward kinematics: the paper's map W (eq. 1), vectorized over frames with scipy Rotation."""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from mocapgeo.body.model import Motion, Skeleton

_AXIS = {"x": 0, "y": 1, "z": 2}
#: the world frame's vertical axis (index of x, y, z): ASF/AMC and BVH files are y-up ...
UP = 1
#: ... and its ground plane's two horizontal axes (x, z)
GROUND = (0, 2)


def local_rotations(motion: Motion, joint: int) -> Rotation:
    """(F,) rotations C E C^-1 of one joint relative to its parent's frame."""
    sk = motion.skeleton
    j = sk.joints[joint]
    rot_cols = [c for c in j.channels if sk.channels[c].kind == "rotation"]
    F = motion.n_frames
    if not rot_cols:
        return Rotation.identity(F)
    e = Rotation.from_euler(j.euler, motion.frames[:, rot_cols],
                            degrees=sk.angle_unit == "deg")
    if np.array_equal(j.axis, np.eye(3)):
        return e
    c = Rotation.from_matrix(j.axis)
    return c * e * c.inv()


def local_translations(motion: Motion, joint: int) -> np.ndarray:
    """(F, 3) one joint's offset from its parent, in the parent's frame and the file's length
    unit: the rest offset with each position channel replacing its component.  For the root
    (no parent) this is its world position."""
    sk = motion.skeleton
    j = sk.joints[joint]
    t = np.broadcast_to(j.offset, (motion.n_frames, 3)).copy()
    for c in j.channels:
        ch = sk.channels[c]
        if ch.kind == "position":
            t[:, _AXIS[ch.axis]] = motion.frames[:, c]
    return t


def world_transforms(motion: Motion) -> tuple[Rotation, np.ndarray]:
    """World rotations and positions of every joint.

    Returns (R, P): R a list-like of J Rotation stacks of length F, P (F, J, 3) positions in the
    file's length unit.  Position channels replace the matching component of the rest offset.
    """
    sk = motion.skeleton
    F, J = motion.n_frames, len(sk.joints)
    pos = np.empty((F, J, 3))
    rots: list[Rotation] = []
    for i, j in enumerate(sk.joints):
        t = local_translations(motion, i)
        local = local_rotations(motion, i)
        if j.parent < 0:
            pos[:, i] = t
            rots.append(local)
        else:
            pr = rots[j.parent]
            pos[:, i] = pos[:, j.parent] + pr.apply(t)
            rots.append(pr * local)
    return rots, pos


def point_names(skeleton: Skeleton) -> list[str]:
    """Names of the points :func:`world_positions` returns: joints, then ``<joint>/end`` sites."""
    return skeleton.names + [f"{j.name}/end" for j in skeleton.joints if j.end_site is not None]


def world_positions(motion: Motion, end_sites: bool = True) -> np.ndarray:
    """(F, P, 3) world positions of every joint (and end site), in the file's length unit."""
    rots, pos = world_transforms(motion)
    if not end_sites:
        return pos
    ends = [pos[:, i] + rots[i].apply(np.array(j.end_site))
            for i, j in enumerate(motion.skeleton.joints) if j.end_site is not None]
    if not ends:
        return pos
    return np.concatenate([pos, np.stack(ends, axis=1)], axis=1)


def skeleton_height(skeleton: Skeleton) -> float:
    """Vertical extent (y, the up axis of ASF and BVH) of the rest pose, in length units."""
    rest = np.zeros((1, skeleton.n_channels))
    m = Motion(skeleton, rest, 1.0)
    p = world_positions(m)[0]
    # rest pose: position channels at zero put the root at the origin
    return float(np.ptp(p[:, 1])) or float(np.ptp(p, axis=0).max())
