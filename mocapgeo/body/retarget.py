"""Retargeting by roles: a motion of one rig played on another rig's skeleton.

    retarget(motion, skeleton, source_map, target_map) -> Motion   on ``skeleton``

Both rigs need :data:`mocapgeo.body.roles.REQUIRED` (else a one-line MocapError naming the
missing roles).  Every role joint of the target gets the world rotation that points its
outgoing segments (:data:`OUTGOING`: the pelvis to the spine and hips, the spine to the head
and shoulders, a knee to its ankle, ...) along the source's segments on each frame, found by
forward kinematics of the source, so neither rig's rest pose nor its Euler conventions enter:

    W_t(a) = swing(W_s(a) S_a) * W_s(a) S_a      (one outgoing segment: twist from the source)
    W_t(a) = argmin sum_k |W d_t,k - d_s,k(t)|^2    (two or more: the best rotation, Kabsch)

with S_a the rotation turning the target's rest directions of those segments onto the source's
and swing the smallest rotation that then turns the segment exactly onto the source's.  A joint
with no outgoing segment (a wrist, the head, an ankle without toes) takes the source joint's
world rotation turned by S_a of its parent.  Joints without a role keep their rest rotation
(the chain between two role joints moves rigidly).  The root's position is the source pelvis'
path scaled by the ratio of the skeletons' heights.  Channels are written as the Euler triples
nearest the previous frame's; joints of 1 or 2 rotation channels (ASF) keep the part of the
rotation their axes can express (the twist about a single axis; two of three Euler angles).
"""

from __future__ import annotations

import warnings

import numpy as np
from scipy.spatial.transform import Rotation

from mocapgeo.body.model import Motion, Skeleton

#: each role's outgoing segments (to roles): the first is aimed exactly, the two after it give
#: the turn about it (their left-right axis); the pelvis aims its hips' axis exactly, as the
#: hips are rigid with it in every rig, and turns about it towards the spine
OUTGOING = {
    "pelvis": ("spine", "left_hip", "right_hip"),
    "spine": ("neck", "left_shoulder", "right_shoulder"),
    "neck": ("head",),
    **{f"{s}_{a}": (f"{s}_{b}",) for s in ("left", "right") for a, b in (
        ("hip", "knee"), ("knee", "ankle"), ("ankle", "toe"), ("shoulder", "elbow"),
        ("elbow", "wrist"))},
}
_AXES = "xyz"


def _rest_positions(skeleton: Skeleton) -> np.ndarray:
    from mocapgeo.body.kinematics import world_positions

    rest = Motion(skeleton, np.zeros((1, skeleton.n_channels)), 1.0)
    return world_positions(rest, end_sites=False)[0]


def _unit(v: np.ndarray) -> np.ndarray:
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    return v / np.where(n > 0, n, 1.0)


def _swing(a: np.ndarray, b: np.ndarray) -> Rotation:
    """(F,) smallest rotations turning unit vectors a (F, 3) onto b (F, 3)."""
    axis = np.cross(a, b)
    s = np.linalg.norm(axis, axis=1)
    c = np.einsum("ij,ij->i", a, b)
    angle = np.arctan2(s, c)
    # opposite vectors: any axis normal to a
    normal = np.cross(a, np.where(np.abs(a[:, :1]) < 0.9, [[1.0, 0, 0]], [[0, 1.0, 0]]))
    axis = np.where((s > 1e-12)[:, None], axis, normal)
    return Rotation.from_rotvec(_unit(axis) * angle[:, None])


def _aim(p_rest: np.ndarray, s_rest: np.ndarray, p_now: np.ndarray, s_now: np.ndarray
         ) -> Rotation:
    """(F,) rotations R with R p_rest = p_now exactly (unit vectors; rests (3,), now (F, 3))
    and R s_rest as near s_now as a turn about p_now allows."""
    f = len(p_now)
    r1 = _swing(np.broadcast_to(p_rest, (f, 3)), p_now)
    s1 = r1.apply(s_rest)

    def flat(v):
        return _unit(v - np.einsum("ij,ij->i", v, p_now)[:, None] * p_now)

    a, b = flat(s1), flat(s_now)
    angle = np.arctan2(np.einsum("ij,ij->i", np.cross(a, b), p_now),
                       np.einsum("ij,ij->i", a, b))
    return Rotation.from_rotvec(p_now * angle[:, None]) * r1


def world_targets(motion: Motion, source_roles, skeleton: Skeleton, target_roles
                  ) -> dict[int, Rotation]:
    """{target joint: (F,) world rotations} for the target's role joints (module docstring)."""
    from mocapgeo.body.kinematics import world_transforms

    rots, pos = world_transforms(motion)
    rest_s = _rest_positions(motion.skeleton)
    rest_t = _rest_positions(skeleton)
    js, jt = source_roles.joints, target_roles.joints
    out: dict[int, Rotation] = {}
    align: dict[str, Rotation] = {}
    parent_role = {b: a for a, bs in OUTGOING.items() for b in bs}
    for role in (r for r in target_roles.joints if r in js):
        segs = [b for b in OUTGOING.get(role, ()) if b in js and b in jt]
        if role == "spine" and segs[:1] != ["neck"]:
            segs = ["head"] + segs                       # a rig without a neck
        ws = rots[js[role]]
        if segs:
            ds = _unit(np.stack([rest_s[js[b]] - rest_s[js[role]] for b in segs]))
            dt = _unit(np.stack([rest_t[jt[b]] - rest_t[jt[role]] for b in segs]))
            s_a = (Rotation.align_vectors(ds, dt)[0] if len(segs) > 1
                   else _swing(dt[:1], ds[:1])[0])
            now = _unit(np.stack([pos[:, js[b]] - pos[:, js[role]] for b in segs], axis=1))
            if len(segs) == 3 and role == "pelvis":       # the hips are rigid with the pelvis
                w = _aim(_unit(dt[1] - dt[2]), dt[0], _unit(now[:, 1] - now[:, 2]), now[:, 0])
            elif len(segs) == 3:
                w = _aim(dt[0], _unit(dt[1] - dt[2]), now[:, 0], _unit(now[:, 1] - now[:, 2]))
            else:
                w0 = ws * s_a
                w = _swing(w0.apply(dt[0]), now[:, 0]) * w0
        else:
            s_a = align.get(parent_role.get(role, ""), Rotation.identity())
            w = ws * s_a
        align[role] = s_a
        out[jt[role]] = w
    return out


def _channel_values(local: Rotation, index: int, skeleton: Skeleton) -> np.ndarray:
    """(F, k) radians: the joint's k rotation channels expressing ``local`` (or its part: a
    1-channel joint turns its bone's child as near where ``local`` puts it as its axis allows)."""
    from mocapgeo.body.features import joint_channels

    joint = skeleton.joints[index]
    cols = [c for c in joint.channels if skeleton.channels[c].kind == "rotation"]
    if len(cols) == 3:
        return joint_channels(local, joint.euler, joint.axis)
    c = Rotation.from_matrix(joint.axis)
    e = c.inv() * local * c
    axes = joint.euler
    if len(cols) == 1:
        a = np.zeros(3)
        a[_AXES.index(axes.lower())] = 1.0
        kids = skeleton.children(index)
        bone = np.array(skeleton.joints[kids[0]].offset if kids else joint.end_site)
        if bone.shape != (3,) or np.linalg.norm(np.cross(c.inv().apply(bone), a)) < 1e-9:
            q = e.as_quat()                       # no bone to aim: the twist about the axis
            angle = 2.0 * np.arctan2(q[:, :3] @ a, q[:, 3])
        else:
            d = c.inv().apply(bone)
            d = d - (d @ a) * a
            t = e.apply(d)
            t = t - np.outer(t @ a, a)
            angle = np.arctan2(np.cross(d, t) @ a, t @ d)
        return np.unwrap(angle)[:, None]
    missing = next(x for x in _AXES if x not in axes.lower())
    seq = axes[0] + (missing.upper() if axes.isupper() else missing) + axes[1]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        full = e.as_euler(seq)
    return np.unwrap(full[:, [0, 2]], axis=0)


def retarget(motion: Motion, skeleton: Skeleton, source_map=None, target_map=None) -> Motion:
    """``motion`` played on ``skeleton`` (module docstring); the maps: JointMaps of each rig."""
    from mocapgeo.body.kinematics import local_rotations, local_translations, skeleton_height
    from mocapgeo.body.roles import REQUIRED, find_roles
    from mocapgeo.body.rotations import continuous_euler

    src = find_roles(motion.skeleton, source_map).require(REQUIRED, motion.source or None)
    tgt = find_roles(skeleton, target_map).require(REQUIRED, "the first motion's skeleton")
    targets = world_targets(motion, src, skeleton, tgt)
    f = motion.n_frames
    frames = np.zeros((f, skeleton.n_channels))
    world: list[Rotation] = []
    for i, j in enumerate(skeleton.joints):
        parent = world[j.parent] if j.parent >= 0 else Rotation.identity(f)
        w = targets.get(i)
        if w is None:
            w = parent                                    # rest rotation: rigid with its parent
        local = parent.inv() * w
        cols = [c for c in j.channels if skeleton.channels[c].kind == "rotation"]
        if cols:
            values = _channel_values(local, i, skeleton)
            frames[:, cols] = np.rad2deg(values) if skeleton.angle_unit == "deg" else values
            if len(cols) < 3:                               # what the channels can express
                w = parent * local_rotations(Motion(skeleton, frames, motion.frame_time), i)
        else:
            w = parent
        world.append(w)
    scale = skeleton_height(skeleton) / (skeleton_height(motion.skeleton) or 1.0)
    root = skeleton.joints[0]
    pelvis = local_translations(motion, 0) if src.joints["pelvis"] == 0 else None
    if pelvis is None:
        from mocapgeo.body.kinematics import world_positions

        pelvis = world_positions(motion, end_sites=False)[:, src.joints["pelvis"]]
    for c in root.channels:
        ch = skeleton.channels[c]
        if ch.kind == "position":
            frames[:, c] = scale * pelvis[:, _AXES.index(ch.axis)]
    out = Motion(skeleton, frames, motion.frame_time, motion.source)
    return continuous_euler(out)
