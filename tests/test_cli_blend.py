"""The ``mocapgeo blend`` and ``mocapgeo mean`` commands: outputs, names, errors, determinism."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest
from conftest import SAMPLES

WALK = str(SAMPLES / "16_15.amc")
RUN = str(SAMPLES / "16_35.amc")


def mg(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "mocapgeo", *map(str, args)],
                          check=False, capture_output=True, text=True, cwd=cwd)


def test_blend_writes_one_file_per_s_and_a_report(tmp_path):
    out = tmp_path / "wr_{s}.bvh"
    rep = tmp_path / "r.json"
    r = mg("blend", WALK, RUN, "-s", 0.25, "-s", 0.5, "-o", out, "--report", rep)
    assert r.returncode == 0, r.stderr
    for s in ("0.25", "0.50"):
        text = (tmp_path / f"wr_{s}.bvh").read_text()
        assert text.startswith("HIERARCHY") and "nan" not in text.lower()
    data = json.loads(rep.read_text())
    assert [b["s"] for b in data["blends"]] == [0.25, 0.5]
    assert data["space"] == "shape"          # both sample takes are cyclic


def test_blend_is_deterministic_and_stdout(tmp_path):
    a = mg("blend", WALK, RUN, "-s", 0.4, "--space", "open", "-o", "-")
    b = mg("blend", WALK, RUN, "-s", 0.4, "--space", "open", "-o", "-")
    assert a.returncode == 0, a.stderr
    assert a.stdout == b.stdout and a.stdout.startswith("HIERARCHY")


def test_default_name_beside_a(tmp_path):
    import shutil

    for f in ("16.asf", "16_15.amc", "16_35.amc"):
        shutil.copy(SAMPLES / f, tmp_path / f)
    r = mg("blend", tmp_path / "16_15.amc", tmp_path / "16_35.amc", "-s", 0.5, "--linear",
           "--space", "open")
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "16_15_16_35_s0.50.bvh").is_file()


def test_amc_output(tmp_path):
    r = mg("blend", WALK, RUN, "-s", 0.5, "--space", "open", "-o", tmp_path / "x.amc")
    assert r.returncode == 0, r.stderr
    assert ":DEGREES" in (tmp_path / "x.amc").read_text()


@pytest.mark.parametrize("args", [
    ["-s", 0.2, "-s", 0.4, "-o", "x.bvh"],           # several s, no {s} pattern
    ["-s", 0.2, "-s", 0.4, "-o", "-"],
    ["-s", 0.5, "--space", "nowhere"],
])
def test_usage_errors_exit_2(tmp_path, args):
    r = mg("blend", WALK, RUN, *args, cwd=tmp_path)
    assert r.returncode == 2


def test_bad_input_one_line_exit_1(tmp_path):
    bad = tmp_path / "bad.bvh"
    bad.write_text("HIERARCHY\nROOT x\n{\n")
    out = tmp_path / "o.bvh"
    r = mg("blend", WALK, bad, "-s", 0.5, "-o", out)
    assert r.returncode == 1
    assert r.stderr.strip().count("\n") == 0 and "Traceback" not in r.stderr
    assert not out.exists()


def test_layout_mismatch_is_a_clear_error(tmp_path):
    from mocapgeo import io

    src = io.load(WALK)
    sub = tmp_path / "other.bvh"
    # a BVH of the same take has another channel layout than the ASF skeleton
    io.save(src, str(sub))
    r = mg("blend", WALK, sub, "-s", 0.5, "--space", "open", "-o", tmp_path / "o.bvh")
    assert r.returncode == 1
    assert "same joints and channels" in r.stderr


def test_mean_reports_convergence(tmp_path):
    out = tmp_path / "m.bvh"
    rep = tmp_path / "m.json"
    r = mg("mean", WALK, RUN, str(SAMPLES / "16_01.amc"), "--space", "open", "-M", 60,
           "-w", 1, "-w", 1, "-w", 2, "-o", out, "--report", rep)
    assert r.returncode == 0, r.stderr
    assert "iterations" in r.stderr and out.is_file()
    data = json.loads(rep.read_text())
    assert data["weights"] == pytest.approx([0.25, 0.25, 0.5])
    assert data["costs"][-1] <= data["costs"][0]


def test_mean_weight_count_checked():
    r = mg("mean", WALK, RUN, "-w", 1, "-o", "x.bvh")
    assert r.returncode == 2


def test_stdin_window_fps_and_skeleton_b(tmp_path):
    from mocapgeo import io

    bvh = tmp_path / "run.bvh"
    io.save(io.load(RUN), str(bvh))
    walk_bvh = tmp_path / "walk.bvh"
    io.save(io.load(WALK), str(walk_bvh))
    out = tmp_path / "o.bvh"
    with open(bvh) as fh:
        r = subprocess.run([sys.executable, "-m", "mocapgeo", "blend", str(walk_bvh), "-",
                            "-s", "0.5", "--space", "open", "--window-a", "100:300",
                            "--fps", "60", "--skeleton", "b", "-o", str(out)],
                           stdin=fh, check=False, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    m = io.load(str(out))
    assert abs(m.frame_time - 1 / 60) < 1e-6
    expect = 0.5 * (199 / 120) + 0.5 * (161 / 120)
    assert abs(m.duration - expect) <= 1 / 60 + 1e-9


def test_mean_linear_baseline_matches_the_library(tmp_path):
    """--linear writes ops.mean's linear baseline (no foot fit), which moves less than the
    geodesic mean; the report says which method made it."""
    from mocapgeo import io
    from mocapgeo.blending.mean import mean_motion

    out, rep = tmp_path / "lin.bvh", tmp_path / "lin.json"
    r = mg("mean", WALK, RUN, "--space", "shape", "--linear", "-o", out, "--report", rep)
    assert r.returncode == 0, r.stderr
    assert "linear" in r.stderr and json.loads(rep.read_text())["method"] == "linear"
    lib = mean_motion([io.load(WALK), io.load(RUN)], space="shape", fit_feet=False, method="linear")
    assert out.read_text() == io.dumps(lib.motion, "bvh")


def test_a_short_take_plays_its_cycle_twice_on_the_command_line(tmp_path):
    """--cycles 1:2 against a run cut to 150 frames (one cycle of ~95): the loop repeats it."""
    import shutil

    from mocapgeo import io

    shutil.copy(SAMPLES / "16.asf", tmp_path / "16.asf")
    short = tmp_path / "run_short.amc"
    run = io.load(RUN)
    io.save(run.with_frames(run.frames[:150]), str(short))
    r = mg("blend", WALK, short, "-s", 0.5, "--cycles", "1:2", "-o", tmp_path / "b.bvh",
           "--report", tmp_path / "r.json", "-v")
    assert r.returncode == 0, r.stderr
    assert "played 2 times (2 cycle(s))" in r.stderr
    cut = json.loads((tmp_path / "r.json").read_text())["cut"]
    assert (cut["b"]["cycles"], cut["b"]["repeats"]) == (2, 2)
    out = io.load(str(tmp_path / "b.bvh"))
    assert out.n_frames > 150          # the blend spans the walk's cycle and two run cycles
