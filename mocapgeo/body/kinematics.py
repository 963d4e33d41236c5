"""Forward kinematics: the paper's map W (eq. 1), with scipy Rotation, vectorized over frames and
over the joints of one depth (a level of the hierarchy at a time)."""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from mocapgeo.body.model import Motion, Skeleton

_AXIS = {"x": 0, "y": 1, "z": 2}
_EYE = np.eye(3)
#: the world frame's vertical axis (index of x, y, z): ASF/AMC and BVH files are y-up ...
UP = 1
#: ... and its ground plane's two horizontal axes (x, z)
GROUND = (0, 2)


def local_rotations(motion: Motion, joint: int) -> Rotation:
    """(F,) rotations C E C^-1 of one joint relative to its parent's frame."""
    return local_rotation_stack(motion, [joint])


def local_rotation_stack(motion: Motion, joints) -> Rotation:
    """(n F,) rotations C E C^-1 of n ``joints`` relative to their parents, joint-major (the
    F frames of the first joint, then of the second, ...).

    One scipy call per kind of joint (Euler sequence, axis or none): the same bits as a call
    per joint, since scipy works rotation by rotation.
    """
    sk = motion.skeleton
    F = motion.n_frames
    groups: dict[tuple[str, bool], list[int]] = {}   # (euler, has an axis) -> slots in joints
    cols: list[list[int]] = []
    for k, i in enumerate(joints):
        j = sk.joints[i]
        cols.append([c for c in j.channels if sk.channels[c].kind == "rotation"])
        key = (j.euler, not np.array_equal(j.axis, _EYE)) if cols[-1] else ("", False)
        groups.setdefault(key, []).append(k)
    parts = []
    for (euler, has_axis), members in groups.items():
        n = len(members)
        if not euler:
            parts.append(Rotation.identity(n * F))
            continue
        picked = np.asarray([cols[k] for k in members], dtype=np.intp)       # (n, m)
        angles = motion.frames[:, picked.ravel()].reshape(F, n, -1)
        e = Rotation.from_euler(euler, angles.transpose(1, 0, 2).reshape(n * F, -1),
                                degrees=sk.angle_unit == "deg")
        if has_axis:
            c = Rotation.from_matrix(np.stack([sk.joints[joints[k]].axis for k in members]))
            c = c[np.repeat(np.arange(n), F)]
            e = c * e * c.inv()
        parts.append(e)
    if len(parts) == 1:                                  # one group: already in slot order
        return parts[0]
    return Rotation.concatenate(parts)[_gather(list(groups.values()), F)]


def _gather(groups: list[list[int]], F: int) -> np.ndarray:
    """Rows that put stacks laid out group by group (F rows per member) back in slot order."""
    slots = np.concatenate([np.asarray(g, dtype=np.intp) for g in groups])
    where = np.empty(len(slots), dtype=np.intp)
    where[slots] = np.arange(len(slots))
    return (where[:, None] * F + np.arange(F)).ravel()


def local_translations(motion: Motion, joint: int) -> np.ndarray:
    """(F, 3) one joint's offset from its parent, in the parent's frame and the file's length
    unit: the rest offset with each position channel replacing its component.  For the root
    (no parent) this is its world position."""
    return _local_translations(motion, [joint])


def _local_translations(motion: Motion, joints) -> np.ndarray:
    """(n F, 3) :func:`local_translations` of n ``joints``, joint-major."""
    sk = motion.skeleton
    F = motion.n_frames
    t = np.repeat(np.stack([sk.joints[i].offset for i in joints]), F, axis=0)
    for k, i in enumerate(joints):
        for c in sk.joints[i].channels:
            ch = sk.channels[c]
            if ch.kind == "position":
                t[k * F:(k + 1) * F, _AXIS[ch.axis]] = motion.frames[:, c]
    return t


def _levels(skeleton: Skeleton) -> list[np.ndarray]:
    """Joint indices by depth, the root's level first: a level's parents are all in the one
    before it."""
    depth = np.zeros(len(skeleton.joints), dtype=np.intp)
    for i, j in enumerate(skeleton.joints):
        if j.parent >= 0:
            depth[i] = depth[j.parent] + 1
    order = np.argsort(depth, kind="stable")
    return np.split(order, np.cumsum(np.bincount(depth))[:-1])


def _world(motion: Motion) -> tuple[list[np.ndarray], list[Rotation], np.ndarray]:
    """(levels, world rotations of each level (n F,) joint-major, (F, J, 3) positions).

    A level at a time: its local rotations and translations in one go, composed with the
    world rotations of the parents (the level before)."""
    sk = motion.skeleton
    F, J = motion.n_frames, len(sk.joints)
    parent = np.asarray([j.parent for j in sk.joints], dtype=np.intp)
    slot = np.zeros(J, dtype=np.intp)                   # a joint's place in its level
    pos = np.empty((F, J, 3))
    levels = _levels(sk)
    worlds: list[Rotation] = []
    for level in levels:
        n = len(level)
        local = local_rotation_stack(motion, level)
        t = _local_translations(motion, level)
        if not worlds:
            world = local
            pos[:, level] = t.reshape(n, F, 3).transpose(1, 0, 2)
        else:
            rows = (slot[parent[level]][:, None] * F + np.arange(F)).ravel()
            pr = worlds[-1][rows]
            moved = _apply(pr, t, F).reshape(n, F, 3).transpose(1, 0, 2)
            pos[:, level] = pos[:, parent[level]] + moved
            world = pr * local
        slot[level] = np.arange(n)
        worlds.append(world)
    return levels, worlds, pos


def _apply(rot: Rotation, vectors: np.ndarray, F: int) -> np.ndarray:
    """(N, 3) ``rot`` (N,) applied to ``vectors`` (N, 3), N = n F: the bits of one scipy call
    per joint (scipy turns a lone rotation into its matrix, a stack it applies otherwise)."""
    if F == 1:
        return (rot.as_matrix() @ vectors[:, :, None])[..., 0]
    return rot.apply(vectors)


def world_transforms(motion: Motion) -> tuple[Rotation, np.ndarray]:
    """World rotations and positions of every joint.

    Returns (R, P): R a list-like of J Rotation stacks of length F, P (F, J, 3) positions in the
    file's length unit.  Position channels replace the matching component of the rest offset.
    """
    levels, worlds, pos = _world(motion)
    F = motion.n_frames
    rots: list[Rotation] = [None] * len(motion.skeleton.joints)
    for level, world in zip(levels, worlds):
        for k, i in enumerate(level.tolist()):
            rots[i] = world[k * F:(k + 1) * F]
    return rots, pos


def point_names(skeleton: Skeleton) -> list[str]:
    """Names of the points :func:`world_positions` returns: joints, then ``<joint>/end`` sites."""
    return skeleton.names + [f"{j.name}/end" for j in skeleton.joints if j.end_site is not None]


def world_positions(motion: Motion, end_sites: bool = True) -> np.ndarray:
    """(F, P, 3) world positions of every joint (and end site), in the file's length unit."""
    levels, worlds, pos = _world(motion)
    joints = motion.skeleton.joints
    if not end_sites or all(j.end_site is None for j in joints):
        return pos
    F = motion.n_frames
    ends = np.empty((F, len(joints), 3))
    for level, world in zip(levels, worlds):
        have = [k for k, i in enumerate(level.tolist()) if joints[i].end_site is not None]
        if not have:
            continue
        rows = (np.asarray(have, dtype=np.intp)[:, None] * F + np.arange(F)).ravel()
        sites = np.repeat(np.stack([joints[level[k]].end_site for k in have]), F, axis=0)
        moved = _apply(world[rows], sites, F).reshape(len(have), F, 3).transpose(1, 0, 2)
        ends[:, level[have]] = pos[:, level[have]] + moved
    keep = [i for i, j in enumerate(joints) if j.end_site is not None]
    return np.concatenate([pos, ends[:, keep]], axis=1)


def skeleton_height(skeleton: Skeleton) -> float:
    """Vertical extent (y, the up axis of ASF and BVH) of the rest pose, in length units."""
    rest = np.zeros((1, skeleton.n_channels))
    m = Motion(skeleton, rest, 1.0)
    p = world_positions(m)[0]
    # rest pose: position channels at zero put the root at the origin
    return float(np.ptp(p[:, 1])) or float(np.ptp(p, axis=0).max())
