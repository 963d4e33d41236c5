"""Body roles: joints found by name in the schemes users meet, joint maps, one-line refusals."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import SAMPLES, SHARED, needs_shared, sample
from hypothesis import given
from hypothesis import strategies as st

from mocapgeo.body.model import Channel, Joint, Skeleton
from mocapgeo.body.roles import (
    REQUIRED,
    ROLES,
    JointMap,
    find_roles,
    read_joint_map,
)
from mocapgeo.errors import MocapError

#: rigs by their joint names, child -> parent; the expected joint of a few roles
RIGS = {
    "biped": ([("Bip01", None), ("Bip01 Pelvis", "Bip01"), ("Bip01 Spine", "Bip01 Pelvis"),
               ("Bip01 Spine1", "Bip01 Spine"), ("Bip01 Neck", "Bip01 Spine1"),
               ("Bip01 Head", "Bip01 Neck")]
              + [(f"Bip01 {s} {n}", p.format(s=s)) for s in "LR" for n, p in (
                  ("Thigh", "Bip01 Pelvis"), ("Calf", "Bip01 {s} Thigh"),
                  ("Foot", "Bip01 {s} Calf"), ("Toe0", "Bip01 {s} Foot"),
                  ("Clavicle", "Bip01 Neck"), ("UpperArm", "Bip01 {s} Clavicle"),
                  ("Forearm", "Bip01 {s} UpperArm"), ("Hand", "Bip01 {s} Forearm"))],
              {"pelvis": "Bip01 Pelvis", "spine": "Bip01 Spine1", "left_hip": "Bip01 L Thigh",
               "right_knee": "Bip01 R Calf", "left_toe": "Bip01 L Toe0",
               "right_shoulder": "Bip01 R UpperArm", "left_wrist": "Bip01 L Hand"}),
    "unreal": ([("root", None), ("pelvis", "root"), ("spine_01", "pelvis"),
                ("spine_02", "spine_01"), ("spine_03", "spine_02"), ("neck_01", "spine_03"),
                ("head", "neck_01")]
               + [(f"{n}_{s}", p.format(s=s)) for s in "lr" for n, p in (
                   ("thigh", "pelvis"), ("calf", "thigh_{s}"), ("foot", "calf_{s}"),
                   ("ball", "foot_{s}"), ("clavicle", "spine_03"),
                   ("upperarm", "clavicle_{s}"), ("lowerarm", "upperarm_{s}"),
                   ("hand", "lowerarm_{s}"))],
               {"pelvis": "pelvis", "spine": "spine_03", "neck": "neck_01",
                "right_hip": "thigh_r", "left_ankle": "foot_l", "left_toe": "ball_l",
                "right_elbow": "lowerarm_r"}),
    "blender": ([("Hips", None), ("Spine", "Hips"), ("Chest", "Spine"), ("Neck", "Chest"),
                 ("Head", "Neck")]
                + [(f"{n}.{s}", p.format(s=s)) for s in "LR" for n, p in (
                    ("Thigh", "Hips"), ("Shin", "Thigh.{s}"), ("Foot", "Shin.{s}"),
                    ("Toe", "Foot.{s}"), ("Shoulder", "Chest"), ("UpperArm", "Shoulder.{s}"),
                    ("ForeArm", "UpperArm.{s}"), ("Hand", "ForeArm.{s}"))],
                {"spine": "Chest", "left_knee": "Shin.L", "right_shoulder": "UpperArm.R",
                 "left_elbow": "ForeArm.L"}),
}

#: shared BVH files and the role -> joint they must give (the whole required set is found)
SHARED_BVH = {
    "bvh/cmu-imusim-motionbuilder/16_15.bvh": {"spine": "thorax", "left_hip": "lfemur",
                                               "right_wrist": "rwrist", "neck": "lowerneck"},
    "bvh/mixamo/Joe_Walk-In-Circle.bvh": {"left_shoulder": "mixamorig7:LeftArm",
                                          "right_knee": "mixamorig7:RightLeg"},
    "bvh/bvh-python/test_freebvh.bvh": {"left_shoulder": "mixamorig:LeftArm",
                                        "spine": "mixamorig:Spine2"},
    "bvh/bvhtoolbox-sdist/test_freebvh_crlf.bvh": {"left_toe": "mixamorig:LeftToeBase"},
    "bvh/bvh-python/test_mocapbank.bvh": {"left_shoulder": "LeftShoulder",
                                          "right_ankle": "RightAnkle", "spine": "Chest2"},
    "bvh/bvhio/example.bvh": {"left_shoulder": "LeftUpArm", "left_knee": "LeftLowLeg"},
    "bvh/pymo/AV_8Walk_Meredith_HVHA_Rep1.bvh": {"spine": "Spine", "left_toe": "LeftToeBase"},
    "bvh/fairmotion-synthetic/pfnn_hierarchy.bvh": {"left_hip": "LeftUpLeg", "neck": "Neck"},
}


def rig(names_parents) -> Skeleton:
    """A skeleton with the given (name, parent name) joints, 3 rotation channels each."""
    index = {}
    joints, channels = [], []
    for i, (name, parent) in enumerate(names_parents):
        index[name] = i
        cols = tuple(range(len(channels), len(channels) + 3))
        channels += [Channel(i, "rotation", a) for a in "zxy"]
        joints.append(Joint(name, -1 if parent is None else index[parent],
                            np.array([0.0, 1.0, 0.0]) * (i > 0), cols, "ZXY"))
    return Skeleton(tuple(joints), tuple(channels))


@pytest.mark.parametrize("name", sorted(RIGS))
def test_schemes(name):
    joints, expected = RIGS[name][0], RIGS[name][1]
    roles = find_roles(rig(joints))
    assert roles.missing(ROLES) == []
    for role, joint in expected.items():
        assert roles.names[role] == joint


def test_cmu_asf_sample():
    roles = find_roles(sample("16_15").skeleton)
    assert roles.missing(ROLES) == []
    assert dict(roles.names) == {
        "pelvis": "root", "spine": "thorax", "neck": "lowerneck", "head": "head",
        **{f"{s}_{p}": f"{s[0]}{n}" for s in ("left", "right") for p, n in (
            ("hip", "femur"), ("knee", "tibia"), ("ankle", "foot"), ("toe", "toes"),
            ("shoulder", "humerus"), ("elbow", "radius"), ("wrist", "wrist"))}}


@needs_shared
@pytest.mark.parametrize("path", sorted(SHARED_BVH))
def test_shared_bvh(path):
    from mocapgeo.io import load

    roles = find_roles(load(str(SHARED / path)).skeleton)
    assert roles.missing(REQUIRED) == []
    for role, joint in SHARED_BVH[path].items():
        assert roles.names[role] == joint


@needs_shared
def test_other_subjects_asf():
    from mocapgeo.io import load_skeleton

    for asf in sorted((SHARED / "cmu" / "other-subjects").glob("*/*.asf")):
        assert find_roles(load_skeleton(str(asf))).missing(ROLES) == []


@given(st.from_regex(r"[A-Za-z][A-Za-z0-9_]{0,8}", fullmatch=True))
def test_namespace_is_ignored(prefix):
    joints, expected = RIGS["unreal"][0], RIGS["unreal"][1]
    spaced = [(f"{prefix}:{n}", None if p is None else f"{prefix}:{p}") for n, p in joints]
    roles = find_roles(rig(spaced))
    assert {r: n.split(":", 1)[1] for r, n in roles.names.items()} == dict(
        find_roles(rig(joints)).names)
    assert roles.names["right_hip"] == f"{prefix}:{expected['right_hip']}"


def test_missing_roles_one_line():
    sk = rig([("base", None), ("child1", "base"), ("child2", "child1")])
    with pytest.raises(MocapError) as e:
        find_roles(sk).require(path="chain.bvh")
    text = str(e.value)
    assert "\n" not in text and text.startswith("chain.bvh: ")
    for role in REQUIRED[1:]:
        assert role in text


def test_joint_map_overrides_and_completes():
    names = [("base", None), ("a", "base"), ("b", "a"), ("Head", "b")]
    jm = read_joint_map("joint\trole\n# the spine\na\tspine\nb\tneck\n", "map.tsv")
    roles = find_roles(rig(names), jm)
    assert roles.names["spine"] == "a" and roles.names["neck"] == "b"
    assert roles.names["head"] == "Head" and roles.names["pelvis"] == "base"
    # the map wins over a name
    roles = find_roles(rig(names), JointMap((("Head", "spine"),)))
    assert roles.names["spine"] == "Head" and "head" not in roles.names


@pytest.mark.parametrize("text, line, words", [
    ("a\tnose\n", 1, "unknown role 'nose'"),
    ("a\tspine\na\tneck\n", 2, "mapped twice"),
    ("a\tspine\nb\tspine\n", 2, "given twice"),
    ("a spine\n", 1, "expected 'joint<TAB>role'"),
])
def test_joint_map_errors(text, line, words):
    with pytest.raises(MocapError) as e:
        read_joint_map(text, "m.tsv")
    assert str(e.value).startswith(f"m.tsv:{line}: ") and words in str(e.value)


def test_info_shows_roles(tmp_path):
    import os
    import subprocess
    import sys

    jm = tmp_path / "map.tsv"
    jm.write_text("lhand\tleft_wrist\n")
    out = subprocess.run([sys.executable, "-m", "mocapgeo", "info", str(SAMPLES / "16_15.amc"),
                          "--joint-map", str(jm)], capture_output=True, text=True, check=False,
                         env=dict(os.environ, NO_COLOR="1"))
    assert out.returncode == 0, out.stderr
    line = next(x for x in out.stdout.splitlines() if x.strip().startswith("roles"))
    assert "left_hip=lfemur" in line and "left_wrist=lhand" in line and "missing" not in out.stdout
