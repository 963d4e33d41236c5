"""The rig-free body feature (bone directions in the heading frame) and libraries mixing rigs."""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest
from conftest import SAMPLES, SHARED, needs_shared, sample, sample_bvh
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from mocapgeo.body.directions import SEGMENTS, bone_directions
from mocapgeo.body.kinematics import local_rotations
from mocapgeo.body.roles import find_roles
from mocapgeo.errors import MocapError
from mocapgeo.library import dataset, motion_curves
from mocapgeo.library import distance as dist

MB_16_15 = SHARED / "bvh" / "cmu-imusim-motionbuilder" / "16_15.bvh"


def features(motion):
    return bone_directions(motion, find_roles(motion.skeleton))


def turned(motion, angle: float, shift):
    """The motion turned about the vertical by ``angle`` radians and moved by ``shift`` (3,):
    the root's rotation and position channels rewritten (BVH root: position channels first)."""
    sk = motion.skeleton
    root = sk.joints[0]
    rot = [c for c in root.channels if sk.channels[c].kind == "rotation"]
    pos = [c for c in root.channels if sk.channels[c].kind == "position"]
    turn = Rotation.from_euler("y", angle)
    new = turn * local_rotations(motion, 0)
    frames = np.array(motion.frames)
    axis = Rotation.from_matrix(root.axis)
    frames[:, rot] = (axis.inv() * new * axis).as_euler(root.euler,
                                                        degrees=sk.angle_unit == "deg")
    p = frames[:, pos]
    frames[:, pos] = turn.apply(p) + np.asarray(shift)
    return motion.with_frames(frames)


@settings(max_examples=20, deadline=None)
@given(st.floats(-np.pi, np.pi), st.lists(st.floats(-100, 100), min_size=3, max_size=3))
def test_directions_ignore_where_the_body_faces(angle, shift):
    m = sample_bvh("16_15")
    a, b = features(m), features(turned(m, angle, shift))
    assert np.max(np.abs(a.directions - b.directions)) < 1e-9
    # every frame's heading turned by the angle (compared on the circle: +-pi are one turn)
    off = np.angle(np.exp(1j * (b.heading - a.heading - angle)))
    assert np.max(np.abs(off)) < 1e-9
    assert np.allclose(np.linalg.norm(a.directions.reshape(m.n_frames, -1, 3), axis=2), 1.0)


def test_directions_ignore_the_file_conventions():
    """AMC (ASF axes, extrinsic xyz) and its BVH conversion (ZXY, other root order): the
    same bodies, so the same directions and heading."""
    a, b = features(sample("16_35")), features(sample_bvh("16_35"))
    assert np.max(np.abs(a.directions - b.directions)) < 1e-9
    assert np.max(np.abs(a.heading - b.heading)) < 1e-9


@needs_shared
def test_motionbuilder_rig_gives_the_same_directions():
    """MotionBuilder's BVH of 16_15 has another rest pose (thighs straight down) and units:
    its bone directions still follow the AMC's (median under half a degree per segment)."""
    from mocapgeo.io import load

    a, b = features(sample("16_15")), features(load(str(MB_16_15)))
    chord = np.linalg.norm((a.directions - b.directions).reshape(len(a.heading), -1, 3), axis=2)
    angle = np.degrees(2 * np.arcsin(chord / 2))
    assert angle.shape[1] == len(SEGMENTS)
    assert np.all(np.median(angle, axis=0) < 0.5)


def test_mixed_layouts_are_compared_on_bodies():
    """An AMC and BVH conversions (another layout) in one set: compared with 'bones'; each
    take is at distance ~0 from its own conversion and far from the others."""
    import tempfile

    from mocapgeo.io import save

    with tempfile.TemporaryDirectory() as tmp:
        paths = [str(SAMPLES / "16_15.amc"), str(SAMPLES / "16_35.amc")]
        for name in ("16_15", "16_35"):
            out = os.path.join(tmp, f"{name}.bvh")
            save(sample_bvh(name), out)
            paths.append(out)
        dm = dist.distance_matrix(paths, dist.options("open", 30))
    assert dm.options["features"] == "bones"
    at = {os.path.basename(n): i for i, n in enumerate(dm.names)}
    same = dm.matrix[at["16_15.amc"], at["16_15.bvh"]]
    other = dm.matrix[at["16_15.amc"], at["16_35.bvh"]]
    assert same < 1e-3 * other


def test_one_layout_keeps_its_features():
    cs = dataset.load_set([str(SAMPLES / "16_15.amc"), str(SAMPLES / "16_35.amc")],
                          motion_curves.CurveOptions(20))
    assert cs.options.features == motion_curves.DEFAULT_FEATURES and len(set(cs.layouts)) == 1


@needs_shared
def test_rig_without_roles_is_refused_in_one_line():
    chain = SHARED / "bvh" / "fairmotion-synthetic" / "sinusoidal.bvh"
    proc = subprocess.run([sys.executable, "-m", "mocapgeo", "distance", str(chain),
                           str(SAMPLES / "16_15.amc"), "--metric", "open", "-M", "20"],
                          capture_output=True, text=True, check=False,
                          env=dict(os.environ, NO_COLOR="1"))
    assert proc.returncode == 1
    err = [ln for ln in proc.stderr.splitlines() if ln.strip()]
    assert len(err) == 1 and "Traceback" not in proc.stderr
    assert str(chain) in err[0] and "left_hip" in err[0] and "--joint-map" in err[0]


@needs_shared
def test_query_across_rigs_finds_its_own_take():
    proc = subprocess.run([sys.executable, "-m", "mocapgeo", "distance", str(SAMPLES),
                           "--query", str(MB_16_15), "-k", "3"],
                          capture_output=True, text=True, check=False,
                          env=dict(os.environ, NO_COLOR="1"))
    assert proc.returncode == 0, proc.stderr
    rows = [ln.split(",") for ln in proc.stdout.splitlines()[1:]]
    assert rows[0][0] == "16_15"


def test_missing_segment_roles_raise():
    from mocapgeo.body.roles import JointMap

    m = sample("16_15")
    # map the spine onto the pelvis' own joint position (lowerback starts at the root)
    roles = find_roles(m.skeleton, JointMap((("lowerback", "spine"),)))
    with pytest.raises(MocapError, match="sit at one point"):
        bone_directions(m, roles)


def test_mixed_index_answers_queries(tmp_path):
    """An index of a folder mixing layouts holds 'bones' curves; the default options then
    query it (a probe of either layout), and an AMC finds its own BVH conversion first."""
    from mocapgeo.io import save

    folder = tmp_path / "lib"
    folder.mkdir()
    for name in ("16_15", "16_35"):
        save(sample_bvh(name), str(folder / f"{name}.bvh"))
    save(sample("16_01"), str(folder / "16_01.amc"))
    (folder / "16.asf").write_text((SAMPLES / "16.asf").read_text())
    ix = tmp_path / "lib.npz"
    env = dict(os.environ, NO_COLOR="1")
    run = [sys.executable, "-m", "mocapgeo"]
    done = subprocess.run([*run, "index", str(folder), "-o", str(ix), "-M", "30"],
                          capture_output=True, text=True, check=False, env=env)
    assert done.returncode == 0, done.stderr
    assert dataset.load_index(str(ix)).options.features == "bones"
    q = subprocess.run([*run, "distance", str(ix), "--query", str(SAMPLES / "16_15.amc"),
                        "-M", "30", "-k", "1"], capture_output=True, text=True, check=False,
                       env=env)
    assert q.returncode == 0, q.stderr
    assert q.stdout.splitlines()[1].split(",")[0] == "16_15"


#: rigs and takes of the retarget test: a walk, a run, a jump and a 90-degree turn
RETARGET_RIGS = ("mixamo/Joe_Walk-In-Circle.bvh", "pymo/AV_8Walk_Meredith_HVHA_Rep1.bvh")
RETARGET_TAKES = ("16_15", "16_35", "16_01", "16_45")


@needs_shared
@pytest.mark.parametrize("rig", RETARGET_RIGS)
def test_a_take_retargeted_onto_another_rig_at_30_fps_finds_the_take_it_came_from(rig):
    from mocapgeo import api
    from mocapgeo.body.retarget import retarget
    from mocapgeo.body.retime import decimate
    from mocapgeo.io import load

    paths = sorted((SHARED / "cmu" / "subject16").glob("*.amc"))
    db = [load(str(p)) for p in paths]
    stems = [p.stem for p in paths]
    skeleton = load(str(SHARED / "bvh" / rig)).skeleton
    for take in RETARGET_TAKES:
        own = db[stems.index(take)]
        probe = decimate(retarget(own, skeleton), 4)          # 120 -> 30 fps, another rig
        assert probe.fps == pytest.approx(30.0)
        found = api.nearest(probe, db, k=2)
        assert found.names[0] == take, (take, found)
        assert found.distances[1] > 2 * found.distances[0]
