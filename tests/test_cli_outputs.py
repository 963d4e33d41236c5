"""The one output rule of every command (mocapgeo.cli.common): folders, patterns, formats,
defaults, inputs never overwritten without --force, file modes; each with its exit status."""

from __future__ import annotations

import json
import os
import shutil
import stat
import subprocess

import pytest
from conftest import MOCAPGEO, SAMPLES

from mocapgeo.io.atomic import write_text

USAGE, FAILED = 2, 1


def run(*args, cwd=None):
    return subprocess.run([*MOCAPGEO, *map(str, args)], capture_output=True, text=True,
                          check=False, cwd=cwd, env=dict(os.environ, NO_COLOR="1"))


@pytest.fixture()
def takes(tmp_path):
    """The three sample takes and their skeleton in a scratch folder."""
    for name in ("16.asf", "16_01.amc", "16_15.amc", "16_35.amc"):
        shutil.copy(SAMPLES / name, tmp_path / name)
    return tmp_path


@pytest.fixture()
def bvhs(takes):
    """16_15.bvh and 16_35.bvh beside the AMCs."""
    r = run("convert", takes / "16_15.amc", takes / "16_35.amc", "-o", f"{takes}/", "-q")
    assert r.returncode == 0, r.stderr
    return takes / "16_15.bvh", takes / "16_35.bvh"


def one_line(r, code: int) -> str:
    assert r.returncode == code, (r.returncode, r.stderr)
    assert "Traceback" not in r.stderr, r.stderr
    lines = [ln for ln in r.stderr.splitlines() if ln.strip()]
    return "\n".join(lines)


@pytest.mark.parametrize("command", ["convert", "loopify"])
def test_several_inputs_into_a_file_name_is_a_usage_error(takes, command):
    out = takes / "one.bvh"
    err = one_line(run(command, takes / "16_15.amc", takes / "16_35.amc", "-o", out), USAGE)
    assert "existing folder or a pattern" in err
    assert not out.exists()             # no folder made from a file name


@pytest.mark.parametrize("command,suffix", [("convert", ""), ("loopify", "_loop")])
def test_several_inputs_into_a_folder_or_a_pattern(takes, command, suffix):
    folder = takes / "out"
    folder.mkdir()
    two = [takes / "16_15.amc", takes / "16_35.amc"]
    assert run(command, *two, "-o", folder, "-q").returncode == 0
    assert sorted(os.listdir(folder)) == [f"16_15{suffix}.bvh", f"16_35{suffix}.bvh"]
    r = run(command, *two, "-o", takes / "pat" / "{stem}_x.bvh", "-q")
    assert r.returncode == 0, r.stderr
    assert sorted(os.listdir(takes / "pat")) == ["16_15_x.bvh", "16_35_x.bvh"]


def test_a_missing_extension_means_bvh(takes):
    out = takes / "noext"
    assert run("convert", takes / "16_15.amc", "-o", out, "-q").returncode == 0
    assert out.read_text().startswith("HIERARCHY")
    out2 = takes / "loop_noext"
    assert run("loopify", takes / "16_15.amc", "-o", out2, "-q").returncode == 0
    assert out2.read_text().startswith("HIERARCHY")


@pytest.mark.parametrize("args", [
    ["convert", "16_15.amc", "-o", "x.fbx"],
    ["loopify", "16_15.amc", "-o", "x.fbx"],
    ["blend", "16_15.amc", "16_35.amc", "-s", "0.5", "-o", "x.fbx"],
    ["mean", "16_15.amc", "16_35.amc", "-o", "x.fbx"],
    ["distance", "16_15.amc", "16_35.amc", "-o", "x.txt"],
    ["cluster", "16_15.amc", "16_35.amc", "-o", "x.txt"],
])
def test_unknown_formats_are_usage_errors(takes, args):
    r = run(*args, cwd=takes)
    err = one_line(r, USAGE)
    assert args[-1] in err
    assert not (takes / args[-1]).exists()


def test_convert_and_mean_default_beside_the_input(takes):
    assert run("convert", takes / "16_15.amc", "-q").returncode == 0
    assert (takes / "16_15.bvh").read_text().startswith("HIERARCHY")
    r = run("mean", takes / "16_15.amc", takes / "16_01.amc", "--space", "open", "-M", "16",
            "-q")
    assert r.returncode == 0, r.stderr
    assert (takes / "16_01_mean.bvh").read_text().startswith("HIERARCHY")


def test_a_bvh_converted_beside_itself_is_refused(bvhs):
    walk = bvhs[0]
    before = walk.read_bytes()
    one_line(run("convert", walk), USAGE)
    assert walk.read_bytes() == before


@pytest.mark.parametrize("case", ["distance", "convert-asf", "loopify", "blend", "mean",
                                  "cluster-newick", "loopify-plot"])
def test_an_input_is_never_overwritten_without_force(takes, bvhs, case):
    walk, run_ = bvhs
    args, victim = {
        "distance": (["distance", walk, run_, "--format", "csv", "-o", walk], walk),
        "convert-asf": (["convert", takes / "16_15.amc", "--format", "bvh", "-o",
                         takes / "16.asf"], takes / "16.asf"),
        "loopify": (["loopify", walk, "-o", walk], walk),
        "loopify-plot": (["loopify", walk, "-o", takes / "l.bvh", "--plot", walk], walk),
        "blend": (["blend", walk, run_, "-s", "0.5", "-o", walk], walk),
        "mean": (["mean", walk, run_, "-o", run_], run_),
        "cluster-newick": (["cluster", takes / "16_01.amc", takes / "16_15.amc", "--newick",
                            takes / "16_01.amc"], takes / "16_01.amc"),
    }[case]
    before = victim.read_bytes()
    err = one_line(run(*args), USAGE)
    assert "--force" in err and str(victim) in err
    assert victim.read_bytes() == before


def test_force_allows_replacing_an_input(bvhs):
    walk, _ = bvhs
    before = walk.read_bytes()
    r = run("convert", walk, "-o", walk, "--force", "-q")
    assert r.returncode == 0, r.stderr
    assert walk.read_text().startswith("HIERARCHY")
    assert walk.read_bytes() == before   # a normalised BVH converts to itself


def test_a_folder_that_cannot_be_made_is_one_line(takes):
    blocker = takes / "file.txt"
    blocker.write_text("x")
    r = run("loopify", takes / "16_15.amc", takes / "16_35.amc", "-o", f"{blocker}/sub/")
    err = one_line(r, FAILED)
    assert err.count("\n") == 0 and "cannot create the folder" in err
    assert sorted(os.listdir(takes)) == ["16.asf", "16_01.amc", "16_15.amc", "16_35.amc",
                                         "file.txt"]


def test_new_files_follow_the_umask_and_existing_files_keep_their_mode(tmp_path):
    old = os.umask(0o027)
    try:
        new = tmp_path / "new.txt"
        write_text(str(new), "a\n")
        assert stat.S_IMODE(new.stat().st_mode) == 0o640
    finally:
        os.umask(old)
    private = tmp_path / "private.txt"
    private.write_text("secret\n")
    private.chmod(0o600)
    write_text(str(private), "replaced\n")
    assert stat.S_IMODE(private.stat().st_mode) == 0o600
    assert private.read_text() == "replaced\n"


def test_the_command_line_keeps_an_existing_mode(takes):
    out = takes / "x.bvh"
    out.write_text("old")
    out.chmod(0o600)
    assert run("convert", takes / "16_15.amc", "-o", out, "-q").returncode == 0
    assert stat.S_IMODE(out.stat().st_mode) == 0o600


def test_reports_carry_format_and_version(takes):
    from mocapgeo import __version__

    rep = takes / "loop.json"
    assert run("loopify", takes / "16_15.amc", "-o", takes / "l.bvh", "--report", rep,
               "-q").returncode == 0
    doc = json.loads(rep.read_text())
    assert (doc["format"], doc["version"]) == ("mocapgeo-loop-report", __version__)
    rep = takes / "blend.json"
    r = run("blend", takes / "16_15.amc", takes / "16_01.amc", "-s", "0.5", "--space", "open",
            "-M", "16", "-o", takes / "b.bvh", "--report", rep, "-q")
    assert r.returncode == 0, r.stderr
    doc = json.loads(rep.read_text())
    assert (doc["format"], doc["version"]) == ("mocapgeo-blend-report", __version__)
    rep = takes / "mean.json"
    r = run("mean", takes / "16_15.amc", takes / "16_01.amc", "--space", "open", "-M", "16",
            "-o", takes / "m.bvh", "--report", rep, "-q")
    assert r.returncode == 0, r.stderr
    doc = json.loads(rep.read_text())
    assert (doc["format"], doc["version"]) == ("mocapgeo-mean-report", __version__)
