"""Forward kinematics against a real client: Blender's own BVH importer (one Blender process).

Blender works in float32, so positions agree to ~1e-6 of the skeleton height; we allow 1e-5.
"""

from __future__ import annotations

import json
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
from conftest import SAMPLES, SHARED

from mocapgeo.body.kinematics import skeleton_height, world_transforms
from mocapgeo.io import load
from mocapgeo.io.atomic import write_text
from mocapgeo.io.bvh import read_bvh, write_bvh

BLENDER = shutil.which("blender")
pytestmark = [pytest.mark.blender,
              pytest.mark.skipif(BLENDER is None, reason="blender is not on PATH (Debian: "
                                 "apt-get install --no-install-recommends blender)")]
SCRIPT = Path(__file__).with_name("blender_fk.py")
FRAMES = [0, 13, 29]
N_FRAMES = 30
REL_TOL = 1e-5
#: BVH (x, y, z) -> Blender (x, -z, y): the importer's axis_forward='-Z', axis_up='Y'
TO_BLENDER = np.array([[1.0, 0, 0], [0, 0, -1.0], [0, 1.0, 0]])
BLENDER_TIMEOUT_S = 600

#: a joint (Spine) whose position varies: written with OFFSET 0 0 0 and 3 position channels
MOVING_JOINT = """HIERARCHY
ROOT Hips
{
  OFFSET 1 2 3
  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
  JOINT Spine
  {
    OFFSET 0 5 0
    CHANNELS 4 Yposition Zrotation Xrotation Yrotation
    End Site
    {
      OFFSET 0 4 0
    }
  }
  JOINT Leg
  {
    OFFSET 2 -1 0
    CHANNELS 3 Xrotation Yrotation Zrotation
  }
}
MOTION
Frames: {frames}
Frame Time: 0.04
"""


def _first_frames(motion):
    return motion.with_frames(motion.frames[:N_FRAMES])


@pytest.fixture(scope="module")
def cases(tmp_path_factory):
    """{written BVH path: the motion we expect Blender to show}."""
    tmp = tmp_path_factory.mktemp("blender")
    out = {}

    def add(name, motion, text=None):
        path = tmp / name
        write_text(str(path), write_bvh(motion) if text is None else text)
        out[str(path)] = motion

    add("16_15_from_amc.bvh", _first_frames(load(str(SAMPLES / "16_15.amc"))))
    t = np.linspace(0, 1, N_FRAMES)[:, None]
    rows = np.round(np.sin(np.arange(13) + 7 * t) * [4, 4, 4, 90, 60, 90, 3, 90, 60, 90, 90,
                                                     60, 90], 3)
    moving = read_bvh(MOVING_JOINT.replace("{frames}", str(N_FRAMES)) + "\n".join(
        " ".join(map(str, r)) for r in rows) + "\n", "moving.bvh")
    add("moving_joint.bvh", moving)
    shared = SHARED / "bvh"
    for rel in ["cmu-imusim-motionbuilder/16_15.bvh", "pymo/AV_8Walk_Meredith_HVHA_Rep1.bvh",
                "mixamo/Joe_Walk-In-Circle.bvh", "fairmotion-synthetic/sinusoidal.bvh"]:
        if (shared / rel).is_file():
            m = _first_frames(load(str(shared / rel)))
            stem = rel.replace("/", "_")[:-4]
            add(f"{stem}_ours.bvh", m)  # our normalised form of it
            raw = (shared / rel).read_bytes().decode("utf-8").replace("\r\n", "\n")
            add(f"{stem}_raw.bvh", load(str(shared / rel)), raw)  # the original, as it is
    return out


@pytest.fixture(scope="module")
def blender_result(cases, tmp_path_factory):
    out = tmp_path_factory.mktemp("blender_out") / "fk.json"
    cmd = [BLENDER, "-b", "--factory-startup", "--python", str(SCRIPT), "--", str(out),
           ",".join(map(str, FRAMES)), *cases]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=BLENDER_TIMEOUT_S,
                          check=False)
    assert proc.returncode == 0 and out.is_file(), proc.stdout[-2000:] + proc.stderr[-2000:]
    return json.loads(out.read_text())


def test_blender_reads_our_files_and_raw_files_like_our_fk(cases, blender_result):
    assert set(blender_result) == set(cases)
    for path, motion in cases.items():
        got = blender_result[path]
        rots, pos = world_transforms(motion)
        names = motion.skeleton.names
        h = skeleton_height(motion.skeleton)
        assert set(got["heads"]) == set(names), path
        worst = 0.0
        for name, heads in got["heads"].items():
            i = names.index(name)
            ours = pos[FRAMES, i] @ TO_BLENDER.T
            worst = max(worst, np.abs(np.array(heads) - ours).max())
            end = motion.skeleton.joints[i].end_site
            if end is not None and np.linalg.norm(end) > 1e-3 * h:
                tip = (pos[FRAMES, i] + rots[i][FRAMES].apply(np.array(end))) @ TO_BLENDER.T
                worst = max(worst, np.abs(np.array(got["tails"][name]) - tip).max())
        assert worst <= REL_TOL * h, (path, worst / h)


def test_the_shipped_import_script_sets_the_files_frame_rate_and_range(tmp_path):
    """mocapgeo/blender_import.py in a real Blender: a 120 fps loop gets a 120 fps scene whose
    range is the loop's frames (not Blender's 24 fps and 1..250)."""
    import sys

    from mocapgeo.io import save

    loop = tmp_path / "walk_loop.bvh"
    save(load(str(SAMPLES / "16_15.amc")), str(loop), "bvh")
    frames = load(str(loop)).n_frames
    script = subprocess.run([sys.executable, "-m", "mocapgeo.blender_import", "--path"],
                            capture_output=True, text=True, check=True).stdout.strip()
    summary = tmp_path / "summary.json"
    r = subprocess.run([BLENDER, "-b", "--factory-startup", "--python", script, "--", str(loop),
                        "--cyclic", "--summary", str(summary)], capture_output=True, text=True,
                       check=False, timeout=BLENDER_TIMEOUT_S)
    assert r.returncode == 0, r.stderr[-2000:]
    info = json.loads(summary.read_text())
    assert info["fps"] == pytest.approx(120.0, abs=0.01)   # Frame Time 0.008333
    assert (info["frame_start"], info["frame_end"]) == (1, frames)
    assert len(info["armatures"]) == 1
