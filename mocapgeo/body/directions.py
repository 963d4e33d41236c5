"""A rig-free body feature: world-space bone directions in the body's heading frame.

    SEGMENTS                                   the (from role, to role) segments measured
    body_heading(points) -> (F,)               radians, the way the body faces, unwrapped
    to_heading_frame(vectors, heading) -> same vectors turned by minus the heading
    bone_directions(motion, roles) -> BodyFeature   directions, heading, pelvis path

Two files of the same poses on different rigs (other joint names, rest poses, bone lengths,
Euler orders, frame rates) give the same directions: each segment is the unit vector from one
role's joint to another's (forward kinematics, so neither the rest pose nor the channels
enter), turned about the vertical so that the body faces forward.  The heading comes from the
body too, not from the root's rotation (whose rest orientation is the rig's choice): the
facing direction is the horizontal normal of the hips' and shoulders' left-right axis.

A unit vector per segment, 3 columns: the chordal distance of two directions is 2 sin(a / 2)
for an angle a between them, so small differences count as radians, like a joint angle.
The segments use only :data:`mocapgeo.body.roles.REQUIRED` roles, so any two bodies that can be
compared have them all.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mocapgeo.body.kinematics import UP
from mocapgeo.body.roles import REQUIRED
from mocapgeo.errors import MocapError

#: the segments (from role, to role): torso, the hips' and shoulders' left-right axes, limbs
SEGMENTS = (
    ("pelvis", "spine"), ("spine", "head"),
    ("right_hip", "left_hip"), ("right_shoulder", "left_shoulder"),
) + tuple((f"{s}_{a}", f"{s}_{b}") for s in ("left", "right") for a, b in (
    ("hip", "knee"), ("knee", "ankle"), ("shoulder", "elbow"), ("elbow", "wrist")))
#: shortest rest length of a segment, as a fraction of the body's rest extent
MIN_SEGMENT = 1e-6


def _ground():
    """Indices (a, b) of the ground axes: heading 0 faces +a, heading pi/2 faces +b."""
    return (UP + 1) % 3, (UP + 2) % 3


def body_heading(points: np.ndarray, roles) -> np.ndarray:
    """(F,) radians: the body's heading about the vertical on each frame, unwrapped in time.

    points: (F, J, 3) world joint positions; roles: a RoleMap of the skeleton.  The facing
    direction is the left-right axis (left hip minus right hip plus left shoulder minus right
    shoulder) crossed with the vertical, on the ground; its angle measured like
    :func:`mocapgeo.library.motion_curves.heading` (0 along the ground axis after the vertical).
    """
    j = roles.joints
    lateral = (points[:, j["left_hip"]] - points[:, j["right_hip"]]
               + points[:, j["left_shoulder"]] - points[:, j["right_shoulder"]])
    a, b = _ground()
    # forward = lateral x up: its a and b components are lateral_b and -lateral_a
    return np.unwrap(np.arctan2(-lateral[:, a], lateral[:, b]))


def to_heading_frame(vectors: np.ndarray, heading: np.ndarray) -> np.ndarray:
    """(F, ..., 3) ``vectors`` turned about the vertical by minus ``heading`` (F,) radians."""
    a, b = _ground()
    c = np.cos(heading).reshape((-1,) + (1,) * (vectors.ndim - 2))
    s = np.sin(heading).reshape(c.shape)
    out = np.array(vectors, dtype=np.float64, copy=True)
    va, vb = vectors[..., a], vectors[..., b]
    out[..., a] = c * va + s * vb
    out[..., b] = c * vb - s * va
    return out


@dataclass(frozen=True, eq=False)
class BodyFeature:
    """directions: (F, 3 S) unit vectors of :data:`SEGMENTS` in the heading frame;
    heading: (F,) radians (:func:`body_heading`); pelvis: (F, 3) the pelvis' world position in
    the file's length unit."""

    directions: np.ndarray
    heading: np.ndarray
    pelvis: np.ndarray


def bone_directions(motion, roles) -> BodyFeature:
    """The body feature of ``motion`` with ``roles`` (a RoleMap holding every REQUIRED role,
    which the segments use; MocapError naming the missing roles otherwise, or a segment of no
    length)."""
    from mocapgeo.body.kinematics import world_positions

    roles.require(REQUIRED, motion.source or None)
    j = roles.joints
    rest = world_positions(type(motion)(motion.skeleton, np.zeros((1, motion.skeleton.n_channels)),
                                        motion.frame_time), end_sites=False)[0]
    extent = float(np.ptp(rest, axis=0).max()) or 1.0
    for a, b in SEGMENTS:
        if np.linalg.norm(rest[j[b]] - rest[j[a]]) <= MIN_SEGMENT * extent:
            raise MocapError(f"the {a} ({roles.names[a]}) and {b} ({roles.names[b]}) joints sit "
                             "at one point; name other joints with --joint-map FILE",
                             motion.source or None)
    points = world_positions(motion, end_sites=False)
    heading = body_heading(points, roles)
    seg = np.stack([points[:, j[b]] - points[:, j[a]] for a, b in SEGMENTS], axis=1)
    length = np.linalg.norm(seg, axis=2, keepdims=True)
    if not np.all(length > 0):
        raise MocapError("two joints of a segment meet on some frame (a bone of no length)",
                         motion.source or None)
    unit = to_heading_frame(seg / length, heading)
    return BodyFeature(unit.reshape(motion.n_frames, -1), heading, points[:, j["pelvis"]])
