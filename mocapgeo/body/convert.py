"""Any motion -> its normalised BVH form, with the same joint world positions on every frame.

The normalised form (what :func:`mocapgeo.io.bvh.write_bvh` writes) is read the same way by
every BVH consumer, whatever it does with OFFSETs of joints that carry position channels:

- joints in file order (depth-first); identity axes, intrinsic Euler (upper case), exactly 3
  rotation channels on every joint;
- the root has OFFSET 0 0 0 and Xposition Yposition Zposition (its rest offset folded in);
- a non-root joint's position channels are folded into its OFFSET when constant over the
  motion; when they vary, the joint gets all 3 position channels and OFFSET 0 0 0;
- every leaf has an End Site (a leaf without one continues its incoming bone; see
  :func:`synthetic_end_site`).

Rotation values are copied exactly where the joint already is BVH-like (identity axis; an
extrinsic ASF sequence is the reversed intrinsic one), unwrapped in time when the source is not
BVH.  Otherwise (an ASF ``axis`` C, or an ASF root, which gets heading-first ``ROOT_ORDER``) the
local rotation C E C^-1 is re-expressed as intrinsic Euler angles in an order chosen per joint from
the skeleton alone (:func:`rotation_order`), by an extraction that is exact at gimbal lock and
continuous in time (:func:`euler_angles`).
"""

from __future__ import annotations

from collections import Counter
from itertools import permutations

import numpy as np
from scipy.spatial.transform import Rotation

from mocapgeo.body.kinematics import local_rotation_stack, skeleton_height
from mocapgeo.body.model import Channel, Joint, Motion, Skeleton

#: rotation order of a joint without rotation channels when the skeleton suggests none
DEFAULT_ORDER = "ZXY"
#: length of a synthetic End Site when the leaf's incoming bone has zero length, as a fraction
#: of the skeleton height
END_SITE_FRACTION = 0.05
#: order of a converted (non-BVH) root: heading (y, up), pitch (x), roll (z)
ROOT_ORDER = "YXZ"
#: one turn in degrees: the period of unwrapping angles copied from a non-BVH source
FULL_TURN_DEG = 360.0
_AXES = "XYZ"
_EYE = np.eye(3)
_CYCLIC = {"XYZ", "YZX", "ZXY"}


def _is_identity(m: np.ndarray) -> bool:
    """Whether the (3, 3) ``m`` is exactly the identity."""
    return bool((m == _EYE).all())


def complete_order(axes: str) -> tuple[str, list[int]]:
    """A 3-axis intrinsic order containing ``axes`` (upper case, in order), and their slots.

    Missing axes get angle 0, which leaves the rotation unchanged wherever they are inserted;
    they go in the middle slot, so that the middle angle (the one whose +-90 degrees is gimbal
    lock) is the one that stays near 0.  'ZX' -> ('ZYX', [0, 2]); 'X' -> ('XYZ', [0]).
    """
    if len(axes) == 3:
        return axes, [0, 1, 2]
    missing = [a for a in _AXES if a not in axes]
    if len(axes) == 2:
        return axes[0] + missing[0] + axes[1], [0, 2]
    if len(axes) == 1:
        return axes + "".join(missing), [0]
    return DEFAULT_ORDER, []


def rotation_order(joint: Joint, source_format: str = "bvh") -> str:
    """Intrinsic 3-axis order (e.g. 'ZXY') for a joint that has rotation channels.

    The root of a non-BVH skeleton gets ``ROOT_ORDER`` (heading about the up axis y first, so
    that turning never approaches gimbal lock; ASF roots are extrinsic 'xyz' = intrinsic 'ZYX',
    whose middle angle is the heading).  Other joints with an identity axis keep their own
    sequence (an extrinsic 'xyz' is intrinsic 'ZYX'), completed to 3 axes.  With an
    axis C, each degree of freedom rotates about C e_k; these are assigned to the coordinate
    axes they are closest to (best of the permutations), then completed by
    :func:`complete_order`.  Depends on the skeleton only, so every take of it gets the same.
    """
    if joint.parent < 0 and source_format != "bvh":
        return ROOT_ORDER
    seq = joint.euler.upper()
    if joint.euler.islower():
        seq = seq[::-1]
    if _is_identity(joint.axis):
        return complete_order(seq)[0]
    dirs = [joint.axis[:, _AXES.index(a)] for a in seq]
    best = max(permutations(_AXES, len(seq)),
               key=lambda p: sum(abs(d[_AXES.index(a)]) for d, a in zip(dirs, p)))
    return complete_order("".join(best))[0]


def _wrap(x: np.ndarray) -> np.ndarray:
    return (x + np.pi) % (2 * np.pi) - np.pi


def euler_angles(rot: Rotation, order: str, joints: int = 1) -> np.ndarray:
    """(F, 3) intrinsic Tait-Bryan angles (radians) of the (F,) rotations ``rot``, continuous;
    ``joints`` = n: ``rot`` holds n joints' F frames each, joint-major, and the (n F, 3) angles
    are continuous joint by joint.

    Exact everywhere (the middle angle from a well-conditioned atan2, the first from the last
    column, the third from what remains, so that even at gimbal lock the angles reproduce the
    rotation to rounding).  Continuity: each frame takes whichever of the two solutions
    (a, b, c) and (a + pi, pi - b, c + pi) is closer to the previous frame, then every angle is
    unwrapped along time (the 2 pi shift nearest the previous frame).
    """
    i, j, k = (_AXES.index(a) for a in order)
    s = 1.0 if order in _CYCLIC else -1.0
    r = rot.as_matrix().reshape(-1, 3, 3)
    b = np.arctan2(s * r[:, i, k], np.hypot(r[:, j, k], r[:, k, k]))
    a = np.arctan2(-s * r[:, j, k], r[:, k, k])
    q = (Rotation.from_euler(order[:2], np.column_stack([a, b])).inv() * rot).as_matrix()
    q = q.reshape(-1, 3, 3)
    c = np.arctan2(s * q[:, j, i], q[:, i, i])
    one = np.column_stack([a, b, c]).reshape(joints, -1, 3)
    other = np.column_stack([a + np.pi, np.pi - b, c + np.pi]).reshape(joints, -1, 3)
    if one.shape[1] > 1:
        stay = (_wrap(np.diff(one, axis=1)) ** 2).sum(axis=2)
        switch = (_wrap(other[:, 1:] - one[:, :-1]) ** 2).sum(axis=2)
        flag = np.concatenate([np.zeros((joints, 1), dtype=np.intp),
                               np.cumsum(switch < stay, axis=1) % 2], axis=1).astype(bool)
        one = np.where(flag[..., None], other, one)
    return np.unwrap(_wrap(one), axis=1).reshape(-1, 3)


def synthetic_end_site(skeleton: Skeleton, joint: int, height: float | None = None
                       ) -> np.ndarray:
    """(3,) End Site for a leaf that has none: its incoming bone continued (same vector).

    A leaf whose offset is zero gets ``END_SITE_FRACTION`` of the skeleton height along +y
    (``height``: that height if known, so that many leaves cost one forward kinematics).
    """
    off = skeleton.joints[joint].offset
    if np.any(off != 0):
        return np.array(off)
    if height is None:
        height = skeleton_height(skeleton) or 1.0
    return np.array([0.0, END_SITE_FRACTION * height, 0.0])


def _common_order(orders: list[str | None]) -> str:
    """The most frequent of the joints' ``orders`` (None: a joint without rotations)."""
    counts = Counter(o for o in orders if o is not None)
    return max(sorted(counts), key=counts.get) if counts else DEFAULT_ORDER


def _intrinsic(joint: Joint) -> tuple[str, list[int]]:
    """The joint's own rotation sequence as a 3-axis intrinsic order, and its axes' slots."""
    seq = joint.euler.upper()[::-1] if joint.euler.islower() else joint.euler.upper()
    return complete_order(seq)


def _copies(joint: Joint, order: str) -> bool:
    """Whether the joint's angles go into ``order`` as they are (else they are re-expressed)."""
    return _is_identity(joint.axis) and order == _intrinsic(joint)[0]


def _re_expressed(motion: Motion, orders: list[str | None]) -> dict[int, np.ndarray]:
    """(F, 3) degrees in its order of each joint whose angles are re-expressed, by joint index
    (the joints of one order in one batch)."""
    sk = motion.skeleton
    F = motion.n_frames
    groups: dict[str, list[int]] = {}
    for i, (j, order) in enumerate(zip(sk.joints, orders)):
        if order is not None and not _copies(j, order):
            groups.setdefault(order, []).append(i)
    out = {}
    for order, members in groups.items():
        rot = local_rotation_stack(motion, members)
        degrees = np.rad2deg(euler_angles(rot, order, len(members)))
        for k, i in enumerate(members):
            out[i] = degrees[k * F:(k + 1) * F]
    return out


def _rotation_values(motion: Motion, index: int, order: str | None, default: str,
                     re_expressed: dict[int, np.ndarray]) -> tuple[str, np.ndarray, list[int]]:
    """(order, (F, 3) degrees, copied columns) of joint ``index`` in normalised form, given
    its :func:`rotation_order` (None without rotation channels) and the angles of the joints
    :func:`_re_expressed`.  The copied columns hold the file's values as they are: a caller
    converting from a non-BVH source unwraps them."""
    sk = motion.skeleton
    j = sk.joints[index]
    if order is None:
        return default, np.zeros((motion.n_frames, 3)), []
    if index in re_expressed:
        return order, re_expressed[index], []
    cols = [c for c in j.channels if sk.channels[c].kind == "rotation"]
    slots = _intrinsic(j)[1]
    values = motion.frames[:, cols]
    if sk.angle_unit == "rad":
        values = np.rad2deg(values)
    if j.euler.islower():
        values = values[:, ::-1]
    out = np.zeros((motion.n_frames, 3))
    out[:, slots] = values
    return order, out, slots


def depth_first(skeleton: Skeleton) -> list[int]:
    """Joint indices in BVH file order: depth-first, children in index order."""
    kids: list[list[int]] = [[] for _ in skeleton.joints]
    for i, j in enumerate(skeleton.joints):
        if j.parent >= 0:
            kids[j.parent].append(i)
    order, todo = [], [0]
    while todo:
        i = todo.pop()
        order.append(i)
        todo.extend(reversed(kids[i]))
    return order


def is_normalised(skeleton: Skeleton) -> bool:
    """True if ``skeleton`` already has the normalised BVH layout described above."""
    if skeleton.source_format != "bvh" or skeleton.angle_unit != "deg":
        return False
    if depth_first(skeleton) != list(range(len(skeleton.joints))):
        return False
    has_children = {j.parent for j in skeleton.joints}
    for i, j in enumerate(skeleton.joints):
        kinds = [(skeleton.channels[c].kind, skeleton.channels[c].axis) for c in j.channels]
        rot = kinds[-3:]
        if (not _is_identity(j.axis) or len(j.euler) != 3 or not j.euler.isupper()
                or [k for k, _ in rot] != ["rotation"] * 3):
            return False
        if len(kinds) == 6:
            if [k for k in kinds[:3]] != [("position", a) for a in "xyz"] or np.any(j.offset):
                return False
        elif len(kinds) != 3 or i == 0:
            return False
        if j.end_site is None and i not in has_children:
            return False
    return True


def to_bvh(motion: Motion) -> Motion:
    """The same motion on a normalised BVH skeleton (degrees); world positions unchanged.

    ``motion`` is not modified; an already normalised motion is returned as is.
    """
    sk = motion.skeleton
    if is_normalised(sk):
        return motion
    F = motion.n_frames
    orders = [rotation_order(j, sk.source_format)
              if any(sk.channels[c].kind == "rotation" for c in j.channels) else None
              for j in sk.joints]
    default = _common_order(orders)
    re_expressed = _re_expressed(motion, orders)
    joints: list[Joint] = []
    channels: list[Channel] = []
    columns: list[np.ndarray] = []
    copied: list[int] = []            # columns holding the file's own angles
    order = depth_first(sk)
    new_index = {old: new for new, old in enumerate(order)}
    has_children = {j.parent for j in sk.joints}
    height = None                      # the skeleton's, found once if a leaf needs it
    for n, i in enumerate(order):
        j = sk.joints[i]
        pos = {sk.channels[c].axis: motion.frames[:, c] for c in j.channels
               if sk.channels[c].kind == "position"}
        offset = j.offset
        keep_position = i == 0
        if pos or keep_position:
            values = np.column_stack([pos.get(a, np.full(F, j.offset[k]))
                                      for k, a in enumerate("xyz")])
            keep_position = keep_position or bool(np.any(values != values[:1]))
        if keep_position:
            offset = np.zeros(3)
        elif pos:
            offset = values[0]
        seq, rot, slots = _rotation_values(motion, i, orders[i], default, re_expressed)
        idx = []
        if keep_position:
            for a in "xyz":
                idx.append(len(channels))
                channels.append(Channel(n, "position", a))
            columns.append(values)
        copied += [len(channels) + k for k in slots]
        for a in seq:
            idx.append(len(channels))
            channels.append(Channel(n, "rotation", a.lower()))
        columns.append(rot)
        end = j.end_site
        if end is None and i not in has_children:
            if height is None and not np.any(j.offset):
                height = skeleton_height(sk) or 1.0
            end = synthetic_end_site(sk, i, height=height)
        parent = -1 if j.parent < 0 else new_index[j.parent]
        joints.append(Joint(j.name, parent, offset, tuple(idx), seq, end_site=end))
    skeleton = Skeleton(tuple(joints), tuple(channels), angle_unit="deg", source_format="bvh",
                        meta=dict(sk.meta))
    frames = np.column_stack(columns)
    if sk.source_format != "bvh" and copied:
        frames[:, copied] = np.unwrap(frames[:, copied], axis=0, period=FULL_TURN_DEG)
    return Motion(skeleton, frames, motion.frame_time, motion.source)
