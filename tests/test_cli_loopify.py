"""``mocapgeo loopify`` from the command line: outputs, options, batches, errors, Blender."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from conftest import MOCAPGEO, ROOT, SAMPLES, SHARED, needs_shared

from mocapgeo.body.kinematics import world_positions
from mocapgeo.io import load
from mocapgeo.loop import seam

BLENDER_FK = ROOT / "tests" / "blender_fk.py"


def run(*args, cwd=None, stdin=None):
    return subprocess.run(MOCAPGEO + [str(a) for a in args], check=False, capture_output=True,
                          text=True, cwd=cwd, input=stdin, env=dict(os.environ, NO_COLOR="1"))


@pytest.fixture()
def take(tmp_path) -> Path:
    """16_15.amc and its skeleton copied into a scratch folder."""
    for name in ("16.asf", "16_15.amc"):
        shutil.copy(SAMPLES / name, tmp_path / name)
    return tmp_path / "16_15.amc"


def test_default_output_beside_the_input_and_report(take, tmp_path):
    r = run("loopify", take, "--report", tmp_path / "seam.json")
    assert r.returncode == 0, r.stderr
    out = tmp_path / "16_15_loop.bvh"
    assert out.is_file()
    rep = json.loads((tmp_path / "seam.json").read_text())
    assert rep["format"] == "mocapgeo-loop-report" and rep["version"]
    w = rep["window"]
    assert "loop of frames" in r.stderr and "pose gap" in r.stderr
    loop = load(str(out))
    assert loop.n_frames == w["end"] - w["start"] == w["frames"]
    assert rep["after"]["pose_gap_max_deg"] < 1e-6
    assert rep["after"]["jerk_ratio"] <= 1.25
    assert rep["output"] == str(out)
    # the JSON never holds NaN or infinity
    assert "NaN" not in (tmp_path / "seam.json").read_text()
    assert "Infinity" not in (tmp_path / "seam.json").read_text()


def test_amc_output_and_byte_identical_reruns(take, tmp_path):
    a, b = tmp_path / "a.amc", tmp_path / "b.amc"
    assert run("loopify", take, "-o", a, "-q").returncode == 0
    assert run("loopify", take, "-o", b, "-q").returncode == 0
    assert a.read_bytes() == b.read_bytes()
    loop = load(str(a), str(tmp_path / "16.asf"))
    orig = load(str(take))
    assert loop.skeleton.same_layout(orig.skeleton)


def test_stdout_and_window_in_frames_and_seconds(take):
    r = run("loopify", take, "-o", "-", "--start", "30", "--end", "170", "-q")
    assert r.returncode == 0, r.stderr
    assert r.stdout.startswith("HIERARCHY")
    assert "Frames: 140" in r.stdout
    r2 = run("loopify", take, "-o", "-", "--start", "0.25s", "--end", "1.4166667s", "-q")
    assert r2.returncode == 0
    assert r2.stdout == r.stdout  # 0.25 s = frame 30, 1.41667 s = frame 170 at 120 fps


def test_cycles_and_in_place(take, tmp_path):
    rep = tmp_path / "r.json"
    r = run("loopify", take, "--cycles", "2", "--in-place", "-o", tmp_path / "ip.bvh",
            "--report", rep, "-q")
    assert r.returncode == 0, r.stderr
    data = json.loads(rep.read_text())
    assert data["window"]["cycles"] == 2
    assert data["root"]["written_with_drift"] is False
    loop = load(str(tmp_path / "ip.bvh"))
    cols = loop.skeleton.columns("root_translation")
    xz = loop.frames[:, cols[[0, 2]]]
    assert np.ptp(xz[:, 1]) < 0.25 * data["root"]["distance"]  # no forward travel left


def test_seam_c0_is_the_papers_closure_only(take, tmp_path):
    rep0, rep1 = tmp_path / "c0.json", tmp_path / "c1.json"
    assert run("loopify", take, "--seam", "c0", "-o", tmp_path / "c0.bvh", "--report", rep0,
               "-q").returncode == 0
    assert run("loopify", take, "-o", tmp_path / "c1.bvh", "--report", rep1,
               "-q").returncode == 0
    c0, c1 = json.loads(rep0.read_text()), json.loads(rep1.read_text())
    assert c0["method"]["seam_ramp_frames"] == 0 and c1["method"]["seam_ramp_frames"] > 0
    assert c1["after"]["jerk_ratio"] < c0["after"]["jerk_ratio"]


def test_several_inputs_jobs_and_keep_going(tmp_path):
    for name in ("16.asf", "16_15.amc", "16_35.amc"):
        shutil.copy(SAMPLES / name, tmp_path / name)
    (tmp_path / "broken.bvh").write_text("HIERARCHY\nROOT x\n{\n")
    out = tmp_path / "out"
    r = run("loopify", tmp_path, "-o", f"{out}/", "-j", "2", "--keep-going", "--report",
            tmp_path / "all.json")
    assert r.returncode == 1
    assert sorted(os.listdir(out)) == ["16_15_loop.bvh", "16_35_loop.bvh"]
    errors = [line for line in r.stderr.splitlines() if "broken.bvh" in line]
    assert errors and all("Traceback" not in e for e in r.stderr.splitlines())
    doc = json.loads((tmp_path / "all.json").read_text())
    assert doc["format"] == "mocapgeo-loop-reports" and doc["version"]
    assert [Path(x["source"]).name for x in doc["loops"]] == ["16_15.amc", "16_35.amc"]
    # without --keep-going the batch stops at the first failure (inputs go in name order)
    shutil.copy(tmp_path / "broken.bvh", tmp_path / "00_broken.bvh")
    r2 = run("loopify", tmp_path / "16_15.amc", tmp_path / "00_broken.bvh", "-o", f"{tmp_path / 'o2'}/")
    assert r2.returncode == 1
    assert not (tmp_path / "o2" / "16_15_loop.bvh").exists()


def test_bad_options_are_one_line_errors(take, tmp_path):
    r = run("loopify", take, "--start", "abc", "-o", tmp_path / "x.bvh")
    assert r.returncode == 1 and "--start 'abc'" in r.stderr and "Traceback" not in r.stderr
    assert not (tmp_path / "x.bvh").exists()
    r = run("loopify", take, "--start", "10", "--end", "100000", "-o", tmp_path / "x.bvh")
    assert r.returncode == 1 and "does not fit" in r.stderr
    r = run("loopify", take, "--cycles", "0")
    assert r.returncode == 2
    r = run("loopify", tmp_path / "missing.amc")
    assert r.returncode == 1 and "no such file" in r.stderr


def test_stdin_bvh(take):
    bvh = run("loopify", take, "-o", "-", "-q").stdout
    r = run("loopify", "-", "-o", "-", "--start", "0", "--end", "100", "-q", stdin=bvh)
    assert r.returncode == 0, r.stderr
    assert "Frames: 100" in r.stdout


def test_plot(take, tmp_path):
    pytest.importorskip("matplotlib")
    png = tmp_path / "seam.png"
    r = run("loopify", take, "-o", tmp_path / "l.bvh", "--plot", png, "-q")
    assert r.returncode == 0, r.stderr
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_help_does_not_import_numpy():
    code = ("import sys; from mocapgeo.cli import loopify; "
            "assert 'numpy' not in sys.modules, 'numpy imported'")
    assert subprocess.run([sys.executable, "-c", code], check=False,
                          capture_output=True).returncode == 0


# -- Blender reads the looped BVH and agrees at the seam -------------------------------------

#: Blender's importer puts a BVH point (x, y, z) at (x, -z, y); this maps it back
FROM_BLENDER = np.array([[1.0, 0, 0], [0, 0, 1.0], [0, -1.0, 0]])


def _blender_heads(bvh: Path, frames: list[int], tmp: Path) -> dict:
    """{bone: (F, 3)} joint positions Blender's BVH importer gives (helper bvh's script)."""
    out = tmp / "blender.json"
    r = subprocess.run(["blender", "-b", "--factory-startup", "--python", str(BLENDER_FK),
                        "--", str(out), ",".join(map(str, frames)), str(bvh)],
                       check=False, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0 and out.is_file(), r.stdout[-2000:] + r.stderr[-2000:]
    heads = json.loads(out.read_text())[str(bvh)]["heads"]
    return {b: np.asarray(v) @ FROM_BLENDER.T for b, v in heads.items()}


@needs_shared
@pytest.mark.blender
@pytest.mark.skipif(shutil.which("blender") is None, reason="blender is not installed")
@pytest.mark.skipif(not BLENDER_FK.is_file(), reason="tests/blender_fk.py (helper bvh) absent")
def test_blender_imports_the_loop_and_the_seam_is_smooth(tmp_path):
    src = SHARED / "cmu" / "subject16" / "16_35.amc"
    out = tmp_path / "run_loop.bvh"
    assert run("loopify", src, "-o", out, "--in-place", "-q").returncode == 0
    loop = load(str(out))
    frames = list(range(loop.n_frames))
    heads = _blender_heads(out, frames, tmp_path)
    ours = world_positions(loop, end_sites=False)
    names = loop.skeleton.names
    common = [n for n in names if n in heads]
    assert len(common) >= len(names) - 1  # Blender may drop a zero-length root bone
    blender = np.stack([heads[n] for n in common], axis=1)
    mine = ours[:, [names.index(n) for n in common]]
    height = np.ptp(mine[..., 1])
    assert np.max(np.abs(blender - mine)) <= 1e-4 * height  # Blender computes in float32
    # in Blender: the last frame -> the first moves like a typical frame-to-frame step
    ws = seam.world_seam(blender, blender[0])
    assert np.mean(ws.step) <= 1.25 * np.mean(ws.median_step)
