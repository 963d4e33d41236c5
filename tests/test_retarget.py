"""Retargeting by roles: the source's bone directions on the target's skeleton."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import SHARED, needs_shared, sample, sample_bvh

from mocapgeo.body.directions import SEGMENTS, bone_directions
from mocapgeo.body.kinematics import skeleton_height, world_positions
from mocapgeo.body.retarget import retarget
from mocapgeo.body.roles import find_roles
from mocapgeo.errors import MocapError

#: segments whose both ends are driven exactly (limbs); the torso's axes may differ by the
#: rigs' pelvis and chest shapes
LIMBS = [k for k, (a, b) in enumerate(SEGMENTS) if a.split("_")[-1] in ("hip", "knee",
                                                                        "shoulder", "elbow")
         and b.split("_")[-1] in ("knee", "ankle", "elbow", "wrist")]


def angles(x, y) -> np.ndarray:
    """(F, S) degrees between the bone directions of two motions."""
    fx = bone_directions(x, find_roles(x.skeleton))
    fy = bone_directions(y, find_roles(y.skeleton))
    chord = np.linalg.norm((fx.directions - fy.directions).reshape(x.n_frames, -1, 3), axis=2)
    return np.degrees(2 * np.arcsin(np.clip(chord / 2, 0, 1)))


def test_same_rest_pose_keeps_the_body():
    src = sample("16_35")
    out = retarget(sample_bvh("16_35"), src.skeleton)
    assert out.skeleton is src.skeleton and out.n_frames == src.n_frames
    roles = find_roles(src.skeleton)
    joints = [roles.joints[r] for r in roles.joints]
    gap = np.abs(world_positions(out, end_sites=False)[:, joints]
                 - world_positions(src, end_sites=False)[:, joints]).max()
    assert gap < 0.03 * skeleton_height(src.skeleton)


@needs_shared
def test_onto_motionbuilder_rig():
    """The AMC onto MotionBuilder's rig (other rest pose, units, ZXY everywhere): the limbs
    point where the AMC's do, the root follows the path scaled to the new height."""
    from mocapgeo.io import load

    src = sample("16_15")
    rig = load(str(SHARED / "bvh" / "cmu-imusim-motionbuilder" / "16_15.bvh")).skeleton
    out = retarget(src, rig)
    a = angles(src, out)
    assert np.max(a[:, LIMBS]) < 0.5 and np.median(a) < 1.0
    scale = skeleton_height(rig) / skeleton_height(src.skeleton)
    root = world_positions(out, end_sites=False)[:, 0]
    assert np.allclose(root, scale * world_positions(src, end_sites=False)[:, 0], atol=1e-9)


@needs_shared
def test_rig_without_roles_is_refused():
    from mocapgeo.io import load

    chain = load(str(SHARED / "bvh" / "fairmotion-synthetic" / "sinusoidal.bvh"))
    with pytest.raises(MocapError, match="left_hip") as e:
        retarget(chain, sample("16_15").skeleton)
    assert "\n" not in str(e.value)
