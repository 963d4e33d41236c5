"""The ``mocapgeo blend`` and ``mocapgeo mean`` commands: outputs, names, errors, determinism."""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

import numpy as np
import pytest
from conftest import MOCAPGEO, SAMPLES

WALK = str(SAMPLES / "16_15.amc")
RUN = str(SAMPLES / "16_35.amc")


def mg(*args, cwd=None):
    return subprocess.run([*MOCAPGEO, *map(str, args)],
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


def test_other_layout_is_retargeted(tmp_path):
    """A BVH of the same take has another channel layout than the ASF skeleton: it is
    retargeted onto A's; s = 0 keeps A's body, s = 0.5 its pose (the foot fit may move the
    root path of blends strictly between the inputs)."""
    from mocapgeo import io
    from mocapgeo.body.kinematics import skeleton_height, world_positions

    src = io.load(WALK)
    sub = tmp_path / "other.bvh"
    io.save(src, str(sub))
    out = tmp_path / "o_{s}.bvh"
    r = mg("blend", WALK, sub, "-s", 0, "-s", 0.5, "--space", "open", "-o", out)
    assert r.returncode == 0, r.stderr
    p = world_positions(src)
    height = skeleton_height(src.skeleton)
    for s, relative in (("0.00", False), ("0.50", True)):
        mo = io.load(str(tmp_path / f"o_{s}.bvh"))
        q = world_positions(mo)
        assert mo.n_frames == src.n_frames
        if relative:
            q, p = q - q[:, :1], p - p[:, :1]
        assert np.abs(q - p).max() < 0.03 * height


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
        r = subprocess.run([*MOCAPGEO, "blend", str(walk_bvh), "-",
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


def _renamed_rig(src_bvh: str, tmp_path) -> tuple[str, str]:
    """The BVH text with every joint renamed j0, j1, ... (no role finder knows them), and the
    joint map that names them by the roles the original names had."""
    import re

    from mocapgeo.body.roles import find_roles
    from mocapgeo.io import load

    names = load(src_bvh).skeleton.names
    new = {n: f"j{i}" for i, n in enumerate(names)}
    text = re.sub(r"^(\s*(?:ROOT|JOINT)\s+)(\S+)", lambda m: m.group(1) + new[m.group(2)],
                  Path(src_bvh).read_text(), flags=re.MULTILINE)
    roles = find_roles(load(src_bvh).skeleton)
    table = "".join(f"{new[names[j]]}\t{role}\n" for role, j in roles.joints.items())
    bvh, tsv = tmp_path / "renamed.bvh", tmp_path / "roles.tsv"
    bvh.write_text(text)
    tsv.write_text(table)
    return str(bvh), str(tsv)


@pytest.mark.parametrize("command", ["blend", "mean"])
def test_joint_map_retargets_a_rig_of_unknown_names(tmp_path, command):
    """A B whose joints no role finder knows is refused naming the roles; with --joint-map
    naming them it blends (and averages) exactly as the rig with its own names does."""
    bvh = tmp_path / "16_35.bvh"
    assert mg("convert", RUN, "-o", bvh).returncode == 0
    renamed, roles = _renamed_rig(str(bvh), tmp_path)
    extra = ["-s", "0.5"] if command == "blend" else []
    base = [command, WALK, *extra, "--space", "open", "-o", "-"]
    refused = mg(*base[:2], renamed, *base[2:])
    assert refused.returncode == 1 and "no joint found for the role" in refused.stderr
    assert len(refused.stderr.strip().splitlines()) == 1
    mapped = mg(*base[:2], renamed, *base[2:], "--joint-map", roles)
    named = mg(*base[:2], bvh, *base[2:])
    assert mapped.returncode == 0, mapped.stderr
    assert mapped.stdout == named.stdout and mapped.stdout.startswith("HIERARCHY")
