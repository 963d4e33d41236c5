"""``mocapgeo info`` and ``mocapgeo convert`` as a user runs them: the real console command."""

from __future__ import annotations

import json
import os
import subprocess

import numpy as np
import pytest
from conftest import MOCAPGEO, SAMPLES, SHARED, needs_shared

from mocapgeo.body.kinematics import skeleton_height, world_positions
from mocapgeo.io import load

CMD = MOCAPGEO
SAMPLE_AMCS = [str(SAMPLES / n) for n in ("16_01.amc", "16_15.amc", "16_35.amc")]
BAD_AMC = SHARED / "bad" / "16_11_mismatched_dofs.amc"
TIMEOUT_S = 300


def run(*args, stdin: bytes | None = None, cwd=None):
    env = dict(os.environ, NO_COLOR="1")
    return subprocess.run([*CMD, *map(str, args)], input=stdin, capture_output=True, cwd=cwd,
                          check=False,
                          env=env, timeout=TIMEOUT_S)


def one_line_error(proc, path: str) -> str:
    err = proc.stderr.decode()
    assert "Traceback" not in err, err
    lines = [ln for ln in err.splitlines() if ln.startswith("mocapgeo: ") and path in ln]
    assert lines, err
    return lines[0]


def bad_bvh(tmp_path, name="broken.bvh"):
    text = (SHARED / "bvh" / "bvhio" / "example.bvh").read_text() if (
        SHARED / "bvh").is_dir() else None
    if text is None:
        proc = run("convert", SAMPLE_AMCS[1], "-o", "-")
        text = proc.stdout.decode()
    lines = text.split("\n")
    dt = next(i for i, ln in enumerate(lines) if ln.strip().startswith("Frame Time"))
    row = next(i for i in range(dt + 1, len(lines)) if lines[i].strip())
    lines[row] = lines[row] + " 1.0"  # first row one value too long
    path = tmp_path / name
    path.write_text("\n".join(lines))
    return path, row + 1


def leftovers(folder) -> list[str]:
    return sorted(f for f in os.listdir(folder) if f.endswith(".tmp") or f.startswith("."))


# -- info ------------------------------------------------------------------------------------------
def test_help_lists_the_commands():
    proc = run("--help")
    assert proc.returncode == 0
    out = proc.stdout.decode()
    assert "info" in out and "convert" in out


def test_info_text_and_json_on_samples():
    proc = run("info", *SAMPLE_AMCS)
    assert proc.returncode == 0, proc.stderr
    out = proc.stdout.decode()
    assert "frames    471" in out and "joints    31" in out and "fps       120" in out
    proc = run("info", "--json", *SAMPLE_AMCS)
    data = json.loads(proc.stdout)
    assert [d["frames"] for d in data] == [322, 471, 162]
    assert all(d["n_joints"] == 31 and d["n_channels"] == 62 and d["format"] == "amc"
               for d in data)
    assert abs(data[1]["fps"] - 120) < 1e-9 and data[1]["joints"][0]["name"] == "root"
    assert data[1]["duration"] == pytest.approx(470 / 120)


@needs_shared
def test_info_on_shared_bvhs_and_verbose_joint_list():
    proc = run("info", "--json", SHARED / "bvh" / "*" / "*.bvh")
    data = {os.path.basename(d["path"]): d for d in json.loads(proc.stdout)}
    assert proc.returncode == 0
    assert data["Joe_Walk-In-Circle.bvh"]["n_joints"] == 65
    assert data["16_15.bvh"]["frames"] == 471
    proc = run("info", "-v", SHARED / "bvh" / "fairmotion-synthetic" / "sinusoidal.bvh")
    assert "child3" in proc.stdout.decode() and "Xrotation Yrotation Zrotation" in (
        proc.stdout.decode())


def test_info_bad_file_is_one_line_and_exit_1(tmp_path):
    path, line = bad_bvh(tmp_path)
    proc = run("info", path)
    assert proc.returncode == 1
    msg = one_line_error(proc, str(path))
    assert msg.startswith(f"mocapgeo: {path}:{line}: row too long")


def test_missing_input_and_usage_errors(tmp_path):
    proc = run("info", tmp_path / "nope.bvh")
    assert proc.returncode == 1 and "no such file" in one_line_error(proc, "nope.bvh")
    proc = run("convert", *SAMPLE_AMCS[:2], "-o", tmp_path / "one.bvh")
    assert proc.returncode == 2 and not (tmp_path / "one.bvh").exists()
    proc = run("convert", SAMPLE_AMCS[0], "-o", tmp_path / "x.txt")
    assert proc.returncode == 2 and "Traceback" not in proc.stderr.decode()
    assert run("convert").returncode == 2  # no input


# -- convert ---------------------------------------------------------------------------------------
def test_convert_is_exact_and_byte_identical(tmp_path):
    a, b = tmp_path / "a.bvh", tmp_path / "b.bvh"
    assert run("convert", SAMPLE_AMCS[1], "-o", a).returncode == 0
    assert run("convert", SAMPLE_AMCS[1], "-o", b, "-q").returncode == 0
    assert a.read_bytes() == b.read_bytes()
    stdout = run("convert", SAMPLE_AMCS[1], "-o", "-")
    assert stdout.returncode == 0 and stdout.stdout == a.read_bytes() and stdout.stderr == b""
    src, out = load(SAMPLE_AMCS[1]), load(str(a))
    h = skeleton_height(src.skeleton)
    assert np.abs(world_positions(src) - world_positions(out)).max() <= 1e-6 * h
    # BVH on stdin, BVH out: the normalised form is a fixed point
    again = run("convert", "-", "-o", "-", stdin=a.read_bytes())
    assert again.returncode == 0 and again.stdout == a.read_bytes()
    assert leftovers(tmp_path) == []


def test_convert_to_amc_and_back(tmp_path):
    out = tmp_path / "w.amc"
    proc = run("convert", SAMPLE_AMCS[2], "-o", out, "--asf", SAMPLES / "16.asf")
    assert proc.returncode == 0, proc.stderr
    assert np.array_equal(load(str(out), asf=str(SAMPLES / "16.asf")).frames,
                          load(SAMPLE_AMCS[2]).frames)


def test_convert_batch_to_folder_pattern_and_jobs(tmp_path):
    folder = tmp_path / "bvh"
    proc = run("convert", *SAMPLE_AMCS, "-o", str(folder) + os.sep, "-v")
    assert proc.returncode == 0, proc.stderr
    names = sorted(os.listdir(folder))
    assert names == ["16_01.bvh", "16_15.bvh", "16_35.bvh"]
    assert "converted 3 of 3" in proc.stderr.decode()
    par = tmp_path / "par"
    assert run("convert", SAMPLES, "-o", str(par) + os.sep, "-j", "2").returncode == 0
    for n in names:
        assert (par / n).read_bytes() == (folder / n).read_bytes()
    pat = tmp_path / "deep" / "{stem}_x.bvh"
    assert run("convert", *SAMPLE_AMCS, "-o", pat).returncode == 0
    assert sorted(os.listdir(tmp_path / "deep")) == [n[:-4] + "_x.bvh" for n in names]


def test_failed_conversion_leaves_nothing_behind(tmp_path):
    path, line = bad_bvh(tmp_path)
    out = tmp_path / "out.bvh"
    proc = run("convert", path, "-o", out)
    assert proc.returncode == 1
    assert one_line_error(proc, str(path)).startswith(f"mocapgeo: {path}:{line}:")
    assert not out.exists() and leftovers(tmp_path) == []
    out.write_text("keep me")
    assert run("convert", path, "-o", out).returncode == 1
    assert out.read_text() == "keep me"


def test_keep_going(tmp_path):
    bad, _ = bad_bvh(tmp_path, "16_02_broken.bvh")  # sorts between 16_01 and 16_15
    inputs = [SAMPLE_AMCS[0], bad, SAMPLE_AMCS[1]]
    stop = tmp_path / "stop"
    proc = run("convert", *inputs, "-o", str(stop) + os.sep)
    assert proc.returncode == 1
    assert sorted(os.listdir(stop)) == ["16_01.bvh"]  # stopped at the bad one
    go = tmp_path / "go"
    proc = run("convert", *inputs, "-o", str(go) + os.sep, "--keep-going")
    assert proc.returncode == 1
    assert sorted(os.listdir(go)) == ["16_01.bvh", "16_15.bvh"]
    err = proc.stderr.decode()
    assert "1 of 3 inputs failed" in err and "Traceback" not in err
    assert leftovers(go) == []


@needs_shared
def test_bad_shared_amc_and_crlf(tmp_path):
    proc = run("convert", BAD_AMC, "--asf", SHARED / "cmu" / "subject16" / "16.asf", "-o",
               tmp_path / "bad.bvh")
    assert proc.returncode == 1 and not (tmp_path / "bad.bvh").exists()
    assert one_line_error(proc, str(BAD_AMC)).startswith(f"mocapgeo: {BAD_AMC}:")
    lf = run("convert", SHARED / "cmu" / "subject16" / "16_15.amc", "-o", "-")
    crlf = run("convert", SHARED / "cmu" / "crlf" / "16_15.amc", "-o", "-")
    assert lf.returncode == crlf.returncode == 0 and lf.stdout == crlf.stdout


@needs_shared
def test_round_trip_every_shared_bvh_through_the_command(tmp_path):
    out = tmp_path / "rt"
    proc = run("convert", SHARED / "bvh" / "*" / "*.bvh", "-o", str(out) + os.sep)
    assert proc.returncode == 0, proc.stderr
    again = tmp_path / "rt2"
    assert run("convert", out, "-o", str(again) + os.sep).returncode == 0
    for name in os.listdir(out):
        assert (out / name).read_bytes() == (again / name).read_bytes(), name
